//! Value checks that say what is allowed: numeric ranges, poses on the carpet, robot
//! footprints clear of goal posts, goal walls and beacons, and the field objects a file
//! may override (`[field_overrides]` beacons and clutter, checked like every preset's).

use super::doc::Issue;
use field::{FieldMap, Footprint, GoalKind, Pose2, RobotSpec};
use glam::DVec2;
use render::Clutter;

/// Lower bound of a range.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Lo {
    /// `lo < v`.
    Gt(f64),
    /// `lo <= v`.
    Ge(f64),
    /// No lower bound.
    Any,
}

/// Upper bound of a range.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Hi {
    /// `v <= hi`.
    Le(f64),
    /// No upper bound.
    Any,
}

/// A number for messages: rounded to 6 decimals, without trailing zeros.
pub(crate) fn fmt_num(x: f64) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    if x.abs() >= 1e12 {
        // scientific: 1e308 as `1e308`, not 309 digits (nor `inf` from the rounding below)
        return format!("{x:e}");
    }
    let r = (x * 1e6).round() / 1e6;
    if r == 0.0 {
        "0".to_string()
    } else {
        format!("{r}")
    }
}

/// The last component of a dotted key path (`events[2].at_s` → `at_s`).
pub(crate) fn leaf(key: &str) -> &str {
    let last = key.rsplit('.').next().unwrap_or(key);
    last.split('[').next().unwrap_or(last)
}

/// `0 < name <= 86400`, `name >= 0`, `any finite number`.
pub(crate) fn range_text(name: &str, lo: Lo, hi: Hi) -> String {
    let lo_s = match lo {
        Lo::Gt(l) => format!("{} < ", fmt_num(l)),
        Lo::Ge(l) => format!("{} <= ", fmt_num(l)),
        Lo::Any => String::new(),
    };
    let hi_s = match hi {
        Hi::Le(h) => format!(" <= {}", fmt_num(h)),
        Hi::Any => String::new(),
    };
    if lo_s.is_empty() && hi_s.is_empty() {
        "any finite number".to_string()
    } else {
        format!("{lo_s}{name}{hi_s}")
    }
}

/// Checks that `v` is finite and in the range; the error names the key and the range.
pub(crate) fn num(key: &str, v: f64, lo: Lo, hi: Hi) -> Result<f64, Issue> {
    num_named(key, leaf(key), v, lo, hi)
}

/// [`num`] for a value the key path does not name (an array element): `name` is what the
/// message calls it.
pub(crate) fn num_named(key: &str, name: &str, v: f64, lo: Lo, hi: Hi) -> Result<f64, Issue> {
    let range = range_text(name, lo, hi);
    if !v.is_finite() {
        return Err(Issue::new(
            key,
            format!("{name} = {v} is not a finite number: allowed {range}"),
        ));
    }
    let lo_ok = match lo {
        Lo::Gt(l) => v > l,
        Lo::Ge(l) => v >= l,
        Lo::Any => true,
    };
    let hi_ok = match hi {
        Hi::Le(h) => v <= h,
        Hi::Any => true,
    };
    if lo_ok && hi_ok {
        Ok(v)
    } else {
        Err(Issue::new(
            key,
            format!("{name} = {v} is out of range: allowed {range}"),
        ))
    }
}

/// An optional number with its default, checked like [`num`] (the default is not checked).
pub(crate) fn opt(key: &str, v: Option<f64>, default: f64, lo: Lo, hi: Hi) -> Result<f64, Issue> {
    match v {
        None => Ok(default),
        Some(v) => num(key, v, lo, hi),
    }
}

/// An optional angle given in degrees, returned in radians; the default (radians) is
/// returned untouched, so an unset key gives exactly the library default.
pub(crate) fn opt_deg(
    key: &str,
    v: Option<f64>,
    default_rad: f64,
    lo: Lo,
    hi: Hi,
) -> Result<f64, Issue> {
    match v {
        None => Ok(default_rad),
        Some(v) => num(key, v, lo, hi).map(f64::to_radians),
    }
}

