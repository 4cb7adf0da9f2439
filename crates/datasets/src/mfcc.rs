//! A Mel-frequency cepstral coefficient (MFCC) front end for audio sensors.
//!
//! For a mono signal `s[t]` at sample rate `f_s`:
//! 1. framing: frames of `frame_len` samples every `hop` samples (`1 + floor((T - frame_len) / hop)`
//!    frames; a signal shorter than one frame is zero-padded to one frame);
//! 2. pre-emphasis inside each frame `x[t] = s[t] - alpha s[t-1]` (`x[0] = s[0]`), then the Hamming
//!    window `w[t] = 0.54 - 0.46 cos(2 pi t / (frame_len - 1))`;
//! 3. power spectrum `P[k] = |FFT_{n_fft}(x)[k]|^2 / n_fft`, `k = 0..=n_fft/2` (zero-padded to
//!    `n_fft >= frame_len`, rustfft);
//! 4. mel filterbank: `n_mels` triangular filters whose corners are `n_mels + 2` points equally spaced
//!    on the mel scale `m(f) = 2595 log10(1 + f / 700)` between `f_min` and `f_max`; filter `i` rises
//!    linearly from corner `i` to corner `i + 1` and falls to corner `i + 2` (in Hz, evaluated at the
//!    bin frequencies `k f_s / n_fft`); `E[i] = sum_k H_i[k] P[k]`;
//! 5. log: `L[i] = ln(E[i] + 1e-10)`;
//! 6. orthonormal DCT-II: `c[n] = a_n sum_i L[i] cos(pi n (i + 1/2) / n_mels)`, `a_0 = sqrt(1/n_mels)`,
//!    `a_n = sqrt(2/n_mels)`, keeping `n = 0..n_coeffs`.
//!
//! [`MfccParams::speech`] gives the usual 25 ms frames, 10 ms hop, 26 filters, 13 coefficients.
//! [`summarize`] turns a variable number of frames into the fixed-length vector (mean and standard
//! deviation of every coefficient) that a data set's audio sensor needs.

use std::sync::Arc;

use rustfft::num_complex::Complex;
use rustfft::{Fft, FftPlanner};

use crate::error::{Error, Result};
use crate::limits::Limits;

/// Longest WAV accepted by [`read_wav`] by default, in samples over all channels (raise
/// [`Limits::max_wav_samples`] for longer ones).
pub const MAX_WAV_SAMPLES: u64 = 1 << 28;

/// The embedded CC0 recording `data/audio/gear.wav` (0.59 s vehicle gear shift, 44.1 kHz, stereo,
/// 16-bit PCM; from the Debian package `trigger-rally-data`).
#[cfg(feature = "gear-wav")]
pub const GEAR_WAV: &[u8] = include_bytes!("../data/audio/gear.wav");

/// MFCC parameters (module docs), not yet checked ([`MfccParams::check`] checks them and plans
/// the [`Mfcc`] extractor).
///
/// ```
/// use datasets::mfcc::MfccParams;
/// let m = MfccParams::speech(16_000.0).n_mels(40).n_coeffs(20).pre_emphasis(0.0).check()?;
/// assert_eq!((m.params().n_mels, m.filter_centers_hz().len()), (40, 40));
/// assert!(MfccParams::speech(16_000.0).n_coeffs(41).check().is_err());
/// # Ok::<(), datasets::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MfccParams {
    /// Sample rate `f_s` in Hz.
    pub sample_rate: f64,
    /// Frame length in samples.
    pub frame_len: usize,
    /// Hop between frames in samples.
    pub hop: usize,
    /// FFT length (`>= frame_len`).
    pub n_fft: usize,
    /// Number of mel filters.
    pub n_mels: usize,
    /// Number of cepstral coefficients kept (`<= n_mels`).
    pub n_coeffs: usize,
    /// Lowest filterbank frequency in Hz.
    pub f_min: f64,
    /// Highest filterbank frequency in Hz (`<= sample_rate / 2`).
    pub f_max: f64,
    /// Pre-emphasis coefficient `alpha` (0 disables it).
    pub pre_emphasis: f64,
}

