//! End-to-end tests of the harness's batch features: the `check` regression gate and its
//! exit statuses, resuming a `compare` into an existing directory, sharding and merging,
//! and the TUM trajectory export. These are what CI and cluster users rely on.

mod common;

use common::{bin, ok};
use std::path::{Path, PathBuf};
use std::process::Output;

fn check_with(baseline: &Path, extra: &[&str]) -> Output {
    bin()
        .arg("check")
        .arg("--baseline")
        .arg(baseline)
        .args(extra)
        .output()
        .unwrap()
}

#[test]
fn check_passes_after_update_and_fails_when_a_baseline_is_better_than_measured() {
    let d = common::scratch("harness", "check");
    common::short_scenario(&d, "short", "scripted", 1.0);
    let b = d.join("accuracy.toml");
    let placeholder = "# test baseline\n[[case]]\nscenario = \"short.toml\"\ndetector = \"oracle\"\nlocalizer = \"ekf\"\nseeds = 2\ntolerance = 0.1\npos_mae_m = 100.0\ntheta_mae_deg = 100.0\n\n[[case]]\nscenario = \"short.toml\"\ndetector = \"oracle\"\nlocalizer = \"odometry\"\nseeds = [1]\ntolerance = 0.0\npos_p95_m = 100.0\n";
    std::fs::write(&b, placeholder).unwrap();
    ok(&check_with(&b, &["--update"]));
    let updated = std::fs::read_to_string(&b).unwrap();
    assert!(updated.starts_with("# test baseline\n"), "{updated}");
    assert!(
        !updated.contains("100.0"),
        "values were not rewritten:\n{updated}"
    );
    let o = check_with(&b, &[]);
    ok(&o);
    let table = String::from_utf8_lossy(&o.stdout);
    assert_eq!(table.matches(" OK").count(), 3, "{table}");

    // make the ekf's pos_mae_m baseline 50 % better than what it measures
    let line = updated
        .lines()
        .find(|l| l.starts_with("pos_mae_m = "))
        .unwrap();
    let v: f64 = line["pos_mae_m = ".len()..].parse().unwrap();
    let better = updated.replace(line, &format!("pos_mae_m = {}", v * 0.5));
    std::fs::write(&b, better).unwrap();
    let o = check_with(&b, &[]);
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let table = String::from_utf8_lossy(&o.stdout);
    let regressed: Vec<&str> = table.lines().filter(|l| l.ends_with("REGRESSED")).collect();
    assert_eq!(regressed.len(), 1, "{table}");
    assert!(regressed[0].contains("ekf") && regressed[0].contains("pos_mae_m"));
}

#[test]
fn check_fails_when_a_metric_is_better_than_its_baseline_by_more_than_the_tolerance() {
    let d = common::scratch("harness", "check-better");
    common::short_scenario(&d, "short", "scripted", 1.0);
    let b = d.join("accuracy.toml");
    std::fs::write(
        &b,
        "[[case]]\nscenario = \"short.toml\"\ndetector = \"oracle\"\nlocalizer = \"ekf\"\nseeds = 2\ntolerance = 0.1\npos_mae_m = 1.0\ntheta_mae_deg = 1.0\n",
    )
    .unwrap();
    ok(&check_with(&b, &["--update"]));
    let updated = std::fs::read_to_string(&b).unwrap();
    ok(&check_with(&b, &[]));
    // a baseline twice what the ekf measures: the measured value is "better" by 50 %
    let line = updated
        .lines()
        .find(|l| l.starts_with("pos_mae_m = "))
        .unwrap();
    let v: f64 = line["pos_mae_m = ".len()..].parse().unwrap();
    std::fs::write(
        &b,
        updated.replace(line, &format!("pos_mae_m = {}", v * 2.0)),
    )
    .unwrap();
    let o = check_with(&b, &[]);
    assert_eq!(o.status.code(), Some(1), "an unexplained improvement fails");
    let table = String::from_utf8_lossy(&o.stdout);
    let better: Vec<&str> = table.lines().filter(|l| l.contains("BETTER")).collect();
    assert_eq!(better.len(), 1, "{table}");
    assert!(better[0].contains("pos_mae_m"), "{table}");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("better than baseline")
            && err.contains("run fieldsim check --update to ratchet"),
        "{err}"
    );
    // within the tolerance on the better side still passes (0.95 of the baseline)
    std::fs::write(
        &b,
        updated.replace(line, &format!("pos_mae_m = {}", v / 0.95)),
    )
    .unwrap();
    ok(&check_with(&b, &[]));
}

