//! Trains the image-quality decision tree (methods §2.5, `vision::quality`) and writes
//! `agents/vision/data/quality-tree.json`; `tests/train_quality.rs` runs the same
//! [`train`] and fails unless it gives the committed file byte for byte.
//!
//! Offline, so ground truth is allowed. Every scenario of the suite (`scenarios/*.toml`)
//! is run as the harness runs it (the controller walks the tour on the true pose), with
//! the `scanlines` detector and static filters; every [`EVERY`]th frame is a sample.
//! * **Split by tour.** Training runs walk tours the evaluation never sees: each
//!   scenario once per seed of [`TRAIN_SEEDS`] under [`train_vary`] (the scenario
//!   families' `[vary]`: every waypoint moved uniformly within 1 m, the start within 1 m
//!   and at any heading, drawn per seed and checked like written ones; this replaces the
//!   scenario's own `[vary]`). Evaluation runs walk the suite's own tours of seed
//!   [`EVAL_SEED`] (each suite scenario is a family, issue 11 item 5: seed 1 draws its
//!   tour from the scenario's `[vary]`). So no evaluation frame lies on a training
//!   trajectory (before issue 14 the "held-out" seeds walked the training seeds' tours
//!   frame for frame, and the accuracy was in-sample).
//! * **Features**: the frame's `Percepts.quality.features` from the detector's front end
//!   (the segmentation statistics; the tree in use does not affect them).
//! * **Label** (the thesis's protocol, issue 14 item 1): the triangulation error of the
//!   frame's own percepts: each identified landmark percept places the robot at
//!   `landmark − range · (cos, sin)(θ + bearing)` with the true heading θ (one landmark
//!   suffices then); the frame's error is the mean distance of those positions from the
//!   true one. Only frames with a landmark percept are samples (a frame without one
//!   carries no localization information, and `iqe-markov` does not update on it), and
//!   their errors are cut into equal thirds over the training frames (lowest third =
//!   high quality, highest = low).
//!
//! Prints the class cuts, the accuracy and confusion matrix on the evaluation tours
//! beside the thesis's (83.75 % on 160 test frames, no low↔high confusion), and the same
//! for the protocol committed before issue 14 item 1 (every sampled frame; more than a
//! third have no landmark percept, so those were *low* and the rest split at its median;
//! not committed). Deterministic: reruns write the same bytes, whatever the number of
//! threads.
//!
//! `cargo run --release --example train_quality`

use behavior::WaypointController;
use field::{ParamValue, Params, Percepts};
use fieldsim::detector::Detector;
use fieldsim::scenario::{Scenario, Vary};
use sim::{Command, World};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use vision::quality::{self, N_FEATURES, Tree, TreeParams};

/// Run seeds of the training runs; each draws its own tour under [`train_vary`].
pub const TRAIN_SEEDS: [u64; 2] = [101, 102];
/// Run seed of the evaluation runs (the suite's own tours of this seed).
pub const EVAL_SEED: u64 = 1;
/// One sample every this many frames.
pub const EVERY: u64 = 4;

/// The variation that makes a training tour out of a scenario's written one.
pub fn train_vary() -> Vary {
    Vary {
        start_radius_m: 1.0,
        start_theta_deg: [-180.0, 180.0],
        waypoint_jitter_m: 1.0,
        ..Vary::default()
    }
}

/// One sampled frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// The front end's features.
    pub features: [f32; N_FEATURES],
    /// The frame's triangulation error, m (infinite: no landmark percept; not a sample
    /// of the committed tree).
    pub error: f64,
}

