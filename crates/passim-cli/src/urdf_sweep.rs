//! `passim sweep` and `passim merge` on a sweep whose base scenario is a URDF scenario
//! (`[model] urdf = "…"`): the same files as the paper's sweeps (`crate::sweep`), with the
//! metric columns named by joint (`rms_<window>_<joint>`, `max_<window>_<joint>`) and the
//! key paths of [`passim::UrdfSweepPlan`].
//!
//! `sweep.json` also records the robot's coordinates and a hash of the URDF file, so that
//! `passim merge` checks and merges shards without reading the URDF (whose path is relative
//! to the original scenario, not to the copy in the output directory) and refuses shards
//! simulated on different URDF files.

use std::collections::BTreeMap;
use std::fs;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use indicatif::{ParallelProgressIterator, ProgressBar, ProgressDrawTarget, ProgressStyle};
use passim::{
    DynMetricsObserver, DynObserver, DynRecord, DynStepPoint, Status, Sweep, UrdfScenario, UrdfScenarioFile,
    UrdfSweepLayout, UrdfSweepPlan,
};
use rayon::prelude::*;
use serde_json::{json, Map, Value};

use crate::manifest::OutputDir;
use crate::output::plural;
use crate::sweep::{inputs_hash, num, parse_num, pct, plots, qjson, quantiles, sig, wilson, FORMAT};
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
struct Loaded {
    layout: UrdfSweepLayout,
    sweep_text: String,
    base_text: String,
    sweep_file: String,
    /// FNV-1a of the URDF file's bytes.
    urdf_hash: String,
}

impl Loaded {
    fn hash(&self) -> String {
        inputs_hash(&self.sweep_text, &self.base_text)
    }
}

/// One (sample, run) result: a row of `samples.csv`.
#[derive(Clone, Debug, PartialEq)]
struct Row {
    sample: u64,
    /// Position in `layout.runs`.
    run: usize,
    values: Vec<f64>,
    /// Time and reason of a divergence.
    diverged: Option<(f64, String)>,
    success: bool,
    /// In the order of [`UrdfSweepLayout::metric_columns`].
    metrics: Vec<f64>,
    effort: f64,
}

/// The metrics of one run; the records themselves are not kept.
struct SampleObserver {
    metrics: DynMetricsObserver,
}

impl DynObserver for SampleObserver {
    fn observe(&mut self, _: &DynRecord) {}
    fn observe_step(&mut self, p: &DynStepPoint<'_>) {
        self.metrics.observe_step(p);
    }
}

fn header(l: &UrdfSweepLayout) -> Vec<String> {
    let mut h: Vec<String> = ["sample", "run", "controller"].map(String::from).to_vec();
    h.extend(l.sweep.vary.iter().map(|v| v.key.clone()));
    h.extend(["status", "diverged_at", "reason", "success"].map(String::from));
    h.extend(l.metric_columns());
    h.push("effort".into());
    h
}

fn csv_bytes(l: &UrdfSweepLayout, rows: &[Row]) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(header(l))?;
    let mut rec: Vec<String> = Vec::new();
    for r in rows {
        rec.clear();
        rec.push(r.sample.to_string());
        rec.push(l.run_name(r.run).to_string());
        rec.push(l.run_controller(r.run).to_string());
        rec.extend(r.values.iter().map(|v| num(*v)));
        match &r.diverged {
            None => rec.extend(["completed".into(), String::new(), String::new()]),
            Some((t, reason)) => rec.extend(["diverged".into(), num(*t), reason.clone()]),
        }
        rec.push(r.success.to_string());
        rec.extend(r.metrics.iter().map(|v| num(*v)));
        rec.push(num(r.effort));
        w.write_record(&rec)?;
    }
    w.into_inner().map_err(|e| anyhow::anyhow!("csv: {e}"))
}

