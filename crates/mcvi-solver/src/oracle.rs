//! An exact oracle for small mixed-observability models: for tests and for measuring the solver.
//!
//! **What it is for:** knowing the optimal value of a small model exactly, so that a test can say "the
//! solver is within 1% of the optimum" instead of "the solver found something". **What it is not for:**
//! anything large: it enumerates the belief tree, which grows exponentially with the horizon. It is
//! meant for models with a handful of hidden values, visible values and observations, such as the
//! [`crate::family`] of small recognition models.
//!
//! # The recursion
//! For an *enumerable* model ([`MixedObservable::observation_distribution`] and
//! [`MixedObservable::expected_reward`] answer), the optimal t-step value at visible part v and hidden
//! belief b is
//!
//! ```text
//! V_0(v, b) = 0
//! V_t(v, b) = max_a  Σ_h b(h) R(v, h, a) + γ Σ_o p(o | v, b, a) V_{t-1}(v'(v, a, o), b_ao)
//! p(o | v, b, a) = Σ_h b(h) Σ_h' p(h' | v, h, a) p(o | v, a, h'),   b_ao(h') ∝ Σ_h b(h) p(h' | v, h, a) p(o | v, a, h')
//! ```
//!
//! over the actions available at every non-terminal state the belief allows; terminal states earn
//! nothing. Values are memoised on (v, t, b), the belief rounded to 1e-12, so that histories reaching
//! the same belief in a different order are solved once (the memo is what makes it "dynamic
//! programming on the belief tree"). With a horizon at least as long as every episode (budgets end
//! them), V_t is the optimal value of the model itself.
//!
//! ```
//! use mcvi_solver::family::{Recognition, RecognitionSpec};
//! use mcvi_solver::oracle::Oracle;
//! let model = Recognition::new(RecognitionSpec::smallest(1)).unwrap();
//! let exact = Oracle::new(&model).horizon(model.episode_bound()).solve_start().unwrap();
//! assert!(exact.value > 5.0 && exact.value <= 10.0, "{exact:?}");
//! ```

use std::collections::HashMap;
use std::hash::Hasher;

use pomdp_core::MixedObservable;

use crate::backend::mixed::enumerate_outcomes;
use crate::{Error, Result};

/// Values per (hash of v, steps left, rounded belief), with the visible values beside.
type Memo<V> = HashMap<(u64, usize, Vec<i64>), Vec<(V, f64)>>;

/// The oracle's answer at one belief.
#[derive(Debug, Clone, PartialEq)]
pub struct ExactValue {
    /// The optimal value V_H(v, b).
    pub value: f64,
    /// The index of an optimal first action (`None` when nothing can be done: a terminal belief).
    pub action: Option<usize>,
    /// The number of distinct (v, t, b) the recursion solved.
    pub beliefs: usize,
}

/// The exact solver (see the module documentation).
pub struct Oracle<'m, M: MixedObservable + ?Sized> {
    model: &'m M,
    horizon: usize,
    max_beliefs: usize,
    memo: Memo<M::Visible>,
    solved: usize,
}

impl<'m, M: MixedObservable + ?Sized> Oracle<'m, M> {
    /// An oracle for `model` with horizon 20 and at most 5,000,000 beliefs.
    pub fn new(model: &'m M) -> Self {
        Oracle { model, horizon: 20, max_beliefs: 5_000_000, memo: HashMap::new(), solved: 0 }
    }

    /// The horizon H (steps). Use at least the longest episode the model allows.
    pub fn horizon(mut self, horizon: usize) -> Self {
        self.horizon = horizon;
        self
    }

    /// Give up with an error past this many distinct beliefs (the memory bound).
    pub fn max_beliefs(mut self, n: usize) -> Self {
        self.max_beliefs = n;
        self
    }

    /// The optimal value at the model's start: the visible start without an initial observation and
    /// its initial hidden belief. For models whose start depends on an initial observation, call
    /// [`Oracle::solve`] per start and weigh the answers.
    ///
    /// # Errors
    /// As [`Oracle::solve`].
    pub fn solve_start(&mut self) -> Result<ExactValue> {
        let v = self.model.initial_visible(None);
        let b = self.model.initial_hidden(&v);
        self.solve(&v, &b)
    }

