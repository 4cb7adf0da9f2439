//! Synthetic data with the structure of the paper's data sets (which we may not ship).
//!
//! Every generator draws its "world" (class signatures) and then its samples from the caller's RNG,
//! so one seed gives one data set. Angles are in radians; view bin `v` of `V` covers azimuths
//! `[2 pi v / V, 2 pi (v + 1) / V)`, and each sample's azimuth is drawn uniformly inside its bin.
//!
//! # Multi-view vehicles ([`vehicles`])
//! For class `c`, feature `j` and azimuth `theta`:
//!
//! `x_j = w(theta) f_{c,j}(theta) + g_j(theta) + sigma e_j`, `e_j ~ N(0, 1)`,
//!
//! * `f_{c,j}(theta) = sum_{h=0..H} a_{c,j,h} cos(h theta) + b_{c,j,h} sin(h theta)`: the class
//!   signature, a smooth (band-limited) function of the angle, `a, b ~ N(0, 1/(1+h)^2)`;
//! * `g_j(theta)`: the same form with coefficients `~ N(0, s_g^2/(1+h)^2)`, common to all classes
//!   (how the look of any vehicle changes with the angle: varies, but does not discriminate);
//! * `w(theta) = w_min + (1 - w_min) ((1 + cos(theta - theta*_c)) / 2)^p`: the informativeness of
//!   the angle, 1 at the class's best azimuth `theta*_c` and `w_min` opposite it, so some views are
//!   far more informative than others. `theta*_c = theta* + Δ c / C`: with the spread `Δ = 0` (the
//!   presets) every class has the same best side; with `Δ > 0` each class has its own, as a real
//!   vehicle's distinctive parts (a gun barrel, a loading ramp) show from its own directions.
//!
//! ## Captures: views of one physical vehicle ([`VehicleParams::capture_scale`])
//! With `capture_scale = sigma_u > 0` the samples come in *captures*, one physical vehicle seen from
//! every view bin, and every sample of capture `u` gets one more term:
//!
//! `x_j = w(theta) f_{c,j}(theta) + g_j(theta) + sigma_u sum_{k=1..r} L_{j,k}(theta) u_k + sigma e_j`,
//! `u ~ N(0, I_r)` drawn once per capture,
//!
//! * `L_{j,k}(theta)`: loadings of the same band-limited form as `f` (coefficients
//!   `~ N(0, 1/(1+h)^2)`), drawn once per data set and common to all classes. The latent `u`
//!   stands for what one vehicle carries into all its views (articulation, turret angle, attached
//!   equipment, paint): it does not discriminate the classes, but it is shared by the views of one
//!   capture, so two views of one instance are correlated beyond their class. A classifier of a
//!   pair of views can model (and discount) it; a sum of single-view scores cannot.
//! * `r = capture_rank`; the azimuth of each view is still drawn uniformly inside its bin, and the
//!   noise `e` independently for every sample.
//!
//! With `sigma_u = 0` (every preset) no loading or latent is drawn and the data are those of the
//! model above, bit for bit.
//!
//! [`VehicleParams::mstar_like`] (10 classes, 12 views, 128 features) and
//! [`VehicleParams::cvdome_like`] (8 classes, 6 views, 100 samples per cell as the paper's 70 + 30)
//! are meant for the paper's pipeline: PCA to 20 dimensions, then 8-level quantization.
//!
//! # Audio-visual vehicles ([`audio_visual`])
//! Two sensors of one capture. `"visual"`: the vehicle model above. `"audio"`: `n_audio` MFCC-like
//! coefficients `y_j = r_{c,v} m_{c,j} + sigma_a e_j`, with class engine signatures
//! `m_{c,j} ~ N(0, 1/(1+j)^2)` (cepstra decay with the coefficient index) and a per-class, per-view
//! attenuation `r_{c,v} ~ U(r_min, 1)` (the sound is attenuated differently in each direction,
//! as in the paper's CVDOME extension), and a large `sigma_a`: a weak sensor, meant to be cheap in
//! the models built on top, beside a strong, costly visual one.
//!
//! # One-dimensional toy of Fig. 5 / Table 5 ([`toy_1d`])
//! Three classes on `[0, 1]`, one view, one feature:
//! with probability `1 - beta`, `x ~ U(0, 1)` (the same for every class); with probability `beta`,
//! `x ~ N(mu_c, s^2)` clamped to `[0, 1]`, `mu_c = (2c + 1) / 16` (1/16, 3/16, 5/16). All class
//! information lies in `[0, 3/8)`: a 1-bit uniform quantizer (cut at 1/2) cannot separate the classes,
//! a 2-bit one (cuts at 1/4, 1/2, 3/4) separates only partly, a 3-bit one separates all three but
//! spends five of its eight cells on the uninformative right part.

use rand::{Rng, RngExt};
use rand_distr::StandardNormal;

use crate::dataset::{Dataset, Sample, Sensor};
use crate::error::{Error, Result};

/// Settings of [`vehicles`] (symbols as in the module docs), not yet checked
/// ([`VehicleParams::check`] gives the [`VehicleSpec`] that [`vehicles`] takes).
///
/// ```
/// use datasets::synthetic::VehicleParams;
/// let spec = VehicleParams::mstar_like().samples_per_cell(5).sharpness(8.0).check()?;
/// assert_eq!((spec.params().samples_per_cell, spec.params().sharpness), (5, 8.0));
/// assert!(VehicleParams::mstar_like().noise(f64::NAN).check().is_err());
/// # Ok::<(), datasets::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleParams {
    /// Data set name.
    pub name: String,
    /// Number of classes `C`.
    pub n_classes: usize,
    /// Number of view bins `V`.
    pub n_views: usize,
    /// Feature dimension `D`.
    pub dim: usize,
    /// Samples per (class, view) cell.
    pub samples_per_cell: usize,
    /// Highest harmonic `H` of the angle functions (smoothness).
    pub harmonics: usize,
    /// Noise standard deviation `sigma`.
    pub noise: f64,
    /// Scale `s_g` of the class-independent angle effect.
    pub shared_scale: f64,
    /// Informativeness floor `w_min` in `[0, 1]`.
    pub min_informativeness: f64,
    /// Exponent `p >= 0` of the informativeness profile (larger: fewer informative views).
    pub sharpness: f64,
    /// Best azimuth `theta*` in degrees.
    pub best_azimuth_deg: f64,
    /// Spread `Δ` in degrees of the classes' best azimuths: class `c` is most informative at
    /// `theta*_c = theta* + Δ c / C`. With 0 every class shares `theta*` (one best side for all); with
    /// 360 the classes' best sides are spread evenly around the vehicle, so which view is worth
    /// reading depends on the class.
    pub class_azimuth_spread_deg: f64,
    /// Scale `sigma_u >= 0` of the capture latent (module docs, "Captures"). With 0 (every preset)
    /// every sample is drawn on its own, in its own group; with `sigma_u > 0`, [`vehicles`] draws
    /// `samples_per_cell` captures per class, each one sample per view sharing one latent and one
    /// [`crate::Sample::group`].
    pub capture_scale: f64,
    /// Dimension `r` of the capture latent `u` (used only when `capture_scale > 0`, then `>= 1`).
    pub capture_rank: usize,
}

