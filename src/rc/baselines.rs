//! The paper's baselines (Sec. 4.2), as policies over the exact class belief of the budgeted model.
//!
//! Every baseline keeps the exact posterior over the class (a [`MixedBelief`] of the budgeted model),
//! considers the readings it can still afford — observe action `k` at view `z`, after moving there if
//! `z` is not the current view, with the move and the reading fitting the remaining budgets together —
//! and **classifies by the posterior when no reading fits** (or none is informative any more), as the
//! paper says of them.
//!
//! - [`Heuristic::Infor`] (Denzler and Brown \[5\]): the reading with the largest expected information
//!   gain about the class, `I(X; O) = H(X) - E_o[H(X | o)]` under the current belief, wherever it is.
//! - [`Heuristic::Nearest`]: the nearest view first: one reading per view, the most informative one
//!   there, at the current view if nothing was read there yet, else at the nearest view not yet
//!   visited (smallest move cost). Once every affordable view has been visited it reads again at the
//!   nearest one. (Reading everything at the start view instead would never move, and spend the whole
//!   observation budget on one view.)
//! - [`Heuristic::InforNearest`]: the largest `I(X; O) - w · d / d_ref`, the information gain less the
//!   move distance `d` relative to the mean distance `d_ref` between views, weighted by `w` (chosen on
//!   training instances by the harness, see `experiments`).
//! - [`Heuristic::LowestMemory`]: like Nearest, but only readings of the memory-cheapest sensor
//!   (Table 4: "always selects the memory-efficient audio sensors from the nearest view").
//! - [`Heuristic::Random`]: a uniformly random affordable reading.
//! - [`Heuristic::InforPerCost`]: the largest `I(X; O) / cost`, information per unit of one resource
//!   (per bit of a bandwidth budget, say).
//!
//! [`Guarded`] runs a policy planned on another model (the cost-penalised POMDP \[2\]) in the budgeted
//! world with the same fallback: when its action does not fit, it classifies by the posterior; and when
//! it classifies, it names the posterior's most likely class.
use crate::common::*;
use crate::rc::PaperCosts;
use crate::rc::{Act, Obs, RecognitionModel, Visible};
use mcvi_solver::BasePolicy;
use pomdp_core::belief::MixedBelief;
use pomdp_core::{Policy, Pomdp};
use rand::{Rng, RngExt};
use resource_constraints::{Budgeted, BudgetedVisible, CONTINUOUS_TOLERANCE, RcObservation, ResourceKind};
use smallvec::SmallVec;
use std::sync::Arc;

/// The budgeted planning model POMDP-RC.
pub type RcModel = Budgeted<RecognitionModel, PaperCosts>;
/// The exact belief of [`RcModel`]: remaining budgets and view known, class distribution.
pub type RcBelief = MixedBelief<BudgetedVisible<Visible>>;

/// Which greedy rule a [`HeuristicPolicy`] follows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Heuristic {
    /// Largest expected information gain among the readings the budgets allow.
    Infor,
    /// The paper's Infor (Sec. 4.2): the reading of largest expected information gain among all
    /// (view, observe action) pairs, whatever the travel or reading costs; when the budgets refuse
    /// it, classify by the posterior. Unlike [`Heuristic::Infor`] it never settles for an affordable
    /// second best, so it can stop early after a long move.
    PaperInfor,
    /// Nearest view first.
    Nearest,
    /// Information gain less `weight` times the relative move distance.
    InforNearest {
        /// The weight `w`.
        weight: f64,
    },
    /// Nearest view first, readings of one sensor only.
    LowestMemory {
        /// The sensor allowed.
        sensor: usize,
    },
    /// A random affordable reading.
    Random,
    /// The largest information gain per unit of resource `resource` (an index into the budgeted
    /// model's resources) that the move and the reading spend; readings that spend none of it rank
    /// by gain alone, above all others. For bandwidth budgets (Table 5): the most information per bit.
    InforPerCost {
        /// The resource.
        resource: usize,
    },
}

/// A reading the policy can afford: observe action `k` at view `view`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    /// The view.
    pub view: usize,
    /// The observe action.
    pub k: usize,
    /// The move distance to the view (0 at the current view).
    pub distance: f64,
    /// The expected information gain about the class, in nats.
    pub gain: f64,
}

