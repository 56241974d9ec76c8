//! Figures of a study, drawn with plotters as SVG (see `render`: a `.png` is the SVG
//! rasterised, anti-aliased, with the embedded font), for either robot kind: the paper
//! model and a URDF robot are drawn by the same code from what [`FigureStudy`] says of
//! them (coordinate names and units, parameters, switch-on times).
//!
//! Every figure has the same frame: the title, a legend strip under it (with a line of
//! notes for runs that stopped early), then the panels. Time plots have one panel per
//! coordinate (`grid`: the paper's four in 2×2, a URDF robot's by joint name), one per
//! parameter for `alpha`, one panel for `lyapunov`, with one line per run; the path is one
//! top-view panel with equal scales on both axes. A run is drawn in its controller's
//! colour ([`controller_color`]), solid without disturbance and with long dashes when
//! disturbed, perturbed or with a payload, in every figure; references and true values are
//! black short dashes, a URDF effort limit grey short dashes. Ranges come from the data
//! shown (non-finite values skipped) and are never degenerate; a run without data gives an
//! empty panel with a note. In torque panels a start-up peak that would flatten everything
//! else is left off scale, and the panel says so with the peak's value and time.

use std::path::Path;

use crate::{Context, Result};
use passim::study::{FigureKind, FigureSpec};
use passim::Status;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::figure_study::{FigureRun, FigureStudy, Sample};
use crate::render::{de, Area, FAMILY};

/// Size of the one-panel figures (px).
const SIZE_ONE: (u32, u32) = (1400, 850);
/// Size of the path figure (px): nearly square, for the equal-aspect top view.
const SIZE_PATH: (u32, u32) = (1300, 1200);

const TITLE_SIZE: u32 = 38;
const CAPTION_SIZE: u32 = 26;
const LEGEND_SIZE: u32 = 22;
const TICK_SIZE: u32 = 18;
const AXIS_DESC_SIZE: u32 = 21;
const NOTE_SIZE: u32 = 20;

/// Left label area (tick labels and the rotated axis name), px.
const Y_LABEL_AREA: u32 = 104;
/// Bottom label area, px.
const X_LABEL_AREA: u32 = 62;
/// Margin around each chart, px.
const CHART_MARGIN: u32 = 14;

/// Rows of the legend strip, px.
const LEGEND_ROW: u32 = 34;

/// References and true values.
const REFERENCE: RGBColor = RGBColor(0, 0, 0);
const EVENT: RGBColor = RGBColor(110, 110, 110);
const NOTE: RGBColor = RGBColor(180, 20, 20);

/// Dashes (on, off; px) of references and true values.
const REFERENCE_DASH: (f64, f64) = (9.0, 7.0);
/// Dashes of disturbed or perturbed runs: long, so that they read as the same line.
const DISTURBED_DASH: (f64, f64) = (22.0, 6.0);

/// The colour of a controller (its `type`), the same in every figure of the tool, run
/// and sweep figures alike, and in the page of `passim view` (tab10 colours:
/// [`passim_view::controller_rgb`]).
pub fn controller_color(controller: &str) -> RGBColor {
    let [r, g, b] = passim_view::controller_rgb(controller);
    RGBColor(r, g, b)
}

/// How a line is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
struct LineStyle {
    /// Colour.
    pub color: RGBColor,
    /// Dash pattern (on, off; px), `None` for a solid line.
    pub dash: Option<(f64, f64)>,
}

/// The line of a run: its controller's colour; solid when nominal, long dashes when the
/// run is disturbed, perturbed or carries a payload.
fn run_style(r: &impl FigureRun) -> LineStyle {
    LineStyle {
        color: controller_color(r.controller()),
        dash: (r.disturbed() || r.varied()).then_some(DISTURBED_DASH),
    }
}

/// The lines of the runs of one figure: each run's [`run_style`], except that a run whose
/// style an earlier run of the figure already has (several runs of one controller, such as
/// the variants of a robust-adaptation study) gets a shade of its colour (darker, lighter,
/// …) and its own dash pattern, so that every run of a figure can be told apart.
fn figure_run_styles(runs: &[&impl FigureRun]) -> Vec<LineStyle> {
    const SHADES: [f64; 4] = [-0.45, 0.45, -0.7, 0.7];
    const DASHES: [Option<(f64, f64)>; 4] = [Some((14.0, 4.0)), Some((5.0, 4.0)), None, Some((30.0, 10.0))];
    let mut seen: Vec<LineStyle> = Vec::new();
    runs.iter()
        .map(|r| {
            let base = run_style(*r);
            let repeat = seen.iter().filter(|s| **s == base).count();
            seen.push(base);
            if repeat == 0 {
                return base;
            }
            let k = (repeat - 1) % SHADES.len();
            let f = SHADES[k];
            let shade = |c: u8| {
                let c = c as f64;
                (if f < 0.0 { c * (1.0 + f) } else { c + (255.0 - c) * f }).round() as u8
            };
            let RGBColor(r8, g8, b8) = base.color;
            LineStyle {
                color: RGBColor(shade(r8), shade(g8), shade(b8)),
                dash: DASHES[k],
            }
        })
        .collect()
}

const REFERENCE_STYLE: LineStyle = LineStyle {
    color: REFERENCE,
    dash: Some(REFERENCE_DASH),
};

/// Draws `spec` from `runs` into `path` (`.svg` or `.png`).
#[cfg(test)]
pub fn draw_figure<S: FigureStudy>(study: &S, spec: &FigureSpec, runs: &[&S::Run], path: &Path) -> Result<()> {
    crate::render::write_figure(path, figure_size(study, spec.kind, runs), |root| {
        draw_on(root, study, spec, runs)
    })
}

/// The bytes of `spec` drawn from `runs`, in the format of `path`'s extension (`.svg` or
/// `.png`), for the output directory's writer thread.
pub fn figure_bytes<S: FigureStudy>(study: &S, spec: &FigureSpec, runs: &[&S::Run], path: &Path) -> Result<Vec<u8>> {
    crate::render::figure_bytes(path, figure_size(study, spec.kind, runs), |root| {
        draw_on(root, study, spec, runs)
    })
}

/// Draws the figures `specs` of `study` from its `results` in parallel on `pool`, each
/// written by `dir`'s writer thread; returns their files in the order of `specs` (or the
/// first error in that order, whatever the threads).
pub fn draw_figures<S: FigureStudy>(
    pool: &rayon::ThreadPool,
    study: &S,
    specs: &[FigureSpec],
    results: &[S::Run],
    dir: &crate::manifest::OutputDir,
) -> Result<Vec<String>> {
    use rayon::prelude::*;
    let files = dir.files();
    let drawn: Vec<Result<String>> = pool.install(|| {
        specs
            .par_iter()
            .map(|f| {
                let runs: Vec<&S::Run> = f
                    .runs
                    .iter()
                    .filter_map(|name| results.iter().find(|r| r.name() == name))
                    .collect();
                let bytes =
                    figure_bytes(study, f, &runs, &dir.join(&f.file)).with_context(|| format!("figure {}", f.file))?;
                files.send(&f.file, Ok(bytes));
                Ok(f.file.clone())
            })
            .collect()
    });
    drawn.into_iter().collect()
}

fn figure_size<S: FigureStudy>(study: &S, kind: FigureKind, runs: &[&S::Run]) -> (u32, u32) {
    let (rows, cols) = match kind {
        FigureKind::Path => return SIZE_PATH,
        FigureKind::Lyapunov | FigureKind::RbfWeights => return SIZE_ONE,
        FigureKind::Alpha => grid(study.parameters(runs).len()),
        _ => grid(study.coordinates()),
    };
    let width = match cols {
        0..=2 => 1600,
        3 | 4 => 1900,
        _ => 2400,
    };
    (width, if rows <= 2 { 1000 } else { 200 + 400 * rows as u32 })
}

/// Rows and columns of `n` panels: two rows up to ten panels (the paper's four in 2×2),
/// at most five a row.
fn grid(n: usize) -> (usize, usize) {
    let rows = n.div_ceil(5).max(n.min(2)).max(1);
    (rows, n.div_ceil(rows).max(1))
}

