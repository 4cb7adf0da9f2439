//! Integration tests of the POMDP-DC (Sec. 3.2) and its experiments on small data.

use std::sync::Arc;

use activerec::common::{SolveParams, Stream};
use activerec::dc::{
    self, Channel, DcAct, DcModel, DcObs, DcReward, DcScenario, DcSystem, DcVisible, Fusion, ObservationKind,
    SymbolSpec, SystemParams,
};
use activerec::experiments::{self, DcData, singles, subsets, svm};
use activerec::experiments::{Run, RunParams};
use datasets::synthetic::{self, VehicleParams};
use pomdp_core::{Generative, MixedObservable, Pomdp};
use rand::SeedableRng;

fn small_opts() -> Run {
    RunParams {
        test_instances: 150,
        tuning_instances: 60,
        solve: SolveParams { iterations: 6, particles: 20, horizon: 8, seed: 3, bound_work: 1e5 },
        toy_solve: SolveParams { iterations: 6, particles: 20, horizon: 8, seed: 3, bound_work: 1e5 },
        dc_trials: experiments::DC_TRIALS,
        joint_training_instances: 1200,
        seed: 5,
    }
    .check()
    .unwrap()
}

fn small_data() -> DcData {
    let cfg = VehicleParams {
        n_classes: 4,
        n_views: 5,
        dim: 24,
        samples_per_cell: 24,
        noise: 2.5,
        ..VehicleParams::mstar_like()
    };
    let raw =
        synthetic::vehicles(&cfg.check().unwrap(), &mut activerec::common::stream(1, Stream::VehicleData)).unwrap();
    DcData::prepare(&raw, "small", 6, 0.5, true, &small_opts(), Stream::DcPrepare(9)).unwrap()
}

#[test]
fn observation_rows_are_distributions_for_both_models() {
    let d = small_data();
    let mv = d.system(svm(), Fusion::Pairs, Vec::new(), &small_opts(), Stream::DcSystem(1)).unwrap();
    let mut groups = singles(5);
    groups.extend(subsets(5, 2));
    for kind in [ObservationKind::HISTOGRAM, ObservationKind::DiscObs { temperature: 1.0 }] {
        let m =
            DcModel::new(Arc::clone(&mv), &d.data, &d.train, &d.train_instances, groups.clone(), kind, DcReward::PAPER)
                .unwrap();
        for a in 0..groups.len() {
            for c in 0..4 {
                let row = m.observation_row(a, c);
                assert!((row.iter().sum::<f64>() - 1.0).abs() < 1e-9, "{kind:?} action {a} class {c}");
                assert!(row.iter().all(|&p| p > 0.0));
            }
        }
    }
}

#[test]
fn model_step_and_belief_update_agree_and_rewards_are_bounded() {
    let d = small_data();
    let sys = d.system(svm(), Fusion::Sum, Vec::new(), &small_opts(), Stream::DcSystem(1)).unwrap();
    let m = DcModel::new(
        sys,
        &d.data,
        &d.train,
        &d.train_instances,
        singles(5),
        ObservationKind::HISTOGRAM,
        DcReward::PAPER,
    )
    .unwrap();
    let mut rng = pomdp_core::rng::stream(7, 0);
    for _ in 0..200 {
        let mut s = m.initial_state(&mut rng);
        for k in [3, 1] {
            let step = m.step(&s, &DcAct::Observe(k), &mut rng);
            assert_eq!(step.next.visible, m.next_visible(&s.visible, &DcAct::Observe(k), &step.observation));
            assert!(m.hidden_likelihood(&s.visible, &DcAct::Observe(k), s.class, &step.observation) > 0.0);
            assert!(!m.is_available(&step.next, &DcAct::Observe(k)), "a channel read is not offered again");
            s = step.next;
        }
        let end = m.step(&s, &DcAct::Classify, &mut rng);
        assert!(end.terminal && end.reward <= 0.8 + 1e-12);
        assert_eq!(end.observation, DcObs::Nothing);
        assert_eq!(end.next.visible.label, Some(discriminative::argmax(&m.scores(&s.visible))));
    }
}

