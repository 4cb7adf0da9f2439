//! Stratified train/test splits and validation folds that keep every (class, view) cell in every
//! part, with an up-front check of the samples each cell needs.
//!
//! # Units and strata
//! A part never splits a [`crate::Sample::group`]: groups are the units dealt to the parts (one
//! sample each for the loaders and most generators; one whole capture for capture data). Every
//! group is filed under its *stratum*, the set of (class, view) cells its samples occupy: a single
//! cell for a one-sample group, every view of its class for a complete capture. Within each
//! stratum the groups are shuffled with the caller's RNG and dealt to the parts, so a stratum of
//! `n` groups reaches `min(n, parts)` parts.
//!
//! # What a cell needs
//! The *support* of a (class, view) cell is the size of the largest stratum covering it (for
//! one-sample groups, the number of samples in the cell). A split into a test and a training part
//! that must also yield `k` validation folds needs a support of `1 + k` in every cell (`2` without
//! folds); `k` folds of a part need `k`. [`Dataset::check_partition`] and
//! [`Dataset::check_folds`] verify this before anything is drawn, so whether a partition exists
//! never depends on the seed, and the first cell short of it (in class-major order) is reported as
//! [`Error::TooFewInCell`], naming the class by its name, the view bin, the part that would get
//! nothing and what to change.
//!
//! # Dealing
//! [`Dataset::stratified_split`] puts `round(test_fraction * n)` groups of each stratum of `n` in
//! the test part, clamped so that at least one goes to test and at least `max(k, 1)` stay in
//! training. [`Dataset::stratified_folds`] deals each stratum's shuffled groups to the folds in
//! turn, continuing from the fold where the previous stratum stopped (one round-robin over all
//! groups), so the folds' numbers of groups differ by at most one and every fold holds every cell
//! of every stratum of at least `k` groups. Strata are visited in the order of their cell sets, so the result depends only on
//! the data, the part, the parameters and the RNG.

use std::collections::{BTreeMap, HashMap};
use std::fmt;

use rand::Rng;

use crate::dataset::{Dataset, Split, shuffle};
use crate::error::{Error, Result};

/// A part of a stratified partition, as named in [`Error::TooFewInCell`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Part {
    /// The test part of a train/test split.
    Test,
    /// The training part of a train/test split.
    Train,
    /// The held-out part of validation fold `index` (0-based) of `of` folds.
    Fold {
        /// The fold, 0-based.
        index: usize,
        /// The number of folds.
        of: usize,
    },
}

impl fmt::Display for Part {
    /// `the test part`, `the training part`, `validation fold 2 of 3` (1-based).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Part::Test => write!(f, "the test part"),
            Part::Train => write!(f, "the training part"),
            Part::Fold { index, of } => write!(f, "validation fold {} of {of}", index + 1),
        }
    }
}

/// One validation fold of a part: the samples held out (`valid`) and the others (`fit`), each in
/// the order of the part they come from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Fold {
    /// The held-out samples, to validate on.
    pub valid: Vec<usize>,
    /// The samples of the other folds, to fit on.
    pub fit: Vec<usize>,
}

/// A stratified train/test split and validation folds of its training part.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Partition {
    /// The train/test split (sorted indices).
    pub split: Split,
    /// The validation folds of `split.train` (empty when none were asked for).
    pub folds: Vec<Fold>,
}

/// One stratum: its (class, view) cells and its groups, each the positions in the part of its
/// samples.
type Stratum = (Vec<(usize, usize)>, Vec<Vec<usize>>);

/// The strata of a part, in cell-set order.
struct Strata {
    strata: Vec<Stratum>,
    /// Whether some group holds more than one sample (the units are then captures).
    captures: bool,
}

