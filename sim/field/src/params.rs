//! A bag of named parameters for a component (a localizer, a detector), filled from the
//! scenario file and the command line, read by the component through *declarations*: each
//! read names the key, its default, its allowed range, its unit and a line on its meaning
//! ([`Real`], [`Int`], [`Flag`], [`Choice`]). The bag records every declaration it was read
//! with, so one declaration serves the check, the default and the documentation
//! (`fieldsim params NAME` prints [`Params::declarations`] of a freshly built component).
//! Keys that no component reads are an error, so a misspelt parameter never silently falls
//! back to its default; keys that were renamed ([`RENAMED`]) are refused with their new
//! name.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::Mutex;
use thiserror::Error;
/// One parameter value as written in a file or on the command line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ParamValue {
    /// A boolean.
    Bool(bool),
    /// An integer.
    Int(i64),
    /// A real number.
    Float(f64),
    /// A string.
    Str(String),
}

impl ParamValue {
    /// Parses a command-line value: `true`/`false`, an integer, a real, else a string.
    pub fn parse(s: &str) -> ParamValue {
        if s == "true" {
            ParamValue::Bool(true)
        } else if s == "false" {
            ParamValue::Bool(false)
        } else if let Ok(i) = s.parse::<i64>() {
            ParamValue::Int(i)
        } else if let Ok(f) = s.parse::<f64>() {
            ParamValue::Float(f)
        } else {
            ParamValue::Str(s.to_string())
        }
    }
}

impl std::fmt::Display for ParamValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ParamValue::Bool(b) => write!(f, "{b}"),
            ParamValue::Int(i) => write!(f, "{i}"),
            ParamValue::Float(x) => write!(f, "{x}"),
            ParamValue::Str(s) => write!(f, "{s:?}"),
        }
    }
}

/// Why a parameter was refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ParamError {
    /// The value has the wrong type.
    #[error("parameter `{key}` = {value}: expected {expected}")]
    WrongType {
        /// Parameter name.
        key: String,
        /// What was given.
        value: String,
        /// What type was expected.
        expected: &'static str,
    },
    /// The value is outside its allowed range.
    #[error("parameter `{key}` = {value} is out of range: allowed {min} ..= {max}")]
    OutOfRange {
        /// Parameter name.
        key: String,
        /// What was given.
        value: String,
        /// Smallest allowed value.
        min: String,
        /// Largest allowed value.
        max: String,
    },
    /// The value is not one of the allowed names.
    #[error("parameter `{key}` = {value}: expected one of {allowed}")]
    NotOneOf {
        /// Parameter name.
        key: String,
        /// What was given.
        value: String,
        /// The allowed names, comma-separated.
        allowed: String,
    },
    /// No component reads this key.
    #[error("unknown parameter `{key}` for {component}; known: {known}")]
    Unknown {
        /// Parameter name.
        key: String,
        /// The component that was configured.
        component: String,
        /// The keys this component reads.
        known: String,
    },
    /// The key was renamed (see [`RENAMED`]).
    #[error("parameter `{key}` of {component} was renamed to {new}{note}")]
    Renamed {
        /// The old name, as given.
        key: String,
        /// The component that was configured.
        component: String,
        /// The new name(s), backticked (`` `a` `` or `` `a` and `b` ``).
        new: String,
        /// What else changed (a unit), with its leading separator, or empty.
        note: &'static str,
    },
}

impl ParamError {
    /// The parameter the refusal is about.
    pub fn key(&self) -> &str {
        match self {
            ParamError::WrongType { key, .. }
            | ParamError::OutOfRange { key, .. }
            | ParamError::NotOneOf { key, .. }
            | ParamError::Unknown { key, .. }
            | ParamError::Renamed { key, .. } => key,
        }
    }
}

