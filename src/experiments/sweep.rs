//! Where planning pays: POMDP-RC against the greedy rules over a sweep of budgets and data (issue 16).
//!
//! The MSTAR-like vehicles ([`VehicleParams::mstar_like`]: 10 classes, 12 views) in the geometry of
//! scene S1, with three things swept one at a time from the base point (S1's distance budget, 12
//! readings, the preset's informativeness profile):
//!
//! - **distance**: S1's budget of 15000 times 0.25, 0.5, 1 and 2 (the scene otherwise S1's), with 12
//!   readings;
//! - **readings**: 4, 8, 12 and 16 at S1's distance;
//! - **view sharpness**: the exponent `p` of the views' informativeness profile
//!   ([`VehicleParams::sharpness`]: `w(theta) = w_min + (1 - w_min) ((1 + cos(theta - theta*)) / 2)^p`,
//!   `w_min = 0.3`) at 0, 2 (the preset), 8 and 32: from every view as informative as the best one
//!   (`p = 0`) to one side of the vehicle far more informative than the rest (`p = 32`: the views
//!   60 degrees off the best keep about 0.3 of its signal, the floor).
//!
//! Every sharpness has its own data set, drawn from the same stream as the others, so the class
//! signatures, noise, split and instances are the same draws and only the informativeness differs.
//! Each data set's [`RecognitionSetup`], test and tuning instances and validation folds are built
//! once and shared by the points on it.
//!
//! Each point runs the greedy rules Infor, Nearest and Infor+Nearest (its weight chosen on the
//! validation folds, as in Tables 2-3) and the paper's Infor ([`Heuristic::PaperInfor`]), and
//! POMDP-RC solved by MCVI from the greedy rule most accurate on the validation folds
//! ([`crate::rc::solve_rc_bounded`]: also the bounds L(b0) and U(b0) of the planning model). The
//! POMDP-RC row carries the paired difference against the greedy rule most accurate on the test
//! instances (chosen on the test instances, which favours the greedy side) and L(b0), U(b0).
//! `U(b0) / r_c` bounds the accuracy any policy reaches *in the planning model* (no discounting,
//! only correct labels are rewarded); it relaxes travel, so it is loosest where distance binds.
//!
//! Sizes ([`SweepParams::for_run`]): four tenths of the run's test instances (400 in the full run,
//! 80 with `--quick`), the run's tuning instances per validation fold (300, 100) and the run's MCVI
//! settings (4 trials of 20 particles, 2 of 10 with `--quick`). The ten points took 89 s on 2 cores
//! in the full run at 64abc6e and 15 s with `--quick`; the solves are nearly all of it.
//!
//! Outputs ([`sweep()`]): one [`Row`] per (point, method) with experiment `sweep` and the point's
//! label as scene; `sweep.svg` (a panel per swept quantity: accuracy with 95% intervals of POMDP-RC,
//! the best greedy rule and the paper's Infor, and `U(b0) / r_c` as a dashed line), `sweep.json` (the
//! points' summaries) and `sweep.md` (the same as one table).

use super::*;
use crate::Error;
use crate::Result;
use crate::common::{SolveParams, Stream, stream};
use crate::rc::{self, Heuristic, HeuristicPolicy, RcBase, RecognitionSetup, Scenario, WorldInstance};
use crate::report::{Paired, Panel, PanelSeries, Row, SeriesStyle, interval_panels_svg};
use datasets::features::PipelineParams;
use datasets::synthetic::{self, VehicleParams};
use dubins::{Scene, ScenePreset};
use mcvi_solver::WithBase;
use mcvi_solver::rollout::{Rollout, RolloutParams};
use serde::Serialize;
use std::fmt::Write as _;

/// The experiment name of the sweep's rows.
pub const SWEEP_EXPERIMENT: &str = "sweep";

/// One point of the sweep: the budgets and the data's informativeness profile.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SweepPoint {
    /// The distance budget as a multiple of scene S1's.
    pub distance_scale: f64,
    /// The readings allowed.
    pub readings: u64,
    /// The exponent `p` of the views' informativeness profile ([`VehicleParams::sharpness`]).
    pub sharpness: f64,
}

impl SweepPoint {
    /// The base point: S1's distance budget, 12 readings, the preset's sharpness 2.
    pub const BASE: SweepPoint = SweepPoint { distance_scale: 1.0, readings: 12, sharpness: 2.0 };

    /// The point's name, by what differs from [`SweepPoint::BASE`]: `distance 0.5x`, `readings 4`,
    /// `sharpness 8`, several of them joined by commas, or `base (distance 1x, readings 12,
    /// sharpness 2)`.
    ///
    /// ```
    /// use activerec::experiments::SweepPoint;
    /// assert_eq!(SweepPoint { distance_scale: 0.25, ..SweepPoint::BASE }.label(), "distance 0.25x");
    /// assert_eq!(SweepPoint { readings: 4, sharpness: 8.0, ..SweepPoint::BASE }.label(), "readings 4, sharpness 8");
    /// assert!(SweepPoint::BASE.label().starts_with("base"));
    /// ```
    pub fn label(&self) -> String {
        let b = SweepPoint::BASE;
        let parts: Vec<String> = [
            (self.distance_scale != b.distance_scale).then(|| format!("distance {}x", self.distance_scale)),
            (self.readings != b.readings).then(|| format!("readings {}", self.readings)),
            (self.sharpness != b.sharpness).then(|| format!("sharpness {}", self.sharpness)),
        ]
        .into_iter()
        .flatten()
        .collect();
        if parts.is_empty() {
            format!("base (distance {}x, readings {}, sharpness {})", b.distance_scale, b.readings, b.sharpness)
        } else {
            parts.join(", ")
        }
    }