fn font(size: u32) -> TextStyle<'static> {
    TextStyle::from((FAMILY, size).into_font()).color(&BLACK)
}

/// The frame of every figure: the title, under it the legend strip (`legend`, then the
/// `notes` on runs that stopped early); returns the area left for the panels.
fn framed<'a>(root: &Area<'a>, title: &str, legend: &[Entry], notes: &[String]) -> Result<Area<'a>> {
    let (head, body) = root.split_vertically(TITLE_SIZE + 26);
    let (w, h) = head.dim_in_pixel();
    let title_style = font(TITLE_SIZE).pos(Pos::new(HPos::Center, VPos::Center));
    head.draw(&Text::new(title, ((w / 2) as i32, h as i32 / 2), title_style))
        .map_err(de)?;
    let rows = legend_rows(&body, legend, w)?;
    let strip_h = LEGEND_ROW * (rows.len() as u32) + NOTE_SIZE.saturating_add(8) * (notes.len() as u32) + 8;
    let (strip, body) = body.split_vertically(strip_h);
    draw_legend(&strip, legend, &rows, notes)?;
    Ok(body)
}

/// The style of an effort limit: grey short dashes.
const LIMIT_STYLE: LineStyle = LineStyle {
    color: EVENT,
    dash: Some(REFERENCE_DASH),
};

fn draw_on<S: FigureStudy>(root: &Area, study: &S, spec: &FigureSpec, runs: &[&S::Run]) -> Result<()> {
    let win = time_window(study.horizon(), spec);
    let notes = run_notes(study, runs);
    let legend = legend_entries(study, spec.kind, runs, win);
    let body = framed(root, &spec.title, &legend, &notes)?;
    let events = study.events(runs, win);
    let styles = figure_run_styles(runs);
    let per_run = |f: &dyn Fn(&<S::Run as FigureRun>::Rec) -> f64| -> Vec<Series> {
        runs.iter()
            .enumerate()
            .map(|(k, r)| {
                // Earlier runs wider, so that overlapping lines stay visible.
                let width = 2 + (runs.len() - 1 - k).min(1) as u32;
                Series::new(styles[k], time_segments(r.records(), win, f)).width(width)
            })
            .collect()
    };
    // The true values of the runs of each kind (`varied`: perturbed or with a payload;
    // else disturbed), from the first run of the kind.
    let truths = |varied: bool| -> Vec<&S::Run> {
        let kind = |r: &S::Run| if varied { r.varied() } else { r.disturbed() };
        [true, false]
            .iter()
            .filter_map(|&p| runs.iter().find(|r| kind(r) == p).copied())
            .collect()
    };
    let n = study.coordinates();
    let panels = body.split_evenly(grid(n));
    let coordinates = panels.iter().enumerate().take(n);
    match spec.kind {
        FigureKind::Tracking => {
            let reference = longest(runs);
            for (i, panel) in coordinates {
                // The wheel angles are near-straight ramps: their rates show how they are
                // tracked.
                let wheel = i < 2;
                let value = move |x: &<S::Run as FigureRun>::Rec| if wheel { x.v()[i] } else { x.eta()[i] };
                let desired = move |x: &<S::Run as FigureRun>::Rec| if wheel { x.v_d()[i] } else { x.eta_d()[i] };
                let mut series = per_run(&value);
                if let Some(r) = reference {
                    series.push(Series::new(REFERENCE_STYLE, time_segments(r.records(), win, desired)));
                }
                let (caption, unit) = study.label(spec.kind, i);
                // The wheels spin up from rest: that start would flatten the rest.
                let opts = PanelOptions {
                    clip_transient: wheel,
                    unit: "rad/s",
                    log: false,
                };
                time_panel(panel, &caption, unit, win, &series, &events, opts)?;
            }
        }
        FigureKind::Errors | FigureKind::LogErrors => {
            let log = spec.kind == FigureKind::LogErrors;
            for (i, panel) in coordinates {
                let series = per_run(&|x| x.eta()[i] - x.eta_d()[i]);
                let (caption, unit) = study.label(spec.kind, i);
                let opts = PanelOptions {
                    log,
                    ..PanelOptions::default()
                };
                time_panel(panel, &caption, unit, win, &series, &events, opts)?;
            }
        }
        FigureKind::Torques => {
            let disturbed = runs.iter().find(|r| r.disturbed()).copied();
            for (i, panel) in coordinates {
                let mut series = per_run(&|x| x.tau()[i]);
                if let Some(r) = disturbed {
                    series.push(Series::new(
                        REFERENCE_STYLE,
                        time_segments(r.records(), win, |x| -x.tau_dist()[i]),
                    ));
                }
                // The effort limit, when the torques come near it (not a flat line far away).
                let peak = series
                    .iter()
                    .flat_map(|s| s.points())
                    .fold(0.0f64, |m, p| m.max(p.1.abs()));
                if let Some(limit) = study.effort_limit(i).filter(|l| peak > 0.5 * l) {
                    for l in [limit, -limit] {
                        series.push(Series::new(LIMIT_STYLE, vec![vec![(win.0, l), (win.1, l)]]));
                    }
                }
                let (caption, unit) = study.label(spec.kind, i);
                let opts = PanelOptions {
                    clip_transient: true,
                    unit: study.torque_unit(i),
                    log: false,
                };
                time_panel(panel, &caption, unit, win, &series, &events, opts)?;
            }
        }
        FigureKind::Alpha => {
            let params = study.parameters(runs);
            if params.is_empty() {
                let caption = "no parameter adapts in these runs";
                return time_panel(&body, caption, "", win, &[], &events, PanelOptions::default());
            }
            let truths = truths(true);
            for (panel, (k, caption, unit)) in body.split_evenly(grid(params.len())).iter().zip(&params) {
                let k = *k;
                let mut series = per_run(&|x| x.alpha_hat().map_or(f64::NAN, |a| a[k]));
                for r in &truths {
                    series.push(Series::new(
                        truth_line(r.varied()),
                        time_segments(r.records(), win, |x| x.alpha()[k]),
                    ));
                }
                time_panel(panel, caption, unit, win, &series, &events, PanelOptions::default())?;
            }
        }
        FigureKind::DisturbanceEstimate => {
            let truths = truths(false);
            for (i, panel) in coordinates {
                let mut series = per_run(&|x| x.tau_hat().map_or(f64::NAN, |a| a[i]));
                for r in &truths {
                    series.push(Series::new(
                        truth_line(r.disturbed()),
                        time_segments(r.records(), win, |x| x.tau_dist()[i]),
                    ));
                }
                let (caption, unit) = study.label(spec.kind, i);
                time_panel(panel, &caption, unit, win, &series, &events, PanelOptions::default())?;
            }
        }
        FigureKind::Lyapunov => {
            let series = per_run(&|x| x.lyapunov().unwrap_or(f64::NAN));
            let opts = PanelOptions {
                log: true,
                ..PanelOptions::default()
            };
            time_panel(&body, "V(t)", "V (log scale)", win, &series, &events, opts)?;
        }
        FigureKind::RbfWeights => {
            let series = per_run(&|x| x.rbf_weight_norm().unwrap_or(f64::NAN));
            let opts = PanelOptions {
                log: true,
                ..PanelOptions::default()
            };
            time_panel(&body, "‖Ŵ‖_F(t)", "‖Ŵ‖_F (log scale)", win, &series, &events, opts)?;
        }
        FigureKind::Path => path_panel(&body, study, runs, win)?,
    }
    Ok(())
}

/// A true-value line: black for a run whose parameters change (perturbation, payload) or
/// that is disturbed, grey for one whose do not.
fn truth_line(changed: bool) -> LineStyle {
    LineStyle {
        color: if changed { REFERENCE } else { EVENT },
        dash: Some(REFERENCE_DASH),
    }
}

