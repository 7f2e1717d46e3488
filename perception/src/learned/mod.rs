//! A superpixel classifier learned from labelled frames: gradient-boosted regression trees on
//! the descriptors the threshold classifier already computes, their z-scores against the
//! frame's ground model, and the same averaged over each superpixel's neighbours.
//!
//! Why by hand: the model is a few hundred depth-limited trees over about forty features,
//! trained in seconds on tens of thousands of superpixels; what it needs from a library is
//! quantile binning, second-order (Newton) leaves and a JSON form that the rover can load with
//! `serde`. The Rust ML crates either lack boosting (linfa's trees are single CART trees) or
//! pull in a BLAS for no gain at this size, so the ~300 lines below are the smaller dependency.
//! Decision record: `docs/decisions/0010-learned-superpixel-classifier.md`.
//!
//! Features are relative to the frame wherever possible (robust z-scores against the frame's
//! own ground model, ranks within the frame), so that one model serves frames of different
//! exposure, white balance and scale; none needs metres.

use std::path::Path;
use std::sync::{Arc, OnceLock};

use serde::{Deserialize, Serialize};

use crate::error::PerceptionError;

mod features;
pub use features::{features, FeatureVector, FEATURES, FEATURE_NAMES};

/// One node of a regression tree: a split (`feature < threshold` goes left) or a leaf.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TreeNode {
    /// The feature split on; `None` for a leaf.
    pub feature: Option<u16>,
    /// The split value.
    pub threshold: f32,
    /// Index of the left child (`feature < threshold`).
    pub left: u32,
    /// Index of the right child.
    pub right: u32,
    /// A leaf's contribution to the log-odds.
    pub value: f32,
}

/// A regression tree, its root first.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Tree {
    /// The nodes.
    pub nodes: Vec<TreeNode>,
}

impl Tree {
    /// Splits on the longest path from the root (0 for a single leaf); a malformed tree whose
    /// children loop counts at most its node count.
    pub fn depth(&self) -> usize {
        fn walk(tree: &Tree, i: usize, budget: usize) -> usize {
            match tree.nodes.get(i) {
                Some(n) if budget > 0 && n.feature.is_some() => {
                    1 + walk(tree, n.left as usize, budget - 1).max(walk(
                        tree,
                        n.right as usize,
                        budget - 1,
                    ))
                }
                _ => 0,
            }
        }
        walk(self, 0, self.nodes.len())
    }

    fn predict(&self, x: &FeatureVector) -> f32 {
        let mut i = 0usize;
        // A tree's depth is bounded by its node count; a corrupt child index ends the walk.
        for _ in 0..self.nodes.len() {
            let Some(node) = self.nodes.get(i) else {
                return 0.0;
            };
            match node.feature {
                None => return node.value,
                Some(f) => {
                    let v = x.get(usize::from(f)).copied().unwrap_or(0.0);
                    i = if v < node.threshold {
                        node.left
                    } else {
                        node.right
                    } as usize;
                }
            }
        }
        0.0
    }
}

/// How a model is trained.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrainConfig {
    /// Boosting rounds (trees).
    pub rounds: usize,
    /// Depth of each tree.
    pub depth: usize,
    /// Shrinkage of each tree's leaves.
    pub learning_rate: f32,
    /// L2 penalty on leaf values (XGBoost's lambda).
    pub l2: f32,
    /// Smallest sum of Hessians in a child.
    pub min_child_weight: f32,
    /// Candidate thresholds per feature (quantiles of the training values).
    pub bins: usize,
}

impl Default for TrainConfig {
    fn default() -> Self {
        Self {
            rounds: 120,
            depth: 4,
            learning_rate: 0.1,
            l2: 1.0,
            min_child_weight: 5.0,
            bins: 48,
        }
    }
}

/// A learned superpixel classifier: `P(rock) = sigmoid(base + sum of the trees)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuperpixelModel {
    /// The feature names this model was trained on, in order.
    pub features: Vec<String>,
    /// The log-odds before any tree.
    pub base: f32,
    /// A superpixel is rock when its probability reaches this.
    pub threshold: f32,
    /// The trees.
    pub trees: Vec<Tree>,
    /// What it was trained on (free text: sets, frames, superpixels).
    #[serde(default)]
    pub trained_on: String,
}