#[test]
fn check_update_refuses_to_drop_a_metric_that_stopped_being_finite_unless_asked() {
    let d = common::scratch("harness", "check-drop");
    common::short_scenario(&d, "short", "scripted", 1.0);
    let b = d.join("accuracy.toml");
    // odometry never recovers from the kidnap: its recovery time has no finite value
    let both = "[[case]]\nscenario = \"short.toml\"\ndetector = \"oracle\"\nlocalizer = \"odometry\"\nseeds = 1\ntolerance = 0.1\npos_mae_m = 1.0\nrecovered_after_s = 1.0\n";
    std::fs::write(&b, both).unwrap();
    let o = check_with(&b, &["--update"]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("recovered_after_s") && err.contains("--drop-non-finite"),
        "{err}"
    );
    assert_eq!(std::fs::read_to_string(&b).unwrap(), both, "left unchanged");
    // asked explicitly: dropped, with a warning
    let o = check_with(&b, &["--update", "--drop-non-finite"]);
    ok(&o);
    assert!(String::from_utf8_lossy(&o.stderr).contains("dropped"));
    let text = std::fs::read_to_string(&b).unwrap();
    assert!(
        text.contains("pos_mae_m") && !text.contains("recovered_after_s"),
        "{text}"
    );
    ok(&check_with(&b, &[]));

    // a case whose only metric would be dropped: the result would be refused by check
    let only = "[[case]]\nscenario = \"short.toml\"\ndetector = \"oracle\"\nlocalizer = \"odometry\"\nseeds = 1\ntolerance = 0.1\nrecovered_after_s = 1.0\n";
    std::fs::write(&b, only).unwrap();
    let o = check_with(&b, &["--update", "--drop-non-finite"]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("guards no metric"), "{err}");
    assert_eq!(std::fs::read_to_string(&b).unwrap(), only, "left unchanged");
}

#[test]
fn check_refuses_a_malformed_baseline_with_its_line() {
    let d = common::scratch("harness", "check-bad");
    let b = d.join("bad.toml");
    std::fs::write(
        &b,
        "[[case]]\nscenario = \"kidnap-one\"\ndetector = \"oracle\"\nlocalizer = \"ekf\"\nseeds = 2\ntolerance = 0.1\npos_mae = 0.2\n",
    )
    .unwrap();
    let o = check_with(&b, &[]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains(&format!("{}:7", b.display())), "{err}");
    assert!(err.contains("pos_mae"), "{err}");
    std::fs::write(
        &b,
        "[[case]]\nscenario = \"kidnap-one\"\ndetector = \"oracle\"\nlocalizer = \"ekf\"\nseeds = 2\ntolerance = \"ten percent\"\npos_mae_m = 0.2\n",
    )
    .unwrap();
    let o = check_with(&b, &[]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains(&format!("{}:6", b.display())), "{err}");
}

/// compare.csv without its last column (`frames_per_s`, the only timing column).
fn csv_without_timing(dir: &Path) -> String {
    let text = std::fs::read_to_string(dir.join("compare.csv")).unwrap();
    text.lines()
        .map(|l| l.rsplit_once(',').unwrap().0)
        .collect::<Vec<_>>()
        .join("\n")
}

