//! The paper's active-recognition model (Sec. 3): hidden class X, visible view Z; move, observe and
//! classify actions; the observation model learned from training data.
//!
//! # The model
//! - **State** `(x, z, history)`: the hidden class `x` and the visible part [`Visible`] (the view `z`,
//!   the readings taken, and once classified the label).
//! - **Actions** (eq. (3)): [`Act::Move`]`(z')` takes the platform to view `z'` (deterministic, perfect
//!   navigation); [`Act::Observe`]`(k)` reads observe action `k` (a feature of a sensor through a
//!   quantizer, [`ObserveSpec`]) at the current view; [`Act::Classify`]`(c)` predicts class `c` and
//!   ends the episode (the terminal state s_T).
//! - **Observations** (Sec. 3): the quantized feature value for observe actions, the dummy o_d
//!   ([`Obs::Nothing`]) for the others, and at the start the initial view ([`Obs::Start`]).
//! - **Observation model** ([`ObservationModel`]): `O(s', a, o) = p(o | x', z', a)`, a histogram of
//!   the quantized training values per class, view and observe action, with additive smoothing.
//! - **Reward**: r_c for a correct classify action, 0 otherwise. Budgets and their penalty r_p come
//!   from the `resource-constraints` wrapper (eq. (6)); the cost-penalised baseline from eq. (4).
//! - **Discount** 1: every episode ends because budgets are finite (the wrapper's job).
//!
//! # Reading the same feature twice
//! A real test instance returns the same value when the same feature is read at the same view twice.
//! A model that samples each reading afresh believes the second reading is new evidence; the paper's
//! model does. Here [`Repeat::SameValue`] keeps the readings taken in the visible part, so that in the
//! model too a repeated reading would return the stored symbol and carry no information: planner and
//! world agree. The model therefore does not offer it (a reading that costs budget and tells nothing
//! is never worth taking), and with that, nothing in the model's future depends on the symbols read,
//! only on where and what was read: visible parts that differ only in their symbols are equivalent for
//! planning ([`MixedObservable::equivalent_visible`]), which lets a solver share exact node values
//! across histories. [`Repeat::FreshDraw`] is for sensors that really do draw anew (the 1-D toy of Table 5,
//! where every reading is a new measurement).

use std::sync::Arc;

use datasets::Dataset;
use datasets::quantize::Quantizer;
use pomdp_core::{Generative, MixedObservable, Step, sample_dense};
use rand::Rng;
use smallvec::SmallVec;

use crate::{Error, Result};

/// One observe action: read `feature` of `sensor` through `quantizer`.
#[derive(Debug, Clone, PartialEq)]
pub struct ObserveSpec {
    /// A label for tables (`"pca3"`, `"audio/mfcc2"`, `"x@2bit"`).
    pub name: String,
    /// The sensor index in the (reduced) data set.
    pub sensor: usize,
    /// The feature index within the sensor.
    pub feature: usize,
    /// How the value is turned into a symbol.
    pub quantizer: Quantizer,
}

impl ObserveSpec {
    /// The number of symbols.
    pub fn levels(&self) -> usize {
        self.quantizer.levels()
    }

    /// The bits needed to encode one symbol, ceil(log2(levels)) (at least 1 for a 2-level quantizer,
    /// 0 for a single level).
    pub fn bits(&self) -> f64 {
        let l = self.levels();
        if l <= 1 { 0.0 } else { (usize::BITS - (l - 1).leading_zeros()) as f64 }
    }
}

/// Histograms `p(symbol | class, view, observe action)` with additive smoothing.
///
/// With `n(k, z, x, o)` the number of training samples of class `x` at view `z` whose value under
/// observe action `k` quantizes to `o`, `L_k` the number of levels and `alpha` the smoothing,
///
/// ```text
/// p(o | x, z, k) = (n(k, z, x, o) + alpha) / (Σ_o' n(k, z, x, o') + alpha · L_k)
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct ObservationModel {
    pub(crate) n_classes: usize,
    pub(crate) n_views: usize,
    pub(crate) specs: Vec<ObserveSpec>,
    /// Start of spec `k`'s block `[view][class][symbol]` in `probs`.
    pub(crate) offsets: Vec<usize>,
    pub(crate) probs: Vec<f64>,
    pub(crate) prior: Vec<f64>,
    /// H(O | class, view, k) of each row, at `(k * n_views + view) * n_classes + class`.
    pub(crate) entropies: Vec<f64>,
    /// KL(p(. | c, view, k) || p(. | c', view, k)) at `((k * n_views + view) * n_classes + c) * n_classes + c'`.
    pub(crate) divergences: Vec<f64>,
}

