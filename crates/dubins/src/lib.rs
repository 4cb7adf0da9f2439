//! Dubins shortest paths, and the view-circle geometry of Wang et al.'s active-recognition
//! experiments (Sec. 4.2, Fig. 4, Table 1).
//!
//! **What it is for.** Shortest paths of a forward-only vehicle with a minimum turning radius
//! between two planar poses (Dubins, 1957): the six words `LSL`, `LSR`, `RSL`, `RSR`, `RLR`,
//! `LRL`, the shortest one, lengths, poses along a path, samples and sub-paths; a fast
//! length-only query ([`shortest_length`]); and the paper's scenes ([`Scene`]): `V` view positions
//! evenly spaced on a circle around the target, a straight acquisition segment at each view, the
//! cost of flying between views (the distance budget is spent on these), trajectories through a
//! sequence of views, and an SVG figure of them (feature `svg`, on by default).
//!
//! **What it is not for.** No obstacles, no reversing (Reeds–Shepp), no 3-D (Dubins airplane),
//! no curvature-continuous paths, no planning over the order of views: the POMDP decides which
//! view to go to next, this crate only prices the move.
//!
//! **Correctness beyond the common implementation.** The common C implementation and the
//! `dubins_paths` crate reject `LSL` for `(0, 0, 0) → (1, 1, π/2)` at radius 1 because a square
//! that should be `0` comes out as `−4e-16`, and answer `5π/2` instead of `π/2`; for identical
//! start and goal they answer a full loop `2πρ` for some headings (`(0, 0, 0.1)` twice, for
//! instance), depending on how round-off falls. This crate answers `π/2` and `0`: it computes
//! straight lengths from centre differences rather than expanded squares, clamps round-off in
//! every existence test, and treats a turn within `1e-10` of a full turn (`1e-9` in the outer
//! words' sector test) as no turn. The [`path`] module docs give the math and the tolerances.
//!
//! # Quick start
//!
//! ```
//! use dubins::{DubinsPath, Pose, Scene, ScenePreset, shortest_length};
//! use std::f64::consts::FRAC_PI_2;
//!
//! // One query.
//! let q0 = Pose::new(0.0, 0.0, 0.0);
//! let q1 = Pose::new(1.0, 1.0, FRAC_PI_2);
//! assert!((shortest_length(q0, q1, 1.0)? - FRAC_PI_2).abs() < 1e-12);
//!
//! // The full path: its word, pieces and poses along it.
//! let path = DubinsPath::shortest(q0, Pose::new(5.0, -3.0, 1.0), 1.0)?;
//! let points = path.sample(0.25)?;
//! assert_eq!(points.last(), Some(&path.end()));
//!
//! // The paper's scene S1 with 12 views: what it costs to fly from view 0 to view 3 and
//! // acquire its image there, and a whole trajectory.
//! let scene = Scene::preset(ScenePreset::S1, 12)?;
//! let costs = scene.distance_matrix()?;
//! assert_eq!(costs.get(0, 0)?, 0.0);
//! let trip = scene.trajectory(&[0, 3, 7])?;
//! assert!((trip.length() - costs.get(0, 3)? - costs.get(3, 7)?).abs() < 1e-6);
//! assert!(trip.length() <= scene.distance_budget());
//! # Ok::<(), dubins::Error>(())
//! ```
//!
//! # Features
//!
//! - `svg` (default): [`render_svg`] draws a scene and a trajectory with plotters.
//! - `serde`: `Serialize`/`Deserialize` for [`Pose`], [`PathType`], [`SegmentKind`],
//!   [`ScenePreset`], [`Scene`] (validated on deserialisation) and `Serialize` for
//!   [`DubinsPath`] and [`DistanceMatrix`].
//! - `nalgebra`: [`Pose`] to and from `nalgebra::Isometry2<f64>` (`From` both ways), and
//!   `Pose::point` / `Pose::at` to and from `Point2<f64>`, for robotics code that already keeps its
//!   poses in nalgebra (the conventions are in the `convert` module's source docs: a pose is the
//!   rigid motion from the vehicle's frame to the world's).
#![deny(missing_docs)]
#![forbid(unsafe_code)]

#[cfg(feature = "nalgebra")]
mod convert;
mod error;
pub mod path;
mod pose;
pub mod scene;
#[cfg(feature = "svg")]
mod svg;
mod trig;

pub use error::{Error, Result};
pub use path::{DubinsPath, MAX_SAMPLES, PathType, SegmentKind, shortest_length, word_length};
pub use pose::Pose;
pub use scene::{DistanceMatrix, Leg, LegKind, Scene, ScenePreset, Trajectory};
#[cfg(feature = "svg")]
pub use svg::{MAX_SVG_SIDE, SvgParams, SvgSpec, render_svg};

/// The README's example, run as a doctest so that it cannot drift from the code.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
