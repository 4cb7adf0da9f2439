//! The POMDP with discriminative classifier (POMDP-DC, Sec. 3.2 of the paper) and its
//! meta-observation form (POMDP-DC-MO), over the [`pomdp_core`] traits.
//!
//! # The model
//! - **Channels** ([`Channel`]): what one reading acquires, a block of features of one sensor at one
//!   view (a whole view's reduced feature vector for Tables 6 and 7, one PCA coordinate for Fig. 8).
//! - **State** `(x, v)`: the hidden class `x` and the visible part [`DcVisible`] (the channels read
//!   so far with their symbols, the observe actions taken in order, and once classified the label).
//!   Only the class is hidden (Sec. 3.2, last paragraph), so beliefs are exact over the class.
//! - **Actions**: one [`DcAct::Observe`] per *group* of channels. A group of one channel is an
//!   ordinary observe action; a group of several is a *meta-observation* (POMDP-DC-MO) that acquires
//!   them at once, whose observation is the tuple of their symbols and whose cost is the sum of their
//!   costs (one observation each, aggregated by [`observation_costs`]). A single [`DcAct::Classify`]
//!   stops and recognises by the fused scores of the external classifiers (eq. (8) or (9)).
//! - **Observations**: the index of the tuple of symbols for observe actions ([`DcObs::Tuple`]), the
//!   dummy o_d ([`DcObs::Nothing`]) for classify.
//! - **Observation model** ([`ObservationKind`]): generative, smoothed histograms of the symbols per
//!   class and channel, or for a meta-observation a joint histogram shrunk towards the product of the
//!   channels' histograms; or discriminative, "DiscObs", `O(s', a, o) ∝ exp(s_{x', a}(r_o))`
//!   ([`discriminative::DiscObs`]), with `r_o` the representative feature vector of symbol `o`.
//! - **Reward** ([`DcReward`]): the margin reward of eq. (10),
//!   `R = min_{c ≠ x} min(δ, s_x - s_c)`, with `s` the fused scores; or, for the conventional POMDP
//!   baseline, r_c for a correct decision.
//! - **Budgets**: the number of observations, through [`resource_constraints::Budgeted`]
//!   ([`budgeted`]).
//!
//! # Symbols and scores
//! A channel's feature vector becomes a symbol through a [`Symbolizer`]: a scalar quantizer for a
//! one-feature channel, or, for a vector channel, the decision of the channel's own classifier and a
//! quantized margin (`symbol = predicted class · B + margin bin`), which keeps the observation space
//! small whatever the dimension. Every symbol `o` of channel `k` has a representative `r_k(o)`, the
//! mean of the training vectors with that symbol. The planning model scores a set of readings by
//! applying the real classifiers to the representatives (for linear classifiers this is the mean
//! score of the training vectors with those symbols); the world of held-out instances
//! ([`DcWorld`]) scores the real feature vectors. The fusion rule ([`Fusion`]):
//!
//! ```text
//! Sum        s_c = Σ_{k read} s_{c,k}(o_k)                                  eq. (8)
//! PerAction  s_c = Σ_{a taken} s_{c,G_a}({o_k : k ∈ G_a})                   eq. (9) per meta-observation, (8) across
//! Pairs      s_c = Σ_{k < l read} s_{c,{k,l}}(o_k, o_l)   (s_{c,k}(o_k) when one channel is read)
//! ```
//!
//! `Pairs` is the paper's multi-view SVM: classifiers trained in the concatenated feature space of
//! each pair of views.
//!
//! The recognised label of the planning model is the argmax of those representative scores; its
//! margin reward (eq. (10)) uses instead the *expected* real scores given the symbols and the true
//! class, `E[s(X) | o, x]` ([`DcSystem::expected_scores`]). With representatives alone a misread
//! symbol (a vector of class `x` on the wrong side of the boundary) would be scored like the typical
//! vector of the class it was mistaken for, with a large negative margin, while the real vectors that
//! produce it lie near the boundary; the model then finds every reading unprofitable. The
//! channels' expectations, and the symbols the histograms count, are **cross-fitted** (each of five
//! folds of the training data is scored by a classifier trained on the other four), so the planning
//! model is not as optimistic as the classifiers' own training sets. A joint classifier's expectation
//! is its score of the concatenated class-conditional mean vectors `E[X_k | o_k, x]` (exact for a
//! linear classifier when the channels are independent given the class; joint counts would leave
//! most cells of a joint alphabet empty).
//!
//! # Solving
//! [`solve`] runs MCVI with exact beliefs over the class and the search heuristic
//! [`DcSearchBound`] (the valid bound δ leaves the belief-tree search unguided), from MCVI's blind
//! policy graph. With the margin reward (eq. (10)) and a small budget of trials that graph can stay
//! worse than a static choice of views (or read nothing at all), so [`solve_from_base`] solves
//! instead [`DcPlanning`]: the model plus the hand-over to a base policy [`DcBase`] (a static order
//! of preference, or a greedy rule on the exact class posterior: one-step lookahead on the classify
//! reward, or information gain; [`mcvi_solver::base`]). Its graph is at least as good as the base
//! in the planning model, and every backup is a rollout improvement of it; [`DcController`] runs it.
//! [`DcModel::with_min_readings`] makes the policy choose *which* channels to read but not *how
//! many* (the experiments' "three actively selected views").
//!
//! # Example
//! Three views of four synthetic vehicle classes, single-view SVMs fused by eq. (8), at most two
//! views read; the policy is solved with MCVI and run on held-out instances:
//!
//! ```
//! use activerec::dc::{self, DcReward, Fusion, ObservationKind};
//! use activerec::dc_experiments::{DcData, singles, svm};
//! use activerec::experiments::Options;
//! use datasets::synthetic::{self, VehicleConfig};
//! use rand::SeedableRng;
//!
//! let cfg = VehicleConfig { n_classes: 4, n_views: 3, dim: 12, samples_per_cell: 16, ..VehicleConfig::mstar_like() };
//! let raw = synthetic::vehicles(&cfg, &mut rand::rngs::StdRng::seed_from_u64(1))?;
//! let mut opts = Options::quick();
//! opts.test_instances = 100;
//! opts.tuning_instances = 40;
//! let data = DcData::prepare(&raw, "tiny", 4, 0.5, true, &opts, 0)?;
//! let sys = data.system(svm(), Fusion::Sum, Vec::new(), &opts, 1)?;
//! let scenario = data.scenario(&sys, singles(3), ObservationKind::HISTOGRAM, DcReward::PAPER, 2)?;
//! let (solution, _secs) = dc::solve(&scenario.model, &opts.solve)?;
//! let outcomes = dc::evaluate(&scenario, &solution.controller(), 1)?;
//! assert!(outcomes.iter().all(|o| o.channels <= 2 && !o.depleted));
//! # Ok::<(), activerec::Error>(())
//! ```
//!
//! # Repeated readings
//! A real instance returns the same vector when a channel is read twice, so a second reading carries
//! no information. The model offers no observe action any of whose channels was read
//! ([`Pomdp::is_available`]); the world returns the stored symbols if asked anyway and does not count
//! the channel twice in the scores.

use std::collections::BTreeMap;
use std::fmt;
use std::sync::Arc;

use datasets::quantize::Quantizer;
use datasets::{Dataset, Instance};
use discriminative::{DiscObs, LinearModel, Scorer, TrainParams, argmax, margin_reward};
use mcvi_solver::backend::{Expansion, RootBelief, RootSamples, Sample};
use mcvi_solver::base::Handover;
use mcvi_solver::{
    Backend, BaseController, BasePolicy, GraphController, KnownHidden, MixedBackend, SolverParams, WithBase,
};
use pomdp_core::belief::MixedBelief;
use pomdp_core::rng::StreamRng;
use pomdp_core::sim::EvalSettings;
use pomdp_core::{Generative, MixedObservable, Policy, Pomdp, Step, sample_dense};
use rand::Rng;
use resource_constraints::{ActionCosts, Budgeted, BudgetedState, BudgetedVisible, Mode, RcObservation, Resource};
use smallvec::SmallVec;

use crate::{Error, Result};

/// A classifier shared between the model, the world and the baselines.
pub type SharedScorer = Arc<dyn Scorer + Send + Sync>;

fn disc(e: discriminative::Error) -> Error {
    Error::invalid("classifier", e.to_string())
}

/// What one reading acquires: features `features` of sensor `sensor` seen from view `view`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Channel {
    /// A label for tables (`"view 3"`, `"pca2"`).
    pub name: String,
    /// The view.
    pub view: usize,
    /// The sensor.
    pub sensor: usize,
    /// The feature indices within the sensor, in order.
    pub features: Vec<usize>,
}

impl Channel {
    /// Every feature of `sensor` at `view`.
    ///
    /// # Errors
    /// [`Error::Invalid`] for a view or sensor the data set lacks.
    pub fn whole(data: &Dataset, view: usize, sensor: usize, name: impl Into<String>) -> Result<Self> {
        let dim = check_channel_place(data, view, sensor)?;
        Ok(Channel { name: name.into(), view, sensor, features: (0..dim).collect() })
    }

    /// The channel's feature vector in sample `sample` of `data`.
    fn read(&self, data: &Dataset, sample: usize) -> Vec<f64> {
        let f = &data.samples()[sample].features[self.sensor];
        self.features.iter().map(|&i| f[i]).collect()
    }

    /// The channel's vector in an instance (the sample of the instance at the channel's view).
    fn read_instance(&self, data: &Dataset, inst: &Instance) -> Vec<f64> {
        self.read(data, inst.samples[self.view])
    }
}

fn check_channel_place(data: &Dataset, view: usize, sensor: usize) -> Result<usize> {
    if view >= data.n_views() {
        return Err(Error::invalid("channels", format!("view {view} of a {}-view data set", data.n_views())));
    }
    data.sensors()
        .get(sensor)
        .map(|s| s.dim)
        .ok_or_else(|| Error::invalid("channels", format!("sensor {sensor} of {}", data.n_sensors())))
}

/// The classifier trained for each channel (and each joint group).
#[derive(Debug, Clone, PartialEq)]
pub enum ScorerKind {
    /// A linear classifier (SVM or logistic regression) from the `discriminative` crate.
    Linear(TrainParams),
    /// Naive Bayes over per-feature uniform quantizers of `bits` bits with additive smoothing
    /// (eq. (7)): the score of class `c` is `Σ_f log p(q_f(x_f) | c)`.
    NaiveBayes {
        /// Bits of each feature's quantizer.
        bits: u32,
        /// Additive smoothing of the histograms.
        smoothing: f64,
    },
}

/// How a channel's vector becomes a symbol (settings).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SymbolSpec {
    /// A uniform quantizer of `bits` bits over the training range; only for one-feature channels.
    Scalar {
        /// Bits of the quantizer.
        bits: u32,
    },
    /// The channel classifier's decision and its margin quantized into `margin_bins` equal-frequency
    /// bins (on the training vectors): `C · margin_bins` symbols.
    Decision {
        /// Margin bins per decided class.
        margin_bins: usize,
    },
}

/// How a channel's vector becomes a symbol (fitted).
#[derive(Debug, Clone, PartialEq)]
pub enum Symbolizer {
    /// A scalar quantizer of the channel's single feature.
    Scalar(Quantizer),
    /// The channel classifier's decision and a margin bin.
    Decision {
        /// Inner edges of the margin bins.
        margin_edges: Vec<f64>,
        /// The number of classes.
        n_classes: usize,
    },
}

impl Symbolizer {
    /// The number of symbols.
    pub fn levels(&self) -> usize {
        match self {
            Symbolizer::Scalar(q) => q.levels(),
            Symbolizer::Decision { margin_edges, n_classes } => n_classes * (margin_edges.len() + 1),
        }
    }
}

