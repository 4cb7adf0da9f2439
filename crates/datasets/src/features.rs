//! Feature pipelines fitted on training samples only: scaling, PCA, per-dimension quantization.
//!
//! For every sensor `s` the pipeline maps a raw feature vector `x` to
//! `y = P_s (S_s(x) - mu_s)` (scaling `S_s`, then the top-`k` principal directions `P_s`, rows of
//! unit length) and then each coordinate `y_f` to a symbol `q_{s,f}(y_f)` by a [`Quantizer`] fitted on
//! the training projections of that coordinate. This is the paper's observation model input
//! (Sec. 4.1: "quantized PCA projections", 20 dimensions and 8 levels for the vehicles, 50 and 1024 for
//! faces). All statistics come from the training part; the test part only goes through the transform.

use faer::Mat;

use crate::dataset::{Dataset, Instance, Sample, Sensor};
use crate::error::{Error, Result};
use crate::quantize::Quantizer;

/// How raw features are scaled before PCA.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scaling {
    /// No scaling.
    None,
    /// `(x - mean) / std` per dimension (a dimension with zero spread is only centred).
    Standardize,
    /// `(x - min) / (max - min)` per dimension, to `[0, 1]` on the training data (a constant
    /// dimension is only shifted).
    MinMax,
}

/// Affine per-dimension scaling `y_j = (x_j - offset_j) * factor_j`, fitted on training rows.
#[derive(Debug, Clone, PartialEq)]
pub struct Scaler {
    offset: Vec<f64>,
    factor: Vec<f64>,
}

impl Scaler {
    /// Fits the scaling `kind` on `rows` (all of one length).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for no rows; [`Error::DimensionMismatch`] for rows of different
    /// lengths; [`Error::NonFinite`] for a non-finite value, or for finite values so large
    /// (about `1e154` and beyond) that a feature's variance or range overflows, naming the
    /// feature and the row of its largest value (such a feature would otherwise be scaled to a
    /// constant).
    ///
    /// ```
    /// use datasets::features::{Scaler, Scaling};
    /// let rows = [vec![0.0, 10.0], vec![2.0, 30.0]];
    /// let s = Scaler::fit(&rows, Scaling::MinMax)?;
    /// assert_eq!(s.transform(&[1.0, 30.0])?, vec![0.5, 1.0]);
    /// # Ok::<(), datasets::Error>(())
    /// ```
    pub fn fit<V: AsRef<[f64]>>(rows: &[V], kind: Scaling) -> Result<Self> {
        let d = check_rows(rows)?;
        let n = rows.len() as f64;
        let (offset, factor) = match kind {
            Scaling::None => (vec![0.0; d], vec![1.0; d]),
            Scaling::Standardize => {
                let mut mean = vec![0.0; d];
                for r in rows {
                    for (m, x) in mean.iter_mut().zip(r.as_ref()) {
                        *m += x / n;
                    }
                }
                let mut var = vec![0.0; d];
                for r in rows {
                    for ((v, m), x) in var.iter_mut().zip(&mean).zip(r.as_ref()) {
                        *v += (x - m) * (x - m) / n;
                    }
                }
                overflow_check(rows, var.iter().position(|v| !v.is_finite()), "variance")?;
                let f = var.iter().map(|&v| if v > 0.0 { 1.0 / v.sqrt() } else { 1.0 }).collect();
                (mean, f)
            }
            Scaling::MinMax => {
                let mut lo = vec![f64::INFINITY; d];
                let mut hi = vec![f64::NEG_INFINITY; d];
                for r in rows {
                    for (j, &x) in r.as_ref().iter().enumerate() {
                        lo[j] = lo[j].min(x);
                        hi[j] = hi[j].max(x);
                    }
                }
                overflow_check(
                    rows,
                    lo.iter().zip(&hi).position(|(&l, &h)| !(h - l).is_finite()),
                    "range (max - min)",
                )?;
                let f = lo.iter().zip(&hi).map(|(&l, &h)| if h > l { 1.0 / (h - l) } else { 1.0 }).collect();
                (lo, f)
            }
        };
        Ok(Scaler { offset, factor })
    }

    /// Input dimension.
    pub fn dim(&self) -> usize {
        self.offset.len()
    }

    /// Applies the scaling.
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] for a vector of the wrong length.
    pub fn transform(&self, x: &[f64]) -> Result<Vec<f64>> {
        if x.len() != self.dim() {
            return Err(Error::dim("vector to scale", self.dim(), x.len()));
        }
        Ok(x.iter().zip(&self.offset).zip(&self.factor).map(|((x, o), f)| (x - o) * f).collect())
    }
}

