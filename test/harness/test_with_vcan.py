"""scripts/with-vcan on the host: which user-mode-linux kernel it boots, how, and how it fails.

Runs on the host (scripts/run_tests calls it before the suite goes into the guests): every
case boots real UML guests. Three kernel modes: the newer UML (7.2, fetched from Debian's
archive by scripts/fetch-uml-fallback) with seccomp=on, the default; Debian 12's UML 6.1; the
newer UML with ptrace. Which one a guest really runs under is read on the host, from
/proc/PID/status of UML's user-space processes (Seccomp: 2, or traced by UML's kernel
process). A kernel that panics (UML 6.1 on AVX-512/AMX hosts, or a kernel whose seccomp mode
is broken) is played by a stand-in "kernel" (a shell script) that writes UML 6.1's panic to
the console and exits, as the real one does there; everything else (the probe, its cache,
the kernel fetched from Debian's archive, the guest's modules) is the real thing.
"""
import os
import re
import stat
import subprocess
import textwrap
import time

import pytest

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
WITH_VCAN = os.path.join(REPO, "scripts", "with-vcan")
FETCH = os.path.join(REPO, "scripts", "fetch-uml-fallback")
BOOT_LIMIT_S = 300  # a boot takes 2-20 s (more on a loaded machine); a fetch ~40 MB

# What the command in the guest prints: its kernel, its interfaces, whether a `plug` qdisc
# (module sch_plug, loaded by the guest) can be installed; then a distinctive exit code.
GUEST_CHECK = ("uname -r; ip -br link show vcan1; "
               "tc qdisc add dev vcan0 root plug limit 1000 && echo plug-ok; exit 7")

UML_61_PANIC = textwrap.dedent("""\
    #!/bin/bash
    # Stand-in for UML 6.1 on an AVX-512/AMX host: its console output, then exit.
    if [ "$1" = --version ]; then echo {version}; exit 0; fi
    echo booted >>"$0.boots"
    echo "userspace - ptrace set fp regs failed, errno = 14" >&3
    echo "Kernel panic - not syncing: Attempted to kill init! exitcode=0x0000000b" >&3
    echo "CPU: 0 PID: 1 Comm: init Not tainted {version}" >&3
    echo "Call Trace:" >&3
    echo " dump_stack_lvl+0x4c/0x5c" >&3
    sleep 0.3  # the real one boots for a while before it panics
    exit 0
""")


def run(env_extra, *args, timeout=BOOT_LIMIT_S):
    env = dict(os.environ, PATH="/usr/bin:/bin:/usr/sbin:/sbin:" + os.environ.get("PATH", ""),
               WITH_VCAN_FORCE_UML="1")
    env.pop("WITH_VCAN_KERNEL", None)
    env.update(env_extra)
    return subprocess.run([WITH_VCAN, *args], env=env, capture_output=True, text=True,
                          timeout=timeout, cwd=REPO)


# Stand-in for a newer kernel whose seccomp mode is broken: panics when booted with
# seccomp=on, else it is the real kernel.
SECCOMP_PANIC = textwrap.dedent("""\
    #!/bin/bash
    if [[ " $* " == *" seccomp=on "* ]]; then
      echo booted >>"$0.boots"
      echo "Kernel panic - not syncing: SECCOMP userspace requested but not functional!" >&3
      sleep 0.3
      exit 0
    fi
    exec {real} "$@"
""")


def fake_kernel(folder, version, script=UML_61_PANIC):
    path = os.path.join(str(folder), "linux.uml")
    with open(path, "w") as f:
        f.write(script.replace("{version}", version))
    os.chmod(path, os.stat(path).st_mode | stat.S_IXUSR)
    return path


def fake_fallback(folder, kernel, values):
    """A fallback folder (fallback.env) whose kernel is `kernel`, modules as `values` has them."""
    env = dict(values, FALLBACK_UML=kernel)
    with open(os.path.join(str(folder), "fallback.env"), "w") as f:
        for key, value in env.items():
            f.write('%s="%s"\n' % (key, value))
    return str(folder)


