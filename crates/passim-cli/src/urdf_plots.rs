//! Figures of a URDF study: one panel per joint, titled by the joint's name, one line per
//! run in its controller's colour (the colours of every other figure of the tool). Torque
//! panels show the URDF effort limit as dashed lines. `path` and `alpha` are drawn by the
//! paper study's code ([`crate::plots`]): the base's top view against the reference, and
//! one panel per adapted parameter.

use std::path::Path;

use anyhow::Result;
use passim::{FigureKind, UrdfScenario};
use plotters::prelude::*;

use crate::plots::{
    controller_color, controller_style, distinct_styles, draw_path, framed, line_entry, path_entries, time_panel,
    time_segments, truth_line, Entry, Event, PanelOptions, PathView, RunPath, Series,
};
use crate::render::{de, write_figure, FAMILY};
use crate::urdf_study::UrdfRunResult;

/// One figure: file, title, what, which runs (indices) and the time range shown.
#[derive(Clone, Debug)]
pub struct Figure {
    /// File name (`.png` or `.svg`).
    pub file: String,
    /// Title.
    pub title: String,
    /// What it shows.
    pub kind: FigureKind,
    /// The runs drawn.
    pub runs: Vec<usize>,
    /// `[t0, t1]` shown; `None`: the whole horizon.
    pub time: Option<[f64; 2]>,
}

/// The figures of the study: its `[[figure]]` entries, or the default ones without any.
pub fn figures(sc: &UrdfScenario, runs: &[UrdfRunResult]) -> Vec<Figure> {
    if sc.file.figures.is_empty() {
        return default_figures(sc, runs);
    }
    sc.file
        .figures
        .iter()
        .map(|f| Figure {
            file: f.file.clone(),
            title: f.title.clone(),
            kind: f.kind,
            runs: f
                .runs
                .iter()
                .map(|name| runs.iter().position(|r| &r.name == name).expect("validated run name"))
                .collect(),
            time: f.time,
        })
        .collect()
}

/// Errors and torques of the runs without and with the payload (a group without runs
/// gives no figure).
pub fn default_figures(sc: &UrdfScenario, runs: &[UrdfRunResult]) -> Vec<Figure> {
    let mut out = Vec::new();
    for (label, payload) in [("nominal", false), ("payload", true)] {
        let idx: Vec<usize> = (0..runs.len()).filter(|&i| runs[i].payload == payload).collect();
        if idx.is_empty() {
            continue;
        }
        let what = if payload {
            match sc.file.payloads.first() {
                Some(p) => format!("{} kg payload on {} from t = {} s", p.mass, p.link, p.start),
                None => "payload".into(),
            }
        } else {
            "no payload".into()
        };
        out.push(Figure {
            file: format!("errors-{label}.png"),
            title: format!("{}: tracking errors e = η − η_d, {what}", sc.file.name),
            kind: FigureKind::Errors,
            runs: idx.clone(),
            time: None,
        });
        out.push(Figure {
            file: format!("torques-{label}.png"),
            title: format!(
                "{}: torques against the URDF effort limits (dashed), {what}",
                sc.file.name
            ),
            kind: FigureKind::Torques,
            runs: idx,
            time: None,
        });
    }
    out.push(Figure {
        file: "path.png".into(),
        title: format!("{}: base path (top view)", sc.file.name),
        kind: FigureKind::Path,
        runs: (0..runs.len()).collect(),
        time: None,
    });
    let adaptive: Vec<usize> = (0..runs.len()).filter(|&i| runs[i].controller == "apbc").collect();
    if !adaptive.is_empty() {
        out.push(Figure {
            file: "alpha.png".into(),
            title: format!("{}: APBC's parameter estimates α̂ and the true values", sc.file.name),
            kind: FigureKind::Alpha,
            runs: adaptive,
            time: None,
        });
    }
    out
}

/// Size of the path figure (px), as the paper study's.
const SIZE_PATH: (u32, u32) = (1300, 1200);