/// Expected information gain of reading observe action `k` at `view` under class belief `b`:
///
/// ```text
/// I(X; O) = H(O) - H(O | X) = -Σ_o p(o) ln p(o) - Σ_c b(c) H(O | c),   p(o) = Σ_c b(c) p(o | c)
/// ```
///
/// with the row entropies `H(O | c)` precomputed by the observation model, so a candidate costs one
/// pass over its table and one logarithm per symbol (the form `H(X) - E_o H(X | o)` needs one per
/// symbol and class).
pub fn information_gain(model: &RecognitionModel, b: &[f64], view: usize, k: usize) -> f64 {
    let obs = model.observation_model();
    let levels = obs.specs()[k].levels();
    let block = obs.block(k, view);
    let mut small = [0.0f64; 64];
    let mut heap;
    let p_o: &mut [f64] = if levels <= small.len() {
        &mut small[..levels]
    } else {
        heap = vec![0.0; levels];
        &mut heap
    };
    let mut conditional = 0.0;
    for (c, (&bc, row)) in b.iter().zip(block.chunks_exact(levels)).enumerate() {
        if bc <= 0.0 {
            continue;
        }
        for (p, &l) in p_o.iter_mut().zip(row) {
            *p += bc * l;
        }
        conditional += bc * obs.row_entropy(k, view, c);
    }
    let marginal: f64 = p_o.iter().filter(|&&p| p > 0.0).map(|&p| -p * p.ln()).sum();
    (marginal - conditional).max(0.0)
}

/// An upper bound on [`information_gain`] that costs one pass over the classes and no logarithm:
/// `min(H(X), Σ_c b(c) KL(p_c || p_m))` with `m` the most likely class of `b` (the mutual information is
/// the least average divergence to any one distribution, and `p_m` is one).
pub fn information_bound(
    model: &RecognitionModel,
    b: &[f64],
    map: usize,
    entropy_b: f64,
    view: usize,
    k: usize,
) -> f64 {
    let obs = model.observation_model();
    let mut bound = 0.0;
    for (c, &bc) in b.iter().enumerate() {
        if bc > 0.0 {
            bound += bc * obs.divergences_to(k, view, c)[map];
        }
    }
    bound.min(entropy_b)
}

/// Whether costs `cost` fit the remaining budgets `remaining` under the budget wrapper's rules.
pub fn fits(model: &RcModel, remaining: &[f64], cost: &[f64]) -> bool {
    model.resources().iter().zip(remaining).zip(cost).all(|((r, &b), &c)| {
        let after = b - c;
        after >= 0.0 || (r.kind() == ResourceKind::Continuous && after >= -CONTINUOUS_TOLERANCE * r.budget())
    })
}

/// The readings affordable from belief `b`, with their distances and information gains. A reading that
/// would only repeat one already taken is left out (it returns the same value).
pub fn candidates(model: &RcModel, b: &RcBelief, sensor: Option<usize>) -> Vec<Candidate> {
    let mut out = affordable(model, b, sensor);
    for c in &mut out {
        c.gain = information_gain(model.inner(), b.hidden(), c.view, c.k);
    }
    out
}

/// The affordable readings of [`candidates`] in the same order, with `gain` left at 0.
pub(crate) fn affordable(model: &RcModel, b: &RcBelief, sensor: Option<usize>) -> Vec<Candidate> {
    readings(model, b, sensor, true)
}

