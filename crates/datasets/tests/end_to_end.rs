//! End-to-end use of the crate as the POMDP layer will use it.

use datasets::features::{Pipeline, PipelineParams, QuantizerSpec, Scaling};
use datasets::synthetic::{VehicleParams, vehicles};
use datasets::{Dataset, Error, Sample, Sensor};
use rand::SeedableRng;
use rand::rngs::StdRng;

fn small_vehicles(seed: u64) -> Dataset {
    let cfg = VehicleParams { samples_per_cell: 10, ..VehicleParams::mstar_like() };
    vehicles(&cfg.check().unwrap(), &mut StdRng::seed_from_u64(seed)).unwrap()
}

#[test]
fn paper_pipeline_on_mstar_like_vehicles() {
    let d = small_vehicles(1);
    let mut rng = StdRng::seed_from_u64(2);
    let split = d.split(0.3, &mut rng).unwrap();
    // Every (class, view) cell is on both sides.
    assert!(d.cell_counts(&split.train).unwrap().iter().flatten().all(|&c| c == 7));
    assert!(d.cell_counts(&split.test).unwrap().iter().flatten().all(|&c| c == 3));
    let p = Pipeline::fit(&d, &split.train, &PipelineParams::paper_vehicles().check().unwrap()).unwrap();
    let enc = p.encode(&d).unwrap();
    let inst = d.assemble_instances(&split.test, 200, &mut rng).unwrap();
    for i in &inst {
        assert!(i.initial_view < 12);
        for v in 0..12 {
            let s = &d.samples()[i.samples[v]];
            assert_eq!((s.class, s.view), (i.class, v));
            assert!(split.test.binary_search(&i.samples[v]).is_ok());
            for f in 0..20 {
                let o = enc.symbol(i, v, 0, f).unwrap();
                assert!(o < 8);
            }
        }
    }
    // Classes and initial views are all drawn.
    let mut seen = [false; 10];
    inst.iter().for_each(|i| seen[i.class] = true);
    assert!(seen.iter().all(|&s| s));
    assert!(matches!(enc.symbol(&inst[0], 12, 0, 0), Err(Error::OutOfRange { .. })));
    assert!(matches!(enc.symbol(&inst[0], 0, 0, 20), Err(Error::OutOfRange { .. })));
}

#[test]
fn same_seed_same_split_instances_and_symbols() {
    let run = || {
        let d = small_vehicles(3);
        let mut rng = StdRng::seed_from_u64(4);
        let split = d.split(0.3, &mut rng).unwrap();
        let p = Pipeline::fit(&d, &split.train, &PipelineParams::paper_vehicles().check().unwrap()).unwrap();
        let inst = d.assemble_instances(&split.test, 50, &mut rng).unwrap();
        let enc = p.encode(&d).unwrap();
        let syms: Vec<usize> = inst.iter().map(|i| enc.symbol(i, i.initial_view, 0, 0).unwrap()).collect();
        (split, inst, syms)
    };
    assert_eq!(run(), run());
}

#[test]
fn pipeline_sees_only_the_training_part() {
    let d = small_vehicles(5);
    let split = d.split(0.3, &mut StdRng::seed_from_u64(6)).unwrap();
    let cfg =
        PipelineParams { quantizer: QuantizerSpec::EqualFrequency { levels: 8 }, ..PipelineParams::paper_vehicles() };
    let p = Pipeline::fit(&d, &split.train, &cfg.check().unwrap()).unwrap();
    // Replace every test sample by wild values: the fitted pipeline must not change.
    let samples: Vec<Sample> = d
        .samples()
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let mut s = s.clone();
            if split.test.binary_search(&i).is_ok() {
                s.features[0].iter_mut().for_each(|x| *x = *x * 100.0 + 1e3);
            }
            s
        })
        .collect();
    let d2 = Dataset::new(d.name(), d.class_names().to_vec(), d.n_views(), d.sensors().to_vec(), samples).unwrap();
    assert_eq!(p, Pipeline::fit(&d2, &split.train, &cfg.check().unwrap()).unwrap());
    // Out-of-range test values clamp to the outer symbols.
    let enc = p.encode(&d2).unwrap();
    assert!(split.test.iter().all(|&i| enc.sample_symbols(i, 0).unwrap().iter().all(|&s| s < 8)));
}

