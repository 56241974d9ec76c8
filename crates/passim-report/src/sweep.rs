//! `passim sweep` and `passim merge`: Monte-Carlo robustness studies over a scenario.
//!
//! A sweep simulates every sample of a sweep file with every selected run of its base
//! scenario, in parallel, keeping only each run's metrics. Its output directory holds:
//!
//! | file | content |
//! |---|---|
//! | `samples.csv` | one row per (sample, run), in sample then run order |
//! | `summary.json`, `summary.md` | per run: success rate and quantiles of every metric |
//! | `rms-distribution.png` | the success-window RMS error per run |
//! | `rms-vs-variables.png` | that error against each varied number |
//! | `sweep.toml`, `base-scenario.toml` | verbatim copies of the inputs |
//! | `sweep.json` | what produced the directory: hash of the inputs, samples, seed, shard |
//!
//! Every value of a sample depends only on its index, and rows are written in index
//! order with shortest round-trip number formatting, so `samples.csv` is byte-identical
//! whatever the thread count, and `passim merge` of the shards of a sweep writes exactly
//! the `samples.csv` of the whole sweep.
//!
//! One path for every robot: the base scenario may be one of the paper's models or a URDF
//! robot, and the library's [`passim::SweepPlan`] builds and simulates the samples of
//! either (the paper's runs in the batched kernel's lanes, a URDF robot's on its loop). The
//! files and the merge are `outdir`'s; this module has the loading, the simulation and
//! the few texts that are the robot's (the tables per coordinate, the units, what
//! `sweep.json` records of a URDF robot so that `passim merge` needs no URDF file).

pub(crate) mod outdir;

pub use crate::sweep_plots as plots;
pub use outdir::build_samples;

use std::fs;
use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::Result;
use passim::study::{SweepBase, SweepLayout, SweepScenario};
use passim::{Scenario, Sweep, SweepPlan, UrdfScenario};
use rayon::prelude::*;
use serde_json::{json, Value};

use crate::manifest::OutputDir;
use crate::usage;
use outdir::{sig, Row, RunSummary, Texts};

/// The coordinates as text for readers: the wheels as R and L (θl reads as θ1).
const COORD_LABELS: [&str; 4] = ["θ_R", "θ_L", "θ1", "θ2"];

/// A loaded sweep: its layout, the texts it came from and, over a URDF robot, the hash of
/// the URDF file.
pub struct Loaded {
    layout: SweepLayout,
    texts: Texts,
    /// FNV-1a of the URDF file's bytes.
    urdf_hash: Option<String>,
}

