//! The reachable part of a budgeted model as a finite POMDP, written in Cassandra's `.pomdp` format so
//! that other solvers (SARSOP, `pomdp-solve`, the `mcvi` command) can solve the same problem.
//!
//! # What is enumerated
//! [`export_reachable`] takes a [`Budgeted`] model over an *enumerable* mixed-observability inner model
//! (one that gives [`MixedObservable::observation_distribution`] and
//! [`MixedObservable::expected_reward`]) and walks breadth first from the start: every state (v, h) of
//! the budgeted model met, every action, every hidden successor h' of
//! [`MixedObservable::hidden_transition`] and every observation o of the inner model's distribution
//! gives the successor (`next_visible(v, a, o)`, h') with probability p(h') p(o). The budget
//! arithmetic is the model's own ([`MixedObservable::next_visible`] and [`Budgeted::fits_visible`]), so
//! the exported states carry exactly the remaining budgets the model would. An action that does not
//! fit is refused as the model refuses it: the observation [`RcObservation::Refused`], reward r_p and
//! a terminal successor. Terminal states become absorbing (kept with probability 1, reward 0), which
//! the `.pomdp` reader marks terminal again.
//!
//! The walk stops with [`ExportError::TooManyStates`] when it would hold more than
//! [`ExportParams::max_states`] states: budgets multiply the state space, and a continuous budget
//! whose remaining values never repeat makes it infinite.
//!
//! # Observations in the file
//! A `.pomdp` file draws the observation from O(a, s', .), a function of the action and the successor
//! alone, while a mixed model draws it from O(v, a, h', .), which also depends on where the step
//! started. When every predecessor of each (a, s') agrees on the distribution of o given s' (as in
//! models whose observation depends on the new view, the sensor and the class), the file has one state
//! per budgeted state. Otherwise each state also carries the observation that led to it
//! ([`PomdpExport::arrivals`]), so that O(a, s', .) is a point mass and the file is exact for any
//! model, at the price of more states.
//!
//! # Rewards
//! The file holds the expected reward R(s, a). For an executed action it is the inner model's
//! `expected_reward` when the budgeted model keeps the inner reward (a classify action, or
//! [`crate::NonClassifyReward::Inner`]) and 0 otherwise; for a refused action r_p. Which of the two
//! reward rules the model follows for actions that do not classify is read off its
//! [`Budgeted::try_step`] against the inner model's step on the same random stream, and only when it
//! matters (a non-classify action with a non-zero inner reward). When whether the reward is kept
//! depends on the successor (an action that classifies in some outcomes only, with a non-zero
//! reward), the expected reward cannot be split exactly, and the export refuses with
//! [`ExportError::RewardDependsOnOutcome`].
//!
//! # What is not carried
//! The inner model's [`Pomdp::is_available`] (the format has no masking; a budget-masked action is
//! refused with r_p, as the model does in either mode) and a random initial visible part: the file
//! starts from the one visible part the given initial observation implies, with the inner model's
//! initial belief over the hidden part.
//!
//! # Example
//! ```
//! use pomdp_core::rand::{Rng, RngExt};
//! use pomdp_core::{Explicit, Generative, MixedObservable, Pomdp, Step, format};
//! use resource_constraints::export::{ExportParams, export_reachable};
//! use resource_constraints::{Budgeted, FromVisible, Resource};
//!
//! // A hidden coin (0, 1); "peek" (action 0) reads it right 80% of the time, "guess heads/tails" (1, 2)
//! // end the episode with 1 if right. Nothing visible but whether it is over.
//! struct Coin;
//! impl Pomdp for Coin {
//!     type State = (bool, usize);
//!     type Action = u8;
//!     type Observation = u8;
//!     fn actions(&self) -> &[u8] { &[0, 1, 2] }
//!     fn discount(&self) -> f64 { 1.0 }
//!     fn is_terminal(&self, s: &(bool, usize)) -> bool { s.0 }
//! }
//! impl Generative for Coin {
//!     fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> (bool, usize) { (false, rng.random_range(0..2)) }
//!     fn step<R: Rng + ?Sized>(&self, s: &(bool, usize), a: &u8, rng: &mut R) -> Step<(bool, usize), u8> {
//!         let o = if *a == 0 && rng.random_bool(0.8) { s.1 as u8 } else if *a == 0 { 1 - s.1 as u8 } else { 0 };
//!         let reward = self.expected_reward(&s.0, s.1, a).unwrap_or(0.0);
//!         Step { next: (*a != 0, s.1), observation: o, reward, terminal: *a != 0 }
//!     }
//! }
//! impl MixedObservable for Coin {
//!     type Visible = bool;
//!     fn hidden_count(&self) -> usize { 2 }
//!     fn visible(&self, s: &(bool, usize)) -> bool { s.0 }
//!     fn hidden(&self, s: &(bool, usize)) -> usize { s.1 }
//!     fn compose(&self, v: &bool, h: usize) -> (bool, usize) { (*v, h) }
//!     fn initial_visible(&self, _: Option<&u8>) -> bool { false }
//!     fn initial_hidden(&self, _: &bool) -> Vec<f64> { vec![0.5, 0.5] }
//!     fn next_visible(&self, _: &bool, a: &u8, _: &u8) -> bool { *a != 0 }
//!     fn hidden_likelihood(&self, _: &bool, a: &u8, h: usize, o: &u8) -> f64 {
//!         match (*a, usize::from(*o) == h) { (0, true) => 0.8, (0, false) => 0.2, (_, _) => f64::from(*o == 0) }
//!     }
//!     fn observation_distribution(&self, v: &bool, a: &u8, h: usize, out: &mut Vec<(u8, f64)>) -> bool {
//!         out.extend([0, 1].map(|o| (o, self.hidden_likelihood(v, a, h, &o))).into_iter().filter(|x| x.1 > 0.0));
//!         true
//!     }
//!     fn expected_reward(&self, _: &bool, h: usize, a: &u8) -> Option<f64> {
//!         Some(if *a != 0 && usize::from(*a - 1) == h { 1.0 } else { 0.0 })
//!     }
//! }
//!
//! let peeks = Resource::integer("peeks", "count", 2).unwrap();
//! let cost = FromVisible(|_: &Coin, _: &bool, a: &u8, out: &mut Vec<f64>| out.push(f64::from(*a == 0)));
//! let rc = Budgeted::new(Coin, vec![peeks], cost, -1.0).unwrap();
//! let export = export_reachable(&rc, None, &ExportParams::default())?;
//! // Two coins x (0, 1, 2 peeks left, and over) + the two refused states.
//! assert_eq!(export.model.state_count(), 2 * 3 + 2 * 3 + 2);
//! let back = format::parse_str(&format::try_to_string(&export.model)?)?;
//! assert!(export.model.max_difference(&back).unwrap() < 1e-12);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::collections::HashMap;
use std::hash::{BuildHasher, Hash, Hasher};
use std::path::Path;

