//! The backend for mixed-observability models.

use std::any::Any;
use std::collections::HashMap;
use std::sync::atomic::{AtomicU8, Ordering};
use std::sync::{Arc, RwLock};

use pomdp_core::MixedObservable;
use pomdp_core::belief::MixedBelief;
use pomdp_core::rng::{StreamRng, stream};

use super::{Backend, Expansion, RootBelief, RootSamples, Sample, group_by_observation, step_sample};
use crate::Result;
use crate::graph::{NodeId, PolicyGraph};

/// An upper bound on the optimal value of a mixed-observability model at a belief: the visible part
/// and the probabilities of the hidden values.
///
/// It must bound the value of *every* policy from that belief (it is admissible), including at
/// beliefs the solver has not seen; the solver only ever lowers it by tree backups and the sawtooth
/// interpolation of points it proved. The bound at a belief is what the search uses to decide where to
/// look and when the gap at b0 is closed, so a tighter admissible bound means a shorter solve.
///
/// Two ready-made forms: [`KnownHidden`], the "known hidden part" bound from a state-wise bound, and
/// [`BeliefBound`], any function of the visible part and the hidden belief (a recognition model can
/// bound its accuracy by what the readings left could reveal, say).
pub trait HiddenBound<M: MixedObservable + ?Sized>: Sync {
    /// An upper bound on the optimal value from visible part `visible` with hidden belief `hidden`
    /// (`hidden.len() == model.hidden_count()`, summing to one).
    fn bound(&self, model: &M, visible: &M::Visible, hidden: &[f64]) -> f64;
}

/// The "known hidden part" bound U(v, b) = Σ_h b(h) f(compose(v, h)) (terminal states count 0).
///
/// Knowing more never lowers the optimal value, so this bounds the value at b whenever `f(s)` bounds
/// the value of state `s` with its hidden part revealed. For a recognition model paying r_c for a
/// correct label, `f = |_| r_c` is one, for any discount; it is also the loosest.
#[derive(Debug, Clone, Copy)]
pub struct KnownHidden<F>(pub F);

impl<M, F> HiddenBound<M> for KnownHidden<F>
where
    M: MixedObservable + ?Sized,
    F: Fn(&M::State) -> f64 + Sync,
{
    fn bound(&self, model: &M, visible: &M::Visible, hidden: &[f64]) -> f64 {
        hidden
            .iter()
            .enumerate()
            .filter(|e| *e.1 > 0.0)
            .map(|(h, &p)| {
                let s = model.compose(visible, h);
                if model.is_terminal(&s) { 0.0 } else { p * (self.0)(&s) }
            })
            .sum()
    }
}

/// A bound given as a function of the visible part and the hidden belief.
///
/// ```
/// use mcvi_solver::backend::{BeliefBound, MixedBackend};
/// // A recognition model paying 10 for a right label, whose visible part counts the readings left:
/// // with none left, nothing more can be learnt and the best one can do is label the most likely class.
/// let bound = BeliefBound(|readings_left: &u32, b: &[f64]| {
///     if *readings_left == 0 { 10.0 * b.iter().copied().fold(0.0, f64::max) } else { 10.0 }
/// });
/// let backend = MixedBackend::with_bound(bound);
/// # let _ = backend;
/// ```
#[derive(Debug, Clone, Copy)]
pub struct BeliefBound<F>(pub F);

impl<M, F> HiddenBound<M> for BeliefBound<F>
where
    M: MixedObservable + ?Sized,
    F: Fn(&M::Visible, &[f64]) -> f64 + Sync,
{
    fn bound(&self, _model: &M, visible: &M::Visible, hidden: &[f64]) -> f64 {
        (self.0)(visible, hidden)
    }
}