/// Every reading not yet taken (and of `sensor`, if given), with its move distance; with `fitting`
/// only those whose move and reading fit the remaining budgets.
fn readings(model: &RcModel, b: &RcBelief, sensor: Option<usize>, fitting: bool) -> Vec<Candidate> {
    let inner = model.inner();
    let v = &b.visible;
    let specs = inner.observation_model().specs();
    let n_views = inner.observation_model().n_views();
    let has_moves = inner.actions().iter().any(|a| matches!(a, Act::Move(_)));
    let nr = model.resources().len();
    let mut out = Vec::new();
    let (mut move_cost, mut obs_costs) = (Vec::with_capacity(nr), Vec::with_capacity(nr * specs.len()));
    // What each observe action costs does not depend on the view here, but ask per view anyway
    // through the cost function (one call per action), so any cost function is honoured.
    let mut total = vec![0.0; nr];
    for view in 0..n_views {
        if view != v.inner.view && !has_moves {
            continue;
        }
        move_cost.clear();
        if view != v.inner.view {
            model.cost_function().at(v.inner.view, &Act::Move(view), &mut move_cost);
        } else {
            move_cost.resize(nr, 0.0);
        }
        if fitting && !fits(model, &v.remaining, &move_cost) {
            // Readings only add costs: none at this view can fit.
            continue;
        }
        let distance = distance_of(model, &move_cost);
        obs_costs.clear();
        for k in 0..specs.len() {
            model.cost_function().at(view, &Act::Observe(k), &mut obs_costs);
        }
        for (k, spec) in specs.iter().enumerate() {
            if sensor.is_some_and(|s| s != spec.sensor) || repeats(inner, &v.inner, view, k) {
                continue;
            }
            for ((t, a), c) in total.iter_mut().zip(&move_cost).zip(&obs_costs[k * nr..(k + 1) * nr]) {
                *t = a + c;
            }
            if !fitting || fits(model, &v.remaining, &total) {
                out.push(Candidate { view, k, distance, gain: 0.0 });
            }
        }
    }
    out
}

/// Whether reading `k` at `view` would repeat one kept in `v`.
pub(crate) fn repeats(model: &RecognitionModel, v: &Visible, view: usize, k: usize) -> bool {
    model.repeat() == crate::rc::Repeat::SameValue && v.seen_symbol(model.slot(view, k)).is_some()
}

pub(crate) fn distance_of(model: &RcModel, cost: &[f64]) -> f64 {
    model
        .cost_function()
        .uses()
        .iter()
        .zip(cost)
        .filter(|(u, _)| matches!(u, crate::rc::Consumption::Distance(_)))
        .map(|(_, c)| c)
        .sum()
}

/// The action that carries out a candidate: move there, or read if already there.
pub(crate) fn act_for(b: &RcBelief, c: &Candidate) -> Act {
    if c.view == b.visible.inner.view { Act::Observe(c.k) } else { Act::Move(c.view) }
}

/// Classify by the posterior's most likely class.
pub fn classify(b: &RcBelief) -> Act {
    Act::Classify(b.most_likely())
}

/// The exact class posterior a policy keeps during an episode: started from the initial observation,
/// updated by Bayes' rule after every step (shared by every policy of this module).
#[derive(Debug, Clone, Default)]
pub struct Posterior(Option<RcBelief>);

impl Posterior {
    /// Start an episode.
    ///
    /// # Errors
    /// When the model's initial belief cannot be formed.
    pub fn start(&mut self, model: &RcModel, o0: Option<&RcObservation<Obs>>) -> pomdp_core::Result<()> {
        self.0 = Some(MixedBelief::initial(model, o0)?);
        Ok(())
    }

    /// The current belief.
    ///
    /// # Panics
    /// Before [`Posterior::start`] (a misuse of the episode protocol, which `pomdp_core::sim` never
    /// commits).
    pub fn get(&self) -> &RcBelief {
        self.0.as_ref().expect("Policy::reset before act or observe")
    }

    /// Bayes' rule after `a` produced `o`.
    ///
    /// # Errors
    /// [`pomdp_core::Error::ImpossibleObservation`].
    pub fn update(&mut self, model: &RcModel, a: &Act, o: &RcObservation<Obs>) -> pomdp_core::Result<()> {
        self.0 = Some(self.get().update(model, a, o)?);
        Ok(())
    }
}

