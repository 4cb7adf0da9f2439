//! Small multi-view folders in every on-disk format the loaders read, for tests and examples.
//!
//! [`write_folder`] writes one turntable-like data set (a few objects, each seen at evenly spaced
//! poses around the circle) as
//! * [`Format::Coil`]: 8-bit grey PNGs named `obj{N}__{P}.png` (objects `N = 1, 2, ...`, pose index
//!   `P` in 5-degree steps, as [`crate::coil::load_dir`] reads with its default settings);
//! * [`Format::Mstar`]: Phoenix-header chips `HB{i:05}.000` with `TargetType`, `TargetAz`,
//!   `DesiredDepression` and a matching `Chip_MD5_CheckSum`, as [`crate::mstar::load_dir`] reads;
//! * [`Format::Csv`]: one file `data.csv` in the layout of [`crate::table`], with two sensors
//!   (`camera`, the image averaged to 8 x 8, and `range`, three coarse numbers) and the view bins
//!   of [`FolderSpec::csv_views`].
//!
//! The picture of object `c` at pose angle `theta` (with `x, y` in `[0, 1]`) is a bright blob of
//! radius `0.12 + 0.04 c` circling the centre at radius 0.25 with the turntable, over a stripe
//! pattern of frequency `2 + c` along `x`, plus Gaussian noise of standard deviation
//! [`FolderSpec::noise`], clamped to `[0, 1]`. So the objects differ, and each object's views
//! differ, without any claim to realism. All randomness (only the noise) comes from the caller's
//! RNG.

use std::path::{Path, PathBuf};

use md5::{Digest, Md5};
use rand::{Rng, RngExt};
use rand_distr::StandardNormal;

use crate::dataset::{Dataset, Sample, Sensor, view_bin};
use crate::error::{Error, Result, io};

/// The on-disk formats the crate's loaders read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Format {
    /// A folder of `obj{N}__{P}.png` images ([`crate::coil`]).
    Coil,
    /// A folder of Phoenix-header MSTAR chips ([`crate::mstar`]).
    Mstar,
    /// One CSV file in the layout of [`crate::table`].
    Csv,
}

impl Format {
    /// All formats, in a fixed order.
    pub const ALL: [Format; 3] = [Format::Coil, Format::Mstar, Format::Csv];

    /// A short lower-case name: `"coil"`, `"mstar"`, `"csv"`.
    ///
    /// ```
    /// assert_eq!(datasets::fixtures::Format::Mstar.name(), "mstar");
    /// ```
    pub fn name(self) -> &'static str {
        match self {
            Format::Coil => "coil",
            Format::Mstar => "mstar",
            Format::Csv => "csv",
        }
    }
}

/// What [`write_folder`] writes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FolderSpec {
    /// Number of objects (classes).
    pub n_objects: usize,
    /// Poses per object, evenly spaced around the circle (at most 72 for [`Format::Coil`], whose
    /// names index 5-degree steps).
    pub poses: usize,
    /// Side of the square images and chips, in pixels (at least 64 for [`Format::Mstar`], so the
    /// default [`crate::mstar::ChipFeatures`] crop fits; at least 8 otherwise).
    pub side: usize,
    /// Standard deviation of the pixel noise.
    pub noise: f64,
    /// Number of view bins written into the CSV's `view` column ([`Format::Csv`] only; the image
    /// formats store the pose angle and the loader bins it).
    pub csv_views: usize,
}

impl Default for FolderSpec {
    /// 3 objects x 36 poses (every 10 degrees), 64 x 64 pixels, noise 0.05, 12 CSV view bins: with
    /// 12 view bins, 3 samples per (object, view) cell, enough for a test part and two validation
    /// folds.
    fn default() -> Self {
        FolderSpec { n_objects: 3, poses: 36, side: 64, noise: 0.05, csv_views: 12 }
    }
}

/// Name of the file [`write_folder`] writes for [`Format::Csv`].
pub const CSV_FILE: &str = "data.csv";

