//! Policy graphs (finite-state controllers): nodes carry an action, edges map observations to nodes.
//!
//! A policy graph G is executed by starting in a node chosen from what the agent perceives at the start
//! (one start node per initial observation, plus a default start), taking the node's action, and moving
//! along the edge labelled by the observation that follows; an observation the graph has no edge for
//! takes the node's default edge. Executing it costs one hash lookup per step, whatever the size of G.
//!
//! The value of node v in state s is the expected discounted return of executing G from v in s,
//!
//! ```text
//! α_v(s) = E[ Σ_{t<L} γ^t r_t | s_0 = s, node_0 = v ]
//! ```
//!
//! truncated after L steps or at a terminal state; [`PolicyGraph::simulate`] draws one sample of it. A
//! graph whose nodes only ever point at older nodes (as MCVI builds them) never loses value when nodes
//! are added: the value of the best node at a belief can only grow.

use std::collections::HashMap;
use std::collections::hash_map::Entry;
use std::fmt::{self, Debug};
use std::hash::{DefaultHasher, Hash, Hasher};

use pomdp_core::{Explicit, FiniteModel, Generative, Names, Pomdp};
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// Nodes with at most this many labelled edges are looked up by scanning their edges.
const SCAN_EDGES: usize = 8;

/// The index of a node in a [`PolicyGraph`].
pub type NodeId = usize;

/// One node: an action (an index into the model's `actions()`), labelled edges and a default edge.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GraphNode<O> {
    /// The index of the node's action in the model's action list.
    pub action: usize,
    /// `(observation, successor)` pairs, in the order the solver first sampled the observations.
    pub edges: Vec<(O, NodeId)>,
    /// The successor for an observation without an edge.
    pub default: NodeId,
}

/// What a policy file says about the model its graph was solved for: the counts of states, actions and
/// observations, and a hash of their names (64-bit FNV-1a over a fixed encoding, the same on every
/// run and platform). `mcvi evaluate` refuses a policy whose fingerprint differs from the model's.
///
/// Two models with the same counts and names (or both without names) share a fingerprint even when
/// their probabilities differ: the fingerprint catches a policy used with the wrong model, not a
/// model edited since.
///
/// ```
/// use mcvi_solver::graph::ModelFingerprint;
/// let tiger = pomdp_core::models::tiger();
/// let f = ModelFingerprint::of_finite(&tiger);
/// assert_eq!((f.states, f.actions, f.observations), (2, 3, 2));
/// assert_eq!(f, ModelFingerprint::of_finite(&tiger.clone()));
/// assert!(f.to_string().starts_with("2 states, 3 actions, 2 observations, names fnv1a:"));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct ModelFingerprint {
    /// The number of states.
    pub states: usize,
    /// The number of actions.
    pub actions: usize,
    /// The number of observations.
    pub observations: usize,
    /// FNV-1a of the names (written as 16 hex digits).
    #[serde(with = "hex_u64")]
    pub names: u64,
}

mod hex_u64 {
    use serde::{Deserialize, Deserializer, Serializer, de::Error};

    pub fn serialize<S: Serializer>(v: &u64, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&format!("fnv1a:{v:016x}"))
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<u64, D::Error> {
        let text = String::deserialize(d)?;
        text.strip_prefix("fnv1a:")
            .filter(|h| h.len() == 16)
            .and_then(|h| u64::from_str_radix(h, 16).ok())
            .ok_or_else(|| D::Error::custom(format!("names hash {text:?} is not fnv1a: and 16 hex digits")))
    }
}

/// 64-bit FNV-1a.
struct Fnv(u64);

impl Fnv {
    fn bytes(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
    }
}

impl ModelFingerprint {
    /// The fingerprint of an explicit model with the given names (`None`: counted only).
    pub fn of_explicit<M: Explicit + ?Sized>(model: &M, names: Option<&Names>) -> Self {
        let mut h = Fnv(0xcbf2_9ce4_8422_2325);
        let none = Names::default();
        let names = names.unwrap_or(&none);
        for (tag, list) in [(b'S', &names.states), (b'A', &names.actions), (b'O', &names.observations)] {
            h.bytes(&[tag]);
            match list {
                None => h.bytes(&[0]),
                Some(list) => {
                    h.bytes(&[1]);
                    h.bytes(&(list.len() as u64).to_le_bytes());
                    for name in list {
                        h.bytes(&(name.len() as u64).to_le_bytes());
                        h.bytes(name.as_bytes());
                    }
                }
            }
        }
        ModelFingerprint {
            states: model.state_count(),
            actions: model.action_count(),
            observations: model.observation_count(),
            names: h.0,
        }
    }

    /// The fingerprint of a [`FiniteModel`] (a `.pomdp` file), with its names.
    pub fn of_finite(model: &FiniteModel) -> Self {
        Self::of_explicit(model, Some(model.names()))
    }
}

impl fmt::Display for ModelFingerprint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} states, {} actions, {} observations, names fnv1a:{:016x}",
            self.states, self.actions, self.observations, self.names
        )
    }
}

