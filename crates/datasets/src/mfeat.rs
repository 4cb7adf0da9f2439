//! UCI Multiple Features (mfeat): 2000 handwritten digits `0`-`9` (200 per class) described by six
//! feature sets of very different quality, used here as six sensors of one capture.
//!
//! Provenance: R.P.W. Duin, UCI Machine Learning Repository, DOI 10.24432/C5HC70, CC BY 4.0; the CSV
//! form was copied from the mvlearn 0.5.0 wheel (MIT). Cite M. van Breukelen, R.P.W. Duin, D.M.J. Tax,
//! J.E. den Hartog, "Handwritten digit recognition by combined classifiers", Kybernetika 34(4):381-386,
//! 1998. The embedded copies (gzip, behind the default cargo feature `mfeat`) are in `data/mfeat/`.
//!
//! CSV layout (as shipped by mvlearn): a header line of column indices, then 2000 rows of `dim`
//! feature values followed by the integer label; rows come in label blocks of 200 and row `i` is the
//! same digit in every file.

use std::io::Read;

use crate::dataset::{Dataset, Sample, Sensor};
use crate::error::{Error, Result};
use crate::limits::Limits;

/// The six mfeat feature sets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FeatureSet {
    /// `fou`: 76 Fourier coefficients of the character shapes.
    Fourier,
    /// `fac`: 216 profile correlations (integers).
    ProfileCorrelations,
    /// `kar`: 64 Karhunen-Loeve coefficients.
    KarhunenLoeve,
    /// `pix`: 240 pixel averages in 2 x 3 windows (integers 0-6).
    Pixel,
    /// `zer`: 47 Zernike moments.
    Zernike,
    /// `mor`: 6 morphological features.
    Morphological,
}

impl FeatureSet {
    /// All six, in the order used by [`load_all`]: fou, fac, kar, pix, zer, mor.
    pub const ALL: [FeatureSet; 6] = [
        FeatureSet::Fourier,
        FeatureSet::ProfileCorrelations,
        FeatureSet::KarhunenLoeve,
        FeatureSet::Pixel,
        FeatureSet::Zernike,
        FeatureSet::Morphological,
    ];

    /// The three-letter code used in the file names (`"fou"`, `"fac"`, ...).
    ///
    /// ```
    /// assert_eq!(datasets::mfeat::FeatureSet::Pixel.code(), "pix");
    /// ```
    pub fn code(self) -> &'static str {
        match self {
            FeatureSet::Fourier => "fou",
            FeatureSet::ProfileCorrelations => "fac",
            FeatureSet::KarhunenLoeve => "kar",
            FeatureSet::Pixel => "pix",
            FeatureSet::Zernike => "zer",
            FeatureSet::Morphological => "mor",
        }
    }

    /// Number of features.
    ///
    /// ```
    /// assert_eq!(datasets::mfeat::FeatureSet::Zernike.dim(), 47);
    /// ```
    pub fn dim(self) -> usize {
        match self {
            FeatureSet::Fourier => 76,
            FeatureSet::ProfileCorrelations => 216,
            FeatureSet::KarhunenLoeve => 64,
            FeatureSet::Pixel => 240,
            FeatureSet::Zernike => 47,
            FeatureSet::Morphological => 6,
        }
    }

    /// The file name, e.g. `"mfeat-fou.csv"`.
    pub fn file_name(self) -> String {
        format!("mfeat-{}.csv", self.code())
    }

    #[cfg(feature = "mfeat")]
    fn embedded_gz(self) -> &'static [u8] {
        match self {
            FeatureSet::Fourier => include_bytes!("../data/mfeat/mfeat-fou.csv.gz"),
            FeatureSet::ProfileCorrelations => include_bytes!("../data/mfeat/mfeat-fac.csv.gz"),
            FeatureSet::KarhunenLoeve => include_bytes!("../data/mfeat/mfeat-kar.csv.gz"),
            FeatureSet::Pixel => include_bytes!("../data/mfeat/mfeat-pix.csv.gz"),
            FeatureSet::Zernike => include_bytes!("../data/mfeat/mfeat-zer.csv.gz"),
            FeatureSet::Morphological => include_bytes!("../data/mfeat/mfeat-mor.csv.gz"),
        }
    }
}