impl Dataset {
    /// Checks, before anything is drawn, that [`Dataset::stratified_split`] with `folds`
    /// validation folds (0 for none) can put every (class, view) cell in the test part, the
    /// training part and every fold: each cell needs a support (module docs) of `1 + max(folds,
    /// 1)`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for `folds == 1`; [`Error::OneClass`] for a data set of one
    /// class; [`Error::TooFewInCell`] for the first cell (class-major) short of samples, naming
    /// the class, the view bin, the part that would get none and the remedy.
    ///
    /// ```
    /// use rand::SeedableRng;
    /// use datasets::synthetic::{vehicles, VehicleParams};
    /// let cfg = VehicleParams { samples_per_cell: 3, ..VehicleParams::cvdome_like() };
    /// let d = vehicles(&cfg.check()?, &mut rand::rngs::StdRng::seed_from_u64(0))?;
    /// assert!(d.check_partition(2).is_ok()); // 3 = 1 test + 2 folds
    /// let err = d.check_partition(3).unwrap_err();
    /// assert!(matches!(err, datasets::Error::TooFewInCell { have: 3, needed: 4, view: 0, .. }));
    /// assert!(err.to_string().contains("validation fold 3 of 3"), "{err}");
    /// # Ok::<(), datasets::Error>(())
    /// ```
    pub fn check_partition(&self, folds: usize) -> Result<()> {
        check_fold_count(folds, true)?;
        self.refuse_one_class()?;
        let all: Vec<usize> = (0..self.len()).collect();
        let strata = self.strata(&all)?;
        self.check_support(&strata, true, folds)
    }

    /// Checks, before anything is drawn, that [`Dataset::stratified_folds`] can put every
    /// (class, view) cell in every one of `folds` folds of `part`: each cell needs a support
    /// (module docs) of `folds` within `part`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for fewer than two folds; [`Error::OutOfRange`] for an index of
    /// `part` out of range; [`Error::OneClass`] for a data set of one class;
    /// [`Error::TooFewInCell`] as [`Dataset::check_partition`].
    ///
    /// ```
    /// use rand::SeedableRng;
    /// let d = datasets::synthetic::toy_1d(&datasets::synthetic::Toy1dParams::default().check()?, &mut rand::rngs::StdRng::seed_from_u64(0))?;
    /// let two_of_each: Vec<usize> = vec![0, 1, 200, 201, 400, 401];
    /// assert!(d.check_folds(&two_of_each, 2).is_ok());
    /// let err = d.check_folds(&two_of_each, 3).unwrap_err();
    /// assert!(err.to_string().contains("validation fold 3 of 3"), "{err}");
    /// # Ok::<(), datasets::Error>(())
    /// ```
    pub fn check_folds(&self, part: &[usize], folds: usize) -> Result<()> {
        check_fold_count(folds, false)?;
        self.refuse_one_class()?;
        let strata = self.strata(part)?;
        self.check_support(&strata, false, folds)
    }

