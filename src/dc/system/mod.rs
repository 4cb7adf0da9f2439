//! The fitted classifier system of the POMDP-DC: channel and joint classifiers, symbolizers,
//! representatives and the fusion of eqs. (8)-(9).
//!
//! Its types and accessors are here; `fit` fits a system on training data, `scorers` holds the
//! classifiers and the symbol a classifier gives a vector, and `fusion` the observations of groups
//! of channels and the fused scores.

use super::*;
use crate::Result;
use discriminative::argmax;
use smallvec::SmallVec;
use std::collections::BTreeMap;
use std::fmt;

mod fit;
mod fusion;
mod scorers;

pub use scorers::*;

/// The margin of the winning class over the runner-up.
pub(super) fn top_margin(s: &[f64]) -> f64 {
    let top = argmax(s);
    let second = s.iter().enumerate().filter(|&(c, _)| c != top).map(|(_, &v)| v).fold(f64::NEG_INFINITY, f64::max);
    if second.is_finite() { s[top] - second } else { 0.0 }
}

/// The fusion rule of the external classifiers (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fusion {
    /// Eq. (8): the sum of the channels' scores.
    Sum,
    /// Eq. (9) for each action's group of channels (its joint classifier), summed over actions.
    PerAction,
    /// The multi-view SVM: joint classifiers of every pair of channels read, summed.
    Pairs,
}

/// Settings of a [`DcSystem`].
#[derive(Debug, Clone, PartialEq)]
pub struct SystemParams {
    /// The classifier of each channel and joint group.
    pub scorer: ScorerKind,
    /// How channels are turned into symbols.
    pub symbols: SymbolSpec,
    /// The fusion rule.
    pub fusion: Fusion,
    /// Groups of channels (sorted channel indices, at least two) that get a joint classifier. With
    /// [`Fusion::Pairs`] every pair is added.
    pub joint_groups: Vec<Vec<usize>>,
    /// When set, every joint group also gets the symbols of [`MetaSymbols::JointClassifier`]: its
    /// joint classifier's decision and margin in this many equal-frequency bins, with cross-fitted
    /// statistics. `None` fits the tuple form only.
    pub joint_symbol_bins: Option<usize>,
}

/// What the observation of a meta-observation (an observe action of several channels) is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MetaSymbols {
    /// The tuple of its channels' own symbols (row-major index): the joint histogram of the tuple
    /// sees the channels' decisions only, not what their features say together.
    #[default]
    Tuple,
    /// The symbol of the group's joint classifier (trained on the concatenated features of its
    /// channels): its decision and quantized margin, `decision · B + margin bin`
    /// ([`SystemParams::joint_symbol_bins`] = B). Needs [`Fusion::PerAction`], whose score of the
    /// action is that classifier's (eq. (9)).
    JointClassifier,
}

/// The joint-classifier symbols of one joint group ([`MetaSymbols::JointClassifier`]): the same
/// statistics as a channel's, on the concatenated vectors of the training instances.
#[derive(Debug, Clone)]
pub(crate) struct JointSymbols {
    pub(crate) symbolizer: Symbolizer,
    /// `[symbol]` representative concatenated vectors.
    pub(crate) reps: Vec<Vec<f64>>,
    /// `[symbol][class]` scores of the representatives.
    pub(crate) table: Vec<f64>,
    /// `[symbol][true class][class]` expected cross-fitted scores.
    pub(crate) cond: Vec<f64>,
    /// `(class, cross-fitted symbol)` of every training instance.
    pub(crate) train: Vec<(usize, u16)>,
}

/// The external classifiers of a POMDP-DC and everything derived from them: per channel its
/// classifier, symbolizer, representatives and score table, and the joint classifiers of groups.
/// Fitted on training data only.
#[derive(Clone)]
pub struct DcSystem {
    pub(crate) n_classes: usize,
    pub(crate) channels: Vec<Channel>,
    pub(crate) fusion: Fusion,
    pub(crate) symbolizers: Vec<Symbolizer>,
    pub(crate) single: Vec<SharedScorer>,
    /// The joint groups (sorted channel indices) and their slot in the `joint*` vectors.
    pub(crate) joint_slot: BTreeMap<Vec<usize>, usize>,
    /// `[k * n + l]` for channels `k < l`: the slot of the pair's joint classifier, if any.
    pub(crate) pair_slot: Vec<Option<usize>>,
    /// Per joint slot: the classifier.
    pub(crate) joint: Vec<SharedScorer>,
    /// Per channel: `[symbol][class]` scores of the representatives.
    pub(crate) single_table: Vec<Vec<f64>>,
    /// Per joint slot: `[tuple][class]` scores of the concatenated representatives.
    pub(crate) joint_table: Vec<Vec<f64>>,
    /// Per channel: `[symbol]` representative vectors.
    pub(crate) reps: Vec<Vec<Vec<f64>>>,
    /// Per channel: the cross-fitted symbol of each training sample at its view.
    pub(crate) train_symbols: Vec<BTreeMap<usize, u16>>,
    /// Per channel: `[symbol][true class][class]` expected cross-fitted scores.
    pub(crate) cond_single: Vec<Vec<f64>>,
    /// Per joint slot: `[tuple][true class][class]` expected scores.
    pub(crate) cond_joint: Vec<Vec<f64>>,
    /// Per joint slot: its joint-classifier symbols, when [`SystemParams::joint_symbol_bins`] is set.
    pub(crate) joint_symbols: Vec<Option<JointSymbols>>,
}

