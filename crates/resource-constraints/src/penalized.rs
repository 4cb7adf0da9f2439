//! [`CostPenalized`]: the conventional cost-penalised POMDP of eq. (4), the baseline \[2\] (Blatt and
//! Hero).
//!
//! # The model (eq. (4))
//! Each step's reward is the inner model's reward minus the weighted costs of the action,
//!
//! ```text
//! R'(s, a) = R(s, a) - sum_i alpha_i * c_i(s, a)
//! ```
//!
//! so that, when the inner model rewards only the final classification (R_c), the return is
//! `R_c - alpha_1 n_1 - alpha_2 n_2 - ...`, the objective of eq. (4). There are no budgets and no
//! extra state: states, actions, observations, transitions, terminal states and (for a
//! [`MixedObservable`] model) beliefs are the inner model's. An episode ends only when the inner model
//! ends it; with discount 1 the model is sound only if every policy's episodes end (the inner model
//! must terminate), since nothing here caps consumption.
//!
//! # Invalid costs at run time
//! `step` cannot return an error. A cost vector of the wrong length or with a NaN, infinite or
//! negative entry makes the step's reward NaN, so that any return or mean computed from the episode is
//! NaN rather than a plausible wrong number. [`CostPenalized::try_step`] returns the typed error, and
//! [`CostPenalized::check_costs`] / [`CostPenalized::probe_costs`] validate eagerly.

use pomdp_core::{Generative, MixedObservable, ObservationLikelihood, Pomdp, Step};
use rand::Rng;

use crate::costs::{ActionCosts, Costs, probe_states};
use crate::resource::cost_problem;
use crate::{Error, ResourceKind, Result};

/// The cost-penalised model of eq. (4) (see the module documentation).
///
/// ```
/// use pomdp_core::{FiniteModel, Generative};
/// use resource_constraints::CostPenalized;
/// // One state, one action with inner reward 1 that costs (2 units, 0.5 m).
/// let m = FiniteModel::from_dense(&[vec![vec![1.0]]], &[vec![vec![1.0]]], &[vec![1.0]], vec![1.0], 0.9).unwrap();
/// let p = CostPenalized::with_table(m, vec![0.25, 2.0], vec![vec![2.0, 0.5]]).unwrap();
/// let mut rng = pomdp_core::rng::stream(0, 0);
/// let s = p.initial_state(&mut rng);
/// assert_eq!(p.step(&s, &0, &mut rng).reward, 1.0 - 0.25 * 2.0 - 2.0 * 0.5);
/// ```
#[derive(Debug, Clone)]
pub struct CostPenalized<M, C> {
    inner: M,
    costs: C,
    weights: Vec<f64>,
}

impl<M: Pomdp, C: Costs<M>> CostPenalized<M, C> {
    /// Penalise `inner`'s rewards by `weights` (alpha_i, one per cost) times `costs`.
    ///
    /// # Errors
    /// [`Error::InvalidWeight`] for a NaN, infinite or negative weight; what [`Costs::validate`] finds
    /// (a cost table without one cost per weight, say).
    pub fn new(inner: M, weights: Vec<f64>, costs: C) -> Result<Self> {
        for (index, &value) in weights.iter().enumerate() {
            if !(value.is_finite() && value >= 0.0) {
                return Err(Error::InvalidWeight { index, value });
            }
        }
        let anonymous: Vec<crate::Resource> = (0..weights.len())
            .map(|i| crate::Resource::unbounded(format!("#{i}"), "", ResourceKind::Continuous))
            .collect();
        costs.validate(&inner, &anonymous)?;
        Ok(CostPenalized { inner, costs, weights })
    }

    /// The wrapped model.
    pub fn inner(&self) -> &M {
        &self.inner
    }

    /// The weights alpha_i.
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// The cost function.
    pub fn cost_function(&self) -> &C {
        &self.costs
    }

    /// The validated costs of `action` in `state`.
    ///
    /// # Errors
    /// [`Error::CostArity`] or [`Error::InvalidCost`] (resource named `#i`).
    pub fn costs_of(&self, state: &M::State, action: &M::Action) -> Result<Vec<f64>> {
        let mut out = Vec::with_capacity(self.weights.len());
        self.costs.costs(&self.inner, state, action, &mut out);
        if out.len() != self.weights.len() {
            return Err(Error::CostArity {
                action: format!("{action:?}"),
                expected: self.weights.len(),
                got: out.len(),
            });
        }
        for (i, &c) in out.iter().enumerate() {
            if let Some(reason) = cost_problem(c, ResourceKind::Continuous) {
                return Err(Error::InvalidCost {
                    resource: format!("#{i}"),
                    action: format!("{action:?}"),
                    value: c,
                    reason,
                });
            }
        }
        Ok(out)
    }

