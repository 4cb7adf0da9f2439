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
//! policies) is solved from a base policy ([`crate::dc::solve_from_base`]) chosen on the training
//! instances only: the observe actions ranked by the accuracy of their readings alone, read in that
//! order until the budget is spent (over single views, or for meta-observation models over every
//! action if that rule has the larger value in the planning model, which is fitted on training data);
//! each row's note names the base and the views it reads. The POMDP \[2\] baseline and the learning curves of Figs. 6 and 7 start from MCVI's blind
//! graph.
//!
//! The Table 6 vehicles have noise 4 (the generator's MSTAR-like default is 3, with which the
//! static best three views recognise every test instance); the 13-view set has 15 classes, noise 2
//! and a sharply peaked view quality ([`many_views_config`]). The POMDP-DC solves use five times the
//! particles and trials of the POMDP-RC settings ([`dc_solve_settings`]).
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
        let train_instances = data.assemble_instances(&split.train, 4 * opts.tuning_instances.max(100), &mut r)?;
        let channels = if views_as_channels {
            (0..data.n_views()).map(|z| Channel::whole(&data, z, 0, format!("view {z}"))).collect::<Result<_>>()?
        } else {
            (0..data.n_sensors())
                .map(|s| Channel::whole(&data, 0, s, data.sensors()[s].name.clone()))
                .collect::<Result<_>>()?
        };
        Ok(DcData { name: name.into(), data, train: split.train, train_instances, tuning, test, channels })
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
        let model =
            DcModel::new(Arc::clone(sys), &self.data, &self.train, &self.train_instances, groups, kind, reward)?;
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

/// The base policy of a POMDP-DC solve, chosen on the tuning (training) instances only, and a note
/// naming it.
///
/// Every observe action is ranked by the accuracy of its readings alone on the tuning instances. Two
/// candidate rules read in that order until the budget is spent: over the single-channel actions
/// only (the static best-n selection as a policy), and, when the model has meta-observations, over
/// every action (a meta-observation first when one is better than every single channel). The one of
/// larger value in the planning model ([`base_value`]) is the base (the single-channel rule on ties).
fn choose_base(s: &DcScenario, d: &DcData) -> Result<(DcBase, String)> {
    let dc = s.dc();
    let sys = dc.system();
    let groups = dc.groups();
    let acc: Vec<f64> = (0..groups.len())
        .map(|g| Ok(accuracy(&taken_correct(sys, d, &d.tuning, groups, &[g])?)))
        .collect::<Result<_>>()?;
    let ranked = |mut ids: Vec<usize>| {
        ids.sort_by(|&a, &b| acc[b].total_cmp(&acc[a]).then(a.cmp(&b)));
        ids
    };
    let mut candidates = vec![("single views", ranked((0..groups.len()).filter(|&g| groups[g].len() == 1).collect()))];
    if groups.iter().any(|g| g.len() > 1) {
        candidates.push(("all actions", ranked((0..groups.len()).collect())));
    }
    // Candidates are compared by their value in the planning model (the margin reward the solver
    // maximises, its histograms and expected scores cross-fitted on the training data): the training
    // accuracy of a fixed set of views is near 100% for every candidate, since the classifiers were
    // fitted on those instances.
    let mut best: Option<(f64, f64, &str, DcBase, Vec<usize>)> = None;
    for (label, order) in candidates {
        let base = DcBase::ranked(order);
        let plan = base.plan(&s.model);
        let a = accuracy(&taken_correct(sys, d, &d.tuning, groups, &plan)?);
        let value = base_value(s, &base);
        if best.as_ref().is_none_or(|b| value > b.0) {
            best = Some((value, a, label, base, plan));
        }
    }
    let (value, a, label, base, plan) = best.unwrap_or((0.0, 0.0, "none", DcBase::ranked(Vec::new()), Vec::new()));
    let read: Vec<String> = plan.iter().map(|&g| format!("[{}]", names(sys, &groups[g]))).collect();
    let note = format!(
        "base: read {} then classify ({label} ranked by accuracy alone on training instances; {:.1}% there, \
         value {value:.3} in the planning model)",
        if read.is_empty() { "nothing".to_string() } else { read.join(", ") },
        100.0 * a
    );
    Ok((base, note))
}

/// Episodes of the Monte Carlo estimate of a base policy's value in the planning model.
const BASE_VALUE_EPISODES: usize = 4000;

