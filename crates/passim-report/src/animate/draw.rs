//! Drawing one frame of an animation into an RGB buffer (plotters' bitmap backend, with
//! the tool's embedded font).
//!
//! Everything is placed in pixels by this module's own projections: the top view maps
//! world (x, y) with equal scales on both axes; the 3-D view is a fixed orthographic
//! projection from azimuth [`AZIMUTH`] and elevation [`ELEVATION`]. Ranges are fixed over
//! the whole animation (the run's full path, the reference path and the robot at every
//! frame), so nothing jumps between frames. Non-finite points are skipped.

use crate::{OutputError, Result};

/// An [`OutputError::Failed`] with a formatted message.
macro_rules! anyhow {
    ($($arg:tt)*) => {
        OutputError::Failed(format!($($arg)*))
    };
}
use passim::model::{BodyKind, StickFigure};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{reference_configuration, Plan, Subject, Track};
use crate::render::{ensure_font, FAMILY};

/// Frame width (px).
pub const WIDTH: u32 = 960;
/// Frame height (px).
pub const HEIGHT: u32 = 480;
/// Height of the header strip (px).
const HEADER: i32 = 44;
/// Width of the top-view panel (px); the 3-D view has the rest.
const PANEL: i32 = 420;

/// Where the 3-D view looks from: azimuth (rad, from +x towards +y) …
const AZIMUTH: f64 = -0.95;
/// … and elevation above the ground (rad).
const ELEVATION: f64 = 0.4;

/// Every colour a frame uses. The GIF's palette is built from these and their blends
/// with white (the font's anti-aliased edges).
pub const COLORS: [RGBColor; 11] = [
    WHITE, BLACK, ROBOT, REFERENCE, GHOST, TIP, GRID, AXIS, CHASSIS, SHADOW, TRAIL_3D,
];
const ROBOT: RGBColor = RGBColor(31, 119, 180);
const REFERENCE: RGBColor = RGBColor(214, 39, 40);
const GHOST: RGBColor = RGBColor(240, 160, 160);
const TIP: RGBColor = RGBColor(255, 127, 14);
const GRID: RGBColor = RGBColor(228, 228, 228);
const AXIS: RGBColor = RGBColor(110, 110, 110);
const CHASSIS: RGBColor = RGBColor(205, 205, 205);
const SHADOW: RGBColor = RGBColor(185, 185, 185);
const TRAIL_3D: RGBColor = RGBColor(140, 185, 220);

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

fn de<E: std::fmt::Display>(e: E) -> OutputError {
    anyhow!("drawing failed: {e}")
}

/// A world → pixel map of the top view: equal scales, y up.
#[derive(Clone, Copy, Debug)]
struct TopView {
    x: (f64, f64),
    y: (f64, f64),
    /// Plot area in frame pixels: left, top, right, bottom.
    px: (i32, i32, i32, i32),
}

impl TopView {
    fn map(&self, p: [f64; 3]) -> Option<(i32, i32)> {
        let (l, t, r, b) = self.px;
        let u = l as f64 + (p[0] - self.x.0) / (self.x.1 - self.x.0) * (r - l) as f64;
        let v = b as f64 - (p[1] - self.y.0) / (self.y.1 - self.y.0) * (b - t) as f64;
        finite_px(u, v)
    }
}

/// The fixed oblique (orthographic) 3-D view.
#[derive(Clone, Copy, Debug)]
struct View3d {
    /// Screen right and up, in world coordinates.
    right: [f64; 3],
    up: [f64; 3],
    scale: f64,
    /// Pixel of the world origin.
    origin: (f64, f64),
}

impl View3d {
    fn screen(right: [f64; 3], up: [f64; 3], p: [f64; 3]) -> (f64, f64) {
        (dot(right, p), dot(up, p))
    }

