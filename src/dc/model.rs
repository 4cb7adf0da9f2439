//! The POMDP-DC planning model: actions, observations, the visible part, the margin reward of eq.
//! (10) and the observation model.

use super::*;
use crate::common::*;
use crate::{Error, Result};
use datasets::{Dataset, Instance};
use discriminative::{DiscObs, argmax, margin_reward};
use pomdp_core::{Generative, MixedObservable, Step, sample_dense};
use rand::Rng;
use smallvec::SmallVec;
use std::collections::BTreeMap;
use std::sync::Arc;

/// An action of the POMDP-DC.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DcAct {
    /// Acquire the channels of group `g` (a meta-observation when the group has several).
    Observe(usize),
    /// Stop and recognise by the fused scores (eq. (8) or (9)).
    Classify,
}

/// An observation of the POMDP-DC.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DcObs {
    /// The observation of an observe action: the index of the tuple of its channels' symbols
    /// (row-major, channels in increasing order), or for a meta-observation of
    /// [`MetaSymbols::JointClassifier`] its joint classifier's symbol.
    Tuple(u32),
    /// The dummy observation o_d of the classify action.
    Nothing,
}

/// The readings kept in the visible part, inline (states are cloned at every simulated step).
pub type DcSeen = SmallVec<[(u16, u16); 8]>;

/// The visible part of a POMDP-DC state.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DcVisible {
    /// `(channel, symbol)` of the channels read, sorted by channel. The channels of a
    /// meta-observation of [`MetaSymbols::JointClassifier`] each keep its joint symbol.
    pub seen: DcSeen,
    /// The observe actions taken (their group indices), in order.
    pub taken: SmallVec<[u16; 8]>,
    /// The label recognised, once classified.
    pub label: Option<usize>,
}

impl DcVisible {
    /// The symbol read on channel `k`, if any.
    pub fn symbol(&self, k: usize) -> Option<u16> {
        self.seen.binary_search_by_key(&(k as u16), |e| e.0).ok().map(|i| self.seen[i].1)
    }

    pub(crate) fn record(&mut self, k: usize, o: u16) {
        if let Err(i) = self.seen.binary_search_by_key(&(k as u16), |e| e.0) {
            self.seen.insert(i, (k as u16, o));
        }
    }
}

/// A state of the POMDP-DC: the hidden class and the visible part.
#[derive(Debug, Clone, PartialEq)]
pub struct DcState {
    /// The hidden class X.
    pub class: usize,
    /// The visible part.
    pub visible: DcVisible,
}

/// The reward of the classify action.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DcReward {
    /// The margin reward of eq. (10) with minimum required margin `delta`.
    Margin {
        /// δ > 0 (the paper's 0.8).
        delta: f64,
    },
    /// `reward` (r_c) for a correct decision, 0 otherwise: the conventional POMDP's reward.
    Correct {
        /// r_c > 0.
        reward: f64,
    },
}

impl DcReward {
    /// The paper's default: the margin reward with δ = 0.8.
    pub const PAPER: DcReward = DcReward::Margin { delta: 0.8 };

    /// The most a classify action can earn (δ or r_c): an upper bound on any state's value.
    pub fn max(&self) -> f64 {
        match *self {
            DcReward::Margin { delta } => delta,
            DcReward::Correct { reward } => reward,
        }
    }

    pub(crate) fn check(&self) -> Result<()> {
        let v = self.max();
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(Error::setting("reward", format!("{self:?}"), "delta / r_c must be positive and finite"))
        }
    }

    /// The reward of recognising with `scores` when the class is `class`.
    pub fn of(&self, scores: &[f64], class: usize) -> f64 {
        match *self {
            // Scores are finite and there are at least two classes (checked when the model is built).
            DcReward::Margin { delta } => margin_reward(scores, class, delta).unwrap_or(0.0),
            DcReward::Correct { reward } => {
                if argmax(scores) == class {
                    reward
                } else {
                    0.0
                }
            }
        }
    }
}

