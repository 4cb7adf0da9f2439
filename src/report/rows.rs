//! One row of a results table.

pub use crate::rc::PenalizedModel;
use serde::Serialize;
use std::collections::BTreeMap;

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
    /// The paired difference against the most accurate greedy rule on the same test instances,
    /// for planned policies.
    pub vs_best_greedy: Option<Paired>,
    /// How the method was configured, where that needs saying.
    pub note: Option<String>,
}

/// A paired difference of accuracies on the same test instances
/// ([`crate::common::paired_difference`]).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Paired {
    /// The method compared against.
    pub against: String,
    /// Mean per-instance difference in accuracy, in [-1, 1].
    pub difference: f64,
    /// Half-width of its 95% interval.
    pub ci95: f64,
    /// Instances only this method recognises.
    pub wins: usize,
    /// Instances only the other recognises.
    pub losses: usize,
}

impl Paired {
    /// The difference of `a`'s per-instance outcomes over `b`'s, `b` named `against`.
    pub fn of(a: &[bool], b: &[bool], against: &str) -> Self {
        let (difference, ci95, wins, losses) = crate::common::paired_difference(a, b);
        Paired { against: against.to_string(), difference, ci95, wins, losses }
    }
}
