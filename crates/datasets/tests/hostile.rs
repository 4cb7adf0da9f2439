//! Regression corpus of hostile input (issue 17): one small file under `tests/hostile/` (or an
//! input generated here) per case; every test asserts the error variant, that the message names
//! the problem (file, folder, line, field, sizes, the cap to raise), and, by running at all, that
//! nothing panics or allocates out of proportion.

use std::path::{Path, PathBuf};

use datasets::features::{Pipeline, PipelineParams};
use datasets::{Dataset, Error, Limits, Sample, Sensor};
use rand::SeedableRng;
use rand::rngs::StdRng;

fn corpus(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/hostile").join(name)
}

fn assert_mentions(err: &Error, parts: &[&str]) {
    let msg = err.to_string();
    eprintln!("{msg}");
    for p in parts {
        assert!(msg.contains(p), "message {msg:?} does not mention {p:?}");
    }
}

/// A fresh, empty temporary folder (git cannot hold an empty folder in the corpus).
fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("datasets-hostile-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

// --- Decompressors and declared sizes ------------------------------------------------------

/// A gzip stream of `n_mib` MiB of zeros in about `n_mib` kB: one sync-flushed deflate chunk
/// of 1 MiB repeated (a chunk of zeros only refers back to zeros, so the copies decode alike).
fn gzip_bomb(n_mib: u32) -> Vec<u8> {
    use std::io::Write;
    let mut enc = flate2::write::DeflateEncoder::new(Vec::new(), flate2::Compression::best());
    enc.write_all(&vec![0u8; 1 << 20]).unwrap();
    enc.flush().unwrap(); // sync flush: the chunk ends byte-aligned, no final block
    let chunk = enc.get_ref().clone();
    let mut crc = flate2::Crc::new();
    let zeros = vec![0u8; 1 << 20];
    let mut out = vec![0x1f, 0x8b, 8, 0, 0, 0, 0, 0, 0, 0xff];
    for _ in 0..n_mib {
        out.extend_from_slice(&chunk);
        crc.update(&zeros);
    }
    out.extend_from_slice(&[0x03, 0x00]); // final empty fixed-Huffman block
    out.extend_from_slice(&crc.sum().to_le_bytes());
    out.extend_from_slice(&((u64::from(n_mib) << 20) as u32).to_le_bytes());
    out
}

#[test]
fn a_gzip_bomb_stops_at_the_default_cap() {
    let bomb = gzip_bomb(300); // 300 MiB from about 300 kB
    assert!(bomb.len() < 1 << 20, "{}", bomb.len());
    let err = datasets::mfeat::gunzip(&bomb, "bomb.gz").unwrap_err();
    assert!(
        matches!(err, Error::LimitExceeded { setting: "max_decompressed_bytes", limit, .. } if limit == 1 << 28),
        "{err}"
    );
    assert_mentions(&err, &["bomb.gz", "more than 268435456 bytes", "Limits::max_decompressed_bytes"]);
    // The same stream is accepted when the cap is raised: it is a valid gzip file.
    let small = gzip_bomb(3);
    assert_eq!(datasets::mfeat::gunzip(&small, "small.gz").unwrap().len(), 3 << 20);
}

#[test]
fn a_gzip_file_above_a_configured_cap_is_refused() {
    let bytes = std::fs::read(corpus("bomb_1mib.gz")).unwrap();
    let limits = Limits { max_decompressed_bytes: 64 << 10, ..Limits::default() };
    let err = datasets::mfeat::gunzip_with(&bytes, "bomb_1mib.gz", &limits).unwrap_err();
    assert!(matches!(err, Error::LimitExceeded { limit: 65536, .. }), "{err}");
    assert_mentions(&err, &["bomb_1mib.gz", "65536"]);
    assert_eq!(datasets::mfeat::gunzip(&bytes, "bomb_1mib.gz").unwrap().len(), 1 << 20);
}

#[test]
fn a_png_header_declaring_ten_gigapixels_is_refused_before_decoding() {
    let bytes = std::fs::read(corpus("png_huge_header.png")).unwrap();
    let err = datasets::coil::decode_png(&bytes, "png_huge_header.png").unwrap_err();
    assert!(matches!(err, Error::LimitExceeded { setting: "max_pixels", .. }), "{err}");
    assert_mentions(&err, &["png_huge_header.png", "100000 x 100000", "Limits::max_pixels"]);
}

#[test]
fn a_tiny_png_declaring_a_large_image_is_refused_before_allocating() {
    // 4000 x 4000 grey (16 Mpx, under the pixel cap) declared by a 45-byte file.
    let mut bytes = std::fs::read(corpus("png_huge_header.png")).unwrap();
    bytes[16..24].copy_from_slice(&[0, 0, 0x0f, 0xa0, 0, 0, 0x0f, 0xa0]);
    let crc = {
        let mut c = flate2::Crc::new();
        c.update(&bytes[12..29]);
        c.sum()
    };
    bytes[29..33].copy_from_slice(&crc.to_be_bytes());
    let err = datasets::coil::decode_png(&bytes, "tiny.png").unwrap_err();
    assert!(matches!(err, Error::Binary { .. }), "{err}");
    assert_mentions(&err, &["tiny.png", "4000 x 4000", "more than 45 bytes of PNG can hold"]);
}

#[test]
fn a_wav_header_declaring_two_billion_samples_is_refused() {
    let bytes = std::fs::read(corpus("wav_huge_header.wav")).unwrap();
    let err = datasets::mfcc::read_wav(&bytes, "wav_huge_header.wav").unwrap_err();
    assert!(matches!(err, Error::LimitExceeded { setting: "max_wav_samples", .. }), "{err}");
    assert_mentions(&err, &["wav_huge_header.wav", "samples", "Limits::max_wav_samples"]);
}

#[test]
fn files_above_the_file_size_cap_are_refused_by_every_loader() {
    let tiny = Limits { max_file_bytes: 100, ..Limits::default() };
    // CSV
    let csv = corpus("views_4e9.csv");
    let err = datasets::table::load_with(&csv, None, &tiny).unwrap_err();
    assert!(matches!(err, Error::LimitExceeded { setting: "max_file_bytes", limit: 100, .. }), "{err}");
    assert_mentions(&err, &["views_4e9.csv", "151 bytes"]);
    // MSTAR: a file that looks like a chip is read only within the cap.
    let dir = temp_dir("mstar");
    std::fs::write(dir.join("chip.000"), include_bytes!("../data/mstar/T72_HB03787.015")).unwrap();
    std::fs::write(dir.join("preview.jpg"), vec![0xffu8; 5000]).unwrap();
    let err = datasets::mstar::load_dir_with(&dir, &Limits { max_file_bytes: 10_000, ..tiny }).unwrap_err();
    assert!(matches!(err, Error::LimitExceeded { setting: "max_file_bytes", .. }), "{err}");
    assert_mentions(&err, &["chip.000"]);
    assert_eq!(datasets::mstar::load_dir(&dir).unwrap().len(), 1);
    // COIL
    let err = datasets::coil::load_dir_with(
        corpus("coil_sizes"),
        &Default::default(),
        &Limits { max_file_bytes: 10, ..tiny },
    )
    .unwrap_err();
    assert!(matches!(err, Error::LimitExceeded { setting: "max_file_bytes", .. }), "{err}");
    assert_mentions(&err, &["obj1__0.png", "71 bytes"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

// --- Tabular view and class counts bounded -----------------------------------------------

#[test]
fn a_view_of_4e9_is_refused_naming_line_and_field() {
    let err = datasets::table::load(corpus("views_4e9.csv"), None).unwrap_err();
    assert!(matches!(err, Error::LimitExceeded { setting: "max_views", limit: 1024, .. }), "{err}");
    assert_mentions(&err, &["views_4e9.csv", "line 4, field `view`", "view 4000000000", "Limits::max_views"]);
}

#[test]
fn a_million_views_are_refused_at_their_line_before_any_later_error() {
    let err = datasets::table::load(corpus("views_1e6.csv"), None).unwrap_err();
    assert!(matches!(err, Error::LimitExceeded { setting: "max_views", .. }), "{err}");
    assert_mentions(&err, &["line 4, field `view`", "view 999999"]);
    // With the cap raised the loader goes on to the unrelated error of line 6.
    let limits = Limits { max_views: 1 << 20, ..Limits::default() };
    let err = datasets::table::load_with(corpus("views_1e6.csv"), None, &limits).unwrap_err();
    assert!(matches!(err, Error::Parse { line: 6, .. }), "{err}");
}

#[test]
fn a_declared_view_count_above_the_cap_is_refused() {
    let err = datasets::table::parse(b"a,0,cam,1\n", "n.csv", Some(1_000_000_000)).unwrap_err();
    assert!(matches!(err, Error::LimitExceeded { setting: "max_views", .. }), "{err}");
    assert_mentions(&err, &["n.csv", "n_views = 1000000000"]);
}

#[test]
fn more_distinct_classes_than_the_cap_are_refused_naming_the_line() {
    let text: String = (0..5000).map(|i| format!("c{i},0,cam,{i}\n")).collect();
    let err = datasets::table::parse(text.as_bytes(), "classes.csv", None).unwrap_err();
    assert!(matches!(err, Error::LimitExceeded { setting: "max_classes", limit: 4096, .. }), "{err}");
    assert_mentions(&err, &["line 4097, field `class`", "`c4096`"]);
    let limits = Limits { max_classes: 5000, ..Limits::default() };
    assert_eq!(datasets::table::parse_with(text.as_bytes(), "classes.csv", None, &limits).unwrap().n_classes(), 5000);
}

#[test]
fn many_classes_times_many_views_beyond_the_samples_are_refused() {
    // 4000 classes (under the class cap), then one sample at view 1000 (under the view cap):
    // 4 million (class, view) cells for 4001 samples.
    let mut text: String = (0..4000).map(|i| format!("c{i},0,cam,{i}\n")).collect();
    text.push_str("c0,1000,cam,1\n");
    let err = datasets::table::parse(text.as_bytes(), "cells.csv", None).unwrap_err();
    assert!(matches!(err, Error::LimitExceeded { setting: "max_cells", limit: 65536, .. }), "{err}");
    assert_mentions(&err, &["4000 classes x 1001 view bins", "largest view 1000 at line 4001", "4001 samples"]);
    // Small data sets with a few empty cells are fine.
    assert_eq!(datasets::table::parse(b"a,0,x,1\nb,3,x,2\n", "small.csv", None).unwrap().n_views(), 4);
}

#[test]
fn instance_assembly_with_a_huge_view_count_fails_fast_naming_the_class() {
    // Built directly (not through a capped loader): a billion view bins, four samples.
    let samples = (0..4).map(|i| Sample { class: i % 2, view: 0, features: vec![vec![i as f64]], group: i }).collect();
    let d =
        Dataset::new("sparse", vec!["tank".into(), "truck".into()], 1_000_000_000, vec![Sensor::new("x", 1)], samples)
            .unwrap();
    let all: Vec<usize> = (0..4).collect();
    let err = d.assemble_instances(&all, 1, &mut StdRng::seed_from_u64(0)).unwrap_err();
    assert!(matches!(err, Error::EmptyCell { class: 0, view: 1, .. }), "{err}");
    assert_mentions(&err, &["class `tank`", "view 1"]);
    assert!(d.captures(&all).unwrap().is_none());
}

// --- COIL folders ------------------------------------------------------------------------

#[test]
fn an_empty_coil_folder_names_the_folder_and_the_pattern() {
    let dir = temp_dir("coil-empty");
    let err = datasets::coil::load_dir(&dir, &Default::default()).unwrap_err();
    assert!(matches!(err, Error::NoImages { pattern: "obj{N}__{P}.png", .. }), "{err}");
    assert_mentions(&err, &[&dir.display().to_string(), "obj{N}__{P}.png", "the folder is empty"]);
    // A folder of other files says what it holds.
    std::fs::write(dir.join("README.txt"), "images elsewhere").unwrap();
    let err = datasets::coil::load_dir(&dir, &Default::default()).unwrap_err();
    assert!(matches!(err, Error::NoImages { .. }), "{err}");
    assert_mentions(&err, &["1 other entry", "`README.txt`"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn coil_files_of_the_wrong_name_are_an_error_not_skipped() {
    let dir = corpus("coil_wrong_names");
    let err = datasets::coil::load_dir(&dir, &Default::default()).unwrap_err();
    assert!(matches!(&err, Error::FileName { file, .. } if file.starts_with("obj1_")), "{err}");
    assert_mentions(&err, &[&dir.display().to_string(), "obj{N}__{P}.png", "N: object number, P: pose index"]);
}

#[test]
fn a_coil_size_mismatch_names_folder_files_sizes_and_object() {
    let dir = corpus("coil_sizes");
    let err = datasets::coil::load_dir(&dir, &Default::default()).unwrap_err();
    assert!(
        matches!(&err, Error::ImageSize { width: 5, height: 2, first_width: 4, first_height: 3, object, .. } if object == "obj2"),
        "{err}"
    );
    assert_mentions(&err, &[&dir.display().to_string(), "`obj2__5.png`", "5 x 2", "`obj1__0.png`", "4 x 3", "`obj2`"]);
}

#[test]
fn coil_errors_after_loading_use_object_names() {
    let d = datasets::coil::load_dir(corpus("coil_two_objects"), &Default::default()).unwrap();
    assert_eq!(d.class_names(), &["obj1", "obj2"]);
    let all: Vec<usize> = (0..d.len()).collect();
    let err = d.assemble_instances(&all, 1, &mut StdRng::seed_from_u64(0)).unwrap_err();
    assert!(matches!(err, Error::EmptyCell { class: 0, view: 1, .. }), "{err}");
    assert_mentions(&err, &["class `obj1`"]);
    // A pooling error names the file and its object.
    let cfg = datasets::coil::CoilParams::new().pool(3).check().unwrap();
    let err = datasets::coil::load_dir(corpus("coil_two_objects"), &cfg).unwrap_err();
    assert!(matches!(err, Error::InvalidParameter { .. }), "{err}");
    assert_mentions(&err, &["obj1__0.png", "object `obj1`", "2 x 2"]);
}

// --- One-class training data ----------------------------------------------------------------

#[test]
fn one_class_data_are_refused_at_load_and_training_time() {
    let path = corpus("one_class.csv");
    let err = datasets::table::load(&path, None).unwrap_err();
    assert!(matches!(&err, Error::OneClass { class_name, .. } if class_name == "tank"), "{err}");
    assert_mentions(&err, &[&path.display().to_string(), "`tank`", "at least two classes"]);
    // A one-class data set built directly is refused by the pipeline and the stratified split.
    let samples = (0..6).map(|i| Sample { class: 0, view: 0, features: vec![vec![i as f64]], group: i }).collect();
    let d = Dataset::new("tanks", vec!["tank".into()], 1, vec![Sensor::new("cam", 1)], samples).unwrap();
    let split = d.split(0.3, &mut StdRng::seed_from_u64(1)).unwrap();
    let err = Pipeline::fit(&d, &split.train, &PipelineParams::paper_vehicles().check().unwrap()).unwrap_err();
    assert!(matches!(&err, Error::OneClass { class_name, .. } if class_name == "tank"), "{err}");
    assert_mentions(&err, &["the training part", "`tank`", "at least two classes"]);
    let err = d.stratified_split(0.3, 2, &mut StdRng::seed_from_u64(1)).unwrap_err();
    assert_mentions(&err, &["the data set `tanks`", "`tank`", "at least two classes"]);
}

// --- Huge feature values: an error naming feature and row, never a silently constant feature ---

#[test]
fn features_of_1e200_are_refused_by_scaling_and_pca_naming_feature_and_row() {
    use datasets::features::{Pca, Scaler, Scaling};
    let rows = vec![vec![0.0, 1.0], vec![1.0, 1e200], vec![2.0, -3.0]];
    let err = Scaler::fit(&rows, Scaling::Standardize).unwrap_err();
    assert!(matches!(err, Error::NonFinite { .. }), "{err}");
    assert_mentions(&err, &["variance of feature 1", "training row 1", "1e200"]);
    // A range of 1e200 is fine for min-max scaling; one that overflows is not.
    assert!(Scaler::fit(&rows, Scaling::MinMax).is_ok());
    let wide = vec![vec![0.0, 1.0], vec![1.0, 1.7e308], vec![2.0, -1e308]];
    let err = Scaler::fit(&wide, Scaling::MinMax).unwrap_err();
    assert!(matches!(err, Error::NonFinite { .. }), "{err}");
    assert_mentions(&err, &["range (max - min) of feature 1", "training row 1", "1.7e308"]);
    let err = Pca::fit(&rows, 1).unwrap_err();
    assert!(matches!(err, Error::NonFinite { .. }), "{err}");
    assert_mentions(&err, &["covariance", "feature 1", "training row 1"]);
    // A uniform quantizer over the widest finite range has finite edges.
    let q = datasets::quantize::Quantizer::uniform(-f64::MAX, f64::MAX, 8).unwrap();
    assert_eq!((q.quantize(-1e300).unwrap(), q.quantize(0.0).unwrap(), q.quantize(1e300).unwrap()), (3, 4, 4));
}
