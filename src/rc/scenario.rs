//! Scenarios: data, features and observation model fitted on the training part, budgets, the
//! planning model POMDP-RC and the worlds of held-out and tuning instances; evaluation on them.

use crate::Result;
use crate::rc::RcModel;
use crate::rc::{Consumption, PaperCosts};
use crate::rc::{InstanceWorld, WorldInstance, WorldState};
use crate::rc::{ObservationModel, ObserveSpec, RecognitionModel, Repeat};
use datasets::Dataset;
use datasets::features::{Pipeline, PipelineSpec};
use pomdp_core::Policy;
use pomdp_core::sim::{self, EvalParams};
use rand::Rng;
use resource_constraints::{Budgeted, BudgetedState, CostPenalized, Mode, Resource};
use std::collections::BTreeMap;
use std::sync::Arc;

use super::*;
use crate::report::*;

/// The validation folds the POMDP-RC experiments choose rules and bases on
/// ([`RecognitionSetup::validation_folds`]) where the training part allows that many
/// ([`RecognitionSetup::fold_count`]). With k folds each fold's histograms are learned from
/// (k - 1) / k of the training part, so the more folds, the closer the fold models are to the model
/// the test instances run on, and the more the folds' ranking of rules is the test's.
pub const VALIDATION_FOLDS: usize = 5;

/// The fewest validation folds: [`RecognitionSetup::fit`] leaves enough of every (class, view) cell
/// in the training part for this many, and a training part that cannot give them is an error.
pub const MIN_VALIDATION_FOLDS: usize = 2;

