//! Planning against a tuned greedy rule on MSTAR-like vehicle data, reduced until the optimum is
//! computable, and evaluated on held-out instances.
//!
//! The data are the MSTAR-like vehicles of Table 2 with `CLASSES` classes (12 views, `PER_CELL` (40)
//! samples per class and view, half of them for training), reduced by the
//! paper's pipeline to `FEATURES` (2) PCA features per view, quantized to 4 levels; the observation tables are
//! learnt on the training part. The planning model is a [`Recognition`] member with those tables:
//! views on a ring, `TRAVEL` ring steps of travel, 3 readings, r_c = 10 for a right label and 0 for
//! a wrong one, every episode starting at view 0, and distinct readings (a feature read twice at a
//! view returns nothing new, as on an instance). On it:
//!
//! - the exact optimum V* (the oracle, in the model);
//! - the best of the 96 [`InformationRule`] settings, chosen on the training instances;
//! - MCVI on the mixed path from the blind graph with the grid bound (`SECONDS`, 200 particles).
//!
//! Both policies then run on the test instances, whose readings come from each instance's own data,
//! paired by instance (4,000 test episodes), and in the model (20,000 episodes).
//!
//! ```sh
//! cargo run --release --example vehicles_exact -- [CLASSES] [TRAVEL] [SECONDS] [SEEDS] [FEATURES] [PER_CELL]
//! ```

use std::sync::Arc;
use std::time::{Duration, Instant};

use activerec::common::{Stream, stream};
use activerec::rc::{RecognitionSetup, WorldInstance};
use datasets::features::{PipelineParams, QuantizerSpec};
use datasets::synthetic::{self, VehicleParams};
use mcvi_solver::family::{
    InformationRule, R_CORRECT, RecAction, RecVisible, Recognition, RecognitionBound, RecognitionSpec,
};
use mcvi_solver::oracle::Oracle;
use mcvi_solver::{MixedBackend, SolverParams};
use pomdp_core::belief::{MixedBelief, MixedUpdater};
use pomdp_core::policy::BeliefPolicy;
use pomdp_core::{Generative, Pomdp, Step, sim};
use rand::{Rng, RngExt};

/// Held-out instances as the world: the class and the sample seen at each view are the instance's.
#[derive(Clone)]
struct Instances {
    model: Recognition,
    setup: Arc<RecognitionSetup>,
    instances: Arc<Vec<WorldInstance>>,
}

impl Pomdp for Instances {
    type State = (RecVisible, usize, usize);
    type Action = RecAction;
    type Observation = usize;
    fn actions(&self) -> &[RecAction] {
        self.model.actions()
    }
    fn discount(&self) -> f64 {
        self.model.discount()
    }
    fn is_terminal(&self, s: &Self::State) -> bool {
        s.0.done
    }
}

impl Generative for Instances {
    fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> Self::State {
        let i = rng.random_range(0..self.instances.len());
        let v = pomdp_core::MixedObservable::initial_visible(&self.model, None);
        (v, self.instances[i].class, i)
    }

    fn step<R: Rng + ?Sized>(&self, s: &Self::State, a: &RecAction, rng: &mut R) -> Step<Self::State, usize> {
        let inner = self.model.step(&(s.0, s.1), a, rng);
        let mut observation = inner.observation;
        // The model's dummy symbol means nothing was read (no reading left, or a repeat, which the
        // model with distinct readings answers with nothing new): only fresh readings read the data.
        if let RecAction::Observe(k) = a
            && observation != self.model.spec().levels
        {
            let spec = &self.setup.specs[*k as usize];
            let sample = self.instances[s.2].samples[s.0.view as usize];
            let value = self.setup.reduced.samples()[sample].features[spec.sensor][spec.feature];
            observation = spec.quantizer.quantize(value).expect("a finite value");
        }
        Step { next: (inner.next.0, s.1, s.2), observation, reward: inner.reward, terminal: inner.terminal }
    }
}

fn rule_policy(g: InformationRule) -> impl pomdp_core::Policy<Recognition> + Clone + Send + Sync {
    BeliefPolicy::new(MixedUpdater, move |m: &Recognition, b: &MixedBelief<RecVisible>| {
        g.choose(m, &b.visible, b.hidden())
    })
}