use pomdp_core::{FiniteModel, MixedObservable, Pomdp};

use crate::budgeted::{Budgeted, BudgetedState, BudgetedVisible, Classify, RcObservation};
use crate::costs::VisibleCosts;

/// How far two predecessors' distributions of the observation given the successor may differ and
/// still count as one O(a, s', .) row.
pub const ROW_AGREEMENT: f64 = 1e-9;

/// The default [`ExportParams::max_states`].
pub const DEFAULT_MAX_STATES: usize = 200_000;

/// What [`export_reachable`] is asked to do.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ExportParams {
    /// The most states the export may hold (after any observation-carrying expansion); at least 1.
    pub max_states: usize,
}

impl Default for ExportParams {
    /// At most [`DEFAULT_MAX_STATES`] states.
    fn default() -> Self {
        ExportParams { max_states: DEFAULT_MAX_STATES }
    }
}

/// Why a budgeted model could not be exported.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ExportError {
    /// More states are reachable than the cap allows.
    #[error(
        "more than {cap} states are reachable (ExportParams::max_states = {cap}); raise the cap or export smaller budgets"
    )]
    TooManyStates {
        /// The cap, [`ExportParams::max_states`].
        cap: usize,
    },
    /// The inner model does not enumerate what the export needs at a reachable state.
    #[error("the inner model does not give {what} at state {state} for action {action}")]
    NotEnumerable {
        /// `observation_distribution` or `expected_reward`.
        what: &'static str,
        /// The budgeted state, formatted with `Debug`.
        state: String,
        /// The action, formatted with `Debug`.
        action: String,
    },
    /// Whether the reward is kept depends on the outcome of the step, so R(s, a) cannot be split.
    #[error(
        "action {action} at state {state} classifies in some outcomes and not in others, with a non-zero inner reward; name the classify actions (Budgeted::classify_actions)"
    )]
    RewardDependsOnOutcome {
        /// The budgeted state, formatted with `Debug`.
        state: String,
        /// The action, formatted with `Debug`.
        action: String,
    },
    /// The reward rule for non-classify actions could not be read off the model's step.
    #[error("could not tell from 64 steps of action {action} at state {state} whether non-classify rewards are kept")]
    RewardRuleUnknown {
        /// The budgeted state, formatted with `Debug`.
        state: String,
        /// The action, formatted with `Debug`.
        action: String,
    },
    /// An invalid setting, a model the `.pomdp` writer or the finite model refuses, or a failed write.
    #[error(transparent)]
    Core(#[from] pomdp_core::Error),
}

