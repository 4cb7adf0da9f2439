//! Golden test against LIBLINEAR 2.50: on a small fixed problem, with tight tolerances, our
//! solvers must reach the same optimum (the primal problems are strictly convex, so the
//! weights are unique). The fixture is made by `tests/fixtures/make_liblinear_golden.py`.
//!
//! Measured agreement: max |w difference| 1e-11..1e-9 for `-s 1` and `-s 7`, 1e-8 for `-s 4`.
//! LIBLINEAR's `-s 3` stops at its 300-iteration cap on this problem (its dual converges
//! slowly at eps = 1e-8; ours, uncapped, reaches a primal objective 0.02-0.05 % lower), so for
//! it we require our primal objective to be no worse and the weights to agree within 0.1.

use discriminative::{Dataset, LinearModel, Solver, TrainParams};
use rand::SeedableRng;
use rand::rngs::Xoshiro256PlusPlus;
use serde::Deserialize;

#[derive(Deserialize)]
struct Golden {
    dim: usize,
    n_classes: usize,
    x: Vec<Vec<String>>,
    y: Vec<usize>,
    models: Vec<GoldenModel>,
}

#[derive(Deserialize)]
struct GoldenModel {
    solver: u8,
    eps: f64,
    c: f64,
    class_weights: Vec<f64>,
    /// Per class: `dim` weights, then the bias weight (bias = 1).
    weights: Vec<Vec<f64>>,
}

fn dotb(w: &[f64], x: &[f64]) -> f64 {
    x.iter().zip(w).map(|(a, b)| a * b).sum::<f64>() + w[x.len()]
}

/// The primal objective LIBLINEAR minimises, summed over the one-vs-rest problems (or the
/// single Crammer-Singer problem).
fn primal(solver: Solver, w: &[Vec<f64>], x: &[Vec<f64>], y: &[usize], c: f64, cw: &[f64]) -> f64 {
    let k = w.len();
    let weight = |cls: usize| if cw.is_empty() { 1.0 } else { cw[cls] };
    let reg: f64 = w.iter().flatten().map(|v| 0.5 * v * v).sum();
    let mut loss = 0.0;
    for (xi, &yi) in x.iter().zip(y) {
        if solver == Solver::CrammerSinger {
            let sy = dotb(&w[yi], xi);
            let worst = (0..k)
                .map(|m| if m == yi { 0.0 } else { 1.0 + dotb(&w[m], xi) - sy })
                .fold(f64::NEG_INFINITY, f64::max);
            loss += c * weight(yi) * worst.max(0.0);
            continue;
        }
        for (cls, wc) in w.iter().enumerate() {
            let (s, ci) = if cls == yi { (1.0, c * weight(cls)) } else { (-1.0, c) };
            let m = s * dotb(wc, xi);
            loss += ci
                * match solver {
                    Solver::L2LossSvmDual | Solver::L2LossSvmPrimal => (1.0 - m).max(0.0).powi(2),
                    Solver::L1LossSvmDual => (1.0 - m).max(0.0),
                    _ => (-m).exp().ln_1p(),
                };
        }
    }
    reg + loss
}

/// The fixture: LIBLINEAR's models, the training rows, and the rows as a data set.
fn golden() -> (Golden, Vec<Vec<f64>>, Dataset) {
    let g: Golden = serde_json::from_str(include_str!("fixtures/liblinear_golden.json")).unwrap();
    let x: Vec<Vec<f64>> = g.x.iter().map(|r| r.iter().map(|v| v.parse().unwrap()).collect()).collect();
    let data = Dataset::new(x.concat(), g.dim, g.y.clone(), g.n_classes).unwrap();
    (g, x, data)
}

/// A fitted model's weights, one row per class.
fn weights(model: &LinearModel, n_classes: usize) -> Vec<Vec<f64>> {
    (0..n_classes).map(|c| model.weights(c).unwrap().to_vec()).collect()
}