impl MfccParams {
    /// 25 ms frames, 10 ms hop, `n_fft` the next power of two, 26 filters from 0 Hz to `f_s / 2`,
    /// 13 coefficients, `alpha = 0.97`.
    ///
    /// ```
    /// let c = datasets::mfcc::MfccParams::speech(44_100.0);
    /// assert_eq!((c.frame_len, c.hop, c.n_fft, c.n_mels, c.n_coeffs), (1103, 441, 2048, 26, 13));
    /// ```
    pub fn speech(sample_rate: f64) -> Self {
        let frame_len = ((0.025 * sample_rate).round() as usize).max(1);
        MfccParams {
            sample_rate,
            frame_len,
            hop: ((0.010 * sample_rate).round() as usize).max(1),
            n_fft: frame_len.next_power_of_two(),
            n_mels: 26,
            n_coeffs: 13,
            f_min: 0.0,
            f_max: sample_rate / 2.0,
            pre_emphasis: 0.97,
        }
    }

    /// Set the sample rate `f_s` in Hz (the other settings are not rescaled).
    pub fn sample_rate(mut self, v: f64) -> Self {
        self.sample_rate = v;
        self
    }
    /// Set the frame length in samples.
    pub fn frame_len(mut self, v: usize) -> Self {
        self.frame_len = v;
        self
    }
    /// Set the hop between frames in samples.
    pub fn hop(mut self, v: usize) -> Self {
        self.hop = v;
        self
    }
    /// Set the FFT length.
    pub fn n_fft(mut self, v: usize) -> Self {
        self.n_fft = v;
        self
    }
    /// Set the number of mel filters.
    pub fn n_mels(mut self, v: usize) -> Self {
        self.n_mels = v;
        self
    }
    /// Set the number of cepstral coefficients kept.
    pub fn n_coeffs(mut self, v: usize) -> Self {
        self.n_coeffs = v;
        self
    }
    /// Set the lowest filterbank frequency in Hz.
    pub fn f_min(mut self, v: f64) -> Self {
        self.f_min = v;
        self
    }
    /// Set the highest filterbank frequency in Hz.
    pub fn f_max(mut self, v: f64) -> Self {
        self.f_max = v;
        self
    }
    /// Set the pre-emphasis coefficient `alpha`.
    pub fn pre_emphasis(mut self, v: f64) -> Self {
        self.pre_emphasis = v;
        self
    }

    /// Check every setting and plan the FFT and the filterbank: positive `frame_len`, `hop`,
    /// `n_mels` and `n_coeffs`; a positive finite `sample_rate`; `n_fft >= frame_len`;
    /// `n_coeffs <= n_mels`; `0 <= f_min < f_max <= f_s / 2`; `pre_emphasis` in `[0, 1)`.
    ///
    /// # Errors
    /// [`Error::InvalidSetting`] naming the first bad setting.
    ///
    /// ```
    /// let m = datasets::mfcc::MfccParams::speech(16_000.0).check()?;
    /// assert_eq!(m.params().n_fft, 512);
    /// let e = datasets::mfcc::MfccParams::speech(16_000.0).f_max(9_000.0).check().unwrap_err();
    /// assert!(e.to_string().contains("f_max"), "{e}");
    /// # Ok::<(), datasets::Error>(())
    /// ```
    pub fn check(&self) -> Result<Mfcc> {
        let c = self;
        if !(c.sample_rate.is_finite() && c.sample_rate > 0.0) {
            return Err(Error::setting("sample_rate", c.sample_rate, "must be positive and finite"));
        }
        for (name, v) in [("frame_len", c.frame_len), ("hop", c.hop), ("n_mels", c.n_mels), ("n_coeffs", c.n_coeffs)] {
            if v == 0 {
                return Err(Error::setting(name, 0, "must be positive"));
            }
        }
        if c.n_fft < c.frame_len {
            return Err(Error::setting("n_fft", c.n_fft, format!("must be >= frame_len {}", c.frame_len)));
        }
        if c.n_coeffs > c.n_mels {
            return Err(Error::setting("n_coeffs", c.n_coeffs, format!("must be <= n_mels {}", c.n_mels)));
        }
        if c.f_max.is_nan() || c.f_max > c.sample_rate / 2.0 {
            return Err(Error::setting("f_max", c.f_max, format!("must be <= f_s / 2 = {}", c.sample_rate / 2.0)));
        }
        if !(c.f_min >= 0.0 && c.f_min < c.f_max) {
            return Err(Error::setting("f_min", c.f_min, format!("need 0 <= f_min < f_max = {}", c.f_max)));
        }
        if !(0.0..1.0).contains(&c.pre_emphasis) {
            return Err(Error::setting("pre_emphasis", c.pre_emphasis, "must lie in [0, 1)"));
        }
        Ok(Mfcc::plan(*c))
    }
}

