#!/usr/bin/env python3
"""Scripted drive of the demo: a 1 m square and a figure eight, then odometry vs ground truth.

The node waits for `odom` and `ground_truth` (nav_msgs/Odometry) and a subscriber on `cmd_vel`,
then drives through `cmd_vel` (geometry_msgs/Twist, 50 Hz):
  square   4 × (straight ~side at ~linear_speed, turn +90° in place at ~angular_speed); each
           segment ends on odometry feedback, the speed ramps down near its end
           (speed = gain·remaining, clipped to [minimum, maximum]);
  figure8  two full circles of ~radius in opposite directions, v = ~linear_speed,
           ω = ±v/R for 2πR/v each, time-based;
each pattern is followed by a 1 s stop. Every odom and ground_truth message is recorded; at the
end the node writes ~csv (source,t,x,y,theta,v,w in s, m, rad, m/s, rad/s) and ~png (both
trajectories) and prints a table: distance driven (ground-truth path length), final and max
position error and final heading error of the odometry. Both trajectories are expressed
relative to their own first pose before they are compared; samples are paired by nearest
time stamp.

Parameters (private):
  ~pattern        "square,figure8" (default), "square" or "figure8", run in the order given
  ~linear_speed   [m/s]   0.3    max speed of the straights, speed of the circles
  ~angular_speed  [rad/s] 1.0    max speed of the turns
  ~side           [m]     1.0    side of the square
  ~radius         [m]     0.5    radius of the figure-eight circles
  ~wait_timeout   [s]     60     for the topics to appear
  ~csv            path    /tmp/diff_drive_can_run.csv
  ~png            path    /tmp/diff_drive_can_run.png

Exit status: 0 on success, 1 on an error (missing topic, bad parameter, a segment that does not
finish, odometry that stops), 130 when interrupted by Ctrl-C, SIGINT or SIGTERM (the robot is
stopped and what was recorded is still written).

As a module (plot_run.py uses it) the segment logic, the error computation, CSV and plotting
are plain functions and classes without ROS; rospy is only imported by main().
"""
import bisect
import collections
import csv
import math
import signal
import sys
import threading
import time

CONTROL_RATE = 50.0  # [Hz] cmd_vel publication rate
PAUSE_AFTER_PATTERN = 1.0  # [s] standstill after each pattern
MIN_LINEAR_SPEED = 0.05  # [m/s] lowest commanded speed of a straight before its end
MIN_ANGULAR_SPEED = 0.1  # [rad/s] lowest commanded speed of a turn before its end
LINEAR_SLOWDOWN_GAIN = 1.5  # [1/s] straight speed = gain · remaining distance (0.2 m ramp)
ANGULAR_SLOWDOWN_GAIN = 2.0  # [1/s] turn speed = gain · remaining angle (0.5 rad ramp at 1 rad/s)
DISTANCE_TOLERANCE = 0.002  # [m] a straight ends when less than this remains
HEADING_TOLERANCE = math.radians(0.3)  # [rad] a turn ends when less than this remains
SEGMENT_TIMEOUT_FACTOR = 3.0  # a feedback segment fails after factor · nominal duration + margin
SEGMENT_TIMEOUT_MARGIN = 5.0  # [s]
ODOM_STALE_LIMIT = 1.0  # [s] the drive stops with an error when odometry is older than this
PATTERNS = ("square", "figure8")
SOURCES = ("odom", "ground_truth")
CSV_COLUMNS = ("source", "t", "x", "y", "theta", "v", "w")

# One recorded message: t [s], x, y [m], theta [rad], v [m/s], w [rad/s].
Sample = collections.namedtuple("Sample", "t x y theta v w")
# A planar pose: x, y [m], theta [rad].
Pose = collections.namedtuple("Pose", "x y theta")


# ---------------------------------------------------------------------------------------------
# Planar geometry
# ---------------------------------------------------------------------------------------------

def wrap_angle(angle):
    """angle [rad] wrapped to [-π, π)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def yaw_from_quaternion(x, y, z, w):
    """Heading θ [rad] about z of the unit quaternion (x, y, z, w)."""
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def compose(a, b):
    """a ⊕ b: pose b, given in the frame of pose a, expressed in a's parent frame."""
    c, s = math.cos(a.theta), math.sin(a.theta)
    return Pose(a.x + c * b.x - s * b.y, a.y + s * b.x + c * b.y, wrap_angle(a.theta + b.theta))


