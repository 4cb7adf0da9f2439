//! A seeded family of small recognition models of the paper's shape, for tests and benchmarks.
//!
//! **What it is for:** measuring the solver against the exact [`crate::oracle`] on models that look
//! like the paper's POMDP-RC (Wang et al., Sec. 3.1) but are small enough to solve exactly. **What it
//! is not for:** modelling real sensors (the paper's models live in the `activerec` root package).
//!
//! # The model
//! - Hidden: the class x in `0..classes`, fixed for the episode, uniform prior.
//! - Visible: the view z on a ring of `views` positions (start at view 0), the readings left and the
//!   travel left, and whether the episode has ended.
//! - Actions (eq. 3): `Move(z')` goes to view z' at a cost of the ring distance |z - z'| in travel;
//!   `Observe(k)` reads feature k at the current view, one reading of the budget; `Classify(c)` ends
//!   the episode.
//! - Observations: a reading is a level in `0..levels` drawn afresh from p(level | x, z, k), a table
//!   drawn from the seed (each (view, feature) gets its own sharpness, so views differ in worth);
//!   other actions observe the dummy symbol `levels`.
//! - Rewards (eq. 6): r_c = 10 for a right label, 0 for a wrong one; an action that would overdraw a
//!   budget ends the episode with r_p = -5.
//!
//! Every member is enumerable, hashes its visible part, and converts to an explicit model
//! ([`Recognition::to_explicit`]) with the same probabilities, so that the mixed and the explicit
//! paths of the solver can be compared on the same problem.

use std::hash::{Hash, Hasher};

use pomdp_core::rng::stream;
use pomdp_core::{FiniteModel, Generative, MixedObservable, Pomdp, Step, sample_dense};
use rand::{Rng, RngExt};

use crate::{Error, Result};

/// The reward of a right label.
pub const R_CORRECT: f64 = 10.0;
/// The reward of an action that would overdraw a budget.
pub const R_PENALTY: f64 = -5.0;

/// The size of one member of the family.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RecognitionSpec {
    /// Hidden classes (2-8).
    pub classes: usize,
    /// Views on the ring (2-16).
    pub views: usize,
    /// Features per view (1-4).
    pub features: usize,
    /// Levels per reading (2-8).
    pub levels: usize,
    /// Readings allowed (0-8).
    pub readings: usize,
    /// Travel allowed, in ring steps (0-16).
    pub travel: usize,
    /// The discount, in (0, 1].
    pub discount: f64,
    /// The seed of the observation tables.
    pub seed: u64,
}

impl std::fmt::Display for RecognitionSpec {
    /// The member's size in short: `5c 8v 3f 3l r3 t3 γ1` (classes, views, features, levels,
    /// readings, travel, discount).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let s = self;
        write!(
            f,
            "{}c {}v {}f {}l r{} t{} γ{}",
            s.classes, s.views, s.features, s.levels, s.readings, s.travel, s.discount
        )
    }
}

impl RecognitionSpec {
    /// The smallest member: 2 classes, 4 views, 2 features, 3 levels, 2 readings, 2 steps of travel.
    pub fn smallest(seed: u64) -> Self {
        RecognitionSpec { classes: 2, views: 4, features: 2, levels: 3, readings: 2, travel: 2, discount: 1.0, seed }
    }

    /// The benchmark family: eight members, from 2 classes and 4 views to 5 classes and 8 views, four
    /// with discount 1 and four with 0.95.
    pub fn benchmark_family() -> Vec<RecognitionSpec> {
        let sizes = [
            (2, 4, 2, 3, 3, 2),
            (3, 4, 2, 4, 3, 2),
            (3, 6, 2, 3, 3, 3),
            (4, 6, 3, 3, 3, 3),
            (4, 8, 2, 4, 3, 3),
            (5, 6, 2, 5, 3, 2),
            (5, 8, 3, 3, 3, 3),
            (3, 8, 3, 4, 4, 3),
        ];
        sizes
            .iter()
            .enumerate()
            .map(|(i, &(classes, views, features, levels, readings, travel))| RecognitionSpec {
                classes,
                views,
                features,
                levels,
                readings,
                travel,
                discount: if i % 2 == 0 { 1.0 } else { 0.95 },
                seed: 100 + i as u64,
            })
            .collect()
    }
}

