//! Per-episode accounting of resource use, and its summary over many episodes (Table 4 of the paper
//! reports the average remaining memory and distance).

use std::fmt;

use pomdp_core::sim::{EpisodeOutcome, EvalPlan, mean_ci95, simulate_many};
use pomdp_core::{Generative, Policy};

use crate::budgeted::{Budgeted, BudgetedState, Status};
use crate::costs::Costs;
use crate::{Error, Result};

/// What one episode used.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct EpisodeUsage {
    /// Per resource: the sum of the costs of the executed actions.
    pub consumed: Vec<f64>,
    /// Per resource: the remaining budget at the end.
    pub remaining: Vec<f64>,
    /// How the episode ended as far as budgets go.
    pub status: Status,
    /// Σ_t γ^t r_t.
    pub discounted_return: f64,
    /// The number of actions taken.
    pub steps: usize,
    /// Whether a terminal state was reached (otherwise the step limit ended the episode).
    pub terminated: bool,
}

impl EpisodeUsage {
    /// The usage of an episode from its outcome.
    pub fn from_outcome<S>(outcome: &EpisodeOutcome<BudgetedState<S>>) -> Self {
        let last = &outcome.final_state;
        EpisodeUsage {
            consumed: last.consumed().to_vec(),
            remaining: last.remaining().to_vec(),
            status: last.status(),
            discounted_return: outcome.discounted_return,
            steps: outcome.steps,
            terminated: outcome.terminated,
        }
    }
}

/// Resource use summarised over many episodes.
///
/// With the `serde` feature it is written field by field (to keep a table of runs, say):
///
/// ```
/// # #[cfg(feature = "serde")] {
/// use pomdp_core::{FiniteModel, policy::RandomPolicy, sim::EvalParams};
/// use resource_constraints::{Budgeted, Resource, UsageReport, evaluate_usage};
/// let m = FiniteModel::from_dense(&[vec![vec![1.0]]], &[vec![vec![1.0]]], &[vec![0.0]], vec![1.0], 1.0).unwrap();
/// let rc = Budgeted::with_table(m, vec![Resource::integer("n", "count", 2).unwrap()], vec![vec![1.0]], -5.0).unwrap();
/// let report = evaluate_usage(&rc, &RandomPolicy, &EvalParams { episodes: 3, max_steps: 10, seed: 0 }.check().unwrap()).unwrap();
/// let json = serde_json::to_string(&report).unwrap();
/// assert_eq!(serde_json::from_str::<UsageReport>(&json).unwrap(), report);
/// # }
/// ```
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct UsageReport {
    /// The number of episodes.
    pub episodes: usize,
    /// `(name, unit)` per resource.
    pub resources: Vec<(String, String)>,
    /// The budgets beta_i.
    pub budgets: Vec<f64>,
    /// Mean consumption per resource.
    pub mean_consumed: Vec<f64>,
    /// Mean remaining budget per resource at the end of an episode.
    pub mean_remaining: Vec<f64>,
    /// The fraction of episodes refused for exceeding a budget (any resource).
    pub depleted_fraction: f64,
    /// Per resource, the fraction of episodes refused for exceeding that resource's budget.
    pub depleted_by_resource: Vec<f64>,
    /// The fraction of episodes ended by an invalid cost vector (should be zero).
    pub invalid_cost_fraction: f64,
    /// The fraction of episodes cut by the step limit.
    pub unfinished_fraction: f64,
    /// The mean discounted return.
    pub mean_return: f64,
    /// Half-width of its 95% confidence interval.
    pub return_ci95: f64,
    /// The mean number of steps.
    pub mean_steps: f64,
}

impl UsageReport {
    /// Summarise episodes of `model`.
    ///
    /// # Errors
    /// [`Error::Core`] with an invalid-setting error for an empty list.
    pub fn from_episodes<M, C>(model: &Budgeted<M, C>, episodes: &[EpisodeUsage]) -> Result<Self>
    where
        M: pomdp_core::Pomdp,
        C: Costs<M>,
    {
        let n = episodes.len();
        if n == 0 {
            return Err(Error::Core(pomdp_core::Error::InvalidSetting {
                name: "episodes",
                value: "0".into(),
                reason: "need at least one episode",
            }));
        }
        let k = model.resources().len();
        let nf = n as f64;
        let mean_of = |f: &dyn Fn(&EpisodeUsage) -> &[f64]| -> Vec<f64> {
            (0..k).map(|i| episodes.iter().map(|e| f(e)[i]).sum::<f64>() / nf).collect()
        };
        let fraction = |f: &dyn Fn(&EpisodeUsage) -> bool| episodes.iter().filter(|e| f(e)).count() as f64 / nf;
        let returns: Vec<f64> = episodes.iter().map(|e| e.discounted_return).collect();
        let (mean_return, _, return_ci95) = mean_ci95(&returns);
        Ok(UsageReport {
            episodes: n,
            resources: model.resources().iter().map(|r| (r.name().to_string(), r.unit().to_string())).collect(),
            budgets: model.resources().iter().map(|r| r.budget()).collect(),
            mean_consumed: mean_of(&|e| &e.consumed),
            mean_remaining: mean_of(&|e| &e.remaining),
            depleted_fraction: fraction(&|e| matches!(e.status, Status::Depleted { .. })),
            depleted_by_resource: (0..k).map(|i| fraction(&|e| e.status == Status::Depleted { resource: i })).collect(),
            invalid_cost_fraction: fraction(&|e| e.status == Status::InvalidCost),
            unfinished_fraction: fraction(&|e| !e.terminated),
            mean_return,
            return_ci95,
            mean_steps: episodes.iter().map(|e| e.steps as f64).sum::<f64>() / nf,
        })
    }
}

