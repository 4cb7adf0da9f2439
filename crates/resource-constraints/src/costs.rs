//! Cost functions c_i(s, a): what each action consumes of each resource.
//!
//! A cost function pushes one cost per resource into a vector (cleared before each call). Three forms
//! are provided:
//!
//! - any closure `Fn(&M, &M::State, &M::Action, &mut Vec<f64>)` (the model is passed so that a cost
//!   can read the model's geometry, for example the Dubins distance between two view positions);
//! - [`FromVisible`], a closure over the *visible* part of a [`MixedObservable`] state, which is what a
//!   budgeted mixed-observability model needs to deduct costs inside [`MixedObservable::next_visible`];
//! - [`ActionCosts`], a table of fixed costs per action (one per observation, memory units per
//!   sensor, bits per quantiser), whose shape is checked when it is built.
//!
//! # Wrong arity and invalid values
//! Nothing in the type system fixes the number of costs a closure pushes, so the wrappers check it
//! (and that every cost is finite, non-negative and whole for an integer resource) every time they
//! compute costs. They report a violation as a typed error wherever they can return one
//! ([`crate::Budgeted::try_step`], [`crate::Budgeted::check_costs`], [`crate::Budgeted::probe_costs`]);
//! inside [`pomdp_core::Generative::step`], which cannot fail, see the wrapper's documentation.

use pomdp_core::{Generative, MixedObservable, Pomdp};
use rand::{Rng, RngExt};

use crate::{Error, Result};

/// c(s, a): the costs of taking `action` in `state`, one per resource, pushed into `out` (which the
/// caller has cleared).
///
/// Implemented by every closure `Fn(&M, &M::State, &M::Action, &mut Vec<f64>)`, by [`FromVisible`]
/// and by [`ActionCosts`].
///
/// ```
/// use pomdp_core::FiniteModel;
/// use resource_constraints::Costs;
/// let m = FiniteModel::from_dense(&[vec![vec![1.0]]], &[vec![vec![1.0]]], &[vec![0.0]], vec![1.0], 1.0).unwrap();
/// // Two resources: 2.5 m of travel and one observation.
/// let c = |_: &FiniteModel, _: &usize, _: &usize, out: &mut Vec<f64>| out.extend([2.5, 1.0]);
/// let mut out = Vec::new();
/// c.costs(&m, &0, &0, &mut out);
/// assert_eq!(out, vec![2.5, 1.0]);
/// ```
pub trait Costs<M: Pomdp + ?Sized> {
    /// Push the costs of `action` in `state` into `out`, one per resource, in the resources' order.
    fn costs(&self, model: &M, state: &M::State, action: &M::Action, out: &mut Vec<f64>);

    /// Check what can be checked without a state: the wrappers call it when they are built. The
    /// default (for closures) checks nothing; [`ActionCosts`] checks its whole table against the
    /// resources (one cost per resource, valid for the resource's kind).
    ///
    /// # Errors
    /// [`Error::TableShape`], [`Error::CostArity`] or [`Error::InvalidCost`].
    fn validate(&self, model: &M, resources: &[crate::Resource]) -> Result<()> {
        let _ = (model, resources);
        Ok(())
    }
}

impl<M, F> Costs<M> for F
where
    M: Pomdp + ?Sized,
    F: Fn(&M, &M::State, &M::Action, &mut Vec<f64>),
{
    fn costs(&self, model: &M, state: &M::State, action: &M::Action, out: &mut Vec<f64>) {
        self(model, state, action, out)
    }
}

/// Costs that depend on the visible part of a mixed-observability state only, as the paper's do (the
/// distance of a move depends on the current view position, the memory of an observation on the
/// sensor).
///
/// Contract: `costs(m, s, a)` equals `visible_costs(m, &m.visible(s), a)`. [`FromVisible`] and
/// [`ActionCosts`] satisfy it by construction.
pub trait VisibleCosts<M: MixedObservable + ?Sized>: Costs<M> {
    /// Push the costs of `action` from the visible part `visible` into `out`.
    fn visible_costs(&self, model: &M, visible: &M::Visible, action: &M::Action, out: &mut Vec<f64>);
}

