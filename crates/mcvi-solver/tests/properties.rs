//! Invariants on random small explicit models.

use mcvi_solver::{Backend, ExplicitBackend, PolicyGraph, SolverParams};
use pomdp_core::{Explicit, FiniteModel};
use proptest::prelude::*;

fn model_strategy() -> impl Strategy<Value = FiniteModel> {
    (2usize..4, 2usize..4, 2usize..3, 0.5f64..0.9).prop_flat_map(|(ns, na, no, gamma)| {
        let rows = |n: usize, len: usize| proptest::collection::vec(proptest::collection::vec(0.01f64..1.0, len), n);
        (
            proptest::collection::vec(rows(ns, ns), na),
            proptest::collection::vec(rows(ns, no), na),
            proptest::collection::vec(proptest::collection::vec(-5.0f64..5.0, na), ns),
            proptest::collection::vec(0.01f64..1.0, ns),
            Just(gamma),
        )
            .prop_map(|(t, o, r, b0, gamma)| {
                let norm = |v: &Vec<f64>| -> Vec<f64> {
                    let s: f64 = v.iter().sum();
                    v.iter().map(|x| x / s).collect()
                };
                let t: Vec<Vec<Vec<f64>>> = t.iter().map(|a| a.iter().map(norm).collect()).collect();
                let o: Vec<Vec<Vec<f64>>> = o.iter().map(|a| a.iter().map(norm).collect()).collect();
                FiniteModel::from_dense(&t, &o, &r, norm(&b0), gamma).unwrap()
            })
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// With exact node values and b0 enumerated, L(b0) is the exact value of the graph (up to the
    /// L-step truncation, below 0.01) and U(b0) bounds the optimum: they stay ordered, and neither
    /// moves the wrong way across trials.
    #[test]
    fn bounds_are_ordered_and_monotone(m in model_strategy(), seed in 0u64..1000) {
        let s = SolverParams::new().iterations(6).particles(16).seed(seed).check().unwrap().solve_explicit(&m).unwrap();
        prop_assert!(s.lower_bound <= s.upper_bound + 0.01 + 1e-9, "{} > {}", s.lower_bound, s.upper_bound);
        for w in s.trace.windows(2) {
            prop_assert!(w[1].lower_bound >= w[0].lower_bound - 1e-12);
            prop_assert!(w[1].upper_bound <= w[0].upper_bound + 1e-12);
        }
        // The blind policies' values are a floor: L(b0) is at least the best repeated action's value.
        let mut b = ExplicitBackend::new(&m).unwrap();
        let blind = PolicyGraph::blind(m.action_count()).unwrap();
        let mut floor = f64::NEG_INFINITY;
        for v in 0..blind.len() {
            Backend::<FiniteModel>::node_added(&mut b, &m, &blind, v, s.horizon);
            let alpha = b.alpha(v).unwrap();
            floor = floor.max(m.initial_belief().iter().zip(alpha).map(|(p, a)| p * a).sum::<f64>());
        }
        prop_assert!(s.lower_bound >= floor - 1e-9, "{} < blind {}", s.lower_bound, floor);
        let back: PolicyGraph<usize> = PolicyGraph::from_json(&s.graph.to_json()).unwrap();
        prop_assert_eq!(back, s.graph);
    }

    /// The solved graph evaluated by simulation agrees with its lower bound estimate.
    #[test]
    fn lower_bound_is_the_graph_value(m in model_strategy(), seed in 0u64..1000) {
        let s = SolverParams::new().iterations(4).particles(16).seed(seed).check().unwrap().solve_explicit(&m).unwrap();
        let e = pomdp_core::sim::evaluate(&m, &s.controller(), &pomdp_core::sim::EvalParams { episodes: 3000, max_steps: s.horizon, seed }.check().unwrap()).unwrap();
        prop_assert!((e.mean - s.lower_bound).abs() <= 4.0 * e.ci95 + 0.02, "evaluated {} ± {}, lower bound {}", e.mean, e.ci95, s.lower_bound);
    }
}
