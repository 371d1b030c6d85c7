#!/usr/bin/env python3
# docs/experiments.md (localization): copied from the batch that produced the figures; see there for the command.
import glob, json, os, sys, random
def boot(v):
    m = sum(v)/len(v); r = random.Random(1)
    bs = sorted(sum(r.choice(v) for _ in v)/len(v) for _ in range(2000))
    return m, bs[49], bs[1949]
thesis = {
 'nominal-four-legged-2007': ('Exp. 1 (Table 6.10)', {'vision': (72.90, 48.66), 'markov': (68.52, 51.80), 'iqe-markov': (52.60, 42.45)}),
 'lighting-window-gradient': ('Exp. 2 (Table 6.10)', {'vision': (85.82, 54.53), 'markov': (78.60, 57.04), 'iqe-markov': (74.08, 53.29)}),
 'kidnap-one': ('Exp. 3 (Table 6.11)', {'vision': (78.33, 37.38), 'markov': (81.52, 10.30), 'iqe-markov': (75.70, 8.15)}),
 'kidnap-two': ('Exp. 4 (Table 6.12)', {'vision': (79.89, 51.84), 'markov': (75.38, 54.42), 'iqe-markov': (68.66, 48.31)}),
}
dirs = sys.argv[1:]
res = {}
for d in dirs:
    for sj in glob.glob(os.path.join(d, '**', 'summary.json'), recursive=True):
        s = json.load(open(sj))
        k = (s['scenario'], s['detector'], s['localizer'])
        res.setdefault(k, []).append((s['pos_mae_m']*100, s['theta_mae_deg']))
for sc, (label, th) in thesis.items():
    dets = sorted({k[1] for k in res if k[0] == sc}, reverse=True)
    if not dets: continue
    print(f"\n**{label}: `{sc}`** — MAE position cm / orientation °, mean over seeds [95 % bootstrap interval]\n")
    print("| method | thesis pos cm | thesis θ ° | " + " | ".join(f"{d}: pos cm | {d}: θ °" for d in dets) + " |")
    print("|---|---:|---:|" + "---|---|" * len(dets))
    for loc, name in [('vision', 'Vision'), ('markov', 'Markov'), ('iqe-markov', 'IQE Markov')]:
        cells = []
        for d in dets:
            v = res.get((sc, d, loc))
            if not v: cells += ['–', '–']; continue
            p = boot([a for a, _ in v]); t = boot([b for _, b in v])
            cells += [f"{p[0]:.1f} [{p[1]:.1f}, {p[2]:.1f}] (n={len(v)})", f"{t[0]:.1f} [{t[1]:.1f}, {t[2]:.1f}]"]
        print(f"| {name} (`{loc}`) | {th[loc][0]:.2f} | {th[loc][1]:.2f} | " + " | ".join(cells) + " |")
