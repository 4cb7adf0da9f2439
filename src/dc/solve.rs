//! Solving the POMDP-DC with MCVI, blind or from a base policy, with its belief-tree search bound.

use super::*;
use crate::Result;
use crate::common::*;
use mcvi_solver::backend::{Expansion, RootBelief, RootSamples, Sample};
use mcvi_solver::base::Handover;
use mcvi_solver::{Backend, BaseController, GraphController, KnownHidden, MixedBackend, WithBase};
use pomdp_core::Pomdp;
use pomdp_core::belief::MixedBelief;
use pomdp_core::rng::StreamRng;
use resource_constraints::{BudgetedState, BudgetedVisible, RcObservation};

/// Solve the budgeted POMDP-DC with MCVI, exact beliefs over the class and the search heuristic
/// [`DcSearchBound`]. Returns the solution (its `trace` holds L(b0), the expected
/// training reward, per trial) and the solve time.
///
/// # Errors
/// From the solver.
pub fn solve(model: &DcRcModel, s: &SolveParams) -> Result<(mcvi_solver::Solution<RcObservation<DcObs>>, f64)> {
    let started = std::time::Instant::now();
    let bound = model.inner().reward().max();
    let solver = s.check()?;
    let inner = model.inner();
    // Valid per-state bound for the mixed backend: once no observe action fits, the value is exactly
    // the classify reward of the readings taken; before that, the most a classify action can earn.
    let state_bound = move |s: &BudgetedState<DcState>| {
        let v = &s.inner().visible;
        if v.label.is_some() {
            return 0.0;
        }
        let more = (0..inner.groups().len()).any(|g| model.is_available(s, &DcAct::Observe(g)));
        if more { bound } else { inner.classify_reward(v, s.inner().class) }
    };
    let backend = DcSearchBound { inner: MixedBackend::new(state_bound), rate: SEARCH_RATE };
    let solution = solver.solve_with(model, backend)?;
    Ok((solution, started.elapsed().as_secs_f64()))
}

/// The rate of [`DcSearchBound`].
pub const SEARCH_RATE: f64 = 0.25;

/// The exact belief of [`DcRcModel`].
pub type DcBelief = MixedBelief<BudgetedVisible<DcVisible>>;

/// The belief-tree search heuristic of the POMDP-DC.
///
/// The valid bound (δ, or r_c, at every belief that can still read) leaves every observe action
/// tied and the search unguided. This heuristic instead estimates the value as
///
/// ```text
/// U(b) = R_c(b) + (R_max - R_c(b)) · (1 - rate^n)
/// ```
///
/// with `R_c(b) = Σ_h b(h) R(v, h)` the expected reward of classifying now, `R_max` the most a
/// classify action can earn and `n` the readings still possible (the remaining budget, at most the
/// unread channels): each reading is credited with closing a fixed share of the gap. A belief after a
/// more informative reading classifies better now, so its estimate is higher and the search reads
/// there first. It is not a certified bound: MCVI's policy graph and lower bound do not depend on it,
/// only where backups are spent (the same design as `rc::RecognitionBound` for POMDP-RC).
#[derive(Debug, Clone)]
pub struct DcSearchBound<F> {
    pub(crate) inner: MixedBackend<KnownHidden<F>>,
    pub(crate) rate: f64,
}

impl<F: Fn(&BudgetedState<DcState>) -> f64 + Sync> Backend<DcRcModel> for DcSearchBound<F> {
    type Belief = DcBelief;

    fn default_horizon(&self, model: &DcRcModel) -> usize {
        self.inner.default_horizon(model)
    }
    fn root(
        &self,
        model: &DcRcModel,
        samples: &RootSamples<BudgetedState<DcState>, RcObservation<DcObs>>,
    ) -> mcvi_solver::Result<Vec<RootBelief<RcObservation<DcObs>, DcBelief>>> {
        self.inner.root(model, samples)
    }
    fn sample(&self, model: &DcRcModel, belief: &DcBelief, rng: &mut StreamRng) -> BudgetedState<DcState> {
        self.inner.sample(model, belief, rng)
    }
    fn draw(
        &self,
        model: &DcRcModel,
        belief: &DcBelief,
        action: usize,
        n: usize,
        seed: u64,
    ) -> Vec<Sample<BudgetedState<DcState>, RcObservation<DcObs>>> {
        self.inner.draw(model, belief, action, n, seed)
    }
    fn upper_bound(&self, model: &DcRcModel, belief: &DcBelief) -> f64 {
        if self.is_terminal(model, belief) {
            return 0.0;
        }
        let remaining = belief.visible.remaining.as_slice().first().copied().unwrap_or(0.0);
        search_estimate(model.inner(), &belief.visible.inner, remaining, belief.hidden(), self.rate)
    }
    fn is_terminal(&self, model: &DcRcModel, belief: &DcBelief) -> bool {
        Backend::<DcRcModel>::is_terminal(&self.inner, model, belief)
    }
    fn is_available(&self, model: &DcRcModel, belief: &DcBelief, action: usize) -> bool {
        self.inner.is_available(model, belief, action)
    }
    fn expand(
        &self,
        model: &DcRcModel,
        belief: &DcBelief,
        action: usize,
        samples: &[Sample<BudgetedState<DcState>, RcObservation<DcObs>>],
    ) -> mcvi_solver::Result<Expansion<RcObservation<DcObs>, DcBelief>> {
        self.inner.expand(model, belief, action, samples)
    }
}

