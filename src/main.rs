//! `activerec`: rerun the paper's experiments.
//!
//! `cargo run --release -- reproduce` runs every table (2-7) on the embedded data with fixed seeds,
//! prints the tables and writes `docs/results.md` with one SVG accuracy chart per table and scene in
//! `docs/figures/`; `--json FILE` writes one JSON array with an object
//! per table row; `--quick` is a smaller run; `--data DIR --format mstar|coil|csv` runs Tables 2-3 on a
//! user's own multi-view data.

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use activerec::experiments::{self, Options};
use activerec::report::{self, Row};
use clap::{Parser, Subcommand, ValueEnum};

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
        /// Write the rows as one JSON array to FILE.
        #[arg(long, value_name = "FILE")]
        json: Option<PathBuf>,
        /// Where to write the Markdown results (`-` for none).
        #[arg(long, value_name = "FILE", default_value = "docs/results.md")]
        markdown: String,
        /// Only these experiments (comma-separated: table2 ... table7, and `figures` for the POMDP-DC
        /// learning curves of Figs. 6-8, which only run when named: about 2.5 minutes more).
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
        /// MCVI trials per solve (overrides the run's default), 1 to 1,000,000.
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
        iterations: Option<u32>,
        /// MCVI samples per action per backup (overrides the run's default), 1 to 100,000.
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..=100_000))]
        particles: Option<u32>,
    },
}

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
    let Command::Reproduce { quick, json, markdown, only, seed, data, format, views, iterations, particles } =
        cli.command;
    let views = usize::from(views);
    // Open every output before the work, so that a bad place fails now and not after the run; they
    // are replaced together at the end (or the old ones stay).
    let mut markdown_out =
        if markdown == "-" { None } else { Some(pomdp_core::io::PendingFile::create(PathBuf::from(&markdown))?) };
    let mut json_out = json.as_ref().map(pomdp_core::io::PendingFile::create).transpose()?;
    let mut opts = if quick { Options::quick() } else { Options::full() };
    if let Some(s) = seed {
        opts.seed = s;
    }
    if let Some(k) = iterations {
        opts.solve.iterations = k as usize;
        opts.toy_solve.iterations = k as usize;
    }
    if let Some(n) = particles {
        opts.solve.particles = n as usize;
        opts.toy_solve.particles = n as usize;
    }
    let started = Instant::now();
    let progress = |what: &str| {
        eprintln!("[{:>6.1}s] {what}", started.elapsed().as_secs_f64());
        let _ = std::io::stderr().flush();
    };
    let mut rows: Vec<Row> = Vec::new();
    let mut files: Vec<(String, String)> = Vec::new();
    if let Some(dir) = data {
        let raw = match format.ok_or("--data needs --format")? {
            Format::Mstar => {
                let chips = datasets::mstar::load_dir(&dir)?;
                datasets::mstar::dataset(&chips, views, &datasets::mstar::ChipFeatures::default())?
            }
            Format::Coil => {
                datasets::coil::load_dir(&dir, &datasets::coil::CoilConfig { n_views: views, ..Default::default() })?
            }
            Format::Csv => datasets::table::load(&dir, None)?,
        };
        progress(&format!(
            "loaded {}: {} samples, {} classes, {} views",
            dir.display(),
            raw.len(),
            raw.n_classes(),
            raw.n_views()
        ));
        rows.extend(experiments::vehicle_rows(&raw, "user-data", 0.3, &opts, &progress)?);
    } else {
        for e in experiments::select(&only)? {
            let out = (e.run)(&opts, &progress)?;
            rows.extend(out.rows);
            files.extend(out.files);
        }
    }
    let figures_dir = if markdown == "-" {
        None
    } else {
        Some(
            PathBuf::from(&markdown)
                .parent()
                .filter(|p| !p.as_os_str().is_empty())
                .unwrap_or(std::path::Path::new("."))
                .join("figures"),
        )
    };
    let text = report::markdown(&rows);
    println!("{text}");
    progress("done");
    let mut outputs = Vec::new();
    let markdown_out_wanted = markdown_out.is_some();
    if let Some(mut out) = markdown_out.take() {
        let header = format!(
            "# Results\n\nWritten by `cargo run --release -- reproduce{}` ({} test instances per scene; MCVI {} trials of {} particles, {} trials of {} particles for Table 5; seed {}). See `docs/reproducing.md` for the paper's numbers beside these, and `docs/figures/` for the charts.\n",
            if quick { " --quick" } else { "" },
            opts.test_instances,
            opts.solve.iterations,
            opts.solve.particles,
            opts.toy_solve.iterations,
            opts.toy_solve.particles,
            opts.seed
        );
        out.write_all((header + &text).as_bytes())?;
        outputs.push(out);
    }
    if markdown_out_wanted || !files.is_empty() {
        let dir = figures_dir.unwrap_or_else(|| PathBuf::from("figures"));
        std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let charts = if markdown_out_wanted { report::accuracy_charts(&rows, &dir) } else { Vec::new() };
        for (path, text) in charts.into_iter().chain(files.into_iter().map(|(name, text)| (dir.join(name), text))) {
            let mut file = pomdp_core::io::PendingFile::create(&path)?;
            file.write_all(text.as_bytes())?;
            outputs.push(file);
        }
    }
    if let Some(mut out) = json_out.take() {
        out.write_all(serde_json::to_string_pretty(&rows)?.as_bytes())?;
        outputs.push(out);
    }
    let names: Vec<String> = outputs.iter().map(|o| o.target().display().to_string()).collect();
    pomdp_core::io::commit_all(outputs)?;
    for n in names {
        eprintln!("wrote {n}");
    }
    Ok(())
}
