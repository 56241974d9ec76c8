//! The output directory of a sweep, whatever its base scenario (one of the paper's models or
//! a URDF robot): the rows of `samples.csv`, their aggregates in `summary.json` and
//! `summary.md`, the figures, the provenance files, and `passim merge` of the shards.
//!
//! Every sweep writes the same files with the same columns and the same statistics; the
//! metric columns are the layout's ([`passim::study::SweepLayout`]), and the few texts that are the
//! robot's (the coordinates' units, the tables per coordinate, what `sweep.json` records to
//! recognise shards of one sweep) are [`Loaded`]'s.

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::time::Instant;

use passim::SweepError;
use rayon::prelude::*;
use serde_json::{json, Map, Value};

use super::{plots, Loaded, SweepWritten};
use crate::manifest::OutputDir;
use crate::output::plural;
use crate::{usage, Context, Result};

/// The quantiles of the aggregates, and their names.
pub(crate) const QUANTILES: [(&str, f64); 4] = [("p5", 0.05), ("p50", 0.5), ("p95", 0.95), ("max", 1.0)];
/// Identifies the layout of a sweep output directory.
pub(crate) const FORMAT: &str = "passim-sweep-1";

/// FNV-1a (64 bit) of the inputs, to recognise shards of the same sweep.
pub(crate) fn inputs_hash(sweep_text: &str, base_text: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in sweep_text.bytes().chain([0u8]).chain(base_text.bytes()) {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("fnv1a64:{h:016x}")
}

/// The input files of a sweep, copied verbatim into its output directory.
pub(crate) struct Texts {
    pub(crate) sweep_text: String,
    pub(crate) base_text: String,
    /// The sweep file's name (without directories), as `sweep.json` records it.
    pub(crate) sweep_file: String,
}

impl Texts {
    pub(crate) fn hash(&self) -> String {
        inputs_hash(&self.sweep_text, &self.base_text)
    }
}

/// The name of `path` without its directories, or nothing.
pub(crate) fn file_name(path: &str) -> String {
    Path::new(path)
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// One (sample, run) result: a row of `samples.csv` (its metrics in the order of
/// [`passim::study::SweepLayout::metric_columns`]).
pub(crate) use passim::study::SweepRow as Row;

fn header(k: &Loaded) -> Vec<String> {
    let mut h: Vec<String> = ["sample", "run", "controller"].map(String::from).to_vec();
    h.extend(k.layout.sweep.vary.iter().map(|v| v.key.clone()));
    h.extend(["status", "diverged_at", "reason", "success"].map(String::from));
    h.extend(k.layout.metric_columns());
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

fn csv_bytes(k: &Loaded, rows: &[Row]) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(header(k))?;
    let mut rec: Vec<String> = Vec::new();
    for r in rows {
        rec.clear();
        rec.push(r.sample.to_string());
        rec.push(k.layout.run_name(r.run).to_string());
        rec.push(k.layout.run_controller(r.run).to_string());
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
    w.into_inner()
        .map_err(|e| crate::OutputError::Failed(format!("csv: {e}")))
}

/// Reads `samples.csv` of a sweep output directory, checking it against `k`.
fn read_rows(k: &Loaded, path: &Path) -> Result<Vec<Row>> {
    let where_ = path.display();
    let bytes = fs::read(path).map_err(|e| usage(format!("{where_}: cannot read: {e}")))?;
    let mut rd = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(bytes.as_slice());
    let expected = header(k);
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
    let sweep = &k.layout.sweep;
    let nm = k.layout.metric_columns().len();
    let total = sweep.total_samples();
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
        let run = (0..k.layout.runs.len())
            .find(|&p| k.layout.run_name(p) == field(1))
            .ok_or_else(|| bad(format!("run {:?} is not a run of the sweep", field(1))))?;
        let mut j = 3;
        let mut values = Vec::with_capacity(sweep.vary.len());
        for (v, want) in sweep.vary.iter().zip(sweep.values(sample)) {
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
        for m in 0..nm {
            metrics.push(parse_num(field(j + m)).ok_or_else(|| bad(format!("{:?} is not a number", field(j + m))))?);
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
fn worst_rms(k: &Loaded, r: &Row) -> f64 {
    let rms = k.layout.success_rms(&r.metrics);
    if rms.iter().any(|x| x.is_nan()) {
        return f64::NAN;
    }
    rms.iter().copied().fold(f64::NEG_INFINITY, f64::max)
}

/// Per-run aggregates.
pub(crate) struct RunSummary {
    pub(crate) name: String,
    pub(crate) controller: &'static str,
    pub(crate) samples: usize,
    pub(crate) diverged: usize,
    pub(crate) successes: usize,
    pub(crate) ci: (f64, f64),
    pub(crate) worst: Vec<Option<f64>>,
    /// Per metric column (and effort last): the quantiles over completed samples.
    pub(crate) metrics: Vec<(String, Vec<Option<f64>>)>,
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

fn summarize(k: &Loaded, rows: &[Row]) -> Vec<RunSummary> {
    let cols = k.layout.metric_columns();
    (0..k.layout.runs.len())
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
                name: k.layout.run_name(pos).to_string(),
                controller: k.layout.run_controller(pos),
                samples: mine.len(),
                diverged: mine.len() - done.len(),
                successes,
                ci: wilson(successes, mine.len()),
                worst: quantiles(done.iter().map(|r| worst_rms(k, r))),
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

/// Number of distinct samples of rows in sample order.
fn distinct_samples(rows: &[Row]) -> usize {
    let mut samples: Vec<u64> = rows.iter().map(|r| r.sample).collect();
    samples.dedup();
    samples.len()
}

/// `value` (an object) with `fields` set. serde_json's objects keep their keys sorted, so
/// where a field is set does not change the text.
fn with_fields(mut value: Value, fields: Vec<(&'static str, Value)>) -> Value {
    let object = value.as_object_mut().expect("a JSON object");
    for (key, v) in fields {
        object.insert(key.to_string(), v);
    }
    value
}

fn summary_json(k: &Loaded, rows: &[Row], runs: &[RunSummary]) -> Value {
    let sw = &k.layout.sweep;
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
    let common = json!({
        "sweep": sw.name,
        "description": sw.description,
        "scenario": k.layout.base.name(),
        "sweep_samples": sw.total_samples(),
        "samples": distinct_samples(rows),
        "seed": sw.seed,
        "threshold": sw.threshold,
        "success_window": sw.success_window,
        "success": "run completed and every coordinate's RMS error over success_window below threshold",
        "quantiles": "p5, p50, p95 and max over the completed samples (linear interpolation)",
        "vary": vary,
        "runs": runs_json,
    });
    with_fields(common, k.summary_fields())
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
fn headline_table(k: &Loaded, runs: &[RunSummary]) -> String {
    let w = &k.layout.sweep.success_window;
    let u = k.error_unit();
    let mut s = format!(
        "| run | controller | samples | diverged | success rate (95 % CI) | worst RMS over {w} s: median{u} | p95{u} | max{u} |\n|---|---|---:|---:|---|---:|---:|---:|\n"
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

fn summary_md(k: &Loaded, rows: &[Row], runs: &[RunSummary], figures: &[String]) -> String {
    let sw = &k.layout.sweep;
    let mut s = format!("# Sweep `{}` of scenario `{}`\n\n", sw.name, k.layout.base.name());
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
    s.push_str(&k.md_success());
    s.push_str("Varied:\n\n");
    for v in &sw.vary {
        s.push_str(&format!("- `{}`: {}\n", v.key, v.distribution.describe()));
    }
    s.push_str("\n## Success and worst-coordinate RMS error\n\n");
    s.push_str(&headline_table(k, runs));
    s.push_str(&k.md_tables(runs));
    if !figures.is_empty() {
        s.push_str("\n## Figures\n\n");
        for f in figures {
            s.push_str(&format!("- [`{f}`]({f})\n"));
        }
    }
    s.push_str("\nEvery quantile of every metric is in `summary.json`; every sample in `samples.csv`.\n");
    s
}

/// Writes `samples.csv`, the aggregates, the figures and the provenance files; returns the
/// figures' names and the headline table.
pub(crate) fn write_outputs(
    k: &Loaded,
    rows: &[Row],
    out: &mut OutputDir,
    shard: Option<(u64, u64)>,
    no_plots: bool,
) -> Result<(Vec<String>, String)> {
    let sweep = &k.layout.sweep;
    out.write("samples.csv", &csv_bytes(k, rows)?)?;
    let runs = summarize(k, rows);
    let mut text = serde_json::to_string_pretty(&summary_json(k, rows, &runs))?;
    text.push('\n');
    out.write("summary.json", text.as_bytes())?;
    let mut figures = Vec::new();
    if !no_plots {
        let data = plots::FigureData::new(
            sweep,
            (0..k.layout.runs.len())
                .map(|p| k.layout.run_name(p).to_string())
                .collect(),
            (0..k.layout.runs.len()).map(|p| k.layout.run_controller(p)).collect(),
            (0..k.layout.runs.len()).map(|p| k.layout.run_disturbed(p)).collect(),
            rows.iter().map(|r| plots::Point {
                run: r.run,
                values: &r.values,
                worst_rms: if r.diverged.is_some() {
                    None
                } else {
                    Some(worst_rms(k, r))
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
    out.write("summary.md", summary_md(k, rows, &runs, &figures).as_bytes())?;
    let texts = &k.texts;
    out.write("sweep.toml", texts.sweep_text.as_bytes())?;
    out.write("base-scenario.toml", texts.base_text.as_bytes())?;
    let meta = json!({
        "format": FORMAT,
        "passim_version": env!("CARGO_PKG_VERSION"),
        "sweep": sweep.name,
        "sweep_file": texts.sweep_file,
        "scenario_file": sweep.scenario,
        "inputs_hash": texts.hash(),
        "samples": sweep.total_samples(),
        "seed": sweep.seed,
        "runs": (0..k.layout.runs.len()).map(|p| k.layout.run_name(p).to_string()).collect::<Vec<_>>(),
        "vary": sweep.vary.iter().map(|v| v.key.clone()).collect::<Vec<_>>(),
        "shard": shard.map(|(k, n)| json!({"k": k, "n": n, "rule": format!("sample % {n} == {}", k - 1)})),
        "samples_here": distinct_samples(rows),
        "rows": rows.len(),
    });
    let mut text = serde_json::to_string_pretty(&with_fields(meta, k.meta_fields()))?;
    text.push('\n');
    out.write("sweep.json", text.as_bytes())?;
    Ok((figures, headline_table(k, &runs)))
}

/// Every sample's values and scenario, built before any simulation, so that an invalid
/// sample stops the sweep first (and the error is the first invalid sample's, whatever
/// the threads).
pub fn build_samples<S: Send>(
    pool: &rayon::ThreadPool,
    samples: &[u64],
    scenario: impl Fn(u64) -> Result<(Vec<f64>, S), SweepError> + Sync,
) -> Result<Vec<(Vec<f64>, S)>> {
    let scenarios: Vec<Result<(Vec<f64>, S), SweepError>> =
        pool.install(|| samples.par_iter().map(|&k| scenario(k)).collect());
    let mut built = Vec::with_capacity(scenarios.len());
    for s in scenarios {
        built.push(s.map_err(|e| usage(e.to_string()))?);
    }
    Ok(built)
}

/// What one input directory of `passim merge` holds.
struct Shard {
    dir: PathBuf,
    kind: Loaded,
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
    let kind = Loaded::from_shard(&d.to_string(), &meta, sweep_text, base_text)?;
    let rows = read_rows(&kind, &dir.join("samples.csv"))?;
    Ok(Shard {
        dir: dir.to_path_buf(),
        kind,
        rows,
    })
}

/// For [`Loaded::from_shard`]: refuses input files changed after the sweep.
pub(crate) fn check_inputs_hash(d: &str, meta: &Value, sweep_text: &str, base_text: &str) -> Result<()> {
    if meta.get("inputs_hash").and_then(Value::as_str) != Some(inputs_hash(sweep_text, base_text).as_str()) {
        return Err(usage(format!(
            "{d}: sweep.toml or base-scenario.toml was changed after the sweep (their hash differs from sweep.json)"
        )));
    }
    Ok(())
}

/// For [`Loaded::from_shard`]: the original sweep file's name, which `sweep.json` records.
pub(crate) fn shard_sweep_file(meta: &Value) -> String {
    meta.get("sweep_file")
        .and_then(Value::as_str)
        .unwrap_or("sweep.toml")
        .to_string()
}

/// `passim merge` of the output directories `dirs` of the shards of one sweep.
pub(crate) fn merge(dirs: &[PathBuf], out: &Path, force: bool, no_plots: bool) -> Result<SweepWritten> {
    let start = Instant::now();
    let mut shards: Vec<Shard> = Vec::with_capacity(dirs.len());
    let mut seen_dirs = std::collections::BTreeSet::new();
    for d in dirs {
        if !seen_dirs.insert(fs::canonicalize(d).unwrap_or_else(|_| d.clone())) {
            return Err(usage(format!("{}: given twice", d.display())));
        }
        shards.push(read_shard(d)?);
    }
    let first = &shards[0];
    for s in &shards[1..] {
        if let Some(what) = s.kind.differs(&first.kind) {
            return Err(usage(format!(
                "{} and {} come from different sweeps ({what}); merge only the shards of one sweep",
                first.dir.display(),
                s.dir.display()
            )));
        }
    }
    let k = &first.kind;
    let nruns = k.layout.runs.len();
    let total = k.layout.sweep.total_samples();
    // (sample, run position) → shard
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
                    k.layout.run_name(r.run)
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
    let kind = {
        let mut shards = shards;
        for s in &mut shards {
            rows.append(&mut s.rows);
        }
        shards.swap_remove(0).kind
    };
    rows.sort_by_key(|r| (r.sample, r.run));
    let mut dir = OutputDir::prepare(out, force)?;
    let (figures, table) = write_outputs(&kind, &rows, &mut dir, None, no_plots)?;
    dir.finish()?;
    Ok(SweepWritten {
        samples: total,
        runs: nruns,
        rows: rows.len(),
        diverged: rows.iter().filter(|r| r.diverged.is_some()).count(),
        figures,
        table,
        simulation_time: start.elapsed().as_secs_f64(),
        threads: 1,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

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

    #[test]
    fn distinct_samples_count_runs_of_one_sample() {
        let row = |sample| Row {
            sample,
            run: 0,
            values: Vec::new(),
            diverged: None,
            success: true,
            metrics: Vec::new(),
            effort: 0.0,
        };
        let rows: Vec<Row> = [0, 0, 3, 3, 3, 7].into_iter().map(row).collect();
        assert_eq!(distinct_samples(&rows), 3);
        assert_eq!(distinct_samples(&[]), 0);
    }
}
