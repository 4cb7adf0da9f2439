//! The model traits: the tuple <S, A, O, T, O, R> split into small capabilities.
//!
//! - [`Pomdp`] declares the types, the finite action set, the discount and which states are terminal.
//! - [`Generative`] samples: an initial state, and `step(s, a) -> (s', o, r, terminal)`.
//! - [`Explicit`] enumerates: finite S, A, O with T(s, a, .), O(a, s', .) as sparse distributions and
//!   the expected reward R(s, a). Every explicit model is also [`Generative`] (a blanket impl).
//! - [`ObservationLikelihood`] gives p(o | s, a, s'), which particle filters weight by.
//! - [`MixedObservable`] says that a state is a fully observed (visible) part plus a finite hidden part
//!   and gives what an exact belief over the hidden part needs.
//!
//! # The determinism contract
//! All randomness comes from the `&mut R` argument (`R: rand::Rng`). A model must not keep or consult
//! any random state of its own, so that the same seed gives the same trajectory, and a solver that hands
//! one seeded generator to each fixed chunk of work gives the same result on any number of threads.

use std::fmt::Debug;
use std::hash::Hash;

use rand::Rng;

/// The declaration shared by every model: the types, the actions, the discount, the terminal states.
///
/// Actions form a finite list ([`Pomdp::actions`]); solvers refer to an action by its index in that list
/// and hand the value back to the model.
pub trait Pomdp {
    /// A state. Continuous parts (a remaining distance, a position) are fine.
    type State: Clone + Debug + Send + Sync;
    /// An action.
    type Action: Clone + Debug + PartialEq + Send + Sync;
    /// An observation. Observations are discrete: solvers group samples by them.
    type Observation: Clone + Debug + Eq + Hash + Send + Sync;

    /// Every action of the model, in a fixed order; a solver's action index is an index in this slice.
    fn actions(&self) -> &[Self::Action];

    /// The discount factor gamma in (0, 1]. A discount of 1 is sound only when every episode ends
    /// (see [`Pomdp::is_terminal`]); the paper's budgets guarantee that.
    fn discount(&self) -> f64;

    /// Whether `state` ends the episode: no action is taken from it and it earns nothing more.
    fn is_terminal(&self, state: &Self::State) -> bool {
        let _ = state;
        false
    }

    /// Whether `action` may be taken in `state`. The default offers every action everywhere; a model
    /// that masks actions (for example by remaining budgets) overrides it. A fully observed part of the
    /// state is what makes masking usable by a policy: it must depend only on what the agent knows.
    fn is_available(&self, state: &Self::State, action: &Self::Action) -> bool {
        let _ = (state, action);
        true
    }
}

/// The outcome of one simulated step.
#[derive(Debug, Clone, PartialEq)]
pub struct Step<S, O> {
    /// The next state s'.
    pub next: S,
    /// The observation o drawn from O(s', a, .).
    pub observation: O,
    /// The reward earned by taking the action in the state.
    pub reward: f64,
    /// Whether s' is terminal (the same as `Pomdp::is_terminal(&next)`).
    pub terminal: bool,
}

/// A generative (simulator) model: sample an initial state and step a state.
///
/// # Example
/// A coin that is heads or tails; guessing ends the episode.
/// ```
/// use pomdp_core::{Generative, Pomdp, Step};
/// use rand::{Rng, RngExt};
///
/// struct Coin { actions: Vec<u8> }
/// impl Pomdp for Coin {
///     type State = Option<bool>; // None = done
///     type Action = u8;          // 0 = peek, 1 = guess heads, 2 = guess tails
///     type Observation = bool;
///     fn actions(&self) -> &[u8] { &self.actions }
///     fn discount(&self) -> f64 { 0.95 }
///     fn is_terminal(&self, s: &Option<bool>) -> bool { s.is_none() }
/// }
/// impl Generative for Coin {
///     fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> Option<bool> {
///         Some(rng.random_bool(0.5))
///     }
///     fn step<R: Rng + ?Sized>(&self, s: &Option<bool>, a: &u8, rng: &mut R) -> Step<Option<bool>, bool> {
///         let heads = s.expect("not terminal");
///         match a {
///             0 => Step { next: *s, observation: rng.random_bool(if heads { 0.8 } else { 0.2 }), reward: -1.0, terminal: false },
///             _ => Step { next: None, observation: false, reward: if (*a == 1) == heads { 10.0 } else { -10.0 }, terminal: true },
///         }
///     }
/// }
/// let coin = Coin { actions: vec![0, 1, 2] };
/// let mut rng = <rand::rngs::Xoshiro256PlusPlus as rand::SeedableRng>::seed_from_u64(1);
/// let s0 = coin.initial_state(&mut rng);
/// let step = coin.step(&s0, &1, &mut rng);
/// assert!(step.terminal);
/// ```
pub trait Generative: Pomdp {
    /// Draw a state from the initial belief b0.
    fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> Self::State;

