//! `passim`: the command-line tool of the passim library.

mod check;
mod dynamics;
mod init;
mod kinematics;
mod sweep;
mod view;

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Result;
use clap::{Parser, Subcommand};
use passim::Scenario;

use passim_report::figure_study::FigureRun;
use passim_report::{Progress, Study, WriteOptions, PAPER_SCENARIO};

/// A usage or input error: printed as one line, exit code 2.
#[derive(Debug)]
pub struct UsageError(pub String);

/// A usage error (exit code 2) with `msg` as its one line.
pub(crate) fn usage(msg: String) -> anyhow::Error {
    UsageError(msg).into()
}

impl std::fmt::Display for UsageError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for UsageError {}

#[derive(Parser)]
#[command(
    name = "passim",
    version,
    about = "Model, simulate and control nonholonomic mobile manipulators",
    after_help = "Exit codes: 0 success; 2 bad input (one `error:` line, nothing written); 3 `run` or `paper`: \
at least one run diverged (all files written); 1 `check`: the URDF file has errors. `sweep` exits 0 when samples diverge: there divergence is data."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// What `--help` says about exit codes (docs/paper-study.md, README).
const EXIT_CODES: &str = "Exit codes: 0 every run completed; 2 bad input (arguments, scenario file, output \
directory: one `error:` line, nothing written); 3 at least one run diverged (all files are written, and its \
status in summary.json and report.md names the rate or tracking error that crossed simulation.divergence_bound, \
or the fault).";

#[derive(clap::Args)]
struct StudyOptions {
    /// Overwrite the files of an existing output directory.
    #[arg(long)]
    force: bool,
    /// Worker threads for the runs (default: all cores).
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
    /// Skip the figures.
    #[arg(long)]
    no_plots: bool,
}

