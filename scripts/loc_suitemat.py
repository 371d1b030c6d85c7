#!/usr/bin/env python3
"""The tables of docs/experiments.md's "Every registered localizer on the whole suite".

    python3 scripts/loc_suitemat.py COMPARE_CSV DETECTOR...

COMPARE_CSV is a `fieldsim compare --out DIR` batch's DIR/compare.csv. For each DETECTOR
it prints (markdown) the position MAE of every localizer on every scenario (the compare
table's mean over the seeds) with two means: over all scenarios, and over the scenarios
on fields that are not symmetric (`mirror_share` empty: every field but `spl-2020`, whose
identical white goals the colour tables of the other fields do not know). Then, for the
scenarios with kidnaps or penalty returns, the recovered / total counts with the median
recovery time in seconds (a penalty scenario's column counts its returns).
"""
import csv
import sys

LOCS = ['odometry', 'vision', 'ekf', 'ukf-mht', 'markov', 'iqe-markov', 'markov-ga-grid', 'mcl',
        'mcl-reinit', 'mcl-restarts', 'augmented-mcl', 'sensor-resetting']
SHORT = [('-four-legged-2007', ''), ('nominal-', 'nom-'), ('lighting-', 'light-'),
         ('kidnap-', 'kid-'), ('penalty-', 'pen-'), ('window-gradient', 'window'),
         ('closed-loop', 'closed'), ('robots-before-goal', 'robots'),
         ('blocked-by-robot', 'blocked')]


def short(s):
    for a, b in SHORT:
        s = s.replace(a, b)
    return s


def mean(v):
    return sum(v) / len(v) if v else float('nan')


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    rows = list(csv.DictReader(open(sys.argv[1])))
    scen = list(dict.fromkeys(r['scenario'] for r in rows))
    locs = LOCS + [l for l in dict.fromkeys(r['localizer'] for r in rows) if l not in LOCS]
    symmetric = {r['scenario'] for r in rows if r['mirror_share'] != ''}
    for det in sys.argv[2:]:
        d = {(r['scenario'], r['localizer']): r for r in rows if r['detector'] == det}
        if not d:
            sys.exit(f'no runs of detector {det} in {sys.argv[1]}')
        seeds = sorted({r['seeds'] for r in d.values()})
        locs_here = [l for l in locs if any((s, l) in d for s in scen)]
        n_colour = len([s for s in scen if s not in symmetric])
        print(f"\n**{det}** — position MAE m (mean over {'/'.join(seeds)} seeds); "
              f"means over all {len(scen)} scenarios and over the {n_colour} not on the "
              f"symmetric field\n")
        print('| localizer | ' + ' | '.join(short(s) for s in scen) + ' | mean | mean w/o spl-2020 |')
        print('|---|' + '---:|' * (len(scen) + 2))
        for l in locs_here:
            vals, colour, cells = [], [], []
            for s in scen:
                r = d.get((s, l))
                if r is None or r['pos_mae_m'] == '':
                    cells.append('–')
                    continue
                v = float(r['pos_mae_m'])
                vals.append(v)
                if s not in symmetric:
                    colour.append(v)
                fail = int(r['failed'])
                cells.append(f"{v:.2f}" + (f" ({fail} failed)" if fail else ''))
            print(f"| `{l}` | " + ' | '.join(cells)
                  + f" | **{mean(vals):.2f}** | {mean(colour):.2f} |")
        # kidnaps (returns) that landed the robot on its estimate are counted apart by
        # `compare` (kidnaps_not_displaced; absent in batches before that column)
        def nd(r, col):
            return int(r.get(col) or 0)
        ks = [s for s in scen
              if any(int(r['kidnaps'] or 0) + int(r['penalty_returns'] or 0)
                     + nd(r, 'kidnaps_not_displaced') + nd(r, 'returns_not_displaced') > 0
                     for (s2, _), r in d.items() if s2 == s)]
        if not ks:
            continue
        print(f"\nKidnaps recovered / kidnaps that displaced the robot (median recovery s), "
              f"{det}; `+n` kidnaps that put it on its estimate; on `penalty-*` the returns "
              f"from the penalty:\n")
        print('| localizer | ' + ' | '.join(short(s) for s in ks) + ' |')
        print('|---|' + '---:|' * len(ks))
        for l in locs_here:
            cells = []
            for s in ks:
                r = d.get((s, l))
                if r is None:
                    cells.append('–')
                    continue
                if int(r['kidnaps'] or 0) + nd(r, 'kidnaps_not_displaced') > 0:
                    n, k, med = r['recovered'], r['kidnaps'], r['recovery_median_s']
                    m = nd(r, 'kidnaps_not_displaced')
                else:
                    n, k, med = r['returns_recovered'], r['penalty_returns'], r['return_median_s']
                    m = nd(r, 'returns_not_displaced')
                cells.append(f"{n}/{k}" + (f" ({float(med):.1f})" if med else '')
                             + (f" +{m}" if m else ''))
            print(f"| `{l}` | " + ' | '.join(cells) + ' |')


if __name__ == '__main__':
    main()
