//! The hostile-input corpus (issue 17): every file of `tests/corpus` and every out-of-range flag, run
//! through the `mcvi` binary under a wall-time and memory bound that this harness measures.
//!
//! Each run must exit with the expected status, name the problem on stderr, and never panic. The
//! process runs under an address-space limit (`ulimit -v`, so a runaway allocation fails instead of
//! swapping) while the harness polls its peak resident size (`VmHWM` in `/proc/PID/status`) and kills
//! it past the wall-time bound.

use std::ffi::OsString;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The address-space limit of every run, in KiB (4 GiB).
const ADDRESS_LIMIT_KIB: u64 = 4 << 20;
/// The peak resident size allowed, in KiB (1 GiB).
const MEMORY_BOUND_KIB: u64 = 1 << 20;
/// The wall time allowed for a run that should fail at once or solve a tiny model.
const WALL: Duration = Duration::from_secs(60);

fn corpus(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/corpus").join(name)
}

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../pomdp-core/tests/fixtures").join(name)
}

fn tiger() -> PathBuf {
    fixture("tiger.95.pomdp")
}

#[derive(Debug)]
struct Run {
    code: Option<i32>,
    stdout: String,
    stderr: String,
    peak_kib: u64,
    wall: Duration,
}

fn peak_kib(pid: u32) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

fn drain(mut r: impl Read + Send + 'static) -> std::thread::JoinHandle<String> {
    std::thread::spawn(move || {
        let mut bytes = Vec::new();
        let _ = r.read_to_end(&mut bytes);
        String::from_utf8_lossy(&bytes).into_owned()
    })
}