/// Implements [`Policy<RcModel>`] for a policy that keeps the exact class posterior in its field
/// `belief` ([`Posterior`]): `reset` starts the posterior and `observe` updates it by Bayes' rule,
/// each before running its given body; `act` runs its given body. Each body names the method's
/// arguments by patterns, the policy first: `reset(policy, model, o0, rng)`, `act(policy, model,
/// rng)`, `observe(policy, model, a, o, rng)`.
macro_rules! posterior_policy {
    (
        impl[$($generics:tt)*] for $ty:ty $(where [$($bounds:tt)*])?;
        reset($rs:pat, $rm:pat, $ro:pat, $rr:pat) $reset:block
        act($as:pat, $am:pat, $ar:pat) $act:block
        observe($os:pat, $om:pat, $oa:pat, $oo:pat, $or:pat) $observe:block
    ) => {
        impl<$($generics)*> Policy<RcModel> for $ty $(where $($bounds)*)? {
            fn reset<R: Rng + ?Sized>(
                &mut self,
                model: &RcModel,
                o0: Option<&RcObservation<Obs>>,
                rng: &mut R,
            ) -> pomdp_core::Result<()> {
                self.belief.start(model, o0)?;
                let ($rs, $rm, $ro, $rr) = (self, model, o0, rng);
                $reset
            }

            fn act<R: Rng + ?Sized>(&mut self, model: &RcModel, rng: &mut R) -> Act {
                let ($as, $am, $ar) = (self, model, rng);
                $act
            }

            fn observe<R: Rng + ?Sized>(
                &mut self,
                model: &RcModel,
                a: &Act,
                o: &RcObservation<Obs>,
                rng: &mut R,
            ) -> pomdp_core::Result<()> {
                self.belief.update(model, a, o)?;
                let ($os, $om, $oa, $oo, $or) = (self, model, a, o, rng);
                $observe
            }
        }
    };
}

/// Gains this small count as no information.
pub(crate) const NO_GAIN: f64 = 1e-9;

/// A greedy baseline over the exact class belief (see the module documentation).
#[derive(Debug, Clone)]
pub struct HeuristicPolicy {
    pub(crate) rule: Heuristic,
    /// The mean move distance between distinct views (the scale of InforNearest's penalty).
    pub(crate) reference_distance: f64,
    pub(crate) belief: Posterior,
}

impl HeuristicPolicy {
    /// A baseline following `rule`. `reference_distance` scales InforNearest's distance penalty (the
    /// mean move distance between distinct views; ignored by the other rules).
    pub fn new(rule: Heuristic, reference_distance: f64) -> Self {
        HeuristicPolicy {
            rule,
            reference_distance: reference_distance.max(f64::MIN_POSITIVE),
            belief: Posterior::default(),
        }
    }

    /// The rule.
    pub fn rule(&self) -> Heuristic {
        self.rule
    }

    pub(crate) fn choose<R: Rng + ?Sized>(&self, model: &RcModel, b: &RcBelief, rng: &mut R) -> Act {
        choose(self.rule, self.reference_distance, model, b, rng)
    }
}

/// The action of greedy rule `rule` at belief `b` (see the module documentation);
/// `reference_distance` scales InforNearest's distance penalty.
pub fn choose<R: Rng + ?Sized>(
    rule: Heuristic,
    reference_distance: f64,
    model: &RcModel,
    b: &RcBelief,
    rng: &mut R,
) -> Act {
    let sensor = match rule {
        Heuristic::LowestMemory { sensor } => Some(sensor),
        _ => None,
    };
    let mut cands = affordable(model, b, sensor);
    let inner = model.inner();
    let chosen = match rule {
        Heuristic::Random => {
            for c in &mut cands {
                c.gain = information_gain(inner, b.hidden(), c.view, c.k);
            }
            cands.retain(|c| c.gain > NO_GAIN);
            if cands.is_empty() {
                return classify(b);
            }
            Some(cands[rng.random_range(0..cands.len())])
        }
        Heuristic::Nearest | Heuristic::LowestMemory { .. } => nearest_informative(inner, b, &mut cands),
        Heuristic::Infor => most_informative(inner, b, &cands, 0.0, 1.0),
        Heuristic::PaperInfor => {
            let all = readings(model, b, None, false);
            most_informative(inner, b, &all, 0.0, 1.0).filter(|c| cands.iter().any(|a| a.view == c.view && a.k == c.k))
        }
        Heuristic::InforPerCost { resource } => most_informative_per_cost(model, b, &mut cands, resource),
        Heuristic::InforNearest { weight } => {
            most_informative(inner, b, &cands, weight, reference_distance.max(f64::MIN_POSITIVE))
        }
    };
    match chosen {
        Some(c) => act_for(b, &c),
        None => classify(b),
    }
}