/// Checks that a point lies on the carpet; `key` is the table holding `x_m` and `y_m`.
pub(crate) fn on_carpet(field: &FieldMap, key: &str, what: &str, p: DVec2) -> Result<(), Issue> {
    let h = field.carpet_half_extent();
    if field.on_carpet(p) {
        return Ok(());
    }
    let coord = if p.x.abs() > h.x { "x_m" } else { "y_m" };
    Err(Issue::new(
        super::doc::join(key, coord),
        format!(
            "{what} ({}, {}) is off the carpet: allowed -{hx} <= x_m <= {hx} and \
             -{hy} <= y_m <= {hy} (the {name} carpet is {l} × {w} m, centred on the centre spot)",
            fmt_num(p.x),
            fmt_num(p.y),
            hx = fmt_num(h.x),
            hy = fmt_num(h.y),
            name = field.name,
            l = fmt_num(field.carpet_length_m),
            w = fmt_num(field.carpet_width_m),
        ),
    ))
}

/// A convex shape in the field plane.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Shape {
    /// A disc.
    Circle { c: DVec2, r: f64 },
    /// An oriented rectangle: centre, unit x axis, half extents.
    Rect { c: DVec2, axis: DVec2, half: DVec2 },
}

impl Shape {
    fn rect(c: DVec2, half: DVec2) -> Shape {
        Shape::Rect {
            c,
            axis: DVec2::X,
            half,
        }
    }
}

/// The robot's footprint at a pose.
pub(crate) fn footprint(spec: &RobotSpec, pose: &Pose2) -> Shape {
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
pub(crate) fn overlap(a: &Shape, b: &Shape) -> bool {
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
/// side and back walls) and beacons, with names for messages.
pub(crate) fn obstacles(field: &FieldMap) -> Vec<(String, Shape)> {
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
                        format!(
                            "goal post post-{end}-{side} at ({}, {})",
                            fmt_num(x),
                            fmt_num(y)
                        ),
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
                            fmt_num(x),
                            fmt_num(x + s * g.depth_m),
                            fmt_num(y)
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
                        fmt_num(x + s * g.depth_m),
                        fmt_num(g.post_centre_y_m)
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
                fmt_num(b.x_m),
                fmt_num(b.y_m),
                fmt_num(b.diameter_m)
            ),
            Shape::Circle {
                c: DVec2::new(b.x_m, b.y_m),
                r: b.diameter_m / 2.0,
            },
        ));
    }
    out
}

/// Checks that a robot placed at `pose` stands on the carpet and clear of posts, goal walls
/// and beacons. `key` is the pose's table (`events[1].to`).
pub(crate) fn placement(
    field: &FieldMap,
    spec: &RobotSpec,
    key: &str,
    what: &str,
    pose: &Pose2,
) -> Result<(), Issue> {
    on_carpet(field, key, what, pose.position())?;
    let shape = footprint(spec, pose);
    for (name, obstacle) in obstacles(field) {
        if overlap(&shape, &obstacle) {
            return Err(Issue::new(
                key,
                format!(
                    "{what} ({}, {}, {}°) puts the {} footprint ({}) on {name}: allowed \
                     poses keep the footprint clear of goal posts, goal walls and beacons \
                     (at least {} m from a post's or beacon's centre always is)",
                    fmt_num(pose.x),
                    fmt_num(pose.y),
                    fmt_num(pose.theta.to_degrees()),
                    spec.name,
                    footprint_text(spec),
                    fmt_num(spec.footprint.bounding_radius_m() + obstacle_radius(&obstacle))
                ),
            ));
        }
    }
    inside_carpet(field, spec, key, what, pose)
}

