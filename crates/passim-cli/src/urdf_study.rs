//! `passim run` on a URDF scenario (`[model] urdf = "…"`): the runs in parallel, one CSV
//! per run (columns of [`passim::table::dyn_columns`], named by joint), `summary.json`,
//! `report.md` and the figures of [`figures_to_draw`], drawn by [`crate::plots`].

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, Result};
use passim::{
    DynMetricsObserver, DynObserver, DynRecord, DynStepPoint, DynWindowStats, FigureKind, FigureSpec, Outcome,
    Settling, SettlingObserver, Status, UrdfScenario,
};
use rayon::prelude::*;
use serde_json::{json, Map, Value};

use crate::{manifest, output, StudyOptions, UsageError, SCENARIO_COPY};

/// Everything one run of a URDF scenario produced.
#[derive(Clone, Debug)]
pub struct UrdfRunResult {
    /// The run's name.
    pub name: String,
    /// The controller's short name.
    pub controller: &'static str,
    /// Whether the external torques applied.
    pub disturbance: bool,
    /// Whether the payloads were attached.
    pub payload: bool,
    /// How it ended.
    pub outcome: Outcome,
    /// Every output record.
    pub records: Vec<DynRecord>,
    /// Error statistics per metric window.
    pub windows: Vec<DynWindowStats>,
    /// `∫‖τ‖² dt`.
    pub effort: f64,
    /// The URDF joint limits the reference or the state crossed.
    pub limits: Vec<passim::LimitViolation>,
    /// Settling of each coordinate into the band of `[report] settle_tolerance` (without
    /// it: none); meaningless when the run diverged.
    pub settling: Option<Vec<Settling>>,
}

struct Collect<'a> {
    records: Vec<DynRecord>,
    metrics: &'a mut DynMetricsObserver,
    joint_limits: &'a mut passim::JointLimitObserver,
    settling: Option<SettlingObserver>,
}

impl DynObserver for Collect<'_> {
    fn observe(&mut self, r: &DynRecord) {
        self.records.push(r.clone());
    }
    fn observe_step(&mut self, p: &DynStepPoint<'_>) {
        self.metrics.observe_step(p);
        self.joint_limits.observe_point(p);
        if let Some(s) = self.settling.as_mut() {
            DynObserver::observe_step(s, p);
        }
    }
}

/// Simulates run `index` of `sc`.
pub fn run_one(sc: &UrdfScenario, index: usize) -> Result<UrdfRunResult> {
    let spec = &sc.file.runs[index];
    let mut metrics = DynMetricsObserver::new(&sc.file.metrics.windows, sc.robot.n());
    let mut joint_limits = passim::JointLimitObserver::new(sc.robot.coordinates(), sc.robot.limits());
    let sim = &sc.file.simulation;
    let mut obs = Collect {
        records: Vec::with_capacity((sim.horizon / sim.output_interval) as usize + 1),
        metrics: &mut metrics,
        joint_limits: &mut joint_limits,
        settling: sc
            .file
            .report
            .as_ref()
            .and_then(|r| r.settling())
            .map(|(tol, dwell)| SettlingObserver::with_coordinates(tol, dwell, sc.robot.n())),
    };
    let outcome = sc
        .simulate(index, &mut obs)
        .with_context(|| format!("run {}", spec.name))?;
    Ok(UrdfRunResult {
        name: spec.name.clone(),
        controller: sc.controllers[index].name(),
        disturbance: spec.disturbance,
        payload: spec.payload,
        outcome,
        settling: obs.settling.map(|s| s.settling()),
        records: obs.records,
        windows: metrics.stats(),
        effort: metrics.effort(),
        limits: joint_limits.violations(),
    })
}

/// The CSV text of a run.
pub fn csv_bytes(sc: &UrdfScenario, run: &UrdfRunResult) -> Result<Vec<u8>> {
    let mut w = csv::WriterBuilder::new().from_writer(Vec::new());
    w.write_record(passim::table::dyn_columns(
        sc.robot.coordinates(),
        &sc.robot.parameter_names(),
        run.records.first(),
    ))?;
    // Numbers as in the paper study's CSV (`output::csv_bytes`): shortest round-trip text.
    let mut buf = zmij::Buffer::new();
    let mut text = Vec::with_capacity(32);
    for r in &run.records {
        passim::table::dyn_try_values(r, |v| {
            if v.is_finite() {
                text.clear();
                crate::output::push_shortest(&mut text, buf.format_finite(v));
                w.write_field(&text)
            } else {
                w.write_field(format!("{v}"))
            }
        })?;
        w.write_record(None::<&[u8]>)?;
    }
    w.into_inner().map_err(|e| anyhow::anyhow!("csv: {e}"))
}

