//! Simulation of episodes and evaluation of policies over many episodes, in parallel and deterministic.
//!
//! Episode `i` of a run seeded with `seed` draws everything (the initial state, every step, every random
//! choice of the policy) from its own stream [`crate::rng::stream`]`(seed, i)`, and results are reduced
//! in episode order. The numbers are therefore identical for any number of rayon threads.
//!
//! [`evaluate`] keeps no per-episode record: its statistics are [`RunningStats`] summed over fixed
//! chunks of [`EVAL_CHUNK`] episodes and merged in chunk order, so its memory does not grow with the
//! number of episodes (twenty million episodes of `mcvi solve --evaluate` peak at about 20 MB of
//! resident memory, the solve included). [`simulate_many`] and friends return one value per episode,
//! as their callers ask.

use rayon::prelude::*;

use crate::model::Generative;
use crate::policy::Policy;
use crate::{Error, Result};

/// What one episode produced.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeOutcome<S> {
    /// Σ_t γ^t r_t.
    pub discounted_return: f64,
    /// Σ_t r_t.
    pub undiscounted_return: f64,
    /// The number of actions taken.
    pub steps: usize,
    /// Whether a terminal state was reached (otherwise the step limit ended the episode).
    pub terminated: bool,
    /// The initial state.
    pub initial_state: S,
    /// The last state.
    pub final_state: S,
}

/// One step of a recorded trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct TrajectoryStep<S, A, O> {
    /// The state in which the action was taken.
    pub state: S,
    /// The action.
    pub action: A,
    /// The observation that followed.
    pub observation: O,
    /// The reward.
    pub reward: f64,
}

/// A whole recorded episode.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory<S, A, O> {
    /// What the agent perceived at the start.
    pub initial_observation: Option<O>,
    /// The steps in order.
    pub steps: Vec<TrajectoryStep<S, A, O>>,
    /// The summary.
    pub outcome: EpisodeOutcome<S>,
}

/// Shorthand for the trajectory step type of a model.
pub type TrajectoryStepOf<M> =
    TrajectoryStep<<M as crate::Pomdp>::State, <M as crate::Pomdp>::Action, <M as crate::Pomdp>::Observation>;

/// What [`run`] returns: the outcome and the initial observation.
type RunResult<M> = (EpisodeOutcome<<M as crate::Pomdp>::State>, Option<<M as crate::Pomdp>::Observation>);

/// Shorthand for the trajectory type of a model.
pub type TrajectoryOf<M> =
    Trajectory<<M as crate::Pomdp>::State, <M as crate::Pomdp>::Action, <M as crate::Pomdp>::Observation>;

fn run<W, M, P, R>(
    world: &W,
    model: &M,
    policy: &mut P,
    max_steps: usize,
    rng: &mut R,
    mut record: Option<&mut Vec<TrajectoryStepOf<W>>>,
    start: Option<&W::State>,
) -> Result<RunResult<W>>
where
    W: Generative<Action = M::Action, Observation = M::Observation> + ?Sized,
    M: crate::Pomdp + ?Sized,
    P: Policy<M> + ?Sized,
    R: rand::Rng + ?Sized,
{
    let initial_state = match start {
        Some(s) => s.clone(),
        None => world.initial_state(rng),
    };
    let o0 = world.initial_observation(&initial_state);
    policy.reset(model, o0.as_ref(), rng)?;
    let gamma = world.discount();
    let mut state = initial_state.clone();
    let (mut disc, mut undisc, mut weight) = (0.0, 0.0, 1.0);
    let mut steps = 0;
    let mut terminated = world.is_terminal(&state);
    while !terminated && steps < max_steps {
        let action = policy.act(model, rng);
        let step = world.step(&state, &action, rng);
        disc += weight * step.reward;
        undisc += step.reward;
        weight *= gamma;
        steps += 1;
        terminated = step.terminal;
        if let Some(rec) = record.as_deref_mut() {
            rec.push(TrajectoryStep {
                state: state.clone(),
                action: action.clone(),
                observation: step.observation.clone(),
                reward: step.reward,
            });
        }
        if !terminated {
            policy.observe(model, &action, &step.observation, rng)?;
        }
        state = step.next;
    }
    let outcome = EpisodeOutcome {
        discounted_return: disc,
        undiscounted_return: undisc,
        steps,
        terminated,
        initial_state,
        final_state: state,
    };
    Ok((outcome, o0))
}

