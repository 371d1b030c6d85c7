#!/usr/bin/env python3
"""Checks a tree of run directories for non-finite figures, ground truth off the carpet
and estimates more than 0.3 m beyond the carpet's edge, per localizer.

    python3 scripts/off_carpet.py OUT_ROOT SCENARIO_DIR

OUT_ROOT holds `fieldsim run`/`compare` outputs (…/SCENARIO/DETECTOR/LOCALIZER/seed-N/);
SCENARIO_DIR the scenario files (for each run's field). `null` is allowed where
summary.json documents it (no recovery, no quality, no reset counts).
"""
import json, glob, csv, math, sys, os, re
HALF = {'four-legged-2007': (3.0, 2.0), 'spl-2008': (3.7, 2.7), 'spl-2020': (5.2, 3.7)}
root = sys.argv[1]; scdir = sys.argv[2]
def walk(v, path=''):
    if isinstance(v, dict):
        for k, x in v.items(): yield from walk(x, path + '.' + k)
    elif isinstance(v, list):
        for i, x in enumerate(v): yield from walk(x, f'{path}[{i}]')
    else: yield path, v
bad = []; off = []; gtoff = []
for s in sorted(glob.glob(f'{root}/**/seed-*/summary.json', recursive=True)):
    parts = s.split('/'); sc, det, loc = parts[-5], parts[-4], parts[-3]
    field = re.search(r'field = "([^"]+)"', open(f'{scdir}/{sc}.toml').read()).group(1)
    hx, hy = HALF[field]
    j = json.load(open(s))
    for p, v in walk(j):
        if v is None and not any(k in p for k in ('recovered_after_s', 'quality', 'announced', 'false_resets')):
            bad.append((s, p, v))
        if isinstance(v, float) and not math.isfinite(v): bad.append((s, p, v))
    n = 0; no = 0; worst = 0; ng = 0
    with open(os.path.join(os.path.dirname(s), 'frames.csv')) as fh:
        for row in csv.DictReader(fh):
            n += 1
            gx, gy = float(row['gt_x_m']), float(row['gt_y_m'])
            if row['event'] and 'penalty' in row['event']: pass
            if abs(gx) > hx + 0.01 or abs(gy) > hy + 0.01: ng += 1
            try: ex, ey = float(row['est_x_m']), float(row['est_y_m'])
            except ValueError: continue
            if not (math.isfinite(ex) and math.isfinite(ey)): bad.append((s, 'est', row['frame'])); continue
            d = max(abs(ex) - hx, abs(ey) - hy)
            if d > 0.3: no += 1; worst = max(worst, d)
    if ng: gtoff.append((sc, det, loc, ng, n))
    if no: off.append((sc, det, loc, no / n, worst, field))
print('non-finite/null:', len(bad)); [print(' ', b) for b in bad[:20]]
print('gt off carpet runs:', len(set((a, b) for a, b, *_ in gtoff))); [print(' ', g) for g in gtoff[:10]]
print('off-carpet estimate runs (>0.3 m):', len(off))
from collections import defaultdict
agg = defaultdict(list)
for sc, det, loc, share, worst, field in off: agg[loc].append((share, worst, sc, det))
for loc, v in sorted(agg.items(), key=lambda kv: -len(kv[1])):
    v.sort(reverse=True)
    print(f'  {loc:18s} runs {len(v):3d}  worst share {v[0][0]:.2f} ({v[0][2]} {v[0][3]})  max dist {max(w for _, w, *_ in v):.2f} m')
