//! Where planning pays against a *tuned* greedy rule, on small recognition models of the paper's
//! shape whose optimum the exact oracle knows.
//!
//! The scan draws members of [`mcvi_solver::family`] (a hidden class; views on a ring with a travel
//! budget in ring steps; features of random sharpness per view; a reading budget; r_c = 10 for a right
//! label, 0 for a wrong one, -5 for overdrawing a budget; discount 1). For each member it computes:
//!
//! - the exact optimum V* at the start (belief-tree DP, [`mcvi_solver::oracle`]);
//! - the best of a grid of greedy information rules (expected information gain of the best reading
//!   here, or of a view in reach divided by 1 + λ d for its ring distance d, moving when that beats
//!   reading here by a factor μ; labelling once the largest posterior reaches a threshold): λ, μ and
//!   the threshold are chosen on 2,000 tuning episodes, and the chosen rule is evaluated on
//!   `EPISODES` test episodes (seed 7), which rank the members by V* - greedy;
//! - for the members with the largest gap V* - greedy, MCVI on the mixed path from the blind graph
//!   with the grid bound, `SECONDS` per solve, evaluated with the tuned rule on `EPISODES` fresh
//!   episodes (seed 11, so the ranking's noise does not favour the planner), and the paired
//!   difference against the rule (same episodes, mean ± 95% half-width), in value and in accuracy;
//! - for the same members, the online rollout planner ([`mcvi_solver::rollout`], 16 samples per class
//!   and action, a gate of 1.5 standard errors) over the tuned rule, on the first 4,000 of those
//!   fresh episodes, paired with the rule on the same episodes.
//!
//! With r_c = 10 and nothing for a wrong label, a value of 0.1 is one point of accuracy when no
//! episode overdraws a budget (the greedy rules never do).
//!
//! ```sh
//! cargo run --release -p mcvi-solver --example where_planning_pays -- [MEMBERS] [TOP] [SECONDS] [EPISODES]
//! ```

use std::sync::Arc;
use std::time::{Duration, Instant};

use mcvi_solver::base::{BaseController, WithBase};
use mcvi_solver::family::{
    InformationRule, R_CORRECT, RecAction, RecVisible, Recognition, RecognitionBound, RecognitionSpec,
};
use mcvi_solver::oracle::Oracle;
use mcvi_solver::rollout::{Rollout, RolloutParams};
use mcvi_solver::{MixedBackend, SolverParams};
use pomdp_core::belief::MixedUpdater;
use pomdp_core::policy::BeliefPolicy;
use pomdp_core::{MixedBelief, MixedObservable, sim};
use rand::RngExt;

type Greedy = InformationRule;

/// Q*(v0, b0, a) for every action at the start but the move to the start view (which changes
/// nothing): the exact value of taking `a` first and acting optimally after.
fn first_actions(model: &Recognition) -> Vec<(RecAction, f64)> {
    let s = *model.spec();
    let v0 = model.initial_visible(None);
    let b0 = model.initial_hidden(&v0);
    let mut oracle = Oracle::new(model).horizon(model.episode_bound() - 1).max_beliefs(4_000_000);
    let mut out = Vec::new();
    for &a in pomdp_core::Pomdp::actions(model) {
        let q = match a {
            RecAction::Move(z) if z == v0.view => continue,
            RecAction::Move(z) => {
                let d = ring(s.views, v0.view, z) as u8;
                if d > v0.travel {
                    continue;
                }
                let v = RecVisible { view: z, travel: v0.travel - d, ..v0 };
                oracle.solve(&v, &b0).expect("oracle").value
            }
            RecAction::Observe(k) => {
                let v = RecVisible { readings: v0.readings - 1, ..v0 };
                let mut q = 0.0;
                for o in 0..s.levels {
                    let joint: Vec<f64> =
                        (0..s.classes).map(|c| b0[c] * model.row(c, v0.view as usize, k as usize)[o]).collect();
                    let p: f64 = joint.iter().sum();
                    if p > 0.0 {
                        let post: Vec<f64> = joint.iter().map(|j| j / p).collect();
                        q += p * oracle.solve(&v, &post).expect("oracle").value;
                    }
                }
                q
            }
            RecAction::Classify(c) => R_CORRECT * b0[c as usize],
        };
        out.push((a, q));
    }
    out
}

