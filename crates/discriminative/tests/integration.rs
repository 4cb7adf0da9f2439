//! End-to-end checks of the public API: training, determinism, serde, fusion, rewards,
//! DiscObs and naive Bayes.

use discriminative::*;
use proptest::prelude::*;
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};

/// `k` Gaussian-ish blobs in `d` dimensions, `per` rows per class, labels interleaved.
fn blobs(seed: u64, per: usize, d: usize, k: usize, spread: f64) -> Dataset {
    let mut r = Xoshiro256PlusPlus::seed_from_u64(seed);
    let centres: Vec<f64> = (0..k * d).map(|_| r.random_range(-2.0..2.0)).collect();
    let mut x = Vec::new();
    let mut y = Vec::new();
    for i in 0..per * k {
        let c = i % k;
        for j in 0..d {
            x.push(centres[c * d + j] + spread * (r.random::<f64>() - 0.5));
        }
        y.push(c);
    }
    Dataset::new(x, d, y, k).unwrap()
}

fn accuracy(m: &LinearModel, d: &Dataset) -> f64 {
    let ok = (0..d.n_rows()).filter(|&i| m.predict(d.row(i)).unwrap() == d.labels()[i]).count();
    ok as f64 / d.n_rows() as f64
}

const SOLVERS: [Solver; 4] =
    [Solver::L2LossSvmDual, Solver::L1LossSvmDual, Solver::LogisticDual, Solver::CrammerSinger];

#[test]
fn every_solver_separates_separable_blobs() {
    let train = blobs(1, 30, 5, 4, 0.5);
    let test = blobs(1, 10, 5, 4, 0.5); // same centres (same seed), fresh points
    for solver in SOLVERS {
        let p = TrainParams::new(solver).with_bias(1.0).with_c(10.0);
        let m = LinearModel::fit(&train, &p, &mut Xoshiro256PlusPlus::seed_from_u64(3)).unwrap();
        assert!(!m.report().hit_max_iter(), "{solver:?} {:?}", m.report());
        assert!(accuracy(&m, &train) > 0.97, "{solver:?}");
        assert!(accuracy(&m, &test) > 0.95, "{solver:?}");
    }
}

#[test]
fn binary_problems_give_antisymmetric_scores() {
    let d = blobs(2, 20, 3, 2, 1.0);
    for solver in SOLVERS {
        let m = LinearModel::fit(&d, &TrainParams::new(solver), &mut Xoshiro256PlusPlus::seed_from_u64(0)).unwrap();
        let s = m.score_vec(&[0.3, -0.2, 0.1]).unwrap();
        if solver != Solver::CrammerSinger {
            assert_eq!(s[0], -s[1]);
        }
    }
}

#[test]
fn same_seed_same_model_any_thread_count() {
    let d = blobs(4, 25, 6, 5, 2.0);
    let p = TrainParams::new(Solver::L2LossSvmDual).with_bias(1.0);
    let fit = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| LinearModel::fit(&d, &p, &mut Xoshiro256PlusPlus::seed_from_u64(11)).unwrap())
    };
    let a = fit(1);
    assert_eq!(a, fit(2));
    assert_eq!(a, fit(3));
    let other = LinearModel::fit(&d, &p, &mut Xoshiro256PlusPlus::seed_from_u64(12)).unwrap();
    assert_ne!(a.weights(0).unwrap(), other.weights(0).unwrap());
}

