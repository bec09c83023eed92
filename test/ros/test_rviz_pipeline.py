#!/usr/bin/python3
"""rostest: rviz with config/rviz/pipeline.rviz runs headless and subscribes to the pipeline's topics.

Started by test/launch/rviz_pipeline.test next to a looping test bag and perception_node. This
test starts its own X server (Xvfb on a free display, found with -displayfd, so it works in CI
without a display and beside other X servers), starts rviz on it, checks through the master API
that rviz subscribes to every topic of the config, waits for data to be drawn, and saves a
screenshot of the root window (ImageMagick `import`) to test_output/rviz_pipeline.png in the
repository (ignored by git), or to ~output_dir.

Private parameters: ~topics (list), ~output_dir, ~timeout (s, 60).
"""
import os
import subprocess
import sys
import tempfile
import time
import unittest

import rosgraph
import rospkg
import rospy
import rostest

PKG = "graspldm_ros"


def start_xvfb():
    """Xvfb on the first free display; returns (process, ':N')."""
    read_fd, write_fd = os.pipe()
    proc = subprocess.Popen(
        ["Xvfb", "-displayfd", str(write_fd), "-screen", "0", "1280x900x24", "-nolisten", "tcp"],
        pass_fds=(write_fd,), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(write_fd)
    with os.fdopen(read_fd) as pipe:
        number = pipe.readline().strip()
    if not number:
        proc.kill()
        raise RuntimeError("Xvfb did not report a display number")
    return proc, ":" + number


def rviz_subscriptions(master):
    """Topics that a node named /rviz* subscribes to."""
    _, subscribers, _ = master.getSystemState()
    return {topic for topic, nodes in subscribers if any(n.startswith("/rviz") for n in nodes)}


class RvizPipeline(unittest.TestCase):
    def setUp(self):
        self.procs = []

    def tearDown(self):
        for proc in reversed(self.procs):
            proc.terminate()
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()

    def test_rviz_subscribes_and_renders(self):
        topics = rospy.get_param("~topics")
        timeout = rospy.get_param("~timeout", 60.0)
        repo = os.path.realpath(os.path.join(rospkg.RosPack().get_path(PKG), "package.xml"))
        output_dir = rospy.get_param("~output_dir", os.path.join(os.path.dirname(repo), "test_output"))
        os.makedirs(output_dir, exist_ok=True)
        config = os.path.join(rospkg.RosPack().get_path(PKG), "config", "rviz", "pipeline.rviz")

        xvfb, display = start_xvfb()
        self.procs.append(xvfb)
        env = dict(os.environ, DISPLAY=display, LIBGL_ALWAYS_SOFTWARE="1")
        log = tempfile.TemporaryFile()
        self.procs.append(subprocess.Popen(["rviz", "-d", config, "__name:=rviz_pipeline_check"], env=env,
                                           stdout=log, stderr=subprocess.STDOUT))

        master = rosgraph.Master("/test_rviz_pipeline")
        deadline = time.time() + timeout
        missing = set(topics)
        while time.time() < deadline and missing:
            self.assertIsNone(self.procs[-1].poll(), "rviz exited early")
            missing = set(topics) - rviz_subscriptions(master)
            time.sleep(0.5)
        if missing:
            log.seek(0)
            sys.stderr.write(log.read().decode(errors="replace")[-4000:])
        self.assertEqual(missing, set(), "rviz does not subscribe to these topics")

        time.sleep(5.0)  # a few frames of the looping bag reach the displays
        self.assertIsNone(self.procs[-1].poll(), "rviz died while rendering")
        shot = os.path.join(output_dir, "rviz_pipeline.png")
        subprocess.run(["import", "-display", display, "-window", "root", shot], check=True, timeout=30)
        self.assertGreater(os.path.getsize(shot), 10000)
        colours = int(subprocess.run(["identify", "-format", "%k", shot], check=True, capture_output=True,
                                     text=True, timeout=30).stdout.strip())
        # A blank or black window has a handful of colours; rendered clouds, the depth image and
        # the panels have thousands.
        self.assertGreater(colours, 200, "the screenshot looks empty")
        print("screenshot: %s (%d colours)" % (shot, colours))


if __name__ == "__main__":
    rospy.init_node("test_rviz_pipeline")
    rostest.rosrun(PKG, "rviz_pipeline", RvizPipeline)