/// Deepest tree laid out as a complete binary tree; deeper models are walked node by node.
const MAX_FLAT_DEPTH: usize = 8;

/// A model laid out for speed: every tree as a complete binary tree of the model's depth
/// (node `i` has children `2i + 1` and `2i + 2`; a leaf above the last level is copied down),
/// so that a prediction is `depth` comparisons per tree without pointer chasing.
#[derive(Debug, Clone)]
pub struct CompiledModel {
    model: SuperpixelModel,
    depth: usize,
    features: Vec<u16>,
    thresholds: Vec<f32>,
    leaves: Vec<f32>,
}

impl CompiledModel {
    /// Lays out a model after checking it.
    pub fn new(model: SuperpixelModel) -> Result<Self, PerceptionError> {
        model.check()?;
        let depth = model.trees.iter().map(Tree::depth).max().unwrap_or(0);
        let mut out = Self {
            model,
            depth,
            features: Vec::new(),
            thresholds: Vec::new(),
            leaves: Vec::new(),
        };
        if depth <= MAX_FLAT_DEPTH {
            let internal = (1usize << depth) - 1;
            let leaves = 1usize << depth;
            for tree in &out.model.trees {
                let base_i = out.features.len();
                let base_l = out.leaves.len();
                out.features.resize(base_i + internal, 0);
                out.thresholds.resize(base_i + internal, f32::INFINITY);
                out.leaves.resize(base_l + leaves, 0.0);
                let mut layout = Layout {
                    depth,
                    features: &mut out.features[base_i..],
                    thresholds: &mut out.thresholds[base_i..],
                    leaves: &mut out.leaves[base_l..],
                };
                layout.place(tree, 0, 0);
            }
        }
        Ok(out)
    }

    /// The model.
    pub fn model(&self) -> &SuperpixelModel {
        &self.model
    }

    /// `P(rock)` of a superpixel.
    pub fn probability(&self, x: &FeatureVector) -> f32 {
        if self.depth > MAX_FLAT_DEPTH || self.depth == 0 {
            return self.model.probability(x);
        }
        let internal = (1usize << self.depth) - 1;
        let leaves = 1usize << self.depth;
        let mut logit = self.model.base;
        for (t, leaf) in self.leaves.chunks_exact(leaves).enumerate() {
            let f = &self.features[t * internal..(t + 1) * internal];
            let th = &self.thresholds[t * internal..(t + 1) * internal];
            let mut i = 0usize;
            for _ in 0..self.depth {
                let v = x.get(usize::from(f[i])).copied().unwrap_or(0.0);
                i = 2 * i + 1 + usize::from(goes_right(v, th[i]));
            }
            logit += leaf[i - internal];
        }
        sigmoid(logit)
    }

    /// Whether a superpixel is rock.
    pub fn is_rock(&self, x: &FeatureVector) -> bool {
        self.probability(x) >= self.model.threshold
    }

    /// Whether each superpixel is rock. Tree by tree over all superpixels: the walks of
    /// different superpixels are independent, so the processor overlaps them (about three
    /// times faster than one superpixel at a time, `cargo bench -p perception`).
    pub fn rocks(&self, xs: &[FeatureVector]) -> Vec<bool> {
        if self.depth > MAX_FLAT_DEPTH || self.depth == 0 {
            return xs.iter().map(|x| self.is_rock(x)).collect();
        }
        let internal = (1usize << self.depth) - 1;
        let leaves = 1usize << self.depth;
        let mut logit = vec![self.model.base; xs.len()];
        for (t, leaf) in self.leaves.chunks_exact(leaves).enumerate() {
            let f = &self.features[t * internal..(t + 1) * internal];
            let th = &self.thresholds[t * internal..(t + 1) * internal];
            for (x, l) in xs.iter().zip(logit.iter_mut()) {
                let mut i = 0usize;
                for _ in 0..self.depth {
                    // Features are below FEATURES (checked when the model was laid out).
                    let v = x.get(usize::from(f[i])).copied().unwrap_or(0.0);
                    i = 2 * i + 1 + usize::from(goes_right(v, th[i]));
                }
                *l += leaf[i - internal];
            }
        }
        // sigmoid(l) >= p  <=>  l >= logit(p).
        let p = self.model.threshold.clamp(1e-6, 1.0 - 1e-6);
        let cut = (p / (1.0 - p)).ln();
        logit.into_iter().map(|l| l >= cut).collect()
    }
}

