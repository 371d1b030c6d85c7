//! Chooses `iqe-markov`'s eq. 5.3 settings (`b_low`, `b_high`, `form`) on training tours
//! and reports them on held-out tours beside `markov` (issue 14 item 1).
//!
//! Scenarios: the five thesis-like suite scenarios ([`SCENARIOS`]; each is a family since
//! issue 11 item 5: every seed walks a tour of its own drawn by the scenario's `[vary]`).
//! Training: seeds [`TRAIN_SEEDS`]; held out: seeds [`HELD_OUT_SEEDS`] (what `fieldsim
//! compare SCENARIOS -l markov -l iqe-markov -d scanlines --calibration static --seeds 10
//! --versus markov` runs), so no held-out tour was seen by the choice.
//!
//! Each run is the harness's own (`fieldsim::run::run_with_hook`, `scanlines` with static
//! filters and its committed image-quality tree, the run's `markov` logged by the
//! harness); the hook feeds one `iqe-markov` per setting of [`grid`] exactly what the
//! run loop feeds a localizer (observe, predict with the frame's odometry, update with
//! the frame's percepts), so one rendered world serves every setting. The setting
//! `b_low = b_high = 0` is `markov` bit for bit; the example checks that its error equals
//! the harness's `markov` run to the last bit (otherwise the replay would not be the
//! run loop's) and stops if not.
//!
//! Choice: the setting with the lowest mean over the scenarios of its training-tour
//! position MAE relative to `markov`'s (each scenario counts alike, whatever its error
//! scale). Printed: the training table of every setting, then per scenario on the
//! held-out tours `markov`, the chosen setting, the best `b_low`-only and `b_high`-only
//! settings, each with the paired difference to `markov` over the seeds (95 % bootstrap,
//! the compare tables' own [`fieldsim::compare::stats::bootstrap_mean`]).
//!
//! `cargo run --release --example iqe_sweep [-- [--train=A..=B] [--held-out=A..=B]
//! SCENARIO...]` (default [`SCENARIOS`], [`TRAIN_SEEDS`], [`HELD_OUT_SEEDS`]; scenario
//! names or files, so another regime's scenario files can be swept the same way).

use field::{ParamValue, Params, angle_diff};
use fieldsim::run::{FrameView, RunRequest, run_with_hook};
use fieldsim::scenario::{Scenario, component_params};
use std::collections::BTreeMap;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The thesis-like suite scenarios (Tables 6.10–6.12 and the slipping odometry).
pub const SCENARIOS: [&str; 5] = [
    "nominal-four-legged-2007",
    "lighting-window-gradient",
    "kidnap-one",
    "kidnap-two",
    "slippery-four-legged-2007",
];
/// Seeds whose tours choose the setting.
pub const TRAIN_SEEDS: std::ops::RangeInclusive<u64> = 201..=210;
/// Seeds whose tours report it (those of `fieldsim compare --seeds 10`).
pub const HELD_OUT_SEEDS: std::ops::RangeInclusive<u64> = 1..=10;

/// One setting of eq. 5.3.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Setting {
    /// `form`: `normalised` or `literal`.
    pub form: &'static str,
    /// `b_low`: the trust-odometry branch's weight.
    pub b_low: f64,
    /// `b_high`: the trust-vision branch's weight.
    pub b_high: f64,
}

impl std::fmt::Display for Setting {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} b_low={} b_high={}",
            self.form, self.b_low, self.b_high
        )
    }
}

/// The settings swept; the first is `markov`.
pub fn grid() -> Vec<Setting> {
    let mut out = Vec::new();
    for b_low in [0.0, 0.25, 0.5, 0.75, 1.0] {
        for b_high in [0.0, 0.05, 0.1, 0.2] {
            out.push(Setting {
                form: "normalised",
                b_low,
                b_high,
            });
        }
    }
    for b_low in [0.01, 0.1, 0.5] {
        for b_high in [0.0, 0.001] {
            out.push(Setting {
                form: "literal",
                b_low,
                b_high,
            });
        }
    }
    out
}