/// If `feature` is `Some(j)`, the error saying that the training `statistic` of feature `j`
/// overflows, with the row holding its largest absolute value.
fn overflow_check<V: AsRef<[f64]>>(rows: &[V], feature: Option<usize>, statistic: &str) -> Result<()> {
    let Some(j) = feature else { return Ok(()) };
    let (row, value) = rows
        .iter()
        .enumerate()
        .map(|(i, r)| (i, r.as_ref()[j]))
        .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
        .unwrap_or((0, f64::NAN));
    Err(Error::NonFinite {
        what: format!(
            "{statistic} of feature {j} of the training rows overflows (largest value {value:e} at training row {row}; scale the features first)"
        ),
        value: f64::INFINITY,
    })
}

fn check_rows<V: AsRef<[f64]>>(rows: &[V]) -> Result<usize> {
    let first = rows.first().ok_or_else(|| Error::param("rows", "cannot fit on no rows"))?;
    let d = first.as_ref().len();
    for (i, r) in rows.iter().enumerate() {
        let r = r.as_ref();
        if r.len() != d {
            return Err(Error::dim(format!("training row {i}"), d, r.len()));
        }
        if let Some(&v) = r.iter().find(|v| !v.is_finite()) {
            return Err(Error::NonFinite { what: format!("training row {i}"), value: v });
        }
    }
    Ok(d)
}

/// Principal component analysis fitted on training rows.
///
/// With the training rows `x_1..x_n` (dimension `d`), mean `mu` and covariance
/// `C = (1/n) sum_i (x_i - mu)(x_i - mu)^T`, the eigendecomposition `C = U diag(lambda) U^T`
/// (faer's self-adjoint eigensolver) gives the components: the `k` eigenvectors of largest eigenvalue,
/// each signed so that its largest-magnitude entry is positive (which makes the result deterministic).
/// The transform is `y = U_k^T (x - mu)`; `explained_variance()[f] = lambda_f`.
#[derive(Debug, Clone, PartialEq)]
pub struct Pca {
    mean: Vec<f64>,
    components: Vec<Vec<f64>>,
    explained_variance: Vec<f64>,
}

impl Pca {
    /// Fits `k` components on `rows`; `k` is clamped to `d` (the input dimension).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for no rows or `k == 0`; [`Error::DimensionMismatch`] or
    /// [`Error::NonFinite`] for malformed rows, or rows so large that the covariance overflows
    /// (naming the feature and the row); [`Error::LinearAlgebra`] if the eigensolver fails.
    ///
    /// ```
    /// // Points on the line y = 2x: one component carries all the variance.
    /// let rows: Vec<Vec<f64>> = (0..10).map(|i| vec![i as f64, 2.0 * i as f64]).collect();
    /// let pca = datasets::features::Pca::fit(&rows, 2)?;
    /// assert!(pca.explained_variance()[1].abs() < 1e-9);
    /// let c = &pca.components()[0];
    /// assert!((c[1] / c[0] - 2.0).abs() < 1e-9);
    /// # Ok::<(), datasets::Error>(())
    /// ```
    pub fn fit<V: AsRef<[f64]>>(rows: &[V], k: usize) -> Result<Self> {
        let d = check_rows(rows)?;
        if k == 0 {
            return Err(Error::param("k", "PCA needs at least one component"));
        }
        let k = k.min(d);
        let n = rows.len();
        let mut mean = vec![0.0; d];
        for r in rows {
            for (m, x) in mean.iter_mut().zip(r.as_ref()) {
                *m += x / n as f64;
            }
        }
        let x = Mat::<f64>::from_fn(n, d, |i, j| rows[i].as_ref()[j] - mean[j]);
        let cov = x.transpose() * &x * faer::Scale(1.0 / n as f64);
        let bad = (0..d).find(|&j| (0..d).any(|i| !cov[(i, j)].is_finite()));
        overflow_check(rows, bad, "covariance")?;
        let eig = cov
            .self_adjoint_eigen(faer::Side::Lower)
            .map_err(|e| Error::LinearAlgebra { message: format!("self-adjoint eigendecomposition: {e:?}") })?;
        let (u, s) = (eig.U(), eig.S().column_vector());
        // Eigenvalues come in nondecreasing order: take the last k, largest first.
        let mut components = Vec::with_capacity(k);
        let mut explained_variance = Vec::with_capacity(k);
        for c in (d - k..d).rev() {
            let mut v: Vec<f64> = (0..d).map(|i| u[(i, c)]).collect();
            let big = v.iter().copied().fold(0.0f64, |a, b| if b.abs() > a.abs() { b } else { a });
            if big < 0.0 {
                v.iter_mut().for_each(|x| *x = -*x);
            }
            components.push(v);
            explained_variance.push(s[c].max(0.0));
        }
        Ok(Pca { mean, components, explained_variance })
    }

    /// Number of components.
    pub fn k(&self) -> usize {
        self.components.len()
    }
    /// Input dimension.
    pub fn dim(&self) -> usize {
        self.mean.len()
    }
    /// The training mean.
    pub fn mean(&self) -> &[f64] {
        &self.mean
    }
    /// The components (unit vectors, largest variance first).
    pub fn components(&self) -> &[Vec<f64>] {
        &self.components
    }
    /// The variance of the training data along each component.
    pub fn explained_variance(&self) -> &[f64] {
        &self.explained_variance
    }

