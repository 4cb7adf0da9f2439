//! How the base policy of a POMDP-DC solve is chosen (see [`choose_base`]), the solve from it,
//! and the check of the solved graph against its base.

use super::*;
use crate::common::*;
use crate::dc::{self, DcBase, DcModel, DcOutcome, DcReward, DcScenario, DcSystem, MetaSymbols, ObservationKind};
use crate::experiments::Run;
use crate::report::Row;
use crate::{Error, Result};
use std::sync::{Arc, Mutex};

/// How a POMDP-DC scenario is built from a data set and a classifier system.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Spec {
    pub(crate) groups: Vec<Vec<usize>>,
    pub(crate) kind: ObservationKind,
    pub(crate) reward: DcReward,
    pub(crate) budget: u64,
    pub(crate) meta: MetaSymbols,
}

impl Spec {
    /// A spec whose meta-observations are observed as tuples of their channels' symbols.
    pub(crate) fn new(groups: Vec<Vec<usize>>, kind: ObservationKind, reward: DcReward, budget: u64) -> Self {
        Spec { groups, kind, reward, budget, meta: MetaSymbols::Tuple }
    }

    /// The spec with meta-observations observed as `meta` says ([`DcModel::with_meta_symbols`]).
    pub(crate) fn with_meta(self, meta: MetaSymbols) -> Self {
        Spec { meta, ..self }
    }

    /// Every POMDP-DC experiment recognises from `budget` actively selected channels: the policy
    /// chooses which, not how many ([`DcModel::with_min_readings`]).
    pub(crate) fn scenario(&self, d: &DcData, sys: &Arc<DcSystem>) -> Result<DcScenario> {
        let (groups, budget) = (self.groups.clone(), self.budget);
        let model =
            DcModel::new(Arc::clone(sys), &d.data, &d.train, &d.train_instances, groups, self.kind, self.reward)?
                .with_min_readings(budget as usize)?
                .with_meta_symbols(self.meta)?;
        DcScenario::new(model, Arc::clone(&d.data), d.test.clone(), budget)
    }
}

/// The validation folds of a data set with a classifier system fitted on each fold's training part
/// (the same settings as the system of the rows being chosen for).
pub(crate) struct Validation {
    pub(crate) folds: Vec<(DcData, Arc<DcSystem>)>,
    /// The folds' scenarios of each spec asked for: the base choice and the guard of a row share them.
    scenarios: Mutex<Vec<(Spec, Arc<Vec<DcScenario>>)>>,
}

/// Validation folds of the POMDP-DC base choice.
pub const VALIDATION_FOLDS: usize = 4;

impl Validation {
    /// The folds with their systems, fitted in parallel: `fit` seeds each fold's system from its own
    /// stream, so the systems do not depend on the number of threads.
    pub(crate) fn new(folds: &[DcData], fit: impl Fn(&DcData) -> Result<Arc<DcSystem>> + Sync) -> Result<Self> {
        use rayon::prelude::*;
        let folds = folds.par_iter().map(|f| Ok((f.clone(), fit(f)?))).collect::<Result<_>>()?;
        Ok(Validation { folds, scenarios: Mutex::new(Vec::new()) })
    }

    /// The same folds with systems derived from theirs by `derive` (fold by fold, in parallel).
    pub(crate) fn derive(&self, derive: impl Fn(&DcData, &DcSystem) -> Result<DcSystem> + Sync) -> Result<Self> {
        use rayon::prelude::*;
        let folds =
            self.folds.par_iter().map(|(f, sys)| Ok((f.clone(), Arc::new(derive(f, sys)?)))).collect::<Result<_>>()?;
        Ok(Validation { folds, scenarios: Mutex::new(Vec::new()) })
    }