impl fmt::Display for UsageReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{} episodes: return {:.4} ± {:.4}, {:.2} steps, depleted {:.4}, invalid costs {:.4}, unfinished {:.4}",
            self.episodes,
            self.mean_return,
            self.return_ci95,
            self.mean_steps,
            self.depleted_fraction,
            self.invalid_cost_fraction,
            self.unfinished_fraction
        )?;
        writeln!(
            f,
            "{:<16} {:>8} {:>14} {:>14} {:>14} {:>9}",
            "resource", "unit", "budget", "consumed", "remaining", "depleted"
        )?;
        for (i, (name, unit)) in self.resources.iter().enumerate() {
            writeln!(
                f,
                "{:<16} {:>8} {:>14.4} {:>14.4} {:>14.4} {:>9.4}",
                name,
                unit,
                self.budgets[i],
                self.mean_consumed[i],
                self.mean_remaining[i],
                self.depleted_by_resource[i]
            )?;
        }
        Ok(())
    }
}

/// Run the plan's `episodes` episodes of `policy` on `model` (in parallel, deterministic for any thread
/// count, through [`pomdp_core::sim::simulate_many`]) and summarise resource use and returns.
///
/// ```
/// use pomdp_core::{FiniteModel, policy::RandomPolicy, sim::EvalParams};
/// use resource_constraints::{Budgeted, Resource, evaluate_usage};
/// let m = FiniteModel::from_dense(&[vec![vec![1.0]]], &[vec![vec![1.0]]], &[vec![0.0]], vec![1.0], 1.0).unwrap();
/// let rc = Budgeted::with_table(m, vec![Resource::continuous("distance", "m", 10.0).unwrap()], vec![vec![3.0]], -5.0).unwrap();
/// let report = evaluate_usage(&rc, &RandomPolicy, &EvalParams { episodes: 4, max_steps: 50, seed: 9 }.check().unwrap()).unwrap();
/// assert_eq!(report.mean_consumed, vec![9.0]);   // three moves of 3 m fit, the fourth is refused
/// assert_eq!(report.mean_remaining, vec![1.0]);
/// assert_eq!(report.depleted_fraction, 1.0);
/// ```
///
/// # Errors
/// The errors of [`simulate_many`] (a failing episode) and of [`UsageReport::from_episodes`].
pub fn evaluate_usage<M, C, P>(model: &Budgeted<M, C>, policy: &P, settings: &EvalPlan) -> Result<UsageReport>
where
    M: Generative + Sync,
    C: Costs<M> + Sync,
    P: Policy<Budgeted<M, C>> + Clone + Send + Sync,
{
    let episodes = simulate_many(model, policy, settings, |_, o| EpisodeUsage::from_outcome(o))?;
    UsageReport::from_episodes(model, &episodes)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Resource;
    use pomdp_core::FiniteModel;
    use pomdp_core::policy::RandomPolicy;
    use pomdp_core::sim::EvalParams;

    fn one_action(budget: u64) -> Budgeted<FiniteModel, crate::ActionCosts> {
        let m = FiniteModel::from_dense(&[vec![vec![1.0]]], &[vec![vec![1.0]]], &[vec![0.0]], vec![1.0], 1.0).unwrap();
        Budgeted::with_table(m, vec![Resource::integer("n", "count", budget).unwrap()], vec![vec![1.0]], -5.0).unwrap()
    }

    #[test]
    fn no_episodes_is_an_error() {
        assert!(matches!(UsageReport::from_episodes(&one_action(2), &[]), Err(Error::Core(_))));
    }

    #[test]
    fn the_report_counts_depletions_per_resource() {
        let rc = one_action(2);
        let report =
            evaluate_usage(&rc, &RandomPolicy, &EvalParams { episodes: 5, max_steps: 10, seed: 3 }.check().unwrap())
                .unwrap();
        assert_eq!((report.episodes, report.depleted_fraction), (5, 1.0));
        assert_eq!((report.mean_consumed.as_slice(), report.mean_steps), (&[2.0][..], 3.0));
        assert_eq!(report.depleted_by_resource, vec![1.0]);
        assert!(report.to_string().contains("n "), "{report}");
    }

    #[cfg(feature = "serde")]
    #[test]
    fn usage_round_trips_through_json() {
        let rc = one_action(3);
        let settings = EvalParams { episodes: 4, max_steps: 2, seed: 1 }.check().unwrap();
        let episodes = simulate_many(&rc, &RandomPolicy, &settings, |_, o| EpisodeUsage::from_outcome(o)).unwrap();
        for e in &episodes {
            let json = serde_json::to_string(e).unwrap();
            assert_eq!(&serde_json::from_str::<EpisodeUsage>(&json).unwrap(), e, "{json}");
        }
        let report = UsageReport::from_episodes(&rc, &episodes).unwrap();
        assert_eq!(report.unfinished_fraction, 1.0, "two steps of a budget of three never end");
        let json = serde_json::to_string(&report).unwrap();
        assert_eq!(serde_json::from_str::<UsageReport>(&json).unwrap(), report);
    }
}
