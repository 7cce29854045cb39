#!/usr/bin/env python3
"""Every command line that README.md and doc/*.md tell a user to type runs, as documented.

The commands are read from the documents themselves, so a new document or a new command is
covered (or reported) without editing this file:
  - fenced code blocks (unlabelled, sh, bash, console): the `$ ` lines of a block that has
    them, otherwise every line whose program is one (see below); `\\` continuations joined,
    `# ...` comments dropped;
  - inline code spans: those whose program is one and that have arguments, and a lone
    path of an executable in the repository (`scripts/run_tests`);
  - a line is split at `|`, `&&`, `||`, `;`, `&` and at `scripts/with-vcan ... --` into
    simple commands; `sudo`, `while`, `do`, `then`, `if` and VAR=value in front are dropped.
A word is a program when it is on PATH (after scripts/setup), a path in the repository or in
its build (`scripts/...`, `_build/...`, `/usr/bin/...`), a launch file (`sim.launch ns:=...`,
shorthand for `roslaunch diff_drive_can sim.launch ...`), or, in an inline span, a word
followed by an option (`-x`, `--x`) or a `name:=value`, so that a documented program that is
not installed (`rosdep install --from-paths ...`) is not overlooked.

CHECKS maps each simple command (regular expression, first match) to the test that runs it:
test_every_documented_command_has_a_check fails on a command without one, naming its file and
line, and test_every_check_is_documented on a check that no document needs any more. The
checks run the commands for real, after scripts/setup, inside scripts/with-vcan (vcan0, vcan1):
  - `can0`, the real robot's bus, does not exist here: the `ip` commands run on vcan1,
    `candump`/`cansend` on vcan0; `ip link set can0 type can bitrate ...` needs a real CAN
    controller, so its syntax is checked against the installed ip's `ip link help can`;
    `roslaunch diff_drive_can base.launch can_interface:=can0 ...` is run as documented and
    must refuse to start with its documented message, there being no can0;
  - ROS commands share one roscore started here (on a port of its own);
  - `bash scripts/run_tests` is the command that runs this test; its check is that CI's
    .ci/run runs it. `rosdep install`/`catkin_make` are the README's Ubuntu/Noetic route: their
    check is that the line that gives them says so.
Where a document shows a command's output (a `$ ` line followed by output lines),
test_documented_output_matches runs the command and requires every documented output line.

Run by scripts/test_suite inside scripts/with-vcan; alone (on a kernel with vcan0/vcan1 up):
  /usr/bin/python3 -m pytest -q test/system/test_documented_commands.py
Timeouts are sized for user-mode-linux (python starts in 0.5-2 s, roscore in 20-40 s).
"""
import glob
import os
import pty
import re
import shutil
import signal
import subprocess
import tempfile
import threading
import time
import xmlrpc.client

import pytest

REPO = os.path.realpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
DEVEL_LIB = os.path.join(REPO, "_build", "ws", "devel", "lib", "diff_drive_can")
SAFE_PATH = "/usr/bin:/bin:/usr/sbin:/sbin"  # a pyenv python3 first in PATH breaks ROS
ROS_START_S = 300  # [s] roscore, roslaunch of a few nodes, first message (user-mode-linux)
COMMAND_S = 120  # [s] a short command (python start, rostopic, a tool)
DEMO_S = 900  # [s] scripts/run_demo: setup (catkin_make), model_demo, the square on vcan0

SHELL_PREFIXES = {"sudo", "while", "until", "do", "then", "if", "!", "exec", "time", "else"}
FENCE_LANGUAGES = {"", "sh", "bash", "shell", "console"}


# ------------------------------------------------------------------------------------------
# The documented commands
# ------------------------------------------------------------------------------------------
def documents():
    return [os.path.join(REPO, "README.md")] + sorted(glob.glob(os.path.join(REPO, "doc", "*.md")))


def is_program(word, inline_words=None):
    if not re.match(r"^[\w./-]", word):
        return False
    if word.startswith(("scripts/", "_build/", "/usr/bin/", "./")):
        return not word.endswith("/")
    if word.endswith(".launch"):
        return True
    if shutil.which(word, path=SAFE_PATH + ":" + os.environ.get("PATH", "")):
        return True
    if inline_words is not None and re.match(r"^[a-z][\w.+-]*$", word):
        return any(re.match(r"^--?[A-Za-z]", w) or re.match(r"^\w+:=", w)
                   for w in inline_words[1:])
    return False


def simple_commands(line):
    """The simple commands of a shell line (see the module doc)."""
    parts = []
    for segment in re.split(r"\|\||&&|\||;|(?<![>&])&(?![>&])", line):
        words = segment.split()
        if words and words[0] == "scripts/with-vcan" and "--" in words:
            cut = words.index("--")
            parts += [" ".join(words[:cut + 1]), " ".join(words[cut + 1:])]
        else:
            parts.append(segment)
    result = []
    for part in parts:
        words = part.split()
        while words and (words[0] in SHELL_PREFIXES or re.match(r"^[A-Z_][A-Z0-9_]*=", words[0])):
            words = words[1:]
        if words:
            result.append(words)
    return result


