//! Solver settings: [`SolverParams`] (unchecked, with builder methods) and [`Solver`] (checked), in the
//! manner of linfa's `Params -> ValidParams`.

use std::time::Duration;

use crate::clock::TimeKind;

use crate::{Error, Result};

/// The solver's settings, not yet checked. Build with the methods, then [`SolverParams::check`].
///
/// ```
/// use mcvi_solver::SolverParams;
/// let solver = SolverParams::new().particles(64).iterations(20).seed(7).check().unwrap();
/// assert_eq!(solver.params().particles, 64);
/// assert!(SolverParams::new().particles(0).check().is_err());
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct SolverParams {
    /// N: the number of samples drawn per action in each MC-backup.
    pub particles: usize,
    /// The number of samples of b0 used to choose the start nodes and estimate the lower bound there.
    pub root_samples: usize,
    /// L: the length of each simulation of the graph (a simulation also stops at a terminal state).
    /// `None` lets the backend choose (from the rewards and discount on explicit models).
    pub horizon: Option<usize>,
    /// The deepest belief-tree level a trial descends to. `None` means the horizon L.
    pub max_depth: Option<usize>,
    /// Stop when the bound gap at b0 is at most this.
    pub target_gap: f64,
    /// Stop after this much time, on the clock `time_kind` (the result then depends on the machine's
    /// speed).
    pub time_limit: Option<Duration>,
    /// Which time `time_limit` and the trace's `elapsed_s` count: wall time (the default) or the
    /// process's CPU time, which means the same on a loaded machine ([`TimeKind`]).
    pub time_kind: TimeKind,
    /// Stop after this many trials (descents from b0 with their backups).
    pub iterations: Option<usize>,
    /// The seed of every random draw.
    pub seed: u64,
    /// The number of rayon threads (`None`: rayon's default pool). Results do not depend on it.
    pub threads: Option<usize>,
}

impl Default for SolverParams {
    fn default() -> Self {
        SolverParams {
            particles: 200,
            root_samples: 2000,
            horizon: None,
            max_depth: None,
            target_gap: 1e-3,
            time_limit: Some(Duration::from_secs(10)),
            time_kind: TimeKind::Wall,
            iterations: None,
            seed: 0,
            threads: None,
        }
    }
}

impl SolverParams {
    /// The defaults: N = 200, 2000 root samples, backend-chosen L, target gap 1e-3, 10 s, seed 0.
    pub fn new() -> Self {
        Self::default()
    }
    /// Set N, the samples per action per backup.
    pub fn particles(mut self, n: usize) -> Self {
        self.particles = n;
        self
    }
    /// Set the number of samples of b0.
    pub fn root_samples(mut self, n: usize) -> Self {
        self.root_samples = n;
        self
    }
    /// Set L, the simulation length.
    pub fn horizon(mut self, l: usize) -> Self {
        self.horizon = Some(l);
        self
    }
    /// Set the deepest tree level.
    pub fn max_depth(mut self, d: usize) -> Self {
        self.max_depth = Some(d);
        self
    }
    /// Set the target gap at b0.
    pub fn target_gap(mut self, gap: f64) -> Self {
        self.target_gap = gap;
        self
    }
    /// Set (or with `None` remove) the time limit.
    pub fn time_limit(mut self, limit: Option<Duration>) -> Self {
        self.time_limit = limit;
        self
    }
    /// Count the time limit in wall time or in the process's CPU time.
    ///
    /// ```
    /// use mcvi_solver::{SolverParams, TimeKind};
    /// use std::time::Duration;
    /// use mcvi_solver::solve::StopReason;
    /// // A fifth of a second of CPU time: on a machine whose other jobs take half the core, about 0.4 s.
    /// let s = SolverParams::new().time_limit(Some(Duration::from_millis(200))).time_kind(TimeKind::Cpu);
    /// let solution = s.check().unwrap().solve_explicit(&pomdp_core::models::tiger()).unwrap();
    /// assert!(matches!(solution.stop, StopReason::TimeLimit | StopReason::TargetGap));
    /// assert!(solution.lower_bound <= solution.upper_bound + 1e-6);
    /// ```
    pub fn time_kind(mut self, kind: TimeKind) -> Self {
        self.time_kind = kind;
        self
    }
    /// Set the iteration limit (and remove the time limit, so that the result depends only on the
    /// seed; call [`SolverParams::time_limit`] afterwards to have both).
    pub fn iterations(mut self, k: usize) -> Self {
        self.iterations = Some(k);
        self.time_limit = None;
        self
    }
    /// Set the seed.
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }
    /// Set the thread count.
    pub fn threads(mut self, n: usize) -> Self {
        self.threads = Some(n);
        self
    }

    /// Check the settings.
    ///
    /// # Errors
    /// [`Error::InvalidSetting`] naming the first bad setting: zero particles, root samples, horizon,
    /// depth or threads; a negative or NaN target gap; a zero time limit; no stopping rule at all
    /// (neither a time limit, an iteration limit nor a positive target gap).
    pub fn check(self) -> Result<Solver> {
        let bad = |name, value: String, reason| Err(Error::InvalidSetting { name, value, reason });
        if self.particles == 0 {
            return bad("particles", "0".into(), "a backup needs at least one sample per action");
        }
        if self.root_samples == 0 {
            return bad("root_samples", "0".into(), "the start belief needs at least one sample");
        }
        if self.horizon == Some(0) {
            return bad("horizon", "0".into(), "simulations need at least one step");
        }
        if self.max_depth == Some(0) {
            return bad("max_depth", "0".into(), "the belief tree needs at least its root");
        }
        if self.target_gap.is_nan() || self.target_gap < 0.0 {
            return bad("target_gap", self.target_gap.to_string(), "must be a non-negative number");
        }
        if self.time_limit == Some(Duration::ZERO) {
            return bad("time_limit", "0s".into(), "must be positive");
        }
        if self.threads == Some(0) {
            return bad("threads", "0".into(), "need at least one thread");
        }
        if self.time_limit.is_none() && self.iterations.is_none() && self.target_gap <= 0.0 {
            return bad("iterations", "None".into(), "set a time limit, an iteration limit or a positive target gap");
        }
        Ok(Solver { params: self })
    }
}

/// Checked settings: the solver itself. Its `solve*` methods are in [`crate::solve`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Solver {
    params: SolverParams,
}

impl Solver {
    /// The checked settings.
    pub fn params(&self) -> &SolverParams {
        &self.params
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_settings_are_named() {
        let name = |p: SolverParams| match p.check() {
            Err(Error::InvalidSetting { name, .. }) => name,
            other => panic!("{other:?}"),
        };
        assert_eq!(name(SolverParams::new().particles(0)), "particles");
        assert_eq!(name(SolverParams::new().root_samples(0)), "root_samples");
        assert_eq!(name(SolverParams::new().horizon(0)), "horizon");
        assert_eq!(name(SolverParams::new().max_depth(0)), "max_depth");
        assert_eq!(name(SolverParams::new().target_gap(f64::NAN)), "target_gap");
        assert_eq!(name(SolverParams::new().target_gap(-1.0)), "target_gap");
        assert_eq!(name(SolverParams::new().threads(0)), "threads");
        assert_eq!(name(SolverParams::new().time_limit(Some(Duration::ZERO))), "time_limit");
        assert_eq!(name(SolverParams::new().time_limit(None).target_gap(0.0)), "iterations");
        assert!(SolverParams::new().iterations(3).check().is_ok());
        assert_eq!(SolverParams::new().iterations(3).time_limit, None);
    }
}
