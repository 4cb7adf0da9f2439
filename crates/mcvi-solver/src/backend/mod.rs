//! Belief backends: how beliefs are sampled, split by observation and bounded from above.
//!
//! | backend | models | belief | upper bound | node values |
//! |---|---|---|---|---|
//! | [`ExplicitBackend`] | [`Explicit`](pomdp_core::Explicit) | exact, sparse [`SparseBelief`](pomdp_core::belief::SparseBelief) | QMDP + sawtooth | exact α-vectors, or simulated |
//! | [`MixedBackend`] | [`MixedObservable`](pomdp_core::MixedObservable) | exact [`MixedBelief`](pomdp_core::belief::MixedBelief) over the hidden part | a [`HiddenBound`] + sawtooth per visible value | exact α_n(v, ·) on enumerable models, else simulated |
//! | [`ParticleBackend`] | any [`Generative`] | [`ParticleBelief`](pomdp_core::belief::ParticleBelief) | a [`ParticleBound`] (Σ_i w_i U(s_i), or any admissible function of the belief), + sawtooth on request | simulated |
//!
//! The solver only talks to a backend through [`Backend`], so a user's own backend (another belief
//! type, a better bound) plugs in the same way.

use std::hash::Hash;

use pomdp_core::Generative;
use pomdp_core::rng::{StreamRng, stream};
use rand::RngExt;

use crate::Result;
use crate::graph::{NodeId, PolicyGraph};

mod explicit;
pub(crate) mod mixed;
mod particle;

pub use explicit::ExplicitBackend;
pub use mixed::{BeliefBound, HiddenBound, KnownHidden, MixedBackend};
pub use particle::{
    LearntBounds, NoPoints, ParticleBackend, ParticleBeliefBound, ParticleBound, SawtoothPoints, StateWise,
};

/// One weighted outcome of taking an action in a sampled state: what an MC-backup learns from.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample<S, O> {
    /// The next state s'.
    pub next: S,
    /// The observation o, or `None` when the sampled state was already terminal (nothing happens).
    pub observation: Option<O>,
    /// The reward r(s, a).
    pub reward: f64,
    /// Whether s' is terminal (or s was).
    pub terminal: bool,
    /// The sample's weight; the weights of one action's samples sum to one.
    pub weight: f64,
}

/// Weighted samples of b0: `(state, initial observation, weight)`.
pub type RootSamples<S, O> = Vec<(S, Option<O>, f64)>;

/// The children of a belief under one action.
#[derive(Debug, Clone)]
pub struct Expansion<O, B> {
    /// The expected immediate reward R(b, a).
    pub reward: f64,
    /// `(o, p(o | b, a), b_ao)` for each observation the backend considers.
    pub children: Vec<(O, f64, B)>,
}

/// The start of an episode as the solver sees it: one belief per initial observation.
#[derive(Debug, Clone)]
pub struct RootBelief<O, B> {
    /// The initial observation (`None` for models that perceive nothing at the start).
    pub observation: Option<O>,
    /// Its probability.
    pub weight: f64,
    /// The belief after perceiving it.
    pub belief: B,
}

/// What the solver needs from a belief representation.
///
/// Every random draw comes from the generator handed in, which the solver derives from the seed and
/// fixed unit numbers (tree node, action, sample), so implementations stay deterministic.
pub trait Backend<M: Generative + ?Sized>: Sync {
    /// The belief type.
    type Belief: Clone + Send + Sync;

    /// The simulation length L to use when the settings leave it open.
    fn default_horizon(&self, model: &M) -> usize {
        let _ = model;
        100
    }

    /// Called once before solving, with the horizon L and the blind graph, and after each node is
    /// added, so that a backend that keeps per-node data (α-vectors) can compute it.
    fn node_added(&mut self, model: &M, graph: &PolicyGraph<M::Observation>, node: NodeId, horizon: usize) {
        let _ = (model, graph, node, horizon);
    }

    /// Weighted samples of b0 with their initial observations (weights summing to one). The default
    /// draws `count` states from the model, sample `i` from `stream(seed, i)`.
    fn root_samples(&self, model: &M, count: usize, seed: u64) -> RootSamples<M::State, M::Observation> {
        (0..count)
            .map(|i| {
                let s = model.initial_state(&mut stream(seed, i as u64));
                let o = model.initial_observation(&s);
                (s, o, 1.0 / count as f64)
            })
            .collect()
    }

