//! The parameter declarations are the documentation, and they hold:
//! * every component accepts every declared key at its default and at both ends of its
//!   range (a key whose lower bound is another key's value is tried with that key moved
//!   along), refuses a key it does not declare, declares each key once, with a meaning;
//! * the `[oracle]` and `[odometry]` tables of a scenario accept their declared extremes;
//! * `docs/scenarios.md`'s generated sections (between `<!-- NAME:begin` and
//!   `<!-- NAME:end -->`) are exactly what the declarations render to. Run with
//!   `FIELDSIM_UPDATE_DOCS=1` to rewrite them after changing a declaration.

use field::params::Decl;
use field::{ParamValue, Params};
use fieldsim::params_doc::{self, ComponentParams};
use fieldsim::scenario::load_str;
use std::path::{Path, PathBuf};

/// The value of `d` at `end` (0: default, 1: min, 2: max), as a file would write it.
fn value_at(d: &Decl, end: usize) -> Option<ParamValue> {
    Some(match (d, end) {
        (Decl::Real(r), 0) => ParamValue::Float(r.default),
        (Decl::Real(r), 1) if r.min_exclusive => ParamValue::Float(r.min + 1e-9),
        (Decl::Real(r), 1) => ParamValue::Float(r.min),
        (Decl::Real(r), _) => ParamValue::Float(r.max),
        (Decl::Int(i), 0) => ParamValue::Int(i.default),
        (Decl::Int(i), 1) => ParamValue::Int(i.min),
        (Decl::Int(i), _) => ParamValue::Int(i.max),
        (Decl::Flag(f), 0) => ParamValue::Bool(f.default),
        (Decl::Flag(f), 1) => ParamValue::Bool(!f.default),
        (Decl::Flag(_), _) => return None,
        (Decl::Choice(c), 0) => ParamValue::Str(c.allowed[0].to_string()),
        (Decl::Choice(c), 1) => ParamValue::Str(c.allowed.last()?.to_string()),
        (Decl::Choice(_), _) => return None,
    })
}

/// The declared lower-bound key of `d`, if its bound is another key.
fn min_key(d: &Decl) -> Option<&'static str> {
    match d {
        Decl::Real(r) => r.min_key,
        Decl::Int(i) => i.min_key,
        _ => None,
    }
}

fn as_f64(v: &ParamValue) -> f64 {
    match v {
        ParamValue::Float(f) => *f,
        ParamValue::Int(i) => *i as f64,
        _ => 0.0,
    }
}

#[test]
fn every_component_accepts_every_declared_key_at_its_default_and_extremes() {
    let sc = params_doc::reference_scenario();
    for c in params_doc::all() {
        if c.name == "oracle" {
            continue; // its keys are the [oracle] table's: the next test
        }
        assert!(!c.keys.is_empty(), "{} declares no keys", c.name);
        for d in &c.keys {
            assert!(!d.doc().is_empty(), "{}.{}: no meaning", c.name, d.key());
            for end in 0..3 {
                let Some(v) = value_at(d, end) else { continue };
                let mut p = Params::new();
                p.set(d.key(), v.clone());
                // a key bounded below by this one moves along when this one passes it
                for other in &c.keys {
                    if min_key(other) == Some(d.key())
                        && let Some(ov) = value_at(other, 0)
                        && as_f64(&ov) < as_f64(&v)
                    {
                        p.set(other.key(), v.clone());
                    }
                }
                params_doc::try_build(&sc, c.name, &p)
                    .unwrap_or_else(|e| panic!("{}.{} = {v}: refused: {e}", c.name, d.key()));
            }
        }
        // the declarations were read once each, consistently
        let p = Params::new();
        params_doc::try_build(&sc, c.name, &p).unwrap();
        assert!(
            p.conflicting_declarations().is_empty(),
            "{}: {:?}",
            c.name,
            p.conflicting_declarations()
        );
        // and nothing else is accepted
        let mut p = Params::new();
        p.set("no_such_key", ParamValue::Float(1.0));
        let e = params_doc::try_build(&sc, c.name, &p)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("unknown parameter `no_such_key`"),
            "{}: {e}",
            c.name
        );
    }
}

#[test]
fn a_value_just_outside_a_declared_range_is_refused() {
    let sc = params_doc::reference_scenario();
    for c in params_doc::all() {
        for d in &c.keys {
            let beyond = match d {
                Decl::Real(r) if c.name != "oracle" => ParamValue::Float(r.max + 1.0),
                Decl::Int(i) if c.name != "oracle" => ParamValue::Int(i.max + 1),
                _ => continue,
            };
            let mut p = Params::new();
            p.set(d.key(), beyond.clone());
            let e = params_doc::try_build(&sc, c.name, &p).expect_err(&format!(
                "{}.{} = {beyond} accepted",
                c.name,
                d.key()
            ));
            assert!(e.to_string().contains("out of range"), "{e}");
        }
    }
}

