#!/usr/bin/env python3
"""The running stack's timing in the vcan guest, for scripts/bench.

Runs inside scripts/with-vcan (vcan0 up, the workspace built). For each control rate it
launches bench/timing.launch (roscore, motor_sim, base_controller, odometry), waits until both
motor controllers are online, and measures with bench_bus_timing from the bus:
  - the loop: the command frames' period over SECONDS (p50/p99/max, share within +-10 %),
    the bus load, and the CPU of every node over the same window (/proc/PID/stat);
  - at the highest rate, with latency:=true, cmd_vel publish -> command frame and feedback
    frame -> /odom (>= SAMPLES each);
  - the floors: a raw SocketCAN send -> receive on vcan0 and a roscpp publish -> receive.
Writes one JSON file: {"machine": ..., "rates": [...], "latency": [...], "floors": [...]}.
The highest rate runs once more with base_controller's socket loop under SCHED_FIFO
(--fifo-priority, ~realtime_priority). The lower rates and that run take a third of
--seconds. Takes about 6 minutes with the defaults.
  - the system calls per control period of base_controller and motor_sim (strace -c for
    --syscalls seconds, in a run of its own at --syscalls-rate, 100 Hz: strace slows every
    call, and at 1 kHz the traced loop would fall behind and batch more frames per period;
    the feedback comes at its own 200 Hz whatever the control rate).
Usage: guest_timing.py OUT.json [--rates 100,500,1000] [--seconds 60] [--samples 10000]
                                [--fifo-priority 50] [--syscalls 10] [--syscalls-rate 100]
"""
import argparse
import json
import os
import platform
import signal
import subprocess
import sys
import time

REPO = os.path.realpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
LIB = os.path.join(REPO, "_build", "ws", "devel", "lib", "diff_drive_can")
TOOL = os.path.join(LIB, "bench_bus_timing")
LAUNCH = os.path.join(REPO, "bench", "timing.launch")
NODES = ["base_controller", "motor_sim", "odometry", "rosmaster", "rosout", "bench_bus_timing"]
START_S = 120  # [s] roslaunch until both controllers are online (user-mode-linux)


def pids_of(name):
    """PIDs whose command line's program (or the script python runs) is `name`."""
    found = []
    for pid in os.listdir("/proc"):
        if not pid.isdigit():
            continue
        try:
            with open("/proc/%s/cmdline" % pid, "rb") as f:
                argv = [a.decode(errors="replace") for a in f.read().split(b"\0") if a]
        except OSError:
            continue
        if any(os.path.basename(a) == name for a in argv[:2]):
            found.append(int(pid))
    return found


def cpu_seconds(pid):
    """utime + stime of a process [s]."""
    with open("/proc/%d/stat" % pid) as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def cpu_snapshot():
    snap = {}
    for name in NODES:
        total = 0.0
        for pid in pids_of(name):
            try:
                total += cpu_seconds(pid)
            except OSError:
                pass
        snap[name] = total
    return snap


def run_tool(*args, timeout):
    """bench_bus_timing's JSON lines, as dicts."""
    out = subprocess.run([TOOL] + list(args), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         timeout=timeout, text=True)
    results = [json.loads(l) for l in out.stdout.splitlines() if l.startswith("{")]
    if out.returncode != 0 or not results:
        sys.stderr.write(out.stderr[-2000:])
        raise RuntimeError("bench_bus_timing %s failed (exit %d)" % (args[0], out.returncode))
    return results


class Stack:
    """roslaunch of bench/timing.launch, up until both motor controllers are online."""

    def __init__(self, **args):
        self.log = open("/tmp/guest_timing_roslaunch.log", "w")
        argv = ["roslaunch", LAUNCH] + ["%s:=%s" % kv for kv in args.items()]
        env = dict(os.environ, ROSCONSOLE_STDOUT_LINE_BUFFERED="1")  # the log, as it happens
        self.proc = subprocess.Popen(argv, stdout=self.log, stderr=subprocess.STDOUT, env=env,
                                     start_new_session=True)
        deadline = time.time() + START_S
        while time.time() < deadline:
            with open(self.log.name) as f:
                text = f.read()
            if "both motor controllers online" in text:
                time.sleep(2.0)  # the loop settled, the odometry node up
                return
            if self.proc.poll() is not None:
                break
            time.sleep(0.5)
        self.stop()
        with open(self.log.name) as f:
            sys.stderr.write(f.read()[-3000:])
        raise RuntimeError("timing.launch %s did not come up" % args)

    def stop(self):
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGINT)
            try:
                self.proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait()
        self.log.close()


def measure_rate(rate, seconds, realtime_priority):
    stack = Stack(control_rate=rate, realtime_priority=realtime_priority)
    try:
        before, t0 = cpu_snapshot(), time.time()
        result = run_tool("loop", "--seconds", str(seconds), "--period", str(1.0 / rate),
                          timeout=seconds + 60)[0]
        after, t1 = cpu_snapshot(), time.time()
        result["control_rate"] = rate
        result["cpu_percent"] = {n: round(100.0 * (after[n] - before[n]) / (t1 - t0), 1)
                                 for n in NODES}
        return result
    finally:
        stack.stop()