/// Reads `samples.csv` of a URDF sweep's output directory, checking it against `l`.
fn read_rows(l: &UrdfSweepLayout, path: &Path) -> Result<Vec<Row>> {
    let where_ = path.display();
    let bytes = fs::read(path).map_err(|e| usage(format!("{where_}: cannot read: {e}")))?;
    let mut rd = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(bytes.as_slice());
    let expected = header(l);
    let got: Vec<String> = rd
        .headers()
        .map_err(|e| usage(format!("{where_}: {e}")))?
        .iter()
        .map(String::from)
        .collect();
    if got != expected {
        return Err(usage(format!(
            "{where_}: the columns do not match the sweep (expected {} columns starting {:?})",
            expected.len(),
            &expected[..expected.len().min(6)]
        )));
    }
    let nm = l.metric_columns().len();
    let total = l.sweep.total_samples();
    let mut rows = Vec::new();
    for (i, rec) in rd.records().enumerate() {
        let line = i + 2;
        let rec = rec.map_err(|e| usage(format!("{where_}: {e}")))?;
        let bad = |what: String| usage(format!("{where_}: line {line}: {what}"));
        let field = |j: usize| rec.get(j).unwrap_or("");
        let sample: u64 = field(0)
            .parse()
            .map_err(|_| bad(format!("sample {:?} is not an index", field(0))))?;
        if sample >= total {
            return Err(bad(format!("sample {sample} is beyond the sweep's {total} samples")));
        }
        let run = (0..l.runs.len())
            .find(|&p| l.run_name(p) == field(1))
            .ok_or_else(|| bad(format!("run {:?} is not a run of the sweep", field(1))))?;
        let mut j = 3;
        let mut values = Vec::with_capacity(l.sweep.vary.len());
        for (v, want) in l.sweep.vary.iter().zip(l.sweep.values(sample)) {
            let x = parse_num(field(j)).ok_or_else(|| bad(format!("`{}` = {:?} is not a number", v.key, field(j))))?;
            if x.to_bits() != want.to_bits() {
                return Err(bad(format!(
                    "`{}` = {x} differs from the sweep's value {want} for sample {sample}",
                    v.key
                )));
            }
            values.push(x);
            j += 1;
        }
        let diverged = match field(j) {
            "completed" => None,
            "diverged" => {
                let t = parse_num(field(j + 1)).ok_or_else(|| bad(format!("diverged_at {:?}", field(j + 1))))?;
                Some((t, field(j + 2).to_string()))
            }
            other => return Err(bad(format!("status {other:?} is not completed or diverged"))),
        };
        j += 3;
        let success = match field(j) {
            "true" => true,
            "false" => false,
            other => return Err(bad(format!("success {other:?} is not true or false"))),
        };
        j += 1;
        let mut metrics = Vec::with_capacity(nm);
        for k in 0..nm {
            metrics.push(parse_num(field(j + k)).ok_or_else(|| bad(format!("{:?} is not a number", field(j + k))))?);
        }
        j += nm;
        let effort = parse_num(field(j)).ok_or_else(|| bad(format!("effort {:?} is not a number", field(j))))?;
        rows.push(Row {
            sample,
            run,
            values,
            diverged,
            success,
            metrics,
            effort,
        });
    }
    Ok(rows)
}

/// The largest RMS error over the coordinates in the success window (NaN if the window
/// holds no step point).
fn worst_rms(l: &UrdfSweepLayout, r: &Row) -> f64 {
    let rms = l.success_rms(&r.metrics);
    if rms.iter().any(|x| x.is_nan()) {
        return f64::NAN;
    }
    rms.iter().copied().fold(f64::NEG_INFINITY, f64::max)
}

/// Per-run aggregates.
struct RunSummary {
    name: String,
    controller: &'static str,
    samples: usize,
    diverged: usize,
    successes: usize,
    ci: (f64, f64),
    worst: Vec<Option<f64>>,
    /// Per metric column (and effort last): the quantiles over completed samples.
    metrics: Vec<(String, Vec<Option<f64>>)>,
}

impl RunSummary {
    fn rate(&self) -> f64 {
        if self.samples == 0 {
            f64::NAN
        } else {
            self.successes as f64 / self.samples as f64
        }
    }
}