/// The observation model of a POMDP-DC.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ObservationKind {
    /// Smoothed histograms of the symbols per class and channel (additive `smoothing`); a
    /// meta-observation's joint histogram is shrunk towards the product of its channels' histograms
    /// with `shrinkage` pseudo-counts: `p(t | c) = (n_c(t) + β Π_k p_k(o_k | c)) / (n_c + β)`.
    Histogram {
        /// Additive smoothing α of the channel histograms.
        smoothing: f64,
        /// Pseudo-counts β of the product prior of joint histograms.
        shrinkage: f64,
    },
    /// DiscObs: `p(t | c) ∝ exp(s_c(r_t) / temperature)` with the group's joint classifier when it has
    /// one, else the product of its channels' DiscObs.
    DiscObs {
        /// The temperature (1 is the paper's model).
        temperature: f64,
    },
}

impl ObservationKind {
    /// Histograms with α = 0.1 and β = 20.
    pub const HISTOGRAM: ObservationKind = ObservationKind::Histogram { smoothing: 0.1, shrinkage: 20.0 };
}

/// The POMDP-DC (see the module documentation).
#[derive(Debug, Clone)]
pub struct DcModel {
    pub(crate) sys: Arc<DcSystem>,
    pub(crate) groups: Vec<Vec<usize>>,
    pub(crate) actions: Vec<DcAct>,
    /// Per observe action: `[class][tuple]`.
    pub(crate) obs: Vec<Vec<f64>>,
    pub(crate) tuples: Vec<usize>,
    /// Per observe action: `[class][rank]`, the tuples in decreasing probability under the class.
    pub(crate) by_probability: Vec<Vec<u32>>,
    /// Per observe action: `[class]`, the entropy of `p(. | class)`.
    pub(crate) row_entropy: Vec<Vec<f64>>,
    pub(crate) reward: DcReward,
    pub(crate) prior: Vec<f64>,
    pub(crate) min_readings: usize,
    pub(crate) kind: ObservationKind,
    pub(crate) meta: MetaSymbols,
}

impl DcModel {
    /// A model with one observe action per group (sorted channel indices) and a classify action.
    /// Histograms are counted on the samples of `train` (single channels) and on `train_instances`
    /// (meta-observations). The class prior is uniform, as in the paper's instance assembly.
    ///
    /// # Errors
    /// [`Error::InvalidInput`] for no group, an empty group or one naming an unknown channel, a
    /// group with too many tuples, a meta-observation whose score the fusion rule cannot compute,
    /// or fewer than two classes; [`Error::InvalidSetting`] for a bad reward or observation
    /// setting; the classifiers' errors.
    pub fn new(
        sys: Arc<DcSystem>,
        data: &Dataset,
        train: &[usize],
        train_instances: &[Instance],
        groups: Vec<Vec<usize>>,
        kind: ObservationKind,
        reward: DcReward,
    ) -> Result<Self> {
        reward.check()?;
        let nc = sys.n_classes;
        if nc < 2 {
            return Err(Error::input("classes", "recognition needs at least two classes"));
        }
        let sorted = checked_groups(&sys, groups)?;
        let tables = ObservationTables { sys: &sys, data, kind };
        // Channel histograms (or DiscObs rows) first: meta-observations are built from them.
        let mut per_channel: BTreeMap<usize, Vec<f64>> = BTreeMap::new();
        for &k in sorted.iter().flatten() {
            if let std::collections::btree_map::Entry::Vacant(e) = per_channel.entry(k) {
                e.insert(tables.channel(k, train)?);
            }
        }
        let mut obs = Vec::with_capacity(sorted.len());
        let mut tuples = Vec::with_capacity(sorted.len());
        for g in &sorted {
            tuples.push(sys.levels(g).iter().product());
            obs.push(if g.len() == 1 {
                per_channel[&g[0]].clone()
            } else {
                tables.meta(g, &per_channel, train_instances)?
            });
        }
        let mut actions: Vec<DcAct> = (0..sorted.len()).map(DcAct::Observe).collect();
        actions.push(DcAct::Classify);
        let mut model = DcModel {
            sys,
            groups: sorted,
            actions,
            obs,
            tuples,
            by_probability: Vec::new(),
            row_entropy: Vec::new(),
            reward,
            prior: vec![1.0 / nc as f64; nc],
            min_readings: 0,
            kind,
            meta: MetaSymbols::Tuple,
        };
        model.rank_tables();
        Ok(model)
    }

    /// The per-class rankings and entropies of the observation tables.
    fn rank_tables(&mut self) {
        self.by_probability = self.obs.iter().zip(&self.tuples).map(|(table, &t)| ranked_tuples(table, t)).collect();
        self.row_entropy =
            self.obs.iter().zip(&self.tuples).map(|(table, &t)| table.chunks(t).map(entropy).collect()).collect();
    }

