//! The task-space figure of a URDF study with task-space controllers (`task.png`): the
//! frame's path against its reference seen from the side (world `x–z`) and from above
//! (`x–y`), and the position error `‖p − p_d‖` over time (log scale), one colour per run.

use std::path::Path;

use anyhow::Result;
use passim::UrdfScenario;
use plotters::prelude::*;

use crate::render::{de, write_figure, FAMILY};
use crate::urdf_study::UrdfRunResult;

/// The figure's file name.
pub const TASK_FIGURE: &str = "task.png";

/// The runs with a task-space controller (indices into `runs`).
pub fn task_runs(runs: &[UrdfRunResult]) -> Vec<usize> {
    (0..runs.len())
        .filter(|&i| runs[i].records.first().is_some_and(|r| r.task.is_some()))
        .collect()
}

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-3);
    (lo - pad, hi + pad)
}

/// Draws `task.png` for the task runs `idx` of `runs` into `path`.
pub fn draw_task(sc: &UrdfScenario, runs: &[UrdfRunResult], idx: &[usize], path: &Path) -> Result<()> {
    let frame = sc.file.task.as_ref().map_or("frame", |t| t.frame.as_str());
    let color = |k: usize| Palette99::pick(k).to_rgba();
    write_figure(path, (1900, 1300), |root| {
        let (title, rest) = root.split_vertically(60);
        title
            .titled(
                &format!("{}: {frame} against its reference (dashed black)", sc.file.name),
                (FAMILY, 30),
            )
            .map_err(de)?;
        // The entries in rows of at most the figure's width (one row of 44 px, 40 px more
        // for each further row).
        let mut places = Vec::with_capacity(idx.len());
        let (mut x, mut y) = (20, 0);
        for &i in idx {
            let w = 70 + 11 * runs[i].name.chars().count() as i32;
            if x > 20 && x + w > 1880 {
                (x, y) = (20, y + 40);
            }
            places.push((x, y));
            x += w;
        }
        let (legend, rest) = rest.split_vertically(44 + y.max(0) as u32);
        for (k, (&i, &(x, y))) in idx.iter().zip(&places).enumerate() {
            legend
                .draw(&PathElement::new(
                    vec![(x, y + 22), (x + 40, y + 22)],
                    color(k).stroke_width(3),
                ))
                .map_err(de)?;
            legend
                .draw(&Text::new(runs[i].name.clone(), (x + 48, y + 12), (FAMILY, 20)))
                .map_err(de)?;
        }
        let (top, bottom) = rest.split_vertically(700);
        let views = top.split_evenly((1, 2));
        for (view, (a, b, caption)) in views
            .iter()
            .zip([(0, 2, "side view: x–z [m]"), (0, 1, "top view: x–y [m]")])
        {
            let pts = |i: usize, off: usize| -> Vec<(f64, f64)> {
                runs[i]
                    .records
                    .iter()
                    .filter_map(|r| r.task.map(|t| (t[off + a], t[off + b])))
                    .collect()
            };
            let all: Vec<(f64, f64)> = idx
                .iter()
                .flat_map(|&i| pts(i, 0).into_iter().chain(pts(i, 3)))
                .collect();
            let (x0, x1) = range(all.iter().map(|p| p.0));
            let (y0, y1) = range(all.iter().map(|p| p.1));
            let mut chart = ChartBuilder::on(view)
                .caption(caption, (FAMILY, 20))
                .margin(10)
                .x_label_area_size(30)
                .y_label_area_size(70)
                .build_cartesian_2d(x0..x1, y0..y1)
                .map_err(de)?;
            chart.configure_mesh().label_style((FAMILY, 14)).draw().map_err(de)?;
            for (k, &i) in idx.iter().enumerate() {
                chart
                    .draw_series(LineSeries::new(pts(i, 0), color(k).stroke_width(2)))
                    .map_err(de)?;
            }
            if let Some(&i) = idx.first() {
                chart
                    .draw_series(DashedLineSeries::new(pts(i, 3), 10, 6, BLACK.stroke_width(1)))
                    .map_err(de)?;
            }
        }
        let err = |i: usize| -> Vec<(f64, f64)> {
            runs[i]
                .records
                .iter()
                .filter_map(|r| r.task.map(|t| (r.t, passim::table::task_error(&t).max(1e-12).log10())))
                .collect()
        };
        let (e0, e1) = range(idx.iter().flat_map(|&i| err(i)).map(|p| p.1));
        let mut chart = ChartBuilder::on(&bottom)
            .caption(format!("‖p − p_d‖ of {frame} [m] (log scale)"), (FAMILY, 20))
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..sc.file.simulation.horizon, e0..e1)
            .map_err(de)?;
        chart
            .configure_mesh()
            .label_style((FAMILY, 14))
            .y_label_formatter(&|v| format!("{:.0e}", 10f64.powf(*v)))
            .draw()
            .map_err(de)?;
        for (k, &i) in idx.iter().enumerate() {
            chart
                .draw_series(LineSeries::new(err(i), color(k).stroke_width(2)))
                .map_err(de)?;
        }
        Ok(())
    })
}