def inverse(a):
    """⊖a, so that compose(inverse(a), a) is the identity."""
    c, s = math.cos(a.theta), math.sin(a.theta)
    return Pose(-c * a.x - s * a.y, s * a.x - c * a.y, wrap_angle(-a.theta))


def pose_of(sample):
    return Pose(sample.x, sample.y, sample.theta)


def relative_to_first(samples):
    """The samples with their poses expressed in the frame of the first sample's pose
    (p'ᵢ = ⊖p₀ ⊕ pᵢ); t, v and ω (body-frame quantities) are unchanged."""
    if not samples:
        return []
    origin = inverse(pose_of(samples[0]))
    out = []
    for s in samples:
        p = compose(origin, pose_of(s))
        out.append(Sample(s.t, p.x, p.y, p.theta, s.v, s.w))
    return out


# ---------------------------------------------------------------------------------------------
# Segments: pure state machines, step(t [s], odometry pose) → (v [m/s], ω [rad/s], done)
# ---------------------------------------------------------------------------------------------

def ramp_speed(remaining, maximum, minimum, gain):
    """Speed for a segment with `remaining` (≥ 0) to go: gain·remaining clipped to
    [minimum, maximum], so the robot slows down near the end without stalling."""
    return min(maximum, max(minimum, gain * remaining))


class Straight:
    """Drive `distance` [m] (> 0) straight ahead at up to `v_max` [m/s], measured by odometry
    as the progress along the heading the segment started with."""

    def __init__(self, distance, v_max):
        self.distance_ = distance  # [m]
        self.v_max_ = v_max  # [m/s]
        self.start_ = None
        self.progress_ = 0.0  # [m]

    def describe(self):
        return "straight %.3f m" % self.distance_

    def nominal_duration(self):
        return self.distance_ / self.v_max_  # [s]

    def achieved(self):
        return "%.4f m" % self.progress_

    def step(self, t, pose):
        if self.start_ is None:
            self.start_ = pose
        c, s = math.cos(self.start_.theta), math.sin(self.start_.theta)
        self.progress_ = c * (pose.x - self.start_.x) + s * (pose.y - self.start_.y)
        remaining = self.distance_ - self.progress_  # [m]
        if remaining <= DISTANCE_TOLERANCE:
            return 0.0, 0.0, True
        v = ramp_speed(remaining, self.v_max_, MIN_LINEAR_SPEED, LINEAR_SLOWDOWN_GAIN)
        return v, 0.0, False


class Turn:
    """Turn in place by `angle` [rad] (sign = direction) at up to `w_max` [rad/s], measured by
    odometry as the sum of the wrapped heading increments."""

    def __init__(self, angle, w_max):
        self.angle_ = angle  # [rad]
        self.w_max_ = w_max  # [rad/s]
        self.last_theta_ = None  # [rad]
        self.turned_ = 0.0  # [rad]

    def describe(self):
        return "turn %+.1f deg" % math.degrees(self.angle_)

    def nominal_duration(self):
        return abs(self.angle_) / self.w_max_  # [s]

    def achieved(self):
        return "%+.2f deg" % math.degrees(self.turned_)

    def step(self, t, pose):
        if self.last_theta_ is not None:
            self.turned_ += wrap_angle(pose.theta - self.last_theta_)
        self.last_theta_ = pose.theta
        direction = 1.0 if self.angle_ >= 0.0 else -1.0
        remaining = abs(self.angle_) - direction * self.turned_  # [rad]
        if remaining <= HEADING_TOLERANCE:
            return 0.0, 0.0, True
        w = ramp_speed(remaining, self.w_max_, MIN_ANGULAR_SPEED, ANGULAR_SLOWDOWN_GAIN)
        return 0.0, direction * w, False


class Timed:
    """Command (v [m/s], ω [rad/s]) for `duration` [s] of time, open loop."""

    def __init__(self, v, w, duration, label):
        self.v_, self.w_, self.duration_ = v, w, duration
        self.label_ = label
        self.t0_ = None  # [s]
        self.elapsed_ = 0.0  # [s]

    def describe(self):
        return "%s: v %.3f m/s, w %+.3f rad/s for %.2f s" % (
            self.label_, self.v_, self.w_, self.duration_)

    def nominal_duration(self):
        return self.duration_

    def achieved(self):
        return "%.2f s" % self.elapsed_

    def step(self, t, pose):
        if self.t0_ is None:
            self.t0_ = t
        self.elapsed_ = t - self.t0_
        if self.elapsed_ >= self.duration_:
            return 0.0, 0.0, True
        return self.v_, self.w_, False


