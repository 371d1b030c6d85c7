#!/usr/bin/env python3
"""fieldsim reference client: dead reckoning, as the built-in `odometry` localizer.

Run it as `fieldsim run SCENARIO -l exec:clients/python/odometry.py`. It speaks the
lock-step protocol of docs/protocol.md (version 1) on stdin/stdout, standard library only:
read `hello`, answer `ready`; then for every `frame` integrate its odometry from the
announced start pose and answer one `estimate`; exit on `end` or end of input.

Its covariance grows like the built-in's: each step's noise along the robot's axes,
sigma = sigma_x_per_m*|dx| + sigma_x_floor_m (and alike for y and the turn), turned into
the field frame by the heading at the step's start; parameters from `hello.params`, the
built-in's defaults otherwise. Anything it wants to say goes to stderr (the harness keeps
the last lines when a run fails).
"""
import json
import math
import sys

PROTOCOL = 1
DEFAULTS = {
    "sigma_x_per_m": 0.1,
    "sigma_y_per_m": 0.1,
    "sigma_theta_per_deg": 0.1,
    "sigma_theta_deg_per_m": 0.0,
    "sigma_x_floor_m": 0.0,
    "sigma_y_floor_m": 0.0,
    "sigma_theta_floor_deg": 0.0,
}


def wrap(a):
    """Angle into (-pi, pi], as fieldsim's wrap_angle."""
    r = math.fmod(a, 2.0 * math.pi)
    if r > math.pi:
        r -= 2.0 * math.pi
    elif r <= -math.pi:
        r += 2.0 * math.pi
    return r


class DeadReckoning:
    def __init__(self, hello):
        params = hello.get("params", {})
        unknown = sorted(set(params) - set(DEFAULTS))
        if unknown:
            raise ValueError("unknown parameters: " + ", ".join(unknown) +
                             "; known: " + ", ".join(sorted(DEFAULTS)))
        p = dict(DEFAULTS, **params)
        self.x_per_m = float(p["sigma_x_per_m"])
        self.y_per_m = float(p["sigma_y_per_m"])
        self.theta_per_rad = float(p["sigma_theta_per_deg"])
        self.theta_rad_per_m = math.radians(float(p["sigma_theta_deg_per_m"]))
        self.x_floor = float(p["sigma_x_floor_m"])
        self.y_floor = float(p["sigma_y_floor_m"])
        self.theta_floor = math.radians(float(p["sigma_theta_floor_deg"]))
        start = hello.get("start") or {"x": 0.0, "y": 0.0, "theta": 0.0}
        self.x, self.y, self.theta = start["x"], start["y"], start["theta"]
        self.cxx = self.cxy = self.cyy = self.vtt = 0.0

    def predict(self, odo):
        dx, dy, dt = odo["x"], odo["y"], odo["theta"]
        s, c = math.sin(self.theta), math.cos(self.theta)
        sx = self.x_per_m * abs(dx) + self.x_floor
        sy = self.y_per_m * abs(dy) + self.y_floor
        st = (self.theta_per_rad * abs(dt) + self.theta_rad_per_m * math.hypot(dx, dy)
              + self.theta_floor)
        vx, vy = sx * sx, sy * sy
        self.cxx += c * c * vx + s * s * vy
        self.cxy += c * s * (vx - vy)
        self.cyy += s * s * vx + c * c * vy
        self.vtt += st * st
        self.x, self.y = self.x + c * dx - s * dy, self.y + s * dx + c * dy
        self.theta = wrap(self.theta + dt)

    def estimate(self, frame):
        return {
            "type": "estimate",
            "frame": frame,
            "pose": {"x": self.x, "y": self.y, "theta": self.theta},
            "covariance": [[self.cxx, self.cxy, 0.0], [self.cxy, self.cyy, 0.0],
                           [0.0, 0.0, self.vtt]],
            "confidence": 1.0 / (1.0 + math.sqrt((self.cxx + self.cyy) / 2.0)),
        }


def send(msg):
    sys.stdout.write(json.dumps(msg) + "\n")
    sys.stdout.flush()


def main():
    hello = json.loads(sys.stdin.readline())
    if hello.get("protocol") != PROTOCOL or hello.get("role") != "localizer":
        send({"type": "error", "message": "odometry.py speaks protocol 1 as a localizer"})
        return 1
    try:
        loc = DeadReckoning(hello)
    except ValueError as e:
        send({"type": "error", "message": str(e)})
        return 1
    send({"type": "ready", "protocol": PROTOCOL})
    for line in sys.stdin:
        msg = json.loads(line)
        if msg["type"] == "end":
            break
        loc.predict(msg["odometry"])
        send(loc.estimate(msg["frame"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
