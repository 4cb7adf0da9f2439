//! Measured curves for the tuning guide: how the bounds at b0 and the policy's value grow with time
//! and particles, on the hardest member of the oracle family.
//!
//! ```sh
//! cargo run --release -p mcvi-solver --example tuning -- [MEMBER] [SECONDS]
//! ```

use std::time::Duration;

use mcvi_solver::base::{BaseController, Handover, WithBase};
use mcvi_solver::family::{GreedyInformation, ReadingsBound, RecVisible, Recognition, RecognitionSpec};
use mcvi_solver::oracle::Oracle;
use mcvi_solver::{BeliefBound, MixedBackend, Solution, SolverParams};
use pomdp_core::sim;

fn at<O>(s: &Solution<O>, t: f64) -> (f64, f64) {
    s.trace.iter().rev().find(|e| e.elapsed_s <= t).map_or((f64::NAN, f64::NAN), |e| (e.lower_bound, e.upper_bound))
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let member: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(6);
    let seconds: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(10.0);
    let model = Recognition::new(RecognitionSpec::benchmark_family()[member]).expect("member");
    let horizon = model.episode_bound();
    let exact = Oracle::new(&model).horizon(horizon).solve_start().expect("oracle").value;
    let eval = sim::EvalParams { episodes: 20_000, max_steps: horizon + 2, seed: 7 }.check().unwrap();
    let checkpoints = [0.5, 1.0, 2.0, 5.0, seconds];
    println!("# Member {member}: optimum {exact:.3}; L(b0) / U(b0) at each time, then the final policy's value\n");
    print!("| run |");
    for t in checkpoints {
        print!(" {t} s |");
    }
    println!(" value (20,000 episodes) |");
    println!("|---|{}---|", "---|".repeat(checkpoints.len()));
    let rb = ReadingsBound::new(&model);
    let solver = |particles: usize| {
        SolverParams::new()
            .time_limit(Some(Duration::from_secs_f64(seconds)))
            .particles(particles)
            .seed(1)
            .check()
            .expect("settings")
    };
    let blind = solver(200).solve_with(&model, MixedBackend::with_bound(rb.clone())).expect("solve");
    let v = sim::evaluate(&model, &blind.controller(), &eval).expect("evaluate");
    print!("| blind, enumerated backups |");
    for t in checkpoints {
        let (l, u) = at(&blind, t);
        print!(" {l:.3} / {u:.3} |");
    }
    println!(" {:.3} ± {:.3} |", v.mean, v.ci95);
    for particles in [25, 100, 400] {
        let planning = WithBase::new(model.clone(), GreedyInformation, horizon + 1);
        let r = rb.clone();
        let bound = BeliefBound(
            move |v: &Handover<RecVisible>, b: &[f64]| {
                if v.done || v.inner.done { 0.0 } else { r.value(v.inner.readings as usize, b) }
            },
        );
        let s = solver(particles).solve_with(&planning, MixedBackend::with_bound(bound)).expect("solve");
        let v = sim::evaluate(&model, &BaseController::new(&planning, &s), &eval).expect("evaluate");
        print!("| from greedy, {particles} particles |");
        for t in checkpoints {
            let (l, u) = at(&s, t);
            print!(" {l:.3} / {u:.3} |");
        }
        println!(" {:.3} ± {:.3} |", v.mean, v.ci95);
    }
}
