//! What the paper's actions cost: travel distance, observations, memory, bits.

use std::sync::Arc;

use dubins::DistanceMatrix;
use resource_constraints::{Costs, Resource, VisibleCosts};

use crate::rc::InstanceWorld;
use crate::rc::{Act, ObserveSpec, RecognitionModel, Visible};
use crate::{Error, Result};

/// How one resource is consumed.
#[derive(Debug, Clone)]
pub enum Consumption {
    /// Travel distance: a move from view `i` to view `j` costs entry `(i, j)` of the Dubins distance
    /// matrix (the transit plus the acquisition straight, Sec. 4.2); observing and classifying cost
    /// nothing.
    Distance(Arc<DistanceMatrix>),
    /// One unit per observe action (the paper's limit of 12 observations).
    Observations,
    /// Memory units per observe action, by sensor (Table 4: audio 1, visual 4).
    Memory(Vec<f64>),
    /// Bits per observe action: ceil(log2(levels)) of its quantizer (Table 5).
    Bits,
}

/// The cost function of the paper's models: one [`Consumption`] per resource, over the visible part
/// only (view position and which observe action), so beliefs stay over the class.
#[derive(Debug, Clone)]
pub struct PaperCosts {
    pub(crate) uses: Vec<Consumption>,
    pub(crate) sensor_of: Vec<usize>,
    pub(crate) bits_of: Vec<f64>,
}

impl PaperCosts {
    /// Costs for observe actions `specs` (in their order) and the given consumptions.
    ///
    /// # Errors
    /// [`Error::InvalidInput`] when a memory table lacks a sensor that a spec uses, or has a
    /// negative or non-finite entry.
    pub fn new(specs: &[ObserveSpec], uses: Vec<Consumption>) -> Result<Self> {
        for u in &uses {
            if let Consumption::Memory(table) = u {
                for s in specs {
                    let m = table.get(s.sensor).copied().ok_or_else(|| {
                        Error::input("memory", format!("no memory cost for sensor {} ({})", s.sensor, s.name))
                    })?;
                    if !(m.is_finite() && m >= 0.0) {
                        return Err(Error::input("memory", format!("cost {m} of sensor {}", s.sensor)));
                    }
                }
            }
        }
        Ok(PaperCosts {
            uses,
            sensor_of: specs.iter().map(|s| s.sensor).collect(),
            bits_of: specs.iter().map(ObserveSpec::bits).collect(),
        })
    }

    /// The consumptions, in the resources' order.
    pub fn uses(&self) -> &[Consumption] {
        &self.uses
    }

    /// The costs of `action` from view `view`, one per resource.
    pub fn at(&self, view: usize, action: &Act, out: &mut Vec<f64>) {
        for u in &self.uses {
            out.push(match (u, action) {
                (Consumption::Distance(d), Act::Move(j)) => d.get(view, *j).unwrap_or(f64::NAN),
                (Consumption::Observations, Act::Observe(_)) => 1.0,
                (Consumption::Memory(table), Act::Observe(k)) => table[self.sensor_of[*k]],
                (Consumption::Bits, Act::Observe(k)) => self.bits_of[*k],
                _ => 0.0,
            });
        }
    }
}

impl Costs<RecognitionModel> for PaperCosts {
    fn costs(&self, _: &RecognitionModel, s: &crate::rc::RecState, a: &Act, out: &mut Vec<f64>) {
        self.at(s.visible.view, a, out)
    }
}

impl VisibleCosts<RecognitionModel> for PaperCosts {
    fn visible_costs(&self, _: &RecognitionModel, v: &Visible, a: &Act, out: &mut Vec<f64>) {
        self.at(v.view, a, out)
    }
}

impl Costs<InstanceWorld> for PaperCosts {
    fn costs(&self, _: &InstanceWorld, s: &crate::rc::WorldState, a: &Act, out: &mut Vec<f64>) {
        self.at(s.visible.view, a, out)
    }
}

/// The resources and cost function of a scene: name, unit and budget per resource.
#[derive(Debug, Clone)]
pub struct Budgets {
    /// The resources (names, units, budgets).
    pub resources: Vec<Resource>,
    /// The cost function.
    pub costs: PaperCosts,
}
