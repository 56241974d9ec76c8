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
//! The files and the merge are [`outdir`]'s, shared with sweeps over a URDF robot
//! (`crate::urdf_sweep`); this module has what is the paper model's: the columns of the
//! four coordinates and of the estimates' drift, and the batched simulation of the samples.

pub(crate) mod outdir;
pub(crate) mod plots;

use std::fs;
use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::output::plural;
use anyhow::{Context, Result};
use passim::{Controller, Scenario, Sweep, SweepPlan};
use rayon::prelude::*;
use serde_json::{json, Value};

use crate::manifest::OutputDir;
use crate::usage;
use outdir::{sig, Kind, Row, RunSummary, Texts};

/// The coordinates as text for readers: the wheels as R and L (θl reads as θ1).
const COORD_LABELS: [&str; 4] = ["θ_R", "θ_L", "θ1", "θ2"];

/// Arguments of `passim sweep`.
#[derive(clap::Args)]
pub struct SweepArgs {
    /// The sweep file (TOML); see docs/sweeps.md.
    sweep: PathBuf,
    /// Output directory (created; must be empty or absent unless --force).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Worker threads (default: all cores). The output does not depend on it.
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
    /// Run only the samples whose index % N == K − 1 (1 ≤ K ≤ N); merge the shards with
    /// `passim merge`.
    #[arg(long, value_name = "K/N")]
    shard: Option<String>,
    /// Overwrite the files of an existing output directory.
    #[arg(long)]
    force: bool,
    /// Skip the figures.
    #[arg(long)]
    no_plots: bool,
}

/// Arguments of `passim merge`.
#[derive(clap::Args)]
pub struct MergeArgs {
    /// Output directories of `passim sweep --shard` (all from the same sweep).
    #[arg(required = true, value_name = "DIR")]
    dirs: Vec<PathBuf>,
    /// Output directory (created; must be empty or absent unless --force).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Overwrite the files of an existing output directory.
    #[arg(long)]
    force: bool,
    /// Skip the figures.
    #[arg(long)]
    no_plots: bool,
}

/// `K/N` of `--shard`.
pub(crate) fn parse_shard(s: &str) -> Result<(u64, u64)> {
    let bad = || {
        usage(format!(
            "--shard {s}: expected K/N with 1 <= K <= N (run the samples with index % N == K - 1), e.g. --shard 2/8"
        ))
    };
    let (k, n) = s.split_once('/').ok_or_else(bad)?;
    let k: u64 = k.trim().parse().map_err(|_| bad())?;
    let n: u64 = n.trim().parse().map_err(|_| bad())?;
    if k == 0 || n == 0 || k > n {
        return Err(bad());
    }
    Ok((k, n))
}

/// A loaded sweep: the plan and the texts it came from.
struct Loaded {
    plan: SweepPlan,
    texts: Texts,
}

fn load(sweep_text: String, sweep_name: &str, base_text: String, base_name: &str) -> Result<Loaded> {
    let sweep = Sweep::from_toml(&sweep_text, sweep_name).map_err(|e| usage(e.to_string()))?;
    let base = Scenario::from_toml(&base_text, base_name).map_err(|e| usage(e.to_string()))?;
    let plan = SweepPlan::new(sweep, sweep_name, base, base_name).map_err(|e| usage(e.to_string()))?;
    Ok(Loaded {
        plan,
        texts: Texts {
            sweep_text,
            base_text,
            sweep_file: outdir::file_name(sweep_name),
        },
    })
}

fn run_name(plan: &SweepPlan, pos: usize) -> &str {
    &plan.base.runs[plan.runs[pos]].name
}

fn run_controller(plan: &SweepPlan, pos: usize) -> &'static str {
    plan.base.runs[plan.runs[pos]].controller.name()
}

impl Kind for Loaded {
    const ERROR_UNIT: &'static str = " [rad]";

    fn sweep(&self) -> &Sweep {
        &self.plan.sweep
    }

    fn texts(&self) -> &Texts {
        &self.texts
    }

    fn scenario_name(&self) -> &str {
        &self.plan.base.name
    }

    fn runs(&self) -> usize {
        self.plan.runs.len()
    }

    fn run_name(&self, pos: usize) -> &str {
        run_name(&self.plan, pos)
    }

