//! The named random streams of a run.
//!
//! Every use of randomness in the experiments draws from its own stream of the run's seed, named
//! here, so that no two uses share numbers by accident and adding a use never shifts another's
//! draws. Streams are [`pomdp_core::rng::StreamRng`] generators (a fixed algorithm, portable across
//! platforms and `rand` versions), seeded by [`pomdp_core::rng::derive_seed`] from the run's seed and
//! the stream's fixed index.

use pomdp_core::rng::StreamRng;

/// A named stream of a run's randomness.
///
/// The indices are fixed and distinct ([`Stream::index`]); a new use gets a new variant.
///
/// ```
/// use activerec::common::{Stream, stream};
/// use rand::RngExt;
/// let a: u64 = stream(7, Stream::VehicleData).random();
/// assert_eq!(a, stream(7, Stream::VehicleData).random::<u64>());
/// assert_ne!(a, stream(7, Stream::DcVehicleData).random::<u64>());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Stream {
    /// Tables 2-3: generating the vehicles.
    VehicleData,
    /// Tables 2-3: the train/test split and the test and tuning instances.
    VehicleSplit,
    /// Tables 2-5 and the sweep: the validation folds of the training part.
    ValidationFolds,
    /// Table 4: generating the audio-visual vehicles.
    AudioVisualData,
    /// Table 4: the split and the instances.
    AudioVisualSplit,
    /// Table 5: generating the 1-D toy.
    ToyData,
    /// Table 5: the split and the instances.
    ToySplit,
    /// The budget sweep: its data, split and instances.
    Sweep,
    /// Table 6 and the figures: generating the MSTAR-like vehicles of the POMDP-DC.
    DcVehicleData,
    /// Table 7: generating the 13-view set.
    DcManyViewsData,
    /// POMDP-DC: preparing a data set (split, PCA, instances), by data set.
    DcPrepare(u8),
    /// POMDP-DC: validation folds of a data set's training part, by data set.
    DcFolds(u8),
    /// POMDP-DC: fitting a system (classifiers and symbolizers), by use.
    DcSystem(u8),
    /// POMDP-DC: rows' own draws (the static baselines' sampling), by table.
    DcRows(u8),
}

impl Stream {
    /// The stream's fixed index (distinct for distinct streams).
    pub fn index(self) -> u64 {
        match self {
            Stream::VehicleData => 1,
            Stream::VehicleSplit => 2,
            Stream::ValidationFolds => 3,
            Stream::AudioVisualData => 4,
            Stream::AudioVisualSplit => 5,
            Stream::ToyData => 6,
            Stream::ToySplit => 7,
            Stream::Sweep => 8,
            Stream::DcVehicleData => 9,
            Stream::DcManyViewsData => 10,
            Stream::DcPrepare(k) => 0x100 | k as u64,
            Stream::DcFolds(k) => 0x200 | k as u64,
            Stream::DcSystem(k) => 0x300 | k as u64,
            Stream::DcRows(k) => 0x400 | k as u64,
        }
    }
}

/// The generator of stream `which` of the run seeded by `seed`.
pub fn stream(seed: u64, which: Stream) -> StreamRng {
    pomdp_core::rng::stream(seed, which.index())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indices_are_distinct() {
        let mut all = vec![
            Stream::VehicleData,
            Stream::VehicleSplit,
            Stream::ValidationFolds,
            Stream::AudioVisualData,
            Stream::AudioVisualSplit,
            Stream::ToyData,
            Stream::ToySplit,
            Stream::Sweep,
            Stream::DcVehicleData,
            Stream::DcManyViewsData,
        ];
        for k in [0u8, 1, 7, 255] {
            all.extend([Stream::DcPrepare(k), Stream::DcFolds(k), Stream::DcSystem(k), Stream::DcRows(k)]);
        }
        let mut idx: Vec<u64> = all.iter().map(|s| s.index()).collect();
        idx.sort_unstable();
        let n = idx.len();
        idx.dedup();
        assert_eq!(idx.len(), n);
    }
}