    /// Checks the point as `points[i]` of a [`SweepParams`].
    fn check(&self, i: usize) -> Result<()> {
        let bad = |field: &str, value: &dyn std::fmt::Display, must: &str| {
            Error::setting(format!("points[{i}].{field}"), value, format!("{must} (sweep point `{}`)", self.label()))
        };
        if !(self.distance_scale.is_finite() && self.distance_scale > 0.0) {
            return Err(bad("distance_scale", &self.distance_scale, "must be positive and finite"));
        }
        if self.readings == 0 {
            return Err(bad("readings", &self.readings, "must be at least 1"));
        }
        if !(self.sharpness.is_finite() && self.sharpness >= 0.0) {
            return Err(bad("sharpness", &self.sharpness, "must be finite and >= 0"));
        }
        Ok(())
    }
}

/// What the sweep runs: the data, the points, the sizes and the seed; not yet checked
/// ([`SweepParams::check`] gives the [`SweepPlan`] that [`run_sweep`] takes).
#[derive(Debug, Clone, PartialEq)]
pub struct SweepParams {
    /// The vehicles; each point's [`SweepPoint::sharpness`] replaces [`VehicleParams::sharpness`].
    pub vehicles: VehicleParams,
    /// The fraction of each (class, view) cell held out for test instances.
    pub test_fraction: f64,
    /// The points, in the order their rows come.
    pub points: Vec<SweepPoint>,
    /// Test instances per point (the same instances at every point of one data set).
    pub test_instances: usize,
    /// Instances per validation fold.
    pub tuning_instances: usize,
    /// The MCVI settings of POMDP-RC.
    pub solve: SolveParams,
    /// Also run the online rollout improvement of POMDP-RC's base rule at every point
    /// ([`mcvi_solver::rollout`]; the `rollout` experiment), with these settings; `None` in a
    /// run's sweep.
    pub rollout: Option<RolloutParams>,
    /// The seed of the data, splits, instances and evaluations.
    pub seed: u64,
}

impl SweepParams {
    /// The points of the module docs: distance 0.25x, 0.5x, 1x (the base) and 2x; readings 4, 8
    /// and 16; sharpness 0, 8 and 32.
    pub fn default_points() -> Vec<SweepPoint> {
        let b = SweepPoint::BASE;
        let mut points: Vec<SweepPoint> =
            [0.25, 0.5, 1.0, 2.0].into_iter().map(|d| SweepPoint { distance_scale: d, ..b }).collect();
        points.extend([4, 8, 16].into_iter().map(|n| SweepPoint { readings: n, ..b }));
        points.extend([0.0, 8.0, 32.0].into_iter().map(|p| SweepPoint { sharpness: p, ..b }));
        points
    }

    /// The sweep of a run: the MSTAR-like vehicles with half of every cell held out (as Table 2),
    /// [`SweepParams::default_points`], four tenths of the run's test instances (at least 1), its
    /// tuning instances per fold, and its MCVI settings [`Run::solve`].
    ///
    /// ```
    /// use activerec::experiments::{RunParams, SweepParams};
    /// let c = SweepParams::for_run(&RunParams::full().check()?);
    /// assert_eq!((c.points.len(), c.test_instances), (10, 400));
    /// assert_eq!(c.solve, RunParams::full().solve);
    /// # Ok::<(), activerec::Error>(())
    /// ```
    pub fn for_run(run: &Run) -> Self {
        SweepParams {
            vehicles: VehicleParams::mstar_like(),
            test_fraction: 0.5,
            points: Self::default_points(),
            test_instances: (run.test_instances() * 2 / 5).max(1),
            tuning_instances: run.tuning_instances(),
            solve: run.solve(),
            rollout: None,
            seed: run.seed(),
        }
    }

    /// The plan these settings describe, once each is valid: at least one point, each with a positive
    /// finite distance scale, at least one reading and a finite non-negative sharpness; at least one
    /// test and one tuning instance; a test fraction strictly between 0 and 1; vehicles that
    /// [`VehicleParams::check`] accepts; solve settings that [`SolveParams::check`] accepts.
    ///
    /// ```
    /// use activerec::experiments::{RunParams, SweepParams};
    /// let run = RunParams::quick().check()?;
    /// assert!(SweepParams::for_run(&run).check().is_ok());
    /// let e = SweepParams { test_fraction: 1.0, ..SweepParams::for_run(&run) }.check().unwrap_err();
    /// assert!(e.to_string().contains("test_fraction"), "{e}");
    /// # Ok::<(), activerec::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::InvalidSetting`] naming the first bad setting (a point's as `points[4].readings`,
    /// with its label; the solve's as `solve.particles`); [`Error::Data`] with
    /// [`datasets::Error::InvalidSetting`] for the vehicles.
    pub fn check(&self) -> Result<SweepPlan> {
        if self.points.is_empty() {
            return Err(Error::setting("points", "[]", "no points to run"));
        }
        for (i, p) in self.points.iter().enumerate() {
            p.check(i)?;
        }
        if self.test_instances == 0 {
            return Err(Error::setting("test_instances", self.test_instances, "must be at least 1"));
        }
        if self.tuning_instances == 0 {
            return Err(Error::setting("tuning_instances", self.tuning_instances, "must be at least 1"));
        }
        if !(self.test_fraction > 0.0 && self.test_fraction < 1.0) {
            return Err(Error::setting("test_fraction", self.test_fraction, "must lie strictly between 0 and 1"));
        }
        self.vehicles.check()?;
        super::check_solve("solve", &self.solve)?;
        if let Some(r) = self.rollout {
            r.check().map_err(|e| Error::setting("rollout", format!("{r:?}"), e.to_string()))?;
        }
        Ok(SweepPlan(self.clone()))
    }
}

