//! The data model: samples indexed by class, view and sensor; stratified splits; instance assembly.

use rand::{Rng, RngExt};

use crate::error::{Error, Result};

/// One sensor or modality (or one feature set): its name and the dimension of its feature vectors.
///
/// Costs are not part of the data: they belong to the recognition model built on top.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Sensor {
    /// Human-readable name, e.g. `"fou"` or `"audio"`.
    pub name: String,
    /// Length of every feature vector of this sensor.
    pub dim: usize,
}

impl Sensor {
    /// A sensor named `name` producing `dim`-dimensional feature vectors.
    ///
    /// ```
    /// let s = datasets::Sensor::new("audio", 13);
    /// assert_eq!(s.dim, 13);
    /// ```
    pub fn new(name: impl Into<String>, dim: usize) -> Self {
        Sensor { name: name.into(), dim }
    }
}

/// One capture of one object of class `class` at view bin `view`, with the feature vector of every
/// sensor (`features[s]` has length `sensors[s].dim`).
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Class index, `< n_classes`.
    pub class: usize,
    /// View bin, `< n_views`.
    pub view: usize,
    /// One feature vector per sensor, in the data set's sensor order.
    pub features: Vec<Vec<f64>>,
    /// Identifier of the physical capture this sample comes from. Samples sharing a `group` are kept
    /// on the same side of a train/test split (see [`Dataset::sensors_as_views`]). Loaders and
    /// generators give every sample its own group, equal to its index, except where one capture has
    /// several views ([`Dataset::sensors_as_views`], [`crate::synthetic::vehicles`] with
    /// `capture_scale > 0`): then the views of one capture share a group, and instance assembly
    /// draws whole captures (see [`Dataset::assemble_instances`]).
    pub group: usize,
}

/// A multi-view, multi-sensor recognition data set.
///
/// Invariants (checked by [`Dataset::new`]): every sample's class is `< n_classes`, its view
/// `< n_views`, it has one feature vector per sensor of the sensor's dimension, and every value is
/// finite.
#[derive(Debug, Clone, PartialEq)]
pub struct Dataset {
    name: String,
    class_names: Vec<String>,
    n_views: usize,
    sensors: Vec<Sensor>,
    samples: Vec<Sample>,
}

impl Dataset {
    /// Builds a data set after checking every invariant.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if there are no classes, no views or no sensors;
    /// [`Error::OutOfRange`] for a class or view index out of range;
    /// [`Error::DimensionMismatch`] for a wrong number of sensors or a wrong feature length;
    /// [`Error::NonFinite`] for a NaN or infinite feature.
    ///
    /// ```
    /// use datasets::{Dataset, Sample, Sensor};
    /// let samples = vec![
    ///     Sample { class: 0, view: 0, features: vec![vec![1.0, 2.0]], group: 0 },
    ///     Sample { class: 1, view: 1, features: vec![vec![3.0, 4.0]], group: 1 },
    /// ];
    /// let d = Dataset::new("tiny", vec!["a".into(), "b".into()], 2, vec![Sensor::new("s", 2)], samples)?;
    /// assert_eq!(d.n_classes(), 2);
    /// # Ok::<(), datasets::Error>(())
    /// ```
    pub fn new(
        name: impl Into<String>,
        class_names: Vec<String>,
        n_views: usize,
        sensors: Vec<Sensor>,
        samples: Vec<Sample>,
    ) -> Result<Self> {
        if class_names.is_empty() {
            return Err(Error::param("class_names", "a data set needs at least one class"));
        }
        if n_views == 0 {
            return Err(Error::param("n_views", "a data set needs at least one view"));
        }
        if sensors.is_empty() {
            return Err(Error::param("sensors", "a data set needs at least one sensor"));
        }
        for (i, s) in samples.iter().enumerate() {
            if s.class >= class_names.len() {
                return Err(Error::out_of_range(&format!("class of sample {i}"), s.class, class_names.len()));
            }
            if s.view >= n_views {
                return Err(Error::out_of_range(&format!("view of sample {i}"), s.view, n_views));
            }
            if s.features.len() != sensors.len() {
                return Err(Error::dim(format!("number of sensors of sample {i}"), sensors.len(), s.features.len()));
            }
            for (sensor, f) in sensors.iter().zip(&s.features) {
                if f.len() != sensor.dim {
                    return Err(Error::dim(format!("sensor `{}` of sample {i}", sensor.name), sensor.dim, f.len()));
                }
                if let Some(&v) = f.iter().find(|v| !v.is_finite()) {
                    return Err(Error::NonFinite { what: format!("sensor `{}` of sample {i}", sensor.name), value: v });
                }
            }
        }
        Ok(Dataset { name: name.into(), class_names, n_views, sensors, samples })
    }