impl ObservationModel {
    /// Learn the histograms from the training part of a (reduced) data set.
    ///
    /// # Errors
    /// [`Error::InvalidInput`] for an empty training part or a spec naming a sensor or feature the
    /// data set lacks; [`Error::InvalidSetting`] for a smoothing that is not positive and finite;
    /// quantizer errors from `datasets`.
    pub fn learn(data: &Dataset, train: &[usize], specs: Vec<ObserveSpec>, smoothing: f64) -> Result<Self> {
        check_learn(data, train, &specs, smoothing)?;
        let (nc, nv) = (data.n_classes(), data.n_views());
        let (offsets, probs, prior) = smoothed_histograms(data, train, &specs, smoothing)?;
        let mut model = ObservationModel {
            n_classes: nc,
            n_views: nv,
            specs,
            offsets,
            probs,
            prior,
            entropies: Vec::new(),
            divergences: Vec::new(),
        };
        model.entropies = model.row_entropies();
        model.divergences = model.row_divergences();
        Ok(model)
    }

    /// H(O | class, view, k) of every row, at `(k * n_views + view) * n_classes + class`.
    fn row_entropies(&self) -> Vec<f64> {
        let (nc, nv) = (self.n_classes, self.n_views);
        let mut entropies = Vec::with_capacity(self.specs.len() * nv * nc);
        for k in 0..self.specs.len() {
            for view in 0..nv {
                for class in 0..nc {
                    entropies.push(self.row(k, view, class).iter().filter(|&&p| p > 0.0).map(|&p| -p * p.ln()).sum());
                }
            }
        }
        entropies
    }

    /// KL(p(. | c, view, k) || p(. | c', view, k)) of every pair of rows, at
    /// `((k * n_views + view) * n_classes + c) * n_classes + c'`.
    fn row_divergences(&self) -> Vec<f64> {
        let (nc, nv) = (self.n_classes, self.n_views);
        let mut divergences = Vec::with_capacity(self.specs.len() * nv * nc * nc);
        for k in 0..self.specs.len() {
            for view in 0..nv {
                for c in 0..nc {
                    for d in 0..nc {
                        let (p, q) = (self.row(k, view, c), self.row(k, view, d));
                        divergences.push(
                            p.iter().zip(q).filter(|(a, _)| **a > 0.0).map(|(&a, &b)| a * (a / b).ln()).sum::<f64>(),
                        );
                    }
                }
            }
        }
        divergences
    }

    /// The number of classes.
    pub fn n_classes(&self) -> usize {
        self.n_classes
    }
    /// The number of views.
    pub fn n_views(&self) -> usize {
        self.n_views
    }
    /// The observe actions.
    pub fn specs(&self) -> &[ObserveSpec] {
        &self.specs
    }
    /// The class frequencies of the training part.
    pub fn class_prior(&self) -> &[f64] {
        &self.prior
    }

    /// `p(. | class, view, k)`, one probability per symbol.
    pub fn row(&self, k: usize, view: usize, class: usize) -> &[f64] {
        let l = self.specs[k].levels();
        let start = self.offsets[k] + (view * self.n_classes + class) * l;
        &self.probs[start..start + l]
    }

    /// The rows of every class for observe action `k` at `view`, contiguous: class `c`'s row is
    /// `[c * L, (c + 1) * L)` with `L` the number of levels.
    pub fn block(&self, k: usize, view: usize) -> &[f64] {
        let l = self.specs[k].levels();
        let start = self.offsets[k] + view * self.n_classes * l;
        &self.probs[start..start + self.n_classes * l]
    }

    /// The divergences `KL(p(. | c, view, k) || p(. | c', view, k))` for every `c'`, in nats.
    ///
    /// They bound the information a reading can give: for any class `c'`,
    /// `I(X; O) = min_q Σ_c b(c) KL(p_c || q) ≤ Σ_c b(c) KL(p_c || p_c')`.
    pub fn divergences_to(&self, k: usize, view: usize, c: usize) -> &[f64] {
        let n = self.n_classes;
        let start = ((k * self.n_views + view) * n + c) * n;
        &self.divergences[start..start + n]
    }