    fn map(&self, p: [f64; 3]) -> Option<(i32, i32)> {
        let (u, v) = Self::screen(self.right, self.up, p);
        finite_px(self.origin.0 + self.scale * u, self.origin.1 - self.scale * v)
    }
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn finite_px(u: f64, v: f64) -> Option<(i32, i32)> {
    // Far outside the frame is as good as invisible, and keeps the casts in range.
    (u.is_finite() && v.is_finite() && u.abs() < 1e6 && v.abs() < 1e6).then(|| (u.round() as i32, v.round() as i32))
}

/// Everything the frames of one animation share, and each frame's figures.
pub struct Frames {
    title: String,
    ended_early: Option<f64>,
    times: Vec<f64>,
    speed: u32,
    /// Rows of the track shown in each frame.
    rows: Vec<usize>,
    /// The base position (x, y) of every row.
    trail: Vec<[f64; 3]>,
    reference_path: Vec<[f64; 3]>,
    robot: Vec<StickFigure>,
    ghost: Vec<StickFigure>,
    ground: f64,
    top: TopView,
    view: View3d,
    /// Ground grid: the box (x, y ranges) and the spacing (m).
    grid: ((f64, f64), (f64, f64), f64),
}

impl Frames {
    /// Prepares the frames of `plan` for run `run` of `sc`.
    pub fn new(sc: &Subject, run: &str, track: &Track, plan: &Plan) -> Result<Self> {
        ensure_font()?;
        let robot = sc.skeleton.as_ref();
        let names = robot.configuration_names();
        let index = |n: &str| names.iter().position(|x| x == n);
        let (Some(ix), Some(iy)) = (index("x"), index("y")) else {
            return Err(anyhow!("the model has no base coordinates x, y to draw a path with"));
        };
        let trail: Vec<[f64; 3]> = track.q.iter().map(|q| [q[ix], q[iy], 0.0]).collect();
        let figures = |configs: &mut dyn Iterator<Item = Vec<f64>>| -> Result<Vec<StickFigure>> {
            configs
                .map(|q| robot.stick_figure(&q).map_err(|e| anyhow!("{e}")))
                .collect()
        };
        let robot_figs = figures(&mut plan.rows.iter().map(|&k| track.q[k].clone()))?;
        let ghost_figs = figures(&mut plan.rows.iter().map(|&k| reference_configuration(sc, track, k)))?;
        let (t0, t1) = (track.t[0], *track.t.last().unwrap_or(&track.t[0]));
        const SAMPLES: usize = 2000;
        let reference_path: Vec<[f64; 3]> = (0..=SAMPLES)
            .map(|k| {
                let t = t0 + (t1 - t0) * k as f64 / SAMPLES as f64;
                let (x, y, _) = sc.base.pose(t, sc.start.0, sc.start.1);
                [x, y, 0.0]
            })
            .collect();
        let ground = robot.ground_height();

        // Fixed ranges: every point any frame draws.
        let all = || {
            trail
                .iter()
                .chain(&reference_path)
                .chain(robot_figs.iter().flat_map(|f| f.points()))
                .chain(ghost_figs.iter().flat_map(|f| f.points()))
                .filter(|p| p.iter().all(|v| v.is_finite()))
        };
        let range = |k: usize| {
            let (lo, hi) = all().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p[k]), hi.max(p[k]))
            });
            if lo <= hi {
                (lo, hi)
            } else {
                (-1.0, 1.0)
            }
        };
        let pad = |(lo, hi): (f64, f64), f: f64| {
            let span = (hi - lo).max(0.2);
            let mid = 0.5 * (lo + hi);
            (mid - 0.5 * span * (1.0 + 2.0 * f), mid + 0.5 * span * (1.0 + 2.0 * f))
        };
        let (xr, yr) = (pad(range(0), 0.06), pad(range(1), 0.06));

        // Top view: the plot area, and ranges widened to its aspect ratio.
        let px = (58, HEADER + 10, PANEL - 14, HEIGHT as i32 - 40);
        let aspect = f64::from(px.2 - px.0) / f64::from(px.3 - px.1);
        let (mut tx, mut ty) = (xr, yr);
        let (wx, wy) = (tx.1 - tx.0, ty.1 - ty.0);
        if wx / wy < aspect {
            let grow = 0.5 * (wy * aspect - wx);
            tx = (tx.0 - grow, tx.1 + grow);
        } else {
            let grow = 0.5 * (wx / aspect - wy);
            ty = (ty.0 - grow, ty.1 + grow);
        }
        let top = TopView { x: tx, y: ty, px };

        // 3-D view: fit the ground grid and every point drawn into the right panel.
        let (sa, ca) = AZIMUTH.sin_cos();
        let (se, ce) = ELEVATION.sin_cos();
        let right = [-sa, ca, 0.0];
        let up = [-se * ca, -se * sa, ce];
        let grid_corners = [xr.0, xr.1].map(|x| [yr.0, yr.1].map(|y| [x, y, ground]));
        let corners: Vec<(f64, f64)> = grid_corners
            .iter()
            .flatten()
            .chain(all())
            .map(|p| View3d::screen(right, up, *p))
            .collect();
        let (u0, u1) = corners
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |a, c| (a.0.min(c.0), a.1.max(c.0)));
        let (v0, v1) = corners
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |a, c| (a.0.min(c.1), a.1.max(c.1)));
        let area = (PANEL + 24, HEADER + 14, WIDTH as i32 - 24, HEIGHT as i32 - 36);
        let scale = (f64::from(area.2 - area.0) / (u1 - u0)).min(f64::from(area.3 - area.1) / (v1 - v0));
        let origin = (
            0.5 * f64::from(area.0 + area.2) - scale * 0.5 * (u0 + u1),
            0.5 * f64::from(area.1 + area.3) + scale * 0.5 * (v0 + v1),
        );
        let view = View3d {
            right,
            up,
            scale,
            origin,
        };
        let grid_step = nice_step((xr.1 - xr.0).max(yr.1 - yr.0) / 5.0);

        let controller = sc.runs.iter().find(|r| r.0 == run).map_or("?", |r| r.1);
        let title = format!("{run}  ·  {controller} controller  ·  {}", sc.model);
        let (horizon, interval) = sc.horizon;
        let ended_early = (t1 < horizon - 0.5 * interval).then_some(t1);
        Ok(Self {
            title,
            ended_early,
            times: plan.times.clone(),
            speed: plan.speed,
            rows: plan.rows.clone(),
            trail,
            reference_path,
            robot: robot_figs,
            ghost: ghost_figs,
            ground,
            top,
            view,
            grid: (xr, yr, grid_step),
        })
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Draws frame `k` into `buf` (RGB, [`WIDTH`] × [`HEIGHT`]).
    pub fn render(&self, k: usize, buf: &mut [u8]) -> Result<()> {
        let root = BitMapBackend::with_buffer(buf, (WIDTH, HEIGHT)).into_drawing_area();
        root.fill(&WHITE).map_err(de)?;
        self.header(&root, k)?;
        self.top_view(&root, k)?;
        self.view_3d(&root, k)?;
        root.present().map_err(de)?;
        Ok(())
    }

    fn header(&self, root: &Area, k: usize) -> Result<()> {
        let left = Pos::new(HPos::Left, VPos::Center);
        let mut time = format!("t = {:.2} s", self.times[k]);
        if self.speed > 1 {
            time.push_str(&format!("  (played {}× faster)", self.speed));
        }
        if let Some(t) = self.ended_early {
            time.push_str(&format!("  ·  the run stopped at t = {t:.3} s"));
        }
        root.draw(&Text::new(self.title.as_str(), (12, 14), font(17).pos(left)))
            .map_err(de)?;
        root.draw(&Text::new(time, (12, 34), font(15).pos(left))).map_err(de)?;
        // Legend, right-aligned.
        let entries: [(&str, RGBColor); 3] = [("robot", ROBOT), ("reference", REFERENCE), ("arm tip", TIP)];
        let mut x = WIDTH as i32 - 300;
        for (label, color) in entries {
            if label == "arm tip" {
                root.draw(&Circle::new((x + 10, 24), 4, color.filled())).map_err(de)?;
            } else {
                brush(root, &[(x, 24), (x + 22, 24)], color, 3)?;
            }
            root.draw(&Text::new(label, (x + 28, 24), font(14).pos(left)))
                .map_err(de)?;
            x += 100;
        }
        Ok(())
    }

    fn top_view(&self, root: &Area, k: usize) -> Result<()> {
        let v = &self.top;
        let (l, t, r, b) = v.px;
        // Grid and tick labels.
        let step = nice_step((v.x.1 - v.x.0).max(v.y.1 - v.y.0) / 6.0);
        for x in ticks(v.x, step) {
            let (u, _) = v.map([x, v.y.0, 0.0]).unwrap_or((l, b));
            brush(root, &[(u, t), (u, b)], GRID, 1)?;
            let label = tick_label(x, step);
            root.draw(&Text::new(
                label,
                (u, b + 12),
                font(12).pos(Pos::new(HPos::Center, VPos::Center)),
            ))
            .map_err(de)?;
        }
        for y in ticks(v.y, step) {
            let (_, w) = v.map([v.x.0, y, 0.0]).unwrap_or((l, b));
            brush(root, &[(l, w), (r, w)], GRID, 1)?;
            let label = tick_label(y, step);
            root.draw(&Text::new(
                label,
                (l - 6, w),
                font(12).pos(Pos::new(HPos::Right, VPos::Center)),
            ))
            .map_err(de)?;
        }
        root.draw(&Rectangle::new([(l, t), (r, b)], AXIS.stroke_width(1)))
            .map_err(de)?;
        root.draw(&Text::new(
            "x (m)",
            ((l + r) / 2, b + 30),
            font(13).pos(Pos::new(HPos::Center, VPos::Center)),
        ))
        .map_err(de)?;
        root.draw(&Text::new(
            "y (m)",
            (22, (t + b) / 2),
            font(13).pos(Pos::new(HPos::Center, VPos::Center)),
        ))
        .map_err(de)?;
        root.draw(&Text::new(
            "top view",
            (l + 8, t + 12),
            font(13).pos(Pos::new(HPos::Left, VPos::Center)),
        ))
        .map_err(de)?;

        let plot = root
            .clone()
            .shrink((l + 1, t + 1), ((r - l - 1) as u32, (b - t - 1) as u32));
        let shift = |p: (i32, i32)| (p.0 - l - 1, p.1 - t - 1);
        let map = |p: [f64; 3]| v.map(p).map(shift);
        // The reference over the path, so that it stays visible where the two coincide.
        polyline(&plot, &self.trail[..=self.rows[k]], map, ROBOT, 2)?;
        polyline(&plot, &self.reference_path, map, REFERENCE, 1)?;
        figure(&plot, &self.ghost[k], map, true)?;
        figure(&plot, &self.robot[k], map, false)?;
        Ok(())
    }

    fn view_3d(&self, root: &Area, k: usize) -> Result<()> {
        let v = &self.view;
        let g = self.ground;
        let ((x0, x1), (y0, y1), step) = self.grid;
        let map = |p: [f64; 3]| v.map(p);
        let on_ground = |p: &[f64; 3]| [p[0], p[1], g];
        for x in ticks((x0, x1), step) {
            polyline(root, &[[x, y0, g], [x, y1, g]], map, GRID, 1)?;
        }
        for y in ticks((y0, y1), step) {
            polyline(root, &[[x0, y, g], [x1, y, g]], map, GRID, 1)?;
        }
        // Axis names at the ends of the grid's edges, and its spacing.
        let label = |text: String, p: [f64; 3]| -> Result<()> {
            if let Some(px) = v.map(p) {
                root.draw(&Text::new(text, px, font(13).pos(Pos::new(HPos::Center, VPos::Center))))
                    .map_err(de)?;
            }
            Ok(())
        };
        label("x".into(), [x1 + 0.06 * (x1 - x0), y0, g])?;
        label("y".into(), [x1, y1 + 0.06 * (y1 - y0), g])?;
        root.draw(&Text::new(
            format!("3-D view  ·  grid {} m", tick_label(step, step)),
            (PANEL + 16, HEIGHT as i32 - 14),
            font(13).pos(Pos::new(HPos::Left, VPos::Center)),
        ))
        .map_err(de)?;

        let ground_trail: Vec<[f64; 3]> = self.trail[..=self.rows[k]].iter().map(on_ground).collect();
        polyline(root, &ground_trail, map, TRAIL_3D, 2)?;
        let ground_ref: Vec<[f64; 3]> = self.reference_path.iter().map(on_ground).collect();
        polyline(root, &ground_ref, map, REFERENCE, 1)?;
        // The arm's shadow straight below it, and a drop line from the tip: depth cues.
        for line in self.robot[k].lines.iter().filter(|l| l.kind == BodyKind::Link) {
            let shadow: Vec<[f64; 3]> = line.points.iter().map(on_ground).collect();
            polyline(root, &shadow, map, SHADOW, 2)?;
        }
        for tip in &self.robot[k].tips {
            polyline(root, &[*tip, on_ground(tip)], map, SHADOW, 1)?;
        }
        figure(root, &self.ghost[k], map, true)?;
        figure(root, &self.robot[k], map, false)?;
        Ok(())
    }
}