/// The margin of the winning class over the runner-up.
fn entropy(p: &[f64]) -> f64 {
    -p.iter().filter(|&&x| x > 0.0).map(|&x| x * x.ln()).sum::<f64>()
}

fn top_margin(s: &[f64]) -> f64 {
    let top = argmax(s);
    let second = s.iter().enumerate().filter(|&(c, _)| c != top).map(|(_, &v)| v).fold(f64::NEG_INFINITY, f64::max);
    if second.is_finite() { s[top] - second } else { 0.0 }
}

/// The fusion rule of the external classifiers (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fusion {
    /// Eq. (8): the sum of the channels' scores.
    Sum,
    /// Eq. (9) for each action's group of channels (its joint classifier), summed over actions.
    PerAction,
    /// The multi-view SVM: joint classifiers of every pair of channels read, summed.
    Pairs,
}

/// Settings of a [`DcSystem`].
#[derive(Debug, Clone, PartialEq)]
pub struct SystemSettings {
    /// The classifier of each channel and joint group.
    pub scorer: ScorerKind,
    /// How channels are turned into symbols.
    pub symbols: SymbolSpec,
    /// The fusion rule.
    pub fusion: Fusion,
    /// Groups of channels (sorted channel indices, at least two) that get a joint classifier. With
    /// [`Fusion::Pairs`] every pair is added.
    pub joint_groups: Vec<Vec<usize>>,
}

/// The external classifiers of a POMDP-DC and everything derived from them: per channel its
/// classifier, symbolizer, representatives and score table, and the joint classifiers of groups.
/// Fitted on training data only.
pub struct DcSystem {
    n_classes: usize,
    channels: Vec<Channel>,
    fusion: Fusion,
    symbolizers: Vec<Symbolizer>,
    single: Vec<SharedScorer>,
    joint: BTreeMap<Vec<usize>, SharedScorer>,
    /// Per channel: `[symbol][class]` scores of the representatives.
    single_table: Vec<Vec<f64>>,
    /// Per joint group: `[tuple][class]` scores of the concatenated representatives.
    joint_table: BTreeMap<Vec<usize>, Vec<f64>>,
    /// Per channel: `[symbol]` representative vectors.
    reps: Vec<Vec<Vec<f64>>>,
    /// Per channel: the cross-fitted symbol of each training sample at its view.
    train_symbols: Vec<BTreeMap<usize, u16>>,
    /// Per channel: `[symbol][true class][class]` expected cross-fitted scores.
    cond_single: Vec<Vec<f64>>,
    /// Per joint group: `[tuple][true class][class]` expected scores.
    cond_joint: BTreeMap<Vec<usize>, Vec<f64>>,
}

/// Pseudo-counts shrinking the class-conditional expected scores towards the representatives'.
const SHRINK: f64 = 2.0;

/// Folds of the cross-fitted training symbols.
const FOLDS: usize = 5;

impl fmt::Debug for DcSystem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("DcSystem")
            .field("n_classes", &self.n_classes)
            .field("channels", &self.channels)
            .field("fusion", &self.fusion)
            .field("symbolizers", &self.symbolizers)
            .field("joint_groups", &self.joint.keys().collect::<Vec<_>>())
            .finish()
    }
}

/// Naive Bayes over uniformly quantized features, as a [`Scorer`] (log-likelihood per class).
#[derive(Debug, Clone, PartialEq)]
pub struct NbScorer {
    n_classes: usize,
    quantizers: Vec<Quantizer>,
    /// `log p(o | c)` per feature, `[class][symbol]`.
    log_lik: Vec<Vec<f64>>,
}

impl NbScorer {
    /// Fit on row-major `rows` of dimension `dim` with labels.
    ///
    /// # Errors
    /// [`Error::Invalid`] for no rows, a bad smoothing or label; quantizer errors.
    pub fn fit(rows: &[Vec<f64>], labels: &[usize], n_classes: usize, bits: u32, smoothing: f64) -> Result<Self> {
        let dim = rows.first().map(Vec::len).ok_or_else(|| Error::invalid("rows", "no training rows"))?;
        if !(smoothing.is_finite() && smoothing > 0.0) {
            return Err(Error::invalid("smoothing", format!("must be positive, got {smoothing}")));
        }
        if let Some(&l) = labels.iter().find(|&&l| l >= n_classes) {
            return Err(Error::invalid("labels", format!("class {l} of {n_classes}")));
        }
        let mut quantizers = Vec::with_capacity(dim);
        let mut log_lik = Vec::with_capacity(dim);
        for f in 0..dim {
            let col: Vec<f64> = rows.iter().map(|r| r[f]).collect();
            let q = Quantizer::fit_uniform(&col, bits)?;
            let l = q.levels();
            let mut counts = vec![0.0; n_classes * l];
            for (x, &c) in col.iter().zip(labels) {
                counts[c * l + q.quantize(*x)?] += 1.0;
            }
            for row in counts.chunks_mut(l) {
                let n: f64 = row.iter().sum();
                row.iter_mut().for_each(|v| *v = ((*v + smoothing) / (n + smoothing * l as f64)).ln());
            }
            quantizers.push(q);
            log_lik.push(counts);
        }
        Ok(NbScorer { n_classes, quantizers, log_lik })
    }
}

impl Scorer for NbScorer {
    fn n_classes(&self) -> usize {
        self.n_classes
    }
    fn dim(&self) -> usize {
        self.quantizers.len()
    }
    fn scores(&self, x: &[f64], out: &mut [f64]) -> discriminative::Result<()> {
        discriminative::check_score_args(self.quantizers.len(), self.n_classes, x, out)?;
        out.iter_mut().for_each(|v| *v = 0.0);
        for ((q, table), &v) in self.quantizers.iter().zip(&self.log_lik).zip(x) {
            // Finite input was checked above, so quantizing cannot fail.
            let o = q.quantize(v).unwrap_or(0);
            let l = q.levels();
            for (c, s) in out.iter_mut().enumerate() {
                *s += table[c * l + o];
            }
        }
        Ok(())
    }
}

fn fit_scorer<R: Rng + ?Sized>(
    kind: &ScorerKind,
    rows: &[Vec<f64>],
    labels: &[usize],
    n_classes: usize,
    rng: &mut R,
) -> Result<SharedScorer> {
    match kind {
        ScorerKind::Linear(params) => {
            let dim = rows.first().map(Vec::len).ok_or_else(|| Error::invalid("rows", "no training rows"))?;
            let flat: Vec<f64> = rows.iter().flatten().copied().collect();
            let data = discriminative::Dataset::new(flat, dim, labels.to_vec(), n_classes).map_err(disc)?;
            Ok(Arc::new(LinearModel::fit(&data, params, rng).map_err(disc)?))
        }
        ScorerKind::NaiveBayes { bits, smoothing } => {
            Ok(Arc::new(NbScorer::fit(rows, labels, n_classes, *bits, *smoothing)?))
        }
    }
}

/// Row-major index of a tuple of symbols with the given numbers of levels.
fn tuple_index(levels: &[usize], symbols: &[u16]) -> usize {
    levels.iter().zip(symbols).fold(0, |acc, (&l, &o)| acc * l + o as usize)
}

/// The symbols of a tuple index (inverse of [`tuple_index`]).
fn tuple_symbols(levels: &[usize], mut index: usize) -> SmallVec<[u16; 4]> {
    let mut out: SmallVec<[u16; 4]> = SmallVec::from_elem(0, levels.len());
    for (i, &l) in levels.iter().enumerate().rev() {
        out[i] = (index % l) as u16;
        index /= l;
    }
    out
}

/// The largest number of tuples an action's observation space may have.
pub const MAX_TUPLES: usize = 1 << 16;