    /// The model whose meta-observations are observed as `meta` says: with
    /// [`MetaSymbols::JointClassifier`] the observation of a group of several channels is its joint
    /// classifier's symbol, and its table `P(symbol | class)` is counted on the cross-fitted symbols
    /// of the training instances (smoothed as the channels' histograms), or DiscObs of the joint
    /// classifier on the symbols' representatives. Single-channel actions are unchanged.
    ///
    /// # Errors
    /// [`Error::InvalidSetting`] for [`MetaSymbols::Tuple`] on a model of other symbols, or if the
    /// system's fusion is not [`Fusion::PerAction`] or a meta-observation's group has no
    /// joint-classifier symbols ([`SystemParams::joint_symbol_bins`]).
    pub fn with_meta_symbols(mut self, meta: MetaSymbols) -> Result<Self> {
        if meta == self.meta {
            return Ok(self);
        }
        if meta == MetaSymbols::Tuple {
            return Err(Error::setting("meta_symbols", format!("{meta:?}"), "tuple symbols are those of DcModel::new"));
        }
        self.sys.check_meta(&self.groups, meta)?;
        for (a, g) in self.groups.iter().enumerate() {
            if g.len() > 1 {
                self.tuples[a] = self.sys.observations(g, meta);
                self.obs[a] = joint_symbol_table(&self.sys, g, self.kind)?;
            }
        }
        self.meta = meta;
        self.rank_tables();
        Ok(self)
    }

    /// What the meta-observations' symbols are ([`DcModel::with_meta_symbols`]).
    pub fn meta_symbols(&self) -> MetaSymbols {
        self.meta
    }

    /// The model in which classify is offered only once at least `n` channels were read (or every
    /// channel was): the experiments' "recognise from n actively selected views", where the policy
    /// chooses which views but not how many. With the observation budget at least `n` and a
    /// single-channel action for every channel, some action is always available.
    ///
    /// # Errors
    /// [`Error::InvalidSetting`] if `n` exceeds the number of channels.
    pub fn with_min_readings(mut self, n: usize) -> Result<Self> {
        let k = self.sys.channels.len();
        if n > k {
            return Err(Error::setting("min_readings", n, format!("more readings than the model's {k} channels")));
        }
        self.min_readings = n;
        Ok(self)
    }

    /// The fewest channels read before classify is offered ([`DcModel::with_min_readings`]).
    pub fn min_readings(&self) -> usize {
        self.min_readings
    }

    /// The classifiers.
    pub fn system(&self) -> &Arc<DcSystem> {
        &self.sys
    }
    /// The channel groups of the observe actions.
    pub fn groups(&self) -> &[Vec<usize>] {
        &self.groups
    }
    /// The reward.
    pub fn reward(&self) -> DcReward {
        self.reward
    }
    /// `p(. | class)` over the tuples of observe action `a`.
    pub fn observation_row(&self, a: usize, class: usize) -> &[f64] {
        &self.obs[a][class * self.tuples[a]..(class + 1) * self.tuples[a]]
    }

    /// The fused scores the planning model assigns to a visible part.
    pub fn scores(&self, v: &DcVisible) -> Vec<f64> {
        self.sys.table_scores(&v.seen, v.taken.iter().map(|&a| self.groups[a as usize].as_slice()), self.meta)
    }

    /// The reward of the classify action from visible part `v` when the class is `class`: eq. (10)
    /// (or r_c for a correct decision) on the expected fused scores of the real vectors given the
    /// symbols read and the class ([`DcSystem::expected_scores`]).
    pub fn classify_reward(&self, v: &DcVisible, class: usize) -> f64 {
        let mut s: SmallVec<[f64; 16]> = SmallVec::from_elem(0.0, self.sys.n_classes);
        let taken = v.taken.iter().map(|&a| self.groups[a as usize].as_slice());
        self.sys.fused_into(&v.seen, taken, Some(class), self.meta, &mut s);
        self.reward.of(&s, class)
    }

    /// Whether observe action `a` would read a channel read before.
    pub fn is_repeat(&self, v: &DcVisible, a: usize) -> bool {
        self.groups[a].iter().any(|&k| v.symbol(k).is_some())
    }

