//! Beliefs and their updates.
//!
//! | type | over | update |
//! |---|---|---|
//! | [`DiscreteBelief`] | all states of an [`Explicit`] model, dense | exact Bayes, O(|S|²) worst case |
//! | [`SparseBelief`] | the states with positive probability | exact Bayes over reachable pairs |
//! | [`ParticleBelief`] | weighted samples of any state type | particle filter with ESS resampling |
//! | [`MixedBelief`] | the hidden part of a [`MixedObservable`] model | exact, O(|H|) when static |
//!
//! [`BeliefUpdater`] puts them behind one interface so that a belief-based policy
//! ([`crate::policy::BeliefPolicy`]) works with any of them.

mod discrete;
mod mixed;
mod particle;

use rand::Rng;

pub use discrete::{DiscreteBelief, SparseBelief, argmax};
pub use mixed::MixedBelief;
pub use particle::ParticleBelief;

use crate::Result;
use crate::model::{Explicit, Generative, MixedObservable, ObservationLikelihood, Pomdp};

/// How a belief starts and how it changes with each action and observation.
///
/// All randomness (particle propagation and resampling) comes from the `rng` argument.
pub trait BeliefUpdater<M: Pomdp + ?Sized> {
    /// The belief type.
    type Belief: Clone + Send + Sync;

    /// The belief at the start of an episode, given what the agent perceives of the initial state.
    ///
    /// # Errors
    /// When the model's initial belief is not a distribution.
    fn initial<R: Rng + ?Sized>(
        &self,
        model: &M,
        initial_observation: Option<&M::Observation>,
        rng: &mut R,
    ) -> Result<Self::Belief>;

    /// The belief after `action` produced `observation`.
    ///
    /// # Errors
    /// [`crate::Error::ImpossibleObservation`] when the observation cannot happen from `belief`.
    fn update<R: Rng + ?Sized>(
        &self,
        model: &M,
        belief: &Self::Belief,
        action: &M::Action,
        observation: &M::Observation,
        rng: &mut R,
    ) -> Result<Self::Belief>;
}

/// Exact dense updates for explicit models ([`DiscreteBelief`]).
#[derive(Debug, Clone, Copy, Default)]
pub struct ExactUpdater;

impl<M: Explicit + ?Sized> BeliefUpdater<M> for ExactUpdater {
    type Belief = DiscreteBelief;
    fn initial<R: Rng + ?Sized>(&self, model: &M, _o: Option<&usize>, _rng: &mut R) -> Result<DiscreteBelief> {
        DiscreteBelief::new(model.initial_belief().to_vec())
    }
    fn update<R: Rng + ?Sized>(
        &self,
        model: &M,
        b: &DiscreteBelief,
        a: &usize,
        o: &usize,
        _rng: &mut R,
    ) -> Result<DiscreteBelief> {
        b.update(model, *a, *o)
    }
}

/// Exact sparse updates for explicit models ([`SparseBelief`]).
#[derive(Debug, Clone, Copy, Default)]
pub struct SparseUpdater;

impl<M: Explicit + ?Sized> BeliefUpdater<M> for SparseUpdater {
    type Belief = SparseBelief;
    fn initial<R: Rng + ?Sized>(&self, model: &M, _o: Option<&usize>, _rng: &mut R) -> Result<SparseBelief> {
        Ok(SparseBelief::initial(model))
    }
    fn update<R: Rng + ?Sized>(
        &self,
        model: &M,
        b: &SparseBelief,
        a: &usize,
        o: &usize,
        _rng: &mut R,
    ) -> Result<SparseBelief> {
        b.update(model, *a, *o)
    }
}

/// Particle-filter updates ([`ParticleBelief`]) for generative models with a likelihood.
#[derive(Debug, Clone, Copy)]
pub struct ParticleUpdater {
    /// The number of particles drawn from b0.
    pub particles: usize,
    /// Resample when the effective sample size falls below this fraction of the particle count.
    pub ess_threshold: f64,
}

impl Default for ParticleUpdater {
    fn default() -> Self {
        ParticleUpdater { particles: 1000, ess_threshold: 0.5 }
    }
}

impl<M: Generative + ObservationLikelihood + ?Sized> BeliefUpdater<M> for ParticleUpdater {
    type Belief = ParticleBelief<M::State>;
    fn initial<R: Rng + ?Sized>(&self, model: &M, _o: Option<&M::Observation>, rng: &mut R) -> Result<Self::Belief> {
        ParticleBelief::from_model(model, self.particles, rng)
    }
    fn update<R: Rng + ?Sized>(
        &self,
        model: &M,
        b: &Self::Belief,
        a: &M::Action,
        o: &M::Observation,
        rng: &mut R,
    ) -> Result<Self::Belief> {
        b.update(model, a, o, self.ess_threshold, rng)
    }
}

/// Exact updates over the hidden part of a mixed-observability model ([`MixedBelief`]).
#[derive(Debug, Clone, Copy, Default)]
pub struct MixedUpdater;

impl<M: MixedObservable + ?Sized> BeliefUpdater<M> for MixedUpdater {
    type Belief = MixedBelief<M::Visible>;
    fn initial<R: Rng + ?Sized>(&self, model: &M, o: Option<&M::Observation>, _rng: &mut R) -> Result<Self::Belief> {
        MixedBelief::initial(model, o)
    }
    fn update<R: Rng + ?Sized>(
        &self,
        model: &M,
        b: &Self::Belief,
        a: &M::Action,
        o: &M::Observation,
        _rng: &mut R,
    ) -> Result<Self::Belief> {
        b.update(model, a, o)
    }
}