    /// Projects `x` onto the components.
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] for a vector of the wrong length.
    ///
    /// ```
    /// let pca = datasets::features::Pca::fit(&[vec![0.0, 0.0], vec![2.0, 0.0]], 1)?;
    /// assert_eq!(pca.transform(&[3.0, 5.0])?, vec![2.0]);
    /// # Ok::<(), datasets::Error>(())
    /// ```
    pub fn transform(&self, x: &[f64]) -> Result<Vec<f64>> {
        if x.len() != self.dim() {
            return Err(Error::dim("vector to project", self.dim(), x.len()));
        }
        Ok(self
            .components
            .iter()
            .map(|c| c.iter().zip(x).zip(&self.mean).map(|((c, x), m)| c * (x - m)).sum())
            .collect())
    }
}

/// Which quantizer the pipeline fits for every reduced coordinate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QuantizerSpec {
    /// Uniform `bits`-bit over the training range ([`Quantizer::fit_uniform`]).
    Uniform {
        /// Bits per coordinate (`2^bits` levels).
        bits: u32,
    },
    /// Equal-frequency with `levels` levels ([`Quantizer::fit_equal_frequency`]).
    EqualFrequency {
        /// Number of levels.
        levels: usize,
    },
}

/// Settings of a [`Pipeline`], not yet checked ([`PipelineParams::check`] gives the
/// [`PipelineSpec`] that [`Pipeline::fit`] takes).
///
/// ```
/// use datasets::features::{PipelineParams, QuantizerSpec, Scaling};
/// let spec = PipelineParams::paper_vehicles().scaling(Scaling::MinMax).pca_dims(Some(8)).check()?;
/// assert_eq!(spec.params().pca_dims, Some(8));
/// assert!(PipelineParams::paper_vehicles().quantizer(QuantizerSpec::Uniform { bits: 17 }).check().is_err());
/// # Ok::<(), datasets::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PipelineParams {
    /// Scaling of the raw features.
    pub scaling: Scaling,
    /// Number of PCA dimensions per sensor (clamped to the sensor's dimension); `None` keeps the
    /// scaled features.
    pub pca_dims: Option<usize>,
    /// The per-coordinate quantizer.
    pub quantizer: QuantizerSpec,
}

impl PipelineParams {
    /// The paper's vehicle setting: standardize, 20-dimensional PCA, 8-level (3-bit) uniform.
    ///
    /// ```
    /// assert_eq!(datasets::features::PipelineParams::paper_vehicles().pca_dims, Some(20));
    /// ```
    pub fn paper_vehicles() -> Self {
        PipelineParams {
            scaling: Scaling::Standardize,
            pca_dims: Some(20),
            quantizer: QuantizerSpec::Uniform { bits: 3 },
        }
    }

    /// The paper's face setting: standardize, 50-dimensional PCA, 1024 levels (10-bit uniform).
    ///
    /// ```
    /// assert_eq!(datasets::features::PipelineParams::paper_faces().pca_dims, Some(50));
    /// ```
    pub fn paper_faces() -> Self {
        PipelineParams {
            scaling: Scaling::Standardize,
            pca_dims: Some(50),
            quantizer: QuantizerSpec::Uniform { bits: 10 },
        }
    }

    /// Set the scaling of the raw features.
    pub fn scaling(mut self, scaling: Scaling) -> Self {
        self.scaling = scaling;
        self
    }
    /// Set (or with `None` remove) the number of PCA dimensions per sensor.
    pub fn pca_dims(mut self, k: Option<usize>) -> Self {
        self.pca_dims = k;
        self
    }
    /// Set the per-coordinate quantizer.
    pub fn quantizer(mut self, quantizer: QuantizerSpec) -> Self {
        self.quantizer = quantizer;
        self
    }

    /// Check every setting: a positive `pca_dims` (or `None`); a uniform quantizer of `1..=16`
    /// bits or an equal-frequency one of at least one level.
    ///
    /// # Errors
    /// [`Error::InvalidSetting`] naming `pca_dims` or `quantizer`.
    pub fn check(&self) -> Result<PipelineSpec> {
        if self.pca_dims == Some(0) {
            return Err(Error::setting("pca_dims", 0, "PCA needs at least one component (or None for no PCA)"));
        }
        match self.quantizer {
            QuantizerSpec::Uniform { bits } if !(1..=16).contains(&bits) => {
                return Err(Error::setting(
                    "quantizer",
                    format!("Uniform {{ bits: {bits} }}"),
                    "bits must be in 1..=16",
                ));
            }
            QuantizerSpec::EqualFrequency { levels: 0 } => {
                return Err(Error::setting("quantizer", "EqualFrequency { levels: 0 }", "needs at least one level"));
            }
            _ => {}
        }
        Ok(PipelineSpec { params: *self })
    }
}

