//! Export of a budgeted model's reachable part to `.pomdp`: the file reads back to the same finite
//! model, and a policy run on the budgeted model earns what the same policy earns on the file's model
//! (simulated on the one, computed exactly on the other, within Monte Carlo error).

use pomdp_core::rand::{Rng, RngExt};
use pomdp_core::sim::{EvalParams, evaluate};
use pomdp_core::{Explicit, FiniteModel, Generative, MixedObservable, Policy, Pomdp, Step, format, sample_dense};
use resource_constraints::export::{ExportError, ExportParams, PomdpExport, export_reachable};
use resource_constraints::{Budgeted, FromVisible, NonClassifyReward, RcObservation, Resource};

/// Observation rows p(o | view, class) over three levels.
const ROWS: [[[f64; 3]; 2]; 3] =
    [[[0.6, 0.3, 0.1], [0.3, 0.4, 0.3]], [[0.8, 0.15, 0.05], [0.1, 0.3, 0.6]], [[0.4, 0.4, 0.2], [0.2, 0.2, 0.6]]];

/// A hidden class in {0, 1} seen from three views on a line. Actions 0..3 "look from view j": move to
/// j and read (the reading is taken at the new view, or with `read_first` at the old one before the
/// move), inner reward `look_reward`; actions 3, 4 classify (1 if right). The visible part is the view
/// and whether the episode is over.
#[derive(Debug, Clone)]
struct Views {
    read_first: bool,
    look_reward: f64,
    enumerable: bool,
}

type State = (usize, bool, usize);

impl Pomdp for Views {
    type State = State;
    type Action = usize;
    type Observation = usize;
    fn actions(&self) -> &[usize] {
        &[0, 1, 2, 3, 4]
    }
    fn discount(&self) -> f64 {
        0.95
    }
    fn is_terminal(&self, s: &State) -> bool {
        s.1
    }
}

impl Generative for Views {
    fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> State {
        (0, false, rng.random_range(0..2))
    }
    fn step<R: Rng + ?Sized>(&self, s: &State, a: &usize, rng: &mut R) -> Step<State, usize> {
        if *a >= 3 {
            let reward = if *a - 3 == s.2 { 1.0 } else { 0.0 };
            return Step { next: (s.0, true, s.2), observation: 0, reward, terminal: true };
        }
        let at = if self.read_first { s.0 } else { *a };
        let row = &ROWS[at][s.2];
        let o = sample_dense(row, 1.0, rng);
        Step { next: (*a, false, s.2), observation: o, reward: self.look_reward, terminal: false }
    }
}

impl MixedObservable for Views {
    type Visible = (usize, bool);
    fn hidden_count(&self) -> usize {
        2
    }
    fn visible(&self, s: &State) -> (usize, bool) {
        (s.0, s.1)
    }
    fn hidden(&self, s: &State) -> usize {
        s.2
    }
    fn compose(&self, v: &(usize, bool), h: usize) -> State {
        (v.0, v.1, h)
    }
    fn initial_visible(&self, _: Option<&usize>) -> (usize, bool) {
        (0, false)
    }
    fn initial_hidden(&self, _: &(usize, bool)) -> Vec<f64> {
        vec![0.5, 0.5]
    }
    fn next_visible(&self, v: &(usize, bool), a: &usize, _: &usize) -> (usize, bool) {
        if *a >= 3 { (v.0, true) } else { (*a, false) }
    }
    fn hidden_likelihood(&self, v: &(usize, bool), a: &usize, h: usize, o: &usize) -> f64 {
        if *a >= 3 {
            return if *o == 0 { 1.0 } else { 0.0 };
        }
        let at = if self.read_first { v.0 } else { *a };
        ROWS[at][h].get(*o).copied().unwrap_or(0.0)
    }
    fn observation_distribution(&self, v: &(usize, bool), a: &usize, h: usize, out: &mut Vec<(usize, f64)>) -> bool {
        if !self.enumerable {
            return false;
        }
        out.extend((0..3).map(|o| (o, self.hidden_likelihood(v, a, h, &o))).filter(|e| e.1 > 0.0));
        true
    }
    fn expected_reward(&self, _: &(usize, bool), h: usize, a: &usize) -> Option<f64> {
        Some(if *a >= 3 { f64::from(u8::from(*a - 3 == h)) } else { self.look_reward })
    }
    fn hash_visible<H: std::hash::Hasher>(&self, v: &(usize, bool), state: &mut H) -> bool {
        std::hash::Hash::hash(v, state);
        true
    }
}

