//! The solver: MC-backups over a belief tree searched in the manner of HSVI/SARSOP.
//!
//! # The algorithm (Bai, Hsu, Lee and Ngo, WAFR 2010, with the search of Smith and Simmons' HSVI)
//!
//! The policy graph G starts blind (one node per action, repeating it). Each *trial* descends the
//! belief tree from b0 and backs up on the way back:
//!
//! 1. **Descent.** At belief b of depth t with upper bound U(b) and lower bound L(b), stop when
//!    U(b) - L(b) ≤ ε γ^-t (ε the target gap), at a terminal belief, or at the depth limit. Otherwise
//!    take the action with the largest upper bound
//!    `a* = argmax_a R(b, a) + γ Σ_o p(o | b, a) U(b_ao)` and the observation with the largest weighted
//!    excess gap `o* = argmax_o p(o | b, a*) (U(b_ao*) - L(b_ao*) - ε γ^-(t+1))`, and descend to b_a*o*.
//! 2. **MC-backup** at every belief of the path, from the leaf to the root: for each action a draw
//!    weighted samples (s_i, s'_i, o_i, r_i), s_i ~ b; for each graph node v estimate its value from s'_i
//!    (one simulation of L steps, or an exact α-vector on explicit models); for each observation o choose
//!    the successor
//!
//!    ```text
//!    v_o = argmax_v Σ_{i: o_i = o} w_i α̂_v(s'_i)
//!    Q(b, a) = Σ_i w_i r_i + γ Σ_o Σ_{i: o_i = o} w_i α̂_{v_o}(s'_i)
//!    ```
//!
//!    and add the node (a = argmax Q, edges o -> v_o, default edge to the best node over all samples)
//!    to G, or reuse an identical node; where node values are exact, only when max_a Q(b, a) raises
//!    L(b) by more than ε γ^-t / 10 (always on the first backup of b). L(b) = max(L(b), Q of the node
//!    kept). Then
//!    U(b) = min(U(b), max_a R(b, a) + γ Σ_o p(o | b, a) U(b_ao)).
//! 3. **Root.** b0 is sampled once; the samples are grouped by initial observation, each group gets the
//!    node with the largest summed value (the graph's start node for that observation), and the best
//!    node over all samples becomes the default start. L(b0) is the weighted value of those choices,
//!    U(b0) the weighted upper bounds of the beliefs after each initial observation.
//!
//! **Common random numbers, reuse.** The samples of (belief node k, action a) are drawn once from
//! `stream(seed, (k, a))` and kept; the value of every node v at sample i is simulated with the same
//! stream `stream(seed', (k, a), i)`, so nodes are compared on identical randomness; and since nodes
//! never change, each backup only evaluates the nodes added since the last backup at that belief. The
//! per-observation best sums can then only grow, so L(b) and L(b0) never decrease.
//!
//! **Determinism.** Work is cut by (belief node, action, sample), each with its own stream, and
//! reduced in a fixed order; belief nodes are numbered in creation order. Without a time limit the
//! result depends only on the seed, not on the number of threads.
//!
//! **Discount 1.** Nothing divides by 1 - γ: simulations stop at terminal states or after L steps, the
//! descent stops at depth `max_depth` (L by default), the gap threshold is ε at every depth, and the
//! upper bound is whatever the backend supplies (finite-horizon QMDP on explicit models, a
//! model-supplied bound otherwise).

use std::collections::HashMap;

use pomdp_core::rng::{StreamRng, derive_seed, stream};
use pomdp_core::{Explicit, Generative, MixedObservable};
use rand::RngExt;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::backend::{Backend, ExplicitBackend, MixedBackend, ParticleBackend, Sample, group_by_observation};
use crate::clock::SolveClock;
use crate::controller::GraphController;
use crate::graph::{GraphNode, NodeId, PolicyGraph};
use crate::settings::Solver;
use crate::{Error, Result};

/// One line of the solve trace: the state of the bounds after a trial.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TraceEntry {
    /// Seconds since the solve started, on the solver's clock ([`crate::SolverParams::time_kind`]:
    /// wall time by default, or the process's CPU time).
    pub elapsed_s: f64,
    /// The number of trials completed.
    pub iteration: usize,
    /// L(b0).
    pub lower_bound: f64,
    /// U(b0).
    pub upper_bound: f64,
    /// The number of nodes of the policy graph.
    pub graph_nodes: usize,
    /// The number of beliefs in the tree.
    pub belief_nodes: usize,
}

/// Why the solver stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum StopReason {
    /// The gap at b0 reached the target.
    TargetGap,
    /// The time limit passed.
    TimeLimit,
    /// The iteration limit was reached.
    IterationLimit,
    /// Trials changed nothing: a bound-guided one and then `STALE_TRIALS` (200) exploring ones.
    Converged,
}

/// What a solve returns.
#[derive(Debug, Clone)]
pub struct Solution<O> {
    /// The policy graph.
    pub graph: PolicyGraph<O>,
    /// The lower bound L(b0) (an estimate from the root samples).
    pub lower_bound: f64,
    /// The upper bound U(b0).
    pub upper_bound: f64,
    /// One entry per trial, plus the initial state as iteration 0.
    pub trace: Vec<TraceEntry>,
    /// The number of trials.
    pub iterations: usize,
    /// The wall-clock time of the solve in seconds.
    pub elapsed_s: f64,
    /// Why it stopped.
    pub stop: StopReason,
    /// The simulation length L used.
    pub horizon: usize,
    /// The number of beliefs in the tree.
    pub belief_nodes: usize,
}

impl<O: Clone + Eq + std::hash::Hash> Solution<O> {
    /// A controller executing the graph (it implements [`pomdp_core::Policy`]).
    pub fn controller(&self) -> GraphController<O> {
        GraphController::new(self.graph.clone())
    }
}

struct ActionData<S, O> {
    available: bool,
    /// The action's upper bound fell below the belief's lower bound, which node values known exactly
    /// make final (U only falls, L only rises): it can never be the backup's best action again, so its
    /// samples are dropped and backups skip it. Its children stay for the upper bound's backup.
    pruned: bool,
    /// The action changes neither the state nor the belief and earns nothing: descents skip it.
    noop: bool,
    /// The samples that can still earn something (their s' is not terminal), as (s', weight, sample
    /// index), ordered by observation group: group g owns `points[groups[g - 1].end..groups[g].end]`.
    /// Only what later backups read is kept: a sample's observation is its group, its reward is in
    /// `reward`, and terminal samples are worth 0 to every node.
    points: Box<[Point<S>]>,
    /// The samples grouped by observation, in the order of first appearance.
    groups: Box<[Group<O>]>,
    /// Over all samples.
    default_best: (f64, NodeId),
    /// Σ_i w_i r_i over the samples.
    reward: f64,
    total_weight: f64,
    sim_seed: u64,
    /// R(b, a) and the children (o, p, belief node).
    expected_reward: f64,
    children: Box<[(O, f64, usize)]>,
}

