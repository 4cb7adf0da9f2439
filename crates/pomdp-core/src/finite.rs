//! [`FiniteModel`]: an explicit model stored as sparse tables, the in-memory form of a `.pomdp` file.

use crate::model::{Explicit, Pomdp, SparseRow};
use crate::{Error, Result};

/// Probabilities closer to zero than this are dropped from sparse rows.
const ZERO: f64 = 0.0;

/// The default tolerance for rows that must sum to one (the `.pomdp` reader uses it too).
pub const ROW_TOLERANCE: f64 = 1e-6;

/// Optional names of states, actions and observations (a `.pomdp` file may name them or just count
/// them).
#[derive(Debug, Clone, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Names {
    /// State names, or `None` when states were only counted.
    pub states: Option<Vec<String>>,
    /// Action names, or `None`.
    pub actions: Option<Vec<String>>,
    /// Observation names, or `None`.
    pub observations: Option<Vec<String>>,
}

/// Compressed sparse rows: row `r` is `entries[offsets[r]..offsets[r + 1]]`.
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub(crate) struct Csr {
    offsets: Vec<usize>,
    entries: Vec<(usize, f64)>,
}

impl Csr {
    /// An empty table with room for `rows` rows and `entries` entries.
    pub(crate) fn with_capacity(rows: usize, entries: usize) -> Self {
        let mut offsets = Vec::with_capacity(rows + 1);
        offsets.push(0);
        Csr { offsets, entries: Vec::with_capacity(entries) }
    }

    fn from_dense_rows<'a>(rows: impl Iterator<Item = &'a [f64]>) -> Self {
        let mut csr = Csr::with_capacity(0, 0);
        for row in rows {
            csr.entries.extend(row.iter().copied().enumerate().filter(|&(_, p)| p > ZERO));
            csr.close_row();
        }
        csr
    }

    /// Append one entry to the row being built.
    pub(crate) fn push(&mut self, index: usize, p: f64) {
        self.entries.push((index, p));
    }

    /// The entries of the row being built (those pushed since the last [`Csr::close_row`]).
    pub(crate) fn open_row_mut(&mut self) -> &mut [(usize, f64)] {
        let start = self.offsets.last().copied().unwrap_or(0);
        &mut self.entries[start..]
    }

    /// End the row being built.
    pub(crate) fn close_row(&mut self) {
        self.offsets.push(self.entries.len());
    }

    /// The number of complete rows.
    pub(crate) fn rows(&self) -> usize {
        self.offsets.len() - 1
    }

    pub(crate) fn row(&self, r: usize) -> SparseRow<'_> {
        &self.entries[self.offsets[r]..self.offsets[r + 1]]
    }

    /// Check every row (indices are increasing by construction): indices below `count`, probabilities
    /// finite and positive, sums within [`ROW_TOLERANCE`]; then divide each row by its sum.
    fn validate(&mut self, count: usize, what: impl Fn(usize) -> String) -> Result<()> {
        for r in 0..self.rows() {
            let row = &mut self.entries[self.offsets[r]..self.offsets[r + 1]];
            let mut sum = 0.0;
            for &(j, p) in row.iter() {
                if j >= count {
                    return Err(Error::IndexOutOfRange { what: "row entry", index: j, count });
                }
                if !(p.is_finite() && p > ZERO) {
                    return Err(Error::InvalidProbability { what: what(r), value: p });
                }
                sum += p;
            }
            if (sum - 1.0).abs() > ROW_TOLERANCE {
                return Err(Error::NotNormalized { what: what(r), sum, tolerance: ROW_TOLERANCE });
            }
            if sum != 1.0 {
                for e in row.iter_mut() {
                    e.1 /= sum;
                }
            }
        }
        Ok(())
    }
}