impl VehicleParams {
    /// MSTAR-like: 10 classes, 12 views, 128 features, 40 samples per cell.
    ///
    /// ```
    /// let c = datasets::synthetic::VehicleParams::mstar_like();
    /// assert_eq!((c.n_classes, c.n_views), (10, 12));
    /// ```
    pub fn mstar_like() -> Self {
        VehicleParams {
            name: "synthetic MSTAR-like vehicles".into(),
            n_classes: 10,
            n_views: 12,
            dim: 128,
            samples_per_cell: 40,
            harmonics: 3,
            noise: 3.0,
            shared_scale: 1.0,
            min_informativeness: 0.3,
            sharpness: 2.0,
            best_azimuth_deg: 15.0,
            class_azimuth_spread_deg: 0.0,
            capture_scale: 0.0,
            capture_rank: 4,
        }
    }

    /// CVDOME-like: 8 classes, 6 views, 128 features, 100 samples per cell.
    ///
    /// ```
    /// let c = datasets::synthetic::VehicleParams::cvdome_like();
    /// assert_eq!((c.n_classes, c.n_views, c.samples_per_cell), (8, 6, 100));
    /// ```
    pub fn cvdome_like() -> Self {
        VehicleParams {
            name: "synthetic CVDOME-like vehicles".into(),
            n_classes: 8,
            n_views: 6,
            samples_per_cell: 100,
            best_azimuth_deg: 30.0,
            ..VehicleParams::mstar_like()
        }
    }

    /// Set the data set name.
    pub fn name(mut self, name: impl Into<String>) -> Self {
        self.name = name.into();
        self
    }
    /// Set the number of classes `C`.
    pub fn n_classes(mut self, v: usize) -> Self {
        self.n_classes = v;
        self
    }
    /// Set the number of view bins `V`.
    pub fn n_views(mut self, v: usize) -> Self {
        self.n_views = v;
        self
    }
    /// Set the feature dimension `D`.
    pub fn dim(mut self, v: usize) -> Self {
        self.dim = v;
        self
    }
    /// Set the samples per (class, view) cell.
    pub fn samples_per_cell(mut self, v: usize) -> Self {
        self.samples_per_cell = v;
        self
    }
    /// Set the highest harmonic `H`.
    pub fn harmonics(mut self, v: usize) -> Self {
        self.harmonics = v;
        self
    }
    /// Set the noise standard deviation `sigma`.
    pub fn noise(mut self, v: f64) -> Self {
        self.noise = v;
        self
    }
    /// Set the scale `s_g` of the class-independent angle effect.
    pub fn shared_scale(mut self, v: f64) -> Self {
        self.shared_scale = v;
        self
    }
    /// Set the informativeness floor `w_min`.
    pub fn min_informativeness(mut self, v: f64) -> Self {
        self.min_informativeness = v;
        self
    }
    /// Set the exponent `p` of the informativeness profile.
    pub fn sharpness(mut self, v: f64) -> Self {
        self.sharpness = v;
        self
    }
    /// Set the best azimuth `theta*` in degrees.
    pub fn best_azimuth_deg(mut self, v: f64) -> Self {
        self.best_azimuth_deg = v;
        self
    }
    /// Set the spread `Δ` in degrees of the classes' best azimuths.
    pub fn class_azimuth_spread_deg(mut self, v: f64) -> Self {
        self.class_azimuth_spread_deg = v;
        self
    }
    /// Set the scale `sigma_u` of the capture latent.
    pub fn capture_scale(mut self, v: f64) -> Self {
        self.capture_scale = v;
        self
    }
    /// Set the dimension `r` of the capture latent.
    pub fn capture_rank(mut self, v: usize) -> Self {
        self.capture_rank = v;
        self
    }

    /// Check every setting: positive class, view and feature counts and samples per cell; a
    /// finite non-negative noise, shared scale, sharpness and capture scale; finite azimuths; an
    /// informativeness floor in `[0, 1]`; a positive capture rank when the capture scale is
    /// positive; and a data set whose number of values fits in memory's address range.
    ///
    /// ```
    /// use datasets::synthetic::VehicleParams;
    /// let e = VehicleParams::cvdome_like().capture_scale(1.0).capture_rank(0).check().unwrap_err();
    /// assert!(matches!(e, datasets::Error::InvalidSetting { ref name, .. } if name == "capture_rank"), "{e}");
    /// ```
    ///
    /// # Errors
    /// [`Error::InvalidSetting`] naming the first bad setting.
    pub fn check(&self) -> Result<VehicleSpec> {
        positive("n_classes", self.n_classes)?;
        positive("n_views", self.n_views)?;
        positive("dim", self.dim)?;
        positive("samples_per_cell", self.samples_per_cell)?;
        nonneg_finite("noise", self.noise)?;
        nonneg_finite("shared_scale", self.shared_scale)?;
        nonneg_finite("sharpness", self.sharpness)?;
        finite("best_azimuth_deg", self.best_azimuth_deg)?;
        finite("class_azimuth_spread_deg", self.class_azimuth_spread_deg)?;
        nonneg_finite("capture_scale", self.capture_scale)?;
        if self.capture_scale > 0.0 && self.capture_rank == 0 {
            return Err(Error::setting(
                "capture_rank",
                0,
                format!("must be positive when capture_scale > 0 (capture_scale = {})", self.capture_scale),
            ));
        }
        unit_interval("min_informativeness", self.min_informativeness)?;
        let values = [self.n_classes, self.n_views, self.samples_per_cell, self.dim]
            .into_iter()
            .try_fold(1usize, usize::checked_mul);
        if values.is_none() {
            return Err(Error::setting(
                "samples_per_cell",
                self.samples_per_cell,
                format!(
                    "{} classes x {} views x {} samples x {} features overflow usize",
                    self.n_classes, self.n_views, self.samples_per_cell, self.dim
                ),
            ));
        }
        Ok(VehicleSpec { params: self.clone() })
    }

