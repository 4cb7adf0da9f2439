//! The paper's POMDP-DC experiments (Sec. 4.3): Tables 6 and 7 and the data of Figures 6, 7 and 8,
//! with SVG writers for the figures.
//!
//! Every row is measured on held-out test instances ([`crate::dc::DcWorld`]): a reading returns the
//! symbol of the instance's real feature vector, and recognition fuses the classifiers' scores of the
//! real vectors. Classifiers, histograms, symbolizers and the rankings of the static baselines use the
//! training part only.
//!
//! Data:
//! - **Table 6** (the paper's MSTAR): the synthetic MSTAR-like vehicles of [`datasets::synthetic`]
//!   (10 classes, 12 views), standardised and reduced to 20 PCA dimensions per view; each view is a
//!   channel (its whole 20-dimensional vector), and 3 views may be read.
//! - **Table 7** (the paper's Multi-PIE, 13 poses of differing quality): the real UCI mfeat digits,
//!   whose six feature sets are six views of the same digit (PCA to at most 20 dimensions each), and a
//!   synthetic 13-view set whose views differ sharply in quality; 3 views may be read.
//! - **Fig. 8**: six single PCA coordinates of the first view of the Table 6 data, at most six read.
//!
//! Every POMDP-DC row (POMDP-DC, POMDP-DC w/ DiscObs, MV-SVM POMDP-DC, POMDP-DC-MO, and the Fig. 8
//! policies) reads exactly the budget's number of channels ([`crate::dc::DcModel::with_min_readings`]:
//! "three actively selected views") and is solved from a base policy ([`crate::dc::solve_from_base`])
//! chosen on [`VALIDATION_FOLDS`] validation folds of the training part
//! ([`DcData::validation_folds`]): the static selection (single views, or every action, ranked by
//! training accuracy), the greedy one-step lookahead on the classify reward, and the greedy
//! information gain are each built from a fold's training part and run alone on instances of its
//! held-out part; the most accurate procedure on average is applied to the whole training part. The
//! solved graph is then checked against its base on the first [`GUARD_FOLDS`] folds (solved there
//! from the fold's base): when it is less accurate there, the row runs the base alone. Each row's note
//! lists the validation accuracies, the base, what it scores alone on test, and the check. The POMDP
//! \[2\] baseline starts from MCVI's blind graph; the learning curves of Figs. 6 and 7 from the static
//! selection. The **SVM Infor** row is the greedy information-gain rule with the single-view SVMs and
//! the POMDP-DC's observation model, run alone: the greedy selection with the POMDP-DC's classifier.
//!
//! The Table 6 vehicles ([`table6_config`]) have each class's most informative side its own, 120
//! samples per (class, view) cell and noise 3.5; the 13-view set ([`many_views_config`]) has 15
//! classes, a sharply peaked view quality whose peak moves over 45 degrees across classes, 80 samples
//! per cell and noise 3. The POMDP-DC solves use five times the particles and trials of the POMDP-RC
//! settings ([`dc_solve_settings`]).
//!
//! Choices the paper leaves open, made here:
//! - The **static best 3** views are the three with the best single-view accuracy on training
//!   instances (never the test instances).
//! - **Infor** (Denzler and Brown \[5\]) greedily reads the view of largest expected information gain
//!   about the class under the naive-Bayes posterior; the expectation over a view's 20-dimensional
//!   readings is a Monte Carlo average over up to 15 training vectors per class.
//! - **POMDP \[2\]** is the same planning model with the naive-Bayes classifier (eq. (7)) and the
//!   conventional reward r_c = 10 for a correct decision instead of the margin reward; it has the same
//!   budget.
//! - The **multi-view SVM** fuses the joint classifiers of every pair of views read (Sec. 4.3); with
//!   three views that is three pair classifiers. **POMDP-DC-MO** adds meta-observations reading two
//!   views at once (cost two) to the single-view actions.

use std::sync::Arc;

use datasets::features::{Pipeline, PipelineConfig, QuantizerSpec, Scaling};
use datasets::synthetic::{self, VehicleConfig};
use datasets::{Dataset, Instance};
use discriminative::{Solver, TrainParams, argmax};
use plotters::prelude::*;
use rand::SeedableRng;
use rand::rngs::StdRng;
use serde::Serialize;

use crate::dc::{
    self, Channel, DcBase, DcModel, DcOutcome, DcReward, DcScenario, DcSystem, Fusion, ObservationKind, ScorerKind,
    SymbolSpec, SystemSettings,
};
use crate::experiments::Options;
use crate::harness::Row;
use crate::{Error, Result};

fn rng(seed: u64, stream: u64) -> StdRng {
    StdRng::seed_from_u64(pomdp_core::rng::derive_seed(seed, stream))
}

/// The linear SVM of the experiments: LIBLINEAR's default L2-loss SVM (`-s 1`), C = 1, bias 1.
pub fn svm() -> ScorerKind {
    ScorerKind::Linear(TrainParams::new(Solver::L2LossSvmDual).with_c(1.0).with_bias(1.0))
}

/// Naive Bayes over 8-level (3-bit) uniform quantizers, the paper's vehicle quantization.
pub fn naive_bayes() -> ScorerKind {
    ScorerKind::NaiveBayes { bits: 3, smoothing: 1.0 }
}

/// Training instances per tuning instance (at least 100 of those): the joint classifiers of
/// multi-view SVMs and the meta-observations' histograms are fitted on them. Instances combine one
/// training sample per view; with twelve times as many instances as tuning instances, a pair of
/// views sees more of the combinations its samples allow (with four times, the multi-view SVM's static
/// best three views scored 86.0% against 87.5% in Table 6, and MV-SVM POMDP-DC 90.3% against 93.5%).
pub const JOINT_TRAINING_FACTOR: usize = 12;

/// A data set prepared for the POMDP-DC experiments.
#[derive(Debug, Clone)]
pub struct DcData {
    /// A label for the rows' `scene`.
    pub name: String,
    /// The reduced data set.
    pub data: Arc<Dataset>,
    /// Training sample indices.
    pub train: Vec<usize>,
    /// Training instances (joint classifiers, meta-observation histograms).
    pub train_instances: Vec<Instance>,
    /// Training instances for ranking views (static baselines).
    pub tuning: Vec<Instance>,
    /// Held-out test instances.
    pub test: Vec<Instance>,
    /// The channels (one per view or feature set).
    pub channels: Vec<Channel>,
}

impl DcData {
    /// Split `raw`, fit scaling and PCA (`pca_dims`) on the training part, and assemble instances.
    /// With `views_as_channels` every view of sensor 0 is a channel; otherwise every sensor at view 0.
    ///
    /// # Errors
    /// From the data set, the pipeline and instance assembly.
    pub fn prepare(
        raw: &Dataset,
        name: &str,
        pca_dims: usize,
        test_fraction: f64,
        views_as_channels: bool,
        opts: &Options,
        stream: u64,
    ) -> Result<Self> {
        let mut r = rng(opts.seed, stream);
        let split = raw.split(test_fraction, &mut r)?;
        let config = PipelineConfig {
            scaling: Scaling::Standardize,
            pca_dims: Some(pca_dims),
            quantizer: QuantizerSpec::Uniform { bits: 3 },
        };
        let pipeline = Pipeline::fit(raw, &split.train, &config)?;
        let data = Arc::new(pipeline.reduce_dataset(raw)?);
        let test = data.assemble_instances(&split.test, opts.test_instances, &mut r)?;
        let tuning = data.assemble_instances(&split.train, opts.tuning_instances, &mut r)?;
        let train_instances =
            data.assemble_instances(&split.train, JOINT_TRAINING_FACTOR * opts.tuning_instances.max(100), &mut r)?;
        let channels = if views_as_channels {
            (0..data.n_views()).map(|z| Channel::whole(&data, z, 0, format!("view {z}"))).collect::<Result<_>>()?
        } else {
            (0..data.n_sensors())
                .map(|s| Channel::whole(&data, 0, s, data.sensors()[s].name.clone()))
                .collect::<Result<_>>()?
        };
        Ok(DcData { name: name.into(), data, train: split.train, train_instances, tuning, test, channels })
    }