/// Checked sweep settings ([`SweepParams::check`]).
#[derive(Debug, Clone, PartialEq)]
pub struct SweepPlan(SweepParams);

impl SweepPlan {
    /// The settings.
    pub fn params(&self) -> &SweepParams {
        &self.0
    }
}

/// An accuracy on test instances with the half-width of its 95% interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Estimate {
    /// The accuracy, in [0, 1].
    pub accuracy: f64,
    /// The half-width of its 95% interval.
    pub ci95: f64,
}

impl Estimate {
    fn of(row: &Row) -> Self {
        Estimate { accuracy: row.accuracy, ci95: row.accuracy_ci95 }
    }
}

/// One point's result: what the figure and the summary table show.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PointResult {
    /// The point.
    pub point: SweepPoint,
    /// Its label ([`SweepPoint::label`]), the rows' scene.
    pub label: String,
    /// POMDP-RC on the test instances.
    pub pomdp_rc: Estimate,
    /// The greedy rule most accurate on the test instances.
    pub best_greedy: String,
    /// Its accuracy.
    pub best_greedy_accuracy: Estimate,
    /// POMDP-RC's paired difference against it.
    pub vs_best_greedy: Paired,
    /// The paper's Infor on the test instances.
    pub paper_infor: Estimate,
    /// The base rule POMDP-RC was solved from (chosen on the validation folds).
    pub base: String,
    /// POMDP-RC's paired difference against its base rule: what the planning added to the rule it
    /// starts from (the rest of the difference against the best greedy rule is the base's choice).
    pub vs_base: Paired,
    /// Each greedy rule's mean accuracy on the validation folds, which chose the base.
    pub validation: Vec<(String, f64)>,
    /// L(b0) of the planning model.
    pub lower_bound: f64,
    /// U(b0) of the planning model.
    pub upper_bound: f64,
    /// `U(b0) / r_c`: no policy's accuracy in the planning model exceeds it.
    pub bound_accuracy: f64,
    /// The solve time in seconds.
    pub solve_s: f64,
    /// The online rollout improvement of the base rule, where [`SweepParams::rollout`] asked for it.
    pub rollout: Option<RolloutResult>,
}

/// The online rollout improvement of POMDP-RC's base rule at one point ([`mcvi_solver::rollout`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RolloutResult {
    /// Its accuracy on the test instances.
    pub accuracy: Estimate,
    /// Its paired difference against the greedy rule most accurate on the test instances.
    pub vs_best_greedy: Paired,
    /// Its paired difference against the base rule it improves.
    pub vs_base: Paired,
    /// The fraction of its decisions that took another action than the base rule's.
    pub departures: f64,
    /// The seconds its test episodes took.
    pub seconds: f64,
}

impl PointResult {
    /// Whether POMDP-RC beats the best greedy rule by at least `points` percentage points with its
    /// paired 95% interval excluding 0.
    pub fn planning_pays(&self, points: f64) -> bool {
        let p = &self.vs_best_greedy;
        100.0 * p.difference >= points && p.difference - p.ci95 > 0.0
    }
}

/// The sweep's results: the rows of every point and the points' summaries.
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    /// One row per (point, method), experiment [`SWEEP_EXPERIMENT`].
    pub rows: Vec<Row>,
    /// One summary per point, in the order of [`SweepParams::points`].
    pub points: Vec<PointResult>,
}

/// The sweep as a run's experiment: its rows and the files `sweep.svg`, `sweep.json`, `sweep.md`.
///
/// # Errors
/// As [`run_sweep`], and from serialising the summaries.
pub fn sweep(run: &Run, progress: &dyn Fn(&str)) -> Result<Outputs> {
    let result = run_sweep(&SweepParams::for_run(run).check()?, progress)?;
    let files = vec![
        ("sweep.svg".to_string(), result.svg()?),
        ("sweep.json".to_string(), serde_json::to_string_pretty(&result.points)?),
        ("sweep.md".to_string(), result.markdown()),
    ];
    Ok(Outputs { rows: result.rows, files })
}

/// The experiment name of the rollout experiment's rows.
pub const ROLLOUT_EXPERIMENT: &str = "rollout";

/// The settings of the `rollout` experiment for a run: the sweep's points distance 0.25x and 0.5x,
/// the base point, readings 4 and sharpness 32 (where the best greedy rule is furthest below
/// certainty), a fifth of the run's test instances, and 8 runs per class and action with a gate of
/// 3 standard errors (a Bonferroni level for about 40 actions).
///
/// ```
/// use activerec::experiments::{RunParams, rollout_params};
/// let p = rollout_params(&RunParams::full().check()?);
/// assert_eq!((p.points.len(), p.test_instances), (5, 200));
/// assert_eq!(p.rollout.map(|r| r.samples), Some(8));
/// # Ok::<(), activerec::Error>(())
/// ```
pub fn rollout_params(run: &Run) -> SweepParams {
    let b = SweepPoint::BASE;
    SweepParams {
        points: vec![
            SweepPoint { distance_scale: 0.25, ..b },
            SweepPoint { distance_scale: 0.5, ..b },
            b,
            SweepPoint { readings: 4, ..b },
            SweepPoint { sharpness: 32.0, ..b },
        ],
        test_instances: (run.test_instances() / 5).max(1),
        rollout: Some(RolloutParams { samples: 8, z: 3.0 }),
        ..SweepParams::for_run(run)
    }
}