    /// The entropy `H(O | class, view, k)` of [`ObservationModel::row`], in nats (precomputed: the
    /// information gain of a reading is `H(O) - Σ_c b(c) H(O | c)`).
    pub fn row_entropy(&self, k: usize, view: usize, class: usize) -> f64 {
        self.entropies[(k * self.n_views + view) * self.n_classes + class]
    }
}

/// The arguments of [`ObservationModel::learn`], before any counting.
fn check_learn(data: &Dataset, train: &[usize], specs: &[ObserveSpec], smoothing: f64) -> Result<()> {
    if train.is_empty() {
        return Err(Error::input("train", "no training samples"));
    }
    if !(smoothing.is_finite() && smoothing > 0.0) {
        return Err(Error::setting("smoothing", smoothing, "must be positive and finite"));
    }
    if specs.is_empty() {
        return Err(Error::input("specs", "a model needs at least one observe action"));
    }
    for (k, s) in specs.iter().enumerate() {
        let dim = data.sensors().get(s.sensor).map(|x| x.dim).ok_or_else(|| {
            Error::input("specs", format!("observe action {k} names sensor {} of {}", s.sensor, data.n_sensors()))
        })?;
        if s.feature >= dim {
            return Err(Error::input(
                "specs",
                format!("observe action {k} names feature {} of a {dim}-dimensional sensor", s.feature),
            ));
        }
    }
    Ok(())
}

/// The smoothed histograms of [`ObservationModel::learn`] counted on the samples of `train`: each
/// spec's block start, the blocks `[view][class][symbol]` one after the other, and the class
/// frequencies.
fn smoothed_histograms(
    data: &Dataset,
    train: &[usize],
    specs: &[ObserveSpec],
    smoothing: f64,
) -> Result<(Vec<usize>, Vec<f64>, Vec<f64>)> {
    let (nc, nv) = (data.n_classes(), data.n_views());
    let mut offsets = Vec::with_capacity(specs.len());
    let mut total = 0;
    for s in specs {
        offsets.push(total);
        total += nv * nc * s.levels();
    }
    let mut counts = vec![0.0f64; total];
    let mut class_counts = vec![0.0f64; nc];
    for &i in train {
        let sample =
            data.samples().get(i).ok_or_else(|| Error::input("train", format!("sample index {i} out of range")))?;
        class_counts[sample.class] += 1.0;
        for (k, s) in specs.iter().enumerate() {
            let sym = s.quantizer.quantize(sample.features[s.sensor][s.feature])?;
            counts[offsets[k] + (sample.view * nc + sample.class) * s.levels() + sym] += 1.0;
        }
    }
    for (k, s) in specs.iter().enumerate() {
        let l = s.levels();
        for cell in counts[offsets[k]..offsets[k] + nv * nc * l].chunks_mut(l) {
            let n: f64 = cell.iter().sum();
            cell.iter_mut().for_each(|c| *c = (*c + smoothing) / (n + smoothing * l as f64));
        }
    }
    let n: f64 = class_counts.iter().sum();
    let prior = class_counts.iter().map(|c| c / n).collect();
    Ok((offsets, counts, prior))
}

/// How a repeated reading of the same observe action at the same view behaves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Repeat {
    /// It returns the value read before (a fixed data instance). The default.
    SameValue,
    /// Every reading is a new draw (a sensor that measures again).
    FreshDraw,
}

/// An action of the model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Act {
    /// Move to a view.
    Move(usize),
    /// Read observe action `k` at the current view.
    Observe(usize),
    /// Predict a class and stop.
    Classify(usize),
    /// Predict the exact posterior's most likely class ([`RecognitionModel::map_label`]) and stop:
    /// the one classify action of a model built with [`RecognitionModel::with_map_label`]. The best
    /// label at any belief is that class, so a planner loses nothing by deciding only *when* to stop,
    /// and a policy-graph node "stop" is then worth r_c times the largest posterior at every belief.
    ClassifyMap,
}

/// An observation of the model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Obs {
    /// The initial view, perceived before the first action.
    Start(usize),
    /// The dummy observation o_d of moves and classify actions.
    Nothing,
    /// A quantized reading.
    Symbol(u16),
}

/// The readings kept in the visible part, inline for up to 16 (a state is cloned at every simulated
/// step of the solver, so it should not allocate).
pub type Seen = SmallVec<[(u32, u16); 16]>;

