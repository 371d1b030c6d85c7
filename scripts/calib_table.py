#!/usr/bin/env python3
"""Static vs automatic calibration from `fieldsim compare` output (scripts/calib_compare.sh).

    python3 scripts/calib_table.py OUT [--table lighting|6.13|6.14] [SCENARIO...]

OUT holds two compare directories, OUT/static and OUT/auto, of the same scenarios, seeds,
detector `scanlines` and localizers `vision` and `ekf`. SCENARIO names (or scenario file
paths: the file's `name` key, else its stem) select scenarios; default: every scenario
in OUT/static.

Measures, per scenario, filter mode and window:
* goal detection rate: goal rows of detections.csv with status `hit` over `hit` +
  `missed` (the goal was visible: the harness's detected / visible); goal distance MAE
  over the hits; goal false positives (status `false...`);
* position and orientation error (frames.csv `pos_err_m`, `theta_err_deg`) of `vision`
  (a pose from every frame's percepts alone: the thesis's vision-only localization) and
  of `ekf` (odometry + the same percepts): MAE and SD over the window's frames of all
  seeds (the thesis's SD is over the frames of its tours);
* the paired difference auto - static of each seed's window MAE (the two modes of a seed
  walk the same drawn tour under the same light), mean and 95 % bootstrap interval
  (2 000 resamples, random.Random(1): scripts/paired.py), "lower" / "higher" when the
  interval excludes zero, else "not significant"; "identical" when every seed's
  difference is zero (automatic calibration keeps the static tables while their quality
  holds, so a window at the tables' own light can be bit for bit the same).

Windows by table:
* `lighting` (default): all frames; A = before the run's first lighting event (its drawn
  time, summary.json `vary.events`), B = the 10 s from it, C = the rest;
* `6.13` (the up-then-down tour, scripts/calib_updown.toml): all frames (the thesis's
  table), A = before the first lighting event, B = from it to the second, C = after the
  second; orientation too, beside the thesis's Table 6.13;
* `6.14` (three walks between the beacons, scripts/calib_routes.toml): only frames while
  the robot walks, split into routes A, B, C = its first three walking stretches of at
  least 2 s, beside the thesis's Table 6.14. Walking = the true position moved since the
  previous frame by more than 0.005 m/s and less than 1 m/s (the controller's stops and
  turns on the spot move it by exactly zero; a kidnap's jump is excluded): the harness's
  ground truth, used for scoring only.
Stdlib only.
"""
import argparse
import csv
import glob
import json
import math
import os
import sys
import tomllib

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from paired import boot  # noqa: E402

LOCALIZERS = ["vision", "ekf"]
MODES = ["static", "auto"]
WALK_MIN_MPS, WALK_MAX_MPS = 0.005, 1.0
ROUTE_MIN_S = 2.0
# Thesis Table 6.13 (MAE, SD): position cm, orientation deg.
THESIS_613 = {"static": ((90.57, 51.44), (37.02, 38.63)), "auto": ((73.30, 44.00), (32.47, 37.44))}
# Thesis Table 6.14 (MAE, SD), position cm, per route.
THESIS_614 = {"A": ((45.95, 26.58), (41.62, 21.44)), "B": ((51.82, 28.90), (40.71, 23.60)),
              "C": ((61.01, 26.86), (50.76, 30.10))}


def scenario_name(arg):
    if arg.endswith(".toml") and os.path.isfile(arg):
        with open(arg, "rb") as f:
            name = tomllib.load(f).get("name")
        return name if isinstance(name, str) else os.path.splitext(os.path.basename(arg))[0]
    return arg


def seed_dirs(out, mode, scen, loc):
    return {int(d.rsplit("-", 1)[1]): d
            for d in glob.glob(os.path.join(out, mode, scen, "scanlines", loc, "seed-*"))}


def frames(d):
    """Per frame: (frame id, t, pos err m, theta err deg, walking)."""
    rows = []
    prev = None
    with open(os.path.join(d, "frames.csv")) as f:
        for r in csv.DictReader(f):
            t, x, y = float(r["t_s"]), float(r["gt_x_m"]), float(r["gt_y_m"])
            walking = False
            if prev is not None and t > prev[0]:
                v = math.hypot(x - prev[1], y - prev[2]) / (t - prev[0])
                walking = WALK_MIN_MPS < v < WALK_MAX_MPS
            prev = (t, x, y)
            rows.append((r["frame"], t, float(r["pos_err_m"]), float(r["theta_err_deg"]), walking))
    return rows