fn summarize(l: &UrdfSweepLayout, rows: &[Row]) -> Vec<RunSummary> {
    let cols = l.metric_columns();
    (0..l.runs.len())
        .map(|pos| {
            let mine: Vec<&Row> = rows.iter().filter(|r| r.run == pos).collect();
            let done: Vec<&Row> = mine.iter().copied().filter(|r| r.diverged.is_none()).collect();
            let successes = mine.iter().filter(|r| r.success).count();
            let mut metrics: Vec<(String, Vec<Option<f64>>)> = cols
                .iter()
                .enumerate()
                .map(|(j, c)| (c.clone(), quantiles(done.iter().map(|r| r.metrics[j]))))
                .collect();
            metrics.push(("effort".into(), quantiles(done.iter().map(|r| r.effort))));
            RunSummary {
                name: l.run_name(pos).to_string(),
                controller: l.run_controller(pos),
                samples: mine.len(),
                diverged: mine.len() - done.len(),
                successes,
                ci: wilson(successes, mine.len()),
                worst: quantiles(done.iter().map(|r| worst_rms(l, r))),
                metrics,
            }
        })
        .collect()
}

fn distinct_samples(rows: &[Row]) -> usize {
    let mut samples: Vec<u64> = rows.iter().map(|r| r.sample).collect();
    samples.dedup();
    samples.len()
}

fn summary_json(loaded: &Loaded, rows: &[Row], runs: &[RunSummary]) -> Value {
    let l = &loaded.layout;
    let sw = &l.sweep;
    let runs_json: Vec<Value> = runs
        .iter()
        .map(|r| {
            let mut metrics = Map::new();
            for (name, q) in &r.metrics {
                metrics.insert(name.clone(), qjson(q));
            }
            json!({
                "name": r.name,
                "controller": r.controller,
                "samples": r.samples,
                "completed": r.samples - r.diverged,
                "diverged": r.diverged,
                "successes": r.successes,
                "success_rate": if r.samples > 0 { json!(r.rate()) } else { Value::Null },
                "success_rate_ci95": [r.ci.0, r.ci.1],
                "worst_rms": qjson(&r.worst),
                "metrics": Value::Object(metrics),
            })
        })
        .collect();
    let vary: Vec<Value> = sw
        .vary
        .iter()
        .map(|v| json!({"key": v.key, "distribution": v.distribution.describe()}))
        .collect();
    json!({
        "sweep": sw.name,
        "description": sw.description,
        "scenario": l.base.name,
        "model": l.base.model.urdf,
        "coordinates": l.coordinates,
        "sweep_samples": sw.total_samples(),
        "samples": distinct_samples(rows),
        "seed": sw.seed,
        "threshold": sw.threshold,
        "success_window": sw.success_window,
        "success": "run completed and every coordinate's RMS error over success_window below threshold",
        "quantiles": "p5, p50, p95 and max over the completed samples (linear interpolation)",
        "worst_rms": "the largest of the coordinates' RMS errors over success_window",
        "units": {"error": "rad or m (prismatic joints)", "effort": "(N m)^2 s"},
        "vary": vary,
        "runs": runs_json,
    })
}

/// The headline table: one line per run.
fn headline_table(l: &UrdfSweepLayout, runs: &[RunSummary]) -> String {
    let w = &l.sweep.success_window;
    let mut s = format!(
        "| run | controller | samples | diverged | success rate (95 % CI) | worst RMS over {w} s: median | p95 | max |\n|---|---|---:|---:|---|---:|---:|---:|\n"
    );
    for r in runs {
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} ({}–{}) | {} | {} | {} |\n",
            r.name,
            r.controller,
            r.samples,
            r.diverged,
            pct(r.rate()),
            pct(r.ci.0),
            pct(r.ci.1),
            sig(r.worst[1]),
            sig(r.worst[2]),
            sig(r.worst[3]),
        ));
    }
    s
}