/// A cost closure over the visible part of a [`MixedObservable`] state: `FromVisible(|m, v, a, out| ..)`.
///
/// ```
/// use pomdp_core::{Generative, MixedObservable, Pomdp, Step};
/// use resource_constraints::{Costs, FromVisible};
/// # use rand::Rng;
/// // A visible position 0..4 on a line, a hidden coin; moving one step right costs 1.5 m.
/// struct Line { actions: Vec<u8> }
/// impl Pomdp for Line {
///     type State = (u8, usize); type Action = u8; type Observation = u8;
///     fn actions(&self) -> &[u8] { &self.actions }
///     fn discount(&self) -> f64 { 1.0 }
/// }
/// impl Generative for Line {
///     fn initial_state<R: Rng + ?Sized>(&self, _: &mut R) -> (u8, usize) { (0, 0) }
///     fn step<R: Rng + ?Sized>(&self, s: &(u8, usize), _: &u8, _: &mut R) -> Step<(u8, usize), u8> {
///         Step { next: (s.0 + 1, s.1), observation: 0, reward: 0.0, terminal: false }
///     }
/// }
/// impl MixedObservable for Line {
///     type Visible = u8;
///     fn hidden_count(&self) -> usize { 2 }
///     fn visible(&self, s: &(u8, usize)) -> u8 { s.0 }
///     fn hidden(&self, s: &(u8, usize)) -> usize { s.1 }
///     fn compose(&self, v: &u8, h: usize) -> (u8, usize) { (*v, h) }
///     fn initial_visible(&self, _: Option<&u8>) -> u8 { 0 }
///     fn initial_hidden(&self, _: &u8) -> Vec<f64> { vec![0.5, 0.5] }
///     fn next_visible(&self, v: &u8, _: &u8, _: &u8) -> u8 { v + 1 }
///     fn hidden_likelihood(&self, _: &u8, _: &u8, _: usize, _: &u8) -> f64 { 1.0 }
/// }
/// let line = Line { actions: vec![0] };
/// let costs = FromVisible(|_: &Line, v: &u8, _: &u8, out: &mut Vec<f64>| out.push(if *v < 3 { 1.5 } else { 0.0 }));
/// let mut out = Vec::new();
/// costs.costs(&line, &(1, 1), &0, &mut out);
/// assert_eq!(out, vec![1.5]);
/// ```
#[derive(Debug, Clone, Copy)]
pub struct FromVisible<F>(pub F);

impl<M, F> Costs<M> for FromVisible<F>
where
    M: MixedObservable + ?Sized,
    F: Fn(&M, &M::Visible, &M::Action, &mut Vec<f64>),
{
    fn costs(&self, model: &M, state: &M::State, action: &M::Action, out: &mut Vec<f64>) {
        (self.0)(model, &model.visible(state), action, out)
    }
}

impl<M, F> VisibleCosts<M> for FromVisible<F>
where
    M: MixedObservable + ?Sized,
    F: Fn(&M, &M::Visible, &M::Action, &mut Vec<f64>),
{
    fn visible_costs(&self, model: &M, visible: &M::Visible, action: &M::Action, out: &mut Vec<f64>) {
        (self.0)(model, visible, action, out)
    }
}

/// Fixed costs per action: `table[a][i]` is what action `a` (its index in `model.actions()`)
/// consumes of resource `i`, whatever the state.
///
/// ```
/// use pomdp_core::FiniteModel;
/// use resource_constraints::{ActionCosts, Costs};
/// let t = vec![vec![vec![1.0]]; 2];
/// let o = vec![vec![vec![1.0]]; 2];
/// let m = FiniteModel::from_dense(&t, &o, &[vec![0.0, 0.0]], vec![1.0], 1.0).unwrap();
/// // Two resources; action 0 costs (1, 4), action 1 costs nothing.
/// let table = ActionCosts::new(&m, vec![vec![1.0, 4.0], vec![0.0, 0.0]], 2).unwrap();
/// let mut out = Vec::new();
/// table.costs(&m, &0, &0, &mut out);
/// assert_eq!(out, vec![1.0, 4.0]);
/// // A table whose rows do not have one cost per resource is rejected.
/// assert!(ActionCosts::new(&m, vec![vec![1.0], vec![0.0, 0.0]], 2).is_err());
/// ```
///
/// With the `serde` feature a table is written as `{"table": [[..], ..]}`. Reading checks what can be
/// checked without the model: every row has the same length and every entry is a valid cost (finite,
/// non-negative); the number of rows and the integrality for integer resources are checked when the
/// table is given to [`crate::Budgeted::new`], as for [`ActionCosts::new`].
///
/// ```
/// # #[cfg(feature = "serde")] {
/// use resource_constraints::ActionCosts;
/// let table: ActionCosts = serde_json::from_str(r#"{"table":[[1.0,4.0],[0.0,0.0]]}"#).unwrap();
/// assert_eq!(table.row(0), Some(&[1.0, 4.0][..]));
/// assert!(serde_json::from_str::<ActionCosts>(r#"{"table":[[1.0,4.0],[0.0]]}"#).is_err());
/// assert!(serde_json::from_str::<ActionCosts>(r#"{"table":[[-1.0]]}"#).is_err());
/// # }
/// ```
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize), serde(try_from = "ActionCostsSpec"))]
pub struct ActionCosts {
    table: Vec<Vec<f64>>,
}

