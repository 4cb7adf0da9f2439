//! Multi-view captures: the capture latent of `synthetic::vehicles` and whole-capture instance
//! assembly, plus pins showing that the capture-free paths (Tables 2-5 data) are unchanged.
//!
//! The pinned values were printed by the code of commit 53ad3e3, before captures existed.

use datasets::Dataset;
use datasets::synthetic::{AudioVisualParams, VehicleParams, audio_visual, vehicles};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

/// FNV-1a over every sample's class, view, group and feature bits.
fn fingerprint(d: &Dataset) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut mix = |x: u64| {
        h ^= x;
        h = h.wrapping_mul(0x0100_0000_01b3);
    };
    for s in d.samples() {
        for x in [s.class as u64, s.view as u64, s.group as u64] {
            mix(x);
        }
        for f in &s.features {
            for v in f {
                mix(v.to_bits());
            }
        }
    }
    h
}

fn small(samples_per_cell: usize) -> VehicleParams {
    VehicleParams { n_classes: 3, n_views: 4, dim: 5, samples_per_cell, ..VehicleParams::mstar_like() }
}

#[test]
fn capture_free_vehicles_are_bit_identical_to_before() {
    // capture_rank is irrelevant when capture_scale is 0.
    for rank in [0, 4, 9] {
        let cfg = VehicleParams { capture_rank: rank, ..small(2) };
        assert_eq!(cfg.capture_scale, 0.0);
        let mut rng = StdRng::seed_from_u64(7);
        let d = vehicles(&cfg.check().unwrap(), &mut rng).unwrap();
        assert_eq!(fingerprint(&d), 0x41ba_4b90_549a_ea31, "rank {rank}");
        // The RNG is left where it was: nothing extra drawn.
        assert_eq!(rng.random::<u64>(), 16920661361267522193);
        assert_eq!(
            d.samples()[0].features[0],
            [0.13539953538613791, -0.6225116734652525, 4.382030407954058, -1.3544415795513585, 0.7578712042965652]
        );
        assert_eq!(
            d.samples()[23].features[0],
            [-4.146978397868775, 1.5569316334718444, -0.28532841470048637, -2.9401522746642983, 2.51079484461515]
        );
        assert!(d.samples().iter().enumerate().all(|(i, s)| s.group == i));
    }
    let d = vehicles(&VehicleParams::cvdome_like().check().unwrap(), &mut StdRng::seed_from_u64(1)).unwrap();
    assert_eq!(fingerprint(&d), 0xaa78_b3f6_6f41_3460);
    let cfg = VehicleParams { class_azimuth_spread_deg: 360.0, ..VehicleParams::mstar_like() };
    assert_eq!(
        fingerprint(&vehicles(&cfg.check().unwrap(), &mut StdRng::seed_from_u64(2)).unwrap()),
        0x8c38_7c43_e6de_02e5
    );
    let cfg = AudioVisualParams {
        visual: VehicleParams { samples_per_cell: 3, dim: 8, ..VehicleParams::cvdome_like() },
        ..Default::default()
    };
    assert_eq!(
        fingerprint(&audio_visual(&cfg.check().unwrap(), &mut StdRng::seed_from_u64(5)).unwrap()),
        0xec8d_5108_148f_1a75
    );
}

#[test]
fn per_sample_assembly_is_unchanged() {
    let mut rng = StdRng::seed_from_u64(3);
    let d = vehicles(&small(5).check().unwrap(), &mut rng).unwrap();
    let split = d.split(0.4, &mut rng).unwrap();
    assert_eq!(
        split.test,
        [0, 3, 7, 9, 11, 13, 17, 18, 21, 24, 28, 29, 32, 34, 37, 39, 41, 43, 46, 49, 52, 54, 55, 56]
    );
    let got: Vec<(usize, usize, Vec<usize>)> = d
        .assemble_instances(&split.test, 4, &mut rng)
        .unwrap()
        .into_iter()
        .chain(d.assemble_instances_per_class(&split.train, 2, &mut rng).unwrap())
        .map(|i| (i.class, i.initial_view, i.samples))
        .collect();
    let want = vec![
        (0, 1, vec![0, 9, 13, 17]),
        (1, 0, vec![24, 29, 32, 39]),
        (2, 0, vec![43, 46, 52, 55]),
        (1, 0, vec![21, 28, 34, 39]),
        (0, 0, vec![4, 6, 14, 15]),
        (0, 2, vec![4, 5, 12, 15]),
        (1, 3, vec![22, 27, 31, 38]),
        (1, 3, vec![23, 25, 33, 38]),
        (2, 2, vec![44, 48, 51, 59]),
        (2, 2, vec![42, 45, 50, 59]),
    ];
    assert_eq!(got, want);
    assert_eq!(rng.random::<u64>(), 13109273701926724428);
}

#[test]
fn captures_are_laid_out_by_class_capture_view() {
    let cfg = VehicleParams { capture_scale: 1.5, ..small(3) };
    let d = vehicles(&cfg.check().unwrap(), &mut StdRng::seed_from_u64(8)).unwrap();
    assert_eq!(d.len(), 3 * 3 * 4);
    for (i, s) in d.samples().iter().enumerate() {
        assert_eq!((s.class, s.view, s.group), (i / 12, i % 4, i / 4), "sample {i}");
    }
    // Same counts per cell as without captures.
    assert!(d.cell_counts(&(0..d.len()).collect::<Vec<_>>()).unwrap().iter().flatten().all(|&c| c == 3));
    // Reproducible, and different from the capture-free data of the same seed.
    assert_eq!(d, vehicles(&cfg.check().unwrap(), &mut StdRng::seed_from_u64(8)).unwrap());
    let plain = vehicles(&small(3).check().unwrap(), &mut StdRng::seed_from_u64(8)).unwrap();
    assert_ne!(d.samples()[0].features, plain.samples()[0].features);
}