/// The largest gain per unit of `resource` (ties to the earliest candidate), among informative
/// candidates; a candidate spending none of it counts as infinitely efficient.
pub(crate) fn most_informative_per_cost(
    model: &RcModel,
    b: &RcBelief,
    cands: &mut [Candidate],
    resource: usize,
) -> Option<Candidate> {
    let mut best: Option<(f64, f64, usize)> = None;
    let mut cost = Vec::new();
    for (i, c) in cands.iter_mut().enumerate() {
        c.gain = information_gain(model.inner(), b.hidden(), c.view, c.k);
        if c.gain <= NO_GAIN {
            continue;
        }
        cost.clear();
        if c.view != b.visible.inner.view {
            model.cost_function().at(b.visible.inner.view, &Act::Move(c.view), &mut cost);
        }
        let moved = cost.get(resource).copied().unwrap_or(0.0);
        cost.clear();
        model.cost_function().at(c.view, &Act::Observe(c.k), &mut cost);
        let spent = moved + cost.get(resource).copied().unwrap_or(0.0);
        let rate = if spent > 0.0 { c.gain / spent } else { f64::INFINITY };
        // Equal rates: the larger gain, then the earlier candidate.
        if best.is_none_or(|(r, g, _)| rate > r || (rate == r && c.gain > g)) {
            best = Some((rate, c.gain, i));
        }
    }
    best.map(|(_, _, i)| cands[i])
}

/// Nearest first: among the closest views not visited yet (else among all) with an informative
/// reading, the most informative one (ties to the earliest candidate). Gains are computed only for
/// the views it looks at.
pub(crate) fn nearest_informative(
    model: &RecognitionModel,
    b: &RcBelief,
    cands: &mut [Candidate],
) -> Option<Candidate> {
    let k_count = model.observation_model().specs().len() as u32;
    let visited = |view: usize| b.visible.inner.seen.iter().any(|&(slot, _)| (slot / k_count) as usize == view);
    let fresh: Vec<usize> = (0..cands.len()).filter(|&i| !visited(cands[i].view)).collect();
    if let Some(c) = nearest_in(model, b, cands, fresh) {
        return Some(c);
    }
    nearest_in(model, b, cands, (0..cands.len()).collect())
}

/// [`nearest_informative`] over the candidates `order` (indices into `cands`).
pub(crate) fn nearest_in(
    model: &RecognitionModel,
    b: &RcBelief,
    cands: &mut [Candidate],
    mut order: Vec<usize>,
) -> Option<Candidate> {
    order.sort_by(|&i, &j| cands[i].distance.total_cmp(&cands[j].distance).then(i.cmp(&j)));
    let mut at = 0;
    while at < order.len() {
        let d = cands[order[at]].distance;
        let end = order[at..].iter().position(|&i| cands[i].distance != d).map_or(order.len(), |n| at + n);
        for &i in &order[at..end] {
            let c = &mut cands[i];
            c.gain = information_gain(model, b.hidden(), c.view, c.k);
        }
        // Choose with the same key and tie rule as an exhaustive pass over the group.
        let mut pick: Option<usize> = None;
        for &i in &order[at..end] {
            if cands[i].gain > NO_GAIN
                && pick.is_none_or(|j| cands[i].gain > cands[j].gain || (cands[i].gain == cands[j].gain && i < j))
            {
                pick = Some(i);
            }
        }
        if let Some(i) = pick {
            return Some(cands[i]);
        }
        at = end;
    }
    None
}

/// The largest `gain - weight * distance / reference` (ties to the smaller distance, then the earliest
/// candidate), among informative candidates. Candidates are visited by decreasing
/// [`information_bound`] and the search stops once no bound can reach the best score, so the
/// choice is the exhaustive one at a fraction of the logarithms.
pub(crate) fn most_informative(
    model: &RecognitionModel,
    b: &RcBelief,
    cands: &[Candidate],
    weight: f64,
    reference: f64,
) -> Option<Candidate> {
    let hidden = b.hidden();
    let map = b.most_likely();
    let h = b.entropy();
    let penalty = |c: &Candidate| if weight == 0.0 { 0.0 } else { weight * c.distance / reference };
    let mut order: Vec<(f64, usize)> = cands
        .iter()
        .enumerate()
        .map(|(i, c)| (information_bound(model, hidden, map, h, c.view, c.k) - penalty(c), i))
        .collect();
    order.sort_unstable_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    // (score, -distance, index) of the best so far.
    let mut best: Option<(f64, f64, usize)> = None;
    for &(bound, i) in &order {
        if let Some((score, _, _)) = best
            && bound + 1e-9 < score
        {
            break;
        }
        let c = &cands[i];
        let gain = information_gain(model, hidden, c.view, c.k);
        if gain <= NO_GAIN {
            continue;
        }
        let key = (gain - penalty(c), -c.distance, i);
        let better = match best {
            None => true,
            Some(bk) => key.0 > bk.0 || (key.0 == bk.0 && (key.1 > bk.1 || (key.1 == bk.1 && key.2 < bk.2))),
        };
        if better {
            best = Some(key);
        }
    }
    best.map(|(_, _, i)| Candidate { gain: information_gain(model, hidden, cands[i].view, cands[i].k), ..cands[i] })
}