def windows(d, rows, table):
    """Window name -> set of frame ids of the run in directory d."""
    if table == "6.14":
        out, cur, names = {}, [], "ABCDEFGH"
        stretches = []
        for fr, t, _, _, w in rows + [(None, None, None, None, False)]:
            if w:
                cur.append((fr, t))
            elif cur:
                if cur[-1][1] - cur[0][1] >= ROUTE_MIN_S:
                    stretches.append(cur)
                cur = []
        for name, s in zip(names, stretches):
            out[name] = {fr for fr, _ in s}
        out["all walking"] = {fr for fr, *_, w in rows if w}
        return out
    allf = {r[0] for r in rows}
    with open(os.path.join(d, "summary.json")) as f:
        events = json.load(f).get("vary", {}).get("events", [])
    ts = sorted(e["at_s"] for e in events if e["kind"] == "lighting")
    if not ts:
        sys.exit(f"{d}: no lighting event in summary.json vary.events")
    t1 = ts[0]
    if table == "6.13":
        t2 = ts[1] if len(ts) > 1 else float("inf")
        return {"all": allf,
                "A": {r[0] for r in rows if r[1] < t1},
                "B": {r[0] for r in rows if t1 <= r[1] < t2},
                "C": {r[0] for r in rows if r[1] >= t2}}
    return {"all": allf,
            "A": {r[0] for r in rows if r[1] < t1},
            "B": {r[0] for r in rows if t1 <= r[1] < t1 + 10.0},
            "C": {r[0] for r in rows if r[1] >= t1 + 10.0}}


def mean(v):
    return sum(v) / len(v) if v else float("nan")


def sd(v):
    m = mean(v)
    return math.sqrt(sum((x - m) ** 2 for x in v) / len(v)) if v else float("nan")


def collect(out, scen, table):
    """data[mode][window] = dict(seeds, det stats, per-loc frame errors, per-seed means)."""
    data = {}
    for mode in MODES:
        vis = seed_dirs(out, mode, scen, "vision")
        if not vis:
            sys.exit(f"{out}/{mode}/{scen}/scanlines/vision: no runs")
        per = {}
        for seed, d in sorted(vis.items()):
            rows = frames(d)
            win = windows(d, rows, table)
            det = {}
            with open(os.path.join(d, "detections.csv")) as f:
                for r in csv.DictReader(f):
                    if r["class"] == "goal":
                        det.setdefault(r["frame"], []).append(r)
            for loc in LOCALIZERS:
                ld = seed_dirs(out, mode, scen, loc).get(seed)
                if ld is None:
                    sys.exit(f"{out}/{mode}/{scen}: no {loc} run of seed {seed}")
                lrows = {r[0]: r for r in frames(ld)}
                for name, ids in win.items():
                    w = per.setdefault(name, {"seeds": set(), "hits": 0, "vis": 0, "false": 0, "derr": [],
                                              "pos": {}, "theta": {}, "seed_pos": {}, "seed_theta": {}})
                    w["seeds"].add(seed)
                    p = [100 * lrows[i][2] for i in ids if i in lrows]
                    t = [lrows[i][3] for i in ids if i in lrows]
                    w["pos"].setdefault(loc, []).extend(p)
                    w["theta"].setdefault(loc, []).extend(t)
                    if p:
                        w["seed_pos"].setdefault(loc, {})[seed] = mean(p)
                        w["seed_theta"].setdefault(loc, {})[seed] = mean(t)
                    if loc != LOCALIZERS[0]:
                        continue
                    for i in ids:
                        for r in det.get(i, []):
                            s = r["status"]
                            if s == "hit":
                                w["hits"] += 1
                                w["derr"].append(100 * abs(float(r["est_dist_m"]) - float(r["true_dist_m"])))
                            elif s == "missed":
                                w["vis"] += 1
                            elif s.startswith("false"):
                                w["false"] += 1
        for w in per.values():
            w["vis"] += w["hits"]
        data[mode] = per
    return data


def verdict(lo, hi):
    return "lower" if hi < 0 else "higher" if lo > 0 else "not significant"


def paired(data, name, loc, key):
    a, s = data["auto"][name][key].get(loc, {}), data["static"][name][key].get(loc, {})
    d = [a[k] - s[k] for k in sorted(set(a) & set(s))]
    if not d:
        return "–"
    if all(x == 0 for x in d):
        return "identical"
    m, lo, hi = boot(d)
    rel = 100 * (mean([a[k] for k in a if k in s]) / mean([s[k] for k in s if k in a]) - 1)
    return f"{m:+.1f} [{lo:+.1f}, {hi:+.1f}] ({rel:+.0f} %), {verdict(lo, hi)}"


def cell(v):
    return f"{mean(v):.1f} ({sd(v):.1f})" if v else "–"