    /// `folds` validation folds of the training part: the training groups of each class are
    /// shuffled and dealt to the folds in turn; fold `f` trains on the other folds' samples (its
    /// training and tuning instances are assembled from them) and tests on `opts.test_instances`
    /// instances assembled from its own. The scaling and PCA stay those fitted on the whole training
    /// part (they use no labels).
    ///
    /// # Errors
    /// [`Error::Invalid`] for fewer than two folds; instance assembly errors (a fold with an empty
    /// (class, view) cell).
    pub fn validation_folds(&self, folds: usize, opts: &Options, stream: u64) -> Result<Vec<DcData>> {
        if folds < 2 {
            return Err(Error::invalid("folds", format!("need at least 2, got {folds}")));
        }
        let mut r = rng(opts.seed, stream);
        crate::harness::group_folds(self.data.samples(), &self.train, folds, &mut r)
            .into_iter()
            .enumerate()
            .map(|(f, (valid, fit))| {
                let test = self.data.assemble_instances(&valid, opts.test_instances, &mut r)?;
                let tuning = self.data.assemble_instances(&fit, opts.tuning_instances, &mut r)?;
                let train_instances = self.data.assemble_instances(
                    &fit,
                    JOINT_TRAINING_FACTOR * opts.tuning_instances.max(100),
                    &mut r,
                )?;
                Ok(DcData {
                    name: format!("{} (fold {f})", self.name),
                    data: Arc::clone(&self.data),
                    train: fit,
                    train_instances,
                    tuning,
                    test,
                    channels: self.channels.clone(),
                })
            })
            .collect()
    }

    /// Fit a classifier system on this data.
    ///
    /// # Errors
    /// From [`DcSystem::fit`].
    pub fn system(
        &self,
        scorer: ScorerKind,
        fusion: Fusion,
        joint_groups: Vec<Vec<usize>>,
        opts: &Options,
        stream: u64,
    ) -> Result<Arc<DcSystem>> {
        let settings =
            SystemSettings { scorer, symbols: SymbolSpec::Decision { margin_bins: 2 }, fusion, joint_groups };
        self.system_with(&settings, self.channels.clone(), opts, stream)
    }

    fn system_with(
        &self,
        settings: &SystemSettings,
        channels: Vec<Channel>,
        opts: &Options,
        stream: u64,
    ) -> Result<Arc<DcSystem>> {
        let mut r = rng(opts.seed, stream);
        Ok(Arc::new(DcSystem::fit(&self.data, &self.train, &self.train_instances, channels, settings, &mut r)?))
    }

    /// A budgeted scenario over the test instances.
    ///
    /// # Errors
    /// From [`DcModel::new`] and [`DcScenario::new`].
    pub fn scenario(
        &self,
        sys: &Arc<DcSystem>,
        groups: Vec<Vec<usize>>,
        kind: ObservationKind,
        reward: DcReward,
        budget: u64,
    ) -> Result<DcScenario> {
        self.scenario_reading(sys, groups, kind, reward, budget, 0)
    }

    /// As [`DcData::scenario`], with classify offered only after `min_readings` channels
    /// ([`DcModel::with_min_readings`]).
    ///
    /// # Errors
    /// As [`DcData::scenario`]; [`DcModel::with_min_readings`].
    pub fn scenario_reading(
        &self,
        sys: &Arc<DcSystem>,
        groups: Vec<Vec<usize>>,
        kind: ObservationKind,
        reward: DcReward,
        budget: u64,
        min_readings: usize,
    ) -> Result<DcScenario> {
        let model =
            DcModel::new(Arc::clone(sys), &self.data, &self.train, &self.train_instances, groups, kind, reward)?
                .with_min_readings(min_readings)?;
        DcScenario::new(model, Arc::clone(&self.data), self.test.clone(), budget)
    }
}

/// Observe actions of single channels.
pub fn singles(n: usize) -> Vec<Vec<usize>> {
    (0..n).map(|k| vec![k]).collect()
}

/// Every group of `size` channels out of `n`, in lexicographic order.
pub fn subsets(n: usize, size: usize) -> Vec<Vec<usize>> {
    fn rec(start: usize, n: usize, size: usize, cur: &mut Vec<usize>, out: &mut Vec<Vec<usize>>) {
        if cur.len() == size {
            out.push(cur.clone());
            return;
        }
        for k in start..n {
            cur.push(k);
            rec(k + 1, n, size, cur, out);
            cur.pop();
        }
    }
    let mut out = Vec::new();
    rec(0, n, size, &mut Vec::new(), &mut out);
    out
}

/// Whether recognising each instance from `channels` (read with single-channel actions) is correct.
fn static_correct(sys: &DcSystem, d: &DcData, instances: &[Instance], channels: &[usize]) -> Result<Vec<bool>> {
    let mut sorted = channels.to_vec();
    sorted.sort_unstable();
    let groups: Vec<Vec<usize>> = sorted.iter().map(|&k| vec![k]).collect();
    instances
        .iter()
        .map(|inst| {
            let vectors: Vec<(usize, Vec<f64>)> = sorted.iter().map(|&k| (k, read(sys, d, inst, k))).collect();
            let s = sys.real_scores(&vectors, groups.iter().map(Vec::as_slice))?;
            Ok(argmax(&s) == inst.class)
        })
        .collect()
}

fn read(sys: &DcSystem, d: &DcData, inst: &Instance, k: usize) -> Vec<f64> {
    let ch = &sys.channels()[k];
    let f = &d.data.samples()[inst.samples[ch.view]].features[ch.sensor];
    ch.features.iter().map(|&i| f[i]).collect()
}

fn accuracy(c: &[bool]) -> f64 {
    c.iter().filter(|&&x| x).count() as f64 / c.len().max(1) as f64
}

/// Single-channel accuracies on `instances`, one per channel.
fn single_accuracies(sys: &DcSystem, d: &DcData, instances: &[Instance]) -> Result<Vec<f64>> {
    (0..sys.channels().len()).map(|k| Ok(accuracy(&static_correct(sys, d, instances, &[k])?))).collect()
}

/// The `n` channels of best single-channel accuracy on the tuning (training) instances.
fn best_channels(sys: &DcSystem, d: &DcData, n: usize) -> Result<Vec<usize>> {
    let acc = single_accuracies(sys, d, &d.tuning)?;
    let mut order: Vec<usize> = (0..acc.len()).collect();
    order.sort_by(|&a, &b| acc[b].total_cmp(&acc[a]).then(a.cmp(&b)));
    order.truncate(n);
    order.sort_unstable();
    Ok(order)
}

struct Tally {
    correct: Vec<bool>,
    channels: f64,
    remaining: f64,
    steps: f64,
    depleted: f64,
}

impl Tally {
    fn fixed(correct: Vec<bool>, channels: usize, budget: u64) -> Self {
        Tally {
            correct,
            channels: channels as f64,
            remaining: budget as f64 - channels as f64,
            steps: channels as f64 + 1.0,
            depleted: 0.0,
        }
    }

    fn of(outcomes: &[DcOutcome]) -> Self {
        let n = outcomes.len().max(1) as f64;
        Tally {
            correct: outcomes.iter().map(|o| o.correct).collect(),
            channels: outcomes.iter().map(|o| o.channels as f64).sum::<f64>() / n,
            remaining: outcomes.iter().map(|o| o.remaining).sum::<f64>() / n,
            steps: outcomes.iter().map(|o| o.steps as f64).sum::<f64>() / n,
            depleted: outcomes.iter().filter(|o| o.depleted).count() as f64 / n,
        }
    }

    fn row(&self, experiment: &str, scene: &str, method: &str, solve_s: Option<f64>, note: String) -> Row {
        let n = self.correct.len().max(1) as f64;
        let acc = accuracy(&self.correct);
        Row {
            experiment: experiment.into(),
            scene: scene.into(),
            method: method.into(),
            accuracy: acc,
            accuracy_ci95: 1.96 * (acc * (1.0 - acc) / n).sqrt(),
            remaining: [("observations".to_string(), self.remaining)].into_iter().collect(),
            observations: [("views".to_string(), self.channels)].into_iter().collect(),
            steps: self.steps,
            depleted: self.depleted,
            episodes: self.correct.len(),
            solve_s,
            lower_bound: None,
            upper_bound: None,
            note: Some(note),
        }
    }
}

