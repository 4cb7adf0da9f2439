//! The backend for mixed-observability models.

use pomdp_core::MixedObservable;
use pomdp_core::belief::MixedBelief;
use pomdp_core::rng::{StreamRng, stream};

use super::{Backend, Expansion, RootBelief, RootSamples, Sample, group_by_observation, step_sample};
use crate::Result;

/// The backend for mixed-observability models: exact [`MixedBelief`]s over the hidden part.
///
/// **Samples.** A backup stratifies over the hidden part: hidden value h gets max(1, round(N b(h)))
/// samples of weight b(h) / count, each composed with the known visible part and stepped once.
///
/// **Children.** For each observation o met in the samples, b_ao is the exact update and p(o | b, a)
/// is the exact Σ_h b(h) p(o | v, a, h), renormalised over the observations met (observations never
/// sampled are left out of the tree; their mass is at most what N samples could miss).
///
/// **Upper bound** ("known hidden part"): U(b) = Σ_h b(h) U(v, h), where `bound(state)` bounds the value
/// of the state when its hidden part is known. Knowing more never lowers the optimal value, so this is
/// a bound whenever `bound` is one for the fully observed problem. For the paper's POMDP-RC, where the
/// class is the hidden part and only a correct classification pays r_c, U(v, h) = r_c is such a bound for
/// any discount, including γ = 1. Without a model-supplied bound use [`sampled_reward_bound`].
///
/// ```
/// use mcvi_solver::MixedBackend;
/// let backend = MixedBackend::new(|_state: &(u8, usize)| 10.0);
/// # let _ = backend;
/// ```
#[derive(Debug, Clone)]
pub struct MixedBackend<F> {
    bound: F,
}

impl<F> MixedBackend<F> {
    /// The backend with a state-wise upper bound.
    pub fn new(bound: F) -> Self {
        MixedBackend { bound }
    }
}

impl<M, F> Backend<M> for MixedBackend<F>
where
    M: MixedObservable + Sync + ?Sized,
    F: Fn(&M::State) -> f64 + Sync,
{
    type Belief = MixedBelief<M::Visible>;

    fn root(
        &self,
        model: &M,
        samples: &RootSamples<M::State, M::Observation>,
    ) -> Result<Vec<RootBelief<M::Observation, Self::Belief>>> {
        let mut out: Vec<RootBelief<M::Observation, Self::Belief>> = Vec::new();
        for (_, o, w) in samples {
            if let Some(r) = out.iter_mut().find(|r| r.observation == *o) {
                r.weight += w;
            } else {
                out.push(RootBelief {
                    observation: o.clone(),
                    weight: *w,
                    belief: MixedBelief::initial(model, o.as_ref())?,
                });
            }
        }
        Ok(out)
    }

    fn sample(&self, model: &M, belief: &Self::Belief, rng: &mut StreamRng) -> M::State {
        belief.sample_state(model, rng)
    }

    fn draw(
        &self,
        model: &M,
        belief: &Self::Belief,
        action: usize,
        n: usize,
        seed: u64,
    ) -> Vec<Sample<M::State, M::Observation>> {
        let a = &model.actions()[action];
        let mut out = Vec::with_capacity(n + belief.hidden().len());
        let mut unit = 0u64;
        for (h, &p) in belief.hidden().iter().enumerate() {
            if p <= 0.0 {
                continue;
            }
            let m = ((n as f64 * p).round() as usize).max(1);
            let state = model.compose(&belief.visible, h);
            for _ in 0..m {
                let mut rng = stream(seed, unit);
                unit += 1;
                out.push(step_sample(model, state.clone(), a, p / m as f64, &mut rng));
            }
        }
        out
    }

    fn upper_bound(&self, model: &M, belief: &Self::Belief) -> f64 {
        belief.expectation(|h| {
            let s = model.compose(&belief.visible, h);
            if model.is_terminal(&s) { 0.0 } else { (self.bound)(&s) }
        })
    }

    fn is_terminal(&self, model: &M, belief: &Self::Belief) -> bool {
        belief
            .hidden()
            .iter()
            .enumerate()
            .all(|(h, &p)| p <= 0.0 || model.is_terminal(&model.compose(&belief.visible, h)))
    }

    fn is_available(&self, model: &M, belief: &Self::Belief, action: usize) -> bool {
        let a = &model.actions()[action];
        belief.hidden().iter().enumerate().all(|(h, &p)| {
            let s = model.compose(&belief.visible, h);
            p <= 0.0 || model.is_terminal(&s) || model.is_available(&s, a)
        })
    }

    fn expand(
        &self,
        model: &M,
        belief: &Self::Belief,
        action: usize,
        samples: &[Sample<M::State, M::Observation>],
    ) -> Result<Expansion<M::Observation, Self::Belief>> {
        let a = &model.actions()[action];
        let reward =
            samples.iter().map(|s| s.weight * s.reward).sum::<f64>() / samples.iter().map(|s| s.weight).sum::<f64>();
        let mut children = Vec::new();
        let mut total = 0.0;
        for (o, _, _) in group_by_observation(samples) {
            let (_, p) = belief.observation_weights(model, a, &o);
            if p > 0.0 && p.is_finite() {
                total += p;
                children.push((o.clone(), p, belief.update(model, a, &o)?));
            }
        }
        for c in &mut children {
            c.1 /= total;
        }
        Ok(Expansion { reward, children })
    }
}