impl Default for PipelineParams {
    /// [`PipelineParams::paper_vehicles`].
    fn default() -> Self {
        PipelineParams::paper_vehicles()
    }
}

/// Checked pipeline settings ([`PipelineParams::check`]): what [`Pipeline::fit`] takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PipelineSpec {
    params: PipelineParams,
}

impl PipelineSpec {
    /// The checked settings.
    pub fn params(&self) -> &PipelineParams {
        &self.params
    }
}

/// The fitted transform of one sensor.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorPipeline {
    /// Scaling of the raw features.
    pub scaler: Scaler,
    /// PCA, if any.
    pub pca: Option<Pca>,
    /// One quantizer per reduced coordinate.
    pub quantizers: Vec<Quantizer>,
}

impl SensorPipeline {
    /// Scales and projects a raw feature vector.
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] for a vector of the wrong length.
    pub fn reduce(&self, x: &[f64]) -> Result<Vec<f64>> {
        let y = self.scaler.transform(x)?;
        match &self.pca {
            Some(p) => p.transform(&y),
            None => Ok(y),
        }
    }

    /// Scales, projects and quantizes a raw feature vector.
    ///
    /// # Errors
    /// As [`SensorPipeline::reduce`]; [`Error::DimensionMismatch`] if the pipeline does not have
    /// one quantizer per reduced feature.
    ///
    /// ```
    /// use datasets::features::{Pipeline, PipelineParams, QuantizerSpec, Scaling};
    /// use datasets::{Dataset, Sample, Sensor};
    /// let samples = (0..4).map(|i| Sample { class: i / 2, view: 0, features: vec![vec![i as f64]], group: i }).collect();
    /// let d = Dataset::new("line", vec!["a".into(), "b".into()], 1, vec![Sensor::new("x", 1)], samples)?;
    /// let cfg = PipelineParams { scaling: Scaling::None, pca_dims: None, quantizer: QuantizerSpec::Uniform { bits: 2 } };
    /// let p = Pipeline::fit(&d, &[0, 1, 2, 3], &cfg.check()?)?; // range [0, 3], cells 0.75 wide
    /// assert_eq!(p.sensors()[0].encode(&[1.0])?, vec![1]);
    /// assert_eq!(p.sensors()[0].encode(&[-5.0])?, vec![0]);          // clamped
    /// assert!(p.sensors()[0].encode(&[1.0, 2.0]).is_err());
    /// # Ok::<(), datasets::Error>(())
    /// ```
    pub fn encode(&self, x: &[f64]) -> Result<Vec<usize>> {
        let y = self.reduce(x)?;
        // The fields are public: a pipeline assembled by hand could disagree with itself.
        if y.len() != self.quantizers.len() {
            return Err(Error::dim(
                "quantizers of a sensor pipeline (one per reduced feature)",
                y.len(),
                self.quantizers.len(),
            ));
        }
        y.iter().zip(&self.quantizers).map(|(&y, q)| q.quantize(y)).collect()
    }
}

/// A per-sensor feature pipeline fitted on the training part of a data set.
#[derive(Debug, Clone, PartialEq)]
pub struct Pipeline {
    sensors: Vec<SensorPipeline>,
}

