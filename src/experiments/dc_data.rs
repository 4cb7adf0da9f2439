//! Data prepared for the POMDP-DC experiments, the classifiers they use, and static recognition.

use crate::Result;
use crate::common::*;
use crate::dc::{
    Channel, DcModel, DcReward, DcScenario, DcSystem, Fusion, ObservationKind, ScorerKind, SymbolSpec, SystemParams,
};
use crate::experiments::{Run, VALIDATION_FOLDS};
use datasets::features::{Pipeline, PipelineParams, QuantizerSpec, Scaling};
use datasets::{Dataset, Instance};
use discriminative::{Solver, TrainParams, argmax};
use std::sync::Arc;

/// The linear SVM of the experiments: LIBLINEAR's L2-loss SVM, C = 1, bias 1, solved in the primal
/// (`-s 2`, relative gradient tolerance 0.001).
///
/// The objective is that of LIBLINEAR's default `-s 1`. On these data (20-40 PCA dimensions for a
/// few hundred samples, nearly separable) the dual coordinate descent of `-s 1` reached its
/// 300-pass cap in most one-vs-rest problems and finished with the primal Newton method anyway;
/// starting with Newton makes the SVM fits of `reproduce --quick --only table7` 8 times faster (the
/// table 43.6 s -> 24.0 s). The tolerance is ten times LIBLINEAR's `-s 2` default, so that the
/// classifiers are those of the dual with its fallback: at 0.01 the quick run's POMDP-DC w/
/// DiscObs row (O proportional to exp(score)) moved by 4.5 points, at 0.001 every Table 7 row
/// is within one test instance of the dual's.
pub fn svm() -> ScorerKind {
    ScorerKind::Linear(TrainParams::new(Solver::L2LossSvmPrimal).with_c(1.0).with_bias(1.0).with_eps(0.001))
}

/// Naive Bayes over 8-level (3-bit) uniform quantizers, the paper's vehicle quantization.
pub fn naive_bayes() -> ScorerKind {
    ScorerKind::NaiveBayes { bits: 3, smoothing: 1.0 }
}

/// Training instances of the full run's joint classifiers and meta-observation histograms
/// ([`crate::experiments::RunParams::joint_training_instances`]). Instances combine one training
/// sample per view; with 3,600 instances (twelve per tuning instance of the full run) a pair of views
/// sees more of the combinations its samples allow (with 1,200, the multi-view SVM's static best three
/// views scored 86.0% against 87.5% in Table 6, and MV-SVM POMDP-DC 90.3% against 93.5%).
pub const JOINT_TRAINING_INSTANCES: usize = 3_600;