/// The backend for mixed-observability models: exact [`MixedBelief`]s over the hidden part.
///
/// **Samples.** When the model is *enumerable* at a belief ([`MixedObservable::observation_distribution`]
/// and [`MixedObservable::expected_reward`] answer) and the outcomes (h, h', o) are at most a few times
/// the particle count, a backup enumerates them with their exact probabilities: no Monte Carlo error.
/// Otherwise it stratifies over the hidden part: hidden value h gets max(1, round(N b(h))) samples of
/// weight b(h) / count, each composed with the known visible part and stepped once.
///
/// **Children.** For each observation o met in the samples, b_ao is the exact update and p(o | b, a)
/// is the exact Σ_h b(h) p(o | v, a, h), renormalised over the observations met (observations never
/// sampled are left out of the tree; their mass is at most what N samples could miss).
///
/// **Node values.** On enumerable models whose visible part is hashed
/// ([`MixedObservable::hash_visible`]), the value of graph node n is
/// linear in the hidden belief for each visible value v, α_n(v, ·), with
///
/// ```text
/// α_n(v, h) = R(v, h, a_n) + γ Σ_h' p(h' | v, h, a_n) Σ_o p(o | v, a_n, h') α_next(n,o)(v'(v, a_n, o), h')
/// ```
///
/// (terminal states count 0). The solver asks for them at the visible values its samples reach and
/// they are memoised per (node, v), so a backup looks values up where a generative model simulates
/// every node from every sample. A node that points back to itself at the same visible value (a blind
/// node whose action leaves the visible part unchanged) iterates its recursion up to L times; any
/// other cycle, any model that does not enumerate, and any node whose policy subtree from v runs
/// longer than [`MixedBackend::exact_depth`] steps falls back to simulation. Visible parts that the
/// model declares equivalent ([`MixedObservable::equivalent_visible`]) share one memo entry.
///
/// **Upper bound.** U(v, b) = min(H(v, b), sawtooth) where H is the [`HiddenBound`] given and the
/// sawtooth interpolates the upper bounds that tree backups proved at beliefs of the same (hashed)
/// visible part,
/// with corner values H(v, e_h) (Hauskrecht 2000; Smith and Simmons 2005), which stays admissible
/// because the optimal value is convex in b for a fixed v:
///
/// ```text
/// U(v, b) = min( H(v, b), min_i C(b) + φ_i(b) (u_i - C(b_i)) ),   C(b) = Σ_h b(h) H(v, e_h),
/// φ_i(b) = min_{h: b_i(h) > 0} b(h) / b_i(h)
/// ```
///
/// ```
/// use mcvi_solver::MixedBackend;
/// let backend = MixedBackend::new(|_state: &(u8, usize)| 10.0);
/// # let _ = backend;
/// ```
pub struct MixedBackend<U> {
    bound: U,
    /// The most outcomes a backup enumerates ([`MixedBackend::enumerate_up_to`]); `None`: 4 max(N, 64).
    max_enumerated: Option<usize>,
    /// The deepest policy subtree whose node values are computed exactly ([`MixedBackend::exact_depth`]);
    /// `None`: the horizon L.
    exact_depth: Option<usize>,
    /// `MixedState<M::Visible>`, made by [`Backend::node_added`] (the model's types are not known here).
    state: Option<Box<dyn Any + Send + Sync>>,
}

impl<U: std::fmt::Debug> std::fmt::Debug for MixedBackend<U> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MixedBackend")
            .field("bound", &self.bound)
            .field("max_enumerated", &self.max_enumerated)
            .field("exact_depth", &self.exact_depth)
            .finish_non_exhaustive()
    }
}

impl<U: Clone> Clone for MixedBackend<U> {
    /// A clone with the same bound and nothing learnt.
    fn clone(&self) -> Self {
        MixedBackend {
            bound: self.bound.clone(),
            max_enumerated: self.max_enumerated,
            exact_depth: self.exact_depth,
            state: None,
        }
    }
}

impl<F> MixedBackend<KnownHidden<F>> {
    /// The backend with a state-wise upper bound (the [`KnownHidden`] bound).
    pub fn new(bound: F) -> Self {
        MixedBackend { bound: KnownHidden(bound), max_enumerated: None, exact_depth: None, state: None }
    }
}

impl<U> MixedBackend<U> {
    /// The backend with any [`HiddenBound`].
    pub fn with_bound(bound: U) -> Self {
        MixedBackend { bound, max_enumerated: None, exact_depth: None, state: None }
    }

    /// Enumerate a backup's outcomes only when there are at most `outcomes` of them (0: never, always
    /// stratified sampling). The default is 4 max(N, 64) for N particles.
    ///
    /// Enumeration removes the sampling error of a backup's weights, at the price of one sample per
    /// outcome, each of whose node values the backup then needs. Where node values are exact
    /// (see the type's documentation) that price is a lookup; where they are simulated, and above
    /// all where simulations run a costly base policy ([`crate::base::WithBase`]), it multiplies the
    /// simulations by outcomes / N: cap it there.
    ///
    /// ```
    /// use mcvi_solver::MixedBackend;
    /// let sampled_only = MixedBackend::new(|_state: &(u8, usize)| 10.0).enumerate_up_to(0);
    /// # let _ = sampled_only;
    /// ```
    pub fn enumerate_up_to(mut self, outcomes: usize) -> Self {
        self.max_enumerated = Some(outcomes);
        self
    }

