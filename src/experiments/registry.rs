//! The experiments by name: what `reproduce --only` accepts and what a full run runs.

use crate::report::Row;
use crate::{Error, Result};

use super::{Run, Vehicles};

/// What an experiment produces: table rows, and files (SVG figures, JSON data) named relative to
/// the figures folder, which the caller writes together with everything else.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Outputs {
    /// The rows, in table order.
    pub rows: Vec<Row>,
    /// `(file name, contents)` of the figures and their data.
    pub files: Vec<(String, String)>,
}

/// How an experiment runs: on a checked run's settings, reporting progress.
pub type ExperimentFn = fn(&Run, &dyn Fn(&str)) -> Result<Outputs>;

/// One experiment of the paper.
#[derive(Debug, Clone, Copy)]
pub struct Experiment {
    /// Its name on the command line (`table2`, ..., `figures`).
    pub name: &'static str,
    /// What it reproduces.
    pub about: &'static str,
    /// Whether a run without `--only` includes it.
    pub by_default: bool,
    /// The function that runs it.
    pub run: ExperimentFn,
}

pub(crate) fn rows(r: Result<Vec<Row>>) -> Result<Outputs> {
    Ok(Outputs { rows: r?, files: Vec::new() })
}

/// Every experiment, in table order.
pub const EXPERIMENTS: [Experiment; 9] = [
    Experiment {
        name: "table2",
        about: "Table 2: MSTAR-like vehicles, scenes S1-S3",
        by_default: true,
        run: |o, p| rows(super::vehicle_table(Vehicles::MstarLike, o, p)),
    },
    Experiment {
        name: "table3",
        about: "Table 3: CVDOME-like vehicles, scenes S1-S3",
        by_default: true,
        run: |o, p| rows(super::vehicle_table(Vehicles::CvdomeLike, o, p)),
    },
    Experiment {
        name: "table4",
        about: "Table 4: audio-visual vehicles with a memory budget",
        by_default: true,
        run: |o, p| rows(super::audio_visual_table(o, p)),
    },
    Experiment {
        name: "table5",
        about: "Table 5: adaptive quantization on the 1-D toy",
        by_default: true,
        run: |o, p| rows(super::quantization_table(o, p)),
    },
    Experiment {
        name: "table6",
        about: "Table 6: POMDP-DC on MSTAR-like vehicles",
        by_default: true,
        run: |o, p| rows(super::table6(o, p)),
    },
    Experiment {
        name: "table7",
        about: "Table 7: POMDP-DC on mfeat and 13-view data",
        by_default: true,
        run: |o, p| rows(super::table7(o, p)),
    },
    Experiment {
        name: "sweep",
        about: "Where planning pays: POMDP-RC against the greedy rules over distance, readings and view sharpness",
        by_default: true,
        run: super::sweep,
    },
    Experiment {
        name: "rollout",
        about: "A second planner: online rollout over POMDP-RC's base rule at five sweep points (only when named)",
        by_default: false,
        run: super::rollout,
    },
    Experiment {
        name: "figures",
        about: "Figs. 6-8: POMDP-DC learning curves and accuracy against features read (only when named)",
        by_default: false,
        run: super::figures,
    },
];

/// The experiment called `name`.
///
/// # Errors
/// [`Error::InvalidInput`] naming the unknown experiment and listing the valid names.
///
/// ```
/// assert_eq!(activerec::experiments::experiment("table6")?.name, "table6");
/// let e = activerec::experiments::experiment("tabel2").unwrap_err().to_string();
/// assert!(e.contains("tabel2") && e.contains("table2, table3"));
/// # Ok::<(), activerec::Error>(())
/// ```
pub fn experiment(name: &str) -> Result<&'static Experiment> {
    EXPERIMENTS.iter().find(|e| e.name == name).ok_or_else(|| {
        let valid: Vec<&str> = EXPERIMENTS.iter().map(|e| e.name).collect();
        Error::input("experiment", format!("unknown experiment `{name}`; the valid ones are {}", valid.join(", ")))
    })
}

/// The experiments a run selects: those named in `only` (in table order), or every default one when
/// `only` is empty.
///
/// # Errors
/// As [`experiment`], for the first unknown name.
pub fn select(only: &[String]) -> Result<Vec<&'static Experiment>> {
    for name in only {
        experiment(name)?;
    }
    Ok(EXPERIMENTS
        .iter()
        .filter(|e| if only.is_empty() { e.by_default } else { only.iter().any(|o| o == e.name) })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn selection_keeps_table_order_and_defaults() {
        let all: Vec<&str> = select(&[]).unwrap().iter().map(|e| e.name).collect();
        assert_eq!(all, ["table2", "table3", "table4", "table5", "table6", "table7", "sweep"]);
        let some: Vec<&str> = select(&["figures".into(), "table3".into()]).unwrap().iter().map(|e| e.name).collect();
        assert_eq!(some, ["table3", "figures"]);
        assert!(select(&["table3".into(), "table9".into()]).is_err());
    }
}
