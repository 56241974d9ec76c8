//! `passim view DIR`: an interactive 3-D replay of a study's runs, as one self-contained
//! HTML page that opens offline (three.js and every trajectory embedded).
//!
//! The directory describes itself: `scenario.toml` gives the robot (the paper's models,
//! or a URDF robot), the reference and the payloads; `summary.json` each run's
//! controller and status; `RUN.csv` the states. The world pose of every body at every
//! frame is computed here (forward kinematics of the library), so the page only places
//! shapes. `docs/view.md` describes the page.

mod frames;
mod input;
mod meshes;
mod page;
mod paper;
mod scene;
mod tree;

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Result;

use crate::{output, usage};

/// Allowed display rates (frames per second).
pub const FPS_RANGE: std::ops::RangeInclusive<u32> = 1..=120;

/// Arguments of `passim view`.
#[derive(clap::Args)]
pub struct ViewArgs {
    /// The study's output directory (written by `passim run` or `passim paper`).
    pub dir: PathBuf,
    /// A run to show (a `[[run]]` name with its CSV in DIR); repeatable [default: every run with a CSV].
    #[arg(long = "run", value_name = "NAME")]
    pub runs: Vec<String>,
    /// Output file, ending in .html [default: DIR/view.html, listed in DIR's manifest].
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Overwrite an existing output file.
    #[arg(long)]
    pub force: bool,
    /// Frames per second embedded, 1 to 120 (never more than the CSV's rows).
    #[arg(long, value_name = "N", default_value_t = 60)]
    pub fps: u32,
    /// A folder that holds the URDF's `package://` packages (or is one); repeatable.
    #[arg(long = "mesh-path", value_name = "DIR")]
    pub mesh_paths: Vec<PathBuf>,
    /// The URDF file of a URDF study [default: the scenario's `[model] urdf`, looked up
    /// from DIR and each of its parent folders].
    #[arg(long, value_name = "FILE")]
    pub urdf: Option<PathBuf>,
}

/// Runs `passim view`.
pub fn run_view(args: &ViewArgs) -> Result<()> {
    if !FPS_RANGE.contains(&args.fps) {
        return Err(usage(format!(
            "--fps: expected a whole number from 1 to 120, got {}",
            args.fps
        )));
    }
    let start = Instant::now();
    let study = input::Study::read(&args.dir, args.urdf.as_deref())?;
    let runs = study.select(&args.runs)?;
    let out = match &args.out {
        Some(p) => p.clone(),
        None => args.dir.join(page::DEFAULT_NAME),
    };
    crate::paths::check_out_file(&out, "html", args.force)?;
    let robot = scene::Robot::new(&study, &args.mesh_paths)?;
    let tracks = runs
        .iter()
        .map(|r| input::read_run(&args.dir, r, &robot.columns()))
        .collect::<Result<Vec<_>>>()?;
    let plan = frames::Plan::new(&tracks, args.fps).map_err(|e| usage(format!("{}: {e}", args.dir.display())))?;
    let data = scene::Replay::new(&study, &robot, &runs, &tracks, &plan);
    let html = page::html(&data);
    output::write_atomic(&out, html.as_bytes())?;
    let listed = page::record_in_manifest(&args.dir, &out)?;
    eprintln!(
        "passim: wrote {}: {} run(s), {} frames at {:.0} frames/s, {} bodies, {}; {} KiB in {:.2} s{}",
        out.display(),
        runs.len(),
        plan.times.len(),
        1.0 / plan.interval,
        robot.bodies.len(),
        robot.summary(),
        html.len().div_ceil(1024),
        start.elapsed().as_secs_f64(),
        if listed {
            ""
        } else {
            " (not in DIR: not listed in its manifest)"
        }
    );
    Ok(())
}
