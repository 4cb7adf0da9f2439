//! Tables 6 and 7 (Sec. 4.3).

use super::*;
use crate::Result;
use crate::common::Stream;
use crate::dc::{DcBase, DcReward, DcScenario, DcSystem, Fusion, MetaSymbols, ObservationKind};
use crate::experiments::Run;
use crate::report::Row;
use datasets::synthetic::{self, VehicleParams};
use std::sync::Arc;

/// Which optional rows a table has.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Which {
    pub(crate) single_average: bool,
    pub(crate) disc_obs: bool,
    pub(crate) mv_static: bool,
    /// The POMDP-DC-MO rows of eq. (9) with tuple and with joint-classifier meta-observations.
    pub(crate) meta_symbols: bool,
}

/// What the row builders of one table share: the data, the table, the budget, the options and the
/// progress line.
pub(crate) struct RowCtx<'a> {
    pub(crate) d: &'a DcData,
    pub(crate) experiment: &'a str,
    pub(crate) budget: u64,
    pub(crate) run: &'a Run,
    pub(crate) progress: &'a dyn Fn(&str),
}

impl RowCtx<'_> {
    fn tag(&self, m: &str) {
        (self.progress)(&format!("{} {}: {m}", self.experiment, self.d.name));
    }

    /// A POMDP-DC row solved from the base chosen on `folds`, recorded in `paired`.
    fn planned_row(
        &self,
        spec: &Spec,
        sys: &Arc<DcSystem>,
        folds: &Validation,
        method: &str,
        note: &str,
        out: (&mut Vec<Row>, &mut Paired),
    ) -> Result<()> {
        let s = spec.scenario(self.d, sys)?;
        let (d, e) = (self.d, self.experiment);
        let (mut row, outcomes) = planned(&s, d, Some((folds, spec)), self.run, e, &d.name, method, note.into())?;
        // Whether the policy used its meta-observations at all: when it never does, what they
        // return cannot change its outcomes.
        let groups = s.dc().groups();
        if groups.iter().any(|g| g.len() > 1) {
            let meta = outcomes.iter().filter(|o| o.taken.iter().any(|&a| groups[a].len() > 1)).count();
            let text = format!("a meta-observation was read in {meta} of {} test episodes", outcomes.len());
            let note = row.note.get_or_insert_with(String::new);
            note.push_str(&format!("; {text}"));
        }
        out.1.record(&row.method, outcomes.iter().map(|o| o.correct).collect());
        out.0.push(row);
        Ok(())
    }
}

/// The naive-Bayes, single-view SVM and multi-view SVM rows of one data set with a budget of
/// `budget` views (the shared body of Tables 6 and 7).
pub(crate) fn dc_rows(
    d: &DcData,
    experiment: &str,
    budget: u64,
    which: Which,
    run: &Run,
    progress: &dyn Fn(&str),
) -> Result<Vec<Row>> {
    let cx = RowCtx { d, experiment, budget, run, progress };
    let b = budget as usize;
    let mut rows = naive_bayes_rows(&cx, which)?;
    let mut paired = Paired::default();
    let static_name = format!("SVM static best {b}");
    let mv_static_name = format!("MV-SVM static best {b}");
    let folds = d.validation_folds(VALIDATION_FOLDS, run, Stream::DcFolds(95))?;
    let svm_sys = svm_rows(&cx, which, &folds, &static_name, (&mut rows, &mut paired))?;
    multi_view_rows(&cx, which, &folds, &svm_sys, &mv_static_name, (&mut rows, &mut paired))?;
    paired.annotate(&mut rows, "POMDP-DC", &[&static_name, "SVM Infor"]);
    paired.annotate(&mut rows, "POMDP-DC w/ DiscObs", &[&static_name, "POMDP-DC"]);
    paired.annotate(&mut rows, "MV-SVM POMDP-DC", &[&mv_static_name, "POMDP-DC"]);
    paired.annotate(&mut rows, "POMDP-DC-MO", &["POMDP-DC", "MV-SVM POMDP-DC", &static_name]);
    paired.annotate(&mut rows, MO_TUPLE, &["POMDP-DC", "POMDP-DC-MO"]);
    paired.annotate(&mut rows, MO_JOINT, &[MO_TUPLE, "POMDP-DC", "POMDP-DC-MO"]);
    // Every planned row against the most accurate rule with the same classifier on test: the
    // single-view SVM's static views and SVM Infor, or the multi-view SVM's static views where the
    // table has that row (else the single-view rules; the notes pair the multi-view rows with
    // POMDP-DC and the single-view rules as well).
    let single = [static_name.as_str(), "SVM Infor"];
    let multi: &[&str] = if paired.get(&mv_static_name).is_some() { &[mv_static_name.as_str()] } else { &single };
    for method in ["POMDP-DC", "POMDP-DC w/ DiscObs"] {
        paired.pair_with_best(&mut rows, method, &single);
    }
    for method in ["MV-SVM POMDP-DC", "POMDP-DC-MO", MO_TUPLE, MO_JOINT] {
        paired.pair_with_best(&mut rows, method, multi);
    }
    Ok(rows)
}