/// Draws a stick figure: the chassis filled, wheels, links, joints and tips; a `ghost`
/// (the reference) as light outlines only.
fn figure(area: &Area, fig: &StickFigure, map: impl Fn([f64; 3]) -> Option<(i32, i32)>, ghost: bool) -> Result<()> {
    for line in &fig.lines {
        let px: Option<Vec<(i32, i32)>> = line.points.iter().map(|p| map(*p)).collect();
        let Some(px) = px else { continue };
        match (line.kind, ghost) {
            (BodyKind::Chassis, false) => {
                area.draw(&Polygon::new(px.clone(), CHASSIS.filled())).map_err(de)?;
                brush(area, &px, AXIS, 1)?;
            }
            (BodyKind::Wheel, false) => brush(area, &px, BLACK, 2)?,
            (BodyKind::Link, false) => brush(area, &px, ROBOT, 4)?,
            (BodyKind::Link, true) => brush(area, &px, GHOST, 3)?,
            (_, true) => brush(area, &px, GHOST, 1)?,
            (_, false) => brush(area, &px, AXIS, 1)?,
        }
    }
    if !ghost {
        for p in fig.joints.iter().filter_map(|p| map(*p)) {
            area.draw(&Circle::new(p, 4, BLACK.filled())).map_err(de)?;
        }
        for p in fig.tips.iter().filter_map(|p| map(*p)) {
            area.draw(&Circle::new(p, 5, TIP.filled())).map_err(de)?;
        }
    }
    Ok(())
}

