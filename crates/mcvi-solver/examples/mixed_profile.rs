//! A fixed amount of mixed-backend work, for profiling and for comparing commits: one member of the
//! oracle family solved from the greedy information rule as a base (`WithBase`, node values by
//! simulation through the hand-over) for a fixed number of trials, the same on an opaque copy of the
//! member (generative only: no enumeration, no hashed visible part, as the root package's POMDP-RC
//! model), then from the blind graph with the grid bound (enumerated backups, exact α). No time limit, so the bounds and graph sizes depend on
//! the seed alone and must agree between commits that only change speed.
//!
//! ```sh
//! cargo run --release -p mcvi-solver --example mixed_profile -- [MEMBER] [TRIALS] [PARTICLES] [THREADS]
//! ```

use std::time::Instant;

use mcvi_solver::base::{Handover, WithBase};
use mcvi_solver::family::{GreedyInformation, RecVisible, Recognition, RecognitionBound, RecognitionSpec};
use mcvi_solver::{BeliefBound, MixedBackend, SolverParams};
use pomdp_core::{Generative, MixedObservable, Pomdp, Step};
use rand::Rng;

/// A member seen through the generative and belief-update parts of the traits only.
#[derive(Debug, Clone)]
struct Opaque(Recognition);

impl Pomdp for Opaque {
    type State = <Recognition as Pomdp>::State;
    type Action = <Recognition as Pomdp>::Action;
    type Observation = <Recognition as Pomdp>::Observation;
    fn actions(&self) -> &[Self::Action] {
        self.0.actions()
    }
    fn discount(&self) -> f64 {
        self.0.discount()
    }
    fn is_terminal(&self, s: &Self::State) -> bool {
        self.0.is_terminal(s)
    }
}

impl Generative for Opaque {
    fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> Self::State {
        self.0.initial_state(rng)
    }
    fn step<R: Rng + ?Sized>(&self, s: &Self::State, a: &Self::Action, rng: &mut R) -> Step<Self::State, usize> {
        self.0.step(s, a, rng)
    }
}

impl MixedObservable for Opaque {
    type Visible = RecVisible;
    fn hidden_count(&self) -> usize {
        self.0.hidden_count()
    }
    fn visible(&self, s: &Self::State) -> RecVisible {
        s.0
    }
    fn hidden(&self, s: &Self::State) -> usize {
        s.1
    }
    fn compose(&self, v: &RecVisible, h: usize) -> Self::State {
        (*v, h)
    }
    fn initial_visible(&self, o: Option<&usize>) -> RecVisible {
        self.0.initial_visible(o)
    }
    fn initial_hidden(&self, v: &RecVisible) -> Vec<f64> {
        self.0.initial_hidden(v)
    }
    fn next_visible(&self, v: &RecVisible, a: &Self::Action, o: &usize) -> RecVisible {
        self.0.next_visible(v, a, o)
    }
    fn hidden_likelihood(&self, v: &RecVisible, a: &Self::Action, h: usize, o: &usize) -> f64 {
        self.0.hidden_likelihood(v, a, h, o)
    }
}

impl mcvi_solver::base::BasePolicy<Opaque> for GreedyInformation {
    fn act<R: Rng + ?Sized>(
        &self,
        m: &Opaque,
        v: &RecVisible,
        b: &[f64],
        _rng: &mut R,
    ) -> <Recognition as Pomdp>::Action {
        GreedyInformation::choose(&m.0, v, b)
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let arg = |i: usize, d: usize| args.get(i).and_then(|s| s.parse().ok()).unwrap_or(d);
    let (member, trials, particles, threads) = (arg(1, 6), arg(2, 40), arg(3, 30), arg(4, 1));
    let model = Recognition::new(RecognitionSpec::benchmark_family()[member]).expect("member");
    let horizon = model.episode_bound();
    let solver =
        SolverParams::new().iterations(trials).particles(particles).threads(threads).seed(1).check().expect("settings");
    let bound = RecognitionBound::new(&model);

    let planning = WithBase::new(model.clone(), GreedyInformation, horizon + 1);
    let t = Instant::now();
    let s = solver.solve_with(&planning, MixedBackend::with_bound(handover_bound(&bound))).expect("solve");
    report("from greedy", t, &s);

    let opaque = WithBase::new(Opaque(model.clone()), GreedyInformation, horizon + 1);
    let t = Instant::now();
    let s = solver.solve_with(&opaque, MixedBackend::with_bound(handover_bound(&bound))).expect("solve");
    report("opaque from greedy", t, &s);

    let t = Instant::now();
    let s = solver.solve_with(&model, MixedBackend::with_bound(bound)).expect("solve");
    report("blind", t, &s);
}

/// The recognition bound seen through a hand-over wrapper: 0 once the episode (or the base) is done,
/// else the bound with the inner model's readings left.
fn handover_bound(bound: &RecognitionBound) -> BeliefBound<impl Fn(&Handover<RecVisible>, &[f64]) -> f64 + Sync> {
    let rb = bound.clone();
    BeliefBound(
        move |v: &Handover<RecVisible>, b: &[f64]| {
            if v.done || v.inner.done { 0.0 } else { rb.value(v.inner.readings as usize, b) }
        },
    )
}

/// One line per solve: time, trials, bounds at b0 and sizes.
fn report<O: Clone + Eq + std::hash::Hash>(label: &str, started: Instant, s: &mcvi_solver::Solution<O>) {
    println!(
        "{label}: {:.3} s, {} trials, L {:.6} U {:.6}, {} graph nodes, {} belief nodes",
        started.elapsed().as_secs_f64(),
        s.iterations,
        s.lower_bound,
        s.upper_bound,
        s.graph.len(),
        s.belief_nodes
    );
}
