//! # mcvi-solver
//!
//! Monte Carlo Value Iteration (Bai, Hsu, Lee and Ngo, "Monte Carlo Value Iteration for
//! Continuous-State POMDPs", WAFR 2010) for any [`pomdp_core`] model: the policy is a graph whose nodes
//! carry actions and whose edges are labelled by observations, built by Monte Carlo backups at beliefs
//! chosen by a bound-guided search of the belief tree (as HSVI and SARSOP choose them).
//!
//! **What it is for:** generative models whose states may be continuous or huge (the paper's remaining
//! travel distance), mixed-observability models with a small hidden part (exact beliefs over it), and
//! explicit `.pomdp` models; policies that run online at constant cost per step; the `mcvi` command
//! line. **What it is not for:** models with continuous *observations* (backups group samples by
//! observation, so observations must repeat) or exact optimality certificates: the lower bound is a
//! Monte Carlo estimate, and the upper bound is only as good as the bound the backend is given.
//!
//! ## Quick start
//! ```
//! use mcvi_solver::SolverParams;
//! use pomdp_core::sim;
//! // Tiger (Kaelbling, Littman and Cassandra 1998): listen, open left, open right.
//! let tiger = pomdp_core::models::tiger();
//!
//! let solution = SolverParams::new().iterations(50).seed(1).check().unwrap().solve_explicit(&tiger).unwrap();
//! let value = sim::evaluate(&tiger, &solution.controller(), &sim::EvalSettings { episodes: 2000, max_steps: 250, seed: 2 }).unwrap();
//! assert!(value.mean > 15.0, "{value:?}"); // the optimum is 19.37
//! ```
//!
//! ## Entry points
//! | model | call | beliefs | upper bound |
//! |---|---|---|---|
//! | explicit (`.pomdp`, [`pomdp_core::Explicit`]) | `solver.solve_explicit(&m)` | exact | QMDP + sawtooth, computed |
//! | mixed observability ([`pomdp_core::MixedObservable`]) | `solver.solve_mixed(&m, bound)` | exact over the hidden part | Σ_h b(h) bound(v, h) |
//! | any generative model | `solver.solve_generative(&m, bound)` | particles | Σ_i w_i bound(s_i) |
//! | your own [`Backend`] | `solver.solve_with(&m, backend)` | yours | yours |
//!
//! `bound(state)` must bound the optimal value of the state when it is fully known. For the paper's
//! POMDP-RC (discount 1, reward r_c only for a correct classification) `|_| r_c` is one. Without a
//! known bound, [`backend::sampled_reward_bound`] estimates r_max · Σ_{t<L} γ^t from rollouts.
//!
//! ## Discount 1
//! Nothing divides by 1 - γ. Simulations of the graph stop at a terminal state or after L steps
//! ([`SolverParams::horizon`]); descents stop at `max_depth`; explicit models use the L-step
//! finite-horizon QMDP. Values are therefore L-step values, exact for models whose episodes always end
//! within L steps (the paper's budgets guarantee an end).
//!
//! ## Determinism
//! Every random draw comes from `pomdp_core::rng::stream(seed, unit)` with fixed units (belief node,
//! action, sample), and results are reduced in a fixed order: with an iteration limit and no time
//! limit, the same seed gives the same graph on 1, 2 or 8 threads.
//!
//! ## Pieces
//! | item | what |
//! |---|---|
//! | [`SolverParams`] / [`Solver`] | settings, checked; `solve_explicit`, `solve_mixed`, `solve_generative`, `solve_with` |
//! | [`backend`] | the [`Backend`] trait and its explicit, mixed and particle implementations with their bounds |
//! | [`solve`] | the algorithm, [`Solution`], [`TraceEntry`], a stand-alone [`mc_backup`] |
//! | [`PolicyGraph`] | the graph: serde JSON, Graphviz DOT, simulation |
//! | [`GraphController`] | the graph as a [`pomdp_core::Policy`] |
//! | [`base`] | a base policy as a macro-action ([`WithBase`]), so the first graph is already as good as it, and [`BaseController`] to run the result |
#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub mod backend;
pub mod base;
pub mod bounds;
pub mod controller;
pub mod error;
pub mod family;
pub mod graph;
pub mod oracle;
pub mod settings;
pub mod solve;

pub use backend::{Backend, BeliefBound, ExplicitBackend, HiddenBound, KnownHidden, MixedBackend, ParticleBackend};
pub use base::{BaseController, BasePolicy, WithBase};
pub use controller::GraphController;
pub use error::{Error, Result};
pub use graph::{GraphNode, NodeId, PolicyGraph};
pub use settings::{Solver, SolverParams};
pub use solve::{Backup, Solution, StopReason, TraceEntry, mc_backup};
