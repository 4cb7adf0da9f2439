//! Channels (what one reading acquires), the kinds of classifier a channel gets, and symbolizers.

use crate::{Error, Result};
use datasets::quantize::Quantizer;
use datasets::{Dataset, Instance};
use discriminative::{Scorer, TrainParams};
use std::sync::Arc;

/// A classifier shared between the model, the world and the baselines.
pub type SharedScorer = Arc<dyn Scorer + Send + Sync>;

/// What one reading acquires: features `features` of sensor `sensor` seen from view `view`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Channel {
    /// A label for tables (`"view 3"`, `"pca2"`).
    pub name: String,
    /// The view.
    pub view: usize,
    /// The sensor.
    pub sensor: usize,
    /// The feature indices within the sensor, in order.
    pub features: Vec<usize>,
}

impl Channel {
    /// Every feature of `sensor` at `view`.
    ///
    /// # Errors
    /// [`Error::InvalidInput`] for a view or sensor the data set lacks.
    pub fn whole(data: &Dataset, view: usize, sensor: usize, name: impl Into<String>) -> Result<Self> {
        let dim = check_channel_place(data, view, sensor)?;
        Ok(Channel { name: name.into(), view, sensor, features: (0..dim).collect() })
    }

    /// The channel's feature vector in sample `sample` of `data`.
    pub(crate) fn read(&self, data: &Dataset, sample: usize) -> Vec<f64> {
        let f = &data.samples()[sample].features[self.sensor];
        self.features.iter().map(|&i| f[i]).collect()
    }

    /// The channel's vector in an instance (the sample of the instance at the channel's view).
    pub(crate) fn read_instance(&self, data: &Dataset, inst: &Instance) -> Vec<f64> {
        self.read(data, inst.samples[self.view])
    }
}

pub(crate) fn check_channel_place(data: &Dataset, view: usize, sensor: usize) -> Result<usize> {
    if view >= data.n_views() {
        return Err(Error::input("channels", format!("view {view} of a {}-view data set", data.n_views())));
    }
    data.sensors()
        .get(sensor)
        .map(|s| s.dim)
        .ok_or_else(|| Error::input("channels", format!("sensor {sensor} of {}", data.n_sensors())))
}

/// The classifier trained for each channel (and each joint group).
#[derive(Debug, Clone, PartialEq)]
pub enum ScorerKind {
    /// A linear classifier (SVM or logistic regression) from the `discriminative` crate.
    Linear(TrainParams),
    /// Naive Bayes over per-feature uniform quantizers of `bits` bits with additive smoothing
    /// (eq. (7)): the score of class `c` is `Σ_f log p(q_f(x_f) | c)`.
    NaiveBayes {
        /// Bits of each feature's quantizer.
        bits: u32,
        /// Additive smoothing of the histograms.
        smoothing: f64,
    },
}

/// How a channel's vector becomes a symbol (settings).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SymbolSpec {
    /// A uniform quantizer of `bits` bits over the training range; only for one-feature channels.
    Scalar {
        /// Bits of the quantizer.
        bits: u32,
    },
    /// The channel classifier's decision and its margin quantized into `margin_bins` equal-frequency
    /// bins (on the training vectors): `C · margin_bins` symbols.
    Decision {
        /// Margin bins per decided class.
        margin_bins: usize,
    },
}

/// How a channel's vector becomes a symbol (fitted).
#[derive(Debug, Clone, PartialEq)]
pub enum Symbolizer {
    /// A scalar quantizer of the channel's single feature.
    Scalar(Quantizer),
    /// The channel classifier's decision and a margin bin.
    Decision {
        /// Inner edges of the margin bins.
        margin_edges: Vec<f64>,
        /// The number of classes.
        n_classes: usize,
    },
}

impl Symbolizer {
    /// The number of symbols.
    pub fn levels(&self) -> usize {
        match self {
            Symbolizer::Scalar(q) => q.levels(),
            Symbolizer::Decision { margin_edges, n_classes } => n_classes * (margin_edges.len() + 1),
        }
    }
}