fn finite_or_null(v: f64) -> Value {
    if v.is_finite() {
        json!(v)
    } else {
        Value::Null
    }
}

/// A divergence reason with the robot's joint names.
pub fn status_text(sc: &UrdfScenario, status: &Status) -> String {
    match status {
        Status::Completed => "completed".into(),
        Status::Diverged { t, reason } => format!("diverged at t = {t} s: {}", reason_text(sc, reason)),
    }
}

pub(crate) fn reason_text(sc: &UrdfScenario, reason: &passim::DivergenceReason) -> String {
    reason.describe(sc.robot.coordinates())
}

/// Largest `|τ_i|` of a run per joint.
pub fn peak_torques(run: &UrdfRunResult, n: usize) -> Vec<f64> {
    let mut peak = vec![0.0f64; n];
    for r in &run.records {
        for (p, t) in peak.iter_mut().zip(r.tau.iter()) {
            *p = p.max(t.abs());
        }
    }
    peak
}

/// The runs of `runs` with a task-space controller ([`crate::task_plots::task_runs`]),
/// with the orientation error of the runs with an orientation task.
pub fn urdf_task_runs(runs: &[UrdfRunResult]) -> Vec<crate::task_plots::TaskRun> {
    let mut task = crate::task_plots::task_runs(
        runs.iter()
            .map(|r| (r.name.as_str(), r.records.iter().map(|x| (x.t, x.task)))),
    );
    for t in &mut task {
        let Some(r) = runs.iter().find(|r| r.name == t.name) else {
            continue;
        };
        if r.records.first().is_some_and(|x| x.task_orientation.is_some()) {
            t.orientation = Some(
                r.records
                    .iter()
                    .map(|x| {
                        x.task_orientation
                            .map_or(f64::NAN, |e| passim::table::task_orientation_error(&e))
                    })
                    .collect(),
            );
        }
    }
    task
}

/// The `summary.json` value.
pub fn summary_json(sc: &UrdfScenario, runs: &[UrdfRunResult]) -> Value {
    let names = sc.robot.coordinates();
    let per = |vals: &[f64]| {
        let mut m = Map::new();
        for (c, v) in names.iter().zip(vals) {
            m.insert(c.clone(), finite_or_null(*v));
        }
        Value::Object(m)
    };
    let task = urdf_task_runs(runs);
    let runs_json: Vec<Value> = runs
        .iter()
        .map(|r| {
            let mut windows = Map::new();
            for w in &r.windows {
                let mut entry =
                    json!({"rms": per(&w.rms), "max_abs": per(&w.max_abs), "steps": w.steps, "covered": w.covered});
                let spec = sc.file.metrics.windows.iter().find(|s| s.name == w.window);
                let norms = r.records.iter().map(|x| (x.t, x.rbf_weight_norm));
                if let Some((end, max)) = spec.and_then(|s| crate::output::weight_norms(norms, s)) {
                    entry["rbf_weight_norm_end"] = finite_or_null(end);
                    entry["rbf_weight_norm_max"] = finite_or_null(max);
                }
                if let (Some(t), Some(spec)) = (task.iter().find(|t| t.name == r.name), spec) {
                    let (rms, max) = crate::task_plots::task_window(t, spec);
                    entry["task"] = json!({"rms_position": finite_or_null(rms), "max_position": finite_or_null(max)});
                    if let Some((rms, max)) = crate::task_plots::task_orientation_window(t, spec) {
                        entry["task"]["rms_orientation"] = finite_or_null(rms);
                        entry["task"]["max_orientation"] = finite_or_null(max);
                    }
                }
                windows.insert(w.window.clone(), entry);
            }
            let (status, t_div, reason) = match r.outcome.status {
                Status::Completed => ("completed", Value::Null, Value::Null),
                Status::Diverged { t, reason } => ("diverged", json!(t), json!(reason_text(sc, &reason))),
            };
            let limits = saturation(sc, r);
            let drift = drift(sc, r);
            let spec = &sc.file.runs.iter().find(|s| s.name == r.name);
            json!({
                "name": r.name,
                "controller": r.controller,
                "disturbance": r.disturbance,
                "payload": r.payload,
                "actuators": spec.is_some_and(|s| s.actuators),
                "friction": spec.is_some_and(|s| s.friction),
                "sensors": spec.is_some_and(|s| s.sensors),
                "time_saturated": limits.as_ref().map_or(Value::Null, |s| per(s.time_saturated())),
                "time_limited": limits.as_ref().map_or(Value::Null, |s| per(s.time_limited())),
                "alpha_hat_drift": drift.map_or(Value::Null, |d| finite_or_null(d.0.alpha_hat_drift())),
                "status": status,
                "diverged_at": t_div,
                "reason": reason,
                "steps": r.outcome.steps,
                "effort": finite_or_null(r.effort),
                "peak_torque": per(&peak_torques(r, names.len())),
                "settling_time": settling_times(r).map_or(Value::Null, |t| per(&t)),
                "windows": Value::Object(windows),
                "warnings": serde_json::to_value(&r.limits).unwrap_or(Value::Null),
            })
        })
        .collect();
    let limits: Vec<f64> = sc.robot.limits().iter().map(|l| l.effort).collect();
    json!({
        "scenario": sc.file.name,
        "model": sc.file.model.urdf,
        "coordinates": names,
        "effort_limit": per(&limits),
        "actuator_limit": sc.actuators.as_ref().map_or(Value::Null, |a| per(&a.limit)),
        "warnings": sc.warnings,
        "units": {"error": "rad or m (prismatic joints)", "torque": "N m or N", "effort": "(N m)^2 s"},
        "runs": runs_json,
    })
}