/// The value at b0 of `base` in the planning model: the mean return of [`BASE_VALUE_EPISODES`] runs
/// (a fixed stream, so the choice is deterministic).
fn base_value(s: &DcScenario, base: &DcBase) -> f64 {
    let planning = mcvi_solver::WithBase::new(s.model.clone(), base.clone(), dc::BASE_ROLLOUT_STEPS);
    let mut r = pomdp_core::rng::stream(0xba5e, 0);
    let total: f64 = (0..BASE_VALUE_EPISODES)
        .map(|_| {
            let start = pomdp_core::Generative::initial_state(&s.model, &mut r);
            planning.base_return(&start, &mut r)
        })
        .sum();
    total / BASE_VALUE_EPISODES as f64
}

/// Solve a scenario and evaluate its policy on the test instances: from the base policy of
/// [`choose_base`] on the training instances of `base_from` when given (the POMDP-DC rows), else from
/// MCVI's blind graph (the POMDP \[2\] baseline).
fn planned(
    s: &DcScenario,
    base_from: Option<&DcData>,
    opts: &Options,
    experiment: &str,
    scene: &str,
    method: &str,
    note: String,
) -> Result<(Row, Vec<DcOutcome>)> {
    let settings = dc_solve_settings(opts);
    let (outcomes, secs, lower_bound, iterations, nodes, base_note) = if let Some(d) = base_from {
        let (base, base_note) = choose_base(s, d)?;
        let (controller, solution, secs) = dc::solve_from_base(&s.model, &settings, base)?;
        let outcomes = dc::evaluate(s, &controller, opts.seed)?;
        (outcomes, secs, solution.lower_bound, solution.iterations, solution.graph.len(), base_note)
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
    let tag = |m: &str| progress(&format!("{experiment} {}: {m}", d.name));

    tag("naive Bayes");
    let nb = d.system(naive_bayes(), Fusion::Sum, Vec::new(), opts, 10)?;
    if with_single_average {
        rows.push(single_average_row(&nb, d, experiment, "NB single view avg", "naive Bayes")?);
    }
    rows.push(static_row(&nb, d, experiment, &format!("NB static best {b}"), "naive Bayes", b)?);
    rows.push(infor_row(&nb, d, experiment, b, opts)?);
    tag("POMDP [2] (solving)");
    let s = d.scenario(&nb, singles(n), ObservationKind::HISTOGRAM, DcReward::Correct { reward: 10.0 }, budget)?;
    rows.push(
        planned(
            &s,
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
    let svm_sys = d.system(svm(), Fusion::Sum, Vec::new(), opts, 11)?;
    if with_single_average {
        rows.push(single_average_row(&svm_sys, d, experiment, "SVM single view avg", "single-view SVM")?);
    }
    rows.push(static_row(&svm_sys, d, experiment, &format!("SVM static best {b}"), "single-view SVM", b)?);
    tag("POMDP-DC (solving)");
    let s = d.scenario(&svm_sys, singles(n), ObservationKind::HISTOGRAM, DcReward::PAPER, budget)?;
    rows.push(
        planned(
            &s,
            Some(d),
            opts,
            experiment,
            &d.name,
            "POMDP-DC",
            "single-view SVM, eq. (8), margin reward delta = 0.8, histograms".into(),
        )?
        .0,
    );
    if with_disc_obs {
        tag("POMDP-DC w/ DiscObs (solving)");
        let s =
            d.scenario(&svm_sys, singles(n), ObservationKind::DiscObs { temperature: 1.0 }, DcReward::PAPER, budget)?;
        rows.push(
            planned(
                &s,
                Some(d),
                opts,
                experiment,
                &d.name,
                "POMDP-DC w/ DiscObs",
                "single-view SVM, O proportional to exp(SVM score)".into(),
            )?
            .0,
        );
    }

    tag("multi-view SVM");
    let mv = d.system(svm(), Fusion::Pairs, Vec::new(), opts, 12)?;
    if with_mv_static {
        let best = best_channels(&svm_sys, d, b)?;
        let correct = static_correct(&mv, d, &d.test, &best)?;
        rows.push(Tally::fixed(correct, b, budget).row(
            experiment,
            &d.name,
            &format!("MV-SVM static best {b}"),
            None,
            format!(
                "multi-view SVM (pairs); views {} (best single-view SVM accuracy on training instances)",
                names(&mv, &best)
            ),
        ));
        tag("MV-SVM POMDP-DC (solving)");
        let s = d.scenario(&mv, singles(n), ObservationKind::HISTOGRAM, DcReward::PAPER, budget)?;
        rows.push(
            planned(
                &s,
                Some(d),
                opts,
                experiment,
                &d.name,
                "MV-SVM POMDP-DC",
                "multi-view SVM (pairs), single-view observe actions".into(),
            )?
            .0,
        );
    }
    tag("POMDP-DC-MO (solving)");
    let mut groups = singles(n);
    groups.extend(subsets(n, 2));
    let s = d.scenario(&mv, groups, ObservationKind::HISTOGRAM, DcReward::PAPER, budget)?;
    rows.push(
        planned(
            &s,
            Some(d),
            opts,
            experiment,
            &d.name,
            "POMDP-DC-MO",
            "multi-view SVM (pairs), single views and meta-observations of two views".into(),
        )?
        .0,
    );
    Ok(rows)
}

/// The Table 6 vehicles: MSTAR-like (10 classes, 12 views) with the noise raised from 3 to
/// `TABLE6_NOISE`, so that three good views no longer recognise every instance (with the
/// default noise the static best three views score 100%, leaving nothing to compare).
pub fn table6_config() -> VehicleConfig {
    VehicleConfig { noise: TABLE6_NOISE, ..VehicleConfig::mstar_like() }
}

/// The noise of the Table 6 vehicles.
pub const TABLE6_NOISE: f64 = 4.0;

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
/// sharply away from the best one (the paper's 13 face poses).
pub fn many_views_config() -> VehicleConfig {
    VehicleConfig {
        name: "synthetic 13-view".into(),
        n_classes: 15,
        n_views: 13,
        dim: 64,
        samples_per_cell: 24,
        noise: 2.0,
        sharpness: 4.0,
        min_informativeness: 0.15,
        best_azimuth_deg: 180.0,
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
    let s = d.scenario(sys, singles(d.channels.len()), ObservationKind::HISTOGRAM, DcReward::Margin { delta }, 3)?;
    let paper = DcReward::PAPER;
    let base = dc_solve_settings(opts);
    checkpoints(base.iterations)
        .into_iter()
        .map(|k| {
            let settings = crate::harness::SolveSettings { iterations: k, ..base };
            let (solution, secs) = dc::solve(&s.model, &settings)?;
            let outcomes = dc::evaluate(&s, &solution.controller(), opts.seed)?;
            // The test reward is measured with the paper's δ, so curves of different δ compare.
            let world = s.world.inner();
            let mut reward = 0.0;
            for (i, o) in outcomes.iter().enumerate() {
                let v =
                    crate::dc::DcVisible { taken: o.taken.iter().map(|&a| a as u16).collect(), ..Default::default() };
                let scores = world.real_scores(i, &v, usize::MAX)?;
                reward += paper.of(&scores, world.instances()[i].class);
            }
            Ok(LearningPoint {
                iterations: solution.iterations,
                elapsed_s: secs,
                training_reward: solution.lower_bound,
                test_reward: reward / outcomes.len().max(1) as f64,
                test_accuracy: accuracy(&outcomes.iter().map(|o| o.correct).collect::<Vec<_>>()),
            })
        })
        .collect()
}

/// Figs. 6 and 7 on the Table 6 data: the POMDP-DC's training reward, test reward and test accuracy
/// as MCVI trials accumulate (each point, at 1, 4, 16, ... trials, is a solve of that many trials: with an
/// iteration limit the solver is deterministic), for δ = 0.8 and for δ in {0.1, 0.2, 0.4, 0.8, 1.6, 3.2}.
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
    for (i, (name, fusion, joint_groups, groups)) in setups.into_iter().enumerate() {
        progress(&format!("fig8: {name} (solving)"));
        let settings = SystemSettings { scorer: svm(), symbols: scalar, fusion, joint_groups };
        let sys = d.system_with(&settings, channels.clone(), opts, 80 + i as u64)?;
        let s = d.scenario(&sys, groups, ObservationKind::HISTOGRAM, DcReward::PAPER, 6)?;
        let (row, outcomes) = planned(
            &s,
            Some(&d),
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
        std::fs::write(&p, text).map_err(|e| Error::invalid("output", format!("{}: {e}", p.display())))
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
}
