//! The crate's error type.

use std::path::PathBuf;

/// Everything that can go wrong in this crate: malformed files (with the file and the line, byte offset
/// or header field that broke), inconsistent data sets, and invalid parameters.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A text file (CSV, Phoenix header) has a malformed line.
    #[error("{file}: line {line}: {message}")]
    Parse {
        /// Name of the file or source being parsed.
        file: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong with the line.
        message: String,
    },
    /// A binary file is too short or has malformed content at a byte offset.
    #[error("{file}: byte offset {offset}: {message}")]
    Binary {
        /// Name of the file being parsed.
        file: String,
        /// Byte offset where the problem was found.
        offset: usize,
        /// What is wrong.
        message: String,
    },
    /// A required header field is missing or has an unparseable value.
    #[error("{file}: header field `{field}`: {message}")]
    Field {
        /// Name of the file being parsed.
        file: String,
        /// The header field's name.
        field: String,
        /// What is wrong with it.
        message: String,
    },
    /// The data block of an MSTAR chip does not match its `Chip_MD5_CheckSum` header field.
    #[error("{file}: MD5 of the data block is {computed}, header says {expected}")]
    Checksum {
        /// Name of the file.
        file: String,
        /// MD5 written in the header (lower-case hex).
        expected: String,
        /// MD5 computed over the data block (lower-case hex).
        computed: String,
    },
    /// A vector has the wrong length.
    #[error("{what}: expected dimension {expected}, got {got}")]
    DimensionMismatch {
        /// What had the wrong length.
        what: String,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// An index (class, view, sensor, sample, feature) is out of range.
    #[error("{what} index {index} out of range (must be < {bound})")]
    OutOfRange {
        /// What kind of index.
        what: String,
        /// The offending index.
        index: usize,
        /// Exclusive upper bound.
        bound: usize,
    },
    /// A value is NaN or infinite where a finite value is required.
    #[error("{what}: non-finite value {value}")]
    NonFinite {
        /// Where the value was found.
        what: String,
        /// The value.
        value: f64,
    },
    /// A function's argument is outside its valid domain (an empty list, a quantizer's bits, a
    /// `pool` larger than the images). A field of a settings type gives [`Error::InvalidSetting`].
    #[error("invalid parameter `{name}`: {message}")]
    InvalidParameter {
        /// The parameter's name.
        name: String,
        /// Why it is invalid.
        message: String,
    },
    /// A setting of a settings type (`VehicleParams`, `CoilParams`, `MfccParams`,
    /// `PipelineParams`, ...) is outside its domain; found by the type's `check`, before anything
    /// is generated, read or fitted.
    #[error("invalid setting `{name}` = {value}: {reason}")]
    InvalidSetting {
        /// The setting's name (a field, `visual.noise` for a field of a nested setting).
        name: String,
        /// Its value, formatted.
        value: String,
        /// Why it is invalid.
        reason: String,
    },
    /// A (class, view) cell of a data-set part holds no sample, so no instance can be assembled
    /// for that class, or a part is too small for what was asked.
    #[error("no sample of class `{class_name}` (class {class}) at view {view} in {part}")]
    EmptyCell {
        /// The class.
        class: usize,
        /// The class's name.
        class_name: String,
        /// The view.
        view: usize,
        /// Which part (e.g. "train", "test", "data set").
        part: String,
    },
    /// A (class, view) cell holds fewer samples (or captures) than the parts of a stratified
    /// partition need, one in each (see [`crate::partition`]); found before anything is drawn.
    /// The message names the class, the view bin, the first part left without the cell and what
    /// to change.
    #[error(
        "class `{class_name}` (class {class}) has {have} {unit} at view bin {view} of {n_views}, but the {needs} need {needed} (one each), so {part} would get none; {remedy}",
        unit = if *.captures { "captures" } else { "samples" },
        needs = crate::partition::needs_text(*.test, *.folds),
        remedy = crate::partition::remedy_text(*.have, *.test, *.folds)
    )]
    TooFewInCell {
        /// The class.
        class: usize,
        /// The class's name.
        class_name: String,
        /// The view bin.
        view: usize,
        /// Number of view bins of the data set.
        n_views: usize,
        /// The cell's support: its samples, or its captures for capture data.
        have: usize,
        /// What the requested parts need.
        needed: usize,
        /// Whether the parts asked for include a test part (a train/test split).
        test: bool,
        /// The number of validation folds asked for (0 for none).
        folds: usize,
        /// Whether the units are captures (groups of samples) rather than samples.
        captures: bool,
        /// The first part that would get no sample of the cell.
        part: crate::partition::Part,
    },
    /// Data (or their training part) hold a single class: there is nothing to recognise.
    #[error(
        "{part} holds samples of one class only (`{class_name}`, {n_samples} samples): recognition needs at least two classes"
    )]
    OneClass {
        /// Which part (e.g. "the training part").
        part: String,
        /// The only class present.
        class_name: String,
        /// Number of samples in the part.
        n_samples: usize,
    },
    /// An input is larger than a cap of [`crate::Limits`] (file bytes, decompressed bytes,
    /// declared pixel or sample counts, view or class counts of tabular data).
    #[error("{file}: {what}, above the limit of {limit} (raise `Limits::{setting}` to accept it)")]
    LimitExceeded {
        /// The file or source.
        file: String,
        /// What is too large and where (line and field for text data), with its size.
        what: String,
        /// The cap.
        limit: u64,
        /// The [`crate::Limits`] field that sets the cap.
        setting: &'static str,
    },
    /// A folder holds no file of the expected name pattern.
    #[error("{folder}: no file named like `{pattern}` ({detail})")]
    NoImages {
        /// The folder.
        folder: String,
        /// The expected name pattern, e.g. `obj{N}__{P}.png`.
        pattern: &'static str,
        /// What the folder holds instead (empty, or the entries skipped).
        detail: String,
    },
    /// A file that should follow a name pattern does not.
    #[error("{folder}: file name `{file}` is not of the form `{pattern}` ({hint})")]
    FileName {
        /// The folder, or the list the name came from.
        folder: String,
        /// The file name.
        file: String,
        /// The expected pattern.
        pattern: &'static str,
        /// What the parts of the pattern mean.
        hint: &'static str,
    },
    /// The images of one data set differ in size.
    #[error(
        "{folder}: `{file}` (object `{object}`) is {width} x {height} pixels, but `{first_file}` is {first_width} x {first_height}: all images must have one size"
    )]
    ImageSize {
        /// The folder, or the list the images came from.
        folder: String,
        /// The image of the other size.
        file: String,
        /// Its object (class) name.
        object: String,
        /// Its width.
        width: u32,
        /// Its height.
        height: u32,
        /// The first image, whose size the others must have.
        first_file: String,
        /// Width of the first image.
        first_width: u32,
        /// Height of the first image.
        first_height: u32,
    },
    /// An I/O error while reading a file or directory.
    #[error("{path}: {source}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A PNG image could not be decoded.
    #[error("{file}: PNG decoding: {source}")]
    Png {
        /// The image file.
        file: String,
        /// The decoder's error.
        source: png::DecodingError,
    },
    /// A WAV file could not be decoded.
    #[error("{file}: WAV decoding: {source}")]
    Wav {
        /// The audio file.
        file: String,
        /// The decoder's error.
        source: hound::Error,
    },
    /// The numerical linear algebra failed (e.g. an eigendecomposition did not converge).
    #[error("linear algebra: {message}")]
    LinearAlgebra {
        /// What failed.
        message: String,
    },
}

