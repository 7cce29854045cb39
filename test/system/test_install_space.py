#!/usr/bin/env python3
"""The install space runs. `cmake --install` of the existing build (scripts/setup; nothing is
compiled) into a temporary directory, then, in an environment that knows only that install
space (no devel space, no source tree):

- every library, node, tool, script, message, launch file, config and the URDF is installed,
  and the core library links no yaml-cpp, urdfdom or ROS;
- `roslaunch diff_drive_can base.launch can_interface:=nonexistent0` loads the installed
  config/*.yaml and URDF and starts the installed base_controller, which exits 1 with its
  FATAL naming the interface, not with a loader error;
- a CAN node id of 0 gives exactly one FATAL naming the ROS key, and exit 1.

The nodes read their parameters from a master: the test starts its own bare
`rosmaster --core` on a free port (no rosout node, no roscore), so roslaunch uses it instead
of starting roscore, which takes 20-40 s in user-mode-linux.
Alone: /usr/bin/python3 -m pytest -q test/system/test_install_space.py
"""
import os
import re
import shutil
import socket
import subprocess
import tempfile
import time
import xmlrpc.client

import pytest

REPO = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
BUILD = os.path.join(REPO, "_build", "ws", "build")
PKG = "diff_drive_can"
CALLER = "/test_install_space"
MASTER_DEADLINE_S = 120  # rosmaster is up in ~15 s in user-mode-linux (python start, imports)
LAUNCH_DEADLINE_S = 240  # roslaunch: parse, ~60 parameters, two nodes, shutdown (~40 s in UML)
NODE_DEADLINE_S = 120  # base_controller: ~60 parameters over XML-RPC, then exit
LOADER_ERROR = "error while loading shared libraries"


def configured_prefix():
    """CMAKE_INSTALL_PREFIX of the build (catkin_make: _build/ws/install)."""
    with open(os.path.join(BUILD, "CMakeCache.txt")) as cache:
        for line in cache:
            if line.startswith("CMAKE_INSTALL_PREFIX:"):
                return line.split("=", 1)[1].strip()
    raise AssertionError("no CMAKE_INSTALL_PREFIX in %s/CMakeCache.txt" % BUILD)


def run(cmd, env, timeout):
    """Runs cmd (a list) with `env`; returns the CompletedProcess, stdout and stderr merged."""
    return subprocess.run(cmd, env=env, timeout=timeout, stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, universal_newlines=True)


def fatal_lines(output):
    """The ROS_FATAL lines of a node's output, without colour codes."""
    plain = re.sub(r"\x1b\[[0-9;]*m", "", output)
    return [line for line in plain.splitlines() if "[FATAL]" in line]


@pytest.fixture(scope="module")
def prefix():
    """The install space, staged under a temporary DESTDIR. (`cmake --install --prefix` would
    move the package's files but not catkin's setup.bash, whose destination is absolute;
    setup.bash finds its workspace from its own location, so the staged copy is complete.)"""
    assert os.path.isfile(os.path.join(BUILD, "cmake_install.cmake")), \
        "no build in %s: run scripts/setup first" % BUILD
    root = tempfile.mkdtemp(prefix="diff_drive_can_install.")
    result = subprocess.run(["cmake", "--install", BUILD], env=dict(os.environ, DESTDIR=root),
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            universal_newlines=True, timeout=300)
    assert result.returncode == 0, result.stdout
    install = root + configured_prefix()
    assert os.path.isfile(os.path.join(install, "setup.bash")), result.stdout
    yield install
    shutil.rmtree(root, ignore_errors=True)