impl DcSystem {
    /// Fit the classifiers, symbolizers, representatives and score tables.
    ///
    /// Channel classifiers are trained on the samples of `train` at the channel's view; joint
    /// classifiers on `train_instances` (assembled from the training part, as test instances are
    /// from the test part), the row of an instance being the concatenation of its channels' vectors.
    /// The symbols of the training samples that the histograms count are cross-fitted: with decision
    /// symbols, each of five folds is symbolised by a classifier trained on the other four.
    ///
    /// # Errors
    /// [`Error::Invalid`] for no channel, a channel outside the data, a scalar symbolizer on a
    /// multi-feature channel, a bad joint group, no training sample at a channel's view, or too many
    /// tuples; the classifiers' errors.
    pub fn fit<R: Rng + ?Sized>(
        data: &Dataset,
        train: &[usize],
        train_instances: &[Instance],
        channels: Vec<Channel>,
        settings: &SystemSettings,
        rng: &mut R,
    ) -> Result<Self> {
        if channels.is_empty() {
            return Err(Error::invalid("channels", "a POMDP-DC needs at least one channel"));
        }
        for ch in &channels {
            let dim = check_channel_place(data, ch.view, ch.sensor)?;
            if ch.features.is_empty() || ch.features.iter().any(|&f| f >= dim) {
                return Err(Error::invalid("channels", format!("{}: features out of a {dim}-dim sensor", ch.name)));
            }
        }
        let nc = data.n_classes();
        let mut groups = settings.joint_groups.clone();
        if settings.fusion == Fusion::Pairs {
            for i in 0..channels.len() {
                for j in i + 1..channels.len() {
                    groups.push(vec![i, j]);
                }
            }
        }
        for g in &mut groups {
            g.sort_unstable();
            g.dedup();
            if g.len() < 2 || g.iter().any(|&k| k >= channels.len()) {
                return Err(Error::invalid("joint_groups", format!("{g:?} is not a group of two or more channels")));
            }
        }
        groups.sort();
        groups.dedup();
        if !groups.is_empty() && train_instances.is_empty() {
            return Err(Error::invalid("train_instances", "joint classifiers need training instances"));
        }
        let mut single = Vec::new();
        let mut symbolizers = Vec::new();
        let mut reps = Vec::new();
        let mut single_table = Vec::new();
        let mut train_symbols = Vec::new();
        let mut cond_single = Vec::new();
        let mut cond_reps: Vec<Vec<Vec<f64>>> = Vec::new();
        for ch in &channels {
            let idx: Vec<usize> =
                train.iter().copied().filter(|&i| data.samples().get(i).is_some_and(|s| s.view == ch.view)).collect();
            if idx.is_empty() {
                return Err(Error::invalid("train", format!("no training sample at the view of {}", ch.name)));
            }
            let rows: Vec<Vec<f64>> = idx.iter().map(|&i| ch.read(data, i)).collect();
            let labels: Vec<usize> = idx.iter().map(|&i| data.samples()[i].class).collect();
            let scorer = fit_scorer(&settings.scorer, &rows, &labels, nc, rng)?;
            let symbolizer = match settings.symbols {
                SymbolSpec::Scalar { bits } => {
                    if ch.features.len() != 1 {
                        return Err(Error::invalid(
                            "symbols",
                            format!("a scalar quantizer on {} features", ch.features.len()),
                        ));
                    }
                    let col: Vec<f64> = rows.iter().map(|r| r[0]).collect();
                    Symbolizer::Scalar(Quantizer::fit_uniform(&col, bits)?)
                }
                SymbolSpec::Decision { margin_bins } => {
                    if margin_bins == 0 {
                        return Err(Error::invalid("margin_bins", "at least one bin"));
                    }
                    let mut margins = Vec::with_capacity(rows.len());
                    for r in &rows {
                        margins.push(top_margin(&scorer.score_vec(r).map_err(disc)?));
                    }
                    let q = Quantizer::fit_equal_frequency(&margins, margin_bins)?;
                    Symbolizer::Decision { margin_edges: q.edges().to_vec(), n_classes: nc }
                }
            };
            // Cross-fitted symbols and scores of the training samples: each of `FOLDS` folds is
            // scored by a classifier trained on the others. A decision symbol counted with the
            // classifier trained on the same sample would be optimistic (the observation model would
            // believe the classifier is as good as on its training set), and so would its scores.
            let mut held_out = BTreeMap::new();
            let mut oof_scores = vec![Vec::new(); rows.len()];
            for fold in 0..FOLDS {
                let fit_part: Vec<usize> = (0..rows.len()).filter(|j| j % FOLDS != fold).collect();
                let fold_scorer = if fit_part.len() < rows.len() && fit_part.len() >= nc {
                    let fold_rows: Vec<Vec<f64>> = fit_part.iter().map(|&j| rows[j].clone()).collect();
                    let fold_labels: Vec<usize> = fit_part.iter().map(|&j| labels[j]).collect();
                    fit_scorer(&settings.scorer, &fold_rows, &fold_labels, nc, rng)?
                } else {
                    Arc::clone(&scorer)
                };
                for j in (0..rows.len()).filter(|j| j % FOLDS == fold) {
                    held_out.insert(idx[j], symbol_of(&symbolizer, fold_scorer.as_ref(), &rows[j])?);
                    oof_scores[j] = fold_scorer.score_vec(&rows[j]).map_err(disc)?;
                }
            }
            train_symbols.push(held_out);
            let levels = symbolizer.levels();
            // Representatives: the mean training vector of each symbol; an unseen symbol falls back to
            // the quantizer's bin centre (scalar) or the mean vector of its decided class, then of all.
            let dim = ch.features.len();
            let mut sums = vec![vec![0.0; dim]; levels];
            let mut counts = vec![0usize; levels];
            let mut class_sums = vec![vec![0.0; dim]; nc];
            let mut class_counts = vec![0usize; nc];
            for r in &rows {
                let s = symbol_of(&symbolizer, scorer.as_ref(), r)? as usize;
                counts[s] += 1;
                sums[s].iter_mut().zip(r).for_each(|(a, b)| *a += b);
                if let Symbolizer::Decision { .. } = symbolizer {
                    let c = s / (levels / nc);
                    class_counts[c] += 1;
                    class_sums[c].iter_mut().zip(r).for_each(|(a, b)| *a += b);
                }
            }
            let mean_all: Vec<f64> =
                (0..dim).map(|f| rows.iter().map(|r| r[f]).sum::<f64>() / rows.len() as f64).collect();
            let mut ch_reps = Vec::with_capacity(levels);
            for o in 0..levels {
                let rep = if counts[o] > 0 {
                    sums[o].iter().map(|v| v / counts[o] as f64).collect()
                } else {
                    match &symbolizer {
                        Symbolizer::Scalar(q) => vec![q.representative(o)?],
                        Symbolizer::Decision { .. } => {
                            let c = o / (levels / nc);
                            if class_counts[c] > 0 {
                                class_sums[c].iter().map(|v| v / class_counts[c] as f64).collect()
                            } else {
                                mean_all.clone()
                            }
                        }
                    }
                };
                ch_reps.push(rep);
            }
            let mut table = Vec::with_capacity(levels * nc);
            for r in &ch_reps {
                table.extend(scorer.score_vec(r).map_err(disc)?);
            }
            // Class-conditional expected scores `E[s(X) | o, x]` from the cross-fitted scores, shrunk
            // towards the representative's scores with `SHRINK` pseudo-counts.
            let mut cond = Vec::with_capacity(levels * nc * nc);
            let mut sums = vec![vec![0.0; nc]; levels * nc];
            let mut n = vec![0.0; levels * nc];
            let held_out = &train_symbols[train_symbols.len() - 1];
            for (j, &i) in idx.iter().enumerate() {
                let cell = held_out[&i] as usize * nc + labels[j];
                n[cell] += 1.0;
                sums[cell].iter_mut().zip(&oof_scores[j]).for_each(|(a, b)| *a += b);
            }
            for o in 0..levels {
                for x in 0..nc {
                    let cell = o * nc + x;
                    for c in 0..nc {
                        cond.push((sums[cell][c] + SHRINK * table[o * nc + c]) / (n[cell] + SHRINK));
                    }
                }
            }
            cond_single.push(cond);
            // Class-conditional representatives `E[X | o, x]` over the cross-fitted symbols, shrunk
            // towards `r(o)`: the joint classifiers' expected scores are computed from them.
            let mut vsum = vec![vec![0.0; dim]; levels * nc];
            let mut vn = vec![0.0; levels * nc];
            for (j, &i) in idx.iter().enumerate() {
                let cell = held_out[&i] as usize * nc + labels[j];
                vn[cell] += 1.0;
                vsum[cell].iter_mut().zip(&rows[j]).for_each(|(a, b)| *a += b);
            }
            let class_reps: Vec<Vec<f64>> = (0..levels * nc)
                .map(|cell| {
                    let r = &ch_reps[cell / nc];
                    vsum[cell].iter().zip(r).map(|(v, r)| (v + SHRINK * r) / (vn[cell] + SHRINK)).collect()
                })
                .collect();
            cond_reps.push(class_reps);
            single.push(scorer);
            symbolizers.push(symbolizer);
            reps.push(ch_reps);
            single_table.push(table);
        }
        let mut joint = BTreeMap::new();
        let mut joint_table = BTreeMap::new();
        let mut cond_joint = BTreeMap::new();
        for g in groups {
            let levels: Vec<usize> = g.iter().map(|&k| symbolizers[k].levels()).collect();
            let tuples: usize = levels.iter().product();
            if tuples > MAX_TUPLES {
                return Err(Error::invalid(
                    "joint_groups",
                    format!("{g:?} has {tuples} tuples (at most {MAX_TUPLES})"),
                ));
            }
            let rows: Vec<Vec<f64>> = train_instances
                .iter()
                .map(|inst| g.iter().flat_map(|&k| channels[k].read_instance(data, inst)).collect())
                .collect();
            let labels: Vec<usize> = train_instances.iter().map(|i| i.class).collect();
            let scorer = fit_scorer(&settings.scorer, &rows, &labels, nc, rng)?;
            let mut table = Vec::with_capacity(tuples * nc);
            let mut x = Vec::new();
            for t in 0..tuples {
                x.clear();
                for (&k, &o) in g.iter().zip(&tuple_symbols(&levels, t)) {
                    x.extend_from_slice(&reps[k][o as usize]);
                }
                table.extend(scorer.score_vec(&x).map_err(disc)?);
            }
            // Class-conditional expected joint scores: the joint classifier applied to the
            // concatenated class-conditional representatives. For a linear classifier this is the
            // expected score when the channels are independent given the class (as the views of
            // assembled instances are); it needs no joint counts, which a joint alphabet would leave
            // mostly empty.
            let mut sums = Vec::with_capacity(tuples * nc * nc);
            for t in 0..tuples {
                let syms = tuple_symbols(&levels, t);
                for cls in 0..nc {
                    x.clear();
                    for (&k, &o) in g.iter().zip(&syms) {
                        x.extend_from_slice(&cond_reps[k][o as usize * nc + cls]);
                    }
                    sums.extend(scorer.score_vec(&x).map_err(disc)?);
                }
            }
            cond_joint.insert(g.clone(), sums);
            joint.insert(g.clone(), scorer);
            joint_table.insert(g, table);
        }
        Ok(DcSystem {
            n_classes: nc,
            channels,
            fusion: settings.fusion,
            symbolizers,
            single,
            joint,
            single_table,
            joint_table,
            reps,
            train_symbols,
            cond_single,
            cond_joint,
        })
    }

    /// The cross-fitted symbol of training sample `sample` on channel `k` (see [`DcSystem::fit`]), if
    /// it is a training sample at the channel's view.
    pub fn train_symbol(&self, k: usize, sample: usize) -> Option<u16> {
        self.train_symbols.get(k).and_then(|m| m.get(&sample)).copied()
    }

    /// The number of classes.
    pub fn n_classes(&self) -> usize {
        self.n_classes
    }
    /// The channels.
    pub fn channels(&self) -> &[Channel] {
        &self.channels
    }
    /// The fusion rule.
    pub fn fusion(&self) -> Fusion {
        self.fusion
    }
    /// The symbolizer of channel `k`.
    pub fn symbolizer(&self, k: usize) -> &Symbolizer {
        &self.symbolizers[k]
    }
    /// The classifier of channel `k`.
    pub fn scorer(&self, k: usize) -> &SharedScorer {
        &self.single[k]
    }
    /// The joint classifier of a sorted group of channels, if trained.
    pub fn joint_scorer(&self, group: &[usize]) -> Option<&SharedScorer> {
        self.joint.get(group)
    }
    /// The representative vector of symbol `o` of channel `k`.
    pub fn representative(&self, k: usize, o: usize) -> &[f64] {
        &self.reps[k][o]
    }

    /// The symbol of vector `x` read on channel `k`.
    ///
    /// # Errors
    /// [`Error::Invalid`] for a vector of the wrong length or with non-finite values.
    pub fn symbol(&self, k: usize, x: &[f64]) -> Result<u16> {
        symbol_of(&self.symbolizers[k], self.single[k].as_ref(), x)
    }

    fn levels(&self, group: &[usize]) -> SmallVec<[usize; 4]> {
        group.iter().map(|&k| self.symbolizers[k].levels()).collect()
    }

