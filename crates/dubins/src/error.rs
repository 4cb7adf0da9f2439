//! The crate's error type.

use crate::PathType;

/// Everything that can go wrong in this crate. Every variant carries the offending values.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The turning radius is zero, negative, NaN or infinite.
    #[error("turning radius must be positive and finite, got {radius}")]
    InvalidTurningRadius {
        /// The radius that was passed.
        radius: f64,
    },
    /// A pose has a NaN or infinite coordinate or heading.
    #[error("{which} pose must be finite, got ({x}, {y}, {heading})")]
    NonFinitePose {
        /// Which pose: `"start"` or `"goal"`.
        which: &'static str,
        /// Its x coordinate.
        x: f64,
        /// Its y coordinate.
        y: f64,
        /// Its heading in radians.
        heading: f64,
    },
    /// The start-goal distance in units of the turning radius overflows `f64` when squared.
    #[error("start-goal offset ({dx}, {dy}) is too large for turning radius {radius}")]
    DistanceOverflow {
        /// x offset from start to goal.
        dx: f64,
        /// y offset from start to goal.
        dy: f64,
        /// The turning radius.
        radius: f64,
    },
    /// The requested word has no path between the two poses.
    #[error("no {word} path exists between the two poses")]
    InfeasibleWord {
        /// The word that was asked for.
        word: PathType,
    },
    /// An arc length is NaN or lies outside `[0, length]` of the path.
    #[error("arc length {arc_length} lies outside the path [0, {length}]")]
    ArcLengthOutOfRange {
        /// The arc length that was asked for.
        arc_length: f64,
        /// The length of the path.
        length: f64,
    },
    /// A sub-path was asked for with its start after its end.
    #[error("sub-path start {from} lies after its end {to}")]
    EmptySubPath {
        /// Start arc length.
        from: f64,
        /// End arc length.
        to: f64,
    },
    /// A sampling step is zero, negative, NaN or infinite.
    #[error("sampling step must be positive and finite, got {step}")]
    InvalidStep {
        /// The step that was passed.
        step: f64,
    },
    /// Sampling at the given step would produce more than [`MAX_SAMPLES`](crate::MAX_SAMPLES) points.
    #[error("sampling a path of length {length} at step {step} would give more than {limit} points")]
    TooManySamples {
        /// Length of the sampled path.
        length: f64,
        /// The step that was passed.
        step: f64,
        /// The limit.
        limit: usize,
    },
    /// A scene parameter is out of its domain.
    #[error("scene parameter `{field}` = {value} is invalid: {expected}")]
    InvalidScene {
        /// The parameter's name.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        expected: &'static str,
    },
    /// A setting of a settings type (such as `SvgParams`) is out of its domain.
    #[error("invalid setting {name} = {value}: {reason}")]
    InvalidSetting {
        /// The setting's name.
        name: &'static str,
        /// Its value, formatted.
        value: String,
        /// Why it is invalid.
        reason: &'static str,
    },
    /// A scene must have at least one view.
    #[error("a scene needs at least one view, got {views}")]
    NoViews {
        /// The number of views passed.
        views: usize,
    },
    /// A view index is not below the number of views.
    #[error("view index {view} out of range for a scene with {views} views")]
    ViewOutOfRange {
        /// The index that was passed.
        view: usize,
        /// The number of views of the scene.
        views: usize,
    },
    /// A trajectory needs at least one view.
    #[error("a trajectory needs at least one view")]
    EmptyTrajectory,
    /// Drawing the figure failed.
    #[cfg(feature = "svg")]
    #[error("drawing the figure failed: {message}")]
    Plot {
        /// The backend's message.
        message: String,
    },
}

/// The crate's result type.
pub type Result<T> = std::result::Result<T, Error>;