/// The serialised form of a graph; [`PolicyGraph`] is checked and indexed on the way in.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(rename = "PolicyGraph")]
struct RawGraph<O> {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    model: Option<ModelFingerprint>,
    action_count: usize,
    default_start: NodeId,
    start: Vec<(O, NodeId)>,
    nodes: Vec<GraphNode<O>>,
}

/// A policy graph: nodes, start nodes by initial observation and a default start node, and optionally
/// the [`ModelFingerprint`] of the model it was solved for.
///
/// Serialises with serde (see [`PolicyGraph::to_json`]); deserialising checks every index and refuses
/// an observation named twice by one node's edges or by the start nodes.
///
/// ```
/// use mcvi_solver::PolicyGraph;
/// // Two actions; the blind graph has one node per action that repeats it forever.
/// let g: PolicyGraph<usize> = PolicyGraph::blind(2).unwrap();
/// assert_eq!(g.len(), 2);
/// assert_eq!(g.next(1, &7), 1);
/// let back: PolicyGraph<usize> = PolicyGraph::from_json(&g.to_json()).unwrap();
/// assert_eq!(back, g);
/// ```
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "RawGraph<O>", into = "RawGraph<O>")]
#[serde(bound(serialize = "O: Serialize + Clone", deserialize = "O: Deserialize<'de> + Eq + Hash + Clone + Debug"))]
pub struct PolicyGraph<O> {
    fingerprint: Option<ModelFingerprint>,
    action_count: usize,
    default_start: NodeId,
    start: Vec<(O, NodeId)>,
    nodes: Vec<GraphNode<O>>,
    /// Per node with more than [`SCAN_EDGES`] edges: observation -> successor, for constant-time
    /// execution; smaller nodes are scanned (a map per node would cost more memory than its edges).
    #[allow(clippy::box_collection, reason = "a boxed map is 8 bytes where most nodes have none")]
    index: Vec<Option<Box<HashMap<O, NodeId>>>>,
    /// Initial observation -> start node.
    start_index: HashMap<O, NodeId>,
    /// Order-independent node signature -> nodes with it, for merging identical nodes.
    signatures: HashMap<u64, Vec<NodeId>>,
}

impl<O: PartialEq> PartialEq for PolicyGraph<O> {
    fn eq(&self, other: &Self) -> bool {
        self.fingerprint == other.fingerprint
            && self.action_count == other.action_count
            && self.default_start == other.default_start
            && self.start == other.start
            && self.nodes == other.nodes
    }
}

impl<O: Clone> From<PolicyGraph<O>> for RawGraph<O> {
    fn from(g: PolicyGraph<O>) -> Self {
        RawGraph {
            model: g.fingerprint,
            action_count: g.action_count,
            default_start: g.default_start,
            start: g.start,
            nodes: g.nodes,
        }
    }
}

impl<O: Eq + Hash + Clone + Debug> TryFrom<RawGraph<O>> for PolicyGraph<O> {
    type Error = Error;
    fn try_from(raw: RawGraph<O>) -> Result<Self> {
        if let Some(f) = &raw.model
            && f.actions != raw.action_count
        {
            return Err(Error::InvalidGraph {
                reason: format!(
                    "the model fingerprint says {} actions but action_count is {}",
                    f.actions, raw.action_count
                ),
            });
        }
        let mut g = PolicyGraph::from_parts(raw.action_count, raw.nodes, raw.start, raw.default_start)?;
        g.fingerprint = raw.model;
        Ok(g)
    }
}

/// A map from keys to values that refuses a key twice, naming it.
fn unique_index<O: Eq + Hash + Clone + Debug>(
    pairs: &[(O, NodeId)],
    n: usize,
    owner: &dyn Fn() -> String,
) -> Result<HashMap<O, NodeId>> {
    let mut index = HashMap::with_capacity(pairs.len());
    for (o, v) in pairs {
        if *v >= n {
            return Err(Error::InvalidGraph {
                reason: format!("{}: observation {o:?} leads to node {v}, but the nodes are 0..{n}", owner()),
            });
        }
        match index.entry(o.clone()) {
            Entry::Occupied(e) => {
                return Err(Error::InvalidGraph {
                    reason: format!("{}: observation {o:?} appears twice (to nodes {} and {v})", owner(), e.get()),
                });
            }
            Entry::Vacant(e) => {
                e.insert(*v);
            }
        }
    }
    Ok(index)
}

fn signature<O: Hash>(node: &GraphNode<O>) -> u64 {
    let mut h = DefaultHasher::new();
    (node.action, node.default, node.edges.len()).hash(&mut h);
    let mut acc = h.finish();
    for e in &node.edges {
        let mut h = DefaultHasher::new();
        e.hash(&mut h);
        acc = acc.wrapping_add(h.finish());
    }
    acc
}

impl<O: Clone + Eq + Hash> PolicyGraph<O> {
    /// The blind graph: node `a` takes action `a` forever (its default edge points to itself), and
    /// node 0 is the start. MCVI starts from it, so the initial lower bound is the value of the best
    /// action repeated.
    ///
    /// # Errors
    /// [`Error::InvalidModel`] when `action_count` is zero.
    pub fn blind(action_count: usize) -> Result<Self> {
        if action_count == 0 {
            return Err(Error::InvalidModel { reason: "the model has no action".into() });
        }
        let mut g = PolicyGraph {
            fingerprint: None,
            action_count,
            default_start: 0,
            start: Vec::new(),
            nodes: Vec::new(),
            index: Vec::new(),
            start_index: HashMap::new(),
            signatures: HashMap::new(),
        };
        for a in 0..action_count {
            g.insert_unchecked(GraphNode { action: a, edges: Vec::new(), default: a });
        }
        Ok(g)
    }