/// Pseudo-counts shrinking the class-conditional expected scores towards the representatives'.
pub(crate) const SHRINK: f64 = 2.0;

/// Folds of the cross-fitted training symbols.
pub(crate) const FOLDS: usize = 5;

/// Folds of the cross-fitted joint-classifier symbols (at most [`FOLDS`]): a joint classifier is
/// trained on many more rows than a channel's, and three folds keep each fold's classifier on two
/// thirds of them at three fits per group.
pub(crate) const JOINT_FOLDS: usize = 3;

impl fmt::Debug for DcSystem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("DcSystem")
            .field("n_classes", &self.n_classes)
            .field("channels", &self.channels)
            .field("fusion", &self.fusion)
            .field("symbolizers", &self.symbolizers)
            .field("joint_groups", &self.joint_slot.keys().collect::<Vec<_>>())
            .finish()
    }
}

/// Row-major index of a tuple of symbols with the given numbers of levels.
pub(crate) fn tuple_index(levels: &[usize], symbols: &[u16]) -> usize {
    levels.iter().zip(symbols).fold(0, |acc, (&l, &o)| acc * l + o as usize)
}

/// The symbols of a tuple index (inverse of [`tuple_index`]).
pub(crate) fn tuple_symbols(levels: &[usize], mut index: usize) -> SmallVec<[u16; 4]> {
    let mut out: SmallVec<[u16; 4]> = SmallVec::from_elem(0, levels.len());
    for (i, &l) in levels.iter().enumerate().rev() {
        out[i] = (index % l) as u16;
        index /= l;
    }
    out
}

/// The largest number of tuples an action's observation space may have.
pub const MAX_TUPLES: usize = 1 << 16;

impl DcSystem {
    /// The cross-fitted symbol of training sample `sample` on channel `k` (see [`DcSystem::fit`]), if
    /// it is a training sample at the channel's view.
    pub fn train_symbol(&self, k: usize, sample: usize) -> Option<u16> {
        self.train_symbols.get(k).and_then(|m| m.get(&sample)).copied()
    }

    /// The number of classes.
    pub fn n_classes(&self) -> usize {
        self.n_classes
    }
    /// The channels.
    pub fn channels(&self) -> &[Channel] {
        &self.channels
    }
    /// The fusion rule.
    pub fn fusion(&self) -> Fusion {
        self.fusion
    }
    /// The symbolizer of channel `k`.
    pub fn symbolizer(&self, k: usize) -> &Symbolizer {
        &self.symbolizers[k]
    }
    /// The classifier of channel `k`.
    pub fn scorer(&self, k: usize) -> &SharedScorer {
        &self.single[k]
    }
    /// The joint classifier of a sorted group of channels, if trained.
    pub fn joint_scorer(&self, group: &[usize]) -> Option<&SharedScorer> {
        self.joint_slot.get(group).map(|&i| &self.joint[i])
    }
    /// The representative vector of symbol `o` of channel `k`.
    pub fn representative(&self, k: usize, o: usize) -> &[f64] {
        &self.reps[k][o]
    }

    /// The symbol of vector `x` read on channel `k`.
    ///
    /// # Errors
    /// [`crate::Error::InvalidInput`] for a vector of the wrong length or with non-finite values.
    pub fn symbol(&self, k: usize, x: &[f64]) -> Result<u16> {
        symbol_of(&self.symbolizers[k], self.single[k].as_ref(), x)
    }

