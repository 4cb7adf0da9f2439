//! The budgeted POMDP-DC, its scenarios of test instances, and evaluation.

use super::*;
use crate::Result;
use datasets::{Dataset, Instance};
use discriminative::argmax;
use pomdp_core::sim::EvalParams;
use pomdp_core::{Policy, Pomdp};
use resource_constraints::{ActionCosts, Budgeted, BudgetedState, Mode, Resource};
use std::sync::Arc;

/// The budgeted planning model: POMDP-DC with a budget on the number of observations.
pub type DcRcModel = Budgeted<DcModel, ActionCosts>;
/// The budgeted world of held-out instances.
pub type DcRcWorld = Budgeted<DcWorld, ActionCosts>;

/// The observation costs of a model's actions: `|G|` for an observe action of group `G` (the
/// resources of a meta-observation aggregated, Sec. 3.2), 0 for classify.
pub fn observation_costs(groups: &[Vec<usize>]) -> Vec<Vec<f64>> {
    let mut t: Vec<Vec<f64>> = groups.iter().map(|g| vec![g.len() as f64]).collect();
    t.push(vec![0.0]);
    t
}

/// Wrap a model (or a world with the same actions) with a budget of `observations` readings.
/// The planning model is masked (actions that do not fit are not offered, so the solver never
/// explores them); the world keeps the paper's penalty form, so a policy that overspends is refused
/// and counted as depleted.
///
/// # Errors
/// From the budget wrapper.
pub fn budgeted<M: Pomdp<Action = DcAct>>(
    inner: M,
    groups: &[Vec<usize>],
    observations: u64,
    masking: bool,
) -> Result<Budgeted<M, ActionCosts>> {
    let resource = Resource::integer("observations", "count", observations)?;
    let rc = Budgeted::with_table(inner, vec![resource], observation_costs(groups), -5.0)?;
    Ok(rc.with_mode(if masking { Mode::Masking } else { Mode::Penalty }))
}

/// A POMDP-DC scenario: the budgeted planning model and the budgeted world of test instances.
#[derive(Debug, Clone)]
pub struct DcScenario {
    /// The budgeted planning model.
    pub model: DcRcModel,
    /// The budgeted world.
    pub world: DcRcWorld,
    /// One start per test instance.
    pub starts: Vec<BudgetedState<DcWorldState>>,
}

impl DcScenario {
    /// Budget `model` and a world of `test` instances with `observations` readings.
    ///
    /// # Errors
    /// From [`DcWorld::new`] and [`budgeted`].
    pub fn new(model: DcModel, data: Arc<Dataset>, test: Vec<Instance>, observations: u64) -> Result<Self> {
        let world = DcWorld::new(&model, data, test)?;
        let groups = model.groups.clone();
        let starts_inner: Vec<DcWorldState> = (0..world.instances.len()).map(|i| world.start(i)).collect();
        let world = budgeted(world, &groups, observations, false)?;
        let starts = starts_inner.into_iter().map(|s| world.start(s)).collect();
        Ok(DcScenario { model: budgeted(model, &groups, observations, true)?, world, starts })
    }

    /// The inner planning model.
    pub fn dc(&self) -> &DcModel {
        self.model.inner()
    }
}

/// What one test episode of a POMDP-DC policy produced.
#[derive(Debug, Clone, PartialEq)]
pub struct DcOutcome {
    /// Whether the recognised label was the class.
    pub correct: bool,
    /// Whether the budget was overspent (the world refused an action).
    pub depleted: bool,
    /// Channels read.
    pub channels: usize,
    /// Readings of the budget left.
    pub remaining: f64,
    /// Actions taken.
    pub steps: usize,
    /// After each observe action: the channels read so far and whether the fused scores of the real
    /// vectors read so far recognise the class (for accuracy against the number of features, Fig. 8).
    pub progress: Vec<(usize, bool)>,
    /// The observe actions taken, in order.
    pub taken: Vec<usize>,
}

/// Run `policy` (planned on the scenario's model) on every test instance.
///
/// # Errors
/// [`crate::Error::Core`] naming the first episode that failed.
pub fn evaluate<P>(scenario: &DcScenario, policy: &P, seed: u64) -> Result<Vec<DcOutcome>>
where
    P: Policy<DcRcModel> + Clone + Send + Sync,
{
    let settings = EvalParams { episodes: scenario.starts.len(), max_steps: 1000, seed }.check()?;
    let world = scenario.world.inner();
    let out = pomdp_core::sim::simulate_starts_in(
        &scenario.world,
        &scenario.model,
        policy,
        &scenario.starts,
        &settings,
        |_, out| {
            let s = out.final_state.inner();
            let class = world.class_of(s);
            let mut progress = Vec::new();
            let mut read = 0;
            for (j, &a) in s.visible.taken.iter().enumerate() {
                read += world.groups[a as usize].len();
                let ok = world.real_scores(s.instance, &s.visible, j + 1).map(|sc| argmax(&sc) == class);
                progress.push((read, ok.unwrap_or(false)));
            }
            DcOutcome {
                correct: s.visible.label == Some(class),
                depleted: out.final_state.is_depleted(),
                channels: s.visible.seen.len(),
                remaining: out.final_state.remaining()[0],
                steps: out.steps,
                progress,
                taken: s.visible.taken.iter().map(|&a| a as usize).collect(),
            }
        },
    )?;
    Ok(out)
}
