//! The paper's experiments (Sec. 4.2): Tables 2-5 and the masking comparison, on data generated with
//! the structure of the paper's data sets (which we may not ship).
//!
//! Each function builds its scenarios, runs every method on the same held-out test instances and
//! returns one [`Row`] per (scene, method). Everything is seeded: the same [`RunParams`] give the same
//! rows, whatever the number of threads.
//!
//! Choices the paper leaves open, made here:
//! - **Infor+Nearest's weight** `w` is chosen from {0.03, 0.1, 0.3, 1} by mean accuracy on
//!   [`crate::rc::VALIDATION_FOLDS`] validation folds of the training part (fewer where a cell of the
//!   training part is too small; each fold's histograms learned without its instances;
//!   [`crate::rc::RecognitionSetup::validation_folds`]), per scene; never on the test instances.
//! - **POMDP-RC's base rule** (MCVI starts from it, [`mcvi_solver::base`]) is the greedy rule other
//!   than Random most accurate on the same folds; Table 5's is Infor or information per bit, whichever
//!   is more accurate on training instances. The solved graph runs only where
//!   [`crate::rc::base_check_episodes`] fresh episodes of the planning model confirm that it beats
//!   the base rule alone ([`crate::rc::solve_model`]); otherwise the row is the base rule's.
//! - **POMDP \[2\]'s cost weights** (eq. (4)) are `alpha_i = r_c / (4 beta_i)`: spending the whole of any
//!   one budget costs a quarter of the recognition reward. The paper's point is that no principled
//!   choice exists; this one keeps the penalty of a full budget below the reward.
//! - Its policy, planned without budgets (with the same MCVI settings, from the open-loop plan a
//!   greedy search finds on the penalised model itself, [`mcvi_solver::open_loop`]: no hand-made
//!   base), classifies by the posterior when its next action would not fit, like every baseline
//!   ([`crate::rc::Guarded`]).
//! - **Masking** rows (the budget wrapper's masking mode against the penalty) run in scene S1 only.
//!
//! # POMDP-DC (Sec. 4.3)
//!
//! Every row is measured on held-out test instances ([`crate::dc::DcWorld`]): a reading returns the
//! symbol of the instance's real feature vector, and recognition fuses the classifiers' scores of the
//! real vectors. Classifiers, histograms, symbolizers and the rankings of the static baselines use the
//! training part only.
//!
//! Data:
//! - **Table 6** (the paper's MSTAR): the synthetic MSTAR-like vehicles of [`datasets::synthetic`]
//!   (10 classes, 12 views), standardised and reduced to 20 PCA dimensions per view; each view is a
//!   channel (its whole 20-dimensional vector), and 3 views may be read.
//! - **Table 7** (the paper's Multi-PIE, 13 poses of differing quality): the real UCI mfeat digits,
//!   whose six feature sets are six views of the same digit (PCA to at most 20 dimensions each), and a
//!   synthetic 13-view set whose views differ sharply in quality; 3 views may be read.
//! - **Fig. 8**: six single PCA coordinates of the first view of the Table 6 data, at most six read.
//!
//! Every POMDP-DC row (POMDP-DC, POMDP-DC w/ DiscObs, MV-SVM POMDP-DC, POMDP-DC-MO, and the Fig. 8
//! policies) reads exactly the budget's number of channels ([`crate::dc::DcModel::with_min_readings`]:
//! "three actively selected views") and is solved from a base policy ([`crate::dc::solve_from_base`])
//! chosen on [`VALIDATION_FOLDS`] validation folds of the training part
//! ([`DcData::validation_folds`]): the static selection (single views, or every action, ranked by
//! training accuracy), the greedy one-step lookahead on the classify reward, and the greedy
//! information gain are each built from a fold's training part and run alone on instances of its
//! held-out part; the most accurate procedure on average is applied to the whole training part. The
//! solved graph is then checked against its base on the first [`GUARD_FOLDS`] folds (solved there
//! from the fold's base): unless its paired gain over the base there is confirmed (the 95% interval
//! above 0), the row runs the base alone. Each row's note
//! lists the validation accuracies, the base, what it scores alone on test, and the check. The POMDP
//! \[2\] baseline starts from MCVI's blind graph; the learning curves of Figs. 6 and 7 from the static
//! selection. The **SVM Infor** row is the greedy information-gain rule with the single-view SVMs and
//! the POMDP-DC's observation model, run alone: the greedy selection with the POMDP-DC's classifier.
//!
//! The Table 6 vehicles ([`table6_config`]) have each class's most informative side its own, 120
//! samples per (class, view) cell and noise 3.5; the 13-view set ([`many_views_config`]) has 15
//! classes, a sharply peaked view quality whose peak moves over 45 degrees across classes, 80 samples
//! per cell and noise 3. The POMDP-DC solves run the run's `dc_trials` trials (40 in the full run, 6
//! with `--quick`) with ten times the particles of the POMDP-RC settings, at least 100 (200 in the
//! full run, 100 with `--quick`; [`dc_solve_settings`]).
//!
//! Choices the paper leaves open, made here:
//! - The **static best 3** views are the three with the best single-view accuracy on training
//!   instances (never the test instances).
//! - **Infor** (Denzler and Brown \[5\]) greedily reads the view of largest expected information gain
//!   about the class under the naive-Bayes posterior; the expectation over a view's 20-dimensional
//!   readings is a Monte Carlo average over up to 15 training vectors per class.
//! - **POMDP \[2\]** is the same planning model with the naive-Bayes classifier (eq. (7)) and the
//!   conventional reward r_c = 10 for a correct decision instead of the margin reward; it has the same
//!   budget.
//! - The **multi-view SVM** fuses the joint classifiers of every pair of views read (Sec. 4.3); with
//!   three views that is three pair classifiers. **POMDP-DC-MO** adds meta-observations reading two

