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

pub(crate) mod plots;

use std::collections::BTreeMap;
use std::fs;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::output::plural;
use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use passim::{Controller, MetricsObserver, Scenario, Status, Sweep, SweepPlan};
use rayon::prelude::*;
use serde_json::{json, Map, Value};

use crate::manifest::OutputDir;
use crate::usage;

/// Names of the coordinates in column names, in `η` order.
const COORDS: [&str; 4] = ["theta_r", "theta_l", "theta_1", "theta_2"];
/// The coordinates as text for readers: the wheels as R and L (θl reads as θ1).
const COORD_LABELS: [&str; 4] = ["θ_R", "θ_L", "θ1", "θ2"];
/// The quantiles of the aggregates, and their names.
pub(crate) const QUANTILES: [(&str, f64); 4] = [("p5", 0.05), ("p50", 0.5), ("p95", 0.95), ("max", 1.0)];
/// Identifies the layout of a sweep output directory.
pub(crate) const FORMAT: &str = "passim-sweep-1";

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

/// FNV-1a (64 bit) of the inputs, to recognise shards of the same sweep.
pub(crate) fn inputs_hash(sweep_text: &str, base_text: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in sweep_text.bytes().chain([0u8]).chain(base_text.bytes()) {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("fnv1a64:{h:016x}")
}

/// A loaded sweep: the plan and the texts it came from.
struct Loaded {
    plan: SweepPlan,
    sweep_text: String,
    base_text: String,
    sweep_file: String,
}

impl Loaded {
    fn hash(&self) -> String {
        inputs_hash(&self.sweep_text, &self.base_text)
    }
}

fn load(sweep_text: String, sweep_name: &str, base_text: String, base_name: &str) -> Result<Loaded> {
    let sweep = Sweep::from_toml(&sweep_text, sweep_name).map_err(|e| usage(e.to_string()))?;
    let base = Scenario::from_toml(&base_text, base_name).map_err(|e| usage(e.to_string()))?;
    let plan = SweepPlan::new(sweep, sweep_name, base, base_name).map_err(|e| usage(e.to_string()))?;
    let sweep_file = Path::new(sweep_name)
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    Ok(Loaded {
        plan,
        sweep_text,
        base_text,
        sweep_file,
    })
}

/// One (sample, run) result: a row of `samples.csv`.
#[derive(Clone, Debug, PartialEq)]
struct Row {
    sample: u64,
    /// Position in `plan.runs`.
    run: usize,
    values: Vec<f64>,
    /// Time and reason of a divergence.
    diverged: Option<(f64, String)>,
    success: bool,
    /// Per metric window: RMS of the four coordinates, then max |e| of the four.
    metrics: Vec<f64>,
    effort: f64,
}

fn run_name(plan: &SweepPlan, pos: usize) -> &str {
    &plan.base.runs[plan.runs[pos]].name
}

fn run_controller(plan: &SweepPlan, pos: usize) -> &'static str {
    plan.base.runs[plan.runs[pos]].controller.name()
}

/// Whether the sweep records the drift of the adaptive estimates: when a run of the base
/// scenario has `sensors = true` (a study of the robot as it really is).
fn has_drift(plan: &SweepPlan) -> bool {
    plan.base.runs.iter().any(|r| r.sensors)
}

/// The drift columns, after the windows' (see [`passim::DriftObserver`]): the slope of
/// `‖α̂(t)‖` over the last metric window, the largest `‖α̂‖` and `‖τ̂_p‖` (empty for runs
/// without estimates).
const DRIFT_COLUMNS: [&str; 3] = ["alpha_hat_drift", "alpha_hat_max", "tau_hat_max"];

