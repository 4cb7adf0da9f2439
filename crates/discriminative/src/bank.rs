//! Banks of classifiers keyed by (view, sensor), score fusion (eq. 8) and joint-space
//! classifiers (eq. 9).

use std::fmt;

use serde::{Deserialize, Serialize};

use rand::Rng;

use crate::data::Dataset;
use crate::error::{Error, Result};
use crate::model::LinearModel;
use crate::params::TrainParams;
use crate::scorer::Scorer;

/// One (view, sensing action) combination: the `(Z, A)` pair under which an observation is
/// taken. `view` indexes view positions, `sensor` the sensing parameter (sensor, modality,
/// feature set or quantizer).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct ViewSensor {
    /// View position index `Z`.
    pub view: usize,
    /// Sensing parameter index `A`.
    pub sensor: usize,
}

impl ViewSensor {
    /// The pair `(view, sensor)`.
    ///
    /// ```
    /// let k = discriminative::ViewSensor::new(2, 0);
    /// assert_eq!((k.view, k.sensor), (2, 0));
    /// ```
    pub fn new(view: usize, sensor: usize) -> Self {
        Self { view, sensor }
    }
}

impl fmt::Display for ViewSensor {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "(view {}, sensor {})", self.view, self.sensor)
    }
}

/// The key of a classifier: a non-empty, sorted set of distinct (view, sensor) pairs. A single
/// pair keys a per-observation classifier `s_{c,Z,A}` (eq. 8); several key a joint-space
/// classifier `s_{c,{Z_t},{A_t}}` trained on the concatenation of the observations' feature
/// vectors in the key's sorted order (eq. 9).
///
/// Deserialisation goes through [`ObsKey::joint`]: an empty list is an error, and the pairs
/// are sorted and deduplicated, so a key read from a file is always a valid set.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(try_from = "Vec<ViewSensor>")]
pub struct ObsKey(Vec<ViewSensor>);

impl TryFrom<Vec<ViewSensor>> for ObsKey {
    type Error = Error;
    fn try_from(pairs: Vec<ViewSensor>) -> Result<Self> {
        ObsKey::joint(&pairs)
    }
}

impl ObsKey {
    /// Key of a single (view, sensor) classifier.
    ///
    /// ```
    /// use discriminative::{ObsKey, ViewSensor};
    /// assert_eq!(ObsKey::single(ViewSensor::new(1, 2)).pairs().len(), 1);
    /// ```
    pub fn single(pair: ViewSensor) -> Self {
        Self(vec![pair])
    }

    /// Key of a joint-space classifier over a set of pairs (order and repetition do not
    /// matter: the pairs are sorted and deduplicated).
    ///
    /// # Errors
    /// [`Error::Empty`] for an empty set.
    ///
    /// ```
    /// use discriminative::{ObsKey, ViewSensor};
    /// let a = ObsKey::joint(&[ViewSensor::new(3, 0), ViewSensor::new(1, 0)])?;
    /// let b = ObsKey::joint(&[ViewSensor::new(1, 0), ViewSensor::new(3, 0)])?;
    /// assert_eq!(a, b);
    /// assert_eq!(a.pairs()[0], ViewSensor::new(1, 0));
    /// # Ok::<(), discriminative::Error>(())
    /// ```
    pub fn joint(pairs: &[ViewSensor]) -> Result<Self> {
        if pairs.is_empty() {
            return Err(Error::Empty { what: "set of (view, sensor) pairs" });
        }
        let mut v = pairs.to_vec();
        v.sort_unstable();
        v.dedup();
        Ok(Self(v))
    }

    /// The sorted pairs.
    pub fn pairs(&self) -> &[ViewSensor] {
        &self.0
    }
}

