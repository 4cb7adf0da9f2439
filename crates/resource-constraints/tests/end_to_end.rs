//! End to end: budgeted and cost-penalised models solved exactly on a small belief tree and evaluated
//! with the accounting; masking against the penalty; determinism of the accounting.

mod common;

use common::exact::{TreePolicy, solve};
use common::tempting::{DUMMY, Tempting, majority_accuracy, observation_cost};
use common::{Views, view_costs};
use pomdp_core::sim::{EvalParams, EvalPlan, simulate_many};
use pomdp_core::{MixedBelief, MixedObservable, Policy, Pomdp};
use rand::{Rng, RngExt};
use resource_constraints::{Budgeted, CostPenalized, Lifted, Mode, RcObservation, Resource, evaluate_usage};

const EPISODES: usize = 10_000;

fn settings(seed: u64) -> EvalPlan {
    EvalParams { episodes: EPISODES, max_steps: 50, seed }.check().unwrap()
}

fn rc_model(budget: u64) -> Budgeted<Tempting, common::tempting::TemptingCosts> {
    Budgeted::new(
        Tempting::new(0.7),
        vec![Resource::integer("observations", "count", budget).unwrap()],
        observation_cost(),
        -5.0,
    )
    .unwrap()
}

fn rc_observations() -> Vec<RcObservation<u8>> {
    vec![RcObservation::Inner(0), RcObservation::Inner(1), RcObservation::Inner(DUMMY), RcObservation::Refused]
}

/// The fraction of episodes that ended with the right class.
fn accuracy<M, P>(model: &M, policy: &P, correct: impl Fn(&M::State) -> bool + Sync) -> f64
where
    M: pomdp_core::Generative + Sync,
    P: Policy<M> + Clone + Send + Sync,
{
    let hits = simulate_many(model, policy, &settings(7), |_, o| correct(&o.final_state)).unwrap();
    hits.iter().filter(|&&h| h).count() as f64 / hits.len() as f64
}

#[test]
fn the_budget_aware_policy_never_depletes_and_the_blind_one_does() {
    let rc = rc_model(3);
    // Budget 3: at most 3 observations and a classification, so depth 4 reaches every leaf.
    let tree = solve(&rc, &rc_observations(), 5);
    let best = majority_accuracy(0.7, 3);
    assert!((tree.value - 10.0 * best).abs() < 1e-9, "exact value {} vs 10 x {best}", tree.value);
    let aware = TreePolicy::new(tree);
    let report = evaluate_usage(&rc, &aware, &settings(7)).unwrap();
    println!("budget-aware:\n{report}");
    assert_eq!(report.depleted_fraction, 0.0);
    assert_eq!(report.invalid_cost_fraction, 0.0);
    assert_eq!(report.mean_consumed[0] + report.mean_remaining[0], 3.0);
    let acc = accuracy(&rc, &aware, |s| s.inner().correct());
    println!("budget-aware accuracy {acc:.4} (exact {best:.4})");
    assert!((acc - best).abs() < 0.02, "accuracy {acc}");
    assert!((report.mean_return - 10.0 * acc).abs() < 1e-9);

    // Planned on the inner model, where observations are free: it observes 5 times.
    let inner = Tempting::new(0.7);
    let blind_tree = solve(&inner, &[0, 1, DUMMY], 6);
    assert!(blind_tree.value > 10.0 * best);
    let blind = Lifted::new(TreePolicy::new(blind_tree), &inner);
    let blind_report = evaluate_usage(&rc, &blind, &settings(7)).unwrap();
    println!("budget-blind:\n{blind_report}");
    assert!(blind_report.depleted_fraction > 0.5, "{}", blind_report.depleted_fraction);
    assert!(blind_report.mean_return < report.mean_return);
}

#[test]
fn the_cost_penalised_baseline_trades_accuracy_against_depletion() {
    let rc = rc_model(3);
    let best = majority_accuracy(0.7, 3);
    let run = |alpha: f64| {
        let pen = CostPenalized::new(Tempting::new(0.7), vec![alpha], observation_cost()).unwrap();
        let tree = solve(&pen, &[0, 1, DUMMY], 8);
        let policy = Lifted::new(TreePolicy::new(tree), &pen);
        let report = evaluate_usage(&rc, &policy, &settings(11)).unwrap();
        let acc = accuracy(&rc, &policy, |s| s.inner().correct());
        println!(
            "alpha = {alpha}: accuracy {acc:.4}, depleted {:.4}, remaining {:.3}",
            report.depleted_fraction, report.mean_remaining[0]
        );
        (acc, report)
    };
    // A small alpha buys more observations than the budget allows ...
    let (_, cheap) = run(0.05);
    assert!(cheap.depleted_fraction > 0.2, "{}", cheap.depleted_fraction);
    // ... a large one stays within the budget but gives up accuracy.
    let (acc, dear) = run(2.5);
    assert_eq!(dear.depleted_fraction, 0.0);
    assert!(acc < best - 0.05, "accuracy {acc} vs {best}");
}

