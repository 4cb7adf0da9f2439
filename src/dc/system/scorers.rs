//! The channels' and joint groups' classifiers, and the symbol a classifier gives a vector.

use super::*;
use crate::{Error, Result};
use datasets::quantize::Quantizer;
use discriminative::{LinearModel, Scorer, argmax};
use rand::Rng;
use std::sync::Arc;

/// Naive Bayes over uniformly quantized features, as a [`Scorer`] (log-likelihood per class): the
/// likelihood tables are [`discriminative::NaiveBayes`]'s (eq. (7), additive smoothing), one per
/// feature (feature `f` is the table of the pair `(f, 0)`), over the symbols of a uniform quantizer
/// fitted to that feature.
#[derive(Debug, Clone, PartialEq)]
pub struct NbScorer {
    pub(crate) quantizers: Vec<Quantizer>,
    pub(crate) nb: discriminative::NaiveBayes,
}

impl NbScorer {
    /// Fit on row-major `rows` of dimension `dim` with labels.
    ///
    /// # Errors
    /// [`Error::InvalidInput`] for no rows; [`Error::Classifier`] for a bad smoothing or label, or
    /// labels of one class; quantizer errors.
    pub fn fit(rows: &[Vec<f64>], labels: &[usize], n_classes: usize, bits: u32, smoothing: f64) -> Result<Self> {
        let dim = rows.first().map(Vec::len).ok_or_else(|| Error::input("rows", "no training rows"))?;
        let mut quantizers = Vec::with_capacity(dim);
        let mut alphabets = Vec::with_capacity(dim);
        let mut samples = Vec::with_capacity(dim * rows.len());
        for f in 0..dim {
            let col: Vec<f64> = rows.iter().map(|r| r[f]).collect();
            let q = Quantizer::fit_uniform(&col, bits)?;
            let pair = discriminative::ViewSensor::new(f, 0);
            alphabets.push((pair, q.levels()));
            for (x, &class) in col.iter().zip(labels) {
                samples.push(discriminative::NbSample { pair, class, symbol: q.quantize(*x)? });
            }
            quantizers.push(q);
        }
        let nb = discriminative::NaiveBayes::fit(n_classes, &alphabets, &samples, smoothing)?;
        Ok(NbScorer { quantizers, nb })
    }
}

impl Scorer for NbScorer {
    fn n_classes(&self) -> usize {
        self.nb.n_classes()
    }
    fn dim(&self) -> usize {
        self.quantizers.len()
    }
    fn scores(&self, x: &[f64], out: &mut [f64]) -> discriminative::Result<()> {
        discriminative::check_score_args(self.quantizers.len(), self.nb.n_classes(), x, out)?;
        out.iter_mut().for_each(|v| *v = 0.0);
        for (f, (q, &v)) in self.quantizers.iter().zip(x).enumerate() {
            // Finite input was checked above, so quantizing cannot fail; the table exists by fit.
            let o = q.quantize(v).unwrap_or(0);
            let table = self.nb.table(discriminative::ViewSensor::new(f, 0))?;
            let l = table.n_symbols();
            let rows = table.log_likelihoods();
            for (c, s) in out.iter_mut().enumerate() {
                *s += rows[c * l + o];
            }
        }
        Ok(())
    }
}

pub(crate) fn fit_scorer<R: Rng + ?Sized>(
    kind: &ScorerKind,
    rows: &[Vec<f64>],
    labels: &[usize],
    n_classes: usize,
    rng: &mut R,
) -> Result<SharedScorer> {
    match kind {
        ScorerKind::Linear(params) => {
            let dim = rows.first().map(Vec::len).ok_or_else(|| Error::input("rows", "no training rows"))?;
            let flat: Vec<f64> = rows.iter().flatten().copied().collect();
            let data = discriminative::Dataset::new(flat, dim, labels.to_vec(), n_classes)?;
            Ok(Arc::new(LinearModel::fit(&data, params, rng)?))
        }
        ScorerKind::NaiveBayes { bits, smoothing } => {
            Ok(Arc::new(NbScorer::fit(rows, labels, n_classes, *bits, *smoothing)?))
        }
    }
}

pub(crate) fn symbol_of(symbolizer: &Symbolizer, scorer: &(dyn Scorer + Send + Sync), x: &[f64]) -> Result<u16> {
    match symbolizer {
        Symbolizer::Scalar(q) => {
            if x.len() != 1 {
                return Err(Error::input("vector", format!("a scalar channel read {} values", x.len())));
            }
            Ok(q.quantize(x[0])? as u16)
        }
        Symbolizer::Decision { margin_edges, .. } => {
            let s = scorer.score_vec(x)?;
            let m = top_margin(&s);
            let bin = margin_edges.iter().filter(|&&e| e <= m).count();
            Ok((argmax(&s) * (margin_edges.len() + 1) + bin) as u16)
        }
    }
}
