//! A localizer implemented outside the agents crates, run through the harness library
//! beside built-in ones: for teams who would rather link than spawn a process
//! (`exec:PATH`, docs/protocol.md).
//!
//! `Nudge` dead-reckons from the announced start pose and, for every identified landmark
//! percept, moves its position a fixed share of the way towards the position the percept
//! implies (the landmark minus the measured range along the measured bearing) — a
//! deliberately small complementary filter, not a method from the thesis. It reads one
//! parameter, `gain`, through a declaration like every built-in.
//!
//! ```sh
//! cargo run --release --example custom_localizer [-- SCENARIO [SEEDS]]
//! ```
//!
//! prints one line per localizer (`odometry`, `nudge`, `ekf`) with its mean position
//! error over the seeds. The three share one world per seed (a scripted scenario feeds
//! every localizer of a run the same frames), so the numbers are a paired comparison.
#![forbid(unsafe_code)]

use field::params::Real;
use field::{ParamError, Percepts, Pose2};
use fieldsim::run::{RunRequest, run};
use localization::{Estimate, Localizer, RobotSetup};
use std::collections::BTreeMap;

/// Share of the way towards the percept-implied position per percept.
const GAIN: Real = Real::new(
    "gain",
    0.05,
    0.0..=1.0,
    "",
    "share of the way towards each identified percept's implied position",
);

struct Nudge {
    pose: Pose2,
    gain: f64,
    landmarks: Vec<(u16, glam::DVec2)>,
}

impl Nudge {
    fn build(setup: &RobotSetup<'_>) -> Result<Box<dyn Localizer>, ParamError> {
        Ok(Box::new(Nudge {
            pose: setup.start_or_centre(),
            gain: setup.params.real(GAIN)?,
            landmarks: setup
                .landmarks
                .iter()
                .map(|l| (l.id.0, l.position))
                .collect(),
        }))
    }
}

impl Localizer for Nudge {
    fn name(&self) -> &'static str {
        "nudge"
    }

    fn predict(&mut self, odometry: &Pose2) {
        self.pose = self.pose.compose(odometry);
    }

    fn update(&mut self, percepts: &Percepts) {
        for p in percepts.landmarks() {
            let Some(id) = p.landmark else { continue };
            let Some((_, at)) = self.landmarks.iter().find(|(i, _)| *i == id.0) else {
                continue;
            };
            let dir = self.pose.theta + p.bearing_rad;
            let implied_x = at.x - p.range_m * libm::cos(dir);
            let implied_y = at.y - p.range_m * libm::sin(dir);
            let g = self.gain * p.quality;
            self.pose = Pose2::new(
                self.pose.x + g * (implied_x - self.pose.x),
                self.pose.y + g * (implied_y - self.pose.y),
                self.pose.theta,
            );
        }
    }

    fn estimate(&self) -> Estimate {
        Estimate {
            pose: self.pose,
            covariance: [[0.0; 3]; 3],
            confidence: 1.0,
        }
    }
}

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let scenario = args
        .next()
        .unwrap_or_else(|| "nominal-four-legged-2007".to_string());
    let seeds: u64 = args.next().map(|s| s.parse()).transpose()?.unwrap_or(3);
    fieldsim::external::register_localizer("nudge", Nudge::build).map_err(anyhow::Error::msg)?;
    let scenarios = fieldsim::suite::load_all(std::slice::from_ref(&scenario))?;
    let sc = &scenarios[0];
    let localizers: Vec<String> = ["odometry", "nudge", "ekf"].map(String::from).to_vec();
    let overrides = BTreeMap::new();
    let mut errors: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    for seed in 1..=seeds {
        for (name, result) in run(&RunRequest {
            scenario: sc,
            detector: "oracle",
            localizers: &localizers,
            seed,
            overrides: &overrides,
        }) {
            let out = result.map_err(|e| anyhow::anyhow!("{name}, seed {seed}: {e}"))?;
            errors
                .entry(name)
                .or_default()
                .push(out.summary.stats.pos_mae_m);
        }
    }
    println!(
        "{} with oracle percepts, {seeds} seeds: mean position error",
        sc.name
    );
    for name in &localizers {
        let e = &errors[name];
        println!(
            "  {name:<10} {:.3} m",
            e.iter().sum::<f64>() / e.len() as f64
        );
    }
    Ok(())
}