fn names(sys: &DcSystem, ks: &[usize]) -> String {
    ks.iter().map(|&k| sys.channels()[k].name.clone()).collect::<Vec<_>>().join(" + ")
}

/// "single view average": the mean over channels of the single-channel test accuracy.
fn single_average_row(sys: &DcSystem, d: &DcData, experiment: &str, method: &str, classifier: &str) -> Result<Row> {
    let acc = single_accuracies(sys, d, &d.test)?;
    let mean = acc.iter().sum::<f64>() / acc.len() as f64;
    let per: Vec<String> = acc.iter().map(|a| format!("{:.1}", 100.0 * a)).collect();
    let n = (d.test.len() * acc.len()) as f64;
    let mut row = Tally::fixed(Vec::new(), 1, 1).row(
        experiment,
        &d.name,
        method,
        None,
        format!("{classifier}; mean of the single-view accuracies [{}] %", per.join(", ")),
    );
    row.accuracy = mean;
    row.accuracy_ci95 = 1.96 * (mean * (1.0 - mean) / n).sqrt();
    row.episodes = d.test.len() * acc.len();
    Ok(row)
}

fn static_row(sys: &DcSystem, d: &DcData, experiment: &str, method: &str, classifier: &str, n: usize) -> Result<Row> {
    let best = best_channels(sys, d, n)?;
    let correct = static_correct(sys, d, &d.test, &best)?;
    Ok(Tally::fixed(correct, n, n as u64).row(
        experiment,
        &d.name,
        method,
        None,
        format!("{classifier}; views {} (best single-view accuracy on training instances)", names(sys, &best)),
    ))
}

/// The per-instance outcomes of the rows of one table, for paired comparisons.
#[derive(Default)]
struct Paired(Vec<(String, Vec<bool>)>);

impl Paired {
    fn record(&mut self, method: &str, correct: Vec<bool>) {
        self.0.push((method.to_string(), correct));
    }

    fn get(&self, method: &str) -> Option<&[bool]> {
        self.0.iter().find(|e| e.0 == method).map(|e| e.1.as_slice())
    }

    /// Append to the note of row `method` its paired differences against each of `others` on the
    /// same test instances: the difference of accuracies with a 95% interval of the paired mean
    /// (instance `i` scores +1 if only `method` recognises it, -1 if only the other does), and the
    /// two discordant counts.
    fn annotate(&self, rows: &mut [Row], method: &str, others: &[&str]) {
        let Some(a) = self.get(method) else { return };
        let parts: Vec<String> = others
            .iter()
            .filter_map(|&o| self.get(o).filter(|b| b.len() == a.len()).map(|b| (o, paired_difference(a, b))))
            .map(|(o, (d, ci, wins, losses))| {
                format!("{:+.1} ± {:.1} points against {o} ({wins} instances only this row recognises, {losses} only that one)", 100.0 * d, 100.0 * ci)
            })
            .collect();
        if parts.is_empty() {
            return;
        }
        if let Some(row) = rows.iter_mut().find(|r| r.method == method) {
            let note = row.note.get_or_insert_with(String::new);
            note.push_str(&format!("; paired on the same {} test instances: {}", a.len(), parts.join(", ")));
        }
    }
}

/// The paired difference of two rows' per-instance outcomes: its mean, the half-width of its 95%
/// normal interval, and the counts of instances only `a` and only `b` recognise.
fn paired_difference(a: &[bool], b: &[bool]) -> (f64, f64, usize, usize) {
    let n = a.len().max(1) as f64;
    let wins = a.iter().zip(b).filter(|(x, y)| **x && !**y).count();
    let losses = a.iter().zip(b).filter(|(x, y)| !**x && **y).count();
    let mean = (wins as f64 - losses as f64) / n;
    let var = ((wins + losses) as f64 / n - mean * mean).max(0.0);
    (mean, 1.96 * (var / n).sqrt(), wins, losses)
}

fn entropy(p: &[f64]) -> f64 {
    -p.iter().filter(|&&x| x > 0.0).map(|&x| x * x.ln()).sum::<f64>()
}

fn softmax_into(log: &[f64], out: &mut [f64]) {
    let m = log.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mut z = 0.0;
    for (o, &l) in out.iter_mut().zip(log) {
        *o = (l - m).exp();
        z += *o;
    }
    out.iter_mut().for_each(|o| *o /= z);
}

/// Infor \[5\]: greedily read the channel of largest expected information gain under the naive-Bayes
/// posterior (its scores are log-likelihoods), `budget` channels, then recognise by eq. (7).
fn infor_row(sys: &DcSystem, d: &DcData, experiment: &str, budget: usize, opts: &Options) -> Result<Row> {
    let nc = sys.n_classes();
    let nk = sys.channels().len();
    // Per channel and class: the scores of up to 15 training vectors (deterministic choice).
    let per_class = 15;
    let mut r = rng(opts.seed, 90);
    let pool = d.data.assemble_instances(&d.train, per_class * nc, &mut r)?;
    let mut sample_scores = vec![vec![Vec::new(); nc]; nk];
    for inst in &pool {
        for (k, by_class) in sample_scores.iter_mut().enumerate() {
            if by_class[inst.class].len() < per_class {
                let s = sys
                    .scorer(k)
                    .score_vec(&read(sys, d, inst, k))
                    .map_err(|e| Error::invalid("classifier", e.to_string()))?;
                by_class[inst.class].push(s);
            }
        }
    }
    let mut correct = Vec::with_capacity(d.test.len());
    let mut post = vec![0.0; nc];
    let mut tmp_log = vec![0.0; nc];
    let mut tmp = vec![0.0; nc];
    for inst in &d.test {
        let mut log = vec![0.0; nc];
        let mut read_set: Vec<usize> = Vec::new();
        for _ in 0..budget.min(nk) {
            softmax_into(&log, &mut post);
            let h0 = entropy(&post);
            let mut best = (f64::NEG_INFINITY, 0);
            for k in (0..nk).filter(|k| !read_set.contains(k)) {
                let mut expected = 0.0;
                for (c, samples) in sample_scores[k].iter().enumerate() {
                    if post[c] <= 0.0 || samples.is_empty() {
                        continue;
                    }
                    let mut h = 0.0;
                    for s in samples {
                        tmp_log.iter_mut().zip(log.iter().zip(s)).for_each(|(t, (a, b))| *t = a + b);
                        softmax_into(&tmp_log, &mut tmp);
                        h += entropy(&tmp);
                    }
                    expected += post[c] * h / samples.len() as f64;
                }
                let gain = h0 - expected;
                if gain > best.0 {
                    best = (gain, k);
                }
            }
            let k = best.1;
            let s = sys
                .scorer(k)
                .score_vec(&read(sys, d, inst, k))
                .map_err(|e| Error::invalid("classifier", e.to_string()))?;
            log.iter_mut().zip(&s).for_each(|(a, b)| *a += b);
            read_set.push(k);
        }
        correct.push(argmax(&log) == inst.class);
    }
    Ok(Tally::fixed(correct, budget.min(nk), budget as u64).row(
        experiment,
        &d.name,
        "Infor",
        None,
        "naive Bayes; greedy expected information gain, Monte Carlo over 15 training vectors per class".into(),
    ))
}

/// The MCVI settings of the POMDP-DC solves: five times the particles and trials of `opts`, at least
/// 200 of each (a view's
/// observation has 20 values, so a backup needs more samples per action than POMDP-RC's 8-level
/// readings; POMDP-DC solves are short, at most four steps).
pub fn dc_solve_settings(opts: &Options) -> crate::harness::SolveSettings {
    let mut s = opts.solve;
    s.iterations = (5 * s.iterations).max(200);
    s.particles = (5 * s.particles).max(200);
    s
}

/// Whether recognising each instance from the readings of the observe actions `taken` (indices into
/// `groups`), fused as the system does, is correct.
fn taken_correct(
    sys: &DcSystem,
    d: &DcData,
    instances: &[Instance],
    groups: &[Vec<usize>],
    taken: &[usize],
) -> Result<Vec<bool>> {
    let mut channels: Vec<usize> = taken.iter().flat_map(|&g| groups[g].iter().copied()).collect();
    channels.sort_unstable();
    channels.dedup();
    instances
        .iter()
        .map(|inst| {
            let vectors: Vec<(usize, Vec<f64>)> = channels.iter().map(|&k| (k, read(sys, d, inst, k))).collect();
            let s = sys.real_scores(&vectors, taken.iter().map(|&g| groups[g].as_slice()))?;
            Ok(argmax(&s) == inst.class)
        })
        .collect()
}

