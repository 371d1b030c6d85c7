//! A C4.5-style decision tree (Quinlan 1993) for continuous attributes and a few classes.
//!
//! * **Splits**: binary, `feature ≤ threshold`, the threshold the midpoint between two
//!   consecutive distinct values. Per feature the threshold of largest information gain
//!   is taken, its gain reduced by C4.5's (Release 8) MDL correction
//!   `log2(distinct − 1) / n`; among the features whose corrected gain is positive and at
//!   least the mean over those candidates, the one of largest **gain ratio** (gain / split
//!   information) wins (ties: the lower feature index).
//! * **Stopping**: a node becomes a leaf when it is pure, has fewer than `2 · min_leaf`
//!   samples, or no split leaves `min_leaf` samples on both sides.
//! * **Pruning**: C4.5's pessimistic error-based subtree replacement, bottom-up: a leaf's
//!   estimated errors are `e + U_CF(n, e)` (upper confidence limit of the binomial at
//!   confidence `cf`, C4.5's `AddErrs` with its normal-deviate table); a subtree is
//!   replaced by a leaf when the leaf's estimate is at most the subtree's + 0.1.
//!   Subtree *raising* is not done.
//!
//! Everything is deterministic: sorting by (value, sample index), fixed tie rules, no
//! randomness; the same data give the same tree and the same JSON bytes.

use serde::{Deserialize, Serialize};

/// Training parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TreeParams {
    /// Fewest samples on each side of a split (C4.5's `-m`, default 2).
    pub min_leaf: usize,
    /// Pruning confidence (C4.5's `-c`, default 0.25); 1 or more disables pruning.
    pub confidence: f64,
}

impl Default for TreeParams {
    fn default() -> Self {
        TreeParams {
            min_leaf: 2,
            confidence: 0.25,
        }
    }
}

/// One node; children are indices into [`Tree::nodes`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Node {
    /// A leaf: its class and the training samples per class that reached it.
    Leaf {
        /// Predicted class.
        class: u8,
        /// Training samples per class.
        counts: Vec<u32>,
    },
    /// `feature ≤ threshold` goes left, else right.
    Split {
        /// Feature index.
        feature: usize,
        /// Threshold.
        threshold: f32,
        /// Left child.
        left: usize,
        /// Right child.
        right: usize,
    },
}

/// A trained tree (root at index 0).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Tree {
    /// Number of features a sample has.
    pub n_features: usize,
    /// Number of classes.
    pub n_classes: usize,
    /// Nodes, root first.
    pub nodes: Vec<Node>,
}

/// Entropy (bits) of class counts.
pub fn entropy(counts: &[u32]) -> f64 {
    let n: u32 = counts.iter().sum();
    if n == 0 {
        return 0.0;
    }
    let n = f64::from(n);
    counts
        .iter()
        .filter(|&&c| c > 0)
        .map(|&c| {
            let p = f64::from(c) / n;
            -p * libm::log2(p)
        })
        .sum()
}

/// Information gain and split information of splitting `parent` into `left` and the
/// rest (`parent − left`), in bits.
pub fn gain_and_split_info(parent: &[u32], left: &[u32]) -> (f64, f64) {
    let n: u32 = parent.iter().sum();
    let nl: u32 = left.iter().sum();
    if n == 0 || nl == 0 || nl == n {
        return (0.0, 0.0);
    }
    let right: Vec<u32> = parent.iter().zip(left).map(|(p, l)| p - l).collect();
    let (fl, fr) = (
        f64::from(nl) / f64::from(n),
        f64::from(n - nl) / f64::from(n),
    );
    let gain = entropy(parent) - fl * entropy(left) - fr * entropy(&right);
    let split = -fl * libm::log2(fl) - fr * libm::log2(fr);
    (gain, split)
}

/// Gain ratio of a binary split (0 when the split information is 0).
pub fn gain_ratio(parent: &[u32], left: &[u32]) -> f64 {
    let (g, s) = gain_and_split_info(parent, left);
    if s <= 0.0 { 0.0 } else { g / s }
}

