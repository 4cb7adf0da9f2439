//! Rollout improvement of the greedy information rule against the exact optimum, on the seeded
//! family of small recognition models: how much of the greedy rule's gap to the optimum one step of
//! rollout lookahead recovers.
//!
//! ```sh
//! cargo run --release -p mcvi-solver --example rollout_family -- [EPISODES] [SAMPLES] [Z]
//! ```

use std::sync::Arc;
use std::time::Instant;

use mcvi_solver::base::{BaseController, WithBase};
use mcvi_solver::family::{GreedyInformation, Recognition, RecognitionSpec};
use mcvi_solver::oracle::Oracle;
use mcvi_solver::rollout::{Rollout, RolloutParams};
use pomdp_core::sim;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let episodes: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(4_000);
    let samples: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(8);
    let z: f64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(3.0);
    let params = RolloutParams { samples, z }.check().expect("settings");
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    println!(
        "# Rollout over the greedy rule: {episodes} episodes, {samples} samples per class and action, z = {z}, {threads} threads\n"
    );
    println!("| member | exact | greedy | rollout | rollout - greedy (paired) | gap recovered | departures | time |");
    println!("|---|---|---|---|---|---|---|---|");
    for (i, spec) in RecognitionSpec::benchmark_family().into_iter().enumerate() {
        let model = Recognition::new(spec).expect("member");
        let horizon = model.episode_bound();
        let exact = Oracle::new(&model).horizon(horizon).solve_start().expect("oracle").value;
        let plan = sim::EvalParams { episodes, max_steps: horizon + 2, seed: 7 }.check().unwrap();
        let planning = Arc::new(WithBase::new(model.clone(), GreedyInformation, horizon + 1));
        let greedy = BaseController::base_alone(&planning).expect("base");
        let greedy_r = sim::simulate_many(&model, &greedy, &plan, |_, o| o.discounted_return).expect("simulate");
        let t = Instant::now();
        let rollout = Rollout::new(Arc::clone(&planning), params).expect("settings");
        let rollout_r = sim::simulate_many(&model, &rollout, &plan, |_, o| o.discounted_return).expect("simulate");
        let secs = t.elapsed().as_secs_f64();
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let diff: Vec<f64> = rollout_r.iter().zip(&greedy_r).map(|(a, b)| a - b).collect();
        let (d, _, ci) = sim::mean_ci95(&diff);
        let (g, r) = (mean(&greedy_r), mean(&rollout_r));
        let recovered = if exact - g > 1e-9 { format!("{:.0}%", 100.0 * (r - g) / (exact - g)) } else { "-".into() };
        let (decisions, departures) = rollout.departures();
        println!(
            "| {i}: {spec} | {exact:.3} | {g:.3} | {r:.3} | {d:+.3} ± {ci:.3} | {recovered} | {:.1}% | {secs:.1} s |",
            100.0 * departures as f64 / decisions.max(1) as f64,
        );
    }
}
