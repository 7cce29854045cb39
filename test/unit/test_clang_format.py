#!/usr/bin/env python3
"""Every C++ file of the package is clang-format clean (the repository's .clang-format):
`clang-format --dry-run --Werror` on src/, include/, test/ and bench/ (.cpp, .h): the house
style.
A failure names the files; `clang-format -i <file>` fixes them.
Alone: /usr/bin/python3 -m pytest -q test/unit/test_clang_format.py
"""
import os
import subprocess

REPO = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))


def cpp_files():
    found = []
    for top in ("src", "include", "test", "bench"):
        for folder, _, files in os.walk(os.path.join(REPO, top)):
            found += [os.path.join(folder, f) for f in files if f.endswith((".cpp", ".h"))]
    return sorted(found)


def test_the_file_list_is_not_empty():
    names = [os.path.relpath(f, REPO) for f in cpp_files()]
    assert "src/nodes/base_controller_node.cpp" in names, names
    assert "include/diff_drive_can/core/odometry/odometry.h" in names, names
    assert "bench/core_benchmark.cpp" in names, names


def test_every_cpp_file_is_clang_format_clean():
    """One clang-format process for all files (a process per file costs minutes in
    user-mode-linux); its messages name each file that is not clean."""
    assert os.path.isfile(os.path.join(REPO, ".clang-format"))
    result = subprocess.run(["clang-format", "--dry-run", "--Werror"] + cpp_files(),
                            cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            universal_newlines=True, timeout=600)
    unclean = sorted({os.path.relpath(line.split(":", 1)[0], REPO)
                      for line in result.stdout.splitlines()
                      if ": error:" in line or ": warning:" in line})
    assert result.returncode == 0 and not unclean, (
        "not clang-format clean (run clang-format -i):\n" + "\n".join(unclean) + result.stdout[-2000:])
