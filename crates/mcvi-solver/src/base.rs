//! Base policies: MCVI that starts from a known good policy and improves on it.
//!
//! MCVI's first policy graph is *blind*: one node per action, repeating it forever. On a model with
//! many actions, many observations and long episodes (the paper's POMDP-RC: 42 actions, 8-level
//! readings, a dozen steps) the graph then needs hundreds of backups before it is as good as a simple
//! greedy rule. A base policy removes that start-up cost.
//!
//! [`WithBase`] adds one macro-action, [`Macro::Base`], to a mixed-observability model: *hand over to the
//! base policy until the episode ends*. Taking it runs the base policy from the current state, acting on
//! the visible part only (what the agent knows), for at most `rollout_horizon` steps, and pays the
//! discounted return of that run as one reward; the state then becomes terminal. Everything else is the
//! inner model. Solve `WithBase` with any backend: the blind graph now holds a node "hand over", so
//!
//! ```text
//! value of the solved graph at b0  ≥  value of the base policy at b0   (up to Monte Carlo error)
//! ```
//!
//! from the first iteration, and every backup builds nodes of the form "act a, then on observation o go
//! to node v", where v may be the hand-over node: one-step improvements of the base policy (a rollout
//! algorithm in the sense of Bertsekas), then deeper ones as the graph grows. [`BaseController`] runs the
//! result in the *inner* model: it follows the graph, and from the hand-over node on it asks the base
//! policy, tracking the visible part with [`MixedObservable::next_visible`].
//!
//! **When a base policy over the visible part is enough.** The base sees only the visible part, not the
//! belief. For models whose visible part records what was observed (the paper's recognition models keep
//! the readings taken, so the exact class posterior is a function of it) this loses nothing. For other
//! models it restricts the base to memoryless rules; the bound above still holds.
//!
//! **Cost.** Every simulation of the graph that reaches the hand-over node runs the base policy to the
//! end, so a backup costs N · |A| · |G| base runs: keep the base cheap, or N and the graph small.
//!
//! ```
//! use mcvi_solver::base::{BasePolicy, BaseController, WithBase};
//! use mcvi_solver::SolverParams;
//! use pomdp_core::{sim, MixedObservable, Policy};
//! # use pomdp_core::{Generative, Pomdp, Step};
//! # use rand::{Rng, RngExt};
//! # // Two doors, one treasure behind a hidden door; "listen" is 85% right, and costs a step.
//! # // A listen budget of 3 ends every episode (visible part: listens left).
//! # #[derive(Debug, Clone)]
//! # struct Doors { actions: Vec<u8> }
//! # impl Pomdp for Doors {
//! #     type State = (u8, usize); type Action = u8; type Observation = u8;
//! #     fn actions(&self) -> &[u8] { &self.actions }
//! #     fn discount(&self) -> f64 { 1.0 }
//! #     fn is_terminal(&self, s: &(u8, usize)) -> bool { s.0 == 255 }
//! # }
//! # impl Generative for Doors {
//! #     fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> (u8, usize) { (3, rng.random_range(0..2)) }
//! #     fn step<R: Rng + ?Sized>(&self, s: &(u8, usize), a: &u8, rng: &mut R) -> Step<(u8, usize), u8> {
//! #         match a {
//! #             0 if s.0 > 0 => {
//! #                 let right = rng.random_bool(0.85);
//! #                 Step { next: (s.0 - 1, s.1), observation: if right { s.1 as u8 } else { 1 - s.1 as u8 }, reward: -0.1, terminal: false }
//! #             }
//! #             0 => Step { next: (255, s.1), observation: 2, reward: 0.0, terminal: true },
//! #             _ => Step { next: (255, s.1), observation: 2, reward: if (*a - 1) as usize == s.1 { 1.0 } else { 0.0 }, terminal: true },
//! #         }
//! #     }
//! # }
//! # impl MixedObservable for Doors {
//! #     type Visible = u8;
//! #     fn hidden_count(&self) -> usize { 2 }
//! #     fn visible(&self, s: &(u8, usize)) -> u8 { s.0 }
//! #     fn hidden(&self, s: &(u8, usize)) -> usize { s.1 }
//! #     fn compose(&self, v: &u8, h: usize) -> (u8, usize) { (*v, h) }
//! #     fn initial_visible(&self, _o: Option<&u8>) -> u8 { 3 }
//! #     fn initial_hidden(&self, _v: &u8) -> Vec<f64> { vec![0.5, 0.5] }
//! #     fn next_visible(&self, v: &u8, a: &u8, _o: &u8) -> u8 { if *a == 0 && *v > 0 { v - 1 } else { 255 } }
//! #     fn hidden_likelihood(&self, v: &u8, a: &u8, h: usize, o: &u8) -> f64 {
//! #         if *a == 0 && *v > 0 { if *o as usize == h { 0.85 } else if *o < 2 { 0.15 } else { 0.0 } } else if *o == 2 { 1.0 } else { 0.0 }
//! #     }
//! # }
//! // A base policy that opens the left door at once (it sees the listens left, nothing else).
//! #[derive(Debug, Clone)]
//! struct OpenLeft;
//! impl BasePolicy<Doors> for OpenLeft {
//!     fn act<R: rand::Rng + ?Sized>(&self, _m: &Doors, _v: &u8, _b: &[f64], _rng: &mut R) -> u8 { 1 }
//! }
//!
//! let doors = Doors { actions: vec![0, 1, 2] };
//! let planning = WithBase::new(doors.clone(), OpenLeft, 100);
//! let solution = SolverParams::new().iterations(30).particles(64).seed(3).check()?.solve_mixed(&planning, |_| 1.0)?;
//! let policy = BaseController::new(&planning, &solution);
//! let e = sim::evaluate(&doors, &policy, &sim::EvalParams { episodes: 4000, max_steps: 20, seed: 1 }.check()?)?;
//! assert!(e.mean > 0.6, "{e:?}"); // the base alone earns 0.5; listening first earns more
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::hash::Hash;
use std::sync::Arc;

use pomdp_core::{Generative, MixedObservable, Policy, Pomdp, Step};
use rand::Rng;

use crate::graph::{NodeId, PolicyGraph};
use crate::solve::Solution;

