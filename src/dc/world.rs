//! The world of held-out instances of the POMDP-DC: readings return the symbols of real vectors.

use super::*;
use crate::{Error, Result};
use datasets::{Dataset, Instance};
use discriminative::argmax;
use pomdp_core::{Generative, Step};
use rand::Rng;
use smallvec::SmallVec;
use std::sync::Arc;

/// The state of the world of held-out instances.
#[derive(Debug, Clone, PartialEq)]
pub struct DcWorldState {
    /// The instance's index.
    pub instance: usize,
    /// What the platform knows (as in the model).
    pub visible: DcVisible,
}

/// Held-out instances with the planning model's actions and observations: reading a channel returns
/// the symbol of the instance's real feature vector (the same every time), and the classify action
/// recognises by the classifiers' fused scores of the real vectors.
#[derive(Debug, Clone)]
pub struct DcWorld {
    pub(crate) sys: Arc<DcSystem>,
    pub(crate) data: Arc<Dataset>,
    pub(crate) groups: Vec<Vec<usize>>,
    pub(crate) actions: Vec<DcAct>,
    pub(crate) instances: Vec<Instance>,
    pub(crate) reward: DcReward,
    pub(crate) meta: MetaSymbols,
}

impl DcWorld {
    /// The world of `instances` of `data` with the actions of `model`.
    ///
    /// # Errors
    /// [`Error::InvalidInput`] for an instance without one sample per view, or naming a sample out
    /// of range.
    pub fn new(model: &DcModel, data: Arc<Dataset>, instances: Vec<Instance>) -> Result<Self> {
        for (i, inst) in instances.iter().enumerate() {
            if inst.samples.len() != data.n_views() || inst.samples.iter().any(|&s| s >= data.len()) {
                return Err(Error::input("instances", format!("instance {i} does not name one sample per view")));
            }
            if inst.class >= data.n_classes() {
                return Err(Error::input("instances", format!("instance {i} has class {}", inst.class)));
            }
        }
        Ok(DcWorld {
            sys: Arc::clone(&model.sys),
            data,
            groups: model.groups.clone(),
            actions: model.actions.clone(),
            instances,
            reward: model.reward,
            meta: model.meta,
        })
    }

    /// The instances.
    pub fn instances(&self) -> &[Instance] {
        &self.instances
    }

    /// The start state of instance `i`.
    pub fn start(&self, i: usize) -> DcWorldState {
        DcWorldState { instance: i, visible: DcVisible::default() }
    }

    /// The true class of a state's instance.
    pub fn class_of(&self, s: &DcWorldState) -> usize {
        self.instances[s.instance].class
    }

    /// The fused scores of the real vectors of the channels read by the first `actions` observe
    /// actions of `v` (all of them with `usize::MAX`).
    ///
    /// # Errors
    /// From [`DcSystem::real_scores`].
    pub fn real_scores(&self, instance: usize, v: &DcVisible, actions: usize) -> Result<Vec<f64>> {
        let inst = &self.instances[instance];
        let taken: Vec<&[usize]> = v.taken.iter().take(actions).map(|&a| self.groups[a as usize].as_slice()).collect();
        let mut channels: Vec<usize> = taken.iter().flat_map(|g| g.iter().copied()).collect();
        channels.sort_unstable();
        channels.dedup();
        let vectors: Vec<(usize, Vec<f64>)> =
            channels.into_iter().map(|k| (k, self.sys.channels[k].read_instance(&self.data, inst))).collect();
        self.sys.real_scores(&vectors, taken.into_iter())
    }
}

crate::common::recognition_pomdp!(DcWorld { State = DcWorldState, Action = DcAct, Observation = DcObs });

impl Generative for DcWorld {
    fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> DcWorldState {
        use rand::RngExt;
        self.start(rng.random_range(0..self.instances.len()))
    }

