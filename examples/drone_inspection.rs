//! Tutorial: a budgeted active-recognition planner for your own problem, from the model to a saved
//! policy and a `.pomdp` file, through the member crates' public APIs only.
//!
//! A drone inspects a part for one of four defect classes. It can fly to 8 viewpoints on a view circle
//! round the part (flight distances are Dubins paths, from the `dubins` crate) and read one of two
//! sensors there: a cheap camera with 3 reading levels, or a sharp thermal sensor with 5 levels that
//! costs twice as many reading units. Each defect shows best from the viewpoints facing it. The drone
//! has a flight budget and a reading budget, and must declare the defect class; a declaration is worth
//! 1 if right.
//!
//! The steps, each a function below:
//! 1. the model through the traits ([`Pomdp`], [`Generative`], [`MixedObservable`], enumerable),
//! 2. the budgets ([`Budgeted`], a [`FromVisible`] cost of flight and reading units),
//! 3. the consistency check of sampler against likelihood ([`check_mixed`]),
//! 4. solving with MCVI from the blind graph and from a greedy information-gain base
//!    ([`mcvi_solver::base`]),
//! 5. one episode step by step (belief, action, budgets),
//! 6. evaluation against the greedy rule, paired on the same episodes, with 95% intervals,
//! 7. saving the policy as JSON and reloading it (the same actions),
//! 8. exporting the budgeted model's reachable part to `.pomdp` and reading it back.
//!
//! Run with `cargo run --release --example drone_inspection` (the full size: half a minute in a debug
//! build, seconds in release), or
//! `-- --ci` for the reduced size the tests run.

use std::path::PathBuf;
use std::sync::Arc;

use dubins::Scene;
use mcvi_solver::{BaseController, BasePolicy, PolicyGraph, SolverParams, WithBase};
use pomdp_core::belief::{MixedBelief, MixedUpdater};
use pomdp_core::check::{CheckParams, check_mixed, reachable_states};
use pomdp_core::policy::BeliefPolicy;
use pomdp_core::rand::{Rng, RngExt};
use pomdp_core::sim::{EvalParams, EvalPlan, mean_ci95, record_episode, simulate_many};
use pomdp_core::{Explicit, Generative, MixedObservable, Policy, Pomdp, Step, format, sample_dense};
use resource_constraints::export::{ExportError, ExportParams, export_reachable};
use resource_constraints::{Budgeted, BudgetedVisible, FromVisible, RcObservation, Resource, Status};

/// The defect classes (the hidden part).
pub const CLASSES: [&str; 4] = ["crack", "corrosion", "delamination", "void"];
/// The viewpoints on the view circle.
pub const VIEWS: usize = 8;

/// A sensor on the drone.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Sensor {
    /// 3 levels, wide noise, 1 reading unit.
    Camera,
    /// 5 levels, narrow noise, 2 reading units.
    Thermal,
}

impl Sensor {
    const ALL: [Sensor; 2] = [Sensor::Camera, Sensor::Thermal];
    fn levels(self) -> usize {
        match self {
            Sensor::Camera => 3,
            Sensor::Thermal => 5,
        }
    }
    /// The scale of the logistic noise on the signal in [0, 1].
    fn noise(self) -> f64 {
        match self {
            Sensor::Camera => 0.18,
            Sensor::Thermal => 0.08,
        }
    }
    fn units(self) -> f64 {
        match self {
            Sensor::Camera => 1.0,
            Sensor::Thermal => 2.0,
        }
    }
}

/// What the drone can do.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Action {
    /// Fly to `view` (no flight if already there) and read `sensor`.
    Inspect {
        /// The viewpoint, `0..VIEWS`.
        view: usize,
        /// The sensor read there.
        sensor: Sensor,
    },
    /// Declare the defect class; ends the episode.
    Declare(usize),
}

/// What the drone perceives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Reading {
    /// A sensor's reading level.
    Level(u8),
    /// After a declaration.
    Declared,
}

/// The visible part: where the drone is, and whether it has declared.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Seen {
    /// The current viewpoint.
    pub view: usize,
    /// Whether the class was declared.
    pub done: bool,
}

