//! The backend for plain generative models: particle beliefs.
//!
//! The upper bound at a particle belief comes from a [`ParticleBound`]: the state-wise
//! Σ_i w_i U(s_i) ([`StateWise`]) or any admissible function of the whole belief
//! ([`ParticleBeliefBound`]). With [`ParticleBackend::with_sawtooth`] the backend also keeps the upper
//! bounds that tree backups prove and interpolates them over other beliefs ([`SawtoothPoints`]).

use std::collections::HashMap;
use std::hash::Hash;

use pomdp_core::Generative;
use pomdp_core::belief::ParticleBelief;
use pomdp_core::rng::{StreamRng, stream};

use super::{Backend, Expansion, RootBelief, RootSamples, Sample, group_by_observation, step_sample};
use crate::Result;

/// An upper bound on the optimal value of a generative model at a particle belief.
///
/// It must bound the value of *every* policy from the belief (it is admissible), at any belief, the
/// point beliefs of single states included: the solver uses it at tree leaves, and the sawtooth of
/// [`SawtoothPoints`] uses [`ParticleBound::state_bound`] as its corner values. A tighter admissible
/// bound means a shorter search: the descent follows the largest upper bound, and a solve stops when
/// the gap at b0 closes.
pub trait ParticleBound<M: Generative + ?Sized>: Sync {
    /// An upper bound on the optimal value at `belief`.
    fn bound(&self, model: &M, belief: &ParticleBelief<M::State>) -> f64;

    /// An upper bound on the optimal value when the state is known to be `state` (terminal states
    /// are worth 0 and are not asked). The default asks [`ParticleBound::bound`] at the belief of one
    /// particle.
    fn state_bound(&self, model: &M, state: &M::State) -> f64 {
        match ParticleBelief::uniform(vec![state.clone()]) {
            Ok(b) => self.bound(model, &b),
            Err(_) => f64::INFINITY,
        }
    }
}

/// The state-wise bound U(b) = Σ_i w_i f(s_i) (terminal states count 0).
///
/// Knowing the state never lowers the optimal value, so this is admissible whenever `f(s)` bounds the
/// value of state `s` when it is known; it is also the loosest bound of that kind, since it ignores
/// that the belief is uncertain.
#[derive(Debug, Clone, Copy)]
pub struct StateWise<F>(pub F);

impl<M, F> ParticleBound<M> for StateWise<F>
where
    M: Generative + ?Sized,
    F: Fn(&M::State) -> f64 + Sync,
{
    fn bound(&self, model: &M, belief: &ParticleBelief<M::State>) -> f64 {
        belief.expectation(|s| if model.is_terminal(s) { 0.0 } else { (self.0)(s) })
    }

    fn state_bound(&self, model: &M, state: &M::State) -> f64 {
        if model.is_terminal(state) { 0.0 } else { (self.0)(state) }
    }
}

/// A bound given as a function of the whole particle belief.
///
/// The function sees the particles and their weights, so it can bound what no state-wise bound can:
/// the accuracy a recognition model can still reach with the readings left, for instance.
///
/// ```
/// use mcvi_solver::backend::{ParticleBackend, ParticleBeliefBound};
/// use pomdp_core::belief::ParticleBelief;
/// // States are (class, readings left); a right label pays 10. With no reading left nothing more can be
/// // learnt, so the best one can do is label the most likely class.
/// let bound = ParticleBeliefBound(|b: &ParticleBelief<(u8, u8)>| {
///     if b.particles().iter().all(|s| s.1 == 0) {
///         let mut mass = [0.0; 4];
///         for (s, w) in b.particles().iter().zip(b.weights()) {
///             mass[s.0 as usize] += w;
///         }
///         10.0 * mass.iter().copied().fold(0.0, f64::max)
///     } else {
///         10.0
///     }
/// });
/// let backend = ParticleBackend::with_bound(bound);
/// # let _ = backend;
/// ```
#[derive(Debug, Clone, Copy)]
pub struct ParticleBeliefBound<F>(pub F);

