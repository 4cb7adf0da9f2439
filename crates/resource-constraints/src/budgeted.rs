//! [`Budgeted`]: the POMDP-RC of Sec. 3.1, a wrapper that puts remaining budgets into the state.
//!
//! # The model (eqs. (3), (5), (6))
//! The state of the wrapped model is augmented with the remaining budgets `B_1..B_K`, initialised to
//! the budgets beta_i. With `c_i(s, a)` the cost of action `a` in state `s`, a step from
//! `(s, b)` with action `a` is:
//!
//! ```text
//! if b_i - c_i(s, a) < 0 for some i:      (s, b) -> s_T             reward r_p        (the action is refused)
//! otherwise:                              s -> s' as the inner model, b'_i = b_i - c_i(s, a),
//!                                         reward = R_inner(s, a)    if a is a classify action
//!                                                  0                otherwise
//! ```
//!
//! so that a non-zero reward comes only at the end of an episode (eq. (6)), the inner model's own
//! sensing costs are replaced by the budgets, and maximising the return maximises the recognition
//! reward subject to `n_i <= beta_i` (eq. (5)) as long as `r_p` is prohibitive.
//!
//! # Decisions the paper leaves open
//! - **Which actions classify.** By default ([`Classify::InnerTerminal`]) an action classifies when the
//!   inner step ends the inner episode: in the paper's basic model (eq. (3)) exactly the classify
//!   actions lead to s_T, and this needs no extra input from the user and works for models whose action
//!   type has no notion of kind. [`Budgeted::classify_actions`] names them explicitly instead (by index
//!   into `actions()`), for inner models with other terminating actions.
//! - **A classify action that itself exceeds a budget** is refused like any other action (r_p,
//!   terminal, the inner reward is not paid). Eq. (6) never penalises a classify action because the
//!   paper's classify actions cost nothing; when one does cost something, paying its reward would let
//!   the final action break the constraint of eq. (5).
//! - **A refused action is not executed**: its cost is not charged, the inner state and the remaining
//!   budgets are kept, the status becomes [`Status::Depleted`] naming the first resource it would have
//!   exceeded, and the observation is [`RcObservation::Refused`]. So a stored remaining budget is never
//!   negative, and the consumption accounted for is exactly the sum of the costs of the executed
//!   actions.
//! - **Invalid costs at run time.** `step` cannot return an error. A cost vector of the wrong length
//!   or with a NaN, infinite, negative or (for an integer resource) fractional entry is treated as a
//!   refusal with status [`Status::InvalidCost`] and reward r_p: the episode ends and the accounting
//!   counts it separately from depletions, so it cannot pass silently. [`Budgeted::try_step`] returns
//!   the typed error instead, and [`Budgeted::check_costs`] / [`Budgeted::probe_costs`] validate costs
//!   eagerly on given or sampled states.
//! - **Non-classify rewards of the inner model** are dropped by default (eq. (6));
//!   [`NonClassifyReward::Inner`] keeps them (for an inner model whose intermediate rewards are not
//!   sensing costs).
//!
//! # Masking mode (not in the paper)
//! With [`Mode::Masking`], [`Pomdp::is_available`] offers only the actions whose costs fit the
//! remaining budgets (and that the inner model offers), so an offered action never draws r_p. A masked
//! model needs a solver and a policy that honour `is_available`; an action taken against the mask is
//! still refused with r_p, so the model stays well defined. When no action fits (the inner model should
//! keep a free classify action to prevent that) nothing is offered.
//!
//! # Mixed observability
//! When the inner model is [`MixedObservable`] and the costs depend on the visible part only
//! ([`VisibleCosts`]), the wrapper is [`MixedObservable`] too with visible part [`BudgetedVisible`]:
//! the inner visible part, the remaining budgets and the status. Budgets are known to the agent (the
//! paper, Sec. 3.2: only the class is hidden), so beliefs stay exact over the inner hidden part.

use pomdp_core::{Generative, MixedObservable, ObservationLikelihood, Pomdp, Step};
use rand::Rng;

use crate::amounts::{Amounts, with_scratch};
use crate::costs::{ActionCosts, Costs, VisibleCosts, probe_states};
use crate::resource::{Resource, charge_all, check_costs};
use crate::{Error, Result};

/// Whether the episode is still running or how the budget wrapper ended it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Status {
    /// Running (or ended by the inner model).
    Active,
    /// Ended because an action would have driven the budget of resource `resource` below zero.
    Depleted {
        /// The index of the first resource the refused action would have exceeded.
        resource: usize,
    },
    /// Ended because the cost function produced an invalid cost vector.
    InvalidCost,
}

/// A state of the budgeted model: the inner state, the remaining budgets, the status.
///
/// With the `serde` feature it is written as `{"inner", "remaining", "consumed", "status"}`; reading
/// checks that the parts hold together (one consumed amount per remaining budget, none negative or
/// NaN, a [`Status::Depleted`] naming an existing resource), not that they fit a particular model:
/// give the remaining budgets to [`Budgeted::state`] for that.
///
/// ```
/// # #[cfg(feature = "serde")] {
/// use pomdp_core::FiniteModel;
/// use resource_constraints::{Budgeted, BudgetedState, Resource};
/// let m = FiniteModel::from_dense(&[vec![vec![1.0]]], &[vec![vec![1.0]]], &[vec![0.0]], vec![1.0], 1.0).unwrap();
/// let rc = Budgeted::with_table(m, vec![Resource::integer("n", "count", 4).unwrap()], vec![vec![1.0]], -5.0).unwrap();
/// let s = rc.state(0, vec![3.0]).unwrap();
/// let json = serde_json::to_string(&s).unwrap();
/// assert_eq!(json, r#"{"inner":0,"remaining":[3.0],"consumed":[1.0],"status":"Active"}"#);
/// assert_eq!(serde_json::from_str::<BudgetedState<usize>>(&json).unwrap(), s);
/// assert!(serde_json::from_str::<BudgetedState<usize>>(&json.replace("3.0", "-3.0")).is_err());
/// # }
/// ```
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(try_from = "BudgetedParts<S>", bound(deserialize = "S: serde::Deserialize<'de>"))
)]
pub struct BudgetedState<S> {
    inner: S,
    remaining: Amounts,
    consumed: Amounts,
    status: Status,
}

/// The fields of a [`BudgetedState`] or a [`BudgetedVisible`] as read, before [`check_parts`].
#[cfg(feature = "serde")]
#[derive(serde::Deserialize)]
struct BudgetedParts<S> {
    inner: S,
    remaining: Amounts,
    consumed: Amounts,
    status: Status,
}

/// Whether budgets read from outside hold together: one consumed amount per remaining budget, no
/// negative or NaN amount, a depletion that names an existing resource.
#[cfg(feature = "serde")]
fn check_parts(remaining: &Amounts, consumed: &Amounts, status: Status) -> Result<()> {
    let bad = |field, index, value, reason| Error::InvalidState { field, index, value, reason };
    if consumed.len() != remaining.len() {
        return Err(bad("consumed", consumed.len(), remaining.len() as f64, "not one entry per remaining budget"));
    }
    for (field, amounts) in [("remaining", remaining), ("consumed", consumed)] {
        if let Some(i) = amounts.iter().position(|x| x.is_nan() || *x < 0.0) {
            return Err(bad(field, i, amounts[i], "negative or NaN"));
        }
    }
    match status {
        Status::Depleted { resource } if resource >= remaining.len() => {
            Err(bad("status", resource, resource as f64, "a depletion of a resource that does not exist"))
        }
        _ => Ok(()),
    }
}

#[cfg(feature = "serde")]
impl<S> TryFrom<BudgetedParts<S>> for BudgetedState<S> {
    type Error = Error;
    fn try_from(p: BudgetedParts<S>) -> Result<Self> {
        check_parts(&p.remaining, &p.consumed, p.status)?;
        Ok(BudgetedState { inner: p.inner, remaining: p.remaining, consumed: p.consumed, status: p.status })
    }
}

#[cfg(feature = "serde")]
impl<V> TryFrom<BudgetedParts<V>> for BudgetedVisible<V> {
    type Error = Error;
    fn try_from(p: BudgetedParts<V>) -> Result<Self> {
        check_parts(&p.remaining, &p.consumed, p.status)?;
        Ok(BudgetedVisible { inner: p.inner, remaining: p.remaining, consumed: p.consumed, status: p.status })
    }
}