mod audio_visual;
mod base_selection;
mod dc_data;
mod dc_figures;
mod dc_rows;
mod dc_tables;
mod quantization;
mod rc_methods;
mod registry;
mod sweep;
mod vehicles;

pub use audio_visual::*;
pub use base_selection::*;
pub use dc_data::*;
pub use dc_figures::*;
pub(crate) use dc_rows::*;
pub use dc_tables::*;
pub use quantization::*;
pub(crate) use rc_methods::*;
pub use registry::*;
pub use sweep::*;
pub use vehicles::*;

use crate::common::SolveParams;
use crate::report::Row;
use crate::{Error, Result};

/// Sizes and seeds of a run; [`RunParams::check`] turns them into the [`Run`] every experiment takes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunParams {
    /// Test instances per scene.
    pub test_instances: usize,
    /// Training instances for tuning baselines.
    pub tuning_instances: usize,
    /// MCVI settings of the vehicle and audio-visual tables.
    pub solve: SolveParams,
    /// MCVI settings of Table 5, whose toy model is small enough for many more trials.
    pub toy_solve: SolveParams,
    /// Trials of every POMDP-DC solve (Tables 6-7, Figs. 6-8); their particles follow `solve`
    /// ([`dc_solve_settings`]).
    pub dc_trials: usize,
    /// Training instances of the joint classifiers and meta-observation histograms of Tables 6-7
    /// and Figs. 6-8 ([`DcData::train_instances`]), for the data set and for each validation fold.
    pub joint_training_instances: usize,
    /// The seed of data generation, splits and instances.
    pub seed: u64,
}

/// The bounds' work budget with `--quick`, in interpolations per build: a fifth of the full run's
/// [`crate::rc::GRID_BOUND_WORK`]. The builds cost the same in both runs while the quick run's
/// solves are small, so at the full work they were a third of `reproduce --quick --only sweep`
/// (62.5 s with the group bound, 44.1 s without it).
pub const QUICK_BOUND_WORK: f64 = crate::rc::GRID_BOUND_WORK / 5.0;

impl RunParams {
    /// The full run.
    pub fn full() -> Self {
        RunParams {
            test_instances: 1000,
            tuning_instances: 300,
            solve: SolveParams {
                iterations: 4,
                particles: 20,
                horizon: 30,
                seed: 11,
                bound_work: crate::rc::GRID_BOUND_WORK,
            },
            toy_solve: SolveParams {
                iterations: 30,
                particles: 100,
                horizon: 30,
                seed: 11,
                bound_work: crate::rc::GRID_BOUND_WORK,
            },
            dc_trials: DC_TRIALS,
            joint_training_instances: JOINT_TRAINING_INSTANCES,
            seed: 2026,
        }
    }