    /// The fused scores of the planning model: the classifiers applied to the representatives of the
    /// symbols read (see the module documentation). `seen` holds `(channel, symbol)` sorted by
    /// channel; `taken` the groups of the observe actions taken.
    pub fn table_scores<'a>(&self, seen: &[(u16, u16)], taken: impl Iterator<Item = &'a [usize]>) -> Vec<f64> {
        self.fused_tables(seen, taken, None)
    }

    /// The expected fused scores of the real vectors given the symbols read and the true class
    /// `class`: as [`DcSystem::table_scores`] with each classifier's score replaced by its mean
    /// (cross-fitted for channel classifiers) over the training vectors of that class with those
    /// symbols, shrunk towards the representatives' score. This is what the planning model's margin
    /// reward uses: a misread symbol of a class usually comes from a vector near the decision
    /// boundary, whose real margin is far smaller than the representative's.
    pub fn expected_scores<'a>(
        &self,
        seen: &[(u16, u16)],
        taken: impl Iterator<Item = &'a [usize]>,
        class: usize,
    ) -> Vec<f64> {
        self.fused_tables(seen, taken, Some(class))
    }

    fn fused_tables<'a>(
        &self,
        seen: &[(u16, u16)],
        taken: impl Iterator<Item = &'a [usize]>,
        class: Option<usize>,
    ) -> Vec<f64> {
        let nc = self.n_classes;
        let mut out = vec![0.0; nc];
        let add = |out: &mut [f64], row: &[f64]| out.iter_mut().zip(row).for_each(|(a, b)| *a += b);
        // Row `t` of a `[tuple][class]` table, or of a `[tuple][true class][class]` one.
        let pick = |t: usize| -> std::ops::Range<usize> {
            match class {
                None => t * nc..(t + 1) * nc,
                Some(x) => (t * nc + x) * nc..(t * nc + x + 1) * nc,
            }
        };
        let single = |k: usize, o: u16| {
            let (p, c) = (&self.single_table[k], &self.cond_single[k]);
            let r = pick(o as usize);
            if class.is_some() { &c[r] } else { &p[r] }
        };
        let joint_row = |g: &[usize], t: usize| -> Option<&[f64]> {
            let (p, c) = (self.joint_table.get(g)?, self.cond_joint.get(g)?);
            let r = pick(t);
            Some(if class.is_some() { &c[r] } else { &p[r] })
        };
        match self.fusion {
            Fusion::Sum => seen.iter().for_each(|&(k, o)| add(&mut out, single(k as usize, o))),
            Fusion::PerAction => {
                for g in taken {
                    if g.len() == 1 {
                        if let Some(&(_, o)) = seen.iter().find(|e| e.0 as usize == g[0]) {
                            add(&mut out, single(g[0], o));
                        }
                        continue;
                    }
                    let syms: Option<SmallVec<[u16; 4]>> =
                        g.iter().map(|&k| seen.iter().find(|e| e.0 as usize == k).map(|e| e.1)).collect();
                    if let Some(syms) = syms
                        && let Some(row) = joint_row(g, tuple_index(&self.levels(g), &syms))
                    {
                        add(&mut out, row);
                    }
                }
            }
            Fusion::Pairs => {
                if seen.len() == 1 {
                    add(&mut out, single(seen[0].0 as usize, seen[0].1));
                }
                for i in 0..seen.len() {
                    for j in i + 1..seen.len() {
                        let (a, b) = (seen[i], seen[j]);
                        let g = [a.0 as usize, b.0 as usize];
                        let t = a.1 as usize * self.symbolizers[g[1]].levels() + b.1 as usize;
                        if let Some(row) = joint_row(&g, t) {
                            add(&mut out, row);
                        }
                    }
                }
            }
        }
        out
    }

    /// The fused scores of real feature vectors: `vectors` holds `(channel, vector)` sorted by
    /// channel, `taken` the groups of the observe actions taken.
    ///
    /// # Errors
    /// [`Error::Invalid`] from the classifiers (a wrong length, a non-finite value), or a joint
    /// group without a classifier.
    pub fn real_scores<'a>(
        &self,
        vectors: &[(usize, Vec<f64>)],
        taken: impl Iterator<Item = &'a [usize]>,
    ) -> Result<Vec<f64>> {
        let nc = self.n_classes;
        let mut out = vec![0.0; nc];
        let mut tmp = vec![0.0; nc];
        let find = |k: usize| vectors.iter().find(|e| e.0 == k).map(|e| e.1.as_slice());
        let mut add_joint = |out: &mut [f64], g: &[usize]| -> Result<()> {
            let scorer =
                self.joint.get(g).ok_or_else(|| Error::invalid("joint_groups", format!("no classifier for {g:?}")))?;
            let mut x = Vec::new();
            for &k in g {
                x.extend_from_slice(find(k).ok_or_else(|| Error::invalid("vectors", format!("channel {k} unread")))?);
            }
            scorer.scores(&x, &mut tmp).map_err(disc)?;
            out.iter_mut().zip(&tmp).for_each(|(a, b)| *a += b);
            Ok(())
        };
        let single = |out: &mut [f64], k: usize, x: &[f64]| -> Result<()> {
            let s = self.single[k].score_vec(x).map_err(disc)?;
            out.iter_mut().zip(&s).for_each(|(a, b)| *a += b);
            Ok(())
        };
        match self.fusion {
            Fusion::Sum => {
                for (k, x) in vectors {
                    single(&mut out, *k, x)?;
                }
            }
            Fusion::PerAction => {
                for g in taken {
                    if g.len() == 1 {
                        if let Some(x) = find(g[0]) {
                            single(&mut out, g[0], x)?;
                        }
                    } else {
                        add_joint(&mut out, g)?;
                    }
                }
            }
            Fusion::Pairs => {
                if vectors.len() == 1 {
                    single(&mut out, vectors[0].0, &vectors[0].1)?;
                }
                for i in 0..vectors.len() {
                    for j in i + 1..vectors.len() {
                        add_joint(&mut out, &[vectors[i].0, vectors[j].0])?;
                    }
                }
            }
        }
        Ok(out)
    }
}

fn symbol_of(symbolizer: &Symbolizer, scorer: &(dyn Scorer + Send + Sync), x: &[f64]) -> Result<u16> {
    match symbolizer {
        Symbolizer::Scalar(q) => {
            if x.len() != 1 {
                return Err(Error::invalid("vector", format!("a scalar channel read {} values", x.len())));
            }
            Ok(q.quantize(x[0])? as u16)
        }
        Symbolizer::Decision { margin_edges, .. } => {
            let s = scorer.score_vec(x).map_err(disc)?;
            let m = top_margin(&s);
            let bin = margin_edges.iter().filter(|&&e| e <= m).count();
            Ok((argmax(&s) * (margin_edges.len() + 1) + bin) as u16)
        }
    }
}

/// An action of the POMDP-DC.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DcAct {
    /// Acquire the channels of group `g` (a meta-observation when the group has several).
    Observe(usize),
    /// Stop and recognise by the fused scores (eq. (8) or (9)).
    Classify,
}

/// An observation of the POMDP-DC.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DcObs {
    /// The index of the tuple of symbols of an observe action's channels (row-major, channels in
    /// increasing order).
    Tuple(u32),
    /// The dummy observation o_d of the classify action.
    Nothing,
}

/// The readings kept in the visible part, inline (states are cloned at every simulated step).
pub type DcSeen = SmallVec<[(u16, u16); 8]>;

/// The visible part of a POMDP-DC state.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DcVisible {
    /// `(channel, symbol)` of the channels read, sorted by channel.
    pub seen: DcSeen,
    /// The observe actions taken (their group indices), in order.
    pub taken: SmallVec<[u16; 8]>,
    /// The label recognised, once classified.
    pub label: Option<usize>,
}

impl DcVisible {
    /// The symbol read on channel `k`, if any.
    pub fn symbol(&self, k: usize) -> Option<u16> {
        self.seen.binary_search_by_key(&(k as u16), |e| e.0).ok().map(|i| self.seen[i].1)
    }

    fn record(&mut self, k: usize, o: u16) {
        if let Err(i) = self.seen.binary_search_by_key(&(k as u16), |e| e.0) {
            self.seen.insert(i, (k as u16, o));
        }
    }
}

/// A state of the POMDP-DC: the hidden class and the visible part.
#[derive(Debug, Clone, PartialEq)]
pub struct DcState {
    /// The hidden class X.
    pub class: usize,
    /// The visible part.
    pub visible: DcVisible,
}

/// The reward of the classify action.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DcReward {
    /// The margin reward of eq. (10) with minimum required margin `delta`.
    Margin {
        /// δ > 0 (the paper's 0.8).
        delta: f64,
    },
    /// `reward` (r_c) for a correct decision, 0 otherwise: the conventional POMDP's reward.
    Correct {
        /// r_c > 0.
        reward: f64,
    },
}

impl DcReward {
    /// The paper's default: the margin reward with δ = 0.8.
    pub const PAPER: DcReward = DcReward::Margin { delta: 0.8 };

    /// The most a classify action can earn (δ or r_c): an upper bound on any state's value.
    pub fn max(&self) -> f64 {
        match *self {
            DcReward::Margin { delta } => delta,
            DcReward::Correct { reward } => reward,
        }
    }

    fn check(&self) -> Result<()> {
        let v = self.max();
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(Error::invalid("reward", format!("delta / r_c must be positive and finite, got {v}")))
        }
    }

    /// The reward of recognising with `scores` when the class is `class`.
    pub fn of(&self, scores: &[f64], class: usize) -> f64 {
        match *self {
            // Scores are finite and there are at least two classes (checked when the model is built).
            DcReward::Margin { delta } => margin_reward(scores, class, delta).unwrap_or(0.0),
            DcReward::Correct { reward } => {
                if argmax(scores) == class {
                    reward
                } else {
                    0.0
                }
            }
        }
    }
}

/// The observation model of a POMDP-DC.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ObservationKind {
    /// Smoothed histograms of the symbols per class and channel (additive `smoothing`); a
    /// meta-observation's joint histogram is shrunk towards the product of its channels' histograms
    /// with `shrinkage` pseudo-counts: `p(t | c) = (n_c(t) + β Π_k p_k(o_k | c)) / (n_c + β)`.
    Histogram {
        /// Additive smoothing α of the channel histograms.
        smoothing: f64,
        /// Pseudo-counts β of the product prior of joint histograms.
        shrinkage: f64,
    },
    /// DiscObs: `p(t | c) ∝ exp(s_c(r_t) / temperature)` with the group's joint classifier when it has
    /// one, else the product of its channels' DiscObs.
    DiscObs {
        /// The temperature (1 is the paper's model).
        temperature: f64,
    },
}

impl ObservationKind {
    /// Histograms with α = 0.1 and β = 20.
    pub const HISTOGRAM: ObservationKind = ObservationKind::Histogram { smoothing: 0.1, shrinkage: 20.0 };
}

/// The POMDP-DC (see the module documentation).
#[derive(Debug, Clone)]
pub struct DcModel {
    sys: Arc<DcSystem>,
    groups: Vec<Vec<usize>>,
    actions: Vec<DcAct>,
    /// Per observe action: `[class][tuple]`.
    obs: Vec<Vec<f64>>,
    tuples: Vec<usize>,
    /// Per observe action: `[class][rank]`, the tuples in decreasing probability under the class.
    by_probability: Vec<Vec<u32>>,
    /// Per observe action: `[class]`, the entropy of `p(. | class)`.
    row_entropy: Vec<Vec<f64>>,
    reward: DcReward,
    prior: Vec<f64>,
    min_readings: usize,
}