    fn insert_unchecked(&mut self, node: GraphNode<O>) -> NodeId {
        let index = node.edges.iter().cloned().collect();
        self.insert_indexed(node, index)
    }

    fn insert_indexed(&mut self, node: GraphNode<O>, index: HashMap<O, NodeId>) -> NodeId {
        let id = self.nodes.len();
        self.index.push((node.edges.len() > SCAN_EDGES).then(|| Box::new(index)));
        self.signatures.entry(signature(&node)).or_default().push(id);
        self.nodes.push(node);
        id
    }

    /// The fingerprint of the model the graph was solved for, when it was recorded.
    pub fn fingerprint(&self) -> Option<&ModelFingerprint> {
        self.fingerprint.as_ref()
    }

    /// Record (or with `None` forget) the fingerprint of the model the graph was solved for; it is
    /// written with the graph and checked by [`PolicyGraph::check_fingerprint`].
    ///
    /// # Errors
    /// [`Error::InvalidGraph`] when the fingerprint's action count is not the graph's.
    pub fn set_fingerprint(&mut self, fingerprint: Option<ModelFingerprint>) -> Result<()> {
        if let Some(f) = &fingerprint
            && f.actions != self.action_count
        {
            return Err(Error::InvalidGraph {
                reason: format!("a fingerprint of {} actions for a graph of {} actions", f.actions, self.action_count),
            });
        }
        self.fingerprint = fingerprint;
        Ok(())
    }

    /// Compare the recorded fingerprint with `model`'s: `Ok(true)` when they match, `Ok(false)` when
    /// the graph has none (a policy file written before fingerprints, or a graph built in code).
    ///
    /// ```
    /// use mcvi_solver::{PolicyGraph, graph::ModelFingerprint};
    /// let tiger = ModelFingerprint::of_finite(&pomdp_core::models::tiger());
    /// let mut g: PolicyGraph<usize> = PolicyGraph::blind(3).unwrap();
    /// assert_eq!(g.check_fingerprint(&tiger).unwrap(), false);
    /// g.set_fingerprint(Some(tiger)).unwrap();
    /// assert_eq!(g.check_fingerprint(&tiger).unwrap(), true);
    /// let other = ModelFingerprint { names: 7, ..tiger };
    /// assert!(g.check_fingerprint(&other).unwrap_err().to_string().contains("fnv1a:0000000000000007"));
    /// ```
    ///
    /// # Errors
    /// [`Error::FingerprintMismatch`] naming both fingerprints.
    pub fn check_fingerprint(&self, model: &ModelFingerprint) -> Result<bool> {
        match &self.fingerprint {
            None => Ok(false),
            Some(f) if f == model => Ok(true),
            Some(f) => Err(Error::FingerprintMismatch { graph: *f, model: *model }),
        }
    }

    /// Add a node whose successors are existing nodes, or return the existing node identical to it
    /// (same action, same default, same edges in any order). The boolean says whether it is new.
    ///
    /// # Errors
    /// [`Error::InvalidGraph`] when the action or a successor is out of range.
    pub fn add_node(&mut self, node: GraphNode<O>) -> Result<(NodeId, bool)> {
        let n = self.nodes.len();
        if node.action >= self.action_count || node.default >= n || node.edges.iter().any(|e| e.1 >= n) {
            return Err(Error::InvalidGraph {
                reason: format!("a new node must take one of {} actions and point at nodes 0..{n}", self.action_count),
            });
        }
        if let Some(ids) = self.signatures.get(&signature(&node)) {
            for &id in ids {
                let old = &self.nodes[id];
                if old.action == node.action
                    && old.default == node.default
                    && old.edges.len() == node.edges.len()
                    && node.edges.iter().all(|(o, v)| self.edge(id, o) == Some(*v))
                {
                    return Ok((id, false));
                }
            }
        }
        Ok((self.insert_unchecked(node), true))
    }

    /// Set the start nodes: one per initial observation, and the default start for any other (or for
    /// models without an initial observation).
    ///
    /// # Panics
    /// Never for indices in range; out-of-range indices are an internal invariant checked in debug.
    pub(crate) fn set_start(&mut self, start: Vec<(O, NodeId)>, default_start: NodeId) {
        debug_assert!(default_start < self.nodes.len());
        self.start_index = start.iter().cloned().collect();
        self.start = start;
        self.default_start = default_start;
    }

    /// The number of nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether the graph has no node (never true for a constructed graph).
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The number of actions of the model the graph was built for.
    pub fn action_count(&self) -> usize {
        self.action_count
    }

    /// The nodes, indexed by [`NodeId`].
    pub fn nodes(&self) -> &[GraphNode<O>] {
        &self.nodes
    }

    /// Node `id`.
    ///
    /// # Panics
    /// When `id` is not a node.
    pub fn node(&self, id: NodeId) -> &GraphNode<O> {
        &self.nodes[id]
    }

