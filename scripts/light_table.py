#!/usr/bin/env python3
"""Per-class detection table of `fieldsim compare` runs (docs/experiments.md, "Local light").

usage: light_table.py OUT [LABEL=DIR ...] [--from S --to S] [--rate HZ]

Each DIR is a `fieldsim compare --out` directory (one filter mode); every
DIR/SCENARIO/DETECTOR/LOCALIZER/seed-*/detections.csv of the first localizer found is
read (detections do not depend on the localizer). Per scenario and class (the `class`
column: goal, beacon, ball, post): detected / visible = rows with status `hit` over `hit`
+ `missed`, distance MAE = mean |est_dist_m - true_dist_m| over the hits, false positives
= rows with status `false`. `--from/--to` keep frames with t = frame / rate in [from, to).
Stdlib only.
"""
import csv
import glob
import os
import sys


def main():
    args = sys.argv[1:]
    t_lo, t_hi, rate = 0.0, 1e18, 30.0
    modes = []
    i = 0
    while i < len(args):
        a = args[i]
        if a == "--from":
            t_lo = float(args[i + 1]); i += 2; continue
        if a == "--to":
            t_hi = float(args[i + 1]); i += 2; continue
        if a == "--rate":
            rate = float(args[i + 1]); i += 2; continue
        label, _, d = a.partition("=")
        modes.append((label, d or label))
        i += 1
    if not modes:
        sys.exit(__doc__)
    print("| scenario | filters | seeds | class | detected / visible | dist. MAE m | false pos. |")
    print("|---|---|---:|---|---:|---:|---:|")
    scens = sorted({os.path.basename(p) for _, d in modes for p in glob.glob(os.path.join(d, "*")) if os.path.isdir(p)})
    for scen in scens:
        for label, d in modes:
            locs = sorted(glob.glob(os.path.join(d, scen, "*", "*")))
            if not locs:
                continue
            seeds = sorted(glob.glob(os.path.join(locs[0], "seed-*")))
            per = {}
            for s in seeds:
                with open(os.path.join(s, "detections.csv")) as f:
                    for r in csv.DictReader(f):
                        t = int(r["frame"]) / rate
                        if not (t_lo <= t < t_hi):
                            continue
                        c = per.setdefault(r["class"], [0, 0, 0, 0.0])
                        st = r["status"]
                        if st == "hit":
                            c[0] += 1
                            c[3] += abs(float(r["est_dist_m"]) - float(r["true_dist_m"]))
                        elif st == "missed":
                            c[1] += 1
                        elif st == "false":
                            c[2] += 1
            for cls in ["goal", "beacon", "post", "ball"]:
                if cls not in per:
                    continue
                hit, miss, fp, err = per[cls]
                vis = hit + miss
                rate_s = f"{100 * hit / vis:.1f} % ({hit}/{vis})" if vis else "–"
                mae = f"{err / hit:.3f}" if hit else "–"
                print(f"| {scen} | {label} | {len(seeds)} | {cls} | {rate_s} | {mae} | {fp} |")


if __name__ == "__main__":
    main()
