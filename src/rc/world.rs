//! The world policies are evaluated in: held-out test instances of real (or generated) data.
//!
//! A test instance is one sample per view of one class (Sec. 4.1). Reading observe action `k` at view
//! `z` returns the quantized value of that sample's feature, so reading it twice returns the same
//! value: nothing is sampled from the learned observation model. Policies are planned on
//! [`crate::rc::RecognitionModel`] and run here through `pomdp_core::sim::simulate_starts_in`.

use std::sync::Arc;

use datasets::Dataset;
use pomdp_core::{Generative, Step};
use rand::{Rng, RngExt};

use crate::rc::{Act, Obs, ObserveSpec, RecognitionModel, Repeat, Visible};
use crate::{Error, Result};

/// One test instance: its class, initial view and the samples it reads.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct WorldInstance {
    /// The true class.
    pub class: usize,
    /// The view the platform starts at.
    pub initial_view: usize,
    /// With [`Repeat::SameValue`]: the sample seen at each view. With [`Repeat::FreshDraw`]: the
    /// samples that successive readings return, in order (the last repeats if readings run past it).
    pub samples: Vec<usize>,
}

/// The state of the world: which instance, and the same visible part as the model, plus the number of
/// readings per sensor (for the tables).
#[derive(Debug, Clone, PartialEq)]
pub struct WorldState {
    /// The instance's index.
    pub instance: usize,
    /// What the platform knows (as in the model).
    pub visible: Visible,
    /// Readings taken per sensor.
    pub per_sensor: Vec<u32>,
}

/// Held-out instances as a generative model with the planning model's actions and observations.
#[derive(Debug, Clone)]
pub struct InstanceWorld {
    pub(crate) data: Arc<Dataset>,
    pub(crate) specs: Vec<ObserveSpec>,
    pub(crate) actions: Vec<Act>,
    pub(crate) instances: Vec<WorldInstance>,
    pub(crate) reward_correct: f64,
    pub(crate) repeat: Repeat,
    /// The model whose posterior labels [`Act::ClassifyMap`] ([`InstanceWorld::with_labeller`]).
    pub(crate) labeller: Option<Arc<RecognitionModel>>,
}

impl InstanceWorld {
    /// A world over the (reduced) data set `data`, reading with `specs`, offering `actions` (the
    /// planning model's), over `instances`.
    ///
    /// # Errors
    /// [`Error::InvalidInput`] when an instance names a sample out of range, has no sample, or
    /// (with `SameValue`) not one sample per view; or when a spec names a sensor or feature the
    /// data lack.
    pub fn new(
        data: Arc<Dataset>,
        specs: Vec<ObserveSpec>,
        actions: Vec<Act>,
        instances: Vec<WorldInstance>,
        reward_correct: f64,
        repeat: Repeat,
    ) -> Result<Self> {
        for (i, inst) in instances.iter().enumerate() {
            if inst.samples.is_empty() {
                return Err(Error::input("instances", format!("instance {i} has no sample")));
            }
            if repeat == Repeat::SameValue && inst.samples.len() != data.n_views() {
                return Err(Error::input(
                    "instances",
                    format!("instance {i} has {} samples for {} views", inst.samples.len(), data.n_views()),
                ));
            }
            if let Some(&j) = inst.samples.iter().find(|&&j| j >= data.len()) {
                return Err(Error::input("instances", format!("instance {i} names sample {j} of {}", data.len())));
            }
            if inst.initial_view >= data.n_views() || inst.class >= data.n_classes() {
                return Err(Error::input("instances", format!("instance {i} has a view or class out of range")));
            }
        }
        for (k, s) in specs.iter().enumerate() {
            if data.sensors().get(s.sensor).is_none_or(|x| s.feature >= x.dim) {
                return Err(Error::input("specs", format!("observe action {k} ({}) is not in the data", s.name)));
            }
        }
        Ok(InstanceWorld { data, specs, actions, instances, reward_correct, repeat, labeller: None })
    }

    /// The world with `model`'s exact posterior over the readings taken labelling
    /// [`Act::ClassifyMap`] (as the planning model does). Without one, that action is paid NaN, so
    /// that a mean over the episodes shows the missing labeller instead of a plausible number.
    pub fn with_labeller(mut self, model: Arc<RecognitionModel>) -> Self {
        self.labeller = Some(model);
        self
    }

    /// The instances.
    pub fn instances(&self) -> &[WorldInstance] {
        &self.instances
    }

    /// The start state of instance `i`.
    pub fn start(&self, i: usize) -> WorldState {
        WorldState {
            instance: i,
            visible: Visible::at(self.instances[i].initial_view),
            per_sensor: vec![0; self.data.n_sensors()],
        }
    }

