//! End-to-end: the TUM trajectories every run directory holds are what the `evo` tools
//! expect. `evo_ape tum gt.tum est.tum -r trans_part` (no alignment: truth and estimate
//! share the field frame) must reproduce `summary.json`'s `pos_rmse_m` within 1 mm, and
//! `-r angle_deg` its `theta_mae_deg` (which checks the yaw-as-quaternion encoding).
//!
//! Needs `evo_ape` on PATH (Python package `evo`, installed by `.ci/run`). Without it the
//! test fails in CI (`FIELDSIM_REQUIRE_TOOLS=1`, set by `.ci/run`, or `CI`) and is skipped
//! with a loud message elsewhere; set `FIELDSIM_SKIP_EVO=1` to skip it deliberately.

mod common;

use common::{bin, ok};
use std::path::Path;
use std::process::Command;

/// Starts `evo_ape tum GT EST -r RELATION` (the four runs of the test overlap: evo's
/// start-up is most of its time).
fn evo_spawn(gt: &Path, est: &Path, relation: &str) -> std::process::Child {
    Command::new("evo_ape")
        .arg("tum")
        .arg(gt)
        .arg(est)
        .args(["-r", relation])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("evo_ape starts")
}

/// The statistic `name` (e.g. `rmse`) from a finished `evo_ape`'s text output.
fn evo_stat(child: std::process::Child, name: &str) -> f64 {
    let out = child.wait_with_output().unwrap();
    let out = ok(&out);
    let text = String::from_utf8_lossy(&out.stdout);
    text.lines()
        .find_map(|l| {
            let mut w = l.split_whitespace();
            (w.next() == Some(name)).then(|| w.next()?.parse::<f64>().ok())?
        })
        .unwrap_or_else(|| panic!("no `{name}` in evo_ape's output:\n{text}"))
}

fn evo_available() -> bool {
    Command::new("evo_ape")
        .arg("--help")
        .output()
        .is_ok_and(|o| o.status.success())
}

#[test]
fn evo_ape_reproduces_the_summary_rmse_and_heading_error_from_the_tum_files() {
    if std::env::var_os("FIELDSIM_SKIP_EVO").is_some_and(|v| v == "1") {
        eprintln!("FIELDSIM_SKIP_EVO=1: skipped");
        return;
    }
    if !evo_available() {
        common::tool_missing("evo_ape", "python3 -m pip install evo==1.38.1");
        return;
    }
    let d = common::scratch("evo", "ape");
    // a kidnap makes the errors large and uneven: a wrong pairing of lines would show
    let sc = common::short_scenario(&d, "short", "scripted", 1.5);
    let out = d.join("out");
    ok(&bin()
        .args([
            "run",
            sc.to_str().unwrap(),
            "-l",
            "odometry",
            "-l",
            "mcl-restarts",
        ])
        .args(["--seed", "3", "--out"])
        .arg(&out)
        .output()
        .unwrap());
    let runs: Vec<_> = ["odometry", "mcl-restarts"]
        .into_iter()
        .map(|localizer| {
            let run = out.join("short/oracle").join(localizer).join("seed-3");
            let (gt, est) = (run.join("gt.tum"), run.join("est.tum"));
            let ape = evo_spawn(&gt, &est, "trans_part");
            let angle = evo_spawn(&gt, &est, "angle_deg");
            (localizer, run, ape, angle)
        })
        .collect();
    for (localizer, run, ape, angle) in runs {
        let s: serde_json::Value =
            serde_json::from_slice(&std::fs::read(run.join("summary.json")).unwrap()).unwrap();
        let rmse = s["pos_rmse_m"].as_f64().unwrap();
        let theta_mae = s["theta_mae_deg"].as_f64().unwrap();
        assert!(
            rmse > 0.01,
            "{localizer}: a trivial RMSE ({rmse}) would prove little"
        );
        let evo_rmse = evo_stat(ape, "rmse");
        assert!(
            (evo_rmse - rmse).abs() <= 1e-3,
            "{localizer}: evo_ape RMSE {evo_rmse} m vs summary.json pos_rmse_m {rmse} m"
        );
        let evo_angle = evo_stat(angle, "mean");
        assert!(
            (evo_angle - theta_mae).abs() <= 0.01,
            "{localizer}: evo_ape mean angle error {evo_angle}° vs theta_mae_deg {theta_mae}°"
        );
    }
    std::fs::remove_dir_all(&d).unwrap();
}