@pytest.fixture(scope="module")
def env(prefix):
    """The environment of a user who sourced only <prefix>/setup.bash."""
    home = tempfile.mkdtemp(prefix="diff_drive_can_ros_home.")
    clean = {"PATH": "/usr/bin:/bin:/usr/sbin:/sbin", "HOME": home, "LANG": "C.UTF-8",
             "ROS_HOME": home, "ROS_LOG_DIR": os.path.join(home, "log"),
             "ROS_HOSTNAME": "localhost", "PYTHONDONTWRITEBYTECODE": "1",
             "PYTHONUNBUFFERED": "1"}  # roslaunch's lines in order with its nodes' lines
    dump = subprocess.run(["bash", "-c", "source %s/setup.bash && env -0" % prefix],
                          env=clean, stdout=subprocess.PIPE, check=True, timeout=120)
    sourced = dict(item.split("=", 1) for item in dump.stdout.decode().split("\0") if "=" in item)
    # Only the install space can provide the package: not the devel space, not the sources.
    assert sourced["ROS_PACKAGE_PATH"] == os.path.join(prefix, "share"), sourced
    for key in ("LD_LIBRARY_PATH", "PYTHONPATH", "CMAKE_PREFIX_PATH"):
        assert REPO not in sourced.get(key, "").replace(prefix, ""), (key, sourced.get(key))
    yield sourced
    shutil.rmtree(home, ignore_errors=True)