#[test]
fn same_optimum_as_liblinear() {
    let (g, x, data) = golden();
    for gm in &g.models {
        let solver = Solver::from_liblinear_id(gm.solver).unwrap();
        let params = TrainParams::new(solver)
            .with_c(gm.c)
            .with_bias(1.0)
            .with_eps(1e-10)
            .with_max_iter(1_000_000)
            .with_class_weights(gm.class_weights.clone());
        let model = LinearModel::fit(&data, &params, &mut Xoshiro256PlusPlus::seed_from_u64(1)).unwrap();
        assert!(!model.report().hit_max_iter(), "-s {} C {}: {:?}", gm.solver, gm.c, model.report());
        let ours = weights(&model, g.n_classes);
        let p_ours = primal(solver, &ours, &x, &g.y, gm.c, &gm.class_weights);
        let p_ll = primal(solver, &gm.weights, &x, &g.y, gm.c, &gm.class_weights);
        let max_diff =
            ours.iter().flatten().zip(gm.weights.iter().flatten()).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        let (obj_tol, w_tol) = if solver == Solver::L1LossSvmDual { (1e-4, 1e-1) } else { (1e-9, 1e-6) };
        assert!(
            p_ours <= p_ll * (1.0 + obj_tol),
            "-s {} C {}: primal ours {p_ours} vs LIBLINEAR {p_ll}",
            gm.solver,
            gm.c
        );
        assert!(max_diff < w_tol, "-s {} C {}: max |w diff| {max_diff} (primal {p_ours} vs {p_ll})", gm.solver, gm.c);
    }
}

/// With LIBLINEAR's own settings (eps 1e-8, cap 300) our `-s 1` / `-s 7` also switch to the
/// primal Newton method where the dual is capped, and land on the same optimum.
#[test]
fn same_optimum_through_the_primal_fallback() {
    let (g, _, data) = golden();
    let mut fell_back = 0;
    for gm in g.models.iter().filter(|m| m.solver == 1 || m.solver == 7) {
        let solver = Solver::from_liblinear_id(gm.solver).unwrap();
        let params = TrainParams::new(solver)
            .with_c(gm.c)
            .with_bias(1.0)
            .with_eps(gm.eps)
            .with_class_weights(gm.class_weights.clone());
        let model = LinearModel::fit(&data, &params, &mut Xoshiro256PlusPlus::seed_from_u64(1)).unwrap();
        assert!(model.report().converged(), "{:?}", model.report());
        fell_back += model.report().problems.iter().filter(|p| p.newton_iterations > 0).count();
        let ours = weights(&model, g.n_classes);
        let max_diff =
            ours.iter().flatten().zip(gm.weights.iter().flatten()).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(max_diff < 1e-5, "-s {} C {}: max |w diff| {max_diff}", gm.solver, gm.c);
    }
    assert!(fell_back > 0, "the fixture's settings should make some dual problem reach the cap");
}

/// The primal solver (`-s 2`) minimises the objective of `-s 1`: from w = 0, at a tight tolerance,
/// it lands on LIBLINEAR's `-s 1` optimum; at its default tolerance its objective is within 1e-4.
#[test]
fn primal_solver_reaches_the_dual_optimum() {
    let (g, x, data) = golden();
    let mut checked = 0;
    for gm in g.models.iter().filter(|m| m.solver == 1) {
        let base = TrainParams::new(Solver::L2LossSvmPrimal).with_c(gm.c).with_bias(1.0);
        for (eps, w_tol, obj_tol) in [(1e-10, 1e-6, 1e-9), (base.eps, f64::INFINITY, 1e-4)] {
            let params = base.clone().with_eps(eps).with_class_weights(gm.class_weights.clone());
            let model = LinearModel::fit(&data, &params, &mut Xoshiro256PlusPlus::seed_from_u64(1)).unwrap();
            assert!(model.report().converged() && !model.report().hit_max_iter(), "{:?}", model.report());
            let ours = weights(&model, g.n_classes);
            let p_ours = primal(Solver::L2LossSvmPrimal, &ours, &x, &g.y, gm.c, &gm.class_weights);
            let p_ll = primal(Solver::L2LossSvmDual, &gm.weights, &x, &g.y, gm.c, &gm.class_weights);
            let max_diff =
                ours.iter().flatten().zip(gm.weights.iter().flatten()).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            assert!(p_ours <= p_ll * (1.0 + obj_tol), "C {} eps {eps}: primal ours {p_ours} vs LIBLINEAR {p_ll}", gm.c);
            assert!(max_diff < w_tol, "C {} eps {eps}: max |w diff| {max_diff}", gm.c);
            checked += 1;
        }
    }
    assert!(checked > 0, "the fixture has -s 1 models");
}