/// A second planner at five of the sweep's points ([`rollout_params`]): the online rollout
/// improvement of POMDP-RC's base rule ([`mcvi_solver::rollout`]) beside the greedy rules and
/// POMDP-RC. Rows of experiment [`ROLLOUT_EXPERIMENT`] and the files `rollout.md`, `rollout.json`.
///
/// # Errors
/// As [`run_sweep`].
pub fn rollout(run: &Run, progress: &dyn Fn(&str)) -> Result<Outputs> {
    let result = run_sweep(&rollout_params(run).check()?, progress)?;
    let mut rows = result.rows.clone();
    for r in &mut rows {
        r.experiment = ROLLOUT_EXPERIMENT.to_string();
    }
    let files = vec![
        ("rollout.json".to_string(), serde_json::to_string_pretty(&result.points)?),
        ("rollout.md".to_string(), result.rollout_markdown()),
    ];
    Ok(Outputs { rows, files })
}

/// The data of one sharpness: its setup, instances and validation folds.
struct PointData {
    setup: RecognitionSetup,
    test: Vec<WorldInstance>,
    tuning: Vec<WorldInstance>,
    folds: Vec<(RecognitionSetup, Vec<WorldInstance>)>,
}

impl PointData {
    fn new(cfg: &SweepParams, sharpness: f64) -> Result<Self> {
        let vehicles = VehicleParams { sharpness, ..cfg.vehicles.clone() };
        // One fresh stream per data set: every sharpness gets the same draws.
        let mut r = stream(cfg.seed, Stream::Sweep);
        let raw = synthetic::vehicles(&vehicles.check()?, &mut r)?;
        let setup =
            RecognitionSetup::fit(&raw, &PipelineParams::paper_vehicles().check()?, cfg.test_fraction, 1.0, &mut r)?;
        let test = setup.instances(&setup.split.test, cfg.test_instances, &mut r)?;
        let tuning = setup.instances(&setup.split.train, cfg.tuning_instances, &mut r)?;
        let folds = setup.validation_folds(
            setup.fold_count(rc::VALIDATION_FOLDS),
            cfg.tuning_instances,
            &mut stream(cfg.seed, Stream::ValidationFolds),
        )?;
        Ok(PointData { setup, test, tuning, folds })
    }

    /// The scenario of `point` on the test instances and on each validation fold.
    fn scenarios(&self, point: &SweepPoint, views: usize) -> Result<(Scenario, Vec<Scenario>)> {
        let (range, straight, radius, budget) = ScenePreset::S1.parameters();
        let scene = Scene::new(range, straight, radius, budget * point.distance_scale, views)?;
        let budgets = distance_and_count(&scene, point.readings)?;
        let make = |setup: &RecognitionSetup, test: Vec<WorldInstance>| {
            Scenario::builder(setup).budgets(budgets.clone()).test(test).tuning(self.tuning.clone()).build()
        };
        let s = make(&self.setup, self.test.clone())?;
        let folds = self.folds.iter().map(|(fs, inst)| make(fs, inst.clone())).collect::<Result<Vec<_>>>()?;
        Ok((s, folds))
    }
}

/// Run every point of `plan`.
///
/// # Errors
/// From data generation, the scenarios, the solver and the evaluations.
pub fn run_sweep(plan: &SweepPlan, progress: &dyn Fn(&str)) -> Result<Sweep> {
    let cfg = plan.params();
    let mut data: Vec<(u64, PointData)> = Vec::new();
    let mut sweep = Sweep { rows: Vec::new(), points: Vec::new() };
    for point in &cfg.points {
        let key = point.sharpness.to_bits();
        let at = match data.iter().position(|(k, _)| *k == key) {
            Some(at) => at,
            None => {
                progress(&format!("{SWEEP_EXPERIMENT}: data at sharpness {}", point.sharpness));
                data.push((key, PointData::new(cfg, point.sharpness)?));
                data.len() - 1
            }
        };
        let d = &data[at].1;
        let (s, folds) = d.scenarios(point, cfg.vehicles.n_views)?;
        let (rows, result) = run_point(&s, &folds, point, cfg, progress)?;
        sweep.rows.extend(rows);
        sweep.points.push(result);
    }
    Ok(sweep)
}