#[test]
fn mfeat_six_sensors_as_six_views() {
    let d = datasets::mfeat::load_all().unwrap();
    let split = d.split(0.25, &mut StdRng::seed_from_u64(7)).unwrap();
    let cfg = PipelineParams {
        scaling: Scaling::Standardize,
        pca_dims: Some(6),
        quantizer: QuantizerSpec::Uniform { bits: 3 },
    };
    let p = Pipeline::fit(&d, &split.train, &cfg.check().unwrap()).unwrap();
    let views = p.reduce_dataset(&d).unwrap().sensors_as_views().unwrap();
    assert_eq!((views.n_views(), views.len()), (6, 12_000));
    // Groups keep the six views of one digit together in a split.
    let vs = views.split(0.25, &mut StdRng::seed_from_u64(8)).unwrap();
    let groups_train: std::collections::HashSet<usize> = vs.train.iter().map(|&i| views.samples()[i].group).collect();
    assert!(vs.test.iter().all(|&i| !groups_train.contains(&views.samples()[i].group)));
    assert_eq!(vs.test.len(), 6 * 500);
    let inst = views.assemble_instances(&vs.test, 10, &mut StdRng::seed_from_u64(9)).unwrap();
    assert!(inst.iter().all(|i| i.samples.len() == 6));
    // The raw data set has sensors of different dimensions: no re-indexing without reduction.
    assert!(matches!(d.sensors_as_views(), Err(Error::DimensionMismatch { .. })));
}

#[test]
fn mstar_chips_make_a_data_set_and_missing_cells_are_reported() {
    let chips = datasets::mstar::samples().unwrap();
    let d = datasets::mstar::dataset(&chips, 12, &Default::default()).unwrap();
    assert_eq!((d.n_classes(), d.len(), d.sensors()[0].dim), (3, 5, 256));
    // Five chips cannot fill 3 x 12 cells.
    let all: Vec<usize> = (0..5).collect();
    assert!(matches!(d.assemble_instances(&all, 1, &mut StdRng::seed_from_u64(0)), Err(Error::EmptyCell { .. })));
    // Decibel features of a real chip are finite and vary.
    let f = &d.samples()[0].features[0];
    let (lo, hi) = f.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
    assert!(hi - lo > 10.0, "{lo} {hi}");
}

#[test]
fn mstar_load_dir_reads_chips_and_skips_other_files() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("datasets-mstar-dir");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("HB03787.004"), include_bytes!("../data/mstar/BTR70_HB03787.004")).unwrap();
    std::fs::write(dir.join("HB03787.015"), include_bytes!("../data/mstar/T72_HB03787.015")).unwrap();
    std::fs::write(dir.join("HB03787.JPG"), b"\xff\xd8\xff not a chip").unwrap();
    let chips = datasets::mstar::load_dir(&dir).unwrap();
    let types: Vec<&str> = chips.iter().map(|c| c.target_type.as_str()).collect();
    assert_eq!(types, ["btr70_transport", "t72_tank"]);
    assert!(matches!(datasets::mstar::load_dir(dir.join("missing")), Err(Error::Io { .. })));
}

fn write_png(path: &std::path::Path, w: u32, h: u32, data: &[u8]) {
    let file = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let mut enc = png::Encoder::new(file, w, h);
    enc.set_color(png::ColorType::Grayscale);
    enc.write_header().unwrap().write_image_data(data).unwrap();
}

