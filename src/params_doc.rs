//! `fieldsim params NAME`: every parameter of a localizer or detector with its default,
//! range, unit and meaning, taken from the declarations the component reads
//! ([`field::params::Decl`]). The component is built once with an empty parameter bag on
//! a reference scenario (the `four-legged-2007` field, start (−1.5, 0, 0°)); the bag then
//! holds exactly the declarations the loader checks a `[localizer.NAME]` /
//! `[detector.NAME]` table against, so the listing cannot drift from what is accepted.
//! Defaults that depend on the field (`d_max_m` of the GA detectors) are those of the
//! reference field.
//!
//! The oracle reads no `[detector.oracle]` keys: it is configured by the scenario's
//! `[oracle]` table, whose declarations ([`sim::oracle::keys`]) it lists instead.
//!
//! [`markdown`] renders the same listing as the tables of `docs/scenarios.md`, whose
//! component section is generated from it (and tested against it).

use crate::detector::{Detector, detectors};
use crate::scenario::{Scenario, load_str};
use field::Params;
use field::params::Decl;
use std::path::Path;

/// What kind of component a name is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A localizer (`[localizer.NAME]`).
    Localizer,
    /// A detector (`[detector.NAME]`).
    Detector,
}

/// The parameters of one component.
#[derive(Debug, Clone)]
pub struct ComponentParams {
    /// Registered name.
    pub name: &'static str,
    /// Localizer or detector.
    pub kind: Kind,
    /// One line on what it is.
    pub description: &'static str,
    /// Where its keys go in a scenario (`[localizer.ekf]`, `[oracle]`).
    pub table: String,
    /// Every key, in the order the component reads them.
    pub keys: Vec<Decl>,
}

/// A name that is no registered component.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("no component is called `{name}`: localizers are {localizers}; detectors are {detectors}")]
pub struct UnknownComponent {
    /// What was asked for.
    pub name: String,
    /// The localizers, comma-separated.
    pub localizers: String,
    /// The detectors, comma-separated.
    pub detectors: String,
}

/// Why a component refused a parameter bag ([`try_build`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct Refused(pub String);

/// The reference scenario the components are built on.
pub fn reference_scenario() -> Scenario {
    const TEXT: &str = "description = \"fieldsim params reference\"\n\
        field = \"four-legged-2007\"\nduration_s = 1.0\n\
        [start]\nx_m = -1.5\ny_m = 0.0\n\
        [tour]\nwaypoints = [ { x_m = 1.0, y_m = 0.0 } ]\n";
    load_str(TEXT, Path::new("reference.toml")).expect("the reference scenario loads")
}

/// Builds component `name` on `sc` with `params` (seed 0), as the loader does to check a
/// table: `Ok` when every key is accepted. `params` then holds the declarations read.
pub fn try_build(sc: &Scenario, name: &str, params: &Params) -> Result<(), Refused> {
    if localization::names().contains(&name) {
        let landmarks = sc.world.field.landmarks();
        let setup = crate::boundary::setup(sc, &landmarks, crate::boundary::robot_seed(0), params);
        localization::build(name, &setup)
            .map(drop)
            .map_err(|e| Refused(e.to_string()))
    } else {
        Detector::build_with(name, sc, 0, params)
            .map(drop)
            .map_err(|e| Refused(e.to_string()))
    }
}

/// Every localizer and detector name, localizers first, in registry order.
pub fn names() -> Vec<&'static str> {
    let mut out = localization::names();
    out.extend(detectors().map(|d| d.0));
    out
}

/// The parameters of component `name`.
pub fn component(name: &str) -> Result<ComponentParams, UnknownComponent> {
    component_on(&reference_scenario(), name)
}

/// The parameters of every component, in [`names`] order.
pub fn all() -> Vec<ComponentParams> {
    let sc = reference_scenario();
    names()
        .into_iter()
        .map(|n| component_on(&sc, n).expect("a registered name"))
        .collect()
}

