#!/usr/bin/env python3
"""Bias and frame-to-frame persistence of a detector's range errors (docs/experiments.md,
"Every registered localizer on the whole suite").

    python3 scripts/loc_range_bias.py COMPARE_OUT_DIR SCENARIO [LOCALIZER]

Reads the hits of every `detections.csv` of SCENARIO's runs of LOCALIZER (default
`markov`; the detections do not depend on the localizer) under each detector of the batch
and prints per detector and class: the hits, the mean signed range error (estimated −
true), the MAE, the mean relative error, and the lag-1 correlation of the signed error
between consecutive frames of the same object (near 0: independent noise, which a filter
averages away; near 1: an error that persists).
"""
import csv
import glob
import os
import statistics as st
import sys


def main():
    if len(sys.argv) not in (3, 4):
        sys.exit(__doc__)
    root, scenario = sys.argv[1], sys.argv[2]
    loc = sys.argv[3] if len(sys.argv) == 4 else 'markov'
    dets = sorted(os.path.basename(p) for p in glob.glob(os.path.join(root, scenario, '*'))
                  if os.path.isdir(os.path.join(p, loc)))
    if not dets:
        sys.exit(f'no runs of {loc} on {scenario} under {root}')
    print('| detector | class | hits | mean error m | MAE m | mean relative error | lag-1 correlation |')
    print('|---|---|---:|---:|---:|---:|---:|')
    for det in dets:
        per = {}
        for f in sorted(glob.glob(os.path.join(root, scenario, det, loc, 'seed-*', 'detections.csv'))):
            prev = {}
            for r in csv.DictReader(open(f)):
                if r['status'] != 'hit':
                    continue
                e = float(r['est_dist_m']) - float(r['true_dist_m'])
                c = per.setdefault(r['class'], ([], [], []))
                c[0].append(e)
                c[1].append(e / float(r['true_dist_m']))
                fr = int(r['frame'])
                p = prev.get(r['object'])
                if p is not None and p[0] == fr - 1:
                    c[2].append((p[1], e))
                prev[r['object']] = (fr, e)
        for cls, (e, rel, pairs) in sorted(per.items()):
            corr = float('nan')
            if len(pairs) > 2:
                xs, ys = [a for a, _ in pairs], [b for _, b in pairs]
                sx, sy = st.pstdev(xs), st.pstdev(ys)
                if sx > 0 and sy > 0:
                    mx, my = st.mean(xs), st.mean(ys)
                    corr = sum((a - mx) * (b - my) for a, b in pairs) / len(pairs) / (sx * sy)
            print(f'| {det} | {cls} | {len(e)} | {st.mean(e):+.3f} | {st.mean(map(abs, e)):.3f} '
                  f'| {st.mean(rel):+.3f} | {corr:.2f} |')


if __name__ == '__main__':
    main()
