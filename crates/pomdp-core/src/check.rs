//! Does a model's sampler agree with its stated distributions?
//!
//! A [`MixedObservable`] model writes its dynamics twice: once as a sampler ([`Generative::step`](crate::Generative::step)) and
//! once as what exact beliefs and solvers read ([`MixedObservable::next_visible`],
//! [`MixedObservable::hidden_transition`], [`MixedObservable::hidden_likelihood`] and, when the model
//! is enumerable, [`MixedObservable::observation_distribution`] and
//! [`MixedObservable::expected_reward`]). Nothing in the type system makes the two agree; a sampler that
//! draws the camera reading with one noise level while the likelihood assumes another gives beliefs
//! that are confidently wrong, and a solver that plans on the stated distributions a policy that is
//! evaluated on the other. [`check_mixed`] draws `samples` steps for every (state, action) pair it is
//! given and compares.
//!
//! # What is compared
//! For each state s = (v, h) and each action a the model offers there, with N steps drawn from s:
//!
//! | check | kind | fails when |
//! |---|---|---|
//! | visible successor | exact, every sample | `visible(s')` differs from `next_visible(v, a, o)` |
//! | terminal flag | exact, every sample | `Step::terminal` differs from `is_terminal(s')` |
//! | hidden range | exact, every sample | `hidden(s')` is not below `hidden_count()` |
//! | stated rows | exact | a `hidden_transition` or `observation_distribution` row is not a distribution, or `hidden_likelihood` differs from the row it should equal |
//! | support | exact, every sample | a sampled h' or o has probability 0 under the stated row (or likelihood 0) |
//! | hidden transition | statistical | the frequencies of h' are further than the bound from `hidden_transition` |
//! | observations | statistical, enumerable models | among the samples with a given h', the frequencies of o are further than the bound from `observation_distribution(v, a, h')` |
//! | reward | statistical, when `expected_reward` is given | the sample mean is further than the bound from it |
//!
//! # The bound, and why the threshold is sound
//! Frequencies are compared with the stated distribution p by total variation,
//! TV(p̂, p) = ½ Σ_x |p̂(x) − p(x)|, which bounds the error of every event at once. The threshold is the
//! Bretagnolle-Huber-Carol inequality: for n independent draws from a distribution on k values,
//! P(‖p̂ − p‖₁ ≥ λ) ≤ 2^k e^(−nλ²/2). Solving for a failure probability δ,
//!
//! ```text
//! TV(p̂, p) < sqrt((k ln 2 + ln(1/δ)) / (2n))    with probability at least 1 − δ,
//! ```
//!
//! with k the size of the stated row's support (under a consistent model no draw falls outside it, and
//! a draw that does is reported as an exact disagreement). Unlike the chi-square test, it holds for
//! every n, with no minimum expected count per cell, so rare observations need no pooling. The
//! observation test of one h' uses the samples that drew that h': given their number, they are
//! independent draws from O(v, a, h', .), so the bound applies conditionally and hence overall.
//!
//! Rewards use Hoeffding's inequality, |mean − R| < range · sqrt(ln(2/δ) / (2n)), with the range
//! taken from the samples; that is exact for deterministic rewards (range 0: the mean must equal R up to
//! round-off) and an approximation for random ones, whose true range may be wider than the sampled one.
//!
//! The number of statistical tests is fixed before sampling: for every pair, one hidden-transition
//! test, one observation test per hidden value and one reward test. Each test runs at
//! δ = (1 − confidence) / tests (Bonferroni), so a consistent model is reported inconsistent with
//! probability at most 1 − confidence over the whole check; the exact checks never fire on a
//! consistent model.
//!
//! # Determinism
//! Pair i draws from [`crate::rng::stream`]`(seed, i)`; pairs run in parallel and are reported in
//! order, so the report is the same for any number of threads.
//!
//! # Example
//! A coin whose sampler says heads with 80% after a peek while its likelihood says 70%: caught.
//! ```
//! use pomdp_core::check::{CheckParams, Finding, check_mixed};
//! use pomdp_core::rand::{Rng, RngExt};
//! use pomdp_core::{Generative, MixedObservable, Pomdp, Step};
//!
//! struct Coin { sampled: f64, stated: f64 }
//! impl Pomdp for Coin {
//!     type State = usize; // 0 heads, 1 tails; the hidden part; nothing visible
//!     type Action = u8;
//!     type Observation = bool;
//!     fn actions(&self) -> &[u8] { &[0] }
//!     fn discount(&self) -> f64 { 0.95 }
//! }
//! impl Generative for Coin {
//!     fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> usize { rng.random_range(0..2) }
//!     fn step<R: Rng + ?Sized>(&self, s: &usize, _: &u8, rng: &mut R) -> Step<usize, bool> {
//!         let right = rng.random_bool(self.sampled);
//!         Step { next: *s, observation: (*s == 0) == right, reward: -1.0, terminal: false }
//!     }
//! }
//! impl MixedObservable for Coin {
//!     type Visible = ();
//!     fn hidden_count(&self) -> usize { 2 }
//!     fn visible(&self, _: &usize) {}
//!     fn hidden(&self, s: &usize) -> usize { *s }
//!     fn compose(&self, _: &(), h: usize) -> usize { h }
//!     fn initial_visible(&self, _: Option<&bool>) {}
//!     fn initial_hidden(&self, _: &()) -> Vec<f64> { vec![0.5, 0.5] }
//!     fn next_visible(&self, _: &(), _: &u8, _: &bool) {}
//!     fn hidden_likelihood(&self, _: &(), _: &u8, h: usize, heads: &bool) -> f64 {
//!         if (h == 0) == *heads { self.stated } else { 1.0 - self.stated }
//!     }
//!     fn observation_distribution(&self, v: &(), a: &u8, h: usize, out: &mut Vec<(bool, f64)>) -> bool {
//!         out.extend([true, false].map(|o| (o, self.hidden_likelihood(v, a, h, &o))));
//!         true
//!     }
//! }
//!
//! let params = CheckParams { samples: 4000, ..CheckParams::default() };
//! let good = check_mixed(&Coin { sampled: 0.8, stated: 0.8 }, &[0, 1], &params)?;
//! assert!(good.is_consistent(), "{good}");
//! let bad = check_mixed(&Coin { sampled: 0.8, stated: 0.7 }, &[0, 1], &params)?;
//! assert!(matches!(bad.findings[0].kind, Finding::Observation { .. }), "{bad}");
//! println!("{bad}");
//! # Ok::<(), pomdp_core::Error>(())
//! ```