    /// The scenario of `spec` on every fold (`[f]` for fold `f`), built on first use.
    pub(crate) fn scenarios(&self, spec: &Spec) -> Result<Arc<Vec<DcScenario>>> {
        let mut cache = self.scenarios.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        if let Some((_, s)) = cache.iter().find(|(k, _)| k == spec) {
            return Ok(Arc::clone(s));
        }
        let built: Vec<DcScenario> =
            self.folds.iter().map(|(fd, fsys)| spec.scenario(fd, fsys)).collect::<Result<_>>()?;
        let built = Arc::new(built);
        cache.push((spec.clone(), Arc::clone(&built)));
        Ok(built)
    }
}

/// A procedure building a base policy for a scenario from its training data.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Candidate {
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
    pub(crate) fn label(self) -> &'static str {
        match self {
            Candidate::Static => "static (single views ranked)",
            Candidate::StaticAll => "static (all actions ranked)",
            Candidate::Lookahead => "greedy lookahead",
            Candidate::InfoGain => "greedy information gain",
        }
    }

    /// The base for scenario `s` on data `d` (training instances only); `None` when the candidate
    /// does not apply (a ranking of all actions without meta-observations).
    pub(crate) fn build(self, s: &DcScenario, d: &DcData) -> Result<Option<DcBase>> {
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
pub(crate) const CANDIDATES: [Candidate; 4] =
    [Candidate::Static, Candidate::StaticAll, Candidate::Lookahead, Candidate::InfoGain];

/// The accuracy of running `base` alone on the test instances of `s`.
pub(crate) fn base_alone(s: &DcScenario, base: &DcBase, seed: u64) -> Result<Vec<DcOutcome>> {
    dc::evaluate(s, &dc::BaseRunner::new(base.clone()), seed)
}

/// The base policy of a POMDP-DC solve and a note naming it, chosen on validation folds of the
/// training part only.
///
/// Every [`Candidate`] procedure is run on each fold: the fold's classifiers, histograms and
/// rankings come from the fold's training part, and the base runs alone on instances of the fold's
/// held-out part. The procedure of best mean validation accuracy (earlier candidates on ties: the
/// static selection first) is then applied to the whole training part.
pub(crate) fn choose_base(
    s: &DcScenario,
    d: &DcData,
    v: &Validation,
    spec: &Spec,
    seed: u64,
) -> Result<(DcBase, Candidate, String)> {
    let fold_scenarios = v.scenarios(spec)?;
    let mut scores: Vec<(Candidate, f64)> = Vec::new();
    for c in CANDIDATES {
        let mut total = 0.0;
        let mut applies = true;
        for ((fd, _), fs) in v.folds.iter().zip(fold_scenarios.iter()) {
            match c.build(fs, fd)? {
                Some(base) => {
                    total += accuracy(&base_alone(fs, &base, seed)?.iter().map(|o| o.correct).collect::<Vec<_>>())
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
    let (chosen, _) = best.ok_or_else(|| Error::input("base", "no base candidate applies"))?;
    let base = chosen.build(s, d)?.ok_or_else(|| Error::input("base", "the chosen candidate does not apply"))?;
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
pub(crate) fn planned(
    s: &DcScenario,
    d: &DcData,
    base_from: Option<(&Validation, &Spec)>,
    run: &Run,
    experiment: &str,
    scene: &str,
    method: &str,
    note: String,
) -> Result<(Row, Vec<DcOutcome>)> {
    let settings = dc_solve_settings(run);
    let (outcomes, secs, lower_bound, iterations, nodes, base_note) = if let Some((v, spec)) = base_from {
        let (base, chosen, base_note) = choose_base(s, d, v, spec, run.seed())?;
        let (controller, solution, secs) = dc::solve_from_base(&s.model, &settings, base.clone())?;
        let g = guard(v, spec, chosen, &settings, run.seed())?;
        let measured = format!(
            "the solved graph scored {:.1}% against its base's {:.1}% on the first {GUARD_FOLDS} validation folds \
             (paired {:+.1} ± {:.1} points)",
            100.0 * g.solved,
            100.0 * g.alone,
            100.0 * g.difference,
            100.0 * g.ci95
        );
        let (outcomes, guard_note) = if g.graph_wins() {
            (dc::evaluate(s, &controller, run.seed())?, format!("{measured}: the graph runs"))
        } else {
            (base_alone(s, &base, run.seed())?, format!("{measured}: not confirmed, so the base alone runs"))
        };
        let note = format!("{base_note}; {guard_note}");
        (outcomes, secs, solution.lower_bound, solution.iterations, solution.graph.len(), note)
    } else {
        let (solution, secs) = dc::solve(&s.model, &settings)?;
        let outcomes = dc::evaluate(s, &solution.controller(), run.seed())?;
        let n = solution.graph.len();
        (outcomes, secs, solution.lower_bound, solution.iterations, n, "blind initial graph".to_string())
    };
    // The valid bound: no classify action earns more than the reward's maximum. The solver's own
    // U(b0) comes from the search heuristic `dc::DcSearchBound`, which is not admissible.
    let upper = s.dc().reward().max();
    let mut row = Tally::of(&outcomes).row(
        experiment,
        scene,
        method,
        Some(secs),
        format!(
            "{note}; {base_note}; L(b0) = {lower_bound:.3} after {iterations} trials, {nodes} graph nodes; U(b0) = \
             {upper:.3}, the most a classify action earns (the search heuristic is not a certified bound)"
        ),
    );
    (row.lower_bound, row.upper_bound) = (Some(lower_bound), Some(upper));
    Ok((row, outcomes))
}

/// Validation folds on which a solved POMDP-DC graph is checked against its base (see the module
/// documentation).
pub const GUARD_FOLDS: usize = 2;

/// MCVI's guarantee (the solved graph is at least its base) holds in the planning model; a model that
/// misjudges the readings can make the solver "improve" the base into a worse policy on real
/// instances. So the procedure is repeated on the first [`GUARD_FOLDS`] validation folds: the
/// candidate's base is built and solved from on a fold's training part, and the graph and the base
/// alone are run on the fold's held-out instances. Returns their mean accuracies and their paired
/// difference; the experiments keep the graph only where that difference is confirmed above 0.
pub(crate) fn guard(
    v: &Validation,
    spec: &Spec,
    chosen: Candidate,
    settings: &crate::common::SolveParams,
    seed: u64,
) -> Result<Guard> {
    let folds = &v.folds[..GUARD_FOLDS.min(v.folds.len())];
    let fold_scenarios = v.scenarios(spec)?;
    let (mut solved, mut alone) = (0.0, 0.0);
    let (mut graph_correct, mut base_correct) = (Vec::new(), Vec::new());
    for ((fd, _), fs) in folds.iter().zip(fold_scenarios.iter()) {
        let base = chosen.build(fs, fd)?.ok_or_else(|| Error::input("base", "the chosen candidate does not apply"))?;
        let (controller, _, _) = dc::solve_from_base(&fs.model, settings, base.clone())?;
        let g: Vec<bool> = dc::evaluate(fs, &controller, seed)?.iter().map(|o| o.correct).collect();
        let b: Vec<bool> = base_alone(fs, &base, seed)?.iter().map(|o| o.correct).collect();
        solved += accuracy(&g);
        alone += accuracy(&b);
        graph_correct.extend(g);
        base_correct.extend(b);
    }
    let n = folds.len().max(1) as f64;
    let (difference, ci95, _, _) = paired_difference(&graph_correct, &base_correct);
    Ok(Guard { solved: solved / n, alone: alone / n, difference, ci95 })
}

/// What [`guard`] measured on the first [`GUARD_FOLDS`] validation folds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Guard {
    /// The solved graph's mean accuracy over the folds.
    pub solved: f64,
    /// The base alone's.
    pub alone: f64,
    /// The paired difference of the two on the folds' instances (graph minus base) ...
    pub difference: f64,
    /// ... and its 95% half-width.
    pub ci95: f64,
}

impl Guard {
    /// Whether the graph's gain over its base is confirmed on the folds: the paired interval lies
    /// above 0 (as the POMDP-RC check in the planning model). A tie keeps the base.
    pub fn graph_wins(&self) -> bool {
        self.difference - self.ci95 > 0.0
    }
}