/// A kept sample: (s', weight, the sample's index, which numbers its simulation stream).
type Point<S> = (S, f64, u32);

/// What [`compact`] keeps of one action's samples: the points and the groups.
type Kept<S, O> = (Box<[Point<S>]>, Box<[Group<O>]>);

/// One observation's samples at a belief and action.
struct Group<O> {
    observation: O,
    /// The total weight of the group's samples (terminal ones included).
    weight: f64,
    /// One past the group's last entry in [`ActionData::points`].
    end: usize,
    /// The largest weighted sum of a node's values over the group, and that node.
    best: (f64, NodeId),
}

struct BeliefNode<B, S, O> {
    belief: B,
    depth: u32,
    upper: f64,
    lower: f64,
    backed_up: bool,
    terminal: bool,
    /// Graph nodes 0..evaluated have been evaluated on the samples.
    evaluated: u32,
    /// Empty until the belief is expanded.
    actions: Box<[ActionData<S, O>]>,
}

const NONE: NodeId = usize::MAX;

/// How many sampled trials in a row may change nothing before the solver gives up.
const STALE_TRIALS: usize = 200;

struct Search<'m, M: Generative + ?Sized, B: Backend<M>> {
    model: &'m M,
    backend: B,
    graph: PolicyGraph<M::Observation>,
    tree: Vec<BeliefNode<B::Belief, M::State, M::Observation>>,
    particles: usize,
    horizon: usize,
    max_depth: usize,
    gamma: f64,
    seed: u64,
    // The root.
    root_samples: Vec<(M::State, Option<M::Observation>, f64)>,
    root_groups: Vec<(Option<M::Observation>, Vec<usize>, usize)>,
    root_best: Vec<(f64, NodeId)>,
    root_default: (f64, NodeId),
    root_evaluated: usize,
    changed: bool,
    /// Trials completed (seeds the descent's tie-breaks).
    trials: usize,
    /// The least rise of L(b) at depth 0 for which a backup keeps its node (scaled by γ^-t at depth
    /// t): a tenth of the target gap.
    keep_gain: f64,
    /// Tree nodes by (depth, belief key), for sharing identical beliefs: the first node with a key
    /// here (most keys have one, so no list is allocated for them), any later ones in `shared_more`.
    shared: HashMap<(u32, u64), u32>,
    shared_more: HashMap<(u32, u64), Vec<usize>>,
}

fn better(candidate: f64, best: &(f64, NodeId)) -> bool {
    best.1 == NONE || candidate > best.0
}

/// What a belief node keeps of one action's samples: the non-terminal ones as `(s', weight, index)`
/// ordered by observation group, and the groups (observation, total weight, end) in the order of
/// first appearance. Samples without an observation (already terminal) belong to no group.
fn compact<S, O: Clone + Eq + std::hash::Hash>(samples: Vec<Sample<S, O>>) -> Kept<S, O> {
    let grouped = group_by_observation(&samples);
    let mut slots: Vec<Option<Sample<S, O>>> = samples.into_iter().map(Some).collect();
    let mut points = Vec::with_capacity(grouped.iter().map(|g| g.2.len()).sum());
    let mut groups = Vec::with_capacity(grouped.len());
    for (observation, weight, members) in grouped {
        for i in members {
            if let Some(s) = slots[i].take().filter(|s| !s.terminal) {
                points.push((s.next, s.weight, i as u32));
            }
        }
        groups.push(Group { observation, weight, end: points.len(), best: (f64::NEG_INFINITY, NONE) });
    }
    (points.into_boxed_slice(), groups.into_boxed_slice())
}