/// Run one episode of at most `max_steps` actions.
///
/// # Errors
/// What the policy reports from [`Policy::reset`] or [`Policy::observe`].
pub fn run_episode<M, P, R>(
    model: &M,
    policy: &mut P,
    max_steps: usize,
    rng: &mut R,
) -> Result<EpisodeOutcome<M::State>>
where
    M: Generative + ?Sized,
    P: Policy<M> + ?Sized,
    R: rand::Rng + ?Sized,
{
    Ok(run(model, model, policy, max_steps, rng, None, None)?.0)
}

/// Run one episode and record every step.
///
/// # Errors
/// As [`run_episode`].
pub fn record_episode<M, P, R>(model: &M, policy: &mut P, max_steps: usize, rng: &mut R) -> Result<TrajectoryOf<M>>
where
    M: Generative + ?Sized,
    P: Policy<M> + ?Sized,
    R: rand::Rng + ?Sized,
{
    let mut steps = Vec::new();
    let (outcome, initial_observation) = run(model, model, policy, max_steps, rng, Some(&mut steps), None)?;
    Ok(Trajectory { initial_observation, steps, outcome })
}

/// How many episodes, how long, which seed; not yet checked ([`EvalParams::check`] gives the
/// [`EvalPlan`] that [`evaluate`], [`simulate_many`] and the other runs take).
///
/// ```
/// use pomdp_core::sim::EvalParams;
/// let plan = EvalParams::new().episodes(500).max_steps(40).seed(3).check()?;
/// assert_eq!(plan.params().episodes, 500);
/// assert!(EvalParams::new().max_steps(0).check().is_err());
/// # Ok::<(), pomdp_core::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct EvalParams {
    /// The number of episodes.
    pub episodes: usize,
    /// The step limit of each episode.
    pub max_steps: usize,
    /// The seed of the run; episode `i` uses `rng::stream(seed, i)`.
    pub seed: u64,
}

impl Default for EvalParams {
    /// 1000 episodes of at most 100 steps, seed 0.
    fn default() -> Self {
        EvalParams { episodes: 1000, max_steps: 100, seed: 0 }
    }
}

impl EvalParams {
    /// The defaults: 1000 episodes of at most 100 steps, seed 0.
    pub fn new() -> Self {
        Self::default()
    }
    /// Set the number of episodes.
    pub fn episodes(mut self, n: usize) -> Self {
        self.episodes = n;
        self
    }
    /// Set the step limit of each episode.
    pub fn max_steps(mut self, n: usize) -> Self {
        self.max_steps = n;
        self
    }
    /// Set the seed.
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// Check the settings: at least one episode and a step limit of at least one.
    ///
    /// # Errors
    /// [`Error::InvalidSetting`] naming the first bad setting: zero `episodes` or zero `max_steps`.
    pub fn check(&self) -> Result<EvalPlan> {
        if self.episodes == 0 {
            return Err(Error::InvalidSetting {
                name: "episodes",
                value: "0".into(),
                reason: "need at least one episode",
            });
        }
        if self.max_steps == 0 {
            return Err(Error::InvalidSetting {
                name: "max_steps",
                value: "0".into(),
                reason: "an episode of zero steps has no return to evaluate",
            });
        }
        Ok(EvalPlan { params: *self })
    }
}

/// Checked evaluation settings ([`EvalParams::check`]): what [`evaluate`], [`simulate_many`] and
/// the other runs take. With the `serde` feature it serialises as its [`EvalParams`] and is checked
/// again when deserialised.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(try_from = "EvalParams", into = "EvalParams")
)]
pub struct EvalPlan {
    params: EvalParams,
}

impl EvalPlan {
    /// The checked settings.
    pub fn params(&self) -> &EvalParams {
        &self.params
    }
}

impl TryFrom<EvalParams> for EvalPlan {
    type Error = Error;
    fn try_from(params: EvalParams) -> Result<Self> {
        params.check()
    }
}

impl From<EvalPlan> for EvalParams {
    fn from(plan: EvalPlan) -> Self {
        plan.params
    }
}

