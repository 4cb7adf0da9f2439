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
        bound.value(&inner, &v.inner.remaining, b)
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

/// The most units the grid bound is built for; beyond, the readings bound alone.
pub const GRID_BOUND_UNITS: u32 = 24;

/// The admissible upper bound of POMDP-RC's value at a belief ([`mcvi_solver::bounds::GridBound`]):
/// no policy labels right more often than in the travel-relaxed problem, in which every (view,
/// observe action) is always within reach and only one budget binds, the integer resource that
/// allows the fewest readings ([`RecognitionBound::units_left`]; observe actions cost their integer
/// amounts of it, as memory or bits do). Its value is bounded by value iteration on a grid of the
/// class simplex and by the pairwise Bhattacharyya bound over the most separating readings that fit,
/// whichever is smaller (each (view, observe action) informs once under
/// [`crate::rc::Repeat::SameValue`]); with none left, r_c times the largest posterior. Relaxing the
/// distance budget makes it loose where travel binds; the search's backups tighten it there. The
/// grid's resolution is the finest whose build costs at most [`GRID_BOUND_WORK`] interpolations.
///
/// # Errors
/// From [`mcvi_solver::bounds::GridBound::with_costs`] (never for a learnt observation model).
pub fn recognition_bound(model: &RcModel) -> Result<RecognitionBound> {
    let rec = model.inner();
    let obs = rec.observation_model();
    let specs = obs.specs().len();
    let mut readings = Vec::with_capacity(obs.n_views() * specs);
    for view in 0..obs.n_views() {
        for k in 0..specs {
            readings.push((0..obs.n_classes()).map(|c| obs.row(k, view, c).to_vec()).collect::<Vec<_>>());
        }
    }
    let distinct = rec.repeat() == crate::rc::Repeat::SameValue;
    // The binding integer resource: each observe action costs a whole number of at least 1 unit of it.
    let mut cost = Vec::new();
    let mut chosen: Option<(usize, Vec<usize>, usize)> = None;
    for (j, r) in model.resources().iter().enumerate() {
        if r.kind() != resource_constraints::ResourceKind::Integer || !r.budget().is_finite() {
            continue;
        }
        let mut per_spec = Vec::with_capacity(specs);
        for k in 0..specs {
            cost.clear();
            model.cost_function().at(0, &crate::rc::Act::Observe(k), &mut cost);
            match cost.get(j) {
                Some(&c) if c >= 1.0 && c.fract() == 0.0 => per_spec.push(c as usize),
                _ => break,
            }
        }
        if per_spec.len() != specs {
            continue;
        }
        let units = (r.budget() + 1e-9).floor() as usize;
        let fits = units / per_spec.iter().copied().min().unwrap_or(1).max(1);
        if chosen.as_ref().is_none_or(|(_, c, u)| fits < u / c.iter().copied().min().unwrap_or(1).max(1)) {
            chosen = Some((j, per_spec, units));
        }
    }
    let (resource, per_spec, units) = match chosen {
        Some((j, c, u)) => (Some(j), c, u),
        None => (
            None,
            vec![1; specs],
            readings_left(model, &model.resources().iter().map(|r| r.budget()).collect::<Vec<_>>()) as usize,
        ),
    };
    let costs: Vec<usize> = (0..readings.len()).map(|i| per_spec[i % specs]).collect();
    let levels = units.min(GRID_BOUND_UNITS as usize);
    let symbols = obs.specs().iter().map(|s| s.levels()).max().unwrap_or(1);
    let m = mcvi_solver::bounds::GridBound::resolution_for(
        obs.n_classes(),
        readings.len(),
        symbols,
        levels,
        GRID_BOUND_WORK,
    );
    let grid = mcvi_solver::bounds::GridBound::with_costs(
        rec.reward_correct(),
        obs.n_classes(),
        &readings,
        &costs,
        distinct,
        pomdp_core::Pomdp::discount(model),
        levels,
        m,
    )?;
    Ok(RecognitionBound { grid, resource })
}

/// [`recognition_bound`]: the grid bound and the resource its levels count.
#[derive(Debug, Clone)]
pub struct RecognitionBound {
    grid: mcvi_solver::bounds::GridBound,
    /// The integer resource the levels count, or `None` for readings counted by [`readings_left`].
    resource: Option<usize>,
}

impl RecognitionBound {
    /// The units left of the bound's resource in the budgets `remaining` (readings left when it
    /// counts readings).
    pub fn units_left(&self, model: &RcModel, remaining: &[f64]) -> usize {
        match self.resource {
            Some(j) => remaining.get(j).map_or(0, |r| (r.max(0.0) + 1e-9).floor() as usize),
            None => readings_left(model, remaining) as usize,
        }
    }

    /// The bound at hidden belief `b` with budgets `remaining`.
    pub fn value(&self, model: &RcModel, remaining: &[f64], b: &[f64]) -> f64 {
        self.grid.value(self.units_left(model, remaining), b)
    }

    /// The grid underneath.
    pub fn grid(&self) -> &mcvi_solver::bounds::GridBound {
        &self.grid
    }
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