/// Draws the world polyline `points` through `map`, split where a point is not finite.
fn polyline(
    area: &Area,
    points: &[[f64; 3]],
    map: impl Fn([f64; 3]) -> Option<(i32, i32)>,
    color: RGBColor,
    width: u32,
) -> Result<()> {
    let mut piece: Vec<(i32, i32)> = Vec::new();
    for p in points {
        match map(*p) {
            Some(px) => {
                if piece.last() != Some(&px) {
                    piece.push(px);
                }
            }
            None => {
                brush(area, &piece, color, width)?;
                piece.clear();
            }
        }
    }
    brush(area, &piece, color, width)
}

/// A polyline of `width` px drawn as 1-px lines side by side (plotters fills a thick
/// path as one polygon, which leaves holes where the path crosses itself).
fn brush(area: &Area, px: &[(i32, i32)], color: RGBColor, width: u32) -> Result<()> {
    let px = thin(px);
    if px.len() < 2 {
        return Ok(());
    }
    let w = width.max(1) as i32;
    let lo = -(w - 1) / 2;
    for dx in lo..lo + w {
        for dy in lo..lo + w {
            let shifted: Vec<(i32, i32)> = px.iter().map(|p| (p.0 + dx, p.1 + dy)).collect();
            area.draw(&PathElement::new(shifted, color.stroke_width(1)))
                .map_err(de)?;
        }
    }
    Ok(())
}

