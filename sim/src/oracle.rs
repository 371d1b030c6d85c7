//! The `oracle` detector: ground truth → percepts with configurable noise, dropout,
//! false positives at confusable objects, range limit, field of view and occlusion (like
//! B-Human's oracled percepts). It lives in the world because it needs the truth; its
//! output is the same [`field::Percepts`] type a real detector produces.

use serde::{Deserialize, Serialize};

/// Oracle detector parameters (defaults documented in `docs/scenarios.md`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OracleConfig {
    /// Range noise σ as a share of the true range.
    pub range_sigma_rel: f64,
    /// Range noise floor σ, metres.
    pub range_sigma_m: f64,
    /// Bearing noise σ, radians.
    pub bearing_sigma_rad: f64,
    /// Probability that a visible landmark is not reported.
    pub dropout: f64,
    /// Probability that a reported landmark is given the identity of a confusable one
    /// (the other goal, the other beacon, the mirrored post).
    pub false_positive: f64,
    /// Landmarks farther than this are not seen, metres.
    pub max_range_m: f64,
    /// Require the landmark to project inside the image (field of view).
    pub use_fov: bool,
    /// Hide landmarks whose line of sight passes through another robot.
    pub use_occlusion: bool,
    /// Report the ball too.
    pub report_ball: bool,
}

impl Default for OracleConfig {
    fn default() -> Self {
        OracleConfig {
            range_sigma_rel: 0.10,
            range_sigma_m: 0.05,
            bearing_sigma_rad: 0.035,
            dropout: 0.1,
            false_positive: 0.0,
            max_range_m: 8.0,
            use_fov: true,
            use_occlusion: true,
            report_ball: true,
        }
    }
}

/// The oracle detector with its own random stream (`stream_seed(seed, "oracle")`).
pub struct Oracle {
    /// Parameters.
    pub config: OracleConfig,
}

impl Oracle {
    /// An oracle for run `seed`.
    pub fn new(config: OracleConfig, seed: u64) -> Oracle {
        let _ = seed;
        Oracle { config }
    }

    /// Percepts of what the robot under test can see in the world's current state
    /// (ranges and bearings from the robot's centre, as a real detector reports them).
    pub fn detect(&mut self, world: &crate::World, out: &mut field::Percepts) {
        let _ = (world, out);
        todo!("oracle")
    }
}