/// A real parameter's declaration: key, default, inclusive range, unit and meaning.
///
/// `unit` is written as in the docs (`m`, `deg`, `m/m`, `deg/m`, `ms`, …; empty for a
/// dimensionless share or factor). Angles are declared in degrees; [`Params::angle`]
/// returns them in radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Real {
    /// The key.
    pub key: &'static str,
    /// Value when the key is unset (in the declared unit).
    pub default: f64,
    /// Smallest allowed value (excluded when `min_exclusive`).
    pub min: f64,
    /// Whether `min` itself is refused (`min < x`: a length that must be positive).
    pub min_exclusive: bool,
    /// Largest allowed value.
    pub max: f64,
    /// The key whose value is the lower bound, when the bound is another parameter.
    pub min_key: Option<&'static str>,
    /// Unit, as in the docs.
    pub unit: &'static str,
    /// One line on what the parameter does.
    pub doc: &'static str,
    /// The default in radians exactly, for an angle whose default is defined in radians
    /// (its value in degrees need not convert back to the same radians).
    pub default_rad: Option<f64>,
}

impl Real {
    /// A declaration with an inclusive range.
    pub const fn new(
        key: &'static str,
        default: f64,
        range: std::ops::RangeInclusive<f64>,
        unit: &'static str,
        doc: &'static str,
    ) -> Real {
        Real {
            key,
            default,
            min: *range.start(),
            min_exclusive: false,
            max: *range.end(),
            min_key: None,
            unit,
            doc,
            default_rad: None,
        }
    }

    /// The same declaration with `min` itself refused (`min < x <= max`).
    pub const fn above_min(self) -> Real {
        Real {
            min_exclusive: true,
            ..self
        }
    }

    /// Whether the unit is an angle (`deg`, `deg/m`, `deg/s`; not the ratio `deg/deg`):
    /// declared in degrees, held in radians.
    pub fn is_angle(&self) -> bool {
        self.unit.starts_with("deg") && self.unit != "deg/deg"
    }

    /// Whether `v` (in the declared unit) is allowed.
    pub fn allows(&self, v: f64) -> bool {
        let above = if self.min_exclusive {
            v > self.min
        } else {
            v >= self.min
        };
        v.is_finite() && above && v <= self.max
    }

    /// The same declaration with another default (one that depends on the context, such
    /// as the field's size).
    pub const fn with_default(self, default: f64) -> Real {
        Real { default, ..self }
    }

    /// The same declaration for an angle whose default is `rad` radians exactly: shown as
    /// `rad` in degrees, returned as `rad` by [`Params::angle`] when the key is unset.
    pub const fn with_default_rad(self, rad: f64) -> Real {
        Real {
            default: rad.to_degrees(),
            default_rad: Some(rad),
            ..self
        }
    }

    /// The same declaration with the lower bound given by parameter `key`'s `value`.
    pub const fn at_least(self, key: &'static str, value: f64) -> Real {
        Real {
            min: value,
            min_key: Some(key),
            ..self
        }
    }
}

/// An integer parameter's declaration (see [`Real`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Int {
    /// The key.
    pub key: &'static str,
    /// Value when the key is unset.
    pub default: i64,
    /// Smallest allowed value.
    pub min: i64,
    /// Largest allowed value.
    pub max: i64,
    /// The key whose value is the lower bound, when the bound is another parameter.
    pub min_key: Option<&'static str>,
    /// Unit, as in the docs (`px`, `frames`, empty for a count).
    pub unit: &'static str,
    /// One line on what the parameter does.
    pub doc: &'static str,
}

impl Int {
    /// A declaration with an inclusive range.
    pub const fn new(
        key: &'static str,
        default: i64,
        range: std::ops::RangeInclusive<i64>,
        unit: &'static str,
        doc: &'static str,
    ) -> Int {
        Int {
            key,
            default,
            min: *range.start(),
            max: *range.end(),
            min_key: None,
            unit,
            doc,
        }
    }

    /// The same declaration with another default.
    pub const fn with_default(self, default: i64) -> Int {
        Int { default, ..self }
    }

    /// The same declaration with the lower bound given by parameter `key`'s `value`.
    pub const fn at_least(self, key: &'static str, value: i64) -> Int {
        Int {
            min: value,
            min_key: Some(key),
            ..self
        }
    }
}

/// A boolean parameter's declaration.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Flag {
    /// The key.
    pub key: &'static str,
    /// Value when the key is unset.
    pub default: bool,
    /// One line on what the parameter does.
    pub doc: &'static str,
}

impl Flag {
    /// A declaration.
    pub const fn new(key: &'static str, default: bool, doc: &'static str) -> Flag {
        Flag { key, default, doc }
    }
}