impl DcModel {
    /// A model with one observe action per group (sorted channel indices) and a classify action.
    /// Histograms are counted on the samples of `train` (single channels) and on `train_instances`
    /// (meta-observations). The class prior is uniform, as in the paper's instance assembly.
    ///
    /// # Errors
    /// [`Error::Invalid`] for no group, an empty group or one naming an unknown channel, a group
    /// with too many tuples, a meta-observation whose score the fusion rule cannot compute, fewer
    /// than two classes, a bad reward or observation setting; the classifiers' errors.
    pub fn new(
        sys: Arc<DcSystem>,
        data: &Dataset,
        train: &[usize],
        train_instances: &[Instance],
        groups: Vec<Vec<usize>>,
        kind: ObservationKind,
        reward: DcReward,
    ) -> Result<Self> {
        reward.check()?;
        let nc = sys.n_classes;
        if nc < 2 {
            return Err(Error::invalid("classes", "recognition needs at least two classes"));
        }
        if groups.is_empty() {
            return Err(Error::invalid("groups", "a POMDP-DC needs at least one observe action"));
        }
        let mut sorted = Vec::with_capacity(groups.len());
        for mut g in groups {
            g.sort_unstable();
            g.dedup();
            if g.is_empty() || g.iter().any(|&k| k >= sys.channels.len()) {
                return Err(Error::invalid("groups", format!("{g:?} names no channel or an unknown one")));
            }
            if sys.fusion == Fusion::PerAction && g.len() > 1 && !sys.joint.contains_key(&g) {
                return Err(Error::invalid("groups", format!("{g:?} has no joint classifier for PerAction fusion")));
            }
            let t: usize = sys.levels(&g).iter().product();
            if t > MAX_TUPLES {
                return Err(Error::invalid("groups", format!("{g:?} has {t} tuples (at most {MAX_TUPLES})")));
            }
            sorted.push(g);
        }
        // Channel histograms (or DiscObs rows) first: meta-observations are built from them.
        let channel_rows = |k: usize| -> Result<Vec<f64>> {
            let l = sys.symbolizers[k].levels();
            match kind {
                ObservationKind::Histogram { smoothing, .. } => {
                    if !(smoothing.is_finite() && smoothing > 0.0) {
                        return Err(Error::invalid("smoothing", format!("must be positive, got {smoothing}")));
                    }
                    let ch = &sys.channels[k];
                    let mut counts = vec![0.0; nc * l];
                    for &i in train {
                        let s = &data.samples()[i];
                        if s.view == ch.view {
                            let o = match sys.train_symbol(k, i) {
                                Some(o) => o,
                                None => sys.symbol(k, &ch.read(data, i))?,
                            };
                            counts[s.class * l + o as usize] += 1.0;
                        }
                    }
                    for row in counts.chunks_mut(l) {
                        let n: f64 = row.iter().sum();
                        row.iter_mut().for_each(|v| *v = (*v + smoothing) / (n + smoothing * l as f64));
                    }
                    Ok(counts)
                }
                ObservationKind::DiscObs { temperature } => {
                    let flat: Vec<f64> = sys.reps[k].iter().flatten().copied().collect();
                    Ok(DiscObs::from_scorer(sys.single[k].as_ref(), &flat, temperature).map_err(disc)?.table().to_vec())
                }
            }
        };
        let mut per_channel: BTreeMap<usize, Vec<f64>> = BTreeMap::new();
        for &k in sorted.iter().flatten() {
            if let std::collections::btree_map::Entry::Vacant(e) = per_channel.entry(k) {
                e.insert(channel_rows(k)?);
            }
        }
        let mut obs = Vec::with_capacity(sorted.len());
        let mut tuples = Vec::with_capacity(sorted.len());
        for g in &sorted {
            let levels = sys.levels(g);
            let t: usize = levels.iter().product();
            let product = |c: usize, ti: usize| -> f64 {
                g.iter()
                    .zip(&tuple_symbols(&levels, ti))
                    .map(|(&k, &o)| per_channel[&k][c * sys.symbolizers[k].levels() + o as usize])
                    .product()
            };
            let table = if g.len() == 1 {
                per_channel[&g[0]].clone()
            } else {
                match kind {
                    ObservationKind::Histogram { shrinkage, .. } => {
                        if !(shrinkage.is_finite() && shrinkage > 0.0) {
                            return Err(Error::invalid("shrinkage", format!("must be positive, got {shrinkage}")));
                        }
                        let mut counts = vec![0.0; nc * t];
                        let mut n = vec![0.0; nc];
                        for inst in train_instances {
                            let syms: SmallVec<[u16; 4]> = g
                                .iter()
                                .map(|&k| {
                                    let sample = inst.samples[sys.channels[k].view];
                                    match sys.train_symbol(k, sample) {
                                        Some(o) => Ok(o),
                                        None => sys.symbol(k, &sys.channels[k].read_instance(data, inst)),
                                    }
                                })
                                .collect::<Result<_>>()?;
                            counts[inst.class * t + tuple_index(&levels, &syms)] += 1.0;
                            n[inst.class] += 1.0;
                        }
                        for c in 0..nc {
                            for ti in 0..t {
                                let v = &mut counts[c * t + ti];
                                *v = (*v + shrinkage * product(c, ti)) / (n[c] + shrinkage);
                            }
                        }
                        counts
                    }
                    ObservationKind::DiscObs { temperature } => match sys.joint.get(g) {
                        Some(scorer) => {
                            let mut flat = Vec::new();
                            for ti in 0..t {
                                for (&k, &o) in g.iter().zip(&tuple_symbols(&levels, ti)) {
                                    flat.extend_from_slice(&sys.reps[k][o as usize]);
                                }
                            }
                            DiscObs::from_scorer(scorer.as_ref(), &flat, temperature).map_err(disc)?.table().to_vec()
                        }
                        None => (0..nc * t).map(|i| product(i / t, i % t)).collect(),
                    },
                }
            };
            obs.push(table);
            tuples.push(t);
        }
        let mut actions: Vec<DcAct> = (0..sorted.len()).map(DcAct::Observe).collect();
        actions.push(DcAct::Classify);
        let by_probability = obs
            .iter()
            .zip(&tuples)
            .map(|(table, &t)| {
                let mut ranks = Vec::with_capacity(table.len());
                for row in table.chunks(t) {
                    let mut order: Vec<u32> = (0..t as u32).collect();
                    order.sort_by(|&x, &y| row[y as usize].total_cmp(&row[x as usize]).then(x.cmp(&y)));
                    ranks.extend(order);
                }
                ranks
            })
            .collect();
        let row_entropy = obs.iter().zip(&tuples).map(|(table, &t)| table.chunks(t).map(entropy).collect()).collect();
        Ok(DcModel {
            sys,
            groups: sorted,
            actions,
            obs,
            tuples,
            by_probability,
            row_entropy,
            reward,
            prior: vec![1.0 / nc as f64; nc],
            min_readings: 0,
        })
    }

    /// The model in which classify is offered only once at least `n` channels were read (or every
    /// channel was): the experiments' "recognise from n actively selected views", where the policy
    /// chooses which views but not how many. With the observation budget at least `n` and a
    /// single-channel action for every channel, some action is always available.
    ///
    /// # Errors
    /// [`Error::Invalid`] if `n` exceeds the number of channels.
    pub fn with_min_readings(mut self, n: usize) -> Result<Self> {
        let k = self.sys.channels.len();
        if n > k {
            return Err(Error::invalid("min_readings", format!("{n} readings asked of {k} channels")));
        }
        self.min_readings = n;
        Ok(self)
    }

    /// The fewest channels read before classify is offered ([`DcModel::with_min_readings`]).
    pub fn min_readings(&self) -> usize {
        self.min_readings
    }

    /// The classifiers.
    pub fn system(&self) -> &Arc<DcSystem> {
        &self.sys
    }
    /// The channel groups of the observe actions.
    pub fn groups(&self) -> &[Vec<usize>] {
        &self.groups
    }
    /// The reward.
    pub fn reward(&self) -> DcReward {
        self.reward
    }
    /// `p(. | class)` over the tuples of observe action `a`.
    pub fn observation_row(&self, a: usize, class: usize) -> &[f64] {
        &self.obs[a][class * self.tuples[a]..(class + 1) * self.tuples[a]]
    }

    /// The fused scores the planning model assigns to a visible part.
    pub fn scores(&self, v: &DcVisible) -> Vec<f64> {
        self.sys.table_scores(&v.seen, v.taken.iter().map(|&a| self.groups[a as usize].as_slice()))
    }

    /// The reward of the classify action from visible part `v` when the class is `class`: eq. (10)
    /// (or r_c for a correct decision) on the expected fused scores of the real vectors given the
    /// symbols read and the class ([`DcSystem::expected_scores`]).
    pub fn classify_reward(&self, v: &DcVisible, class: usize) -> f64 {
        let s = self.sys.expected_scores(&v.seen, v.taken.iter().map(|&a| self.groups[a as usize].as_slice()), class);
        self.reward.of(&s, class)
    }

    /// Whether observe action `a` would read a channel read before.
    pub fn is_repeat(&self, v: &DcVisible, a: usize) -> bool {
        self.groups[a].iter().any(|&k| v.symbol(k).is_some())
    }

    /// The tuple index of the symbols group `a` read in `v`, if every channel of it was read.
    fn tuple_read(&self, v: &DcVisible, a: usize) -> Option<usize> {
        let syms: Option<SmallVec<[u16; 4]>> = self.groups[a].iter().map(|&k| v.symbol(k)).collect();
        syms.map(|syms| tuple_index(&self.sys.levels(&self.groups[a]), &syms))
    }

    /// The expected information gain about the class of observe action `a` under class belief `b`
    /// (Denzler and Brown's criterion \[5\] on this model's observation distributions):
    /// `H(Σ_c b(c) p(. | a, c)) - Σ_c b(c) H(p(. | a, c))`, in nats.
    pub fn information_gain(&self, b: &[f64], a: usize) -> f64 {
        let t = self.tuples[a];
        let mut mix = vec![0.0; t];
        let mut conditional = 0.0;
        for (c, &p) in b.iter().enumerate() {
            if p <= 0.0 {
                continue;
            }
            conditional += p * self.row_entropy[a][c];
            mix.iter_mut().zip(self.observation_row(a, c)).for_each(|(m, &q)| *m += p * q);
        }
        (entropy(&mix) - conditional).max(0.0)
    }

    /// The exact class posterior at visible part `v`: the uniform prior times the likelihood of the
    /// tuple each observe action taken returned. A visible part the model gives probability zero
    /// (which no episode of it reaches) returns the prior.
    pub fn posterior(&self, v: &DcVisible) -> Vec<f64> {
        let mut b = self.prior.clone();
        for &a in &v.taken {
            let a = a as usize;
            if let Some(t) = self.tuple_read(v, a) {
                b.iter_mut().enumerate().for_each(|(c, p)| *p *= self.observation_row(a, c)[t]);
            }
        }
        let z: f64 = b.iter().sum();
        if z > 0.0 && z.is_finite() {
            b.iter_mut().for_each(|p| *p /= z);
            b
        } else {
            self.prior.clone()
        }
    }

    /// The expected classify reward after observe action `a` from visible part `v` with class
    /// belief `b`: `Σ_c b(c) Σ_t p(t | a, c) R(v ⊕ (a, t), c)`, visiting per class the tuples in
    /// decreasing probability until `mass` of it is covered, and skipping classes of belief below
    /// [`LOOKAHEAD_SKIP`] (with `mass = 1` the error is below `C · LOOKAHEAD_SKIP · δ`).
    ///
    /// ```
    /// # use activerec::dc_experiments::{DcData, singles, svm};
    /// # use activerec::dc::{DcModel, DcReward, DcVisible, Fusion, ObservationKind};
    /// # use activerec::experiments::Options;
    /// # use datasets::synthetic::{self, VehicleConfig};
    /// # use rand::SeedableRng;
    /// # let cfg = VehicleConfig { n_classes: 3, n_views: 3, dim: 8, samples_per_cell: 12, ..VehicleConfig::mstar_like() };
    /// # let raw = synthetic::vehicles(&cfg, &mut rand::rngs::StdRng::seed_from_u64(1))?;
    /// # let mut opts = Options::quick();
    /// # opts.test_instances = 20;
    /// # opts.tuning_instances = 20;
    /// # let d = DcData::prepare(&raw, "tiny", 3, 0.5, true, &opts, 0)?;
    /// let sys = d.system(svm(), Fusion::Sum, Vec::new(), &opts, 1)?;
    /// let m = DcModel::new(sys, &d.data, &d.train, &d.train_instances, singles(3), ObservationKind::HISTOGRAM, DcReward::PAPER)?;
    /// use activerec::dc::{DcAct, DcObs};
    /// let v = DcVisible::default();
    /// let b = m.posterior(&v);
    /// // With the whole mass it is the expectation over every tuple of view 0.
    /// let mut exact = 0.0;
    /// for c in 0..3 {
    ///     for (t, &p) in m.observation_row(0, c).iter().enumerate() {
    ///         let next = m.advance(&v, &DcAct::Observe(0), &DcObs::Tuple(t as u32));
    ///         exact += b[c] * p * m.classify_reward(&next, c);
    ///     }
    /// }
    /// assert!((m.lookahead(&v, &b, 0, 1.0) - exact).abs() < 1e-9);
    /// # Ok::<(), activerec::Error>(())
    /// ```
    pub fn lookahead(&self, v: &DcVisible, b: &[f64], a: usize, mass: f64) -> f64 {
        let t_count = self.tuples[a];
        let mut total = 0.0;
        for (c, &p) in b.iter().enumerate() {
            if p < LOOKAHEAD_SKIP {
                continue;
            }
            let row = self.observation_row(a, c);
            let mut covered = 0.0;
            let mut sum = 0.0;
            for &t in &self.by_probability[a][c * t_count..(c + 1) * t_count] {
                if covered >= mass {
                    break;
                }
                let q = row[t as usize];
                covered += q;
                let next = self.advance(v, &DcAct::Observe(a), &DcObs::Tuple(t));
                sum += q * self.classify_reward(&next, c);
            }
            total += p * sum;
        }
        total
    }

