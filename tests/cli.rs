//! End-to-end tests of the `fieldsim` binary: the contracts users and CI rely on (run
//! directory layout and columns, summary keys, digest, determinism across seeds and job
//! counts, exit statuses and error messages, PNG output).

mod common;

use common::{bin, ok, scratch};
use std::path::Path;

fn summary(dir: &Path, scenario: &str, localizer: &str, seed: u64) -> serde_json::Value {
    let p = dir
        .join(scenario)
        .join("oracle")
        .join(localizer)
        .join(format!("seed-{seed}"))
        .join("summary.json");
    serde_json::from_slice(&std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display())))
        .unwrap()
}

#[test]
fn run_writes_the_contracted_files_and_columns() {
    let d = common::scratch("e2e", "contract");
    let sc = common::short_scenario(&d, "short", "scripted", 1.5);
    let out = d.join("out");
    ok(&bin()
        .args(["run", sc.to_str().unwrap(), "--seed", "7", "--out"])
        .arg(&out)
        .output()
        .unwrap());
    let run = out.join("short/oracle/odometry/seed-7");
    let frames = std::fs::read_to_string(run.join("frames.csv")).unwrap();
    let mut lines = frames.lines();
    assert_eq!(
        lines.next().unwrap(),
        "frame,t_s,gt_x_m,gt_y_m,gt_theta_deg,est_x_m,est_y_m,est_theta_deg,pos_err_m,theta_err_deg,quality,percepts,event,mirror_err_m"
    );
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 90, "3 s at 30 Hz");
    assert!(
        rows.iter()
            .filter(|r| r.split(',').nth(12) == Some("kidnap"))
            .count()
            == 1,
        "the kidnap is logged on exactly one frame"
    );
    let det = std::fs::read_to_string(run.join("detections.csv")).unwrap();
    // the contract's columns first, in order; `class` and `status` appended
    assert!(det.starts_with(
        "frame,object,est_dist_m,true_dist_m,est_bearing_deg,true_bearing_deg,fitness,visible_frac,class,status\n"
    ));
    let mut statuses = Vec::new();
    for row in det.lines().skip(1) {
        let v: Vec<&str> = row.split(',').collect();
        assert_eq!(v.len(), 10, "{row}");
        let frac: f64 = v[7].parse().unwrap();
        assert!((0.0..=1.0).contains(&frac), "{row}");
        match v[9] {
            // a hit is of an object of which something is in view
            "hit" => assert!(frac > 0.0 && !v[2].is_empty() && !v[3].is_empty(), "{row}"),
            // a missed object is partly visible and has no estimate
            "missed" => assert!(frac > 0.0 && v[2].is_empty() && v[6].is_empty(), "{row}"),
            "false" => {}
            other => panic!("status `{other}`: {row}"),
        }
        if !statuses.contains(&v[9]) {
            statuses.push(v[9]);
        }
    }
    // the oracle drops 10 % of visible objects: a 3 s tour has hits and misses
    assert!(
        statuses.contains(&"hit") && statuses.contains(&"missed"),
        "{det}"
    );
    let s = summary(&out, "short", "odometry", 7);
    for key in [
        "scenario",
        "localizer",
        "detector",
        "seed",
        "frames",
        "pos_mae_m",
        "pos_std_m",
        "pos_rmse_m",
        "pos_p95_m",
        "theta_mae_deg",
        "theta_std_deg",
        "kidnaps",
        "frames_per_s",
        "digest",
    ] {
        assert!(s.get(key).is_some(), "summary.json lacks `{key}`: {s}");
    }
    assert_eq!(s["frames"], 90);
    assert_eq!(s["kidnaps"].as_array().unwrap().len(), 1);
    assert!((s["kidnaps"][0]["at_s"].as_f64().unwrap() - 1.5).abs() < 0.05);
    // odometry cannot know about the kidnap: it never recovers
    assert!(s["kidnaps"][0]["recovered_after_s"].is_null());
    // the digest is the SHA-256 of frames.csv
    let digest = fieldsim::sha256::hex(frames.as_bytes());
    assert_eq!(s["digest"], digest.as_str());
    assert!(s["frames_per_s"].as_f64().unwrap() > 0.0);
}

