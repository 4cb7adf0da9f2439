//! The paper's model, world and baselines on a small synthetic data set.

use std::sync::Arc;

use activerec::common::SolveParams;

use activerec::rc::{
    self, Act, Budget, Consumption, Heuristic, HeuristicPolicy, Obs, RecognitionSetup, Scenario, mean_move_distance,
};

use datasets::features::{PipelineParams, QuantizerSpec, Scaling};
use datasets::synthetic::{self, VehicleParams};
use dubins::Scene;
use pomdp_core::{Generative, MixedObservable, Pomdp};
use proptest::prelude::*;
use rand::SeedableRng;
use resource_constraints::Resource;

fn small_setup() -> RecognitionSetup {
    let cfg = VehicleParams {
        name: "small".into(),
        n_classes: 3,
        n_views: 4,
        dim: 16,
        samples_per_cell: 24,
        noise: 0.7,
        ..VehicleParams::mstar_like()
    };
    let mut rng = rand::rngs::StdRng::seed_from_u64(4);
    let raw = synthetic::vehicles(&cfg.check().unwrap(), &mut rng).unwrap();
    let config = PipelineParams {
        scaling: Scaling::Standardize,
        pca_dims: Some(4),
        quantizer: QuantizerSpec::Uniform { bits: 2 },
    };
    RecognitionSetup::fit(&raw, &config.check().unwrap(), 0.5, 1.0, &mut rng).unwrap()
}

fn scenario(setup: &RecognitionSetup, observations: u64, test: usize) -> Scenario {
    let mut rng = rand::rngs::StdRng::seed_from_u64(5);
    let test = setup.instances(&setup.split.test, test, &mut rng).unwrap();
    let tuning = setup.instances(&setup.split.train, 20, &mut rng).unwrap();
    let scene = Scene::new(800.0, 234.0, 1000.0, 6000.0, 4).unwrap();
    let budgets = vec![
        Budget {
            resource: Resource::continuous("distance", "m", scene.distance_budget()).unwrap(),
            consumption: Consumption::Distance(Arc::new(scene.distance_matrix().unwrap())),
        },
        Budget {
            resource: Resource::integer("observations", "count", observations).unwrap(),
            consumption: Consumption::Observations,
        },
    ];
    Scenario::builder(setup).budgets(budgets).test(test).tuning(tuning).build().unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// The visible part the agent tracks (next_visible) is what the model's step produces, every
    /// observation it produces has positive likelihood under the true class, and a repeated reading
    /// returns the value read before.
    #[test]
    fn model_step_and_belief_kernels_agree(seed in any::<u64>(), actions in proptest::collection::vec(0usize..11, 1..20)) {
        let setup = small_setup();
        let s = scenario(&setup, 6, 1);
        let m = &s.base;
        let mut rng = pomdp_core::rng::stream(seed, 0);
        let mut state = m.initial_state(&mut rng);
        let mut reads = std::collections::HashMap::new();
        for a in actions {
            if m.is_terminal(&state) {
                break;
            }
            let act = m.actions()[a % m.actions().len()];
            let step = m.step(&state, &act, &mut rng);
            prop_assert_eq!(&m.next_visible(&state.visible, &act, &step.observation), &step.next.visible);
            prop_assert!(m.hidden_likelihood(&state.visible, &act, state.class, &step.observation) > 0.0);
            if let (Act::Observe(k), Obs::Symbol(sym)) = (act, step.observation) {
                let before = reads.insert((state.visible.view, k), sym);
                prop_assert!(before.is_none() || before == Some(sym), "a repeated reading changed");
            }
            state = step.next;
        }
    }
}

#[test]
fn the_world_returns_the_instances_own_values() {
    let setup = small_setup();
    let s = scenario(&setup, 6, 5);
    let world = s.world.inner();
    for start in world.starts() {
        let mut rng = pomdp_core::rng::stream(1, 1);
        let first = world.step(&start, &Act::Observe(1), &mut rng);
        let again = world.step(&first.next, &Act::Observe(1), &mut rng);
        assert_eq!(first.observation, again.observation);
        assert_eq!(again.next.per_sensor[0], 2);
    }
}

#[test]
fn baselines_respect_the_budgets_and_information_helps() {
    let setup = small_setup();
    let s = scenario(&setup, 4, 300);
    let d = mean_move_distance(&s.model);
    let infor = rc::evaluate(&s, &HeuristicPolicy::new(Heuristic::Infor, d), 3).unwrap();
    let random = rc::evaluate(&s, &HeuristicPolicy::new(Heuristic::Random, d), 3).unwrap();
    let nearest = rc::evaluate(&s, &HeuristicPolicy::new(Heuristic::Nearest, d), 3).unwrap();
    for out in [&infor, &random, &nearest] {
        assert!(out.outcomes.iter().all(|o| !o.depleted), "a baseline depleted a budget");
        assert!(out.outcomes.iter().all(|o| o.per_sensor[0] <= 4));
    }
    assert!(infor.accuracy() > random.accuracy() + 0.05, "infor {} random {}", infor.accuracy(), random.accuracy());
    // Nearest reads once per view, so with 4 readings and 4 views it moves (spends distance) and,
    // as the views are visited nearest first, it spends less than Infor does.
    let row = nearest.row(&s, "test", "small", "Nearest", None);
    let infor_row = infor.row(&s, "test", "small", "Infor", None);
    assert!(row.remaining["distance"] < 6000.0, "{row:?}");
    assert!(row.remaining["distance"] >= infor_row.remaining["distance"], "{row:?} {infor_row:?}");
}