/// Keeps the pixels at least two pixels (Manhattan) from the last kept one, and the
/// last: plotters draws a one-pixel step as its end point only, which turns a finely
/// sampled path into dots.
fn thin(px: &[(i32, i32)]) -> Vec<(i32, i32)> {
    let mut out: Vec<(i32, i32)> = Vec::with_capacity(px.len());
    let mut pending = None;
    for &p in px {
        match out.last() {
            Some(l) if (p.0 - l.0).abs() + (p.1 - l.1).abs() < 2 => pending = Some(p),
            _ => {
                out.push(p);
                pending = None;
            }
        }
    }
    out.extend(pending);
    out
}

fn font(size: u32) -> TextStyle<'static> {
    TextStyle::from((FAMILY, size).into_font()).color(&BLACK)
}

/// 1, 2 or 5 times a power of ten, at least `raw`.
fn nice_step(raw: f64) -> f64 {
    if !(raw.is_finite() && raw > 0.0) {
        return 1.0;
    }
    let p = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * p)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * p)
}

/// The multiples of `step` inside `(lo, hi)`.
fn ticks((lo, hi): (f64, f64), step: f64) -> impl Iterator<Item = f64> {
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last.max(first - 1)).map(move |k| k as f64 * step)
}

fn tick_label(v: f64, step: f64) -> String {
    let decimals = (-step.log10().floor()).max(0.0) as usize;
    let s = format!("{v:.decimals$}");
    if s.starts_with('-') && s.trim_start_matches(['-', '0', '.']).is_empty() {
        s[1..].to_string()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_and_ticks_are_round() {
        assert_eq!(nice_step(0.3), 0.5);
        assert_eq!(nice_step(0.12), 0.2);
        assert_eq!(nice_step(7.0), 10.0);
        assert_eq!(nice_step(0.0), 1.0);
        let t: Vec<f64> = ticks((-0.3, 1.1), 0.5).collect();
        assert_eq!(t, vec![0.0, 0.5, 1.0]);
        assert_eq!(tick_label(-0.0, 0.5), "0.0");
        assert_eq!(tick_label(1.0, 0.5), "1.0");
        assert_eq!(tick_label(2.0, 1.0), "2");
    }

    #[test]
    fn thinning_keeps_steps_of_two_pixels_and_the_end() {
        let px = [(0, 0), (1, 0), (2, 0), (3, 0), (3, 1), (4, 1)];
        assert_eq!(thin(&px), vec![(0, 0), (2, 0), (3, 1), (4, 1)]);
        assert_eq!(thin(&[(5, 5)]), vec![(5, 5)]);
    }
}
