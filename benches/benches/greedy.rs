//! activerec: one greedy choice of the Infor and Infor+Nearest baselines (the base rules of POMDP-RC's
//! solver), pruned by the information bound against the exhaustive pass over every affordable reading.
//!
//! `cargo bench -p activerec-benches --bench greedy`
//!
//! The scenario is the full run's Table 2 scene S1 (MSTAR-like vehicles: 10 classes, 12 views, 20 PCA
//! dimensions, 8 levels; 12 readings and the S1 distance budget). The beliefs are those met along 40
//! Infor episodes in the planning model, so they range from the uniform start to confident posteriors.
//! A third variant is the exhaustive pass with the gain in its posterior-entropy form
//! `H(X) - E_o H(X | o)` (how session 1 computed it) instead of `H(O) - Σ_c b(c) H(O | c)`.

use std::hint::black_box;
use std::sync::Arc;
use std::time::Duration;

use activerec::rc::{
    Act, Budget, Candidate, Consumption, Heuristic, RcBelief, RecognitionSetup, Scenario, candidates, choose, classify,
    mean_move_distance,
};
use criterion::{Criterion, criterion_group, criterion_main};
use datasets::features::PipelineParams;
use datasets::synthetic::{self, VehicleParams};
use dubins::{Scene, ScenePreset};
use pomdp_core::belief::MixedBelief;
use pomdp_core::{Generative, Pomdp};
use rand::SeedableRng;
use resource_constraints::Resource;

fn scenario() -> Scenario {
    let mut rng = rand::rngs::StdRng::seed_from_u64(2026);
    let raw = synthetic::vehicles(&VehicleParams::mstar_like().check().unwrap(), &mut rng).unwrap();
    let setup =
        RecognitionSetup::fit(&raw, &PipelineParams::paper_vehicles().check().unwrap(), 0.5, 1.0, &mut rng).unwrap();
    let test = setup.instances(&setup.split.test, 10, &mut rng).unwrap();
    let scene = Scene::preset(ScenePreset::S1, raw.n_views()).unwrap();
    let budgets = vec![
        Budget {
            resource: Resource::continuous("distance", "m", scene.distance_budget()).unwrap(),
            consumption: Consumption::Distance(Arc::new(scene.distance_matrix().unwrap())),
        },
        Budget {
            resource: Resource::integer("observations", "count", 12).unwrap(),
            consumption: Consumption::Observations,
        },
    ];
    Scenario::builder(&setup).budgets(budgets).test(test.clone()).tuning(test).build().unwrap()
}

fn beliefs(s: &Scenario, d: f64) -> Vec<RcBelief> {
    let mut out = Vec::new();
    for e in 0..40u64 {
        let mut rng = pomdp_core::rng::stream(7, e);
        let mut state = s.model.initial_state(&mut rng);
        let mut b = MixedBelief::initial(&s.model, s.model.initial_observation(&state).as_ref()).unwrap();
        while !s.model.is_terminal(&state) {
            out.push(b.clone());
            let a = choose(Heuristic::Infor, d, &s.model, &b, &mut rng);
            let step = s.model.step(&state, &a, &mut rng);
            b = b.update(&s.model, &a, &step.observation).unwrap();
            state = step.next;
        }
    }
    out
}

/// The exhaustive pass: every affordable reading's gain, then the best key.
fn exhaustive(s: &Scenario, b: &RcBelief, weight: f64, d: f64) -> Act {
    best_of(candidates(&s.model, b, None), b, weight, d)
}

/// The best key among the informative candidates (ties to the earliest), or classify if none.
fn best_of(mut cands: Vec<Candidate>, b: &RcBelief, weight: f64, d: f64) -> Act {
    cands.retain(|c| c.gain > 1e-9);
    if cands.is_empty() {
        return classify(b);
    }
    let key = |c: &Candidate| (c.gain - weight * c.distance / d, -c.distance);
    let mut best = 0;
    for (i, c) in cands.iter().enumerate() {
        if key(c) > key(&cands[best]) {
            best = i;
        }
    }
    let c = cands[best];
    if c.view == b.visible.inner.view { Act::Observe(c.k) } else { Act::Move(c.view) }
}

/// The gain as session 1 computed it, `H(X) - E_o H(X | o)` (a logarithm per symbol and class).
fn gain_by_posteriors(s: &Scenario, b: &[f64], view: usize, k: usize) -> f64 {
    let obs = s.model.inner().observation_model();
    let h = |p: &[f64]| p.iter().filter(|&&x| x > 0.0).map(|&x| -x * x.ln()).sum::<f64>();
    let mut expected = 0.0;
    let mut post = vec![0.0; b.len()];
    for o in 0..obs.specs()[k].levels() {
        let mut p = 0.0;
        for (c, (&bc, pc)) in b.iter().zip(post.iter_mut()).enumerate() {
            *pc = bc * obs.row(k, view, c)[o];
            p += *pc;
        }
        if p > 0.0 {
            post.iter_mut().for_each(|x| *x /= p);
            expected += p * h(&post);
        }
    }
    (h(b) - expected).max(0.0)
}

/// The exhaustive pass with the posterior-entropy form of the gain.
fn exhaustive_by_posteriors(s: &Scenario, b: &RcBelief, weight: f64, d: f64) -> Act {
    let mut cands: Vec<Candidate> = candidates(&s.model, b, None);
    for c in &mut cands {
        c.gain = gain_by_posteriors(s, b.hidden(), c.view, c.k);
    }
    best_of(cands, b, weight, d)
}

fn greedy(c: &mut Criterion) {
    let s = scenario();
    let d = mean_move_distance(&s.model);
    let bs = beliefs(&s, d);
    let mut rng = pomdp_core::rng::stream(1, 1);
    for (name, weight) in [("Infor", 0.0), ("Infor+Nearest w=0.03", 0.03)] {
        let rule = if weight == 0.0 { Heuristic::Infor } else { Heuristic::InforNearest { weight } };
        // The two must agree before their speeds mean anything.
        for b in &bs {
            assert_eq!(choose(rule, d, &s.model, b, &mut rng), exhaustive(&s, b, weight, d));
        }
        let mut g = c.benchmark_group(format!("greedy choice, {name}, {} beliefs", bs.len()));
        g.warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(3)).sample_size(10);
        g.bench_function("pruned", |bench| {
            bench.iter(|| {
                for b in &bs {
                    black_box(choose(rule, d, &s.model, b, &mut rng));
                }
            })
        });
        g.bench_function("exhaustive", |bench| {
            bench.iter(|| {
                for b in &bs {
                    black_box(exhaustive(&s, b, weight, d));
                }
            })
        });
        g.bench_function("exhaustive, posterior-entropy gain", |bench| {
            bench.iter(|| {
                for b in &bs {
                    black_box(exhaustive_by_posteriors(&s, b, weight, d));
                }
            })
        });
        g.finish();
    }
}

criterion_group!(benches, greedy);
criterion_main!(benches);
