#!/usr/bin/env python3
"""Paired differences between two sets of runs, per seed, with a 95 % bootstrap interval.

    python3 scripts/paired.py A B [--metric pos_mae_m] [--scale 100] [--exclude TEXT]...

A and B are run directories (a `compare --out` directory, or any directory tree of
`summary.json` files). Runs are paired by (scenario, seed) and, within each, by
detector/localizer when both sides have one of that name; with `A=DIR:LOC` (and
`B=DIR:LOC`) only the summaries of localizer LOC are taken from DIR, so two localizers of
one batch can be compared (`out:iqe-markov out:markov`), and with `DIR:LOC@DET` only
those of detector DET (`out:ukf-mht@scanlines out:markov@scanlines`, or one localizer
under two detectors, `out:ekf@scanlines out:ekf@oracle`). Prints, per scenario and
pooled over scenarios, the mean of A − B (in the metric's unit × --scale), its 95 % bootstrap
interval (2 000 resamples of the paired differences, random.Random(1)), the number of
pairs, and the verdict: "A lower" / "A higher" when the interval excludes zero, else
"not significant". `--exclude TEXT` leaves out the scenarios whose name contains TEXT
(`--exclude spl-2020`: the pooled row then covers the others only).
"""
import argparse, glob, json, os, random, sys


def load(spec):
    d, _, loc = spec.partition(':')
    loc, _, det = loc.partition('@')
    out = {}
    for sj in glob.glob(os.path.join(d, '**', 'summary.json'), recursive=True):
        s = json.load(open(sj))
        if loc and s['localizer'] != loc:
            continue
        if det and s['detector'] != det:
            continue
        out.setdefault((s['scenario'], s['seed']), []).append(s)
    return out


def boot(v, n=2000):
    m = sum(v) / len(v)
    r = random.Random(1)
    bs = sorted(sum(r.choice(v) for _ in v) / len(v) for _ in range(n))
    return m, bs[int(0.025 * n) - 1], bs[int(0.975 * n) - 1]


def verdict(lo, hi):
    if hi < 0:
        return 'A lower'
    if lo > 0:
        return 'A higher'
    return 'not significant'


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('a')
    ap.add_argument('b')
    ap.add_argument('--metric', default='pos_mae_m')
    ap.add_argument('--scale', type=float, default=100.0)
    ap.add_argument('--exclude', action='append', default=[])
    args = ap.parse_args()
    a, b = load(args.a), load(args.b)
    per = {}
    for key in sorted(set(a) & set(b)):
        if any(x in key[0] for x in args.exclude):
            continue
        if len(a[key]) != 1 or len(b[key]) != 1:
            sys.exit(f'{key}: {len(a[key])} runs in A, {len(b[key])} in B; name one localizer with DIR:LOC (and a detector with DIR:LOC@DET)')
        x, y = a[key][0][args.metric], b[key][0][args.metric]
        if x is None or y is None:
            continue
        per.setdefault(key[0], []).append((x - y) * args.scale)
    if not per:
        sys.exit('no pairs')
    print(f'| scenario | pairs | mean A − B ({args.metric} × {args.scale:g}) | 95 % interval | verdict |')
    print('|---|---:|---:|---|---|')
    pooled = []
    for sc, v in per.items():
        m, lo, hi = boot(v)
        pooled += v
        print(f'| {sc} | {len(v)} | {m:+.2f} | [{lo:+.2f}, {hi:+.2f}] | {verdict(lo, hi)} |')
    if len(per) > 1:
        m, lo, hi = boot(pooled)
        print(f'| all | {len(pooled)} | {m:+.2f} | [{lo:+.2f}, {hi:+.2f}] | {verdict(lo, hi)} |')


if __name__ == '__main__':
    main()
