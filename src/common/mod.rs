//! What the POMDP-RC and POMDP-DC parts share: solve settings, validation folds, the memo of
//! deterministic rules, and the statistics and information formulas.

mod folds;
mod memo;
mod settings;
mod stats;

pub use folds::*;
pub(crate) use memo::*;
pub use settings::*;
pub use stats::*;
