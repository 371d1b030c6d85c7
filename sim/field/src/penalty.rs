//! Where a penalized robot is put back: what both the world (which puts it there) and
//! the robot (which is told it was unpenalized, not where it stands) know, as the SPL
//! rules say it: in its own half, on a touchline, facing the field.

use crate::{FieldMap, Pose2, Side};

/// Where along the touchline a penalized robot returns by default: level with its own
/// penalty mark on fields that have one (`spl-2020`: x = −3.2 m), else halfway between the
/// centre line and its own goal line (`four-legged-2007`: −1.35 m, `spl-2008`: −1.5 m).
/// The SPL rules put the robot back in its own half on the touchline farther from the
/// ball, facing the field; the exact spot is our reading of them.
pub fn penalty_return_x(field: &FieldMap) -> f64 {
    let goal_line = field.field_length_m / 2.0;
    if field.penalty_mark_distance_m > 0.0 {
        -(goal_line - field.penalty_mark_distance_m)
    } else {
        -goal_line / 2.0
    }
}

/// The pose a penalized robot is put down at: on the centre of the `side` touchline at
/// `x_m`, facing the field (the left touchline, +y, faces −90°; the right one +90°).
pub fn penalty_return(field: &FieldMap, side: Side, x_m: f64) -> Pose2 {
    let y = field.field_width_m / 2.0 - field.line_width_m / 2.0;
    match side {
        Side::Left => Pose2::new(x_m, y, -std::f64::consts::FRAC_PI_2),
        Side::Right => Pose2::new(x_m, -y, std::f64::consts::FRAC_PI_2),
    }
}

/// The two poses the rules allow for a robot coming back from a penalty: the default
/// spot ([`penalty_return_x`]) on the left and on the right touchline, each facing the
/// field. A robot told it was unpenalized knows it stands at one of them (which one
/// depends on where the ball is).
pub fn penalty_return_spots(field: &FieldMap) -> [Pose2; 2] {
    let x = penalty_return_x(field);
    [
        penalty_return(field, Side::Left, x),
        penalty_return(field, Side::Right, x),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_spots_face_the_field_level_with_the_penalty_mark_or_halfway() {
        let f = FieldMap::preset("spl-2020").unwrap();
        let [l, r] = penalty_return_spots(&f);
        assert!((l.x + 3.2).abs() < 1e-9 && (r.x + 3.2).abs() < 1e-9);
        assert!(l.y > 2.9 && (l.y + r.y).abs() < 1e-12);
        assert!((l.theta + std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert!((r.theta - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        let f = FieldMap::preset("four-legged-2007").unwrap();
        assert!((penalty_return_x(&f) + 1.35).abs() < 1e-9);
    }
}
