//! Exact beliefs over a finite state set: dense and sparse.

use rand::Rng;

use crate::model::{Explicit, sample_dense};
use crate::{Error, Result};

/// Shannon entropy in nats of a list of probabilities (zero terms contribute nothing).
pub(crate) fn entropy_of<'a>(probs: impl IntoIterator<Item = &'a f64>) -> f64 {
    probs.into_iter().filter(|&&p| p > 0.0).map(|&p| -p * p.ln()).sum()
}

/// Check and normalise a probability vector.
pub(crate) fn normalised(mut probs: Vec<f64>, what: &str) -> Result<Vec<f64>> {
    let mut sum = 0.0;
    for &p in &probs {
        if !(p.is_finite() && p >= 0.0) {
            return Err(Error::InvalidProbability { what: what.to_string(), value: p });
        }
        sum += p;
    }
    if !(sum > 0.0 && sum.is_finite()) {
        return Err(Error::NotNormalized { what: what.to_string(), sum, tolerance: f64::INFINITY });
    }
    for p in &mut probs {
        *p /= sum;
    }
    Ok(probs)
}

/// The index of the largest entry; ties go to the smallest index (0 for an empty slice). The rule
/// every `most_likely` of this module follows, for callers that hold bare probabilities.
///
/// ```
/// assert_eq!(pomdp_core::belief::argmax(&[0.2, 0.5, 0.5]), 1);
/// assert_eq!(pomdp_core::belief::argmax(&[]), 0);
/// ```
pub fn argmax(values: &[f64]) -> usize {
    let mut best = 0;
    for (i, &v) in values.iter().enumerate() {
        if v > values[best] {
            best = i;
        }
    }
    best
}

/// A dense exact belief: one probability per state.
///
/// Bayes' rule for action a and observation o (the update of every exact POMDP belief):
///
/// ```text
/// b'(s') = O(a, s', o) · Σ_s T(s, a, s') · b(s) / p(o | b, a)
/// ```
///
/// # Example
/// ```
/// use pomdp_core::{FiniteModel, belief::DiscreteBelief};
/// let t = vec![vec![vec![1.0, 0.0], vec![0.0, 1.0]]];
/// let o = vec![vec![vec![0.85, 0.15], vec![0.15, 0.85]]];
/// let r = vec![vec![0.0], vec![0.0]];
/// let m = FiniteModel::from_dense(&t, &o, &r, vec![0.5, 0.5], 0.95).unwrap();
/// let b = DiscreteBelief::initial(&m);
/// let b = b.update(&m, 0, 0).unwrap();
/// assert!((b.probs()[0] - 0.85).abs() < 1e-12);
/// assert_eq!(b.most_likely(), 0);
/// ```
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct DiscreteBelief {
    probs: Vec<f64>,
}

impl DiscreteBelief {
    /// A belief from probabilities, normalised to sum to one.
    ///
    /// # Errors
    /// [`Error::InvalidProbability`] for a negative or non-finite entry; [`Error::NotNormalized`] when
    /// the entries sum to zero.
    pub fn new(probs: Vec<f64>) -> Result<Self> {
        Ok(DiscreteBelief { probs: normalised(probs, "belief")? })
    }

    /// The uniform belief over `n` states (`n > 0`).
    ///
    /// # Errors
    /// [`Error::InvalidSetting`] when `n` is zero.
    pub fn uniform(n: usize) -> Result<Self> {
        if n == 0 {
            return Err(Error::InvalidSetting { name: "n", value: "0".into(), reason: "a belief needs a state" });
        }
        Ok(DiscreteBelief { probs: vec![1.0 / n as f64; n] })
    }

    /// The model's initial belief b0.
    pub fn initial<M: Explicit + ?Sized>(model: &M) -> Self {
        DiscreteBelief { probs: model.initial_belief().to_vec() }
    }

    /// The probabilities, one per state.
    pub fn probs(&self) -> &[f64] {
        &self.probs
    }

    /// The number of states.
    pub fn len(&self) -> usize {
        self.probs.len()
    }

