//! Admissible upper bounds for recognition models: how well any policy can still label the hidden
//! class, given the belief and the readings it may still take.
//!
//! **What it is for:** the belief-level [`HiddenBound`](crate::HiddenBound) of a model whose reward is
//! r_c for a right label (the paper's POMDP-RC, eqs. 5-6), whose hidden part is the class, and whose
//! readings are conditionally independent given the class. **What it is not for:** rewards of another
//! shape (the margin reward of POMDP-DC, eq. 10, is not a label accuracy).
//!
//! # The bound
//! Let ρ_ij(r) = Σ_o sqrt(p(o | i, r) p(o | j, r)) be the Bhattacharyya coefficient of reading r
//! between classes i and j. Whatever a policy reads, adaptively and in any order, with at most n more
//! readings, the sequences it sees under classes i and j have a coefficient of at least
//!
//! - ρ_ij^min ^ n, with ρ_ij^min the smallest coefficient of any reading, when readings can be taken
//!   again and draw afresh;
//! - the product of the n smallest ρ_ij(r), when each reading informs at most once (reading the same
//!   feature at the same view twice returns the same value, which the paper's real instances do);
//!
//! because each reading multiplies the coefficient by its own ρ (moves, labels and repeated readings
//! multiply it by 1). With a_c = b(c) p(sequence | c), S = b_i + b_j and that coefficient ρ,
//! Cauchy-Schwarz gives Σ min(a_i, a_j) ≥ m_ij = (S - sqrt(S² - 4 b_i b_j ρ²)) / 2; the Bayes error of
//! M classes is at least max_ij m_ij and at least Σ_{i<j} m_ij / (M - 1) (every error term of the
//! pairwise sums is counted at most M - 1 times). No policy labels right with probability above one
//! minus that error, so
//!
//! ```text
//! U(b, n) = r_c · (1 - max(max_ij m_ij, Σ_{i<j} m_ij / (M - 1)))      (n > 0)
//! U(b, 0) = r_c · max_c b(c)                                          (nothing more to learn)
//! ```
//!
//! bounds the value of every policy (penalties and discounting only lower it). It relaxes the travel
//! budget (every reading is assumed reachable), so it is loose where travel is what binds; the
//! solver's tree backups and sawtooth points tighten it where the search goes.
//!
//! Bhattacharyya bounds treat the classes two at a time, as if each pair had the n readings to
//! itself; with many classes and few readings they stay near r_c (ten classes, one reading of an
//! eight-level feature: the bound says 85.7% where no policy reaches 25%). [`GridBound`] solves the
//! same relaxation (every reading within reach) for all classes at once by value iteration on a grid
//! of the class simplex; it is the tighter of the two at broad beliefs, the readings bound at
//! concentrated ones, and the smaller of the two is admissible.
//!
//! ```
//! use mcvi_solver::bounds::ReadingsBound;
//! // Two classes, one reading that tells them apart 80% of the time.
//! let reading = vec![vec![0.8, 0.2], vec![0.2, 0.8]];
//! let bound = ReadingsBound::new(10.0, 2, &[reading], true).unwrap();
//! assert!((bound.value(0, &[0.5, 0.5]) - 5.0).abs() < 1e-12);
//! // One reading: the best possible is 8.0, and for two classes and a symmetric reading the bound is
//! // tight.
//! let u = bound.value(1, &[0.5, 0.5]);
//! assert!((u - 8.0).abs() < 1e-9, "{u}");
//! // Two readings left, but the reading informs only once: still 8.0 at best.
//! assert!((bound.value(2, &[0.5, 0.5]) - 8.0).abs() < 1e-9);
//! ```

mod grid;
mod group;

pub use grid::GridBound;
pub use group::GroupBound;

use crate::{Error, Result};

/// The readings bound (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct ReadingsBound {
    reward: f64,
    classes: usize,
    distinct: bool,
    /// Per pair i < j (row-major over the upper triangle): the coefficients of every reading, sorted
    /// increasing, as prefix products: `prefix[n]` is the product of the n smallest (`prefix[0]` = 1).
    prefix: Vec<Vec<f64>>,
}

impl ReadingsBound {
    /// The bound for a label reward `reward`, `classes` classes and the readings `readings`, each a
    /// table `reading[class][symbol]` of p(symbol | class). `distinct`: whether each reading informs
    /// at most once (a repeat returns the same value).
    ///
    /// # Errors
    /// [`Error::InvalidModel`] for fewer than one class, a reading without a row per class, rows of
    /// unequal length, or a reward that is not finite and non-negative.
    pub fn new(reward: f64, classes: usize, readings: &[Vec<Vec<f64>>], distinct: bool) -> Result<Self> {
        if classes == 0 || !(reward.is_finite() && reward >= 0.0) {
            return Err(Error::InvalidModel {
                reason: format!("a readings bound for {classes} classes and reward {reward}"),
            });
        }
        for (r, table) in readings.iter().enumerate() {
            if table.len() != classes || table.iter().any(|row| row.len() != table[0].len()) {
                return Err(Error::InvalidModel {
                    reason: format!("reading {r} needs one row per class ({classes}) of equal length"),
                });
            }
        }
        let mut prefix = Vec::with_capacity(classes * classes.saturating_sub(1) / 2);
        for i in 0..classes {
            for j in i + 1..classes {
                let mut rho: Vec<f64> = readings
                    .iter()
                    .map(|t| {
                        t[i].iter().zip(&t[j]).map(|(p, q)| (p.max(0.0) * q.max(0.0)).sqrt()).sum::<f64>().min(1.0)
                    })
                    .collect();
                rho.sort_by(f64::total_cmp);
                let mut products = Vec::with_capacity(rho.len() + 1);
                products.push(1.0);
                for r in rho {
                    let last = *products.last().expect("starts with 1");
                    products.push(last * r);
                }
                prefix.push(products);
            }
        }
        Ok(ReadingsBound { reward, classes, distinct, prefix })
    }

