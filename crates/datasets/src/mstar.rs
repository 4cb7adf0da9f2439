//! Loader for MSTAR target chips (Phoenix-header files such as `HB03787.000`).
//!
//! Layout: an ASCII header from `[PhoenixHeaderVer..]` to `[EndofPhoenixHeader]`, one `Key= value`
//! per line; the field `PhoenixHeaderLength` is the byte offset of the data block, which holds
//! `NumberOfRows x NumberOfColumns` big-endian `f32` magnitudes (row-major) followed by as many phases.
//! `TargetType` gives the class (e.g. `bmp2_tank`), `TargetAz` the azimuth in degrees (mapped to a
//! view bin by [`crate::view_bin`]), and `Chip_MD5_CheckSum`, when present, the MD5 of the whole data
//! block: [`parse`] verifies it and reports a mismatch as [`Error::Checksum`].
//!
//! The MSTAR public release (DARPA/AFRL; Sandia National Laboratories collection) is unclassified and
//! publicly released; the crate embeds five of its chips (BMP2 x3, BTR70, T72; 128 x 128, depression
//! 17 degrees) behind the default cargo feature `mstar-samples`, see [`samples`]. The paper's full
//! setting (10 classes, 4785 training chips at 17 and 30 degrees, 4351 test chips at 15 and 45) needs
//! the user's own copy, read with [`load_dir`].
//!
//! Working size: a chip becomes its [`ChipFeatures`] vector, by default the central 64 x 64
//! pixels averaged over 4 x 4 blocks (256 values, whatever the chip's size). [`load_dataset`]
//! reads a folder chip by chip and keeps only those vectors; [`load_dir`] keeps every chip's
//! magnitudes and phases (8 bytes per pixel), for callers that need the header fields or the
//! images. Chips of a single `TargetType` are refused ([`Error::OneClass`]).

use std::path::Path;

use md5::{Digest, Md5};

use crate::dataset::{Dataset, Sample, Sensor, view_bin};
use crate::error::{Error, Result, io};
use crate::limits::{Limits, read_file};

/// The header's first bytes.
pub const MAGIC: &[u8] = b"[PhoenixHeaderVer";
const END: &str = "[EndofPhoenixHeader]";
/// Longest header accepted (real ones are about 2 kB).
pub const MAX_HEADER_LEN: usize = 1 << 16;

/// One decoded MSTAR chip.
#[derive(Debug, Clone, PartialEq)]
pub struct MstarChip {
    /// The source name given to [`parse`].
    pub file: String,
    /// All header fields in file order (`Key= value` with both sides trimmed).
    pub header: Vec<(String, String)>,
    /// `NumberOfRows`.
    pub rows: usize,
    /// `NumberOfColumns`.
    pub cols: usize,
    /// `TargetType`, the class label.
    pub target_type: String,
    /// `TargetAz`, azimuth in degrees.
    pub azimuth_deg: f64,
    /// `DesiredDepression` in degrees, if present and numeric.
    pub depression_deg: Option<f64>,
    /// Magnitudes, row-major, `rows * cols`.
    pub magnitude: Vec<f32>,
    /// Phases (radians), row-major, `rows * cols`.
    pub phase: Vec<f32>,
    /// Whether a `Chip_MD5_CheckSum` was present (and matched: a mismatch is an error).
    pub md5_verified: bool,
}

impl MstarChip {
    /// The value of header field `key`, if present.
    ///
    /// ```
    /// # #[cfg(feature = "mstar-samples")] {
    /// let chip = &datasets::mstar::samples()?[0];
    /// assert_eq!(chip.field("Site"), Some("redstn"));
    /// # }
    /// # Ok::<(), datasets::Error>(())
    /// ```
    pub fn field(&self, key: &str) -> Option<&str> {
        self.header.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str())
    }
}

fn field_err(file: &str, field: &str, message: impl Into<String>) -> Error {
    Error::Field { file: file.to_string(), field: field.to_string(), message: message.into() }
}

fn get<'a>(header: &'a [(String, String)], file: &str, key: &str) -> Result<&'a str> {
    header.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str()).ok_or_else(|| field_err(file, key, "missing"))
}

