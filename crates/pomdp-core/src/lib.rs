//! # pomdp-core
//!
//! The tuple <S, A, O, T, O, R> of a partially observable Markov decision process as a set of small
//! Rust traits, shared by the solver, the budget wrappers, the baselines and users' own models.
//!
//! **What it is for:** declaring models (generative simulators and explicit finite tables), keeping
//! beliefs (exact, sparse, particle, and exact-over-the-hidden-part for mixed observability),
//! executing policies online, simulating and evaluating them, and reading and writing Cassandra's
//! `.pomdp` format. **What it is not for:** solving. Solvers live in other crates (`mcvi-solver`);
//! this crate stays light (rand, rayon, thiserror) so that it builds in seconds.
//!
//! ## The traits
//! | trait | what it says |
//! |---|---|
//! | [`Pomdp`] | the state, action and observation types; the finite action list; discount; terminal states; which actions are available |
//! | [`Generative`] | sample b0; `step(s, a, rng) -> (s', o, r, terminal)` |
//! | [`Explicit`] | finite S, A, O; T(s, a, .), O(a, s', .) as sparse rows; R(s, a); b0 (every explicit model is also generative) |
//! | [`ObservationLikelihood`] | p(o given s, a, s'), for weighted particle filters |
//! | [`MixedObservable`] | the state is a visible part plus a finite hidden part; beliefs range over the hidden part |
//!
//! All randomness comes from an `&mut R` with `R: rand::Rng` passed in by the caller: that is the
//! determinism contract.
//!
//! A model written twice, as a sampler and as likelihoods, can be checked for agreement between the
//! two with [`check::check_mixed`] (sampled frequencies against the stated rows by a total-variation
//! bound, sampled visible successors against `next_visible`).
#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub mod belief;
pub mod check;
pub mod error;
pub mod finite;
pub mod format;
pub mod io;
pub mod model;
pub mod models;
pub mod policy;
pub mod rng;
pub mod sim;

pub use belief::{BeliefUpdater, DiscreteBelief, MixedBelief, ParticleBelief, SparseBelief};
pub use error::{Error, Result};
pub use finite::{FiniteModel, Names, ROW_TOLERANCE};
pub use model::{
    Explicit, Generative, MixedObservable, ObservationLikelihood, Pomdp, SparseRow, Step, sample_dense, sample_sparse,
    validate_explicit,
};
pub use policy::Policy;
/// The `rand` this crate's traits are written against (0.10), so that models, doc examples and users
/// need no `rand` dependency of their own, nor a matching version: `pomdp_core::rand::Rng` is the
/// bound of every `rng` argument, `pomdp_core::rand::RngExt` gives `random`, `random_range` and
/// `random_bool`, `pomdp_core::rand::SeedableRng` gives `seed_from_u64`.
///
/// ```
/// use pomdp_core::rand::{Rng, RngExt, SeedableRng};
/// fn roll<R: Rng + ?Sized>(rng: &mut R) -> u8 { rng.random_range(1..=6) }
/// let mut a = pomdp_core::rng::StreamRng::seed_from_u64(7);
/// let mut b = pomdp_core::rng::StreamRng::seed_from_u64(7);
/// assert_eq!(roll(&mut a), roll(&mut b)); // same seed, same draws
/// assert!((1..=6).contains(&roll(&mut pomdp_core::rng::stream(7, 0))));
/// ```
pub use rand;
pub use sim::{EvalParams, EvalPlan, Evaluation};

/// The README's example, run as a doctest so that it cannot drift from the code.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