#[test]
fn the_world_returns_the_same_symbols_when_read_twice() {
    let d = small_data();
    let sys = d.system(svm(), Fusion::Sum, Vec::new(), &small_opts(), Stream::DcSystem(1)).unwrap();
    let m = DcModel::new(
        sys,
        &d.data,
        &d.train,
        &d.train_instances,
        singles(5),
        ObservationKind::HISTOGRAM,
        DcReward::PAPER,
    )
    .unwrap();
    let world = dc::DcWorld::new(&m, Arc::clone(&d.data), d.test.clone()).unwrap();
    let mut rng = pomdp_core::rng::stream(1, 1);
    for i in 0..20 {
        let s = world.start(i);
        let a = world.step(&s, &DcAct::Observe(2), &mut rng);
        let b = world.step(&a.next, &DcAct::Observe(2), &mut rng);
        assert_eq!(a.observation, b.observation);
        assert_eq!(a.next.visible, b.next.visible, "a repeat adds nothing");
    }
}

#[test]
fn meta_observations_consume_their_aggregated_cost() {
    let d = small_data();
    let mv = d.system(svm(), Fusion::Pairs, Vec::new(), &small_opts(), Stream::DcSystem(1)).unwrap();
    let mut groups = singles(5);
    groups.extend(subsets(5, 2));
    let m = DcModel::new(
        mv,
        &d.data,
        &d.train,
        &d.train_instances,
        groups.clone(),
        ObservationKind::HISTOGRAM,
        DcReward::PAPER,
    )
    .unwrap();
    let rc = dc::budgeted(m, &groups, 3, true).unwrap();
    let mut rng = pomdp_core::rng::stream(2, 0);
    let s = rc.initial_state(&mut rng);
    let pair = groups.iter().position(|g| g == &vec![0, 3]).unwrap();
    let s1 = rc.step(&s, &DcAct::Observe(pair), &mut rng);
    assert_eq!(s1.next.remaining(), &[1.0]);
    assert_eq!(s1.next.inner().visible.seen.len(), 2);
    // Another pair no longer fits (masked), a single view does.
    let other = groups.iter().position(|g| g == &vec![1, 2]).unwrap();
    assert!(!rc.is_available(&s1.next, &DcAct::Observe(other)));
    assert!(rc.is_available(&s1.next, &DcAct::Observe(1)));
}

#[test]
fn pair_fusion_sums_the_pair_classifiers() {
    let d = small_data();
    let mv = d.system(svm(), Fusion::Pairs, Vec::new(), &small_opts(), Stream::DcSystem(1)).unwrap();
    let inst = &d.test[0];
    let read = |k: usize| -> Vec<f64> {
        let ch = &mv.channels()[k];
        d.data.samples()[inst.samples[ch.view]].features[ch.sensor].clone()
    };
    let vectors: Vec<(usize, Vec<f64>)> = [0, 2, 4].iter().map(|&k| (k, read(k))).collect();
    let fused = mv.real_scores(&vectors, std::iter::empty()).unwrap();
    let mut expected = vec![0.0; 4];
    for (a, b) in [(0, 2), (0, 4), (2, 4)] {
        let mut x = read(a);
        x.extend(read(b));
        let s = mv.joint_scorer(&[a, b]).unwrap().score_vec(&x).unwrap();
        expected.iter_mut().zip(&s).for_each(|(e, v)| *e += v);
    }
    for (f, e) in fused.iter().zip(&expected) {
        assert!((f - e).abs() < 1e-9);
    }
}

