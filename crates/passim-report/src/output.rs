//! Files of a study of either robot kind: one CSV per run and `summary.json`. Every file is written under a
//! temporary name and renamed once complete, so an interrupted study never leaves a
//! truncated file that looks complete.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::{Context, Result};
use passim::{DynRecord, Status, UrdfScenario};
use serde_json::{json, Map, Value};

use crate::figure_study::{FigureRun, FigureStudy, Sample};
use crate::study::{RunResult, Study};

/// `n` and `word`, with the plural `s` unless `n` is 1: "1 run", "2 runs".
pub fn plural(n: usize, word: &str) -> String {
    if n == 1 {
        format!("{n} {word}")
    } else {
        format!("{n} {word}s")
    }
}

/// Writes `bytes` to `path` through `path.tmp` and a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = tmp_path(path);
    let mut f = fs::File::create(&tmp).with_context(|| format!("cannot create {}", tmp.display()))?;
    f.write_all(bytes)
        .and_then(|_| f.sync_all())
        .with_context(|| format!("cannot write {}", tmp.display()))?;
    drop(f);
    fs::rename(&tmp, path).with_context(|| format!("cannot rename {} to {}", tmp.display(), path.display()))?;
    // Make the rename itself durable (best effort: not every platform can sync a directory).
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        if let Ok(d) = fs::File::open(dir) {
            let _ = d.sync_all();
        }
    }
    Ok(())
}

/// The temporary name used while `path` is written.
pub fn tmp_path(path: &Path) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(".tmp");
    PathBuf::from(s)
}

/// The CSV header of a run: the columns of [`passim::study::table`].
pub fn csv_header(run: &RunResult) -> Vec<String> {
    passim::study::table::columns(run.records.first())
}

/// The CSV text of a paper-model run, the values of [`passim::study::table`].
pub fn csv_bytes(run: &RunResult) -> Result<Vec<u8>> {
    csv_text(&run.name, &csv_header(run), &run.records, |r, f| {
        passim::study::table::try_values(r, f)
    })
}

/// The CSV text of a URDF run: the columns of [`passim::study::table::dyn_columns`], named by joint.
pub fn dyn_csv_bytes(sc: &UrdfScenario, run: &RunResult<DynRecord>) -> Result<Vec<u8>> {
    let columns =
        passim::study::table::dyn_columns(sc.robot.coordinates(), &sc.robot.parameter_names(), run.records.first());
    csv_text(&run.name, &columns, &run.records, |r, f| {
        passim::study::table::dyn_try_values(r, f)
    })
}

/// A number of a CSV row.
type Field<'a> = &'a mut dyn FnMut(f64) -> Result<(), std::convert::Infallible>;

/// The CSV text of run `name`: `columns`, then a row of each record's numbers (`values`
/// gives them to its field function in column order). Numbers are written in their
/// shortest round-trip form, so the same run gives the same bytes on every machine: the text
/// of `ryu` (which earlier versions used), produced with `zmij`, which finds the same shortest
/// digits in about half the time and differs only in writing `e+` for a positive exponent
/// (`1e+16` where `ryu` writes `1e16`), undone here. The header goes through the `csv`
/// crate; the rows, numbers that never need quoting, are written directly.
fn csv_text<R>(
    name: &str,
    columns: &[String],
    records: &[R],
    values: impl Fn(&R, Field) -> Result<(), std::convert::Infallible>,
) -> Result<Vec<u8>> {
    let mut w = csv::WriterBuilder::new().from_writer(Vec::new());
    w.write_record(columns)?;
    let header = w
        .into_inner()
        .map_err(|e| crate::OutputError::Failed(format!("csv: {e}")))?;
    // About 20 bytes per number.
    let mut out = Vec::with_capacity(header.len() + records.len() * columns.len() * 20);
    out.extend_from_slice(&header);
    let mut buf = zmij::Buffer::new();
    for (line, r) in records.iter().enumerate() {
        let mut fields = 0;
        let _ = values(r, &mut |v| {
            if fields > 0 {
                out.push(b',');
            }
            fields += 1;
            if v.is_finite() {
                push_shortest(&mut out, buf.format_finite(v));
            } else {
                // `NaN`, `inf`, `-inf`: as `Display` writes them.
                out.extend_from_slice(v.to_string().as_bytes());
            }
            Ok(())
        });
        out.push(b'\n');
        if fields != columns.len() {
            return Err(crate::OutputError::Failed(format!(
                "{name}.csv: record {} has {fields} fields, the header {}",
                line + 1,
                columns.len()
            )));
        }
    }
    Ok(out)
}

/// Appends `zmij`'s text of a number as `ryu` writes it: without the `+` of a positive
/// exponent, the only difference between the two (`zmij`'s own tests compare them).
pub fn push_shortest(out: &mut Vec<u8>, text: &str) {
    let b = text.as_bytes();
    // The `+` can only be in the exponent, `e+1` … `e+308`: among the last 5 bytes.
    let tail = b.len().saturating_sub(5);
    match b[tail..].iter().position(|&c| c == b'+') {
        Some(p) => {
            out.extend_from_slice(&b[..tail + p]);
            out.extend_from_slice(&b[tail + p + 1..]);
        }
        None => out.extend_from_slice(b),
    }
}

