//! # activerec
//!
//! Active recognition under resource budgets: the paper's resource-constrained POMDP (POMDP-RC) and
//! discriminative POMDP (POMDP-DC) with their baselines, composed from the workspace's building
//! blocks, and the experiments that evaluate them on held-out instances.
//!
//! ## Layout
//! | module | what it holds |
//! |---|---|
//! | [`rc`] | POMDP-RC (Sec. 3.1): the recognition model and its learnt observation model, the world of held-out instances, the paper's costs, the greedy baselines, scenarios, the MCVI solves |
//! | [`dc`] | POMDP-DC (Sec. 3.2): channels, the fitted classifier system, the model with the margin reward, the world, base policies, solves, scenarios |
//! | [`experiments`] | one module per table or figure family of Sec. 4, and the registry that `reproduce --only` names |
//! | [`report`] | result rows, their Markdown tables, SVG charts |
//! | [`common`] | what both share: solve settings, the memo of deterministic rules, statistics and information formulas |
//!
//! The data flow: data set ([`datasets`]) → features (PCA, quantizers) → observation model
//! ([`rc::ObservationModel`], or the classifiers of [`dc::DcSystem`]) → the model over [`pomdp_core`]
//! traits ([`rc::RecognitionModel`], [`dc::DcModel`]) → budgets ([`resource_constraints`], distances
//! from [`dubins`] in [`rc::PaperCosts`]) → solver ([`mcvi_solver`]) → policy → evaluation on held-out
//! instances ([`rc::InstanceWorld`], [`dc::DcWorld`]).
//!
//! ## The paper's equations
//! | eq. | what | implemented by | run in |
//! |---|---|---|---|
//! | (1) | transition model `T(s, a, s')` | [`pomdp_core::Generative::step`] of [`rc::RecognitionModel`] and [`dc::DcModel`] | every solve and evaluation |
//! | (2) | observation model `O(s', a, o)` | [`rc::ObservationModel`] (histograms per class, view and observe action); [`dc::ObservationKind`] | every table |
//! | (3) | moves, observe and classify actions (`A_m`, `A_o`, `A_c`) | [`rc::Act`], [`rc::RecognitionModel`]; [`dc::DcAct`] | every table |
//! | (4) | cost-penalised objective of POMDP \[2\] | [`resource_constraints::CostPenalized`] through [`rc::Scenario::penalized`] (over [`rc::RecognitionModel::with_map_label`]), solved by [`rc::solve_penalized`] | the POMDP rows of Tables 2-4 ([`experiments::vehicle_table`], [`experiments::audio_visual_table`]) |
//! | (5) | budget-constrained objective | [`resource_constraints::Budgeted`] ([`rc::RcModel`]), solved by [`rc::solve_rc`] | the POMDP-RC rows of Tables 2-5 |
//! | (6) | reward with the penalty `r_p` for a depleted budget | [`resource_constraints::Budgeted`] with [`rc::Rewards`] | Tables 2-5 |
//! | (7) | naive-Bayes recognition | [`rc::RecognitionModel::posterior`]; [`dc::ScorerKind::NaiveBayes`] | Tables 2-5; the NB and POMDP \[2\] rows of Tables 6-7 |
//! | (8) | sum of per-view classifier scores | [`dc::Fusion::Sum`] in [`dc::DcSystem`] | Tables 6-7, Figs. 6-8 ([`experiments::table6`], [`experiments::table7`], [`experiments::figures`]) |
//! | (9) | joint classifier over several views | [`dc::Fusion::Pairs`], [`dc::Fusion::PerAction`] | the MV-SVM and POMDP-DC-MO rows of Tables 6-7, Fig. 8 |
//! | (10) | margin reward `min_{c≠x} min(δ, s_x - s_c)` | [`dc::DcReward::Margin`] ([`discriminative::margin_reward`]) | the POMDP-DC rows of Tables 6-7, Figs. 6-8 |
//!
//! **How POMDP-RC is solved:** MCVI ([`mcvi_solver`]) from a base policy, the greedy rule most
//! accurate on validation folds of the training part ([`rc::RcBase`], through [`mcvi_solver::base`]):
//! the solved graph starts as good as the rule and improves on it where its backups find better first
//! moves. POMDP-DC is solved from a base policy chosen on validation folds (see [`experiments`]).
//! `cargo run --release -- reproduce` reruns Tables 2-7; `docs/reproducing.md` sets the results beside
//! the paper's.
//!
//! ## Quick start
//! A small synthetic vehicle data set, a view circle with a distance budget and at most four readings,
//! and the greedy information baseline evaluated on held-out instances:
//!
//! ```
//! use std::sync::Arc;
//! use activerec::rc::{self, Budget, Consumption, Heuristic, HeuristicPolicy, RecognitionSetup, Scenario, mean_move_distance};
//! use datasets::features::{PipelineParams, QuantizerSpec, Scaling};
//! use datasets::synthetic::{self, VehicleParams};
//! use rand::SeedableRng;
//! use resource_constraints::Resource;
//!
//! let cfg = VehicleParams { n_classes: 3, n_views: 4, dim: 16, samples_per_cell: 24, noise: 0.7, ..VehicleParams::mstar_like() };
//! let mut rng = rand::rngs::StdRng::seed_from_u64(4);
//! let raw = synthetic::vehicles(&cfg.check()?, &mut rng)?;
//! let features = PipelineParams { scaling: Scaling::Standardize, pca_dims: Some(4), quantizer: QuantizerSpec::Uniform { bits: 2 } };
//! let setup = RecognitionSetup::fit(&raw, &features.check()?, 0.5, 1.0, &mut rng)?;
//! let test = setup.instances(&setup.split.test, 200, &mut rng)?;
//! let tuning = setup.instances(&setup.split.train, 20, &mut rng)?;
//! let scene = dubins::Scene::new(800.0, 234.0, 1000.0, 6000.0, 4)?;
//! let budgets = vec![
//!     Budget { resource: Resource::continuous("distance", "m", 6000.0)?, consumption: Consumption::Distance(Arc::new(scene.distance_matrix()?)) },
//!     Budget { resource: Resource::integer("observations", "count", 4)?, consumption: Consumption::Observations },
//! ];
//! let s = Scenario::builder(&setup).budgets(budgets).test(test).tuning(tuning).build()?;
//! let infor = HeuristicPolicy::new(Heuristic::Infor, mean_move_distance(&s.model));
//! let row = rc::evaluate(&s, &infor, 1)?.row(&s, "example", "small", "Infor", None);
//! assert!(row.accuracy > 0.5 && row.depleted == 0.0);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub mod common;
pub mod dc;
pub mod error;
pub mod experiments;
pub mod rc;
pub mod report;

pub use error::{Error, Result};

pub use datasets;
pub use discriminative;
pub use dubins;
pub use mcvi_solver;
pub use pomdp_core;
pub use resource_constraints;
