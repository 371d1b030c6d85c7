//! A bag of named parameters for a component (a localizer, a detector), filled from the
//! scenario file and the command line, read by the component with a default and an
//! allowed range. Keys that no component reads are an error, so a misspelt parameter
//! never silently falls back to its default.

use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};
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
}

/// Named parameters with use tracking (see the module docs). `Sync`, so scenarios that
/// hold parameters can be shared by the worker threads of a batch.
#[derive(Debug, Default, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Params {
    values: BTreeMap<String, ParamValue>,
    #[serde(skip)]
    read: Mutex<BTreeSet<String>>,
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

    /// A real parameter with its default and inclusive range.
    pub fn f64(&self, key: &str, default: f64, min: f64, max: f64) -> Result<f64, ParamError> {
        self.mark_read(key);
        let v = match self.values.get(key) {
            None => return Ok(default),
            Some(ParamValue::Float(f)) => *f,
            Some(ParamValue::Int(i)) => *i as f64,
            Some(other) => {
                return Err(ParamError::WrongType {
                    key: key.into(),
                    value: other.to_string(),
                    expected: "a number",
                });
            }
        };
        if !(v.is_finite() && v >= min && v <= max) {
            return Err(ParamError::OutOfRange {
                key: key.into(),
                value: v.to_string(),
                min: min.to_string(),
                max: max.to_string(),
            });
        }
        Ok(v)
    }

    /// An integer parameter with its default and inclusive range.
    pub fn int(&self, key: &str, default: i64, min: i64, max: i64) -> Result<i64, ParamError> {
        self.mark_read(key);
        let v = match self.values.get(key) {
            None => return Ok(default),
            Some(ParamValue::Int(i)) => *i,
            Some(other) => {
                return Err(ParamError::WrongType {
                    key: key.into(),
                    value: other.to_string(),
                    expected: "an integer",
                });
            }
        };
        if v < min || v > max {
            return Err(ParamError::OutOfRange {
                key: key.into(),
                value: v.to_string(),
                min: min.to_string(),
                max: max.to_string(),
            });
        }
        Ok(v)
    }

    /// A boolean parameter with its default.
    pub fn bool(&self, key: &str, default: bool) -> Result<bool, ParamError> {
        self.mark_read(key);
        match self.values.get(key) {
            None => Ok(default),
            Some(ParamValue::Bool(b)) => Ok(*b),
            Some(other) => Err(ParamError::WrongType {
                key: key.into(),
                value: other.to_string(),
                expected: "true or false",
            }),
        }
    }

    /// A parameter that names one of `allowed` (the first is the default when unset);
    /// returns the allowed name.
    pub fn choice(&self, key: &str, allowed: &[&'static str]) -> Result<&'static str, ParamError> {
        self.mark_read(key);
        let refuse = |value: String| ParamError::NotOneOf {
            key: key.into(),
            value,
            allowed: allowed.join(", "),
        };
        match self.values.get(key) {
            None => allowed
                .first()
                .copied()
                .ok_or_else(|| refuse("(unset)".into())),
            Some(ParamValue::Str(s)) => allowed
                .iter()
                .copied()
                .find(|a| a == s)
                .ok_or_else(|| refuse(format!("{s:?}"))),
            Some(other) => Err(refuse(other.to_string())),
        }
    }

    fn mark_read(&self, key: &str) {
        self.read
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .insert(key.to_string());
    }

    /// Fails on any key that was set but never read; call after constructing the component.
    pub fn finish(&self, component: &str) -> Result<(), ParamError> {
        let read = self.read.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(k) = self.values.keys().find(|k| !read.contains(*k)) {
            return Err(ParamError::Unknown {
                key: k.clone(),
                component: component.to_string(),
                known: if read.is_empty() {
                    "none".to_string()
                } else {
                    read.iter().cloned().collect::<Vec<_>>().join(", ")
                },
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unread_key_is_an_error_naming_the_known_ones() {
        let mut p = Params::new();
        p.set("sigma_m", ParamValue::Float(0.2));
        p.set("sigmaa", ParamValue::Float(0.2));
        assert_eq!(p.f64("sigma_m", 0.1, 0.0, 1.0).unwrap(), 0.2);
        let e = p.finish("mcl").unwrap_err().to_string();
        assert!(e.contains("sigmaa") && e.contains("sigma_m"), "{e}");
    }

    #[test]
    fn out_of_range_names_the_range() {
        let mut p = Params::new();
        p.set("n", ParamValue::Int(0));
        let e = p.int("n", 10, 1, 100).unwrap_err().to_string();
        assert!(e.contains("1 ..= 100"), "{e}");
    }

    #[test]
    fn choice_defaults_to_the_first_and_refuses_others_listing_them() {
        let mut p = Params::new();
        assert_eq!(
            p.choice("calibration", &["static", "auto"]).unwrap(),
            "static"
        );
        p.set("calibration", ParamValue::parse("auto"));
        assert_eq!(
            p.choice("calibration", &["static", "auto"]).unwrap(),
            "auto"
        );
        p.set("calibration", ParamValue::parse("dynamic"));
        let e = p
            .choice("calibration", &["static", "auto"])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("\"dynamic\"") && e.contains("static, auto"),
            "{e}"
        );
        p.set("calibration", ParamValue::Int(3));
        assert!(p.choice("calibration", &["static", "auto"]).is_err());
    }
}