    /// The data set's name.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Number of classes.
    pub fn n_classes(&self) -> usize {
        self.class_names.len()
    }
    /// Class names, indexed by class.
    pub fn class_names(&self) -> &[String] {
        &self.class_names
    }
    /// Number of view bins.
    pub fn n_views(&self) -> usize {
        self.n_views
    }
    /// The sensors, in the order of every sample's `features`.
    pub fn sensors(&self) -> &[Sensor] {
        &self.sensors
    }
    /// Number of sensors.
    pub fn n_sensors(&self) -> usize {
        self.sensors.len()
    }
    /// All samples.
    pub fn samples(&self) -> &[Sample] {
        &self.samples
    }
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.samples.len()
    }
    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// Number of samples in each (class, view) cell, `counts[class][view]`, over the samples listed
    /// in `part` (indices into [`Dataset::samples`]).
    ///
    /// # Errors
    /// [`Error::OutOfRange`] for an index of `part` out of range.
    ///
    /// ```
    /// use rand::SeedableRng;
    /// let d = datasets::synthetic::toy_1d(&datasets::synthetic::Toy1dParams::default().check()?, &mut rand::rngs::StdRng::seed_from_u64(0))?;
    /// let all: Vec<usize> = (0..d.len()).collect();
    /// assert_eq!(d.cell_counts(&all)?, vec![vec![200], vec![200], vec![200]]);
    /// assert!(d.cell_counts(&[600]).is_err());
    /// # Ok::<(), datasets::Error>(())
    /// ```
    pub fn cell_counts(&self, part: &[usize]) -> Result<Vec<Vec<usize>>> {
        let mut c = vec![vec![0; self.n_views]; self.n_classes()];
        for &i in part {
            let s = self.samples.get(i).ok_or_else(|| Error::out_of_range("sample", i, self.samples.len()))?;
            c[s.class][s.view] += 1;
        }
        Ok(c)
    }

    /// Re-indexes sensors as views: every sample at view `v` (the data set must have a single view)
    /// becomes one sample per sensor, the sample for sensor `s` lying at view `s` with a single
    /// sensor named `"feature"`. All sensors must have the same dimension (reduce them first, e.g.
    /// with the PCA of the `features` module). The new samples keep the original sample's
    /// `group`, so a split keeps all the views of one capture on the same side.
    ///
    /// This is how a multi-feature set such as mfeat becomes a multi-view problem with differently
    /// informative views (the paper's Table 7 setting).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if the data set has more than one view;
    /// [`Error::DimensionMismatch`] if the sensors' dimensions differ.
    ///
    /// ```
    /// use datasets::{Dataset, Sample, Sensor};
    /// let s = vec![Sample { class: 0, view: 0, features: vec![vec![1.0], vec![2.0]], group: 0 }];
    /// let d = Dataset::new("d", vec!["a".into()], 1, vec![Sensor::new("x", 1), Sensor::new("y", 1)], s)?;
    /// let v = d.sensors_as_views()?;
    /// assert_eq!((v.n_views(), v.n_sensors(), v.len()), (2, 1, 2));
    /// assert_eq!(v.samples()[1].features[0], vec![2.0]);
    /// # Ok::<(), datasets::Error>(())
    /// ```
    pub fn sensors_as_views(&self) -> Result<Dataset> {
        if self.n_views != 1 {
            return Err(Error::param(
                "n_views",
                format!("sensors_as_views needs a single-view data set, this one has {}", self.n_views),
            ));
        }
        let dim = self.sensors[0].dim;
        for s in &self.sensors {
            if s.dim != dim {
                return Err(Error::dim(
                    format!("sensor `{}` (all sensors must share one dimension)", s.name),
                    dim,
                    s.dim,
                ));
            }
        }
        let mut samples = Vec::with_capacity(self.samples.len() * self.sensors.len());
        for s in &self.samples {
            for (v, f) in s.features.iter().enumerate() {
                samples.push(Sample { class: s.class, view: v, features: vec![f.clone()], group: s.group });
            }
        }
        Dataset::new(
            format!("{} (sensors as views)", self.name),
            self.class_names.clone(),
            self.sensors.len(),
            vec![Sensor::new("feature", dim)],
            samples,
        )
    }

    /// Keeps only the listed sensors, in the given order.
    ///
    /// # Errors
    /// [`Error::OutOfRange`] for a sensor index out of range; [`Error::InvalidParameter`] if the list
    /// is empty.
    ///
    /// ```
    /// use datasets::{Dataset, Sample, Sensor};
    /// let s = vec![Sample { class: 0, view: 0, features: vec![vec![1.0], vec![2.0, 3.0]], group: 0 }];
    /// let d = Dataset::new("d", vec!["a".into()], 1, vec![Sensor::new("x", 1), Sensor::new("y", 2)], s)?;
    /// assert_eq!(d.select_sensors(&[1])?.sensors()[0].name, "y");
    /// # Ok::<(), datasets::Error>(())
    /// ```
    pub fn select_sensors(&self, sensors: &[usize]) -> Result<Dataset> {
        for &s in sensors {
            if s >= self.sensors.len() {
                return Err(Error::out_of_range("sensor", s, self.sensors.len()));
            }
        }
        let samples = self
            .samples
            .iter()
            .map(|x| Sample {
                class: x.class,
                view: x.view,
                features: sensors.iter().map(|&s| x.features[s].clone()).collect(),
                group: x.group,
            })
            .collect();
        Dataset::new(
            self.name.clone(),
            self.class_names.clone(),
            self.n_views,
            sensors.iter().map(|&s| self.sensors[s].clone()).collect(),
            samples,
        )
    }

    /// Seeded stratified train/test split.
    ///
    /// Samples are grouped by [`Sample::group`] (a group never straddles the split; it is expected to
    /// hold one class, and is filed under the class of its first sample); groups are
    /// stratified by (class, smallest view in the group) and within every stratum of `n` groups,
    /// `round(test_fraction * n)` groups, clamped to `1..=n-1` when `n >= 2`, go to the test part (a
    /// stratum with a single group goes to train). So, with at least two samples per (class, view)
    /// cell, every cell is represented on both sides, as instance assembly requires. Index lists are
    /// sorted. A data set of complete captures (one group = one sample per view, see
    /// [`Dataset::captures`]) thus splits into whole captures, stratified by class (every capture's
    /// smallest view is 0): with at least two captures per class, both sides hold captures of every
    /// class.
    ///
    /// A cell of a single sample silently stays out of the test part here; for data that must
    /// also yield validation folds, [`Dataset::stratified_split`] and [`Dataset::partition`]
    /// check every cell first and report the one that is short.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if `test_fraction` is not in `(0, 1)`.
    ///
    /// ```
    /// use rand::SeedableRng;
    /// let d = datasets::synthetic::toy_1d(&datasets::synthetic::Toy1dParams::default().check()?, &mut rand::rngs::StdRng::seed_from_u64(1))?;
    /// let split = d.split(0.3, &mut rand::rngs::StdRng::seed_from_u64(2))?;
    /// assert_eq!(split.train.len() + split.test.len(), d.len());
    /// assert_eq!(d.cell_counts(&split.test)?[2][0], 60);
    /// # Ok::<(), datasets::Error>(())
    /// ```
    pub fn split<R: Rng + ?Sized>(&self, test_fraction: f64, rng: &mut R) -> Result<Split> {
        if !(test_fraction > 0.0 && test_fraction < 1.0) {
            return Err(Error::param("test_fraction", format!("must lie in (0, 1), got {test_fraction}")));
        }
        // group id -> member indices, in order of first appearance (deterministic).
        let mut group_pos: std::collections::HashMap<usize, usize> = std::collections::HashMap::new();
        let mut groups: Vec<Vec<usize>> = Vec::new();
        for (i, s) in self.samples.iter().enumerate() {
            let g = *group_pos.entry(s.group).or_insert_with(|| {
                groups.push(Vec::new());
                groups.len() - 1
            });
            groups[g].push(i);
        }
        let mut strata: std::collections::BTreeMap<(usize, usize), Vec<usize>> = Default::default();
        for (g, members) in groups.iter().enumerate() {
            let class = self.samples[members[0]].class;
            let view = members.iter().map(|&i| self.samples[i].view).min().unwrap_or(0);
            strata.entry((class, view)).or_default().push(g);
        }
        let (mut train, mut test) = (Vec::new(), Vec::new());
        for gs in strata.values_mut() {
            shuffle(gs, rng);
            let n = gs.len();
            let k = if n >= 2 { ((test_fraction * n as f64).round() as usize).clamp(1, n - 1) } else { 0 };
            for (j, &g) in gs.iter().enumerate() {
                if j < k { test.extend_from_slice(&groups[g]) } else { train.extend_from_slice(&groups[g]) }
            }
        }
        train.sort_unstable();
        test.sort_unstable();
        Ok(Split { train, test })
    }

    /// The paper's instance assembly (Sec. 4.1): `n` instances drawn from the samples listed in
    /// `part`. For each instance the class is drawn uniformly, then for every view one sample of that
    /// class at that view is drawn uniformly from `part`, and an initial view is drawn uniformly.
    ///
    /// **Captures.** When the data set has more than one view and `part` is made of complete
    /// captures only ([`Dataset::captures`]: every group of `part` holds exactly one sample of each
    /// view, all of one class), the views of an instance come from one physical capture instead:
    /// after drawing the class, one capture of that class is drawn uniformly from `part` (with
    /// replacement across instances) and its samples, in view order, are the instance's; then the
    /// initial view is drawn as above. If any group of `part` is not a complete capture (e.g. one
    /// group per sample, as the loaders and the capture-free generators give), the per-view draw
    /// above is used for all instances, consuming the RNG exactly as it always has.
    ///
    /// # Errors
    /// [`Error::EmptyCell`] if some (class, view) cell of `part` is empty, which for capture data
    /// means a class without a capture in `part` (checked up front, so the result never depends on
    /// which classes happen to be drawn); [`Error::OutOfRange`] for an index of `part` out of range.
    ///
    /// ```
    /// use rand::SeedableRng;
    /// let mut rng = rand::rngs::StdRng::seed_from_u64(3);
    /// let cfg = datasets::synthetic::VehicleParams { samples_per_cell: 5, ..datasets::synthetic::VehicleParams::mstar_like() };
    /// let d = datasets::synthetic::vehicles(&cfg.check()?, &mut rng)?;
    /// let split = d.split(0.3, &mut rng)?;
    /// let inst = d.assemble_instances(&split.test, 100, &mut rng)?;
    /// let i = &inst[0];
    /// assert_eq!(i.samples.len(), 12);
    /// assert!(i.samples.iter().enumerate().all(|(v, &s)| d.samples()[s].view == v && d.samples()[s].class == i.class));
    ///
    /// // With captures, the twelve views of an instance are one vehicle's.
    /// let cfg = datasets::synthetic::VehicleParams { capture_scale: 2.0, ..cfg };
    /// let d = datasets::synthetic::vehicles(&cfg.check()?, &mut rng)?;
    /// let split = d.split(0.3, &mut rng)?;
    /// let inst = d.assemble_instances(&split.test, 100, &mut rng)?;
    /// let group = d.samples()[inst[0].samples[0]].group;
    /// assert!(inst[0].samples.iter().all(|&s| d.samples()[s].group == group));
    /// # Ok::<(), datasets::Error>(())
    /// ```
    pub fn assemble_instances<R: Rng + ?Sized>(&self, part: &[usize], n: usize, rng: &mut R) -> Result<Vec<Instance>> {
        let sources = self.sources(part)?;
        Ok((0..n)
            .map(|_| {
                let class = rng.random_range(0..self.n_classes());
                Self::draw_instance(&sources, class, self.n_views, rng)
            })
            .collect())
    }

    /// Like [`Dataset::assemble_instances`] but class-balanced: `n_per_class` instances of every
    /// class, in class order (class 0 first), for evaluations that weight classes equally. Capture
    /// data are handled as there (whole captures, drawn with replacement).
    ///
    /// # Errors
    /// As [`Dataset::assemble_instances`].
    ///
    /// ```
    /// use rand::SeedableRng;
    /// let mut rng = rand::rngs::StdRng::seed_from_u64(3);
    /// let d = datasets::synthetic::toy_1d(&datasets::synthetic::Toy1dParams::default().check()?, &mut rng)?;
    /// let inst = d.assemble_instances_per_class(&(0..d.len()).collect::<Vec<_>>(), 2, &mut rng)?;
    /// let classes: Vec<usize> = inst.iter().map(|i| i.class).collect();
    /// assert_eq!(classes, vec![0, 0, 1, 1, 2, 2]);
    ///
    /// let cfg = datasets::synthetic::VehicleParams { capture_scale: 1.0, samples_per_cell: 4, ..datasets::synthetic::VehicleParams::cvdome_like() };
    /// let d = datasets::synthetic::vehicles(&cfg.check()?, &mut rng)?;
    /// let inst = d.assemble_instances_per_class(&(0..d.len()).collect::<Vec<_>>(), 3, &mut rng)?;
    /// assert_eq!(inst.len(), 8 * 3);
    /// assert!(inst.iter().all(|i| i.samples.iter().all(|&s| d.samples()[s].group == d.samples()[i.samples[0]].group)));
    /// # Ok::<(), datasets::Error>(())
    /// ```
    pub fn assemble_instances_per_class<R: Rng + ?Sized>(
        &self,
        part: &[usize],
        n_per_class: usize,
        rng: &mut R,
    ) -> Result<Vec<Instance>> {
        let sources = self.sources(part)?;
        let mut out = Vec::with_capacity(n_per_class * self.n_classes());
        for class in 0..self.n_classes() {
            for _ in 0..n_per_class {
                out.push(Self::draw_instance(&sources, class, self.n_views, rng));
            }
        }
        Ok(out)
    }

    /// The complete captures of `part`, per class: `captures[class]` lists, in order of first
    /// appearance in `part`, the captures of that class, each as its `n_views` sample indices in
    /// view order. A *complete capture* is a [`Sample::group`] whose samples in `part` are exactly
    /// one per view, all of one class. Returns `None` if the data set has a single view or some group
    /// of `part` is not a complete capture (then instance assembly draws every view on its own).
    ///
    /// # Errors
    /// [`Error::OutOfRange`] for an index of `part` out of range.
    ///
    /// ```
    /// use rand::SeedableRng;
    /// use datasets::synthetic::{vehicles, VehicleParams};
    /// let cfg = VehicleParams { n_classes: 2, n_views: 3, dim: 4, samples_per_cell: 2, capture_scale: 1.0, ..VehicleParams::mstar_like() };
    /// let d = vehicles(&cfg.check()?, &mut rand::rngs::StdRng::seed_from_u64(0))?;
    /// let all: Vec<usize> = (0..d.len()).collect();
    /// let c = d.captures(&all)?.expect("capture data");
    /// assert_eq!(c[1], vec![vec![6, 7, 8], vec![9, 10, 11]]);
    /// // Dropping one view of a capture makes the part per-view again.
    /// assert!(d.captures(&all[1..])?.is_none());
    /// // One group per sample: no captures.
    /// let d = vehicles(&VehicleParams { capture_scale: 0.0, ..cfg }.check()?, &mut rand::rngs::StdRng::seed_from_u64(0))?;
    /// assert!(d.captures(&all)?.is_none());
    /// # Ok::<(), datasets::Error>(())
    /// ```
    pub fn captures(&self, part: &[usize]) -> Result<Option<Vec<Vec<Vec<usize>>>>> {
        for &i in part {
            if i >= self.samples.len() {
                return Err(Error::out_of_range("sample", i, self.samples.len()));
            }
        }
        if self.n_views < 2 {
            return Ok(None);
        }
        // Complete captures hold exactly `n_views` samples each: count first (sparsely), so the
        // per-group view tables below total `part.len()` entries, whatever the view count.
        if !part.len().is_multiple_of(self.n_views) {
            return Ok(None);
        }
        let mut sizes: std::collections::HashMap<usize, usize> = std::collections::HashMap::new();
        for &i in part {
            *sizes.entry(self.samples[i].group).or_insert(0) += 1;
        }
        if sizes.values().any(|&n| n != self.n_views) {
            return Ok(None);
        }
        // group -> (class, sample per view), in order of first appearance.
        let mut pos: std::collections::HashMap<usize, usize> = std::collections::HashMap::new();
        let mut groups: Vec<(usize, Vec<Option<usize>>)> = Vec::new();
        for &i in part {
            let s = &self.samples[i];
            let g = *pos.entry(s.group).or_insert_with(|| {
                groups.push((s.class, vec![None; self.n_views]));
                groups.len() - 1
            });
            let (class, views) = &mut groups[g];
            if *class != s.class || views[s.view].is_some() {
                return Ok(None);
            }
            views[s.view] = Some(i);
        }
        let mut out = vec![Vec::new(); self.n_classes()];
        for (class, views) in groups {
            match views.into_iter().collect::<Option<Vec<usize>>>() {
                Some(capture) => out[class].push(capture),
                None => return Ok(None),
            }
        }
        Ok(Some(out))
    }

    /// What instances are drawn from: per-view cells, or whole captures when `part` is made of them.
    fn sources(&self, part: &[usize]) -> Result<Sources> {
        let cells = self.cells(part)?;
        Ok(match self.captures(part)? {
            Some(captures) => Sources::Captures(captures),
            None => Sources::Cells(cells),
        })
    }

    /// Sample indices of `part` per (class, view) cell; errors on a bad index or an empty cell.
    /// The dense `n_classes x n_views` table is built only when `part` has enough samples to fill
    /// it, so its size is bounded by the data, whatever the view count.
    fn cells(&self, part: &[usize]) -> Result<Vec<Vec<Vec<usize>>>> {
        for &i in part {
            if i >= self.samples.len() {
                return Err(Error::out_of_range("sample", i, self.samples.len()));
            }
        }
        let (nc, nv) = (self.n_classes(), self.n_views);
        if nc.checked_mul(nv).is_none_or(|n| n > part.len()) {
            // Some cell is empty: find the first one (class-major) from the cells present. Row 0
            // holds at most `part.len()` present views, so the scan is as short as the part.
            let present: std::collections::HashSet<(usize, usize)> =
                part.iter().map(|&i| (self.samples[i].class, self.samples[i].view)).collect();
            for c in 0..nc {
                for v in 0..nv {
                    if !present.contains(&(c, v)) {
                        return Err(self.empty_cell(c, v));
                    }
                }
            }
        }
        let mut cells: Vec<Vec<Vec<usize>>> = vec![vec![Vec::new(); nv]; nc];
        for &i in part {
            let s = &self.samples[i];
            cells[s.class][s.view].push(i);
        }
        for (c, row) in cells.iter().enumerate() {
            for (v, cell) in row.iter().enumerate() {
                if cell.is_empty() {
                    return Err(self.empty_cell(c, v));
                }
            }
        }
        Ok(cells)
    }

    fn empty_cell(&self, class: usize, view: usize) -> Error {
        Error::EmptyCell { class, class_name: self.class_names[class].clone(), view, part: "the given part".into() }
    }

    fn draw_instance<R: Rng + ?Sized>(sources: &Sources, class: usize, n_views: usize, rng: &mut R) -> Instance {
        let samples = match sources {
            Sources::Cells(cells) => cells[class].iter().map(|cell| cell[rng.random_range(0..cell.len())]).collect(),
            Sources::Captures(captures) => {
                let of_class = &captures[class];
                debug_assert!(!of_class.is_empty(), "cells() checked that every class has a capture");
                of_class[rng.random_range(0..of_class.len())].clone()
            }
        };
        let initial_view = rng.random_range(0..n_views);
        Instance { class, initial_view, samples }
    }
}

