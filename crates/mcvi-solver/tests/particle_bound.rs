//! The particle backend's belief-level bounds and sawtooth points are admissible: checked against the
//! exact optimum (from the explicit path, whose bounds are proved) on a small model whose steps are
//! deterministic given the state, where the particle backups are exact.

use mcvi_solver::backend::{ParticleBackend, ParticleBeliefBound, StateWise};
use mcvi_solver::{Backend, ExplicitBackend, SolverParams};
use pomdp_core::FiniteModel;
use pomdp_core::belief::ParticleBelief;
use pomdp_core::rng::derive_seed;

/// A hidden class among three (states 0-2) and an absorbing `done` (state 3). `ask0`/`ask1` (-1)
/// answer exactly whether the class is 0 / 1 (observation 1 for yes); `guess_c` pays 10 when right and
/// -5 when wrong and ends the episode. Every step is a deterministic function of (state, action).
fn twenty_questions(b0: [f64; 3]) -> FiniteModel {
    let (ns, na, no) = (4, 5, 2);
    let mut t = vec![vec![vec![0.0; ns]; ns]; na];
    let mut o = vec![vec![vec![0.0; no]; ns]; na];
    let mut r = vec![vec![0.0; na]; ns];
    for a in 0..na {
        for s in 0..ns {
            let next = if a >= 2 || s == 3 { if a < 2 { s } else { 3 } } else { s };
            t[a][s][next] = 1.0;
            let yes = a < 2 && s == a;
            o[a][s][usize::from(yes)] = 1.0;
            if s < 3 {
                r[s][a] = if a < 2 {
                    -1.0
                } else if a - 2 == s {
                    10.0
                } else {
                    -5.0
                };
            }
        }
    }
    FiniteModel::from_dense(&t, &o, &r, vec![b0[0], b0[1], b0[2], 0.0], 0.95).unwrap().with_absorbing_terminal()
}

/// V*(b) from the explicit path: both of its bounds are admissible, and it closes the gap here.
fn optimum(b: [f64; 3]) -> f64 {
    let m = twenty_questions(b);
    let s = SolverParams::new().iterations(400).target_gap(1e-7).check().unwrap().solve_explicit(&m).unwrap();
    assert!(s.upper_bound - s.lower_bound < 1e-5, "{b:?}: {} .. {}", s.lower_bound, s.upper_bound);
    s.lower_bound
}

/// The root belief a solve with `root_samples` samples of b0 and seed 0 starts from (the solver draws
/// sample i from `stream(derive_seed(seed, 3), i)`), as class frequencies: the belief the solve's
/// bounds are about.
fn sampled_root(m: &FiniteModel, root_samples: usize) -> [f64; 3] {
    let backend = ParticleBackend::new(|_s: &usize| 0.0);
    let samples = Backend::<FiniteModel>::root_samples(&backend, m, root_samples, derive_seed(0, 3));
    let mut b = [0.0; 3];
    for (s, _, w) in samples {
        b[s] += w;
    }
    b
}

fn belief(b: [f64; 3]) -> ParticleBelief<usize> {
    ParticleBelief::weighted(vec![0, 1, 2], b.to_vec()).unwrap()
}

/// QMDP from the explicit backend as a belief-level bound: max_a Σ_s b(s) Q(s, a).
fn qmdp_bound(m: &FiniteModel) -> impl Fn(&ParticleBelief<usize>) -> f64 + Sync + use<> {
    let e = ExplicitBackend::new(m).unwrap();
    let q: Vec<Vec<f64>> = (0..4).map(|s| (0..5).map(|a| e.q_value(s, a)).collect()).collect();
    move |b: &ParticleBelief<usize>| (0..5).map(|a| b.expectation(|&s| q[s][a])).fold(f64::NEG_INFINITY, f64::max)
}

#[test]
fn the_known_optimum_of_the_test_model() {
    // ask0; if no, ask1; then name the class: -1 + 0.95 (10/3 + 2/3 (-1 + 0.95 * 10)).
    let v = optimum([1.0 / 3.0; 3]);
    assert!((v - (-1.0 + 0.95 * (10.0 / 3.0 + 2.0 / 3.0 * (-1.0 + 9.5)))).abs() < 1e-6, "{v}");
}