impl Pipeline {
    /// Fits scaling, PCA and quantizers for every sensor on the samples listed in `train` only
    /// (all views together).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if `train` is empty; [`Error::OutOfRange`] for a bad index;
    /// [`Error::OneClass`] if every training sample has the same class (a recogniser trained so
    /// is right by construction and its accuracy means nothing); the errors of [`Pca::fit`] and
    /// of the quantizer fits (every setting was checked by [`PipelineParams::check`]).
    ///
    /// ```
    /// use rand::SeedableRng;
    /// use datasets::features::{Pipeline, PipelineParams};
    /// let cfg = datasets::synthetic::VehicleParams { samples_per_cell: 5, ..datasets::synthetic::VehicleParams::cvdome_like() };
    /// let d = datasets::synthetic::vehicles(&cfg.check()?, &mut rand::rngs::StdRng::seed_from_u64(0))?;
    /// let split = d.split(0.3, &mut rand::rngs::StdRng::seed_from_u64(0))?;
    /// let p = Pipeline::fit(&d, &split.train, &PipelineParams::paper_vehicles().check()?)?;
    /// assert_eq!((p.n_features(0)?, p.levels(0, 0)?), (20, 8));
    /// # Ok::<(), datasets::Error>(())
    /// ```
    pub fn fit(data: &Dataset, train: &[usize], spec: &PipelineSpec) -> Result<Self> {
        let config = spec.params();
        if train.is_empty() {
            return Err(Error::param("train", "cannot fit a pipeline on no samples"));
        }
        let samples = train
            .iter()
            .map(|&i| data.samples().get(i).ok_or_else(|| Error::out_of_range("sample", i, data.len())))
            .collect::<Result<Vec<&Sample>>>()?;
        if samples.iter().all(|x| x.class == samples[0].class) {
            return Err(Error::OneClass {
                part: "the training part".into(),
                class_name: data.class_names()[samples[0].class].clone(),
                n_samples: samples.len(),
            });
        }
        let mut sensors = Vec::with_capacity(data.n_sensors());
        for s in 0..data.n_sensors() {
            let raw: Vec<&[f64]> = samples.iter().map(|x| x.features[s].as_slice()).collect();
            let scaler = Scaler::fit(&raw, config.scaling)?;
            let scaled = raw.iter().map(|x| scaler.transform(x)).collect::<Result<Vec<_>>>()?;
            let (pca, reduced) = match config.pca_dims {
                Some(k) => {
                    let pca = Pca::fit(&scaled, k)?;
                    let r = scaled.iter().map(|x| pca.transform(x)).collect::<Result<Vec<_>>>()?;
                    (Some(pca), r)
                }
                None => (None, scaled),
            };
            let dim = reduced[0].len();
            let quantizers = (0..dim)
                .map(|f| {
                    let col: Vec<f64> = reduced.iter().map(|r| r[f]).collect();
                    match config.quantizer {
                        QuantizerSpec::Uniform { bits } => Quantizer::fit_uniform(&col, bits),
                        QuantizerSpec::EqualFrequency { levels } => Quantizer::fit_equal_frequency(&col, levels),
                    }
                })
                .collect::<Result<Vec<_>>>()?;
            sensors.push(SensorPipeline { scaler, pca, quantizers });
        }
        Ok(Pipeline { sensors })
    }

    /// The fitted pipeline of each sensor.
    pub fn sensors(&self) -> &[SensorPipeline] {
        &self.sensors
    }

    fn sensor(&self, s: usize) -> Result<&SensorPipeline> {
        self.sensors.get(s).ok_or_else(|| Error::out_of_range("sensor", s, self.sensors.len()))
    }

    /// Number of reduced (and quantized) features of sensor `s`.
    ///
    /// # Errors
    /// [`Error::OutOfRange`] for a bad sensor.
    pub fn n_features(&self, s: usize) -> Result<usize> {
        Ok(self.sensor(s)?.quantizers.len())
    }

    /// Number of symbols of feature `f` of sensor `s`.
    ///
    /// # Errors
    /// [`Error::OutOfRange`] for a bad sensor or feature.
    pub fn levels(&self, s: usize, f: usize) -> Result<usize> {
        Ok(self.quantizer(s, f)?.levels())
    }

    /// The quantizer of feature `f` of sensor `s`.
    ///
    /// # Errors
    /// [`Error::OutOfRange`] for a bad sensor or feature.
    pub fn quantizer(&self, s: usize, f: usize) -> Result<&Quantizer> {
        let sp = self.sensor(s)?;
        sp.quantizers.get(f).ok_or_else(|| Error::out_of_range("feature", f, sp.quantizers.len()))
    }

