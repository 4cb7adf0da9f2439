//! `activerec`: rerun the paper's experiments.
//!
//! `cargo run --release -- reproduce` runs every table (2-7) on the embedded data with fixed seeds,
//! prints the tables and writes `results.md`, `results.json` (the run's and each experiment's time, and one object per table row) and one SVG
//! accuracy chart per table and scene in `figures/` of the folder `--out DIR` (by default
//! `activerec-results` in the workspace's target folder, never the source tree); `--update-docs`
//! also replaces the committed `docs/results.md`, `docs/results.json` and `docs/figures/`. Every
//! file is opened before the run and all are put in place together at the end, or none is.
//! `--quick` is a smaller run; `--only` names experiments (checked against
//! [`activerec::experiments::EXPERIMENTS`]); `--data DIR --format mstar|coil|csv` runs Tables 2-3 on
//! a user's own multi-view data: the folder is read with bounded memory (MSTAR chip by chip, COIL
//! images reduced to `--max-side` pixels, 32 by default) and checked before any work, so a (class,
//! view) cell too small for the test part, the training part and the validation folds, or a folder
//! of one object, stops the run at once with a message naming the class, the bin and the remedy.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use activerec::experiments::{self, Run, RunParams};
use activerec::report::{self, Row};
use clap::{Parser, Subcommand, ValueEnum};
use pomdp_core::io::PendingFile;

#[derive(Parser)]
#[command(name = "activerec", version, about = "Active recognition under resource budgets (POMDP-RC / POMDP-DC)")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run the paper's experiments and print their tables.
    Reproduce {
        /// A smaller run (fewer test instances, shorter solves).
        #[arg(long)]
        quick: bool,
        /// The folder for the results (`results.md`, `results.json`, `figures/`); by default
        /// `activerec-results` in the workspace's target folder (`CARGO_TARGET_DIR` if set).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Also replace the committed `docs/results.md`, `docs/results.json` and `docs/figures/`.
        #[arg(long)]
        update_docs: bool,
        /// Also write the contents of `results.json` (the times and the rows) to FILE.
        #[arg(long, value_name = "FILE")]
        json: Option<PathBuf>,
        /// Only these experiments (comma-separated: table2 ... table7, sweep; and two that only run
        /// when named: `figures` for the POMDP-DC learning curves of Figs. 6-8, about 4 minutes
        /// more, and `rollout`, a second planner at five sweep points, about 15 minutes more).
        #[arg(long, value_delimiter = ',', value_parser = clap::builder::PossibleValuesParser::new(experiments::EXPERIMENTS.map(|e| e.name)))]
        only: Vec<String>,
        /// The seed of data, splits and instances.
        #[arg(long)]
        seed: Option<u64>,
        /// Run Tables 2-3 on a user's data folder (or CSV file) instead.
        #[arg(long, value_name = "DIR")]
        data: Option<PathBuf>,
        /// The format of `--data`.
        #[arg(long, value_enum, requires = "data")]
        format: Option<Format>,
        /// Views to bin azimuths into for `--data` (MSTAR, COIL; CSV files carry their own), 2 to 360.
        #[arg(long, default_value_t = 12, value_parser = clap::value_parser!(u16).range(2..=360))]
        views: u16,
        /// The working size of COIL images for `--data`: each image's longer side is reduced to N
        /// pixels as it is read, so memory stays bounded whatever the image size; `0` or `none`
        /// keeps the full size.
        #[arg(long, value_name = "N", default_value_t = MaxSide(Some(datasets::coil::DEFAULT_MAX_SIDE)), value_parser = parse_max_side)]
        max_side: MaxSide,
        /// MCVI trials per solve (overrides the run's default), 1 to 1,000,000.
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
        iterations: Option<u32>,
        /// MCVI samples per action per backup (overrides the run's default), 1 to 100,000.
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..=100_000))]
        particles: Option<u32>,
    },
}

/// `--max-side`: a working size in pixels, or `None` for the full size.
#[derive(Clone, Copy, Debug)]
struct MaxSide(Option<usize>);

impl std::fmt::Display for MaxSide {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.0 {
            Some(n) => write!(f, "{n}"),
            None => write!(f, "none"),
        }
    }
}

fn parse_max_side(text: &str) -> Result<MaxSide, String> {
    if text.eq_ignore_ascii_case("none") {
        return Ok(MaxSide(None));
    }
    match text.parse::<usize>() {
        Ok(0) => Ok(MaxSide(None)),
        Ok(n) if n <= MAX_SIDE_LIMIT => Ok(MaxSide(Some(n))),
        _ => Err(format!("expected a number of pixels from 1 to {MAX_SIDE_LIMIT}, or 0 or `none` for the full size")),
    }
}

/// The largest working size `--max-side` accepts (the COIL loader's pixel caps apply beyond).
const MAX_SIDE_LIMIT: usize = 4096;

