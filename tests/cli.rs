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
    let bad = dir.join("missing").join("rows.json");
    let (code, err, took) = run(&["reproduce", "--quick", "--markdown", "-", "--json", bad.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(err.contains("rows.json") && !err.contains("panicked"), "{err}");
    // The quick run takes minutes; failing in seconds shows nothing ran.
    assert!(took < Duration::from_secs(60), "took {took:?}");
}