posterior_policy! {
    impl[] for HeuristicPolicy;
    reset(_, _, _, _) {
        Ok(())
    }
    act(policy, model, rng) {
        policy.choose(model, policy.belief.get(), rng)
    }
    observe(_, _, _, _, _) {
        Ok(())
    }
}

/// A greedy rule as the base policy of POMDP-RC's solver ([`mcvi_solver::base`]): MCVI starts from
/// the rule and improves on it, and the solved controller hands over to it where the graph says so.
///
/// The rule acts on the visible part of the budgeted model's state: the view, the remaining budgets
/// and the readings taken, from which [`RecognitionModel::posterior`] gives the exact class
/// posterior, so it behaves exactly as the [`HeuristicPolicy`] with the same rule.
///
/// The solver runs the rule millions of times from the same few visible parts (every sample of a
/// backup that saw the same reading starts from the same one), so deterministic rules remember their
/// choice per visible part; clones share that memory, so a clone must serve the same model (make a new
/// rule for a model with another observation model). The choice is a function of the visible part, so
/// remembering it changes no result, whatever the order in which threads fill it.
#[derive(Debug, Clone)]
pub struct RcBase {
    /// The rule.
    pub rule: Heuristic,
    /// InforNearest's distance scale (see [`HeuristicPolicy::new`]).
    pub reference_distance: f64,
    pub(crate) memo: Memo<VisibleKey, Act>,
}

/// A visible part as a hashable key: view, label, remaining budgets (their bits), readings.
pub(crate) type VisibleKey = SmallVec<[u64; 24]>;

pub(crate) fn visible_key(v: &Visible, remaining: &[f64]) -> VisibleKey {
    let mut key = VisibleKey::new();
    key.push(v.view as u64);
    key.push(v.label.map_or(u64::MAX, |l| l as u64));
    key.extend(remaining.iter().map(|r| r.to_bits()));
    key.extend(v.seen.iter().map(|&(slot, sym)| (u64::from(slot) << 16) | u64::from(sym)));
    key
}

impl RcBase {
    /// The base policy following `rule`.
    pub fn new(rule: Heuristic, reference_distance: f64) -> Self {
        RcBase { rule, reference_distance, memo: Memo::default() }
    }

    /// The exact belief the rule acts on at visible part `v`.
    pub fn belief(model: &RcModel, v: &BudgetedVisible<Visible>) -> RcBelief {
        let post = model.inner().posterior(&v.inner);
        MixedBelief::new(v.clone(), post).unwrap_or_else(|_| {
            // The posterior of a model is always a distribution; fall back to the prior regardless.
            let prior = model.inner().posterior(&Visible::at(v.inner.view));
            MixedBelief::new(v.clone(), prior).expect("the class prior is a distribution")
        })
    }
}

impl BasePolicy<RcModel> for RcBase {
    fn act<R: Rng + ?Sized>(
        &self,
        model: &RcModel,
        visible: &BudgetedVisible<Visible>,
        _belief: &[f64],
        rng: &mut R,
    ) -> Act {
        if self.rule == Heuristic::Random {
            return choose(self.rule, self.reference_distance, model, &Self::belief(model, visible), rng);
        }
        self.memo.get_or(visible_key(&visible.inner, &visible.remaining), || {
            choose(self.rule, self.reference_distance, model, &Self::belief(model, visible), rng)
        })
    }