    /// Whether the belief has no state (never true for a constructed belief).
    pub fn is_empty(&self) -> bool {
        self.probs.is_empty()
    }

    /// Shannon entropy in nats.
    pub fn entropy(&self) -> f64 {
        entropy_of(&self.probs)
    }

    /// The most likely state (the smallest index among ties).
    pub fn most_likely(&self) -> usize {
        argmax(&self.probs)
    }

    /// E_b[f(s)].
    pub fn expectation(&self, mut f: impl FnMut(usize) -> f64) -> f64 {
        self.probs.iter().enumerate().filter(|(_, p)| **p > 0.0).map(|(s, &p)| p * f(s)).sum()
    }

    /// Draw a state.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> usize {
        sample_dense(&self.probs, 1.0, rng)
    }

    /// The predicted next-state distribution Σ_s T(s, a, .) b(s), unnormalised only by round-off.
    pub fn predict<M: Explicit + ?Sized>(&self, model: &M, action: usize) -> Vec<f64> {
        let mut next = vec![0.0; model.state_count()];
        for (s, &p) in self.probs.iter().enumerate() {
            if p > 0.0 {
                for &(s2, t) in model.transition(s, action) {
                    next[s2] += p * t;
                }
            }
        }
        next
    }

    /// p(o | b, a) for every observation.
    pub fn observation_probabilities<M: Explicit + ?Sized>(&self, model: &M, action: usize) -> Vec<f64> {
        let pred = self.predict(model, action);
        let mut out = vec![0.0; model.observation_count()];
        for (s2, &p) in pred.iter().enumerate() {
            if p > 0.0 {
                for &(o, q) in model.observation(action, s2) {
                    out[o] += p * q;
                }
            }
        }
        out
    }

    /// Bayes' rule: the belief after `action` and `observation`.
    ///
    /// # Errors
    /// [`Error::ImpossibleObservation`] when the observation has probability zero from this belief;
    /// [`Error::IndexOutOfRange`] for an action or observation out of range.
    pub fn update<M: Explicit + ?Sized>(&self, model: &M, action: usize, observation: usize) -> Result<Self> {
        check_indices(model, self.probs.len(), action, observation)?;
        let mut next = self.predict(model, action);
        let mut total = 0.0;
        for (s2, p) in next.iter_mut().enumerate() {
            if *p > 0.0 {
                let q = model.observation(action, s2).iter().find(|e| e.0 == observation).map_or(0.0, |e| e.1);
                *p *= q;
                total += *p;
            }
        }
        if total <= 0.0 {
            return Err(Error::ImpossibleObservation {
                action: format!("{action:?}"),
                observation: format!("{observation:?}"),
            });
        }
        next.iter_mut().for_each(|p| *p /= total);
        Ok(DiscreteBelief { probs: next })
    }
}

fn check_indices<M: Explicit + ?Sized>(model: &M, len: usize, action: usize, observation: usize) -> Result<()> {
    if len != model.state_count() {
        return Err(Error::DimensionMismatch { what: "belief length".into(), expected: model.state_count(), got: len });
    }
    if action >= model.action_count() {
        return Err(Error::IndexOutOfRange { what: "action", index: action, count: model.action_count() });
    }
    if observation >= model.observation_count() {
        return Err(Error::IndexOutOfRange {
            what: "observation",
            index: observation,
            count: model.observation_count(),
        });
    }
    Ok(())
}

/// A sparse exact belief: only the states with positive probability, sorted by index.
///
/// The same Bayes update as [`DiscreteBelief`], at a cost proportional to the number of (s, s') pairs
/// with positive T rather than |S|^2: the right belief where T is sparse and only a few states are
/// possible at once.
///
/// ```
/// use pomdp_core::{FiniteModel, belief::{DiscreteBelief, SparseBelief}};
/// let t = vec![vec![vec![1.0, 0.0], vec![0.0, 1.0]]];
/// let o = vec![vec![vec![0.85, 0.15], vec![0.15, 0.85]]];
/// let r = vec![vec![0.0], vec![0.0]];
/// let m = FiniteModel::from_dense(&t, &o, &r, vec![0.5, 0.5], 0.95).unwrap();
/// let s = SparseBelief::initial(&m).update(&m, 0, 1).unwrap();
/// let d = DiscreteBelief::initial(&m).update(&m, 0, 1).unwrap();
/// assert!((s.probability(1) - d.probs()[1]).abs() < 1e-12);
/// ```
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SparseBelief {
    n_states: usize,
    entries: Vec<(usize, f64)>,
}

