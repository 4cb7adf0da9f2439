//! The fitted classifier system of the POMDP-DC: channel and joint classifiers, symbolizers,
//! representatives and the fusion of eqs. (8)-(9).

use super::*;
use crate::{Error, Result};
use datasets::quantize::Quantizer;
use datasets::{Dataset, Instance};
use discriminative::{LinearModel, Scorer, argmax};
use rand::Rng;
use smallvec::SmallVec;
use std::collections::BTreeMap;
use std::fmt;
use std::sync::Arc;

/// The margin of the winning class over the runner-up.
pub(super) fn top_margin(s: &[f64]) -> f64 {
    let top = argmax(s);
    let second = s.iter().enumerate().filter(|&(c, _)| c != top).map(|(_, &v)| v).fold(f64::NEG_INFINITY, f64::max);
    if second.is_finite() { s[top] - second } else { 0.0 }
}

/// The fusion rule of the external classifiers (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fusion {
    /// Eq. (8): the sum of the channels' scores.
    Sum,
    /// Eq. (9) for each action's group of channels (its joint classifier), summed over actions.
    PerAction,
    /// The multi-view SVM: joint classifiers of every pair of channels read, summed.
    Pairs,
}

/// Settings of a [`DcSystem`].
#[derive(Debug, Clone, PartialEq)]
pub struct SystemParams {
    /// The classifier of each channel and joint group.
    pub scorer: ScorerKind,
    /// How channels are turned into symbols.
    pub symbols: SymbolSpec,
    /// The fusion rule.
    pub fusion: Fusion,
    /// Groups of channels (sorted channel indices, at least two) that get a joint classifier. With
    /// [`Fusion::Pairs`] every pair is added.
    pub joint_groups: Vec<Vec<usize>>,
    /// When set, every joint group also gets the symbols of [`MetaSymbols::JointClassifier`]: its
    /// joint classifier's decision and margin in this many equal-frequency bins, with cross-fitted
    /// statistics. `None` fits the tuple form only.
    pub joint_symbol_bins: Option<usize>,
}

/// What the observation of a meta-observation (an observe action of several channels) is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MetaSymbols {
    /// The tuple of its channels' own symbols (row-major index): the joint histogram of the tuple
    /// sees the channels' decisions only, not what their features say together.
    #[default]
    Tuple,
    /// The symbol of the group's joint classifier (trained on the concatenated features of its
    /// channels): its decision and quantized margin, `decision · B + margin bin`
    /// ([`SystemParams::joint_symbol_bins`] = B). Needs [`Fusion::PerAction`], whose score of the
    /// action is that classifier's (eq. (9)).
    JointClassifier,
}

/// The joint-classifier symbols of one joint group ([`MetaSymbols::JointClassifier`]): the same
/// statistics as a channel's, on the concatenated vectors of the training instances.
#[derive(Debug, Clone)]
pub(crate) struct JointSymbols {
    pub(crate) symbolizer: Symbolizer,
    /// `[symbol]` representative concatenated vectors.
    pub(crate) reps: Vec<Vec<f64>>,
    /// `[symbol][class]` scores of the representatives.
    pub(crate) table: Vec<f64>,
    /// `[symbol][true class][class]` expected cross-fitted scores.
    pub(crate) cond: Vec<f64>,
    /// `(class, cross-fitted symbol)` of every training instance.
    pub(crate) train: Vec<(usize, u16)>,
}

/// The external classifiers of a POMDP-DC and everything derived from them: per channel its
/// classifier, symbolizer, representatives and score table, and the joint classifiers of groups.
/// Fitted on training data only.
#[derive(Clone)]
pub struct DcSystem {
    pub(crate) n_classes: usize,
    pub(crate) channels: Vec<Channel>,
    pub(crate) fusion: Fusion,
    pub(crate) symbolizers: Vec<Symbolizer>,
    pub(crate) single: Vec<SharedScorer>,
    /// The joint groups (sorted channel indices) and their slot in the `joint*` vectors.
    pub(crate) joint_slot: BTreeMap<Vec<usize>, usize>,
    /// `[k * n + l]` for channels `k < l`: the slot of the pair's joint classifier, if any.
    pub(crate) pair_slot: Vec<Option<usize>>,
    /// Per joint slot: the classifier.
    pub(crate) joint: Vec<SharedScorer>,
    /// Per channel: `[symbol][class]` scores of the representatives.
    pub(crate) single_table: Vec<Vec<f64>>,
    /// Per joint slot: `[tuple][class]` scores of the concatenated representatives.
    pub(crate) joint_table: Vec<Vec<f64>>,
    /// Per channel: `[symbol]` representative vectors.
    pub(crate) reps: Vec<Vec<Vec<f64>>>,
    /// Per channel: the cross-fitted symbol of each training sample at its view.
    pub(crate) train_symbols: Vec<BTreeMap<usize, u16>>,
    /// Per channel: `[symbol][true class][class]` expected cross-fitted scores.
    pub(crate) cond_single: Vec<Vec<f64>>,
    /// Per joint slot: `[tuple][true class][class]` expected scores.
    pub(crate) cond_joint: Vec<Vec<f64>>,
    /// Per joint slot: its joint-classifier symbols, when [`SystemParams::joint_symbol_bins`] is set.
    pub(crate) joint_symbols: Vec<Option<JointSymbols>>,
}

/// Pseudo-counts shrinking the class-conditional expected scores towards the representatives'.
pub(crate) const SHRINK: f64 = 2.0;

/// Folds of the cross-fitted training symbols.
pub(crate) const FOLDS: usize = 5;

/// Folds of the cross-fitted joint-classifier symbols (at most [`FOLDS`]): a joint classifier is
/// trained on many more rows than a channel's, and three folds keep each fold's classifier on two
/// thirds of them at three fits per group.
pub(crate) const JOINT_FOLDS: usize = 3;

impl fmt::Debug for DcSystem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("DcSystem")
            .field("n_classes", &self.n_classes)
            .field("channels", &self.channels)
            .field("fusion", &self.fusion)
            .field("symbolizers", &self.symbolizers)
            .field("joint_groups", &self.joint_slot.keys().collect::<Vec<_>>())
            .finish()
    }
}