def documented_commands():
    """[(document, line number, command, output lines or None)] in document order."""
    found = []
    for doc in documents():
        name = os.path.relpath(doc, REPO)
        with open(doc) as f:
            lines = f.read().split("\n")
        i = 0
        while i < len(lines):
            fence = re.match(r"^\s*```\s*(\S*)", lines[i])
            if fence:
                start, language = i + 1, fence.group(1)
                i += 1
                while i < len(lines) and not lines[i].strip().startswith("```"):
                    i += 1
                if language in FENCE_LANGUAGES:
                    found += fenced_commands(name, start, lines[start:i])
                i += 1
                continue
            for span in re.findall(r"`([^`]+)`", lines[i]):
                words = span.split()
                if len(words) == 1 and not (words[0].startswith("scripts/")
                                            and os.access(os.path.join(REPO, words[0]), os.X_OK)
                                            and os.path.isfile(os.path.join(REPO, words[0]))):
                    continue
                for command in simple_commands(span):
                    if is_program(command[0], command):
                        found.append((name, i + 1, " ".join(command), None))
            i += 1
    return found


def fenced_commands(name, start, block):
    found = []
    prompted = any(line.startswith("$ ") for line in block)
    j = 0
    while j < len(block):
        line, number = block[j], start + j + 1
        j += 1
        if prompted and not line.startswith("$ "):
            continue
        text = line[2:] if prompted else line
        while text.endswith("\\") and j < len(block):
            text = text[:-1] + " " + block[j].strip()
            j += 1
        text = re.sub(r"(^|\s)#.*$", "", text).strip()
        output = None
        if prompted:
            output = []
            while j < len(block) and not block[j].startswith("$ "):
                output.append(block[j])
                j += 1
        for command in simple_commands(text):
            if is_program(command[0]):
                found.append((name, number, " ".join(command), output))
    return found


# ------------------------------------------------------------------------------------------
# Running things
# ------------------------------------------------------------------------------------------
def environment(**extra):
    env = dict(os.environ)
    env["PATH"] = SAFE_PATH + ":" + env.get("PATH", "")
    env["PYTHONUNBUFFERED"] = "1"  # rostopic echo into a pipe: each message as it comes
    env.update(extra)
    return env


def run(command, timeout=COMMAND_S, **kwargs):
    """Runs a shell command in the repository; (exit code, stdout + stderr)."""
    proc = subprocess.run(["bash", "-c", command], cwd=kwargs.pop("cwd", REPO),
                          env=kwargs.pop("env", environment()), stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, universal_newlines=True, timeout=timeout,
                          stdin=subprocess.DEVNULL, **kwargs)
    return proc.returncode, proc.stdout