impl<'m, M, B> Search<'m, M, B>
where
    M: Generative + Sync + ?Sized,
    B: Backend<M>,
{
    fn new_belief(&self, belief: B::Belief, depth: usize) -> BeliefNode<B::Belief, M::State, M::Observation> {
        let terminal = self.backend.is_terminal(self.model, &belief);
        let upper = if terminal { 0.0 } else { self.backend.upper_bound(self.model, &belief) };
        BeliefNode {
            belief,
            depth: depth as u32,
            upper,
            lower: if terminal { 0.0 } else { f64::NEG_INFINITY },
            backed_up: terminal,
            terminal,
            evaluated: 0,
            actions: Box::default(),
        }
    }

    /// The tree node for a child belief at `depth`: an existing node at that depth with the same
    /// belief (when the backend can tell, see [`Backend::belief_key`]) or a new one. Sharing is safe
    /// because everything a node holds (bounds, samples, backups) depends on its belief and depth
    /// alone, and paths cannot cycle since depth grows along them.
    fn child_node(&mut self, belief: B::Belief, depth: usize) -> usize {
        let key = self.backend.belief_key(self.model, &belief).map(|h| (depth as u32, h));
        if let Some(key) = key {
            let first = self.shared.get(&key).map(|&f| f as usize);
            let more = self.shared_more.get(&key).map_or(&[][..], Vec::as_slice);
            for id in first.into_iter().chain(more.iter().copied()) {
                if self.backend.equal_beliefs(self.model, &self.tree[id].belief, &belief) {
                    return id;
                }
            }
        }
        let node = self.new_belief(belief, depth);
        self.tree.push(node);
        let id = self.tree.len() - 1;
        if let Some(key) = key {
            match (self.shared.entry(key), u32::try_from(id)) {
                (std::collections::hash_map::Entry::Vacant(e), Ok(small)) => {
                    e.insert(small);
                }
                _ => self.shared_more.entry(key).or_default().push(id),
            }
        }
        id
    }

    fn add_graph_node(&mut self, node: GraphNode<M::Observation>) -> Result<NodeId> {
        let (id, new) = self.graph.add_node(node)?;
        if new {
            self.backend.node_added(self.model, &self.graph, id, self.horizon);
            self.changed = true;
        }
        Ok(id)
    }

    /// The samples and children of every action at belief node `k`.
    fn expand(&mut self, k: usize) -> Result<()> {
        let model = self.model;
        let na = model.actions().len();
        let (n, seed) = (self.particles, self.seed);
        let node = &self.tree[k];
        let backend = &self.backend;
        let drawn: Vec<Result<_>> = (0..na)
            .into_par_iter()
            .map(|a| {
                let unit = (k * na + a) as u64;
                let available = backend.is_available(model, &node.belief, a);
                let samples = if available {
                    backend.draw(model, &node.belief, a, n, derive_seed(derive_seed(seed, 1), unit))
                } else {
                    Vec::new()
                };
                let expansion = if available { Some(backend.expand(model, &node.belief, a, &samples)?) } else { None };
                let noop = expansion.as_ref().is_some_and(|e| {
                    e.reward <= 0.0
                        && e.children.len() == 1
                        && (e.children[0].1 - 1.0).abs() < 1e-12
                        && backend.same_belief(model, &node.belief, &e.children[0].2)
                });
                Ok((available, noop, samples, expansion, derive_seed(derive_seed(seed, 2), unit)))
            })
            .collect();
        let depth = node.depth as usize;
        let mut actions = Vec::with_capacity(na);
        for d in drawn {
            let (available, noop, samples, expansion, sim_seed) = d?;
            let reward = samples.iter().map(|s| s.weight * s.reward).sum();
            let total_weight = samples.iter().map(|s| s.weight).sum();
            let (points, groups) = compact(samples);
            let mut data = ActionData {
                available,
                pruned: false,
                noop,
                points,
                groups,
                default_best: (f64::NEG_INFINITY, NONE),
                reward,
                total_weight,
                sim_seed,
                expected_reward: 0.0,
                children: Box::default(),
            };
            if let Some(e) = expansion {
                data.expected_reward = e.reward;
                let mut children = Vec::with_capacity(e.children.len());
                for (o, p, b) in e.children {
                    let c = self.child_node(b, depth + 1);
                    children.push((o, p, c));
                }
                data.children = children.into_boxed_slice();
            }
            actions.push(data);
        }
        self.tree[k].actions = actions.into_boxed_slice();
        self.tree[k].backed_up = true;
        Ok(())
    }

    /// Evaluate the graph nodes added since the last backup at `k` on its samples, in chunks of
    /// nodes so that the table of values stays small on large graphs.
    fn evaluate(&mut self, k: usize) {
        const CHUNK: usize = 256;
        let (from, to) = (self.tree[k].evaluated as usize, self.graph.len());
        let mut start = from;
        while start < to {
            let end = (start + CHUNK).min(to);
            self.evaluate_range(k, start, end);
            start = end;
        }
        self.tree[k].evaluated = to as u32;
    }

    fn evaluate_range(&mut self, k: usize, from: usize, to: usize) {
        if self.backend.exact_node_values() {
            self.evaluate_exact(k, from, to);
            return;
        }
        let (model, graph, backend, horizon) = (self.model, &self.graph, &self.backend, self.horizon);
        let node = &self.tree[k];
        let actions = model.actions();
        let units: Vec<(usize, usize)> = node
            .actions
            .iter()
            .enumerate()
            .filter(|(_, d)| d.available)
            .flat_map(|(a, d)| (0..d.points.len()).map(move |i| (a, i)))
            .collect();
        let values: Vec<Vec<f64>> = units
            .par_iter()
            .map(|&(a, i)| {
                let d = &node.actions[a];
                let (next, _, index) = &d.points[i];
                // With more nodes than actions, ask the model once per action.
                let available: Option<Vec<bool>> =
                    (to - from > actions.len()).then(|| actions.iter().map(|x| model.is_available(next, x)).collect());
                (from..to)
                    .map(|v| {
                        let act = graph.node(v).action;
                        let ok = available.as_ref().map_or_else(|| model.is_available(next, &actions[act]), |x| x[act]);
                        if !ok {
                            f64::NEG_INFINITY
                        } else {
                            let mut rng = stream(d.sim_seed, u64::from(*index));
                            backend.node_value(model, graph, v, next, horizon, &mut rng)
                        }
                    })
                    .collect()
            })
            .collect();
        let node = &mut self.tree[k];
        let mut at = 0;
        for d in node.actions.iter_mut().filter(|d| d.available) {
            let rows = &values[at..at + d.points.len()];
            at += d.points.len();
            for (j, v) in (from..to).enumerate() {
                let mut all = 0.0;
                let mut start = 0;
                for grp in d.groups.iter_mut() {
                    let sum: f64 =
                        d.points[start..grp.end].iter().zip(&rows[start..grp.end]).map(|(p, r)| p.1 * r[j]).sum();
                    start = grp.end;
                    if better(sum, &grp.best) {
                        grp.best = (sum, v);
                    }
                    all += sum;
                }
                if better(all, &d.default_best) {
                    d.default_best = (all, v);
                }
            }
        }
    }

    /// [`Search::evaluate_range`] for backends whose node values depend on (node, state) alone: each
    /// action's group sums are accumulated node by node straight from the values, in the same order as
    /// the general path (so the same sums), without a table of values or a generator per value.
    fn evaluate_exact(&mut self, k: usize, from: usize, to: usize) {
        let (model, graph, backend, horizon) = (self.model, &self.graph, &self.backend, self.horizon);
        let actions = model.actions();
        let na = actions.len();
        self.tree[k].actions.par_iter_mut().filter(|d| d.available && !d.pruned).for_each(|d| {
            let mut rng = stream(d.sim_seed, 0);
            // With more nodes than actions, ask the model once per (sample, action).
            let available: Option<Vec<bool>> = (to - from > na)
                .then(|| d.points.iter().flat_map(|p| actions.iter().map(|x| model.is_available(&p.0, x))).collect());
            for v in from..to {
                let act = graph.node(v).action;
                let mut all = 0.0;
                let mut start = 0;
                for grp in d.groups.iter_mut() {
                    let mut sum = 0.0;
                    for (i, p) in d.points[start..grp.end].iter().enumerate() {
                        let ok = available
                            .as_ref()
                            .map_or_else(|| model.is_available(&p.0, &actions[act]), |x| x[(start + i) * na + act]);
                        let value = if ok {
                            backend.node_value(model, graph, v, &p.0, horizon, &mut rng)
                        } else {
                            f64::NEG_INFINITY
                        };
                        sum += p.1 * value;
                    }
                    start = grp.end;
                    if better(sum, &grp.best) {
                        grp.best = (sum, v);
                    }
                    all += sum;
                }
                if better(all, &d.default_best) {
                    d.default_best = (all, v);
                }
            }
        });
    }

    fn q_upper(&self, k: usize, a: usize) -> f64 {
        let d = &self.tree[k].actions[a];
        d.expected_reward + self.gamma * d.children.iter().map(|&(_, p, c)| p * self.tree[c].upper).sum::<f64>()
    }

    /// The best action's value and node of the MC-backup at belief node `k`, after evaluating the
    /// graph's new nodes there (`None` when no action is available). Expands `k` on first use.
    fn best_node(&mut self, k: usize) -> Result<Option<Backup<M::Observation>>> {
        if self.tree[k].actions.is_empty() {
            self.expand(k)?;
        }
        self.evaluate(k);
        let node = &self.tree[k];
        let mut best: Option<(f64, usize)> = None;
        let mut qs = vec![f64::NEG_INFINITY; node.actions.len()];
        for (a, d) in node.actions.iter().enumerate() {
            if !d.available || d.pruned || d.total_weight <= 0.0 {
                continue;
            }
            let q = (d.reward + self.gamma * d.groups.iter().map(|g| g.best.0).sum::<f64>()) / d.total_weight;
            qs[a] = q;
            if best.is_none_or(|(bq, _)| q > bq) {
                best = Some((q, a));
            }
        }
        let Some((q, a)) = best else { return Ok(None) };
        let d = &node.actions[a];
        let default = d.default_best.1;
        let edges: Vec<(M::Observation, NodeId)> =
            d.groups.iter().filter(|g| g.best.1 != default).map(|g| (g.observation.clone(), g.best.1)).collect();
        Ok(Some(Backup { node: GraphNode { action: a, edges, default }, value: q, q_values: qs }))
    }

    /// The MC-backup at belief node `k` (see the module documentation); expands it on first use.
    fn backup(&mut self, k: usize) -> Result<()> {
        if self.tree[k].terminal {
            return Ok(());
        }
        let first = self.tree[k].actions.is_empty();
        let Some(Backup { node: new_node, value: q, .. }) = self.best_node(k)? else {
            // No action is available: nothing more can be earned here.
            let node = &mut self.tree[k];
            node.lower = 0.0;
            node.upper = 0.0;
            node.terminal = true;
            return Ok(());
        };
        let q_old = if first { f64::NEG_INFINITY } else { self.tree[k].lower };
        // A node is kept only where it raises this belief's lower bound by more than `keep_gain` at
        // this depth (a tenth of the target gap there): one that does not is worth no more here than
        // the node an earlier backup kept, and (the parents' samples at this observation being drawn
        // from this belief) no more to the parents' backups, so it would only grow the graph and every
        // later evaluation of it. L(b) then stays what the graph achieves.
        let depth = self.tree[k].depth;
        let gain = self.keep_gain * self.gamma.powi(-(depth as i32));
        // Only where node values are exact: with simulated values one lucky backup can overrate
        // L(b), and a later node better in expectation would then never be kept, so every node is.
        let exact = self.backend.exact_node_values();
        let rises = q > q_old + 1e-12;
        let keep = !exact || q > q_old + gain.max(1e-12);
        if keep {
            self.add_graph_node(new_node)?;
        }
        if keep && rises {
            self.changed = true;
        }
        // Lower-bound estimates for the children not backed up yet, from this belief's samples: the
        // best node's mean value over the samples that produced the child's observation. A child no
        // sample reached gets a zero gap, so that descents do not pick it.
        let mut hints: Vec<(usize, f64)> = Vec::new();
        let node = &self.tree[k];
        for d in node.actions.iter().filter(|d| d.available && !d.pruned) {
            let by_obs: HashMap<&M::Observation, usize> =
                d.groups.iter().enumerate().map(|(g, x)| (&x.observation, g)).collect();
            for (o, _, c) in &d.children {
                if !self.tree[*c].backed_up {
                    let hint = match by_obs.get(o) {
                        Some(&g) if d.groups[g].weight > 0.0 => d.groups[g].best.0 / d.groups[g].weight,
                        _ => self.tree[*c].upper,
                    };
                    hints.push((*c, hint));
                }
            }
        }
        for (c, h) in hints {
            self.tree[c].lower = h;
        }
        // Leaves take what the backend has learnt about upper bounds since they were made.
        let mut leaves = Vec::new();
        for d in self.tree[k].actions.iter().filter(|d| d.available) {
            leaves
                .extend(d.children.iter().map(|c| c.2).filter(|&c| !self.tree[c].backed_up && !self.tree[c].terminal));
        }
        for c in leaves {
            let u = self.backend.upper_bound(self.model, &self.tree[c].belief);
            if u < self.tree[c].upper {
                self.tree[c].upper = u;
            }
        }
        self.finish_backup(k, if keep { q.max(q_old) } else { q_old });
        Ok(())
    }

    /// The end of a backup at `k` whose lower bound is now `lower`: the upper bound's backup.
    fn finish_backup(&mut self, k: usize, lower: f64) {
        self.tree[k].lower = lower;
        // A no-op (reward at most 0, nothing changes) is worth at most what idling to the end earns,
        // 0, or the best other action taken after it: it adds 0 to the maximum, not its child's bound
        // (which is this belief's own, and would keep the bound where it is forever).
        let u = (0..self.tree[k].actions.len())
            .filter(|&a| self.tree[k].actions[a].available)
            .map(|a| if self.tree[k].actions[a].noop { 0.0 } else { self.q_upper(k, a) })
            .fold(f64::NEG_INFINITY, f64::max);
        if u < self.tree[k].upper - 1e-12 {
            self.tree[k].upper = u;
            self.changed = true;
            self.backend.record_upper(self.model, &self.tree[k].belief, u);
        }
        if self.backend.exact_node_values() {
            let dominated: Vec<usize> = (0..self.tree[k].actions.len())
                .filter(|&a| {
                    let d = &self.tree[k].actions[a];
                    d.available && !d.pruned && self.q_upper(k, a) < lower - 1e-9
                })
                .collect();
            for a in dominated {
                let d = &mut self.tree[k].actions[a];
                d.pruned = true;
                d.points = Box::default();
                d.groups = Box::default();
            }
        }
    }

    /// Evaluate new graph nodes on the root samples and choose the start nodes.
    fn update_root(&mut self) {
        let (model, graph, backend, horizon) = (self.model, &self.graph, &self.backend, self.horizon);
        let (from, to) = (self.root_evaluated, graph.len());
        if from < to {
            let actions = model.actions();
            let seed = derive_seed(self.seed, 4);
            let values: Vec<Vec<f64>> = self
                .root_samples
                .par_iter()
                .enumerate()
                .map(|(i, (s, _, _))| {
                    (from..to)
                        .map(|v| {
                            if model.is_terminal(s) {
                                0.0
                            } else if !model.is_available(s, &actions[graph.node(v).action]) {
                                f64::NEG_INFINITY
                            } else {
                                backend.node_value(model, graph, v, s, horizon, &mut stream(seed, i as u64))
                            }
                        })
                        .collect()
                })
                .collect();
            for (j, v) in (from..to).enumerate() {
                let mut all = 0.0;
                for (g, (_, members, _)) in self.root_groups.iter().enumerate() {
                    let sum: f64 = members.iter().map(|&i| self.root_samples[i].2 * values[i][j]).sum();
                    if better(sum, &self.root_best[g]) {
                        self.root_best[g] = (sum, v);
                    }
                    all += sum;
                }
                if better(all, &self.root_default) {
                    self.root_default = (all, v);
                }
            }
            self.root_evaluated = to;
        }
        let start = self
            .root_groups
            .iter()
            .zip(&self.root_best)
            .filter_map(|((o, _, _), b)| o.clone().map(|o| (o, b.1)))
            .collect();
        self.graph.set_start(start, self.root_default.1);
    }

    fn root_lower(&self) -> f64 {
        self.root_best.iter().map(|b| b.0).sum()
    }

    fn root_upper(&self) -> f64 {
        let total: f64 = self.root_groups.iter().map(|g| self.root_weight(g)).sum();
        self.root_groups.iter().map(|g| self.root_weight(g) * self.tree[g.2].upper).sum::<f64>() / total
    }

    fn root_weight(&self, g: &(Option<M::Observation>, Vec<usize>, usize)) -> f64 {
        g.1.iter().map(|&i| self.root_samples[i].2).sum()
    }

    /// One trial: descend from the root by the bounds, then back up along the path.
    ///
    /// With `explore`, the trial samples instead: the initial observation and every observation by
    /// their probabilities (from the given stream), and it does not stop where the gap looks closed.
    /// The solver explores after a trial that changed nothing, because with few samples a belief's own
    /// backup can overrate it (every observation group of its samples looks pure) and close its gap
    /// falsely, and the bound-guided descent would then repeat the same unproductive path.
    fn trial(
        &mut self,
        epsilon: f64,
        mut explore: Option<StreamRng>,
        deadline: Option<(&SolveClock, std::time::Duration)>,
    ) -> Result<()> {
        let late = || deadline.is_some_and(|(clock, limit)| clock.elapsed() >= limit);
        // The initial observation with the largest weighted gap (or a sampled one).
        let mut pick: Option<(f64, usize)> = None;
        let draw = explore.as_mut().map(|rng| rng.random::<f64>());
        let mut acc = 0.0;
        for (g, grp) in self.root_groups.iter().enumerate() {
            let c = grp.2;
            let w = self.root_weight(grp);
            let score = match draw {
                Some(u) => {
                    acc += w;
                    if pick.is_none() && u < acc { 1.0 } else { 0.0 }
                }
                None => w * (self.tree[c].upper - self.tree[c].lower),
            };
            if pick.is_none_or(|(x, _)| score > x) {
                pick = Some((score, g));
            }
        }
        let Some((_, g)) = pick else { return Ok(()) };
        let mut k = self.root_groups[g].2;
        let mut path = vec![k];
        loop {
            if self.tree[k].terminal || late() {
                break;
            }
            if !self.tree[k].backed_up || self.tree[k].actions.is_empty() {
                self.backup(k)?;
            }
            let depth = self.tree[k].depth as usize;
            if depth + 1 >= self.max_depth {
                break;
            }
            let threshold = epsilon * self.gamma.powi(-(depth as i32));
            if explore.is_none() && self.tree[k].upper - self.tree[k].lower <= threshold {
                break;
            }
            let Some(a) = self.descent_action(k, explore.as_mut()) else { break };
            let next_threshold = threshold / self.gamma;
            let mut best_c: Option<(f64, usize)> = None;
            let draw = explore.as_mut().map(|rng| rng.random::<f64>());
            let mut acc = 0.0;
            for &(_, p, c) in &self.tree[k].actions[a].children {
                let score = match draw {
                    Some(u) => {
                        acc += p;
                        if best_c.is_none_or(|(x, _)| x <= 0.0) && u < acc && !self.tree[c].terminal {
                            1.0
                        } else {
                            0.0
                        }
                    }
                    None => p * (self.tree[c].upper - self.tree[c].lower - next_threshold),
                };
                if best_c.is_none_or(|(x, _)| score > x) {
                    best_c = Some((score, c));
                }
            }
            match best_c {
                Some((excess, c)) if excess > 0.0 => {
                    k = c;
                    path.push(k);
                }
                _ => break,
            }
        }
        for (i, &k) in path.iter().rev().enumerate() {
            // Past the deadline, the leaf's backup still runs (it is what the trial found); the rest
            // of the path waits for the next solve.
            if i > 0 && late() {
                break;
            }
            self.backup(k)?;
        }
        self.update_root();
        self.trials += 1;
        Ok(())
    }

    /// The descent's action at belief node `k`: the largest upper bound Q_U(b, a) over the available
    /// actions that change something; ties (within 1e-9 relative) go to the larger weighted gap of the
    /// children, then to a draw from the seed, never to the smaller index.
    ///
    /// An exploring trial instead draws uniformly among the actions that change something and whose
    /// upper bound is above the belief's lower bound (the only ones that can still improve it): where
    /// the bound cannot tell actions apart (moves that reveal nothing by themselves keep the bound of
    /// the belief they leave), following the largest bound repeats one path.
    fn descent_action(&self, k: usize, explore: Option<&mut StreamRng>) -> Option<usize> {
        let node = &self.tree[k];
        let na = node.actions.len();
        if let Some(rng) = explore {
            let open: Vec<usize> = (0..na)
                .filter(|&a| {
                    let d = &node.actions[a];
                    d.available && !d.noop && !d.children.is_empty() && self.q_upper(k, a) > node.lower + 1e-9
                })
                .collect();
            if !open.is_empty() {
                return Some(open[rng.random_range(0..open.len())]);
            }
        }
        let mut best: Option<(f64, f64, u64, usize)> = None;
        for (a, d) in node.actions.iter().enumerate() {
            if !d.available || d.noop {
                continue;
            }
            let q = self.q_upper(k, a);
            let gap: f64 =
                d.children.iter().map(|&(_, p, c)| p * (self.tree[c].upper - self.tree[c].lower.max(-1e300))).sum();
            let draw = derive_seed(derive_seed(self.seed, 6 + self.trials as u64), (k * na + a) as u64);
            let wins = match best {
                None => true,
                Some((bq, bg, bd, _)) => {
                    let tol = 1e-9 * bq.abs().max(1.0);
                    q > bq + tol || (q >= bq - tol && (gap > bg || (gap == bg && draw > bd)))
                }
            };
            if wins {
                best = Some((q, gap, draw, a));
            }
        }
        best.map(|b| b.3)
    }
}