#[derive(Subcommand)]
enum Command {
    /// Print M, C, G, S, D, F, N and v̇ at one state as JSON (with --urdf: coordinates, D, F, N, h, v̇).
    Dynamics {
        /// Model: paper or rigid.
        #[arg(long, default_value = "paper", conflicts_with = "urdf")]
        model: String,
        /// Generalized coordinates x,y,θ,θ1,θ2 (with --urdf: x,y,θ, then η in the order of `coordinates`).
        #[arg(long, allow_hyphen_values = true)]
        q: String,
        /// Reduced rates ωr,ωl,ω1,ω2 (with --urdf: one per entry of η).
        #[arg(long, allow_hyphen_values = true)]
        v: String,
        /// Torques τr,τl,τ1,τ2 (with --urdf: one per entry of η; zero if omitted).
        #[arg(long, allow_hyphen_values = true)]
        tau: Option<String>,
        /// A parameter NAME=VALUE (m_p, m_1, m_2, I_p, I_1, I_2, I_2a, r, D, l1, l2, g); repeatable.
        #[arg(
            long = "param",
            value_name = "NAME=VALUE",
            allow_hyphen_values = true,
            conflicts_with = "urdf"
        )]
        params: Vec<String>,
        /// A differential-drive mobile manipulator's URDF file instead of --model (docs/model.md, URDF robots).
        #[arg(long, value_name = "FILE")]
        urdf: Option<PathBuf>,
        /// With --urdf: the right and left wheel joints (default: the only two continuous joints on the root).
        #[arg(long, value_name = "RIGHT,LEFT", requires = "urdf")]
        wheels: Option<String>,
        /// With --urdf: the wheel radius in m (default: the wheel centres' height above the root frame).
        #[arg(long, value_name = "R", requires = "urdf", allow_hyphen_values = true)]
        wheel_radius: Option<f64>,
    },
    /// Print one frame's position, rotation, reduced Jacobian and bias J̇η̇ at one state as JSON (docs/task-space.md).
    Kinematics {
        /// Model: paper or rigid.
        #[arg(long, default_value = "paper", conflicts_with = "urdf")]
        model: String,
        /// The frame: a link of the URDF, or base, link1, link2, end_effector of --model.
        #[arg(long, default_value = kinematics::DEFAULT_FRAME)]
        frame: String,
        /// Generalized coordinates x,y,θ,θ1,θ2 (with --urdf: x,y,θ, then η in the order of `coordinates`).
        #[arg(long, allow_hyphen_values = true)]
        q: String,
        /// Reduced rates ωr,ωl,ω1,ω2 (with --urdf: one per entry of η).
        #[arg(long, allow_hyphen_values = true)]
        v: String,
        /// A parameter NAME=VALUE (r, D, l1, l2 place the frames; the others are checked but unused); repeatable.
        #[arg(
            long = "param",
            value_name = "NAME=VALUE",
            allow_hyphen_values = true,
            conflicts_with = "urdf"
        )]
        params: Vec<String>,
        /// A differential-drive mobile manipulator's URDF file instead of --model (docs/model.md, URDF robots).
        #[arg(long, value_name = "FILE")]
        urdf: Option<PathBuf>,
        /// With --urdf: the right and left wheel joints (default: the only two continuous joints on the root).
        #[arg(long, value_name = "RIGHT,LEFT", requires = "urdf")]
        wheels: Option<String>,
        /// With --urdf: the wheel radius in m (default: the wheel centres' height above the root frame).
        #[arg(long, value_name = "R", requires = "urdf", allow_hyphen_values = true)]
        wheel_radius: Option<f64>,
    },
    /// Run the study of a scenario file (the paper's robot, or a URDF robot with `[model] urdf = "…"`).
    #[command(after_help = EXIT_CODES)]
    Run {
        /// The scenario (TOML).
        scenario: PathBuf,
        /// Output directory (created; must be empty or absent unless --force).
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        #[command(flatten)]
        options: StudyOptions,
    },
    /// Run the paper's study (the built-in scenarios/paper.toml).
    #[command(
        after_help = EXIT_CODES,
        override_usage = "passim paper --out <DIR> [OPTIONS]\n       passim paper --print-scenario"
    )]
    Paper {
        /// Output directory, required unless --print-scenario (created; must be empty or absent unless --force).
        #[arg(long, value_name = "DIR", required_unless_present = "print_scenario")]
        out: Option<PathBuf>,
        #[command(flatten)]
        options: StudyOptions,
        /// Print the built-in scenario and exit (its format: docs/scenario.md).
        #[arg(long, conflicts_with_all = ["out"])]
        print_scenario: bool,
    },
    /// Monte-Carlo robustness study: every sample of a sweep file with every run (docs/sweeps.md).
    #[command(
        after_help = "Exit codes: 0 the sweep ran (diverged samples are data: rows with status \
`diverged` in samples.csv, failures in the success rate); 2 bad input (one `error:` line, nothing written)."
    )]
    Sweep(sweep::SweepArgs),
    /// Merge the output directories of the shards of one sweep.
    Merge(sweep::MergeArgs),
    /// Write a commented starter scenario for a differential-drive URDF robot, ready for `passim run`.
    #[command(
        after_help = "Exit codes: 0 written; 2 bad input (unreadable URDF, wheels not found, an existing file \
without --force: one `error:` line, nothing written)."
    )]
    Init(init::InitArgs),
    /// List every problem of a URDF file for passim, one per line; --repair writes a copy with its bad inertias repaired (docs/urdf-check.md).
    #[command(
        after_help = "Exit codes: 0 no errors (warnings allowed); 1 errors found (with --repair: in the repaired \
copy); 2 the file cannot be read as a URDF (not XML, xacro, unparsable) or a bad argument (one `error:` line)."
    )]
    Check(check::CheckArgs),
    /// Write an animated GIF of one run of a study: top view of the base's path and a 3-D view of the robot.
    Animate(AnimateArgs),
    /// Write an interactive 3-D replay of a study's runs: one HTML page that opens offline (docs/view.md).
    View(view::ViewArgs),
}

/// Arguments of `passim animate`.
#[derive(clap::Args)]
struct AnimateArgs {
    /// The study's output directory (written by `passim run` or `passim paper`).
    dir: PathBuf,
    /// The run to animate: a `[[run]]` name of the study; its states are DIR/RUN.csv.
    run: String,
    /// Output file, ending in .gif [default: DIR/RUN.gif].
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Frames per second, 1 to 50; frames are sampled at the GIF's frame interval of
    /// round(100/N) hundredths of a second, so the animation plays in real time.
    #[arg(long, value_name = "N", default_value_t = 10)]
    fps: u32,
    /// Overwrite an existing output file.
    #[arg(long)]
    force: bool,
    /// The study's scenario file, for a directory without scenario.toml [default: DIR/scenario.toml].
    #[arg(long, value_name = "FILE")]
    scenario: Option<PathBuf>,
}