    /// The observation of group `a` read in `v` (the tuple index of its symbols, or its joint
    /// symbol), if every channel of it was read.
    pub(crate) fn tuple_read(&self, v: &DcVisible, a: usize) -> Option<usize> {
        self.sys.group_observation(&self.groups[a], &v.seen, self.meta)
    }

    /// The expected information gain about the class of observe action `a` under class belief `b`
    /// (Denzler and Brown's criterion \[5\] on this model's observation distributions):
    /// `H(Σ_c b(c) p(. | a, c)) - Σ_c b(c) H(p(. | a, c))`, in nats.
    pub fn information_gain(&self, b: &[f64], a: usize) -> f64 {
        let t = self.tuples[a];
        let mut mix = vec![0.0; t];
        let mut conditional = 0.0;
        for (c, &p) in b.iter().enumerate() {
            if p <= 0.0 {
                continue;
            }
            conditional += p * self.row_entropy[a][c];
            mix.iter_mut().zip(self.observation_row(a, c)).for_each(|(m, &q)| *m += p * q);
        }
        (entropy(&mix) - conditional).max(0.0)
    }

    /// The exact class posterior at visible part `v`: the uniform prior times the likelihood of the
    /// tuple each observe action taken returned. A visible part the model gives probability zero
    /// (which no episode of it reaches) returns the prior.
    pub fn posterior(&self, v: &DcVisible) -> Vec<f64> {
        let mut b = self.prior.clone();
        for &a in &v.taken {
            let a = a as usize;
            if let Some(t) = self.tuple_read(v, a) {
                b.iter_mut().enumerate().for_each(|(c, p)| *p *= self.observation_row(a, c)[t]);
            }
        }
        let z: f64 = b.iter().sum();
        if z > 0.0 && z.is_finite() {
            b.iter_mut().for_each(|p| *p /= z);
            b
        } else {
            self.prior.clone()
        }
    }

    /// The expected classify reward after observe action `a` from visible part `v` with class
    /// belief `b`: `Σ_c b(c) Σ_t p(t | a, c) R(v ⊕ (a, t), c)`, visiting per class the tuples in
    /// decreasing probability until `mass` of it is covered, and skipping classes of belief below
    /// [`LOOKAHEAD_SKIP`] (with `mass = 1` the error is below `C · LOOKAHEAD_SKIP · δ`).
    ///
    /// ```
    /// # use activerec::experiments::{DcData, singles, svm};
    /// # use activerec::dc::{DcModel, DcReward, DcVisible, Fusion, ObservationKind};
    /// # use activerec::common::Stream;
    /// # use activerec::experiments::RunParams;
    /// # use datasets::synthetic::{self, VehicleParams};
    /// # use rand::SeedableRng;
    /// # let cfg = VehicleParams { n_classes: 3, n_views: 3, dim: 8, samples_per_cell: 12, ..VehicleParams::mstar_like() };
    /// # let raw = synthetic::vehicles(&cfg.check()?, &mut rand::rngs::StdRng::seed_from_u64(1))?;
    /// # let opts = RunParams { test_instances: 20, tuning_instances: 20, ..RunParams::quick() }.check()?;
    /// # let d = DcData::prepare(&raw, "tiny", 3, 0.5, true, &opts, Stream::DcPrepare(0))?;
    /// let sys = d.system(svm(), Fusion::Sum, Vec::new(), &opts, Stream::DcSystem(1))?;
    /// let m = DcModel::new(sys, &d.data, &d.train, &d.train_instances, singles(3), ObservationKind::HISTOGRAM, DcReward::PAPER)?;
    /// use activerec::dc::{DcAct, DcObs};
    /// let v = DcVisible::default();
    /// let b = m.posterior(&v);
    /// // With the whole mass it is the expectation over every tuple of view 0.
    /// let mut exact = 0.0;
    /// for c in 0..3 {
    ///     for (t, &p) in m.observation_row(0, c).iter().enumerate() {
    ///         let next = m.advance(&v, &DcAct::Observe(0), &DcObs::Tuple(t as u32));
    ///         exact += b[c] * p * m.classify_reward(&next, c);
    ///     }
    /// }
    /// assert!((m.lookahead(&v, &b, 0, 1.0) - exact).abs() < 1e-9);
    /// # Ok::<(), activerec::Error>(())
    /// ```
    pub fn lookahead(&self, v: &DcVisible, b: &[f64], a: usize, mass: f64) -> f64 {
        let t_count = self.tuples[a];
        let mut total = 0.0;
        for (c, &p) in b.iter().enumerate() {
            if p < LOOKAHEAD_SKIP {
                continue;
            }
            let row = self.observation_row(a, c);
            let mut covered = 0.0;
            let mut sum = 0.0;
            for &t in &self.by_probability[a][c * t_count..(c + 1) * t_count] {
                if covered >= mass {
                    break;
                }
                let q = row[t as usize];
                covered += q;
                let next = self.advance(v, &DcAct::Observe(a), &DcObs::Tuple(t));
                sum += q * self.classify_reward(&next, c);
            }
            total += p * sum;
        }
        total
    }