impl SparseBelief {
    /// A sparse belief over `n_states` states from `(state, weight)` pairs (duplicates are summed,
    /// zeros dropped), normalised.
    ///
    /// # Errors
    /// [`Error::IndexOutOfRange`], [`Error::InvalidProbability`], or [`Error::NotNormalized`] when the
    /// weights sum to zero.
    pub fn new(n_states: usize, mut entries: Vec<(usize, f64)>) -> Result<Self> {
        for &(s, p) in &entries {
            if s >= n_states {
                return Err(Error::IndexOutOfRange { what: "state", index: s, count: n_states });
            }
            if !(p.is_finite() && p >= 0.0) {
                return Err(Error::InvalidProbability { what: format!("belief entry for state {s}"), value: p });
            }
        }
        merge_sorted(&mut entries);
        let total: f64 = entries.iter().map(|e| e.1).sum();
        if total.is_nan() || total <= 0.0 {
            return Err(Error::NotNormalized { what: "belief".into(), sum: total, tolerance: f64::INFINITY });
        }
        entries.iter_mut().for_each(|e| e.1 /= total);
        Ok(SparseBelief { n_states, entries })
    }

    /// The model's initial belief b0.
    pub fn initial<M: Explicit + ?Sized>(model: &M) -> Self {
        let entries = model.initial_belief().iter().copied().enumerate().filter(|e| e.1 > 0.0).collect();
        SparseBelief { n_states: model.state_count(), entries }
    }

    /// The `(state, probability)` pairs with positive probability, sorted by state.
    pub fn entries(&self) -> &[(usize, f64)] {
        &self.entries
    }

    /// The probability of `state`.
    pub fn probability(&self, state: usize) -> f64 {
        self.entries.binary_search_by_key(&state, |e| e.0).map_or(0.0, |i| self.entries[i].1)
    }

    /// The dense form.
    pub fn to_dense(&self) -> DiscreteBelief {
        let mut probs = vec![0.0; self.n_states];
        for &(s, p) in &self.entries {
            probs[s] = p;
        }
        DiscreteBelief { probs }
    }

    /// Shannon entropy in nats.
    pub fn entropy(&self) -> f64 {
        entropy_of(self.entries.iter().map(|e| &e.1))
    }

    /// The most likely state (the smallest index among ties).
    pub fn most_likely(&self) -> usize {
        let mut best = self.entries[0];
        for &e in &self.entries[1..] {
            if e.1 > best.1 {
                best = e;
            }
        }
        best.0
    }

    /// E_b[f(s)].
    pub fn expectation(&self, mut f: impl FnMut(usize) -> f64) -> f64 {
        self.entries.iter().map(|&(s, p)| p * f(s)).sum()
    }

