//! Where the admissible upper bound stands on the paper's largest models, and what a policy reaches.
//!
//! For the MSTAR-like model of Table 2 (ten classes, twelve views of twenty features at eight
//! levels, twelve readings) and the CVDOME-like model of Table 3 (eight classes, ten features per
//! view), built as `reproduce` builds them (seed 2026), this prints at the uniform prior b0:
//!
//! - the bound POMDP-RC's solves use (the grid bound of all classes, and the smaller of it and the
//!   group bound), and the group bound for groups of 2 to 5 classes;
//! - the two-class bounds of the pairs hardest to tell apart, each on a fine grid;
//! - lower bounds on the optimum from policies that commit to twelve readings in advance (chosen
//!   greedily by their sampled accuracy, labelled by the posterior's most likely class): with every
//!   reading within reach, and within the seven consecutive views that S1's distance budget reaches
//!   from each start.
//!
//! The optimum of the model lies between the best policy's value and the bound; a bound "clearly
//! below r_c" needs a relaxation whose own optimum is below it.
//!
//! ```sh
//! cargo run --release --example bound_study
//! ```

use std::time::Instant;

use activerec::common::{Stream, stream};
use activerec::experiments::RunParams;
use activerec::rc::{Budget, Consumption, RecognitionSetup, Scenario, recognition_bound};
use datasets::features::PipelineParams;
use datasets::synthetic::{self, VehicleParams};
use dubins::{Scene, ScenePreset};
use mcvi_solver::bounds::{GridBound, GroupBound};
use rand::{RngExt, SeedableRng};
use resource_constraints::Resource;

/// The readings to plan with: p(symbol | class) of reading `r` (view r / features, feature
/// r % features) for every class.
struct Tables {
    rows: Vec<Vec<Vec<f64>>>,
    classes: usize,
}

/// Sampled episodes: the class and the symbol of every reading in `allowed`.
fn draw(t: &Tables, allowed: &[usize], samples: usize, seed: u64) -> Vec<(usize, Vec<usize>)> {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    (0..samples)
        .map(|_| {
            let c = rng.random_range(0..t.classes);
            let symbols = allowed
                .iter()
                .map(|&r| {
                    let row = &t.rows[r][c];
                    let u: f64 = rng.random();
                    let mut acc = 0.0;
                    row.iter()
                        .position(|p| {
                            acc += p;
                            u < acc
                        })
                        .unwrap_or(row.len() - 1)
                })
                .collect();
            (c, symbols)
        })
        .collect()
}

/// The share of `data` whose most likely class given the readings `chosen` (indices into
/// `allowed`) is the true one.
fn accuracy(logs: &[Vec<Vec<f64>>], classes: usize, chosen: &[usize], data: &[(usize, Vec<usize>)]) -> f64 {
    let right = data
        .iter()
        .filter(|(c, symbols)| {
            let score = |k: usize| chosen.iter().map(|&a| logs[a][k][symbols[a]]).sum::<f64>();
            (0..classes).map(|k| (score(k), k)).fold((f64::NEG_INFINITY, 0), |b, x| if x.0 > b.0 { x } else { b }).1
                == *c
        })
        .count();
    right as f64 / data.len() as f64
}