    /// The visible part after `action` produced `observation` (shared by `step` and
    /// `next_visible`, so the two cannot disagree).
    pub fn advance(&self, v: &DcVisible, action: &DcAct, observation: &DcObs) -> DcVisible {
        let mut next = v.clone();
        match (*action, *observation) {
            (DcAct::Observe(a), DcObs::Tuple(t)) if !self.is_repeat(v, a) => {
                match self.groups[a][..] {
                    [k] => next.record(k, t as u16),
                    ref group if self.meta == MetaSymbols::JointClassifier => {
                        group.iter().for_each(|&k| next.record(k, t as u16));
                    }
                    ref group => {
                        let levels = self.sys.levels(group);
                        for (&k, &o) in group.iter().zip(&tuple_symbols(&levels, t as usize)) {
                            next.record(k, o);
                        }
                    }
                }
                next.taken.push(a as u16);
            }
            (DcAct::Classify, _) => next.label = Some(argmax(&self.scores(v))),
            _ => {}
        }
        next
    }
}

/// The observe actions' groups, sorted and checked against the system.
fn checked_groups(sys: &DcSystem, groups: Vec<Vec<usize>>) -> Result<Vec<Vec<usize>>> {
    if groups.is_empty() {
        return Err(Error::input("groups", "a POMDP-DC needs at least one observe action"));
    }
    let mut sorted = Vec::with_capacity(groups.len());
    for mut g in groups {
        g.sort_unstable();
        g.dedup();
        if g.is_empty() || g.iter().any(|&k| k >= sys.channels.len()) {
            return Err(Error::input("groups", format!("{g:?} names no channel or an unknown one")));
        }
        if sys.fusion == Fusion::PerAction && g.len() > 1 && sys.joint_scorer(&g).is_none() {
            return Err(Error::input("groups", format!("{g:?} has no joint classifier for PerAction fusion")));
        }
        let t: usize = sys.levels(&g).iter().product();
        if t > MAX_TUPLES {
            return Err(Error::input("groups", format!("{g:?} has {t} tuples (at most {MAX_TUPLES})")));
        }
        sorted.push(g);
    }
    Ok(sorted)
}

/// Per class, the tuples of a `[class][tuple]` table in decreasing probability (ties by index).
fn ranked_tuples(table: &[f64], t: usize) -> Vec<u32> {
    let mut ranks = Vec::with_capacity(table.len());
    for row in table.chunks(t) {
        let mut order: Vec<u32> = (0..t as u32).collect();
        order.sort_by(|&x, &y| row[y as usize].total_cmp(&row[x as usize]).then(x.cmp(&y)));
        ranks.extend(order);
    }
    ranks
}

/// The smoothed histogram `[class][symbol]` of `(class, symbol)` pairs over `levels` symbols:
/// `p(o | c) = (n_c(o) + α) / (n_c + α · levels)` (a channel's table, and a joint-classifier
/// symbol's).
///
/// # Errors
/// [`Error::InvalidSetting`] for a smoothing α that is not positive and finite;
/// [`Error::InvalidInput`] for a pair out of range.
pub(crate) fn smoothed_histogram(pairs: &[(usize, u16)], nc: usize, levels: usize, smoothing: f64) -> Result<Vec<f64>> {
    if !(smoothing.is_finite() && smoothing > 0.0) {
        return Err(Error::setting("smoothing", smoothing, "must be positive and finite"));
    }
    let mut counts = vec![0.0; nc * levels];
    for &(c, o) in pairs {
        if c >= nc || o as usize >= levels {
            return Err(Error::input("symbols", format!("class {c}, symbol {o} of {nc} classes, {levels} symbols")));
        }
        counts[c * levels + o as usize] += 1.0;
    }
    for row in counts.chunks_mut(levels) {
        let n: f64 = row.iter().sum();
        row.iter_mut().for_each(|v| *v = (*v + smoothing) / (n + smoothing * levels as f64));
    }
    Ok(counts)
}

