//! `mcvi`: inspect, solve and evaluate `.pomdp` models with Monte Carlo Value Iteration.
//!
//! ```text
//! mcvi info FILE.pomdp [--json]
//! mcvi solve FILE.pomdp [--seconds S [--cpu-time]] [--iterations K] [--precision P] [--seed N]
//!            [--particles N] [--horizon L] [--out POLICY.json] [--dot GRAPH.dot] [--trace TRACE.json]
//!            [--evaluate RUNS] [--steps T] [--threads N] [--json]
//! mcvi evaluate FILE.pomdp --policy POLICY.json [--runs N] [--steps T] [--seed N] [--threads N] [--json]
//! ```
//!
//! Errors print one line, `mcvi: FILE:LINE:COL: message`, and exit with status 1. A malformed command
//! line (an unknown flag, a number out of its range) exits with status 2 and clap's message, before
//! any work: every numeric flag is checked when it is parsed (the ranges are in `--help`).
//!
//! **Outputs.** `--out`, `--dot` and `--trace` are opened (as temporary files beside their targets)
//! before the solve, so an unwritable place fails at once; after the solve they are written and renamed
//! over their targets together ([`pomdp_core::io::commit_all`]): either every target is new or every
//! one is as it was. An output that names the model file, or two outputs naming one file, are refused.
//!
//! **Numbers.** Rewards so large that returns could overflow (beyond 1e150, where the variance of
//! returns stops being representable) are refused before the solve, and every bound and value
//! reported must be finite: `mcvi` never prints `inf` or `null` for a result. Bounds that cross (the
//! estimated lower bound above the upper one by more than its noise) are an error too.
//!
//! **Discount 1.** Values are then L-step sums. When no terminal state is reachable from b0 (over
//! every action's transitions), `solve` refuses to pick L silently: pass `--horizon L` (and
//! `evaluate`, `--steps T`) to accept the L-step value.
//!
//! **Policy files** record the [`ModelFingerprint`] of the model they were solved for (counts and a
//! hash of the names); `evaluate` refuses a policy whose fingerprint differs from the model's, naming
//! both. Files written before fingerprints are still read, with a warning on stderr, after checking
//! that their actions and observations exist in the model.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use mcvi_solver::graph::ModelFingerprint;
use mcvi_solver::{Error, ExplicitBackend, PolicyGraph, SolverParams, TraceEntry};
use pomdp_core::io::{PendingFile, commit_all};
use pomdp_core::{Explicit, FiniteModel, Pomdp, format, sim};
use serde_json::{Value, json};

/// The longest time limit accepted, in seconds (about 116 days).
const MAX_SECONDS: f64 = 1e7;
/// The most threads per core.
const THREADS_PER_CORE: usize = 8;
/// The most samples per action per backup.
const MAX_PARTICLES: u64 = 1_000_000;
/// The most trials.
const MAX_ITERATIONS: u64 = 1_000_000_000;
/// The longest simulation length L.
const MAX_HORIZON: u64 = 1_000_000;
/// The most evaluation episodes (the statistics are streamed: memory does not grow with it).
const MAX_RUNS: u64 = 1_000_000_000;
/// The longest evaluation episode.
const MAX_STEPS: u64 = 10_000_000;
/// The largest return bound accepted: beyond it the variance of returns overflows.
const MAX_RETURN: f64 = 1e150;
/// How far (relative to the bounds' size) the estimated lower bound may pass the upper bound.
const CROSSING_TOLERANCE: f64 = 1e-2;
/// The largest policy file read.
const MAX_POLICY_BYTES: u64 = 1 << 30;

fn invalid(flag: &'static str, value: &str, reason: impl Into<String>) -> Error {
    Error::InvalidArgument { flag, value: value.to_string(), reason: reason.into() }
}

