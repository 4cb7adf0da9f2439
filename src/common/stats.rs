//! The statistics and information formulas of the experiments, each written once.

/// The Shannon entropy `H(p) = -Σ p_i ln p_i` (nats) of a distribution; zero entries contribute
/// nothing.
///
/// ```
/// let h = activerec::common::entropy(&[0.5, 0.5]);
/// assert!((h - 2f64.ln()).abs() < 1e-12);
/// ```
pub fn entropy(p: &[f64]) -> f64 {
    -p.iter().filter(|&&x| x > 0.0).map(|&x| x * x.ln()).sum::<f64>()
}

/// The normalised exponentials of the log-weights `log`, written into `out` (the same length),
/// shifted by the largest log-weight first so that no term overflows.
pub fn softmax_into(log: &[f64], out: &mut [f64]) {
    let m = log.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mut z = 0.0;
    for (o, &l) in out.iter_mut().zip(log) {
        *o = (l - m).exp();
        z += *o;
    }
    out.iter_mut().for_each(|o| *o /= z);
}

/// The fraction of `true` entries (0 for none).
pub fn accuracy(c: &[bool]) -> f64 {
    c.iter().filter(|&&x| x).count() as f64 / c.len().max(1) as f64
}

/// The paired difference of two methods' per-instance outcomes on the same instances: its mean, the
/// half-width of its 95% normal interval, and the counts of instances only `a` and only `b`
/// recognise (instance `i` scores +1 if only `a` is right, -1 if only `b` is).
///
/// ```
/// let (d, _ci, wins, losses) = activerec::common::paired_difference(&[true, true, false], &[true, false, true]);
/// assert_eq!((wins, losses), (1, 1));
/// assert_eq!(d, 0.0);
/// ```
pub fn paired_difference(a: &[bool], b: &[bool]) -> (f64, f64, usize, usize) {
    let n = a.len().max(1) as f64;
    let wins = a.iter().zip(b).filter(|(x, y)| **x && !**y).count();
    let losses = a.iter().zip(b).filter(|(x, y)| !**x && **y).count();
    let mean = (wins as f64 - losses as f64) / n;
    let var = ((wins + losses) as f64 / n - mean * mean).max(0.0);
    (mean, 1.96 * (var / n).sqrt(), wins, losses)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn entropy_and_softmax() {
        let mut p = [0.0; 2];
        softmax_into(&[0.0, 0.0], &mut p);
        assert_eq!(p, [0.5, 0.5]);
        assert!((entropy(&p) - 2f64.ln()).abs() < 1e-12);
        softmax_into(&[1000.0, 0.0], &mut p);
        assert!(p[0] > 0.999 && p[1] >= 0.0);
    }

    #[test]
    fn paired_differences_count_the_discordant_instances() {
        let a = [true, true, false, true, false];
        let b = [true, false, false, false, true];
        let (d, ci, wins, losses) = paired_difference(&a, &b);
        assert_eq!((wins, losses), (2, 1));
        assert!((d - 0.2).abs() < 1e-12);
        // Var of {0, +1, 0, +1, -1} about 0.2 is 3/5 - 0.04 = 0.56.
        assert!((ci - 1.96 * (0.56f64 / 5.0).sqrt()).abs() < 1e-12);
        let (d, ci, wins, losses) = paired_difference(&a, &a);
        assert_eq!((d, ci, wins, losses), (0.0, 0.0, 0, 0));
    }

    proptest::proptest! {
        #[test]
        fn a_paired_difference_is_the_difference_of_accuracies(v in proptest::collection::vec((proptest::bool::ANY, proptest::bool::ANY), 1..200)) {
            let (a, b): (Vec<bool>, Vec<bool>) = v.into_iter().unzip();
            let (d, ci, _, _) = paired_difference(&a, &b);
            proptest::prop_assert!((d - (accuracy(&a) - accuracy(&b))).abs() < 1e-12);
            proptest::prop_assert!((0.0..=1.96).contains(&ci));
        }
    }
}