fn compare(scenarios: &Path, out: &Path, extra: &[&str]) -> Output {
    bin()
        .arg("compare")
        .arg(scenarios)
        .args([
            "-d", "oracle", "-l", "odometry", "-l", "ekf", "--seeds", "2",
        ])
        .args(extra)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

/// Two short scenarios, one scripted (one job feeds both localizers) and one closed-loop
/// (a job per localizer): 8 runs with two localizers and two seeds.
fn two_scenarios(d: &Path) -> PathBuf {
    let sc = d.join("scenarios");
    std::fs::create_dir_all(&sc).unwrap();
    common::short_scenario(&sc, "one", "scripted", 1.0);
    common::short_scenario(&sc, "two", "closed-loop", 1.0);
    sc
}

#[test]
fn compare_resumes_redoing_only_the_runs_without_a_summary() {
    let d = common::scratch("harness", "resume");
    let sc = two_scenarios(&d);
    let out = d.join("out");
    let o = compare(&sc, &out, &[]);
    ok(&o);
    assert!(
        !String::from_utf8_lossy(&o.stderr).contains("skipped"),
        "nothing to skip in a fresh directory"
    );
    let before = csv_without_timing(&out);
    let kept = out.join("two/oracle/ekf/seed-2/frames.csv");
    let kept_mtime = std::fs::metadata(&kept).unwrap().modified().unwrap();
    for run in ["one/oracle/ekf/seed-1", "two/oracle/odometry/seed-2"] {
        std::fs::remove_file(out.join(run).join("summary.json")).unwrap();
    }
    let o = compare(&sc, &out, &[]);
    ok(&o);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("skipped 6 of 8 runs"), "{err}");
    for run in ["one/oracle/ekf/seed-1", "two/oracle/odometry/seed-2"] {
        assert!(out.join(run).join("summary.json").is_file(), "{run} redone");
    }
    assert_eq!(
        std::fs::metadata(&kept).unwrap().modified().unwrap(),
        kept_mtime,
        "a stored run is not rewritten"
    );
    assert_eq!(csv_without_timing(&out), before);
    // another parameter is another configuration: those runs are redone
    let o = compare(&sc, &out, &["-p", "odometry.sigma_x_per_m=0.3"]);
    ok(&o);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("skipped 4 of 8 runs"), "{err}");
    // --fresh runs everything again
    let o = compare(&sc, &out, &["--fresh"]);
    ok(&o);
    assert!(!String::from_utf8_lossy(&o.stderr).contains("skipped"));
    assert_ne!(
        std::fs::metadata(&kept).unwrap().modified().unwrap(),
        kept_mtime
    );
}

#[test]
fn sharded_and_merged_equals_unsharded_and_conflicting_shards_are_refused() {
    let d = common::scratch("harness", "shard");
    let sc = two_scenarios(&d);
    let whole = d.join("whole");
    ok(&compare(&sc, &whole, &[]));
    let (s1, s2) = (d.join("s1"), d.join("s2"));
    ok(&compare(&sc, &s1, &["--shard", "1/2"]));
    ok(&compare(&sc, &s2, &["--shard", "2/2"]));
    // each shard ran part of the runs only
    let rows = |dir: &Path| csv_without_timing(dir).lines().count() - 1;
    assert!(rows(&s1) > 0 && rows(&s2) > 0);
    let merged = d.join("merged");
    let o = bin()
        .arg("merge")
        .args([&s1, &s2])
        .arg("--out")
        .arg(&merged)
        .output()
        .unwrap();
    ok(&o);
    assert_eq!(csv_without_timing(&merged), csv_without_timing(&whole));
    let detections = |dir: &Path| std::fs::read(dir.join("compare-detections.csv")).unwrap();
    assert_eq!(detections(&merged), detections(&whole));
    assert!(merged.join("compare.md").is_file() && merged.join("compare.json").is_file());

    // the same runs with other results (another initial EKF uncertainty) cannot be merged
    let other = d.join("other");
    ok(&compare(&sc, &other, &["-p", "ekf.start_sigma_xy_m=2.0"]));
    let o = bin()
        .arg("merge")
        .args([&s1, &other])
        .arg("--out")
        .arg(d.join("bad"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("different digests"), "{err}");
    // a bad shard argument is bad input
    let o = compare(&sc, &d.join("x"), &["--shard", "3/2"]);
    assert_eq!(o.status.code(), Some(2));
}

fn tum(path: &Path) -> Vec<[f64; 8]> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| {
            let v: Vec<f64> = l.split(' ').map(|x| x.parse().unwrap()).collect();
            v.try_into().unwrap()
        })
        .collect()
}