fn get_num<T: std::str::FromStr>(header: &[(String, String)], file: &str, key: &str) -> Result<T> {
    let v = get(header, file, key)?;
    v.parse().map_err(|_| field_err(file, key, format!("`{v}` is not a valid number")))
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// Whether `bytes` begin with the Phoenix magic, after at most 16 bytes of ASCII whitespace (real
/// chips start with a newline).
///
/// ```
/// assert!(datasets::mstar::looks_like_chip(b"\n[PhoenixHeaderVer01.04]\n"));
/// assert!(!datasets::mstar::looks_like_chip(b"\x89PNG"));
/// ```
pub fn looks_like_chip(bytes: &[u8]) -> bool {
    let skip = bytes.iter().take(16).take_while(|b| b.is_ascii_whitespace()).count();
    bytes[skip..].starts_with(MAGIC)
}

/// Decodes one MSTAR chip from its bytes; `file` names it in errors.
///
/// # Errors
/// [`Error::Binary`] if the magic is missing (see [`looks_like_chip`]), the header has no end marker within
/// [`MAX_HEADER_LEN`] bytes, or the data block is not exactly `8 * rows * cols` bytes;
/// [`Error::Parse`] for a header line without `=` or with invalid UTF-8 (with its line number);
/// [`Error::Field`] for a missing or malformed required field (`PhoenixHeaderLength`,
/// `NumberOfRows`, `NumberOfColumns`, `TargetType`, `TargetAz`); [`Error::Checksum`] if the data
/// block does not match `Chip_MD5_CheckSum`.
///
/// ```
/// assert!(matches!(datasets::mstar::parse(b"not a chip", "x"), Err(datasets::Error::Binary { offset: 0, .. })));
/// # #[cfg(feature = "mstar-samples")] {
/// let chip = &datasets::mstar::samples()?[0];
/// assert_eq!((chip.rows, chip.cols, chip.target_type.as_str()), (128, 128, "bmp2_tank"));
/// assert!((chip.azimuth_deg - 346.491974).abs() < 1e-9 && chip.md5_verified);
/// # }
/// # Ok::<(), datasets::Error>(())
/// ```
pub fn parse(bytes: &[u8], file: &str) -> Result<MstarChip> {
    if !looks_like_chip(bytes) {
        return Err(Error::Binary {
            file: file.into(),
            offset: 0,
            message: "missing `[PhoenixHeaderVer` magic".into(),
        });
    }
    let mut header = Vec::new();
    let mut pos = 0;
    let mut line_no = 0;
    let header_end = loop {
        line_no += 1;
        if pos >= bytes.len().min(MAX_HEADER_LEN) {
            return Err(Error::Binary {
                file: file.into(),
                offset: pos,
                message: format!("no `{END}` in the first {MAX_HEADER_LEN} bytes"),
            });
        }
        let rest = &bytes[pos..];
        let len = rest.iter().position(|&b| b == b'\n').unwrap_or(rest.len());
        let line =
            std::str::from_utf8(&rest[..len]).map_err(|_| Error::parse(file, line_no, "header line is not UTF-8"))?;
        let line = line.trim_end_matches('\r');
        pos += len + 1;
        if line.trim() == END {
            break pos.min(bytes.len());
        }
        if line.trim().is_empty() || line.trim_start().starts_with("[PhoenixHeaderVer") {
            continue;
        }
        let Some((k, v)) = line.split_once('=') else {
            return Err(Error::parse(file, line_no, format!("header line `{line}` has no `=`")));
        };
        header.push((k.trim().to_string(), v.trim().to_string()));
    };
    let offset: usize = get_num(&header, file, "PhoenixHeaderLength")?;
    if offset < header_end || offset > bytes.len() {
        return Err(field_err(
            file,
            "PhoenixHeaderLength",
            format!(
                "{offset} must lie between the end of the header ({header_end}) and the file length ({})",
                bytes.len()
            ),
        ));
    }
    let rows: usize = get_num(&header, file, "NumberOfRows")?;
    let cols: usize = get_num(&header, file, "NumberOfColumns")?;
    let n = rows.checked_mul(cols).filter(|&n| n > 0).ok_or_else(|| {
        field_err(file, "NumberOfRows", format!("{rows} x {cols} is not a positive, representable pixel count"))
    })?;
    let data = &bytes[offset..];
    let expected = n.checked_mul(8).ok_or_else(|| field_err(file, "NumberOfRows", "image too large"))?;
    if data.len() != expected {
        return Err(Error::Binary {
            file: file.into(),
            offset,
            message: format!("data block has {} bytes, expected {expected} (2 x {rows} x {cols} f32)", data.len()),
        });
    }
    let target_type = get(&header, file, "TargetType")?.to_string();
    let azimuth_deg: f64 = get_num(&header, file, "TargetAz")?;
    if !azimuth_deg.is_finite() {
        return Err(field_err(file, "TargetAz", format!("non-finite azimuth {azimuth_deg}")));
    }
    let depression_deg = header.iter().find(|(k, _)| k == "DesiredDepression").and_then(|(_, v)| v.parse().ok());
    let md5_verified = match header.iter().find(|(k, _)| k == "Chip_MD5_CheckSum") {
        Some((_, expected)) => {
            let computed = hex(&Md5::digest(data));
            if !computed.eq_ignore_ascii_case(expected) {
                return Err(Error::Checksum { file: file.into(), expected: expected.to_lowercase(), computed });
            }
            true
        }
        None => false,
    };
    let floats = |b: &[u8]| b.chunks_exact(4).map(|c| f32::from_be_bytes([c[0], c[1], c[2], c[3]])).collect::<Vec<_>>();
    Ok(MstarChip {
        file: file.into(),
        header,
        rows,
        cols,
        target_type,
        azimuth_deg,
        depression_deg,
        magnitude: floats(&data[..4 * n]),
        phase: floats(&data[4 * n..]),
        md5_verified,
    })
}

/// The five real chips embedded in the crate (BMP2 `.000`, `.001`, `.002`, BTR70 `.004`, T72 `.015`).
///
/// # Errors
/// Only if the embedded files were corrupted at build time.
///
/// ```
/// let chips = datasets::mstar::samples()?;
/// let az: Vec<f64> = chips.iter().map(|c| c.azimuth_deg).collect();
/// assert_eq!(chips.len(), 5);
/// assert!((az[4] - 10.790657).abs() < 1e-9);
/// # Ok::<(), datasets::Error>(())
/// ```
#[cfg(feature = "mstar-samples")]
pub fn samples() -> Result<Vec<MstarChip>> {
    const FILES: [(&str, &[u8]); 5] = [
        ("BMP2_HB03787.000", include_bytes!("../data/mstar/BMP2_HB03787.000")),
        ("BMP2_HB03787.001", include_bytes!("../data/mstar/BMP2_HB03787.001")),
        ("BMP2_HB03787.002", include_bytes!("../data/mstar/BMP2_HB03787.002")),
        ("BTR70_HB03787.004", include_bytes!("../data/mstar/BTR70_HB03787.004")),
        ("T72_HB03787.015", include_bytes!("../data/mstar/T72_HB03787.015")),
    ];
    FILES.iter().map(|(name, bytes)| parse(bytes, name)).collect()
}

/// How a chip becomes a feature vector: the central `crop x crop` window of the magnitude image,
/// averaged over `pool x pool` blocks, optionally in decibels (`20 log10(m + 1e-6)`), giving
/// `(crop / pool)^2` features row-major.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChipFeatures {
    /// Side of the central crop in pixels (must not exceed the chip's sides).
    pub crop: usize,
    /// Side of the averaging blocks (must divide `crop`).
    pub pool: usize,
    /// Convert magnitudes to decibels before pooling.
    pub decibels: bool,
}

