//! The paper's experiments (Sec. 4.2): Tables 2-5 and the masking comparison, on data generated with
//! the structure of the paper's data sets (which we may not ship).
//!
//! Each function builds its scenarios, runs every method on the same held-out test instances and
//! returns one [`Row`] per (scene, method). Everything is seeded: the same [`Options`] give the same
//! rows, whatever the number of threads.
//!
//! Choices the paper leaves open, made here:
//! - **Infor+Nearest's weight** `w` is chosen from {0.03, 0.1, 0.3, 1} by mean accuracy on two
//!   validation folds of the training part (each fold's histograms learned without its instances;
//!   [`RecognitionSetup::validation_folds`]), per scene; never on the test instances.
//! - **POMDP-RC's base rule** (MCVI starts from it, [`mcvi_solver::base`]) is the greedy rule other
//!   than Random most accurate on the same folds; Table 5's is Infor or information per bit, whichever
//!   is more accurate on training instances.
//! - **POMDP \[2\]'s cost weights** (eq. (4)) are `alpha_i = r_c / (4 beta_i)`: spending the whole of any
//!   one budget costs a quarter of the recognition reward. The paper's point is that no principled
//!   choice exists; this one keeps the penalty of a full budget below the reward.
//! - Its policy, planned without budgets (from the blind graph, with the same MCVI settings),
//!   classifies by the posterior when its next action would not fit, like every baseline
//!   ([`crate::baselines::Guarded`]).
//! - **Masking** rows (the budget wrapper's masking mode against the penalty) run in scene S1 only.

use std::sync::Arc;

use datasets::Dataset;
use datasets::features::{PipelineConfig, QuantizerSpec, Scaling};
use datasets::quantize::Quantizer;
use datasets::synthetic::{self, AudioVisualConfig, Toy1dConfig, VehicleConfig};
use dubins::{Scene, ScenePreset};
use rand::{RngExt, SeedableRng};
use resource_constraints::{Mode, Resource};

use crate::baselines::{Heuristic, HeuristicPolicy, MapLabel, RcBase, mean_move_distance};
use crate::costs::Consumption;
use crate::harness::{self, Budget, RecognitionSetup, Rewards, Row, Scenario, SolveSettings};
use crate::model::{ObserveSpec, Repeat};
use crate::world::WorldInstance;
use crate::{Error, Result};

/// Sizes and seeds of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Test instances per scene.
    pub test_instances: usize,
    /// Training instances for tuning baselines.
    pub tuning_instances: usize,
    /// MCVI settings of the vehicle and audio-visual tables.
    pub solve: SolveSettings,
    /// MCVI settings of Table 5, whose toy model is small enough for many more trials.
    pub toy_solve: SolveSettings,
    /// The seed of data generation, splits and instances.
    pub seed: u64,
}

impl Options {
    /// The full run.
    pub fn full() -> Self {
        Options {
            test_instances: 1000,
            tuning_instances: 300,
            solve: SolveSettings { iterations: 8, particles: 30, horizon: 30, seed: 11 },
            toy_solve: SolveSettings { iterations: 30, particles: 100, horizon: 30, seed: 11 },
            seed: 2026,
        }
    }

    /// A small run for tests and a first look.
    pub fn quick() -> Self {
        Options {
            test_instances: 200,
            tuning_instances: 100,
            solve: SolveSettings { iterations: 4, particles: 20, horizon: 30, seed: 11 },
            toy_solve: SolveSettings { iterations: 10, particles: 50, horizon: 30, seed: 11 },
            seed: 2026,
        }
    }
}

/// Which vehicle data set (Tables 2 and 3).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Vehicles {
    /// 10 classes, 12 views (Table 2).
    MstarLike,
    /// 8 classes, 6 views (Table 3).
    CvdomeLike,
}

fn rng(seed: u64, stream: u64) -> rand::rngs::StdRng {
    rand::rngs::StdRng::seed_from_u64(pomdp_core::rng::derive_seed(seed, stream))
}

fn distance_and_count(scene: &Scene, observations: u64) -> Result<Vec<Budget>> {
    Ok(vec![
        Budget {
            resource: Resource::continuous("distance", "m", scene.distance_budget())?,
            consumption: Consumption::Distance(Arc::new(scene.distance_matrix()?)),
        },
        Budget {
            resource: Resource::integer("observations", "count", observations)?,
            consumption: Consumption::Observations,
        },
    ])
}

/// The alpha of POMDP \[2\] for a scenario's budgets.
fn cost_weights(s: &Scenario) -> Vec<f64> {
    s.budgets.iter().map(|b| s.rewards.correct / (4.0 * b.resource.budget())).collect()
}

