//! The model-consistency checker on random table models: consistent ones pass, ones whose sampler
//! draws from a row far from the stated one are caught, and the report does not depend on anything
//! but the seed.

use pomdp_core::check::{CheckParams, Finding, check_mixed, reachable_states};
use pomdp_core::rand::{Rng, RngExt};
use pomdp_core::{Generative, MixedObservable, Pomdp, Step, sample_dense};
use proptest::prelude::*;

/// A hidden class among `stated.len()`; each of two sensors (actions 0, 1) reads an observation from
/// `rows[action][class]`; action 2 ends the episode. The visible part counts readings (at most 4).
/// The sampler draws from `sampled`, the likelihood states `stated`.
#[derive(Debug, Clone)]
struct Table {
    stated: Vec<Vec<Vec<f64>>>,
    sampled: Vec<Vec<Vec<f64>>>,
}

impl Pomdp for Table {
    type State = (u8, usize);
    type Action = u8;
    type Observation = usize;
    fn actions(&self) -> &[u8] {
        &[0, 1, 2]
    }
    fn discount(&self) -> f64 {
        1.0
    }
    fn is_terminal(&self, s: &(u8, usize)) -> bool {
        s.0 >= 4
    }
}

impl Generative for Table {
    fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> (u8, usize) {
        (0, rng.random_range(0..self.stated[0].len()))
    }
    fn step<R: Rng + ?Sized>(&self, s: &(u8, usize), a: &u8, rng: &mut R) -> Step<(u8, usize), usize> {
        if *a == 2 {
            return Step { next: (4, s.1), observation: 0, reward: 1.0, terminal: true };
        }
        let row = &self.sampled[usize::from(*a)][s.1];
        let o = sample_dense(row, row.iter().sum(), rng);
        let next = (s.0 + 1, s.1);
        Step { next, observation: o, reward: 0.0, terminal: self.is_terminal(&next) }
    }
}

impl MixedObservable for Table {
    type Visible = u8;
    fn hidden_count(&self) -> usize {
        self.stated[0].len()
    }
    fn visible(&self, s: &(u8, usize)) -> u8 {
        s.0
    }
    fn hidden(&self, s: &(u8, usize)) -> usize {
        s.1
    }
    fn compose(&self, v: &u8, h: usize) -> (u8, usize) {
        (*v, h)
    }
    fn initial_visible(&self, _: Option<&usize>) -> u8 {
        0
    }
    fn initial_hidden(&self, _: &u8) -> Vec<f64> {
        let n = self.hidden_count();
        vec![1.0 / n as f64; n]
    }
    fn next_visible(&self, v: &u8, a: &u8, _: &usize) -> u8 {
        if *a == 2 { 4 } else { v + 1 }
    }
    fn hidden_likelihood(&self, _: &u8, a: &u8, h: usize, o: &usize) -> f64 {
        if *a == 2 {
            return if *o == 0 { 1.0 } else { 0.0 };
        }
        self.stated[usize::from(*a)][h].get(*o).copied().unwrap_or(0.0)
    }
    fn observation_distribution(&self, v: &u8, a: &u8, h: usize, out: &mut Vec<(usize, f64)>) -> bool {
        let n = if *a == 2 { 1 } else { self.stated[usize::from(*a)][h].len() };
        out.extend((0..n).map(|o| (o, self.hidden_likelihood(v, a, h, &o))).filter(|&(_, p)| p > 0.0));
        true
    }
    fn expected_reward(&self, _: &u8, _: usize, a: &u8) -> Option<f64> {
        Some(if *a == 2 { 1.0 } else { 0.0 })
    }
}

