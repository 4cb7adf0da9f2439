//! The Tiger problem (Kaelbling, Littman and Cassandra, 1998) twice: written by hand against the
//! `Explicit` trait, and loaded from Cassandra's `tiger.95.pomdp`. The example shows that both are the
//! same model, then runs the same belief-threshold policy on both with the same seed.
//!
//! Run with `cargo run --release --example tiger`.

use pomdp_core::belief::{DiscreteBelief, ExactUpdater};
use pomdp_core::policy::BeliefPolicy;
use pomdp_core::sim::{self, EvalParams};
use pomdp_core::{Explicit, FiniteModel, Pomdp, format};

/// States: 0 = tiger behind the left door, 1 = behind the right door.
/// Actions: 0 = listen, 1 = open the left door, 2 = open the right door.
/// Observations: 0 = hear the tiger on the left, 1 = on the right.
struct Tiger {
    actions: [usize; 3],
    /// T(s, a, .): listening keeps the state; opening a door resets the problem uniformly.
    stay: [[(usize, f64); 1]; 2],
    reset: [(usize, f64); 2],
    /// O(listen, s', .): the tiger is heard on the correct side 85% of the time.
    hear: [[(usize, f64); 2]; 2],
    /// After opening a door the observation carries no information.
    blank: [(usize, f64); 2],
    b0: [f64; 2],
}

impl Tiger {
    fn new() -> Self {
        Tiger {
            actions: [0, 1, 2],
            stay: [[(0, 1.0)], [(1, 1.0)]],
            reset: [(0, 0.5), (1, 0.5)],
            hear: [[(0, 0.85), (1, 0.15)], [(0, 0.15), (1, 0.85)]],
            blank: [(0, 0.5), (1, 0.5)],
            b0: [0.5, 0.5],
        }
    }
}

impl Pomdp for Tiger {
    type State = usize;
    type Action = usize;
    type Observation = usize;
    fn actions(&self) -> &[usize] {
        &self.actions
    }
    fn discount(&self) -> f64 {
        0.95
    }
}

impl Explicit for Tiger {
    fn state_count(&self) -> usize {
        2
    }
    fn observation_count(&self) -> usize {
        2
    }
    fn transition(&self, s: usize, a: usize) -> &[(usize, f64)] {
        if a == 0 { &self.stay[s] } else { &self.reset }
    }
    fn observation(&self, a: usize, s_next: usize) -> &[(usize, f64)] {
        if a == 0 { &self.hear[s_next] } else { &self.blank }
    }
    fn reward(&self, s: usize, a: usize) -> f64 {
        match (a, s) {
            (0, _) => -1.0,
            (1, 0) | (2, 1) => -100.0, // opened the tiger's door
            _ => 10.0,
        }
    }
    fn initial_belief(&self) -> &[f64] {
        &self.b0
    }
}

/// Listen until one side is at least `threshold` likely, then open the other door.
fn threshold_rule<M: Explicit>(threshold: f64) -> impl Fn(&M, &DiscreteBelief) -> usize + Clone {
    move |_, b| {
        let left = b.probs()[0];
        if left >= threshold {
            2
        } else if left <= 1.0 - threshold {
            1
        } else {
            0
        }
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let by_hand = Tiger::new();
    pomdp_core::validate_explicit(&by_hand, 1e-12)?;
    let from_file = format::parse_str(include_str!("../crates/pomdp-core/tests/fixtures/tiger.95.pomdp"))?;
    let copied = FiniteModel::from_explicit(&by_hand)?;
    let diff = copied.max_difference(&from_file).ok_or("the two models differ in size")?;
    println!("Tiger by hand vs tiger.95.pomdp: largest difference in T, O, R, b0, discount = {diff:e}");
    if diff > 1e-12 {
        return Err(format!("the models differ by {diff}").into());
    }

    let settings = EvalParams { episodes: 20_000, max_steps: 200, seed: 2026 }.check().unwrap();
    println!(
        "\nthreshold policy, {} episodes of at most {} steps, seed {}:",
        settings.params().episodes,
        settings.params().max_steps,
        settings.params().seed
    );
    println!(
        "{:>9} | {:>22} | {:>22} | {:>10}",
        "threshold", "by hand (mean ± 95%)", "from file (mean ± 95%)", "steps"
    );
    for threshold in [0.7, 0.9, 0.97, 0.99] {
        let a = sim::evaluate(&by_hand, &BeliefPolicy::new(ExactUpdater, threshold_rule(threshold)), &settings)?;
        let b = sim::evaluate(&from_file, &BeliefPolicy::new(ExactUpdater, threshold_rule(threshold)), &settings)?;
        println!(
            "{threshold:>9} | {:>13.3} ± {:<6.3} | {:>13.3} ± {:<6.3} | {:>10.2}",
            a.mean, a.ci95, b.mean, b.ci95, a.mean_steps
        );
        assert_eq!(a.mean, b.mean, "the same model and seed must give the same numbers");
    }
    println!(
        "\n(SARSOP: 19.37 for tiger.95. The 0.9 threshold, open after two more agreeing listens, is the rule of the optimal policy.)"
    );
    Ok(())
}
