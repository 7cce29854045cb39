"""scripts/with-vcan on the host: which user-mode-linux kernel it boots, and how it fails.

Runs on the host (scripts/run_tests calls it before the suite goes into the guest): every
case boots real UML guests. The kernel that panics on AVX-512/AMX hosts is played by a
stand-in "kernel" (a shell script) that writes UML 6.1's panic to the console and exits,
as the real one does there; everything else (the probe, its cache, the fallback fetched
from Debian's archive, the guest's modules) is the real thing.
"""
import os
import re
import stat
import subprocess
import textwrap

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
    exit 0
""")


def run(env_extra, *args, timeout=BOOT_LIMIT_S):
    env = dict(os.environ, PATH="/usr/bin:/bin:/usr/sbin:/sbin:" + os.environ.get("PATH", ""),
               WITH_VCAN_FORCE_UML="1")
    env.pop("WITH_VCAN_KERNEL", None)
    env.update(env_extra)
    return subprocess.run([WITH_VCAN, *args], env=env, capture_output=True, text=True,
                          timeout=timeout, cwd=REPO)


def fake_kernel(folder, version):
    path = os.path.join(str(folder), "linux.uml")
    with open(path, "w") as f:
        f.write(UML_61_PANIC.replace("{version}", version))
    os.chmod(path, os.stat(path).st_mode | stat.S_IXUSR)
    return path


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


def test_forced_fallback_runs_the_command(fallback):
    result = run({"WITH_VCAN_KERNEL": "fallback"}, "-n", "2", "--", "bash", "-c", GUEST_CHECK)
    assert_guest_ran(result, fallback["FALLBACK_KERNEL_VERSION"])
    # One line names the fallback's version and origin.
    line = [l for l in result.stderr.splitlines() if "WITH_VCAN_KERNEL=fallback" in l]
    assert len(line) == 1, result.stderr
    assert "user-mode-linux " + fallback["FALLBACK_PACKAGE_VERSION"] in line[0]
    assert fallback["FALLBACK_ORIGIN"] in line[0]


def test_panicking_stock_kernel_falls_back_by_itself_once_probed(tmp_path, fallback):
    stock = fake_kernel(tmp_path, stock_version())
    env = {"WITH_VCAN_STOCK_UML": stock, "WITH_VCAN_CACHE_DIR": str(tmp_path / "cache")}
    for attempt in range(2):
        result = run(env, "-n", "2", "--", "bash", "-c", GUEST_CHECK)
        assert_guest_ran(result, fallback["FALLBACK_KERNEL_VERSION"])
        notes = [l for l in result.stderr.splitlines() if l.startswith("with-vcan:")]
        assert len(notes) == 1, result.stderr
        assert re.search(r"kernel %s\) does not boot here \(UML %s panics on this CPU: host "
                         r"XSAVE area larger than UML's" % (re.escape(stock_version()),
                         re.escape(stock_version().rsplit(".", 1)[0])), notes[0]), notes[0]
        assert "using user-mode-linux %s (kernel %s) from %s" % (
            fallback["FALLBACK_PACKAGE_VERSION"], fallback["FALLBACK_KERNEL_VERSION"],
            fallback["FALLBACK_ORIGIN"]) in notes[0], notes[0]
    # The probe booted the panicking kernel once; the second run took the cached answer.
    assert boots(stock) == 1


def test_nothing_boots_is_one_error_line_and_the_log_path(tmp_path):
    stock = fake_kernel(tmp_path, stock_version())
    fallback_dir = tmp_path / "fallback"
    fallback_dir.mkdir()
    newer = fake_kernel(fallback_dir, "9.9.1")
    (fallback_dir / "fallback.env").write_text(textwrap.dedent("""\
        FALLBACK_PACKAGE_VERSION=9.9um1
        FALLBACK_KERNEL_VERSION=9.9.1
        FALLBACK_ORIGIN="http://deb.debian.org/debian sid"
        FALLBACK_DATE=2026-12-15
        FALLBACK_DOWNLOAD_MB=38
        FALLBACK_UML=%s
        FALLBACK_MODULES=/nonexistent
        """ % newer))
    result = run({"WITH_VCAN_STOCK_UML": stock, "WITH_VCAN_FALLBACK_DIR": str(fallback_dir),
                  "WITH_VCAN_CACHE_DIR": str(tmp_path / "cache")},
                 "--", "bash", "-c", "echo ran")
    assert result.returncode == 125
    assert "ran" not in result.stdout
    lines = result.stderr.splitlines()
    assert len(lines) == 2, result.stderr
    assert lines[0].startswith("with-vcan: no user-mode-linux kernel boots here: ")
    assert "kernel %s): UML %s panics on this CPU" % (
        stock_version(), stock_version().rsplit(".", 1)[0]) in lines[0]
    assert "user-mode-linux 9.9um1 (kernel 9.9.1)" in lines[0]
    assert "UML 9.9 panics on this CPU" in lines[0]
    log = lines[1].split("console log: ", 1)[1]
    assert "Kernel panic" in open(log).read()


def test_exit_code_and_timeout(fallback):
    result = run({"WITH_VCAN_KERNEL": "fallback"}, "-t", "3", "--", "sleep", "60")
    assert result.returncode == 124, result.stderr
    assert "TIMEOUT" in result.stderr
