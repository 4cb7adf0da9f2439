//! The base policies of POMDP-DC solves: a static ranking or a greedy rule on the exact posterior.

use super::*;
pub use crate::common::SolveParams;
use mcvi_solver::BasePolicy;
use pomdp_core::{Generative, MixedObservable, Policy, Pomdp};
use rand::Rng;
use resource_constraints::{BudgetedVisible, RcObservation};
use smallvec::SmallVec;

/// The base policy of a POMDP-DC solve ([`mcvi_solver::base`]), one of three rules ([`BaseRule`]):
///
/// - **Ranked**: read the observe actions in a fixed order of preference, skipping those that would
///   read a channel read before or do not fit the remaining budget, until none fits; then classify.
///   It ignores what it reads, so it is a static selection (the views of best single-view accuracy
///   on training instances, say) written as a policy ([`DcBase::plan`]).
/// - **Lookahead**: an adaptive greedy rule on the exact class posterior ([`DcModel::posterior`]):
///   read the action of largest one-step gain in expected classify reward per unit of budget,
///
///   ```text
///   gain(a) = ( Σ_c b(c) Σ_t p(t | a, c) R(v ⊕ (a, t), c)  -  Σ_c b(c) R(v, c) ) / cost(a)
///   ```
///
///   with `R` the model's classify reward (eq. (10) on the expected scores); per class the tuples
///   are visited in decreasing probability until [`LOOKAHEAD_MASS`] of it is covered
///   ([`DcModel::lookahead`]).
/// - **InfoGain**: the same greedy rule with the expected information gain about the class per unit
///   of budget ([`DcModel::information_gain`]): Infor \[5\] on this model's observation
///   distributions, whatever classifier recognises.
///
/// The adaptive rules read until no action fits, then classify, as the ranked rule does (reading is
/// free under eq. (10); only the solver may decide to stop early). Solving [`DcPlanning`] from any of
/// them gives a graph at least as good as it in the planning model, every backup a rollout
/// improvement of it. The adaptive rules remember their choice per visible part (clones share that
/// memory; the choice is a function of the visible part, so remembering it changes no result,
/// whatever the order in which threads fill it). [`BaseRunner`] runs a base on its own.
#[derive(Debug, Clone)]
pub struct DcBase {
    pub(crate) rule: BaseRule,
    pub(crate) memo: crate::common::Memo<DcKey, DcAct>,
}

/// The rule of a [`DcBase`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum BaseRule {
    /// A fixed order of preference over the observe actions (group indices), first to last.
    Ranked(Vec<usize>),
    /// The greedy one-step lookahead on the class posterior.
    Lookahead,
    /// The greedy expected information gain about the class per unit of budget
    /// ([`DcModel::information_gain`]; Infor \[5\] on this model, whatever its classifier).
    InfoGain,
}

/// Classes of smaller belief are skipped by [`DcModel::lookahead`].
pub const LOOKAHEAD_SKIP: f64 = 1e-6;

/// The share of each class's observation probability the lookahead rule visits.
pub const LOOKAHEAD_MASS: f64 = 0.999;

pub(crate) type DcKey = SmallVec<[u64; 12]>;

impl DcBase {
    /// The rule preferring the observe actions (group indices) in `order`, first to last.
    pub fn ranked(order: Vec<usize>) -> Self {
        DcBase { rule: BaseRule::Ranked(order), memo: Default::default() }
    }

    /// The greedy one-step lookahead rule.
    pub fn lookahead() -> Self {
        DcBase { rule: BaseRule::Lookahead, memo: Default::default() }
    }

    /// The greedy information-gain rule.
    pub fn information_gain() -> Self {
        DcBase { rule: BaseRule::InfoGain, memo: Default::default() }
    }

    /// The rule.
    pub fn rule(&self) -> &BaseRule {
        &self.rule
    }

    /// The order of preference of a ranked rule (empty for the lookahead rule).
    pub fn order(&self) -> &[usize] {
        match &self.rule {
            BaseRule::Ranked(order) => order,
            BaseRule::Lookahead | BaseRule::InfoGain => &[],
        }
    }

