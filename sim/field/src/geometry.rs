//! Planar poses and angle helpers.
//!
//! Trigonometry goes through `libm` so that results are bit-identical across platforms
//! (std's `sin`/`cos` have unspecified precision).

use glam::DVec2;
use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, TAU};

/// Wraps an angle into `(-π, π]`.
pub fn wrap_angle(a: f64) -> f64 {
    if !a.is_finite() {
        return a;
    }
    let mut r = a % TAU; // exact
    if r > PI {
        r -= TAU;
    } else if r <= -PI {
        r += TAU;
    }
    r
}

/// Signed smallest difference `a − b`, wrapped into `(-π, π]`.
pub fn angle_diff(a: f64, b: f64) -> f64 {
    wrap_angle(a - b)
}

/// Deterministic sine (libm).
#[inline]
pub fn sin(a: f64) -> f64 {
    libm::sin(a)
}

/// Deterministic cosine (libm).
#[inline]
pub fn cos(a: f64) -> f64 {
    libm::cos(a)
}

/// Deterministic `atan2` (libm).
#[inline]
pub fn atan2(y: f64, x: f64) -> f64 {
    libm::atan2(y, x)
}

/// A pose in the plane: position in metres and heading in radians (counter-clockwise from +x).
///
/// As a transform, a pose maps points from its own frame into the parent frame:
/// `p_parent = R(theta) · p_local + (x, y)`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose2 {
    /// Position x, metres.
    pub x: f64,
    /// Position y, metres.
    pub y: f64,
    /// Heading, radians, kept in `(-π, π]` by the constructors.
    pub theta: f64,
}

impl Pose2 {
    /// The identity pose.
    pub const IDENTITY: Pose2 = Pose2 {
        x: 0.0,
        y: 0.0,
        theta: 0.0,
    };

    /// A pose with the heading wrapped into `(-π, π]`.
    pub fn new(x: f64, y: f64, theta: f64) -> Self {
        Pose2 {
            x,
            y,
            theta: wrap_angle(theta),
        }
    }

    /// Position as a vector.
    pub fn position(&self) -> DVec2 {
        DVec2::new(self.x, self.y)
    }

    /// Unit vector of the heading.
    pub fn heading(&self) -> DVec2 {
        DVec2::new(cos(self.theta), sin(self.theta))
    }

    /// `self ∘ other`: applies `other` (expressed in this pose's frame) after `self`.
    pub fn compose(&self, other: &Pose2) -> Pose2 {
        let (s, c) = (sin(self.theta), cos(self.theta));
        Pose2::new(
            self.x + c * other.x - s * other.y,
            self.y + s * other.x + c * other.y,
            self.theta + other.theta,
        )
    }

    /// The inverse transform: `p.compose(&p.inverse()) ≈ IDENTITY`.
    pub fn inverse(&self) -> Pose2 {
        let (s, c) = (sin(self.theta), cos(self.theta));
        Pose2::new(
            -(c * self.x + s * self.y),
            s * self.x - c * self.y,
            -self.theta,
        )
    }

    /// The pose of `other` expressed in this pose's frame: `self⁻¹ ∘ other`.
    pub fn between(&self, other: &Pose2) -> Pose2 {
        self.inverse().compose(other)
    }

    /// Maps a point from this pose's frame into the parent frame.
    pub fn transform_point(&self, p: DVec2) -> DVec2 {
        let (s, c) = (sin(self.theta), cos(self.theta));
        DVec2::new(self.x + c * p.x - s * p.y, self.y + s * p.x + c * p.y)
    }

    /// Maps a point from the parent frame into this pose's frame.
    pub fn inverse_transform_point(&self, p: DVec2) -> DVec2 {
        let (s, c) = (sin(self.theta), cos(self.theta));
        let d = p - self.position();
        DVec2::new(c * d.x + s * d.y, -s * d.x + c * d.y)
    }

    /// Range and bearing (radians, relative to the heading) from this pose to a point.
    pub fn range_bearing_to(&self, p: DVec2) -> (f64, f64) {
        let local = self.inverse_transform_point(p);
        (local.length(), atan2(local.y, local.x))
    }

    /// Euclidean distance between the positions of two poses.
    pub fn distance(&self, other: &Pose2) -> f64 {
        (self.position() - other.position()).length()
    }

    /// True when all three components are finite.
    pub fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.theta.is_finite()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn wrap_angle_keeps_half_open_interval() {
        assert_eq!(wrap_angle(PI), PI);
        assert_eq!(wrap_angle(-PI), PI);
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(0.5 + TAU) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn range_bearing_of_point_ahead_left() {
        let p = Pose2::new(1.0, 1.0, std::f64::consts::FRAC_PI_2);
        let (r, b) = p.range_bearing_to(DVec2::new(0.0, 2.0));
        assert!((r - 2f64.sqrt()).abs() < 1e-12);
        assert!((b - std::f64::consts::FRAC_PI_4).abs() < 1e-12);
    }

    proptest! {
        #[test]
        fn wrap_angle_range(a in -1e4f64..1e4) {
            let w = wrap_angle(a);
            prop_assert!(w > -PI && w <= PI);
            prop_assert!((sin(w) - sin(a)).abs() < 1e-9 && (cos(w) - cos(a)).abs() < 1e-9);
        }

        #[test]
        fn compose_inverse_round_trip(x in -10f64..10.0, y in -10f64..10.0, t in -4f64..4.0,
                                      x2 in -10f64..10.0, y2 in -10f64..10.0, t2 in -4f64..4.0) {
            let a = Pose2::new(x, y, t);
            let b = Pose2::new(x2, y2, t2);
            let id = a.compose(&a.inverse());
            prop_assert!(id.x.abs() < 1e-9 && id.y.abs() < 1e-9 && id.theta.abs() < 1e-9);
            let back = a.compose(&a.between(&b));
            prop_assert!((back.x - b.x).abs() < 1e-9 && (back.y - b.y).abs() < 1e-9);
            prop_assert!(angle_diff(back.theta, b.theta).abs() < 1e-9);
            let p = DVec2::new(x2, y2);
            let q = a.inverse_transform_point(a.transform_point(p));
            prop_assert!((p - q).length() < 1e-9);
        }
    }
}