/// DiscObs `[class][symbol]` of a classifier on the representatives of its symbols.
fn disc_obs(
    scorer: &(dyn discriminative::Scorer + Send + Sync),
    reps: &[Vec<f64>],
    temperature: f64,
) -> Result<Vec<f64>> {
    let flat: Vec<f64> = reps.iter().flatten().copied().collect();
    Ok(DiscObs::from_scorer(scorer, &flat, temperature)?.table().to_vec())
}

/// The table `[class][symbol]` of a meta-observation of [`MetaSymbols::JointClassifier`]: the
/// smoothed histogram of the cross-fitted joint symbols of the training instances, or DiscObs of the
/// joint classifier on the symbols' representatives.
fn joint_symbol_table(sys: &DcSystem, g: &[usize], kind: ObservationKind) -> Result<Vec<f64>> {
    let js = sys.joint_symbols_of(g).ok_or_else(|| {
        Error::setting(
            "meta_symbols",
            format!("{:?}", MetaSymbols::JointClassifier),
            format!("{g:?} has no joint-classifier symbols"),
        )
    })?;
    let (pairs, levels, reps) = (&js.train, js.symbolizer.levels(), &js.reps);
    match kind {
        ObservationKind::Histogram { smoothing, .. } => smoothed_histogram(pairs, sys.n_classes, levels, smoothing),
        ObservationKind::DiscObs { temperature } => {
            let scorer =
                sys.joint_scorer(g).ok_or_else(|| Error::input("groups", format!("{g:?} has no joint classifier")))?;
            disc_obs(scorer.as_ref(), reps, temperature)
        }
    }
}

/// The observation tables of [`DcModel::new`], `[class][tuple]`.
struct ObservationTables<'a> {
    sys: &'a DcSystem,
    data: &'a Dataset,
    kind: ObservationKind,
}

impl ObservationTables<'_> {
    /// The cross-fitted training symbol of channel `k` for `sample`, or the symbol of its vector.
    fn symbol(&self, k: usize, sample: usize) -> Result<u16> {
        match self.sys.train_symbol(k, sample) {
            Some(o) => Ok(o),
            None => self.sys.symbol(k, &self.sys.channels[k].read(self.data, sample)),
        }
    }

    /// The table of channel `k`: its smoothed histogram over the samples of `train`, or DiscObs.
    fn channel(&self, k: usize, train: &[usize]) -> Result<Vec<f64>> {
        let (sys, nc) = (self.sys, self.sys.n_classes);
        let l = sys.symbolizers[k].levels();
        match self.kind {
            ObservationKind::Histogram { smoothing, .. } => {
                let mut pairs = Vec::new();
                for &i in train {
                    let s = &self.data.samples()[i];
                    if s.view == sys.channels[k].view {
                        pairs.push((s.class, self.symbol(k, i)?));
                    }
                }
                smoothed_histogram(&pairs, nc, l, smoothing)
            }
            ObservationKind::DiscObs { temperature } => disc_obs(sys.single[k].as_ref(), &sys.reps[k], temperature),
        }
    }

    /// The table of meta-observation `g`: its joint histogram over `train_instances` shrunk towards
    /// the product of the channels' tables, or DiscObs of its joint classifier (the product without).
    fn meta(
        &self,
        g: &[usize],
        per_channel: &BTreeMap<usize, Vec<f64>>,
        train_instances: &[Instance],
    ) -> Result<Vec<f64>> {
        let (sys, nc) = (self.sys, self.sys.n_classes);
        let levels = sys.levels(g);
        let t: usize = levels.iter().product();
        let product = |c: usize, ti: usize| -> f64 {
            g.iter()
                .zip(&tuple_symbols(&levels, ti))
                .map(|(&k, &o)| per_channel[&k][c * sys.symbolizers[k].levels() + o as usize])
                .product()
        };
        match self.kind {
            ObservationKind::Histogram { shrinkage, .. } => {
                if !(shrinkage.is_finite() && shrinkage > 0.0) {
                    return Err(Error::setting("shrinkage", shrinkage, "must be positive and finite"));
                }
                let mut counts = vec![0.0; nc * t];
                let mut n = vec![0.0; nc];
                for inst in train_instances {
                    let syms: SmallVec<[u16; 4]> =
                        g.iter().map(|&k| self.symbol(k, inst.samples[sys.channels[k].view])).collect::<Result<_>>()?;
                    counts[inst.class * t + tuple_index(&levels, &syms)] += 1.0;
                    n[inst.class] += 1.0;
                }
                for c in 0..nc {
                    for ti in 0..t {
                        let v = &mut counts[c * t + ti];
                        *v = (*v + shrinkage * product(c, ti)) / (n[c] + shrinkage);
                    }
                }
                Ok(counts)
            }
            ObservationKind::DiscObs { temperature } => match sys.joint_scorer(g) {
                Some(scorer) => {
                    let mut flat = Vec::new();
                    for ti in 0..t {
                        for (&k, &o) in g.iter().zip(&tuple_symbols(&levels, ti)) {
                            flat.extend_from_slice(&sys.reps[k][o as usize]);
                        }
                    }
                    Ok(DiscObs::from_scorer(scorer.as_ref(), &flat, temperature)?.table().to_vec())
                }
                None => Ok((0..nc * t).map(|i| product(i / t, i % t)).collect()),
            },
        }
    }
}

