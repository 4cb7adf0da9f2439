//! What the data look like through the paper's observation pipeline.
//!
//! Prints (1) 1-nearest-neighbour accuracy of each mfeat feature set (the six "sensors"), on the raw
//! standardized features and on the 20-d PCA projection fitted on train; (2) per-view accuracy of a
//! naive Bayes classifier on the quantized symbols (PCA 20, 8 levels) of the synthetic MSTAR-like and
//! CVDOME-like vehicles, i.e. how informative each view is for the POMDP; (3) the 1-D toy under
//! uniform and hand-made non-uniform quantizers. Seeded and deterministic.
//!
//! Run: `cargo run -p activerec-datasets --example summary --release`

use datasets::Dataset;
use datasets::features::{Encoded, Pipeline, PipelineParams, QuantizerSpec, Scaling};
use datasets::quantize::Quantizer;
use rand::SeedableRng;
use rand::rngs::StdRng;

fn one_nn(d: &Dataset, train: &[usize], test: &[usize], s: usize) -> f64 {
    let ok = test
        .iter()
        .filter(|&&i| {
            let x = &d.samples()[i].features[s];
            let nn = train
                .iter()
                .min_by(|&&a, &&b| {
                    let da: f64 = d.samples()[a].features[s].iter().zip(x).map(|(p, q)| (p - q) * (p - q)).sum();
                    let db: f64 = d.samples()[b].features[s].iter().zip(x).map(|(p, q)| (p - q) * (p - q)).sum();
                    da.total_cmp(&db)
                })
                .unwrap();
            d.samples()[*nn].class == d.samples()[i].class
        })
        .count();
    ok as f64 / test.len() as f64
}

/// Naive Bayes on the symbols of sensor `s` at view `v`, with add-one smoothing.
fn naive_bayes_view(d: &Dataset, enc: &Encoded, train: &[usize], test: &[usize], v: usize, s: usize) -> f64 {
    let levels = &enc.levels()[s];
    let mut counts: Vec<Vec<Vec<f64>>> =
        (0..d.n_classes()).map(|_| levels.iter().map(|&l| vec![1.0; l]).collect()).collect();
    for &i in train.iter().filter(|&&i| d.samples()[i].view == v) {
        let c = d.samples()[i].class;
        for (f, &o) in enc.sample_symbols(i, s).unwrap().iter().enumerate() {
            counts[c][f][o as usize] += 1.0;
        }
    }
    let test: Vec<usize> = test.iter().copied().filter(|&i| d.samples()[i].view == v).collect();
    let ok = test
        .iter()
        .filter(|&&i| {
            let sym = enc.sample_symbols(i, s).unwrap();
            let score = |c: usize| -> f64 {
                sym.iter()
                    .enumerate()
                    .map(|(f, &o)| (counts[c][f][o as usize] / counts[c][f].iter().sum::<f64>()).ln())
                    .sum()
            };
            (0..d.n_classes()).max_by(|&a, &b| score(a).total_cmp(&score(b))).unwrap() == d.samples()[i].class
        })
        .count();
    ok as f64 / test.len() as f64
}

