//! Dense, row-major, labelled training data, validated once at construction.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Check that `x` holds finite values only; `row` is reported in the error.
pub(crate) fn check_finite_row(x: &[f64], row: usize) -> Result<()> {
    match x.iter().position(|v| !v.is_finite()) {
        Some(column) => Err(Error::NonFinite { row, column, value: x[column] }),
        None => Ok(()),
    }
}

/// A labelled data set: `n_rows` feature vectors of length `dim`, stored row-major in one
/// contiguous `Vec<f64>`, and one class label in `0..n_classes` per row.
///
/// Construction checks everything the trainers rely on, so a `Dataset` is always valid:
/// non-empty, finite, labels in range, at least two classes and no declared class without
/// a sample. Deserialisation goes through the same checks ([`Dataset::new`]), so a `Dataset`
/// read from a file is valid too:
///
/// ```
/// use discriminative::Dataset;
/// let bad = r#"{"features":[0.0,1.0],"labels":[0,7],"dim":1,"n_classes":2}"#;
/// let err = serde_json::from_str::<Dataset>(bad).unwrap_err().to_string();
/// assert!(err.contains("label 7 at row 1"), "{err}");
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawDataset")]
pub struct Dataset {
    features: Vec<f64>,
    labels: Vec<usize>,
    dim: usize,
    n_classes: usize,
}

/// The serialised fields of a [`Dataset`], before validation.
#[derive(Deserialize)]
struct RawDataset {
    features: Vec<f64>,
    labels: Vec<usize>,
    dim: usize,
    n_classes: usize,
}

impl TryFrom<RawDataset> for Dataset {
    type Error = Error;
    fn try_from(r: RawDataset) -> Result<Self> {
        Dataset::new(r.features, r.dim, r.labels, r.n_classes)
    }
}

impl Dataset {
    /// Build a data set from row-major `features` (`labels.len() * dim` values).
    ///
    /// # Errors
    /// [`Error::Empty`] if there is no row or `dim == 0`; [`Error::DimensionMismatch`] if
    /// `features.len() != labels.len() * dim`; [`Error::NonFinite`] for NaN or infinite
    /// values; [`Error::SingleClass`] if `n_classes < 2`; [`Error::LabelOutOfRange`];
    /// [`Error::OneClass`] if every row has the same label; [`Error::EmptyClass`] if a class
    /// in `0..n_classes` has no row.
    ///
    /// ```
    /// use discriminative::Dataset;
    /// let d = Dataset::new(vec![0.0, 1.0, 1.0, 0.0], 2, vec![0, 1], 2)?;
    /// assert_eq!((d.n_rows(), d.dim(), d.n_classes()), (2, 2, 2));
    /// assert!(Dataset::new(vec![f64::NAN, 1.0], 2, vec![0], 2).is_err());
    /// # Ok::<(), discriminative::Error>(())
    /// ```
    pub fn new(features: Vec<f64>, dim: usize, labels: Vec<usize>, n_classes: usize) -> Result<Self> {
        if labels.is_empty() {
            return Err(Error::Empty { what: "data set" });
        }
        if dim == 0 {
            return Err(Error::Empty { what: "feature vector (dim = 0)" });
        }
        let expected = labels.len().checked_mul(dim).ok_or(Error::DimensionMismatch {
            what: "feature matrix",
            expected: usize::MAX,
            got: features.len(),
        })?;
        if features.len() != expected {
            return Err(Error::DimensionMismatch {
                what: "feature matrix (rows * dim)",
                expected,
                got: features.len(),
            });
        }
        if n_classes < 2 {
            return Err(Error::SingleClass { n_classes });
        }
        for (row, x) in features.chunks_exact(dim).enumerate() {
            check_finite_row(x, row)?;
        }
        let mut count = vec![0usize; n_classes];
        for (row, &label) in labels.iter().enumerate() {
            if label >= n_classes {
                return Err(Error::LabelOutOfRange { row, label, n_classes });
            }
            count[label] += 1;
        }
        if count.iter().filter(|&&c| c > 0).count() == 1 {
            return Err(Error::OneClass { class: labels[0], n_rows: labels.len() });
        }
        if let Some(class) = count.iter().position(|&c| c == 0) {
            return Err(Error::EmptyClass { class });
        }
        Ok(Self { features, labels, dim, n_classes })
    }