    /// A small run for tests and a first look: the full run with fewer instances, shorter solves and
    /// cheaper (looser) bounds ([`QUICK_BOUND_WORK`]).
    pub fn quick() -> Self {
        let full = Self::full();
        RunParams {
            test_instances: 200,
            tuning_instances: 100,
            solve: SolveParams { iterations: 2, particles: 10, bound_work: QUICK_BOUND_WORK, ..full.solve },
            toy_solve: SolveParams { iterations: 10, particles: 50, bound_work: QUICK_BOUND_WORK, ..full.toy_solve },
            dc_trials: QUICK_DC_TRIALS,
            joint_training_instances: QUICK_JOINT_TRAINING_INSTANCES,
            ..full
        }
    }

    /// The run these settings describe, once each is valid: at least one test and one tuning
    /// instance, and solve settings that [`SolveParams::check`] accepts.
    ///
    /// ```
    /// use activerec::experiments::RunParams;
    /// assert_eq!(RunParams::quick().check()?.test_instances(), 200);
    /// let e = RunParams { test_instances: 0, ..RunParams::quick() }.check().unwrap_err().to_string();
    /// assert_eq!(e, "invalid setting test_instances = 0: a run needs at least one test instance");
    /// let mut p = RunParams::full();
    /// p.toy_solve.particles = 0;
    /// let e = p.check().unwrap_err();
    /// assert!(matches!(&e, activerec::Error::InvalidSetting { name, value, .. }
    ///     if name == "toy_solve.particles" && value == "0"), "{e}");
    /// # Ok::<(), activerec::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`crate::Error::InvalidSetting`] naming the first bad field: `test_instances`,
    /// `tuning_instances`, `dc_trials`, `joint_training_instances`, or a field of `solve` or `toy_solve` (as
    /// `solve.iterations`).
    pub fn check(&self) -> Result<Run> {
        if self.test_instances == 0 {
            return Err(Error::setting(
                "test_instances",
                self.test_instances,
                "a run needs at least one test instance",
            ));
        }
        if self.tuning_instances == 0 {
            return Err(Error::setting(
                "tuning_instances",
                self.tuning_instances,
                "a run needs at least one tuning instance",
            ));
        }
        if self.dc_trials == 0 {
            return Err(Error::setting("dc_trials", self.dc_trials, "a POMDP-DC solve needs at least one trial"));
        }
        if self.joint_training_instances == 0 {
            return Err(Error::setting(
                "joint_training_instances",
                self.joint_training_instances,
                "the joint classifiers need at least one training instance",
            ));
        }
        check_solve("solve", &self.solve)?;
        check_solve("toy_solve", &self.toy_solve)?;
        Ok(Run { params: *self })
    }
}

/// [`SolveParams::check`] for the field `name` of a settings type: a bad setting is an
/// [`Error::InvalidSetting`] naming `name.setting`.
fn check_solve(name: &str, solve: &SolveParams) -> Result<()> {
    match solve.check() {
        Ok(_) => Ok(()),
        Err(Error::InvalidSetting { name: setting, value, reason }) => {
            Err(Error::InvalidSetting { name: format!("{name}.{setting}"), value, reason })
        }
        Err(e) => Err(e),
    }
}

/// The checked settings of a run ([`RunParams::check`]): what every experiment takes, so that none
/// runs on settings it would reject halfway.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Run {
    params: RunParams,
}

impl Run {
    /// Test instances per scene (at least one).
    pub fn test_instances(&self) -> usize {
        self.params.test_instances
    }

    /// Training instances for tuning baselines (at least one).
    pub fn tuning_instances(&self) -> usize {
        self.params.tuning_instances
    }

    /// Training instances of the POMDP-DC joint classifiers (at least one,
    /// [`RunParams::joint_training_instances`]).
    pub fn joint_training_instances(&self) -> usize {
        self.params.joint_training_instances
    }

    /// MCVI settings of the vehicle and audio-visual tables.
    pub fn solve(&self) -> SolveParams {
        self.params.solve
    }

    /// MCVI settings of Table 5.
    pub fn toy_solve(&self) -> SolveParams {
        self.params.toy_solve
    }

    /// Trials of every POMDP-DC solve (at least one).
    pub fn dc_trials(&self) -> usize {
        self.params.dc_trials
    }