/// The outcome of one stand-alone MC-backup ([`mc_backup`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Backup<O> {
    /// The node the backup makes: the best action, its observation edges and default edge.
    pub node: GraphNode<O>,
    /// Its estimated value at the belief, max_a Q(b, a).
    pub value: f64,
    /// Q(b, a) per action (-inf for unavailable actions).
    pub q_values: Vec<f64>,
}

/// One MC-backup of `graph` at `belief`, without searching: `particles` samples per action, each
/// graph node simulated for `horizon` steps from every sample (through `backend.node_value`). The
/// graph is not changed. Useful to measure backups and to build graphs by hand.
///
/// ```
/// use mcvi_solver::{ParticleBackend, PolicyGraph, solve::mc_backup};
/// use pomdp_core::{FiniteModel, belief::ParticleBelief};
/// // Two states, "stay" (0) pays 1 in state 1, "switch" (1) flips the state and pays nothing.
/// let t = vec![vec![vec![1.0, 0.0], vec![0.0, 1.0]], vec![vec![0.0, 1.0], vec![1.0, 0.0]]];
/// let o = vec![vec![vec![0.5, 0.5], vec![0.5, 0.5]], vec![vec![0.5, 0.5], vec![0.5, 0.5]]];
/// let r = vec![vec![0.0, 0.0], vec![1.0, 0.0]];
/// let m = FiniteModel::from_dense(&t, &o, &r, vec![0.0, 1.0], 0.5).unwrap();
/// let b = ParticleBelief::uniform(vec![1usize; 10]).unwrap();
/// let g = PolicyGraph::blind(2).unwrap();
/// let out = mc_backup(&m, ParticleBackend::new(|_s: &usize| 2.0), b, &g, 20, 30, 7).unwrap().unwrap();
/// assert_eq!(out.node.action, 0);
/// assert!((out.value - 2.0).abs() < 1e-6);
/// ```
///
/// # Errors
/// The backend's belief-update errors. `Ok(None)` when no action is available at the belief.
pub fn mc_backup<M, B>(
    model: &M,
    backend: B,
    belief: B::Belief,
    graph: &PolicyGraph<M::Observation>,
    particles: usize,
    horizon: usize,
    seed: u64,
) -> Result<Option<Backup<M::Observation>>>
where
    M: Generative + Sync + ?Sized,
    B: Backend<M>,
{
    let mut search = Search {
        model,
        backend,
        graph: graph.clone(),
        tree: Vec::new(),
        particles: particles.max(1),
        horizon: horizon.max(1),
        max_depth: 1,
        gamma: model.discount(),
        seed,
        root_samples: Vec::new(),
        root_groups: Vec::new(),
        root_best: Vec::new(),
        root_default: (f64::NEG_INFINITY, NONE),
        root_evaluated: 0,
        changed: false,
        trials: 0,
        keep_gain: 0.0,
        shared: HashMap::new(),
        shared_more: HashMap::new(),
    };
    let node = search.new_belief(belief, 0);
    search.tree.push(node);
    search.best_node(0)
}