class Background:
    """A command in its own process group whose output is collected; stopped with SIGINT."""

    def __init__(self, command, env=None, tty=False):
        self.output_ = ""
        self.lock_ = threading.Lock()
        self.tty_master_ = None
        if tty:
            self.tty_master_, slave = pty.openpty()
            io = dict(stdin=slave, stdout=slave, stderr=slave)
        else:
            io = dict(stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        self.proc_ = subprocess.Popen(["bash", "-c", "exec " + command], cwd=REPO,
                                      env=env or environment(), start_new_session=True, **io)
        if tty:
            os.close(slave)
        self.reader_ = threading.Thread(target=self._read, daemon=True)
        self.reader_.start()

    def _read(self):
        fd = self.tty_master_ if self.tty_master_ is not None else self.proc_.stdout.fileno()
        while True:
            try:
                chunk = os.read(fd, 4096)
            except OSError:  # the pty's other side closed
                break
            if not chunk:
                break
            with self.lock_:
                self.output_ += chunk.decode(errors="replace")

    def output(self):
        with self.lock_:
            return self.output_

    def wait_for(self, pattern, timeout):
        """Waits until the output matches pattern (a regex); returns the match or None."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            match = re.search(pattern, self.output(), re.M)
            if match:
                return match
            if self.proc_.poll() is not None:
                self.reader_.join(5)
                return re.search(pattern, self.output(), re.M)
            time.sleep(0.2)
        return None

    def type(self, text):
        os.write(self.tty_master_, text.encode())

    def wait(self, timeout):
        try:
            return self.proc_.wait(timeout)
        except subprocess.TimeoutExpired:
            return None

    def stop(self, timeout=60):
        if self.proc_.poll() is None:
            os.killpg(self.proc_.pid, signal.SIGINT)
            if self.wait(timeout) is None:
                os.killpg(self.proc_.pid, signal.SIGKILL)
                self.proc_.wait()
        self.reader_.join(5)
        if self.tty_master_ is not None:
            os.close(self.tty_master_)
            self.tty_master_ = None
        return self.proc_.returncode

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop()


@pytest.fixture(scope="module")
def ros():
    """A roscore of this test on a port of its own; yields the environment that reaches it."""
    port = 12000 + os.getpid() % 20000
    home = tempfile.mkdtemp(prefix="doc_commands_ros_")
    env = environment(ROS_MASTER_URI="http://localhost:%d" % port, ROS_HOSTNAME="localhost",
                      ROS_HOME=home, ROS_LOG_DIR=os.path.join(home, "log"))
    core = Background("roscore -p %d" % port, env=env)
    master = xmlrpc.client.ServerProxy(env["ROS_MASTER_URI"])
    deadline = time.monotonic() + ROS_START_S
    while True:
        try:
            master.getSystemState("/test_documented_commands")
            break
        except OSError:
            assert core.proc_.poll() is None, "roscore exited:\n" + core.output()
            assert time.monotonic() < deadline, "roscore not up:\n" + core.output()
            time.sleep(1)
    try:
        yield env
    finally:
        core.stop()
        shutil.rmtree(home, ignore_errors=True)


def master_state(env):
    return xmlrpc.client.ServerProxy(env["ROS_MASTER_URI"]).getSystemState("/test")[2]


def shown(proc):
    return "\n--- output ---\n" + proc.output()[-4000:]


# ------------------------------------------------------------------------------------------
# The checks: one per group of documented commands
# ------------------------------------------------------------------------------------------
def check_run_demo(ros):
    """bash scripts/run_demo: model_demo, the drive on vcan0 and its table (the square only, to
    keep the suite short: `pattern:=square`, a documented argument). Its first step, setup, is
    check_setup's: here --no-setup."""
    out_dir = tempfile.mkdtemp(prefix="doc_commands_demo_")
    try:
        rc, out = run("bash scripts/run_demo --no-setup pattern:=square out_dir:=%s" % out_dir,
                      timeout=DEMO_S, env=ros)
        assert rc == 0, out[-4000:]
        assert re.search(r"^\s*distance driven \(ground truth\)\s+\[m\]\s+[0-9.]+$", out, re.M), out
        assert re.search(r"^\s*final position error\s+\[m\]\s+0\.00", out, re.M), out
        assert os.path.getsize(os.path.join(out_dir, "diff_drive_can_run.png")) > 0
    finally:
        shutil.rmtree(out_dir, ignore_errors=True)


def check_run_tests():
    """bash scripts/run_tests (and CI's .ci/run, which calls it) runs the suite that
    `scripts/test_suite --list` names: that list must hold every test the repository has,
    each rostest, each gtest target and each Python test file (no test directory that the
    README's command never runs). This test itself runs inside that suite."""
    rc, out = run("bash scripts/run_tests --help")
    assert rc == 0 and "N passed, N failed" in out, out
    rc, out = run("scripts/test_suite --list /nonexistent")
    assert rc == 0, out
    listed = set(out.split())
    expected = set()
    for t in glob.glob(os.path.join(REPO, "test", "rostest", "*.test")):
        expected.add("rostest_" + os.path.basename(t)[:-len(".test")])
    for d in ("unit", "system"):
        for py in glob.glob(os.path.join(REPO, "test", d, "test_*.py")):
            expected.add(os.path.basename(py)[:-len(".py")])
    with open(os.path.join(REPO, "CMakeLists.txt")) as f:
        cmake = f.read()
    for name in re.findall(r"catkin_add_gtest\((\w+)", cmake):
        if not name.startswith("$"):
            expected.add(name)
    for block in re.findall(r"foreach\(name\s+([^)]*)\)\s*\n\s*catkin_add_gtest", cmake):
        expected.update(n for n in block.split() if not n.startswith("$"))
    missing = sorted(expected - listed)
    assert not missing, "tests the suite never runs: %s" % missing


def check_setup():
    """scripts/setup [--tests]: scripts/run_tests runs `scripts/setup --tests` on the host right
    before this suite and stops when it fails (inside user-mode-linux setup's no-op build takes
    over 15 min: make's stat calls through hostfs). Its log shows the test build done, and
    every package it lists is installed (test_python_deps checks the list itself)."""
    with open(os.path.join(REPO, "_build", "build.log")) as f:
        log = f.read()
    assert re.search(r'Running command: "make -j\d+ tests"', log), log[-2000:]
    assert re.search(r"^\[100%\] Built target tests$", log, re.M), log[-2000:]
    import test_python_deps as deps
    installed = deps.installed_packages()
    assert not [p for p in deps.setup_packages() if p not in installed]


def check_test_suite():
    """scripts/with-vcan -- scripts/test_suite DIR NAME runs the named test."""
    results = tempfile.mkdtemp(prefix="doc_commands_results_")
    try:
        rc, out = run("scripts/with-vcan -n 2 -t 600 -- scripts/test_suite %s test_teleop_keys"
                      % results, timeout=700)
        assert rc == 0, out
        assert re.search(r"^test_suite: test_teleop_keys: exit 0 after \d+ s$", out, re.M), out
        assert os.path.getsize(os.path.join(results, "test_teleop_keys.xml")) > 0
    finally:
        shutil.rmtree(results, ignore_errors=True)


def check_bench():
    """scripts/bench runs every benchmark and writes its report (its setup step is check_setup's:
    --no-setup; --quick: one short repetition, CI measures nothing; --out: not over doc/)."""
    out_dir = tempfile.mkdtemp(prefix="doc_commands_bench_")
    try:
        rc, out = run("scripts/bench --no-setup --quick --out %s" % out_dir, timeout=DEMO_S)
        assert rc == 0, out[-4000:]
        assert re.search(r"^odometry update, covariance on\s+[0-9.]+ ns", out, re.M), out
        with open(os.path.join(out_dir, "BENCHMARKS.md")) as f:
            report = f.read()
        for section in ("## Core costs", "## Accuracy", "## Twist lag and noise",
                        "## 1 kHz in the vcan guest", "## Latency next to its floor",
                        "## Tracking: feed-forward vs PI"):
            assert section in report, section
        assert re.search(r"^\| square \| PI only \| [0-9.]+ / [0-9.]+ \|", report, re.M), report
        assert os.path.isfile(os.path.join(out_dir, "bench", "tracking.png"))
    finally:
        shutil.rmtree(out_dir, ignore_errors=True)


def check_rviz_screenshot():
    """scripts/rviz_screenshot: its usage (the screenshot itself needs rviz on the host's CPUs
    and a whole demo run; display.launch is checked on its own)."""
    rc, out = run("scripts/rviz_screenshot --help")
    assert rc == 0 and "Usage: scripts/rviz_screenshot [SKIP_S] [SHOT_S]" in out, out


def check_decode_candump():
    """candump -L, cansend and decode_candump.py on vcan0, as doc/can_protocol.md shows them
    for can0: the three documented command frames are logged, decoded and checked."""
    work = tempfile.mkdtemp(prefix="doc_commands_can_")
    log = os.path.join(work, "robot.log")
    frames = ["201#DC050100", "201#00000200", "202#00000000"]
    try:
        with Background("candump -L vcan0 > %s" % log) as dump:
            time.sleep(3)  # candump has bound its socket (it prints nothing to wait for)
            for frame in frames:
                rc, out = run("cansend vcan0 " + frame)
                assert rc == 0, out
            time.sleep(2)
            assert dump.stop() == 0  # Ctrl-C, as a user ends it; the log is flushed then
        lines = open(log).read().splitlines()
        assert [line.split()[1:] for line in lines] == [["vcan0", f] for f in frames], lines
        rc, out = run("/usr/bin/python3 scripts/decode_candump.py " + log)
        assert rc == 0, out
        decoded = [line.split(None, 1)[1] for line in out.splitlines()]
        assert decoded == ["vcan0 MotorCommand_1 Voltage=1.5 V Enable=on Brake=released Counter=0",
                           "vcan0 MotorCommand_1 Voltage=0.0 V Enable=off Brake=brake Counter=0",
                           "vcan0 MotorCommand_2 Voltage=0.0 V Enable=off Brake=released Counter=0"
                           ], out
        rc, out = run("/usr/bin/python3 scripts/decode_candump.py --json " + log)
        assert rc == 0 and '"name": "MotorCommand_2"' in out, out
        rc, out = run("candump -L -n 1 vcan0 | /usr/bin/python3 scripts/decode_candump.py - &"
                      " sleep 3; cansend vcan0 202#00000000; wait", timeout=COMMAND_S)
        assert rc == 0 and "vcan0 MotorCommand_2 Voltage=0.0 V Enable=off" in out, out
        rc, out = run("/usr/bin/python3 scripts/decode_candump.py --check-dbc")
        assert rc == 0, out
    finally:
        shutil.rmtree(work, ignore_errors=True)


def check_ip_link():
    """The bus commands on vcan1 (can0 is the real robot's): down, txqueuelen, up, show."""
    rc, out = run("cat /sys/class/net/vcan1/tx_queue_len")
    assert rc == 0, out
    queue_len = int(out)
    try:
        assert run("ip link set vcan1 txqueuelen 10")[0] == 0
        rc, out = run("ip link set vcan1 down && ip link show vcan1")
        assert rc == 0 and ",UP" not in out, out
        rc, out = run("ip link set vcan1 txqueuelen 1000 && ip link set up vcan1")
        assert rc == 0, out
        rc, out = run("ip -details -statistics link show vcan1")
        assert rc == 0 and ",UP" in out and "qlen 1000" in out and "RX:" in out, out
        rc, out = run("ip -details link show vcan1")
        assert rc == 0 and "link/can" in out and "promiscuity" in out, out  # the details
    finally:
        run("ip link set vcan1 txqueuelen %d && ip link set up vcan1" % queue_len)


def check_ip_can_bitrate():
    """`ip link set can0 type can bitrate 1000000 restart-ms 100` needs a real CAN controller;
    the installed ip knows the syntax."""
    rc, out = run("ip link help can")
    usage = re.sub(r"\s+", " ", out)
    assert "bitrate BITRATE" in usage and "restart-ms TIME-MS" in usage, out


def check_vcan_create():
    """modprobe vcan, ip link add dev vcanN type vcan, ip link set vcanN up (doc/with-vcan.md).
    In the user-mode-linux guest the kernel has no /lib/modules tree (with-vcan loads its UML
    modules itself), so there the state modprobe vcan gives is checked: vcan is loaded."""
    release = os.uname().release
    if os.path.isdir(os.path.join("/lib/modules", release)):
        rc, out = run("modprobe vcan")
        assert rc == 0, "modprobe vcan: " + out
    assert os.path.isdir("/sys/module/vcan"), "the vcan module is not loaded (%s)" % release
    try:
        for command in ("ip link add dev vcan7 type vcan", "ip link set vcan7 up"):
            rc, out = run(command)
            assert rc == 0, command + ": " + out
        rc, out = run("ip link show vcan7")
        assert rc == 0 and ",UP" in out, out
    finally:
        run("ip link del vcan7")


def check_with_vcan():
    """scripts/with-vcan -- COMMAND: the command runs with vcan0..vcanN-1 and its exit code."""
    rc, out = run("scripts/with-vcan -n 2 -- ip link show vcan1", timeout=600)
    assert rc == 0 and "vcan1" in out, out
    rc, out = run("scripts/with-vcan -n 1 -- bash -c 'exit 3'", timeout=600)
    assert rc == 3, out


def check_fetch_uml_fallback():
    """scripts/fetch-uml-fallback: its usage; where the fallback is there (scripts/run_tests'
    harness tests fetch it on the host, before this suite), the one line naming it. The
    download itself needs the network, which the vcan guest does not have: test/harness
    runs it on the host."""
    rc, out = run("scripts/fetch-uml-fallback --help")
    assert rc == 0 and "Usage: scripts/fetch-uml-fallback" in out, out
    if os.path.exists(os.path.join(REPO, "_build", "uml-fallback", "fallback.env")):
        rc, out = run("scripts/fetch-uml-fallback")
        assert rc == 0, out
        assert re.search(r"^fetch-uml-fallback: user-mode-linux \S+ \(kernel [0-9.]+\) from "
                         r"http\S+ \S+, fetched \d{4}-\d\d-\d\d", out, re.M), out


def in_user_mode_linux():
    with open("/proc/cpuinfo") as f:
        text = f.read()
    return "User Mode Linux" in text or re.search(r"^model name\s*: UML", text, re.M) is not None


def check_fuzz():
    """scripts/fuzz [RUNS] and --build: its usage; on the host (scripts/run_tests runs this
    check there, before the guests) the build with clang from setup's packages and a short run
    (10^4 inputs) that finds nothing; inside user-mode-linux, where ASan cannot run, the clear
    refusal, before any build (the 10^6-input run is the closing note's and doc/faults.md's,
    24 s on the host)."""
    rc, out = run("scripts/fuzz --help")
    assert rc == 0 and "Usage: scripts/fuzz [RUNS]" in out, out
    if in_user_mode_linux():  # ASan cannot map its shadow memory there (sanitizers#856)
        rc, out = run("scripts/fuzz 10000")
        assert rc == 2 and "inside user-mode-linux" in out and "fuzz: built" not in out, out
        return
    rc, out = run("scripts/fuzz --build", timeout=600)  # clang from setup's packages
    assert rc == 0 and "fuzz: built" in out, out
    rc, out = run("scripts/fuzz 10000", timeout=600)
    assert rc == 0 and "fuzz: 10000 inputs, 0 crashes, 0 sanitizer reports" in out, out


def check_sanitize():
    """scripts/sanitize: its usage (the sanitizer build takes about 10 minutes on 2 cores; its
    result is in doc/faults.md and the closing note)."""
    rc, out = run("scripts/sanitize --help")
    assert rc == 0 and "Usage: scripts/sanitize" in out, out


def check_run_identification():
    """scripts/run_identification: its usage (the run itself starts scripts/setup and its own
    vcan guest: on the host, like run_demo's; the identification it drives is checked by
    identification_test and identification_benchmark)."""
    rc, out = run("scripts/run_identification --help")
    assert rc == 0 and "Usage: scripts/run_identification [DURATION_S]" in out, out


def launch_nodes(package, launch, *args):
    """What `roslaunch --nodes PACKAGE LAUNCH ARGS` prints, in this process (roslaunch's own
    loader: the file parses with these arguments and names these nodes), with every argument
    declared in the launch file (`<arg name=...`); a python start saved per launch file."""
    import roslaunch.config
    import roslaunch.node_args
    import roslaunch.rlutil
    path = roslaunch.rlutil.resolve_launch_arguments([package, launch])[0]
    with open(path) as f:
        declared = set(re.findall(r'<arg\s+name="(\w+)"', f.read()))
    undeclared = [a for a in args if a.split(":=")[0] not in declared]
    assert not undeclared, "%s does not declare %s" % (launch, undeclared)
    config = roslaunch.config.load_config_default([(path, list(args))], None, verbose=False)
    return roslaunch.node_args.get_node_list(config)


def check_launch_arguments():
    """identify.launch, base.launch identified:=FILE and base/sim.launch online_identification:=true
    resolve with the documented arguments (roslaunch's loader, as `roslaunch --nodes` runs it:
    the launch files parse, every argument is declared, the nodes are named)."""
    assert "/excite" in launch_nodes("diff_drive_can", "identify.launch", "sim:=true")
    assert "/excite" in launch_nodes("diff_drive_can", "identify.launch", "can_interface:=can0",
                                     "robot_model:=config/robot.yaml", "bag:=/tmp/ident.bag",
                                     "i_am_free_to_move:=true")
    work = tempfile.mkdtemp(prefix="doc_commands_identified_")
    try:
        identified = os.path.join(work, "identified.yaml")
        with open(identified, "w") as f:  # the shape identify writes (doc/identification.md)
            f.write("identified:\n  M_V: [8.2, 0.0, 0.0, 0.172]\n"
                    "  B_V: [67.7, 0.0, 0.0, 1.562]\n")
        nodes = launch_nodes("diff_drive_can", "base.launch", "identified:=" + identified)
        assert "/base_controller" in nodes, nodes
    finally:
        shutil.rmtree(work, ignore_errors=True)
    for launch in ("base.launch", "sim.launch"):  # online_identification:=true adds only it
        nodes = launch_nodes("diff_drive_can", launch, "online_identification:=true")
        assert "/identify_online" in nodes, nodes
        nodes = launch_nodes("diff_drive_can", launch)
        assert "/identify_online" not in nodes, nodes


def check_identify():
    """rosrun diff_drive_can identify: its usage names the documented options."""
    rc, out = run("rosrun diff_drive_can identify --help")
    assert rc == 0, out
    for option in ("--bag", "--model", "--output", "--plot", "--delay"):
        assert option in out, out


def check_bench_tracking():
    """bench_tracking: deterministic (simulated time), so the tracking target (feed-forward + PI at least 5x better than PI) is checked too."""
    rc, out = run(os.path.join(DEVEL_LIB, "bench_tracking") + " --robot config/robot.yaml",
                  timeout=DEMO_S)
    assert rc == 0, out[-3000:]
    assert re.search(r"^  chirp   PI only +[0-9.]+", out, re.M), out
    assert "target: PI only >= 5 x the RMS of feed-forward + PI on both wheels: met" in out, out


def check_identification_benchmark():
    """identification_benchmark: the closed loop with a 50 %-off model, then identified."""
    rc, out = run(os.path.join(DEVEL_LIB, "identification_benchmark"), timeout=DEMO_S)
    assert rc == 0, out[-3000:]
    assert "identified" in out, out


def check_wheel_model():
    """wheel_model: --help, a YAML wheel list, a URDF through rosrun (the bring-up's check)."""
    rc, out = run(os.path.join(DEVEL_LIB, "wheel_model") + " --help")
    assert rc == 0 and out.startswith("usage: wheel_model CONFIG.yaml"), out
    rc, out = run("rosrun diff_drive_can wheel_model --urdf urdf/diff_drive_can.urdf")
    assert rc == 0, out
    assert "differential drive: ok (two coaxial fixed wheels, delta_m = 2)" in out, out
    rc, out = run("rosrun diff_drive_can wheel_model config/wheel_model_diff_drive.yaml")
    assert rc == 0 and "robot: config/wheel_model_diff_drive.yaml (3 wheels)" in out, out


def check_model_demo():
    rc, out = run(os.path.join(DEVEL_LIB, "model_demo") + " config/robot.yaml 1")
    assert rc == 0 and "steady state at E = [6 6] V: v = 0.7090 m/s" in out, out


def check_base_launch_can0(ros):
    """The bring-up's base.launch on can0: here there is no can0, so base_controller must refuse
    to start with the documented message, and roslaunch end (the node is required)."""
    command = ("roslaunch diff_drive_can base.launch can_interface:=can0"
               " robot_model:=%s/config/robot.yaml urdf:=%s/urdf/diff_drive_can.urdf"
               % (REPO, REPO))
    with Background(command, env=ros) as launch:
        assert launch.wait_for(r"cannot open CAN interface 'can0'", ROS_START_S), shown(launch)
        assert launch.wait(ROS_START_S) is not None, "roslaunch did not end" + shown(launch)


def check_sim_launch(ros):
    """sim.launch on vcan0; rostopic echo /diagnostics; the odometry runs; teleop_keyboard.py in
    a terminal (a pty) drives cmd_vel and quits on Ctrl-C."""
    with Background("roslaunch diff_drive_can sim.launch", env=ros) as sim:
        rc, out = run("rostopic echo -n 1 /odom", timeout=ROS_START_S, env=ros)
        assert rc == 0 and 'child_frame_id: "base_footprint"' in out, out + shown(sim)
        rc, out = run("rostopic echo -n 1 /diagnostics", timeout=ROS_START_S, env=ros)
        assert rc == 0 and 'name: "base_controller: CAN link"' in out, out + shown(sim)
        check_teleop(ros)
        check_dynparam(ros, sim)
        assert sim.proc_.poll() is None, "sim.launch ended" + shown(sim)


def check_dynparam(ros, sim):
    """The README's dynparam set and get against the running base_controller: the set is
    accepted and get shows it in effect. (A refused set, with its WARN naming the key, is the
    rostest drive_reconfigure's: each rosrun here costs 25 s of python in user-mode-linux.)
    Deadlines of a ROS start: the first rosrun crawls the package path (90 s measured in a
    loaded user-mode-linux guest)."""
    dynparam = "rosrun dynamic_reconfigure dynparam "
    rc, out = run(dynparam + "set /base_controller linear_x_max_velocity 0.3", env=ros,
                  timeout=ROS_START_S)
    assert rc == 0 and "error" not in out, out + shown(sim)
    rc, out = run(dynparam + "get /base_controller", env=ros, timeout=ROS_START_S)
    assert rc == 0, out
    assert "'linear_x_max_velocity': 0.3," in out and "'linear_x_min_velocity': -0.6," in out, out


def check_teleop(ros):
    with Background("rosrun diff_drive_can teleop_keyboard.py", env=ros, tty=True) as teleop:
        assert teleop.wait_for(r"currently:\s+speed 0\.300 m/s", ROS_START_S), shown(teleop)
        with Background("rostopic echo /cmd_vel/linear/x", env=ros) as echo:
            deadline = time.monotonic() + ROS_START_S
            while time.monotonic() < deadline and not re.search(r"^0\.3$", echo.output(), re.M):
                teleop.type("i")  # forward, repeated like a held key
                time.sleep(0.2)
            assert re.search(r"^0\.3$", echo.output(), re.M), echo.output() + shown(teleop)
        teleop.type("\x03")
        assert teleop.wait(COMMAND_S) == 0, shown(teleop)


def check_two_robots():
    """sim.launch ns:=robot1 can_interface:=vcan0 tf_prefix:=robot1/ and robot2 on vcan1: the
    rostest two_robots (in this suite) includes sim.launch with exactly these arguments (plus
    timing overrides for user-mode-linux) and checks that the robots do not interfere; run
    here as well they would cost another ~4 min inside user-mode-linux."""
    with open(os.path.join(REPO, "test", "rostest", "two_robots.test")) as f:
        test = f.read()
    includes = re.findall(r'<include file="\$\(find diff_drive_can\)/launch/sim\.launch">(.*?)'
                          r"</include>", test, re.S)
    args = [dict(re.findall(r'<arg name="(\w+)" value="([^"]*)"/>', block)) for block in includes]
    for i in (1, 2):
        expected = {"ns": "robot%d" % i, "can_interface": "vcan%d" % (i - 1),
                    "tf_prefix": "robot%d/" % i}
        assert any(all(a.get(k) == v for k, v in expected.items()) for a in args), (expected, args)


def check_display_launch(ros):
    """display.launch: rviz (on an Xvfb screen, software GL) comes up and subscribes to the
    topics of config/diff_drive_can.rviz."""
    display = ":%d" % (50 + os.getpid() % 50)
    with Background("Xvfb %s -screen 0 1024x768x24" % display) as xvfb:
        env = dict(ros, DISPLAY=display, LIBGL_ALWAYS_SOFTWARE="1")
        with Background("roslaunch diff_drive_can display.launch", env=env) as launch:
            deadline = time.monotonic() + ROS_START_S
            subscribed = []
            while time.monotonic() < deadline and not subscribed:
                subscribed = [topic for topic, nodes in master_state(ros)[1]
                              if "/rviz" in nodes and topic == "/odom"]
                assert launch.proc_.poll() is None, "display.launch ended" + shown(launch)
                time.sleep(1)
            assert subscribed, "rviz did not subscribe to /odom" + shown(launch) + shown(xvfb)


def check_install_space():
    """catkin_make install: test_install_space.py installs the same build (catkin_make install
    is its `make install`, cmake --install here, into a temporary DESTDIR) and runs the nodes
    from that install space alone."""
    rc, out = run("/usr/bin/python3 -m pytest -q -p no:cacheprovider test/system/test_install_space.py",
                  timeout=COMMAND_S)
    assert rc == 0 and " passed" in out, out


# (regex on the simple command, check) — first match wins.
CHECKS = [
    (r"^bash scripts/run_demo\b", "run_demo"),
    (r"^roslaunch diff_drive_can demo\.launch\b", "run_demo"),
    (r"^scripts/drive_path\.py$", "run_demo"),
    (r"^(bash )?scripts/run_tests\b", "run_tests"),
    (r"^bash \.ci/run$", "run_tests"),  # CI's entry point: check_run_tests reads it
    (r"^scripts/setup\b", "setup"),
    (r"^scripts/test_suite\b", "test_suite"),
    (r"^scripts/with-vcan -- roslaunch", "with_vcan"),
    (r"^scripts/with-vcan\b", "with_vcan"),
    (r"^scripts/fetch-uml-fallback$", "fetch_uml_fallback"),
    (r"^scripts/fuzz\b", "fuzz"),
    (r"^scripts/sanitize\b", "sanitize"),
    (r"^(bash )?scripts/run_identification$", "run_identification"),
    (r"^(roslaunch diff_drive_can )?identify\.launch\b", "launch_arguments"),
    (r"^(roslaunch diff_drive_can )?base\.launch (\.\.\. )?identified:=", "launch_arguments"),
    (r"^(roslaunch diff_drive_can )?(base|sim)\.launch online_identification:=true\b",
     "launch_arguments"),
    (r"^(rosrun diff_drive_can )?identify --", "identify"),
    (r"^_build/ws/devel/lib/diff_drive_can/identification_benchmark$", "identification_benchmark"),
    (r"^_build/ws/devel/lib/diff_drive_can/bench_tracking --robot config/robot\.yaml$",
     "bench_tracking"),
    (r"^(ANCHOR_SRC=\S+ )?scripts/bench( --no-setup| --quick| --out \S+)*$", "bench"),
    (r"^scripts/rviz_screenshot$", "rviz_screenshot"),
    (r"^(/usr/bin/python3 )?scripts/decode_candump\.py\b", "decode_candump"),
    (r"^candump -L\b", "decode_candump"),
    (r"^cansend can0 [0-9A-F]{3}#[0-9A-F]*$", "decode_candump"),
    (r"^sleep [0-9.]+$", "decode_candump"),  # the loop that repeats cansend
    (r"^ip link set can0 type can bitrate \d+ restart-ms \d+$", "ip_can_bitrate"),
    (r"^ip link set (can0 (down|up|txqueuelen \d+)|up can0|… up)$", "ip_link"),
    (r"^ip -details( -statistics)? link show can0$", "ip_link"),
    (r"^modprobe vcan$", "vcan_create"),
    (r"^ip link (add dev vcan(N|\$i) type vcan|set vcan(N|\$i) up)$", "vcan_create"),
    (r"^rosrun diff_drive_can wheel_model\b", "wheel_model"),
    (r"^_build/ws/devel/lib/diff_drive_can/wheel_model\b", "wheel_model"),
    (r"^wheel_model --urdf urdf/diff_drive_can\.urdf$", "wheel_model"),
    (r"^_build/ws/devel/lib/diff_drive_can/model_demo\b", "model_demo"),
    (r"^roslaunch diff_drive_can base\.launch can_interface:=can0\b", "base_launch_can0"),
    (r"^(roslaunch diff_drive_can )?sim\.launch ns:=robot[12] can_interface:=vcan[01]"
     r" tf_prefix:=robot[12]/$", "two_robots"),
    (r"^roslaunch diff_drive_can sim\.launch$", "sim_launch"),
    (r"^rostopic echo /diagnostics$", "sim_launch"),
    (r"^rosrun diff_drive_can teleop_keyboard\.py$", "sim_launch"),
    (r"^rosrun dynamic_reconfigure dynparam (set|get) /base_controller\b", "sim_launch"),
    (r"^roslaunch diff_drive_can display\.launch$", "display_launch"),
    (r"^catkin_make install$", "install_space"),
]

# Documented commands no machine of this kind can run, with the reason; none is checked.
NOT_RUNNABLE_HERE = [
    (r"^rosdep install\b", "the Ubuntu/Noetic route: Debian 12 has no rosdep database "
     "(scripts/setup installs the same dependencies from Debian's own packages)"),
]

CHECK_FUNCTIONS = {
    "run_demo": check_run_demo, "install_space": check_install_space, "run_tests": check_run_tests, "setup": check_setup,
    "test_suite": check_test_suite, "with_vcan": check_with_vcan, "bench": check_bench,
    "rviz_screenshot": check_rviz_screenshot, "decode_candump": check_decode_candump,
    "ip_can_bitrate": check_ip_can_bitrate, "ip_link": check_ip_link,
    "vcan_create": check_vcan_create, "wheel_model": check_wheel_model,
    "model_demo": check_model_demo, "base_launch_can0": check_base_launch_can0,
    "two_robots": check_two_robots, "sim_launch": check_sim_launch,
    "display_launch": check_display_launch,
    "fetch_uml_fallback": check_fetch_uml_fallback, "fuzz": check_fuzz, "sanitize": check_sanitize,
    "run_identification": check_run_identification, "launch_arguments": check_launch_arguments,
    "identify": check_identify, "identification_benchmark": check_identification_benchmark,
    "bench_tracking": check_bench_tracking,
}


def check_of(command):
    for pattern, check in CHECKS:
        if re.search(pattern, command):
            return check
    return None


def commands_of(check):
    return [(doc, line, cmd) for doc, line, cmd, _ in documented_commands()
            if check_of(cmd) == check]


# ------------------------------------------------------------------------------------------
# The tests
# ------------------------------------------------------------------------------------------
def test_every_documented_command_has_a_check():
    commands = documented_commands()
    assert len(commands) > 20, commands  # the extraction works at all
    missing = ["%s:%d: %s" % (doc, line, cmd) for doc, line, cmd, _ in commands
               if check_of(cmd) is None
               and not any(re.search(rx, cmd) for rx, _ in NOT_RUNNABLE_HERE)]
    assert not missing, ("documented commands that no check of this test runs (add one to"
                         " CHECKS, or fix the document):\n" + "\n".join(missing))


def test_every_check_is_documented():
    used = {check_of(cmd) for _, _, cmd, _ in documented_commands()}
    assert set(CHECK_FUNCTIONS) == {check for _, check in CHECKS}
    assert not set(CHECK_FUNCTIONS) - used, "checks no document needs: %s" % (
        set(CHECK_FUNCTIONS) - used)


def test_documented_programs_come_from_setup():
    """The program of every documented command is installed, by a package that scripts/setup
    lists or one of their dependencies (the rule of test_python_deps.py)."""
    import test_python_deps as deps
    programs = {}
    for doc, line, cmd, _ in documented_commands():
        word = cmd.split()[0]
        if (any(re.search(rx, cmd) for rx, _ in NOT_RUNNABLE_HERE) or word.endswith(".launch")
                or "/" in word):
            continue  # the Ubuntu route, a launch file, a program of this repository by path
        if os.path.exists(os.path.join(DEVEL_LIB, word)):
            continue  # a program of this package by name (`wheel_model --urdf ...`)
        programs.setdefault(word, "%s:%d" % (doc, line))
    paths = {}
    for word, where in programs.items():
        path = shutil.which(word, path=SAFE_PATH)
        assert path, "%s (%s) is not installed" % (word, where)
        paths[word] = path
    owned = deps.owners(sorted(set(paths.values())))
    closure = deps.dependency_closure(deps.setup_packages(), deps.installed_packages())
    problems = ["%s (%s): %s is in %s, not among scripts/setup's packages or their dependencies"
                % (w, programs[w], p, owned.get(p)) for w, p in paths.items()
                if not set(owned.get(p, [])) & closure]
    assert not problems, "\n".join(problems)


def test_documented_output_matches():
    """A `$ command` block's output lines are what the command prints (spaces normalised)."""
    for doc, line, cmd, output in documented_commands():
        if not output:
            continue
        rc, out = run(cmd)
        assert rc == 0, "%s:%d: %s exited %d:\n%s" % (doc, line, cmd, rc, out)
        printed = {" ".join(printed_line.split()) for printed_line in out.splitlines()}
        missing = [expected for expected in output
                   if expected.strip() and " ".join(expected.split()) not in printed]
        assert not missing, "%s:%d: %s does not print:\n%s\n--- it prints ---\n%s" % (
            doc, line, cmd, "\n".join(missing), out)


@pytest.mark.parametrize("check", sorted(set(CHECK_FUNCTIONS) - {"ubuntu_only"}))
def test_check(check, request):
    function = CHECK_FUNCTIONS[check]
    if "ros" in function.__code__.co_varnames[:function.__code__.co_argcount]:
        function(request.getfixturevalue("ros"))
    else:
        function()


