//! Table 5: adaptive quantization on the 1-D toy.

use super::*;
use crate::Result;
use crate::common::{Stream, stream};
use crate::rc::Consumption;
use crate::rc::WorldInstance;
use crate::rc::{self, Budget, RecognitionSetup, Scenario};
use crate::rc::{Heuristic, HeuristicPolicy, RcBase};
use crate::rc::{ObserveSpec, Repeat};
use crate::report::{Paired, Row};
use datasets::Dataset;
use datasets::quantize::Quantizer;
use datasets::synthetic::{self, Toy1dParams};
use rand::RngExt;
use resource_constraints::Resource;
use std::sync::Arc;

/// Table 5: adaptive quantization on the three-class 1-D toy with a 6-bit budget, against fixed
/// 1-, 2- and 3-bit uniform quantizers. Every reading is a new measurement ([`Repeat::FreshDraw`]).
///
/// # Errors
/// From data generation, the scenarios, the solver.
pub fn quantization_table(run: &Run, progress: &dyn Fn(&str)) -> Result<Vec<Row>> {
    let raw = synthetic::toy_1d(
        &Toy1dParams::new().samples_per_class(1000).check()?,
        &mut stream(run.seed(), Stream::ToyData),
    )?;
    let mut r = stream(run.seed(), Stream::ToySplit);
    let split = raw.split(0.5, &mut r)?;
    let data = Arc::new(raw);
    let adaptive = adaptive_specs()?;
    let test = toy_instances(&data, &split.test, run.test_instances(), &mut r);
    let tuning = toy_instances(&data, &split.train, run.tuning_instances(), &mut r);
    let mut rows = Vec::new();
    for b in 1..=3 {
        let name = format!("{b}-bit uniform");
        progress(&format!("table5: {name}"));
        let setup = RecognitionSetup::with_specs(Arc::clone(&data), split.clone(), vec![uniform(b)?], 1.0)?;
        let s = toy_scenario(&setup, test.clone(), tuning.clone())?;
        // A fixed quantizer: read until the bits run out, then classify by the posterior.
        let out = rc::evaluate(&s, &HeuristicPolicy::new(Heuristic::Nearest, 1.0), run.seed())?;
        rows.push(out.row(&s, "table5", "6 bits", &name, None));
    }
    let setup = RecognitionSetup::with_specs(Arc::clone(&data), split, adaptive, 1.0)?;
    let s = toy_scenario(&setup, test, tuning)?;
    rows.extend(adaptive_rows(&s, run, progress)?);
    Ok(rows)
}

/// The `bits`-bit uniform quantizer of the toy's unit interval.
fn uniform(bits: u32) -> Result<ObserveSpec> {
    Ok(ObserveSpec {
        name: format!("{bits}-bit uniform"),
        sensor: 0,
        feature: 0,
        quantizer: Quantizer::uniform(0.0, 1.0, 1 << bits)?,
    })
}

/// The adaptive quantizers POMDP-RC chooses among: the three uniform ones, and 1-bit and 2-bit
/// quantizers whose cuts lie where the class information is (the left part of the axis).
fn adaptive_specs() -> Result<Vec<ObserveSpec>> {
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
    Ok(adaptive)
}

/// `n` instances of eight samples of one class each, drawn from the samples of `part`.
fn toy_instances(data: &Dataset, part: &[usize], n: usize, r: &mut pomdp_core::rng::StreamRng) -> Vec<WorldInstance> {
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
}

/// The scenario of Table 5 over `setup`: a 6-bit budget, fresh draws, a fixed view.
fn toy_scenario(setup: &RecognitionSetup, test: Vec<WorldInstance>, tuning: Vec<WorldInstance>) -> Result<Scenario> {
    let bits = vec![Budget { resource: Resource::integer("bits", "bits", 6)?, consumption: Consumption::Bits }];
    Scenario::builder(setup).budgets(bits).repeat(Repeat::FreshDraw).fixed_view().test(test).tuning(tuning).build()
}

/// The adaptive rows: Infor and information per bit, and POMDP-RC from whichever of the two is more
/// accurate on training instances, paired against whichever is more accurate on the test instances.
fn adaptive_rows(s: &Scenario, run: &Run, progress: &dyn Fn(&str)) -> Result<Vec<Row>> {
    let mut rows = Vec::new();
    let mut base: Option<(f64, Heuristic, &str)> = None;
    // The greedy rule most accurate on the test instances, to pair POMDP-RC against.
    let mut best: Option<(f64, Vec<bool>, String)> = None;
    for (name, rule) in [("Infor", Heuristic::Infor), ("Infor per bit", Heuristic::InforPerCost { resource: 0 })] {
        let policy = HeuristicPolicy::new(rule, 1.0);
        progress(&format!("table5: {name} adaptive"));
        let out = rc::evaluate(s, &policy, run.seed())?;
        rows.push(out.row(s, "table5", "6 bits", &format!("{name} adaptive"), None));
        if best.as_ref().is_none_or(|(acc, _, _)| out.accuracy() > *acc) {
            best = Some((out.accuracy(), out.outcomes.iter().map(|o| o.correct).collect(), format!("{name} adaptive")));
        }
        let tuning = rc::evaluate_tuning(s, &policy, run.seed())?.accuracy();
        if base.is_none_or(|(best, _, _)| tuning > best) {
            base = Some((tuning, rule, name));
        }
    }
    let (_, rule, name) = base.unwrap_or((0.0, Heuristic::Infor, "Infor"));
    progress(&format!("table5: POMDP-RC adaptive (solving, base {name})"));
    let solved = rc::solve_rc_bounded(s, &run.toy_solve(), RcBase::new(rule, 1.0))?;
    let (secs, (lower, upper)) = (solved.seconds, solved.bounds());
    let out = rc::evaluate(s, &solved.controller, run.seed())?;
    let mut row = out.row(s, "table5", "6 bits", "POMDP-RC adaptive", Some(secs));
    (row.lower_bound, row.upper_bound) = (Some(lower), Some(upper));
    row.vs_best_greedy = best
        .map(|(_, b, against)| Paired::of(&out.outcomes.iter().map(|o| o.correct).collect::<Vec<_>>(), &b, &against));
    row.note = Some(format!(
        "MCVI from the base rule {name} over the adaptive quantizers (the more accurate on training instances); {}; {}",
        solved.check_note(),
        solved.room_note()
    ));
    rows.push(row);
    Ok(rows)
}