/// Random rows: `classes` x `levels` per sensor, every entry at least 0.02.
fn rows(classes: usize, levels: usize, seed: u64) -> Vec<Vec<Vec<f64>>> {
    let mut rng = pomdp_core::rng::stream(seed, 0);
    (0..2)
        .map(|_| {
            (0..classes)
                .map(|_| {
                    let w: Vec<f64> = (0..levels).map(|_| 0.1 + rng.random::<f64>()).collect();
                    let t: f64 = w.iter().sum();
                    w.iter().map(|x| x / t).collect()
                })
                .collect()
        })
        .collect()
}

/// `row` moved towards a point mass on its least likely value by total variation `tv`.
fn perturbed(row: &[f64], tv: f64) -> Vec<f64> {
    let low = (0..row.len()).min_by(|&i, &j| row[i].total_cmp(&row[j])).unwrap_or(0);
    let lambda = tv / (1.0 - row[low]);
    row.iter().enumerate().map(|(i, p)| (1.0 - lambda) * p + if i == low { lambda } else { 0.0 }).collect()
}

fn params(seed: u64) -> CheckParams {
    // A false alarm at most once in a million runs, so that the properties below cannot flake.
    CheckParams { samples: 3000, confidence: 1.0 - 1e-6, seed, max_findings: 50 }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// A model whose sampler draws from its stated rows passes, at states found by simulation.
    #[test]
    fn consistent_models_pass(classes in 2usize..5, levels in 2usize..6, seed in any::<u64>()) {
        let r = rows(classes, levels, seed);
        let m = Table { stated: r.clone(), sampled: r };
        let states = reachable_states(&m, 30, 6, 12, seed).unwrap();
        let report = check_mixed(&m, &states, &params(seed)).unwrap();
        prop_assert!(report.is_consistent(), "{}", report);
        prop_assert!(report.observations_enumerated);
    }

    /// A sampler 0.15 in total variation away from one stated row is caught at that row.
    #[test]
    fn a_distant_row_is_caught(classes in 2usize..5, levels in 2usize..6, seed in any::<u64>(), sensor in 0usize..2) {
        let stated = rows(classes, levels, seed);
        let mut sampled = stated.clone();
        let class = (seed % classes as u64) as usize;
        sampled[sensor][class] = perturbed(&stated[sensor][class], 0.15);
        let m = Table { stated, sampled };
        let states: Vec<_> = (0..classes).map(|h| (0u8, h)).collect();
        let report = check_mixed(&m, &states, &params(seed)).unwrap();
        prop_assert_eq!(report.findings_total, 1, "{}", report);
        let d = &report.findings[0];
        prop_assert_eq!(d.state_index, class);
        prop_assert_eq!(d.action.as_str(), if sensor == 0 { "0" } else { "1" });
        let is_observation = matches!(d.kind, Finding::Observation { hidden_next, .. } if hidden_next == class);
        prop_assert!(is_observation, "{}", report);
    }
}

#[test]
fn a_sampler_that_draws_outside_the_stated_support_is_caught_exactly() {
    let stated = vec![vec![vec![0.5, 0.5, 0.0], vec![0.0, 0.5, 0.5]]; 2];
    let mut sampled = stated.clone();
    sampled[1][0] = vec![0.49, 0.49, 0.02];
    let m = Table { stated, sampled };
    let report = check_mixed(&m, &[(0, 0), (0, 1)], &params(3)).unwrap();
    assert!(
        report
            .findings
            .iter()
            .any(|d| d.action == "1" && matches!(&d.kind, Finding::Impossible { what, .. } if what == "o=2 with h'=0")),
        "{report}"
    );
}

#[test]
fn the_report_depends_on_the_seed_only() {
    let stated = rows(3, 4, 9);
    let mut sampled = stated.clone();
    sampled[0][1] = perturbed(&stated[0][1], 0.05);
    let m = Table { stated, sampled };
    let states = reachable_states(&m, 20, 5, 10, 2).unwrap();
    let a = check_mixed(&m, &states, &params(5)).unwrap();
    let b = check_mixed(&m, &states, &params(5)).unwrap();
    assert_eq!(a, b);
    assert_eq!(a.samples, a.pairs * 3000);
}