use std::collections::HashMap;
use std::fmt;
use std::hash::{BuildHasher, Hash, Hasher};

use rayon::prelude::*;

use crate::model::MixedObservable;
use crate::{Error, Result};
use rand::RngExt;

/// How far a stated probability may be from the row it must equal, or a row's sum from one, before an
/// exact check reports it.
pub const EXACT_TOLERANCE: f64 = 1e-9;

/// What [`check_mixed`] is asked to do.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckParams {
    /// Steps drawn per (state, action) pair; at least 1 (a few thousand resolve differences of a few
    /// percentage points).
    pub samples: usize,
    /// The probability, in (0, 1), that a consistent model passes every statistical test.
    pub confidence: f64,
    /// The seed of the draws.
    pub seed: u64,
    /// How many findings the report keeps (in pair order); the total is counted regardless.
    pub max_findings: usize,
}

impl Default for CheckParams {
    /// 2000 samples, confidence 0.999, seed 0, 20 findings.
    fn default() -> Self {
        CheckParams { samples: 2000, confidence: 0.999, seed: 0, max_findings: 20 }
    }
}

impl CheckParams {
    /// Check the settings.
    ///
    /// # Errors
    /// [`Error::InvalidSetting`] naming `samples` (zero) or `confidence` (outside (0, 1)).
    pub fn check(&self) -> Result<()> {
        if self.samples == 0 {
            return Err(Error::InvalidSetting {
                name: "samples",
                value: "0".into(),
                reason: "at least one sample per (state, action) pair is needed",
            });
        }
        if !(self.confidence > 0.0 && self.confidence < 1.0) {
            return Err(Error::InvalidSetting {
                name: "confidence",
                value: self.confidence.to_string(),
                reason: "must lie strictly between 0 and 1",
            });
        }
        Ok(())
    }
}