/// One tree's slots in the complete layout.
struct Layout<'a> {
    depth: usize,
    features: &'a mut [u16],
    thresholds: &'a mut [f32],
    leaves: &'a mut [f32],
}

impl Layout<'_> {
    /// Writes the subtree at `node` into position `pos` of the complete layout.
    fn place(&mut self, tree: &Tree, node: usize, pos: usize) {
        let internal = (1usize << self.depth) - 1;
        let n = tree.nodes[node];
        if pos >= internal {
            // At the last level; a checked tree's leaves are no deeper than its depth.
            self.leaves[pos - internal] = n.value;
            return;
        }
        match n.feature {
            Some(f) => {
                self.features[pos] = f;
                self.thresholds[pos] = n.threshold;
                self.place(tree, n.left as usize, 2 * pos + 1);
                self.place(tree, n.right as usize, 2 * pos + 2);
            }
            None => {
                // A leaf above the last level: both ways lead to its value.
                self.features[pos] = 0;
                self.thresholds[pos] = f32::INFINITY;
                self.place(tree, node, 2 * pos + 1);
                self.place(tree, node, 2 * pos + 2);
            }
        }
    }
}

/// The built-in model (`perception/models/rocks.json`), parsed once.
pub fn builtin_model() -> Result<Arc<CompiledModel>, PerceptionError> {
    static MODEL: OnceLock<Result<Arc<CompiledModel>, String>> = OnceLock::new();
    MODEL
        .get_or_init(|| {
            let model: SuperpixelModel =
                serde_json::from_str(include_str!("../../models/rocks.json"))
                    .map_err(|e| e.to_string())?;
            Ok(Arc::new(
                CompiledModel::new(model).map_err(|e| e.to_string())?,
            ))
        })
        .clone()
        .map_err(|detail| PerceptionError::InvalidConfig {
            key: "model (built-in)".to_string(),
            detail,
        })
}

/// A split sends `v` right unless `v < threshold` (so NaN goes right, as in [`Tree`]).
fn goes_right(v: f32, threshold: f32) -> bool {
    v >= threshold || v.is_nan()
}

fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + (-x).exp())
}

impl SuperpixelModel {
    /// Checks that the model fits this code's features and is well formed.
    pub fn check(&self) -> Result<(), PerceptionError> {
        let bad = |detail: String| PerceptionError::InvalidConfig {
            key: "classify.model".to_string(),
            detail,
        };
        if self.features.len() != FEATURES
            || self.features.iter().zip(FEATURE_NAMES).any(|(a, b)| a != b)
        {
            return Err(bad(format!(
                "the model's {} features are not this version's {FEATURES} (retrain it with \
                 `continuum perceive train`)",
                self.features.len()
            )));
        }
        if !(self.base.is_finite() && self.threshold.is_finite()) {
            return Err(bad("base or threshold is not finite".to_string()));
        }
        for (t, tree) in self.trees.iter().enumerate() {
            if tree.nodes.is_empty() {
                return Err(bad(format!("tree {t} has no nodes")));
            }
            for node in &tree.nodes {
                let children_ok = node.feature.is_none()
                    || ((node.left as usize) < tree.nodes.len()
                        && (node.right as usize) < tree.nodes.len());
                if !children_ok
                    || node.feature.is_some_and(|f| usize::from(f) >= FEATURES)
                    || !node.value.is_finite()
                    || node.threshold.is_nan()
                {
                    return Err(bad(format!("tree {t} has a malformed node")));
                }
            }
        }
        Ok(())
    }

    /// Reads and checks a model file.
    pub fn load(path: &Path) -> Result<Self, PerceptionError> {
        let text = std::fs::read_to_string(path).map_err(|error| PerceptionError::Io {
            path: path.to_path_buf(),
            error,
        })?;
        let model: Self = serde_json::from_str(&text).map_err(|e| PerceptionError::Dataset {
            path: path.to_path_buf(),
            detail: format!("not a superpixel model: {e}"),
        })?;
        model.check().map_err(|e| PerceptionError::Dataset {
            path: path.to_path_buf(),
            detail: e.to_string(),
        })?;
        Ok(model)
    }

