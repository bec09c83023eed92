#!/usr/bin/env python3
"""docs/interfaces.md lists every node's ~ parameters: this test starts each node with one
parameter it cannot know, reads the "known: ..." list from the node's start-up error (the strict
parameter reader names every parameter the node accepts) and checks both directions: each
accepted parameter appears in the node's section of the page, and each parameter the section's
table names is accepted by the node. Needs a ROS master (rostest starts one)."""
import os
import re
import subprocess
import sys
import unittest

import rospkg
import rostest

PKG = 'graspldm_ros'
NODES = ['perception_node', 'sim_world_node', 'evaluator_node', 'generator_node',
         'pick_executor_node', 'planar_grasp_node']
PROBE = 'zz_unknown_probe'


def package_dir():
    return rospkg.RosPack().get_path(PKG)


def interfaces_page():
    # The repository's page (the workspace links only the entries present at its last build).
    here = os.path.dirname(os.path.realpath(__file__))
    return os.path.join(here, '..', '..', 'docs', 'interfaces.md')


def doc_sections(text):
    """{node: section text} for the page's "## <node>" sections."""
    sections = {}
    for match in re.finditer(r'^## (\w+)\n(.*?)(?=^## |\Z)', text, re.S | re.M):
        sections[match.group(1)] = match.group(2)
    return sections


def table_parameters(section):
    """Backticked names in the first column of the section's parameter table."""
    names = set()
    in_table = False
    for line in section.splitlines():
        if line.startswith('| parameter |'):
            in_table = True
            continue
        if in_table and not line.startswith('|'):
            break
        if in_table and not line.startswith('|---'):
            first = line.split('|')[1]
            names.update(re.findall(r'`([a-z_/]+)`', first))
    return names


def accepted_parameters(node):
    """The node's known parameter names, from its error on the probe parameter."""
    args = ['rosrun', PKG, node, '__name:=probe_' + node, '_%s:=1' % PROBE]
    if node == 'generator_node':
        args.append('_model:=' + os.path.join(package_dir(), 'models', 'panda'))
    result = subprocess.run(args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=120,
                            universal_newlines=True)
    match = re.search(r'unknown parameter \S*%s \(known: ([^;)]*)' % PROBE, result.stdout)
    if not match:
        raise AssertionError('%s did not name its parameters (exit %d):\n%s'
                             % (node, result.returncode, result.stdout[-2000:]))
    return set(name.strip() for name in match.group(1).split(','))


class InterfacesDocTest(unittest.TestCase):
    def test_every_node_parameter_is_documented(self):
        with open(interfaces_page()) as f:
            sections = doc_sections(f.read())
        problems = []
        for node in NODES:
            if node not in sections:
                problems.append('docs/interfaces.md has no "## %s" section' % node)
                continue
            accepted = accepted_parameters(node)
            section = sections[node]
            listed = table_parameters(section)
            for name in sorted(accepted):
                if '`%s`' % name not in section:
                    problems.append('%s accepts ~%s, docs/interfaces.md does not list it'
                                    % (node, name))
            for name in sorted(listed - accepted):
                problems.append('docs/interfaces.md lists ~%s for %s, which the node does not '
                                'accept' % (name, node))
        self.assertEqual(problems, [], '\n'.join(problems))


if __name__ == '__main__':
    rostest.rosrun(PKG, 'interfaces_doc', InterfacesDocTest, sys.argv)