/// A policy that acts on what the agent knows of a mixed-observability model's state: the visible
/// part and the exact belief over the hidden part.
///
/// Any greedy rule over the posterior (label the most likely class, read the most informative
/// feature, ...) is one, so it can seed MCVI for any [`MixedObservable`] model.
pub trait BasePolicy<M: MixedObservable + ?Sized>: Sync {
    /// The action to take when the visible part is `visible` and the hidden part has probabilities
    /// `belief` (length `model.hidden_count()`). It must be an action of `model.actions()`;
    /// randomised rules draw from `rng`.
    fn act<R: Rng + ?Sized>(&self, model: &M, visible: &M::Visible, belief: &[f64], rng: &mut R) -> M::Action;

    /// The action that ends a hand-over cut short by the rollout horizon (a recognition model
    /// classifies by the posterior, say), or `None` to leave the run unfinished. Taken once, in
    /// planning only: at execution the base runs until the episode ends.
    fn stop(&self, model: &M, visible: &M::Visible, belief: &[f64]) -> Option<M::Action> {
        let _ = (model, visible, belief);
        None
    }
}

/// The exact hidden belief after `action` and `observation` from `visible` and `belief`; the belief
/// unchanged when the observation is impossible under it (a model inconsistency, not a planning state).
pub fn next_belief<M: MixedObservable + ?Sized>(
    model: &M,
    visible: &M::Visible,
    belief: &[f64],
    action: &M::Action,
    observation: &M::Observation,
) -> Vec<f64> {
    // b'(h') ∝ p(o | v, a, h') Σ_h p(h' | v, h, a) b(h), as `MixedBelief::update`, without cloning
    // the visible part (this runs at every step of every simulation through the hand-over).
    let mut next = if model.hidden_is_static() {
        belief.to_vec()
    } else {
        let mut predicted = vec![0.0; belief.len()];
        let mut row = Vec::new();
        for (h, &p) in belief.iter().enumerate() {
            if p > 0.0 {
                row.clear();
                model.hidden_transition(visible, h, action, &mut row);
                for &(h2, q) in &row {
                    if let Some(x) = predicted.get_mut(h2) {
                        *x += p * q;
                    }
                }
            }
        }
        predicted
    };
    let mut total = 0.0;
    for (h, x) in next.iter_mut().enumerate() {
        if *x > 0.0 {
            let l = model.hidden_likelihood(visible, action, h, observation);
            *x = if l.is_finite() && l > 0.0 { *x * l } else { 0.0 };
            total += *x;
        }
    }
    if !(total > 0.0 && total.is_finite()) {
        return belief.to_vec();
    }
    next.iter_mut().for_each(|x| *x /= total);
    next
}

/// What an agent knows of a mixed-observability model's state as an episode runs: the visible part
/// and the exact belief over the hidden part ([`next_belief`]). Empty until [`Known::reset`].
#[derive(Debug)]
pub(crate) struct Known<M: MixedObservable> {
    visible: Option<M::Visible>,
    belief: Vec<f64>,
}

impl<M: MixedObservable> Clone for Known<M> {
    fn clone(&self) -> Self {
        Known { visible: self.visible.clone(), belief: self.belief.clone() }
    }
}

impl<M: MixedObservable> Default for Known<M> {
    fn default() -> Self {
        Known { visible: None, belief: Vec::new() }
    }
}

impl<M: MixedObservable> Known<M> {
    /// Start an episode that began with `initial_observation`.
    pub(crate) fn reset(&mut self, model: &M, initial_observation: Option<&M::Observation>) {
        let visible = model.initial_visible(initial_observation);
        self.belief = model.initial_hidden(&visible);
        self.visible = Some(visible);
    }

    /// The visible part and the belief now.
    ///
    /// # Panics
    /// Before [`Known::reset`] (a policy asked to act before its episode started).
    pub(crate) fn now(&self) -> (&M::Visible, &[f64]) {
        (self.visible.as_ref().expect("Policy::reset before act or observe"), &self.belief)
    }

    /// Take in `observation` after `action`.
    pub(crate) fn update(&mut self, model: &M, action: &M::Action, observation: &M::Observation) {
        let (visible, belief) = self.now();
        let belief = next_belief(model, visible, belief, action, observation);
        self.visible = Some(model.next_visible(visible, action, observation));
        self.belief = belief;
    }
}

/// An action of [`WithBase`]: one of the inner model's, or the hand-over to the base policy.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Macro<A> {
    /// An action of the inner model.
    Primitive(A),
    /// Run the base policy until the episode ends.
    Base,
}

/// A state (or visible part) of [`WithBase`]: the inner one, the exact belief over the hidden part
/// (a function of what the agent saw, so part of what it knows), and whether the base policy has
/// taken over.
///
/// After the hand-over the state keeps the inner state *at* the hand-over; the base policy's run is
/// summarised by the reward it earned.
#[derive(Debug, Clone, PartialEq)]
pub struct Handover<T> {
    /// The inner state (or visible part).
    pub inner: T,
    /// The probabilities of the hidden values given what was observed.
    pub belief: Vec<f64>,
    /// Whether the base policy has taken over (the state is then terminal).
    pub done: bool,
}

/// A mixed-observability model with the macro-action "hand over to the base policy" (see the module
/// documentation). Its actions are the inner actions in the inner order, then [`Macro::Base`]; its
/// observations are the inner ones wrapped in `Some`, and `None` for the hand-over.
#[derive(Debug, Clone)]
pub struct WithBase<M: Pomdp, P> {
    inner: M,
    base: P,
    actions: Vec<Macro<M::Action>>,
    rollout_horizon: usize,
}

impl<M: Pomdp, P> WithBase<M, P> {
    /// Add the hand-over to `base` to `inner`; a hand-over runs at most `rollout_horizon` steps.
    pub fn new(inner: M, base: P, rollout_horizon: usize) -> Self {
        let mut actions: Vec<Macro<M::Action>> = inner.actions().iter().cloned().map(Macro::Primitive).collect();
        actions.push(Macro::Base);
        WithBase { inner, base, actions, rollout_horizon }
    }

    /// The inner model.
    pub fn inner(&self) -> &M {
        &self.inner
    }

    /// The base policy.
    pub fn base(&self) -> &P {
        &self.base
    }

    /// The index of [`Macro::Base`] in [`Pomdp::actions`] (the number of inner actions).
    pub fn base_action(&self) -> usize {
        self.actions.len() - 1
    }

    /// The most steps a hand-over runs.
    pub fn rollout_horizon(&self) -> usize {
        self.rollout_horizon
    }
}

