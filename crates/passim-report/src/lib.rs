//! The outputs of a passim study, for any robot: the CSV of each run, `summary.json`,
//! `report.md`, the figures and the output directory's writer, written by one code path
//! for the paper's two models and for URDF robots ([`Study`]). The command line
//! (`passim run`, `passim paper`, `passim sweep`) and the Python package
//! (`Scenario.write`) both write their directories through [`write_study`].
//!
//! The library prints nothing: [`write_study`] reports its progress through a callback,
//! and every failure is an [`OutputError`].
//!
//! The layers, one module each: [`study`] runs a study's runs and keeps their records
//! and metrics; [`output`] formats the CSVs and `summary.json`; [`report`] writes
//! `report.md` and the table of the study's RMS errors; [`plots`] (over
//! [`figure_study`], drawn by [`render`]) and [`task_plots`] draw the figures; [`manifest`]
//! and [`staging`] write the directory, every file under a temporary name until the last
//! is done. [`sweep`] runs a sweep file's samples and writes its directory (and merges the
//! directories of its shards), its figures drawn by [`sweep_plots`].

pub mod animate;
pub mod columns;
pub mod figure_study;
pub mod filekind;
pub mod manifest;
pub mod output;
pub mod paths;
pub mod plots;
pub mod render;
pub mod report;
pub mod staging;
pub mod study;
pub mod sweep;
pub mod sweep_plots;
pub mod task_plots;

use std::fmt::Display;
use std::fs;
use std::path::Path;
use std::time::{Duration, Instant};

use figure_study::FigureRun;

pub use study::{RunResult, Study};

/// The paper's study, as `passim paper` runs it (`scenarios/paper.toml`).
pub const PAPER_SCENARIO: &str = include_str!("../../../scenarios/paper.toml");

/// The copy of the scenario a study ran, in its output directory.
pub const SCENARIO_COPY: &str = "scenario.toml";

/// Why an output could not be written.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum OutputError {
    /// Bad input: an argument, a scenario, an output directory; the message names it
    /// (the command line's exit code 2, Python's `ValueError`).
    #[error("{0}")]
    Input(String),
    /// A file that could not be created, written, encoded or drawn; the message names
    /// the file and the cause.
    #[error("{0}")]
    Failed(String),
}

/// The result of this crate's functions.
pub type Result<T, E = OutputError> = std::result::Result<T, E>;

/// Bad input with `msg` as its one line.
pub(crate) fn usage(msg: String) -> OutputError {
    OutputError::Input(msg)
}

impl From<std::io::Error> for OutputError {
    fn from(e: std::io::Error) -> Self {
        Self::Failed(e.to_string())
    }
}

impl From<csv::Error> for OutputError {
    fn from(e: csv::Error) -> Self {
        Self::Failed(e.to_string())
    }
}

impl From<serde_json::Error> for OutputError {
    fn from(e: serde_json::Error) -> Self {
        Self::Failed(e.to_string())
    }
}

/// What happened before a failure, prefixed to its message as `what: cause`.
pub(crate) trait Context<T> {
    /// `what` before the cause.
    fn context(self, what: impl Display) -> Result<T>;
    /// `what()` before the cause, made only on failure.
    fn with_context<D: Display>(self, what: impl FnOnce() -> D) -> Result<T>;
}

impl<T, E: Display> Context<T> for std::result::Result<T, E> {
    fn context(self, what: impl Display) -> Result<T> {
        self.map_err(|e| OutputError::Failed(format!("{what}: {e}")))
    }
    fn with_context<D: Display>(self, what: impl FnOnce() -> D) -> Result<T> {
        self.map_err(|e| OutputError::Failed(format!("{}: {e}", what())))
    }
}

impl<T> Context<T> for Option<T> {
    fn context(self, what: impl Display) -> Result<T> {
        self.ok_or_else(|| OutputError::Failed(what.to_string()))
    }
    fn with_context<D: Display>(self, what: impl FnOnce() -> D) -> Result<T> {
        self.ok_or_else(|| OutputError::Failed(what().to_string()))
    }
}