    /// Draw a state.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> usize {
        crate::model::sample_sparse(&self.entries, rng)
    }

    /// Bayes' rule, touching only the reachable states.
    ///
    /// # Errors
    /// As [`DiscreteBelief::update`].
    pub fn update<M: Explicit + ?Sized>(&self, model: &M, action: usize, observation: usize) -> Result<Self> {
        check_indices(model, self.n_states, action, observation)?;
        // Propagate: Σ_s T(s, a, s') b(s) over the support. When the reachable pairs are many compared
        // with |S|, a dense scratch row is cheaper than sorting and merging the pairs.
        let work: usize = self.entries.iter().map(|&(s, _)| model.transition(s, action).len()).sum();
        let mut next: Vec<(usize, f64)>;
        if work * 4 >= self.n_states {
            let mut acc = vec![0.0; self.n_states];
            for &(s, p) in &self.entries {
                for &(s2, t) in model.transition(s, action) {
                    acc[s2] += p * t;
                }
            }
            next = acc.into_iter().enumerate().filter(|e| e.1 > 0.0).collect();
        } else {
            next = Vec::with_capacity(work);
            for &(s, p) in &self.entries {
                for &(s2, t) in model.transition(s, action) {
                    next.push((s2, p * t));
                }
            }
            merge_sorted(&mut next);
        }
        let mut total = 0.0;
        next.retain_mut(|(s2, p)| {
            let q = model.observation(action, *s2).iter().find(|e| e.0 == observation).map_or(0.0, |e| e.1);
            *p *= q;
            total += *p;
            *p > 0.0
        });
        if total <= 0.0 {
            return Err(Error::ImpossibleObservation {
                action: format!("{action:?}"),
                observation: format!("{observation:?}"),
            });
        }
        next.iter_mut().for_each(|e| e.1 /= total);
        Ok(SparseBelief { n_states: self.n_states, entries: next })
    }
}

/// Sort by index, sum duplicates, drop zeros.
fn merge_sorted(entries: &mut Vec<(usize, f64)>) {
    entries.sort_unstable_by_key(|e| e.0);
    let mut out: Vec<(usize, f64)> = Vec::with_capacity(entries.len());
    for &(s, p) in entries.iter() {
        match out.last_mut() {
            Some(last) if last.0 == s => last.1 += p,
            _ => out.push((s, p)),
        }
    }
    out.retain(|e| e.1 > 0.0);
    *entries = out;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::FiniteModel;

    fn tiger() -> FiniteModel {
        // listen, open-left, open-right
        crate::models::tiger()
    }

    #[test]
    fn two_listens_agree() {
        let m = tiger();
        let b = DiscreteBelief::initial(&m).update(&m, 0, 0).unwrap().update(&m, 0, 0).unwrap();
        let expect = 0.85f64.powi(2) / (0.85f64.powi(2) + 0.15f64.powi(2));
        assert!((b.probs()[0] - expect).abs() < 1e-12);
        let s = SparseBelief::initial(&m).update(&m, 0, 0).unwrap().update(&m, 0, 0).unwrap();
        assert!((s.probability(0) - expect).abs() < 1e-12);
        assert!(b.entropy() < std::f64::consts::LN_2);
    }

    #[test]
    fn impossible_observation_is_an_error() {
        let t = vec![vec![vec![1.0, 0.0], vec![0.0, 1.0]]];
        let o = vec![vec![vec![1.0, 0.0], vec![0.0, 1.0]]];
        let r = vec![vec![0.0], vec![0.0]];
        let m = FiniteModel::from_dense(&t, &o, &r, vec![1.0, 0.0], 0.95).unwrap();
        let b = DiscreteBelief::initial(&m);
        assert!(matches!(b.update(&m, 0, 1), Err(Error::ImpossibleObservation { .. })));
        assert!(matches!(b.update(&m, 3, 1), Err(Error::IndexOutOfRange { what: "action", .. })));
        assert!(matches!(SparseBelief::initial(&m).update(&m, 0, 1), Err(Error::ImpossibleObservation { .. })));
    }

    #[test]
    fn constructors_validate() {
        assert!(DiscreteBelief::new(vec![0.0, 0.0]).is_err());
        assert!(DiscreteBelief::new(vec![-1.0, 2.0]).is_err());
        assert!(SparseBelief::new(2, vec![(2, 1.0)]).is_err());
        let s = SparseBelief::new(3, vec![(2, 1.0), (0, 1.0), (2, 2.0)]).unwrap();
        assert_eq!(s.entries(), &[(0, 0.25), (2, 0.75)]);
        assert_eq!(s.most_likely(), 2);
        assert!((s.expectation(|x| x as f64) - 1.5).abs() < 1e-12);
    }
}
