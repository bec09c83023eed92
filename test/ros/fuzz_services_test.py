#!/usr/bin/env python3
"""rostest wrapper of scripts/fuzz_services.py: runs the fuzzer against the node(s) of the launch
file and fails on any crash, hang or violation (the fuzzer's full report is in the failure text
and on stdout).

Private parameters (all optional), the fuzzer's options of the same name:
  ~service (both), ~requests (300), ~seed (1), ~timeout (15), ~probe_timeout (3 x timeout),
  ~time_limit (75), ~wait (60), ~categories (''), ~good_mesh (the shared ACRONYM Mug),
  ~good_mesh_scale (the Mug's), ~mesh_roots (auto), ~big_clouds (1), ~report ('')
"""
import importlib.util
import os
import sys
import unittest

import rospy
import rostest

PKG = 'graspldm_ros'
OPTIONS = [  # (parameter, default or None = leave the fuzzer's default)
    ('service', 'both'), ('requests', 300), ('seed', 1), ('timeout', 15.0),
    ('probe_timeout', None), ('time_limit', 75.0), ('wait', 60.0), ('categories', None),
    ('good_mesh', None), ('good_mesh_scale', None), ('mesh_roots', None), ('big_clouds', None),
    ('max_hangs', None), ('report', None),
]


def load_fuzzer():
    here = os.path.dirname(os.path.realpath(__file__))
    path = os.path.join(here, '..', '..', 'scripts', 'fuzz_services.py')
    if not os.path.isfile(path):
        import rospkg
        path = os.path.join(rospkg.RosPack().get_path(PKG), 'scripts', 'fuzz_services.py')
    spec = importlib.util.spec_from_file_location('fuzz_services', path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def fuzzer_argv():
    argv = []
    for name, default in OPTIONS:
        value = rospy.get_param('~' + name, default)
        if value is None or value == '':
            continue
        argv += ['--' + name.replace('_', '-'), str(value)]
    return argv


class FuzzServicesTest(unittest.TestCase):
    def test_no_crash_hang_or_violation(self):
        fuzz = load_fuzzer()
        argv = fuzzer_argv()
        rospy.loginfo('fuzz_services %s', ' '.join(argv))
        summary = fuzz.run(argv)
        self.assertIsNone(summary.setup_error, summary.text)
        self.assertTrue(sum(s.requests for s in summary.stats.values()) > 0, summary.text)
        self.assertEqual(
            (summary.crashes, summary.hangs, summary.violations), (0, 0, 0),
            'crashes %d, hangs %d, violations %d\n%s' % (summary.crashes, summary.hangs,
                                                         summary.violations, summary.text))


if __name__ == '__main__':
    rospy.init_node('fuzz_services_test')
    code = 0
    try:
        rostest.rosrun(PKG, 'fuzz_services', FuzzServicesTest, sys.argv)
    except SystemExit as e:  # rostest.rosrun exits 1 when the test failed
        code = e.code if isinstance(e.code, int) else 1
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)  # calls abandoned after a timeout must not keep the process alive