/// Hz to mel, `2595 log10(1 + f / 700)`.
///
/// ```
/// assert!((datasets::mfcc::hz_to_mel(1000.0) - 999.99).abs() < 0.1);
/// ```
pub fn hz_to_mel(f: f64) -> f64 {
    2595.0 * (1.0 + f / 700.0).log10()
}

/// Mel to Hz, the inverse of [`hz_to_mel`].
///
/// ```
/// let f = datasets::mfcc::mel_to_hz(datasets::mfcc::hz_to_mel(440.0));
/// assert!((f - 440.0).abs() < 1e-9);
/// ```
pub fn mel_to_hz(m: f64) -> f64 {
    700.0 * (10f64.powf(m / 2595.0) - 1.0)
}

/// A planned MFCC extractor: the checked [`MfccParams`] ([`MfccParams::check`]) with its FFT and
/// filterbank.
pub struct Mfcc {
    config: MfccParams,
    fft: Arc<dyn Fft<f64>>,
    window: Vec<f64>,
    /// Per filter: first bin and weights.
    filters: Vec<(usize, Vec<f64>)>,
    corners_hz: Vec<f64>,
}

impl std::fmt::Debug for Mfcc {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Mfcc").field("config", &self.config).finish_non_exhaustive()
    }
}

impl Mfcc {
    /// Plans the FFT and the filterbank of checked settings ([`MfccParams::check`]).
    fn plan(config: MfccParams) -> Self {
        let c = &config;
        let fft = FftPlanner::new().plan_fft_forward(c.n_fft);
        let window = if c.frame_len == 1 {
            vec![1.0]
        } else {
            (0..c.frame_len)
                .map(|t| 0.54 - 0.46 * (std::f64::consts::TAU * t as f64 / (c.frame_len - 1) as f64).cos())
                .collect()
        };
        let (m_lo, m_hi) = (hz_to_mel(c.f_min), hz_to_mel(c.f_max));
        let corners_hz: Vec<f64> =
            (0..c.n_mels + 2).map(|i| mel_to_hz(m_lo + (m_hi - m_lo) * i as f64 / (c.n_mels + 1) as f64)).collect();
        let n_bins = c.n_fft / 2 + 1;
        let bin_hz = |k: usize| k as f64 * c.sample_rate / c.n_fft as f64;
        let filters = (0..c.n_mels)
            .map(|i| {
                let (lo, mid, hi) = (corners_hz[i], corners_hz[i + 1], corners_hz[i + 2]);
                let weights: Vec<(usize, f64)> = (0..n_bins)
                    .filter_map(|k| {
                        let f = bin_hz(k);
                        let w = if f > lo && f <= mid {
                            (f - lo) / (mid - lo)
                        } else if f > mid && f < hi {
                            (hi - f) / (hi - mid)
                        } else {
                            0.0
                        };
                        (w > 0.0).then_some((k, w))
                    })
                    .collect();
                let start = weights.first().map_or(0, |w| w.0);
                let mut dense = vec![0.0; weights.last().map_or(0, |w| w.0 + 1 - start)];
                for (k, w) in weights {
                    dense[k - start] = w;
                }
                (start, dense)
            })
            .collect();
        Mfcc { config, fft, window, filters, corners_hz }
    }

