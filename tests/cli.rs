//! The `activerec` binary refuses bad arguments and unwritable outputs before any work.

use std::process::Command;
use std::time::{Duration, Instant};

fn run(args: &[&str]) -> (i32, String, Duration) {
    let started = Instant::now();
    let out = Command::new(env!("CARGO_BIN_EXE_activerec")).args(args).output().expect("the binary runs");
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stderr).into_owned(), started.elapsed())
}

#[test]
fn an_unknown_experiment_is_refused_with_the_valid_names() {
    let (code, err, _) = run(&["reproduce", "--only", "tabel2"]);
    assert_ne!(code, 0);
    assert!(err.contains("tabel2") && err.contains("table2") && err.contains("figures"), "{err}");
}

#[test]
fn out_of_range_numbers_are_refused_at_parse_time() {
    for (flag, value) in [("--views", "1000000000"), ("--views", "1"), ("--iterations", "0"), ("--particles", "1e12")] {
        let (code, err, _) = run(&["reproduce", flag, value]);
        assert_ne!(code, 0, "{flag} {value}");
        assert!(err.contains(flag) && !err.contains("panicked"), "{flag} {value}: {err}");
    }
}

#[test]
fn an_unwritable_output_fails_before_the_run() {
    let dir = std::env::temp_dir().join(format!("activerec-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("missing").join("rows.json");
    let (code, err, took) =
        run(&["reproduce", "--quick", "--out", dir.join("out").to_str().unwrap(), "--json", bad.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(err.contains("rows.json") && !err.contains("panicked"), "{err}");
    // The quick run takes minutes; failing in seconds shows nothing ran.
    assert!(took < Duration::from_secs(60), "took {took:?}");
    // A results folder under a regular file cannot be made.
    let file = dir.join("a-file");
    std::fs::write(&file, "not a folder").unwrap();
    let (code, err, took) = run(&["reproduce", "--quick", "--out", file.join("results").to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(err.contains("a-file") && !err.contains("panicked"), "{err}");
    assert!(took < Duration::from_secs(60), "took {took:?}");
    // Nothing was left in the folder that could be opened.
    assert!(!dir.join("out").join("results.md").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_docs_are_refreshed_only_on_request() {
    let help = String::from_utf8_lossy(
        &Command::new(env!("CARGO_BIN_EXE_activerec")).args(["reproduce", "--help"]).output().unwrap().stdout,
    )
    .into_owned();
    assert!(help.contains("--out") && help.contains("--update-docs") && !help.contains("--markdown"), "{help}");
}