type Costs = FromVisible<fn(&Views, &(usize, bool), &usize, &mut Vec<f64>)>;

fn costs(_: &Views, v: &(usize, bool), a: &usize, out: &mut Vec<f64>) {
    if *a >= 3 {
        out.extend([0.0, 0.0]);
    } else {
        out.extend([v.0.abs_diff(*a) as f64 * 0.75, 1.0]);
    }
}

fn budgeted(inner: Views) -> Budgeted<Views, Costs> {
    let resources =
        vec![Resource::continuous("distance", "m", 1.5).unwrap(), Resource::integer("readings", "count", 2).unwrap()];
    Budgeted::new(inner, resources, FromVisible(costs as fn(&Views, &(usize, bool), &usize, &mut Vec<f64>)), -2.0)
        .unwrap()
}

fn views() -> Views {
    Views { read_first: false, look_reward: 0.0, enumerable: true }
}

/// A deterministic policy over the history of observation indices.
type Plan = fn(&[usize]) -> usize;

/// Look from view 1 twice, then classify by the last reading.
fn twice_then_classify(h: &[usize]) -> usize {
    match h.len() {
        0 | 1 => 1,
        _ => 3 + usize::from(h[1] == 2 || (h[1] == 1 && h[0] == 2)),
    }
}

/// Look from view 2, then from view 0 (over the distance budget: refused), then classify.
fn far_then_back(h: &[usize]) -> usize {
    match h.len() {
        0 => 2,
        1 => 0,
        _ => 3,
    }
}

/// Keep looking from view 0 (the readings budget refuses the third look).
fn stubborn(_: &[usize]) -> usize {
    0
}

/// Classify at once.
fn guess(_: &[usize]) -> usize {
    4
}

const PLANS: [(&str, Plan); 4] = [
    ("twice_then_classify", twice_then_classify),
    ("far_then_back", far_then_back),
    ("stubborn", stubborn),
    ("guess", guess),
];

/// A plan run on a model whose observations map to the file's observation indices.
struct Runner<F> {
    plan: Plan,
    index: F,
    history: Vec<usize>,
}

impl<M: Pomdp, F: Fn(&M::Observation) -> usize> Policy<M> for Runner<F> {
    fn reset<R: Rng + ?Sized>(&mut self, _: &M, _: Option<&M::Observation>, _: &mut R) -> pomdp_core::Result<()> {
        self.history.clear();
        Ok(())
    }
    fn act<R: Rng + ?Sized>(&mut self, model: &M, _: &mut R) -> M::Action {
        model.actions()[(self.plan)(&self.history)].clone()
    }
    fn observe<R: Rng + ?Sized>(
        &mut self,
        _: &M,
        _: &M::Action,
        o: &M::Observation,
        _: &mut R,
    ) -> pomdp_core::Result<()> {
        self.history.push((self.index)(o));
        Ok(())
    }
}

impl<F: Clone> Clone for Runner<F> {
    fn clone(&self) -> Self {
        Runner { plan: self.plan, index: self.index.clone(), history: self.history.clone() }
    }
}

/// The exact value of a plan on a finite model: the sum over histories, weights over states.
fn exact_value(m: &FiniteModel, plan: Plan, weights: Vec<f64>, history: &mut Vec<usize>, depth: usize) -> f64 {
    let live: Vec<(usize, f64)> =
        weights.iter().copied().enumerate().filter(|&(s, w)| w > 0.0 && !m.is_terminal(&s)).collect();
    if live.is_empty() || depth == 0 {
        return 0.0;
    }
    let a = plan(history);
    let mut value: f64 = live.iter().map(|&(s, w)| w * m.reward(s, a)).sum();
    for o in 0..m.observation_count() {
        let mut next = vec![0.0; m.state_count()];
        for &(s, w) in &live {
            for &(s2, p) in m.transition(s, a) {
                let q = m.observation(a, s2).iter().find(|e| e.0 == o).map_or(0.0, |e| e.1);
                next[s2] += w * p * q;
            }
        }
        if next.iter().any(|&w| w > 0.0) {
            history.push(o);
            value += m.discount() * exact_value(m, plan, next, history, depth - 1);
            history.pop();
        }
    }
    value
}