/// Naive Bayes over uniformly quantized features, as a [`Scorer`] (log-likelihood per class): the
/// likelihood tables are [`discriminative::NaiveBayes`]'s (eq. (7), additive smoothing), one per
/// feature (feature `f` is the table of the pair `(f, 0)`), over the symbols of a uniform quantizer
/// fitted to that feature.
#[derive(Debug, Clone, PartialEq)]
pub struct NbScorer {
    pub(crate) quantizers: Vec<Quantizer>,
    pub(crate) nb: discriminative::NaiveBayes,
}

impl NbScorer {
    /// Fit on row-major `rows` of dimension `dim` with labels.
    ///
    /// # Errors
    /// [`Error::InvalidInput`] for no rows; [`Error::Classifier`] for a bad smoothing or label, or
    /// labels of one class; quantizer errors.
    pub fn fit(rows: &[Vec<f64>], labels: &[usize], n_classes: usize, bits: u32, smoothing: f64) -> Result<Self> {
        let dim = rows.first().map(Vec::len).ok_or_else(|| Error::input("rows", "no training rows"))?;
        let mut quantizers = Vec::with_capacity(dim);
        let mut alphabets = Vec::with_capacity(dim);
        let mut samples = Vec::with_capacity(dim * rows.len());
        for f in 0..dim {
            let col: Vec<f64> = rows.iter().map(|r| r[f]).collect();
            let q = Quantizer::fit_uniform(&col, bits)?;
            let pair = discriminative::ViewSensor::new(f, 0);
            alphabets.push((pair, q.levels()));
            for (x, &class) in col.iter().zip(labels) {
                samples.push(discriminative::NbSample { pair, class, symbol: q.quantize(*x)? });
            }
            quantizers.push(q);
        }
        let nb = discriminative::NaiveBayes::fit(n_classes, &alphabets, &samples, smoothing)?;
        Ok(NbScorer { quantizers, nb })
    }
}

impl Scorer for NbScorer {
    fn n_classes(&self) -> usize {
        self.nb.n_classes()
    }
    fn dim(&self) -> usize {
        self.quantizers.len()
    }
    fn scores(&self, x: &[f64], out: &mut [f64]) -> discriminative::Result<()> {
        discriminative::check_score_args(self.quantizers.len(), self.nb.n_classes(), x, out)?;
        out.iter_mut().for_each(|v| *v = 0.0);
        for (f, (q, &v)) in self.quantizers.iter().zip(x).enumerate() {
            // Finite input was checked above, so quantizing cannot fail; the table exists by fit.
            let o = q.quantize(v).unwrap_or(0);
            let table = self.nb.table(discriminative::ViewSensor::new(f, 0))?;
            let l = table.n_symbols();
            let rows = table.log_likelihoods();
            for (c, s) in out.iter_mut().enumerate() {
                *s += rows[c * l + o];
            }
        }
        Ok(())
    }
}

pub(crate) fn fit_scorer<R: Rng + ?Sized>(
    kind: &ScorerKind,
    rows: &[Vec<f64>],
    labels: &[usize],
    n_classes: usize,
    rng: &mut R,
) -> Result<SharedScorer> {
    match kind {
        ScorerKind::Linear(params) => {
            let dim = rows.first().map(Vec::len).ok_or_else(|| Error::input("rows", "no training rows"))?;
            let flat: Vec<f64> = rows.iter().flatten().copied().collect();
            let data = discriminative::Dataset::new(flat, dim, labels.to_vec(), n_classes)?;
            Ok(Arc::new(LinearModel::fit(&data, params, rng)?))
        }
        ScorerKind::NaiveBayes { bits, smoothing } => {
            Ok(Arc::new(NbScorer::fit(rows, labels, n_classes, *bits, *smoothing)?))
        }
    }
}

/// Row-major index of a tuple of symbols with the given numbers of levels.
pub(crate) fn tuple_index(levels: &[usize], symbols: &[u16]) -> usize {
    levels.iter().zip(symbols).fold(0, |acc, (&l, &o)| acc * l + o as usize)
}

/// The symbols of a tuple index (inverse of [`tuple_index`]).
pub(crate) fn tuple_symbols(levels: &[usize], mut index: usize) -> SmallVec<[u16; 4]> {
    let mut out: SmallVec<[u16; 4]> = SmallVec::from_elem(0, levels.len());
    for (i, &l) in levels.iter().enumerate().rev() {
        out[i] = (index % l) as u16;
        index /= l;
    }
    out
}

/// The largest number of tuples an action's observation space may have.
pub const MAX_TUPLES: usize = 1 << 16;