/// `passim animate`: the GIF of [`passim_report::animate::write_animation`], and a line on stderr.
fn run_animate(args: &AnimateArgs) -> Result<()> {
    let options = passim_report::animate::AnimateOptions {
        out: args.out.clone(),
        fps: args.fps,
        force: args.force,
        scenario: args.scenario.clone(),
    };
    let a = passim_report::animate::write_animation(&args.dir, &args.run, &options)?;
    eprintln!(
        "passim: wrote {}: {} frames, {}×{} px, {} ms per frame{}, {} KiB",
        a.path.display(),
        a.frames,
        a.size.0,
        a.size.1,
        a.frame_ms,
        if a.speed > 1 {
            format!(" (played {}× faster than real time)", a.speed)
        } else {
            String::new()
        },
        a.bytes.div_ceil(1024)
    );
    Ok(())
}

/// One line for an argument error of clap: its first line, with the names of the
/// missing arguments when that is the error (clap lists them on the following lines).
fn clap_error_line(e: &clap::Error) -> String {
    use clap::error::{ContextKind, ContextValue, ErrorKind};
    if e.kind() == ErrorKind::MissingRequiredArgument {
        let names = match e.get(ContextKind::InvalidArg) {
            Some(ContextValue::Strings(names)) => names.clone(),
            Some(ContextValue::String(name)) => vec![name.clone()],
            _ => Vec::new(),
        };
        if !names.is_empty() {
            return format!("error: missing required argument(s): {} (see --help)", names.join(", "));
        }
    }
    let text = e.to_string();
    let first = text.lines().next().unwrap_or("error: invalid arguments");
    format!("{first} (see --help)")
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            if !e.use_stderr() {
                // --help, --version: the full text on stdout.
                let _ = e.print();
                return ExitCode::SUCCESS;
            }
            // One line, like every other error of the tool; the usage is one --help away.
            eprintln!("{}", clap_error_line(&e));
            return ExitCode::from(2);
        }
    };
    match dispatch(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {}", one_line(&e));
            ExitCode::from(2)
        }
    }
}

fn one_line(e: &anyhow::Error) -> String {
    let mut s = e.to_string();
    for cause in e.chain().skip(1) {
        s.push_str(": ");
        s.push_str(&cause.to_string());
    }
    s.replace('\n', " ")
}

/// Exit code of `run` and `paper` when at least one run diverged (all files written).
pub const EXIT_DIVERGED: u8 = 3;

fn dispatch(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        Command::Dynamics {
            model,
            q,
            v,
            tau,
            params,
            urdf,
            wheels,
            wheel_radius,
        } => {
            let value = match urdf {
                Some(file) => {
                    dynamics::urdf_dynamics_json(&file, &q, &v, tau.as_deref(), wheels.as_deref(), wheel_radius)?
                }
                None => dynamics::dynamics_json(&model, &q, &v, tau.as_deref(), &params)?,
            };
            println!("{}", serde_json::to_string_pretty(&value)?);
            Ok(ExitCode::SUCCESS)
        }
        Command::Kinematics {
            model,
            frame,
            q,
            v,
            params,
            urdf,
            wheels,
            wheel_radius,
        } => {
            let value = kinematics::kinematics_json(&kinematics::KinematicsArgs {
                model: &model,
                urdf: urdf.as_deref(),
                frame: &frame,
                q: &q,
                v: &v,
                params: &params,
                wheels: wheels.as_deref(),
                wheel_radius,
            })?;
            println!("{}", serde_json::to_string_pretty(&value)?);
            Ok(ExitCode::SUCCESS)
        }
        Command::Run { scenario, out, options } => {
            let text = fs::read_to_string(&scenario)
                .map_err(|e| UsageError(format!("{}: cannot read: {e}", scenario.display())))?;
            if passim::UrdfScenario::is_urdf_scenario(&text) {
                let dir = scenario.parent().unwrap_or(Path::new("."));
                let sc = passim::UrdfScenario::from_toml(&text, &scenario.display().to_string(), dir)
                    .map_err(|e| UsageError(e.to_string()))?;
                let warnings = sc.warnings.clone();
                return run_study(&sc, &text, dir, &out, &options, &warnings);
            }
            let sc = Scenario::from_toml(&text, &scenario.display().to_string()).map_err(|e| {
                UsageError(
                    passim_report::filekind::wrong_kind(&scenario, &text, passim_report::filekind::FileKind::Scenario)
                        .unwrap_or_else(|| e.to_string()),
                )
            })?;
            let warnings = sc.warnings(&scenario.display().to_string());
            let dir = scenario.parent().unwrap_or(Path::new("."));
            run_study(&sc, &text, dir, &out, &options, &warnings)
        }
        Command::Paper {
            out,
            options,
            print_scenario,
        } => {
            if print_scenario {
                print!("{PAPER_SCENARIO}");
                return Ok(ExitCode::SUCCESS);
            }
            let sc = Scenario::from_toml(PAPER_SCENARIO, "built-in scenarios/paper.toml")
                .map_err(|e| UsageError(e.to_string()))?;
            // clap requires --out without --print-scenario.
            let Some(out) = out else {
                return Err(UsageError("missing required argument(s): --out <DIR> (see --help)".into()).into());
            };
            let warnings = sc.warnings("built-in scenarios/paper.toml");
            run_study(&sc, PAPER_SCENARIO, Path::new("."), &out, &options, &warnings)
        }
        // In a sweep, divergence is data: diverged samples do not change the exit code.
        Command::Sweep(args) => sweep::run_sweep(&args).map(|()| ExitCode::SUCCESS),
        Command::Merge(args) => sweep::run_merge(&args).map(|()| ExitCode::SUCCESS),
        Command::Animate(args) => run_animate(&args).map(|()| ExitCode::SUCCESS),
        Command::Init(args) => init::run_init(&args).map(|()| ExitCode::SUCCESS),
        Command::View(args) => view::run_view(&args).map(|()| ExitCode::SUCCESS),
        Command::Check(args) => check::run_check(&args),
    }
}