/// The visible part of the state: what the platform knows for sure.
#[derive(Debug, PartialEq)]
pub struct Visible {
    /// The current view.
    pub view: usize,
    /// The number of readings taken.
    pub readings: u32,
    /// The readings taken, as `(view * K + k, symbol)` sorted: with [`Repeat::SameValue`] one per slot,
    /// with [`Repeat::FreshDraw`] every reading. The exact class posterior is a function of them
    /// ([`RecognitionModel::posterior`]).
    pub seen: Seen,
    /// The label predicted, once classified.
    pub label: Option<usize>,
}

impl Clone for Visible {
    /// A copy of the readings in one block (the derived clone copies them one by one, and the solver
    /// clones a visible part at every simulated step).
    fn clone(&self) -> Self {
        Visible { view: self.view, readings: self.readings, seen: Seen::from_slice(&self.seen), label: self.label }
    }
}

impl Visible {
    /// The start at a view.
    pub fn at(view: usize) -> Self {
        Visible { view, readings: 0, seen: Seen::new(), label: None }
    }

    /// The symbol read before at `slot`, if any.
    pub fn seen_symbol(&self, slot: u32) -> Option<u16> {
        self.seen.binary_search_by_key(&slot, |e| e.0).ok().map(|i| self.seen[i].1)
    }

    /// Add `symbol` read at `slot` to the readings, beside any earlier reading there (a sensor that
    /// draws anew, [`Repeat::FreshDraw`]: every reading is evidence). The list stays sorted, so the
    /// visible part does not depend on the order of the readings, as the posterior does not.
    pub fn record_fresh(&mut self, slot: u32, symbol: u16) {
        let i = self.seen.partition_point(|e| (e.0, e.1) <= (slot, symbol));
        self.seen.insert(i, (slot, symbol));
    }

    /// Keep `symbol` as the reading at `slot` (the first reading there stays).
    pub fn record(&mut self, slot: u32, symbol: u16) {
        if let Err(i) = self.seen.binary_search_by_key(&slot, |e| e.0) {
            self.seen.insert(i, (slot, symbol));
        }
    }
}

/// A state: the hidden class and the visible part.
#[derive(Debug, Clone, PartialEq)]
pub struct RecState {
    /// The hidden class X.
    pub class: usize,
    /// The visible part.
    pub visible: Visible,
}

/// The basic active-recognition POMDP of Sec. 3 (see the module documentation).
#[derive(Debug, Clone)]
pub struct RecognitionModel {
    pub(crate) obs: Arc<ObservationModel>,
    pub(crate) actions: Vec<Act>,
    pub(crate) reward_correct: f64,
    pub(crate) repeat: Repeat,
    pub(crate) initial_views: Vec<f64>,
    pub(crate) prior: Vec<f64>,
    /// Whether the classify actions are the one [`Act::ClassifyMap`].
    pub(crate) map_label: bool,
}

impl RecognitionModel {
    /// A model over an observation model: actions are one move per view (unless `moves` is false, for
    /// a platform that stays at its initial view), one observe action per spec, one classify action
    /// per class; reward `reward_correct` (r_c) for a correct classification.
    ///
    /// The initial view is uniform over the views and the class prior uniform, as in the paper's
    /// instance assembly (Sec. 4.1).
    ///
    /// # Errors
    /// [`Error::InvalidSetting`] for a non-positive or non-finite reward.
    pub fn new(obs: Arc<ObservationModel>, reward_correct: f64, repeat: Repeat, moves: bool) -> Result<Self> {
        if !(reward_correct.is_finite() && reward_correct > 0.0) {
            return Err(Error::setting("reward_correct", reward_correct, "must be positive and finite"));
        }
        let mut actions = Vec::new();
        if moves {
            actions.extend((0..obs.n_views()).map(Act::Move));
        }
        actions.extend((0..obs.specs().len()).map(Act::Observe));
        actions.extend((0..obs.n_classes()).map(Act::Classify));
        let nv = obs.n_views();
        let nc = obs.n_classes();
        Ok(RecognitionModel {
            obs,
            actions,
            reward_correct,
            repeat,
            initial_views: vec![1.0 / nv as f64; nv],
            prior: vec![1.0 / nc as f64; nc],
            map_label: false,
        })
    }