    /// The observe actions (group indices) a ranked rule takes from the start of an episode of
    /// `model`, in order: the same in every episode, since the rule ignores what it reads. For the
    /// lookahead rule, the actions of one episode of the planning model (stream 0, class 0).
    pub fn plan(&self, model: &DcRcModel) -> Vec<usize> {
        let mut rng = pomdp_core::rng::stream(0, 0);
        let mut s = model.compose(&model.initial_visible(None), 0);
        let mut out = Vec::new();
        while let DcAct::Observe(g) = self.choose(model, &model.visible(&s)) {
            out.push(g);
            let step = model.step(&s, &DcAct::Observe(g), &mut rng);
            if step.terminal {
                break;
            }
            s = step.next;
        }
        out
    }

    pub(crate) fn choose(&self, model: &DcRcModel, visible: &BudgetedVisible<DcVisible>) -> DcAct {
        if visible.inner.label.is_some() {
            return DcAct::Classify;
        }
        let s = model.compose(visible, 0);
        let fits = |g: usize| g < model.inner().groups().len() && model.is_available(&s, &DcAct::Observe(g));
        match &self.rule {
            BaseRule::Ranked(order) => order.iter().copied().find(|&g| fits(g)).map_or(DcAct::Classify, DcAct::Observe),
            rule @ (BaseRule::Lookahead | BaseRule::InfoGain) => {
                let v = &visible.inner;
                let mut key = DcKey::new();
                key.extend(visible.remaining.iter().map(|r| r.to_bits()));
                key.extend(v.taken.iter().map(|&a| u64::from(a) | (1 << 40)));
                key.extend(v.seen.iter().map(|&(k, o)| (u64::from(k) << 16) | u64::from(o)));
                self.memo.get_or(key, || {
                    let dc = model.inner();
                    let b = dc.posterior(v);
                    let now: f64 = match rule {
                        BaseRule::Lookahead => b.iter().enumerate().map(|(c, &p)| p * dc.classify_reward(v, c)).sum(),
                        _ => 0.0,
                    };
                    let mut best: Option<(f64, usize)> = None;
                    for g in (0..dc.groups().len()).filter(|&g| fits(g)) {
                        let value = match rule {
                            BaseRule::Lookahead => dc.lookahead(v, &b, g, LOOKAHEAD_MASS),
                            _ => dc.information_gain(&b, g),
                        };
                        let gain = (value - now) / dc.groups()[g].len() as f64;
                        if best.is_none_or(|(x, _)| gain > x) {
                            best = Some((gain, g));
                        }
                    }
                    best.map_or(DcAct::Classify, |(_, g)| DcAct::Observe(g))
                })
            }
        }
    }
}

impl BasePolicy<DcRcModel> for DcBase {
    fn act<R: Rng + ?Sized>(
        &self,
        model: &DcRcModel,
        visible: &BudgetedVisible<DcVisible>,
        _belief: &[f64],
        _rng: &mut R,
    ) -> DcAct {
        self.choose(model, visible)
    }

    /// Classify by the fused scores.
    fn stop(&self, _model: &DcRcModel, _visible: &BudgetedVisible<DcVisible>, _belief: &[f64]) -> Option<DcAct> {
        Some(DcAct::Classify)
    }
}

/// A [`DcBase`] run on its own as a policy (the greedy and static rows of the experiments).
#[derive(Debug, Clone)]
pub struct BaseRunner {
    pub(crate) base: DcBase,
    pub(crate) visible: Option<BudgetedVisible<DcVisible>>,
}

impl BaseRunner {
    /// The policy following `base` from the start.
    pub fn new(base: DcBase) -> Self {
        BaseRunner { base, visible: None }
    }
}

impl Policy<DcRcModel> for BaseRunner {
    fn reset<R: Rng + ?Sized>(
        &mut self,
        model: &DcRcModel,
        initial_observation: Option<&RcObservation<DcObs>>,
        _rng: &mut R,
    ) -> pomdp_core::Result<()> {
        self.visible = Some(model.initial_visible(initial_observation));
        Ok(())
    }

    fn act<R: Rng + ?Sized>(&mut self, model: &DcRcModel, _rng: &mut R) -> DcAct {
        match &self.visible {
            Some(v) => self.base.choose(model, v),
            None => DcAct::Classify,
        }
    }

    fn observe<R: Rng + ?Sized>(
        &mut self,
        model: &DcRcModel,
        action: &DcAct,
        observation: &RcObservation<DcObs>,
        _rng: &mut R,
    ) -> pomdp_core::Result<()> {
        if let Some(v) = &self.visible {
            self.visible = Some(model.next_visible(v, action, observation));
        }
        Ok(())
    }
}
