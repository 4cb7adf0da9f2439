//! Solving POMDP-RC (from a greedy base rule, with the admissible readings bound) and the
//! cost-penalised POMDP [2] with MCVI.

use super::*;
use crate::Result;
use crate::common::*;
use crate::rc::Obs;
pub use crate::rc::PenalizedModel;
use crate::rc::{Guarded, RcBase, RcModel};
use mcvi_solver::{BaseController, BeliefBound, GraphController, MixedBackend, SolverParams, WithBase};
use pomdp_core::Generative;
use rand::Rng;
use std::sync::Arc;
use std::time::Instant;

/// POMDP-RC as the solver plans it: the budgeted model plus the hand-over to a greedy base rule
/// ([`mcvi_solver::base`]).
pub type RcPlanning = WithBase<RcModel, RcBase>;
/// A solved POMDP-RC policy: the MCVI graph, handing over to the base rule where it says so.
pub type RcController = BaseController<RcModel, RcBase>;

/// The most steps a hand-over to the base rule runs in planning before the rule classifies by the
/// posterior (budgets end every run long before).
pub const BASE_ROLLOUT_STEPS: usize = 40;

/// Solve the budgeted model POMDP-RC with MCVI, starting from the greedy rule `base` (exact beliefs
/// over the class; the search guided by the admissible [`recognition_bound`]). Returns the controller and the solve
/// time in seconds.
///
/// # Errors
/// From the solver.
pub fn solve_rc(scenario: &Scenario, s: &SolveSettings, base: RcBase) -> Result<(RcController, f64)> {
    solve_model(&scenario.model, s, base)
}

/// [`solve_rc`], also returning the solver's bounds at b0 `(L(b0), U(b0))` in the planning model.
///
/// # Errors
/// From the solver.
pub fn solve_rc_bounded(
    scenario: &Scenario,
    s: &SolveSettings,
    base: RcBase,
) -> Result<(RcController, f64, (f64, f64))> {
    let (c, solution, secs) = solve_model_with_bounds(&scenario.model, s, base)?;
    Ok((c, secs, (solution.lower_bound, solution.upper_bound)))
}

/// Solve any budgeted planning model (penalty or masking mode) with MCVI from base rule `base`,
/// with the admissible [`recognition_bound`]. Returns the controller, its solution (bounds at b0 and
/// the trace) and the solve time in seconds.
///
/// # Errors
/// From the solver.
pub fn solve_model_with_bounds(
    model: &RcModel,
    s: &SolveSettings,
    base: RcBase,
) -> Result<(RcController, mcvi_solver::Solution<PlanningObs>, f64)> {
    let started = Instant::now();
    let solver = params(s).check()?;
    let planning = WithBase::new(model.clone(), base, BASE_ROLLOUT_STEPS);
    let bound = recognition_bound(model)?;
    let inner = model.clone();
    let backend = MixedBackend::with_bound(BeliefBound(move |v: &PlanningVisible, b: &[f64]| {
        bound.value(readings_left(&inner, &v.inner.remaining) as usize, b)
    }));
    let solution = solver.solve_with(&planning, backend)?;
    Ok((BaseController::new(&planning, &solution), solution, started.elapsed().as_secs_f64()))
}

/// Solve any budgeted planning model (penalty or masking mode) with MCVI from base rule `base`
/// (see [`solve_model_with_bounds`]). Returns the controller and the solve time in seconds.
///
/// # Errors
/// From the solver.
pub fn solve_model(model: &RcModel, s: &SolveSettings, base: RcBase) -> Result<(RcController, f64)> {
    let (controller, _, secs) = solve_model_with_bounds(model, s, base)?;
    Ok((controller, secs))
}

/// The state type of [`RcPlanning`].
pub type PlanningState = <RcPlanning as pomdp_core::Pomdp>::State;
pub(crate) type PlanningObs = <RcPlanning as pomdp_core::Pomdp>::Observation;
pub(crate) type PlanningVisible = <RcPlanning as pomdp_core::MixedObservable>::Visible;

/// The work budget of the grid bound's build, in interpolations (about a second on one core).
pub const GRID_BOUND_WORK: f64 = 5e6;

/// The most readings the grid bound is built for; beyond, the readings bound alone.
pub const GRID_BOUND_READINGS: u32 = 24;