#[test]
fn models_round_trip_through_json() {
    let d = blobs(5, 10, 3, 3, 1.0);
    for solver in SOLVERS {
        let m = LinearModel::fit(&d, &TrainParams::new(solver), &mut Xoshiro256PlusPlus::seed_from_u64(0)).unwrap();
        let back: LinearModel = serde_json::from_str(&serde_json::to_string(&m).unwrap()).unwrap();
        // serde_json's default float parser may be off in the last bit
        assert_eq!(
            (back.solver(), back.n_classes(), back.dim(), back.bias()),
            (m.solver(), m.n_classes(), m.dim(), m.bias())
        );
        for c in 0..m.n_classes() {
            for (a, b) in m.weights(c).unwrap().iter().zip(back.weights(c).unwrap()) {
                assert!((a - b).abs() <= 1e-15 * a.abs().max(1.0));
            }
        }
        assert_eq!(m.report().problems.len(), back.report().problems.len());
    }
    let mut bank = ScorerBank::new(3).unwrap();
    let m = LinearModel::fit(&d, &TrainParams::new(Solver::LogisticDual), &mut Xoshiro256PlusPlus::seed_from_u64(0))
        .unwrap();
    bank.insert(ObsKey::joint(&[ViewSensor::new(1, 2), ViewSensor::new(0, 0)]).unwrap(), m).unwrap();
    let json = serde_json::to_string(&bank).unwrap();
    let back: ScorerBank<LinearModel> = serde_json::from_str(&json).unwrap();
    assert_eq!(bank.keys().collect::<Vec<_>>(), back.keys().collect::<Vec<_>>());
    let key = ObsKey::joint(&[ViewSensor::new(0, 0), ViewSensor::new(1, 2)]).unwrap();
    let (s0, s1) = (
        bank.get(&key).unwrap().score_vec(&[0.1, 0.2, 0.3]).unwrap(),
        back.get(&key).unwrap().score_vec(&[0.1, 0.2, 0.3]).unwrap(),
    );
    for (a, b) in s0.iter().zip(&s1) {
        assert!((a - b).abs() < 1e-12);
    }
}

#[test]
fn bad_input_is_a_typed_error() {
    let d = blobs(6, 5, 2, 3, 1.0);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(0);
    let p = TrainParams::new(Solver::L2LossSvmDual).with_class_weights(vec![1.0, 2.0]);
    assert!(matches!(LinearModel::fit(&d, &p, &mut rng), Err(Error::DimensionMismatch { expected: 3, got: 2, .. })));
    let p = TrainParams::new(Solver::L2LossSvmDual).with_eps(0.0);
    assert!(matches!(LinearModel::fit(&d, &p, &mut rng), Err(Error::InvalidParameter { name: "eps", .. })));
    let m = LinearModel::fit(&d, &TrainParams::new(Solver::L1LossSvmDual), &mut rng).unwrap();
    let mut out = [0.0; 3];
    assert!(matches!(m.scores(&[1.0], &mut out), Err(Error::DimensionMismatch { expected: 2, got: 1, .. })));
    assert!(matches!(m.scores(&[1.0, f64::NAN], &mut out), Err(Error::NonFinite { column: 1, .. })));
    assert!(matches!(m.probabilities(&[1.0, 1.0], &mut out), Err(Error::NotProbabilistic { .. })));
    let bank: ScorerBank<LinearModel> = ScorerBank::new(3).unwrap();
    assert!(matches!(
        bank.fused_scores(&[(ViewSensor::new(0, 0), &[1.0, 1.0][..])], &mut out),
        Err(Error::UnknownKey { .. })
    ));
}

#[test]
fn class_weights_shift_the_decision() {
    // overlapping classes: up-weighting class 1 makes it win more often
    let d = blobs(7, 40, 2, 2, 6.0);
    let count1 = |w1: f64| {
        let p = TrainParams::new(Solver::L1LossSvmDual).with_bias(1.0).with_class_weights(vec![1.0, w1]);
        let m = LinearModel::fit(&d, &p, &mut Xoshiro256PlusPlus::seed_from_u64(0)).unwrap();
        (0..d.n_rows()).filter(|&i| m.predict(d.row(i)).unwrap() == 1).count()
    };
    assert!(count1(20.0) > count1(1.0));
}

#[test]
fn logistic_probabilities_sum_to_one() {
    let d = blobs(8, 20, 3, 4, 2.0);
    let m = LinearModel::fit(&d, &TrainParams::new(Solver::LogisticDual), &mut Xoshiro256PlusPlus::seed_from_u64(0))
        .unwrap();
    let mut p = [0.0; 4];
    for i in 0..d.n_rows() {
        m.probabilities(d.row(i), &mut p).unwrap();
        assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        assert!(p.iter().all(|&v| v > 0.0 && v < 1.0));
    }
}