/// [`csv_bytes`] as it was written before, every field through the `csv` crate: the
/// reference the tests compare it with.
#[cfg(test)]
fn csv_bytes_through_csv_crate(run: &RunResult) -> Result<Vec<u8>> {
    let mut w = csv::WriterBuilder::new().from_writer(Vec::with_capacity(run.records.len() * 600));
    w.write_record(csv_header(run))?;
    let mut buf = ryu::Buffer::new();
    for r in &run.records {
        passim::study::table::try_values(r, |v| {
            if v.is_finite() {
                w.write_field(buf.format_finite(v))
            } else {
                w.write_field(format!("{v}"))
            }
        })?;
        w.write_record(None::<&[u8]>)?;
    }
    w.into_inner()
        .map_err(|e| crate::OutputError::Failed(format!("csv: {e}")))
}

fn finite_or_null(v: f64) -> Value {
    if v.is_finite() {
        json!(v)
    } else {
        Value::Null
    }
}

/// Status as text: `completed` or `diverged at t = … s: reason` (in the robot's words).
pub fn status_text<S: FigureStudy>(study: &S, status: &Status) -> String {
    match status {
        Status::Completed => "completed".into(),
        Status::Diverged { t, reason } => format!("diverged at t = {t} s: {}", study.reason(reason)),
    }
}

/// A neural controller's `‖Ŵ‖_F` over `window` from its output records (`points`: each
/// record's time and `‖Ŵ‖_F`, of any robot): the value at the last record in the window and
/// the largest; `None` for other controllers, or when no record falls in the window.
pub fn weight_norms(points: impl Iterator<Item = (f64, Option<f64>)>, window: &passim::Window) -> Option<(f64, f64)> {
    let inside = |t: f64| t >= window.start && (t < window.end || (window.closed && t <= window.end));
    let norms = points.filter(|(t, _)| inside(*t)).filter_map(|(_, w)| w);
    norms.fold(None, |acc, w| match acc {
        None => Some((w, w)),
        Some((_, max)) => Some((w, if w > max { w } else { max })),
    })
}

/// The time and `‖Ŵ‖_F` of each record of a run.
pub fn norms<R: FigureRun>(r: &R) -> impl Iterator<Item = (f64, Option<f64>)> + '_ {
    r.records().iter().map(|x| (x.t(), x.rbf_weight_norm()))
}

/// Largest `|τ_i|` of a run per coordinate.
pub fn peak_torques<R: FigureRun>(r: &R, n: usize) -> Vec<f64> {
    let mut peak = vec![0.0f64; n];
    for x in r.records() {
        for (p, t) in peak.iter_mut().zip(x.tau()) {
            *p = p.max(t.abs());
        }
    }
    peak
}

/// The settling time of each coordinate of a completed run with a settling band (NaN:
/// not settled); `None` without a band or for a diverged run.
pub fn settling_times<R: FigureRun>(r: &R) -> Option<Vec<f64>> {
    let s = r.settling().filter(|_| r.outcome().status == Status::Completed)?;
    Some(s.iter().map(|s| s.time().unwrap_or(f64::NAN)).collect())
}

