#!/usr/bin/env python3
# docs/experiments.md (localization): copied from the batch that produced the figures; see there for the command.
import csv, glob, json, os, sys, random
# fig 5.9 analysis: resets, false resets, and episodes of instability
# (an episode: error rises above 0.5 m after having been below 0.3 m for >= 1 s; its length
# = frames until error is back below 0.3 m), per scenario/detector/localizer over seeds.
out = sys.argv[1]
def boot(vals):
    if not vals: return (float('nan'),)*3
    m = sum(vals)/len(vals); r = random.Random(1)
    bs = sorted(sum(r.choice(vals) for _ in vals)/len(vals) for _ in range(2000))
    return m, bs[49], bs[1949]
groups = {}
for sj in sorted(glob.glob(os.path.join(out, '**', 'summary.json'), recursive=True)):
    d = os.path.dirname(sj)
    s = json.load(open(sj))
    key = (s['scenario'], s['detector'], s['localizer'])
    err = [float(r['pos_err_m']) for r in csv.DictReader(open(os.path.join(d, 'frames.csv')))]
    good = 0; episodes = []; in_ep = None
    for i, e in enumerate(err):
        if in_ep is None:
            if e < 0.3: good += 1
            elif e > 0.5:
                if good >= 30: in_ep = i
                good = 0
        elif e < 0.3:
            episodes.append(i - in_ep); in_ep = None; good = 1
    if in_ep is not None: episodes.append(len(err) - in_ep)
    g = groups.setdefault(key, {'resets': [], 'false': [], 'eps': [], 'eplen': [], 'err_t': []})
    g['resets'].append(s.get('resets') or 0); g['false'].append(s.get('false_resets') or 0)
    g['eps'].append(len(episodes)); g['eplen'] += episodes
    g['err_t'].append(err)
print("| scenario | detector | localizer | resets / run | false resets / run | instability episodes / run [95% CI] | median episode length, frames |")
print("|---|---|---|---:|---:|---|---:|")
for k, g in groups.items():
    e = boot(g['eps']); L = sorted(g['eplen'])
    med = L[len(L)//2] if L else '–'
    print(f"| {k[0]} | {k[1]} | {k[2]} | {sum(g['resets'])/len(g['resets']):.1f} | {sum(g['false'])/len(g['false']):.1f} | {e[0]:.1f} [{e[1]:.1f}, {e[2]:.1f}] | {med} |")
# error over time, mean over seeds, 2 s bins
if len(sys.argv) > 2:
    sc = sys.argv[2]
    print(f"\nMean position error (m) over seeds in 2 s bins, {sc}:\n")
    keys = [k for k in groups if k[0] == sc]
    print("| t s | " + " | ".join(f"{k[1]} {k[2]}" for k in keys) + " |")
    print("|---|" + "---:|" * len(keys))
    n = min(len(x) for k in keys for x in groups[k]['err_t'])
    for b in range(0, n, 60):
        row = []
        for k in keys:
            vals = [sum(x[b:b+60])/len(x[b:b+60]) for x in groups[k]['err_t']]
            row.append(f"{sum(vals)/len(vals):.2f}")
        print(f"| {b/30:.0f}–{(b+60)/30:.0f} | " + " | ".join(row) + " |")