    /// The informativeness `w(theta)` of azimuth `theta` (radians).
    ///
    /// ```
    /// let c = datasets::synthetic::VehicleParams::mstar_like();
    /// assert!((c.informativeness(15f64.to_radians()) - 1.0).abs() < 1e-12);
    /// assert!((c.informativeness(195f64.to_radians()) - c.min_informativeness).abs() < 1e-12);
    /// ```
    pub fn informativeness(&self, theta: f64) -> f64 {
        self.informativeness_at(theta, self.best_azimuth_deg.to_radians())
    }

    /// The informativeness `w_c(theta)` of azimuth `theta` (radians) for class `class`, most
    /// informative at `theta*_c` (see [`VehicleParams::class_azimuth_spread_deg`]).
    ///
    /// ```
    /// let c = datasets::synthetic::VehicleParams { class_azimuth_spread_deg: 360.0, ..datasets::synthetic::VehicleParams::mstar_like() };
    /// // Class 5 of 10 is best half way round from class 0.
    /// assert!((c.class_informativeness(5, 195f64.to_radians()) - 1.0).abs() < 1e-12);
    /// assert_eq!(c.class_informativeness(0, 0.3), c.informativeness(0.3));
    /// ```
    pub fn class_informativeness(&self, class: usize, theta: f64) -> f64 {
        let shift = self.class_azimuth_spread_deg * class as f64 / self.n_classes.max(1) as f64;
        self.informativeness_at(theta, (self.best_azimuth_deg + shift).to_radians())
    }

    fn informativeness_at(&self, theta: f64, best: f64) -> f64 {
        let w = self.min_informativeness;
        w + (1.0 - w) * ((1.0 + (theta - best).cos()) / 2.0).powf(self.sharpness)
    }
}

impl Default for VehicleParams {
    /// [`VehicleParams::mstar_like`].
    fn default() -> Self {
        VehicleParams::mstar_like()
    }
}

/// Checked vehicle settings ([`VehicleParams::check`]): what [`vehicles`] takes.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleSpec {
    params: VehicleParams,
}

impl VehicleSpec {
    /// The checked settings.
    pub fn params(&self) -> &VehicleParams {
        &self.params
    }
}

fn positive(name: &str, v: usize) -> Result<()> {
    if v == 0 { Err(Error::setting(name, 0, "must be positive")) } else { Ok(()) }
}

fn finite(name: &str, v: f64) -> Result<()> {
    if v.is_finite() { Ok(()) } else { Err(Error::setting(name, v, "must be finite")) }
}

fn nonneg_finite(name: &str, v: f64) -> Result<()> {
    if v.is_finite() && v >= 0.0 { Ok(()) } else { Err(Error::setting(name, v, "must be finite and >= 0")) }
}

fn unit_interval(name: &str, v: f64) -> Result<()> {
    if (0.0..=1.0).contains(&v) { Ok(()) } else { Err(Error::setting(name, v, "must lie in [0, 1]")) }
}

fn normal<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    rng.sample(StandardNormal)
}

/// Band-limited functions of the angle: `coef[j][h] = (a, b)`.
struct AngleFunctions {
    coef: Vec<Vec<(f64, f64)>>,
}

impl AngleFunctions {
    fn draw<R: Rng + ?Sized>(dim: usize, harmonics: usize, scale: f64, rng: &mut R) -> Self {
        let coef = (0..dim)
            .map(|_| {
                (0..=harmonics)
                    .map(|h| {
                        let s = scale / (1.0 + h as f64);
                        (s * normal(rng), s * normal(rng))
                    })
                    .collect()
            })
            .collect();
        AngleFunctions { coef }
    }

    fn eval(&self, theta: f64, out: &mut [f64], weight: f64) {
        for (o, c) in out.iter_mut().zip(&self.coef) {
            let v: f64 = c
                .iter()
                .enumerate()
                .map(|(h, (a, b))| a * (h as f64 * theta).cos() + b * (h as f64 * theta).sin())
                .sum();
            *o += weight * v;
        }
    }
}

/// The vehicle world: class signatures and the shared angle effect.
struct VehicleWorld {
    classes: Vec<AngleFunctions>,
    shared: AngleFunctions,
}

impl VehicleWorld {
    fn draw<R: Rng + ?Sized>(cfg: &VehicleParams, rng: &mut R) -> Self {
        let classes = (0..cfg.n_classes).map(|_| AngleFunctions::draw(cfg.dim, cfg.harmonics, 1.0, rng)).collect();
        let shared = AngleFunctions::draw(cfg.dim, cfg.harmonics, cfg.shared_scale, rng);
        VehicleWorld { classes, shared }
    }

    fn sample<R: Rng + ?Sized>(&self, cfg: &VehicleParams, class: usize, view: usize, rng: &mut R) -> Vec<f64> {
        self.sample_with(cfg, class, view, |_, _| {}, rng)
    }

    /// One sample; `extra(theta, x)` adds further terms at the drawn azimuth (no RNG use of its own).
    fn sample_with<R: Rng + ?Sized>(
        &self,
        cfg: &VehicleParams,
        class: usize,
        view: usize,
        extra: impl FnOnce(f64, &mut [f64]),
        rng: &mut R,
    ) -> Vec<f64> {
        let theta = std::f64::consts::TAU * (view as f64 + rng.random::<f64>()) / cfg.n_views as f64;
        let mut x: Vec<f64> = (0..cfg.dim).map(|_| cfg.noise * normal(rng)).collect();
        self.classes[class].eval(theta, &mut x, cfg.class_informativeness(class, theta));
        self.shared.eval(theta, &mut x, 1.0);
        extra(theta, &mut x);
        x
    }
}