/// The naive-Bayes rows: the single-view average, the static best views, Infor and the POMDP \[2\].
fn naive_bayes_rows(cx: &RowCtx<'_>, which: Which) -> Result<Vec<Row>> {
    let (d, experiment, run) = (cx.d, cx.experiment, cx.run);
    let b = cx.budget as usize;
    let mut rows = Vec::new();
    cx.tag("naive Bayes");
    let nb = d.system(naive_bayes(), Fusion::Sum, Vec::new(), run, Stream::DcSystem(10))?;
    if which.single_average {
        rows.push(single_average_row(&nb, d, experiment, "NB single view avg", "naive Bayes")?);
    }
    rows.push(static_row(&nb, d, experiment, &format!("NB static best {b}"), "naive Bayes", b)?);
    rows.push(infor_row(&nb, d, experiment, b, run)?);
    cx.tag("POMDP [2] (solving)");
    let spec =
        Spec::new(singles(d.channels.len()), ObservationKind::HISTOGRAM, DcReward::Correct { reward: 10.0 }, cx.budget);
    let s = spec.scenario(d, &nb)?;
    let note = "naive Bayes (eq. 7), reward r_c = 10 for a correct decision";
    rows.push(planned(&s, d, None, run, experiment, &d.name, "POMDP", note.into())?.0);
    Ok(rows)
}

/// The single-view SVM rows: average, static best views, SVM Infor, POMDP-DC and with `disc_obs`
/// POMDP-DC w/ DiscObs. Returns the fitted single-view system.
fn svm_rows(
    cx: &RowCtx<'_>,
    which: Which,
    folds: &[DcData],
    static_name: &str,
    (rows, paired): (&mut Vec<Row>, &mut Paired),
) -> Result<Arc<DcSystem>> {
    let (d, experiment, run) = (cx.d, cx.experiment, cx.run);
    let (n, b) = (d.channels.len(), cx.budget as usize);
    cx.tag("single-view SVM");
    let svm_sys = d.system(svm(), Fusion::Sum, Vec::new(), run, Stream::DcSystem(11))?;
    let svm_folds = Validation::new(folds, |f| f.system(svm(), Fusion::Sum, Vec::new(), run, Stream::DcSystem(11)))?;
    if which.single_average {
        rows.push(single_average_row(&svm_sys, d, experiment, "SVM single view avg", "single-view SVM")?);
    }
    rows.push(static_row(&svm_sys, d, experiment, static_name, "single-view SVM", b)?);
    paired.record(static_name, static_correct(&svm_sys, d, &d.test, &best_channels(&svm_sys, d, b)?)?);
    let spec = Spec::new(singles(n), ObservationKind::HISTOGRAM, DcReward::PAPER, cx.budget);
    let s = spec.scenario(d, &svm_sys)?;
    let (row, outcomes) = greedy_row(&s, experiment, &d.name, "SVM Infor", "single-view SVM", run)?;
    paired.record("SVM Infor", outcomes);
    rows.push(row);
    cx.tag("POMDP-DC (solving)");
    let note = "single-view SVM, eq. (8), margin reward delta = 0.8, histograms";
    cx.planned_row(&spec, &svm_sys, &svm_folds, "POMDP-DC", note, (&mut *rows, &mut *paired))?;
    if which.disc_obs {
        cx.tag("POMDP-DC w/ DiscObs (solving)");
        let spec = Spec::new(singles(n), ObservationKind::DiscObs { temperature: 1.0 }, DcReward::PAPER, cx.budget);
        let note = "single-view SVM, O proportional to exp(SVM score)";
        cx.planned_row(&spec, &svm_sys, &svm_folds, "POMDP-DC w/ DiscObs", note, (&mut *rows, &mut *paired))?;
    }
    Ok(svm_sys)
}

