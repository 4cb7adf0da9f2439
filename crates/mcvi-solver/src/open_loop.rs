//! The best open-loop plan a greedy search finds: a fixed sequence of actions, then one action
//! repeated, chosen by simulation on any generative model. As policy-graph nodes it extends MCVI's
//! first graph ([`crate::Solver::solve_from`]) beyond the blind one.
//!
//! **What it is for:** models on which the blind graph (one action repeated) is a poor start and
//! nobody wrote a base rule, such as the cost-penalised recognition model of eq. (4) of Wang et al.
//! There a reading pays only together with others (on ten classes one reading barely moves the
//! most likely class), so the myopic value of a reading is below its cost and a search whose
//! backups see one step beyond the graph stops after a few readings. An open-loop plan is a policy
//! that ignores its observations, which every model admits, so its value is a true lower bound on
//! the optimum; a plan ending in a classify action that labels by the posterior (the model's
//! business, not the plan's) is already a recognition policy.
//!
//! **What it is not for:** models where acting on observations is the whole point from the first
//! step (a plan cannot branch), and models with very many actions (each extension simulates
//! (|A| + |A|^2) x samples short rollouts).
//!
//! # The search
//! With `samples` start states drawn from b0 and common random numbers (sample i's step t always
//! draws from the same stream, whatever the plan), the value of a plan p followed by the tail
//! action repeated is the mean discounted return over the samples. The tail is the action whose
//! blind repetition is worth the most at b0. Each round appends the one action or pair of actions
//! whose plan-plus-tail value is largest, **even when it is below the current plan's**: a reading
//! that pays only with later ones must be taken first. After `max_len` actions (or when every sample
//! has ended) the best prefix seen is the plan. Pairs let a move that is worth nothing by itself be
//! chosen together with the reading it makes possible.
//!
//! The search chooses its actions on one set of `samples` start states and values every prefix on
//! a second, independent set of the same size, so the plan kept and its value are not inflated by
//! the choices (with many candidates per round, the best on the choosing samples is partly the
//! luckiest on them). A candidate must be available wherever the samples of both sets are.
//!
//! ```
//! use mcvi_solver::open_loop::OpenLoopParams;
//! use pomdp_core::FiniteModel;
//! // Two states; action 0 pays 1 in state 1, action 1 moves to state 1 at a cost of 0.1.
//! let t = vec![vec![vec![1.0, 0.0], vec![0.0, 1.0]], vec![vec![0.0, 1.0], vec![0.0, 1.0]]];
//! let o = vec![vec![vec![1.0], vec![1.0]], vec![vec![1.0], vec![1.0]]];
//! let r = vec![vec![0.0, -0.1], vec![1.0, -0.1]];
//! let m = FiniteModel::from_dense(&t, &o, &r, vec![1.0, 0.0], 0.9).unwrap();
//! let plan = OpenLoopParams::new().samples(8).max_len(4).horizon(20).check().unwrap().plan(&m).unwrap();
//! // Move once, then take action 0 forever: -0.1 + 0.9 * 1 / (1 - 0.9), up to the 20-step horizon.
//! assert_eq!((plan.actions.as_slice(), plan.tail), (&[1][..], 0));
//! assert!((plan.value - (-0.1 + (1..20).map(|t| 0.9f64.powi(t)).sum::<f64>())).abs() < 1e-9);
//! ```

use pomdp_core::Generative;
use pomdp_core::rng::{derive_seed, stream};
use rayon::prelude::*;

use crate::graph::{GraphNode, NodeId, PolicyGraph};
use crate::{Error, Result};

/// The settings of the open-loop search ([`OpenLoopParams::check`] validates them).
#[derive(Debug, Clone, PartialEq)]
pub struct OpenLoopParams {
    samples: usize,
    max_len: usize,
    horizon: usize,
    seed: u64,
}

impl Default for OpenLoopParams {
    fn default() -> Self {
        OpenLoopParams { samples: 256, max_len: 32, horizon: 64, seed: 0 }
    }
}

impl OpenLoopParams {
    /// 256 samples, plans of at most 32 actions, rollouts of at most 64 steps, seed 0.
    pub fn new() -> Self {
        Self::default()
    }

    /// The number of start states the values are averaged over.
    pub fn samples(mut self, n: usize) -> Self {
        self.samples = n;
        self
    }

    /// The most actions of the plan (the tail not counted).
    pub fn max_len(mut self, n: usize) -> Self {
        self.max_len = n;
        self
    }

    /// The most steps of a rollout, plan and tail together.
    pub fn horizon(mut self, n: usize) -> Self {
        self.horizon = n;
        self
    }