    /// A seeded train/test split stratified per stratum (module docs: per (class, view) cell for
    /// one-sample groups) that leaves enough of every cell in the training part for `folds`
    /// validation folds (0 for none), after [`Dataset::check_partition`]: every (class, view) cell
    /// is in both parts, and in every fold of [`Dataset::stratified_folds`] on the training part.
    /// Index lists are sorted.
    ///
    /// Unlike [`Dataset::split`], a cell too small for the parts is an error, not a cell missing
    /// from the test part.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if `test_fraction` is not in `(0, 1)`; the errors of
    /// [`Dataset::check_partition`].
    ///
    /// ```
    /// use rand::SeedableRng;
    /// let d = datasets::synthetic::toy_1d(&datasets::synthetic::Toy1dParams::default().check()?, &mut rand::rngs::StdRng::seed_from_u64(1))?;
    /// let split = d.stratified_split(0.3, 2, &mut rand::rngs::StdRng::seed_from_u64(2))?;
    /// assert_eq!(split.train.len() + split.test.len(), d.len());
    /// assert_eq!(d.cell_counts(&split.test)?, vec![vec![60], vec![60], vec![60]]);
    /// # Ok::<(), datasets::Error>(())
    /// ```
    pub fn stratified_split<R: Rng + ?Sized>(&self, test_fraction: f64, folds: usize, rng: &mut R) -> Result<Split> {
        if !(test_fraction > 0.0 && test_fraction < 1.0) {
            return Err(Error::param("test_fraction", format!("must lie in (0, 1), got {test_fraction}")));
        }
        check_fold_count(folds, true)?;
        self.refuse_one_class()?;
        let all: Vec<usize> = (0..self.len()).collect();
        let mut strata = self.strata(&all)?;
        self.check_support(&strata, true, folds)?;
        let reserve = folds.max(1);
        let (mut train, mut test) = (Vec::new(), Vec::new());
        for (_, groups) in &mut strata.strata {
            shuffle(groups, rng);
            let n = groups.len();
            let wanted = (test_fraction * n as f64).round() as usize;
            let t = if n > reserve {
                wanted.clamp(1, n - reserve)
            } else if n >= 2 {
                // A stratum too small for the folds (its cells are supported by a larger one).
                wanted.clamp(1, n - 1)
            } else {
                0
            };
            for (j, g) in groups.iter().enumerate() {
                if j < t { test.extend_from_slice(g) } else { train.extend_from_slice(g) }
            }
        }
        train.sort_unstable();
        test.sort_unstable();
        Ok(Split { train, test })
    }

    /// `folds` seeded validation folds of `part`, stratified per stratum (module docs), after
    /// [`Dataset::check_folds`]: every (class, view) cell present in `part` with enough support
    /// is in the held-out part of every fold and (with `folds >= 2`) in every fit part. Fold `f`
    /// holds out the groups dealt to it; both lists keep the order of `part`.
    ///
    /// # Errors
    /// As [`Dataset::check_folds`].
    ///
    /// ```
    /// use rand::SeedableRng;
    /// let d = datasets::synthetic::toy_1d(&datasets::synthetic::Toy1dParams::default().check()?, &mut rand::rngs::StdRng::seed_from_u64(1))?;
    /// let mut rng = rand::rngs::StdRng::seed_from_u64(2);
    /// let split = d.stratified_split(0.3, 3, &mut rng)?;
    /// let folds = d.stratified_folds(&split.train, 3, &mut rng)?;
    /// for f in &folds {
    ///     assert_eq!(f.valid.len() + f.fit.len(), split.train.len());
    ///     assert!(d.cell_counts(&f.valid)?.iter().flatten().all(|&n| n >= 46));
    /// }
    /// # Ok::<(), datasets::Error>(())
    /// ```
    pub fn stratified_folds<R: Rng + ?Sized>(&self, part: &[usize], folds: usize, rng: &mut R) -> Result<Vec<Fold>> {
        check_fold_count(folds, false)?;
        self.refuse_one_class()?;
        let mut strata = self.strata(part)?;
        self.check_support(&strata, false, folds)?;
        let mut fold_of = vec![0usize; part.len()];
        let mut next = 0;
        for (_, groups) in &mut strata.strata {
            shuffle(groups, rng);
            for g in groups.iter() {
                for &pos in g {
                    fold_of[pos] = next;
                }
                next = (next + 1) % folds;
            }
        }
        Ok((0..folds)
            .map(|f| {
                let (valid, fit) = part.iter().zip(&fold_of).partition::<Vec<_>, _>(|&(_, &k)| k == f);
                Fold {
                    valid: valid.into_iter().map(|(&i, _)| i).collect(),
                    fit: fit.into_iter().map(|(&i, _)| i).collect(),
                }
            })
            .collect())
    }