/// A parameter naming one of a fixed set of values; the first is the default.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Choice {
    /// The key.
    pub key: &'static str,
    /// The allowed names, the default first.
    pub allowed: &'static [&'static str],
    /// One line on what the parameter does.
    pub doc: &'static str,
}

impl Choice {
    /// A declaration.
    pub const fn new(
        key: &'static str,
        allowed: &'static [&'static str],
        doc: &'static str,
    ) -> Choice {
        Choice { key, allowed, doc }
    }
}

/// One declaration, as recorded by the bag that was read with it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Decl {
    /// A real.
    Real(Real),
    /// An integer.
    Int(Int),
    /// A boolean.
    Flag(Flag),
    /// One of a set of names.
    Choice(Choice),
}

impl Decl {
    /// The key.
    pub fn key(&self) -> &'static str {
        match self {
            Decl::Real(d) => d.key,
            Decl::Int(d) => d.key,
            Decl::Flag(d) => d.key,
            Decl::Choice(d) => d.key,
        }
    }

    /// The meaning.
    pub fn doc(&self) -> &'static str {
        match self {
            Decl::Real(d) => d.doc,
            Decl::Int(d) => d.doc,
            Decl::Flag(d) => d.doc,
            Decl::Choice(d) => d.doc,
        }
    }

    /// The unit (empty when dimensionless or not a number).
    pub fn unit(&self) -> &'static str {
        match self {
            Decl::Real(d) => d.unit,
            Decl::Int(d) => d.unit,
            Decl::Flag(_) | Decl::Choice(_) => "",
        }
    }

    /// The type in words (`real`, `integer`, `boolean`, `string`).
    pub fn type_name(&self) -> &'static str {
        match self {
            Decl::Real(_) => "real",
            Decl::Int(_) => "integer",
            Decl::Flag(_) => "boolean",
            Decl::Choice(_) => "string",
        }
    }

    /// The default as written in a file (`0.1`, `500`, `false`, `"static"`).
    pub fn default_text(&self) -> String {
        match self {
            Decl::Real(d) => num_text(d.default),
            Decl::Int(d) => d.default.to_string(),
            Decl::Flag(d) => d.default.to_string(),
            Decl::Choice(d) => format!("{:?}", d.allowed.first().copied().unwrap_or("")),
        }
    }

    /// The allowed values in words (`0 <= x <= 10`, `0 < x <= 100`,
    /// `min_particles <= x <= 1000000`, `true, false`, `static, auto`).
    pub fn allowed_text(&self) -> String {
        match self {
            Decl::Real(d) => format!(
                "{} {} x <= {}",
                d.min_key.map_or_else(|| num_text(d.min), str::to_string),
                if d.min_exclusive { "<" } else { "<=" },
                num_text(d.max)
            ),
            Decl::Int(d) => format!(
                "{} <= x <= {}",
                d.min_key.map_or_else(|| d.min.to_string(), str::to_string),
                d.max
            ),
            Decl::Flag(_) => "true, false".to_string(),
            Decl::Choice(d) => d.allowed.join(", "),
        }
    }
}

/// A real as the docs write it: at most 10 significant digits, in the shortest form that
/// says them, scientific beyond 1e6 or below 1e-4 (`1e-9`, `1000000`, `0.05`,
/// `2.864788976`).
pub fn num_text(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let r: f64 = format!("{x:.9e}").parse().unwrap_or(x);
    if (1e-4..=1e6).contains(&r.abs()) {
        format!("{r}")
    } else {
        format!("{r:e}")
    }
}

/// A key that was renamed: the old name, the new name(s) and what else changed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Renamed {
    /// The old key.
    pub old: &'static str,
    /// The key(s) that replace it (two when one key became one per axis).
    pub new: &'static [&'static str],
    /// What else changed, with its leading separator (`" (now in degrees per metre)"`),
    /// or empty.
    pub note: &'static str,
}

