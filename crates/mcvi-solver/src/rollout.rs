//! Online rollout improvement of a base policy (Bertsekas, Tsitsiklis & Wu 1997, "Rollout algorithms
//! for combinatorial optimization"; Bertsekas & Castañón 1999, "Rollout algorithms for stochastic
//! scheduling problems"): at every step, value each action by taking it and then running the base
//! policy to the end of the episode, and take the best.
//!
//! **What it is for:** a second planner beside MCVI for a [`MixedObservable`] model with a small hidden
//! part and a belief-aware [`BasePolicy`] (any greedy rule over the posterior). It needs no offline
//! solve, its cost per step is known in advance, and, with exact action values, it is never worse
//! than its base (the base's own action is among those it compares). That makes it a probe of how
//! much a one-step deviation from a greedy rule can gain on a model: where it finds nothing, the base
//! is locally optimal at the beliefs it visits. **What it is not for:** large hidden parts (it runs
//! `samples` rollouts per hidden value with positive belief, per action, per step) or time-critical
//! loops (a step of the paper's models costs about 40 actions x 10 classes x `samples` base runs).
//!
//! # The rule
//! At visible part v and hidden belief b, for every action a offered at v (under every hidden value
//! with b(h) > 0), and for every hidden value h and sample k, one episode is drawn: the state
//! (v, h), action a, then the base from the updated belief until the episode ends (at most the
//! [`WithBase`]'s rollout horizon, then the base's stop action). The base's own action is valued on
//! the same draws: sample (h, k) uses the same random stream for every action (common random
//! numbers), so the paired differences d(a, h, k) = G(a, h, k) - G(base, h, k) carry little noise.
//! The gain of a is the belief-weighted mean D(a) = Σ_h b(h) mean_k d(a, h, k), with standard error
//! s(a) = sqrt(Σ_h b(h)² var_k d(a, h, k) / K). The rule takes the action of largest D(a) among those
//! with D(a) > z s(a), and the base's action when there is none: with dozens of actions, the largest
//! of many noisy estimates is biased upwards, and a gate of z standard errors (about 3 for 40
//! comparisons, a Bonferroni level) keeps the rule from leaving the base on noise.
//!
//! Every random draw comes from the episode's generator through seeds derived per (h, k), so a run is
//! the same for any number of threads.
//!
//! ```
//! use std::sync::Arc;
//! use mcvi_solver::family::{GreedyInformation, Recognition, RecognitionSpec};
//! use mcvi_solver::rollout::{Rollout, RolloutParams};
//! use mcvi_solver::WithBase;
//! use pomdp_core::sim::{self, EvalParams};
//!
//! let model = Recognition::new(RecognitionSpec::smallest(3)).unwrap();
//! let planning = Arc::new(WithBase::new(model.clone(), GreedyInformation, 64));
//! let policy = Rollout::new(planning, RolloutParams { samples: 4, z: 3.0 }).unwrap();
//! let eval = EvalParams { episodes: 200, max_steps: 100, seed: 1 }.check().unwrap();
//! let value = sim::evaluate(&model, &policy, &eval).unwrap();
//! assert!(value.mean > 0.0);
//! let (decisions, departures) = policy.departures();
//! assert!(decisions > 0 && departures <= decisions);
//! ```

use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use pomdp_core::rng::{derive_seed, stream};
use pomdp_core::{MixedObservable, Policy};
use rand::Rng;
use rayon::prelude::*;

use crate::base::{BasePolicy, Known, WithBase, next_belief};
use crate::{Error, Result};

/// The settings of a [`Rollout`] policy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RolloutParams {
    /// Base runs per hidden value and action at each step (at least 2, so that the noise of a gain
    /// can be estimated).
    pub samples: usize,
    /// How many standard errors a gain must exceed before the rule leaves the base's action
    /// (finite, at least 0).
    pub z: f64,
}

impl RolloutParams {
    /// Validate the settings.
    ///
    /// # Errors
    /// [`Error::InvalidSetting`] for fewer than 2 samples or a `z` that is negative or not finite.
    pub fn check(self) -> Result<Self> {
        if self.samples < 2 {
            return Err(Error::InvalidSetting {
                name: "samples",
                value: self.samples.to_string(),
                reason: "a rollout needs at least 2 samples per hidden value to estimate a gain's noise",
            });
        }
        if !(self.z.is_finite() && self.z >= 0.0) {
            return Err(Error::InvalidSetting {
                name: "z",
                value: self.z.to_string(),
                reason: "the gate must be finite and at least 0 standard errors",
            });
        }
        Ok(self)
    }
}