def det_cells(w):
    rate = f"{100 * w['hits'] / w['vis']:.1f} % ({w['hits']}/{w['vis']})" if w["vis"] else "– (0/0)"
    dmae = f"{mean(w['derr']):.1f}" if w["derr"] else "–"
    return f"{rate} | {dmae} | {w['false']}"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("scenarios", nargs="*")
    ap.add_argument("--table", choices=["lighting", "6.13", "6.14"], default="lighting")
    args = ap.parse_intermixed_args()
    scens = [scenario_name(s) for s in args.scenarios] or sorted(
        os.path.basename(p) for p in glob.glob(os.path.join(args.out, "static", "*")) if os.path.isdir(p))
    if not scens:
        sys.exit(f"{args.out}/static: no scenario directories")
    table = args.table
    theta = table != "lighting"
    head = ("| scenario | window | filters | seeds | frames | goal detected / visible | goal dist. MAE cm | goal false pos. | "
            + " | ".join(f"{l} position MAE cm (SD)" + (f" | {l} θ MAE ° (SD)" if theta else "") for l in LOCALIZERS) + " |")
    print(head)
    print("|---|---|---|---:|---:|---:|---:|---:|" + "---:|" * (len(LOCALIZERS) * (2 if theta else 1)))
    all_data = {}
    for scen in scens:
        data = collect(args.out, scen, table)
        all_data[scen] = data
        for name in data["static"]:
            for mode in MODES:
                w = data[mode].get(name)
                if w is None:
                    continue
                cells = []
                for loc in LOCALIZERS:
                    cells.append(cell(w["pos"].get(loc, [])))
                    if theta:
                        cells.append(cell(w["theta"].get(loc, [])))
                print(f"| {scen} | {name} | {mode} | {len(w['seeds'])} | {len(w['pos'].get('vision', []))} | "
                      f"{det_cells(w)} | " + " | ".join(cells) + " |")
    print("\nPaired differences auto − static of each seed's window MAE, 95 % bootstrap interval "
          "(relative change of the means):\n")
    cols = [(loc, k) for loc in LOCALIZERS for k in (["seed_pos", "seed_theta"] if theta else ["seed_pos"])]
    print("| scenario | window | " + " | ".join(f"{loc} {'position cm' if k == 'seed_pos' else 'θ °'}" for loc, k in cols) + " |")
    print("|---|---|" + "---|" * len(cols))
    for scen, data in all_data.items():
        for name in data["static"]:
            if name in data["auto"]:
                print(f"| {scen} | {name} | " + " | ".join(paired(data, name, loc, k) for loc, k in cols) + " |")
    if table == "6.13":
        print("\nBeside the thesis's Table 6.13 (triangulation only), MAE (SD):\n")
        print("| | thesis static | thesis dynamic | thesis change | " + " | ".join(f"{s}: static | {s}: auto" for s in all_data) + " |")
        print("|---|---:|---:|---:|" + "---:|---:|" * len(all_data))
        for i, (what, key) in enumerate([("position cm", "pos"), ("orientation °", "theta")]):
            (ts, tss), (ta, tas) = THESIS_613["static"][i], THESIS_613["auto"][i]
            cells = []
            for data in all_data.values():
                for mode in MODES:
                    cells.append(cell(data[mode]["all"][key].get("vision", [])))
            print(f"| {what} | {ts:.2f} ({tss:.2f}) | {ta:.2f} ({tas:.2f}) | {100 * (ta / ts - 1):+.2f} % | " + " | ".join(cells) + " |")
    if table == "6.14":
        print("\nBeside the thesis's Table 6.14 (triangulation only, position while walking), MAE (SD):\n")
        print("| route | thesis static | thesis dynamic | thesis change | " + " | ".join(f"{s}: static | {s}: auto | {s}: change" for s in all_data) + " |")
        print("|---|---:|---:|---:|" + "---:|---:|---:|" * len(all_data))
        for r, ((ts, tss), (ta, tas)) in THESIS_614.items():
            cells = []
            for data in all_data.values():
                st, au = data["static"].get(r), data["auto"].get(r)
                if st is None or au is None:
                    cells += ["–", "–", "–"]
                    continue
                sv, av = st["pos"].get("vision", []), au["pos"].get("vision", [])
                cells += [cell(sv), cell(av), f"{100 * (mean(av) / mean(sv) - 1):+.1f} %"]
            print(f"| {r} | {ts:.2f} ({tss:.2f}) | {ta:.2f} ({tas:.2f}) | {100 * (ta / ts - 1):+.2f} % | " + " | ".join(cells) + " |")
        print("\nRoute against route within a mode (the thesis: static A < B < C, dynamic B ≈ A < C), "
              "`vision` position, paired over the seeds, cm [95 %]:\n")
        print("| scenario | filters | B − A | C − B |")
        print("|---|---|---|---|")
        for scen, data in all_data.items():
            for mode in MODES:
                cells = []
                for x, y in [("B", "A"), ("C", "B")]:
                    if x not in data[mode] or y not in data[mode]:
                        cells.append("–")
                        continue
                    px, py = data[mode][x]["seed_pos"]["vision"], data[mode][y]["seed_pos"]["vision"]
                    d = [px[k] - py[k] for k in sorted(set(px) & set(py))]
                    m, lo, hi = boot(d)
                    cells.append(f"{m:+.1f} [{lo:+.1f}, {hi:+.1f}], {verdict(lo, hi)}")
                print(f"| {scen} | {mode} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