/// Every renamed parameter key, of components and of the scenario's `[odometry]` table.
/// A bag refuses an old key with its new name when the component reads the new one.
pub const RENAMED: &[Renamed] = &[
    // the world's `[odometry]` table
    Renamed {
        old: "k_x",
        new: &["sigma_x_per_m"],
        note: "",
    },
    Renamed {
        old: "k_y",
        new: &["sigma_y_per_m"],
        note: "",
    },
    Renamed {
        old: "k_theta",
        new: &["sigma_theta_per_deg"],
        note: "",
    },
    Renamed {
        old: "k_theta_deg_per_m",
        new: &["sigma_theta_deg_per_m"],
        note: "",
    },
    Renamed {
        old: "floor_x_m",
        new: &["sigma_x_floor_m"],
        note: "",
    },
    Renamed {
        old: "floor_y_m",
        new: &["sigma_y_floor_m"],
        note: "",
    },
    Renamed {
        old: "floor_theta_deg",
        new: &["sigma_theta_floor_deg"],
        note: "",
    },
    // `odometry` (dead reckoning)
    Renamed {
        old: "sigma_per_m",
        new: &["sigma_x_per_m", "sigma_y_per_m"],
        note: " (one key per axis now)",
    },
    Renamed {
        old: "sigma_theta_per_rad",
        new: &["sigma_theta_per_deg"],
        note: "",
    },
    // the Gaussian family (`ekf`, `ukf-mht`)
    Renamed {
        old: "odom_sigma_per_m",
        new: &["sigma_x_per_m", "sigma_y_per_m"],
        note: " (one key per axis now)",
    },
    Renamed {
        old: "odom_sigma_theta_per_rad",
        new: &["sigma_theta_per_deg"],
        note: "",
    },
    Renamed {
        old: "odom_sigma_theta_per_m",
        new: &["sigma_theta_deg_per_m"],
        note: " (now in degrees per metre: multiply by 57.2958)",
    },
    Renamed {
        old: "process_sigma_m",
        new: &["sigma_x_floor_m", "sigma_y_floor_m"],
        note: " (one key per axis now)",
    },
    Renamed {
        old: "process_sigma_theta_deg",
        new: &["sigma_theta_floor_deg"],
        note: "",
    },
    // `iqe-markov`: one weight per branch of eq. 5.3 (issue 14 item 1)
    Renamed {
        old: "blend",
        new: &["b_low", "b_high"],
        note: " (one weight per branch of eq. 5.3 now)",
    },
    // the sampling family (`markov`, the MCL variants)
    Renamed {
        old: "motion_sigma_rel",
        new: &["sigma_x_per_m", "sigma_y_per_m"],
        note: " (one key per axis now)",
    },
    Renamed {
        old: "motion_sigma_m",
        new: &["sigma_x_floor_m", "sigma_y_floor_m"],
        note: " (one key per axis now)",
    },
    Renamed {
        old: "motion_sigma_theta_rel",
        new: &["sigma_theta_per_deg"],
        note: "",
    },
    Renamed {
        old: "motion_sigma_theta_per_m",
        new: &["sigma_theta_deg_per_m"],
        note: " (now in degrees per metre: multiply by 57.2958)",
    },
    Renamed {
        old: "motion_sigma_theta_deg",
        new: &["sigma_theta_floor_deg"],
        note: "",
    },
    // the initial spread around the announced start pose
    Renamed {
        old: "init_sigma_xy_m",
        new: &["start_sigma_xy_m"],
        note: "",
    },
    Renamed {
        old: "init_sigma_theta_deg",
        new: &["start_sigma_theta_deg"],
        note: "",
    },
    Renamed {
        old: "start_sigma_m",
        new: &["start_sigma_xy_m"],
        note: "",
    },
    Renamed {
        old: "start_sigma_deg",
        new: &["start_sigma_theta_deg"],
        note: "",
    },
    // angles in degrees, as everywhere in files
    Renamed {
        old: "reset_angle_rad",
        new: &["reset_angle_deg"],
        note: " (now in degrees)",
    },
    Renamed {
        old: "alpha_margin_rad",
        new: &["alpha_margin_deg"],
        note: " (now in degrees)",
    },
    Renamed {
        old: "beta_margin_rad",
        new: &["beta_margin_deg"],
        note: " (now in degrees)",
    },
];

/// The rename of `old`, if it was renamed.
pub fn renamed(old: &str) -> Option<&'static Renamed> {
    RENAMED.iter().find(|r| r.old == old)
}