#[test]
fn tum_trajectories_reproduce_the_summary_rmse() {
    let d = common::scratch("harness", "tum");
    let sc = common::short_scenario(&d, "short", "scripted", 1.0);
    let out = d.join("out");
    ok(&bin()
        .args([
            "run",
            sc.to_str().unwrap(),
            "-l",
            "ekf",
            "--seed",
            "2",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap());
    let run = out.join("short/oracle/ekf/seed-2");
    let (gt, est) = (tum(&run.join("gt.tum")), tum(&run.join("est.tum")));
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(run.join("summary.json")).unwrap()).unwrap();
    assert_eq!(gt.len() as u64, s["frames"].as_u64().unwrap());
    assert_eq!(gt.len(), est.len());
    let mut sq = 0.0;
    for (g, e) in gt.iter().zip(&est) {
        assert_eq!(g[0], e[0], "one timestamp per frame in both files");
        for q in [g, e] {
            assert_eq!(
                (q[3], q[4], q[5]),
                (0.0, 0.0, 0.0),
                "planar: z = qx = qy = 0"
            );
            assert!(
                (q[6] * q[6] + q[7] * q[7] - 1.0).abs() < 1e-8,
                "unit quaternion"
            );
        }
        sq += (g[1] - e[1]).powi(2) + (g[2] - e[2]).powi(2);
    }
    let rmse = (sq / gt.len() as f64).sqrt();
    let want = s["pos_rmse_m"].as_f64().unwrap();
    assert!(rmse > 0.0 && (rmse - want).abs() < 1e-6, "{rmse} vs {want}");
    // the heading in the quaternion is the one frames.csv logs
    let frames = std::fs::read_to_string(run.join("frames.csv")).unwrap();
    let row: Vec<&str> = frames.lines().nth(10).unwrap().split(',').collect();
    let yaw_deg = 2.0 * libm::atan2(est[9][6], est[9][7]).to_degrees();
    let logged: f64 = row[7].parse().unwrap();
    let diff = (yaw_deg - logged + 540.0).rem_euclid(360.0) - 180.0;
    assert!(diff.abs() < 1e-4, "{yaw_deg} vs {logged}");
}

#[test]
fn compare_csv_does_not_depend_on_the_job_count_apart_from_timing() {
    let d = common::scratch("harness", "jobs");
    let sc = two_scenarios(&d);
    let (a, b) = (d.join("j1"), d.join("j2"));
    ok(&compare(&sc, &a, &["--jobs", "1"]));
    ok(&compare(&sc, &b, &["--jobs", "2"]));
    assert_eq!(csv_without_timing(&a), csv_without_timing(&b));
    // the detections table has no timing column: identical bytes
    let detections = |dir: &Path| std::fs::read(dir.join("compare-detections.csv")).unwrap();
    assert_eq!(detections(&a), detections(&b));
    assert!(
        detections(&a).len() > 300,
        "the oracle sees goals, posts and beacons"
    );
}

/// compare.csv's rows as maps from column name to value.
fn csv_rows(dir: &Path) -> Vec<Vec<(String, String)>> {
    let text = std::fs::read_to_string(dir.join("compare.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    lines
        .map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            assert_eq!(v.len(), header.len(), "{l}");
            header
                .iter()
                .cloned()
                .zip(v.into_iter().map(String::from))
                .collect()
        })
        .collect()
}

fn col<'a>(row: &'a [(String, String)], name: &str) -> &'a str {
    &row.iter().find(|(k, _)| k == name).unwrap().1
}

