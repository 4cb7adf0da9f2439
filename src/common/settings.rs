//! Settings shared by the experiments' solves.

/// The most steps a hand-over to a base policy runs in planning ([`mcvi_solver::WithBase`]) before
/// the base classifies by the posterior. It never binds in the paper's models: the budgets end every
/// POMDP-RC run long before, and every step of a POMDP-DC base reads a channel not read before or
/// classifies ([`crate::dc::solve_from_base`] raises it to the channels plus one for larger models).
pub const BASE_ROLLOUT_STEPS: usize = 40;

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