impl<M, P> WithBase<M, P>
where
    M: MixedObservable,
    P: BasePolicy<M>,
{
    /// The discounted return of the base policy from `state`, where the agent's hidden belief is
    /// `belief` (at most `rollout_horizon` steps, then its [`BasePolicy::stop`] action if the run has
    /// not ended), with the inner model generating what happens and the belief updated exactly.
    pub fn base_return<R: Rng + ?Sized>(&self, state: &M::State, belief: &[f64], rng: &mut R) -> f64 {
        let gamma = self.inner.discount();
        let mut s = state.clone();
        let mut belief = belief.to_vec();
        let (mut total, mut weight) = (0.0, 1.0);
        for _ in 0..self.rollout_horizon {
            if self.inner.is_terminal(&s) {
                return total;
            }
            let v = self.inner.visible(&s);
            let a = self.base.act(&self.inner, &v, &belief, rng);
            let step = self.inner.step(&s, &a, rng);
            total += weight * step.reward;
            weight *= gamma;
            if step.terminal {
                return total;
            }
            belief = next_belief(&self.inner, &v, &belief, &a, &step.observation);
            s = step.next;
        }
        if !self.inner.is_terminal(&s)
            && let Some(a) = self.base.stop(&self.inner, &self.inner.visible(&s), &belief)
        {
            total += weight * self.inner.step(&s, &a, rng).reward;
        }
        total
    }
}

impl<M: Pomdp, P> Pomdp for WithBase<M, P> {
    type State = Handover<M::State>;
    type Action = Macro<M::Action>;
    type Observation = Option<M::Observation>;

    fn actions(&self) -> &[Self::Action] {
        &self.actions
    }

    fn discount(&self) -> f64 {
        self.inner.discount()
    }

    fn is_terminal(&self, state: &Self::State) -> bool {
        state.done || self.inner.is_terminal(&state.inner)
    }

    fn is_available(&self, state: &Self::State, action: &Self::Action) -> bool {
        match action {
            Macro::Primitive(a) => self.inner.is_available(&state.inner, a),
            Macro::Base => true,
        }
    }
}

impl<M, P> Generative for WithBase<M, P>
where
    M: MixedObservable,
    P: BasePolicy<M>,
{
    fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> Self::State {
        let inner = self.inner.initial_state(rng);
        let o = self.inner.initial_observation(&inner);
        let belief = self.inner.initial_hidden(&self.inner.initial_visible(o.as_ref()));
        Handover { inner, belief, done: false }
    }

    fn initial_observation(&self, state: &Self::State) -> Option<Self::Observation> {
        self.inner.initial_observation(&state.inner).map(Some)
    }

    fn step<R: Rng + ?Sized>(
        &self,
        state: &Self::State,
        action: &Self::Action,
        rng: &mut R,
    ) -> Step<Self::State, Self::Observation> {
        match action {
            Macro::Primitive(a) => {
                let s = self.inner.step(&state.inner, a, rng);
                let belief = if s.terminal {
                    state.belief.clone()
                } else {
                    next_belief(&self.inner, &self.inner.visible(&state.inner), &state.belief, a, &s.observation)
                };
                Step {
                    next: Handover { inner: s.next, belief, done: state.done },
                    observation: Some(s.observation),
                    reward: s.reward,
                    terminal: s.terminal || state.done,
                }
            }
            Macro::Base => Step {
                reward: self.base_return(&state.inner, &state.belief, rng),
                next: Handover { inner: state.inner.clone(), belief: state.belief.clone(), done: true },
                observation: None,
                terminal: true,
            },
        }
    }
}

impl<M, P> MixedObservable for WithBase<M, P>
where
    M: MixedObservable,
    P: BasePolicy<M>,
{
    type Visible = Handover<M::Visible>;

    fn hidden_count(&self) -> usize {
        self.inner.hidden_count()
    }

    fn visible(&self, state: &Self::State) -> Self::Visible {
        Handover { inner: self.inner.visible(&state.inner), belief: state.belief.clone(), done: state.done }
    }

    fn hidden(&self, state: &Self::State) -> usize {
        self.inner.hidden(&state.inner)
    }

    fn compose(&self, visible: &Self::Visible, hidden: usize) -> Self::State {
        Handover {
            inner: self.inner.compose(&visible.inner, hidden),
            belief: visible.belief.clone(),
            done: visible.done,
        }
    }

    fn initial_visible(&self, initial_observation: Option<&Self::Observation>) -> Self::Visible {
        let inner = self.inner.initial_visible(initial_observation.and_then(Option::as_ref));
        let belief = self.inner.initial_hidden(&inner);
        Handover { inner, belief, done: false }
    }

    fn initial_hidden(&self, visible: &Self::Visible) -> Vec<f64> {
        self.inner.initial_hidden(&visible.inner)
    }

    fn next_visible(
        &self,
        visible: &Self::Visible,
        action: &Self::Action,
        observation: &Self::Observation,
    ) -> Self::Visible {
        match (action, observation) {
            (Macro::Primitive(a), Some(o)) => Handover {
                inner: self.inner.next_visible(&visible.inner, a, o),
                belief: next_belief(&self.inner, &visible.inner, &visible.belief, a, o),
                done: visible.done,
            },
            _ => Handover { inner: visible.inner.clone(), belief: visible.belief.clone(), done: true },
        }
    }

    fn hidden_transition(
        &self,
        visible: &Self::Visible,
        hidden: usize,
        action: &Self::Action,
        out: &mut Vec<(usize, f64)>,
    ) {
        match action {
            Macro::Primitive(a) => self.inner.hidden_transition(&visible.inner, hidden, a, out),
            Macro::Base => out.push((hidden, 1.0)),
        }
    }

    fn hidden_is_static(&self) -> bool {
        self.inner.hidden_is_static()
    }

    fn hidden_likelihood(
        &self,
        visible: &Self::Visible,
        action: &Self::Action,
        hidden_next: usize,
        observation: &Self::Observation,
    ) -> f64 {
        match (action, observation) {
            (Macro::Primitive(a), Some(o)) => self.inner.hidden_likelihood(&visible.inner, a, hidden_next, o),
            (Macro::Base, None) => 1.0,
            _ => 0.0,
        }
    }

    fn observation_distribution(
        &self,
        visible: &Self::Visible,
        action: &Self::Action,
        hidden_next: usize,
        out: &mut Vec<(Self::Observation, f64)>,
    ) -> bool {
        match action {
            Macro::Primitive(a) => {
                let mut inner = Vec::new();
                let known = self.inner.observation_distribution(&visible.inner, a, hidden_next, &mut inner);
                out.extend(inner.into_iter().map(|(o, p)| (Some(o), p)));
                known
            }
            Macro::Base => {
                out.push((None, 1.0));
                true
            }
        }
    }

    /// The inner model's for primitive actions; `None` for the hand-over, whose reward is the base
    /// policy's return (simulated).
    fn expected_reward(&self, visible: &Self::Visible, hidden: usize, action: &Self::Action) -> Option<f64> {
        match action {
            Macro::Primitive(a) => self.inner.expected_reward(&visible.inner, hidden, a),
            Macro::Base => None,
        }
    }

    fn hash_visible<H: std::hash::Hasher>(&self, visible: &Self::Visible, state: &mut H) -> bool {
        use std::hash::Hash;
        visible.done.hash(state);
        visible.belief.iter().for_each(|p| p.to_bits().hash(state));
        self.inner.hash_visible(&visible.inner, state)
    }

    /// The same status and base belief (bit for bit), and inner parts the inner model deems
    /// equivalent.
    fn equivalent_visible(&self, a: &Self::Visible, b: &Self::Visible) -> bool {
        a.done == b.done
            && a.belief.len() == b.belief.len()
            && a.belief.iter().zip(&b.belief).all(|(x, y)| x.to_bits() == y.to_bits())
            && self.inner.equivalent_visible(&a.inner, &b.inner)
    }
}