/// The rollout improvement of the base policy of a [`WithBase`] model (see the module
/// documentation). Clones share the planning model and the counts of [`Rollout::departures`].
pub struct Rollout<M: MixedObservable, P> {
    planning: Arc<WithBase<M, P>>,
    params: RolloutParams,
    known: Known<M>,
    counts: Arc<(AtomicUsize, AtomicUsize)>,
}

impl<M: MixedObservable, P> Clone for Rollout<M, P> {
    fn clone(&self) -> Self {
        Rollout {
            planning: Arc::clone(&self.planning),
            params: self.params,
            known: self.known.clone(),
            counts: Arc::clone(&self.counts),
        }
    }
}

impl<M: MixedObservable, P> std::fmt::Debug for Rollout<M, P> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Rollout").field("params", &self.params).field("departures", &self.departures()).finish()
    }
}

impl<M: MixedObservable, P> Rollout<M, P> {
    /// The rollout improvement of `planning`'s base, run through `planning`'s inner model (which must
    /// be the model the policy acts in).
    ///
    /// # Errors
    /// As [`RolloutParams::check`].
    pub fn new(planning: Arc<WithBase<M, P>>, params: RolloutParams) -> Result<Self> {
        Ok(Rollout {
            planning,
            params: params.check()?,
            known: Known::default(),
            counts: Arc::new((AtomicUsize::new(0), AtomicUsize::new(0))),
        })
    }

    /// `(decisions, departures)`: the steps this policy and its clones have decided so far, and at how
    /// many of them the rule took an action other than the base's.
    pub fn departures(&self) -> (usize, usize) {
        (self.counts.0.load(Ordering::Relaxed), self.counts.1.load(Ordering::Relaxed))
    }
}

impl<M, P> Rollout<M, P>
where
    M: MixedObservable + Send + Sync,
    M::Visible: Sync,
    M::Action: Sync,
    P: BasePolicy<M> + Send,
{
    /// The return of action `a` at (v, b) for every (hidden value, sample), sample i drawing from
    /// `seeds[i]` (0 where the hidden value has no belief).
    fn returns(&self, v: &M::Visible, b: &[f64], a: &M::Action, seeds: &[u64]) -> Vec<f64> {
        let m = self.planning.inner();
        let gamma = m.discount();
        let k = self.params.samples;
        (0..b.len() * k)
            .into_par_iter()
            .map(|i| {
                let h = i / k;
                if b[h] <= 0.0 {
                    return 0.0;
                }
                let mut rng = stream(seeds[i], 0);
                let step = m.step(&m.compose(v, h), a, &mut rng);
                let mut total = step.reward;
                if !step.terminal {
                    let next = next_belief(m, v, b, a, &step.observation);
                    total += gamma * self.planning.base_return(&step.next, &next, &mut rng);
                }
                total
            })
            .collect()
    }

    /// The paired gain of returns `r` over the base's `base` and its standard error.
    fn gain(&self, b: &[f64], r: &[f64], base: &[f64]) -> (f64, f64) {
        let k = self.params.samples;
        let kf = k as f64;
        let (mut mean, mut var) = (0.0, 0.0);
        for (h, &p) in b.iter().enumerate() {
            if p <= 0.0 {
                continue;
            }
            let d = |j: usize| r[h * k + j] - base[h * k + j];
            let m = (0..k).map(d).sum::<f64>() / kf;
            let s2 = (0..k).map(|j| (d(j) - m).powi(2)).sum::<f64>() / (kf - 1.0);
            mean += p * m;
            var += p * p * s2 / kf;
        }
        (mean, var.sqrt())
    }
}