    /// What the agent perceives of the initial state before it acts, if anything.
    ///
    /// Plain POMDPs perceive nothing (`None`, the default). A model whose start has a fully observed
    /// part drawn at random (the paper's random initial view) returns it here, so that a policy can
    /// condition its first action on it.
    fn initial_observation(&self, state: &Self::State) -> Option<Self::Observation> {
        let _ = state;
        None
    }

    /// Take `action` in the non-terminal `state`: draw s' ~ T(s, a, .), o ~ O(s', a, .), and the
    /// reward.
    fn step<R: Rng + ?Sized>(
        &self,
        state: &Self::State,
        action: &Self::Action,
        rng: &mut R,
    ) -> Step<Self::State, Self::Observation>;
}

/// The likelihood of an observation, which weighted particle filters need.
pub trait ObservationLikelihood: Pomdp {
    /// p(o | s, a, s'): the probability (or a density, up to a factor constant in the states) of
    /// observing `observation` when `action` took `state` to `next`.
    fn observation_likelihood(
        &self,
        state: &Self::State,
        action: &Self::Action,
        next: &Self::State,
        observation: &Self::Observation,
    ) -> f64;
}

/// A sparse distribution over indices: `(index, probability)` pairs with positive probabilities.
pub type SparseRow<'a> = &'a [(usize, f64)];

/// An explicit finite model: enumerable states, actions and observations (all identified by index),
/// T(s, a, .) and O(a, s', .) as sparse distributions, and the expected reward R(s, a).
///
/// Every explicit model is also a [`Generative`] model and an [`ObservationLikelihood`] by blanket
/// implementations, so solvers written for generative models run on it unchanged.
///
/// The rows returned must be distributions: indices in range, probabilities positive, summing to one.
/// [`crate::FiniteModel`] checks that on construction; a hand-written model should be checked with
/// [`validate_explicit`].
pub trait Explicit: Pomdp<State = usize, Action = usize, Observation = usize> {
    /// |S|.
    fn state_count(&self) -> usize;
    /// |A|. The same as `self.actions().len()`.
    fn action_count(&self) -> usize {
        self.actions().len()
    }
    /// |O|.
    fn observation_count(&self) -> usize;
    /// T(s, a, .): the distribution of the next state.
    fn transition(&self, state: usize, action: usize) -> SparseRow<'_>;
    /// O(a, s', .): the distribution of the observation after `action` led to `next`.
    fn observation(&self, action: usize, next: usize) -> SparseRow<'_>;
    /// R(s, a), the expected immediate reward.
    fn reward(&self, state: usize, action: usize) -> f64;
    /// b0 as a dense vector of length |S|.
    fn initial_belief(&self) -> &[f64];
}

/// Draw an index from a sparse row with one uniform draw.
///
/// Round-off in the cumulative sum never makes it fall off the end: the last entry takes the remainder.
pub fn sample_sparse<R: Rng + ?Sized>(row: SparseRow<'_>, rng: &mut R) -> usize {
    use rand::RngExt;
    debug_assert!(!row.is_empty(), "sampling an empty distribution");
    let u: f64 = rng.random();
    let mut acc = 0.0;
    for &(i, p) in row {
        acc += p;
        if u < acc {
            return i;
        }
    }
    row.last().map(|&(i, _)| i).unwrap_or(0)
}

/// Draw an index from a dense vector of non-negative weights summing to `total`.
pub fn sample_dense<R: Rng + ?Sized>(weights: &[f64], total: f64, rng: &mut R) -> usize {
    use rand::RngExt;
    let u: f64 = rng.random::<f64>() * total;
    let mut acc = 0.0;
    let mut last = 0;
    for (i, &w) in weights.iter().enumerate() {
        if w > 0.0 {
            acc += w;
            last = i;
            if u < acc {
                return i;
            }
        }
    }
    last
}

impl<M: Explicit> Generative for M {
    fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> usize {
        let b0 = self.initial_belief();
        sample_dense(b0, b0.iter().sum(), rng)
    }