    /// The beliefs after each initial observation, from the root samples.
    ///
    /// # Errors
    /// When the model's initial belief cannot be formed.
    fn root(
        &self,
        model: &M,
        samples: &RootSamples<M::State, M::Observation>,
    ) -> Result<Vec<RootBelief<M::Observation, Self::Belief>>>;

    /// Draw a state from `belief`.
    fn sample(&self, model: &M, belief: &Self::Belief, rng: &mut StreamRng) -> M::State;

    /// The weighted samples of one MC-backup of `action` at `belief`. The default draws `n` states,
    /// sample `i` from `stream(seed, i)`, and steps each once.
    fn draw(
        &self,
        model: &M,
        belief: &Self::Belief,
        action: usize,
        n: usize,
        seed: u64,
    ) -> Vec<Sample<M::State, M::Observation>> {
        let a = &model.actions()[action];
        (0..n)
            .map(|i| {
                let mut rng = stream(seed, i as u64);
                let s = self.sample(model, belief, &mut rng);
                step_sample(model, s, a, 1.0 / n as f64, &mut rng)
            })
            .collect()
    }

    /// An upper bound on the optimal value at `belief` (the heuristic at tree leaves).
    fn upper_bound(&self, model: &M, belief: &Self::Belief) -> f64;

    /// Learn that `value` bounds the optimal value at `belief` from above (a tree backup found it), so
    /// that [`Backend::upper_bound`] may use it elsewhere. The default forgets it.
    fn record_upper(&mut self, model: &M, belief: &Self::Belief, value: f64) {
        let _ = (model, belief, value);
    }

    /// Whether two beliefs are the same (an action from one to the other with no reward changes
    /// nothing, and the search never descends through it). The default says no.
    fn same_belief(&self, model: &M, a: &Self::Belief, b: &Self::Belief) -> bool {
        let _ = (model, a, b);
        false
    }

    /// A hash of `belief` for sharing tree nodes: children at the same depth whose beliefs have the
    /// same key and are [`Backend::equal_beliefs`] become one node of the belief tree (a DAG then), so
    /// a belief reached along many histories (a reset, a repeated reading) is stored, expanded and
    /// backed up once. The default (`None`) shares nothing.
    fn belief_key(&self, model: &M, belief: &Self::Belief) -> Option<u64> {
        let _ = (model, belief);
        None
    }

    /// Whether two beliefs with the same [`Backend::belief_key`] are identical (exactly: every
    /// probability the same). The default says no.
    fn equal_beliefs(&self, model: &M, a: &Self::Belief, b: &Self::Belief) -> bool {
        let _ = (model, a, b);
        false
    }

    /// Whether every state the belief allows is terminal.
    fn is_terminal(&self, model: &M, belief: &Self::Belief) -> bool;

    /// Whether `action` may be taken at `belief`: the model allows it in every non-terminal state the
    /// belief allows.
    fn is_available(&self, model: &M, belief: &Self::Belief, action: usize) -> bool;

    /// The children of `belief` under `action`, given that action's backup samples.
    ///
    /// # Errors
    /// When a belief update fails.
    fn expand(
        &self,
        model: &M,
        belief: &Self::Belief,
        action: usize,
        samples: &[Sample<M::State, M::Observation>],
    ) -> Result<Expansion<M::Observation, Self::Belief>>;

    /// Whether [`Backend::node_value`] is a function of (node, state) alone and ignores the generator
    /// (exact α-vectors): the solver then hands every node of one sample the same generator instead of
    /// making a fresh one per node. The default says no.
    fn exact_node_values(&self) -> bool {
        false
    }

    /// The value of graph node `node` from state `state`: by default one simulation of L steps with
    /// `rng` (the solver hands every node the same stream for a sample: common random numbers).
    fn node_value(
        &self,
        model: &M,
        graph: &PolicyGraph<M::Observation>,
        node: NodeId,
        state: &M::State,
        horizon: usize,
        rng: &mut StreamRng,
    ) -> f64 {
        graph.simulate(model, node, state, horizon, rng)
    }
}