    /// [`Dataset::stratified_split`] and then, when `folds >= 2`, [`Dataset::stratified_folds`] of
    /// its training part, from one RNG in that order: every (class, view) cell is in the test part,
    /// the training part, and the held-out and fit parts of every fold.
    ///
    /// # Errors
    /// As [`Dataset::stratified_split`].
    ///
    /// ```
    /// use rand::SeedableRng;
    /// use datasets::synthetic::{vehicles, VehicleParams};
    /// let cfg = VehicleParams { samples_per_cell: 4, ..VehicleParams::mstar_like() };
    /// let d = vehicles(&cfg.check()?, &mut rand::rngs::StdRng::seed_from_u64(0))?;
    /// let p = d.partition(0.3, 3, &mut rand::rngs::StdRng::seed_from_u64(1))?;
    /// assert_eq!(p.folds.len(), 3);
    /// for part in [&p.split.test, &p.split.train].into_iter().chain(p.folds.iter().map(|f| &f.valid)) {
    ///     assert!(d.cell_counts(part)?.iter().flatten().all(|&n| n >= 1));
    /// }
    /// # Ok::<(), datasets::Error>(())
    /// ```
    pub fn partition<R: Rng + ?Sized>(&self, test_fraction: f64, folds: usize, rng: &mut R) -> Result<Partition> {
        let split = self.stratified_split(test_fraction, folds, rng)?;
        let folds = if folds >= 2 { self.stratified_folds(&split.train, folds, rng)? } else { Vec::new() };
        Ok(Partition { split, folds })
    }

    fn refuse_one_class(&self) -> Result<()> {
        if self.n_classes() < 2 {
            return Err(Error::OneClass {
                part: format!("the data set `{}`", self.name()),
                class_name: self.class_names()[0].clone(),
                n_samples: self.len(),
            });
        }
        Ok(())
    }

    /// The strata of `part` (module docs), with groups in order of first appearance.
    fn strata(&self, part: &[usize]) -> Result<Strata> {
        let samples = self.samples();
        let mut pos_of_group: HashMap<usize, usize> = HashMap::new();
        let mut groups: Vec<Vec<usize>> = Vec::new();
        for (pos, &i) in part.iter().enumerate() {
            let s = samples.get(i).ok_or_else(|| Error::out_of_range("sample", i, samples.len()))?;
            let g = *pos_of_group.entry(s.group).or_insert_with(|| {
                groups.push(Vec::new());
                groups.len() - 1
            });
            groups[g].push(pos);
        }
        let captures = groups.iter().any(|g| g.len() > 1);
        let mut by_key: BTreeMap<Vec<(usize, usize)>, Vec<Vec<usize>>> = BTreeMap::new();
        for g in groups {
            let mut key: Vec<(usize, usize)> =
                g.iter().map(|&p| (samples[part[p]].class, samples[part[p]].view)).collect();
            key.sort_unstable();
            key.dedup();
            by_key.entry(key).or_default().push(g);
        }
        Ok(Strata { strata: by_key.into_iter().collect(), captures })
    }

    /// The first cell (class-major) whose support is below what `folds` folds (plus a test part
    /// when `test`) need.
    fn check_support(&self, strata: &Strata, test: bool, folds: usize) -> Result<()> {
        let mut support: HashMap<(usize, usize), usize> = HashMap::new();
        for (key, groups) in &strata.strata {
            for &cell in key {
                let s = support.entry(cell).or_insert(0);
                *s = (*s).max(groups.len());
            }
        }
        let needed = usize::from(test) + if test { folds.max(1) } else { folds };
        // Every cell scanned before the first absent one is present, so the scan takes at most
        // `support.len() + 1` steps, whatever the number of view bins.
        for class in 0..self.n_classes() {
            for view in 0..self.n_views() {
                let have = support.get(&(class, view)).copied().unwrap_or(0);
                if have < needed {
                    return Err(self.too_few(class, view, have, needed, test, folds, strata.captures));
                }
            }
        }
        Ok(())
    }