fn summary_md(l: &UrdfSweepLayout, rows: &[Row], runs: &[RunSummary], figures: &[String]) -> String {
    let sw = &l.sweep;
    let w = &sw.success_window;
    let mut s = format!("# Sweep `{}` of scenario `{}`\n\n", sw.name, l.base.name);
    if !sw.description.is_empty() {
        s.push_str(&format!("{}\n\n", sw.description));
    }
    let n = distinct_samples(rows);
    let total = sw.total_samples();
    if n as u64 == total {
        s.push_str(&format!("{}, seed {}.", plural(total as usize, "sample"), sw.seed));
    } else {
        s.push_str(&format!(
            "{n} of the sweep's {total} samples (one shard), seed {}.",
            sw.seed
        ));
    }
    s.push_str(&format!(
        " Robot `{}` ({} coordinates). A sample succeeds for a run when the run completed and every \
         coordinate's RMS error over window `{w}` is below {} (rad, or m for a prismatic joint). Quantiles \
         are over the completed samples; \"worst RMS\" is the largest of the coordinates' RMS errors over `{w}`.\n\n",
        l.base.model.urdf,
        l.n(),
        sw.threshold
    ));
    s.push_str("Varied:\n\n");
    for v in &sw.vary {
        s.push_str(&format!("- `{}`: {}\n", v.key, v.distribution.describe()));
    }
    s.push_str("\n## Success and worst-coordinate RMS error\n\n");
    s.push_str(&headline_table(l, runs));
    s.push_str(&format!(
        "\n## RMS error per joint over `{w}`: median / p95\n\n| joint | {} |\n|---|{}\n",
        runs.iter().map(|r| r.name.as_str()).collect::<Vec<_>>().join(" | "),
        "---:|".repeat(runs.len())
    ));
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
    if !figures.is_empty() {
        s.push_str("\n## Figures\n\n");
        for f in figures {
            s.push_str(&format!("- [`{f}`]({f})\n"));
        }
    }
    s.push_str("\nEvery quantile of every metric is in `summary.json`; every sample in `samples.csv`.\n");
    s
}

/// Writes `samples.csv`, the aggregates, the figures and the provenance files.
fn write_outputs(
    loaded: &Loaded,
    rows: &[Row],
    out: &mut OutputDir,
    shard: Option<(u64, u64)>,
    no_plots: bool,
) -> Result<Vec<String>> {
    let l = &loaded.layout;
    out.write("samples.csv", &csv_bytes(l, rows)?)?;
    let runs = summarize(l, rows);
    let mut text = serde_json::to_string_pretty(&summary_json(loaded, rows, &runs))?;
    text.push('\n');
    out.write("summary.json", text.as_bytes())?;
    let mut figures = Vec::new();
    if !no_plots {
        let specs: Vec<_> = l.runs.iter().map(|&k| &l.base.runs[k]).collect();
        let data = plots::FigureData::from_parts(
            &l.sweep,
            specs.iter().map(|r| r.name.clone()).collect(),
            specs.iter().map(|r| r.controller.name()).collect(),
            specs.iter().map(|r| r.disturbance || r.payload).collect(),
            rows.iter().map(|r| plots::Point {
                run: r.run,
                values: &r.values,
                worst_rms: if r.diverged.is_some() {
                    None
                } else {
                    Some(worst_rms(l, r))
                },
            }),
        );
        let (a, b) = rayon::join(
            || plots::draw_distribution(&data, &out.join("rms-distribution.png")),
            || plots::draw_variables(&data, &out.join("rms-vs-variables.png")),
        );
        a.context("figure rms-distribution.png")?;
        figures.push("rms-distribution.png".to_string());
        b.context("figure rms-vs-variables.png")?;
        figures.push("rms-vs-variables.png".to_string());
    }
    for f in &figures {
        out.record(f);
    }
    out.write("summary.md", summary_md(l, rows, &runs, &figures).as_bytes())?;
    out.write("sweep.toml", loaded.sweep_text.as_bytes())?;
    out.write("base-scenario.toml", loaded.base_text.as_bytes())?;
    let meta = json!({
        "format": FORMAT,
        "passim_version": env!("CARGO_PKG_VERSION"),
        "sweep": l.sweep.name,
        "sweep_file": loaded.sweep_file,
        "scenario_file": l.sweep.scenario,
        "inputs_hash": loaded.hash(),
        "model": l.base.model.urdf,
        "urdf_hash": loaded.urdf_hash,
        "coordinates": l.coordinates,
        "samples": l.sweep.total_samples(),
        "seed": l.sweep.seed,
        "runs": (0..l.runs.len()).map(|p| l.run_name(p).to_string()).collect::<Vec<_>>(),
        "vary": l.sweep.vary.iter().map(|v| v.key.clone()).collect::<Vec<_>>(),
        "shard": shard.map(|(k, n)| json!({"k": k, "n": n, "rule": format!("sample % {n} == {}", k - 1)})),
        "samples_here": distinct_samples(rows),
        "rows": rows.len(),
    });
    let mut text = serde_json::to_string_pretty(&meta)?;
    text.push('\n');
    out.write("sweep.json", text.as_bytes())?;
    let mut so = std::io::stdout().lock();
    so.write_all(headline_table(l, &runs).as_bytes())?;
    Ok(figures)
}