/// Runs a graph solved on [`WithBase`] in the inner model: it follows the graph until a node takes the
/// hand-over action, or names an action the model does not offer at the visible part (for every
/// hidden value; an edge of an observation that no backup sampled can lead to such a node), then asks
/// the base policy at every step, keeping the visible part up to date.
///
/// Clones share the graph.
#[derive(Debug)]
pub struct BaseController<M: MixedObservable, P> {
    graph: Arc<PolicyGraph<Option<M::Observation>>>,
    base: P,
    base_action: usize,
    current: NodeId,
    known: Known<M>,
    handed_over: bool,
}

impl<M: MixedObservable, P: Clone> Clone for BaseController<M, P> {
    fn clone(&self) -> Self {
        BaseController {
            graph: Arc::clone(&self.graph),
            base: self.base.clone(),
            base_action: self.base_action,
            current: self.current,
            known: self.known.clone(),
            handed_over: self.handed_over,
        }
    }
}

impl<M, P> BaseController<M, P>
where
    M: MixedObservable,
    P: BasePolicy<M> + Clone,
{
    /// The controller of `solution`, solved on `planning`.
    pub fn new(planning: &WithBase<M, P>, solution: &Solution<Option<M::Observation>>) -> Self {
        Self::from_graph(Arc::new(solution.graph.clone()), planning.base().clone(), planning.base_action())
    }

    /// The controller of a graph whose action `base_action` is the hand-over (a graph read back from
    /// JSON, for instance).
    pub fn from_graph(graph: Arc<PolicyGraph<Option<M::Observation>>>, base: P, base_action: usize) -> Self {
        let current = graph.default_start();
        BaseController { graph, base, base_action, current, known: Known::default(), handed_over: false }
    }

    /// The base policy alone as a controller of `planning`: a graph of one node that hands over at
    /// once.
    ///
    /// # Errors
    /// Never for a model with at least one action (from [`PolicyGraph::from_parts`]).
    pub fn base_alone(planning: &WithBase<M, P>) -> crate::Result<Self> {
        let hand_over = planning.base_action();
        let node = crate::graph::GraphNode { action: hand_over, edges: Vec::new(), default: 0 };
        let graph = PolicyGraph::from_parts(hand_over + 1, vec![node], Vec::new(), 0)?;
        Ok(Self::from_graph(Arc::new(graph), planning.base().clone(), hand_over))
    }

    /// The graph's action that hands over to the base policy.
    pub fn base_action(&self) -> usize {
        self.base_action
    }

    /// Whether every start node hands over at once: the controller is then the base policy alone.
    pub fn is_base_alone(&self) -> bool {
        let g = &*self.graph;
        g.node(g.default_start()).action == self.base_action
            && g.start_nodes().iter().all(|(_, n)| g.node(*n).action == self.base_action)
    }

    /// Whether the base policy has taken over in this episode.
    pub fn handed_over(&self) -> bool {
        self.handed_over
    }

    /// The graph.
    pub fn graph(&self) -> &PolicyGraph<Option<M::Observation>> {
        &self.graph
    }
}

/// A solved graph and its base policy alone, run on the same fresh episodes of the inner model
/// ([`check_against_base`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BaseCheck {
    /// The episodes each ran.
    pub episodes: usize,
    /// The graph's mean discounted return.
    pub graph: f64,
    /// The base policy's mean discounted return alone.
    pub base: f64,
    /// The half-width of the 95% interval of `base`.
    pub base_ci95: f64,
    /// The mean of the paired differences, graph minus base, episode by episode.
    pub difference: f64,
    /// The half-width of the 95% interval of `difference`.
    pub ci95: f64,
    /// How many looks at the data the decision is spread over (1 for [`check_against_base`], 2 when
    /// [`check_against_base_in_two_looks`] took its second look); the interval the decision uses is
    /// widened to keep the chance of keeping a graph that is no better at 2.5% over all looks.
    pub looks: usize,
}

/// The one-sided normal quantiles of 2.5% / k (Bonferroni over k looks), k = 1..=4.
const LOOK_Z: [f64; 4] = [1.959_964, 2.241_403, 2.393_980, 2.497_705];

impl BaseCheck {
    /// The half-width the decision uses: `ci95` for one look, widened by the Bonferroni quantile
    /// over [`BaseCheck::looks`] looks.
    pub fn decision_half_width(&self) -> f64 {
        let z = LOOK_Z[self.looks.clamp(1, LOOK_Z.len()) - 1];
        self.ci95 * z / LOOK_Z[0]
    }

    /// Whether the graph's gain over its base is confirmed: the paired interval (widened over the
    /// looks, [`BaseCheck::decision_half_width`]) lies above 0.
    pub fn graph_wins(&self) -> bool {
        self.difference - self.decision_half_width() > 0.0
    }
}