/// The samples of one run of `sc` (already the tour it walks) with run seed `seed`.
pub fn run(sc: &Scenario, seed: u64) -> Vec<Sample> {
    let mut overrides = BTreeMap::new();
    let mut p = Params::new();
    p.set("calibration", ParamValue::Str("static".into()));
    overrides.insert("scanlines".to_string(), p);
    let mut det = Detector::build("scanlines", sc, seed, &overrides).expect("scanlines builds");
    let mut world =
        World::new(sc.world.clone(), fieldsim::boundary::world_root(seed)).expect("world");
    let landmarks = sc.world.field.landmarks();
    let mut controller = WaypointController::new(sc.tour.clone(), sc.controller);
    let mut percepts = Percepts::default();
    let mut truth = sc.world.start;
    let mut t_s = 0.0;
    let mut request = None;
    let mut out = Vec::new();
    for frame in 0..sc.world.frames {
        let command = Command {
            walk: controller.command(&truth),
            head: sc.head.joints(t_s),
            sensor: request.take(),
        };
        let (obs, gt) = world.step(&command);
        truth = gt.pose;
        t_s = obs.t_s;
        // only the sampled frames are detected: with static filters the detector keeps
        // nothing from one frame to the next (and requests no exposure), so the skipped
        // frames change nothing in the sampled ones; the world still renders every frame
        // (its image noise is one stream per run)
        if frame % EVERY != 0 {
            continue;
        }
        let view = fieldsim::boundary::view(&world, &obs, &sc.world.field);
        request = det.detect(&world, &view, &mut percepts);
        let Some(q) = percepts.quality.as_ref() else {
            continue;
        };
        let mut features = [0f32; N_FEATURES];
        features.copy_from_slice(&q.features[..N_FEATURES]);
        let (mut sum, mut n) = (0.0, 0usize);
        for p in percepts.landmarks() {
            let Some(lm) = p
                .landmark
                .and_then(|id| landmarks.iter().find(|l| l.id == id))
            else {
                continue;
            };
            let a = gt.pose.theta + p.bearing_rad;
            let at = lm.position - glam::DVec2::new(libm::cos(a), libm::sin(a)) * p.range_m;
            sum += (at - glam::DVec2::new(gt.pose.x, gt.pose.y)).length();
            n += 1;
        }
        out.push(Sample {
            features,
            error: if n == 0 {
                f64::INFINITY
            } else {
                sum / n as f64
            },
        });
    }
    out
}

/// The runs of the training and (with `evaluation`) of the evaluation: (scenario as
/// walked, seed, is training).
pub fn jobs(scenarios: &[Scenario], evaluation: bool) -> Vec<(Scenario, u64, bool)> {
    let mut out = Vec::new();
    for sc in scenarios {
        for seed in TRAIN_SEEDS {
            let mut v = sc.clone();
            v.vary = train_vary();
            let walked = v
                .for_seed(seed, fieldsim::boundary::world_root(seed))
                .unwrap_or_else(|e| panic!("{}: no training tour for seed {seed}: {e}", sc.name));
            out.push((walked, seed, true));
        }
        if !evaluation {
            continue;
        }
        let walked = sc
            .for_seed(EVAL_SEED, fieldsim::boundary::world_root(EVAL_SEED))
            .unwrap_or_else(|e| panic!("{}: {e}", sc.name));
        out.push((walked, EVAL_SEED, false));
    }
    out
}