/// Where `Dataset::draw_instance` takes an instance's samples from.
enum Sources {
    /// `cells[class][view]`: the samples of `part` in each (class, view) cell, drawn view by view.
    Cells(Vec<Vec<Vec<usize>>>),
    /// `captures[class]`: the complete captures of `part` (see [`Dataset::captures`]), drawn whole.
    Captures(Vec<Vec<Vec<usize>>>),
}

/// A train/test partition: sorted indices into [`Dataset::samples`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Split {
    /// Training sample indices.
    pub train: Vec<usize>,
    /// Test sample indices.
    pub test: Vec<usize>,
}

impl Split {
    /// A split fixed by the data rather than drawn: sample `i` of `0..n` goes to test when
    /// `is_test(i)` holds, e.g. the paper's MSTAR protocol (train on depressions 17 and 30 degrees,
    /// test on 15 and 45), with `n` the number of chips and `is_test` looking at
    /// [`crate::mstar::MstarChip::depression_deg`].
    ///
    /// ```
    /// let s = datasets::Split::by_predicate(5, |i| i % 2 == 1);
    /// assert_eq!((s.train, s.test), (vec![0, 2, 4], vec![1, 3]));
    /// ```
    pub fn by_predicate(n: usize, mut is_test: impl FnMut(usize) -> bool) -> Split {
        let (test, train) = (0..n).partition(|&i| is_test(i));
        Split { train, test }
    }
}