    #[allow(clippy::too_many_arguments)]
    fn too_few(
        &self,
        class: usize,
        view: usize,
        have: usize,
        needed: usize,
        test: bool,
        folds: usize,
        captures: bool,
    ) -> Error {
        // Parts are dealt test first, then fold 1, fold 2, ...: the first one left without a unit.
        let part = match (test, folds) {
            (true, _) if have == 0 => Part::Test,
            (true, _) if have == 1 => Part::Train,
            (true, 0) => Part::Train,
            (true, k) => Part::Fold { index: have - 1, of: k },
            (false, k) => Part::Fold { index: have, of: k },
        };
        Error::TooFewInCell {
            class,
            class_name: self.class_names()[class].clone(),
            view,
            n_views: self.n_views(),
            have,
            needed,
            test,
            folds,
            captures,
            part,
        }
    }
}

/// The parts a partition asks for, as [`Error::TooFewInCell`] names them.
pub(crate) fn needs_text(test: bool, folds: usize) -> String {
    match (test, folds) {
        (true, 0) => "test and training parts".to_string(),
        (true, k) => format!("test part and {k} validation folds"),
        (false, k) => format!("{k} validation folds"),
    }
}

/// What to change when a cell of support `have` is short, as [`Error::TooFewInCell`] says it.
pub(crate) fn remedy_text(have: usize, test: bool, folds: usize) -> String {
    let for_folds = have.saturating_sub(usize::from(test));
    if have == 0 {
        "no sample of this class falls in this view bin: use fewer view bins (`--views`) or add samples of this \
         class at these angles"
            .to_string()
    } else if folds >= 2 && for_folds >= 2 {
        format!(
            "use fewer view bins (`--views`, each bin then pools more poses), at most {for_folds} validation folds, \
             or more samples of this class at these angles"
        )
    } else if folds >= 2 && test && have >= 2 {
        "use fewer view bins (`--views`, each bin then pools more poses), no validation folds, or more samples of \
         this class at these angles"
            .to_string()
    } else {
        "use fewer view bins (`--views`, each bin then pools more poses) or more samples of this class at these \
         angles"
            .to_string()
    }
}

