//! The evaluation harness: build a scenario (data, features, observation model, budgets, the planning
//! model and the world of held-out instances), run policies on every test instance, and summarise.

use std::collections::BTreeMap;
use std::sync::Arc;
use std::time::Instant;

use datasets::Dataset;
use datasets::features::{Pipeline, PipelineConfig};
use mcvi_solver::{BaseController, BeliefBound, GraphController, MixedBackend, SolverParams, WithBase};
use pomdp_core::sim::{self, EvalSettings};
use pomdp_core::{Generative, Policy};
use rand::{Rng, RngExt};
use resource_constraints::{Budgeted, BudgetedState, CostPenalized, Mode, Resource};
use serde::Serialize;

use crate::Result;
use crate::baselines::{Guarded, RcBase, RcModel};
use crate::costs::{Consumption, PaperCosts};
use crate::model::{Obs, ObservationModel, ObserveSpec, RecognitionModel, Repeat};
use crate::world::{InstanceWorld, WorldInstance, WorldState};

/// The budgeted world of held-out instances.
pub type RcWorld = Budgeted<InstanceWorld, PaperCosts>;
pub use crate::baselines::PenalizedModel;

/// Data, features and observation model, fitted on the training part only.
#[derive(Debug, Clone)]
pub struct RecognitionSetup {
    /// The data set with features reduced (scaled, PCA) by the pipeline fitted on the training part.
    pub reduced: Arc<Dataset>,
    /// Training and test sample indices.
    pub split: datasets::Split,
    /// The observe actions.
    pub specs: Vec<ObserveSpec>,
    /// The learned observation model.
    pub observations: Arc<ObservationModel>,
    /// The histograms' additive smoothing.
    pub smoothing: f64,
}

impl RecognitionSetup {
    /// Split `raw` (stratified by class and view), fit the feature pipeline on the training part, and
    /// learn the histograms; observe actions are every (sensor, feature) pair with the pipeline's
    /// quantizer, named `sensor/fN`.
    ///
    /// # Errors
    /// From the data set, the pipeline and [`ObservationModel::learn`].
    pub fn fit<R: Rng + ?Sized>(
        raw: &Dataset,
        config: &PipelineConfig,
        test_fraction: f64,
        smoothing: f64,
        rng: &mut R,
    ) -> Result<Self> {
        let split = raw.split(test_fraction, rng)?;
        let pipeline = Pipeline::fit(raw, &split.train, config)?;
        let reduced = pipeline.reduce_dataset(raw)?;
        let mut specs = Vec::new();
        for (s, sensor) in raw.sensors().iter().enumerate() {
            for f in 0..pipeline.n_features(s)? {
                specs.push(ObserveSpec {
                    name: format!("{}/f{f}", sensor.name),
                    sensor: s,
                    feature: f,
                    quantizer: pipeline.quantizer(s, f)?.clone(),
                });
            }
        }
        Self::with_specs(Arc::new(reduced), split, specs, smoothing)
    }

    /// A setup over already reduced data with given observe actions.
    ///
    /// # Errors
    /// From [`ObservationModel::learn`].
    pub fn with_specs(
        reduced: Arc<Dataset>,
        split: datasets::Split,
        specs: Vec<ObserveSpec>,
        smoothing: f64,
    ) -> Result<Self> {
        let observations = Arc::new(ObservationModel::learn(&reduced, &split.train, specs.clone(), smoothing)?);
        Ok(RecognitionSetup { reduced, split, specs, observations, smoothing })
    }

    /// Validation folds of the training part, for choosing among methods without the optimism of
    /// in-sample data: the training samples are dealt into `folds` parts (whole groups at a time,
    /// shuffled within each class), and fold `f` is a setup whose histograms are learned on the other
    /// parts, with `instances` instances assembled from part `f`.
    ///
    /// # Errors
    /// [`crate::Error::Invalid`] for fewer than 2 folds; from [`RecognitionSetup::with_specs`] and
    /// [`RecognitionSetup::instances`] (a part lacking a class at some view).
    pub fn validation_folds<R: Rng + ?Sized>(
        &self,
        folds: usize,
        instances: usize,
        rng: &mut R,
    ) -> Result<Vec<(RecognitionSetup, Vec<WorldInstance>)>> {
        if folds < 2 {
            return Err(crate::Error::invalid("folds", format!("need at least 2, got {folds}")));
        }
        group_folds(self.reduced.samples(), &self.split.train, folds, rng)
            .into_iter()
            .map(|(valid, fit)| {
                let setup = Self::with_specs(
                    Arc::clone(&self.reduced),
                    datasets::Split { train: fit, test: valid.clone() },
                    self.specs.clone(),
                    self.smoothing,
                )?;
                let inst = setup.instances(&valid, instances, rng)?;
                Ok((setup, inst))
            })
            .collect()
    }

