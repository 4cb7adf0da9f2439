//! A default base policy for any enumerable mixed-observability model: a short exact lookahead
//! over the model's own rows.
//!
//! **What it is for:** seeding MCVI ([`crate::WithBase`]) on a model for which nobody wrote a
//! greedy rule, such as a cost-penalised recognition model (eq. (4) of Wang et al.), where the blind
//! start graph leaves the search to find every reading by itself. It knows nothing of the problem
//! beyond [`MixedObservable::expected_reward`], [`MixedObservable::observation_distribution`] and
//! the exact belief. **What it is not for:** models that cannot enumerate their outcomes (it
//! returns the first available action there, see [`Lookahead::act`]), deep lookaheads (a step
//! costs about (actions x distinct observations)^(depth - 1) x actions x hidden values), and large
//! action sets inside a solve: MCVI runs a base at every step of every simulation, and each visible
//! part the rule meets for the first time costs actions x hidden values reward calls. Measured on
//! the cost-penalised model of Table 2 (34 actions, 10 classes, 8 levels; `reproduce --quick`): one
//! MCVI solve from it did not finish in 300 s, where the same solve from the paper's greedy rules
//! takes about 2 s; rollouts there pass more distinct visible parts (views and sets of readings)
//! than any cache of the rows keeps (2^20 of them took 5 GB). It pays on small models and as a
//! policy of its own.
//!
//! # The rule
//! With V_0 = 0 and, over the actions available at every non-terminal hidden value the belief
//! allows,
//!
//! ```text
//! Q_d(v, b, a) = Σ_h b(h) R(v, h, a) + γ Σ_o p(o | v, b, a) V_{d-1}(v'(v, a, o), b_ao)
//! V_d(v, b)    = max_a Q_d(v, b, a)
//! ```
//!
//! the policy takes argmax_a Q_d (ties as [`Lookahead`] says). This is the oracle's
//! recursion ([`crate::oracle`]) cut at depth d: at depth 2 on a recognition model, a reading is
//! worth its cost less the expected gain of labelling after it, which is the classic myopic value
//! of information, and labelling now is worth r_c times the largest posterior.
//!
//! ```
//! use mcvi_solver::family::{Recognition, RecognitionSpec};
//! use mcvi_solver::lookahead::Lookahead;
//! use mcvi_solver::BasePolicy;
//! use pomdp_core::MixedObservable;
//! let model = Recognition::new(RecognitionSpec::smallest(1)).unwrap();
//! let v = model.initial_visible(None);
//! let b = model.initial_hidden(&v);
//! let rule = Lookahead::new(2).unwrap();
//! let mut rng = pomdp_core::rng::stream(1, 0);
//! let action = rule.act(&model, &v, &b, &mut rng);
//! assert!(pomdp_core::Pomdp::actions(&model).contains(&action));
//! ```

use std::any::Any;
use std::collections::HashMap;
use std::hash::Hasher;
use std::sync::{Arc, Mutex};

use pomdp_core::MixedObservable;
use rand::Rng;

use crate::base::BasePolicy;
use crate::oracle::add_to_branch;
use crate::{Error, Result};

/// What the rule needs of a visible part, for every action and hidden value: availability,
/// terminality and R(v, h, a) (`None` when the model cannot say).
struct Rows {
    terminal: Vec<bool>,
    /// `[a * nh + h]`.
    available: Vec<bool>,
    /// `[a * nh + h]`.
    reward: Option<Vec<f64>>,
    /// The actions that can be best at some belief: those available at every hidden value whose
    /// reward row no other such action's row dominates (ties keep the first), then those
    /// available at some hidden values only. V_1 maximises over these alone.
    candidates: Vec<usize>,
}

/// Rows per hash of the visible part, with the visible parts beside (for the equivalence check).
type Cache = HashMap<u64, Vec<Box<dyn Any + Send>>>;

/// The most visible parts whose rows the rule keeps; past it the cache starts afresh (results do
/// not depend on it, only speed).
const CACHE_ENTRIES: usize = 1 << 16;

/// The depth-d exact lookahead rule (see the module documentation).
///
/// The rule keeps, per visible part it has seen (up to equivalence,
/// [`MixedObservable::equivalent_visible`], for models that hash it), each action's availability
/// and expected rewards, so that the rollouts of a solve, which pass the same visible parts again
/// and again, ask the model once. Clones share that cache.
#[derive(Clone)]
pub struct Lookahead {
    depth: usize,
    cache: Arc<Mutex<Cache>>,
}

impl std::fmt::Debug for Lookahead {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Lookahead").field("depth", &self.depth).finish_non_exhaustive()
    }
}