impl Default for ChipFeatures {
    /// `crop = 64`, `pool = 4`, decibels: 256 features.
    fn default() -> Self {
        ChipFeatures { crop: 64, pool: 4, decibels: true }
    }
}

impl ChipFeatures {
    /// The feature vector of `chip`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if `pool` is 0 or does not divide `crop`, or `crop` exceeds the
    /// chip; [`Error::NonFinite`] if a used magnitude is not finite.
    ///
    /// ```
    /// # #[cfg(feature = "mstar-samples")] {
    /// let chip = &datasets::mstar::samples()?[0];
    /// let f = datasets::mstar::ChipFeatures::default().extract(chip)?;
    /// assert_eq!(f.len(), 256);
    /// # }
    /// # Ok::<(), datasets::Error>(())
    /// ```
    pub fn extract(&self, chip: &MstarChip) -> Result<Vec<f64>> {
        if self.pool == 0 || self.crop == 0 || !self.crop.is_multiple_of(self.pool) {
            return Err(Error::param(
                "pool",
                format!("pool {} must be positive and divide crop {}", self.pool, self.crop),
            ));
        }
        if self.crop > chip.rows || self.crop > chip.cols {
            return Err(Error::param(
                "crop",
                format!("crop {} exceeds the {}x{} chip {}", self.crop, chip.rows, chip.cols, chip.file),
            ));
        }
        let (r0, c0) = ((chip.rows - self.crop) / 2, (chip.cols - self.crop) / 2);
        let side = self.crop / self.pool;
        let mut out = vec![0.0; side * side];
        for r in 0..self.crop {
            for c in 0..self.crop {
                let m = f64::from(chip.magnitude[(r0 + r) * chip.cols + c0 + c]);
                if !m.is_finite() {
                    return Err(Error::NonFinite {
                        what: format!("{} magnitude at ({}, {})", chip.file, r0 + r, c0 + c),
                        value: m,
                    });
                }
                let v = if self.decibels { 20.0 * (m.abs() + 1e-6).log10() } else { m };
                out[(r / self.pool) * side + c / self.pool] += v / (self.pool * self.pool) as f64;
            }
        }
        Ok(out)
    }
}