/// An explicit finite POMDP in memory: T, O and R as tables, b0, the discount, optional names and
/// terminal states.
///
/// Rows are validated on construction: every T(s, a, .) and O(a, s', .) and b0 is a distribution within
/// [`ROW_TOLERANCE`] (then renormalised exactly), rewards are finite, the discount is in (0, 1].
///
/// # Example
/// ```
/// use pomdp_core::{Explicit, FiniteModel, Pomdp};
/// // Two states, one action that keeps the state, observations that reveal it 80% of the time.
/// let t = vec![vec![vec![1.0, 0.0], vec![0.0, 1.0]]];          // [a][s][s']
/// let o = vec![vec![vec![0.8, 0.2], vec![0.2, 0.8]]];          // [a][s'][o]
/// let r = vec![vec![0.0], vec![1.0]];                          // [s][a]
/// let m = FiniteModel::from_dense(&t, &o, &r, vec![0.5, 0.5], 0.9).unwrap();
/// assert_eq!(m.state_count(), 2);
/// assert_eq!(m.transition(1, 0), &[(1, 1.0)]);
/// assert_eq!(m.discount(), 0.9);
/// ```
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct FiniteModel {
    n_states: usize,
    n_actions: usize,
    n_observations: usize,
    actions: Vec<usize>,
    /// Row `s * n_actions + a`.
    transitions: Csr,
    /// Row `a * n_states + s'`.
    observations: Csr,
    /// `rewards[s * n_actions + a]`.
    rewards: Vec<f64>,
    initial: Vec<f64>,
    discount: f64,
    terminal: Vec<bool>,
    names: Names,
}

/// Check that a dense row is a distribution within [`ROW_TOLERANCE`] (without rescaling it).
fn check_row(row: &[f64], what: impl Fn() -> String) -> Result<f64> {
    let mut sum = 0.0;
    for &p in row {
        if !(p.is_finite() && p >= 0.0) {
            return Err(Error::InvalidProbability { what: what(), value: p });
        }
        sum += p;
    }
    if (sum - 1.0).abs() > ROW_TOLERANCE {
        return Err(Error::NotNormalized { what: what(), sum, tolerance: ROW_TOLERANCE });
    }
    Ok(sum)
}

fn normalise_row(row: &mut [f64], what: impl Fn() -> String) -> Result<()> {
    let sum = check_row(row, what)?;
    for p in row.iter_mut() {
        *p /= sum;
    }
    Ok(())
}

