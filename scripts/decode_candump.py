#!/usr/bin/env python3
"""Decode a `candump -L` log with the package's DBC (doc/diff_drive_can.dbc).

Usage:
  decode_candump.py [--dbc FILE] [--json] LOG       a log file written by `candump -L can0 > LOG`
  candump -L can0 | decode_candump.py -             live, from standard input
  decode_candump.py --check-dbc                     load the DBC, fail on any parser warning

Input lines are `(SECONDS.FRACTION) IFACE ID#DATA`, e.g.
  (1700000000.123456) can0 201#DC050100
Output, one line per frame:
  1700000000.123456 can0 MotorCommand_1 Voltage=1.5 V Enable=on Brake=released Counter=0
With --json, one JSON object per frame:
  {"time": 1700000000.123456, "iface": "can0", "dir": null, "id": 513, "name": "MotorCommand_1",
   "data": "DC050100", "signals": {"Voltage": 1.5, ...}, "units": {"Voltage": "V", ...},
   "labels": {"Enable": "on", ...}}
A frame whose identifier the DBC does not know has "name": null and an "error"; so does one
whose DLC differs from the DBC's. Exit status: 0, or 1 when a line could not be parsed (each
is reported on stderr with its line number), 2 when the DBC cannot be loaded.

Needs python3-canmatrix (Debian); run it with /usr/bin/python3 when another python3 is first
in PATH.
"""
import argparse
import decimal
import json
import logging
import os
import re
import sys

# canmatrix warns on import about optional formats it cannot load; only its DBC parser matters.
logging.getLogger("canmatrix").setLevel(logging.ERROR)
try:
    import canmatrix
    import canmatrix.formats
except ImportError:
    sys.stderr.write("decode_candump: needs python3-canmatrix (apt-get install python3-canmatrix);"
                     " run with /usr/bin/python3\n")
    sys.exit(2)

# The can-utils text format, as in include/diff_drive_can/core/protocol/can_frame_text.h: standard 11-bit
# identifiers of 3 hex digits, 0..8 data bytes with an optional "." between bytes, and the
# optional direction flag R/T of `candump -L -x` and asc2log.
LINE = re.compile(r"^\((\d{1,12})\.(\d{1,9})\) (\S{1,15}) ([0-9A-Fa-f]{3})#"
                  r"((?:[0-9A-Fa-f]{2}(?:\.(?=[0-9A-Fa-f]))?){0,8})(?: ([RT]))?\s*$")


def default_dbc():
    """The DBC beside the script in the source tree, or in the installed share directory."""
    here = os.path.dirname(os.path.realpath(__file__))
    candidates = [os.path.join(here, "..", "doc", "diff_drive_can.dbc"),
                  os.path.join(here, "..", "..", "share", "diff_drive_can", "doc",
                               "diff_drive_can.dbc")]
    for path in candidates:
        if os.path.isfile(path):
            return os.path.normpath(path)
    return os.path.normpath(candidates[0])


class WarningCounter(logging.Handler):
    def __init__(self):
        super().__init__(level=logging.WARNING)
        self.messages = []

    def emit(self, record):
        self.messages.append(record.getMessage())


def load_dbc(path, strict=False):
    """Loads the DBC; with strict, any warning of canmatrix's parser is an error."""
    counter = WarningCounter()
    logger = logging.getLogger("canmatrix")
    if strict:
        logger.setLevel(logging.WARNING)
        logger.addHandler(counter)
    try:
        db = canmatrix.formats.loadp_flat(path)
    finally:
        logger.removeHandler(counter)
        logger.setLevel(logging.ERROR)
    if db is None or not db.frames:
        raise ValueError("no messages in %s" % path)
    if counter.messages:
        raise ValueError("%s: %s" % (path, "; ".join(counter.messages)))
    return db


