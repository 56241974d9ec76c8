//! `passim sweep` and `passim merge` on a sweep whose base scenario is a URDF scenario
//! (`[model] urdf = "…"`): the same files as the paper's sweeps (`crate::sweep::outdir`),
//! with the metric columns named by joint (`rms_<window>_<joint>`, `max_<window>_<joint>`)
//! and the key paths of [`passim::UrdfSweepPlan`].
//!
//! `sweep.json` also records the robot's coordinates and a hash of the URDF file, so that
//! `passim merge` checks and merges shards without reading the URDF (whose path is relative
//! to the original scenario, not to the copy in the output directory) and refuses shards
//! simulated on different URDF files.

use std::fs;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Result;
use indicatif::ParallelProgressIterator;
use passim::{Sweep, UrdfScenario, UrdfScenarioFile, UrdfSweepLayout, UrdfSweepPlan};
use rayon::prelude::*;
use serde_json::{json, Value};

use crate::manifest::OutputDir;
use crate::output::plural;
use crate::sweep::outdir::{self, sig, Kind, Row, RunSummary, Texts};
use crate::usage;

/// What `passim sweep` has read before it knows the base scenario is a URDF scenario.
pub struct Inputs {
    /// The parsed sweep file.
    pub sweep: Sweep,
    /// The sweep file's name in messages.
    pub sweep_name: String,
    /// The sweep file's text.
    pub sweep_text: String,
    /// The base scenario's path.
    pub base_path: PathBuf,
    /// The base scenario's text.
    pub base_text: String,
}

/// A URDF sweep's layout and the texts it came from.
pub(crate) struct Loaded {
    layout: UrdfSweepLayout,
    texts: Texts,
    /// FNV-1a of the URDF file's bytes.
    urdf_hash: String,
}

impl Kind for Loaded {
    // Prismatic joints' errors are in m, revolute joints' in rad.
    const ERROR_UNIT: &'static str = "";

    fn sweep(&self) -> &Sweep {
        &self.layout.sweep
    }

    fn texts(&self) -> &Texts {
        &self.texts
    }

    fn scenario_name(&self) -> &str {
        &self.layout.base.name
    }

    fn runs(&self) -> usize {
        self.layout.runs.len()
    }

    fn run_name(&self, pos: usize) -> &str {
        self.layout.run_name(pos)
    }

    fn run_controller(&self, pos: usize) -> &'static str {
        self.layout.run_controller(pos)
    }

    fn run_disturbed(&self, pos: usize) -> bool {
        let r = &self.layout.base.runs[self.layout.runs[pos]];
        r.disturbance || r.payload
    }

    fn metric_columns(&self) -> Vec<String> {
        self.layout.metric_columns()
    }

    fn success_rms<'a>(&self, metrics: &'a [f64]) -> &'a [f64] {
        self.layout.success_rms(metrics)
    }

    fn summary_fields(&self) -> Vec<(&'static str, Value)> {
        vec![
            ("model", json!(self.layout.base.model.urdf)),
            ("coordinates", json!(self.layout.coordinates)),
            (
                "worst_rms",
                json!("the largest of the coordinates' RMS errors over success_window"),
            ),
            (
                "units",
                json!({"error": "rad or m (prismatic joints)", "effort": "(N m)^2 s"}),
            ),
        ]
    }

    /// What `passim merge` checks and needs without the URDF file.
    fn meta_fields(&self) -> Vec<(&'static str, Value)> {
        vec![
            ("model", json!(self.layout.base.model.urdf)),
            ("urdf_hash", json!(self.urdf_hash)),
            ("coordinates", json!(self.layout.coordinates)),
        ]
    }

    fn md_success(&self) -> String {
        let l = &self.layout;
        let w = &l.sweep.success_window;
        format!(
            " Robot `{}` ({} coordinates). A sample succeeds for a run when the run completed and every \
             coordinate's RMS error over window `{w}` is below {} (rad, or m for a prismatic joint). Quantiles \
             are over the completed samples; \"worst RMS\" is the largest of the coordinates' RMS errors over `{w}`.\n\n",
            l.base.model.urdf,
            l.n(),
            l.sweep.threshold
        )
    }

    /// One line per joint (a robot has many), a column per run; the effort last.
    fn md_tables(&self, runs: &[RunSummary]) -> String {
        let l = &self.layout;
        let w = &l.sweep.success_window;
        let mut s = format!(
            "\n## RMS error per joint over `{w}`: median / p95\n\n| joint | {} |\n|---|{}\n",
            runs.iter().map(|r| r.name.as_str()).collect::<Vec<_>>().join(" | "),
            "---:|".repeat(runs.len())
        );
        let base = l.window * 2 * l.n();
        for (c, joint) in l.coordinates.iter().enumerate() {
            let cells: Vec<String> = runs
                .iter()
                .map(|r| {
                    let q = &r.metrics[base + c].1;
                    format!("{} / {}", sig(q[1]), sig(q[2]))
                })
                .collect();
            s.push_str(&format!("| {joint} | {} |\n", cells.join(" | ")));
        }
        let efforts: Vec<String> = runs
            .iter()
            .map(|r| sig(r.metrics.last().expect("effort").1[1]))
            .collect();
        s.push_str(&format!("| effort median [(N·m)²s] | {} |\n", efforts.join(" | ")));
        s
    }

    fn from_shard(d: &str, meta: &Value, sweep_text: String, base_text: String) -> Result<Self> {
        let sweep_name = format!("{d}/sweep.toml");
        let base_name = format!("{d}/base-scenario.toml");
        outdir::check_inputs_hash(d, meta, &sweep_text, &base_text)?;
        let mut sweep = Sweep::from_toml(&sweep_text, &sweep_name).map_err(|e| usage(e.to_string()))?;
        // The name defaults to the original file's stem, not to that of the copy.
        if let Some(name) = meta.get("sweep").and_then(Value::as_str) {
            sweep.name = name.to_string();
        }
        let base: UrdfScenarioFile = toml::from_str(&base_text).map_err(|e| usage(format!("{base_name}: {e}")))?;
        let coordinates: Vec<String> = meta
            .get("coordinates")
            .and_then(Value::as_array)
            .and_then(|a| a.iter().map(|c| c.as_str().map(String::from)).collect())
            .ok_or_else(|| usage(format!("{d}/sweep.json: `coordinates` is not a list of joint names")))?;
        let urdf_hash = meta
            .get("urdf_hash")
            .and_then(Value::as_str)
            .ok_or_else(|| usage(format!("{d}/sweep.json: `urdf_hash` is missing")))?
            .to_string();
        let layout = UrdfSweepLayout::new(sweep, &sweep_name, base, &base_name, coordinates)
            .map_err(|e| usage(e.to_string()))?;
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

    /// Shards of one sweep have the same inputs, were simulated on the same URDF file and
    /// name the same coordinates.
    fn differs(&self, other: &Self) -> Option<&'static str> {
        if self.texts.sweep_text != other.texts.sweep_text {
            Some("sweep.toml differs")
        } else if self.texts.base_text != other.texts.base_text {
            Some("base-scenario.toml differs")
        } else if self.urdf_hash != other.urdf_hash {
            Some("they were simulated on different URDF files")
        } else if self.layout.coordinates != other.layout.coordinates {
            Some("their robots' coordinates differ")
        } else {
            None
        }
    }
}