    /// The start states of all instances, in order.
    pub fn starts(&self) -> Vec<WorldState> {
        (0..self.instances.len()).map(|i| self.start(i)).collect()
    }

    /// The true class of the instance of a state.
    pub fn class_of(&self, s: &WorldState) -> usize {
        self.instances[s.instance].class
    }

    /// The symbol observe action `k` reads in state `s`.
    pub fn read(&self, s: &WorldState, k: usize) -> u16 {
        let inst = &self.instances[s.instance];
        let sample = match self.repeat {
            Repeat::SameValue => inst.samples[s.visible.view],
            Repeat::FreshDraw => inst.samples[(s.visible.readings as usize).min(inst.samples.len() - 1)],
        };
        let spec = &self.specs[k];
        let value = self.data.samples()[sample].features[spec.sensor][spec.feature];
        // Values are finite (checked by `Dataset::new`), so quantizing cannot fail.
        spec.quantizer.quantize(value).unwrap_or(0) as u16
    }

    pub(crate) fn slot(&self, view: usize, k: usize) -> u32 {
        (view * self.specs.len() + k) as u32
    }
}

crate::common::recognition_pomdp!(InstanceWorld { State = WorldState, Action = Act, Observation = Obs });

impl Generative for InstanceWorld {
    fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> WorldState {
        self.start(rng.random_range(0..self.instances.len()))
    }

    fn initial_observation(&self, s: &WorldState) -> Option<Obs> {
        Some(Obs::Start(s.visible.view))
    }

    fn step<R: Rng + ?Sized>(&self, s: &WorldState, a: &Act, _rng: &mut R) -> Step<WorldState, Obs> {
        let mut next = s.clone();
        let (observation, reward) = match *a {
            Act::Move(z) => {
                next.visible.view = z;
                (Obs::Nothing, 0.0)
            }
            Act::Observe(k) => {
                let sym = self.read(s, k);
                next.visible.readings += 1;
                next.per_sensor[self.specs[k].sensor] += 1;
                match self.repeat {
                    Repeat::SameValue => next.visible.record(self.slot(s.visible.view, k), sym),
                    Repeat::FreshDraw => next.visible.record_fresh(self.slot(s.visible.view, k), sym),
                }
                (Obs::Symbol(sym), 0.0)
            }
            Act::Classify(c) => {
                next.visible.label = Some(c);
                (Obs::Nothing, if c == self.class_of(s) { self.reward_correct } else { 0.0 })
            }
            Act::ClassifyMap => match &self.labeller {
                Some(m) => {
                    let c = m.map_label(&s.visible);
                    next.visible.label = Some(c);
                    (Obs::Nothing, if c == self.class_of(s) { self.reward_correct } else { 0.0 })
                }
                None => {
                    next.visible.label = Some(usize::MAX);
                    (Obs::Nothing, f64::NAN)
                }
            },
        };
        let terminal = next.visible.label.is_some();
        Step { next, observation, reward, terminal }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rc::model::tests::{two_view_model, two_view_parts};

    #[test]
    fn the_map_label_is_the_labellers_posterior_and_nan_without_one() {
        let (data, specs) = two_view_parts();
        let model = two_view_model(Repeat::SameValue).with_map_label();
        // Class 1, starting at view 1, where its sample 19 reads 0.98 (the top level).
        let instance = WorldInstance { class: 1, initial_view: 1, samples: vec![40 + 5, 60 + 19] };
        let world = |labelled: bool| {
            let w = InstanceWorld::new(
                Arc::clone(&data),
                specs.clone(),
                pomdp_core::Pomdp::actions(&model).to_vec(),
                vec![instance.clone()],
                10.0,
                Repeat::SameValue,
            )
            .unwrap();
            if labelled { w.with_labeller(Arc::new(model.clone())) } else { w }
        };
        let mut rng = pomdp_core::rng::stream(1, 0);
        let w = world(true);
        let read = w.step(&w.start(0), &Act::Observe(0), &mut rng);
        assert_eq!(read.observation, Obs::Symbol(3));
        let done = w.step(&read.next, &Act::ClassifyMap, &mut rng);
        assert!(done.terminal && done.reward == 10.0 && done.next.visible.label == Some(1));
        // Before any reading the prior ties, and ties go to class 0: wrong here.
        let blind = w.step(&w.start(0), &Act::ClassifyMap, &mut rng);
        assert_eq!((blind.reward, blind.next.visible.label), (0.0, Some(0)));
        let unlabelled = world(false);
        let lost = unlabelled.step(&unlabelled.start(0), &Act::ClassifyMap, &mut rng);
        assert!(lost.terminal && lost.reward.is_nan(), "{lost:?}");
    }
}
