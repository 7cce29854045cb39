#!/usr/bin/env python3
"""Keyboard teleoperation of the diff-drive base: keys → geometry_msgs/Twist on `cmd_vel`.

Keys and behaviour follow teleop_twist_keyboard (without the holonomic shift layer):

    u    i    o        i/,  forward/backward, u/o  forward turning left/right,
    j    k    l        j/l  turn in place,    m/.  backward turning (as teleop_twist_keyboard)
    m    ,    .        k, space or any other key: stop

    q/z  increase/decrease both max speeds by 10 %
    w/x  linear speed only,  e/c  angular speed only
    Ctrl-C  quit (publishes a stop command first)

The last command is republished at ~repeat_rate so the base's cmd_vel timeout does not stop
the robot while a key is held; when no key arrives within ~key_timeout the command becomes a
stop (terminal auto-repeat keeps a held key "pressed").

Parameters (private):
  ~speed        [m/s]   initial max linear speed  (default 0.3)
  ~turn         [rad/s] initial max angular speed (default 1.0)
  ~repeat_rate  [Hz]    republish rate of the last command, 0 = only on key press (default 10)
  ~key_timeout  [s]     stop when no key within this time, 0 = never (default 0.6)

Needs a terminal on stdin: rosrun diff_drive_can teleop_keyboard.py [cmd_vel:=other]
"""
import os
import select
import sys
import termios
import threading
import time
import tty

HELP = """
Reading from the keyboard and publishing to {topic}
---------------------------
Moving around:
   u    i    o
   j    k    l
   m    ,    .

q/z : increase/decrease max speeds by 10%
w/x : increase/decrease only linear speed by 10%
e/c : increase/decrease only angular speed by 10%
k, space or any other key : stop

CTRL-C to quit
"""

# key → (linear direction, angular direction), multiplied by the current speed and turn.
MOVE_BINDINGS = {
    "i": (1, 0),
    "o": (1, -1),
    "j": (0, 1),
    "l": (0, -1),
    "u": (1, 1),
    ",": (-1, 0),
    ".": (-1, 1),
    "m": (-1, -1),
}

# key → (factor on the linear speed, factor on the angular speed).
SPEED_BINDINGS = {
    "q": (1.1, 1.1),
    "z": (0.9, 0.9),
    "w": (1.1, 1.0),
    "x": (0.9, 1.0),
    "e": (1.0, 1.1),
    "c": (1.0, 0.9),
}

CTRL_C = "\x03"
POLL_PERIOD = 0.1  # [s] longest wait for a key before checking for shutdown
STATUS_LINES_PER_HELP = 15  # the help banner is printed again after this many status lines


def apply_key(key, speed, turn, linear_dir, angular_dir):
    """One key press applied to the teleop state; a pure function (no ROS, no terminal).

    speed [m/s] and turn [rad/s] are the current max speeds, linear_dir and angular_dir the
    current direction factors in {-1, 0, 1}. Returns (speed, turn, linear_dir, angular_dir,
    speeds_changed); the command to publish is v = speed·linear_dir [m/s],
    ω = turn·angular_dir [rad/s]. A speed key changes the max speeds and keeps the current
    direction; a move key sets the direction; any other key (k, space, ...) stops.
    """
    if key in MOVE_BINDINGS:
        linear_dir, angular_dir = MOVE_BINDINGS[key]
        return speed, turn, linear_dir, angular_dir, False
    if key in SPEED_BINDINGS:
        linear_factor, angular_factor = SPEED_BINDINGS[key]
        return speed * linear_factor, turn * angular_factor, linear_dir, angular_dir, True
    return speed, turn, 0, 0, False


def command(speed, turn, linear_dir, angular_dir):
    """(v [m/s], ω [rad/s]) commanded by the teleop state."""
    return speed * linear_dir, turn * angular_dir


class RawTerminal:
    """Puts a terminal in raw mode (keys arrive one by one, Ctrl-C as a byte) and restores it.

    Output post-processing stays on so that "\\n" still starts a new line.
    """

    def __init__(self, fd):
        self.fd_ = fd
        self.saved_ = None

    def __enter__(self):
        self.saved_ = termios.tcgetattr(self.fd_)
        tty.setraw(self.fd_)
        attrs = termios.tcgetattr(self.fd_)
        attrs[1] |= termios.OPOST | termios.ONLCR  # oflag
        termios.tcsetattr(self.fd_, termios.TCSANOW, attrs)
        return self

    def __exit__(self, *exc):
        self.restore()
        return False

    def restore(self):
        if self.saved_ is not None:
            termios.tcsetattr(self.fd_, termios.TCSADRAIN, self.saved_)
            self.saved_ = None

    def read_key(self, timeout):
        """One key (a 1-character str) or "" when none arrived within timeout [s]."""
        ready, _, _ = select.select([self.fd_], [], [], timeout)
        if not ready:
            return ""
        data = os.read(self.fd_, 1)
        if not data:
            raise EOFError("the terminal on stdin was closed")
        return data.decode("latin-1")