/// The full state: the visible part and the defect class.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State {
    /// What the drone knows.
    pub seen: Seen,
    /// The hidden defect class.
    pub class: usize,
}

/// Step 1: the inspection model, written once as a sampler and once as likelihoods.
#[derive(Debug, Clone)]
pub struct Inspection {
    actions: Vec<Action>,
    /// `rows[sensor][view][class]`: p(level | sensor, view, class).
    rows: Vec<Vec<Vec<Vec<f64>>>>,
    /// `flight[from][to]`: the Dubins flight distance between viewpoints, in metres.
    flight: Vec<Vec<f64>>,
}

/// The logistic distribution function with centre `mu` and scale `s`.
fn logistic_cdf(x: f64, mu: f64, s: f64) -> f64 {
    1.0 / (1.0 + (-(x - mu) / s).exp())
}

impl Inspection {
    /// The model on `scene`'s view circle (which must have [`VIEWS`] views).
    ///
    /// Each class c has a defect facing azimuth φ_c = (2c + 1)π/4; the signal seen from view v at
    /// azimuth θ_v is 0.5 + 0.35 cos(θ_v − φ_c), read through logistic noise and cut into equal bins.
    ///
    /// # Errors
    /// The scene's errors for a view out of range.
    pub fn new(scene: &Scene) -> Result<Self, dubins::Error> {
        let mut actions: Vec<Action> =
            (0..VIEWS).flat_map(|view| Sensor::ALL.map(|sensor| Action::Inspect { view, sensor })).collect();
        actions.extend((0..CLASSES.len()).map(Action::Declare));
        let rows = Sensor::ALL
            .iter()
            .map(|&sensor| {
                (0..VIEWS)
                    .map(|v| {
                        let theta = 2.0 * std::f64::consts::PI * v as f64 / VIEWS as f64;
                        (0..CLASSES.len())
                            .map(|c| {
                                let phi = (2 * c + 1) as f64 * std::f64::consts::FRAC_PI_4;
                                let mu = 0.5 + 0.35 * (theta - phi).cos();
                                let l = sensor.levels();
                                let edge = |k: usize| match k {
                                    0 => 0.0,
                                    k if k == l => 1.0,
                                    k => logistic_cdf(k as f64 / l as f64, mu, sensor.noise()),
                                };
                                (0..l).map(|k| edge(k + 1) - edge(k)).collect()
                            })
                            .collect()
                    })
                    .collect()
            })
            .collect();
        let flight = (0..VIEWS)
            .map(|i| (0..VIEWS).map(|j| scene.move_cost(i, j)).collect::<Result<Vec<_>, _>>())
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Inspection { actions, rows, flight })
    }

    fn row(&self, sensor: Sensor, view: usize, class: usize) -> &[f64] {
        &self.rows[usize::from(sensor == Sensor::Thermal)][view][class]
    }

    /// The flight distance between two viewpoints.
    pub fn flight(&self, from: usize, to: usize) -> f64 {
        self.flight[from][to]
    }
}

impl Pomdp for Inspection {
    type State = State;
    type Action = Action;
    type Observation = Reading;
    fn actions(&self) -> &[Action] {
        &self.actions
    }
    fn discount(&self) -> f64 {
        1.0 // budgets end every episode
    }
    fn is_terminal(&self, s: &State) -> bool {
        s.seen.done
    }
}

impl Generative for Inspection {
    fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> State {
        State { seen: Seen { view: 0, done: false }, class: rng.random_range(0..CLASSES.len()) }
    }
    fn step<R: Rng + ?Sized>(&self, s: &State, a: &Action, rng: &mut R) -> Step<State, Reading> {
        match *a {
            Action::Inspect { view, sensor } => {
                let level = sample_dense(self.row(sensor, view, s.class), 1.0, rng);
                let next = State { seen: Seen { view, done: false }, class: s.class };
                Step { next, observation: Reading::Level(level as u8), reward: 0.0, terminal: false }
            }
            Action::Declare(c) => {
                let next = State { seen: Seen { view: s.seen.view, done: true }, class: s.class };
                Step { next, observation: Reading::Declared, reward: f64::from(u8::from(c == s.class)), terminal: true }
            }
        }
    }
}

