#!/usr/bin/env python3
"""The layers of doc/architecture.md hold in the code: every #include of a file in a layer's
folder (src/<layer>/ and include/diff_drive_can/<layer>/) names only headers of the layers it
may use, and the core includes nothing of ROS, Linux's sockets, yaml-cpp or urdfdom.
Alone: /usr/bin/python3 -m pytest -q test/system/test_layers.py
"""
import os
import re

REPO = os.path.realpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))

# layer -> the package layers its files may include
MAY_USE = {
    "core": {"core"},
    "config": {"core", "config"},
    "can": {"core", "can"},
    "ros": {"core", "config", "can", "ros"},
}
# system headers a layer must not include (prefixes of the include path)
FORBIDDEN = {
    "core": ("ros/", "linux/", "sys/socket", "net/if", "yaml-cpp/", "urdf", "tf2", "poll.h",
             "unistd.h", "pthread", "chrono", "ctime", "time.h"),
    "config": ("ros/", "linux/", "sys/socket"),
    "can": ("ros/", "yaml-cpp/", "urdf"),
    "ros": (),
}
INCLUDE = re.compile(r'^\s*#\s*include\s*[<"]([^>"]+)[>"]', re.M)


def layer_files(layer):
    for top in (os.path.join(REPO, "src", layer),
                os.path.join(REPO, "include", "diff_drive_can", layer)):
        for folder, _, files in os.walk(top):
            for f in files:
                if f.endswith((".cpp", ".h")):
                    yield os.path.join(folder, f)


def includes(path):
    with open(path, encoding="utf-8") as f:
        return INCLUDE.findall(f.read())


def test_every_layer_has_files():
    for layer in MAY_USE:
        assert list(layer_files(layer)), layer


def test_no_include_runs_back_up_a_layer():
    wrong = []
    for layer, allowed in MAY_USE.items():
        for path in layer_files(layer):
            for inc in includes(path):
                m = re.match(r"diff_drive_can/(\w+)/", inc)
                # ROS's generated message and dynamic_reconfigure headers (diff_drive_can/Name.h)
                generated = re.match(r"diff_drive_can/[A-Z]\w*\.h$", inc) and layer == "ros"
                if inc.startswith("diff_drive_can/") and not generated and (
                        not m or m.group(1) not in allowed):
                    wrong.append("%s: %s" % (os.path.relpath(path, REPO), inc))
                if inc.startswith(FORBIDDEN[layer]):
                    wrong.append("%s: %s (not in the %s layer)" % (
                        os.path.relpath(path, REPO), inc, layer))
    assert not wrong, "includes against doc/architecture.md's layers:\n" + "\n".join(wrong)


def test_include_mirrors_src():
    """Each source of a layer has its header at the same place under include/diff_drive_can/
    (where it has a header at all), and no header sits outside a layer's folder."""
    flat = [f for f in os.listdir(os.path.join(REPO, "include", "diff_drive_can"))
            if f.endswith(".h")]
    assert not flat, "headers outside a layer folder: %s" % flat
    misplaced = []
    for layer in MAY_USE:
        for path in layer_files(layer):
            if not path.endswith(".cpp"):
                continue
            rel = os.path.relpath(path, os.path.join(REPO, "src"))
            header = os.path.join(REPO, "include", "diff_drive_can", rel[:-len(".cpp")] + ".h")
            name = os.path.basename(header)
            elsewhere = [os.path.join(folder, name) for folder, _, files in
                         os.walk(os.path.join(REPO, "include", "diff_drive_can")) if name in files]
            if elsewhere and header not in elsewhere:
                misplaced.append("%s -> %s" % (rel, [os.path.relpath(e, REPO) for e in elsewhere]))
    assert not misplaced, "headers not beside their source's path: %s" % misplaced
