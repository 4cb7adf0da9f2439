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
    /// How the method was configured, where that needs saying.
    pub note: Option<String>,
}
