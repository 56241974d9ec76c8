//! Figures of a sweep (drawn as SVG, written as anti-aliased PNG, see `render`): the distribution of the
//! success-window error per run, and that error against each varied number.
//!
//! The error shown is the "worst RMS": the largest of the four coordinates' RMS errors
//! over the success window. Its axis is logarithmic when the values span more than a
//! factor of 30. Diverged samples are drawn as crosses in a band above the axis' range.

use std::path::Path;

use crate::Result;
use passim::study::Distribution;
use passim::Sweep;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::plots::{controller_color, Ticked};
use crate::render::{de, write_figure, Area, FAMILY};

const TITLE_SIZE: u32 = 30;
const LABEL_SIZE: u32 = 20;
const TICK_SIZE: u32 = 16;
const NOTE_SIZE: u32 = 18;

const THRESHOLD: RGBColor = RGBColor(200, 30, 30);
const GREY: RGBColor = RGBColor(110, 110, 110);

/// A value axis is logarithmic when its largest value exceeds its smallest positive one
/// by more than this factor.
const LOG_RATIO: f64 = 30.0;

/// One (sample, run) of the figures.
pub struct Point<'a> {
    /// Position of the run in the sweep's runs.
    pub run: usize,
    /// The varied values.
    pub values: &'a [f64],
    /// Worst-coordinate RMS error; `None` when the run diverged.
    pub worst_rms: Option<f64>,
}

/// A value axis: linear or log10, in plot space.
#[derive(Clone, Copy, Debug)]
struct Axis {
    log: bool,
    /// Smallest value drawn on a log axis (zeros and smaller values sit there).
    floor: f64,
    lo: f64,
    hi: f64,
}

impl Axis {
    /// An axis covering `values` (finite ones), plus `extra`.
    fn new(values: impl Iterator<Item = f64> + Clone, extra: Option<f64>, allow_log: bool) -> Axis {
        let finite = values.filter(|v| v.is_finite()).chain(extra);
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        let mut min_pos = f64::INFINITY;
        for v in finite {
            lo = lo.min(v);
            hi = hi.max(v);
            if v > 0.0 {
                min_pos = min_pos.min(v);
            }
        }
        if !lo.is_finite() {
            return Axis {
                log: false,
                floor: 0.0,
                lo: 0.0,
                hi: 1.0,
            };
        }
        let log = allow_log && lo >= 0.0 && min_pos.is_finite() && hi / min_pos > LOG_RATIO;
        if log {
            let (a, b) = (min_pos.log10(), hi.log10());
            let pad = 0.05 * (b - a);
            Axis {
                log,
                floor: min_pos,
                lo: a - pad,
                hi: b + pad,
            }
        } else {
            let span = hi - lo;
            let pad = if span > 0.0 {
                0.05 * span
            } else {
                0.5 * lo.abs().max(1e-3)
            };
            let lo2 = if lo >= 0.0 { (lo - pad).max(0.0) } else { lo - pad };
            Axis {
                log,
                floor: 0.0,
                lo: lo2,
                hi: hi + pad,
            }
        }
    }

    fn map(&self, v: f64) -> f64 {
        if self.log {
            v.max(self.floor).log10()
        } else {
            v
        }
    }

    /// Tick positions in plot space: 1-2-5 per decade on a log axis (fewer when it spans
    /// many decades), round steps on a linear one.
    fn ticks(&self) -> Vec<f64> {
        let (lo, hi) = (self.lo, self.hi);
        if self.log {
            let decades = hi - lo;
            let mantissas: &[f64] = if decades > 6.0 {
                &[1.0]
            } else if decades > 2.5 {
                &[1.0, 3.0]
            } else if decades > 0.8 {
                &[1.0, 2.0, 5.0]
            } else {
                &[1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]
            };
            let step = if decades > 12.0 {
                (decades / 6.0).ceil() as i32
            } else {
                1
            };
            let mut out = Vec::new();
            // Decades at multiples of the step.
            let mut k = (lo.floor() as i32).div_euclid(step) * step;
            while f64::from(k) <= hi.ceil() {
                for m in mantissas {
                    let t = f64::from(k) + m.log10();
                    if t >= lo && t <= hi {
                        out.push(t);
                    }
                }
                k += step;
            }
            out
        } else {
            let step = self.step();
            let first = (lo / step).ceil() as i64;
            let last = (hi / step).floor() as i64;
            (first..=last).map(|i| i as f64 * step).collect()
        }
    }

