//! Validation folds by capture group.

pub use crate::rc::PenalizedModel;
use rand::{Rng, RngExt};
use std::collections::BTreeMap;

/// Validation folds of `part` by capture group: the groups of each class (in order of first
/// appearance) are shuffled with `rng` (Fisher-Yates) and dealt to the `folds` folds in turn. Returns
/// per fold `(held-out samples, the other folds' samples)`, each in the order of `part`.
pub(crate) fn group_folds<R: Rng + ?Sized>(
    samples: &[datasets::Sample],
    part: &[usize],
    folds: usize,
    rng: &mut R,
) -> Vec<(Vec<usize>, Vec<usize>)> {
    let mut groups: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
    for &i in part {
        let list = groups.entry(samples[i].class).or_default();
        if !list.contains(&samples[i].group) {
            list.push(samples[i].group);
        }
    }
    let mut fold_of = std::collections::HashMap::new();
    for list in groups.values_mut() {
        for i in (1..list.len()).rev() {
            list.swap(i, rng.random_range(0..=i));
        }
        for (j, &g) in list.iter().enumerate() {
            fold_of.insert(g, j % folds);
        }
    }
    (0..folds).map(|f| part.iter().partition(|&&i| fold_of[&samples[i].group] == f)).collect()
}