    /// sum_i alpha_i c_i(s, a).
    ///
    /// # Errors
    /// As [`CostPenalized::costs_of`].
    pub fn penalty_of(&self, state: &M::State, action: &M::Action) -> Result<f64> {
        Ok(self.costs_of(state, action)?.iter().zip(&self.weights).map(|(c, w)| c * w).sum())
    }

    /// Check the costs of every action in every one of `states`.
    ///
    /// # Errors
    /// The first [`Error::CostArity`] or [`Error::InvalidCost`] found.
    pub fn check_costs<'a>(&self, states: impl IntoIterator<Item = &'a M::State>) -> Result<()>
    where
        M::State: 'a,
    {
        for s in states {
            for a in self.inner.actions() {
                self.costs_of(s, a)?;
            }
        }
        Ok(())
    }
}

impl<M: Pomdp> CostPenalized<M, ActionCosts> {
    /// Penalise with fixed costs per action, `table[a][i]`, validated up front.
    ///
    /// # Errors
    /// [`Error::TableShape`], [`Error::InvalidCost`] or [`Error::InvalidWeight`].
    pub fn with_table(inner: M, weights: Vec<f64>, table: Vec<Vec<f64>>) -> Result<Self> {
        let costs = ActionCosts::new(&inner, table, weights.len())?;
        CostPenalized::new(inner, weights, costs)
    }
}

impl<M: Generative, C: Costs<M>> CostPenalized<M, C> {
    /// [`Generative::step`] that reports invalid costs as an error. Otherwise identical (the same
    /// draws from `rng`).
    ///
    /// # Errors
    /// [`Error::CostArity`] or [`Error::InvalidCost`].
    pub fn try_step<R: Rng + ?Sized>(
        &self,
        state: &M::State,
        action: &M::Action,
        rng: &mut R,
    ) -> Result<Step<M::State, M::Observation>> {
        let penalty = self.penalty_of(state, action)?;
        let mut step = self.inner.step(state, action, rng);
        step.reward -= penalty;
        Ok(step)
    }

    /// Check the costs of every action along `rollouts` random walks of up to `depth` steps through the
    /// inner model.
    ///
    /// # Errors
    /// The first [`Error::CostArity`] or [`Error::InvalidCost`] found.
    pub fn probe_costs<R: Rng + ?Sized>(&self, rollouts: usize, depth: usize, rng: &mut R) -> Result<()> {
        probe_states(&self.inner, rollouts, depth, rng, |s| self.check_costs(std::iter::once(s)))
    }
}

impl<M: Pomdp, C: Costs<M>> Pomdp for CostPenalized<M, C> {
    type State = M::State;
    type Action = M::Action;
    type Observation = M::Observation;

    fn actions(&self) -> &[M::Action] {
        self.inner.actions()
    }
    fn discount(&self) -> f64 {
        self.inner.discount()
    }
    fn is_terminal(&self, state: &M::State) -> bool {
        self.inner.is_terminal(state)
    }
    fn is_available(&self, state: &M::State, action: &M::Action) -> bool {
        self.inner.is_available(state, action)
    }
}

impl<M: Generative, C: Costs<M>> Generative for CostPenalized<M, C> {
    fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> M::State {
        self.inner.initial_state(rng)
    }
    fn initial_observation(&self, state: &M::State) -> Option<M::Observation> {
        self.inner.initial_observation(state)
    }
    fn step<R: Rng + ?Sized>(
        &self,
        state: &M::State,
        action: &M::Action,
        rng: &mut R,
    ) -> Step<M::State, M::Observation> {
        let penalty = self.penalty_of(state, action).unwrap_or(f64::NAN);
        let mut step = self.inner.step(state, action, rng);
        step.reward -= penalty;
        step
    }
}

impl<M: ObservationLikelihood + Generative, C: Costs<M>> ObservationLikelihood for CostPenalized<M, C> {
    fn observation_likelihood(
        &self,
        state: &M::State,
        action: &M::Action,
        next: &M::State,
        observation: &M::Observation,
    ) -> f64 {
        self.inner.observation_likelihood(state, action, next, observation)
    }
}

impl<M: MixedObservable, C: Costs<M>> MixedObservable for CostPenalized<M, C> {
    type Visible = M::Visible;