/// Maps an I/O error on `path` to [`Error::Io`].
pub(crate) fn io(path: &std::path::Path) -> impl Fn(std::io::Error) -> Error + '_ {
    move |source| Error::Io { path: path.to_path_buf(), source }
}

/// The crate's result type.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    pub(crate) fn parse(file: &str, line: usize, message: impl Into<String>) -> Self {
        Error::Parse { file: file.to_string(), line, message: message.into() }
    }
    pub(crate) fn param(name: &str, message: impl Into<String>) -> Self {
        Error::InvalidParameter { name: name.to_string(), message: message.into() }
    }
    pub(crate) fn setting(name: &str, value: impl std::fmt::Display, reason: impl Into<String>) -> Self {
        Error::InvalidSetting { name: name.to_string(), value: value.to_string(), reason: reason.into() }
    }
    pub(crate) fn out_of_range(what: &str, index: usize, bound: usize) -> Self {
        Error::OutOfRange { what: what.to_string(), index, bound }
    }
    pub(crate) fn dim(what: impl Into<String>, expected: usize, got: usize) -> Self {
        Error::DimensionMismatch { what: what.into(), expected, got }
    }
    pub(crate) fn limit(file: &str, what: impl Into<String>, limit: u64, setting: &'static str) -> Self {
        Error::LimitExceeded { file: file.to_string(), what: what.into(), limit, setting }
    }
}