    /// The start nodes by initial observation.
    pub fn start_nodes(&self) -> &[(O, NodeId)] {
        &self.start
    }

    /// The default start node.
    pub fn default_start(&self) -> NodeId {
        self.default_start
    }

    /// The node to start in, given the initial observation (if the model has one).
    pub fn start_node(&self, initial_observation: Option<&O>) -> NodeId {
        initial_observation.and_then(|o| self.start_index.get(o).copied()).unwrap_or(self.default_start)
    }

    /// The successor of `node` after `observation` (the default edge when it has none for it).
    ///
    /// # Panics
    /// When `node` is not a node.
    #[inline]
    pub fn next(&self, node: NodeId, observation: &O) -> NodeId {
        self.edge(node, observation).unwrap_or(self.nodes[node].default)
    }

    /// The labelled edge of `node` for `observation`, if it has one.
    #[inline]
    fn edge(&self, node: NodeId, observation: &O) -> Option<NodeId> {
        match &self.index[node] {
            Some(map) => map.get(observation).copied(),
            None => self.nodes[node].edges.iter().find(|e| e.0 == *observation).map(|e| e.1),
        }
    }

    /// Check that the graph fits `model`: the same number of actions.
    ///
    /// # Errors
    /// [`Error::InvalidGraph`] naming both counts.
    pub fn check_model<M: Pomdp<Observation = O> + ?Sized>(&self, model: &M) -> Result<()> {
        if model.actions().len() != self.action_count {
            return Err(Error::InvalidGraph {
                reason: format!(
                    "the graph was built for {} actions but the model has {}",
                    self.action_count,
                    model.actions().len()
                ),
            });
        }
        Ok(())
    }

    /// One sample of α_node(state): execute the graph from `node` in `state` for at most `horizon`
    /// steps (fewer when a terminal state is reached) and return Σ_t γ^t r_t.
    ///
    /// ```
    /// use mcvi_solver::PolicyGraph;
    /// use pomdp_core::FiniteModel;
    /// // One state, one action paying 1 per step, discount 1/2.
    /// let m = FiniteModel::from_dense(&[vec![vec![1.0]]], &[vec![vec![1.0]]], &[vec![1.0]], vec![1.0], 0.5).unwrap();
    /// let g = PolicyGraph::blind(1).unwrap();
    /// let mut rng = pomdp_core::rng::stream(0, 0);
    /// assert_eq!(g.simulate(&m, 0, &0, 3, &mut rng), 1.75);
    /// ```
    pub fn simulate<M, R>(&self, model: &M, node: NodeId, state: &M::State, horizon: usize, rng: &mut R) -> f64
    where
        M: Generative<Observation = O> + ?Sized,
        R: Rng + ?Sized,
    {
        if horizon == 0 || model.is_terminal(state) {
            return 0.0;
        }
        let gamma = model.discount();
        let actions = model.actions();
        let mut node = node;
        let mut step = model.step(state, &actions[self.nodes[node].action], rng);
        let mut total = step.reward;
        let mut weight = gamma;
        for _ in 1..horizon {
            if step.terminal {
                break;
            }
            node = self.next(node, &step.observation);
            let next = model.step(&step.next, &actions[self.nodes[node].action], rng);
            total += weight * next.reward;
            weight *= gamma;
            step = next;
        }
        total
    }
}

impl<O: Clone + Eq + Hash + Debug> PolicyGraph<O> {
    /// A graph from its parts, every index checked: `nodes` (each node's action below
    /// `action_count`, each edge and default to a node of `nodes`, no observation twice in one node's
    /// edges), the start nodes by initial observation (no observation twice) and the default start.
    ///
    /// `action_count` is the number of actions of the model (it may exceed every action the nodes
    /// use, so it cannot be inferred from them). Identical nodes are kept apart: ids are as given.
    ///
    /// ```
    /// use mcvi_solver::{GraphNode, PolicyGraph};
    /// // Listen (0) until the observation says "left" (0), then open the right door (2), forever.
    /// let nodes = vec![
    ///     GraphNode { action: 0, edges: vec![(0, 1)], default: 0 },
    ///     GraphNode { action: 2, edges: vec![], default: 1 },
    /// ];
    /// let g = PolicyGraph::from_parts(3, nodes.clone(), vec![], 0).unwrap();
    /// assert_eq!((g.next(0, &0), g.next(0, &1), g.next(1, &0)), (1, 0, 1));
    /// // An edge to a node that does not exist, or the same observation twice, is refused.
    /// let mut bad = nodes.clone();
    /// bad[0].edges.push((1, 5));
    /// assert!(PolicyGraph::from_parts(3, bad, vec![], 0).is_err());
    /// let mut twice = nodes;
    /// twice[0].edges.push((0, 0));
    /// let err = PolicyGraph::from_parts(3, twice, vec![], 0).unwrap_err();
    /// assert!(err.to_string().contains("node 0: observation 0 appears twice"), "{err}");
    /// ```
    ///
    /// # Errors
    /// [`Error::InvalidGraph`] naming the node (or the start list) and the offending index or
    /// observation; also for a graph without nodes.
    pub fn from_parts(
        action_count: usize,
        nodes: Vec<GraphNode<O>>,
        start: Vec<(O, NodeId)>,
        default_start: NodeId,
    ) -> Result<Self> {
        let n = nodes.len();
        let bad = |reason: String| Err(Error::InvalidGraph { reason });
        if n == 0 {
            return bad("the graph has no node".into());
        }
        if default_start >= n {
            return bad(format!("the default start {default_start} is not a node (the nodes are 0..{n})"));
        }
        let start_index = unique_index(&start, n, &|| "the start nodes".to_string())?;
        let mut g = PolicyGraph {
            fingerprint: None,
            action_count,
            default_start,
            start,
            nodes: Vec::with_capacity(n),
            index: Vec::with_capacity(n),
            start_index,
            signatures: HashMap::new(),
        };
        for (id, node) in nodes.into_iter().enumerate() {
            if node.action >= action_count {
                return bad(format!("node {id} takes action {} but the model has {action_count} actions", node.action));
            }
            if node.default >= n {
                return bad(format!(
                    "node {id}: the default edge leads to node {}, but the nodes are 0..{n}",
                    node.default
                ));
            }
            let index = unique_index(&node.edges, n, &|| format!("node {id}"))?;
            g.insert_indexed(node, index);
        }
        Ok(g)
    }

