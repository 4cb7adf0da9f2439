//! Generated folders in every on-disk format: written, loaded, partitioned with every (object,
//! view) cell in every part; and the errors a real folder can raise before any work (a view bin
//! empty for one object, too few poses for the folds, a single object).

use std::path::{Path, PathBuf};

use datasets::fixtures::{FolderSpec, Format, write_folder};
use datasets::{Dataset, Error, Part};
use rand::SeedableRng;
use rand::rngs::StdRng;

/// A fresh folder path under the test target's temporary directory (removed if present).
fn fresh(tag: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("datasets-folders-{tag}"));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn load(format: Format, path: &Path, n_views: usize) -> datasets::Result<Dataset> {
    match format {
        Format::Coil => datasets::coil::load_dir(path, &datasets::coil::CoilParams::new().n_views(n_views).check()?),
        Format::Mstar => datasets::mstar::load_dataset(path, n_views, &Default::default()),
        Format::Csv => datasets::table::load(path, Some(n_views)),
    }
}

fn written(format: Format, tag: &str, spec: &FolderSpec, seed: u64) -> PathBuf {
    let dir = fresh(&format!("{}-{tag}", format.name()));
    write_folder(&dir, format, spec, &mut StdRng::seed_from_u64(seed)).unwrap()
}

#[test]
fn every_format_loads_and_partitions_with_every_cell_in_every_part() {
    let spec = FolderSpec::default(); // 3 objects x 36 poses, 12 views: 3 per cell
    for format in Format::ALL {
        let path = written(format, "default", &spec, 1);
        let d = load(format, &path, 12).unwrap();
        assert_eq!((d.n_classes(), d.n_views(), d.len()), (3, 12, 108), "{format:?}");
        let all: Vec<usize> = (0..d.len()).collect();
        assert_eq!(d.cell_counts(&all).unwrap(), vec![vec![3; 12]; 3], "{format:?}");
        let expected_names: Vec<String> = match format {
            Format::Mstar => (0..3).map(|c| format!("target_{c:02}")).collect(),
            _ => (1..=3).map(|c| format!("obj{c}")).collect(),
        };
        assert_eq!(d.class_names(), expected_names.as_slice());
        let dims: Vec<usize> = d.sensors().iter().map(|s| s.dim).collect();
        let expected_dims = match format {
            Format::Coil => vec![32 * 32],
            Format::Mstar => vec![256],
            Format::Csv => vec![64, 3],
        };
        assert_eq!(dims, expected_dims, "{format:?}");

        // A test part and two folds: 1 + 2 per cell, so one of each cell per part, exactly.
        d.check_partition(2).unwrap();
        let p = d.partition(0.3, 2, &mut StdRng::seed_from_u64(7)).unwrap();
        assert_eq!(d.cell_counts(&p.split.test).unwrap(), vec![vec![1; 12]; 3], "{format:?}");
        assert_eq!(d.cell_counts(&p.split.train).unwrap(), vec![vec![2; 12]; 3], "{format:?}");
        for f in &p.folds {
            assert_eq!(d.cell_counts(&f.valid).unwrap(), vec![vec![1; 12]; 3], "{format:?}");
            assert_eq!(d.cell_counts(&f.fit).unwrap(), vec![vec![1; 12]; 3], "{format:?}");
            d.assemble_instances(&f.valid, 10, &mut StdRng::seed_from_u64(8)).unwrap();
        }
        // Three folds need four per cell.
        let err = d.check_partition(3).unwrap_err();
        assert!(matches!(err, Error::TooFewInCell { have: 3, needed: 4, .. }), "{err}");
        // The same seed gives the same partition; another seed another one.
        assert_eq!(p, d.partition(0.3, 2, &mut StdRng::seed_from_u64(7)).unwrap());
        assert_ne!(p, d.partition(0.3, 2, &mut StdRng::seed_from_u64(9)).unwrap());
    }
}