/// Keep a graph solved from a base policy only where fresh episodes confirm that it does better
/// than the base alone.
///
/// A backup picks, at each belief, the action whose *sampled* value is the largest. With few
/// particles and many actions the largest of many noisy estimates is biased upwards, so a solved
/// graph can take over from its base where it is in fact no better, even in the planning model, and
/// the solver's L(b0), estimated on the same samples, inherits the bias. This check runs
/// `controller` and [`BaseController::base_alone`] on the episodes of `plan` in `planning`'s inner
/// model (the same seeds, so each pair of episodes starts from the same state) and returns the graph
/// when the paired difference's 95% interval lies above 0 ([`BaseCheck::graph_wins`]), the base alone
/// otherwise, with what was measured. A graph that hands over at once is returned as it is, with no
/// check.
///
/// ```
/// use mcvi_solver::base::{check_against_base, BaseController, BasePolicy, WithBase};
/// # use pomdp_core::{Generative, MixedObservable, Pomdp, Step};
/// # use rand::{Rng, RngExt};
/// # #[derive(Debug, Clone)]
/// # struct Doors { actions: Vec<u8> }
/// # impl Pomdp for Doors {
/// #     type State = (u8, usize); type Action = u8; type Observation = u8;
/// #     fn actions(&self) -> &[u8] { &self.actions }
/// #     fn discount(&self) -> f64 { 1.0 }
/// #     fn is_terminal(&self, s: &(u8, usize)) -> bool { s.0 == 255 }
/// # }
/// # impl Generative for Doors {
/// #     fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> (u8, usize) { (3, rng.random_range(0..2)) }
/// #     fn step<R: Rng + ?Sized>(&self, s: &(u8, usize), a: &u8, rng: &mut R) -> Step<(u8, usize), u8> {
/// #         match a {
/// #             0 if s.0 > 0 => {
/// #                 let right = rng.random_bool(0.85);
/// #                 Step { next: (s.0 - 1, s.1), observation: if right { s.1 as u8 } else { 1 - s.1 as u8 }, reward: -0.1, terminal: false }
/// #             }
/// #             0 => Step { next: (255, s.1), observation: 2, reward: 0.0, terminal: true },
/// #             _ => Step { next: (255, s.1), observation: 2, reward: if (*a - 1) as usize == s.1 { 1.0 } else { 0.0 }, terminal: true },
/// #         }
/// #     }
/// # }
/// # impl MixedObservable for Doors {
/// #     type Visible = u8;
/// #     fn hidden_count(&self) -> usize { 2 }
/// #     fn visible(&self, s: &(u8, usize)) -> u8 { s.0 }
/// #     fn hidden(&self, s: &(u8, usize)) -> usize { s.1 }
/// #     fn compose(&self, v: &u8, h: usize) -> (u8, usize) { (*v, h) }
/// #     fn initial_visible(&self, _o: Option<&u8>) -> u8 { 3 }
/// #     fn initial_hidden(&self, _v: &u8) -> Vec<f64> { vec![0.5, 0.5] }
/// #     fn next_visible(&self, v: &u8, a: &u8, _o: &u8) -> u8 { if *a == 0 && *v > 0 { v - 1 } else { 255 } }
/// #     fn hidden_likelihood(&self, v: &u8, a: &u8, h: usize, o: &u8) -> f64 {
/// #         if *a == 0 && *v > 0 { if *o as usize == h { 0.85 } else if *o < 2 { 0.15 } else { 0.0 } } else if *o == 2 { 1.0 } else { 0.0 }
/// #     }
/// # }
/// // Two doors, a treasure behind one, an 85% reliable "listen" (action 0): the base opens the left
/// // door at once and earns 0.5.
/// #[derive(Debug, Clone)]
/// struct OpenLeft;
/// impl BasePolicy<Doors> for OpenLeft {
///     fn act<R: rand::Rng + ?Sized>(&self, _m: &Doors, _v: &u8, _b: &[f64], _rng: &mut R) -> u8 { 1 }
/// }
/// let planning = WithBase::new(Doors { actions: vec![0, 1, 2] }, OpenLeft, 100);
/// let plan = pomdp_core::sim::EvalParams { episodes: 4000, max_steps: 20, seed: 1 }.check()?;
/// let solution = mcvi_solver::SolverParams::new().iterations(30).particles(64).seed(3).check()?.solve_mixed(&planning, |_| 1.0)?;
/// // Listening first is clearly better: the graph is kept.
/// let (kept, check) = check_against_base(&planning, BaseController::new(&planning, &solution), &plan)?;
/// let check = check.expect("the graph listens first");
/// assert!(check.graph_wins() && !kept.is_base_alone(), "{check:?}");
/// // A "graph" that only repeats the base's choice gains nothing: the base alone is returned.
/// let same = mcvi_solver::PolicyGraph::from_parts(
///     4,
///     vec![mcvi_solver::GraphNode { action: 1, edges: Vec::new(), default: 0 }],
///     Vec::new(),
///     0,
/// )?;
/// let copy = BaseController::from_graph(std::sync::Arc::new(same), OpenLeft, planning.base_action());
/// let (kept, check) = check_against_base(&planning, copy, &plan)?;
/// assert!(kept.is_base_alone() && !check.expect("checked").graph_wins());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
///
/// # Errors
/// From the simulations ([`pomdp_core::sim::simulate_many`]) and [`BaseController::base_alone`].
pub fn check_against_base<M, P>(
    planning: &WithBase<M, P>,
    controller: BaseController<M, P>,
    plan: &pomdp_core::sim::EvalPlan,
) -> crate::Result<(BaseController<M, P>, Option<BaseCheck>)>
where
    M: MixedObservable + Sync,
    M::Observation: Clone + Eq + Hash,
    P: BasePolicy<M> + Clone + Send + Sync,
    BaseController<M, P>: Send + Sync,
{
    if controller.is_base_alone() {
        return Ok((controller, None));
    }
    let alone = BaseController::base_alone(planning)?;
    let check = paired_check(planning, &controller, &alone, plan, 1)?;
    Ok((if check.graph_wins() { controller } else { alone }, Some(check)))
}

