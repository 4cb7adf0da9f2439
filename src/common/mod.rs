//! What the POMDP-RC and POMDP-DC parts share: the named random streams, solve settings, the memo of deterministic rules,
//! and the statistics and information formulas. Validation folds come from the data crate
//! ([`datasets::Dataset::stratified_folds`]).

mod memo;
mod pomdp;
mod seeds;
mod settings;
mod stats;

pub(crate) use memo::*;
pub(crate) use pomdp::*;
pub use seeds::*;
pub use settings::*;
pub use stats::*;