/// How a POMDP-DC scenario is built from a data set and a classifier system.
#[derive(Debug, Clone)]
struct Spec {
    groups: Vec<Vec<usize>>,
    kind: ObservationKind,
    reward: DcReward,
    budget: u64,
}

impl Spec {
    fn new(groups: Vec<Vec<usize>>, kind: ObservationKind, reward: DcReward, budget: u64) -> Self {
        Spec { groups, kind, reward, budget }
    }

    /// Every POMDP-DC experiment recognises from `budget` actively selected channels: the policy
    /// chooses which, not how many ([`DcModel::with_min_readings`]).
    fn scenario(&self, d: &DcData, sys: &Arc<DcSystem>) -> Result<DcScenario> {
        d.scenario_reading(sys, self.groups.clone(), self.kind, self.reward, self.budget, self.budget as usize)
    }
}

/// The validation folds of a data set with a classifier system fitted on each fold's training part
/// (the same settings as the system of the rows being chosen for).
struct Validation {
    folds: Vec<(DcData, Arc<DcSystem>)>,
}

/// Validation folds of the POMDP-DC base choice.
pub const VALIDATION_FOLDS: usize = 4;

impl Validation {
    fn new(folds: &[DcData], fit: impl Fn(&DcData) -> Result<Arc<DcSystem>>) -> Result<Self> {
        Ok(Validation { folds: folds.iter().map(|f| Ok((f.clone(), fit(f)?))).collect::<Result<_>>()? })
    }
}

/// A procedure building a base policy for a scenario from its training data.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Candidate {
    /// The single-channel actions ranked by the accuracy of their readings alone on the training
    /// instances, read in that order: the static selection as a policy.
    Static,
    /// Every action (meta-observations too) ranked the same way.
    StaticAll,
    /// [`DcBase::lookahead`].
    Lookahead,
    /// [`DcBase::information_gain`].
    InfoGain,
}

impl Candidate {
    fn label(self) -> &'static str {
        match self {
            Candidate::Static => "static (single views ranked)",
            Candidate::StaticAll => "static (all actions ranked)",
            Candidate::Lookahead => "greedy lookahead",
            Candidate::InfoGain => "greedy information gain",
        }
    }

    /// The base for scenario `s` on data `d` (training instances only); `None` when the candidate
    /// does not apply (a ranking of all actions without meta-observations).
    fn build(self, s: &DcScenario, d: &DcData) -> Result<Option<DcBase>> {
        let dc = s.dc();
        let groups = dc.groups();
        let ranked = |ids: Vec<usize>| -> Result<DcBase> {
            let acc: Vec<f64> = ids
                .iter()
                .map(|&g| Ok(accuracy(&taken_correct(dc.system(), d, &d.tuning, groups, &[g])?)))
                .collect::<Result<_>>()?;
            let mut order: Vec<usize> = (0..ids.len()).collect();
            order.sort_by(|&a, &b| acc[b].total_cmp(&acc[a]).then(a.cmp(&b)));
            Ok(DcBase::ranked(order.into_iter().map(|i| ids[i]).collect()))
        };
        Ok(match self {
            Candidate::Static => Some(ranked((0..groups.len()).filter(|&g| groups[g].len() == 1).collect())?),
            Candidate::StaticAll if groups.iter().any(|g| g.len() > 1) => Some(ranked((0..groups.len()).collect())?),
            Candidate::StaticAll => None,
            Candidate::Lookahead => Some(DcBase::lookahead()),
            Candidate::InfoGain => Some(DcBase::information_gain()),
        })
    }
}

/// The candidates, in the order ties are broken.
const CANDIDATES: [Candidate; 4] = [Candidate::Static, Candidate::StaticAll, Candidate::Lookahead, Candidate::InfoGain];

/// The accuracy of running `base` alone on the test instances of `s`.
fn base_alone(s: &DcScenario, base: &DcBase, seed: u64) -> Result<Vec<DcOutcome>> {
    dc::evaluate(s, &dc::BaseRunner::new(base.clone()), seed)
}

/// The base policy of a POMDP-DC solve and a note naming it, chosen on validation folds of the
/// training part only.
///
/// Every [`Candidate`] procedure is run on each fold: the fold's classifiers, histograms and
/// rankings come from the fold's training part, and the base runs alone on instances of the fold's
/// held-out part. The procedure of best mean validation accuracy (earlier candidates on ties: the
/// static selection first) is then applied to the whole training part.
fn choose_base(
    s: &DcScenario,
    d: &DcData,
    v: &Validation,
    spec: &Spec,
    seed: u64,
) -> Result<(DcBase, Candidate, String)> {
    let mut scores: Vec<(Candidate, f64)> = Vec::new();
    for c in CANDIDATES {
        let mut total = 0.0;
        let mut applies = true;
        for (fd, fsys) in &v.folds {
            let fs = spec.scenario(fd, fsys)?;
            match c.build(&fs, fd)? {
                Some(base) => {
                    total += accuracy(&base_alone(&fs, &base, seed)?.iter().map(|o| o.correct).collect::<Vec<_>>())
                }
                None => applies = false,
            }
        }
        if applies {
            scores.push((c, total / v.folds.len().max(1) as f64));
        }
    }
    let best = scores.iter().fold(None, |acc: Option<(Candidate, f64)>, &(c, a)| match acc {
        Some((_, b)) if b >= a => acc,
        _ => Some((c, a)),
    });
    let (chosen, _) = best.ok_or_else(|| Error::invalid("base", "no base candidate applies"))?;
    let base = chosen.build(s, d)?.ok_or_else(|| Error::invalid("base", "the chosen candidate does not apply"))?;
    let alone = accuracy(&base_alone(s, &base, seed)?.iter().map(|o| o.correct).collect::<Vec<_>>());
    let listed: Vec<String> = scores.iter().map(|(c, a)| format!("{} {:.1}", c.label(), 100.0 * a)).collect();
    let reads = match base.rule() {
        dc::BaseRule::Ranked(_) => {
            let plan: Vec<String> = base
                .plan(&s.model)
                .iter()
                .map(|&g| format!("[{}]", names(s.dc().system(), &s.dc().groups()[g])))
                .collect();
            format!(", reading {}", if plan.is_empty() { "nothing".into() } else { plan.join(", ") })
        }
        _ => String::new(),
    };
    let note = format!(
        "base: {}{reads} (validation accuracy on {} folds of the training part: {}; the base alone scores {:.1}% on \
         test)",
        chosen.label(),
        v.folds.len(),
        listed.join(", "),
        100.0 * alone
    );
    Ok((base, chosen, note))
}

/// Solve a scenario and evaluate its policy on the test instances: from the base policy of
/// [`choose_base`] when validation folds are given (the POMDP-DC rows), else from MCVI's blind graph
/// (the POMDP \[2\] baseline).
#[allow(clippy::too_many_arguments)]
fn planned(
    s: &DcScenario,
    d: &DcData,
    base_from: Option<(&Validation, &Spec)>,
    opts: &Options,
    experiment: &str,
    scene: &str,
    method: &str,
    note: String,
) -> Result<(Row, Vec<DcOutcome>)> {
    let settings = dc_solve_settings(opts);
    let (outcomes, secs, lower_bound, iterations, nodes, base_note) = if let Some((v, spec)) = base_from {
        let (base, chosen, base_note) = choose_base(s, d, v, spec, opts.seed)?;
        let (controller, solution, secs) = dc::solve_from_base(&s.model, &settings, base.clone())?;
        let (solved, alone) = guard(v, spec, chosen, &settings, opts.seed)?;
        let (outcomes, guard_note) = if solved < alone {
            (
                base_alone(s, &base, opts.seed)?,
                format!(
                    "the solved graph scored {:.1}% against its base's {:.1}% on the first {GUARD_FOLDS} validation \
                     folds, so the base alone is kept",
                    100.0 * solved,
                    100.0 * alone
                ),
            )
        } else {
            (
                dc::evaluate(s, &controller, opts.seed)?,
                format!(
                    "the solved graph scored {:.1}% against its base's {:.1}% on the first {GUARD_FOLDS} validation folds",
                    100.0 * solved,
                    100.0 * alone
                ),
            )
        };
        let note = format!("{base_note}; {guard_note}");
        (outcomes, secs, solution.lower_bound, solution.iterations, solution.graph.len(), note)
    } else {
        let (solution, secs) = dc::solve(&s.model, &settings)?;
        let outcomes = dc::evaluate(s, &solution.controller(), opts.seed)?;
        let n = solution.graph.len();
        (outcomes, secs, solution.lower_bound, solution.iterations, n, "blind initial graph".to_string())
    };
    let row = Tally::of(&outcomes).row(
        experiment,
        scene,
        method,
        Some(secs),
        format!("{note}; {base_note}; L(b0) = {lower_bound:.3} after {iterations} trials, {nodes} graph nodes"),
    );
    Ok((row, outcomes))
}