/// [`check_against_base`] that looks twice: first on the first `first` episodes of `plan`, then,
/// only when the graph's mean gain there is positive but not yet confirmed, on all of `plan`'s
/// episodes (the first `first` among them: episode `i` has the same seed in both looks).
///
/// Cheap models can afford many episodes, so a small real gain is confirmed there, while a graph
/// that loses on the first look costs no more than one look. Each look's decision uses the
/// Bonferroni quantile over two looks ([`BaseCheck::decision_half_width`]), so the chance of keeping
/// a graph that is no better than its base stays at 2.5%. With `first >= plan.episodes` this is a
/// single look at the one-look quantile, as [`check_against_base`].
///
/// ```
/// use mcvi_solver::base::{check_against_base_in_two_looks, BaseController, BasePolicy, WithBase};
/// # use pomdp_core::{Generative, MixedObservable, Pomdp, Step};
/// # use rand::{Rng, RngExt};
/// # #[derive(Debug, Clone)]
/// # struct Doors { actions: Vec<u8> }
/// # impl Pomdp for Doors {
/// #     type State = (u8, usize); type Action = u8; type Observation = u8;
/// #     fn actions(&self) -> &[u8] { &self.actions }
/// #     fn discount(&self) -> f64 { 1.0 }
/// #     fn is_terminal(&self, s: &(u8, usize)) -> bool { s.0 == 255 }
/// # }
/// # impl Generative for Doors {
/// #     fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> (u8, usize) { (3, rng.random_range(0..2)) }
/// #     fn step<R: Rng + ?Sized>(&self, s: &(u8, usize), a: &u8, rng: &mut R) -> Step<(u8, usize), u8> {
/// #         match a {
/// #             0 if s.0 > 0 => {
/// #                 let right = rng.random_bool(0.85);
/// #                 Step { next: (s.0 - 1, s.1), observation: if right { s.1 as u8 } else { 1 - s.1 as u8 }, reward: -0.1, terminal: false }
/// #             }
/// #             0 => Step { next: (255, s.1), observation: 2, reward: 0.0, terminal: true },
/// #             _ => Step { next: (255, s.1), observation: 2, reward: if (*a - 1) as usize == s.1 { 1.0 } else { 0.0 }, terminal: true },
/// #         }
/// #     }
/// # }
/// # impl MixedObservable for Doors {
/// #     type Visible = u8;
/// #     fn hidden_count(&self) -> usize { 2 }
/// #     fn visible(&self, s: &(u8, usize)) -> u8 { s.0 }
/// #     fn hidden(&self, s: &(u8, usize)) -> usize { s.1 }
/// #     fn compose(&self, v: &u8, h: usize) -> (u8, usize) { (*v, h) }
/// #     fn initial_visible(&self, _o: Option<&u8>) -> u8 { 3 }
/// #     fn initial_hidden(&self, _v: &u8) -> Vec<f64> { vec![0.5, 0.5] }
/// #     fn next_visible(&self, v: &u8, a: &u8, _o: &u8) -> u8 { if *a == 0 && *v > 0 { v - 1 } else { 255 } }
/// #     fn hidden_likelihood(&self, v: &u8, a: &u8, h: usize, o: &u8) -> f64 {
/// #         if *a == 0 && *v > 0 { if *o as usize == h { 0.85 } else if *o < 2 { 0.15 } else { 0.0 } } else if *o == 2 { 1.0 } else { 0.0 }
/// #     }
/// # }
/// # #[derive(Debug, Clone)]
/// # struct OpenLeft;
/// # impl BasePolicy<Doors> for OpenLeft {
/// #     fn act<R: rand::Rng + ?Sized>(&self, _m: &Doors, _v: &u8, _b: &[f64], _rng: &mut R) -> u8 { 1 }
/// # }
/// // The doors of `check_against_base`'s example: opening the left door at once earns 0.5, listening
/// // first is clearly better, so the first look of 200 episodes already confirms the graph.
/// let planning = WithBase::new(Doors { actions: vec![0, 1, 2] }, OpenLeft, 100);
/// let plan = pomdp_core::sim::EvalParams { episodes: 4000, max_steps: 20, seed: 1 }.check()?;
/// let solution = mcvi_solver::SolverParams::new().iterations(30).particles(64).seed(3).check()?.solve_mixed(&planning, |_| 1.0)?;
/// let (kept, check) = check_against_base_in_two_looks(&planning, BaseController::new(&planning, &solution), &plan, 200)?;
/// let check = check.expect("the graph listens first");
/// assert!(!kept.is_base_alone() && check.episodes == 200 && check.looks == 2, "{check:?}");
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
///
/// # Errors
/// As [`check_against_base`].
pub fn check_against_base_in_two_looks<M, P>(
    planning: &WithBase<M, P>,
    controller: BaseController<M, P>,
    plan: &pomdp_core::sim::EvalPlan,
    first: usize,
) -> crate::Result<(BaseController<M, P>, Option<BaseCheck>)>
where
    M: MixedObservable + Sync,
    M::Observation: Clone + Eq + Hash,
    P: BasePolicy<M> + Clone + Send + Sync,
    BaseController<M, P>: Send + Sync,
{
    let all = plan.params();
    if first >= all.episodes {
        return check_against_base(planning, controller, plan);
    }
    if controller.is_base_alone() {
        return Ok((controller, None));
    }
    let alone = BaseController::base_alone(planning)?;
    let early = pomdp_core::sim::EvalParams { episodes: first.max(1), ..*all }.check()?;
    let check = paired_check(planning, &controller, &alone, &early, 2)?;
    if check.graph_wins() {
        return Ok((controller, Some(check)));
    }
    if check.difference <= 0.0 {
        return Ok((alone, Some(check)));
    }
    let check = paired_check(planning, &controller, &alone, plan, 2)?;
    Ok((if check.graph_wins() { controller } else { alone }, Some(check)))
}

/// The graph and the base alone on the episodes of `plan`, paired episode by episode.
fn paired_check<M, P>(
    planning: &WithBase<M, P>,
    controller: &BaseController<M, P>,
    alone: &BaseController<M, P>,
    plan: &pomdp_core::sim::EvalPlan,
    looks: usize,
) -> crate::Result<BaseCheck>
where
    M: MixedObservable + Sync,
    M::Observation: Clone + Eq + Hash,
    P: BasePolicy<M> + Clone + Send + Sync,
    BaseController<M, P>: Send + Sync,
{
    let returns = |c: &BaseController<M, P>| {
        pomdp_core::sim::simulate_many(planning.inner(), c, plan, |_, o| o.discounted_return)
    };
    let graph = returns(controller)?;
    let base = returns(alone)?;
    let differences: Vec<f64> = graph.iter().zip(&base).map(|(g, b)| g - b).collect();
    let (difference, _, ci95) = pomdp_core::sim::mean_ci95(&differences);
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let (base_mean, _, base_ci95) = pomdp_core::sim::mean_ci95(&base);
    Ok(BaseCheck { episodes: graph.len(), graph: mean(&graph), base: base_mean, base_ci95, difference, ci95, looks })
}