impl<M, F> ParticleBound<M> for ParticleBeliefBound<F>
where
    M: Generative + ?Sized,
    F: Fn(&ParticleBelief<M::State>) -> f64 + Sync,
{
    fn bound(&self, _model: &M, belief: &ParticleBelief<M::State>) -> f64 {
        (self.0)(belief)
    }
}

/// What a [`ParticleBackend`] learns from the upper bounds that tree backups prove: nothing
/// ([`NoPoints`]) or sawtooth points ([`SawtoothPoints`]).
pub trait LearntBounds<M: Generative + ?Sized>: Send + Sync {
    /// The learnt bound at `belief` (`None`: nothing applies), given the backend's bound for the
    /// corners.
    fn bound<U: ParticleBound<M>>(&self, model: &M, bound: &U, belief: &ParticleBelief<M::State>) -> Option<f64>;

    /// Learn that `value` bounds the optimal value at `belief`.
    fn record<U: ParticleBound<M>>(&mut self, model: &M, bound: &U, belief: &ParticleBelief<M::State>, value: f64);

    /// The samples of one backup of `action` at `belief` (see [`Backend::draw`]).
    fn draw(
        &self,
        model: &M,
        belief: &ParticleBelief<M::State>,
        action: usize,
        n: usize,
        seed: u64,
    ) -> Vec<Sample<M::State, M::Observation>>;

    /// The belief of the given weighted particles (the children of an expansion).
    ///
    /// # Errors
    /// When the weights are not a distribution.
    fn belief(&self, particles: Vec<M::State>, weights: Vec<f64>) -> Result<ParticleBelief<M::State>> {
        Ok(ParticleBelief::weighted(particles, weights)?)
    }
}

/// Learn nothing: the bound at every belief is the [`ParticleBound`]'s; backups draw `n` particles
/// by weight.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoPoints;

impl<M: Generative + ?Sized> LearntBounds<M> for NoPoints {
    fn bound<U: ParticleBound<M>>(&self, _: &M, _: &U, _: &ParticleBelief<M::State>) -> Option<f64> {
        None
    }

    fn record<U: ParticleBound<M>>(&mut self, _: &M, _: &U, _: &ParticleBelief<M::State>, _: f64) {}

    fn draw(
        &self,
        model: &M,
        belief: &ParticleBelief<M::State>,
        action: usize,
        n: usize,
        seed: u64,
    ) -> Vec<Sample<M::State, M::Observation>> {
        let a = &model.actions()[action];
        (0..n)
            .map(|i| {
                let mut rng = stream(seed, i as u64);
                let s = belief.sample(&mut rng).clone();
                step_sample(model, s, a, 1.0 / n as f64, &mut rng)
            })
            .collect()
    }
}