/// FNV-1a (64 bit) of a file's bytes.
fn bytes_hash(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("fnv1a64:{h:016x}")
}

/// Runs one simulation of the sweep: run `pos` of `plan` on the sample's scenario `sc`.
fn simulate(plan: &UrdfSweepPlan, sample: u64, values: &[f64], sc: &UrdfScenario, pos: usize) -> Result<Row> {
    let l = &plan.layout;
    let index = l.runs[pos];
    let mut obs = SampleObserver {
        metrics: DynMetricsObserver::new(&sc.file.metrics.windows, l.n()),
    };
    let outcome = sc
        .simulate(index, &mut obs)
        .with_context(|| format!("sample {sample}, run {}", l.run_name(pos)))?;
    let stats = obs.metrics.stats();
    Ok(Row {
        sample,
        run: pos,
        values: values.to_vec(),
        diverged: match outcome.status {
            Status::Completed => None,
            Status::Diverged { t, reason } => Some((t, crate::urdf_study::reason_text(sc, &reason))),
        },
        success: l.succeeded(&outcome.status, &stats),
        metrics: l.metric_values(&stats),
        effort: obs.metrics.effort(),
    })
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
        sweep_text,
        base_text,
        sweep_file: Path::new(&sweep_name)
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
        urdf_hash: bytes_hash(&urdf_bytes),
    };
    let total = plan.total_samples();
    let samples: Vec<u64> = match shard {
        None => (0..total).collect(),
        Some((k, n)) => (k - 1..total).step_by(n as usize).collect(),
    };
    let start = Instant::now();
    // Every sample's scenario first, so that an invalid sample stops the sweep before any
    // simulation (and the error is the first invalid sample's, whatever the threads).
    let scenarios: Vec<Result<(Vec<f64>, UrdfScenario), passim::SweepError>> =
        pool.install(|| samples.par_iter().map(|&k| plan.scenario(k)).collect());
    let mut built = Vec::with_capacity(scenarios.len());
    for s in scenarios {
        built.push(s.map_err(|e| usage(e.to_string()))?);
    }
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
    let bar = if std::io::stderr().is_terminal() {
        ProgressBar::with_draw_target(Some(pairs.len() as u64), ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{bar:40.cyan/blue} {pos}/{len} runs  {elapsed_precise} elapsed, ETA {eta_precise}",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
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
    let figures = pool.install(|| write_outputs(&loaded, &rows, &mut dir, shard, no_plots))?;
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

/// What one input directory of `passim merge` holds.
struct Shard {
    dir: PathBuf,
    loaded: Loaded,
    rows: Vec<Row>,
}

fn read_shard(dir: &Path) -> Result<Shard> {
    let d = dir.display();
    if !dir.is_dir() {
        return Err(usage(format!("{d}: not a directory")));
    }
    let read = |name: &str| {
        fs::read_to_string(dir.join(name))
            .map_err(|e| usage(format!("{d}: not a sweep output directory: cannot read {name}: {e}")))
    };
    let meta_text = read("sweep.json")?;
    let meta: Value =
        serde_json::from_str(&meta_text).map_err(|e| usage(format!("{d}/sweep.json: not valid JSON: {e}")))?;
    if meta.get("format").and_then(Value::as_str) != Some(FORMAT) {
        return Err(usage(format!(
            "{d}/sweep.json: not written by passim sweep (format {FORMAT})"
        )));
    }
    let version = meta.get("passim_version").and_then(Value::as_str).unwrap_or("?");
    if version != env!("CARGO_PKG_VERSION") {
        return Err(usage(format!(
            "{d}: written by passim {version}, this is passim {}; rerun the shard with one version",
            env!("CARGO_PKG_VERSION")
        )));
    }
    let sweep_text = read("sweep.toml")?;
    let base_text = read("base-scenario.toml")?;
    let sweep_name = format!("{d}/sweep.toml");
    let base_name = format!("{d}/base-scenario.toml");
    if meta.get("inputs_hash").and_then(Value::as_str) != Some(inputs_hash(&sweep_text, &base_text).as_str()) {
        return Err(usage(format!(
            "{d}: sweep.toml or base-scenario.toml was changed after the sweep (their hash differs from sweep.json)"
        )));
    }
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
    let layout =
        UrdfSweepLayout::new(sweep, &sweep_name, base, &base_name, coordinates).map_err(|e| usage(e.to_string()))?;
    let loaded = Loaded {
        layout,
        sweep_text,
        base_text,
        sweep_file: meta
            .get("sweep_file")
            .and_then(Value::as_str)
            .unwrap_or("sweep.toml")
            .to_string(),
        urdf_hash,
    };
    let rows = read_rows(&loaded.layout, &dir.join("samples.csv"))?;
    Ok(Shard {
        dir: dir.to_path_buf(),
        loaded,
        rows,
    })
}

/// `passim merge` of the output directories of a URDF sweep's shards.
pub fn run_merge(dirs: &[PathBuf], out: &Path, force: bool, no_plots: bool) -> Result<()> {
    let start = Instant::now();
    let mut shards = Vec::with_capacity(dirs.len());
    let mut seen_dirs = std::collections::BTreeSet::new();
    for d in dirs {
        if !seen_dirs.insert(fs::canonicalize(d).unwrap_or_else(|_| d.clone())) {
            return Err(usage(format!("{}: given twice", d.display())));
        }
        shards.push(read_shard(d)?);
    }
    let first = &shards[0];
    for s in &shards[1..] {
        let what = if s.loaded.sweep_text != first.loaded.sweep_text {
            Some("sweep.toml differs")
        } else if s.loaded.base_text != first.loaded.base_text {
            Some("base-scenario.toml differs")
        } else if s.loaded.urdf_hash != first.loaded.urdf_hash {
            Some("they were simulated on different URDF files")
        } else if s.loaded.layout.coordinates != first.loaded.layout.coordinates {
            Some("their robots' coordinates differ")
        } else {
            None
        };
        if let Some(what) = what {
            return Err(usage(format!(
                "{} and {} come from different sweeps ({what}); merge only the shards of one sweep",
                first.dir.display(),
                s.dir.display()
            )));
        }
    }
    let l = &first.loaded.layout;
    let nruns = l.runs.len();
    let total = l.sweep.total_samples();
    let mut seen: BTreeMap<(u64, usize), usize> = BTreeMap::new();
    for (si, s) in shards.iter().enumerate() {
        for r in &s.rows {
            if let Some(prev) = seen.insert((r.sample, r.run), si) {
                let where_ = if prev == si {
                    format!("twice in {}/samples.csv", s.dir.display())
                } else {
                    format!("in both {} and {}", shards[prev].dir.display(), s.dir.display())
                };
                return Err(usage(format!(
                    "sample {} of run {} is {where_}: the shards overlap",
                    r.sample,
                    l.run_name(r.run)
                )));
            }
        }
    }
    let expected = total as usize * nruns;
    if seen.len() != expected {
        let mut missing = Vec::new();
        let mut count = 0u64;
        for k in 0..total {
            if (0..nruns).any(|p| !seen.contains_key(&(k, p))) {
                count += 1;
                if missing.len() < 8 {
                    missing.push(k.to_string());
                }
            }
        }
        return Err(usage(format!(
            "{count} of the sweep's {total} samples are missing (e.g. {}{}): merge every shard of the sweep",
            missing.join(", "),
            if count > missing.len() as u64 { ", …" } else { "" }
        )));
    }
    let mut rows: Vec<Row> = Vec::with_capacity(expected);
    let loaded = {
        let mut shards = shards;
        for s in &mut shards {
            rows.append(&mut s.rows);
        }
        shards.swap_remove(0).loaded
    };
    rows.sort_by_key(|r| (r.sample, r.run));
    let mut dir = OutputDir::prepare(out, force)?;
    let figures = write_outputs(&loaded, &rows, &mut dir, None, no_plots)?;
    dir.finish()?;
    eprintln!(
        "passim: merged {}: {} × {} in {:.1} s; wrote samples.csv, summary.json, summary.md and {} to {}",
        if dirs.len() == 1 {
            "1 directory".to_string()
        } else {
            format!("{} directories", dirs.len())
        },
        plural(total as usize, "sample"),
        plural(nruns, "run"),
        start.elapsed().as_secs_f64(),
        plural(figures.len(), "figure"),
        out.display()
    );
    Ok(())
}