/// A count in `min..=max`, written as an integer (`20000000`, `20_000_000`) or in exponent form when
/// that is an exact integer (`2e7`).
fn count(flag: &'static str, text: &str, min: u64, max: u64) -> Result<u64, Error> {
    let t = text.trim().replace('_', "");
    let n = if t.contains(['e', 'E', '.']) {
        let x: f64 = t.parse().map_err(|_| invalid(flag, text, "not a number"))?;
        if !(x.is_finite() && x.fract() == 0.0 && x >= 0.0) {
            return Err(invalid(flag, text, format!("must be a whole number in {min}..={max}")));
        }
        if x > max as f64 {
            return Err(invalid(flag, text, format!("must be at most {max}")));
        }
        x as u64
    } else {
        t.parse::<u64>().map_err(|e| match e.kind() {
            std::num::IntErrorKind::PosOverflow => invalid(flag, text, format!("must be at most {max}")),
            _ => invalid(flag, text, format!("not a whole number in {min}..={max}")),
        })?
    };
    if n < min {
        return Err(invalid(flag, text, format!("must be at least {min}")));
    }
    if n > max {
        return Err(invalid(flag, text, format!("must be at most {max}")));
    }
    Ok(n)
}

fn to_usize(flag: &'static str, text: &str, n: u64) -> Result<usize, Error> {
    usize::try_from(n).map_err(|_| invalid(flag, text, "too large for this platform"))
}

fn parse_seconds(text: &str) -> Result<Duration, Error> {
    let s: f64 = text.trim().parse().map_err(|_| invalid("--seconds", text, "not a number"))?;
    if !(s.is_finite() && s > 0.0) {
        return Err(invalid("--seconds", text, format!("must be a positive number of seconds, at most {MAX_SECONDS}")));
    }
    if s > MAX_SECONDS {
        return Err(invalid("--seconds", text, format!("must be at most {MAX_SECONDS} s (about 116 days)")));
    }
    let d = Duration::try_from_secs_f64(s).map_err(|e| invalid("--seconds", text, e.to_string()))?;
    if d < Duration::from_millis(1) {
        return Err(invalid("--seconds", text, "must be at least 0.001 s"));
    }
    Ok(d)
}

fn parse_precision(text: &str) -> Result<f64, Error> {
    let p: f64 = text.trim().parse().map_err(|_| invalid("--precision", text, "not a number"))?;
    if !(p.is_finite() && p >= 0.0) {
        return Err(invalid("--precision", text, "must be a finite number >= 0"));
    }
    Ok(p)
}

fn parse_particles(text: &str) -> Result<usize, Error> {
    to_usize("--particles", text, count("--particles", text, 1, MAX_PARTICLES)?)
}

fn parse_iterations(text: &str) -> Result<usize, Error> {
    to_usize("--iterations", text, count("--iterations", text, 1, MAX_ITERATIONS)?)
}

fn parse_horizon(text: &str) -> Result<usize, Error> {
    to_usize("--horizon", text, count("--horizon", text, 1, MAX_HORIZON)?)
}

fn parse_steps(text: &str) -> Result<usize, Error> {
    to_usize("--steps", text, count("--steps", text, 1, MAX_STEPS)?)
}

fn parse_evaluate(text: &str) -> Result<usize, Error> {
    to_usize("--evaluate", text, count("--evaluate", text, 2, MAX_RUNS)?)
}

fn parse_runs(text: &str) -> Result<usize, Error> {
    to_usize("--runs", text, count("--runs", text, 2, MAX_RUNS)?)
}

fn parse_seed(text: &str) -> Result<u64, Error> {
    count("--seed", text, 0, u64::MAX)
}

fn max_threads() -> usize {
    THREADS_PER_CORE * std::thread::available_parallelism().map_or(1, |n| n.get())
}

fn parse_threads(text: &str) -> Result<usize, Error> {
    let max = max_threads();
    let n = count("--threads", text, 1, max as u64).map_err(|e| match e {
        Error::InvalidArgument { flag, value, reason } => Error::InvalidArgument {
            flag,
            value,
            reason: format!(
                "{reason} ({THREADS_PER_CORE} per core on this machine's {} cores)",
                max / THREADS_PER_CORE
            ),
        },
        other => other,
    })?;
    to_usize("--threads", text, n)
}

