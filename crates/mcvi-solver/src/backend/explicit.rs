//! The backend for explicit finite models.

use pomdp_core::belief::SparseBelief;
use pomdp_core::rng::{StreamRng, stream};
use pomdp_core::{Explicit, Generative};

use super::{Backend, Expansion, RootBelief, RootSamples, Sample, step_sample};
use crate::graph::{NodeId, PolicyGraph};
use crate::{Error, Result};

/// The backend for explicit finite models: exact sparse beliefs, the QMDP upper bound, and (by default)
/// exact α-vectors for the graph's nodes.
///
/// **Beliefs** are [`SparseBelief`]s: the states with positive probability only, so a belief costs
/// memory and update time in proportion to its support, not to |S| (a recognition model of 25 000
/// states whose beliefs range over a few dozen classes keeps beliefs of a few dozen entries).
///
/// **Upper bound.** QMDP: U(b) = max_a Σ_s b(s) Q(s, a) with Q the fixed point of
/// Q(s, a) = R(s, a) + γ Σ_s' T(s, a, s') max_a' Q(s', a') (value iteration to a residual below 1e-9,
/// at least L sweeps). For γ = 1 it is the finite-horizon value after L sweeps from zero, a bound on
/// every L-step value, which is what graph simulations compute.
///
/// **Node values.** A node v with action a and successors next(v, o) has
/// α_v(s) = R(s, a) + γ Σ_s' T(s, a, s') Σ_o O(a, s', o) α_next(v,o)(s'), computed once when the node is
/// added (its successors are older); a blind node (a repeated forever) iterates that recursion L times.
/// Backups then look values up instead of simulating, and when a belief's support is small the backup
/// enumerates every (s, s', o) with its probability instead of sampling.
///
/// **Sawtooth.** Upper bounds found by tree backups are kept as points (b_i, v_i) and generalise to
/// other beliefs by the sawtooth interpolation of HSVI (Hauskrecht 2000; Smith and Simmons 2005): with
/// corner values V(s) = max_a Q(s, a) and V(b) = Σ_s b(s) V(s),
///
/// ```text
/// U(b) = min( QMDP(b), min_i V(b) + φ_i(b) (v_i - V(b_i)) ),   φ_i(b) = min_{s: b_i(s) > 0} b(s) / b_i(s)
/// ```
///
/// which stays a bound because the true value is convex in b.
///
/// ```
/// use mcvi_solver::ExplicitBackend;
/// use pomdp_core::FiniteModel;
/// let m = FiniteModel::from_dense(&[vec![vec![1.0]]], &[vec![vec![1.0]]], &[vec![1.0]], vec![1.0], 0.5).unwrap();
/// let b = ExplicitBackend::new(&m).unwrap();
/// assert!((b.q_value(0, 0) - 2.0).abs() < 1e-6);
/// ```
#[derive(Debug, Clone)]
pub struct ExplicitBackend {
    q: Vec<f64>,
    n_actions: usize,
    horizon: usize,
    exact_values: bool,
    alphas: Vec<Vec<f64>>,
    corner: Vec<f64>,
    /// Sawtooth points: (sparse belief, v_i - V(b_i)).
    points: Vec<(Vec<(usize, f64)>, f64)>,
    /// The points by the most likely state of their belief: a point has φ_i(b) > 0 only at beliefs
    /// that hold every state of its support, so a belief only tries the points keyed by its states.
    by_state: std::collections::HashMap<usize, Vec<u32>>,
}

impl ExplicitBackend {
    /// The backend with exact node values; computes QMDP.
    ///
    /// # Errors
    /// [`Error::InvalidModel`] when the model has no state or action.
    pub fn new<M: Explicit + ?Sized>(model: &M) -> Result<Self> {
        let (ns, na) = (model.state_count(), model.action_count());
        if ns == 0 || na == 0 {
            return Err(Error::InvalidModel { reason: format!("{ns} states and {na} actions") });
        }
        let horizon = Self::horizon_for(model);
        let q = qmdp(model, horizon);
        let corner =
            (0..ns).map(|s| q[s * na..(s + 1) * na].iter().copied().fold(f64::NEG_INFINITY, f64::max)).collect();
        Ok(ExplicitBackend {
            q,
            n_actions: na,
            horizon,
            exact_values: true,
            alphas: Vec::new(),
            corner,
            points: Vec::new(),
            by_state: std::collections::HashMap::new(),
        })
    }

