//! Solving POMDP-RC (from a greedy base rule, with the admissible readings bound) and the
//! cost-penalised POMDP \[2\] with MCVI.

use super::*;
use crate::Result;
use crate::common::*;
use crate::rc::Obs;
pub use crate::rc::PenalizedModel;
use crate::rc::{Guarded, RcBase, RcModel};
use mcvi_solver::base::BaseCheck;
use mcvi_solver::{BaseController, BeliefBound, GraphController, MixedBackend, WithBase};
use pomdp_core::Generative;
use rand::Rng;
use smallvec::SmallVec;
use std::sync::Arc;
use std::time::Instant;

/// POMDP-RC as the solver plans it: the budgeted model plus the hand-over to a greedy base rule
/// ([`mcvi_solver::base`]).
pub type RcPlanning = WithBase<RcModel, RcBase>;
/// A solved POMDP-RC policy: the MCVI graph, handing over to the base rule where it says so.
pub type RcController = BaseController<RcModel, RcBase>;

/// The most fresh episodes of the planning model on which a solved POMDP-RC graph must beat its base
/// rule on a first look ([`mcvi_solver::base::check_against_base_in_two_looks`]; the seed of the check is the solve's). A solve
/// of N particles is checked on min(100 N, this many): 2,000 for the full run's 20 particles, where
/// the paired interval of the gain is about ± 0.15 (1.5 points of accuracy) on the paper's models and
/// the check costs a second or two per solve.
pub const BASE_CHECK_EPISODES: usize = 2_000;

/// The check's episodes for a solve of `particles` particles (see [`BASE_CHECK_EPISODES`]).
pub fn base_check_episodes(particles: usize) -> usize {
    particles.saturating_mul(100).clamp(1, BASE_CHECK_EPISODES)
}

/// The episodes of the check's second look, taken only where the first look of
/// [`base_check_episodes`] found the graph ahead of its base but not yet confirmed
/// ([`mcvi_solver::base::check_against_base_in_two_looks`]): a gain of 0.1 (one point of accuracy)
/// is confirmed at 10,000 episodes on the paper's models, not at 2,000.
pub const BASE_CHECK_MAX_EPISODES: usize = 10_000;

/// A solved POMDP-RC policy and what the solve measured.
#[derive(Debug, Clone)]
pub struct RcSolve {
    /// The policy: the graph, or the base rule alone where the check did not confirm the graph.
    pub controller: RcController,
    /// The solver's solution (its graph, bounds at b0 and trace), before the check.
    pub solution: mcvi_solver::Solution<PlanningObs>,
    /// The graph against its base rule on [`base_check_episodes`] fresh episodes of the planning
    /// model; `None` when the graph hands over at once (it is then the base rule).
    pub check: Option<BaseCheck>,
    /// The base rule's own value in the planning model: the mean return of the base alone and its 95%
    /// half-width, on the check's episodes (on [`base_check_episodes`] fresh episodes where the graph
    /// hands over at once).
    pub base_value: (f64, f64),
    /// r_c of the planning model.
    pub reward_correct: f64,
    /// Wall-clock seconds of the solve and the check.
    pub seconds: f64,
}

impl RcSolve {
    /// The solver's bounds at b0, `(L(b0), U(b0))`, in the planning model.
    pub fn bounds(&self) -> (f64, f64) {
        (self.solution.lower_bound, self.solution.upper_bound)
    }

    /// How many points of accuracy above the base rule the upper bound leaves any policy in the
    /// planning model: 100 (U(b0) - V_base) / r_c, with V_base the base's value
    /// ([`RcSolve::base_value`]; the upper end of its interval, so the room is not understated by
    /// Monte Carlo error, and never below 0).
    ///
    /// Why it bounds accuracy: a correct label earns r_c, a depleted budget r_p < 0, nothing else
    /// pays. Any policy can be changed to label the most likely class instead of taking an action that
    /// would deplete a budget; that never lowers its accuracy and leaves it a value of r_c times its
    /// accuracy, which U(b0) bounds. So every policy's accuracy in the model is at most U(b0) / r_c,
    /// and the base rule (which never depletes a budget) has accuracy V_base / r_c.
    pub fn room_points(&self) -> f64 {
        let (mean, ci) = self.base_value;
        (100.0 * (self.solution.upper_bound - (mean - ci)) / self.reward_correct).max(0.0)
    }

    /// [`RcSolve::room_points`] for a row's note.
    pub fn room_note(&self) -> String {
        format!(
            "U(b0) {:.2} against the base rule's {:.2} ± {:.2} in the planning model: no policy beats the base \
             by more than {:.1} points of accuracy there",
            self.solution.upper_bound,
            self.base_value.0,
            self.base_value.1,
            self.room_points()
        )
    }

