//! Naive Bayes over quantized observations, eq. (7): the generative baseline.

use serde::{Deserialize, Serialize};

use crate::bank::ViewSensor;
use crate::error::{Error, Result};
use crate::scorer::argmax;

/// Smoothed likelihood table of one (view, sensor) pair: `log p(o | c)` for `n_symbols`
/// quantized values `o` and each class `c`.
///
/// Invariants, checked on deserialisation too: `n_symbols >= 1`, one row of `n_symbols`
/// finite log-probabilities per class, each row a distribution (`sum_o p(o | c) = 1`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawNbTable")]
pub struct NbTable {
    n_symbols: usize,
    /// Class-major log-likelihoods.
    log_lik: Vec<f64>,
}

/// The serialised fields of an [`NbTable`], before validation.
#[derive(Deserialize)]
struct RawNbTable {
    n_symbols: usize,
    log_lik: Vec<f64>,
}

impl TryFrom<RawNbTable> for NbTable {
    type Error = Error;
    fn try_from(r: RawNbTable) -> Result<Self> {
        if r.n_symbols == 0 {
            return Err(Error::Empty { what: "observation alphabet of a naive Bayes table (n_symbols = 0)" });
        }
        if r.log_lik.is_empty() || !r.log_lik.len().is_multiple_of(r.n_symbols) {
            return Err(Error::DimensionMismatch {
                what: "log-likelihoods of a naive Bayes table (a positive multiple of n_symbols)",
                expected: r.n_symbols * r.log_lik.len().div_ceil(r.n_symbols).max(1),
                got: r.log_lik.len(),
            });
        }
        for (class, row) in r.log_lik.chunks_exact(r.n_symbols).enumerate() {
            if let Some(symbol) = row.iter().position(|v| !(v.is_finite() && *v <= 1e-12)) {
                return Err(Error::Invalid {
                    what: "naive Bayes table",
                    reason: format!(
                        "log p(symbol {symbol} | class {class}) = {} is not a finite log-probability (<= 0)",
                        row[symbol]
                    ),
                });
            }
            let total: f64 = row.iter().map(|v| v.exp()).sum();
            if (total - 1.0).abs() > 1e-9 * r.n_symbols as f64 {
                return Err(Error::Invalid {
                    what: "naive Bayes table",
                    reason: format!("the likelihoods of class {class} sum to {total}, not 1"),
                });
            }
        }
        Ok(NbTable { n_symbols: r.n_symbols, log_lik: r.log_lik })
    }
}

impl NbTable {
    /// Number of observation values.
    pub fn n_symbols(&self) -> usize {
        self.n_symbols
    }

    /// Log-likelihood rows, class-major (`n_classes * n_symbols`).
    pub fn log_likelihoods(&self) -> &[f64] {
        &self.log_lik
    }
}

/// One training observation: under `pair`, an object of class `class` produced `symbol`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct NbSample {
    /// The (view, sensor) pair the observation was taken under.
    pub pair: ViewSensor,
    /// The true class.
    pub class: usize,
    /// The quantized observation value.
    pub symbol: usize,
}

/// Naive Bayes classifier of eq. (7),
/// `x^ = argmax_c p(X = c) prod_t p(O_{t+1} | X = c, Z_{t+1}, A_t)`, with one likelihood
/// table per (view, sensor) pair estimated by additive (Laplace for `alpha = 1`) smoothing:
///
/// ```text
/// p(o | c, Z, A) = (n_{c,o} + alpha) / (n_c + alpha * M)
/// ```
///
/// with `n_{c,o}` the count of symbol `o` for class `c` under `(Z, A)`, `n_c` their sum and
/// `M` the alphabet size of that pair. Every entry is positive, so no class is ever ruled out
/// by one unseen symbol. Work is in log space.
///
/// Deserialisation checks what [`NaiveBayes::fit`] guarantees: at least two classes, a finite
/// `alpha > 0`, at least one table, no pair twice, and every table with one row per class
/// (each table also checks itself, see [`NbTable`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawNaiveBayes")]
pub struct NaiveBayes {
    n_classes: usize,
    alpha: f64,
    /// Sorted by pair.
    tables: Vec<(ViewSensor, NbTable)>,
}

/// The serialised fields of a [`NaiveBayes`], before validation.
#[derive(Deserialize)]
struct RawNaiveBayes {
    n_classes: usize,
    alpha: f64,
    tables: Vec<(ViewSensor, NbTable)>,
}

