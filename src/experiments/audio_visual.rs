//! Table 4: audio-visual vehicles with a memory budget.

use super::*;
use crate::common::{Stream, stream};
use crate::rc::Consumption;
use crate::rc::Heuristic;
use crate::rc::WorldInstance;
use crate::rc::{Budget, RecognitionSetup, Scenario};
use crate::report::Row;
use crate::{Error, Result};
use datasets::features::{PipelineParams, QuantizerSpec, Scaling};
use datasets::synthetic::{self, AudioVisualParams};
use dubins::{Scene, ScenePreset};
use resource_constraints::Resource;

///
/// # Errors
/// From data generation, the scenarios, the solver.
pub fn audio_visual_table(run: &Run, progress: &dyn Fn(&str)) -> Result<Vec<Row>> {
    let raw = synthetic::audio_visual(
        &AudioVisualParams::default().check()?,
        &mut stream(run.seed(), Stream::AudioVisualData),
    )?;
    let mut r = stream(run.seed(), Stream::AudioVisualSplit);
    let config = PipelineParams {
        scaling: Scaling::Standardize,
        pca_dims: Some(10),
        quantizer: QuantizerSpec::Uniform { bits: 3 },
    };
    let setup = RecognitionSetup::fit(&raw, &config.check()?, 0.3, 1.0, &mut r)?;
    let test = setup.instances(&setup.split.test, run.test_instances(), &mut r)?;
    let tuning = setup.instances(&setup.split.train, run.tuning_instances(), &mut r)?;
    let scene = Scene::preset(ScenePreset::S2, raw.n_views())?;
    let audio = raw.sensors().iter().position(|s| s.name == "audio").ok_or_else(|| Error::input("data", "no audio"))?;
    let mut memory = vec![4.0; raw.n_sensors()];
    memory[audio] = 1.0;
    let mut budgets = distance_and_count(&scene, 12)?;
    budgets
        .push(Budget { resource: Resource::integer("memory", "units", 8)?, consumption: Consumption::Memory(memory) });
    let make = |setup: &RecognitionSetup, test: Vec<WorldInstance>| -> Result<Scenario> {
        Scenario::builder(setup).budgets(budgets.clone()).test(test).tuning(tuning.clone()).build()
    };
    let s = make(&setup, test)?;
    let folds = fold_scenarios(&setup, run, &make)?;
    let rules = [
        ("Lowest mem", Heuristic::LowestMemory { sensor: audio }),
        ("Infor", Heuristic::Infor),
        ("Nearest", Heuristic::Nearest),
        ("Random", Heuristic::Random),
    ];
    run_methods(&s, &folds, run, "table4", "S2", &rules, false, progress)
}