    /// The same model with its per-class classify actions replaced by the one [`Act::ClassifyMap`],
    /// which labels the exact posterior's most likely class.
    ///
    /// A policy of the per-class model that labels anything else is never better (the MAP label
    /// maximises the probability of being right at every belief), so the optimal values agree; what
    /// changes is what a small policy graph can express: "stop" generalises across beliefs where
    /// "label class c" is good only where c is likely. The cost-penalised POMDP \[2\] is planned on this
    /// form. Node values then depend on the symbols read (through the label), so visible parts are
    /// equivalent only when equal, and exact node values are affordable only for shallow policy
    /// subtrees (`mcvi_solver::MixedBackend::exact_depth`).
    ///
    /// ```
    /// # use activerec::rc::{Act, RecognitionModel};
    /// # fn f(m: RecognitionModel) {
    /// let m = m.with_map_label();
    /// assert!(pomdp_core::Pomdp::actions(&m).iter().all(|a| !matches!(a, Act::Classify(_))));
    /// assert!(pomdp_core::Pomdp::actions(&m).contains(&Act::ClassifyMap));
    /// # }
    /// ```
    pub fn with_map_label(mut self) -> Self {
        if !self.map_label {
            self.actions.retain(|a| !matches!(a, Act::Classify(_)));
            self.actions.push(Act::ClassifyMap);
            self.map_label = true;
        }
        self
    }

    /// The exact posterior's most likely class at `v` (the lowest index among ties): the label of
    /// [`Act::ClassifyMap`].
    pub fn map_label(&self, v: &Visible) -> usize {
        pomdp_core::belief::argmax(&self.posterior(v))
    }

    /// The observation model.
    pub fn observation_model(&self) -> &ObservationModel {
        &self.obs
    }

    /// The shared handle on the observation model.
    pub fn observation_model_arc(&self) -> Arc<ObservationModel> {
        Arc::clone(&self.obs)
    }

    /// r_c.
    pub fn reward_correct(&self) -> f64 {
        self.reward_correct
    }

    /// The repeat semantics.
    pub fn repeat(&self) -> Repeat {
        self.repeat
    }

    /// The slot of observe action `k` at `view`.
    pub fn slot(&self, view: usize, k: usize) -> u32 {
        (view * self.obs.specs().len() + k) as u32
    }

    /// The exact class posterior given the readings kept in `v`: the prior times
    /// `Π p(symbol | class, view, k)` over the readings, normalised (the prior if the product vanishes,
    /// which smoothing rules out for learned models).
    pub fn posterior(&self, v: &Visible) -> Vec<f64> {
        let k_count = self.obs.specs().len() as u32;
        let mut post = self.prior.clone();
        for &(slot, sym) in &v.seen {
            let (view, k) = ((slot / k_count) as usize, (slot % k_count) as usize);
            for (c, p) in post.iter_mut().enumerate() {
                *p *= self.obs.row(k, view, c).get(sym as usize).copied().unwrap_or(0.0);
            }
            // Renormalise as we go so that long reading lists never underflow.
            let total: f64 = post.iter().sum();
            if total > 0.0 && total.is_finite() {
                post.iter_mut().for_each(|p| *p /= total);
            } else {
                return self.prior.clone();
            }
        }
        post
    }

    /// Whether observe action `k` at `view` was read before and would return the stored value.
    pub fn is_repeat(&self, v: &Visible, k: usize) -> bool {
        self.repeat == Repeat::SameValue && v.seen_symbol(self.slot(v.view, k)).is_some()
    }

    /// The visible part after `action` produced `observation` (shared by [`Generative::step`] and
    /// [`MixedObservable::next_visible`] so that the two can never disagree).
    pub fn advance(&self, v: &Visible, action: &Act, observation: &Obs) -> Visible {
        let mut next = v.clone();
        match *action {
            Act::Move(z) => next.view = z,
            Act::Observe(k) => {
                next.readings += 1;
                match (self.repeat, observation) {
                    (Repeat::SameValue, Obs::Symbol(sym)) => next.record(self.slot(v.view, k), *sym),
                    (Repeat::FreshDraw, Obs::Symbol(sym)) => next.record_fresh(self.slot(v.view, k), *sym),
                    _ => {}
                }
            }
            Act::Classify(c) => next.label = Some(c),
            Act::ClassifyMap => next.label = Some(self.map_label(v)),
        }
        next
    }
}

crate::common::recognition_pomdp! {
    RecognitionModel { State = RecState, Action = Act, Observation = Obs }
    /// A move to the current view does nothing and is not offered; nor is a repeated reading under
    /// [`Repeat::SameValue`], which returns the value read before and so carries no information.
    fn is_available(&self, s: &RecState, a: &Act) -> bool {
        match *a {
            Act::Move(z) => z != s.visible.view,
            Act::Observe(k) => !self.is_repeat(&s.visible, k),
            Act::Classify(_) | Act::ClassifyMap => true,
        }
    }
}