    /// The same backend but with node values by simulation (as for generative models), to compare or
    /// to measure simulation speed.
    pub fn simulated(mut self) -> Self {
        self.exact_values = false;
        self
    }

    /// Q(s, a) of QMDP.
    pub fn q_value(&self, state: usize, action: usize) -> f64 {
        self.q[state * self.n_actions + action]
    }

    /// The L with γ^L · max|R| / (1 - γ) below 0.01 (capped to 1000; 100 for γ = 1).
    pub fn horizon_for<M: Explicit + ?Sized>(model: &M) -> usize {
        let g = model.discount();
        if g >= 1.0 {
            return 100;
        }
        let mut rmax: f64 = 0.0;
        for s in 0..model.state_count() {
            for a in 0..model.action_count() {
                rmax = rmax.max(model.reward(s, a).abs());
            }
        }
        if rmax == 0.0 {
            return 1;
        }
        let l = ((0.01 * (1.0 - g) / rmax).ln() / g.ln()).ceil();
        (l.max(1.0) as usize).min(1000)
    }

    /// The sawtooth bound at a dense belief (the corner bound when no point is known).
    pub fn sawtooth(&self, b: &[f64]) -> f64 {
        let support: Vec<usize> = (0..b.len()).filter(|&s| b[s] > 0.0).collect();
        self.sawtooth_with(|s| b.get(s).copied().unwrap_or(0.0), b.iter().copied().enumerate(), &support)
    }

    /// The sawtooth bound at a sparse belief.
    fn sawtooth_sparse(&self, b: &SparseBelief) -> f64 {
        let support: Vec<usize> = b.entries().iter().map(|e| e.0).collect();
        self.sawtooth_with(|s| b.probability(s), b.entries().iter().copied(), &support)
    }

    fn sawtooth_with(
        &self,
        prob: impl Fn(usize) -> f64,
        entries: impl Iterator<Item = (usize, f64)>,
        support: &[usize],
    ) -> f64 {
        let vb: f64 = entries.map(|(s, p)| p * self.corner[s]).sum();
        let mut best = vb;
        let candidates = support.iter().filter_map(|s| self.by_state.get(s)).flatten();
        for &i in candidates {
            let (point, excess) = &self.points[i as usize];
            let mut phi = f64::INFINITY;
            for &(s, p) in point {
                phi = phi.min(prob(s) / p);
                if phi == 0.0 {
                    break;
                }
            }
            best = best.min(vb + phi * excess);
        }
        best
    }

    /// The number of sawtooth points learnt.
    pub fn sawtooth_points(&self) -> usize {
        self.points.len()
    }

    /// α_node(s) (after the node was added; exact mode only).
    pub fn alpha(&self, node: NodeId) -> Option<&[f64]> {
        self.alphas.get(node).map(Vec::as_slice)
    }
}

fn qmdp<M: Explicit + ?Sized>(model: &M, horizon: usize) -> Vec<f64> {
    let (ns, na, g) = (model.state_count(), model.action_count(), model.discount());
    let mut v = vec![0.0; ns];
    let mut q = vec![0.0; ns * na];
    let mut sweep = 0;
    loop {
        let mut residual: f64 = 0.0;
        for s in 0..ns {
            for a in 0..na {
                q[s * na + a] = if model.is_terminal(&s) {
                    0.0
                } else {
                    model.reward(s, a) + g * model.transition(s, a).iter().map(|&(s2, p)| p * v[s2]).sum::<f64>()
                };
            }
        }
        for s in 0..ns {
            let m = q[s * na..(s + 1) * na].iter().copied().fold(f64::NEG_INFINITY, f64::max);
            residual = residual.max((m - v[s]).abs());
            v[s] = m;
        }
        sweep += 1;
        if g >= 1.0 {
            if sweep >= horizon {
                break;
            }
        } else if (residual < 1e-9 && sweep >= horizon.min(10)) || sweep >= 100_000 {
            break;
        }
    }
    q
}