/// The greedy rules, POMDP-RC and its bounds at one point.
fn run_point(
    s: &Scenario,
    folds: &[Scenario],
    point: &SweepPoint,
    cfg: &SweepParams,
    progress: &dyn Fn(&str),
) -> Result<(Vec<Row>, PointResult)> {
    let label = point.label();
    let seed = cfg.seed;
    let d = rc::mean_move_distance(&s.model);
    progress(&format!("{SWEEP_EXPERIMENT} {label}: greedy rules"));
    let rules = [
        ("Infor", Heuristic::Infor),
        ("Nearest", Heuristic::Nearest),
        ("Infor+Nearest", tune_infor_nearest(s, folds, d, seed)?),
        ("Infor (paper's)", Heuristic::PaperInfor),
    ];
    let mut rows = Vec::new();
    // Per rule: its test outcomes and its mean accuracy on the validation folds.
    let mut scored: Vec<(Vec<bool>, f64)> = Vec::new();
    for (name, rule) in rules {
        let out = rc::evaluate(s, &HeuristicPolicy::new(rule, d), seed)?;
        let mut row = out.row(s, SWEEP_EXPERIMENT, &label, name, None);
        if let Heuristic::InforNearest { weight } = rule {
            row.note = Some(format!("weight w = {weight}, chosen on validation folds of the training part"));
        }
        scored.push((out.outcomes.iter().map(|o| o.correct).collect(), validation_accuracy(s, folds, rule, d, seed)?));
        rows.push(row);
    }
    // The first of the most accurate on test (paired against), and on the folds (the base).
    let first_max = |key: &dyn Fn(usize) -> f64| (0..rules.len()).fold(0, |b, i| if key(i) > key(b) { i } else { b });
    let best = first_max(&|i| rows[i].accuracy);
    let base = first_max(&|i| scored[i].1);
    let paper = rules.iter().position(|(_, r)| *r == Heuristic::PaperInfor).unwrap_or(rules.len() - 1);
    let (best_name, best_estimate, paper_infor) =
        (rules[best].0, Estimate::of(&rows[best]), Estimate::of(&rows[paper]));
    let (base_name, base_rule) = rules[base];
    progress(&format!("{SWEEP_EXPERIMENT} {label}: POMDP-RC (solving, base {base_name})"));
    let solved = rc::solve_rc_bounded(s, &cfg.solve, RcBase::new(base_rule, d))?;
    let (secs, (lower, upper)) = (solved.seconds, solved.bounds());
    let out = rc::evaluate(s, &solved.controller, seed)?;
    let correct: Vec<bool> = out.outcomes.iter().map(|o| o.correct).collect();
    let paired = Paired::of(&correct, &scored[best].0, best_name);
    let vs_base = Paired::of(&correct, &scored[base].0, base_name);
    let mut row = out.row(s, SWEEP_EXPERIMENT, &label, "POMDP-RC", Some(secs));
    row.vs_best_greedy = Some(paired.clone());
    (row.lower_bound, row.upper_bound) = (Some(lower), Some(upper));
    let validation: Vec<(String, f64)> =
        rules.iter().zip(&scored).map(|((n, _), (_, v))| (n.to_string(), *v)).collect();
    let listed: Vec<String> = validation.iter().map(|(n, v)| format!("{n} {:.1}", 100.0 * v)).collect();
    row.note = Some(format!(
        "MCVI from the base rule {base_name}, the greedy rule most accurate on validation folds of the training part ({} %); {}; {}; {:+.1} ± {:.1} points against it on test",
        listed.join(", "),
        solved.check_note(),
        solved.room_note(),
        100.0 * vs_base.difference,
        100.0 * vs_base.ci95
    ));
    let pomdp_rc = Estimate::of(&row);
    rows.push(row);
    let rollout = match cfg.rollout {
        Some(params) => {
            progress(&format!("{SWEEP_EXPERIMENT} {label}: rollout over {base_name}"));
            let started = std::time::Instant::now();
            let planning = WithBase::new(s.model.clone(), RcBase::new(base_rule, d), crate::common::BASE_ROLLOUT_STEPS);
            let policy = Rollout::new(std::sync::Arc::new(planning), params)?;
            let out = rc::evaluate(s, &policy, seed)?;
            let seconds = started.elapsed().as_secs_f64();
            let correct: Vec<bool> = out.outcomes.iter().map(|o| o.correct).collect();
            let (decisions, departures) = policy.departures();
            let departures = departures as f64 / decisions.max(1) as f64;
            let mut r = out.row(s, SWEEP_EXPERIMENT, &label, "POMDP-RC rollout", Some(seconds));
            let (vs_best, vs_base) =
                (Paired::of(&correct, &scored[best].0, best_name), Paired::of(&correct, &scored[base].0, base_name));
            r.vs_best_greedy = Some(vs_best.clone());
            r.note = Some(format!(
                "online rollout over the base rule {base_name} ({} runs per class and action, gate {} standard errors); \
                 it left the base's action at {:.1}% of its decisions; {:+.1} ± {:.1} points against the base on test",
                params.samples,
                params.z,
                100.0 * departures,
                100.0 * vs_base.difference,
                100.0 * vs_base.ci95
            ));
            let accuracy = Estimate::of(&r);
            rows.push(r);
            Some(RolloutResult { accuracy, vs_best_greedy: vs_best, vs_base, departures, seconds })
        }
        None => None,
    };
    let result = PointResult {
        point: *point,
        label,
        pomdp_rc,
        best_greedy: best_name.to_string(),
        best_greedy_accuracy: best_estimate,
        vs_best_greedy: paired,
        paper_infor,
        base: base_name.to_string(),
        vs_base,
        validation,
        lower_bound: lower,
        upper_bound: upper,
        bound_accuracy: upper / s.rewards.correct,
        solve_s: secs,
        rollout,
    };
    Ok((rows, result))
}

/// Which coordinate a panel sweeps.
#[derive(Clone, Copy)]
enum Axis {
    Distance,
    Readings,
    Sharpness,
}

impl Axis {
    const ALL: [Axis; 3] = [Axis::Distance, Axis::Readings, Axis::Sharpness];

    fn value(self, p: &SweepPoint) -> f64 {
        match self {
            Axis::Distance => p.distance_scale,
            Axis::Readings => p.readings as f64,
            Axis::Sharpness => p.sharpness,
        }
    }

    /// Whether `p` differs from the base point in this coordinate only (or nowhere).
    fn on_axis(self, p: &SweepPoint) -> bool {
        let b = SweepPoint::BASE;
        let same = [p.distance_scale == b.distance_scale, p.readings == b.readings, p.sharpness == b.sharpness];
        let own = self as usize;
        same.iter().enumerate().all(|(i, s)| i == own || *s)
    }

    fn panel(self) -> (&'static str, &'static str) {
        match self {
            Axis::Distance => ("distance budget (12 readings)", "times S1's 15000"),
            Axis::Readings => ("readings (S1's distance)", "readings allowed"),
            Axis::Sharpness => ("view sharpness (S1, 12 readings)", "exponent p of w(theta)"),
        }
    }

