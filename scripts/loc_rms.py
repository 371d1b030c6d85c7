#!/usr/bin/env python3
# docs/experiments.md (localization): copied from the batch that produced the figures; see there for the command.
import csv, glob, math, os, sys, random
# usage: rms.py OUTDIR...  -> per (scenario, detector, localizer): RMS pos, RMS heading over seeds
def ci(vals):
    m = sum(vals)/len(vals)
    rng = random.Random(1)
    bs = sorted(sum(rng.choice(vals) for _ in vals)/len(vals) for _ in range(2000))
    return m, bs[49], bs[1949]
START = int(os.environ.get("START", "0"))
for out in sys.argv[1:]:
    groups = {}
    for f in sorted(glob.glob(os.path.join(out, '**', 'frames.csv'), recursive=True)):
        parts = os.path.relpath(f, out).split(os.sep)
        key = tuple(parts[:-2])
        pe = te = n = 0
        with open(f) as fh:
            for row in list(csv.DictReader(fh))[START:]:
                p = float(row['pos_err_m']); t = float(row['theta_err_deg'])
                pe += p*p; te += t*t; n += 1
        groups.setdefault(key, []).append((math.sqrt(pe/n), math.sqrt(te/n)))
    for key, v in groups.items():
        p = ci([a for a, _ in v]); t = ci([b for _, b in v])
        print(f"{out} {'/'.join(key)} seeds={len(v)} pos_rms_m={p[0]:.4f} [{p[1]:.4f}, {p[2]:.4f}] theta_rms_deg={t[0]:.2f} [{t[1]:.2f}, {t[2]:.2f}]")
