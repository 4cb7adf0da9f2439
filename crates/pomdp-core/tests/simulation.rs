//! Simulation and evaluation: values, determinism across thread counts, recorded trajectories.

mod common;

use common::{Views, random_model};
use pomdp_core::belief::{MixedBelief, MixedUpdater};
use pomdp_core::policy::{BeliefPolicy, RandomPolicy};
use pomdp_core::sim::{self, EvalParams};
use pomdp_core::{Error, FiniteModel, Policy, Pomdp};

/// Observe twice at the most informative view, then classify by the posterior.
fn views_policy() -> impl Fn(&Views, &MixedBelief<Option<usize>>) -> usize + Clone + Send + Sync {
    |_, b| {
        let p = b.hidden();
        let best = b.most_likely();
        if p[best] > 0.85 {
            4 + best
        } else if b.visible != Some(0) && p[0] < 0.2 {
            // class 0 ruled out: view 1 separates classes 1 and 2
            if b.visible == Some(1) { 3 } else { 1 }
        } else if b.visible == Some(0) {
            3
        } else {
            0
        }
    }
}

#[test]
fn evaluation_is_identical_for_any_thread_count() {
    let views = Views::new();
    let policy = BeliefPolicy::new(MixedUpdater, views_policy());
    let settings = EvalParams { episodes: 3000, max_steps: 40, seed: 11 }.check().unwrap();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| sim::evaluate(&views, &policy, &settings).unwrap())
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(8));
    assert!(one.terminated_fraction > 0.99, "{one:?}");
    assert!(one.mean > 5.0, "the belief policy should classify well: {one:?}");
}

#[test]
fn a_constant_reward_chain_has_the_geometric_value() {
    let t = vec![vec![vec![1.0]]];
    let o = vec![vec![vec![1.0]]];
    let r = vec![vec![2.0]];
    let m = FiniteModel::from_dense(&t, &o, &r, vec![1.0], 0.9).unwrap();
    let e =
        sim::evaluate(&m, &RandomPolicy, &EvalParams { episodes: 5, max_steps: 10, seed: 0 }.check().unwrap()).unwrap();
    let expect = 2.0 * (1.0 - 0.9f64.powi(10)) / (1.0 - 0.9);
    assert!((e.mean - expect).abs() < 1e-12);
    assert_eq!(e.std_dev, 0.0);
    assert_eq!(e.mean_steps, 10.0);
    assert_eq!(e.terminated_fraction, 0.0);
}

#[test]
fn recorded_trajectories_add_up() {
    let m = random_model(4, 3, 3, 8);
    let mut rng = pomdp_core::rng::stream(4, 0);
    let traj = sim::record_episode(&m, &mut RandomPolicy, 25, &mut rng).unwrap();
    assert_eq!(traj.steps.len(), 25);
    let disc: f64 = traj.steps.iter().enumerate().map(|(t, s)| m.discount().powi(t as i32) * s.reward).sum();
    assert!((disc - traj.outcome.discounted_return).abs() < 1e-12);
    // The same stream gives the same episode.
    let mut rng = pomdp_core::rng::stream(4, 0);
    let again = sim::run_episode(&m, &mut RandomPolicy, 25, &mut rng).unwrap();
    assert_eq!(again, traj.outcome);
}

#[derive(Clone)]
struct Failing;
impl<M: Pomdp> Policy<M> for Failing {
    fn reset<R: rand::Rng + ?Sized>(&mut self, _: &M, _: Option<&M::Observation>, _: &mut R) -> pomdp_core::Result<()> {
        Ok(())
    }
    fn act<R: rand::Rng + ?Sized>(&mut self, m: &M, _: &mut R) -> M::Action {
        m.actions()[0].clone()
    }
    fn observe<R: rand::Rng + ?Sized>(
        &mut self,
        _: &M,
        _: &M::Action,
        _: &M::Observation,
        _: &mut R,
    ) -> pomdp_core::Result<()> {
        Err(Error::InvalidSetting { name: "test", value: "x".into(), reason: "fails on purpose" })
    }
}

