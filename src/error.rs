//! The error type of the root package.

/// Everything that can go wrong when composing the paper's models and running its experiments.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A setting of a settings type or builder (`RunParams`, `SolveParams`, `SweepParams`,
    /// `SystemParams`, `DcModel::with_min_readings`, ...) is outside its domain; found before any
    /// work is done with it.
    #[error("invalid setting {name} = {value}: {reason}")]
    InvalidSetting {
        /// The setting's name (a field, `solve.iterations` for a field of a nested setting).
        name: String,
        /// Its value, formatted.
        value: String,
        /// Why it is invalid.
        reason: String,
    },
    /// Data or an input that is not a setting (an instance naming a missing sample, an empty series
    /// to plot, a group naming an unknown channel, ...) is malformed or does not fit the rest.
    #[error("invalid {what}: {reason}")]
    InvalidInput {
        /// The input.
        what: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A file that could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file or folder.
        path: String,
        /// What went wrong.
        source: std::io::Error,
    },
    /// From pomdp-core.
    #[error(transparent)]
    Core(#[from] pomdp_core::Error),
    /// From the data sets and features.
    #[error(transparent)]
    Data(#[from] datasets::Error),
    /// From the budget wrappers.
    #[error(transparent)]
    Budget(#[from] resource_constraints::Error),
    /// From the solver.
    #[error(transparent)]
    Solver(#[from] mcvi_solver::Error),
    /// From the Dubins geometry.
    #[error(transparent)]
    Geometry(#[from] dubins::Error),
    /// From the classifiers.
    #[error(transparent)]
    Classifier(#[from] discriminative::Error),
    /// From JSON serialisation of results.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
}

impl Error {
    pub(crate) fn io(path: &std::path::Path, source: std::io::Error) -> Self {
        Error::Io { path: path.display().to_string(), source }
    }

    pub(crate) fn setting(name: impl Into<String>, value: impl std::fmt::Display, reason: impl Into<String>) -> Self {
        Error::InvalidSetting { name: name.into(), value: value.to_string(), reason: reason.into() }
    }

    pub(crate) fn input(what: impl Into<String>, reason: impl Into<String>) -> Self {
        Error::InvalidInput { what: what.into(), reason: reason.into() }
    }
}

/// The result type of the root package.
pub type Result<T, E = Error> = std::result::Result<T, E>;