impl fmt::Display for ObsKey {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{{")?;
        for (i, p) in self.0.iter().enumerate() {
            if i > 0 {
                write!(f, ", ")?;
            }
            write!(f, "{p}")?;
        }
        write!(f, "}}")
    }
}

/// A bank of scorers, one per [`ObsKey`], all over the same classes. Stored as a sorted list
/// (so it serialises to any serde format, JSON included) and looked up by binary search.
///
/// Deserialisation rebuilds the bank with [`ScorerBank::new`] and [`ScorerBank::insert`], so
/// it makes the same checks: at least two classes, every scorer with the bank's class count,
/// no key twice (and the entries come back sorted whatever order the file lists them in).
///
/// ```
/// use discriminative::{LinearModel, ScorerBank};
/// let m = r#"{"solver":"L2LossSvmDual","n_classes":3,"dim":1,"bias":null,
///             "weights":[1.0,0.0,-1.0],"report":{"problems":[]}}"#;
/// let json = format!(r#"{{"n_classes":2,"entries":[[[{{"view":0,"sensor":0}}],{m}]]}}"#);
/// let err = serde_json::from_str::<ScorerBank<LinearModel>>(&json).unwrap_err().to_string();
/// assert!(err.contains("class count of a scorer added to a bank: expected 2, got 3"), "{err}");
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawBank<S>", bound(deserialize = "S: Scorer + Deserialize<'de>"))]
pub struct ScorerBank<S> {
    n_classes: usize,
    entries: Vec<(ObsKey, S)>,
}

/// The serialised fields of a [`ScorerBank`], before validation.
#[derive(Deserialize)]
struct RawBank<S> {
    n_classes: usize,
    entries: Vec<(ObsKey, S)>,
}

impl<S: Scorer> TryFrom<RawBank<S>> for ScorerBank<S> {
    type Error = Error;
    fn try_from(r: RawBank<S>) -> Result<Self> {
        // The checks of `insert`, with one sort instead of a sorted insertion per entry.
        let mut bank = ScorerBank::new(r.n_classes)?;
        for (_, scorer) in &r.entries {
            bank.check_classes(scorer)?;
        }
        bank.entries = r.entries;
        bank.entries.sort_by(|a, b| a.0.cmp(&b.0));
        if let Some(w) = bank.entries.windows(2).find(|w| w[0].0 == w[1].0) {
            return Err(Error::DuplicateKey { key: w[0].0.to_string() });
        }
        Ok(bank)
    }
}

impl<S: Scorer> ScorerBank<S> {
    /// An empty bank for `n_classes` classes.
    ///
    /// # Errors
    /// [`Error::SingleClass`] if `n_classes < 2`.
    ///
    /// ```
    /// use discriminative::{LinearModel, ScorerBank};
    /// let bank: ScorerBank<LinearModel> = ScorerBank::new(3)?;
    /// assert!(bank.is_empty());
    /// # Ok::<(), discriminative::Error>(())
    /// ```
    pub fn new(n_classes: usize) -> Result<Self> {
        if n_classes < 2 {
            return Err(Error::SingleClass { n_classes });
        }
        Ok(Self { n_classes, entries: Vec::new() })
    }

    /// Number of classes every scorer of the bank has.
    pub fn n_classes(&self) -> usize {
        self.n_classes
    }

    /// Number of scorers.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// True if the bank holds no scorer.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// The keys, sorted.
    pub fn keys(&self) -> impl Iterator<Item = &ObsKey> {
        self.entries.iter().map(|(k, _)| k)
    }

    /// Add `scorer` under `key`.
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] if the scorer's class count differs from the bank's;
    /// [`Error::DuplicateKey`] if `key` is already present.
    ///
    /// ```
    /// # use discriminative::*;
    /// # use rand::SeedableRng;
    /// # let d = Dataset::new(vec![-1.0, 1.0], 1, vec![0, 1], 2)?;
    /// # let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(0);
    /// let m = LinearModel::fit(&d, &TrainParams::new(Solver::L2LossSvmDual), &mut rng)?;
    /// let mut bank = ScorerBank::new(2)?;
    /// bank.insert(ObsKey::single(ViewSensor::new(0, 0)), m.clone())?;
    /// assert!(bank.insert(ObsKey::single(ViewSensor::new(0, 0)), m).is_err());
    /// # Ok::<(), discriminative::Error>(())
    /// ```
    pub fn insert(&mut self, key: ObsKey, scorer: S) -> Result<()> {
        self.check_classes(&scorer)?;
        match self.entries.binary_search_by(|(k, _)| k.cmp(&key)) {
            Ok(_) => Err(Error::DuplicateKey { key: key.to_string() }),
            Err(pos) => {
                self.entries.insert(pos, (key, scorer));
                Ok(())
            }
        }
    }