/// Per setting: (position MAE m, heading MAE °) of one run; and the harness's `markov`
/// position MAE of the same run.
pub fn run(sc: &Scenario, seed: u64, settings: &[Setting]) -> (Vec<(f64, f64)>, f64) {
    let mut overrides = BTreeMap::new();
    let mut p = Params::new();
    p.set("calibration", ParamValue::Str("static".into()));
    overrides.insert("scanlines".to_string(), p);
    let varied = sc
        .for_seed(seed, fieldsim::boundary::world_root(seed))
        .unwrap_or_else(|e| panic!("{}: seed {seed}: {e}", sc.name));
    let landmarks = varied.world.field.landmarks();
    let params: Vec<Params> = settings
        .iter()
        .map(|s| {
            let mut p = component_params(&varied.localizer_params, "iqe-markov", &overrides);
            p.set("form", ParamValue::Str(s.form.into()));
            p.set("b_low", ParamValue::Float(s.b_low));
            p.set("b_high", ParamValue::Float(s.b_high));
            p
        })
        .collect();
    let mut locs: Vec<Box<dyn localization::Localizer>> = params
        .iter()
        .map(|p| {
            let setup = fieldsim::boundary::setup(
                &varied,
                &landmarks,
                fieldsim::boundary::robot_seed(seed),
                p,
            );
            fieldsim::external::build_localizer("iqe-markov", &setup)
                .unwrap_or_else(|e| panic!("iqe-markov: {e}"))
        })
        .collect();
    let mut sums = vec![(0.0f64, 0.0f64); settings.len()];
    let mut frames = 0u64;
    let names = vec!["markov".to_string()];
    let req = RunRequest {
        scenario: sc,
        detector: "scanlines",
        localizers: &names,
        seed,
        overrides: &overrides,
    };
    let out = run_with_hook(&req, &mut |v: &FrameView<'_>| {
        let view = fieldsim::boundary::view(v.world, v.observation, &varied.world.field);
        for (l, s) in locs.iter_mut().zip(sums.iter_mut()) {
            l.observe(&view);
            l.predict(&view.odometry);
            l.update(v.percepts);
            let est = l.estimate();
            s.0 += v.truth.pose.distance(&est.pose);
            s.1 += angle_diff(est.pose.theta, v.truth.pose.theta)
                .abs()
                .to_degrees();
        }
        frames += 1;
        true
    });
    let markov = match &out[0].1 {
        Ok(o) => o.summary.stats.pos_mae_m,
        Err(e) => panic!("{} seed {seed}: markov failed: {e}", sc.name),
    };
    let n = frames.max(1) as f64;
    (
        sums.into_iter().map(|(p, t)| (p / n, t / n)).collect(),
        markov,
    )
}

/// Per setting, (position MAE m, heading MAE °) of one run.
type RunErrors = Vec<(f64, f64)>;

/// Every (scenario, seed) run on `threads` threads; results in job order.
pub fn run_all(jobs: &[(&Scenario, u64)], settings: &[Setting], threads: usize) -> Vec<RunErrors> {
    let next = AtomicUsize::new(0);
    let done: Mutex<Vec<Option<RunErrors>>> = Mutex::new(vec![None; jobs.len()]);
    std::thread::scope(|s| {
        for _ in 0..threads.max(1) {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some((sc, seed)) = jobs.get(i) else {
                        break;
                    };
                    let (v, markov) = run(sc, *seed, settings);
                    // the replay is the run loop's: b = 0 is markov to the bit
                    assert!(
                        v[0].0 == markov,
                        "{} seed {seed}: replayed markov {} != the harness's {markov}",
                        sc.name,
                        v[0].0
                    );
                    eprintln!("{} seed {seed} done", sc.name);
                    done.lock().unwrap_or_else(|e| e.into_inner())[i] = Some(v);
                }
            });
        }
    });
    done.into_inner()
        .unwrap_or_else(|e| e.into_inner())
        .into_iter()
        .map(|v| v.expect("every job ran"))
        .collect()
}

/// Per scenario, per setting: the per-seed (position MAE, heading MAE).
type Table = Vec<Vec<Vec<(f64, f64)>>>;

fn table(scenarios: &[Scenario], seeds: &[u64], settings: &[Setting], threads: usize) -> Table {
    let jobs: Vec<(&Scenario, u64)> = scenarios
        .iter()
        .flat_map(|sc| seeds.iter().map(move |&s| (sc, s)))
        .collect();
    let res = run_all(&jobs, settings, threads);
    let mut out: Table = vec![vec![Vec::new(); settings.len()]; scenarios.len()];
    for (j, v) in res.iter().enumerate() {
        let si = j / seeds.len();
        for (k, &e) in v.iter().enumerate() {
            out[si][k].push(e);
        }
    }
    out
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    s / n.max(1) as f64
}

/// Mean over scenarios of the setting's mean position MAE relative to markov's.
fn score(t: &Table, k: usize) -> f64 {
    mean(t.iter().map(|sc| {
        let m = mean(sc[0].iter().map(|e| e.0));
        mean(sc[k].iter().map(|e| e.0)) / m - 1.0
    }))
}

/// A seed range `A..=B` (or `A..B`, B excluded) of the command line.
fn seed_range(flag: &str, v: &str) -> Vec<u64> {
    let parse = |x: &str| {
        x.parse::<u64>()
            .unwrap_or_else(|e| panic!("{flag}: {x:?} is not a seed: {e}"))
    };
    let seeds: Vec<u64> = if let Some((a, b)) = v.split_once("..=") {
        (parse(a)..=parse(b)).collect()
    } else if let Some((a, b)) = v.split_once("..") {
        (parse(a)..parse(b)).collect()
    } else {
        panic!("{flag}: expected A..=B, got {v:?}")
    };
    assert!(!seeds.is_empty(), "{flag}: {v:?} is empty");
    seeds
}