/// The metric columns (after the fixed ones), in row order.
fn metric_columns(plan: &SweepPlan) -> Vec<String> {
    let mut cols = Vec::new();
    for w in &plan.base.metrics.windows {
        for kind in ["rms", "max"] {
            for c in COORDS {
                cols.push(format!("{kind}_{}_{c}", w.name));
            }
        }
    }
    if has_drift(plan) {
        cols.extend(DRIFT_COLUMNS.map(String::from));
    }
    cols
}

/// The metrics and the drift of the estimates, from one run.
struct SampleObserver {
    metrics: MetricsObserver,
    drift: Option<passim::DriftObserver>,
}

impl passim::Observer for SampleObserver {
    fn observe(&mut self, r: &passim::Record) {
        if let Some(d) = &mut self.drift {
            d.observe(r);
        }
    }
    fn observe_step(&mut self, p: &passim::StepPoint) {
        self.metrics.observe_step(p);
    }
    // Step points only feed the metrics: the batched kernel may compute them lane-wise.
    fn step_metrics(&mut self) -> Option<&mut MetricsObserver> {
        Some(&mut self.metrics)
    }
}

fn header(plan: &SweepPlan) -> Vec<String> {
    let mut h: Vec<String> = ["sample", "run", "controller"].map(String::from).to_vec();
    h.extend(plan.sweep.vary.iter().map(|v| v.key.clone()));
    h.extend(["status", "diverged_at", "reason", "success"].map(String::from));
    h.extend(metric_columns(plan));
    h.push("effort".into());
    h
}

/// Shortest round-trip text; empty for NaN (a window the run never reached).
pub(crate) fn num(v: f64) -> String {
    if v.is_nan() {
        String::new()
    } else {
        format!("{v}")
    }
}

pub(crate) fn parse_num(s: &str) -> Option<f64> {
    if s.is_empty() {
        Some(f64::NAN)
    } else {
        s.parse().ok()
    }
}

fn csv_bytes(plan: &SweepPlan, rows: &[Row]) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(header(plan))?;
    let mut rec: Vec<String> = Vec::new();
    for r in rows {
        rec.clear();
        rec.push(r.sample.to_string());
        rec.push(run_name(plan, r.run).to_string());
        rec.push(run_controller(plan, r.run).to_string());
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

/// Reads `samples.csv` of a sweep output directory, checking it against `plan`.
fn read_rows(plan: &SweepPlan, path: &Path) -> Result<Vec<Row>> {
    let where_ = path.display();
    let bytes = fs::read(path).map_err(|e| usage(format!("{where_}: cannot read: {e}")))?;
    let mut rd = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(bytes.as_slice());
    let expected = header(plan);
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
    let nv = plan.sweep.vary.len();
    let nm = metric_columns(plan).len();
    let total = plan.total_samples();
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
        let run = plan
            .runs
            .iter()
            .position(|&k| plan.base.runs[k].name == field(1))
            .ok_or_else(|| bad(format!("run {:?} is not a run of the sweep", field(1))))?;
        let mut j = 3;
        let mut values = Vec::with_capacity(nv);
        let expected_values = plan.values(sample);
        for (v, want) in plan.sweep.vary.iter().zip(&expected_values) {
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

/// Quantile `p` of sorted finite values (linear interpolation between order statistics,
/// "type 7", numpy's default).
fn quantile(sorted: &[f64], p: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let h = (sorted.len() - 1) as f64 * p;
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(sorted.len() - 1);
    Some(sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo]))
}

pub(crate) fn quantiles(values: impl Iterator<Item = f64>) -> Vec<Option<f64>> {
    let mut v: Vec<f64> = values.filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    QUANTILES.iter().map(|(_, p)| quantile(&v, *p)).collect()
}

/// Wilson score interval (95 %) of `k` successes out of `n`.
pub(crate) fn wilson(k: usize, n: usize) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let (k, n) = (k as f64, n as f64);
    let z = 1.959_963_984_540_054_f64;
    let p = k / n;
    let d = 1.0 + z * z / n;
    let c = (p + z * z / (2.0 * n)) / d;
    let h = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt() / d;
    // The bounds are exactly 0 and 1 at k = 0 and k = n (rounding aside).
    let lo = if k == 0.0 { 0.0 } else { (c - h).max(0.0) };
    let hi = if k == n { 1.0 } else { (c + h).min(1.0) };
    (lo, hi)
}