/// One assembled recognition instance (Sec. 4.1): a class, an initial view, and for every view the
/// index of the sample observed there. Observing the same view twice sees the same sample, hence the
/// same features.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Instance {
    /// The true class.
    pub class: usize,
    /// The view the agent starts at.
    pub initial_view: usize,
    /// `samples[v]` is the index into [`Dataset::samples`] of the sample seen at view `v`.
    pub samples: Vec<usize>,
}

/// The view bin of an angle in degrees: `floor(((angle mod 360) / 360) * n_views)`, so bin `v`
/// covers `[360 v / n_views, 360 (v + 1) / n_views)` degrees.
///
/// # Errors
/// [`Error::InvalidParameter`] if `n_views == 0`; [`Error::NonFinite`] for a NaN or infinite angle.
///
/// ```
/// assert_eq!(datasets::view_bin(346.49, 12)?, 11);
/// assert_eq!(datasets::view_bin(-10.0, 12)?, 11);
/// assert_eq!(datasets::view_bin(30.0, 12)?, 1);
/// # Ok::<(), datasets::Error>(())
/// ```
pub fn view_bin(angle_deg: f64, n_views: usize) -> Result<usize> {
    if n_views == 0 {
        return Err(Error::param("n_views", "must be positive"));
    }
    if !angle_deg.is_finite() {
        return Err(Error::NonFinite { what: "angle".into(), value: angle_deg });
    }
    let a = angle_deg.rem_euclid(360.0);
    Ok(((a / 360.0 * n_views as f64).floor() as usize).min(n_views - 1))
}