/// An action in short: `move 3`, `read 1` (at the current view), `label 2`.
fn name(a: RecAction) -> String {
    match a {
        RecAction::Move(z) => format!("move {z}"),
        RecAction::Observe(k) => format!("read {k}"),
        RecAction::Classify(c) => format!("label {c}"),
    }
}

fn ring(views: usize, a: u8, b: u8) -> usize {
    let d = (a as i32 - b as i32).unsigned_abs() as usize;
    d.min(views - d)
}

fn policy(g: Greedy) -> impl pomdp_core::Policy<Recognition> + Clone + Send + Sync {
    BeliefPolicy::new(MixedUpdater, move |m: &Recognition, b: &MixedBelief<RecVisible>| {
        g.choose(m, &b.visible, b.hidden())
    })
}

fn returns<P: pomdp_core::Policy<Recognition> + Clone + Send + Sync>(
    model: &Recognition,
    p: &P,
    plan: &sim::EvalPlan,
) -> Vec<f64> {
    sim::simulate_many(model, p, plan, |_, o| o.discounted_return).expect("simulate")
}

struct Scanned {
    spec: RecognitionSpec,
    exact: f64,
    exact_s: f64,
    greedy: Greedy,
    greedy_test: Vec<f64>,
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let members: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(60);
    let top: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(8);
    let seconds: f64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(10.0);
    let episodes: usize = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(20_000);
    let rollout_episodes = episodes.min(4000);
    let rollout_params = RolloutParams { samples: 16, z: 1.5 }.check().expect("settings");
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    println!(
        "# Where planning pays: {members} members, the {top} with the largest gap solved for {seconds} s, {episodes} test episodes, {threads} threads\n"
    );
    let mut draw = pomdp_core::rng::stream(2026, 0);
    let mut scanned = Vec::new();
    let started = Instant::now();
    let mean = |r: &[f64]| r.iter().sum::<f64>() / r.len() as f64;
    while scanned.len() < members {
        let spec = RecognitionSpec {
            classes: draw.random_range(3..=5),
            views: [6, 8, 10][draw.random_range(0..3)],
            features: draw.random_range(2..=3),
            levels: draw.random_range(3..=4),
            readings: 3,
            travel: draw.random_range(2..=4),
            discount: 1.0,
            seed: draw.random::<u32>() as u64,
        };
        let model = Recognition::new(spec).expect("member");
        let horizon = model.episode_bound();
        let t = Instant::now();
        let Ok(exact) = Oracle::new(&model).horizon(horizon).max_beliefs(2_000_000).solve_start() else {
            continue;
        };
        let exact_s = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let tuning = sim::EvalParams { episodes: 2000, max_steps: horizon + 2, seed: 3 }.check().unwrap();
        let test = sim::EvalParams { episodes, max_steps: horizon + 2, seed: 7 }.check().unwrap();
        let mut best: Option<(f64, Greedy)> = None;
        for g in Greedy::grid() {
            let r = returns(&model, &policy(g), &tuning);
            let mean = r.iter().sum::<f64>() / r.len() as f64;
            if best.is_none_or(|(m, _)| mean > m) {
                best = Some((mean, g));
            }
        }
        let (_, greedy) = best.expect("a rule");
        let greedy_test = returns(&model, &policy(greedy), &test);
        eprintln!(
            "{spec} seed {}: exact {:.3} ({exact_s:.1} s, {} beliefs), tuned greedy {:.3} ({:.1} s)",
            spec.seed,
            exact.value,
            exact.beliefs,
            mean(&greedy_test),
            t.elapsed().as_secs_f64()
        );
        scanned.push(Scanned { spec, exact: exact.value, exact_s, greedy, greedy_test });
    }
    let gaps: Vec<f64> = scanned.iter().map(|s| s.exact - mean(&s.greedy_test)).collect();
    let mut order: Vec<usize> = (0..scanned.len()).collect();
    order.sort_by(|&a, &b| gaps[b].total_cmp(&gaps[a]));
    let over = |t: f64| gaps.iter().filter(|&&g| g >= t).count();
    println!(
        "scanned {} members in {:.0} s: V* - tuned greedy (test) median {:.3}, largest {:.3}; members with a gap of at least 0.1 / 0.2 / 0.3 / 0.5: {} / {} / {} / {}\n",
        scanned.len(),
        started.elapsed().as_secs_f64(),
        {
            let mut g = gaps.clone();
            g.sort_by(f64::total_cmp);
            g[g.len() / 2]
        },
        gaps[order[0]],
        over(0.1),
        over(0.2),
        over(0.3),
        over(0.5),
    );
    println!(
        "| member | exact V* (time) | first action: optimal (Q*), greedy's (Q*) | tuned greedy (λ, μ, threshold), fresh episodes | V* - greedy (ranking episodes) | MCVI blind, grid bound | L(b0) / U(b0) | MCVI - greedy (paired) | accuracy: greedy, MCVI, paired gain (points) | rollout - greedy (paired, {rollout_episodes} episodes), departures |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for &i in order.iter().take(top) {
        let s = &scanned[i];
        let model = Recognition::new(s.spec).expect("member");
        let horizon = model.episode_bound();
        // Fresh episodes for the comparison: the scan chose these members on the rule's seed-7 values.
        let test = sim::EvalParams { episodes, max_steps: horizon + 2, seed: 11 }.check().unwrap();
        let greedy_fresh = returns(&model, &policy(s.greedy), &test);
        let solver = SolverParams::new()
            .time_limit(Some(Duration::from_secs_f64(seconds)))
            .particles(200)
            .seed(1)
            .check()
            .expect("settings");
        let solved = solver.solve_with(&model, MixedBackend::with_bound(RecognitionBound::new(&model))).expect("solve");
        let planned = returns(&model, &solved.controller(), &test);
        let diff: Vec<f64> = planned.iter().zip(&greedy_fresh).map(|(a, b)| a - b).collect();
        let (d, _, dci) = sim::mean_ci95(&diff);
        let (g, _, gci) = sim::mean_ci95(&greedy_fresh);
        let (p, _, pci) = sim::mean_ci95(&planned);
        // γ = 1: a right label returns exactly r_c, a wrong one 0, an overdrawn budget -5.
        let right = |r: &f64| if *r >= R_CORRECT - 1e-9 { 100.0 } else { 0.0 };
        let acc_diff: Vec<f64> = planned.iter().zip(&greedy_fresh).map(|(a, b)| right(a) - right(b)).collect();
        let (ad, _, adci) = sim::mean_ci95(&acc_diff);
        let acc = |r: &[f64]| r.iter().map(right).sum::<f64>() / r.len() as f64;
        let short = sim::EvalParams { episodes: rollout_episodes, max_steps: horizon + 2, seed: 11 }.check().unwrap();
        let planning = Arc::new(WithBase::new(model.clone(), s.greedy, horizon + 1));
        let base = returns(&model, &BaseController::base_alone(&planning).expect("base"), &short);
        let rollout = Rollout::new(Arc::clone(&planning), rollout_params).expect("settings");
        let rolled = returns(&model, &rollout, &short);
        let rdiff: Vec<f64> = rolled.iter().zip(&base).map(|(a, b)| a - b).collect();
        let (rd, _, rdci) = sim::mean_ci95(&rdiff);
        let (decisions, departures) = rollout.departures();
        let v0 = model.initial_visible(None);
        let b0 = model.initial_hidden(&v0);
        let first = first_actions(&model);
        let q_star = |a: RecAction| first.iter().find(|(x, _)| *x == a).map_or(f64::NAN, |(_, q)| *q);
        let best_first = first.iter().fold(first[0], |m, x| if x.1 > m.1 { *x } else { m }).0;
        let greedy_first = s.greedy.choose(&model, &v0, &b0);
        println!(
            "| {} seed {} | {:.3} ({:.1} s) | {} ({:.3}), {} ({:.3}) | {g:.3} ± {gci:.3} ({}, {}, {}) | {:.3} | {p:.3} ± {pci:.3} | {:.3} / {:.3} | {d:+.3} ± {dci:.3} | {:.1}, {:.1}, {ad:+.1} ± {adci:.1} | {rd:+.3} ± {rdci:.3}, {:.1}% |",
            s.spec,
            s.spec.seed,
            s.exact,
            s.exact_s,
            name(best_first),
            q_star(best_first),
            name(greedy_first),
            q_star(greedy_first),
            s.greedy.travel,
            s.greedy.factor,
            s.greedy.sure,
            gaps[i],
            solved.lower_bound,
            solved.upper_bound,
            acc(&greedy_fresh),
            acc(&planned),
            100.0 * departures as f64 / decisions.max(1) as f64,
        );
    }
}
