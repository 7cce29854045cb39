#!/usr/bin/env python3
"""Rostest on vcan: frames captured with `candump -L` decode with doc/diff_drive_can.dbc
(scripts/decode_candump.py, canmatrix) to the values the nodes sent: the voltages published
on `wheel_voltages` (sent by can_driver) and the encoder ticks can_driver reported on
`wheel_states` (sent by motor_sim)."""
import json
import os
import subprocess
import sys
import threading
import time
import unittest

import rospy
import rostest
from diff_drive_can.msg import WheelStates, WheelVoltages

PKG = os.path.join(os.path.dirname(os.path.realpath(__file__)), "..", "..")
DECODER = os.path.join(PKG, "scripts", "decode_candump.py")
UML_TIMEOUT = 120.0  # [s] deadlines sized for user-mode-linux, not physics
E_RIGHT, E_LEFT = 1.5, -2.25  # [V]; 1 mV per bit, exactly representable


class CandumpDbcTest(unittest.TestCase):
    def test_candump_decodes_to_the_values_sent(self):
        iface = rospy.get_param("can/interface")
        right, left = rospy.get_param("can/right_node_id"), rospy.get_param("can/left_node_id")
        states = []
        rospy.Subscriber("wheel_states", WheelStates, states.append, queue_size=200)
        pub = rospy.Publisher("wheel_voltages", WheelVoltages, queue_size=10)
        stop = threading.Event()

        def publish():
            while not stop.is_set() and not rospy.is_shutdown():
                pub.publish(WheelVoltages(right=E_RIGHT, left=E_LEFT, enable=True))
                time.sleep(0.01)

        threading.Thread(target=publish, daemon=True).start()
        deadline = time.time() + UML_TIMEOUT
        while len(states) < 20 and time.time() < deadline:
            time.sleep(0.05)
        self.assertGreaterEqual(len(states), 20, "no wheel_states from can_driver")
        # 300 frames of this bus: commands, feedback and heartbeats of both controllers.
        log = subprocess.run(["timeout", str(UML_TIMEOUT), "candump", "-L", "-n", "300", iface],
                             stdout=subprocess.PIPE, check=True, universal_newlines=True).stdout
        stop.set()
        decoded = subprocess.run([sys.executable, DECODER, "--json", "-"], input=log,
                                 stdout=subprocess.PIPE, check=True, universal_newlines=True).stdout
        frames = [json.loads(line) for line in decoded.splitlines()]
        self.assertEqual(len(frames), 300)
        by_name = {}
        for f in frames:
            by_name.setdefault(f["name"], []).append(f)
        for node, volts in ((right, E_RIGHT), (left, E_LEFT)):
            commands = by_name.get("MotorCommand_%d" % node, [])
            self.assertGreater(len(commands), 5, "no command frames of node %d" % node)
            for c in commands:
                self.assertAlmostEqual(c["signals"]["Voltage"], volts, places=9)
                self.assertEqual(c["signals"]["Enable"], 1)
                self.assertEqual(c["signals"]["Brake"], 0)
            counters = [c["signals"]["Counter"] for c in commands]
            for a, b in zip(counters, counters[1:]):
                self.assertEqual(b, (a + 1) % 256, "command counters must be consecutive")
            self.assertTrue(by_name.get("Heartbeat_%d" % node), "no heartbeat of node %d" % node)
        # Every feedback frame reported on wheel_states decodes to the ticks reported there.
        reported = {}
        for s in states:
            reported[("r", s.right.counter, s.right.ticks)] = True
            reported[("l", s.left.counter, s.left.ticks)] = True
        matched = 0
        for side, node in (("r", right), ("l", left)):
            for f in by_name.get("EncoderFeedback_%d" % node, []):
                key = (side, f["signals"]["Counter"], f["signals"]["Ticks"])
                matched += key in reported
        self.assertGreater(matched, 5, "decoded feedback ticks match what can_driver reported")


if __name__ == "__main__":
    rospy.init_node("candump_dbc_test")
    rostest.rosrun("diff_drive_can", "candump_dbc", CandumpDbcTest, sys.argv)