    /// The seed of the start states and of every step's draws.
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// Validate the settings.
    ///
    /// # Errors
    /// [`Error::InvalidSetting`] naming the setting: `samples` and `horizon` must be at least 1, and
    /// `max_len` below `horizon`.
    pub fn check(self) -> Result<OpenLoop> {
        if self.samples == 0 {
            return Err(Error::InvalidSetting { name: "samples", value: "0".into(), reason: "must be at least 1" });
        }
        if self.horizon == 0 {
            return Err(Error::InvalidSetting { name: "horizon", value: "0".into(), reason: "must be at least 1" });
        }
        if self.max_len >= self.horizon {
            return Err(Error::InvalidSetting {
                name: "max_len",
                value: self.max_len.to_string(),
                reason: "must be below the horizon, which leaves a step for the tail",
            });
        }
        Ok(OpenLoop { p: self })
    }
}

/// The validated open-loop search.
#[derive(Debug, Clone)]
pub struct OpenLoop {
    p: OpenLoopParams,
}

/// A plan: `actions` (indices into the model's actions), then `tail` repeated.
#[derive(Debug, Clone, PartialEq)]
pub struct OpenLoopPlan {
    /// The plan's actions, in order.
    pub actions: Vec<usize>,
    /// The action repeated after them.
    pub tail: usize,
    /// The plan's estimated value at b0 (mean over the held-out samples, which took no part in
    /// choosing the actions).
    pub value: f64,
    /// The held-out value of every prefix of the search's sequence followed by the tail
    /// (`values[k]`: the first k actions), including those past the chosen plan.
    pub values: Vec<f64>,
}

impl OpenLoopPlan {
    /// Add the plan to `graph` as a chain of nodes ending in the tail's blind node, and return the
    /// chain's first node. Every observation follows the default edge. The graph must hold the
    /// blind node of the tail (node `tail` taking action `tail`, as [`PolicyGraph::blind`] makes).
    ///
    /// # Errors
    /// [`Error::InvalidGraph`] when the graph's node `tail` is not the tail's blind node or an
    /// action is out of the graph's range.
    pub fn add_to<O: Clone + Eq + std::hash::Hash>(&self, graph: &mut PolicyGraph<O>) -> Result<NodeId> {
        let blind = (self.tail < graph.len()).then(|| graph.node(self.tail));
        if !blind.is_some_and(|n| n.action == self.tail && n.default == self.tail && n.edges.is_empty()) {
            return Err(Error::InvalidGraph {
                reason: format!("node {} is not the blind node of the plan's tail action {}", self.tail, self.tail),
            });
        }
        let mut next = self.tail;
        for &a in self.actions.iter().rev() {
            next = graph.add_node(GraphNode { action: a, edges: Vec::new(), default: next })?.0;
        }
        Ok(next)
    }
}

impl OpenLoopPlan {
    /// The plan alone as a policy graph for a model of `action_count` actions: node 0 repeats the
    /// tail, nodes 1.. are the plan from its last action to its first (every observation follows
    /// the default edge), and the plan's first action is the start. Unlike [`OpenLoopPlan::add_to`]
    /// on [`PolicyGraph::blind`], it leaves out the blind nodes of the other actions, which every
    /// backup would otherwise simulate on every sample (on a recognition model most of them read
    /// or move to the horizon and never label).
    ///
    /// ```
    /// use mcvi_solver::open_loop::OpenLoopPlan;
    /// use mcvi_solver::PolicyGraph;
    /// let plan = OpenLoopPlan { actions: vec![2, 1], tail: 0, value: 0.0, values: vec![0.0; 3] };
    /// let g: PolicyGraph<u8> = plan.graph(3).unwrap();
    /// assert_eq!(g.len(), 3);
    /// let start = g.default_start();
    /// assert_eq!(g.node(start).action, 2);
    /// assert_eq!(g.node(g.next(start, &7)).action, 1);
    /// ```
    ///
    /// # Errors
    /// [`Error::InvalidGraph`] when an action of the plan is not below `action_count`.
    pub fn graph<O: Clone + Eq + std::hash::Hash + std::fmt::Debug>(
        &self,
        action_count: usize,
    ) -> Result<PolicyGraph<O>> {
        let mut nodes = vec![GraphNode { action: self.tail, edges: Vec::new(), default: 0 }];
        for &a in self.actions.iter().rev() {
            let next = nodes.len() - 1;
            nodes.push(GraphNode { action: a, edges: Vec::new(), default: next });
        }
        let start = nodes.len() - 1;
        PolicyGraph::from_parts(action_count, nodes, Vec::new(), start)
    }
}

