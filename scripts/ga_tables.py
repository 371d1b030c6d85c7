#!/usr/bin/env python3
"""Thesis Tables 6.1-6.9 (GA goal and ball detection) from fieldsim run directories.

Usage: scripts/ga_tables.py [--object goal-opp|ball] [--near 1.0] [--far 2.6] [--paired] LABEL=DIR ...

DIR is a compare output's `<scenario>/<detector>/<localizer>` directory holding
`seed-*/detections.csv`. Test frames: frames whose `object` row (a `hit` or a `missed`
row of the goal, or of the ball with `--object ball`) has the object at a true distance in
[near, far] m and at least half of it visible (`visible_frac` >= 0.5, the harness's
visibility criterion). Detections: the `hit` rows among them (a detection matched to that
object). All seeds are pooled (the thesis averages its ten runs; with equal frame counts
per seed that is the same mean).

Prints, per LABEL, three markdown tables:
  * MAE (cm) of the detections with fitness > 0 / 0.25 / 0.5 / 0.75 and their share of
    the test frames (Tables 6.1/6.2, 6.4/6.5, 6.7);
  * share of test frames detected with an error under 100 / 75 / 50 / 30 cm (6.3, 6.6, 6.8);
  * MAE, Sd of the absolute error, shares under 100 / 75 / 50 / 25 cm (6.9).
Also the per-seed MAE range and the false-positive detections of the object's class
(`goal` or `ball`). With `--paired`, instead of the tables: the paired per-seed
differences of the MAE (fitness > 0) of each LABEL against the first one (seeds matched by
their `seed-N` directory), with scripts/paired.py's 95 % bootstrap interval and verdict.
"""
import csv
import glob
import os
import statistics
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from paired import boot, verdict  # noqa: E402


def load(d, obj, near, far):
    cls = "ball" if obj == "ball" else "goal"
    errs, frames, false_pos, per_seed = [], 0, 0, {}
    files = sorted(glob.glob(os.path.join(d, "seed-*", "detections.csv")))
    if not files:
        sys.exit(f"no seed-*/detections.csv under {d}")
    for f in files:
        seed_errs = []
        with open(f) as fh:
            for r in csv.DictReader(fh):
                if r.get("class") == cls and r.get("status") == "false":
                    false_pos += 1
                if r["object"] != obj or not r["true_dist_m"]:
                    continue
                t = float(r["true_dist_m"])
                if not (near <= t <= far) or float(r["visible_frac"]) < 0.5:
                    continue
                frames += 1
                if r["status"] == "hit":
                    e = abs(float(r["est_dist_m"]) - t) * 100.0
                    errs.append((e, float(r["fitness"])))
                    seed_errs.append(e)
        if seed_errs:
            per_seed[os.path.basename(os.path.dirname(f))] = statistics.fmean(seed_errs)
    return errs, frames, false_pos, per_seed, len(files)


def fmt(x, nd=2):
    return "–" if x is None else f"{x:.{nd}f}"


def main(argv):
    obj, near, far, paired = "goal-opp", 1.0, 2.6, False
    args = []
    i = 0
    while i < len(argv):
        a = argv[i]
        if a == "--object":
            obj = argv[i + 1]
            i += 2
        elif a == "--near":
            near = float(argv[i + 1])
            i += 2
        elif a == "--far":
            far = float(argv[i + 1])
            i += 2
        elif a == "--paired":
            paired = True
            i += 1
        else:
            args.append(a)
            i += 1
    rows = []
    for a in args:
        label, d = a.split("=", 1)
        rows.append((label,) + load(d, obj, near, far))
    print(f"object {obj}, true distance {near}-{far} m, visible >= 50 %\n")
    if paired:
        if len(rows) < 2:
            sys.exit("--paired needs two or more LABEL=DIR")
        base = rows[0]
        print(f"| config − {base[0]} | seeds | mean per-seed MAE difference cm | 95 % interval | verdict |")
        print("|---|---:|---:|---|---|")
        for label, errs, frames, fp, per_seed, seeds in rows[1:]:
            # seed order as in scripts/paired.py (by seed number)
            common = sorted(set(per_seed) & set(base[4]), key=lambda k: int(k.rsplit("-", 1)[1]))
            if not common:
                sys.exit(f"{label}: no seed in common with {base[0]}")
            m, lo, hi = boot([per_seed[k] - base[4][k] for k in common])
            print(f"| {label} | {len(common)} | {m:+.2f} | [{lo:+.2f}, {hi:+.2f}] | {verdict(lo, hi)} |")
        return
    print("| config | seeds | test frames | MAE cm fit>0 | >0.25 | >0.5 | >0.75 | frames % fit>0 | >0.25 | >0.5 | >0.75 |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for label, errs, frames, fp, per_seed, seeds in rows:
        maes, shares = [], []
        for t in (0.0, 0.25, 0.5, 0.75):
            sub = [e for e, f in errs if f > t]
            maes.append(statistics.fmean(sub) if sub else None)
            shares.append(100.0 * len(sub) / frames if frames else None)
        print(f"| {label} | {seeds} | {frames} | " + " | ".join(fmt(m) for m in maes) + " | "
              + " | ".join(fmt(s) for s in shares) + " |")
    print()
    print("| config | frames % under 100 cm | 75 cm | 50 cm | 30 cm |")
    print("|---|---:|---:|---:|---:|")
    for label, errs, frames, fp, per_seed, seeds in rows:
        u = [100.0 * sum(1 for e, f in errs if f > 0 and e < c) / frames if frames else None
             for c in (100, 75, 50, 30)]
        print(f"| {label} | " + " | ".join(fmt(x) for x in u) + " |")
    print()
    cls = "ball" if obj == "ball" else "goal"
    print(f"| config | MAE cm | Sd cm | under 100 cm % | 75 cm | 50 cm | 25 cm | per-seed MAE min–max | false {cls} detections |")
    print("|---|---:|---:|---:|---:|---:|---:|---|---:|")
    for label, errs, frames, fp, per_seed, seeds in rows:
        e = [x for x, _ in errs]
        mae = statistics.fmean(e) if e else None
        sd = statistics.pstdev(e) if len(e) > 1 else None
        u = [100.0 * sum(1 for x in e if x < c) / frames if frames else None for c in (100, 75, 50, 25)]
        ps = list(per_seed.values())
        rng = f"{min(ps):.1f}–{max(ps):.1f}" if ps else "–"
        print(f"| {label} | {fmt(mae)} | {fmt(sd)} | " + " | ".join(fmt(x, 1) for x in u)
              + f" | {rng} | {fp} |")

if __name__ == "__main__":
    main(sys.argv[1:])
