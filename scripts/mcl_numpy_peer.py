#!/usr/bin/env python3
"""The MCL step in plain numpy, timed in the same run as the Rust one (issue 15).

The numpy peer of `mcl`: 1000 particles as columns (x, y, θ, cos θ, sin θ), the same
setting as `agents/localization/examples/profile_step.rs` (read from
`profile_step --setting`: four-legged-2007, start (0.5, 0, π) with `known_start`, a step
of (0.01 m, 0, 0.002 rad) per frame, exact percepts of the first three landmarks within
1.2 rad of the heading, 60 warm-up frames), and the same models:

* predict: the shared motion-noise formula (`field::MotionNoise::sigmas`) with the
  sampling family's defaults (10 % of the step on each axis and of the turn, 0.2 rad per
  metre walked, floors 1 cm, 1 cm, 1 degree: `fieldsim params mcl`), one batch of
  3 x N standard normals from numpy's Generator (PCG64, Ziggurat), the noisy step
  rotated by each particle's heading;
* update: the shared sensor model (range sigma 0.15 of the range + 0.10 m, bearing sigma
  0.10 rad, outlier floor 0.05, Gaussian gated at a squared error of 80) for each percept
  over all particles, weights multiplied and normalised; systematic resampling when the
  effective sample size falls below N/2;
* estimate: the weighted mean (circular for the heading) and covariance of the heaviest
  1.5 m cluster (0.5 m bins, the heaviest bin and its eight neighbours).

Usage: scripts/mcl_numpy_peer.py [--rounds R] [--steps N] [--profile PATH]
It alternates R rounds of N steps of numpy and of the Rust `profile_step mcl N` (build it
first: `cargo build --release -p localization --example profile_step`) and prints the
median per phase of each, the ratio, and which BLAS/SIMD numpy runs on. On a shared
machine the medians are "loaded" figures: compare them with each other, not with a quiet
machine's.
"""
import argparse
import json
import re
import subprocess
import sys
import time

import numpy as np

PI = np.pi
TAU = 2.0 * np.pi

# the sampling family's motion-noise defaults (agents/localization/src/sampling/particles.rs)
X_PER_M, Y_PER_M, THETA_PER_RAD, THETA_RAD_PER_M = 0.1, 0.1, 0.1, 0.2
X_FLOOR, Y_FLOOR, THETA_FLOOR = 0.01, 0.01, np.deg2rad(1.0)
# the sensor model's defaults (agents/localization/src/sensor.rs)
RANGE_REL, RANGE_M, BEARING_RAD, OUTLIER = 0.15, 0.10, 0.10, 0.05
GATE_SQ = 80.0
BIN_M = 0.5


def wrap(a):
    return (a + PI) % TAU - PI


def compose(p, q):
    c, s = np.cos(p[2]), np.sin(p[2])
    return (p[0] + c * q[0] - s * q[1], p[1] + s * q[0] + c * q[1], wrap(p[2] + q[2]))


def between(p, q):
    # p⁻¹ ∘ q
    c, s = np.cos(p[2]), np.sin(p[2])
    dx, dy = q[0] - p[0], q[1] - p[1]
    return (c * dx + s * dy, -s * dx + c * dy, wrap(q[2] - p[2]))


def percepts(truth, landmarks):
    out = []
    c, s = np.cos(truth[2]), np.sin(truth[2])
    for lx, ly in landmarks:
        dx, dy = lx - truth[0], ly - truth[1]
        fx, fy = c * dx + s * dy, -s * dx + c * dy
        r, b = np.hypot(fx, fy), np.arctan2(fy, fx)
        if len(out) < 3 and abs(b) < 1.2:
            out.append((lx, ly, r, b))
    return out


