//! Field presets as data, and the landmark map derived from them.
//!
//! Numbers come from `docs/field-specs.md` (millimetres there, metres here). Values marked
//! *unverified* in that document are flagged on the preset functions below; nothing in
//! fieldsim depends on them being exact.

use crate::material::Material;
use glam::DVec2;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Errors from field lookup and validation.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum FieldError {
    /// No preset of that name.
    #[error("unknown field preset `{0}`; known: four-legged-2007, spl-2008, spl-2020")]
    UnknownPreset(String),
    /// A dimension is impossible.
    #[error("field `{field}`: `{key}` = {value} is invalid: {allowed}")]
    Invalid {
        /// Preset name.
        field: String,
        /// Offending key.
        key: &'static str,
        /// Offending value.
        value: f64,
        /// What is allowed.
        allowed: String,
    },
}

/// How a goal is built.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GoalKind {
    /// Four-legged box goal: back and side walls in the goal colour.
    Box,
    /// Two cylindrical posts and a crossbar (SPL).
    Posts,
}

/// Goal geometry shared by both goals of a field.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Goal {
    /// Box goal or posts.
    pub kind: GoalKind,
    /// y of the post centres (or of the box's side walls), metres; posts at ±this.
    pub post_centre_y_m: f64,
    /// Post (or wall) diameter / thickness, metres.
    pub post_diameter_m: f64,
    /// Height of the crossbar's top, metres.
    pub height_m: f64,
    /// Depth behind the goal line, metres.
    pub depth_m: f64,
}

/// A colour-banded beacon.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Beacon {
    /// Position x, metres.
    pub x_m: f64,
    /// Position y, metres.
    pub y_m: f64,
    /// Cylinder diameter, metres.
    pub diameter_m: f64,
    /// Bands from the ground up: material and height, metres.
    pub bands: Vec<(Material, f64)>,
}

impl Beacon {
    /// Total height, metres.
    pub fn height_m(&self) -> f64 {
        self.bands.iter().map(|b| b.1).sum()
    }
}

/// The field map: what a team would know of the field before the match (dimensions, lines,
/// goals, beacons, materials, the landmark map). World and robot both know it; what only
/// the world knows (clutter beyond the carpet, other robots) is not in it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FieldMap {
    /// Preset name.
    pub name: String,
    /// Carpet length along x, metres.
    pub carpet_length_m: f64,
    /// Carpet width along y, metres.
    pub carpet_width_m: f64,
    /// Field length between the outer edges of the goal lines, metres.
    pub field_length_m: f64,
    /// Field width between the outer edges of the side lines, metres.
    pub field_width_m: f64,
    /// Width of every painted line, metres.
    pub line_width_m: f64,
    /// Centre circle outer diameter, metres.
    pub centre_circle_diameter_m: f64,
    /// Penalty area depth from the goal line, metres.
    pub penalty_area_depth_m: f64,
    /// Penalty area width, metres.
    pub penalty_area_width_m: f64,
    /// Goal area depth (SPL 2020 only), metres; 0 for none.
    pub goal_area_depth_m: f64,
    /// Goal area width, metres; 0 for none.
    pub goal_area_width_m: f64,
    /// Penalty mark distance from the goal line, metres; 0 for none.
    pub penalty_mark_distance_m: f64,
    /// Goal geometry.
    pub goal: Goal,
    /// Colour of the own goal (x < 0).
    pub own_goal_material: Material,
    /// Colour of the opponent goal (x > 0).
    pub opp_goal_material: Material,
    /// Beacons (four-legged field only).
    pub beacons: Vec<Beacon>,
    /// Ball diameter, metres.
    pub ball_diameter_m: f64,
    /// Ball's main colour.
    pub ball_material: Material,
    /// Floor colour beyond the carpet.
    pub border_material: Material,
    /// Distance from the carpet edge to the surrounding walls, metres.
    pub wall_distance_m: f64,
    /// Height of the surrounding walls, metres.
    pub wall_height_m: f64,
}

/// Which end of the field.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum End {
    /// x < 0.
    Own,
    /// x > 0.
    Opp,
}

/// Which side, by the sign of y: `Left` is +y (left of a robot at the centre facing +x).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Side {
    /// +y.
    Left,
    /// −y.
    Right,
}

/// Stable landmark identifier: index into [`FieldMap::landmarks`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct LandmarkId(pub u16);

/// What a landmark is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LandmarkKind {
    /// A whole goal, positioned at the centre of its goal line.
    Goal {
        /// Which end.
        end: End,
    },
    /// One goal post.
    Post {
        /// Which end.
        end: End,
        /// Which post.
        side: Side,
    },
    /// A beacon.
    Beacon {
        /// Which side.
        side: Side,
    },
}