impl Solver {
    /// Solve an explicit model with [`ExplicitBackend`] (exact beliefs, QMDP bound, exact node values).
    ///
    /// ```
    /// use mcvi_solver::SolverParams;
    /// // Tiger: listen (0), open left (1), open right (2); states tiger-left, tiger-right.
    /// let tiger = pomdp_core::models::tiger();
    /// let solution = SolverParams::new().iterations(30).check().unwrap().solve_explicit(&tiger).unwrap();
    /// assert!(solution.lower_bound > 10.0 && solution.lower_bound <= solution.upper_bound + 1e-6);
    /// ```
    ///
    /// # Errors
    /// [`Error::InvalidModel`] for a model without states or actions, or a discount outside (0, 1];
    /// [`Error::ThreadPool`] when the requested pool cannot be built.
    pub fn solve_explicit<M: Explicit + Sync>(&self, model: &M) -> Result<Solution<usize>> {
        self.solve_with(model, ExplicitBackend::new(model)?)
    }

    /// Solve a mixed-observability model with [`MixedBackend`] and the state-wise bound `bound`
    /// (a bound on the value of a state whose hidden part is known; see [`MixedBackend`]).
    ///
    /// ```
    /// use mcvi_solver::SolverParams;
    /// use pomdp_core::{Generative, MixedObservable, Pomdp, Step};
    /// use rand::{Rng, RngExt};
    ///
    /// // A hidden coin (the hidden part) and a visible peek budget; peeking shows the coin 80% of the
    /// // time, a right guess pays 10 and ends the episode, running out of peeks ends it with nothing.
    /// struct Coin { actions: Vec<u8> } // 0 = peek, 1 = guess heads, 2 = guess tails
    /// impl Pomdp for Coin {
    ///     type State = (u8, usize); // (peeks left or 255 when done, coin)
    ///     type Action = u8;
    ///     type Observation = usize;
    ///     fn actions(&self) -> &[u8] { &self.actions }
    ///     fn discount(&self) -> f64 { 1.0 }
    ///     fn is_terminal(&self, s: &(u8, usize)) -> bool { s.0 == 255 }
    /// }
    /// impl Generative for Coin {
    ///     fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> (u8, usize) { (3, rng.random_range(0..2)) }
    ///     fn step<R: Rng + ?Sized>(&self, s: &(u8, usize), a: &u8, rng: &mut R) -> Step<(u8, usize), usize> {
    ///         match (*a, s.0) {
    ///             (0, 0) => Step { next: (255, s.1), observation: 0, reward: 0.0, terminal: true },
    ///             (0, n) => {
    ///                 let o = if rng.random_bool(0.8) { s.1 } else { 1 - s.1 };
    ///                 Step { next: (n - 1, s.1), observation: o, reward: 0.0, terminal: false }
    ///             }
    ///             (g, _) => Step { next: (255, s.1), observation: 0, reward: if g as usize - 1 == s.1 { 10.0 } else { 0.0 }, terminal: true },
    ///         }
    ///     }
    /// }
    /// impl MixedObservable for Coin {
    ///     type Visible = u8;
    ///     fn hidden_count(&self) -> usize { 2 }
    ///     fn visible(&self, s: &(u8, usize)) -> u8 { s.0 }
    ///     fn hidden(&self, s: &(u8, usize)) -> usize { s.1 }
    ///     fn compose(&self, v: &u8, h: usize) -> (u8, usize) { (*v, h) }
    ///     fn initial_visible(&self, _o: Option<&usize>) -> u8 { 3 }
    ///     fn initial_hidden(&self, _v: &u8) -> Vec<f64> { vec![0.5, 0.5] }
    ///     fn next_visible(&self, v: &u8, a: &u8, _o: &usize) -> u8 { if *a == 0 && *v > 0 { v - 1 } else { 255 } }
    ///     fn hidden_likelihood(&self, v: &u8, a: &u8, h: usize, o: &usize) -> f64 {
    ///         if *a == 0 && *v > 0 { if *o == h { 0.8 } else { 0.2 } } else if *o == 0 { 1.0 } else { 0.0 }
    ///     }
    /// }
    ///
    /// let coin = Coin { actions: vec![0, 1, 2] };
    /// let solver = SolverParams::new().iterations(20).particles(50).horizon(6).check().unwrap();
    /// let s = solver.solve_mixed(&coin, |_state: &(u8, usize)| 10.0).unwrap();
    /// // Guessing blind earns 5; peeking once, 8; a majority of three peeks, 8.96.
    /// assert!(s.lower_bound > 8.0, "{}", s.lower_bound);
    /// ```
    ///
    /// # Errors
    /// As [`Solver::solve_with`].
    pub fn solve_mixed<M, F>(&self, model: &M, bound: F) -> Result<Solution<M::Observation>>
    where
        M: MixedObservable + Sync + ?Sized,
        M::Visible: 'static,
        F: Fn(&M::State) -> f64 + Sync + Send,
    {
        self.solve_with(model, MixedBackend::new(bound))
    }