    /// The data set with every sensor's features scaled and projected (not quantized): same samples,
    /// same order, sensors renamed `"<name>/pca"` when PCA is on. Useful to quantize with other
    /// quantizers (adaptive quantization) or before [`Dataset::sensors_as_views`].
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] if `data` does not have the sensors the pipeline was fitted on.
    ///
    /// ```
    /// # #[cfg(feature = "mfeat")] {
    /// use rand::SeedableRng;
    /// use datasets::features::{Pipeline, PipelineParams};
    /// let d = datasets::mfeat::load_all()?;
    /// let split = d.split(0.3, &mut rand::rngs::StdRng::seed_from_u64(0))?;
    /// let p = Pipeline::fit(&d, &split.train, &PipelineParams { pca_dims: Some(6), ..PipelineParams::paper_vehicles() }.check()?)?;
    /// let views = p.reduce_dataset(&d)?.sensors_as_views()?;   // six differently informative views
    /// assert_eq!((views.n_views(), views.sensors()[0].dim), (6, 6));
    /// # }
    /// # Ok::<(), datasets::Error>(())
    /// ```
    pub fn reduce_dataset(&self, data: &Dataset) -> Result<Dataset> {
        self.check_sensors(data)?;
        let samples = data
            .samples()
            .iter()
            .map(|x| {
                let features =
                    x.features.iter().zip(&self.sensors).map(|(f, sp)| sp.reduce(f)).collect::<Result<_>>()?;
                Ok(Sample { class: x.class, view: x.view, features, group: x.group })
            })
            .collect::<Result<Vec<_>>>()?;
        let sensors = data
            .sensors()
            .iter()
            .zip(&self.sensors)
            .map(|(s, sp)| {
                let name = if sp.pca.is_some() { format!("{}/pca", s.name) } else { s.name.clone() };
                Sensor::new(name, sp.quantizers.len())
            })
            .collect();
        Dataset::new(data.name(), data.class_names().to_vec(), data.n_views(), sensors, samples)
    }

    fn check_sensors(&self, data: &Dataset) -> Result<()> {
        if data.n_sensors() != self.sensors.len() {
            return Err(Error::dim("number of sensors", self.sensors.len(), data.n_sensors()));
        }
        for (s, sp) in data.sensors().iter().zip(&self.sensors) {
            if s.dim != sp.scaler.dim() {
                return Err(Error::dim(format!("sensor `{}`", s.name), sp.scaler.dim(), s.dim));
            }
        }
        Ok(())
    }

    /// Quantizes every sample of `data` once, so that symbol look-ups are table reads (and observing
    /// the same feature of the same instance at the same view always gives the same symbol).
    ///
    /// # Errors
    /// As [`Pipeline::reduce_dataset`].
    ///
    /// ```
    /// use rand::SeedableRng;
    /// use datasets::features::{Pipeline, PipelineParams};
    /// let mut rng = rand::rngs::StdRng::seed_from_u64(0);
    /// let d = datasets::synthetic::audio_visual(&datasets::synthetic::AudioVisualParams::default().check()?, &mut rng)?;
    /// let split = d.split(0.3, &mut rng)?;
    /// let p = Pipeline::fit(&d, &split.train, &PipelineParams::paper_vehicles().check()?)?;
    /// let enc = p.encode(&d)?;
    /// let inst = d.assemble_instances(&split.test, 5, &mut rng)?;
    /// let o = enc.symbol(&inst[0], 2, 1, 3)?; // view 2, sensor 1 (visual), feature 3
    /// assert!(o < 8);
    /// assert_eq!(o, enc.symbol(&inst[0], 2, 1, 3)?);
    /// # Ok::<(), datasets::Error>(())
    /// ```
    pub fn encode(&self, data: &Dataset) -> Result<Encoded> {
        self.check_sensors(data)?;
        let symbols = data
            .samples()
            .iter()
            .map(|x| {
                x.features
                    .iter()
                    .zip(&self.sensors)
                    .map(|(f, sp)| Ok(sp.encode(f)?.into_iter().map(|v| v as u32).collect()))
                    .collect::<Result<Vec<Vec<u32>>>>()
            })
            .collect::<Result<Vec<_>>>()?;
        let levels = self.sensors.iter().map(|sp| sp.quantizers.iter().map(Quantizer::levels).collect()).collect();
        Ok(Encoded { symbols, levels })
    }
}

/// Every sample of a data set quantized by a [`Pipeline`]: `symbol(sample, sensor, feature)`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Encoded {
    symbols: Vec<Vec<Vec<u32>>>,
    levels: Vec<Vec<usize>>,
}

impl Encoded {
    /// Number of encoded samples.
    pub fn len(&self) -> usize {
        self.symbols.len()
    }
    /// Whether no sample was encoded.
    pub fn is_empty(&self) -> bool {
        self.symbols.is_empty()
    }
    /// Number of levels of feature `f` of sensor `s`, `levels()[s][f]`.
    pub fn levels(&self) -> &[Vec<usize>] {
        &self.levels
    }

    /// The symbols of sample `i`, sensor `s`.
    ///
    /// # Errors
    /// [`Error::OutOfRange`] for a bad sample or sensor.
    pub fn sample_symbols(&self, i: usize, s: usize) -> Result<&[u32]> {
        let x = self.symbols.get(i).ok_or_else(|| Error::out_of_range("sample", i, self.symbols.len()))?;
        x.get(s).map(Vec::as_slice).ok_or_else(|| Error::out_of_range("sensor", s, x.len()))
    }