/// One disagreement between the sampler and the stated model.
#[derive(Debug, Clone, PartialEq)]
pub enum Finding {
    /// The frequencies of the observations drawn with hidden successor `hidden_next` are further from
    /// `observation_distribution` than the bound allows. `observation` is the value whose frequency
    /// differs most.
    Observation {
        /// h'.
        hidden_next: usize,
        /// The observation whose frequency differs most, formatted with `Debug`.
        observation: String,
        /// Its stated probability.
        expected: f64,
        /// Its sampled frequency.
        observed: f64,
        /// The total variation between the sampled frequencies and the stated row.
        distance: f64,
        /// The bound the distance exceeds.
        bound: f64,
        /// The samples with this h'.
        samples: usize,
    },
    /// The frequencies of the hidden successor are further from `hidden_transition` than the bound
    /// allows. `hidden_next` is the value whose frequency differs most.
    HiddenTransition {
        /// The h' whose frequency differs most.
        hidden_next: usize,
        /// Its stated probability.
        expected: f64,
        /// Its sampled frequency.
        observed: f64,
        /// The total variation between the sampled frequencies and the stated row.
        distance: f64,
        /// The bound the distance exceeds.
        bound: f64,
        /// The samples.
        samples: usize,
    },
    /// The sampler drew a value the stated model gives probability 0.
    Impossible {
        /// What was drawn: `h'=3`, or `o=..` (with its h').
        what: String,
        /// How many of the samples drew it.
        count: usize,
        /// The samples it is counted among.
        samples: usize,
    },
    /// The visible part of a sampled successor is not what `next_visible` gives for its observation.
    Visible {
        /// The sampled observation, formatted with `Debug`.
        observation: String,
        /// `next_visible(v, a, o)`, formatted.
        expected: String,
        /// `visible(s')` of the sampled successor, formatted.
        sampled: String,
    },
    /// A sampled step's `terminal` flag differs from `is_terminal` of its successor.
    Terminal {
        /// The step's flag.
        flag: bool,
        /// `is_terminal(s')`.
        is_terminal: bool,
    },
    /// A sampled successor's hidden part is out of range.
    HiddenRange {
        /// The hidden part.
        hidden: usize,
        /// `hidden_count()`.
        count: usize,
    },
    /// A stated row is not a distribution (a negative or non-finite entry, or a sum other than one).
    NotDistribution {
        /// Which row: `hidden_transition`, or `observation_distribution(h'=..)`.
        row: String,
        /// Its sum (NaN when an entry is invalid).
        sum: f64,
    },
    /// `hidden_likelihood` differs from the probability `observation_distribution` states.
    Likelihood {
        /// h'.
        hidden_next: usize,
        /// The observation, formatted with `Debug`.
        observation: String,
        /// `hidden_likelihood(v, a, h', o)`.
        likelihood: f64,
        /// The probability in `observation_distribution(v, a, h')`.
        distribution: f64,
    },
    /// The mean sampled reward is further from `expected_reward` than the bound allows.
    Reward {
        /// `expected_reward(v, h, a)`.
        expected: f64,
        /// The sample mean.
        observed: f64,
        /// The bound the difference exceeds.
        bound: f64,
        /// The samples.
        samples: usize,
    },
}

/// A finding with the pair it was found at.
#[derive(Debug, Clone, PartialEq)]
pub struct Disagreement {
    /// The index of the state in the slice given to [`check_mixed`].
    pub state_index: usize,
    /// The state, formatted with `Debug`.
    pub state: String,
    /// The action, formatted with `Debug`.
    pub action: String,
    /// What disagrees.
    pub kind: Finding,
}

/// What [`check_mixed`] found.
#[derive(Debug, Clone, PartialEq)]
pub struct ConsistencyReport {
    /// The (state, action) pairs sampled (terminal states and unavailable actions are skipped).
    pub pairs: usize,
    /// Steps drawn in all.
    pub samples: usize,
    /// Statistical tests, each run at `(1 - confidence) / tests`.
    pub tests: usize,
    /// The confidence asked for.
    pub confidence: f64,
    /// Whether the observation rows were checked against frequencies (the model is enumerable at every
    /// pair); when false only likelihood positivity of the drawn observations was checked.
    pub observations_enumerated: bool,
    /// The first findings, in pair order (at most [`CheckParams::max_findings`]).
    pub findings: Vec<Disagreement>,
    /// The number of findings in all.
    pub findings_total: usize,
}

impl ConsistencyReport {
    /// Whether nothing disagreed.
    pub fn is_consistent(&self) -> bool {
        self.findings_total == 0
    }
}

impl fmt::Display for ConsistencyReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "consistency: {} pairs, {} samples, {} tests at confidence {}: {}",
            self.pairs,
            self.samples,
            self.tests,
            self.confidence,
            if self.is_consistent() { "consistent".to_string() } else { format!("{} findings", self.findings_total) }
        )?;
        for d in &self.findings {
            write!(f, "  state #{} {} action {}: ", d.state_index, d.state, d.action)?;
            match &d.kind {
                Finding::Observation { hidden_next, observation, expected, observed, distance, bound, samples } => {
                    writeln!(
                        f,
                        "observations given h'={hidden_next}: o={observation} stated {expected:.4}, sampled {observed:.4}; TV {distance:.4} > bound {bound:.4} ({samples} samples)"
                    )
                }
                Finding::HiddenTransition { hidden_next, expected, observed, distance, bound, samples } => writeln!(
                    f,
                    "hidden transition: h'={hidden_next} stated {expected:.4}, sampled {observed:.4}; TV {distance:.4} > bound {bound:.4} ({samples} samples)"
                ),
                Finding::Impossible { what, count, samples } => {
                    writeln!(f, "drew {what} {count} of {samples} times, which the stated model gives probability 0")
                }
                Finding::Visible { observation, expected, sampled } => {
                    writeln!(
                        f,
                        "after o={observation} next_visible gives {expected}, the sampled successor has {sampled}"
                    )
                }
                Finding::Terminal { flag, is_terminal } => {
                    writeln!(f, "a step says terminal={flag}, is_terminal of its successor says {is_terminal}")
                }
                Finding::HiddenRange { hidden, count } => {
                    writeln!(f, "a successor's hidden part {hidden} is out of range (hidden_count {count})")
                }
                Finding::NotDistribution { row, sum } => writeln!(f, "{row} is not a distribution (sum {sum})"),
                Finding::Likelihood { hidden_next, observation, likelihood, distribution } => writeln!(
                    f,
                    "hidden_likelihood(h'={hidden_next}, o={observation}) = {likelihood} but observation_distribution says {distribution}"
                ),
                Finding::Reward { expected, observed, bound, samples } => writeln!(
                    f,
                    "reward: expected_reward {expected:.4}, sample mean {observed:.4}; difference > bound {bound:.4} ({samples} samples)"
                ),
            }?;
        }
        if self.findings_total > self.findings.len() {
            writeln!(f, "  ... and {} more", self.findings_total - self.findings.len())?;
        }
        Ok(())
    }
}