/// The exported model and what its indices stand for.
#[derive(Debug, Clone)]
pub struct PomdpExport<S, O> {
    /// The finite model; state `i` is `states[i]`, action `a` is the budgeted model's `actions()[a]`,
    /// observation `o` is `observations[o]`.
    pub model: FiniteModel,
    /// The budgeted state behind each state index.
    pub states: Vec<BudgetedState<S>>,
    /// For an observation-carrying export, the observation index each state was entered with (`None`
    /// for the start states); empty when states do not carry observations.
    pub arrivals: Vec<Option<usize>>,
    /// The budgeted observation behind each observation index.
    pub observations: Vec<RcObservation<O>>,
}

impl<S, O: PartialEq> PomdpExport<S, O> {
    /// The index of a budgeted observation in the file, if it occurs in the reachable part.
    pub fn observation_index(&self, observation: &RcObservation<O>) -> Option<usize> {
        self.observations.iter().position(|o| o == observation)
    }

    /// Whether each state carries the observation that led to it (see the module documentation).
    pub fn carries_observations(&self) -> bool {
        !self.arrivals.is_empty()
    }

    /// Write the model as a `.pomdp` file, replacing `path` atomically
    /// ([`pomdp_core::io::write_atomic`]).
    ///
    /// # Errors
    /// [`ExportError::Core`] with what [`pomdp_core::format::try_to_string`] or the write reports.
    pub fn write(&self, path: impl AsRef<Path>) -> Result<(), ExportError> {
        let text = pomdp_core::format::try_to_string(&self.model)?;
        pomdp_core::io::write_atomic(path, text)?;
        Ok(())
    }
}

/// One budgeted state met by the walk.
struct Node<V> {
    visible: BudgetedVisible<V>,
    hidden: usize,
}

/// One outcome of an action: successor, observation, probability.
type Outcome = (usize, usize, f64);