/// The multi-view SVM rows: with `mv_static` the static best views and MV-SVM POMDP-DC; always
/// POMDP-DC-MO.
fn multi_view_rows(
    cx: &RowCtx<'_>,
    which: Which,
    folds: &[DcData],
    svm_sys: &DcSystem,
    mv_static_name: &str,
    (rows, paired): (&mut Vec<Row>, &mut Paired),
) -> Result<()> {
    let (d, experiment, run) = (cx.d, cx.experiment, cx.run);
    let (n, b) = (d.channels.len(), cx.budget as usize);
    cx.tag("multi-view SVM");
    let mv = d.system(svm(), Fusion::Pairs, Vec::new(), run, Stream::DcSystem(12))?;
    let mv_folds = Validation::new(folds, |f| f.system(svm(), Fusion::Pairs, Vec::new(), run, Stream::DcSystem(12)))?;
    if which.mv_static {
        let best = best_channels(svm_sys, d, b)?;
        let correct = static_correct(&mv, d, &d.test, &best)?;
        paired.record(mv_static_name, correct.clone());
        let note = format!(
            "multi-view SVM (pairs); views {} (best single-view SVM accuracy on training instances)",
            names(&mv, &best)
        );
        rows.push(Tally::fixed(correct, b, cx.budget).row(experiment, &d.name, mv_static_name, None, note));
        cx.tag("MV-SVM POMDP-DC (solving)");
        let spec = Spec::new(singles(n), ObservationKind::HISTOGRAM, DcReward::PAPER, cx.budget);
        let note = "multi-view SVM (pairs), single-view observe actions";
        cx.planned_row(&spec, &mv, &mv_folds, "MV-SVM POMDP-DC", note, (&mut *rows, &mut *paired))?;
    }
    cx.tag("POMDP-DC-MO (solving)");
    let mut groups = singles(n);
    groups.extend(subsets(n, 2));
    let spec = Spec::new(groups, ObservationKind::HISTOGRAM, DcReward::PAPER, cx.budget);
    let note = "multi-view SVM (pairs), single views and meta-observations of two views";
    cx.planned_row(&spec, &mv, &mv_folds, "POMDP-DC-MO", note, (&mut *rows, &mut *paired))?;
    if which.meta_symbols {
        meta_symbol_rows(cx, (&mv, &mv_folds), (rows, paired))?;
    }
    Ok(())
}

/// The row of POMDP-DC-MO with eq. (9) fusion and tuple meta-observations.
pub(crate) const MO_TUPLE: &str = "POMDP-DC-MO eq. (9), tuple symbols";
/// The row of POMDP-DC-MO with eq. (9) fusion and joint-classifier meta-observations.
pub(crate) const MO_JOINT: &str = "POMDP-DC-MO eq. (9), joint symbols";

/// POMDP-DC-MO with eq. (9) fusion (each action scored by its own classifier: a pair's joint SVM,
/// a single view's SVM) and its meta-observations observed two ways: as the tuple of the two views'
/// decision symbols, and as the decision symbol of the pair's joint SVM
/// ([`MetaSymbols::JointClassifier`]). The two rows share the classifiers (those of the multi-view
/// SVM rows, `mv` and its validation folds), the actions and the budget; only what a
/// meta-observation returns differs.
fn meta_symbol_rows(
    cx: &RowCtx<'_>,
    (mv, mv_folds): (&DcSystem, &Validation),
    (rows, paired): (&mut Vec<Row>, &mut Paired),
) -> Result<()> {
    let (d, run) = (cx.d, cx.run);
    let n = d.channels.len();
    cx.tag("eq. (9) pair SVMs with joint symbols");
    let derive = |f: &DcData, sys: &DcSystem| {
        let mut r = crate::common::stream(run.seed(), Stream::DcSystem(13));
        sys.with_joint_symbols(&f.data, &f.train_instances, Fusion::PerAction, &svm(), 2, &mut r)
    };
    let sys = Arc::new(derive(d, mv)?);
    let v = mv_folds.derive(derive)?;
    let mut groups = singles(n);
    groups.extend(subsets(n, 2));
    let setups = [
        (MetaSymbols::Tuple, MO_TUPLE, "the tuple of the two views' decision symbols (20 x 20 values)"),
        (MetaSymbols::JointClassifier, MO_JOINT, "the pair SVM's decision and margin bin (20 values)"),
    ];
    for (meta, method, what) in setups {
        cx.tag(&format!("{method} (solving)"));
        let spec = Spec::new(groups.clone(), ObservationKind::HISTOGRAM, DcReward::PAPER, cx.budget).with_meta(meta);
        let note = format!(
            "eq. (9): a pair read at once is scored by its joint SVM, a single view by its own SVM; single views and \
             meta-observations of two views, whose observation is {what}"
        );
        cx.planned_row(&spec, &sys, &v, method, &note, (&mut *rows, &mut *paired))?;
    }
    Ok(())
}

