#!/usr/bin/env python3
"""Plots measured V against the identified model's simulated V on the validation segment.

Usage: plot_identification.py SEGMENT.csv OUT.png
SEGMENT.csv is what `identify --csv` (or --plot) writes: t,v_meas,w_meas,v_sim,w_sim.
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    if len(sys.argv) != 3:
        print(__doc__, file=sys.stderr)
        return 1
    cols = {k: [] for k in ("t", "v_meas", "w_meas", "v_sim", "w_sim")}
    with open(sys.argv[1], newline="") as f:
        for row in csv.DictReader(f):
            for k in cols:
                cols[k].append(float(row[k]))
    if not cols["t"]:
        print("plot_identification: %s holds no samples" % sys.argv[1], file=sys.stderr)
        return 1
    fig, axes = plt.subplots(3, 1, figsize=(10, 8), sharex=True)
    for ax, key, label in ((axes[0], "v", "v [m/s]"), (axes[1], "w", "ω [rad/s]")):
        ax.plot(cols["t"], cols[key + "_meas"], label="measured (encoders, Savitzky–Golay)", lw=1.2)
        ax.plot(cols["t"], cols[key + "_sim"], "--", label="identified model, simulated", lw=1.2)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    axes[2].plot(cols["t"], [m - s for m, s in zip(cols["v_meas"], cols["v_sim"])], label="v error [m/s]")
    axes[2].plot(cols["t"], [m - s for m, s in zip(cols["w_meas"], cols["w_sim"])], label="ω error [rad/s]")
    axes[2].set_ylabel("measured − simulated")
    axes[2].set_xlabel("t [s] (validation segment, not used for fitting)")
    axes[2].grid(True, alpha=0.3)
    axes[2].legend(loc="upper right", fontsize=8)
    fig.suptitle("Identified M_V, B_V: measured vs simulated twist")
    fig.tight_layout()
    fig.savefig(sys.argv[2], dpi=100)
    return 0


if __name__ == "__main__":
    sys.exit(main())