/// The mean accuracy of a greedy rule over validation scenarios (cross-fitted: each fold's model
/// never saw its instances); over the scenario's own training instances when there are none.
fn validation_accuracy(s: &Scenario, folds: &[Scenario], rule: Heuristic, d: f64, seed: u64) -> Result<f64> {
    let policy = HeuristicPolicy::new(rule, d);
    if folds.is_empty() {
        return Ok(harness::evaluate_tuning(s, &policy, seed)?.accuracy());
    }
    let mut sum = 0.0;
    for f in folds {
        sum += harness::evaluate(f, &policy, seed)?.accuracy();
    }
    Ok(sum / folds.len() as f64)
}

/// Validation scenarios: `make` builds the scenario of one fold from its setup and instances.
fn fold_scenarios(
    setup: &RecognitionSetup,
    opts: &Options,
    stream: u64,
    make: &dyn Fn(&RecognitionSetup, Vec<WorldInstance>) -> Result<Scenario>,
) -> Result<Vec<Scenario>> {
    let folds = setup.validation_folds(2, opts.tuning_instances, &mut rng(opts.seed, stream))?;
    folds.into_iter().map(|(fs, inst)| make(&fs, inst)).collect()
}

/// Run the greedy baselines, POMDP \[2\] and POMDP-RC on a scenario; rules are tuned and the base
/// rule chosen on the validation scenarios `folds`.
#[allow(clippy::too_many_arguments)]
fn run_methods(
    s: &Scenario,
    folds: &[Scenario],
    opts: &Options,
    experiment: &str,
    scene: &str,
    rules: &[(&str, Heuristic)],
    masking: bool,
    progress: &dyn Fn(&str),
) -> Result<Vec<Row>> {
    let mut rows = Vec::new();
    let d = mean_move_distance(&s.model);
    // The base rule of POMDP-RC's solver: the greedy rule most accurate on validation folds.
    let mut base: Option<(f64, RcBase, &str)> = None;
    for (name, rule) in rules {
        progress(&format!("{experiment} {scene}: {name}"));
        let rule = match rule {
            Heuristic::InforNearest { .. } => tune_infor_nearest(s, folds, d, opts.seed)?,
            r => *r,
        };
        let policy = HeuristicPolicy::new(rule, d);
        let out = harness::evaluate(s, &policy, opts.seed)?;
        let mut row = out.row(s, experiment, scene, name, None);
        if let Heuristic::InforNearest { weight } = rule {
            row.note = Some(format!("weight w = {weight}, chosen on validation folds of the training part"));
        }
        rows.push(row);
        if rule != Heuristic::Random {
            let tuning = validation_accuracy(s, folds, rule, d, opts.seed)?;
            if base.as_ref().is_none_or(|(best, _, _)| tuning > *best) {
                base = Some((tuning, RcBase::new(rule, d), name));
            }
        }
    }
    let (_, base, base_name) = base.unwrap_or((0.0, RcBase::new(Heuristic::Infor, d), "Infor"));
    let base_note = format!(
        "MCVI from the base rule {base_name} (the greedy rule most accurate on validation folds of the training part)"
    );
    progress(&format!("{experiment} {scene}: POMDP [2] (solving)"));
    let penalized = s.penalized(cost_weights(s))?;
    let (guarded, secs) = harness::solve_penalized(penalized, s.rewards.correct, &opts.solve)?;
    rows.push(harness::evaluate(s, &guarded, opts.seed)?.row(s, experiment, scene, "POMDP", Some(secs)));
    progress(&format!("{experiment} {scene}: POMDP-RC (solving, base {base_name})"));
    let (ctrl, secs, (lower, upper)) = harness::solve_rc_bounded(s, &opts.solve, base.clone())?;
    let mut row = harness::evaluate(s, &ctrl, opts.seed)?.row(s, experiment, scene, "POMDP-RC", Some(secs));
    row.note = Some(base_note.clone());
    (row.lower_bound, row.upper_bound) = (Some(lower), Some(upper));
    rows.push(row);
    let mut row = harness::evaluate(s, &MapLabel::new(ctrl), opts.seed)?.row(
        s,
        experiment,
        scene,
        "POMDP-RC MAP label",
        Some(secs),
    );
    row.note = Some("the same policy; classify actions name the exact posterior's most likely class".into());
    rows.push(row);
    if masking {
        progress(&format!("{experiment} {scene}: POMDP-RC masking (solving)"));
        let masked = s.model.clone().with_mode(Mode::Masking);
        let (ctrl, secs) = harness::solve_model(&masked, &opts.solve, base)?;
        let mut row = harness::evaluate(s, &ctrl, opts.seed)?.row(s, experiment, scene, "POMDP-RC masking", Some(secs));
        row.note = Some(base_note);
        rows.push(row);
    }
    Ok(rows)
}