impl Lookahead {
    /// The rule looking `depth` steps ahead (1 takes the best immediate expected reward; 2 is the
    /// myopic value of information on recognition models).
    ///
    /// # Errors
    /// [`Error::InvalidSetting`] for a depth of 0 or above 4 (a step would cost
    /// (actions x observations)^3 x actions x hidden values or more).
    pub fn new(depth: usize) -> Result<Self> {
        if !(1..=4).contains(&depth) {
            return Err(Error::InvalidSetting {
                name: "depth",
                value: depth.to_string(),
                reason: "a lookahead looks 1 to 4 steps ahead",
            });
        }
        Ok(Lookahead { depth, cache: Arc::new(Mutex::new(HashMap::new())) })
    }

    /// The number of steps looked ahead.
    pub fn depth(&self) -> usize {
        self.depth
    }

    /// Q_d(v, b, a) for every action of `model.actions()` (`None` where an action is not available
    /// at every live hidden value), or `None` when the model cannot enumerate its outcomes.
    pub fn q_values<M>(&self, model: &M, visible: &M::Visible, belief: &[f64]) -> Option<Vec<Option<f64>>>
    where
        M: MixedObservable + ?Sized,
        M::Visible: Send + 'static,
    {
        let q = self.q(model, visible, belief, self.depth)?;
        Some(q.into_iter().map(|q| q.map(|q| q.0)).collect())
    }

    fn rows<M>(&self, model: &M, visible: &M::Visible) -> Arc<Rows>
    where
        M: MixedObservable + ?Sized,
        M::Visible: Send + 'static,
    {
        let mut hasher = std::collections::hash_map::DefaultHasher::new();
        let key = model.hash_visible(visible, &mut hasher).then(|| hasher.finish());
        if let Some(key) = key {
            let cache = self.cache.lock().unwrap_or_else(|e| e.into_inner());
            if let Some(bucket) = cache.get(&key) {
                for e in bucket {
                    if let Some((v, rows)) = e.downcast_ref::<(M::Visible, Arc<Rows>)>()
                        && model.equivalent_visible(v, visible)
                    {
                        return Arc::clone(rows);
                    }
                }
            }
        }
        let rows = Arc::new(compute_rows(model, visible));
        if let Some(key) = key {
            let mut cache = self.cache.lock().unwrap_or_else(|e| e.into_inner());
            if cache.len() >= CACHE_ENTRIES {
                cache.clear();
            }
            cache.entry(key).or_default().push(Box::new((visible.clone(), Arc::clone(&rows))));
        }
        rows
    }

    /// (Q_d, its immediate part) per action; `None` for an action not available at every live
    /// hidden value.
    fn q<M>(&self, model: &M, visible: &M::Visible, b: &[f64], depth: usize) -> Option<Vec<Option<(f64, f64)>>>
    where
        M: MixedObservable + ?Sized,
        M::Visible: Send + 'static,
    {
        let nh = b.len();
        let rows = self.rows(model, visible);
        let reward = rows.reward.as_ref()?;
        let live: Vec<usize> = (0..nh).filter(|&h| b[h] > 0.0 && !rows.terminal[h]).collect();
        let gamma = model.discount();
        let mut q = Vec::with_capacity(model.actions().len());
        let (mut transition, mut observations) = (Vec::new(), Vec::new());
        for (a, action) in model.actions().iter().enumerate() {
            if live.is_empty() || !live.iter().all(|&h| rows.available[a * nh + h]) {
                q.push(None);
                continue;
            }
            let immediate: f64 = live.iter().map(|&h| b[h] * reward[a * nh + h]).sum();
            if depth == 1 {
                q.push(Some((immediate, immediate)));
                continue;
            }
            // Per observation: the unnormalised next belief.
            let mut branches: Vec<(M::Observation, Vec<f64>)> = Vec::new();
            for &h in &live {
                transition.clear();
                model.hidden_transition(visible, h, action, &mut transition);
                for &(h2, t) in &transition {
                    if t <= 0.0 || h2 >= nh {
                        continue;
                    }
                    observations.clear();
                    if !model.observation_distribution(visible, action, h2, &mut observations) {
                        return None;
                    }
                    for (o, p) in observations.drain(..) {
                        let w = b[h] * t * p;
                        if w.is_nan() || w <= 0.0 {
                            continue;
                        }
                        add_to_branch(&mut branches, o, h2, w, nh);
                    }
                }
            }
            let mut future = 0.0;
            // One action's branches usually lead to equivalent visible parts (they differ only in
            // what was seen): the last one's rows are reused without hashing.
            let mut last: Option<(M::Visible, Arc<Rows>)> = None;
            for (o, w) in branches {
                let total: f64 = w.iter().sum();
                let next: Vec<f64> = w.iter().map(|x| x / total).collect();
                let v2 = model.next_visible(visible, action, &o);
                let value = if depth == 2 {
                    let rows = match &last {
                        Some((v, r)) if model.equivalent_visible(v, &v2) => Arc::clone(r),
                        _ => {
                            let r = self.rows(model, &v2);
                            last = Some((v2, Arc::clone(&r)));
                            r
                        }
                    };
                    value_1(&rows, &next)?
                } else {
                    best(&self.q(model, &v2, &next, depth - 1)?).map_or(0.0, |(x, _)| x)
                };
                future += total * value;
            }
            q.push(Some((immediate + gamma * future, immediate)));
        }
        Some(q)
    }
}

