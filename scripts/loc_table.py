#!/usr/bin/env python3
"""Tables 6.10-6.12 (Vision vs Markov vs IQE Markov) from `fieldsim compare` output,
beside the thesis's, with the paired differences behind every ordering.

    python3 scripts/loc_table.py TABLE OUT [SCENARIO...]

TABLE is 6.10 (experiments 1 and 2), 6.11 (experiment 3) or 6.12 (experiment 4). OUT is
the compare directory (scripts/loc_table.sh writes it). SCENARIO names (or scenario file
paths: the file's `name` key, else its stem) say which scenario stands for each of the
table's experiments, in order; the default is the suite's (nominal-four-legged-2007 and
lighting-window-gradient; kidnap-one; kidnap-two).

Per experiment and detector found in OUT:
* MAE of position (cm) and orientation (deg): mean over the seeds of each run's MAE, with
  a 95 % bootstrap interval over the seeds (2 000 resamples, random.Random(1), as
  scripts/paired.py), and the SD column the thesis has: the standard deviation of the
  error over the frames of a run (summary.json `pos_std_m`, `theta_std_deg`), mean over
  the seeds (the thesis: over the frames of its one tour).
* Every ordering the thesis's table shows (Markov vs Vision, IQE Markov vs Markov, IQE
  Markov vs Vision): the paired difference per seed (same seed = same drawn tour and the
  same rendered frames for the three localizers of a run), its mean and 95 % bootstrap
  interval, and whether ours is lower / higher (the interval excludes zero) or "not
  significant"; "identical" when every seed's difference is exactly zero (IQE Markov is
  Markov with a detector that gives no frame quality, e.g. `oracle`).
Stdlib only.
"""
import glob
import json
import os
import sys
import tomllib

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from paired import boot  # noqa: E402

LOCS = [("vision", "Vision"), ("markov", "Markov"), ("iqe-markov", "IQE Markov")]
# Thesis Tables 6.10-6.12: (MAE, SD) per localizer, position cm and orientation deg.
THESIS = {
    1: {"vision": ((72.90, 47.82), (48.66, 53.18)),
        "markov": ((68.52, 36.23), (51.80, 46.98)),
        "iqe-markov": ((52.60, 30.01), (42.45, 42.46))},
    2: {"vision": ((85.82, 32.37), (54.53, 52.30)),
        "markov": ((78.60, 37.81), (57.04, 49.67)),
        "iqe-markov": ((74.08, 37.66), (53.29, 47.50))},
    3: {"vision": ((78.33, 32.09), (37.38, 65.47)),
        "markov": ((81.52, 29.56), (10.30, 21.54)),
        "iqe-markov": ((75.70, 32.31), (8.15, 20.55))},
    4: {"vision": ((79.89, 40.72), (51.84, 52.79)),
        "markov": ((75.38, 41.21), (54.42, 48.10)),
        "iqe-markov": ((68.66, 39.56), (48.31, 44.26))},
}
TABLES = {
    "6.10": [(1, "nominal-four-legged-2007"), (2, "lighting-window-gradient")],
    "6.11": [(3, "kidnap-one")],
    "6.12": [(4, "kidnap-two")],
}
PAIRS = [("markov", "vision"), ("iqe-markov", "markov"), ("iqe-markov", "vision")]
NAMES = dict(LOCS)


def scenario_name(arg):
    """A suite name as it is; a file path: its `name` key, else its stem."""
    if arg.endswith(".toml") and os.path.isfile(arg):
        with open(arg, "rb") as f:
            name = tomllib.load(f).get("name")
        if isinstance(name, str):
            return name
        return os.path.splitext(os.path.basename(arg))[0]
    return arg


def load(out):
    runs = {}
    for sj in glob.glob(os.path.join(out, "**", "summary.json"), recursive=True):
        with open(sj) as f:
            s = json.load(f)
        runs.setdefault((s["scenario"], s["detector"]), {}).setdefault(s["localizer"], {})[s["seed"]] = s
    return runs