/// An action of [`Recognition`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RecAction {
    /// Go to a view.
    Move(u8),
    /// Read a feature at the current view.
    Observe(u8),
    /// Name a class and end the episode.
    Classify(u8),
}

/// The visible part of [`Recognition`]'s state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct RecVisible {
    /// The current view.
    pub view: u8,
    /// Readings left.
    pub readings: u8,
    /// Travel left.
    pub travel: u8,
    /// Whether the episode has ended.
    pub done: bool,
    /// With [`Recognition::with_distinct_readings`]: the readings taken, bit `view * features +
    /// feature`. Always 0 otherwise.
    pub taken: u64,
}

/// One member of the family (see the module documentation).
#[derive(Debug, Clone)]
pub struct Recognition {
    spec: RecognitionSpec,
    actions: Vec<RecAction>,
    /// p(level | class, view, feature) at `((view * features + feature) * classes + class) * levels`.
    table: Vec<f64>,
    /// Whether a repeated reading (the same feature at the same view) returns nothing new.
    distinct: bool,
}

impl Recognition {
    /// Build a member.
    ///
    /// # Errors
    /// [`Error::InvalidSetting`] for sizes outside the documented ranges.
    pub fn new(spec: RecognitionSpec) -> Result<Self> {
        let checks = [
            ("classes", spec.classes, 2, 8),
            ("views", spec.views, 2, 16),
            ("features", spec.features, 1, 4),
            ("levels", spec.levels, 2, 8),
            ("readings", spec.readings, 0, 8),
            ("travel", spec.travel, 0, 16),
        ];
        for (name, v, lo, hi) in checks {
            if v < lo || v > hi {
                return Err(Error::InvalidSetting { name, value: v.to_string(), reason: "outside the family's range" });
            }
        }
        if !(spec.discount > 0.0 && spec.discount <= 1.0) {
            return Err(Error::InvalidSetting {
                name: "discount",
                value: spec.discount.to_string(),
                reason: "must be in (0, 1]",
            });
        }
        let mut actions = Vec::new();
        actions.extend((0..spec.views).map(|z| RecAction::Move(z as u8)));
        actions.extend((0..spec.features).map(|k| RecAction::Observe(k as u8)));
        actions.extend((0..spec.classes).map(|c| RecAction::Classify(c as u8)));
        let mut rng = stream(spec.seed, 0);
        let (nc, nl) = (spec.classes, spec.levels);
        let mut table = Vec::with_capacity(spec.views * spec.features * nc * nl);
        for _view in 0..spec.views {
            for _k in 0..spec.features {
                // A sharpness per (view, feature): some readings tell the classes apart, some barely.
                let width = 0.3 + 2.5 * rng.random::<f64>().powi(2);
                for _c in 0..nc {
                    let centre = rng.random::<f64>() * (nl - 1) as f64;
                    let row: Vec<f64> =
                        (0..nl).map(|l| (-((l as f64 - centre) / width).powi(2) / 2.0).exp() + 0.02).collect();
                    let total: f64 = row.iter().sum();
                    table.extend(row.iter().map(|p| p / total));
                }
            }
        }
        Ok(Recognition { spec, actions, table, distinct: false })
    }