#[test]
fn evaluation_and_solves_do_not_depend_on_the_thread_count() {
    let setup = small_setup();
    let s = scenario(&setup, 3, 60);
    let settings = SolveParams { iterations: 3, particles: 12, horizon: 12, seed: 1, bound_work: 1e5 };
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(|| {
            let base = activerec::rc::RcBase::new(Heuristic::Infor, mean_move_distance(&s.model));
            let (ctrl, _) = rc::solve_rc(&s, &settings, base).unwrap();
            let out = rc::evaluate(&s, &ctrl, 9).unwrap();
            (format!("{:?}", ctrl.graph().nodes()), out)
        })
    };
    let (g1, o1) = run(1);
    let (g2, o2) = run(2);
    assert_eq!(g1, g2);
    assert_eq!(o1, o2);
}

/// Reads the first observe action twice at the initial view, then names class 0.
#[derive(Clone)]
struct ReadThenSayZero {
    step: usize,
}

impl pomdp_core::Policy<activerec::rc::RcModel> for ReadThenSayZero {
    fn reset<R: rand::Rng + ?Sized>(
        &mut self,
        _: &activerec::rc::RcModel,
        _: Option<&resource_constraints::RcObservation<Obs>>,
        _: &mut R,
    ) -> pomdp_core::Result<()> {
        self.step = 0;
        Ok(())
    }
    fn act<R: rand::Rng + ?Sized>(&mut self, _: &activerec::rc::RcModel, _: &mut R) -> Act {
        self.step += 1;
        if self.step <= 2 { Act::Observe(self.step - 1) } else { Act::Classify(0) }
    }
    fn observe<R: rand::Rng + ?Sized>(
        &mut self,
        _: &activerec::rc::RcModel,
        _: &Act,
        _: &resource_constraints::RcObservation<Obs>,
        _: &mut R,
    ) -> pomdp_core::Result<()> {
        Ok(())
    }
}

#[test]
fn map_label_names_the_posteriors_class_without_changing_what_is_read() {
    let setup = small_setup();
    let s = scenario(&setup, 4, 300);
    let raw = rc::evaluate(&s, &ReadThenSayZero { step: 0 }, 2).unwrap();
    let map = rc::evaluate(&s, &activerec::rc::MapLabel::new(ReadThenSayZero { step: 0 }), 2).unwrap();
    for (a, b) in raw.outcomes.iter().zip(&map.outcomes) {
        assert_eq!((a.steps, &a.per_sensor, &a.remaining), (b.steps, &b.per_sensor, &b.remaining));
    }
    assert!(map.accuracy() > raw.accuracy() + 0.1, "map {} raw {}", map.accuracy(), raw.accuracy());
}

/// The exhaustive choice of a greedy rule over `candidates` (every gain computed), the reference for
/// the pruned search of `rc::choose`.
fn exhaustive(rule: Heuristic, reference: f64, s: &Scenario, b: &activerec::rc::RcBelief) -> Act {
    use activerec::rc::{candidates, classify};
    let sensor = match rule {
        Heuristic::LowestMemory { sensor } => Some(sensor),
        _ => None,
    };
    let mut cands: Vec<_> = candidates(&s.model, b, sensor).into_iter().filter(|c| c.gain > 1e-9).collect();
    if cands.is_empty() {
        return classify(b);
    }
    if matches!(rule, Heuristic::Nearest | Heuristic::LowestMemory { .. }) {
        // One reading per view: views not visited yet first.
        let k = s.model.inner().observation_model().specs().len() as u32;
        let visited = |view: usize| b.visible.inner.seen.iter().any(|&(slot, _)| (slot / k) as usize == view);
        if cands.iter().any(|c| !visited(c.view)) {
            cands.retain(|c| !visited(c.view));
        }
    }
    let key = |c: &activerec::rc::Candidate| match rule {
        Heuristic::Infor => (c.gain, -c.distance),
        Heuristic::InforNearest { weight } => (c.gain - weight * c.distance / reference, -c.distance),
        _ => (-c.distance, c.gain),
    };
    let mut best = 0;
    for (i, c) in cands.iter().enumerate() {
        if key(c) > key(&cands[best]) {
            best = i;
        }
    }
    let c = cands[best];
    if c.view == b.visible.inner.view { Act::Observe(c.k) } else { Act::Move(c.view) }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// The pruned greedy search picks exactly what the exhaustive one does, all along episodes of
    /// every rule, and the base policy's belief (from the readings kept) is the tracked posterior.
    #[test]
    fn pruned_greedy_choice_is_the_exhaustive_one(seed in 0u64..1000, rule_index in 0usize..4, w in 0.0f64..2.0) {
        let setup = small_setup();
        let s = scenario(&setup, 6, 4);
        let d = mean_move_distance(&s.model);
        let rule = [Heuristic::Infor, Heuristic::Nearest, Heuristic::InforNearest { weight: w }, Heuristic::LowestMemory { sensor: 0 }][rule_index];
        let mut rng = pomdp_core::rng::stream(seed, 0);
        let mut state = s.model.initial_state(&mut rng);
        let o0 = s.model.initial_observation(&state);
        let mut b = pomdp_core::belief::MixedBelief::initial(&s.model, o0.as_ref()).unwrap();
        for _ in 0..10 {
            if s.model.is_terminal(&state) {
                break;
            }
            let fast = activerec::rc::choose(rule, d, &s.model, &b, &mut rng);
            prop_assert_eq!(fast, exhaustive(rule, d, &s, &b));
            let from_readings = activerec::rc::RcBase::belief(&s.model, &b.visible);
            for (x, y) in from_readings.hidden().iter().zip(b.hidden()) {
                prop_assert!((x - y).abs() < 1e-9, "{:?} vs {:?}", from_readings.hidden(), b.hidden());
            }
            let step = s.model.step(&state, &fast, &mut rng);
            b = b.update(&s.model, &fast, &step.observation).unwrap();
            state = step.next;
        }
    }
}

