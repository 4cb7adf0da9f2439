//! Scalar quantizers: a quantizer is a sorted list of bin edges plus one representative value per bin.
//!
//! With edges `e_1 <= e_2 <= ... <= e_{L-1}`, symbol `q(x) = #{i : e_i <= x}`, so bin `0` is
//! `(-inf, e_1)`, bin `i` is `[e_i, e_{i+1})` and bin `L-1` is `[e_{L-1}, +inf)`: values outside the
//! fitted range are clamped into the outer bins. Repeated edges are allowed and leave empty bins, so that
//! the number of symbols is always exactly the number of levels asked for (a model's observation
//! alphabet does not change with the data).
//!
//! * Uniform `k`-bit (`L = 2^k`): edges `lo + (hi - lo) i / L`, `i = 1..L-1`, with `[lo, hi]` the
//!   training range; representative of bin `i`: the cell centre `lo + (hi - lo)(i + 1/2) / L`.
//! * Equal-frequency with `L` levels: edge `e_i` is the empirical `i/L` quantile of the training values
//!   (order statistic `x_(floor(i n / L))` of the sorted sample), so each bin holds about `n/L` training
//!   values; representative: the mean of the training values in the bin (the midpoint of its edges if it
//!   is empty).
//! * Any other list of edges, e.g. the non-uniform quantizers of the paper's adaptive quantization
//!   actions (Sec. 4.2, Table 5), via [`Quantizer::from_edges`].

use crate::error::{Error, Result};

/// A scalar quantizer: bin edges and a representative value per bin.
#[derive(Debug, Clone, PartialEq)]
pub struct Quantizer {
    edges: Vec<f64>,
    representatives: Vec<f64>,
}

fn check_finite(what: &str, values: &[f64]) -> Result<()> {
    match values.iter().find(|v| !v.is_finite()) {
        Some(&v) => Err(Error::NonFinite { what: what.to_string(), value: v }),
        None => Ok(()),
    }
}

impl Quantizer {
    /// A quantizer with the given non-decreasing finite edges and one representative per bin
    /// (`edges.len() + 1` of them).
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a NaN or infinite edge or representative; [`Error::InvalidParameter`]
    /// if the edges decrease somewhere; [`Error::DimensionMismatch`] for a wrong number of
    /// representatives.
    ///
    /// ```
    /// use datasets::quantize::Quantizer;
    /// let q = Quantizer::from_edges(vec![-1.0, 0.0, 0.5], vec![-2.0, -0.5, 0.25, 1.0])?;
    /// assert_eq!(q.levels(), 4);
    /// assert_eq!(q.quantize(0.1)?, 2);
    /// assert_eq!(q.representative(2)?, 0.25);
    /// # Ok::<(), datasets::Error>(())
    /// ```
    pub fn from_edges(edges: Vec<f64>, representatives: Vec<f64>) -> Result<Self> {
        check_finite("quantizer edges", &edges)?;
        check_finite("quantizer representatives", &representatives)?;
        if let Some(i) = edges.windows(2).position(|w| w[1] < w[0]) {
            return Err(Error::param(
                "edges",
                format!("edges must be non-decreasing, edge {} = {} > edge {} = {}", i, edges[i], i + 1, edges[i + 1]),
            ));
        }
        if representatives.len() != edges.len() + 1 {
            return Err(Error::dim("quantizer representatives (edges + 1)", edges.len() + 1, representatives.len()));
        }
        Ok(Quantizer { edges, representatives })
    }

    /// A quantizer from edges alone; bin representatives are the midpoints of the bins, the outer bins
    /// being closed at `lo` and `hi` (`lo <= first edge`, `last edge <= hi`).
    ///
    /// # Errors
    /// As [`Quantizer::from_edges`]; also [`Error::InvalidParameter`] if `lo` or `hi` lie inside the
    /// edges.
    ///
    /// ```
    /// let q = datasets::quantize::Quantizer::from_edges_midpoints(vec![1.0, 2.0], 0.0, 4.0)?;
    /// assert_eq!(q.representative(2)?, 3.0);
    /// # Ok::<(), datasets::Error>(())
    /// ```
    pub fn from_edges_midpoints(edges: Vec<f64>, lo: f64, hi: f64) -> Result<Self> {
        check_finite("quantizer range", &[lo, hi])?;
        if let (Some(&first), Some(&last)) = (edges.first(), edges.last())
            && (lo > first || hi < last)
        {
            return Err(Error::param("lo/hi", format!("range [{lo}, {hi}] must enclose the edges [{first}, {last}]")));
        }
        if lo > hi {
            return Err(Error::param("lo/hi", format!("lo = {lo} > hi = {hi}")));
        }
        let mut bounds = Vec::with_capacity(edges.len() + 2);
        bounds.push(lo);
        bounds.extend_from_slice(&edges);
        bounds.push(hi);
        let reps = bounds.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
        Quantizer::from_edges(edges, reps)
    }