/// Run one episode in `world` with a policy that plans with `model`.
///
/// The world and the model share action and observation types but may differ in everything else: the
/// model is what the policy was planned on (learned histograms, say), the world is what really happens
/// (a held-out data instance that returns the same value when the same feature is read twice). The
/// policy is only ever shown the model.
///
/// # Errors
/// As [`run_episode`].
pub fn run_episode_in<W, M, P, R>(
    world: &W,
    model: &M,
    policy: &mut P,
    max_steps: usize,
    rng: &mut R,
) -> Result<EpisodeOutcome<W::State>>
where
    W: Generative<Action = M::Action, Observation = M::Observation> + ?Sized,
    M: crate::Pomdp + ?Sized,
    P: Policy<M> + ?Sized,
    R: rand::Rng + ?Sized,
{
    Ok(run(world, model, policy, max_steps, rng, None, None)?.0)
}

/// Run one episode in `world` with a policy planned on `model`, and record every step. With `start`
/// the episode begins in that state instead of one drawn from the world's initial belief.
///
/// # Errors
/// As [`run_episode`].
pub fn record_episode_in<W, M, P, R>(
    world: &W,
    model: &M,
    policy: &mut P,
    start: Option<&W::State>,
    max_steps: usize,
    rng: &mut R,
) -> Result<TrajectoryOf<W>>
where
    W: Generative<Action = M::Action, Observation = M::Observation> + ?Sized,
    M: crate::Pomdp + ?Sized,
    P: Policy<M> + ?Sized,
    R: rand::Rng + ?Sized,
{
    let mut steps = Vec::new();
    let (outcome, initial_observation) = run(world, model, policy, max_steps, rng, Some(&mut steps), start)?;
    Ok(Trajectory { initial_observation, steps, outcome })
}

/// Run the plan's `episodes` episodes in parallel, each with a fresh clone of `policy`, and map each
/// outcome with `summarise`. The results come back in episode order and do not depend on the number of
/// threads.
///
/// # Errors
/// [`Error::EpisodeFailed`] naming the first failing episode (in episode order).
pub fn simulate_many<M, P, T, F>(model: &M, policy: &P, settings: &EvalPlan, summarise: F) -> Result<Vec<T>>
where
    M: Generative + Sync + ?Sized,
    P: Policy<M> + Clone + Send + Sync,
    T: Send,
    F: Fn(usize, &EpisodeOutcome<M::State>) -> T + Sync,
{
    simulate_many_in(model, model, policy, settings, summarise)
}

/// [`simulate_many`] in a `world` that differs from the policy's `model` (see [`run_episode_in`]).
///
/// # Errors
/// [`Error::EpisodeFailed`] naming the first failing episode (in episode order).
pub fn simulate_many_in<W, M, P, T, F>(
    world: &W,
    model: &M,
    policy: &P,
    settings: &EvalPlan,
    summarise: F,
) -> Result<Vec<T>>
where
    W: Generative<Action = M::Action, Observation = M::Observation> + Sync + ?Sized,
    M: crate::Pomdp + Sync + ?Sized,
    P: Policy<M> + Clone + Send + Sync,
    T: Send,
    F: Fn(usize, &EpisodeOutcome<W::State>) -> T + Sync,
{
    run_parallel(world, model, policy, settings.params().episodes, |_| None, settings, summarise)
}

/// Episodes `0..n` in parallel, episode `i` from `start(i)` (or the world's initial belief) with
/// `rng::stream(settings.seed, i)`, reduced in episode order.
fn run_parallel<'s, W, M, P, T, F, G>(
    world: &W,
    model: &M,
    policy: &P,
    n: usize,
    start: G,
    settings: &EvalPlan,
    summarise: F,
) -> Result<Vec<T>>
where
    W: Generative<Action = M::Action, Observation = M::Observation> + Sync + ?Sized,
    W::State: 's,
    M: crate::Pomdp + Sync + ?Sized,
    P: Policy<M> + Clone + Send + Sync,
    T: Send,
    F: Fn(usize, &EpisodeOutcome<W::State>) -> T + Sync,
    G: Fn(usize) -> Option<&'s W::State> + Sync,
{
    let results: Vec<Result<T>> = (0..n)
        .into_par_iter()
        .map(|i| {
            let mut rng = crate::rng::stream(settings.params().seed, i as u64);
            let mut p = policy.clone();
            let out = run(world, model, &mut p, settings.params().max_steps, &mut rng, None, start(i))
                .map_err(|e| Error::EpisodeFailed { episode: i, message: e.to_string() })?
                .0;
            Ok(summarise(i, &out))
        })
        .collect();
    results.into_iter().collect()
}

