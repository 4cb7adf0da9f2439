//! What the POMDP-RC and POMDP-DC parts share: solve settings, the memo of deterministic rules,
//! and the statistics and information formulas. Validation folds come from the data crate
//! ([`datasets::Dataset::stratified_folds`]).

mod memo;
mod settings;
mod stats;

pub(crate) use memo::*;
pub use settings::*;
pub use stats::*;
