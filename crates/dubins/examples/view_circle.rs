//! The paper's Fig. 4b for scene S1: the view circle, its 12 views, their acquisition segments
//! and the Dubins trajectory through a route of views, written as an SVG; then a table of the
//! move costs between views (the distance budget of Table 1 is spent on them).
//!
//! ```text
//! cargo run -p dubins --example view_circle [-- OUTPUT.svg]
//! ```
//!
//! Without an argument the figure goes to a fresh file next to the example's binary (under the
//! target directory); an existing file is never overwritten unless you name it. Everything is
//! deterministic: the route is fixed, nothing is random.

use std::fs::OpenOptions;
use std::io::Write;
use std::path::PathBuf;

use dubins::{Scene, ScenePreset, SvgParams, render_svg};

/// The route drawn: from view 0 to two other views, as in Fig. 4b.
const ROUTE: [usize; 3] = [0, 3, 7];
const VIEWS: usize = 12;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let scene = Scene::preset(ScenePreset::S1, VIEWS)?;
    let svg = render_svg(&scene, &ROUTE, &SvgParams::new().check()?)?;

    let path = match std::env::args_os().nth(1) {
        Some(named) => {
            // The user named it: overwrite allowed.
            let path = PathBuf::from(named);
            std::fs::write(&path, &svg)?;
            path
        }
        None => write_fresh(&svg)?,
    };
    println!("wrote {}", path.display());

    let trip = scene.trajectory(&ROUTE)?;
    println!(
        "route {:?}: {:.1} flown of the {:.0} budget ({} legs)",
        ROUTE,
        trip.length(),
        scene.distance_budget(),
        trip.legs().len()
    );

    let m = scene.distance_matrix()?;
    println!();
    println!(
        "S1 move costs (target range {}, straight {}, turning radius {}): row = from, column = to,",
        scene.target_range(),
        scene.straight_length(),
        scene.turning_radius()
    );
    println!("end of the from-view's acquisition segment to the end of the to-view's");
    print!("{:>5}", "");
    for j in 0..VIEWS {
        print!("{j:>7}");
    }
    println!();
    for i in 0..VIEWS {
        print!("{i:>5}");
        for &c in m.row(i)? {
            print!("{c:>7.0}");
        }
        println!();
    }
    Ok(())
}

/// Writes `svg` to `view_circle_S1.svg` beside the executable, or `view_circle_S1-N.svg` for the
/// first N that does not exist yet; `create_new` makes the no-overwrite check atomic.
fn write_fresh(svg: &str) -> std::io::Result<PathBuf> {
    let exe = std::env::current_exe()?;
    let dir = exe.parent().map_or_else(|| PathBuf::from("."), PathBuf::from);
    for n in 0u32.. {
        let name = if n == 0 { "view_circle_S1.svg".to_string() } else { format!("view_circle_S1-{n}.svg") };
        let path = dir.join(name);
        match OpenOptions::new().write(true).create_new(true).open(&path) {
            Ok(mut f) => {
                f.write_all(svg.as_bytes())?;
                return Ok(path);
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
            Err(e) => return Err(e),
        }
    }
    Err(std::io::Error::other("no free file name"))
}