/// Merge the samples with the same (observation, s') into one, weights summed and rewards averaged by
/// weight (so Σ w r is kept), in the order of first appearance. With exact node values a sample's
/// value depends on s' alone, so the backup sees the same sums from fewer entries; a belief node keeps
/// at most |O| |S'| of them per action instead of one per enumerated (s, s', o).
fn merge_outcomes(samples: Vec<Sample<usize, usize>>) -> Vec<Sample<usize, usize>> {
    let mut slot: std::collections::HashMap<(Option<usize>, usize), usize> = std::collections::HashMap::new();
    let mut out: Vec<Sample<usize, usize>> = Vec::with_capacity(samples.len());
    for s in samples {
        match slot.get(&(s.observation, s.next)) {
            Some(&i) => {
                let m = &mut out[i];
                let w = m.weight + s.weight;
                if w > 0.0 {
                    m.reward = (m.weight * m.reward + s.weight * s.reward) / w;
                }
                m.weight = w;
            }
            None => {
                slot.insert((s.observation, s.next), out.len());
                out.push(s);
            }
        }
    }
    out.shrink_to_fit();
    out
}

/// One observation's share of a prediction: `(o, p(o | b, a), unnormalised b_ao as (s', weight))`.
type ObservationSplit = (usize, f64, Vec<(usize, f64)>);

impl<M: Explicit + Sync> Backend<M> for ExplicitBackend {
    type Belief = SparseBelief;

    fn default_horizon(&self, _model: &M) -> usize {
        self.horizon
    }

    fn node_added(&mut self, model: &M, graph: &PolicyGraph<usize>, node: NodeId, horizon: usize) {
        if node == 0 && horizon != self.horizon && model.discount() >= 1.0 && self.points.is_empty() {
            // At discount 1 the QMDP bound is an L-step value: recompute it for the solve's own L
            // (a horizon given in the settings), or it bounds a different problem.
            self.horizon = horizon;
            self.q = qmdp(model, horizon);
            let na = self.n_actions;
            self.corner = (0..model.state_count())
                .map(|s| self.q[s * na..(s + 1) * na].iter().copied().fold(f64::NEG_INFINITY, f64::max))
                .collect();
        }
        if !self.exact_values {
            return;
        }
        let ns = model.state_count();
        let g = model.discount();
        let n = graph.node(node);
        let a = n.action;
        let alphas = &self.alphas;
        // One application of the recursion; `own` stands for α_node itself where the node points at
        // itself.
        let backup = |own: &[f64]| -> Vec<f64> {
            (0..ns)
                .map(|s| {
                    if model.is_terminal(&s) {
                        return 0.0;
                    }
                    let mut x = 0.0;
                    for &(s2, t) in model.transition(s, a) {
                        if model.is_terminal(&s2) {
                            continue;
                        }
                        for &(o, p) in model.observation(a, s2) {
                            let nx = graph.next(node, &o);
                            x += t * p * if nx == node { own[s2] } else { alphas[nx][s2] };
                        }
                    }
                    model.reward(s, a) + g * x
                })
                .collect()
        };
        let self_loop = n.default == node || n.edges.iter().any(|e| e.1 == node);
        let alpha = if self_loop { super::iterate_from_zero(ns, horizon, backup) } else { backup(&[]) };
        debug_assert_eq!(self.alphas.len(), node, "nodes are added in order");
        self.alphas.push(alpha);
    }

    fn root_samples(&self, model: &M, count: usize, seed: u64) -> RootSamples<usize, usize> {
        let b0 = model.initial_belief();
        let support: Vec<(usize, f64)> = b0.iter().copied().enumerate().filter(|e| e.1 > 0.0).collect();
        if self.exact_values && support.len() <= count {
            let total: f64 = support.iter().map(|e| e.1).sum();
            return support.into_iter().map(|(s, p)| (s, None, p / total)).collect();
        }
        (0..count).map(|i| (model.initial_state(&mut stream(seed, i as u64)), None, 1.0 / count as f64)).collect()
    }

    fn root(&self, model: &M, _samples: &RootSamples<usize, usize>) -> Result<Vec<RootBelief<usize, SparseBelief>>> {
        let b0 = model.initial_belief().iter().copied().enumerate().filter(|e| e.1 > 0.0).collect();
        Ok(vec![RootBelief { observation: None, weight: 1.0, belief: SparseBelief::new(model.state_count(), b0)? }])
    }

