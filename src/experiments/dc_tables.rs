//! Tables 6 and 7 (Sec. 4.3).

use super::*;
use crate::Result;
use crate::dc::{DcBase, DcOutcome, DcReward, DcScenario, Fusion, ObservationKind};
use crate::experiments::Options;
use crate::report::Row;
use datasets::synthetic::{self, VehicleConfig};

/// Which optional rows a table has.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Which {
    pub(crate) single_average: bool,
    pub(crate) disc_obs: bool,
    pub(crate) mv_static: bool,
}

/// The naive-Bayes, single-view SVM and multi-view SVM rows of one data set with a budget of
/// `budget` views (the shared body of Tables 6 and 7).
// Long: the table's rows in the paper's order, each a short call; they share the fitted systems,
// the validation folds and the paired record that annotates them at the end.
pub(crate) fn dc_rows(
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
pub(crate) fn greedy_row(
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
/// let rows = activerec::experiments::table6(&activerec::experiments::Options::quick(), &|m| eprintln!("{m}"))?;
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

pub(crate) const TABLE7: Which = Which { single_average: false, disc_obs: true, mv_static: false };

/// Table 7: three views of differing quality, on the real UCI mfeat digits (six feature sets as six
/// views) and on synthetic 13-view data (rows as the paper's Table 7).
///
/// ```no_run
/// let rows = activerec::experiments::table7(&activerec::experiments::Options::quick(), &|m| eprintln!("{m}"))?;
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
