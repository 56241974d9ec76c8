//! The task-space outputs of a study with task-space controllers, for either robot kind
//! (a paper model or a URDF robot, through [`TaskRun`]): the RMS and largest position error
//! per window (`summary.json`, `report.md`) and the figure `task.png`: the frame's path
//! against its reference seen from the side (world `x–z`) and from above (`x–y`), and the
//! position error `‖p − p_d‖` over time (log scale), one colour per run.

use std::fmt::Write as _;
use std::path::Path;

use crate::Result;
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
    /// The orientation error `‖e_R‖` (rad) at each output record, for a run with an
    /// orientation task.
    pub orientation: Option<Vec<f64>>,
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
            orientation: None,
        })
    })
    .collect()
}

/// The RMS and the largest position error `‖p − p_d‖` (m) of `run` over the output records
/// in `window` (NaN for a window without records).
pub fn task_window(run: &TaskRun, window: &passim::Window) -> (f64, f64) {
    let (mut sum, mut max, mut k) = (0.0f64, f64::NAN, 0usize);
    for (_, x) in run.points.iter().filter(|(t, _)| window.contains(*t)) {
        let e = passim::study::table::task_error(x);
        sum += e * e;
        max = if k == 0 { e } else { max.max(e) };
        k += 1;
    }
    (if k == 0 { f64::NAN } else { (sum / k as f64).sqrt() }, max)
}

/// The RMS and the largest orientation error `‖e_R‖` (rad) of `run` over the output
/// records in `window` (`None` for a run without an orientation task, NaN for a window
/// without records).
pub fn task_orientation_window(run: &TaskRun, window: &passim::Window) -> Option<(f64, f64)> {
    let angles = run.orientation.as_ref()?;
    let (mut sum, mut max, mut k) = (0.0f64, f64::NAN, 0usize);
    for (_, e) in run.points.iter().zip(angles).filter(|((t, _), _)| window.contains(*t)) {
        sum += e * e;
        max = if k == 0 { *e } else { max.max(*e) };
        k += 1;
    }
    Some((if k == 0 { f64::NAN } else { (sum / k as f64).sqrt() }, max))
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
    let oriented: Vec<&TaskRun> = runs.iter().filter(|r| r.orientation.is_some()).collect();
    if oriented.is_empty() {
        return;
    }
    let _ = writeln!(
        s,
        "\nOrientation error ‖e_R‖ = ‖log(R R_dᵀ)^∨‖ (rad) over the output records of each window \
         (the runs with an orientation task).\n"
    );
    let _ = write!(s, "| run |");
    for w in windows {
        let _ = write!(s, " RMS [{}] | max [{}] |", w.name, w.name);
    }
    let _ = writeln!(s, "\n|---|{}", "---:|---:|".repeat(windows.len()));
    for r in oriented {
        let _ = write!(s, "| {} |", r.name);
        for w in windows {
            let (rms, max) = task_orientation_window(r, w).unwrap_or((f64::NAN, f64::NAN));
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
        // The entries in rows of at most the figure's width (one row of 44 px, 40 px more
        // for each further row).
        let mut places = Vec::with_capacity(runs.len());
        let (mut x, mut y) = (20, 0);
        for run in runs {
            let w = 70 + 11 * run.name.chars().count() as i32;
            if x > 20 && x + w > 1880 {
                (x, y) = (20, y + 40);
            }
            places.push((x, y));
            x += w;
        }
        let (legend, rest) = rest.split_vertically(44 + y.max(0) as u32);
        for (k, (run, &(x, y))) in runs.iter().zip(&places).enumerate() {
            legend
                .draw(&PathElement::new(
                    vec![(x, y + 22), (x + 40, y + 22)],
                    color(k).stroke_width(3),
                ))
                .map_err(de)?;
            legend
                .draw(&Text::new(run.name.clone(), (x + 48, y + 12), (FAMILY, 20)))
                .map_err(de)?;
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
                .map(|(t, x)| (*t, passim::study::table::task_error(x).max(1e-12).log10()))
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