#[test]
fn the_same_seed_writes_the_same_files() {
    let spec = FolderSpec { n_objects: 2, poses: 4, side: 64, ..Default::default() };
    for format in Format::ALL {
        let a = written(format, "same-a", &spec, 3);
        let b = written(format, "same-b", &spec, 3);
        let read = |p: &Path| -> Vec<(String, Vec<u8>)> {
            let files: Vec<PathBuf> = if p.is_dir() {
                let mut v: Vec<PathBuf> = std::fs::read_dir(p).unwrap().map(|e| e.unwrap().path()).collect();
                v.sort();
                v
            } else {
                vec![p.to_path_buf()]
            };
            files
                .iter()
                .map(|f| (f.file_name().unwrap().to_string_lossy().into_owned(), std::fs::read(f).unwrap()))
                .collect()
        };
        assert_eq!(read(&a), read(&b), "{format:?}");
        // Writing into a folder that holds files is refused.
        let dir = if a.is_dir() { a.clone() } else { a.parent().unwrap().to_path_buf() };
        let err = write_folder(&dir, format, &spec, &mut StdRng::seed_from_u64(3)).unwrap_err();
        assert!(matches!(err, Error::InvalidParameter { .. }) && err.to_string().contains("must be empty"), "{err}");
    }
}

#[test]
fn a_view_bin_empty_for_one_object_names_the_object_the_bin_and_the_remedy() {
    // obj2 loses its poses at 30, 40 and 50 degrees (pose indices 6, 8, 10): view bin 1 of 12.
    let path = written(Format::Coil, "hole", &FolderSpec::default(), 2);
    for p in [6, 8, 10] {
        std::fs::remove_file(path.join(format!("obj2__{p}.png"))).unwrap();
    }
    let d = load(Format::Coil, &path, 12).unwrap();
    let err = d.check_partition(2).unwrap_err();
    assert!(
        matches!(&err, Error::TooFewInCell { class: 1, class_name, view: 1, have: 0, part: Part::Test, .. } if class_name == "obj2"),
        "{err}"
    );
    let msg = err.to_string();
    eprintln!("{msg}");
    for needle in ["class `obj2`", "view bin 1 of 12", "the test part", "`--views`"] {
        assert!(msg.contains(needle), "{msg:?} lacks {needle:?}");
    }
    // The split refuses it too, before drawing anything.
    assert!(matches!(d.partition(0.3, 2, &mut StdRng::seed_from_u64(0)), Err(Error::TooFewInCell { .. })));
    // At 6 view bins (60 degrees each) obj2 keeps 3 poses in bin 0 (0, 10, 20): enough again.
    let d6 = load(Format::Coil, &path, 6).unwrap();
    d6.check_partition(2).unwrap();
}

#[test]
fn one_missing_pose_names_the_fold_that_would_go_without() {
    // MSTAR: target_00 loses one of its three chips in view bin 11 (330..360 degrees).
    let path = written(Format::Mstar, "short", &FolderSpec::default(), 4);
    // Pose 35 of 36 lies at 350 degrees; chips are numbered c * 36 + i.
    std::fs::remove_file(path.join("HB00035.000")).unwrap();
    let d = load(Format::Mstar, &path, 12).unwrap();
    let err = d.check_partition(2).unwrap_err();
    assert!(
        matches!(
            &err,
            Error::TooFewInCell { class: 0, view: 11, have: 2, needed: 3, part: Part::Fold { index: 1, of: 2 }, .. }
        ),
        "{err}"
    );
    let msg = err.to_string();
    eprintln!("{msg}");
    for needle in [
        "class `target_00`",
        "2 samples at view bin 11 of 12",
        "validation fold 2 of 2",
        "no validation folds",
        "test part and 2 validation folds",
    ] {
        assert!(msg.contains(needle), "{msg:?} lacks {needle:?}");
    }
    // Without folds the two chips still feed a test and a training part.
    d.stratified_split(0.3, 0, &mut StdRng::seed_from_u64(0)).unwrap();
    // Folds of a given part are checked the same way.
    let all: Vec<usize> = (0..d.len()).collect();
    let err = d.check_folds(&all, 3).unwrap_err();
    assert!(matches!(err, Error::TooFewInCell { part: Part::Fold { index: 2, of: 3 }, .. }), "{err}");
}