/// Creates `dir`, refusing a non-empty existing one unless `force`.
pub fn prepare_dir(dir: &Path, force: bool) -> Result<()> {
    if dir.exists() {
        if !dir.is_dir() {
            return Err(usage(format!("--out {}: exists and is not a directory", dir.display())));
        }
        let non_empty = fs::read_dir(dir)
            .map_err(|e| usage(format!("--out {}: cannot read: {e}", dir.display())))?
            .next()
            .is_some();
        if non_empty && !force {
            return Err(usage(format!(
                "--out {}: directory exists and is not empty; pass --force to overwrite its files",
                dir.display()
            )));
        }
    }
    fs::create_dir_all(dir).map_err(|e| usage(format!("--out {}: cannot create: {e}", dir.display())))?;
    let probe = dir.join(".passim-write-test");
    fs::write(&probe, b"").map_err(|e| usage(format!("--out {}: not writable: {e}", dir.display())))?;
    let _ = fs::remove_file(probe);
    Ok(())
}

/// The worker threads of a study or sweep: `threads` of them (`None`: one per core).
pub(crate) fn pool(threads: Option<usize>) -> Result<rayon::ThreadPool> {
    if threads == Some(0) {
        return Err(usage("--threads: expected a number >= 1, got 0".into()));
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .context("cannot start worker threads")
}

/// How [`write_study`] writes a study.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WriteOptions {
    /// Overwrite the files of an existing output directory.
    pub force: bool,
    /// Worker threads for the runs (`None`: all cores; `Some(0)` is refused).
    pub threads: Option<usize>,
    /// Draw the figures.
    pub plots: bool,
}

impl Default for WriteOptions {
    fn default() -> Self {
        Self {
            force: false,
            threads: None,
            plots: true,
        }
    }
}

/// What [`write_study`] reports while it works, in this order.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum Progress<'a> {
    /// The output directory is ready; the runs start.
    Started,
    /// Run `name` is done (the `done`-th of `of`), its status in words.
    RunDone {
        /// How many runs are done, this one included.
        done: usize,
        /// How many runs the study has.
        of: usize,
        /// The run's name.
        name: &'a str,
        /// How it ended, in words.
        status: &'a str,
    },
    /// Something valid but suspect about a run (after every run is done).
    RunWarning(&'a str),
}

/// What [`write_study`] wrote.
#[derive(Clone, Debug)]
pub struct Written<R> {
    /// Every run's result, in the scenario's order.
    pub results: Vec<R>,
    /// The copies of the study's inputs, by file name (`scenario.toml`, a URDF's copy).
    pub copies: Vec<&'static str>,
    /// The figures' file names.
    pub figures: Vec<String>,
    /// The time the runs took.
    pub simulation_time: Duration,
    /// The time everything took.
    pub total_time: Duration,
    /// The RMS errors of every run per window, as `passim run` prints them.
    pub table: String,
}