    /// `P(rock)` of a superpixel.
    pub fn probability(&self, x: &FeatureVector) -> f32 {
        let logit = self.base + self.trees.iter().map(|t| t.predict(x)).sum::<f32>();
        sigmoid(logit)
    }

    /// Trains on superpixels with their labels (true for rock) and weights.
    pub fn train(
        samples: &[FeatureVector],
        labels: &[bool],
        weights: &[f32],
        config: &TrainConfig,
        trained_on: String,
    ) -> Result<Self, PerceptionError> {
        let n = samples.len();
        if n == 0 || labels.len() != n || weights.len() != n {
            return Err(PerceptionError::InvalidConfig {
                key: "train".to_string(),
                detail: format!(
                    "{n} samples, {} labels and {} weights: nothing to learn from",
                    labels.len(),
                    weights.len()
                ),
            });
        }
        let bins = config.bins.clamp(2, 255);
        // Quantile cut points per feature and the bin of every sample.
        let mut cuts: Vec<Vec<f32>> = Vec::with_capacity(FEATURES);
        let mut binned = vec![0u8; n * FEATURES];
        for f in 0..FEATURES {
            let mut values: Vec<f32> = samples.iter().map(|x| x[f]).collect();
            values.sort_by(f32::total_cmp);
            let mut c: Vec<f32> = (1..bins)
                .map(|q| values[(q * n / bins).min(n - 1)])
                .collect();
            c.dedup();
            for (i, x) in samples.iter().enumerate() {
                binned[i * FEATURES + f] = c.partition_point(|&t| t <= x[f]) as u8;
            }
            cuts.push(c);
        }
        let positive: f32 = labels
            .iter()
            .zip(weights)
            .map(|(&l, &w)| if l { w } else { 0.0 })
            .sum();
        let total: f32 = weights.iter().sum();
        let p0 = (positive / total.max(f32::MIN_POSITIVE)).clamp(1e-4, 1.0 - 1e-4);
        let base = (p0 / (1.0 - p0)).ln();
        let mut logit = vec![base; n];
        let mut grad = vec![0f32; n];
        let mut hess = vec![0f32; n];
        let mut trees = Vec::with_capacity(config.rounds);
        let all: Vec<u32> = (0..n as u32).collect();
        for _ in 0..config.rounds {
            for i in 0..n {
                let p = sigmoid(logit[i]);
                let y = if labels[i] { 1.0 } else { 0.0 };
                grad[i] = weights[i] * (p - y);
                hess[i] = weights[i] * (p * (1.0 - p)).max(1e-6);
            }
            let mut tree = Tree { nodes: Vec::new() };
            let grower = Grower {
                binned: &binned,
                cuts: &cuts,
                grad: &grad,
                hess: &hess,
                config,
            };
            grower.grow(&mut tree, all.clone(), 0);
            for (i, x) in samples.iter().enumerate() {
                logit[i] += tree.predict(x);
            }
            trees.push(tree);
        }
        Ok(Self {
            features: FEATURE_NAMES.iter().map(|s| s.to_string()).collect(),
            base,
            threshold: 0.5,
            trees,
            trained_on,
        })
    }
}

struct Grower<'a> {
    binned: &'a [u8],
    cuts: &'a [Vec<f32>],
    grad: &'a [f32],
    hess: &'a [f32],
    config: &'a TrainConfig,
}