    /// The optimal H-step value at visible part `visible` and hidden belief `hidden`.
    ///
    /// # Errors
    /// [`Error::InvalidModel`] when the model is not enumerable, does not hash its visible part
    /// ([`MixedObservable::hash_visible`]), the belief has the wrong length, or the tree passes
    /// [`Oracle::max_beliefs`].
    pub fn solve(&mut self, visible: &M::Visible, hidden: &[f64]) -> Result<ExactValue> {
        if hidden.len() != self.model.hidden_count() {
            return Err(Error::InvalidModel {
                reason: format!(
                    "a hidden belief of {} values for {} hidden values",
                    hidden.len(),
                    self.model.hidden_count()
                ),
            });
        }
        let (value, action) = self.value(visible, hidden, self.horizon)?;
        Ok(ExactValue { value, action, beliefs: self.solved })
    }

    fn key(&self, visible: &M::Visible, t: usize, b: &[f64]) -> Result<(u64, usize, Vec<i64>)> {
        let mut h = std::collections::hash_map::DefaultHasher::new();
        if !self.model.hash_visible(visible, &mut h) {
            return Err(Error::InvalidModel {
                reason: "the oracle memoises on the visible part: implement MixedObservable::hash_visible".into(),
            });
        }
        Ok((h.finish(), t, b.iter().map(|p| (p * 1e12).round() as i64).collect()))
    }

    fn value(&mut self, visible: &M::Visible, b: &[f64], t: usize) -> Result<(f64, Option<usize>)> {
        let model = self.model;
        let live: Vec<usize> =
            (0..b.len()).filter(|&h| b[h] > 0.0 && !model.is_terminal(&model.compose(visible, h))).collect();
        if t == 0 || live.is_empty() {
            return Ok((0.0, None));
        }
        let key = self.key(visible, t, b)?;
        if let Some(v) =
            self.memo.get(&key).and_then(|bucket| bucket.iter().find(|e| model.equivalent_visible(&e.0, visible)))
        {
            return Ok((v.1, None));
        }
        let gamma = model.discount();
        let nh = b.len();
        let mut best: Option<(f64, usize)> = None;
        let mut outcomes = Vec::new();
        for (a, action) in model.actions().iter().enumerate() {
            if !live.iter().all(|&h| model.is_available(&model.compose(visible, h), action)) {
                continue;
            }
            let mut q = 0.0;
            // Per observation: the unnormalised next belief over the non-terminal next states.
            let mut branches: Vec<(M::Observation, Vec<f64>)> = Vec::new();
            for &h in &live {
                outcomes.clear();
                let r = enumerate_outcomes(model, visible, h, action, &mut outcomes).ok_or_else(|| {
                    Error::InvalidModel {
                        reason: "the oracle needs an enumerable model (MixedObservable::observation_distribution and expected_reward)".into(),
                    }
                })?;
                q += b[h] * r;
                for (h2, p, o) in outcomes.drain(..) {
                    add_to_branch(&mut branches, o, h2, b[h] * p, nh);
                }
            }
            for (o, w) in branches {
                let v2 = model.next_visible(visible, action, &o);
                let total: f64 = w.iter().sum();
                if total <= 0.0 {
                    continue;
                }
                let next: Vec<f64> = w.iter().map(|x| x / total).collect();
                let (v, _) = self.value(&v2, &next, t - 1)?;
                q += gamma * total * v;
            }
            if best.is_none_or(|(x, _)| q > x + 1e-12) {
                best = Some((q, a));
            }
        }
        let (value, action) = match best {
            Some((q, a)) => (q, Some(a)),
            None => (0.0, None),
        };
        self.solved += 1;
        if self.solved > self.max_beliefs {
            return Err(Error::InvalidModel {
                reason: format!("the exact belief tree passed {} beliefs (Oracle::max_beliefs)", self.max_beliefs),
            });
        }
        self.memo.entry(key).or_default().push((visible.clone(), value));
        Ok((value, action))
    }
}

/// Add weight `w` on hidden value `h2` to the branch of observation `o` (a new branch, over `nh`
/// hidden values, when `o` has none yet): the unnormalised next beliefs of a belief-tree step.
pub(crate) fn add_to_branch<O: PartialEq>(branches: &mut Vec<(O, Vec<f64>)>, o: O, h2: usize, w: f64, nh: usize) {
    match branches.iter_mut().find(|x| x.0 == o) {
        Some(x) => x.1[h2] += w,
        None => {
            let mut v = vec![0.0; nh];
            v[h2] = w;
            branches.push((o, v));
        }
    }
}
