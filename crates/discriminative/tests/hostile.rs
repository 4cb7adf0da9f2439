//! Regression corpus of hostile input (issue 17): each case is a small file under
//! `tests/fixtures/hostile/` or an input generated here, and each test asserts the error
//! variant, that the message names the problem, and (by running at all) that nothing panics.

use std::path::Path;

use discriminative::*;
use rand::SeedableRng;
use rand::rngs::Xoshiro256PlusPlus;
use serde::de::DeserializeOwned;

fn fixture(name: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/hostile").join(name);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The deserialisation error of a fixture, as a string (serde keeps only the message).
fn rejects<T: DeserializeOwned + std::fmt::Debug>(name: &str) -> String {
    let text = fixture(name);
    match serde_json::from_str::<T>(&text) {
        Ok(v) => panic!("{name} was accepted: {v:?}"),
        Err(e) => e.to_string(),
    }
}

fn assert_mentions(msg: &str, parts: &[&str]) {
    for p in parts {
        assert!(msg.contains(p), "message {msg:?} does not mention {p:?}");
    }
}

fn rng() -> Xoshiro256PlusPlus {
    Xoshiro256PlusPlus::seed_from_u64(17)
}

const SOLVERS: [Solver; 4] =
    [Solver::L2LossSvmDual, Solver::L1LossSvmDual, Solver::LogisticDual, Solver::CrammerSinger];

// --- Deserialisation runs the constructors' checks -------------------------------------------

#[test]
fn dataset_with_a_label_out_of_range_is_refused() {
    let msg = rejects::<Dataset>("dataset_label_out_of_range.json");
    assert_mentions(&msg, &["label 5 at row 2", "2 classes"]);
}

#[test]
fn dataset_whose_rows_and_labels_disagree_is_refused() {
    let msg = rejects::<Dataset>("dataset_rows_labels_mismatch.json");
    assert_mentions(&msg, &["rows * dim", "expected 4, got 5"]);
}

#[test]
fn dataset_of_one_class_is_refused() {
    let msg = rejects::<Dataset>("dataset_one_class.json");
    assert_mentions(&msg, &["all 3 training rows have class 0", "at least two classes"]);
    // The same through the constructor, as a typed error.
    assert_eq!(Dataset::new(vec![0.0, 1.0, 2.0], 1, vec![0, 0, 0], 2), Err(Error::OneClass { class: 0, n_rows: 3 }));
    assert_eq!(Dataset::new(vec![0.0, 1.0], 1, vec![0, 0], 1), Err(Error::SingleClass { n_classes: 1 }));
}

#[test]
fn linear_model_with_too_few_weights_is_refused() {
    let msg = rejects::<LinearModel>("linear_model_short_weights.json");
    assert_mentions(&msg, &["weights of a linear model", "expected 15, got 2"]);
}

#[test]
fn linear_model_with_an_overflowing_weight_is_refused() {
    let msg = rejects::<LinearModel>("linear_model_huge_weight.json");
    assert_mentions(&msg, &["line 1"]);
}

#[test]
fn bank_with_a_scorer_of_another_class_count_is_refused() {
    let msg = rejects::<ScorerBank<LinearModel>>("bank_class_mismatch.json");
    assert_mentions(&msg, &["class count of a scorer added to a bank", "expected 2, got 3"]);
}

#[test]
fn bank_with_a_key_twice_is_refused() {
    let msg = rejects::<ScorerBank<LinearModel>>("bank_duplicate_key.json");
    assert_mentions(&msg, &["duplicate key {(view 0, sensor 0)}"]);
}

#[test]
fn empty_obs_key_is_refused() {
    let msg = rejects::<ObsKey>("obs_key_empty.json");
    assert_mentions(&msg, &["empty input", "(view, sensor) pairs"]);
    // An unsorted key is normalised as `ObsKey::joint` does.
    let k: ObsKey = serde_json::from_str(r#"[{"view":3,"sensor":0},{"view":1,"sensor":0}]"#).unwrap();
    assert_eq!(k, ObsKey::joint(&[ViewSensor::new(1, 0), ViewSensor::new(3, 0)]).unwrap());
}

#[test]
fn naive_bayes_with_a_table_of_the_wrong_class_count_is_refused() {
    let msg = rejects::<NaiveBayes>("naive_bayes_wrong_rows.json");
    assert_mentions(&msg, &["(view 0, sensor 0)", "2 class rows", "3 classes"]);
}

#[test]
fn naive_bayes_table_that_is_not_a_distribution_is_refused() {
    let msg = rejects::<NaiveBayes>("naive_bayes_not_a_distribution.json");
    assert_mentions(&msg, &["class 0 sum to 2"]);
}

#[test]
fn discobs_with_a_short_table_is_refused() {
    let msg = rejects::<DiscObs>("discobs_short_table.json");
    assert_mentions(&msg, &["n_classes * n_symbols", "expected 6, got 3"]);
}

#[test]
fn train_params_out_of_domain_are_refused() {
    let msg = rejects::<TrainParams>("train_params_negative_c.json");
    assert_mentions(&msg, &["invalid parameter C = -1"]);
}

#[test]
fn valid_values_still_round_trip() {
    let d = Dataset::new(vec![0.0, 0.1, 1.0, 1.1], 1, vec![0, 0, 1, 1], 2).unwrap();
    let back: Dataset = serde_json::from_str(&serde_json::to_string(&d).unwrap()).unwrap();
    assert_eq!(back, d);
    let p = TrainParams::new(Solver::LogisticDual).with_bias(1.0);
    let back: TrainParams = serde_json::from_str(&serde_json::to_string(&p).unwrap()).unwrap();
    assert_eq!(back, p);
    let m = LinearModel::fit(&d, &p, &mut rng()).unwrap();
    let back: LinearModel = serde_json::from_str(&serde_json::to_string(&m).unwrap()).unwrap();
    assert_eq!(back.predict(&[1.2]).unwrap(), 1);
    let pair = ViewSensor::new(0, 0);
    let s = |class, symbol| NbSample { pair, class, symbol };
    let nb = NaiveBayes::fit(2, &[(pair, 3)], &[s(0, 0), s(1, 2), s(1, 1)], 1.0).unwrap();
    let back: NaiveBayes = serde_json::from_str(&serde_json::to_string(&nb).unwrap()).unwrap();
    assert_eq!(back.n_classes(), 2);
    let obs = DiscObs::from_scorer(&m, &[-1.0, 0.5, 2.0], 1.0).unwrap();
    let back: DiscObs = serde_json::from_str(&serde_json::to_string(&obs).unwrap()).unwrap();
    assert_eq!(back.n_symbols(), 3);
}

// --- Huge features: an error naming row and column, never NaN or all-zero weights -----------

#[test]
fn features_of_1e200_are_refused_naming_row_and_column() {
    let mut x = vec![0.0, 1.0, 0.5, 2.0, 1.0, 0.0, 3.0, 1.0];
    x[5] = 1e200; // row 2, column 1
    let d = Dataset::new(x, 2, vec![0, 0, 1, 1], 2).unwrap();
    for solver in SOLVERS {
        let err = LinearModel::fit(&d, &TrainParams::new(solver).with_bias(1.0), &mut rng()).unwrap_err();
        assert_eq!(err, Error::FeatureOverflow { row: 2, column: 1, value: 1e200 }, "{solver:?}");
        assert_mentions(&err.to_string(), &["row 2", "column 1", "scale the features"]);
    }
    // Every row huge: the old failure (NaN logistic weights, all-zero SVM weights with `Ok`).
    let d = Dataset::new(vec![-2e200, -1e200, 1e200, 2e200], 1, vec![0, 0, 1, 1], 2).unwrap();
    for solver in SOLVERS {
        let err = LinearModel::fit(&d, &TrainParams::new(solver), &mut rng()).unwrap_err();
        assert!(matches!(err, Error::FeatureOverflow { row: 0, column: 0, .. }), "{solver:?}: {err}");
    }
}

#[test]
fn a_bias_whose_square_overflows_is_refused() {
    let d = Dataset::new(vec![-1.0, 1.0], 1, vec![0, 1], 2).unwrap();
    let err = LinearModel::fit(&d, &TrainParams::new(Solver::L2LossSvmDual).with_bias(1e200), &mut rng()).unwrap_err();
    assert!(matches!(err, Error::InvalidParameter { name: "bias", .. }), "{err}");
}

#[test]
fn large_but_trainable_features_give_finite_working_models() {
    // 1e150: squared norms (1e300) are still finite; every solver must train finite weights
    // that separate the classes, or say why not.
    let d = Dataset::new(vec![-2e150, -1e150, 1e150, 2e150], 1, vec![0, 0, 1, 1], 2).unwrap();
    for solver in SOLVERS {
        match LinearModel::fit(&d, &TrainParams::new(solver), &mut rng()) {
            Ok(m) => {
                assert!(m.weights(0).unwrap().iter().all(|w| w.is_finite() && *w != 0.0), "{solver:?}");
                assert_eq!(m.predict(&[-1.5e150]).unwrap(), 0, "{solver:?}");
                assert_eq!(m.predict(&[1.5e150]).unwrap(), 1, "{solver:?}");
            }
            Err(e) => assert!(matches!(e, Error::NonFiniteWeight { .. }), "{solver:?}: {e}"),
        }
    }
}

#[test]
fn a_score_that_overflows_is_an_error_naming_the_column() {
    // Small training features give a weight well above 1, so a finite 1e308 overflows.
    let d = Dataset::new(vec![-0.01, 0.01], 1, vec![0, 1], 2).unwrap();
    let m = LinearModel::fit(&d, &TrainParams::new(Solver::L2LossSvmDual).with_c(100.0), &mut rng()).unwrap();
    assert!(m.weights(0).unwrap()[0].abs() > 2.0, "{:?}", m.weights(0));
    let err = m.score_vec(&[1e308]).unwrap_err();
    assert!(matches!(err, Error::NonFiniteScore { column: 0, .. }), "{err}");
    assert_mentions(&err.to_string(), &["column 0", "too large"]);
}

// --- One-class training data ------------------------------------------------------------------

#[test]
fn naive_bayes_on_one_class_is_refused() {
    let pair = ViewSensor::new(0, 0);
    let s = |class, symbol| NbSample { pair, class, symbol };
    let err = NaiveBayes::fit(2, &[(pair, 2)], &[s(1, 0), s(1, 1), s(1, 1)], 1.0).unwrap_err();
    assert_eq!(err, Error::OneClass { class: 1, n_rows: 3 });
    assert_mentions(&err.to_string(), &["class 1", "at least two classes"]);
    assert!(matches!(NaiveBayes::fit(2, &[(pair, 2)], &[], 1.0), Err(Error::Empty { .. })));
    // A declared alphabet so large that the count table's size overflows: an error, no panic.
    let err = NaiveBayes::fit(3, &[(pair, usize::MAX / 2)], &[s(0, 0), s(1, 1)], 1.0).unwrap_err();
    assert!(matches!(err, Error::Invalid { .. }), "{err}");
    assert_mentions(&err.to_string(), &["(view 0, sensor 0)", "overflows"]);
}

// --- Invariants under arbitrary input ---------------------------------------------------------

use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Whatever fields a file holds, a `Dataset` that deserialises trains without panicking.
    #[test]
    fn any_deserialised_dataset_trains_or_is_refused(
        features in proptest::collection::vec(-3.0f64..3.0, 0..12),
        labels in proptest::collection::vec(0usize..4, 0..6),
        dim in 0usize..4,
        n_classes in 0usize..4,
    ) {
        let json = serde_json::json!({ "features": features, "labels": labels, "dim": dim, "n_classes": n_classes });
        if let Ok(d) = serde_json::from_value::<Dataset>(json) {
            prop_assert_eq!(d.features().len(), d.n_rows() * d.dim());
            for solver in SOLVERS {
                let _ = LinearModel::fit(&d, &TrainParams::new(solver), &mut rng());
            }
        }
    }

    /// Whatever fields a file holds, a `LinearModel` that deserialises scores without panicking.
    #[test]
    fn any_deserialised_model_scores_or_is_refused(
        weights in proptest::collection::vec(-3.0f64..3.0, 0..12),
        dim in 0usize..4,
        n_classes in 0usize..4,
        bias in proptest::option::of(-1.0f64..2.0),
    ) {
        let json = serde_json::json!({
            "solver": "LogisticDual", "n_classes": n_classes, "dim": dim, "bias": bias,
            "weights": weights, "report": { "problems": [] },
        });
        if let Ok(m) = serde_json::from_value::<LinearModel>(json) {
            let s = m.score_vec(&vec![0.5; m.dim()]).unwrap();
            prop_assert_eq!(s.len(), m.n_classes());
            prop_assert!(s.iter().all(|v| v.is_finite()));
            let mut p = vec![0.0; m.n_classes()];
            m.probabilities(&vec![0.5; m.dim()], &mut p).unwrap();
        }
    }

    /// At any feature scale, training gives finite weights or a typed error: never NaN, never
    /// a silent all-zero model on separable data.
    #[test]
    fn any_feature_scale_gives_finite_weights_or_an_error(exp in 0i32..308, solver_id in 0usize..4) {
        let s = 10f64.powi(exp);
        let d = Dataset::new(vec![-2.0 * s, -s, s, 2.0 * s], 1, vec![0, 0, 1, 1], 2).unwrap();
        match LinearModel::fit(&d, &TrainParams::new(SOLVERS[solver_id]), &mut rng()) {
            Ok(m) => {
                prop_assert!(m.weights(0).unwrap().iter().all(|w| w.is_finite()));
                prop_assert_eq!(m.predict(&[-1.5 * s]).unwrap(), 0);
                prop_assert_eq!(m.predict(&[1.5 * s]).unwrap(), 1);
            }
            Err(e) => prop_assert!(matches!(e, Error::FeatureOverflow { .. } | Error::NonFiniteWeight { .. }), "{}", e),
        }
    }
}