/// The largest RMS error over the coordinates in the success window (NaN if the window
/// holds no record).
fn worst_rms(plan: &SweepPlan, r: &Row) -> f64 {
    let base = plan.window * 8;
    let rms = &r.metrics[base..base + 4];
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

fn summarize(plan: &SweepPlan, rows: &[Row]) -> Vec<RunSummary> {
    let cols = metric_columns(plan);
    (0..plan.runs.len())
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
                name: run_name(plan, pos).to_string(),
                controller: run_controller(plan, pos),
                samples: mine.len(),
                diverged: mine.len() - done.len(),
                successes,
                ci: wilson(successes, mine.len()),
                worst: quantiles(done.iter().map(|r| worst_rms(plan, r))),
                metrics,
            }
        })
        .collect()
}

pub(crate) fn qjson(q: &[Option<f64>]) -> Value {
    let mut m = Map::new();
    for ((name, _), v) in QUANTILES.iter().zip(q) {
        m.insert(name.to_string(), v.map_or(Value::Null, |x| json!(x)));
    }
    Value::Object(m)
}

fn distinct_samples(rows: &[Row]) -> usize {
    let mut n = 0;
    let mut last = None;
    for r in rows {
        if last != Some(r.sample) {
            n += 1;
            last = Some(r.sample);
        }
    }
    n
}

fn summary_json(plan: &SweepPlan, rows: &[Row], runs: &[RunSummary]) -> Value {
    let sw = &plan.sweep;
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
        "scenario": plan.base.name,
        "model": plan.base.model.name.name(),
        "sweep_samples": plan.total_samples(),
        "samples": distinct_samples(rows),
        "seed": sw.seed,
        "threshold": sw.threshold,
        "success_window": sw.success_window,
        "success": "run completed and every coordinate's RMS error over success_window below threshold",
        "quantiles": "p5, p50, p95 and max over the completed samples (linear interpolation)",
        "worst_rms": "the largest of the four coordinates' RMS errors over success_window",
        "units": {"error": "rad", "effort": "N^2 m^2 s"},
        "vary": vary,
        "runs": runs_json,
    })
}

/// Three significant digits, for tables.
pub(crate) fn sig(v: Option<f64>) -> String {
    match v {
        None => "–".into(),
        Some(0.0) => "0".into(),
        Some(x) if x.is_finite() => {
            let e = x.abs().log10().floor();
            if (-3.0..6.0).contains(&e) {
                let decimals = (2.0 - e).max(0.0) as usize;
                format!("{x:.decimals$}")
            } else {
                format!("{x:.2e}")
            }
        }
        Some(x) => x.to_string(),
    }
}

pub(crate) fn pct(x: f64) -> String {
    if x.is_finite() {
        format!("{:.1} %", 100.0 * x)
    } else {
        "–".into()
    }
}

