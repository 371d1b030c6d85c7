//! Value checks that say what is allowed: numeric ranges, poses on the carpet, robot
//! footprints clear of goal posts, goal walls and beacons, and the field objects a file
//! may override (`[field_overrides]` beacons and clutter, checked like every preset's).

use super::doc::Issue;
use field::{FieldMap, Footprint, Pose2, RobotSpec};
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

/// A number for messages: rounded to 6 decimals, without trailing zeros; very large and
/// very small ones in scientific notation (`1e308`, `1e-300`).
pub(crate) fn fmt_num(x: f64) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    if x.abs() >= 1e12 || (x != 0.0 && x.abs() < 1e-6) {
        // scientific: 1e308 as `1e308`, not 309 digits (nor `inf` from the rounding below),
        // 1e-300 as `1e-300`, not `0`
        return format!("{x:e}");
    }
    let r = (x * 1e6).round() / 1e6;
    if r == 0.0 {
        "0".to_string()
    } else {
        format!("{r}")
    }
}

/// A value as written, for messages: `Display` (all its digits) unless it is very large or
/// very small, then scientific (`1e308`, not 309 digits).
pub(crate) fn show(x: f64) -> String {
    if x.is_finite() && (x.abs() >= 1e12 || (x != 0.0 && x.abs() < 1e-6)) {
        format!("{x:e}")
    } else {
        format!("{x}")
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
            format!("{name} = {} is out of range: allowed {range}", show(v)),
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

pub(crate) use sim::placement::{Shape, footprint, overlap};

/// The field's fixed obstacles with names for messages ([`sim::placement::obstacles`]).
pub(crate) fn obstacles(field: &FieldMap) -> Vec<(String, Shape)> {
    sim::placement::obstacles(field, fmt_num)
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
                    fmt_num(spec.footprint.bounding_radius_m() + obstacle.thinnest_m())
                ),
            ));
        }
    }
    inside_carpet(field, spec, key, what, pose)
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
    let r = sim::placement::reach(spec, pose);
    let eps = sim::placement::EDGE_SLACK_M;
    let (ax, ay) = (h.x - r.x, h.y - r.y);
    if sim::placement::inside_carpet(field, spec, pose) {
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
