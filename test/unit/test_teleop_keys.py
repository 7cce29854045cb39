#!/usr/bin/env python3
"""Unit test of teleop_keyboard.py's key mapping (no ROS, no terminal).

scripts/run_tests runs it with pytest; alone: /usr/bin/python3 test/unit/test_teleop_keys.py
"""
import os
import sys
import unittest

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts"))
import teleop_keyboard as tk  # noqa: E402

SPEED = 0.3  # [m/s] the node's default ~speed
TURN = 1.0  # [rad/s] the node's default ~turn
TOLERANCE = 1e-12


def press(keys, speed=SPEED, turn=TURN):
    """(v [m/s], ω [rad/s], speed, turn) after pressing keys from a stopped start."""
    state = (speed, turn, 0, 0)
    for key in keys:
        state = tk.apply_key(key, *state)[:4]
    return tk.command(*state) + state[:2]


class TeleopKeysTest(unittest.TestCase):
    def assertCommand(self, keys, v, w):
        got_v, got_w, _, _ = press(keys)
        self.assertAlmostEqual(got_v, v, delta=TOLERANCE, msg="v after %r" % keys)
        self.assertAlmostEqual(got_w, w, delta=TOLERANCE, msg="w after %r" % keys)

    def test_move_keys_match_teleop_twist_keyboard(self):
        # teleop_twist_keyboard's moveBindings (x, th): i (1,0) o (1,-1) j (0,1) l (0,-1)
        # u (1,1) , (-1,0) . (-1,1) m (-1,-1), times speed and turn.
        expected = {"i": (SPEED, 0.0), "o": (SPEED, -TURN), "j": (0.0, TURN), "l": (0.0, -TURN),
                    "u": (SPEED, TURN), ",": (-SPEED, 0.0), ".": (-SPEED, TURN),
                    "m": (-SPEED, -TURN)}
        for key, (v, w) in expected.items():
            self.assertCommand(key, v, w)

    def test_stop_keys(self):
        for key in ("k", " ", "a", "\x1b"):
            self.assertCommand("i" + key, 0.0, 0.0)

    def test_speed_keys_scale_by_ten_percent_and_keep_direction(self):
        # q: both × 1.1 → v = 0.33 m/s, ω = 1.1 rad/s while still moving forward-left.
        self.assertCommand("uq", SPEED * 1.1, TURN * 1.1)
        # z: both × 0.9; w/x: linear only; e/c: angular only.
        self.assertCommand("uz", SPEED * 0.9, TURN * 0.9)
        self.assertCommand("uw", SPEED * 1.1, TURN)
        self.assertCommand("ux", SPEED * 0.9, TURN)
        self.assertCommand("ue", SPEED, TURN * 1.1)
        self.assertCommand("uc", SPEED, TURN * 0.9)

    def test_speed_changes_persist_after_stop(self):
        v, w, speed, turn = press("qqk")
        self.assertEqual((v, w), (0.0, 0.0))
        self.assertAlmostEqual(speed, SPEED * 1.21, delta=TOLERANCE)
        self.assertAlmostEqual(turn, TURN * 1.21, delta=TOLERANCE)
        self.assertCommand("qqki", SPEED * 1.21, 0.0)

    def test_speed_key_reports_change(self):
        self.assertTrue(tk.apply_key("q", SPEED, TURN, 0, 0)[4])
        self.assertFalse(tk.apply_key("i", SPEED, TURN, 0, 0)[4])


if __name__ == "__main__":
    unittest.main()