impl<S> BudgetedState<S> {
    /// The inner model's state.
    pub fn inner(&self) -> &S {
        &self.inner
    }
    /// The remaining budget of each resource, never negative.
    pub fn remaining(&self) -> &[f64] {
        &self.remaining
    }
    /// What each resource has consumed so far: the sum of the costs of the executed actions, added in
    /// order (kept beside the remaining budget so that it stays exact when a budget is huge).
    pub fn consumed(&self) -> &[f64] {
        &self.consumed
    }
    /// The status.
    pub fn status(&self) -> Status {
        self.status
    }
    /// Whether the wrapper ended the episode because a budget would have been exceeded.
    pub fn is_depleted(&self) -> bool {
        matches!(self.status, Status::Depleted { .. })
    }
}

/// The visible part of a budgeted mixed-observability state.
///
/// With the `serde` feature it is written and checked on reading as [`BudgetedState`] is.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(try_from = "BudgetedParts<V>", bound(deserialize = "V: serde::Deserialize<'de>"))
)]
pub struct BudgetedVisible<V> {
    /// The inner model's visible part.
    pub inner: V,
    /// The remaining budgets.
    pub remaining: Amounts,
    /// The consumption so far (see [`BudgetedState::consumed`]).
    pub consumed: Amounts,
    /// The status.
    pub status: Status,
}

/// An observation of the budgeted model.
///
/// ```
/// # #[cfg(feature = "serde")] {
/// use resource_constraints::RcObservation;
/// let seen = [RcObservation::Inner(3u8), RcObservation::Refused];
/// let json = serde_json::to_string(&seen).unwrap();
/// assert_eq!(json, r#"[{"Inner":3},"Refused"]"#);
/// assert_eq!(serde_json::from_str::<[RcObservation<u8>; 2]>(&json).unwrap(), seen);
/// # }
/// ```
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum RcObservation<O> {
    /// The inner model's observation after an executed action.
    Inner(O),
    /// The action was refused (a budget would have been exceeded, or its costs were invalid); the
    /// episode has ended.
    Refused,
}

impl<O> RcObservation<O> {
    /// The inner observation, if the action was executed.
    pub fn inner(&self) -> Option<&O> {
        match self {
            RcObservation::Inner(o) => Some(o),
            RcObservation::Refused => None,
        }
    }
}

/// The step type of a budgeted model wrapping `M`.
pub type RcStep<M> = Step<BudgetedState<<M as Pomdp>::State>, RcObservation<<M as Pomdp>::Observation>>;

/// How over-budget actions are handled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Mode {
    /// The paper's form: every action is offered, and an over-budget one ends the episode with r_p.
    #[default]
    Penalty,
    /// Only actions that fit the remaining budgets are offered ([`Pomdp::is_available`]).
    Masking,
}

/// Which actions are classify actions (whose inner reward is kept).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Classify {
    /// An action classifies when the inner step ends the inner episode (`Step::terminal`).
    #[default]
    InnerTerminal,
    /// `mask[a]` for the action of index `a` in `actions()`.
    Actions(Vec<bool>),
}

/// What happens to the inner model's reward for actions that do not classify.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum NonClassifyReward {
    /// Replaced by zero, as in eq. (6): budgets take the place of sensing costs.
    #[default]
    Zero,
    /// Kept.
    Inner,
}

/// The budget-augmented model POMDP-RC (see the module documentation for the exact semantics).
///
/// ```
/// use pomdp_core::{FiniteModel, Generative, Pomdp};
/// use resource_constraints::{ActionCosts, Budgeted, RcObservation, Resource, Status};
/// // One state, action 0 "observe" (reward -1 in the inner model), action 1 "classify" (ends, +10).
/// // State 1 is terminal. t[a][s][s'], o[a][s'][o], r[s][a].
/// let t = vec![vec![vec![1.0, 0.0], vec![0.0, 1.0]], vec![vec![0.0, 1.0], vec![0.0, 1.0]]];
/// let o = vec![vec![vec![1.0]; 2]; 2];
/// let r = vec![vec![-1.0, 10.0], vec![0.0, 0.0]];
/// let inner = FiniteModel::from_dense(&t, &o, &r, vec![1.0, 0.0], 1.0).unwrap().with_terminal_states(&[1]).unwrap();
/// let costs = ActionCosts::new(&inner, vec![vec![1.0], vec![0.0]], 1).unwrap();
/// let rc = Budgeted::new(inner, vec![Resource::integer("observations", "count", 2).unwrap()], costs, -5.0).unwrap();
///
/// let mut rng = pomdp_core::rng::stream(0, 0);
/// let s0 = rc.initial_state(&mut rng);
/// let s1 = rc.step(&s0, &0, &mut rng);
/// assert_eq!((s1.reward, s1.next.remaining()), (0.0, &[1.0][..])); // sensing cost replaced by the budget
/// let s2 = rc.step(&s1.next, &0, &mut rng);
/// assert_eq!(s2.next.remaining(), &[0.0]);
/// let s3 = rc.step(&s2.next, &0, &mut rng);                           // a third observation: refused
/// assert_eq!((s3.reward, s3.terminal, s3.observation), (-5.0, true, RcObservation::Refused));
/// assert_eq!(s3.next.status(), Status::Depleted { resource: 0 });
/// let c = rc.step(&s2.next, &1, &mut rng);                            // classifying keeps the reward
/// assert_eq!((c.reward, c.terminal), (10.0, true));
/// ```
#[derive(Debug, Clone)]
pub struct Budgeted<M, C> {
    inner: M,
    costs: C,
    resources: Vec<Resource>,
    budgets: Amounts,
    penalty: f64,
    mode: Mode,
    classify: Classify,
    non_classify: NonClassifyReward,
}

impl<M: Pomdp, C: Costs<M>> Budgeted<M, C> {
    /// Wrap `inner` with `resources` (budgets beta_i), the cost function `costs` and the prohibitive
    /// penalty `penalty` (r_p). Penalty mode, [`Classify::InnerTerminal`], [`NonClassifyReward::Zero`].
    ///
    /// # Errors
    /// [`Error::InvalidPenalty`] unless `penalty` is finite and negative; [`Error::TooManyResources`]
    /// for more than [`crate::MAX_RESOURCES`] resources; what [`Costs::validate`] finds (a cost table
    /// of the wrong shape or with invalid entries).
    pub fn new(inner: M, resources: Vec<Resource>, costs: C, penalty: f64) -> Result<Self> {
        if !(penalty.is_finite() && penalty < 0.0) {
            return Err(Error::InvalidPenalty { value: penalty });
        }
        let budgets: Vec<f64> = resources.iter().map(Resource::budget).collect();
        let budgets = Amounts::new(&budgets)?;
        costs.validate(&inner, &resources)?;
        Ok(Budgeted {
            inner,
            costs,
            resources,
            budgets,
            penalty,
            mode: Mode::Penalty,
            classify: Classify::InnerTerminal,
            non_classify: NonClassifyReward::Zero,
        })
    }

    /// Choose penalty or masking mode.
    ///
    /// ```
    /// # use pomdp_core::FiniteModel;
    /// # use resource_constraints::{Budgeted, Resource};
    /// # let m = FiniteModel::from_dense(&vec![vec![vec![1.0]]; 2], &vec![vec![vec![1.0]]; 2], &[vec![0.0, 1.0]], vec![1.0], 1.0).unwrap();
    /// # let budget = || vec![Resource::integer("n", "count", 1).unwrap()];
    /// use pomdp_core::Pomdp;
    /// use resource_constraints::Mode;
    /// // Action 0 costs 1 of a budget of 1, action 1 is free.
    /// let rc = Budgeted::with_table(m, budget(), vec![vec![1.0], vec![0.0]], -5.0).unwrap().with_mode(Mode::Masking);
    /// let full = rc.start(0);
    /// let empty = rc.state(0, vec![0.0]).unwrap();
    /// assert!(rc.is_available(&full, &0) && !rc.is_available(&empty, &0) && rc.is_available(&empty, &1));
    /// ```
    pub fn with_mode(mut self, mode: Mode) -> Self {
        self.mode = mode;
        self
    }

    /// Keep or drop the inner reward of non-classify actions.
    pub fn with_non_classify_reward(mut self, rule: NonClassifyReward) -> Self {
        self.non_classify = rule;
        self
    }

