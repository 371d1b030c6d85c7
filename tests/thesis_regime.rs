//! `scenarios/thesis/` (issue 14 item 4): the thesis's experiments in the thesis's
//! conditions (docs/experiments.md, "The thesis regime"). Every file there loads, draws
//! per seed, and holds the regime's conditions; none of them is part of the default suite
//! (`fieldsim` with no scenario arguments, `fieldsim check`).

use fieldsim::scenario::{Scenario, load};
use fieldsim::suite;
use std::path::{Path, PathBuf};

fn thesis_files() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/thesis");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    files
}

fn param(s: &Scenario, localizer: &str, key: &str) -> Option<String> {
    s.localizer_params
        .get(localizer)?
        .iter()
        .find(|(k, _)| k.as_str() == key)
        .map(|(_, v)| match v {
            field::ParamValue::Str(t) => t.clone(),
            other => format!("{other:?}"),
        })
}

#[test]
fn every_thesis_file_loads_in_the_thesis_regime() {
    let files = thesis_files();
    let names: Vec<String> = files
        .iter()
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    for want in [
        "thesis-exp1",
        "thesis-exp2",
        "thesis-exp3",
        "thesis-exp4",
        "thesis-lighting-up",
        "thesis-lighting-down",
        "thesis-updown",
        "thesis-routes",
    ] {
        assert!(
            names.iter().any(|n| n == want),
            "missing scenarios/thesis/{want}.toml"
        );
    }
    for f in &files {
        assert!(
            f.extension().is_some_and(|x| x == "toml"),
            "{}: scenarios/thesis/ holds scenario files only",
            f.display()
        );
        let s = load(f).unwrap_or_else(|e| panic!("{e}"));
        assert!(!s.description.is_empty());
        assert_eq!(s.world.frame_rate_hz, 5.0, "{}", f.display());
        // the slipping legged odometry
        let o = &s.world.odometry;
        assert!(
            o.bias_x < 0.0 && o.bias_y < 0.0 && o.bias_theta_rps > 0.0,
            "{}: odometry {o:?}",
            f.display()
        );
        // every registered localizer that reads percepts (all but dead reckoning), so a
        // localizer registered later is held to the regime too
        for loc in localization::names()
            .into_iter()
            .filter(|n| *n != "odometry")
        {
            assert_eq!(
                param(&s, loc, "sensor_model").as_deref(),
                Some("range-only"),
                "{}: {loc}",
                f.display()
            );
        }
        for grid in ["markov", "iqe-markov", "markov-ga-grid"] {
            assert_eq!(param(&s, grid, "heading").as_deref(), Some("thesis"));
        }
        assert!(s.vary.start_radius_m > 0.0, "{}: [vary]", f.display());
        for seed in 1..=3 {
            let d = s
                .for_seed(seed, fieldsim::boundary::world_root(seed))
                .unwrap_or_else(|e| panic!("{}: seed {seed}: {e}", f.display()));
            assert!(d.world.events.iter().all(|e| e.frame < d.world.frames));
        }
    }
    // the thesis's frame counts where it gives them (ch. 6.3.1)
    let frames = |n: &str| {
        load(&Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("scenarios/thesis/{n}.toml")))
            .unwrap()
            .world
            .frames
    };
    assert_eq!(frames("thesis-exp1"), 117);
    assert_eq!(frames("thesis-exp2"), 138);
    assert_eq!(frames("thesis-exp4"), 117 + 138);
}

#[test]
fn the_default_suite_leaves_the_thesis_regime_out() {
    let suite = suite::load_all(&[]).unwrap();
    assert!(!suite.is_empty());
    for s in &suite {
        assert!(
            !s.name.starts_with("thesis-") && !s.path.to_string_lossy().contains("thesis/"),
            "{} is in the default suite",
            s.path.display()
        );
    }
    // and the directory is reachable by name as a directory argument
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/thesis");
    let named = suite::load_all(&[dir.to_string_lossy().into_owned()]).unwrap();
    assert_eq!(named.len(), thesis_files().len());
}
