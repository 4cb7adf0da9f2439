//! The solver against the exact oracle on the seeded family of small recognition models.
//!
//! For each member: the exact optimum (belief-tree DP), then, each with the same time limit, MCVI on
//! the mixed path from the blind graph (with the loosest bound r_c and with the grid bound, the smaller
//! of the grid and readings bounds; both bounds' values at b0 are printed before any search), from
//! the greedy information rule as a base, and on the explicit path (the same model as a `.pomdp`-style
//! explicit model); every policy is evaluated over the same held-out episodes.
//!
//! ```sh
//! cargo run --release -p mcvi-solver --example oracle_family -- [SECONDS] [EPISODES]
//! ```

use std::time::{Duration, Instant};

use mcvi_solver::base::{BaseController, Handover, WithBase};
use mcvi_solver::family::{
    GreedyInformation, R_CORRECT, ReadingsBound, RecVisible, Recognition, RecognitionBound, RecognitionSpec,
};
use mcvi_solver::oracle::Oracle;
use mcvi_solver::{BeliefBound, KnownHidden, MixedBackend, Solution, SolverParams};
use pomdp_core::belief::MixedUpdater;
use pomdp_core::policy::BeliefPolicy;
use pomdp_core::{MixedBelief, MixedObservable, sim};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let seconds: f64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(10.0);
    let episodes: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(20_000);
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    println!("# The oracle family: {seconds} s per solve, {episodes} evaluation episodes, {threads} threads\n");
    println!(
        "| member | \\|S\\| | exact | readings bound at b0 | grid bound at b0 | time | blind, r_c bound | blind, grid bound | U(b0) | time to 1% | from greedy | greedy | explicit | explicit U(b0) |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    let mut misses = 0;
    for (i, spec) in RecognitionSpec::benchmark_family().into_iter().enumerate() {
        let model = Recognition::new(spec).expect("member");
        let horizon = model.episode_bound();
        let t = Instant::now();
        let exact = Oracle::new(&model).horizon(horizon).solve_start().expect("oracle");
        let exact_s = t.elapsed().as_secs_f64();
        let eval = sim::EvalParams { episodes, max_steps: horizon + 2, seed: 7 }.check().unwrap();
        let solver = SolverParams::new()
            .time_limit(Some(Duration::from_secs_f64(seconds)))
            .particles(200)
            .seed(1)
            .check()
            .expect("settings");

        let trivial = solver
            .solve_with(&model, MixedBackend::with_bound(KnownHidden(|_: &(RecVisible, usize)| R_CORRECT)))
            .expect("solve");
        let trivial_v = sim::evaluate(&model, &trivial.controller(), &eval).expect("evaluate");

        let pairwise = ReadingsBound::new(&model);
        let bound = RecognitionBound::new(&model);
        let b0 = model.initial_hidden(&model.initial_visible(None));
        let n0 = spec.readings;
        let (u_pairwise, u_grid) = (pairwise.value(n0, &b0), bound.value(n0, &b0));
        let blind = solver.solve_with(&model, MixedBackend::with_bound(bound.clone())).expect("solve");
        let blind_v = sim::evaluate(&model, &blind.controller(), &eval).expect("evaluate");
        let to_1 = time_to(&blind, 0.99 * exact.value);

        let planning = WithBase::new(model.clone(), GreedyInformation, horizon + 1);
        let rb = bound.clone();
        let base_bound = BeliefBound(
            move |v: &Handover<RecVisible>, b: &[f64]| {
                if v.done || v.inner.done { 0.0 } else { rb.value(v.inner.readings as usize, b) }
            },
        );
        let from_base = solver.solve_with(&planning, MixedBackend::with_bound(base_bound)).expect("solve");
        let from_base_v = sim::evaluate(&model, &BaseController::new(&planning, &from_base), &eval).expect("evaluate");

        let greedy = BeliefPolicy::new(MixedUpdater, |m: &Recognition, b: &MixedBelief<RecVisible>| {
            GreedyInformation::choose(m, &b.visible, b.hidden())
        });
        let greedy_v = sim::evaluate(&model, &greedy, &eval).expect("evaluate");

        let explicit = model.to_explicit().expect("explicit");
        let ex = solver.solve_explicit(&explicit).expect("solve");
        let ex_v = sim::evaluate(&explicit, &ex.controller(), &eval).expect("evaluate");

        let within = blind_v.mean >= 0.99 * exact.value - blind_v.ci95;
        if !within {
            misses += 1;
        }
        println!(
            "| {i}: {spec} | {} | {:.3} | {:.3} | {:.3} | {:.2} s | {} | {}{} | {:.3} | {} | {} | {} | {} | {:.3} |",
            pomdp_core::Explicit::state_count(&explicit),
            exact.value,
            u_pairwise,
            u_grid,
            exact_s,
            fmt(&trivial_v),
            fmt(&blind_v),
            if within { "" } else { " (miss)" },
            blind.upper_bound,
            to_1.map_or("—".to_string(), |s| format!("{s:.2} s")),
            fmt(&from_base_v),
            fmt(&greedy_v),
            fmt(&ex_v),
            ex.upper_bound,
        );
    }
    println!("\nmembers where the blind mixed solve is more than 1% below the optimum: {misses}");
}

fn fmt(e: &sim::Evaluation) -> String {
    format!("{:.3} ± {:.3}", e.mean, e.ci95)
}

/// The first time the solver's own lower bound reached `target`.
fn time_to<O>(s: &Solution<O>, target: f64) -> Option<f64> {
    s.trace.iter().find(|e| e.lower_bound >= target).map(|e| e.elapsed_s)
}