#[test]
fn joint_space_classifier_uses_both_views() {
    // Each view alone is ambiguous between two classes; together they are not (eq. 9).
    let mut r = Xoshiro256PlusPlus::seed_from_u64(9);
    let n = 200;
    let labels: Vec<usize> = (0..n).map(|i| i % 4).collect();
    let noise = |r: &mut Xoshiro256PlusPlus| 0.2 * (r.random::<f64>() - 0.5);
    let v0: Vec<f64> = labels.iter().map(|&c| (c / 2) as f64 + noise(&mut r)).collect();
    let v1: Vec<f64> = labels.iter().map(|&c| (c % 2) as f64 + noise(&mut r)).collect();
    let d0 = Dataset::new(v0, 1, labels.clone(), 4).unwrap();
    let d1 = Dataset::new(v1, 1, labels, 4).unwrap();
    let joint = Dataset::hconcat(&[&d0, &d1]).unwrap();
    let p = TrainParams::new(Solver::CrammerSinger).with_bias(1.0).with_c(10.0);
    let m = LinearModel::fit(&joint, &p, &mut Xoshiro256PlusPlus::seed_from_u64(0)).unwrap();
    assert!(accuracy(&m, &joint) > 0.95);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(16))]

    #[test]
    fn predictions_invariant_to_row_order(seed in 0u64..500, solver_id in 0usize..4) {
        let d = blobs(seed, 12, 3, 3, 3.0);
        let mut perm: Vec<usize> = (0..d.n_rows()).collect();
        let mut r = Xoshiro256PlusPlus::seed_from_u64(seed ^ 1);
        for i in (1..perm.len()).rev() {
            perm.swap(i, r.random_range(0..=i));
        }
        let x: Vec<f64> = perm.iter().flat_map(|&i| d.row(i).to_vec()).collect();
        let y: Vec<usize> = perm.iter().map(|&i| d.labels()[i]).collect();
        let shuffled = Dataset::new(x, d.dim(), y, d.n_classes()).unwrap();
        let p = TrainParams::new(SOLVERS[solver_id]).with_bias(1.0);
        let a = LinearModel::fit(&d, &p, &mut Xoshiro256PlusPlus::seed_from_u64(seed)).unwrap();
        let b = LinearModel::fit(&shuffled, &p, &mut Xoshiro256PlusPlus::seed_from_u64(seed)).unwrap();
        prop_assert_eq!(&a, &b);
        for i in 0..d.n_rows() {
            prop_assert_eq!(a.predict(d.row(i)).unwrap(), b.predict(d.row(i)).unwrap());
        }
    }

    #[test]
    fn fused_scores_are_additive(xs in proptest::collection::vec(-3.0f64..3.0, 1..6)) {
        let d = blobs(1, 10, 1, 3, 1.0);
        let m = LinearModel::fit(&d, &TrainParams::new(Solver::L2LossSvmDual).with_bias(1.0), &mut Xoshiro256PlusPlus::seed_from_u64(0)).unwrap();
        let mut bank = ScorerBank::new(3).unwrap();
        for v in 0..xs.len() {
            bank.insert(ObsKey::single(ViewSensor::new(v, 0)), m.clone()).unwrap();
        }
        let obs: Vec<(ViewSensor, Vec<f64>)> = xs.iter().enumerate().map(|(v, &x)| (ViewSensor::new(v, 0), vec![x])).collect();
        let all: Vec<(ViewSensor, &[f64])> = obs.iter().map(|(k, x)| (*k, x.as_slice())).collect();
        let mut total = [0.0; 3];
        bank.fused_scores(&all, &mut total).unwrap();
        // sum of fusing a prefix and the rest equals fusing all
        let cut = xs.len() / 2;
        let (mut a, mut b) = ([0.0; 3], [0.0; 3]);
        bank.fused_scores(&all[..cut], &mut a).unwrap();
        bank.fused_scores(&all[cut..], &mut b).unwrap();
        for c in 0..3 {
            prop_assert!((total[c] - a[c] - b[c]).abs() < 1e-9);
        }
        let r = margin_reward(&total, 0, 0.8).unwrap();
        prop_assert!(r <= 0.8);
    }

    #[test]
    fn discobs_rows_are_distributions(reps in proptest::collection::vec(-50.0f64..50.0, 2..20), t in 0.1f64..5.0) {
        let d = blobs(2, 10, 2, 3, 1.0);
        let m = LinearModel::fit(&d, &TrainParams::new(Solver::L2LossSvmDual), &mut Xoshiro256PlusPlus::seed_from_u64(0)).unwrap();
        let n = reps.len() / 2 * 2;
        let obs = DiscObs::from_scorer(&m, &reps[..n], t).unwrap();
        prop_assert_eq!(obs.n_symbols(), n / 2);
        for c in 0..3 {
            let row = obs.row(c).unwrap();
            prop_assert!((row.iter().sum::<f64>() - 1.0).abs() < 1e-9);
            prop_assert!(row.iter().all(|&p| (0.0..=1.0).contains(&p)));
        }
    }

    #[test]
    fn naive_bayes_posterior_sums_to_one(
        samples in proptest::collection::vec((0usize..2, 0usize..3, 0usize..4), 0..40),
        seq in proptest::collection::vec((0usize..2, 0usize..4), 0..10),
        alpha in 0.01f64..3.0,
    ) {
        let pairs = [(ViewSensor::new(0, 0), 4), (ViewSensor::new(1, 0), 4)];
        // Two fixed samples of two classes: one-class training data are refused.
        let s: Vec<NbSample> = [(0, 0, 0), (1, 1, 3)]
            .iter()
            .chain(&samples)
            .map(|&(v, c, o)| NbSample { pair: ViewSensor::new(v, 0), class: c, symbol: o })
            .collect();
        let nb = NaiveBayes::fit(3, &pairs, &s, alpha).unwrap();
        for c in 0..3 {
            for (p, m) in pairs {
                let total: f64 = (0..m).map(|o| nb.likelihood(p, c, o).unwrap()).sum();
                prop_assert!((total - 1.0).abs() < 1e-9);
            }
        }
        let obs: Vec<(ViewSensor, usize)> = seq.iter().map(|&(v, o)| (ViewSensor::new(v, 0), o)).collect();
        let post = nb.posterior(&[0.2, 0.3, 0.5], &obs).unwrap();
        prop_assert!((post.iter().sum::<f64>() - 1.0).abs() < 1e-9);
        prop_assert!(nb.classify(&[0.2, 0.3, 0.5], &obs).unwrap() < 3);
    }
}

