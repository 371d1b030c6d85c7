//! Component parameters from the command line: `-p NAME.KEY=VALUE` and `--calibration
//! MODE`, turned into one [`Params`] bag per component name. They override the scenario
//! files' `[localizer.NAME]` / `[detector.NAME]` tables; which keys a component reads is
//! checked later, against the component itself (`scenario::check_overrides`).

use field::{ParamValue, Params};
use std::collections::BTreeMap;

/// A `-p` argument that is not of the form `NAME.KEY=VALUE`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("--param `{arg}`: expected NAME.KEY=VALUE, e.g. odometry.sigma_x_per_m=0.2")]
pub struct ParamArgError {
    /// The argument as given.
    pub arg: String,
}

/// Parses `-p NAME.KEY=VALUE` arguments into one bag per component, in argument order (a
/// later value of the same key wins). Values are typed by [`ParamValue::parse`].
pub fn parse_params(args: &[String]) -> Result<BTreeMap<String, Params>, ParamArgError> {
    let mut out: BTreeMap<String, Params> = BTreeMap::new();
    for a in args {
        let bad = || ParamArgError { arg: a.clone() };
        let (lhs, value) = a.split_once('=').ok_or_else(bad)?;
        // an `exec:PATH` name may hold dots itself: its key follows the last one
        let split = if crate::external::is_exec(lhs) {
            lhs.rsplit_once('.')
        } else {
            lhs.split_once('.')
        };
        let (name, key) = split.ok_or_else(bad)?;
        if name.is_empty() || key.is_empty() {
            return Err(bad());
        }
        out.entry(name.to_string())
            .or_default()
            .set(key, ParamValue::parse(value));
    }
    Ok(out)
}

/// `--calibration MODE`: `DETECTOR.calibration=MODE` for every real detector (the oracle
/// has no colour filters) that `-p` does not already configure. Like `-p`, it overrides
/// the scenario files' `[detector.D]` tables.
pub fn set_calibration(
    overrides: &mut BTreeMap<String, Params>,
    detectors: &[String],
    mode: Option<&str>,
) {
    let Some(mode) = mode else { return };
    for d in detectors.iter().filter(|d| d.as_str() != "oracle") {
        let p = overrides.entry(d.clone()).or_default();
        // an explicit `-p D.calibration=...` is more specific and wins
        if !p.iter().any(|(k, _)| k == "calibration") {
            p.set("calibration", ParamValue::Str(mode.to_string()));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn params_are_grouped_by_component_and_typed() {
        let p = parse_params(&args(&[
            "mcl.particles=200",
            "mcl.known_start=true",
            "odometry.sigma_x_per_m=0.2",
            "scanlines.calibration=auto",
            "mcl.particles=300",
        ]))
        .unwrap();
        let mcl: Vec<_> = p["mcl"].iter().collect();
        assert!(mcl.contains(&(&"particles".to_string(), &ParamValue::Int(300))));
        assert!(mcl.contains(&(&"known_start".to_string(), &ParamValue::Bool(true))));
        let odo: Vec<_> = p["odometry"].iter().collect();
        assert_eq!(odo[0].1, &ParamValue::Float(0.2));
        let sl: Vec<_> = p["scanlines"].iter().collect();
        assert_eq!(sl[0].1, &ParamValue::Str("auto".into()));
    }

    #[test]
    fn a_param_without_name_key_or_value_is_refused_with_the_expected_form() {
        for bad in [
            "particles=3",
            "mcl.particles",
            ".particles=3",
            "mcl.=3",
            "=3",
        ] {
            let e = parse_params(&args(&[bad])).unwrap_err();
            assert_eq!(e.arg, bad);
            assert!(e.to_string().contains("expected NAME.KEY=VALUE"), "{e}");
        }
    }

    #[test]
    fn calibration_sets_every_real_detector_unless_p_already_does() {
        let mut o = parse_params(&args(&["ga-cellular.calibration=static"])).unwrap();
        let dets = args(&["oracle", "scanlines", "ga-cellular"]);
        set_calibration(&mut o, &dets, Some("auto"));
        assert!(!o.contains_key("oracle"), "the oracle has no filters");
        let cal = |d: &str| {
            o[d].iter()
                .find(|(k, _)| *k == "calibration")
                .map(|(_, v)| v.clone())
        };
        assert_eq!(cal("scanlines"), Some(ParamValue::Str("auto".into())));
        assert_eq!(cal("ga-cellular"), Some(ParamValue::Str("static".into())));
        let mut none = BTreeMap::new();
        set_calibration(&mut none, &dets, None);
        assert!(none.is_empty());
    }
}
