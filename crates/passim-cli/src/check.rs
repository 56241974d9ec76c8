//! `passim check`: every problem of a URDF file for passim, one per line, and with
//! `--repair` a copy whose bad inertias are replaced by the smallest rigid ones
//! (`docs/urdf-check.md`).

use std::fs;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use passim::model::lint::{self, Finding, Severity};
use passim::model::urdf::UrdfOptions;

use crate::dynamics::parse_wheels;
use crate::{usage, UsageError};

/// Exit code of `passim check` when the file has errors (warnings alone exit 0).
pub const EXIT_FINDINGS: u8 = 1;

/// Arguments of `passim check`.
#[derive(clap::Args)]
pub struct CheckArgs {
    /// The URDF file (plain URDF: a xacro file must be expanded first).
    pub file: PathBuf,
    /// The right and left wheel joints (default: the only two continuous joints on the root).
    #[arg(long, value_name = "RIGHT,LEFT")]
    pub wheels: Option<String>,
    /// The wheel radius in m (default: the wheel centres' height above the root frame).
    #[arg(long, value_name = "R", allow_hyphen_values = true)]
    pub wheel_radius: Option<f64>,
    /// Write a copy of FILE with each bad inertia repaired to OUT (only those attribute
    /// values change), then check the copy; the exit code is the copy's.
    #[arg(long, value_name = "OUT")]
    pub repair: Option<PathBuf>,
    /// With --repair: overwrite an existing OUT.
    #[arg(long, requires = "repair")]
    pub force: bool,
}

fn counts(findings: &[Finding]) -> (usize, usize) {
    let n = |s| findings.iter().filter(|f| f.severity == s).count();
    (n(Severity::Error), n(Severity::Warning))
}

/// `FILE: N errors, M warnings`.
fn summary(file: &str, findings: &[Finding]) -> String {
    let (e, w) = counts(findings);
    format!(
        "{file}: {}, {}",
        passim_report::output::plural(e, "error"),
        passim_report::output::plural(w, "warning")
    )
}

fn numbers(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|&x| lint::number(x)).collect();
    format!("({})", parts.join(", "))
}

/// Runs `passim check`: 0 without errors, [`EXIT_FINDINGS`] with errors, a usage error
/// (exit 2) when the file or an argument cannot be read.
pub fn run_check(args: &CheckArgs) -> Result<ExitCode> {
    let wheels = args.wheels.as_deref().map(parse_wheels).transpose()?;
    if let Some(r) = args.wheel_radius.filter(|r| !(r.is_finite() && *r > 0.0)) {
        return Err(usage(format!(
            "--wheel-radius: {r} is not allowed: expected a finite radius > 0 (m)"
        )));
    }
    if let Some(out) = &args.repair {
        if out.exists() && !args.force {
            return Err(usage(format!(
                "--repair {}: file exists; pass --force to overwrite it",
                out.display()
            )));
        }
    }
    let options = UrdfOptions {
        wheels,
        wheel_radius: args.wheel_radius,
        ..UrdfOptions::default()
    };
    let file = args.file.display().to_string();
    let text = fs::read_to_string(&args.file).map_err(|e| UsageError(format!("{file}: cannot read: {e}")))?;
    let findings = lint::check(&text, &file, &options).map_err(|e| UsageError(e.to_string()))?;
    let mut report = String::new();
    for f in &findings {
        report.push_str(&format!("{file}: {f}\n"));
    }
    report.push_str(&summary(&file, &findings));
    report.push('\n');
    let mut errors = counts(&findings).0;
    if let Some(out) = &args.repair {
        let (fixed, repairs) = lint::repair(&text, &file).map_err(|e| UsageError(e.to_string()))?;
        let out_name = out.display().to_string();
        let after = lint::check(&fixed, &out_name, &options).map_err(|e| UsageError(e.to_string()))?;
        fs::write(out, fixed.as_bytes()).map_err(|e| UsageError(format!("--repair {out_name}: cannot write: {e}")))?;
        for r in &repairs {
            report.push_str(&format!(
                "{file}: line {}: repaired: link `{}` ({} kg): [ixx, ixy, ixz, iyy, iyz, izz] {} -> {}, \
                 principal moments {} -> {} kg·m²\n",
                r.line,
                r.link,
                r.mass,
                numbers(&r.before),
                numbers(&r.after),
                numbers(&r.moments_before()),
                numbers(&r.moments_after()),
            ));
        }
        for f in after.iter().filter(|f| f.severity != Severity::Info) {
            report.push_str(&format!("{out_name}: {f}\n"));
        }
        report.push_str(&format!(
            "wrote {out_name}: {} repaired; {}\n",
            passim_report::output::plural(repairs.len(), "inertia"),
            summary(&out_name, &after)
        ));
        errors = counts(&after).0;
    }
    let mut stdout = std::io::stdout().lock();
    stdout.write_all(report.as_bytes())?;
    stdout.flush()?;
    Ok(if errors == 0 {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(EXIT_FINDINGS)
    })
}