/// The centre of view bin `view` in degrees, `360 (view + 1/2) / n_views` (the inverse of
/// [`view_bin`] up to the bin width), e.g. to place view positions on the circle of Fig. 4.
///
/// # Errors
/// [`Error::OutOfRange`] if `view >= n_views`.
///
/// ```
/// assert_eq!(datasets::dataset::view_center_deg(0, 12)?, 15.0);
/// assert_eq!(datasets::view_bin(datasets::dataset::view_center_deg(7, 12)?, 12)?, 7);
/// # Ok::<(), datasets::Error>(())
/// ```
pub fn view_center_deg(view: usize, n_views: usize) -> Result<f64> {
    if view >= n_views {
        return Err(Error::out_of_range("view", view, n_views));
    }
    Ok(360.0 * (view as f64 + 0.5) / n_views as f64)
}

/// Fisher-Yates shuffle driven by the caller's RNG.
pub(crate) fn shuffle<T, R: Rng + ?Sized>(v: &mut [T], rng: &mut R) {
    for i in (1..v.len()).rev() {
        let j = rng.random_range(0..=i);
        v.swap(i, j);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use rand::SeedableRng;
    use rand::rngs::StdRng;

    fn grid(n_classes: usize, n_views: usize, counts: &[usize]) -> Dataset {
        let mut samples = Vec::new();
        for c in 0..n_classes {
            for v in 0..n_views {
                for _ in 0..counts[(c * n_views + v) % counts.len()] {
                    let group = samples.len();
                    samples.push(Sample { class: c, view: v, features: vec![vec![group as f64]], group });
                }
            }
        }
        let names = (0..n_classes).map(|c| c.to_string()).collect();
        Dataset::new("grid", names, n_views, vec![Sensor::new("x", 1)], samples).unwrap()
    }

    proptest! {
        #[test]
        fn split_partitions_and_covers_cells(
            n_classes in 1usize..5, n_views in 1usize..5,
            counts in prop::collection::vec(2usize..9, 1..8),
            frac in 0.05f64..0.95, seed in any::<u64>(),
        ) {
            let d = grid(n_classes, n_views, &counts);
            let s = d.split(frac, &mut StdRng::seed_from_u64(seed)).unwrap();
            let mut all: Vec<usize> = s.train.iter().chain(&s.test).copied().collect();
            all.sort_unstable();
            prop_assert_eq!(all, (0..d.len()).collect::<Vec<_>>());
            prop_assert!(d.cell_counts(&s.train).unwrap().iter().flatten().all(|&c| c >= 1));
            prop_assert!(d.cell_counts(&s.test).unwrap().iter().flatten().all(|&c| c >= 1));
            let inst = d.assemble_instances(&s.test, 20, &mut StdRng::seed_from_u64(seed ^ 1)).unwrap();
            for i in &inst {
                prop_assert!(i.initial_view < n_views);
                for (v, &x) in i.samples.iter().enumerate() {
                    prop_assert!(s.test.binary_search(&x).is_ok());
                    prop_assert_eq!((d.samples()[x].class, d.samples()[x].view), (i.class, v));
                }
            }
        }
    }

    #[test]
    fn invalid_data_sets_and_parameters_are_rejected() {
        let s = |class, view, f: Vec<f64>| Sample { class, view, features: vec![f], group: 0 };
        let sensors = vec![Sensor::new("x", 1)];
        let names = vec!["a".to_string()];
        assert!(matches!(
            Dataset::new("d", names.clone(), 1, sensors.clone(), vec![s(1, 0, vec![0.0])]),
            Err(Error::OutOfRange { .. })
        ));
        assert!(matches!(
            Dataset::new("d", names.clone(), 1, sensors.clone(), vec![s(0, 1, vec![0.0])]),
            Err(Error::OutOfRange { .. })
        ));
        assert!(matches!(
            Dataset::new("d", names.clone(), 1, sensors.clone(), vec![s(0, 0, vec![])]),
            Err(Error::DimensionMismatch { .. })
        ));
        assert!(matches!(
            Dataset::new("d", names.clone(), 1, sensors.clone(), vec![s(0, 0, vec![f64::NAN])]),
            Err(Error::NonFinite { .. })
        ));
        assert!(Dataset::new("d", vec![], 1, sensors.clone(), vec![]).is_err());
        assert!(Dataset::new("d", names.clone(), 0, sensors, vec![]).is_err());
        let d = grid(2, 2, &[3]);
        for f in [0.0, 1.0, f64::NAN, -0.5] {
            assert!(d.split(f, &mut StdRng::seed_from_u64(0)).is_err());
        }
        assert!(matches!(
            d.assemble_instances(&[0, 1, 2], 1, &mut StdRng::seed_from_u64(0)),
            Err(Error::EmptyCell { class: 0, view: 1, .. })
        ));
        assert!(matches!(d.assemble_instances(&[99], 1, &mut StdRng::seed_from_u64(0)), Err(Error::OutOfRange { .. })));
        assert!(d.select_sensors(&[1]).is_err());
        assert_eq!(view_bin(359.999, 12).unwrap(), 11);
        assert_eq!(view_bin(720.0, 12).unwrap(), 0);
        assert!(view_bin(f64::NAN, 12).is_err() && view_bin(0.0, 0).is_err());
    }

    /// `captures[c]` captures of class `c`, each one sample per view sharing a group; samples
    /// listed in the order given by `order` (a permutation seed), so views and captures interleave.
    fn capture_set(n_views: usize, captures: &[usize], order: u64) -> Dataset {
        let mut samples = Vec::new();
        let mut group = 0;
        for (c, &k) in captures.iter().enumerate() {
            for _ in 0..k {
                for v in 0..n_views {
                    let x = samples.len() as f64;
                    samples.push(Sample { class: c, view: v, features: vec![vec![x]], group: 1000 + 7 * group });
                }
                group += 1;
            }
        }
        shuffle(&mut samples, &mut StdRng::seed_from_u64(order));
        let names = (0..captures.len()).map(|c| c.to_string()).collect();
        Dataset::new("captures", names, n_views, vec![Sensor::new("x", 1)], samples).unwrap()
    }

    fn assert_whole_captures(d: &Dataset, part: &[usize], inst: &[Instance]) -> std::result::Result<(), TestCaseError> {
        for i in inst {
            prop_assert_eq!(i.samples.len(), d.n_views());
            prop_assert!(i.initial_view < d.n_views());
            let g = d.samples()[i.samples[0]].group;
            for (v, &x) in i.samples.iter().enumerate() {
                prop_assert!(part.contains(&x));
                let s = &d.samples()[x];
                prop_assert_eq!((s.class, s.view, s.group), (i.class, v, g));
            }
        }
        Ok(())
    }

    proptest! {
        #[test]
        fn capture_instances_share_one_group_and_cover_the_views_in_order(
            n_views in 2usize..6,
            captures in prop::collection::vec(1usize..5, 1..5),
            order in any::<u64>(), seed in any::<u64>(),
        ) {
            let d = capture_set(n_views, &captures, order);
            let all: Vec<usize> = (0..d.len()).collect();
            let mut rng = StdRng::seed_from_u64(seed);
            let inst = d.assemble_instances(&all, 30, &mut rng).unwrap();
            assert_whole_captures(&d, &all, &inst)?;
            let per_class = d.assemble_instances_per_class(&all, 3, &mut rng).unwrap();
            prop_assert_eq!(per_class.len(), 3 * captures.len());
            assert_whole_captures(&d, &all, &per_class)?;
            // Classes still come out in order.
            prop_assert!(per_class.iter().enumerate().all(|(k, i)| i.class == k / 3));
        }
    }

    #[test]
    fn capture_instances_are_drawn_whole_with_replacement() {
        let d = capture_set(3, &[2, 5], 4);
        let all: Vec<usize> = (0..d.len()).collect();
        let caps = d.captures(&all).unwrap().unwrap();
        assert_eq!((caps[0].len(), caps[1].len()), (2, 5));
        let inst = d.assemble_instances(&all, 400, &mut StdRng::seed_from_u64(1)).unwrap();
        assert_whole_captures(&d, &all, &inst).unwrap();
        // Every capture is drawn, and (with 400 instances) some more than once.
        let mut seen = std::collections::HashMap::new();
        inst.iter().for_each(|i| *seen.entry(d.samples()[i.samples[0]].group).or_insert(0) += 1);
        assert_eq!(seen.len(), 7);
        assert!(seen.values().all(|&n| n > 1));
        // Instance samples are the captures as listed by `captures`.
        assert!(inst.iter().all(|i| caps[i.class].contains(&i.samples)));
    }

    #[test]
    fn parts_not_made_of_whole_captures_use_the_per_view_draw() {
        let d = capture_set(3, &[3, 3], 9);
        // The same data with one group per sample: the per-view draw of today.
        let per_sample = Dataset::new(
            "per-sample",
            d.class_names().to_vec(),
            3,
            d.sensors().to_vec(),
            d.samples().iter().enumerate().map(|(i, s)| Sample { group: i, ..s.clone() }).collect(),
        )
        .unwrap();
        let draw = |d: &Dataset, part: &[usize]| {
            let mut rng = StdRng::seed_from_u64(5);
            let a = d.assemble_instances(part, 50, &mut rng).unwrap();
            let b = d.assemble_instances_per_class(part, 5, &mut rng).unwrap();
            (a, b, rng.random::<u64>())
        };
        // Drop one sample: its capture is incomplete, the others are whole, so the part is mixed.
        let group0 = d.samples()[0].group;
        let drop = (0..d.len()).find(|&i| d.samples()[i].group == group0 && i != 0).unwrap();
        let mixed: Vec<usize> = (0..d.len()).filter(|&i| i != drop).collect();
        assert!(d.captures(&mixed).unwrap().is_none());
        assert_eq!(draw(&d, &mixed), draw(&per_sample, &mixed));
        // A part listing one sample twice is not made of whole captures either.
        let mut twice: Vec<usize> = (0..d.len()).collect();
        twice.push(0);
        assert!(d.captures(&twice).unwrap().is_none());
        assert_eq!(draw(&d, &twice), draw(&per_sample, &twice));
        // A group mixing two classes is not a capture.
        let mut samples = per_sample.samples().to_vec();
        let (c0, c1) =
            (samples.iter().position(|s| s.class == 0).unwrap(), samples.iter().position(|s| s.class == 1).unwrap());
        samples[c1].group = samples[c0].group;
        let mixed_class = Dataset::new("m", d.class_names().to_vec(), 3, d.sensors().to_vec(), samples).unwrap();
        assert!(mixed_class.captures(&(0..d.len()).collect::<Vec<_>>()).unwrap().is_none());
        // With whole captures the draw differs (it draws fewer numbers per instance).
        let all: Vec<usize> = (0..d.len()).collect();
        assert_ne!(draw(&d, &all), draw(&per_sample, &all));
        // A single view: never captures.
        let one = grid(2, 1, &[3]);
        assert!(one.captures(&(0..one.len()).collect::<Vec<_>>()).unwrap().is_none());
        assert!(matches!(d.captures(&[d.len()]), Err(Error::OutOfRange { .. })));
    }

    #[test]
    fn sensors_as_views_data_are_whole_captures() {
        let samples = (0..6)
            .map(|i| Sample { class: i % 2, view: 0, features: vec![vec![i as f64], vec![-(i as f64)]], group: i })
            .collect();
        let d =
            Dataset::new("d", vec!["a".into(), "b".into()], 1, vec![Sensor::new("x", 1), Sensor::new("y", 1)], samples)
                .unwrap();
        let v = d.sensors_as_views().unwrap();
        let all: Vec<usize> = (0..v.len()).collect();
        let inst = v.assemble_instances(&all, 20, &mut StdRng::seed_from_u64(0)).unwrap();
        assert_whole_captures(&v, &all, &inst).unwrap();
        // Both views of an instance are one original sample's two feature sets.
        assert!(
            inst.iter().all(|i| v.samples()[i.samples[0]].features[0][0] == -v.samples()[i.samples[1]].features[0][0])
        );
    }

    #[test]
    fn a_single_sample_cell_stays_in_train() {
        let d = grid(1, 1, &[1]);
        let s = d.split(0.5, &mut StdRng::seed_from_u64(0)).unwrap();
        assert_eq!((s.train.len(), s.test.len()), (1, 0));
    }
}