impl DcSystem {
    /// Fit the classifiers, symbolizers, representatives and score tables.
    ///
    /// Channel classifiers are trained on the samples of `train` at the channel's view; joint
    /// classifiers on `train_instances` (assembled from the training part, as test instances are
    /// from the test part), the row of an instance being the concatenation of its channels' vectors.
    /// The symbols of the training samples that the histograms count are cross-fitted: with decision
    /// symbols, each of five folds is symbolised by a classifier trained on the other four.
    ///
    /// # Errors
    /// [`Error::InvalidInput`] for no channel, a channel outside the data, or no training sample at
    /// a channel's view; [`Error::InvalidSetting`] for a scalar symbolizer on a multi-feature
    /// channel, a bad joint group, a group of too many tuples, or zero margin bins; the
    /// classifiers' errors.
    pub fn fit<R: Rng + ?Sized>(
        data: &Dataset,
        train: &[usize],
        train_instances: &[Instance],
        channels: Vec<Channel>,
        settings: &SystemParams,
        rng: &mut R,
    ) -> Result<Self> {
        let groups = checked_groups(data, &channels, settings, train_instances)?;
        let nc = data.n_classes();
        let n = channels.len();
        let mut sys = DcSystem {
            n_classes: nc,
            channels: Vec::new(),
            fusion: settings.fusion,
            symbolizers: Vec::with_capacity(n),
            single: Vec::with_capacity(n),
            joint_slot: BTreeMap::new(),
            pair_slot: vec![None; n * n],
            joint: Vec::new(),
            single_table: Vec::with_capacity(n),
            joint_table: Vec::new(),
            reps: Vec::with_capacity(n),
            train_symbols: Vec::with_capacity(n),
            cond_single: Vec::with_capacity(n),
            cond_joint: Vec::new(),
            joint_symbols: Vec::new(),
        };
        // Per channel `E[X | o, x]`, `[symbol * classes + class]`: the joint expectations use them.
        let mut cond_reps = Vec::with_capacity(n);
        for ch in &channels {
            let fit = ChannelFit::new(data, train, ch, settings, nc, rng)?;
            cond_reps.push(fit.cond_reps);
            sys.single.push(fit.scorer);
            sys.symbolizers.push(fit.symbolizer);
            sys.reps.push(fit.reps);
            sys.single_table.push(fit.table);
            sys.train_symbols.push(fit.train_symbols);
            sys.cond_single.push(fit.cond);
        }
        sys.channels = channels;
        for g in &groups {
            sys.add_joint(data, train_instances, g.clone(), &settings.scorer, &cond_reps, rng)?;
        }
        // After every joint classifier, so that those classifiers are the same with and without.
        if let Some(bins) = settings.joint_symbol_bins {
            for g in &groups {
                let js = sys.fit_joint_symbols(data, train_instances, g, &settings.scorer, bins, rng)?;
                sys.joint_symbols[sys.joint_slot[g]] = Some(js);
            }
        }
        Ok(sys)
    }

    /// This system with fusion `fusion` and the joint-classifier symbols of every joint group
    /// ([`SystemParams::joint_symbol_bins`] = `margin_bins`) added, its classifiers unchanged:
    /// `data`, `train_instances` and `kind` must be those it was fitted with.
    ///
    /// # Errors
    /// As [`DcSystem::fit`] for the joint symbols.
    pub fn with_joint_symbols<R: Rng + ?Sized>(
        &self,
        data: &Dataset,
        train_instances: &[Instance],
        fusion: Fusion,
        kind: &ScorerKind,
        margin_bins: usize,
        rng: &mut R,
    ) -> Result<Self> {
        let mut sys = self.clone();
        sys.fusion = fusion;
        let groups: Vec<Vec<usize>> = sys.joint_slot.keys().cloned().collect();
        for g in &groups {
            let js = sys.fit_joint_symbols(data, train_instances, g, kind, margin_bins, rng)?;
            sys.joint_symbols[sys.joint_slot[g]] = Some(js);
        }
        Ok(sys)
    }

    /// The joint-classifier symbols of group `g` (its classifier already trained): the symbolizer,
    /// representatives and cross-fitted symbols and scores of [`ChannelFit`], on the concatenated
    /// vectors of `train_instances`. The folds go by the sample at the view of the group's first
    /// channel, so that instances sharing that sample (on one-view data every instance of a sample)
    /// are never fitted and scored by the same fold's classifier.
    fn fit_joint_symbols<R: Rng + ?Sized>(
        &self,
        data: &Dataset,
        train_instances: &[Instance],
        g: &[usize],
        kind: &ScorerKind,
        margin_bins: usize,
        rng: &mut R,
    ) -> Result<JointSymbols> {
        let rows: Vec<Vec<f64>> = train_instances
            .iter()
            .map(|inst| g.iter().flat_map(|&k| self.channels[k].read_instance(data, inst)).collect())
            .collect();
        let dim = rows.first().map_or(0, Vec::len);
        let first_view = self.channels[g[0]].view;
        let d = ChannelRows {
            idx: (0..train_instances.len()).collect(),
            labels: train_instances.iter().map(|i| i.class).collect(),
            folds: train_instances.iter().map(|i| i.samples[first_view] % JOINT_FOLDS).collect(),
            rows,
        };
        let scorer = Arc::clone(&self.joint[self.joint_slot[g]]);
        let spec = SymbolSpec::Decision { margin_bins };
        let symbolizer = channel_symbolizer(spec, dim, &d.rows, scorer.as_ref(), self.n_classes)?;
        let fit = ChannelFit::from_rows(&d, kind, scorer, symbolizer, self.n_classes, dim, rng)?;
        let train = d.idx.iter().zip(&d.labels).map(|(i, &c)| (c, fit.train_symbols[i])).collect();
        Ok(JointSymbols { symbolizer: fit.symbolizer, reps: fit.reps, table: fit.table, cond: fit.cond, train })
    }

    /// Train the joint classifier of group `g` on `train_instances` and add it with its score tables.
    fn add_joint<R: Rng + ?Sized>(
        &mut self,
        data: &Dataset,
        train_instances: &[Instance],
        g: Vec<usize>,
        kind: &ScorerKind,
        cond_reps: &[Vec<Vec<f64>>],
        rng: &mut R,
    ) -> Result<()> {
        let nc = self.n_classes;
        let levels: Vec<usize> = g.iter().map(|&k| self.symbolizers[k].levels()).collect();
        let tuples: usize = levels.iter().product();
        if tuples > MAX_TUPLES {
            return Err(Error::setting(
                "joint_groups",
                format!("{g:?}"),
                format!("the group has {tuples} tuples (at most {MAX_TUPLES})"),
            ));
        }
        let rows: Vec<Vec<f64>> = train_instances
            .iter()
            .map(|inst| g.iter().flat_map(|&k| self.channels[k].read_instance(data, inst)).collect())
            .collect();
        let labels: Vec<usize> = train_instances.iter().map(|i| i.class).collect();
        let scorer = fit_scorer(kind, &rows, &labels, nc, rng)?;
        // The scores of the concatenated representatives, `[tuple][class]`; and the class-conditional
        // expected joint scores, `[tuple][true class][class]`: the joint classifier applied to the
        // concatenated class-conditional representatives. For a linear classifier this is the
        // expected score when the channels are independent given the class (as the views of
        // assembled instances are); it needs no joint counts, which a joint alphabet would leave
        // mostly empty.
        let mut table = Vec::with_capacity(tuples * nc);
        let mut cond = Vec::with_capacity(tuples * nc * nc);
        let mut x = Vec::new();
        for t in 0..tuples {
            let syms = tuple_symbols(&levels, t);
            x.clear();
            for (&k, &o) in g.iter().zip(&syms) {
                x.extend_from_slice(&self.reps[k][o as usize]);
            }
            table.extend(scorer.score_vec(&x)?);
            for cls in 0..nc {
                x.clear();
                for (&k, &o) in g.iter().zip(&syms) {
                    x.extend_from_slice(&cond_reps[k][o as usize * nc + cls]);
                }
                cond.extend(scorer.score_vec(&x)?);
            }
        }
        let n = self.channels.len();
        if let [k, l] = g[..] {
            self.pair_slot[k * n + l] = Some(self.joint.len());
        }
        self.joint_slot.insert(g, self.joint.len());
        self.cond_joint.push(cond);
        self.joint.push(scorer);
        self.joint_table.push(table);
        self.joint_symbols.push(None);
        Ok(())
    }