    /// The visible part after `action` produced `observation` (shared by `step` and
    /// `next_visible`, so the two cannot disagree).
    pub fn advance(&self, v: &DcVisible, action: &DcAct, observation: &DcObs) -> DcVisible {
        let mut next = v.clone();
        match (*action, *observation) {
            (DcAct::Observe(a), DcObs::Tuple(t)) if !self.is_repeat(v, a) => {
                let levels = self.sys.levels(&self.groups[a]);
                for (&k, &o) in self.groups[a].iter().zip(&tuple_symbols(&levels, t as usize)) {
                    next.record(k, o);
                }
                next.taken.push(a as u16);
            }
            (DcAct::Classify, _) => next.label = Some(argmax(&self.scores(v))),
            _ => {}
        }
        next
    }
}

impl Pomdp for DcModel {
    type State = DcState;
    type Action = DcAct;
    type Observation = DcObs;

    fn actions(&self) -> &[DcAct] {
        &self.actions
    }
    fn discount(&self) -> f64 {
        1.0
    }
    fn is_terminal(&self, s: &DcState) -> bool {
        s.visible.label.is_some()
    }
    /// An observe action reading a channel read before is not offered, nor classify before
    /// [`DcModel::min_readings`] channels were read.
    fn is_available(&self, s: &DcState, a: &DcAct) -> bool {
        let read = s.visible.seen.len();
        match a {
            DcAct::Observe(g) => !self.is_repeat(&s.visible, *g),
            DcAct::Classify => read >= self.min_readings || read == self.sys.channels.len(),
        }
    }
}

impl Generative for DcModel {
    fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> DcState {
        DcState { class: sample_dense(&self.prior, 1.0, rng), visible: DcVisible::default() }
    }

    fn step<R: Rng + ?Sized>(&self, s: &DcState, a: &DcAct, rng: &mut R) -> Step<DcState, DcObs> {
        let v = &s.visible;
        let (observation, reward) = match *a {
            DcAct::Observe(g) => {
                let t = if self.is_repeat(v, g) {
                    let syms: SmallVec<[u16; 4]> = self.groups[g].iter().map(|&k| v.symbol(k).unwrap_or(0)).collect();
                    tuple_index(&self.sys.levels(&self.groups[g]), &syms)
                } else {
                    sample_dense(self.observation_row(g, s.class), 1.0, rng)
                };
                (DcObs::Tuple(t as u32), 0.0)
            }
            DcAct::Classify => (DcObs::Nothing, self.classify_reward(v, s.class)),
        };
        let visible = self.advance(v, a, &observation);
        let terminal = visible.label.is_some();
        Step { next: DcState { class: s.class, visible }, observation, reward, terminal }
    }
}

impl MixedObservable for DcModel {
    type Visible = DcVisible;

    fn hidden_count(&self) -> usize {
        self.sys.n_classes
    }
    fn visible(&self, s: &DcState) -> DcVisible {
        s.visible.clone()
    }
    fn hidden(&self, s: &DcState) -> usize {
        s.class
    }
    fn compose(&self, v: &DcVisible, h: usize) -> DcState {
        DcState { class: h, visible: v.clone() }
    }
    fn initial_visible(&self, _: Option<&DcObs>) -> DcVisible {
        DcVisible::default()
    }
    fn initial_hidden(&self, _: &DcVisible) -> Vec<f64> {
        self.prior.clone()
    }
    fn next_visible(&self, v: &DcVisible, a: &DcAct, o: &DcObs) -> DcVisible {
        self.advance(v, a, o)
    }
    fn hidden_likelihood(&self, v: &DcVisible, a: &DcAct, h: usize, o: &DcObs) -> f64 {
        match (a, o) {
            (DcAct::Observe(g), DcObs::Tuple(t)) => {
                if self.is_repeat(v, *g) {
                    let syms: SmallVec<[u16; 4]> = self.groups[*g].iter().map(|&k| v.symbol(k).unwrap_or(0)).collect();
                    let stored = tuple_index(&self.sys.levels(&self.groups[*g]), &syms);
                    return f64::from(u8::from(stored == *t as usize));
                }
                self.observation_row(*g, h).get(*t as usize).copied().unwrap_or(0.0)
            }
            (DcAct::Classify, DcObs::Nothing) => 1.0,
            _ => 0.0,
        }
    }
}

/// The state of the world of held-out instances.
#[derive(Debug, Clone, PartialEq)]
pub struct DcWorldState {
    /// The instance's index.
    pub instance: usize,
    /// What the platform knows (as in the model).
    pub visible: DcVisible,
}

/// Held-out instances with the planning model's actions and observations: reading a channel returns
/// the symbol of the instance's real feature vector (the same every time), and the classify action
/// recognises by the classifiers' fused scores of the real vectors.
#[derive(Debug, Clone)]
pub struct DcWorld {
    sys: Arc<DcSystem>,
    data: Arc<Dataset>,
    groups: Vec<Vec<usize>>,
    actions: Vec<DcAct>,
    instances: Vec<Instance>,
    reward: DcReward,
}

impl DcWorld {
    /// The world of `instances` of `data` with the actions of `model`.
    ///
    /// # Errors
    /// [`Error::Invalid`] for an instance without one sample per view, or naming a sample out of
    /// range.
    pub fn new(model: &DcModel, data: Arc<Dataset>, instances: Vec<Instance>) -> Result<Self> {
        for (i, inst) in instances.iter().enumerate() {
            if inst.samples.len() != data.n_views() || inst.samples.iter().any(|&s| s >= data.len()) {
                return Err(Error::invalid("instances", format!("instance {i} does not name one sample per view")));
            }
            if inst.class >= data.n_classes() {
                return Err(Error::invalid("instances", format!("instance {i} has class {}", inst.class)));
            }
        }
        Ok(DcWorld {
            sys: Arc::clone(&model.sys),
            data,
            groups: model.groups.clone(),
            actions: model.actions.clone(),
            instances,
            reward: model.reward,
        })
    }

    /// The instances.
    pub fn instances(&self) -> &[Instance] {
        &self.instances
    }

    /// The start state of instance `i`.
    pub fn start(&self, i: usize) -> DcWorldState {
        DcWorldState { instance: i, visible: DcVisible::default() }
    }

    /// The true class of a state's instance.
    pub fn class_of(&self, s: &DcWorldState) -> usize {
        self.instances[s.instance].class
    }

    /// The fused scores of the real vectors of the channels read by the first `actions` observe
    /// actions of `v` (all of them with `usize::MAX`).
    ///
    /// # Errors
    /// From [`DcSystem::real_scores`].
    pub fn real_scores(&self, instance: usize, v: &DcVisible, actions: usize) -> Result<Vec<f64>> {
        let inst = &self.instances[instance];
        let taken: Vec<&[usize]> = v.taken.iter().take(actions).map(|&a| self.groups[a as usize].as_slice()).collect();
        let mut channels: Vec<usize> = taken.iter().flat_map(|g| g.iter().copied()).collect();
        channels.sort_unstable();
        channels.dedup();
        let vectors: Vec<(usize, Vec<f64>)> =
            channels.into_iter().map(|k| (k, self.sys.channels[k].read_instance(&self.data, inst))).collect();
        self.sys.real_scores(&vectors, taken.into_iter())
    }
}

impl Pomdp for DcWorld {
    type State = DcWorldState;
    type Action = DcAct;
    type Observation = DcObs;

    fn actions(&self) -> &[DcAct] {
        &self.actions
    }
    fn discount(&self) -> f64 {
        1.0
    }
    fn is_terminal(&self, s: &DcWorldState) -> bool {
        s.visible.label.is_some()
    }
}

impl Generative for DcWorld {
    fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> DcWorldState {
        use rand::RngExt;
        self.start(rng.random_range(0..self.instances.len()))
    }

    fn step<R: Rng + ?Sized>(&self, s: &DcWorldState, a: &DcAct, _rng: &mut R) -> Step<DcWorldState, DcObs> {
        let mut next = s.clone();
        let inst = &self.instances[s.instance];
        let (observation, reward) = match *a {
            DcAct::Observe(g) => {
                let group = &self.groups[g];
                let syms: SmallVec<[u16; 4]> = group
                    .iter()
                    .map(|&k| {
                        s.visible.symbol(k).unwrap_or_else(|| {
                            let x = self.sys.channels[k].read_instance(&self.data, inst);
                            // Dataset values are finite and of the channel's length, so this cannot fail.
                            self.sys.symbol(k, &x).unwrap_or(0)
                        })
                    })
                    .collect();
                if group.iter().all(|&k| s.visible.symbol(k).is_none()) {
                    for (&k, &o) in group.iter().zip(&syms) {
                        next.visible.record(k, o);
                    }
                    next.visible.taken.push(g as u16);
                }
                (DcObs::Tuple(tuple_index(&self.sys.levels(group), &syms) as u32), 0.0)
            }
            DcAct::Classify => {
                let scores = self.real_scores(s.instance, &s.visible, usize::MAX).unwrap_or_else(|_| vec![0.0; 2]);
                next.visible.label = Some(argmax(&scores));
                (DcObs::Nothing, self.reward.of(&scores, inst.class))
            }
        };
        let terminal = next.visible.label.is_some();
        Step { next, observation, reward, terminal }
    }
}

/// The budgeted planning model: POMDP-DC with a budget on the number of observations.
pub type DcRcModel = Budgeted<DcModel, ActionCosts>;
/// The budgeted world of held-out instances.
pub type DcRcWorld = Budgeted<DcWorld, ActionCosts>;

/// The observation costs of a model's actions: `|G|` for an observe action of group `G` (the
/// resources of a meta-observation aggregated, Sec. 3.2), 0 for classify.
pub fn observation_costs(groups: &[Vec<usize>]) -> Vec<Vec<f64>> {
    let mut t: Vec<Vec<f64>> = groups.iter().map(|g| vec![g.len() as f64]).collect();
    t.push(vec![0.0]);
    t
}

/// Wrap a model (or a world with the same actions) with a budget of `observations` readings.
/// The planning model is masked (actions that do not fit are not offered, so the solver never
/// explores them); the world keeps the paper's penalty form, so a policy that overspends is refused
/// and counted as depleted.
///
/// # Errors
/// From the budget wrapper.
pub fn budgeted<M: Pomdp<Action = DcAct>>(
    inner: M,
    groups: &[Vec<usize>],
    observations: u64,
    masking: bool,
) -> Result<Budgeted<M, ActionCosts>> {
    let resource = Resource::integer("observations", "count", observations)?;
    let rc = Budgeted::with_table(inner, vec![resource], observation_costs(groups), -5.0)?;
    Ok(rc.with_mode(if masking { Mode::Masking } else { Mode::Penalty }))
}

/// A POMDP-DC scenario: the budgeted planning model and the budgeted world of test instances.
#[derive(Debug, Clone)]
pub struct DcScenario {
    /// The budgeted planning model.
    pub model: DcRcModel,
    /// The budgeted world.
    pub world: DcRcWorld,
    /// One start per test instance.
    pub starts: Vec<BudgetedState<DcWorldState>>,
}

impl DcScenario {
    /// Budget `model` and a world of `test` instances with `observations` readings.
    ///
    /// # Errors
    /// From [`DcWorld::new`] and [`budgeted`].
    pub fn new(model: DcModel, data: Arc<Dataset>, test: Vec<Instance>, observations: u64) -> Result<Self> {
        let world = DcWorld::new(&model, data, test)?;
        let groups = model.groups.clone();
        let starts_inner: Vec<DcWorldState> = (0..world.instances.len()).map(|i| world.start(i)).collect();
        let world = budgeted(world, &groups, observations, false)?;
        let starts = starts_inner.into_iter().map(|s| world.start(s)).collect();
        Ok(DcScenario { model: budgeted(model, &groups, observations, true)?, world, starts })
    }

    /// The inner planning model.
    pub fn dc(&self) -> &DcModel {
        self.model.inner()
    }
}