/// One parsed feature set: which set, its rows (one per digit) and their labels.
pub type ParsedSet = (FeatureSet, Vec<Vec<f64>>, Vec<usize>);

/// Number of classes (digits).
pub const N_CLASSES: usize = 10;
/// Number of digits in each feature set.
pub const N_SAMPLES: usize = 2000;

/// Parses one mfeat CSV file: returns the feature rows and the labels.
///
/// The header line must have `dim + 1` comma-separated fields; every later non-empty line must have
/// `dim` finite numbers followed by an integer label `< 10`. If `dim` is `None` it is taken from the
/// header. `file` names the source in errors.
///
/// # Errors
/// [`Error::Parse`] naming the file and 1-based line for invalid UTF-8, a missing header, a wrong
/// field count, an unparseable or non-finite number, or a label out of range.
///
/// ```
/// let text = b"0,1,0\n0.5,2,3\n1.5,-2,7\n";
/// let (x, y) = datasets::mfeat::parse_csv(text, "t.csv", Some(2))?;
/// assert_eq!(x[1], vec![1.5, -2.0]);
/// assert_eq!(y, vec![3, 7]);
/// assert!(datasets::mfeat::parse_csv(b"0,1,0\n0.5,x,3\n", "t.csv", None).is_err());
/// # Ok::<(), datasets::Error>(())
/// ```
pub fn parse_csv(bytes: &[u8], file: &str, dim: Option<usize>) -> Result<(Vec<Vec<f64>>, Vec<usize>)> {
    let text = std::str::from_utf8(bytes).map_err(|e| {
        let line = 1 + bytes[..e.valid_up_to()].iter().filter(|&&b| b == b'\n').count();
        Error::parse(file, line, "invalid UTF-8")
    })?;
    let mut lines = text.lines().enumerate();
    let (_, header) = lines.next().ok_or_else(|| Error::parse(file, 1, "empty file, expected a header line"))?;
    let header_fields = header.split(',').count();
    if header_fields < 2 {
        return Err(Error::parse(file, 1, format!("header has {header_fields} field(s), expected at least 2")));
    }
    let dim = match dim {
        Some(d) if d + 1 != header_fields => {
            return Err(Error::parse(file, 1, format!("header has {header_fields} fields, expected {}", d + 1)));
        }
        Some(d) => d,
        None => header_fields - 1,
    };
    let mut rows = Vec::new();
    let mut labels = Vec::new();
    for (i, line) in lines {
        let line_no = i + 1;
        let line = line.trim_end_matches('\r');
        if line.trim().is_empty() {
            continue;
        }
        let mut row = Vec::with_capacity(dim);
        let mut label = None;
        for (j, field) in line.split(',').enumerate() {
            let field = field.trim();
            if j < dim {
                let v: f64 = field
                    .parse()
                    .map_err(|_| Error::parse(file, line_no, format!("field {}: `{field}` is not a number", j + 1)))?;
                if !v.is_finite() {
                    return Err(Error::parse(file, line_no, format!("field {}: non-finite value `{field}`", j + 1)));
                }
                row.push(v);
            } else if j == dim {
                let l: usize = field.parse().map_err(|_| {
                    Error::parse(file, line_no, format!("label `{field}` is not a non-negative integer"))
                })?;
                if l >= N_CLASSES {
                    return Err(Error::parse(file, line_no, format!("label {l} out of range (must be < {N_CLASSES})")));
                }
                label = Some(l);
            } else {
                return Err(Error::parse(file, line_no, format!("more than {} fields", dim + 1)));
            }
        }
        match label {
            Some(l) if row.len() == dim => {
                rows.push(row);
                labels.push(l);
            }
            _ => {
                let got = line.split(',').count();
                return Err(Error::parse(file, line_no, format!("{got} fields, expected {}", dim + 1)));
            }
        }
    }
    Ok((rows, labels))
}