    fn sample(&self, _model: &M, belief: &SparseBelief, rng: &mut StreamRng) -> usize {
        belief.sample(rng)
    }

    fn draw(&self, model: &M, belief: &SparseBelief, action: usize, n: usize, seed: u64) -> Vec<Sample<usize, usize>> {
        if self.exact_values {
            // Enumerate (s, s', o) when that is no more work than a few times n samples.
            let mut count = 0usize;
            for &(s, p) in belief.entries() {
                if p > 0.0 && !model.is_terminal(&s) {
                    for &(s2, _) in model.transition(s, action) {
                        count += model.observation(action, s2).len();
                    }
                }
            }
            if count <= 4 * n.max(64) {
                let mut out = Vec::with_capacity(count);
                for &(s, p) in belief.entries() {
                    if model.is_terminal(&s) {
                        out.push(Sample { next: s, observation: None, reward: 0.0, terminal: true, weight: p });
                        continue;
                    }
                    let r = model.reward(s, action);
                    for &(s2, t) in model.transition(s, action) {
                        for &(o, q) in model.observation(action, s2) {
                            out.push(Sample {
                                next: s2,
                                observation: Some(o),
                                reward: r,
                                terminal: model.is_terminal(&s2),
                                weight: p * t * q,
                            });
                        }
                    }
                }
                return merge_outcomes(out);
            }
        }
        let a = model.actions()[action];
        let out = (0..n)
            .map(|i| {
                let mut rng = stream(seed, i as u64);
                let s = belief.sample(&mut rng);
                step_sample(model, s, &a, 1.0 / n as f64, &mut rng)
            })
            .collect();
        if self.exact_values { merge_outcomes(out) } else { out }
    }

    fn upper_bound(&self, _model: &M, belief: &SparseBelief) -> f64 {
        let qmdp = (0..self.n_actions)
            .map(|a| belief.expectation(|s| self.q[s * self.n_actions + a]))
            .fold(f64::NEG_INFINITY, f64::max);
        qmdp.min(self.sawtooth_sparse(belief))
    }

    fn record_upper(&mut self, _model: &M, belief: &SparseBelief, value: f64) {
        if value < self.sawtooth_sparse(belief) - 1e-9 {
            let sparse = belief.entries().to_vec();
            let vb: f64 = sparse.iter().map(|&(s, p)| p * self.corner[s]).sum();
            let key =
                sparse.iter().fold((usize::MAX, f64::NEG_INFINITY), |m, &(s, p)| if p > m.1 { (s, p) } else { m });
            if key.0 == usize::MAX {
                return;
            }
            self.by_state.entry(key.0).or_default().push(self.points.len() as u32);
            self.points.push((sparse, value - vb));
        }
    }

    fn belief_key(&self, _model: &M, belief: &SparseBelief) -> Option<u64> {
        use std::hash::{Hash, Hasher};
        let mut h = std::hash::DefaultHasher::new();
        for &(s, p) in belief.entries() {
            s.hash(&mut h);
            p.to_bits().hash(&mut h);
        }
        Some(h.finish())
    }

    fn equal_beliefs(&self, _model: &M, a: &SparseBelief, b: &SparseBelief) -> bool {
        a.entries().len() == b.entries().len()
            && a.entries().iter().zip(b.entries()).all(|(x, y)| x.0 == y.0 && x.1.to_bits() == y.1.to_bits())
    }

    fn is_terminal(&self, model: &M, belief: &SparseBelief) -> bool {
        belief.entries().iter().all(|&(s, _)| model.is_terminal(&s))
    }

    fn is_available(&self, model: &M, belief: &SparseBelief, action: usize) -> bool {
        let a = model.actions()[action];
        belief.entries().iter().all(|&(s, _)| model.is_terminal(&s) || model.is_available(&s, &a))
    }

