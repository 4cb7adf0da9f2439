//! The family's distinct-reading mode and learnt tables.

use mcvi_solver::family::{InformationRule, RecAction, Recognition, RecognitionSpec};
use mcvi_solver::oracle::Oracle;
use pomdp_core::MixedObservable;

fn optimum(model: &Recognition) -> f64 {
    Oracle::new(model).horizon(model.episode_bound()).solve_start().unwrap().value
}

/// A repeat that returns nothing new can only lower the optimum, never raise it.
#[test]
fn distinct_readings_never_raise_the_optimum() {
    for seed in 1..=4 {
        let spec = RecognitionSpec { readings: 3, ..RecognitionSpec::smallest(seed) };
        let fresh = Recognition::new(spec).unwrap();
        let distinct = Recognition::new(spec).unwrap().with_distinct_readings();
        let (f, d) = (optimum(&fresh), optimum(&distinct));
        assert!(d <= f + 1e-9, "seed {seed}: distinct {d} above fresh {f}");
    }
}

/// With one feature, no travel and two readings, the second reading of a distinct member is worth
/// nothing: the optimum is that of one fresh reading.
#[test]
fn a_second_reading_of_the_same_feature_is_worth_nothing() {
    for seed in 1..=4 {
        let spec = RecognitionSpec { features: 1, travel: 0, readings: 2, ..RecognitionSpec::smallest(seed) };
        let distinct = Recognition::new(spec).unwrap().with_distinct_readings();
        let once = Recognition::new(RecognitionSpec { readings: 1, ..spec }).unwrap();
        let (d, o) = (optimum(&distinct), optimum(&once));
        assert!((d - o).abs() < 1e-9, "seed {seed}: {d} against {o}");
        let twice = Recognition::new(spec).unwrap();
        assert!(optimum(&twice) >= o - 1e-9);
    }
}

#[test]
fn the_tuned_rule_never_repeats_a_distinct_reading() {
    let model =
        Recognition::new(RecognitionSpec { features: 1, travel: 0, readings: 3, ..RecognitionSpec::smallest(5) })
            .unwrap()
            .with_distinct_readings();
    let rule = InformationRule { travel: 0.0, factor: 1.0, sure: 1.1 };
    let v = model.initial_visible(None);
    let b = model.initial_hidden(&v);
    assert_eq!(rule.choose(&model, &v, &b), RecAction::Observe(0));
    let after = model.next_visible(&v, &RecAction::Observe(0), &0);
    // The one reading is taken and there is nowhere to go: label rather than read it again.
    assert!(matches!(rule.choose(&model, &after, &b), RecAction::Classify(_)));
    assert!(model.to_explicit().is_err());
}

#[test]
fn a_learnt_table_with_a_bad_row_is_refused_by_its_coordinates() {
    let spec = RecognitionSpec { views: 2, features: 1, levels: 2, ..RecognitionSpec::smallest(0) };
    let mut table = vec![0.5; 8];
    table[6] = 0.7;
    let e = Recognition::from_table(spec, table).unwrap_err().to_string();
    assert!(e.contains("view 1, feature 0, class 1"), "{e}");
    let nan = Recognition::from_table(spec, [vec![f64::NAN, 1.0], vec![0.5; 6]].concat()).unwrap_err().to_string();
    assert!(nan.contains("view 0, feature 0, class 0"), "{nan}");
    let good = Recognition::from_table(spec, vec![0.5; 8]).unwrap();
    assert_eq!(good.row(1, 1, 0), &[0.5, 0.5]);
}
