//! Resources, their budgets, and the deduction of eq. (3)/(5): `b'_i = b_i - c_i(s, a)`.
//!
//! # Arithmetic
//! Budgets and costs are `f64`. For an [`ResourceKind::Integer`] resource both must be whole numbers
//! no larger than 2^53 ([`MAX_EXACT_INTEGER`]), so every deduction is exact and "exceeded" means
//! exactly `b_i - c_i < 0`. For a [`ResourceKind::Continuous`] resource (a distance) round-off in the
//! running difference must not turn an exactly affordable move into a violation, so a deduction that
//! lands in `[-CONTINUOUS_TOLERANCE * beta_i, 0)` counts as fitting and the remaining budget is set to
//! exactly zero; anything below that counts as exceeding the budget. Either way a stored remaining
//! budget is never negative.

use crate::{Error, Result};

/// The largest integer budget or cost accepted for an integer resource: 2^53, the end of the range in
/// which `f64` represents every integer exactly.
pub const MAX_EXACT_INTEGER: f64 = 9_007_199_254_740_992.0;

/// The relative tolerance of a continuous budget: a deduction that overshoots zero by at most
/// `CONTINUOUS_TOLERANCE * beta_i` is treated as using the budget up exactly.
pub const CONTINUOUS_TOLERANCE: f64 = 1e-9;

/// Whether a resource is counted in whole units or measured continuously.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum ResourceKind {
    /// Whole units (observations, memory units, bits): budgets and costs must be integers, deduction is
    /// exact.
    Integer,
    /// A real quantity (a travelled distance): deduction is in floating point with the relative
    /// tolerance [`CONTINUOUS_TOLERANCE`].
    Continuous,
}

/// One budgeted resource: its name, its unit, its total budget beta_i and its kind.
///
/// ```
/// use resource_constraints::{Resource, ResourceKind};
/// let obs = Resource::integer("observations", "count", 12).unwrap();
/// let dist = Resource::continuous("distance", "m", 15_000.0).unwrap();
/// assert_eq!(obs.kind(), ResourceKind::Integer);
/// assert_eq!(dist.budget(), 15_000.0);
/// assert!(Resource::continuous("distance", "m", -1.0).is_err());
/// assert!(Resource::new("memory", "units", 2.5, ResourceKind::Integer).is_err());
/// ```
///
/// With the `serde` feature a resource is written as `{"name", "unit", "budget", "kind"}` and
/// validated as [`Resource::new`] validates it when read:
///
/// ```
/// # #[cfg(feature = "serde")] {
/// use resource_constraints::Resource;
/// let obs = Resource::integer("observations", "count", 12).unwrap();
/// let json = serde_json::to_string(&obs).unwrap();
/// assert_eq!(json, r#"{"name":"observations","unit":"count","budget":12.0,"kind":"Integer"}"#);
/// assert_eq!(serde_json::from_str::<Resource>(&json).unwrap(), obs);
/// // A fractional budget for an integer resource is rejected on reading, too.
/// assert!(serde_json::from_str::<Resource>(&json.replace("12.0", "2.5")).is_err());
/// # }
/// ```
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize), serde(try_from = "ResourceSpec"))]
pub struct Resource {
    name: String,
    unit: String,
    budget: f64,
    kind: ResourceKind,
}

/// The unvalidated fields of a [`Resource`], read before [`Resource::new`] checks them.
#[cfg(feature = "serde")]
#[derive(serde::Deserialize)]
struct ResourceSpec {
    name: String,
    unit: String,
    budget: f64,
    kind: ResourceKind,
}

#[cfg(feature = "serde")]
impl TryFrom<ResourceSpec> for Resource {
    type Error = Error;
    fn try_from(spec: ResourceSpec) -> Result<Self> {
        Resource::new(spec.name, spec.unit, spec.budget, spec.kind)
    }
}