impl Loaded {
    /// The unit of the errors in the headline table's header (nothing where the
    /// coordinates' units differ: a URDF robot's prismatic joints are in m).
    fn error_unit(&self) -> &'static str {
        match self.layout.base {
            SweepBase::Paper(_) => " [rad]",
            SweepBase::Urdf { .. } => "",
        }
    }

    /// The fields of `summary.json` that say what the model and the errors are.
    fn summary_fields(&self) -> Vec<(&'static str, Value)> {
        let model = ("model", json!(self.layout.base.model()));
        match &self.layout.base {
            SweepBase::Paper(_) => vec![
                model,
                (
                    "worst_rms",
                    json!("the largest of the four coordinates' RMS errors over success_window"),
                ),
                ("units", json!({"error": "rad", "effort": "N^2 m^2 s"})),
            ],
            SweepBase::Urdf { coordinates, .. } => vec![
                model,
                ("coordinates", json!(coordinates)),
                (
                    "worst_rms",
                    json!("the largest of the coordinates' RMS errors over success_window"),
                ),
                (
                    "units",
                    json!({"error": "rad or m (prismatic joints)", "effort": "(N m)^2 s"}),
                ),
            ],
        }
    }

    /// The fields of `sweep.json` beyond the common ones: of a URDF robot, what `passim
    /// merge` checks and needs without the URDF file.
    fn meta_fields(&self) -> Vec<(&'static str, Value)> {
        match &self.layout.base {
            SweepBase::Paper(_) => Vec::new(),
            SweepBase::Urdf { file, coordinates } => vec![
                ("model", json!(file.model.urdf)),
                ("urdf_hash", json!(self.urdf_hash)),
                ("coordinates", json!(coordinates)),
            ],
        }
    }

    /// The sentences of `summary.md` after the number of samples: what success is.
    fn md_success(&self) -> String {
        let sw = &self.layout.sweep;
        let w = &sw.success_window;
        match &self.layout.base {
            SweepBase::Paper(_) => format!(
                " A sample succeeds for a run when the run completed and every coordinate's RMS error \
                 over window `{w}` is below {} rad. Quantiles are over the completed samples; \
                 \"worst RMS\" is the largest of the four coordinates' RMS errors over `{w}` (rad).\n\n",
                sw.threshold
            ),
            SweepBase::Urdf { file, coordinates } => format!(
                " Robot `{}` ({} coordinates). A sample succeeds for a run when the run completed and every \
                 coordinate's RMS error over window `{w}` is below {} (rad, or m for a prismatic joint). Quantiles \
                 are over the completed samples; \"worst RMS\" is the largest of the coordinates' RMS errors over `{w}`.\n\n",
                file.model.urdf,
                coordinates.len(),
                sw.threshold
            ),
        }
    }

    /// The tables of `summary.md` after the headline table: the RMS error of each
    /// coordinate per run (the paper's four coordinates a line per run, a robot's many
    /// joints a line per joint) and the effort; the drift of the estimates where the sweep
    /// records it.
    fn md_tables(&self, runs: &[RunSummary]) -> String {
        let l = &self.layout;
        let w = &l.sweep.success_window;
        let coordinates = l.base.coordinates();
        let base = l.window * 2 * coordinates.len();
        let cell = |r: &RunSummary, c: usize| {
            let q = &r.metrics[base + c].1;
            format!("{} / {}", sig(q[1]), sig(q[2]))
        };
        let effort = |r: &RunSummary| sig(r.metrics.last().expect("effort").1[1]);
        let SweepBase::Paper(sc) = &l.base else {
            let mut s = format!(
                "\n## RMS error per joint over `{w}`: median / p95\n\n| joint | {} |\n|---|{}\n",
                runs.iter().map(|r| r.name.as_str()).collect::<Vec<_>>().join(" | "),
                "---:|".repeat(runs.len())
            );
            for (c, joint) in coordinates.iter().enumerate() {
                let cells: Vec<String> = runs.iter().map(|r| cell(r, c)).collect();
                s.push_str(&format!("| {joint} | {} |\n", cells.join(" | ")));
            }
            let efforts: Vec<String> = runs.iter().map(effort).collect();
            s.push_str(&format!("| effort median [(N·m)²s] | {} |\n", efforts.join(" | ")));
            return s;
        };
        let mut s = format!(
            "\n## RMS error per coordinate over `{w}` (rad): median / p95\n\n| run | {} | effort median [N²m²s] |\n|---|---:|---:|---:|---:|---:|\n",
            COORD_LABELS.join(" | ")
        );
        for r in runs {
            let cells: Vec<String> = (0..4).map(|c| cell(r, c)).collect();
            s.push_str(&format!("| {} | {} | {} |\n", r.name, cells.join(" | "), effort(r)));
        }
        if l.tracks_drift() {
            let k = l.metric_columns().len() - passim::study::DRIFT_COLUMNS.len();
            s.push_str(&format!(
                "\n## Drift of the adaptive estimates: p5 / median / p95 / max\n\nThe drift is the \
                 least-squares slope of ‖α̂(t)‖ over the last metric window (`{}`), per second.\n\n\
                 | run | drift of ‖α̂‖ [1/s] | max ‖α̂‖ | max ‖τ̂_p‖ [N·m] |\n|---|---:|---:|---:|\n",
                sc.metrics.windows.last().map_or("", |w| w.name.as_str())
            ));
            for r in runs {
                let cells: Vec<String> = (0..3)
                    .map(|c| {
                        let q = &r.metrics[k + c].1;
                        format!("{} / {} / {} / {}", sig(q[0]), sig(q[1]), sig(q[2]), sig(q[3]))
                    })
                    .collect();
                s.push_str(&format!("| {} | {} |\n", r.name, cells.join(" | ")));
            }
        }
        s
    }

    /// The sweep of a shard directory `d`, from its checked `sweep.json` and its copies of
    /// the input files (a URDF robot's coordinates and URDF hash from `sweep.json`: the
    /// URDF's path is relative to the original scenario, not to the copy).
    fn from_shard(d: &str, meta: &Value, sweep_text: String, base_text: String) -> Result<Self> {
        let sweep_name = format!("{d}/sweep.toml");
        let base_name = format!("{d}/base-scenario.toml");
        outdir::check_inputs_hash(d, meta, &sweep_text, &base_text)?;
        let mut sweep = Sweep::from_toml(&sweep_text, &sweep_name).map_err(|e| usage(e.to_string()))?;
        // The name defaults to the original file's stem, not to that of the copy.
        if let Some(name) = meta.get("sweep").and_then(Value::as_str) {
            sweep.name = name.to_string();
        }
        let (base, urdf_hash) = if UrdfScenario::is_urdf_scenario(&base_text) {
            let file = toml::from_str(&base_text).map_err(|e| usage(format!("{base_name}: {e}")))?;
            let coordinates = meta
                .get("coordinates")
                .and_then(Value::as_array)
                .and_then(|a| a.iter().map(|c| c.as_str().map(String::from)).collect())
                .ok_or_else(|| usage(format!("{d}/sweep.json: `coordinates` is not a list of joint names")))?;
            let hash = meta
                .get("urdf_hash")
                .and_then(Value::as_str)
                .ok_or_else(|| usage(format!("{d}/sweep.json: `urdf_hash` is missing")))?;
            (SweepBase::Urdf { file, coordinates }, Some(hash.to_string()))
        } else {
            let sc = Scenario::from_toml(&base_text, &base_name).map_err(|e| usage(e.to_string()))?;
            (SweepBase::Paper(sc), None)
        };
        let layout = SweepLayout::new(sweep, &sweep_name, base, &base_name).map_err(|e| usage(e.to_string()))?;
        Ok(Loaded {
            layout,
            texts: Texts {
                sweep_text,
                base_text,
                sweep_file: outdir::shard_sweep_file(meta),
            },
            urdf_hash,
        })
    }

    /// Why two shards do not come from the same sweep, if they do not: shards of one sweep
    /// have the same inputs and were simulated on the same URDF file (if any) with the
    /// same coordinates.
    fn differs(&self, other: &Self) -> Option<&'static str> {
        if self.texts.sweep_text != other.texts.sweep_text {
            Some("sweep.toml differs")
        } else if self.texts.base_text != other.texts.base_text {
            Some("base-scenario.toml differs")
        } else if self.urdf_hash != other.urdf_hash {
            Some("they were simulated on different URDF files")
        } else if self.layout.base.coordinates() != other.layout.base.coordinates() {
            Some("their robots' coordinates differ")
        } else {
            None
        }
    }
}