    fn tick(self, p: &SweepPoint) -> String {
        match self {
            Axis::Distance => format!("{}x", p.distance_scale),
            Axis::Readings => p.readings.to_string(),
            Axis::Sharpness => format!("p = {}", p.sharpness),
        }
    }
}

/// A panel's title, x label and (tick, point) pairs.
type PanelPoints<'a> = (String, String, Vec<(String, &'a PointResult)>);

impl Sweep {
    /// The points that lie on each swept axis through the base point, in increasing order of the
    /// swept quantity, and the points off every axis.
    fn panels(&self) -> Vec<PanelPoints<'_>> {
        let mut panels = Vec::new();
        for axis in Axis::ALL {
            let mut on: Vec<&PointResult> = self.points.iter().filter(|r| axis.on_axis(&r.point)).collect();
            on.sort_by(|a, b| axis.value(&a.point).total_cmp(&axis.value(&b.point)));
            // A panel of the base point alone says nothing about its axis.
            if on.iter().any(|r| r.point != SweepPoint::BASE) {
                let (title, x) = axis.panel();
                panels.push((title.into(), x.into(), on.into_iter().map(|r| (axis.tick(&r.point), r)).collect()));
            }
        }
        let off: Vec<(String, &PointResult)> = self
            .points
            .iter()
            .filter(|r| !Axis::ALL.iter().any(|a| a.on_axis(&r.point)))
            .map(|r| (r.label.clone(), r))
            .collect();
        if !off.is_empty() {
            panels.push(("combined".into(), "point".into(), off));
        }
        if panels.is_empty() {
            // Only the base point: show it alone.
            panels.push((
                "base point".into(),
                String::new(),
                self.points.iter().map(|r| (r.label.clone(), r)).collect(),
            ));
        }
        panels
    }

    /// `sweep.svg`: a panel per swept quantity, accuracy with 95% intervals of POMDP-RC, the best
    /// greedy rule and the paper's Infor, and `U(b0) / r_c` as a dashed line.
    ///
    /// # Errors
    /// [`Error::InvalidInput`] when there are no points or a value is not finite.
    pub fn svg(&self) -> Result<String> {
        let panels: Vec<Panel> = self
            .panels()
            .into_iter()
            .map(|(title, x_label, pts)| {
                let series = |name: &str, style, f: &dyn Fn(&PointResult) -> (f64, f64)| PanelSeries {
                    name: name.into(),
                    style,
                    values: pts.iter().map(|(_, r)| Some(f(r))).collect(),
                };
                Panel {
                    title,
                    x_label,
                    ticks: pts.iter().map(|(t, _)| t.clone()).collect(),
                    series: vec![
                        series("POMDP-RC", SeriesStyle::Points, &|r| (r.pomdp_rc.accuracy, r.pomdp_rc.ci95)),
                        series("best greedy rule (on test)", SeriesStyle::Points, &|r| {
                            (r.best_greedy_accuracy.accuracy, r.best_greedy_accuracy.ci95)
                        }),
                        series("Infor (paper's)", SeriesStyle::Points, &|r| {
                            (r.paper_infor.accuracy, r.paper_infor.ci95)
                        }),
                        series("U(b0) / r_c", SeriesStyle::Line, &|r| (r.bound_accuracy.min(1.0), 0.0)),
                    ],
                }
            })
            .collect();
        interval_panels_svg(
            "Where planning pays: MSTAR-like vehicles in S1's geometry (95% intervals)",
            "accuracy (%)",
            &panels,
        )
    }

    /// The points that ran the rollout ([`SweepParams::rollout`]) as one markdown table: the best
    /// greedy rule, POMDP-RC, the rollout and its paired differences.
    pub fn rollout_markdown(&self) -> String {
        let mut s = String::from(
            "| point | best greedy (%) | POMDP-RC (%) | base | rollout (%) | rollout - best greedy (paired, points) | rollout - base (paired, points) | departures (%) | U(b0)/r_c (%) | time (s) |\n|---|---|---|---|---|---|---|---|---|---|\n",
        );
        for r in &self.points {
            let Some(o) = &r.rollout else { continue };
            let _ = writeln!(
                s,
                "| {} | {:.1} ± {:.1} ({}) | {:.1} ± {:.1} | {} | {:.1} ± {:.1} | {:+.1} ± {:.1} ({}/{}) | {:+.1} ± {:.1} ({}/{}) | {:.1} | {:.1} | {:.0} |",
                r.label,
                100.0 * r.best_greedy_accuracy.accuracy,
                100.0 * r.best_greedy_accuracy.ci95,
                r.best_greedy,
                100.0 * r.pomdp_rc.accuracy,
                100.0 * r.pomdp_rc.ci95,
                r.base,
                100.0 * o.accuracy.accuracy,
                100.0 * o.accuracy.ci95,
                100.0 * o.vs_best_greedy.difference,
                100.0 * o.vs_best_greedy.ci95,
                o.vs_best_greedy.wins,
                o.vs_best_greedy.losses,
                100.0 * o.vs_base.difference,
                100.0 * o.vs_base.ci95,
                o.vs_base.wins,
                o.vs_base.losses,
                100.0 * o.departures,
                100.0 * r.bound_accuracy,
                o.seconds
            );
        }
        s
    }

    /// The points' summaries as one Markdown table (points in percent).
    pub fn markdown(&self) -> String {
        let mut s = String::from(
            "| point | POMDP-RC (%) | best greedy (%) | POMDP-RC - best greedy (paired, points) | Infor (paper's) (%) | L(b0), U(b0) | U(b0)/r_c (%) | base | POMDP-RC - base (paired, points) | solve (s) |\n|---|---|---|---|---|---|---|---|---|---|\n",
        );
        for r in &self.points {
            let p = &r.vs_best_greedy;
            let _ = writeln!(
                s,
                "| {} | {:.1} ± {:.1} | {:.1} ± {:.1} ({}) | {:+.1} ± {:.1} ({}/{}) | {:.1} ± {:.1} | {:.2}, {:.2} | {:.1} | {} | {:+.1} ± {:.1} | {:.1} |",
                r.label,
                100.0 * r.pomdp_rc.accuracy,
                100.0 * r.pomdp_rc.ci95,
                100.0 * r.best_greedy_accuracy.accuracy,
                100.0 * r.best_greedy_accuracy.ci95,
                r.best_greedy,
                100.0 * p.difference,
                100.0 * p.ci95,
                p.wins,
                p.losses,
                100.0 * r.paper_infor.accuracy,
                100.0 * r.paper_infor.ci95,
                r.lower_bound,
                r.upper_bound,
                100.0 * r.bound_accuracy,
                r.base,
                100.0 * r.vs_base.difference,
                100.0 * r.vs_base.ci95,
                r.solve_s
            );
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tiny() -> SweepParams {
        SweepParams {
            vehicles: VehicleParams {
                n_classes: 3,
                n_views: 4,
                dim: 12,
                samples_per_cell: 30,
                noise: 1.0,
                ..VehicleParams::mstar_like()
            },
            test_fraction: 0.5,
            points: vec![
                SweepPoint { distance_scale: 0.5, ..SweepPoint::BASE },
                SweepPoint::BASE,
                SweepPoint { readings: 2, ..SweepPoint::BASE },
                SweepPoint { sharpness: 8.0, ..SweepPoint::BASE },
            ],
            test_instances: 40,
            tuning_instances: 20,
            solve: SolveParams { iterations: 2, particles: 8, horizon: 8, seed: 3, bound_work: 1e5 },
            rollout: None,
            seed: 5,
        }
    }

    /// Whether every element opened is closed in order (the SVG we write has no comments or CDATA).
    fn balanced(svg: &str) -> bool {
        let mut open: Vec<&str> = Vec::new();
        let mut rest = svg;
        while let Some(i) = rest.find('<') {
            let Some(j) = rest[i..].find('>') else { return false };
            let tag = &rest[i + 1..i + j];
            rest = &rest[i + j + 1..];
            if let Some(name) = tag.strip_prefix('/') {
                if open.pop() != Some(name.trim()) {
                    return false;
                }
            } else if !tag.ends_with('/') {
                open.push(tag.split_whitespace().next().unwrap_or(""));
            }
        }
        open.is_empty()
    }

    #[test]
    fn the_sweep_runs_every_point_and_draws_each_axis() {
        let cfg = tiny();
        let sweep = run_sweep(&cfg.check().unwrap(), &|_| {}).unwrap();
        assert_eq!(sweep.points.len(), 4);
        assert_eq!(sweep.rows.len(), 4 * 5);
        let labels: Vec<&str> = sweep.points.iter().map(|r| r.label.as_str()).collect();
        assert_eq!(labels[0], "distance 0.5x");
        assert_eq!(labels[2], "readings 2");
        assert_eq!(labels[3], "sharpness 8");
        for (r, rows) in sweep.points.iter().zip(sweep.rows.chunks(5)) {
            let methods: Vec<&str> = rows.iter().map(|x| x.method.as_str()).collect();
            assert_eq!(methods, ["Infor", "Nearest", "Infor+Nearest", "Infor (paper's)", "POMDP-RC"]);
            assert!(rows.iter().all(|x| x.experiment == SWEEP_EXPERIMENT && x.scene == r.label));
            assert!(rows.iter().all(|x| x.episodes == cfg.test_instances));
            let rc = &rows[4];
            let paired = rc.vs_best_greedy.as_ref().unwrap();
            assert_eq!(paired.against, r.best_greedy);
            // The best greedy rule is the most accurate of the four greedy rows.
            let top = rows[..4].iter().map(|x| x.accuracy).fold(f64::NEG_INFINITY, f64::max);
            assert_eq!(r.best_greedy_accuracy.accuracy, top);
            assert!((paired.difference - (rc.accuracy - top)).abs() < 1e-12);
            assert_eq!(r.paper_infor.accuracy, rows[3].accuracy);
            let base = rows.iter().find(|x| x.method == r.base).unwrap();
            assert!((r.vs_base.difference - (rc.accuracy - base.accuracy)).abs() < 1e-12);
            let (l, u) = (rc.lower_bound.unwrap(), rc.upper_bound.unwrap());
            assert!(l <= u + 1e-9 && u <= 10.0 + 1e-9, "L {l}, U {u}");
            assert!((r.bound_accuracy - u / 10.0).abs() < 1e-12);
            assert!(rc.accuracy > 1.0 / 3.0, "{}: POMDP-RC at chance ({})", r.label, rc.accuracy);
        }

        let svg = sweep.svg().unwrap();
        assert!(svg.starts_with("<svg") && svg.ends_with("</svg>\n"));
        assert!(balanced(&svg), "unbalanced SVG");
        // Three panels (distance 0.5x and 1x; readings 2 and 12; sharpness 2 and 8), each with its
        // frame, two points per panel for each of the three interval series.
        for title in ["distance budget", "readings (S1", "view sharpness"] {
            assert_eq!(svg.matches(title).count(), 1, "{title}");
        }
        assert_eq!(svg.matches("<circle").count(), 3 * 2 * 3 + 3);
        assert_eq!(svg.matches("<polyline").count(), 3);
        for tick in ["0.5x", "1x", ">2<", ">12<", "p = 2", "p = 8"] {
            assert!(svg.contains(tick), "{tick}");
        }

        let table = sweep.markdown();
        assert_eq!(table.lines().count(), 2 + 4);
        assert!(table.contains("| readings 2 |"));
        let json: serde_json::Value = serde_json::from_str(&serde_json::to_string(&sweep.points).unwrap()).unwrap();
        assert_eq!(json.as_array().unwrap().len(), 4);
        assert!(json[0]["vs_best_greedy"]["ci95"].as_f64().unwrap() >= 0.0);
    }

    #[test]
    fn the_rollout_adds_a_row_per_point_paired_against_the_same_rules() {
        let cfg = SweepParams {
            points: vec![SweepPoint { readings: 2, ..SweepPoint::BASE }],
            rollout: Some(RolloutParams { samples: 2, z: 3.0 }),
            ..tiny()
        };
        let sweep = run_sweep(&cfg.check().unwrap(), &|_| {}).unwrap();
        let methods: Vec<&str> = sweep.rows.iter().map(|x| x.method.as_str()).collect();
        assert_eq!(methods, ["Infor", "Nearest", "Infor+Nearest", "Infor (paper's)", "POMDP-RC", "POMDP-RC rollout"]);
        let (point, row) = (&sweep.points[0], &sweep.rows[5]);
        let o = point.rollout.as_ref().unwrap();
        assert_eq!(o.accuracy.accuracy, row.accuracy);
        assert_eq!(row.vs_best_greedy.as_ref(), Some(&o.vs_best_greedy));
        assert!((o.vs_best_greedy.difference - (row.accuracy - point.best_greedy_accuracy.accuracy)).abs() < 1e-12);
        let base = sweep.rows.iter().find(|x| x.method == point.base).unwrap();
        assert!((o.vs_base.difference - (row.accuracy - base.accuracy)).abs() < 1e-12);
        assert!((0.0..=1.0).contains(&o.departures));
        assert_eq!(sweep.rollout_markdown().lines().count(), 3);
        // A sweep without it has no rollout rows and an empty rollout table.
        assert!(
            run_sweep(&SweepParams { rollout: None, ..cfg.clone() }.check().unwrap(), &|_| {}).unwrap().points[0]
                .rollout
                .is_none()
        );
        let bad = SweepParams { rollout: Some(RolloutParams { samples: 1, z: 3.0 }), ..cfg };
        assert!(bad.check().unwrap_err().to_string().contains("rollout"));
    }

    #[test]
    fn a_bad_point_is_refused_naming_it() {
        let mut cfg = tiny();
        cfg.points.push(SweepPoint { distance_scale: -1.0, ..SweepPoint::BASE });
        let e = cfg.check().unwrap_err().to_string();
        assert!(e.contains("points[4].distance_scale = -1") && e.contains("distance -1x"), "{e}");
        cfg.points = vec![SweepPoint { readings: 0, ..SweepPoint::BASE }];
        let e = cfg.check().unwrap_err();
        assert!(matches!(e, Error::InvalidSetting { ref name, .. } if name == "points[0].readings"), "{e}");
        assert!(e.to_string().contains("must be at least 1"), "{e}");
        cfg.points.clear();
        assert!(cfg.check().unwrap_err().to_string().contains("points"));
        let sizes = SweepParams { points: vec![SweepPoint::BASE], ..tiny() };
        for (bad, field) in [
            (SweepParams { test_instances: 0, ..sizes.clone() }, "test_instances"),
            (SweepParams { tuning_instances: 0, ..sizes.clone() }, "tuning_instances"),
            (SweepParams { test_fraction: 0.0, ..sizes.clone() }, "test_fraction"),
            (SweepParams { solve: SolveParams { particles: 0, ..sizes.solve }, ..sizes.clone() }, "solve.particles"),
            (SweepParams { vehicles: sizes.vehicles.clone().noise(-1.0), ..sizes.clone() }, "`noise`"),
        ] {
            let e = bad.check().unwrap_err().to_string();
            assert!(e.contains(field), "{field}: {e}");
        }
    }

    #[test]
    fn planning_pays_needs_the_margin_and_an_interval_above_zero() {
        let mut r = PointResult {
            point: SweepPoint::BASE,
            label: SweepPoint::BASE.label(),
            pomdp_rc: Estimate { accuracy: 0.8, ci95: 0.02 },
            best_greedy: "Infor".into(),
            best_greedy_accuracy: Estimate { accuracy: 0.76, ci95: 0.02 },
            vs_best_greedy: Paired { against: "Infor".into(), difference: 0.04, ci95: 0.01, wins: 30, losses: 14 },
            paper_infor: Estimate { accuracy: 0.7, ci95: 0.02 },
            base: "Infor".into(),
            vs_base: Paired { against: "Infor".into(), difference: 0.04, ci95: 0.01, wins: 30, losses: 14 },
            validation: vec![("Infor".into(), 0.75)],
            lower_bound: 7.0,
            upper_bound: 9.0,
            bound_accuracy: 0.9,
            solve_s: 1.0,
            rollout: None,
        };
        assert!(r.planning_pays(3.0));
        r.vs_best_greedy.ci95 = 0.05;
        assert!(!r.planning_pays(3.0));
        r.vs_best_greedy = Paired { against: "Infor".into(), difference: 0.02, ci95: 0.01, wins: 20, losses: 12 };
        assert!(!r.planning_pays(3.0));
    }
}
