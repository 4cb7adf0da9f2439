//! [`Amounts`]: one number per resource, stored inline so that a budgeted step does not allocate.

use std::cell::RefCell;
use std::fmt;
use std::ops::Deref;

use crate::{Error, Result};

/// The most resources a budgeted model may have. The paper uses two or three (distance, number of
/// observations, memory or bits); a fixed bound keeps budgets inline in the state, which makes a
/// budgeted step cost little more than the inner one.
pub const MAX_RESOURCES: usize = 8;

/// One amount per resource (remaining budgets, consumption), at most [`MAX_RESOURCES`], used as a
/// slice (`Deref<Target = [f64]>`).
///
/// ```
/// use resource_constraints::Amounts;
/// let a = Amounts::new(&[3.0, 12.5]).unwrap();
/// assert_eq!(&a[..], &[3.0, 12.5]);
/// assert_eq!(a.len(), 2);
/// assert!(Amounts::new(&[0.0; 9]).is_err());
/// ```
#[derive(Clone, Copy)]
pub struct Amounts {
    len: u8,
    values: [f64; MAX_RESOURCES],
}

impl Amounts {
    /// The amounts in `values`.
    ///
    /// # Errors
    /// [`Error::TooManyResources`] for more than [`MAX_RESOURCES`] values.
    pub fn new(values: &[f64]) -> Result<Self> {
        if values.len() > MAX_RESOURCES {
            return Err(Error::TooManyResources { count: values.len(), max: MAX_RESOURCES });
        }
        Ok(Amounts::from_slice(values))
    }

    /// `values`, whose length the caller has checked.
    pub(crate) fn from_slice(values: &[f64]) -> Self {
        debug_assert!(values.len() <= MAX_RESOURCES);
        let mut a = Amounts { len: values.len() as u8, values: [0.0; MAX_RESOURCES] };
        a.values[..values.len()].copy_from_slice(values);
        a
    }

    /// `len` zeros.
    pub(crate) fn zeros(len: usize) -> Self {
        debug_assert!(len <= MAX_RESOURCES);
        Amounts { len: len as u8, values: [0.0; MAX_RESOURCES] }
    }

    /// The amounts as a slice.
    pub fn as_slice(&self) -> &[f64] {
        &self.values[..usize::from(self.len)]
    }

    pub(crate) fn as_mut_slice(&mut self) -> &mut [f64] {
        &mut self.values[..usize::from(self.len)]
    }
}

impl Deref for Amounts {
    type Target = [f64];
    fn deref(&self) -> &[f64] {
        self.as_slice()
    }
}

impl PartialEq for Amounts {
    fn eq(&self, other: &Self) -> bool {
        self.as_slice() == other.as_slice()
    }
}

impl fmt::Debug for Amounts {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.as_slice().fmt(f)
    }
}

impl TryFrom<&[f64]> for Amounts {
    type Error = Error;
    fn try_from(values: &[f64]) -> Result<Self> {
        Amounts::new(values)
    }
}

/// Written as a sequence of numbers (the used part only); reading more than [`MAX_RESOURCES`] numbers
/// is an error, as in [`Amounts::new`].
///
/// ```
/// # #[cfg(feature = "serde")] {
/// use resource_constraints::Amounts;
/// let a = Amounts::new(&[3.0, 12.5]).unwrap();
/// let json = serde_json::to_string(&a).unwrap();
/// assert_eq!(json, "[3.0,12.5]");
/// assert_eq!(serde_json::from_str::<Amounts>(&json).unwrap(), a);
/// assert!(serde_json::from_str::<Amounts>("[0,0,0,0,0,0,0,0,0]").is_err());
/// # }
/// ```
#[cfg(feature = "serde")]
impl serde::Serialize for Amounts {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> std::result::Result<S::Ok, S::Error> {
        serializer.collect_seq(self.as_slice())
    }
}

#[cfg(feature = "serde")]
impl<'de> serde::Deserialize<'de> for Amounts {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> std::result::Result<Self, D::Error> {
        let values = <Vec<f64> as serde::Deserialize>::deserialize(deserializer)?;
        Amounts::new(&values).map_err(serde::de::Error::custom)
    }
}

thread_local! {
    static SCRATCH: RefCell<Vec<f64>> = const { RefCell::new(Vec::new()) };
}

/// Run `f` with an empty vector to push costs into: a per-thread buffer reused across calls (a fresh
/// one if a cost function re-enters while the buffer is in use).
pub(crate) fn with_scratch<T>(f: impl FnOnce(&mut Vec<f64>) -> T) -> T {
    let mut f = Some(f);
    let reused = SCRATCH.with(|cell| {
        cell.try_borrow_mut().ok().map(|mut buf| {
            buf.clear();
            (f.take().expect("called once"))(&mut buf)
        })
    });
    match reused {
        Some(t) => t,
        None => (f.take().expect("not called yet"))(&mut Vec::new()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equality_and_debug_see_only_the_used_part() {
        let mut a = Amounts::zeros(2);
        a.as_mut_slice()[1] = 4.0;
        assert_eq!(a, Amounts::new(&[0.0, 4.0]).unwrap());
        assert_ne!(a, Amounts::new(&[0.0, 4.0, 0.0]).unwrap());
        assert_eq!(format!("{a:?}"), "[0.0, 4.0]");
    }

    #[test]
    fn try_from_checks_the_length() {
        assert_eq!(Amounts::try_from(&[1.0, 2.0][..]).unwrap().as_slice(), &[1.0, 2.0]);
        assert!(matches!(Amounts::try_from(&[0.0; 9][..]), Err(Error::TooManyResources { count: 9, max: 8 })));
    }

    #[cfg(feature = "serde")]
    #[test]
    fn serde_round_trip_keeps_only_the_used_part() {
        for values in [&[][..], &[0.0][..], &[1.5, -0.0, f64::MAX, 4.0, 5.0, 6.0, 7.0, 8.0][..]] {
            let a = Amounts::new(values).unwrap();
            let json = serde_json::to_string(&a).unwrap();
            let back: Amounts = serde_json::from_str(&json).unwrap();
            assert_eq!(back, a, "{json}");
            assert_eq!(back.len(), values.len());
        }
        let e = serde_json::from_str::<Amounts>("[1,2,3,4,5,6,7,8,9]").unwrap_err();
        assert!(e.to_string().contains("at most 8"), "{e}");
    }

    #[test]
    fn scratch_survives_reentry() {
        let n = with_scratch(|outer| {
            outer.push(1.0);
            let inner = with_scratch(|v| {
                v.push(2.0);
                v.len()
            });
            outer.len() + inner
        });
        assert_eq!(n, 2);
        assert_eq!(with_scratch(|v| v.len()), 0);
    }
}