#[test]
fn a_folder_of_one_object_is_refused_in_every_format() {
    let spec = FolderSpec { n_objects: 1, poses: 12, ..Default::default() };
    for format in Format::ALL {
        let path = written(format, "one", &spec, 5);
        let err = load(format, &path, 12).unwrap_err();
        let name = if format == Format::Mstar { "target_00" } else { "obj1" };
        assert!(matches!(&err, Error::OneClass { class_name, n_samples: 12, .. } if class_name == name), "{err}");
        let msg = err.to_string();
        assert!(msg.contains(&path.display().to_string()) && msg.contains("at least two classes"), "{msg}");
    }
}

#[test]
fn the_turntable_layout_of_the_report_partitions_for_every_seed() {
    // 20 objects x 72 poses: at 12 and 8 view bins the old unstratified folds left a bin empty for
    // most seeds; stratified, every seed gives every part every cell.
    let spec = FolderSpec { n_objects: 20, poses: 72, side: 8, ..Default::default() };
    let path = written(Format::Coil, "turntable", &spec, 6);
    for n_views in [12, 8, 6] {
        let d = load(Format::Coil, &path, n_views).unwrap();
        for seed in 0..20 {
            let p = d.partition(0.3, 2, &mut StdRng::seed_from_u64(seed)).unwrap();
            for part in
                [&p.split.test, &p.split.train].into_iter().chain(p.folds.iter().flat_map(|f| [&f.valid, &f.fit]))
            {
                assert!(d.cell_counts(part).unwrap().iter().flatten().all(|&n| n >= 1), "{n_views} views, seed {seed}");
            }
        }
    }
    // 24 view bins of 3 poses cannot feed a test part and 3 folds; the remedy names the bins.
    let d = load(Format::Coil, &path, 24).unwrap();
    let msg = d.check_partition(3).unwrap_err().to_string();
    eprintln!("{msg}");
    assert!(
        msg.contains("class `obj1`") && msg.contains("view bin 0 of 24") && msg.contains("at most 2 validation folds"),
        "{msg}"
    );
}

#[test]
fn images_are_reduced_to_the_working_size_by_area_averaging() {
    let spec = FolderSpec { n_objects: 2, poses: 3, side: 128, ..Default::default() };
    let path = written(Format::Coil, "big", &spec, 7);
    let cfg = |max_side| datasets::coil::CoilParams::new().max_side(max_side).check().unwrap();
    let full = datasets::coil::load_dir(&path, &cfg(None)).unwrap();
    let default = datasets::coil::load_dir(&path, &Default::default()).unwrap();
    let small = datasets::coil::load_dir(&path, &cfg(Some(16))).unwrap();
    assert_eq!((full.sensors()[0].dim, default.sensors()[0].dim, small.sensors()[0].dim), (16384, 1024, 256));
    for ((f, d), s) in full.samples().iter().zip(default.samples()).zip(small.samples()) {
        // Every working-size pixel is the mean of its 4 x 4 block; the image means agree.
        let block: f64 =
            (0..4).flat_map(|r| (0..4).map(move |c| r * 128 + c)).map(|i| f.features[0][i]).sum::<f64>() / 16.0;
        assert!((d.features[0][0] - block).abs() < 1e-12);
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        assert!((mean(&f.features[0]) - mean(&d.features[0])).abs() < 1e-12);
        assert!((mean(&f.features[0]) - mean(&s.features[0])).abs() < 1e-12);
    }
    let err = datasets::coil::CoilParams::new().max_side(Some(0)).check().unwrap_err();
    assert!(matches!(err, Error::InvalidSetting { ref name, .. } if name == "max_side"), "{err}");
}