    /// Classify by the posterior.
    fn stop(&self, model: &RcModel, visible: &BudgetedVisible<Visible>, _belief: &[f64]) -> Option<Act> {
        Some(classify(&Self::belief(model, visible)))
    }
}

/// The most actions that change nothing [`Guarded`] steps through before one world step; past it,
/// it classifies.
pub const MAX_PASSES: usize = 64;

/// The cost-penalised planning model of the conventional POMDP \[2\] (eq. 4).
pub type PenalizedModel = resource_constraints::CostPenalized<RecognitionModel, PaperCosts>;

/// Runs a policy planned on another model `M` (with the same actions and the plain observations) in
/// the budgeted model, classifying by the exact posterior whenever its action does not fit the
/// remaining budgets; its classify actions name the posterior's most likely class.
///
/// An action that changes nothing in the world, a move to the current view or a reading already
/// taken under [`crate::rc::Repeat::SameValue`], is not sent to the world: the guard hands the inner
/// policy the observation its planning model gives for it (nothing, or the value read before) and
/// asks again, as the plan's own simulations step through it (a policy graph's node can take such
/// an action where it is reached by another history than the one it was built for). After
/// [`MAX_PASSES`] of them in one step it classifies.
#[derive(Debug)]
pub struct Guarded<M, P> {
    pub(crate) planned_on: Arc<M>,
    pub(crate) inner: P,
    pub(crate) belief: Posterior,
    /// How many times the guard overrode the inner policy in this episode.
    pub overrides: u32,
}

impl<M, P: Clone> Clone for Guarded<M, P> {
    fn clone(&self) -> Self {
        Guarded {
            planned_on: Arc::clone(&self.planned_on),
            inner: self.inner.clone(),
            belief: self.belief.clone(),
            overrides: self.overrides,
        }
    }
}

impl<M, P> Guarded<M, P> {
    /// Guard `inner`, which was planned on `planned_on`.
    pub fn new(planned_on: Arc<M>, inner: P) -> Self {
        Guarded { planned_on, inner, belief: Posterior::default(), overrides: 0 }
    }
}

posterior_policy! {
    impl[M, P] for Guarded<M, P> where [M: Pomdp<Action = Act, Observation = Obs>, P: Policy<M>];
    reset(policy, _, o0, rng) {
        policy.overrides = 0;
        policy.inner.reset(&policy.planned_on, o0.and_then(RcObservation::inner), rng)
    }
    act(policy, model, rng) {
        let b = policy.belief.get();
        let visible = &b.visible.inner;
        let mut passes = 0;
        loop {
            let a = match policy.inner.act(&policy.planned_on, rng) {
                // The best label at any belief is the posterior's most likely class (see `MapLabel`).
                Act::Classify(_) | Act::ClassifyMap => return classify(b),
                a => a,
            };
            // What the planning model answers to an action that changes nothing here: a move to
            // the current view (nothing), a reading already taken under `Repeat::SameValue` (the
            // value read before). The plan steps through it without the world being asked.
            let known = match a {
                Act::Move(z) if z == visible.view => Some(Obs::Nothing),
                Act::Observe(k) if model.inner().is_repeat(visible, k) => {
                    visible.seen_symbol(model.inner().slot(visible.view, k)).map(Obs::Symbol)
                }
                _ => None,
            };
            if let Some(o) = known {
                passes += 1;
                if passes <= MAX_PASSES && policy.inner.observe(&policy.planned_on, &a, &o, rng).is_ok() {
                    continue;
                }
                policy.overrides += 1;
                return classify(b);
            }
            let mut cost = Vec::new();
            model.cost_function().at(visible.view, &a, &mut cost);
            if fits(model, &b.visible.remaining, &cost) {
                return a;
            }
            policy.overrides += 1;
            return classify(b);
        }
    }
    observe(policy, _, a, o, rng) {
        match o.inner() {
            Some(inner) => policy.inner.observe(&policy.planned_on, a, inner, rng),
            None => Ok(()),
        }
    }
}

