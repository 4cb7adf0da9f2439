//! [`Lifted`]: run a policy made for another model (the inner model, or its cost-penalised form) on
//! the budgeted model, to evaluate baselines under budgets.

use pomdp_core::{Policy, Pomdp};
use rand::Rng;

use crate::budgeted::{Budgeted, RcObservation};
use crate::costs::Costs;

/// A policy for model `N` (with the same actions and observations as the budgeted model's inner model)
/// run on a [`Budgeted`] model: it is reset and told observations in `N`'s terms.
///
/// The lifted policy knows nothing of budgets and ignores masks: this is how a budget-blind baseline
/// (the cost-penalised POMDP \[2\], a greedy rule) is evaluated against the budgets, as Table 4 does.
///
/// ```
/// use pomdp_core::{FiniteModel, policy::RandomPolicy, sim::{EvalParams, evaluate}};
/// use resource_constraints::{Budgeted, Lifted, Resource};
/// let m = FiniteModel::from_dense(&[vec![vec![1.0]]], &[vec![vec![1.0]]], &[vec![0.0]], vec![1.0], 1.0).unwrap();
/// let rc = Budgeted::with_table(m.clone(), vec![Resource::integer("n", "count", 4).unwrap()], vec![vec![1.0]], -5.0).unwrap();
/// // The one action costs 1 of a budget of 4: the fifth step is refused with r_p = -5.
/// let e = evaluate(&rc, &Lifted::new(RandomPolicy, &m), &EvalParams { episodes: 3, max_steps: 100, seed: 0 }.check().unwrap()).unwrap();
/// assert_eq!((e.mean, e.mean_steps), (-5.0, 5.0));
/// ```
pub struct Lifted<'a, P, N: ?Sized> {
    policy: P,
    model: &'a N,
}

// Written out so that cloning needs only `P: Clone` (the model is borrowed).
impl<P: Clone, N: ?Sized> Clone for Lifted<'_, P, N> {
    fn clone(&self) -> Self {
        Lifted { policy: self.policy.clone(), model: self.model }
    }
}

impl<P: std::fmt::Debug, N: ?Sized> std::fmt::Debug for Lifted<'_, P, N> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Lifted").field("policy", &self.policy).finish_non_exhaustive()
    }
}

impl<'a, P, N: ?Sized> Lifted<'a, P, N> {
    /// Run `policy`, made for `model`, on a budgeted model.
    pub fn new(policy: P, model: &'a N) -> Self {
        Lifted { policy, model }
    }

    /// The wrapped policy.
    pub fn policy(&self) -> &P {
        &self.policy
    }
}

impl<M, C, P, N> Policy<Budgeted<M, C>> for Lifted<'_, P, N>
where
    M: Pomdp,
    C: Costs<M>,
    N: Pomdp<Action = M::Action, Observation = M::Observation> + ?Sized,
    P: Policy<N>,
{
    fn reset<R: Rng + ?Sized>(
        &mut self,
        _: &Budgeted<M, C>,
        o: Option<&RcObservation<M::Observation>>,
        rng: &mut R,
    ) -> pomdp_core::Result<()> {
        self.policy.reset(self.model, o.and_then(RcObservation::inner), rng)
    }

    fn act<R: Rng + ?Sized>(&mut self, _: &Budgeted<M, C>, rng: &mut R) -> M::Action {
        self.policy.act(self.model, rng)
    }

    fn observe<R: Rng + ?Sized>(
        &mut self,
        _: &Budgeted<M, C>,
        action: &M::Action,
        observation: &RcObservation<M::Observation>,
        rng: &mut R,
    ) -> pomdp_core::Result<()> {
        match observation {
            RcObservation::Inner(o) => self.policy.observe(self.model, action, o, rng),
            // A refusal ends the episode, so the simulator never reports it; nothing to learn anyway.
            RcObservation::Refused => Ok(()),
        }
    }
}