impl MixedObservable for Inspection {
    type Visible = Seen;
    fn hidden_count(&self) -> usize {
        CLASSES.len()
    }
    fn visible(&self, s: &State) -> Seen {
        s.seen
    }
    fn hidden(&self, s: &State) -> usize {
        s.class
    }
    fn compose(&self, seen: &Seen, class: usize) -> State {
        State { seen: *seen, class }
    }
    fn initial_visible(&self, _: Option<&Reading>) -> Seen {
        Seen { view: 0, done: false }
    }
    fn initial_hidden(&self, _: &Seen) -> Vec<f64> {
        vec![1.0 / CLASSES.len() as f64; CLASSES.len()]
    }
    fn next_visible(&self, seen: &Seen, a: &Action, _: &Reading) -> Seen {
        match *a {
            Action::Inspect { view, .. } => Seen { view, done: false },
            Action::Declare(_) => Seen { view: seen.view, done: true },
        }
    }
    fn hidden_likelihood(&self, _: &Seen, a: &Action, class: usize, o: &Reading) -> f64 {
        match (*a, *o) {
            (Action::Inspect { view, sensor }, Reading::Level(l)) => {
                self.row(sensor, view, class).get(usize::from(l)).copied().unwrap_or(0.0)
            }
            (Action::Declare(_), Reading::Declared) => 1.0,
            _ => 0.0,
        }
    }
    fn observation_distribution(&self, _: &Seen, a: &Action, class: usize, out: &mut Vec<(Reading, f64)>) -> bool {
        match *a {
            Action::Inspect { view, sensor } => {
                out.extend(self.row(sensor, view, class).iter().enumerate().map(|(l, &p)| (Reading::Level(l as u8), p)))
            }
            Action::Declare(_) => out.push((Reading::Declared, 1.0)),
        }
        true
    }
    fn expected_reward(&self, _: &Seen, class: usize, a: &Action) -> Option<f64> {
        Some(match *a {
            Action::Declare(c) => f64::from(u8::from(c == class)),
            Action::Inspect { .. } => 0.0,
        })
    }
    fn hash_visible<H: std::hash::Hasher>(&self, seen: &Seen, state: &mut H) -> bool {
        std::hash::Hash::hash(seen, state);
        true
    }
}

/// The cost function: flight distance and reading units of an action from the current viewpoint.
pub type Costs = FromVisible<fn(&Inspection, &Seen, &Action, &mut Vec<f64>)>;
/// The budgeted model.
pub type Rc = Budgeted<Inspection, Costs>;

fn costs(m: &Inspection, seen: &Seen, a: &Action, out: &mut Vec<f64>) {
    match *a {
        Action::Inspect { view, sensor } => out.extend([m.flight(seen.view, view), sensor.units()]),
        Action::Declare(_) => out.extend([0.0, 0.0]),
    }
}

/// How big a run is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Size {
    /// Budgets for three flights and four reading units; a solve of seconds; 5000 evaluation episodes.
    Full,
    /// Budgets for one flight and two reading units; a short solve; 600 episodes: seconds in debug.
    Ci,
}

struct Plan {
    flights: f64,
    units: u64,
    iterations: usize,
    particles: usize,
    episodes: usize,
}

impl Size {
    fn plan(self) -> Plan {
        match self {
            Size::Full => Plan { flights: 3.0, units: 4, iterations: 300, particles: 200, episodes: 5000 },
            Size::Ci => Plan { flights: 1.0, units: 2, iterations: 25, particles: 48, episodes: 600 },
        }
    }
}

/// Step 2: the budgets. The flight budget is `flights` times the longest single flight.
fn budgeted(inner: Inspection, plan: &Plan) -> Result<Rc, resource_constraints::Error> {
    let longest = inner.flight.iter().flatten().fold(0.0f64, |a, &b| a.max(b));
    let resources = vec![
        Resource::continuous("flight", "m", plan.flights * longest)?,
        Resource::integer("readings", "units", plan.units)?,
    ];
    Budgeted::new(inner, resources, FromVisible(costs as fn(&Inspection, &Seen, &Action, &mut Vec<f64>)), -1.0)
}