/// The settling time of each coordinate of a completed run with a settling band (NaN:
/// not settled); `None` without a band or for a diverged run.
fn settling_times(r: &UrdfRunResult) -> Option<Vec<f64>> {
    let s = r.settling.as_ref().filter(|_| r.outcome.status == Status::Completed)?;
    Some(s.iter().map(|s| s.time().unwrap_or(f64::NAN)).collect())
}

/// The report's settling section (with `[report] settle_tolerance`): per joint, the
/// settling time of each run, as the paper's claim 1 tabulates it.
fn settling_markdown(s: &mut String, sc: &UrdfScenario, runs: &[UrdfRunResult]) {
    let Some((tol, dwell)) = sc.file.report.as_ref().and_then(|r| r.settling()) else {
        return;
    };
    let _ = writeln!(
        s,
        "\n## Settling times\n\nSettling time t_s [s]: |e| < {tol} (rad or m) at every integration step from t_s to the end \
         of the run, and the run goes on for at least {dwell} s (`report.settle_dwell`) after t_s, so that the end of the \
         run cannot fake settling. \"not settled\": outside the band at the end, or back inside for less than {dwell} s; \
         diverged runs have none.\n"
    );
    if dwell >= sc.file.simulation.horizon {
        let _ = writeln!(
            s,
            "The dwell of {dwell} s is not shorter than the horizon of {} s: no coordinate can settle in this study.\n",
            sc.file.simulation.horizon
        );
    }
    let _ = write!(s, "| joint |");
    for r in runs {
        let _ = write!(s, " {} |", r.name);
    }
    let _ = writeln!(s, "\n|---|{}", "---:|".repeat(runs.len()));
    for (j, n) in sc.robot.coordinates().iter().enumerate() {
        let _ = write!(s, "| {n} |");
        for r in runs {
            let _ = write!(
                s,
                " {} |",
                crate::report::settling_text(&r.outcome.status, r.settling.as_deref(), j)
            );
        }
        let _ = writeln!(s);
    }
}

/// The summary table printed on stdout, as the paper study's ([`crate::report::rms_table`]):
/// per window the RMS error of each run by joint (names without a trailing `_joint`).
pub fn summary_table(sc: &UrdfScenario, runs: &[UrdfRunResult]) -> String {
    let windows: Vec<&str> = sc.file.metrics.windows.iter().map(|w| w.name.as_str()).collect();
    let rows: Vec<crate::report::TableRow> = runs
        .iter()
        .map(|r| crate::report::TableRow {
            name: &r.name,
            rms: windows.iter().map(|w| window(r, w).map(|st| st.rms.clone())).collect(),
            status: status_text(sc, &r.outcome.status),
        })
        .collect();
    let columns: Vec<String> = sc
        .robot
        .coordinates()
        .iter()
        .map(|c| {
            c.strip_suffix("_joint")
                .filter(|s| !s.is_empty())
                .unwrap_or(c)
                .to_string()
        })
        .collect();
    let name_w = runs.iter().map(|r| r.name.chars().count()).max().unwrap_or(0).max(18);
    let mut table = crate::report::rms_table(
        &format!("scenario {} (robot {})", sc.file.name, sc.file.model.urdf),
        "[rad or m]",
        (name_w, &columns),
        &windows,
        &rows,
    );
    // The neural controllers' ‖Ŵ‖_F at the end of each window (nothing without one).
    for r in runs {
        let ends: Vec<String> = sc
            .file
            .metrics
            .windows
            .iter()
            .filter_map(|w| {
                let norms = r.records.iter().map(|x| (x.t, x.rbf_weight_norm));
                crate::output::weight_norms(norms, w).map(|(end, _)| format!("{} {}", w.name, e3(end)))
            })
            .collect();
        if !ends.is_empty() {
            use std::fmt::Write as _;
            let _ = writeln!(
                table,
                "‖Ŵ‖_F of {} at the end of each window: {}",
                r.name,
                ends.join(", ")
            );
        }
    }
    table
}