/// The greedy selection with the POMDP-DC's own classifier and observation model: Infor \[5\] on the
/// model's exact class posterior ([`DcBase::information_gain`]), reading until the budget is spent,
/// recognised by the fused scores.
pub(crate) fn greedy_row(
    s: &DcScenario,
    experiment: &str,
    scene: &str,
    method: &str,
    classifier: &str,
    run: &Run,
) -> Result<(Row, Vec<bool>)> {
    let outcomes = base_alone(s, &DcBase::information_gain(), run.seed())?;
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
pub fn table6_config() -> VehicleParams {
    VehicleParams {
        noise: TABLE6_NOISE,
        samples_per_cell: 120,
        class_azimuth_spread_deg: 360.0,
        ..VehicleParams::mstar_like()
    }
}

/// The noise of the Table 6 vehicles.
pub const TABLE6_NOISE: f64 = 3.5;

/// The Table 6 data: synthetic MSTAR-like vehicles, 20 PCA dimensions per view.
///
/// # Errors
/// From data generation and preparation.
pub fn table6_data(run: &Run) -> Result<DcData> {
    let raw =
        synthetic::vehicles(&table6_config().check()?, &mut crate::common::stream(run.seed(), Stream::DcVehicleData))?;
    DcData::prepare(&raw, "MSTAR-like, 3 views", 20, 0.5, true, run, Stream::DcPrepare(60))
}

/// Table 6: three actively selected views on MSTAR-like vehicles (rows as the paper's Table 6).
///
/// ```no_run
/// let rows = activerec::experiments::table6(&activerec::experiments::RunParams::quick().check()?, &|m| eprintln!("{m}"))?;
/// assert!(rows.iter().any(|r| r.method == "POMDP-DC-MO"));
/// # Ok::<(), activerec::Error>(())
/// ```
///
/// # Errors
/// From data generation, the classifiers, the solver.
pub fn table6(run: &Run, progress: &dyn Fn(&str)) -> Result<Vec<Row>> {
    let d = table6_data(run)?;
    dc_rows(
        &d,
        "table6",
        3,
        Which { single_average: true, disc_obs: false, mv_static: true, meta_symbols: false },
        run,
        progress,
    )
}

/// The synthetic many-view data of Table 7: 15 classes, 13 views whose informativeness falls off
/// sharply away from the best one (the paper's 13 face poses), the classes' best views spread over
/// 45 degrees (a side pose shows one face's features best, another's a little further round), 80
/// samples per (class, view) cell and noise 3.
pub fn many_views_config() -> VehicleParams {
    VehicleParams {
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
        ..VehicleParams::mstar_like()
    }
}

pub(crate) const TABLE7: Which = Which { single_average: false, disc_obs: true, mv_static: false, meta_symbols: false };

/// Table 7 on mfeat, whose six feature sets describe one digit (the only data here whose channels
/// share information), also has the rows of [`meta_symbol_rows`].
pub(crate) const TABLE7_MFEAT: Which = Which { meta_symbols: true, ..TABLE7 };

/// Table 7: three views of differing quality, on the real UCI mfeat digits (six feature sets as six
/// views) and on synthetic 13-view data (rows as the paper's Table 7).
///
/// ```no_run
/// let rows = activerec::experiments::table7(&activerec::experiments::RunParams::quick().check()?, &|m| eprintln!("{m}"))?;
/// assert!(rows.iter().any(|r| r.method == "POMDP-DC w/ DiscObs"));
/// # Ok::<(), activerec::Error>(())
/// ```
///
/// # Errors
/// From loading and generating data, the classifiers, the solver.
pub fn table7(run: &Run, progress: &dyn Fn(&str)) -> Result<Vec<Row>> {
    let raw = datasets::mfeat::load_all()?;
    let d = DcData::prepare(&raw, "mfeat, 6 feature sets, 3 views", 20, 0.5, false, run, Stream::DcPrepare(70))?;
    let mut rows = dc_rows(&d, "table7", 3, TABLE7_MFEAT, run, progress)?;
    let raw = synthetic::vehicles(
        &many_views_config().check()?,
        &mut crate::common::stream(run.seed(), Stream::DcManyViewsData),
    )?;
    let d = DcData::prepare(&raw, "synthetic 13 views, 3 views", 20, 0.5, true, run, Stream::DcPrepare(71))?;
    rows.extend(dc_rows(&d, "table7", 3, TABLE7, run, progress)?);
    Ok(rows)
}