/// Run one episode from each of the given start states (held-out test instances, say) in parallel, in
/// `world` with a policy planned on `model`. Episode `i` starts in `starts[i]` and draws from
/// `rng::stream(settings.seed, i)`; the plan's `episodes` is ignored. Results come back in order and do
/// not depend on the number of threads.
///
/// # Errors
/// [`Error::EpisodeFailed`] naming the first failing episode.
pub fn simulate_starts_in<W, M, P, T, F>(
    world: &W,
    model: &M,
    policy: &P,
    starts: &[W::State],
    settings: &EvalPlan,
    summarise: F,
) -> Result<Vec<T>>
where
    W: Generative<Action = M::Action, Observation = M::Observation> + Sync + ?Sized,
    M: crate::Pomdp + Sync + ?Sized,
    P: Policy<M> + Clone + Send + Sync,
    T: Send,
    F: Fn(usize, &EpisodeOutcome<W::State>) -> T + Sync,
{
    run_parallel(world, model, policy, starts.len(), |i| starts.get(i), settings, summarise)
}

/// The summary of a policy's evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Evaluation {
    /// The number of episodes.
    pub episodes: usize,
    /// The mean discounted return.
    pub mean: f64,
    /// The sample standard deviation of the discounted return.
    pub std_dev: f64,
    /// Half-width of the 95% confidence interval of the mean (Student's t for fewer than 31 episodes,
    /// 1.96 standard errors beyond).
    pub ci95: f64,
    /// The mean undiscounted return.
    pub mean_undiscounted: f64,
    /// The mean number of steps.
    pub mean_steps: f64,
    /// The longest episode.
    pub max_steps: usize,
    /// The fraction of episodes that reached a terminal state.
    pub terminated_fraction: f64,
}

/// The two-sided 97.5% quantile of Student's t with `df` degrees of freedom (1.96 for df > 30).
pub fn t_quantile_975(df: usize) -> f64 {
    const T: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145, 2.131,
        2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042,
    ];
    match df {
        0 => f64::INFINITY,
        1..=30 => T[df - 1],
        _ => 1.96,
    }
}

/// Mean, sample standard deviation and 95% half-width of a list of numbers, summed in order.
pub fn mean_ci95(values: &[f64]) -> (f64, f64, f64) {
    let n = values.len();
    if n == 0 {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    let mean = values.iter().sum::<f64>() / n as f64;
    if n == 1 {
        return (mean, 0.0, f64::INFINITY);
    }
    let var = values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1) as f64;
    let sd = var.sqrt();
    (mean, sd, t_quantile_975(n - 1) * sd / (n as f64).sqrt())
}

/// A running mean and variance (Welford's update), mergeable (Chan, Golub and LeVeque's pairwise
/// formula), so that statistics over any number of values take constant memory.
///
/// Merging partial statistics in a fixed order gives the same numbers whatever the number of threads
/// that computed the parts; [`evaluate`] does so over fixed chunks of episodes.
///
/// ```
/// use pomdp_core::sim::{RunningStats, mean_ci95};
/// let values = [1.0, 2.0, 4.0, 8.0];
/// let mut all = RunningStats::new();
/// values.iter().for_each(|&v| all.push(v));
/// let (mut left, mut right) = (RunningStats::new(), RunningStats::new());
/// values[..1].iter().for_each(|&v| left.push(v));
/// values[1..].iter().for_each(|&v| right.push(v));
/// left.merge(&right);
/// let (mean, sd, ci) = mean_ci95(&values);
/// for s in [all, left] {
///     assert_eq!(s.count(), 4);
///     assert!((s.mean() - mean).abs() < 1e-12 && (s.std_dev() - sd).abs() < 1e-12 && (s.ci95() - ci).abs() < 1e-12);
/// }
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RunningStats {
    count: u64,
    mean: f64,
    /// Σ (x - mean)^2.
    m2: f64,
}

impl RunningStats {
    /// No values yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Add one value.
    pub fn push(&mut self, x: f64) {
        self.count += 1;
        let delta = x - self.mean;
        self.mean += delta / self.count as f64;
        self.m2 += delta * (x - self.mean);
    }