def parse_pattern(text):
    """"square,figure8" → ["square", "figure8"]; raises ValueError on an unknown name."""
    names = [n.strip() for n in str(text).split(",") if n.strip()]
    if not names:
        raise ValueError("~pattern is empty; use one of %s or \"square,figure8\"" % (PATTERNS,))
    for n in names:
        if n not in PATTERNS:
            raise ValueError("~pattern: unknown pattern %r; known: %s" % (n, ", ".join(PATTERNS)))
    return names


def build_plan(patterns, linear_speed, angular_speed, side, radius):
    """The list of segments for the patterns (names from parse_pattern).

    linear_speed [m/s], angular_speed [rad/s], side [m], radius [m]. The figure eight is two
    circles, first counter-clockwise (ω = +v/R) then clockwise, each lasting 2πR/v.
    """
    plan = []
    for name in patterns:
        if name == "square":
            for _ in range(4):
                plan.append(Straight(side, linear_speed))
                plan.append(Turn(math.pi / 2.0, angular_speed))
        elif name == "figure8":
            w = linear_speed / radius  # [rad/s]
            duration = 2.0 * math.pi * radius / linear_speed  # [s]
            plan.append(Timed(linear_speed, w, duration, "circle left"))
            plan.append(Timed(linear_speed, -w, duration, "circle right"))
        plan.append(Timed(0.0, 0.0, PAUSE_AFTER_PATTERN, "stop"))
    return plan


def segment_timeout(segment):
    """[s] after which a segment counts as failed."""
    if isinstance(segment, Timed):
        return segment.nominal_duration() + SEGMENT_TIMEOUT_MARGIN
    return SEGMENT_TIMEOUT_FACTOR * segment.nominal_duration() + SEGMENT_TIMEOUT_MARGIN


# ---------------------------------------------------------------------------------------------
# Error computation
# ---------------------------------------------------------------------------------------------

def path_length(samples):
    """Length [m] of the polyline through the sample positions."""
    return sum(math.hypot(b.x - a.x, b.y - a.y) for a, b in zip(samples, samples[1:]))


def nearest(samples, times, t):
    """The sample whose time is nearest to t [s]; `times` is the sorted list of sample times."""
    i = bisect.bisect_left(times, t)
    if i == 0:
        return samples[0]
    if i == len(samples):
        return samples[-1]
    before, after = samples[i - 1], samples[i]
    return before if t - before.t <= after.t - t else after


def position_errors(odom, truth):
    """[(t [s], |p_odom − p_truth| [m])] for each odometry sample paired with the ground-truth
    sample nearest in time. Both lists relative to their first pose, sorted by time."""
    times = [s.t for s in truth]
    out = []
    for o in odom:
        g = nearest(truth, times, o.t)
        out.append((o.t, math.hypot(o.x - g.x, o.y - g.y)))
    return out


def compare(odom_raw, truth_raw):
    """Odometry against ground truth; both lists of Sample as recorded (any frames).

    Returns a dict: samples_odom, samples_truth, duration [s], distance [m] (ground-truth path
    length), final_position_error [m], final_heading_error [deg] (odometry − truth, wrapped),
    max_position_error [m] and max_error_time [s since the first odometry sample], plus the
    relative trajectories odom, truth and the error series errors [(t [s], e [m])]. Raises
    ValueError when a list is empty.
    """
    if not odom_raw:
        raise ValueError("no odom samples recorded")
    if not truth_raw:
        raise ValueError("no ground_truth samples recorded")
    odom = relative_to_first(sorted(odom_raw, key=lambda s: s.t))
    truth = relative_to_first(sorted(truth_raw, key=lambda s: s.t))
    errors = position_errors(odom, truth)
    last = odom[-1]
    last_truth = nearest(truth, [s.t for s in truth], last.t)
    t_max, e_max = max(errors, key=lambda te: te[1])
    return {
        "samples_odom": len(odom),
        "samples_truth": len(truth),
        "duration": last.t - odom[0].t,
        "distance": path_length(truth),
        "final_position_error": math.hypot(last.x - last_truth.x, last.y - last_truth.y),
        "final_heading_error": math.degrees(wrap_angle(last.theta - last_truth.theta)),
        "max_position_error": e_max,
        "max_error_time": t_max - odom[0].t,
        "odom": odom,
        "truth": truth,
        "errors": errors,
    }