/// Runs the study `sc` of either robot kind (parsed from `source`, in directory `dir`) and
/// writes its files to `out`: its inputs' copies, one CSV per run (each formatted by the
/// worker that simulated the run and written by the directory's writer thread while the next
/// runs are simulated), `summary.json`, the figures and `report.md`. Every file appears
/// under its name once all are written (`manifest.json` last), so a failed study leaves
/// no complete-looking directory. `warnings` (the scenario's) go into `summary.json` and
/// `report.md`.
///
/// # Errors
/// [`OutputError::Input`] for a bad lane width (`PASSIM_SIMD`), thread count or output
/// directory, or an input file that cannot be read; [`OutputError::Failed`] when a file
/// cannot be written or a figure drawn.
pub fn write_study<S: Study>(
    sc: &S,
    source: &str,
    dir: &Path,
    out: &Path,
    options: &WriteOptions,
    warnings: &[String],
    progress: &(dyn Fn(Progress<'_>) + Sync),
) -> Result<Written<S::Run>> {
    let pool = pool(options.threads)?;
    let width = study::lane_width()?;
    let inputs = sc.inputs(source, dir)?;
    let mut files = manifest::OutputDir::prepare(out, options.force)?;
    let start = Instant::now();
    progress(Progress::Started);
    // The inputs as given, so that the directory describes itself (`passim animate` reads it).
    for (name, bytes) in &inputs.files {
        files.write(name, bytes)?;
    }
    let n = sc.run_count();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let csv_files = files.files();
    let results = pool.install(|| {
        let every: Vec<usize> = (0..n).collect();
        sc.simulate(width, &every, &|r| {
            let k = done.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1;
            let status = output::status_text(sc, &r.outcome().status);
            progress(Progress::RunDone {
                done: k,
                of: n,
                name: r.name(),
                status: &status,
            });
            csv_files.send(&format!("{}.csv", r.name()), sc.csv_bytes(r));
        })
    });
    drop(csv_files);
    let results = results?;
    let simulation_time = start.elapsed();
    for r in &results {
        for w in sc.run_warnings(r) {
            progress(Progress::RunWarning(&w));
        }
    }
    let mut summary = output::summary_json(sc, &results);
    summary["warnings"] = serde_json::json!(warnings);
    for (key, value) in inputs.keys {
        summary[key] = value;
    }
    let mut text = serde_json::to_string_pretty(&summary)?;
    text.push('\n');
    files.write("summary.json", text.as_bytes())?;
    let mut figures = Vec::new();
    if options.plots {
        figures = plots::draw_figures(&pool, sc, &sc.figures(), &results, &files)?;
        let task = sc.task_runs(&results);
        if let (false, Some(frame)) = (task.is_empty(), sc.task_frame()) {
            let f = task_plots::TASK_FIGURE;
            task_plots::draw_task(sc.name(), frame, sc.simulation().horizon, &task, &out.join(f))
                .with_context(|| format!("figure {f}"))?;
            files.record(f);
            figures.push(f.to_string());
        }
    }
    let mut report = report::report_markdown(sc, &results, &figures);
    report.push_str(&report::warnings_markdown(warnings));
    files.write("report.md", report.as_bytes())?;
    files.finish()?;
    let table = report::summary_table(sc, &results);
    Ok(Written {
        results,
        copies: inputs.files.iter().map(|(name, _)| *name).collect(),
        figures,
        simulation_time,
        total_time: start.elapsed(),
        table,
    })
}

/// Draws one figure of the study `sc` into `path` (ending in `.png` or `.svg`), as a
/// `[[figure]]` entry with `spec`'s kind, runs, title and time range would be drawn by
/// [`write_study`] (`spec.file` is ignored: the figure goes to `path`). Only the runs the
/// figure shows are simulated, on `threads` worker threads.
///
/// # Errors
/// [`OutputError::Input`] for a figure the scenario's `[[figure]]` rules refuse (naming
/// the argument: `runs`, `time`, the file's name), an existing `path` without `force`, or
/// a bad thread count; [`OutputError::Failed`] when the figure cannot be drawn or written.
pub fn write_figure<S: Study>(
    sc: &S,
    spec: &passim::study::FigureSpec,
    path: &Path,
    force: bool,
    threads: Option<usize>,
) -> Result<()> {
    let file = path
        .file_name()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_default();
    let spec = passim::study::FigureSpec { file, ..spec.clone() };
    let types = sc.run_types();
    let bad = |key: &str, value: String, allowed: &str| passim::ScenarioError::Invalid {
        file: path.display().to_string(),
        key: key.trim_start_matches("figure[0].").to_string(),
        value,
        allowed: allowed.to_string(),
    };
    passim::study::check_figures(std::slice::from_ref(&spec), &types, sc.simulation().horizon, &bad)
        .map_err(|e| usage(e.to_string()))?;
    if path.is_dir() {
        return Err(usage(format!("{}: is a directory", path.display())));
    }
    if path.exists() && !force {
        return Err(usage(format!(
            "{}: file exists; pass force to overwrite it",
            path.display()
        )));
    }
    let pool = pool(threads)?;
    let mut indices: Vec<usize> = Vec::new();
    for name in &spec.runs {
        // check_figures found every name among the runs.
        if let Some(i) = types.iter().position(|(n, _)| n == name) {
            if !indices.contains(&i) {
                indices.push(i);
            }
        }
    }
    let width = study::lane_width()?;
    let results = pool.install(|| sc.simulate(width, &indices, &|_| {}))?;
    let shown: Vec<&S::Run> = spec
        .runs
        .iter()
        .filter_map(|name| results.iter().find(|r| r.name() == name))
        .collect();
    let bytes = plots::figure_bytes(sc, &spec, &shown, path).with_context(|| format!("figure {}", path.display()))?;
    output::write_atomic(path, &bytes)
}