/// Runs one simulation of the sweep: run `pos` of `plan` on the sample's scenario `sc`.
fn simulate(plan: &UrdfSweepPlan, sample: u64, values: &[f64], sc: &UrdfScenario, pos: usize) -> Result<Row> {
    Ok(plan.simulate_run(sample, values, sc, pos)?)
}

/// `passim sweep` on a sweep whose base scenario is a URDF scenario.
pub fn run_sweep(
    inputs: Inputs,
    out: &Path,
    shard: Option<(u64, u64)>,
    pool: &rayon::ThreadPool,
    force: bool,
    no_plots: bool,
) -> Result<()> {
    let Inputs {
        sweep,
        sweep_name,
        sweep_text,
        base_path,
        base_text,
    } = inputs;
    let base_name = base_path.display().to_string();
    let dir = base_path.parent().unwrap_or_else(|| Path::new("."));
    let base = UrdfScenario::from_toml(&base_text, &base_name, dir).map_err(|e| usage(e.to_string()))?;
    let urdf_path = UrdfScenario::urdf_path(&base.file, dir);
    let urdf_bytes = fs::read(&urdf_path).map_err(|e| {
        usage(format!(
            "{base_name}: `model.urdf`: cannot read {}: {e}",
            urdf_path.display()
        ))
    })?;
    let plan = UrdfSweepPlan::new(sweep, &sweep_name, base, &base_name, dir).map_err(|e| usage(e.to_string()))?;
    let loaded = Loaded {
        layout: plan.layout.clone(),
        texts: Texts {
            sweep_text,
            base_text,
            sweep_file: outdir::file_name(&sweep_name),
        },
        urdf_hash: passim::urdf_hash(&urdf_bytes),
    };
    let total = plan.total_samples();
    let samples = outdir::shard_samples(total, shard);
    let start = Instant::now();
    let built = outdir::build_samples(pool, &samples, |k| plan.scenario(k))?;
    let mut dir = OutputDir::prepare(out, force)?;
    let nruns = plan.layout.runs.len();
    let pairs: Vec<(usize, usize)> = (0..built.len()).flat_map(|i| (0..nruns).map(move |r| (i, r))).collect();
    let shard_text = shard.map_or(String::new(), |(k, n)| format!(", shard {k}/{n}"));
    eprintln!(
        "passim: sweep `{}` on scenario `{}` (robot {}, {} coordinates): {} of {}{shard_text} × {} = {}",
        plan.layout.sweep.name,
        plan.base.file.name,
        plan.base.file.model.urdf,
        plan.layout.n(),
        built.len(),
        plural(total as usize, "sample"),
        plural(nruns, "run"),
        plural(pairs.len(), "simulation")
    );
    let bar = outdir::progress_bar(pairs.len());
    let rows: Vec<Row> = pool.install(|| {
        pairs
            .par_iter()
            .map(|&(i, pos)| {
                let (values, sc) = &built[i];
                simulate(&plan, samples[i], values, sc, pos)
            })
            .progress_with(bar.clone())
            .collect::<Result<_>>()
    })?;
    bar.finish_and_clear();
    let sim_time = start.elapsed().as_secs_f64();
    let figures = pool.install(|| outdir::write_outputs(&loaded, &rows, &mut dir, shard, no_plots))?;
    dir.finish()?;
    let diverged = rows.iter().filter(|r| r.diverged.is_some()).count();
    eprintln!(
        "passim: {} in {sim_time:.1} s on {} threads, {diverged} diverged; \
         wrote samples.csv, summary.json, summary.md and {} to {}",
        plural(rows.len(), "simulation"),
        pool.current_num_threads(),
        plural(figures.len(), "figure"),
        out.display()
    );
    Ok(())
}

/// Whether `dir` holds the output of a sweep over a URDF scenario.
pub fn is_urdf_sweep_dir(dir: &Path) -> bool {
    fs::read_to_string(dir.join("base-scenario.toml")).is_ok_and(|t| UrdfScenario::is_urdf_scenario(&t))
}