def format_table(summary):
    """The result table printed at the end of a run (and by plot_run.py)."""
    rows = [
        ("samples (odom / ground_truth)", "",
         "%d / %d" % (summary["samples_odom"], summary["samples_truth"])),
        ("duration", "[s]", "%.2f" % summary["duration"]),
        ("distance driven (ground truth)", "[m]", "%.3f" % summary["distance"]),
        ("final position error", "[m]", "%.4f" % summary["final_position_error"]),
        ("final heading error", "[deg]", "%+.3f" % summary["final_heading_error"]),
        ("max position error", "[m]", "%.4f  (at t = %.2f s)" % (
            summary["max_position_error"], summary["max_error_time"])),
    ]
    lines = ["odometry vs ground truth (each relative to its first pose)"]
    for name, unit, value in rows:
        lines.append("  %-31s %-6s %s" % (name, unit, value))
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------
# CSV and plot
# ---------------------------------------------------------------------------------------------

def write_csv(path, odom, truth):
    """Writes the recorded samples: header source,t,x,y,theta,v,w; units s, m, rad, m/s, rad/s."""
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(CSV_COLUMNS)
        for source, samples in (("odom", odom), ("ground_truth", truth)):
            for s in samples:
                writer.writerow([source, "%.6f" % s.t] + ["%.6f" % v for v in s[1:]])


def read_csv(path):
    """(odom, truth) lists of Sample from a CSV written by write_csv; raises ValueError naming
    the file and line of a malformed row, OSError when the file cannot be read."""
    data = {name: [] for name in SOURCES}
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader, None)
        if header is None or tuple(h.strip() for h in header) != CSV_COLUMNS:
            raise ValueError("%s:1: expected the header %s, got %s"
                             % (path, ",".join(CSV_COLUMNS), ",".join(header or [])))
        for row in reader:
            line = reader.line_num
            if not row:
                continue
            if len(row) != len(CSV_COLUMNS):
                raise ValueError("%s:%d: expected %d columns, got %d"
                                 % (path, line, len(CSV_COLUMNS), len(row)))
            source = row[0].strip()
            if source not in data:
                raise ValueError("%s:%d: unknown source %r (expected %s)"
                                 % (path, line, source, " or ".join(SOURCES)))
            try:
                values = [float(v) for v in row[1:]]
            except ValueError as err:
                raise ValueError("%s:%d: %s" % (path, line, err))
            data[source].append(Sample(*values))
    return data["odom"], data["ground_truth"]