#[test]
fn bad_settings_are_typed_errors() {
    let d = small_data();
    let sys = d.system(svm(), Fusion::Sum, Vec::new(), &small_opts(), Stream::DcSystem(1)).unwrap();
    let new = |groups: Vec<Vec<usize>>, reward| {
        DcModel::new(
            Arc::clone(&sys),
            &d.data,
            &d.train,
            &d.train_instances,
            groups,
            ObservationKind::HISTOGRAM,
            reward,
        )
    };
    let setting = |e: activerec::Error, setting: &str| {
        assert!(matches!(&e, activerec::Error::InvalidSetting { name, .. } if name == setting), "{e}");
    };
    let input = |e: activerec::Error, input: &str| {
        assert!(matches!(&e, activerec::Error::InvalidInput { what, .. } if what == input), "{e}");
    };
    input(new(vec![], DcReward::PAPER).unwrap_err(), "groups");
    input(new(vec![vec![7]], DcReward::PAPER).unwrap_err(), "groups");
    setting(new(singles(5), DcReward::Margin { delta: 0.0 }).unwrap_err(), "reward");
    let scalar = SystemParams {
        scorer: svm(),
        symbols: SymbolSpec::Scalar { bits: 3 },
        fusion: Fusion::Sum,
        joint_groups: vec![],
        joint_symbol_bins: None,
    };
    let whole = Channel::whole(&d.data, 0, 0, "view 0").unwrap();
    let mut r = rand::rngs::StdRng::seed_from_u64(0);
    setting(DcSystem::fit(&d.data, &d.train, &d.train_instances, vec![whole], &scalar, &mut r).unwrap_err(), "symbols");
    input(Channel::whole(&d.data, 9, 0, "nowhere").unwrap_err(), "channels");
}

#[test]
fn a_solved_pomdp_dc_respects_the_budget_and_beats_chance_on_held_out_instances() {
    let d = small_data();
    let sys = d.system(svm(), Fusion::Sum, Vec::new(), &small_opts(), Stream::DcSystem(1)).unwrap();
    let m = DcModel::new(
        sys,
        &d.data,
        &d.train,
        &d.train_instances,
        singles(5),
        ObservationKind::HISTOGRAM,
        DcReward::PAPER,
    )
    .unwrap();
    let s = DcScenario::new(m, Arc::clone(&d.data), d.test.clone(), 2).unwrap();
    let (solution, _) = dc::solve(&s.model, &small_opts().solve()).unwrap();
    let out = dc::evaluate(&s, &solution.controller(), 1).unwrap();
    assert_eq!(out.len(), d.test.len());
    assert!(out.iter().all(|o| o.channels <= 2 && !o.depleted));
    let acc = out.iter().filter(|o| o.correct).count() as f64 / out.len() as f64;
    assert!(acc > 0.4, "accuracy {acc} (chance 0.25)");
    let _ = DcVisible::default();
}

#[test]
fn the_base_rule_reads_its_order_within_the_budget_and_the_solve_is_at_least_as_good() {
    use mcvi_solver::BasePolicy;
    use rand::SeedableRng;
    let d = small_data();
    let sys = d.system(svm(), Fusion::Sum, Vec::new(), &small_opts(), Stream::DcSystem(1)).unwrap();
    let m = DcModel::new(
        sys,
        &d.data,
        &d.train,
        &d.train_instances,
        singles(5),
        ObservationKind::HISTOGRAM,
        DcReward::PAPER,
    )
    .unwrap();
    let s = DcScenario::new(m, Arc::clone(&d.data), d.test.clone(), 2).unwrap();
    // Out-of-range preferences are skipped; the budget of two stops the rule after two views.
    let base = dc::DcBase::ranked(vec![9, 3, 1, 4]);
    assert_eq!(base.plan(&s.model), vec![3, 1]);
    let mut rng = rand::rngs::StdRng::seed_from_u64(4);
    let v0 = s.model.initial_visible(None);
    let b0 = s.model.initial_hidden(&v0);
    assert_eq!(base.act(&s.model, &v0, &b0, &mut rng), DcAct::Observe(3));
    assert_eq!(base.stop(&s.model, &v0, &b0), Some(DcAct::Classify));

    // The base's value in the planning model, by Monte Carlo.
    let planning = mcvi_solver::WithBase::new(s.model.clone(), base.clone(), activerec::common::BASE_ROLLOUT_STEPS);
    let n = 4000;
    let base_value: f64 =
        (0..n).map(|_| planning.base_return(&s.model.initial_state(&mut rng), &b0, &mut rng)).sum::<f64>() / n as f64;
    let (controller, solution, _) = dc::solve_from_base(&s.model, &small_opts().solve(), base).unwrap();
    assert!(solution.lower_bound >= base_value - 0.05, "L(b0) {} < base {base_value}", solution.lower_bound);
    let out = dc::evaluate(&s, &controller, 1).unwrap();
    assert_eq!(out.len(), d.test.len());
    assert!(out.iter().all(|o| o.channels <= 2 && !o.depleted));
    let acc = out.iter().filter(|o| o.correct).count() as f64 / out.len() as f64;
    assert!(acc > 0.4, "accuracy {acc} (chance 0.25)");
}