    /// Add the values summarised by `other` (as if they had been pushed after these).
    pub fn merge(&mut self, other: &RunningStats) {
        if other.count == 0 {
            return;
        }
        if self.count == 0 {
            *self = *other;
            return;
        }
        let (na, nb) = (self.count as f64, other.count as f64);
        let n = na + nb;
        let delta = other.mean - self.mean;
        self.mean += delta * (nb / n);
        self.m2 += other.m2 + delta * delta * (na * nb / n);
        self.count += other.count;
    }

    /// The number of values.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// The mean (NaN without values).
    pub fn mean(&self) -> f64 {
        if self.count == 0 { f64::NAN } else { self.mean }
    }

    /// The sample standard deviation (NaN without values, 0 for one value).
    pub fn std_dev(&self) -> f64 {
        match self.count {
            0 => f64::NAN,
            1 => 0.0,
            n => (self.m2.max(0.0) / (n - 1) as f64).sqrt(),
        }
    }

    /// The half-width of the 95% confidence interval of the mean, as [`mean_ci95`] (infinite for one
    /// value, NaN for none).
    pub fn ci95(&self) -> f64 {
        match self.count {
            0 => f64::NAN,
            1 => f64::INFINITY,
            n => t_quantile_975(usize::try_from(n - 1).unwrap_or(usize::MAX)) * self.std_dev() / (n as f64).sqrt(),
        }
    }
}

/// Evaluate a policy: mean discounted return with a 95% confidence interval, and step counts.
///
/// The statistics are streamed (constant memory in the number of episodes): episodes are summed in
/// fixed chunks of [`EVAL_CHUNK`] in episode order, and the chunks are merged in order, so the numbers
/// are identical for any number of threads.
///
/// ```
/// use pomdp_core::{FiniteModel, policy::RandomPolicy, sim};
/// let t = vec![vec![vec![1.0]]];
/// let o = vec![vec![vec![1.0]]];
/// let r = vec![vec![1.0]];
/// let m = FiniteModel::from_dense(&t, &o, &r, vec![1.0], 0.5).unwrap();
/// let e = sim::evaluate(&m, &RandomPolicy, &sim::EvalParams { episodes: 10, max_steps: 60, seed: 0 }.check().unwrap()).unwrap();
/// assert!((e.mean - 2.0).abs() < 1e-12); // 1 + 1/2 + 1/4 + ...
/// ```
///
/// # Errors
/// [`Error::EpisodeFailed`] naming the first failing episode; [`Error::NotFinite`] naming the first episode whose return is
/// not a finite number, or the variance when the returns are too large for it.
pub fn evaluate<M, P>(model: &M, policy: &P, settings: &EvalPlan) -> Result<Evaluation>
where
    M: Generative + Sync + ?Sized,
    P: Policy<M> + Clone + Send + Sync,
{
    evaluate_in(model, model, policy, settings)
}

/// The number of episodes [`evaluate`] sums sequentially before merging (a fixed number, so that the
/// result does not depend on the number of threads).
pub const EVAL_CHUNK: usize = 1024;

/// The number of chunks run in parallel at a time: bounds the memory of pending partial results.
const EVAL_BATCH: usize = 256;

/// The streamed statistics of a set of episodes.
#[derive(Debug, Clone, Copy, Default)]
struct Tally {
    returns: RunningStats,
    undiscounted: RunningStats,
    steps: RunningStats,
    max_steps: usize,
    terminated: u64,
}

impl Tally {
    fn push(&mut self, episode: usize, o: (f64, f64, usize, bool)) -> Result<()> {
        for (value, what) in [(o.0, "discounted"), (o.1, "undiscounted")] {
            if !value.is_finite() {
                return Err(Error::NotFinite { what: format!("the {what} return of episode {episode}"), value });
            }
        }
        self.returns.push(o.0);
        self.undiscounted.push(o.1);
        self.steps.push(o.2 as f64);
        self.max_steps = self.max_steps.max(o.2);
        self.terminated += u64::from(o.3);
        Ok(())
    }

    fn merge(&mut self, other: &Tally) {
        self.returns.merge(&other.returns);
        self.undiscounted.merge(&other.undiscounted);
        self.steps.merge(&other.steps);
        self.max_steps = self.max_steps.max(other.max_steps);
        self.terminated += other.terminated;
    }
}

