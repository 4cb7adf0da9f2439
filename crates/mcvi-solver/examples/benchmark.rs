//! Solve the four classic `.pomdp` fixtures and a paper-like active-recognition model, evaluate each
//! policy by simulation, and print the markdown table of docs/benchmarks.md (`## mcvi-solver`).
//!
//! ```text
//! cargo run --release -p mcvi-solver --example benchmark -- [SECONDS] [RUNS] [N,N,...] [mixed]
//! ```
//!
//! SECONDS is the time limit of each solve (default 60), RUNS the number of evaluation episodes
//! (default 200000), N,N,... the samples per action for the paper-like model (one row each, default
//! 100); a fourth argument `mixed` skips the fixtures. The SARSOP reference values are those of Cassandra's example files as solved by
//! APPL's SARSOP to a gap below 1e-3 (see crates/pomdp-core/tests/fixtures/README.md).

use std::path::PathBuf;
use std::time::Duration;

use mcvi_solver::{ExplicitBackend, SolverParams};
use pomdp_core::{Generative, MixedObservable, Pomdp, Step, format, sim};
use rand::{Rng, RngExt};

/// SARSOP's bounds at b0 (lower, upper).
const REFERENCE: [(&str, f64, f64); 4] = [
    ("tiger.95.pomdp", 19.3711, 19.3721),
    ("4x3.95.pomdp", 1.88988, 1.89085),
    ("cheese.95.pomdp", 3.48525, 3.48624),
    ("shuttle.95.pomdp", 32.8890, 32.8897),
];

// ---------------------------------------------------------------------------------------------------
// A paper-like POMDP-RC instance (Wang et al., Sec. 3): hidden class X, visible view position, remaining
// travel distance (continuous) and remaining observation count; move, observe and classify actions;
// discount 1; reward r_c = 10 for a correct classification, r_p = -5 for exceeding a budget.