/// C4.5's `AddErrs(N, e)`: extra errors so that `e + AddErrs` is the upper limit of the
/// binomial error count at confidence `cf` (normal deviate interpolated in C4.5's table).
pub fn add_errs(n: f64, e: f64, cf: f64) -> f64 {
    const VAL: [f64; 9] = [0.0, 0.001, 0.005, 0.01, 0.05, 0.10, 0.20, 0.40, 1.00];
    const DEV: [f64; 9] = [100.0, 3.09, 2.58, 2.33, 1.65, 1.28, 0.84, 0.25, 0.00];
    let coeff = {
        let mut i = 0;
        while i + 1 < VAL.len() && cf > VAL[i] {
            i += 1;
        }
        if i == 0 {
            DEV[0]
        } else {
            DEV[i - 1] + (DEV[i] - DEV[i - 1]) * (cf - VAL[i - 1]) / (VAL[i] - VAL[i - 1])
        }
    };
    if e < 1e-6 {
        return n * (1.0 - libm::pow(cf, 1.0 / n));
    }
    if e < 0.9999 {
        let v0 = n * (1.0 - libm::pow(cf, 1.0 / n));
        return v0 + e * (add_errs(n, 1.0, cf) - v0);
    }
    if e + 0.5 >= n {
        return 0.67 * (n - e);
    }
    let c2 = coeff * coeff;
    let pr = (e + 0.5 + c2 / 2.0 + coeff * (c2 / 4.0 + (e + 0.5) * (1.0 - (e + 0.5) / n)).sqrt())
        / (n + c2);
    n * pr - e
}

/// A training set: `rows[i]` has `n_features` values, `labels[i] < n_classes`.
#[derive(Debug, Clone, Copy)]
pub struct Samples<'a> {
    /// Row-major features, `n · n_features` values.
    pub features: &'a [f32],
    /// One class per row.
    pub labels: &'a [u8],
    /// Features per row.
    pub n_features: usize,
    /// Number of classes.
    pub n_classes: usize,
}

impl Samples<'_> {
    fn value(&self, row: usize, f: usize) -> f32 {
        self.features[row * self.n_features + f]
    }
}

struct Best {
    feature: usize,
    threshold: f32,
    ratio: f64,
}

impl Tree {
    /// Trains and prunes a tree on `s` (see the module docs).
    pub fn train(s: &Samples<'_>, p: &TreeParams) -> Tree {
        assert_eq!(s.features.len(), s.labels.len() * s.n_features);
        let mut t = Tree {
            n_features: s.n_features,
            n_classes: s.n_classes,
            nodes: Vec::new(),
        };
        let idx: Vec<usize> = (0..s.labels.len()).collect();
        t.grow(s, p, idx);
        if p.confidence < 1.0 {
            t.prune(0, p.confidence);
            t.compact();
        }
        t
    }

    fn counts(s: &Samples<'_>, idx: &[usize]) -> Vec<u32> {
        let mut c = vec![0u32; s.n_classes];
        for &i in idx {
            c[s.labels[i] as usize] += 1;
        }
        c
    }

    fn leaf(counts: Vec<u32>) -> Node {
        // majority class; ties to the lower class
        let mut class = 0;
        for (i, &c) in counts.iter().enumerate() {
            if c > counts[class] {
                class = i;
            }
        }
        Node::Leaf {
            class: class as u8,
            counts,
        }
    }

    /// Grows the subtree of `idx`; returns its node index.
    fn grow(&mut self, s: &Samples<'_>, p: &TreeParams, idx: Vec<usize>) -> usize {
        let at = self.nodes.len();
        let counts = Self::counts(s, &idx);
        self.nodes.push(Self::leaf(counts.clone()));
        let pure = counts.iter().filter(|&&c| c > 0).count() <= 1;
        if pure || idx.len() < 2 * p.min_leaf.max(1) {
            return at;
        }
        let Some(best) = Self::best_split(s, p, &idx, &counts) else {
            return at;
        };
        let (l, r): (Vec<usize>, Vec<usize>) = idx
            .iter()
            .partition(|&&i| s.value(i, best.feature) <= best.threshold);
        if l.is_empty() || r.is_empty() {
            return at;
        }
        let left = self.grow(s, p, l);
        let right = self.grow(s, p, r);
        self.nodes[at] = Node::Split {
            feature: best.feature,
            threshold: best.threshold,
            left,
            right,
        };
        at
    }

    fn best_split(s: &Samples<'_>, p: &TreeParams, idx: &[usize], parent: &[u32]) -> Option<Best> {
        let n = idx.len();
        let min_leaf = p.min_leaf.max(1);
        // per feature: (corrected gain, split info, threshold)
        let mut cands: Vec<(usize, f64, f64, f32)> = Vec::new();
        let mut order: Vec<usize> = idx.to_vec();
        let mut left = vec![0u32; s.n_classes];
        for f in 0..s.n_features {
            order.sort_by(|&a, &b| s.value(a, f).total_cmp(&s.value(b, f)).then(a.cmp(&b)));
            left.iter_mut().for_each(|c| *c = 0);
            let mut best: Option<(f64, f64, f32)> = None;
            let mut distinct = 1usize;
            for k in 0..n - 1 {
                let (i, j) = (order[k], order[k + 1]);
                left[s.labels[i] as usize] += 1;
                let (vi, vj) = (s.value(i, f), s.value(j, f));
                if vi == vj {
                    continue;
                }
                distinct += 1;
                if k + 1 < min_leaf || n - (k + 1) < min_leaf {
                    continue;
                }
                let (g, si) = gain_and_split_info(parent, &left);
                if best.is_none_or(|b| g > b.0) {
                    let thr = ((f64::from(vi) + f64::from(vj)) / 2.0) as f32;
                    // the midpoint may round up to vj in f32: then split at vi
                    let thr = if thr >= vj { vi } else { thr };
                    best = Some((g, si, thr));
                }
            }
            if let Some((g, si, thr)) = best {
                let g = g - libm::log2((distinct.max(2) - 1) as f64) / n as f64;
                if g > 1e-12 && si > 0.0 {
                    cands.push((f, g, si, thr));
                }
            }
        }
        if cands.is_empty() {
            return None;
        }
        let mean = cands.iter().map(|c| c.1).sum::<f64>() / cands.len() as f64;
        let mut out: Option<Best> = None;
        for &(f, g, si, thr) in &cands {
            if g < mean - 1e-12 {
                continue;
            }
            let ratio = g / si;
            if out.as_ref().is_none_or(|b| ratio > b.ratio) {
                out = Some(Best {
                    feature: f,
                    threshold: thr,
                    ratio,
                });
            }
        }
        out
    }