    /// What the check found, for a row's note: the graph's and the base's values in the planning
    /// model, their paired difference, and which policy runs.
    pub fn check_note(&self) -> String {
        match &self.check {
            None => "the solved graph hands over to the base rule at once".to_string(),
            Some(c) => format!(
                "in the planning model ({} fresh episodes) graph {:.3}, base alone {:.3}, paired {:+.3} ± {:.3}{}: {}",
                c.episodes,
                c.graph,
                c.base,
                c.difference,
                c.ci95,
                if c.looks > 1 {
                    format!(" (± {:.3} over {} looks)", c.decision_half_width(), c.looks)
                } else {
                    String::new()
                },
                if c.graph_wins() { "the graph runs" } else { "not confirmed, the base rule runs alone" }
            ),
        }
    }
}

/// Solve the budgeted model POMDP-RC with MCVI, starting from the greedy rule `base` (exact beliefs
/// over the class; the search guided by the admissible [`recognition_bound`]), and keep the graph
/// only where it beats the base on fresh episodes of the planning model (see [`solve_model`]).
/// Returns the controller and the solve time in seconds.
///
/// # Errors
/// From the solver and the check's simulations.
pub fn solve_rc(scenario: &Scenario, s: &SolveParams, base: RcBase) -> Result<(RcController, f64)> {
    let solved = solve_model(&scenario.model, s, base)?;
    Ok((solved.controller, solved.seconds))
}

/// [`solve_rc`], with everything the solve measured: the solution with the solver's bounds at b0
/// and the check against the base.
///
/// # Errors
/// From the solver and the check's simulations.
pub fn solve_rc_bounded(scenario: &Scenario, s: &SolveParams, base: RcBase) -> Result<RcSolve> {
    solve_model(&scenario.model, s, base)
}

/// Solve any budgeted planning model (penalty or masking mode) with MCVI from base rule `base`,
/// with the admissible [`recognition_bound`], then check the graph against the base rule alone on
/// [`base_check_episodes`] fresh episodes of the model, and on [`BASE_CHECK_MAX_EPISODES`] where
/// the first look is positive but not conclusive
/// ([`mcvi_solver::base::check_against_base_in_two_looks`]): a backup takes the action of the largest *sampled*
/// value, so with 20-particle backups the graph can take over where it is no better than the base
/// even in the model; it runs only where the paired 95% interval of its gain lies above 0.
///
/// # Errors
/// From the solver and the check's simulations.
pub fn solve_model(model: &RcModel, s: &SolveParams, base: RcBase) -> Result<RcSolve> {
    let started = Instant::now();
    let solver = s.check()?;
    let planning = WithBase::new(model.clone(), base, BASE_ROLLOUT_STEPS);
    let bound = recognition_bound_within(model, s.bound_work)?;
    let inner = model.clone();
    // Sampled backups only: node values here run the base rule to the end of the episode, so
    // enumerating a reading's classes x levels outcomes (80 on Table 2, against 20 particles) makes a
    // solve 5-7 times slower, and on `reproduce --quick --only table2` it changed no cell beyond its
    // interval.
    let backend = MixedBackend::with_bound(BeliefBound(move |v: &PlanningVisible, b: &[f64]| {
        bound.value(&inner, &v.inner.remaining, b)
    }))
    .enumerate_up_to(0);
    let solution = solver.solve_with(&planning, backend)?;
    let first = base_check_episodes(s.particles);
    let plan =
        pomdp_core::sim::EvalParams { episodes: first.max(BASE_CHECK_MAX_EPISODES), max_steps: 1000, seed: s.seed }
            .check()?;
    let (controller, check) = mcvi_solver::base::check_against_base_in_two_looks(
        &planning,
        BaseController::new(&planning, &solution),
        &plan,
        first,
    )?;
    let base_value = match &check {
        Some(c) => (c.base, c.base_ci95),
        None => {
            let early = pomdp_core::sim::EvalParams { episodes: first, ..*plan.params() }.check()?;
            let alone = BaseController::base_alone(&planning)?;
            let returns = pomdp_core::sim::simulate_many(planning.inner(), &alone, &early, |_, o| o.discounted_return)?;
            let (mean, _, ci) = pomdp_core::sim::mean_ci95(&returns);
            (mean, ci)
        }
    };
    Ok(RcSolve {
        controller,
        solution,
        check,
        base_value,
        reward_correct: model.inner().reward_correct(),
        seconds: started.elapsed().as_secs_f64(),
    })
}

