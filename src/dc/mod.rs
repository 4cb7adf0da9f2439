//! The POMDP with discriminative classifier (POMDP-DC, Sec. 3.2 of the paper) and its
//! meta-observation form (POMDP-DC-MO), over the [`pomdp_core`] traits.
//!
//! # The model
//! - **Channels** ([`Channel`]): what one reading acquires, a block of features of one sensor at one
//!   view (a whole view's reduced feature vector for Tables 6 and 7, one PCA coordinate for Fig. 8).
//! - **State** `(x, v)`: the hidden class `x` and the visible part [`DcVisible`] (the channels read
//!   so far with their symbols, the observe actions taken in order, and once classified the label).
//!   Only the class is hidden (Sec. 3.2, last paragraph), so beliefs are exact over the class.
//! - **Actions**: one [`DcAct::Observe`] per *group* of channels. A group of one channel is an
//!   ordinary observe action; a group of several is a *meta-observation* (POMDP-DC-MO) that acquires
//!   them at once, whose observation is the tuple of their symbols and whose cost is the sum of their
//!   costs (one observation each, aggregated by [`observation_costs`]). A single [`DcAct::Classify`]
//!   stops and recognises by the fused scores of the external classifiers (eq. (8) or (9)).
//! - **Observations**: the index of the tuple of symbols for observe actions ([`DcObs::Tuple`]), the
//!   dummy o_d ([`DcObs::Nothing`]) for classify. What a meta-observation's symbol is, is a choice
//!   ([`MetaSymbols`], [`DcModel::with_meta_symbols`]):
//!
//!   ```text
//!   Tuple            o = (o_k : k ∈ G)                       the channels' own symbols
//!   JointClassifier  o = q(s_{·,G}(x_G)) = argmax · B + bin   the symbol of G's joint classifier
//!   ```
//!
//!   With `JointClassifier` the symbol is that of the group's joint classifier (trained on the
//!   concatenated features `x_G` of its channels) made as a channel's decision symbol is: its
//!   decision and its margin in `B` equal-frequency bins ([`SystemParams::joint_symbol_bins`]). The
//!   tuple of per-channel decisions cannot carry what only the channels' features together say (two
//!   feature sets of one digit that disagree in the same way for every digit); this symbol does.
//!   Its table `P(o | c)` is the channels' smoothed histogram formula on the cross-fitted joint
//!   symbols of the training instances (or DiscObs on its representatives), its representatives and
//!   expected scores `E[s_G(X) | o, x]` are a channel's, on the concatenated vectors; the world reads
//!   the same symbol from a test instance's real features. It needs [`Fusion::PerAction`]: the
//!   action's score is its joint classifier's (eq. (9)), which the symbol quantizes.
//! - **Observation model** ([`ObservationKind`]): generative, smoothed histograms of the symbols per
//!   class and channel, or for a meta-observation of tuples a joint histogram shrunk towards the
//!   product of the channels' histograms (of joint-classifier symbols, their smoothed histogram); or
//!   discriminative, "DiscObs", `O(s', a, o) ∝ exp(s_{x', a}(r_o))`
//!   ([`discriminative::DiscObs`]), with `r_o` the representative feature vector of symbol `o`.
//! - **Reward** ([`DcReward`]): the margin reward of eq. (10),
//!   `R = min_{c ≠ x} min(δ, s_x - s_c)`, with `s` the fused scores; or, for the conventional POMDP
//!   baseline, r_c for a correct decision.
//! - **Budgets**: the number of observations, through [`resource_constraints::Budgeted`]
//!   ([`budgeted`]).
//!
//! # Symbols and scores
//! A channel's feature vector becomes a symbol through a [`Symbolizer`]: a scalar quantizer for a
//! one-feature channel, or, for a vector channel, the decision of the channel's own classifier and a
//! quantized margin (`symbol = predicted class · B + margin bin`), which keeps the observation space
//! small whatever the dimension. Every symbol `o` of channel `k` has a representative `r_k(o)`, the
//! mean of the training vectors with that symbol. The planning model scores a set of readings by
//! applying the real classifiers to the representatives (for linear classifiers this is the mean
//! score of the training vectors with those symbols); the world of held-out instances
//! ([`DcWorld`]) scores the real feature vectors. The fusion rule ([`Fusion`]):
//!
//! ```text
//! Sum        s_c = Σ_{k read} s_{c,k}(o_k)                                  eq. (8)
//! PerAction  s_c = Σ_{a taken} s_{c,G_a}({o_k : k ∈ G_a})                   eq. (9) per meta-observation, (8) across
//! Pairs      s_c = Σ_{k < l read} s_{c,{k,l}}(o_k, o_l)   (s_{c,k}(o_k) when one channel is read)
//! ```
//!
//! `Pairs` is the paper's multi-view SVM: classifiers trained in the concatenated feature space of
//! each pair of views.
//!
//! The recognised label of the planning model is the argmax of those representative scores; its
//! margin reward (eq. (10)) uses instead the *expected* real scores given the symbols and the true
//! class, `E[s(X) | o, x]` ([`DcSystem::expected_scores`]). With representatives alone a misread
//! symbol (a vector of class `x` on the wrong side of the boundary) would be scored like the typical
//! vector of the class it was mistaken for, with a large negative margin, while the real vectors that
//! produce it lie near the boundary; the model then finds every reading unprofitable. The
//! channels' expectations, and the symbols the histograms count, are **cross-fitted** (each of five
//! folds of the training data is scored by a classifier trained on the other four), so the planning
//! model is not as optimistic as the classifiers' own training sets. A joint classifier's expectation
//! is its score of the concatenated class-conditional mean vectors `E[X_k | o_k, x]` (exact for a
//! linear classifier when the channels are independent given the class; joint counts would leave
//! most cells of a joint alphabet empty).
//!
//! # Solving
//! [`solve()`] runs MCVI with exact beliefs over the class and the search heuristic
//! [`DcSearchBound`] (the valid bound δ leaves the belief-tree search unguided), from MCVI's blind
//! policy graph. With the margin reward (eq. (10)) and a small budget of trials that graph can stay
//! worse than a static choice of views (or read nothing at all), so [`solve_from_base`] solves
//! instead [`DcPlanning`]: the model plus the hand-over to a base policy [`DcBase`] (a static order
//! of preference, or a greedy rule on the exact class posterior: one-step lookahead on the classify
//! reward, or information gain; [`mcvi_solver::base`]). Its graph is at least as good as the base
//! in the planning model, and every backup is a rollout improvement of it; [`DcController`] runs it.
//! [`DcModel::with_min_readings`] makes the policy choose *which* channels to read but not *how
//! many* (the experiments' "three actively selected views").
//!
//! # Example
//! Three views of four synthetic vehicle classes, single-view SVMs fused by eq. (8), at most two
//! views read; the policy is solved with MCVI and run on held-out instances:
//!
//! ```
//! use activerec::dc::{self, DcReward, Fusion, ObservationKind};
//! use activerec::experiments::{DcData, singles, svm};
//! use activerec::common::Stream;
//! use activerec::experiments::RunParams;
//! use datasets::synthetic::{self, VehicleParams};
//! use rand::SeedableRng;
//!
//! let cfg = VehicleParams { n_classes: 4, n_views: 3, dim: 12, samples_per_cell: 16, ..VehicleParams::mstar_like() };
//! let raw = synthetic::vehicles(&cfg.check()?, &mut rand::rngs::StdRng::seed_from_u64(1))?;
//! let opts = RunParams { test_instances: 100, tuning_instances: 40, ..RunParams::quick() }.check()?;
//! let data = DcData::prepare(&raw, "tiny", 4, 0.5, true, &opts, Stream::DcPrepare(0))?;
//! let sys = data.system(svm(), Fusion::Sum, Vec::new(), &opts, Stream::DcSystem(1))?;
//! let scenario = data.scenario(&sys, singles(3), ObservationKind::HISTOGRAM, DcReward::PAPER, 2, 0)?;
//! let (solution, _secs) = dc::solve(&scenario.model, &opts.solve())?;
//! let outcomes = dc::evaluate(&scenario, &solution.controller(), 1)?;
//! assert!(outcomes.iter().all(|o| o.channels <= 2 && !o.depleted));
//! # Ok::<(), activerec::Error>(())
//! ```
//!
//! # Repeated readings
//! A real instance returns the same vector when a channel is read twice, so a second reading carries
//! no information. The model offers no observe action any of whose channels was read
//! ([`pomdp_core::Pomdp::is_available`]); the world returns the stored symbols if asked anyway and does not count
//! the channel twice in the scores.