/// The capture loadings `L_{., k}`, `k = 1..r` (module docs, "Captures").
struct CaptureLoadings {
    loadings: Vec<AngleFunctions>,
}

impl CaptureLoadings {
    fn draw<R: Rng + ?Sized>(cfg: &VehicleParams, rng: &mut R) -> Self {
        let loadings = (0..cfg.capture_rank).map(|_| AngleFunctions::draw(cfg.dim, cfg.harmonics, 1.0, rng)).collect();
        CaptureLoadings { loadings }
    }

    /// Adds `scale sum_k L_{j,k}(theta) u_k` to every `x_j`.
    fn add(&self, theta: f64, u: &[f64], scale: f64, x: &mut [f64]) {
        for (l, &uk) in self.loadings.iter().zip(u) {
            l.eval(theta, x, scale * uk);
        }
    }
}

/// Generates multi-view vehicles (formulas in the module docs); one sensor `"radar"` of dimension
/// `dim`, `samples_per_cell` samples for every (class, view).
///
/// * `capture_scale == 0`: independent samples ordered by class, then view, then sample; sample `i`
///   is in group `i`.
/// * `capture_scale > 0`: `samples_per_cell` captures per class, ordered by class, then capture,
///   then view (sample `(c n_c + k) V + v` is view `v` of capture `k` of class `c`, with
///   `n_c = samples_per_cell`); all `V` samples of capture `k` of class `c` are in group
///   `c n_c + k`. The loadings are drawn after the class signatures and the shared angle effect;
///   each capture draws its latent `u`, then its views in order.
///
/// # Errors
/// [`Error::NonFinite`] if a drawn feature overflows (a noise or scale near `f64::MAX`); every
/// setting was checked by [`VehicleParams::check`].
///
/// ```
/// use rand::SeedableRng;
/// use datasets::synthetic::{vehicles, VehicleParams};
/// let d = vehicles(&VehicleParams::cvdome_like().check()?, &mut rand::rngs::StdRng::seed_from_u64(1))?;
/// assert_eq!((d.len(), d.sensors()[0].dim), (8 * 6 * 100, 128));
///
/// // Captures: the six views of one vehicle share a group.
/// let cfg = VehicleParams { capture_scale: 2.0, samples_per_cell: 3, ..VehicleParams::cvdome_like() };
/// let d = vehicles(&cfg.check()?, &mut rand::rngs::StdRng::seed_from_u64(1))?;
/// let first: Vec<(usize, usize, usize)> = d.samples()[..7].iter().map(|s| (s.class, s.view, s.group)).collect();
/// assert_eq!(first, vec![(0, 0, 0), (0, 1, 0), (0, 2, 0), (0, 3, 0), (0, 4, 0), (0, 5, 0), (0, 0, 1)]);
/// assert!(VehicleParams { capture_scale: -1.0, ..cfg }.check().is_err());
/// # Ok::<(), datasets::Error>(())
/// ```
pub fn vehicles<R: Rng + ?Sized>(spec: &VehicleSpec, rng: &mut R) -> Result<Dataset> {
    let cfg = spec.params();
    let world = VehicleWorld::draw(cfg, rng);
    let mut samples = Vec::with_capacity(cfg.n_classes * cfg.n_views * cfg.samples_per_cell);
    if cfg.capture_scale > 0.0 {
        let loadings = CaptureLoadings::draw(cfg, rng);
        let mut group = 0;
        for class in 0..cfg.n_classes {
            for _ in 0..cfg.samples_per_cell {
                let u: Vec<f64> = (0..cfg.capture_rank).map(|_| normal(rng)).collect();
                for view in 0..cfg.n_views {
                    let add = |theta: f64, x: &mut [f64]| loadings.add(theta, &u, cfg.capture_scale, x);
                    let x = world.sample_with(cfg, class, view, add, rng);
                    samples.push(Sample { class, view, features: vec![x], group });
                }
                group += 1;
            }
        }
    } else {
        for class in 0..cfg.n_classes {
            for view in 0..cfg.n_views {
                for _ in 0..cfg.samples_per_cell {
                    let group = samples.len();
                    samples.push(Sample { class, view, features: vec![world.sample(cfg, class, view, rng)], group });
                }
            }
        }
    }
    let names = (0..cfg.n_classes).map(|c| format!("vehicle{c}")).collect();
    Dataset::new(cfg.name.clone(), names, cfg.n_views, vec![Sensor::new("radar", cfg.dim)], samples)
}

/// Settings of [`audio_visual`], not yet checked ([`AudioVisualParams::check`] gives the
/// [`AudioVisualSpec`] that [`audio_visual`] takes).
///
/// ```
/// use datasets::synthetic::AudioVisualParams;
/// let spec = AudioVisualParams::default().n_audio(20).audio_noise(2.0).check()?;
/// assert_eq!(spec.params().n_audio, 20);
/// assert!(AudioVisualParams::default().min_attenuation(1.5).check().is_err());
/// # Ok::<(), datasets::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct AudioVisualParams {
    /// The visual sensor's vehicle model (also fixes classes, views and samples per cell).
    pub visual: VehicleParams,
    /// Number of MFCC-like audio coefficients.
    pub n_audio: usize,
    /// Audio noise `sigma_a`.
    pub audio_noise: f64,
    /// Smallest attenuation `r_min` in `[0, 1]`.
    pub min_attenuation: f64,
}

impl Default for AudioVisualParams {
    /// CVDOME-like visual sensor with 13 audio coefficients, `sigma_a = 1.0`, `r_min = 0.3`.
    fn default() -> Self {
        AudioVisualParams {
            visual: VehicleParams { name: "synthetic audio-visual vehicles".into(), ..VehicleParams::cvdome_like() },
            n_audio: 13,
            audio_noise: 1.0,
            min_attenuation: 0.3,
        }
    }
}