impl<M, P> Policy<M> for BaseController<M, P>
where
    M: MixedObservable,
    M::Observation: Clone + Eq + Hash,
    P: BasePolicy<M> + Clone,
{
    fn reset<R: Rng + ?Sized>(
        &mut self,
        model: &M,
        initial_observation: Option<&M::Observation>,
        _rng: &mut R,
    ) -> pomdp_core::Result<()> {
        let key = initial_observation.map(|o| Some(o.clone()));
        self.current = self.graph.start_node(key.as_ref());
        self.known.reset(model, initial_observation);
        self.handed_over = false;
        Ok(())
    }

    fn act<R: Rng + ?Sized>(&mut self, model: &M, rng: &mut R) -> M::Action {
        let (visible, belief) = self.known.now();
        if !self.handed_over {
            let a = self.graph.node(self.current).action;
            if a != self.base_action {
                let action = &model.actions()[a];
                // A node reached through an edge of an observation no backup sampled may name an action
                // that is not offered here; the base takes over instead of breaking the model's rules.
                let offered = (0..model.hidden_count()).all(|h| model.is_available(&model.compose(visible, h), action));
                if offered {
                    return action.clone();
                }
            }
            self.handed_over = true;
        }
        self.base.act(model, visible, belief, rng)
    }

    fn observe<R: Rng + ?Sized>(
        &mut self,
        model: &M,
        action: &M::Action,
        observation: &M::Observation,
        _rng: &mut R,
    ) -> pomdp_core::Result<()> {
        self.known.update(model, action, observation);
        if !self.handed_over {
            self.current = self.graph.next(self.current, &Some(observation.clone()));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pomdp_core::rng::stream;

    #[test]
    fn next_belief_is_the_exact_update() {
        use crate::family::{RecAction, Recognition, RecognitionSpec};
        let m = Recognition::new(RecognitionSpec { classes: 4, ..RecognitionSpec::smallest(9) }).unwrap();
        let v = m.initial_visible(None);
        let b = vec![0.1, 0.2, 0.3, 0.4];
        for o in 0..3 {
            let a = RecAction::Observe(1);
            let exact = pomdp_core::MixedBelief::new(v, b.clone()).unwrap().update(&m, &a, &o).unwrap();
            let fast = next_belief(&m, &v, &b, &a, &o);
            for (x, y) in exact.hidden().iter().zip(&fast) {
                assert!((x - y).abs() < 1e-12, "{:?} vs {fast:?}", exact.hidden());
            }
        }
        // An impossible observation leaves the belief as it was.
        assert_eq!(next_belief(&m, &v, &b, &RecAction::Move(1), &0), b);
    }

    /// A counter that pays 1 per step until it reaches 0 (visible), with a hidden coin that does
    /// nothing; action 0 counts down, action 1 stops.
    #[derive(Debug, Clone)]
    struct Countdown;
    impl Pomdp for Countdown {
        type State = (u32, usize);
        type Action = u8;
        type Observation = u8;
        fn actions(&self) -> &[u8] {
            &[0, 1]
        }
        fn discount(&self) -> f64 {
            0.5
        }
        fn is_terminal(&self, s: &(u32, usize)) -> bool {
            s.0 == 0
        }
    }
    impl Generative for Countdown {
        fn initial_state<R: Rng + ?Sized>(&self, _rng: &mut R) -> (u32, usize) {
            (4, 0)
        }
        fn step<R: Rng + ?Sized>(&self, s: &(u32, usize), a: &u8, _rng: &mut R) -> Step<(u32, usize), u8> {
            if *a == 0 {
                Step { next: (s.0 - 1, s.1), observation: 0, reward: 1.0, terminal: s.0 == 1 }
            } else {
                Step { next: (0, s.1), observation: 0, reward: 0.0, terminal: true }
            }
        }
    }
    impl MixedObservable for Countdown {
        type Visible = u32;
        fn hidden_count(&self) -> usize {
            2
        }
        fn visible(&self, s: &(u32, usize)) -> u32 {
            s.0
        }
        fn hidden(&self, s: &(u32, usize)) -> usize {
            s.1
        }
        fn compose(&self, v: &u32, h: usize) -> (u32, usize) {
            (*v, h)
        }
        fn initial_visible(&self, _: Option<&u8>) -> u32 {
            4
        }
        fn initial_hidden(&self, _: &u32) -> Vec<f64> {
            vec![0.5, 0.5]
        }
        fn next_visible(&self, v: &u32, a: &u8, _: &u8) -> u32 {
            if *a == 0 { v - 1 } else { 0 }
        }
        fn hidden_likelihood(&self, _: &u32, _: &u8, _: usize, o: &u8) -> f64 {
            if *o == 0 { 1.0 } else { 0.0 }
        }
    }
    #[derive(Debug, Clone)]
    struct Always(u8);
    impl BasePolicy<Countdown> for Always {
        fn act<R: Rng + ?Sized>(&self, _: &Countdown, _: &u32, _: &[f64], _: &mut R) -> u8 {
            self.0
        }
    }

    /// Counts down, and when cut short counts once more.
    #[derive(Debug, Clone)]
    struct StopByCounting;
    impl BasePolicy<Countdown> for StopByCounting {
        fn act<R: Rng + ?Sized>(&self, _: &Countdown, _: &u32, _: &[f64], _: &mut R) -> u8 {
            0
        }
        fn stop(&self, _: &Countdown, _: &u32, _: &[f64]) -> Option<u8> {
            Some(0)
        }
    }

    #[test]
    fn hand_over_pays_the_discounted_return_of_the_base_and_ends() {
        let m = WithBase::new(Countdown, Always(0), 100);
        assert_eq!(m.actions(), &[Macro::Primitive(0), Macro::Primitive(1), Macro::Base]);
        let s = m.initial_state(&mut stream(0, 0));
        let step = m.step(&s, &Macro::Base, &mut stream(0, 1));
        // 1 + 0.5 + 0.25 + 0.125
        assert_eq!(step.reward, 1.875);
        assert!(step.terminal && m.is_terminal(&step.next));
        assert_eq!(m.visible(&step.next), m.next_visible(&m.visible(&s), &Macro::Base, &None));
        // A short rollout horizon truncates the run.
        let short = WithBase::new(Countdown, Always(0), 2);
        assert_eq!(short.step(&s, &Macro::Base, &mut stream(0, 1)).reward, 1.5);
        // ... and a base with a stop action ends it with that action (one more count: + 0.25).
        let stopping = WithBase::new(Countdown, StopByCounting, 2);
        assert_eq!(stopping.step(&s, &Macro::Base, &mut stream(0, 1)).reward, 1.75);
    }

    #[test]
    fn primitive_steps_are_the_inner_model_s() {
        let m = WithBase::new(Countdown, Always(1), 100);
        let s = m.initial_state(&mut stream(0, 0));
        let step = m.step(&s, &Macro::Primitive(0), &mut stream(0, 1));
        assert_eq!(step.next.inner, (3, 0));
        assert_eq!(step.observation, Some(0));
        assert!(!step.terminal);
        assert_eq!(m.visible(&step.next), m.next_visible(&m.visible(&s), &Macro::Primitive(0), &Some(0)));
        assert_eq!(m.hidden_likelihood(&m.visible(&s), &Macro::Base, 1, &None), 1.0);
        assert_eq!(m.hidden_likelihood(&m.visible(&s), &Macro::Base, 1, &Some(0)), 0.0);
    }

    #[test]
    fn the_solved_graph_is_at_least_the_base_and_the_controller_runs_it_inner() {
        // The base stops at once (value 0); counting down is worth 1.875.
        let planning = WithBase::new(Countdown, Always(1), 100);
        let solution = crate::SolverParams::new()
            .iterations(20)
            .particles(8)
            .seed(1)
            .check()
            .unwrap()
            .solve_mixed(&planning, |_| 2.0)
            .unwrap();
        assert!(solution.lower_bound > 1.8, "{}", solution.lower_bound);
        let policy = BaseController::new(&planning, &solution);
        let e = pomdp_core::sim::evaluate(
            &Countdown,
            &policy,
            &pomdp_core::sim::EvalParams { episodes: 10, max_steps: 10, seed: 0 }.check().unwrap(),
        )
        .unwrap();
        assert!((e.mean - 1.875).abs() < 1e-12, "{e:?}");
    }

    #[test]
    fn the_controller_hands_over_when_the_graph_says_so() {
        // A graph whose start node takes the hand-over (action 2): the base (count down) runs it all.
        let mut g: PolicyGraph<Option<u8>> = PolicyGraph::blind(3).unwrap();
        g.set_start(Vec::new(), 2);
        let mut policy: BaseController<Countdown, Always> = BaseController::from_graph(Arc::new(g), Always(0), 2);
        let mut rng = stream(3, 3);
        policy.reset(&Countdown, None, &mut rng).unwrap();
        assert!(!policy.handed_over());
        for _ in 0..4 {
            let a = policy.act(&Countdown, &mut rng);
            assert_eq!(a, 0);
            assert!(policy.handed_over());
            policy.observe(&Countdown, &a, &0, &mut rng).unwrap();
        }
        // Starting in the node that stops instead, the graph acts and the base never runs.
        let mut g: PolicyGraph<Option<u8>> = PolicyGraph::blind(3).unwrap();
        g.set_start(Vec::new(), 1);
        let mut policy: BaseController<Countdown, Always> = BaseController::from_graph(Arc::new(g), Always(0), 2);
        policy.reset(&Countdown, None, &mut rng).unwrap();
        assert_eq!(policy.act(&Countdown, &mut rng), 1);
        assert!(!policy.handed_over());
    }

    /// Countdown whose stop action is offered only once the counter is at most 2.
    #[derive(Debug, Clone)]
    struct LateStop;
    impl Pomdp for LateStop {
        type State = (u32, usize);
        type Action = u8;
        type Observation = u8;
        fn actions(&self) -> &[u8] {
            &[0, 1]
        }
        fn discount(&self) -> f64 {
            0.5
        }
        fn is_terminal(&self, s: &(u32, usize)) -> bool {
            s.0 == 0
        }
        fn is_available(&self, s: &(u32, usize), a: &u8) -> bool {
            *a == 0 || s.0 <= 2
        }
    }
    impl Generative for LateStop {
        fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> (u32, usize) {
            Countdown.initial_state(rng)
        }
        fn step<R: Rng + ?Sized>(&self, s: &(u32, usize), a: &u8, rng: &mut R) -> Step<(u32, usize), u8> {
            Countdown.step(s, a, rng)
        }
    }
    impl MixedObservable for LateStop {
        type Visible = u32;
        fn hidden_count(&self) -> usize {
            2
        }
        fn visible(&self, s: &(u32, usize)) -> u32 {
            s.0
        }
        fn hidden(&self, s: &(u32, usize)) -> usize {
            s.1
        }
        fn compose(&self, v: &u32, h: usize) -> (u32, usize) {
            (*v, h)
        }
        fn initial_visible(&self, o: Option<&u8>) -> u32 {
            Countdown.initial_visible(o)
        }
        fn initial_hidden(&self, v: &u32) -> Vec<f64> {
            Countdown.initial_hidden(v)
        }
        fn next_visible(&self, v: &u32, a: &u8, o: &u8) -> u32 {
            Countdown.next_visible(v, a, o)
        }
        fn hidden_likelihood(&self, v: &u32, a: &u8, h: usize, o: &u8) -> f64 {
            Countdown.hidden_likelihood(v, a, h, o)
        }
    }
    impl BasePolicy<LateStop> for Always {
        fn act<R: Rng + ?Sized>(&self, _: &LateStop, _: &u32, _: &[f64], _: &mut R) -> u8 {
            self.0
        }
    }

    #[test]
    fn the_controller_hands_over_rather_than_take_an_action_not_offered() {
        // The graph's start node stops, which is not offered at 4: the base (count down) runs instead.
        let mut g: PolicyGraph<Option<u8>> = PolicyGraph::blind(3).unwrap();
        g.set_start(Vec::new(), 1);
        let mut policy: BaseController<LateStop, Always> = BaseController::from_graph(Arc::new(g), Always(0), 2);
        let mut rng = stream(3, 4);
        policy.reset(&LateStop, None, &mut rng).unwrap();
        assert_eq!(policy.act(&LateStop, &mut rng), 0);
        assert!(policy.handed_over());
        let e = pomdp_core::sim::evaluate(
            &LateStop,
            &policy,
            &pomdp_core::sim::EvalParams { episodes: 3, max_steps: 10, seed: 0 }.check().unwrap(),
        )
        .unwrap();
        assert!((e.mean - 1.875).abs() < 1e-12, "{e:?}");
    }
}