#[derive(Clone, Copy, ValueEnum)]
enum Format {
    Mstar,
    Coil,
    Csv,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("activerec: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<(), Box<dyn std::error::Error>> {
    let Command::Reproduce {
        quick,
        out,
        update_docs,
        json,
        only,
        seed,
        data,
        format,
        views,
        max_side,
        iterations,
        particles,
    } = cli.command;
    // Open every output before the work, so that a bad place fails now and not after the run; they
    // are replaced together at the end (or the old ones stay).
    let results_dir = out.unwrap_or_else(default_out);
    let mut places = vec![Place::open(results_dir.clone())?];
    if update_docs {
        places.push(Place::open(Path::new(env!("CARGO_MANIFEST_DIR")).join("docs"))?);
    }
    let json_out = json.as_ref().map(PendingFile::create).transpose()?;
    let params = run_params(quick, seed, iterations, particles);
    let run = params.check()?;
    let started = Instant::now();
    let progress = |what: &str| {
        eprintln!("[{:>6.1}s] {what}", started.elapsed().as_secs_f64());
        let _ = std::io::stderr().flush();
    };
    let outcome = match data {
        Some(dir) => {
            let user = UserData { dir: &dir, format, views: usize::from(views), max_side };
            user_data_rows(&user, &only, &run, &progress)?
        }
        None => experiment_rows(&only, &run, &progress)?,
    };
    let total = started.elapsed().as_secs_f64();
    let mut text = report::markdown(&outcome.rows);
    text.push_str(&timing_table(&outcome.timings, total));
    println!("{text}");
    progress("done");
    let header = results_header(quick, &params);
    let json_text =
        serde_json::to_string_pretty(&Results { seconds: total, experiments: &outcome.timings, rows: &outcome.rows })?;
    let mut outputs = Vec::new();
    for place in places {
        outputs.extend(place.fill(&header, &text, &json_text, &outcome.rows, &outcome.files)?);
    }
    if let Some(mut out) = json_out {
        out.write_all(json_text.as_bytes())?;
        outputs.push(out);
    }
    let names: Vec<String> = outputs.iter().map(|o| o.target().display().to_string()).collect();
    pomdp_core::io::commit_all(outputs)?;
    for n in names {
        eprintln!("wrote {n}");
    }
    eprintln!("results in {}", results_dir.display());
    Ok(())
}

/// The run's settings: the full or quick run with the command line's seed, trials and particles.
fn run_params(quick: bool, seed: Option<u64>, iterations: Option<u32>, particles: Option<u32>) -> RunParams {
    let mut params = if quick { RunParams::quick() } else { RunParams::full() };
    if let Some(s) = seed {
        params.seed = s;
    }
    if let Some(k) = iterations {
        params.solve.iterations = k as usize;
        params.toy_solve.iterations = k as usize;
        params.dc_trials = k as usize;
    }
    if let Some(n) = particles {
        params.solve.particles = n as usize;
        params.toy_solve.particles = n as usize;
    }
    params
}

/// What the experiments of a run produced: the table rows, the extra figure files (name, SVG) and
/// each experiment's time.
struct Outcome {
    rows: Vec<Row>,
    files: Vec<(String, String)>,
    timings: Vec<Timing>,
}

/// The experiments `only` names (or the default ones), in order.
fn experiment_rows(only: &[String], run: &Run, progress: &dyn Fn(&str)) -> Result<Outcome, Box<dyn std::error::Error>> {
    let mut outcome = Outcome { rows: Vec::new(), files: Vec::new(), timings: Vec::new() };
    for e in experiments::select(only)? {
        let begun = Instant::now();
        let out = (e.run)(run, progress)?;
        let seconds = begun.elapsed().as_secs_f64();
        progress(&format!("{} took {seconds:.1} s", e.name));
        outcome.timings.push(Timing { experiment: e.name.to_string(), seconds, rows: out.rows.len() });
        outcome.rows.extend(out.rows);
        outcome.files.extend(out.files);
    }
    Ok(outcome)
}

/// A user's data folder (`--data`) and how to read it.
struct UserData<'a> {
    dir: &'a Path,
    format: Option<Format>,
    views: usize,
    max_side: MaxSide,
}

