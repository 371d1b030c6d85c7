//! The image-quality tree (methods §2.5) must be the C4.5 it claims to be — gain ratio and
//! pessimistic pruning computed as by hand — and reproducible bit for bit, since the
//! committed `data/quality-tree.json` is checked to be what `train_quality` writes; the
//! committed tree must load and the front end must report its class and features.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use vision::quality::tree::{Samples, add_errs, entropy, gain_and_split_info, gain_ratio};
use vision::quality::{self, N_FEATURES, Node, Tree, TreeParams};

#[test]
fn gain_ratio_matches_the_hand_computed_windy_example() {
    // Quinlan's weather data, attribute "windy": 9 yes / 5 no; windy = false holds 6 yes
    // and 2 no, windy = true 3 yes and 3 no.
    let parent = [9, 5];
    let left = [6, 2];
    let h = |p: f64| -p * p.log2() - (1.0 - p) * (1.0 - p).log2();
    let e_parent = h(9.0 / 14.0);
    assert!((entropy(&parent) - e_parent).abs() < 1e-12);
    let gain = e_parent - 8.0 / 14.0 * h(6.0 / 8.0) - 6.0 / 14.0 * 1.0;
    let split = h(8.0 / 14.0);
    let (g, s) = gain_and_split_info(&parent, &left);
    assert!((g - gain).abs() < 1e-12, "{g} vs {gain}");
    assert!((s - split).abs() < 1e-12);
    assert!((gain_ratio(&parent, &left) - gain / split).abs() < 1e-12);
    // the textbook values: gain 0.048, split info 0.985, ratio 0.049
    assert!((g - 0.048).abs() < 5e-4 && (s - 0.985).abs() < 5e-4);
}

#[test]
fn pessimistic_error_estimate_is_c45s() {
    // no errors: N (1 − CF^(1/N)); CF 0.25, N 6 → 1.2378
    assert!((add_errs(6.0, 0.0, 0.25) - 6.0 * (1.0 - 0.25f64.powf(1.0 / 6.0))).abs() < 1e-12);
    // errors: grows with e, stays below N − e
    let a = add_errs(20.0, 2.0, 0.25);
    let b = add_errs(20.0, 5.0, 0.25);
    assert!(a > 0.0 && b > a && 5.0 + b < 20.0);
    // a lower confidence (more pessimistic) adds more errors
    assert!(add_errs(20.0, 2.0, 0.1) > a);
}

/// Samples labelled by two thresholds on features 3 and 7, with `noise` of the labels
/// replaced at random; the other features are noise.
fn synthetic(seed: u64, n: usize, noise: f64) -> (Vec<f32>, Vec<u8>) {
    let mut rng = ChaCha8Rng::from_seed(field::seed::stream_seed(seed, "quality-test"));
    let mut xs = Vec::with_capacity(n * N_FEATURES);
    let mut ys = Vec::with_capacity(n);
    for _ in 0..n {
        let row: Vec<f32> = (0..N_FEATURES).map(|_| rng.random::<f32>()).collect();
        let mut y = if row[3] < 0.3 {
            0
        } else if row[7] < 0.6 {
            1
        } else {
            2
        };
        if rng.random::<f64>() < noise {
            y = rng.random_range(0..3u8);
        }
        xs.extend_from_slice(&row);
        ys.push(y);
    }
    (xs, ys)
}

fn train(xs: &[f32], ys: &[u8], p: &TreeParams) -> Tree {
    Tree::train(
        &Samples {
            features: xs,
            labels: ys,
            n_features: N_FEATURES,
            n_classes: 3,
        },
        p,
    )
}