/// The parameters of `α` that some run of `runs` adapts (`Γ_α > 0`), in order.
fn adapted(sc: &UrdfScenario, runs: &[&UrdfRunResult]) -> Vec<usize> {
    let mut out: Vec<usize> = Vec::new();
    for r in runs {
        if let Some(passim::DynController::Apbc {
            gamma_alpha,
            adapt_parameters: true,
            ..
        }) = sc.run_index(&r.name).map(|i| &sc.controllers[i])
        {
            out.extend((0..gamma_alpha.len()).filter(|&k| gamma_alpha[k] > 0.0));
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}

/// The unit of a parameter named `link.p` ([`passim::UrdfRobot::parameter_names`]).
fn parameter_unit(name: &str) -> &'static str {
    match name.rsplit('.').next() {
        Some("m") => "mass [kg]",
        Some(p) if p.starts_with("mc") => "first moment [kg·m]",
        _ => "inertia [kg·m²]",
    }
}

/// Draws a `path` or `alpha` figure in the frame and with the panels of the paper study's
/// figures ([`crate::plots`]): the base's top view against the reference, or one panel per
/// adapted parameter with each run's `α̂` and the true values (black dashed with the
/// payload attached, grey without).
fn draw_framed(sc: &UrdfScenario, f: &Figure, runs: &[UrdfRunResult], path: &Path) -> Result<()> {
    let drawn: Vec<&UrdfRunResult> = f.runs.iter().map(|&i| &runs[i]).collect();
    let styles = distinct_styles(
        drawn
            .iter()
            .map(|r| controller_style(r.controller, r.payload || r.disturbance)),
    );
    let win = f.time.map_or((0.0, sc.file.simulation.horizon), |[a, b]| (a, b));
    let mut legend: Vec<Entry> = drawn
        .iter()
        .zip(&styles)
        .map(|(r, s)| line_entry(*s, &r.name))
        .collect();
    let notes: Vec<String> = drawn
        .iter()
        .filter_map(|r| match (&r.outcome.status, r.records.is_empty()) {
            (passim::Status::Diverged { t, reason }, _) => Some(format!(
                "{}: stopped at t = {t:.3} s ({})",
                r.name,
                crate::urdf_study::reason_text(sc, reason)
            )),
            (passim::Status::Completed, true) => Some(format!("{}: no records", r.name)),
            _ => None,
        })
        .collect();
    let payload_at = sc.file.payloads.iter().map(|p| p.start).reduce(f64::min);
    let switch_on = |r: &UrdfRunResult| {
        if r.payload {
            payload_at
        } else if r.disturbance {
            Some(sc.file.disturbance.start)
        } else {
            None
        }
    };
    let label = |r: &UrdfRunResult| if r.payload { "payload on" } else { "disturbance on" };
    if f.kind == FigureKind::Path {
        let tol = 1e-9 * (win.1 - win.0);
        let marked = drawn.iter().find(|r| {
            switch_on(r)
                .is_some_and(|ts| ts >= win.0 && ts <= win.1 && r.records.last().is_some_and(|x| x.t >= ts - tol))
        });
        path_entries(&mut legend, win.0, marked.map(|r| label(r)));
        let [x0, y0, _] = sc.file.initial.base;
        return write_figure(path, SIZE_PATH, |root| {
            let body = framed(root, &f.title, &legend, &notes)?;
            let view = PathView::new(
                &sc.reference.base,
                (x0, y0),
                win,
                drawn.iter().zip(&styles).map(|(r, s)| RunPath {
                    style: *s,
                    points: r.records.iter().map(|x| (x.t, x.q[0], x.q[1])).collect(),
                    switch_on: switch_on(r),
                }),
            );
            draw_path(&body, &view)
        });
    }
    let params = adapted(sc, &drawn);
    let names = sc.robot.parameter_names();
    // The true α with and without the payload, from the first run of each kind.
    let truths: Vec<&UrdfRunResult> = [true, false]
        .iter()
        .filter_map(|&p| drawn.iter().find(|r| r.payload == p).copied())
        .collect();
    for r in &truths {
        let what = match (truths.len(), r.payload) {
            (1, _) => "true α",
            (_, true) => "true α (payload)",
            _ => "true α (no payload)",
        };
        legend.push(line_entry(truth_line(r.payload), what));
    }
    let mut events: Vec<Event> = Vec::new();
    for (t, label) in [
        (
            drawn.iter().any(|r| r.payload).then_some(payload_at).flatten(),
            "payload on",
        ),
        (
            drawn.iter().any(|r| r.disturbance).then_some(sc.file.disturbance.start),
            "disturbance on",
        ),
    ] {
        if let Some(t) = t.filter(|t| t.is_finite() && *t >= win.0 && *t <= win.1) {
            events.push(Event { t, label });
        }
    }
    let cols = params.len().clamp(1, 5);
    let rows = params.len().div_ceil(cols).max(1);
    let size = (
        if cols > 2 { 1900 } else { 1600 },
        if rows <= 2 { 1000 } else { 200 + 400 * rows as u32 },
    );
    write_figure(path, size, |root| {
        let body = framed(root, &f.title, &legend, &notes)?;
        let panels = body.split_evenly((rows, cols));
        if params.is_empty() {
            let caption = "no parameter adapts in these runs";
            return time_panel(&panels[0], caption, "", win, &[], &events, PanelOptions::default());
        }
        for (panel, &k) in panels.iter().zip(&params) {
            let mut series: Vec<Series> = drawn
                .iter()
                .zip(&styles)
                .enumerate()
                .map(|(i, (r, style))| {
                    let estimate = |x: &passim::DynRecord| x.alpha_hat.as_ref().map_or(f64::NAN, |a| a[k]);
                    // Earlier runs wider, so that overlapping lines stay visible.
                    let width = 2 + (drawn.len() - 1 - i).min(1) as u32;
                    Series::new(*style, time_segments(&r.records, win, estimate)).width(width)
                })
                .collect();
            for r in &truths {
                series.push(Series::new(
                    truth_line(r.payload),
                    time_segments(&r.records, win, |x| x.alpha[k]),
                ));
            }
            // The title says what the lines are: the panel names only the parameter.
            time_panel(
                panel,
                &names[k],
                parameter_unit(&names[k]),
                win,
                &series,
                &events,
                PanelOptions::default(),
            )?;
        }
        Ok(())
    })
}

/// Colours of the second, third, … run of one controller in a figure (the first has the
/// controller's colour), so that runs of one controller with different settings (a robust
/// adaptation, say) stay apart.
const REPEAT_COLORS: [RGBColor; 6] = [
    RGBColor(214, 39, 40),
    RGBColor(23, 190, 207),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
];

/// The colour of run `i` in figure `f`: its controller's, or for a repeated controller one of
/// [`REPEAT_COLORS`].
fn run_color(f: &Figure, runs: &[UrdfRunResult], i: usize) -> RGBColor {
    let same = f
        .runs
        .iter()
        .take_while(|&&j| j != i)
        .filter(|&&j| runs[j].controller == runs[i].controller)
        .count();
    match same {
        0 => controller_color(runs[i].controller),
        k => REPEAT_COLORS[(k - 1) % REPEAT_COLORS.len()],
    }
}

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-9 * hi.abs().max(lo.abs()).max(1e-6));
    (lo - pad, hi + pad)
}