    /// The checked settings.
    pub fn params(&self) -> &MfccParams {
        &self.config
    }

    /// Centre frequency (Hz) of each mel filter.
    ///
    /// ```
    /// let m = datasets::mfcc::MfccParams::speech(16_000.0).check()?;
    /// assert!(m.filter_centers_hz().windows(2).all(|w| w[0] < w[1]));
    /// # Ok::<(), datasets::Error>(())
    /// ```
    pub fn filter_centers_hz(&self) -> &[f64] {
        &self.corners_hz[1..self.corners_hz.len() - 1]
    }

    /// Number of frames for a signal of `len` samples (module docs; 1 for a short non-empty signal).
    pub fn n_frames(&self, len: usize) -> usize {
        if len <= self.config.frame_len { 1 } else { 1 + (len - self.config.frame_len) / self.config.hop }
    }

    /// Mel filterbank energies `E[frame][i]` (before the log).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for an empty signal; [`Error::NonFinite`] for a NaN or infinite
    /// sample.
    ///
    /// ```
    /// let m = datasets::mfcc::MfccParams::speech(8_000.0).check()?;
    /// let tone: Vec<f64> = (0..8000).map(|t| (std::f64::consts::TAU * 1000.0 * t as f64 / 8000.0).sin()).collect();
    /// let e = m.mel_energies(&tone)?;
    /// let peak = (0..26).max_by(|&a, &b| e[10][a].total_cmp(&e[10][b])).unwrap();
    /// assert!((m.filter_centers_hz()[peak] - 1000.0).abs() < 150.0);
    /// # Ok::<(), datasets::Error>(())
    /// ```
    pub fn mel_energies(&self, signal: &[f64]) -> Result<Vec<Vec<f64>>> {
        if signal.is_empty() {
            return Err(Error::param("signal", "empty signal"));
        }
        if let Some(&v) = signal.iter().find(|v| !v.is_finite()) {
            return Err(Error::NonFinite { what: "audio sample".into(), value: v });
        }
        let c = &self.config;
        let mut buf = vec![Complex::new(0.0, 0.0); c.n_fft];
        let mut scratch = vec![Complex::new(0.0, 0.0); self.fft.get_inplace_scratch_len()];
        let mut power = vec![0.0; c.n_fft / 2 + 1];
        let frames = (0..self.n_frames(signal.len()))
            .map(|f| {
                let start = f * c.hop;
                buf.iter_mut().for_each(|z| *z = Complex::new(0.0, 0.0));
                let at = |t: usize| signal.get(start + t).copied().unwrap_or(0.0);
                for (t, (z, w)) in buf.iter_mut().zip(&self.window).enumerate() {
                    let prev = if t == 0 { 0.0 } else { at(t - 1) };
                    *z = Complex::new((at(t) - c.pre_emphasis * prev) * w, 0.0);
                }
                self.fft.process_with_scratch(&mut buf, &mut scratch);
                for (p, z) in power.iter_mut().zip(&buf) {
                    *p = z.norm_sqr() / c.n_fft as f64;
                }
                self.filters.iter().map(|(start, w)| w.iter().zip(&power[*start..]).map(|(w, p)| w * p).sum()).collect()
            })
            .collect();
        Ok(frames)
    }