/// A scenario of `small_setup` with distance budget `distance` and 4 readings.
fn scenario_with_distance(setup: &RecognitionSetup, distance: f64) -> Scenario {
    let mut rng = rand::rngs::StdRng::seed_from_u64(5);
    let test = setup.instances(&setup.split.test, 200, &mut rng).unwrap();
    let tuning = setup.instances(&setup.split.train, 20, &mut rng).unwrap();
    let scene = Scene::new(800.0, 234.0, 1000.0, distance, 4).unwrap();
    let budgets = vec![
        Budget {
            resource: Resource::continuous("distance", "m", distance).unwrap(),
            consumption: Consumption::Distance(Arc::new(scene.distance_matrix().unwrap())),
        },
        Budget {
            resource: Resource::integer("observations", "count", 4).unwrap(),
            consumption: Consumption::Observations,
        },
    ];
    Scenario::builder(setup).budgets(budgets).test(test).tuning(tuning).build().unwrap()
}

#[test]
fn the_papers_infor_is_infor_when_everything_fits_and_stops_early_when_travel_binds() {
    let setup = small_setup();
    // Every move fits: the paper's rule and ours read the same and label the same.
    let s = scenario_with_distance(&setup, 1e9);
    let d = mean_move_distance(&s.model);
    let ours = rc::evaluate(&s, &HeuristicPolicy::new(Heuristic::Infor, d), 3).unwrap();
    let papers = rc::evaluate(&s, &HeuristicPolicy::new(Heuristic::PaperInfor, d), 3).unwrap();
    assert_eq!(ours, papers);
    // Travel binds (no move fits): ours reads at the start view; the paper's stops as soon as the
    // most informative reading is elsewhere, so it never reads more, and never depletes a budget.
    let s = scenario_with_distance(&setup, 1.0);
    let ours = rc::evaluate(&s, &HeuristicPolicy::new(Heuristic::Infor, d), 3).unwrap();
    let papers = rc::evaluate(&s, &HeuristicPolicy::new(Heuristic::PaperInfor, d), 3).unwrap();
    let readings = |o: &rc::Outcomes| o.outcomes.iter().map(|x| x.per_sensor[0]).sum::<u32>();
    assert!(papers.outcomes.iter().all(|o| !o.depleted));
    assert!(readings(&papers) < readings(&ours), "{} vs {}", readings(&papers), readings(&ours));
    for (p, o) in papers.outcomes.iter().zip(&ours.outcomes) {
        assert!(p.per_sensor[0] <= o.per_sensor[0]);
    }
}

/// The base rule alone as a controller (what the fold guard runs on test where the graphs lose on
/// the folds) takes the same decisions as the greedy rule, episode by episode.
#[test]
fn the_base_rule_alone_is_the_greedy_rule() {
    let setup = small_setup();
    let s = scenario(&setup, 4, 120);
    let d = mean_move_distance(&s.model);
    for rule in [Heuristic::Infor, Heuristic::Nearest, Heuristic::InforNearest { weight: 0.3 }] {
        let alone = rc::base_controller(&s.model, activerec::rc::RcBase::new(rule, d)).unwrap();
        assert!(alone.is_base_alone());
        let greedy = rc::evaluate(&s, &HeuristicPolicy::new(rule, d), 5).unwrap();
        assert_eq!(rc::evaluate(&s, &alone, 5).unwrap(), greedy, "{rule:?}");
    }
}