/// Runs the simulator, but panics in the job of run `scenario/detector/localizer/seed`.
struct FailOne(&'static str);

impl fieldsim::compare::Runner for FailOne {
    fn run(
        &self,
        req: &fieldsim::run::RunRequest<'_>,
        out: Option<&Path>,
    ) -> Vec<(
        String,
        Result<fieldsim::run::Summary, fieldsim::run::RunError>,
    )> {
        for l in req.localizers {
            let run = format!("{}/{}/{l}/{}", req.scenario.name, req.detector, req.seed);
            if run == self.0 {
                panic!("injected failure of run {run}");
            }
        }
        fieldsim::compare::Simulator.run(req, out)
    }
}

#[test]
fn a_failed_run_is_reported_with_its_message_while_the_rest_complete() {
    use clap::Parser as _;
    let d = common::scratch("harness", "failed");
    let sc = two_scenarios(&d);
    let out = d.join("out");
    // the closed-loop scenario's ekf run of seed 2 is its own job: only it panics
    let cli = fieldsim::cli::Cli::try_parse_from([
        "fieldsim",
        "compare",
        sc.to_str().unwrap(),
        "-d",
        "oracle",
        "-l",
        "odometry",
        "-l",
        "ekf",
        "--seeds",
        "2",
        "--out",
        out.to_str().unwrap(),
    ])
    .unwrap();
    let exit = fieldsim::cli::dispatch(cli, &FailOne("two/oracle/ekf/2")).unwrap();
    assert_eq!(exit, fieldsim::cli::Exit::Failed);
    assert_eq!(exit.code(), 1);
    let md = std::fs::read_to_string(out.join("compare.md")).unwrap();
    assert!(
        md.contains(
            "Failed runs:\n- two / oracle / ekf: panicked: injected failure of run two/oracle/ekf/2"
        ),
        "{md}"
    );
    assert_eq!(md.matches("\n- ").count(), 1, "one failed row: {md}");
    let rows = csv_rows(&out);
    assert_eq!(rows.len(), 4);
    for r in &rows {
        let failed = col(r, "scenario") == "two" && col(r, "localizer") == "ekf";
        assert_eq!(col(r, "failed"), if failed { "1" } else { "0" });
        assert_eq!(col(r, "seeds"), if failed { "1" } else { "2" });
        assert!(col(r, "pos_mae_m").parse::<f64>().unwrap().is_finite());
    }
    // the other seven runs completed and wrote their summaries; the failed one did not
    for (s, l, seed) in [("one", "ekf", 2), ("two", "odometry", 2), ("two", "ekf", 1)] {
        assert!(
            out.join(format!("{s}/oracle/{l}/seed-{seed}/summary.json"))
                .is_file()
        );
    }
    assert!(!out.join("two/oracle/ekf/seed-2/summary.json").exists());
    let manifest = std::fs::read_to_string(out.join("batch.json")).unwrap();
    assert_eq!(
        manifest.matches("injected failure").count(),
        1,
        "{manifest}"
    );

    // the shipped binary has no test hook: the old environment variable changes nothing
    let o = bin()
        .env("FIELDSIM_FAIL_RUN", "two/oracle/ekf/2")
        .arg("compare")
        .arg(&sc)
        .args([
            "-d", "oracle", "-l", "odometry", "-l", "ekf", "--seeds", "2", "--fresh", "--out",
        ])
        .arg(d.join("binary"))
        .output()
        .unwrap();
    ok(&o);
}

#[test]
fn versus_adds_paired_columns_before_the_timing_column_and_a_table() {
    let d = common::scratch("harness", "versus");
    let sc = common::short_scenario(&d, "short", "scripted", 1.0);
    let out = d.join("out");
    // ekf is not among the localizers: --versus adds it
    let o = bin()
        .arg("compare")
        .arg(&sc)
        .args([
            "-d", "oracle", "-l", "odometry", "--seeds", "3", "--versus", "ekf", "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    ok(&o);
    // stderr is a pipe here: the progress bar draws nothing (no cursor movement, no bar)
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !err.contains('\u{1b}') && !err.contains('\r') && !err.contains(" runs  "),
        "{err:?}"
    );
    let rows = csv_rows(&out);
    assert_eq!(rows.len(), 2);
    let header: Vec<&str> = rows[0].iter().map(|(k, _)| k.as_str()).collect();
    assert_eq!(header.last(), Some(&"frames_per_s"));
    let (odo, ekf) = (&rows[0], &rows[1]);
    assert_eq!(col(odo, "localizer"), "odometry");
    assert_eq!(col(odo, "versus"), "ekf");
    assert_eq!(col(odo, "d_pos_mae_pairs"), "3");
    assert_eq!(col(ekf, "d_pos_mae_pairs"), "0", "no pairs against itself");
    assert_eq!(col(ekf, "d_pos_mae_m"), "");
    // the mean paired difference is the difference of the seed means (all seeds paired)
    let num = |r: &[(String, String)], c: &str| col(r, c).parse::<f64>().unwrap();
    let want = num(odo, "pos_mae_m") - num(ekf, "pos_mae_m");
    assert!((num(odo, "d_pos_mae_m") - want).abs() < 2e-6, "{want}");
    assert!(num(odo, "d_pos_mae_lo_m") <= num(odo, "d_pos_mae_m"));
    assert!(num(odo, "d_pos_mae_m") <= num(odo, "d_pos_mae_hi_m"));
    let md = std::fs::read_to_string(out.join("compare.md")).unwrap();
    assert!(md.contains("Paired differences against `ekf`"), "{md}");
    assert!(md.contains("| short | oracle | odometry | "), "{md}");
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("compare.json")).unwrap()).unwrap();
    assert_eq!(json[0]["versus"]["pos_mae_m"]["pairs"], 3);
}