    fn check_classes(&self, scorer: &S) -> Result<()> {
        if scorer.n_classes() != self.n_classes {
            return Err(Error::DimensionMismatch {
                what: "class count of a scorer added to a bank",
                expected: self.n_classes,
                got: scorer.n_classes(),
            });
        }
        Ok(())
    }

    /// The scorer under `key`, if any.
    pub fn get(&self, key: &ObsKey) -> Option<&S> {
        self.entries.binary_search_by(|(k, _)| k.cmp(key)).ok().map(|i| &self.entries[i].1)
    }

    fn lookup(&self, key: &ObsKey) -> Result<&S> {
        self.get(key).ok_or_else(|| Error::UnknownKey { key: key.to_string() })
    }

    /// Fused scores of eq. (8): `out[c] = sum_t s_{c, Z_t, A_t}(O_t)`, summing the
    /// per-observation score vectors of the single-pair classifiers. Zero observations give
    /// all-zero scores.
    ///
    /// # Errors
    /// [`Error::UnknownKey`] if a pair has no classifier; [`Error::DimensionMismatch`] if
    /// `out` is not `n_classes` long; a scorer's errors (wrong feature length, non-finite).
    ///
    /// ```
    /// # use discriminative::*;
    /// # use rand::SeedableRng;
    /// # let d = Dataset::new(vec![-1.0, 1.0], 1, vec![0, 1], 2)?;
    /// # let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(0);
    /// # let m = LinearModel::fit(&d, &TrainParams::new(Solver::L2LossSvmDual), &mut rng)?;
    /// let (a, b) = (ViewSensor::new(0, 0), ViewSensor::new(1, 0));
    /// let mut bank = ScorerBank::new(2)?;
    /// bank.insert(ObsKey::single(a), m.clone())?;
    /// bank.insert(ObsKey::single(b), m.clone())?;
    /// let mut fused = [0.0; 2];
    /// bank.fused_scores(&[(a, &[0.5][..]), (b, &[0.7][..])], &mut fused)?;
    /// let (sa, sb) = (m.score_vec(&[0.5])?, m.score_vec(&[0.7])?);
    /// assert!((fused[1] - (sa[1] + sb[1])).abs() < 1e-12);
    /// # Ok::<(), discriminative::Error>(())
    /// ```
    pub fn fused_scores(&self, observations: &[(ViewSensor, &[f64])], out: &mut [f64]) -> Result<()> {
        if out.len() != self.n_classes {
            return Err(Error::DimensionMismatch { what: "score buffer", expected: self.n_classes, got: out.len() });
        }
        out.iter_mut().for_each(|v| *v = 0.0);
        let mut tmp = vec![0.0; self.n_classes];
        for (pair, x) in observations {
            // look the pair up without building an `ObsKey` (no allocation per observation)
            let one = std::slice::from_ref(pair);
            let i = self
                .entries
                .binary_search_by(|(k, _)| k.0.as_slice().cmp(one))
                .map_err(|_| Error::UnknownKey { key: ObsKey::single(*pair).to_string() })?;
            self.entries[i].1.scores(x, &mut tmp)?;
            for (o, t) in out.iter_mut().zip(&tmp) {
                *o += t;
            }
        }
        Ok(())
    }

