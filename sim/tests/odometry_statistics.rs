//! The odometry error has the mean and variance of the documented model (odometry.rs):
//! per frame, with the believed step (dx, dy, dθ),
//! `dx' − dx·(1+bias_x) ~ N(0, (sigma_x_per_m·|dx| + sigma_x_floor_m)²)`, likewise y, and
//! `dθ' − dθ − bias_θ·T ~ N(0, (sigma_theta_per_deg·|dθ| + sigma_theta_deg_per_m·|(dx,dy)| + floor_θ)²)`.
//! Checked on standardised errors with a fixed seed: mean within 4σ/√N, variance within
//! 5·√(2/N) of 1 (the χ² spread), and a bias shows up as the expected mean offset.

mod common;
use common::*;
use sim::{OdometryNoise, World};

struct Stats {
    n: f64,
    sum: f64,
    sum2: f64,
}

impl Stats {
    fn new() -> Self {
        Stats {
            n: 0.0,
            sum: 0.0,
            sum2: 0.0,
        }
    }
    fn push(&mut self, z: f64) {
        self.n += 1.0;
        self.sum += z;
        self.sum2 += z * z;
    }
    fn mean(&self) -> f64 {
        self.sum / self.n
    }
    fn var(&self) -> f64 {
        (self.sum2 - self.sum * self.sum / self.n) / (self.n - 1.0)
    }
}

fn noise() -> OdometryNoise {
    OdometryNoise {
        noise: field::MotionNoise {
            x_per_m: 0.1,
            y_per_m: 0.2,
            theta_per_rad: 0.1,
            theta_rad_per_m: 0.2,
            x_floor_m: 0.0005,
            y_floor_m: 0.0005,
            theta_floor_rad: 0.001,
        },
        ..OdometryNoise::none()
    }
}

/// Standardised errors (z_x, z_y, z_θ) of `n` frames walking a circle, after the
/// acceleration phase, and the mean relative x error.
fn standardised(model: OdometryNoise, seed: u64, n: usize) -> ([Stats; 3], Stats) {
    let mut cfg = aibo();
    cfg.start = field::Pose2::new(0.0, -0.8, 0.0);
    cfg.odometry = model;
    let frame = 1.0 / cfg.frame_rate_hz;
    let mut world = World::new(cfg, seed).unwrap();
    let cmd = walk(0.2, 0.05, 0.3);
    run(&mut world, &cmd, 30);
    let mut z = [Stats::new(), Stats::new(), Stats::new()];
    let mut rel = Stats::new();
    for _ in 0..n {
        let (o, _) = world.step(&cmd);
        let b = world.believed_odometry();
        let (m, k) = (&model, &model.noise);
        // the formula of docs/scenarios.md, written out (not field::MotionNoise::sigmas)
        let dist = (b.x * b.x + b.y * b.y).sqrt();
        let sx = k.x_per_m * b.x.abs() + k.x_floor_m;
        let sy = k.y_per_m * b.y.abs() + k.y_floor_m;
        let st = k.theta_per_rad * b.theta.abs() + k.theta_rad_per_m * dist + k.theta_floor_rad;
        z[0].push((o.odometry.x - b.x * (1.0 + m.bias_x)) / sx);
        z[1].push((o.odometry.y - b.y * (1.0 + m.bias_y)) / sy);
        let dth = field::angle_diff(o.odometry.theta, b.theta) - m.bias_theta_rps * frame;
        z[2].push(dth / st);
        rel.push(o.odometry.x / b.x - 1.0);
    }
    (z, rel)
}

#[test]
fn error_mean_and_variance_match_the_model() {
    let n = 4000;
    let (z, _) = standardised(noise(), 11, n);
    let mean_bound = 4.0 / (n as f64).sqrt();
    let var_bound = 5.0 * (2.0 / n as f64).sqrt();
    for (k, s) in z.iter().enumerate() {
        assert!(
            s.mean().abs() < mean_bound,
            "component {k}: mean {}",
            s.mean()
        );
        assert!(
            (s.var() - 1.0).abs() < var_bound,
            "component {k}: var {}",
            s.var()
        );
    }
}

#[test]
fn wrong_variance_would_be_detected() {
    // the same errors standardised with half the true σ have variance 4, far outside
    // the bound: the check above can fail
    let n = 4000;
    let (z, _) = standardised(noise(), 11, n);
    let var_bound = 5.0 * (2.0 / n as f64).sqrt();
    assert!((4.0 * z[0].var() - 1.0).abs() > var_bound);
}

#[test]
fn bias_shows_up_as_a_mean_offset() {
    let n = 2000;
    let model = OdometryNoise {
        bias_x: -0.05,
        ..noise()
    };
    let (z, rel) = standardised(model, 12, n);
    // around the biased mean the errors are still the model's
    assert!(z[0].mean().abs() < 4.0 / (n as f64).sqrt());
    // relative error per frame: mean −5 %, σ ≈ sigma_x_per_m + floor / |dx| (≤ 0.2 here)
    let bound = 4.0 * 0.2 / (n as f64).sqrt();
    assert!(
        (rel.mean() + 0.05).abs() < bound,
        "relative mean {}",
        rel.mean()
    );
}

#[test]
fn standing_still_reports_exactly_nothing() {
    let mut cfg = aibo();
    cfg.odometry = noise();
    let mut world = World::new(cfg, 5).unwrap();
    for (o, _) in run(&mut world, &walk(0.0, 0.0, 0.0), 30) {
        assert_eq!(o.odometry, field::Pose2::IDENTITY);
    }
}