/// Sawtooth points over particle beliefs: the upper bounds u_i that tree backups proved at beliefs
/// b_i, interpolated over other beliefs by the sawtooth of HSVI (Hauskrecht 2000; Smith and Simmons
/// 2005) with corner values C(s) = [`ParticleBound::state_bound`]:
///
/// ```text
/// U(b) = min( H(b), min_i C(b) + φ_i(b) (u_i - C(b_i)) ),   C(b) = Σ_s b(s) C(s),
/// φ_i(b) = min_{s: b_i(s) > 0} b(s) / b_i(s)
/// ```
///
/// where H is the backend's [`ParticleBound`] and b(s) the total weight of the particles equal to s.
///
/// **Why it is admissible.** The optimal value V* is convex in the belief. With φ = φ_i(b) ≤ 1,
/// b = φ b_i + (1 - φ) b' for the distribution b' = (b - φ b_i) / (1 - φ) (non-negative by the
/// choice of φ), so V*(b) ≤ φ V*(b_i) + (1 - φ) V*(b') ≤ φ u_i + (1 - φ) C(b'), which is the formula
/// above, given that u_i ≥ V*(b_i) and C(s) ≥ V*(s) (the bound is admissible at point beliefs).
///
/// **Where the points are sound.** A point is the tree backup max_a R(b, a) + γ Σ_o p(o | b, a) U(b_ao)
/// at a belief of the tree. Backups here step every distinct state s of the belief
/// max(1, round(N b(s))) times with weight b(s) / count (stratified, not drawn), so when the model's
/// step is a deterministic function of (s, a) — all the randomness in the initial state, as in a
/// determinised or scenario model — R(b, a), p(o | b, a) and b_ao are exact, the backup is a Bellman
/// backup of upper bounds, and by induction every point, hence every U(b), bounds V*. When steps are
/// random, the children are sample estimates of b_ao and a point carries the same sampling error as
/// the tree node's own backed-up bound (which the solver keeps either way); the interpolation adds
/// none of its own.
///
/// Beliefs are kept as distinct states with their weights, so a belief costs its support, not its
/// particle count.
#[derive(Debug, Clone)]
pub struct SawtoothPoints<S> {
    /// (support of b_i as (state, probability), u_i - C(b_i)).
    points: Vec<(Vec<(S, f64)>, f64)>,
    /// The points by the most likely state of their support: a point can only apply to beliefs that
    /// hold every state of its support, so only the points keyed by one of the belief's states are
    /// tried.
    by_state: HashMap<S, Vec<usize>>,
}

impl<S> Default for SawtoothPoints<S> {
    fn default() -> Self {
        SawtoothPoints { points: Vec::new(), by_state: HashMap::new() }
    }
}

impl<S> SawtoothPoints<S> {
    /// The number of points learnt.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether no point has been learnt.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }
}

fn corner<M: Generative + ?Sized, U: ParticleBound<M>>(model: &M, bound: &U, s: &M::State) -> f64 {
    if model.is_terminal(s) { 0.0 } else { bound.state_bound(model, s) }
}

impl<M> LearntBounds<M> for SawtoothPoints<M::State>
where
    M: Generative + ?Sized,
    M::State: Eq + Hash,
{
    fn bound<U: ParticleBound<M>>(&self, model: &M, bound: &U, belief: &ParticleBelief<M::State>) -> Option<f64> {
        if self.points.is_empty() {
            return None;
        }
        let support = belief.aggregated();
        let prob: HashMap<&M::State, f64> = support.iter().map(|(s, p)| (s, *p)).collect();
        let cb: f64 = support.iter().map(|(s, p)| p * corner(model, bound, s)).sum();
        let mut best: Option<f64> = None;
        for (s, _) in &support {
            for &i in self.by_state.get(s).map(Vec::as_slice).unwrap_or(&[]) {
                let (point, excess) = &self.points[i];
                let mut phi = f64::INFINITY;
                for (t, q) in point {
                    phi = phi.min(prob.get(t).copied().unwrap_or(0.0) / q);
                    if phi == 0.0 {
                        break;
                    }
                }
                if phi > 0.0 {
                    let u = cb + phi.min(1.0) * excess;
                    best = Some(best.map_or(u, |b: f64| b.min(u)));
                }
            }
        }
        best
    }

    fn record<U: ParticleBound<M>>(&mut self, model: &M, bound: &U, belief: &ParticleBelief<M::State>, value: f64) {
        let support: Vec<(M::State, f64)> = belief.aggregated().into_iter().filter(|e| e.1 > 0.0).collect();
        let Some(key) = support.iter().fold(None::<&(M::State, f64)>, |m, e| match m {
            Some(x) if x.1 >= e.1 => Some(x),
            _ => Some(e),
        }) else {
            return;
        };
        let key = key.0.clone();
        let cb: f64 = support.iter().map(|(s, p)| p * corner(model, bound, s)).sum();
        self.by_state.entry(key).or_default().push(self.points.len());
        self.points.push((support, value - cb));
    }

    fn draw(
        &self,
        model: &M,
        belief: &ParticleBelief<M::State>,
        action: usize,
        n: usize,
        seed: u64,
    ) -> Vec<Sample<M::State, M::Observation>> {
        let a = &model.actions()[action];
        let mut out = Vec::new();
        let mut unit = 0u64;
        for (s, p) in belief.aggregated() {
            if p <= 0.0 {
                continue;
            }
            let m = ((n as f64 * p).round() as usize).max(1);
            for _ in 0..m {
                let mut rng = stream(seed, unit);
                unit += 1;
                out.push(step_sample(model, s.clone(), a, p / m as f64, &mut rng));
            }
        }
        out
    }

    fn belief(&self, particles: Vec<M::State>, weights: Vec<f64>) -> Result<ParticleBelief<M::State>> {
        let b = ParticleBelief::weighted(particles, weights)?;
        let (ps, ws): (Vec<_>, Vec<_>) = b.aggregated().into_iter().unzip();
        Ok(ParticleBelief::weighted(ps, ws)?)
    }
}