#[test]
fn a_failing_episode_is_reported_by_index() {
    let m = random_model(3, 2, 2, 1);
    let e =
        sim::evaluate(&m, &Failing, &EvalParams { episodes: 10, max_steps: 5, seed: 0 }.check().unwrap()).unwrap_err();
    assert!(matches!(e, Error::EpisodeFailed { episode: 0, .. }), "{e}");
    let e = EvalParams { episodes: 0, max_steps: 5, seed: 0 }.check().unwrap_err();
    assert!(matches!(e, Error::InvalidSetting { name: "episodes", .. }));
}

/// A policy planned on one model runs in a world that differs from it: here the world's readings are
/// fixed per episode (like a real data instance, which returns the same value when read twice), while
/// the model believes each reading is drawn afresh.
#[derive(Debug)]
struct FixedReadings(Views);

impl Pomdp for FixedReadings {
    type State = ((usize, Option<usize>), [usize; 3]);
    type Action = usize;
    type Observation = usize;
    fn actions(&self) -> &[usize] {
        self.0.actions()
    }
    fn discount(&self) -> f64 {
        self.0.discount()
    }
    fn is_terminal(&self, s: &Self::State) -> bool {
        self.0.is_terminal(&s.0)
    }
}

impl pomdp_core::Generative for FixedReadings {
    fn initial_state<R: rand::Rng + ?Sized>(&self, rng: &mut R) -> Self::State {
        use rand::RngExt;
        let s = self.0.initial_state(rng);
        let readings = [0, 1, 2].map(|v| usize::from(rng.random_bool(self.0.p_one[s.0][v])));
        (s, readings)
    }
    fn initial_observation(&self, s: &Self::State) -> Option<usize> {
        self.0.initial_observation(&s.0)
    }
    fn step<R: rand::Rng + ?Sized>(
        &self,
        s: &Self::State,
        a: &usize,
        rng: &mut R,
    ) -> pomdp_core::Step<Self::State, usize> {
        let mut step = self.0.step(&s.0, a, rng);
        if *a == 3 {
            step.observation = s.1[s.0.1.unwrap()];
        }
        pomdp_core::Step {
            next: (step.next, s.1),
            observation: step.observation,
            reward: step.reward,
            terminal: step.terminal,
        }
    }
}

#[test]
fn a_policy_runs_in_a_world_other_than_its_model() {
    let views = Views::new();
    let world = FixedReadings(Views::new());
    let policy = BeliefPolicy::new(MixedUpdater, views_policy());
    let settings = EvalParams { episodes: 4000, max_steps: 40, seed: 3 }.check().unwrap();
    let in_model = sim::evaluate(&views, &policy, &settings).unwrap();
    let in_world = sim::evaluate_in(&world, &views, &policy, &settings).unwrap();
    // Repeated readings at one view carry no new information in the world, so the policy (which thinks
    // they do) classifies worse there than in its own model.
    assert!(in_world.mean < in_model.mean - 3.0 * (in_world.ci95 + in_model.ci95), "{in_world:?} vs {in_model:?}");
    let pool = rayon::ThreadPoolBuilder::new().num_threads(3).build().unwrap();
    assert_eq!(in_world, pool.install(|| sim::evaluate_in(&world, &views, &policy, &settings).unwrap()));
}

#[test]
fn episodes_from_given_starts_begin_there() {
    let views = Views::new();
    let policy = BeliefPolicy::new(MixedUpdater, views_policy());
    let starts: Vec<(usize, Option<usize>)> = (0..30).map(|i| (i % 3, Some(0))).collect();
    let settings = EvalParams { episodes: 1, max_steps: 40, seed: 9 }.check().unwrap(); // one episode per start: `episodes` is not used
    let outs =
        sim::simulate_starts_in(&views, &views, &policy, &starts, &settings, |i, o| (i, o.initial_state)).unwrap();
    for (k, (i, s0)) in outs.iter().enumerate() {
        assert_eq!((k, *s0), (*i, starts[k]));
    }
    let mut rng = pomdp_core::rng::stream(9, 4);
    let traj = sim::record_episode_in(&views, &views, &mut policy.clone(), Some(&starts[4]), 40, &mut rng).unwrap();
    assert_eq!(traj.outcome.initial_state, starts[4]);
    assert_eq!(traj.initial_observation, Some(3));
}
