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
pub struct SystemSettings {
    /// The classifier of each channel and joint group.
    pub scorer: ScorerKind,
    /// How channels are turned into symbols.
    pub symbols: SymbolSpec,
    /// The fusion rule.
    pub fusion: Fusion,
    /// Groups of channels (sorted channel indices, at least two) that get a joint classifier. With
    /// [`Fusion::Pairs`] every pair is added.
    pub joint_groups: Vec<Vec<usize>>,
}

/// The external classifiers of a POMDP-DC and everything derived from them: per channel its
/// classifier, symbolizer, representatives and score table, and the joint classifiers of groups.
/// Fitted on training data only.
pub struct DcSystem {
    pub(crate) n_classes: usize,
    pub(crate) channels: Vec<Channel>,
    pub(crate) fusion: Fusion,
    pub(crate) symbolizers: Vec<Symbolizer>,
    pub(crate) single: Vec<SharedScorer>,
    pub(crate) joint: BTreeMap<Vec<usize>, SharedScorer>,
    /// Per channel: `[symbol][class]` scores of the representatives.
    pub(crate) single_table: Vec<Vec<f64>>,
    /// Per joint group: `[tuple][class]` scores of the concatenated representatives.
    pub(crate) joint_table: BTreeMap<Vec<usize>, Vec<f64>>,
    /// Per channel: `[symbol]` representative vectors.
    pub(crate) reps: Vec<Vec<Vec<f64>>>,
    /// Per channel: the cross-fitted symbol of each training sample at its view.
    pub(crate) train_symbols: Vec<BTreeMap<usize, u16>>,
    /// Per channel: `[symbol][true class][class]` expected cross-fitted scores.
    pub(crate) cond_single: Vec<Vec<f64>>,
    /// Per joint group: `[tuple][true class][class]` expected scores.
    pub(crate) cond_joint: BTreeMap<Vec<usize>, Vec<f64>>,
}

/// Pseudo-counts shrinking the class-conditional expected scores towards the representatives'.
pub(crate) const SHRINK: f64 = 2.0;

/// Folds of the cross-fitted training symbols.
pub(crate) const FOLDS: usize = 5;

impl fmt::Debug for DcSystem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("DcSystem")
            .field("n_classes", &self.n_classes)
            .field("channels", &self.channels)
            .field("fusion", &self.fusion)
            .field("symbolizers", &self.symbolizers)
            .field("joint_groups", &self.joint.keys().collect::<Vec<_>>())
            .finish()
    }
}

/// Naive Bayes over uniformly quantized features, as a [`Scorer`] (log-likelihood per class).
#[derive(Debug, Clone, PartialEq)]
pub struct NbScorer {
    pub(crate) n_classes: usize,
    pub(crate) quantizers: Vec<Quantizer>,
    /// `log p(o | c)` per feature, `[class][symbol]`.
    pub(crate) log_lik: Vec<Vec<f64>>,
}

impl NbScorer {
    /// Fit on row-major `rows` of dimension `dim` with labels.
    ///
    /// # Errors
    /// [`Error::Invalid`] for no rows, a bad smoothing or label; quantizer errors.
    pub fn fit(rows: &[Vec<f64>], labels: &[usize], n_classes: usize, bits: u32, smoothing: f64) -> Result<Self> {
        let dim = rows.first().map(Vec::len).ok_or_else(|| Error::invalid("rows", "no training rows"))?;
        if !(smoothing.is_finite() && smoothing > 0.0) {
            return Err(Error::invalid("smoothing", format!("must be positive, got {smoothing}")));
        }
        if let Some(&l) = labels.iter().find(|&&l| l >= n_classes) {
            return Err(Error::invalid("labels", format!("class {l} of {n_classes}")));
        }
        let mut quantizers = Vec::with_capacity(dim);
        let mut log_lik = Vec::with_capacity(dim);
        for f in 0..dim {
            let col: Vec<f64> = rows.iter().map(|r| r[f]).collect();
            let q = Quantizer::fit_uniform(&col, bits)?;
            let l = q.levels();
            let mut counts = vec![0.0; n_classes * l];
            for (x, &c) in col.iter().zip(labels) {
                counts[c * l + q.quantize(*x)?] += 1.0;
            }
            for row in counts.chunks_mut(l) {
                let n: f64 = row.iter().sum();
                row.iter_mut().for_each(|v| *v = ((*v + smoothing) / (n + smoothing * l as f64)).ln());
            }
            quantizers.push(q);
            log_lik.push(counts);
        }
        Ok(NbScorer { n_classes, quantizers, log_lik })
    }
}