/// Validation folds on which a solved POMDP-DC graph is checked against its base (see the module
/// documentation).
pub const GUARD_FOLDS: usize = 2;

/// MCVI's guarantee (the solved graph is at least its base) holds in the planning model; a model that
/// misjudges the readings can make the solver "improve" the base into a worse policy on real
/// instances. So the procedure is repeated on the first [`GUARD_FOLDS`] validation folds: the
/// candidate's base is built and solved from on a fold's training part, and the graph and the base
/// alone are run on the fold's held-out instances. Returns their mean accuracies (graph, base); the
/// experiments keep the base alone when the graph is less accurate.
fn guard(
    v: &Validation,
    spec: &Spec,
    chosen: Candidate,
    settings: &crate::harness::SolveSettings,
    seed: u64,
) -> Result<(f64, f64)> {
    let folds = &v.folds[..GUARD_FOLDS.min(v.folds.len())];
    let (mut solved, mut alone) = (0.0, 0.0);
    for (fd, fsys) in folds {
        let fs = spec.scenario(fd, fsys)?;
        let base =
            chosen.build(&fs, fd)?.ok_or_else(|| Error::invalid("base", "the chosen candidate does not apply"))?;
        let (controller, _, _) = dc::solve_from_base(&fs.model, settings, base.clone())?;
        solved += accuracy(&dc::evaluate(&fs, &controller, seed)?.iter().map(|o| o.correct).collect::<Vec<_>>());
        alone += accuracy(&base_alone(&fs, &base, seed)?.iter().map(|o| o.correct).collect::<Vec<_>>());
    }
    let n = folds.len().max(1) as f64;
    Ok((solved / n, alone / n))
}

/// Which optional rows a table has.
#[derive(Debug, Clone, Copy)]
struct Which {
    single_average: bool,
    disc_obs: bool,
    mv_static: bool,
}

/// The naive-Bayes, single-view SVM and multi-view SVM rows of one data set with a budget of
/// `budget` views (the shared body of Tables 6 and 7).
fn dc_rows(
    d: &DcData,
    experiment: &str,
    budget: u64,
    which: Which,
    opts: &Options,
    progress: &dyn Fn(&str),
) -> Result<Vec<Row>> {
    let Which { single_average: with_single_average, disc_obs: with_disc_obs, mv_static: with_mv_static } = which;
    let n = d.channels.len();
    let b = budget as usize;
    let mut rows = Vec::new();
    let mut paired = Paired::default();
    let tag = |m: &str| progress(&format!("{experiment} {}: {m}", d.name));
    let static_name = format!("SVM static best {b}");
    let mv_static_name = format!("MV-SVM static best {b}");

    tag("naive Bayes");
    let nb = d.system(naive_bayes(), Fusion::Sum, Vec::new(), opts, 10)?;
    if with_single_average {
        rows.push(single_average_row(&nb, d, experiment, "NB single view avg", "naive Bayes")?);
    }
    rows.push(static_row(&nb, d, experiment, &format!("NB static best {b}"), "naive Bayes", b)?);
    rows.push(infor_row(&nb, d, experiment, b, opts)?);
    tag("POMDP [2] (solving)");
    let spec = Spec::new(singles(n), ObservationKind::HISTOGRAM, DcReward::Correct { reward: 10.0 }, budget);
    let s = spec.scenario(d, &nb)?;
    rows.push(
        planned(
            &s,
            d,
            None,
            opts,
            experiment,
            &d.name,
            "POMDP",
            "naive Bayes (eq. 7), reward r_c = 10 for a correct decision".into(),
        )?
        .0,
    );

    tag("single-view SVM");
    let folds = d.validation_folds(VALIDATION_FOLDS, opts, 95)?;
    let svm_sys = d.system(svm(), Fusion::Sum, Vec::new(), opts, 11)?;
    let svm_folds = Validation::new(&folds, |f| f.system(svm(), Fusion::Sum, Vec::new(), opts, 11))?;
    if with_single_average {
        rows.push(single_average_row(&svm_sys, d, experiment, "SVM single view avg", "single-view SVM")?);
    }
    let row = static_row(&svm_sys, d, experiment, &static_name, "single-view SVM", b)?;
    paired.record(&static_name, static_correct(&svm_sys, d, &d.test, &best_channels(&svm_sys, d, b)?)?);
    rows.push(row);
    let spec = Spec::new(singles(n), ObservationKind::HISTOGRAM, DcReward::PAPER, budget);
    let s = spec.scenario(d, &svm_sys)?;
    let (row, outcomes) = greedy_row(&s, experiment, &d.name, "SVM Infor", "single-view SVM", opts)?;
    paired.record("SVM Infor", outcomes);
    rows.push(row);
    tag("POMDP-DC (solving)");
    let push_planned = |rows: &mut Vec<Row>, paired: &mut Paired, (row, outcomes): (Row, Vec<DcOutcome>)| {
        paired.record(&row.method, outcomes.iter().map(|o| o.correct).collect());
        rows.push(row);
    };
    push_planned(
        &mut rows,
        &mut paired,
        planned(
            &s,
            d,
            Some((&svm_folds, &spec)),
            opts,
            experiment,
            &d.name,
            "POMDP-DC",
            "single-view SVM, eq. (8), margin reward delta = 0.8, histograms".into(),
        )?,
    );
    if with_disc_obs {
        tag("POMDP-DC w/ DiscObs (solving)");
        let spec = Spec::new(singles(n), ObservationKind::DiscObs { temperature: 1.0 }, DcReward::PAPER, budget);
        let s = spec.scenario(d, &svm_sys)?;
        push_planned(
            &mut rows,
            &mut paired,
            planned(
                &s,
                d,
                Some((&svm_folds, &spec)),
                opts,
                experiment,
                &d.name,
                "POMDP-DC w/ DiscObs",
                "single-view SVM, O proportional to exp(SVM score)".into(),
            )?,
        );
    }

    tag("multi-view SVM");
    let mv = d.system(svm(), Fusion::Pairs, Vec::new(), opts, 12)?;
    let mv_folds = Validation::new(&folds, |f| f.system(svm(), Fusion::Pairs, Vec::new(), opts, 12))?;
    if with_mv_static {
        let best = best_channels(&svm_sys, d, b)?;
        let correct = static_correct(&mv, d, &d.test, &best)?;
        paired.record(&mv_static_name, correct.clone());
        rows.push(Tally::fixed(correct, b, budget).row(
            experiment,
            &d.name,
            &mv_static_name,
            None,
            format!(
                "multi-view SVM (pairs); views {} (best single-view SVM accuracy on training instances)",
                names(&mv, &best)
            ),
        ));
        tag("MV-SVM POMDP-DC (solving)");
        let spec = Spec::new(singles(n), ObservationKind::HISTOGRAM, DcReward::PAPER, budget);
        let s = spec.scenario(d, &mv)?;
        push_planned(
            &mut rows,
            &mut paired,
            planned(
                &s,
                d,
                Some((&mv_folds, &spec)),
                opts,
                experiment,
                &d.name,
                "MV-SVM POMDP-DC",
                "multi-view SVM (pairs), single-view observe actions".into(),
            )?,
        );
    }
    tag("POMDP-DC-MO (solving)");
    let mut groups = singles(n);
    groups.extend(subsets(n, 2));
    let spec = Spec::new(groups, ObservationKind::HISTOGRAM, DcReward::PAPER, budget);
    let s = spec.scenario(d, &mv)?;
    push_planned(
        &mut rows,
        &mut paired,
        planned(
            &s,
            d,
            Some((&mv_folds, &spec)),
            opts,
            experiment,
            &d.name,
            "POMDP-DC-MO",
            "multi-view SVM (pairs), single views and meta-observations of two views".into(),
        )?,
    );
    paired.annotate(&mut rows, "POMDP-DC", &[&static_name, "SVM Infor"]);
    paired.annotate(&mut rows, "POMDP-DC w/ DiscObs", &[&static_name, "POMDP-DC"]);
    paired.annotate(&mut rows, "MV-SVM POMDP-DC", &[&mv_static_name, "POMDP-DC"]);
    paired.annotate(&mut rows, "POMDP-DC-MO", &["POMDP-DC", "MV-SVM POMDP-DC", &static_name]);
    Ok(rows)
}

