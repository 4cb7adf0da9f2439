//! Property tests of the budget wrapper's invariants (issue 4): no running state has a negative
//! remaining budget; the accounted consumption is the sum of the costs; with unbounded budgets the
//! wrapped model's values are unchanged; `next_visible` deducts exactly what `step` deducts.

mod common;

use common::{Act, Views, view_costs};
use pomdp_core::{Generative, MixedObservable, Pomdp};
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use resource_constraints::{
    Budgeted, CONTINUOUS_TOLERANCE, CostPenalized, Mode, NonClassifyReward, RcObservation, Resource, ResourceKind,
    Status,
};

type Rng = rand::rngs::Xoshiro256PlusPlus;

/// A uniformly random action among those `model` offers in `s`.
fn random_action<M: Pomdp<Action = Act>>(model: &M, s: &M::State, rng: &mut Rng) -> Option<Act> {
    let offered: Vec<Act> = model.actions().iter().copied().filter(|a| model.is_available(s, a)).collect();
    (!offered.is_empty()).then(|| offered[rng.random_range(0..offered.len())])
}

fn setup(
    seed: u64,
    distance: f64,
    observations: u64,
    memory: u64,
    masking: bool,
) -> Budgeted<Views, common::ViewCosts> {
    let inner = Views::random(3, 4, 2, 3, seed);
    let mode = if masking { Mode::Masking } else { Mode::Penalty };
    Budgeted::new(inner, Views::resources(distance, observations, memory), view_costs(), -5.0).unwrap().with_mode(mode)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn budgets_stay_non_negative_and_consumption_is_the_sum_of_costs(
        seed in any::<u64>(),
        distance in 0.0f64..1500.0,
        observations in 0u64..8,
        memory in 0u64..12,
        masking in any::<bool>(),
    ) {
        let rc = setup(seed, distance, observations, memory, masking);
        let resources = rc.resources().to_vec();
        let mut rng = Rng::seed_from_u64(seed ^ 0x5eed);
        for _episode in 0..4 {
            let mut s = rc.initial_state(&mut rng);
            let mut sum = [0.0; 3];
            for _ in 0..40 {
                // Every state has non-negative, in-range budgets; integer ones are whole and exact.
                for (i, r) in resources.iter().enumerate() {
                    let (b, c) = (s.remaining()[i], s.consumed()[i]);
                    prop_assert!(b >= 0.0 && b <= r.budget());
                    prop_assert_eq!(c, sum[i]);
                    match r.kind() {
                        ResourceKind::Integer => prop_assert_eq!(b, r.budget() - c),
                        ResourceKind::Continuous => prop_assert!((r.budget() - c - b).abs() <= CONTINUOUS_TOLERANCE * r.budget() + 1e-9),
                    }
                }
                if rc.is_terminal(&s) {
                    break;
                }
                prop_assert_eq!(s.status(), Status::Active);
                let Some(a) = random_action(&rc, &s, &mut rng) else { break };
                let costs = rc.inner().cost(s.inner().view, &a);
                let step = rc.step(&s, &a, &mut rng);
                match step.next.status() {
                    Status::Active => {
                        for i in 0..3 { sum[i] += costs[i]; }
                    }
                    Status::Depleted { resource } => {
                        // Refused only when the cost really exceeds the budget (beyond the tolerance).
                        let over = s.remaining()[resource] - costs[resource];
                        prop_assert!(over < -CONTINUOUS_TOLERANCE * resources[resource].budget() || (over < 0.0 && resources[resource].kind() == ResourceKind::Integer));
                        prop_assert_eq!(step.reward, -5.0);
                        prop_assert!(!masking, "an offered action was refused in masking mode");
                    }
                    Status::InvalidCost => prop_assert!(false, "valid costs flagged invalid"),
                }
                s = step.next;
            }
        }
    }

    #[test]
    fn next_visible_deducts_what_step_deducts(
        seed in any::<u64>(),
        distance in 0.0f64..1500.0,
        observations in 0u64..8,
        memory in 0u64..12,
        masking in any::<bool>(),
    ) {
        let rc = setup(seed, distance, observations, memory, masking);
        let mut rng = Rng::seed_from_u64(seed ^ 0x7157);
        for _episode in 0..4 {
            let mut s = rc.initial_state(&mut rng);
            let o0 = rc.initial_observation(&s);
            prop_assert_eq!(rc.initial_visible(o0.as_ref()), rc.visible(&s));
            for _ in 0..40 {
                prop_assert_eq!(rc.compose(&rc.visible(&s), rc.hidden(&s)), s.clone());
                if rc.is_terminal(&s) {
                    break;
                }
                let Some(a) = random_action(&rc, &s, &mut rng) else { break };
                let v = rc.visible(&s);
                let step = rc.step(&s, &a, &mut rng);
                let predicted = rc.next_visible(&v, &a, &step.observation);
                prop_assert_eq!(&predicted, &rc.visible(&step.next));
                let l = rc.hidden_likelihood(&v, &a, rc.hidden(&step.next), &step.observation);
                prop_assert!(l > 0.0, "the observation that happened has likelihood {l}");
                // The other kind of observation is impossible.
                let other = match step.observation {
                    RcObservation::Refused => RcObservation::Inner(common::Obs::Dummy),
                    RcObservation::Inner(_) => RcObservation::Refused,
                };
                prop_assert_eq!(rc.hidden_likelihood(&v, &a, rc.hidden(&step.next), &other), 0.0);
                s = step.next;
            }
        }
    }

    #[test]
    fn visible_and_cost_level_fit_tests_agree_with_fits(
        seed in any::<u64>(),
        distance in 0.0f64..1500.0,
        observations in 0u64..8,
        memory in 0u64..12,
        masking in any::<bool>(),
    ) {
        let rc = setup(seed, distance, observations, memory, masking);
        let mut rng = Rng::seed_from_u64(seed ^ 0xf175);
        for _episode in 0..4 {
            let mut s = rc.initial_state(&mut rng);
            for _ in 0..40 {
                let v = rc.visible(&s);
                for a in rc.actions() {
                    // What a belief-level rule sees (the visible part, or costs it computed) gives the
                    // same answer as the whole state.
                    prop_assert_eq!(rc.fits_visible(&v, a), rc.fits(&s, a), "{:?}", a);
                    let costs = rc.inner().cost(s.inner().view, a);
                    let active = s.status() == Status::Active;
                    prop_assert_eq!(active && rc.fits_costs(s.remaining(), &costs), rc.fits(&s, a), "{:?}", a);
                    if masking {
                        prop_assert!(!rc.is_available(&s, a) || rc.fits_visible(&v, a));
                    }
                }
                #[cfg(feature = "serde")]
                {
                    let json = serde_json::to_string(&v).unwrap();
                    prop_assert_eq!(&serde_json::from_str::<resource_constraints::BudgetedVisible<common::Visible>>(&json).unwrap(), &v);
                }
                if rc.is_terminal(&s) {
                    break;
                }
                let Some(a) = random_action(&rc, &s, &mut rng) else { break };
                s = rc.step(&s, &a, &mut rng).next;
            }
        }
    }

    #[test]
    fn unbounded_budgets_leave_the_wrapped_model_unchanged(seed in any::<u64>(), sense in -2.0f64..0.0, keep in any::<bool>()) {
        let mut inner = Views::random(3, 4, 2, 3, seed);
        // Eq. (6) drops non-classify rewards; with them kept (or zero) the values must agree exactly.
        inner.sense_reward = if keep { sense } else { 0.0 };
        let unbounded = vec![
            Resource::unbounded("distance", "m", ResourceKind::Continuous),
            Resource::unbounded("observations", "count", ResourceKind::Integer),
            Resource::unbounded("memory", "units", ResourceKind::Integer),
        ];
        let rule = if keep { NonClassifyReward::Inner } else { NonClassifyReward::Zero };
        let rc = Budgeted::new(inner.clone(), unbounded, view_costs(), -5.0).unwrap().with_non_classify_reward(rule);
        let zero = CostPenalized::new(inner.clone(), vec![0.0; 3], view_costs()).unwrap();
        let (mut ra, mut rb, mut rp) = (Rng::seed_from_u64(seed), Rng::seed_from_u64(seed), Rng::seed_from_u64(seed));
        let mut pick = Rng::seed_from_u64(!seed);
        let (mut s, mut t, mut u) = (rc.initial_state(&mut ra), inner.initial_state(&mut rb), zero.initial_state(&mut rp));
        let (mut va, mut vb, mut vp) = (0.0, 0.0, 0.0);
        for _ in 0..60 {
            prop_assert_eq!(s.inner(), &t);
            prop_assert_eq!(&u, &t);
            prop_assert_eq!(rc.is_terminal(&s), inner.is_terminal(&t));
            if inner.is_terminal(&t) { break; }
            let a = inner.actions()[pick.random_range(0..inner.actions().len())];
            let (x, y, z) = (rc.step(&s, &a, &mut ra), inner.step(&t, &a, &mut rb), zero.step(&u, &a, &mut rp));
            prop_assert_eq!(&x.observation, &RcObservation::Inner(y.observation));
            prop_assert_eq!(x.terminal, y.terminal);
            prop_assert_eq!(x.reward, y.reward);
            prop_assert_eq!(z.reward, y.reward);
            va += x.reward; vb += y.reward; vp += z.reward;
            (s, t, u) = (x.next, y.next, z.next);
        }
        prop_assert_eq!(va, vb);
        prop_assert_eq!(vp, vb);
    }

    #[test]
    fn cost_penalised_reward_is_eq_4(seed in any::<u64>(), a0 in 0.0f64..2.0, a1 in 0.0f64..2.0, a2 in 0.0f64..2.0) {
        let inner = Views::random(2, 3, 2, 2, seed);
        let pen = CostPenalized::new(inner.clone(), vec![a0, a1, a2], view_costs()).unwrap();
        let (mut ra, mut rb) = (Rng::seed_from_u64(seed), Rng::seed_from_u64(seed));
        let mut pick = Rng::seed_from_u64(!seed);
        let (mut s, mut t) = (pen.initial_state(&mut ra), inner.initial_state(&mut rb));
        let mut total_cost = [0.0; 3];
        let (mut vp, mut vi) = (0.0, 0.0);
        while !inner.is_terminal(&t) {
            let a = inner.actions()[pick.random_range(0..inner.actions().len())];
            let c = inner.cost(t.view, &a);
            let (x, y) = (pen.step(&s, &a, &mut ra), inner.step(&t, &a, &mut rb));
            prop_assert_eq!(x.reward, y.reward - (a0 * c[0] + a1 * c[1] + a2 * c[2]));
            for i in 0..3 { total_cost[i] += c[i]; }
            vp += x.reward; vi += y.reward;
            (s, t) = (x.next, y.next);
        }
        // The return is R_c - sum_i alpha_i n_i (eq. (4)), up to summation order.
        let expected = vi - (a0 * total_cost[0] + a1 * total_cost[1] + a2 * total_cost[2]);
        prop_assert!((vp - expected).abs() <= 1e-9 * (1.0 + expected.abs()));
    }
}