    /// The cross-fitted symbol of training sample `sample` on channel `k` (see [`DcSystem::fit`]), if
    /// it is a training sample at the channel's view.
    pub fn train_symbol(&self, k: usize, sample: usize) -> Option<u16> {
        self.train_symbols.get(k).and_then(|m| m.get(&sample)).copied()
    }

    /// The number of classes.
    pub fn n_classes(&self) -> usize {
        self.n_classes
    }
    /// The channels.
    pub fn channels(&self) -> &[Channel] {
        &self.channels
    }
    /// The fusion rule.
    pub fn fusion(&self) -> Fusion {
        self.fusion
    }
    /// The symbolizer of channel `k`.
    pub fn symbolizer(&self, k: usize) -> &Symbolizer {
        &self.symbolizers[k]
    }
    /// The classifier of channel `k`.
    pub fn scorer(&self, k: usize) -> &SharedScorer {
        &self.single[k]
    }
    /// The joint classifier of a sorted group of channels, if trained.
    pub fn joint_scorer(&self, group: &[usize]) -> Option<&SharedScorer> {
        self.joint_slot.get(group).map(|&i| &self.joint[i])
    }
    /// The representative vector of symbol `o` of channel `k`.
    pub fn representative(&self, k: usize, o: usize) -> &[f64] {
        &self.reps[k][o]
    }

    /// The symbol of vector `x` read on channel `k`.
    ///
    /// # Errors
    /// [`Error::InvalidInput`] for a vector of the wrong length or with non-finite values.
    pub fn symbol(&self, k: usize, x: &[f64]) -> Result<u16> {
        symbol_of(&self.symbolizers[k], self.single[k].as_ref(), x)
    }

    pub(crate) fn levels(&self, group: &[usize]) -> SmallVec<[usize; 4]> {
        group.iter().map(|&k| self.symbolizers[k].levels()).collect()
    }

    /// The joint slot and joint-classifier symbols of a sorted group whose observation is the joint
    /// classifier's symbol under `meta`.
    pub(crate) fn joint_symbolized(&self, group: &[usize], meta: MetaSymbols) -> Option<(usize, &JointSymbols)> {
        if meta != MetaSymbols::JointClassifier || group.len() < 2 {
            return None;
        }
        let slot = *self.joint_slot.get(group)?;
        self.joint_symbols[slot].as_ref().map(|js| (slot, js))
    }

    /// Whether the observation of every group of several channels can be its joint classifier's
    /// symbol: every such group has joint-classifier symbols and the fusion is
    /// [`Fusion::PerAction`].
    pub(crate) fn check_meta(&self, groups: &[Vec<usize>], meta: MetaSymbols) -> Result<()> {
        if meta == MetaSymbols::Tuple {
            return Ok(());
        }
        if self.fusion != Fusion::PerAction {
            return Err(Error::setting(
                "meta_symbols",
                format!("{meta:?}"),
                "joint-classifier symbols need PerAction fusion",
            ));
        }
        match groups.iter().find(|g| g.len() > 1 && self.joint_symbolized(g, meta).is_none()) {
            Some(g) => Err(Error::setting(
                "meta_symbols",
                format!("{meta:?}"),
                format!("{g:?} has no joint-classifier symbols"),
            )),
            None => Ok(()),
        }
    }

    /// The number of observations of an observe action of `group` under `meta`: the tuples of its
    /// channels' symbols, or its joint classifier's symbols.
    pub(crate) fn observations(&self, group: &[usize], meta: MetaSymbols) -> usize {
        match self.joint_symbolized(group, meta) {
            Some((_, js)) => js.symbolizer.levels(),
            None => self.levels(group).iter().product(),
        }
    }

    /// The observation an observe action of `group` returned, from the `(channel, symbol)` pairs
    /// read: the tuple index of its channels' symbols, or the joint symbol (which the visible part
    /// keeps on each of the group's channels). `None` if a channel of the group is unread.
    pub(crate) fn group_observation(&self, group: &[usize], seen: &[(u16, u16)], meta: MetaSymbols) -> Option<usize> {
        let find = |k: usize| seen.binary_search_by_key(&(k as u16), |e| e.0).ok().map(|i| seen[i].1);
        let syms: SmallVec<[u16; 4]> = group.iter().map(|&k| find(k)).collect::<Option<_>>()?;
        Some(match self.joint_symbolized(group, meta) {
            Some(_) => syms[0] as usize,
            None => tuple_index(&self.levels(group), &syms),
        })
    }

    /// The symbol of the joint classifier of sorted group `group` for the concatenation `x` of its
    /// channels' vectors ([`MetaSymbols::JointClassifier`]).
    ///
    /// # Errors
    /// [`Error::InvalidInput`] for a group without joint-classifier symbols, a vector of the wrong
    /// length or with non-finite values.
    pub fn joint_symbol(&self, group: &[usize], x: &[f64]) -> Result<u16> {
        let (slot, js) = self
            .joint_symbolized(group, MetaSymbols::JointClassifier)
            .ok_or_else(|| Error::input("group", format!("{group:?} has no joint-classifier symbols")))?;
        symbol_of(&js.symbolizer, self.joint[slot].as_ref(), x)
    }