    fn expand(
        &self,
        model: &M,
        belief: &SparseBelief,
        action: usize,
        _samples: &[Sample<usize, usize>],
    ) -> Result<Expansion<usize, SparseBelief>> {
        let reward = belief.expectation(|s| if model.is_terminal(&s) { 0.0 } else { model.reward(s, action) });
        // Predict once, then split the prediction by observation: b_ao(s') ∝ O(a, s', o) Σ_s T(s, a, s') b(s).
        let mut predicted: Vec<(usize, f64)> = Vec::new();
        for &(s, p) in belief.entries() {
            for &(s2, t) in model.transition(s, action) {
                predicted.push((s2, p * t));
            }
        }
        predicted.sort_unstable_by_key(|e| e.0);
        // (observation, p(o | b, a), the unnormalised b_ao)
        let mut by_obs: Vec<ObservationSplit> = Vec::new();
        let mut slot: std::collections::HashMap<usize, usize> = std::collections::HashMap::new();
        let mut k = 0;
        while k < predicted.len() {
            let s2 = predicted[k].0;
            let mut p = 0.0;
            while k < predicted.len() && predicted[k].0 == s2 {
                p += predicted[k].1;
                k += 1;
            }
            if p <= 0.0 {
                continue;
            }
            for &(o, q) in model.observation(action, s2) {
                let i = *slot.entry(o).or_insert_with(|| {
                    by_obs.push((o, 0.0, Vec::new()));
                    by_obs.len() - 1
                });
                by_obs[i].1 += p * q;
                by_obs[i].2.push((s2, p * q));
            }
        }
        by_obs.sort_unstable_by_key(|e| e.0);
        let mut children = Vec::new();
        for (o, p, mut entries) in by_obs {
            if p > 1e-12 {
                // The entries are sorted and distinct already; a leaf of the tree keeps them as they
                // are, so drop the spare capacity of the pushes.
                entries.shrink_to_fit();
                children.push((o, p, SparseBelief::new(model.state_count(), entries)?));
            }
        }
        Ok(Expansion { reward, children })
    }

    fn exact_node_values(&self) -> bool {
        self.exact_values
    }

