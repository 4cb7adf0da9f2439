//! End to end with `mcvi-solver`: on a model where depleting the budget is possible and tempting, the
//! policy MCVI finds for the budgeted model depletes no budget in 10,000 evaluation episodes.
//!
//! The model (`common::tempting`): a hidden class in {0, 1}; "observe" is 70% informative, free in
//! reward, and costs one unit of an observation budget of 3; classifying pays r_c = 10 if right;
//! r_p = -5; discount 1. More observations always raise the accuracy, so a policy that ignores the
//! budget keeps observing. The optimum observes three times and takes the majority: accuracy
//! 0.7^3 + 3 * 0.7^2 * 0.3 = 0.784, value 7.84.

mod common;

use common::tempting::{Tempting, majority_accuracy, observation_cost};
use mcvi_solver::SolverParams;
use pomdp_core::sim::{EvalParams, EvalPlan, simulate_many};
use resource_constraints::{Budgeted, Lifted, Mode, Resource, evaluate_usage};

const EPISODES: usize = 10_000;
const R_C: f64 = 10.0;

fn budgeted(mode: Mode) -> Budgeted<Tempting, common::tempting::TemptingCosts> {
    Budgeted::new(
        Tempting::new(0.7),
        vec![Resource::integer("observations", "count", 3).unwrap()],
        observation_cost(),
        -5.0,
    )
    .unwrap()
    .with_mode(mode)
}

fn solver() -> mcvi_solver::Solver {
    SolverParams::new().particles(200).root_samples(1000).horizon(12).iterations(200).seed(3).check().unwrap()
}

fn settings() -> EvalPlan {
    EvalParams { episodes: EPISODES, max_steps: 50, seed: 17 }.check().unwrap()
}

#[test]
fn mcvi_on_the_budgeted_model_depletes_nothing() {
    let best = majority_accuracy(0.7, 3);
    for mode in [Mode::Penalty, Mode::Masking] {
        let rc = budgeted(mode);
        // The class is the only hidden part, and only a correct classification pays: U = r_c bounds
        // every state's value (see mcvi_solver::MixedBackend).
        let solution = solver().solve_mixed(&rc, |_| R_C).unwrap();
        let policy = solution.controller();
        let report = evaluate_usage(&rc, &policy, &settings()).unwrap();
        let hits = simulate_many(&rc, &policy, &settings(), |_, o| o.final_state.inner().correct()).unwrap();
        let accuracy = hits.iter().filter(|&&h| h).count() as f64 / EPISODES as f64;
        println!(
            "{mode:?}: bounds [{:.3}, {:.3}] after {} iterations ({:?}), {} graph nodes; accuracy {accuracy:.4} (optimum {best:.4})\n{report}",
            solution.lower_bound,
            solution.upper_bound,
            solution.iterations,
            solution.stop,
            solution.graph.len()
        );
        assert_eq!(report.depleted_fraction, 0.0, "{mode:?}: {report}");
        assert_eq!(report.invalid_cost_fraction, 0.0);
        assert_eq!(report.unfinished_fraction, 0.0);
        assert!(report.mean_consumed[0] <= 3.0);
        // Near the optimum: it uses the budget rather than classifying blindly.
        assert!(accuracy > best - 0.03, "{mode:?}: accuracy {accuracy} vs optimum {best}");
        assert!((report.mean_return - R_C * accuracy).abs() < 1e-9);
    }
}

#[test]
fn mcvi_on_the_unbudgeted_model_is_tempted() {
    // Planned without budgets (observations free), the policy observes beyond the budget when it is
    // run against it: the temptation the budgeted model removes.
    let inner = Tempting::new(0.7);
    let solution = solver().solve_mixed(&inner, |_| R_C).unwrap();
    let blind = Lifted::new(solution.controller(), &inner);
    let rc = budgeted(Mode::Penalty);
    let report = evaluate_usage(&rc, &blind, &settings()).unwrap();
    println!("budget-blind MCVI policy:\n{report}");
    assert!(report.depleted_fraction > 0.5, "{report}");
}