    /// `n` instances assembled from `part` as in Sec. 4.1 (one sample of the class per view, a random
    /// initial view).
    ///
    /// # Errors
    /// From `Dataset::assemble_instances` (a class and view with no sample in `part`).
    pub fn instances<R: Rng + ?Sized>(&self, part: &[usize], n: usize, rng: &mut R) -> Result<Vec<WorldInstance>> {
        Ok(self
            .reduced
            .assemble_instances(part, n, rng)?
            .into_iter()
            .map(|i| WorldInstance { class: i.class, initial_view: i.initial_view, samples: i.samples })
            .collect())
    }
}

/// A budget: the resource and how actions consume it.
#[derive(Debug, Clone)]
pub struct Budget {
    /// The resource (name, unit, budget).
    pub resource: Resource,
    /// How actions consume it.
    pub consumption: Consumption,
}

/// The rewards of Sec. 4.1: r_c = 10 for a correct classification, r_p = -5 for depleting a budget.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rewards {
    /// r_c.
    pub correct: f64,
    /// r_p.
    pub penalty: f64,
}

impl Default for Rewards {
    fn default() -> Self {
        Rewards { correct: 10.0, penalty: -5.0 }
    }
}

/// Everything one row of a table needs: the planning model and the world of test instances.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The base recognition model.
    pub base: RecognitionModel,
    /// The budgeted planning model POMDP-RC.
    pub model: RcModel,
    /// The budgeted world of test instances.
    pub world: RcWorld,
    /// One start state per test instance.
    pub starts: Vec<BudgetedState<WorldState>>,
    /// The budgeted world of training instances (for tuning baselines without touching the test set).
    pub tuning_world: RcWorld,
    /// Its start states.
    pub tuning_starts: Vec<BudgetedState<WorldState>>,
    /// The sensor names (for the observation counts).
    pub sensor_names: Vec<String>,
    /// The budgets.
    pub budgets: Vec<Budget>,
    /// The rewards.
    pub rewards: Rewards,
}

impl Scenario {
    /// Build a scenario.
    ///
    /// # Errors
    /// From the model, the world and the budget wrapper constructors.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        setup: &RecognitionSetup,
        budgets: Vec<Budget>,
        rewards: Rewards,
        repeat: Repeat,
        moves: bool,
        test: Vec<WorldInstance>,
        tuning: Vec<WorldInstance>,
        mode: Mode,
    ) -> Result<Self> {
        let base = RecognitionModel::new(Arc::clone(&setup.observations), rewards.correct, repeat, moves)?;
        let resources: Vec<Resource> = budgets.iter().map(|b| b.resource.clone()).collect();
        let costs = PaperCosts::new(&setup.specs, budgets.iter().map(|b| b.consumption.clone()).collect())?;
        let model = Budgeted::new(base.clone(), resources.clone(), costs.clone(), rewards.penalty)?.with_mode(mode);
        let world_of = |instances: Vec<WorldInstance>| -> Result<(RcWorld, Vec<BudgetedState<WorldState>>)> {
            let inner = InstanceWorld::new(
                Arc::clone(&setup.reduced),
                setup.specs.clone(),
                pomdp_core::Pomdp::actions(&base).to_vec(),
                instances,
                rewards.correct,
                repeat,
            )?;
            let starts = inner.starts();
            let world = Budgeted::new(inner, resources.clone(), costs.clone(), rewards.penalty)?;
            let starts = starts.into_iter().map(|s| world.start(s)).collect();
            Ok((world, starts))
        };
        let (world, starts) = world_of(test)?;
        let (tuning_world, tuning_starts) = world_of(tuning)?;
        Ok(Scenario {
            base,
            model,
            world,
            starts,
            tuning_world,
            tuning_starts,
            sensor_names: setup.reduced.sensors().iter().map(|s| s.name.clone()).collect(),
            budgets,
            rewards,
        })
    }

    /// The cost-penalised model of eq. (4) with weights `alpha` (one per budget).
    ///
    /// # Errors
    /// From `CostPenalized::new` (a negative or non-finite weight, the wrong number of weights).
    pub fn penalized(&self, alpha: Vec<f64>) -> Result<PenalizedModel> {
        Ok(CostPenalized::new(self.base.clone(), alpha, self.model.cost_function().clone())?)
    }
}