/// The unvalidated table of an [`ActionCosts`], read before it is checked.
#[cfg(feature = "serde")]
#[derive(serde::Deserialize)]
struct ActionCostsSpec {
    table: Vec<Vec<f64>>,
}

#[cfg(feature = "serde")]
impl TryFrom<ActionCostsSpec> for ActionCosts {
    type Error = Error;
    fn try_from(spec: ActionCostsSpec) -> Result<Self> {
        let width = spec.table.first().map_or(0, Vec::len);
        for (a, row) in spec.table.iter().enumerate() {
            if row.len() != width {
                return Err(Error::TableShape { what: format!("row {a}"), expected: width, got: row.len() });
            }
            for (i, &c) in row.iter().enumerate() {
                if let Some(reason) = crate::resource::cost_problem(c, crate::ResourceKind::Continuous) {
                    return Err(Error::InvalidCost {
                        resource: format!("#{i}"),
                        action: format!("index {a}"),
                        value: c,
                        reason,
                    });
                }
            }
        }
        Ok(ActionCosts { table: spec.table })
    }
}

impl ActionCosts {
    /// A table for `model`'s actions with `resources` costs per row.
    ///
    /// # Errors
    /// [`Error::TableShape`] when the table does not have one row per action of `model` or a row does
    /// not have `resources` entries; [`Error::InvalidCost`] (resource named `#i`) for a NaN, infinite
    /// or negative entry. Integrality for integer resources is checked when the table is given to
    /// [`crate::Budgeted::new`].
    pub fn new<M: Pomdp + ?Sized>(model: &M, table: Vec<Vec<f64>>, resources: usize) -> Result<Self> {
        let actions = model.actions();
        if table.len() != actions.len() {
            return Err(Error::TableShape {
                what: "rows (one per action)".into(),
                expected: actions.len(),
                got: table.len(),
            });
        }
        for (a, row) in table.iter().enumerate() {
            if row.len() != resources {
                return Err(Error::TableShape { what: format!("row {a}"), expected: resources, got: row.len() });
            }
            for (i, &c) in row.iter().enumerate() {
                if let Some(reason) = crate::resource::cost_problem(c, crate::ResourceKind::Continuous) {
                    return Err(Error::InvalidCost {
                        resource: format!("#{i}"),
                        action: format!("{:?}", actions[a]),
                        value: c,
                        reason,
                    });
                }
            }
        }
        Ok(ActionCosts { table })
    }

    /// The row of action index `a`.
    pub fn row(&self, a: usize) -> Option<&[f64]> {
        self.table.get(a).map(Vec::as_slice)
    }

    fn push<A: PartialEq>(&self, actions: &[A], action: &A, out: &mut Vec<f64>) {
        // An action outside the model's list pushes nothing: the caller's arity check reports it.
        if let Some(row) = actions.iter().position(|x| x == action).and_then(|a| self.table.get(a)) {
            out.extend_from_slice(row);
        }
    }
}

impl<M: Pomdp + ?Sized> Costs<M> for ActionCosts {
    fn costs(&self, model: &M, _state: &M::State, action: &M::Action, out: &mut Vec<f64>) {
        self.push(model.actions(), action, out)
    }

