//! # resource-constraints
//!
//! Budgets for any `pomdp-core` model: the resource-constrained POMDP (POMDP-RC) of Sec. 3.1 of Wang et
//! al., "Active Planning, Sensing and Recognition Using a Resource-Constrained Discriminant POMDP", and
//! the conventional cost-penalised form it is compared with.
//!
//! **What it is for:** turning a recognition model (move, observe, classify) into one where K
//! heterogeneous resources (a travelled distance, a number of observations, memory, bits) each have a
//! hard budget beta_i kept in the observed part of the state ([`Budgeted`], eqs. (3), (5), (6)), or are
//! charged in the reward with weights alpha_i ([`CostPenalized`], eq. (4)); masking the actions that no
//! longer fit ([`Mode::Masking`]); and accounting for what episodes consumed ([`evaluate_usage`]).
//! **What it is not for:** solving (use `mcvi-solver` on the wrapped model), computing costs such as
//! Dubins distances (the `dubins` crate; pass them in through a cost function), or the discriminative
//! rewards of Sec. 3.2 (those belong to the wrapped model).
//!
//! | item | what it is |
//! |---|---|
//! | [`Resource`] | a name, a unit, a budget beta_i, integer or continuous |
//! | [`Amounts`] | one number per resource (at most [`MAX_RESOURCES`]), kept inline in states |
//! | [`Costs`], [`VisibleCosts`], [`FromVisible`], [`ActionCosts`] | the cost function c_i(s, a) |
//! | [`Budgeted`] | POMDP-RC: remaining budgets in the state, r_p when an action would exceed one |
//! | [`CostPenalized`] | R(s, a) - Σ alpha_i c_i(s, a), no budgets |
//! | [`Lifted`] | a policy of another model (a budget-blind baseline) run on the budgeted one |
//! | [`evaluate_usage`], [`UsageReport`] | consumption, remaining budgets and depletions over many episodes |
//! | [`export::export_reachable`] | the reachable part of a budgeted model as a finite model and a `.pomdp` file, for other solvers |
//!
//! ## Quick start
//! A hidden coin; "peek" (action 0) is 80% informative and costs one observation of a budget of 3;
//! "guess heads" / "guess tails" (1, 2) end the episode with 10 if right. A policy that keeps peeking is
//! stopped by the budget with r_p = -5.
//!
//! ```
//! use pomdp_core::{Generative, Pomdp, Step, policy::BeliefPolicy, belief::MixedUpdater, sim::EvalParams};
//! use resource_constraints::{Budgeted, FromVisible, Resource, evaluate_usage};
//! use pomdp_core::rand::{Rng, RngExt}; // no rand dependency of your own needed
//!
//! struct Coin { actions: Vec<u8> }
//! impl Pomdp for Coin {
//!     type State = Option<usize>; // the coin, None once guessed
//!     type Action = u8;
//!     type Observation = bool;
//!     fn actions(&self) -> &[u8] { &self.actions }
//!     fn discount(&self) -> f64 { 1.0 }
//!     fn is_terminal(&self, s: &Option<usize>) -> bool { s.is_none() }
//! }
//! impl Generative for Coin {
//!     fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> Option<usize> { Some(rng.random_range(0..2)) }
//!     fn step<R: Rng + ?Sized>(&self, s: &Option<usize>, a: &u8, rng: &mut R) -> Step<Option<usize>, bool> {
//!         let h = s.unwrap();
//!         match a {
//!             0 => Step { next: *s, observation: rng.random_bool(if h == 0 { 0.8 } else { 0.2 }), reward: 0.0, terminal: false },
//!             _ => Step { next: None, observation: false, reward: if usize::from(*a - 1) == h { 10.0 } else { 0.0 }, terminal: true },
//!         }
//!     }
//! }
//! impl pomdp_core::MixedObservable for Coin {
//!     type Visible = bool; // whether the episode is over
//!     fn hidden_count(&self) -> usize { 2 }
//!     fn visible(&self, s: &Option<usize>) -> bool { s.is_none() }
//!     fn hidden(&self, s: &Option<usize>) -> usize { s.unwrap_or(0) }
//!     fn compose(&self, done: &bool, h: usize) -> Option<usize> { (!done).then_some(h) }
//!     fn initial_visible(&self, _: Option<&bool>) -> bool { false }
//!     fn initial_hidden(&self, _: &bool) -> Vec<f64> { vec![0.5, 0.5] }
//!     fn next_visible(&self, done: &bool, a: &u8, _: &bool) -> bool { *done || *a != 0 }
//!     fn hidden_likelihood(&self, _: &bool, a: &u8, h: usize, o: &bool) -> f64 {
//!         if *a != 0 { return 1.0 }
//!         let heads = if h == 0 { 0.8 } else { 0.2 };
//!         if *o { heads } else { 1.0 - heads }
//!     }
//! }
//!
//! let peeks = Resource::integer("observations", "count", 3).unwrap();
//! let cost = FromVisible(|_: &Coin, _: &bool, a: &u8, out: &mut Vec<f64>| out.push(if *a == 0 { 1.0 } else { 0.0 }));
//! let rc = Budgeted::new(Coin { actions: vec![0, 1, 2] }, vec![peeks], cost, -5.0).unwrap();
//!
//! // Peek until a budget-blind threshold is met: it keeps peeking when the evidence is mixed.
//! let greedy = BeliefPolicy::new(MixedUpdater, |_: &_, b: &pomdp_core::MixedBelief<_>| {
//!     let p = b.hidden()[0];
//!     if p > 0.95 { 1 } else if p < 0.05 { 2 } else { 0 }
//! });
//! let report = evaluate_usage(&rc, &greedy, &EvalParams { episodes: 2000, max_steps: 50, seed: 1 }.check().unwrap()).unwrap();
//! assert!(report.depleted_fraction > 0.1);          // the budget ends many episodes with r_p
//! assert!(report.mean_remaining[0] >= 0.0);
//! println!("{report}");
//! ```
//!
//! A rule that holds a belief over the hidden part knows only the visible part of the state:
//! [`Budgeted::fits_visible`] asks whether an action fits its remaining budgets, and
//! [`Budgeted::fits_costs`] whether costs it computed itself (a move and the reading after it) do.
//!
//! ## Features
//! - `serde` (off by default): `Serialize`/`Deserialize` for [`Resource`], [`ResourceKind`],
//!   [`Amounts`], [`BudgetedState`], [`BudgetedVisible`], [`RcObservation`], [`Status`], [`Mode`],
//!   [`Classify`], [`NonClassifyReward`], [`ActionCosts`], [`EpisodeUsage`] and [`UsageReport`].
//!   Reading validates what the constructors validate (a resource's budget, at most
//!   [`MAX_RESOURCES`] amounts, non-negative budgets in a state, valid costs in a table). To read back
//!   exactly the `f64` budgets written as JSON, turn on `serde_json`'s `float_roundtrip` feature (its
//!   default parser may be one unit in the last place off).
//!
//! ## Semantics
//! The exact step rule, the decisions the paper leaves open (which actions classify, a classify action
//! that exceeds a budget, invalid costs at run time) and the round-off rules for continuous budgets are
//! documented in [`budgeted`] and [`resource`]; the penalised form in [`penalized`].
#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub mod accounting;
pub mod amounts;
pub mod budgeted;
pub mod costs;
pub mod error;
pub mod export;
pub mod lifted;
pub mod penalized;
pub mod resource;

pub use accounting::{EpisodeUsage, UsageReport, evaluate_usage};
pub use amounts::{Amounts, MAX_RESOURCES};
pub use budgeted::{
    Budgeted, BudgetedState, BudgetedVisible, Classify, Mode, NonClassifyReward, RcObservation, Status,
};
pub use costs::{ActionCosts, Costs, FromVisible, VisibleCosts};
pub use error::{Error, Result};
pub use lifted::Lifted;
pub use penalized::CostPenalized;
pub use resource::{CONTINUOUS_TOLERANCE, MAX_EXACT_INTEGER, Resource, ResourceKind};

/// The README's example, run as a doctest so that it cannot drift from the code.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
