//! # activerec
//!
//! Active recognition under resource budgets: the paper's resource-constrained POMDP (POMDP-RC) and
//! its baselines, composed from the workspace's building blocks, and the harness that evaluates them on
//! held-out instances.
//!
//! The data flow, one module or crate per stage:
//! data set ([`datasets`]) → features (PCA, quantizers) → observation model ([`model`]) → the
//! recognition model over [`pomdp_core`] traits ([`model`]) → budgets ([`resource_constraints`],
//! costs from [`dubins`] in [`costs`]) → solver ([`mcvi_solver`]) → policy → evaluation on held-out
//! instances ([`world`]).
//!
//! **How POMDP-RC is solved:** MCVI ([`mcvi_solver`]) from a base policy, the greedy rule most
//! accurate on training instances ([`baselines::RcBase`], through [`mcvi_solver::base`]): the solved
//! graph starts as good as the rule and improves on it where its backups find better first moves.
//! `cargo run --release -- reproduce` reruns Tables 2-5; `docs/reproducing.md` sets the results beside
//! the paper's.
//!
//! ## Quick start
//! A small synthetic vehicle data set, a view circle with a distance budget and at most four readings,
//! and the greedy information baseline evaluated on held-out instances:
//!
//! ```
//! use std::sync::Arc;
//! use activerec::baselines::{Heuristic, HeuristicPolicy, mean_move_distance};
//! use activerec::costs::Consumption;
//! use activerec::harness::{self, Budget, RecognitionSetup, Rewards, Scenario};
//! use activerec::model::Repeat;
//! use datasets::features::{PipelineConfig, QuantizerSpec, Scaling};
//! use datasets::synthetic::{self, VehicleConfig};
//! use rand::SeedableRng;
//! use resource_constraints::{Mode, Resource};
//!
//! let cfg = VehicleConfig { n_classes: 3, n_views: 4, dim: 16, samples_per_cell: 24, noise: 0.7, ..VehicleConfig::mstar_like() };
//! let mut rng = rand::rngs::StdRng::seed_from_u64(4);
//! let raw = synthetic::vehicles(&cfg, &mut rng)?;
//! let features = PipelineConfig { scaling: Scaling::Standardize, pca_dims: Some(4), quantizer: QuantizerSpec::Uniform { bits: 2 } };
//! let setup = RecognitionSetup::fit(&raw, &features, 0.5, 1.0, &mut rng)?;
//! let test = setup.instances(&setup.split.test, 200, &mut rng)?;
//! let tuning = setup.instances(&setup.split.train, 20, &mut rng)?;
//! let scene = dubins::Scene::new(800.0, 234.0, 1000.0, 6000.0, 4)?;
//! let budgets = vec![
//!     Budget { resource: Resource::continuous("distance", "m", 6000.0)?, consumption: Consumption::Distance(Arc::new(scene.distance_matrix()?)) },
//!     Budget { resource: Resource::integer("observations", "count", 4)?, consumption: Consumption::Observations },
//! ];
//! let s = Scenario::new(&setup, budgets, Rewards::default(), Repeat::SameValue, true, test, tuning, Mode::Penalty)?;
//! let infor = HeuristicPolicy::new(Heuristic::Infor, mean_move_distance(&s.model));
//! let row = harness::evaluate(&s, &infor, 1)?.row(&s, "example", "small", "Infor", None);
//! assert!(row.accuracy > 0.5 && row.depleted == 0.0);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub mod baselines;
pub mod costs;
pub mod dc;
pub mod dc_experiments;
pub mod error;
pub mod experiments;
pub mod figures;
pub mod harness;
pub mod model;
pub mod world;

pub use error::{Error, Result};

pub use datasets;
pub use discriminative;
pub use dubins;
pub use mcvi_solver;
pub use pomdp_core;
pub use resource_constraints;
