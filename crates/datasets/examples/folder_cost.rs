//! Time and memory of loading an image folder and fitting the paper's feature pipeline on it.
//!
//! ```text
//! folder_cost write DIR [OBJECTS POSES SIDE [mstar]]  # a COIL-style (or MSTAR) folder, default 20 x 72 of 128 x 128
//! folder_cost measure DIR [MAX_SIDE|full]             # load (working size MAX_SIDE, default 32), split, fit
//! folder_cost measure-mstar DIR [stream|all]          # chip by chip (load_dataset) or all chips first (load_dir)
//! ```
//! Peak memory: run under `/usr/bin/time -v` and read "Maximum resident set size".

use std::time::Instant;

use datasets::coil::{CoilParams, load_dir};
use datasets::features::{Pipeline, PipelineParams};
use datasets::fixtures::{FolderSpec, Format, write_folder};
use rand::SeedableRng;
use rand::rngs::StdRng;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg = |i: usize| args.get(i).map(String::as_str);
    let usage = "usage: folder_cost write DIR [OBJECTS POSES SIDE [mstar]] | measure DIR [MAX_SIDE|full] | measure-mstar DIR [stream|all]";
    match (arg(0), arg(1)) {
        (Some("write"), Some(dir)) => {
            let num = |i: usize, d: usize| arg(i).map_or(Ok(d), str::parse);
            let spec =
                FolderSpec { n_objects: num(2, 20)?, poses: num(3, 72)?, side: num(4, 128)?, ..Default::default() };
            let t = Instant::now();
            let format = if arg(5) == Some("mstar") { Format::Mstar } else { Format::Coil };
            write_folder(dir.as_ref(), format, &spec, &mut StdRng::seed_from_u64(0))?;
            println!(
                "wrote {} images of {s} x {s} to {dir} in {:.1} s",
                spec.n_objects * spec.poses,
                t.elapsed().as_secs_f64(),
                s = spec.side
            );
        }
        (Some("measure"), Some(dir)) => {
            let max_side = match arg(2) {
                None => Some(datasets::coil::DEFAULT_MAX_SIDE),
                Some("full") => None,
                Some(n) => Some(n.parse()?),
            };
            let t = Instant::now();
            let d = load_dir(dir, &CoilParams::new().max_side(max_side).check()?)?;
            let load_s = t.elapsed().as_secs_f64();
            println!("loaded {} samples of {} features in {load_s:.2} s", d.len(), d.sensors()[0].dim);
            let mut rng = StdRng::seed_from_u64(1);
            let split = d.stratified_split(0.3, 2, &mut rng)?;
            let t = Instant::now();
            let pipeline = Pipeline::fit(&d, &split.train, &PipelineParams::paper_vehicles().check()?)?;
            let reduced = pipeline.reduce_dataset(&d)?;
            let fit_s = t.elapsed().as_secs_f64();
            println!(
                "max_side {max_side:?}: load {load_s:.2} s, PCA-20 fit + reduce {fit_s:.2} s, {} features after",
                reduced.sensors()[0].dim
            );
        }
        (Some("measure-mstar"), Some(dir)) => {
            let t = Instant::now();
            let features = datasets::mstar::ChipFeatures::default();
            let d = if arg(2) == Some("all") {
                datasets::mstar::dataset(&datasets::mstar::load_dir(dir)?, 12, &features)?
            } else {
                datasets::mstar::load_dataset(dir, 12, &features)?
            };
            println!("{} chips to {} features in {:.2} s", d.len(), d.sensors()[0].dim, t.elapsed().as_secs_f64());
        }
        _ => return Err(usage.into()),
    }
    Ok(())
}