/// The backend for any generative model: [`ParticleBelief`]s, children made of the backup's samples
/// that produced each observation (MCVI's particle belief tree), and an upper bound from a
/// [`ParticleBound`]: the state-wise Σ_i w_i U(s_i) ([`ParticleBackend::new`], for a bound supplied by
/// the model or by [`sampled_reward_bound`](super::sampled_reward_bound)) or any admissible function of
/// the belief ([`ParticleBackend::with_bound`]).
///
/// By default nothing is learnt between beliefs: each tree node lowers its own upper bound by its
/// backups. [`ParticleBackend::with_sawtooth`] (for states with `Eq + Hash`) also interpolates the
/// backed-up bounds over other beliefs ([`SawtoothPoints`], where the proof of admissibility is).
///
/// ```
/// use mcvi_solver::ParticleBackend;
/// let backend = ParticleBackend::new(|_s: &usize| 100.0);
/// # let _ = backend;
/// ```
#[derive(Debug, Clone)]
pub struct ParticleBackend<U, L = NoPoints> {
    bound: U,
    learnt: L,
}

impl<F> ParticleBackend<StateWise<F>> {
    /// The backend with a state-wise upper bound ([`StateWise`]).
    pub fn new(bound: F) -> Self {
        ParticleBackend { bound: StateWise(bound), learnt: NoPoints }
    }
}

impl<U> ParticleBackend<U> {
    /// The backend with any [`ParticleBound`].
    pub fn with_bound(bound: U) -> Self {
        ParticleBackend { bound, learnt: NoPoints }
    }

    /// The same backend, also keeping the upper bounds that tree backups prove as sawtooth points
    /// over beliefs ([`SawtoothPoints`]); backups then step the belief's distinct states stratified,
    /// and beliefs keep distinct states only.
    ///
    /// ```
    /// use mcvi_solver::{ParticleBackend, SolverParams};
    /// use pomdp_core::FiniteModel;
    /// // One state; action 1 pays 1 per step, action 0 nothing; discount 1/2, so the optimum is 2.
    /// let m = FiniteModel::from_dense(&[vec![vec![1.0]], vec![vec![1.0]]], &[vec![vec![1.0]], vec![vec![1.0]]],
    ///     &[vec![0.0, 1.0]], vec![1.0], 0.5).unwrap();
    /// let backend = ParticleBackend::new(|_s: &usize| 10.0).with_sawtooth();
    /// let s = SolverParams::new().iterations(20).horizon(30).check().unwrap().solve_with(&m, backend).unwrap();
    /// // The backups bring the bound from 10 down to the optimum, and it never goes below it.
    /// assert!(s.upper_bound < 2.01 && s.upper_bound >= 2.0 - 1e-6, "{}", s.upper_bound);
    /// ```
    pub fn with_sawtooth<S>(self) -> ParticleBackend<U, SawtoothPoints<S>> {
        ParticleBackend { bound: self.bound, learnt: SawtoothPoints::default() }
    }
}