fn compute_rows<M: MixedObservable + ?Sized>(model: &M, visible: &M::Visible) -> Rows {
    let nh = model.hidden_count();
    let states: Vec<M::State> = (0..nh).map(|h| model.compose(visible, h)).collect();
    let terminal = states.iter().map(|s| model.is_terminal(s)).collect();
    let actions = model.actions();
    let mut available = Vec::with_capacity(actions.len() * nh);
    let mut reward = Some(Vec::with_capacity(actions.len() * nh));
    for action in actions {
        for (h, s) in states.iter().enumerate() {
            let ok = model.is_available(s, action);
            available.push(ok);
            if let Some(r) = reward.as_mut() {
                match if ok { model.expected_reward(visible, h, action) } else { Some(0.0) } {
                    Some(x) => r.push(x),
                    None => reward = None,
                }
            }
        }
    }
    let candidates = match &reward {
        Some(r) => candidates(r, &available, nh),
        None => Vec::new(),
    };
    Rows { terminal, available, reward, candidates }
}

/// [`Rows::candidates`].
fn candidates(reward: &[f64], available: &[bool], nh: usize) -> Vec<usize> {
    let na = available.len() / nh.max(1);
    let everywhere: Vec<usize> = (0..na).filter(|&a| available[a * nh..(a + 1) * nh].iter().all(|&x| x)).collect();
    let row = |a: usize| &reward[a * nh..(a + 1) * nh];
    let dominates = |a: usize, c: usize| row(a).iter().zip(row(c)).all(|(x, y)| x >= y);
    let mut out = Vec::new();
    for (i, &c) in everywhere.iter().enumerate() {
        // Dominated by an earlier row, or strictly by a later one (equal rows keep the first).
        let beaten = everywhere[..i].iter().any(|&a| dominates(a, c))
            || everywhere[i + 1..].iter().any(|&a| dominates(a, c) && !dominates(c, a));
        if !beaten {
            out.push(c);
        }
    }
    out.extend((0..na).filter(|&a| !everywhere.contains(&a) && available[a * nh..(a + 1) * nh].iter().any(|&x| x)));
    out
}

/// V_1(v, b) = max_a Σ_h b(h) R(v, h, a) over the actions available at every live hidden value
/// (0 when none is live or none is available), from the rows of v; `None` when the model cannot say.
fn value_1(rows: &Rows, b: &[f64]) -> Option<f64> {
    let reward = rows.reward.as_ref()?;
    let nh = b.len();
    let live = |h: usize| b[h] > 0.0 && !rows.terminal[h];
    if !(0..nh).any(live) {
        return Some(0.0);
    }
    let mut best: Option<f64> = None;
    for &a in &rows.candidates {
        if !(0..nh).all(|h| !live(h) || rows.available[a * nh + h]) {
            continue;
        }
        let x: f64 = (0..nh).filter(|&h| live(h)).map(|h| b[h] * reward[a * nh + h]).sum();
        best = Some(best.map_or(x, |m: f64| m.max(x)));
    }
    Some(best.unwrap_or(0.0))
}

/// The largest Q and its action: among Qs within 1e-9 (relative) of each other the one earning the
/// most now, then the first. Without the second rule an action that changes nothing (a move to the
/// current view) ties with the best one and, taken again and again, never ends the episode.
fn best(q: &[Option<(f64, f64)>]) -> Option<(f64, usize)> {
    let mut out: Option<(f64, f64, usize)> = None;
    for (a, x) in q.iter().enumerate() {
        if let Some((x, now)) = *x {
            let better = out.is_none_or(|(m, m_now, _)| {
                let tol = 1e-9 * m.abs().max(1.0);
                x > m + tol || (x >= m - tol && now > m_now + tol)
            });
            if better {
                out = Some((x, now, a));
            }
        }
    }
    out.map(|(x, _, a)| (x, a))
}