/// The admissible upper bound of POMDP-RC's value at a belief ([`mcvi_solver::bounds::GridBound`]):
/// with n readings left (what the budgets other than distance allow, [`readings_left`]), no policy
/// labels right more often than the travel-relaxed problem allows, in which every (view, observe
/// action) is always within reach; its value is bounded by value iteration on a grid of the class
/// simplex and by the pairwise Bhattacharyya bound over the n most separating readings, whichever is
/// smaller (each (view, observe action) informs once under [`crate::rc::Repeat::SameValue`]); with
/// none left, r_c times the largest posterior. It relaxes the distance budget, so the search and its
/// backups tighten it where travel binds. The grid's resolution is the finest whose build costs at
/// most [`GRID_BOUND_WORK`] interpolations.
///
/// # Errors
/// From [`mcvi_solver::bounds::GridBound::new`] (never for a learnt observation model).
pub fn recognition_bound(model: &RcModel) -> Result<mcvi_solver::bounds::GridBound> {
    let rec = model.inner();
    let obs = rec.observation_model();
    let mut readings = Vec::with_capacity(obs.n_views() * obs.specs().len());
    for view in 0..obs.n_views() {
        for k in 0..obs.specs().len() {
            readings.push((0..obs.n_classes()).map(|c| obs.row(k, view, c).to_vec()).collect::<Vec<_>>());
        }
    }
    let distinct = rec.repeat() == crate::rc::Repeat::SameValue;
    let budgets: Vec<f64> = model.resources().iter().map(|r| r.budget()).collect();
    let n = readings_left(model, &budgets).min(GRID_BOUND_READINGS) as usize;
    let levels = obs.specs().iter().map(|s| s.levels()).max().unwrap_or(1);
    let m = mcvi_solver::bounds::GridBound::resolution_for(obs.n_classes(), readings.len(), levels, n, GRID_BOUND_WORK);
    Ok(mcvi_solver::bounds::GridBound::new(
        rec.reward_correct(),
        obs.n_classes(),
        &readings,
        distinct,
        pomdp_core::Pomdp::discount(model),
        n,
        m,
    )?)
}

/// How many more readings the budgets other than distance allow (the fewest over those resources of
/// remaining / cheapest reading).
pub fn readings_left(model: &RcModel, remaining: &[f64]) -> u32 {
    let specs = model.inner().observation_model().specs().len();
    let mut cheapest = vec![f64::INFINITY; remaining.len()];
    let mut cost = Vec::new();
    for k in 0..specs {
        cost.clear();
        model.cost_function().at(0, &crate::rc::Act::Observe(k), &mut cost);
        for (c, &x) in cheapest.iter_mut().zip(&cost) {
            *c = c.min(x);
        }
    }
    let mut n = u32::MAX;
    for (r, c) in remaining.iter().zip(&cheapest) {
        if *c > 0.0 && c.is_finite() {
            n = n.min((r / c + 1e-9).floor() as u32);
        }
    }
    if n == u32::MAX { 64 } else { n }
}

/// Solve the cost-penalised POMDP \[2\] with MCVI (the same settings as POMDP-RC, from the blind
/// graph: its formulation has no budgets for a greedy base rule to run out of) and guard it for the
/// budgeted world.
///
/// # Errors
/// From the solver.
pub fn solve_penalized(
    model: PenalizedModel,
    bound: f64,
    s: &SolveSettings,
) -> Result<(Guarded<PenalizedModel, GraphController<Obs>>, f64)> {
    let started = Instant::now();
    let solver = params(s).check()?;
    let solution = solver.solve_mixed(&model, |_: &<PenalizedModel as pomdp_core::Pomdp>::State| bound)?;
    let elapsed = started.elapsed().as_secs_f64();
    Ok((Guarded::new(Arc::new(model), solution.controller()), elapsed))
}

pub(crate) fn params(s: &SolveSettings) -> SolverParams {
    SolverParams::new().iterations(s.iterations).time_limit(None).particles(s.particles).horizon(s.horizon).seed(s.seed)
}

/// The state type of the budgeted planning model, for bounds.
pub type RcState = <RcModel as pomdp_core::Pomdp>::State;

/// Draw a start state of the planning model (for tests and examples).
pub fn sample_start<R: Rng + ?Sized>(scenario: &Scenario, rng: &mut R) -> RcState {
    scenario.model.initial_state(rng)
}