#[test]
fn retraining_on_a_fixed_data_set_gives_identical_bytes() {
    let (xs, ys) = synthetic(11, 400, 0.1);
    let a = quality::to_json(&train(&xs, &ys, &TreeParams::default()));
    let b = quality::to_json(&train(&xs, &ys, &TreeParams::default()));
    assert_eq!(a, b);
    // and the bytes round-trip through the loader
    let m = vision::QualityModel::from_json(&a).unwrap();
    assert_eq!(quality::to_json(m.tree()), a);
    // another data set gives another tree (the test could fail)
    let (xs2, ys2) = synthetic(12, 400, 0.1);
    assert_ne!(
        quality::to_json(&train(&xs2, &ys2, &TreeParams::default())),
        a
    );
}

#[test]
fn the_tree_finds_the_informative_features_and_generalises() {
    let (xs, ys) = synthetic(1, 600, 0.0);
    let t = train(&xs, &ys, &TreeParams::default());
    let Node::Split { feature, .. } = t.nodes[0] else {
        panic!("root is a leaf");
    };
    assert!(
        feature == 3 || feature == 7,
        "root splits on feature {feature}"
    );
    let (tx, ty) = synthetic(2, 400, 0.0);
    let ok = ty
        .iter()
        .enumerate()
        .filter(|(i, y)| t.predict(&tx[i * N_FEATURES..(i + 1) * N_FEATURES]) == **y)
        .count();
    assert!(ok as f64 / 400.0 > 0.95, "held-out accuracy {ok}/400");
}

#[test]
fn pruning_removes_leaves_grown_on_label_noise() {
    let (xs, ys) = synthetic(5, 600, 0.3);
    let unpruned = train(
        &xs,
        &ys,
        &TreeParams {
            confidence: 1.0,
            ..TreeParams::default()
        },
    );
    let pruned = train(&xs, &ys, &TreeParams::default());
    assert!(
        pruned.leaves() < unpruned.leaves(),
        "{} vs {} leaves",
        pruned.leaves(),
        unpruned.leaves()
    );
    // on clean held-out data the pruned tree is at least as accurate
    let (tx, ty) = synthetic(6, 1000, 0.0);
    let acc = |t: &Tree| {
        ty.iter()
            .enumerate()
            .filter(|(i, y)| t.predict(&tx[i * N_FEATURES..(i + 1) * N_FEATURES]) == **y)
            .count()
    };
    eprintln!(
        "leaves {} → {}, held-out correct {} → {}",
        unpruned.leaves(),
        pruned.leaves(),
        acc(&unpruned),
        acc(&pruned)
    );
    assert!(acc(&pruned) >= acc(&unpruned));
    pruned.validate().unwrap();
}

#[test]
fn equal_frequency_cuts_split_into_thirds() {
    let e: Vec<f64> = (1..=9).map(f64::from).collect();
    let cuts = quality::equal_frequency_cuts(&e);
    assert_eq!(cuts, (3.0, 6.0));
    let mut n = [0; 3];
    for x in &e {
        n[quality::class_index(quality::label(*x, cuts)) as usize] += 1;
    }
    assert_eq!(n, [3, 3, 3]);
    // large errors are low quality
    assert_eq!(quality::label(100.0, cuts), field::QualityClass::Low);
}

#[test]
fn the_committed_tree_loads_and_has_the_feature_shape() {
    let m = vision::QualityModel::committed();
    assert_eq!(m.tree().n_features, N_FEATURES);
    assert_eq!(m.tree().n_classes, 3);
    m.tree().validate().unwrap();
    // the committed bytes are what the serialiser writes (so retraining can reproduce them)
    assert_eq!(quality::to_json(m.tree()), quality::DEFAULT_TREE_JSON);
}

#[test]
fn a_malformed_tree_is_refused() {
    let bad = r#"{"n_features": 18, "n_classes": 3, "nodes": [{"split": {"feature": 0, "threshold": 0.5, "left": 0, "right": 0}}]}"#;
    assert!(vision::QualityModel::from_json(bad).is_err());
    let wrong_shape = r#"{"n_features": 2, "n_classes": 3, "nodes": [{"leaf": {"class": 0, "counts": [0, 0, 0]}}]}"#;
    assert!(vision::QualityModel::from_json(wrong_shape).is_err());
}