/// One row of a results table.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Row {
    /// `table2`, ..., or a descriptive name.
    pub experiment: String,
    /// The scene (`S1`, ...) or setting.
    pub scene: String,
    /// The paper's row label.
    pub method: String,
    /// Recognition accuracy on the test instances, in [0, 1].
    pub accuracy: f64,
    /// Half-width of its 95% interval (normal approximation).
    pub accuracy_ci95: f64,
    /// Mean remaining budget per resource when the episode ended.
    pub remaining: BTreeMap<String, f64>,
    /// Mean readings per sensor.
    pub observations: BTreeMap<String, f64>,
    /// Mean episode length (actions).
    pub steps: f64,
    /// Fraction of episodes that ended by depleting a budget.
    pub depleted: f64,
    /// The test instances evaluated.
    pub episodes: usize,
    /// Solve time in seconds, for planned policies.
    pub solve_s: Option<f64>,
    /// The solver's lower bound L(b0) in the planning model, for planned policies.
    pub lower_bound: Option<f64>,
    /// The solver's upper bound U(b0) in the planning model (admissible where the note says so).
    pub upper_bound: Option<f64>,
    /// How the method was configured, where that needs saying.
    pub note: Option<String>,
}

/// Run `policy` (planned on the budgeted model) on every test instance of the scenario.
///
/// # Errors
/// [`crate::Error::Core`] naming the first episode that failed.
pub fn evaluate<P>(scenario: &Scenario, policy: &P, seed: u64) -> Result<Outcomes>
where
    P: Policy<RcModel> + Clone + Send + Sync,
{
    evaluate_on(scenario, &scenario.world, &scenario.starts, policy, seed)
}

/// Run `policy` on the training instances of the scenario (for tuning).
///
/// # Errors
/// As [`evaluate`].
pub fn evaluate_tuning<P>(scenario: &Scenario, policy: &P, seed: u64) -> Result<Outcomes>
where
    P: Policy<RcModel> + Clone + Send + Sync,
{
    evaluate_on(scenario, &scenario.tuning_world, &scenario.tuning_starts, policy, seed)
}

fn evaluate_on<P>(
    scenario: &Scenario,
    world: &RcWorld,
    starts: &[BudgetedState<WorldState>],
    policy: &P,
    seed: u64,
) -> Result<Outcomes>
where
    P: Policy<RcModel> + Clone + Send + Sync,
{
    let settings = EvalSettings { episodes: starts.len(), max_steps: 1000, seed };
    let inner = world.inner();
    let outcomes = sim::simulate_starts_in(world, &scenario.model, policy, starts, &settings, |_, out| {
        let s = &out.final_state;
        Outcome {
            correct: s.inner().visible.label == Some(inner.class_of(s.inner())),
            depleted: s.is_depleted(),
            remaining: s.remaining().to_vec(),
            per_sensor: s.inner().per_sensor.clone(),
            steps: out.steps,
        }
    })?;
    Ok(Outcomes { outcomes })
}

/// What one test episode produced.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// Whether the classification was correct.
    pub correct: bool,
    /// Whether a budget was depleted.
    pub depleted: bool,
    /// The remaining budgets at the end.
    pub remaining: Vec<f64>,
    /// Readings per sensor.
    pub per_sensor: Vec<u32>,
    /// Actions taken.
    pub steps: usize,
}

/// The outcomes of a policy on a set of instances.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcomes {
    /// One per instance, in order.
    pub outcomes: Vec<Outcome>,
}

impl Outcomes {
    /// The fraction classified correctly.
    pub fn accuracy(&self) -> f64 {
        self.outcomes.iter().filter(|o| o.correct).count() as f64 / self.outcomes.len().max(1) as f64
    }

    /// Summarise as a table row.
    pub fn row(&self, scenario: &Scenario, experiment: &str, scene: &str, method: &str, solve_s: Option<f64>) -> Row {
        let n = self.outcomes.len().max(1) as f64;
        let acc = self.accuracy();
        let mut remaining = BTreeMap::new();
        for (i, b) in scenario.budgets.iter().enumerate() {
            remaining
                .insert(b.resource.name().to_string(), self.outcomes.iter().map(|o| o.remaining[i]).sum::<f64>() / n);
        }
        let mut observations = BTreeMap::new();
        for (s, name) in scenario.sensor_names.iter().enumerate() {
            observations
                .insert(name.clone(), self.outcomes.iter().map(|o| f64::from(o.per_sensor[s])).sum::<f64>() / n);
        }
        Row {
            experiment: experiment.to_string(),
            scene: scene.to_string(),
            method: method.to_string(),
            accuracy: acc,
            accuracy_ci95: 1.96 * (acc * (1.0 - acc) / n).sqrt(),
            remaining,
            observations,
            steps: self.outcomes.iter().map(|o| o.steps as f64).sum::<f64>() / n,
            depleted: self.outcomes.iter().filter(|o| o.depleted).count() as f64 / n,
            episodes: self.outcomes.len(),
            solve_s,
            lower_bound: None,
            upper_bound: None,
            note: None,
        }
    }
}