/// A landmark of the map: what localizers match percepts against.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Landmark {
    /// Identifier (index in the map).
    pub id: LandmarkId,
    /// Stable name, e.g. `goal-own`, `post-opp-left`, `beacon-right`.
    pub name: String,
    /// Kind.
    pub kind: LandmarkKind,
    /// Position on the field (ground point), metres.
    pub position: DVec2,
    /// Main colour: how a colour-based detector knows it.
    pub material: Material,
    /// Height, metres.
    pub height_m: f64,
}

/// A straight painted line, by its centre line.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LineSegment {
    /// Start of the centre line.
    pub from: DVec2,
    /// End of the centre line.
    pub to: DVec2,
}

impl FieldMap {
    /// Looks a preset up by name.
    pub fn preset(name: &str) -> Result<FieldMap, FieldError> {
        match name {
            "four-legged-2007" => Ok(Self::four_legged_2007()),
            "spl-2008" => Ok(Self::spl_2008()),
            "spl-2020" => Ok(Self::spl_2020()),
            other => Err(FieldError::UnknownPreset(other.to_string())),
        }
    }

    /// Names of the presets.
    pub const PRESETS: [&'static str; 3] = ["four-legged-2007", "spl-2008", "spl-2020"];

    /// The 2007 four-legged field (AIBO): 6 × 4 m carpet, box goals, two beacons.
    ///
    /// *Unverified*: beacon band layout (white base 200 mm, then two 100 mm colour bands;
    /// left beacon yellow over sky-blue, right beacon sky-blue over yellow) and the ball
    /// diameter (85 mm).
    pub fn four_legged_2007() -> FieldMap {
        let beacon = |y: f64, lower: Material, upper: Material| Beacon {
            x_m: 0.0,
            y_m: y,
            diameter_m: 0.10,
            bands: vec![(Material::White, 0.20), (lower, 0.10), (upper, 0.10)],
        };
        FieldMap {
            name: "four-legged-2007".into(),
            carpet_length_m: 6.0,
            carpet_width_m: 4.0,
            field_length_m: 5.4,
            field_width_m: 3.6,
            line_width_m: 0.025,
            centre_circle_diameter_m: 0.36,
            penalty_area_depth_m: 0.65,
            penalty_area_width_m: 1.3,
            goal_area_depth_m: 0.0,
            goal_area_width_m: 0.0,
            penalty_mark_distance_m: 0.0,
            goal: Goal {
                kind: GoalKind::Box,
                post_centre_y_m: 0.4,
                post_diameter_m: 0.03,
                height_m: 0.30,
                depth_m: 0.30,
            },
            own_goal_material: Material::Yellow,
            opp_goal_material: Material::SkyBlue,
            beacons: vec![
                beacon(1.95, Material::SkyBlue, Material::Yellow),
                beacon(-1.95, Material::Yellow, Material::SkyBlue),
            ],
            ball_diameter_m: 0.085,
            ball_material: Material::Orange,
            border_material: Material::Border,
            wall_distance_m: 1.0,
            wall_height_m: 1.0,
        }
    }

    /// The 2008 Standard Platform League field (NAO; also 2009): 7.4 × 5.4 m carpet,
    /// yellow and sky-blue goals with posts and crossbar.
    pub fn spl_2008() -> FieldMap {
        FieldMap {
            name: "spl-2008".into(),
            carpet_length_m: 7.4,
            carpet_width_m: 5.4,
            field_length_m: 6.0,
            field_width_m: 4.0,
            line_width_m: 0.05,
            centre_circle_diameter_m: 1.2,
            penalty_area_depth_m: 0.6,
            penalty_area_width_m: 3.0,
            goal_area_depth_m: 0.0,
            goal_area_width_m: 0.0,
            penalty_mark_distance_m: 0.0,
            goal: Goal {
                kind: GoalKind::Posts,
                post_centre_y_m: 0.70,
                post_diameter_m: 0.10,
                height_m: 0.80,
                depth_m: 0.50,
            },
            own_goal_material: Material::Yellow,
            opp_goal_material: Material::SkyBlue,
            beacons: vec![],
            ball_diameter_m: 0.065,
            ball_material: Material::Orange,
            border_material: Material::Border,
            wall_distance_m: 1.5,
            wall_height_m: 1.0,
        }
    }

    /// Today's SPL field: 10.4 × 7.4 m carpet, white goals on a symmetric field.
    pub fn spl_2020() -> FieldMap {
        FieldMap {
            name: "spl-2020".into(),
            carpet_length_m: 10.4,
            carpet_width_m: 7.4,
            field_length_m: 9.0,
            field_width_m: 6.0,
            line_width_m: 0.05,
            centre_circle_diameter_m: 1.5,
            penalty_area_depth_m: 1.65,
            penalty_area_width_m: 4.0,
            goal_area_depth_m: 0.6,
            goal_area_width_m: 2.2,
            penalty_mark_distance_m: 1.3,
            goal: Goal {
                kind: GoalKind::Posts,
                post_centre_y_m: 0.80,
                post_diameter_m: 0.10,
                height_m: 0.80,
                depth_m: 0.50,
            },
            own_goal_material: Material::White,
            opp_goal_material: Material::White,
            beacons: vec![],
            ball_diameter_m: 0.10,
            ball_material: Material::White,
            border_material: Material::Border,
            wall_distance_m: 1.5,
            wall_height_m: 1.0,
        }
    }

    /// Checks that every dimension is finite, positive where it must be, and consistent.
    pub fn validate(&self) -> Result<(), FieldError> {
        let bad = |key: &'static str, value: f64, allowed: &str| {
            Err(FieldError::Invalid {
                field: self.name.clone(),
                key,
                value,
                allowed: allowed.to_string(),
            })
        };
        let positive: [(&'static str, f64); 8] = [
            ("carpet_length_m", self.carpet_length_m),
            ("carpet_width_m", self.carpet_width_m),
            ("field_length_m", self.field_length_m),
            ("field_width_m", self.field_width_m),
            ("line_width_m", self.line_width_m),
            ("ball_diameter_m", self.ball_diameter_m),
            ("goal.height_m", self.goal.height_m),
            ("goal.post_diameter_m", self.goal.post_diameter_m),
        ];
        for (k, v) in positive {
            if !(v.is_finite() && v > 0.0 && v < 100.0) {
                return bad(k, v, "a finite length in (0, 100) m");
            }
        }
        if self.field_length_m > self.carpet_length_m {
            return bad(
                "field_length_m",
                self.field_length_m,
                "at most carpet_length_m",
            );
        }
        if self.field_width_m > self.carpet_width_m {
            return bad(
                "field_width_m",
                self.field_width_m,
                "at most carpet_width_m",
            );
        }
        let nonneg: [(&'static str, f64); 9] = [
            ("centre_circle_diameter_m", self.centre_circle_diameter_m),
            ("penalty_area_depth_m", self.penalty_area_depth_m),
            ("penalty_area_width_m", self.penalty_area_width_m),
            ("goal_area_depth_m", self.goal_area_depth_m),
            ("goal_area_width_m", self.goal_area_width_m),
            ("penalty_mark_distance_m", self.penalty_mark_distance_m),
            ("goal.depth_m", self.goal.depth_m),
            ("wall_distance_m", self.wall_distance_m),
            ("wall_height_m", self.wall_height_m),
        ];
        for (k, v) in nonneg {
            if !(v.is_finite() && (0.0..100.0).contains(&v)) {
                return bad(k, v, "a finite length in [0, 100) m");
            }
        }
        if !(self.goal.post_centre_y_m.is_finite()
            && self.goal.post_centre_y_m > self.goal.post_diameter_m
            && self.goal.post_centre_y_m < self.field_width_m / 2.0)
        {
            return bad(
                "goal.post_centre_y_m",
                self.goal.post_centre_y_m,
                "between the post diameter and half the field width",
            );
        }
        Ok(())
    }

    /// x of the own goal line's centre (negative).
    pub fn own_goal_line_x(&self) -> f64 {
        -(self.field_length_m - self.line_width_m) / 2.0
    }

    /// Half the carpet's extent: `(length/2, width/2)`.
    pub fn carpet_half_extent(&self) -> DVec2 {
        DVec2::new(self.carpet_length_m / 2.0, self.carpet_width_m / 2.0)
    }

    /// True when a point lies on the carpet.
    pub fn on_carpet(&self, p: DVec2) -> bool {
        let h = self.carpet_half_extent();
        p.x.abs() <= h.x && p.y.abs() <= h.y
    }

    /// The landmark map, in a fixed order: goals (own, opp), posts (own left/right, opp
    /// left/right), beacons (in preset order).
    pub fn landmarks(&self) -> Vec<Landmark> {
        let mut out = Vec::new();
        let gx = -self.own_goal_line_x();
        let mut push = |name: String, kind, position, material, height_m| {
            let id = LandmarkId(out.len() as u16);
            out.push(Landmark {
                id,
                name,
                kind,
                position,
                material,
                height_m,
            });
        };
        for (end, x, m) in [
            (End::Own, -gx, self.own_goal_material),
            (End::Opp, gx, self.opp_goal_material),
        ] {
            let tag = if end == End::Own { "own" } else { "opp" };
            push(
                format!("goal-{tag}"),
                LandmarkKind::Goal { end },
                DVec2::new(x, 0.0),
                m,
                self.goal.height_m,
            );
        }
        for (end, x, m) in [
            (End::Own, -gx, self.own_goal_material),
            (End::Opp, gx, self.opp_goal_material),
        ] {
            let tag = if end == End::Own { "own" } else { "opp" };
            for (side, y) in [
                (Side::Left, self.goal.post_centre_y_m),
                (Side::Right, -self.goal.post_centre_y_m),
            ] {
                let s = if side == Side::Left { "left" } else { "right" };
                push(
                    format!("post-{tag}-{s}"),
                    LandmarkKind::Post { end, side },
                    DVec2::new(x, y),
                    m,
                    self.goal.height_m,
                );
            }
        }
        for b in &self.beacons {
            let side = if b.y_m >= 0.0 {
                Side::Left
            } else {
                Side::Right
            };
            let s = if side == Side::Left { "left" } else { "right" };
            let top = b.bands.last().map(|x| x.0).unwrap_or(Material::White);
            push(
                format!("beacon-{s}"),
                LandmarkKind::Beacon { side },
                DVec2::new(b.x_m, b.y_m),
                top,
                b.height_m(),
            );
        }
        out
    }

    /// The straight lines, by centre line: boundary, halfway line, penalty and goal areas.
    pub fn lines(&self) -> Vec<LineSegment> {
        let w = self.line_width_m;
        let hx = (self.field_length_m - w) / 2.0;
        let hy = (self.field_width_m - w) / 2.0;
        let seg = |a: (f64, f64), b: (f64, f64)| LineSegment {
            from: DVec2::new(a.0, a.1),
            to: DVec2::new(b.0, b.1),
        };
        let mut out = vec![
            seg((-hx, hy), (hx, hy)),
            seg((-hx, -hy), (hx, -hy)),
            seg((-hx, -hy), (-hx, hy)),
            seg((hx, -hy), (hx, hy)),
            seg((0.0, -hy), (0.0, hy)),
        ];
        let mut area = |depth: f64, width: f64| {
            if depth <= 0.0 || width <= 0.0 {
                return;
            }
            let iy = (width - w) / 2.0;
            for s in [-1.0, 1.0] {
                let gx = s * hx;
                let ix = s * (hx - depth + w);
                out.push(seg((gx, iy), (ix, iy)));
                out.push(seg((gx, -iy), (ix, -iy)));
                out.push(seg((ix, -iy), (ix, iy)));
            }
        };
        area(self.penalty_area_depth_m, self.penalty_area_width_m);
        area(self.goal_area_depth_m, self.goal_area_width_m);
        out
    }

    /// Centre circle as `(centre, radius of the centre line)`.
    pub fn centre_circle(&self) -> (DVec2, f64) {
        (
            DVec2::ZERO,
            (self.centre_circle_diameter_m - self.line_width_m) / 2.0,
        )
    }

    /// Penalty marks (centre points), if the field has them.
    pub fn penalty_marks(&self) -> Vec<DVec2> {
        if self.penalty_mark_distance_m <= 0.0 {
            return vec![];
        }
        let x = self.field_length_m / 2.0 - self.penalty_mark_distance_m;
        vec![DVec2::new(-x, 0.0), DVec2::new(x, 0.0)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_validate_and_have_their_landmarks() {
        for name in FieldMap::PRESETS {
            let f = FieldMap::preset(name).unwrap();
            f.validate().unwrap();
            let lm = f.landmarks();
            let beacons = lm
                .iter()
                .filter(|l| matches!(l.kind, LandmarkKind::Beacon { .. }))
                .count();
            assert_eq!(beacons, if name == "four-legged-2007" { 2 } else { 0 });
            assert_eq!(lm.len(), 6 + beacons);
            for (i, l) in lm.iter().enumerate() {
                assert_eq!(l.id.0 as usize, i);
            }
        }
    }

    #[test]
    fn spl_2008_posts_at_plus_minus_700() {
        let f = FieldMap::spl_2008();
        let post = f
            .landmarks()
            .into_iter()
            .find(|l| l.name == "post-opp-left")
            .unwrap();
        assert!((post.position.y - 0.7).abs() < 1e-12);
        assert!((post.position.x - 2.975).abs() < 1e-12);
    }

    #[test]
    fn unknown_preset_lists_known() {
        let e = FieldMap::preset("spl-2030").unwrap_err().to_string();
        assert!(e.contains("spl-2020"));
    }
}
