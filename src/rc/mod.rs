//! The resource-constrained POMDP (POMDP-RC, Sec. 3.1 of the paper): the recognition model with
//! its learnt observation model, the world of held-out instances, the paper's costs, the greedy
//! baselines, scenarios and the MCVI solves.

mod baselines;
mod costs;
mod model;
mod scenario;
mod solve;
mod world;

pub use baselines::*;
pub use costs::*;
pub use model::*;
pub use scenario::*;
pub use solve::*;
pub use world::*;
