#!/usr/bin/env python3
"""Writes doc/BENCHMARKS.md (and doc/bench/*.png) from one scripts/bench run.

Inputs: the Google Benchmark JSON of bench_core (medians of the repetitions), the JSON that
bench_odometry_accuracy and bench_twist_lag print, and the JSON and CSV bench_tracking writes. Every number in the report comes from these
files; the machine (CPU model from /proc/cpuinfo), the build, the date and the command are
stated with every table. Prints the core costs (one line each) on stdout.
"""
import argparse
import glob
import json
import os
import platform

TARGETS = {  # benchmark name -> target [ns]
    "odometry/package_covariance_on": 15.0,
    "controller/limiter_and_wheel_speed_controller": 30.0,
    "observer/update": 30.0,
    "frame/feedback_encode_decode": 15.0,
    "frame/command_encode_decode": 15.0,
}
ODOMETRY_SPEEDUP_TARGET = 2.8  # ddc / this package, covariance on
BUSY_CV = 0.05  # a coefficient of variation above this across repetitions: a busy machine
LABELS = {
    "odometry/ddc": "ros_controllers ddc `Odometry::update` (anchor, rolling window 10)",
    "odometry/package_covariance_off": "this package `Odometry::update`, covariance off",
    "odometry/package_covariance_on": "this package `Odometry::update`, covariance on (as the odometry node runs it)",
    "odometry/package_covariance_on_with_queries":
        "this package, covariance on + `poseCovariance()` + `twistCovariance()` (the node's per-sample work)",
    "controller/limiter_and_wheel_speed_controller":
        "`TwistLimiter::limit` + `WheelSpeedController::update` (base_controller.yaml limits)",
    "observer/update": "`DisturbanceObserver::update` (one 100 Hz period)",
    "frame/feedback_encode_decode": "`encodeFeedback` + `decodeFeedback` (one feedback frame)",
    "frame/command_encode_decode": "`encodeCommand` + `decodeCommand` (one command frame)",
}
SUMMARY = {
    "odometry/ddc": "ddc odometry update",
    "odometry/package_covariance_off": "odometry update, covariance off",
    "odometry/package_covariance_on": "odometry update, covariance on",
    "odometry/package_covariance_on_with_queries": "odometry update + covariance queries",
    "controller/limiter_and_wheel_speed_controller": "limiter + controller step",
    "observer/update": "disturbance observer update",
    "frame/feedback_encode_decode": "feedback frame encode + decode",
    "frame/command_encode_decode": "command frame encode + decode",
}
STEP_STYLES = {  # overlapping curves stay visible
    "this package": {"lw": 2.5, "ls": "--"},
    "1-period difference": {"lw": 1.2, "ls": ":"},
}
ESTIMATORS = ["ros_controllers ddc", "this package", "Euler, 1-period difference"]
TWIST_ESTIMATORS = ["ros_controllers ddc", "this package", "1-period difference"]