    /// Name the classify actions by their indices in `actions()`; all others are move or observe
    /// actions.
    ///
    /// ```
    /// # use pomdp_core::FiniteModel;
    /// # use resource_constraints::{Budgeted, Resource};
    /// # let m = FiniteModel::from_dense(&vec![vec![vec![1.0]]; 2], &vec![vec![vec![1.0]]; 2], &[vec![0.0, 1.0]], vec![1.0], 1.0).unwrap();
    /// # let budget = || vec![Resource::integer("n", "count", 1).unwrap()];
    /// use pomdp_core::Generative;
    /// // Action 1 classifies (inner reward 1) without ending the inner episode: declared explicitly.
    /// let rc = Budgeted::with_table(m.clone(), budget(), vec![vec![0.0], vec![0.0]], -5.0).unwrap();
    /// let mut rng = pomdp_core::rng::stream(0, 0);
    /// assert_eq!(rc.step(&rc.start(0), &1, &mut rng).reward, 0.0);
    /// let rc = rc.classify_actions(&[1]).unwrap();
    /// assert_eq!(rc.step(&rc.start(0), &1, &mut rng).reward, 1.0);
    /// assert!(Budgeted::with_table(m, budget(), vec![vec![0.0], vec![0.0]], -5.0).unwrap().classify_actions(&[2]).is_err());
    /// ```
    ///
    /// # Errors
    /// [`Error::ActionIndex`] for an index outside the action list.
    pub fn classify_actions(mut self, indices: &[usize]) -> Result<Self> {
        let count = self.inner.actions().len();
        let mut mask = vec![false; count];
        for &a in indices {
            *mask.get_mut(a).ok_or(Error::ActionIndex { index: a, count })? = true;
        }
        self.classify = Classify::Actions(mask);
        Ok(self)
    }

    /// Name the classify actions by a predicate over the actions (evaluated once, here).
    pub fn classify_by(mut self, is_classify: impl Fn(&M::Action) -> bool) -> Self {
        self.classify = Classify::Actions(self.inner.actions().iter().map(is_classify).collect());
        self
    }

    /// The wrapped model.
    pub fn inner(&self) -> &M {
        &self.inner
    }
    /// The resources.
    pub fn resources(&self) -> &[Resource] {
        &self.resources
    }
    /// The cost function.
    pub fn cost_function(&self) -> &C {
        &self.costs
    }
    /// r_p.
    pub fn penalty(&self) -> f64 {
        self.penalty
    }
    /// The mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }
    /// The classify rule.
    pub fn classify(&self) -> &Classify {
        &self.classify
    }

    /// The budgeted state with inner state `inner` and full budgets.
    pub fn start(&self, inner: M::State) -> BudgetedState<M::State> {
        BudgetedState {
            inner,
            remaining: self.budgets,
            consumed: Amounts::zeros(self.budgets.len()),
            status: Status::Active,
        }
    }

    /// A running budgeted state with the given remaining budgets (for solvers and tests that start
    /// elsewhere than at full budgets). Its consumption is taken to be `beta_i - remaining_i`.
    ///
    /// # Errors
    /// [`Error::InvalidRemaining`] when `remaining` does not have one entry per resource or an entry is
    /// outside `[0, beta_i]` or fractional for an integer resource.
    pub fn state(&self, inner: M::State, remaining: Vec<f64>) -> Result<BudgetedState<M::State>> {
        if remaining.len() != self.resources.len() {
            return Err(Error::InvalidRemaining {
                resource: "*".into(),
                value: remaining.len() as f64,
                reason: "not one remaining budget per resource",
            });
        }
        self.resources.iter().zip(&remaining).try_for_each(|(r, &b)| r.check_remaining(b))?;
        let consumed: Vec<f64> = self.budgets.iter().zip(&remaining).map(|(b, r)| b - r).collect();
        Ok(BudgetedState {
            inner,
            remaining: Amounts::from_slice(&remaining),
            consumed: Amounts::from_slice(&consumed),
            status: Status::Active,
        })
    }

    /// The validated costs of `action` in inner state `state`.
    ///
    /// # Errors
    /// [`Error::CostArity`] or [`Error::InvalidCost`].
    pub fn costs_of(&self, state: &M::State, action: &M::Action) -> Result<Vec<f64>> {
        let mut out = Vec::with_capacity(self.resources.len());
        self.costs.costs(&self.inner, state, action, &mut out);
        check_costs(&self.resources, &out, action)?;
        Ok(out)
    }

    /// Charge `action` in place to the budgets `remaining` and `consumed` with the costs `fill`
    /// pushes, or say why the action is refused (the amounts are then not to be used).
    /// Allocation-free and small-result on the hot path.
    fn charge(
        &self,
        remaining: &mut Amounts,
        consumed: &mut Amounts,
        action: &M::Action,
        fill: impl FnOnce(&mut Vec<f64>),
    ) -> Result<(), Refusal> {
        with_scratch(|costs| {
            fill(costs);
            if check_costs(&self.resources, costs, action).is_err() {
                return Err(Refusal::Invalid);
            }
            charge_all(&self.resources, remaining.as_mut_slice(), consumed.as_mut_slice(), costs)
                .map_err(Refusal::Exceeds)
        })
    }

    fn charge_state(
        &self,
        state: &BudgetedState<M::State>,
        action: &M::Action,
        remaining: &mut Amounts,
        consumed: &mut Amounts,
    ) -> Result<(), Refusal> {
        self.charge(remaining, consumed, action, |out| self.costs.costs(&self.inner, &state.inner, action, out))
    }

    /// Check the costs of every action in every one of `states` (inner states).
    ///
    /// ```
    /// # use pomdp_core::FiniteModel;
    /// # use resource_constraints::{Budgeted, Resource};
    /// # let m = FiniteModel::from_dense(&vec![vec![vec![1.0]]; 2], &vec![vec![vec![1.0]]; 2], &[vec![0.0, 1.0]], vec![1.0], 1.0).unwrap();
    /// # let budget = || vec![Resource::integer("n", "count", 1).unwrap()];
    /// use resource_constraints::Error;
    /// // A cost function that returns NaN in state 0: found eagerly, reported by `try_step`, and
    /// // treated as a flagged refusal by `step`.
    /// let c = |_: &FiniteModel, _: &usize, _: &usize, out: &mut Vec<f64>| out.push(f64::NAN);
    /// let rc = Budgeted::new(m, budget(), c, -5.0).unwrap();
    /// assert!(matches!(rc.check_costs([&0]), Err(Error::InvalidCost { .. })));
    /// let mut rng = pomdp_core::rng::stream(0, 0);
    /// assert!(rc.probe_costs(4, 4, &mut rng).is_err());
    /// assert!(rc.try_step(&rc.start(0), &0, &mut rng).is_err());
    /// use pomdp_core::Generative;
    /// let s = rc.step(&rc.start(0), &0, &mut rng);
    /// assert_eq!((s.reward, s.terminal, s.next.status()), (-5.0, true, resource_constraints::Status::InvalidCost));
    /// ```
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

    /// Whether `action` fits the remaining budgets of `state` (false for invalid costs and for
    /// finished states).
    pub fn fits(&self, state: &BudgetedState<M::State>, action: &M::Action) -> bool {
        let (mut remaining, mut consumed) = (state.remaining, state.consumed);
        state.status == Status::Active && self.charge_state(state, action, &mut remaining, &mut consumed).is_ok()
    }

    /// Whether the costs `costs` (one per resource) fit the remaining budgets `remaining` under this
    /// model's rules: exact for integer resources, with [`crate::CONTINUOUS_TOLERANCE`] for continuous
    /// ones (see [`crate::resource`]). False when either slice does not have one entry per resource or
    /// a cost is invalid for its resource.
    ///
    /// This is the test behind [`Budgeted::fits`] for costs a caller has computed itself, such as the
    /// sum of a move and the reading after it, which no single action of the model costs.
    ///
    /// ```
    /// use pomdp_core::FiniteModel;
    /// use resource_constraints::{Budgeted, Resource};
    /// let m = FiniteModel::from_dense(&[vec![vec![1.0]]], &[vec![vec![1.0]]], &[vec![0.0]], vec![1.0], 1.0).unwrap();
    /// let resources = vec![Resource::continuous("distance", "m", 0.3).unwrap(), Resource::integer("n", "count", 2).unwrap()];
    /// let rc = Budgeted::with_table(m, resources, vec![vec![0.1, 1.0]], -5.0).unwrap();
    /// assert!(rc.fits_costs(&[0.3, 2.0], &[0.1 + 0.2, 2.0]));  // 0.1 + 0.2 > 0.3 by round-off only
    /// assert!(!rc.fits_costs(&[0.3, 2.0], &[0.31, 1.0]));
    /// assert!(!rc.fits_costs(&[0.3, 2.0], &[0.0, 3.0]));
    /// assert!(!rc.fits_costs(&[0.3, 2.0], &[0.0, 0.5]));        // not a whole number of readings
    /// assert!(!rc.fits_costs(&[0.3, 2.0], &[0.0]));             // not one cost per resource
    /// ```
    pub fn fits_costs(&self, remaining: &[f64], costs: &[f64]) -> bool {
        remaining.len() == self.resources.len()
            && check_costs(&self.resources, costs, &"").is_ok()
            && self.resources.iter().zip(remaining).zip(costs).all(|((r, &b), &c)| r.deduct(b, c).is_some())
    }

