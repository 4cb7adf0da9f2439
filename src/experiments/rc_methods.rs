//! The methods every POMDP-RC table runs: the greedy rules (tuned on validation folds), POMDP
//! \[2\] and POMDP-RC from the greedy rule most accurate on those folds.

use super::*;
use crate::Result;
use crate::common::{Stream, stream};
use crate::rc::Consumption;
use crate::rc::WorldInstance;
use crate::rc::{self, Budget, RecognitionSetup, Scenario};
use crate::rc::{Heuristic, HeuristicPolicy, MapLabel, RcBase, mean_move_distance};
use crate::report::{Paired, Row};
use dubins::Scene;
use resource_constraints::{Mode, Resource};
use std::sync::Arc;

pub(crate) fn distance_and_count(scene: &Scene, observations: u64) -> Result<Vec<Budget>> {
    Ok(vec![
        Budget {
            resource: Resource::continuous("distance", "m", scene.distance_budget())?,
            consumption: Consumption::Distance(Arc::new(scene.distance_matrix()?)),
        },
        Budget {
            resource: Resource::integer("observations", "count", observations)?,
            consumption: Consumption::Observations,
        },
    ])
}

/// The alpha of POMDP \[2\] for a scenario's budgets.
pub(crate) fn cost_weights(s: &Scenario) -> Vec<f64> {
    s.budgets.iter().map(|b| s.rewards.correct / (4.0 * b.resource.budget())).collect()
}

/// The mean return of a policy's test episodes in the objective of eq. (4) with the weights of
/// [`cost_weights`]: r_c for a right label less alpha_i times the amount of budget i it consumed.
/// It compares POMDP \[2\] with the greedy rules in the objective POMDP \[2\] maximises.
pub(crate) fn penalized_return(s: &Scenario, out: &rc::Outcomes) -> f64 {
    let alpha = cost_weights(s);
    let per = |o: &rc::Outcome| {
        let spent: f64 =
            s.budgets.iter().zip(&alpha).zip(&o.remaining).map(|((b, a), left)| a * (b.resource.budget() - left)).sum();
        if o.correct { s.rewards.correct - spent } else { -spent }
    };
    out.outcomes.iter().map(per).sum::<f64>() / out.outcomes.len().max(1) as f64
}

/// The mean accuracy of a greedy rule over validation scenarios (cross-fitted: each fold's model
/// never saw its instances); over the scenario's own training instances when there are none.
pub(crate) fn validation_accuracy(s: &Scenario, folds: &[Scenario], rule: Heuristic, d: f64, seed: u64) -> Result<f64> {
    let policy = HeuristicPolicy::new(rule, d);
    if folds.is_empty() {
        return Ok(rc::evaluate_tuning(s, &policy, seed)?.accuracy());
    }
    let mut sum = 0.0;
    for f in folds {
        sum += rc::evaluate(f, &policy, seed)?.accuracy();
    }
    Ok(sum / folds.len() as f64)
}

/// Validation scenarios: `make` builds the scenario of one fold from its setup and instances.
pub(crate) fn fold_scenarios(
    setup: &RecognitionSetup,
    run: &Run,
    make: &dyn Fn(&RecognitionSetup, Vec<WorldInstance>) -> Result<Scenario>,
) -> Result<Vec<Scenario>> {
    let folds = setup.validation_folds(
        setup.fold_count(rc::VALIDATION_FOLDS),
        run.tuning_instances(),
        &mut stream(run.seed(), Stream::ValidationFolds),
    )?;
    folds.into_iter().map(|(fs, inst)| make(&fs, inst)).collect()
}