impl Resource {
    /// A resource with budget `budget`.
    ///
    /// # Errors
    /// [`Error::InvalidBudget`] when the budget is negative, NaN or infinite, or, for an integer
    /// resource, not a whole number in `[0, 2^53]`.
    pub fn new(name: impl Into<String>, unit: impl Into<String>, budget: f64, kind: ResourceKind) -> Result<Self> {
        let name = name.into();
        let bad = |reason| Error::InvalidBudget { resource: name.clone(), value: budget, reason };
        if budget.is_nan() {
            return Err(bad("NaN"));
        }
        if budget.is_infinite() {
            return Err(bad("infinite (use Resource::unbounded for a budget that never binds)"));
        }
        if budget < 0.0 {
            return Err(bad("negative"));
        }
        if kind == ResourceKind::Integer {
            if budget.fract() != 0.0 {
                return Err(bad("not a whole number for an integer resource"));
            }
            if budget > MAX_EXACT_INTEGER {
                return Err(bad("larger than 2^53, where f64 integers stop being exact"));
            }
        }
        Ok(Resource { name, unit: unit.into(), budget, kind })
    }

    /// An integer resource with a whole-number budget.
    ///
    /// # Errors
    /// [`Error::InvalidBudget`] when `budget` exceeds 2^53.
    pub fn integer(name: impl Into<String>, unit: impl Into<String>, budget: u64) -> Result<Self> {
        Resource::new(name, unit, budget as f64, ResourceKind::Integer).and_then(|r| {
            if budget > 1 << 53 {
                Err(Error::InvalidBudget { resource: r.name, value: budget as f64, reason: "larger than 2^53" })
            } else {
                Ok(r)
            }
        })
    }

    /// A continuous resource.
    ///
    /// # Errors
    /// [`Error::InvalidBudget`] when `budget` is negative, NaN or infinite.
    pub fn continuous(name: impl Into<String>, unit: impl Into<String>, budget: f64) -> Result<Self> {
        Resource::new(name, unit, budget, ResourceKind::Continuous)
    }

    /// A resource whose budget never binds in practice: 2^53 for an integer resource, `f64::MAX` for a
    /// continuous one (deducting any finite cost far below it leaves it unchanged or lowers it a
    /// little; it cannot reach zero in any feasible episode).
    ///
    /// ```
    /// use resource_constraints::{Resource, ResourceKind};
    /// let r = Resource::unbounded("distance", "m", ResourceKind::Continuous);
    /// assert_eq!(r.budget(), f64::MAX);
    /// ```
    pub fn unbounded(name: impl Into<String>, unit: impl Into<String>, kind: ResourceKind) -> Self {
        let budget = match kind {
            ResourceKind::Integer => MAX_EXACT_INTEGER,
            ResourceKind::Continuous => f64::MAX,
        };
        Resource { name: name.into(), unit: unit.into(), budget, kind }
    }

    /// The name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The unit the budget and costs are expressed in.
    pub fn unit(&self) -> &str {
        &self.unit
    }

    /// The total budget beta_i.
    pub fn budget(&self) -> f64 {
        self.budget
    }

    /// The kind.
    pub fn kind(&self) -> ResourceKind {
        self.kind
    }

    /// Check one cost of this resource: finite, non-negative, and a whole number at most 2^53 for an
    /// integer resource.
    ///
    /// # Errors
    /// [`Error::InvalidCost`] naming this resource and `action`.
    pub fn check_cost(&self, cost: f64, action: &dyn std::fmt::Debug) -> Result<()> {
        let reason = cost_problem(cost, self.kind);
        match reason {
            None => Ok(()),
            Some(reason) => Err(Error::InvalidCost {
                resource: self.name.clone(),
                action: format!("{action:?}"),
                value: cost,
                reason,
            }),
        }
    }

    /// Check a remaining budget: in `[0, budget]`, whole for an integer resource.
    pub(crate) fn check_remaining(&self, value: f64) -> Result<()> {
        let bad = |reason| Error::InvalidRemaining { resource: self.name.clone(), value, reason };
        if !(value >= 0.0 && value <= self.budget) {
            return Err(bad("outside [0, budget]"));
        }
        if self.kind == ResourceKind::Integer && value.fract() != 0.0 {
            return Err(bad("not a whole number for an integer resource"));
        }
        Ok(())
    }