fn main() -> datasets::Result<()> {
    // (1) mfeat.
    let all = datasets::mfeat::load_all()?;
    let split = all.split(0.5, &mut StdRng::seed_from_u64(1))?;
    let raw_cfg =
        PipelineParams { scaling: Scaling::Standardize, pca_dims: None, quantizer: QuantizerSpec::Uniform { bits: 3 } };
    let raw = Pipeline::fit(&all, &split.train, &raw_cfg.check()?)?.reduce_dataset(&all)?;
    let pca = Pipeline::fit(&all, &split.train, &PipelineParams::paper_vehicles().check()?)?;
    let reduced = pca.reduce_dataset(&all)?;
    let enc = pca.encode(&all)?;
    println!("mfeat, 50/50 stratified split (seed 1), 1000 test digits");
    println!("{:<5} {:>4} {:>10} {:>10} {:>14}", "set", "dim", "1-NN std", "1-NN PCA", "NB PCA+8 lev");
    for (s, sensor) in all.sensors().iter().enumerate() {
        println!(
            "{:<5} {:>4} {:>10.3} {:>10.3} {:>14.3}",
            sensor.name,
            sensor.dim,
            one_nn(&raw, &split.train, &split.test, s),
            one_nn(&reduced, &split.train, &split.test, s),
            naive_bayes_view(&all, &enc, &split.train, &split.test, 0, s)
        );
    }

    // (2) Synthetic vehicles through PCA 20 + 8 levels.
    for (name, cfg, seed) in [
        ("MSTAR-like", datasets::synthetic::VehicleParams::mstar_like(), 2),
        ("CVDOME-like", datasets::synthetic::VehicleParams::cvdome_like(), 3),
    ] {
        let mut rng = StdRng::seed_from_u64(seed);
        let d = datasets::synthetic::vehicles(&cfg.check()?, &mut rng)?;
        let split = d.split(0.3, &mut rng)?;
        let p = Pipeline::fit(&d, &split.train, &PipelineParams::paper_vehicles().check()?)?;
        let enc = p.encode(&d)?;
        let acc: Vec<String> = (0..d.n_views())
            .map(|v| format!("{:.2}", naive_bayes_view(&d, &enc, &split.train, &split.test, v, 0)))
            .collect();
        println!(
            "\n{name} vehicles ({} classes, seed {seed}): naive Bayes accuracy per view on quantized PCA-20",
            d.n_classes()
        );
        println!("  {}", acc.join(" "));
    }
    let mut rng = StdRng::seed_from_u64(4);
    let av = datasets::synthetic::audio_visual(&datasets::synthetic::AudioVisualParams::default().check()?, &mut rng)?;
    let split = av.split(0.3, &mut rng)?;
    let p = Pipeline::fit(&av, &split.train, &PipelineParams::paper_vehicles().check()?)?;
    let enc = p.encode(&av)?;
    for (s, sensor) in av.sensors().iter().enumerate() {
        let acc: Vec<String> = (0..av.n_views())
            .map(|v| format!("{:.2}", naive_bayes_view(&av, &enc, &split.train, &split.test, v, s)))
            .collect();
        println!("\naudio-visual (seed 4), sensor {:<6}: {}", sensor.name, acc.join(" "));
    }

    // (3) The 1-D toy.
    let mut rng = StdRng::seed_from_u64(5);
    let toy = datasets::synthetic::toy_1d(
        &datasets::synthetic::Toy1dParams::new().samples_per_class(2000).check()?,
        &mut rng,
    )?;
    let split = toy.split(0.5, &mut rng)?;
    println!("\n1-D toy (seed 5), Bayes accuracy of the symbol histograms, 3000 test points");
    let quantizers = [
        ("uniform 1-bit", Quantizer::uniform(0.0, 1.0, 2)?),
        ("uniform 2-bit", Quantizer::uniform(0.0, 1.0, 4)?),
        ("uniform 3-bit", Quantizer::uniform(0.0, 1.0, 8)?),
        ("2-bit, edges 1/8 1/4 3/8", Quantizer::from_edges_midpoints(vec![0.125, 0.25, 0.375], 0.0, 1.0)?),
        ("equal-frequency 4 levels", {
            let v: Vec<f64> = split.train.iter().map(|&i| toy.samples()[i].features[0][0]).collect();
            Quantizer::fit_equal_frequency(&v, 4)?
        }),
    ];
    for (name, q) in &quantizers {
        let mut h = vec![vec![1.0f64; q.levels()]; 3];
        for &i in &split.train {
            h[toy.samples()[i].class][q.quantize(toy.samples()[i].features[0][0])?] += 1.0;
        }
        let mut ok = 0;
        for &i in &split.test {
            let o = q.quantize(toy.samples()[i].features[0][0])?;
            let best = (0..3).max_by(|&a, &b| h[a][o].total_cmp(&h[b][o])).unwrap();
            ok += usize::from(best == toy.samples()[i].class);
        }
        println!("  {:<26} {:.3}", name, ok as f64 / split.test.len() as f64);
    }
    Ok(())
}