fn written_and_read_back(export: &PomdpExport<State, usize>, name: &str) -> FiniteModel {
    let path = std::env::temp_dir().join(format!("rc-export-{name}-{}.pomdp", std::process::id()));
    export.write(&path).unwrap();
    let back = format::read_file(&path).unwrap();
    std::fs::remove_file(&path).unwrap();
    back
}

/// Every plan's simulated value on the budgeted model agrees with its exact value on the exported file.
fn plans_agree(rc: &Budgeted<Views, Costs>, export: &PomdpExport<State, usize>, file: &FiniteModel) {
    for (name, plan) in PLANS {
        let index = |o: &RcObservation<usize>| export.observation_index(o).expect("a reachable observation");
        let runner = Runner { plan, index, history: Vec::new() };
        let sim =
            evaluate(rc, &runner, &EvalParams { episodes: 20_000, max_steps: 20, seed: 5 }.check().unwrap()).unwrap();
        let exact = exact_value(file, plan, file.initial_belief().to_vec(), &mut Vec::new(), 20);
        let se = sim.std_dev / (sim.episodes as f64).sqrt();
        assert!((sim.mean - exact).abs() <= 4.0 * se + 1e-12, "{name}: simulated {} ± {se}, exact {exact}", sim.mean);
        // And the file's own simulation, the same plan on the same seeds, is within error too.
        let file_runner = Runner { plan, index: |o: &usize| *o, history: Vec::new() };
        let on_file =
            evaluate(file, &file_runner, &EvalParams { episodes: 20_000, max_steps: 20, seed: 6 }.check().unwrap())
                .unwrap();
        let se2 = on_file.std_dev / (on_file.episodes as f64).sqrt();
        assert!(
            (on_file.mean - exact).abs() <= 4.0 * se2 + 1e-12,
            "{name}: file {} ± {se2}, exact {exact}",
            on_file.mean
        );
    }
}

#[test]
fn a_budgeted_model_exports_reads_back_and_earns_the_same() {
    let rc = budgeted(views());
    let export = export_reachable(&rc, None, &ExportParams::default()).unwrap();
    assert!(!export.carries_observations());
    assert_eq!(export.states.len(), export.model.state_count());
    // Refusals are in the file: r_p is reachable.
    assert!(export.observations.contains(&RcObservation::Refused));
    let back = written_and_read_back(&export, "compact");
    assert!(export.model.max_difference(&back).unwrap() < 1e-12);
    assert_eq!(back.initial_belief(), export.model.initial_belief());
    plans_agree(&rc, &export, &back);
}

#[test]
fn observations_that_depend_on_the_previous_view_are_carried_in_the_states() {
    let rc = budgeted(Views { read_first: true, ..views() });
    let export = export_reachable(&rc, None, &ExportParams::default()).unwrap();
    assert!(export.carries_observations());
    let compact = export_reachable(&budgeted(views()), None, &ExportParams::default()).unwrap();
    assert!(export.model.state_count() > compact.model.state_count());
    let back = written_and_read_back(&export, "carried");
    plans_agree(&rc, &export, &back);
}

#[test]
fn non_classify_rewards_follow_the_model_rule() {
    for rule in [NonClassifyReward::Zero, NonClassifyReward::Inner] {
        let rc = budgeted(Views { look_reward: -0.1, ..views() }).with_non_classify_reward(rule);
        let export = export_reachable(&rc, None, &ExportParams::default()).unwrap();
        let look = export.model.reward(0, 1);
        assert_eq!(look, if rule == NonClassifyReward::Inner { -0.1 } else { 0.0 }, "{rule:?}");
        let back = written_and_read_back(&export, "rule");
        plans_agree(&rc, &export, &back);
    }
}

#[test]
fn the_state_cap_and_missing_distributions_are_typed_errors() {
    let rc = budgeted(views());
    let err = export_reachable(&rc, None, &ExportParams { max_states: 5 }).unwrap_err();
    assert_eq!(err, ExportError::TooManyStates { cap: 5 });
    assert!(err.to_string().contains("max_states = 5"), "{err}");
    assert!(matches!(
        export_reachable(&rc, None, &ExportParams { max_states: 0 }),
        Err(ExportError::Core(pomdp_core::Error::InvalidSetting { name: "max_states", .. }))
    ));
    let blind = budgeted(Views { enumerable: false, ..views() });
    assert!(matches!(
        export_reachable(&blind, None, &ExportParams::default()),
        Err(ExportError::NotEnumerable { what: "observation_distribution", .. })
    ));
}
