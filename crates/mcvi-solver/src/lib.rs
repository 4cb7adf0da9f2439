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
//! observation, so observations must repeat) or large exact solutions: the lower bound is a Monte Carlo
//! estimate where values are simulated, and the upper bound is only as tight as the bound given.
//!
//! ## Quick start
//! ```
//! use mcvi_solver::SolverParams;
//! use pomdp_core::sim;
//! // Tiger (Kaelbling, Littman and Cassandra 1998): listen, open left, open right.
//! let tiger = pomdp_core::models::tiger();
//!
//! let solution = SolverParams::new().iterations(50).seed(1).check().unwrap().solve_explicit(&tiger).unwrap();
//! let value = sim::evaluate(&tiger, &solution.controller(), &sim::EvalParams { episodes: 2000, max_steps: 250, seed: 2 }.check().unwrap()).unwrap();
//! assert!(value.mean > 15.0, "{value:?}"); // the optimum is 19.37
//! ```
//!
//! ## Entry points
//! | model | call | beliefs | node values | upper bound |
//! |---|---|---|---|---|
//! | explicit (`.pomdp`, [`pomdp_core::Explicit`]) | `solver.solve_explicit(&m)` | exact | exact α-vectors | QMDP + sawtooth |
//! | mixed observability ([`pomdp_core::MixedObservable`]) | `solver.solve_mixed(&m, bound)` or `solver.solve_with(&m, MixedBackend::with_bound(b))` | exact over the hidden part | exact α_n(v, ·) when the model enumerates, else simulated | a [`HiddenBound`] + sawtooth per visible value |
//! | any generative model | `solver.solve_generative(&m, bound)` | particles | simulated | Σ_i w_i bound(s_i) |
//! | your own [`Backend`] | `solver.solve_with(&m, backend)` | yours | yours | yours |
//!
//! ## Upper bounds
//! The upper bound decides where the search looks and when it stops (the gap at b0 below
//! [`SolverParams::target_gap`]); the policy comes from the lower bound's backups. Every bound given
//! must be *admissible* (at least the optimal value wherever the solver asks); the solver only lowers
//! it, by tree backups U(b) ← max_a R(b, a) + γ Σ_o p(o | b, a) U(b_ao) along each trial and by the
//! sawtooth interpolation of the points those backups prove (the optimal value is convex in the belief,
//! for a fixed visible part), so `Solution::upper_bound` stays a bound.
//! - `solve_mixed(&m, |state| ...)`: the "known hidden part" bound [`KnownHidden`], Σ_h b(h) f(v, h),
//!   where f bounds the value of a fully known state. `|_| r_c` is one for recognition models, and the
//!   loosest: it stays r_c until backups reach the end of the budgets.
//! - [`BeliefBound`]: any admissible function of the visible part and the belief. For recognition
//!   models, [`bounds::ReadingsBound`] bounds the label accuracy any policy can still reach with the
//!   readings left (Bhattacharyya; exact when no reading is left), [`bounds::GridBound`] by value
//!   iteration of the travel-relaxed problem on a grid of the class simplex, and
//!   [`bounds::GroupBound`] with the class told up to a group of a partition, each group on its own
//!   finer grid (tighter for many classes); the paper's POMDP-RC plans with the smallest of them.
//! - Explicit models: QMDP (full observability from the next step on), computed.
//!
//! A no-op action (it leaves state and belief unchanged and earns nothing) is never descended and adds 0,
//! not its own child's bound, to the maximum; descents break ties in Q_U by the children's gap, then by a
//! seeded draw; a trial that changed nothing is followed by exploring trials that draw among the
//! actions whose bound is above the belief's lower bound.
//!
//! ## Exact values and the oracle
//! A [`pomdp_core::MixedObservable`] model that implements `observation_distribution`,
//! `expected_reward` and `hash_visible` is *enumerable*: backups then enumerate every outcome with its
//! exact probability (no sampling error) and node values are exact α-vectors memoised per visible
//! value, so the lower bound is the graph's exact value. Visible parts the model declares equivalent
//! (`MixedObservable::equivalent_visible`: they differ only in what the future does not depend on)
//! share memo entries; where visible parts record every observation and so never coincide,
//! [`MixedBackend::exact_depth`] keeps only shallow subtrees exact and
//! [`MixedBackend::enumerate_up_to`] caps the outcomes a backup enumerates. [`oracle::Oracle`] solves such models exactly
//! by belief-tree dynamic programming, for tests and small models; [`family`] is a seeded family of
//! small recognition models of the paper's shape with their explicit twins, on which
//! `examples/oracle_family.rs` measures the solver against the optimum and
//! `examples/where_planning_pays.rs` scans 80 members for the gap between the optimum and the best of
//! 96 tuned greedy rules (up to 6.7 points of accuracy, which MCVI recovers; docs/benchmarks.md).
//!
//! ## Tuning
//! - **Time.** [`SolverParams::time_limit`] is wall-clock time (on a loaded machine it buys less work),
//!   honoured inside a trial: the leaf's backup finishes, the rest of the path waits. Prefer a gap
//!   ([`SolverParams::target_gap`]) when the bound is informative; with `|_| r_c` the gap never closes
//!   before the search reaches the end of the budgets, so give a time or an iteration limit.
//! - **Particles** ([`SolverParams::particles`]) matter only where backups sample (models that do not
//!   enumerate, and the hand-over to a base policy): each node's value at a belief is then averaged over
//!   that many simulations, and too few make the backup choose lucky nodes (its lower bound then
//!   overrates the graph, and a graph solved from a base can end below the base).
//!   [`base::check_against_base`] runs a solved graph and its base alone on the same fresh episodes
//!   and keeps the graph only where the paired gain is confirmed. Enumerable backups use exact
//!   outcomes up to 4 · max(particles, 64) of them.
//! - **A base policy** ([`base`]) makes the first graph as good as the base; a solve from it keeps
//!   improving until its gap or its limit. Measured curves on the hardest family member (L(b0) / U(b0)
//!   against time, for the blind graph and for a base at 25, 100 and 400 particles):
//!   `cargo run --release -p mcvi-solver --example tuning` (table in docs/benchmarks.md).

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
//! | [`base`] | a base policy over the visible part and the exact belief as a macro-action ([`WithBase`]), so the first graph is already as good as it, [`BaseController`] to run the result, and [`base::check_against_base`] (or [`base::check_against_base_in_two_looks`]) to keep the result only where fresh episodes confirm it beats the base |
//! | [`lookahead`] | [`Lookahead`], a generic base policy for any enumerable model: the oracle's recursion cut at depth d (the myopic value of information at 2) |
//! | [`open_loop`] | the best open-loop plan a greedy search finds by simulation on any generative model (a fixed action sequence, then one action repeated), as nodes that extend the blind graph; solve from such a graph with [`Solver::solve_from`] |
//! | [`bounds`] | admissible belief-level bounds for recognition models ([`bounds::ReadingsBound`], [`bounds::GridBound`], [`bounds::GroupBound`]) |
//! | [`oracle`] | exact belief-tree DP for small enumerable models, for tests |
//! | [`rollout`] | [`rollout::Rollout`], an online planner beside MCVI: one step of lookahead over a base policy, every action valued by running the base to the end from each hidden value, gated against noise |
//! | [`family`] | seeded small recognition models of the paper's shape, for tests and benchmarks |
#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub mod backend;
pub mod base;
pub mod bounds;
pub mod clock;
pub mod controller;
pub mod error;
pub mod family;
pub mod graph;
pub mod lookahead;
pub mod open_loop;
pub mod oracle;
pub mod rollout;
pub mod settings;
pub mod solve;

pub use backend::{
    Backend, BeliefBound, ExplicitBackend, HiddenBound, KnownHidden, MixedBackend, ParticleBackend,
    ParticleBeliefBound, ParticleBound, SawtoothPoints, StateWise,
};
pub use base::{BaseController, BasePolicy, WithBase};
pub use clock::TimeKind;
pub use controller::GraphController;
pub use error::{Error, Result};
pub use graph::{GraphNode, NodeId, PolicyGraph};
pub use lookahead::Lookahead;
pub use settings::{Solver, SolverParams};
pub use solve::{Backup, Solution, StopReason, TraceEntry, mc_backup};
