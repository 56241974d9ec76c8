//! `passim view DIR`: an interactive 3-D replay of a study's runs, as one self-contained
//! HTML page that opens offline (three.js and every trajectory embedded).
//!
//! The directory describes itself: `scenario.toml` gives the robot (the paper's models,
//! or a URDF robot), the reference and the payloads; `summary.json` each run's
//! controller and status; `RUN.csv` the states ([`input`]). The page is built from that
//! description by [`passim_view`] (the same page `Result.view` writes in Python).
//! `docs/view.md` describes the page.

mod input;

use std::fs;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Result;
use passim_view::ViewError;
use serde_json::Value;

use crate::usage;
use passim_report::manifest::MANIFEST;
use passim_report::output;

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
    passim_view::check_fps(args.fps.into()).map_err(|e| usage(format!("--fps: {e}")))?;
    let start = Instant::now();
    let study = input::Study::read(&args.dir, args.urdf.as_deref())?;
    let runs = study.select(&args.runs)?;
    let out = match &args.out {
        Some(p) => p.clone(),
        None => args.dir.join(passim_view::DEFAULT_NAME),
    };
    passim_report::paths::check_out_file(&out, "html", args.force)?;
    let model = study.model();
    let robot = passim_view::Robot::new(&model, &args.mesh_paths).map_err(|e| view_error(&args.dir, e))?;
    let tracks = runs
        .iter()
        .map(|r| input::read_run(&args.dir, r, &robot.columns()))
        .collect::<Result<Vec<_>>>()?;
    let origin = args.dir.display().to_string();
    let page =
        passim_view::page(&model, &robot, &runs, &tracks, args.fps, &origin).map_err(|e| view_error(&args.dir, e))?;
    output::write_atomic(&out, page.html.as_bytes())?;
    let listed = record_in_manifest(&args.dir, &out)?;
    eprintln!(
        "passim: wrote {}: {} run(s), {} frames at {:.0} frames/s, {} bodies, {}; {} KiB in {:.2} s{}",
        out.display(),
        runs.len(),
        page.frames,
        1.0 / page.interval,
        robot.bodies.len(),
        robot.summary(),
        page.html.len().div_ceil(1024),
        start.elapsed().as_secs_f64(),
        if listed {
            ""
        } else {
            " (not in DIR: not listed in its manifest)"
        }
    );
    Ok(())
}

/// A usage error (exit code 2) of the page's: the frames' errors name the directory.
fn view_error(dir: &Path, e: ViewError) -> anyhow::Error {
    match e {
        ViewError::NoRows | ViewError::TooManyFrames { .. } => usage(format!("{}: {e}", dir.display())),
        e => usage(e.to_string()),
    }
}

/// Lists `out` in the manifest of `dir` when it is a file of `dir` and `dir` has a
/// manifest of passim's, so that a later `--force` over the directory removes it with the
/// rest of the output. Whether it was listed.
pub fn record_in_manifest(dir: &Path, out: &Path) -> Result<bool> {
    let in_dir = match (fs::canonicalize(dir), out.parent().map(fs::canonicalize)) {
        (Ok(d), Some(Ok(p))) => d == p,
        _ => false,
    };
    let Some(name) = out.file_name().and_then(|n| n.to_str()) else {
        return Ok(false);
    };
    let path = dir.join(MANIFEST);
    let Ok(text) = fs::read_to_string(&path) else {
        return Ok(false);
    };
    let Ok(mut manifest) = serde_json::from_str::<Value>(&text) else {
        return Ok(false);
    };
    if !in_dir || manifest.get("written_by").and_then(Value::as_str) != Some("passim") {
        return Ok(false);
    }
    let Some(files) = manifest.get_mut("files").and_then(Value::as_array_mut) else {
        return Ok(false);
    };
    if !files.iter().any(|f| f.as_str() == Some(name)) {
        files.push(Value::String(name.to_string()));
        files.sort_by(|a, b| a.as_str().cmp(&b.as_str()));
        let mut text = serde_json::to_string_pretty(&manifest)?;
        text.push('\n');
        output::write_atomic(&path, text.as_bytes())?;
    }
    Ok(true)
}