/// Writes the data set described by `spec` into `dir` (created if absent; it must be empty) in
/// `format`, and returns the path to give the loader: `dir` itself for the folder formats, `dir`
/// joined with [`CSV_FILE`] for [`Format::Csv`].
///
/// The object of class index `c` is named `obj{c+1}` (COIL), `target_{c:02}` (MSTAR; zero-padded
/// so the loader's name order is the class order) or `obj{c+1}` (CSV); pose `i` of `poses` lies
/// at `360 i / poses` degrees.
///
/// # Errors
/// [`Error::InvalidParameter`] for no objects or poses, more than 72 poses for COIL, a side too
/// small for the format, a negative or non-finite noise, no CSV view bins, or a `dir` that already
/// holds entries; [`Error::Io`] if the folder or a file cannot be written.
///
/// ```
/// use datasets::fixtures::{write_folder, Format, FolderSpec};
/// use rand::SeedableRng;
/// let dir = std::env::temp_dir().join(format!("fixtures-doc-{}", std::process::id()));
/// let _ = std::fs::remove_dir_all(&dir);
/// let spec = FolderSpec { n_objects: 2, poses: 12, side: 16, ..Default::default() };
/// let path = write_folder(&dir, Format::Coil, &spec, &mut rand::rngs::StdRng::seed_from_u64(1))?;
/// let d = datasets::coil::load_dir(&path, &Default::default())?;
/// assert_eq!((d.n_classes(), d.len(), d.n_views()), (2, 24, 12));
/// std::fs::remove_dir_all(&dir).unwrap();
/// # Ok::<(), datasets::Error>(())
/// ```
pub fn write_folder<R: Rng + ?Sized>(dir: &Path, format: Format, spec: &FolderSpec, rng: &mut R) -> Result<PathBuf> {
    check(format, spec)?;
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    if let Some(entry) = std::fs::read_dir(dir).map_err(io(dir))?.next() {
        let name = entry.map_err(io(dir))?.file_name().to_string_lossy().into_owned();
        return Err(Error::param(
            "dir",
            format!("{} must be empty or absent, but holds `{name}` (the loaders read every file)", dir.display()),
        ));
    }
    match format {
        Format::Coil => {
            for c in 0..spec.n_objects {
                for i in 0..spec.poses {
                    let img = picture(spec, c, angle_deg(i, spec.poses), rng);
                    let bytes = encode_grey(spec.side, &img)?;
                    // Pose index in 5-degree steps.
                    let p = i * 72 / spec.poses;
                    let path = dir.join(format!("obj{}__{p}.png", c + 1));
                    std::fs::write(&path, bytes).map_err(io(&path))?;
                }
            }
            Ok(dir.to_path_buf())
        }
        Format::Mstar => {
            for c in 0..spec.n_objects {
                for i in 0..spec.poses {
                    let az = angle_deg(i, spec.poses);
                    let img = picture(spec, c, az, rng);
                    let path = dir.join(format!("HB{:05}.000", c * spec.poses + i));
                    std::fs::write(&path, chip_bytes(&format!("target_{c:02}"), az, spec.side, &img))
                        .map_err(io(&path))?;
                }
            }
            Ok(dir.to_path_buf())
        }
        Format::Csv => {
            let mut samples = Vec::with_capacity(spec.n_objects * spec.poses);
            for c in 0..spec.n_objects {
                for i in 0..spec.poses {
                    let az = angle_deg(i, spec.poses);
                    let img = picture(spec, c, az, rng);
                    let full = crate::coil::GrayImage { width: spec.side, height: spec.side, pixels: img };
                    let camera = crate::coil::resize_area(&full, 8, 8)?.pixels;
                    let t = az.to_radians();
                    let range = (0..3)
                        .map(|j| {
                            let e: f64 = rng.sample(StandardNormal);
                            (c as f64 + 1.0) * (1.0 + 0.3 * (t + j as f64).cos()) + spec.noise * e
                        })
                        .collect();
                    let group = samples.len();
                    samples.push(Sample {
                        class: c,
                        view: view_bin(az, spec.csv_views)?,
                        features: vec![camera, range],
                        group,
                    });
                }
            }
            let names = (0..spec.n_objects).map(|c| format!("obj{}", c + 1)).collect();
            let sensors = vec![Sensor::new("camera", 64), Sensor::new("range", 3)];
            let d = Dataset::new("generated CSV", names, spec.csv_views, sensors, samples)?;
            let path = dir.join(CSV_FILE);
            std::fs::write(&path, crate::table::write(&d)).map_err(io(&path))?;
            Ok(path)
        }
    }
}

fn check(format: Format, spec: &FolderSpec) -> Result<()> {
    if spec.n_objects == 0 {
        return Err(Error::param("n_objects", "must be positive"));
    }
    if spec.poses == 0 {
        return Err(Error::param("poses", "must be positive"));
    }
    if format == Format::Coil && spec.poses > 72 {
        return Err(Error::param("poses", format!("COIL names index 5-degree poses: at most 72, got {}", spec.poses)));
    }
    let min_side = if format == Format::Mstar { 64 } else { 8 };
    if spec.side < min_side || spec.side > 4096 {
        return Err(Error::param(
            "side",
            format!("must lie in {min_side}..=4096 for the {} format, got {}", format.name(), spec.side),
        ));
    }
    if !(spec.noise.is_finite() && spec.noise >= 0.0) {
        return Err(Error::param("noise", format!("must be finite and >= 0, got {}", spec.noise)));
    }
    if format == Format::Csv && spec.csv_views == 0 {
        return Err(Error::param("csv_views", "must be positive"));
    }
    Ok(())
}