/// The greedy selection with the POMDP-DC's own classifier and observation model: Infor \[5\] on the
/// model's exact class posterior ([`DcBase::information_gain`]), reading until the budget is spent,
/// recognised by the fused scores.
fn greedy_row(
    s: &DcScenario,
    experiment: &str,
    scene: &str,
    method: &str,
    classifier: &str,
    opts: &Options,
) -> Result<(Row, Vec<bool>)> {
    let outcomes = base_alone(s, &DcBase::information_gain(), opts.seed)?;
    let row = Tally::of(&outcomes).row(
        experiment,
        scene,
        method,
        None,
        format!("{classifier}; greedy expected information gain under the POMDP-DC's observation model"),
    );
    Ok((row, outcomes.iter().map(|o| o.correct).collect()))
}

/// The Table 6 vehicles: MSTAR-like (10 classes, 12 views) with
/// - each class's most informative side its own (`class_azimuth_spread_deg = 360`: the classes' best
///   azimuths spread evenly around the vehicle), as the paper's MSTAR rows imply (Infor, adaptive,
///   beats the static best three views by 8.9 points with naive Bayes); with one best side for all
///   classes the static best three views are the best views of every instance;
/// - 120 samples per (class, view) cell (the planning model's histograms count 20 decision symbols
///   per class and view on the training half: with 20 training samples per cell the greedy rules
///   and the solver chase noise in them);
/// - noise `TABLE6_NOISE`.
pub fn table6_config() -> VehicleConfig {
    VehicleConfig {
        noise: TABLE6_NOISE,
        samples_per_cell: 120,
        class_azimuth_spread_deg: 360.0,
        ..VehicleConfig::mstar_like()
    }
}

/// The noise of the Table 6 vehicles.
pub const TABLE6_NOISE: f64 = 3.5;

/// The Table 6 data: synthetic MSTAR-like vehicles, 20 PCA dimensions per view.
///
/// # Errors
/// From data generation and preparation.
pub fn table6_data(opts: &Options) -> Result<DcData> {
    let raw = synthetic::vehicles(&table6_config(), &mut rng(opts.seed, 1))?;
    DcData::prepare(&raw, "MSTAR-like, 3 views", 20, 0.5, true, opts, 60)
}

/// Table 6: three actively selected views on MSTAR-like vehicles (rows as the paper's Table 6).
///
/// ```no_run
/// let rows = activerec::dc_experiments::table6(&activerec::experiments::Options::quick(), &|m| eprintln!("{m}"))?;
/// assert!(rows.iter().any(|r| r.method == "POMDP-DC-MO"));
/// # Ok::<(), activerec::Error>(())
/// ```
///
/// # Errors
/// From data generation, the classifiers, the solver.
pub fn table6(opts: &Options, progress: &dyn Fn(&str)) -> Result<Vec<Row>> {
    let d = table6_data(opts)?;
    dc_rows(&d, "table6", 3, Which { single_average: true, disc_obs: false, mv_static: true }, opts, progress)
}

/// The synthetic many-view data of Table 7: 15 classes, 13 views whose informativeness falls off
/// sharply away from the best one (the paper's 13 face poses), the classes' best views spread over
/// 45 degrees (a side pose shows one face's features best, another's a little further round), 80
/// samples per (class, view) cell and noise 3.
pub fn many_views_config() -> VehicleConfig {
    VehicleConfig {
        name: "synthetic 13-view".into(),
        n_classes: 15,
        n_views: 13,
        dim: 64,
        samples_per_cell: 80,
        noise: 3.0,
        sharpness: 4.0,
        min_informativeness: 0.15,
        best_azimuth_deg: 180.0,
        class_azimuth_spread_deg: 45.0,
        ..VehicleConfig::mstar_like()
    }
}

const TABLE7: Which = Which { single_average: false, disc_obs: true, mv_static: false };

/// Table 7: three views of differing quality, on the real UCI mfeat digits (six feature sets as six
/// views) and on synthetic 13-view data (rows as the paper's Table 7).
///
/// ```no_run
/// let rows = activerec::dc_experiments::table7(&activerec::experiments::Options::quick(), &|m| eprintln!("{m}"))?;
/// assert!(rows.iter().any(|r| r.method == "POMDP-DC w/ DiscObs"));
/// # Ok::<(), activerec::Error>(())
/// ```
///
/// # Errors
/// From loading and generating data, the classifiers, the solver.
pub fn table7(opts: &Options, progress: &dyn Fn(&str)) -> Result<Vec<Row>> {
    let raw = datasets::mfeat::load_all()?;
    let d = DcData::prepare(&raw, "mfeat, 6 feature sets, 3 views", 20, 0.5, false, opts, 70)?;
    let mut rows = dc_rows(&d, "table7", 3, TABLE7, opts, progress)?;
    let raw = synthetic::vehicles(&many_views_config(), &mut rng(opts.seed, 2))?;
    let d = DcData::prepare(&raw, "synthetic 13 views, 3 views", 20, 0.5, true, opts, 71)?;
    rows.extend(dc_rows(&d, "table7", 3, TABLE7, opts, progress)?);
    Ok(rows)
}

/// One point of Fig. 6: a policy after `iterations` MCVI trials.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LearningPoint {
    /// Trials.
    pub iterations: usize,
    /// Solve time in seconds.
    pub elapsed_s: f64,
    /// L(b0): the policy's expected margin reward (eq. 10) on the planning model.
    pub training_reward: f64,
    /// Mean margin reward on the test instances.
    pub test_reward: f64,
    /// Test accuracy.
    pub test_accuracy: f64,
}

/// Fig. 6 and Fig. 7 data.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LearningCurves {
    /// Fig. 6: the POMDP-DC with δ = 0.8 at increasing numbers of trials.
    pub fig6: Vec<LearningPoint>,
    /// Fig. 7: per δ, the same curve (accuracy against trials).
    pub fig7: Vec<(f64, Vec<LearningPoint>)>,
}

fn checkpoints(max: usize) -> Vec<usize> {
    let mut v = Vec::new();
    let mut k = 1;
    while k < max {
        v.push(k);
        k *= 4;
    }
    v.push(max.max(1));
    v
}

