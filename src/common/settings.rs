//! Settings shared by the experiments' solves.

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