    /// A member with the given observation tables instead of seeded ones (learnt from data, say):
    /// `table[((view * features + feature) * classes + class) * levels + level]` is
    /// p(level | class, view, feature); `spec.seed` is not used.
    ///
    /// ```
    /// use mcvi_solver::family::{Recognition, RecognitionSpec};
    /// let spec = RecognitionSpec { views: 2, features: 1, levels: 2, ..RecognitionSpec::smallest(0) };
    /// // Two classes: view 0 tells them apart, view 1 does not.
    /// let table = vec![0.9, 0.1, 0.1, 0.9, 0.5, 0.5, 0.5, 0.5];
    /// let model = Recognition::from_table(spec, table).unwrap();
    /// assert_eq!(model.row(1, 0, 0), &[0.1, 0.9]);
    /// let bad = Recognition::from_table(spec, vec![0.5; 7]).unwrap_err().to_string();
    /// assert!(bad.contains("7 entries") && bad.contains("= 8"), "{bad}");
    /// ```
    ///
    /// # Errors
    /// As [`Recognition::new`] for the sizes; [`Error::InvalidSetting`] naming `table` when its
    /// length is not views x features x classes x levels, or naming the first row (view, feature,
    /// class) with an entry that is negative or not finite, or that does not sum to 1 (within 1e-6).
    pub fn from_table(spec: RecognitionSpec, table: Vec<f64>) -> Result<Self> {
        let model = Recognition::new(spec)?;
        let (nc, nl) = (spec.classes, spec.levels);
        let want = spec.views * spec.features * nc * nl;
        if table.len() != want {
            return Err(Error::InvalidSetting {
                name: "table",
                value: format!("{} entries, where views x features x classes x levels = {want}", table.len()),
                reason: "a table has one entry per view, feature, class and level",
            });
        }
        for (i, row) in table.chunks(nl).enumerate() {
            let total: f64 = row.iter().sum();
            if row.iter().any(|p| !p.is_finite() || *p < 0.0) || (total - 1.0).abs() > 1e-6 {
                let (class, rest) = (i % nc, i / nc);
                let (feature, view) = (rest % spec.features, rest / spec.features);
                return Err(Error::InvalidSetting {
                    name: "table",
                    value: format!("row (view {view}, feature {feature}, class {class}) = {row:?}"),
                    reason: "a row is a distribution over the levels: finite, non-negative, summing to 1",
                });
            }
        }
        Ok(Recognition { table, ..model })
    }

    /// The same member where reading a feature at a view a second time costs a reading and returns
    /// the dummy symbol (nothing new), as on a real instance, whose value at a view does not change;
    /// the visible part then records the readings taken ([`RecVisible::taken`]). Without it every
    /// reading is a fresh draw, which a policy evaluated on instances cannot count on.
    ///
    /// ```
    /// use mcvi_solver::family::{RecAction, Recognition, RecognitionSpec};
    /// use pomdp_core::MixedObservable;
    /// let model = Recognition::new(RecognitionSpec::smallest(1)).unwrap().with_distinct_readings();
    /// let v = model.initial_visible(None);
    /// let once = model.next_visible(&v, &RecAction::Observe(0), &0);
    /// let mut out = Vec::new();
    /// model.observation_distribution(&once, &RecAction::Observe(0), 0, &mut out);
    /// assert_eq!(out, vec![(model.spec().levels, 1.0)]); // the dummy: nothing new
    /// ```
    pub fn with_distinct_readings(mut self) -> Self {
        self.distinct = true;
        self
    }

    /// Whether a repeated reading returns nothing new ([`Recognition::with_distinct_readings`]).
    pub fn distinct_readings(&self) -> bool {
        self.distinct
    }

    /// Whether reading feature `k` at view `z` from visible part `v` would be informative: always,
    /// unless readings are distinct and that one was taken.
    pub fn is_fresh(&self, v: &RecVisible, z: usize, k: usize) -> bool {
        !self.distinct || v.taken & (1u64 << (z * self.spec.features + k)) == 0
    }

    /// The member's size.
    pub fn spec(&self) -> &RecognitionSpec {
        &self.spec
    }

    /// p(level | class, view, feature).
    pub fn row(&self, class: usize, view: usize, feature: usize) -> &[f64] {
        let (nc, nl) = (self.spec.classes, self.spec.levels);
        let at = ((view * self.spec.features + feature) * nc + class) * nl;
        &self.table[at..at + nl]
    }

    /// The most steps an episode can take: every reading, every step of travel, and the label (an
    /// episode also ends earlier by overdrawing a budget). Moves to the current view cost nothing and
    /// change nothing; they are the only way to take more steps, and they never help.
    pub fn episode_bound(&self) -> usize {
        self.spec.readings + self.spec.travel + 1
    }

    fn distance(&self, a: u8, b: u8) -> u8 {
        let d = (a as i32 - b as i32).unsigned_abs() as usize;
        d.min(self.spec.views - d) as u8
    }

    fn dummy(&self) -> usize {
        self.spec.levels
    }