    fn step<R: Rng + ?Sized>(&self, state: &usize, action: &usize, rng: &mut R) -> Step<usize, usize> {
        let reward = self.reward(*state, *action);
        let next = sample_sparse(self.transition(*state, *action), rng);
        let observation = sample_sparse(self.observation(*action, next), rng);
        Step { next, observation, reward, terminal: self.is_terminal(&next) }
    }
}

impl<M: Explicit> ObservationLikelihood for M {
    fn observation_likelihood(&self, _state: &usize, action: &usize, next: &usize, observation: &usize) -> f64 {
        self.observation(*action, *next).iter().find(|&&(o, _)| o == *observation).map_or(0.0, |&(_, p)| p)
    }
}

/// Check that a hand-written [`Explicit`] model's rows are distributions, its initial belief has the
/// right length and sums to one, its rewards are finite and its discount is in (0, 1].
///
/// # Errors
/// The first problem found, naming the row (`T(s=.., a=.., .)`, `O(a=.., s'=.., .)`, `R(s=.., a=..)`).
pub fn validate_explicit<M: Explicit + ?Sized>(model: &M, tolerance: f64) -> crate::Result<()> {
    use crate::Error;
    let (ns, na, no) = (model.state_count(), model.action_count(), model.observation_count());
    let d = model.discount();
    if !(d > 0.0 && d <= 1.0) {
        return Err(Error::InvalidDiscount(d));
    }
    let check_row = |row: SparseRow<'_>, count: usize, what: &'static str, name: &dyn Fn() -> String| {
        let mut sum = 0.0;
        for &(i, p) in row {
            if i >= count {
                return Err(Error::IndexOutOfRange { what, index: i, count });
            }
            if !(p.is_finite() && p >= 0.0) {
                return Err(Error::InvalidProbability { what: name(), value: p });
            }
            sum += p;
        }
        if (sum - 1.0).abs() > tolerance {
            return Err(Error::NotNormalized { what: name(), sum, tolerance });
        }
        Ok(())
    };
    for s in 0..ns {
        for a in 0..na {
            check_row(model.transition(s, a), ns, "state", &|| format!("T(s={s}, a={a}, .)"))?;
            check_row(model.observation(a, s), no, "observation", &|| format!("O(a={a}, s'={s}, .)"))?;
            let r = model.reward(s, a);
            if !r.is_finite() {
                return Err(Error::NotFinite { what: format!("R(s={s}, a={a})"), value: r });
            }
        }
    }
    let b0 = model.initial_belief();
    if b0.len() != ns {
        return Err(Error::DimensionMismatch { what: "initial belief".into(), expected: ns, got: b0.len() });
    }
    let dense: Vec<(usize, f64)> = b0.iter().copied().enumerate().collect();
    check_row(&dense, ns, "state", &|| "initial belief".to_string())
}

/// A model whose state is a fully observed (visible) part plus a finite hidden part.
///
/// This is the mixed observability of MOMDPs (Ong, Png, Hsu and Lee, 2010) and of the paper (Sec. 3.2):
/// there only the class X is hidden, while the view position Z and the remaining budgets B_i are known.
/// Beliefs then range over the hidden part only: a vector of `hidden_count()` probabilities beside the
/// known visible value, updated exactly by
///
/// ```text
/// b'(h') ∝ p(o | v, a, h') · Σ_h p(h' | v, h, a) · b(h)
/// ```
///
/// which is what [`crate::belief::MixedBelief`] does. Solvers exploit it by keeping exact, small beliefs
/// instead of particles.
///
/// # Contract
/// - The agent knows the visible part at every step: the initial one through
///   [`MixedObservable::initial_visible`] and every later one through [`MixedObservable::next_visible`].
///   A model whose visible part moves at random puts the outcome into the observation.
/// - `compose(visible(s), hidden(s))` is `s`, and [`Generative::step`] agrees with the two kernels here.
pub trait MixedObservable: Generative {
    /// The fully observed part of a state.
    type Visible: Clone + Debug + PartialEq + Send + Sync;

    /// The number of values of the hidden part; they are `0..hidden_count()`.
    fn hidden_count(&self) -> usize;
    /// The visible part of `state`.
    fn visible(&self, state: &Self::State) -> Self::Visible;
    /// The hidden part of `state`.
    fn hidden(&self, state: &Self::State) -> usize;
    /// The state made of a visible and a hidden part.
    fn compose(&self, visible: &Self::Visible, hidden: usize) -> Self::State;

