//! Tutorial: write your own active-recognition model against the pomdp-core traits.
//!
//! A robot must tell which of three parcels it faces: `Glass`, `Metal` or `Paper`. It can read a cheap
//! scale (weight class, often wrong) or take an X-ray (reliable, but it costs more), and it must say
//! which parcel it is. Only the parcel is hidden; how many X-rays the robot has left is known to it.
//! That is mixed observability, so the belief is three numbers, kept exactly.
//!
//! The steps of the tutorial:
//! 1. declare the types and actions ([`Pomdp`]),
//! 2. write the simulator ([`Generative`]),
//! 3. say what is hidden and what is seen ([`MixedObservable`]) so beliefs stay small and exact,
//! 4. write policies as rules over the belief ([`BeliefPolicy`]) and evaluate them ([`sim::evaluate`]).
//!
//! Run with `cargo run --release --example own_model`.

use pomdp_core::belief::{MixedBelief, MixedUpdater};
use pomdp_core::policy::{BeliefPolicy, RandomPolicy};
use pomdp_core::sim::{self, EvalParams};
use pomdp_core::{Generative, MixedObservable, Pomdp, Step};
use rand::{Rng, RngExt};

const PARCELS: [&str; 3] = ["Glass", "Metal", "Paper"];

#[derive(Debug, Clone, Copy, PartialEq)]
enum Action {
    Weigh,
    XRay,
    Say(usize),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum Observation {
    /// The scale's reading: 0 = light, 1 = medium, 2 = heavy.
    Scale(usize),
    /// The X-ray's reading: the parcel it saw.
    Saw(usize),
    /// Nothing (after saying the answer).
    Nothing,
}

/// The full state: the hidden parcel, the visible number of X-rays left, and whether the episode is over.
#[derive(Debug, Clone, Copy, PartialEq)]
struct State {
    parcel: usize,
    seen: Seen,
}

/// What the robot knows for sure.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Seen {
    xrays_left: u32,
    done: bool,
}

struct Parcels {
    actions: Vec<Action>,
    /// p(scale reading | parcel): glass is medium, metal heavy, paper light, each right 60% of the time.
    scale: [[f64; 3]; 3],
    /// The X-ray is right 95% of the time.
    xray_accuracy: f64,
    xrays: u32,
}

impl Parcels {
    fn new() -> Self {
        Parcels {
            actions: vec![Action::Weigh, Action::XRay, Action::Say(0), Action::Say(1), Action::Say(2)],
            scale: [[0.2, 0.6, 0.2], [0.1, 0.3, 0.6], [0.6, 0.3, 0.1]],
            xray_accuracy: 0.95,
            xrays: 1,
        }
    }
}

// Step 1: the declaration.
impl Pomdp for Parcels {
    type State = State;
    type Action = Action;
    type Observation = Observation;
    fn actions(&self) -> &[Action] {
        &self.actions
    }
    fn discount(&self) -> f64 {
        0.98
    }
    fn is_terminal(&self, s: &State) -> bool {
        s.seen.done
    }
    fn is_available(&self, s: &State, a: &Action) -> bool {
        *a != Action::XRay || s.seen.xrays_left > 0
    }
}

// Step 2: the simulator. All randomness comes from `rng`.
impl Generative for Parcels {
    fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> State {
        State { parcel: rng.random_range(0..3), seen: Seen { xrays_left: self.xrays, done: false } }
    }

    fn step<R: Rng + ?Sized>(&self, s: &State, a: &Action, rng: &mut R) -> Step<State, Observation> {
        let mut next = *s;
        let (observation, reward) = match *a {
            Action::Weigh => (Observation::Scale(pomdp_core::sample_dense(&self.scale[s.parcel], 1.0, rng)), -0.2),
            Action::XRay if s.seen.xrays_left > 0 => {
                next.seen.xrays_left -= 1;
                let right = rng.random_bool(self.xray_accuracy);
                let wrong = (s.parcel + rng.random_range(1..3)) % 3;
                (Observation::Saw(if right { s.parcel } else { wrong }), -1.0)
            }
            // An X-ray with none left is a wasted, costly step.
            Action::XRay => (Observation::Nothing, -1.0),
            Action::Say(p) => {
                next.seen.done = true;
                (Observation::Nothing, if p == s.parcel { 10.0 } else { -10.0 })
            }
        };
        Step { next, observation, reward, terminal: next.seen.done }
    }
}