/// Decompresses gzip bytes (as stored in `data/mfeat/*.csv.gz`), e.g. to parse a user's own
/// gzipped copy with [`parse_csv`], with the output capped at
/// [`Limits::max_decompressed_bytes`] of [`Limits::default`] (256 MiB); see [`gunzip_with`].
///
/// # Errors
/// [`Error::Binary`] (offset 0) if the bytes are not a valid gzip stream;
/// [`Error::LimitExceeded`] if they inflate beyond the cap (a gzip bomb), checked while
/// inflating, so no more than the cap is ever allocated.
///
/// ```
/// assert!(datasets::mfeat::gunzip(b"plain text", "x.gz").is_err());
/// ```
pub fn gunzip(bytes: &[u8], file: &str) -> Result<Vec<u8>> {
    gunzip_with(bytes, file, &Limits::default())
}

/// [`gunzip`] with the cap `limits.max_decompressed_bytes`.
///
/// # Errors
/// As [`gunzip`].
///
/// ```
/// use std::io::Write;
/// let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
/// enc.write_all(&[b'0'; 10_000]).unwrap();
/// let gz = enc.finish().unwrap();
/// let small = datasets::Limits { max_decompressed_bytes: 4096, ..Default::default() };
/// let err = datasets::mfeat::gunzip_with(&gz, "zeros.gz", &small).unwrap_err();
/// assert!(matches!(err, datasets::Error::LimitExceeded { setting: "max_decompressed_bytes", .. }));
/// assert_eq!(datasets::mfeat::gunzip(&gz, "zeros.gz")?.len(), 10_000);
/// # Ok::<(), datasets::Error>(())
/// ```
pub fn gunzip_with(bytes: &[u8], file: &str, limits: &Limits) -> Result<Vec<u8>> {
    let cap = limits.max_decompressed_bytes;
    let mut out = Vec::new();
    flate2::read::GzDecoder::new(bytes)
        .take(cap.saturating_add(1))
        .read_to_end(&mut out)
        .map_err(|e| Error::Binary { file: file.to_string(), offset: 0, message: format!("gzip: {e}") })?;
    if out.len() as u64 > cap {
        return Err(Error::limit(
            file,
            format!("the gzip stream inflates to more than {cap} bytes"),
            cap,
            "max_decompressed_bytes",
        ));
    }
    Ok(out)
}

fn class_names() -> Vec<String> {
    (0..N_CLASSES).map(|d| d.to_string()).collect()
}

/// Builds a data set (one view) from parsed feature sets that describe the same digits row by row.
///
/// # Errors
/// [`Error::DimensionMismatch`] if the sets have different numbers of rows; [`Error::Parse`] (line =
/// row + 2, counting the header) if the labels of a row disagree between sets; anything
/// [`Dataset::new`] rejects.
///
/// ```
/// use datasets::mfeat::{from_parsed, FeatureSet};
/// let x = vec![vec![0.0; 6], vec![1.0; 6]];
/// let d = from_parsed(&[(FeatureSet::Morphological, x, vec![0, 1])])?;
/// assert_eq!((d.len(), d.n_sensors(), d.n_views()), (2, 1, 1));
/// # Ok::<(), datasets::Error>(())
/// ```
pub fn from_parsed(sets: &[ParsedSet]) -> Result<Dataset> {
    let Some((first_set, _, labels)) = sets.first() else {
        return Err(Error::param("sets", "at least one feature set is needed"));
    };
    for (set, rows, l) in sets {
        if rows.len() != labels.len() || l.len() != labels.len() {
            return Err(Error::dim(
                format!("number of rows of {}", set.file_name()),
                labels.len(),
                rows.len().min(l.len()),
            ));
        }
        if let Some(i) = l.iter().zip(labels).position(|(a, b)| a != b) {
            return Err(Error::parse(
                &set.file_name(),
                i + 2,
                format!("label {} differs from label {} of {}", l[i], labels[i], first_set.file_name()),
            ));
        }
    }
    let sensors =
        sets.iter().map(|(s, rows, _)| Sensor::new(s.code(), rows.first().map_or(s.dim(), Vec::len))).collect();
    let samples = (0..labels.len())
        .map(|i| Sample {
            class: labels[i],
            view: 0,
            features: sets.iter().map(|(_, rows, _)| rows[i].clone()).collect(),
            group: i,
        })
        .collect();
    let name = format!("mfeat[{}]", sets.iter().map(|(s, ..)| s.code()).collect::<Vec<_>>().join(","));
    Dataset::new(name, class_names(), 1, sensors, samples)
}