    fn is_classify(&self, action: &M::Action, inner_terminal: bool) -> bool {
        match &self.classify {
            Classify::InnerTerminal => inner_terminal,
            Classify::Actions(mask) => {
                self.inner.actions().iter().position(|x| x == action).is_some_and(|a| mask.get(a) == Some(&true))
            }
        }
    }

    fn refused(
        &self,
        state: &BudgetedState<M::State>,
        status: Status,
    ) -> Step<BudgetedState<M::State>, RcObservation<M::Observation>> {
        Step {
            next: BudgetedState {
                inner: state.inner.clone(),
                remaining: state.remaining,
                consumed: state.consumed,
                status,
            },
            observation: RcObservation::Refused,
            reward: self.penalty,
            terminal: true,
        }
    }
}

impl<M: Pomdp> Budgeted<M, ActionCosts> {
    /// Wrap `inner` with fixed costs per action, `table[a][i]` for action index `a` and resource `i`,
    /// validating the whole table up front.
    ///
    /// ```
    /// use pomdp_core::FiniteModel;
    /// use resource_constraints::{Budgeted, Error, Resource};
    /// let m = FiniteModel::from_dense(&[vec![vec![1.0]]], &[vec![vec![1.0]]], &[vec![0.0]], vec![1.0], 1.0).unwrap();
    /// let r = || vec![Resource::integer("memory", "units", 8).unwrap()];
    /// assert!(Budgeted::with_table(m.clone(), r(), vec![vec![4.0]], -5.0).is_ok());
    /// // Wrong arity: two costs for one resource.
    /// assert!(matches!(Budgeted::with_table(m.clone(), r(), vec![vec![4.0, 1.0]], -5.0), Err(Error::TableShape { .. })));
    /// // A fractional cost for an integer resource.
    /// assert!(matches!(Budgeted::with_table(m, r(), vec![vec![0.5]], -5.0), Err(Error::InvalidCost { .. })));
    /// ```
    ///
    /// # Errors
    /// [`Error::TableShape`] for a table of the wrong shape, [`Error::InvalidCost`] for an entry that
    /// is not a valid cost of its resource, and the errors of [`Budgeted::new`].
    pub fn with_table(inner: M, resources: Vec<Resource>, table: Vec<Vec<f64>>, penalty: f64) -> Result<Self> {
        let costs = ActionCosts::new(&inner, table, resources.len())?;
        Budgeted::new(inner, resources, costs, penalty)
    }
}

impl<M: Generative, C: Costs<M>> Budgeted<M, C> {
    /// [`Generative::step`] that reports invalid costs as an error instead of ending the episode with
    /// [`Status::InvalidCost`]. Otherwise identical (the same draws from `rng`).
    ///
    /// # Errors
    /// [`Error::CostArity`] or [`Error::InvalidCost`] for the costs of `action` in `state`.
    pub fn try_step<R: Rng + ?Sized>(
        &self,
        state: &BudgetedState<M::State>,
        action: &M::Action,
        rng: &mut R,
    ) -> Result<RcStep<M>> {
        if state.status != Status::Active {
            // A finished episode stays finished and earns nothing.
            return Ok(Step { next: state.clone(), observation: RcObservation::Refused, reward: 0.0, terminal: true });
        }
        let (mut remaining, mut consumed) = (state.remaining, state.consumed);
        match self.charge_state(state, action, &mut remaining, &mut consumed) {
            Ok(()) => {}
            // Recompute the costs to build the error (the hot path does not format anything).
            Err(Refusal::Invalid) => {
                return Err(self.costs_of(&state.inner, action).err().unwrap_or_else(|| Error::InvalidCost {
                    resource: "*".into(),
                    action: format!("{action:?}"),
                    value: f64::NAN,
                    reason: "cost function is not deterministic",
                }));
            }
            Err(Refusal::Exceeds(resource)) => return Ok(self.refused(state, Status::Depleted { resource })),
        }
        let inner = self.inner.step(&state.inner, action, rng);
        let keep = self.non_classify == NonClassifyReward::Inner || self.is_classify(action, inner.terminal);
        Ok(Step {
            next: BudgetedState { inner: inner.next, remaining, consumed, status: Status::Active },
            observation: RcObservation::Inner(inner.observation),
            reward: if keep { inner.reward } else { 0.0 },
            terminal: inner.terminal,
        })
    }

    /// Check the costs of every action along `rollouts` random walks of up to `depth` steps through the
    /// inner model (uniform over the inner model's available actions), initial states included.
    ///
    /// # Errors
    /// The first [`Error::CostArity`] or [`Error::InvalidCost`] found.
    pub fn probe_costs<R: Rng + ?Sized>(&self, rollouts: usize, depth: usize, rng: &mut R) -> Result<()> {
        probe_states(&self.inner, rollouts, depth, rng, |s| self.check_costs(std::iter::once(s)))
    }
}

impl<M: Pomdp, C: Costs<M>> Pomdp for Budgeted<M, C> {
    type State = BudgetedState<M::State>;
    type Action = M::Action;
    type Observation = RcObservation<M::Observation>;

    fn actions(&self) -> &[M::Action] {
        self.inner.actions()
    }

    fn discount(&self) -> f64 {
        self.inner.discount()
    }

    fn is_terminal(&self, state: &Self::State) -> bool {
        state.status != Status::Active || self.inner.is_terminal(&state.inner)
    }

    fn is_available(&self, state: &Self::State, action: &M::Action) -> bool {
        self.inner.is_available(&state.inner, action) && (self.mode == Mode::Penalty || self.fits(state, action))
    }
}

impl<M: Generative, C: Costs<M>> Generative for Budgeted<M, C> {
    fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> Self::State {
        self.start(self.inner.initial_state(rng))
    }

    fn initial_observation(&self, state: &Self::State) -> Option<Self::Observation> {
        self.inner.initial_observation(&state.inner).map(RcObservation::Inner)
    }

    fn step<R: Rng + ?Sized>(
        &self,
        state: &Self::State,
        action: &M::Action,
        rng: &mut R,
    ) -> Step<Self::State, Self::Observation> {
        match self.try_step(state, action, rng) {
            Ok(step) => step,
            Err(_) => self.refused(state, Status::InvalidCost),
        }
    }
}

impl<M: ObservationLikelihood + Generative, C: Costs<M>> ObservationLikelihood for Budgeted<M, C> {
    fn observation_likelihood(
        &self,
        state: &Self::State,
        action: &M::Action,
        next: &Self::State,
        observation: &Self::Observation,
    ) -> f64 {
        let executed = state.status == Status::Active && next.status == Status::Active;
        match (observation, executed) {
            (RcObservation::Inner(o), true) => self.inner.observation_likelihood(&state.inner, action, &next.inner, o),
            (RcObservation::Refused, false) => 1.0,
            _ => 0.0,
        }
    }
}