    /// Concatenate the feature vectors of several data sets row by row (the joint observation
    /// space of eq. (9)): row `i` of the result is row `i` of `parts[0]`, then of `parts[1]`, ...
    ///
    /// # Errors
    /// [`Error::Empty`] if `parts` is empty; [`Error::DimensionMismatch`] if the parts differ in
    /// row count or number of classes; [`Error::LabelMismatch`] if they differ in a label (row
    /// `i` must be the same object in every part).
    ///
    /// ```
    /// use discriminative::Dataset;
    /// let a = Dataset::new(vec![1.0, 2.0], 1, vec![0, 1], 2)?;
    /// let b = Dataset::new(vec![3.0, 4.0], 1, vec![0, 1], 2)?;
    /// let j = Dataset::hconcat(&[&a, &b])?;
    /// assert_eq!(j.row(1), &[2.0, 4.0]);
    /// # Ok::<(), discriminative::Error>(())
    /// ```
    pub fn hconcat(parts: &[&Dataset]) -> Result<Self> {
        let first = parts.first().ok_or(Error::Empty { what: "list of data sets to concatenate" })?;
        for p in &parts[1..] {
            if p.n_rows() != first.n_rows() {
                return Err(Error::DimensionMismatch {
                    what: "row count of concatenated data sets",
                    expected: first.n_rows(),
                    got: p.n_rows(),
                });
            }
            if p.n_classes != first.n_classes {
                return Err(Error::DimensionMismatch {
                    what: "class count of concatenated data sets",
                    expected: first.n_classes,
                    got: p.n_classes,
                });
            }
            if let Some(row) = (0..p.n_rows()).find(|&i| p.labels[i] != first.labels[i]) {
                return Err(Error::LabelMismatch { row, expected: first.labels[row], got: p.labels[row] });
            }
        }
        let dim: usize = parts.iter().map(|p| p.dim).sum();
        let mut features = Vec::with_capacity(dim * first.n_rows());
        for i in 0..first.n_rows() {
            for p in parts {
                features.extend_from_slice(p.row(i));
            }
        }
        Ok(Self { features, labels: first.labels.clone(), dim, n_classes: first.n_classes })
    }

    /// Number of rows (samples).
    pub fn n_rows(&self) -> usize {
        self.labels.len()
    }

    /// Length of each feature vector.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Number of classes.
    pub fn n_classes(&self) -> usize {
        self.n_classes
    }

    /// The labels, one per row.
    pub fn labels(&self) -> &[usize] {
        &self.labels
    }

    /// All features, row-major.
    pub fn features(&self) -> &[f64] {
        &self.features
    }

    /// Feature vector of row `i`.
    ///
    /// # Panics
    /// If `i >= self.n_rows()` (an index error, like slice indexing).
    pub fn row(&self, i: usize) -> &[f64] {
        &self.features[i * self.dim..(i + 1) * self.dim]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_bad_input() {
        assert_eq!(Dataset::new(vec![], 2, vec![], 2), Err(Error::Empty { what: "data set" }));
        assert!(matches!(
            Dataset::new(vec![1.0; 3], 2, vec![0, 1], 2),
            Err(Error::DimensionMismatch { expected: 4, got: 3, .. })
        ));
        assert!(matches!(
            Dataset::new(vec![1.0, f64::INFINITY], 1, vec![0, 1], 2),
            Err(Error::NonFinite { row: 1, column: 0, .. })
        ));
        assert_eq!(Dataset::new(vec![1.0, 2.0], 1, vec![0, 0], 1), Err(Error::SingleClass { n_classes: 1 }));
        assert_eq!(Dataset::new(vec![1.0, 2.0], 1, vec![0, 2], 3), Err(Error::EmptyClass { class: 1 }));
        assert_eq!(Dataset::new(vec![1.0, 2.0], 1, vec![1, 1], 2), Err(Error::OneClass { class: 1, n_rows: 2 }));
        assert!(matches!(
            Dataset::new(vec![1.0, 2.0], 1, vec![0, 5], 3),
            Err(Error::LabelOutOfRange { row: 1, label: 5, .. })
        ));
    }

    #[test]
    fn hconcat_checks_labels() {
        let a = Dataset::new(vec![1.0, 2.0], 1, vec![0, 1], 2).unwrap();
        let b = Dataset::new(vec![1.0, 2.0], 1, vec![1, 0], 2).unwrap();
        assert_eq!(Dataset::hconcat(&[&a, &b]), Err(Error::LabelMismatch { row: 0, expected: 0, got: 1 }));
        let j = Dataset::hconcat(&[&a, &a]).unwrap();
        assert_eq!(j.dim(), 2);
        assert_eq!(j.row(0), &[1.0, 1.0]);
    }
}