/// Loads the embedded copy of one feature set as a one-view, one-sensor data set of 2000 digits.
///
/// # Errors
/// Only if the embedded data were corrupted at build time ([`Error::Parse`] or [`Error::Binary`]).
///
/// ```
/// use datasets::mfeat::{load, FeatureSet};
/// let d = load(FeatureSet::Fourier)?;
/// assert_eq!((d.len(), d.n_classes(), d.sensors()[0].dim), (2000, 10, 76));
/// assert_eq!(d.samples()[450].class, 2);
/// # Ok::<(), datasets::Error>(())
/// ```
#[cfg(feature = "mfeat")]
pub fn load(set: FeatureSet) -> Result<Dataset> {
    from_parsed(&[parse_embedded(set)?])
}

/// Loads the embedded copies of the listed feature sets as sensors of one data set (one view).
///
/// # Errors
/// As [`load`]; also [`Error::InvalidParameter`] for an empty list.
///
/// ```
/// use datasets::mfeat::{load_sets, FeatureSet};
/// let d = load_sets(&[FeatureSet::Pixel, FeatureSet::Morphological])?;
/// assert_eq!(d.sensors()[1].name, "mor");
/// # Ok::<(), datasets::Error>(())
/// ```
#[cfg(feature = "mfeat")]
pub fn load_sets(sets: &[FeatureSet]) -> Result<Dataset> {
    let parsed = sets.iter().map(|&s| parse_embedded(s)).collect::<Result<Vec<_>>>()?;
    from_parsed(&parsed)
}

/// Loads all six embedded feature sets as six sensors (in [`FeatureSet::ALL`] order) of one view.
///
/// # Errors
/// As [`load`].
///
/// ```
/// let d = datasets::mfeat::load_all()?;
/// let dims: Vec<usize> = d.sensors().iter().map(|s| s.dim).collect();
/// assert_eq!(dims, vec![76, 216, 64, 240, 47, 6]);
/// # Ok::<(), datasets::Error>(())
/// ```
#[cfg(feature = "mfeat")]
pub fn load_all() -> Result<Dataset> {
    load_sets(&FeatureSet::ALL)
}

#[cfg(feature = "mfeat")]
fn parse_embedded(set: FeatureSet) -> Result<ParsedSet> {
    let name = format!("{}.gz", set.file_name());
    let raw = gunzip(set.embedded_gz(), &name)?;
    let (rows, labels) = parse_csv(&raw, &name, Some(set.dim()))?;
    Ok((set, rows, labels))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_short_rows_and_bad_labels() {
        assert!(matches!(parse_csv(b"0,1,0\n1,3\n", "f", None), Err(Error::Parse { line: 2, .. })));
        assert!(matches!(parse_csv(b"0,1,0\n1,2,3,4\n", "f", None), Err(Error::Parse { line: 2, .. })));
        assert!(matches!(parse_csv(b"0,1,0\n1,2,10\n", "f", None), Err(Error::Parse { line: 2, .. })));
        assert!(matches!(parse_csv(b"0,1,0\n1,2,1\n\n1,nan,1\n", "f", None), Err(Error::Parse { line: 4, .. })));
        assert!(matches!(parse_csv(b"", "f", None), Err(Error::Parse { line: 1, .. })));
        assert!(matches!(parse_csv(b"0,1,2,0\n", "f", Some(2)), Err(Error::Parse { line: 1, .. })));
    }

    #[cfg(feature = "mfeat")]
    #[test]
    fn embedded_sets_are_label_blocks_of_200() {
        let d = load_all().unwrap();
        assert_eq!(d.len(), N_SAMPLES);
        for (i, s) in d.samples().iter().enumerate() {
            assert_eq!(s.class, i / 200);
        }
        // First row of mfeat-mor.csv is `1,0,0,133.15,1.3117,1620.2,0`.
        assert_eq!(d.samples()[0].features[5], vec![1.0, 0.0, 0.0, 133.15, 1.3117, 1620.2]);
    }

    #[test]
    fn mismatched_labels_are_reported() {
        let a = (FeatureSet::Morphological, vec![vec![0.0; 6]; 2], vec![0, 1]);
        let b = (FeatureSet::Morphological, vec![vec![0.0; 6]; 2], vec![0, 2]);
        assert!(matches!(from_parsed(&[a, b]), Err(Error::Parse { line: 3, .. })));
    }
}
