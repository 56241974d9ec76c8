//! The task-space outputs of a study with task-space controllers, for either robot kind
//! (a paper model or a URDF robot, through [`TaskRun`]): the RMS and largest position error
//! per window (`summary.json`, `report.md`) and the figure `task.png`: the frame's path
//! against its reference seen from the side (world `x–z`) and from above (`x–y`), and the
//! position error `‖p − p_d‖` over time (log scale), one colour per run.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Result;
use plotters::prelude::*;

use crate::render::{de, write_figure, FAMILY};

/// The figure's file name.
pub const TASK_FIGURE: &str = "task.png";

/// One run of a task-space controller: its name and, per output record, the time and
/// `[x, y, z, x_d, y_d, z_d]` of the frame (m, world).
pub struct TaskRun {
    /// The run's name.
    pub name: String,
    /// `(t, task)` of each output record.
    pub points: Vec<(f64, [f64; 6])>,
}

/// The runs with a task-space controller among `runs` (each as its name and its records'
/// time and task entry), in their order.
pub fn task_runs<'a, I>(runs: impl Iterator<Item = (&'a str, I)>) -> Vec<TaskRun>
where
    I: Iterator<Item = (f64, Option<[f64; 6]>)>,
{
    runs.filter_map(|(name, records)| {
        let mut records = records.peekable();
        records.peek()?.1?;
        Some(TaskRun {
            name: name.to_string(),
            points: records.map(|(t, x)| (t, x.unwrap_or([f64::NAN; 6]))).collect(),
        })
    })
    .collect()
}

/// The RMS and the largest position error `‖p − p_d‖` (m) of `run` over the output records
/// in `window` (NaN for a window without records).
pub fn task_window(run: &TaskRun, window: &passim::Window) -> (f64, f64) {
    let (mut sum, mut max, mut k) = (0.0f64, f64::NAN, 0usize);
    for (_, x) in run.points.iter().filter(|(t, _)| window.contains(*t)) {
        let e = passim::table::task_error(x);
        sum += e * e;
        max = if k == 0 { e } else { max.max(e) };
        k += 1;
    }
    (if k == 0 { f64::NAN } else { (sum / k as f64).sqrt() }, max)
}

/// The task-space table of `report.md` for frame `frame`: the RMS and largest position
/// error per window of `windows`, for the task runs `runs` (nothing without one), each
/// number as `cell` writes it (the report's own format).
pub fn task_markdown(
    s: &mut String,
    frame: &str,
    runs: &[TaskRun],
    windows: &[&passim::Window],
    cell: impl Fn(f64) -> String,
) {
    if runs.is_empty() {
        return;
    }
    let _ = writeln!(s, "\n## Task space: `{frame}`\n");
    let _ = writeln!(
        s,
        "Position error ‖p − p_d‖ (m) over the output records of each window.\n"
    );
    let _ = write!(s, "| run |");
    for w in windows {
        let _ = write!(s, " RMS [{}] | max [{}] |", w.name, w.name);
    }
    let _ = writeln!(s, "\n|---|{}", "---:|---:|".repeat(windows.len()));
    for r in runs {
        let _ = write!(s, "| {} |", r.name);
        for w in windows {
            let (rms, max) = task_window(r, w);
            let _ = write!(s, " {} | {} |", cell(rms), cell(max));
        }
        let _ = writeln!(s);
    }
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

/// Draws `task.png` of study `study` (its name) for frame `frame` and the task runs `runs`
/// over `[0, horizon]` into `path`.
pub fn draw_task(study: &str, frame: &str, horizon: f64, runs: &[TaskRun], path: &Path) -> Result<()> {
    let color = |k: usize| Palette99::pick(k).to_rgba();
    write_figure(path, (1900, 1300), |root| {
        let (title, rest) = root.split_vertically(60);
        title
            .titled(
                &format!("{study}: {frame} against its reference (dashed black)"),
                (FAMILY, 30),
            )
            .map_err(de)?;
        let (legend, rest) = rest.split_vertically(44);
        let mut x = 20;
        for (k, run) in runs.iter().enumerate() {
            legend
                .draw(&PathElement::new(vec![(x, 22), (x + 40, 22)], color(k).stroke_width(3)))
                .map_err(de)?;
            legend
                .draw(&Text::new(run.name.clone(), (x + 48, 12), (FAMILY, 20)))
                .map_err(de)?;
            x += 70 + 11 * run.name.chars().count() as i32;
        }
        let (top, bottom) = rest.split_vertically(700);
        let views = top.split_evenly((1, 2));
        for (view, (a, b, caption)) in views
            .iter()
            .zip([(0, 2, "side view: x–z [m]"), (0, 1, "top view: x–y [m]")])
        {
            let pts = |i: usize, off: usize| -> Vec<(f64, f64)> {
                runs[i].points.iter().map(|(_, t)| (t[off + a], t[off + b])).collect()
            };
            let all: Vec<(f64, f64)> = (0..runs.len())
                .flat_map(|i| pts(i, 0).into_iter().chain(pts(i, 3)))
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
            for k in 0..runs.len() {
                chart
                    .draw_series(LineSeries::new(pts(k, 0), color(k).stroke_width(2)))
                    .map_err(de)?;
            }
            if !runs.is_empty() {
                chart
                    .draw_series(DashedLineSeries::new(pts(0, 3), 10, 6, BLACK.stroke_width(1)))
                    .map_err(de)?;
            }
        }
        let err = |i: usize| -> Vec<(f64, f64)> {
            runs[i]
                .points
                .iter()
                .map(|(t, x)| (*t, passim::table::task_error(x).max(1e-12).log10()))
                .collect()
        };
        let (e0, e1) = range((0..runs.len()).flat_map(err).map(|p| p.1));
        let mut chart = ChartBuilder::on(&bottom)
            .caption(format!("‖p − p_d‖ of {frame} [m] (log scale)"), (FAMILY, 20))
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..horizon, e0..e1)
            .map_err(de)?;
        chart
            .configure_mesh()
            .label_style((FAMILY, 14))
            .y_label_formatter(&|v| format!("{:.0e}", 10f64.powf(*v)))
            .draw()
            .map_err(de)?;
        for k in 0..runs.len() {
            chart
                .draw_series(LineSeries::new(err(k), color(k).stroke_width(2)))
                .map_err(de)?;
        }
        Ok(())
    })
}
