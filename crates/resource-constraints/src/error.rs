//! The error type of this crate.

/// Everything that can go wrong when building or checking a budgeted or cost-penalised model.
///
/// Variants carry the offending values: the resource (by name), the action (formatted with `Debug`),
/// the value and why it is rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A budget is negative, NaN or infinite, or not a representable integer for an integer resource.
    #[error("resource {resource:?}: budget {value} is invalid: {reason}")]
    InvalidBudget {
        /// The resource's name.
        resource: String,
        /// The offending budget.
        value: f64,
        /// Why it is rejected.
        reason: &'static str,
    },
    /// A cost computed for a resource is negative, NaN or infinite, or not an integer for an integer
    /// resource.
    #[error("resource {resource:?}: cost {value} of action {action} is invalid: {reason}")]
    InvalidCost {
        /// The resource's name (or `#i` when the model has weights rather than named resources).
        resource: String,
        /// The action, formatted with `Debug`.
        action: String,
        /// The offending cost.
        value: f64,
        /// Why it is rejected.
        reason: &'static str,
    },
    /// A cost function produced a cost vector of the wrong length (one cost per resource is required).
    #[error("cost function gave {got} costs for action {action}, expected one per resource ({expected})")]
    CostArity {
        /// The action, formatted with `Debug`.
        action: String,
        /// The number of resources.
        expected: usize,
        /// The number of costs produced.
        got: usize,
    },
    /// A cost table has the wrong shape.
    #[error("cost table: {what} has {got} entries, expected {expected}")]
    TableShape {
        /// Which part of the table (`rows`, `row 3`).
        what: String,
        /// The size required.
        expected: usize,
        /// The size given.
        got: usize,
    },
    /// The prohibitive penalty r_p must be finite and negative.
    #[error("penalty r_p = {value} is invalid: it must be finite and negative")]
    InvalidPenalty {
        /// The offending penalty.
        value: f64,
    },
    /// A cost weight alpha_i of the penalised form is negative, NaN or infinite.
    #[error("cost weight alpha[{index}] = {value} is invalid: it must be finite and non-negative")]
    InvalidWeight {
        /// The resource's index.
        index: usize,
        /// The offending weight.
        value: f64,
    },
    /// An action index is outside the model's action list.
    #[error("action index {index} is out of range (the model has {count} actions)")]
    ActionIndex {
        /// The offending index.
        index: usize,
        /// The number of actions.
        count: usize,
    },
    /// A remaining-budget vector given for a state is invalid (wrong length, or a value outside
    /// `[0, budget]`, or a fraction for an integer resource).
    #[error("remaining budget of resource {resource:?} = {value} is invalid: {reason}")]
    InvalidRemaining {
        /// The resource's name (or `*` for a length mismatch).
        resource: String,
        /// The offending value (or the length given).
        value: f64,
        /// Why it is rejected.
        reason: &'static str,
    },
    /// A budgeted state or visible part read from outside (deserialised) does not hold together: a
    /// negative or NaN amount, consumption and remaining budgets of different lengths, or a depletion
    /// of a resource that does not exist.
    #[error("budgeted state: {field}[{index}] = {value} is invalid: {reason}")]
    InvalidState {
        /// The offending field: `remaining`, `consumed` or `status`.
        field: &'static str,
        /// The entry (for a length mismatch, the length of `consumed`; for `status`, the resource).
        index: usize,
        /// The offending value (for a length mismatch, the length of `remaining`).
        value: f64,
        /// Why it is rejected.
        reason: &'static str,
    },
    /// More resources than a budgeted model can hold.
    #[error("{count} resources given, at most {max} are supported")]
    TooManyResources {
        /// The number given.
        count: usize,
        /// The maximum, [`crate::MAX_RESOURCES`].
        max: usize,
    },
    /// An error of the model layer.
    #[error(transparent)]
    Core(#[from] pomdp_core::Error),
}

/// The result type of this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;