fn component_on(sc: &Scenario, name: &str) -> Result<ComponentParams, UnknownComponent> {
    let unknown = || UnknownComponent {
        name: name.to_string(),
        localizers: localization::names().join(", "),
        detectors: crate::detector::names().join(", "),
    };
    let (name, kind, description) =
        if let Some(r) = localization::registry().find(|r| r.name == name) {
            (r.name, Kind::Localizer, r.description)
        } else if let Some(d) = detectors().find(|d| d.0 == name) {
            (d.0, Kind::Detector, d.1)
        } else {
            return Err(unknown());
        };
    let params = Params::new();
    try_build(sc, name, &params).expect("every component builds with its defaults");
    let (table, keys) = match (kind, name) {
        (Kind::Detector, "oracle") => ("[oracle]".to_string(), sim::oracle::keys()),
        (Kind::Localizer, _) => (format!("[localizer.{name}]"), params.declarations()),
        (Kind::Detector, _) => (format!("[detector.{name}]"), params.declarations()),
    };
    Ok(ComponentParams {
        name,
        kind,
        description,
        table,
        keys,
    })
}

/// The listing for a terminal: a header, then one block per key.
pub fn text(c: &ComponentParams) -> String {
    let kind = match c.kind {
        Kind::Localizer => "localizer",
        Kind::Detector => "detector",
    };
    let mut s = format!("{} ({kind}): {}\n", c.name, c.description);
    if c.name == "oracle" {
        s.push_str(
            "keys of the scenario's [oracle] table (no [detector.oracle] keys; -p oracle.KEY is \
             refused):\n",
        );
    } else {
        s.push_str(&format!(
            "keys of {} in a scenario, or -p {}.KEY=VALUE (defaults on the four-legged-2007 \
             field):\n",
            c.table, c.name
        ));
    }
    if c.keys.is_empty() {
        s.push_str("  (none)\n");
    }
    let width = c.keys.iter().map(|d| d.key().len()).max().unwrap_or(0);
    for d in &c.keys {
        let unit = if d.unit().is_empty() {
            String::new()
        } else {
            format!(" {}", d.unit())
        };
        s.push_str(&format!(
            "  {:<width$}  {} (default {}{unit}; allowed {})\n  {:<width$}  {}\n",
            d.key(),
            d.type_name(),
            d.default_text(),
            d.allowed_text(),
            "",
            d.doc(),
        ));
    }
    s
}

/// The listing as a Markdown table (`| key | type | unit | default | allowed | meaning |`).
pub fn markdown_table(keys: &[Decl]) -> String {
    let mut s = String::from(
        "| key | type | unit | default | allowed | meaning |\n|---|---|---|---|---|---|\n",
    );
    for d in keys {
        s.push_str(&format!(
            "| `{}` | {} | {} | {} | {} | {} |\n",
            d.key(),
            d.type_name(),
            d.unit(),
            d.default_text(),
            d.allowed_text(),
            d.doc().replace('|', "\\|"),
        ));
    }
    s
}

/// Every component's parameters as the Markdown of `docs/scenarios.md`'s generated
/// section: one `####` heading and table per component.
pub fn markdown(components: &[ComponentParams]) -> String {
    let mut s = String::new();
    for c in components {
        s.push_str(&format!("#### `{}` — {}\n\n", c.name, c.table));
        if c.name == "oracle" {
            s.push_str(
                "The oracle reads no `[detector.oracle]` keys; these are the scenario's \
                 `[oracle]` table (above).\n\n",
            );
        }
        if c.keys.is_empty() {
            s.push_str("No keys.\n\n");
        } else {
            s.push_str(&markdown_table(&c.keys));
            s.push('\n');
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_unknown_name_lists_the_components() {
        let e = component("mlc").unwrap_err().to_string();
        assert!(
            e.contains("`mlc`") && e.contains("mcl") && e.contains("scanlines"),
            "{e}"
        );
    }

    #[test]
    fn the_listing_shows_default_range_unit_and_meaning() {
        let t = text(&component("augmented-mcl").unwrap());
        assert!(t.contains("max_particles"), "{t}");
        assert!(
            t.contains("integer (default 2000; allowed min_particles <= x <= 1000000)"),
            "{t}"
        );
        assert!(t.contains("sigma_theta_deg_per_m"), "{t}");
        let t = text(&component("oracle").unwrap());
        assert!(
            t.contains("[oracle]") && t.contains("bearing_sigma_deg"),
            "{t}"
        );
    }
}