fn entropy(p: &[f64]) -> f64 {
    -p.iter().filter(|&&x| x > 0.0).map(|&x| x * x.ln()).sum::<f64>()
}

fn most_likely(p: &[f64]) -> usize {
    (0..p.len()).max_by(|&i, &j| p[i].total_cmp(&p[j]).then(j.cmp(&i))).unwrap_or(0)
}

/// The greedy rule: declare once a class is 90% likely or nothing fits the budgets; otherwise take the
/// inspection that fits with the largest expected entropy reduction per reading unit.
#[derive(Debug, Clone, Copy)]
pub struct Greedy;

impl Greedy {
    /// The rule's action for the visible part `visible` and the class posterior `belief`.
    pub fn action(rc: &Rc, visible: &BudgetedVisible<Seen>, belief: &[f64]) -> Action {
        let declare = Action::Declare(most_likely(belief));
        if belief.iter().any(|&p| p >= 0.9) || visible.status != Status::Active {
            return declare;
        }
        let inner = rc.inner();
        let h = entropy(belief);
        let mut best = (1e-9, declare);
        for a in inner.actions() {
            let Action::Inspect { view, sensor } = *a else { continue };
            if !rc.fits_visible(visible, a) {
                continue;
            }
            let mut expected = 0.0;
            for l in 0..sensor.levels() {
                let joint: Vec<f64> =
                    belief.iter().enumerate().map(|(c, &b)| b * inner.row(sensor, view, c)[l]).collect();
                let p: f64 = joint.iter().sum();
                if p > 0.0 {
                    expected += p * entropy(&joint.iter().map(|x| x / p).collect::<Vec<_>>());
                }
            }
            let gain = (h - expected) / sensor.units();
            if gain > best.0 + 1e-12 {
                best = (gain, *a);
            }
        }
        best.1
    }
}

impl BasePolicy<Rc> for Greedy {
    fn act<R: Rng + ?Sized>(&self, rc: &Rc, visible: &BudgetedVisible<Seen>, belief: &[f64], _: &mut R) -> Action {
        Greedy::action(rc, visible, belief)
    }
    fn stop(&self, _: &Rc, _: &BudgetedVisible<Seen>, belief: &[f64]) -> Option<Action> {
        Some(Action::Declare(most_likely(belief)))
    }
}