    /// Compute a node's value exactly only where its policy subtree from the visible part asked ends
    /// within `steps` steps on every branch; simulate it elsewhere. The default is the horizon L.
    ///
    /// The exact value enumerates every observation history below the node, memoised per (node,
    /// equivalent visible part). Where visible parts record the observations themselves (so that no
    /// two histories share one), that is |O|^depth work per node: a small `steps` keeps the shallow
    /// nodes (labelling, one or two readings before it) exact and cheap and simulates the deep ones.
    /// Whether a value is exact depends only on the node and the visible part, not on the order in
    /// which values were asked for, so results stay the same for any number of threads.
    ///
    /// ```
    /// use mcvi_solver::MixedBackend;
    /// let shallow_exact = MixedBackend::new(|_state: &(u8, usize)| 10.0).exact_depth(3);
    /// # let _ = shallow_exact;
    /// ```
    pub fn exact_depth(mut self, steps: usize) -> Self {
        self.exact_depth = Some(steps);
        self
    }

    /// The bound given.
    pub fn bound(&self) -> &U {
        &self.bound
    }
}

/// Sawtooth points of one visible value: corner values and `(sparse belief, u_i - C(b_i))`.
struct Points {
    corner: Vec<f64>,
    points: Vec<(Vec<(usize, f64)>, f64)>,
}

type Alpha = Option<Arc<[f64]>>;
/// What the α memo knows of one (node, v): its α and the height of its policy subtree (the most steps
/// before every branch ends), or that it needs more than the given number of steps (or cannot be
/// exact at all: `usize::MAX`).
#[derive(Clone)]
enum Known {
    Exact(Arc<[f64]>, usize),
    Deeper(usize),
}
/// The draws of b0 that share one initial observation.
type InitialGroup<M> = (Option<<M as pomdp_core::Pomdp>::Observation>, Vec<<M as pomdp_core::Pomdp>::State>);
/// α memo: per (node, hash of v), the visible values with their α.
type AlphaMemo<V> = RwLock<HashMap<(NodeId, u64), Vec<(V, Known)>>>;

/// What the backend learns during a solve, keyed by the hash of the visible part (with the visible
/// values themselves beside, compared on lookup, so that a collision cannot mix two of them).
struct MixedState<V> {
    sawtooth: HashMap<u64, Vec<(V, Points)>>,
    /// α_n(v, ·), or `None` where it cannot be computed exactly.
    alphas: AlphaMemo<V>,
    /// Whether the model hashes its visible part: [`UNKNOWN`] until the first node value asks, then
    /// [`HASHES`] or [`NO_HASH`]. A model that does not hash it has no α memo, so its node values go
    /// straight to simulation without cloning and hashing the visible part for every (node, sample).
    hashes: AtomicU8,
}

const UNKNOWN: u8 = 0;
const HASHES: u8 = 1;
const NO_HASH: u8 = 2;

/// The hash of a visible part, when the model hashes it.
fn visible_key<M: MixedObservable + ?Sized>(model: &M, visible: &M::Visible) -> Option<u64> {
    use std::hash::Hasher;
    let mut h = std::collections::hash_map::DefaultHasher::new();
    model.hash_visible(visible, &mut h).then(|| h.finish())
}

impl<V> Default for MixedState<V> {
    fn default() -> Self {
        MixedState { sawtooth: HashMap::new(), alphas: RwLock::new(HashMap::new()), hashes: AtomicU8::new(UNKNOWN) }
    }
}

impl<U> MixedBackend<U> {
    fn learnt<V: 'static>(&self) -> Option<&MixedState<V>> {
        self.state.as_ref().and_then(|s| s.downcast_ref::<MixedState<V>>())
    }

    fn learnt_mut<V: Send + Sync + 'static>(&mut self) -> &mut MixedState<V> {
        if self.state.as_ref().is_none_or(|s| !s.is::<MixedState<V>>()) {
            self.state = Some(Box::new(MixedState::<V>::default()));
        }
        self.state.as_mut().and_then(|s| s.downcast_mut::<MixedState<V>>()).expect("made above")
    }
}