const CLASSES: usize = 6;
const VIEWS: usize = 8;
const FEATURES: usize = 2;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Act {
    Move(usize),
    Observe(usize),
    Classify(usize),
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Visible {
    view: usize,
    distance: f64,
    observations: u32,
    done: bool,
}

struct Recognition {
    actions: Vec<Act>,
    /// accuracy[view][feature][class]: P(signal = class | class) at that view with that feature.
    accuracy: Vec<Vec<Vec<f64>>>,
    distance_budget: f64,
    observation_budget: u32,
}

impl Recognition {
    fn new() -> Self {
        let mut actions: Vec<Act> = (0..VIEWS).map(Act::Move).collect();
        actions.extend((0..FEATURES).map(Act::Observe));
        actions.extend((0..CLASSES).map(Act::Classify));
        // Each view shows some classes well and others badly; a deterministic pseudo-random pattern.
        let accuracy = (0..VIEWS)
            .map(|v| {
                (0..FEATURES)
                    .map(|f| {
                        (0..CLASSES)
                            .map(|c| {
                                let x = ((v * 7 + f * 13 + c * 5) as f64 * 1.618_033_988_7).fract();
                                0.25 + 0.65 * x
                            })
                            .collect()
                    })
                    .collect()
            })
            .collect();
        Recognition { actions, accuracy, distance_budget: 2.5, observation_budget: 4 }
    }

    /// The chord length between two views on the unit circle.
    fn travel(from: usize, to: usize) -> f64 {
        let d = (from as f64 - to as f64).abs() * std::f64::consts::TAU / VIEWS as f64;
        2.0 * (d / 2.0).sin()
    }

    fn signal_prob(&self, view: usize, feature: usize, class: usize, signal: usize) -> f64 {
        let acc = self.accuracy[view][feature][class];
        if signal == class { acc } else { (1.0 - acc) / (CLASSES - 1) as f64 }
    }

    fn exceeds(&self, v: &Visible, a: &Act) -> bool {
        match *a {
            Act::Move(to) => Self::travel(v.view, to) > v.distance + 1e-12,
            Act::Observe(_) => v.observations == 0,
            Act::Classify(_) => false,
        }
    }
}

impl Pomdp for Recognition {
    type State = (Visible, usize);
    type Action = Act;
    type Observation = usize;
    fn actions(&self) -> &[Act] {
        &self.actions
    }
    fn discount(&self) -> f64 {
        1.0
    }
    fn is_terminal(&self, s: &(Visible, usize)) -> bool {
        s.0.done
    }
    fn is_available(&self, s: &(Visible, usize), a: &Act) -> bool {
        !self.exceeds(&s.0, a) && !matches!(*a, Act::Move(to) if to == s.0.view)
    }
}

impl Generative for Recognition {
    fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> (Visible, usize) {
        let v = Visible {
            view: rng.random_range(0..VIEWS),
            distance: self.distance_budget,
            observations: self.observation_budget,
            done: false,
        };
        (v, rng.random_range(0..CLASSES))
    }
    fn initial_observation(&self, s: &(Visible, usize)) -> Option<usize> {
        Some(s.0.view)
    }
    fn step<R: Rng + ?Sized>(&self, s: &(Visible, usize), a: &Act, rng: &mut R) -> Step<(Visible, usize), usize> {
        let (v, class) = *s;
        if self.exceeds(&v, a) {
            return Step { next: (Visible { done: true, ..v }, class), observation: 0, reward: -5.0, terminal: true };
        }
        match *a {
            Act::Classify(c) => Step {
                next: (Visible { done: true, ..v }, class),
                observation: 0,
                reward: if c == class { 10.0 } else { 0.0 },
                terminal: true,
            },
            Act::Move(to) => {
                let next = Visible { view: to, distance: v.distance - Self::travel(v.view, to), ..v };
                Step { next: (next, class), observation: to, reward: 0.0, terminal: false }
            }
            Act::Observe(f) => {
                let u: f64 = rng.random();
                let (mut acc, mut signal) = (0.0, CLASSES - 1);
                for o in 0..CLASSES {
                    acc += self.signal_prob(v.view, f, class, o);
                    if u < acc {
                        signal = o;
                        break;
                    }
                }
                let next = Visible { observations: v.observations - 1, ..v };
                Step { next: (next, class), observation: signal, reward: 0.0, terminal: false }
            }
        }
    }
}

impl MixedObservable for Recognition {
    type Visible = Visible;
    fn hidden_count(&self) -> usize {
        CLASSES
    }
    fn visible(&self, s: &(Visible, usize)) -> Visible {
        s.0
    }
    fn hidden(&self, s: &(Visible, usize)) -> usize {
        s.1
    }
    fn compose(&self, v: &Visible, h: usize) -> (Visible, usize) {
        (*v, h)
    }
    fn initial_visible(&self, o: Option<&usize>) -> Visible {
        Visible {
            view: o.copied().unwrap_or(0),
            distance: self.distance_budget,
            observations: self.observation_budget,
            done: false,
        }
    }
    fn initial_hidden(&self, _v: &Visible) -> Vec<f64> {
        vec![1.0 / CLASSES as f64; CLASSES]
    }
    fn next_visible(&self, v: &Visible, a: &Act, o: &usize) -> Visible {
        if self.exceeds(v, a) {
            return Visible { done: true, ..*v };
        }
        match *a {
            Act::Classify(_) => Visible { done: true, ..*v },
            Act::Move(to) => Visible { view: *o, distance: v.distance - Self::travel(v.view, to), ..*v },
            Act::Observe(_) => Visible { observations: v.observations - 1, ..*v },
        }
    }
    fn hidden_likelihood(&self, v: &Visible, a: &Act, h: usize, o: &usize) -> f64 {
        if self.exceeds(v, a) {
            return f64::from(u8::from(*o == 0));
        }
        match *a {
            Act::Observe(f) => self.signal_prob(v.view, f, h, *o),
            Act::Move(to) => f64::from(u8::from(*o == to)),
            Act::Classify(_) => f64::from(u8::from(*o == 0)),
        }
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let seconds: f64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(60.0);
    let runs: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(200_000);
    let particles: Vec<usize> =
        args.get(3).map_or(vec![100], |s| s.split(',').map(|x| x.parse().expect("N,N,... must be numbers")).collect());
    let only_mixed = args.get(4).is_some_and(|s| s == "mixed");
    let fixtures = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../pomdp-core/tests/fixtures");
    let limit = Some(Duration::from_secs_f64(seconds));
    println!(
        "| model | lower bound | upper bound | evaluated value (95% CI) | steps T | solve time (s) | iterations | graph nodes | reference (SARSOP) | within target |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for (file, ref_lo, ref_hi) in REFERENCE.into_iter().filter(|_| !only_mixed) {
        let m = format::read_file(fixtures.join(file)).expect("fixture");
        let solver = SolverParams::new().time_limit(limit).seed(1).check().expect("settings");
        let s = solver.solve_explicit(&m).expect("solve");
        let steps = ExplicitBackend::horizon_for(&m);
        let e = sim::evaluate(
            &m,
            &s.controller(),
            &sim::EvalParams { episodes: runs, max_steps: steps, seed: 2 }.check().unwrap(),
        )
        .expect("evaluate");
        let reference = 0.5 * (ref_lo + ref_hi);
        let tolerance = (0.02 * reference.abs()).max(0.05);
        let ok = (e.mean - reference).abs() <= tolerance;
        println!(
            "| {file} | {:.4} | {:.4} | {:.4} ± {:.4} | {steps} | {:.1} | {} | {} | {ref_lo} .. {ref_hi} | {} (±{tolerance:.3}) |",
            s.lower_bound,
            s.upper_bound,
            e.mean,
            e.ci95,
            s.elapsed_s,
            s.iterations,
            s.graph.len(),
            if ok { "yes" } else { "no" }
        );
    }
    let m = Recognition::new();
    for n in particles {
        let solver = SolverParams::new()
            .time_limit(limit)
            .particles(n)
            .root_samples(4000)
            .horizon(20)
            .seed(1)
            .check()
            .expect("settings");
        let s = solver.solve_mixed(&m, |_s: &(Visible, usize)| 10.0).expect("solve");
        let e = sim::evaluate(
            &m,
            &s.controller(),
            &sim::EvalParams { episodes: runs, max_steps: 20, seed: 2 }.check().unwrap(),
        )
        .expect("evaluate");
        println!(
            "| paper-like POMDP-RC ({CLASSES} classes, {VIEWS} views, distance 2.5, 4 observations; mixed backend, N = {n}) | {:.4} | {:.4} | {:.4} ± {:.4} | 20 | {:.1} | {} | {} | guess at once: {:.4} | - |",
            s.lower_bound,
            s.upper_bound,
            e.mean,
            e.ci95,
            s.elapsed_s,
            s.iterations,
            s.graph.len(),
            10.0 / CLASSES as f64
        );
    }
}
