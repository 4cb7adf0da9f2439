//! The crate's error type.

use thiserror::Error;

/// Everything that can go wrong in this crate. Every variant carries the offending values.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum Error {
    /// A data set, a table or a sequence that must not be empty is empty.
    #[error("empty input: {what}")]
    Empty {
        /// What was empty.
        what: &'static str,
    },
    /// A vector or matrix has the wrong length.
    #[error("dimension mismatch in {what}: expected {expected}, got {got}")]
    DimensionMismatch {
        /// Which input.
        what: &'static str,
        /// The length that was required.
        expected: usize,
        /// The length that was given.
        got: usize,
    },
    /// A feature value is NaN or infinite.
    #[error("non-finite feature value {value} at row {row}, column {column}")]
    NonFinite {
        /// Row (sample) index.
        row: usize,
        /// Column (feature) index.
        column: usize,
        /// The value found.
        value: f64,
    },
    /// A class label is not below the number of classes.
    #[error("label {label} at row {row} is out of range for {n_classes} classes")]
    LabelOutOfRange {
        /// Row (sample) index.
        row: usize,
        /// The label found.
        label: usize,
        /// The number of classes declared.
        n_classes: usize,
    },
    /// Data sets that must describe the same objects disagree on a row's label.
    #[error("row {row} has label {got}, expected {expected} (the data sets must list the same objects)")]
    LabelMismatch {
        /// Row index.
        row: usize,
        /// The label in the first data set.
        expected: usize,
        /// The label found.
        got: usize,
    },
    /// A class index given to a function is not below the number of classes.
    #[error("class {class} is out of range for {n_classes} classes")]
    ClassOutOfRange {
        /// The class given.
        class: usize,
        /// The number of classes.
        n_classes: usize,
    },
    /// A declared class has no training sample.
    #[error("class {class} has no training sample")]
    EmptyClass {
        /// The class without samples.
        class: usize,
    },
    /// Every training row (or sample) has the same class: nothing to discriminate.
    #[error("all {n_rows} training rows have class {class}: a classifier needs samples of at least two classes")]
    OneClass {
        /// The only class present.
        class: usize,
        /// Number of training rows (or samples).
        n_rows: usize,
    },
    /// A feature vector is finite but so large that its squared norm (with the bias feature)
    /// overflows `f64`, so no solver can train on it.
    #[error(
        "row {row}: the squared norm of the feature vector overflows f64 (largest value {value} at column {column}); scale the features (e.g. standardise them) before training"
    )]
    FeatureOverflow {
        /// Row (sample) index.
        row: usize,
        /// Column of the largest absolute value (`dim` means the bias feature).
        column: usize,
        /// The value at that column.
        value: f64,
    },
    /// A model weight is NaN or infinite: training diverged, or deserialised data are corrupt.
    #[error(
        "non-finite weight {value} of class {class} at index {index} (training diverged or the model data are corrupt)"
    )]
    NonFiniteWeight {
        /// The class whose weight vector holds it.
        class: usize,
        /// Index in the class's weight vector (`dim` is the bias weight).
        index: usize,
        /// The value found.
        value: f64,
    },
    /// A score came out NaN or infinite although the feature vector is finite: the features are
    /// too large for the model (the dot product overflows).
    #[error(
        "score {value} of class {class} is not finite for a finite feature vector (largest value {max_abs} at column {column}): the features are too large for this model"
    )]
    NonFiniteScore {
        /// The class.
        class: usize,
        /// The score.
        value: f64,
        /// Column of the largest absolute feature value.
        column: usize,
        /// That feature value.
        max_abs: f64,
    },
    /// Deserialised data break an invariant of the type that no other variant describes.
    #[error("invalid {what}: {reason}")]
    Invalid {
        /// The type or field.
        what: &'static str,
        /// What is wrong, with the offending values.
        reason: String,
    },
    /// Fewer than two classes: nothing to discriminate.
    #[error("need at least two classes, got {n_classes}")]
    SingleClass {
        /// The number of classes given.
        n_classes: usize,
    },
    /// A numeric parameter is outside its domain.
    #[error("invalid parameter {name} = {value}: {reason}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// The value given.
        value: f64,
        /// What the domain is.
        reason: &'static str,
    },
    /// A quantized observation symbol is not below the alphabet size.
    #[error("symbol {symbol} is out of range for an alphabet of {n_symbols}")]
    SymbolOutOfRange {
        /// The symbol given.
        symbol: usize,
        /// The alphabet size.
        n_symbols: usize,
    },
    /// No scorer or table is stored under this (view, sensor) key.
    #[error("no entry for key {key}")]
    UnknownKey {
        /// The key, printed.
        key: String,
    },
    /// The same key was inserted twice.
    #[error("duplicate key {key}")]
    DuplicateKey {
        /// The key, printed.
        key: String,
    },
    /// Probabilities were asked of a model that has none (an SVM).
    #[error("the {solver} model gives scores, not probabilities")]
    NotProbabilistic {
        /// The solver that trained the model.
        solver: &'static str,
    },
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, Error>;