impl TryFrom<RawNaiveBayes> for NaiveBayes {
    type Error = Error;
    fn try_from(r: RawNaiveBayes) -> Result<Self> {
        check_classes_and_alpha(r.n_classes, r.alpha)?;
        if r.tables.is_empty() {
            return Err(Error::Empty { what: "list of naive Bayes tables" });
        }
        let mut tables = r.tables;
        tables.sort_by_key(|(p, _)| *p);
        if let Some(w) = tables.windows(2).find(|w| w[0].0 == w[1].0) {
            return Err(Error::DuplicateKey { key: w[0].0.to_string() });
        }
        for (pair, t) in &tables {
            if t.log_lik.len() / t.n_symbols != r.n_classes {
                return Err(Error::Invalid {
                    what: "naive Bayes table",
                    reason: format!(
                        "the table of {pair} has {} class rows, the model has {} classes",
                        t.log_lik.len() / t.n_symbols,
                        r.n_classes
                    ),
                });
            }
        }
        Ok(NaiveBayes { n_classes: r.n_classes, alpha: r.alpha, tables })
    }
}

fn check_classes_and_alpha(n_classes: usize, alpha: f64) -> Result<()> {
    if n_classes < 2 {
        return Err(Error::SingleClass { n_classes });
    }
    if !(alpha.is_finite() && alpha > 0.0) {
        return Err(Error::InvalidParameter {
            name: "alpha",
            value: alpha,
            reason: "the additive smoothing constant must be finite and > 0",
        });
    }
    Ok(())
}

impl NaiveBayes {
    /// Fit from counts. `alphabets` lists every (view, sensor) pair with its number of
    /// quantized values; `samples` are the training observations.
    ///
    /// # Errors
    /// [`Error::SingleClass`] for `n_classes < 2`; [`Error::InvalidParameter`] unless
    /// `alpha > 0`; [`Error::Empty`] for no alphabet or an alphabet of size 0;
    /// [`Error::DuplicateKey`] for a pair listed twice; [`Error::UnknownKey`],
    /// [`Error::ClassOutOfRange`], [`Error::SymbolOutOfRange`] for a bad sample;
    /// [`Error::Invalid`] if `n_classes * size` of an alphabet overflows;
    /// [`Error::Empty`] for no sample and [`Error::OneClass`] if all samples have one class
    /// (a model trained so would only ever reproduce the prior).
    ///
    /// ```
    /// use discriminative::{NaiveBayes, NbSample, ViewSensor};
    /// let p = ViewSensor::new(0, 0);
    /// let s = |class, symbol| NbSample { pair: p, class, symbol };
    /// let nb = NaiveBayes::fit(2, &[(p, 2)], &[s(0, 0), s(0, 0), s(1, 1)], 1.0)?;
    /// // class 0: (2+1)/(2+2) for symbol 0
    /// assert!((nb.likelihood(p, 0, 0)? - 0.75).abs() < 1e-12);
    /// # Ok::<(), discriminative::Error>(())
    /// ```
    pub fn fit(n_classes: usize, alphabets: &[(ViewSensor, usize)], samples: &[NbSample], alpha: f64) -> Result<Self> {
        check_classes_and_alpha(n_classes, alpha)?;
        if alphabets.is_empty() {
            return Err(Error::Empty { what: "list of (view, sensor) alphabets" });
        }
        let mut pairs: Vec<(ViewSensor, usize)> = alphabets.to_vec();
        pairs.sort_unstable();
        for w in pairs.windows(2) {
            if w[0].0 == w[1].0 {
                return Err(Error::DuplicateKey { key: w[0].0.to_string() });
            }
        }
        if pairs.iter().any(|&(_, m)| m == 0) {
            return Err(Error::Empty { what: "observation alphabet (size 0)" });
        }
        if let Some(&(pair, m)) = pairs.iter().find(|&&(_, m)| n_classes.checked_mul(m).is_none()) {
            return Err(Error::Invalid {
                what: "naive Bayes alphabet",
                reason: format!("{pair}: {n_classes} classes x {m} symbols overflows usize"),
            });
        }
        let mut counts: Vec<Vec<f64>> = pairs.iter().map(|&(_, m)| vec![0.0; n_classes * m]).collect();
        for s in samples {
            let t = pairs
                .binary_search_by(|(p, _)| p.cmp(&s.pair))
                .map_err(|_| Error::UnknownKey { key: s.pair.to_string() })?;
            let m = pairs[t].1;
            if s.class >= n_classes {
                return Err(Error::ClassOutOfRange { class: s.class, n_classes });
            }
            if s.symbol >= m {
                return Err(Error::SymbolOutOfRange { symbol: s.symbol, n_symbols: m });
            }
            counts[t][s.class * m + s.symbol] += 1.0;
        }
        match samples.first() {
            None => return Err(Error::Empty { what: "list of naive Bayes training samples" }),
            Some(first) if samples.iter().all(|s| s.class == first.class) => {
                return Err(Error::OneClass { class: first.class, n_rows: samples.len() });
            }
            Some(_) => {}
        }
        let tables = pairs
            .iter()
            .zip(counts)
            .map(|(&(pair, m), mut c)| {
                for row in c.chunks_exact_mut(m) {
                    let n: f64 = row.iter().sum();
                    let log_den = (n + alpha * m as f64).ln();
                    for v in row.iter_mut() {
                        *v = (*v + alpha).ln() - log_den;
                    }
                }
                (pair, NbTable { n_symbols: m, log_lik: c })
            })
            .collect();
        Ok(Self { n_classes, alpha, tables })
    }

