//! The discriminative observation model "DiscObs": `O(s', a, o) ∝ exp(s_{x', z', a}(o))`.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::scorer::Scorer;

/// A row-stochastic table `p(o | c)` over `n_symbols` quantized observation values for each
/// of `n_classes` classes, built from a scorer (Sec. 4 of the paper, "POMDP-DC w/ DiscObs").
///
/// How: every quantized observation value `o` has a representative feature vector `r_o` (for
/// a quantizer, the bin centre or the mean of the training vectors falling in the bin). With
/// `s_c(r_o)` the scorer's score of class `c`,
///
/// ```text
/// p(o | c) = exp(s_c(r_o)) / sum_{o'} exp(s_c(r_{o'}))
/// ```
///
/// Why this normalisation: a POMDP observation function `O(s', a, .)` must be a probability
/// distribution over observations for each state (here, each class `c = x'`) and action, so
/// each class's row is normalised over the observation values; normalising over classes
/// instead would give a posterior `p(c | o)`, not a likelihood. The paper's `∝` leaves the
/// constant free; this is the only choice that makes each row a distribution. The softmax is
/// computed with the row maximum subtracted, so large scores do not overflow.
///
/// Deserialisation checks the invariants [`DiscObs::from_scorer`] guarantees: at least one
/// class and one symbol, `n_classes * n_symbols` entries in `[0, 1]`, each row summing to one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawDiscObs")]
pub struct DiscObs {
    n_classes: usize,
    n_symbols: usize,
    /// Class-major `p(o | c)`: row `c` has `n_symbols` entries.
    table: Vec<f64>,
}

/// The serialised fields of a [`DiscObs`], before validation.
#[derive(Deserialize)]
struct RawDiscObs {
    n_classes: usize,
    n_symbols: usize,
    table: Vec<f64>,
}

impl TryFrom<RawDiscObs> for DiscObs {
    type Error = Error;
    fn try_from(r: RawDiscObs) -> Result<Self> {
        if r.n_classes == 0 || r.n_symbols == 0 {
            return Err(Error::Empty { what: "DiscObs table (n_classes or n_symbols = 0)" });
        }
        let expected = r.n_classes.checked_mul(r.n_symbols).ok_or(Error::DimensionMismatch {
            what: "DiscObs table (n_classes * n_symbols)",
            expected: usize::MAX,
            got: r.table.len(),
        })?;
        if r.table.len() != expected {
            return Err(Error::DimensionMismatch {
                what: "DiscObs table (n_classes * n_symbols)",
                expected,
                got: r.table.len(),
            });
        }
        for (class, row) in r.table.chunks_exact(r.n_symbols).enumerate() {
            if let Some(symbol) = row.iter().position(|p| !(0.0..=1.0).contains(p)) {
                return Err(Error::Invalid {
                    what: "DiscObs table",
                    reason: format!("p(symbol {symbol} | class {class}) = {} is not a probability", row[symbol]),
                });
            }
            let total: f64 = row.iter().sum();
            if (total - 1.0).abs() > 1e-9 * r.n_symbols as f64 {
                return Err(Error::Invalid {
                    what: "DiscObs table",
                    reason: format!("row of class {class} sums to {total}, not 1"),
                });
            }
        }
        Ok(DiscObs { n_classes: r.n_classes, n_symbols: r.n_symbols, table: r.table })
    }
}

impl DiscObs {
    /// Build the table from `scorer` and the representatives of the observation values:
    /// `representatives` holds `n_symbols` row-major vectors of length `scorer.dim()`.
    /// `temperature > 0` divides the scores (`1.0` is the paper's model; larger flattens it).
    ///
    /// # Errors
    /// [`Error::Empty`] for no representative; [`Error::DimensionMismatch`] if the length is
    /// not a multiple of the scorer's dimension; [`Error::InvalidParameter`] for a bad
    /// temperature (also one so small that a score divided by it overflows); the scorer's
    /// errors (non-finite representatives).
    ///
    /// ```
    /// # use discriminative::*;
    /// # use rand::SeedableRng;
    /// let d = Dataset::new(vec![-1.0, -0.5, 0.5, 1.0], 1, vec![0, 0, 1, 1], 2)?;
    /// let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(0);
    /// let svm = LinearModel::fit(&d, &TrainParams::new(Solver::L2LossSvmDual), &mut rng)?;
    /// // three quantization bins with centres -1, 0, 1
    /// let obs = DiscObs::from_scorer(&svm, &[-1.0, 0.0, 1.0], 1.0)?;
    /// let row1 = obs.row(1)?;
    /// assert!((row1.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    /// assert!(row1[2] > row1[0]); // class 1 makes the right bin more likely
    /// # Ok::<(), discriminative::Error>(())
    /// ```
    pub fn from_scorer<S: Scorer + ?Sized>(scorer: &S, representatives: &[f64], temperature: f64) -> Result<Self> {
        if !(temperature.is_finite() && temperature > 0.0) {
            return Err(Error::InvalidParameter {
                name: "temperature",
                value: temperature,
                reason: "must be finite and > 0",
            });
        }
        let dim = scorer.dim();
        if representatives.is_empty() {
            return Err(Error::Empty { what: "bin representatives" });
        }
        if dim == 0 || !representatives.len().is_multiple_of(dim) {
            return Err(Error::DimensionMismatch {
                what: "bin representatives (a multiple of the scorer's dim)",
                expected: dim * representatives.len().div_ceil(dim.max(1)),
                got: representatives.len(),
            });
        }
        let n_symbols = representatives.len() / dim;
        let k = scorer.n_classes();
        let mut table = vec![0.0; k * n_symbols];
        let mut s = vec![0.0; k];
        for (o, r) in representatives.chunks_exact(dim).enumerate() {
            scorer.scores(r, &mut s)?;
            for c in 0..k {
                let v = s[c] / temperature;
                if !v.is_finite() {
                    return Err(Error::InvalidParameter {
                        name: "temperature",
                        value: temperature,
                        reason: "dividing a score by it overflows; use a larger temperature",
                    });
                }
                table[c * n_symbols + o] = v;
            }
        }
        for row in table.chunks_exact_mut(n_symbols) {
            let m = row.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let mut z = 0.0;
            for v in row.iter_mut() {
                *v = (*v - m).exp();
                z += *v;
            }
            for v in row.iter_mut() {
                *v /= z;
            }
        }
        Ok(Self { n_classes: k, n_symbols, table })
    }

    /// Number of classes (rows).
    pub fn n_classes(&self) -> usize {
        self.n_classes
    }

    /// Number of observation values (columns).
    pub fn n_symbols(&self) -> usize {
        self.n_symbols
    }

    /// `p(. | class)`, summing to one.
    ///
    /// # Errors
    /// [`Error::ClassOutOfRange`].
    pub fn row(&self, class: usize) -> Result<&[f64]> {
        if class >= self.n_classes {
            return Err(Error::ClassOutOfRange { class, n_classes: self.n_classes });
        }
        Ok(&self.table[class * self.n_symbols..(class + 1) * self.n_symbols])
    }

    /// `p(symbol | class)`.
    ///
    /// # Errors
    /// [`Error::ClassOutOfRange`], [`Error::SymbolOutOfRange`].
    pub fn prob(&self, class: usize, symbol: usize) -> Result<f64> {
        let row = self.row(class)?;
        row.get(symbol).copied().ok_or(Error::SymbolOutOfRange { symbol, n_symbols: self.n_symbols })
    }

    /// The whole table, class-major (`n_classes * n_symbols`).
    pub fn table(&self) -> &[f64] {
        &self.table
    }
}