    /// Samples and training errors below node `at`, summed over its leaves.
    fn leaf_counts(&self, at: usize) -> Vec<u32> {
        match &self.nodes[at] {
            Node::Leaf { counts, .. } => counts.clone(),
            Node::Split { left, right, .. } => {
                let (a, b) = (self.leaf_counts(*left), self.leaf_counts(*right));
                a.iter().zip(&b).map(|(x, y)| x + y).collect()
            }
        }
    }

    /// Prunes bottom-up; returns the subtree's estimated errors.
    fn prune(&mut self, at: usize, cf: f64) -> f64 {
        let est_leaf = |counts: &[u32]| {
            let n: u32 = counts.iter().sum();
            let max = counts.iter().copied().max().unwrap_or(0);
            let e = f64::from(n - max);
            if n == 0 {
                0.0
            } else {
                e + add_errs(f64::from(n), e, cf)
            }
        };
        match self.nodes[at].clone() {
            Node::Leaf { counts, .. } => est_leaf(&counts),
            Node::Split { left, right, .. } => {
                let sub = self.prune(left, cf) + self.prune(right, cf);
                let counts = self.leaf_counts(at);
                let as_leaf = est_leaf(&counts);
                if as_leaf <= sub + 0.1 {
                    self.nodes[at] = Self::leaf(counts);
                    as_leaf
                } else {
                    sub
                }
            }
        }
    }

    /// Drops nodes no longer reachable after pruning (renumbered in depth-first order).
    fn compact(&mut self) {
        let mut nodes = Vec::with_capacity(self.nodes.len());
        fn copy(old: &[Node], at: usize, out: &mut Vec<Node>) -> usize {
            let me = out.len();
            out.push(old[at].clone());
            if let Node::Split { left, right, .. } = old[at] {
                let l = copy(old, left, out);
                let r = copy(old, right, out);
                if let Node::Split { left, right, .. } = &mut out[me] {
                    *left = l;
                    *right = r;
                }
            }
            me
        }
        copy(&self.nodes, 0, &mut nodes);
        self.nodes = nodes;
    }

    /// The class of a sample (`x.len() ≥ n_features`; no allocation).
    pub fn predict(&self, x: &[f32]) -> u8 {
        let mut at = 0;
        loop {
            match &self.nodes[at] {
                Node::Leaf { class, .. } => return *class,
                Node::Split {
                    feature,
                    threshold,
                    left,
                    right,
                } => {
                    at = if x[*feature] <= *threshold {
                        *left
                    } else {
                        *right
                    }
                }
            }
        }
    }

    /// Number of leaves.
    pub fn leaves(&self) -> usize {
        self.nodes
            .iter()
            .filter(|n| matches!(n, Node::Leaf { .. }))
            .count()
    }

    /// Checks the structure: child indices in range and after their parent, classes
    /// and features in range, at least one node.
    pub fn validate(&self) -> Result<(), String> {
        if self.nodes.is_empty() {
            return Err("no nodes".into());
        }
        for (i, n) in self.nodes.iter().enumerate() {
            match n {
                Node::Leaf { class, counts } => {
                    if *class as usize >= self.n_classes || counts.len() != self.n_classes {
                        return Err(format!("node {i}: class or counts out of range"));
                    }
                }
                Node::Split {
                    feature,
                    threshold,
                    left,
                    right,
                } => {
                    let ok = *feature < self.n_features
                        && threshold.is_finite()
                        && *left > i
                        && *right > i
                        && *left < self.nodes.len()
                        && *right < self.nodes.len();
                    if !ok {
                        return Err(format!("node {i}: feature or children out of range"));
                    }
                }
            }
        }
        Ok(())
    }
}