def plot(summary, png_path, title="diff_drive_can run"):
    """Writes a PNG: both trajectories (equal axes) above the position error over time."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    odom, truth, errors = summary["odom"], summary["truth"], summary["errors"]
    fig, (ax, ax_err) = plt.subplots(2, 1, figsize=(8, 10), gridspec_kw={"height_ratios": [3, 1]})
    ax.plot([s.x for s in truth], [s.y for s in truth], "-", color="tab:green", lw=2.5,
            alpha=0.7, label="ground truth")
    ax.plot([s.x for s in odom], [s.y for s in odom], "--", color="tab:blue", lw=1.5,
            label="odometry")
    ax.plot(truth[-1].x, truth[-1].y, "o", color="tab:green", label="end, ground truth")
    ax.plot(odom[-1].x, odom[-1].y, "x", color="tab:blue", ms=9, label="end, odometry")
    ax.plot(0.0, 0.0, "k+", ms=12, label="start")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.4)
    ax.legend(loc="best", fontsize="small")
    ax.set_title("%s: odometry vs ground truth\n"
                 "distance %.2f m, final error %.4f m / %+.2f°, max error %.4f m"
                 % (title, summary["distance"], summary["final_position_error"],
                    summary["final_heading_error"], summary["max_position_error"]))
    t0 = odom[0].t
    ax_err.plot([t - t0 for t, _ in errors], [e for _, e in errors], color="tab:red")
    ax_err.set_xlabel("t [s]")
    ax_err.set_ylabel("position error [m]")
    ax_err.grid(True, alpha=0.4)
    fig.tight_layout()
    fig.savefig(png_path, dpi=100)
    plt.close(fig)


# ---------------------------------------------------------------------------------------------
# ROS node
# ---------------------------------------------------------------------------------------------

class Recorder:
    """Keeps every Odometry message of one topic as a Sample, and the latest pose."""

    def __init__(self, rospy, name):
        self.rospy_ = rospy
        self.name_ = name
        self.lock_ = threading.Lock()
        self.samples_ = []
        self.frame_ = None
        self.received_ = None  # [s] ROS time of the latest message

    def callback(self, msg):
        stamp = msg.header.stamp.to_sec()
        now = self.rospy_.get_time()
        p, q = msg.pose.pose.position, msg.pose.pose.orientation
        sample = Sample(stamp if stamp > 0.0 else now, p.x, p.y,
                        yaw_from_quaternion(q.x, q.y, q.z, q.w),
                        msg.twist.twist.linear.x, msg.twist.twist.angular.z)
        with self.lock_:
            if self.frame_ is None:
                self.frame_ = (msg.header.frame_id, msg.child_frame_id)
            self.samples_.append(sample)
            self.received_ = now

    def count(self):
        with self.lock_:
            return len(self.samples_)

    def frames(self):
        with self.lock_:
            return self.frame_

    def latest(self):
        """(pose, ROS receive time [s]) of the latest message, or (None, None)."""
        with self.lock_:
            if not self.samples_:
                return None, None
            return pose_of(self.samples_[-1]), self.received_

    def samples(self):
        with self.lock_:
            return list(self.samples_)


class DriveError(Exception):
    pass


def read_params(rospy):
    """The private parameters, checked; raises ValueError naming a bad one."""
    p = {
        "pattern": parse_pattern(rospy.get_param("~pattern", "square,figure8")),
        "linear_speed": float(rospy.get_param("~linear_speed", 0.3)),  # [m/s]
        "angular_speed": float(rospy.get_param("~angular_speed", 1.0)),  # [rad/s]
        "side": float(rospy.get_param("~side", 1.0)),  # [m]
        "radius": float(rospy.get_param("~radius", 0.5)),  # [m]
        "wait_timeout": float(rospy.get_param("~wait_timeout", 60.0)),  # [s]
        "csv": str(rospy.get_param("~csv", "/tmp/diff_drive_can_run.csv")),
        "png": str(rospy.get_param("~png", "/tmp/diff_drive_can_run.png")),
    }
    for name in ("linear_speed", "angular_speed", "side", "radius", "wait_timeout"):
        if not p[name] > 0.0:
            raise ValueError("~%s must be > 0, got %g" % (name, p[name]))
    if p["linear_speed"] < MIN_LINEAR_SPEED:
        raise ValueError("~linear_speed must be >= %g m/s, got %g"
                         % (MIN_LINEAR_SPEED, p["linear_speed"]))
    if p["angular_speed"] < MIN_ANGULAR_SPEED:
        raise ValueError("~angular_speed must be >= %g rad/s, got %g"
                         % (MIN_ANGULAR_SPEED, p["angular_speed"]))
    return p


def wait_for_topics(rospy, recorders, publisher, timeout):
    """Waits (wall clock, timeout [s]) for a message on each recorder's topic and a subscriber
    on cmd_vel; returns the list of what is missing (empty when all is there)."""
    deadline = time.monotonic() + timeout
    while True:
        missing = ["no message on %s" % r.name_ for r in recorders if r.count() == 0]
        if publisher.get_num_connections() == 0:
            missing.append("no subscriber on %s" % publisher.resolved_name)
        if not missing or time.monotonic() >= deadline or rospy.is_shutdown():
            return missing
        time.sleep(0.05)


def drive(rospy, plan, odom, send):
    """Runs the segments on odometry feedback; send(v, ω) publishes. Raises DriveError."""
    rate = rospy.Rate(CONTROL_RATE)
    for index, segment in enumerate(plan):
        rospy.loginfo("drive_path: segment %d/%d: %s", index + 1, len(plan), segment.describe())
        t_start = rospy.get_time()
        limit = segment_timeout(segment)  # [s]
        while True:
            t = rospy.get_time()
            pose, received = odom.latest()
            if t - received > ODOM_STALE_LIMIT:
                raise DriveError("no odometry on %s for %.1f s (during %s)"
                                 % (odom.name_, t - received, segment.describe()))
            if t - t_start > limit:
                raise DriveError("%s did not finish within %.1f s (reached %s by odometry)"
                                 % (segment.describe(), limit, segment.achieved()))
            v, w, done = segment.step(t, pose)
            if done:
                break
            send(v, w)
            rate.sleep()
        rospy.loginfo("drive_path: done in %.2f s, reached %s", rospy.get_time() - t_start,
                      segment.achieved())
    send(0.0, 0.0)


def finish(odom, truth, params):
    """Writes the CSV and the PNG and prints the table; returns True on success."""
    odom_samples, truth_samples = odom.samples(), truth.samples()
    try:
        write_csv(params["csv"], odom_samples, truth_samples)
        print("drive_path: wrote %s (%d odom, %d ground_truth samples)"
              % (params["csv"], len(odom_samples), len(truth_samples)))
    except OSError as err:
        sys.stderr.write("drive_path: cannot write ~csv %s: %s\n" % (params["csv"], err))
        return False
    try:
        summary = compare(odom_samples, truth_samples)
    except ValueError as err:
        sys.stderr.write("drive_path: cannot compare: %s\n" % err)
        return False
    try:
        plot(summary, params["png"])
        print("drive_path: wrote %s" % params["png"])
    except (OSError, ValueError) as err:
        sys.stderr.write("drive_path: cannot write ~png %s: %s\n" % (params["png"], err))
        return False
    print(format_table(summary))
    return True


def _raise_interrupt(signum, frame):
    raise KeyboardInterrupt("signal %d" % signum)


def main():
    import rospy
    from geometry_msgs.msg import Twist
    from nav_msgs.msg import Odometry

    # Ctrl-C (and roslaunch's SIGINT, or SIGTERM) raise KeyboardInterrupt here instead of shutting
    # rospy down, so the robot can still be stopped and the recording saved.
    rospy.init_node("drive_path", disable_signals=True)
    signal.signal(signal.SIGTERM, _raise_interrupt)
    try:
        params = read_params(rospy)
    except (ValueError, TypeError) as err:
        sys.stderr.write("drive_path: bad parameter: %s\n" % err)
        return 1
    for name, unit in (("pattern", ""), ("linear_speed", "m/s"), ("angular_speed", "rad/s"),
                       ("side", "m"), ("radius", "m"), ("wait_timeout", "s"), ("csv", ""),
                       ("png", "")):
        value = ",".join(params[name]) if name == "pattern" else params[name]
        rospy.loginfo("drive_path: ~%s = %s %s", name, value, unit)

    odom = Recorder(rospy, rospy.resolve_name("odom"))
    truth = Recorder(rospy, rospy.resolve_name("ground_truth"))
    subscribers = [rospy.Subscriber("odom", Odometry, odom.callback, queue_size=100),
                   rospy.Subscriber("ground_truth", Odometry, truth.callback, queue_size=100)]
    publisher = rospy.Publisher("cmd_vel", Twist, queue_size=1)

    def send(v, w):
        msg = Twist()
        msg.linear.x = v
        msg.angular.z = w
        publisher.publish(msg)

    status = 0
    try:
        missing = wait_for_topics(rospy, [odom, truth], publisher, params["wait_timeout"])
        if missing:
            sys.stderr.write("drive_path: after %.0f s: %s\n"
                             % (params["wait_timeout"], "; ".join(missing)))
            return 1
        for r in (odom, truth):
            rospy.loginfo("drive_path: %s: frame %s, child frame %s", r.name_, *r.frames())
        plan = build_plan(params["pattern"], params["linear_speed"], params["angular_speed"],
                          params["side"], params["radius"])
        drive(rospy, plan, odom, send)
    except DriveError as err:
        send(0.0, 0.0)
        sys.stderr.write("drive_path: %s; robot stopped\n" % err)
        status = 1
    except KeyboardInterrupt:
        send(0.0, 0.0)
        sys.stderr.write("drive_path: interrupted; robot stopped\n")
        status = 130
    except rospy.ROSInterruptException:
        sys.stderr.write("drive_path: ROS shut down during the drive\n")
        status = 1
    for s in subscribers:
        s.unregister()
    if not finish(odom, truth, params):
        status = status or 1
    rospy.signal_shutdown("done")
    return status


if __name__ == "__main__":
    sys.exit(main())