/// The accuracy of `n` distinct readings from `allowed`, chosen one at a time by their accuracy on
/// 4,000 sampled episodes and measured on 4,000 others.
fn committed_plan(t: &Tables, allowed: &[usize], n: usize, seed: u64) -> f64 {
    let logs: Vec<Vec<Vec<f64>>> = allowed
        .iter()
        .map(|&r| t.rows[r].iter().map(|row| row.iter().map(|p| p.max(1e-300).ln()).collect()).collect())
        .collect();
    let tune = draw(t, allowed, 4000, seed);
    let mut chosen: Vec<usize> = Vec::new();
    for _ in 0..n.min(allowed.len()) {
        let mut best = (-1.0, 0);
        for a in 0..allowed.len() {
            if chosen.contains(&a) {
                continue;
            }
            chosen.push(a);
            let acc = accuracy(&logs, t.classes, &chosen, &tune);
            chosen.pop();
            if acc > best.0 {
                best = (acc, a);
            }
        }
        chosen.push(best.1);
    }
    accuracy(&logs, t.classes, &chosen, &draw(t, allowed, 4000, seed + 1))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let run = RunParams::full().check()?;
    let readings_budget = 12;
    for (name, cfg, train) in [
        ("Table 2 (MSTAR-like)", VehicleParams::mstar_like(), 0.5),
        ("Table 3 (CVDOME-like)", VehicleParams::cvdome_like(), 0.3),
    ] {
        let started = Instant::now();
        let raw = synthetic::vehicles(&cfg.check()?, &mut stream(run.seed(), Stream::VehicleData))?;
        let mut rng = stream(run.seed(), Stream::VehicleSplit);
        let setup = RecognitionSetup::fit(&raw, &PipelineParams::paper_vehicles().check()?, train, 1.0, &mut rng)?;
        let instances = setup.instances(&setup.split.test, 10, &mut rng)?;
        let scene = Scene::preset(ScenePreset::S1, raw.n_views())?;
        let matrix = scene.distance_matrix()?;
        let budgets = vec![
            Budget {
                resource: Resource::continuous("distance", "m", scene.distance_budget())?,
                consumption: Consumption::Distance(std::sync::Arc::new(matrix.clone())),
            },
            Budget {
                resource: Resource::integer("observations", "count", readings_budget as u64)?,
                consumption: Consumption::Observations,
            },
        ];
        let s = Scenario::builder(&setup).budgets(budgets).test(instances.clone()).tuning(instances).build()?;
        let obs = s.model.inner().observation_model();
        let (classes, views, features) = (obs.n_classes(), obs.n_views(), obs.specs().len());
        let rows: Vec<Vec<Vec<f64>>> = (0..views * features)
            .map(|r| (0..classes).map(|c| obs.row(r % features, r / features, c).to_vec()).collect())
            .collect();
        let symbols = obs.specs().iter().map(|s| s.levels()).max().unwrap_or(1);
        let uniform = vec![1.0 / classes as f64; classes];
        println!(
            "{name}: {classes} classes, {views} views x {features} features of {symbols} levels, {readings_budget} readings"
        );

        let bound = recognition_bound(&s.model)?;
        let class_bound = bound.class_bound();
        println!(
            "  U(b0) of the solves: grid of all classes (resolution {}) {:.3}; with the group bound {:.3}",
            class_bound.grid().resolution(),
            class_bound.grid().value(readings_budget, &uniform),
            class_bound.value(readings_budget, &uniform)
        );
        let costs = vec![1; rows.len()];
        let work: f64 =
            std::env::var("WORK").ok().and_then(|w| w.parse().ok()).unwrap_or(activerec::rc::GROUP_BOUND_WORK);
        for size in 2..=5 {
            let t = Instant::now();
            let g = GroupBound::confusable(10.0, classes, &rows, &costs, true, 1.0, readings_budget, size, work)?;
            println!(
                "  group bound, groups of {size}: {:.3} ({:.1} s; groups {:?})",
                g.value(readings_budget, &uniform),
                t.elapsed().as_secs_f64(),
                g.groups()
            );
        }
        let mut pairs = Vec::new();
        for i in 0..classes {
            for j in i + 1..classes {
                let two: Vec<Vec<Vec<f64>>> = rows.iter().map(|t| vec![t[i].clone(), t[j].clone()]).collect();
                let grid = GridBound::new(10.0, 2, &two, true, 1.0, readings_budget, 64)?;
                pairs.push((grid.value(readings_budget, &[0.5, 0.5]), i, j));
            }
        }
        pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
        let hardest: Vec<String> = pairs.iter().take(5).map(|(v, i, j)| format!("{i}-{j} {v:.3}")).collect();
        println!("  two-class bounds, the five hardest pairs: {}", hardest.join(", "));

        let tables = Tables { rows, classes };
        let everything: Vec<usize> = (0..views * features).collect();
        let relaxed = committed_plan(&tables, &everything, readings_budget, 5);
        println!(
            "  committed plan, every reading within reach: {:.1}% (a lower bound on that relaxation's optimum)",
            100.0 * relaxed
        );
        // The views a route through consecutive views reaches within S1's distance budget.
        let mut feasible = 0.0;
        let mut spans = Vec::new();
        for start in 0..views {
            let mut route = vec![start];
            let mut spent = 0.0;
            loop {
                let here = *route.last().unwrap_or(&start);
                let next = (here + 1) % views;
                let hop = matrix.get(here, next)?;
                if next == start || spent + hop > scene.distance_budget() {
                    break;
                }
                spent += hop;
                route.push(next);
            }
            spans.push(route.len());
            let allowed: Vec<usize> =
                route.iter().flat_map(|&v| (0..features).map(move |k| v * features + k)).collect();
            feasible += committed_plan(&tables, &allowed, readings_budget, 7 + start as u64);
        }
        println!(
            "  committed plan within S1's reach ({}-{} consecutive views), mean over the start views: {:.1}% (a lower bound on the optimum)",
            spans.iter().min().unwrap_or(&0),
            spans.iter().max().unwrap_or(&0),
            100.0 * feasible / views as f64
        );
        println!("  ({:.0} s)", started.elapsed().as_secs_f64());
    }
    Ok(())
}