    /// Number of classes.
    pub fn n_classes(&self) -> usize {
        self.n_classes
    }

    /// The smoothing constant.
    pub fn alpha(&self) -> f64 {
        self.alpha
    }

    /// The table of `pair`.
    ///
    /// # Errors
    /// [`Error::UnknownKey`].
    pub fn table(&self, pair: ViewSensor) -> Result<&NbTable> {
        self.tables
            .binary_search_by(|(p, _)| p.cmp(&pair))
            .map(|i| &self.tables[i].1)
            .map_err(|_| Error::UnknownKey { key: pair.to_string() })
    }

    /// `log p(symbol | class, pair)`.
    ///
    /// # Errors
    /// [`Error::UnknownKey`], [`Error::ClassOutOfRange`], [`Error::SymbolOutOfRange`].
    pub fn log_likelihood(&self, pair: ViewSensor, class: usize, symbol: usize) -> Result<f64> {
        let t = self.table(pair)?;
        if class >= self.n_classes {
            return Err(Error::ClassOutOfRange { class, n_classes: self.n_classes });
        }
        if symbol >= t.n_symbols {
            return Err(Error::SymbolOutOfRange { symbol, n_symbols: t.n_symbols });
        }
        Ok(t.log_lik[class * t.n_symbols + symbol])
    }

    /// `p(symbol | class, pair)`.
    ///
    /// # Errors
    /// As [`NaiveBayes::log_likelihood`].
    pub fn likelihood(&self, pair: ViewSensor, class: usize, symbol: usize) -> Result<f64> {
        self.log_likelihood(pair, class, symbol).map(f64::exp)
    }

    /// Posterior over classes after a sequence of observations, eq. (7) normalised:
    /// `p(c | o_1..o_T) ∝ prior_c prod_t p(o_t | c, Z_t, A_t)`, computed in log space with the
    /// maximum subtracted before exponentiating. An empty sequence returns the normalised
    /// prior.
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] if `prior` is not `n_classes` long;
    /// [`Error::InvalidParameter`] if a prior entry is negative or non-finite or they sum to 0;
    /// the errors of [`NaiveBayes::log_likelihood`] for a bad observation.
    ///
    /// ```
    /// use discriminative::{NaiveBayes, NbSample, ViewSensor};
    /// let p = ViewSensor::new(0, 0);
    /// let s = |class, symbol| NbSample { pair: p, class, symbol };
    /// let nb = NaiveBayes::fit(2, &[(p, 2)], &[s(0, 0), s(1, 1)], 1.0)?;
    /// let post = nb.posterior(&[0.5, 0.5], &[(p, 1), (p, 1)])?;
    /// assert!((post.iter().sum::<f64>() - 1.0).abs() < 1e-12 && post[1] > 0.7);
    /// # Ok::<(), discriminative::Error>(())
    /// ```
    pub fn posterior(&self, prior: &[f64], observations: &[(ViewSensor, usize)]) -> Result<Vec<f64>> {
        if prior.len() != self.n_classes {
            return Err(Error::DimensionMismatch { what: "prior", expected: self.n_classes, got: prior.len() });
        }
        if let Some(&bad) = prior.iter().find(|p| !(p.is_finite() && **p >= 0.0)) {
            return Err(Error::InvalidParameter {
                name: "prior",
                value: bad,
                reason: "prior probabilities must be finite and >= 0",
            });
        }
        let total: f64 = prior.iter().sum();
        if total <= 0.0 {
            return Err(Error::InvalidParameter {
                name: "prior sum",
                value: total,
                reason: "the prior must have positive mass",
            });
        }
        let mut logp: Vec<f64> = prior.iter().map(|p| p.ln()).collect();
        for &(pair, symbol) in observations {
            for (c, lp) in logp.iter_mut().enumerate() {
                *lp += self.log_likelihood(pair, c, symbol)?;
            }
        }
        let m = logp.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let mut z = 0.0;
        for v in logp.iter_mut() {
            *v = (*v - m).exp();
            z += *v;
        }
        for v in logp.iter_mut() {
            *v /= z;
        }
        Ok(logp)
    }

    /// The MAP class of eq. (7) (lowest index among ties).
    ///
    /// # Errors
    /// As [`NaiveBayes::posterior`].
    pub fn classify(&self, prior: &[f64], observations: &[(ViewSensor, usize)]) -> Result<usize> {
        Ok(argmax(&self.posterior(prior, observations)?))
    }
}