    /// Joint-space scores of eq. (9): the classifier keyed by the set of the observations'
    /// pairs scores the concatenation of their feature vectors, taken in the key's sorted
    /// pair order (whatever order `observations` lists them in).
    ///
    /// # Errors
    /// [`Error::Empty`] for no observation; [`Error::DuplicateKey`] if a pair appears twice;
    /// [`Error::UnknownKey`] if no joint classifier has this set; the scorer's errors.
    ///
    /// ```
    /// # use discriminative::*;
    /// # use rand::SeedableRng;
    /// # let d = Dataset::new(vec![-1.0, -1.0, 1.0, 1.0], 2, vec![0, 1], 2)?;
    /// # let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(0);
    /// let joint = LinearModel::fit(&d, &TrainParams::new(Solver::L2LossSvmDual), &mut rng)?;
    /// let (a, b) = (ViewSensor::new(0, 0), ViewSensor::new(1, 0));
    /// let mut bank = ScorerBank::new(2)?;
    /// bank.insert(ObsKey::joint(&[a, b])?, joint.clone())?;
    /// let mut s = [0.0; 2];
    /// bank.joint_scores(&[(b, &[0.9][..]), (a, &[0.2][..])], &mut s)?;
    /// assert_eq!(s.to_vec(), joint.score_vec(&[0.2, 0.9])?);
    /// # Ok::<(), discriminative::Error>(())
    /// ```
    pub fn joint_scores(&self, observations: &[(ViewSensor, &[f64])], out: &mut [f64]) -> Result<()> {
        let pairs: Vec<ViewSensor> = observations.iter().map(|(p, _)| *p).collect();
        let key = ObsKey::joint(&pairs)?;
        if key.pairs().len() != pairs.len() {
            return Err(Error::DuplicateKey { key: key.to_string() });
        }
        let scorer = self.lookup(&key)?;
        let mut sorted: Vec<&(ViewSensor, &[f64])> = observations.iter().collect();
        sorted.sort_by_key(|(p, _)| *p);
        let mut x = Vec::with_capacity(scorer.dim());
        for (_, f) in sorted {
            x.extend_from_slice(f);
        }
        scorer.scores(&x, out)
    }
}

impl ScorerBank<LinearModel> {
    /// Train one [`LinearModel`] per entry with the same `params`, in the given order (each
    /// [`LinearModel::fit`] draws its seed from `rng`, so the bank is deterministic for a
    /// seeded `rng`). For a joint key, its data set holds the concatenated features of the
    /// key's pairs in sorted pair order ([`Dataset::hconcat`]).
    ///
    /// # Errors
    /// [`Error::Empty`] for no entry; [`Error::DimensionMismatch`] if the data sets differ in
    /// their number of classes; [`Error::DuplicateKey`]; the training errors.
    ///
    /// ```
    /// use discriminative::{Dataset, ObsKey, ScorerBank, Solver, TrainParams, ViewSensor};
    /// use rand::SeedableRng;
    /// let v0 = Dataset::new(vec![0.0, 0.2, 1.0, 1.2], 1, vec![0, 0, 1, 1], 2)?;
    /// let v1 = Dataset::new(vec![1.0, 0.9, 0.1, 0.0], 1, vec![0, 0, 1, 1], 2)?;
    /// let joint = Dataset::hconcat(&[&v0, &v1])?;
    /// let (a, b) = (ViewSensor::new(0, 0), ViewSensor::new(1, 0));
    /// let entries = [
    ///     (ObsKey::single(a), &v0),
    ///     (ObsKey::single(b), &v1),
    ///     (ObsKey::joint(&[a, b])?, &joint),
    /// ];
    /// let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(5);
    /// let bank = ScorerBank::fit(&entries, &TrainParams::new(Solver::L2LossSvmDual), &mut rng)?;
    /// assert_eq!(bank.len(), 3);
    /// let mut s = [0.0; 2];
    /// bank.joint_scores(&[(a, &[1.1][..]), (b, &[0.05][..])], &mut s)?;
    /// assert!(s[1] > s[0]);
    /// # Ok::<(), discriminative::Error>(())
    /// ```
    pub fn fit<R: Rng + ?Sized>(entries: &[(ObsKey, &Dataset)], params: &TrainParams, rng: &mut R) -> Result<Self> {
        let first = entries.first().ok_or(Error::Empty { what: "list of bank entries" })?;
        let mut bank = Self::new(first.1.n_classes())?;
        for (key, data) in entries {
            if data.n_classes() != bank.n_classes {
                return Err(Error::DimensionMismatch {
                    what: "class count of a bank entry's data set",
                    expected: bank.n_classes,
                    got: data.n_classes(),
                });
            }
            let model = LinearModel::fit(data, params, rng)?;
            bank.insert(key.clone(), model)?;
        }
        Ok(bank)
    }
}