    /// The outcome of `action` from `visible` before any reading: the next visible part, the reward
    /// for class `class` and whether a reading is taken.
    fn transition(&self, v: &RecVisible, action: RecAction, class: usize) -> (RecVisible, f64, bool) {
        let end = RecVisible { done: true, ..*v };
        match action {
            RecAction::Move(z) => {
                let d = self.distance(v.view, z);
                if d > v.travel {
                    (end, R_PENALTY, false)
                } else {
                    (RecVisible { view: z, travel: v.travel - d, ..*v }, 0.0, false)
                }
            }
            RecAction::Observe(k) => {
                if v.readings == 0 {
                    (end, R_PENALTY, false)
                } else if self.distinct {
                    let bit = 1u64 << (v.view as usize * self.spec.features + k as usize);
                    let fresh = v.taken & bit == 0;
                    (RecVisible { readings: v.readings - 1, taken: v.taken | bit, ..*v }, 0.0, fresh)
                } else {
                    (RecVisible { readings: v.readings - 1, ..*v }, 0.0, true)
                }
            }
            RecAction::Classify(c) => (end, if c as usize == class { R_CORRECT } else { 0.0 }, false),
        }
    }

    /// The same model as an explicit one: states `(class, view, readings, travel)` in that order of
    /// nesting, then one terminal state; observations the levels then the dummy symbol.
    ///
    /// # Errors
    /// [`Error::InvalidModel`] for a member with distinct readings (its states would also record the
    /// readings taken); otherwise from [`FiniteModel::from_parts`].
    pub fn to_explicit(&self) -> Result<FiniteModel> {
        if self.distinct {
            return Err(Error::InvalidModel {
                reason: "the explicit twin has no record of the readings taken, so it cannot have distinct readings"
                    .into(),
            });
        }
        let s = &self.spec;
        let (nr, nt) = (s.readings + 1, s.travel + 1);
        let live = s.classes * s.views * nr * nt;
        let ns = live + 1;
        let na = self.actions.len();
        let no = s.levels + 1;
        let index = |c: usize, v: &RecVisible| {
            if v.done {
                live
            } else {
                ((c * s.views + v.view as usize) * nr + v.readings as usize) * nt + v.travel as usize
            }
        };
        let mut t_rows = vec![vec![0.0; ns]; ns * na];
        let mut o_rows = vec![vec![0.0; no]; ns * na];
        let mut rewards = vec![0.0; ns * na];
        let mut states = Vec::with_capacity(ns);
        for c in 0..s.classes {
            for z in 0..s.views {
                for r in 0..nr {
                    for t in 0..nt {
                        states.push((
                            c,
                            RecVisible { view: z as u8, readings: r as u8, travel: t as u8, done: false, taken: 0 },
                        ));
                    }
                }
            }
        }
        for (si, (c, v)) in states.iter().enumerate() {
            for (a, &act) in self.actions.iter().enumerate() {
                let (v2, r, reading) = self.transition(v, act, *c);
                let s2 = index(*c, &v2);
                t_rows[si * na + a][s2] = 1.0;
                rewards[si * na + a] = r;
                let o_row = &mut o_rows[a * ns + s2];
                if reading && let RecAction::Observe(k) = act {
                    o_row.copy_from_slice(&[self.row(*c, v2.view as usize, k as usize), &[0.0]].concat());
                }
            }
        }
        for a in 0..na {
            t_rows[live * na + a][live] = 1.0;
        }
        // States an action never leads to still need a row: the dummy symbol.
        for row in &mut o_rows {
            if row.iter().all(|&p| p == 0.0) {
                row[self.dummy()] = 1.0;
            }
        }
        let mut initial = vec![0.0; ns];
        for c in 0..s.classes {
            initial[index(
                c,
                &RecVisible { view: 0, readings: s.readings as u8, travel: s.travel as u8, done: false, taken: 0 },
            )] = 1.0 / s.classes as f64;
        }
        Ok(FiniteModel::from_parts(ns, na, no, t_rows, o_rows, rewards, initial, s.discount)?
            .with_terminal_states(&[live])?)
    }
}

impl Pomdp for Recognition {
    type State = (RecVisible, usize);
    type Action = RecAction;
    type Observation = usize;

    fn actions(&self) -> &[RecAction] {
        &self.actions
    }

    fn discount(&self) -> f64 {
        self.spec.discount
    }

    fn is_terminal(&self, state: &(RecVisible, usize)) -> bool {
        state.0.done
    }
}

impl Generative for Recognition {
    fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> (RecVisible, usize) {
        (self.initial_visible(None), rng.random_range(0..self.spec.classes))
    }