/// Choose Infor+Nearest's weight on the validation folds.
fn tune_infor_nearest(s: &Scenario, folds: &[Scenario], d: f64, seed: u64) -> Result<Heuristic> {
    let mut best = (f64::NEG_INFINITY, 0.0);
    for w in [0.03, 0.1, 0.3, 1.0] {
        let acc = validation_accuracy(s, folds, Heuristic::InforNearest { weight: w }, d, seed)?;
        if acc > best.0 {
            best = (acc, w);
        }
    }
    Ok(Heuristic::InforNearest { weight: best.1 })
}

/// Tables 2 and 3: scenes S1-S3, 20 PCA dimensions, 8 quantization levels, at most 12 observations.
///
/// # Errors
/// From data generation, the scenarios, the solver.
pub fn vehicle_table(which: Vehicles, opts: &Options, progress: &dyn Fn(&str)) -> Result<Vec<Row>> {
    let (cfg, experiment, test_fraction) = match which {
        Vehicles::MstarLike => (VehicleConfig::mstar_like(), "table2", 0.5),
        Vehicles::CvdomeLike => (VehicleConfig::cvdome_like(), "table3", 0.3),
    };
    let raw = synthetic::vehicles(&cfg, &mut rng(opts.seed, 1))?;
    vehicle_rows(&raw, experiment, test_fraction, opts, progress)
}

/// Tables 2 and 3 on any multi-view data set (a user's MSTAR or COIL folder, say).
///
/// # Errors
/// From the pipeline, the scenarios, the solver.
pub fn vehicle_rows(
    raw: &Dataset,
    experiment: &str,
    test_fraction: f64,
    opts: &Options,
    progress: &dyn Fn(&str),
) -> Result<Vec<Row>> {
    let mut r = rng(opts.seed, 2);
    let setup = RecognitionSetup::fit(raw, &PipelineConfig::paper_vehicles(), test_fraction, 1.0, &mut r)?;
    let test = setup.instances(&setup.split.test, opts.test_instances, &mut r)?;
    let tuning = setup.instances(&setup.split.train, opts.tuning_instances, &mut r)?;
    let rules = [
        ("Infor", Heuristic::Infor),
        ("Nearest", Heuristic::Nearest),
        ("Infor+Nearest", Heuristic::InforNearest { weight: 0.0 }),
        ("Random", Heuristic::Random),
    ];
    let mut rows = Vec::new();
    for preset in ScenePreset::ALL {
        let scene = Scene::preset(preset, raw.n_views())?;
        let make = |setup: &RecognitionSetup, test: Vec<WorldInstance>| -> Result<Scenario> {
            Scenario::new(
                setup,
                distance_and_count(&scene, 12)?,
                Rewards::default(),
                Repeat::SameValue,
                true,
                test,
                tuning.clone(),
                Mode::Penalty,
            )
        };
        let s = make(&setup, test.clone())?;
        let folds = fold_scenarios(&setup, opts, 7, &make)?;
        // The masking mode beside the penalty: in the first scene only, to keep the run short.
        let masking = preset == ScenePreset::S1;
        rows.extend(run_methods(&s, &folds, opts, experiment, preset.name(), &rules, masking, progress)?);
    }
    Ok(rows)
}