fn learning_curve(d: &DcData, sys: &Arc<DcSystem>, delta: f64, opts: &Options) -> Result<Vec<LearningPoint>> {
    let spec = Spec::new(singles(d.channels.len()), ObservationKind::HISTOGRAM, DcReward::Margin { delta }, 3);
    let s = spec.scenario(d, sys)?;
    let paper = DcReward::PAPER;
    let base = dc_solve_settings(opts);
    let static_base = Candidate::Static
        .build(&s, d)?
        .ok_or_else(|| Error::invalid("base", "the static selection needs single-view actions"))?;
    // The test reward is measured with the paper's δ, so curves of different δ compare.
    let point =
        |iterations: usize, elapsed_s: f64, training_reward: f64, outcomes: &[DcOutcome]| -> Result<LearningPoint> {
            let world = s.world.inner();
            let mut reward = 0.0;
            for (i, o) in outcomes.iter().enumerate() {
                let v =
                    crate::dc::DcVisible { taken: o.taken.iter().map(|&a| a as u16).collect(), ..Default::default() };
                let scores = world.real_scores(i, &v, usize::MAX)?;
                reward += paper.of(&scores, world.instances()[i].class);
            }
            Ok(LearningPoint {
                iterations,
                elapsed_s,
                training_reward,
                test_reward: reward / outcomes.len().max(1) as f64,
                test_accuracy: accuracy(&outcomes.iter().map(|o| o.correct).collect::<Vec<_>>()),
            })
        };
    // Before the first trial the policy is the base itself; its training reward is its value in the
    // planning model, by Monte Carlo.
    let planning = mcvi_solver::WithBase::new(s.model.clone(), static_base.clone(), dc::BASE_ROLLOUT_STEPS);
    let mut r = pomdp_core::rng::stream(0xba5e, 0);
    let value = (0..BASE_VALUE_EPISODES)
        .map(|_| {
            let start = pomdp_core::Generative::initial_state(&planning, &mut r);
            planning.base_return(&start.inner, &start.belief, &mut r)
        })
        .sum::<f64>()
        / BASE_VALUE_EPISODES as f64;
    let mut out = vec![point(0, 0.0, value, &base_alone(&s, &static_base, opts.seed)?)?];
    for k in checkpoints(base.iterations) {
        let settings = crate::harness::SolveSettings { iterations: k, ..base };
        let (controller, solution, secs) = dc::solve_from_base(&s.model, &settings, static_base.clone())?;
        let outcomes = dc::evaluate(&s, &controller, opts.seed)?;
        out.push(point(solution.iterations, secs, solution.lower_bound, &outcomes)?);
    }
    Ok(out)
}

/// Episodes of the Monte Carlo estimate of a base policy's value in the planning model.
const BASE_VALUE_EPISODES: usize = 4000;

/// Figs. 6 and 7 on the Table 6 data: the POMDP-DC's training reward, test reward and test accuracy
/// as MCVI trials accumulate (the first point, at 0 trials, is the base policy alone; each later one,
/// at 1, 4, 16, ... trials, is a solve of that many trials: with an iteration limit the solver is
/// deterministic), for δ = 0.8 and for δ in {0.1, 0.2, 0.4, 0.8, 1.6, 3.2}.
/// Every solve starts from the static selection as its base policy (the single views ranked by
/// their accuracy on training instances, [`crate::dc::DcBase::ranked`]), so a curve shows what MCVI
/// adds to it; from MCVI's blind graph the early policies read nothing at small δ.
///
/// # Errors
/// From the data, the classifiers, the solver.
pub fn learning_curves(opts: &Options, progress: &dyn Fn(&str)) -> Result<LearningCurves> {
    let d = table6_data(opts)?;
    let sys = d.system(svm(), Fusion::Sum, Vec::new(), opts, 11)?;
    let mut fig7 = Vec::new();
    let mut fig6 = Vec::new();
    for delta in [0.1, 0.2, 0.4, 0.8, 1.6, 3.2] {
        progress(&format!("fig6/7: delta = {delta}"));
        let curve = learning_curve(&d, &sys, delta, opts)?;
        if delta == 0.8 {
            fig6 = curve.clone();
        }
        fig7.push((delta, curve));
    }
    Ok(LearningCurves { fig6, fig7 })
}

/// Fig. 8 data: accuracy against the number of features read, per policy.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FeatureCurves {
    /// `(policy, accuracy after 1..=6 features)`.
    pub curves: Vec<(String, Vec<f64>)>,
    /// The final rows (accuracy after the policy classified).
    pub rows: Vec<Row>,
}

/// Fig. 8: six single PCA coordinates of the first view of the Table 6 data, at most six read; a
/// 1-feature policy (1-D SVMs fused by eq. (8)), a 3-feature policy (two meta-observations of three
/// features, joint SVMs) and POMDP-DC-MO (meta-observations of one to three features, joint SVMs).
/// The accuracy after `k` features is that of the fused scores of the readings of the actions taken
/// until `k` features were read (a policy that classified without reading counts its final decision
/// at every `k`).
///
/// # Errors
/// From the data, the classifiers, the solver.
pub fn feature_curves(opts: &Options, progress: &dyn Fn(&str)) -> Result<FeatureCurves> {
    let d = table6_data(opts)?;
    let channels: Vec<Channel> =
        (0..6).map(|f| Channel { name: format!("pca{f}"), view: 0, sensor: 0, features: vec![f] }).collect();
    let scalar = SymbolSpec::Scalar { bits: 3 };
    let triples = subsets(6, 3);
    let pairs = subsets(6, 2);
    let mut mo_groups = singles(6);
    mo_groups.extend(pairs.iter().cloned());
    mo_groups.extend(triples.iter().cloned());
    let mut joint = pairs.clone();
    joint.extend(triples.iter().cloned());
    // (policy, fusion, joint classifiers, observe actions)
    type Setup<'a> = (&'a str, Fusion, Vec<Vec<usize>>, Vec<Vec<usize>>);
    let setups: [Setup; 3] = [
        ("1-feature", Fusion::Sum, Vec::new(), singles(6)),
        ("3-feature", Fusion::PerAction, triples.clone(), triples.clone()),
        ("POMDP-DC-MO", Fusion::PerAction, joint, mo_groups),
    ];
    let mut curves = Vec::new();
    let mut rows = Vec::new();
    let folds = d.validation_folds(VALIDATION_FOLDS, opts, 95)?;
    for (i, (name, fusion, joint_groups, groups)) in setups.into_iter().enumerate() {
        progress(&format!("fig8: {name} (solving)"));
        let settings = SystemSettings { scorer: svm(), symbols: scalar, fusion, joint_groups };
        let sys = d.system_with(&settings, channels.clone(), opts, 80 + i as u64)?;
        let v = Validation::new(&folds, |f| f.system_with(&settings, channels.clone(), opts, 80 + i as u64))?;
        let spec = Spec::new(groups, ObservationKind::HISTOGRAM, DcReward::PAPER, 6);
        let s = spec.scenario(&d, &sys)?;
        let (row, outcomes) = planned(
            &s,
            &d,
            Some((&v, &spec)),
            opts,
            "fig8",
            "MSTAR-like view 0, 6 features",
            name,
            format!("{fusion:?} fusion of SVMs"),
        )?;
        let acc: Vec<f64> = (1..=6)
            .map(|k| {
                // Before its first reading a policy knows nothing; once it has classified, its
                // recognition stays what it was.
                let ok = outcomes
                    .iter()
                    .filter(|o| match o.progress.iter().rev().find(|p| p.0 <= k) {
                        Some(p) => p.1,
                        None => o.progress.is_empty() && o.correct,
                    })
                    .count();
                ok as f64 / outcomes.len().max(1) as f64
            })
            .collect();
        curves.push((name.to_string(), acc));
        rows.push(row);
    }
    Ok(FeatureCurves { curves, rows })
}

fn plot_err<E: std::fmt::Display>(e: E) -> Error {
    Error::invalid("plot", e.to_string())
}

/// A line chart as SVG text: one polyline with markers per series.
///
/// # Errors
/// [`Error::Invalid`] if a series is empty or plotters fails.
pub fn line_chart_svg(title: &str, x_desc: &str, y_desc: &str, series: &[(String, Vec<(f64, f64)>)]) -> Result<String> {
    let pts: Vec<(f64, f64)> = series.iter().flat_map(|s| s.1.iter().copied()).collect();
    if pts.is_empty() {
        return Err(Error::invalid("series", "nothing to plot"));
    }
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for &(x, y) in &pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    let pad = |a: f64, b: f64| {
        if (b - a).abs() < 1e-12 { (a - 0.5, b + 0.5) } else { (a - 0.05 * (b - a), b + 0.05 * (b - a)) }
    };
    let ((x0, x1), (y0, y1)) = (pad(x0, x1), pad(y0, y1));
    let colors = [
        RGBColor(31, 119, 180),
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
        RGBColor(148, 103, 189),
        RGBColor(255, 127, 14),
        RGBColor(140, 86, 75),
    ];
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (640, 420)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 18))
            .margin(15)
            .x_label_area_size(40)
            .y_label_area_size(55)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc(y_desc)
            .label_style(("sans-serif", 13))
            .light_line_style(RGBColor(240, 240, 240))
            .draw()
            .map_err(plot_err)?;
        for (i, (name, data)) in series.iter().enumerate() {
            let c = colors[i % colors.len()];
            chart
                .draw_series(LineSeries::new(data.iter().copied(), c.stroke_width(2)))
                .map_err(plot_err)?
                .label(name.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
            chart.draw_series(data.iter().map(|&p| Circle::new(p, 3, c.filled()))).map_err(plot_err)?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 13))
            .draw()
            .map_err(plot_err)?;
        root.present().map_err(plot_err)?;
    }
    Ok(buf)
}

