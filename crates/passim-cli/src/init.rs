//! `passim init`: a commented starter scenario for a differential-drive URDF robot
//! ([`passim::study::starter_scenario`]; docs/scenario.md, "Starter scenarios: passim init").

use std::path::{Path, PathBuf};

use anyhow::Result;
use passim::study::StarterOptions;

use crate::usage;
use passim_report::output;

/// The arguments of `passim init`.
#[derive(clap::Args)]
pub struct InitArgs {
    /// The robot: a differential-drive mobile manipulator's URDF file (docs/model.md, URDF robots).
    #[arg(long, value_name = "FILE")]
    urdf: PathBuf,
    /// The scenario file to write (refused if it exists, unless --force).
    #[arg(long, value_name = "SCENARIO.toml")]
    out: PathBuf,
    /// The right and left wheel joints (default: the only two continuous joints on the root).
    #[arg(long, value_name = "RIGHT,LEFT")]
    wheels: Option<String>,
    /// The wheel radius in m (default: the wheel centres' height above the root frame).
    #[arg(long, value_name = "R", allow_hyphen_values = true)]
    wheel_radius: Option<f64>,
    /// The study's horizon in s, from 1 to 1e5 (default 30); the payload comes at a third of it.
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
    horizon: Option<f64>,
    /// Overwrite an existing file.
    #[arg(long)]
    force: bool,
}

fn parse_wheels(text: &str) -> Result<[String; 2]> {
    match text.split(',').map(str::trim).collect::<Vec<_>>().as_slice() {
        [right, left] if !right.is_empty() && !left.is_empty() => Ok([right.to_string(), left.to_string()]),
        _ => Err(usage(format!(
            "--wheels: expected two joint names RIGHT,LEFT, got {text:?}"
        ))),
    }
}

/// Writes the starter scenario of `args.urdf` to `args.out`.
pub fn run_init(args: &InitArgs) -> Result<()> {
    let out = &args.out;
    if out.is_dir() {
        return Err(usage(format!("--out {}: is a directory", out.display())));
    }
    if out.exists() && !args.force {
        return Err(usage(format!(
            "--out {}: file exists; pass --force to overwrite it",
            out.display()
        )));
    }
    let mut options = StarterOptions {
        wheels: args.wheels.as_deref().map(parse_wheels).transpose()?,
        wheel_radius: args.wheel_radius,
        ..StarterOptions::default()
    };
    if let Some(h) = args.horizon {
        options.horizon = h;
    }
    let dir = match out.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        return Err(usage(format!(
            "--out {}: the directory {} does not exist",
            out.display(),
            dir.display()
        )));
    }
    let text = passim::study::starter_scenario(&args.urdf, dir, &options).map_err(|e| match e {
        passim::study::StarterError::Option { .. } => usage(format!("--{e}")),
        _ => usage(format!("--urdf: {e}")),
    })?;
    output::write_atomic(out, text.as_bytes()).map_err(|e| usage(format!("--out {}: {e:#}", out.display())))?;
    eprintln!(
        "passim: wrote {}: a starter scenario for {} (6 runs, {} s); run it with `passim run {} --out DIR`",
        out.display(),
        args.urdf.display(),
        options.horizon,
        out.display()
    );
    Ok(())
}
