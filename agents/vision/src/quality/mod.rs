//! Image-quality evaluation (thesis §4.2.1, methods §2.5): a frame's class low / medium /
//! high from its segmentation statistics, by a C4.5 decision tree ([`tree`]).
//!
//! **Features** ([`N_FEATURES`], in this order): for each of the thesis's three colour
//! regions white, yellow, sky-blue ([`FEATURE_CLASSES`]) the six values
//! `count / pixels`, `removed / pixels`, `mean_x / width`, `mean_y / height`,
//! `sigma_x / width`, `sigma_y / height` of the cleaned region ([`crate::ClassStats`]);
//! normalised by the image size so that one tree serves the 208 × 160 and 320 × 240
//! cameras. [`FEATURE_NAMES`] names them.
//!
//! **Labels** (training only): the position error of a triangulation from the frame's
//! percepts, discretised by equal frequency ([`equal_frequency_cuts`]): the lowest third of
//! the errors is *high* quality, the highest third *low*.
//!
//! The committed tree is `data/quality-tree.json`, trained by
//! `cargo run --release --example train_quality`.

pub mod tree;

use crate::colour::ColourClass;
use crate::segment::Segmenter;
use field::QualityClass;
use thiserror::Error;
pub use tree::{Node, Tree, TreeParams};

/// The colour regions whose statistics are features, in feature order.
pub const FEATURE_CLASSES: [ColourClass; 3] = [
    ColourClass::White,
    ColourClass::Yellow,
    ColourClass::SkyBlue,
];

/// Features per class.
pub const PER_CLASS: usize = 6;

/// Number of features.
pub const N_FEATURES: usize = FEATURE_CLASSES.len() * PER_CLASS;

/// Feature names, in order.
pub const FEATURE_NAMES: [&str; N_FEATURES] = [
    "white_count",
    "white_removed",
    "white_mean_x",
    "white_mean_y",
    "white_sigma_x",
    "white_sigma_y",
    "yellow_count",
    "yellow_removed",
    "yellow_mean_x",
    "yellow_mean_y",
    "yellow_sigma_x",
    "yellow_sigma_y",
    "sky_blue_count",
    "sky_blue_removed",
    "sky_blue_mean_x",
    "sky_blue_mean_y",
    "sky_blue_sigma_x",
    "sky_blue_sigma_y",
];

/// The committed tree (JSON).
pub const DEFAULT_TREE_JSON: &str = include_str!("../../data/quality-tree.json");

/// Class index of a quality class in the tree (0 low, 1 medium, 2 high).
pub fn class_index(c: QualityClass) -> u8 {
    match c {
        QualityClass::Low => 0,
        QualityClass::Medium => 1,
        QualityClass::High => 2,
    }
}

/// The quality class of a tree class index (indices above 2 are high).
pub fn class_of(i: u8) -> QualityClass {
    match i {
        0 => QualityClass::Low,
        1 => QualityClass::Medium,
        _ => QualityClass::High,
    }
}

/// Writes the features of the last segmentation into `out` (see the module docs).
pub fn features(seg: &Segmenter, out: &mut [f32; N_FEATURES]) {
    let (w, h) = (seg.width().max(1) as f64, seg.height().max(1) as f64);
    let n = w * h;
    for (k, c) in FEATURE_CLASSES.iter().enumerate() {
        let s = seg.stats(*c);
        let f = &mut out[k * PER_CLASS..(k + 1) * PER_CLASS];
        f[0] = (f64::from(s.count) / n) as f32;
        f[1] = (f64::from(s.removed) / n) as f32;
        f[2] = (s.mean_x / w) as f32;
        f[3] = (s.mean_y / h) as f32;
        f[4] = (s.sigma_x / w) as f32;
        f[5] = (s.sigma_y / h) as f32;
    }
}

/// Cut points `(c1, c2)` splitting `errors` into three classes of equal frequency:
/// error ≤ c1 is high quality, ≤ c2 medium, above low. The cuts are the order statistics
/// at ⌈n/3⌉ and ⌈2n/3⌉ (1-based); ties fall into the lower bin. Non-finite errors (no
/// fix) sort last.
pub fn equal_frequency_cuts(errors: &[f64]) -> (f64, f64) {
    let mut v: Vec<f64> = errors.to_vec();
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        return (0.0, 0.0);
    }
    let n = v.len();
    let at = |k: usize| v[(k.div_ceil(3)).clamp(1, n) - 1];
    (at(n), at(2 * n))
}

/// The label of an error under cuts from [`equal_frequency_cuts`].
pub fn label(error: f64, cuts: (f64, f64)) -> QualityClass {
    if error <= cuts.0 {
        QualityClass::High
    } else if error <= cuts.1 {
        QualityClass::Medium
    } else {
        QualityClass::Low
    }
}

/// Why a tree was refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum QualityError {
    /// The JSON did not parse.
    #[error("quality tree: {0}")]
    Parse(String),
    /// The tree is malformed or has the wrong shape.
    #[error("quality tree: {0}")]
    Invalid(String),
}

/// The evaluator: a tree over [`N_FEATURES`] features and 3 classes.
#[derive(Debug, Clone, PartialEq)]
pub struct QualityModel {
    tree: Tree,
}

impl QualityModel {
    /// Wraps a tree after checking its shape.
    pub fn new(tree: Tree) -> Result<QualityModel, QualityError> {
        tree.validate().map_err(QualityError::Invalid)?;
        if tree.n_features != N_FEATURES || tree.n_classes != 3 {
            return Err(QualityError::Invalid(format!(
                "{} features and {} classes, expected {N_FEATURES} and 3",
                tree.n_features, tree.n_classes
            )));
        }
        Ok(QualityModel { tree })
    }

    /// Parses a tree from JSON.
    pub fn from_json(text: &str) -> Result<QualityModel, QualityError> {
        let tree: Tree =
            serde_json::from_str(text).map_err(|e| QualityError::Parse(e.to_string()))?;
        Self::new(tree)
    }

    /// The committed tree (loaded once per process).
    pub fn committed() -> QualityModel {
        static MODEL: std::sync::OnceLock<QualityModel> = std::sync::OnceLock::new();
        MODEL
            .get_or_init(|| {
                Self::from_json(DEFAULT_TREE_JSON)
                    .expect("the committed quality tree loads (tested)")
            })
            .clone()
    }

    /// The tree.
    pub fn tree(&self) -> &Tree {
        &self.tree
    }

    /// The class of a feature vector.
    pub fn classify(&self, x: &[f32; N_FEATURES]) -> QualityClass {
        class_of(self.tree.predict(x))
    }
}

/// The JSON text a tree is committed as (pretty, one trailing newline): the same tree
/// gives the same bytes.
pub fn to_json(tree: &Tree) -> String {
    let mut s = serde_json::to_string_pretty(tree).expect("a tree serialises");
    s.push('\n');
    s
}