/// The value a figure shows of coordinate `j` in record `r` (`lyapunov`: `j` ignored);
/// log kinds as log10. `None`: the record has no such value.
fn value(kind: FigureKind, r: &passim::DynRecord, j: usize) -> Option<f64> {
    // |e| and V on a log axis: exact zeros sit at the axis' floor.
    let log = |v: f64| v.abs().max(1e-16).log10();
    match kind {
        FigureKind::Errors => Some(r.error(j)),
        FigureKind::LogErrors => Some(log(r.error(j))),
        FigureKind::Torques => Some(r.tau[j]),
        FigureKind::Tracking if j < 2 => Some(r.v[j]),
        FigureKind::Tracking => Some(r.eta[j]),
        FigureKind::DisturbanceEstimate => r.tau_hat.as_ref().map(|t| t[j]),
        FigureKind::Lyapunov => r.lyapunov.map(log),
        FigureKind::RbfWeights => r.rbf_weight_norm.map(log),
        _ => None,
    }
}

/// The reference drawn dashed beside [`value`]: `η_d` (the wheels' rates `v_d`), the
/// applied external torque against its estimate.
fn reference(kind: FigureKind, r: &passim::DynRecord, j: usize) -> Option<f64> {
    match kind {
        FigureKind::Tracking if j < 2 => Some(r.v_d[j]),
        FigureKind::Tracking => Some(r.eta_d[j]),
        FigureKind::DisturbanceEstimate => Some(r.tau_dist[j]),
        _ => None,
    }
}