/// Chooses uniformly among the actions the model offers, tracking the visible part with an exact
/// belief (so that it knows the remaining budgets).
#[derive(Clone, Default)]
struct OfferedRandom {
    belief: Option<MixedBelief<<Budgeted<Views, common::ViewCosts> as MixedObservable>::Visible>>,
}

type ViewsRc = Budgeted<Views, common::ViewCosts>;

impl Policy<ViewsRc> for OfferedRandom {
    fn reset<R: Rng + ?Sized>(
        &mut self,
        m: &ViewsRc,
        o: Option<&RcObservation<common::Obs>>,
        _: &mut R,
    ) -> pomdp_core::Result<()> {
        self.belief = Some(MixedBelief::initial(m, o)?);
        Ok(())
    }
    fn act<R: Rng + ?Sized>(&mut self, m: &ViewsRc, rng: &mut R) -> common::Act {
        let b = self.belief.as_ref().unwrap();
        let s = m.compose(&b.visible, 0);
        let offered: Vec<_> = m.actions().iter().filter(|a| m.is_available(&s, a)).copied().collect();
        offered[rng.random_range(0..offered.len())]
    }
    fn observe<R: Rng + ?Sized>(
        &mut self,
        m: &ViewsRc,
        a: &common::Act,
        o: &RcObservation<common::Obs>,
        _: &mut R,
    ) -> pomdp_core::Result<()> {
        self.belief = Some(self.belief.as_ref().unwrap().update(m, a, o)?);
        Ok(())
    }
}

#[test]
fn masking_never_penalises_an_offered_action() {
    let views = Views::random(3, 4, 2, 3, 42);
    let make =
        |mode| Budgeted::new(views.clone(), Views::resources(400.0, 4, 6), view_costs(), -5.0).unwrap().with_mode(mode);
    let masked = evaluate_usage(&make(Mode::Masking), &OfferedRandom::default(), &settings(3)).unwrap();
    let penalised = evaluate_usage(&make(Mode::Penalty), &OfferedRandom::default(), &settings(3)).unwrap();
    println!("masking:\n{masked}penalty:\n{penalised}");
    assert_eq!(masked.depleted_fraction, 0.0);
    assert_eq!(masked.unfinished_fraction, 0.0);
    assert!(penalised.depleted_fraction > 0.1, "{}", penalised.depleted_fraction);
    for r in [&masked, &penalised] {
        for i in 0..3 {
            assert!(r.mean_remaining[i] >= 0.0 && r.mean_remaining[i] <= r.budgets[i]);
            assert!((r.mean_consumed[i] + r.mean_remaining[i] - r.budgets[i]).abs() <= 1e-9 * r.budgets[i]);
        }
    }
}

#[test]
fn accounting_is_deterministic_for_any_thread_count() {
    let views = Views::random(3, 4, 2, 3, 5);
    let rc = Budgeted::new(views, Views::resources(600.0, 5, 8), view_costs(), -5.0).unwrap();
    let run = |threads| {
        rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(|| {
            evaluate_usage(
                &rc,
                &OfferedRandom::default(),
                &EvalParams { episodes: 2000, max_steps: 50, seed: 9 }.check().unwrap(),
            )
            .unwrap()
        })
    };
    assert_eq!(run(1), run(2));
}

#[test]
fn the_unbudgeted_model_and_its_tree_agree() {
    // With a budget that never binds, the budgeted tree's value is the inner tree's value.
    let inner = Tempting::new(0.7);
    let big = Budgeted::new(
        inner.clone(),
        vec![Resource::integer("observations", "count", 100).unwrap()],
        observation_cost(),
        -5.0,
    )
    .unwrap();
    let a = solve(&big, &rc_observations(), 6).value;
    let b = solve(&inner, &[0, 1, DUMMY], 6).value;
    assert!((a - b).abs() < 1e-12, "{a} vs {b}");
}