fn e3(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.3e}")
    } else {
        "—".into()
    }
}

fn worst(w: Option<&DynWindowStats>, names: &[String]) -> (f64, String) {
    let Some(w) = w else {
        return (f64::NAN, "—".into());
    };
    w.rms
        .iter()
        .zip(names)
        .fold((f64::NAN, "—".to_string()), |(best, bn), (v, n)| {
            // The largest value; a NaN (no data) only where every value is one.
            if best.is_nan() || *v > best {
                (*v, n.clone())
            } else {
                (best, bn)
            }
        })
}

fn window<'a>(r: &'a UrdfRunResult, name: &str) -> Option<&'a DynWindowStats> {
    r.windows.iter().find(|w| w.window == name)
}

/// The saturation of run `r`'s applied torques (runs with limited actuators only).
pub fn saturation(sc: &UrdfScenario, r: &UrdfRunResult) -> Option<passim::SaturationObserver> {
    let limit = &sc.actuators.as_ref()?.limit;
    r.records.first()?.tau_cmd.as_ref()?;
    let mut sat = passim::SaturationObserver::new(limit);
    for x in &r.records {
        DynObserver::observe(&mut sat, x);
    }
    Some(sat)
}

/// The drift of run `r`'s estimates over the last metric window (adaptive runs only),
/// and the largest tracking error after the first window.
pub fn drift(sc: &UrdfScenario, r: &UrdfRunResult) -> Option<(passim::DriftObserver, passim::DriftObserver)> {
    r.records.first()?.alpha_hat.as_ref()?;
    let windows = &sc.file.metrics.windows;
    let (first, last) = (windows.first()?, windows.last()?);
    let mut drift = passim::DriftObserver::new(last.start);
    let mut burst = passim::DriftObserver::new(first.end);
    // ‖α̂‖ over the adapted parameters only: the others never move, and the base's
    // mass alone would dwarf them.
    let adapted = adapted_parameters(sc, r);
    for x in &r.records {
        let norm = |v: &passim::nalgebra::DVector<f64>, idx: Option<&[usize]>| match idx {
            Some(idx) => idx.iter().map(|&k| v[k] * v[k]).sum::<f64>().sqrt(),
            None => v.norm(),
        };
        let alpha = x.alpha_hat.as_ref().map(|a| norm(a, Some(&adapted)));
        let tau = x.tau_hat.as_ref().map(|a| norm(a, None));
        let e = (0..x.eta.len()).map(|i| x.error(i).powi(2)).sum::<f64>().sqrt();
        drift.observe_norms(x.t, alpha, tau, e);
        burst.observe_norms(x.t, alpha, tau, e);
    }
    Some((drift, burst))
}

/// The indices of `α` run `r`'s controller adapts (gain `Γ_α > 0`; all of them for a
/// controller that adapts none, so that its norm is still defined).
fn adapted_parameters(sc: &UrdfScenario, r: &UrdfRunResult) -> Vec<usize> {
    let index = sc.run_index(&r.name).unwrap_or(0);
    match &sc.controllers[index] {
        passim::DynController::Apbc {
            gamma_alpha,
            adapt_parameters: true,
            ..
        } if gamma_alpha.iter().any(|g| *g > 0.0) => (0..gamma_alpha.len()).filter(|&k| gamma_alpha[k] > 0.0).collect(),
        _ => (0..sc.robot.n_params()).collect(),
    }
}

fn fixed(v: f64, digits: usize) -> String {
    if v.is_finite() {
        format!("{v:.digits$}")
    } else {
        "—".into()
    }
}

