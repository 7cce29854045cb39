#!/usr/bin/env python3
"""Summarises the JUnit XML of scripts/test_suite into the line "N passed, N failed".
Usage: summarize_results.py RESULTS_DIR [EXPECTED_TESTS_FILE]  (test_suite --list's names)

A test binary or rostest that exited non-zero without a failing test case in its XML (a
crash, a timeout, a missing file) counts as one failure, so nothing is lost silently. Each
failure is printed with the first lines of its message, just above the summary line, so that
the end of a CI log says what failed and why.
"""
import glob
import os
import sys
import xml.etree.ElementTree as ET


MESSAGE_LINES = 12


def print_message(case):
    """The failure's message and text (gtest: file:line and the expectation), indented."""
    for tag in ("failure", "error"):
        node = case.find(tag)
        if node is None:
            continue
        text = "\n".join(t for t in (node.get("message"), node.text) if t)
        lines = [l for l in text.splitlines() if l.strip()]
        for line in lines[:MESSAGE_LINES]:
            print("    " + line[:200])
        if len(lines) > MESSAGE_LINES:
            print("    ... (%d more lines)" % (len(lines) - MESSAGE_LINES))


def main(results_dir, expected_file=None):
    passed, failed = 0, 0
    if expected_file:  # every test of the suite has a result (a guest that died loses none)
        with open(expected_file) as f:
            expected = [line.strip() for line in f if line.strip()]
        for name in expected:
            if not os.path.exists(os.path.join(results_dir, name + ".rc")):
                failed += 1
                print("FAILED: %s has no result (never run, or its guest died)" % name)
    for rc_file in sorted(glob.glob(os.path.join(results_dir, "*.rc"))):
        name = os.path.basename(rc_file)[:-3]
        rc = int(open(rc_file).read().strip() or 1)
        # gtest/pytest write NAME.xml; a rostest NAME = rostest_X writes its test node's cases
        # to rosunit-X.xml (the .test file's test-name is X) beside a one-case rostest-NAME.xml
        # wrapper, which is not counted.
        pattern = name + ".xml"
        if name.startswith("rostest_"):
            pattern = "rosunit-" + name[len("rostest_"):] + ".xml"
        xml_files = glob.glob(os.path.join(results_dir, "**", pattern), recursive=True)
        cases_failed = 0
        for xml_file in xml_files:
            try:
                root = ET.parse(xml_file).getroot()
            except ET.ParseError:
                continue
            for case in root.iter("testcase"):
                if case.find("failure") is not None or case.find("error") is not None:
                    cases_failed += 1
                    print("FAILED: %s: %s.%s" % (name, case.get("classname"), case.get("name")))
                    print_message(case)
                elif case.find("skipped") is None:
                    passed += 1
        failed += cases_failed
        if rc != 0 and cases_failed == 0:
            failed += 1
            print("FAILED: %s exited with %d (see %s.log)" % (name, rc, name))
    print("%d passed, %d failed" % (passed, failed))
    return 0 if failed == 0 and passed > 0 else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2] if len(sys.argv) > 2 else None))