    /// Uniform quantizer with `levels` equal cells over `[lo, hi]`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if `levels == 0` or `lo > hi`; [`Error::NonFinite`] for a
    /// non-finite bound.
    ///
    /// ```
    /// let q = datasets::quantize::Quantizer::uniform(0.0, 8.0, 8)?;
    /// assert_eq!((q.quantize(-3.0)?, q.quantize(2.5)?, q.quantize(99.0)?), (0, 2, 7));
    /// assert_eq!(q.representative(2)?, 2.5);
    /// # Ok::<(), datasets::Error>(())
    /// ```
    pub fn uniform(lo: f64, hi: f64, levels: usize) -> Result<Self> {
        check_finite("quantizer range", &[lo, hi])?;
        if levels == 0 {
            return Err(Error::param("levels", "a quantizer needs at least one level"));
        }
        if lo > hi {
            return Err(Error::param("lo/hi", format!("lo = {lo} > hi = {hi}")));
        }
        let l = levels as f64;
        let (edges, reps) = if (hi - lo).is_finite() {
            let w = (hi - lo) / l;
            ((1..levels).map(|i| lo + w * i as f64).collect(), (0..levels).map(|i| lo + w * (i as f64 + 0.5)).collect())
        } else {
            // The range overflows: the convex combination `lo (1 - t) + hi t` stays finite.
            let at = |t: f64| lo * (1.0 - t) + hi * t;
            ((1..levels).map(|i| at(i as f64 / l)).collect(), (0..levels).map(|i| at((i as f64 + 0.5) / l)).collect())
        };
        Quantizer::from_edges(edges, reps)
    }

    /// Uniform `bits`-bit quantizer (`2^bits` levels) over the range of the training `values`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if `values` is empty or `bits` is not in `1..=16`;
    /// [`Error::NonFinite`] for a non-finite value.
    ///
    /// ```
    /// let q = datasets::quantize::Quantizer::fit_uniform(&[0.0, 1.0, 4.0], 2)?;
    /// assert_eq!(q.edges(), &[1.0, 2.0, 3.0]);
    /// # Ok::<(), datasets::Error>(())
    /// ```
    pub fn fit_uniform(values: &[f64], bits: u32) -> Result<Self> {
        if !(1..=16).contains(&bits) {
            return Err(Error::param("bits", format!("must be in 1..=16, got {bits}")));
        }
        let (lo, hi) = range(values)?;
        Quantizer::uniform(lo, hi, 1 << bits)
    }

    /// Equal-frequency quantizer with `levels` levels: the edges are empirical quantiles of the
    /// training `values` (see the module docs).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if `values` is empty or `levels == 0`; [`Error::NonFinite`] for a
    /// non-finite value.
    ///
    /// ```
    /// let v: Vec<f64> = (0..100).map(|i| (i * i) as f64).collect();
    /// let q = datasets::quantize::Quantizer::fit_equal_frequency(&v, 4)?;
    /// let mut counts = [0; 4];
    /// for &x in &v { counts[q.quantize(x)?] += 1; }
    /// assert_eq!(counts, [25, 25, 25, 25]);
    /// # Ok::<(), datasets::Error>(())
    /// ```
    pub fn fit_equal_frequency(values: &[f64], levels: usize) -> Result<Self> {
        if levels == 0 {
            return Err(Error::param("levels", "a quantizer needs at least one level"));
        }
        range(values)?;
        let mut sorted = values.to_vec();
        sorted.sort_by(f64::total_cmp);
        let n = sorted.len();
        let edges: Vec<f64> = (1..levels).map(|i| sorted[(i * n / levels).min(n - 1)]).collect();
        let mut sums = vec![0.0; levels];
        let mut counts = vec![0usize; levels];
        for &x in &sorted {
            let b = edges.partition_point(|&e| e <= x);
            sums[b] += x;
            counts[b] += 1;
        }
        let reps = (0..levels)
            .map(|b| {
                if counts[b] > 0 {
                    sums[b] / counts[b] as f64
                } else {
                    let lo = if b == 0 { sorted[0] } else { edges[b - 1] };
                    let hi = if b == levels - 1 { sorted[n - 1] } else { edges[b] };
                    0.5 * (lo + hi)
                }
            })
            .collect();
        Quantizer::from_edges(edges, reps)
    }

    /// Number of levels (symbols), `edges().len() + 1`.
    pub fn levels(&self) -> usize {
        self.edges.len() + 1
    }

