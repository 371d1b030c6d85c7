#!/usr/bin/env python3
"""What a "recovered" kidnap on kidnap-mirror-spl-2020 means (docs/experiments.md, "Every
registered localizer on the whole suite").

    python3 scripts/loc_mirror_kidnap.py COMPARE_OUT_DIR [SCENARIO]

For each detector × localizer of the batch's SCENARIO runs (default
kidnap-mirror-spl-2020, whose one kidnap carries the robot to its mirrored pose), counts
the runs, those whose estimate lay nearer the mirrored truth than the truth in most
frames of the last second before the kidnap (`mirror_err_m < pos_err_m` in frames.csv:
the filter sat on the twin pose, and the kidnap carries the robot onto its estimate), the
runs whose kidnap counts as recovered, and how many recovered runs were not on the twin
before (a move from the right pose to the mirrored one).
"""
import csv
import glob
import json
import os
import sys


def main():
    if len(sys.argv) not in (2, 3):
        sys.exit(__doc__)
    root = sys.argv[1]
    scenario = sys.argv[2] if len(sys.argv) == 3 else 'kidnap-mirror-spl-2020'
    res = {}
    for sj in sorted(glob.glob(os.path.join(root, scenario, '*', '*', 'seed-*', 'summary.json'))):
        s = json.load(open(sj))
        if len(s['kidnaps']) != 1:
            sys.exit(f'{sj}: {len(s["kidnaps"])} kidnaps, this counts runs with one')
        k = s['kidnaps'][0]
        at = k['at_s']
        with open(os.path.join(os.path.dirname(sj), 'frames.csv')) as f:
            before = [r for r in csv.DictReader(f) if at - 1.0 <= float(r['t_s']) < at]
        twin = sum(float(r['mirror_err_m']) < float(r['pos_err_m']) for r in before) * 2 > len(before)
        rec = k['recovered_after_s'] is not None
        e = res.setdefault((s['detector'], s['localizer']), [0, 0, 0, 0])
        e[0] += 1
        e[1] += twin
        e[2] += rec
        e[3] += rec and not twin
    if not res:
        sys.exit(f'no runs of {scenario} under {root}')
    print('| detector | localizer | runs | on the twin before | recovered | recovered from the right pose |')
    print('|---|---|---:|---:|---:|---:|')
    for (det, loc), (n, twin, rec, real) in sorted(res.items()):
        print(f'| {det} | `{loc}` | {n} | {twin} | {rec} | {real} |')


if __name__ == '__main__':
    main()