/// A data set from chips: classes are the distinct `TargetType`s sorted by name, views
/// `view_bin(TargetAz, n_views)`, one sensor `"sar"` with the [`ChipFeatures`] vector.
///
/// # Errors
/// [`Error::InvalidParameter`] for no chips or `n_views == 0`; [`Error::OneClass`] if every chip
/// has the same `TargetType`; the errors of [`ChipFeatures::extract`].
///
/// ```
/// # #[cfg(feature = "mstar-samples")] {
/// let chips = datasets::mstar::samples()?;
/// let d = datasets::mstar::dataset(&chips, 12, &Default::default())?;
/// assert_eq!(d.class_names(), &["bmp2_tank", "btr70_transport", "t72_tank"]);
/// let views: Vec<usize> = d.samples().iter().map(|s| s.view).collect();
/// assert_eq!(views, vec![11, 10, 0, 10, 0]);
/// # }
/// # Ok::<(), datasets::Error>(())
/// ```
pub fn dataset(chips: &[MstarChip], n_views: usize, features: &ChipFeatures) -> Result<Dataset> {
    if n_views == 0 {
        return Err(Error::param("n_views", "must be positive"));
    }
    let extracted = chips
        .iter()
        .map(|c| Ok((c.target_type.clone(), c.azimuth_deg, features.extract(c)?)))
        .collect::<Result<Vec<_>>>()?;
    assemble(extracted, n_views, "the chips")
}