    /// The step of a linear axis: 1, 2 or 5 times a power of ten, 4 to 8 per range.
    fn step(&self) -> f64 {
        let raw = (self.hi - self.lo) / 8.0;
        if !(raw.is_finite() && raw > 0.0) {
            return 1.0;
        }
        let mag = 10f64.powf(raw.log10().floor());
        [1.0, 2.0, 5.0, 10.0]
            .iter()
            .map(|m| m * mag)
            .find(|s| *s >= raw * 0.999)
            .unwrap_or(10.0 * mag)
    }

    fn label(&self, t: f64) -> String {
        if self.log {
            let v = 10f64.powf(t);
            let k = v.log10().floor() as i32;
            let m = (v / 10f64.powi(k) * 10.0).round() / 10.0;
            if (-4..=4).contains(&k) {
                let d = (-k + i32::from(m.fract() != 0.0)).max(0) as usize;
                format!("{v:.d$}")
            } else {
                format!("{m}e{k}")
            }
        } else {
            let step = self.step();
            let d = (-step.log10().floor()).max(0.0) as usize;
            let s = format!("{t:.d$}");
            if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
                s[1..].to_string()
            } else {
                s
            }
        }
    }
}

/// What both figures show.
pub struct FigureData<'a> {
    sweep: String,
    window: String,
    threshold: f64,
    runs: Vec<String>,
    /// Colour of each run: its controller's, as in the run figures.
    colors: Vec<RGBColor>,
    /// Whether each run is disturbed or perturbed (filled markers) or nominal (rings).
    disturbed: Vec<bool>,
    keys: Vec<String>,
    log_keys: Vec<bool>,
    points: Vec<Point<'a>>,
    y: Axis,
    /// Plot-space height of the diverged band's crosses, and the axis top.
    y_div: f64,
    y_top: f64,
    samples: usize,
    /// Marker radius (px): larger for few samples.
    radius: i32,
}

impl<'a> FigureData<'a> {
    /// The data of the figures of `sweep` over runs named `runs`, with controllers
    /// `controllers` (their colours), disturbed or perturbed where `disturbed`.
    pub fn new(
        sweep: &Sweep,
        runs: Vec<String>,
        controllers: Vec<&str>,
        disturbed: Vec<bool>,
        points: impl Iterator<Item = Point<'a>>,
    ) -> Self {
        let points: Vec<Point<'a>> = points.collect();
        let threshold = sweep.threshold;
        let y = Axis::new(points.iter().filter_map(|p| p.worst_rms), Some(threshold), true);
        let span = y.hi - y.lo;
        let any_div = points.iter().any(|p| p.worst_rms.is_none());
        let (y_div, y_top) = if any_div {
            (y.hi + 0.06 * span, y.hi + 0.1 * span)
        } else {
            (y.hi, y.hi)
        };
        let samples = points.len() / runs.len().max(1);
        FigureData {
            sweep: sweep.name.clone(),
            window: sweep.success_window.clone(),
            threshold,
            runs,
            colors: controllers.into_iter().map(controller_color).collect(),
            disturbed,
            keys: sweep.vary.iter().map(|v| v.key.clone()).collect(),
            log_keys: sweep
                .vary
                .iter()
                .map(|v| matches!(v.distribution, Distribution::LogUniform { .. }))
                .collect(),
            samples,
            radius: if samples <= 200 { 4 } else { 2 },
            points,
            y,
            y_div,
            y_top,
        }
    }
}

fn font(size: u32) -> TextStyle<'static> {
    TextStyle::from((FAMILY, size).into_font()).color(&BLACK)
}

/// A sample's marker: filled for disturbed runs, a ring for nominal ones.
fn marker<DB: DrawingBackend>(
    x: f64,
    y: f64,
    radius: i32,
    color: RGBColor,
    opacity: f64,
    filled: bool,
) -> DynElement<'static, DB, (f64, f64)> {
    if filled {
        Circle::new((x, y), radius, color.mix(opacity).filled()).into_dyn()
    } else {
        Circle::new((x, y), radius, color.mix(opacity.max(0.6)).stroke_width(1)).into_dyn()
    }
}