impl<M: MixedObservable, C: VisibleCosts<M>> Budgeted<M, C> {
    /// Whether `action` fits the remaining budgets of the visible part `visible` (false for invalid
    /// costs and for finished episodes): [`Budgeted::fits`] for a rule that holds a belief over the
    /// hidden part ([`pomdp_core::MixedBelief`]) and so knows only the visible part. The costs are
    /// the [`VisibleCosts`] of `action` from `visible.inner`, so the answer is the same as
    /// [`Budgeted::fits`] on any state with this visible part.
    ///
    /// Like [`Budgeted::fits`] it says nothing of whether the inner model offers the action
    /// ([`Pomdp::is_available`] needs the whole state).
    ///
    /// ```
    /// use pomdp_core::{Generative, MixedBelief, MixedObservable, Pomdp, Step};
    /// use resource_constraints::{Budgeted, FromVisible, Resource};
    /// use rand::Rng;
    /// // A hidden coin (0 or 1) and nothing visible. Action 0 "peek" costs one reading; 1 "guess" is free.
    /// struct Coin { actions: Vec<u8> }
    /// impl Pomdp for Coin {
    ///     type State = usize; type Action = u8; type Observation = u8;
    ///     fn actions(&self) -> &[u8] { &self.actions }
    ///     fn discount(&self) -> f64 { 1.0 }
    /// }
    /// impl Generative for Coin {
    ///     fn initial_state<R: Rng + ?Sized>(&self, _: &mut R) -> usize { 0 }
    ///     fn step<R: Rng + ?Sized>(&self, s: &usize, a: &u8, _: &mut R) -> Step<usize, u8> {
    ///         Step { next: *s, observation: *s as u8, reward: 0.0, terminal: *a == 1 }
    ///     }
    /// }
    /// impl MixedObservable for Coin {
    ///     type Visible = ();
    ///     fn hidden_count(&self) -> usize { 2 }
    ///     fn visible(&self, _: &usize) {}
    ///     fn hidden(&self, s: &usize) -> usize { *s }
    ///     fn compose(&self, _: &(), h: usize) -> usize { h }
    ///     fn initial_visible(&self, _: Option<&u8>) {}
    ///     fn initial_hidden(&self, _: &()) -> Vec<f64> { vec![0.5, 0.5] }
    ///     fn next_visible(&self, _: &(), _: &u8, _: &u8) {}
    ///     fn hidden_likelihood(&self, _: &(), a: &u8, h: usize, o: &u8) -> f64 {
    ///         if *a == 1 || usize::from(*o) == h { 1.0 } else { 0.0 }
    ///     }
    /// }
    /// let cost = FromVisible(|_: &Coin, _: &(), a: &u8, out: &mut Vec<f64>| out.push(if *a == 0 { 1.0 } else { 0.0 }));
    /// let readings = Resource::integer("readings", "count", 1).unwrap();
    /// let rc = Budgeted::new(Coin { actions: vec![0, 1] }, vec![readings], cost, -5.0).unwrap();
    ///
    /// // A belief-level rule: peek while the budget allows, then guess.
    /// let b = MixedBelief::initial(&rc, None).unwrap();
    /// assert!(rc.fits_visible(&b.visible, &0));
    /// let b = b.update(&rc, &0, &resource_constraints::RcObservation::Inner(1)).unwrap();
    /// assert_eq!(b.hidden(), &[0.0, 1.0]);
    /// assert_eq!(&b.visible.remaining[..], &[0.0]);
    /// assert!(!rc.fits_visible(&b.visible, &0) && rc.fits_visible(&b.visible, &1));
    /// ```
    pub fn fits_visible(&self, visible: &BudgetedVisible<M::Visible>, action: &M::Action) -> bool {
        self.visible_outcome(visible, action).is_ok()
    }

    /// What a step from visible part `visible` with `action` does to the budgets: the new remaining
    /// budgets, or the status that refuses the action.
    fn visible_outcome(
        &self,
        visible: &BudgetedVisible<M::Visible>,
        action: &M::Action,
    ) -> Result<(Amounts, Amounts), Status> {
        if visible.status != Status::Active {
            return Err(visible.status);
        }
        let (mut remaining, mut consumed) = (visible.remaining, visible.consumed);
        self.charge(&mut remaining, &mut consumed, action, |out| {
            self.costs.visible_costs(&self.inner, &visible.inner, action, out)
        })
        .map(|()| (remaining, consumed))
        .map_err(|r| match r {
            Refusal::Invalid => Status::InvalidCost,
            Refusal::Exceeds(resource) => Status::Depleted { resource },
        })
    }
}

impl<M: MixedObservable, C: VisibleCosts<M>> MixedObservable for Budgeted<M, C> {
    type Visible = BudgetedVisible<M::Visible>;

    fn hidden_count(&self) -> usize {
        self.inner.hidden_count()
    }

    fn visible(&self, state: &Self::State) -> Self::Visible {
        BudgetedVisible {
            inner: self.inner.visible(&state.inner),
            remaining: state.remaining,
            consumed: state.consumed,
            status: state.status,
        }
    }

    fn hidden(&self, state: &Self::State) -> usize {
        self.inner.hidden(&state.inner)
    }

    fn compose(&self, visible: &Self::Visible, hidden: usize) -> Self::State {
        BudgetedState {
            inner: self.inner.compose(&visible.inner, hidden),
            remaining: visible.remaining,
            consumed: visible.consumed,
            status: visible.status,
        }
    }

    fn initial_visible(&self, initial_observation: Option<&Self::Observation>) -> Self::Visible {
        let o = initial_observation.and_then(RcObservation::inner);
        BudgetedVisible {
            inner: self.inner.initial_visible(o),
            remaining: self.budgets,
            consumed: Amounts::zeros(self.budgets.len()),
            status: Status::Active,
        }
    }

    fn initial_hidden(&self, visible: &Self::Visible) -> Vec<f64> {
        self.inner.initial_hidden(&visible.inner)
    }

    fn next_visible(
        &self,
        visible: &Self::Visible,
        action: &M::Action,
        observation: &Self::Observation,
    ) -> Self::Visible {
        match (self.visible_outcome(visible, action), observation) {
            (Ok((remaining, consumed)), RcObservation::Inner(o)) => BudgetedVisible {
                inner: self.inner.next_visible(&visible.inner, action, o),
                remaining,
                consumed,
                status: Status::Active,
            },
            // An executed action never yields `Refused`; keep the inner part if asked anyway.
            (Ok((remaining, consumed)), RcObservation::Refused) => {
                BudgetedVisible { inner: visible.inner.clone(), remaining, consumed, status: Status::Active }
            }
            (Err(status), _) => BudgetedVisible { status, ..visible.clone() },
        }
    }

    fn hidden_transition(
        &self,
        visible: &Self::Visible,
        hidden: usize,
        action: &M::Action,
        out: &mut Vec<(usize, f64)>,
    ) {
        match self.visible_outcome(visible, action) {
            Ok(_) => self.inner.hidden_transition(&visible.inner, hidden, action, out),
            Err(_) => out.push((hidden, 1.0)),
        }
    }

    fn hidden_is_static(&self) -> bool {
        self.inner.hidden_is_static()
    }

    fn hidden_likelihood(
        &self,
        visible: &Self::Visible,
        action: &M::Action,
        hidden_next: usize,
        observation: &Self::Observation,
    ) -> f64 {
        match (self.visible_outcome(visible, action), observation) {
            (Ok(_), RcObservation::Inner(o)) => self.inner.hidden_likelihood(&visible.inner, action, hidden_next, o),
            (Err(_), RcObservation::Refused) => 1.0,
            _ => 0.0,
        }
    }

    /// The inner model's distribution for an action the budgets allow; `Refused` with certainty for
    /// one they refuse (and after the episode ended). `false` where the inner model cannot enumerate.
    fn observation_distribution(
        &self,
        visible: &Self::Visible,
        action: &M::Action,
        hidden_next: usize,
        out: &mut Vec<(Self::Observation, f64)>,
    ) -> bool {
        if self.visible_outcome(visible, action).is_err() {
            out.push((RcObservation::Refused, 1.0));
            return true;
        }
        let mut inner = Vec::new();
        if !self.inner.observation_distribution(&visible.inner, action, hidden_next, &mut inner) {
            return false;
        }
        out.extend(inner.into_iter().map(|(o, p)| (RcObservation::Inner(o), p)));
        true
    }

    /// The reward of [`Budgeted::try_step`] in expectation: 0 after the episode ended, the penalty
    /// r_p for an action the budgets refuse, and otherwise the inner expected reward where the
    /// wrapper keeps it ([`NonClassifyReward`]). Under [`Classify::InnerTerminal`] with
    /// [`NonClassifyReward::Zero`], whether the reward is kept depends on whether the inner step
    /// ends the episode; that is read off the enumerated outcomes, and `None` is returned when the
    /// inner model cannot enumerate them or when some outcomes end the episode and others do not.
    fn expected_reward(&self, visible: &Self::Visible, hidden: usize, action: &M::Action) -> Option<f64> {
        if visible.status != Status::Active {
            return Some(0.0);
        }
        if self.visible_outcome(visible, action).is_err() {
            return Some(self.penalty);
        }
        let reward = self.inner.expected_reward(&visible.inner, hidden, action)?;
        let keep = match (&self.non_classify, &self.classify) {
            (NonClassifyReward::Inner, _) => true,
            (NonClassifyReward::Zero, Classify::Actions(_)) => self.is_classify(action, false),
            (NonClassifyReward::Zero, Classify::InnerTerminal) => self.ends_inner_episode(visible, hidden, action)?,
        };
        Some(if keep { reward } else { 0.0 })
    }