impl AudioVisualParams {
    /// [`AudioVisualParams::default`]: a CVDOME-like visual sensor, 13 audio coefficients.
    pub fn new() -> Self {
        Self::default()
    }
    /// Set the visual sensor's vehicle model.
    pub fn visual(mut self, visual: VehicleParams) -> Self {
        self.visual = visual;
        self
    }
    /// Set the number of MFCC-like audio coefficients.
    pub fn n_audio(mut self, n: usize) -> Self {
        self.n_audio = n;
        self
    }
    /// Set the audio noise `sigma_a`.
    pub fn audio_noise(mut self, sigma: f64) -> Self {
        self.audio_noise = sigma;
        self
    }
    /// Set the smallest attenuation `r_min`.
    pub fn min_attenuation(mut self, r: f64) -> Self {
        self.min_attenuation = r;
        self
    }

    /// Check every setting: the visual model as [`VehicleParams::check`] (its errors named
    /// `visual.<field>`) with no capture latent (`visual.capture_scale` must be 0: the multi-view
    /// capture latent is not modelled here); a positive `n_audio`; a finite non-negative
    /// `audio_noise`; `min_attenuation` in `[0, 1]`.
    ///
    /// # Errors
    /// [`Error::InvalidSetting`] naming the first bad setting.
    pub fn check(&self) -> Result<AudioVisualSpec> {
        self.visual.check().map_err(|e| match e {
            Error::InvalidSetting { name, value, reason } => {
                Error::InvalidSetting { name: format!("visual.{name}"), value, reason }
            }
            other => other,
        })?;
        if self.visual.capture_scale > 0.0 {
            return Err(Error::setting(
                "visual.capture_scale",
                self.visual.capture_scale,
                "audio_visual does not model multi-view captures; must be 0",
            ));
        }
        positive("n_audio", self.n_audio)?;
        nonneg_finite("audio_noise", self.audio_noise)?;
        unit_interval("min_attenuation", self.min_attenuation)?;
        Ok(AudioVisualSpec { params: self.clone() })
    }
}

/// Checked audio-visual settings ([`AudioVisualParams::check`]): what [`audio_visual`] takes.
#[derive(Debug, Clone, PartialEq)]
pub struct AudioVisualSpec {
    params: AudioVisualParams,
}

impl AudioVisualSpec {
    /// The checked settings.
    pub fn params(&self) -> &AudioVisualParams {
        &self.params
    }
}

/// Generates audio-visual vehicles (module docs): sensors `"audio"` (dimension `n_audio`) and
/// `"visual"` (dimension `visual.dim`), both from the same capture.
///
/// The multi-view capture latent is not modelled here: [`AudioVisualParams::check`] refuses a
/// positive `visual.capture_scale`.
///
/// # Errors
/// [`Error::NonFinite`] if a drawn feature overflows (a noise near `f64::MAX`).
///
/// ```
/// use rand::SeedableRng;
/// let spec = datasets::synthetic::AudioVisualParams::default().check()?;
/// let d = datasets::synthetic::audio_visual(&spec, &mut rand::rngs::StdRng::seed_from_u64(2))?;
/// assert_eq!(d.sensors()[0].name, "audio");
/// assert_eq!(d.sensors()[1].dim, 128);
/// # Ok::<(), datasets::Error>(())
/// ```
pub fn audio_visual<R: Rng + ?Sized>(spec: &AudioVisualSpec, rng: &mut R) -> Result<Dataset> {
    let cfg = spec.params();
    let v = &cfg.visual;
    let world = VehicleWorld::draw(v, rng);
    let engine: Vec<Vec<f64>> =
        (0..v.n_classes).map(|_| (0..cfg.n_audio).map(|j| normal(rng) / (1.0 + j as f64)).collect()).collect();
    let attenuation: Vec<Vec<f64>> = (0..v.n_classes)
        .map(|_| {
            (0..v.n_views).map(|_| cfg.min_attenuation + (1.0 - cfg.min_attenuation) * rng.random::<f64>()).collect()
        })
        .collect();
    let mut samples = Vec::with_capacity(v.n_classes * v.n_views * v.samples_per_cell);
    for class in 0..v.n_classes {
        for (view, &r) in attenuation[class].iter().enumerate() {
            for _ in 0..v.samples_per_cell {
                let audio = engine[class].iter().map(|m| r * m + cfg.audio_noise * normal(rng)).collect();
                let visual = world.sample(v, class, view, rng);
                let group = samples.len();
                samples.push(Sample { class, view, features: vec![audio, visual], group });
            }
        }
    }
    let names = (0..v.n_classes).map(|c| format!("vehicle{c}")).collect();
    let sensors = vec![Sensor::new("audio", cfg.n_audio), Sensor::new("visual", v.dim)];
    Dataset::new(v.name.clone(), names, v.n_views, sensors, samples)
}

/// Settings of [`toy_1d`], not yet checked ([`Toy1dParams::check`] gives the [`Toy1dSpec`] that
/// [`toy_1d`] takes).
///
/// ```
/// use datasets::synthetic::Toy1dParams;
/// let spec = Toy1dParams::new().samples_per_class(50).bump_weight(0.8).check()?;
/// assert_eq!(spec.params().samples_per_class, 50);
/// assert!(Toy1dParams::new().bump_width(-1.0).check().is_err());
/// # Ok::<(), datasets::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Toy1dParams {
    /// Samples per class.
    pub samples_per_class: usize,
    /// Weight `beta` of the class-specific bump.
    pub bump_weight: f64,
    /// Standard deviation `s` of the bump.
    pub bump_width: f64,
}

impl Default for Toy1dParams {
    /// 200 samples per class, `beta = 0.5`, `s = 0.02`.
    fn default() -> Self {
        Toy1dParams { samples_per_class: 200, bump_weight: 0.5, bump_width: 0.02 }
    }
}