    /// The joint-classifier symbols of a sorted group, if fitted.
    pub(crate) fn joint_symbols_of(&self, group: &[usize]) -> Option<&JointSymbols> {
        self.joint_symbolized(group, MetaSymbols::JointClassifier).map(|(_, js)| js)
    }

    /// The fused scores of the planning model: the classifiers applied to the representatives of the
    /// symbols read (see the module documentation). `seen` holds `(channel, symbol)` sorted by
    /// channel; `taken` the groups of the observe actions taken; `meta` what a meta-observation's
    /// symbol is (with [`MetaSymbols::JointClassifier`] its joint symbol, kept on each channel).
    pub fn table_scores<'a>(
        &self,
        seen: &[(u16, u16)],
        taken: impl Iterator<Item = &'a [usize]>,
        meta: MetaSymbols,
    ) -> Vec<f64> {
        self.fused_tables(seen, taken, None, meta)
    }

    /// The expected fused scores of the real vectors given the symbols read and the true class
    /// `class`: as [`DcSystem::table_scores`] with each classifier's score replaced by its mean
    /// (cross-fitted for channel classifiers) over the training vectors of that class with those
    /// symbols, shrunk towards the representatives' score. This is what the planning model's margin
    /// reward uses: a misread symbol of a class usually comes from a vector near the decision
    /// boundary, whose real margin is far smaller than the representative's.
    pub fn expected_scores<'a>(
        &self,
        seen: &[(u16, u16)],
        taken: impl Iterator<Item = &'a [usize]>,
        class: usize,
        meta: MetaSymbols,
    ) -> Vec<f64> {
        self.fused_tables(seen, taken, Some(class), meta)
    }

    pub(crate) fn fused_tables<'a>(
        &self,
        seen: &[(u16, u16)],
        taken: impl Iterator<Item = &'a [usize]>,
        class: Option<usize>,
        meta: MetaSymbols,
    ) -> Vec<f64> {
        let mut out = vec![0.0; self.n_classes];
        self.fused_into(seen, taken, class, meta, &mut out);
        out
    }

    /// [`DcSystem::fused_tables`] into `out` (of length the number of classes), without allocating:
    /// the planning model evaluates it at every simulated classify action.
    pub(crate) fn fused_into<'a>(
        &self,
        seen: &[(u16, u16)],
        taken: impl Iterator<Item = &'a [usize]>,
        class: Option<usize>,
        meta: MetaSymbols,
        out: &mut [f64],
    ) {
        let nc = self.n_classes;
        out.iter_mut().for_each(|v| *v = 0.0);
        let add = |out: &mut [f64], row: &[f64]| out.iter_mut().zip(row).for_each(|(a, b)| *a += b);
        // Row `t` of a `[tuple][class]` table, or of a `[tuple][true class][class]` one.
        let pick = |t: usize| -> std::ops::Range<usize> {
            match class {
                None => t * nc..(t + 1) * nc,
                Some(x) => (t * nc + x) * nc..(t * nc + x + 1) * nc,
            }
        };
        let single = |k: usize, o: u16| {
            let (p, c) = (&self.single_table[k], &self.cond_single[k]);
            let r = pick(o as usize);
            if class.is_some() { &c[r] } else { &p[r] }
        };
        let joint_row = |slot: usize, t: usize| -> &[f64] {
            let r = pick(t);
            if class.is_some() { &self.cond_joint[slot][r] } else { &self.joint_table[slot][r] }
        };
        match self.fusion {
            Fusion::Sum => seen.iter().for_each(|&(k, o)| add(out, single(k as usize, o))),
            Fusion::PerAction => {
                for g in taken {
                    if g.len() == 1 {
                        if let Some(&(_, o)) = seen.iter().find(|e| e.0 as usize == g[0]) {
                            add(out, single(g[0], o));
                        }
                        continue;
                    }
                    let Some(t) = self.group_observation(g, seen, meta) else { continue };
                    if let Some((_, js)) = self.joint_symbolized(g, meta) {
                        let r = pick(t);
                        add(out, if class.is_some() { &js.cond[r] } else { &js.table[r] });
                    } else if let Some(&slot) = self.joint_slot.get(g) {
                        add(out, joint_row(slot, t));
                    }
                }
            }
            Fusion::Pairs => {
                if seen.len() == 1 {
                    add(out, single(seen[0].0 as usize, seen[0].1));
                }
                let n = self.channels.len();
                for i in 0..seen.len() {
                    for j in i + 1..seen.len() {
                        let (a, b) = (seen[i], seen[j]);
                        let (k, l) = (a.0 as usize, b.0 as usize);
                        let t = a.1 as usize * self.symbolizers[l].levels() + b.1 as usize;
                        if let Some(slot) = self.pair_slot[k * n + l] {
                            add(out, joint_row(slot, t));
                        }
                    }
                }
            }
        }
    }

    /// The fused scores of real feature vectors: `vectors` holds `(channel, vector)` sorted by
    /// channel, `taken` the groups of the observe actions taken.
    ///
    /// # Errors
    /// [`Error::InvalidInput`] from the classifiers (a wrong length, a non-finite value), or a
    /// joint group without a classifier.
    pub fn real_scores<'a>(
        &self,
        vectors: &[(usize, Vec<f64>)],
        taken: impl Iterator<Item = &'a [usize]>,
    ) -> Result<Vec<f64>> {
        let nc = self.n_classes;
        let mut out = vec![0.0; nc];
        let mut tmp = vec![0.0; nc];
        let find = |k: usize| vectors.iter().find(|e| e.0 == k).map(|e| e.1.as_slice());
        let mut add_joint = |out: &mut [f64], g: &[usize]| -> Result<()> {
            let scorer =
                self.joint_scorer(g).ok_or_else(|| Error::input("joint_groups", format!("no classifier for {g:?}")))?;
            let mut x = Vec::new();
            for &k in g {
                x.extend_from_slice(find(k).ok_or_else(|| Error::input("vectors", format!("channel {k} unread")))?);
            }
            scorer.scores(&x, &mut tmp)?;
            out.iter_mut().zip(&tmp).for_each(|(a, b)| *a += b);
            Ok(())
        };
        let single = |out: &mut [f64], k: usize, x: &[f64]| -> Result<()> {
            let s = self.single[k].score_vec(x)?;
            out.iter_mut().zip(&s).for_each(|(a, b)| *a += b);
            Ok(())
        };
        match self.fusion {
            Fusion::Sum => {
                for (k, x) in vectors {
                    single(&mut out, *k, x)?;
                }
            }
            Fusion::PerAction => {
                for g in taken {
                    if g.len() == 1 {
                        if let Some(x) = find(g[0]) {
                            single(&mut out, g[0], x)?;
                        }
                    } else {
                        add_joint(&mut out, g)?;
                    }
                }
            }
            Fusion::Pairs => {
                if vectors.len() == 1 {
                    single(&mut out, vectors[0].0, &vectors[0].1)?;
                }
                for i in 0..vectors.len() {
                    for j in i + 1..vectors.len() {
                        add_joint(&mut out, &[vectors[i].0, vectors[j].0])?;
                    }
                }
            }
        }
        Ok(out)
    }
}

