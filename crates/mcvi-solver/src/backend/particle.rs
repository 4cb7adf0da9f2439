//! The backend for plain generative models: particle beliefs.

use pomdp_core::Generative;
use pomdp_core::belief::ParticleBelief;
use pomdp_core::rng::StreamRng;

use super::{Backend, Expansion, RootBelief, RootSamples, Sample, group_by_observation};
use crate::Result;

/// The backend for any generative model: [`ParticleBelief`]s, children made of the backup's samples
/// that produced each observation (MCVI's particle belief tree), and U(b) = Σ_i w_i U(s_i) for a
/// state-wise bound supplied by the model or by [`sampled_reward_bound`](super::sampled_reward_bound).
///
/// ```
/// use mcvi_solver::ParticleBackend;
/// let backend = ParticleBackend::new(|_s: &usize| 100.0);
/// # let _ = backend;
/// ```
#[derive(Debug, Clone)]
pub struct ParticleBackend<F> {
    bound: F,
}

impl<F> ParticleBackend<F> {
    /// The backend with a state-wise upper bound.
    pub fn new(bound: F) -> Self {
        ParticleBackend { bound }
    }
}

impl<M, F> Backend<M> for ParticleBackend<F>
where
    M: Generative + Sync + ?Sized,
    F: Fn(&M::State) -> f64 + Sync,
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
                Ok(RootBelief { observation: o, weight, belief: ParticleBelief::weighted(ps, ws)? })
            })
            .collect()
    }

    fn sample(&self, _model: &M, belief: &Self::Belief, rng: &mut StreamRng) -> M::State {
        belief.sample(rng).clone()
    }

    fn upper_bound(&self, model: &M, belief: &Self::Belief) -> f64 {
        belief.expectation(|s| if model.is_terminal(s) { 0.0 } else { (self.bound)(s) })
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
            children.push((o, w / total, ParticleBelief::weighted(ps, ws)?));
        }
        Ok(Expansion { reward, children })
    }
}