/// Run `mcvi ARGS` under the address-space limit, polling its peak memory, killing it after `wall`.
fn mcvi_bounded(args: &[OsString], wall: Duration) -> Run {
    let script = format!("ulimit -v {ADDRESS_LIMIT_KIB} 2>/dev/null; exec \"$0\" \"$@\"");
    let mut child = Command::new("sh")
        .arg("-c")
        .arg(script)
        .arg(env!("CARGO_BIN_EXE_mcvi"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("sh runs");
    let pid = child.id();
    let (out, err) = (drain(child.stdout.take().unwrap()), drain(child.stderr.take().unwrap()));
    let started = Instant::now();
    let mut peak = 0;
    let status = loop {
        if let Some(p) = peak_kib(pid) {
            peak = peak.max(p);
        }
        if let Some(status) = child.try_wait().expect("wait works") {
            break status;
        }
        if started.elapsed() > wall {
            let _ = child.kill();
            let _ = child.wait();
            panic!("mcvi {args:?} ran longer than {wall:?}");
        }
        std::thread::sleep(Duration::from_millis(2));
    };
    Run {
        code: status.code(),
        stdout: out.join().unwrap(),
        stderr: err.join().unwrap(),
        peak_kib: peak,
        wall: started.elapsed(),
    }
}

fn os(args: &[&dyn AsRef<std::ffi::OsStr>]) -> Vec<OsString> {
    args.iter().map(|a| a.as_ref().to_os_string()).collect()
}

/// Run and check the common contract: the exit code, no panic, the bounds, and every needle in stderr.
fn expect(args: Vec<OsString>, code: i32, needles: &[&str]) -> Run {
    let run = mcvi_bounded(&args, WALL);
    let shown = format!("mcvi {args:?}\n{run:#?}");
    assert_eq!(run.code, Some(code), "{shown}");
    assert!(!run.stderr.contains("panicked"), "{shown}");
    assert!(run.peak_kib < MEMORY_BOUND_KIB, "{shown}");
    for needle in needles {
        assert!(run.stderr.contains(needle), "stderr lacks {needle:?}: {shown}");
    }
    if code != 0 {
        assert!(run.stdout.is_empty(), "a failure printed a report: {shown}");
    }
    run
}

/// Every out-of-range flag fails at parse time (status 2, naming the flag) with a long time limit
/// given, so a run that got as far as the solve would be caught by the wall-time bound.
#[test]
fn out_of_range_flags_fail_before_any_work() {
    let solve_cases: &[(&str, &str, &str)] = &[
        ("--seconds", "1e308", "at most"),
        ("--seconds", "inf", "positive"),
        ("--seconds", "NaN", "positive"),
        ("--seconds", "-1", "positive"),
        ("--seconds", "0", "positive"),
        ("--seconds", "1e-9", "at least"),
        ("--evaluate", "1e12", "at most"),
        ("--evaluate", "0", "at least 2"),
        ("--evaluate", "1", "at least 2"),
        ("--evaluate", "2.5", "whole number"),
        ("--threads", "100000", "per core"),
        ("--threads", "0", "at least 1"),
        ("--steps", "0", "at least 1"),
        ("--steps", "1e12", "at most"),
        ("--particles", "0", "at least 1"),
        ("--particles", "1e9", "at most"),
        ("--iterations", "0", "at least 1"),
        ("--iterations", "1e300", "at most"),
        ("--horizon", "0", "at least 1"),
        ("--horizon", "1e7", "at most"),
        ("--precision", "NaN", ">= 0"),
        ("--precision", "-1", ">= 0"),
        ("--seed", "-1", "whole number"),
        ("--seed", "1.5", "whole number"),
    ];
    for (flag, value, why) in solve_cases {
        let mut args = os(&[&"solve", &tiger(), &flag, &value]);
        if *flag != "--seconds" {
            args.extend(os(&[&"--seconds", &"600"]));
        }
        let run = expect(args, 2, &[flag, why]);
        assert!(run.wall < Duration::from_secs(30), "{run:?}");
    }
    let evaluate_cases: &[(&str, &str, &str)] = &[
        ("--runs", "0", "at least 2"),
        ("--runs", "1e12", "at most"),
        ("--steps", "0", "at least 1"),
        ("--threads", "100000", "per core"),
    ];
    for (flag, value, why) in evaluate_cases {
        let args = os(&[&"evaluate", &tiger(), &"--policy", &corpus("policy_ok.json"), &flag, &value]);
        expect(args, 2, &[flag, why]);
    }
}

/// The bad model files: each fails with status 1 and a message naming the file and the problem.
#[test]
fn corpus_models() {
    let cases: &[(&str, &[&str], &[&str])] = &[
        ("huge_reward.pomdp", &["--iterations", "5"], &["R(s=tiger-left, a=open-left) = 1e308", "too large"]),
        ("discount1_no_terminal.pomdp", &["--iterations", "5"], &["discount 1", "no terminal state", "--horizon"]),
        ("empty.pomdp", &[], &["empty.pomdp:", "discount"]),
        ("huge_state_count.pomdp", &[], &["huge_state_count.pomdp:3:", "100000000000"]),
    ];
    for (file, extra, needles) in cases {
        let mut args = os(&[&"solve", &corpus(file)]);
        args.extend(extra.iter().map(OsString::from));
        let mut needles = needles.to_vec();
        needles.push(file);
        expect(args, 1, &needles);
    }
    // A policy with the same fingerprint (Tiger's names) on the overflowing model: evaluate refuses too.
    expect(
        os(&[&"evaluate", &corpus("huge_reward.pomdp"), &"--policy", &corpus("policy_ok.json"), &"--runs", &"10"]),
        1,
        &["1e308", "too large"],
    );
    expect(
        os(&[&"evaluate", &corpus("discount1_no_terminal.pomdp"), &"--policy", &corpus("policy_ok.json")]),
        1,
        &["fingerprint", "names fnv1a:7cd293337a915d1f"],
    );
}

/// `evaluate` on a discount-1 model without a reachable terminal state needs an explicit `--steps`.
#[test]
fn evaluate_at_discount_one_needs_explicit_steps() {
    let (model, policy) = (corpus("discount1_no_terminal.pomdp"), corpus("policy_discount1.json"));
    expect(os(&[&"evaluate", &model, &"--policy", &policy]), 1, &["no terminal state", "--steps"]);
    let run = expect(os(&[&"evaluate", &model, &"--policy", &policy, &"--steps", &"20", &"--json"]), 0, &[]);
    let v: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
    assert!(v["value_mean"].as_f64().is_some_and(f64::is_finite) && v["steps"].as_u64() == Some(20), "{v}");
    assert!(run.stderr.is_empty(), "{run:?}");
}

/// The positive controls of the model cases: an explicit horizon, or a reachable terminal state.
#[test]
fn discount_one_with_a_horizon_or_a_terminal_state_solves() {
    for (file, extra) in [("discount1_no_terminal.pomdp", &["--horizon", "20"][..]), ("discount1_terminal.pomdp", &[])]
    {
        let mut args = os(&[&"solve", &corpus(file), &"--iterations", &"5", &"--evaluate", &"200", &"--json"]);
        args.extend(extra.iter().map(OsString::from));
        let run = expect(args, 0, &[]);
        let v: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
        for key in ["lower_bound", "upper_bound", "value_mean", "value_ci95"] {
            assert!(v[key].as_f64().is_some_and(f64::is_finite), "{key}: {}", run.stdout);
        }
        assert!(v["stop"].is_string(), "{}", run.stdout);
    }
}

/// Bounds are never reported crossed: on a discount-1 model with only negative rewards and a short
/// explicit horizon, `solve` either reports lower <= upper or refuses, naming the crossing. (On
/// 2026-12-18 the explicit backend computed its upper bound for 100 steps whatever `--horizon` said,
/// giving lower -20 and upper -100; `mcvi` refuses that.)
#[test]
fn crossing_bounds_are_never_reported() {
    let args =
        os(&[&"solve", &corpus("discount1_negative.pomdp"), &"--horizon", &"20", &"--iterations", &"5", &"--json"]);
    let run = mcvi_bounded(&args, WALL);
    assert!(!run.stderr.contains("panicked") && run.peak_kib < MEMORY_BOUND_KIB, "{run:?}");
    match run.code {
        Some(0) => {
            let v: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
            let (lower, upper) = (v["lower_bound"].as_f64().unwrap(), v["upper_bound"].as_f64().unwrap());
            assert!(lower <= upper + 1e-2 * (1.0 + lower.abs() + upper.abs()), "{}", run.stdout);
        }
        Some(1) => {
            assert!(run.stderr.contains("bounds at b0 cross") && run.stderr.contains("L = 20"), "{run:?}");
            assert!(run.stdout.is_empty(), "{run:?}");
        }
        _ => panic!("{run:?}"),
    }
}

/// The bad policy files, evaluated on Tiger: each fails with status 1, naming the file and the problem.
#[test]
fn corpus_policies() {
    let cases: &[(&str, &[&str])] = &[
        ("policy_action_out_of_range.json", &["node 2 takes action 3", "3 actions"]),
        ("policy_bad_hash.json", &[":7:2:", "16 hex digits"]),
        ("policy_deep_nesting.json", &[":1:2:", "expected usize"]),
        ("policy_default_out_of_range.json", &["node 1: the default edge leads to node 7"]),
        ("policy_default_start_out_of_range.json", &["default start 5 is not a node"]),
        ("policy_duplicate_edge.json", &["node 0: observation 0 appears twice"]),
        ("policy_duplicate_start.json", &["the start nodes: observation 0 appears twice"]),
        ("policy_edge_out_of_range.json", &["node 0: observation 0 leads to node 9"]),
        ("policy_empty.json", &[":1:0:", "EOF"]),
        ("policy_fingerprint_action_count.json", &["fingerprint says 4 actions but action_count is 3"]),
        (
            "policy_foreign_fingerprint.json",
            &[
                "names fnv1a:0123456789abcdef",
                "this model's is 2 states, 3 actions, 2 observations, names fnv1a:7cd293337a915d1f",
            ],
        ),
        ("policy_huge_action_count.json", &["18446744073709551615 actions but the model has 3"]),
        ("policy_index_overflow.json", &[":9:", "expected usize"]),
        ("policy_negative_index.json", &[":24:", "-1"]),
        ("policy_no_nodes.json", &["no node"]),
        ("policy_not_an_object.json", &[":1:", "invalid type"]),
        ("policy_not_utf8.json", &["UTF-8"]),
        ("policy_start_out_of_range.json", &["the start nodes: observation 1 leads to node 4"]),
        ("policy_truncated.json", &["EOF"]),
        ("policy_unknown_observation.json", &["node 0 has an edge for observation 5", "0..2"]),
        ("policy_unknown_start_observation.json", &["the start nodes name observation 2", "0..2"]),
        ("policy_wrong_action_count.json", &["built for 4 actions but the model has 3"]),
    ];
    for (file, needles) in cases {
        let args = os(&[&"evaluate", &tiger(), &"--policy", &corpus(file), &"--runs", &"100"]);
        let mut needles = needles.to_vec();
        needles.push(file);
        expect(args, 1, &needles);
    }
    // The good ones: with a matching fingerprint silently, without one (an old file) with a warning.
    let ok = expect(os(&[&"evaluate", &tiger(), &"--policy", &corpus("policy_ok.json"), &"--runs", &"100"]), 0, &[]);
    assert!(ok.stderr.is_empty(), "{ok:?}");
    expect(
        os(&[&"evaluate", &tiger(), &"--policy", &corpus("policy_no_fingerprint.json"), &"--runs", &"100"]),
        0,
        &["warning", "no model fingerprint"],
    );
    // Tiger's policy on 4x3: the fingerprints (and the action counts) differ.
    expect(os(&[&"evaluate", &fixture("4x3.95.pomdp"), &"--policy", &corpus("policy_ok.json")]), 1, &["11 states"]);
}

/// No corpus file goes untested: each is named by one of the tables above.
#[test]
fn every_corpus_file_has_a_case() {
    let source = include_str!("cli_corpus.rs");
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/corpus");
    let mut files: Vec<String> =
        std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    files.sort();
    assert!(files.len() >= 25, "{files:?}");
    for f in files {
        assert!(source.contains(&format!("\"{f}\"")), "tests/corpus/{f} has no case in cli_corpus.rs");
    }
}

/// Evaluation streams its statistics: two million short episodes in a bounded resident size (the old
/// per-episode vectors took about 70 bytes an episode, 140 MB here).
#[test]
fn a_large_evaluation_runs_in_bounded_memory() {
    let args =
        os(&[&"solve", &corpus("discount1_terminal.pomdp"), &"--iterations", &"3", &"--evaluate", &"2e6", &"--json"]);
    let run = mcvi_bounded(&args, Duration::from_secs(300));
    assert_eq!(run.code, Some(0), "{run:?}");
    let v: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
    assert_eq!(v["runs"].as_u64(), Some(2_000_000));
    assert!(run.peak_kib > 0 && run.peak_kib < 64 << 10, "peak {} KiB: {run:?}", run.peak_kib);
}

fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mcvi-cli-corpus-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    v.sort();
    v
}

/// Outputs are opened before the solve (a long time limit shows the failure comes first), an output
/// never replaces the model, and a failed run leaves every old output as it was.
#[test]
fn bad_outputs_fail_before_the_solve_and_change_nothing() {
    let dir = temp_dir("outputs");
    let model = dir.join("tiger.pomdp");
    std::fs::copy(tiger(), &model).unwrap();
    let old = dir.join("old.json");
    std::fs::write(&old, "the user's old policy").unwrap();
    let long = |extra: &[&dyn AsRef<std::ffi::OsStr>]| {
        let mut args = os(&[&"solve", &model, &"--seconds", &"600"]);
        args.extend(os(extra));
        args
    };
    let quick = |run: Run| assert!(run.wall < Duration::from_secs(30), "{run:?}");
    quick(expect(long(&[&"--out", &"/nonexistent-dir/p.json"]), 1, &["/nonexistent-dir/p.json", "--out"]));
    quick(expect(long(&[&"--out", &old, &"--dot", &dir.join("missing/g.dot")]), 1, &["missing/g.dot", "--dot"]));
    quick(expect(long(&[&"--out", &model]), 1, &["would overwrite the model file"]));
    quick(expect(long(&[&"--out", &dir.join("x.json"), &"--trace", &dir.join("./x.json")]), 1, &["the same file"]));
    quick(expect(long(&[&"--trace", &dir]), 1, &["is a directory"]));
    quick(expect(long(&[&"--dot", &"/dev/null"]), 1, &["/dev/null", "not a regular file"]));
    assert_eq!(std::fs::read_to_string(&old).unwrap(), "the user's old policy");
    assert_eq!(std::fs::read(&model).unwrap(), std::fs::read(tiger()).unwrap());
    assert_eq!(entries(&dir), vec!["old.json", "tiger.pomdp"], "no temporary file is left behind");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A good run replaces every output, reports finite bounds and the stop reason, and writes a policy
/// whose fingerprint `evaluate` checks.
#[test]
fn good_outputs_are_replaced_together_and_carry_the_fingerprint() {
    let dir = temp_dir("good");
    let (policy, dot, trace) = (dir.join("p.json"), dir.join("g.dot"), dir.join("t.json"));
    for p in [&policy, &dot, &trace] {
        std::fs::write(p, "old").unwrap();
    }
    let args = os(&[
        &"solve",
        &tiger(),
        &"--iterations",
        &"10",
        &"--json",
        &"--out",
        &policy,
        &"--dot",
        &dot,
        &"--trace",
        &trace,
    ]);
    let run = expect(args, 0, &[]);
    let v: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
    let (lower, upper) = (v["lower_bound"].as_f64().unwrap(), v["upper_bound"].as_f64().unwrap());
    assert!(lower.is_finite() && upper.is_finite() && lower <= upper + 1e-9, "{}", run.stdout);
    let stop = v["stop"].as_str().unwrap();
    assert!(["TargetGap", "TimeLimit", "IterationLimit", "Converged"].contains(&stop), "{stop}");
    assert!(std::fs::read_to_string(&dot).unwrap().starts_with("digraph policy {"));
    let trace_json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&trace).unwrap()).unwrap();
    assert!(trace_json.as_array().is_some_and(|t| !t.is_empty()));
    let tiger_fp = v["fingerprint"].as_str().unwrap().to_string();
    let text = std::fs::read_to_string(&policy).unwrap();
    assert!(text.contains("\"model\"") && tiger_fp.contains("names fnv1a:7cd293337a915d1f"), "{tiger_fp}");
    assert_eq!(entries(&dir), vec!["g.dot", "p.json", "t.json"]);
    let ok = expect(os(&[&"evaluate", &tiger(), &"--policy", &policy, &"--runs", &"200"]), 0, &[]);
    assert!(ok.stderr.is_empty(), "{ok:?}");
    // Another model with Tiger's counts but other names: the message names both fingerprints.
    let renamed = dir.join("renamed.pomdp");
    std::fs::write(&renamed, std::fs::read_to_string(tiger()).unwrap().replace("listen", "hark")).unwrap();
    let info = expect(os(&[&"info", &renamed, &"--json"]), 0, &[]);
    let info: serde_json::Value = serde_json::from_str(&info.stdout).unwrap();
    let other_fp = info["fingerprint"].as_str().unwrap();
    assert_ne!(other_fp, tiger_fp);
    expect(os(&[&"evaluate", &renamed, &"--policy", &policy]), 1, &[tiger_fp.as_str(), other_fp]);
    std::fs::remove_dir_all(&dir).unwrap();
}