/// Run the greedy baselines, POMDP \[2\] and POMDP-RC on a scenario; rules are tuned and the base
/// rule chosen on the validation scenarios `folds`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn run_methods(
    s: &Scenario,
    folds: &[Scenario],
    run: &Run,
    experiment: &str,
    scene: &str,
    rules: &[(&str, Heuristic)],
    masking: bool,
    progress: &dyn Fn(&str),
) -> Result<Vec<Row>> {
    let m = Methods { s, run, experiment, scene, progress };
    let d = mean_move_distance(&s.model);
    let greedy = m.greedy_rows(folds, rules, d)?;
    let paired = |out: &rc::Outcomes| {
        greedy
            .best
            .as_ref()
            .map(|(_, b, name)| Paired::of(&out.outcomes.iter().map(|o| o.correct).collect::<Vec<_>>(), b, name))
    };
    let mut rows = greedy.rows;
    rows.push(m.pomdp2_row(&greedy.returns, &paired)?);
    rows.extend(m.pomdp_rc_rows(greedy.base, masking, &paired)?);
    Ok(rows)
}

/// The scenario [`run_methods`] runs on, and how its rows are named.
struct Methods<'a> {
    s: &'a Scenario,
    run: &'a Run,
    experiment: &'a str,
    scene: &'a str,
    progress: &'a dyn Fn(&str),
}