/// One sample's rollout so far: its index, state, discounted return, next discount factor and step
/// count.
#[derive(Clone)]
struct Walk<S> {
    index: u64,
    state: S,
    ret: f64,
    weight: f64,
    t: usize,
    done: bool,
}

impl OpenLoop {
    /// Search the plan for `model` from b0.
    ///
    /// # Errors
    /// [`Error::InvalidModel`] for a model without actions or with a discount outside (0, 1].
    pub fn plan<M: Generative + Sync + ?Sized>(&self, model: &M) -> Result<OpenLoopPlan> {
        let na = model.actions().len();
        if na == 0 {
            return Err(Error::InvalidModel { reason: "the model has no action".into() });
        }
        let gamma = model.discount();
        if !(gamma > 0.0 && gamma <= 1.0) {
            return Err(Error::InvalidModel { reason: format!("discount {gamma} is outside (0, 1]") });
        }
        let p = &self.p;
        let draw = |first: usize| -> Vec<Walk<M::State>> {
            (first..first + p.samples)
                .map(|i| {
                    let state = model.initial_state(&mut stream(derive_seed(p.seed, i as u64), 0));
                    let done = model.is_terminal(&state);
                    Walk { index: i as u64, state, ret: 0.0, weight: 1.0, t: 0, done }
                })
                .collect()
        };
        // The search chooses on `walks` and values on `held`, an independent set of the same size:
        // a value taken on the samples that chose the actions is inflated by every choice (on
        // Table 2's penalised model, 400 samples valued a 13-reading plan at 3.77 where 2,000
        // fresh episodes gave 2.54).
        let starts = draw(0);
        let mut held = draw(p.samples);
        // The tail: the action whose blind repetition is worth most at b0 (ties to the lower index).
        let tails: Vec<f64> = (0..na).into_par_iter().map(|a| self.value(model, &starts, &[], a)).collect();
        let tail = argmax(&tails).unwrap_or(0);
        let mut walks = starts;
        let mut sequence = Vec::new();
        let mut values = vec![self.value(model, &held, &[], tail)];
        while sequence.len() < p.max_len && walks.iter().any(|w| !w.done) {
            let room = p.max_len - sequence.len();
            // The tail never enters the plan: a plan with it inside is worth what the plan cut
            // before it is, followed by the tail.
            let others = || (0..na).filter(move |&a| a != tail);
            let candidates: Vec<Vec<usize>> = others()
                .map(|a| vec![a])
                .chain(others().flat_map(|a| others().map(move |b| vec![a, b])).filter(|c| c.len() <= room))
                .collect();
            let scored: Vec<f64> = candidates.par_iter().map(|c| self.value(model, &walks, c, tail)).collect();
            // The best candidate available wherever the held-out samples are too.
            let mut order: Vec<usize> = (0..candidates.len()).filter(|&k| scored[k].is_finite()).collect();
            order.sort_by(|&x, &y| scored[y].total_cmp(&scored[x]).then(x.cmp(&y)));
            let Some(best) = order.into_iter().find(|&k| self.value(model, &held, &candidates[k], tail).is_finite())
            else {
                break;
            };
            for &a in &candidates[best] {
                for w in walks.iter_mut().chain(held.iter_mut()) {
                    self.advance(model, w, a);
                }
                sequence.push(a);
                values.push(self.value(model, &held, &[], tail));
            }
        }
        let k = argmax(&values).unwrap_or(0);
        sequence.truncate(k);
        Ok(OpenLoopPlan { actions: sequence, tail, value: values[k], values })
    }

    /// The mean over the samples of their return so far, then `plan`, then `tail` repeated to the
    /// horizon; minus infinity when an action of `plan` is unavailable where a sample is when it
    /// is taken.
    fn value<M: Generative + ?Sized>(&self, model: &M, walks: &[Walk<M::State>], plan: &[usize], tail: usize) -> f64 {
        let actions = model.actions();
        let mut total = 0.0;
        for w in walks {
            let mut w = w.clone();
            for &a in plan {
                if !w.done && !model.is_available(&w.state, &actions[a]) {
                    return f64::NEG_INFINITY;
                }
                self.advance(model, &mut w, a);
            }
            while !w.done {
                self.advance(model, &mut w, tail);
            }
            total += w.ret;
        }
        total / walks.len() as f64
    }