impl Scorer for NbScorer {
    fn n_classes(&self) -> usize {
        self.n_classes
    }
    fn dim(&self) -> usize {
        self.quantizers.len()
    }
    fn scores(&self, x: &[f64], out: &mut [f64]) -> discriminative::Result<()> {
        discriminative::check_score_args(self.quantizers.len(), self.n_classes, x, out)?;
        out.iter_mut().for_each(|v| *v = 0.0);
        for ((q, table), &v) in self.quantizers.iter().zip(&self.log_lik).zip(x) {
            // Finite input was checked above, so quantizing cannot fail.
            let o = q.quantize(v).unwrap_or(0);
            let l = q.levels();
            for (c, s) in out.iter_mut().enumerate() {
                *s += table[c * l + o];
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
            let dim = rows.first().map(Vec::len).ok_or_else(|| Error::invalid("rows", "no training rows"))?;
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
    /// [`Error::Invalid`] for no channel, a channel outside the data, a scalar symbolizer on a
    /// multi-feature channel, a bad joint group, no training sample at a channel's view, or too many
    /// tuples; the classifiers' errors.
    // Long: one pass of stages (validate, train channel and joint classifiers, cross-fit symbols,
    // representatives, score tables) that share the training rows and the per-channel state; the
    // stages are in order and each is short, with the random stream consumed in that order.
    pub fn fit<R: Rng + ?Sized>(
        data: &Dataset,
        train: &[usize],
        train_instances: &[Instance],
        channels: Vec<Channel>,
        settings: &SystemSettings,
        rng: &mut R,
    ) -> Result<Self> {
        if channels.is_empty() {
            return Err(Error::invalid("channels", "a POMDP-DC needs at least one channel"));
        }
        for ch in &channels {
            let dim = check_channel_place(data, ch.view, ch.sensor)?;
            if ch.features.is_empty() || ch.features.iter().any(|&f| f >= dim) {
                return Err(Error::invalid("channels", format!("{}: features out of a {dim}-dim sensor", ch.name)));
            }
        }
        let nc = data.n_classes();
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
                return Err(Error::invalid("joint_groups", format!("{g:?} is not a group of two or more channels")));
            }
        }
        groups.sort();
        groups.dedup();
        if !groups.is_empty() && train_instances.is_empty() {
            return Err(Error::invalid("train_instances", "joint classifiers need training instances"));
        }
        let mut single = Vec::new();
        let mut symbolizers = Vec::new();
        let mut reps = Vec::new();
        let mut single_table = Vec::new();
        let mut train_symbols = Vec::new();
        let mut cond_single = Vec::new();
        let mut cond_reps: Vec<Vec<Vec<f64>>> = Vec::new();
        for ch in &channels {
            let idx: Vec<usize> =
                train.iter().copied().filter(|&i| data.samples().get(i).is_some_and(|s| s.view == ch.view)).collect();
            if idx.is_empty() {
                return Err(Error::invalid("train", format!("no training sample at the view of {}", ch.name)));
            }
            let rows: Vec<Vec<f64>> = idx.iter().map(|&i| ch.read(data, i)).collect();
            let labels: Vec<usize> = idx.iter().map(|&i| data.samples()[i].class).collect();
            let scorer = fit_scorer(&settings.scorer, &rows, &labels, nc, rng)?;
            let symbolizer = match settings.symbols {
                SymbolSpec::Scalar { bits } => {
                    if ch.features.len() != 1 {
                        return Err(Error::invalid(
                            "symbols",
                            format!("a scalar quantizer on {} features", ch.features.len()),
                        ));
                    }
                    let col: Vec<f64> = rows.iter().map(|r| r[0]).collect();
                    Symbolizer::Scalar(Quantizer::fit_uniform(&col, bits)?)
                }
                SymbolSpec::Decision { margin_bins } => {
                    if margin_bins == 0 {
                        return Err(Error::invalid("margin_bins", "at least one bin"));
                    }
                    let mut margins = Vec::with_capacity(rows.len());
                    for r in &rows {
                        margins.push(top_margin(&scorer.score_vec(r)?));
                    }
                    let q = Quantizer::fit_equal_frequency(&margins, margin_bins)?;
                    Symbolizer::Decision { margin_edges: q.edges().to_vec(), n_classes: nc }
                }
            };
            // Cross-fitted symbols and scores of the training samples: each of `FOLDS` folds is
            // scored by a classifier trained on the others. A decision symbol counted with the
            // classifier trained on the same sample would be optimistic (the observation model would
            // believe the classifier is as good as on its training set), and so would its scores.
            let mut held_out = BTreeMap::new();
            let mut oof_scores = vec![Vec::new(); rows.len()];
            for fold in 0..FOLDS {
                let fit_part: Vec<usize> = (0..rows.len()).filter(|j| j % FOLDS != fold).collect();
                let fold_scorer = if fit_part.len() < rows.len() && fit_part.len() >= nc {
                    let fold_rows: Vec<Vec<f64>> = fit_part.iter().map(|&j| rows[j].clone()).collect();
                    let fold_labels: Vec<usize> = fit_part.iter().map(|&j| labels[j]).collect();
                    fit_scorer(&settings.scorer, &fold_rows, &fold_labels, nc, rng)?
                } else {
                    Arc::clone(&scorer)
                };
                for j in (0..rows.len()).filter(|j| j % FOLDS == fold) {
                    held_out.insert(idx[j], symbol_of(&symbolizer, fold_scorer.as_ref(), &rows[j])?);
                    oof_scores[j] = fold_scorer.score_vec(&rows[j])?;
                }
            }
            train_symbols.push(held_out);
            let levels = symbolizer.levels();
            // Representatives: the mean training vector of each symbol; an unseen symbol falls back to
            // the quantizer's bin centre (scalar) or the mean vector of its decided class, then of all.
            let dim = ch.features.len();
            let mut sums = vec![vec![0.0; dim]; levels];
            let mut counts = vec![0usize; levels];
            let mut class_sums = vec![vec![0.0; dim]; nc];
            let mut class_counts = vec![0usize; nc];
            for r in &rows {
                let s = symbol_of(&symbolizer, scorer.as_ref(), r)? as usize;
                counts[s] += 1;
                sums[s].iter_mut().zip(r).for_each(|(a, b)| *a += b);
                if let Symbolizer::Decision { .. } = symbolizer {
                    let c = s / (levels / nc);
                    class_counts[c] += 1;
                    class_sums[c].iter_mut().zip(r).for_each(|(a, b)| *a += b);
                }
            }
            let mean_all: Vec<f64> =
                (0..dim).map(|f| rows.iter().map(|r| r[f]).sum::<f64>() / rows.len() as f64).collect();
            let mut ch_reps = Vec::with_capacity(levels);
            for o in 0..levels {
                let rep = if counts[o] > 0 {
                    sums[o].iter().map(|v| v / counts[o] as f64).collect()
                } else {
                    match &symbolizer {
                        Symbolizer::Scalar(q) => vec![q.representative(o)?],
                        Symbolizer::Decision { .. } => {
                            let c = o / (levels / nc);
                            if class_counts[c] > 0 {
                                class_sums[c].iter().map(|v| v / class_counts[c] as f64).collect()
                            } else {
                                mean_all.clone()
                            }
                        }
                    }
                };
                ch_reps.push(rep);
            }
            let mut table = Vec::with_capacity(levels * nc);
            for r in &ch_reps {
                table.extend(scorer.score_vec(r)?);
            }
            // Class-conditional expected scores `E[s(X) | o, x]` from the cross-fitted scores, shrunk
            // towards the representative's scores with `SHRINK` pseudo-counts.
            let mut cond = Vec::with_capacity(levels * nc * nc);
            let mut sums = vec![vec![0.0; nc]; levels * nc];
            let mut n = vec![0.0; levels * nc];
            let held_out = &train_symbols[train_symbols.len() - 1];
            for (j, &i) in idx.iter().enumerate() {
                let cell = held_out[&i] as usize * nc + labels[j];
                n[cell] += 1.0;
                sums[cell].iter_mut().zip(&oof_scores[j]).for_each(|(a, b)| *a += b);
            }
            for o in 0..levels {
                for x in 0..nc {
                    let cell = o * nc + x;
                    for c in 0..nc {
                        cond.push((sums[cell][c] + SHRINK * table[o * nc + c]) / (n[cell] + SHRINK));
                    }
                }
            }
            cond_single.push(cond);
            // Class-conditional representatives `E[X | o, x]` over the cross-fitted symbols, shrunk
            // towards `r(o)`: the joint classifiers' expected scores are computed from them.
            let mut vsum = vec![vec![0.0; dim]; levels * nc];
            let mut vn = vec![0.0; levels * nc];
            for (j, &i) in idx.iter().enumerate() {
                let cell = held_out[&i] as usize * nc + labels[j];
                vn[cell] += 1.0;
                vsum[cell].iter_mut().zip(&rows[j]).for_each(|(a, b)| *a += b);
            }
            let class_reps: Vec<Vec<f64>> = (0..levels * nc)
                .map(|cell| {
                    let r = &ch_reps[cell / nc];
                    vsum[cell].iter().zip(r).map(|(v, r)| (v + SHRINK * r) / (vn[cell] + SHRINK)).collect()
                })
                .collect();
            cond_reps.push(class_reps);
            single.push(scorer);
            symbolizers.push(symbolizer);
            reps.push(ch_reps);
            single_table.push(table);
        }
        let mut joint = BTreeMap::new();
        let mut joint_table = BTreeMap::new();
        let mut cond_joint = BTreeMap::new();
        for g in groups {
            let levels: Vec<usize> = g.iter().map(|&k| symbolizers[k].levels()).collect();
            let tuples: usize = levels.iter().product();
            if tuples > MAX_TUPLES {
                return Err(Error::invalid(
                    "joint_groups",
                    format!("{g:?} has {tuples} tuples (at most {MAX_TUPLES})"),
                ));
            }
            let rows: Vec<Vec<f64>> = train_instances
                .iter()
                .map(|inst| g.iter().flat_map(|&k| channels[k].read_instance(data, inst)).collect())
                .collect();
            let labels: Vec<usize> = train_instances.iter().map(|i| i.class).collect();
            let scorer = fit_scorer(&settings.scorer, &rows, &labels, nc, rng)?;
            let mut table = Vec::with_capacity(tuples * nc);
            let mut x = Vec::new();
            for t in 0..tuples {
                x.clear();
                for (&k, &o) in g.iter().zip(&tuple_symbols(&levels, t)) {
                    x.extend_from_slice(&reps[k][o as usize]);
                }
                table.extend(scorer.score_vec(&x)?);
            }
            // Class-conditional expected joint scores: the joint classifier applied to the
            // concatenated class-conditional representatives. For a linear classifier this is the
            // expected score when the channels are independent given the class (as the views of
            // assembled instances are); it needs no joint counts, which a joint alphabet would leave
            // mostly empty.
            let mut sums = Vec::with_capacity(tuples * nc * nc);
            for t in 0..tuples {
                let syms = tuple_symbols(&levels, t);
                for cls in 0..nc {
                    x.clear();
                    for (&k, &o) in g.iter().zip(&syms) {
                        x.extend_from_slice(&cond_reps[k][o as usize * nc + cls]);
                    }
                    sums.extend(scorer.score_vec(&x)?);
                }
            }
            cond_joint.insert(g.clone(), sums);
            joint.insert(g.clone(), scorer);
            joint_table.insert(g, table);
        }
        Ok(DcSystem {
            n_classes: nc,
            channels,
            fusion: settings.fusion,
            symbolizers,
            single,
            joint,
            single_table,
            joint_table,
            reps,
            train_symbols,
            cond_single,
            cond_joint,
        })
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
        self.joint.get(group)
    }
    /// The representative vector of symbol `o` of channel `k`.
    pub fn representative(&self, k: usize, o: usize) -> &[f64] {
        &self.reps[k][o]
    }

    /// The symbol of vector `x` read on channel `k`.
    ///
    /// # Errors
    /// [`Error::Invalid`] for a vector of the wrong length or with non-finite values.
    pub fn symbol(&self, k: usize, x: &[f64]) -> Result<u16> {
        symbol_of(&self.symbolizers[k], self.single[k].as_ref(), x)
    }

    pub(crate) fn levels(&self, group: &[usize]) -> SmallVec<[usize; 4]> {
        group.iter().map(|&k| self.symbolizers[k].levels()).collect()
    }

    /// The fused scores of the planning model: the classifiers applied to the representatives of the
    /// symbols read (see the module documentation). `seen` holds `(channel, symbol)` sorted by
    /// channel; `taken` the groups of the observe actions taken.
    pub fn table_scores<'a>(&self, seen: &[(u16, u16)], taken: impl Iterator<Item = &'a [usize]>) -> Vec<f64> {
        self.fused_tables(seen, taken, None)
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
    ) -> Vec<f64> {
        self.fused_tables(seen, taken, Some(class))
    }