fn returns<P: pomdp_core::Policy<Recognition> + Clone + Send + Sync>(
    world: &Instances,
    p: &P,
    episodes: usize,
    seed: u64,
) -> Vec<f64> {
    let plan = sim::EvalParams { episodes, max_steps: world.model.episode_bound() + 2, seed }.check().unwrap();
    sim::simulate_many_in(world, &world.model, p, &plan, |_, o| o.discounted_return).expect("simulate")
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let classes: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(5);
    let travel: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(3);
    let seconds: f64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(10.0);
    let seeds: u64 = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(4);
    let features: usize = args.get(5).and_then(|s| s.parse().ok()).unwrap_or(2);
    let per_cell: usize = args.get(6).and_then(|s| s.parse().ok()).unwrap_or(40);
    println!(
        "# MSTAR-like vehicles, {classes} classes, {per_cell} samples per (class, view), {features} PCA features per view at 4 levels, 3 readings, {travel} ring steps\n"
    );
    println!(
        "| data seed | V* (model) | tuned rule (λ, μ, threshold) | rule, test (%) | MCVI, test (%) | MCVI - rule (paired, points) | MCVI L(b0) / U(b0) | in the model: rule, MCVI |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for seed in 1..=seeds {
        let t = Instant::now();
        let cfg = VehicleParams { n_classes: classes, samples_per_cell: per_cell, ..VehicleParams::mstar_like() };
        let raw = synthetic::vehicles(&cfg.check().expect("data settings"), &mut stream(seed, Stream::VehicleData))
            .expect("data");
        let mut r = stream(seed, Stream::VehicleSplit);
        let pipeline = PipelineParams {
            pca_dims: Some(features),
            quantizer: QuantizerSpec::Uniform { bits: 2 },
            ..PipelineParams::paper_vehicles()
        };
        let setup = RecognitionSetup::fit(&raw, &pipeline.check().expect("pipeline"), 0.5, 1.0, &mut r).expect("setup");
        let test = setup.instances(&setup.split.test, 4000, &mut r).expect("instances");
        let train = setup.instances(&setup.split.train, 2000, &mut r).expect("instances");
        let (views, levels) = (raw.n_views(), setup.specs[0].levels());
        assert_eq!(setup.specs.len(), features);
        let obs = &setup.observations;
        let mut table = Vec::new();
        for view in 0..views {
            for k in 0..features {
                for c in 0..classes {
                    table.extend_from_slice(obs.row(k, view, c));
                }
            }
        }
        let spec = RecognitionSpec { classes, views, features, levels, readings: 3, travel, discount: 1.0, seed: 0 };
        let model = Recognition::from_table(spec, table).expect("model").with_distinct_readings();
        let setup = Arc::new(setup);
        let world = |instances: Vec<WorldInstance>| Instances {
            model: model.clone(),
            setup: Arc::clone(&setup),
            instances: Arc::new(instances),
        };
        let (train_world, test_world) = (world(train), world(test));
        let exact = Oracle::new(&model).horizon(model.episode_bound()).solve_start().expect("oracle").value;
        let mut best: Option<(f64, InformationRule)> = None;
        for g in InformationRule::grid() {
            let r = returns(&train_world, &rule_policy(g), 2000, 3);
            let m = r.iter().sum::<f64>() / r.len() as f64;
            if best.is_none_or(|(x, _)| m > x) {
                best = Some((m, g));
            }
        }
        let (_, rule) = best.expect("a rule");
        let solver = SolverParams::new()
            .time_limit(Some(Duration::from_secs_f64(seconds)))
            .particles(200)
            .seed(1)
            .check()
            .expect("settings");
        let solved = solver.solve_with(&model, MixedBackend::with_bound(RecognitionBound::new(&model))).expect("solve");
        let episodes = 4000;
        let rule_r = returns(&test_world, &rule_policy(rule), episodes, 11);
        let mcvi_r = returns(&test_world, &solved.controller(), episodes, 11);
        let right = |r: &f64| if *r >= R_CORRECT - 1e-9 { 100.0 } else { 0.0 };
        let diff: Vec<f64> = mcvi_r.iter().zip(&rule_r).map(|(a, b)| right(a) - right(b)).collect();
        let (d, _, dci) = sim::mean_ci95(&diff);
        let acc = |r: &[f64]| r.iter().map(right).sum::<f64>() / r.len() as f64;
        let plan =
            sim::EvalParams { episodes: 20_000, max_steps: model.episode_bound() + 2, seed: 11 }.check().unwrap();
        let rule_m = sim::evaluate(&model, &rule_policy(rule), &plan).expect("evaluate").mean;
        let mcvi_m = sim::evaluate(&model, &solved.controller(), &plan).expect("evaluate").mean;
        println!(
            "| {seed} | {exact:.3} | ({}, {}, {}) | {:.1} | {:.1} | {d:+.1} ± {dci:.1} | {:.3} / {:.3} | {rule_m:.3}, {mcvi_m:.3} |",
            rule.travel,
            rule.factor,
            rule.sure,
            acc(&rule_r),
            acc(&mcvi_r),
            solved.lower_bound,
            solved.upper_bound,
        );
        eprintln!("seed {seed}: {:.0} s", t.elapsed().as_secs_f64());
    }
}