/// The run with the most records (whose reference covers the most time).
fn longest<'a, R: FigureRun>(runs: &[&'a R]) -> Option<&'a R> {
    runs.iter().copied().fold(None, |best: Option<&R>, r| match best {
        Some(b) if b.records().len() >= r.records().len() => Some(b),
        _ => Some(r),
    })
}

/// The time axis: `spec.time`, or the whole horizon.
fn time_window(horizon: f64, spec: &FigureSpec) -> (f64, f64) {
    let (a, b) = match spec.time {
        Some([a, b]) => (a, b),
        None => (0.0, horizon),
    };
    if a.is_finite() && b.is_finite() && b > a {
        (a, b)
    } else {
        (0.0, 1.0)
    }
}

/// A line of a panel, split into finite pieces.
struct Series {
    style: LineStyle,
    width: u32,
    segments: Vec<Vec<(f64, f64)>>,
}

impl Series {
    fn new(style: LineStyle, segments: Vec<Vec<(f64, f64)>>) -> Self {
        Series {
            style,
            width: 2,
            segments,
        }
    }
    fn width(mut self, width: u32) -> Self {
        self.width = width;
        self
    }
    fn points(&self) -> impl Iterator<Item = &(f64, f64)> {
        self.segments.iter().flatten()
    }
}

/// Splits points into runs of finite points (a non-finite point breaks the line).
fn split_finite(points: impl Iterator<Item = (f64, f64)>) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut cur = Vec::new();
    for (x, y) in points {
        if x.is_finite() && y.is_finite() {
            cur.push((x, y));
        } else if !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// `(t, f(record))` for the records inside the window.
fn time_segments<R: Sample>(records: &[R], (t0, t1): (f64, f64), f: impl Fn(&R) -> f64) -> Vec<Vec<(f64, f64)>> {
    let tol = 1e-9 * (t1 - t0);
    split_finite(
        records
            .iter()
            .filter(|r| r.t() >= t0 - tol && r.t() <= t1 + tol)
            .map(|r| (r.t().clamp(t0, t1), f(r))),
    )
}

/// A vertical marker on the time axis.
pub struct Event {
    /// Time (s).
    pub t: f64,
    /// What happens then.
    pub label: &'static str,
}

/// A y-range covering `values` with a small margin; never empty or degenerate.
fn value_range<'a>(values: impl Iterator<Item = &'a f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for &v in values {
        if v.is_finite() {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    padded(lo, hi)
}

fn padded(lo: f64, hi: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) {
        return (-1.0, 1.0);
    }
    let mag = lo.abs().max(hi.abs());
    let span = hi - lo;
    if span <= mag * 1e-9 || span <= f64::MIN_POSITIVE {
        let pad = if mag > 0.0 { mag * 0.1 } else { 1.0 };
        let mid = 0.5 * (lo + hi);
        return (mid - pad, mid + pad);
    }
    let pad = 0.06 * span;
    (lo - pad, hi + pad)
}

/// Tick labels: fixed decimals suited to the range, or scientific for tiny or huge ones.
fn tick_formatter(lo: f64, hi: f64) -> impl Fn(&f64) -> String {
    let span = (hi - lo).abs();
    let mag = lo.abs().max(hi.abs());
    let scientific = !(1e-3..1e5).contains(&span) || mag >= 1e6;
    let decimals = if span > 0.0 {
        (-(span / 10.0).log10()).ceil().clamp(0.0, 6.0) as usize
    } else {
        0
    };
    let zero = span * 1e-9;
    move |v: &f64| {
        let v = if v.abs() <= zero { 0.0 } else { *v };
        if v == 0.0 {
            "0".to_string()
        } else if scientific {
            format!("{v:.2e}")
        } else {
            let s = format!("{v:.decimals$}");
            if s.contains('.') {
                s.trim_end_matches('0').trim_end_matches('.').to_string()
            } else {
                s
            }
        }
    }
}

/// Options of a time panel.
#[derive(Clone, Copy, Default)]
struct PanelOptions {
    /// Leave an initial peak off scale when it dwarfs the rest (noted in the panel).
    clip_transient: bool,
    /// Unit of the values, for the off-scale note.
    unit: &'static str,
    /// Draw `|value|` on a log10 axis.
    log: bool,
}

/// Most decades a log axis spans: values further below its top are left off scale.
const LOG_DECADES: f64 = 10.0;

/// Series in log space: `log10 |y|` (zeros break the line).
fn log_series(series: &[Series]) -> Vec<Series> {
    series
        .iter()
        .map(|s| Series {
            style: s.style,
            width: s.width,
            segments: s
                .segments
                .iter()
                .flat_map(|seg| split_finite(seg.iter().map(|&(t, y)| (t, y.abs().log10()))))
                .collect(),
        })
        .collect()
}

/// The log-space range of a log axis: whole decades around the values, at most
/// [`LOG_DECADES`] below the top.
fn log_range(series: &[Series]) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in series.iter().flat_map(|s| s.points()) {
        lo = lo.min(p.1);
        hi = hi.max(p.1);
    }
    if !(lo.is_finite() && hi.is_finite()) {
        return (-1.0, 1.0);
    }
    let top = hi.ceil().max(lo.floor() + 1.0);
    let bottom = lo.floor().max(top - LOG_DECADES);
    (bottom, top)
}

/// The ticks of a log axis (in log space): each decade, or every other one when many.
fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let step = if hi - lo > 6.0 { 2 } else { 1 };
    let (a, b) = (lo.ceil() as i32, hi.floor() as i32);
    (a..=b).filter(|k| (k - b) % step == 0).map(f64::from).collect()
}

/// The label of a log-axis tick at `10^k`.
fn log_label(k: &f64) -> String {
    let k = k.round() as i32;
    if (-3..=3).contains(&k) {
        let v = 10f64.powi(k);
        let d = (-k).max(0) as usize;
        format!("{v:.d$}")
    } else {
        format!("1e{k}")
    }
}

/// The y-range of a time panel, and the off-scale note when an initial transient is cut.
fn time_range(series: &[Series], (t0, t1): (f64, f64), opts: PanelOptions) -> ((f64, f64), Option<String>) {
    if opts.log {
        return (log_range(series), None);
    }
    let full = value_range(series.iter().flat_map(|s| s.points()).map(|p| &p.1));
    if !opts.clip_transient {
        return (full, None);
    }
    // The range after the first 5 % of the window; used when the whole range is more
    // than three times wider (a start-up spike that would flatten everything else).
    let cut = t0 + 0.05 * (t1 - t0);
    let late: Vec<f64> = series
        .iter()
        .flat_map(|s| s.points())
        .filter(|p| p.0 >= cut)
        .map(|p| p.1)
        .collect();
    if late.is_empty() {
        return (full, None);
    }
    let robust = value_range(late.iter());
    if full.1 - full.0 <= 3.0 * (robust.1 - robust.0) {
        return (full, None);
    }
    let peak = series
        .iter()
        .flat_map(|s| s.points())
        .filter(|p| p.1 < robust.0 || p.1 > robust.1)
        .fold(None::<(f64, f64)>, |m, &p| match m {
            Some(q) if q.1.abs() >= p.1.abs() => Some(q),
            _ => Some(p),
        });
    let note = peak.map(|(t, v)| {
        let v = if v.abs() >= 100.0 {
            format!("{v:.0}")
        } else {
            format!("{v:.1}")
        };
        format!("off scale: peak {v} {} at t = {t:.2} s", opts.unit)
    });
    (robust, note)
}