/// What one test episode of a POMDP-DC policy produced.
#[derive(Debug, Clone, PartialEq)]
pub struct DcOutcome {
    /// Whether the recognised label was the class.
    pub correct: bool,
    /// Whether the budget was overspent (the world refused an action).
    pub depleted: bool,
    /// Channels read.
    pub channels: usize,
    /// Readings of the budget left.
    pub remaining: f64,
    /// Actions taken.
    pub steps: usize,
    /// After each observe action: the channels read so far and whether the fused scores of the real
    /// vectors read so far recognise the class (for accuracy against the number of features, Fig. 8).
    pub progress: Vec<(usize, bool)>,
    /// The observe actions taken, in order.
    pub taken: Vec<usize>,
}

/// Run `policy` (planned on the scenario's model) on every test instance.
///
/// # Errors
/// [`Error::Core`] naming the first episode that failed.
pub fn evaluate<P>(scenario: &DcScenario, policy: &P, seed: u64) -> Result<Vec<DcOutcome>>
where
    P: Policy<DcRcModel> + Clone + Send + Sync,
{
    let settings = EvalSettings { episodes: scenario.starts.len(), max_steps: 1000, seed };
    let world = scenario.world.inner();
    let out = pomdp_core::sim::simulate_starts_in(
        &scenario.world,
        &scenario.model,
        policy,
        &scenario.starts,
        &settings,
        |_, out| {
            let s = out.final_state.inner();
            let class = world.class_of(s);
            let mut progress = Vec::new();
            let mut read = 0;
            for (j, &a) in s.visible.taken.iter().enumerate() {
                read += world.groups[a as usize].len();
                let ok = world.real_scores(s.instance, &s.visible, j + 1).map(|sc| argmax(&sc) == class);
                progress.push((read, ok.unwrap_or(false)));
            }
            DcOutcome {
                correct: s.visible.label == Some(class),
                depleted: out.final_state.is_depleted(),
                channels: s.visible.seen.len(),
                remaining: out.final_state.remaining()[0],
                steps: out.steps,
                progress,
                taken: s.visible.taken.iter().map(|&a| a as usize).collect(),
            }
        },
    )?;
    Ok(out)
}

/// Settings of an MCVI solve of a POMDP-DC.
pub use crate::harness::SolveSettings;

/// Solve the budgeted POMDP-DC with MCVI, exact beliefs over the class and the search heuristic
/// [`DcSearchBound`]. Returns the solution (its `trace` holds L(b0), the expected
/// training reward, per trial) and the solve time.
///
/// # Errors
/// From the solver.
pub fn solve(model: &DcRcModel, s: &SolveSettings) -> Result<(mcvi_solver::Solution<RcObservation<DcObs>>, f64)> {
    let started = std::time::Instant::now();
    let bound = model.inner().reward().max();
    let solver = SolverParams::new()
        .iterations(s.iterations)
        .time_limit(None)
        .particles(s.particles)
        .horizon(s.horizon)
        .seed(s.seed)
        .check()?;
    let inner = model.inner();
    // Valid per-state bound for the mixed backend: once no observe action fits, the value is exactly
    // the classify reward of the readings taken; before that, the most a classify action can earn.
    let state_bound = move |s: &BudgetedState<DcState>| {
        let v = &s.inner().visible;
        if v.label.is_some() {
            return 0.0;
        }
        let more = (0..inner.groups().len()).any(|g| model.is_available(s, &DcAct::Observe(g)));
        if more { bound } else { inner.classify_reward(v, s.inner().class) }
    };
    let backend = DcSearchBound { inner: MixedBackend::new(state_bound), rate: SEARCH_RATE };
    let solution = solver.solve_with(model, backend)?;
    Ok((solution, started.elapsed().as_secs_f64()))
}

/// The rate of [`DcSearchBound`].
pub const SEARCH_RATE: f64 = 0.25;

/// The exact belief of [`DcRcModel`].
pub type DcBelief = MixedBelief<BudgetedVisible<DcVisible>>;

/// The belief-tree search heuristic of the POMDP-DC.
///
/// The valid bound (δ, or r_c, at every belief that can still read) leaves every observe action
/// tied and the search unguided. This heuristic instead estimates the value as
///
/// ```text
/// U(b) = R_c(b) + (R_max - R_c(b)) · (1 - rate^n)
/// ```
///
/// with `R_c(b) = Σ_h b(h) R(v, h)` the expected reward of classifying now, `R_max` the most a
/// classify action can earn and `n` the readings still possible (the remaining budget, at most the
/// unread channels): each reading is credited with closing a fixed share of the gap. A belief after a
/// more informative reading classifies better now, so its estimate is higher and the search reads
/// there first. It is not a certified bound: MCVI's policy graph and lower bound do not depend on it,
/// only where backups are spent (the same design as `harness::RecognitionBound` for POMDP-RC).
#[derive(Debug, Clone)]
pub struct DcSearchBound<F> {
    inner: MixedBackend<KnownHidden<F>>,
    rate: f64,
}

impl<F: Fn(&BudgetedState<DcState>) -> f64 + Sync> Backend<DcRcModel> for DcSearchBound<F> {
    type Belief = DcBelief;

    fn default_horizon(&self, model: &DcRcModel) -> usize {
        self.inner.default_horizon(model)
    }
    fn root(
        &self,
        model: &DcRcModel,
        samples: &RootSamples<BudgetedState<DcState>, RcObservation<DcObs>>,
    ) -> mcvi_solver::Result<Vec<RootBelief<RcObservation<DcObs>, DcBelief>>> {
        self.inner.root(model, samples)
    }
    fn sample(&self, model: &DcRcModel, belief: &DcBelief, rng: &mut StreamRng) -> BudgetedState<DcState> {
        self.inner.sample(model, belief, rng)
    }
    fn draw(
        &self,
        model: &DcRcModel,
        belief: &DcBelief,
        action: usize,
        n: usize,
        seed: u64,
    ) -> Vec<Sample<BudgetedState<DcState>, RcObservation<DcObs>>> {
        self.inner.draw(model, belief, action, n, seed)
    }
    fn upper_bound(&self, model: &DcRcModel, belief: &DcBelief) -> f64 {
        if self.is_terminal(model, belief) {
            return 0.0;
        }
        let remaining = belief.visible.remaining.as_slice().first().copied().unwrap_or(0.0);
        search_estimate(model.inner(), &belief.visible.inner, remaining, belief.hidden(), self.rate)
    }
    fn is_terminal(&self, model: &DcRcModel, belief: &DcBelief) -> bool {
        Backend::<DcRcModel>::is_terminal(&self.inner, model, belief)
    }
    fn is_available(&self, model: &DcRcModel, belief: &DcBelief, action: usize) -> bool {
        self.inner.is_available(model, belief, action)
    }
    fn expand(
        &self,
        model: &DcRcModel,
        belief: &DcBelief,
        action: usize,
        samples: &[Sample<BudgetedState<DcState>, RcObservation<DcObs>>],
    ) -> mcvi_solver::Result<Expansion<RcObservation<DcObs>, DcBelief>> {
        self.inner.expand(model, belief, action, samples)
    }
}

/// The base policy of a POMDP-DC solve ([`mcvi_solver::base`]), one of three rules ([`BaseRule`]):
///
/// - **Ranked**: read the observe actions in a fixed order of preference, skipping those that would
///   read a channel read before or do not fit the remaining budget, until none fits; then classify.
///   It ignores what it reads, so it is a static selection (the views of best single-view accuracy
///   on training instances, say) written as a policy ([`DcBase::plan`]).
/// - **Lookahead**: an adaptive greedy rule on the exact class posterior ([`DcModel::posterior`]):
///   read the action of largest one-step gain in expected classify reward per unit of budget,
///
///   ```text
///   gain(a) = ( Σ_c b(c) Σ_t p(t | a, c) R(v ⊕ (a, t), c)  -  Σ_c b(c) R(v, c) ) / cost(a)
///   ```
///
///   with `R` the model's classify reward (eq. (10) on the expected scores); per class the tuples
///   are visited in decreasing probability until [`LOOKAHEAD_MASS`] of it is covered
///   ([`DcModel::lookahead`]).
/// - **InfoGain**: the same greedy rule with the expected information gain about the class per unit
///   of budget ([`DcModel::information_gain`]): Infor \[5\] on this model's observation
///   distributions, whatever classifier recognises.
///
/// The adaptive rules read until no action fits, then classify, as the ranked rule does (reading is
/// free under eq. (10); only the solver may decide to stop early). Solving [`DcPlanning`] from any of
/// them gives a graph at least as good as it in the planning model, every backup a rollout
/// improvement of it. The adaptive rules remember their choice per visible part (clones share that
/// memory; the choice is a function of the visible part, so remembering it changes no result,
/// whatever the order in which threads fill it). [`BaseRunner`] runs a base on its own.
#[derive(Debug, Clone)]
pub struct DcBase {
    rule: BaseRule,
    memo: crate::baselines::Memo<DcKey, DcAct>,
}

/// The rule of a [`DcBase`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum BaseRule {
    /// A fixed order of preference over the observe actions (group indices), first to last.
    Ranked(Vec<usize>),
    /// The greedy one-step lookahead on the class posterior.
    Lookahead,
    /// The greedy expected information gain about the class per unit of budget
    /// ([`DcModel::information_gain`]; Infor \[5\] on this model, whatever its classifier).
    InfoGain,
}

/// Classes of smaller belief are skipped by [`DcModel::lookahead`].
pub const LOOKAHEAD_SKIP: f64 = 1e-6;

/// The share of each class's observation probability the lookahead rule visits.
pub const LOOKAHEAD_MASS: f64 = 0.999;

type DcKey = SmallVec<[u64; 12]>;

impl DcBase {
    /// The rule preferring the observe actions (group indices) in `order`, first to last.
    pub fn ranked(order: Vec<usize>) -> Self {
        DcBase { rule: BaseRule::Ranked(order), memo: Default::default() }
    }

    /// The greedy one-step lookahead rule.
    pub fn lookahead() -> Self {
        DcBase { rule: BaseRule::Lookahead, memo: Default::default() }
    }

    /// The greedy information-gain rule.
    pub fn information_gain() -> Self {
        DcBase { rule: BaseRule::InfoGain, memo: Default::default() }
    }

    /// The rule.
    pub fn rule(&self) -> &BaseRule {
        &self.rule
    }

    /// The order of preference of a ranked rule (empty for the lookahead rule).
    pub fn order(&self) -> &[usize] {
        match &self.rule {
            BaseRule::Ranked(order) => order,
            BaseRule::Lookahead | BaseRule::InfoGain => &[],
        }
    }

    /// The observe actions (group indices) a ranked rule takes from the start of an episode of
    /// `model`, in order: the same in every episode, since the rule ignores what it reads. For the
    /// lookahead rule, the actions of one episode of the planning model (stream 0, class 0).
    pub fn plan(&self, model: &DcRcModel) -> Vec<usize> {
        let mut rng = pomdp_core::rng::stream(0, 0);
        let mut s = model.compose(&model.initial_visible(None), 0);
        let mut out = Vec::new();
        while let DcAct::Observe(g) = self.choose(model, &model.visible(&s)) {
            out.push(g);
            let step = model.step(&s, &DcAct::Observe(g), &mut rng);
            if step.terminal {
                break;
            }
            s = step.next;
        }
        out
    }

