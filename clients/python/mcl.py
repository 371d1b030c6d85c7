#!/usr/bin/env python3
"""fieldsim example client: a small Monte Carlo localizer (particle filter) with numpy.

Run it as `fieldsim run SCENARIO -l exec:clients/python/mcl.py -l mcl`. It speaks the
protocol of docs/protocol.md (version 1). An example of a real client, not a copy of the
built-in `mcl`: particles start around the announced start pose (uniform over the field
when none is announced), move with each frame's odometry plus Gaussian noise along the
robot's axes, are weighted by every landmark percept's range and bearing (an unidentified
percept scores its best landmark of the same kind and colour), and are resampled
(systematic) when the effective sample size drops below half. The estimate is the
weighted mean (circular mean heading); the reply carries up to 200 particles for
recordings. When the GameController's `game_state` turns from "penalized" back to
"playing" (an announced penalty), half the particles are re-seeded at each of the rules'
two touchline return spots (start_sigma_m, start_sigma_deg around each), as the built-in
MCL family does.

Parameters (`-p exec:clients/python/mcl.py.KEY=VALUE`): particles (500), sigma_x_per_m
(0.1), sigma_y_per_m (0.1), sigma_theta_per_deg (0.1), sigma_x_floor_m (0.005),
sigma_y_floor_m (0.005), sigma_theta_floor_deg (1), range_sigma_rel (0.15), bearing_sigma_deg
(6), start_sigma_m (0.2), start_sigma_deg (10). Its random stream is numpy's PCG64 seeded
with hello.seed: a run is reproducible bit for bit.
"""
import json
import math
import sys

try:
    import numpy as np
except ImportError:
    sys.stderr.write("mcl.py needs numpy: pip install numpy\n")
    sys.stdout.write(json.dumps({"type": "error", "message": "mcl.py needs numpy (pip install numpy)"}) + "\n")
    sys.stdout.flush()
    sys.exit(1)

PROTOCOL = 1
DEFAULTS = {
    "particles": 500,
    "sigma_x_per_m": 0.1,
    "sigma_y_per_m": 0.1,
    "sigma_theta_per_deg": 0.1,
    "sigma_x_floor_m": 0.005,
    "sigma_y_floor_m": 0.005,
    "sigma_theta_floor_deg": 1.0,
    "range_sigma_rel": 0.15,
    "bearing_sigma_deg": 6.0,
    "start_sigma_m": 0.2,
    "start_sigma_deg": 10.0,
}


def wrap(a):
    return (a + np.pi) % (2.0 * np.pi) - np.pi


def return_spots(f):
    """The rules' two return spots after a penalty (as field::penalty_return_spots): on
    both touchlines, level with the own penalty mark where the field has one, else halfway
    between the centre line and the own goal line, facing the field."""
    goal_line = f["field_length_m"] / 2.0
    mark = f.get("penalty_mark_distance_m", 0.0)
    x = -(goal_line - mark) if mark > 0.0 else -goal_line / 2.0
    y = f["field_width_m"] / 2.0 - f["line_width_m"] / 2.0
    return [(x, y, -math.pi / 2.0), (x, -y, math.pi / 2.0)]


