#!/usr/bin/env python3
"""Re-plots a run recorded by drive_path.py and prints its table of odometry errors.

Usage:
  plot_run.py RUN.csv OUT.png      e.g. plot_run.py /tmp/diff_drive_can_run.csv /tmp/run.png

RUN.csv has the columns source,t,x,y,theta,v,w (source odom or ground_truth; s, m, rad, m/s,
rad/s), as drive_path.py writes it. The analysis (each trajectory relative to its first pose,
samples paired by nearest time stamp) and the plot are drive_path.py's, imported from this
script's directory. Needs no ROS master. Exit status: 0, 1 when the CSV cannot be read or
the PNG cannot be written, 2 on a usage error.
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import drive_path  # noqa: E402  (found through the line above)


def main(argv):
    parser = argparse.ArgumentParser(
        prog="plot_run.py",
        description="Re-plot a drive_path.py run (CSV) and print its odometry error table.",
        epilog="example: plot_run.py /tmp/diff_drive_can_run.csv /tmp/run.png")
    parser.add_argument("csv", metavar="RUN.csv", help="CSV written by drive_path.py")
    parser.add_argument("png", metavar="OUT.png", help="plot to write")
    args = parser.parse_args(argv)
    try:
        odom, truth = drive_path.read_csv(args.csv)
        summary = drive_path.compare(odom, truth)
    except OSError as err:
        sys.stderr.write("plot_run: cannot read %s: %s\n" % (args.csv, err.strerror or err))
        return 1
    except ValueError as err:
        sys.stderr.write("plot_run: %s\n" % err)
        return 1
    try:
        drive_path.plot(summary, args.png, title=os.path.basename(args.csv))
    except OSError as err:
        sys.stderr.write("plot_run: cannot write %s: %s\n" % (args.png, err.strerror or err))
        return 1
    print("plot_run: wrote %s" % args.png)
    print(drive_path.format_table(summary))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