/// The `summary.json` value of a study of either robot kind: per run its flags, status,
/// effort, peak torques, settling times, actuator saturation, estimate drift, joint-limit
/// warnings and per window its errors (with the network's weights and the task's errors
/// where there are any); per coordinate by the keys of [`Study::keys`].
pub fn summary_json<S: Study>(sc: &S, runs: &[S::Run]) -> Value {
    let keys = sc.keys();
    let per = |vals: &[f64]| {
        let mut m = Map::new();
        for (c, v) in keys.iter().zip(vals) {
            m.insert(c.clone(), finite_or_null(*v));
        }
        Value::Object(m)
    };
    let task = sc.task_runs(runs);
    let runs_json: Vec<Value> = runs
        .iter()
        .map(|r| {
            let mut windows = Map::new();
            for w in r.windows() {
                let mut entry =
                    json!({"rms": per(&w.rms), "max_abs": per(&w.max_abs), "steps": w.steps, "covered": w.covered});
                let spec = sc.windows().iter().find(|s| s.name == w.window);
                if let Some((end, max)) = spec.and_then(|s| weight_norms(norms(r), s)) {
                    entry["rbf_weight_norm_end"] = finite_or_null(end);
                    entry["rbf_weight_norm_max"] = finite_or_null(max);
                }
                if let (Some(t), Some(spec)) = (task.iter().find(|t| t.name == r.name()), spec) {
                    let (rms, max) = crate::task_plots::task_window(t, spec);
                    entry["task"] = json!({"rms_position": finite_or_null(rms), "max_position": finite_or_null(max)});
                    if let Some((rms, max)) = crate::task_plots::task_orientation_window(t, spec) {
                        entry["task"]["rms_orientation"] = finite_or_null(rms);
                        entry["task"]["max_orientation"] = finite_or_null(max);
                    }
                }
                windows.insert(w.window.clone(), entry);
            }
            let (status, t_div, reason) = match r.outcome().status {
                Status::Completed => ("completed", Value::Null, Value::Null),
                Status::Diverged { t, reason } => ("diverged", json!(t), json!(sc.reason(&reason))),
            };
            let limits = sc.saturation(r);
            let mut run = json!({
                "name": r.name(),
                "controller": r.controller(),
                "time_saturated": limits.as_ref().map_or(Value::Null, |s| per(s.time_saturated())),
                "time_limited": limits.as_ref().map_or(Value::Null, |s| per(s.time_limited())),
                "alpha_hat_drift": sc.drift(r).map_or(Value::Null, |d| finite_or_null(d.0.alpha_hat_drift())),
                "status": status,
                "diverged_at": t_div,
                "reason": reason,
                "steps": r.outcome().steps,
                "effort": finite_or_null(r.effort()),
                "peak_torque": per(&peak_torques(r, keys.len())),
                "settling_time": settling_times(r).map_or(Value::Null, |t| per(&t)),
                "windows": Value::Object(windows),
                "warnings": serde_json::to_value(r.limits()).unwrap_or(Value::Null),
            });
            for (k, v) in sc.flags(r) {
                run[k] = json!(v);
            }
            run
        })
        .collect();
    let (_, model) = sc.model();
    json!({
        "scenario": sc.name(),
        "model": model,
        "coordinates": keys,
        "effort_limit": sc.effort_limits().map_or(Value::Null, |l| per(&l)),
        "actuator_limit": sc.actuator_limit().map_or(Value::Null, |l| per(&l)),
        "units": sc.summary_units(),
        "runs": runs_json,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use passim::Scenario;
    use proptest::prelude::*;

    /// Every run of the paper's scenario over 0.1 s: all four kinds of controller, so every
    /// set of columns (with and without `s`, `α̂`, `τ̂`, `V`).
    fn short_runs() -> Vec<RunResult> {
        let mut sc = Scenario::from_toml(crate::PAPER_SCENARIO, "paper.toml").unwrap();
        sc.simulation.horizon = 0.1;
        (0..sc.runs.len()).map(|i| crate::study::run_one(&sc, i)).collect()
    }

    /// Sets numbers of every record of `run` from `values`, in turn.
    fn overwrite(run: &mut RunResult, values: &[f64]) {
        let mut k = 0;
        let mut next = || {
            k += 1;
            values[k % values.len()]
        };
        for r in &mut run.records {
            r.t = next();
            r.effort = next();
            for i in 0..4 {
                r.tau[i] = next();
                r.eta[i] = next();
            }
            if let Some(l) = r.lyapunov.as_mut() {
                *l = next();
            }
        }
    }

    #[test]
    fn the_rows_are_the_bytes_the_csv_crate_writes_for_the_runs() {
        for run in short_runs() {
            assert_eq!(
                csv_bytes(&run).unwrap(),
                csv_bytes_through_csv_crate(&run).unwrap(),
                "{}",
                run.name
            );
        }
    }

    #[test]
    fn numbers_at_the_edges_are_written_as_ryu_writes_them() {
        let edges = [
            0.0,
            -0.0,
            1.0,
            -1.5,
            0.1,
            1e-5,
            1e-7,
            1.5e-300,
            5e-324,
            f64::MIN_POSITIVE,
            1e15,
            1e16,
            1.2345e17,
            1e22,
            1e100,
            -1.7e308,
            f64::MAX,
            123456789012345680.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        let mut runs = short_runs();
        for run in &mut runs {
            overwrite(run, &edges);
            assert_eq!(
                csv_bytes(run).unwrap(),
                csv_bytes_through_csv_crate(run).unwrap(),
                "{}",
                run.name
            );
        }
        let text = String::from_utf8(csv_bytes(&runs[0]).unwrap()).unwrap();
        for needle in [
            ",1e16,",
            ",1e22,",
            ",-1.7e308,",
            ",5e-324,",
            ",NaN,",
            ",-inf,",
            ",1.2345e17,",
        ] {
            assert!(text.contains(needle), "{needle} in the CSV");
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        /// Any numbers at all (every bit pattern: subnormals, NaN, infinities).
        #[test]
        fn any_numbers_are_written_as_ryu_writes_them(
            bits in prop::collection::vec(any::<u64>(), 1..64),
            run_index in 0usize..6,
        ) {
            let values: Vec<f64> = bits.iter().map(|&b| f64::from_bits(b)).collect();
            let mut run = short_runs().swap_remove(run_index);
            overwrite(&mut run, &values);
            prop_assert_eq!(csv_bytes(&run).unwrap(), csv_bytes_through_csv_crate(&run).unwrap());
        }
    }
}