impl<U, L> ParticleBackend<U, L> {
    /// The bound given.
    pub fn bound(&self) -> &U {
        &self.bound
    }

    /// What has been learnt (the sawtooth points, for a backend made by
    /// [`ParticleBackend::with_sawtooth`]).
    pub fn learnt(&self) -> &L {
        &self.learnt
    }
}

impl<M, U, L> Backend<M> for ParticleBackend<U, L>
where
    M: Generative + Sync + ?Sized,
    U: ParticleBound<M>,
    L: LearntBounds<M>,
{
    type Belief = ParticleBelief<M::State>;

    fn root(
        &self,
        _model: &M,
        samples: &RootSamples<M::State, M::Observation>,
    ) -> Result<Vec<RootBelief<M::Observation, Self::Belief>>> {
        let mut keys: Vec<Option<M::Observation>> = Vec::new();
        let mut members: Vec<Vec<usize>> = Vec::new();
        for (i, (_, o, _)) in samples.iter().enumerate() {
            match keys.iter().position(|k| k == o) {
                Some(g) => members[g].push(i),
                None => {
                    keys.push(o.clone());
                    members.push(vec![i]);
                }
            }
        }
        keys.into_iter()
            .zip(members)
            .map(|(o, m)| {
                let ps = m.iter().map(|&i| samples[i].0.clone()).collect();
                let ws: Vec<f64> = m.iter().map(|&i| samples[i].2).collect();
                let weight = ws.iter().sum();
                Ok(RootBelief { observation: o, weight, belief: self.learnt.belief(ps, ws)? })
            })
            .collect()
    }

    fn sample(&self, _model: &M, belief: &Self::Belief, rng: &mut StreamRng) -> M::State {
        belief.sample(rng).clone()
    }

    fn draw(
        &self,
        model: &M,
        belief: &Self::Belief,
        action: usize,
        n: usize,
        seed: u64,
    ) -> Vec<Sample<M::State, M::Observation>> {
        self.learnt.draw(model, belief, action, n, seed)
    }

    fn upper_bound(&self, model: &M, belief: &Self::Belief) -> f64 {
        let h = self.bound.bound(model, belief);
        match self.learnt.bound(model, &self.bound, belief) {
            Some(s) => h.min(s),
            None => h,
        }
    }

    fn record_upper(&mut self, model: &M, belief: &Self::Belief, value: f64) {
        if !value.is_finite() || value >= self.upper_bound(model, belief) - 1e-9 {
            return;
        }
        self.learnt.record(model, &self.bound, belief, value);
    }

    fn is_terminal(&self, model: &M, belief: &Self::Belief) -> bool {
        belief.particles().iter().zip(belief.weights()).all(|(s, &w)| w <= 0.0 || model.is_terminal(s))
    }

    fn is_available(&self, model: &M, belief: &Self::Belief, action: usize) -> bool {
        let a = &model.actions()[action];
        belief.particles().iter().all(|s| model.is_terminal(s) || model.is_available(s, a))
    }

    fn expand(
        &self,
        _model: &M,
        _belief: &Self::Belief,
        _action: usize,
        samples: &[Sample<M::State, M::Observation>],
    ) -> Result<Expansion<M::Observation, Self::Belief>> {
        let total: f64 = samples.iter().map(|s| s.weight).sum();
        let reward = samples.iter().map(|s| s.weight * s.reward).sum::<f64>() / total;
        let mut children = Vec::new();
        for (o, w, members) in group_by_observation(samples) {
            let ps = members.iter().map(|&i| samples[i].next.clone()).collect();
            let ws = members.iter().map(|&i| samples[i].weight).collect();
            children.push((o, w / total, self.learnt.belief(ps, ws)?));
        }
        Ok(Expansion { reward, children })
    }
}