    fn hidden_count(&self) -> usize {
        self.inner.hidden_count()
    }
    fn visible(&self, state: &M::State) -> M::Visible {
        self.inner.visible(state)
    }
    fn hidden(&self, state: &M::State) -> usize {
        self.inner.hidden(state)
    }
    fn compose(&self, visible: &M::Visible, hidden: usize) -> M::State {
        self.inner.compose(visible, hidden)
    }
    fn initial_visible(&self, initial_observation: Option<&M::Observation>) -> M::Visible {
        self.inner.initial_visible(initial_observation)
    }
    fn initial_hidden(&self, visible: &M::Visible) -> Vec<f64> {
        self.inner.initial_hidden(visible)
    }
    fn next_visible(&self, visible: &M::Visible, action: &M::Action, observation: &M::Observation) -> M::Visible {
        self.inner.next_visible(visible, action, observation)
    }
    fn hidden_transition(&self, visible: &M::Visible, hidden: usize, action: &M::Action, out: &mut Vec<(usize, f64)>) {
        self.inner.hidden_transition(visible, hidden, action, out)
    }
    fn hidden_is_static(&self) -> bool {
        self.inner.hidden_is_static()
    }
    fn hidden_likelihood(
        &self,
        visible: &M::Visible,
        action: &M::Action,
        hidden_next: usize,
        observation: &M::Observation,
    ) -> f64 {
        self.inner.hidden_likelihood(visible, action, hidden_next, observation)
    }
    fn observation_distribution(
        &self,
        visible: &M::Visible,
        action: &M::Action,
        hidden_next: usize,
        out: &mut Vec<(M::Observation, f64)>,
    ) -> bool {
        self.inner.observation_distribution(visible, action, hidden_next, out)
    }
    /// The inner expected reward minus the weighted costs of `action` in the state of `visible` and
    /// `hidden`; `None` where the inner model cannot say, or where the costs are invalid (the step's
    /// reward is then NaN, and a solver that simulates it sees that).
    fn expected_reward(&self, visible: &M::Visible, hidden: usize, action: &M::Action) -> Option<f64> {
        let reward = self.inner.expected_reward(visible, hidden, action)?;
        let penalty = self.penalty_of(&self.inner.compose(visible, hidden), action).ok()?;
        Some(reward - penalty)
    }
    fn hash_visible<H: std::hash::Hasher>(&self, visible: &M::Visible, state: &mut H) -> bool {
        self.inner.hash_visible(visible, state)
    }
    fn equivalent_visible(&self, a: &M::Visible, b: &M::Visible) -> bool {
        self.inner.equivalent_visible(a, b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pomdp_core::FiniteModel;

    fn one_state() -> FiniteModel {
        FiniteModel::from_dense(&[vec![vec![1.0]]], &[vec![vec![1.0]]], &[vec![1.0]], vec![1.0], 0.9).unwrap()
    }

    #[test]
    fn weights_are_validated() {
        for bad in [f64::NAN, f64::INFINITY, -0.1] {
            let e = CostPenalized::with_table(one_state(), vec![1.0, bad], vec![vec![1.0, 1.0]]).unwrap_err();
            assert!(matches!(e, Error::InvalidWeight { index: 1, .. }), "{e:?}");
        }
    }

    #[test]
    fn invalid_costs_poison_the_reward_and_fail_try_step() {
        let c = |_: &FiniteModel, _: &usize, _: &usize, out: &mut Vec<f64>| out.push(-1.0);
        let p = CostPenalized::new(one_state(), vec![1.0], c).unwrap();
        let mut rng = pomdp_core::rng::stream(1, 0);
        assert!(p.step(&0, &0, &mut rng).reward.is_nan());
        assert!(matches!(p.try_step(&0, &0, &mut rng), Err(Error::InvalidCost { value: -1.0, .. })));
        let arity = |_: &FiniteModel, _: &usize, _: &usize, out: &mut Vec<f64>| out.extend([1.0, 2.0]);
        let p = CostPenalized::new(one_state(), vec![1.0], arity).unwrap();
        assert!(matches!(p.check_costs([&0]), Err(Error::CostArity { expected: 1, got: 2, .. })));
        assert!(matches!(p.probe_costs(3, 3, &mut rng), Err(Error::CostArity { .. })));
    }

    #[test]
    fn zero_weights_leave_rewards_unchanged() {
        let p = CostPenalized::with_table(one_state(), vec![0.0], vec![vec![7.0]]).unwrap();
        let mut a = pomdp_core::rng::stream(2, 0);
        let mut b = pomdp_core::rng::stream(2, 0);
        assert_eq!(p.step(&0, &0, &mut a), one_state().step(&0, &0, &mut b));
    }
}