/// Settings of the MCVI solves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolveSettings {
    /// Trials (belief-tree descents with backups).
    pub iterations: usize,
    /// Samples per action per backup (N).
    pub particles: usize,
    /// Simulation length L.
    pub horizon: usize,
    /// The seed.
    pub seed: u64,
}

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
type PlanningObs = <RcPlanning as pomdp_core::Pomdp>::Observation;
type PlanningVisible = <RcPlanning as pomdp_core::MixedObservable>::Visible;

/// The admissible upper bound of POMDP-RC's value at a belief ([`mcvi_solver::bounds`]): with n
/// readings left (what the budgets other than distance allow, [`readings_left`]), no policy labels
/// right more often than the Bhattacharyya bound over the n most separating readings of the
/// observation model allows (each (view, observe action) once under [`crate::model::Repeat::SameValue`],
/// the sharpest n times under fresh draws); with none left, r_c times the largest posterior. It relaxes
/// the distance budget, so the search and its backups tighten it where travel binds.
///
/// # Errors
/// From [`mcvi_solver::bounds::ReadingsBound::new`] (never for a learnt observation model).
pub fn recognition_bound(model: &RcModel) -> Result<mcvi_solver::bounds::ReadingsBound> {
    let rec = model.inner();
    let obs = rec.observation_model();
    let mut readings = Vec::with_capacity(obs.n_views() * obs.specs().len());
    for view in 0..obs.n_views() {
        for k in 0..obs.specs().len() {
            readings.push((0..obs.n_classes()).map(|c| obs.row(k, view, c).to_vec()).collect());
        }
    }
    let distinct = rec.repeat() == crate::model::Repeat::SameValue;
    Ok(mcvi_solver::bounds::ReadingsBound::new(rec.reward_correct(), obs.n_classes(), &readings, distinct)?)
}

/// How many more readings the budgets other than distance allow (the fewest over those resources of
/// remaining / cheapest reading).
pub fn readings_left(model: &RcModel, remaining: &[f64]) -> u32 {
    let specs = model.inner().observation_model().specs().len();
    let mut cheapest = vec![f64::INFINITY; remaining.len()];
    let mut cost = Vec::new();
    for k in 0..specs {
        cost.clear();
        model.cost_function().at(0, &crate::model::Act::Observe(k), &mut cost);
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

fn params(s: &SolveSettings) -> SolverParams {
    SolverParams::new().iterations(s.iterations).time_limit(None).particles(s.particles).horizon(s.horizon).seed(s.seed)
}

/// The state type of the budgeted planning model, for bounds.
pub type RcState = <RcModel as pomdp_core::Pomdp>::State;

/// Draw a start state of the planning model (for tests and examples).
pub fn sample_start<R: Rng + ?Sized>(scenario: &Scenario, rng: &mut R) -> RcState {
    scenario.model.initial_state(rng)
}

/// Validation folds of `part` by capture group: the groups of each class (in order of first
/// appearance) are shuffled with `rng` (Fisher-Yates) and dealt to the `folds` folds in turn. Returns
/// per fold `(held-out samples, the other folds' samples)`, each in the order of `part`.
pub(crate) fn group_folds<R: Rng + ?Sized>(
    samples: &[datasets::Sample],
    part: &[usize],
    folds: usize,
    rng: &mut R,
) -> Vec<(Vec<usize>, Vec<usize>)> {
    let mut groups: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
    for &i in part {
        let list = groups.entry(samples[i].class).or_default();
        if !list.contains(&samples[i].group) {
            list.push(samples[i].group);
        }
    }
    let mut fold_of = std::collections::HashMap::new();
    for list in groups.values_mut() {
        for i in (1..list.len()).rev() {
            list.swap(i, rng.random_range(0..=i));
        }
        for (j, &g) in list.iter().enumerate() {
            fold_of.insert(g, j % folds);
        }
    }
    (0..folds).map(|f| part.iter().partition(|&&i| fold_of[&samples[i].group] == f)).collect()
}
