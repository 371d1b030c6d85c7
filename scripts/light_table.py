#!/usr/bin/env python3
"""Per-class detection table of `fieldsim compare` runs (docs/experiments.md, "Local light").

usage: light_table.py [LABEL=DIR ...] [--from S --to S] [--rate HZ] [--paired A B]

Each DIR is a `fieldsim compare --out` directory (one filter mode); every
DIR/SCENARIO/DETECTOR/LOCALIZER/seed-*/detections.csv of the first localizer found is
read (detections do not depend on the localizer). Per scenario and class (the `class`
column: goal, beacon, ball, post): detected / visible = rows with status `hit` over `hit`
+ `missed`, distance MAE = mean |est_dist_m - true_dist_m| over the hits, false positives
= rows with status `false`. `--from/--to` keep frames with t = frame / rate in [from, to).
`--paired A B` (two of the labels) also prints, per scenario and class, the paired
difference A − B over the seeds of each seed's detection rate (points) and distance MAE
(cm), with a 95 % bootstrap interval (2 000 resamples, random.Random(1), as
scripts/paired.py). Stdlib only.
"""
import csv
import glob
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from paired import boot, verdict  # noqa: E402  (the same bootstrap and verdicts)


def main():
    args = sys.argv[1:]
    t_lo, t_hi, rate = 0.0, 1e18, 30.0
    modes = []
    paired = None
    i = 0
    while i < len(args):
        a = args[i]
        if a == "--from":
            t_lo = float(args[i + 1]); i += 2; continue
        if a == "--to":
            t_hi = float(args[i + 1]); i += 2; continue
        if a == "--paired":
            paired = (args[i + 1], args[i + 2]); i += 3; continue
        if a == "--rate":
            rate = float(args[i + 1]); i += 2; continue
        label, _, d = a.partition("=")
        modes.append((label, d or label))
        i += 1
    if not modes:
        sys.exit(__doc__)
    print("| scenario | filters | seeds | class | detected / visible | dist. MAE m | false pos. |")
    print("|---|---|---:|---|---:|---:|---:|")
    seed_stats = {}
    scens = sorted({os.path.basename(p) for _, d in modes for p in glob.glob(os.path.join(d, "*")) if os.path.isdir(p)})
    for scen in scens:
        for label, d in modes:
            locs = sorted(glob.glob(os.path.join(d, scen, "*", "*")))
            if not locs:
                continue
            seeds = sorted(glob.glob(os.path.join(locs[0], "seed-*")))
            per = {}
            for s in seeds:
                mine = {}
                with open(os.path.join(s, "detections.csv")) as f:
                    for r in csv.DictReader(f):
                        t = int(r["frame"]) / rate
                        if not (t_lo <= t < t_hi):
                            continue
                        st = r["status"]
                        for c in (per.setdefault(r["class"], [0, 0, 0, 0.0]),
                                  mine.setdefault(r["class"], [0, 0, 0, 0.0])):
                            if st == "hit":
                                c[0] += 1
                                c[3] += abs(float(r["est_dist_m"]) - float(r["true_dist_m"]))
                            elif st == "missed":
                                c[1] += 1
                            elif st == "false":
                                c[2] += 1
                seed_stats.setdefault((scen, label), {})[os.path.basename(s)] = mine
            for cls in ["goal", "beacon", "post", "ball"]:
                if cls not in per:
                    continue
                hit, miss, fp, err = per[cls]
                vis = hit + miss
                rate_s = f"{100 * hit / vis:.1f} % ({hit}/{vis})" if vis else "–"
                mae = f"{err / hit:.3f}" if hit else "–"
                print(f"| {scen} | {label} | {len(seeds)} | {cls} | {rate_s} | {mae} | {fp} |")

    if paired:
        a, b = paired
        print()
        print(f"| scenario | class | seeds | detected, {a} − {b} (points) | dist. MAE, {a} − {b} (cm) |")
        print("|---|---|---:|---|---|")
        for scen in scens:
            sa, sb = seed_stats.get((scen, a), {}), seed_stats.get((scen, b), {})
            common = sorted(set(sa) & set(sb))
            for cls in ["goal", "beacon", "post", "ball"]:
                rate, mae = [], []
                for sd in common:
                    ca, cb = sa[sd].get(cls), sb[sd].get(cls)
                    if not ca or not cb or not ca[0] + ca[1] or not cb[0] + cb[1]:
                        continue
                    rate.append(100 * (ca[0] / (ca[0] + ca[1]) - cb[0] / (cb[0] + cb[1])))
                    if ca[0] and cb[0]:
                        mae.append(100 * (ca[3] / ca[0] - cb[3] / cb[0]))
                if not rate:
                    continue
                cell = []
                for v in (rate, mae):
                    if not v:
                        cell.append("–")
                        continue
                    m, lo, hi = boot(v)
                    cell.append(f"{m:+.2f} [{lo:+.2f}, {hi:+.2f}], {verdict(lo, hi)}")
                print(f"| {scen} | {cls} | {len(rate)} | {cell[0]} | {cell[1]} |")


if __name__ == "__main__":
    main()