    /// `remaining - cost` if it fits (see the module's arithmetic rules), `None` if it exceeds the
    /// budget. `cost` must have passed [`Resource::check_cost`].
    #[inline]
    pub(crate) fn deduct(&self, remaining: f64, cost: f64) -> Option<f64> {
        let after = remaining - cost;
        if after >= 0.0 {
            Some(after)
        } else if self.kind == ResourceKind::Continuous && after >= -CONTINUOUS_TOLERANCE * self.budget {
            Some(0.0)
        } else {
            None
        }
    }
}

/// Why a cost is invalid for a resource of `kind`, if it is.
pub(crate) fn cost_problem(cost: f64, kind: ResourceKind) -> Option<&'static str> {
    if cost.is_nan() {
        Some("NaN")
    } else if cost.is_infinite() {
        Some("infinite")
    } else if cost < 0.0 {
        Some("negative")
    } else if kind == ResourceKind::Integer && cost > MAX_EXACT_INTEGER {
        Some("larger than 2^53")
    } else if kind == ResourceKind::Integer && cost != (cost as i64) as f64 {
        // Exact for 0 <= cost <= 2^53, and inlined (unlike `fract`, a libm call on baseline x86-64).
        Some("not a whole number for an integer resource")
    } else {
        None
    }
}

/// Check a whole cost vector against the resources: its length, then each entry.
pub(crate) fn check_costs(resources: &[Resource], costs: &[f64], action: &dyn std::fmt::Debug) -> Result<()> {
    if costs.len() != resources.len() {
        return Err(Error::CostArity { action: format!("{action:?}"), expected: resources.len(), got: costs.len() });
    }
    // The common case (all valid) without building or moving an error value.
    match resources.iter().zip(costs).position(|(r, &c)| cost_problem(c, r.kind).is_some()) {
        None => Ok(()),
        Some(i) => resources[i].check_cost(costs[i], action),
    }
}