/// The report's sections on the robot as it really is: time at the actuator limits per
/// joint, the drift of the adaptive estimates, and the validation's warnings.
fn realism_markdown(s: &mut String, sc: &UrdfScenario, runs: &[UrdfRunResult]) {
    let names = sc.robot.coordinates();
    let limited: Vec<(&UrdfRunResult, passim::SaturationObserver)> =
        runs.iter().filter_map(|r| saturation(sc, r).map(|x| (r, x))).collect();
    if let (false, Some(a)) = (limited.is_empty(), &sc.actuators) {
        let _ = writeln!(
            s,
            "\n## Actuator limits\n\nPer joint: the time the applied torque sat at its saturation limit, and \
             the time it differed from the command at all (saturated or rate limited), counted at the output \
             records, with their shares of the run (saturated / limited).\n"
        );
        let _ = write!(s, "| joint | limit |");
        for (r, _) in &limited {
            let _ = write!(s, " {} |", r.name);
        }
        let _ = writeln!(s, "\n|---|---:|{}", "---|".repeat(limited.len()));
        for (j, n) in names.iter().enumerate() {
            let _ = write!(s, "| {n} | {} |", a.limit[j]);
            for (_, sat) in &limited {
                let total = sat.time_observed().max(f64::MIN_POSITIVE);
                let cell = |t: f64| format!("{} s ({} %)", fixed(t, 1), fixed(100.0 * t / total, 1));
                let _ = write!(
                    s,
                    " {} / {} |",
                    cell(sat.time_saturated()[j]),
                    cell(sat.time_limited()[j])
                );
            }
            let _ = writeln!(s);
        }
    }
    let realistic = sc.file.runs.iter().any(|r| {
        r.actuators
            || r.friction
            || r.sensors
            || matches!(&r.controller, passim::UrdfControllerSpec::Apbc(c) if c.robust.is_some())
    });
    let windows = &sc.file.metrics.windows;
    let adaptive: Vec<(&UrdfRunResult, (passim::DriftObserver, passim::DriftObserver))> =
        runs.iter().filter_map(|r| drift(sc, r).map(|d| (r, d))).collect();
    if realistic && !adaptive.is_empty() {
        let (first, last) = (&windows[0], &windows[windows.len() - 1]);
        let _ = writeln!(
            s,
            "\n## Adaptive estimates\n\n‖α̂‖ over the adapted parameters at t = 0 and at the end of each window; its drift rate, the \
             least-squares slope of ‖α̂(t)‖ over the last window ({}); the largest ‖τ̂_p‖; and the largest \
             tracking error ‖e‖ after the first window ({}), with its time: a burst shows as a late, large ‖e‖.\n",
            last.name, first.name
        );
        let mut head = String::from("| run | ‖α̂(0)‖ |");
        let mut rule = String::from("|---|---|");
        for w in windows {
            let _ = write!(head, " ‖α̂({})‖ |", fixed(w.end, 0));
            rule.push_str("---|");
        }
        head.push_str(" drift [1/s] | max ‖τ̂_p‖ | max ‖e‖ | at t [s] |");
        rule.push_str("---|---|---|---|");
        let _ = writeln!(s, "{head}\n{rule}");
        for (r, (drift, burst)) in adaptive {
            let adapted = adapted_parameters(sc, r);
            let norm_at = |t: f64| {
                r.records
                    .iter()
                    .take_while(|x| x.t <= t + 1e-9)
                    .last()
                    .and_then(|x| x.alpha_hat.as_ref())
                    .map_or(f64::NAN, |a| adapted.iter().map(|&k| a[k] * a[k]).sum::<f64>().sqrt())
            };
            let mut cells = vec![e3(norm_at(0.0))];
            cells.extend(windows.iter().map(|w| e3(norm_at(w.end))));
            let (e, at) = burst.largest_error();
            cells.extend([e3(drift.alpha_hat_drift()), e3(drift.maxima().1), e3(e), fixed(at, 2)]);
            let _ = writeln!(s, "| {} | {} |", r.name, cells.join(" | "));
        }
    }
    if !sc.warnings.is_empty() {
        let _ = writeln!(s, "\n## Warnings\n");
        for w in &sc.warnings {
            let _ = writeln!(s, "- {w}");
        }
    }
}