/// Runs the study `sc` of either robot kind (parsed from `source`, in directory `dir`),
/// writes its files to `out` ([`passim_report::write_study`]) and prints its progress on
/// stderr and its RMS table on stdout. Exit code 0 when every run completed,
/// [`EXIT_DIVERGED`] when one diverged.
fn run_study<S: Study>(
    sc: &S,
    source: &str,
    dir: &Path,
    out: &Path,
    args: &StudyOptions,
    warnings: &[String],
) -> Result<ExitCode> {
    let options = WriteOptions {
        force: args.force,
        threads: args.threads,
        plots: !args.no_plots,
    };
    let n = sc.run_count();
    let progress = |p: Progress<'_>| match p {
        Progress::Started => {
            let (kind, model) = sc.model();
            eprintln!(
                "passim: scenario `{}`: {}, {kind} {model} ({} coordinates)",
                sc.name(),
                passim_report::output::plural(n, "run"),
                sc.coordinates()
            );
            for w in warnings {
                eprintln!("warning: {w}");
            }
        }
        Progress::RunDone { done, of, name, status } => {
            // One write: stderr is unbuffered, and `eprintln!` writes each piece.
            let line = format!("  [{done}/{of}] {name}: {status}\n");
            let _ = std::io::stderr().write_all(line.as_bytes());
        }
        Progress::RunWarning(w) => eprintln!("warning: {w}"),
        _ => {}
    };
    // Every error of the study is exit code 2 with its one line (see `main`).
    let written = passim_report::write_study(sc, source, dir, out, &options, warnings, &progress)?;
    eprintln!(
        "passim: simulated in {:.2} s, total {:.2} s; wrote {} CSV, summary.json, {}, report.md and {} to {}",
        written.simulation_time.as_secs_f64(),
        written.total_time.as_secs_f64(),
        written.results.len(),
        written.copies.join(", "),
        passim_report::output::plural(written.figures.len(), "figure"),
        out.display()
    );
    let mut stdout = std::io::stdout().lock();
    stdout.write_all(written.table.as_bytes())?;
    stdout.flush()?;
    Ok(study_exit_code(
        written.results.iter().map(|r| (r.name(), &r.outcome().status)),
    ))
}

/// The exit code of a study from each run's name and status: success when every run
/// completed, else [`EXIT_DIVERGED`], with the diverged runs named on stderr.
pub fn study_exit_code<'a>(runs: impl ExactSizeIterator<Item = (&'a str, &'a passim::Status)>) -> ExitCode {
    let total = runs.len();
    let diverged: Vec<&str> = runs
        .filter(|(_, status)| **status != passim::Status::Completed)
        .map(|(name, _)| name)
        .collect();
    if diverged.is_empty() {
        return ExitCode::SUCCESS;
    }
    eprintln!(
        "passim: {} of {total} runs diverged ({}); exit code {EXIT_DIVERGED}",
        diverged.len(),
        diverged.join(", ")
    );
    ExitCode::from(EXIT_DIVERGED)
}