    fn step<R: Rng + ?Sized>(&self, s: &DcWorldState, a: &DcAct, _rng: &mut R) -> Step<DcWorldState, DcObs> {
        let mut next = s.clone();
        let inst = &self.instances[s.instance];
        let (observation, reward) = match *a {
            DcAct::Observe(g) if self.sys.joint_symbolized(&self.groups[g], self.meta).is_some() => {
                // The joint classifier's symbol of the real concatenated vector: the same value every
                // time the group is read.
                let group = &self.groups[g];
                let x: Vec<f64> =
                    group.iter().flat_map(|&k| self.sys.channels[k].read_instance(&self.data, inst)).collect();
                // Dataset values are finite and of the channels' lengths, so this cannot fail.
                let o = self.sys.joint_symbol(group, &x).unwrap_or(0);
                if group.iter().all(|&k| s.visible.symbol(k).is_none()) {
                    group.iter().for_each(|&k| next.visible.record(k, o));
                    next.visible.taken.push(g as u16);
                }
                (DcObs::Tuple(u32::from(o)), 0.0)
            }
            DcAct::Observe(g) => {
                let group = &self.groups[g];
                let syms: SmallVec<[u16; 4]> = group
                    .iter()
                    .map(|&k| {
                        s.visible.symbol(k).unwrap_or_else(|| {
                            let x = self.sys.channels[k].read_instance(&self.data, inst);
                            // Dataset values are finite and of the channel's length, so this cannot fail.
                            self.sys.symbol(k, &x).unwrap_or(0)
                        })
                    })
                    .collect();
                if group.iter().all(|&k| s.visible.symbol(k).is_none()) {
                    for (&k, &o) in group.iter().zip(&syms) {
                        next.visible.record(k, o);
                    }
                    next.visible.taken.push(g as u16);
                }
                (DcObs::Tuple(tuple_index(&self.sys.levels(group), &syms) as u32), 0.0)
            }
            DcAct::Classify => {
                let scores = self.real_scores(s.instance, &s.visible, usize::MAX).unwrap_or_else(|_| vec![0.0; 2]);
                next.visible.label = Some(argmax(&scores));
                (DcObs::Nothing, self.reward.of(&scores, inst.class))
            }
        };
        let terminal = next.visible.label.is_some();
        Step { next, observation, reward, terminal }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dc::system::tests::shared_nuisance;

    #[test]
    fn the_world_reads_the_joint_symbol_the_model_interprets() {
        let (data, train, instances, sys) = shared_nuisance();
        let groups = vec![vec![0], vec![1], vec![0, 1]];
        let m = DcModel::new(
            Arc::clone(&sys),
            &data,
            &train,
            &instances,
            groups,
            ObservationKind::HISTOGRAM,
            DcReward::PAPER,
        )
        .unwrap()
        .with_meta_symbols(MetaSymbols::JointClassifier)
        .unwrap();
        let world = DcWorld::new(&m, Arc::clone(&data), instances.clone()).unwrap();
        let mut r = <rand::rngs::StdRng as rand::SeedableRng>::seed_from_u64(0);
        let mut right = 0;
        for (i, inst) in instances.iter().enumerate() {
            let x = &data.samples()[inst.samples[0]].features[0];
            let step = world.step(&world.start(i), &DcAct::Observe(2), &mut r);
            let DcObs::Tuple(o) = step.observation else { panic!("no observation") };
            // The world's symbol is the joint classifier's on the instance's real features...
            assert_eq!(o, u32::from(sys.joint_symbol(&[0, 1], x).unwrap()));
            let scores = sys.joint_scorer(&[0, 1]).unwrap().score_vec(x).unwrap();
            assert_eq!(o as usize / 2, argmax(&scores));
            right += usize::from(o as usize / 2 == inst.class);
            // ...which the model records as it does, and reading again returns the same value.
            let v = m.advance(&DcVisible::default(), &DcAct::Observe(2), &step.observation);
            assert_eq!(step.next.visible, v);
            let again = world.step(&step.next, &DcAct::Observe(2), &mut r);
            assert_eq!(again.observation, step.observation);
            assert_eq!(again.next.visible, step.next.visible);
            // The real scores of the pair are its joint classifier's (eq. (9)).
            assert_eq!(world.real_scores(i, &v, usize::MAX).unwrap(), scores);
        }
        assert!(right as f64 >= 0.95 * instances.len() as f64);
    }
}
