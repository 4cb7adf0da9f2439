//! Settings shared by the experiments' solves.

/// The most steps a hand-over to a base policy runs in planning ([`mcvi_solver::WithBase`]) before
/// the base classifies by the posterior. It never binds in the paper's models: the budgets end every
/// POMDP-RC run long before, and every step of a POMDP-DC base reads a channel not read before or
/// classifies ([`crate::dc::solve_from_base`] raises it to the channels plus one for larger models).
pub const BASE_ROLLOUT_STEPS: usize = 40;

/// Settings of the MCVI solves; [`SolveParams::check`] turns them into a solver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolveParams {
    /// Trials (belief-tree descents with backups).
    pub iterations: usize,
    /// Samples per action per backup (N).
    pub particles: usize,
    /// Simulation length L.
    pub horizon: usize,
    /// The seed.
    pub seed: u64,
    /// The work budget of each admissible bound's build, in interpolations: the grid bound's over
    /// all classes and each group's of the group bound ([`crate::rc::GRID_BOUND_WORK`] in the full
    /// run; a fifth of it with `--quick`, whose bounds are then looser).
    pub bound_work: f64,
}

impl SolveParams {
    /// The solver these settings describe: `iterations` trials of `particles` samples per action per
    /// backup, simulations of `horizon` steps, seeded by `seed`, with no time limit (the experiments'
    /// solves are deterministic for a seed).
    ///
    /// ```
    /// use activerec::common::SolveParams;
    /// let p = SolveParams { iterations: 4, particles: 20, horizon: 30, seed: 11, bound_work: 5e6 };
    /// assert!(p.check().is_ok());
    /// let e = SolveParams { particles: 0, ..p }.check().unwrap_err().to_string();
    /// assert!(e.contains("particles"), "{e}");
    /// let e = SolveParams { bound_work: 0.0, ..p }.check().unwrap_err().to_string();
    /// assert!(e.contains("bound_work"), "{e}");
    /// ```
    ///
    /// # Errors
    /// [`crate::Error::InvalidSetting`] naming the first bad setting (zero iterations, particles or
    /// horizon, a bound work below 1 or not finite).
    pub fn check(&self) -> crate::Result<mcvi_solver::Solver> {
        if self.iterations == 0 {
            return Err(crate::Error::setting("iterations", self.iterations, "a solve needs at least one trial"));
        }
        if !(self.bound_work.is_finite() && self.bound_work >= 1.0) {
            return Err(crate::Error::setting(
                "bound_work",
                self.bound_work,
                "a bound's build needs at least one interpolation",
            ));
        }
        mcvi_solver::SolverParams::new()
            .iterations(self.iterations)
            .time_limit(None)
            .particles(self.particles)
            .horizon(self.horizon)
            .seed(self.seed)
            .check()
            .map_err(|e| match e {
                mcvi_solver::Error::InvalidSetting { name, value, reason } => {
                    crate::Error::setting(name, value, reason)
                }
                e => e.into(),
            })
    }
}