/// The greedy rules' rows, and what the planned methods take from them.
struct GreedyRows<'r> {
    rows: Vec<Row>,
    /// The base rule of POMDP-RC's solver: the greedy rule most accurate on validation folds.
    base: (RcBase, &'r str),
    /// The greedy rule most accurate on the test instances, to pair the planned policies against:
    /// its accuracy, which instances it recognised, its name.
    best: Option<(f64, Vec<bool>, &'r str)>,
    /// Each rule's mean return in POMDP \[2\]'s objective, for that row's note.
    returns: Vec<String>,
}

/// How a planned policy's outcomes compare with the best greedy rule's, if any.
type PairedWithBest<'a> = &'a dyn Fn(&rc::Outcomes) -> Option<Paired>;

impl Methods<'_> {
    /// A row per greedy rule (Infor+Nearest's weight tuned on `folds`).
    fn greedy_rows<'r>(&self, folds: &[Scenario], rules: &'r [(&'r str, Heuristic)], d: f64) -> Result<GreedyRows<'r>> {
        let Methods { s, run, experiment, scene, progress } = *self;
        let mut rows = Vec::new();
        let mut base: Option<(f64, RcBase, &str)> = None;
        let mut best: Option<(f64, Vec<bool>, &str)> = None;
        let mut returns = Vec::new();
        for (name, rule) in rules {
            progress(&format!("{experiment} {scene}: {name}"));
            let rule = match rule {
                Heuristic::InforNearest { .. } => tune_infor_nearest(s, folds, d, run.seed())?,
                r => *r,
            };
            let policy = HeuristicPolicy::new(rule, d);
            let out = rc::evaluate(s, &policy, run.seed())?;
            returns.push(format!("{name} {:.2}", penalized_return(s, &out)));
            let mut row = out.row(s, experiment, scene, name, None);
            if let Heuristic::InforNearest { weight } = rule {
                row.note = Some(format!("weight w = {weight}, chosen on validation folds of the training part"));
            }
            rows.push(row);
            if rule != Heuristic::Random && best.as_ref().is_none_or(|(acc, _, _)| out.accuracy() > *acc) {
                best = Some((out.accuracy(), out.outcomes.iter().map(|o| o.correct).collect(), name));
            }
            if rule != Heuristic::Random {
                let tuning = validation_accuracy(s, folds, rule, d, run.seed())?;
                if base.as_ref().is_none_or(|(best, _, _)| tuning > *best) {
                    base = Some((tuning, RcBase::new(rule, d), name));
                }
            }
        }
        let (_, base, base_name) = base.unwrap_or((0.0, RcBase::new(Heuristic::Infor, d), "Infor"));
        Ok(GreedyRows { rows, base: (base, base_name), best, returns })
    }

    /// POMDP \[2\]'s row: the cost-penalised model solved, with its bounds and every method's mean
    /// return in its objective (`returns`, the greedy rules').
    fn pomdp2_row(&self, returns: &[String], paired: PairedWithBest<'_>) -> Result<Row> {
        let Methods { s, run, experiment, scene, progress } = *self;
        progress(&format!("{experiment} {scene}: POMDP [2] (solving)"));
        let penalized = s.penalized(cost_weights(s))?;
        let (guarded, secs, (lower, upper)) = rc::solve_penalized(penalized, &run.solve())?;
        let out = rc::evaluate(s, &guarded, run.seed())?;
        let mut row = out.row(s, experiment, scene, "POMDP", Some(secs));
        row.vs_best_greedy = paired(&out);
        // Bounds in the penalised model (reward less the weighted costs), not in POMDP-RC's.
        (row.lower_bound, row.upper_bound) = (Some(lower), Some(upper));
        row.note = Some(format!(
            "bounds L(b0), U(b0) of the cost-penalised model of eq. (4); mean return in that objective on the test \
             instances: POMDP [2] {:.2}, {}",
            penalized_return(s, &out),
            returns.join(", ")
        ));
        Ok(row)
    }

    /// POMDP-RC's rows from the base rule `base`: the policy, the same policy labelling by the exact
    /// posterior, and with `masking` the policy of the masking model.
    fn pomdp_rc_rows(&self, base: (RcBase, &str), masking: bool, paired: PairedWithBest<'_>) -> Result<Vec<Row>> {
        let Methods { s, run, experiment, scene, progress } = *self;
        let (base, base_name) = base;
        let base_note = format!(
            "MCVI from the base rule {base_name} (the greedy rule most accurate on validation folds of the training part)"
        );
        let mut rows = Vec::new();
        progress(&format!("{experiment} {scene}: POMDP-RC (solving, base {base_name})"));
        let solved = rc::solve_rc_bounded(s, &run.solve(), base.clone())?;
        let (secs, (lower, upper)) = (solved.seconds, solved.bounds());
        let out = rc::evaluate(s, &solved.controller, run.seed())?;
        let mut row = out.row(s, experiment, scene, "POMDP-RC", Some(secs));
        row.vs_best_greedy = paired(&out);
        row.note = Some(format!("{base_note}; {}; {}", solved.check_note(), solved.room_note()));
        (row.lower_bound, row.upper_bound) = (Some(lower), Some(upper));
        rows.push(row);
        let out = rc::evaluate(s, &MapLabel::new(solved.controller), run.seed())?;
        let mut row = out.row(s, experiment, scene, "POMDP-RC MAP label", Some(secs));
        row.note = Some("the same policy; classify actions name the exact posterior's most likely class".into());
        rows.push(row);
        if masking {
            progress(&format!("{experiment} {scene}: POMDP-RC masking (solving)"));
            let masked = s.model.clone().with_mode(Mode::Masking);
            let solved = rc::solve_model(&masked, &run.solve(), base)?;
            let out = rc::evaluate(s, &solved.controller, run.seed())?;
            let mut row = out.row(s, experiment, scene, "POMDP-RC masking", Some(solved.seconds));
            row.vs_best_greedy = paired(&out);
            row.note = Some(format!("{base_note}; {}; {}", solved.check_note(), solved.room_note()));
            rows.push(row);
        }
        Ok(rows)
    }
}

/// Choose Infor+Nearest's weight on the validation folds.
pub(crate) fn tune_infor_nearest(s: &Scenario, folds: &[Scenario], d: f64, seed: u64) -> Result<Heuristic> {
    let mut best = (f64::NEG_INFINITY, 0.0);
    for w in [0.03, 0.1, 0.3, 1.0] {
        let acc = validation_accuracy(s, folds, Heuristic::InforNearest { weight: w }, d, seed)?;
        if acc > best.0 {
            best = (acc, w);
        }
    }
    Ok(Heuristic::InforNearest { weight: best.1 })
}