/// Deduct a checked cost vector from `remaining` in place and add it to `consumed`: `Err(i)` names the
/// first resource whose budget the costs exceed (the amounts are then partly updated; callers work on
/// copies).
pub(crate) fn charge_all(
    resources: &[Resource],
    remaining: &mut [f64],
    consumed: &mut [f64],
    costs: &[f64],
) -> Result<(), usize> {
    for (i, ((r, x), &c)) in resources.iter().zip(remaining.iter_mut()).zip(costs).enumerate() {
        *x = r.deduct(*x, c).ok_or(i)?;
    }
    consumed.iter_mut().zip(costs).for_each(|(x, c)| *x += c);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn budgets_are_validated() {
        assert!(Resource::continuous("d", "m", f64::NAN).is_err());
        assert!(Resource::continuous("d", "m", f64::INFINITY).is_err());
        assert!(Resource::continuous("d", "m", -0.5).is_err());
        assert!(Resource::continuous("d", "m", 0.0).is_ok());
        assert!(Resource::new("n", "count", 3.5, ResourceKind::Integer).is_err());
        assert!(Resource::new("n", "count", 2.0 * MAX_EXACT_INTEGER, ResourceKind::Integer).is_err());
        assert!(Resource::integer("n", "count", (1 << 53) + 1).is_err());
        match Resource::continuous("dist", "m", -2.0) {
            Err(Error::InvalidBudget { resource, value, .. }) => {
                assert_eq!(resource, "dist");
                assert_eq!(value, -2.0);
            }
            other => panic!("unexpected {other:?}"),
        }
    }

    #[test]
    fn costs_are_validated() {
        let n = Resource::integer("n", "count", 3).unwrap();
        let d = Resource::continuous("d", "m", 3.0).unwrap();
        assert!(n.check_cost(1.0, &0usize).is_ok());
        assert!(n.check_cost(0.5, &0usize).is_err());
        assert!(d.check_cost(0.5, &0usize).is_ok());
        for bad in [f64::NAN, f64::INFINITY, -1.0, f64::NEG_INFINITY] {
            assert!(d.check_cost(bad, &0usize).is_err(), "{bad}");
            assert!(n.check_cost(bad, &0usize).is_err(), "{bad}");
        }
        let rs = [n, d];
        assert!(matches!(check_costs(&rs, &[1.0], &7usize), Err(Error::CostArity { expected: 2, got: 1, .. })));
        assert!(check_costs(&rs, &[1.0, 0.25], &7usize).is_ok());
    }

    #[test]
    fn integer_deduction_is_exact_and_strict() {
        let n = Resource::integer("n", "count", 3).unwrap();
        assert_eq!(n.deduct(3.0, 3.0), Some(0.0));
        assert_eq!(n.deduct(2.0, 3.0), None);
        let big = Resource::unbounded("n", "count", ResourceKind::Integer);
        assert_eq!(big.deduct(MAX_EXACT_INTEGER, 1.0), Some(MAX_EXACT_INTEGER - 1.0));
    }

    #[test]
    fn continuous_deduction_tolerates_round_off_only() {
        let d = Resource::continuous("d", "m", 1.0).unwrap();
        // 0.1 + 0.2 > 0.3 in binary: deducting 0.1 then 0.2 from 0.3 undershoots zero by ~5.6e-17.
        let rem = d.deduct(0.3, 0.1).unwrap();
        assert!(rem - 0.2 < 0.0);
        assert_eq!(d.deduct(rem, 0.2), Some(0.0));
        // Within the relative tolerance: fits, clamped to exactly zero.
        assert_eq!(d.deduct(0.5, 0.5 + 0.9e-9), Some(0.0));
        // Beyond it: exceeds.
        assert_eq!(d.deduct(0.5, 0.5 + 1.1e-9), None);
        // The tolerance is relative to the budget.
        let far = Resource::continuous("d", "m", 15_000.0).unwrap();
        assert_eq!(far.deduct(100.0, 100.0 + 1e-5), Some(0.0));
        assert_eq!(far.deduct(100.0, 100.0 + 1e-4), None);
    }

    #[cfg(feature = "serde")]
    #[test]
    fn serde_round_trip_and_validation() {
        let all = [
            Resource::integer("observations", "count", 12).unwrap(),
            Resource::continuous("distance", "m", 15_000.25).unwrap(),
            Resource::continuous("nothing", "", 0.0).unwrap(),
            Resource::unbounded("far", "m", ResourceKind::Continuous),
            Resource::unbounded("many", "count", ResourceKind::Integer),
        ];
        for r in &all {
            let json = serde_json::to_string(r).unwrap();
            assert_eq!(&serde_json::from_str::<Resource>(&json).unwrap(), r, "{json}");
        }
        let bad = [
            r#"{"name":"d","unit":"m","budget":-1.0,"kind":"Continuous"}"#,
            r#"{"name":"n","unit":"count","budget":2.5,"kind":"Integer"}"#,
            r#"{"name":"n","unit":"count","budget":1e300,"kind":"Integer"}"#,
            r#"{"name":"n","unit":"count","budget":1,"kind":"Fractional"}"#,
            r#"{"name":"n","budget":1,"kind":"Integer"}"#,
        ];
        for json in bad {
            assert!(serde_json::from_str::<Resource>(json).is_err(), "{json}");
        }
        let e = serde_json::from_str::<Resource>(bad[0]).unwrap_err().to_string();
        assert!(e.contains("\"d\"") && e.contains("negative"), "{e}");
    }

    #[test]
    fn deduct_all_names_the_first_exceeded_resource() {
        let rs = [Resource::integer("a", "u", 5).unwrap(), Resource::integer("b", "u", 5).unwrap()];
        let mut consumed = [0.0, 0.0];
        assert_eq!(charge_all(&rs, &mut [5.0, 1.0], &mut consumed, &[2.0, 2.0]), Err(1));
        let (mut remaining, mut consumed) = ([5.0, 2.0], [1.0, 0.5]);
        assert_eq!(charge_all(&rs, &mut remaining, &mut consumed, &[2.0, 2.0]), Ok(()));
        assert_eq!((remaining, consumed), ([3.0, 0.0], [3.0, 2.5]));
    }
}