    /// The inner visible part's bytes, then the budgets' bit patterns and the status.
    fn hash_visible<H: std::hash::Hasher>(&self, visible: &Self::Visible, state: &mut H) -> bool {
        use std::hash::Hash;
        if !self.inner.hash_visible(&visible.inner, state) {
            return false;
        }
        for x in visible.remaining.as_slice().iter().chain(visible.consumed.as_slice()) {
            x.to_bits().hash(state);
        }
        visible.status.hash(state);
        true
    }

    /// Inner parts the inner model deems equivalent, with the same budgets and consumption (bit for
    /// bit) and the same status.
    fn equivalent_visible(&self, a: &Self::Visible, b: &Self::Visible) -> bool {
        let bits =
            |x: &[f64], y: &[f64]| x.len() == y.len() && x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits());
        a.status == b.status
            && bits(a.remaining.as_slice(), b.remaining.as_slice())
            && bits(a.consumed.as_slice(), b.consumed.as_slice())
            && self.inner.equivalent_visible(&a.inner, &b.inner)
    }
}

impl<M: MixedObservable, C: VisibleCosts<M>> Budgeted<M, C> {
    /// Whether the inner step of `action` from (`visible`, `hidden`) ends the inner episode on every
    /// enumerated outcome (`Some(true)`), on none (`Some(false)`), or on some only or unknown (`None`).
    fn ends_inner_episode(
        &self,
        visible: &BudgetedVisible<M::Visible>,
        hidden: usize,
        action: &M::Action,
    ) -> Option<bool> {
        let mut hidden_row = Vec::new();
        self.inner.hidden_transition(&visible.inner, hidden, action, &mut hidden_row);
        let mut ends: Option<bool> = None;
        let mut observations = Vec::new();
        for &(h2, p) in &hidden_row {
            if p <= 0.0 {
                continue;
            }
            observations.clear();
            if !self.inner.observation_distribution(&visible.inner, action, h2, &mut observations) {
                return None;
            }
            for (o, q) in &observations {
                if *q <= 0.0 {
                    continue;
                }
                let next = self.inner.next_visible(&visible.inner, action, o);
                let terminal = self.inner.is_terminal(&self.inner.compose(&next, h2));
                if ends.is_some_and(|e| e != terminal) {
                    return None;
                }
                ends = Some(terminal);
            }
        }
        ends
    }
}

/// Why an action is refused.
enum Refusal {
    /// Its costs are invalid.
    Invalid,
    /// It would exceed the budget of this resource.
    Exceeds(usize),
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{ActionCosts, Resource, ResourceKind};
    use pomdp_core::FiniteModel;

    /// States 0 = heads, 1 = tails, 2 = done (terminal). Actions 0 = peek (80% informative, inner
    /// reward -1), 1 = guess heads, 2 = guess tails (10 if right).
    fn coin() -> FiniteModel {
        let stay = vec![vec![1.0, 0.0, 0.0], vec![0.0, 1.0, 0.0], vec![0.0, 0.0, 1.0]];
        let end = vec![vec![0.0, 0.0, 1.0]; 3];
        let t = vec![stay, end.clone(), end];
        let peek = vec![vec![0.8, 0.2], vec![0.2, 0.8], vec![1.0, 0.0]];
        let o = vec![peek, vec![vec![1.0, 0.0]; 3], vec![vec![1.0, 0.0]; 3]];
        let r = vec![vec![-1.0, 10.0, 0.0], vec![-1.0, 0.0, 10.0], vec![0.0, 0.0, 0.0]];
        FiniteModel::from_dense(&t, &o, &r, vec![0.5, 0.5, 0.0], 1.0).unwrap().with_terminal_states(&[2]).unwrap()
    }

    fn peeks(n: u64) -> Vec<Resource> {
        vec![Resource::integer("peeks", "count", n).unwrap()]
    }

    fn rc(n: u64, table: Vec<Vec<f64>>) -> Budgeted<FiniteModel, ActionCosts> {
        Budgeted::with_table(coin(), peeks(n), table, -5.0).unwrap()
    }

    #[test]
    fn penalty_must_be_finite_and_negative() {
        for bad in [0.0, 1.0, f64::NAN, f64::NEG_INFINITY] {
            let e = Budgeted::with_table(coin(), peeks(1), vec![vec![1.0], vec![0.0], vec![0.0]], bad).unwrap_err();
            assert!(matches!(e, Error::InvalidPenalty { .. }), "{bad}: {e:?}");
        }
    }

    #[test]
    fn a_table_built_for_other_resources_is_rejected_up_front() {
        // Built for two resources, given one: wrong arity, found by `new`, not at the first step.
        let table = ActionCosts::new(&coin(), vec![vec![1.0, 1.0]; 3], 2).unwrap();
        let e = Budgeted::new(coin(), peeks(3), table, -1.0).unwrap_err();
        assert!(matches!(e, Error::TableShape { expected: 1, got: 2, .. }), "{e:?}");
        // A fractional cost for an integer resource.
        let table = ActionCosts::new(&coin(), vec![vec![0.5]; 3], 1).unwrap();
        assert!(matches!(Budgeted::new(coin(), peeks(3), table, -1.0), Err(Error::InvalidCost { value: 0.5, .. })));
        // The same for the penalised form: two costs, one weight.
        let table = ActionCosts::new(&coin(), vec![vec![1.0, 1.0]; 3], 2).unwrap();
        assert!(matches!(crate::CostPenalized::new(coin(), vec![1.0], table), Err(Error::TableShape { .. })));
    }

    #[test]
    fn at_most_max_resources() {
        let nine: Vec<Resource> = (0..9).map(|i| Resource::integer(format!("r{i}"), "u", 1).unwrap()).collect();
        let c = |_: &FiniteModel, _: &usize, _: &usize, out: &mut Vec<f64>| out.extend([0.0; 9]);
        assert!(matches!(Budgeted::new(coin(), nine, c, -1.0), Err(Error::TooManyResources { count: 9, max: 8 })));
    }

    #[test]
    fn deducts_and_refuses_exactly_at_the_budget() {
        let m = rc(2, vec![vec![1.0], vec![0.0], vec![0.0]]);
        let mut rng = pomdp_core::rng::stream(3, 0);
        let s0 = m.start(0);
        let s1 = m.step(&s0, &0, &mut rng);
        assert_eq!(
            (s1.reward, s1.terminal, s1.next.remaining(), s1.next.consumed()),
            (0.0, false, &[1.0][..], &[1.0][..])
        );
        let s2 = m.step(&s1.next, &0, &mut rng);
        assert_eq!(s2.next.remaining(), &[0.0]);
        let s3 = m.step(&s2.next, &0, &mut rng);
        assert_eq!(s3.reward, -5.0);
        assert!(s3.terminal && m.is_terminal(&s3.next));
        assert_eq!(s3.next.status(), Status::Depleted { resource: 0 });
        // The refused action was not executed: nothing charged, inner state kept.
        assert_eq!((s3.next.remaining(), s3.next.consumed(), *s3.next.inner()), (&[0.0][..], &[2.0][..], 0));
        // A finished episode stays finished and earns nothing.
        let after = m.step(&s3.next, &1, &mut rng);
        assert_eq!((after.reward, after.terminal), (0.0, true));
    }

    #[test]
    fn classify_keeps_the_inner_reward_and_others_earn_zero() {
        let m = rc(5, vec![vec![1.0], vec![0.0], vec![0.0]]);
        let mut rng = pomdp_core::rng::stream(4, 0);
        assert_eq!(m.step(&m.start(0), &1, &mut rng).reward, 10.0);
        assert_eq!(m.step(&m.start(1), &1, &mut rng).reward, 0.0);
        assert_eq!(
            m.step(&m.start(1), &0, &mut rng).reward,
            0.0,
            "the inner -1 sensing cost is replaced by the budget"
        );
        let keep = rc(5, vec![vec![1.0], vec![0.0], vec![0.0]]).with_non_classify_reward(NonClassifyReward::Inner);
        assert_eq!(keep.step(&keep.start(1), &0, &mut rng).reward, -1.0);
    }