/// Prints the Table 6 rows (`cargo test --release -p activerec --test dc -- --ignored table6 --nocapture`).
#[test]
#[ignore]
fn table6_rows() {
    let full = std::env::var("DC_FULL").is_ok();
    let opts = if full { RunParams::full() } else { RunParams::quick() }.check().unwrap();
    let t = std::time::Instant::now();
    let rows = experiments::table6(&opts, &|m| eprintln!("[{:.0}s] {m}", t.elapsed().as_secs_f64())).unwrap();
    for r in &rows {
        println!(
            "{:<22} {:>6.2} ± {:.2}  views {:.2}  {}",
            r.method,
            100.0 * r.accuracy,
            100.0 * r.accuracy_ci95,
            r.observations["views"],
            r.note.clone().unwrap_or_default()
        );
    }
    eprintln!("total {:.1}s", t.elapsed().as_secs_f64());
}

/// Prints the Table 7 rows.
#[test]
#[ignore]
fn table7_rows() {
    let full = std::env::var("DC_FULL").is_ok();
    let opts = if full { RunParams::full() } else { RunParams::quick() }.check().unwrap();
    let t = std::time::Instant::now();
    let rows = experiments::table7(&opts, &|m| eprintln!("[{:.0}s] {m}", t.elapsed().as_secs_f64())).unwrap();
    for r in &rows {
        println!(
            "{:<32} {:<22} {:>6.2} ± {:.2}  views {:.2}  {}",
            r.scene,
            r.method,
            100.0 * r.accuracy,
            100.0 * r.accuracy_ci95,
            r.observations["views"],
            r.note.clone().unwrap_or_default()
        );
    }
    eprintln!("total {:.1}s", t.elapsed().as_secs_f64());
}

/// Runs Figs. 6-8 and prints their rows and data.
#[test]
#[ignore]
fn figures() {
    let full = std::env::var("DC_FULL").is_ok();
    let opts = if full { RunParams::full() } else { RunParams::quick() }.check().unwrap();
    let t = std::time::Instant::now();
    let out = experiments::figures(&opts, &|m| eprintln!("[{:.0}s] {m}", t.elapsed().as_secs_f64())).unwrap();
    for r in &out.rows {
        println!("{:<14} {:>6.2}  {}", r.method, 100.0 * r.accuracy, r.note.clone().unwrap_or_default());
    }
    let names: Vec<&str> = out.files.iter().map(|f| f.0.as_str()).collect();
    assert_eq!(names, ["fig6.svg", "fig7.svg", "fig8.svg", "figures_dc.json"]);
    println!("{}", out.files[3].1);
}

fn single_view_scenario(d: &DcData, budget: u64, min_readings: usize) -> DcScenario {
    let sys = d.system(svm(), Fusion::Sum, Vec::new(), &small_opts(), Stream::DcSystem(1)).unwrap();
    d.scenario(&sys, singles(5), ObservationKind::HISTOGRAM, DcReward::PAPER, budget, min_readings).unwrap()
}

#[test]
fn the_posterior_is_the_prior_times_the_likelihoods_of_the_readings() {
    let d = small_data();
    let s = single_view_scenario(&d, 3, 0);
    let m = s.dc();
    let mut v = DcVisible::default();
    for (a, t) in [(3usize, 2u32), (0, 5)] {
        v = m.advance(&v, &DcAct::Observe(a), &DcObs::Tuple(t));
    }
    let raw: Vec<f64> = (0..4).map(|c| 0.25 * m.observation_row(3, c)[2] * m.observation_row(0, c)[5]).collect();
    let z: f64 = raw.iter().sum();
    let post = m.posterior(&v);
    for c in 0..4 {
        assert!((post[c] - raw[c] / z).abs() < 1e-12, "class {c}: {} vs {}", post[c], raw[c] / z);
    }
    assert_eq!(m.posterior(&DcVisible::default()), vec![0.25; 4]);
}