/// The methods of Tables 2-3 on a user's data folder; no other experiment applies to it.
fn user_data_rows(
    user: &UserData<'_>,
    only: &[String],
    run: &Run,
    progress: &dyn Fn(&str),
) -> Result<Outcome, Box<dyn std::error::Error>> {
    let (dir, views) = (user.dir, user.views);
    if let Some(other) = only.iter().find(|e| !matches!(e.as_str(), "table2" | "table3")) {
        return Err(format!(
            "--only {other} does not apply to --data, which runs the methods of Tables 2-3 (table2, table3)"
        )
        .into());
    }
    let raw = match user.format.ok_or("--data needs --format")? {
        // Chip by chip: each chip's image is dropped once its features are extracted.
        Format::Mstar => datasets::mstar::load_dataset(dir, views, &datasets::mstar::ChipFeatures::default())?,
        Format::Coil => datasets::coil::load_dir(
            dir,
            &datasets::coil::CoilParams::new().n_views(views).max_side(user.max_side.0).check()?,
        )?,
        Format::Csv => datasets::table::load(dir, None)?,
    };
    // Before any work: every (class, view) cell must reach the test part, the training part
    // and every validation fold, or the run stops now naming the cell and the remedy.
    raw.check_partition(activerec::rc::MIN_VALIDATION_FOLDS).map_err(|e| format!("{}: {e}", dir.display()))?;
    progress(&format!(
        "loaded {}: {} samples, {} classes, {} views",
        dir.display(),
        raw.len(),
        raw.n_classes(),
        raw.n_views()
    ));
    let begun = Instant::now();
    let rows = experiments::vehicle_rows(&raw, "user-data", 0.3, run, progress)?;
    let timing = Timing { experiment: "user-data".into(), seconds: begun.elapsed().as_secs_f64(), rows: rows.len() };
    Ok(Outcome { rows, files: Vec::new(), timings: vec![timing] })
}

/// The head of `results.md`: the command and the settings of the run.
fn results_header(quick: bool, params: &RunParams) -> String {
    format!(
        "# Results\n\nWritten by `cargo run --release -- reproduce{}` ({} test instances per scene; MCVI {} trials of {} particles, {} trials of {} particles for Table 5, {} trials for POMDP-DC; seed {}). See `docs/reproducing.md` for the paper's numbers beside these, and `figures/` for the charts.\n",
        if quick { " --quick" } else { "" },
        params.test_instances,
        params.solve.iterations,
        params.solve.particles,
        params.toy_solve.iterations,
        params.toy_solve.particles,
        params.dc_trials,
        params.seed
    )
}

/// The time one experiment took, for the results.
#[derive(serde::Serialize)]
struct Timing {
    /// Its name (as `--only` takes it), or `user-data`.
    experiment: String,
    /// Wall-clock seconds, from its start to its last row.
    seconds: f64,
    /// How many rows it produced.
    rows: usize,
}

/// `results.json`: the run's time, each experiment's, and the rows.
#[derive(serde::Serialize)]
struct Results<'a> {
    /// Wall-clock seconds of the whole run, loading included.
    seconds: f64,
    /// Each experiment's time, in run order.
    experiments: &'a [Timing],
    /// One object per table row.
    rows: &'a [Row],
}

/// The Markdown section of the run's times.
fn timing_table(timings: &[Timing], total: f64) -> String {
    let mut t = String::from("\n## Run time\n\n| experiment | rows | seconds |\n|---|---|---|\n");
    for x in timings {
        t.push_str(&format!("| {} | {} | {:.1} |\n", x.experiment, x.rows, x.seconds));
    }
    t.push_str(&format!("| all (wall clock, loading included) | | {total:.1} |\n"));
    t
}

/// `activerec-results` in the workspace's target folder: `CARGO_TARGET_DIR` if set, else `target`
/// beside the manifest (outside the source tree that is committed).
fn default_out() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("target"))
        .join("activerec-results")
}

/// A results folder: `results.md`, `results.json` and `figures/`, opened before the run.
struct Place {
    dir: PathBuf,
    markdown: PendingFile,
    json: PendingFile,
}

impl Place {
    fn open(dir: PathBuf) -> Result<Self, Box<dyn std::error::Error>> {
        let figures = dir.join("figures");
        std::fs::create_dir_all(&figures).map_err(|e| format!("{}: {e}", figures.display()))?;
        let markdown = PendingFile::create(dir.join("results.md"))?;
        let json = PendingFile::create(dir.join("results.json"))?;
        Ok(Place { dir, markdown, json })
    }

    /// The files of this folder, written but not yet in place (see [`pomdp_core::io::commit_all`]).
    fn fill(
        mut self,
        header: &str,
        markdown: &str,
        json: &str,
        rows: &[Row],
        files: &[(String, String)],
    ) -> Result<Vec<PendingFile>, Box<dyn std::error::Error>> {
        self.markdown.write_all(header.as_bytes())?;
        self.markdown.write_all(markdown.as_bytes())?;
        self.json.write_all(json.as_bytes())?;
        let mut out = vec![self.markdown, self.json];
        let figures = self.dir.join("figures");
        let charts = report::accuracy_charts(rows, &figures);
        for (path, text) in charts.into_iter().chain(files.iter().map(|(n, t)| (figures.join(n), t.clone()))) {
            let mut file = PendingFile::create(&path)?;
            file.write_all(text.as_bytes())?;
            out.push(file);
        }
        Ok(out)
    }
}
