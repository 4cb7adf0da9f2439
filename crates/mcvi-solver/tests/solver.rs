//! End-to-end tests of the solver on Tiger and a small mixed-observability sensing model.

mod common;

use common::{Act, Sensing, tiger};
use mcvi_solver::backend::sampled_reward_bound;
use mcvi_solver::{PolicyGraph, Solution, SolverParams};
use pomdp_core::{MixedObservable, sim};

fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(f)
}

fn solve_tiger(iterations: usize, seed: u64) -> Solution<usize> {
    SolverParams::new().iterations(iterations).seed(seed).check().unwrap().solve_explicit(&tiger()).unwrap()
}

fn solve_sensing(iterations: usize, seed: u64) -> Solution<usize> {
    let m = Sensing::new(3);
    SolverParams::new()
        .iterations(iterations)
        .particles(60)
        .root_samples(300)
        .horizon(8)
        .seed(seed)
        .check()
        .unwrap()
        .solve_mixed(&m, |_s: &<Sensing as pomdp_core::Pomdp>::State| 10.0)
        .unwrap()
}

#[test]
fn tiger_bounds_bracket_the_evaluated_value() {
    let s = solve_tiger(40, 3);
    assert!(s.lower_bound <= s.upper_bound + 1e-9, "{} > {}", s.lower_bound, s.upper_bound);
    // The optimum is 19.37 (SARSOP); a few dozen trials get close.
    assert!(s.lower_bound > 17.0, "lower bound {}", s.lower_bound);
    let e = sim::evaluate(
        &tiger(),
        &s.controller(),
        &sim::EvalParams { episodes: 4000, max_steps: s.horizon, seed: 11 }.check().unwrap(),
    )
    .unwrap();
    assert!(
        (e.mean - s.lower_bound).abs() < 3.0 * e.ci95 + 0.2,
        "evaluated {} ± {} vs lower bound {}",
        e.mean,
        e.ci95,
        s.lower_bound
    );
    assert!(e.mean < s.upper_bound + 3.0 * e.ci95);
}

#[test]
fn lower_bound_never_decreases() {
    for s in [solve_tiger(25, 5), solve_sensing(15, 5)] {
        for w in s.trace.windows(2) {
            assert!(w[1].lower_bound >= w[0].lower_bound - 1e-9, "{:?} then {:?}", w[0], w[1]);
            assert!(w[1].upper_bound <= w[0].upper_bound + 1e-9, "{:?} then {:?}", w[0], w[1]);
            assert!(w[1].graph_nodes >= w[0].graph_nodes);
        }
    }
}

#[test]
fn same_seed_same_graph_for_1_2_and_8_threads() {
    let tiger_json: Vec<String> =
        [1, 2, 8].iter().map(|&n| in_pool(n, || solve_tiger(12, 9).graph.to_json())).collect();
    assert_eq!(tiger_json[0], tiger_json[1]);
    assert_eq!(tiger_json[0], tiger_json[2]);
    let sensing_json: Vec<String> =
        [1, 2, 8].iter().map(|&n| in_pool(n, || solve_sensing(8, 9).graph.to_json())).collect();
    assert_eq!(sensing_json[0], sensing_json[1]);
    assert_eq!(sensing_json[0], sensing_json[2]);
    // The `threads` setting builds its own pool and must agree too.
    let own = SolverParams::new().iterations(12).seed(9).threads(2).check().unwrap().solve_explicit(&tiger()).unwrap();
    assert_eq!(own.graph.to_json(), tiger_json[0]);
    // A different seed is a different run (the particle backend samples).
    let particles = |seed| {
        let p = SolverParams::new().iterations(4).particles(30).root_samples(100).horizon(40).max_depth(6).seed(seed);
        p.check().unwrap().solve_generative(&tiger(), |_s: &usize| 200.0).unwrap()
    };
    let (a, b) = (particles(1), particles(2));
    assert_ne!(a.graph.to_json(), b.graph.to_json());
}

