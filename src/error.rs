//! The error type of the root package.

/// Everything that can go wrong when composing the paper's models and running its experiments.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// An invalid setting or input, naming the field.
    #[error("invalid {field}: {reason}")]
    Invalid {
        /// The setting or input.
        field: String,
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

    pub(crate) fn invalid(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Error::Invalid { field: field.into(), reason: reason.into() }
    }
}

/// The result type of the root package.
pub type Result<T, E = Error> = std::result::Result<T, E>;