fn title(root: &Area, text: &str) -> Result<()> {
    let (w, _) = root.dim_in_pixel();
    root.draw(&Text::new(
        text.to_string(),
        ((w / 2) as i32, 26),
        font(TITLE_SIZE).pos(Pos::new(HPos::Center, VPos::Center)),
    ))
    .map_err(de)
}

/// A deterministic jitter in `[-0.5, 0.5)` from the sample index.
fn jitter(k: usize) -> f64 {
    ((k as f64) * 0.618_033_988_749_894_9).fract() - 0.5
}

fn sorted_finite(v: impl Iterator<Item = f64>) -> Vec<f64> {
    let mut v: Vec<f64> = v.filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    v
}

fn q(sorted: &[f64], p: f64) -> f64 {
    let h = (sorted.len() - 1) as f64 * p;
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(sorted.len() - 1);
    sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
}

fn y_desc(d: &FigureData) -> String {
    format!(
        "worst RMS error over {} [rad]{}",
        d.window,
        if d.y.log { " (log)" } else { "" }
    )
}

/// The success-window error per run: every sample (jittered strip), a box of the
/// quartiles with whiskers from 5 % to 95 %, the threshold, and the success rate.
pub fn draw_distribution(d: &FigureData, path: &Path) -> Result<()> {
    let n = d.runs.len().max(1);
    let width = (420 + 260 * n as u32).clamp(900, 2400);
    write_figure(path, (width, 900), |root| {
        title(
            root,
            &format!(
                "Sweep {}: worst-coordinate RMS error over {} ({} samples)",
                d.sweep, d.window, d.samples
            ),
        )?;
        let body = root.margin(60, 10, 10, 30);
        let ylab = |t: &f64| d.y.label(*t);
        let mut chart = ChartBuilder::on(&body)
            .margin(10)
            .x_label_area_size(90)
            .y_label_area_size(100)
            .build_cartesian_2d(-0.5f64..(n as f64 - 0.5), Ticked::new(d.y.lo, d.y_top, d.y.ticks()))
            .map_err(de)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(0)
            .y_label_formatter(&ylab)
            .y_desc(y_desc(d))
            .label_style(font(TICK_SIZE))
            .axis_desc_style(font(LABEL_SIZE))
            .light_line_style(WHITE)
            .draw()
            .map_err(de)?;
        let ty = d.y.map(d.threshold);
        chart
            .draw_series(std::iter::once(DashedPathElement::new(
                vec![(-0.5, ty), (n as f64 - 0.5, ty)],
                10,
                6,
                THRESHOLD.stroke_width(2),
            )))
            .map_err(de)?;
        chart
            .draw_series(std::iter::once(Text::new(
                format!("threshold {} rad", d.threshold),
                (-0.45, ty),
                font(NOTE_SIZE)
                    .color(&THRESHOLD)
                    .pos(Pos::new(HPos::Left, VPos::Bottom)),
            )))
            .map_err(de)?;
        if d.y_top > d.y.hi {
            let yb = d.y.hi + 0.03 * (d.y.hi - d.y.lo);
            chart
                .draw_series(std::iter::once(DashedPathElement::new(
                    vec![(-0.5, yb), (n as f64 - 0.5, yb)],
                    4,
                    4,
                    GREY.stroke_width(1),
                )))
                .map_err(de)?;
        }
        for (r, name) in d.runs.iter().enumerate() {
            let (c, filled) = (d.colors[r], d.disturbed[r]);
            let mine: Vec<&Point> = d.points.iter().filter(|p| p.run == r).collect();
            let ok: Vec<f64> = mine.iter().filter_map(|p| p.worst_rms).collect();
            let n_div = mine.len() - ok.len();
            let n_succ = ok.iter().filter(|v| v.is_finite() && **v < d.threshold).count();
            // Strip of every sample.
            chart
                .draw_series(mine.iter().enumerate().map(|(i, p)| {
                    let x = r as f64 + 0.55 * jitter(i);
                    match p.worst_rms {
                        Some(v) => marker(x, d.y.map(v), d.radius, c, 0.35, filled),
                        None => Cross::new((x, d.y_div), 4, c.mix(0.6).stroke_width(1)).into_dyn(),
                    }
                }))
                .map_err(de)?;
            let s = sorted_finite(ok.iter().copied());
            if !s.is_empty() {
                let m = |p: f64| d.y.map(q(&s, p));
                let (x0, x1) = (r as f64 - 0.32, r as f64 + 0.32);
                let style = BLACK.stroke_width(2);
                chart
                    .draw_series(std::iter::once(Rectangle::new([(x0, m(0.25)), (x1, m(0.75))], style)))
                    .map_err(de)?;
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        vec![(x0, m(0.5)), (x1, m(0.5))],
                        BLACK.stroke_width(4),
                    )))
                    .map_err(de)?;
                for (a, b) in [(0.05, 0.25), (0.75, 0.95)] {
                    chart
                        .draw_series(std::iter::once(PathElement::new(
                            vec![(r as f64, m(a)), (r as f64, m(b))],
                            style,
                        )))
                        .map_err(de)?;
                    let e = if a < 0.5 { a } else { b };
                    chart
                        .draw_series(std::iter::once(PathElement::new(
                            vec![(r as f64 - 0.12, m(e)), (r as f64 + 0.12, m(e))],
                            style,
                        )))
                        .map_err(de)?;
                }
            }
            // Run name and success rate under the axis.
            let (px, py) = chart.backend_coord(&(r as f64, d.y.lo));
            let rate = if mine.is_empty() {
                "–".to_string()
            } else {
                format!("{:.1} %", 100.0 * n_succ as f64 / mine.len() as f64)
            };
            root.draw(&Text::new(
                name.clone(),
                (px, py + 22),
                font(LABEL_SIZE).color(&c).pos(Pos::new(HPos::Center, VPos::Center)),
            ))
            .map_err(de)?;
            let note = if n_div > 0 {
                format!("success {rate}, {n_div} diverged (×)")
            } else {
                format!("success {rate}")
            };
            root.draw(&Text::new(
                note,
                (px, py + 50),
                font(NOTE_SIZE).color(&GREY).pos(Pos::new(HPos::Center, VPos::Center)),
            ))
            .map_err(de)?;
        }
        let (w, h) = root.dim_in_pixel();
        root.draw(&Text::new(
            "box: quartiles and median, whiskers: 5 % to 95 %",
            ((w - 20) as i32, (h - 14) as i32),
            font(TICK_SIZE).color(&GREY).pos(Pos::new(HPos::Right, VPos::Center)),
        ))
        .map_err(de)?;
        Ok(())
    })
}