impl Generative for RecognitionModel {
    fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> RecState {
        let class = sample_dense(&self.prior, 1.0, rng);
        let view = sample_dense(&self.initial_views, 1.0, rng);
        RecState { class, visible: Visible::at(view) }
    }

    fn initial_observation(&self, s: &RecState) -> Option<Obs> {
        Some(Obs::Start(s.visible.view))
    }

    fn step<R: Rng + ?Sized>(&self, s: &RecState, a: &Act, rng: &mut R) -> Step<RecState, Obs> {
        let v = &s.visible;
        let (observation, reward) = match *a {
            Act::Move(_) => (Obs::Nothing, 0.0),
            Act::Observe(k) => {
                let stored = if self.repeat == Repeat::SameValue { v.seen_symbol(self.slot(v.view, k)) } else { None };
                let sym = match stored {
                    Some(sym) => sym,
                    None => sample_dense(self.obs.row(k, v.view, s.class), 1.0, rng) as u16,
                };
                (Obs::Symbol(sym), 0.0)
            }
            Act::Classify(c) => (Obs::Nothing, if c == s.class { self.reward_correct } else { 0.0 }),
            Act::ClassifyMap => (Obs::Nothing, 0.0),
        };
        let visible = self.advance(v, a, &observation);
        let reward = match (a, visible.label) {
            (Act::ClassifyMap, Some(c)) if c == s.class => self.reward_correct,
            _ => reward,
        };
        let terminal = visible.label.is_some();
        Step { next: RecState { class: s.class, visible }, observation, reward, terminal }
    }
}

impl MixedObservable for RecognitionModel {
    type Visible = Visible;

    fn hidden_count(&self) -> usize {
        self.obs.n_classes()
    }
    fn visible(&self, s: &RecState) -> Visible {
        s.visible.clone()
    }
    fn hidden(&self, s: &RecState) -> usize {
        s.class
    }
    fn compose(&self, v: &Visible, h: usize) -> RecState {
        RecState { class: h, visible: v.clone() }
    }
    fn initial_visible(&self, o: Option<&Obs>) -> Visible {
        match o {
            Some(Obs::Start(z)) => Visible::at(*z),
            _ => Visible::at(0),
        }
    }
    fn initial_hidden(&self, _: &Visible) -> Vec<f64> {
        self.prior.clone()
    }
    fn next_visible(&self, v: &Visible, a: &Act, o: &Obs) -> Visible {
        self.advance(v, a, o)
    }
    fn hidden_likelihood(&self, v: &Visible, a: &Act, h: usize, o: &Obs) -> f64 {
        match (a, o) {
            (Act::Observe(k), Obs::Symbol(sym)) => {
                if self.repeat == Repeat::SameValue
                    && let Some(stored) = v.seen_symbol(self.slot(v.view, *k))
                {
                    return f64::from(u8::from(stored == *sym));
                }
                self.obs.row(*k, v.view, h).get(*sym as usize).copied().unwrap_or(0.0)
            }
            (Act::Move(_) | Act::Classify(_) | Act::ClassifyMap, Obs::Nothing) => 1.0,
            _ => 0.0,
        }
    }

    /// The smoothed histogram of the reading, or the stored symbol with certainty for a repeat under
    /// [`Repeat::SameValue`]; the dummy for moves and classify actions.
    fn observation_distribution(&self, v: &Visible, a: &Act, h: usize, out: &mut Vec<(Obs, f64)>) -> bool {
        match *a {
            Act::Observe(k) => {
                let stored = if self.repeat == Repeat::SameValue { v.seen_symbol(self.slot(v.view, k)) } else { None };
                match stored {
                    Some(sym) => out.push((Obs::Symbol(sym), 1.0)),
                    None => out.extend(
                        self.obs
                            .row(k, v.view, h)
                            .iter()
                            .enumerate()
                            .filter(|e| *e.1 > 0.0)
                            .map(|(o, &p)| (Obs::Symbol(o as u16), p)),
                    ),
                }
            }
            Act::Move(_) | Act::Classify(_) | Act::ClassifyMap => out.push((Obs::Nothing, 1.0)),
        }
        true
    }

