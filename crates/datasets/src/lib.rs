//! Multi-view, multi-sensor recognition data for active recognition (Wang et al., "Active Planning,
//! Sensing and Recognition Using a Resource-Constrained Discriminant POMDP", Sec. 4.1).
//!
//! # What this crate is for
//! Getting feature data into the shape the recognition models need, and turning them into the
//! discrete observations those models consume:
//! * a data model ([`Dataset`]): samples indexed by class, view bin and sensor, each sensor giving
//!   a feature vector; seeded stratified train/test [`Split`]s and validation [`Fold`]s that keep
//!   every (class, view) cell in every part, with the samples each cell needs checked before
//!   anything is drawn ([`partition`]: [`Dataset::partition`], [`Dataset::check_partition`]);
//!   the paper's instance assembly
//!   ([`Dataset::assemble_instances`]: one sample of the instance's class per view, or one whole
//!   multi-view capture when the samples are grouped into captures ([`Dataset::captures`]), plus a
//!   random initial view);
//! * loaders with typed errors that name the file and the line, byte offset or header field, and
//!   that never panic on any input: [`mfeat`] (embedded), [`mstar`] (Phoenix-header chips),
//!   [`coil`] (turntable PNG folders), [`table`] (a documented CSV layout); every reader and
//!   decompressor is capped ([`Limits`]: file bytes, decompressed bytes, declared pixel and sample
//!   counts, view and class counts), and the cap is named in the error; images are reduced to a
//!   working size as they are read (by default the longer side to 32 pixels,
//!   [`coil::CoilParams::max_side`]), and data of a single class are refused;
//! * small generated folders in every on-disk format ([`fixtures::write_folder`]), for tests of
//!   the loading path;
//! * synthetic stand-ins with the paper's structure ([`synthetic`]): MSTAR- and CVDOME-like
//!   vehicles (optionally with a best side per class and a latent shared by the views of one
//!   capture), audio-visual vehicles, and the 1-D three-class toy of Fig. 5 / Table 5;
//! * features fitted on training data only ([`features`]): scaling, PCA (faer), per-dimension
//!   quantizers ([`quantize`]: uniform `k`-bit, equal-frequency, or any list of bin edges);
//! * an MFCC front end for audio sensors ([`mfcc`]).
//!
//! # What it is not for
//! It is not a data-frame, image-processing or audio library: images are reduced to grey block
//! averages and SAR chips to cropped, pooled magnitudes, nothing more. It knows nothing about sensing
//! costs, budgets, beliefs or policies; those belong to the models built on top (a [`Sensor`] has a
//! name and a dimension, no cost). Everything is in memory.
//!
//! # Quick start
//! ```
//! use datasets::features::{Pipeline, PipelineParams};
//! use datasets::synthetic::{vehicles, VehicleParams};
//! use rand::SeedableRng;
//!
//! let mut rng = rand::rngs::StdRng::seed_from_u64(7);
//! let cfg = VehicleParams { samples_per_cell: 10, ..VehicleParams::mstar_like() }; // 10 classes, 12 views
//! let data = vehicles(&cfg.check()?, &mut rng)?;
//! // A test part and two validation folds of the training part, every (class, view) cell in each.
//! let parts = data.partition(0.3, 2, &mut rng)?;
//! let split = parts.split;
//! // The paper's vehicle observations: PCA to 20 dimensions, 8 levels, fitted on train only.
//! let pipeline = Pipeline::fit(&data, &split.train, &PipelineParams::paper_vehicles().check()?)?;
//! let encoded = pipeline.encode(&data)?;
//! let instances = data.assemble_instances(&split.test, 100, &mut rng)?;
//! let first = &instances[0];
//! // The symbol of feature 3 of sensor 0 seen from the initial view (the same every time).
//! let o = encoded.symbol(first, first.initial_view, 0, 3)?;
//! assert!(o < 8);
//! # Ok::<(), datasets::Error>(())
//! ```
//!
//! # Data sets: provenance and licences
//! | data | in this crate | provenance | licence |
//! |---|---|---|---|
//! | UCI Multiple Features ([`mfeat`]) | embedded (feature `mfeat`, gzip CSV, ~1.8 MB) | R.P.W. Duin, UCI ML Repository, DOI 10.24432/C5HC70; CSV form from the mvlearn 0.5.0 wheel (MIT); cite van Breukelen et al., Kybernetika 34(4):381-386, 1998 | CC BY 4.0 |
//! | five MSTAR chips ([`mstar::samples`]) | embedded (feature `mstar-samples`, ~660 kB) | MSTAR public release, DARPA/AFRL, collected by Sandia National Laboratories | unclassified public release |
//! | `gear.wav` ([`mfcc::GEAR_WAV`]) | embedded (feature `gear-wav`, ~100 kB) | Debian package `trigger-rally-data` | CC0 |
//! | full MSTAR (the paper's 10 classes) | not shipped: [`mstar::load_dir`] on the user's copy | DARPA/AFRL (Sensor Data Management System) | the publisher's terms |
//! | CVDOME | not shipped; [`synthetic::VehicleParams::cvdome_like`] mimics its structure | AFRL Civilian Vehicle Radar Data Domes | the publisher's terms |
//! | CMU Multi-PIE | not shipped; load users' exports with [`table`] | Carnegie Mellon University | the publisher's terms |
//! | COIL-20/100 | not shipped: [`coil::load_dir`] on the user's copy | Columbia University | the publisher's terms |
//!
//! The embedded files and their notes are in the crate's `data/` folder (`data/README.md`). Each
//! embedded data set is behind its own cargo feature, all on by default; without them the parsers
//! stay available for users' own files.
//!
//! # Determinism
//! All randomness (generators, splits, instance assembly) comes from a caller-supplied
//! `&mut R: rand::Rng`; the same seed gives the same data, split, instances and symbols.
#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub mod coil;
pub mod dataset;
pub mod error;
pub mod features;
pub mod fixtures;
mod limits;
pub mod mfcc;
pub mod mfeat;
pub mod mstar;
pub mod partition;
pub mod quantize;
pub mod synthetic;
pub mod table;

pub use dataset::{Dataset, Instance, Sample, Sensor, Split, view_bin, view_center_deg};
pub use error::{Error, Result};
pub use limits::Limits;
pub use partition::{Fold, Part, Partition};