    /// Take action `a` in walk `w` (nothing once it has ended), drawing from the walk's stream for
    /// its step number, and end it at a terminal state or at the horizon.
    fn advance<M: Generative + ?Sized>(&self, model: &M, w: &mut Walk<M::State>, a: usize) {
        if w.done {
            return;
        }
        // Common random numbers: sample i's step t draws from stream t + 1 of its seed (stream 0
        // drew its start state), whatever the plan before it.
        let mut rng = stream(derive_seed(self.p.seed, w.index), w.t as u64 + 1);
        let step = model.step(&w.state, &model.actions()[a], &mut rng);
        w.ret += w.weight * step.reward;
        w.weight *= model.discount();
        w.state = step.next;
        w.t += 1;
        w.done = step.terminal || w.t >= self.p.horizon;
    }
}

fn argmax(values: &[f64]) -> Option<usize> {
    let mut best: Option<usize> = None;
    for (k, &v) in values.iter().enumerate() {
        if best.is_none_or(|b| v > values[b]) {
            best = Some(k);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use pomdp_core::FiniteModel;

    /// States 0..=3 in a row; action 0 ("cash") pays 1 in state 3 and stays, action 1 ("advance")
    /// moves one state on at a cost of 0.1.
    fn chain() -> FiniteModel {
        let stay: Vec<Vec<f64>> = (0..4).map(|s| (0..4).map(|x| f64::from(u8::from(x == s))).collect()).collect();
        let on: Vec<Vec<f64>> =
            (0..4).map(|s| (0..4).map(|x| f64::from(u8::from(x == (s + 1).min(3)))).collect()).collect();
        let o = vec![vec![vec![1.0]; 4]; 2];
        let r: Vec<Vec<f64>> = (0..4).map(|s| vec![if s == 3 { 1.0 } else { 0.0 }, -0.1]).collect();
        FiniteModel::from_dense(&[stay, on], &o, &r, vec![1.0, 0.0, 0.0, 0.0], 0.5).unwrap()
    }

    #[test]
    fn bad_settings_are_named() {
        let name = |p: OpenLoopParams| match p.check().unwrap_err() {
            Error::InvalidSetting { name, .. } => name,
            e => panic!("{e}"),
        };
        assert_eq!(name(OpenLoopParams::new().samples(0)), "samples");
        assert_eq!(name(OpenLoopParams::new().horizon(0)), "horizon");
        assert_eq!(name(OpenLoopParams::new().max_len(8).horizon(8)), "max_len");
        assert!(OpenLoopParams::new().max_len(7).horizon(8).check().is_ok());
    }

    #[test]
    fn the_search_goes_through_a_loss_to_a_later_gain() {
        // One step costs 0.1 and earns nothing, two cost 0.15 and still earn nothing; only the
        // third reaches the paying state, so the greedy round must take a step below the tail's 0.
        let plan = OpenLoopParams::new().samples(1).max_len(6).horizon(30).check().unwrap().plan(&chain()).unwrap();
        assert_eq!((plan.actions.as_slice(), plan.tail), (&[1, 1, 1][..], 0));
        let cash: f64 = (3..30).map(|t| 0.5f64.powi(t)).sum();
        assert!((plan.value - (-0.175 + cash)).abs() < 1e-12, "{}", plan.value);
        assert!(plan.values[1] < plan.values[0], "{:?}", plan.values);
        // As graph nodes: a chain of three "advance" nodes into the blind "cash" node.
        let mut g: PolicyGraph<usize> = PolicyGraph::blind(2).unwrap();
        let head = plan.add_to(&mut g).unwrap();
        let mut node = head;
        let mut taken = Vec::new();
        while node != 0 {
            taken.push(g.node(node).action);
            node = g.next(node, &0);
        }
        assert_eq!(taken, vec![1, 1, 1]);
        assert!((g.simulate(&chain(), head, &0, 30, &mut stream(0, 0)) - plan.value).abs() < 1e-12);
    }

    #[test]
    fn a_graph_without_the_tails_blind_node_is_refused() {
        let plan = OpenLoopPlan { actions: vec![1], tail: 0, value: 0.0, values: vec![0.0, 0.0] };
        let mut g: PolicyGraph<usize> =
            PolicyGraph::from_parts(2, vec![GraphNode { action: 1, edges: vec![], default: 0 }], vec![], 0).unwrap();
        let e = plan.add_to(&mut g).unwrap_err().to_string();
        assert!(e.contains("node 0 is not the blind node"), "{e}");
    }

    #[test]
    fn a_first_graph_for_another_model_is_refused() {
        let m = chain();
        let solver = crate::SolverParams::new().iterations(1).check().unwrap();
        let g: PolicyGraph<usize> = PolicyGraph::blind(3).unwrap();
        let e = solver.solve_from(&m, crate::ExplicitBackend::new(&m).unwrap(), g).unwrap_err().to_string();
        assert!(e.contains("the first graph is for 3 actions, the model has 2"), "{e}");
    }

    #[test]
    fn mcvi_from_the_plan_starts_at_the_plans_value() {
        let m = chain();
        let plan = OpenLoopParams::new().samples(1).max_len(6).horizon(30).check().unwrap().plan(&m).unwrap();
        let solver = crate::SolverParams::new().iterations(1).horizon(30).check().unwrap();
        let from_plan =
            solver.solve_from(&m, crate::ExplicitBackend::new(&m).unwrap(), plan.graph(2).unwrap()).unwrap();
        assert!(from_plan.lower_bound >= plan.value - 1e-9, "{} < {}", from_plan.lower_bound, plan.value);
        // The blind graph's best node (cash forever in state 0) is worth 0.
        let blind = crate::SolverParams::new().iterations(0).horizon(30).check().unwrap().solve_explicit(&m).unwrap();
        assert!(blind.lower_bound < plan.value, "{} against {}", blind.lower_bound, plan.value);
    }

    #[test]
    fn the_plan_is_the_same_for_any_number_of_threads() {
        let model = crate::family::Recognition::new(crate::family::RecognitionSpec::smallest(2)).unwrap();
        let search = OpenLoopParams::new().samples(64).max_len(6).horizon(12).seed(5).check().unwrap();
        let on = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| search.plan(&model).unwrap())
        };
        let one = on(1);
        assert_eq!(one, on(2));
        // No plan is worth less than the tail alone, which the search may always keep.
        assert!(one.value >= one.values[0]);
    }

    /// A class in {0, 1} and a signal (none, 0 or 1); 24 readings set the signal to 1 with
    /// probabilities 1/25 .. 24/25 whatever the class, at a cost of 0.01; "call" (action 24) pays
    /// 1 when the signal names the class and ends in state 6. Every reading is pure noise, so
    /// any plan that reads before calling is worth exactly -0.01 (1 + .. + 0.95^(n-2)) + 0.95^n / 2.
    fn noise(k: usize) -> FiniteModel {
        let n = 7;
        let unit = |x: usize| (0..n).map(|y| f64::from(u8::from(x == y))).collect::<Vec<f64>>();
        let mut t = Vec::new();
        for a in 0..=k {
            let rows = (0..n)
                .map(|s| {
                    if s == 6 || a == k {
                        return unit(6);
                    }
                    let p = (a + 1) as f64 / (k + 1) as f64;
                    let c = s / 3;
                    let mut row = vec![0.0; n];
                    row[c * 3 + 1] = 1.0 - p;
                    row[c * 3 + 2] = p;
                    row
                })
                .collect();
            t.push(rows);
        }
        let o = vec![vec![vec![1.0]; n]; k + 1];
        let r = (0..n)
            .map(|s| {
                let mut row = vec![if s == 6 { 0.0 } else { -0.01 }; k + 1];
                row[k] = f64::from(u8::from(s != 6 && s % 3 == 1 + s / 3));
                row
            })
            .collect::<Vec<_>>();
        let b0 = (0..n).map(|s| if s == 0 || s == 3 { 0.5 } else { 0.0 }).collect();
        FiniteModel::from_dense(&t, &o, &r, b0, 0.95).unwrap()
    }

    #[test]
    fn the_value_is_not_inflated_by_the_search() {
        // Over 20 seeds the mean error of the reported value, in standard errors of one
        // search's mean of 64 samples: +1.5 when the samples that choose also value, +0.6 with the
        // held-out set (what is left is the choice of the best prefix on it).
        let model = noise(24);
        let mut excess = 0.0;
        for seed in 0..20 {
            let search = OpenLoopParams::new().samples(64).max_len(4).horizon(10).seed(seed).check().unwrap();
            let plan = search.plan(&model).unwrap();
            assert_eq!(plan.tail, 24);
            let n = plan.actions.len() as i32;
            let truth = if n == 0 {
                0.0
            } else {
                -0.01 * (0..n - 1).map(|t| 0.95f64.powi(t)).sum::<f64>() + 0.95f64.powi(n) / 2.0
            };
            excess += (plan.value - truth) / (0.5 * 0.95 / 8.0) / 20.0;
        }
        assert!(
            excess.abs() < 1.0,
            "the reported values exceed the true ones by {excess:.2} standard errors on average"
        );
    }
}