/// How far the footprint at `pose` reaches from its centre along x and along y.
pub(crate) fn reach(spec: &RobotSpec, pose: &Pose2) -> DVec2 {
    match footprint(spec, pose) {
        Shape::Circle { r, .. } => DVec2::splat(r),
        Shape::Rect { axis, half, .. } => DVec2::new(
            rect_radius(axis, half, DVec2::X),
            rect_radius(axis, half, DVec2::Y),
        ),
    }
}

/// Checks that the footprint at `pose` lies inside the carpet (the world's walls stand
/// just outside it and would push a robot hanging over the edge back on the first frame).
pub(crate) fn inside_carpet(
    field: &FieldMap,
    spec: &RobotSpec,
    key: &str,
    what: &str,
    pose: &Pose2,
) -> Result<(), Issue> {
    let h = field.carpet_half_extent();
    let r = reach(spec, pose);
    // a hair of slack: a footprint touching the edge is inside
    let eps = 1e-9;
    let (ax, ay) = (h.x - r.x, h.y - r.y);
    if pose.x.abs() <= ax + eps && pose.y.abs() <= ay + eps {
        return Ok(());
    }
    let coord = if pose.x.abs() > ax + eps {
        "x_m"
    } else {
        "y_m"
    };
    Err(Issue::new(
        super::doc::join(key, coord),
        format!(
            "{what} ({}, {}, {}°) puts the {} footprint ({}) over the carpet edge: allowed \
             -{ax} <= x_m <= {ax} and -{ay} <= y_m <= {ay} at this heading (the carpet's \
             ±{hx} × ±{hy} m less the footprint's reach of {rx} m along x and {ry} m along y)",
            fmt_num(pose.x),
            fmt_num(pose.y),
            fmt_num(pose.theta.to_degrees()),
            spec.name,
            footprint_text(spec),
            ax = fmt_num(ax),
            ay = fmt_num(ay),
            hx = fmt_num(h.x),
            hy = fmt_num(h.y),
            rx = fmt_num(r.x),
            ry = fmt_num(r.y),
        ),
    ))
}

fn obstacle_radius(s: &Shape) -> f64 {
    match *s {
        Shape::Circle { r, .. } => r,
        Shape::Rect { half, .. } => half.min_element(),
    }
}

/// `0.3 × 0.18 m box` / `Ø 0.3 m circle`.
pub(crate) fn footprint_text(spec: &RobotSpec) -> String {
    match spec.footprint {
        Footprint::Box { length_m, width_m } => {
            format!("{} × {} m box", fmt_num(length_m), fmt_num(width_m))
        }
        Footprint::Circle { diameter_m } => format!("Ø {} m circle", fmt_num(diameter_m)),
    }
}

/// Largest beacon diameter, metres (the presets' are 0.10 m).
pub(crate) const BEACON_DIAMETER_MAX_M: f64 = 1.0;
/// Largest height of a beacon band, a clutter panel's edges and a beacon, metres (as for
/// occluder events).
pub(crate) const OBJECT_HEIGHT_MAX_M: f64 = 10.0;
/// Clutter and occluder corners lie within this distance of the centre spot along each
/// axis, metres.
pub(crate) const OBJECT_EXTENT_M: f64 = 100.0;