/// How [`write_sweep`] runs a sweep.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SweepOptions {
    /// Worker threads (`None`: all cores; `Some(0)` is refused). The output does not depend on it.
    pub threads: Option<usize>,
    /// `(k, n)`: only the samples whose index % n == k − 1 (1 ≤ k ≤ n).
    pub shard: Option<(u64, u64)>,
    /// Overwrite the files of an existing output directory.
    pub force: bool,
    /// Skip the figures.
    pub no_plots: bool,
}

/// What [`write_sweep`] reports while it works.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum SweepProgress<'a> {
    /// Every sample is built and the output directory is ready; `simulations` runs start.
    Started {
        /// The sweep's name.
        sweep: &'a str,
        /// The base scenario's name.
        scenario: &'a str,
        /// A URDF robot's file and its number of coordinates (none on the paper's models).
        robot: Option<(&'a str, usize)>,
        /// The samples simulated here (the shard's).
        samples: usize,
        /// The sweep's samples in all.
        total: u64,
        /// The shard, if any.
        shard: Option<(u64, u64)>,
        /// Runs per sample.
        runs: usize,
        /// Simulations to do: samples × runs.
        simulations: usize,
    },
    /// `n` more simulations are done.
    Done(usize),
    /// Every simulation is done; the outputs are being written.
    Writing,
}

