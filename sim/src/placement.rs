//! Where a robot may be placed: footprints as convex shapes, their overlap test, the
//! field's fixed obstacles (goal posts, a box goal's walls, beacons) and the carpet less a
//! footprint's reach. One geometry for the scenario loader (which refuses a written pose
//! that breaks a rule, with a message) and for the world (which resolves a kidnap target
//! only known at the event, `mirror`, `random` or `by`, onto a pose that keeps them).

use field::{FieldMap, Footprint, GoalKind, Pose2, RobotSpec};
use glam::DVec2;

/// A convex shape in the field plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// A disc.
    Circle {
        /// Centre, m.
        c: DVec2,
        /// Radius, m.
        r: f64,
    },
    /// An oriented rectangle.
    Rect {
        /// Centre, m.
        c: DVec2,
        /// Unit vector of the rectangle's x axis.
        axis: DVec2,
        /// Half extents along its x and y axes, m.
        half: DVec2,
    },
}

impl Shape {
    /// An axis-aligned rectangle.
    pub fn rect(c: DVec2, half: DVec2) -> Shape {
        Shape::Rect {
            c,
            axis: DVec2::X,
            half,
        }
    }

    /// The smallest half extent (a disc's radius): how thin the obstacle is.
    pub fn thinnest_m(&self) -> f64 {
        match *self {
            Shape::Circle { r, .. } => r,
            Shape::Rect { half, .. } => half.min_element(),
        }
    }
}

/// The robot's footprint at a pose.
pub fn footprint(spec: &RobotSpec, pose: &Pose2) -> Shape {
    match spec.footprint {
        Footprint::Box { length_m, width_m } => Shape::Rect {
            c: pose.position(),
            axis: pose.heading(),
            half: DVec2::new(length_m / 2.0, width_m / 2.0),
        },
        Footprint::Circle { diameter_m } => Shape::Circle {
            c: pose.position(),
            r: diameter_m / 2.0,
        },
    }
}

/// Projection half-width of a rectangle onto a unit axis `n`.
fn rect_radius(axis: DVec2, half: DVec2, n: DVec2) -> f64 {
    half.x * axis.dot(n).abs() + half.y * axis.perp().dot(n).abs()
}

/// True when two shapes overlap (touching counts as clear).
pub fn overlap(a: &Shape, b: &Shape) -> bool {
    match (*a, *b) {
        (Shape::Circle { c: c1, r: r1 }, Shape::Circle { c: c2, r: r2 }) => {
            (c1 - c2).length_squared() < (r1 + r2) * (r1 + r2)
        }
        (Shape::Rect { c, axis, half }, Shape::Circle { c: cc, r })
        | (Shape::Circle { c: cc, r }, Shape::Rect { c, axis, half }) => {
            let d = cc - c;
            let local = DVec2::new(d.dot(axis), d.dot(axis.perp()));
            let nearest = local.clamp(-half, half);
            (local - nearest).length_squared() < r * r
        }
        (
            Shape::Rect {
                c: c1,
                axis: a1,
                half: h1,
            },
            Shape::Rect {
                c: c2,
                axis: a2,
                half: h2,
            },
        ) => {
            let d = c2 - c1;
            [a1, a1.perp(), a2, a2.perp()]
                .into_iter()
                .all(|n| d.dot(n).abs() < rect_radius(a1, h1, n) + rect_radius(a2, h2, n))
        }
    }
}

/// The field's fixed obstacles a robot may not be placed on: goal posts (and a box goal's
/// side and back walls) and beacons, each with a name for messages (numbers written with
/// `num`).
pub fn obstacles(field: &FieldMap, num: fn(f64) -> String) -> Vec<(String, Shape)> {
    let mut out = Vec::new();
    let g = &field.goal;
    let t = g.post_diameter_m;
    let gx = -field.own_goal_line_x();
    for (end, s) in [("own", -1.0), ("opp", 1.0)] {
        let x = s * gx;
        match g.kind {
            GoalKind::Posts => {
                for (side, y) in [("left", g.post_centre_y_m), ("right", -g.post_centre_y_m)] {
                    out.push((
                        format!("goal post post-{end}-{side} at ({}, {})", num(x), num(y)),
                        Shape::Circle {
                            c: DVec2::new(x, y),
                            r: t / 2.0,
                        },
                    ));
                }
            }
            GoalKind::Box => {
                for (side, y) in [("left", g.post_centre_y_m), ("right", -g.post_centre_y_m)] {
                    out.push((
                        format!(
                            "the {end} goal's {side} post and side wall (x from {} to {}, y = {})",
                            num(x),
                            num(x + s * g.depth_m),
                            num(y)
                        ),
                        Shape::rect(
                            DVec2::new(x + s * g.depth_m / 2.0, y),
                            DVec2::new((g.depth_m + t) / 2.0, t / 2.0),
                        ),
                    ));
                }
                out.push((
                    format!(
                        "the {end} goal's back wall (x = {}, |y| <= {})",
                        num(x + s * g.depth_m),
                        num(g.post_centre_y_m)
                    ),
                    Shape::rect(
                        DVec2::new(x + s * g.depth_m, 0.0),
                        DVec2::new(t / 2.0, g.post_centre_y_m + t / 2.0),
                    ),
                ));
            }
        }
    }
    for b in &field.beacons {
        let side = if b.y_m >= 0.0 { "left" } else { "right" };
        out.push((
            format!(
                "beacon-{side} at ({}, {}), Ø {} m",
                num(b.x_m),
                num(b.y_m),
                num(b.diameter_m)
            ),
            Shape::Circle {
                c: DVec2::new(b.x_m, b.y_m),
                r: b.diameter_m / 2.0,
            },
        ));
    }
    out
}

