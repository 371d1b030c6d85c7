#!/usr/bin/env python3
# docs/experiments.md (localization): copied from the batch that produced the figures; see there for the command.
import csv, glob, sys
rows = {}
for f in sorted(glob.glob(sys.argv[1] + '-B*/compare.csv')):
    B = f.split('-B')[-1].split('/')[0]
    for r in csv.DictReader(open(f)):
        if r['localizer'] != 'iqe-markov': continue
        rows.setdefault(float(B), {})[r['scenario']] = (float(r['pos_mae_m']), float(r['pos_mae_lo_m']), float(r['pos_mae_hi_m']), float(r['theta_mae_deg']))
scen = ['nominal-four-legged-2007', 'lighting-window-gradient', 'kidnap-one', 'kidnap-two']
print('| B | ' + ' | '.join(scen) + ' | mean of the four |')
print('|---:|' + '---|' * len(scen) + '---:|')
for B in sorted(rows):
    r = rows[B]
    if not all(s in r for s in scen): continue
    cells = [f"{r[s][0]:.3f} [{r[s][1]:.3f}, {r[s][2]:.3f}] / {r[s][3]:.1f}°" for s in scen]
    print(f"| {B:g} | " + ' | '.join(cells) + f" | {sum(r[s][0] for s in scen)/4:.3f} |")