/// `` `a` `` or `` `a` and `b` ``.
pub fn new_names(r: &Renamed) -> String {
    r.new
        .iter()
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(" and ")
}

/// Named parameters with use tracking (see the module docs). `Sync`, so scenarios that
/// hold parameters can be shared by the worker threads of a batch.
#[derive(Debug, Default, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Params {
    values: BTreeMap<String, ParamValue>,
    #[serde(skip)]
    read: Mutex<Vec<Decl>>,
}

impl Clone for Params {
    /// A copy of the values; the copy has read nothing yet.
    fn clone(&self) -> Self {
        Params {
            values: self.values.clone(),
            read: Mutex::default(),
        }
    }
}

impl PartialEq for Params {
    /// Equal values (what was read does not matter).
    fn eq(&self, other: &Self) -> bool {
        self.values == other.values
    }
}

impl Params {
    /// An empty bag.
    pub fn new() -> Self {
        Self::default()
    }

    /// Sets a value (later sets win: the command line overrides the file).
    pub fn set(&mut self, key: impl Into<String>, value: ParamValue) {
        self.values.insert(key.into(), value);
    }

    /// Merges `other` over `self`.
    pub fn merged(&self, other: &Params) -> Params {
        let mut out = self.clone();
        for (k, v) in &other.values {
            out.set(k.clone(), v.clone());
        }
        out
    }

    /// The raw entries, in key order.
    pub fn iter(&self) -> impl Iterator<Item = (&String, &ParamValue)> {
        self.values.iter()
    }

    /// True when no value is set.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// Reads a real parameter (in its declared unit).
    pub fn real(&self, d: Real) -> Result<f64, ParamError> {
        self.record(Decl::Real(d));
        let v = match self.values.get(d.key) {
            None => return Ok(d.default),
            Some(ParamValue::Float(f)) => *f,
            Some(ParamValue::Int(i)) => *i as f64,
            Some(other) => {
                return Err(ParamError::WrongType {
                    key: d.key.into(),
                    value: other.to_string(),
                    expected: "a number",
                });
            }
        };
        if !d.allows(v) {
            return Err(ParamError::OutOfRange {
                key: d.key.into(),
                value: v.to_string(),
                min: match (d.min_key, d.min_exclusive) {
                    (Some(k), _) => format!("{k} ({})", d.min),
                    (None, true) => format!("above {}", d.min),
                    (None, false) => d.min.to_string(),
                },
                max: d.max.to_string(),
            });
        }
        Ok(v)
    }

    /// Reads an angle declared in degrees (`deg`, `deg/m`, ...) and returns it in radians;
    /// unset, the default converted (or exactly [`Real::default_rad`] when declared so).
    pub fn angle(&self, d: Real) -> Result<f64, ParamError> {
        let unset = !self.values.contains_key(d.key);
        let v = self.real(d)?;
        Ok(match (unset, d.default_rad) {
            (true, Some(rad)) => rad,
            _ => v.to_radians(),
        })
    }

    /// Reads an integer parameter.
    pub fn int(&self, d: Int) -> Result<i64, ParamError> {
        self.record(Decl::Int(d));
        let v = match self.values.get(d.key) {
            None => return Ok(d.default),
            Some(ParamValue::Int(i)) => *i,
            Some(other) => {
                return Err(ParamError::WrongType {
                    key: d.key.into(),
                    value: other.to_string(),
                    expected: "an integer",
                });
            }
        };
        if v < d.min || v > d.max {
            return Err(ParamError::OutOfRange {
                key: d.key.into(),
                value: v.to_string(),
                min: match d.min_key {
                    Some(k) => format!("{k} ({})", d.min),
                    None => d.min.to_string(),
                },
                max: d.max.to_string(),
            });
        }
        Ok(v)
    }

    /// Reads a boolean parameter.
    pub fn flag(&self, d: Flag) -> Result<bool, ParamError> {
        self.record(Decl::Flag(d));
        match self.values.get(d.key) {
            None => Ok(d.default),
            Some(ParamValue::Bool(b)) => Ok(*b),
            Some(other) => Err(ParamError::WrongType {
                key: d.key.into(),
                value: other.to_string(),
                expected: "true or false",
            }),
        }
    }

