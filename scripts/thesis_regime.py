#!/usr/bin/env python3
"""Tables 6.10-6.14 in today's regime and in the thesis regime, side by side.

    python3 scripts/thesis_regime.py OUT      (OUT as written by scripts/thesis_regime.sh)

OUT/{today,thesis}/loc-{scanlines,oracle}: Tables 6.10-6.12 (vision, markov, iqe-markov);
OUT/{today,thesis}/cal-{static,auto}: Tables 6.13-6.14 (vision, ekf; scanlines).
Cells: mean over the seeds of each run's MAE [95 % bootstrap interval of that mean,
2 000 resamples, random.Random(1)] and, in parentheses, the mean over the seeds of each
run's standard deviation (the thesis's SD columns). The windows A / B / C of Tables
6.13-6.14 are 0-10 / 10-20 / 20-30 s of each run (frames.csv), standing in for the
thesis's routes. Paired differences are scripts/paired.py's (scripts/thesis_regime.sh).
"""
import csv, glob, json, os, random, sys

EXPS = [
    ('Exp. 1 (Table 6.10)', 'nominal-four-legged-2007', 'thesis-exp1',
     {'vision': (72.90, 47.82, 48.66, 53.18), 'markov': (68.52, 36.23, 51.80, 46.98),
      'iqe-markov': (52.60, 30.01, 42.45, 42.46)}),
    ('Exp. 2 (Table 6.10)', 'lighting-window-gradient', 'thesis-exp2',
     {'vision': (85.82, 32.37, 54.53, 52.30), 'markov': (78.60, 37.81, 57.04, 49.67),
      'iqe-markov': (74.08, 37.66, 53.29, 47.50)}),
    ('Exp. 3 (Table 6.11)', 'kidnap-one', 'thesis-exp3',
     {'vision': (78.33, 32.09, 37.38, 65.47), 'markov': (81.52, 29.56, 10.30, 21.54),
      'iqe-markov': (75.70, 32.31, 8.15, 20.55)}),
    ('Exp. 4 (Table 6.12)', 'kidnap-two', 'thesis-exp4',
     {'vision': (79.89, 40.72, 51.84, 52.79), 'markov': (75.38, 41.21, 54.42, 48.10),
      'iqe-markov': (68.66, 39.56, 48.31, 44.26)}),
]
CAL = [('lighting-up', 'thesis-lighting-up'), ('lighting-down', 'thesis-lighting-down')]
NAMES = [('vision', 'Vision'), ('markov', 'Markov'), ('iqe-markov', 'IQE Markov')]


def boot(v, n=2000):
    m = sum(v) / len(v)
    r = random.Random(1)
    bs = sorted(sum(r.choice(v) for _ in v) / len(v) for _ in range(n))
    return m, bs[int(0.025 * n) - 1], bs[int(0.975 * n) - 1]


def summaries(d):
    out = {}
    for sj in glob.glob(os.path.join(d, '**', 'summary.json'), recursive=True):
        s = json.load(open(sj))
        out.setdefault((s['scenario'], s['localizer']), []).append((s, os.path.dirname(sj)))
    return out


def cell(runs, mae, sd, scale):
    if not runs:
        return '–'
    v = [s[mae] * scale for s, _ in runs]
    m, lo, hi = boot(v)
    sds = [s[sd] * scale for s, _ in runs if s.get(sd) is not None]
    sdm = sum(sds) / len(sds) if sds else float('nan')
    return f'{m:.1f} [{lo:.1f}, {hi:.1f}] ({sdm:.1f})'


def window_mean(run_dir, lo, hi):
    e = []
    with open(os.path.join(run_dir, 'frames.csv')) as f:
        for row in csv.DictReader(f):
            t = float(row['t_s'])
            if lo <= t < hi and row['pos_err_m'] != '':
                e.append(float(row['pos_err_m']))
    return sum(e) / len(e) if e else None


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else 'out/thesis-regime'
    loc = {(reg, det): summaries(os.path.join(out, reg, f'loc-{det}'))
           for reg in ('today', 'thesis') for det in ('scanlines', 'oracle')}
    for label, today, thesis, th in EXPS:
        print(f'\n**{label}: today `{today}`, thesis regime `{thesis}`** — MAE cm / °, '
              'mean over seeds [95 % bootstrap] (mean per-run SD)\n')
        print('| method | thesis pos cm (SD) | thesis θ ° (SD) | today scanlines pos cm | '
              'thesis regime scanlines pos cm | today scanlines θ ° | thesis regime scanlines θ ° | '
              'today oracle pos cm | thesis regime oracle pos cm |')
        print('|---|---:|---:|---|---|---|---|---|---|')
        for key, name in NAMES:
            t = th[key]
            c = [cell(loc[('today', 'scanlines')].get((today, key)), 'pos_mae_m', 'pos_std_m', 100),
                 cell(loc[('thesis', 'scanlines')].get((thesis, key)), 'pos_mae_m', 'pos_std_m', 100),
                 cell(loc[('today', 'scanlines')].get((today, key)), 'theta_mae_deg', 'theta_std_deg', 1),
                 cell(loc[('thesis', 'scanlines')].get((thesis, key)), 'theta_mae_deg', 'theta_std_deg', 1),
                 cell(loc[('today', 'oracle')].get((today, key)), 'pos_mae_m', 'pos_std_m', 100),
                 cell(loc[('thesis', 'oracle')].get((thesis, key)), 'pos_mae_m', 'pos_std_m', 100)]
            print(f'| {name} (`{key}`) | {t[0]:.2f} ({t[1]:.2f}) | {t[2]:.2f} ({t[3]:.2f}) | '
                  + ' | '.join(c) + ' |')
    cal = {(reg, mode): summaries(os.path.join(out, reg, f'cal-{mode}'))
           for reg in ('today', 'thesis') for mode in ('static', 'auto')}
    print('\n**Tables 6.13-6.14: position MAE cm, scanlines, static vs automatic calibration**, '
          'mean over seeds [95 % bootstrap] (mean per-run SD); windows A / B / C = 0-10 / 10-20 / '
          '20-30 s (mean over seeds of each run\'s window mean)\n')
    print('| light | regime | localizer | static, all | auto, all | static A / B / C | auto A / B / C |')
    print('|---|---|---|---|---|---|---|')
    for today, thesis in CAL:
        for reg, sc in (('today', today), ('thesis', thesis)):
            for key in ('vision', 'ekf'):
                row = [today, 'today' if reg == 'today' else 'thesis', f'`{key}`']
                wins = []
                for mode in ('static', 'auto'):
                    runs = cal[(reg, mode)].get((sc, key), [])
                    row.append(cell(runs, 'pos_mae_m', 'pos_std_m', 100))
                    w = []
                    for lo, hi in ((0, 10), (10, 20), (20, 1e9)):
                        v = [window_mean(d, lo, hi) for _, d in runs]
                        v = [x * 100 for x in v if x is not None]
                        w.append(f'{sum(v) / len(v):.1f}' if v else '–')
                    wins.append(' / '.join(w))
                print('| ' + ' | '.join(row + wins) + ' |')
    print('\nThesis: Table 6.13 static 90.57 (51.44) → dynamic 73.30 (44.00) cm; Table 6.14 '
          'routes A / B / C static 45.95 / 51.82 / 61.01, dynamic 41.62 / 40.71 / 50.76 cm.')


if __name__ == '__main__':
    main()