impl FiniteModel {
    /// Build a model from dense tables: `t[a][s][s']`, `o[a][s'][o]`, `r[s][a]`, the initial belief and
    /// the discount. Every row must sum to one within [`ROW_TOLERANCE`].
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] when the tables disagree in size (naming the table and index),
    /// [`Error::NotNormalized`] / [`Error::InvalidProbability`] for a bad row, [`Error::NotFinite`] for a
    /// reward, [`Error::InvalidDiscount`].
    pub fn from_dense(
        t: &[Vec<Vec<f64>>],
        o: &[Vec<Vec<f64>>],
        r: &[Vec<f64>],
        initial: Vec<f64>,
        discount: f64,
    ) -> Result<Self> {
        let na = t.len();
        let ns = initial.len();
        if na == 0 {
            return Err(Error::DimensionMismatch { what: "actions (T has no action)".into(), expected: 1, got: 0 });
        }
        if ns == 0 {
            return Err(Error::DimensionMismatch { what: "states (empty initial belief)".into(), expected: 1, got: 0 });
        }
        let no = o.first().and_then(|rows| rows.first()).map_or(0, Vec::len);
        if o.len() != na {
            return Err(Error::DimensionMismatch { what: "O actions".into(), expected: na, got: o.len() });
        }
        let mut t_rows = Vec::with_capacity(ns * na);
        for (a, ta) in t.iter().enumerate() {
            if ta.len() != ns {
                return Err(Error::DimensionMismatch { what: format!("T(a={a}) rows"), expected: ns, got: ta.len() });
            }
        }
        for s in 0..ns {
            for (a, ta) in t.iter().enumerate() {
                let row = &ta[s];
                if row.len() != ns {
                    return Err(Error::DimensionMismatch {
                        what: format!("T(s={s}, a={a}, .)"),
                        expected: ns,
                        got: row.len(),
                    });
                }
                t_rows.push(row.clone());
            }
        }
        let mut o_rows = Vec::with_capacity(ns * na);
        for (a, oa) in o.iter().enumerate() {
            if oa.len() != ns {
                return Err(Error::DimensionMismatch { what: format!("O(a={a}) rows"), expected: ns, got: oa.len() });
            }
            for (s, row) in oa.iter().enumerate() {
                if row.len() != no {
                    return Err(Error::DimensionMismatch {
                        what: format!("O(a={a}, s'={s}, .)"),
                        expected: no,
                        got: row.len(),
                    });
                }
                o_rows.push(row.clone());
            }
        }
        if r.len() != ns {
            return Err(Error::DimensionMismatch { what: "R rows (states)".into(), expected: ns, got: r.len() });
        }
        let mut rewards = Vec::with_capacity(ns * na);
        for (s, rs) in r.iter().enumerate() {
            if rs.len() != na {
                return Err(Error::DimensionMismatch { what: format!("R(s={s}, .)"), expected: na, got: rs.len() });
            }
            rewards.extend_from_slice(rs);
        }
        Self::from_parts(ns, na, no, t_rows, o_rows, rewards, initial, discount)
    }

    /// Build from flat parts: `t_rows[s * na + a]` of length `ns`, `o_rows[a * ns + s']` of length `no`,
    /// `rewards[s * na + a]`.
    ///
    /// # Errors
    /// As [`FiniteModel::from_dense`].
    #[allow(clippy::too_many_arguments)]
    pub fn from_parts(
        ns: usize,
        na: usize,
        no: usize,
        t_rows: Vec<Vec<f64>>,
        o_rows: Vec<Vec<f64>>,
        rewards: Vec<f64>,
        initial: Vec<f64>,
        discount: f64,
    ) -> Result<Self> {
        if !(discount > 0.0 && discount <= 1.0) {
            return Err(Error::InvalidDiscount(discount));
        }
        if no == 0 {
            return Err(Error::DimensionMismatch { what: "observations".into(), expected: 1, got: 0 });
        }
        for (what, got, expected) in [
            ("T rows", t_rows.len(), ns * na),
            ("O rows", o_rows.len(), ns * na),
            ("rewards", rewards.len(), ns * na),
            ("initial belief", initial.len(), ns),
        ] {
            if got != expected {
                return Err(Error::DimensionMismatch { what: what.into(), expected, got });
            }
        }
        for (i, row) in t_rows.iter().enumerate() {
            if row.len() != ns {
                return Err(Error::DimensionMismatch {
                    what: format!("T(s={}, a={}, .)", i / na, i % na),
                    expected: ns,
                    got: row.len(),
                });
            }
            check_row(row, || format!("T(s={}, a={}, .)", i / na, i % na))?;
        }
        for (i, row) in o_rows.iter().enumerate() {
            if row.len() != no {
                return Err(Error::DimensionMismatch {
                    what: format!("O(a={}, s'={}, .)", i / ns, i % ns),
                    expected: no,
                    got: row.len(),
                });
            }
            check_row(row, || format!("O(a={}, s'={}, .)", i / ns, i % ns))?;
        }
        let transitions = Csr::from_dense_rows(t_rows.iter().map(Vec::as_slice));
        drop(t_rows);
        let observations = Csr::from_dense_rows(o_rows.iter().map(Vec::as_slice));
        drop(o_rows);
        Self::from_csr(ns, na, no, transitions, observations, rewards, initial, discount)
    }

    /// Build from sparse rows: `t_rows[s * na + a]` holds T(s, a, .) as `(s', p)` pairs,
    /// `o_rows[a * ns + s']` holds O(a, s', .) as `(o, p)` pairs, `rewards[s * na + a]` is R(s, a).
    /// Pairs may come in any order; pairs with the same index add up and zero probabilities are
    /// dropped. Memory and time are proportional to the entries given, never |S|².
    ///
    /// # Example
    /// ```
    /// use pomdp_core::{Explicit, FiniteModel};
    /// // State 1 is absorbing; action 0 moves from 0 to 1 with probability 0.3.
    /// let t = vec![vec![(0, 0.7), (1, 0.3)], vec![(1, 1.0)]];
    /// let o = vec![vec![(0, 1.0)], vec![(0, 1.0)]];
    /// let m = FiniteModel::from_sparse(2, 1, 1, t, o, vec![-1.0, 0.0], vec![1.0, 0.0], 0.95)?;
    /// assert_eq!(m.transition(0, 0), &[(0, 0.7), (1, 0.3)]);
    /// assert_eq!(m.absorbing_states(), vec![1]);
    /// # Ok::<(), pomdp_core::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] when a list has the wrong length, [`Error::IndexOutOfRange`] for an
    /// index beyond |S| or |O|, and the errors of [`FiniteModel::from_dense`] for bad rows.
    #[allow(clippy::too_many_arguments)]
    pub fn from_sparse(
        ns: usize,
        na: usize,
        no: usize,
        t_rows: Vec<Vec<(usize, f64)>>,
        o_rows: Vec<Vec<(usize, f64)>>,
        rewards: Vec<f64>,
        initial: Vec<f64>,
        discount: f64,
    ) -> Result<Self> {
        for (what, got, expected) in [("T rows", t_rows.len(), ns * na), ("O rows", o_rows.len(), ns * na)] {
            if got != expected {
                return Err(Error::DimensionMismatch { what: what.into(), expected, got });
            }
        }
        let pack = |rows: Vec<Vec<(usize, f64)>>| {
            let total = rows.iter().map(Vec::len).sum();
            let mut csr = Csr::with_capacity(rows.len(), total);
            for mut row in rows {
                row.sort_by_key(|e| e.0);
                let mut last: Option<usize> = None;
                for (j, p) in row {
                    if p == ZERO {
                        continue;
                    }
                    match (last, csr.open_row_mut().last_mut()) {
                        (Some(l), Some(e)) if l == j => e.1 += p,
                        _ => csr.push(j, p),
                    }
                    last = Some(j);
                }
                csr.close_row();
            }
            csr
        };
        Self::from_csr(ns, na, no, pack(t_rows), pack(o_rows), rewards, initial, discount)
    }

    /// The common end of every constructor: checks sizes and rows, renormalises.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn from_csr(
        ns: usize,
        na: usize,
        no: usize,
        mut transitions: Csr,
        mut observations: Csr,
        rewards: Vec<f64>,
        mut initial: Vec<f64>,
        discount: f64,
    ) -> Result<Self> {
        if !(discount > 0.0 && discount <= 1.0) {
            return Err(Error::InvalidDiscount(discount));
        }
        if ns == 0 {
            return Err(Error::DimensionMismatch { what: "states".into(), expected: 1, got: 0 });
        }
        if na == 0 {
            return Err(Error::DimensionMismatch { what: "actions".into(), expected: 1, got: 0 });
        }
        if no == 0 {
            return Err(Error::DimensionMismatch { what: "observations".into(), expected: 1, got: 0 });
        }
        for (what, got, expected) in [
            ("T rows", transitions.rows(), ns * na),
            ("O rows", observations.rows(), ns * na),
            ("rewards", rewards.len(), ns * na),
            ("initial belief", initial.len(), ns),
        ] {
            if got != expected {
                return Err(Error::DimensionMismatch { what: what.into(), expected, got });
            }
        }
        transitions.validate(ns, |i| format!("T(s={}, a={}, .)", i / na, i % na))?;
        observations.validate(no, |i| format!("O(a={}, s'={}, .)", i / ns, i % ns))?;
        for (i, &r) in rewards.iter().enumerate() {
            if !r.is_finite() {
                return Err(Error::NotFinite { what: format!("R(s={}, a={})", i / na, i % na), value: r });
            }
        }
        normalise_row(&mut initial, || "initial belief".to_string())?;
        Ok(FiniteModel {
            n_states: ns,
            n_actions: na,
            n_observations: no,
            actions: (0..na).collect(),
            transitions,
            observations,
            rewards,
            initial,
            discount,
            terminal: vec![false; ns],
            names: Names::default(),
        })
    }

    /// The absorbing states: those from which every action stays put with probability 1 and earns
    /// exactly 0. Nothing can happen after reaching one, so treating it as terminal changes no value.
    pub fn absorbing_states(&self) -> Vec<usize> {
        (0..self.n_states).filter(|&s| self.is_absorbing(s)).collect()
    }

    fn is_absorbing(&self, s: usize) -> bool {
        (0..self.n_actions).all(|a| self.transition(s, a) == [(s, 1.0)] && self.reward(s, a) == 0.0)
    }

    /// Mark every absorbing state (see [`FiniteModel::absorbing_states`]) as terminal, so that
    /// simulations and solvers stop there instead of running the whole horizon. The `.pomdp` reader
    /// does this for every file it reads.
    ///
    /// ```
    /// use pomdp_core::{FiniteModel, Pomdp};
    /// let t = vec![vec![vec![0.0, 1.0], vec![0.0, 1.0]]];
    /// let o = vec![vec![vec![1.0], vec![1.0]]];
    /// let m = FiniteModel::from_dense(&t, &o, &[vec![5.0], vec![0.0]], vec![1.0, 0.0], 0.9)?;
    /// assert!(!m.is_terminal(&1));
    /// assert!(m.with_absorbing_terminal().is_terminal(&1));
    /// # Ok::<(), pomdp_core::Error>(())
    /// ```
    pub fn with_absorbing_terminal(mut self) -> Self {
        for s in 0..self.n_states {
            if self.is_absorbing(s) {
                self.terminal[s] = true;
            }
        }
        self
    }

    /// Whether `s` is absorbing (so a `.pomdp` file carries its terminal mark: the reader marks
    /// absorbing states terminal).
    pub(crate) fn absorbing_states_contains(&self, s: usize) -> bool {
        s < self.n_states && self.is_absorbing(s)
    }

    /// Attach names. Each list given must have the matching count.
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] when a list has the wrong length.
    pub fn with_names(mut self, names: Names) -> Result<Self> {
        for (what, list, count) in [
            ("state names", &names.states, self.n_states),
            ("action names", &names.actions, self.n_actions),
            ("observation names", &names.observations, self.n_observations),
        ] {
            if let Some(l) = list
                && l.len() != count
            {
                return Err(Error::DimensionMismatch { what: what.into(), expected: count, got: l.len() });
            }
        }
        self.names = names;
        Ok(self)
    }

    /// Mark states as terminal (absorbing, ending the episode). `.pomdp` files have no such notion; a
    /// model built in code may use it.
    ///
    /// # Errors
    /// [`Error::IndexOutOfRange`] for a state index out of range.
    pub fn with_terminal_states(mut self, states: &[usize]) -> Result<Self> {
        for &s in states {
            if s >= self.n_states {
                return Err(Error::IndexOutOfRange { what: "state", index: s, count: self.n_states });
            }
            self.terminal[s] = true;
        }
        Ok(self)
    }

    /// The names given to states, actions and observations.
    pub fn names(&self) -> &Names {
        &self.names
    }

    /// The dense row T(s, a, .), of length |S|.
    pub fn transition_dense(&self, state: usize, action: usize) -> Vec<f64> {
        let mut row = vec![0.0; self.n_states];
        for &(j, p) in self.transition(state, action) {
            row[j] = p;
        }
        row
    }

    /// The dense row O(a, s', .), of length |O|.
    pub fn observation_dense(&self, action: usize, next: usize) -> Vec<f64> {
        let mut row = vec![0.0; self.n_observations];
        for &(j, p) in self.observation(action, next) {
            row[j] = p;
        }
        row
    }

    /// Copy any explicit model into a `FiniteModel` (for example to write it as a `.pomdp` file or to
    /// compare two models).
    ///
    /// # Errors
    /// As [`FiniteModel::from_parts`] when the model's rows are not distributions.
    pub fn from_explicit<M: Explicit + ?Sized>(model: &M) -> Result<Self> {
        let (ns, na, no) = (model.state_count(), model.action_count(), model.observation_count());
        let mut t_rows = Vec::with_capacity(ns * na);
        let mut o_rows = Vec::with_capacity(ns * na);
        let mut rewards = Vec::with_capacity(ns * na);
        let check = |row: SparseRow<'_>, n: usize, what: &'static str| -> Result<Vec<(usize, f64)>> {
            if let Some(&(j, _)) = row.iter().find(|e| e.0 >= n) {
                return Err(Error::IndexOutOfRange { what, index: j, count: n });
            }
            Ok(row.to_vec())
        };
        for s in 0..ns {
            for a in 0..na {
                t_rows.push(check(model.transition(s, a), ns, "state")?);
                rewards.push(model.reward(s, a));
            }
        }
        for a in 0..na {
            for s in 0..ns {
                o_rows.push(check(model.observation(a, s), no, "observation")?);
            }
        }
        let terminal: Vec<usize> = (0..ns).filter(|s| model.is_terminal(s)).collect();
        Self::from_sparse(ns, na, no, t_rows, o_rows, rewards, model.initial_belief().to_vec(), model.discount())?
            .with_terminal_states(&terminal)
    }

    /// The largest absolute difference between two models' T, O, R, b0 and discount, or `None` when
    /// their sizes differ. Useful to show that two constructions give the same model.
    pub fn max_difference(&self, other: &FiniteModel) -> Option<f64> {
        if (self.n_states, self.n_actions, self.n_observations)
            != (other.n_states, other.n_actions, other.n_observations)
        {
            return None;
        }
        let mut d = (self.discount - other.discount).abs();
        for s in 0..self.n_states {
            for a in 0..self.n_actions {
                let (x, y) = (self.transition_dense(s, a), other.transition_dense(s, a));
                d = x.iter().zip(&y).fold(d, |m, (p, q)| m.max((p - q).abs()));
                let (x, y) = (self.observation_dense(a, s), other.observation_dense(a, s));
                d = x.iter().zip(&y).fold(d, |m, (p, q)| m.max((p - q).abs()));
                d = d.max((self.reward(s, a) - other.reward(s, a)).abs());
            }
            d = d.max((self.initial[s] - other.initial[s]).abs());
        }
        Some(d)
    }
}

