//! The exact oracle against hand-computed values, the explicit path and the mixed path on the
//! smallest members of the recognition family (debug-mode sized).

use mcvi_solver::base::{BaseController, Handover, WithBase};
use mcvi_solver::family::{GreedyInformation, R_CORRECT, ReadingsBound, RecVisible, Recognition, RecognitionSpec};
use mcvi_solver::oracle::Oracle;
use mcvi_solver::{BeliefBound, HiddenBound, MixedBackend, SolverParams};
use pomdp_core::belief::MixedUpdater;
use pomdp_core::policy::BeliefPolicy;
use pomdp_core::{MixedBelief, MixedObservable, sim};

fn member(readings: usize, travel: usize, discount: f64, seed: u64) -> Recognition {
    Recognition::new(RecognitionSpec { readings, travel, discount, ..RecognitionSpec::smallest(seed) }).unwrap()
}

#[test]
fn without_readings_the_optimum_is_a_blind_label() {
    let m = member(0, 2, 1.0, 3);
    let exact = Oracle::new(&m).horizon(m.episode_bound()).solve_start().unwrap();
    assert!((exact.value - R_CORRECT / 2.0).abs() < 1e-12, "{exact:?}");
}

#[test]
fn one_reading_at_the_start_view_is_solved_by_hand() {
    // No travel: read the better feature once, then label the most likely class.
    let m = member(1, 0, 1.0, 5);
    let by_hand =
        (0..2).map(|k| (0..3).map(|l| 0.5 * m.row(0, 0, k)[l].max(m.row(1, 0, k)[l])).sum::<f64>()).fold(0.5, f64::max)
            * R_CORRECT;
    let exact = Oracle::new(&m).horizon(m.episode_bound()).solve_start().unwrap();
    assert!((exact.value - by_hand).abs() < 1e-9, "{} vs {by_hand}", exact.value);
}

#[test]
fn the_oracle_agrees_with_exact_value_iteration_on_the_explicit_model() {
    for seed in 0..3 {
        let m = member(2, 2, if seed == 1 { 0.95 } else { 1.0 }, seed);
        let exact = Oracle::new(&m).horizon(m.episode_bound()).solve_start().unwrap().value;
        let explicit = m.to_explicit().unwrap();
        let s = SolverParams::new().iterations(400).seed(2).check().unwrap().solve_explicit(&explicit).unwrap();
        // The explicit path's lower bound is an exact value of its graph: never above the optimum.
        assert!(s.lower_bound <= exact + 1e-9, "seed {seed}: L {} above the optimum {exact}", s.lower_bound);
        assert!(s.lower_bound >= 0.99 * exact, "seed {seed}: L {} vs optimum {exact}", s.lower_bound);
        assert!(s.upper_bound >= exact - 1e-9, "seed {seed}: U {} below the optimum {exact}", s.upper_bound);
    }
}

#[test]
fn the_mixed_path_from_the_blind_graph_reaches_the_optimum_and_brackets_it() {
    for seed in 0..3 {
        let m = member(2, 2, 1.0, seed);
        let exact = Oracle::new(&m).horizon(m.episode_bound()).solve_start().unwrap().value;
        let s = SolverParams::new()
            .iterations(300)
            .seed(4)
            .check()
            .unwrap()
            .solve_with(&m, MixedBackend::with_bound(ReadingsBound::new(&m)))
            .unwrap();
        assert!(s.upper_bound >= exact - 1e-9, "seed {seed}: U {} below the optimum {exact}", s.upper_bound);
        assert!(s.upper_bound < R_CORRECT, "seed {seed}: the bound never left r_c");
        // Exact node values and a stratified root: the lower bound is the graph's exact value.
        assert!(
            s.lower_bound <= exact + 1e-9 && s.lower_bound >= 0.99 * exact,
            "seed {seed}: L {} vs {exact}",
            s.lower_bound
        );
        let e = sim::evaluate(
            &m,
            &s.controller(),
            &sim::EvalParams { episodes: 4000, max_steps: 10, seed: 9 }.check().unwrap(),
        )
        .unwrap();
        assert!((e.mean - s.lower_bound).abs() < 3.0 * e.ci95 + 1e-9, "seed {seed}: {e:?} vs L {}", s.lower_bound);
    }
}

#[test]
fn the_readings_bound_is_admissible_at_every_belief_the_oracle_solves() {
    let m = member(2, 2, 1.0, 7);
    let bound = ReadingsBound::new(&m);
    let mut oracle = Oracle::new(&m).horizon(m.episode_bound());
    for readings in 0..=2u8 {
        for view in 0..4u8 {
            for p in [0.5, 0.7, 0.9, 0.99, 1.0] {
                let v = RecVisible { view, readings, travel: 1, done: false, taken: 0 };
                let b = [p, 1.0 - p];
                let exact = oracle.solve(&v, &b).unwrap().value;
                let u = bound.bound(&m, &v, &b);
                assert!(u >= exact - 1e-9, "{v:?} {b:?}: bound {u} below the optimum {exact}");
            }
        }
    }
}

