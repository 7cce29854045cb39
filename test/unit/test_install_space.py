#!/usr/bin/env python3
"""The install space runs: `cmake --install` of the existing build into a temporary directory
(DESTDIR), then, with an environment that knows only that install space (no devel space, no
source tree):

- every library, node, tool, script, message, launch file, config and URDF is installed;
- `roslaunch --dump-params diff_drive_can base.launch` resolves the installed launch file,
  its config/*.yaml and the URDF;
- `rosrun diff_drive_can base_controller`, given those parameters and a missing CAN
  interface, exits 1 with its FATAL naming the interface, not with a loader error;
- a bad CAN node id gives exactly one FATAL naming the ROS key, and exit 1.

It reuses the build in _build/ws/build (scripts/setup); nothing is compiled. base_controller
reads its parameters from a master, so the test starts its own bare `rosmaster --core` on a
free port (no rosout node, no roslaunch), which is up in a few seconds even in user-mode-linux.
Alone: /usr/bin/python3 -m pytest -q test/unit/test_install_space.py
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
import yaml

REPO = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
BUILD = os.path.join(REPO, "_build", "ws", "build")
PKG = "diff_drive_can"
MASTER_DEADLINE_S = 120  # rosmaster needs seconds in user-mode-linux (python start ~2 s)
NODE_DEADLINE_S = 120  # base_controller reads ~60 parameters over XML-RPC, then exits
LAUNCH_DEADLINE_S = 180  # roslaunch --dump-params runs rospack and xacro-free parsing
LOADER_ERROR = "error while loading shared libraries"


def run(cmd, env, timeout, check=False):
    """Runs cmd (a list) under bash with `env`; returns the CompletedProcess (text)."""
    result = subprocess.run(cmd, env=env, timeout=timeout, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, universal_newlines=True)
    if check:
        assert result.returncode == 0, "%s exited %d:\n%s" % (cmd, result.returncode,
                                                              result.stdout)
    return result


def free_port():
    with socket.socket() as s:
        s.bind(("localhost", 0))
        return s.getsockname()[1]


def configured_prefix():
    """CMAKE_INSTALL_PREFIX of the build (catkin_make: _build/ws/install)."""
    with open(os.path.join(BUILD, "CMakeCache.txt")) as cache:
        for line in cache:
            if line.startswith("CMAKE_INSTALL_PREFIX:"):
                return line.split("=", 1)[1].strip()
    raise AssertionError("no CMAKE_INSTALL_PREFIX in %s/CMakeCache.txt" % BUILD)


@pytest.fixture(scope="module")
def prefix():
    """The install space, staged under a temporary DESTDIR: `cmake --install --prefix` would
    move the package's files but not catkin's setup.bash, whose destination is absolute, and
    setup.bash finds its workspace from its own location, so the staged copy is complete."""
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
    clean = {"PATH": "/usr/bin:/bin:/usr/sbin:/sbin", "HOME": os.environ.get("HOME", "/root"),
             "LANG": "C.UTF-8", "ROS_HOME": home, "ROS_LOG_DIR": os.path.join(home, "log"),
             "ROS_HOSTNAME": "localhost", "PYTHONDONTWRITEBYTECODE": "1"}
    dump = subprocess.run(["bash", "-c", "source %s/setup.bash && env -0" % prefix],
                          env=clean, stdout=subprocess.PIPE, check=True, timeout=120)
    sourced = dict(item.split("=", 1) for item in dump.stdout.decode().split("\0") if "=" in item)
    for key in ("LD_LIBRARY_PATH", "ROS_PACKAGE_PATH", "PYTHONPATH", "CMAKE_PREFIX_PATH"):
        assert "_build/ws/devel" not in sourced.get(key, ""), (key, sourced.get(key))
    yield sourced
    shutil.rmtree(home, ignore_errors=True)


@pytest.fixture(scope="module")
def launch_params(env):
    """The parameters base.launch sets, dumped from the install space without a master."""
    result = run(["roslaunch", "--dump-params", PKG, "base.launch",
                  "can_interface:=nonexistent0"], env, LAUNCH_DEADLINE_S, check=True)
    return yaml.safe_load(result.stdout)


@pytest.fixture(scope="module")
def master(env):
    """A bare rosmaster on a free port; yields (env with its URI, XML-RPC proxy)."""
    port = free_port()
    uri = "http://localhost:%d" % port
    menv = dict(env, ROS_MASTER_URI=uri)
    proc = subprocess.Popen(["rosmaster", "--core", "-p", str(port)], env=menv,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    proxy = xmlrpc.client.ServerProxy(uri)
    deadline = time.monotonic() + MASTER_DEADLINE_S
    while True:
        assert proc.poll() is None, "rosmaster exited %s" % proc.returncode
        try:
            if proxy.getUri("/test_install_space")[0] == 1:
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


def set_params(proxy, params):
    """Sets every key (each test sets the whole launch file's set, so order does not matter)."""
    for key, value in params.items():
        code, message, _ = proxy.setParam("/test_install_space", key, value)
        assert code == 1, (key, message)


def fatal_lines(output):
    """The ROS_FATAL lines of a node's output, without colour codes."""
    plain = re.sub(r"\x1b\[[0-9;]*m", "", output)
    return [line for line in plain.splitlines() if "[FATAL]" in line]


def test_everything_a_user_runs_is_installed(prefix):
    share = os.path.join(prefix, "share", PKG)
    libexec = os.path.join(prefix, "lib", PKG)
    for lib in ("core", "config", "socketcan", "ros"):
        assert os.path.isfile(os.path.join(prefix, "lib", "lib%s_%s.so" % (PKG, lib))), lib
    for exe in ("base_controller", "odometry", "can_driver", "motor_sim", "model_demo",
                "wheel_model", "bench_core", "teleop_keyboard.py", "drive_path.py",
                "decode_candump.py", "plot_run.py"):
        path = os.path.join(libexec, exe)
        assert os.path.isfile(path) and os.access(path, os.X_OK), path
    for rel in ("package.xml", "launch/base.launch", "launch/sim.launch", "launch/demo.launch",
                "launch/display.launch", "config/robot.yaml", "config/can.yaml",
                "config/drive.yaml", "config/base_controller.yaml", "urdf/diff_drive_can.urdf",
                "doc/diff_drive_can.dbc", "msg/WheelStates.msg", "msg/WheelVoltages.msg",
                "msg/WheelState.msg", "msg/ControllerState.msg",
                "cmake/diff_drive_canConfig.cmake"):
        assert os.path.isfile(os.path.join(share, rel)), rel
    assert os.path.isfile(os.path.join(prefix, "include", PKG, "WheelStates.h"))
    assert os.path.isfile(os.path.join(prefix, "include", PKG, "parameter_check.h"))


def test_the_core_library_links_eigen_only(prefix):
    """Eigen is header-only: the core needs the C++ runtime and nothing else."""
    ldd = subprocess.run(["ldd", os.path.join(prefix, "lib", "lib%s_core.so" % PKG)],
                         stdout=subprocess.PIPE, universal_newlines=True, check=True).stdout
    libs = [line.split()[0] for line in ldd.splitlines() if line.strip()]
    assert any(lib.startswith("libstdc++") for lib in libs), ldd
    for lib in libs:
        assert not any(name in lib for name in ("yaml", "urdf", "ros", "console_bridge")), ldd


def test_installed_launch_file_resolves_config_and_urdf(env, launch_params, prefix):
    found = run(["rospack", "find", PKG], env, 60, check=True).stdout.strip()
    assert found == os.path.join(prefix, "share", PKG)
    p = launch_params
    assert p["/can/interface"] == "nonexistent0"
    assert p["/can/right_node_id"] == 1 and p["/can/left_node_id"] == 2  # config/can.yaml
    assert p["/robot_model/body/mass"] > 0  # config/robot.yaml
    assert "/base_controller/control_rate" in p  # config/base_controller.yaml
    assert "right_wheel_joint" in p["/robot_description"]  # urdf/diff_drive_can.urdf


def test_base_controller_from_install_space_names_the_missing_interface(master, launch_params):
    menv, proxy = master
    set_params(proxy, launch_params)
    result = run(["rosrun", PKG, "base_controller"], menv, NODE_DEADLINE_S)
    out = result.stdout
    assert LOADER_ERROR not in out, out
    assert result.returncode == 1, out
    fatals = fatal_lines(out)
    assert fatals, out
    assert "cannot open CAN interface 'nonexistent0'" in fatals[-1], out
    assert "no such CAN interface" in fatals[-1], out


def test_a_bad_node_id_is_one_fatal_naming_its_key(master, launch_params):
    menv, proxy = master
    params = dict(launch_params)
    params["/can/right_node_id"] = 300  # would wrap to a valid 44 in a uint8_t
    set_params(proxy, params)
    result = run(["rosrun", PKG, "base_controller"], menv, NODE_DEADLINE_S)
    assert result.returncode == 1, result.stdout
    fatals = fatal_lines(result.stdout)
    assert len(fatals) == 1, result.stdout
    assert fatals[0].endswith("]: /can/right_node_id = 300 must be in 1..127"), fatals
