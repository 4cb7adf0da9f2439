//! Discriminative classifiers for active recognition: the part of Sec. 3.2 of Wang et al.
//! ("Active Planning, Sensing and Recognition Using a Resource-Constrained Discriminant
//! POMDP") that replaces naive Bayes by linear SVMs and logistic regression, plus what the
//! POMDP-DC needs from them.
//!
//! **What it is for.**
//! - Training LIBLINEAR-class linear classifiers on dense, row-major `f64` data
//!   ([`LinearModel::fit`]): L2-loss and L1-loss SVMs by dual coordinate descent with
//!   shrinking, logistic regression by dual coordinate descent, Crammer-Singer multi-class SVM,
//!   with a bias feature, per-class weights, a tolerance and an iteration cap that is reported
//!   when hit. Each [`Solver`] is one LIBLINEAR `-s` solver with its defaults (`C = 1`,
//!   `eps = 0.1`, no bias), so results can be compared with LIBLINEAR like for like.
//!   One-vs-rest problems train in parallel; results are bit-identical for a given seed
//!   whatever the thread count or the row order.
//! - The [`Scorer`] trait (per-class scores `s_c(o)`), implemented by [`LinearModel`];
//!   probabilities for logistic regression.
//! - The paper's uses of scores: a [`ScorerBank`] keyed by (view, sensor) pairs or by sets of
//!   them ([`ObsKey`]); fused scores, eq. (8) ([`ScorerBank::fused_scores`]); joint-space
//!   classifiers, eq. (9) ([`ScorerBank::joint_scores`], trained on [`Dataset::hconcat`]);
//!   the margin reward, eq. (10) ([`margin_reward`]); the discriminative observation model
//!   `O ∝ exp(s)` ([`DiscObs`]); and naive Bayes over quantized observations, eq. (7), the
//!   generative baseline ([`NaiveBayes`]).
//! - Everything trained serialises with serde, and deserialisation runs the constructors'
//!   checks, so a value read from a file keeps every invariant its type documents.
//! - Hostile input is a typed [`Error`], never a panic or a silently wrong model: non-finite
//!   features, features so large that their squared norm overflows ([`Error::FeatureOverflow`],
//!   naming row and column), a solver that diverged ([`Error::NonFiniteWeight`]), training
//!   data of one class ([`Error::OneClass`]).
//!
//! **What it is not for.** Sparse or very high-dimensional data (the kernels are dense dot
//! products, so the work grows with the full dimension however many features are zero), kernel SVMs,
//! L1-regularised models, regression, or model selection (no cross-validation or C search).
//! It knows nothing of POMDPs: it sits after feature extraction and before the POMDP model.
//!
//! # Quick start
//!
//! ```
//! use discriminative::{
//!     margin_reward, Dataset, LinearModel, ObsKey, Scorer, ScorerBank, Solver, TrainParams,
//!     ViewSensor,
//! };
//! use rand::SeedableRng;
//!
//! // Two views of three classes; row i is the same object in both views.
//! let labels = vec![0, 0, 1, 1, 2, 2];
//! let view0 = Dataset::new(vec![0.0, 0.1, 1.0, 0.9, 2.0, 2.1], 1, labels.clone(), 3)?;
//! let view1 = Dataset::new(vec![2.0, 1.9, 0.0, 0.1, 1.0, 1.1], 1, labels, 3)?;
//!
//! let params = TrainParams::new(Solver::L2LossSvmDual).with_c(10.0).with_bias(1.0);
//! let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(42);
//! let mut bank = ScorerBank::new(3)?;
//! for (view, data) in [(0, &view0), (1, &view1)] {
//!     let model = LinearModel::fit(data, &params, &mut rng)?;
//!     bank.insert(ObsKey::single(ViewSensor::new(view, 0)), model)?;
//! }
//!
//! // Fuse the scores of two observations of one object (eq. 8) and reward the margin (eq. 10).
//! let obs = [(ViewSensor::new(0, 0), &[1.0][..]), (ViewSensor::new(1, 0), &[0.0][..])];
//! let mut s = [0.0; 3];
//! bank.fused_scores(&obs, &mut s)?;
//! assert_eq!(discriminative::argmax(&s), 1);
//! let r = margin_reward(&s, 1, 0.8)?;
//! assert!(r > 0.0 && r <= 0.8);
//! # Ok::<(), discriminative::Error>(())
//! ```
//!
//! `examples/multiview_fusion.rs` runs the whole chain on synthetic three-view data: per-view
//! SVMs, eq. (8) fusion, a joint-space SVM (eq. 9), naive Bayes on quantized observations
//! (eq. 7), mean margin rewards and a DiscObs table
//! (`cargo run --release -p discriminative --example multiview_fusion`).
//!
//! # Solvers and LIBLINEAR
//!
//! | [`Solver`] | LIBLINEAR | problem | stopping rule (`eps`, default 0.1; 0.01 for `-s 2`) | cap |
//! |---|---|---|---|---|
//! | `L2LossSvmDual` | `-s 1` | L2-reg. squared hinge, dual | projected-gradient range and magnitude `<= eps` | 300, then primal Newton |
//! | `L2LossSvmPrimal` | `-s 2` | L2-reg. squared hinge, primal Newton from 0 | `abs(grad) <= eps * max(min(n+, n-), 1) / n * abs(grad at 0)` | 1000 Newton steps |
//! | `L1LossSvmDual` | `-s 3` | L2-reg. hinge, dual | same | 300 |
//! | `LogisticDual` | `-s 7` | L2-reg. logistic, dual | largest `abs(g'_i) < eps` | 300, then primal Newton |
//! | `CrammerSinger` | `-s 4` | multi-class SVM, dual | block gradient range `< eps` | 100000 |
//!
//! When `-s 1` or `-s 7` reach the cap, LIBLINEAR switches to its primal Newton solver
//! (`-s 2` / `-s 0`) from the dual's iterate; so do we ([`TrainParams::primal_fallback`], on by
//! default), and the report says so ([`SolveReport::hit_max_iter`],
//! [`SolveReport::newton_iterations`]). Differences from LIBLINEAR 2.50: the coordinate
//! permutations come from a seeded [`rand::Rng`] instead of the C library's `rand()`, so the
//! iterates (not the optimum) differ; the data are dense; the cap is reported in the returned
//! model rather than printed.
#![deny(missing_docs)]
#![forbid(unsafe_code)]

mod bank;
mod data;
mod discobs;
mod error;
mod linalg;
mod model;
mod naive_bayes;
mod newton;
mod params;
mod reward;
mod scorer;
mod solvers;

pub use bank::{ObsKey, ScorerBank, ViewSensor};
pub use data::Dataset;
pub use discobs::DiscObs;
pub use error::{Error, Result};
pub use model::{LinearModel, TrainReport};
pub use naive_bayes::{NaiveBayes, NbSample, NbTable};
pub use params::{Solver, TrainParams};
pub use reward::margin_reward;
pub use scorer::{Scorer, argmax, check_score_args};
pub use solvers::SolveReport;