    /// The number of classes.
    pub fn classes(&self) -> usize {
        self.classes
    }

    /// The smallest coefficient the sequence of `n` more readings can have between pair `pair`.
    fn coefficient(&self, pair: usize, n: usize) -> f64 {
        let p = &self.prefix[pair];
        if self.distinct {
            p[n.min(p.len() - 1)]
        } else if p.len() > 1 {
            p[1].powi(n.min(i32::MAX as usize) as i32)
        } else {
            1.0
        }
    }

    /// U(b, n): the bound at hidden belief `b` (length [`ReadingsBound::classes`]) with at most `n`
    /// readings left.
    pub fn value(&self, n: usize, b: &[f64]) -> f64 {
        self.value_unnormalised(n, b, 1.0)
    }

    /// z · U(a / z, n) for an unnormalised belief `a` of total `z` (the bound is homogeneous).
    pub(crate) fn value_unnormalised(&self, n: usize, b: &[f64], z: f64) -> f64 {
        if n == 0 {
            return self.reward * b.iter().copied().fold(0.0, f64::max);
        }
        let nc = self.classes;
        let (mut largest, mut sum) = (0.0f64, 0.0);
        let mut pair = 0;
        for i in 0..nc {
            for j in i + 1..nc {
                let (bi, bj) = (b.get(i).copied().unwrap_or(0.0), b.get(j).copied().unwrap_or(0.0));
                let s = bi + bj;
                if s > 0.0 {
                    let r = self.coefficient(pair, n);
                    let disc = (s * s - 4.0 * bi * bj * r * r).max(0.0);
                    let m = (s - disc.sqrt()) / 2.0;
                    largest = largest.max(m);
                    sum += m;
                }
                pair += 1;
            }
        }
        let error = if nc > 1 { largest.max(sum / (nc - 1) as f64) } else { 0.0 };
        self.reward * (z - error)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The exact best accuracy of reading every item once, by enumerating the symbol sequences.
    fn full_information(b: &[f64], readings: &[Vec<Vec<f64>>]) -> f64 {
        let nc = b.len();
        let mut joint: Vec<Vec<f64>> = vec![b.to_vec()];
        for t in readings {
            let mut next = Vec::new();
            for a in &joint {
                for o in 0..t[0].len() {
                    next.push(a.iter().zip(t).take(nc).map(|(p, row)| p * row[o]).collect());
                }
            }
            joint = next;
        }
        joint.iter().map(|a| a.iter().copied().fold(0.0, f64::max)).sum()
    }

    proptest! {
        #[test]
        fn the_bound_is_above_the_full_information_accuracy(
            raw in proptest::collection::vec(0.01f64..1.0, 3 * 3 * 3),
            prior in proptest::collection::vec(0.01f64..1.0, 3),
            n in 0usize..4,
        ) {
            // Three readings of three symbols for three classes.
            let readings: Vec<Vec<Vec<f64>>> = (0..3).map(|r| (0..3).map(|c| {
                let row = &raw[(r * 3 + c) * 3..(r * 3 + c) * 3 + 3];
                let total: f64 = row.iter().sum();
                row.iter().map(|x| x / total).collect()
            }).collect()).collect();
            let total: f64 = prior.iter().sum();
            let b: Vec<f64> = prior.iter().map(|x| x / total).collect();
            let bound = ReadingsBound::new(1.0, 3, &readings, true).unwrap();
            // With n distinct readings left, the best any policy can do is read the n best; reading
            // all of them is more information still, and the bound must stay above that too when
            // n covers them all.
            let u = bound.value(n, &b);
            prop_assert!(u <= 1.0 + 1e-12);
            if n >= 3 {
                prop_assert!(u >= full_information(&b, &readings) - 1e-9, "{} < {}", u, full_information(&b, &readings));
            }
            for subset in 0..(1usize << 3) {
                if subset.count_ones() as usize <= n {
                    let chosen: Vec<Vec<Vec<f64>>> = (0..3).filter(|r| subset >> r & 1 == 1).map(|r| readings[r].clone()).collect();
                    prop_assert!(u >= full_information(&b, &chosen) - 1e-9);
                }
            }
        }
    }

    #[test]
    fn bad_tables_are_refused() {
        assert!(ReadingsBound::new(10.0, 2, &[vec![vec![1.0]]], true).is_err());
        assert!(ReadingsBound::new(f64::NAN, 2, &[], true).is_err());
    }
}