// Step 3: only the parcel is hidden.
impl MixedObservable for Parcels {
    type Visible = Seen;

    fn hidden_count(&self) -> usize {
        3
    }
    fn visible(&self, s: &State) -> Seen {
        s.seen
    }
    fn hidden(&self, s: &State) -> usize {
        s.parcel
    }
    fn compose(&self, seen: &Seen, parcel: usize) -> State {
        State { parcel, seen: *seen }
    }
    fn initial_visible(&self, _: Option<&Observation>) -> Seen {
        Seen { xrays_left: self.xrays, done: false }
    }
    fn initial_hidden(&self, _: &Seen) -> Vec<f64> {
        vec![1.0 / 3.0; 3]
    }
    fn next_visible(&self, seen: &Seen, a: &Action, _: &Observation) -> Seen {
        let mut next = *seen;
        match a {
            Action::XRay => next.xrays_left = next.xrays_left.saturating_sub(1),
            Action::Say(_) => next.done = true,
            Action::Weigh => {}
        }
        next
    }
    fn hidden_likelihood(&self, seen: &Seen, a: &Action, parcel: usize, o: &Observation) -> f64 {
        match (a, o) {
            (Action::Weigh, Observation::Scale(r)) => self.scale[parcel][*r],
            (Action::XRay, Observation::Saw(p)) if seen.xrays_left > 0 => {
                if *p == parcel {
                    self.xray_accuracy
                } else {
                    (1.0 - self.xray_accuracy) / 2.0
                }
            }
            (Action::XRay, Observation::Nothing) if seen.xrays_left == 0 => 1.0,
            (Action::Say(_), Observation::Nothing) => 1.0,
            _ => 0.0,
        }
    }
}

type Rule = fn(&Parcels, &MixedBelief<Seen>) -> Action;

/// Step 4: policies are rules over the exact belief.
fn say_now(_: &Parcels, b: &MixedBelief<Seen>) -> Action {
    Action::Say(b.most_likely())
}

fn weigh_until_sure(_: &Parcels, b: &MixedBelief<Seen>) -> Action {
    if b.hidden()[b.most_likely()] > 0.9 { Action::Say(b.most_likely()) } else { Action::Weigh }
}

fn xray_then_weigh(_: &Parcels, b: &MixedBelief<Seen>) -> Action {
    if b.hidden()[b.most_likely()] > 0.9 {
        Action::Say(b.most_likely())
    } else if b.visible.xrays_left > 0 {
        Action::XRay
    } else {
        Action::Weigh
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let model = Parcels::new();
    let settings = EvalParams { episodes: 50_000, max_steps: 50, seed: 7 }.check().unwrap();
    println!("Which parcel? {} with a 60%-right scale and one 95%-right X-ray.", PARCELS.join(" / "));
    println!("{} episodes, seed {}\n", settings.params().episodes, settings.params().seed);
    println!("{:<22} {:>16} {:>8}", "policy", "return ± 95%", "steps");
    let random = sim::evaluate(&model, &RandomPolicy, &settings)?;
    println!("{:<22} {:>8.3} ± {:<5.3} {:>8.2}", "random", random.mean, random.ci95, random.mean_steps);
    let rules: [(&str, Rule); 3] =
        [("say at once", say_now), ("weigh until 90% sure", weigh_until_sure), ("X-ray, then weigh", xray_then_weigh)];
    for (name, rule) in rules {
        let e = sim::evaluate(&model, &BeliefPolicy::new(MixedUpdater, rule), &settings)?;
        println!("{name:<22} {:>8.3} ± {:<5.3} {:>8.2}", e.mean, e.ci95, e.mean_steps);
    }
    println!("\nmcvi-solver plans over these same traits instead of a hand-written rule.");
    Ok(())
}