#[derive(Parser)]
#[command(name = "mcvi", version, about = "Monte Carlo Value Iteration for .pomdp models")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print the counts of states, actions and observations and the discount (or the validation error).
    Info {
        /// The model, in Cassandra's .pomdp format.
        file: PathBuf,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Solve a model and optionally evaluate the policy by simulation.
    #[command(allow_negative_numbers = true)]
    Solve {
        /// The model, in Cassandra's .pomdp format.
        file: PathBuf,
        /// Time limit in seconds, 0.001 to 1e7 (default 10 when no iteration limit is given).
        #[arg(long, value_parser = parse_seconds)]
        seconds: Option<Duration>,
        /// Count --seconds (and the trace's times) as the process's CPU time, user + system of all
        /// threads (as SARSOP's --timeout counts), instead of wall time; Linux (/proc) only, elsewhere
        /// wall time.
        #[arg(long)]
        cpu_time: bool,
        /// Iteration (trial) limit, 1 to 1e9; without --seconds the result depends only on the seed.
        #[arg(long, value_parser = parse_iterations)]
        iterations: Option<usize>,
        /// Target gap between the bounds at b0 (>= 0).
        #[arg(long, default_value = "1e-3", value_parser = parse_precision)]
        precision: f64,
        /// Seed of every random draw.
        #[arg(long, default_value = "0", value_parser = parse_seed)]
        seed: u64,
        /// Samples per action in each backup, 1 to 1e6.
        #[arg(long, default_value = "200", value_parser = parse_particles)]
        particles: usize,
        /// Simulation length L, 1 to 1e6 (default: so that the truncation error is below 0.01; required
        /// for discount 1 when no terminal state is reachable).
        #[arg(long, value_parser = parse_horizon)]
        horizon: Option<usize>,
        /// Threads, 1 to 8 per core (default: all cores). The result does not depend on it.
        #[arg(long, value_parser = parse_threads)]
        threads: Option<usize>,
        /// Write the policy graph as JSON.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Write the policy graph as Graphviz DOT.
        #[arg(long)]
        dot: Option<PathBuf>,
        /// Write the solve trace (time, iteration, bounds, graph size) as JSON.
        #[arg(long)]
        trace: Option<PathBuf>,
        /// Evaluate the policy with this many simulated episodes, 2 to 1e9.
        #[arg(long, value_parser = parse_evaluate)]
        evaluate: Option<usize>,
        /// Episode length of the evaluation, 1 to 1e7 (default: the simulation length L).
        #[arg(long, value_parser = parse_steps)]
        steps: Option<usize>,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Evaluate a saved policy graph by simulation.
    #[command(allow_negative_numbers = true)]
    Evaluate {
        /// The model, in Cassandra's .pomdp format.
        file: PathBuf,
        /// The policy graph written by `mcvi solve --out`.
        #[arg(long)]
        policy: PathBuf,
        /// The number of episodes, 2 to 1e9.
        #[arg(long, default_value = "10000", value_parser = parse_runs)]
        runs: usize,
        /// Episode length, 1 to 1e7 (default: truncation error below 0.01; required for discount 1
        /// when no terminal state is reachable).
        #[arg(long, value_parser = parse_steps)]
        steps: Option<usize>,
        /// Seed of the simulations.
        #[arg(long, default_value = "0", value_parser = parse_seed)]
        seed: u64,
        /// Threads, 1 to 8 per core (default: all cores). The result does not depend on it.
        #[arg(long, value_parser = parse_threads)]
        threads: Option<usize>,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
}

/// A one-line failure: `FILE:LINE:COL: message` when the place is known.
struct Failure(String);

fn place(path: &Path, line: usize, column: usize, message: &str) -> Failure {
    let message = message.replace('\n', " ");
    if line > 0 {
        Failure(format!("{}:{line}:{column}: {message}", path.display()))
    } else {
        Failure(format!("{}: {message}", path.display()))
    }
}

fn load_model(path: &Path) -> Result<FiniteModel, Failure> {
    format::read_file(path).map_err(|e| match e {
        pomdp_core::Error::Parse { line, column, message, .. } => place(path, line, column, &message),
        pomdp_core::Error::Io { message, .. } => place(path, 0, 0, &message),
        other => place(path, 0, 0, &other.to_string()),
    })
}

fn solver_error(path: &Path, e: mcvi_solver::Error) -> Failure {
    place(path, 0, 0, &e.to_string())
}

fn counts(m: &FiniteModel) -> Value {
    json!({
        "states": m.state_count(),
        "actions": m.action_count(),
        "observations": m.observation_count(),
        "discount": m.discount(),
    })
}

fn name(list: &Option<Vec<String>>, i: usize) -> String {
    list.as_ref().and_then(|n| n.get(i).cloned()).unwrap_or_else(|| i.to_string())
}

/// Refuse rewards whose returns over `steps` steps could exceed [`MAX_RETURN`].
fn check_rewards(file: &Path, m: &FiniteModel, steps: usize) -> Result<(), Failure> {
    let (mut rmax, mut at) = (0.0f64, (0, 0));
    for s in 0..m.state_count() {
        for a in 0..m.action_count() {
            let r = m.reward(s, a).abs();
            if r > rmax {
                (rmax, at) = (r, (s, a));
            }
        }
    }
    let g = m.discount();
    let effective = if g < 1.0 { (1.0 / (1.0 - g)).min(steps as f64) } else { steps as f64 };
    let bound = rmax * effective;
    if !(bound.is_finite() && bound <= MAX_RETURN) {
        let names = m.names();
        return Err(place(
            file,
            0,
            0,
            &format!(
                "reward R(s={}, a={}) = {:e} is too large: returns could reach {bound:e} over {} steps at discount \
                 {g}, beyond the {MAX_RETURN:e} this tool computes with (their variance would overflow)",
                name(&names.states, at.0),
                name(&names.actions, at.1),
                m.reward(at.0, at.1),
                effective.ceil()
            ),
        ));
    }
    Ok(())
}

/// Whether a terminal state is reachable from b0's support under some sequence of actions.
fn terminal_reachable(m: &FiniteModel) -> bool {
    let n = m.state_count();
    let mut seen = vec![false; n];
    let mut queue: std::collections::VecDeque<usize> =
        m.initial_belief().iter().enumerate().filter(|(_, p)| **p > 0.0).map(|(s, _)| s).collect();
    for &s in &queue {
        seen[s] = true;
    }
    while let Some(s) = queue.pop_front() {
        if m.is_terminal(&s) {
            return true;
        }
        for a in 0..m.action_count() {
            for &(s2, p) in m.transition(s, a) {
                if p > 0.0 && !std::mem::replace(&mut seen[s2], true) {
                    queue.push_back(s2);
                }
            }
        }
    }
    false
}

/// For discount 1 without a reachable terminal state, the length must be the user's.
fn check_truncation(file: &Path, m: &FiniteModel, given: Option<usize>, flag: &str) -> Result<(), Failure> {
    if m.discount() >= 1.0 && given.is_none() && !terminal_reachable(m) {
        return Err(place(
            file,
            0,
            0,
            &format!(
                "discount 1 and no terminal state is reachable from the initial belief, so every value is a sum \
                 truncated after L steps; pass {flag} L to accept the L-step value"
            ),
        ));
    }
    Ok(())
}

/// Refuse a non-finite number in a report.
fn finite(file: &Path, what: &str, value: f64) -> Result<f64, Failure> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(place(
            file,
            0,
            0,
            &format!("the {what} is {value}: the rewards or the horizon are too large for a finite result"),
        ))
    }
}