/// What [`write_sweep`] or [`merge`] wrote.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepWritten {
    /// The sweep's samples in all (of every shard).
    pub samples: u64,
    /// Runs per sample.
    pub runs: usize,
    /// Rows of `samples.csv` (samples × runs).
    pub rows: usize,
    /// The rows whose run diverged.
    pub diverged: usize,
    /// The figures' file names.
    pub figures: Vec<String>,
    /// The success rates and quantiles per run, as `summary.md`'s headline table.
    pub table: String,
    /// The time the simulations took (s); of a merge, the time it took.
    pub simulation_time: f64,
    /// The worker threads.
    pub threads: usize,
}

/// The sweep file at `path`, its base scenario (relative to it) and the plan of its
/// samples.
///
/// # Errors
/// [`crate::OutputError::Input`] naming the file, the key and the allowed range.
pub fn load(path: &Path) -> Result<(Loaded, SweepPlan)> {
    let sweep_name = path.display().to_string();
    let sweep_text = fs::read_to_string(path).map_err(|e| usage(format!("{sweep_name}: cannot read: {e}")))?;
    // The base scenario's path is relative to the sweep file.
    let sweep = Sweep::from_toml(&sweep_text, &sweep_name).map_err(|e| {
        usage(
            crate::filekind::wrong_kind(path, &sweep_text, crate::filekind::FileKind::Sweep)
                .unwrap_or_else(|| e.to_string()),
        )
    })?;
    let base_path = path.parent().unwrap_or_else(|| Path::new("")).join(&sweep.scenario);
    let base_name = base_path.display().to_string();
    let base_text = fs::read_to_string(&base_path).map_err(|e| {
        usage(format!(
            "{sweep_name}: `scenario` = {:?}: cannot read {base_name}: {e}",
            sweep.scenario
        ))
    })?;
    let dir = base_path.parent().unwrap_or_else(|| Path::new("."));
    let base = SweepScenario::from_toml(&base_text, &base_name, dir).map_err(|e| usage(e.to_string()))?;
    let urdf_hash = match &base {
        SweepScenario::Paper(_) => None,
        SweepScenario::Urdf(sc) => {
            let path = UrdfScenario::urdf_path(&sc.file, dir);
            let bytes = fs::read(&path).map_err(|e| {
                usage(format!(
                    "{base_name}: `model.urdf`: cannot read {}: {e}",
                    path.display()
                ))
            })?;
            Some(passim::study::urdf_hash(&bytes))
        }
    };
    let plan = SweepPlan::new(sweep, &sweep_name, base, &base_name, dir).map_err(|e| usage(e.to_string()))?;
    let loaded = Loaded {
        layout: plan.layout.clone(),
        texts: Texts {
            sweep_text,
            base_text,
            sweep_file: outdir::file_name(&sweep_name),
        },
        urdf_hash,
    };
    Ok((loaded, plan))
}

/// Simulates the samples `samples` of `plan` (built by [`build_samples`] from [`SweepPlan::scenario`]) on the
/// current thread pool: the paper's runs in groups of up to `width`'s lanes, simulated
/// together by the batched kernel where it covers them (each run's result is the scalar
/// loop's, bit for bit), a URDF robot's one by one; the rows in sample then run order.
/// `done(n)` is called as each group of `n` simulations finishes.
///
/// # Errors
/// The first sample whose runs cannot be simulated (in job order).
pub fn simulate(
    plan: &SweepPlan,
    built: &[(Vec<f64>, SweepScenario)],
    samples: &[u64],
    width: passim::LaneWidth,
    done: &(dyn Fn(usize) + Sync),
) -> Result<Vec<Row>, passim::SweepError> {
    let jobs = plan.batches(built.len(), width);
    let batches: Vec<Vec<Row>> = jobs
        .par_iter()
        .map(|job| {
            let rows = plan.simulate_batch(built, samples, job, width);
            done(job.len());
            rows
        })
        .collect::<Result<_, _>>()?;
    let mut rows: Vec<Row> = batches.into_iter().flatten().collect();
    rows.sort_by_key(|r| (r.sample, r.run));
    Ok(rows)
}

