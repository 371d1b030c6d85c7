//! The command line on arbitrary arguments (the input split at NUL bytes, at most 24
//! arguments): clap's parse, then every check `fieldsim` makes before it runs anything
//! (component names, `-p NAME.KEY=VALUE` parameters against each component's declared
//! keys and ranges, `--jobs`, `--seeds`). Each must end in a value or an error, never a
//! panic. Nothing is dispatched: no simulation runs and no file is written.
#![no_main]

use clap::Parser;
use fieldsim::cli::args::{Cli, Cmd};
use fieldsim::scenario::{Scenario, check_overrides, load};
use libfuzzer_sys::fuzz_target;
use std::sync::OnceLock;

fn scenario() -> &'static Scenario {
    static S: OnceLock<Scenario> = OnceLock::new();
    S.get_or_init(|| {
        let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../scenarios/nominal-four-legged-2007.toml");
        load(&p).expect("the suite's nominal scenario loads")
    })
}

fn checks(
    localizers: &[String],
    detectors: &[String],
    params: &[String],
    calibration: Option<&str>,
) {
    if fieldsim::cli::check_localizers(localizers).is_err() {
        return;
    }
    if fieldsim::cli::check_detectors(detectors).is_err() {
        return;
    }
    let Ok(mut overrides) = fieldsim::cli::overrides::parse_params(params) else {
        return;
    };
    fieldsim::cli::overrides::set_calibration(&mut overrides, detectors, calibration);
    if let Err(e) = check_overrides(std::slice::from_ref(scenario()), &overrides) {
        let _ = e.to_string();
    }
}

fuzz_target!(|data: &[u8]| {
    let args: Vec<String> = std::iter::once("fieldsim".to_string())
        .chain(
            data.split(|b| *b == 0)
                .take(24)
                .map(|a| String::from_utf8_lossy(a).into_owned()),
        )
        .collect();
    let Ok(cli) = Cli::try_parse_from(&args) else {
        return;
    };
    match cli.command {
        Some(Cmd::Compare(a)) => {
            let _ = fieldsim::cli::jobs_or_all(a.jobs);
            let locs = fieldsim::cli::compare_localizers(a.localizers, None);
            checks(&locs, &a.detectors, &a.params, a.calibration.as_deref());
        }
        Some(Cmd::Run(a)) => {
            checks(
                &a.localizers,
                std::slice::from_ref(&a.detector),
                &a.params,
                a.calibration.as_deref(),
            );
        }
        Some(Cmd::Check(a)) => {
            let _ = fieldsim::cli::jobs_or_all(a.jobs);
        }
        _ => {}
    }
});