/// The base rule alone as a POMDP-RC controller: a graph of one node that hands over at once.
///
/// # Errors
/// Never for a model with actions (from [`mcvi_solver::PolicyGraph::from_parts`]).
pub fn base_controller(model: &RcModel, base: RcBase) -> Result<RcController> {
    let planning = WithBase::new(model.clone(), base, BASE_ROLLOUT_STEPS);
    Ok(BaseController::base_alone(&planning)?)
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
/// class simplex, by the pairwise Bhattacharyya bound over the most separating readings that fit
/// and, for more than [`GROUP_BOUND_SIZE`] + 1 classes, by the group bound ([`ClassBound`]),
/// whichever is smallest (each (view, observe action) informs once under
/// [`crate::rc::Repeat::SameValue`]); with none left, r_c times the largest posterior. Relaxing the
/// distance budget makes it loose where travel binds; the search's backups tighten it there. The
/// grid's resolution is the finest whose build costs at most [`GRID_BOUND_WORK`] interpolations.
///
/// # Errors
/// From [`mcvi_solver::bounds::GridBound::with_costs`] (never for a learnt observation model).
pub fn recognition_bound(model: &RcModel) -> Result<RecognitionBound> {
    recognition_bound_within(model, GRID_BOUND_WORK)
}

/// [`recognition_bound`] with a work budget of `work` interpolations per build (the grid's and each
/// group's) instead of [`GRID_BOUND_WORK`]: less work gives coarser grids and a looser bound, never
/// an inadmissible one.
///
/// # Errors
/// As [`recognition_bound`].
pub fn recognition_bound_within(model: &RcModel, work: f64) -> Result<RecognitionBound> {
    let rec = model.inner();
    let specs = rec.observation_model().specs().len();
    let readings = reading_rows(rec);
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
    let grid = shared_grid(rec, readings, costs, units.min(GRID_BOUND_UNITS as usize), true, work)?;
    Ok(RecognitionBound { grid, resource })
}

/// The most grids [`shared_grid`] keeps.
const GRID_CACHE: usize = 8;

/// What a grid bound is a function of: the observation model (held, so that its address stays its
/// own), the reading costs, the reward, the discount, the repeat semantics, the levels, whether the
/// group bound is built beside it and the work budget.
struct GridKey {
    obs: Arc<crate::rc::ObservationModel>,
    costs: Vec<usize>,
    reward: u64,
    discount: u64,
    distinct: bool,
    levels: usize,
    groups: bool,
    work: u64,
}

impl GridKey {
    fn same(&self, other: &GridKey) -> bool {
        Arc::ptr_eq(&self.obs, &other.obs)
            && self.costs == other.costs
            && (self.reward, self.discount, self.distinct, self.levels, self.groups, self.work)
                == (other.reward, other.discount, other.distinct, other.levels, other.groups, other.work)
    }
}

type GridCache = std::sync::Mutex<Vec<(GridKey, Arc<ClassBound>)>>;

/// The grid bound of `rec`'s readings (`readings[r]` the rows of reading r, one per class) at
/// `costs[r]` units each, with `levels` levels, at the finest resolution within `work`
/// interpolations, and with `groups` the group bound beside it (for more than [`GROUP_BOUND_SIZE`] +
/// 1 classes, each group at `work` scaled by [`GROUP_BOUND_WORK`] / [`GRID_BOUND_WORK`]).
///
/// It depends on the observation model and the budget units only, not on the scene, the budgets of
/// other resources or the penalty mode, so the scenes and modes of a table share one build: the
/// last [`GRID_CACHE`] grids are kept. The build is deterministic, so a grid from the cache is the
/// grid a new build would give.
fn shared_grid(
    rec: &crate::rc::RecognitionModel,
    readings: Vec<Vec<Vec<f64>>>,
    costs: Vec<usize>,
    levels: usize,
    groups: bool,
    work: f64,
) -> Result<Arc<ClassBound>> {
    static CACHE: std::sync::OnceLock<GridCache> = std::sync::OnceLock::new();
    let obs = rec.observation_model();
    let key = GridKey {
        obs: rec.observation_model_arc(),
        costs,
        reward: rec.reward_correct().to_bits(),
        discount: pomdp_core::Pomdp::discount(rec).to_bits(),
        distinct: rec.repeat() == crate::rc::Repeat::SameValue,
        levels,
        groups,
        work: work.to_bits(),
    };
    let cache = CACHE.get_or_init(Default::default);
    let hit = cache.lock().ok().and_then(|c| c.iter().find(|(k, _)| k.same(&key)).map(|(_, g)| Arc::clone(g)));
    if let Some(grid) = hit {
        return Ok(grid);
    }
    let symbols = obs.specs().iter().map(|s| s.levels()).max().unwrap_or(1);
    let m = mcvi_solver::bounds::GridBound::resolution_for(obs.n_classes(), readings.len(), symbols, levels, work);
    let classes = obs.n_classes();
    let discount = pomdp_core::Pomdp::discount(rec);
    let reward = rec.reward_correct();
    let full = mcvi_solver::bounds::GridBound::with_costs(
        reward,
        classes,
        &readings,
        &key.costs,
        key.distinct,
        discount,
        levels,
        m,
    )?;
    let groups = if groups && classes > GROUP_BOUND_SIZE + 1 {
        Some(mcvi_solver::bounds::GroupBound::confusable(
            reward,
            classes,
            &readings,
            &key.costs,
            key.distinct,
            discount,
            levels,
            GROUP_BOUND_SIZE,
            work * (GROUP_BOUND_WORK / GRID_BOUND_WORK),
        )?)
    } else {
        None
    };
    let grid = Arc::new(ClassBound { grid: full, groups });
    if let Ok(mut c) = cache.lock() {
        if c.len() >= GRID_CACHE {
            c.remove(0);
        }
        c.push((key, Arc::clone(&grid)));
    }
    Ok(grid)
}

/// The most classes in one group of the group bound ([`mcvi_solver::bounds::GroupBound`]).
pub const GROUP_BOUND_SIZE: usize = 3;

/// The work budget of each group's grid, in interpolations: that of the grid of all classes, which
/// gives groups of three classes resolutions near 20 where ten classes get 2 to 6. Groups of four
/// at four times the work tighten Table 2's U(b0) from 9.885 to 9.836 but cost 6 s per build where
/// this costs 1.5 s, and the sweep builds one per observation model and budget
/// (`cargo run --release --example bound_study`).
pub const GROUP_BOUND_WORK: f64 = GRID_BOUND_WORK;

/// The class-belief bound of a recognition model's readings in the travel-relaxed problem: the grid
/// bound over all classes and, for models of more than [`GROUP_BOUND_SIZE`] + 1 classes, the group
/// bound over groups of the classes hardest to tell apart; both are admissible, and the smaller is
/// taken at every belief. With ten classes and twelve readings (Table 2's model) the grid alone gives
/// 9.981 at the uniform prior, the group bound 9.885.
#[derive(Debug, Clone)]
pub struct ClassBound {
    grid: mcvi_solver::bounds::GridBound,
    groups: Option<mcvi_solver::bounds::GroupBound>,
}

impl ClassBound {
    /// The bound at class belief `b` with `n` units left.
    pub fn value(&self, n: usize, b: &[f64]) -> f64 {
        let grid = self.grid.value(n, b);
        self.groups.as_ref().map_or(grid, |g| grid.min(g.value(n, b)))
    }

    /// The grid bound over all classes.
    pub fn grid(&self) -> &mcvi_solver::bounds::GridBound {
        &self.grid
    }

    /// The group bound, for models of more than [`GROUP_BOUND_SIZE`] + 1 classes.
    pub fn groups(&self) -> Option<&mcvi_solver::bounds::GroupBound> {
        self.groups.as_ref()
    }
}

/// The rows of every reading (view, observe action) of `rec`, in slot order.
fn reading_rows(rec: &crate::rc::RecognitionModel) -> Vec<Vec<Vec<f64>>> {
    let obs = rec.observation_model();
    let mut readings = Vec::with_capacity(obs.n_views() * obs.specs().len());
    for view in 0..obs.n_views() {
        for k in 0..obs.specs().len() {
            readings.push((0..obs.n_classes()).map(|c| obs.row(k, view, c).to_vec()).collect::<Vec<_>>());
        }
    }
    readings
}

/// [`recognition_bound`]: the grid bound and the resource its levels count.
#[derive(Debug, Clone)]
pub struct RecognitionBound {
    grid: Arc<ClassBound>,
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

    /// The class-belief bound underneath.
    pub fn class_bound(&self) -> &ClassBound {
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

/// Solve the cost-penalised POMDP \[2\] with MCVI (the same settings as POMDP-RC; no hand-made base
/// rule: its formulation has no budgets for a greedy rule to run out of) from the open-loop plan
/// that [`mcvi_solver::open_loop`] finds on the model itself, the search guided by the admissible
/// [`penalized_bound`] (the grid bound), and guard it for the budgeted world.
///
/// Returns the guarded policy, the solve time in seconds and the solver's bounds at b0
/// `(L(b0), U(b0))` in the penalised model.
///
/// # Errors
/// From [`penalized_bound`] and the solver.
pub fn solve_penalized(model: PenalizedModel, s: &SolveParams) -> Result<(PenalizedController, f64, (f64, f64))> {
    let started = Instant::now();
    let solver = s.check()?;
    let bound = penalized_bound_within(&model, s.bound_work)?;
    // Node values are simulated (`exact_depth(0)`): the MAP-label model's visible parts record the
    // symbols read, so an exact value costs |O|^depth and its memo grows with every history. Exact
    // values of subtrees up to 3 steps raised L(b0) on `reproduce --quick --only table2` from
    // 2.19 / 3.11 / 3.48 to 2.49 / 3.19 / 3.55 at 1.5x the time, but on the full run's models one
    // solve took 50 s and the memo 4 GB; without a cap the memo passed 20 GB.
    // Backups enumerate a reading's classes x levels outcomes when there are at most 4 per particle
    // (80 for Table 2's 10 classes and 8 levels at the full run's 20 particles); the quick run's 10
    // particles sample instead, which keeps `--quick` within its 2 minutes.
    let backend = MixedBackend::with_bound(BeliefBound(move |_: &crate::rc::Visible, b: &[f64]| bound.value(b)))
        .exact_depth(0)
        .enumerate_up_to(4 * s.particles);
    // The first graph: the open-loop plan the greedy search finds on the model (a fixed sequence of
    // readings and moves, then the MAP label) and the blind node of its tail, instead of the blind
    // graph. Without it the search stopped after 4-6 readings (21.4 / 39.1 / 51.6% on Table 2,
    // 39.2 / 61.9 / 65.0% on Table 3 at 2c34f57): on ten classes one reading barely moves the most
    // likely class, so each backup found the next reading not worth its cost. The other actions'
    // blind nodes are left out: no backup chose them, and each was simulated on every sample.
    let plan = mcvi_solver::open_loop::OpenLoopParams::new()
        .samples(OPEN_LOOP_SAMPLES)
        .max_len(OPEN_LOOP_LEN.min(s.horizon.saturating_sub(1)))
        .horizon(s.horizon.max(1))
        .seed(pomdp_core::rng::derive_seed(s.seed, OPEN_LOOP_STREAM))
        .check()?
        .plan(&model)?;
    let graph = plan.graph(pomdp_core::Pomdp::actions(&model).len())?;
    let solution = solver.solve_from(&model, backend, graph)?;
    let elapsed = started.elapsed().as_secs_f64();
    let bounds = (solution.lower_bound, solution.upper_bound);
    Ok((Guarded::new(Arc::new(model), solution.controller()), elapsed, bounds))
}

/// The start states the open-loop plan of POMDP \[2\]'s first graph is chosen on (and as many
/// again it is valued on). On Table 2's models 400 samples kept a plan of 6 readings and POMDP \[2\]
/// reached 48.2 / 52.3 / 52.2% on the test instances; 1,000 keep one of 10 readings and MCVI from it
/// reached 73.1 / 72.1 / 68.5% (a scratch rebuild of the table, 1,000 test instances), for 24-35 s
/// per solve against 23-29 s. 2,000 gave 60.5% at S3: past 1,000 the plan hardly changes and
/// MCVI's four trials decide.
pub const OPEN_LOOP_SAMPLES: usize = 1000;

/// The most actions of the open-loop plan of POMDP \[2\]'s first graph.
pub const OPEN_LOOP_LEN: usize = 32;

/// The stream of the solve's seed the open-loop search draws from.
const OPEN_LOOP_STREAM: u64 = 11;

/// The admissible upper bound of the cost-penalised model's value at a belief ([`PenalizedBound`]),
/// from the grid bound of its readings counted one level each (levels up to the number of readings
/// that cost at most r_c, at most [`GRID_BOUND_UNITS`]; the pairwise readings bound beyond).
///
/// # Errors
/// From [`mcvi_solver::bounds::GridBound::with_costs`] (never for a learnt observation model).
pub fn penalized_bound(model: &PenalizedModel) -> Result<PenalizedBound> {
    penalized_bound_within(model, GRID_BOUND_WORK)
}

/// [`penalized_bound`] with a work budget of `work` interpolations for the grid's build instead of
/// [`GRID_BOUND_WORK`] (a looser bound for less work, never an inadmissible one).
///
/// # Errors
/// As [`penalized_bound`].
pub fn penalized_bound_within(model: &PenalizedModel, work: f64) -> Result<PenalizedBound> {
    let rec = model.inner();
    let specs = rec.observation_model().specs().len();
    let mut cost = Vec::new();
    let mut per_reading = f64::INFINITY;
    for k in 0..specs {
        cost.clear();
        model.cost_function().at(0, &crate::rc::Act::Observe(k), &mut cost);
        let penalty: f64 = cost.iter().zip(model.weights()).map(|(c, w)| c * w).sum();
        per_reading = per_reading.min(if penalty.is_finite() { penalty.max(0.0) } else { 0.0 });
    }
    let reward = rec.reward_correct();
    // Readings past r_c / c cannot pay for themselves; the bound never needs their levels.
    let horizon = if per_reading > 0.0 { ((reward / per_reading).ceil() as usize).min(PENALIZED_READINGS) } else { 0 };
    let readings = reading_rows(rec);
    let costs = vec![1; readings.len()];
    // The grid bound alone: the group bound lowered U(b0) from 9.66 to 9.50 on Table 2 but doubled
    // the solves' time (36-50 s against 18-28 s per scene) and left the test accuracies where
    // they were within their intervals (the run at 2c34f57 against the one at 64abc6e).
    let grid = shared_grid(rec, readings, costs, horizon.clamp(1, GRID_BOUND_UNITS as usize), false, work)?;
    Ok(PenalizedBound { grid, reward, per_reading, horizon })
}

/// A solved POMDP \[2\] policy, guarded for the budgeted world.
pub type PenalizedController = Guarded<PenalizedModel, GraphController<Obs>>;

/// The most readings whose levels [`PenalizedBound`] looks at.
pub const PENALIZED_READINGS: usize = 64;

/// An admissible upper bound of the cost-penalised model's value (eq. (4)) at a class belief.
///
/// Let a policy take N readings (a random number) and label right with probability A, and let g_j
/// be the grid bound's accuracy with j readings ([`mcvi_solver::bounds::GridBound`], travel
/// relaxed). Cutting the policy short at j readings (labelling the most likely class instead of
/// the next reading) gives a policy with at most j readings that labels right at least when the
/// policy labels right with at most j readings, so P(right, N ≤ j) ≤ min(g_j, A). With c the
/// least penalty of one reading (Σ_i α_i cost_i; travel costs are ≥ 0 and dropped),
///
/// ```text
/// value = r_c A − E[penalties] ≤ r_c A − c E[N] = r_c A − c Σ_{j≥0} P(N > j)
///       ≤ r_c A − c Σ_{j≥0} (A − P(right, N ≤ j)) ≤ r_c A − c Σ_{j≥0} (A − g_j)^+,
/// ```
///
/// and the bound is the largest right-hand side over A in [0, 1] (a concave piecewise-linear
/// function of A, largest at one of the g_j or at 1). Terms past [`PENALIZED_READINGS`] readings
/// are dropped, which only raises it. The simpler max_j (r_c g_j − c j) is *not* admissible: a
/// policy that reads until it is sure can beat every fixed number of readings.
#[derive(Debug, Clone)]
pub struct PenalizedBound {
    grid: Arc<ClassBound>,
    reward: f64,
    per_reading: f64,
    horizon: usize,
}

impl PenalizedBound {
    /// The bound at class belief `b`.
    pub fn value(&self, b: &[f64]) -> f64 {
        if self.horizon == 0 {
            return self.reward;
        }
        let g: SmallVec<[f64; 65]> =
            (0..=self.horizon).map(|j| (self.grid.value(j, b) / self.reward).clamp(0.0, 1.0)).collect();
        let score = |a: f64| self.reward * a - self.per_reading * g.iter().map(|&x| (a - x).max(0.0)).sum::<f64>();
        g.iter().copied().chain([1.0]).map(score).fold(f64::NEG_INFINITY, f64::max)
    }

    /// The least penalty of one reading, c.
    pub fn per_reading(&self) -> f64 {
        self.per_reading
    }

    /// The class-belief bound underneath.
    pub fn class_bound(&self) -> &ClassBound {
        &self.grid
    }
}

/// The state type of the budgeted planning model, for bounds.
pub type RcState = <RcModel as pomdp_core::Pomdp>::State;

/// Draw a start state of the planning model (for tests and examples).
pub fn sample_start<R: Rng + ?Sized>(scenario: &Scenario, rng: &mut R) -> RcState {
    scenario.model.initial_state(rng)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rc::{Budget, Consumption, ObserveSpec, RecognitionSetup};
    use datasets::quantize::Quantizer;
    use resource_constraints::Resource;

    /// Three classes, two views, two features of three levels: four readings, few enough to solve
    /// the penalised problem exactly.
    fn setup() -> RecognitionSetup {
        let mut samples = Vec::new();
        for class in 0..3 {
            for view in 0..2 {
                for i in 0..30 {
                    let t = i as f64 / 30.0;
                    // Feature 0 separates class 0 at view 0; feature 1 separates classes 1 and 2 at view 1.
                    let x = if view == 0 && class == 0 { 0.7 + 0.3 * t } else { 0.6 * t };
                    let y = if view == 1 { 0.3 * class as f64 + 0.45 * t } else { t };
                    samples.push(datasets::Sample { class, view, features: vec![vec![x, y]], group: i });
                }
            }
        }
        let data = datasets::Dataset::new(
            "t",
            vec!["a".into(), "b".into(), "c".into()],
            2,
            vec![datasets::Sensor::new("s", 2)],
            samples,
        )
        .unwrap();
        let q = Quantizer::uniform(0.0, 1.0, 3).unwrap();
        let specs = (0..2)
            .map(|f| ObserveSpec { name: format!("f{f}"), sensor: 0, feature: f, quantizer: q.clone() })
            .collect();
        let all: Vec<usize> = (0..data.len()).collect();
        RecognitionSetup::with_specs(Arc::new(data), datasets::Split { train: all, test: vec![] }, specs, 0.5).unwrap()
    }

    /// The setup's budgeted scenario: 1000 m of travel between two views, 4 readings.
    fn scenario(setup: &RecognitionSetup) -> Scenario {
        let distance = dubins::Scene::new(800.0, 234.0, 1000.0, 6000.0, 2).unwrap().distance_matrix().unwrap();
        let budgets = vec![
            Budget {
                resource: Resource::continuous("distance", "m", 1000.0).unwrap(),
                consumption: Consumption::Distance(Arc::new(distance)),
            },
            Budget {
                resource: Resource::integer("observations", "count", 4).unwrap(),
                consumption: Consumption::Observations,
            },
        ];
        Scenario::builder(setup).budgets(budgets).build().unwrap()
    }

    fn penalized(setup: &RecognitionSetup, alpha: f64) -> PenalizedModel {
        scenario(setup).penalized(vec![0.0, alpha]).unwrap()
    }

    /// The optimal value of the penalised problem with free travel, each reading (view, feature)
    /// taken at most once (a repeat returns the same value, so it only costs): exhaustive.
    fn exact(model: &PenalizedModel, b: &[f64], used: u32, c: f64) -> f64 {
        let obs = model.inner().observation_model();
        let r_c = model.inner().reward_correct();
        let mut best = r_c * b.iter().copied().fold(0.0, f64::max);
        for view in 0..2 {
            for k in 0..2 {
                let bit = 1 << (view * 2 + k);
                if used & bit != 0 {
                    continue;
                }
                let mut q = -c;
                for o in 0..3 {
                    let joint: Vec<f64> = (0..3).map(|x| b[x] * obs.row(k, view, x)[o]).collect();
                    let p: f64 = joint.iter().sum();
                    if p > 0.0 {
                        let post: Vec<f64> = joint.iter().map(|j| j / p).collect();
                        q += p * exact(model, &post, used | bit, c);
                    }
                }
                best = best.max(q);
            }
        }
        best
    }

    /// A plan that moves to the view it is at and repeats a reading before its next real step.
    #[derive(Debug, Clone, Default)]
    struct Idle {
        view: usize,
        step: usize,
    }

    impl pomdp_core::Policy<PenalizedModel> for Idle {
        fn reset<R: Rng + ?Sized>(&mut self, _: &PenalizedModel, o: Option<&Obs>, _: &mut R) -> pomdp_core::Result<()> {
            self.view = match o {
                Some(Obs::Start(z)) => *z,
                _ => 0,
            };
            self.step = 0;
            Ok(())
        }
        fn act<R: Rng + ?Sized>(&mut self, _: &PenalizedModel, _: &mut R) -> Act {
            let script =
                [Act::Move(self.view), Act::Observe(0), Act::Move(self.view), Act::Observe(0), Act::Observe(1)];
            script.get(self.step).copied().unwrap_or(Act::ClassifyMap)
        }
        fn observe<R: Rng + ?Sized>(
            &mut self,
            _: &PenalizedModel,
            _: &Act,
            _: &Obs,
            _: &mut R,
        ) -> pomdp_core::Result<()> {
            self.step += 1;
            Ok(())
        }
    }

    /// The guard steps a plan through the moves to the current view and the repeated readings the
    /// plan's model answers without the world, instead of classifying there.
    #[test]
    fn the_guard_steps_through_actions_that_change_nothing() {
        let setup = setup();
        let model = penalized(&setup, 0.3);
        let s = scenario(&setup);
        let mut guarded = Guarded::new(Arc::new(model), Idle::default());
        let mut rng = pomdp_core::rng::stream(7, 0);
        let episode = pomdp_core::sim::record_episode(&s.model, &mut guarded, 20, &mut rng).unwrap();
        let actions: Vec<Act> = episode.steps.iter().map(|st| st.action).collect();
        assert_eq!(actions.len(), 3, "{actions:?}");
        assert_eq!(actions[..2], [Act::Observe(0), Act::Observe(1)], "{actions:?}");
        assert!(matches!(actions[2], Act::Classify(_)), "{actions:?}");
        assert_eq!(guarded.overrides, 0);
    }

    #[test]
    fn the_penalized_bound_is_above_the_exact_value_and_below_the_reward() {
        let setup = setup();
        let beliefs = [[1.0 / 3.0; 3], [0.6, 0.3, 0.1], [0.1, 0.45, 0.45], [0.05, 0.05, 0.9], [0.5, 0.5, 0.0]];
        for alpha in [0.05, 0.4, 1.5, 4.0] {
            let model = penalized(&setup, alpha);
            let bound = penalized_bound(&model).unwrap();
            assert!((bound.per_reading() - alpha).abs() < 1e-12);
            for b in &beliefs {
                let (u, v) = (bound.value(b), exact(&model, b, 0, alpha));
                assert!(u >= v - 1e-9, "alpha {alpha} b {b:?}: bound {u} below the exact value {v}");
                assert!(u <= 10.0 + 1e-9, "{u}");
                // Labelling now is exact, so the bound is at least that.
                assert!(u >= 10.0 * b.iter().copied().fold(0.0, f64::max) - 1e-9);
            }
            // Informative: below r_c at the prior, and the dearer the readings the lower.
            assert!(bound.value(&beliefs[0]) < 10.0 - 1e-6, "alpha {alpha}");
        }
        let cheap = penalized_bound(&penalized(&setup, 0.05)).unwrap().value(&beliefs[0]);
        let dear = penalized_bound(&penalized(&setup, 4.0)).unwrap().value(&beliefs[0]);
        assert!(dear < cheap, "{dear} vs {cheap}");
    }

    #[test]
    fn the_grid_is_built_once_for_the_same_readings() {
        let setup = setup();
        let (a, b) = (penalized(&setup, 0.4), penalized(&setup, 1.5));
        let (ga, gb) = (penalized_bound(&a).unwrap(), penalized_bound(&b).unwrap());
        // The levels differ (r_c / c), so do the grids; the same model twice shares one.
        assert!(!Arc::ptr_eq(&ga.grid, &gb.grid));
        assert!(Arc::ptr_eq(&ga.grid, &penalized_bound(&a).unwrap().grid));
        // Another work budget is another grid; the same one is the cached grid.
        let coarse = penalized_bound_within(&a, 1e3).unwrap();
        assert!(!Arc::ptr_eq(&ga.grid, &coarse.grid));
        assert!(Arc::ptr_eq(&coarse.grid, &penalized_bound_within(&a, 1e3).unwrap().grid));
    }

    /// POMDP [2]'s solve starts from the open-loop plan: with readings cheap enough to pay, its
    /// L(b0) is well above labelling at once (r_c / 3 on three classes) and below its U(b0), which
    /// is below r_c, and the guarded policy reads in the budgeted world.
    #[test]
    fn the_penalized_solve_reads_when_readings_pay() {
        let setup = setup();
        let model = penalized(&setup, 0.05);
        let p = SolveParams { iterations: 2, particles: 8, horizon: 10, seed: 3, bound_work: 1e4 };
        let (mut guarded, _, (lower, upper)) = solve_penalized(model, &p).unwrap();
        assert!(lower > 10.0 / 3.0 + 0.5, "L(b0) {lower}");
        assert!(upper < 10.0 && lower <= upper + 1e-9, "{lower} {upper}");
        // In the budgeted world the guard labels where a planned move does not fit the distance
        // budget (the model penalises no travel here); the policy still reads in most episodes.
        let s = scenario(&setup);
        let mut rng = pomdp_core::rng::stream(7, 0);
        let reads = (0..20)
            .filter(|_| {
                let episode = pomdp_core::sim::record_episode(&s.model, &mut guarded, 20, &mut rng).unwrap();
                episode.steps.iter().any(|st| matches!(st.action, Act::Observe(_)))
            })
            .count();
        assert!(reads >= 10, "{reads} of 20 episodes read");
    }
}