    /// Solve any generative model with [`ParticleBackend`] and the state-wise bound `bound`.
    ///
    /// ```
    /// use mcvi_solver::SolverParams;
    /// use pomdp_core::FiniteModel;
    /// // One state; action 1 pays 1 per step, action 0 nothing; discount 1/2, so the optimum is 2.
    /// let m = FiniteModel::from_dense(&[vec![vec![1.0]], vec![vec![1.0]]], &[vec![vec![1.0]], vec![vec![1.0]]],
    ///     &[vec![0.0, 1.0]], vec![1.0], 0.5).unwrap();
    /// let s = SolverParams::new().iterations(5).horizon(30).check().unwrap().solve_generative(&m, |_s: &usize| 2.0).unwrap();
    /// assert!((s.lower_bound - 2.0).abs() < 1e-6);
    /// ```
    ///
    /// # Errors
    /// As [`Solver::solve_with`].
    pub fn solve_generative<M, F>(&self, model: &M, bound: F) -> Result<Solution<M::Observation>>
    where
        M: Generative + Sync + ?Sized,
        F: Fn(&M::State) -> f64 + Sync + Send,
    {
        self.solve_with(model, ParticleBackend::new(bound))
    }

    /// Solve with any backend.
    ///
    /// ```
    /// use mcvi_solver::{ExplicitBackend, SolverParams};
    /// use pomdp_core::FiniteModel;
    /// let m = FiniteModel::from_dense(&[vec![vec![1.0]]], &[vec![vec![1.0]]], &[vec![1.0]], vec![1.0], 0.5).unwrap();
    /// // Node values by simulation instead of exact α-vectors.
    /// let backend = ExplicitBackend::new(&m).unwrap().simulated();
    /// let s = SolverParams::new().iterations(2).check().unwrap().solve_with(&m, backend).unwrap();
    /// assert!((s.lower_bound - 2.0).abs() < 0.01);
    /// ```
    ///
    /// # Errors
    /// [`Error::InvalidModel`] for a model without actions or with a discount outside (0, 1];
    /// [`Error::ThreadPool`]; errors of the backend's belief updates.
    pub fn solve_with<M, B>(&self, model: &M, backend: B) -> Result<Solution<M::Observation>>
    where
        M: Generative + Sync + ?Sized,
        B: Backend<M> + Send,
    {
        self.solve_with_progress(model, backend, |_| {})
    }