/// Enumerate the reachable part of `rc` from the visible start that `initial_observation` implies (see
/// the [module documentation](self)) and build the finite model.
///
/// # Errors
/// [`ExportError::TooManyStates`] past the cap, [`ExportError::NotEnumerable`] when the inner model
/// does not give an observation distribution or an expected reward at a reachable state,
/// [`ExportError::RewardDependsOnOutcome`] and [`ExportError::RewardRuleUnknown`] as described there,
/// [`ExportError::Core`] for `max_states = 0` or rows the finite model refuses.
pub fn export_reachable<M, C>(
    rc: &Budgeted<M, C>,
    initial_observation: Option<&RcObservation<M::Observation>>,
    params: &ExportParams,
) -> Result<PomdpExport<M::State, M::Observation>, ExportError>
where
    M: MixedObservable,
    C: VisibleCosts<M>,
{
    if params.max_states == 0 {
        return Err(pomdp_core::Error::InvalidSetting {
            name: "max_states",
            value: "0".into(),
            reason: "the export holds at least the start state",
        }
        .into());
    }
    let mut walk = Walk::new(rc, params.max_states);
    let v0 = rc.initial_visible(initial_observation);
    let b0 = rc.initial_hidden(&v0);
    let mut start = Vec::new();
    for (h, &p) in b0.iter().enumerate() {
        if p > 0.0 {
            start.push((walk.intern(&v0, h)?, p));
        }
    }
    // Breadth first: states are numbered in the order met, and each is expanded once.
    let na = rc.actions().len();
    let mut outcomes: Vec<Vec<Outcome>> = Vec::new();
    let mut rewards: Vec<f64> = Vec::new();
    let mut terminal: Vec<bool> = Vec::new();
    let mut next = 0;
    while next < walk.nodes.len() {
        let (visible, hidden) = (walk.nodes[next].visible.clone(), walk.nodes[next].hidden);
        let is_terminal = rc.is_terminal(&rc.compose(&visible, hidden));
        terminal.push(is_terminal);
        for a in 0..na {
            if is_terminal {
                outcomes.push(vec![(next, usize::MAX, 1.0)]);
                rewards.push(0.0);
            } else {
                let (row, r) = walk.expand(&visible, hidden, a)?;
                outcomes.push(row);
                rewards.push(r);
            }
        }
        next += 1;
    }
    if walk.observations.is_empty() {
        walk.observations.push(RcObservation::Refused);
    }
    let Walk { nodes, observations, .. } = walk;
    let states: Vec<BudgetedState<M::State>> = nodes.iter().map(|n| rc.compose(&n.visible, n.hidden)).collect();
    let ns = nodes.len();
    let no = observations.len();
    let discount = rc.discount();
    let start_dense = |ns: usize, index: &dyn Fn(usize) -> usize| {
        let mut b = vec![0.0; ns];
        for &(s, p) in &start {
            b[index(s)] += p;
        }
        b
    };

    if let Some(o_rows) = shared_observation_rows(&outcomes, &terminal, ns, na, no) {
        let t_rows = outcomes.iter().map(|row| merge(row.iter().map(|&(s, _, p)| (s, p)))).collect();
        let model = FiniteModel::from_sparse(ns, na, no, t_rows, o_rows, rewards, start_dense(ns, &|s| s), discount)?
            .with_absorbing_terminal();
        return Ok(PomdpExport { model, states, arrivals: Vec::new(), observations });
    }

    // States that carry the observation they were entered with: the start states (no observation),
    // then every (successor, observation) pair in the order met.
    let mut index: HashMap<(usize, Option<usize>), usize> = HashMap::new();
    let mut carried: Vec<(usize, Option<usize>)> = Vec::new();
    let mut add =
        |key: (usize, Option<usize>), carried: &mut Vec<(usize, Option<usize>)>| -> Result<usize, ExportError> {
            if let Some(&i) = index.get(&key) {
                return Ok(i);
            }
            if carried.len() >= params.max_states {
                return Err(ExportError::TooManyStates { cap: params.max_states });
            }
            index.insert(key, carried.len());
            carried.push(key);
            Ok(carried.len() - 1)
        };
    for &(s, _) in &start {
        add((s, None), &mut carried)?;
    }
    let (mut t_rows, mut o_rows, mut r_rows, mut arrivals) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut i = 0;
    while i < carried.len() {
        let (s, arrival) = carried[i];
        for a in 0..na {
            let row = &outcomes[s * na + a];
            let mut t = Vec::with_capacity(row.len());
            for &(s2, o, p) in row {
                let target = if o == usize::MAX { i } else { add((s2, Some(o)), &mut carried)? };
                t.push((target, p));
            }
            t_rows.push(merge(t.into_iter()));
            r_rows.push(rewards[s * na + a]);
        }
        arrivals.push(arrival);
        i += 1;
    }
    let n = carried.len();
    // O(a, s', .) is the point mass on the observation s' was entered with, for every action.
    for _ in 0..na {
        o_rows.extend(arrivals.iter().map(|o| vec![(o.unwrap_or(0), 1.0)]));
    }
    let first: HashMap<usize, usize> =
        carried.iter().enumerate().filter(|(_, k)| k.1.is_none()).map(|(i, k)| (k.0, i)).collect();
    let b0 = start_dense(n, &|s| first[&s]);
    let model = FiniteModel::from_sparse(n, na, no, t_rows, o_rows, r_rows, b0, discount)?.with_absorbing_terminal();
    Ok(PomdpExport { model, states: carried.iter().map(|&(s, _)| states[s].clone()).collect(), arrivals, observations })
}

/// Sum the probabilities of equal indices, keeping the order first met.
fn merge(entries: impl Iterator<Item = (usize, f64)>) -> Vec<(usize, f64)> {
    let mut out: Vec<(usize, f64)> = Vec::new();
    for (i, p) in entries {
        match out.iter_mut().find(|e| e.0 == i) {
            Some(e) => e.1 += p,
            None => out.push((i, p)),
        }
    }
    out
}