    /// MFCCs `c[frame][n]`, `n < n_coeffs`.
    ///
    /// # Errors
    /// As [`Mfcc::mel_energies`].
    ///
    /// ```
    /// let m = datasets::mfcc::MfccParams::speech(16_000.0).check()?;
    /// let c = m.compute(&vec![0.1; 16_000])?;
    /// assert_eq!((c.len(), c[0].len()), (98, 13));
    /// # Ok::<(), datasets::Error>(())
    /// ```
    pub fn compute(&self, signal: &[f64]) -> Result<Vec<Vec<f64>>> {
        let m = self.config.n_mels as f64;
        Ok(self
            .mel_energies(signal)?
            .into_iter()
            .map(|e| {
                let l: Vec<f64> = e.iter().map(|x| (x + 1e-10).ln()).collect();
                (0..self.config.n_coeffs)
                    .map(|n| {
                        let a = if n == 0 { (1.0 / m).sqrt() } else { (2.0 / m).sqrt() };
                        a * l
                            .iter()
                            .enumerate()
                            .map(|(i, x)| x * (std::f64::consts::PI * n as f64 * (i as f64 + 0.5) / m).cos())
                            .sum::<f64>()
                    })
                    .collect()
            })
            .collect())
    }
}

/// Mean and standard deviation over frames of every coefficient: `[mean_0..mean_{n-1},
/// std_0..std_{n-1}]`, a fixed-length audio feature vector.
///
/// # Errors
/// [`Error::InvalidParameter`] for no frames; [`Error::DimensionMismatch`] for frames of different
/// lengths.
///
/// ```
/// let s = datasets::mfcc::summarize(&[vec![1.0, 2.0], vec![3.0, 2.0]])?;
/// assert_eq!(s, vec![2.0, 2.0, 1.0, 0.0]);
/// # Ok::<(), datasets::Error>(())
/// ```
pub fn summarize(frames: &[Vec<f64>]) -> Result<Vec<f64>> {
    let first = frames.first().ok_or_else(|| Error::param("frames", "no frames"))?;
    let n = first.len();
    let mut mean = vec![0.0; n];
    for (i, f) in frames.iter().enumerate() {
        if f.len() != n {
            return Err(Error::dim(format!("frame {i}"), n, f.len()));
        }
        mean.iter_mut().zip(f).for_each(|(m, x)| *m += x / frames.len() as f64);
    }
    let mut var = vec![0.0; n];
    for f in frames {
        var.iter_mut().zip(f).zip(&mean).for_each(|((v, x), m)| *v += (x - m) * (x - m) / frames.len() as f64);
    }
    mean.extend(var.into_iter().map(f64::sqrt));
    Ok(mean)
}

/// A decoded WAV file, mixed down to mono.
#[derive(Debug, Clone, PartialEq)]
pub struct Wav {
    /// Sample rate in Hz.
    pub sample_rate: u32,
    /// Number of channels in the file.
    pub channels: u16,
    /// The mean of the channels, integer formats scaled to `[-1, 1)`.
    pub samples: Vec<f64>,
}

/// Decodes a WAV file with hound and mixes it down to mono.
///
/// # Errors
/// [`Error::Wav`] for anything hound rejects (including a truncated sample);
/// [`Error::Binary`] for zero channels or a bit depth outside `1..=32`; [`Error::LimitExceeded`]
/// for a header declaring more than [`MAX_WAV_SAMPLES`] samples (the default of
/// [`Limits::max_wav_samples`], see [`read_wav_with`]).
///
/// ```
/// # #[cfg(feature = "gear-wav")] {
/// let w = datasets::mfcc::read_wav(datasets::mfcc::GEAR_WAV, "gear.wav")?;
/// assert_eq!((w.sample_rate, w.channels), (44_100, 2));
/// assert!(w.samples.iter().all(|s| (-1.0..1.0).contains(s)));
/// # }
/// assert!(datasets::mfcc::read_wav(b"RIFF", "short.wav").is_err());
/// # Ok::<(), datasets::Error>(())
/// ```
pub fn read_wav(bytes: &[u8], file: &str) -> Result<Wav> {
    read_wav_with(bytes, file, &Limits::default())
}