/// Runs every job on `threads` threads; the samples in job order.
pub fn run_all(jobs: &[(Scenario, u64, bool)], threads: usize) -> Vec<Vec<Sample>> {
    let next = AtomicUsize::new(0);
    let done: Mutex<Vec<Option<Vec<Sample>>>> = Mutex::new(vec![None; jobs.len()]);
    std::thread::scope(|s| {
        for _ in 0..threads.max(1) {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some((sc, seed, _)) = jobs.get(i) else {
                        break;
                    };
                    let v = run(sc, *seed);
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

/// The committed tree (the thesis's protocol): the training frames with a landmark
/// percept, labelled by equal thirds of their triangulation errors; and the cuts.
pub fn thesis_tree(train: &[&Sample]) -> (Tree, (f64, f64)) {
    let tr: Vec<&Sample> = train
        .iter()
        .copied()
        .filter(|s| s.error.is_finite())
        .collect();
    let errors: Vec<f64> = tr.iter().map(|s| s.error).collect();
    let cuts = quality::equal_frequency_cuts(&errors);
    (fit(&tr, cuts), cuts)
}

/// Cuts of the protocol committed before issue 14 item 1 (printed, not committed):
/// equal thirds of all the training errors; when more than a third are infinite (no
/// landmark percept), those are low and the rest is split at its median
/// (`(median, f64::MAX)`).
pub fn no_landmark_low_cuts(train: &[Sample]) -> (f64, f64) {
    let errors: Vec<f64> = train.iter().map(|s| s.error).collect();
    let cuts = quality::equal_frequency_cuts(&errors);
    if cuts.1.is_finite() {
        return cuts;
    }
    let mut v: Vec<f64> = errors.iter().copied().filter(|e| e.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    let m = quality::equal_frequency_cuts(&v);
    let median = v.get(v.len().saturating_sub(1) / 2).copied().unwrap_or(m.0);
    (median, f64::MAX)
}

fn fit(train: &[&Sample], cuts: (f64, f64)) -> Tree {
    let xs: Vec<f32> = train.iter().flat_map(|s| s.features).collect();
    let ys: Vec<u8> = train
        .iter()
        .map(|s| quality::class_index(quality::label(s.error, cuts)))
        .collect();
    Tree::train(
        &quality::tree::Samples {
            features: &xs,
            labels: &ys,
            n_features: N_FEATURES,
            n_classes: 3,
        },
        &TreeParams::default(),
    )
}

/// Confusion matrix (rows: true class low / medium / high, columns: predicted).
pub fn confusion(tree: &Tree, test: &[&Sample], cuts: (f64, f64)) -> [[u32; 3]; 3] {
    let mut conf = [[0u32; 3]; 3];
    for s in test {
        let t = quality::class_index(quality::label(s.error, cuts));
        conf[t as usize][tree.predict(&s.features) as usize] += 1;
    }
    conf
}

/// What [`train`] produced.
pub struct Trained {
    /// The committed tree's JSON.
    pub json: String,
    /// The report printed by the example.
    pub report: String,
}

/// The committed tree's JSON from the training runs alone (the evaluation runs do not
/// change it): what `tests/train_quality.rs` compares with the committed file.
pub fn tree_json(scenarios: &[Scenario], threads: usize) -> String {
    let samples: Vec<Sample> = run_all(&jobs(scenarios, false), threads)
        .into_iter()
        .flatten()
        .collect();
    let train: Vec<&Sample> = samples.iter().collect();
    quality::to_json(&thesis_tree(&train).0)
}

/// Runs the whole training and the evaluation on `threads` threads: the committed tree
/// and the report.
pub fn train(scenarios: &[Scenario], threads: usize) -> Trained {
    let jobs = jobs(scenarios, true);
    let samples = run_all(&jobs, threads);
    let mut train: Vec<&Sample> = Vec::new();
    let mut test: Vec<&Sample> = Vec::new();
    for ((_, _, is_train), v) in jobs.iter().zip(&samples) {
        if *is_train {
            train.extend(v);
        } else {
            test.extend(v);
        }
    }
    let (tree, cuts) = thesis_tree(&train);
    let json = quality::to_json(&tree);
    vision::QualityModel::from_json(&json).expect("the trained tree loads");
    let tr: Vec<&Sample> = train
        .iter()
        .copied()
        .filter(|s| s.error.is_finite())
        .collect();
    let te: Vec<&Sample> = test
        .iter()
        .copied()
        .filter(|s| s.error.is_finite())
        .collect();

    let mut r = String::new();
    use std::fmt::Write;
    let _ = writeln!(
        r,
        "scenarios: {}; training: seeds {TRAIN_SEEDS:?}, tours drawn by [vary] {:?}; evaluation: the suite's own tours of seed {EVAL_SEED}; every {EVERY}th frame",
        scenarios.len(),
        train_vary()
    );
    let _ = writeln!(
        r,
        "sampled frames: training {} from {} runs, evaluation {} from {} runs; with a landmark percept (the samples): training {} ({:.1} %), evaluation {} ({:.1} %)",
        train.len(),
        jobs.iter().filter(|j| j.2).count(),
        test.len(),
        jobs.iter().filter(|j| !j.2).count(),
        tr.len(),
        100.0 * tr.len() as f64 / train.len().max(1) as f64,
        te.len(),
        100.0 * te.len() as f64 / test.len().max(1) as f64
    );
    let _ = writeln!(
        r,
        "thesis protocol (committed): equal thirds of the triangulation error: high ≤ {:.3} m < medium ≤ {:.3} m < low",
        cuts.0, cuts.1
    );
    let _ = writeln!(
        r,
        "tree: {} nodes, {} leaves; training accuracy {}",
        tree.nodes.len(),
        tree.leaves(),
        accuracy(&confusion(&tree, &tr, cuts))
    );
    report_matrix(
        &mut r,
        "evaluation tours (unseen), thesis protocol",
        &confusion(&tree, &te, cuts),
    );

    // the protocol committed before issue 14 item 1: every sampled frame, no landmark = low
    let owned: Vec<Sample> = train.iter().map(|s| (*s).clone()).collect();
    let ocuts = no_landmark_low_cuts(&owned);
    let otree = fit(&train, ocuts);
    let _ = writeln!(
        r,
        "\nbefore issue 14 item 1 (not committed): every sampled frame; {}; tree {} leaves, training accuracy {}",
        if ocuts.1 == f64::MAX {
            format!(
                "high ≤ {:.3} m (median of the frames with a landmark percept) < medium; low = no landmark percept",
                ocuts.0
            )
        } else {
            format!(
                "equal thirds: high ≤ {:.3} m < medium ≤ {:.3} m < low",
                ocuts.0, ocuts.1
            )
        },
        otree.leaves(),
        accuracy(&confusion(&otree, &train, ocuts))
    );
    report_matrix(
        &mut r,
        "evaluation tours (unseen), before issue 14 item 1",
        &confusion(&otree, &test, ocuts),
    );
    Trained { json, report: r }
}

fn accuracy(conf: &[[u32; 3]; 3]) -> String {
    let correct: u32 = (0..3).map(|i| conf[i][i]).sum();
    let total: u32 = conf.iter().flatten().sum();
    format!(
        "{:.2} % ({correct}/{total})",
        100.0 * f64::from(correct) / f64::from(total.max(1))
    )
}

fn report_matrix(r: &mut String, what: &str, conf: &[[u32; 3]; 3]) {
    use std::fmt::Write;
    let _ = writeln!(
        r,
        "{what}: accuracy {}; thesis: 83.75 % (134/160)",
        accuracy(conf)
    );
    let _ = writeln!(r, "| true \\ predicted | low | medium | high |");
    let _ = writeln!(r, "|---|---:|---:|---:|");
    for (i, row) in conf.iter().enumerate() {
        let _ = writeln!(
            r,
            "| {} | {} | {} | {} |",
            ["low", "medium", "high"][i],
            row[0],
            row[1],
            row[2]
        );
    }
    let _ = writeln!(
        r,
        "low↔high confusions: {} (thesis: 0)",
        conf[0][2] + conf[2][0]
    );
}

/// The committed tree's path.
pub fn tree_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("agents/vision/data/quality-tree.json")
}

/// Threads to train on: every core.
pub fn threads() -> usize {
    std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
}

fn main() {
    let scenarios = fieldsim::suite::load_all(&[]).expect("the scenario suite loads");
    let t = train(&scenarios, threads());
    std::fs::write(tree_path(), &t.json).expect("write the tree");
    print!("{}", t.report);
    println!("wrote {}", tree_path().display());
}