    /// The same graph over other observations: every edge and start label `o` becomes `f(o)` (to
    /// strip a wrapper's observation type, say). Node ids, actions and defaults are kept; the
    /// fingerprint is dropped, since the graph now fits another model (record its fingerprint with
    /// [`PolicyGraph::set_fingerprint`]).
    ///
    /// ```
    /// use mcvi_solver::{GraphNode, PolicyGraph};
    /// // Observations wrapped as (budget left, reading); the reading alone drives the graph.
    /// let nodes = vec![
    ///     GraphNode { action: 0, edges: vec![((3u8, 'l'), 1), ((3u8, 'r'), 0)], default: 0 },
    ///     GraphNode { action: 1, edges: vec![], default: 1 },
    /// ];
    /// let g = PolicyGraph::from_parts(2, nodes, vec![((3u8, 'l'), 1)], 0).unwrap();
    /// let plain: PolicyGraph<char> = g.map_observations(|o| o.1).unwrap();
    /// assert_eq!(plain.next(0, &'l'), 1);
    /// assert_eq!(plain.start_node(Some(&'l')), 1);
    /// // Two observations that become one but lead to different nodes cannot be merged.
    /// assert!(g.map_observations(|_| ()).is_err());
    /// ```
    ///
    /// # Errors
    /// [`Error::InvalidGraph`] when two observations of one node (or of the start list) map to the
    /// same new observation but lead to different nodes; when they lead to the same node they merge.
    pub fn map_observations<P, F>(&self, mut f: F) -> Result<PolicyGraph<P>>
    where
        P: Clone + Eq + Hash + Debug,
        F: FnMut(&O) -> P,
    {
        fn relabel<O: Debug, P: Eq + Hash + Clone + Debug>(
            pairs: &[(O, NodeId)],
            f: &mut impl FnMut(&O) -> P,
            owner: &dyn Fn() -> String,
        ) -> Result<Vec<(P, NodeId)>> {
            let mut seen: HashMap<P, (usize, NodeId)> = HashMap::with_capacity(pairs.len());
            let mut out = Vec::with_capacity(pairs.len());
            for (k, (o, v)) in pairs.iter().enumerate() {
                let p = f(o);
                match seen.entry(p.clone()) {
                    Entry::Occupied(e) if e.get().1 == *v => {}
                    Entry::Occupied(e) => {
                        let (first, w) = *e.get();
                        return Err(Error::InvalidGraph {
                            reason: format!(
                                "{}: observations {:?} and {o:?} both become {p:?} but lead to nodes {w} and {v}",
                                owner(),
                                pairs[first].0
                            ),
                        });
                    }
                    Entry::Vacant(e) => {
                        e.insert((k, *v));
                        out.push((p, *v));
                    }
                }
            }
            Ok(out)
        }
        let start = relabel(&self.start, &mut f, &|| "the start nodes".to_string())?;
        let mut nodes = Vec::with_capacity(self.nodes.len());
        for (id, node) in self.nodes.iter().enumerate() {
            let edges = relabel(&node.edges, &mut f, &|| format!("node {id}"))?;
            nodes.push(GraphNode { action: node.action, edges, default: node.default });
        }
        PolicyGraph::from_parts(self.action_count, nodes, start, self.default_start)
    }

    /// Check every observation label of the graph (edges and start nodes) with `valid`, for example
    /// `|o| *o < model.observation_count()` for an explicit model.
    ///
    /// # Errors
    /// [`Error::InvalidGraph`] naming the first node (or the start list) with an invalid observation.
    pub fn check_observations(&self, valid: impl Fn(&O) -> bool) -> Result<()> {
        if let Some((o, _)) = self.start.iter().find(|(o, _)| !valid(o)) {
            return Err(Error::InvalidGraph {
                reason: format!("the start nodes name observation {o:?}, which the model does not have"),
            });
        }
        for (id, node) in self.nodes.iter().enumerate() {
            if let Some((o, _)) = node.edges.iter().find(|(o, _)| !valid(o)) {
                return Err(Error::InvalidGraph {
                    reason: format!("node {id} has an edge for observation {o:?}, which the model does not have"),
                });
            }
        }
        Ok(())
    }
}

