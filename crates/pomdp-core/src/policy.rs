//! Policies executed online: choose an action, take an observation, repeat.

use rand::{Rng, RngExt};

use crate::Result;
use crate::belief::BeliefUpdater;
use crate::model::Pomdp;

/// A policy as it runs in an episode: it is told what the agent perceives at the start, then asked for
/// an action and told the observation that followed, until the episode ends.
///
/// Solver outputs (a policy-graph controller) and hand-written baselines implement it alike.
/// Everything random comes from the `rng` argument of [`Policy::act`].
pub trait Policy<M: Pomdp + ?Sized> {
    /// Start a new episode. `initial_observation` is [`crate::Generative::initial_observation`] of the
    /// true initial state; a policy that draws at random when it starts draws from `rng`.
    ///
    /// # Errors
    /// When the policy cannot start from what it is told (for example a belief that cannot be formed).
    fn reset<R: Rng + ?Sized>(
        &mut self,
        model: &M,
        initial_observation: Option<&M::Observation>,
        rng: &mut R,
    ) -> Result<()>;

    /// The action to take now.
    fn act<R: Rng + ?Sized>(&mut self, model: &M, rng: &mut R) -> M::Action;

    /// Take in the observation that followed `action`. A policy that draws at random while it updates
    /// (a particle filter) draws from `rng`.
    ///
    /// # Errors
    /// When the observation contradicts the policy's internal state (an impossible observation for a
    /// belief-based policy).
    fn observe<R: Rng + ?Sized>(
        &mut self,
        model: &M,
        action: &M::Action,
        observation: &M::Observation,
        rng: &mut R,
    ) -> Result<()>;
}

/// Chooses uniformly among all of the model's actions at every step: the floor every planner must beat.
#[derive(Debug, Clone, Copy, Default)]
pub struct RandomPolicy;

impl<M: Pomdp + ?Sized> Policy<M> for RandomPolicy {
    fn reset<R: Rng + ?Sized>(&mut self, _: &M, _: Option<&M::Observation>, _: &mut R) -> Result<()> {
        Ok(())
    }
    fn act<R: Rng + ?Sized>(&mut self, model: &M, rng: &mut R) -> M::Action {
        let actions = model.actions();
        actions[rng.random_range(0..actions.len())].clone()
    }
    fn observe<R: Rng + ?Sized>(&mut self, _: &M, _: &M::Action, _: &M::Observation, _: &mut R) -> Result<()> {
        Ok(())
    }
}

/// A policy that keeps a belief with an updater and maps it to an action with a rule.
///
/// # Panics
/// [`Policy::act`] and [`Policy::observe`] panic when called before [`Policy::reset`] (a misuse of the
/// episode protocol, which [`crate::sim`] never commits).
///
/// Greedy and myopic baselines (most likely state, largest information gain, QMDP) are a rule over a
/// belief; this type does the bookkeeping for them.
///
/// ```
/// use pomdp_core::{FiniteModel, belief::ExactUpdater, policy::BeliefPolicy, sim};
/// // Tiger: listen until one side is 90% likely, then open the other door.
/// let m = pomdp_core::models::tiger();
/// let policy = BeliefPolicy::new(ExactUpdater, |_m: &FiniteModel, b: &pomdp_core::belief::DiscreteBelief| {
///     let p = b.probs()[0];
///     if p > 0.9 { 2 } else if p < 0.1 { 1 } else { 0 }
/// });
/// let eval = sim::evaluate(&m, &policy, &sim::EvalParams { episodes: 2000, max_steps: 100, seed: 1 }.check().unwrap()).unwrap();
/// assert!(eval.mean > 0.0);
/// ```
pub struct BeliefPolicy<M: Pomdp + ?Sized, U: BeliefUpdater<M>, F> {
    updater: U,
    rule: F,
    belief: Option<U::Belief>,
}

impl<M: Pomdp + ?Sized, U: BeliefUpdater<M> + Clone, F: Clone> Clone for BeliefPolicy<M, U, F> {
    fn clone(&self) -> Self {
        BeliefPolicy { updater: self.updater.clone(), rule: self.rule.clone(), belief: self.belief.clone() }
    }
}

impl<M: Pomdp + ?Sized, U: BeliefUpdater<M>, F: Fn(&M, &U::Belief) -> M::Action> BeliefPolicy<M, U, F> {
    /// A policy that updates its belief with `updater` and acts by `rule(model, belief)`.
    pub fn new(updater: U, rule: F) -> Self {
        BeliefPolicy { updater, rule, belief: None }
    }

    /// The current belief (after [`Policy::reset`]).
    pub fn belief(&self) -> Option<&U::Belief> {
        self.belief.as_ref()
    }
}

impl<M, U, F> Policy<M> for BeliefPolicy<M, U, F>
where
    M: Pomdp + ?Sized,
    U: BeliefUpdater<M>,
    F: Fn(&M, &U::Belief) -> M::Action,
{
    fn reset<R: Rng + ?Sized>(
        &mut self,
        model: &M,
        initial_observation: Option<&M::Observation>,
        rng: &mut R,
    ) -> Result<()> {
        self.belief = Some(self.updater.initial(model, initial_observation, rng)?);
        Ok(())
    }

    fn act<R: Rng + ?Sized>(&mut self, model: &M, _rng: &mut R) -> M::Action {
        let b = self.belief.as_ref().expect("BeliefPolicy::act called before reset");
        (self.rule)(model, b)
    }

    fn observe<R: Rng + ?Sized>(
        &mut self,
        model: &M,
        action: &M::Action,
        observation: &M::Observation,
        rng: &mut R,
    ) -> Result<()> {
        let b = self.belief.as_ref().expect("BeliefPolicy::observe called before reset");
        self.belief = Some(self.updater.update(model, b, action, observation, rng)?);
        Ok(())
    }
}