#[test]
fn same_seed_same_digest_other_seed_other_digest() {
    let d = common::scratch("e2e", "seeds");
    let sc = common::short_scenario(&d, "short", "scripted", 1.5);
    let digest = |seed: &str, out: &str| {
        let out = d.join(out);
        ok(&bin()
            .args(["run", sc.to_str().unwrap(), "--seed", seed, "--out"])
            .arg(&out)
            .output()
            .unwrap());
        summary(&out, "short", "odometry", seed.parse().unwrap())["digest"]
            .as_str()
            .unwrap()
            .to_string()
    };
    let a = digest("3", "a");
    let b = digest("3", "b");
    let c = digest("4", "c");
    assert_eq!(
        a, b,
        "same scenario + seed + build must give the same digest"
    );
    assert_ne!(a, c, "another seed must give another noise stream");
}

#[test]
fn compare_digests_do_not_depend_on_the_job_count() {
    let d = common::scratch("e2e", "jobs");
    common::short_scenario(&d, "one", "scripted", 1.5);
    common::short_scenario(&d, "two", "closed-loop", 1.5);
    let mut digests = Vec::new();
    for jobs in ["1", "2"] {
        let out = d.join(format!("out-{jobs}"));
        let o = bin()
            .args([
                "compare",
                d.to_str().unwrap(),
                "-d",
                "oracle",
                "--seeds",
                "2",
                "--jobs",
                jobs,
                "--out",
            ])
            .arg(&out)
            .output()
            .unwrap();
        ok(&o);
        let table = String::from_utf8_lossy(&o.stdout);
        assert!(table.contains("| one | oracle | odometry |"), "{table}");
        assert!(out.join("compare.md").is_file() && out.join("compare.json").is_file());
        let mut ds = Vec::new();
        for sc in ["one", "two"] {
            for seed in 1..=2 {
                ds.push(summary(&out, sc, "odometry", seed)["digest"].to_string());
            }
        }
        digests.push(ds);
    }
    assert_eq!(digests[0], digests[1]);
}