impl LearningCurves {
    /// Fig. 6 as SVG: training reward, test reward and test accuracy against solve time.
    ///
    /// # Errors
    /// From [`line_chart_svg`].
    pub fn fig6_svg(&self) -> Result<String> {
        let pick = |f: fn(&LearningPoint) -> f64| self.fig6.iter().map(|p| (p.elapsed_s, f(p))).collect::<Vec<_>>();
        line_chart_svg(
            "Fig. 6: POMDP-DC policy learning (delta = 0.8)",
            "solve time (s)",
            "reward / accuracy",
            &[
                ("training reward L(b0)".into(), pick(|p| p.training_reward)),
                ("test reward (eq. 10)".into(), pick(|p| p.test_reward)),
                ("test accuracy".into(), pick(|p| p.test_accuracy)),
            ],
        )
    }

    /// Fig. 7 as SVG: test accuracy against MCVI trials, one line per δ.
    ///
    /// # Errors
    /// From [`line_chart_svg`].
    pub fn fig7_svg(&self) -> Result<String> {
        let series: Vec<(String, Vec<(f64, f64)>)> = self
            .fig7
            .iter()
            .map(|(d, c)| {
                (format!("delta = {d}"), c.iter().map(|p| (p.iterations as f64, 100.0 * p.test_accuracy)).collect())
            })
            .collect();
        line_chart_svg("Fig. 7: test accuracy for margins delta", "MCVI trials", "test accuracy (%)", &series)
    }
}

impl FeatureCurves {
    /// Fig. 8 as SVG.
    ///
    /// # Errors
    /// From [`line_chart_svg`].
    pub fn svg(&self) -> Result<String> {
        let series: Vec<(String, Vec<(f64, f64)>)> = self
            .curves
            .iter()
            .map(|(n, a)| (n.clone(), a.iter().enumerate().map(|(k, &v)| ((k + 1) as f64, 100.0 * v)).collect()))
            .collect();
        line_chart_svg("Fig. 8: accuracy against features read", "features read", "test accuracy (%)", &series)
    }
}

/// Run Figs. 6-8 and write `fig6.svg`, `fig7.svg`, `fig8.svg` and `figures_dc.json` into `dir`;
/// returns the Fig. 8 rows.
///
/// # Errors
/// From the experiments; [`Error::Invalid`] naming the file that could not be written.
pub fn write_figures(opts: &Options, dir: &std::path::Path, progress: &dyn Fn(&str)) -> Result<Vec<Row>> {
    let learning = learning_curves(opts, progress)?;
    let features = feature_curves(opts, progress)?;
    let write = |name: &str, text: String| -> Result<()> {
        let p = dir.join(name);
        Ok(pomdp_core::io::write_atomic(&p, text)?)
    };
    std::fs::create_dir_all(dir).map_err(|e| Error::invalid("output", format!("{}: {e}", dir.display())))?;
    write("fig6.svg", learning.fig6_svg()?)?;
    write("fig7.svg", learning.fig7_svg()?)?;
    write("fig8.svg", features.svg()?)?;
    let json = serde_json::json!({ "learning": learning, "features": features.curves });
    write("figures_dc.json", serde_json::to_string_pretty(&json).map_err(plot_err)?)?;
    Ok(features.rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn subsets_enumerate_combinations() {
        assert_eq!(subsets(4, 2).len(), 6);
        assert_eq!(subsets(6, 3).len(), 20);
        assert_eq!(subsets(3, 2), vec![vec![0, 1], vec![0, 2], vec![1, 2]]);
        assert_eq!(singles(2), vec![vec![0], vec![1]]);
    }

    #[test]
    fn checkpoints_grow_fourfold_up_to_the_limit() {
        assert_eq!(checkpoints(10), vec![1, 4, 10]);
        assert_eq!(checkpoints(300), vec![1, 4, 16, 64, 256, 300]);
        assert_eq!(checkpoints(1), vec![1]);
    }

    #[test]
    fn svg_charts_name_their_series() {
        let svg = line_chart_svg("t", "x", "y", &[("a line".into(), vec![(0.0, 1.0), (1.0, 2.0)])]).unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("a line"));
        assert!(line_chart_svg("t", "x", "y", &[]).is_err());
    }

    #[test]
    fn entropy_and_softmax() {
        let mut p = [0.0; 2];
        softmax_into(&[0.0, 0.0], &mut p);
        assert_eq!(p, [0.5, 0.5]);
        assert!((entropy(&p) - 2f64.ln()).abs() < 1e-12);
    }

    #[test]
    fn paired_differences_count_the_discordant_instances() {
        let a = [true, true, false, true, false];
        let b = [true, false, false, false, true];
        let (d, ci, wins, losses) = paired_difference(&a, &b);
        assert_eq!((wins, losses), (2, 1));
        assert!((d - 0.2).abs() < 1e-12);
        // Var of {0, +1, 0, +1, -1} about 0.2 is 3/5 - 0.04 = 0.56.
        assert!((ci - 1.96 * (0.56f64 / 5.0).sqrt()).abs() < 1e-12);
        let (d, ci, wins, losses) = paired_difference(&a, &a);
        assert_eq!((d, ci, wins, losses), (0.0, 0.0, 0, 0));
    }

    proptest::proptest! {
        #[test]
        fn a_paired_difference_is_the_difference_of_accuracies(v in proptest::collection::vec((proptest::bool::ANY, proptest::bool::ANY), 1..200)) {
            let (a, b): (Vec<bool>, Vec<bool>) = v.into_iter().unzip();
            let (d, ci, _, _) = paired_difference(&a, &b);
            proptest::prop_assert!((d - (accuracy(&a) - accuracy(&b))).abs() < 1e-12);
            proptest::prop_assert!((0.0..=1.96).contains(&ci));
        }
    }

    fn small() -> (DcData, Options) {
        let opts = Options {
            test_instances: 120,
            tuning_instances: 50,
            solve: crate::harness::SolveSettings { iterations: 4, particles: 16, horizon: 8, seed: 3 },
            toy_solve: crate::harness::SolveSettings { iterations: 4, particles: 16, horizon: 8, seed: 3 },
            seed: 5,
        };
        let cfg = VehicleConfig {
            n_classes: 3,
            n_views: 4,
            dim: 12,
            samples_per_cell: 24,
            noise: 2.5,
            class_azimuth_spread_deg: 360.0,
            ..VehicleConfig::mstar_like()
        };
        let raw = synthetic::vehicles(&cfg, &mut rng(1, 1)).unwrap();
        (DcData::prepare(&raw, "small", 5, 0.5, true, &opts, 9).unwrap(), opts)
    }

    #[test]
    fn the_guard_compares_the_solved_graph_and_its_base_on_the_same_folds() {
        let (d, opts) = small();
        let folds = d.validation_folds(3, &opts, 4).unwrap();
        let v = Validation::new(&folds, |f| f.system(svm(), Fusion::Sum, Vec::new(), &opts, 11)).unwrap();
        let spec = Spec::new(singles(4), ObservationKind::HISTOGRAM, DcReward::PAPER, 2);
        let mut settings = opts.solve;
        settings.iterations = 3;
        let (solved, alone) = guard(&v, &spec, Candidate::InfoGain, &settings, 1).unwrap();
        // The base's figure is the mean of running it alone on the first GUARD_FOLDS folds.
        let mut expected = 0.0;
        for (fd, fsys) in &v.folds[..GUARD_FOLDS] {
            let fs = spec.scenario(fd, fsys).unwrap();
            let out = base_alone(&fs, &DcBase::information_gain(), 1).unwrap();
            assert!(out.iter().all(|o| o.channels == 2));
            expected += accuracy(&out.iter().map(|o| o.correct).collect::<Vec<_>>()) / GUARD_FOLDS as f64;
        }
        assert!((alone - expected).abs() < 1e-12, "{alone} vs {expected}");
        assert!((0.0..=1.0).contains(&solved));
        assert!(solved > 1.0 / 3.0, "the solved graph is at chance: {solved}");
    }
}