/// Table 4: audio (1 memory unit) or visual (4 units) readings, 8 units in all, S2 geometry.
///
/// # Errors
/// From data generation, the scenarios, the solver.
pub fn audio_visual_table(opts: &Options, progress: &dyn Fn(&str)) -> Result<Vec<Row>> {
    let raw = synthetic::audio_visual(&AudioVisualConfig::default(), &mut rng(opts.seed, 3))?;
    let mut r = rng(opts.seed, 4);
    let config = PipelineConfig {
        scaling: Scaling::Standardize,
        pca_dims: Some(10),
        quantizer: QuantizerSpec::Uniform { bits: 3 },
    };
    let setup = RecognitionSetup::fit(&raw, &config, 0.3, 1.0, &mut r)?;
    let test = setup.instances(&setup.split.test, opts.test_instances, &mut r)?;
    let tuning = setup.instances(&setup.split.train, opts.tuning_instances, &mut r)?;
    let scene = Scene::preset(ScenePreset::S2, raw.n_views())?;
    let audio =
        raw.sensors().iter().position(|s| s.name == "audio").ok_or_else(|| Error::invalid("data", "no audio"))?;
    let mut memory = vec![4.0; raw.n_sensors()];
    memory[audio] = 1.0;
    let mut budgets = distance_and_count(&scene, 12)?;
    budgets
        .push(Budget { resource: Resource::integer("memory", "units", 8)?, consumption: Consumption::Memory(memory) });
    let make = |setup: &RecognitionSetup, test: Vec<WorldInstance>| -> Result<Scenario> {
        Scenario::new(
            setup,
            budgets.clone(),
            Rewards::default(),
            Repeat::SameValue,
            true,
            test,
            tuning.clone(),
            Mode::Penalty,
        )
    };
    let s = make(&setup, test)?;
    let folds = fold_scenarios(&setup, opts, 8, &make)?;
    let rules = [
        ("Lowest mem", Heuristic::LowestMemory { sensor: audio }),
        ("Infor", Heuristic::Infor),
        ("Nearest", Heuristic::Nearest),
        ("Random", Heuristic::Random),
    ];
    run_methods(&s, &folds, opts, "table4", "S2", &rules, false, progress)
}

/// Table 5: adaptive quantization on the three-class 1-D toy with a 6-bit budget, against fixed
/// 1-, 2- and 3-bit uniform quantizers. Every reading is a new measurement ([`Repeat::FreshDraw`]).
///
/// # Errors
/// From data generation, the scenarios, the solver.
pub fn quantization_table(opts: &Options, progress: &dyn Fn(&str)) -> Result<Vec<Row>> {
    let raw =
        synthetic::toy_1d(&Toy1dConfig { samples_per_class: 1000, ..Default::default() }, &mut rng(opts.seed, 5))?;
    let mut r = rng(opts.seed, 6);
    let split = raw.split(0.5, &mut r)?;
    let data = Arc::new(raw);
    let uniform = |bits: u32| -> Result<ObserveSpec> {
        Ok(ObserveSpec {
            name: format!("{bits}-bit uniform"),
            sensor: 0,
            feature: 0,
            quantizer: Quantizer::uniform(0.0, 1.0, 1 << bits)?,
        })
    };
    // The adaptive quantizers POMDP-RC chooses among: the three uniform ones, and 1-bit and 2-bit
    // quantizers whose cuts lie where the class information is (the left part of the axis).
    let mut adaptive = vec![uniform(1)?, uniform(2)?, uniform(3)?];
    for cut in [1.0 / 8.0, 2.0 / 8.0, 3.0 / 8.0] {
        adaptive.push(ObserveSpec {
            name: format!("1-bit cut {cut}"),
            sensor: 0,
            feature: 0,
            quantizer: Quantizer::from_edges_midpoints(vec![cut], 0.0, 1.0)?,
        });
    }
    adaptive.push(ObserveSpec {
        name: "2-bit cuts 1/8 2/8 3/8".into(),
        sensor: 0,
        feature: 0,
        quantizer: Quantizer::from_edges_midpoints(vec![1.0 / 8.0, 2.0 / 8.0, 3.0 / 8.0], 0.0, 1.0)?,
    });
    let instances = |part: &[usize], n: usize, r: &mut rand::rngs::StdRng| -> Vec<WorldInstance> {
        let by_class: Vec<Vec<usize>> = (0..data.n_classes())
            .map(|c| part.iter().copied().filter(|&i| data.samples()[i].class == c).collect())
            .collect();
        (0..n)
            .map(|_| {
                let class = r.random_range(0..data.n_classes());
                let pool = &by_class[class];
                let samples = (0..8).map(|_| pool[r.random_range(0..pool.len())]).collect();
                WorldInstance { class, initial_view: 0, samples }
            })
            .collect()
    };
    let test = instances(&split.test, opts.test_instances, &mut r);
    let tuning = instances(&split.train, opts.tuning_instances, &mut r);
    let bits = || -> Result<Vec<Budget>> {
        Ok(vec![Budget { resource: Resource::integer("bits", "bits", 6)?, consumption: Consumption::Bits }])
    };
    let mut rows = Vec::new();
    for b in 1..=3 {
        let name = format!("{b}-bit uniform");
        progress(&format!("table5: {name}"));
        let setup = RecognitionSetup::with_specs(Arc::clone(&data), split.clone(), vec![uniform(b)?], 1.0)?;
        let s = Scenario::new(
            &setup,
            bits()?,
            Rewards::default(),
            Repeat::FreshDraw,
            false,
            test.clone(),
            tuning.clone(),
            Mode::Penalty,
        )?;
        // A fixed quantizer: read until the bits run out, then classify by the posterior.
        let out = harness::evaluate(&s, &HeuristicPolicy::new(Heuristic::Nearest, 1.0), opts.seed)?;
        rows.push(out.row(&s, "table5", "6 bits", &name, None));
    }
    let setup = RecognitionSetup::with_specs(Arc::clone(&data), split, adaptive, 1.0)?;
    let s = Scenario::new(&setup, bits()?, Rewards::default(), Repeat::FreshDraw, false, test, tuning, Mode::Penalty)?;
    // The base rule: Infor or information per bit, whichever is more accurate on training instances.
    let mut base: Option<(f64, Heuristic, &str)> = None;
    for (name, rule) in [("Infor", Heuristic::Infor), ("Infor per bit", Heuristic::InforPerCost { resource: 0 })] {
        let policy = HeuristicPolicy::new(rule, 1.0);
        progress(&format!("table5: {name} adaptive"));
        let out = harness::evaluate(&s, &policy, opts.seed)?;
        rows.push(out.row(&s, "table5", "6 bits", &format!("{name} adaptive"), None));
        let tuning = harness::evaluate_tuning(&s, &policy, opts.seed)?.accuracy();
        if base.is_none_or(|(best, _, _)| tuning > best) {
            base = Some((tuning, rule, name));
        }
    }
    let (_, rule, name) = base.unwrap_or((0.0, Heuristic::Infor, "Infor"));
    progress(&format!("table5: POMDP-RC adaptive (solving, base {name})"));
    let (ctrl, secs) = harness::solve_rc(&s, &opts.toy_solve, RcBase::new(rule, 1.0))?;
    let mut row = harness::evaluate(&s, &ctrl, opts.seed)?.row(&s, "table5", "6 bits", "POMDP-RC adaptive", Some(secs));
    row.note = Some(format!(
        "MCVI from the base rule {name} over the adaptive quantizers (the more accurate on training instances)"
    ));
    rows.push(row);
    Ok(rows)
}

