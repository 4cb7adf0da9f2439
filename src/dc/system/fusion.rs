//! What a fitted [`DcSystem`] computes: the observations of groups of channels and the fused
//! scores of eqs. (8)-(9), from symbols (the planning model) or from real vectors (the world).

use super::*;
use crate::{Error, Result};
use smallvec::SmallVec;

impl DcSystem {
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
