//! The landmark sensor model shared by the localizers: expected range and bearing of a
//! landmark from a pose, data association for percepts whose identity the detector could
//! not tell, and the per-percept likelihood p(z | pose) from range and bearing Gaussians
//! with an outlier floor.
//!
//! **Range-only** (`sensor_model = "range-only"`): the likelihood uses the range alone,
//! the thesis's regime ("the location of the robot is estimated through triangulation
//! using the distance to the landmarks", ch. 6.3.1). A bearing error in a percept then
//! changes no likelihood; the heading is observable only through the motion (a pose's
//! ranges do not depend on its heading). Every localizer that reads landmark percepts
//! builds its model here and follows the choice; where one needs a heading that only a
//! bearing can give from one frame (`vision`), its docs say what it does.

use field::params::{Choice, Real};
use field::{Landmark, ObjectKind, ParamError, Params, Percept, Pose2, angle_diff};

/// Expected (range, bearing) of a landmark seen from `pose` (bearing relative to the
/// heading).
#[inline]
pub fn expected(pose: &Pose2, landmark: &Landmark) -> (f64, f64) {
    pose.range_bearing_to(landmark.position)
}

/// True when `landmark` could be what `percept` saw: its id when the detector knows it,
/// else the same kind and colour.
#[inline]
pub fn could_be(percept: &Percept, landmark: &Landmark) -> bool {
    match percept.landmark {
        Some(id) => id == landmark.id,
        None => {
            ObjectKind::of_landmark(&landmark.kind) == percept.kind
                && landmark.material == percept.material
        }
    }
}

/// Sensor-model parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorModel {
    /// Range σ as a share of the measured range.
    pub range_sigma_rel: f64,
    /// Range σ floor, metres.
    pub range_sigma_m: f64,
    /// Bearing σ, radians.
    pub bearing_sigma_rad: f64,
    /// Likelihood floor relative to a perfect match (outliers, false positives), in
    /// `[0, 1)`: keeps one wrong percept from zeroing a pose.
    pub outlier: f64,
    /// True: the likelihood ignores the bearing (module docs, `sensor_model =
    /// "range-only"`); false: range and bearing (the default).
    pub range_only: bool,
}

/// The `sensor_model` parameter: range and bearing (default) or range alone.
pub const SENSOR_MODEL: Choice = Choice::new(
    "sensor_model",
    &["range-bearing", "range-only"],
    "sensor model: percepts scored by range and bearing, or by range alone (the thesis's \
     triangulation from distances; the heading then comes from the motion)",
);

impl Default for SensorModel {
    fn default() -> Self {
        SensorModel {
            range_sigma_rel: 0.15,
            range_sigma_m: 0.10,
            bearing_sigma_rad: 0.10,
            outlier: 0.05,
            range_only: false,
        }
    }
}

impl SensorModel {
    /// Reads `sensor_range_sigma_rel`, `sensor_range_sigma_m`, `sensor_bearing_sigma_deg`,
    /// `sensor_outlier` and `sensor_model` ([`SENSOR_MODEL`]) from the parameters (defaults
    /// as [`SensorModel::default`]).
    pub fn from_params(p: &Params) -> Result<SensorModel, ParamError> {
        let d = SensorModel::default();
        Ok(SensorModel {
            range_sigma_rel: p.real(Real::new(
                "sensor_range_sigma_rel",
                d.range_sigma_rel,
                0.0..=2.0,
                "m/m",
                "sensor model: range σ per metre of measured range",
            ))?,
            range_sigma_m: p.real(Real::new(
                "sensor_range_sigma_m",
                d.range_sigma_m,
                1e-3..=10.0,
                "m",
                "sensor model: range σ added to the proportional part",
            ))?,
            bearing_sigma_rad: p
                .real(Real::new(
                    "sensor_bearing_sigma_deg",
                    d.bearing_sigma_rad.to_degrees(),
                    0.01..=180.0,
                    "deg",
                    "sensor model: bearing σ",
                ))?
                .to_radians(),
            outlier: p.real(Real::new(
                "sensor_outlier",
                d.outlier,
                0.0..=0.99,
                "",
                "sensor model: likelihood floor of a percept relative to a perfect match",
            ))?,
            range_only: p.choice(SENSOR_MODEL)? == "range-only",
        })
    }

    /// Range σ for a measured range.
    #[inline]
    pub fn range_sigma(&self, range_m: f64) -> f64 {
        self.range_sigma_rel * range_m.abs() + self.range_sigma_m
    }

    /// Unnormalised Gaussian match in `(0, 1]` of one percept against one landmark (of the
    /// range alone when [`SensorModel::range_only`]).
    #[inline]
    pub fn match_landmark(&self, pose: &Pose2, percept: &Percept, landmark: &Landmark) -> f64 {
        let (r, b) = expected(pose, landmark);
        let sr = self.range_sigma(percept.range_m);
        let er = (percept.range_m - r) / sr;
        if self.range_only {
            return libm::exp(-0.5 * er * er);
        }
        let eb = angle_diff(percept.bearing_rad, b) / self.bearing_sigma_rad;
        libm::exp(-0.5 * (er * er + eb * eb))
    }

    /// Likelihood of one landmark percept at `pose`, in `(0, 1]`: the best-matching
    /// candidate landmark, blended by the percept's quality with the outlier floor.
    pub fn likelihood(&self, pose: &Pose2, percept: &Percept, landmarks: &[Landmark]) -> f64 {
        let best = landmarks
            .iter()
            .filter(|l| could_be(percept, l))
            .map(|l| self.match_landmark(pose, percept, l))
            .fold(0.0, f64::max);
        let q = percept.quality.clamp(0.0, 1.0);
        let floor = self.outlier;
        floor + (1.0 - floor) * q * best
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use field::{FieldMap, Material};

    fn percept_of(pose: &Pose2, l: &Landmark, known: bool) -> Percept {
        let (r, b) = expected(pose, l);
        Percept::of_landmark(l, r, b, known)
    }

    #[test]
    fn exact_percept_is_most_likely_at_the_true_pose() {
        let f = FieldMap::four_legged_2007();
        let lm = f.landmarks();
        let truth = Pose2::new(0.5, -0.3, 0.4);
        let p = percept_of(&truth, &lm[1], true);
        let m = SensorModel::default();
        let at = m.likelihood(&truth, &p, &lm);
        assert!((at - 1.0).abs() < 1e-12);
        let off = m.likelihood(&Pose2::new(1.5, -0.3, 0.4), &p, &lm);
        assert!(off < at && off >= m.outlier);
    }

    #[test]
    fn ambiguous_percept_matches_either_candidate() {
        let f = FieldMap::spl_2020();
        let lm = f.landmarks();
        let truth = Pose2::new(2.0, 0.0, 0.0);
        let p = percept_of(&truth, &lm[1], false);
        assert_eq!(p.material, Material::White);
        let m = SensorModel::default();
        // the mirrored pose sees the own goal exactly where the truth sees the opponent's
        let mirror = Pose2::new(-2.0, 0.0, std::f64::consts::PI);
        assert!((m.likelihood(&mirror, &p, &lm) - 1.0).abs() < 1e-9);
    }
}