/// Draws figure `f` into `path`.
pub fn draw(sc: &UrdfScenario, f: &Figure, runs: &[UrdfRunResult], path: &Path) -> Result<()> {
    if matches!(f.kind, FigureKind::Path | FigureKind::Alpha) {
        return draw_framed(sc, f, runs, path);
    }
    let names = sc.robot.coordinates();
    let single = matches!(f.kind, FigureKind::Lyapunov | FigureKind::RbfWeights);
    let n = if single { 1 } else { names.len() };
    let cols = if single { 1 } else { 4 };
    let rows = n.div_ceil(cols);
    let size = if single {
        (1400, 760)
    } else {
        (1900, 140 + 330 * rows as u32)
    };
    let (t0, t1) = f.time.map_or((0.0, sc.file.simulation.horizon), |[a, b]| (a, b));
    let log = matches!(
        f.kind,
        FigureKind::LogErrors | FigureKind::Lyapunov | FigureKind::RbfWeights
    );
    let dashed = matches!(f.kind, FigureKind::Tracking | FigureKind::DisturbanceEstimate);
    write_figure(path, size, |root| {
        let (title, rest) = root.split_vertically(60);
        title.titled(&f.title, (FAMILY, 30)).map_err(de)?;
        let (legend, panels) = rest.split_vertically(44);
        let mut x = 20;
        for &i in &f.runs {
            let r = &runs[i];
            let c = run_color(f, runs, i);
            legend
                .draw(&PathElement::new(vec![(x, 22), (x + 40, 22)], c.stroke_width(3)))
                .map_err(de)?;
            legend
                .draw(&Text::new(r.name.clone(), (x + 48, 12), (FAMILY, 20)))
                .map_err(de)?;
            x += 70 + 11 * r.name.chars().count() as i32;
        }
        if dashed {
            let what = if f.kind == FigureKind::Tracking {
                "dashed: reference"
            } else {
                "dashed: applied external torque; solid: its estimate"
            };
            legend.draw(&Text::new(what, (x + 20, 12), (FAMILY, 20))).map_err(de)?;
        }
        let areas = panels.split_evenly((rows, cols));
        for (j, area) in areas.iter().enumerate().take(n) {
            let shown = |r: &&passim::DynRecord| r.t >= t0 && r.t <= t1;
            let limit = sc.robot.limits()[j].effort;
            let mut all: Vec<f64> = f
                .runs
                .iter()
                .flat_map(|&i| runs[i].records.iter().filter(shown))
                .flat_map(|r| [value(f.kind, r, j), reference(f.kind, r, j)])
                .flatten()
                .collect();
            if f.kind == FigureKind::Torques && limit > 0.0 {
                // Show the limit when the torques come near it, not a flat line far away.
                let peak = all.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                if peak > 0.5 * limit {
                    all.extend([limit, -limit]);
                }
            }
            let (lo, hi) = range(all.into_iter());
            let prismatic = sc
                .robot
                .multibody
                .bodies
                .iter()
                .any(|b| b.joint == names[j] && b.kind == passim::tree::JointKind::Prismatic);
            let (pos, force) = if prismatic { ("m", "N") } else { ("rad", "N·m") };
            let caption = match f.kind {
                FigureKind::Lyapunov => "V (log scale)".to_string(),
                FigureKind::RbfWeights => "‖Ŵ‖_F (log scale)".to_string(),
                FigureKind::LogErrors => format!("|e| of {} [{pos}] (log scale)", names[j]),
                FigureKind::Tracking if j < 2 => format!("{} rate [rad/s]", names[j]),
                FigureKind::Tracking | FigureKind::Errors => format!("{} [{pos}]", names[j]),
                _ => format!("{} [{force}]", names[j]),
            };
            let mut chart = ChartBuilder::on(area)
                .caption(caption, (FAMILY, 20))
                .margin(8)
                .x_label_area_size(30)
                .y_label_area_size(70)
                .build_cartesian_2d(t0..t1, lo..hi)
                .map_err(de)?;
            chart
                .configure_mesh()
                .x_labels(6)
                .y_labels(5)
                .label_style((FAMILY, 14))
                .y_label_formatter(&|v| {
                    if log {
                        format!("{:.0e}", 10f64.powf(*v))
                    } else if v.abs() < 1e-9 * (hi - lo) {
                        // A tick at zero computed as a rounding residue (-5.6e-17) reads as 0.
                        "0".to_string()
                    } else {
                        format!("{v:.2e}")
                    }
                })
                .draw()
                .map_err(de)?;
            if f.kind == FigureKind::Torques && limit > 0.0 && limit <= hi {
                for l in [limit, -limit] {
                    chart
                        .draw_series(DashedLineSeries::new(
                            vec![(t0, l), (t1, l)],
                            8,
                            6,
                            BLACK.stroke_width(1),
                        ))
                        .map_err(de)?;
                }
            }
            for &i in &f.runs {
                let r = &runs[i];
                let c = run_color(f, runs, i);
                let points = |g: fn(FigureKind, &passim::DynRecord, usize) -> Option<f64>| {
                    r.records
                        .iter()
                        .filter(shown)
                        .filter_map(move |rec| g(f.kind, rec, j).map(|v| (rec.t, v)))
                        .filter(|p| p.1.is_finite())
                        .collect::<Vec<_>>()
                };
                if dashed {
                    chart
                        .draw_series(DashedLineSeries::new(points(reference), 10, 6, c.stroke_width(1)))
                        .map_err(de)?;
                }
                chart
                    .draw_series(LineSeries::new(points(value), c.stroke_width(2)))
                    .map_err(de)?;
            }
        }
        Ok(())
    })
}