#[test]
fn unknown_localizer_and_detector_list_the_known_names() {
    let o = bin()
        .args(["run", "nominal-four-legged-2007", "--localizer", "kalmann"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("kalmann") && err.contains("odometry"), "{err}");
    let o = bin()
        .args(["run", "nominal-four-legged-2007", "--detector", "eyes"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("eyes") && err.contains("oracle"), "{err}");
}

#[test]
fn a_bad_command_line_parameter_is_refused_before_any_run_and_nothing_is_written() {
    let dir = scratch("cli", "bad-param");
    for (args, expect) in [
        (
            vec![
                "run",
                "nominal-four-legged-2007",
                "-l",
                "mcl",
                "-p",
                "mcl.particles=0",
            ],
            "allowed 1 ..= ",
        ),
        (
            vec![
                "compare",
                "nominal-four-legged-2007",
                "-l",
                "mcl",
                "-p",
                "mlc.particles=10",
            ],
            "mlc",
        ),
        (
            vec![
                "compare",
                "nominal-four-legged-2007",
                "-p",
                "scanlines.calibration=dynamic",
            ],
            "static, auto",
        ),
        (
            vec![
                "run",
                "nominal-four-legged-2007",
                "-l",
                "ekf",
                "-p",
                "ekf.odom_sigma_per_m=0.1",
            ],
            "-p ekf.odom_sigma_per_m=0.1: parameter `odom_sigma_per_m` of ekf was renamed to \
             `sigma_x_per_m` and `sigma_y_per_m`",
        ),
        (
            vec![
                "compare",
                "nominal-four-legged-2007",
                "-l",
                "mcl",
                "-p",
                "mcl.motion_sigma_m=0.01",
            ],
            "renamed to `sigma_x_floor_m` and `sigma_y_floor_m`",
        ),
    ] {
        let out = dir.join("out");
        let o = bin().args(&args).arg("--out").arg(&out).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(expect), "{args:?}: {err}");
        assert!(!out.exists(), "{args:?} wrote {}", out.display());
    }
}

#[test]
fn a_bad_scenario_is_refused_with_its_path_and_line_and_nothing_is_written() {
    let d = common::scratch("e2e", "bad");
    let p = d.join("bad.toml");
    std::fs::write(
        &p,
        "field = \"four-legged-2007\"\nduration_s = 3.0\n[start]\nx_m = 9.0\ny_m = 0.0\n[tour]\nwaypoints = [ { x_m = 1.0, y_m = 0.5 } ]\n",
    )
    .unwrap();
    let out = d.join("out");
    let o = bin()
        .args(["run", p.to_str().unwrap(), "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains(&format!("{}:4", p.display())), "{err}");
    assert!(err.contains("x_m"), "{err}");
    assert!(
        !out.exists(),
        "nothing may be written for a refused scenario"
    );
}

#[test]
fn render_false_with_a_camera_detector_exits_2_naming_the_key_and_the_detector() {
    let d = common::scratch("e2e", "render-false");
    let p = d.join("blind.toml");
    std::fs::write(
        &p,
        "duration_s = 1.0\nrender = false\n[start]\nx_m = 0.0\ny_m = 0.0\n[tour]\nwaypoints = [ { x_m = 1.0, y_m = 0.5 } ]\n",
    )
    .unwrap();
    let out = d.join("out");
    for args in [
        vec!["run", "-d", "scanlines"],
        vec![
            "compare",
            "-d",
            "oracle",
            "-d",
            "ga-cellular",
            "-l",
            "odometry",
        ],
    ] {
        let o = bin()
            .args(&args)
            .arg(&p)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains(&format!("{}:2: key `render`", p.display())),
            "{err}"
        );
        assert!(err.contains("needs rendered frames"), "{err}");
        assert!(!out.exists(), "nothing may be written for a refused batch");
    }
    // with the oracle alone it runs
    common::ok(
        &bin()
            .args(["run", "-d", "oracle"])
            .arg(&p)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap(),
    );
}

#[test]
fn render_writes_camera_and_top_view_pngs() {
    let d = common::scratch("e2e", "render");
    let sc = common::short_scenario(&d, "short", "scripted", 1.5);
    for (view, w, h) in [("camera", 208, 160), ("top", 0, 0)] {
        let png = d.join(format!("{view}.png"));
        ok(&bin()
            .args([
                "render",
                sc.to_str().unwrap(),
                "--at",
                "1.0",
                "--view",
                view,
                "--out",
            ])
            .arg(&png)
            .output()
            .unwrap());
        let bytes = std::fs::read(&png).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        let width = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
        let height = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
        if w > 0 {
            assert_eq!(
                (width, height),
                (w, h),
                "the camera view is the frame itself"
            );
        } else {
            assert!(width > 100 && height > 100);
        }
    }
    let o = bin()
        .args(["render", sc.to_str().unwrap(), "--at", "99", "--out"])
        .arg(d.join("x.png"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "a time past the end is refused");
}

#[test]
fn list_names_presets_localizers_detectors_and_the_suite() {
    let o = bin().arg("list").output().unwrap();
    ok(&o);
    let s = String::from_utf8_lossy(&o.stdout);
    for needle in [
        "four-legged-2007",
        "spl-2008",
        "spl-2020",
        "aibo-ers7",
        "nao-v3",
        "nao-v6",
        "odometry",
        "oracle",
        "nominal-four-legged-2007",
    ] {
        assert!(s.contains(needle), "`list` lacks {needle}:\n{s}");
    }
}

#[test]
fn params_lists_a_components_keys_and_refuses_an_unknown_name() {
    let o = bin().args(["params", "mcl-restarts"]).output().unwrap();
    ok(&o);
    let s = String::from_utf8_lossy(&o.stdout);
    for needle in [
        "particles",
        "integer (default 1000; allowed 1 <= x <= 1000000)",
        "restart_radius_max_m",
        "restart_radius_min_m <= x <= 100",
        "sigma_theta_deg_per_m",
        "deg/m",
    ] {
        assert!(
            s.contains(needle),
            "`params mcl-restarts` lacks {needle}:\n{s}"
        );
    }
    let o = bin().args(["params", "oracle"]).output().unwrap();
    ok(&o);
    assert!(String::from_utf8_lossy(&o.stdout).contains("[oracle]"));
    let o = bin().args(["params", "mlc"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("localizers are odometry"));
    let o = bin().arg("params").output().unwrap();
    ok(&o);
    let s = String::from_utf8_lossy(&o.stdout);
    assert!(s.contains("ukf-mht (localizer)") && s.contains("ga-cellular (detector)"));
}

/// A command whose stdout is a pipe nobody reads (closed before the command starts), as
/// `fieldsim ... | head -0` or `| :` after the reader has gone.
fn with_closed_stdout(mut c: std::process::Command) -> std::process::Output {
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    c.stdout(writer).stderr(std::process::Stdio::piped());
    c.output().unwrap()
}

#[test]
fn a_closed_stdout_ends_printing_quietly_with_every_file_written() {
    let d = scratch("cli", "closed-stdout");
    let sc = common::short_scenario(&d, "short", "scripted", 1.5);
    let quiet = |o: &std::process::Output, what: &str| {
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(0), "{what}: {err}");
        assert!(
            !err.contains("panicked") && !err.contains("error"),
            "{what}: {err}"
        );
    };
    // run: every localizer's directory is written, though the first print already fails
    let out = d.join("run");
    let mut c = bin();
    c.args([
        "run",
        sc.to_str().unwrap(),
        "-l",
        "odometry",
        "-l",
        "ekf",
        "-l",
        "markov",
        "--out",
    ])
    .arg(&out);
    quiet(&with_closed_stdout(c), "run");
    for l in ["odometry", "ekf", "markov"] {
        assert!(
            out.join(format!("short/oracle/{l}/seed-1/summary.json"))
                .is_file(),
            "{l} not written"
        );
    }
    let mut c = bin();
    c.arg("list");
    let o = with_closed_stdout(c);
    quiet(&o, "list");
    assert!(
        o.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let mut c = bin();
    c.args(["params", "mcl"]);
    quiet(&with_closed_stdout(c), "params");
    let out = d.join("compare");
    let mut c = bin();
    c.args([
        "compare",
        sc.to_str().unwrap(),
        "-d",
        "oracle",
        "-l",
        "ekf",
        "--seeds",
        "1",
        "--out",
    ])
    .arg(&out);
    quiet(&with_closed_stdout(c), "compare");
    assert!(out.join("compare.md").is_file() && out.join("batch.json").is_file());
    // check --update: the baseline is written although the table cannot be printed
    let b = d.join("accuracy.toml");
    std::fs::write(
        &b,
        "[[case]]\nscenario = \"short.toml\"\ndetector = \"oracle\"\nlocalizer = \"ekf\"\nseeds = 1\ntolerance = 0.1\npos_mae_m = 100.0\n",
    )
    .unwrap();
    let mut c = bin();
    c.args(["check", "--update", "--baseline"]).arg(&b);
    quiet(&with_closed_stdout(c), "check --update");
    assert!(
        !std::fs::read_to_string(&b).unwrap().contains("100.0"),
        "not updated"
    );
    // usage text to a closed pipe
    let mut c = bin();
    c.arg("--help");
    quiet(&with_closed_stdout(c), "--help");
}

#[test]
fn a_full_stdout_is_an_error_on_stderr_after_every_file_is_written() {
    let full = Path::new("/dev/full");
    if !full.exists() {
        eprintln!("SKIPPED: no /dev/full on this machine");
        return;
    }
    let d = scratch("cli", "full-stdout");
    let sc = common::short_scenario(&d, "short", "scripted", 1.5);
    let out = d.join("run");
    let o = bin()
        .args([
            "run",
            sc.to_str().unwrap(),
            "-l",
            "odometry",
            "-l",
            "ekf",
            "--out",
        ])
        .arg(&out)
        .stdout(std::fs::OpenOptions::new().write(true).open(full).unwrap())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(
        err.contains("writing to stdout") && err.contains("No space left"),
        "{err}"
    );
    for l in ["odometry", "ekf"] {
        assert!(
            out.join(format!("short/oracle/{l}/seed-1/summary.json"))
                .is_file()
        );
    }
}

/// Special files at an output path: a FIFO, a symlink to a file elsewhere, and (when this
/// user may make one) the character device /dev/full's numbers. Returns each with its name.
fn special_files(dir: &Path) -> Vec<(std::path::PathBuf, &'static str)> {
    let mut out = Vec::new();
    let fifo = dir.join("fifo.png");
    if std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .is_ok_and(|s| s.success())
    {
        out.push((fifo, "fifo"));
    }
    let target = dir.join("elsewhere.png");
    std::fs::write(&target, b"precious").unwrap();
    let link = dir.join("link.png");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    out.push((link, "symlink"));
    let dev = dir.join("device.png");
    if std::process::Command::new("mknod")
        .arg(&dev)
        .args(["c", "1", "7"])
        .stderr(std::process::Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
    {
        out.push((dev, "device"));
    }
    out
}

#[test]
fn an_output_path_that_is_not_a_regular_file_is_never_replaced() {
    use std::os::unix::fs::FileTypeExt as _;
    let d = scratch("cli", "special-out");
    let sc = common::short_scenario(&d, "short", "scripted", 1.5);
    let kind = |p: &Path| {
        let t = std::fs::symlink_metadata(p).unwrap().file_type();
        (t.is_fifo(), t.is_symlink(), t.is_char_device(), t.is_file())
    };
    let specials = special_files(&d);
    assert!(!specials.is_empty());
    for (p, what) in &specials {
        let before = kind(p);
        let o = bin()
            .args(["render", sc.to_str().unwrap(), "--at", "1", "--out"])
            .arg(p)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{what}: {err}");
        assert!(err.contains("not a regular file"), "{what}: {err}");
        assert_eq!(kind(p), before, "{what} was replaced");
    }
    assert_eq!(std::fs::read(d.join("elsewhere.png")).unwrap(), b"precious");
    // a comparison's table, and a run's log
    let out = d.join("compare");
    std::fs::create_dir_all(&out).unwrap();
    std::os::unix::fs::symlink(d.join("elsewhere.png"), out.join("compare.md")).unwrap();
    let o = bin()
        .args([
            "compare",
            sc.to_str().unwrap(),
            "-d",
            "oracle",
            "-l",
            "ekf",
            "--seeds",
            "1",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("compare.md") && err.contains("not a regular file"),
        "{err}"
    );
    assert!(
        std::fs::symlink_metadata(out.join("compare.md"))
            .unwrap()
            .file_type()
            .is_symlink()
    );
    let out = d.join("run");
    let run_dir = out.join("short/oracle/odometry/seed-1");
    std::fs::create_dir_all(&run_dir).unwrap();
    std::os::unix::fs::symlink(d.join("elsewhere.png"), run_dir.join("gt.tum")).unwrap();
    let o = bin()
        .args(["run", sc.to_str().unwrap(), "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("gt.tum") && err.contains("not a regular file"),
        "{err}"
    );
    assert_eq!(std::fs::read(d.join("elsewhere.png")).unwrap(), b"precious");
}

/// Runs the binary under a 1 GiB address-space limit (`ulimit -v`), so a command that
/// would allocate for an absurd size fails instead of taking the machine's memory.
fn bin_limited(args: &[&str]) -> std::process::Output {
    let mut c = std::process::Command::new("sh");
    c.arg("-c")
        .arg("ulimit -v 1048576 && exec \"$0\" \"$@\"")
        .arg(env!("CARGO_BIN_EXE_fieldsim"))
        .args(args);
    c.output().unwrap()
}

#[test]
fn absurd_seed_job_and_run_counts_are_refused_before_anything_runs() {
    let d = scratch("cli", "sizes");
    let out = d.join("out");
    let o = out.to_str().unwrap();
    let cases: &[(&[&str], &str)] = &[
        (
            &["compare", "--seeds", "1000000000", "--out", o],
            "error: --seeds 1000000000: allowed 1 ..= 100000 seeds in one batch",
        ),
        (
            &["compare", "--seeds", "0", "--out", o],
            "error: --seeds 0: allowed 1 ..= 100000 seeds in one batch",
        ),
        (
            &["compare", "--jobs", "0", "--out", o],
            "error: --jobs 0: allowed 1 ..= 1024 parallel runs",
        ),
        (
            &["compare", "-j", "5000", "--out", o],
            "error: --jobs 5000: allowed 1 ..= 1024 parallel runs",
        ),
        (
            // 18 scenarios × 7 localizers × 100 000 seeds
            &["compare", "-d", "oracle", "--seeds", "100000", "--out", o],
            "= 12600000 runs: allowed at most 100000 in one batch; split it with --shard I/N (N >= 126)",
        ),
        (&["check", "--jobs", "0"], "error: --jobs 0: allowed"),
        (
            &["check", "--digests", "--jobs", "0"],
            "error: --jobs 0: allowed",
        ),
    ];
    for (args, says) in cases {
        let r = bin_limited(args);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
        assert!(!out.exists(), "{args:?} wrote {}", out.display());
    }
    // a baseline and a digest file with a huge seed count: path, line and key
    let baseline = d.join("b.toml");
    std::fs::write(
        &baseline,
        "[[case]]\nscenario = \"kidnap-one\"\ndetector = \"oracle\"\nlocalizer = \"ekf\"\nseeds = 1000000000\ntolerance = 0.1\npos_mae_m = 0.2\n",
    )
    .unwrap();
    let digests = d.join("d.toml");
    std::fs::write(
        &digests,
        "[[set]]\ndetector = \"oracle\"\nscenarios = \"suite\"\nlocalizers = \"all\"\nseeds = 1000000000\n\n[digests]\n",
    )
    .unwrap();
    for (args, says) in [
        (
            vec!["check", "--baseline", baseline.to_str().unwrap()],
            format!(
                "{}:5: key `case[0].seeds`: 1000000000 seeds: allowed 1 ..= 100000",
                baseline.display()
            ),
        ),
        (
            vec!["check", "--digests", digests.to_str().unwrap()],
            format!(
                "{}:5: key `set[0].seeds`: 1000000000 seeds: allowed 1 ..= 100000",
                digests.display()
            ),
        ),
    ] {
        let r = bin_limited(&args);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(&says), "{args:?}: {err}");
    }
}

#[test]
fn a_second_fieldsim_into_a_locked_output_directory_exits_2_naming_the_holder() {
    let d = scratch("cli", "lock");
    let sc = common::short_scenario(&d, "short", "scripted", 1.0);
    let out = d.join("out");
    let shard = d.join("shard");
    let o = out.to_str().unwrap();
    let compare = |dir: &str| {
        bin()
            .args([
                "compare",
                sc.to_str().unwrap(),
                "-d",
                "oracle",
                "-l",
                "odometry",
            ])
            .args(["--seeds", "1", "--out", dir])
            .output()
            .unwrap()
    };
    ok(&compare(shard.to_str().unwrap()));
    let held = fieldsim::output::lock_dir(&out).unwrap();
    let holder = format!("pid {}: ", std::process::id());
    let run = bin()
        .args(["run", sc.to_str().unwrap(), "-l", "odometry", "--out", o])
        .output()
        .unwrap();
    let merge = bin()
        .args(["merge", shard.to_str().unwrap(), "--out", o])
        .output()
        .unwrap();
    for (what, r) in [("compare", compare(o)), ("run", run), ("merge", merge)] {
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{what}: {err}");
        assert!(
            err.contains(&format!(
                "{o} is being written by another fieldsim ({holder}"
            )) && err.contains("wait for it to finish, or choose another --out"),
            "{what}: {err}"
        );
        let written: Vec<_> = std::fs::read_dir(&out)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(
            written,
            [".fieldsim.lock"],
            "{what} wrote into the locked directory"
        );
    }
    drop(held);
    // the lock file stays behind, and blocks no one. A child that another test thread of
    // this process forked while `held` was open shares its open file description (and so
    // its lock) until that child's exec closes it (close-on-exec): on a loaded machine
    // that can outlast the drop, so a refusal naming this very process is waited out
    // (for at most 30 s); any other outcome counts at once.
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(30);
    let last = loop {
        let r = compare(o);
        let err = String::from_utf8_lossy(&r.stderr);
        let ours = r.status.code() == Some(2) && err.contains(&format!("({holder}"));
        if !ours || std::time::Instant::now() > deadline {
            break r;
        }
        std::thread::sleep(std::time::Duration::from_millis(200));
    };
    ok(&last);
    assert!(out.join("compare.md").is_file() && out.join(".fieldsim.lock").is_file());
}

#[test]
fn an_output_directory_that_cannot_be_created_is_refused_before_anything_runs() {
    let d = scratch("cli", "unwritable");
    let sc = common::short_scenario(&d, "short", "scripted", 1.0);
    std::fs::write(d.join("file"), "").unwrap();
    let out = d.join("file").join("out");
    let r = bin()
        .args([
            "compare",
            sc.to_str().unwrap(),
            "-d",
            "oracle",
            "-l",
            "odometry",
        ])
        .args(["--seeds", "1", "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{err}");
    assert!(
        err.contains(&format!(
            "error: locking the output directory {}",
            out.display()
        )),
        "{err}"
    );
    // refused before the batch: no run was simulated or summarised
    assert!(!err.contains("runs ("), "{err}");
}

#[test]
fn resume_reruns_a_stored_run_whose_files_are_missing_or_whose_frames_are_not_of_its_digest() {
    let d = scratch("cli", "resume-damaged");
    let sc = common::short_scenario(&d, "short", "scripted", 1.0);
    let out = d.join("out");
    let compare = || {
        bin()
            .args([
                "compare",
                sc.to_str().unwrap(),
                "-d",
                "oracle",
                "-l",
                "odometry",
            ])
            .args(["-l", "ekf", "--seeds", "2", "--out", out.to_str().unwrap()])
            .output()
            .unwrap()
    };
    ok(&compare());
    let run = |l: &str, seed: u64| fieldsim::output::run_dir(&out, "short", "oracle", l, seed);
    let frames = run("odometry", 1).join("frames.csv");
    let est = run("ekf", 2).join("est.tum");
    let frames_before = std::fs::read(&frames).unwrap();
    let est_before = std::fs::read(&est).unwrap();
    // frames.csv truncated to 0 bytes (summary.json intact), est.tum gone
    std::fs::write(&frames, "").unwrap();
    std::fs::remove_file(&est).unwrap();
    let r = compare();
    ok(&r);
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        err.contains(&format!(
            "ran {} again: its frames.csv has digest e3b0c44298fc…, not the",
            run("odometry", 1).display()
        )),
        "{err}"
    );
    assert!(
        err.contains(&format!(
            "ran {} again: its est.tum is missing",
            run("ekf", 2).display()
        )),
        "{err}"
    );
    assert!(err.contains("skipped 2 of 4 runs"), "{err}");
    assert_eq!(std::fs::read(&frames).unwrap(), frames_before);
    assert_eq!(std::fs::read(&est).unwrap(), est_before);
    // whole again: everything reused, nothing said
    let r = compare();
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        err.contains("skipped 4 of 4 runs") && !err.contains("again"),
        "{err}"
    );
}

#[test]
fn render_refuses_an_output_name_whose_extension_is_not_png() {
    let d = scratch("cli", "render-ext");
    for name in ["x.jpg", "x", "x.png.gif"] {
        let out = d.join(name);
        let r = bin()
            .args([
                "render",
                "kidnap-one",
                "--at",
                "1",
                "--out",
                out.to_str().unwrap(),
            ])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{name}: {err}");
        assert!(
            err.contains("render writes PNG only; name the file *.png"),
            "{err}"
        );
        assert!(!out.exists(), "{name} written");
    }
    ok(&bin()
        .args(["render", "kidnap-one", "--at", "1", "--out"])
        .arg(d.join("x.PNG"))
        .output()
        .unwrap());
}

#[test]
fn directory_scans_skip_dot_files_and_a_file_named_twice_is_said_to_be() {
    let d = scratch("cli", "scan");
    let sc = common::short_scenario(&d, "short", "scripted", 1.0);
    // an editor's lock link to nowhere, and a hidden file that is no scenario
    std::os::unix::fs::symlink("nobody@host.1234", d.join(".#short.toml")).unwrap();
    std::fs::write(d.join(".hidden.toml"), "not toml at all [").unwrap();
    let out = d.join("out");
    ok(&bin()
        .args([
            "compare",
            d.to_str().unwrap(),
            "-d",
            "oracle",
            "-l",
            "odometry",
        ])
        .args(["--seeds", "1", "--out", out.to_str().unwrap()])
        .output()
        .unwrap());
    let r = bin()
        .args([
            "compare",
            sc.to_str().unwrap(),
            d.to_str().unwrap(),
            "-d",
            "oracle",
        ])
        .args(["--seeds", "1", "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&format!(
            "named twice (also as {}); name each scenario once",
            sc.display()
        )),
        "{err}"
    );
}
