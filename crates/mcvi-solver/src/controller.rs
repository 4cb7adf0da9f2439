//! Executing a policy graph online: constant work per step.

use std::hash::Hash;
use std::sync::Arc;

use pomdp_core::{Policy, Pomdp};
use rand::Rng;

use crate::graph::{NodeId, PolicyGraph};

/// A [`Policy`] that executes a [`PolicyGraph`]: it starts in the start node for the initial
/// observation, takes the current node's action and follows the edge of each observation (one hash
/// lookup per step; no belief is kept).
///
/// Clones share the graph, so [`pomdp_core::sim::evaluate`] can hand one to every episode cheaply.
///
/// # Panics
/// [`Policy::act`] panics when the graph has more actions than the model: build the controller of a
/// loaded graph with [`GraphController::for_model`], which checks, or check it with
/// [`PolicyGraph::check_model`] first.
///
/// ```
/// use mcvi_solver::{GraphController, PolicyGraph};
/// use pomdp_core::{FiniteModel, sim};
/// let m = FiniteModel::from_dense(&[vec![vec![1.0]]], &[vec![vec![1.0]]], &[vec![1.0]], vec![1.0], 0.5).unwrap();
/// let controller = GraphController::new(PolicyGraph::blind(1).unwrap());
/// let e = sim::evaluate(&m, &controller, &sim::EvalParams { episodes: 4, max_steps: 60, seed: 0 }.check().unwrap()).unwrap();
/// assert!((e.mean - 2.0).abs() < 1e-12);
/// ```
#[derive(Debug, Clone)]
pub struct GraphController<O> {
    graph: Arc<PolicyGraph<O>>,
    current: NodeId,
}

impl<O: Clone + Eq + Hash> GraphController<O> {
    /// A controller for `graph`, positioned at its default start.
    pub fn new(graph: PolicyGraph<O>) -> Self {
        Self::shared(Arc::new(graph))
    }

    /// A controller for `graph` after checking that it fits `model` (the same number of actions), so
    /// that [`Policy::act`] cannot fail.
    ///
    /// ```
    /// use mcvi_solver::{GraphController, PolicyGraph};
    /// let tiger = pomdp_core::models::tiger();
    /// assert!(GraphController::for_model(PolicyGraph::blind(3).unwrap(), &tiger).is_ok());
    /// let err = GraphController::for_model(PolicyGraph::<usize>::blind(4).unwrap(), &tiger).unwrap_err();
    /// assert!(err.to_string().contains("4 actions but the model has 3"), "{err}");
    /// ```
    ///
    /// # Errors
    /// [`crate::Error::InvalidGraph`] naming both action counts.
    pub fn for_model<M: Pomdp<Observation = O> + ?Sized>(graph: PolicyGraph<O>, model: &M) -> crate::Result<Self> {
        graph.check_model(model)?;
        Ok(Self::new(graph))
    }

    /// A controller for a shared graph.
    pub fn shared(graph: Arc<PolicyGraph<O>>) -> Self {
        let current = graph.default_start();
        GraphController { graph, current }
    }

    /// The node the controller is in.
    pub fn current(&self) -> NodeId {
        self.current
    }

    /// The graph.
    pub fn graph(&self) -> &PolicyGraph<O> {
        &self.graph
    }
}

impl<M, O> Policy<M> for GraphController<O>
where
    M: Pomdp<Observation = O> + ?Sized,
    O: Clone + Eq + Hash,
{
    fn reset<R: Rng + ?Sized>(
        &mut self,
        _model: &M,
        initial_observation: Option<&O>,
        _rng: &mut R,
    ) -> pomdp_core::Result<()> {
        self.current = self.graph.start_node(initial_observation);
        Ok(())
    }

    fn act<R: Rng + ?Sized>(&mut self, model: &M, _rng: &mut R) -> M::Action {
        model.actions()[self.graph.node(self.current).action].clone()
    }

    fn observe<R: Rng + ?Sized>(
        &mut self,
        _model: &M,
        _action: &M::Action,
        observation: &O,
        _rng: &mut R,
    ) -> pomdp_core::Result<()> {
        self.current = self.graph.next(self.current, observation);
        Ok(())
    }
}