#[test]
fn sawtooth_points_at_exact_values_never_cut_below_the_optimum() {
    let m = twenty_questions([1.0 / 3.0; 3]);
    let mut backend = ParticleBackend::with_bound(ParticleBeliefBound(qmdp_bound(&m))).with_sawtooth();
    let recorded = [[1.0 / 3.0; 3], [0.6, 0.3, 0.1], [0.1, 0.1, 0.8], [0.5, 0.5, 0.0]];
    let mut learnt = 0;
    for b in recorded {
        let v = optimum(b);
        // A value no lower than the bound already there teaches nothing and is not kept.
        if v < backend.upper_bound(&m, &belief(b)) - 1e-9 {
            learnt += 1;
        }
        backend.record_upper(&m, &belief(b), v);
        let u = backend.upper_bound(&m, &belief(b));
        assert!((u - v).abs() < 1e-9, "at a recorded belief {b:?} the bound is the value {v}, got {u}");
    }
    assert!(learnt >= 2 && backend.learnt().len() == learnt, "{learnt} {}", backend.learnt().len());
    let mut tightened = 0;
    for i in 0..=10 {
        for j in 0..=(10 - i) {
            let b = [i as f64 / 10.0, j as f64 / 10.0, (10 - i - j) as f64 / 10.0];
            let (u, v) = (backend.upper_bound(&m, &belief(b)), optimum(b));
            assert!(u >= v - 1e-9, "at {b:?} the bound {u} is below the optimum {v}");
            let h = qmdp_bound(&m)(&belief(b));
            if u < h - 1e-6 {
                tightened += 1;
            }
        }
    }
    assert!(tightened >= 10, "the points tightened the QMDP bound at only {tightened} of 66 beliefs");
}

#[test]
fn particle_solves_with_a_belief_bound_stay_above_the_optimum_and_tighten() {
    for b0 in [[1.0 / 3.0; 3], [0.6, 0.3, 0.1]] {
        let m = twenty_questions(b0);
        let v = optimum(sampled_root(&m, 300));
        let solver = SolverParams::new().iterations(60).particles(64).root_samples(300).horizon(10).check().unwrap();
        let h = qmdp_bound(&m);
        let h0 = h(&belief(sampled_root(&m, 300)));
        let with_points = ParticleBackend::with_bound(ParticleBeliefBound(h)).with_sawtooth();
        let s = solver.solve_with(&m, with_points).unwrap();
        for e in &s.trace {
            assert!(
                e.upper_bound >= v - 1e-6,
                "{b0:?}: U(b0) {} below the optimum {v} at trial {}",
                e.upper_bound,
                e.iteration
            );
        }
        assert!(s.upper_bound < h0 - 0.5, "{b0:?}: the bound stayed at {} (QMDP {h0})", s.upper_bound);
        assert!(s.upper_bound - v < 0.05, "{b0:?}: U(b0) {} is far from the optimum {v}", s.upper_bound);
        assert!(
            s.lower_bound <= s.upper_bound + 1e-9 && v - s.lower_bound < 0.05,
            "{b0:?}: L(b0) {} against {v}",
            s.lower_bound
        );
    }
}

#[test]
fn the_state_wise_bound_with_sawtooth_closes_the_gap_from_the_trivial_bound() {
    let m = twenty_questions([1.0 / 3.0; 3]);
    let v = optimum(sampled_root(&m, 300));
    let solver = SolverParams::new().iterations(200).particles(64).root_samples(300).horizon(10).check().unwrap();
    let s = solver.solve_with(&m, ParticleBackend::with_bound(StateWise(|_s: &usize| 10.0)).with_sawtooth()).unwrap();
    assert!(s.trace.iter().all(|e| e.upper_bound >= v - 1e-6), "some U(b0) is below {v}");
    assert!(s.upper_bound < v + 0.05, "U(b0) {} stayed far above the optimum {v}", s.upper_bound);
}
