//! Figures of a URDF study: one panel per joint, titled by the joint's name, one line per
//! run in its controller's colour (the colours of every other figure of the tool). Torque
//! panels show the URDF effort limit as dashed lines.

use std::path::Path;

use anyhow::Result;
use passim::{FigureKind, UrdfScenario};
use plotters::prelude::*;

use crate::plots::controller_color;
use crate::render::{de, write_figure, FAMILY};
use crate::urdf_study::UrdfRunResult;

/// One figure: file, title, what, which runs (indices) and the time range shown.
#[derive(Clone, Debug)]
pub struct Figure {
    /// File name (`.png` or `.svg`).
    pub file: String,
    /// Title.
    pub title: String,
    /// What it shows (one of [`passim::URDF_FIGURE_KINDS`]).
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
    out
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
    let names = sc.robot.coordinates();
    let single = f.kind == FigureKind::Lyapunov;
    let n = if single { 1 } else { names.len() };
    let cols = if single { 1 } else { 4 };
    let rows = n.div_ceil(cols);
    let size = if single {
        (1400, 760)
    } else {
        (1900, 140 + 330 * rows as u32)
    };
    let (t0, t1) = f.time.map_or((0.0, sc.file.simulation.horizon), |[a, b]| (a, b));
    let log = matches!(f.kind, FigureKind::LogErrors | FigureKind::Lyapunov);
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