/// O(a, s', .) for every (s', a) when all predecessors agree on the distribution of the observation
/// given the successor, in the finite model's row order (`a * ns + s'`); `None` when some disagree.
fn shared_observation_rows(
    outcomes: &[Vec<Outcome>],
    terminal: &[bool],
    ns: usize,
    na: usize,
    no: usize,
) -> Option<Vec<Vec<(usize, f64)>>> {
    let mut rows: Vec<Option<Vec<(usize, f64)>>> = vec![None; ns * na];
    for (k, row) in outcomes.iter().enumerate() {
        let (s, a) = (k / na, k % na);
        if terminal[s] {
            continue; // absorbing: the observation after a terminal state is never used
        }
        let mut by_successor: Vec<(usize, Vec<(usize, f64)>)> = Vec::new();
        for &(s2, o, p) in row {
            match by_successor.iter_mut().find(|e| e.0 == s2) {
                Some(e) => e.1.push((o, p)),
                None => by_successor.push((s2, vec![(o, p)])),
            }
        }
        for (s2, obs) in by_successor {
            let total: f64 = obs.iter().map(|e| e.1).sum();
            let mut conditional = vec![0.0; no];
            for (o, p) in obs {
                conditional[o] += p / total;
            }
            let sparse: Vec<(usize, f64)> = conditional.iter().copied().enumerate().filter(|e| e.1 > 0.0).collect();
            match &rows[a * ns + s2] {
                None => rows[a * ns + s2] = Some(sparse),
                Some(known) => {
                    let mut dense = vec![0.0; no];
                    known.iter().for_each(|&(o, p)| dense[o] = p);
                    if dense.iter().zip(&conditional).any(|(x, y)| (x - y).abs() > ROW_AGREEMENT) {
                        return None;
                    }
                }
            }
        }
    }
    Some(rows.into_iter().map(|r| r.unwrap_or_else(|| vec![(0, 1.0)])).collect())
}

/// The breadth-first walk: the states and observations met so far, and the reward rule once known.
struct Walk<'a, M: MixedObservable, C> {
    rc: &'a Budgeted<M, C>,
    cap: usize,
    nodes: Vec<Node<M::Visible>>,
    index: HashMap<u64, Vec<usize>>,
    observations: Vec<RcObservation<M::Observation>>,
    obs_index: HashMap<RcObservation<M::Observation>, usize>,
    keeps_non_classify: Option<bool>,
    scratch_h: Vec<(usize, f64)>,
    scratch_o: Vec<(M::Observation, f64)>,
}

impl<'a, M: MixedObservable, C: VisibleCosts<M>> Walk<'a, M, C> {
    fn new(rc: &'a Budgeted<M, C>, cap: usize) -> Self {
        Walk {
            rc,
            cap,
            nodes: Vec::new(),
            index: HashMap::new(),
            observations: Vec::new(),
            obs_index: HashMap::new(),
            keeps_non_classify: None,
            scratch_h: Vec::new(),
            scratch_o: Vec::new(),
        }
    }

    /// A hash of the state (v, h); 0 for every state when the inner visible part cannot be hashed (the
    /// walk then compares with `==` only).
    fn key(&self, visible: &BudgetedVisible<M::Visible>, hidden: usize) -> u64 {
        let mut state =
            std::hash::BuildHasherDefault::<std::collections::hash_map::DefaultHasher>::default().build_hasher();
        if !self.rc.inner().hash_visible(&visible.inner, &mut state) {
            return 0;
        }
        for x in visible.remaining.iter().chain(visible.consumed.iter()) {
            x.to_bits().hash(&mut state);
        }
        visible.status.hash(&mut state);
        hidden.hash(&mut state);
        state.finish()
    }

    fn intern(&mut self, visible: &BudgetedVisible<M::Visible>, hidden: usize) -> Result<usize, ExportError> {
        let key = self.key(visible, hidden);
        let bucket = self.index.entry(key).or_default();
        if let Some(&i) = bucket.iter().find(|&&i| self.nodes[i].hidden == hidden && &self.nodes[i].visible == visible)
        {
            return Ok(i);
        }
        if self.nodes.len() >= self.cap {
            return Err(ExportError::TooManyStates { cap: self.cap });
        }
        bucket.push(self.nodes.len());
        self.nodes.push(Node { visible: visible.clone(), hidden });
        Ok(self.nodes.len() - 1)
    }

    fn observation(&mut self, o: RcObservation<M::Observation>) -> usize {
        if let Some(&i) = self.obs_index.get(&o) {
            return i;
        }
        self.obs_index.insert(o.clone(), self.observations.len());
        self.observations.push(o);
        self.observations.len() - 1
    }

