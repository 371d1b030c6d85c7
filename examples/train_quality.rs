//! Trains the image-quality decision tree (methods §2.5, `vision::quality`) and writes
//! `agents/vision/data/quality-tree.json`.
//!
//! Offline, so ground truth is allowed: every scenario of the suite (`scenarios/*.toml`) is
//! run with seeds 1..=6 as the harness runs it (the controller walks the tour on the true
//! pose), with the `scanlines` detector and static filters; every 4th frame is a sample.
//! * **Features**: the frame's `Percepts.quality.features` from the detector's front end
//!   (the segmentation statistics; the tree in use does not affect them).
//! * **Label**: the triangulation error of the frame's own percepts: each identified
//!   landmark percept places the robot at `landmark − range · (cos, sin)(θ + bearing)`
//!   with the true heading θ (one landmark suffices then); the frame's error is the mean
//!   distance of those positions from the true one, infinite when the frame has no
//!   landmark percept (no localization information: the worst class). The errors are
//!   discretised by equal frequency over the training frames (lowest third = high
//!   quality; when more than a third have no percept, those are *low* and the rest is
//!   split at its median). The `vision` localizer's two-landmark least-squares fix was
//!   the first choice, but the AIBO sees two landmarks at once in about 1 % of the frames
//!   (printed as "with a fix"), so its error mostly measured the time since the last fix.
//! * **Split**: seeds 1–4 train, seeds 5–6 are the held-out test set (whole runs, so test
//!   frames are not neighbours of training frames).
//!
//! Prints the class cuts, the held-out accuracy and confusion matrix beside the thesis's
//! (83.75 % on 160 test frames, no low↔high confusion). Deterministic: reruns write the
//! same bytes.
//!
//! `cargo run --release --example train_quality`

use behavior::WaypointController;
use field::{ParamValue, Params, Percepts};
use fieldsim::detector::Detector;
use sim::{Command, World};
use std::collections::BTreeMap;
use std::path::Path;
use vision::quality::{self, N_FEATURES, Tree, TreeParams};

const SEEDS: std::ops::RangeInclusive<u64> = 1..=6;
const TEST_FROM_SEED: u64 = 5;
const EVERY: u64 = 4;

struct Sample {
    features: [f32; N_FEATURES],
    error: f64,
    fix: bool,
}

fn run(sc: &fieldsim::scenario::Scenario, seed: u64, out: &mut Vec<Sample>) {
    let mut overrides = BTreeMap::new();
    let mut p = Params::new();
    p.set("calibration", ParamValue::Str("static".into()));
    overrides.insert("scanlines".to_string(), p);
    let mut det = Detector::build("scanlines", sc, seed, &overrides).expect("scanlines builds");
    let mut world =
        World::new(sc.world.clone(), fieldsim::boundary::world_root(seed)).expect("world");
    let landmarks = sc.world.field.landmarks();
    let params = Params::new();
    let setup = fieldsim::boundary::setup(
        sc,
        &landmarks,
        fieldsim::boundary::robot_seed(seed),
        &params,
    );
    let mut loc = localization::build("vision", &setup).expect("vision localizer");
    let mut controller = WaypointController::new(sc.tour.clone(), sc.controller);
    let mut percepts = Percepts::default();
    let mut truth = sc.world.start;
    let mut t_s = 0.0;
    let mut request = None;
    for frame in 0..sc.world.frames {
        let command = Command {
            walk: controller.command(&truth),
            head: sc.head.joints(t_s),
            sensor: request.take(),
        };
        let (obs, gt) = world.step(&command);
        let view = fieldsim::boundary::view(&world, &obs, &sc.world.field);
        request = det.detect(&world, &view, &mut percepts);
        loc.predict(&view.odometry);
        let before = loc.estimate();
        loc.update(&percepts);
        let est = loc.estimate();
        truth = gt.pose;
        t_s = obs.t_s;
        if frame % EVERY != 0 {
            continue;
        }
        let Some(q) = percepts.quality.as_ref() else {
            continue;
        };
        let mut features = [0f32; N_FEATURES];
        features.copy_from_slice(&q.features[..N_FEATURES]);
        // a held estimate: the pose did not move (the localizer only moves on a fix)
        let fix = est.pose != before.pose || est.confidence > before.confidence;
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
            fix,
        });
    }
}