/// The headline table: one line per run.
fn headline_table(plan: &SweepPlan, runs: &[RunSummary]) -> String {
    let w = &plan.sweep.success_window;
    let mut s = format!(
        "| run | controller | samples | diverged | success rate (95 % CI) | worst RMS over {w} s: median [rad] | p95 [rad] | max [rad] |\n|---|---|---:|---:|---|---:|---:|---:|\n"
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

fn summary_md(plan: &SweepPlan, rows: &[Row], runs: &[RunSummary], figures: &[String]) -> String {
    let sw = &plan.sweep;
    let w = &sw.success_window;
    let mut s = format!("# Sweep `{}` of scenario `{}`\n\n", sw.name, plan.base.name);
    if !sw.description.is_empty() {
        s.push_str(&format!("{}\n\n", sw.description));
    }
    let n = distinct_samples(rows);
    let total = plan.total_samples();
    if n as u64 == total {
        s.push_str(&format!("{}, seed {}.", plural(total as usize, "sample"), sw.seed));
    } else {
        s.push_str(&format!(
            "{n} of the sweep's {total} samples (one shard), seed {}.",
            sw.seed
        ));
    }
    s.push_str(&format!(
        " A sample succeeds for a run when the run completed and every coordinate's RMS error \
         over window `{w}` is below {} rad. Quantiles are over the completed samples; \
         \"worst RMS\" is the largest of the four coordinates' RMS errors over `{w}` (rad).\n\n",
        sw.threshold
    ));
    s.push_str("Varied:\n\n");
    for v in &sw.vary {
        s.push_str(&format!("- `{}`: {}\n", v.key, v.distribution.describe()));
    }
    s.push_str("\n## Success and worst-coordinate RMS error\n\n");
    s.push_str(&headline_table(plan, runs));
    s.push_str(&format!(
        "\n## RMS error per coordinate over `{w}` (rad): median / p95\n\n| run | {} | effort median [N²m²s] |\n|---|---:|---:|---:|---:|---:|\n",
        COORD_LABELS.join(" | ")
    ));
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
    if has_drift(plan) {
        let k = metric_columns(plan).len() - DRIFT_COLUMNS.len();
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
    let plan = &loaded.plan;
    out.write("samples.csv", &csv_bytes(plan, rows)?)?;
    let runs = summarize(plan, rows);
    let mut text = serde_json::to_string_pretty(&summary_json(plan, rows, &runs))?;
    text.push('\n');
    out.write("summary.json", text.as_bytes())?;
    let mut figures = Vec::new();
    if !no_plots {
        let data = plots::FigureData::new(
            plan,
            rows.iter().map(|r| plots::Point {
                run: r.run,
                values: &r.values,
                worst_rms: if r.diverged.is_some() {
                    None
                } else {
                    Some(worst_rms(plan, r))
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
    out.write("summary.md", summary_md(plan, rows, &runs, &figures).as_bytes())?;
    out.write("sweep.toml", loaded.sweep_text.as_bytes())?;
    out.write("base-scenario.toml", loaded.base_text.as_bytes())?;
    let meta = json!({
        "format": FORMAT,
        "passim_version": env!("CARGO_PKG_VERSION"),
        "sweep": plan.sweep.name,
        "sweep_file": loaded.sweep_file,
        "scenario_file": plan.sweep.scenario,
        "inputs_hash": loaded.hash(),
        "samples": plan.total_samples(),
        "seed": plan.sweep.seed,
        "runs": plan.runs.iter().map(|&k| plan.base.runs[k].name.clone()).collect::<Vec<_>>(),
        "vary": plan.sweep.vary.iter().map(|v| v.key.clone()).collect::<Vec<_>>(),
        "shard": shard.map(|(k, n)| json!({"k": k, "n": n, "rule": format!("sample % {n} == {}", k - 1)})),
        "samples_here": distinct_samples(rows),
        "rows": rows.len(),
    });
    let mut text = serde_json::to_string_pretty(&meta)?;
    text.push('\n');
    out.write("sweep.json", text.as_bytes())?;
    let mut so = std::io::stdout().lock();
    so.write_all(headline_table(plan, &runs).as_bytes())?;
    Ok(figures)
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
    let samples: Vec<u64> = match shard {
        None => (0..total).collect(),
        Some((k, n)) => (k - 1..total).step_by(n as usize).collect(),
    };
    let start = Instant::now();
    // Every sample's scenario first, so that an invalid sample stops the sweep before any
    // simulation (and the error is the first invalid sample's, whatever the threads).
    let scenarios: Vec<Result<(Vec<f64>, Scenario), passim::SweepError>> =
        pool.install(|| samples.par_iter().map(|&k| plan.scenario(k)).collect());
    let mut built = Vec::with_capacity(scenarios.len());
    for s in scenarios {
        built.push(s.map_err(|e| usage(e.to_string()))?);
    }
    let mut dir = OutputDir::prepare(&args.out, args.force)?;
    let nruns = plan.runs.len();
    let pairs: Vec<(usize, usize)> = (0..built.len()).flat_map(|i| (0..nruns).map(move |r| (i, r))).collect();
    let shard_text = shard.map_or(String::new(), |(k, n)| format!(", shard {k}/{n}"));
    eprintln!(
        "passim: sweep `{}` on scenario `{}`: {} of {}{shard_text} × {} = {}",
        plan.sweep.name,
        plan.base.name,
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
    // Runs of one base run in groups of up to `lanes` samples, simulated together by the
    // batched kernel where it covers them (each run's result is the scalar loop's, bit for
    // bit); rows are put back in sample then run order.
    let lanes = width.lanes();
    let mut jobs: Vec<Vec<(usize, usize)>> = Vec::new();
    for pos in 0..nruns {
        let column: Vec<(usize, usize)> = (0..built.len()).map(|i| (i, pos)).collect();
        jobs.extend(column.chunks(lanes).map(<[_]>::to_vec));
    }
    let mut rows: Vec<Row> = pool.install(|| {
        jobs.par_iter()
            .flat_map_iter(|job| {
                let runs: Vec<(&Scenario, usize)> = job.iter().map(|&(i, pos)| (&built[i].1, plan.runs[pos])).collect();
                let mut observers: Vec<SampleObserver> = job
                    .iter()
                    .map(|&(i, _)| {
                        let sc = &built[i].1;
                        let from = sc.metrics.windows.last().map_or(0.0, |w| w.start);
                        SampleObserver {
                            metrics: MetricsObserver::new(&sc.metrics.windows),
                            drift: has_drift(plan).then(|| passim::DriftObserver::new(from)),
                        }
                    })
                    .collect();
                let outcomes = passim::simulate_runs(width, &runs, &mut observers);
                bar.inc(job.len() as u64);
                job.iter()
                    .zip(outcomes)
                    .zip(observers)
                    .map(|((&(i, pos), outcome), obs)| {
                        let values = &built[i].0;
                        let m = obs.metrics;
                        let stats = m.stats();
                        let success = plan.succeeded(&outcome.status, &stats);
                        let mut metrics = Vec::with_capacity(stats.len() * 8 + 3);
                        for w in &stats {
                            metrics.extend(w.rms);
                            metrics.extend(w.max_abs);
                        }
                        if let Some(d) = obs.drift {
                            let (a, t) = d.maxima();
                            metrics.extend([d.alpha_hat_drift(), a, t]);
                        }
                        Row {
                            sample: samples[i],
                            run: pos,
                            values: values.clone(),
                            diverged: match outcome.status {
                                Status::Completed => None,
                                Status::Diverged { t, reason } => Some((t, reason.to_string())),
                            },
                            success,
                            metrics,
                            effort: m.effort(),
                        }
                    })
                    .collect::<Vec<_>>()
            })
            .collect()
    });
    rows.sort_by_key(|r| (r.sample, r.run));
    bar.finish_and_clear();
    let sim_time = start.elapsed().as_secs_f64();
    let figures = pool.install(|| write_outputs(&loaded, &rows, &mut dir, shard, args.no_plots))?;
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
    let loaded = load(
        sweep_text,
        &format!("{d}/sweep.toml"),
        base_text,
        &format!("{d}/base-scenario.toml"),
    )?;
    if meta.get("inputs_hash").and_then(Value::as_str) != Some(loaded.hash().as_str()) {
        return Err(usage(format!(
            "{d}: sweep.toml or base-scenario.toml was changed after the sweep (their hash differs from sweep.json)"
        )));
    }
    let mut loaded = loaded;
    // The name defaults to the original file's stem, not to that of the copy.
    if let Some(name) = meta.get("sweep").and_then(Value::as_str) {
        loaded.plan.sweep.name = name.to_string();
    }
    loaded.sweep_file = meta
        .get("sweep_file")
        .and_then(Value::as_str)
        .unwrap_or("sweep.toml")
        .to_string();
    let rows = read_rows(&loaded.plan, &dir.join("samples.csv"))?;
    Ok(Shard {
        dir: dir.to_path_buf(),
        loaded,
        rows,
    })
}

/// `passim merge`.
pub fn run_merge(args: &MergeArgs) -> Result<()> {
    if crate::urdf_sweep::is_urdf_sweep_dir(&args.dirs[0]) {
        return crate::urdf_sweep::run_merge(&args.dirs, &args.out, args.force, args.no_plots);
    }
    let start = Instant::now();
    let mut shards = Vec::with_capacity(args.dirs.len());
    let mut dirs = std::collections::BTreeSet::new();
    for d in &args.dirs {
        if !dirs.insert(fs::canonicalize(d).unwrap_or_else(|_| d.clone())) {
            return Err(usage(format!("{}: given twice", d.display())));
        }
        shards.push(read_shard(d)?);
    }
    let first = &shards[0];
    for s in &shards[1..] {
        if s.loaded.hash() != first.loaded.hash() {
            let what = if s.loaded.sweep_text != first.loaded.sweep_text {
                "sweep.toml"
            } else {
                "base-scenario.toml"
            };
            return Err(usage(format!(
                "{} and {} come from different sweeps ({what} differs); merge only the shards of one sweep",
                first.dir.display(),
                s.dir.display()
            )));
        }
    }
    let plan = &first.loaded.plan;
    let nruns = plan.runs.len();
    let total = plan.total_samples();
    // (sample, run position) → (shard, row index)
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
                    run_name(plan, r.run)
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
    let mut dir = OutputDir::prepare(&args.out, args.force)?;
    let figures = write_outputs(&loaded, &rows, &mut dir, None, args.no_plots)?;
    dir.finish()?;
    eprintln!(
        "passim: merged {}: {} × {} in {:.1} s; wrote samples.csv, summary.json, summary.md and {} to {}",
        if args.dirs.len() == 1 {
            "1 directory".to_string()
        } else {
            format!("{} directories", args.dirs.len())
        },
        plural(total as usize, "sample"),
        plural(nruns, "run"),
        start.elapsed().as_secs_f64(),
        plural(figures.len(), "figure"),
        args.out.display()
    );
    Ok(())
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

    #[test]
    fn quantiles_interpolate() {
        let v = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(quantile(&v, 0.5), Some(3.0));
        assert_eq!(quantile(&v, 1.0), Some(5.0));
        assert_eq!(quantile(&v, 0.0), Some(1.0));
        assert!((quantile(&v, 0.05).unwrap() - 1.2).abs() < 1e-12);
        assert_eq!(quantile(&[], 0.5), None);
        let q = quantiles([f64::NAN, 2.0, 1.0].into_iter());
        assert_eq!(q[1], Some(1.5));
    }

    #[test]
    fn wilson_interval() {
        let (lo, hi) = wilson(50, 100);
        assert!((lo - 0.4038).abs() < 1e-3 && (hi - 0.5962).abs() < 1e-3, "{lo} {hi}");
        assert_eq!(wilson(0, 10).0, 0.0);
        assert_eq!(wilson(10, 10).1, 1.0);
    }

    #[test]
    fn numbers_round_trip() {
        for v in [0.1, 1e-20, 123456.789, -0.0, 5e300, f64::INFINITY] {
            assert_eq!(parse_num(&num(v)).unwrap().to_bits(), v.to_bits());
        }
        assert!(parse_num(&num(f64::NAN)).unwrap().is_nan());
    }
}