/// The Bretagnolle-Huber-Carol bound on the total variation between the frequencies of `n` draws from
/// a distribution on `support` values and the distribution, exceeded with probability at most `delta`:
/// `sqrt((support ln 2 + ln(1/delta)) / (2n))`.
///
/// ```
/// use pomdp_core::check::tv_bound;
/// let b = tv_bound(2, 1000, 0.001);
/// assert!((b - ((2.0 * 2f64.ln() + 1000f64.ln()) / 2000.0).sqrt()).abs() < 1e-15);
/// assert!(tv_bound(2, 4000, 0.001) < b); // more samples, a tighter bound
/// ```
pub fn tv_bound(support: usize, n: usize, delta: f64) -> f64 {
    ((support as f64 * std::f64::consts::LN_2 + (1.0 / delta).ln()) / (2.0 * n as f64)).sqrt()
}

/// Check `model`'s sampler against its stated distributions at every non-terminal state of `states` and
/// every action available there (see the [module documentation](self) for what is compared and the
/// bounds).
///
/// # Errors
/// [`Error::InvalidSetting`] for invalid `params` or when `states` holds no non-terminal state.
pub fn check_mixed<M>(model: &M, states: &[M::State], params: &CheckParams) -> Result<ConsistencyReport>
where
    M: MixedObservable + Sync,
{
    params.check()?;
    let mut pairs = Vec::new();
    for (i, s) in states.iter().enumerate() {
        if model.is_terminal(s) {
            continue;
        }
        for (a, action) in model.actions().iter().enumerate() {
            if model.is_available(s, action) {
                pairs.push((i, a));
            }
        }
    }
    if pairs.is_empty() {
        return Err(Error::InvalidSetting {
            name: "states",
            value: format!("{} states", states.len()),
            reason: "no non-terminal state with an available action to sample from",
        });
    }
    let hidden_count = model.hidden_count();
    let tests = pairs.len() * (2 + hidden_count);
    let delta = (1.0 - params.confidence) / tests as f64;
    let outcomes: Vec<PairOutcome> = pairs
        .par_iter()
        .enumerate()
        .map(|(k, &(i, a))| check_pair(model, &states[i], a, params.samples, delta, params.seed, k as u64))
        .collect();
    let mut report = ConsistencyReport {
        pairs: pairs.len(),
        samples: pairs.len() * params.samples,
        tests,
        confidence: params.confidence,
        observations_enumerated: outcomes.iter().all(|o| o.enumerated),
        findings: Vec::new(),
        findings_total: 0,
    };
    for (&(i, a), outcome) in pairs.iter().zip(outcomes) {
        for kind in outcome.findings {
            report.findings_total += 1;
            if report.findings.len() < params.max_findings {
                report.findings.push(Disagreement {
                    state_index: i,
                    state: format!("{:?}", states[i]),
                    action: format!("{:?}", model.actions()[a]),
                    kind,
                });
            }
        }
    }
    Ok(report)
}