#[test]
fn sensing_policy_beats_guessing_and_starts_by_view() {
    let m = Sensing::new(3);
    let s = solve_sensing(30, 1);
    eprintln!("{:?} after {} trials ({:?})", s.trace.last(), s.iterations, s.stop);
    // Guessing at once earns 10/3; sensing first must do better.
    assert!(s.lower_bound > 5.0, "lower bound {}", s.lower_bound);
    assert!(s.upper_bound <= 10.0 + 1e-9);
    assert_eq!(s.graph.start_nodes().len(), 3, "one start node per initial view");
    let e = sim::evaluate(
        &m,
        &s.controller(),
        &sim::EvalParams { episodes: 4000, max_steps: 10, seed: 4 }.check().unwrap(),
    )
    .unwrap();
    assert!(
        e.mean > 5.0 && (e.mean - s.lower_bound).abs() < 3.0 * e.ci95 + 0.3,
        "evaluated {} ± {}, lower bound {}",
        e.mean,
        e.ci95,
        s.lower_bound
    );
    assert_eq!(e.terminated_fraction, 1.0);
    // The graph never classifies with budget left unused only if that pays; at least it senses once.
    let first = s.graph.node(s.graph.start_node(Some(&0))).action;
    assert!(!matches!(m.actions_list()[first], Act::Classify(_)), "it classifies blind");
}

trait ActionsList {
    fn actions_list(&self) -> &[Act];
}
impl ActionsList for Sensing {
    fn actions_list(&self) -> &[Act] {
        pomdp_core::Pomdp::actions(self)
    }
}

#[test]
fn particle_backend_solves_tiger_as_a_generative_model() {
    let m = tiger();
    let bound = sampled_reward_bound(&m, 200, 100, 0);
    assert!(bound >= 10.0 * 19.0, "bound {bound}");
    let s = SolverParams::new()
        .iterations(10)
        .particles(60)
        .horizon(60)
        .max_depth(8)
        .seed(2)
        .check()
        .unwrap()
        .solve_generative(&m, move |_s: &usize| bound)
        .unwrap();
    let e = sim::evaluate(
        &m,
        &s.controller(),
        &sim::EvalParams { episodes: 3000, max_steps: 100, seed: 5 }.check().unwrap(),
    )
    .unwrap();
    // Better than every blind policy: listening for 60 steps earns -19.1, opening a door -45 a step.
    assert!(e.mean > -15.0, "evaluated {} ± {}", e.mean, e.ci95);
    assert!(s.lower_bound > -19.0, "lower bound {}", s.lower_bound);
}

#[test]
fn policy_json_round_trips_and_bad_graphs_are_rejected() {
    let s = solve_sensing(5, 3);
    let json = s.graph.to_json();
    let back: PolicyGraph<usize> = PolicyGraph::from_json(&json).unwrap();
    assert_eq!(back, s.graph);
    assert_eq!(back.start_node(Some(&2)), s.graph.start_node(Some(&2)));
    let broken = json.replacen("\"default_start\": ", "\"default_start\": 99999", 1);
    let err = PolicyGraph::<usize>::from_json(&broken).unwrap_err();
    assert!(err.to_string().contains("default start"), "{err}");
    let err = PolicyGraph::<usize>::from_json("{\"nodes\": [").unwrap_err();
    assert!(matches!(err, mcvi_solver::Error::PolicyFile { line: 1, .. }), "{err}");
    let dot = s.graph.to_dot(|a| format!("{:?}", Sensing::new(3).actions_list()[a]), |o| o.to_string());
    assert!(dot.contains("Classify"));
}

#[test]
fn mixed_initial_belief_is_exact() {
    let m = Sensing::new(2);
    let b = pomdp_core::MixedBelief::initial(&m, Some(&1)).unwrap();
    assert_eq!(b.visible.view, 1);
    assert_eq!(m.hidden_count(), 3);
}