impl Grower<'_> {
    /// Grows the subtree of `rows` at `depth`; returns its node index.
    fn grow(&self, tree: &mut Tree, rows: Vec<u32>, depth: usize) -> u32 {
        let lambda = self.config.l2;
        let (g, h) = rows.iter().fold((0f32, 0f32), |(g, h), &r| {
            (g + self.grad[r as usize], h + self.hess[r as usize])
        });
        let index = tree.nodes.len() as u32;
        tree.nodes.push(TreeNode {
            feature: None,
            threshold: 0.0,
            left: 0,
            right: 0,
            value: -g / (h + lambda) * self.config.learning_rate,
        });
        if depth >= self.config.depth || h < 2.0 * self.config.min_child_weight {
            return index;
        }
        let parent = g * g / (h + lambda);
        let mut best: Option<(f32, usize, usize)> = None;
        let mut hist_g = [0f32; 256];
        let mut hist_h = [0f32; 256];
        for f in 0..FEATURES {
            let nb = self.cuts[f].len() + 1;
            if nb < 2 {
                continue;
            }
            hist_g[..nb].fill(0.0);
            hist_h[..nb].fill(0.0);
            for &r in &rows {
                let b = usize::from(self.binned[r as usize * FEATURES + f]);
                hist_g[b] += self.grad[r as usize];
                hist_h[b] += self.hess[r as usize];
            }
            let (mut gl, mut hl) = (0f32, 0f32);
            for b in 0..nb - 1 {
                gl += hist_g[b];
                hl += hist_h[b];
                let (gr, hr) = (g - gl, h - hl);
                if hl < self.config.min_child_weight || hr < self.config.min_child_weight {
                    continue;
                }
                let gain = gl * gl / (hl + lambda) + gr * gr / (hr + lambda) - parent;
                if gain > 1e-6 && best.is_none_or(|(bg, _, _)| gain > bg) {
                    best = Some((gain, f, b));
                }
            }
        }
        let Some((_, f, b)) = best else {
            return index;
        };
        let (left, right): (Vec<u32>, Vec<u32>) = rows
            .into_iter()
            .partition(|&r| usize::from(self.binned[r as usize * FEATURES + f]) <= b);
        let l = self.grow(tree, left, depth + 1);
        let r = self.grow(tree, right, depth + 1);
        let node = &mut tree.nodes[index as usize];
        node.feature = Some(f as u16);
        // Bin `b` holds the values below cut `b`: `x < cuts[b]` goes left.
        node.threshold = self.cuts[f][b];
        node.left = l;
        node.right = r;
        index
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn boosting_learns_an_interaction_no_single_threshold_separates() {
        // Rock when feature 0 is above 0.3 and feature 1 above 0.6: no single threshold
        // separates it, a depth-2 tree does.
        let mut samples = Vec::new();
        let mut labels = Vec::new();
        for i in 0..40 {
            for j in 0..40 {
                let mut x = [0f32; FEATURES];
                x[0] = i as f32 / 40.0;
                x[1] = j as f32 / 40.0;
                x[5] = ((i * 7 + j * 13) % 17) as f32; // noise
                labels.push(x[0] > 0.3 && x[1] > 0.6);
                samples.push(x);
            }
        }
        let weights = vec![1.0; samples.len()];
        let config = TrainConfig {
            rounds: 30,
            depth: 2,
            ..TrainConfig::default()
        };
        let model =
            SuperpixelModel::train(&samples, &labels, &weights, &config, String::new()).unwrap();
        model.check().unwrap();
        let correct = samples
            .iter()
            .zip(&labels)
            .filter(|(x, &l)| (model.probability(x) >= 0.5) == l)
            .count();
        assert!(
            correct as f64 >= 0.98 * samples.len() as f64,
            "{correct} of {}",
            samples.len()
        );
        // The compiled layout predicts the same.
        let compiled = CompiledModel::new(model.clone()).unwrap();
        let rocks = compiled.rocks(&samples);
        for (x, &r) in samples.iter().zip(&rocks) {
            assert!((compiled.probability(x) - model.probability(x)).abs() < 1e-5);
            assert_eq!(r, model.probability(x) >= model.threshold);
        }
        // And the JSON form predicts the same.
        let text = serde_json::to_string(&model).unwrap();
        let back: SuperpixelModel = serde_json::from_str(&text).unwrap();
        assert_eq!(
            back.probability(&samples[3]),
            model.probability(&samples[3])
        );
    }

    #[test]
    fn a_malformed_model_is_refused() {
        let mut model = SuperpixelModel {
            features: FEATURE_NAMES.iter().map(|s| s.to_string()).collect(),
            base: 0.0,
            threshold: 0.5,
            trees: vec![Tree {
                nodes: vec![TreeNode {
                    feature: Some(0),
                    threshold: 0.5,
                    left: 7,
                    right: 0,
                    value: 0.0,
                }],
            }],
            trained_on: String::new(),
        };
        assert!(model.check().is_err());
        model.trees[0].nodes[0].left = 0;
        assert!(model.check().is_ok());
        model.features.pop();
        assert!(model.check().is_err());
    }
}