/// The quick run's joint training instances: its joint SVMs (78 pairs of views on the 13-view data,
/// each fitted for the data set and every validation fold) took half of `--quick`'s time with 1,200.
pub const QUICK_JOINT_TRAINING_INSTANCES: usize = 400;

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
    /// Split `raw` with [`Dataset::stratified_split`] (whole groups; every (class, view) cell keeps
    /// test samples and enough training groups for [`VALIDATION_FOLDS`] validation folds), fit
    /// scaling and PCA (`pca_dims`) on the training part, and assemble instances. With
    /// `views_as_channels` every view of sensor 0 is a channel; otherwise every sensor at view 0.
    ///
    /// # Errors
    /// From the data set (a cell too small for the split and the folds names the class and view),
    /// the pipeline and instance assembly.
    pub fn prepare(
        raw: &Dataset,
        name: &str,
        pca_dims: usize,
        test_fraction: f64,
        views_as_channels: bool,
        run: &Run,
        stream: Stream,
    ) -> Result<Self> {
        let mut r = crate::common::stream(run.seed(), stream);
        let split = raw.stratified_split(test_fraction, VALIDATION_FOLDS, &mut r)?;
        let config = PipelineParams {
            scaling: Scaling::Standardize,
            pca_dims: Some(pca_dims),
            quantizer: QuantizerSpec::Uniform { bits: 3 },
        };
        let pipeline = Pipeline::fit(raw, &split.train, &config.check()?)?;
        let data = Arc::new(pipeline.reduce_dataset(raw)?);
        let test = data.assemble_instances(&split.test, run.test_instances(), &mut r)?;
        let tuning = data.assemble_instances(&split.train, run.tuning_instances(), &mut r)?;
        let train_instances = data.assemble_instances(&split.train, run.joint_training_instances(), &mut r)?;
        let channels = if views_as_channels {
            (0..data.n_views()).map(|z| Channel::whole(&data, z, 0, format!("view {z}"))).collect::<Result<_>>()?
        } else {
            (0..data.n_sensors())
                .map(|s| Channel::whole(&data, 0, s, data.sensors()[s].name.clone()))
                .collect::<Result<_>>()?
        };
        Ok(DcData { name: name.into(), data, train: split.train, train_instances, tuning, test, channels })
    }

    /// `folds` validation folds of the training part, dealt by [`Dataset::stratified_folds`] (whole
    /// groups, every (class, view) cell in every fold); fold `f` trains on the other folds'
    /// samples (its training and tuning instances are assembled from them) and tests on
    /// `run.test_instances()` instances assembled from its own. The scaling and PCA stay those
    /// fitted on the whole training part (they use no labels).
    ///
    /// # Errors
    /// [`crate::Error::Data`] for fewer than two folds or a cell of the training part with fewer than
    /// `folds` samples; instance assembly errors.
    pub fn validation_folds(&self, folds: usize, run: &Run, stream: Stream) -> Result<Vec<DcData>> {
        let mut r = crate::common::stream(run.seed(), stream);
        self.data
            .stratified_folds(&self.train, folds, &mut r)?
            .into_iter()
            .enumerate()
            .map(|(f, datasets::Fold { valid, fit })| {
                let test = self.data.assemble_instances(&valid, run.test_instances(), &mut r)?;
                let tuning = self.data.assemble_instances(&fit, run.tuning_instances(), &mut r)?;
                let train_instances = self.data.assemble_instances(&fit, run.joint_training_instances(), &mut r)?;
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
        run: &Run,
        stream: Stream,
    ) -> Result<Arc<DcSystem>> {
        let settings = SystemParams {
            scorer,
            symbols: SymbolSpec::Decision { margin_bins: 2 },
            fusion,
            joint_groups,
            joint_symbol_bins: None,
        };
        self.system_with(&settings, self.channels.clone(), run, stream)
    }

    pub(crate) fn system_with(
        &self,
        settings: &SystemParams,
        channels: Vec<Channel>,
        run: &Run,
        stream: Stream,
    ) -> Result<Arc<DcSystem>> {
        let mut r = crate::common::stream(run.seed(), stream);
        Ok(Arc::new(DcSystem::fit(&self.data, &self.train, &self.train_instances, channels, settings, &mut r)?))
    }

    /// A budgeted scenario over the test instances, with classify offered only after `min_readings`
    /// channels ([`DcModel::with_min_readings`]; 0 offers it from the start).
    ///
    /// # Errors
    /// From [`DcModel::new`], [`DcModel::with_min_readings`] and [`DcScenario::new`].
    pub fn scenario(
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
pub(crate) fn static_correct(
    sys: &DcSystem,
    d: &DcData,
    instances: &[Instance],
    channels: &[usize],
) -> Result<Vec<bool>> {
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

pub(crate) fn read(sys: &DcSystem, d: &DcData, inst: &Instance, k: usize) -> Vec<f64> {
    let ch = &sys.channels()[k];
    let f = &d.data.samples()[inst.samples[ch.view]].features[ch.sensor];
    ch.features.iter().map(|&i| f[i]).collect()
}

/// Single-channel accuracies on `instances`, one per channel.
pub(crate) fn single_accuracies(sys: &DcSystem, d: &DcData, instances: &[Instance]) -> Result<Vec<f64>> {
    (0..sys.channels().len()).map(|k| Ok(accuracy(&static_correct(sys, d, instances, &[k])?))).collect()
}

/// The `n` channels of best single-channel accuracy on the tuning (training) instances.
pub(crate) fn best_channels(sys: &DcSystem, d: &DcData, n: usize) -> Result<Vec<usize>> {
    let acc = single_accuracies(sys, d, &d.tuning)?;
    let mut order: Vec<usize> = (0..acc.len()).collect();
    order.sort_by(|&a, &b| acc[b].total_cmp(&acc[a]).then(a.cmp(&b)));
    order.truncate(n);
    order.sort_unstable();
    Ok(order)
}

/// Trials of every POMDP-DC solve in the full run ([`RunParams::full`](crate::experiments::RunParams::full)).
///
/// On the rows of Tables 6 and 7 (quick and full settings alike) L(b0) reached its final value within
/// the first 10 of 200 trials in every solve (POMDP-DC, MV-SVM POMDP-DC, POMDP-DC-MO, DiscObs, on
/// the MSTAR-like, mfeat and 13-view data), and the later trials only added graph nodes that no
/// start node used, at about 0.4 s each. Forty trials keep four times that margin. The blind solve
/// of the POMDP \[2\] rows gives the same Table 6 row after 40 trials as after 200.
pub const DC_TRIALS: usize = 40;

/// Trials of every POMDP-DC solve with `--quick` ([`RunParams::quick`](crate::experiments::RunParams::quick)). L(b0) levelled off within
/// 10 trials in every solve of the full run ([`DC_TRIALS`]); against 10, 6 trials left every POMDP-DC
/// row's accuracy of the quick run where it was (L(b0) within 0.08) and took Tables 6-7 from 50.4 to
/// 33.1 s, which keeps `--quick` within 2 minutes. The blind POMDP \[2\] solve of the 13-view set
/// needs more: its quick row fell from 77.5 to 63.5%.
pub const QUICK_DC_TRIALS: usize = 6;

/// The MCVI settings of the POMDP-DC solves: the run's [`Run::dc_trials`] trials, and ten times the
/// particles of its `solve`, at least 100 (a view's observation has 20 values, so a backup needs more
/// samples per action than POMDP-RC's 8-level readings; POMDP-DC solves are short, at most four steps).
/// That is 200 in the full run and 100 with `--quick`, which took Tables 6-7 of the quick run from
/// 62.5 to 50.4 s; every POMDP-DC row's accuracy stayed where it was, L(b0) moved by at most 0.03.
pub fn dc_solve_settings(run: &Run) -> crate::common::SolveParams {
    let mut s = run.solve();
    s.iterations = run.dc_trials();
    s.particles = (10 * s.particles).max(100);
    s
}

/// Whether recognising each instance from the readings of the observe actions `taken` (indices into
/// `groups`), fused as the system does, is correct.
pub(crate) fn taken_correct(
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