    #[test]
    fn explicit_classify_actions() {
        // Declaring peek a classify action keeps its inner reward although it does not terminate.
        let m = rc(5, vec![vec![1.0], vec![0.0], vec![0.0]]).classify_actions(&[0]).unwrap();
        let mut rng = pomdp_core::rng::stream(5, 0);
        assert_eq!(m.step(&m.start(0), &0, &mut rng).reward, -1.0);
        // ... and the guesses, now not classify actions, earn zero although they end the episode.
        let s = m.step(&m.start(0), &1, &mut rng);
        assert_eq!((s.reward, s.terminal), (0.0, true));
        let by = rc(5, vec![vec![1.0], vec![0.0], vec![0.0]]).classify_by(|a| *a != 0);
        assert_eq!(by.classify(), &Classify::Actions(vec![false, true, true]));
        assert!(matches!(
            rc(5, vec![vec![1.0], vec![0.0], vec![0.0]]).classify_actions(&[3]),
            Err(Error::ActionIndex { index: 3, count: 3 })
        ));
    }

    #[test]
    fn a_classify_action_over_budget_is_refused() {
        let m = rc(1, vec![vec![0.0], vec![2.0], vec![0.0]]);
        let mut rng = pomdp_core::rng::stream(6, 0);
        let s = m.step(&m.start(0), &1, &mut rng);
        assert_eq!((s.reward, s.next.status()), (-5.0, Status::Depleted { resource: 0 }));
    }

    #[test]
    fn invalid_runtime_costs_end_the_episode_flagged() {
        let cases: Vec<(Vec<f64>, &str)> =
            vec![(vec![f64::NAN], "nan"), (vec![-1.0], "negative"), (vec![0.5], "fraction"), (vec![1.0, 1.0], "arity")];
        for (costs, what) in cases {
            let c = move |_: &FiniteModel, _: &usize, _: &usize, out: &mut Vec<f64>| out.extend_from_slice(&costs);
            let m = Budgeted::new(coin(), peeks(3), c, -5.0).unwrap();
            let mut rng = pomdp_core::rng::stream(7, 0);
            let s = m.step(&m.start(0), &0, &mut rng);
            assert_eq!((s.reward, s.terminal, s.next.status()), (-5.0, true, Status::InvalidCost), "{what}");
            assert_eq!(s.next.remaining(), &[3.0], "{what}: the budget is not corrupted");
            let e = m.try_step(&m.start(0), &0, &mut rng).unwrap_err();
            let expected = if what == "arity" {
                matches!(e, Error::CostArity { expected: 1, got: 2, .. })
            } else {
                matches!(e, Error::InvalidCost { .. })
            };
            assert!(expected, "{what}: {e:?}");
            assert!(m.check_costs([&0usize]).is_err());
            assert!(m.probe_costs(2, 2, &mut rng).is_err());
            assert!(!m.fits(&m.start(0), &0));
        }
    }

    #[test]
    fn eager_checks_find_state_dependent_bad_costs() {
        // Costs are fine in state 0 and NaN in state 1: a probe from the initial belief finds it.
        let c =
            |_: &FiniteModel, s: &usize, _: &usize, out: &mut Vec<f64>| out.push(if *s == 1 { f64::NAN } else { 0.0 });
        let m = Budgeted::new(coin(), peeks(3), c, -5.0).unwrap();
        assert!(m.check_costs([&0usize]).is_ok());
        assert!(matches!(m.check_costs([&0usize, &1]), Err(Error::InvalidCost { .. })));
        let mut rng = pomdp_core::rng::stream(8, 0);
        assert!(m.probe_costs(20, 3, &mut rng).is_err());
    }

    #[test]
    fn masking_offers_only_what_fits() {
        let m = rc(1, vec![vec![1.0], vec![0.0], vec![0.0]]).with_mode(Mode::Masking);
        let mut rng = pomdp_core::rng::stream(9, 0);
        let s0 = m.start(0);
        assert!(m.is_available(&s0, &0));
        let s1 = m.step(&s0, &0, &mut rng).next;
        assert!(!m.is_available(&s1, &0));
        assert!(m.is_available(&s1, &1) && m.is_available(&s1, &2));
        // Taken against the mask, the action is still refused with r_p.
        assert_eq!(m.step(&s1, &0, &mut rng).reward, -5.0);
        // Penalty mode offers everything.
        let p = rc(1, vec![vec![1.0], vec![0.0], vec![0.0]]);
        assert!(p.is_available(&s1, &0));
    }

    #[test]
    fn states_are_validated() {
        let m = Budgeted::new(
            coin(),
            vec![Resource::integer("n", "count", 3).unwrap(), Resource::continuous("d", "m", 2.0).unwrap()],
            ActionCosts::new(&coin(), vec![vec![1.0, 0.5]; 3], 2).unwrap(),
            -1.0,
        )
        .unwrap();
        assert!(m.state(0, vec![2.0, 1.5]).is_ok());
        assert_eq!(m.state(0, vec![2.0, 1.5]).unwrap().consumed(), &[1.0, 0.5]);
        for bad in [vec![2.0], vec![2.5, 1.0], vec![4.0, 1.0], vec![1.0, -0.1], vec![1.0, f64::NAN]] {
            assert!(matches!(m.state(0, bad.clone()), Err(Error::InvalidRemaining { .. })), "{bad:?}");
        }
        assert_eq!(m.resources()[1].kind(), ResourceKind::Continuous);
    }

    #[test]
    fn continuous_budgets_absorb_round_off() {
        // Three moves of 0.1 m from a budget of 0.3 m: 0.3 - 0.1 - 0.1 - 0.1 < 0 in binary, but fits.
        let m = Budgeted::with_table(
            coin(),
            vec![Resource::continuous("d", "m", 0.3).unwrap()],
            vec![vec![0.1], vec![0.0], vec![0.0]],
            -5.0,
        )
        .unwrap();
        let mut rng = pomdp_core::rng::stream(10, 0);
        let mut s = m.start(0);
        for _ in 0..3 {
            let step = m.step(&s, &0, &mut rng);
            assert_eq!(step.reward, 0.0);
            s = step.next;
        }
        assert_eq!(s.remaining(), &[0.0]);
        assert!(s.consumed()[0] > 0.3 && s.consumed()[0] - 0.3 < 1e-15);
        assert_eq!(m.step(&s, &0, &mut rng).reward, -5.0);
    }

    #[test]
    fn fits_costs_follows_the_deduction_rules() {
        let m = Budgeted::new(
            coin(),
            vec![Resource::integer("n", "count", 3).unwrap(), Resource::continuous("d", "m", 2.0).unwrap()],
            ActionCosts::new(&coin(), vec![vec![1.0, 0.5]; 3], 2).unwrap(),
            -1.0,
        )
        .unwrap();
        assert!(m.fits_costs(&[3.0, 2.0], &[3.0, 2.0]));
        assert!(m.fits_costs(&[3.0, 0.5], &[0.0, 0.5 + 1e-10]), "within the continuous tolerance");
        assert!(!m.fits_costs(&[3.0, 0.5], &[0.0, 0.5 + 1e-8]));
        assert!(!m.fits_costs(&[2.0, 2.0], &[3.0, 0.0]));
        for (remaining, costs) in [
            (&[3.0, 2.0][..], &[f64::NAN, 0.0][..]),
            (&[3.0, 2.0], &[-1.0, 0.0]),
            (&[3.0], &[0.0, 0.0]),
            (&[3.0, 2.0], &[0.0]),
        ] {
            assert!(!m.fits_costs(remaining, costs), "{remaining:?} {costs:?}");
        }
        // The same answer as `fits` for the table's costs.
        for b in [0.0, 1.0] {
            let s = m.state(0, vec![b, 2.0]).unwrap();
            assert_eq!(m.fits(&s, &0), m.fits_costs(s.remaining(), &[1.0, 0.5]));
        }
    }