/// The success-window error against each varied number: one panel per key, one colour
/// per run.
pub fn draw_variables(d: &FigureData, path: &Path) -> Result<()> {
    let nk = d.keys.len().max(1);
    let cols = (nk as f64).sqrt().ceil() as usize;
    let rows = nk.div_ceil(cols);
    let (pw, ph) = (640u32, 460u32);
    let size = (pw * cols as u32, 110 + ph * rows as u32);
    write_figure(path, size, |root| {
        title(
            root,
            &format!(
                "Sweep {}: worst-coordinate RMS error over {} against the varied numbers",
                d.sweep, d.window
            ),
        )?;
        // Legend: one entry per run.
        let (w, _) = root.dim_in_pixel();
        let entry_w = 260i32;
        let x0 = (w as i32 - entry_w * d.runs.len() as i32) / 2;
        for (r, name) in d.runs.iter().enumerate() {
            let x = x0 + entry_w * r as i32;
            root.draw(&Circle::new((x + 10, 72), 6, d.colors[r].filled()))
                .map_err(de)?;
            root.draw(&Text::new(
                name.clone(),
                (x + 24, 72),
                font(LABEL_SIZE).pos(Pos::new(HPos::Left, VPos::Center)),
            ))
            .map_err(de)?;
        }
        let body = root.margin(100, 0, 0, 0);
        let panels = body.split_evenly((rows, cols));
        let ylab = |t: &f64| d.y.label(*t);
        for (i, key) in d.keys.iter().enumerate() {
            let panel = &panels[i];
            let xa = Axis::new(d.points.iter().map(|p| p.values[i]), None, d.log_keys[i]);
            let xlab = |t: &f64| xa.label(*t);
            let mut chart = ChartBuilder::on(panel)
                .margin(14)
                .caption(key, font(LABEL_SIZE))
                .x_label_area_size(40)
                .y_label_area_size(80)
                .build_cartesian_2d(
                    Ticked::new(xa.lo, xa.hi, xa.ticks()),
                    Ticked::new(d.y.lo, d.y_top, d.y.ticks()),
                )
                .map_err(de)?;
            chart
                .configure_mesh()
                .x_label_formatter(&xlab)
                .y_label_formatter(&ylab)
                .y_desc(if i % cols == 0 { y_desc(d) } else { String::new() })
                .label_style(font(TICK_SIZE))
                .axis_desc_style(font(TICK_SIZE))
                .light_line_style(WHITE)
                .draw()
                .map_err(de)?;
            for r in 0..d.runs.len() {
                let (c, filled) = (d.colors[r], d.disturbed[r]);
                chart
                    .draw_series(d.points.iter().filter(|p| p.run == r).map(|p| {
                        let x = xa.map(p.values[i]);
                        match p.worst_rms {
                            Some(v) => marker(x, d.y.map(v), d.radius, c, 0.45, filled),
                            None => Cross::new((x, d.y_div), 4, c.mix(0.7).stroke_width(1)).into_dyn(),
                        }
                    }))
                    .map_err(de)?;
            }
            let ty = d.y.map(d.threshold);
            chart
                .draw_series(std::iter::once(DashedPathElement::new(
                    vec![(xa.lo, ty), (xa.hi, ty)],
                    8,
                    5,
                    THRESHOLD.stroke_width(2),
                )))
                .map_err(de)?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use passim::study::SweepScenario;
    use passim::{Scenario, SweepPlan};

    #[test]
    fn runs_have_their_controller_colour_as_in_the_run_figures() {
        let base = Scenario::from_toml(crate::PAPER_SCENARIO, "paper.toml").expect("valid");
        let text = include_str!("../../../scenarios/robustness.toml");
        let sweep = Sweep::from_toml(text, "robustness.toml").expect("valid");
        let base = SweepScenario::Paper(base);
        let plan = SweepPlan::new(sweep, "robustness.toml", base, "paper.toml", Path::new(".")).expect("valid");
        let l = &plan.layout;
        let values = vec![1.0; l.sweep.vary.len()];
        let points = (0..l.runs.len()).map(|run| Point {
            run,
            values: &values,
            worst_rms: Some(0.01 * (run + 1) as f64),
        });
        let runs = 0..l.runs.len();
        let d = FigureData::new(
            &l.sweep,
            runs.clone().map(|p| l.run_name(p).to_string()).collect(),
            runs.clone().map(|p| l.run_controller(p)).collect(),
            runs.clone().map(|p| l.run_disturbed(p)).collect(),
            points,
        );
        let expected: Vec<RGBColor> = runs
            .map(|p| crate::plots::controller_color(l.run_controller(p)))
            .collect();
        assert_eq!(d.colors, expected);
        let dir = std::env::temp_dir().join(format!("passim-sweep-plots-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temporary directory");
        let path = dir.join("d.svg");
        draw_distribution(&d, &path).expect("draws");
        let svg = std::fs::read_to_string(&path).expect("SVG text");
        let _ = std::fs::remove_dir_all(&dir);
        for c in &expected {
            let hex = format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2);
            assert!(svg.contains(&hex), "colour {hex} missing");
        }
    }

    #[test]
    fn log_axes_tick_at_1_2_5() {
        let a = Axis::new([0.008, 0.6].into_iter(), None, true);
        assert!(a.log);
        let labels: Vec<String> = a.ticks().iter().map(|t| a.label(*t)).collect();
        assert_eq!(labels, ["0.01", "0.02", "0.05", "0.1", "0.2", "0.5"]);
        let b = Axis::new([1e-9, 1e3].into_iter(), None, true);
        let labels: Vec<String> = b.ticks().iter().map(|t| b.label(*t)).collect();
        assert_eq!(labels, ["1e-9", "1e-6", "0.001", "1", "1000"]);
    }

    #[test]
    fn linear_axes_tick_at_round_steps() {
        let a = Axis::new([0.7, 1.3].into_iter(), None, false);
        assert!(!a.log);
        let labels: Vec<String> = a.ticks().iter().map(|t| a.label(*t)).collect();
        assert_eq!(labels, ["0.7", "0.8", "0.9", "1.0", "1.1", "1.2", "1.3"]);
        // A narrow range on a log-allowed axis stays linear.
        assert!(!Axis::new([1.0, 20.0].into_iter(), None, true).log);
        // No data: a unit axis.
        let e = Axis::new(std::iter::empty(), None, true);
        assert_eq!((e.lo, e.hi), (0.0, 1.0));
    }
}