    fn choose(&self, model: &DcRcModel, visible: &BudgetedVisible<DcVisible>) -> DcAct {
        if visible.inner.label.is_some() {
            return DcAct::Classify;
        }
        let s = model.compose(visible, 0);
        let fits = |g: usize| g < model.inner().groups().len() && model.is_available(&s, &DcAct::Observe(g));
        match &self.rule {
            BaseRule::Ranked(order) => order.iter().copied().find(|&g| fits(g)).map_or(DcAct::Classify, DcAct::Observe),
            rule @ (BaseRule::Lookahead | BaseRule::InfoGain) => {
                let v = &visible.inner;
                let mut key = DcKey::new();
                key.extend(visible.remaining.iter().map(|r| r.to_bits()));
                key.extend(v.taken.iter().map(|&a| u64::from(a) | (1 << 40)));
                key.extend(v.seen.iter().map(|&(k, o)| (u64::from(k) << 16) | u64::from(o)));
                self.memo.get_or(key, || {
                    let dc = model.inner();
                    let b = dc.posterior(v);
                    let now: f64 = match rule {
                        BaseRule::Lookahead => b.iter().enumerate().map(|(c, &p)| p * dc.classify_reward(v, c)).sum(),
                        _ => 0.0,
                    };
                    let mut best: Option<(f64, usize)> = None;
                    for g in (0..dc.groups().len()).filter(|&g| fits(g)) {
                        let value = match rule {
                            BaseRule::Lookahead => dc.lookahead(v, &b, g, LOOKAHEAD_MASS),
                            _ => dc.information_gain(&b, g),
                        };
                        let gain = (value - now) / dc.groups()[g].len() as f64;
                        if best.is_none_or(|(x, _)| gain > x) {
                            best = Some((gain, g));
                        }
                    }
                    best.map_or(DcAct::Classify, |(_, g)| DcAct::Observe(g))
                })
            }
        }
    }
}

impl BasePolicy<DcRcModel> for DcBase {
    fn act<R: Rng + ?Sized>(
        &self,
        model: &DcRcModel,
        visible: &BudgetedVisible<DcVisible>,
        _belief: &[f64],
        _rng: &mut R,
    ) -> DcAct {
        self.choose(model, visible)
    }

    /// Classify by the fused scores.
    fn stop(&self, _model: &DcRcModel, _visible: &BudgetedVisible<DcVisible>, _belief: &[f64]) -> Option<DcAct> {
        Some(DcAct::Classify)
    }
}

/// A [`DcBase`] run on its own as a policy (the greedy and static rows of the experiments).
#[derive(Debug, Clone)]
pub struct BaseRunner {
    base: DcBase,
    visible: Option<BudgetedVisible<DcVisible>>,
}

impl BaseRunner {
    /// The policy following `base` from the start.
    pub fn new(base: DcBase) -> Self {
        BaseRunner { base, visible: None }
    }
}

impl Policy<DcRcModel> for BaseRunner {
    fn reset<R: Rng + ?Sized>(
        &mut self,
        model: &DcRcModel,
        initial_observation: Option<&RcObservation<DcObs>>,
        _rng: &mut R,
    ) -> pomdp_core::Result<()> {
        self.visible = Some(model.initial_visible(initial_observation));
        Ok(())
    }

    fn act<R: Rng + ?Sized>(&mut self, model: &DcRcModel, _rng: &mut R) -> DcAct {
        match &self.visible {
            Some(v) => self.base.choose(model, v),
            None => DcAct::Classify,
        }
    }

    fn observe<R: Rng + ?Sized>(
        &mut self,
        model: &DcRcModel,
        action: &DcAct,
        observation: &RcObservation<DcObs>,
        _rng: &mut R,
    ) -> pomdp_core::Result<()> {
        if let Some(v) = &self.visible {
            self.visible = Some(model.next_visible(v, action, observation));
        }
        Ok(())
    }
}

/// The POMDP-DC as the solver plans it from a base policy: the budgeted model plus the hand-over to
/// [`DcBase`].
pub type DcPlanning = WithBase<DcRcModel, DcBase>;
/// A solved POMDP-DC policy from a base: the MCVI graph, handing over to the base where it says so.
pub type DcController = BaseController<DcRcModel, DcBase>;
/// A solution of [`DcPlanning`].
pub type DcPlanningSolution = mcvi_solver::Solution<Option<RcObservation<DcObs>>>;

/// The most steps a hand-over to the base runs in planning (budgets end every run long before).
pub const BASE_ROLLOUT_STEPS: usize = 64;

/// Solve the budgeted POMDP-DC with MCVI from the base policy `base` (exact beliefs over the class,
/// the search guided by [`DcSearchBound`]). Returns the controller, the solution (its `trace` holds
/// L(b0) per trial; the graph's actions are the model's then the hand-over) and the solve time.
///
/// ```text
/// L(b0) of the solved graph  ≥  value of the base at b0   (up to Monte Carlo error)
/// ```
///
/// # Errors
/// From the solver.
pub fn solve_from_base(
    model: &DcRcModel,
    s: &SolveSettings,
    base: DcBase,
) -> Result<(DcController, DcPlanningSolution, f64)> {
    let started = std::time::Instant::now();
    let solver = SolverParams::new()
        .iterations(s.iterations)
        .time_limit(None)
        .particles(s.particles)
        .horizon(s.horizon)
        .seed(s.seed)
        .check()?;
    let planning = WithBase::new(model.clone(), base, BASE_ROLLOUT_STEPS);
    let inner = model.inner();
    let bound = inner.reward().max();
    // As in `solve`; after the hand-over the state is terminal (its reward was paid on taking it).
    let state_bound = move |s: &Handover<BudgetedState<DcState>>| {
        let v = &s.inner.inner().visible;
        if s.done || v.label.is_some() {
            return 0.0;
        }
        let more = (0..inner.groups().len()).any(|g| model.is_available(&s.inner, &DcAct::Observe(g)));
        if more { bound } else { inner.classify_reward(v, s.inner.inner().class) }
    };
    let backend = DcSearchBound { inner: MixedBackend::new(state_bound), rate: SEARCH_RATE };
    let solution = solver.solve_with(&planning, backend)?;
    let controller = BaseController::new(&planning, &solution);
    Ok((controller, solution, started.elapsed().as_secs_f64()))
}

/// The exact belief of [`DcPlanning`].
pub type DcPlanningBelief = MixedBelief<Handover<BudgetedVisible<DcVisible>>>;
type PlanningState = Handover<BudgetedState<DcState>>;
type PlanningObs = Option<RcObservation<DcObs>>;

/// The estimate of [`DcSearchBound`] at a non-terminal belief over the class `hidden` with visible
/// part `v` and `remaining` readings of the budget.
fn search_estimate(dc: &DcModel, v: &DcVisible, remaining: f64, hidden: &[f64], rate: f64) -> f64 {
    let now: f64 =
        hidden.iter().enumerate().map(|(h, &p)| if p > 0.0 { p * dc.classify_reward(v, h) } else { 0.0 }).sum();
    let unread = dc.system().channels().len() - v.seen.len();
    let n = (remaining.max(0.0) as usize).min(unread);
    now + (dc.reward().max() - now) * (1.0 - rate.powi(n.min(64) as i32))
}

impl<F: Fn(&PlanningState) -> f64 + Sync> Backend<DcPlanning> for DcSearchBound<F> {
    type Belief = DcPlanningBelief;

    fn default_horizon(&self, model: &DcPlanning) -> usize {
        self.inner.default_horizon(model)
    }
    fn root(
        &self,
        model: &DcPlanning,
        samples: &RootSamples<PlanningState, PlanningObs>,
    ) -> mcvi_solver::Result<Vec<RootBelief<PlanningObs, DcPlanningBelief>>> {
        self.inner.root(model, samples)
    }
    fn sample(&self, model: &DcPlanning, belief: &DcPlanningBelief, rng: &mut StreamRng) -> PlanningState {
        self.inner.sample(model, belief, rng)
    }
    fn draw(
        &self,
        model: &DcPlanning,
        belief: &DcPlanningBelief,
        action: usize,
        n: usize,
        seed: u64,
    ) -> Vec<Sample<PlanningState, PlanningObs>> {
        self.inner.draw(model, belief, action, n, seed)
    }
    fn upper_bound(&self, model: &DcPlanning, belief: &DcPlanningBelief) -> f64 {
        if self.is_terminal(model, belief) {
            return 0.0;
        }
        let v = &belief.visible.inner;
        let remaining = v.remaining.as_slice().first().copied().unwrap_or(0.0);
        search_estimate(model.inner().inner(), &v.inner, remaining, belief.hidden(), self.rate)
    }
    fn is_terminal(&self, model: &DcPlanning, belief: &DcPlanningBelief) -> bool {
        Backend::<DcPlanning>::is_terminal(&self.inner, model, belief)
    }
    fn is_available(&self, model: &DcPlanning, belief: &DcPlanningBelief, action: usize) -> bool {
        self.inner.is_available(model, belief, action)
    }
    fn expand(
        &self,
        model: &DcPlanning,
        belief: &DcPlanningBelief,
        action: usize,
        samples: &[Sample<PlanningState, PlanningObs>],
    ) -> mcvi_solver::Result<Expansion<PlanningObs, DcPlanningBelief>> {
        self.inner.expand(model, belief, action, samples)
    }
}

/// The controller of a solution.
pub fn controller(solution: &mcvi_solver::Solution<RcObservation<DcObs>>) -> GraphController<RcObservation<DcObs>> {
    solution.controller()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn tuple_index_round_trips(levels in proptest::collection::vec(1usize..9, 1..4), seed in 0usize..10_000) {
            let total: usize = levels.iter().product();
            let t = seed % total;
            let syms = tuple_symbols(&levels, t);
            prop_assert!(syms.iter().zip(&levels).all(|(&o, &l)| (o as usize) < l));
            prop_assert_eq!(tuple_index(&levels, &syms), t);
        }

        #[test]
        fn margin_reward_is_at_most_delta(s in proptest::collection::vec(-5.0f64..5.0, 2..6), x in 0usize..6, delta in 0.1f64..3.0) {
            let x = x % s.len();
            let r = DcReward::Margin { delta }.of(&s, x);
            prop_assert!(r <= delta + 1e-12);
            prop_assert_eq!(r > 0.0, s.iter().enumerate().all(|(c, &v)| c == x || s[x] > v));
        }
    }

    #[test]
    fn top_margin_is_the_lead_of_the_winner() {
        assert_eq!(top_margin(&[0.5, 2.0, 1.5]), 0.5);
        assert_eq!(top_margin(&[1.0]), 0.0);
    }

    #[test]
    fn naive_bayes_scores_are_log_likelihood_sums() {
        let rows = vec![vec![0.0, 0.0], vec![0.1, 0.2], vec![1.0, 1.0], vec![0.9, 0.8]];
        let nb = NbScorer::fit(&rows, &[0, 0, 1, 1], 2, 1, 1.0).unwrap();
        let s = nb.score_vec(&[0.0, 0.1]).unwrap();
        // Two features, each 2 bins: class 0 has both its samples in bin 0: (2 + 1) / (2 + 2).
        assert!((s[0] - 2.0 * (0.75f64).ln()).abs() < 1e-12);
        assert!((s[1] - 2.0 * (0.25f64).ln()).abs() < 1e-12);
        assert!(nb.score_vec(&[0.0]).is_err());
        assert!(NbScorer::fit(&rows, &[0, 0, 1, 2], 2, 1, 1.0).is_err());
    }

    #[test]
    fn observation_costs_aggregate_meta_observations() {
        assert_eq!(observation_costs(&[vec![0], vec![1, 2]]), vec![vec![1.0], vec![2.0], vec![0.0]]);
    }

    #[test]
    fn rewards_check_their_parameter() {
        assert!(DcReward::Margin { delta: 0.0 }.check().is_err());
        assert!(DcReward::Correct { reward: f64::NAN }.check().is_err());
        assert_eq!(DcReward::PAPER.max(), 0.8);
        assert_eq!(DcReward::Correct { reward: 10.0 }.of(&[0.0, 1.0], 1), 10.0);
    }
}