/// Runs the sweep file at `path` (its samples, or `options.shard`'s) and writes its
/// output directory `out` (see the module's table); `progress` hears of its stages.
///
/// # Errors
/// [`crate::OutputError::Input`] for a bad file, argument or output directory, or an
/// invalid sample (the first, whatever the threads); [`crate::OutputError::Failed`] when a
/// file cannot be written.
pub fn write_sweep(
    path: &Path,
    out: &Path,
    options: &SweepOptions,
    progress: &(dyn Fn(SweepProgress<'_>) + Sync),
) -> Result<SweepWritten> {
    if let Some((k, n)) = options.shard {
        if k == 0 || n == 0 || k > n {
            return Err(usage(format!(
                "--shard {k}/{n}: expected K/N with 1 <= K <= N (run the samples with index % N == K - 1), e.g. --shard 2/8"
            )));
        }
    }
    let width = crate::study::lane_width()?;
    let pool = crate::pool(options.threads)?;
    let (loaded, plan) = load(path)?;
    let l = &plan.layout;
    let samples = l.sweep.shard_samples(options.shard);
    let start = Instant::now();
    let built = outdir::build_samples(&pool, &samples, |k| plan.scenario(k))?;
    let mut dir = OutputDir::prepare(out, options.force)?;
    let nruns = l.runs.len();
    progress(SweepProgress::Started {
        sweep: &l.sweep.name,
        scenario: l.base.name(),
        robot: match &l.base {
            SweepBase::Paper(_) => None,
            SweepBase::Urdf { file, coordinates } => Some((file.model.urdf.as_str(), coordinates.len())),
        },
        samples: built.len(),
        total: plan.total_samples(),
        shard: options.shard,
        runs: nruns,
        simulations: built.len() * nruns,
    });
    let rows = pool
        .install(|| simulate(&plan, &built, &samples, width, &|n| progress(SweepProgress::Done(n))))
        .map_err(|e| crate::OutputError::Failed(e.to_string()))?;
    progress(SweepProgress::Writing);
    let simulation_time = start.elapsed().as_secs_f64();
    let (figures, table) =
        pool.install(|| outdir::write_outputs(&loaded, &rows, &mut dir, options.shard, options.no_plots))?;
    dir.finish()?;
    Ok(SweepWritten {
        samples: plan.total_samples(),
        runs: nruns,
        rows: rows.len(),
        diverged: rows.iter().filter(|r| r.diverged.is_some()).count(),
        figures,
        table,
        simulation_time,
        threads: pool.current_num_threads(),
    })
}

/// Writes the output directory `out` of the rows `rows` of the sweep `loaded` (of shard
/// `shard`): what [`write_sweep`] writes after simulating, for rows simulated by the
/// caller ([`simulate`]); returns the figures' names and the headline table.
///
/// # Errors
/// [`crate::OutputError::Input`] when `out` cannot be used; [`crate::OutputError::Failed`]
/// when a file cannot be written.
pub fn write_rows(
    loaded: &Loaded,
    rows: &[Row],
    out: &Path,
    shard: Option<(u64, u64)>,
    force: bool,
    no_plots: bool,
) -> Result<(Vec<String>, String)> {
    let mut dir = OutputDir::prepare(out, force)?;
    let written = outdir::write_outputs(loaded, rows, &mut dir, shard, no_plots)?;
    dir.finish()?;
    Ok(written)
}

/// `passim merge`: the output directories `dirs` of the shards of one sweep into `out`.
///
/// # Errors
/// [`crate::OutputError::Input`] when the directories are not the shards of one sweep
/// (naming what differs, overlaps or is missing) or `out` cannot be used.
pub fn merge(dirs: &[PathBuf], out: &Path, force: bool, no_plots: bool) -> Result<SweepWritten> {
    outdir::merge(dirs, out, force, no_plots)
}