    pub(crate) fn levels(&self, group: &[usize]) -> SmallVec<[usize; 4]> {
        group.iter().map(|&k| self.symbolizers[k].levels()).collect()
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use datasets::{Dataset, Instance};
    use std::sync::Arc;

    /// Two classes, one view, two one-feature channels that share a nuisance `u` (as the feature
    /// sets of one digit share its writing): channel 0 reads `u`, channel 1 reads `u ± 0.5` (+ for
    /// class 1) with a small jitter. Neither channel alone, nor any coarse quantization of the two,
    /// tells the classes apart well; the difference of the two, which a joint linear classifier
    /// learns, separates them. Returns the data, one training instance per sample, and the system
    /// (PerAction fusion, a joint classifier of the pair with joint-classifier symbols).
    pub(crate) fn shared_nuisance() -> (Arc<Dataset>, Vec<usize>, Vec<Instance>, Arc<DcSystem>) {
        shared_nuisance_with(Fusion::PerAction, Some(2))
    }

    /// [`shared_nuisance`] with another fusion rule or joint-symbol setting.
    pub(crate) fn shared_nuisance_with(
        fusion: Fusion,
        joint_symbol_bins: Option<usize>,
    ) -> (Arc<Dataset>, Vec<usize>, Vec<Instance>, Arc<DcSystem>) {
        let n = 120;
        let mut samples = Vec::new();
        for class in 0..2 {
            for i in 0..n {
                let u = ((i * 37) % n) as f64 / n as f64 * 8.0 - 4.0;
                let jitter = (((i * 13) % 7) as f64 - 3.0) * 0.02;
                let x_b = u + if class == 1 { 0.5 } else { -0.5 } + jitter;
                samples.push(datasets::Sample { class, view: 0, features: vec![vec![u, x_b]], group: i });
            }
        }
        let data =
            Dataset::new("nuisance", vec!["a".into(), "b".into()], 1, vec![datasets::Sensor::new("s", 2)], samples)
                .unwrap();
        let train: Vec<usize> = (0..data.len()).collect();
        let instances: Vec<Instance> = data
            .samples()
            .iter()
            .enumerate()
            .map(|(i, s)| Instance { class: s.class, initial_view: 0, samples: vec![i] })
            .collect();
        let channels =
            (0..2).map(|f| Channel { name: format!("f{f}"), view: 0, sensor: 0, features: vec![f] }).collect();
        let settings = SystemParams {
            scorer: crate::experiments::svm(),
            symbols: SymbolSpec::Decision { margin_bins: 2 },
            fusion,
            joint_groups: vec![vec![0, 1]],
            joint_symbol_bins,
        };
        let mut r = <rand::rngs::StdRng as rand::SeedableRng>::seed_from_u64(3);
        let sys = DcSystem::fit(&data, &train, &instances, channels, &settings, &mut r).unwrap();
        (Arc::new(data), train, instances, Arc::new(sys))
    }

    #[test]
    fn joint_symbols_leave_the_joint_classifier_as_without() {
        let (data, train, instances, sys) = shared_nuisance();
        let plain = shared_nuisance_with(Fusion::PerAction, None).3;
        assert!(plain.joint_symbol(&[0, 1], &[0.0, 0.5]).is_err());
        assert_eq!(plain.observations(&[0, 1], MetaSymbols::JointClassifier), 16);
        for x in [[0.0, 0.5], [1.0, 0.4], [-2.0, -2.6]] {
            let (a, b) = (sys.joint[0].score_vec(&x).unwrap(), plain.joint[0].score_vec(&x).unwrap());
            assert_eq!(a, b);
        }
        // Two classes, two margin bins: four joint symbols, each training instance counted once.
        assert_eq!(sys.observations(&[0, 1], MetaSymbols::JointClassifier), 4);
        assert_eq!(sys.observations(&[0, 1], MetaSymbols::Tuple), 16);
        let js = sys.joint_symbols_of(&[0, 1]).unwrap();
        let (pairs, levels, reps) = (&js.train, js.symbolizer.levels(), &js.reps);
        assert_eq!((pairs.len(), levels, reps.len()), (instances.len(), 4, 4));
        assert!(reps.iter().all(|r| r.len() == 2));
        // The joint classifier learned the difference of the channels.
        let right = instances
            .iter()
            .filter(|inst| {
                let x = data.samples()[inst.samples[0]].features[0].clone();
                sys.joint_symbol(&[0, 1], &x).unwrap() as usize / 2 == inst.class
            })
            .count();
        assert!(right as f64 >= 0.95 * instances.len() as f64, "{right} of {}", instances.len());
        let settings = SystemParams {
            scorer: crate::experiments::svm(),
            symbols: SymbolSpec::Decision { margin_bins: 2 },
            fusion: Fusion::PerAction,
            joint_groups: vec![vec![0, 1]],
            joint_symbol_bins: Some(0),
        };
        let mut r = <rand::rngs::StdRng as rand::SeedableRng>::seed_from_u64(3);
        assert!(DcSystem::fit(&data, &train, &instances, sys.channels.clone(), &settings, &mut r).is_err());
    }
}