fn evaluate(
    file: &Path,
    m: &FiniteModel,
    graph: PolicyGraph<usize>,
    runs: usize,
    steps: usize,
    seed: u64,
) -> Result<sim::Evaluation, Failure> {
    let controller =
        mcvi_solver::GraphController::for_model(graph, m).map_err(|e| place(file, 0, 0, &e.to_string()))?;
    let plan = sim::EvalParams { episodes: runs, max_steps: steps, seed }
        .check()
        .map_err(|e| place(file, 0, 0, &format!("evaluation: {e}")))?;
    let e = sim::evaluate(m, &controller, &plan).map_err(|e| place(file, 0, 0, &format!("evaluation: {e}")))?;
    finite(file, "evaluated mean", e.mean)?;
    finite(file, "evaluated confidence interval", e.ci95)?;
    finite(file, "evaluated standard deviation", e.std_dev)?;
    Ok(e)
}

/// Run `f` on a pool of `threads` threads, or on rayon's default pool.
fn with_threads<T: Send>(threads: Option<usize>, f: impl FnOnce() -> T + Send) -> Result<T, Failure> {
    match threads {
        None => Ok(f()),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map(|pool| pool.install(f))
            .map_err(|e| Failure(format!("thread pool of {n}: {e}"))),
    }
}