@pytest.fixture(scope="module")
def master(env):
    """A bare rosmaster on a free port; yields (env with its URI, XML-RPC proxy)."""
    with socket.socket() as s:
        s.bind(("localhost", 0))
        port = s.getsockname()[1]
    uri = "http://localhost:%d" % port
    menv = dict(env, ROS_MASTER_URI=uri)
    proc = subprocess.Popen(["rosmaster", "--core", "-p", str(port)], env=menv,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    proxy = xmlrpc.client.ServerProxy(uri)
    deadline = time.monotonic() + MASTER_DEADLINE_S
    while True:
        assert proc.poll() is None, "rosmaster exited %s" % proc.returncode
        try:
            if proxy.getUri(CALLER)[0] == 1:
                break
        except OSError:
            pass
        assert time.monotonic() < deadline, "rosmaster not up after %d s" % MASTER_DEADLINE_S
        time.sleep(0.2)
    yield menv, proxy
    proc.terminate()
    try:
        proc.wait(timeout=30)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


@pytest.fixture(scope="module")
def launched(master):
    """Output of the user's command, base.launch on a missing interface; it ends by itself
    because base_controller is required="true"."""
    menv, _ = master
    return run(["roslaunch", PKG, "base.launch", "can_interface:=nonexistent0",
                "robot_state_publisher:=false"], menv, LAUNCH_DEADLINE_S).stdout


def get_param(proxy, key):
    code, message, value = proxy.getParam(CALLER, key)
    assert code == 1, (key, message)
    return value


def test_everything_a_user_runs_is_installed(prefix):
    share = os.path.join(prefix, "share", PKG)
    libexec = os.path.join(prefix, "lib", PKG)
    for lib in ("core", "config", "socketcan", "ros"):
        assert os.path.isfile(os.path.join(prefix, "lib", "lib%s_%s.so" % (PKG, lib))), lib
    # What the source tree builds, so that a new node, tool or file cannot be left out:
    # src/nodes/<name>_node.cpp, src/tools/<name>.cpp, src/tools/ros/<name>.cpp, scripts/*.py.
    def names(folder, suffix):
        return sorted(f[:-len(suffix)] for f in os.listdir(os.path.join(REPO, folder))
                      if f.endswith(suffix))
    exes = (names("src/nodes", "_node.cpp") + names("src/tools", ".cpp")
            + names("src/tools/ros", ".cpp") + [f + ".py" for f in names("scripts", ".py")])
    assert "base_controller" in exes and "teleop_keyboard.py" in exes, exes
    for exe in exes:
        path = os.path.join(libexec, exe)
        assert os.path.isfile(path) and os.access(path, os.X_OK), path
    shared = ["package.xml", "cmake/diff_drive_canConfig.cmake", "doc/diff_drive_can.dbc"]
    for folder in ("launch", "config", "urdf", "msg", "cfg"):
        shared += [os.path.join(folder, f) for f in os.listdir(os.path.join(REPO, folder))]
    assert "launch/base.launch" in shared and "msg/WheelStates.msg" in shared, shared
    for rel in shared:
        assert os.path.isfile(os.path.join(share, rel)), rel
    include = os.path.join(REPO, "include", PKG)
    headers = [os.path.relpath(os.path.join(folder, f), include)
               for folder, _, files in os.walk(include) for f in files if f.endswith(".h")]
    assert "core/control/base_control_loop.h" in headers, headers
    for header in headers:
        assert os.path.isfile(os.path.join(prefix, "include", PKG, header)), header
    assert os.path.isfile(os.path.join(prefix, "include", PKG, "WheelStates.h"))
    # cfg/BaseController.cfg: the C++ config and the python module dynparam reads.
    assert os.path.isfile(os.path.join(prefix, "include", PKG, "BaseControllerConfig.h"))
    assert os.path.isfile(os.path.join(prefix, "lib", "python3", "dist-packages", PKG, "cfg",
                                       "BaseControllerConfig.py"))
    assert os.path.isdir(os.path.join(prefix, "lib", "python3", "dist-packages", PKG, "msg"))


def test_the_core_library_links_eigen_only(prefix):
    """Eigen is header-only: the core needs the C++ runtime and nothing else."""
    ldd = subprocess.run(["ldd", os.path.join(prefix, "lib", "lib%s_core.so" % PKG)],
                         stdout=subprocess.PIPE, universal_newlines=True, check=True).stdout
    libs = [line.split()[0] for line in ldd.splitlines() if line.strip()]
    assert any(lib.startswith("libstdc++") for lib in libs), ldd
    for lib in libs:
        assert not any(name in lib for name in ("yaml", "urdf", "ros", "console_bridge")), ldd


def test_base_launch_from_install_space_names_the_missing_interface(launched, master, prefix):
    out = launched
    assert LOADER_ERROR not in out, out
    # roslaunch reports the exit status and the command line of the node it started.
    died = re.search(r"REQUIRED process \[base_controller-\d+\] has died!\s+"
                     r"process has died \[pid \d+, exit code (-?\d+), cmd (\S+)", out)
    assert died, out
    assert died.group(1) == "1", out
    assert died.group(2) == os.path.join(prefix, "lib", PKG, "base_controller"), out
    fatals = fatal_lines(out)
    assert len(fatals) == 1, out
    assert "cannot open CAN interface 'nonexistent0'" in fatals[0], out
    assert "no such CAN interface" in fatals[0], out
    # The parameters came from the installed config/*.yaml and URDF.
    _, proxy = master
    assert get_param(proxy, "/can/interface") == "nonexistent0"
    assert get_param(proxy, "/can/right_node_id") == 1  # config/can.yaml
    assert get_param(proxy, "/robot_model/body/mass") > 0  # config/robot.yaml
    assert get_param(proxy, "/base_controller/control_rate") > 0  # config/base_controller.yaml
    assert "right_wheel_joint" in get_param(proxy, "/robot_description")  # urdf/


def test_a_bad_node_id_is_one_fatal_naming_its_key(launched, master, prefix):
    menv, proxy = master  # holds base.launch's parameters (`launched`)
    # Checked in loadCanLink and again in MotorDriverConfig::validate, 0 gave two FATALs.
    assert proxy.setParam(CALLER, "/can/right_node_id", 0)[0] == 1
    node = os.path.join(prefix, "lib", PKG, "base_controller")
    result = run([node], menv, NODE_DEADLINE_S)
    assert result.returncode == 1, result.stdout
    fatals = fatal_lines(result.stdout)
    assert len(fatals) == 1, result.stdout
    assert fatals[0].endswith("]: /can/right_node_id = 0 must be in 1..127"), fatals