/// Whether the model enumerates outcomes at visible part `v` for action `a`: pushes
/// `(h', p(h' | v, h, a) · p(o | v, a, h'), o)` for every h' and o into `out`, and returns R(v, h, a).
pub(crate) fn enumerate_outcomes<M: MixedObservable + ?Sized>(
    model: &M,
    visible: &M::Visible,
    hidden: usize,
    action: &M::Action,
    out: &mut Vec<(usize, f64, M::Observation)>,
) -> Option<f64> {
    let reward = model.expected_reward(visible, hidden, action)?;
    let mut row = Vec::new();
    model.hidden_transition(visible, hidden, action, &mut row);
    let mut obs = Vec::new();
    for &(h2, t) in &row {
        if t <= 0.0 {
            continue;
        }
        obs.clear();
        if !model.observation_distribution(visible, action, h2, &mut obs) {
            return None;
        }
        out.extend(obs.drain(..).filter(|e| e.1 > 0.0).map(|(o, p)| (h2, t * p, o)));
    }
    Some(reward)
}

impl<U> MixedBackend<U> {
    /// α_node(v, ·) (see the type's documentation), memoised; `None` where it cannot be exact.
    fn alpha<M>(
        &self,
        model: &M,
        graph: &PolicyGraph<M::Observation>,
        node: NodeId,
        visible: &M::Visible,
        (horizon, left): (usize, usize),
        stack: &mut Vec<(NodeId, M::Visible)>,
    ) -> Option<(Arc<[f64]>, usize)>
    where
        M: MixedObservable + ?Sized,
        M::Visible: 'static,
    {
        let learnt = self.learnt::<M::Visible>()?;
        let Some(hash) = visible_key(model, visible) else {
            learnt.hashes.store(NO_HASH, Ordering::Relaxed);
            return None;
        };
        learnt.hashes.store(HASHES, Ordering::Relaxed);
        let key = (node, hash);
        if let Some(hit) = learnt
            .alphas
            .read()
            .ok()?
            .get(&key)
            .and_then(|b| b.iter().find(|e| model.equivalent_visible(&e.0, visible)))
        {
            match &hit.1 {
                Known::Exact(alpha, height) if *height <= left => return Some((Arc::clone(alpha), *height)),
                Known::Exact(..) => return None,
                Known::Deeper(steps) if left <= *steps => return None,
                Known::Deeper(_) => {}
            }
        }
        if left == 0 || stack.iter().any(|k| k.0 == node && model.equivalent_visible(&k.1, visible)) {
            // Deeper than allowed, or a cycle through other nodes or visible values: simulate instead
            // (not memoised, since the answer depends on the path).
            return None;
        }
        stack.push((node, visible.clone()));
        let result = self.compute_alpha(model, graph, node, visible, (horizon, left), stack);
        stack.pop();
        let known = match &result {
            Some((alpha, height)) => Known::Exact(Arc::clone(alpha), *height),
            None => Known::Deeper(left),
        };
        if let Ok(mut map) = learnt.alphas.write() {
            let bucket = map.entry(key).or_default();
            match bucket.iter_mut().find(|e| model.equivalent_visible(&e.0, visible)) {
                Some(entry) => entry.1 = known,
                None => bucket.push((visible.clone(), known)),
            }
        }
        result
    }