    fn node_value(
        &self,
        model: &M,
        graph: &PolicyGraph<usize>,
        node: NodeId,
        state: &usize,
        horizon: usize,
        rng: &mut StreamRng,
    ) -> f64 {
        match self.alphas.get(node) {
            Some(alpha) if self.exact_values => alpha[*state],
            _ => graph.simulate(model, node, state, horizon, rng),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::GraphNode;
    use pomdp_core::FiniteModel;
    use pomdp_core::rng::stream;

    fn tiger() -> FiniteModel {
        pomdp_core::models::tiger()
    }

    #[test]
    fn qmdp_of_tiger_is_the_full_information_value() {
        // Knowing the state, open the right door every step: 10 / (1 - 0.95) = 200.
        let b = ExplicitBackend::new(&tiger()).unwrap();
        assert!((b.q_value(0, 2) - (10.0 + 0.95 * 200.0)).abs() < 1e-6);
        assert!((b.q_value(0, 0) - (-1.0 + 0.95 * 200.0)).abs() < 1e-6);
        assert_eq!(ExplicitBackend::horizon_for(&tiger()), 238);
    }

    #[test]
    fn exact_alphas_match_simulation() {
        let m = tiger();
        let mut b = ExplicitBackend::new(&m).unwrap();
        let mut g = PolicyGraph::blind(3).unwrap();
        for v in 0..3 {
            Backend::<FiniteModel>::node_added(&mut b, &m, &g, v, 60);
        }
        // Listen, then open the door away from the roar heard, then start over.
        let (v, _) = g.add_node(GraphNode { action: 0, edges: vec![(0, 2), (1, 1)], default: 0 }).unwrap();
        Backend::<FiniteModel>::node_added(&mut b, &m, &g, v, 60);
        for s in 0..2 {
            let n = 20_000;
            let sims: Vec<f64> = (0..n).map(|i| g.simulate(&m, v, &s, 60, &mut stream(1, i))).collect();
            let (mean, _, ci) = pomdp_core::sim::mean_ci95(&sims);
            let alpha = b.alpha(v).unwrap()[s];
            assert!((mean - alpha).abs() < 3.0 * ci, "state {s}: simulated {mean} ± {ci}, exact {alpha}");
        }
    }

    #[test]
    fn at_discount_one_the_bound_follows_the_solve_s_horizon() {
        // One state, one action paying -1 forever: the L-step value is -L, whatever L the solve uses.
        let m = FiniteModel::from_dense(&[vec![vec![1.0]]], &[vec![vec![1.0]]], &[vec![-1.0]], vec![1.0], 1.0).unwrap();
        let s = crate::SolverParams::new().horizon(20).iterations(3).check().unwrap().solve_explicit(&m).unwrap();
        assert!((s.lower_bound + 20.0).abs() < 1e-9, "{}", s.lower_bound);
        assert!(s.upper_bound >= s.lower_bound - 1e-9 && (s.upper_bound + 20.0).abs() < 1e-9, "{}", s.upper_bound);
    }

    #[test]
    fn sawtooth_learns_points_and_stays_above_them() {
        let m = tiger();
        let mut b = ExplicitBackend::new(&m).unwrap();
        let mid = SparseBelief::new(2, vec![(0, 0.5), (1, 0.5)]).unwrap();
        let before = Backend::<FiniteModel>::upper_bound(&b, &m, &mid);
        Backend::<FiniteModel>::record_upper(&mut b, &m, &mid, 50.0);
        assert_eq!(b.sawtooth_points(), 1);
        assert!((Backend::<FiniteModel>::upper_bound(&b, &m, &mid) - 50.0).abs() < 1e-9);
        let near = SparseBelief::new(2, vec![(0, 0.6), (1, 0.4)]).unwrap();
        let u = Backend::<FiniteModel>::upper_bound(&b, &m, &near);
        assert!(u > 50.0 && u < before, "{u}");
        // A looser value teaches nothing.
        Backend::<FiniteModel>::record_upper(&mut b, &m, &mid, 60.0);
        assert_eq!(b.sawtooth_points(), 1);
    }

    #[test]
    fn sparse_expansion_agrees_with_dense_bayes() {
        let m = tiger();
        let b = ExplicitBackend::new(&m).unwrap();
        let sparse = SparseBelief::new(2, vec![(0, 0.3), (1, 0.7)]).unwrap();
        let dense = pomdp_core::DiscreteBelief::new(vec![0.3, 0.7]).unwrap();
        for a in 0..3 {
            let e = Backend::<FiniteModel>::expand(&b, &m, &sparse, a, &[]).unwrap();
            let probs = dense.observation_probabilities(&m, a);
            assert_eq!(e.children.len(), probs.iter().filter(|&&p| p > 1e-12).count());
            for (o, p, child) in &e.children {
                assert!((p - probs[*o]).abs() < 1e-12, "a={a} o={o}");
                let d = dense.update(&m, a, *o).unwrap();
                for s in 0..2 {
                    assert!((child.probability(s) - d.probs()[s]).abs() < 1e-12);
                }
            }
            let r = Backend::<FiniteModel>::expand(&b, &m, &sparse, a, &[]).unwrap().reward;
            assert!((r - (0.3 * m.reward(0, a) + 0.7 * m.reward(1, a))).abs() < 1e-12);
        }
    }

    #[test]
    fn an_absorbing_state_read_from_a_file_ends_simulations() {
        // `done` keeps itself under both actions with reward 0: the reader marks it terminal.
        let m = pomdp_core::format::parse_str(
            "discount: 0.95 values: reward states: go done actions: stay quit observations: 1
             T: stay identity T: quit : * : done 1 O: * uniform R: stay : go : * : * 1",
        )
        .unwrap();
        use pomdp_core::Pomdp;
        assert!(m.is_terminal(&1) && !m.is_terminal(&0));
        let b = ExplicitBackend::new(&m).unwrap();
        assert_eq!(b.q_value(1, 0), 0.0);
        let done = SparseBelief::new(2, vec![(1, 1.0)]).unwrap();
        assert!(Backend::<FiniteModel>::is_terminal(&b, &m, &done));
    }

    #[test]
    fn enumerated_draws_are_a_distribution() {
        let m = tiger();
        let b = ExplicitBackend::new(&m).unwrap();
        let bel = SparseBelief::new(2, vec![(0, 0.3), (1, 0.7)]).unwrap();
        let samples = Backend::<FiniteModel>::draw(&b, &m, &bel, 0, 10, 0);
        let w: f64 = samples.iter().map(|s| s.weight).sum();
        assert!((w - 1.0).abs() < 1e-12);
        let p_roar_left: f64 = samples.iter().filter(|s| s.observation == Some(0)).map(|s| s.weight).sum();
        assert!((p_roar_left - (0.3 * 0.85 + 0.7 * 0.15)).abs() < 1e-12);
    }
}