/// Step `state` with `action` into a weighted [`Sample`] (terminal states stay put and earn nothing).
pub fn step_sample<M: Generative + ?Sized>(
    model: &M,
    state: M::State,
    action: &M::Action,
    weight: f64,
    rng: &mut StreamRng,
) -> Sample<M::State, M::Observation> {
    if model.is_terminal(&state) {
        return Sample { next: state, observation: None, reward: 0.0, terminal: true, weight };
    }
    let st = model.step(&state, action, rng);
    Sample { next: st.next, observation: Some(st.observation), reward: st.reward, terminal: st.terminal, weight }
}

/// Group weighted samples by observation, in the order of first appearance: `(o, total weight, members)`.
pub(crate) fn group_by_observation<S, O: Clone + Eq + Hash>(samples: &[Sample<S, O>]) -> Vec<(O, f64, Vec<usize>)> {
    let mut index: std::collections::HashMap<&O, usize> = std::collections::HashMap::new();
    let mut groups: Vec<(O, f64, Vec<usize>)> = Vec::new();
    for (i, s) in samples.iter().enumerate() {
        if let Some(o) = &s.observation {
            let g = *index.entry(o).or_insert_with(|| {
                groups.push((o.clone(), 0.0, Vec::new()));
                groups.len() - 1
            });
            groups[g].1 += s.weight;
            groups[g].2.push(i);
        }
    }
    groups
}

/// Σ_{t<L} γ^t: the weight of a reward earned at every step of an L-step simulation.
pub fn horizon_weight(gamma: f64, horizon: usize) -> f64 {
    if gamma >= 1.0 { horizon as f64 } else { (1.0 - gamma.powi(horizon as i32)) / (1.0 - gamma) }
}

/// The bound r̂_max · Σ_{t<L} γ^t where r̂_max is the largest reward seen in `rollouts` random-action
/// rollouts of at most `horizon` steps from b0, rollout `i` drawn from `stream(seed, i)`.
///
/// It is a true upper bound on every L-step value when the rollouts meet the model's largest reward
/// (for models with few, large rewards they usually do); it is an estimate, not a guarantee. Models
/// that know a bound should supply it instead.
///
/// ```
/// use mcvi_solver::backend::sampled_reward_bound;
/// use pomdp_core::FiniteModel;
/// let m = FiniteModel::from_dense(&[vec![vec![1.0]]], &[vec![vec![1.0]]], &[vec![2.0]], vec![1.0], 0.5).unwrap();
/// assert!((sampled_reward_bound(&m, 10, 60, 0) - 4.0).abs() < 1e-9);
/// ```
pub fn sampled_reward_bound<M: Generative + ?Sized>(model: &M, rollouts: usize, horizon: usize, seed: u64) -> f64 {
    let actions = model.actions();
    let mut best = f64::NEG_INFINITY;
    for i in 0..rollouts {
        let mut rng = stream(seed, i as u64);
        let mut s = model.initial_state(&mut rng);
        for _ in 0..horizon {
            if model.is_terminal(&s) || actions.is_empty() {
                break;
            }
            let a = &actions[rng.random_range(0..actions.len())];
            let st = model.step(&s, a, &mut rng);
            best = best.max(st.reward);
            if st.terminal {
                break;
            }
            s = st.next;
        }
    }
    if best == f64::NEG_INFINITY {
        return 0.0;
    }
    best.max(0.0) * horizon_weight(model.discount(), horizon)
}

/// A node's α-vector when it points back to itself: apply `backup` (one step of the recursion, given
/// the current α for the self-reference) up to `horizon` times from zero, stopping early once it has
/// converged (an L-step value, what a simulation of L steps estimates).
pub(crate) fn iterate_from_zero(n: usize, horizon: usize, backup: impl Fn(&[f64]) -> Vec<f64>) -> Vec<f64> {
    let mut cur = vec![0.0; n];
    for _ in 0..horizon {
        let next = backup(&cur);
        let diff = next.iter().zip(&cur).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        cur = next;
        if diff < 1e-12 {
            break;
        }
    }
    cur
}