/// The mean move distance between distinct views of a budgeted model (0 when it has no distance
/// resource or one view).
pub fn mean_move_distance(model: &RcModel) -> f64 {
    let nv = model.inner().observation_model().n_views();
    let mut cost = Vec::new();
    let (mut sum, mut n) = (0.0, 0usize);
    for i in 0..nv {
        for j in 0..nv {
            if i != j {
                cost.clear();
                model.cost_function().at(i, &Act::Move(j), &mut cost);
                sum += distance_of(model, &cost);
                n += 1;
            }
        }
    }
    if n == 0 { 0.0 } else { sum / n as f64 }
}

/// The visible part of a belief's state, for callers that only need the view.
pub fn view_of(b: &RcBelief) -> usize {
    b.visible.inner.view
}

/// Runs a policy of the budgeted model, but replaces the label of its classify actions by the most
/// likely class of the exact posterior.
///
/// With the reward of eq. (6) the best classify action at any belief is the posterior's most likely
/// class, so this changes *which* class a planned policy names, never *when* it stops or *where* it
/// looks. It matters for policy graphs built from few samples, whose edges for observations never
/// sampled lead to nodes planned for other beliefs.
#[derive(Debug, Clone)]
pub struct MapLabel<P> {
    pub(crate) inner: P,
    pub(crate) belief: Posterior,
}

impl<P> MapLabel<P> {
    /// Wrap `inner`.
    pub fn new(inner: P) -> Self {
        MapLabel { inner, belief: Posterior::default() }
    }
}

posterior_policy! {
    impl[P: Policy<RcModel>] for MapLabel<P>;
    reset(policy, model, o0, rng) {
        policy.inner.reset(model, o0, rng)
    }
    act(policy, model, rng) {
        match policy.inner.act(model, rng) {
            Act::Classify(_) | Act::ClassifyMap => classify(policy.belief.get()),
            a => a,
        }
    }
    observe(policy, model, a, o, rng) {
        policy.inner.observe(model, a, o, rng)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rc::Repeat;

    fn model() -> RecognitionModel {
        crate::rc::model::tests::two_view_model(Repeat::SameValue)
    }

    fn gain_by_posteriors(m: &RecognitionModel, b: &[f64], view: usize, k: usize) -> f64 {
        let obs = m.observation_model();
        let h = |p: &[f64]| p.iter().filter(|&&x| x > 0.0).map(|&x| -x * x.ln()).sum::<f64>();
        let mut expected = 0.0;
        for o in 0..obs.specs()[k].levels() {
            let joint: Vec<f64> = b.iter().enumerate().map(|(c, &bc)| bc * obs.row(k, view, c)[o]).collect();
            let p: f64 = joint.iter().sum();
            if p > 0.0 {
                expected += p * h(&joint.iter().map(|x| x / p).collect::<Vec<_>>());
            }
        }
        h(b) - expected
    }

    #[test]
    fn closed_form_gain_equals_the_posterior_entropy_form() {
        let m = model();
        for b in [[0.5, 0.5], [0.9, 0.1], [1.0, 0.0], [0.2, 0.8]] {
            for view in 0..2 {
                let fast = information_gain(&m, &b, view, 0);
                let slow = gain_by_posteriors(&m, &b, view, 0).max(0.0);
                assert!((fast - slow).abs() < 1e-12, "{b:?} view {view}: {fast} vs {slow}");
            }
        }
        // View 1 tells the classes apart, view 0 does not.
        assert!(information_gain(&m, &[0.5, 0.5], 1, 0) > 0.5);
        assert!(information_gain(&m, &[0.5, 0.5], 0, 0) < 1e-9);
    }

    #[test]
    fn posterior_from_the_readings_matches_bayes_updates() {
        let m = model();
        let mut v = Visible::at(1);
        let obs = m.observation_model();
        // Read symbol 3 at view 1: likely class 1.
        v = m.advance(&v, &Act::Observe(0), &Obs::Symbol(3));
        let post = m.posterior(&v);
        let l: Vec<f64> = (0..2).map(|c| obs.row(0, 1, c)[3]).collect();
        let want = [l[0] / (l[0] + l[1]), l[1] / (l[0] + l[1])];
        assert!((post[0] - want[0]).abs() < 1e-12 && (post[1] - want[1]).abs() < 1e-12, "{post:?}");
        assert!(post[1] > 0.9);
        // No readings: the prior.
        assert_eq!(m.posterior(&Visible::at(0)), vec![0.5, 0.5]);
    }
}