impl<M, P> Policy<M> for Rollout<M, P>
where
    M: MixedObservable + Send + Sync,
    M::Visible: Sync,
    M::Action: Sync + PartialEq,
    P: BasePolicy<M> + Send,
{
    fn reset<R: Rng + ?Sized>(
        &mut self,
        model: &M,
        initial_observation: Option<&M::Observation>,
        _rng: &mut R,
    ) -> pomdp_core::Result<()> {
        self.known.reset(model, initial_observation);
        Ok(())
    }

    fn act<R: Rng + ?Sized>(&mut self, model: &M, rng: &mut R) -> M::Action {
        let (v, b) = self.known.now();
        let base = self.planning.base().act(model, v, b, rng);
        let root = rng.next_u64();
        let seeds: Vec<u64> = (0..b.len() * self.params.samples).map(|i| derive_seed(root, i as u64)).collect();
        let base_returns = self.returns(v, b, &base, &seeds);
        let offered =
            |a: &M::Action| (0..b.len()).filter(|&h| b[h] > 0.0).all(|h| model.is_available(&model.compose(v, h), a));
        let mut best: Option<(f64, &M::Action)> = None;
        for a in model.actions() {
            if *a == base || !offered(a) {
                continue;
            }
            let (gain, se) = self.gain(b, &self.returns(v, b, a, &seeds), &base_returns);
            if gain > self.params.z * se && best.is_none_or(|(g, _)| gain > g) {
                best = Some((gain, a));
            }
        }
        self.counts.0.fetch_add(1, Ordering::Relaxed);
        match best {
            Some((_, a)) => {
                self.counts.1.fetch_add(1, Ordering::Relaxed);
                a.clone()
            }
            None => base,
        }
    }

    fn observe<R: Rng + ?Sized>(
        &mut self,
        model: &M,
        action: &M::Action,
        observation: &M::Observation,
        _rng: &mut R,
    ) -> pomdp_core::Result<()> {
        self.known.update(model, action, observation);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::family::{GreedyInformation, RecAction, RecVisible, Recognition, RecognitionSpec};
    use pomdp_core::sim::{self, EvalParams};

    /// A poor base: the greedy information rule, except that it names the *least* likely class.
    #[derive(Debug, Clone, Copy)]
    struct WrongLabel;

    impl BasePolicy<Recognition> for WrongLabel {
        fn act<R: Rng + ?Sized>(&self, m: &Recognition, v: &RecVisible, b: &[f64], _rng: &mut R) -> RecAction {
            match GreedyInformation::choose(m, v, b) {
                RecAction::Classify(_) => {
                    RecAction::Classify((0..b.len()).min_by(|&i, &j| b[i].total_cmp(&b[j])).unwrap_or(0) as u8)
                }
                a => a,
            }
        }
    }

    fn value<P: Policy<Recognition> + Clone + Send + Sync>(m: &Recognition, p: &P, episodes: usize) -> sim::Evaluation {
        sim::evaluate(m, p, &EvalParams { episodes, max_steps: 100, seed: 7 }.check().unwrap()).unwrap()
    }

    #[test]
    fn bad_settings_are_refused() {
        let m = Recognition::new(RecognitionSpec::smallest(1)).unwrap();
        let planning = Arc::new(WithBase::new(m, GreedyInformation, 8));
        let e = Rollout::new(planning, RolloutParams { samples: 1, z: 2.0 }).unwrap_err().to_string();
        assert!(e.contains("samples = 1"), "{e}");
        assert!(RolloutParams { samples: 1, z: 2.0 }.check().is_err());
        assert!(RolloutParams { samples: 4, z: f64::NAN }.check().is_err());
        assert!(RolloutParams { samples: 4, z: -1.0 }.check().is_err());
        assert!(RolloutParams { samples: 2, z: 0.0 }.check().is_ok());
    }

    #[test]
    fn rollout_repairs_a_base_that_names_the_wrong_class() {
        let m = Recognition::new(RecognitionSpec::smallest(5)).unwrap();
        let planning = Arc::new(WithBase::new(m.clone(), WrongLabel, 32));
        let base = value(&m, &crate::BaseController::base_alone(&planning).unwrap(), 400);
        let rollout = Rollout::new(planning, RolloutParams { samples: 4, z: 2.0 }).unwrap();
        let improved = value(&m, &rollout, 400);
        assert!(improved.mean > base.mean + base.ci95 + improved.ci95, "{improved:?} against {base:?}");
        let (decisions, departures) = rollout.departures();
        assert!(departures > 0 && departures <= decisions);
    }

    #[test]
    fn rollout_over_the_greedy_rule_is_not_below_it() {
        let m = Recognition::new(RecognitionSpec::smallest(4)).unwrap();
        let planning = Arc::new(WithBase::new(m.clone(), GreedyInformation, 32));
        let base = value(&m, &crate::BaseController::base_alone(&planning).unwrap(), 400);
        let improved = value(&m, &Rollout::new(planning, RolloutParams { samples: 4, z: 3.0 }).unwrap(), 400);
        assert!(improved.mean >= base.mean - base.ci95 - improved.ci95, "{improved:?} against {base:?}");
    }

    #[test]
    fn a_run_is_the_same_for_any_number_of_threads() {
        let m = Recognition::new(RecognitionSpec::smallest(2)).unwrap();
        let planning = Arc::new(WithBase::new(m.clone(), GreedyInformation, 32));
        let params = RolloutParams { samples: 3, z: 1.0 };
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| value(&m, &Rollout::new(Arc::clone(&planning), params).unwrap(), 60).mean)
        };
        assert_eq!(run(1).to_bits(), run(3).to_bits());
    }
}
