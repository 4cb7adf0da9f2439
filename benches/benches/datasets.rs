//! datasets: loading, PCA, the paper's observation pipeline and MFCC, timed with criterion; the
//! numpy peer (`benches/datasets_peer.py`) times the same operations on the same inputs.
//!
//! `cargo bench -p activerec-benches --bench datasets`
//!
//! Before timing, prints the values that the peer script also prints (the five largest PCA
//! eigenvalues of standardized mfeat `fac`, and the first MFCC frame of gear.wav) so that the two
//! sides can be checked to compute the same thing.

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use datasets::features::{Pca, Pipeline, PipelineParams, Scaler, Scaling};
use datasets::mfcc::{GEAR_WAV, MfccParams, read_wav};
use datasets::mfeat::{FeatureSet, load, load_all};
use datasets::synthetic::{VehicleParams, vehicles};
use rand::SeedableRng;
use rand::rngs::StdRng;

fn standardized_fac() -> Vec<Vec<f64>> {
    let d = load(FeatureSet::ProfileCorrelations).unwrap();
    let rows: Vec<Vec<f64>> = d.samples().iter().map(|s| s.features[0].clone()).collect();
    let sc = Scaler::fit(&rows, Scaling::Standardize).unwrap();
    rows.iter().map(|r| sc.transform(r).unwrap()).collect()
}

fn bench(c: &mut Criterion) {
    let fac = standardized_fac();
    let pca = Pca::fit(&fac, 20).unwrap();
    eprintln!("check: fac PCA top-5 eigenvalues {:?}", &pca.explained_variance()[..5]);
    let wav = read_wav(GEAR_WAV, "gear.wav").unwrap();
    let mfcc = MfccParams::speech(44_100.0).check().unwrap();
    let coeffs = mfcc.compute(&wav.samples).unwrap();
    eprintln!("check: gear.wav {} frames, frame 0 c0..c4 {:?}", coeffs.len(), &coeffs[0][..5]);

    let mut g = c.benchmark_group("datasets");
    g.warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(3)).sample_size(10);
    g.bench_function("mfeat_load_all", |b| b.iter(|| black_box(load_all().unwrap())));
    g.bench_function("pca_fit_fac_2000x216_k20", |b| b.iter(|| black_box(Pca::fit(black_box(&fac), 20).unwrap())));
    g.bench_function("mfcc_gear_wav", |b| b.iter(|| black_box(mfcc.compute(black_box(&wav.samples)).unwrap())));
    let d = vehicles(&VehicleParams::mstar_like().check().unwrap(), &mut StdRng::seed_from_u64(1)).unwrap();
    let split = d.split(0.3, &mut StdRng::seed_from_u64(2)).unwrap();
    g.bench_function("pipeline_fit_mstar_like_3360x128", |b| {
        b.iter(|| {
            black_box(Pipeline::fit(&d, &split.train, &PipelineParams::paper_vehicles().check().unwrap()).unwrap())
        })
    });
    let p = Pipeline::fit(&d, &split.train, &PipelineParams::paper_vehicles().check().unwrap()).unwrap();
    g.bench_function("pipeline_encode_mstar_like_4800", |b| b.iter(|| black_box(p.encode(&d).unwrap())));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