def strace_counts(path):
    """{syscall: calls} from the table `strace -c -o path` writes."""
    counts = {}
    with open(path) as f:
        for line in f:
            fields = line.split()
            # % time, seconds, usecs/call, calls, [errors,] syscall
            if len(fields) >= 5 and fields[-1] != "total" and fields[3].isdigit():
                counts[fields[-1]] = int(fields[3])
    return counts


def measure_syscalls(rate, seconds):
    """System calls per control period of base_controller (all its threads) and of motor_sim,
    counted by `strace -c -f` attached for `seconds` while the stack runs at `rate`. strace
    slows what it traces: the traced loop runs fewer periods than `rate` asks and handles more
    feedback frames in each, so compare counts only between runs traced the same way."""
    stack = Stack(control_rate=rate)
    try:
        result = {"control_rate": rate, "seconds": seconds}
        tracers = []
        for name in ("base_controller", "motor_sim"):
            pid = pids_of(name)[0]
            out = "/tmp/guest_timing_strace_%s.txt" % name
            tracers.append((name, out, subprocess.Popen(
                ["strace", "-c", "-f", "-p", str(pid), "-o", out],
                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)))
        time.sleep(seconds)
        counts = {}
        for name, out, proc in tracers:
            proc.send_signal(signal.SIGINT)
            proc.wait(timeout=60)
            counts[name] = strace_counts(out)
        # The periods the loop ran while traced: one command write per period (sendmmsg of the
        # pair; before it, two write()s of a frame each).
        base = counts["base_controller"]
        periods = base.get("sendmmsg") or base.get("write", 0) / 2.0
        result["periods"] = periods
        for name, c in counts.items():
            result[name] = {"per_period": round(sum(c.values()) / max(periods, 1), 2),
                            "top": {k: round(v / max(periods, 1), 2) for k, v in
                                    sorted(c.items(), key=lambda kv: -kv[1])[:8]}}
        return result
    finally:
        stack.stop()


def measure_latency(rate, samples, realtime_priority):
    stack = Stack(control_rate=rate, realtime_priority=realtime_priority, latency="true")
    try:
        results = run_tool("latency", "--samples", str(samples), timeout=samples * 0.05 + 120)
        for r in results:
            r["control_rate"] = rate
        return results
    finally:
        stack.stop()


def measure_floors(samples):
    floors = run_tool("can_floor", "--samples", str(samples), timeout=samples * 0.01 + 120)
    core = subprocess.Popen(["roscore", "-p", "11411"], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    env_uri = "http://localhost:11411"
    os.environ["ROS_MASTER_URI"] = env_uri
    pub = None
    try:
        time.sleep(5.0)
        pub_rate = 500.0
        pub = subprocess.Popen([TOOL, "ros_floor_pub", "--rate", str(pub_rate)],
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        floors += run_tool("ros_floor", "--samples", str(samples), "--rate", str(pub_rate),
                           timeout=samples / pub_rate * 3 + 120)
    finally:
        if pub is not None:
            pub.terminate()
            pub.wait()
        os.killpg(core.pid, signal.SIGINT)
        core.wait()
    return floors


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out")
    ap.add_argument("--rates", default="100,500,1000")
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--samples", type=int, default=10000)
    ap.add_argument("--fifo-priority", type=int, default=50,
                    help="one more run at the highest rate with ~realtime_priority (0: none)")
    ap.add_argument("--syscalls", type=float, default=10.0,
                    help="seconds of strace -c: system calls per period (0: none)")
    ap.add_argument("--syscalls-rate", type=float, default=100.0,
                    help="control rate of the strace run [Hz]: low enough that the traced loop "
                         "still keeps it (strace slows every system call)")
    a = ap.parse_args()
    rates = [float(r) for r in a.rates.split(",")]
    report = {"kernel": platform.release(), "cpus": os.cpu_count(), "seconds": a.seconds,
              "rates": [], "latency": [], "floors": []}
    # The highest rate for --seconds (the 1 kHz target is over 60 s), the others and the
    # SCHED_FIFO run for a third of it: scripts/bench stays under 15 minutes.
    short = max(a.seconds / 3, min(a.seconds, 5.0))
    runs = [(rate, 0, a.seconds if rate == rates[-1] else short) for rate in rates]
    if a.fifo_priority > 0:
        runs.append((rates[-1], a.fifo_priority, short))
    for rate, priority, seconds in runs:
        print("guest_timing: loop at %g Hz for %g s, realtime_priority %d"
              % (rate, seconds, priority), flush=True)
        result = measure_rate(rate, seconds, priority)
        result["seconds"] = seconds
        result["realtime_priority"] = priority
        report["rates"].append(result)
        print("  " + json.dumps(result), flush=True)
    if a.syscalls > 0:
        print("guest_timing: system calls per period at %g Hz (strace -c, %g s)"
              % (a.syscalls_rate, a.syscalls), flush=True)
        report["syscalls"] = measure_syscalls(a.syscalls_rate, a.syscalls)
        print("  " + json.dumps(report["syscalls"]), flush=True)
    print("guest_timing: latency at %g Hz, %d samples" % (rates[-1], a.samples), flush=True)
    report["latency"] = measure_latency(rates[-1], a.samples, 0)
    print("guest_timing: floors, %d samples" % a.samples, flush=True)
    report["floors"] = measure_floors(a.samples)
    for r in report["latency"] + report["floors"]:
        print("  " + json.dumps(r), flush=True)
    with open(a.out, "w") as f:
        json.dump(report, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