    fn step<R: Rng + ?Sized>(
        &self,
        state: &(RecVisible, usize),
        action: &RecAction,
        rng: &mut R,
    ) -> Step<(RecVisible, usize), usize> {
        let (v2, reward, reading) = self.transition(&state.0, *action, state.1);
        let observation = match action {
            RecAction::Observe(k) if reading => {
                sample_dense(self.row(state.1, v2.view as usize, *k as usize), 1.0, rng)
            }
            _ => self.dummy(),
        };
        Step { next: (v2, state.1), observation, reward, terminal: v2.done }
    }
}

impl MixedObservable for Recognition {
    type Visible = RecVisible;

    fn hidden_count(&self) -> usize {
        self.spec.classes
    }

    fn visible(&self, state: &(RecVisible, usize)) -> RecVisible {
        state.0
    }

    fn hidden(&self, state: &(RecVisible, usize)) -> usize {
        state.1
    }

    fn compose(&self, visible: &RecVisible, hidden: usize) -> (RecVisible, usize) {
        (*visible, hidden)
    }

    fn initial_visible(&self, _initial_observation: Option<&usize>) -> RecVisible {
        RecVisible {
            view: 0,
            readings: self.spec.readings as u8,
            travel: self.spec.travel as u8,
            done: false,
            taken: 0,
        }
    }

    fn initial_hidden(&self, _visible: &RecVisible) -> Vec<f64> {
        vec![1.0 / self.spec.classes as f64; self.spec.classes]
    }

    fn next_visible(&self, visible: &RecVisible, action: &RecAction, _observation: &usize) -> RecVisible {
        self.transition(visible, *action, 0).0
    }

    fn hidden_likelihood(
        &self,
        visible: &RecVisible,
        action: &RecAction,
        hidden_next: usize,
        observation: &usize,
    ) -> f64 {
        match action {
            RecAction::Observe(k)
                if visible.readings > 0
                    && !visible.done
                    && self.is_fresh(visible, visible.view as usize, *k as usize) =>
            {
                self.row(hidden_next, visible.view as usize, *k as usize).get(*observation).copied().unwrap_or(0.0)
            }
            _ => f64::from(*observation == self.dummy()),
        }
    }

    fn observation_distribution(
        &self,
        visible: &RecVisible,
        action: &RecAction,
        hidden_next: usize,
        out: &mut Vec<(usize, f64)>,
    ) -> bool {
        match action {
            RecAction::Observe(k)
                if visible.readings > 0
                    && !visible.done
                    && self.is_fresh(visible, visible.view as usize, *k as usize) =>
            {
                out.extend(
                    self.row(hidden_next, visible.view as usize, *k as usize)
                        .iter()
                        .copied()
                        .enumerate()
                        .filter(|e| e.1 > 0.0),
                )
            }
            _ => out.push((self.dummy(), 1.0)),
        }
        true
    }

    fn expected_reward(&self, visible: &RecVisible, hidden: usize, action: &RecAction) -> Option<f64> {
        Some(self.transition(visible, *action, hidden).1)
    }

    fn hash_visible<H: Hasher>(&self, visible: &RecVisible, state: &mut H) -> bool {
        visible.hash(state);
        true
    }
}

/// The admissible [`crate::bounds::ReadingsBound`] of a [`Recognition`] member: readings draw afresh,
/// so with n readings left the sharpest reading is counted n times; with none left the bound is the
/// exact r_c max_c b(c).
#[derive(Debug, Clone)]
pub struct ReadingsBound {
    inner: crate::bounds::ReadingsBound,
}

impl ReadingsBound {
    /// The bound for `model`.
    pub fn new(model: &Recognition) -> Self {
        let s = model.spec();
        let mut readings = Vec::with_capacity(s.views * s.features);
        for z in 0..s.views {
            for k in 0..s.features {
                readings.push((0..s.classes).map(|c| model.row(c, z, k).to_vec()).collect());
            }
        }
        let inner = crate::bounds::ReadingsBound::new(R_CORRECT, s.classes, &readings, false)
            .expect("a member's tables have one row per class");
        ReadingsBound { inner }
    }