    /// The visible part of the start as the agent learns it from the initial observation.
    fn initial_visible(&self, initial_observation: Option<&Self::Observation>) -> Self::Visible;
    /// The initial belief over the hidden part given the visible start, length `hidden_count()`.
    fn initial_hidden(&self, visible: &Self::Visible) -> Vec<f64>;

    /// The visible part after `action` in `visible` produced `observation`.
    fn next_visible(
        &self,
        visible: &Self::Visible,
        action: &Self::Action,
        observation: &Self::Observation,
    ) -> Self::Visible;

    /// p(h' | v, h, a), pushed into `out` as `(h', p)` pairs. The default keeps the hidden part fixed, as
    /// the paper's class label is.
    fn hidden_transition(
        &self,
        visible: &Self::Visible,
        hidden: usize,
        action: &Self::Action,
        out: &mut Vec<(usize, f64)>,
    ) {
        let _ = (visible, action);
        out.push((hidden, 1.0));
    }

    /// Whether the hidden part never changes (the default kernel). Lets belief updates skip the
    /// prediction step.
    fn hidden_is_static(&self) -> bool {
        true
    }

    /// p(o | v, a, h'): the likelihood of `observation` after `action` from visible part `visible`, with
    /// hidden part `hidden_next` after the step.
    fn hidden_likelihood(
        &self,
        visible: &Self::Visible,
        action: &Self::Action,
        hidden_next: usize,
        observation: &Self::Observation,
    ) -> f64;

    /// The whole observation distribution O(v, a, h', .), pushed into `out` as `(o, p)` pairs with
    /// positive probabilities summing to one, or `false` (the default) when the model cannot
    /// enumerate it.
    ///
    /// Optional. A model that gives it together with [`MixedObservable::expected_reward`] is
    /// *enumerable*: solvers can then compute values exactly instead of simulating them (the
    /// `mcvi-solver` mixed backend does, and its exact oracle requires it). The pairs must agree with
    /// [`MixedObservable::hidden_likelihood`] and with the observations [`Generative::step`] draws.
    fn observation_distribution(
        &self,
        visible: &Self::Visible,
        action: &Self::Action,
        hidden_next: usize,
        out: &mut Vec<(Self::Observation, f64)>,
    ) -> bool {
        let _ = (visible, action, hidden_next, out);
        false
    }

    /// Feed `visible` to `state` and return `true`, or return `false` (the default) when the visible
    /// part cannot be hashed.
    ///
    /// Optional. Solvers memoise per visible value what they learn (exact node values, upper-bound
    /// points) only for models that hash it; equivalent visible parts
    /// ([`MixedObservable::equivalent_visible`], by default `PartialEq`) must feed equal bytes. With `Visible: Hash` the body is `visible.hash(state); true`; a visible part with
    /// floating-point budgets can feed their bit patterns (`f64::to_bits`).
    fn hash_visible<H: std::hash::Hasher>(&self, visible: &Self::Visible, state: &mut H) -> bool {
        let _ = (visible, state);
        false
    }

    /// Whether visible parts `a` and `b` are interchangeable for planning: for every hidden value,
    /// every action is available from both or neither, with the same expected reward, the same
    /// hidden transition and observation distribution, and next visible parts that are again
    /// equivalent. Then every policy-graph node has the same value from both, and so does the optimal
    /// value function, so solvers share what they memoise per visible part (exact node values,
    /// upper-bound points) between equivalent parts.
    ///
    /// Optional; the default is `a == b`. A model whose visible part records more than the future
    /// depends on (the symbols read, kept for display or for a rule over the visible part) can say
    /// so here and let a solver's memo hit across histories that differ only in that record: the
    /// paper's recognition models keep the readings taken, yet with repeated readings masked their
    /// future depends only on where and what was read, not on the values.
    /// [`MixedObservable::hash_visible`] must feed equal bytes for equivalent parts.
    fn equivalent_visible(&self, a: &Self::Visible, b: &Self::Visible) -> bool {
        a == b
    }

    /// The expected immediate reward R(s, a) of `action` in the state made of `visible` and `hidden`,
    /// or `None` (the default) when the model cannot say without simulating.
    ///
    /// Optional; see [`MixedObservable::observation_distribution`].
    fn expected_reward(&self, visible: &Self::Visible, hidden: usize, action: &Self::Action) -> Option<f64> {
        let _ = (visible, hidden, action);
        None
    }
}
