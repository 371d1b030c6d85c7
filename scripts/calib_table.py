#!/usr/bin/env python3
"""Static vs automatic calibration from `fieldsim compare` output (scripts/calib_compare.sh).

For OUT/{static,auto}/SCENARIO/scanlines/vision/seed-*/:
* goal detection rate: goal rows of detections.csv with status `hit` over `hit` + `missed`
  (the landmark was visible: the harness's detected / visible);
* goal distance MAE: mean |est_dist_m - true_dist_m| over the hits;
* goal false positives: goal rows with status `false`;
* position MAE / SD: pos_err_m of frames.csv, for the `vision` localizer (least-squares
  triangulation from each frame's percepts, holding its pose between fixes: the thesis's
  vision-only estimate) and the `ekf` (odometry + the same percepts).
Per scenario over all frames (Table 6.13's layout) and per 10 s window A/B/C (Table 6.14's
routes; the light changes at 10 s, or 15 s for the window gradient). Means over all
frames of all seeds. Stdlib only.
"""
import csv
import glob
import math
import os
import sys

SCENARIOS = ["lighting-up", "lighting-down", "lighting-window-gradient"]
WINDOWS = [("A", 0.0, 10.0), ("B", 10.0, 20.0), ("C", 20.0, 1e9)]


LOCALIZERS = ["vision", "ekf"]


def position(out, mode, scen, loc, t_lo, t_hi):
    perr = []
    for d in sorted(glob.glob(os.path.join(out, mode, scen, "scanlines", loc, "seed-*"))):
        with open(os.path.join(d, "frames.csv")) as f:
            for r in csv.DictReader(f):
                if t_lo <= float(r["t_s"]) < t_hi:
                    perr.append(float(r["pos_err_m"]))
    if not perr:
        return "–"
    m = sum(perr) / len(perr)
    sd = math.sqrt(sum((x - m) ** 2 for x in perr) / len(perr))
    return f"{100 * m:.1f} ({100 * sd:.1f})"


def stats(out, mode, scen, t_lo=0.0, t_hi=1e9):
    hits = missed = false = 0
    derr = []
    perr = []
    seeds = sorted(glob.glob(os.path.join(out, mode, scen, "scanlines", "vision", "seed-*")))
    for d in seeds:
        times = {}
        with open(os.path.join(d, "frames.csv")) as f:
            for r in csv.DictReader(f):
                t = float(r["t_s"])
                times[r["frame"]] = t
                if t_lo <= t < t_hi:
                    perr.append(float(r["pos_err_m"]))
        with open(os.path.join(d, "detections.csv")) as f:
            for r in csv.DictReader(f):
                if r["class"] != "goal":
                    continue
                t = times.get(r["frame"], -1.0)
                if not (t_lo <= t < t_hi):
                    continue
                s = r["status"]
                if s == "hit":
                    hits += 1
                    derr.append(abs(float(r["est_dist_m"]) - float(r["true_dist_m"])))
                elif s == "missed":
                    missed += 1
                elif s.startswith("false"):
                    false += 1
    mean = lambda v: sum(v) / len(v) if v else float("nan")
    sd = lambda v: math.sqrt(sum((x - mean(v)) ** 2 for x in v) / len(v)) if v else float("nan")
    rate = hits / (hits + missed) if hits + missed else float("nan")
    return dict(seeds=len(seeds), rate=rate, hits=hits, vis=hits + missed, false=false,
                dmae=mean(derr), pmae=mean(perr), psd=sd(perr))


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "out/calibration"
    print("| scenario | window | filters | seeds | goal detected / visible | goal dist. MAE cm | goal false pos. | "
          + " | ".join(f"{l} position MAE cm (SD)" for l in LOCALIZERS) + " |")
    print("|---|---|---|---:|---:|---:|---:|" + "---:|" * len(LOCALIZERS))
    for scen in SCENARIOS:
        for name, lo, hi in [("all", 0.0, 1e9)] + WINDOWS:
            for mode in ["static", "auto"]:
                s = stats(out, mode, scen, lo, hi)
                print(f"| {scen} | {name} | {mode} | {s['seeds']} | {100 * s['rate']:.1f} % ({s['hits']}/{s['vis']}) "
                      f"| {100 * s['dmae']:.1f} | {s['false']} | "
                      + " | ".join(position(out, mode, scen, l, lo, hi) for l in LOCALIZERS) + " |")


if __name__ == "__main__":
    main()