/// The data set of `(target type, azimuth, features)` triples; `source` names them in errors.
fn assemble(chips: Vec<(String, f64, Vec<f64>)>, n_views: usize, source: &str) -> Result<Dataset> {
    if chips.is_empty() {
        return Err(Error::param("chips", format!("{source}: no chips")));
    }
    let mut names: Vec<String> = chips.iter().map(|c| c.0.clone()).collect();
    names.sort();
    names.dedup();
    if names.len() < 2 {
        return Err(Error::OneClass { part: source.to_string(), class_name: names[0].clone(), n_samples: chips.len() });
    }
    let dim = chips[0].2.len();
    let samples = chips
        .into_iter()
        .enumerate()
        .map(|(i, (target, az, f))| {
            Ok(Sample {
                class: names.binary_search(&target).unwrap_or(0),
                view: view_bin(az, n_views)?,
                features: vec![f],
                group: i,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    Dataset::new("MSTAR", names, n_views, vec![Sensor::new("sar", dim)], samples)
}

/// Reads the chips of `dir` as [`load_dir`] does and turns them into a data set as [`dataset`]
/// does, one chip at a time: each chip's image is dropped as soon as its [`ChipFeatures`] vector
/// is extracted, so memory holds the feature vectors (256 values per chip by default) and one
/// chip, not every chip's magnitudes and phases. The caps of [`Limits::default`] apply; see
/// [`load_dataset_with`].
///
/// # Errors
/// As [`load_dir`] and [`dataset`]: [`Error::InvalidParameter`] for a folder without chips or
/// `n_views == 0`, [`Error::OneClass`] (naming the folder) if every chip has one `TargetType`, the
/// errors of [`ChipFeatures::extract`] (naming the chip).
///
/// ```
/// use datasets::fixtures::{write_folder, Format, FolderSpec};
/// use rand::SeedableRng;
/// let dir = std::env::temp_dir().join(format!("mstar-doc-{}", std::process::id()));
/// let _ = std::fs::remove_dir_all(&dir);
/// let spec = FolderSpec { n_objects: 2, poses: 6, ..Default::default() };
/// write_folder(&dir, Format::Mstar, &spec, &mut rand::rngs::StdRng::seed_from_u64(0))?;
/// let d = datasets::mstar::load_dataset(&dir, 6, &Default::default())?;
/// assert_eq!((d.n_classes(), d.len(), d.sensors()[0].dim), (2, 12, 256));
/// std::fs::remove_dir_all(&dir).unwrap();
/// # Ok::<(), datasets::Error>(())
/// ```
pub fn load_dataset(dir: impl AsRef<Path>, n_views: usize, features: &ChipFeatures) -> Result<Dataset> {
    load_dataset_with(dir, n_views, features, &Limits::default())
}

/// [`load_dataset`] with the file-size cap of `limits`.
///
/// # Errors
/// As [`load_dataset`].
///
/// ```no_run
/// let limits = datasets::Limits { max_file_bytes: 4 << 30, ..Default::default() };
/// let d = datasets::mstar::load_dataset_with("MSTAR/TRAIN/17_DEG", 12, &Default::default(), &limits)?;
/// # Ok::<(), datasets::Error>(())
/// ```
pub fn load_dataset_with(
    dir: impl AsRef<Path>,
    n_views: usize,
    features: &ChipFeatures,
    limits: &Limits,
) -> Result<Dataset> {
    if n_views == 0 {
        return Err(Error::param("n_views", "must be positive"));
    }
    let dir = dir.as_ref();
    let mut extracted = Vec::new();
    for_each_chip(dir, limits, |chip| {
        extracted.push((chip.target_type.clone(), chip.azimuth_deg, features.extract(&chip)?));
        Ok(())
    })?;
    assemble(extracted, n_views, &dir.display().to_string())
}

/// Reads every file of `dir` (sorted by name, not recursing) for which [`looks_like_chip`] holds; other
/// files (MSTAR folders also hold JPEG previews and HTML) are skipped. Files are read with the caps
/// of [`Limits::default`]; see [`load_dir_with`].
///
/// # Errors
/// [`Error::Io`] if the folder or a file cannot be read; [`Error::LimitExceeded`] for a file
/// above [`Limits::max_file_bytes`]; the errors of [`parse`] for a file that begins with the magic
/// but is malformed.
///
/// ```no_run
/// let chips = datasets::mstar::load_dir("MSTAR/TRAIN/17_DEG")?;
/// let d = datasets::mstar::dataset(&chips, 12, &Default::default())?;
/// # Ok::<(), datasets::Error>(())
/// ```
pub fn load_dir(dir: impl AsRef<Path>) -> Result<Vec<MstarChip>> {
    load_dir_with(dir, &Limits::default())
}

/// [`load_dir`] with the file-size cap of `limits`. Only the first bytes of a file are read to
/// test for the magic, so large files of other kinds cost nothing; a chip larger than
/// `limits.max_file_bytes` is an error (MSTAR chips are about 130 kB).
///
/// # Errors
/// As [`load_dir`].
///
/// ```no_run
/// let limits = datasets::Limits { max_file_bytes: 4 << 30, ..Default::default() };
/// let scenes = datasets::mstar::load_dir_with("MSTAR/CLUTTER", &limits)?;
/// # Ok::<(), datasets::Error>(())
/// ```
pub fn load_dir_with(dir: impl AsRef<Path>, limits: &Limits) -> Result<Vec<MstarChip>> {
    let mut chips = Vec::new();
    for_each_chip(dir.as_ref(), limits, |chip| {
        chips.push(chip);
        Ok(())
    })?;
    Ok(chips)
}

/// Parses the chips of `dir` in name order, handing each to `f` as soon as it is read.
fn for_each_chip(dir: &Path, limits: &Limits, mut f: impl FnMut(MstarChip) -> Result<()>) -> Result<()> {
    use std::io::Read;
    let mut paths = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(io(dir))? {
        let path = entry.map_err(io(dir))?.path();
        if path.is_file() {
            paths.push(path);
        }
    }
    paths.sort();
    for path in paths {
        let mut head = Vec::with_capacity(16 + MAGIC.len());
        std::fs::File::open(&path)
            .and_then(|file| file.take((16 + MAGIC.len()) as u64).read_to_end(&mut head))
            .map_err(io(&path))?;
        if looks_like_chip(&head) {
            let bytes = read_file(&path, limits)?;
            f(parse(&bytes, &path.display().to_string())?)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chip_bytes(header_extra: &str, rows: usize, cols: usize, data_len: usize) -> Vec<u8> {
        let body =
            format!("NumberOfRows= {rows}\nNumberOfColumns= {cols}\nTargetType= t\nTargetAz= 45.0\n{header_extra}");
        let mut h = format!("[PhoenixHeaderVer01.04]\nPhoenixHeaderLength= 00000\n{body}{END}\n");
        let len = h.len();
        h = h.replace("PhoenixHeaderLength= 00000", &format!("PhoenixHeaderLength= {len:05}"));
        let mut b = h.into_bytes();
        b.extend((0..data_len).map(|i| (i % 7) as u8));
        b
    }

    #[test]
    fn synthetic_chip_round_trip_and_errors() {
        let c = parse(&chip_bytes("", 2, 3, 48), "c").unwrap();
        assert_eq!((c.rows, c.cols, c.magnitude.len(), c.phase.len(), c.md5_verified), (2, 3, 6, 6, false));
        assert_eq!(c.magnitude[0], f32::from_be_bytes([0, 1, 2, 3]));
        assert!(matches!(parse(&chip_bytes("", 2, 3, 47), "c"), Err(Error::Binary { .. })));
        assert!(matches!(parse(&chip_bytes("", 0, 3, 0), "c"), Err(Error::Field { .. })));
        let bad_md5 = chip_bytes("Chip_MD5_CheckSum= 00000000000000000000000000000000\n", 2, 3, 48);
        assert!(matches!(parse(&bad_md5, "c"), Err(Error::Checksum { .. })));
        let no_eq = chip_bytes("garbage line\n", 2, 3, 48);
        assert!(matches!(parse(&no_eq, "c"), Err(Error::Parse { line: 7, .. })));
        let huge = chip_bytes("", usize::MAX / 2, 3, 48);
        assert!(matches!(parse(&huge, "c"), Err(Error::Field { .. })));
    }

    #[cfg(feature = "mstar-samples")]
    #[test]
    fn real_chips_decode_with_verified_checksums() {
        let chips = samples().unwrap();
        let az = [346.491974, 315.512543, 13.191422, 302.006775, 10.790657];
        for (c, a) in chips.iter().zip(az) {
            assert!(c.md5_verified);
            assert!((c.azimuth_deg - a).abs() < 1e-9);
            assert_eq!(c.depression_deg, Some(17.0));
            assert!(c.magnitude.iter().all(|m| m.is_finite() && *m >= 0.0));
        }
        // First magnitudes of BMP2 .000 (big-endian f32 at offset 1976).
        assert_eq!(chips[0].magnitude[0], 0.038_785_934_f32);
        // A flipped data byte is caught by the checksum.
        let mut bytes = include_bytes!("../data/mstar/T72_HB03787.015").to_vec();
        let last = bytes.len() - 1;
        bytes[last] ^= 1;
        assert!(matches!(parse(&bytes, "t72"), Err(Error::Checksum { .. })));
    }
}