class CommandPublisher:
    """Publishes the latest (v, ω) on cmd_vel: at once on change and again at repeat_rate."""

    def __init__(self, rospy, twist_type, repeat_rate):
        self.rospy_ = rospy
        self.twist_type_ = twist_type
        self.pub_ = rospy.Publisher("cmd_vel", twist_type, queue_size=1)
        self.repeat_rate_ = repeat_rate  # [Hz]
        self.v_ = 0.0  # [m/s]
        self.w_ = 0.0  # [rad/s]
        self.lock_ = threading.Lock()
        self.stop_ = threading.Event()
        self.thread_ = None
        if repeat_rate > 0.0:
            self.thread_ = threading.Thread(target=self._repeat, daemon=True)
            self.thread_.start()

    def topic(self):
        return self.pub_.resolved_name

    def set(self, v, w):
        """New command v [m/s], ω [rad/s]; published now."""
        with self.lock_:
            self.v_, self.w_ = v, w
            self._publish_locked()

    def close(self):
        """Stops the repeat thread and publishes a final stop."""
        self.stop_.set()
        if self.thread_ is not None:
            self.thread_.join(timeout=1.0)
        with self.lock_:
            self.v_, self.w_ = 0.0, 0.0
            if not self.rospy_.is_shutdown():
                self._publish_locked()

    def _publish_locked(self):
        msg = self.twist_type_()
        msg.linear.x = self.v_
        msg.angular.z = self.w_
        self.pub_.publish(msg)

    def _repeat(self):
        period = 1.0 / self.repeat_rate_  # [s]
        while not self.stop_.wait(period) and not self.rospy_.is_shutdown():
            with self.lock_:
                self._publish_locked()


def read_params(rospy):
    """Reads and checks the private parameters; raises ValueError naming a bad one."""
    params = {
        "speed": float(rospy.get_param("~speed", 0.3)),  # [m/s]
        "turn": float(rospy.get_param("~turn", 1.0)),  # [rad/s]
        "repeat_rate": float(rospy.get_param("~repeat_rate", 10.0)),  # [Hz]
        "key_timeout": float(rospy.get_param("~key_timeout", 0.6)),  # [s]
    }
    for name in ("speed", "turn"):
        if params[name] <= 0.0:
            raise ValueError("~%s must be > 0, got %g" % (name, params[name]))
    for name in ("repeat_rate", "key_timeout"):
        if params[name] < 0.0:
            raise ValueError("~%s must be >= 0, got %g" % (name, params[name]))
    return params


def status_line(speed, turn):
    return "currently:\tspeed %.3f m/s\tturn %.3f rad/s" % (speed, turn)


def run(terminal, publisher, params, rospy):
    """The key loop; returns when Ctrl-C is pressed or ROS shuts down."""
    speed, turn = params["speed"], params["turn"]
    linear_dir, angular_dir = 0, 0
    key_timeout = params["key_timeout"]  # [s], 0 = never
    last_key_time = time.monotonic()  # [s]
    status_count = 0
    print(HELP.format(topic=publisher.topic()))
    print(status_line(speed, turn))
    while not rospy.is_shutdown():
        key = terminal.read_key(POLL_PERIOD)
        if key == CTRL_C:
            return
        now = time.monotonic()  # [s]
        if key == "":
            timed_out = key_timeout > 0.0 and now - last_key_time >= key_timeout
            if timed_out and (linear_dir, angular_dir) != (0, 0):
                linear_dir, angular_dir = 0, 0
                publisher.set(0.0, 0.0)
            continue
        last_key_time = now
        speed, turn, linear_dir, angular_dir, changed = apply_key(
            key, speed, turn, linear_dir, angular_dir)
        publisher.set(*command(speed, turn, linear_dir, angular_dir))
        if changed:
            print(status_line(speed, turn))
            status_count += 1
            if status_count % STATUS_LINES_PER_HELP == 0:
                print(HELP.format(topic=publisher.topic()))


def main():
    if not sys.stdin.isatty():
        sys.stderr.write("teleop_keyboard: stdin is not a terminal; run it in a terminal, e.g.\n"
                         "  rosrun diff_drive_can teleop_keyboard.py\n"
                         "(in a launch file give the node launch-prefix=\"xterm -e\")\n")
        return 1
    import rospy
    from geometry_msgs.msg import Twist

    rospy.init_node("teleop_keyboard")
    try:
        params = read_params(rospy)
    except (ValueError, TypeError) as err:
        sys.stderr.write("teleop_keyboard: bad parameter: %s\n" % err)
        return 1
    for name, unit in (("speed", "m/s"), ("turn", "rad/s"), ("repeat_rate", "Hz"),
                       ("key_timeout", "s")):
        rospy.loginfo("teleop_keyboard: ~%s = %g %s", name, params[name], unit)

    publisher = CommandPublisher(rospy, Twist, params["repeat_rate"])
    terminal = RawTerminal(sys.stdin.fileno())
    try:
        with terminal:
            run(terminal, publisher, params, rospy)
    except EOFError as err:
        sys.stderr.write("teleop_keyboard: %s\n" % err)
        return 1
    finally:
        publisher.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