/// The checked channels' joint groups (sorted, deduplicated; every pair with [`Fusion::Pairs`]).
fn checked_groups(
    data: &Dataset,
    channels: &[Channel],
    settings: &SystemParams,
    train_instances: &[Instance],
) -> Result<Vec<Vec<usize>>> {
    if channels.is_empty() {
        return Err(Error::input("channels", "a POMDP-DC needs at least one channel"));
    }
    for ch in channels {
        let dim = check_channel_place(data, ch.view, ch.sensor)?;
        if ch.features.is_empty() || ch.features.iter().any(|&f| f >= dim) {
            return Err(Error::input("channels", format!("{}: features out of a {dim}-dim sensor", ch.name)));
        }
    }
    let mut groups = settings.joint_groups.clone();
    if settings.fusion == Fusion::Pairs {
        for i in 0..channels.len() {
            for j in i + 1..channels.len() {
                groups.push(vec![i, j]);
            }
        }
    }
    for g in &mut groups {
        g.sort_unstable();
        g.dedup();
        if g.len() < 2 || g.iter().any(|&k| k >= channels.len()) {
            return Err(Error::setting("joint_groups", format!("{g:?}"), "not a group of two or more channels"));
        }
    }
    groups.sort();
    groups.dedup();
    if !groups.is_empty() && train_instances.is_empty() {
        return Err(Error::input("train_instances", "joint classifiers need training instances"));
    }
    Ok(groups)
}

/// What [`DcSystem::fit`] derives for one channel.
struct ChannelFit {
    scorer: SharedScorer,
    symbolizer: Symbolizer,
    /// `[symbol]` representative vectors.
    reps: Vec<Vec<f64>>,
    /// `[symbol][class]` scores of the representatives.
    table: Vec<f64>,
    /// The cross-fitted symbol of each training sample at the channel's view.
    train_symbols: BTreeMap<usize, u16>,
    /// `[symbol][true class][class]` expected cross-fitted scores.
    cond: Vec<f64>,
    /// `[symbol * classes + class]`: `E[X | o, x]`, shrunk towards the representative.
    cond_reps: Vec<Vec<f64>>,
}

/// The training rows of one channel (or of a joint group's concatenated vectors): sample (or
/// instance) indices, vectors, labels and each row's cross-fitting fold (below [`FOLDS`]).
struct ChannelRows {
    idx: Vec<usize>,
    rows: Vec<Vec<f64>>,
    labels: Vec<usize>,
    folds: Vec<usize>,
}

impl ChannelFit {
    fn new<R: Rng + ?Sized>(
        data: &Dataset,
        train: &[usize],
        ch: &Channel,
        settings: &SystemParams,
        nc: usize,
        rng: &mut R,
    ) -> Result<Self> {
        let idx: Vec<usize> =
            train.iter().copied().filter(|&i| data.samples().get(i).is_some_and(|s| s.view == ch.view)).collect();
        if idx.is_empty() {
            return Err(Error::input("train", format!("no training sample at the view of {}", ch.name)));
        }
        let rows: Vec<Vec<f64>> = idx.iter().map(|&i| ch.read(data, i)).collect();
        let labels: Vec<usize> = idx.iter().map(|&i| data.samples()[i].class).collect();
        let folds = (0..idx.len()).map(|j| j % FOLDS).collect();
        let d = ChannelRows { idx, rows, labels, folds };
        let scorer = fit_scorer(&settings.scorer, &d.rows, &d.labels, nc, rng)?;
        let dim = ch.features.len();
        let symbolizer = channel_symbolizer(settings.symbols, dim, &d.rows, scorer.as_ref(), nc)?;
        ChannelFit::from_rows(&d, &settings.scorer, scorer, symbolizer, nc, dim, rng)
    }

    /// Everything but the classifier and the symbolizer, from the rows they were fitted on.
    fn from_rows<R: Rng + ?Sized>(
        d: &ChannelRows,
        kind: &ScorerKind,
        scorer: SharedScorer,
        symbolizer: Symbolizer,
        nc: usize,
        dim: usize,
        rng: &mut R,
    ) -> Result<Self> {
        let (train_symbols, oof_scores) = cross_fit(d, kind, &scorer, &symbolizer, nc, rng)?;
        let reps = representatives(&d.rows, &symbolizer, scorer.as_ref(), nc, dim)?;
        let mut table = Vec::with_capacity(reps.len() * nc);
        for r in &reps {
            table.extend(scorer.score_vec(r)?);
        }
        let levels = symbolizer.levels();
        // Class-conditional expected scores `E[s(X) | o, x]` from the cross-fitted scores, and
        // class-conditional representatives `E[X | o, x]` over the cross-fitted symbols, both shrunk
        // towards the representative's with `SHRINK` pseudo-counts.
        let cells: Vec<usize> = d.idx.iter().zip(&d.labels).map(|(i, &c)| train_symbols[i] as usize * nc + c).collect();
        let cond_scores = shrunk_means(&cells, &oof_scores, levels * nc, |cell| &table[cell / nc * nc..][..nc]);
        let cond: Vec<f64> = cond_scores.into_iter().flatten().collect();
        let cond_reps = shrunk_means(&cells, &d.rows, levels * nc, |cell| &reps[cell / nc]);
        Ok(ChannelFit { scorer, symbolizer, reps, table, train_symbols, cond, cond_reps })
    }
}