#[test]
fn coil_folder_with_written_images() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("datasets-coil-dir");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    // Two objects, poses 0..72 every 6 poses (30 degrees); pixel value encodes object and pose.
    for obj in [4usize, 9] {
        for pose in (0..72).step_by(6) {
            let v = (obj * 20 + pose) as u8;
            write_png(&dir.join(format!("obj{obj}__{pose}.png")), 4, 4, &[v; 16]);
        }
    }
    std::fs::write(dir.join("README.txt"), "not an image").unwrap();
    let cfg = datasets::coil::CoilParams { n_views: 12, pose_step_deg: 5.0, max_side: None, pool: 2 }.check().unwrap();
    let d = datasets::coil::load_dir(&dir, &cfg).unwrap();
    assert_eq!((d.n_classes(), d.len(), d.sensors()[0].dim), (2, 24, 4));
    assert_eq!(d.class_names(), &["obj4", "obj9"]);
    for s in d.samples() {
        let obj = if s.class == 0 { 4 } else { 9 };
        // Pose 6 v -> 30 v degrees -> view v.
        let expected = (obj * 20 + 6 * s.view) as f64 / 255.0;
        assert!(s.features[0].iter().all(|&x| (x - expected).abs() < 1e-12));
    }
    let counts = d.cell_counts(&(0..d.len()).collect::<Vec<_>>()).unwrap();
    assert!(counts.iter().flatten().all(|&c| c == 1));
    // A corrupt image is reported with its path.
    std::fs::write(dir.join("obj5__0.png"), b"\x89PNG\r\n\x1a\nbroken").unwrap();
    match datasets::coil::load_dir(&dir, &cfg) {
        Err(Error::Png { file, .. }) => assert!(file.ends_with("obj5__0.png")),
        other => panic!("{other:?}"),
    }
}

#[test]
fn csv_layout_round_trips_a_multi_sensor_data_set_through_a_file() {
    let d = datasets::synthetic::audio_visual(
        &datasets::synthetic::AudioVisualParams {
            visual: VehicleParams { samples_per_cell: 2, dim: 16, ..VehicleParams::cvdome_like() },
            ..Default::default()
        }
        .check()
        .unwrap(),
        &mut StdRng::seed_from_u64(10),
    )
    .unwrap();
    let path = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("datasets-av.csv");
    std::fs::write(&path, datasets::table::write(&d)).unwrap();
    let back = datasets::table::load(&path, Some(6)).unwrap();
    assert_eq!(back.samples(), d.samples());
    assert_eq!(back.sensors(), d.sensors());
    assert_eq!(back.class_names(), d.class_names());
}

#[test]
fn gear_wav_through_mfcc_into_a_sensor() {
    let w = datasets::mfcc::read_wav(datasets::mfcc::GEAR_WAV, "gear.wav").unwrap();
    assert!((w.samples.len() as f64 / f64::from(w.sample_rate) - 0.59).abs() < 0.01);
    let m = datasets::mfcc::MfccParams::speech(44_100.0).check().unwrap();
    let c = m.compute(&w.samples).unwrap();
    let f = datasets::mfcc::summarize(&c).unwrap();
    assert_eq!(f.len(), 26);
    let d = Dataset::new(
        "gear",
        vec!["gear".into()],
        1,
        vec![Sensor::new("audio", 26)],
        vec![Sample { class: 0, view: 0, features: vec![f], group: 0 }],
    )
    .unwrap();
    assert_eq!(d.len(), 1);
}

/// The UCI documentation and the data README give 1-NN accuracies of about 0.69 (mor) and 0.97
/// (pix): a check that the loader keeps rows, labels and feature order intact.
#[test]
fn mfeat_one_nn_accuracies_match_the_published_range() {
    let d =
        datasets::mfeat::load_sets(&[datasets::mfeat::FeatureSet::Morphological, datasets::mfeat::FeatureSet::Pixel])
            .unwrap();
    let split = d.split(0.5, &mut StdRng::seed_from_u64(1)).unwrap();
    let cfg =
        PipelineParams { scaling: Scaling::Standardize, pca_dims: None, quantizer: QuantizerSpec::Uniform { bits: 3 } };
    let z = Pipeline::fit(&d, &split.train, &cfg.check().unwrap()).unwrap().reduce_dataset(&d).unwrap();
    let acc = |s: usize| {
        let ok = split
            .test
            .iter()
            .filter(|&&i| {
                let x = &z.samples()[i].features[s];
                let dist =
                    |j: usize| z.samples()[j].features[s].iter().zip(x).map(|(p, q)| (p - q) * (p - q)).sum::<f64>();
                let nn = split.train.iter().copied().min_by(|&a, &b| dist(a).total_cmp(&dist(b))).unwrap();
                z.samples()[nn].class == z.samples()[i].class
            })
            .count();
        ok as f64 / split.test.len() as f64
    };
    let (mor, pix) = (acc(0), acc(1));
    assert!((0.64..0.74).contains(&mor), "mor {mor}");
    assert!((0.95..0.99).contains(&pix), "pix {pix}");
}