    /// Reads a parameter that names one of the declared values (the first is the default
    /// when unset); returns the allowed name.
    pub fn choice(&self, d: Choice) -> Result<&'static str, ParamError> {
        self.record(Decl::Choice(d));
        let refuse = |value: String| ParamError::NotOneOf {
            key: d.key.into(),
            value,
            allowed: d.allowed.join(", "),
        };
        match self.values.get(d.key) {
            None => d
                .allowed
                .first()
                .copied()
                .ok_or_else(|| refuse("(unset)".into())),
            Some(ParamValue::Str(s)) => d
                .allowed
                .iter()
                .copied()
                .find(|a| a == s)
                .ok_or_else(|| refuse(format!("{s:?}"))),
            Some(other) => Err(refuse(other.to_string())),
        }
    }

    fn record(&self, d: Decl) {
        self.read.lock().unwrap_or_else(|e| e.into_inner()).push(d);
    }

    /// Every declaration this bag was read with, in first-read order, one per key (the
    /// first; see [`conflicting_declarations`](Self::conflicting_declarations)).
    pub fn declarations(&self) -> Vec<Decl> {
        let read = self.read.lock().unwrap_or_else(|e| e.into_inner());
        let mut out: Vec<Decl> = Vec::with_capacity(read.len());
        for d in read.iter() {
            if !out.iter().any(|o| o.key() == d.key()) {
                out.push(*d);
            }
        }
        out
    }

    /// Keys read twice with different declarations (two parts of one component that
    /// disagree on a key's default, range or meaning): a bug, which tests look for.
    pub fn conflicting_declarations(&self) -> Vec<(Decl, Decl)> {
        let read = self.read.lock().unwrap_or_else(|e| e.into_inner());
        let mut out = Vec::new();
        for (i, a) in read.iter().enumerate() {
            if let Some(b) = read[..i].iter().find(|b| b.key() == a.key())
                && b != a
                && !out.iter().any(|(x, _): &(Decl, Decl)| x.key() == a.key())
            {
                out.push((*b, *a));
            }
        }
        out
    }

    /// Fails on any key that was set but never read (a renamed key with its new name);
    /// call after constructing the component.
    pub fn finish(&self, component: &str) -> Result<(), ParamError> {
        self.finish_with(component, RENAMED)
    }

    fn finish_with(&self, component: &str, renames: &[Renamed]) -> Result<(), ParamError> {
        let read = self.read.lock().unwrap_or_else(|e| e.into_inner());
        let is_read = |k: &str| read.iter().any(|d| d.key() == k);
        if let Some(k) = self.values.keys().find(|k| !is_read(k)) {
            if let Some(r) = renames.iter().find(|r| r.old == k)
                && r.new.iter().any(|n| is_read(n))
            {
                return Err(ParamError::Renamed {
                    key: k.clone(),
                    component: component.to_string(),
                    new: new_names(r),
                    note: r.note,
                });
            }
            let mut known: Vec<&str> = read.iter().map(|d| d.key()).collect();
            known.sort_unstable();
            known.dedup();
            return Err(ParamError::Unknown {
                key: k.clone(),
                component: component.to_string(),
                known: if known.is_empty() {
                    "none".to_string()
                } else {
                    known.join(", ")
                },
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SIGMA: Real = Real::new("sigma_m", 0.1, 0.0..=1.0, "m", "a spread");

    #[test]
    fn unread_key_is_an_error_naming_the_known_ones() {
        let mut p = Params::new();
        p.set("sigma_m", ParamValue::Float(0.2));
        p.set("sigmaa", ParamValue::Float(0.2));
        assert_eq!(p.real(SIGMA).unwrap(), 0.2);
        let e = p.finish("mcl").unwrap_err().to_string();
        assert!(e.contains("sigmaa") && e.contains("sigma_m"), "{e}");
    }

    #[test]
    fn out_of_range_names_the_range() {
        let mut p = Params::new();
        p.set("n", ParamValue::Int(0));
        let e = p
            .int(Int::new("n", 10, 1..=100, "", "a count"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("1 ..= 100"), "{e}");
    }

    #[test]
    fn a_bound_given_by_another_key_is_named_in_the_refusal() {
        let mut p = Params::new();
        p.set("max_n", ParamValue::Int(10));
        let d = Int::new("max_n", 2000, 1..=1_000_000, "", "most").at_least("min_n", 500);
        let e = p.int(d).unwrap_err().to_string();
        assert!(e.contains("allowed min_n (500) ..= 1000000"), "{e}");
        assert_eq!(Decl::Int(d).allowed_text(), "min_n <= x <= 1000000");
    }

    #[test]
    fn choice_defaults_to_the_first_and_refuses_others_listing_them() {
        let d = Choice::new("calibration", &["static", "auto"], "filters");
        let mut p = Params::new();
        assert_eq!(p.choice(d).unwrap(), "static");
        p.set("calibration", ParamValue::parse("auto"));
        assert_eq!(p.choice(d).unwrap(), "auto");
        p.set("calibration", ParamValue::parse("dynamic"));
        let e = p.choice(d).unwrap_err().to_string();
        assert!(
            e.contains("\"dynamic\"") && e.contains("static, auto"),
            "{e}"
        );
        p.set("calibration", ParamValue::Int(3));
        assert!(p.choice(d).is_err());
    }

    #[test]
    fn declarations_are_recorded_once_per_key_in_read_order() {
        let p = Params::new();
        p.real(SIGMA).unwrap();
        p.flag(Flag::new("known_start", false, "start known"))
            .unwrap();
        p.real(SIGMA).unwrap();
        let keys: Vec<&str> = p.declarations().iter().map(Decl::key).collect();
        assert_eq!(keys, ["sigma_m", "known_start"]);
        assert!(p.conflicting_declarations().is_empty());
        p.real(SIGMA.with_default(0.5)).unwrap();
        assert_eq!(p.conflicting_declarations().len(), 1);
    }

    #[test]
    fn an_angle_is_returned_in_radians_and_an_exact_radian_default_untouched() {
        let d = Real::new("turn_deg", 0.0, 0.0..=90.0, "deg/m", "turn").with_default_rad(0.05);
        let p = Params::new();
        assert_eq!(p.angle(d).unwrap(), 0.05);
        assert!((d.default - 2.864_788_975_654_116).abs() < 1e-12);
        let mut p = Params::new();
        p.set("turn_deg", ParamValue::Float(90.0));
        assert_eq!(p.angle(d).unwrap(), 90f64.to_radians());
    }

    #[test]
    fn a_renamed_key_is_refused_with_its_new_name_when_the_component_reads_it() {
        let table = [Renamed {
            old: "old_sigma_m",
            new: &["sigma_m"],
            note: "",
        }];
        let mut p = Params::new();
        p.set("old_sigma_m", ParamValue::Float(0.2));
        p.real(SIGMA).unwrap();
        let e = p.finish_with("mcl", &table).unwrap_err().to_string();
        assert!(e.contains("renamed to `sigma_m`"), "{e}");
        // a component that does not read the new key: plainly unknown
        let mut q = Params::new();
        q.set("old_sigma_m", ParamValue::Float(0.2));
        let e = q.finish_with("vision", &table).unwrap_err().to_string();
        assert!(e.contains("unknown parameter `old_sigma_m`"), "{e}");
    }

    #[test]
    fn every_rename_names_a_different_key_and_no_old_key_twice() {
        for (i, r) in RENAMED.iter().enumerate() {
            assert!(!r.new.is_empty() && !r.new.contains(&r.old), "{r:?}");
            assert!(
                RENAMED[..i].iter().all(|q| q.old != r.old),
                "{} twice",
                r.old
            );
            // an old name is never a current name
            assert!(RENAMED.iter().all(|q| !q.new.contains(&r.old)), "{r:?}");
        }
    }

    #[test]
    fn numbers_print_short_and_large_or_tiny_ones_in_scientific_notation() {
        assert_eq!(num_text(0.05), "0.05");
        assert_eq!(num_text(1e-9), "1e-9");
        assert_eq!(num_text(1e9), "1e9");
        assert_eq!(num_text(1_000_000.0), "1000000");
        assert_eq!(num_text(0.0), "0");
        assert_eq!(num_text(0.05f64.to_degrees()), "2.864788976");
        assert_eq!(num_text(0.1f64.to_radians().to_degrees()), "0.1");
    }
}