fn main() {
    let mut train_seeds: Vec<u64> = TRAIN_SEEDS.collect();
    let mut held_seeds: Vec<u64> = HELD_OUT_SEEDS.collect();
    let mut args = Vec::new();
    for a in std::env::args().skip(1) {
        if let Some(v) = a.strip_prefix("--train=") {
            train_seeds = seed_range("--train", v);
        } else if let Some(v) = a.strip_prefix("--held-out=") {
            held_seeds = seed_range("--held-out", v);
        } else if a.starts_with("--") {
            panic!("unknown option {a:?} (--train=A..=B, --held-out=A..=B, then scenarios)");
        } else {
            args.push(a);
        }
    }
    assert!(
        train_seeds.iter().all(|s| !held_seeds.contains(s)),
        "training and held-out seeds overlap"
    );
    if args.is_empty() {
        args = SCENARIOS.iter().map(|s| s.to_string()).collect();
    }
    let scenarios = fieldsim::suite::load_all(&args).unwrap_or_else(|e| panic!("{e}"));
    let threads = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    let settings = grid();
    let t = table(&scenarios, &train_seeds, &settings, threads);
    println!(
        "training tours: seeds {}..={} ({}) of {} families; position MAE cm, mean over seeds (relative to markov)",
        train_seeds[0],
        train_seeds[train_seeds.len() - 1],
        train_seeds.len(),
        scenarios.len()
    );
    print!("| setting |");
    for sc in &scenarios {
        print!(" {} |", sc.name);
    }
    println!(" mean relative |");
    println!("|---|{}---:|", "---:|".repeat(scenarios.len()));
    for (k, s) in settings.iter().enumerate() {
        print!("| {s} |");
        for sc in &t {
            let m = mean(sc[0].iter().map(|e| e.0));
            let v = mean(sc[k].iter().map(|e| e.0));
            print!(" {:.1} ({:+.1} %) |", 100.0 * v, 100.0 * (v / m - 1.0));
        }
        println!(" {:+.1} % |", 100.0 * score(&t, k));
    }
    let best_of = |f: &dyn Fn(&Setting) -> bool| {
        (0..settings.len())
            .filter(|&k| f(&settings[k]))
            .min_by(|&a, &b| score(&t, a).total_cmp(&score(&t, b)))
            .expect("a setting")
    };
    let chosen = best_of(&|_| true);
    let low_only = best_of(&|s| s.b_high == 0.0 && s.b_low > 0.0);
    let high_only = best_of(&|s| s.b_low == 0.0 && s.b_high > 0.0);
    println!(
        "\nchosen (lowest mean relative MAE on the training tours): {}\nbest b_low only: {}\nbest b_high only: {}",
        settings[chosen], settings[low_only], settings[high_only]
    );

    let report = [
        settings[0],
        settings[chosen],
        settings[low_only],
        settings[high_only],
    ];
    let h = table(&scenarios, &held_seeds, &report, threads);
    println!(
        "\nheld-out tours: seeds {}..={} ({}); position MAE cm (heading MAE °), mean over seeds; paired difference to markov [95 % bootstrap], cm",
        held_seeds[0],
        held_seeds[held_seeds.len() - 1],
        held_seeds.len()
    );
    println!(
        "| scenario | markov | chosen: {} | b_low only: {} | b_high only: {} |",
        report[1], report[2], report[3]
    );
    println!("|---|---:|---:|---:|---:|");
    for (sc, rows) in scenarios.iter().zip(&h) {
        print!("| {} |", sc.name);
        for (k, r) in rows.iter().enumerate() {
            let pos = mean(r.iter().map(|e| e.0));
            let th = mean(r.iter().map(|e| e.1));
            if k == 0 {
                print!(" {:.1} ({th:.1}°) |", 100.0 * pos);
                continue;
            }
            let d: Vec<f64> = r
                .iter()
                .zip(&rows[0])
                .map(|(a, b)| 100.0 * (a.0 - b.0))
                .collect();
            let iv = fieldsim::compare::stats::bootstrap_mean(&d);
            let m = mean(rows[0].iter().map(|e| e.0));
            let verdict = if iv.hi < 0.0 {
                "better"
            } else if iv.lo > 0.0 {
                "worse"
            } else {
                "n.s."
            };
            print!(
                " {:.1} ({th:.1}°), {:+.1} [{:+.1}, {:+.1}] ({:+.1} %, {verdict}) |",
                100.0 * pos,
                iv.mean,
                iv.lo,
                iv.hi,
                100.0 * (pos / m - 1.0)
            );
        }
        println!();
    }
}