/// The `report.md` text.
pub fn report_markdown(sc: &UrdfScenario, runs: &[UrdfRunResult], figures: &[String]) -> String {
    let names = sc.robot.coordinates();
    let mut s = String::new();
    let _ = writeln!(s, "# {}\n\n{}\n", sc.file.name, sc.file.description);
    let sim = &sc.file.simulation;
    let integrator = match sim.integrator {
        passim::IntegratorName::Dopri5 => format!("Dormand–Prince 5(4), rtol {}, atol {}", sim.rtol, sim.atol),
        _ => format!("RK4, step {} s", sim.step),
    };
    let _ = writeln!(
        s,
        "Robot `{}`: {} coordinates ({}). {integrator}, horizon {} s{}.\n",
        sc.file.model.urdf,
        names.len(),
        names.join(", "),
        sc.file.simulation.horizon,
        if sc.file.simulation.sample_period > 0.0 {
            format!(", controllers sampled every {} s", sc.file.simulation.sample_period)
        } else {
            String::new()
        }
    );
    for p in &sc.file.payloads {
        let _ = writeln!(
            s,
            "Payload: {} kg at ({}, {}, {}) m in `{}` from t = {} s, unknown to the controllers.\n",
            p.mass, p.point[0], p.point[1], p.point[2], p.link, p.start
        );
    }
    let _ = writeln!(s, "## Runs\n");
    let wnames: Vec<&str> = sc.file.metrics.windows.iter().map(|w| w.name.as_str()).collect();
    let _ = write!(s, "| run | controller | payload | status |");
    for w in &wnames {
        let _ = write!(s, " worst RMS e [{w}] |");
    }
    let _ = writeln!(s, " effort |");
    let _ = writeln!(s, "|---|---|---|---|{}---:|", "---|".repeat(wnames.len()));
    for r in runs {
        let _ = write!(
            s,
            "| {} | {} | {} | {} |",
            r.name,
            r.controller,
            if r.payload { "yes" } else { "no" },
            status_text(sc, &r.outcome.status)
        );
        for w in &wnames {
            let (v, n) = worst(window(r, w), names);
            let _ = write!(s, " {} ({n}) |", e3(v));
        }
        let _ = writeln!(s, " {} |", e3(r.effort));
    }
    if let Some(task) = &sc.file.task {
        let windows: Vec<&passim::Window> = wnames
            .iter()
            .filter_map(|n| sc.file.metrics.windows.iter().find(|w| &w.name == n))
            .collect();
        crate::task_plots::task_markdown(&mut s, &task.frame, &urdf_task_runs(runs), &windows, e3);
    }
    if let Some(rep) = &sc.file.report {
        let _ = writeln!(s, "\n## Does adaptation keep the error small after the payload?\n");
        let find = |n: &str| runs.iter().find(|r| r.name == n);
        let (nom, pay) = (find(&rep.apbc_nominal), find(&rep.apbc_payload));
        let after = |r: Option<&UrdfRunResult>| worst(r.and_then(|r| window(r, &rep.after_window)), names);
        let before = |r: Option<&UrdfRunResult>| worst(r.and_then(|r| window(r, &rep.before_window)), names);
        let (pa, pan) = after(pay);
        let (na, _) = after(nom);
        let (pb, _) = before(pay);
        let completed = pay.is_some_and(|r| r.outcome.status == Status::Completed);
        let ok = completed && pa < rep.small_error;
        let _ = writeln!(
            s,
            "`{}`: the largest RMS tracking error over the joints is {} before the payload (window {}) and {} \
             after it (window {}, at `{pan}`); without the payload (`{}`) it is {} there. Threshold: {}. \
             **{}**: {}.\n",
            rep.apbc_payload,
            e3(pb),
            rep.before_window,
            e3(pa),
            rep.after_window,
            rep.apbc_nominal,
            e3(na),
            rep.small_error,
            if ok { "yes" } else { "no" },
            if ok {
                "the adaptive controller keeps every joint's error below the threshold after the payload"
            } else if !completed {
                "the adaptive run with the payload did not complete"
            } else {
                "after the payload the error of at least one joint exceeds the threshold"
            }
        );
        let _ = writeln!(s, "Every run with the payload, same window ({}):\n", rep.after_window);
        for r in runs.iter().filter(|r| r.payload) {
            let (v, n) = worst(window(r, &rep.after_window), names);
            let _ = writeln!(s, "- `{}` ({}): {} at `{n}`", r.name, r.controller, e3(v));
        }
    }
    let _ = writeln!(s, "\n## Torques against the URDF effort limits\n");
    let _ = writeln!(
        s,
        "Largest |τ| of each run as a fraction of the joint's `<limit effort>` (N·m, N for prismatic joints); \
         above 1: the actuator could not deliver it.\n"
    );
    let limits: Vec<f64> = sc.robot.limits().iter().map(|l| l.effort).collect();
    let _ = write!(s, "| joint | limit |");
    for r in runs {
        let _ = write!(s, " {} |", r.name);
    }
    let _ = writeln!(s);
    let _ = writeln!(s, "|---|---:|{}", "---:|".repeat(runs.len()));
    let peaks: Vec<Vec<f64>> = runs.iter().map(|r| peak_torques(r, names.len())).collect();
    for (j, n) in names.iter().enumerate() {
        let _ = write!(s, "| {n} | {} |", limits[j]);
        for p in &peaks {
            if limits[j] > 0.0 {
                let f = p[j] / limits[j];
                let _ = write!(s, " {f:.2}{} |", if f > 1.0 { " ⚠" } else { "" });
            } else {
                let _ = write!(s, " — |");
            }
        }
        let _ = writeln!(s);
    }
    for (r, p) in runs.iter().zip(&peaks) {
        let over: Vec<&str> = names
            .iter()
            .enumerate()
            .filter(|(j, _)| limits[*j] > 0.0 && p[*j] > limits[*j])
            .map(|(_, n)| n.as_str())
            .collect();
        let _ = writeln!(
            s,
            "\n`{}`: {}",
            r.name,
            if over.is_empty() {
                "every torque within its limit".to_string()
            } else {
                format!("above the limit at {}", over.join(", "))
            }
        );
    }
    joint_limits_markdown(&mut s, sc, runs);
    settling_markdown(&mut s, sc, runs);
    realism_markdown(&mut s, sc, runs);
    if !figures.is_empty() {
        let _ = writeln!(s, "\n## Figures\n");
        for f in figures {
            let _ = writeln!(s, "![{f}]({f})");
        }
    }
    s
}

