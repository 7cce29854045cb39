#!/usr/bin/env python3
"""Rostest: base_controller refuses a bad configuration at start-up. The .test file puts the
configuration into ~namespace (startup_config.launch plus one bad value); this test starts
base_controller there and checks that it exits by itself, with a non-zero exit code, and
that its output contains ~expected_message (the FATAL naming the key or joint)."""
import subprocess
import unittest

import rospy
import rostest
from roslib.packages import find_node

STARTUP_TIMEOUT = 120.0  # [s] sized for user-mode-linux; a node that refuses takes ~1 s natively


class StartupFailureTest(unittest.TestCase):
    def test_base_controller_refuses_to_start(self):
        namespace = rospy.get_param("~namespace")
        expected = rospy.get_param("~expected_message")
        binaries = find_node("diff_drive_can", "base_controller")
        self.assertTrue(binaries, "base_controller is not built")
        try:
            run = subprocess.run([binaries[0], "__ns:=" + namespace], stdout=subprocess.PIPE,
                                 stderr=subprocess.STDOUT, timeout=STARTUP_TIMEOUT)
        except subprocess.TimeoutExpired:
            self.fail("base_controller did not exit on its own within %.0f s" % STARTUP_TIMEOUT)
        output = run.stdout.decode("utf-8", "replace")
        self.assertNotEqual(run.returncode, 0, "base_controller started:\n" + output)
        self.assertGreater(run.returncode, 0, "base_controller crashed:\n" + output)
        self.assertIn(expected, output)
        self.assertIn("FATAL", output)


if __name__ == "__main__":
    rospy.init_node("startup_failure_test")
    rostest.rosrun("diff_drive_can", "startup_failure", StartupFailureTest)