def cpu_model():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def core_results(core):
    """name -> {wall, cpu, cv, reps}: medians when repetitions were aggregated."""
    runs, medians, cvs = {}, {}, {}
    for b in core["benchmarks"]:
        name = b.get("run_name", b["name"])
        scale = {"ns": 1.0, "us": 1e3, "ms": 1e6, "s": 1e9}[b.get("time_unit", "ns")]
        times = (b["real_time"] * scale, b["cpu_time"] * scale)
        if b.get("run_type") == "aggregate":
            if b.get("aggregate_name") == "median":
                medians[name] = times + (b.get("repetitions", 0),)
            elif b.get("aggregate_name") == "cv":
                cvs[name] = b["real_time"]
        else:
            runs.setdefault(name, []).append(times)
    out = {}
    names = list(dict.fromkeys(list(medians) + list(runs)))
    order = list(LABELS)
    names.sort(key=lambda n: order.index(n) if n in order else len(order))
    for name in names:
        if name in medians:
            wall, cpu, reps = medians[name]
        else:
            ts = sorted(runs[name])
            wall, cpu, reps = ts[len(ts) // 2][0], ts[len(ts) // 2][1], len(ts)
        out[name] = {"wall": wall, "cpu": cpu, "cv": cvs.get(name), "reps": reps}
    return out


def fmt(x, digits=3):
    return "%.*g" % (digits, x)


def library_build(build_type):
    """The Google Benchmark library's build, and why a debug one does not bias the numbers."""
    if build_type != "debug":
        return "Google Benchmark library built as %s" % build_type
    return ("Google Benchmark library: Debian's build without NDEBUG (\"debug\"), which only "
            "starts, stops and reports each batch of iterations; the timed loop "
            "(`for (auto _ : state)`) is inline in benchmark.h and compiled here in Release, so "
            "the per-iteration numbers hold")


class Report:
    def __init__(self, args, core):
        ctx = core["context"]
        self.caption = (
            "*Machine: %s (%s logical CPUs, %s MHz), kernel %s, load average at the start %s, "
            "pinned: %s. Build: %s; %s. Date: %s. Command: `%s`.*"
            % (cpu_model(), ctx.get("num_cpus", "?"), ctx.get("mhz_per_cpu", "?"),
               platform.release(), ", ".join("%.2f" % x for x in ctx.get("load_avg", [])) or "?",
               args.cpu, ctx.get("build", "?").strip(),
               library_build(ctx.get("library_build_type", "?")), ctx.get("date", "?"),
               args.command))
        self.anchor = ctx.get("anchor", "anchor unavailable")
        self.odometry_input = ctx.get("odometry_input", "?")
        self.have_anchor = self.anchor != "anchor unavailable"
        self.lines = []

    def add(self, *lines):
        self.lines.extend(lines)

    def table(self, header, rows):
        self.add("| " + " | ".join(header) + " |", "| " + " | ".join("---" for _ in header) + " |")
        for r in rows:
            self.add("| " + " | ".join(str(c) for c in r) + " |")
        self.add("", self.caption, "")


def core_section(rep, res):
    rep.add("## Core costs, side by side with the anchor", "",
            "ns per call, median of the repetitions (wall time; CPU time next to it — where the two "
            "differ the machine was busy). Odometry input: %s, replayed in a loop. "
            "`bench/core_benchmark.cpp`." % rep.odometry_input, "")
    ddc = res.get("odometry/ddc")
    rows = []
    for name, r in res.items():
        if not name.startswith("odometry/package"):
            ratio = "—"
        elif ddc:
            ratio = "%.2f× faster" % (ddc["wall"] / r["wall"])
        else:
            ratio = "anchor unavailable"
        target = TARGETS.get(name)
        verdict = ""
        if target is not None:
            verdict = ("≤ %g ns: met" % target if r["wall"] <= target else
                       "≤ %g ns: missed by %s ns" % (target, fmt(r["wall"] - target)))
            if name == "odometry/package_covariance_on":
                if ddc:
                    speedup = ddc["wall"] / r["wall"]
                    verdict += "; ≥ %.1f× ddc: %s" % (
                        ODOMETRY_SPEEDUP_TARGET, "met" if speedup >= ODOMETRY_SPEEDUP_TARGET
                        else "missed (%.2f×)" % speedup)
                else:
                    verdict += "; ≥ %.1f× ddc: anchor unavailable" % ODOMETRY_SPEEDUP_TARGET
        cv = "%.1f %%" % (100 * r["cv"]) if r["cv"] is not None else "—"
        rows.append([LABELS.get(name, name), fmt(r["wall"]), fmt(r["cpu"]), cv, r["reps"], ratio,
                     verdict])
    if not ddc:
        rows.insert(0, [LABELS["odometry/ddc"], "anchor unavailable", "anchor unavailable", "—", "—",
                        "—", ""])
    cvs = [r["cv"] for r in res.values() if r["cv"] is not None]
    busy = [r for r in res.values() if r["cpu"] > 0 and r["wall"] > 1.1 * r["cpu"]]
    if (cvs and max(cvs) > BUSY_CV) or busy:
        rep.add("**This run was on a busy machine** (largest CV %s, wall above CPU time for %d of "
                "%d benchmarks): its numbers and ratios are not the code's; run `scripts/bench` "
                "again on an idle machine." % ("%.0f %%" % (100 * max(cvs)) if cvs else "—",
                                              len(busy), len(res)), "")
    rep.table(["", "median ns (wall)", "median ns (CPU)", "CV", "repetitions",
               "vs ddc (same run)", "target"], rows)
    rep.add("Anchor: %s, `diff_drive_controller/src/odometry.cpp` and `include/diff_drive_controller/"
            "odometry.h` compiled unmodified into the same binary (`bench/core_benchmark.cpp`)."
            % (rep.anchor if rep.have_anchor else "**anchor unavailable** (no `ANCHOR_SRC`, no "
               "network to clone it)"), "",
            "Where the cost goes: this package's update has no libm call and one division per "
            "period (1/span of the twist window; Taylor series of sinc, sin, cos of Δθ/2; the "
            "heading's cos/sin carried by angle addition), compensated sums for x, y, θ and a windowed twist; the covariance adds the "
            "closed-form F·P·Fᵀ and J·M·Jᵀ updates of six entries. ddc calls sincos once or twice "
            "per update, through a `boost::function`, and updates two boost rolling means. "
            "Absolute targets were set on a faster CPU than some that run this script; the ratio "
            "to the anchor in the same run is the portable number.", "")


def accuracy_section(rep, acc):
    rows = acc["rows"]
    names = [e for e in ESTIMATORS if any(r["estimator"] == e for r in rows)]
    rep.add("## Accuracy, side by side", "",
            "Identical wheel streams to every estimator: %g m paths at %g m/s (circle; square with "
            "quarter turns on the spot at π/4 rad/s; figure eight of two opposite circles) at 20, 50 "
            "and 100 Hz with exact sample stamps. *On a sample*: every speed change falls on a "
            "sample; *mid-period*: the path starts half a period after a sample, so every change "
            "falls in the middle of a period (no integrator is exact across such a step). Error: "
            "distance between the estimated and the closed-form position (long double), the largest "
            "over all samples and the one at the end. `bench/odometry_accuracy.cpp`."
            % (acc["length_m"], acc["speed_mps"]), "")
    if "ros_controllers ddc" not in names:
        names.insert(0, "ros_controllers ddc")
    for encoders, unit in (("exact", "m"), ("quantised", "%")):
        if encoders == "exact":
            rep.add("### Exact wheel angles: position error [m], max along the path / at the end", "")
        else:
            rep.add("### Simulator's %d-count encoders (quantised): position error in %% of the "
                    "distance, max / at the end" % acc["counts_per_rev"], "")
        table = []
        keys = []
        for r in rows:
            if r["encoders"] != encoders:
                continue
            key = (r["path"], r["rate_hz"], r["changes"])
            if key not in keys:
                keys.append(key)
        for key in keys:
            cells = list(key[:1]) + ["%g Hz" % key[1], key[2]]
            for e in names:
                hit = [r for r in rows if (r["path"], r["rate_hz"], r["changes"]) == key
                       and r["estimator"] == e and r["encoders"] == encoders]
                if not hit:
                    cells.append("anchor unavailable")
                    continue
                mx, fin = hit[0]["max_position_m"], hit[0]["final_position_m"]
                if unit == "%":
                    mx, fin = 100 * mx / acc["length_m"], 100 * fin / acc["length_m"]
                cells.append("%.2e / %.2e" % (mx, fin))
            table.append(cells)
        rep.table(["path", "rate", "speed changes"] + names, table)


def twist_section(rep, tw, out_dir):
    rows = tw["rows"]
    names = [e for e in TWIST_ESTIMATORS if any(r["estimator"] == e for r in rows)]
    rep.add("## Twist lag and noise, side by side", "",
            "ddc's rolling mean over 10 samples (its default `velocity_rolling_window_size`) against "
            "this package's 0.05 s window (the odometry node's `velocity_window`), and a one-period "
            "difference for reference. *Step*: v 0 → %g m/s and ω 0 → %g rad/s on a sample; lag = "
            "periods until v and ω stay within %g %% of the step. *Ramp*: %g m/s², %g rad/s² from "
            "rest, exact encoders; lag = mean of (true − reported)/(slope·period) over the ramp's "
            "second half. *Noise*: constant v = %g m/s, ω = %g rad/s with the simulator's %d-count "
            "encoders, RMS of reported − true after the first second. `bench/twist_lag.cpp`."
            % (tw["step"]["v"], tw["step"]["omega"], 100 * tw["step"]["settled_fraction"],
               tw["ramp"]["a"], tw["ramp"]["alpha"], tw["step"]["v"], tw["step"]["omega"],
               tw["counts_per_rev"]), "")
    table = []
    for rate in sorted({r["rate_hz"] for r in rows}):
        for e in (["ros_controllers ddc"] if "ros_controllers ddc" not in names else []) + names:
            hit = [r for r in rows if r["rate_hz"] == rate and r["estimator"] == e]
            if not hit:
                table.append(["%g Hz" % rate, e] + ["anchor unavailable"] * 5)
                continue
            r = hit[0]
            table.append(["%g Hz" % rate, e, "%g" % r["step_lag_periods"],
                          "%.2f" % r["ramp_lag_periods_v"], "%.2f" % r["ramp_lag_periods_omega"],
                          "%.3g" % (1e3 * r["rms_v_mps"]), "%.3g" % (1e3 * r["rms_omega_radps"])])
    rep.add("ddc's window is a number of samples, so its length in seconds shrinks as the rate "
            "grows; this package's is a time, so it holds more samples as the rate grows. A longer "
            "window averages more quantisation noise and lags more; `velocity_window` sets the "
            "trade.", "")
    rep.table(["rate", "estimator", "step: periods to settle", "ramp lag v [periods]",
               "ramp lag ω [periods]", "RMS v noise [mm/s]", "RMS ω noise [mrad/s]"], table)
    plot = plot_step(tw, out_dir)
    if plot:
        rep.add("![Twist step response](%s)" % plot, "",
                "*The linear speed each estimator reports around the step (periods after it), "
                "exact encoders.* " + rep.caption, "")


def plot_step(tw, out_dir):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return None
    rates = sorted({r["rate_hz"] for r in tw["rows"]})
    fig, axes = plt.subplots(1, len(rates), figsize=(4 * len(rates), 3.2), sharey=True)
    for ax, rate in zip(axes, rates):
        k_step = int(round(tw["step"]["at_s"] * rate))
        ks = range(-3, 16)
        ax.step(list(ks), [tw["step"]["v"] if k >= 0 else 0.0 for k in ks], where="post",
                color="k", lw=1, label="true")
        for r in tw["rows"]:
            if r["rate_hz"] != rate:
                continue
            v = r["step_v"]
            style = STEP_STYLES.get(r["estimator"], {})
            ax.step(list(ks), [v[k_step + k] for k in ks], where="post", label=r["estimator"],
                    **style)
        ax.set_title("%g Hz" % rate)
        ax.set_xlabel("periods after the step")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("v [m/s]")
    axes[-1].legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    os.makedirs(os.path.join(out_dir, "bench"), exist_ok=True)
    fig.savefig(os.path.join(out_dir, "bench", "twist_step.png"), dpi=90)
    plt.close(fig)
    return "bench/twist_step.png"


TRACKING_MODES = ["feed-forward + PI", "PI only", "feed-forward only"]
TRACKING_STYLES = {  # reference black, the shipped mode on top
    "feed-forward + PI": {"lw": 1.6, "zorder": 4},
    "PI only": {"lw": 1.2, "zorder": 3},
    "feed-forward only": {"lw": 1.2, "ls": "--", "zorder": 2},
}


def tracking_section(rep, tr, csv_path, out_dir):
    rows = tr["rows"]
    ch, sq = tr["chirp"], tr["square"]
    durations = {r["signal"]: r["duration_s"] for r in rows}
    rep.add("## Tracking: feed-forward vs PI", "",
            "The base controller's loop (`BaseControlLoop`: limiter, feed-forward, PI) on motor_sim's "
            "robot (`%s`: `SimulatedBase` at 1 kHz behind two `SimulatedMotorController`s, commands "
            "through the 1 mV frames, %g-count encoders sampled at 200 Hz, the 20 ms measurement "
            "window with its lag predicted), at 100 Hz, with config/base_controller.yaml's limits "
            "and gains (k_p = %g V·s/rad, k_i = %g V/rad) in all three modes: *feed-forward + PI* "
            "as shipped, *PI only* (`feed_forward: false`, E = sat(k_p·e + k_i·∫e dt)) and "
            "*feed-forward only* (`open_loop: true`, E = sat(E_ff)); E_ff uses the simulated "
            "robot's own M_V, B_V. *Chirp*: v and ω = A·sin(2π(f₀t + (f₁ − f₀)t²/2T)), %g → %g Hz "
            "over %g s, A = %g m/s and %g rad/s, reduced above the frequency where A·2πf would "
            "pass %g of the acceleration limit (the limiter passes the chirp unchanged). "
            "*Square*: ±(%g m/s, %g rad/s), period %g s, %g s; the limiter ramps each edge. "
            "Error per wheel: W_ref − W at each control instant, the reference the loop steers to "
            "against the true wheel speed (the PI's e = W_ref − Ŵ_meas with the true speed), over "
            "the whole run. `bench/tracking.cpp`, `closed_loop_simulation.h`."
            % (tr["robot"].split("/")[-1] if "/" in tr["robot"] else tr["robot"],
               tr["counts_per_wheel_rev"], tr["kp"],
               tr["ki"], ch["f0_hz"], ch["f1_hz"], durations.get("chirp", 0), ch["v"],
               ch["omega"], ch["accel_margin"], sq["v"], sq["omega"], sq["period_s"],
               durations.get("square", 0)), "",
            "Simulated time: the run is deterministic and its numbers do not depend on the "
            "machine or its load (in the vcan guest the wall-clock timing would measure the "
            "guest, not the controller); the machine line below is where it ran.", "")
    table, met = [], True
    for r in rows:
        ratio = r["ratio_to_ff_pi"]
        if r["mode"] == "PI only":
            ok = min(ratio) >= tr["target_ratio"]
            met = met and ok
            target = ("≥ %g×: %s" % (tr["target_ratio"], "met" if ok else
                      "missed (%.1f× on the worse wheel)" % min(ratio)))
        else:
            target = ""
        table.append([r["signal"], r["mode"]] +
                     ["%.4f / %.4f" % tuple(r[k]) for k in ("rms_radps", "max_radps")] +
                     ["—" if r["mode"] == "feed-forward + PI" else "%.1f× / %.1f×" % tuple(ratio),
                      target])
    rep.table(["signal", "mode", "RMS error right / left [rad/s]", "max error right / left [rad/s]",
               "RMS / feed-forward + PI", "target"], table)
    worst = min(min(r["ratio_to_ff_pi"]) for r in rows if r["mode"] == "PI only")
    why = ("With the same gains the PI alone must build every volt from the error it is meant to "
           "remove: it lags wherever the reference moves (the whole chirp, each square edge and "
           "its ramp), while the feed-forward supplies the model's voltage at once.")
    rep.add("Target (feed-forward + PI ≥ %g× lower RMS than PI only, both signals, both "
            "wheels): **%s** (%.1f× on the worse wheel). %s"
            % (tr["target_ratio"], "met" if met else "missed by %.1f×" % (tr["target_ratio"] - worst),
               worst, why), "")
    ff_pi = {r["signal"]: max(r["rms_radps"]) for r in rows if r["mode"] == "feed-forward + PI"}
    ff = {r["signal"]: max(r["rms_radps"]) for r in rows if r["mode"] == "feed-forward only"}
    rep.add("The feed-forward runs on the simulated robot's exact M_V, B_V: feed-forward only is "
            "what the model gives without feedback (%s rad/s RMS, worse wheel, against %s with "
            "the PI). The PI takes what the model gets wrong; with M_V 50 %% too large and B_V "
            "50 %% too small it is what keeps the error bounded (doc/identification.md, "
            "\"Does it help?\"). Its largest errors are at the chirp's fast end and at each square "
            "edge, where the limiter's acceleration steps."
            % (" / ".join("%s %.3f" % (k, ff[k]) for k in ff),
               " / ".join("%.3f" % ff_pi[k] for k in ff if k in ff_pi)), "")
    plot = plot_tracking(csv_path, out_dir)
    if plot:
        rep.add("![Tracking: reference and the three responses](%s)" % plot, "",
                "*Right wheel: the reference W_ref and the true wheel speed W in each mode (top), and "
                "the error W_ref − W (bottom).* "
                + rep.caption, "")


def plot_tracking(csv_path, out_dir):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return None
    import csv
    series = {}
    with open(csv_path) as f:
        for row in csv.DictReader(f):
            s = series.setdefault((row["signal"], row["mode"]), {"t": [], "ref": [], "w": []})
            s["t"].append(float(row["t"]))
            s["ref"].append(float(row["W_ref_right"]))
            s["w"].append(float(row["W_right"]))
    signals = list(dict.fromkeys(k[0] for k in series))
    fig, axes = plt.subplots(2, len(signals), figsize=(6 * len(signals), 6.4), squeeze=False,
                             sharex="col")
    for col, sig in enumerate(signals):
        top, bottom = axes[0][col], axes[1][col]
        ref = series[(sig, TRACKING_MODES[0])]
        top.plot(ref["t"], ref["ref"], color="black", lw=2.2, label="reference W_ref", zorder=1)
        for mode in TRACKING_MODES:
            if (sig, mode) not in series:
                continue
            s = series[(sig, mode)]
            top.plot(s["t"], s["w"], label=mode, **TRACKING_STYLES[mode])
            bottom.plot(s["t"], [r - w for r, w in zip(s["ref"], s["w"])], label=mode,
                        **TRACKING_STYLES[mode])
        top.set_title(sig)
        top.set_ylabel("right wheel W [rad/s]")
        bottom.set_ylabel("error W_ref − W [rad/s]")
        bottom.set_xlabel("t [s]")
        for ax in (top, bottom):
            ax.grid(alpha=0.3)
    axes[0][0].legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    os.makedirs(os.path.join(out_dir, "bench"), exist_ok=True)
    fig.savefig(os.path.join(out_dir, "bench", "tracking.png"), dpi=90)
    plt.close(fig)
    return "bench/tracking.png"


def guest_caption(rep, gt):
    return ("*Guest: user-mode-linux, kernel %s, %s CPU, on the machine of the other tables "
            "(%s). Command: `%s`.*"
            % (gt.get("kernel", "?"), gt.get("cpus", "?"), cpu_model(), rep.command))


def drive_results(drive_dir):
    """{scenario: passed} from scripts/test_suite's NAME.rc files."""
    out = {}
    for rc_file in sorted(glob.glob(os.path.join(drive_dir or "", "rostest_drive_*.rc"))):
        name = os.path.basename(rc_file)[len("rostest_"):-3]
        with open(rc_file) as f:
            out[name] = f.read().strip() == "0"
    return out


def guest_section(rep, gt, drive):
    rep.add("## 1 kHz in the vcan guest", "",
            "The whole simulated stack (roscore, motor_sim, base_controller, odometry: "
            "`bench/timing.launch`) inside `scripts/with-vcan`, the robot driving a circle. The "
            "period is measured on the bus: the kernel receive stamps of the right command frame "
            "(0x201) in a socket of `bench_bus_timing loop`. CPU per node from /proc/PID/stat "
            "(user + system) over the same window, in % of the guest's one CPU. Bus load: every "
            "frame on vcan0 per second, and its share of a 1 Mbit/s bus at 125 bits per 8-byte "
            "frame (with stuffing). `bench/guest_timing.py`.", "")
    if gt is None:
        rep.add("Not measured: the guest run failed (see the output of `scripts/bench`).", "")
        return
    rows = []
    held = None
    for r in gt["rates"]:
        cpu = r["cpu_percent"]
        ok = r["within_10_percent"] >= 0.99 and r.get("seconds", gt.get("seconds", 0)) >= 60
        if r["control_rate"] == 1000 and r.get("realtime_priority", 0) == 0:
            held = (ok, r)
        rows.append(["%g" % r["control_rate"],
                     "SCHED_FIFO %d" % r["realtime_priority"] if r.get("realtime_priority") else
                     "normal", "%g" % r.get("seconds", gt.get("seconds", 0)), "%.1f" % r["rate_hz"], "%.3f / %.3f / %.1f" % (r["p50"], r["p99"],
                                                                             r["max"]),
                     "%.1f %%" % (100 * r["within_10_percent"]),
                     " / ".join("%g" % cpu.get(n, 0) for n in
                                ("base_controller", "motor_sim", "odometry", "rosmaster")),
                     "%.0f (%.0f %%)" % (r["bus_frames_per_s"],
                                         100 * r["bus_frames_per_s"] * 125 / 1e6)])
    rep.add("| control_rate [Hz] | scheduling | over [s] | achieved [Hz] | period p50 / p99 / max [ms] | "
            "within ±10 % | CPU % base_controller / motor_sim / odometry / rosmaster | "
            "bus frames/s (1 Mbit/s load) |",
            "| --- | --- | --- | --- | --- | --- | --- | --- |")
    for row in rows:
        rep.add("| " + " | ".join(row) + " |")
    sc = gt.get("syscalls")
    if sc:
        def top(name):
            return ", ".join("%s %.2f" % kv for kv in list(sc[name]["top"].items())[:5])
        rep.add("", "System calls per control period (strace -c -f for %g s of a run at %g Hz, "
                "%d periods; the feedback comes at 200 Hz whatever the control rate): "
                "base_controller **%.1f** (%s), motor_sim **%.1f** (%s)."
                % (sc["seconds"], sc["control_rate"], sc["periods"],
                   sc["base_controller"]["per_period"], top("base_controller"),
                   sc["motor_sim"]["per_period"], top("motor_sim")))
    rep.add("", guest_caption(rep, gt), "")
    if drive:
        passed = [n for n, ok in drive.items() if ok]
        failed = [n for n, ok in drive.items() if not ok]
        rep.add("Drive scenarios at control_rate 1000 (drive_sim.launch with "
                "DIFF_DRIVE_CAN_TEST_CONTROL_RATE=1000, the same tests and tolerances): "
                "**%d of %d pass**%s." % (len(passed), len(drive),
                                          "; failed: " + ", ".join(failed) if failed else ""), "")
    if held is not None:
        ok, r = held
        rep.add("Target (≥ 99 %% of periods within ±10 %% of 1 ms over 60 s, whole "
                "stack): **%s** (%.1f %%)." % ("met" if ok else "missed", 100 *
                                               r["within_10_percent"]), "")
        if not ok:
            sc = gt.get("syscalls") or {}
            calls = ("base_controller makes %.0f system calls per control period and motor_sim "
                     "%.0f (measured above)" % (sc["base_controller"]["per_period"],
                                                sc["motor_sim"]["per_period"])
                     if sc else "every period costs tens of system calls")
            rep.add("Why: the guest has one CPU for roscore, motor_sim, base_controller, odometry "
                    "and roscpp's threads, and every system call costs about 20 times a native one "
                    "(doc/with-vcan.md, the kernel table: 53 µs for a read and a write with seccomp, "
                    "65 µs under ptrace, 3 µs on the host). At 1 kHz %s; the loop keeps its "
                    "schedule when it runs (period p50 %.3f ms), but the guest's scheduler and "
                    "timer wake it late by more than the ±0.1 ms window in most periods and stall "
                    "it for milliseconds at a time, and the schedule then restarts rather than "
                    "burst (counted as overruns in /diagnostics). Both command frames go out in one "
                    "sendmmsg and the loop reads one clock per wake: that cut base_controller's "
                    "system calls per period by a quarter, not the stalls. SCHED_FIFO for the "
                    "socket loop (`~realtime_priority`) raises the share on time, but on one CPU "
                    "it starves roscpp's threads: wheel_states and /odom then lag by hundreds of "
                    "ms. On a robot, with a native kernel and more than one core, the same loop "
                    "has the costs of the core table above (well under 1 µs of math per period)."
                    % (calls, r["p50"]), "")


def latency_section(rep, gt):
    rep.add("## Latency next to its floor", "",
            "In the same guest, at control_rate 1000 with `bench/timing.launch` and its latency argument "
            "(open loop, no acceleration limits: the command frame's voltage changes in exactly "
            "the period that takes a new cmd_vel). *cmd_vel → command frame*: `bench_bus_timing "
            "latency` publishes cmd_vel (alternating 0.10 / 0.15 m/s, one at a time, at every "
            "phase of the period) and takes the kernel stamp of the first 0x201 frame whose "
            "voltage changed; it includes up to one period of waiting for the loop. *Feedback "
            "frame → /odom*: /odom's stamp is the later kernel receive stamp of the sample's two "
            "feedback frames; the latency is its arrival in the same program (base_controller "
            "→ wheel_states → odometry → /odom: two roscpp hand-offs). Floors: a raw SocketCAN "
            "send → receive between two sockets on vcan0, and a roscpp publish → receive "
            "(std_msgs/Header, tcpNoDelay) between two processes.", "")
    if gt is None or not gt.get("latency"):
        rep.add("Not measured: the guest run failed (see the output of `scripts/bench`).", "")
        return
    by = {r["name"]: r for r in gt["latency"] + gt["floors"]}
    rows = []
    labels = [("cmd_vel_to_command_frame", "cmd_vel publish → command frame on the bus"),
              ("feedback_frame_to_odom", "feedback frame on the bus → /odom received"),
              ("can_send_to_receive", "floor: SocketCAN send → receive"),
              ("ros_publish_to_receive", "floor: roscpp publish → receive")]
    for key, label in labels:
        r = by.get(key)
        if r:
            rows.append([label, r["n"], "%.3f" % r["p50"], "%.3f" % r["p99"], "%.3f" % r["max"]])
    rep.add("| path | samples | p50 [ms] | p99 [ms] | max [ms] |", "| --- | --- | --- | --- | --- |")
    for row in rows:
        rep.add("| " + " | ".join(str(c) for c in row) + " |")
    rep.add("", guest_caption(rep, gt), "")
    can, ros = by.get("can_send_to_receive"), by.get("ros_publish_to_receive")
    if can and ros:
        bound = 2 * (can["p99"] + ros["p99"])
        verdicts = []
        for key, label in labels[:2]:
            r = by.get(key)
            if r:
                verdicts.append("%s p99 %.2f ms: **%s**" % (label, r["p99"],
                                                            "met" if r["p99"] <= bound else "missed"))
        rep.add("Target (each ≤ 2 × the sum of the floors at p99 = %.2f ms): %s. "
                "The cmd_vel path is one roscpp hand-off, up to one period of waiting and one "
                "frame write; the /odom path is two hand-offs, so its fair bound is one more "
                "roscpp floor." % (bound, "; ".join(verdicts)), "")
        missed = by.get("cmd_vel_to_command_frame", {}).get("missed")
        if missed:
            rep.add("Commands whose frame was not found within 200 ms: %d." % missed, "")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--core", required=True)
    ap.add_argument("--accuracy", required=True)
    ap.add_argument("--twist", required=True)
    ap.add_argument("--tracking", required=True, help="bench_tracking --json")
    ap.add_argument("--tracking-csv", required=True, help="bench_tracking --csv")
    ap.add_argument("--out", required=True, help="directory for BENCHMARKS.md and bench/*.png")
    ap.add_argument("--command", required=True, help="the command that made the run")
    ap.add_argument("--cpu", required=True, help="how the run was pinned")
    ap.add_argument("--anchor-pin", required=True, help="the anchor's repository and pinned commit")
    ap.add_argument("--guest", help="bench/guest_timing.py's JSON (absent: the guest run failed)")
    ap.add_argument("--drive1k", help="scripts/test_suite's results of the drive scenarios at 1 kHz")
    args = ap.parse_args()
    gt = None
    if args.guest and os.path.exists(args.guest):
        with open(args.guest) as f:
            gt = json.load(f)
    with open(args.core) as f:
        core = json.load(f)
    with open(args.accuracy) as f:
        acc = json.load(f)
    with open(args.twist) as f:
        tw = json.load(f)
    with open(args.tracking) as f:
        tr = json.load(f)
    os.makedirs(args.out, exist_ok=True)
    rep = Report(args, core)
    res = core_results(core)
    rep.add("# Benchmarks", "",
            "Written by `scripts/bench` (bench/make_report.py) from one run; do not edit by hand. "
            "Anchor: %s (pinned: %s)." % (rep.anchor, args.anchor_pin), "")
    core_section(rep, res)
    accuracy_section(rep, acc)
    twist_section(rep, tw, args.out)
    rep.command = args.command
    guest_section(rep, gt, drive_results(args.drive1k))
    latency_section(rep, gt)
    tracking_section(rep, tr, args.tracking_csv, args.out)
    with open(os.path.join(args.out, "BENCHMARKS.md"), "w") as f:
        f.write("\n".join(rep.lines).rstrip("\n") + "\n")
    ddc = res.get("odometry/ddc")
    for name, r in res.items():
        extra = (" (%.2fx faster than ddc)" % (ddc["wall"] / r["wall"])
                 if ddc and name.startswith("odometry/package") else "")
        print("%-40s %8.1f ns%s" % (SUMMARY.get(name, name), r["wall"], extra))
    print("bench: wrote %s" % os.path.join(args.out, "BENCHMARKS.md"))


if __name__ == "__main__":
    main()