/// [`read_wav`] with the cap `limits.max_wav_samples` on the sample count the header declares.
///
/// # Errors
/// As [`read_wav`], with [`Error::LimitExceeded`] for a declared length above the cap.
///
/// ```
/// # #[cfg(feature = "gear-wav")] {
/// let small = datasets::Limits { max_wav_samples: 1000, ..Default::default() };
/// let err = datasets::mfcc::read_wav_with(datasets::mfcc::GEAR_WAV, "gear.wav", &small).unwrap_err();
/// assert!(matches!(err, datasets::Error::LimitExceeded { setting: "max_wav_samples", .. }));
/// # }
/// ```
pub fn read_wav_with(bytes: &[u8], file: &str, limits: &Limits) -> Result<Wav> {
    let wav_err = |source| Error::Wav { file: file.to_string(), source };
    let reader = hound::WavReader::new(std::io::Cursor::new(bytes)).map_err(wav_err)?;
    let spec = reader.spec();
    let bad = |message: String| Error::Binary { file: file.to_string(), offset: 0, message };
    if spec.channels == 0 {
        return Err(bad("zero channels".into()));
    }
    if u64::from(reader.len()) > limits.max_wav_samples {
        return Err(Error::limit(
            file,
            format!("WAV header declares {} samples", reader.len()),
            limits.max_wav_samples,
            "max_wav_samples",
        ));
    }
    if !(1..=32).contains(&spec.bits_per_sample) {
        return Err(bad(format!("{} bits per sample", spec.bits_per_sample)));
    }
    let interleaved: Vec<f64> = match spec.sample_format {
        hound::SampleFormat::Int => {
            let scale = 1.0 / (1u64 << (spec.bits_per_sample - 1)) as f64;
            reader.into_samples::<i32>().map(|s| s.map(|v| f64::from(v) * scale)).collect::<std::result::Result<_, _>>()
        }
        hound::SampleFormat::Float => {
            reader.into_samples::<f32>().map(|s| s.map(f64::from)).collect::<std::result::Result<_, _>>()
        }
    }
    .map_err(wav_err)?;
    let ch = usize::from(spec.channels);
    let samples = interleaved.chunks_exact(ch).map(|c| c.iter().sum::<f64>() / ch as f64).collect();
    Ok(Wav { sample_rate: spec.sample_rate, channels: spec.channels, samples })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tone(freq: f64, sr: f64, n: usize) -> Vec<f64> {
        (0..n).map(|t| (std::f64::consts::TAU * freq * t as f64 / sr).sin()).collect()
    }

    #[test]
    fn filterbank_peaks_at_the_tone() {
        let sr = 16_000.0;
        let m = MfccParams { pre_emphasis: 0.0, ..MfccParams::speech(sr) }.check().unwrap();
        let centers = m.filter_centers_hz().to_vec();
        for &f in &[300.0, 1000.0, 2500.0, 6000.0] {
            let e = m.mel_energies(&tone(f, sr, 8000)).unwrap();
            for frame in &e {
                let peak = (0..frame.len()).max_by(|&a, &b| frame[a].total_cmp(&frame[b])).unwrap();
                // The peak filter is the one whose centre is nearest the tone, or a neighbour of it.
                let nearest = (0..centers.len())
                    .min_by(|&a, &b| (centers[a] - f).abs().total_cmp(&(centers[b] - f).abs()))
                    .unwrap();
                assert!(
                    peak.abs_diff(nearest) <= 1,
                    "tone {f}: peak filter {peak} ({} Hz), nearest {nearest}",
                    centers[peak]
                );
            }
        }
    }

    #[test]
    fn two_tones_light_two_filters_and_silence_is_flat() {
        let sr = 16_000.0;
        let m = MfccParams { pre_emphasis: 0.0, ..MfccParams::speech(sr) }.check().unwrap();
        let a = tone(500.0, sr, 4000);
        let b = tone(4000.0, sr, 4000);
        let mix: Vec<f64> = a.iter().zip(&b).map(|(x, y)| x + y).collect();
        let e = &m.mel_energies(&mix).unwrap()[5];
        let mut idx: Vec<usize> = (0..e.len()).collect();
        idx.sort_by(|&i, &j| e[j].total_cmp(&e[i]));
        let c = m.filter_centers_hz();
        let top: Vec<f64> = idx[..4].iter().map(|&i| c[i]).collect();
        assert!(
            top.iter().any(|&f| (f - 500.0).abs() < 150.0) && top.iter().any(|&f| (f - 4000.0).abs() < 600.0),
            "{top:?}"
        );
        // Silence: every log energy is ln(1e-10), so all coefficients but c0 vanish.
        let z = m.compute(&vec![0.0; 2000]).unwrap();
        assert!(z.iter().all(|f| f[1..].iter().all(|x| x.abs() < 1e-6)));
    }

    #[test]
    fn rejects_bad_settings_and_signals() {
        let ok = MfccParams::speech(16_000.0);
        let name = |p: MfccParams| match p.check() {
            Err(Error::InvalidSetting { name, .. }) => name,
            other => panic!("{other:?}"),
        };
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert_eq!(name(ok.sample_rate(bad)), "sample_rate");
        }
        assert_eq!(name(ok.frame_len(0)), "frame_len");
        assert_eq!(name(ok.hop(0)), "hop");
        assert_eq!(name(ok.n_mels(0)), "n_mels");
        assert_eq!(name(ok.n_coeffs(0)), "n_coeffs");
        assert_eq!(name(ok.n_fft(10)), "n_fft");
        assert_eq!(name(ok.n_coeffs(40)), "n_coeffs");
        for bad in [-1.0, f64::NAN, 8000.0] {
            assert_eq!(name(ok.f_min(bad)), "f_min");
        }
        assert_eq!(name(ok.f_max(9000.0)), "f_max");
        assert_eq!(name(ok.f_max(f64::INFINITY)), "f_max");
        assert_eq!(name(ok.f_max(f64::NAN)), "f_max");
        for bad in [-0.1, 1.0, f64::NAN] {
            assert_eq!(name(ok.pre_emphasis(bad)), "pre_emphasis");
        }
        let m = ok.check().unwrap();
        assert!(m.compute(&[]).is_err());
        assert!(m.compute(&[f64::NAN]).is_err());
        assert_eq!(m.compute(&[0.5; 10]).unwrap().len(), 1);
    }

    #[cfg(feature = "gear-wav")]
    #[test]
    fn gear_wav_gives_finite_coefficients_of_the_documented_shape() {
        let w = read_wav(GEAR_WAV, "gear.wav").unwrap();
        let m = MfccParams::speech(f64::from(w.sample_rate)).check().unwrap();
        let c = m.compute(&w.samples).unwrap();
        assert_eq!(c.len(), m.n_frames(w.samples.len()));
        assert_eq!(c.len(), 1 + (w.samples.len() - 1103) / 441);
        assert!(c.iter().all(|f| f.len() == 13 && f.iter().all(|x| x.is_finite())));
        // A real recording is not silence: the cepstra vary over time.
        let s = summarize(&c).unwrap();
        assert!(s[13..].iter().any(|&sd| sd > 0.1), "{s:?}");
    }

    proptest::proptest! {
        #[test]
        fn speech_settings_check(sample_rate in 100.0f64..200_000.0, n_mels in 1usize..64, keep in 0.0f64..=1.0) {
            let n_coeffs = ((n_mels as f64 * keep) as usize).max(1);
            let p = MfccParams::speech(sample_rate).n_mels(n_mels).n_coeffs(n_coeffs);
            proptest::prop_assert_eq!(p.check().map(|m| *m.params()).ok(), Some(p));
        }
    }
}