    /// The bin edges.
    pub fn edges(&self) -> &[f64] {
        &self.edges
    }

    /// The bin representatives, one per symbol.
    pub fn representatives(&self) -> &[f64] {
        &self.representatives
    }

    /// The symbol of `x`: the number of edges `<= x`. Infinite values go to the outer bins.
    ///
    /// # Errors
    /// [`Error::NonFinite`] if `x` is NaN.
    ///
    /// ```
    /// let q = datasets::quantize::Quantizer::uniform(0.0, 1.0, 2)?;
    /// assert_eq!(q.quantize(0.5)?, 1);
    /// assert!(q.quantize(f64::NAN).is_err());
    /// # Ok::<(), datasets::Error>(())
    /// ```
    pub fn quantize(&self, x: f64) -> Result<usize> {
        if x.is_nan() {
            return Err(Error::NonFinite { what: "value to quantize".into(), value: x });
        }
        Ok(self.edges.partition_point(|&e| e <= x))
    }

    /// The representative value of `symbol`.
    ///
    /// # Errors
    /// [`Error::OutOfRange`] if `symbol >= levels()`.
    ///
    /// ```
    /// let q = datasets::quantize::Quantizer::uniform(0.0, 1.0, 2)?;
    /// assert_eq!(q.representative(0)?, 0.25);
    /// assert!(q.representative(2).is_err());
    /// # Ok::<(), datasets::Error>(())
    /// ```
    pub fn representative(&self, symbol: usize) -> Result<f64> {
        self.representatives.get(symbol).copied().ok_or_else(|| Error::out_of_range("symbol", symbol, self.levels()))
    }
}

/// Minimum and maximum of a non-empty finite sample.
fn range(values: &[f64]) -> Result<(f64, f64)> {
    if values.is_empty() {
        return Err(Error::param("values", "cannot fit a quantizer on no values"));
    }
    check_finite("training values", values)?;
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    Ok((lo, hi))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn degenerate_range_gives_empty_inner_bins() {
        let q = Quantizer::fit_uniform(&[2.0, 2.0], 3).unwrap();
        assert_eq!(q.levels(), 8);
        assert_eq!(q.quantize(2.0).unwrap(), 7);
        assert_eq!(q.quantize(1.9).unwrap(), 0);
    }

    #[test]
    fn decreasing_edges_rejected() {
        assert!(Quantizer::from_edges(vec![1.0, 0.0], vec![0.0; 3]).is_err());
        assert!(Quantizer::from_edges(vec![0.0], vec![0.0; 3]).is_err());
        assert!(Quantizer::from_edges(vec![f64::NAN], vec![0.0; 2]).is_err());
    }

    proptest! {
        #[test]
        fn symbols_are_monotone_and_in_range(
            values in prop::collection::vec(-1e3f64..1e3, 1..60),
            levels in 1usize..40,
            probes in prop::collection::vec(-2e3f64..2e3, 2..20),
        ) {
            let qs = [Quantizer::fit_equal_frequency(&values, levels).unwrap(),
                      Quantizer::fit_uniform(&values, (levels % 10 + 1) as u32).unwrap()];
            for q in &qs {
                let mut p = probes.clone();
                p.sort_by(f64::total_cmp);
                let s: Vec<usize> = p.iter().map(|&x| q.quantize(x).unwrap()).collect();
                prop_assert!(s.windows(2).all(|w| w[0] <= w[1]));
                prop_assert!(s.iter().all(|&x| x < q.levels()));
                // Representatives of the bins that hold training values lie inside those bins' ranges.
                for &x in &values {
                    let b = q.quantize(x).unwrap();
                    let r = q.representative(b).unwrap();
                    let lo = if b == 0 { f64::NEG_INFINITY } else { q.edges()[b - 1] };
                    let hi = if b + 1 == q.levels() { f64::INFINITY } else { q.edges()[b] };
                    prop_assert!(r >= lo - 1e-9 && r <= hi + 1e-9, "rep {} outside [{}, {}]", r, lo, hi);
                }
            }
        }

        #[test]
        fn equal_frequency_balances_distinct_values(n in 10usize..200, levels in 1usize..10) {
            let v: Vec<f64> = (0..n).map(|i| (i as f64).sin() * 100.0 + i as f64 * 1e-3).collect();
            let q = Quantizer::fit_equal_frequency(&v, levels).unwrap();
            let mut counts = vec![0usize; levels];
            for &x in &v { counts[q.quantize(x).unwrap()] += 1; }
            let (mn, mx) = (counts.iter().min().unwrap(), counts.iter().max().unwrap());
            prop_assert!(mx - mn <= 1, "counts {:?}", counts);
        }
    }
}