crate::common::recognition_pomdp! {
    DcModel { State = DcState, Action = DcAct, Observation = DcObs }
    /// An observe action reading a channel read before is not offered, nor classify before
    /// [`DcModel::min_readings`] channels were read.
    fn is_available(&self, s: &DcState, a: &DcAct) -> bool {
        let read = s.visible.seen.len();
        match a {
            DcAct::Observe(g) => !self.is_repeat(&s.visible, *g),
            DcAct::Classify => read >= self.min_readings || read == self.sys.channels.len(),
        }
    }
}

impl Generative for DcModel {
    fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> DcState {
        DcState { class: sample_dense(&self.prior, 1.0, rng), visible: DcVisible::default() }
    }

    fn step<R: Rng + ?Sized>(&self, s: &DcState, a: &DcAct, rng: &mut R) -> Step<DcState, DcObs> {
        let v = &s.visible;
        let (observation, reward) = match *a {
            DcAct::Observe(g) => {
                let t = if self.is_repeat(v, g) {
                    self.tuple_read(v, g).unwrap_or(0)
                } else {
                    sample_dense(self.observation_row(g, s.class), 1.0, rng)
                };
                (DcObs::Tuple(t as u32), 0.0)
            }
            DcAct::Classify => (DcObs::Nothing, self.classify_reward(v, s.class)),
        };
        let visible = self.advance(v, a, &observation);
        let terminal = visible.label.is_some();
        Step { next: DcState { class: s.class, visible }, observation, reward, terminal }
    }
}

impl MixedObservable for DcModel {
    type Visible = DcVisible;

