//! Figures of a URDF study: one panel per joint, titled by the joint's name, one line per
//! run in its controller's colour (the colours of every other figure of the tool). Torque
//! panels show the URDF effort limit as dashed lines.

use std::path::Path;

use anyhow::Result;
use passim::UrdfScenario;
use plotters::prelude::*;

use crate::plots::controller_color;
use crate::render::{de, write_figure, FAMILY};
use crate::urdf_study::UrdfRunResult;

/// What a figure shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// Tracking errors `e_i = η_i − η_d,i`.
    Errors,
    /// Torques `τ_i` with the effort limits.
    Torques,
}

/// One figure: file, title, what, and which runs (indices).
#[derive(Clone, Debug)]
pub struct Figure {
    /// File name (`.png` or `.svg`).
    pub file: String,
    /// Title.
    pub title: String,
    /// What it shows.
    pub kind: Kind,
    /// The runs drawn.
    pub runs: Vec<usize>,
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
            kind: Kind::Errors,
            runs: idx.clone(),
        });
        out.push(Figure {
            file: format!("torques-{label}.png"),
            title: format!(
                "{}: torques against the URDF effort limits (dashed), {what}",
                sc.file.name
            ),
            kind: Kind::Torques,
            runs: idx,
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

/// Draws figure `f` into `path`.
pub fn draw(sc: &UrdfScenario, f: &Figure, runs: &[UrdfRunResult], path: &Path) -> Result<()> {
    let names = sc.robot.coordinates();
    let n = names.len();
    let cols = 4;
    let rows = n.div_ceil(cols);
    let size = (1900, 140 + 330 * rows as u32);
    let horizon = sc.file.simulation.horizon;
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
        let areas = panels.split_evenly((rows, cols));
        for (j, area) in areas.iter().enumerate().take(n) {
            let value = |r: &passim::DynRecord| match f.kind {
                Kind::Errors => r.error(j),
                Kind::Torques => r.tau[j],
            };
            let limit = sc.robot.limits()[j].effort;
            let mut all: Vec<f64> = f.runs.iter().flat_map(|&i| runs[i].records.iter().map(value)).collect();
            if f.kind == Kind::Torques && limit > 0.0 {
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
            let unit = match (f.kind, prismatic) {
                (Kind::Errors, true) => "m",
                (Kind::Errors, false) => "rad",
                (Kind::Torques, true) => "N",
                (Kind::Torques, false) => "N·m",
            };
            let mut chart = ChartBuilder::on(area)
                .caption(format!("{} [{unit}]", names[j]), (FAMILY, 20))
                .margin(8)
                .x_label_area_size(30)
                .y_label_area_size(70)
                .build_cartesian_2d(0.0..horizon, lo..hi)
                .map_err(de)?;
            chart
                .configure_mesh()
                .x_labels(6)
                .y_labels(5)
                .label_style((FAMILY, 14))
                .y_label_formatter(&|v| {
                    // A tick at zero computed as a rounding residue (-5.6e-17) reads as 0.
                    if v.abs() < 1e-9 * (hi - lo) {
                        "0".to_string()
                    } else {
                        format!("{v:.2e}")
                    }
                })
                .draw()
                .map_err(de)?;
            if f.kind == Kind::Torques && limit > 0.0 && limit <= hi {
                for l in [limit, -limit] {
                    chart
                        .draw_series(DashedLineSeries::new(
                            vec![(0.0, l), (horizon, l)],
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
                chart
                    .draw_series(LineSeries::new(
                        r.records
                            .iter()
                            .map(|rec| (rec.t, value(rec)))
                            .filter(|p| p.1.is_finite()),
                        c.stroke_width(2),
                    ))
                    .map_err(de)?;
            }
        }
        Ok(())
    })
}
