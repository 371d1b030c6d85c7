#!/usr/bin/env python3
# docs/experiments.md (localization): copied from the batch that produced the figures; see there for the command.
import csv, sys
f = sys.argv[1]
rows = list(csv.DictReader(open(f)))
locs = ['odometry','vision','ekf','ukf-mht','markov','iqe-markov','markov-ga-grid','mcl','mcl-reinit','mcl-restarts','augmented-mcl','sensor-resetting']
scen = []
for r in rows:
    if r['scenario'] not in scen: scen.append(r['scenario'])
short = {s: s.replace('-four-legged-2007','').replace('nominal-','nom-').replace('lighting-','light-').replace('kidnap-','kid-').replace('window-gradient','window').replace('closed-loop','closed').replace('robots-before-goal','robots').replace('blocked-by-robot','blocked') for s in scen}
for det in sys.argv[2:]:
    d = {(r['scenario'], r['localizer']): r for r in rows if r['detector'] == det}
    seeds = {r['seeds'] for r in rows if r['detector'] == det}
    print(f"\n**{det}** — position MAE m (mean over {'/'.join(sorted(seeds))} seeds); last column: mean over the {len(scen)} scenarios\n")
    print('| localizer | ' + ' | '.join(short[s] for s in scen) + ' | mean |')
    print('|---|' + '---:|' * (len(scen) + 1))
    for l in locs:
        vals = []
        cells = []
        for s in scen:
            r = d.get((s, l))
            if r is None or r['pos_mae_m'] == '': cells.append('–'); continue
            v = float(r['pos_mae_m']); vals.append(v)
            fail = int(r['failed'])
            cells.append(f"{v:.2f}" + (f" ({fail} failed)" if fail else ''))
        m = sum(vals)/len(vals) if vals else float('nan')
        print(f"| `{l}` | " + ' | '.join(cells) + f" | **{m:.2f}** |")
    # kidnap recovery
    ks = [s for s in scen if any(int(d[(s,l)]['kidnaps'] or 0) > 0 for l in locs if (s,l) in d)]
    if ks:
        print(f"\nKidnaps recovered / kidnaps (median recovery s), {det}:\n")
        print('| localizer | ' + ' | '.join(short[s] for s in ks) + ' |')
        print('|---|' + '---:|' * len(ks))
        for l in locs:
            cells = []
            for s in ks:
                r = d.get((s, l))
                if r is None: cells.append('–'); continue
                med = r['recovery_median_s']
                cells.append(f"{r['recovered']}/{r['kidnaps']}" + (f" ({float(med):.1f})" if med else ''))
            print(f"| `{l}` | " + ' | '.join(cells) + ' |')