impl<M> BasePolicy<M> for Lookahead
where
    M: MixedObservable + ?Sized,
    M::Visible: Send + 'static,
{
    /// argmax_a Q_d(v, b, a) (see [`Lookahead`] for ties). On a model that cannot enumerate its
    /// outcomes, or where nothing is available, the first available action (the first action when
    /// none is).
    fn act<R: Rng + ?Sized>(&self, model: &M, visible: &M::Visible, belief: &[f64], _rng: &mut R) -> M::Action {
        let chosen = self.q(model, visible, belief, self.depth).and_then(|q| best(&q)).map(|(_, a)| a);
        let index = chosen.unwrap_or_else(|| {
            let rows = self.rows(model, visible);
            let nh = model.hidden_count();
            let h = (0..nh).find(|&h| belief.get(h).is_some_and(|p| *p > 0.0)).unwrap_or(0);
            (0..model.actions().len()).find(|&a| rows.available.get(a * nh + h) == Some(&true)).unwrap_or(0)
        });
        model.actions()[index].clone()
    }

    /// The best action by immediate expected reward (labelling the most likely class, on a
    /// recognition model).
    fn stop(&self, model: &M, visible: &M::Visible, belief: &[f64]) -> Option<M::Action> {
        let (_, a) = best(&self.q(model, visible, belief, 1)?)?;
        Some(model.actions()[a].clone())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::family::{Recognition, RecognitionSpec};
    use crate::oracle::Oracle;
    use pomdp_core::Pomdp;

    #[test]
    fn depth_is_checked() {
        assert!(Lookahead::new(0).is_err());
        assert!(Lookahead::new(5).is_err());
        assert_eq!(Lookahead::new(3).unwrap().depth(), 3);
    }

    /// The depth-d value equals the oracle's d-step value at the start.
    #[test]
    fn its_values_are_the_oracles_cut_at_the_same_depth() {
        for seed in 0..3 {
            let model = Recognition::new(RecognitionSpec::smallest(seed)).unwrap();
            let v = model.initial_visible(None);
            let b = model.initial_hidden(&v);
            for depth in 1..=3 {
                let q = Lookahead::new(depth).unwrap().q_values(&model, &v, &b).unwrap();
                let value = q.iter().flatten().fold(f64::NEG_INFINITY, |m, &x| m.max(x));
                let exact = Oracle::new(&model).horizon(depth).solve(&v, &b).unwrap().value;
                assert!((value - exact).abs() < 1e-9, "seed {seed} depth {depth}: {value} against {exact}");
            }
        }
    }

    /// The exact value of following `rule` from (v, b) for `t` steps (a policy-evaluation recursion).
    fn follow(
        model: &Recognition,
        rule: &Lookahead,
        v: &<Recognition as MixedObservable>::Visible,
        b: &[f64],
        t: usize,
    ) -> f64 {
        let live: Vec<usize> =
            (0..b.len()).filter(|&h| b[h] > 0.0 && !model.is_terminal(&model.compose(v, h))).collect();
        if t == 0 || live.is_empty() {
            return 0.0;
        }
        let mut rng = pomdp_core::rng::stream(0, 0);
        let action = rule.act(model, v, b, &mut rng);
        let mut value = 0.0;
        let mut branches: Vec<(<Recognition as pomdp_core::Pomdp>::Observation, Vec<f64>)> = Vec::new();
        let mut out = Vec::new();
        for &h in &live {
            out.clear();
            value += b[h] * crate::backend::mixed::enumerate_outcomes(model, v, h, &action, &mut out).unwrap();
            for (h2, p, o) in out.drain(..) {
                add_to_branch(&mut branches, o, h2, b[h] * p, b.len());
            }
        }
        for (o, w) in branches {
            let total: f64 = w.iter().sum();
            let next: Vec<f64> = w.iter().map(|x| x / total).collect();
            value += model.discount() * total * follow(model, rule, &model.next_visible(v, &action, &o), &next, t - 1);
        }
        value
    }

    /// As a whole policy, the depth-2 rule is worth at least labelling at once (it reads only where a
    /// reading pays in expectation, and labels at the end) and at most the optimum; on the family it
    /// reads first somewhere.
    #[test]
    fn as_a_policy_it_lies_between_labelling_at_once_and_the_optimum() {
        let mut read_first = 0;
        for seed in 0..6 {
            let model = Recognition::new(RecognitionSpec::smallest(seed)).unwrap();
            let v = model.initial_visible(None);
            let b = model.initial_hidden(&v);
            let h = model.episode_bound();
            let rule = Lookahead::new(2).unwrap();
            let value = follow(&model, &rule, &v, &b, h);
            let (at_once, first) = best(&rule.q(&model, &v, &b, 1).unwrap()).unwrap();
            let optimum = Oracle::new(&model).horizon(h).solve(&v, &b).unwrap().value;
            assert!(
                value >= at_once - 1e-9 && value <= optimum + 1e-9,
                "seed {seed}: {at_once} <= {value} <= {optimum}"
            );
            let mut rng = pomdp_core::rng::stream(0, 0);
            if rule.act(&model, &v, &b, &mut rng) != pomdp_core::Pomdp::actions(&model)[first] {
                read_first += 1;
            }
        }
        assert!(read_first > 0, "the rule labelled at once on every model");
    }
}