    /// Symbol counts per (class, view, sensor, feature) over the samples listed in `part` (usually the
    /// training part): the raw material of a generative observation model `O(s', a, o)`.
    ///
    /// # Errors
    /// [`Error::OutOfRange`] for an index of `part` out of range of `data` or of the encoded samples;
    /// [`Error::DimensionMismatch`] if `data` has another number of sensors than was encoded.
    ///
    /// ```
    /// use rand::SeedableRng;
    /// use datasets::features::{Pipeline, PipelineParams};
    /// let mut rng = rand::rngs::StdRng::seed_from_u64(0);
    /// let d = datasets::synthetic::toy_1d(&datasets::synthetic::Toy1dParams::default().check()?, &mut rng)?;
    /// let split = d.split(0.3, &mut rng)?;
    /// let p = Pipeline::fit(&d, &split.train, &PipelineParams { pca_dims: None, ..PipelineParams::paper_vehicles() }.check()?)?;
    /// let counts = p.encode(&d)?.counts(&d, &split.train)?;
    /// let h = counts.get(1, 0, 0, 0)?;            // class 1, view 0, sensor 0, feature 0
    /// assert_eq!((h.len(), h.iter().sum::<u32>()), (8, 140));
    /// # Ok::<(), datasets::Error>(())
    /// ```
    pub fn counts(&self, data: &Dataset, part: &[usize]) -> Result<SymbolCounts> {
        if data.n_sensors() != self.levels.len() {
            return Err(Error::dim("number of sensors", self.levels.len(), data.n_sensors()));
        }
        let mut counts: Vec<Vec<Vec<Vec<Vec<u32>>>>> = (0..data.n_classes())
            .map(|_| {
                (0..data.n_views())
                    .map(|_| self.levels.iter().map(|ls| ls.iter().map(|&l| vec![0u32; l]).collect()).collect())
                    .collect()
            })
            .collect();
        for &i in part {
            let x = data.samples().get(i).ok_or_else(|| Error::out_of_range("sample", i, data.len()))?;
            for (s, hist) in counts[x.class][x.view].iter_mut().enumerate() {
                for (f, &o) in self.sample_symbols(i, s)?.iter().enumerate() {
                    hist[f][o as usize] += 1;
                }
            }
        }
        Ok(SymbolCounts { counts })
    }

    /// The symbol of feature `f` of sensor `s` observed at view `v` of `instance`.
    ///
    /// # Errors
    /// [`Error::OutOfRange`] for a bad view, sensor, feature or sample index.
    pub fn symbol(&self, instance: &Instance, v: usize, s: usize, f: usize) -> Result<usize> {
        let &i = instance.samples.get(v).ok_or_else(|| Error::out_of_range("view", v, instance.samples.len()))?;
        let sym = self.sample_symbols(i, s)?;
        sym.get(f).map(|&x| x as usize).ok_or_else(|| Error::out_of_range("feature", f, sym.len()))
    }
}

/// Symbol histograms `counts[class][view][sensor][feature][symbol]` (see [`Encoded::counts`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SymbolCounts {
    counts: Vec<Vec<Vec<Vec<Vec<u32>>>>>,
}

impl SymbolCounts {
    /// The histogram over symbols of feature `f` of sensor `s` for class `c` at view `v`.
    ///
    /// # Errors
    /// [`Error::OutOfRange`] for any index out of range.
    pub fn get(&self, c: usize, v: usize, s: usize, f: usize) -> Result<&[u32]> {
        let by_view = self.counts.get(c).ok_or_else(|| Error::out_of_range("class", c, self.counts.len()))?;
        let by_sensor = by_view.get(v).ok_or_else(|| Error::out_of_range("view", v, by_view.len()))?;
        let by_feature = by_sensor.get(s).ok_or_else(|| Error::out_of_range("sensor", s, by_sensor.len()))?;
        by_feature.get(f).map(Vec::as_slice).ok_or_else(|| Error::out_of_range("feature", f, by_feature.len()))
    }