fn check_fold_count(folds: usize, zero_allowed: bool) -> Result<()> {
    if folds == 1 || (folds == 0 && !zero_allowed) {
        let allowed = if zero_allowed { "0 (no folds) or at least 2" } else { "at least 2" };
        return Err(Error::param("folds", format!("must be {allowed}, got {folds}")));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dataset::{Sample, Sensor};
    use proptest::prelude::*;
    use rand::SeedableRng;
    use rand::rngs::StdRng;

    /// `counts[(c * n_views + v) % counts.len()]` one-sample groups in cell (c, v), listed in a
    /// shuffled order.
    fn grid(n_classes: usize, n_views: usize, counts: &[usize], order: u64) -> Dataset {
        let mut samples = Vec::new();
        for c in 0..n_classes {
            for v in 0..n_views {
                for _ in 0..counts[(c * n_views + v) % counts.len()] {
                    let group = 3 * samples.len() + 1;
                    samples.push(Sample { class: c, view: v, features: vec![vec![group as f64]], group });
                }
            }
        }
        shuffle(&mut samples, &mut StdRng::seed_from_u64(order));
        let names = (0..n_classes).map(|c| format!("class{c}")).collect();
        Dataset::new("grid", names, n_views, vec![Sensor::new("x", 1)], samples).unwrap()
    }

    fn covers(d: &Dataset, part: &[usize]) -> bool {
        d.cell_counts(part).unwrap().iter().flatten().all(|&n| n >= 1)
    }

    proptest! {
        #[test]
        fn every_cell_is_in_every_part_when_each_cell_has_k_plus_one(
            n_classes in 2usize..5, n_views in 1usize..6, folds in 2usize..5,
            extra in prop::collection::vec(0usize..4, 1..7),
            frac in 0.05f64..0.95, order in any::<u64>(), seed in any::<u64>(),
        ) {
            let counts: Vec<usize> = extra.iter().map(|e| folds + 1 + e).collect();
            let d = grid(n_classes, n_views, &counts, order);
            prop_assert!(d.check_partition(folds).is_ok());
            let p = d.partition(frac, folds, &mut StdRng::seed_from_u64(seed)).unwrap();
            let mut all: Vec<usize> = p.split.train.iter().chain(&p.split.test).copied().collect();
            all.sort_unstable();
            prop_assert_eq!(all, (0..d.len()).collect::<Vec<_>>());
            prop_assert!(covers(&d, &p.split.train) && covers(&d, &p.split.test));
            prop_assert_eq!(p.folds.len(), folds);
            let mut held = Vec::new();
            for f in &p.folds {
                prop_assert!(covers(&d, &f.valid) && covers(&d, &f.fit));
                prop_assert_eq!(f.valid.len() + f.fit.len(), p.split.train.len());
                held.extend_from_slice(&f.valid);
            }
            held.sort_unstable();
            prop_assert_eq!(held, p.split.train.clone());
            // Instances can be assembled from every part.
            for part in [&p.split.test].into_iter().chain(p.folds.iter().map(|f| &f.valid)) {
                prop_assert!(d.assemble_instances(part, 3, &mut StdRng::seed_from_u64(seed)).is_ok());
            }
            // The same seed, the same partition.
            prop_assert_eq!(&p, &d.partition(frac, folds, &mut StdRng::seed_from_u64(seed)).unwrap());
        }

        #[test]
        fn a_cell_with_k_samples_is_refused_before_drawing(
            n_views in 1usize..5, folds in 2usize..5, short in 0usize..3, seed in any::<u64>(),
        ) {
            // Class 1 at the last view has `folds - short` samples (< folds + 1), the rest folds + 1.
            let n = folds - short.min(folds);
            let mut counts = vec![folds + 1; 2 * n_views];
            counts[n_views + n_views - 1] = n;
            let d = grid(2, n_views, &counts, seed);
            let err = d.check_partition(folds).unwrap_err();
            match &err {
                Error::TooFewInCell { class, class_name, view, have, needed, part, .. } => {
                    prop_assert_eq!((*class, class_name.as_str(), *view), (1, "class1", n_views - 1));
                    prop_assert_eq!((*have, *needed), (n, folds + 1));
                    let expected = match n {
                        0 => Part::Test,
                        1 => Part::Train,
                        _ => Part::Fold { index: n - 1, of: folds },
                    };
                    prop_assert_eq!(*part, expected);
                }
                other => prop_assert!(false, "{other}"),
            }
            let msg = err.to_string();
            prop_assert!(msg.contains("class `class1`") && msg.contains(&format!("view bin {}", n_views - 1)), "{msg}");
            prop_assert!(d.partition(0.3, folds, &mut StdRng::seed_from_u64(seed)).is_err());
        }
    }

    proptest! {
        #[test]
        fn captures_stay_whole_and_cover_every_part(
            n_views in 2usize..5, folds in 2usize..4,
            extra in prop::collection::vec(0usize..3, 2..5), seed in any::<u64>(),
        ) {
            // Class c has folds + 1 + extra[c] complete captures, samples in a shuffled order.
            let mut samples = Vec::new();
            for (c, e) in extra.iter().enumerate() {
                for k in 0..folds + 1 + e {
                    for v in 0..n_views {
                        samples.push(Sample { class: c, view: v, features: vec![vec![0.0]], group: 100 * c + k });
                    }
                }
            }
            shuffle(&mut samples, &mut StdRng::seed_from_u64(seed));
            let names = (0..extra.len()).map(|c| c.to_string()).collect();
            let d = Dataset::new("caps", names, n_views, vec![Sensor::new("x", 1)], samples).unwrap();
            let p = d.partition(0.3, folds, &mut StdRng::seed_from_u64(seed ^ 5)).unwrap();
            for part in [&p.split.test, &p.split.train].into_iter().chain(p.folds.iter().flat_map(|f| [&f.valid, &f.fit])) {
                prop_assert!(covers(&d, part));
                prop_assert!(d.captures(part).unwrap().is_some(), "a capture was cut");
            }
        }
    }

    #[test]
    fn folds_balance_sizes_and_keep_part_order() {
        // 2 classes x 1 view x 5 samples, 2 folds: 5 per stratum dealt alternately, continuing.
        let d = grid(2, 1, &[5], 0);
        let all: Vec<usize> = (0..d.len()).collect();
        let folds = d.stratified_folds(&all, 2, &mut StdRng::seed_from_u64(3)).unwrap();
        let sizes: Vec<usize> = folds.iter().map(|f| f.valid.len()).collect();
        assert_eq!(sizes, vec![5, 5]);
        for f in &folds {
            assert!(f.valid.windows(2).all(|w| w[0] < w[1]) && f.fit.windows(2).all(|w| w[0] < w[1]));
        }
    }

    #[test]
    fn captures_are_dealt_whole() {
        // 2 classes, 3 views, 4 captures each: one stratum per class.
        let mut samples = Vec::new();
        for c in 0..2 {
            for k in 0..4 {
                for v in 0..3 {
                    samples.push(Sample { class: c, view: v, features: vec![vec![0.0]], group: 10 * c + k });
                }
            }
        }
        let d = Dataset::new("caps", vec!["a".into(), "b".into()], 3, vec![Sensor::new("x", 1)], samples).unwrap();
        let p = d.partition(0.25, 3, &mut StdRng::seed_from_u64(0)).unwrap();
        assert_eq!(d.cell_counts(&p.split.test).unwrap(), vec![vec![1; 3]; 2]);
        for f in &p.folds {
            assert_eq!(d.cell_counts(&f.valid).unwrap(), vec![vec![1; 3]; 2]);
            assert!(d.captures(&f.valid).unwrap().is_some());
        }
        // Four captures per class cannot feed a test part and four folds; the unit is named.
        let err = d.check_partition(4).unwrap_err();
        assert!(matches!(err, Error::TooFewInCell { have: 4, needed: 5, captures: true, .. }), "{err}");
    }

    #[test]
    fn bad_parameters_and_one_class_are_refused() {
        let d = grid(2, 2, &[4], 0);
        let mut rng = StdRng::seed_from_u64(0);
        assert!(matches!(d.check_partition(1), Err(Error::InvalidParameter { .. })));
        assert!(matches!(d.stratified_folds(&[0, 1], 0, &mut rng), Err(Error::InvalidParameter { .. })));
        assert!(matches!(d.stratified_folds(&[99], 2, &mut rng), Err(Error::OutOfRange { .. })));
        for f in [0.0, 1.0, f64::NAN] {
            assert!(matches!(d.stratified_split(f, 2, &mut rng), Err(Error::InvalidParameter { .. })));
        }
        assert!(d.partition(0.3, 0, &mut rng).unwrap().folds.is_empty());
        let one = grid(1, 2, &[4], 0);
        let err = one.stratified_split(0.3, 2, &mut rng).unwrap_err();
        assert!(matches!(&err, Error::OneClass { class_name, n_samples: 8, .. } if class_name == "class0"), "{err}");
        // No folds: a cell of one sample cannot be in both parts; the training part is named.
        let d = grid(2, 2, &[2, 2, 2, 1], 0);
        let err = d.check_partition(0).unwrap_err();
        assert!(matches!(err, Error::TooFewInCell { class: 1, view: 1, part: Part::Train, .. }), "{err}");
        // A huge, sparse view count is checked without scanning every cell.
        let samples = (0..4).map(|i| Sample { class: i % 2, view: 0, features: vec![vec![0.0]], group: i }).collect();
        let sparse =
            Dataset::new("sparse", vec!["a".into(), "b".into()], 1 << 30, vec![Sensor::new("x", 1)], samples).unwrap();
        let err = sparse.check_partition(2).unwrap_err();
        assert!(matches!(err, Error::TooFewInCell { class: 0, view: 0, have: 2, .. }), "{err}");
    }
}