impl Toy1dParams {
    /// [`Toy1dParams::default`]: 200 samples per class, `beta = 0.5`, `s = 0.02`.
    pub fn new() -> Self {
        Self::default()
    }
    /// Set the samples per class.
    pub fn samples_per_class(mut self, n: usize) -> Self {
        self.samples_per_class = n;
        self
    }
    /// Set the weight `beta` of the class-specific bump.
    pub fn bump_weight(mut self, beta: f64) -> Self {
        self.bump_weight = beta;
        self
    }
    /// Set the standard deviation `s` of the bump.
    pub fn bump_width(mut self, s: f64) -> Self {
        self.bump_width = s;
        self
    }

    /// Check every setting: a positive `samples_per_class` (whose three classes' samples fit in
    /// `usize`), `bump_weight` in `[0, 1]`, a finite non-negative `bump_width`.
    ///
    /// # Errors
    /// [`Error::InvalidSetting`] naming the first bad setting.
    pub fn check(&self) -> Result<Toy1dSpec> {
        positive("samples_per_class", self.samples_per_class)?;
        if self.samples_per_class.checked_mul(3).is_none() {
            return Err(Error::setting(
                "samples_per_class",
                self.samples_per_class,
                "three classes of it overflow usize",
            ));
        }
        unit_interval("bump_weight", self.bump_weight)?;
        nonneg_finite("bump_width", self.bump_width)?;
        Ok(Toy1dSpec { params: self.clone() })
    }
}

/// Checked toy settings ([`Toy1dParams::check`]): what [`toy_1d`] takes.
#[derive(Debug, Clone, PartialEq)]
pub struct Toy1dSpec {
    params: Toy1dParams,
}

impl Toy1dSpec {
    /// The checked settings.
    pub fn params(&self) -> &Toy1dParams {
        &self.params
    }
}

