//! Tables 2 and 3: the vehicle data sets in scenes S1-S3.

use super::*;
use crate::Result;
use crate::common::{Stream, stream};
use crate::rc::Heuristic;
use crate::rc::WorldInstance;
use crate::rc::{RecognitionSetup, Scenario};
use crate::report::Row;
use datasets::Dataset;
use datasets::features::PipelineParams;
use datasets::synthetic::{self, VehicleParams};
use dubins::{Scene, ScenePreset};

/// Which vehicle data set (Tables 2 and 3).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Vehicles {
    /// 10 classes, 12 views (Table 2).
    MstarLike,
    /// 8 classes, 6 views (Table 3).
    CvdomeLike,
}

///
/// # Errors
/// From data generation, the scenarios, the solver.
pub fn vehicle_table(which: Vehicles, run: &Run, progress: &dyn Fn(&str)) -> Result<Vec<Row>> {
    let (cfg, experiment, test_fraction) = match which {
        Vehicles::MstarLike => (VehicleParams::mstar_like(), "table2", 0.5),
        Vehicles::CvdomeLike => (VehicleParams::cvdome_like(), "table3", 0.3),
    };
    let raw = synthetic::vehicles(&cfg.check()?, &mut stream(run.seed(), Stream::VehicleData))?;
    vehicle_rows(&raw, experiment, test_fraction, run, progress)
}

/// Tables 2 and 3 on any multi-view data set (a user's MSTAR or COIL folder, say).
///
/// # Errors
/// From the pipeline, the scenarios, the solver.
pub fn vehicle_rows(
    raw: &Dataset,
    experiment: &str,
    test_fraction: f64,
    run: &Run,
    progress: &dyn Fn(&str),
) -> Result<Vec<Row>> {
    let mut r = stream(run.seed(), Stream::VehicleSplit);
    let setup = RecognitionSetup::fit(raw, &PipelineParams::paper_vehicles().check()?, test_fraction, 1.0, &mut r)?;
    let test = setup.instances(&setup.split.test, run.test_instances(), &mut r)?;
    let tuning = setup.instances(&setup.split.train, run.tuning_instances(), &mut r)?;
    let rules = [
        ("Infor", Heuristic::Infor),
        ("Nearest", Heuristic::Nearest),
        ("Infor+Nearest", Heuristic::InforNearest { weight: 0.0 }),
        ("Random", Heuristic::Random),
        ("Infor (paper's)", Heuristic::PaperInfor),
    ];
    let mut rows = Vec::new();
    for preset in ScenePreset::ALL {
        let scene = Scene::preset(preset, raw.n_views())?;
        let make = |setup: &RecognitionSetup, test: Vec<WorldInstance>| -> Result<Scenario> {
            Scenario::builder(setup).budgets(distance_and_count(&scene, 12)?).test(test).tuning(tuning.clone()).build()
        };
        let s = make(&setup, test.clone())?;
        let folds = fold_scenarios(&setup, run, &make)?;
        // The masking mode beside the penalty: in the first scene only, to keep the run short.
        let masking = preset == ScenePreset::S1;
        rows.extend(run_methods(&s, &folds, run, experiment, preset.name(), &rules, masking, progress)?);
    }
    Ok(rows)
}