/// The same file, whatever the spelling (for files that exist).
fn same_file(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => false,
    }
}

/// Open every output before the work: refuse one that names the model, then create its temporary file.
fn open_outputs(model: &Path, outputs: &[(&str, &Option<PathBuf>)]) -> Result<Vec<Option<PendingFile>>, Failure> {
    let mut files = Vec::new();
    for (i, (flag, path)) in outputs.iter().enumerate() {
        let Some(path) = path else {
            files.push(None);
            continue;
        };
        if same_file(path, model) {
            return Err(place(path, 0, 0, &format!("{flag} would overwrite the model file")));
        }
        for (other, earlier) in &outputs[..i] {
            if let Some(earlier) = earlier
                && (earlier == path || same_file(earlier, path))
            {
                return Err(place(path, 0, 0, &format!("{flag} and {other} name the same file")));
            }
        }
        let file = PendingFile::create(path).map_err(|e| match e {
            pomdp_core::Error::Io { message, .. } => place(path, 0, 0, &format!("{flag}: {message}")),
            other => place(path, 0, 0, &other.to_string()),
        })?;
        files.push(Some(file));
    }
    Ok(files)
}

fn io_failure(e: pomdp_core::Error) -> Failure {
    match e {
        pomdp_core::Error::Io { path, message } => place(&path, 0, 0, &message),
        other => Failure(other.to_string()),
    }
}

/// Print to stdout; a closed pipe is an error, not a panic.
fn emit(text: &str) -> Result<(), Failure> {
    let mut out = std::io::stdout().lock();
    writeln!(out, "{text}").and_then(|()| out.flush()).map_err(|e| Failure(format!("stdout: {e}")))
}

fn warn(text: &str) {
    let _ = writeln!(std::io::stderr(), "mcvi: warning: {text}");
}

fn read_policy(path: &Path) -> Result<String, Failure> {
    let meta = std::fs::metadata(path).map_err(|e| place(path, 0, 0, &e.to_string()))?;
    if meta.len() > MAX_POLICY_BYTES {
        return Err(place(
            path,
            0,
            0,
            &format!("the policy file has {} bytes, more than the {MAX_POLICY_BYTES} read", meta.len()),
        ));
    }
    std::fs::read_to_string(path).map_err(|e| place(path, 0, 0, &e.to_string()))
}