/// Whether coordinate `name` of `sc`'s robot is a prismatic joint (its limits in m).
pub(crate) fn prismatic(sc: &UrdfScenario, name: &str) -> bool {
    sc.robot
        .multibody
        .bodies
        .iter()
        .any(|b| b.joint == name && b.kind == passim::tree::JointKind::Prismatic)
}

/// One line per joint limit run `r` crossed: `run apbc-payload: arm_1_joint reference above
/// its upper limit 2.749 rad for 3.20 s (max 2.9 rad)`.
pub fn limit_warnings(sc: &UrdfScenario, r: &UrdfRunResult) -> Vec<String> {
    r.limits
        .iter()
        .map(|v| format!("run {}: {}", r.name, v.text(prismatic(sc, &v.joint))))
        .collect()
}

/// The report's section on the URDF joint limits: every limit a run's reference or state
/// crossed, or that none did.
fn joint_limits_markdown(s: &mut String, sc: &UrdfScenario, runs: &[UrdfRunResult]) {
    let _ = writeln!(
        s,
        "\n## Joint limits\n\nThe URDF's position limits (`lower`, `upper`; continuous joints have none) and velocity \
         limits against each run's reference and simulated state, at every integration step; time outside by the \
         trapezoidal rule on the step points.{}\n",
        if sc.stops.is_some() {
            " The joints have stops at their position limits (`[limits] enforce = true`)."
        } else {
            ""
        }
    );
    if runs.iter().all(|r| r.limits.is_empty()) {
        let _ = writeln!(s, "Every reference and state stayed within its joint's limits.");
        return;
    }
    let _ = writeln!(s, "| run | joint | what | limit | value | extreme | time outside [s] |");
    let _ = writeln!(s, "|---|---|---|---|---:|---:|---:|");
    for r in runs {
        for v in &r.limits {
            let what = match v.what {
                passim::LimitedQuantity::Reference => "reference",
                _ => "state",
            };
            let limit = match v.limit {
                passim::LimitKind::Lower => "lower",
                passim::LimitKind::Upper => "upper",
                _ => "velocity",
            };
            let _ = writeln!(
                s,
                "| {} | {} | {what} | {limit} | {} | {:.4} | {:.3} |",
                r.name, v.joint, v.value, v.extreme, v.time
            );
        }
    }
}

/// The copy of the URDF file in the output directory of a URDF run, beside
/// [`SCENARIO_COPY`], which names it.
pub const URDF_COPY: &str = "robot.urdf";

/// The `scenario.toml` of an output directory: the scenario as given (comments and all),
/// with `[model] urdf` naming the copy [`URDF_COPY`] beside it and `urdf_hash` its hash,
/// so that `passim run DIR/scenario.toml` runs the same study from anywhere.
pub fn scenario_copy(source: &str, urdf: &str, hash: &str) -> Result<String> {
    let mut doc: toml_edit::DocumentMut = source.parse().context("scenario copy")?;
    let model = doc["model"]
        .as_table_like_mut()
        .context("scenario copy: [model] is not a table")?;
    if urdf != URDF_COPY {
        let mut name = toml_edit::Value::from(URDF_COPY);
        name.decor_mut().set_suffix(format!(" # copy of {urdf}"));
        model.insert("urdf", toml_edit::Item::Value(name));
    }
    model.insert("urdf_hash", toml_edit::value(hash));
    Ok(doc.to_string())
}

/// The figures of the study: its `[[figure]]` entries, or without any the errors and
/// torques of the runs without and with the payload (a group without runs gives none), the
/// base's path and, with APBC runs, their parameter estimates.
pub fn figures_to_draw(sc: &UrdfScenario) -> Vec<FigureSpec> {
    if !sc.file.figures.is_empty() {
        return sc.file.figures.clone();
    }
    let name = &sc.file.name;
    let figure = |file: String, kind, title: String, runs: Vec<String>| FigureSpec {
        file,
        kind,
        runs,
        title: format!("{name}: {title}"),
        time: None,
    };
    let runs = |keep: &dyn Fn(usize) -> bool| -> Vec<String> {
        (0..sc.file.runs.len())
            .filter(|&i| keep(i))
            .map(|i| sc.file.runs[i].name.clone())
            .collect()
    };
    let mut out = Vec::new();
    for (label, payload) in [("nominal", false), ("payload", true)] {
        let group = runs(&|i| sc.file.runs[i].payload == payload);
        if group.is_empty() {
            continue;
        }
        let what = match (payload, sc.file.payloads.first()) {
            (false, _) => "no payload".to_string(),
            (true, Some(p)) => format!("{} kg payload on {} from t = {} s", p.mass, p.link, p.start),
            (true, None) => "payload".into(),
        };
        out.push(figure(
            format!("errors-{label}.png"),
            FigureKind::Errors,
            format!("tracking errors e = η − η_d, {what}"),
            group.clone(),
        ));
        out.push(figure(
            format!("torques-{label}.png"),
            FigureKind::Torques,
            format!("torques against the URDF effort limits, {what}"),
            group,
        ));
    }
    out.push(figure(
        "path.png".into(),
        FigureKind::Path,
        "base path (top view)".into(),
        runs(&|_| true),
    ));
    let adaptive = runs(&|i| sc.controllers[i].name() == "apbc");
    if !adaptive.is_empty() {
        out.push(figure(
            "alpha.png".into(),
            FigureKind::Alpha,
            "APBC's parameter estimates α̂ and the true values".into(),
            adaptive,
        ));
    }
    out
}