#[test]
fn a_solve_from_the_greedy_base_is_not_below_the_base() {
    let m = member(2, 2, 1.0, 11);
    let rb = ReadingsBound::new(&m);
    let planning = WithBase::new(m.clone(), GreedyInformation, m.episode_bound() + 1);
    let bound = BeliefBound(
        move |v: &Handover<RecVisible>, b: &[f64]| {
            if v.done || v.inner.done { 0.0 } else { rb.value(v.inner.readings as usize, b) }
        },
    );
    let s = SolverParams::new()
        .iterations(60)
        .seed(3)
        .check()
        .unwrap()
        .solve_with(&planning, MixedBackend::with_bound(bound))
        .unwrap();
    let settings = sim::EvalParams { episodes: 6000, max_steps: 10, seed: 5 }.check().unwrap();
    let solved = sim::evaluate(&m, &BaseController::new(&planning, &s), &settings).unwrap();
    let greedy = BeliefPolicy::new(MixedUpdater, |m: &Recognition, b: &MixedBelief<RecVisible>| {
        GreedyInformation::choose(m, &b.visible, b.hidden())
    });
    let base = sim::evaluate(&m, &greedy, &settings).unwrap();
    assert!(solved.mean >= base.mean - 3.0 * (solved.ci95 + base.ci95), "solved {solved:?} vs base {base:?}");
}

#[test]
fn the_oracle_refuses_models_it_cannot_enumerate() {
    let m = member(1, 1, 1.0, 1);
    let planning = WithBase::new(m.clone(), GreedyInformation, 4);
    let v = planning.initial_visible(None);
    let b = planning.initial_hidden(&v);
    let err = Oracle::new(&planning).horizon(4).solve(&v, &b).unwrap_err();
    assert!(err.to_string().contains("enumerable"), "{err}");
}

#[test]
fn the_grid_bound_is_admissible_against_the_oracle_at_random_beliefs_and_budgets() {
    use mcvi_solver::family::RecognitionBound;
    use pomdp_core::rand::RngExt;
    for (seed, discount) in [(0, 1.0), (1, 0.95), (2, 0.8)] {
        let m = member(3, 2, discount, seed);
        let spec = *m.spec();
        let bound = RecognitionBound::new(&m);
        let mut rng = pomdp_core::rng::stream(9, seed);
        let mut tight = f64::INFINITY;
        for _ in 0..40 {
            let mut v: RecVisible = m.initial_visible(None);
            v.readings = rng.random_range(0..=spec.readings as u8);
            v.travel = rng.random_range(0..=spec.travel as u8);
            v.view = rng.random_range(0..spec.views as u8);
            let mut b: Vec<f64> = (0..spec.classes).map(|_| rng.random::<f64>() + 1e-3).collect();
            let z: f64 = b.iter().sum();
            b.iter_mut().for_each(|x| *x /= z);
            let exact = Oracle::new(&m).horizon(m.episode_bound()).solve(&v, &b).unwrap().value;
            let u = bound.bound(&m, &v, &b);
            assert!(u >= exact - 1e-9, "γ {discount}: U {u} below the optimum {exact} at {v:?}, {b:?}");
            tight = tight.min(u - exact);
        }
        // With no reading left the bound is the exact label value, so the closest gap is zero.
        assert!(tight < 1e-9, "γ {discount}: closest gap {tight}");
    }
}

#[test]
fn shallow_exact_node_values_are_the_same_for_any_thread_count_and_bracket_the_optimum() {
    let m = member(2, 2, 1.0, 1);
    let exact = Oracle::new(&m).horizon(m.episode_bound()).solve_start().unwrap().value;
    let solve = |threads: usize, depth: usize| {
        SolverParams::new()
            .iterations(60)
            .particles(40)
            .seed(4)
            .threads(threads)
            .check()
            .unwrap()
            .solve_with(&m, MixedBackend::with_bound(ReadingsBound::new(&m)).exact_depth(depth))
            .unwrap()
    };
    let (one, two) = (solve(1, 2), solve(2, 2));
    assert_eq!(one.lower_bound.to_bits(), two.lower_bound.to_bits());
    assert_eq!(one.graph.len(), two.graph.len());
    let trace = |s: &mcvi_solver::Solution<_>| {
        s.trace.iter().map(|t| (t.lower_bound.to_bits(), t.upper_bound.to_bits(), t.graph_nodes)).collect::<Vec<_>>()
    };
    assert_eq!(trace(&one), trace(&two));
    // Deep nodes are simulated, so L is an estimate; the graph's value is below the optimum.
    let e = sim::evaluate(
        &m,
        &one.controller(),
        &sim::EvalParams { episodes: 20_000, max_steps: 10, seed: 9 }.check().unwrap(),
    )
    .unwrap();
    assert!(e.mean <= exact + 3.0 * e.ci95, "{e:?} above the optimum {exact}");
    assert!(one.upper_bound >= exact - 1e-9 && e.mean >= 0.9 * exact, "{e:?}, U {} vs {exact}", one.upper_bound);
    // With every subtree allowed the values are exact again and L is the graph's value.
    let full = solve(1, usize::MAX);
    assert!(full.lower_bound <= exact + 1e-9 && full.lower_bound >= 0.99 * exact, "{} vs {exact}", full.lower_bound);
}