    pub(crate) fn fused_tables<'a>(
        &self,
        seen: &[(u16, u16)],
        taken: impl Iterator<Item = &'a [usize]>,
        class: Option<usize>,
    ) -> Vec<f64> {
        let nc = self.n_classes;
        let mut out = vec![0.0; nc];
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
        let joint_row = |g: &[usize], t: usize| -> Option<&[f64]> {
            let (p, c) = (self.joint_table.get(g)?, self.cond_joint.get(g)?);
            let r = pick(t);
            Some(if class.is_some() { &c[r] } else { &p[r] })
        };
        match self.fusion {
            Fusion::Sum => seen.iter().for_each(|&(k, o)| add(&mut out, single(k as usize, o))),
            Fusion::PerAction => {
                for g in taken {
                    if g.len() == 1 {
                        if let Some(&(_, o)) = seen.iter().find(|e| e.0 as usize == g[0]) {
                            add(&mut out, single(g[0], o));
                        }
                        continue;
                    }
                    let syms: Option<SmallVec<[u16; 4]>> =
                        g.iter().map(|&k| seen.iter().find(|e| e.0 as usize == k).map(|e| e.1)).collect();
                    if let Some(syms) = syms
                        && let Some(row) = joint_row(g, tuple_index(&self.levels(g), &syms))
                    {
                        add(&mut out, row);
                    }
                }
            }
            Fusion::Pairs => {
                if seen.len() == 1 {
                    add(&mut out, single(seen[0].0 as usize, seen[0].1));
                }
                for i in 0..seen.len() {
                    for j in i + 1..seen.len() {
                        let (a, b) = (seen[i], seen[j]);
                        let g = [a.0 as usize, b.0 as usize];
                        let t = a.1 as usize * self.symbolizers[g[1]].levels() + b.1 as usize;
                        if let Some(row) = joint_row(&g, t) {
                            add(&mut out, row);
                        }
                    }
                }
            }
        }
        out
    }

    /// The fused scores of real feature vectors: `vectors` holds `(channel, vector)` sorted by
    /// channel, `taken` the groups of the observe actions taken.
    ///
    /// # Errors
    /// [`Error::Invalid`] from the classifiers (a wrong length, a non-finite value), or a joint
    /// group without a classifier.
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
                self.joint.get(g).ok_or_else(|| Error::invalid("joint_groups", format!("no classifier for {g:?}")))?;
            let mut x = Vec::new();
            for &k in g {
                x.extend_from_slice(find(k).ok_or_else(|| Error::invalid("vectors", format!("channel {k} unread")))?);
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

pub(crate) fn symbol_of(symbolizer: &Symbolizer, scorer: &(dyn Scorer + Send + Sync), x: &[f64]) -> Result<u16> {
    match symbolizer {
        Symbolizer::Scalar(q) => {
            if x.len() != 1 {
                return Err(Error::invalid("vector", format!("a scalar channel read {} values", x.len())));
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