    /// The outcomes and the expected reward of action `a` from the non-terminal state (v, h).
    fn expand(
        &mut self,
        visible: &BudgetedVisible<M::Visible>,
        hidden: usize,
        a: usize,
    ) -> Result<(Vec<Outcome>, f64), ExportError> {
        let rc = self.rc;
        let inner = rc.inner();
        let action = &rc.actions()[a];
        let describe = || (format!("{:?}", rc.compose(visible, hidden)), format!("{action:?}"));
        if !rc.fits_visible(visible, action) {
            let refused = RcObservation::Refused;
            let v2 = rc.next_visible(visible, action, &refused);
            let s2 = self.intern(&v2, hidden)?;
            let o = self.observation(refused);
            return Ok((vec![(s2, o, 1.0)], rc.penalty()));
        }
        let Some(reward) = inner.expected_reward(&visible.inner, hidden, action) else {
            let (state, action) = describe();
            return Err(ExportError::NotEnumerable { what: "expected_reward", state, action });
        };
        let mut hidden_row = std::mem::take(&mut self.scratch_h);
        hidden_row.clear();
        inner.hidden_transition(&visible.inner, hidden, action, &mut hidden_row);
        let mut row = Vec::new();
        let mut keeps: Option<bool> = None;
        let mut mixed = false;
        for &(h2, ph) in &hidden_row {
            let mut obs = std::mem::take(&mut self.scratch_o);
            obs.clear();
            if !inner.observation_distribution(&visible.inner, action, h2, &mut obs) {
                let (state, action) = describe();
                return Err(ExportError::NotEnumerable { what: "observation_distribution", state, action });
            }
            for (o, po) in obs.drain(..) {
                let ro = RcObservation::Inner(o);
                let v2 = rc.next_visible(visible, action, &ro);
                let inner_terminal = inner.is_terminal(&inner.compose(&v2.inner, h2));
                let classifies = match rc.classify() {
                    Classify::InnerTerminal => inner_terminal,
                    Classify::Actions(mask) => mask.get(a) == Some(&true),
                };
                mixed |= keeps.is_some_and(|k| k != classifies);
                keeps = Some(classifies);
                let s2 = self.intern(&v2, h2)?;
                let oi = self.observation(ro);
                row.push((s2, oi, ph * po));
            }
            self.scratch_o = obs;
        }
        self.scratch_h = hidden_row;
        let classifies = keeps.unwrap_or(false);
        if reward == 0.0 {
            return Ok((row, 0.0));
        }
        if classifies && !mixed {
            return Ok((row, reward));
        }
        // Some outcomes do not classify: their reward is kept only under NonClassifyReward::Inner.
        let kept = self.keeps_non_classify(visible, hidden, a)?;
        if kept {
            return Ok((row, reward));
        }
        if mixed {
            let (state, action) = describe();
            return Err(ExportError::RewardDependsOnOutcome { state, action });
        }
        Ok((row, 0.0))
    }

    /// Whether the model keeps the inner reward of an action that does not classify: its `try_step`
    /// against the inner step on the same stream, on a step that does not classify and earns a non-zero
    /// inner reward. Read once and remembered.
    fn keeps_non_classify(
        &mut self,
        visible: &BudgetedVisible<M::Visible>,
        hidden: usize,
        a: usize,
    ) -> Result<bool, ExportError> {
        if let Some(k) = self.keeps_non_classify {
            return Ok(k);
        }
        let rc = self.rc;
        let action = &rc.actions()[a];
        let state = rc.compose(visible, hidden);
        for k in 0..64 {
            let mut r1 = pomdp_core::rng::stream(0x6578_706f_7274, k);
            let mut r2 = r1.clone();
            let Ok(step) = rc.try_step(&state, action, &mut r1) else { break };
            let inner = rc.inner().step(state.inner(), action, &mut r2);
            let classifies = match rc.classify() {
                Classify::InnerTerminal => inner.terminal,
                Classify::Actions(mask) => mask.get(a) == Some(&true),
            };
            if classifies || inner.reward == 0.0 {
                continue;
            }
            if step.reward == inner.reward {
                self.keeps_non_classify = Some(true);
                return Ok(true);
            }
            if step.reward == 0.0 {
                self.keeps_non_classify = Some(false);
                return Ok(false);
            }
        }
        Err(ExportError::RewardRuleUnknown { state: format!("{state:?}"), action: format!("{action:?}") })
    }
}