#[test]
fn capped_dual_falls_back_to_primal_newton_like_liblinear() {
    let d = blobs(12, 30, 4, 3, 3.0);
    for solver in [Solver::L2LossSvmDual, Solver::LogisticDual] {
        let exact = TrainParams::new(solver).with_bias(1.0).with_eps(1e-9).with_max_iter(1_000_000);
        let reference = LinearModel::fit(&d, &exact, &mut Xoshiro256PlusPlus::seed_from_u64(0)).unwrap();
        assert!(reference.report().converged() && !reference.report().hit_max_iter());
        let capped = TrainParams::new(solver).with_bias(1.0).with_eps(1e-3).with_max_iter(2);
        let m = LinearModel::fit(&d, &capped, &mut Xoshiro256PlusPlus::seed_from_u64(0)).unwrap();
        let rep = m.report();
        assert!(rep.hit_max_iter(), "{solver:?}");
        assert!(rep.converged(), "{solver:?} {rep:?}");
        assert!(rep.problems.iter().all(|p| p.newton_iterations > 0), "{solver:?} {rep:?}");
        for c in 0..3 {
            for (a, b) in m.weights(c).unwrap().iter().zip(reference.weights(c).unwrap()) {
                assert!((a - b).abs() < 1e-2 * b.abs().max(1.0), "{solver:?} class {c}: {a} vs {b}");
            }
        }
        let off = LinearModel::fit(&d, &capped.with_primal_fallback(false), &mut Xoshiro256PlusPlus::seed_from_u64(0))
            .unwrap();
        assert!(off.report().hit_max_iter() && !off.report().converged());
        assert!(off.report().problems.iter().all(|p| p.newton_iterations == 0));
    }
}