class Mcl:
    def __init__(self, hello):
        params = hello.get("params", {})
        unknown = sorted(set(params) - set(DEFAULTS))
        if unknown:
            raise ValueError("unknown parameters: " + ", ".join(unknown))
        self.p = dict(DEFAULTS, **params)
        self.n = int(self.p["particles"])
        if not 1 <= self.n <= 100000:
            raise ValueError("particles must be in 1 ..= 100000")
        self.rng = np.random.Generator(np.random.PCG64(hello["seed"]))
        f = hello["field"]
        self.half_l, self.half_w = f["carpet_length_m"] / 2.0, f["carpet_width_m"] / 2.0
        self.landmarks = hello["landmarks"]
        self.pos = {lm["id"]: lm["position"] for lm in self.landmarks}
        start = hello.get("start")
        if start is None:
            self.x = self.rng.uniform(-self.half_l, self.half_l, self.n)
            self.y = self.rng.uniform(-self.half_w, self.half_w, self.n)
            self.t = self.rng.uniform(-np.pi, np.pi, self.n)
        else:
            s = self.p["start_sigma_m"]
            self.x = start["x"] + s * self.rng.standard_normal(self.n)
            self.y = start["y"] + s * self.rng.standard_normal(self.n)
            self.t = wrap(start["theta"] + math.radians(self.p["start_sigma_deg"])
                          * self.rng.standard_normal(self.n))
        self.w = np.full(self.n, 1.0 / self.n)
        self.resets = 0
        self.spots = return_spots(f)

    def put_down(self):
        """Told it was unpenalized: it stands on one of the two return spots."""
        s, st = self.p["start_sigma_m"], math.radians(self.p["start_sigma_deg"])
        half = self.n // 2
        for k, (sx, sy, stheta) in enumerate(self.spots):
            sl = slice(0, half) if k == 0 else slice(half, self.n)
            m = sl.stop - sl.start
            self.x[sl] = sx + s * self.rng.standard_normal(m)
            self.y[sl] = sy + s * self.rng.standard_normal(m)
            self.t[sl] = wrap(stheta + st * self.rng.standard_normal(m))
        self.w = np.full(self.n, 1.0 / self.n)

    def kind_of(self, lm):
        return next(iter(lm["kind"]))

    def predict(self, odo):
        dx, dy, dt = odo["x"], odo["y"], odo["theta"]
        p = self.p
        sx = p["sigma_x_per_m"] * abs(dx) + p["sigma_x_floor_m"]
        sy = p["sigma_y_per_m"] * abs(dy) + p["sigma_y_floor_m"]
        st = p["sigma_theta_per_deg"] * abs(dt) + math.radians(p["sigma_theta_floor_deg"])
        nx = dx + sx * self.rng.standard_normal(self.n)
        ny = dy + sy * self.rng.standard_normal(self.n)
        nt = dt + st * self.rng.standard_normal(self.n)
        c, s = np.cos(self.t), np.sin(self.t)
        self.x = self.x + c * nx - s * ny
        self.y = self.y + s * nx + c * ny
        self.t = wrap(self.t + nt)

    def likelihood(self, percept, lm_pos):
        lx, ly = lm_pos
        ddx, ddy = lx - self.x, ly - self.y
        r = np.hypot(ddx, ddy)
        b = wrap(np.arctan2(ddy, ddx) - self.t)
        sr = self.p["range_sigma_rel"] * percept["range_m"] + 0.05
        sb = math.radians(self.p["bearing_sigma_deg"])
        er = (r - percept["range_m"]) / sr
        eb = wrap(b - percept["bearing_rad"]) / sb
        return np.exp(-0.5 * (er * er + eb * eb))

    def update(self, percepts):
        used = False
        for pc in percepts:
            if pc["kind"] == "ball":
                continue
            if pc["landmark"] is not None:
                lik = self.likelihood(pc, self.pos[pc["landmark"]])
            else:
                cands = [lm for lm in self.landmarks
                         if self.kind_of(lm) == pc["kind"] and lm["material"] == pc["material"]]
                if not cands:
                    continue
                lik = np.max([self.likelihood(pc, lm["position"]) for lm in cands], axis=0)
            q = max(0.0, min(1.0, pc["quality"]))
            self.w = self.w * (1e-3 + q * lik + (1.0 - q))
            used = True
        if not used:
            return
        total = self.w.sum()
        if not np.isfinite(total) or total <= 1e-300:
            # every particle contradicts the percepts: start over around the mean
            self.resets += 1
            self.w = np.full(self.n, 1.0 / self.n)
            return
        self.w = self.w / total
        ess = 1.0 / np.sum(self.w * self.w)
        if ess < self.n / 2.0:
            positions = (self.rng.uniform() + np.arange(self.n)) / self.n
            idx = np.minimum(np.searchsorted(np.cumsum(self.w), positions), self.n - 1)
            self.x, self.y, self.t = self.x[idx], self.y[idx], self.t[idx]
            self.w = np.full(self.n, 1.0 / self.n)

    def estimate(self, frame):
        w = self.w
        mx, my = float(np.dot(w, self.x)), float(np.dot(w, self.y))
        mt = math.atan2(float(np.dot(w, np.sin(self.t))), float(np.dot(w, np.cos(self.t))))
        ex, ey, et = self.x - mx, self.y - my, wrap(self.t - mt)
        cov = [[float(np.dot(w, a * b)) for b in (ex, ey, et)] for a in (ex, ey, et)]
        step = max(1, self.n // 200)
        particles = [[float(self.x[i]), float(self.y[i]), float(self.t[i]), float(self.w[i])]
                     for i in range(0, self.n, step)]
        spread = math.sqrt(max(0.0, (cov[0][0] + cov[1][1]) / 2.0))
        return {"type": "estimate", "frame": frame,
                "pose": {"x": mx, "y": my, "theta": mt}, "covariance": cov,
                "confidence": 1.0 / (1.0 + spread), "resets": self.resets,
                "particles": particles}


def send(msg):
    sys.stdout.write(json.dumps(msg) + "\n")
    sys.stdout.flush()


def main():
    hello = json.loads(sys.stdin.readline())
    if hello.get("protocol") != PROTOCOL or hello.get("role") != "localizer":
        send({"type": "error", "message": "mcl.py speaks protocol 1 as a localizer"})
        return 1
    try:
        mcl = Mcl(hello)
    except (ValueError, TypeError) as e:
        send({"type": "error", "message": str(e)})
        return 1
    send({"type": "ready", "protocol": PROTOCOL})
    penalized = False
    for line in sys.stdin:
        msg = json.loads(line)
        if msg["type"] == "end":
            break
        now = msg.get("game_state") == "penalized"
        if penalized and not now:
            mcl.put_down()
        penalized = now
        mcl.predict(msg["odometry"])
        mcl.update(msg["percepts"])
        send(mcl.estimate(msg["frame"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