    #[cfg(feature = "serde")]
    #[test]
    fn states_and_settings_round_trip_through_json() {
        fn round_trip<T: serde::Serialize + serde::de::DeserializeOwned + PartialEq + std::fmt::Debug>(x: &T) {
            let json = serde_json::to_string(x).unwrap();
            assert_eq!(&serde_json::from_str::<T>(&json).unwrap(), x, "{json}");
        }
        let m = rc(2, vec![vec![1.0], vec![0.0], vec![0.0]]);
        let mut rng = pomdp_core::rng::stream(12, 0);
        let mut s = m.start(1);
        for a in [0, 0, 0] {
            let step = m.step(&s, &a, &mut rng);
            round_trip(&step.next);
            round_trip(&step.observation);
            s = step.next;
        }
        assert_eq!(s.status(), Status::Depleted { resource: 0 });
        round_trip(&BudgetedVisible {
            inner: (3u8, "left".to_string()),
            remaining: Amounts::new(&[0.5, 2.0]).unwrap(),
            consumed: Amounts::new(&[1.5, 0.0]).unwrap(),
            status: Status::InvalidCost,
        });
        for status in [Status::Active, Status::Depleted { resource: 7 }, Status::InvalidCost] {
            round_trip(&status);
        }
        round_trip(&[Mode::Penalty, Mode::Masking]);
        round_trip(&[Classify::InnerTerminal, Classify::Actions(vec![false, true])]);
        round_trip(&[NonClassifyReward::Zero, NonClassifyReward::Inner]);
    }

    #[cfg(feature = "serde")]
    #[test]
    fn states_that_do_not_hold_together_are_rejected() {
        let ok = r#"{"inner":0,"remaining":[1.0,2.0],"consumed":[0.0,1.0],"status":{"Depleted":{"resource":1}}}"#;
        assert!(serde_json::from_str::<BudgetedState<usize>>(ok).is_ok());
        assert!(serde_json::from_str::<BudgetedVisible<usize>>(ok).is_ok());
        let bad = [
            (ok.replace("[1.0,2.0]", "[1.0]"), "consumed"),
            (ok.replace("[1.0,2.0]", "[1.0,-2.0]"), "remaining"),
            (ok.replace("[0.0,1.0]", "[-0.5,1.0]"), "consumed"),
            (ok.replace("\"resource\":1", "\"resource\":2"), "status"),
        ];
        for (json, field) in &bad {
            let e = serde_json::from_str::<BudgetedState<usize>>(json).unwrap_err().to_string();
            assert!(e.contains(&format!("{field}[")), "{json}: {e}");
            assert!(serde_json::from_str::<BudgetedVisible<usize>>(json).is_err(), "{json}");
        }
        assert!(serde_json::from_str::<BudgetedState<usize>>(&ok.replace("[1.0,2.0]", "[0,0,0,0,0,0,0,0,0]")).is_err());
    }

    #[test]
    fn observation_likelihood_separates_executed_from_refused() {
        let m = rc(0, vec![vec![1.0], vec![0.0], vec![0.0]]);
        let mut rng = pomdp_core::rng::stream(11, 0);
        let s0 = m.start(0);
        let refused = m.step(&s0, &0, &mut rng);
        assert_eq!(m.observation_likelihood(&s0, &0, &refused.next, &RcObservation::Refused), 1.0);
        assert_eq!(m.observation_likelihood(&s0, &0, &refused.next, &RcObservation::Inner(0)), 0.0);
        let ok = m.step(&s0, &1, &mut rng);
        assert_eq!(m.observation_likelihood(&s0, &1, &ok.next, &RcObservation::Inner(0)), 1.0);
        assert_eq!(m.observation_likelihood(&s0, &1, &ok.next, &RcObservation::Refused), 0.0);
    }

    /// A coin behind a visible flag: peek (80% right, free), guess heads or tails (10 if right, ends).
    /// Written with both sampler and distributions, so the wrapper's forwarding can be checked.
    struct Peek;
    impl Pomdp for Peek {
        type State = (bool, usize);
        type Action = u8;
        type Observation = u8;
        fn actions(&self) -> &[u8] {
            &[0, 1, 2]
        }
        fn discount(&self) -> f64 {
            1.0
        }
        fn is_terminal(&self, s: &(bool, usize)) -> bool {
            s.0
        }
    }
    impl Generative for Peek {
        fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> (bool, usize) {
            (false, usize::from(rand::RngExt::random_bool(rng, 0.5)))
        }
        fn step<R: Rng + ?Sized>(&self, s: &(bool, usize), a: &u8, rng: &mut R) -> Step<(bool, usize), u8> {
            match a {
                0 => {
                    let right = rand::RngExt::random_bool(rng, 0.8);
                    let o = if right { s.1 as u8 } else { 1 - s.1 as u8 };
                    Step { next: *s, observation: o, reward: 0.0, terminal: false }
                }
                g => Step {
                    next: (true, s.1),
                    observation: 0,
                    reward: if usize::from(*g - 1) == s.1 { 10.0 } else { 0.0 },
                    terminal: true,
                },
            }
        }
    }
    impl MixedObservable for Peek {
        type Visible = bool;
        fn hidden_count(&self) -> usize {
            2
        }
        fn visible(&self, s: &(bool, usize)) -> bool {
            s.0
        }
        fn hidden(&self, s: &(bool, usize)) -> usize {
            s.1
        }
        fn compose(&self, v: &bool, h: usize) -> (bool, usize) {
            (*v, h)
        }
        fn initial_visible(&self, _: Option<&u8>) -> bool {
            false
        }
        fn initial_hidden(&self, _: &bool) -> Vec<f64> {
            vec![0.5, 0.5]
        }
        fn next_visible(&self, v: &bool, a: &u8, _: &u8) -> bool {
            *v || *a != 0
        }
        fn hidden_likelihood(&self, _: &bool, a: &u8, h: usize, o: &u8) -> f64 {
            match (a, usize::from(*o) == h) {
                (0, true) => 0.8,
                (0, false) => 0.2,
                (_, _) => f64::from(u8::from(*o == 0)),
            }
        }
        fn observation_distribution(&self, _: &bool, a: &u8, h: usize, out: &mut Vec<(u8, f64)>) -> bool {
            if *a == 0 {
                out.extend([(h as u8, 0.8), (1 - h as u8, 0.2)]);
            } else {
                out.push((0, 1.0));
            }
            true
        }
        fn expected_reward(&self, _: &bool, h: usize, a: &u8) -> Option<f64> {
            Some(if *a != 0 && usize::from(*a - 1) == h { 10.0 } else { 0.0 })
        }
        fn hash_visible<H: std::hash::Hasher>(&self, v: &bool, state: &mut H) -> bool {
            std::hash::Hash::hash(v, state);
            true
        }
    }

    #[test]
    fn the_wrapper_forwards_enumeration_and_the_checker_agrees() {
        use crate::FromVisible;
        let cost = FromVisible(|_: &Peek, _: &bool, a: &u8, out: &mut Vec<f64>| out.push(f64::from(u8::from(*a == 0))));
        let rc = Budgeted::new(Peek, vec![Resource::integer("peeks", "count", 2).unwrap()], cost, -5.0).unwrap();
        let start = rc.initial_visible(None);
        // Within budget: the inner distribution; the reward of a guess is kept (it ends the episode).
        let mut out = Vec::new();
        assert!(rc.observation_distribution(&start, &0, 1, &mut out));
        assert_eq!(out, vec![(RcObservation::Inner(1), 0.8), (RcObservation::Inner(0), 0.2)]);
        assert_eq!(rc.expected_reward(&start, 1, &2), Some(10.0));
        assert_eq!(rc.expected_reward(&start, 1, &0), Some(0.0));
        // Out of budget: refused with certainty, the penalty.
        let mut v = start.clone();
        for _ in 0..2 {
            v = rc.next_visible(&v, &0, &RcObservation::Inner(0));
        }
        out.clear();
        assert!(rc.observation_distribution(&v, &0, 0, &mut out));
        assert_eq!(out, vec![(RcObservation::Refused, 1.0)]);
        assert_eq!(rc.expected_reward(&v, 0, &0), Some(-5.0));
        // Equal visible parts hash equal; different budgets differ.
        let hash = |v: &BudgetedVisible<bool>| {
            let mut h = std::collections::hash_map::DefaultHasher::new();
            assert!(rc.hash_visible(v, &mut h));
            std::hash::Hasher::finish(&h)
        };
        assert_eq!(hash(&start), hash(&start.clone()));
        assert_ne!(hash(&start), hash(&v));
        // The sampler agrees with what is stated, at reachable states.
        let states = pomdp_core::check::reachable_states(&rc, 200, 6, 64, 3).unwrap();
        let params = pomdp_core::check::CheckParams { samples: 2000, ..Default::default() };
        let report = pomdp_core::check::check_mixed(&rc, &states, &params).unwrap();
        assert!(report.is_consistent(), "{report}");
    }
}