const MINIMAL: &str = "duration_s = 0.5\n[start]\nx_m = -1.0\ny_m = 0.0\n\
                       [tour]\nwaypoints = [ { x_m = 1.0, y_m = 0.0 } ]\n";

/// `[table]` with `key = value` loads (or not).
fn loads(table: &str, key: &str, value: &str) -> Result<(), String> {
    let text = format!("{MINIMAL}[{table}]\n{key} = {value}\n");
    load_str(&text, Path::new("extreme.toml"))
        .map(drop)
        .map_err(|e| e.to_string())
}

fn toml_value(d: &Decl, end: usize) -> Option<String> {
    Some(match value_at(d, end)? {
        ParamValue::Float(f) => format!("{f:?}"),
        ParamValue::Int(i) => i.to_string(),
        ParamValue::Bool(b) => b.to_string(),
        ParamValue::Str(s) => format!("{s:?}"),
    })
}

#[test]
fn the_oracle_and_odometry_tables_accept_their_declared_extremes() {
    let odometry: Vec<Decl> = sim::odometry::keys().into_iter().map(Decl::Real).collect();
    for (table, keys) in [("oracle", sim::oracle::keys()), ("odometry", odometry)] {
        for d in &keys {
            for end in 0..3 {
                let Some(v) = toml_value(d, end) else {
                    continue;
                };
                loads(table, d.key(), &v)
                    .unwrap_or_else(|e| panic!("[{table}] {} = {v}: {e}", d.key()));
            }
        }
    }
    // `[detector.oracle]` takes no keys
    let text = format!("{MINIMAL}[detector.oracle]\ndropout = 0.2\n");
    let e = load_str(&text, Path::new("x.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("unknown parameter `dropout`"), "{e}");
}

/// `docs/scenarios.md` with every generated section replaced by what it should be.
fn regenerated(doc: &str, sections: &[(&str, String)]) -> String {
    let mut out = doc.to_string();
    for (name, body) in sections {
        let begin = format!("<!-- {name}:begin");
        let end = format!("<!-- {name}:end -->");
        let b = out
            .find(&begin)
            .unwrap_or_else(|| panic!("docs/scenarios.md has no `{begin}` marker"));
        let b_line_end = b + out[b..].find('\n').expect("marker line") + 1;
        let e = out[b..]
            .find(&end)
            .map(|i| b + i)
            .unwrap_or_else(|| panic!("docs/scenarios.md has no `{end}` marker"));
        out.replace_range(b_line_end..e, body);
    }
    out
}

fn sections(components: &[ComponentParams]) -> Vec<(&'static str, String)> {
    let odometry: Vec<Decl> = sim::odometry::keys().into_iter().map(Decl::Real).collect();
    let mut odo = params_doc::markdown_table(&odometry);
    // the preset row goes first, after the header
    let header_end = odo.match_indices('\n').nth(1).map(|(i, _)| i + 1).unwrap();
    odo.insert_str(
        header_end,
        "| `preset` | string | | \"default\" | default, none | the values unset keys take: the \
         defaults below, or all zero (noiseless) |\n",
    );
    vec![
        ("odometry", odo),
        ("oracle", params_doc::markdown_table(&sim::oracle::keys())),
        ("params", params_doc::markdown(components)),
    ]
}

#[test]
fn docs_scenarios_md_shows_exactly_the_declarations() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("docs/scenarios.md");
    let doc = std::fs::read_to_string(&path).unwrap();
    let want = regenerated(&doc, &sections(&params_doc::all()));
    if want != doc {
        if std::env::var_os("FIELDSIM_UPDATE_DOCS").is_some() {
            std::fs::write(&path, &want).unwrap();
            return;
        }
        let first = doc
            .lines()
            .zip(want.lines())
            .position(|(a, b)| a != b)
            .unwrap_or(0);
        panic!(
            "docs/scenarios.md differs from the parameter declarations from line {}:\n  doc:  \
             {}\n  decl: {}\nrun `FIELDSIM_UPDATE_DOCS=1 cargo test --test docs_params` to \
             regenerate",
            first + 1,
            doc.lines().nth(first).unwrap_or(""),
            want.lines().nth(first).unwrap_or("")
        );
    }
}

#[test]
fn a_changed_declaration_would_be_caught_by_the_docs_test() {
    // the check above can fail: one default changed in the rendering differs from the doc
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("docs/scenarios.md");
    let doc = std::fs::read_to_string(&path).unwrap();
    let mut comps = params_doc::all();
    let mcl = comps.iter_mut().find(|c| c.name == "mcl").unwrap();
    if let Some(Decl::Int(i)) = mcl.keys.iter_mut().find(|d| d.key() == "particles") {
        i.default += 1;
    }
    assert_ne!(regenerated(&doc, &sections(&comps)), doc);
}