/// Runs the URDF study `sc` (file text `source`, in directory `dir`) into `out`.
pub fn run_study(sc: &UrdfScenario, source: &str, dir: &Path, out: &Path, args: &StudyOptions) -> Result<ExitCode> {
    if args.threads == Some(0) {
        return Err(UsageError("--threads: expected a number >= 1, got 0".into()).into());
    }
    let urdf_path = UrdfScenario::urdf_path(&sc.file, dir);
    let urdf_bytes = std::fs::read(&urdf_path).map_err(|e| {
        UsageError(format!(
            "{}: `model.urdf`: cannot read {}: {e}",
            sc.source,
            urdf_path.display()
        ))
    })?;
    let hash = passim::urdf_hash(&urdf_bytes);
    let copy = scenario_copy(source, &sc.file.model.urdf, &hash)?;
    let mut dir = manifest::OutputDir::prepare(out, args.force)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads.unwrap_or(0))
        .build()
        .context("cannot start worker threads")?;
    let start = Instant::now();
    let n = sc.file.runs.len();
    eprintln!(
        "passim: scenario `{}`: {}, robot {} ({} coordinates)",
        sc.file.name,
        output::plural(n, "run"),
        sc.file.model.urdf,
        sc.robot.n()
    );
    for w in &sc.warnings {
        eprintln!("warning: {w}");
    }
    let done = std::sync::atomic::AtomicUsize::new(0);
    let results: Vec<UrdfRunResult> = pool.install(|| {
        (0..n)
            .into_par_iter()
            .map(|i| {
                let r = run_one(sc, i)?;
                let k = done.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1;
                eprintln!("  [{k}/{n}] {}: {}", r.name, status_text(sc, &r.outcome.status));
                Ok(r)
            })
            .collect::<Result<_>>()
    })?;
    for r in &results {
        for w in limit_warnings(sc, r) {
            eprintln!("warning: {w}");
        }
    }
    for r in &results {
        dir.write(&format!("{}.csv", r.name), &csv_bytes(sc, r)?)?;
    }
    let mut summary = summary_json(sc, &results);
    summary["urdf_hash"] = json!(hash);
    let mut text = serde_json::to_string_pretty(&summary)?;
    text.push('\n');
    dir.write("summary.json", text.as_bytes())?;
    dir.write(SCENARIO_COPY, copy.as_bytes())?;
    dir.write(URDF_COPY, &urdf_bytes)?;
    let mut figures = Vec::new();
    if !args.no_plots {
        figures = crate::plots::draw_figures(&pool, sc, &figures_to_draw(sc), &results, &dir)?;
        let task = urdf_task_runs(&results);
        if !task.is_empty() {
            let f = crate::task_plots::TASK_FIGURE;
            let frame = sc.file.task.as_ref().map_or("frame", |t| t.frame.as_str());
            crate::task_plots::draw_task(&sc.file.name, frame, sc.file.simulation.horizon, &task, &out.join(f))
                .with_context(|| format!("figure {f}"))?;
            dir.record(f);
            figures.push(f.to_string());
        }
    }
    dir.write("report.md", report_markdown(sc, &results, &figures).as_bytes())?;
    dir.finish()?;
    eprintln!(
        "passim: total {:.2} s; wrote {} CSV, summary.json, scenario.toml, robot.urdf, report.md and {} to {}",
        start.elapsed().as_secs_f64(),
        results.len(),
        output::plural(figures.len(), "figure"),
        out.display()
    );
    let mut stdout = std::io::stdout().lock();
    stdout.write_all(summary_table(sc, &results).as_bytes())?;
    stdout.flush()?;
    Ok(crate::study_exit_code(
        results.iter().map(|r| (r.name.as_str(), &r.outcome.status)),
    ))
}