impl PolicyGraph<usize> {
    /// Check that the graph fits an explicit model: the same number of actions
    /// ([`PolicyGraph::check_model`]) and only observations below its observation count.
    ///
    /// # Errors
    /// [`Error::InvalidGraph`] naming what does not fit.
    pub fn check_explicit<M: Explicit + ?Sized>(&self, model: &M) -> Result<()> {
        self.check_model(model)?;
        let count = model.observation_count();
        self.check_observations(|o| *o < count).map_err(|e| match e {
            Error::InvalidGraph { reason } => {
                Error::InvalidGraph { reason: format!("{reason} (its observations are 0..{count})") }
            }
            other => other,
        })
    }
}

impl<O: Clone + Eq + Hash + Serialize> PolicyGraph<O> {
    /// The graph as pretty-printed JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_else(|e| unreachable!("a policy graph always serialises: {e}"))
    }
}

impl<O: Clone + Eq + Hash + Debug + for<'de> Deserialize<'de>> PolicyGraph<O> {
    /// A graph from JSON, with every index checked.
    ///
    /// # Errors
    /// [`Error::PolicyFile`] (with an empty path) for malformed JSON or a graph that fails the checks,
    /// naming the line and column.
    pub fn from_json(text: &str) -> Result<Self> {
        serde_json::from_str(text).map_err(|e| {
            // serde_json appends " at line L column C"; the place has its own fields.
            let mut message = e.to_string();
            let suffix = format!(" at line {} column {}", e.line(), e.column());
            if e.line() > 0 && message.ends_with(&suffix) {
                message.truncate(message.len() - suffix.len());
            }
            Error::PolicyFile { path: Default::default(), line: e.line(), column: e.column(), message }
        })
    }
}

impl<O: Clone + Eq + Hash> PolicyGraph<O> {
    /// A Graphviz DOT rendering: one box per node labelled with its action, one arrow per edge
    /// labelled with its observation, dashed arrows for default edges, and the start edges from a
    /// point node.
    ///
    /// ```
    /// use mcvi_solver::PolicyGraph;
    /// let g: PolicyGraph<usize> = PolicyGraph::blind(2).unwrap();
    /// let dot = g.to_dot(|a| format!("a{a}"), |o| format!("o{o}"));
    /// assert!(dot.starts_with("digraph policy {"));
    /// assert!(dot.contains("n1 [label=\"1: a1\"]"));
    /// ```
    pub fn to_dot(&self, action_name: impl Fn(usize) -> String, observation_name: impl Fn(&O) -> String) -> String {
        use std::fmt::Write;
        let esc = |s: String| s.replace('\\', "\\\\").replace('"', "\\\"");
        let mut out = String::from("digraph policy {\n  rankdir=LR;\n  node [shape=box];\n  start [shape=point];\n");
        for (id, node) in self.nodes.iter().enumerate() {
            let _ = writeln!(out, "  n{id} [label=\"{id}: {}\"];", esc(action_name(node.action)));
        }
        for (o, v) in &self.start {
            let _ = writeln!(out, "  start -> n{v} [label=\"{}\"];", esc(observation_name(o)));
        }
        let _ = writeln!(out, "  start -> n{} [style=dashed];", self.default_start);
        for (id, node) in self.nodes.iter().enumerate() {
            for (o, v) in &node.edges {
                let _ = writeln!(out, "  n{id} -> n{v} [label=\"{}\"];", esc(observation_name(o)));
            }
            let _ = writeln!(out, "  n{id} -> n{} [style=dashed];", node.default);
        }
        out.push_str("}\n");
        out
    }