fn angle_deg(i: usize, poses: usize) -> f64 {
    360.0 * i as f64 / poses as f64
}

/// The grey picture of object `c` at `angle` degrees, `side x side`, row-major, in `[0, 1]`.
fn picture<R: Rng + ?Sized>(spec: &FolderSpec, c: usize, angle: f64, rng: &mut R) -> Vec<f64> {
    let n = spec.side;
    let t = angle.to_radians();
    let (cx, cy) = (0.5 + 0.25 * t.cos(), 0.5 + 0.25 * t.sin());
    let r = 0.12 + 0.04 * c as f64;
    let freq = 2.0 + c as f64;
    let mut out = Vec::with_capacity(n * n);
    for row in 0..n {
        for col in 0..n {
            let (x, y) = ((col as f64 + 0.5) / n as f64, (row as f64 + 0.5) / n as f64);
            let d2 = (x - cx).powi(2) + (y - cy).powi(2);
            let blob = 0.6 * (-d2 / (2.0 * r * r)).exp();
            let stripes = 0.1 * (1.0 + (std::f64::consts::TAU * freq * x).sin());
            let e: f64 = rng.sample(StandardNormal);
            out.push((0.1 + blob + stripes + spec.noise * e).clamp(0.0, 1.0));
        }
    }
    out
}

fn encode_grey(side: usize, pixels: &[f64]) -> Result<Vec<u8>> {
    let data: Vec<u8> = pixels.iter().map(|&v| (v * 255.0).round() as u8).collect();
    let side32 = u32::try_from(side).map_err(|_| Error::param("side", format!("{side} does not fit a PNG")))?;
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, side32, side32);
    enc.set_color(png::ColorType::Grayscale);
    enc.set_depth(png::BitDepth::Eight);
    let encode_err = |e: png::EncodingError| Error::param("side", format!("PNG encoding failed: {e}"));
    enc.write_header().map_err(encode_err)?.write_image_data(&data).map_err(encode_err)?;
    Ok(out)
}

/// A Phoenix-header chip: magnitudes `pixels`, zero phases, the header fields the loader reads.
fn chip_bytes(target: &str, az: f64, side: usize, pixels: &[f64]) -> Vec<u8> {
    let mut data = Vec::with_capacity(8 * side * side);
    for &m in pixels {
        data.extend_from_slice(&(m as f32).to_be_bytes());
    }
    data.extend(std::iter::repeat_n(0u8, 4 * side * side));
    let md5: String = Md5::digest(&data).iter().map(|b| format!("{b:02x}")).collect();
    let body = format!(
        "NumberOfRows= {side}\nNumberOfColumns= {side}\nTargetType= {target}\nTargetAz= {az:.6}\n\
         DesiredDepression= 17\nChip_MD5_CheckSum= {md5}\n[EndofPhoenixHeader]\n"
    );
    // The length field is written with a fixed width, so the header length does not depend on it.
    let head = |len: usize| format!("\n[PhoenixHeaderVer01.04]\nPhoenixHeaderLength= {len:06}\n{body}");
    let len = head(0).len();
    let mut out = head(len).into_bytes();
    out.extend_from_slice(&data);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand::rngs::StdRng;

    #[test]
    fn chips_parse_back_with_their_checksum() {
        let spec = FolderSpec { side: 64, ..Default::default() };
        let img = picture(&spec, 1, 30.0, &mut StdRng::seed_from_u64(0));
        let chip = crate::mstar::parse(&chip_bytes("target_01", 30.0, 64, &img), "c").unwrap();
        assert!(chip.md5_verified);
        assert_eq!(
            (chip.rows, chip.cols, chip.target_type.as_str(), chip.depression_deg),
            (64, 64, "target_01", Some(17.0))
        );
        assert!((chip.azimuth_deg - 30.0).abs() < 1e-9);
        assert!(chip.magnitude.iter().zip(&img).all(|(&m, &v)| (f64::from(m) - v).abs() < 1e-6));
    }

    #[test]
    fn bad_specs_are_refused() {
        let mut rng = StdRng::seed_from_u64(0);
        let dir = std::env::temp_dir().join(format!("fixtures-bad-{}", std::process::id()));
        for (format, spec) in [
            (Format::Coil, FolderSpec { poses: 73, ..Default::default() }),
            (Format::Mstar, FolderSpec { side: 32, ..Default::default() }),
            (Format::Csv, FolderSpec { csv_views: 0, ..Default::default() }),
            (Format::Csv, FolderSpec { noise: f64::NAN, ..Default::default() }),
            (Format::Coil, FolderSpec { n_objects: 0, ..Default::default() }),
        ] {
            assert!(matches!(write_folder(&dir, format, &spec, &mut rng), Err(Error::InvalidParameter { .. })));
        }
        assert!(!dir.exists(), "nothing is written for a bad spec");
    }
}