    fn validate(&self, model: &M, resources: &[crate::Resource]) -> Result<()> {
        let actions = model.actions();
        if self.table.len() != actions.len() {
            return Err(Error::TableShape {
                what: "rows (one per action)".into(),
                expected: actions.len(),
                got: self.table.len(),
            });
        }
        for (a, (row, action)) in self.table.iter().zip(actions).enumerate() {
            if row.len() != resources.len() {
                return Err(Error::TableShape { what: format!("row {a}"), expected: resources.len(), got: row.len() });
            }
            crate::resource::check_costs(resources, row, action)?;
        }
        Ok(())
    }
}

impl<M: MixedObservable + ?Sized> VisibleCosts<M> for ActionCosts {
    fn visible_costs(&self, model: &M, _visible: &M::Visible, action: &M::Action, out: &mut Vec<f64>) {
        self.push(model.actions(), action, out)
    }
}

/// Run `rollouts` random walks of up to `depth` steps through `model` (uniform over the available
/// actions) and call `check` on every state visited, the initial ones included: the eager validation
/// behind the wrappers' `probe_costs`.
pub(crate) fn probe_states<M, R>(
    model: &M,
    rollouts: usize,
    depth: usize,
    rng: &mut R,
    mut check: impl FnMut(&M::State) -> Result<()>,
) -> Result<()>
where
    M: Generative + ?Sized,
    R: Rng + ?Sized,
{
    let actions = model.actions();
    for _ in 0..rollouts {
        let mut s = model.initial_state(rng);
        for _ in 0..=depth {
            check(&s)?;
            if model.is_terminal(&s) || actions.is_empty() {
                break;
            }
            let offered: Vec<&M::Action> = actions.iter().filter(|a| model.is_available(&s, a)).collect();
            if offered.is_empty() {
                break;
            }
            let a = offered[rng.random_range(0..offered.len())];
            let step = model.step(&s, a, rng);
            if step.terminal {
                break;
            }
            s = step.next;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use pomdp_core::FiniteModel;

    fn two_actions() -> FiniteModel {
        FiniteModel::from_dense(&vec![vec![vec![1.0]]; 2], &vec![vec![vec![1.0]]; 2], &[vec![0.0, 0.0]], vec![1.0], 1.0)
            .unwrap()
    }

    #[test]
    fn tables_are_checked_when_built() {
        let m = two_actions();
        assert!(matches!(ActionCosts::new(&m, vec![vec![1.0]], 1), Err(Error::TableShape { expected: 2, got: 1, .. })));
        assert!(matches!(
            ActionCosts::new(&m, vec![vec![1.0], vec![f64::INFINITY]], 1),
            Err(Error::InvalidCost { value: f64::INFINITY, .. })
        ));
        let t = ActionCosts::new(&m, vec![vec![1.0], vec![2.0]], 1).unwrap();
        assert_eq!((t.row(1), t.row(2)), (Some(&[2.0][..]), None));
    }

    #[cfg(feature = "serde")]
    #[test]
    fn tables_round_trip_and_are_checked_when_read() {
        let t = ActionCosts::new(&two_actions(), vec![vec![1.0, 0.25], vec![0.0, 3.0]], 2).unwrap();
        let json = serde_json::to_string(&t).unwrap();
        assert_eq!(serde_json::from_str::<ActionCosts>(&json).unwrap(), t);
        let empty: ActionCosts = serde_json::from_str(r#"{"table":[]}"#).unwrap();
        assert_eq!(empty.row(0), None);
        let ragged = serde_json::from_str::<ActionCosts>(r#"{"table":[[1.0],[1.0,2.0]]}"#).unwrap_err().to_string();
        assert!(ragged.contains("row 1"), "{ragged}");
        let negative = serde_json::from_str::<ActionCosts>(r#"{"table":[[0.0],[-2.0]]}"#).unwrap_err().to_string();
        assert!(negative.contains("index 1") && negative.contains("negative"), "{negative}");
        // A table read from JSON is still checked against the model and resources when used.
        let read: ActionCosts = serde_json::from_str(r#"{"table":[[0.5]]}"#).unwrap();
        let r = vec![crate::Resource::integer("n", "count", 2).unwrap()];
        assert!(matches!(read.validate(&two_actions(), &r), Err(Error::TableShape { .. })));
    }
}