    fn expected_reward(&self, v: &Visible, h: usize, a: &Act) -> Option<f64> {
        Some(match *a {
            Act::Classify(c) if c == h => self.reward_correct,
            Act::ClassifyMap if self.map_label(v) == h => self.reward_correct,
            _ => 0.0,
        })
    }

    /// The view, the readings count, the label and the slots read, not the symbols read there (see
    /// [`MixedObservable::equivalent_visible`]); with the MAP label
    /// ([`RecognitionModel::with_map_label`]), whose futures depend on the symbols, those too.
    fn hash_visible<H: std::hash::Hasher>(&self, v: &Visible, state: &mut H) -> bool {
        use std::hash::Hash;
        (v.view, v.readings, v.label).hash(state);
        if self.map_label {
            v.seen.hash(state);
        } else {
            v.seen.iter().for_each(|e| e.0.hash(state));
        }
        true
    }

    /// Visible parts that differ only in the symbols read are equivalent: repeated readings, the only
    /// actions whose outcome depends on a symbol read before, are not offered under
    /// [`Repeat::SameValue`], and under [`Repeat::FreshDraw`] every reading is a new draw. Rewards,
    /// moves, labels and the observation rows depend on the view and the slots read only.
    fn equivalent_visible(&self, a: &Visible, b: &Visible) -> bool {
        if self.map_label {
            return a == b;
        }
        (a.view, a.readings, a.label) == (b.view, b.readings, b.label)
            && a.seen.len() == b.seen.len()
            && a.seen.iter().zip(&b.seen).all(|(x, y)| x.0 == y.0)
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use datasets::quantize::Quantizer;
    use pomdp_core::Pomdp;
    use pomdp_core::check::{CheckParams, check_mixed, reachable_states};

    /// Two classes, two views, one 4-level feature; class 1 reads high values at view 1 only. Sample
    /// `(class * 2 + view) * 20 + i` has the value `0.02 i` (plus 0.6 for class 1 at view 1).
    pub(crate) fn two_view_parts() -> (Arc<Dataset>, Vec<ObserveSpec>) {
        let mut samples = Vec::new();
        for class in 0..2 {
            for view in 0..2 {
                for i in 0..20 {
                    let x = if class == 1 && view == 1 { 0.6 + 0.02 * i as f64 } else { 0.02 * i as f64 };
                    samples.push(datasets::Sample { class, view, features: vec![vec![x]], group: i });
                }
            }
        }
        let data =
            Dataset::new("t", vec!["a".into(), "b".into()], 2, vec![datasets::Sensor::new("s", 1)], samples).unwrap();
        let q = Quantizer::uniform(0.0, 1.0, 4).unwrap();
        (Arc::new(data), vec![ObserveSpec { name: "x".into(), sensor: 0, feature: 0, quantizer: q }])
    }

    /// The model learned from all of [`two_view_parts`].
    pub(crate) fn two_view_model(repeat: Repeat) -> RecognitionModel {
        let (data, specs) = two_view_parts();
        let train: Vec<usize> = (0..data.len()).collect();
        let obs = ObservationModel::learn(&data, &train, specs, 0.5).unwrap();
        RecognitionModel::new(Arc::new(obs), 10.0, repeat, true).unwrap()
    }

    #[test]
    fn the_stated_distributions_agree_with_the_sampler() {
        let params = CheckParams { samples: 3000, ..CheckParams::default() };
        for repeat in [Repeat::SameValue, Repeat::FreshDraw] {
            for m in [two_view_model(repeat), two_view_model(repeat).with_map_label()] {
                let states = reachable_states(&m, 200, 4, 60, 1).unwrap();
                assert!(states.len() > 10, "{}", states.len());
                let report = check_mixed(&m, &states, &params).unwrap();
                assert!(report.is_consistent(), "{repeat:?} map {}: {report}", m.map_label);
            }
        }
    }

    fn hash_of(m: &RecognitionModel, v: &Visible) -> u64 {
        use std::hash::Hasher;
        let mut h = std::collections::hash_map::DefaultHasher::new();
        assert!(m.hash_visible(v, &mut h));
        h.finish()
    }

    #[test]
    fn repeats_are_masked_and_symbols_do_not_tell_visible_parts_apart() {
        let m = two_view_model(Repeat::SameValue);
        let start = Visible::at(1);
        let low = m.advance(&start, &Act::Observe(0), &Obs::Symbol(0));
        let high = m.advance(&start, &Act::Observe(0), &Obs::Symbol(3));
        assert!(!m.is_available(&RecState { class: 0, visible: low.clone() }, &Act::Observe(0)));
        assert!(m.is_available(&RecState { class: 0, visible: start.clone() }, &Act::Observe(0)));
        assert!(low != high && m.equivalent_visible(&low, &high));
        assert!(!m.equivalent_visible(&low, &start));
        assert_eq!(hash_of(&m, &low), hash_of(&m, &high));
        // Different posteriors, one planning situation.
        assert!(m.posterior(&low)[1] < 0.5 && m.posterior(&high)[1] > 0.5);
        // With the MAP label the symbols decide the label: no equivalence, and they are hashed.
        let map = two_view_model(Repeat::SameValue).with_map_label();
        assert!(!map.equivalent_visible(&low, &high));
        assert_ne!(hash_of(&map, &low), hash_of(&map, &high));
    }

    #[test]
    fn the_map_label_is_the_posteriors_most_likely_class() {
        let m = two_view_model(Repeat::SameValue).with_map_label();
        assert_eq!(m.actions().iter().filter(|a| matches!(a, Act::Classify(_) | Act::ClassifyMap)).count(), 1);
        let high = m.advance(&Visible::at(1), &Act::Observe(0), &Obs::Symbol(3));
        assert_eq!(m.map_label(&high), 1);
        assert_eq!(m.expected_reward(&high, 1, &Act::ClassifyMap), Some(10.0));
        assert_eq!(m.expected_reward(&high, 0, &Act::ClassifyMap), Some(0.0));
        let mut rng = pomdp_core::rng::stream(3, 0);
        let step = m.step(&RecState { class: 1, visible: high.clone() }, &Act::ClassifyMap, &mut rng);
        assert!(step.terminal && step.reward == 10.0 && step.next.visible.label == Some(1));
    }

    /// V_t(v, b) by the belief tree, without memo or equivalence: what the oracle must match.
    fn brute_force(m: &RecognitionModel, v: &Visible, b: &[f64], t: usize) -> f64 {
        if t == 0 || v.label.is_some() {
            return 0.0;
        }
        let mut best = f64::NEG_INFINITY;
        for a in m.actions() {
            if !m.is_available(&m.compose(v, 0), a) {
                continue;
            }
            let mut value: f64 = (0..b.len()).map(|h| b[h] * m.expected_reward(v, h, a).unwrap()).sum();
            let mut rows: Vec<Vec<(Obs, f64)>> = vec![Vec::new(); b.len()];
            for (h, row) in rows.iter_mut().enumerate() {
                assert!(m.observation_distribution(v, a, h, row));
            }
            let mut seen: Vec<Obs> = Vec::new();
            for row in &rows {
                for (o, _) in row {
                    if !seen.contains(o) {
                        seen.push(*o);
                    }
                }
            }
            for o in seen {
                let joint: Vec<f64> =
                    (0..b.len()).map(|h| b[h] * rows[h].iter().find(|e| e.0 == o).map_or(0.0, |e| e.1)).collect();
                let p: f64 = joint.iter().sum();
                if p > 0.0 {
                    let next: Vec<f64> = joint.iter().map(|x| x / p).collect();
                    value += p * brute_force(m, &m.next_visible(v, a, &o), &next, t - 1);
                }
            }
            best = best.max(value);
        }
        best
    }

    #[test]
    fn the_oracle_with_the_equivalence_matches_the_belief_tree() {
        for repeat in [Repeat::SameValue, Repeat::FreshDraw] {
            let m = two_view_model(repeat);
            for t in 1..=4 {
                let v = Visible::at(0);
                let exact = mcvi_solver::oracle::Oracle::new(&m).horizon(t).solve(&v, &[0.5, 0.5]).unwrap();
                let tree = brute_force(&m, &v, &[0.5, 0.5], t);
                assert!((exact.value - tree).abs() < 1e-9, "{repeat:?} t = {t}: {} vs {tree}", exact.value);
                let map = m.clone().with_map_label();
                assert!((brute_force(&map, &v, &[0.5, 0.5], t) - tree).abs() < 1e-9, "the MAP label loses nothing");
                let on_map = mcvi_solver::oracle::Oracle::new(&map).horizon(t).solve(&v, &[0.5, 0.5]).unwrap();
                assert!((on_map.value - tree).abs() < 1e-9, "{repeat:?} t = {t}: {} vs {tree}", on_map.value);
            }
        }
    }
}