/// Distinct states met on `rollouts` random walks of up to `depth` steps from the initial state (actions
/// uniform among the available ones), in the order first met, at most `max_states` of them: a set of
/// states to give [`check_mixed`] when the model does not list its own.
///
/// States are told apart by their visible part (hashed through [`MixedObservable::hash_visible`] when
/// the model can, compared with `==`) and their hidden part. Walk i draws from
/// [`crate::rng::stream`]`(seed, i)`.
///
/// # Errors
/// [`Error::InvalidSetting`] when `rollouts` or `max_states` is zero.
pub fn reachable_states<M: MixedObservable>(
    model: &M,
    rollouts: usize,
    depth: usize,
    max_states: usize,
    seed: u64,
) -> Result<Vec<M::State>> {
    for (name, value) in [("rollouts", rollouts), ("max_states", max_states)] {
        if value == 0 {
            return Err(Error::InvalidSetting { name, value: "0".into(), reason: "must be at least 1" });
        }
    }
    let mut found: Vec<M::State> = Vec::new();
    let mut index: HashMap<u64, Vec<usize>> = HashMap::new();
    let hasher = std::hash::BuildHasherDefault::<std::collections::hash_map::DefaultHasher>::default();
    let mut add = |s: &M::State, found: &mut Vec<M::State>| {
        let (v, h) = (model.visible(s), model.hidden(s));
        let mut state = hasher.build_hasher();
        let key = if model.hash_visible(&v, &mut state) {
            h.hash(&mut state);
            state.finish()
        } else {
            0
        };
        let bucket = index.entry(key).or_default();
        if !bucket.iter().any(|&j| model.hidden(&found[j]) == h && model.visible(&found[j]) == v) {
            bucket.push(found.len());
            found.push(s.clone());
        }
    };
    'walks: for r in 0..rollouts {
        let mut rng = crate::rng::stream(seed, r as u64);
        let mut s = model.initial_state(&mut rng);
        for _ in 0..=depth {
            if found.len() >= max_states {
                break 'walks;
            }
            add(&s, &mut found);
            if model.is_terminal(&s) {
                break;
            }
            let offered: Vec<&M::Action> = model.actions().iter().filter(|a| model.is_available(&s, a)).collect();
            if offered.is_empty() {
                break;
            }
            let a = offered[rng.random_range(0..offered.len())];
            s = model.step(&s, a, &mut rng).next;
        }
    }
    Ok(found)
}

struct PairOutcome {
    findings: Vec<Finding>,
    enumerated: bool,
}

/// Sampled frequencies against a stated row; `Some((value, stated, sampled, tv))` for the value that
/// differs most, with the total variation.
fn compare<K: Clone + Eq + Hash>(stated: &[(K, f64)], counts: &HashMap<K, usize>, n: usize) -> (K, f64, f64, f64) {
    let mut l1 = 0.0;
    let mut worst = (stated[0].0.clone(), stated[0].1, 0.0, -1.0);
    for (k, p) in stated {
        let f = counts.get(k).copied().unwrap_or(0) as f64 / n as f64;
        let d = (f - p).abs();
        l1 += d;
        if d > worst.3 {
            worst = (k.clone(), *p, f, d);
        }
    }
    (worst.0, worst.1, worst.2, l1 / 2.0)
}

/// A row's validity: `None` when it is a distribution, else its sum (NaN for an invalid entry).
fn row_problem<K>(row: &[(K, f64)]) -> Option<f64> {
    if row.iter().any(|&(_, p)| !(p.is_finite() && p >= 0.0)) {
        return Some(f64::NAN);
    }
    let sum: f64 = row.iter().map(|&(_, p)| p).sum();
    ((sum - 1.0).abs() > EXACT_TOLERANCE || row.is_empty()).then_some(sum)
}