/// The beacons of a field map after `[field_overrides]`, checked like a preset's: each
/// centre on the carpet, a diameter in (0, [`BEACON_DIAMETER_MAX_M`]] m, at least one band,
/// each band's height in (0, [`OBJECT_HEIGHT_MAX_M`]] m and so is the total; keys are
/// `field_overrides.beacons[i]....`.
pub(crate) fn beacons(field: &FieldMap) -> Result<(), Issue> {
    for (i, b) in field.beacons.iter().enumerate() {
        let key = format!("field_overrides.beacons[{i}]");
        let k = |n: &str| super::doc::join(&key, n);
        let x = num(&k("x_m"), b.x_m, Lo::Any, Hi::Any)?;
        let y = num(&k("y_m"), b.y_m, Lo::Any, Hi::Any)?;
        on_carpet(field, &key, &format!("beacon {i}"), DVec2::new(x, y))?;
        num(
            &k("diameter_m"),
            b.diameter_m,
            Lo::Gt(0.0),
            Hi::Le(BEACON_DIAMETER_MAX_M),
        )?;
        if b.bands.is_empty() {
            return Err(Issue::new(
                k("bands"),
                "a beacon without bands has no height: allowed one or more \
                 [material, height_m] bands from the ground up, e.g. bands = [[\"white\", 0.2], [\"yellow\", 0.1]]",
            ));
        }
        for (j, band) in b.bands.iter().enumerate() {
            num_named(
                &format!("{}[{j}]", k("bands")),
                &format!("band {j}'s height_m"),
                band.1,
                Lo::Gt(0.0),
                Hi::Le(OBJECT_HEIGHT_MAX_M),
            )?;
        }
        num_named(
            &k("bands"),
            "the beacon's height (its bands' sum)",
            b.height_m(),
            Lo::Gt(0.0),
            Hi::Le(OBJECT_HEIGHT_MAX_M),
        )?;
    }
    Ok(())
}

/// The world's clutter panels (`[field_overrides] clutter`), checked like occluder
/// events: each corner coordinate in [−[`OBJECT_EXTENT_M`], [`OBJECT_EXTENT_M`]] m, a
/// base of non-zero length, `0 <= bottom_m < top_m <= ` [`OBJECT_HEIGHT_MAX_M`] m.
pub(crate) fn clutter(panels: &[Clutter]) -> Result<(), Issue> {
    for (i, c) in panels.iter().enumerate() {
        let key = format!("field_overrides.clutter[{i}]");
        let k = |n: &str| super::doc::join(&key, n);
        for (n, p) in [("from_m", c.from_m), ("to_m", c.to_m)] {
            for (j, v) in p.iter().enumerate() {
                num_named(
                    &k(n),
                    &format!("{n}[{j}]"),
                    *v,
                    Lo::Ge(-OBJECT_EXTENT_M),
                    Hi::Le(OBJECT_EXTENT_M),
                )?;
            }
        }
        if c.from_m == c.to_m {
            return Err(Issue::new(
                k("to_m"),
                format!(
                    "the panel's base from [{x}, {y}] to [{x}, {y}] has zero length: allowed \
                     to_m != from_m (a panel is drawn between its two base corners)",
                    x = fmt_num(c.from_m[0]),
                    y = fmt_num(c.from_m[1]),
                ),
            ));
        }
        let bottom = num(
            &k("bottom_m"),
            c.bottom_m,
            Lo::Ge(0.0),
            Hi::Le(OBJECT_HEIGHT_MAX_M),
        )?;
        num(
            &k("top_m"),
            c.top_m,
            Lo::Gt(bottom),
            Hi::Le(OBJECT_HEIGHT_MAX_M),
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn range_messages_name_the_range() {
        let e = num("duration_s", -5.0, Lo::Gt(0.0), Hi::Le(86400.0)).unwrap_err();
        assert_eq!(
            e.message,
            "duration_s = -5 is out of range: allowed 0 < duration_s <= 86400"
        );
        let e = num("a.b", f64::NAN, Lo::Ge(0.0), Hi::Any).unwrap_err();
        assert!(
            e.message.contains("not a finite number: allowed 0 <= b"),
            "{}",
            e.message
        );
    }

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
    fn box_goal_walls_block_placement_inside_the_wall_but_not_in_the_mouth() {
        let f = FieldMap::four_legged_2007();
        let spec = RobotSpec::aibo_ers7();
        let in_mouth = Pose2::new(2.5, 0.0, 0.0);
        assert!(placement(&f, &spec, "start", "start", &in_mouth).is_ok());
        let on_wall = Pose2::new(2.8, 0.4, 0.0);
        let e = placement(&f, &spec, "start", "start", &on_wall).unwrap_err();
        assert!(
            e.message.contains("left post and side wall"),
            "{}",
            e.message
        );
    }
}
