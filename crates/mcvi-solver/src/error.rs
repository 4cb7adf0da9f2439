//! The error type of this crate.

use std::path::PathBuf;

/// Everything that can go wrong in `mcvi-solver`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// An error of the model layer (a bad belief, a bad `.pomdp` file).
    #[error(transparent)]
    Core(#[from] pomdp_core::Error),
    /// A solver setting is out of range.
    #[error("invalid setting {name} = {value}: {reason}")]
    InvalidSetting {
        /// The setting's name.
        name: &'static str,
        /// Its value, formatted.
        value: String,
        /// Why it is invalid.
        reason: &'static str,
    },
    /// The model cannot be solved as given (no actions, a discount out of range, ...).
    #[error("invalid model: {reason}")]
    InvalidModel {
        /// What is wrong.
        reason: String,
    },
    /// A policy graph does not fit the model it is used with, or is malformed.
    #[error("invalid policy graph: {reason}")]
    InvalidGraph {
        /// What is wrong (naming the node and the offending index).
        reason: String,
    },
    /// A policy file could not be read or parsed.
    #[error("{}: {message}", path.display())]
    PolicyFile {
        /// The file.
        path: PathBuf,
        /// The line of the problem (0 when unknown).
        line: usize,
        /// The column of the problem (0 when unknown).
        column: usize,
        /// What went wrong.
        message: String,
    },
    /// A policy graph was solved for another model than the one it is used with.
    #[error("the policy was solved for another model: its model fingerprint is {graph}, this model's is {model}")]
    FingerprintMismatch {
        /// The fingerprint recorded with the graph.
        graph: crate::graph::ModelFingerprint,
        /// The fingerprint of the model at hand.
        model: crate::graph::ModelFingerprint,
    },
    /// A command-line argument is out of range or malformed.
    #[error("{value:?} is not a valid {flag}: {reason}")]
    InvalidArgument {
        /// The flag, for example `--seconds`.
        flag: &'static str,
        /// The text given.
        value: String,
        /// Why it is refused, with the accepted range.
        reason: String,
    },
    /// The rayon thread pool could not be built.
    #[error("thread pool: {message}")]
    ThreadPool {
        /// rayon's message.
        message: String,
    },
}

/// The result type of this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;