    fn run_controller(&self, pos: usize) -> &'static str {
        run_controller(&self.plan, pos)
    }

    fn run_disturbed(&self, pos: usize) -> bool {
        let r = &self.plan.base.runs[self.plan.runs[pos]];
        r.disturbance || r.perturbation
    }

    fn metric_columns(&self) -> Vec<String> {
        self.plan.metric_columns()
    }

    /// Per metric window the row has the RMS of the four coordinates, then their max |e|.
    fn success_rms<'a>(&self, metrics: &'a [f64]) -> &'a [f64] {
        let base = self.plan.window * 8;
        &metrics[base..base + 4]
    }

    fn summary_fields(&self) -> Vec<(&'static str, Value)> {
        vec![
            ("model", json!(self.plan.base.model.name.name())),
            (
                "worst_rms",
                json!("the largest of the four coordinates' RMS errors over success_window"),
            ),
            ("units", json!({"error": "rad", "effort": "N^2 m^2 s"})),
        ]
    }

    fn meta_fields(&self) -> Vec<(&'static str, Value)> {
        Vec::new()
    }

    fn md_success(&self) -> String {
        let sw = &self.plan.sweep;
        let w = &sw.success_window;
        format!(
            " A sample succeeds for a run when the run completed and every coordinate's RMS error \
             over window `{w}` is below {} rad. Quantiles are over the completed samples; \
             \"worst RMS\" is the largest of the four coordinates' RMS errors over `{w}` (rad).\n\n",
            sw.threshold
        )
    }

    /// Per run: the RMS error of each coordinate and the effort; the drift of the
    /// estimates where the sweep records it.
    fn md_tables(&self, runs: &[RunSummary]) -> String {
        let plan = &self.plan;
        let w = &plan.sweep.success_window;
        let mut s = format!(
            "\n## RMS error per coordinate over `{w}` (rad): median / p95\n\n| run | {} | effort median [N²m²s] |\n|---|---:|---:|---:|---:|---:|\n",
            COORD_LABELS.join(" | ")
        );
        let base = plan.window * 8;
        for r in runs {
            let cells: Vec<String> = (0..4)
                .map(|c| {
                    let q = &r.metrics[base + c].1;
                    format!("{} / {}", sig(q[1]), sig(q[2]))
                })
                .collect();
            let effort = &r.metrics.last().expect("effort").1;
            s.push_str(&format!(
                "| {} | {} | {} |\n",
                r.name,
                cells.join(" | "),
                sig(effort[1])
            ));
        }
        if plan.tracks_drift() {
            let k = plan.metric_columns().len() - passim::DRIFT_COLUMNS.len();
            s.push_str(&format!(
                "\n## Drift of the adaptive estimates: p5 / median / p95 / max\n\nThe drift is the \
                 least-squares slope of ‖α̂(t)‖ over the last metric window (`{}`), per second.\n\n\
                 | run | drift of ‖α̂‖ [1/s] | max ‖α̂‖ | max ‖τ̂_p‖ [N·m] |\n|---|---:|---:|---:|\n",
                plan.base.metrics.windows.last().map_or("", |w| w.name.as_str())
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

    fn from_shard(d: &str, meta: &Value, sweep_text: String, base_text: String) -> Result<Self> {
        let mut loaded = load(
            sweep_text,
            &format!("{d}/sweep.toml"),
            base_text,
            &format!("{d}/base-scenario.toml"),
        )?;
        outdir::check_inputs_hash(d, meta, &loaded.texts.sweep_text, &loaded.texts.base_text)?;
        // The name defaults to the original file's stem, not to that of the copy.
        if let Some(name) = meta.get("sweep").and_then(Value::as_str) {
            loaded.plan.sweep.name = name.to_string();
        }
        loaded.texts.sweep_file = outdir::shard_sweep_file(meta);
        Ok(loaded)
    }

    /// Shards of one sweep have the same inputs (by their hash).
    fn differs(&self, other: &Self) -> Option<&'static str> {
        if self.texts.hash() == other.texts.hash() {
            None
        } else if self.texts.sweep_text != other.texts.sweep_text {
            Some("sweep.toml differs")
        } else {
            Some("base-scenario.toml differs")
        }
    }
}

pub(crate) fn pool(threads: Option<usize>) -> Result<rayon::ThreadPool> {
    if threads == Some(0) {
        return Err(usage("--threads: expected a number >= 1, got 0".into()));
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .context("cannot start worker threads")
}

/// `passim sweep`.
pub fn run_sweep(args: &SweepArgs) -> Result<()> {
    let shard = args.shard.as_deref().map(parse_shard).transpose()?;
    let width = crate::study::lane_width()?;
    let pool = pool(args.threads)?;
    let sweep_name = args.sweep.display().to_string();
    let sweep_text = fs::read_to_string(&args.sweep).map_err(|e| usage(format!("{sweep_name}: cannot read: {e}")))?;
    // The base scenario's path is relative to the sweep file.
    let sweep = Sweep::from_toml(&sweep_text, &sweep_name).map_err(|e| {
        usage(
            crate::filekind::wrong_kind(&args.sweep, &sweep_text, crate::filekind::FileKind::Sweep)
                .unwrap_or_else(|| e.to_string()),
        )
    })?;
    let base_path = args
        .sweep
        .parent()
        .unwrap_or_else(|| Path::new(""))
        .join(&sweep.scenario);
    let base_name = base_path.display().to_string();
    let base_text = fs::read_to_string(&base_path).map_err(|e| {
        usage(format!(
            "{sweep_name}: `scenario` = {:?}: cannot read {base_name}: {e}",
            sweep.scenario
        ))
    })?;
    if passim::UrdfScenario::is_urdf_scenario(&base_text) {
        let inputs = crate::urdf_sweep::Inputs {
            sweep,
            sweep_name,
            sweep_text,
            base_path,
            base_text,
        };
        return crate::urdf_sweep::run_sweep(inputs, &args.out, shard, &pool, args.force, args.no_plots);
    }
    let loaded = load(sweep_text, &sweep_name, base_text, &base_name)?;
    let plan = &loaded.plan;
    let total = plan.total_samples();
    let samples = outdir::shard_samples(total, shard);
    let start = Instant::now();
    let built = outdir::build_samples(&pool, &samples, |k| plan.scenario(k))?;
    let mut dir = OutputDir::prepare(&args.out, args.force)?;
    let nruns = plan.runs.len();
    let simulations = built.len() * nruns;
    let shard_text = shard.map_or(String::new(), |(k, n)| format!(", shard {k}/{n}"));
    eprintln!(
        "passim: sweep `{}` on scenario `{}`: {} of {}{shard_text} × {} = {}",
        plan.sweep.name,
        plan.base.name,
        built.len(),
        plural(total as usize, "sample"),
        plural(nruns, "run"),
        plural(simulations, "simulation")
    );
    let bar = outdir::progress_bar(simulations);
    // Runs of one base run in groups of up to `lanes` samples, simulated together by the
    // batched kernel where it covers them (each run's result is the scalar loop's, bit for
    // bit); rows are put back in sample then run order.
    let jobs = passim::sweep_batches(built.len(), nruns, width);
    let mut rows: Vec<Row> = pool.install(|| {
        jobs.par_iter()
            .flat_map_iter(|job| {
                let rows = passim::simulate_sweep_batch(plan, &built, &samples, job, width);
                bar.inc(job.len() as u64);
                rows
            })
            .collect()
    });
    rows.sort_by_key(|r| (r.sample, r.run));
    bar.finish_and_clear();
    let sim_time = start.elapsed().as_secs_f64();
    let figures = pool.install(|| outdir::write_outputs(&loaded, &rows, &mut dir, shard, args.no_plots))?;
    dir.finish()?;
    let diverged = rows.iter().filter(|r| r.diverged.is_some()).count();
    let each = if rows.is_empty() {
        String::new()
    } else {
        format!(
            " ({:.3} s each on {} threads)",
            sim_time * pool.current_num_threads() as f64 / rows.len() as f64,
            pool.current_num_threads()
        )
    };
    eprintln!(
        "passim: {} in {sim_time:.1} s{each}, {diverged} diverged; \
         wrote samples.csv, summary.json, summary.md and {} to {}",
        plural(rows.len(), "simulation"),
        plural(figures.len(), "figure"),
        args.out.display()
    );
    Ok(())
}

/// `passim merge`.
pub fn run_merge(args: &MergeArgs) -> Result<()> {
    if crate::urdf_sweep::is_urdf_sweep_dir(&args.dirs[0]) {
        outdir::merge::<crate::urdf_sweep::Loaded>(&args.dirs, &args.out, args.force, args.no_plots)
    } else {
        outdir::merge::<Loaded>(&args.dirs, &args.out, args.force, args.no_plots)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_parse() {
        assert_eq!(parse_shard("1/1").unwrap(), (1, 1));
        assert_eq!(parse_shard("3/8").unwrap(), (3, 8));
        for bad in ["0/3", "4/3", "1/0", "1", "a/b", "1/2/3", "-1/2"] {
            assert!(parse_shard(bad).is_err(), "{bad}");
        }
    }
}