    /// The nodes reachable from the start nodes (sorted), the part of the graph a controller can visit.
    pub fn reachable(&self) -> Vec<NodeId> {
        let mut seen = vec![false; self.nodes.len()];
        let mut stack: Vec<NodeId> = self.start.iter().map(|e| e.1).chain([self.default_start]).collect();
        while let Some(v) = stack.pop() {
            if !std::mem::replace(&mut seen[v], true) {
                stack.extend(self.nodes[v].edges.iter().map(|e| e.1));
                stack.push(self.nodes[v].default);
            }
        }
        (0..self.nodes.len()).filter(|&v| seen[v]).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identical_nodes_are_merged_whatever_the_edge_order() {
        let mut g: PolicyGraph<u8> = PolicyGraph::blind(2).unwrap();
        let (a, new_a) = g.add_node(GraphNode { action: 1, edges: vec![(3, 0), (4, 1)], default: 0 }).unwrap();
        let (b, new_b) = g.add_node(GraphNode { action: 1, edges: vec![(4, 1), (3, 0)], default: 0 }).unwrap();
        assert!(new_a && !new_b);
        assert_eq!(a, b);
        let (c, new_c) = g.add_node(GraphNode { action: 1, edges: vec![(4, 1), (3, 1)], default: 0 }).unwrap();
        assert!(new_c && c != a);
        assert_eq!(g.next(a, &4), 1);
        assert_eq!(g.next(a, &9), 0);
    }

    #[test]
    fn out_of_range_nodes_are_rejected() {
        let mut g: PolicyGraph<u8> = PolicyGraph::blind(2).unwrap();
        assert!(g.add_node(GraphNode { action: 2, edges: vec![], default: 0 }).is_err());
        assert!(g.add_node(GraphNode { action: 0, edges: vec![(1, 5)], default: 0 }).is_err());
        assert!(g.add_node(GraphNode { action: 0, edges: vec![], default: 2 }).is_err());
        assert!(PolicyGraph::<u8>::blind(0).is_err());
    }

    #[test]
    fn start_nodes_and_reachability() {
        let mut g: PolicyGraph<u8> = PolicyGraph::blind(3).unwrap();
        let (v, _) = g.add_node(GraphNode { action: 0, edges: vec![(1, 2)], default: 0 }).unwrap();
        g.set_start(vec![(7, v)], 1);
        assert_eq!(g.start_node(Some(&7)), v);
        assert_eq!(g.start_node(Some(&8)), 1);
        assert_eq!(g.start_node(None), 1);
        assert_eq!(g.reachable(), vec![0, 1, 2, 3]);
        g.set_start(vec![], 2);
        assert_eq!(g.reachable(), vec![2]);
        let back: PolicyGraph<u8> = PolicyGraph::from_json(&g.to_json()).unwrap();
        assert_eq!(back, g);
    }

    /// The JSON of a small graph over `usize` with the given start list and first node's edges.
    fn json(start: &str, edges: &str, default: usize) -> String {
        format!(
            r#"{{"action_count": 2, "default_start": 0, "start": {start},
               "nodes": [{{"action": 0, "edges": {edges}, "default": {default}}},
                         {{"action": 1, "edges": [], "default": 1}}]}}"#
        )
    }

    fn reason(text: &str) -> String {
        PolicyGraph::<usize>::from_json(text).unwrap_err().to_string()
    }

    #[test]
    fn deserialisation_refuses_bad_graphs_naming_the_problem() {
        assert!(PolicyGraph::<usize>::from_json(&json("[[0, 1]]", "[[0, 1], [1, 0]]", 0)).is_ok());
        let r = reason(&json("[]", "[[0, 1], [0, 0]]", 0));
        assert!(r.contains("node 0: observation 0 appears twice"), "{r}");
        let r = reason(&json("[[3, 1], [3, 0]]", "[]", 0));
        assert!(r.contains("the start nodes: observation 3 appears twice"), "{r}");
        let r = reason(&json("[]", "[[4, 9]]", 0));
        assert!(r.contains("node 0: observation 4 leads to node 9"), "{r}");
        let r = reason(&json("[[1, 2]]", "[]", 0));
        assert!(r.contains("the start nodes: observation 1 leads to node 2"), "{r}");
        let r = reason(&json("[]", "[]", 2));
        assert!(r.contains("node 0: the default edge leads to node 2"), "{r}");
        let r = reason(
            r#"{"action_count": 1, "default_start": 0, "start": [], "nodes": [{"action": 1, "edges": [], "default": 0}]}"#,
        );
        assert!(r.contains("node 0 takes action 1 but the model has 1 actions"), "{r}");
        let r = reason(r#"{"action_count": 1, "default_start": 0, "start": [], "nodes": []}"#);
        assert!(r.contains("no node"), "{r}");
        let r = reason(
            r#"{"action_count": 1, "default_start": 3, "start": [], "nodes": [{"action": 0, "edges": [], "default": 0}]}"#,
        );
        assert!(r.contains("default start 3"), "{r}");
    }

    #[test]
    fn fingerprints_round_trip_and_must_agree_with_the_action_count() {
        let tiger = pomdp_core::models::tiger();
        let f = ModelFingerprint::of_finite(&tiger);
        let mut g: PolicyGraph<usize> = PolicyGraph::blind(3).unwrap();
        g.set_fingerprint(Some(f)).unwrap();
        let text = g.to_json();
        assert!(text.contains(&format!("fnv1a:{:016x}", f.names)), "{text}");
        let back = PolicyGraph::<usize>::from_json(&text).unwrap();
        assert_eq!(back.fingerprint(), Some(&f));
        assert_eq!(back, g);
        // Files without one still read; a fingerprint of another action count is refused.
        let plain: PolicyGraph<usize> =
            PolicyGraph::from_json(&PolicyGraph::<usize>::blind(3).unwrap().to_json()).unwrap();
        assert_eq!(plain.fingerprint(), None);
        let wrong = text.replace("\"actions\": 3", "\"actions\": 4");
        assert_ne!(wrong, text);
        assert!(reason(&wrong).contains("fingerprint says 4 actions but action_count is 3"));
        assert!(g.set_fingerprint(Some(ModelFingerprint { actions: 2, ..f })).is_err());
        let bad_hash = text.replace(&format!("fnv1a:{:016x}", f.names), "fnv1a:xyz");
        assert!(reason(&bad_hash).contains("16 hex digits"));
    }

    #[test]
    fn fingerprints_tell_names_and_counts_apart() {
        let tiger = pomdp_core::models::tiger(); // built in code: no names
        let counted = ModelFingerprint::of_finite(&tiger);
        assert_eq!(counted, ModelFingerprint::of_explicit(&tiger, None));
        let actions = |a: [&str; 3]| Names { actions: Some(a.map(String::from).to_vec()), ..Names::default() };
        let named = ModelFingerprint::of_explicit(&tiger, Some(&actions(["listen", "open-left", "open-right"])));
        assert_ne!(named, counted);
        let swapped = ModelFingerprint::of_explicit(&tiger, Some(&actions(["listen", "open-right", "open-left"])));
        assert_ne!(named, swapped);
        // Moving a character from one name to the next changes the hash (names are length-prefixed).
        let split = |a: &str, b: &str| Names { states: Some(vec![a.into(), b.into()]), ..Names::default() };
        assert_ne!(
            ModelFingerprint::of_explicit(&tiger, Some(&split("ab", "c"))),
            ModelFingerprint::of_explicit(&tiger, Some(&split("a", "bc")))
        );
    }

    #[test]
    fn observations_outside_the_model_are_named() {
        let tiger = pomdp_core::models::tiger();
        let g = PolicyGraph::<usize>::from_json(&json("[]", "[[0, 1], [7, 0]]", 0)).unwrap();
        let g3 = PolicyGraph::from_parts(3, g.nodes().to_vec(), vec![], 0).unwrap();
        let err = g3.check_explicit(&tiger).unwrap_err().to_string();
        assert!(err.contains("node 0 has an edge for observation 7") && err.contains("0..2"), "{err}");
        let ok = PolicyGraph::from_parts(3, vec![GraphNode { action: 2, edges: vec![(1, 0)], default: 0 }], vec![], 0)
            .unwrap();
        ok.check_explicit(&tiger).unwrap();
        assert!(g.check_explicit(&tiger).unwrap_err().to_string().contains("actions"));
    }

    proptest::proptest! {
        /// Whatever the text, reading a policy file returns a graph or an error, never a panic; and a
        /// graph read is one whose indices all resolve.
        #[test]
        fn arbitrary_policy_text_never_panics(
            text in proptest::string::string_regex(r#"[\[\]{}0-9,:" a-z_-]{0,200}"#).unwrap(),
            mutation in 0usize..400,
            byte in 0u8..128,
        ) {
            let _ = PolicyGraph::<usize>::from_json(&text);
            // A valid file with one byte replaced.
            let mut good = json("[[0, 1]]", "[[0, 1], [1, 0]]", 0).into_bytes();
            let at = mutation % good.len();
            good[at] = byte;
            if let Ok(g) = PolicyGraph::<usize>::from_json(&String::from_utf8_lossy(&good)) {
                for v in 0..g.len() {
                    for o in 0..4 {
                        proptest::prop_assert!(g.next(v, &o) < g.len());
                    }
                    proptest::prop_assert!(g.node(v).action < g.action_count());
                }
                proptest::prop_assert!(g.start_node(Some(&0)) < g.len() && g.default_start() < g.len());
            }
        }

        /// from_parts accepts exactly the graphs whose indices are in range and keys unique, and then
        /// executes as the parts say; map_observations with an injective map changes nothing but labels.
        #[test]
        fn from_parts_checks_and_maps(
            raw in proptest::collection::vec(
                (0usize..4, proptest::collection::vec((0u8..5, 0usize..7), 0..5), 0usize..7),
                1..6,
            ),
            start in proptest::collection::vec((0u8..5, 0usize..7), 0..4),
            default_start in 0usize..7,
        ) {
            let n = raw.len();
            let nodes: Vec<GraphNode<u8>> =
                raw.into_iter().map(|(action, edges, default)| GraphNode { action, edges, default }).collect();
            let unique = |pairs: &[(u8, usize)]| {
                let mut keys: Vec<u8> = pairs.iter().map(|p| p.0).collect();
                keys.sort_unstable();
                keys.windows(2).all(|w| w[0] != w[1])
            };
            let valid = default_start < n
                && start.iter().all(|e| e.1 < n)
                && unique(&start)
                && nodes.iter().all(|v| v.action < 3 && v.default < n && v.edges.iter().all(|e| e.1 < n) && unique(&v.edges));
            let built = PolicyGraph::from_parts(3, nodes.clone(), start.clone(), default_start);
            proptest::prop_assert_eq!(built.is_ok(), valid);
            if let Ok(g) = built {
                for (id, v) in nodes.iter().enumerate() {
                    for o in 0u8..6 {
                        let want = v.edges.iter().find(|e| e.0 == o).map_or(v.default, |e| e.1);
                        proptest::prop_assert_eq!(g.next(id, &o), want);
                    }
                }
                let mapped = g.map_observations(|o| u16::from(*o) + 100).unwrap();
                for id in 0..n {
                    for o in 0u8..6 {
                        proptest::prop_assert_eq!(mapped.next(id, &(u16::from(o) + 100)), g.next(id, &o));
                    }
                }
                for o in 0u8..6 {
                    proptest::prop_assert_eq!(mapped.start_node(Some(&(u16::from(o) + 100))), g.start_node(Some(&o)));
                }
                let back: PolicyGraph<u8> = PolicyGraph::from_json(&g.to_json()).unwrap();
                proptest::prop_assert_eq!(back, g);
            }
        }
    }
}