def user_space_modes(env_extra, *args):
    """Runs `with-vcan ARGS -- sleep 6` and reads, on the host, how UML runs the guest's
    processes: the set of (Seccomp mode, traced) over UML's user-space processes (its process
    group, found by a guest memory size of its own), and the run's result."""
    mem = "%dM" % (900 + os.getpid() % 97 + int(time.monotonic() * 1000) % 50)
    env = dict(os.environ, PATH="/usr/bin:/bin:/usr/sbin:/sbin:" + os.environ.get("PATH", ""),
               WITH_VCAN_FORCE_UML="1", WITH_VCAN_UML_MEM=mem)
    env.pop("WITH_VCAN_KERNEL", None)
    env.update(env_extra)
    proc = subprocess.Popen([WITH_VCAN, *args, "-n", "1", "--", "sleep", "6"], env=env, cwd=REPO,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    modes = set()
    deadline = time.monotonic() + BOOT_LIMIT_S
    while proc.poll() is None and time.monotonic() < deadline:
        for pid in os.listdir("/proc"):
            try:
                with open("/proc/%s/cmdline" % pid, "rb") as f:
                    if ("mem=" + mem).encode() not in f.read().split(b"\0"):
                        continue
                pgid = os.getpgid(int(pid))
            except (OSError, ValueError):
                continue
            for child in os.listdir("/proc"):
                try:
                    if not child.isdigit() or int(child) == pgid or os.getpgid(int(child)) != pgid:
                        continue
                    with open("/proc/%s/status" % child) as f:
                        status = dict(line.split(":", 1) for line in f if ":" in line)
                except OSError:
                    continue
                modes.add((int(status["Seccomp"]), int(status["TracerPid"]) != 0))
        time.sleep(0.5)
    out, err = proc.communicate(timeout=BOOT_LIMIT_S)
    return modes, proc.returncode, err


def seccomp_only(modes):  # user space under UML's seccomp filter, nothing traced
    return (2, False) in modes and not any(traced for _, traced in modes)


def traced_only(modes):  # user space traced by UML's kernel process (ptrace), no seccomp
    return (0, True) in modes and not any(mode for mode, _ in modes)


def boots(path):
    try:
        with open(path + ".boots") as f:
            return len(f.readlines())
    except FileNotFoundError:
        return 0


@pytest.fixture(scope="module")
def fallback():
    """The fallback kernel, fetched from Debian's archive when it is not there yet."""
    out = subprocess.run([FETCH, "--print-dir"], capture_output=True, text=True,
                         timeout=BOOT_LIMIT_S)
    assert out.returncode == 0, "fetch-uml-fallback failed:\n" + out.stderr
    folder = out.stdout.strip()
    values = {}
    with open(os.path.join(folder, "fallback.env")) as f:
        for line in f:
            key, _, value = line.strip().partition("=")
            values[key] = value.strip('"')
    return values


def stock_version():
    return subprocess.run(["/usr/bin/linux.uml", "--version"], capture_output=True,
                          text=True, check=True).stdout.strip()


def assert_guest_ran(result, kernel_version):
    assert result.returncode == 7, result.stdout + result.stderr
    lines = result.stdout.splitlines()
    assert lines[0] == kernel_version, result.stdout
    assert lines[1].startswith("vcan1"), result.stdout
    assert "plug-ok" in lines, "no `plug` qdisc (module sch_plug) in the guest:\n" + \
        result.stdout + result.stderr


def test_stock_kernel_runs_the_command_or_names_its_panic(tmp_path):
    """WITH_VCAN_KERNEL=stock: Debian 12's UML runs the command with vcan0/1 and sch_plug,
    where it boots; where it panics, one line says so (no stack trace)."""
    probe = run({"WITH_VCAN_CACHE_DIR": str(tmp_path)}, "--probe")
    assert probe.returncode == 0, probe.stderr
    result = run({"WITH_VCAN_KERNEL": "stock"}, "-n", "2", "--", "bash", "-c", GUEST_CHECK)
    if "does not boot here" in probe.stderr:
        assert result.returncode == 125, result.stderr
        assert "panics on this CPU" in result.stderr, result.stderr
        assert "Call Trace" not in result.stderr and len(result.stderr.splitlines()) == 2
    else:
        assert_guest_ran(result, stock_version())


def test_auto_runs_the_newer_kernel_with_seccomp(tmp_path, fallback):
    """The default: the newer kernel, its guest processes under seccomp (not traced), no
    message."""
    result = run({"WITH_VCAN_CACHE_DIR": str(tmp_path)}, "-n", "2", "--", "bash", "-c",
                 GUEST_CHECK)
    assert_guest_ran(result, fallback["FALLBACK_KERNEL_VERSION"])
    assert result.stderr == "", result.stderr
    modes, rc, err = user_space_modes({"WITH_VCAN_CACHE_DIR": str(tmp_path)})
    assert rc == 0, err
    assert seccomp_only(modes), modes


def test_forced_modes_run_as_named(fallback):
    """WITH_VCAN_KERNEL=seccomp: seccomp, untraced; =fallback: the same kernel with ptrace; each
    names its kernel and mode in one line."""
    for mode, expected, option in (("seccomp", seccomp_only, "seccomp=on"),
                                   ("fallback", traced_only, "seccomp=off")):
        modes, rc, err = user_space_modes({"WITH_VCAN_KERNEL": mode})
        assert rc == 0, err
        assert expected(modes), (mode, modes)
        assert err.splitlines() == ["with-vcan: WITH_VCAN_KERNEL=%s: user-mode-linux %s (kernel %s, "
                                    "%s) from %s, fetched %s" % (
                                        mode, fallback["FALLBACK_PACKAGE_VERSION"],
                                        fallback["FALLBACK_KERNEL_VERSION"], option,
                                        fallback["FALLBACK_ORIGIN"], fallback["FALLBACK_DATE"])], err


def test_newer_kernel_not_to_be_had_warns_and_takes_debians(tmp_path):
    """No newer kernel (its download fails: a mirror that refuses): one WARN, and Debian 12's
    kernel runs the command where it boots, traced with ptrace; where it panics, nothing
    boots and the error names both."""
    env = {"WITH_VCAN_FALLBACK_DIR": str(tmp_path / "none"),
           "WITH_VCAN_FALLBACK_MIRROR": "http://127.0.0.1:9/debian",
           "WITH_VCAN_CACHE_DIR": str(tmp_path / "cache")}
    result = run(env, "-n", "2", "--", "bash", "-c", GUEST_CHECK)
    notes = [l for l in result.stderr.splitlines() if l.startswith("with-vcan:")]
    if result.returncode == 125:  # this host's 6.1 panics too
        assert "no user-mode-linux kernel boots here" in notes[0], result.stderr
        assert "panics on this CPU" in notes[0], result.stderr
        return
    assert_guest_ran(result, stock_version())
    assert len(notes) == 1, result.stderr
    assert notes[0].startswith("with-vcan: WARN: the newer kernel could not be fetched"), notes
    assert notes[0].endswith("using Debian's user-mode-linux %s (kernel %s), whose system calls "
                             "cost more" % (subprocess.run(
                                 ["dpkg-query", "-W", "-f=${Version}", "user-mode-linux"],
                                 capture_output=True, text=True).stdout, stock_version())), notes
    modes, rc, err = user_space_modes(env)
    assert rc == 0, err
    assert traced_only(modes), modes


def test_forced_fallback_runs_the_command(fallback):
    result = run({"WITH_VCAN_KERNEL": "fallback"}, "-n", "2", "--", "bash", "-c", GUEST_CHECK)
    assert_guest_ran(result, fallback["FALLBACK_KERNEL_VERSION"])
    # One line names the fallback's version and origin.
    line = [l for l in result.stderr.splitlines() if "WITH_VCAN_KERNEL=fallback" in l]
    assert len(line) == 1, result.stderr
    assert "user-mode-linux " + fallback["FALLBACK_PACKAGE_VERSION"] in line[0]
    assert fallback["FALLBACK_ORIGIN"] in line[0]


def test_broken_seccomp_and_panicking_stock_take_ptrace_probed_once(tmp_path, fallback):
    """The newer kernel's seccomp mode panics and so does Debian 12's kernel: auto takes the
    newer kernel with ptrace, says why in one WARN line, and probes each kernel only once."""
    stock = fake_kernel(tmp_path, stock_version())
    newer_dir = tmp_path / "newer"
    newer_dir.mkdir()
    newer = fake_kernel(newer_dir, "", SECCOMP_PANIC.replace("{real}", fallback["FALLBACK_UML"]))
    fake_fallback(newer_dir, newer, fallback)
    env = {"WITH_VCAN_STOCK_UML": stock, "WITH_VCAN_FALLBACK_DIR": str(newer_dir),
           "WITH_VCAN_CACHE_DIR": str(tmp_path / "cache")}
    for attempt in range(2):
        result = run(env, "-n", "2", "--", "bash", "-c", GUEST_CHECK)
        assert_guest_ran(result, fallback["FALLBACK_KERNEL_VERSION"])
        notes = [l for l in result.stderr.splitlines() if l.startswith("with-vcan:")]
        assert len(notes) == 1, result.stderr
        assert notes[0].startswith("with-vcan: WARN: user-mode-linux %s (kernel %s, seccomp=on)"
                                   % (fallback["FALLBACK_PACKAGE_VERSION"],
                                      fallback["FALLBACK_KERNEL_VERSION"])), notes[0]
        assert "SECCOMP userspace requested but not functional" in notes[0], notes[0]
        assert re.search(r"kernel %s\): UML %s panics on this CPU: host XSAVE area larger than "
                         r"UML's" % (re.escape(stock_version()),
                                     re.escape(stock_version().rsplit(".", 1)[0])), notes[0])
        assert notes[0].endswith("using user-mode-linux %s (kernel %s, seccomp=off) from %s, "
                                 "fetched %s" % (fallback["FALLBACK_PACKAGE_VERSION"],
                                                 fallback["FALLBACK_KERNEL_VERSION"],
                                                 fallback["FALLBACK_ORIGIN"],
                                                 fallback["FALLBACK_DATE"])), notes[0]
    # The probes booted each panicking kernel once; the second run took the cached answers.
    assert boots(stock) == 1 and boots(newer) == 1


def test_nothing_boots_is_one_error_line_and_the_log_path(tmp_path):
    stock = fake_kernel(tmp_path, stock_version())
    fallback_dir = tmp_path / "fallback"
    fallback_dir.mkdir()
    newer = fake_kernel(fallback_dir, "9.9.1")
    (fallback_dir / "fallback.env").write_text(textwrap.dedent("""\
        FALLBACK_PACKAGE_VERSION=9.9um1
        FALLBACK_KERNEL_VERSION=9.9.1
        FALLBACK_ORIGIN="file:///nonexistent/debian sid"
        FALLBACK_DATE=2026-12-15
        FALLBACK_DOWNLOAD_MB=38
        FALLBACK_UML=%s
        FALLBACK_MODULES=/nonexistent
        """ % newer))
    result = run({"WITH_VCAN_STOCK_UML": stock, "WITH_VCAN_FALLBACK_DIR": str(fallback_dir),
                  "WITH_VCAN_CACHE_DIR": str(tmp_path / "cache")},
                 "--", "bash", "-c", "echo ran")
    print(result.stderr)  # shown when an assertion below fails
    assert result.returncode == 125
    assert "ran" not in result.stdout
    lines = result.stderr.splitlines()
    assert len(lines) == 2, result.stderr
    assert lines[0].startswith("with-vcan: no user-mode-linux kernel boots here: ")
    assert "kernel %s): UML %s panics on this CPU" % (
        stock_version(), stock_version().rsplit(".", 1)[0]) in lines[0]
    for mode in ("on", "off"):  # the newer kernel was tried in both modes
        assert "user-mode-linux 9.9um1 (kernel 9.9.1, seccomp=%s) from " % mode in lines[0], \
            lines[0].split("; ")
    assert lines[0].count("UML 9.9 panics on this CPU") == 2, lines[0].split("; ")
    log = lines[1].split("console log: ", 1)[1]
    assert "Kernel panic" in open(log).read()


def test_exit_code_and_timeout(fallback):
    result = run({"WITH_VCAN_KERNEL": "fallback"}, "-t", "3", "--", "sleep", "60")
    assert result.returncode == 124, result.stderr
    assert "TIMEOUT" in result.stderr