/// The parts of a polyline inside the band `lo ≤ y ≤ hi` (cut at the band's edges).
fn clip_y(seg: &[(f64, f64)], lo: f64, hi: f64) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    if seg.len() == 1 {
        if seg[0].1 >= lo && seg[0].1 <= hi {
            out.push(seg.to_vec());
        }
        return out;
    }
    let mut cur: Vec<(f64, f64)> = Vec::new();
    let lerp = |a: (f64, f64), b: (f64, f64), t: f64| (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
    for w in seg.windows(2) {
        let (a, b) = (w[0], w[1]);
        let (mut ta, mut tb) = (0.0_f64, 1.0_f64);
        let dy = b.1 - a.1;
        if dy == 0.0 {
            if a.1 < lo || a.1 > hi {
                ta = 1.0;
                tb = 0.0;
            }
        } else {
            let (u, v) = ((lo - a.1) / dy, (hi - a.1) / dy);
            ta = ta.max(u.min(v));
            tb = tb.min(u.max(v));
        }
        if ta > tb {
            if !cur.is_empty() {
                out.push(std::mem::take(&mut cur));
            }
            continue;
        }
        if cur.is_empty() {
            cur.push(lerp(a, b, ta));
        }
        cur.push(lerp(a, b, tb));
        if tb < 1.0 {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// A linear coordinate with the tick positions given (plotters' own choice of ticks
/// knows nothing of a log transform).
pub struct Ticked {
    inner: RangedCoordf64,
    ticks: Vec<f64>,
}

impl Ticked {
    /// The range `lo..hi` with ticks at `ticks`.
    pub fn new(lo: f64, hi: f64, ticks: Vec<f64>) -> Self {
        Ticked {
            inner: (lo..hi).into(),
            ticks,
        }
    }
}

impl Ranged for Ticked {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(value, limit)
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.inner.range()
    }
}

/// The chart of a time panel.
type TimeChart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, Ticked>>;

/// Draws a polyline, given in pixels of `area`, in `style`.
fn draw_line(area: &Area, px: &[(i32, i32)], style: LineStyle, width: u32) -> Result<()> {
    let px = thin_px(px);
    let pieces = match style.dash {
        Some((on, off)) => dash_pieces(&px, on, off),
        None => vec![px],
    };
    for piece in pieces.into_iter().filter(|p| p.len() >= 2) {
        area.draw(&PathElement::new(piece, style.color.stroke_width(width.max(1))))
            .map_err(de)?;
    }
    Ok(())
}

/// The pixels (in `area`) of data points of a chart.
fn to_pixels<X: Ranged<ValueType = f64>, Y: Ranged<ValueType = f64>>(
    chart: &ChartContext<SVGBackend, Cartesian2d<X, Y>>,
    area: &Area,
    points: &[(f64, f64)],
) -> Vec<(i32, i32)> {
    let base = area.get_base_pixel();
    points
        .iter()
        .map(|p| {
            let b = chart.backend_coord(p);
            (b.0 - base.0, b.1 - base.1)
        })
        .collect()
}
/// Keeps the pixels at least two pixels (Manhattan) from the last kept one, and the last.
fn thin_px(px: &[(i32, i32)]) -> Vec<(i32, i32)> {
    let mut out: Vec<(i32, i32)> = Vec::with_capacity(px.len());
    let mut pending = None;
    for &b in px {
        match out.last() {
            Some(l) if (b.0 - l.0).abs() + (b.1 - l.1).abs() < 2 => pending = Some(b),
            _ => {
                out.push(b);
                pending = None;
            }
        }
    }
    out.extend(pending);
    out
}

/// Splits a pixel polyline into the dashes of an `on`/`off` pattern.
fn dash_pieces(px: &[(i32, i32)], on: f64, off: f64) -> Vec<Vec<(i32, i32)>> {
    let mut out = Vec::new();
    let Some(&first) = px.first() else {
        return out;
    };
    let to_i = |p: (f64, f64)| (p.0.round() as i32, p.1.round() as i32);
    let mut cur = vec![first];
    let (mut solid, mut used) = (true, 0.0);
    let mut start = (f64::from(first.0), f64::from(first.1));
    for &b in &px[1..] {
        let end = (f64::from(b.0), f64::from(b.1));
        loop {
            let (dx, dy) = (end.0 - start.0, end.1 - start.1);
            let d = dx.hypot(dy);
            let left = if solid { on } else { off } - used;
            if d <= left {
                used += d;
                start = end;
                if solid {
                    cur.push(b);
                }
                break;
            }
            let k = left / d;
            start = (start.0 + k * dx, start.1 + k * dy);
            cur.push(to_i(start));
            if solid {
                out.push(std::mem::take(&mut cur));
            }
            solid = !solid;
            used = 0.0;
        }
    }
    if solid && cur.len() >= 2 {
        out.push(cur);
    }
    out
}

/// One time panel: caption, axes, the series, the event markers; a note when empty.
fn time_panel(
    area: &Area,
    caption: &str,
    y_desc: &str,
    (t0, t1): (f64, f64),
    series: &[Series],
    events: &[Event],
    opts: PanelOptions,
) -> Result<()> {
    let logged;
    let series = if opts.log {
        logged = log_series(series);
        &logged[..]
    } else {
        series
    };
    let ((y0, y1), off_scale) = time_range(series, (t0, t1), opts);
    let ticks = if opts.log {
        log_ticks(y0, y1)
    } else {
        RangedCoordf64::from(y0..y1).key_points(8usize)
    };
    let mut chart: TimeChart = ChartBuilder::on(area)
        .caption(caption, font(CAPTION_SIZE))
        .margin(CHART_MARGIN)
        .margin_right(CHART_MARGIN + 16)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(t0..t1, Ticked::new(y0, y1, ticks))
        .map_err(de)?;
    let xfmt = tick_formatter(t0, t1);
    let linear = tick_formatter(y0, y1);
    let yfmt = |v: &f64| if opts.log { log_label(v) } else { linear(v) };
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc(y_desc)
        .x_labels(10)
        .x_label_formatter(&xfmt)
        .y_label_formatter(&yfmt)
        .label_style(font(TICK_SIZE))
        .axis_desc_style(font(AXIS_DESC_SIZE))
        .bold_line_style(RGBColor(215, 215, 215))
        .light_line_style(RGBColor(242, 242, 242))
        .draw()
        .map_err(de)?;
    for e in events {
        chart
            .draw_series(DashedLineSeries::new(
                [(e.t, y0), (e.t, y1)],
                10,
                7,
                EVENT.stroke_width(2),
            ))
            .map_err(de)?;
        chart
            .draw_series(std::iter::once(
                EmptyElement::at((e.t, y1)) + Text::new(e.label, (7, 6), font(TICK_SIZE).color(&EVENT)),
            ))
            .map_err(de)?;
    }
    // Runs first, the references and true values over them, so that a reference stays
    // visible where it is tracked exactly.
    let is_reference = |s: &&Series| s.style.dash == Some(REFERENCE_DASH);
    let ordered = series
        .iter()
        .filter(|s| !is_reference(s))
        .chain(series.iter().filter(is_reference));
    for s in ordered {
        for seg in &s.segments {
            for piece in clip_y(seg, y0, y1) {
                if piece.len() == 1 {
                    chart
                        .draw_series(std::iter::once(Circle::new(piece[0], 3, s.style.color.filled())))
                        .map_err(de)?;
                } else {
                    draw_line(area, &to_pixels(&chart, area, &piece), s.style, s.width)?;
                }
            }
        }
    }
    if let Some(note) = off_scale {
        let style = font(TICK_SIZE).color(&NOTE);
        let (tw, th) = area.estimate_text_size(&note, &style).map_err(de)?;
        let (tw, th) = (tw as i32, th as i32);
        chart
            .draw_series(std::iter::once(
                EmptyElement::at((t1, y1))
                    + Rectangle::new([(-tw - 14, 3), (-3, th + 11)], WHITE.filled())
                    + Text::new(note, (-tw - 8, 7), style),
            ))
            .map_err(de)?;
    }
    if series.iter().all(|s| s.segments.is_empty()) {
        chart
            .draw_series(std::iter::once(Text::new(
                "no data in this time window",
                (0.5 * (t0 + t1), 0.5 * (y0 + y1)),
                font(NOTE_SIZE).color(&NOTE).pos(Pos::new(HPos::Center, VPos::Center)),
            )))
            .map_err(de)?;
    }
    Ok(())
}
/// The top view, with equal scales on both axes: the reference over the window (at most
/// one lap of a circle), each run's base path, the start and the switch-on points.
fn path_panel<S: FigureStudy>(area: &Area, study: &S, runs: &[&S::Run], (t0, t1): (f64, f64)) -> Result<()> {
    let (base, (x0, y0)) = study.base();
    // The reference over the window, but at most one lap of a circle: laps drawn over
    // each other would merge their dashes into a solid line.
    const SAMPLES: usize = 2000;
    let yaw = base.yaw_rate.abs();
    let t_ref = if yaw > 1e-12 {
        t1.min(t0 + 2.0 * std::f64::consts::PI / yaw)
    } else {
        t1
    };
    let reference = split_finite((0..=SAMPLES).map(|k| {
        let t = t0 + (t_ref - t0) * k as f64 / SAMPLES as f64;
        let (x, y, _) = base.pose(t, x0, y0);
        (x, y)
    }));
    let tol = 1e-9 * (t1 - t0);
    let start = {
        let (x, y, _) = base.pose(t0, x0, y0);
        Some((x, y)).filter(|p| p.0.is_finite() && p.1.is_finite())
    };
    let styles = figure_run_styles(runs);
    let paths: Vec<Vec<Vec<(f64, f64)>>> = runs
        .iter()
        .map(|r| {
            split_finite(
                r.records()
                    .iter()
                    .filter(|x| x.t() >= t0 - tol && x.t() <= t1 + tol)
                    .map(|x| (x.q()[0], x.q()[1])),
            )
        })
        .collect();
    // Where each run's disturbance (perturbation, payload) switched on.
    let switch_on: Vec<Option<(f64, f64)>> = runs
        .iter()
        .map(|r| {
            let ts = study.switch_on(r).map(|s| s.0).filter(|ts| *ts >= t0 && *ts <= t1)?;
            let p = r.records().iter().find(|x| x.t() >= ts - tol)?;
            Some((p.q()[0], p.q()[1])).filter(|p| p.0.is_finite() && p.1.is_finite())
        })
        .collect();
    let all = reference
        .iter()
        .flatten()
        .chain(paths.iter().flatten().flatten())
        .chain(start.iter())
        .chain(switch_on.iter().flatten());
    let (mut xl, mut xh, mut yl, mut yh) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for &(x, y) in all {
        xl = xl.min(x);
        xh = xh.max(x);
        yl = yl.min(y);
        yh = yh.max(y);
    }
    let (xl, xh) = padded(xl, xh);
    let (yl, yh) = padded(yl, yh);
    // Equal scales: the plotting area's size is known from the margins and label areas,
    // so widen the shorter range until metres per pixel agree on both axes.
    let (w, h) = area.dim_in_pixel();
    let pw = f64::from(w.saturating_sub(2 * CHART_MARGIN + Y_LABEL_AREA).max(1));
    let ph = f64::from(h.saturating_sub(2 * CHART_MARGIN + X_LABEL_AREA).max(1));
    let scale = ((xh - xl) / pw).max((yh - yl) / ph);
    let (cx, cy) = (0.5 * (xl + xh), 0.5 * (yl + yh));
    let (xl, xh) = (cx - 0.5 * scale * pw, cx + 0.5 * scale * pw);
    let (yl, yh) = (cy - 0.5 * scale * ph, cy + 0.5 * scale * ph);

    let mut chart = ChartBuilder::on(area)
        .margin(CHART_MARGIN)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(xl..xh, yl..yh)
        .map_err(de)?;
    let xfmt = tick_formatter(xl, xh);
    let yfmt = tick_formatter(yl, yh);
    chart
        .configure_mesh()
        .x_desc("x [m]")
        .y_desc("y [m]")
        .x_labels(10)
        .y_labels(10)
        .x_label_formatter(&xfmt)
        .y_label_formatter(&yfmt)
        .label_style(font(TICK_SIZE))
        .axis_desc_style(font(AXIS_DESC_SIZE))
        .bold_line_style(RGBColor(215, 215, 215))
        .light_line_style(RGBColor(242, 242, 242))
        .draw()
        .map_err(de)?;
    for (style, segs) in styles.iter().zip(&paths) {
        let style = *style;
        for seg in segs {
            draw_line(area, &to_pixels(&chart, area, seg), style, 2)?;
        }
    }
    // The reference over the runs, so it stays visible where it is tracked closely.
    for seg in &reference {
        draw_line(area, &to_pixels(&chart, area, seg), REFERENCE_STYLE, 2)?;
    }
    if let Some(p) = start {
        // A ring, so that a switch-on marker at the same place stays visible inside it;
        // labelled on a white box, to stay readable over the paths.
        let label = if t0 <= 0.0 {
            "start".to_string()
        } else {
            format!("reference at t = {t0} s")
        };
        let (tw, th) = area.estimate_text_size(&label, &font(TICK_SIZE)).map_err(de)?;
        let (tw, th) = (tw as i32, th as i32);
        chart
            .draw_series(std::iter::once(
                EmptyElement::at(p)
                    + Rectangle::new(
                        [(START_RADIUS + 4, -th / 2 - 5), (START_RADIUS + 12 + tw, th / 2 + 5)],
                        WHITE.mix(0.85).filled(),
                    )
                    + Circle::new((0, 0), START_RADIUS, BLACK.stroke_width(3))
                    + Text::new(
                        label,
                        (START_RADIUS + 8, 0),
                        font(TICK_SIZE).pos(Pos::new(HPos::Left, VPos::Center)),
                    ),
            ))
            .map_err(de)?;
    }
    // Switch-on markers last, in the colour of their legend entry, on a white halo.
    for p in switch_on.iter().flatten() {
        chart
            .draw_series(std::iter::once(
                EmptyElement::at(*p)
                    + Cross::new((0, 0), 9, WHITE.stroke_width(7))
                    + Cross::new((0, 0), 9, EVENT.stroke_width(3)),
            ))
            .map_err(de)?;
    }
    if paths.iter().all(|p| p.is_empty()) && !paths.is_empty() {
        let note = "no run data in this time window";
        let style = font(NOTE_SIZE).color(&NOTE);
        let (tw, th) = area.estimate_text_size(note, &style).map_err(de)?;
        let (tw, th) = (tw as i32, th as i32);
        chart
            .draw_series(std::iter::once(
                EmptyElement::at((cx, yh))
                    + Rectangle::new([(-tw / 2 - 8, 8), (tw / 2 + 8, th + 24)], WHITE.filled())
                    + Text::new(note, (-tw / 2, 16), style),
            ))
            .map_err(de)?;
    }
    Ok(())
}

/// What a legend entry shows beside its label.
#[derive(Clone, Copy)]
enum Swatch {
    Line(LineStyle),
    Ring(RGBColor),
    Cross(RGBColor),
}

/// An entry of a figure's legend.
struct Entry {
    swatch: Swatch,
    label: String,
}

/// Radius of the path's start ring (px).
const START_RADIUS: i32 = 13;

fn legend_entries<S: FigureStudy>(study: &S, kind: FigureKind, runs: &[&S::Run], (t0, t1): (f64, f64)) -> Vec<Entry> {
    let mut v: Vec<Entry> = runs
        .iter()
        .zip(figure_run_styles(runs))
        .map(|(r, style)| line_entry(style, r.name()))
        .collect();
    let both = |of: fn(&S::Run) -> bool| (runs.iter().any(|r| of(r)), runs.iter().any(|r| !of(r)));
    match kind {
        FigureKind::Tracking => v.push(line_entry(REFERENCE_STYLE, "reference")),
        FigureKind::Torques => {
            if runs.iter().any(|r| r.disturbed()) {
                v.push(line_entry(REFERENCE_STYLE, "−τ_d (the disturbance, negated)"));
            }
            if (0..study.coordinates()).any(|i| study.effort_limit(i).is_some()) {
                v.push(line_entry(LIMIT_STYLE, "± URDF effort limit (where |τ| comes near it)"));
            }
        }
        FigureKind::Errors | FigureKind::LogErrors | FigureKind::Lyapunov | FigureKind::RbfWeights => {}
        FigureKind::Alpha => {
            let (varied, unvaried) = both(|r| r.varied());
            let [label_varied, label_unvaried] = study.truth_labels();
            if varied {
                v.push(line_entry(
                    truth_line(true),
                    if unvaried { label_varied } else { "true α" },
                ));
            }
            if unvaried {
                v.push(line_entry(
                    truth_line(false),
                    if varied { label_unvaried } else { "true α" },
                ));
            }
        }
        FigureKind::DisturbanceEstimate => {
            let (disturbed, undisturbed) = both(|r| r.disturbed());
            if disturbed {
                v.push(line_entry(truth_line(true), "disturbance τ_d"));
            }
            if undisturbed {
                v.push(line_entry(truth_line(false), "τ_d = 0 (undisturbed runs)"));
            }
        }
        FigureKind::Path => {
            let tol = 1e-9 * (t1 - t0);
            let marked = runs.iter().find_map(|r| {
                let (ts, label) = study.switch_on(r)?;
                let shown = ts >= t0 && ts <= t1 && r.records().last().is_some_and(|x| x.t() >= ts - tol);
                shown.then_some(label)
            });
            v.insert(0, line_entry(REFERENCE_STYLE, "reference"));
            let start = if t0 <= 0.0 {
                "start"
            } else {
                "reference at window start"
            };
            v.push(Entry {
                swatch: Swatch::Ring(BLACK),
                label: start.into(),
            });
            if let Some(label) = marked {
                v.push(Entry {
                    swatch: Swatch::Cross(EVENT),
                    label: label.into(),
                });
            }
        }
    }
    v
}

/// A legend entry: a run's (or a reference's) line and its label.
fn line_entry(style: LineStyle, label: &str) -> Entry {
    Entry {
        swatch: Swatch::Line(style),
        label: label.to_string(),
    }
}

/// Notes on runs that have no data or stopped before the horizon.
fn run_notes<S: FigureStudy>(study: &S, runs: &[&S::Run]) -> Vec<String> {
    runs.iter()
        .filter_map(|r| match (&r.outcome().status, r.records().is_empty()) {
            (Status::Diverged { t, reason }, _) => Some(format!(
                "{}: stopped at t = {t:.3} s ({})",
                r.name(),
                study.reason(reason)
            )),
            (Status::Completed, true) => Some(format!("{}: no records", r.name())),
            _ => None,
        })
        .collect()
}

const SWATCH_W: i32 = 56;
const SWATCH_GAP: i32 = 10;
const ENTRY_GAP: i32 = 44;

/// Lays the entries out in centred rows that fit `width`; returns index ranges and widths.
fn legend_rows(area: &Area, entries: &[Entry], width: u32) -> Result<Vec<(std::ops::Range<usize>, i32)>> {
    let style = font(LEGEND_SIZE);
    let max = width as i32 - 40;
    let mut rows = Vec::new();
    let mut start = 0;
    let mut row_w = 0;
    for (i, e) in entries.iter().enumerate() {
        let (tw, _) = area.estimate_text_size(&e.label, &style).map_err(de)?;
        let w = SWATCH_W + SWATCH_GAP + tw as i32;
        let add = if i == start { w } else { ENTRY_GAP + w };
        if i > start && row_w + add > max {
            rows.push((start..i, row_w));
            start = i;
            row_w = w;
        } else {
            row_w += add;
        }
    }
    if start < entries.len() {
        rows.push((start..entries.len(), row_w));
    }
    Ok(rows)
}

fn draw_legend(area: &Area, entries: &[Entry], rows: &[(std::ops::Range<usize>, i32)], notes: &[String]) -> Result<()> {
    let (w, _) = area.dim_in_pixel();
    let style = font(LEGEND_SIZE).pos(Pos::new(HPos::Left, VPos::Center));
    let mut y = (LEGEND_ROW / 2) as i32;
    for (range, row_w) in rows {
        let mut x = ((w as i32 - row_w) / 2).max(10);
        for e in &entries[range.clone()] {
            let (x1, xm) = (x + SWATCH_W, x + SWATCH_W / 2);
            match e.swatch {
                Swatch::Line(style) => draw_line(area, &[(x, y), (x1, y)], style, 3)?,
                Swatch::Ring(c) => area
                    .draw(&Circle::new((xm, y), START_RADIUS, c.stroke_width(3)))
                    .map_err(de)?,
                Swatch::Cross(c) => area.draw(&Cross::new((xm, y), 9, c.stroke_width(3))).map_err(de)?,
            }
            let tx = x1 + SWATCH_GAP;
            area.draw(&Text::new(e.label.as_str(), (tx, y), style.clone()))
                .map_err(de)?;
            let (tw, _) = area.estimate_text_size(&e.label, &style).map_err(de)?;
            x = tx + tw as i32 + ENTRY_GAP;
        }
        y += LEGEND_ROW as i32;
    }
    let note_style = font(NOTE_SIZE).color(&NOTE).pos(Pos::new(HPos::Center, VPos::Center));
    let line = (NOTE_SIZE + 8) as i32;
    let mut y = (LEGEND_ROW as i32) * rows.len() as i32 + line / 2;
    for n in notes {
        area.draw(&Text::new(n.as_str(), ((w / 2) as i32, y), note_style.clone()))
            .map_err(de)?;
        y += line;
    }
    Ok(())
}
#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::draw_svg;
    use crate::study::RunResult;
    use passim::control::Diagnostics;
    use passim::model::{Alpha, ALPHA_NAMES};
    use passim::sim::DivergenceReason;
    use passim::{Outcome, Record, Scenario, Vector4, Vector5};
    use std::fs;
    use std::path::PathBuf;

    fn scenario() -> Scenario {
        Scenario::from_toml(crate::PAPER_SCENARIO, "paper.toml").expect("the built-in scenario parses")
    }

    fn record(t: f64, scale: f64) -> Record {
        let eta = Vector4::new(8.0 * t, 2.0 * t, t.sin(), 2.0 - 2.0 * t.cos());
        let e = Vector4::new(t.cos(), (2.0 * t).sin(), -(-t).exp(), 0.5 * t.sin()) * scale;
        let alpha = Alpha::from_element(1.0 + 0.1 * t.sin());
        Record {
            t,
            q: Vector5::new(0.4 * t.sin(), 0.4 - 0.4 * t.cos(), t, eta[2], eta[3]),
            eta,
            eta_d: eta - e,
            v: Vector4::new(8.0 + scale * t.cos(), 2.0, t.cos(), 2.0 * t.sin()),
            v_d: Vector4::new(8.0, 2.0, t.cos(), 2.0 * t.sin()),
            tau: Vector4::new(100.0 * (-20.0 * t).exp() + t.sin(), t.cos(), 10.0, -t),
            tau_cmd: None,
            tau_dist: if t >= 10.0 {
                Vector4::new(5.0 * t.cos(), 5.0 * t.sin(), 2.0, 2.0)
            } else {
                Vector4::zeros()
            },
            alpha,
            diagnostics: Diagnostics {
                s: Some(e),
                alpha_hat: Some(alpha * (1.0 + scale)),
                tau_hat: Some(Vector4::from_element(scale)),
                ..Diagnostics::default()
            },
            lyapunov: Some((-t).exp() * scale),
            effort: 0.0,
        }
    }

    fn run_of(
        name: &str,
        controller: &'static str,
        disturbed: bool,
        records: Vec<Record>,
        status: Status,
    ) -> RunResult {
        RunResult {
            name: name.into(),
            controller,
            disturbance: disturbed,
            perturbation: disturbed,
            outcome: Outcome { status, steps: 0 },
            records,
            windows: Vec::new(),
            effort: 0.0,
            settling: None,
            payload: false,
            limits: Vec::new(),
        }
    }

    fn run(name: &str, records: Vec<Record>, status: Status) -> RunResult {
        run_of(name, "apbc", true, records, status)
    }

    fn series(scale: f64, n: usize) -> Vec<Record> {
        (0..n).map(|k| record(k as f64 * 0.01, scale)).collect()
    }

    fn spec(kind: FigureKind, time: Option<[f64; 2]>) -> FigureSpec {
        FigureSpec {
            file: "x.png".into(),
            kind,
            runs: Vec::new(),
            title: "A test figure".into(),
            time,
        }
    }

    fn out_dir(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("passim-plots-{tag}-{}", std::process::id()));
        fs::create_dir_all(&d).expect("temporary directory");
        d
    }

    /// Every kind but `rbf-weights` (these runs have no network).
    fn kinds() -> impl Iterator<Item = FigureKind> {
        FigureKind::ALL.into_iter().filter(|k| *k != FigureKind::RbfWeights)
    }

    /// The SVG text of a figure (no rasterising: fast in debug builds).
    fn render(kind: FigureKind, runs: &[&RunResult], time: Option<[f64; 2]>) -> String {
        let sc = scenario();
        draw_svg(figure_size(&sc, kind, runs), |root| {
            draw_on(root, &sc, &spec(kind, time), runs)
        })
        .expect("draws")
    }

    /// The SVG colour of `c`, as plotters writes it.
    fn svg_color(c: RGBColor) -> String {
        format!("stroke=\"#{:02X}{:02X}{:02X}\"", c.0, c.1, c.2)
    }

    #[test]
    fn draws_every_kind_deterministically() {
        let a = run("a", series(0.1, 3001), Status::Completed);
        let b = run("b", series(1e-12, 3001), Status::Completed);
        for kind in kinds() {
            let x = render(kind, &[&a, &b], None);
            assert!(x.matches("<polyline").count() > 20, "{kind:?} draws almost nothing");
            assert_eq!(x, render(kind, &[&a, &b], None), "{kind:?} is not deterministic");
        }
    }

    #[test]
    fn writes_png_and_svg_files_and_reports_io_errors() {
        let sc = scenario();
        let a = run("a", series(0.1, 300), Status::Completed);
        let dir = out_dir("files");
        let png = dir.join("f.png");
        draw_figure(&sc, &spec(FigureKind::Path, None), &[&a], &png).expect("draws");
        let bytes = fs::read(&png).expect("written");
        assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"));
        draw_figure(&sc, &spec(FigureKind::Path, None), &[&a], &png).expect("draws again");
        assert_eq!(bytes, fs::read(&png).expect("written"), "PNG bytes differ between runs");
        let svg = dir.join("f.svg");
        draw_figure(&sc, &spec(FigureKind::Errors, None), &[&a], &svg).expect("draws");
        let text = fs::read_to_string(&svg).expect("SVG is UTF-8 text");
        assert!(text.starts_with("<svg") && text.trim_end().ends_with("</svg>"));
        assert!(text.contains("xmlns=\"http://www.w3.org/2000/svg\"") && text.contains("<polyline"));
        let left: Vec<_> = fs::read_dir(&dir)
            .expect("listed")
            .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
            .filter(|n| n.contains("tmp"))
            .collect();
        assert!(left.is_empty(), "temporary files left behind: {left:?}");
        let _ = fs::remove_dir_all(dir);
        let missing = Path::new("/nonexistent-dir/passim/x.png");
        assert!(draw_figure(&sc, &spec(FigureKind::Errors, None), &[&a], missing).is_err());
        let pdf = std::env::temp_dir().join("passim-never-written.pdf");
        let e = draw_figure(&sc, &spec(FigureKind::Errors, None), &[&a], &pdf).expect_err("no PDF");
        assert!(e.to_string().contains(".png or .svg"), "{e}");
        assert!(!pdf.exists());
    }

    #[test]
    fn tracking_and_torques_draw_every_run() {
        let pid = run_of("pid-run", "pid", false, series(0.1, 1001), Status::Completed);
        let pbc = run_of("pbc-run", "pbc", false, series(0.05, 1001), Status::Completed);
        for kind in [FigureKind::Tracking, FigureKind::Torques] {
            let one = render(kind, &[&pid], None);
            let two = render(kind, &[&pid, &pbc], None);
            let green = svg_color(controller_color("pbc"));
            assert!(!one.contains(&green), "{kind:?}: a PBC line without a PBC run");
            assert!(two.contains(&green), "{kind:?}: the second run is not drawn");
            assert!(
                two.contains(">pbc-run<") || two.contains("pbc-run"),
                "{kind:?}: no legend entry"
            );
            // The first run's line is still there in the two-run figure.
            assert!(two.contains(&svg_color(controller_color("pid"))));
        }
    }

    #[test]
    fn a_controller_has_one_colour_in_every_figure() {
        let colours: std::collections::BTreeSet<(u8, u8, u8)> = ["pid", "pbc", "apbc", "computed-torque"]
            .iter()
            .map(|c| {
                let c = controller_color(c);
                (c.0, c.1, c.2)
            })
            .collect();
        assert_eq!(colours.len(), 4, "two controllers share a colour");
        // The same controller's line looks the same whatever else is in the figure and
        // in whichever position; nominal and disturbed differ only by the dashes.
        let pid = run_of("p", "pid", false, series(0.1, 500), Status::Completed);
        let apbc = run_of("a", "apbc", true, series(0.1, 500), Status::Completed);
        assert_eq!(run_style(&apbc).color, controller_color("apbc"));
        // Several runs of one controller in one figure: each its own line.
        let styles = figure_run_styles(&[&apbc, &pid, &apbc, &apbc]);
        assert_eq!(styles[0], run_style(&apbc));
        assert_eq!(styles[1], run_style(&pid));
        assert_ne!(styles[2], styles[0]);
        assert_ne!(styles[3], styles[2]);
        assert_ne!(styles[3], styles[0]);
        assert!(styles.iter().all(|s| s.dash != Some(REFERENCE_DASH)));
        assert_eq!(run_style(&pid).color, controller_color("pid"));
        assert_eq!(run_style(&pid).dash, None);
        assert!(run_style(&apbc).dash.is_some());
        let orange = svg_color(controller_color("apbc"));
        for (kind, runs) in [
            (FigureKind::Errors, vec![&pid, &apbc]),
            (FigureKind::Path, vec![&apbc, &pid]),
            (FigureKind::Lyapunov, vec![&apbc]),
        ] {
            assert!(
                render(kind, &runs, None).contains(&orange),
                "{kind:?}: APBC not in its colour"
            );
        }
    }

    #[test]
    fn log_errors_tell_small_errors_apart() {
        let pbc = run_of("pbc", "pbc", false, series(1e-9, 1001), Status::Completed);
        let apbc = run_of("apbc", "apbc", false, series(1e-4, 1001), Status::Completed);
        // PID's large errors set the linear scale, as in the paper's figures.
        let pid = run_of("pid", "pid", false, series(0.1, 1001), Status::Completed);
        let lin = render(FigureKind::Errors, &[&pid, &pbc, &apbc], None);
        let log = render(FigureKind::LogErrors, &[&pid, &pbc, &apbc], None);
        // Median height (px) of the lines of a colour, over the four panels.
        let median_y = |svg: &str, c: RGBColor| {
            let mut ys: Vec<f64> = svg
                .lines()
                .filter(|l| l.starts_with("<polyline") && l.contains(&svg_color(c)))
                .flat_map(|l| {
                    let pts = l
                        .split("points=\"")
                        .nth(1)
                        .unwrap_or("")
                        .split('"')
                        .next()
                        .unwrap_or("");
                    pts.split_whitespace()
                        .filter_map(|p| p.split(',').nth(1)?.parse::<f64>().ok())
                        .collect::<Vec<_>>()
                })
                .collect();
            ys.sort_by(f64::total_cmp);
            assert!(!ys.is_empty(), "no line of colour {c:?}");
            ys[ys.len() / 2]
        };
        let (g, o) = (controller_color("pbc"), controller_color("apbc"));
        let lin_gap = (median_y(&lin, g) - median_y(&lin, o)).abs();
        let log_gap = (median_y(&log, g) - median_y(&log, o)).abs();
        assert!(lin_gap < 3.0, "linear: {lin_gap} px apart");
        assert!(log_gap > 100.0, "log: only {log_gap} px apart");
        assert!(log.contains("(log)") && log.contains("|e_R|"));
        // On the log axis the two runs' errors are decades apart.
        let s = log_series(&[Series::new(
            run_style(&pbc),
            vec![vec![(0.0, 1e-9), (1.0, -1e-4), (2.0, 0.0)]],
        )]);
        assert_eq!(s[0].segments, vec![vec![(0.0, -9.0), (1.0, -4.0)]]);
        assert_eq!(log_range(&s), (-9.0, -4.0));
        assert_eq!(
            log_ticks(-9.0, -1.0).iter().map(log_label).collect::<Vec<_>>(),
            ["1e-9", "1e-7", "1e-5", "0.001", "0.1"]
        );
        assert_eq!(log_label(&0.0), "1");
        assert_eq!(log_label(&2.0), "100");
        // At most LOG_DECADES below the top.
        let wide = log_series(&[Series::new(run_style(&pbc), vec![vec![(0.0, 1e-300), (1.0, 10.0)]])]);
        assert_eq!(log_range(&wide), (1.0 - LOG_DECADES, 1.0));
    }

    #[test]
    fn adaptive_figures_show_estimates_and_true_values() {
        let nominal = run_of("apbc-nominal", "apbc", false, series(0.1, 1501), Status::Completed);
        let disturbed = run_of("apbc-disturbed", "apbc", true, series(0.2, 1501), Status::Completed);
        let sc = scenario();
        let alpha = render(FigureKind::Alpha, &[&nominal, &disturbed], None);
        let n = sc.model.name.n_alpha();
        assert_eq!(
            alpha.matches("estimate and true value").count(),
            n,
            "one panel per parameter"
        );
        for name in &ALPHA_NAMES[..n] {
            assert!(alpha.contains(name), "no panel for {name}");
        }
        assert!(alpha.contains("true α (perturbed)") && alpha.contains("true α (nominal)"));
        let est = render(FigureKind::DisturbanceEstimate, &[&disturbed], None);
        assert!(est.contains("τ̂_p") && est.contains("disturbance τ_d"));
        let v = render(FigureKind::Lyapunov, &[&nominal, &disturbed], None);
        assert!(v.contains("V(t)") && v.contains("(log scale)"));
        // Without estimates (a PID record) the panels are empty, not wrong.
        let mut bare = series(0.1, 200);
        for r in &mut bare {
            r.diagnostics = Diagnostics::default();
            r.lyapunov = None;
        }
        let pid = run_of("pid", "pid", false, bare, Status::Completed);
        assert!(render(FigureKind::Lyapunov, &[&pid], None).contains("no data in this time window"));
    }

    #[test]
    fn labels_write_the_wheels_as_right_and_left() {
        let a = run("a", series(0.1, 500), Status::Completed);
        for kind in kinds() {
            let svg = render(kind, &[&a], None);
            assert!(
                !svg.contains("θl") && !svg.contains("θr") && !svg.contains("τl"),
                "{kind:?}"
            );
        }
        let tracking = render(FigureKind::Tracking, &[&a], None);
        assert!(tracking.contains("right wheel rate") && tracking.contains("rate [rad/s]"));
        assert!(tracking.contains("θ1 - joint 1"));
    }

    #[test]
    fn the_path_marks_the_switch_on_over_the_start_in_the_legend_colour() {
        let a = run("a", series(0.1, 2001), Status::Completed);
        let svg = render(FigureKind::Path, &[&a], None);
        let event = svg_color(EVENT);
        let cross = svg.rfind(&event).expect("a switch-on marker");
        let ring = svg.rfind("r=\"13\"").expect("the start ring");
        assert!(cross > ring, "the switch-on marker is drawn under the start marker");
        // The legend's cross has the markers' colour.
        let legend = legend_entries(&scenario(), FigureKind::Path, &[&a], (0.0, 30.0));
        assert!(legend
            .iter()
            .any(|e| matches!(e.swatch, Swatch::Cross(c) if c == EVENT) && e.label == "disturbance on"));
    }

    #[test]
    fn survives_empty_short_and_non_finite_runs() {
        let diverged = Status::Diverged {
            t: 0.02,
            reason: DivergenceReason::NonFinite,
        };
        let empty = run("empty", Vec::new(), diverged);
        let one = run("one", series(0.1, 1), diverged);
        let mut nan = series(0.1, 500);
        for r in nan.iter_mut().skip(100).step_by(7) {
            r.eta[0] = f64::NAN;
            r.tau[1] = f64::INFINITY;
            r.q[0] = f64::NAN;
            r.lyapunov = Some(f64::NAN);
        }
        let nan = run("nan", nan, diverged);
        let flat = run("flat", vec![record(0.0, 0.0); 50], Status::Completed);
        for kind in kinds() {
            render(kind, &[], None);
            for runs in [vec![&empty], vec![&one, &nan, &flat]] {
                render(kind, &runs, Some([1.0, 4.0]));
                render(kind, &runs, None);
            }
        }
    }

    #[test]
    fn panels_are_laid_out_by_their_number() {
        // The paper's 4 coordinates in 2×2, its 6 and 7 parameters in two rows, TIAGo's
        // 12 joints in 3 rows of 4, at most 5 a row.
        for (n, rows_cols) in [(0, (1, 1)), (1, (1, 1)), (2, (2, 1)), (4, (2, 2)), (6, (2, 3))] {
            assert_eq!(grid(n), rows_cols, "{n} panels");
        }
        for (n, rows_cols) in [(7, (2, 4)), (10, (2, 5)), (12, (3, 4)), (21, (5, 5))] {
            assert_eq!(grid(n), rows_cols, "{n} panels");
        }
        let sc = scenario();
        assert_eq!(figure_size(&sc, FigureKind::Errors, &[]), (1600, 1000));
        assert_eq!(figure_size(&sc, FigureKind::Alpha, &[]), (1900, 1000));
    }

    #[test]
    fn ranges_are_never_degenerate() {
        assert_eq!(padded(f64::INFINITY, f64::NEG_INFINITY), (-1.0, 1.0));
        assert_eq!(padded(0.0, 0.0), (-1.0, 1.0));
        let (lo, hi) = padded(5.0, 5.0);
        assert!(lo < 5.0 && hi > 5.0);
        let (lo, hi) = padded(1e-12, 3e-12);
        assert!(lo < 1e-12 && hi > 3e-12 && hi - lo < 3e-12);
        let (lo, hi) = value_range([f64::NAN, 1.0, 2.0].iter());
        assert!(lo < 1.0 && hi > 2.0 && lo > 0.8);
    }

    #[test]
    fn tick_labels_suit_the_range() {
        let f = tick_formatter(0.0, 30.0);
        assert_eq!((f(&5.0), f(&0.0), f(&25.0)), ("5".into(), "0".into(), "25".into()));
        let f = tick_formatter(-0.16, 0.16);
        assert_eq!((f(&0.05), f(&-0.1)), ("0.05".into(), "-0.1".into()));
        let f = tick_formatter(-2e-12, 4e-12);
        assert_eq!(f(&2e-12), "2.00e-12");
    }

    #[test]
    fn clipping_cuts_at_the_band() {
        let seg = [(0.0, 0.0), (1.0, 10.0), (2.0, 0.0), (3.0, 0.5)];
        let parts = clip_y(&seg, -1.0, 1.0);
        assert_eq!(parts.len(), 2);
        assert_eq!(parts[0], vec![(0.0, 0.0), (0.1, 1.0)]);
        assert_eq!(parts[1], vec![(1.9, 1.0), (2.0, 0.0), (3.0, 0.5)]);
        assert!(clip_y(&[(0.0, 5.0), (1.0, 6.0)], -1.0, 1.0).is_empty());
    }

    #[test]
    fn dashes_alternate() {
        let px: Vec<(i32, i32)> = (0..=100).map(|x| (x, 0)).collect();
        let d = dash_pieces(&thin_px(&px), 12.0, 8.0);
        assert_eq!(d.len(), 5);
        assert_eq!(d[0].first(), Some(&(0, 0)));
        assert_eq!(d[0].last(), Some(&(12, 0)));
        assert_eq!(d[1].first(), Some(&(20, 0)));
    }
}