    /// The seed of data generation, splits and instances.
    pub fn seed(&self) -> u64 {
        self.params.seed
    }
}

/// Every experiment, in table order.
///
/// # Errors
/// From any experiment.
pub fn run_all(run: &Run, progress: &dyn Fn(&str)) -> Result<Vec<Row>> {
    let mut rows = vehicle_table(Vehicles::MstarLike, run, progress)?;
    rows.extend(vehicle_table(Vehicles::CvdomeLike, run, progress)?);
    rows.extend(audio_visual_table(run, progress)?);
    rows.extend(quantization_table(run, progress)?);
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::common::{Stream, accuracy};
    use crate::dc::{DcBase, DcReward, Fusion, ObservationKind};
    use datasets::synthetic::{self, VehicleParams};

    #[test]
    fn subsets_enumerate_combinations() {
        assert_eq!(subsets(4, 2).len(), 6);
        assert_eq!(subsets(6, 3).len(), 20);
        assert_eq!(subsets(3, 2), vec![vec![0, 1], vec![0, 2], vec![1, 2]]);
        assert_eq!(singles(2), vec![vec![0], vec![1]]);
    }

    #[test]
    fn checkpoints_grow_fourfold_up_to_the_limit() {
        assert_eq!(checkpoints(10), vec![1, 4, 10]);
        assert_eq!(checkpoints(300), vec![1, 4, 16, 64, 256, 300]);
        assert_eq!(checkpoints(1), vec![1]);
    }

    fn small() -> (DcData, Run) {
        let run = RunParams {
            test_instances: 120,
            tuning_instances: 50,
            solve: crate::common::SolveParams { iterations: 4, particles: 16, horizon: 8, seed: 3, bound_work: 1e5 },
            toy_solve: crate::common::SolveParams {
                iterations: 4,
                particles: 16,
                horizon: 8,
                seed: 3,
                bound_work: 1e5,
            },
            dc_trials: DC_TRIALS,
            joint_training_instances: 1200,
            seed: 5,
        }
        .check()
        .unwrap();
        let cfg = VehicleParams {
            n_classes: 3,
            n_views: 4,
            dim: 12,
            samples_per_cell: 24,
            noise: 2.5,
            class_azimuth_spread_deg: 360.0,
            ..VehicleParams::mstar_like()
        };
        let raw =
            synthetic::vehicles(&cfg.check().unwrap(), &mut crate::common::stream(1, Stream::VehicleData)).unwrap();
        (DcData::prepare(&raw, "small", 5, 0.5, true, &run, Stream::DcPrepare(9)).unwrap(), run)
    }

    #[test]
    fn the_guard_compares_the_solved_graph_and_its_base_on_the_same_folds() {
        let (d, run) = small();
        let folds = d.validation_folds(3, &run, Stream::DcFolds(4)).unwrap();
        let v =
            Validation::new(&folds, |f| f.system(svm(), Fusion::Sum, Vec::new(), &run, Stream::DcSystem(11))).unwrap();
        let spec = Spec::new(singles(4), ObservationKind::HISTOGRAM, DcReward::PAPER, 2);
        let mut settings = run.solve();
        settings.iterations = 3;
        let Guard { solved, alone, difference, ci95 } = guard(&v, &spec, Candidate::InfoGain, &settings, 1).unwrap();
        // The base's figure is the mean of running it alone on the first GUARD_FOLDS folds.
        let mut expected = 0.0;
        for (fd, fsys) in &v.folds[..GUARD_FOLDS] {
            let fs = spec.scenario(fd, fsys).unwrap();
            let out = base_alone(&fs, &DcBase::information_gain(), 1).unwrap();
            assert!(out.iter().all(|o| o.channels == 2));
            expected += accuracy(&out.iter().map(|o| o.correct).collect::<Vec<_>>()) / GUARD_FOLDS as f64;
        }
        assert!((alone - expected).abs() < 1e-12, "{alone} vs {expected}");
        assert!((0.0..=1.0).contains(&solved));
        assert!((difference - (solved - alone)).abs() < 1e-9 && ci95 >= 0.0, "{difference} ± {ci95}");
        assert!(solved > 1.0 / 3.0, "the solved graph is at chance: {solved}");
    }
}