    fn compute_alpha<M>(
        &self,
        model: &M,
        graph: &PolicyGraph<M::Observation>,
        node: NodeId,
        visible: &M::Visible,
        (horizon, left): (usize, usize),
        stack: &mut Vec<(NodeId, M::Visible)>,
    ) -> Option<(Arc<[f64]>, usize)>
    where
        M: MixedObservable + ?Sized,
        M::Visible: 'static,
    {
        let nh = model.hidden_count();
        let gamma = model.discount();
        let action = &model.actions()[graph.node(node).action];
        // Per hidden value: the reward and the outcomes, each with its successor's α (or a self-loop).
        let mut rewards = vec![0.0; nh];
        let mut terms: Vec<Vec<(usize, f64, Alpha)>> = vec![Vec::new(); nh];
        let mut outcomes = Vec::new();
        let mut self_loop = false;
        let mut cache: Vec<(NodeId, M::Visible, Alpha)> = Vec::new();
        let mut height = 0;
        for h in 0..nh {
            if model.is_terminal(&model.compose(visible, h)) {
                continue;
            }
            if !model.is_available(&model.compose(visible, h), action) {
                return None;
            }
            outcomes.clear();
            rewards[h] = enumerate_outcomes(model, visible, h, action, &mut outcomes)?;
            for (h2, p, o) in outcomes.drain(..) {
                let v2 = model.next_visible(visible, action, &o);
                if model.is_terminal(&model.compose(&v2, h2)) {
                    continue;
                }
                let next = graph.next(node, &o);
                if next == node && model.equivalent_visible(&v2, visible) {
                    self_loop = true;
                    terms[h].push((h2, p, None));
                    continue;
                }
                let alpha = match cache.iter().find(|c| c.0 == next && model.equivalent_visible(&c.1, &v2)) {
                    Some(c) => c.2.clone(),
                    None => {
                        let a = self.alpha(model, graph, next, &v2, (horizon, left - 1), stack).map(|(a, below)| {
                            height = height.max(below + 1);
                            a
                        });
                        cache.push((next, v2, a.clone()));
                        a
                    }
                };
                terms[h].push((h2, p, Some(alpha?)));
            }
        }
        let backup = |own: &[f64]| -> Vec<f64> {
            (0..nh)
                .map(|h| {
                    let future: f64 = terms[h]
                        .iter()
                        .map(|(h2, p, a)| {
                            p * a.as_ref().map_or_else(|| own.get(*h2).copied().unwrap_or(0.0), |a| a[*h2])
                        })
                        .sum();
                    rewards[h] + gamma * future
                })
                .collect()
        };
        let alpha = if self_loop { super::iterate_from_zero(nh, horizon, backup) } else { backup(&[]) };
        Some((alpha.into(), height.max(1)))
    }

    fn sawtooth<M>(&self, model: &M, visible: &M::Visible, hidden: &[f64]) -> Option<f64>
    where
        M: MixedObservable + ?Sized,
        M::Visible: 'static,
    {
        let key = visible_key(model, visible)?;
        let points = &self
            .learnt::<M::Visible>()?
            .sawtooth
            .get(&key)?
            .iter()
            .find(|e| model.equivalent_visible(&e.0, visible))?
            .1;
        let cb: f64 = hidden.iter().zip(&points.corner).map(|(p, c)| p * c).sum();
        let mut best = f64::INFINITY;
        for (point, excess) in &points.points {
            let mut phi = f64::INFINITY;
            for &(h, p) in point {
                phi = phi.min(hidden[h] / p);
                if phi == 0.0 {
                    break;
                }
            }
            best = best.min(cb + phi * excess);
        }
        Some(best)
    }
}