def verdict(d, lo, hi):
    if all(x == 0 for x in d):
        return "identical"
    if hi < 0:
        return "lower"
    if lo > 0:
        return "higher"
    return "not significant"


def fmt_iv(m, lo, hi):
    return f"{m:+.1f} [{lo:+.1f}, {hi:+.1f}]"


def main():
    if len(sys.argv) < 3 or sys.argv[1] not in TABLES:
        sys.exit(f"usage: loc_table.py TABLE OUT [SCENARIO...]   (TABLE: {', '.join(TABLES)})")
    table, out, given = sys.argv[1], sys.argv[2], sys.argv[3:]
    exps = TABLES[table]
    if given:
        if len(given) != len(exps):
            sys.exit(f"Table {table} has {len(exps)} experiment(s); {len(given)} scenario(s) given")
        exps = [(e, scenario_name(g)) for (e, _), g in zip(exps, given)]
    runs = load(out)
    if not runs:
        sys.exit(f"{out}: no summary.json found")
    for exp, scen in exps:
        dets = sorted({d for (s, d) in runs if s == scen}, reverse=True)
        if not dets:
            found = sorted({s for (s, _) in runs})
            sys.exit(f"{out}: no runs of scenario {scen!r} (found: {', '.join(found)})")
        th = THESIS[exp]
        for det in dets:
            by_loc = runs[(scen, det)]
            missing = [loc for loc, _ in LOCS if loc not in by_loc]
            if missing:
                sys.exit(f"{out}: {scen}/{det}: no runs of {', '.join(missing)}")
            seeds = sorted(set.intersection(*(set(by_loc[loc]) for loc, _ in LOCS)))
            print(f"\n**Exp. {exp} (Table {table}): `{scen}`, `{det}`, {len(seeds)} seeds** — "
                  "MAE mean over seeds [95 % bootstrap] (SD: over a run's frames, mean over seeds)\n")
            print("| method | thesis pos cm (SD) | ours pos cm [95 %] (SD) | thesis θ ° (SD) | ours θ ° [95 %] (SD) |")
            print("|---|---:|---:|---:|---:|")
            for loc, name in LOCS:
                r = [by_loc[loc][s] for s in seeds]
                p = boot([100 * x["pos_mae_m"] for x in r])
                psd = sum(100 * x["pos_std_m"] for x in r) / len(r)
                t = boot([x["theta_mae_deg"] for x in r])
                tsd = sum(x["theta_std_deg"] for x in r) / len(r)
                (tp, tps), (tt, tts) = th[loc]
                print(f"| {name} (`{loc}`) | {tp:.2f} ({tps:.2f}) | {p[0]:.1f} [{p[1]:.1f}, {p[2]:.1f}] ({psd:.1f}) "
                      f"| {tt:.2f} ({tts:.2f}) | {t[0]:.1f} [{t[1]:.1f}, {t[2]:.1f}] ({tsd:.1f}) |")
            print("\nPaired differences A − B over the seeds, 95 % bootstrap interval:\n")
            print("| A − B | thesis pos cm | ours pos cm [95 %] | ours | thesis θ ° | ours θ ° [95 %] | ours |")
            print("|---|---:|---:|---|---:|---:|---|")
            for a, b in PAIRS:
                cells = []
                for key, scale, ti in [("pos_mae_m", 100.0, 0), ("theta_mae_deg", 1.0, 1)]:
                    d = [scale * (by_loc[a][s][key] - by_loc[b][s][key]) for s in seeds]
                    m, lo, hi = boot(d)
                    thd = th[a][ti][0] - th[b][ti][0]
                    v = verdict(d, lo, hi)
                    agree = ""
                    if v in ("lower", "higher"):
                        agree = ", as the thesis" if (v == "lower") == (thd < 0) else ", reversed"
                    cells += [f"{thd:+.2f}", fmt_iv(m, lo, hi), v + agree]
                print(f"| {NAMES[a]} − {NAMES[b]} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