/// The POMDP-DC as the solver plans it from a base policy: the budgeted model plus the hand-over to
/// [`DcBase`].
pub type DcPlanning = WithBase<DcRcModel, DcBase>;
/// A solved POMDP-DC policy from a base: the MCVI graph, handing over to the base where it says so.
pub type DcController = BaseController<DcRcModel, DcBase>;
/// A solution of [`DcPlanning`].
pub type DcPlanningSolution = mcvi_solver::Solution<Option<RcObservation<DcObs>>>;

/// Solve the budgeted POMDP-DC with MCVI from the base policy `base` (exact beliefs over the class,
/// the search guided by [`DcSearchBound`]). Returns the controller, the solution (its `trace` holds
/// L(b0) per trial; the graph's actions are the model's then the hand-over) and the solve time.
///
/// ```text
/// L(b0) of the solved graph  ≥  value of the base at b0   (up to Monte Carlo error)
/// ```
///
/// # Errors
/// From the solver.
pub fn solve_from_base(
    model: &DcRcModel,
    s: &SolveParams,
    base: DcBase,
) -> Result<(DcController, DcPlanningSolution, f64)> {
    let started = std::time::Instant::now();
    let solver = s.check()?;
    let steps = BASE_ROLLOUT_STEPS.max(model.inner().system().channels().len() + 1);
    let planning = WithBase::new(model.clone(), base, steps);
    let inner = model.inner();
    let bound = inner.reward().max();
    // As in `solve`; after the hand-over the state is terminal (its reward was paid on taking it).
    let state_bound = move |s: &Handover<BudgetedState<DcState>>| {
        let v = &s.inner.inner().visible;
        if s.done || v.label.is_some() {
            return 0.0;
        }
        let more = (0..inner.groups().len()).any(|g| model.is_available(&s.inner, &DcAct::Observe(g)));
        if more { bound } else { inner.classify_reward(v, s.inner.inner().class) }
    };
    let backend = DcSearchBound { inner: MixedBackend::new(state_bound), rate: SEARCH_RATE };
    let solution = solver.solve_with(&planning, backend)?;
    let controller = BaseController::new(&planning, &solution);
    Ok((controller, solution, started.elapsed().as_secs_f64()))
}

/// The exact belief of [`DcPlanning`].
pub type DcPlanningBelief = MixedBelief<Handover<BudgetedVisible<DcVisible>>>;
pub(crate) type PlanningState = Handover<BudgetedState<DcState>>;
pub(crate) type PlanningObs = Option<RcObservation<DcObs>>;

/// The estimate of [`DcSearchBound`] at a non-terminal belief over the class `hidden` with visible
/// part `v` and `remaining` readings of the budget.
pub(crate) fn search_estimate(dc: &DcModel, v: &DcVisible, remaining: f64, hidden: &[f64], rate: f64) -> f64 {
    let now: f64 =
        hidden.iter().enumerate().map(|(h, &p)| if p > 0.0 { p * dc.classify_reward(v, h) } else { 0.0 }).sum();
    let unread = dc.system().channels().len() - v.seen.len();
    let n = (remaining.max(0.0) as usize).min(unread);
    now + (dc.reward().max() - now) * (1.0 - rate.powi(n.min(64) as i32))
}

impl<F: Fn(&PlanningState) -> f64 + Sync> Backend<DcPlanning> for DcSearchBound<F> {
    type Belief = DcPlanningBelief;

    fn default_horizon(&self, model: &DcPlanning) -> usize {
        self.inner.default_horizon(model)
    }
    fn root(
        &self,
        model: &DcPlanning,
        samples: &RootSamples<PlanningState, PlanningObs>,
    ) -> mcvi_solver::Result<Vec<RootBelief<PlanningObs, DcPlanningBelief>>> {
        self.inner.root(model, samples)
    }
    fn sample(&self, model: &DcPlanning, belief: &DcPlanningBelief, rng: &mut StreamRng) -> PlanningState {
        self.inner.sample(model, belief, rng)
    }
    fn draw(
        &self,
        model: &DcPlanning,
        belief: &DcPlanningBelief,
        action: usize,
        n: usize,
        seed: u64,
    ) -> Vec<Sample<PlanningState, PlanningObs>> {
        self.inner.draw(model, belief, action, n, seed)
    }
    fn upper_bound(&self, model: &DcPlanning, belief: &DcPlanningBelief) -> f64 {
        if self.is_terminal(model, belief) {
            return 0.0;
        }
        let v = &belief.visible.inner;
        let remaining = v.remaining.as_slice().first().copied().unwrap_or(0.0);
        search_estimate(model.inner().inner(), &v.inner, remaining, belief.hidden(), self.rate)
    }
    fn is_terminal(&self, model: &DcPlanning, belief: &DcPlanningBelief) -> bool {
        Backend::<DcPlanning>::is_terminal(&self.inner, model, belief)
    }
    fn is_available(&self, model: &DcPlanning, belief: &DcPlanningBelief, action: usize) -> bool {
        self.inner.is_available(model, belief, action)
    }
    fn expand(
        &self,
        model: &DcPlanning,
        belief: &DcPlanningBelief,
        action: usize,
        samples: &[Sample<PlanningState, PlanningObs>],
    ) -> mcvi_solver::Result<Expansion<PlanningObs, DcPlanningBelief>> {
        self.inner.expand(model, belief, action, samples)
    }
}

/// The controller of a solution.
pub fn controller(solution: &mcvi_solver::Solution<RcObservation<DcObs>>) -> GraphController<RcObservation<DcObs>> {
    solution.controller()
}