/// The budgeted world of held-out instances.
pub type RcWorld = Budgeted<InstanceWorld, PaperCosts>;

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
    /// Split `raw` with [`Dataset::stratified_split`], leaving enough of every (class, view) cell
    /// in the training part for [`MIN_VALIDATION_FOLDS`] validation folds; fit the feature pipeline on
    /// the training part, and learn the histograms. Observe actions are every (sensor, feature)
    /// pair with the pipeline's quantizer, named `sensor/fN`.
    ///
    /// # Errors
    /// [`crate::Error::Data`] with [`datasets::Error::TooFewInCell`] when some cell has too few
    /// samples for the test part, the training part and the folds (naming the class, the view bin,
    /// the part and the remedy), or [`datasets::Error::OneClass`]; from the pipeline and
    /// [`ObservationModel::learn`].
    pub fn fit<R: Rng + ?Sized>(
        raw: &Dataset,
        config: &PipelineSpec,
        test_fraction: f64,
        smoothing: f64,
        rng: &mut R,
    ) -> Result<Self> {
        let split = raw.stratified_split(test_fraction, MIN_VALIDATION_FOLDS, rng)?;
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

    /// The most validation folds, at most `wanted` and at least [`MIN_VALIDATION_FOLDS`], whose
    /// every fold keeps every (class, view) cell of the training part in both its parts
    /// ([`Dataset::check_folds`]); [`MIN_VALIDATION_FOLDS`] when none does (and
    /// [`RecognitionSetup::validation_folds`] then says which cell is short).
    pub fn fold_count(&self, wanted: usize) -> usize {
        (MIN_VALIDATION_FOLDS + 1..=wanted)
            .rev()
            .find(|&k| self.reduced.check_folds(&self.split.train, k).is_ok())
            .unwrap_or(MIN_VALIDATION_FOLDS)
    }

    /// Validation folds of the training part, for choosing among methods without the optimism of
    /// in-sample data: [`Dataset::stratified_folds`] deals the training groups into `folds` parts
    /// keeping every (class, view) cell in each, and fold `f` is a setup whose histograms are
    /// learned on the other parts, with `instances` instances assembled from part `f`.
    ///
    /// # Errors
    /// [`crate::Error::Data`] for fewer than 2 folds or a cell of the training part with fewer
    /// than `folds` samples ([`datasets::Error::TooFewInCell`]); from
    /// [`RecognitionSetup::with_specs`] and [`RecognitionSetup::instances`].
    pub fn validation_folds<R: Rng + ?Sized>(
        &self,
        folds: usize,
        instances: usize,
        rng: &mut R,
    ) -> Result<Vec<(RecognitionSetup, Vec<WorldInstance>)>> {
        self.reduced
            .stratified_folds(&self.split.train, folds, rng)?
            .into_iter()
            .map(|datasets::Fold { valid, fit }| {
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

/// Builds a [`Scenario`] with named settings ([`Scenario::builder`]). Unset settings take the
/// paper's: the rewards of Sec. 4.1, readings of a view return the same value
/// ([`Repeat::SameValue`]), the platform moves between views, and the budget wrapper penalises
/// depletion ([`Mode::Penalty`]).
#[derive(Debug, Clone)]
pub struct ScenarioBuilder<'a> {
    setup: &'a RecognitionSetup,
    budgets: Vec<Budget>,
    rewards: Rewards,
    repeat: Repeat,
    moves: bool,
    test: Vec<WorldInstance>,
    tuning: Vec<WorldInstance>,
    mode: Mode,
}

impl ScenarioBuilder<'_> {
    /// The budgets, one per resource.
    pub fn budgets(mut self, budgets: Vec<Budget>) -> Self {
        self.budgets = budgets;
        self
    }

    /// The rewards r_c and r_p.
    pub fn rewards(mut self, rewards: Rewards) -> Self {
        self.rewards = rewards;
        self
    }

    /// What a repeated reading returns.
    pub fn repeat(mut self, repeat: Repeat) -> Self {
        self.repeat = repeat;
        self
    }

    /// The platform stays at its initial view: no move actions (Table 5's quantizers).
    pub fn fixed_view(mut self) -> Self {
        self.moves = false;
        self
    }

    /// The held-out test instances.
    pub fn test(mut self, test: Vec<WorldInstance>) -> Self {
        self.test = test;
        self
    }

    /// The training instances for tuning baselines.
    pub fn tuning(mut self, tuning: Vec<WorldInstance>) -> Self {
        self.tuning = tuning;
        self
    }

    /// How the budget wrapper treats an action that does not fit.
    pub fn mode(mut self, mode: Mode) -> Self {
        self.mode = mode;
        self
    }

    /// The scenario.
    ///
    /// # Errors
    /// From the model, the world and the budget wrapper constructors.
    pub fn build(self) -> Result<Scenario> {
        let ScenarioBuilder { setup, budgets, rewards, repeat, moves, test, tuning, mode } = self;

        let base = RecognitionModel::new(Arc::clone(&setup.observations), rewards.correct, repeat, moves)?;
        let resources: Vec<Resource> = budgets.iter().map(|b| b.resource.clone()).collect();
        let costs = PaperCosts::new(&setup.specs, budgets.iter().map(|b| b.consumption.clone()).collect())?;
        let model = Budgeted::new(base.clone(), resources.clone(), costs.clone(), rewards.penalty)?.with_mode(mode);
        let labeller = Arc::new(base.clone());
        let world_of = |instances: Vec<WorldInstance>| -> Result<(RcWorld, Vec<BudgetedState<WorldState>>)> {
            let inner = InstanceWorld::new(
                Arc::clone(&setup.reduced),
                setup.specs.clone(),
                pomdp_core::Pomdp::actions(&base).to_vec(),
                instances,
                rewards.correct,
                repeat,
            )?
            .with_labeller(Arc::clone(&labeller));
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
}

impl Scenario {
    /// A builder over `setup`'s data and observation model.
    pub fn builder(setup: &RecognitionSetup) -> ScenarioBuilder<'_> {
        ScenarioBuilder {
            setup,
            budgets: Vec::new(),
            rewards: Rewards::default(),
            repeat: Repeat::SameValue,
            moves: true,
            test: Vec::new(),
            tuning: Vec::new(),
            mode: Mode::Penalty,
        }
    }

    /// The cost-penalised model of eq. (4) with weights `alpha` (one per budget), over the base model
    /// with the MAP label ([`RecognitionModel::with_map_label`]: one classify action naming the
    /// posterior's most likely class, which is what [`crate::rc::Guarded`] labels anyway).
    ///
    /// # Errors
    /// From `CostPenalized::new` (a negative or non-finite weight, the wrong number of weights).
    pub fn penalized(&self, alpha: Vec<f64>) -> Result<PenalizedModel> {
        Ok(CostPenalized::new(self.base.clone().with_map_label(), alpha, self.model.cost_function().clone())?)
    }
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

pub(crate) fn evaluate_on<P>(
    scenario: &Scenario,
    world: &RcWorld,
    starts: &[BudgetedState<WorldState>],
    policy: &P,
    seed: u64,
) -> Result<Outcomes>
where
    P: Policy<RcModel> + Clone + Send + Sync,
{
    let settings = EvalParams { episodes: starts.len(), max_steps: 1000, seed }.check()?;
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
            vs_best_greedy: None,
            note: None,
        }
    }
}