#[test]
fn information_gain_is_zero_when_the_class_is_known_and_positive_before() {
    let d = small_data();
    let s = single_view_scenario(&d, 3, 0);
    let m = s.dc();
    for a in 0..5 {
        let g = m.information_gain(&[0.25; 4], a);
        assert!(g > 0.0, "view {a}: {g}");
        // At most the entropy of the class.
        assert!(g <= 4f64.ln() + 1e-12);
        assert!(m.information_gain(&[0.0, 1.0, 0.0, 0.0], a).abs() < 1e-12);
    }
}

#[test]
fn classify_waits_for_the_minimum_number_of_readings() {
    let d = small_data();
    let s = single_view_scenario(&d, 3, 2);
    let m = s.dc();
    assert_eq!(m.min_readings(), 2);
    let mut state = m.compose(&DcVisible::default(), 1);
    assert!(!m.is_available(&state, &DcAct::Classify));
    state.visible = m.advance(&state.visible, &DcAct::Observe(1), &DcObs::Tuple(0));
    assert!(!m.is_available(&state, &DcAct::Classify));
    state.visible = m.advance(&state.visible, &DcAct::Observe(4), &DcObs::Tuple(0));
    assert!(m.is_available(&state, &DcAct::Classify));
    // More readings than channels cannot be asked for.
    let sys = d.system(svm(), Fusion::Sum, Vec::new(), &small_opts(), Stream::DcSystem(1)).unwrap();
    assert!(d.scenario(&sys, singles(5), ObservationKind::HISTOGRAM, DcReward::PAPER, 6, 6).is_err());
}

#[test]
fn greedy_bases_spend_the_budget_and_adapt_to_what_they_read() {
    let d = small_data();
    let s = single_view_scenario(&d, 3, 3);
    for base in [dc::DcBase::information_gain(), dc::DcBase::lookahead()] {
        let out = dc::evaluate(&s, &dc::BaseRunner::new(base.clone()), 2).unwrap();
        assert_eq!(out.len(), d.test.len());
        assert!(out.iter().all(|o| o.channels == 3 && o.taken.len() == 3 && !o.depleted), "{:?}", base.rule());
        let acc = out.iter().filter(|o| o.correct).count() as f64 / out.len() as f64;
        assert!(acc > 0.5, "{:?}: accuracy {acc} (chance 0.25)", base.rule());
        // Same first view (the belief is the prior), different later ones.
        assert!(out.iter().all(|o| o.taken[0] == out[0].taken[0]));
        let mut orders: Vec<&Vec<usize>> = out.iter().map(|o| &o.taken).collect();
        orders.sort();
        orders.dedup();
        assert!(orders.len() > 1, "{:?} always read {:?}", base.rule(), orders[0]);
    }
    // A ranked base run alone reads its order whatever it sees.
    let out = dc::evaluate(&s, &dc::BaseRunner::new(dc::DcBase::ranked(vec![4, 2, 0, 1])), 2).unwrap();
    assert!(out.iter().all(|o| o.taken == vec![4, 2, 0]));
}

#[test]
fn validation_folds_partition_the_training_part_by_group() {
    let d = small_data();
    let folds = d.validation_folds(2, &small_opts(), Stream::DcFolds(7)).unwrap();
    assert_eq!(folds.len(), 2);
    let samples = d.data.samples();
    for (f, fold) in folds.iter().enumerate() {
        // The fold trains on the other fold's samples and tests on instances of its own.
        let other = &folds[1 - f];
        let held: std::collections::BTreeSet<usize> =
            d.train.iter().copied().filter(|i| !fold.train.contains(i)).collect();
        assert_eq!(held, other.train.iter().copied().collect(), "fold {f}");
        assert!(fold.train.iter().all(|i| d.train.contains(i)));
        for inst in &fold.test {
            assert!(inst.samples.iter().all(|i| held.contains(i)));
            assert!(inst.samples.iter().all(|&i| samples[i].class == inst.class));
        }
        assert_eq!(fold.test.len(), small_opts().test_instances());
    }
    assert!(d.validation_folds(1, &small_opts(), Stream::DcFolds(7)).is_err());
}