/// The errors of the tutorial: each crate's, wrapped.
#[derive(Debug, thiserror::Error)]
pub enum TutorialError {
    /// pomdp-core.
    #[error(transparent)]
    Core(#[from] pomdp_core::Error),
    /// resource-constraints.
    #[error(transparent)]
    Budget(#[from] resource_constraints::Error),
    /// The export.
    #[error(transparent)]
    Export(#[from] ExportError),
    /// mcvi-solver.
    #[error(transparent)]
    Solver(#[from] mcvi_solver::Error),
    /// dubins.
    #[error(transparent)]
    Dubins(#[from] dubins::Error),
    /// The model failed its consistency check.
    #[error("the model is inconsistent:\n{0}")]
    Inconsistent(String),
}

/// One policy's evaluation, paired against the greedy rule on the same episodes.
#[derive(Debug, Clone)]
pub struct Row {
    /// The policy.
    pub name: &'static str,
    /// Mean return (the accuracy, less the penalty of refused actions).
    pub mean: f64,
    /// 95% half-width.
    pub ci95: f64,
    /// Mean of (this policy − greedy) per episode.
    pub diff: f64,
    /// 95% half-width of the paired difference.
    pub diff_ci95: f64,
    /// Fraction of episodes ended by a budget.
    pub depleted: f64,
}

/// A solve's bounds.
#[derive(Debug, Clone)]
pub struct SolveRow {
    /// Blind or from the greedy base.
    pub name: &'static str,
    /// L(b0).
    pub lower: f64,
    /// U(b0).
    pub upper: f64,
    /// Graph nodes.
    pub nodes: usize,
    /// Trials.
    pub iterations: usize,
    /// Seconds.
    pub seconds: f64,
}

/// What [`run`] measured.
#[derive(Debug, Clone)]
pub struct Report {
    /// The (state, action) pairs the consistency check sampled.
    pub checked_pairs: usize,
    /// Findings of the consistency check (0 for this model).
    pub findings: usize,
    /// The two solves.
    pub solves: Vec<SolveRow>,
    /// Greedy, blind graph, graph from the greedy base.
    pub rows: Vec<Row>,
    /// The printed lines of the step-by-step episode.
    pub episode: Vec<String>,
    /// Whether the reloaded policy took the same actions as the saved one on every compared episode.
    pub reload_same_actions: bool,
    /// The episodes compared for the reload.
    pub reload_episodes: usize,
    /// The policy file.
    pub policy_path: PathBuf,
    /// The `.pomdp` file.
    pub export_path: PathBuf,
    /// States of the exported model.
    pub export_states: usize,
    /// Observations of the exported model.
    pub export_observations: usize,
    /// Largest difference between the exported model and the file read back.
    pub export_read_back_difference: f64,
}

/// A graph observation as a small integer for JSON: −1 no initial observation, −2 refused, −3
/// declared, else the reading level. The budget types' own serde derives are behind
/// resource-constraints' `serde` feature; mapping the observations needs neither.
fn encode(o: &Option<RcObservation<Reading>>) -> i32 {
    match o {
        None => -1,
        Some(RcObservation::Refused) => -2,
        Some(RcObservation::Inner(Reading::Declared)) => -3,
        Some(RcObservation::Inner(Reading::Level(l))) => i32::from(*l),
    }
}

fn decode(code: &i32) -> Option<RcObservation<Reading>> {
    match *code {
        -1 => None,
        -2 => Some(RcObservation::Refused),
        -3 => Some(RcObservation::Inner(Reading::Declared)),
        l => Some(RcObservation::Inner(Reading::Level(l as u8))),
    }
}

fn describe(a: &Action) -> String {
    match *a {
        Action::Inspect { view, sensor } => format!("inspect view {view} with {sensor:?}"),
        Action::Declare(c) => format!("declare {}", CLASSES[c]),
    }
}

fn belief_text(b: &[f64]) -> String {
    b.iter().zip(CLASSES).map(|(p, c)| format!("{c} {p:.2}")).collect::<Vec<_>>().join(", ")
}

/// Paired evaluation: each policy's return per episode on the same seeds as the greedy rule's.
fn paired<P: Policy<Rc> + Clone + Send + Sync>(
    rc: &Rc,
    name: &'static str,
    policy: &P,
    greedy: &[f64],
    settings: &EvalPlan,
) -> Result<Row, TutorialError> {
    let outcomes = simulate_many(rc, policy, settings, |_, o| (o.discounted_return, o.final_state.is_depleted()))?;
    let returns: Vec<f64> = outcomes.iter().map(|o| o.0).collect();
    let diffs: Vec<f64> = returns.iter().zip(greedy).map(|(a, b)| a - b).collect();
    let (mean, _, ci95) = mean_ci95(&returns);
    let (diff, _, diff_ci95) = mean_ci95(&diffs);
    let depleted = outcomes.iter().filter(|o| o.1).count() as f64 / outcomes.len() as f64;
    Ok(Row { name, mean, ci95, diff, diff_ci95, depleted })
}

/// The whole tutorial at `size`: builds, checks, solves, runs, evaluates, saves, reloads, exports, and
/// prints as it goes.
///
/// # Errors
/// The first error of any step, wrapped in [`TutorialError`].
pub fn run(size: Size) -> Result<Report, TutorialError> {
    let plan = size.plan();
    // The view circle: a 2 km target range, a 234 m acquisition straight, an 800 m turning radius.
    let scene = Scene::new(2000.0, 234.0, 800.0, 20_000.0, VIEWS)?;
    let inner = Inspection::new(&scene)?;
    println!("## Flight distances between viewpoints (m)\n");
    println!("| from \\ to | {} |", (0..VIEWS).map(|j| j.to_string()).collect::<Vec<_>>().join(" | "));
    println!("|---|{}", "---|".repeat(VIEWS));
    for i in 0..VIEWS {
        let row: Vec<String> = (0..VIEWS).map(|j| format!("{:.0}", inner.flight(i, j))).collect();
        println!("| {i} | {} |", row.join(" | "));
    }

    // Step 3: does the sampler agree with the likelihoods? (Before solving: a solver plans on the one
    // and is evaluated on the other.)
    let states = reachable_states(&inner, 200, 6, 64, 1)?;
    let check = check_mixed(&inner, &states, &CheckParams { samples: 1000, ..CheckParams::default() })?;
    println!("\n## Consistency\n\n{check}");
    if !check.is_consistent() {
        return Err(TutorialError::Inconsistent(check.to_string()));
    }

    let rc = budgeted(inner, &plan)?;
    println!(
        "## Budgets\n\nflight {:.0} m, readings {} units (camera 1, thermal 2), r_p = {}\n",
        rc.resources()[0].budget(),
        rc.resources()[1].budget(),
        rc.penalty()
    );

    // Step 4: solve, from the blind graph and from the greedy base.
    let horizon = 2 * plan.units as usize + 2;
    let solver =
        SolverParams::new().iterations(plan.iterations).particles(plan.particles).horizon(horizon).seed(7).check()?;
    let blind = solver.solve_mixed(&rc, |_| 1.0)?;
    let planning = WithBase::new(rc.clone(), Greedy, horizon);
    let based = solver.solve_mixed(&planning, |_| 1.0)?;
    let solves = vec![
        SolveRow {
            name: "blind graph",
            lower: blind.lower_bound,
            upper: blind.upper_bound,
            nodes: blind.graph.len(),
            iterations: blind.iterations,
            seconds: blind.elapsed_s,
        },
        SolveRow {
            name: "from greedy base",
            lower: based.lower_bound,
            upper: based.upper_bound,
            nodes: based.graph.len(),
            iterations: based.iterations,
            seconds: based.elapsed_s,
        },
    ];
    println!("## Solves\n\n| start | L(b0) | U(b0) | nodes | trials | s |\n|---|---|---|---|---|---|");
    for s in &solves {
        println!(
            "| {} | {:.3} | {:.3} | {} | {} | {:.1} |",
            s.name, s.lower, s.upper, s.nodes, s.iterations, s.seconds
        );
    }

    // Step 5: one episode, step by step, with the policy from the base.
    let policy = BaseController::new(&planning, &based);
    let mut episode = Vec::new();
    {
        let mut rng = pomdp_core::rng::stream(11, 0);
        let mut state = rc.initial_state(&mut rng);
        let mut acting = policy.clone();
        acting.reset(&rc, rc.initial_observation(&state).as_ref(), &mut rng)?;
        let mut belief = MixedBelief::initial(&rc, rc.initial_observation(&state).as_ref())?;
        episode.push(format!("true class: {}; belief {}", CLASSES[state.inner().class], belief_text(belief.hidden())));
        for t in 0..horizon {
            if rc.is_terminal(&state) {
                break;
            }
            let a = acting.act(&rc, &mut rng);
            let step = rc.step(&state, &a, &mut rng);
            acting.observe(&rc, &a, &step.observation, &mut rng)?;
            belief = belief.update(&rc, &a, &step.observation)?;
            episode.push(format!(
                "t={t}: {} -> {:?}, reward {}; flight left {:.0} m, readings left {}; belief {}",
                describe(&a),
                step.observation,
                step.reward,
                belief.visible.remaining[0],
                belief.visible.remaining[1],
                belief_text(belief.hidden())
            ));
            state = step.next;
        }
    }
    println!("\n## One episode\n");
    episode.iter().for_each(|l| println!("{l}"));

    // Step 6: evaluation, paired on the same episodes as the greedy rule.
    let settings = EvalParams { episodes: plan.episodes, max_steps: horizon, seed: 21 }.check().unwrap();
    let greedy = BeliefPolicy::new(MixedUpdater, |m: &Rc, b: &MixedBelief<BudgetedVisible<Seen>>| {
        Greedy::action(m, &b.visible, b.hidden())
    });
    let greedy_returns: Vec<f64> = simulate_many(&rc, &greedy, &settings, |_, o| o.discounted_return)?;
    let rows = vec![
        paired(&rc, "greedy information gain", &greedy, &greedy_returns, &settings)?,
        paired(&rc, "MCVI, blind start", &blind.controller(), &greedy_returns, &settings)?,
        paired(&rc, "MCVI, from greedy", &policy, &greedy_returns, &settings)?,
    ];
    println!(
        "\n## Evaluation ({} episodes, paired with greedy)\n\n| policy | value | ± 95% | − greedy | ± 95% | depleted |\n|---|---|---|---|---|---|",
        plan.episodes
    );
    for r in &rows {
        println!(
            "| {} | {:.3} | {:.3} | {:+.3} | {:.3} | {:.1}% |",
            r.name,
            r.mean,
            r.ci95,
            r.diff,
            r.diff_ci95,
            100.0 * r.depleted
        );
    }

    // Step 7: save the policy as JSON and reload it.
    let dir = std::env::temp_dir().join(format!("activerec-drone-inspection-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| pomdp_core::Error::Io { path: dir.clone(), message: e.to_string() })?;
    let policy_path = dir.join("policy.json");
    let graph: PolicyGraph<i32> = based.graph.map_observations(encode)?;
    pomdp_core::io::write_atomic(&policy_path, graph.to_json())?;
    let text = std::fs::read_to_string(&policy_path)
        .map_err(|e| pomdp_core::Error::Io { path: policy_path.clone(), message: e.to_string() })?;
    let reloaded_graph = PolicyGraph::<i32>::from_json(&text)?.map_observations(decode)?;
    let reloaded = BaseController::from_graph(Arc::new(reloaded_graph), Greedy, planning.base_action());
    let reload_episodes = 50;
    let mut reload_same_actions = true;
    for e in 0..reload_episodes {
        let (mut a, mut b) = (policy.clone(), reloaded.clone());
        let ta = record_episode(&rc, &mut a, horizon, &mut pomdp_core::rng::stream(31, e))?;
        let tb = record_episode(&rc, &mut b, horizon, &mut pomdp_core::rng::stream(31, e))?;
        let actions =
            |t: &pomdp_core::sim::Trajectory<_, Action, _>| t.steps.iter().map(|s| s.action).collect::<Vec<_>>();
        reload_same_actions &= actions(&ta) == actions(&tb);
    }
    println!(
        "\n## Save and reload\n\n{} ({} nodes): the reloaded policy took the same actions in {} of {} episodes",
        policy_path.display(),
        graph.len(),
        if reload_same_actions { reload_episodes } else { 0 },
        reload_episodes
    );

    // Step 8: export the budgeted model's reachable part to `.pomdp` and read it back.
    let export = export_reachable(&rc, None, &ExportParams { max_states: 200_000 })?;
    let export_path = dir.join("drone_inspection.pomdp");
    export.write(&export_path)?;
    let back = format::read_file(&export_path)?;
    let export_read_back_difference = export.model.max_difference(&back).unwrap_or(f64::INFINITY);
    let (export_states, export_observations) = (back.state_count(), export.observations.len());
    println!(
        "\n## Export\n\n{}: {} states, {} actions, {} observations{}; read back, largest difference {:e}",
        export_path.display(),
        export_states,
        rc.actions().len(),
        export_observations,
        if export.carries_observations() { " (states carry their arrival observation)" } else { "" },
        export_read_back_difference
    );

    Ok(Report {
        checked_pairs: check.pairs,
        findings: check.findings_total,
        solves,
        rows,
        episode,
        reload_same_actions,
        reload_episodes: reload_episodes as usize,
        policy_path,
        export_path,
        export_states,
        export_observations,
        export_read_back_difference,
    })
}

#[allow(dead_code)]
fn main() -> Result<(), TutorialError> {
    let size = if std::env::args().any(|a| a == "--ci") { Size::Ci } else { Size::Full };
    run(size).map(|_| ())
}
