//! Figs. 6-8: the POMDP-DC learning curves and accuracy against features read.

use super::*;
use crate::common::*;
use crate::dc::{self, Channel, DcOutcome, DcReward, DcSystem, Fusion, ObservationKind, SymbolSpec, SystemParams};
use crate::experiments::Run;
use crate::report::Row;
use crate::report::*;
use crate::{Error, Result};
use serde::Serialize;
use std::sync::Arc;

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

pub(crate) fn checkpoints(max: usize) -> Vec<usize> {
    let mut v = Vec::new();
    let mut k = 1;
    while k < max {
        v.push(k);
        k *= 4;
    }
    v.push(max.max(1));
    v
}

pub(crate) fn learning_curve(d: &DcData, sys: &Arc<DcSystem>, delta: f64, run: &Run) -> Result<Vec<LearningPoint>> {
    let spec = Spec::new(singles(d.channels.len()), ObservationKind::HISTOGRAM, DcReward::Margin { delta }, 3);
    let s = spec.scenario(d, sys)?;
    let paper = DcReward::PAPER;
    let base = dc_solve_settings(run);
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
    let planning = mcvi_solver::WithBase::new(s.model.clone(), static_base.clone(), crate::common::BASE_ROLLOUT_STEPS);
    let mut r = pomdp_core::rng::stream(0xba5e, 0);
    let value = (0..BASE_VALUE_EPISODES)
        .map(|_| {
            let start = pomdp_core::Generative::initial_state(&planning, &mut r);
            planning.base_return(&start.inner, &start.belief, &mut r)
        })
        .sum::<f64>()
        / BASE_VALUE_EPISODES as f64;
    let mut out = vec![point(0, 0.0, value, &base_alone(&s, &static_base, run.seed())?)?];
    for k in checkpoints(base.iterations) {
        let settings = crate::common::SolveParams { iterations: k, ..base };
        let (controller, solution, secs) = dc::solve_from_base(&s.model, &settings, static_base.clone())?;
        let outcomes = dc::evaluate(&s, &controller, run.seed())?;
        out.push(point(solution.iterations, secs, solution.lower_bound, &outcomes)?);
    }
    Ok(out)
}

/// Episodes of the Monte Carlo estimate of a base policy's value in the planning model.
pub(crate) const BASE_VALUE_EPISODES: usize = 4000;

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
pub fn learning_curves(run: &Run, progress: &dyn Fn(&str)) -> Result<LearningCurves> {
    let d = table6_data(run)?;
    let sys = d.system(svm(), Fusion::Sum, Vec::new(), run, Stream::DcSystem(11))?;
    let mut fig7 = Vec::new();
    let mut fig6 = Vec::new();
    for delta in [0.1, 0.2, 0.4, 0.8, 1.6, 3.2] {
        progress(&format!("fig6/7: delta = {delta}"));
        let curve = learning_curve(&d, &sys, delta, run)?;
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
pub fn feature_curves(run: &Run, progress: &dyn Fn(&str)) -> Result<FeatureCurves> {
    let d = table6_data(run)?;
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
    let folds = d.validation_folds(VALIDATION_FOLDS, run, Stream::DcFolds(95))?;
    for (i, (name, fusion, joint_groups, groups)) in setups.into_iter().enumerate() {
        progress(&format!("fig8: {name} (solving)"));
        let settings = SystemParams { scorer: svm(), symbols: scalar, fusion, joint_groups, joint_symbol_bins: None };
        let sys = d.system_with(&settings, channels.clone(), run, Stream::DcSystem(80 + i as u8))?;
        let v = Validation::new(&folds, |f| {
            f.system_with(&settings, channels.clone(), run, Stream::DcSystem(80 + i as u8))
        })?;
        let spec = Spec::new(groups, ObservationKind::HISTOGRAM, DcReward::PAPER, 6);
        let s = spec.scenario(&d, &sys)?;
        let (row, outcomes) = planned(
            &s,
            &d,
            Some((&v, &spec)),
            run,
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

/// Run Figs. 6-8: the Fig. 8 rows, and `fig6.svg`, `fig7.svg`, `fig8.svg` and `figures_dc.json` as
/// files for the caller to write (with the rest of a run's output, all or nothing).
///
/// # Errors
/// From the experiments and the charts.
pub fn figures(run: &Run, progress: &dyn Fn(&str)) -> Result<Outputs> {
    let learning = learning_curves(run, progress)?;
    let features = feature_curves(run, progress)?;
    let json = serde_json::json!({ "learning": learning, "features": features.curves });
    let files = vec![
        ("fig6.svg".to_string(), learning.fig6_svg()?),
        ("fig7.svg".to_string(), learning.fig7_svg()?),
        ("fig8.svg".to_string(), features.svg()?),
        ("figures_dc.json".to_string(), serde_json::to_string_pretty(&json)?),
    ];
    Ok(Outputs { rows: features.rows, files })
}