    /// The bound with `readings` readings left at hidden belief `b`.
    pub fn value(&self, readings: usize, b: &[f64]) -> f64 {
        self.inner.value(readings, b)
    }
}

impl crate::backend::HiddenBound<Recognition> for ReadingsBound {
    fn bound(&self, _model: &Recognition, visible: &RecVisible, hidden: &[f64]) -> f64 {
        if visible.done { 0.0 } else { self.value(visible.readings as usize, hidden) }
    }
}

/// The tighter admissible bound of a [`Recognition`] member: the smaller of the grid bound and the
/// readings bound ([`crate::bounds::GridBound`], readings drawing afresh), with the grid's resolution
/// chosen for a build of at most about `2·10^7` interpolations (well under a second for the family).
#[derive(Debug, Clone)]
pub struct RecognitionBound {
    inner: crate::bounds::GridBound,
}

impl RecognitionBound {
    /// The bound for `model`.
    ///
    /// ```
    /// use mcvi_solver::family::{ReadingsBound, Recognition, RecognitionBound, RecognitionSpec};
    /// let model = Recognition::new(RecognitionSpec::benchmark_family()[0]).unwrap();
    /// let (grid, pairwise) = (RecognitionBound::new(&model), ReadingsBound::new(&model));
    /// let b0 = vec![1.0 / model.spec().classes as f64; model.spec().classes];
    /// let n = model.spec().readings;
    /// assert!(grid.value(n, &b0) <= pairwise.value(n, &b0) + 1e-12);
    /// ```
    pub fn new(model: &Recognition) -> Self {
        let s = model.spec();
        let mut readings = Vec::with_capacity(s.views * s.features);
        for z in 0..s.views {
            for k in 0..s.features {
                readings.push((0..s.classes).map(|c| model.row(c, z, k).to_vec()).collect::<Vec<_>>());
            }
        }
        let n = s.readings;
        let m = crate::bounds::GridBound::resolution_for(s.classes, readings.len(), s.levels, n, 2e7);
        let inner = crate::bounds::GridBound::new(R_CORRECT, s.classes, &readings, false, s.discount, n, m)
            .expect("a member's tables have one row per class");
        RecognitionBound { inner }
    }

    /// The bound with `readings` readings left at hidden belief `b`.
    pub fn value(&self, readings: usize, b: &[f64]) -> f64 {
        self.inner.value(readings, b)
    }

    /// The grid underneath.
    pub fn grid(&self) -> &crate::bounds::GridBound {
        &self.inner
    }
}

impl crate::backend::HiddenBound<Recognition> for RecognitionBound {
    fn bound(&self, _model: &Recognition, visible: &RecVisible, hidden: &[f64]) -> f64 {
        if visible.done { 0.0 } else { self.value(visible.readings as usize, hidden) }
    }
}

/// The greedy rule over the belief used as a base policy in tests and benchmarks: label the most
/// likely class when no reading is left or the posterior is sure enough (0.95); otherwise read the
/// feature of the current view with the largest expected information gain, or move to the nearest
/// view with a better one when travel allows.
#[derive(Debug, Clone, Copy, Default)]
pub struct GreedyInformation;

impl GreedyInformation {
    /// Expected information gain of reading feature `k` at view `z` under belief `b`.
    pub fn gain(model: &Recognition, z: usize, k: usize, b: &[f64]) -> f64 {
        let nl = model.spec().levels;
        let entropy = |p: &[f64]| -> f64 { p.iter().filter(|&&x| x > 0.0).map(|&x| -x * x.ln()).sum() };
        let mut mix = vec![0.0; nl];
        let mut within = 0.0;
        for (c, &p) in b.iter().enumerate() {
            if p > 0.0 {
                let row = model.row(c, z, k);
                within += p * entropy(row);
                for (m, r) in mix.iter_mut().zip(row) {
                    *m += p * r;
                }
            }
        }
        entropy(&mix) - within
    }

    /// The action at visible part `v` with belief `b`: [`InformationRule`] with travel weight 0.25,
    /// move factor 1.25 and threshold 0.95.
    pub fn choose(model: &Recognition, v: &RecVisible, b: &[f64]) -> RecAction {
        InformationRule { travel: 0.25, factor: 1.25, sure: 0.95 }.choose(model, v, b)
    }
}