#[test]
fn capture_data_split_into_whole_captures_stratified_by_class() {
    let cfg = VehicleParams { capture_scale: 1.0, n_classes: 4, n_views: 5, dim: 3, ..small(10) };
    let d = vehicles(&cfg.check().unwrap(), &mut StdRng::seed_from_u64(1)).unwrap();
    for seed in 0..5 {
        let split = d.split(0.3, &mut StdRng::seed_from_u64(seed)).unwrap();
        for part in [&split.train, &split.test] {
            let caps = d.captures(part).unwrap().expect("a part of whole captures");
            let expect = if std::ptr::eq(part, &split.test) { 3 } else { 7 };
            for (class, c) in caps.iter().enumerate() {
                assert_eq!(c.len(), expect, "class {class}, seed {seed}");
                for capture in c {
                    let g = d.samples()[capture[0]].group;
                    for (v, &i) in capture.iter().enumerate() {
                        let s = &d.samples()[i];
                        assert_eq!((s.class, s.view, s.group), (class, v, g));
                    }
                }
            }
            // Every sample of a capture is on the same side.
            for &i in part.iter() {
                let g = d.samples()[i].group;
                assert!((0..d.len()).filter(|&j| d.samples()[j].group == g).all(|j| part.binary_search(&j).is_ok()));
            }
        }
    }
}

#[test]
fn capture_instances_are_whole_captures() {
    let cfg = VehicleParams { capture_scale: 1.0, ..small(6) };
    let mut rng = StdRng::seed_from_u64(2);
    let d = vehicles(&cfg.check().unwrap(), &mut rng).unwrap();
    let split = d.split(0.5, &mut rng).unwrap();
    let inst = d.assemble_instances(&split.test, 300, &mut rng).unwrap();
    let mut groups = std::collections::BTreeSet::new();
    for i in &inst {
        let g = d.samples()[i.samples[0]].group;
        groups.insert(g);
        for (v, &s) in i.samples.iter().enumerate() {
            assert!(split.test.binary_search(&s).is_ok());
            assert_eq!((d.samples()[s].class, d.samples()[s].view, d.samples()[s].group), (i.class, v, g));
        }
    }
    // Drawn with replacement from all 3 x 3 test captures.
    assert_eq!(groups.len(), 9);
    // A class with no capture in the part is an empty cell.
    let no_class_1: Vec<usize> = split.test.iter().copied().filter(|&i| d.samples()[i].class != 1).collect();
    assert!(matches!(
        d.assemble_instances(&no_class_1, 1, &mut rng),
        Err(datasets::Error::EmptyCell { class: 1, view: 0, .. })
    ));
}

/// Pooled correlation, over captures, features and pairs of neighbouring views (v, v + 1), of the
/// two views' values after removing the (class, view) means; and the fraction of the pairs whose two
/// samples share a group. Pair `k` of a class joins the `k`-th samples of its two cells: for capture
/// data the two views of capture `k`, for capture-free data two independent samples.
fn between_view_correlation(d: &Dataset) -> (f64, f64) {
    type Cells<'a> = std::collections::BTreeMap<(usize, usize), Vec<(&'a [f64], usize)>>;
    let dim = d.sensors()[0].dim;
    let mut cell: Cells = Default::default();
    for s in d.samples() {
        cell.entry((s.class, s.view)).or_default().push((&s.features[0], s.group));
    }
    let mean = |xs: &[(&[f64], usize)]| -> Vec<f64> {
        (0..dim).map(|j| xs.iter().map(|x| x.0[j]).sum::<f64>() / xs.len() as f64).collect()
    };
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    let (mut pairs, mut shared) = (0usize, 0usize);
    for c in 0..d.n_classes() {
        for v in 0..d.n_views() - 1 {
            let (a, b) = (&cell[&(c, v)], &cell[&(c, v + 1)]);
            let (ma, mb) = (mean(a), mean(b));
            for ((xa, ga), (xb, gb)) in a.iter().zip(b) {
                pairs += 1;
                shared += usize::from(ga == gb);
                for j in 0..dim {
                    let (x, y) = (xa[j] - ma[j], xb[j] - mb[j]);
                    sab += x * y;
                    saa += x * x;
                    sbb += y * y;
                }
            }
        }
    }
    (sab / (saa * sbb).sqrt(), shared as f64 / pairs as f64)
}

#[test]
fn a_pair_of_views_sees_the_shared_capture_latent() {
    let base = VehicleParams { n_classes: 4, n_views: 6, dim: 16, samples_per_cell: 50, ..VehicleParams::mstar_like() };
    let strong = VehicleParams { capture_scale: 2.0, ..base.clone() };
    let (with, with_shared) =
        between_view_correlation(&vehicles(&strong.check().unwrap(), &mut StdRng::seed_from_u64(21)).unwrap());
    let (without, without_shared) =
        between_view_correlation(&vehicles(&base.check().unwrap(), &mut StdRng::seed_from_u64(21)).unwrap());
    assert_eq!((with_shared, without_shared), (1.0, 0.0));
    eprintln!("between-view correlation of residuals: capture_scale 2 -> {with:.3}, capture_scale 0 -> {without:.3}");
    // 4 x 50 x 5 x 16 = 16000 pairs: the null correlation has a standard deviation below 0.01.
    assert!(without.abs() < 0.05, "without captures {without}");
    assert!(with > 0.3, "with captures {with}");
}