    /// Solve with any backend, calling `progress` after every trial.
    ///
    /// ```
    /// use mcvi_solver::{ExplicitBackend, SolverParams};
    /// use pomdp_core::FiniteModel;
    /// let m = FiniteModel::from_dense(&[vec![vec![1.0]]], &[vec![vec![1.0]]], &[vec![1.0]], vec![1.0], 0.5).unwrap();
    /// let mut seen = 0;
    /// let s = SolverParams::new().iterations(3).check().unwrap()
    ///     .solve_with_progress(&m, ExplicitBackend::new(&m).unwrap(), |_entry| seen += 1).unwrap();
    /// assert_eq!(seen, s.iterations);
    /// assert!((s.lower_bound - 2.0).abs() < 0.01); // L-step truncation of 1 + 1/2 + 1/4 + ...
    /// ```
    ///
    /// # Errors
    /// As [`Solver::solve_with`].
    pub fn solve_with_progress<M, B, P>(&self, model: &M, backend: B, progress: P) -> Result<Solution<M::Observation>>
    where
        M: Generative + Sync + ?Sized,
        B: Backend<M> + Send,
        P: FnMut(&TraceEntry) + Send,
    {
        let graph = PolicyGraph::blind(model.actions().len())?;
        self.solve_from_with_progress(model, backend, graph, progress)
    }