/// Per cell, `(Σ_{j in cell} values[j] + SHRINK · prior(cell)) / (n_cell + SHRINK)`.
fn shrunk_means<'a>(
    cells: &[usize],
    values: &[Vec<f64>],
    n_cells: usize,
    prior: impl Fn(usize) -> &'a [f64],
) -> Vec<Vec<f64>> {
    let dim = values.first().map_or(0, Vec::len);
    let mut sums = vec![vec![0.0; dim]; n_cells];
    let mut n = vec![0.0; n_cells];
    for (&cell, v) in cells.iter().zip(values) {
        n[cell] += 1.0;
        sums[cell].iter_mut().zip(v).for_each(|(a, b)| *a += b);
    }
    sums.into_iter()
        .enumerate()
        .map(|(cell, s)| s.iter().zip(prior(cell)).map(|(v, p)| (v + SHRINK * p) / (n[cell] + SHRINK)).collect())
        .collect()
}

/// The symbolizer of a channel from its training rows and classifier.
fn channel_symbolizer(
    spec: SymbolSpec,
    n_features: usize,
    rows: &[Vec<f64>],
    scorer: &(dyn Scorer + Send + Sync),
    nc: usize,
) -> Result<Symbolizer> {
    match spec {
        SymbolSpec::Scalar { bits } => {
            if n_features != 1 {
                return Err(Error::setting(
                    "symbols",
                    format!("{spec:?}"),
                    format!("a scalar quantizer on a channel of {n_features} features"),
                ));
            }
            let col: Vec<f64> = rows.iter().map(|r| r[0]).collect();
            Ok(Symbolizer::Scalar(Quantizer::fit_uniform(&col, bits)?))
        }
        SymbolSpec::Decision { margin_bins } => {
            if margin_bins == 0 {
                return Err(Error::setting("margin_bins", margin_bins, "at least one bin"));
            }
            let mut margins = Vec::with_capacity(rows.len());
            for r in rows {
                margins.push(top_margin(&scorer.score_vec(r)?));
            }
            let q = Quantizer::fit_equal_frequency(&margins, margin_bins)?;
            Ok(Symbolizer::Decision { margin_edges: q.edges().to_vec(), n_classes: nc })
        }
    }
}

/// Cross-fitted symbols (by sample index) and scores (by row) of a channel's training samples.
type CrossFit = (BTreeMap<usize, u16>, Vec<Vec<f64>>);

/// Cross-fitted symbols (by sample index) and scores (by row) of a channel's training samples: each
/// of [`FOLDS`] folds is scored by a classifier trained on the others. A decision symbol counted with
/// the classifier trained on the same sample would be optimistic (the observation model would
/// believe the classifier is as good as on its training set), and so would its scores.
fn cross_fit<R: Rng + ?Sized>(
    d: &ChannelRows,
    kind: &ScorerKind,
    scorer: &SharedScorer,
    symbolizer: &Symbolizer,
    nc: usize,
    rng: &mut R,
) -> Result<CrossFit> {
    let n = d.rows.len();
    let mut held_out = BTreeMap::new();
    let mut oof_scores = vec![Vec::new(); n];
    for fold in 0..FOLDS {
        let fit_part: Vec<usize> = (0..n).filter(|&j| d.folds[j] != fold).collect();
        let fold_scorer = if fit_part.len() < n && fit_part.len() >= nc {
            let fold_rows: Vec<Vec<f64>> = fit_part.iter().map(|&j| d.rows[j].clone()).collect();
            let fold_labels: Vec<usize> = fit_part.iter().map(|&j| d.labels[j]).collect();
            fit_scorer(kind, &fold_rows, &fold_labels, nc, rng)?
        } else {
            Arc::clone(scorer)
        };
        for j in (0..n).filter(|&j| d.folds[j] == fold) {
            held_out.insert(d.idx[j], symbol_of(symbolizer, fold_scorer.as_ref(), &d.rows[j])?);
            oof_scores[j] = fold_scorer.score_vec(&d.rows[j])?;
        }
    }
    Ok((held_out, oof_scores))
}

/// Representatives: the mean training vector of each symbol; an unseen symbol falls back to the
/// quantizer's bin centre (scalar) or the mean vector of its decided class, then of all.
fn representatives(
    rows: &[Vec<f64>],
    symbolizer: &Symbolizer,
    scorer: &(dyn Scorer + Send + Sync),
    nc: usize,
    dim: usize,
) -> Result<Vec<Vec<f64>>> {
    let levels = symbolizer.levels();
    let mut sums = vec![vec![0.0; dim]; levels];
    let mut counts = vec![0usize; levels];
    let mut class_sums = vec![vec![0.0; dim]; nc];
    let mut class_counts = vec![0usize; nc];
    for r in rows {
        let s = symbol_of(symbolizer, scorer, r)? as usize;
        counts[s] += 1;
        sums[s].iter_mut().zip(r).for_each(|(a, b)| *a += b);
        if let Symbolizer::Decision { .. } = symbolizer {
            let c = s / (levels / nc);
            class_counts[c] += 1;
            class_sums[c].iter_mut().zip(r).for_each(|(a, b)| *a += b);
        }
    }
    let mean_all: Vec<f64> = (0..dim).map(|f| rows.iter().map(|r| r[f]).sum::<f64>() / rows.len() as f64).collect();
    let mean = |sum: &[f64], n: usize| -> Vec<f64> { sum.iter().map(|v| v / n as f64).collect() };
    (0..levels)
        .map(|o| {
            Ok(if counts[o] > 0 {
                mean(&sums[o], counts[o])
            } else {
                match symbolizer {
                    Symbolizer::Scalar(q) => vec![q.representative(o)?],
                    Symbolizer::Decision { .. } => {
                        let c = o / (levels / nc);
                        if class_counts[c] > 0 { mean(&class_sums[c], class_counts[c]) } else { mean_all.clone() }
                    }
                }
            })
        })
        .collect()
}