/// Every experiment, in table order.
///
/// # Errors
/// From any experiment.
pub fn run_all(opts: &Options, progress: &dyn Fn(&str)) -> Result<Vec<Row>> {
    let mut rows = vehicle_table(Vehicles::MstarLike, opts, progress)?;
    rows.extend(vehicle_table(Vehicles::CvdomeLike, opts, progress)?);
    rows.extend(audio_visual_table(opts, progress)?);
    rows.extend(quantization_table(opts, progress)?);
    Ok(rows)
}

/// The rows as Markdown tables, one per experiment and scene.
pub fn markdown(rows: &[Row]) -> String {
    let mut out = String::new();
    let mut keys: Vec<(String, String)> = Vec::new();
    for r in rows {
        let k = (r.experiment.clone(), r.scene.clone());
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    for (experiment, scene) in keys {
        out.push_str(&format!("\n### {experiment}, {scene}\n\n"));
        let group: Vec<&Row> = rows.iter().filter(|r| r.experiment == experiment && r.scene == scene).collect();
        let resources: Vec<String> = group[0].remaining.keys().cloned().collect();
        let sensors: Vec<String> = group[0].observations.keys().cloned().collect();
        out.push_str("| method | accuracy (%) | ");
        for r in &resources {
            out.push_str(&format!("remaining {r} | "));
        }
        for s in &sensors {
            out.push_str(&format!("#obs {s} | "));
        }
        out.push_str("steps | depleted (%) | solve (s) | L(b0), U(b0) |\n|---|---|");
        for _ in 0..resources.len() + sensors.len() + 4 {
            out.push_str("---|");
        }
        out.push('\n');
        for r in group {
            out.push_str(&format!("| {} | {:.1} ± {:.1} | ", r.method, 100.0 * r.accuracy, 100.0 * r.accuracy_ci95));
            for k in &resources {
                out.push_str(&format!("{:.2} | ", r.remaining[k]));
            }
            for k in &sensors {
                out.push_str(&format!("{:.2} | ", r.observations[k]));
            }
            let solve = r.solve_s.map_or("-".to_string(), |s| format!("{s:.1}"));
            let bounds = match (r.lower_bound, r.upper_bound) {
                (Some(l), Some(u)) => format!("{l:.2}, {u:.2}"),
                _ => "-".to_string(),
            };
            out.push_str(&format!("{:.1} | {:.1} | {solve} | {bounds} |\n", r.steps, 100.0 * r.depleted));
        }
    }
    out
}