fn check_pair<M: MixedObservable>(
    model: &M,
    state: &M::State,
    action_index: usize,
    n: usize,
    delta: f64,
    seed: u64,
    pair: u64,
) -> PairOutcome {
    let action = &model.actions()[action_index];
    let (v, h) = (model.visible(state), model.hidden(state));
    let hidden_count = model.hidden_count();
    let mut findings = Vec::new();
    let mut rng = crate::rng::stream(seed, pair);

    let mut hidden_counts: HashMap<usize, usize> = HashMap::new();
    let mut observations: Vec<HashMap<M::Observation, usize>> = vec![HashMap::new(); hidden_count];
    let (mut sum, mut lo, mut hi) = (0.0, f64::INFINITY, f64::NEG_INFINITY);
    let (mut visible_reported, mut terminal_reported, mut range_reported) = (false, false, false);
    for _ in 0..n {
        let step = model.step(state, action, &mut rng);
        let h2 = model.hidden(&step.next);
        if h2 >= hidden_count {
            if !range_reported {
                findings.push(Finding::HiddenRange { hidden: h2, count: hidden_count });
                range_reported = true;
            }
            continue;
        }
        *hidden_counts.entry(h2).or_default() += 1;
        if !visible_reported {
            let expected = model.next_visible(&v, action, &step.observation);
            let sampled = model.visible(&step.next);
            if expected != sampled {
                findings.push(Finding::Visible {
                    observation: format!("{:?}", step.observation),
                    expected: format!("{expected:?}"),
                    sampled: format!("{sampled:?}"),
                });
                visible_reported = true;
            }
        }
        let is_terminal = model.is_terminal(&step.next);
        if step.terminal != is_terminal && !terminal_reported {
            findings.push(Finding::Terminal { flag: step.terminal, is_terminal });
            terminal_reported = true;
        }
        *observations[h2].entry(step.observation).or_default() += 1;
        sum += step.reward;
        lo = lo.min(step.reward);
        hi = hi.max(step.reward);
    }

    // The hidden transition.
    let mut row = Vec::new();
    model.hidden_transition(&v, h, action, &mut row);
    let drawn: usize = hidden_counts.values().sum();
    if let Some(sum) = row_problem(&row) {
        findings.push(Finding::NotDistribution { row: "hidden_transition".into(), sum });
    } else if drawn > 0 {
        let mut impossible: Vec<(usize, usize)> = hidden_counts
            .iter()
            .filter(|(k, _)| !row.iter().any(|(j, p)| j == *k && *p > 0.0))
            .map(|(&k, &c)| (k, c))
            .collect();
        impossible.sort_unstable();
        for (k, c) in impossible {
            findings.push(Finding::Impossible { what: format!("h'={k}"), count: c, samples: drawn });
        }
        let support = row.iter().filter(|(_, p)| *p > 0.0).count();
        let bound = tv_bound(support, drawn, delta);
        let (k, expected, observed, distance) = compare(&row, &hidden_counts, drawn);
        if distance >= bound {
            findings.push(Finding::HiddenTransition {
                hidden_next: k,
                expected,
                observed,
                distance,
                bound,
                samples: drawn,
            });
        }
    }

    // The observations, per hidden successor, in the order of h'.
    let mut enumerated = true;
    let mut dist = Vec::new();
    for (h2, counts) in observations.iter().enumerate() {
        let m: usize = counts.values().sum();
        if m == 0 {
            continue;
        }
        let mut drawn: Vec<(&M::Observation, usize)> = counts.iter().map(|(o, &c)| (o, c)).collect();
        drawn.sort_by(|x, y| y.1.cmp(&x.1).then_with(|| format!("{:?}", x.0).cmp(&format!("{:?}", y.0))));
        dist.clear();
        if !model.observation_distribution(&v, action, h2, &mut dist) {
            enumerated = false;
            // Only exact checks: every drawn observation is possible, and the likelihoods of the
            // distinct drawn observations cannot sum to more than one.
            let mut total = 0.0;
            for (o, c) in &drawn {
                let l = model.hidden_likelihood(&v, action, h2, o);
                total += l;
                if l.is_nan() || l <= 0.0 {
                    findings.push(Finding::Impossible { what: format!("o={o:?} with h'={h2}"), count: *c, samples: m });
                }
            }
            if total > 1.0 + EXACT_TOLERANCE {
                findings
                    .push(Finding::NotDistribution { row: format!("hidden_likelihood(h'={h2}, drawn o)"), sum: total });
            }
            continue;
        }
        if let Some(sum) = row_problem(&dist) {
            findings.push(Finding::NotDistribution { row: format!("observation_distribution(h'={h2})"), sum });
            continue;
        }
        for (o, p) in &dist {
            let l = model.hidden_likelihood(&v, action, h2, o);
            if (l - p).abs() > EXACT_TOLERANCE || l.is_nan() {
                findings.push(Finding::Likelihood {
                    hidden_next: h2,
                    observation: format!("{o:?}"),
                    likelihood: l,
                    distribution: *p,
                });
            }
        }
        for (o, c) in &drawn {
            if !dist.iter().any(|(x, p)| x == *o && *p > 0.0) {
                findings.push(Finding::Impossible { what: format!("o={o:?} with h'={h2}"), count: *c, samples: m });
            }
        }
        let support = dist.iter().filter(|(_, p)| *p > 0.0).count();
        let bound = tv_bound(support, m, delta);
        let (o, expected, observed, distance) = compare(&dist, counts, m);
        if distance >= bound {
            findings.push(Finding::Observation {
                hidden_next: h2,
                observation: format!("{o:?}"),
                expected,
                observed,
                distance,
                bound,
                samples: m,
            });
        }
    }

    // The reward.
    if drawn > 0
        && let Some(expected) = model.expected_reward(&v, h, action)
    {
        let mean = sum / drawn as f64;
        let range = if hi > lo { hi - lo } else { 0.0 };
        let bound =
            range * ((2.0 / delta).ln() / (2.0 * drawn as f64)).sqrt() + EXACT_TOLERANCE * (1.0 + expected.abs());
        if (mean - expected).abs() > bound || mean.is_nan() {
            findings.push(Finding::Reward { expected, observed: mean, bound, samples: drawn });
        }
    }
    PairOutcome { findings, enumerated }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Generative, Pomdp, Step};
    use rand::Rng;

    /// A die with `faces` hidden values; action 0 reads a noisy face (right with probability `sampled`,
    /// otherwise uniform over the others), action 1 rerolls the die. The visible part counts steps.
    struct Die {
        faces: usize,
        sampled: f64,
        stated: f64,
        visible_bug: bool,
        reward_bug: f64,
    }

    impl Pomdp for Die {
        type State = (u32, usize);
        type Action = u8;
        type Observation = usize;
        fn actions(&self) -> &[u8] {
            &[0, 1]
        }
        fn discount(&self) -> f64 {
            0.9
        }
        fn is_terminal(&self, s: &(u32, usize)) -> bool {
            s.0 >= 3
        }
    }

    impl Generative for Die {
        fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> (u32, usize) {
            (0, rng.random_range(0..self.faces))
        }
        fn step<R: Rng + ?Sized>(&self, s: &(u32, usize), a: &u8, rng: &mut R) -> Step<(u32, usize), usize> {
            let h = if *a == 1 { rng.random_range(0..self.faces) } else { s.1 };
            let o = if rng.random_bool(self.sampled) {
                h
            } else {
                (h + 1 + rng.random_range(0..self.faces - 1)) % self.faces
            };
            let t = s.0 + if self.visible_bug && o == 0 { 2 } else { 1 };
            let next = (t, h);
            Step { next, observation: o, reward: -1.0 + self.reward_bug, terminal: self.is_terminal(&next) }
        }
    }

    impl MixedObservable for Die {
        type Visible = u32;
        fn hidden_count(&self) -> usize {
            self.faces
        }
        fn visible(&self, s: &(u32, usize)) -> u32 {
            s.0
        }
        fn hidden(&self, s: &(u32, usize)) -> usize {
            s.1
        }
        fn compose(&self, v: &u32, h: usize) -> (u32, usize) {
            (*v, h)
        }
        fn initial_visible(&self, _: Option<&usize>) -> u32 {
            0
        }
        fn initial_hidden(&self, _: &u32) -> Vec<f64> {
            vec![1.0 / self.faces as f64; self.faces]
        }
        fn next_visible(&self, v: &u32, _: &u8, _: &usize) -> u32 {
            v + 1
        }
        fn hidden_transition(&self, _: &u32, h: usize, a: &u8, out: &mut Vec<(usize, f64)>) {
            if *a == 1 {
                out.extend((0..self.faces).map(|j| (j, 1.0 / self.faces as f64)));
            } else {
                out.push((h, 1.0));
            }
        }
        fn hidden_is_static(&self) -> bool {
            false
        }
        fn hidden_likelihood(&self, _: &u32, _: &u8, h: usize, o: &usize) -> f64 {
            if *o == h { self.stated } else { (1.0 - self.stated) / (self.faces - 1) as f64 }
        }
        fn observation_distribution(&self, v: &u32, a: &u8, h: usize, out: &mut Vec<(usize, f64)>) -> bool {
            out.extend((0..self.faces).map(|o| (o, self.hidden_likelihood(v, a, h, &o))));
            true
        }
        fn expected_reward(&self, _: &u32, _: usize, _: &u8) -> Option<f64> {
            Some(-1.0)
        }
        fn hash_visible<H: Hasher>(&self, v: &u32, state: &mut H) -> bool {
            v.hash(state);
            true
        }
    }

    fn die(sampled: f64, stated: f64) -> Die {
        Die { faces: 3, sampled, stated, visible_bug: false, reward_bug: 0.0 }
    }

    fn states() -> Vec<(u32, usize)> {
        vec![(0, 0), (0, 1), (1, 2), (3, 0)]
    }

    #[test]
    fn a_consistent_model_passes() {
        let r = check_mixed(&die(0.7, 0.7), &states(), &CheckParams::default()).unwrap();
        assert!(r.is_consistent(), "{r}");
        assert_eq!(r.pairs, 6); // the terminal state (3, 0) is skipped
        assert_eq!(r.tests, 6 * 5);
        assert!(r.observations_enumerated);
    }

    #[test]
    fn a_different_noise_level_is_caught_and_named() {
        let r = check_mixed(&die(0.7, 0.6), &states(), &CheckParams::default()).unwrap();
        assert!(!r.is_consistent());
        let Finding::Observation { expected, observed, distance, bound, .. } = &r.findings[0].kind else {
            panic!("{r}");
        };
        assert!((expected - 0.6).abs() < 1e-12 || (expected - 0.2).abs() < 1e-12, "{r}");
        assert!((observed - expected).abs() > 0.04 && distance > bound, "{r}");
        assert_eq!(r.findings[0].state_index, 0);
        assert!(r.to_string().contains("TV"), "{r}");
    }

    #[test]
    fn a_wrong_visible_successor_is_caught() {
        let model = Die { visible_bug: true, ..die(0.7, 0.7) };
        let r = check_mixed(&model, &states(), &CheckParams::default()).unwrap();
        assert!(
            r.findings.iter().any(|d| matches!(&d.kind, Finding::Visible { observation, .. } if observation == "0")),
            "{r}"
        );
    }

    #[test]
    fn a_wrong_expected_reward_is_caught() {
        let model = Die { reward_bug: 0.5, ..die(0.7, 0.7) };
        let r = check_mixed(&model, &states(), &CheckParams::default()).unwrap();
        assert!(r.findings.iter().any(|d| matches!(d.kind, Finding::Reward { .. })), "{r}");
    }

    #[test]
    fn a_likelihood_that_disagrees_with_the_row_is_caught() {
        struct Off(Die);
        impl Pomdp for Off {
            type State = (u32, usize);
            type Action = u8;
            type Observation = usize;
            fn actions(&self) -> &[u8] {
                self.0.actions()
            }
            fn discount(&self) -> f64 {
                0.9
            }
        }
        impl Generative for Off {
            fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> (u32, usize) {
                self.0.initial_state(rng)
            }
            fn step<R: Rng + ?Sized>(&self, s: &(u32, usize), a: &u8, rng: &mut R) -> Step<(u32, usize), usize> {
                let mut st = self.0.step(s, a, rng);
                st.terminal = false;
                st
            }
        }
        impl MixedObservable for Off {
            type Visible = u32;
            fn hidden_count(&self) -> usize {
                3
            }
            fn visible(&self, s: &(u32, usize)) -> u32 {
                s.0
            }
            fn hidden(&self, s: &(u32, usize)) -> usize {
                s.1
            }
            fn compose(&self, v: &u32, h: usize) -> (u32, usize) {
                (*v, h)
            }
            fn initial_visible(&self, _: Option<&usize>) -> u32 {
                0
            }
            fn initial_hidden(&self, _: &u32) -> Vec<f64> {
                vec![1.0 / 3.0; 3]
            }
            fn next_visible(&self, v: &u32, _: &u8, _: &usize) -> u32 {
                v + 1
            }
            fn hidden_transition(&self, v: &u32, h: usize, a: &u8, out: &mut Vec<(usize, f64)>) {
                self.0.hidden_transition(v, h, a, out)
            }
            fn hidden_likelihood(&self, v: &u32, a: &u8, h: usize, o: &usize) -> f64 {
                0.5 * self.0.hidden_likelihood(v, a, h, o)
            }
            fn observation_distribution(&self, v: &u32, a: &u8, h: usize, out: &mut Vec<(usize, f64)>) -> bool {
                self.0.observation_distribution(v, a, h, out)
            }
        }
        let r = check_mixed(&Off(die(0.7, 0.7)), &states()[..1], &CheckParams::default()).unwrap();
        assert!(r.findings.iter().any(|d| matches!(d.kind, Finding::Likelihood { .. })), "{r}");
    }

    #[test]
    fn invalid_requests_are_typed_errors() {
        let m = die(0.7, 0.7);
        let zero = CheckParams { samples: 0, ..CheckParams::default() };
        assert!(matches!(check_mixed(&m, &states(), &zero), Err(Error::InvalidSetting { name: "samples", .. })));
        for c in [0.0, 1.0, f64::NAN] {
            let p = CheckParams { confidence: c, ..CheckParams::default() };
            assert!(matches!(check_mixed(&m, &states(), &p), Err(Error::InvalidSetting { name: "confidence", .. })));
        }
        assert!(matches!(
            check_mixed(&m, &[(3, 0)], &CheckParams::default()),
            Err(Error::InvalidSetting { name: "states", .. })
        ));
        assert!(matches!(reachable_states(&m, 0, 3, 10, 0), Err(Error::InvalidSetting { name: "rollouts", .. })));
    }

    #[test]
    fn reachable_states_are_distinct_and_capped() {
        let m = die(0.7, 0.7);
        let s = reachable_states(&m, 50, 5, 100, 1).unwrap();
        // Step counts 0..=3 and three faces: at most 12 states, all met in 50 walks.
        assert_eq!(s.len(), 12, "{s:?}");
        for (i, x) in s.iter().enumerate() {
            assert!(s[i + 1..].iter().all(|y| y != x));
        }
        assert_eq!(reachable_states(&m, 50, 5, 4, 1).unwrap().len(), 4);
        assert_eq!(s, reachable_states(&m, 50, 5, 100, 1).unwrap());
    }

    #[test]
    fn the_report_is_the_same_on_one_thread() {
        let m = die(0.7, 0.65);
        let p = CheckParams { samples: 500, ..CheckParams::default() };
        let many = check_mixed(&m, &states(), &p).unwrap();
        let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        let one = pool.install(|| check_mixed(&m, &states(), &p).unwrap());
        assert_eq!(many, one);
    }
}