/// A greedy information rule with its three settings exposed, for tuning against the optimum
/// (`examples/where_planning_pays.rs`): label the most likely class when no reading is left or its
/// posterior reaches `sure`; otherwise compare the best expected information gain here with that of
/// the best view in reach, divided by 1 + `travel` x its ring distance, and move there only when it
/// beats reading here by the factor `factor`. [`GreedyInformation`] is
/// `{ travel: 0.25, factor: 1.25, sure: 0.95 }`.
///
/// ```
/// use mcvi_solver::family::{InformationRule, RecAction, Recognition, RecognitionSpec};
/// use pomdp_core::MixedObservable;
/// let model = Recognition::new(RecognitionSpec::smallest(3)).unwrap();
/// let v = model.initial_visible(None);
/// let rule = InformationRule { travel: 0.0, factor: 1.0, sure: 0.4 };
/// // Already sure enough at the uniform prior of two classes: label.
/// assert!(matches!(rule.choose(&model, &v, &[0.5, 0.5]), RecAction::Classify(_)));
/// assert_eq!(InformationRule::grid().len(), 96);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InformationRule {
    /// λ: a view d ring steps away has its gain divided by 1 + λ d.
    pub travel: f64,
    /// μ: move only when the best view in reach beats reading here by this factor.
    pub factor: f64,
    /// Label once the largest posterior reaches this (above 1: only when no reading is left).
    pub sure: f64,
}

impl InformationRule {
    /// The 96 settings the examples tune over: λ in {0, 0.1, 0.25, 0.5, 1, 2}, μ in {1, 1.25, 1.5,
    /// 2}, the threshold in {0.9, 0.95, 0.99, 1.1 (never)}.
    pub fn grid() -> Vec<InformationRule> {
        let mut out = Vec::new();
        for travel in [0.0, 0.1, 0.25, 0.5, 1.0, 2.0] {
            for factor in [1.0, 1.25, 1.5, 2.0] {
                for sure in [0.9, 0.95, 0.99, 1.1] {
                    out.push(InformationRule { travel, factor, sure });
                }
            }
        }
        out
    }

    /// The action at visible part `v` with belief `b`.
    pub fn choose(&self, model: &Recognition, v: &RecVisible, b: &[f64]) -> RecAction {
        let most = (0..b.len()).fold(0, |m, c| if b[c] > b[m] { c } else { m });
        let label = RecAction::Classify(most as u8);
        if v.readings == 0 || b[most] >= self.sure {
            return label;
        }
        let s = model.spec();
        let (here, k) = (0..s.features)
            .filter(|&k| model.is_fresh(v, v.view as usize, k))
            .map(|k| (GreedyInformation::gain(model, v.view as usize, k, b), k))
            .fold((f64::MIN, 0), |m, x| if x.0 > m.0 { x } else { m });
        let mut best: Option<(f64, u8)> = None;
        for z in 0..s.views as u8 {
            let d = model.distance(v.view, z);
            if z == v.view || d > v.travel {
                continue;
            }
            let top = (0..s.features)
                .filter(|&k| model.is_fresh(v, z as usize, k))
                .map(|k| GreedyInformation::gain(model, z as usize, k, b))
                .fold(f64::MIN, f64::max);
            if top == f64::MIN {
                continue;
            }
            let g = top / (1.0 + self.travel * d as f64);
            if best.is_none_or(|(x, _)| g > x) {
                best = Some((g, z));
            }
        }
        match best {
            Some((g, z)) if g > here * self.factor => RecAction::Move(z),
            // Nothing fresh here and nowhere to go: label.
            _ if here == f64::MIN => label,
            _ => RecAction::Observe(k as u8),
        }
    }
}

impl crate::base::BasePolicy<Recognition> for InformationRule {
    fn act<R: Rng + ?Sized>(
        &self,
        model: &Recognition,
        visible: &RecVisible,
        belief: &[f64],
        _rng: &mut R,
    ) -> RecAction {
        self.choose(model, visible, belief)
    }
}

impl crate::base::BasePolicy<Recognition> for GreedyInformation {
    fn act<R: Rng + ?Sized>(
        &self,
        model: &Recognition,
        visible: &RecVisible,
        belief: &[f64],
        _rng: &mut R,
    ) -> RecAction {
        Self::choose(model, visible, belief)
    }
}