mod base;
mod channels;
mod model;
mod scenario;
mod solve;
mod system;
mod world;

pub use base::*;
pub use channels::*;
pub use model::*;
pub use scenario::*;
pub use solve::*;
pub use system::*;
pub use world::*;

#[cfg(test)]
mod tests {
    use super::*;
    use discriminative::Scorer;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn tuple_index_round_trips(levels in proptest::collection::vec(1usize..9, 1..4), seed in 0usize..10_000) {
            let total: usize = levels.iter().product();
            let t = seed % total;
            let syms = tuple_symbols(&levels, t);
            prop_assert!(syms.iter().zip(&levels).all(|(&o, &l)| (o as usize) < l));
            prop_assert_eq!(tuple_index(&levels, &syms), t);
        }

        #[test]
        fn margin_reward_is_at_most_delta(s in proptest::collection::vec(-5.0f64..5.0, 2..6), x in 0usize..6, delta in 0.1f64..3.0) {
            let x = x % s.len();
            let r = DcReward::Margin { delta }.of(&s, x);
            prop_assert!(r <= delta + 1e-12);
            prop_assert_eq!(r > 0.0, s.iter().enumerate().all(|(c, &v)| c == x || s[x] > v));
        }
    }

    #[test]
    fn top_margin_is_the_lead_of_the_winner() {
        assert_eq!(top_margin(&[0.5, 2.0, 1.5]), 0.5);
        assert_eq!(top_margin(&[1.0]), 0.0);
    }

    #[test]
    fn naive_bayes_scores_are_log_likelihood_sums() {
        let rows = vec![vec![0.0, 0.0], vec![0.1, 0.2], vec![1.0, 1.0], vec![0.9, 0.8]];
        let nb = NbScorer::fit(&rows, &[0, 0, 1, 1], 2, 1, 1.0).unwrap();
        let s = nb.score_vec(&[0.0, 0.1]).unwrap();
        // Two features, each 2 bins: class 0 has both its samples in bin 0: (2 + 1) / (2 + 2).
        assert!((s[0] - 2.0 * (0.75f64).ln()).abs() < 1e-12);
        assert!((s[1] - 2.0 * (0.25f64).ln()).abs() < 1e-12);
        assert!(nb.score_vec(&[0.0]).is_err());
        assert!(NbScorer::fit(&rows, &[0, 0, 1, 2], 2, 1, 1.0).is_err());
    }

    #[test]
    fn observation_costs_aggregate_meta_observations() {
        assert_eq!(observation_costs(&[vec![0], vec![1, 2]]), vec![vec![1.0], vec![2.0], vec![0.0]]);
    }

    #[test]
    fn rewards_check_their_parameter() {
        assert!(DcReward::Margin { delta: 0.0 }.check().is_err());
        assert!(DcReward::Correct { reward: f64::NAN }.check().is_err());
        assert_eq!(DcReward::PAPER.max(), 0.8);
        assert_eq!(DcReward::Correct { reward: 10.0 }.of(&[0.0, 1.0], 1), 10.0);
    }
}
