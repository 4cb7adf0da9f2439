//! `reproduce --data` end to end: a small generated folder in each format (COIL PNGs, MSTAR
//! chips, the CSV layout) goes through the binary with a tiny solve budget and gives POMDP-RC rows;
//! a folder that cannot be partitioned is refused before any work, naming the class and the bin.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use datasets::fixtures::{FolderSpec, Format, write_folder};
use rand::SeedableRng;
use rand::rngs::StdRng;

/// A folder under the system's temp dir, unique to this process and case, removed on drop.
struct TempDir(PathBuf);

impl TempDir {
    fn new(case: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("activerec-data-{case}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        TempDir(dir)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

struct Run {
    code: i32,
    stdout: String,
    stderr: String,
    took: Duration,
}

/// `reproduce --data DATA --format FORMAT --views VIEWS` with a tiny solve budget, results into
/// `out` (never the checkout's docs/).
fn reproduce(data: &Path, format: &str, views: usize, out: &Path, extra: &[&str]) -> Run {
    let started = Instant::now();
    let views = views.to_string();
    let mut args = vec![
        "reproduce",
        "--data",
        data.to_str().expect("a UTF-8 temp path"),
        "--format",
        format,
        "--views",
        &views,
        "--only",
        "table2",
        "--quick",
        "--iterations",
        "1",
        "--particles",
        "2",
        "--out",
        out.to_str().expect("a UTF-8 temp path"),
    ];
    args.extend_from_slice(extra);
    let output = Command::new(env!("CARGO_BIN_EXE_activerec")).args(&args).output().expect("the binary runs");
    Run {
        code: output.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&output.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&output.stderr).into_owned(),
        took: started.elapsed(),
    }
}

/// Writes a folder of `format` with `spec`, runs the binary on it and checks the POMDP-RC rows: one
/// per scene S1-S3 in the JSON written to `--out`, with an accuracy in [0, 1] on the quick run's
/// test instances, and the method in the Markdown printed on stdout.
fn runs_end_to_end(case: &str, format: Format, name: &str, spec: &FolderSpec, views: usize) {
    let tmp = TempDir::new(case);
    let data = write_folder(&tmp.0.join("data"), format, spec, &mut StdRng::seed_from_u64(5)).unwrap();
    let out = tmp.0.join("out");
    let run = reproduce(&data, name, views, &out, &[]);
    assert_eq!(run.code, 0, "{case}: {}", run.stderr);
    assert!(run.stdout.lines().any(|l| l.starts_with('|') && l.contains("POMDP-RC")), "{case}: {}", run.stdout);
    let json = std::fs::read_to_string(out.join("results.json")).unwrap();
    let results: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(results["experiments"][0]["experiment"], "user-data", "{case}");
    assert!(results["seconds"].as_f64().unwrap() > 0.0, "{case}");
    let rows = results["rows"].as_array().unwrap();
    let rc: Vec<&serde_json::Value> = rows.iter().filter(|r| r["method"] == "POMDP-RC").collect();
    let scenes: Vec<&str> = rc.iter().map(|r| r["scene"].as_str().unwrap()).collect();
    assert_eq!(scenes, ["S1", "S2", "S3"], "{case}");
    for r in &rc {
        assert_eq!(r["experiment"], "user-data", "{case}");
        assert_eq!(r["episodes"], 200, "{case}");
        let acc = r["accuracy"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&acc), "{case}: accuracy {acc}");
    }
    eprintln!("{case}: {:?}", run.took);
}

#[test]
fn a_coil_folder_runs_end_to_end() {
    // 2 objects x 18 poses, 6 view bins: 3 images per (object, view) cell, one for the test part
    // and one for each of the two validation folds.
    let spec = FolderSpec { n_objects: 2, poses: 18, side: 16, ..Default::default() };
    runs_end_to_end("coil", Format::Coil, "coil", &spec, 6);
}

#[test]
fn an_mstar_folder_runs_end_to_end() {
    let spec = FolderSpec { n_objects: 2, poses: 18, side: 64, ..Default::default() };
    runs_end_to_end("mstar", Format::Mstar, "mstar", &spec, 6);
}

#[test]
fn a_csv_file_runs_end_to_end() {
    // The CSV carries its own view bins (6); `--views` does not apply to it.
    let spec = FolderSpec { n_objects: 2, poses: 18, side: 16, csv_views: 6, ..Default::default() };
    runs_end_to_end("csv", Format::Csv, "csv", &spec, 12);
}

#[test]
fn a_folder_whose_object_lacks_a_view_bin_is_refused_before_any_work() {
    let tmp = TempDir::new("gap");
    let spec = FolderSpec { n_objects: 2, poses: 18, side: 16, ..Default::default() };
    let data = write_folder(&tmp.0.join("data"), Format::Coil, &spec, &mut StdRng::seed_from_u64(5)).unwrap();
    // Remove obj2's poses from 60 to 119 degrees: view bin 1 of 6 (pose indices count 5 degrees).
    let mut removed = 0;
    for entry in std::fs::read_dir(&data).unwrap() {
        let path = entry.unwrap().path();
        let file = path.file_name().unwrap().to_str().unwrap().to_string();
        if let Some(pose) = file.strip_prefix("obj2__").and_then(|p| p.strip_suffix(".png")) {
            let deg = 5 * pose.parse::<usize>().unwrap();
            if (60..120).contains(&deg) {
                std::fs::remove_file(&path).unwrap();
                removed += 1;
            }
        }
    }
    assert_eq!(removed, 3);
    let out = tmp.0.join("out");
    let run = reproduce(&data, "coil", 6, &out, &[]);
    assert_ne!(run.code, 0, "{}", run.stdout);
    let err = &run.stderr;
    eprintln!("{err}");
    assert!(err.contains("`obj2`") && err.contains("view bin 1 of 6") && err.contains("--views"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    // Refused at load time, before any solve: no rows were written.
    assert!(!err.contains("POMDP-RC") && !out.join("results.md").exists(), "{err}");
    assert!(run.took < Duration::from_secs(30), "took {:?}", run.took);
}

#[test]
fn a_folder_of_one_object_is_refused() {
    let tmp = TempDir::new("one");
    let spec = FolderSpec { n_objects: 1, poses: 18, side: 16, ..Default::default() };
    let data = write_folder(&tmp.0.join("data"), Format::Coil, &spec, &mut StdRng::seed_from_u64(5)).unwrap();
    let run = reproduce(&data, "coil", 6, &tmp.0.join("out"), &[]);
    assert_ne!(run.code, 0, "{}", run.stdout);
    assert!(run.stderr.contains("`obj1`") && run.stderr.contains("two classes"), "{}", run.stderr);
    assert!(!run.stderr.contains("panicked"), "{}", run.stderr);
}

#[test]
fn max_side_and_only_are_checked() {
    let tmp = TempDir::new("flags");
    let spec = FolderSpec { n_objects: 2, poses: 18, side: 16, ..Default::default() };
    let data = write_folder(&tmp.0.join("data"), Format::Coil, &spec, &mut StdRng::seed_from_u64(5)).unwrap();
    let out = tmp.0.join("out");
    let run = reproduce(&data, "coil", 6, &out, &["--max-side=big"]);
    assert_ne!(run.code, 0);
    assert!(run.stderr.contains("--max-side") && run.stderr.contains("none"), "{}", run.stderr);
    // `none` (and 0) is the full size: accepted, and the run goes on to the cell check, which 36
    // view bins of 18 poses fail.
    for full in ["none", "0"] {
        let run = reproduce(&data, "coil", 36, &out, &["--max-side", full]);
        assert_ne!(run.code, 0);
        assert!(!run.stderr.contains("--max-side") && run.stderr.contains("view bin 0 of 36"), "{}", run.stderr);
    }
    let run = reproduce(&data, "coil", 6, &out, &["--only", "table5"]);
    assert_ne!(run.code, 0);
    assert!(run.stderr.contains("table5") && run.stderr.contains("--data"), "{}", run.stderr);
}