#[test]
fn check_digests_names_every_changed_new_and_missing_run_and_update_rewrites_the_table() {
    let d = common::scratch("harness", "digests");
    common::short_scenario(&d, "short", "scripted", 1.0);
    common::short_scenario(&d, "loop", "closed-loop", 1.0);
    let f = d.join("digests.toml");
    let head = "# test digests\n[[set]]\ndetector = \"oracle\"\nscenarios = [\"short.toml\", \"loop.toml\"]\nlocalizers = [\"odometry\", \"ekf\"]\nseeds = 2\n";
    std::fs::write(&f, head).unwrap();
    let digests = |extra: &[&str]| {
        bin()
            .arg("check")
            .arg("--digests")
            .arg(&f)
            .args(extra)
            .output()
            .unwrap()
    };
    // a file without digests: every run is new
    let o = digests(&[]);
    assert_eq!(o.status.code(), Some(1));
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(out.matches("NEW ").count(), 8, "{out}");
    ok(&digests(&["--update"]));
    let text = std::fs::read_to_string(&f).unwrap();
    assert!(text.starts_with(head), "the sets are kept: {text}");
    assert_eq!(text.matches("/seed-").count(), 8, "{text}");
    // the recorded digests are the run directories' digests
    let run_out = d.join("run");
    ok(&bin()
        .args([
            "run",
            d.join("short.toml").to_str().unwrap(),
            "-l",
            "ekf",
            "--seed",
            "2",
            "--out",
        ])
        .arg(&run_out)
        .output()
        .unwrap());
    let s: serde_json::Value = serde_json::from_slice(
        &std::fs::read(run_out.join("short/oracle/ekf/seed-2/summary.json")).unwrap(),
    )
    .unwrap();
    let digest = s["digest"].as_str().unwrap();
    assert!(
        text.contains(&format!("\"short/oracle/ekf/seed-2\" = \"{digest}\"")),
        "{text}"
    );
    let o = digests(&[]);
    ok(&o);
    assert!(
        o.stdout.is_empty(),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("8 of 8 runs with their recorded digest"));

    // one digest changed, one run no longer recorded, one recorded run no longer run
    let other = "0".repeat(64);
    let tampered = text
        .replace(digest, &other)
        .lines()
        .filter(|l| !l.starts_with("\"loop/oracle/odometry/seed-1\""))
        .map(|l| format!("{l}\n"))
        .collect::<String>()
        + &format!("\"gone/oracle/ekf/seed-1\" = \"{other}\"\n");
    std::fs::write(&f, &tampered).unwrap();
    let o = digests(&[]);
    assert_eq!(o.status.code(), Some(1));
    let out = String::from_utf8_lossy(&o.stdout);
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 3, "{out}");
    assert!(
        lines[0].starts_with("CHANGED  short/oracle/ekf/seed-2  000000000000 -> "),
        "{out}"
    );
    assert!(
        lines[1].starts_with("NEW      loop/oracle/odometry/seed-1 "),
        "{out}"
    );
    assert!(
        lines[2].starts_with("MISSING  gone/oracle/ekf/seed-1 "),
        "{out}"
    );
    ok(&digests(&["--update"]));
    assert_eq!(std::fs::read_to_string(&f).unwrap(), text);

    // bad input is exit 2 with the line and key, before anything runs
    std::fs::write(&f, head.replace("\"ekf\"", "\"kalmann\"")).unwrap();
    let o = digests(&[]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(&format!("{}:5: key `set[0].localizers`", f.display())),
        "{err}"
    );
    // --digests and --baseline are two different checks
    let o = digests(&["--baseline", "x.toml"]);
    assert_eq!(o.status.code(), Some(2));
}