/// How far the footprint at `pose` reaches from its centre along x and along y.
pub fn reach(spec: &RobotSpec, pose: &Pose2) -> DVec2 {
    match footprint(spec, pose) {
        Shape::Circle { r, .. } => DVec2::splat(r),
        Shape::Rect { axis, half, .. } => DVec2::new(
            rect_radius(axis, half, DVec2::X),
            rect_radius(axis, half, DVec2::Y),
        ),
    }
}

/// Slack of [`inside_carpet`]: a footprint touching the edge is inside.
pub const EDGE_SLACK_M: f64 = 1e-9;

/// The region the centre of a footprint at `pose`'s heading may occupy: `|x| <= r.x`,
/// `|y| <= r.y` (the carpet's half extents less the footprint's reach; negative when the
/// footprint is larger than the carpet).
pub fn allowed_half_extent(field: &FieldMap, spec: &RobotSpec, pose: &Pose2) -> DVec2 {
    field.carpet_half_extent() - reach(spec, pose)
}

/// True when the footprint at `pose` lies inside the carpet (the world's walls stand just
/// outside it and would push a robot hanging over the edge back).
pub fn inside_carpet(field: &FieldMap, spec: &RobotSpec, pose: &Pose2) -> bool {
    let a = allowed_half_extent(field, spec, pose);
    pose.x.abs() <= a.x + EDGE_SLACK_M && pose.y.abs() <= a.y + EDGE_SLACK_M
}

/// True when a robot of `spec` placed at `pose` has its footprint inside the carpet and
/// clear of every shape of `blocked` (the field's obstacles, other robots).
pub fn clear(field: &FieldMap, spec: &RobotSpec, pose: &Pose2, blocked: &[Shape]) -> bool {
    if !(pose.is_finite() && inside_carpet(field, spec, pose)) {
        return false;
    }
    let shape = footprint(spec, pose);
    !blocked.iter().any(|b| overlap(&shape, b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotated_box_overlaps_only_when_its_corner_reaches() {
        let spec = RobotSpec::aibo_ers7();
        let post = Shape::Circle {
            c: DVec2::new(0.2, 0.0),
            r: 0.015,
        };
        // the post's near edge is at x = 0.185; the 0.30 × 0.18 m box centred at x = 0.09
        // reaches 0.24 facing +x, but only 0.18 turned by 90°
        assert!(overlap(
            &footprint(&spec, &Pose2::new(0.09, 0.0, 0.0)),
            &post
        ));
        let turned = Pose2::new(0.09, 0.0, std::f64::consts::FRAC_PI_2);
        assert!(!overlap(&footprint(&spec, &turned), &post));
        assert!(!overlap(
            &footprint(&spec, &Pose2::new(0.0, 0.0, 0.0)),
            &post
        ));
    }

    #[test]
    fn clear_needs_the_whole_footprint_on_the_carpet_and_off_the_obstacles() {
        let f = FieldMap::four_legged_2007();
        let spec = RobotSpec::aibo_ers7();
        let obstacles: Vec<Shape> = obstacles(&f, |x| x.to_string())
            .into_iter()
            .map(|o| o.1)
            .collect();
        let h = f.carpet_half_extent();
        assert!(clear(&f, &spec, &Pose2::new(-1.0, 0.5, 0.3), &obstacles));
        // 0.15 m of the box's half length hangs over the edge at x = h.x - 0.1
        assert!(!clear(
            &f,
            &spec,
            &Pose2::new(h.x - 0.1, 1.0, 0.0),
            &obstacles
        ));
        // turned by 90°, only the half width (0.09 m) reaches along x
        assert!(clear(
            &f,
            &spec,
            &Pose2::new(h.x - 0.1, 1.0, std::f64::consts::FRAC_PI_2),
            &obstacles
        ));
        let b = &f.beacons[0];
        assert!(!clear(
            &f,
            &spec,
            &Pose2::new(b.x_m, b.y_m, 0.0),
            &obstacles
        ));
        assert!(!clear(
            &f,
            &spec,
            &Pose2::new(f64::NAN, 0.0, 0.0),
            &obstacles
        ));
    }
}