    /// Solve from a first graph of the caller's instead of the blind one: MCVI's backups may point
    /// at any of its nodes from the start, so L(b0) starts at the value of its best node. Extend
    /// [`PolicyGraph::blind`] with the nodes of a known policy, for example an open-loop plan
    /// ([`crate::open_loop::OpenLoopPlan::add_to`]).
    ///
    /// ```
    /// use mcvi_solver::{ExplicitBackend, GraphNode, PolicyGraph, SolverParams};
    /// use pomdp_core::FiniteModel;
    /// // Action 0 pays 1 in state 1; action 1 moves to state 1 at a cost of 0.1.
    /// let t = vec![vec![vec![1.0, 0.0], vec![0.0, 1.0]], vec![vec![0.0, 1.0], vec![0.0, 1.0]]];
    /// let o = vec![vec![vec![1.0], vec![1.0]], vec![vec![1.0], vec![1.0]]];
    /// let r = vec![vec![0.0, -0.1], vec![1.0, -0.1]];
    /// let m = FiniteModel::from_dense(&t, &o, &r, vec![1.0, 0.0], 0.5).unwrap();
    /// let mut graph = PolicyGraph::blind(2).unwrap();
    /// graph.add_node(GraphNode { action: 1, edges: vec![], default: 0 }).unwrap();
    /// let solver = SolverParams::new().iterations(0).check().unwrap();
    /// let s = solver.solve_from(&m, ExplicitBackend::new(&m).unwrap(), graph).unwrap();
    /// // With no trial, L(b0) is the new node's value: -0.1 + 0.5 * 1 / (1 - 0.5).
    /// assert!((s.lower_bound - 0.9).abs() < 0.01);
    /// ```
    ///
    /// # Errors
    /// As [`Solver::solve_with`]; [`Error::InvalidGraph`] when the graph's action count is not the
    /// model's.
    pub fn solve_from<M, B>(
        &self,
        model: &M,
        backend: B,
        graph: PolicyGraph<M::Observation>,
    ) -> Result<Solution<M::Observation>>
    where
        M: Generative + Sync + ?Sized,
        B: Backend<M> + Send,
    {
        self.solve_from_with_progress(model, backend, graph, |_| {})
    }

    /// [`Solver::solve_from`], calling `progress` after every trial.
    ///
    /// # Errors
    /// As [`Solver::solve_from`].
    pub fn solve_from_with_progress<M, B, P>(
        &self,
        model: &M,
        backend: B,
        graph: PolicyGraph<M::Observation>,
        progress: P,
    ) -> Result<Solution<M::Observation>>
    where
        M: Generative + Sync + ?Sized,
        B: Backend<M> + Send,
        P: FnMut(&TraceEntry) + Send,
    {
        if graph.action_count() != model.actions().len() {
            return Err(Error::InvalidGraph {
                reason: format!(
                    "the first graph is for {} actions, the model has {}",
                    graph.action_count(),
                    model.actions().len()
                ),
            });
        }
        match self.params().threads {
            Some(n) => {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(n)
                    .build()
                    .map_err(|e| Error::ThreadPool { message: e.to_string() })?;
                pool.install(|| self.run(model, backend, graph, progress))
            }
            None => self.run(model, backend, graph, progress),
        }
    }

    fn run<M, B, P>(
        &self,
        model: &M,
        mut backend: B,
        graph: PolicyGraph<M::Observation>,
        mut progress: P,
    ) -> Result<Solution<M::Observation>>
    where
        M: Generative + Sync + ?Sized,
        B: Backend<M>,
        P: FnMut(&TraceEntry),
    {
        let clock = SolveClock::start(self.params().time_kind);
        let p = self.params();
        let gamma = model.discount();
        if !(gamma > 0.0 && gamma <= 1.0) {
            return Err(Error::InvalidModel { reason: format!("discount {gamma} is outside (0, 1]") });
        }
        let horizon = p.horizon.unwrap_or_else(|| backend.default_horizon(model)).max(1);
        for v in 0..graph.len() {
            backend.node_added(model, &graph, v, horizon);
        }
        let root_samples = backend.root_samples(model, p.root_samples, derive_seed(p.seed, 3));
        let roots = backend.root(model, &root_samples)?;
        let mut search = Search {
            model,
            backend,
            graph,
            tree: Vec::new(),
            particles: p.particles,
            horizon,
            max_depth: p.max_depth.unwrap_or(horizon).max(1),
            gamma,
            seed: p.seed,
            root_samples,
            root_groups: Vec::new(),
            root_best: Vec::new(),
            root_default: (f64::NEG_INFINITY, NONE),
            root_evaluated: 0,
            changed: false,
            trials: 0,
            keep_gain: 0.1 * p.target_gap,
            shared: HashMap::new(),
            shared_more: HashMap::new(),
        };
        for r in roots {
            let members: Vec<usize> =
                search.root_samples.iter().enumerate().filter(|(_, s)| s.1 == r.observation).map(|(i, _)| i).collect();
            let node = search.new_belief(r.belief, 0);
            search.tree.push(node);
            search.root_groups.push((r.observation, members, search.tree.len() - 1));
        }
        search.root_best = vec![(f64::NEG_INFINITY, NONE); search.root_groups.len()];
        search.update_root();
        // Each root belief gets a first lower bound from the root samples.
        for g in 0..search.root_groups.len() {
            let w = search.root_weight(&search.root_groups[g]);
            let c = search.root_groups[g].2;
            if !search.tree[c].terminal && w > 0.0 {
                search.tree[c].lower = search.root_best[g].0 / w;
            }
        }
        let entry = |s: &Search<'_, M, B>, iteration: usize| TraceEntry {
            elapsed_s: clock.elapsed().as_secs_f64(),
            iteration,
            lower_bound: s.root_lower(),
            upper_bound: s.root_upper(),
            graph_nodes: s.graph.len(),
            belief_nodes: s.tree.len(),
        };
        let mut trace = vec![entry(&search, 0)];
        let mut iteration = 0;
        let mut stale = 0;
        let stop = loop {
            let last = trace[trace.len() - 1];
            if last.upper_bound - last.lower_bound <= p.target_gap {
                break StopReason::TargetGap;
            }
            if p.iterations.is_some_and(|k| iteration >= k) {
                break StopReason::IterationLimit;
            }
            if p.time_limit.is_some_and(|t| clock.elapsed() >= t) {
                break StopReason::TimeLimit;
            }
            search.changed = false;
            let explore = (stale > 0).then(|| stream(derive_seed(p.seed, 5), iteration as u64));
            search.trial(p.target_gap, explore, p.time_limit.map(|t| (&clock, t)))?;
            iteration += 1;
            let e = entry(&search, iteration);
            trace.push(e);
            progress(&e);
            if search.changed {
                stale = 0;
            } else {
                stale += 1;
                if stale > STALE_TRIALS {
                    break StopReason::Converged;
                }
            }
        };
        let last = trace[trace.len() - 1];
        Ok(Solution {
            lower_bound: last.lower_bound,
            upper_bound: last.upper_bound,
            iterations: iteration,
            elapsed_s: clock.wall().as_secs_f64(),
            stop,
            horizon,
            belief_nodes: search.tree.len(),
            trace,
            graph: search.graph,
        })
    }
}