    /// Smoothed probability `(n_o + alpha) / (N + alpha L)` of symbol `o` (Laplace smoothing with
    /// pseudo-count `alpha >= 0` over the `L` levels; `N` the histogram's total).
    ///
    /// # Errors
    /// [`Error::OutOfRange`] for any index out of range; [`Error::InvalidParameter`] for a negative
    /// or non-finite `alpha`, or `alpha = 0` with an empty histogram.
    ///
    /// ```
    /// # use rand::SeedableRng;
    /// # use datasets::features::{Pipeline, PipelineParams};
    /// # let mut rng = rand::rngs::StdRng::seed_from_u64(0);
    /// # let d = datasets::synthetic::toy_1d(&datasets::synthetic::Toy1dParams::default().check()?, &mut rng)?;
    /// # let p = Pipeline::fit(&d, &(0..d.len()).collect::<Vec<_>>(), &PipelineParams { pca_dims: None, ..PipelineParams::paper_vehicles() }.check()?)?;
    /// let counts = p.encode(&d)?.counts(&d, &(0..d.len()).collect::<Vec<_>>())?;
    /// let total: f64 = (0..8).map(|o| counts.probability(0, 0, 0, 0, o, 1.0).unwrap()).sum();
    /// assert!((total - 1.0).abs() < 1e-12);
    /// # Ok::<(), datasets::Error>(())
    /// ```
    pub fn probability(&self, c: usize, v: usize, s: usize, f: usize, o: usize, alpha: f64) -> Result<f64> {
        let h = self.get(c, v, s, f)?;
        let n_o = *h.get(o).ok_or_else(|| Error::out_of_range("symbol", o, h.len()))?;
        if !(alpha.is_finite() && alpha >= 0.0) {
            return Err(Error::param("alpha", format!("must be finite and >= 0, got {alpha}")));
        }
        let total: f64 = h.iter().map(|&x| f64::from(x)).sum::<f64>() + alpha * h.len() as f64;
        if total == 0.0 {
            return Err(Error::param("alpha", "alpha = 0 with an empty histogram"));
        }
        Ok((f64::from(n_o) + alpha) / total)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pca_recovers_the_dominant_axis_and_ignores_test_data() {
        let rows: Vec<Vec<f64>> = (0..50).map(|i| vec![(i as f64) * 3.0, ((i * 7) % 5) as f64 * 0.1, 1.0]).collect();
        let p = Pca::fit(&rows, 3).unwrap();
        let c = &p.components()[0];
        assert!(c[0] > 0.999, "{c:?}");
        assert!(p.explained_variance()[0] >= p.explained_variance()[1]);
        assert!(p.explained_variance()[2] < 1e-12);
        // Orthonormal components.
        for a in p.components() {
            for b in p.components() {
                let dot: f64 = a.iter().zip(b).map(|(x, y)| x * y).sum();
                assert!((dot - if std::ptr::eq(a, b) { 1.0 } else { 0.0 }).abs() < 1e-9);
            }
        }
        assert!(Pca::fit(&rows, 0).is_err());
        assert!(Pca::fit::<Vec<f64>>(&[], 1).is_err());
        assert!(p.transform(&[1.0]).is_err());
    }

    proptest::proptest! {
        /// On its training rows, the PCA projection has zero mean, uncorrelated coordinates and
        /// per-coordinate variance equal to the reported eigenvalues, in nonincreasing order.
        #[test]
        fn pca_projection_is_centred_and_decorrelated(
            rows in proptest::collection::vec(proptest::collection::vec(-10.0f64..10.0, 4), 3..30),
            k in 1usize..6,
        ) {
            let p = Pca::fit(&rows, k).unwrap();
            proptest::prop_assert_eq!(p.k(), k.min(4));
            let y: Vec<Vec<f64>> = rows.iter().map(|r| p.transform(r).unwrap()).collect();
            let n = rows.len() as f64;
            let ev = p.explained_variance();
            proptest::prop_assert!(ev.windows(2).all(|w| w[0] >= w[1] - 1e-9));
            for a in 0..p.k() {
                let mean: f64 = y.iter().map(|r| r[a]).sum::<f64>() / n;
                proptest::prop_assert!(mean.abs() < 1e-8);
                for b in 0..p.k() {
                    let cov: f64 = y.iter().map(|r| r[a] * r[b]).sum::<f64>() / n;
                    let expected = if a == b { ev[a] } else { 0.0 };
                    proptest::prop_assert!((cov - expected).abs() < 1e-7 * (1.0 + ev[0]), "cov[{}][{}] = {} vs {}", a, b, cov, expected);
                }
            }
        }
    }

    #[test]
    fn standardize_gives_zero_mean_unit_variance() {
        let rows: Vec<Vec<f64>> = (0..20).map(|i| vec![i as f64, 5.0]).collect();
        let s = Scaler::fit(&rows, Scaling::Standardize).unwrap();
        let t: Vec<Vec<f64>> = rows.iter().map(|r| s.transform(r).unwrap()).collect();
        let mean: f64 = t.iter().map(|r| r[0]).sum::<f64>() / 20.0;
        let var: f64 = t.iter().map(|r| r[0] * r[0]).sum::<f64>() / 20.0;
        assert!(mean.abs() < 1e-12 && (var - 1.0).abs() < 1e-12);
        assert!(t.iter().all(|r| r[1] == 0.0));
    }

    #[test]
    fn bad_pipeline_settings_are_named() {
        let name = |p: PipelineParams| match p.check() {
            Err(Error::InvalidSetting { name, .. }) => name,
            other => panic!("{other:?}"),
        };
        let v = PipelineParams::paper_vehicles;
        assert_eq!(name(v().pca_dims(Some(0))), "pca_dims");
        for bits in [0, 17, u32::MAX] {
            assert_eq!(name(v().quantizer(QuantizerSpec::Uniform { bits })), "quantizer");
        }
        assert_eq!(name(v().quantizer(QuantizerSpec::EqualFrequency { levels: 0 })), "quantizer");
        assert!(v().pca_dims(None).check().is_ok() && PipelineParams::paper_faces().check().is_ok());
        assert_eq!(PipelineParams::default(), v());
    }

    proptest::proptest! {
        #[test]
        fn valid_pipeline_settings_check(
            k in proptest::option::of(1usize..1000), bits in 1u32..=16, levels in 1usize..10_000, uniform: bool,
        ) {
            let quantizer = if uniform { QuantizerSpec::Uniform { bits } } else { QuantizerSpec::EqualFrequency { levels } };
            for scaling in [Scaling::None, Scaling::Standardize, Scaling::MinMax] {
                let p = PipelineParams { scaling, pca_dims: k, quantizer };
                proptest::prop_assert_eq!(p.check().map(|s| *s.params()).ok(), Some(p));
            }
        }
    }
}