class Mcl:
    """Plain-numpy MCL with the models of the module docs."""

    def __init__(self, setting, seed=1):
        self.rng = np.random.default_rng(seed)
        n = setting["particles"]
        sx, sy, st = setting["start"]
        self.n = n
        self.x = sx + 0.1 * self.rng.standard_normal(n)
        self.y = sy + 0.1 * self.rng.standard_normal(n)
        self.th = wrap(st + np.deg2rad(5.0) * self.rng.standard_normal(n))
        self.c, self.s = np.cos(self.th), np.sin(self.th)
        self.w = np.full(n, 1.0 / n)
        self.hx, self.hy = setting["carpet_half_m"]
        self.nbx = max(int(np.ceil(2 * self.hx / BIN_M)), 1)
        self.nby = max(int(np.ceil(2 * self.hy / BIN_M)), 1)

    def predict(self, odo):
        dx, dy, dt = odo
        dist = np.hypot(dx, dy)
        sig = np.array(
            [
                X_PER_M * abs(dx) + X_FLOOR,
                Y_PER_M * abs(dy) + Y_FLOOR,
                THETA_PER_RAD * abs(dt) + THETA_RAD_PER_M * dist + THETA_FLOOR,
            ]
        )
        g = self.rng.standard_normal((3, self.n))
        nx = dx + sig[0] * g[0]
        ny = dy + sig[1] * g[1]
        nt = dt + sig[2] * g[2]
        self.x += self.c * nx - self.s * ny
        self.y += self.s * nx + self.c * ny
        self.th = wrap(self.th + nt)
        self.c, self.s = np.cos(self.th), np.sin(self.th)

    def update(self, ps):
        if not ps:
            return
        lik = np.ones(self.n)
        for lx, ly, r, b in ps:
            dx, dy = lx - self.x, ly - self.y
            fx = self.c * dx + self.s * dy
            fy = self.c * dy - self.s * dx
            er = (r - np.hypot(fx, fy)) / (RANGE_REL * abs(r) + RANGE_M)
            e2 = er * er
            eb = wrap(b - np.arctan2(fy, fx)) / BEARING_RAD
            m = np.where(e2 > GATE_SQ, 0.0, np.exp(-0.5 * (e2 + eb * eb)))
            lik *= OUTLIER + (1.0 - OUTLIER) * m
        w = self.w * lik
        total = w.sum()
        self.w = w / total if total > 0 and np.isfinite(total) else np.full(self.n, 1.0 / self.n)
        if 1.0 / np.dot(self.w, self.w) < 0.5 * self.n:
            pos = (self.rng.random() + np.arange(self.n)) / self.n
            idx = np.minimum(np.searchsorted(np.cumsum(self.w), pos), self.n - 1)
            self.x, self.y, self.th = self.x[idx], self.y[idx], self.th[idx]
            self.c, self.s = self.c[idx], self.s[idx]
            self.w = np.full(self.n, 1.0 / self.n)

    def estimate(self):
        bx = np.clip(np.floor((self.x + self.hx) / BIN_M), 0, self.nbx - 1).astype(np.int64)
        by = np.clip(np.floor((self.y + self.hy) / BIN_M), 0, self.nby - 1).astype(np.int64)
        bins = np.bincount(by * self.nbx + bx, weights=self.w, minlength=self.nbx * self.nby)
        best = int(np.argmax(bins))
        cbx, cby = best % self.nbx, best // self.nbx
        inside = (np.abs(bx - cbx) <= 1) & (np.abs(by - cby) <= 1)
        mw = np.where(inside, self.w, 0.0)
        m = mw.sum()
        x, y = np.dot(mw, self.x) / m, np.dot(mw, self.y) / m
        th = np.arctan2(np.dot(mw, self.s), np.dot(mw, self.c))
        d = np.stack([self.x - x, self.y - y, wrap(self.th - th)])
        cov = (d * mw) @ d.T / m
        return (x, y, th), cov, min(max(m, 0.0), 1.0)


def run_numpy(setting, steps):
    """Median µs per phase (predict, update, estimate, step) over `steps` frames."""
    loc = Mcl(setting)
    start = tuple(setting["start"])
    step = tuple(setting["step"])
    truth = start
    times = [[], [], [], []]
    for i in range(setting["warmup"] + steps):
        nxt = compose(truth, step)
        if abs(nxt[0]) > 1.5:
            nxt = start
        odo = between(truth, nxt)
        truth = nxt
        ps = percepts(truth, setting["landmarks"])
        t0 = time.perf_counter()
        loc.predict(odo)
        t1 = time.perf_counter()
        loc.update(ps)
        t2 = time.perf_counter()
        loc.estimate()
        t3 = time.perf_counter()
        if i >= setting["warmup"]:
            for k, (a, b) in enumerate([(t0, t1), (t1, t2), (t2, t3), (t0, t3)]):
                times[k].append((b - a) * 1e6)
    (ex, ey, _), _, _ = loc.estimate()
    err = float(np.hypot(ex - truth[0], ey - truth[1]))
    return [float(np.median(t)) for t in times], err


def run_rust(profile, steps):
    out = subprocess.run([profile, "mcl", str(steps)], capture_output=True, text=True, check=True).stdout
    nums = re.findall(r"(predict|update|estimate|step) ([0-9.]+) / ([0-9.]+)", out)
    med = {k: float(m) for k, m, _ in nums}
    return [med["predict"], med["update"], med["estimate"], med["step"]]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--profile", default="target/release/examples/profile_step")
    a = ap.parse_args()
    setting = json.loads(
        subprocess.run([a.profile, "--setting"], capture_output=True, text=True, check=True).stdout
    )
    py, rs, errs = [], [], []
    for _ in range(a.rounds):
        t, e = run_numpy(setting, a.steps)
        py.append(t)
        errs.append(e)
        rs.append(run_rust(a.profile, a.steps))
    py, rs = np.median(np.array(py), axis=0), np.median(np.array(rs), axis=0)
    try:
        from threadpoolctl import threadpool_info

        blas = ", ".join(f"{i['internal_api']} {i.get('architecture', '')}" for i in threadpool_info())
    except ImportError:
        blas = "threadpoolctl not installed"
    print(f"numpy {np.__version__} ({blas}); {a.rounds} rounds of {a.steps} steps, medians in µs")
    print(f"{'':10} {'predict':>9} {'update':>9} {'estimate':>9} {'step':>9}")
    print(f"{'numpy':10} " + " ".join(f"{v:9.1f}" for v in py))
    print(f"{'rust mcl':10} " + " ".join(f"{v:9.1f}" for v in rs))
    print(f"{'ratio':10} " + " ".join(f"{p / r:9.1f}" for p, r in zip(py, rs)))
    print(f"numpy's final position error (a check that it localizes): {max(errs):.3f} m")
    return 0


if __name__ == "__main__":
    sys.exit(main())