impl<M, U> Backend<M> for MixedBackend<U>
where
    M: MixedObservable + Sync + ?Sized,
    M::Visible: 'static,
    U: HiddenBound<M>,
{
    type Belief = MixedBelief<M::Visible>;

    fn node_added(&mut self, _model: &M, _graph: &PolicyGraph<M::Observation>, _node: NodeId, _horizon: usize) {
        // Make the learnt state on the first call (the solver calls this before solving).
        let _ = self.learnt_mut::<M::Visible>();
    }

    /// Draws `count` initial states and groups them by initial observation. A group with at least as
    /// many draws as its hidden belief has values is replaced by its exact hidden belief: about as many
    /// copies of compose(v, h) as draws, h in proportion to b0(h | v), of the group's total weight. A
    /// smaller group (initial observations that rarely repeat) keeps its draws. The lower bound at b0
    /// is then stratified over the hidden part (exact where node values are), with no more samples than
    /// were drawn.
    fn root_samples(&self, model: &M, count: usize, seed: u64) -> RootSamples<M::State, M::Observation> {
        let mut groups: Vec<InitialGroup<M>> = Vec::new();
        for i in 0..count {
            let s = model.initial_state(&mut stream(seed, i as u64));
            let o = model.initial_observation(&s);
            match groups.iter_mut().find(|g| g.0 == o) {
                Some(g) => g.1.push(s),
                None => groups.push((o, vec![s])),
            }
        }
        let mut out = Vec::new();
        let each = 1.0 / count.max(1) as f64;
        for (o, draws) in groups {
            let v = model.initial_visible(o.as_ref());
            let b = model.initial_hidden(&v);
            let support = b.iter().filter(|p| **p > 0.0).count();
            let total: f64 = b.iter().filter(|p| **p > 0.0).sum();
            let w = draws.len() as f64 * each;
            if support == 0 || draws.len() < support || total <= 0.0 || total.is_nan() {
                out.extend(draws.into_iter().map(|s| (s, o.clone(), each)));
                continue;
            }
            for (h, &p) in b.iter().enumerate() {
                if p > 0.0 {
                    let share = w * p / total;
                    let m = ((draws.len() as f64 * p / total).round() as usize).max(1);
                    let s = model.compose(&v, h);
                    out.extend((0..m).map(|_| (s.clone(), o.clone(), share / m as f64)));
                }
            }
        }
        out
    }

    fn root(
        &self,
        model: &M,
        samples: &RootSamples<M::State, M::Observation>,
    ) -> Result<Vec<RootBelief<M::Observation, Self::Belief>>> {
        let mut out: Vec<RootBelief<M::Observation, Self::Belief>> = Vec::new();
        for (_, o, w) in samples {
            if let Some(r) = out.iter_mut().find(|r| r.observation == *o) {
                r.weight += w;
            } else {
                out.push(RootBelief {
                    observation: o.clone(),
                    weight: *w,
                    belief: MixedBelief::initial(model, o.as_ref())?,
                });
            }
        }
        Ok(out)
    }

    fn sample(&self, model: &M, belief: &Self::Belief, rng: &mut StreamRng) -> M::State {
        belief.sample_state(model, rng)
    }

    fn draw(
        &self,
        model: &M,
        belief: &Self::Belief,
        action: usize,
        n: usize,
        seed: u64,
    ) -> Vec<Sample<M::State, M::Observation>> {
        let a = &model.actions()[action];
        let cap = self.max_enumerated.unwrap_or(4 * n.max(64));
        if let Some(out) = enumerated_draw(model, belief, a, cap) {
            return out;
        }
        let mut out = Vec::with_capacity(n + belief.hidden().len());
        let mut unit = 0u64;
        for (h, &p) in belief.hidden().iter().enumerate() {
            if p <= 0.0 {
                continue;
            }
            let m = ((n as f64 * p).round() as usize).max(1);
            let state = model.compose(&belief.visible, h);
            for _ in 0..m {
                let mut rng = stream(seed, unit);
                unit += 1;
                out.push(step_sample(model, state.clone(), a, p / m as f64, &mut rng));
            }
        }
        out
    }

    fn upper_bound(&self, model: &M, belief: &Self::Belief) -> f64 {
        let h = self.bound.bound(model, &belief.visible, belief.hidden());
        match self.sawtooth(model, &belief.visible, belief.hidden()) {
            Some(s) => h.min(s),
            None => h,
        }
    }

    fn record_upper(&mut self, model: &M, belief: &Self::Belief, value: f64) {
        if !value.is_finite() || value >= self.upper_bound(model, belief) - 1e-9 {
            return;
        }
        let Some(key) = visible_key(model, &belief.visible) else { return };
        let nh = model.hidden_count();
        let corner: Vec<f64> = (0..nh)
            .map(|h| {
                let mut e = vec![0.0; nh];
                e[h] = 1.0;
                self.bound.bound(model, &belief.visible, &e)
            })
            .collect();
        let sparse: Vec<(usize, f64)> = belief.hidden().iter().copied().enumerate().filter(|e| e.1 > 0.0).collect();
        let state = self.learnt_mut::<M::Visible>();
        let bucket = state.sawtooth.entry(key).or_default();
        let at = match bucket.iter().position(|e| model.equivalent_visible(&e.0, &belief.visible)) {
            Some(i) => i,
            None => {
                bucket.push((belief.visible.clone(), Points { corner, points: Vec::new() }));
                bucket.len() - 1
            }
        };
        let points = &mut bucket[at].1;
        let cb: f64 = sparse.iter().map(|&(h, p)| p * points.corner[h]).sum();
        points.points.push((sparse, value - cb));
    }

    fn is_terminal(&self, model: &M, belief: &Self::Belief) -> bool {
        belief
            .hidden()
            .iter()
            .enumerate()
            .all(|(h, &p)| p <= 0.0 || model.is_terminal(&model.compose(&belief.visible, h)))
    }

    fn is_available(&self, model: &M, belief: &Self::Belief, action: usize) -> bool {
        let a = &model.actions()[action];
        belief.hidden().iter().enumerate().all(|(h, &p)| {
            let s = model.compose(&belief.visible, h);
            p <= 0.0 || model.is_terminal(&s) || model.is_available(&s, a)
        })
    }

    fn same_belief(&self, _model: &M, a: &Self::Belief, b: &Self::Belief) -> bool {
        a == b
    }

    /// The hidden probabilities bit for bit, and the visible part where the model hashes it (where it
    /// does not, beliefs with the same hidden part share a key and [`Backend::equal_beliefs`] tells
    /// them apart by comparing the visible parts).
    fn belief_key(&self, model: &M, belief: &Self::Belief) -> Option<u64> {
        use std::hash::{Hash, Hasher};
        let mut h = std::hash::DefaultHasher::new();
        for p in belief.hidden() {
            p.to_bits().hash(&mut h);
        }
        let _ = model.hash_visible(&belief.visible, &mut h);
        Some(h.finish())
    }

    fn equal_beliefs(&self, _model: &M, a: &Self::Belief, b: &Self::Belief) -> bool {
        a.hidden().len() == b.hidden().len()
            && a.hidden().iter().zip(b.hidden()).all(|(x, y)| x.to_bits() == y.to_bits())
            && a.visible == b.visible
    }

    fn expand(
        &self,
        model: &M,
        belief: &Self::Belief,
        action: usize,
        samples: &[Sample<M::State, M::Observation>],
    ) -> Result<Expansion<M::Observation, Self::Belief>> {
        let a = &model.actions()[action];
        let reward =
            samples.iter().map(|s| s.weight * s.reward).sum::<f64>() / samples.iter().map(|s| s.weight).sum::<f64>();
        let mut children = Vec::new();
        let mut total = 0.0;
        for (o, _, _) in group_by_observation(samples) {
            let (_, p) = belief.observation_weights(model, a, &o);
            if p > 0.0 && p.is_finite() {
                total += p;
                children.push((o.clone(), p, belief.update(model, a, &o)?));
            }
        }
        for c in &mut children {
            c.1 /= total;
        }
        Ok(Expansion { reward, children })
    }

    fn node_value(
        &self,
        model: &M,
        graph: &PolicyGraph<M::Observation>,
        node: NodeId,
        state: &M::State,
        horizon: usize,
        rng: &mut StreamRng,
    ) -> f64 {
        if self.learnt::<M::Visible>().is_none_or(|l| l.hashes.load(Ordering::Relaxed) == NO_HASH) {
            return graph.simulate(model, node, state, horizon, rng);
        }
        let visible = model.visible(state);
        let left = self.exact_depth.map_or(horizon, |d| d.min(horizon));
        match self.alpha(model, graph, node, &visible, (horizon, left), &mut Vec::new()) {
            Some((alpha, _)) => alpha[model.hidden(state)],
            None => graph.simulate(model, node, state, horizon, rng),
        }
    }
}

/// Every outcome of `action` at `belief` with its exact weight, when the model enumerates them and
/// there are at most `cap`.
fn enumerated_draw<M: MixedObservable + ?Sized>(
    model: &M,
    belief: &MixedBelief<M::Visible>,
    action: &M::Action,
    cap: usize,
) -> Option<Vec<Sample<M::State, M::Observation>>> {
    let mut out = Vec::new();
    let mut outcomes = Vec::new();
    for (h, &p) in belief.hidden().iter().enumerate() {
        if p <= 0.0 {
            continue;
        }
        let s = model.compose(&belief.visible, h);
        if model.is_terminal(&s) {
            out.push(Sample { next: s, observation: None, reward: 0.0, terminal: true, weight: p });
            continue;
        }
        outcomes.clear();
        let reward = enumerate_outcomes(model, &belief.visible, h, action, &mut outcomes)?;
        if out.len() + outcomes.len() > cap {
            return None;
        }
        for (h2, q, o) in outcomes.drain(..) {
            let v2 = model.next_visible(&belief.visible, action, &o);
            let next = model.compose(&v2, h2);
            let terminal = model.is_terminal(&next);
            out.push(Sample { next, observation: Some(o), reward, terminal, weight: p * q });
        }
    }
    Some(out)
}