/// A kidnap that puts the robot down where its localizer already believes it to be
/// (here 5 cm away, for dead reckoning that is centimetres off) tests no recovery: it is
/// not `displaced`, and `compare` counts it apart; a kidnap across the field is.
#[test]
fn a_kidnap_onto_the_estimate_is_not_scored_as_a_recovery() {
    let d = common::scratch("harness", "displaced");
    let sc = d.join("nudge.toml");
    std::fs::write(
        &sc,
        r#"description = "test: a nudge, then a kidnap across the field"
field = "four-legged-2007"
duration_s = 7.0

[start]
x_m = -1.0
y_m = 0.0

[tour]
looping = true
waypoints = [ { x_m = 1.0, y_m = 0.5 }, { x_m = -1.0, y_m = -0.5 } ]

[[events]]
at_s = 1.0
kind = "kidnap"
by = { x_m = 0.05 }

[[events]]
at_s = 4.0
kind = "kidnap"
to = { x_m = 1.5, y_m = -1.0, theta_deg = 180 }
"#,
    )
    .unwrap();
    let out = d.join("out");
    ok(&bin()
        .args([
            "compare",
            sc.to_str().unwrap(),
            "-d",
            "oracle",
            "-l",
            "odometry",
        ])
        .args(["--seeds", "1", "--out"])
        .arg(&out)
        .output()
        .unwrap());
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("nudge/oracle/odometry/seed-1/summary.json")).unwrap(),
    )
    .unwrap();
    let kidnaps = summary["kidnaps"].as_array().unwrap();
    assert_eq!(kidnaps.len(), 2, "{summary}");
    // the nudge: dead reckoning stays within 0.3 m and 15° of the truth, so it "recovers"
    // at once, but that is no recovery
    assert_eq!(kidnaps[0]["displaced"], false, "{summary}");
    assert!(kidnaps[0]["recovered_after_s"].is_number(), "{summary}");
    // across the field: dead reckoning never comes back
    assert_eq!(kidnaps[1]["displaced"], true, "{summary}");
    assert!(kidnaps[1]["recovered_after_s"].is_null(), "{summary}");
    let csv = std::fs::read_to_string(out.join("compare.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let row: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |c: &str| row[header.iter().position(|h| *h == c).unwrap()];
    assert_eq!(
        (
            col("kidnaps"),
            col("recovered"),
            col("kidnaps_not_displaced")
        ),
        ("1", "0", "1"),
        "{csv}"
    );
    let md = std::fs::read_to_string(out.join("compare.md")).unwrap();
    assert!(md.contains("| 0/1 (+1 on its estimate) |"), "{md}");
}
