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
        .ok_or_else(|| Error::input("base", "the static selection needs single-view actions"))?;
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
    /// Per policy, the range `(lowest, highest)` of test accuracy over every way its actions can
    /// read all six features (each feature once): every policy reads all six (budget and minimum
    /// readings 6), so its final accuracy lies in this range, whatever it plans.
    pub all_six: Vec<(String, (f64, f64))>,
    /// The final rows (accuracy after the policy classified).
    pub rows: Vec<Row>,
}

/// Every way to read all of `0..n` once with the observe actions `groups` (sorted channel
/// indices): lists of action indices, each partition once (blocks in order of their first channel).
pub(crate) fn partitions(n: usize, groups: &[Vec<usize>]) -> Vec<Vec<usize>> {
    fn rec(covered: &mut Vec<bool>, groups: &[Vec<usize>], cur: &mut Vec<usize>, out: &mut Vec<Vec<usize>>) {
        let Some(first) = covered.iter().position(|&c| !c) else {
            out.push(cur.clone());
            return;
        };
        for (a, g) in groups.iter().enumerate() {
            if g[0] == first && g.iter().all(|&k| !covered[k]) {
                g.iter().for_each(|&k| covered[k] = true);
                cur.push(a);
                rec(covered, groups, cur, out);
                cur.pop();
                g.iter().for_each(|&k| covered[k] = false);
            }
        }
    }
    let mut out = Vec::new();
    rec(&mut vec![false; n], groups, &mut Vec::new(), &mut out);
    out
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
    let mut all_six = Vec::new();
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
        let mut range = (f64::INFINITY, f64::NEG_INFINITY);
        for taken in partitions(6, s.dc().groups()) {
            let a = accuracy(&taken_correct(&sys, &d, &d.test, s.dc().groups(), &taken)?);
            range = (range.0.min(a), range.1.max(a));
        }
        all_six.push((name.to_string(), range));
        rows.push(row);
    }
    // Why the curves meet at six features: each policy's final accuracy is that of one way of reading
    // all six, and those ranges are what they are.
    let ranges: Vec<String> =
        all_six.iter().map(|(n, (lo, hi))| format!("{n} {:.1}-{:.1}%", 100.0 * lo, 100.0 * hi)).collect();
    let why = format!(
        "every policy reads all six features (budget and minimum readings 6), so its final accuracy is that of one \
         way its actions read all six; over every such way the test accuracy spans {}",
        ranges.join(", ")
    );
    for row in &mut rows {
        let note = row.note.get_or_insert_with(String::new);
        note.push_str(&format!("; {why}"));
    }
    Ok(FeatureCurves { curves, all_six, rows })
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
    let json =
        serde_json::json!({ "learning": learning, "features": features.curves, "features_all_six": features.all_six });
    let files = vec![
        ("fig6.svg".to_string(), learning.fig6_svg()?),
        ("fig7.svg".to_string(), learning.fig7_svg()?),
        ("fig8.svg".to_string(), features.svg()?),
        ("figures_dc.json".to_string(), serde_json::to_string_pretty(&json)?),
    ];
    Ok(Outputs { rows: features.rows, files })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn partitions_read_every_channel_once() {
        // Three channels with single actions and the pair {0, 1}: {0}{1}{2} and {01}{2}.
        let groups = vec![vec![0], vec![1], vec![2], vec![0, 1]];
        assert_eq!(partitions(3, &groups), vec![vec![0, 1, 2], vec![3, 2]]);
        // Six channels in triples only: 10 ways. With singles, pairs and triples: the 203 partitions
        // of six (Bell(6)) less the 37 with a block of four or more (1 of six, 6 of five, 15 * 2 of
        // four).
        assert_eq!(partitions(6, &subsets(6, 3)).len(), 10);
        let mut all = singles(6);
        all.extend(subsets(6, 2));
        all.extend(subsets(6, 3));
        assert_eq!(partitions(6, &all).len(), 166);
        assert!(partitions(2, &[vec![0]]).is_empty());
    }
}