    fn hidden_count(&self) -> usize {
        self.sys.n_classes
    }
    fn visible(&self, s: &DcState) -> DcVisible {
        s.visible.clone()
    }
    fn hidden(&self, s: &DcState) -> usize {
        s.class
    }
    fn compose(&self, v: &DcVisible, h: usize) -> DcState {
        DcState { class: h, visible: v.clone() }
    }
    fn initial_visible(&self, _: Option<&DcObs>) -> DcVisible {
        DcVisible::default()
    }
    fn initial_hidden(&self, _: &DcVisible) -> Vec<f64> {
        self.prior.clone()
    }
    fn next_visible(&self, v: &DcVisible, a: &DcAct, o: &DcObs) -> DcVisible {
        self.advance(v, a, o)
    }
    fn hidden_likelihood(&self, v: &DcVisible, a: &DcAct, h: usize, o: &DcObs) -> f64 {
        match (a, o) {
            (DcAct::Observe(g), DcObs::Tuple(t)) => {
                if self.is_repeat(v, *g) {
                    let stored = self.tuple_read(v, *g).unwrap_or(0);
                    return f64::from(u8::from(stored == *t as usize));
                }
                self.observation_row(*g, h).get(*t as usize).copied().unwrap_or(0.0)
            }
            (DcAct::Classify, DcObs::Nothing) => 1.0,
            _ => 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dc::system::tests::{shared_nuisance, shared_nuisance_with};

    /// The model of [`shared_nuisance`] with both channels and their meta-observation (action 2).
    fn nuisance_model(kind: ObservationKind) -> DcModel {
        let (data, train, instances, sys) = shared_nuisance();
        DcModel::new(sys, &data, &train, &instances, vec![vec![0], vec![1], vec![0, 1]], kind, DcReward::PAPER).unwrap()
    }

    /// `Σ_o max_c p(o | c) / C`: the accuracy of recognising from the one observation alone.
    fn bayes_accuracy(m: &DcModel, a: usize) -> f64 {
        let rows: Vec<&[f64]> = (0..2).map(|c| m.observation_row(a, c)).collect();
        (0..rows[0].len()).map(|o| rows[0][o].max(rows[1][o])).sum::<f64>() / 2.0
    }

    #[test]
    fn joint_symbol_tables_are_distributions() {
        for kind in [ObservationKind::HISTOGRAM, ObservationKind::DiscObs { temperature: 1.0 }] {
            let m = nuisance_model(kind).with_meta_symbols(MetaSymbols::JointClassifier).unwrap();
            assert_eq!(m.meta_symbols(), MetaSymbols::JointClassifier);
            assert_eq!(m.tuples, vec![4, 4, 4]);
            for c in 0..2 {
                let row = m.observation_row(2, c);
                assert_eq!(row.len(), 4);
                assert!(row.iter().all(|&p| p > 0.0 && p < 1.0), "{row:?}");
                assert!((row.iter().sum::<f64>() - 1.0).abs() < 1e-12, "{row:?}");
            }
        }
    }

    #[test]
    fn the_joint_classifier_symbol_carries_what_the_tuple_does_not() {
        let tuple = nuisance_model(ObservationKind::HISTOGRAM);
        let joint = tuple.clone().with_meta_symbols(MetaSymbols::JointClassifier).unwrap();
        let (t, j) = (bayes_accuracy(&tuple, 2), bayes_accuracy(&joint, 2));
        assert!(j > 0.95 && t < 0.8, "joint {j}, tuple {t}");
        let uniform = [0.5, 0.5];
        let (gt, gj) = (tuple.information_gain(&uniform, 2), joint.information_gain(&uniform, 2));
        assert!(gj > gt + 0.2, "joint {gj} nats, tuple {gt} nats");
        // The single channels are untouched.
        for a in 0..2 {
            assert_eq!(tuple.observation_row(a, 1), joint.observation_row(a, 1));
        }
        // Reading the pair with its joint symbol: the planning model's expected margin of the true
        // class is positive for the symbols each class mostly produces.
        for c in 0..2 {
            let o = (0..4).max_by(|&x, &y| joint.observation_row(2, c)[x].total_cmp(&joint.observation_row(2, c)[y]));
            let v = joint.advance(&DcVisible::default(), &DcAct::Observe(2), &DcObs::Tuple(o.unwrap() as u32));
            assert_eq!(v.seen.len(), 2);
            assert_eq!(joint.tuple_read(&v, 2), o);
            assert!(joint.classify_reward(&v, c) > 0.0);
            assert_eq!(joint.posterior(&v).iter().cloned().fold(0.0, f64::max), joint.posterior(&v)[c]);
        }
    }

    #[test]
    fn joint_symbols_need_per_action_fusion_and_fitted_symbols() {
        for (fusion, bins) in [(Fusion::Pairs, Some(2)), (Fusion::PerAction, None)] {
            let (data, train, instances, sys) = shared_nuisance_with(fusion, bins);
            let m = DcModel::new(
                sys,
                &data,
                &train,
                &instances,
                vec![vec![0], vec![0, 1]],
                ObservationKind::HISTOGRAM,
                DcReward::PAPER,
            )
            .unwrap();
            assert!(m.with_meta_symbols(MetaSymbols::JointClassifier).is_err());
        }
        let m = nuisance_model(ObservationKind::HISTOGRAM).with_meta_symbols(MetaSymbols::JointClassifier).unwrap();
        assert!(m.with_meta_symbols(MetaSymbols::Tuple).is_err());
    }
}