impl Pomdp for FiniteModel {
    type State = usize;
    type Action = usize;
    type Observation = usize;

    fn actions(&self) -> &[usize] {
        &self.actions
    }
    fn discount(&self) -> f64 {
        self.discount
    }
    fn is_terminal(&self, state: &usize) -> bool {
        self.terminal.get(*state).copied().unwrap_or(false)
    }
}

impl Explicit for FiniteModel {
    fn state_count(&self) -> usize {
        self.n_states
    }
    fn action_count(&self) -> usize {
        self.n_actions
    }
    fn observation_count(&self) -> usize {
        self.n_observations
    }
    fn transition(&self, state: usize, action: usize) -> SparseRow<'_> {
        self.transitions.row(state * self.n_actions + action)
    }
    fn observation(&self, action: usize, next: usize) -> SparseRow<'_> {
        self.observations.row(action * self.n_states + next)
    }
    fn reward(&self, state: usize, action: usize) -> f64 {
        self.rewards[state * self.n_actions + action]
    }
    fn initial_belief(&self) -> &[f64] {
        &self.initial
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_state() -> FiniteModel {
        let t = vec![vec![vec![1.0, 0.0], vec![0.0, 1.0]]];
        let o = vec![vec![vec![0.8, 0.2], vec![0.2, 0.8]]];
        let r = vec![vec![0.0], vec![1.0]];
        FiniteModel::from_dense(&t, &o, &r, vec![0.5, 0.5], 0.9).unwrap()
    }

    #[test]
    fn rows_are_sparse_and_indexed() {
        let m = two_state();
        assert_eq!(m.transition(0, 0), &[(0, 1.0)]);
        assert_eq!(m.observation(0, 1), &[(0, 0.2), (1, 0.8)]);
        assert_eq!(m.reward(1, 0), 1.0);
    }

    #[test]
    fn bad_rows_are_rejected_with_their_place() {
        let t = vec![vec![vec![0.5, 0.4], vec![0.0, 1.0]]];
        let o = vec![vec![vec![1.0], vec![1.0]]];
        let r = vec![vec![0.0], vec![0.0]];
        let e = FiniteModel::from_dense(&t, &o, &r, vec![1.0, 0.0], 0.9).unwrap_err();
        assert!(matches!(e, Error::NotNormalized { ref what, .. } if what == "T(s=0, a=0, .)"), "{e}");
        let t = vec![vec![vec![1.0, 0.0], vec![0.0, 1.0]]];
        let e = FiniteModel::from_dense(&t, &o, &r, vec![1.0, 0.0], 1.5).unwrap_err();
        assert_eq!(e, Error::InvalidDiscount(1.5));
        let o = vec![vec![vec![1.0], vec![f64::NAN]]];
        let e = FiniteModel::from_dense(&t, &o, &r, vec![1.0, 0.0], 0.9).unwrap_err();
        assert!(matches!(e, Error::InvalidProbability { .. }), "{e}");
    }

    #[test]
    fn from_explicit_roundtrips() {
        let m = two_state().with_terminal_states(&[1]).unwrap();
        let c = FiniteModel::from_explicit(&m).unwrap();
        assert_eq!(m.max_difference(&c), Some(0.0));
        assert!(c.is_terminal(&1));
    }
}
