//! Fitting a [`DcSystem`]: the classifiers, symbolizers, representatives and score tables, with
//! the cross-fitted statistics of the training data.

use super::*;
use crate::{Error, Result};
use datasets::quantize::Quantizer;
use datasets::{Dataset, Instance};
use discriminative::Scorer;
use rand::Rng;
use std::collections::BTreeMap;
use std::sync::Arc;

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