def parse_line(line):
    """`(1700000000.123456) can0 201#DC050100 R` → (time [s], iface, id, bytes, R/T/None),
    or None when the line is not in that format."""
    m = LINE.match(line.rstrip("\r\n"))
    if not m:
        return None
    stamp = float(m.group(1) + "." + m.group(2))
    data = bytes.fromhex(m.group(5).replace(".", ""))
    return stamp, m.group(3), int(m.group(4), 16), data, m.group(6)


def plain_number(value, signal):
    """Decimal from canmatrix → int for integer-scaled signals, float otherwise."""
    value = decimal.Decimal(value)
    if value == value.to_integral_value() and decimal.Decimal(signal.factor) % 1 == 0:
        return int(value)
    return float(value)


def decode_frame(db, stamp, iface, can_id, data, direction=None):
    record = {"time": stamp, "iface": iface, "dir": direction, "id": can_id, "name": None,
              "data": data.hex().upper(), "signals": {}, "units": {}, "labels": {}}
    frame = db.frame_by_id(canmatrix.ArbitrationId(can_id, extended=False))
    if frame is None:
        record["error"] = "unknown id 0x%03X" % can_id
        return record
    record["name"] = frame.name
    if len(data) != frame.size:
        record["error"] = "DLC %d, expected %d" % (len(data), frame.size)
        return record
    for name, decoded in frame.decode(bytearray(data)).items():
        signal = decoded.signal
        record["signals"][name] = plain_number(decoded.phys_value, signal)
        if signal.unit:
            record["units"][name] = signal.unit
        if signal.values and decoded.raw_value in signal.values:
            record["labels"][name] = signal.values[decoded.raw_value]
    return record


def format_text(record):
    head = "%.6f %s %s" % (record["time"], record["iface"], record["name"] or "0x%03X" % record["id"])
    if "error" in record:
        return "%s %s (%s)" % (head, record["data"], record["error"])
    fields = []
    for name, value in record["signals"].items():
        shown = record["labels"].get(name, value)
        field = "%s=%s" % (name, shown)
        if name in record["units"]:
            field += " " + record["units"][name]
        fields.append(field)
    return head + " " + " ".join(fields)


def main(argv):
    parser = argparse.ArgumentParser(
        description="Decode a candump -L log with the diff_drive_can DBC.",
        epilog="example: candump -L can0 | %(prog)s -")
    parser.add_argument("log", nargs="?", help="candump -L log file, or - for standard input")
    parser.add_argument("--dbc", default=default_dbc(), help="DBC file (default: %(default)s)")
    parser.add_argument("--json", action="store_true", help="one JSON object per frame")
    parser.add_argument("--check-dbc", action="store_true",
                        help="only load the DBC and fail on any parser warning")
    args = parser.parse_args(argv)
    if args.log is None and not args.check_dbc:
        parser.error("a log file (or -) is required")

    try:
        db = load_dbc(args.dbc, strict=args.check_dbc)
    except (OSError, ValueError) as e:
        sys.stderr.write("decode_candump: cannot load DBC: %s\n" % e)
        return 2
    if args.check_dbc:
        print("%s: %d messages, %d signals" % (args.dbc, len(db.frames),
                                             sum(len(f.signals) for f in db.frames)))
        if args.log is None:
            return 0

    live = args.log == "-"
    stream = sys.stdin if live else open(args.log, encoding="ascii", errors="replace")
    bad_lines = 0
    with stream:
        for number, line in enumerate(stream, 1):
            if not line.strip():
                continue
            parsed = parse_line(line)
            if parsed is None:
                bad_lines += 1
                sys.stderr.write("decode_candump: line %d not in candump -L format: %s\n"
                                 % (number, line.rstrip()))
                continue
            record = decode_frame(db, *parsed)
            try:
                print(json.dumps(record) if args.json else format_text(record), flush=live)
            except BrokenPipeError:  # e.g. piped into head: stop quietly
                sys.stdout = open(os.devnull, "w")
                return 0
    return 1 if bad_lines else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