/// Generates the three-class one-dimensional toy (module docs); sensor `"x"` of dimension 1.
///
/// # Errors
/// None in practice (every setting was checked by [`Toy1dParams::check`]); the result is that of
/// [`Dataset::new`].
///
/// ```
/// use rand::SeedableRng;
/// let spec = datasets::synthetic::Toy1dParams::new().check()?;
/// let d = datasets::synthetic::toy_1d(&spec, &mut rand::rngs::StdRng::seed_from_u64(3))?;
/// assert_eq!((d.n_classes(), d.len()), (3, 600));
/// assert!(d.samples().iter().all(|s| (0.0..=1.0).contains(&s.features[0][0])));
/// # Ok::<(), datasets::Error>(())
/// ```
pub fn toy_1d<R: Rng + ?Sized>(spec: &Toy1dSpec, rng: &mut R) -> Result<Dataset> {
    let cfg = spec.params();
    let mut samples = Vec::with_capacity(3 * cfg.samples_per_class);
    for class in 0..3 {
        for _ in 0..cfg.samples_per_class {
            let x = if rng.random_bool(cfg.bump_weight) {
                ((2 * class + 1) as f64 / 16.0 + cfg.bump_width * normal(rng)).clamp(0.0, 1.0)
            } else {
                rng.random::<f64>()
            };
            let group = samples.len();
            samples.push(Sample { class, view: 0, features: vec![vec![x]], group });
        }
    }
    let names = ["A", "B", "C"].map(String::from).to_vec();
    Dataset::new("1-D three-class toy (Fig. 5)", names, 1, vec![Sensor::new("x", 1)], samples)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::features::{Pipeline, PipelineParams};
    use crate::quantize::Quantizer;
    use rand::SeedableRng;
    use rand::rngs::StdRng;

    /// Accuracy of the Bayes rule on symbol histograms fitted on `train` and applied to `test`.
    fn histogram_accuracy(d: &Dataset, sym: &[usize], levels: usize, train: &[usize], test: &[usize]) -> f64 {
        let mut h = vec![vec![1.0f64; levels]; d.n_classes()];
        for &i in train {
            h[d.samples()[i].class][sym[i]] += 1.0;
        }
        let ok = test
            .iter()
            .filter(|&&i| {
                let best = (0..d.n_classes()).max_by(|&a, &b| h[a][sym[i]].total_cmp(&h[b][sym[i]])).unwrap();
                best == d.samples()[i].class
            })
            .count();
        ok as f64 / test.len() as f64
    }

    #[test]
    fn toy_needs_fine_bins_on_the_left() {
        let mut rng = StdRng::seed_from_u64(5);
        let d = toy_1d(&Toy1dParams::new().samples_per_class(1000).check().unwrap(), &mut rng).unwrap();
        let split = d.split(0.5, &mut rng).unwrap();
        let acc = |q: &Quantizer| {
            let sym: Vec<usize> = d.samples().iter().map(|s| q.quantize(s.features[0][0]).unwrap()).collect();
            histogram_accuracy(&d, &sym, q.levels(), &split.train, &split.test)
        };
        let a1 = acc(&Quantizer::uniform(0.0, 1.0, 2).unwrap());
        let a2 = acc(&Quantizer::uniform(0.0, 1.0, 4).unwrap());
        let a3 = acc(&Quantizer::uniform(0.0, 1.0, 8).unwrap());
        // A 2-bit (4-level) non-uniform quantizer spending its cells on the informative range does as well as 3 bits.
        let adaptive = acc(&Quantizer::from_edges_midpoints(vec![0.125, 0.25, 0.375], 0.0, 1.0).unwrap());
        eprintln!("toy accuracy: 1-bit {a1:.3}, 2-bit {a2:.3}, 3-bit {a3:.3}, 2-bit adaptive {adaptive:.3}");
        assert!(a1 < 0.42, "1-bit {a1}");
        assert!(a2 > a1 + 0.1 && a3 > a2 + 0.1, "{a1} {a2} {a3}");
        assert!(adaptive > a3 - 0.03, "adaptive {adaptive} vs 3-bit {a3}");
    }

    fn per_view_accuracy(d: &Dataset, seed: u64) -> Vec<f64> {
        // Nearest class centroid per view in the 20-d PCA space fitted on train.
        let mut rng = StdRng::seed_from_u64(seed);
        let split = d.split(0.3, &mut rng).unwrap();
        let p = Pipeline::fit(d, &split.train, &PipelineParams::paper_vehicles().check().unwrap()).unwrap();
        let r = p.reduce_dataset(d).unwrap();
        let k = r.sensors()[0].dim;
        let mut acc = Vec::new();
        for v in 0..d.n_views() {
            let mut cent = vec![vec![0.0; k]; d.n_classes()];
            let mut n = vec![0.0; d.n_classes()];
            for &i in &split.train {
                let s = &r.samples()[i];
                if s.view == v {
                    n[s.class] += 1.0;
                    cent[s.class].iter_mut().zip(&s.features[0]).for_each(|(c, x)| *c += x);
                }
            }
            cent.iter_mut().zip(&n).for_each(|(c, n)| c.iter_mut().for_each(|x| *x /= n));
            let test: Vec<usize> = split.test.iter().copied().filter(|&i| r.samples()[i].view == v).collect();
            let ok = test
                .iter()
                .filter(|&&i| {
                    let s = &r.samples()[i];
                    let dist = |c: &Vec<f64>| c.iter().zip(&s.features[0]).map(|(a, b)| (a - b) * (a - b)).sum::<f64>();
                    (0..d.n_classes()).min_by(|&a, &b| dist(&cent[a]).total_cmp(&dist(&cent[b]))).unwrap() == s.class
                })
                .count();
            acc.push(ok as f64 / test.len() as f64);
        }
        acc
    }

    #[test]
    fn vehicle_views_differ_in_informativeness() {
        let cfg = VehicleParams { samples_per_cell: 20, ..VehicleParams::mstar_like() };
        let d = vehicles(&cfg.check().unwrap(), &mut StdRng::seed_from_u64(11)).unwrap();
        let acc = per_view_accuracy(&d, 12);
        eprintln!("per-view nearest-centroid accuracy, MSTAR-like: {acc:.2?}");
        let best = acc.iter().copied().fold(0.0, f64::max);
        let worst = acc.iter().copied().fold(1.0, f64::min);
        assert!(best > 0.9, "{acc:?}");
        assert!(worst < 0.6 && worst > 0.1, "{acc:?}");
        // The best view is the bin holding the best azimuth (15 degrees -> bin 0 of 12).
        assert!(acc[0] >= best - 0.05, "{acc:?}");
    }

    #[test]
    fn vehicle_features_change_smoothly_with_the_angle() {
        let cfg = VehicleParams { noise: 0.0, samples_per_cell: 1, n_classes: 1, ..VehicleParams::mstar_like() };
        let world = VehicleWorld::draw(&cfg, &mut StdRng::seed_from_u64(1));
        let at = |theta: f64| {
            let mut x = vec![0.0; cfg.dim];
            world.classes[0].eval(theta, &mut x, cfg.informativeness(theta));
            world.shared.eval(theta, &mut x, 1.0);
            x
        };
        let dist = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>().sqrt();
        let (a, b, c) = (at(0.5), at(0.51), at(0.5 + std::f64::consts::PI));
        assert!(dist(&a, &b) < 0.05 * dist(&a, &c));
    }

    #[test]
    fn audio_is_weaker_than_vision() {
        let cfg = AudioVisualParams {
            visual: VehicleParams { samples_per_cell: 30, ..AudioVisualParams::default().visual },
            ..Default::default()
        };
        let d = audio_visual(&cfg.check().unwrap(), &mut StdRng::seed_from_u64(4)).unwrap();
        let audio = per_view_accuracy(&d.select_sensors(&[0]).unwrap(), 5);
        let visual = per_view_accuracy(&d.select_sensors(&[1]).unwrap(), 5);
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        eprintln!("per-view accuracy: audio {audio:.2?}, visual {visual:.2?}");
        assert!(mean(&audio) > 1.5 / 8.0, "audio {audio:?}");
        assert!(mean(&visual) > mean(&audio) + 0.15, "audio {audio:?} visual {visual:?}");
    }

    #[test]
    fn capture_parameters_are_checked() {
        let bad = |cfg: VehicleParams| cfg.check().unwrap_err();
        let small =
            VehicleParams { n_classes: 2, n_views: 2, dim: 3, samples_per_cell: 2, ..VehicleParams::mstar_like() };
        for scale in [-0.1, f64::NAN, f64::INFINITY] {
            assert!(
                matches!(bad(VehicleParams { capture_scale: scale, ..small.clone() }), Error::InvalidSetting { ref name, .. } if name == "capture_scale"),
                "{scale}"
            );
        }
        assert!(matches!(
            bad(VehicleParams { capture_scale: 1.0, capture_rank: 0, ..small.clone() }),
            Error::InvalidSetting { ref name, .. } if name == "capture_rank"
        ));
        // Rank 0 is fine without captures.
        assert!(
            vehicles(
                &VehicleParams { capture_rank: 0, ..small.clone() }.check().unwrap(),
                &mut StdRng::seed_from_u64(0)
            )
            .is_ok()
        );
        // audio_visual does not model captures, and says so.
        let av = AudioVisualParams { visual: VehicleParams { capture_scale: 1.0, ..small }, ..Default::default() };
        assert!(matches!(
            av.check().unwrap_err(),
            Error::InvalidSetting { ref name, .. } if name == "visual.capture_scale"
        ));
    }

    #[test]
    fn the_capture_term_is_shared_by_the_views_of_one_capture() {
        // Noise-free data: a sample minus the capture-free model at its azimuth must be
        // `sigma_u sum_k L_k(theta) u_k`, with one `u` for all the views of a capture.
        let cfg = VehicleParams {
            n_classes: 2,
            n_views: 3,
            dim: 4,
            samples_per_cell: 2,
            noise: 0.0,
            capture_scale: 1.5,
            capture_rank: 2,
            ..VehicleParams::mstar_like()
        };
        let mut rng = StdRng::seed_from_u64(3);
        let d = vehicles(&cfg.check().unwrap(), &mut rng).unwrap();
        // Replay the generator's draws.
        let mut rng = StdRng::seed_from_u64(3);
        let world = VehicleWorld::draw(&cfg, &mut rng);
        let loadings = CaptureLoadings::draw(&cfg, &mut rng);
        for (k, capture) in d.samples().chunks(cfg.n_views).enumerate() {
            let u: Vec<f64> = (0..cfg.capture_rank).map(|_| normal(&mut rng)).collect();
            for s in capture {
                assert_eq!((s.class, s.group), (k / cfg.samples_per_cell, k));
                let theta = std::f64::consts::TAU * (s.view as f64 + rng.random::<f64>()) / cfg.n_views as f64;
                let _noise: Vec<f64> = (0..cfg.dim).map(|_| normal(&mut rng)).collect();
                let mut plain = vec![0.0; cfg.dim];
                world.classes[s.class].eval(theta, &mut plain, cfg.class_informativeness(s.class, theta));
                world.shared.eval(theta, &mut plain, 1.0);
                let mut term = vec![0.0; cfg.dim];
                for (l, &uk) in loadings.loadings.iter().zip(&u) {
                    l.eval(theta, &mut term, uk);
                }
                for j in 0..cfg.dim {
                    let want = plain[j] + 1.5 * term[j];
                    assert!((s.features[0][j] - want).abs() < 1e-12, "{} vs {want}", s.features[0][j]);
                }
                assert!(term.iter().any(|t| t.abs() > 1e-3));
            }
        }
    }

    #[test]
    fn same_seed_same_data() {
        let a = vehicles(&VehicleParams::cvdome_like().check().unwrap(), &mut StdRng::seed_from_u64(9)).unwrap();
        let b = vehicles(&VehicleParams::cvdome_like().check().unwrap(), &mut StdRng::seed_from_u64(9)).unwrap();
        assert_eq!(a, b);
    }

    /// The name of the setting `check` refuses.
    fn refused(e: Error) -> String {
        match e {
            Error::InvalidSetting { name, .. } => name,
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn bad_vehicle_settings_are_named() {
        let name = |p: VehicleParams| refused(p.check().unwrap_err());
        let m = VehicleParams::mstar_like;
        assert_eq!(name(m().n_classes(0)), "n_classes");
        assert_eq!(name(m().n_views(0)), "n_views");
        assert_eq!(name(m().dim(0)), "dim");
        assert_eq!(name(m().samples_per_cell(0)), "samples_per_cell");
        assert_eq!(name(m().samples_per_cell(usize::MAX)), "samples_per_cell");
        for bad in [-1.0, f64::NAN, f64::INFINITY] {
            assert_eq!(name(m().noise(bad)), "noise");
            assert_eq!(name(m().shared_scale(bad)), "shared_scale");
            assert_eq!(name(m().sharpness(bad)), "sharpness");
            assert_eq!(name(m().capture_scale(bad)), "capture_scale");
            assert_eq!(name(m().min_informativeness(bad)), "min_informativeness");
        }
        assert_eq!(name(m().min_informativeness(1.5)), "min_informativeness");
        for bad in [f64::NAN, f64::NEG_INFINITY] {
            assert_eq!(name(m().best_azimuth_deg(bad)), "best_azimuth_deg");
            assert_eq!(name(m().class_azimuth_spread_deg(bad)), "class_azimuth_spread_deg");
        }
        assert_eq!(name(m().capture_scale(1.0).capture_rank(0)), "capture_rank");
        // Negative azimuths and a rank of 0 without captures are fine.
        assert!(m().best_azimuth_deg(-30.0).class_azimuth_spread_deg(-90.0).capture_rank(0).check().is_ok());
        assert_eq!(VehicleParams::default(), m());
    }

    #[test]
    fn bad_audio_visual_settings_are_named() {
        let name = |p: AudioVisualParams| refused(p.check().unwrap_err());
        let av = AudioVisualParams::new;
        assert_eq!(name(av().visual(VehicleParams::cvdome_like().noise(-1.0))), "visual.noise");
        assert_eq!(name(av().visual(VehicleParams::cvdome_like().n_views(0))), "visual.n_views");
        assert_eq!(name(av().visual(VehicleParams::cvdome_like().capture_scale(0.5))), "visual.capture_scale");
        assert_eq!(name(av().n_audio(0)), "n_audio");
        for bad in [-1.0, f64::NAN, f64::INFINITY] {
            assert_eq!(name(av().audio_noise(bad)), "audio_noise");
            assert_eq!(name(av().min_attenuation(bad)), "min_attenuation");
        }
        assert_eq!(name(av().min_attenuation(1.01)), "min_attenuation");
        assert!(av().check().is_ok());
    }

    #[test]
    fn bad_toy_settings_are_named() {
        let name = |p: Toy1dParams| refused(p.check().unwrap_err());
        assert_eq!(name(Toy1dParams::new().samples_per_class(0)), "samples_per_class");
        assert_eq!(name(Toy1dParams::new().samples_per_class(usize::MAX)), "samples_per_class");
        for bad in [-0.1, 1.1, f64::NAN] {
            assert_eq!(name(Toy1dParams::new().bump_weight(bad)), "bump_weight");
        }
        for bad in [-0.1, f64::NAN, f64::INFINITY] {
            assert_eq!(name(Toy1dParams::new().bump_width(bad)), "bump_width");
        }
    }

    proptest::proptest! {
        #[test]
        fn valid_vehicle_settings_check(
            n_classes in 1usize..50, n_views in 1usize..50, dim in 1usize..500, samples in 1usize..200,
            noise in 0.0f64..1e6, sharpness in 0.0f64..100.0, floor in 0.0f64..=1.0,
            azimuth in -1e4f64..1e4, spread in -1e4f64..1e4, capture in 0.0f64..10.0, rank in 1usize..10,
        ) {
            let p = VehicleParams::mstar_like().n_classes(n_classes).n_views(n_views).dim(dim).samples_per_cell(samples)
                .noise(noise).sharpness(sharpness).min_informativeness(floor).best_azimuth_deg(azimuth)
                .class_azimuth_spread_deg(spread).capture_scale(capture).capture_rank(rank);
            proptest::prop_assert_eq!(p.check().map(|s| s.params().clone()).ok(), Some(p));
        }

        #[test]
        fn valid_toy_settings_check(n in 1usize..1_000_000, beta in 0.0f64..=1.0, s in 0.0f64..1e6) {
            proptest::prop_assert!(Toy1dParams::new().samples_per_class(n).bump_weight(beta).bump_width(s).check().is_ok());
        }
    }
}