pub(crate) fn symbol_of(symbolizer: &Symbolizer, scorer: &(dyn Scorer + Send + Sync), x: &[f64]) -> Result<u16> {
    match symbolizer {
        Symbolizer::Scalar(q) => {
            if x.len() != 1 {
                return Err(Error::input("vector", format!("a scalar channel read {} values", x.len())));
            }
            Ok(q.quantize(x[0])? as u16)
        }
        Symbolizer::Decision { margin_edges, .. } => {
            let s = scorer.score_vec(x)?;
            let m = top_margin(&s);
            let bin = margin_edges.iter().filter(|&&e| e <= m).count();
            Ok((argmax(&s) * (margin_edges.len() + 1) + bin) as u16)
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Two classes, one view, two one-feature channels that share a nuisance `u` (as the feature
    /// sets of one digit share its writing): channel 0 reads `u`, channel 1 reads `u ± 0.5` (+ for
    /// class 1) with a small jitter. Neither channel alone, nor any coarse quantization of the two,
    /// tells the classes apart well; the difference of the two, which a joint linear classifier
    /// learns, separates them. Returns the data, one training instance per sample, and the system
    /// (PerAction fusion, a joint classifier of the pair with joint-classifier symbols).
    pub(crate) fn shared_nuisance() -> (Arc<Dataset>, Vec<usize>, Vec<Instance>, Arc<DcSystem>) {
        shared_nuisance_with(Fusion::PerAction, Some(2))
    }

    /// [`shared_nuisance`] with another fusion rule or joint-symbol setting.
    pub(crate) fn shared_nuisance_with(
        fusion: Fusion,
        joint_symbol_bins: Option<usize>,
    ) -> (Arc<Dataset>, Vec<usize>, Vec<Instance>, Arc<DcSystem>) {
        let n = 120;
        let mut samples = Vec::new();
        for class in 0..2 {
            for i in 0..n {
                let u = ((i * 37) % n) as f64 / n as f64 * 8.0 - 4.0;
                let jitter = (((i * 13) % 7) as f64 - 3.0) * 0.02;
                let x_b = u + if class == 1 { 0.5 } else { -0.5 } + jitter;
                samples.push(datasets::Sample { class, view: 0, features: vec![vec![u, x_b]], group: i });
            }
        }
        let data =
            Dataset::new("nuisance", vec!["a".into(), "b".into()], 1, vec![datasets::Sensor::new("s", 2)], samples)
                .unwrap();
        let train: Vec<usize> = (0..data.len()).collect();
        let instances: Vec<Instance> = data
            .samples()
            .iter()
            .enumerate()
            .map(|(i, s)| Instance { class: s.class, initial_view: 0, samples: vec![i] })
            .collect();
        let channels =
            (0..2).map(|f| Channel { name: format!("f{f}"), view: 0, sensor: 0, features: vec![f] }).collect();
        let settings = SystemParams {
            scorer: crate::experiments::svm(),
            symbols: SymbolSpec::Decision { margin_bins: 2 },
            fusion,
            joint_groups: vec![vec![0, 1]],
            joint_symbol_bins,
        };
        let mut r = <rand::rngs::StdRng as rand::SeedableRng>::seed_from_u64(3);
        let sys = DcSystem::fit(&data, &train, &instances, channels, &settings, &mut r).unwrap();
        (Arc::new(data), train, instances, Arc::new(sys))
    }

    #[test]
    fn joint_symbols_leave_the_joint_classifier_as_without() {
        let (data, train, instances, sys) = shared_nuisance();
        let plain = shared_nuisance_with(Fusion::PerAction, None).3;
        assert!(plain.joint_symbol(&[0, 1], &[0.0, 0.5]).is_err());
        assert_eq!(plain.observations(&[0, 1], MetaSymbols::JointClassifier), 16);
        for x in [[0.0, 0.5], [1.0, 0.4], [-2.0, -2.6]] {
            let (a, b) = (sys.joint[0].score_vec(&x).unwrap(), plain.joint[0].score_vec(&x).unwrap());
            assert_eq!(a, b);
        }
        // Two classes, two margin bins: four joint symbols, each training instance counted once.
        assert_eq!(sys.observations(&[0, 1], MetaSymbols::JointClassifier), 4);
        assert_eq!(sys.observations(&[0, 1], MetaSymbols::Tuple), 16);
        let js = sys.joint_symbols_of(&[0, 1]).unwrap();
        let (pairs, levels, reps) = (&js.train, js.symbolizer.levels(), &js.reps);
        assert_eq!((pairs.len(), levels, reps.len()), (instances.len(), 4, 4));
        assert!(reps.iter().all(|r| r.len() == 2));
        // The joint classifier learned the difference of the channels.
        let right = instances
            .iter()
            .filter(|inst| {
                let x = data.samples()[inst.samples[0]].features[0].clone();
                sys.joint_symbol(&[0, 1], &x).unwrap() as usize / 2 == inst.class
            })
            .count();
        assert!(right as f64 >= 0.95 * instances.len() as f64, "{right} of {}", instances.len());
        let settings = SystemParams {
            scorer: crate::experiments::svm(),
            symbols: SymbolSpec::Decision { margin_bins: 2 },
            fusion: Fusion::PerAction,
            joint_groups: vec![vec![0, 1]],
            joint_symbol_bins: Some(0),
        };
        let mut r = <rand::rngs::StdRng as rand::SeedableRng>::seed_from_u64(3);
        assert!(DcSystem::fit(&data, &train, &instances, sys.channels.clone(), &settings, &mut r).is_err());
    }
}
