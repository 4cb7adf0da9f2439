//! The classification margin reward of eq. (10).

use crate::error::{Error, Result};

/// The reward of POMDP-DC's classify action, eq. (10):
///
/// ```text
/// R = min_{c != x} min(delta, s_x - s_c)
/// ```
///
/// where `s` are the total (fused, eq. 8, or joint, eq. 9) scores and `x` the true class. It
/// is at most `delta`; it is positive iff `x` wins by a strict margin, and saturates once the
/// margin reaches `delta`, so the planner is not rewarded for over-confident scores.
///
/// # Errors
/// [`Error::SingleClass`] for fewer than two scores; [`Error::ClassOutOfRange`] if
/// `true_class >= scores.len()`; [`Error::InvalidParameter`] unless `delta > 0` and finite;
/// [`Error::NonFinite`] for a NaN or infinite score.
///
/// ```
/// use discriminative::margin_reward;
/// assert_eq!(margin_reward(&[2.0, 0.5, 1.5], 0, 0.8)?, 0.5);
/// assert_eq!(margin_reward(&[5.0, 0.5, 1.5], 0, 0.8)?, 0.8);
/// assert_eq!(margin_reward(&[0.0, 0.5, 1.5], 0, 0.8)?, -1.5);
/// # Ok::<(), discriminative::Error>(())
/// ```
pub fn margin_reward(scores: &[f64], true_class: usize, delta: f64) -> Result<f64> {
    if scores.len() < 2 {
        return Err(Error::SingleClass { n_classes: scores.len() });
    }
    if true_class >= scores.len() {
        return Err(Error::ClassOutOfRange { class: true_class, n_classes: scores.len() });
    }
    if !(delta.is_finite() && delta > 0.0) {
        return Err(Error::InvalidParameter {
            name: "delta",
            value: delta,
            reason: "the minimum required margin must be finite and > 0",
        });
    }
    // One pass: the planners call this at every simulated classify action.
    let sx = scores[true_class];
    let mut r = delta;
    let mut finite = true;
    for (c, &sc) in scores.iter().enumerate() {
        finite &= sc.is_finite();
        if c != true_class {
            r = r.min(sx - sc);
        }
    }
    if !finite {
        crate::data::check_finite_row(scores, 0)?;
    }
    Ok(r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn errors() {
        assert!(margin_reward(&[1.0], 0, 1.0).is_err());
        assert!(margin_reward(&[1.0, 2.0], 2, 1.0).is_err());
        assert!(margin_reward(&[1.0, 2.0], 0, 0.0).is_err());
        assert!(margin_reward(&[1.0, f64::NAN], 0, 1.0).is_err());
    }

    proptest! {
        #[test]
        fn bounded_by_delta_and_sign_matches_win(
            s in proptest::collection::vec(-10.0f64..10.0, 2..8),
            x in 0usize..8,
            delta in 0.01f64..5.0,
        ) {
            let x = x % s.len();
            let r = margin_reward(&s, x, delta).unwrap();
            prop_assert!(r <= delta);
            let wins = s.iter().enumerate().all(|(c, &v)| c == x || s[x] > v);
            prop_assert_eq!(r > 0.0, wins);
            // shifting all scores by a constant leaves the margin unchanged
            let shifted: Vec<f64> = s.iter().map(|v| v + 3.0).collect();
            prop_assert!((margin_reward(&shifted, x, delta).unwrap() - r).abs() < 1e-9);
        }
    }
}