fn main() {
    let scenarios = fieldsim::suite::load_all(&[]).expect("the scenario suite loads");
    let (mut train, mut test) = (Vec::new(), Vec::new());
    for sc in &scenarios {
        for seed in SEEDS {
            let set = if seed >= TEST_FROM_SEED {
                &mut test
            } else {
                &mut train
            };
            run(sc, seed, set);
        }
        eprintln!(
            "{}: {} train, {} test samples so far",
            sc.name,
            train.len(),
            test.len()
        );
    }
    let errors: Vec<f64> = train.iter().map(|s| s.error).collect();
    let mut cuts = quality::equal_frequency_cuts(&errors);
    if cuts.1.is_infinite() {
        // more than a third without landmark percepts: those are low, the rest split at
        // its median
        let finite: Vec<f64> = errors.iter().copied().filter(|e| e.is_finite()).collect();
        let m = quality::equal_frequency_cuts(&finite);
        let mut v = finite.clone();
        v.sort_by(f64::total_cmp);
        let median = v.get(v.len().saturating_sub(1) / 2).copied().unwrap_or(m.0);
        cuts = (median, f64::MAX);
    }
    let no_info = |v: &[Sample]| {
        v.iter().filter(|s| s.error.is_infinite()).count() as f64 / v.len().max(1) as f64
    };
    let label = |s: &Sample| quality::class_index(quality::label(s.error, cuts));
    let xs: Vec<f32> = train.iter().flat_map(|s| s.features).collect();
    let ys: Vec<u8> = train.iter().map(label).collect();
    let tree = Tree::train(
        &quality::tree::Samples {
            features: &xs,
            labels: &ys,
            n_features: N_FEATURES,
            n_classes: 3,
        },
        &TreeParams::default(),
    );
    let json = quality::to_json(&tree);
    vision::QualityModel::from_json(&json).expect("the trained tree loads");
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("agents/vision/data/quality-tree.json");
    std::fs::write(&path, &json).expect("write the tree");

    let names = ["low", "medium", "high"];
    let mut conf = [[0u32; 3]; 3];
    for s in &test {
        conf[label(s) as usize][tree.predict(&s.features) as usize] += 1;
    }
    let correct: u32 = (0..3).map(|i| conf[i][i]).sum();
    let total: u32 = conf.iter().flatten().sum();
    let train_ok = train
        .iter()
        .filter(|s| tree.predict(&s.features) == label(s))
        .count();
    let fix_share =
        |v: &[Sample]| v.iter().filter(|s| s.fix).count() as f64 / v.len().max(1) as f64;
    println!(
        "scenarios: {}, seeds {SEEDS:?} (test from seed {TEST_FROM_SEED}), every {EVERY}th frame",
        scenarios.len()
    );
    println!(
        "train: {} samples ({:.1} % with a fix), test: {} samples ({:.1} % with a fix)",
        train.len(),
        100.0 * fix_share(&train),
        test.len(),
        100.0 * fix_share(&test)
    );
    println!(
        "frames without a landmark percept: train {:.1} %, test {:.1} %",
        100.0 * no_info(&train),
        100.0 * no_info(&test)
    );
    if cuts.1 == f64::MAX {
        println!(
            "cuts on the triangulation error: high ≤ {:.3} m (median of the frames with a landmark percept) < medium; low = no landmark percept",
            cuts.0
        );
    } else {
        println!(
            "equal-frequency cuts on the triangulation error: high ≤ {:.3} m < medium ≤ {:.3} m < low",
            cuts.0, cuts.1
        );
    }
    println!(
        "tree: {} nodes, {} leaves; training accuracy {:.2} %",
        tree.nodes.len(),
        tree.leaves(),
        100.0 * train_ok as f64 / train.len().max(1) as f64
    );
    println!(
        "held-out accuracy: {:.2} % ({correct}/{total}); thesis: 83.75 % (134/160)",
        100.0 * f64::from(correct) / f64::from(total.max(1))
    );
    println!("confusion matrix (rows: true class, columns: predicted):");
    println!("| true \\ predicted | low | medium | high |");
    println!("|---|---:|---:|---:|");
    for (i, row) in conf.iter().enumerate() {
        println!("| {} | {} | {} | {} |", names[i], row[0], row[1], row[2]);
    }
    println!(
        "low↔high confusions: {} (thesis: 0)",
        conf[0][2] + conf[2][0]
    );
    println!("wrote {}", path.display());
    variant_with_percepts_only(&train, &test);
}

/// Not committed, printed for the write-up: the thesis's setting where every frame can be
/// triangulated — frames with at least one landmark percept only, thirds by equal
/// frequency of their triangulation error.
fn variant_with_percepts_only(train: &[Sample], test: &[Sample]) {
    let tr: Vec<&Sample> = train.iter().filter(|s| s.error.is_finite()).collect();
    let te: Vec<&Sample> = test.iter().filter(|s| s.error.is_finite()).collect();
    let errors: Vec<f64> = tr.iter().map(|s| s.error).collect();
    let cuts = quality::equal_frequency_cuts(&errors);
    let label = |s: &Sample| quality::class_index(quality::label(s.error, cuts));
    let xs: Vec<f32> = tr.iter().flat_map(|s| s.features).collect();
    let ys: Vec<u8> = tr.iter().map(|s| label(s)).collect();
    let tree = Tree::train(
        &quality::tree::Samples {
            features: &xs,
            labels: &ys,
            n_features: N_FEATURES,
            n_classes: 3,
        },
        &TreeParams::default(),
    );
    let mut conf = [[0u32; 3]; 3];
    for s in &te {
        conf[label(s) as usize][tree.predict(&s.features) as usize] += 1;
    }
    let correct: u32 = (0..3).map(|i| conf[i][i]).sum();
    let total: u32 = conf.iter().flatten().sum();
    println!();
    println!(
        "variant (not committed): frames with a landmark percept only, {} train / {} test",
        tr.len(),
        te.len()
    );
    println!(
        "equal-frequency cuts: high ≤ {:.3} m < medium ≤ {:.3} m < low; tree {} leaves",
        cuts.0,
        cuts.1,
        tree.leaves()
    );
    println!(
        "held-out accuracy: {:.2} % ({correct}/{total})",
        100.0 * f64::from(correct) / f64::from(total.max(1))
    );
    println!("| true \\ predicted | low | medium | high |");
    println!("|---|---:|---:|---:|");
    for (i, row) in conf.iter().enumerate() {
        println!(
            "| {} | {} | {} | {} |",
            ["low", "medium", "high"][i],
            row[0],
            row[1],
            row[2]
        );
    }
    println!("low↔high confusions: {}", conf[0][2] + conf[2][0]);
}