#[allow(clippy::too_many_arguments)]
fn solve(
    file: PathBuf,
    seconds: Option<Duration>,
    cpu_time: bool,
    iterations: Option<usize>,
    precision: f64,
    seed: u64,
    particles: usize,
    horizon: Option<usize>,
    threads: Option<usize>,
    outputs: [Option<PathBuf>; 3],
    runs: Option<usize>,
    steps: Option<usize>,
    json: bool,
) -> Result<(), Failure> {
    let m = load_model(&file)?;
    let mut params = SolverParams::new().particles(particles).seed(seed).target_gap(precision);
    params.horizon = horizon;
    params.threads = threads;
    params.iterations = iterations;
    if cpu_time {
        params.time_kind = mcvi_solver::TimeKind::Cpu;
    }
    params.time_limit = match (seconds, iterations) {
        (Some(s), _) => Some(s),
        (None, Some(_)) => None,
        (None, None) => Some(Duration::from_secs(10)),
    };
    let solver = params.check().map_err(|e| Failure(e.to_string()))?;
    check_truncation(&file, &m, horizon, "--horizon")?;
    let length = horizon.unwrap_or_else(|| ExplicitBackend::horizon_for(&m));
    check_rewards(&file, &m, length.max(steps.unwrap_or(length)))?;
    let [out, dot, trace] = &outputs;
    let mut pending = open_outputs(&file, &[("--out", out), ("--dot", dot), ("--trace", trace)])?;
    let backend = ExplicitBackend::new(&m).map_err(|e| solver_error(&file, e))?;
    let bar = if std::io::stdout().is_terminal() && !json {
        let b = ProgressBar::new_spinner();
        b.set_style(
            ProgressStyle::with_template("{spinner} {elapsed} {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_spinner()),
        );
        b
    } else {
        ProgressBar::hidden()
    };
    let progress = |e: &TraceEntry| {
        bar.set_message(format!(
            "iteration {}  lower {:.5}  upper {:.5}  nodes {}",
            e.iteration, e.lower_bound, e.upper_bound, e.graph_nodes
        ));
        bar.tick();
    };
    let mut solution = solver.solve_with_progress(&m, backend, progress).map_err(|e| solver_error(&file, e))?;
    bar.finish_and_clear();
    let lower = finite(&file, "lower bound at b0", solution.lower_bound)?;
    let upper = finite(&file, "upper bound at b0", solution.upper_bound)?;
    // L(b0) is a Monte Carlo estimate, so it may pass U(b0) by its noise, but not by more.
    if lower - upper > CROSSING_TOLERANCE * (1.0 + lower.abs() + upper.abs()) {
        return Err(place(
            &file,
            0,
            0,
            &format!(
                "the bounds at b0 cross (lower {lower} > upper {upper}), so neither can be trusted; the upper bound \
                 may be for another horizon than L = {} (discount {})",
                solution.horizon,
                m.discount()
            ),
        ));
    }
    if trace.is_some()
        && let Some(e) = solution.trace.iter().find(|e| !(e.lower_bound.is_finite() && e.upper_bound.is_finite()))
    {
        finite(&file, &format!("bound pair of trace iteration {}", e.iteration), e.lower_bound + e.upper_bound)?;
    }
    let fingerprint = ModelFingerprint::of_finite(&m);
    solution.graph.set_fingerprint(Some(fingerprint)).map_err(|e| solver_error(&file, e))?;
    let mut report = counts(&m);
    report["file"] = json!(file.display().to_string());
    report["fingerprint"] = json!(fingerprint.to_string());
    report["lower_bound"] = json!(lower);
    report["upper_bound"] = json!(upper);
    report["elapsed_s"] = json!(solution.elapsed_s);
    report["graph_nodes"] = json!(solution.graph.len());
    report["reachable_nodes"] = json!(solution.graph.reachable().len());
    report["iterations"] = json!(solution.iterations);
    report["belief_nodes"] = json!(solution.belief_nodes);
    report["stop"] = json!(format!("{:?}", solution.stop));
    report["horizon"] = json!(solution.horizon);
    report["seed"] = json!(seed);
    report["particles"] = json!(particles);
    if let Some(runs) = runs {
        let steps = steps.unwrap_or(solution.horizon);
        let graph = solution.graph.clone();
        let e = with_threads(threads, || evaluate(&file, &m, graph, runs, steps, seed.wrapping_add(1)))??;
        report["value_mean"] = json!(e.mean);
        report["value_ci95"] = json!(e.ci95);
        report["runs"] = json!(runs);
        report["steps"] = json!(steps);
    }
    // Every output is written to its temporary file, then all replace their targets together.
    let names = m.names();
    let contents = [
        out.as_ref().map(|_| solution.graph.to_json()),
        dot.as_ref().map(|_| solution.graph.to_dot(|a| name(&names.actions, a), |o| name(&names.observations, *o))),
        match trace {
            Some(_) => Some(serde_json::to_string_pretty(&solution.trace).map_err(|e| Failure(e.to_string()))?),
            None => None,
        },
    ];
    let mut files = Vec::new();
    for (file, text) in pending.iter_mut().zip(contents) {
        if let (Some(mut f), Some(text)) = (file.take(), text) {
            f.write_all(text.as_bytes()).map_err(io_failure)?;
            files.push(f);
        }
    }
    commit_all(files).map_err(io_failure)?;
    if json {
        emit(&report.to_string())
    } else {
        emit(&format!(
            "{}: lower {lower:.5}, upper {upper:.5}, {} nodes, {} iterations, {:.2} s ({:?})",
            file.display(),
            solution.graph.len(),
            solution.iterations,
            solution.elapsed_s,
            solution.stop
        ))?;
        if let (Some(mean), Some(ci)) = (report.get("value_mean"), report.get("value_ci95")) {
            emit(&format!("evaluated: {mean} ± {ci} (95%, {} runs of {} steps)", report["runs"], report["steps"]))?;
        }
        Ok(())
    }
}

#[allow(clippy::too_many_arguments)]
fn evaluate_policy(
    file: PathBuf,
    policy: PathBuf,
    runs: usize,
    steps: Option<usize>,
    seed: u64,
    threads: Option<usize>,
    json: bool,
) -> Result<(), Failure> {
    let m = load_model(&file)?;
    let text = read_policy(&policy)?;
    let graph: PolicyGraph<usize> = PolicyGraph::from_json(&text).map_err(|e| match e {
        Error::PolicyFile { line, column, message, .. } => place(&policy, line, column, &message),
        other => place(&policy, 0, 0, &other.to_string()),
    })?;
    let fingerprint = ModelFingerprint::of_finite(&m);
    match graph.check_fingerprint(&fingerprint) {
        Ok(true) => {}
        Ok(false) => warn(&format!(
            "{} records no model fingerprint (written before mcvi recorded them); only its actions and \
             observations are checked against {}",
            policy.display(),
            file.display()
        )),
        Err(e) => return Err(place(&policy, 0, 0, &format!("{e} ({})", file.display()))),
    }
    graph.check_explicit(&m).map_err(|e| place(&policy, 0, 0, &e.to_string()))?;
    check_truncation(&file, &m, steps, "--steps")?;
    let steps = steps.unwrap_or_else(|| ExplicitBackend::horizon_for(&m));
    check_rewards(&file, &m, steps)?;
    let nodes = graph.len();
    let e = with_threads(threads, || evaluate(&file, &m, graph, runs, steps, seed))??;
    if json {
        let mut report = counts(&m);
        report["file"] = json!(file.display().to_string());
        report["policy"] = json!(policy.display().to_string());
        report["fingerprint"] = json!(fingerprint.to_string());
        report["graph_nodes"] = json!(nodes);
        report["value_mean"] = json!(e.mean);
        report["value_ci95"] = json!(e.ci95);
        report["value_std_dev"] = json!(e.std_dev);
        report["runs"] = json!(runs);
        report["steps"] = json!(steps);
        report["mean_steps"] = json!(e.mean_steps);
        emit(&report.to_string())
    } else {
        emit(&format!("{}: {} ± {} (95%, {runs} runs of {steps} steps, {nodes} nodes)", file.display(), e.mean, e.ci95))
    }
}

fn run(cli: Cli) -> Result<(), Failure> {
    match cli.command {
        Command::Info { file, json } => {
            let m = load_model(&file)?;
            pomdp_core::validate_explicit(&m, pomdp_core::ROW_TOLERANCE)
                .map_err(|e| place(&file, 0, 0, &e.to_string()))?;
            let mut out = counts(&m);
            out["file"] = json!(file.display().to_string());
            out["terminal_states"] = json!((0..m.state_count()).filter(|s| m.is_terminal(s)).count());
            out["fingerprint"] = json!(ModelFingerprint::of_finite(&m).to_string());
            if json {
                emit(&out.to_string())
            } else {
                emit(&format!(
                    "{}: {} states, {} actions, {} observations, discount {}",
                    file.display(),
                    m.state_count(),
                    m.action_count(),
                    m.observation_count(),
                    m.discount()
                ))
            }
        }
        Command::Solve {
            file,
            seconds,
            cpu_time,
            iterations,
            precision,
            seed,
            particles,
            horizon,
            threads,
            out,
            dot,
            trace,
            evaluate: runs,
            steps,
            json,
        } => solve(
            file,
            seconds,
            cpu_time,
            iterations,
            precision,
            seed,
            particles,
            horizon,
            threads,
            [out, dot, trace],
            runs,
            steps,
            json,
        ),
        Command::Evaluate { file, policy, runs, steps, seed, threads, json } => {
            evaluate_policy(file, policy, runs, steps, seed, threads, json)
        }
    }
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure(message)) => {
            let _ = writeln!(std::io::stderr(), "mcvi: {message}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_accept_integers_and_exact_exponents_in_range() {
        assert_eq!(count("--x", "20000000", 1, 100_000_000).unwrap(), 20_000_000);
        assert_eq!(count("--x", "2e7", 1, 100_000_000).unwrap(), 20_000_000);
        assert_eq!(count("--x", "20_000", 1, 100_000_000).unwrap(), 20_000);
        for (bad, why) in [
            ("0", "at least 1"),
            ("1e12", "at most"),
            ("99999999999999999999999", "at most"),
            ("2.5", "whole number"),
            ("-3", "whole number"),
            ("inf", "whole number"),
            ("NaN", "whole number"),
            ("x", "not"),
            ("", "not"),
        ] {
            let e = count("--x", bad, 1, 100).unwrap_err().to_string();
            assert!(e.contains(why) && e.contains("--x"), "{bad}: {e}");
        }
    }

    #[test]
    fn seconds_must_fit_a_duration_and_be_positive() {
        assert_eq!(parse_seconds("1.5").unwrap(), Duration::from_millis(1500));
        for bad in ["1e308", "inf", "NaN", "0", "-1", "1e-9", "10000001", "soon"] {
            assert!(parse_seconds(bad).unwrap_err().to_string().contains("--seconds"), "{bad}");
        }
        assert!(parse_precision("NaN").is_err() && parse_precision("-1").is_err() && parse_precision("inf").is_err());
        assert_eq!(parse_precision("0").unwrap(), 0.0);
    }

    #[test]
    fn threads_are_bounded_by_the_cores() {
        assert_eq!(parse_threads("1").unwrap(), 1);
        assert!(parse_threads(&max_threads().to_string()).is_ok());
        let e = parse_threads("100000").unwrap_err().to_string();
        assert!(e.contains("at most") && e.contains("per core"), "{e}");
        assert!(parse_threads("0").is_err());
    }

    #[test]
    fn reachability_of_terminal_states() {
        // Two states, 0 -> 1 under action 1; only 1 is terminal.
        let t = vec![vec![vec![1.0, 0.0], vec![0.0, 1.0]], vec![vec![0.0, 1.0], vec![0.0, 1.0]]];
        let o = vec![vec![vec![1.0], vec![1.0]], vec![vec![1.0], vec![1.0]]];
        let r = vec![vec![0.0, 1.0], vec![0.0, 0.0]];
        let m = FiniteModel::from_dense(&t, &o, &r, vec![1.0, 0.0], 1.0).unwrap();
        assert!(!terminal_reachable(&m));
        assert!(check_truncation(Path::new("m"), &m, None, "--horizon").is_err());
        assert!(check_truncation(Path::new("m"), &m, Some(5), "--horizon").is_ok());
        let m = m.with_terminal_states(&[1]).unwrap();
        assert!(terminal_reachable(&m));
        assert!(check_truncation(Path::new("m"), &m, None, "--horizon").is_ok());
    }

    #[test]
    fn rewards_that_overflow_returns_are_named() {
        let m =
            FiniteModel::from_dense(&[vec![vec![1.0]]], &[vec![vec![1.0]]], &[vec![1e308]], vec![1.0], 0.5).unwrap();
        let Failure(e) = check_rewards(Path::new("m.pomdp"), &m, 10).unwrap_err();
        assert!(e.contains("R(s=0, a=0) = 1e308"), "{e}");
        let ok = FiniteModel::from_dense(&[vec![vec![1.0]]], &[vec![vec![1.0]]], &[vec![1e6]], vec![1.0], 0.5).unwrap();
        assert!(check_rewards(Path::new("m.pomdp"), &ok, 10).is_ok());
    }
}