/// [`evaluate`] in a `world` that differs from the policy's `model` (see [`run_episode_in`]).
///
/// # Errors
/// As [`evaluate`].
pub fn evaluate_in<W, M, P>(world: &W, model: &M, policy: &P, settings: &EvalPlan) -> Result<Evaluation>
where
    W: Generative<Action = M::Action, Observation = M::Observation> + Sync + ?Sized,
    M: crate::Pomdp + Sync + ?Sized,
    P: Policy<M> + Clone + Send + Sync,
{
    let settings = settings.params();
    let n = settings.episodes;
    let chunks = n.div_ceil(EVAL_CHUNK);
    let chunk = |c: usize| -> Result<Tally> {
        let mut tally = Tally::default();
        for i in c * EVAL_CHUNK..((c + 1) * EVAL_CHUNK).min(n) {
            let mut rng = crate::rng::stream(settings.seed, i as u64);
            let mut p = policy.clone();
            let o = run(world, model, &mut p, settings.max_steps, &mut rng, None, None)
                .map_err(|e| Error::EpisodeFailed { episode: i, message: e.to_string() })?
                .0;
            tally.push(i, (o.discounted_return, o.undiscounted_return, o.steps, o.terminated))?;
        }
        Ok(tally)
    };
    let mut total = Tally::default();
    for first in (0..chunks).step_by(EVAL_BATCH) {
        let parts: Vec<Result<Tally>> = (first..(first + EVAL_BATCH).min(chunks)).into_par_iter().map(chunk).collect();
        for part in parts {
            total.merge(&part?);
        }
    }
    let std_dev = total.returns.std_dev();
    if !std_dev.is_finite() {
        return Err(Error::NotFinite { what: "the variance of the discounted returns".into(), value: std_dev });
    }
    let ci95 = total.returns.ci95();
    Ok(Evaluation {
        episodes: n,
        mean: total.returns.mean(),
        std_dev,
        ci95,
        mean_undiscounted: total.undiscounted.mean(),
        mean_steps: total.steps.mean(),
        max_steps: total.max_steps,
        terminated_fraction: total.terminated as f64 / n as f64,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn t_quantiles() {
        assert_eq!(t_quantile_975(1), 12.706);
        assert_eq!(t_quantile_975(30), 2.042);
        assert_eq!(t_quantile_975(1000), 1.96);
        let (m, sd, ci) = mean_ci95(&[1.0, 2.0, 3.0]);
        assert_eq!(m, 2.0);
        assert_eq!(sd, 1.0);
        assert!((ci - 4.303 / 3f64.sqrt()).abs() < 1e-12);
    }

    fn one_state(reward: f64, discount: f64) -> crate::FiniteModel {
        crate::FiniteModel::from_dense(&[vec![vec![1.0]]], &[vec![vec![1.0]]], &[vec![reward]], vec![1.0], discount)
            .unwrap()
    }

    #[test]
    fn empty_and_single_statistics() {
        let mut s = RunningStats::new();
        assert!(s.mean().is_nan() && s.std_dev().is_nan() && s.ci95().is_nan());
        s.push(3.0);
        assert_eq!((s.count(), s.mean(), s.std_dev(), s.ci95()), (1, 3.0, 0.0, f64::INFINITY));
        let mut e = RunningStats::new();
        e.merge(&s);
        assert_eq!(e, s);
        s.merge(&RunningStats::new());
        assert_eq!(e, s);
    }

    #[test]
    fn overflowing_returns_are_errors_naming_the_episode() {
        let m = one_state(1e308, 1.0);
        let policy = crate::policy::RandomPolicy;
        let err =
            evaluate(&m, &policy, &EvalParams { episodes: 5, max_steps: 2, seed: 0 }.check().unwrap()).unwrap_err();
        assert!(matches!(&err, Error::NotFinite { what, .. } if what.contains("episode 0")), "{err:?}");
        // Finite returns whose squares overflow: the variance is named.
        let m = crate::FiniteModel::from_dense(
            &[vec![vec![1.0, 0.0], vec![0.0, 1.0]]],
            &[vec![vec![1.0], vec![1.0]]],
            &[vec![1e300], vec![-1e300]],
            vec![0.5, 0.5],
            1.0,
        )
        .unwrap();
        let err =
            evaluate(&m, &policy, &EvalParams { episodes: 64, max_steps: 1, seed: 0 }.check().unwrap()).unwrap_err();
        assert!(matches!(&err, Error::NotFinite { what, .. } if what.contains("variance")), "{err:?}");
    }

    #[test]
    fn bad_settings_are_named() {
        let name = |p: EvalParams| match p.check() {
            Err(Error::InvalidSetting { name, .. }) => name,
            other => panic!("{other:?}"),
        };
        assert_eq!(name(EvalParams::new().episodes(0)), "episodes");
        assert_eq!(name(EvalParams::new().max_steps(0)), "max_steps");
        let plan = EvalParams::new().episodes(7).max_steps(3).seed(9).check().unwrap();
        assert_eq!(*plan.params(), EvalParams { episodes: 7, max_steps: 3, seed: 9 });
        assert!(EvalPlan::try_from(EvalParams::new().episodes(0)).is_err());
        assert_eq!(EvalParams::from(plan), *plan.params());
    }

    proptest::proptest! {
        #[test]
        fn positive_counts_check(episodes in 1usize..1_000_000, max_steps in 1usize..1_000_000, seed: u64) {
            let p = EvalParams { episodes, max_steps, seed };
            proptest::prop_assert_eq!(p.check().map(|plan| *plan.params()).ok(), Some(p));
        }
    }

    #[test]
    fn chunked_evaluation_matches_the_per_episode_outcomes() {
        // Not a multiple of the chunk size, on a model whose return varies by episode.
        let m = crate::FiniteModel::from_dense(
            &[vec![vec![0.5, 0.5], vec![0.5, 0.5]]],
            &[vec![vec![1.0], vec![1.0]]],
            &[vec![1.0], vec![-2.0]],
            vec![0.5, 0.5],
            0.9,
        )
        .unwrap()
        .with_terminal_states(&[])
        .unwrap();
        let p = crate::policy::RandomPolicy;
        let settings = EvalParams { episodes: 2 * EVAL_CHUNK + 17, max_steps: 7, seed: 5 }.check().unwrap();
        let e = evaluate(&m, &p, &settings).unwrap();
        let outs =
            simulate_many(&m, &p, &settings, |_, o| (o.discounted_return, o.undiscounted_return, o.steps)).unwrap();
        let returns: Vec<f64> = outs.iter().map(|o| o.0).collect();
        let (mean, sd, ci) = mean_ci95(&returns);
        assert_eq!(e.episodes, settings.params().episodes);
        assert!((e.mean - mean).abs() < 1e-9 && (e.std_dev - sd).abs() < 1e-9 && (e.ci95 - ci).abs() < 1e-9, "{e:?}");
        let undisc = outs.iter().map(|o| o.1).sum::<f64>() / outs.len() as f64;
        assert!((e.mean_undiscounted - undisc).abs() < 1e-9);
        assert_eq!(e.mean_steps, 7.0);
        assert_eq!(e.max_steps, 7);
        assert_eq!(e.terminated_fraction, 0.0);
        assert!(sd > 0.1, "the returns must vary for this test to mean something: {sd}");
    }

    proptest::proptest! {
        #[test]
        fn merged_statistics_match_two_pass_ones(
            values in proptest::collection::vec(-1e6f64..1e6, 2..200),
            cut in 0usize..200,
        ) {
            let cut = cut.min(values.len());
            let (mut left, mut right, mut all) = (RunningStats::new(), RunningStats::new(), RunningStats::new());
            values[..cut].iter().for_each(|&v| left.push(v));
            values[cut..].iter().for_each(|&v| right.push(v));
            values.iter().for_each(|&v| all.push(v));
            left.merge(&right);
            let (mean, sd, ci) = mean_ci95(&values);
            let tol = 1e-9 * (1.0 + mean.abs() + sd);
            for s in [left, all] {
                proptest::prop_assert_eq!(s.count(), values.len() as u64);
                proptest::prop_assert!((s.mean() - mean).abs() <= tol);
                proptest::prop_assert!((s.std_dev() - sd).abs() <= tol);
                proptest::prop_assert!((s.ci95() - ci).abs() <= tol);
            }
        }
    }
}
