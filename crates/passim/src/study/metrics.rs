//! Tracking metrics of a run: RMS and max |e| per joint over time windows, and the
//! control effort `∫‖τ‖² dt`, all from the integrator's steps.

use std::ops::{Add, Mul, Sub};

use serde::{Deserialize, Serialize};

use crate::{Observer, Record, StepPoint};

/// A time window `[start, end)`, or `[start, end]` when `closed`: an entry of
/// `metrics.windows` of a scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Window {
    /// Name used in outputs (e.g. `"15-30"`).
    pub name: String,
    /// Start (s).
    pub start: f64,
    /// End (s).
    pub end: f64,
    /// Include `end` itself.
    #[serde(default)]
    pub closed: bool,
}

impl Window {
    /// Whether `t` lies in the window.
    pub fn contains(&self, t: f64) -> bool {
        t >= self.start && (t < self.end || (self.closed && t <= self.end))
    }
}

/// Per-coordinate statistics of `e = η − η_d` over one window, one entry per coordinate
/// in the robot's order (`[r, l, 1, 2]` on the paper's models), computed from the
/// integration steps (see [`MetricsObserver`], [`DynMetricsObserver`]).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WindowStats {
    /// The window's name.
    pub window: String,
    /// Root mean square of each `e_i` over the part of the window the run covered:
    /// `sqrt(∫e² dt / covered)`; `NaN` when the run covered none of it.
    pub rms: Vec<f64>,
    /// Largest `|e_i|` at a step point in the window; `NaN` when there is none.
    pub max_abs: Vec<f64>,
    /// Step points in the window.
    pub steps: usize,
    /// Length of the part of the window the run covered (s): the window's length for a
    /// run that completed, less for one that diverged inside it.
    pub covered: f64,
}

/// What the step sums are made of: `f64` for one run, the batched kernel's lanes for
/// several runs at once (`sim/lanes/metrics.rs`). The sums are written once, in
/// [`StepSums::observe`], over this type, so both give the same bits lane for lane.
pub(crate) trait StepValue:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Mul<f64, Output = Self>
{
    /// Zero.
    fn zero() -> Self;
    /// `|x|`.
    fn abs(self) -> Self;
    /// `v` where `v > self`, else `self` (a running maximum).
    fn raised_to(self, v: Self) -> Self;
}

impl StepValue for f64 {
    #[inline(always)]
    fn zero() -> Self {
        0.0
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn raised_to(self, v: Self) -> Self {
        if v > self {
            v
        } else {
            self
        }
    }
}

/// `a · b` of two `f64`.
#[inline(always)]
fn scale(a: f64, b: f64) -> f64 {
    a * b
}

/// One window's sums and maxima.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Accumulator<T> {
    pub(crate) integral_sq: [T; 4],
    pub(crate) max_abs: [T; 4],
    pub(crate) steps: usize,
}

/// What observing step points leaves, for a list of windows.
#[derive(Clone, Debug)]
pub(crate) struct StepSums<T> {
    pub(crate) acc: Vec<Accumulator<T>>,
    pub(crate) previous: Option<(f64, [T; 4])>,
    pub(crate) first_t: f64,
    pub(crate) effort: T,
    pub(crate) last_t: f64,
}

impl<T: StepValue> StepSums<T>
where
    f64: Mul<T, Output = T>,
{
    /// Nothing observed, for `windows` windows.
    pub(crate) fn new(windows: usize) -> Self {
        let zero = T::zero();
        Self {
            acc: vec![
                Accumulator {
                    integral_sq: [zero; 4],
                    max_abs: [zero; 4],
                    steps: 0
                };
                windows
            ],
            previous: None,
            first_t: f64::NAN,
            effort: zero,
            last_t: 0.0,
        }
    }

    /// Adds the step point `(t1, e, effort)`, for `windows` (those of [`Self::new`]).
    #[inline(always)]
    pub(crate) fn observe(&mut self, windows: &[Window], t1: f64, e: &[T; 4], effort: T) {
        let abs = [e[0].abs(), e[1].abs(), e[2].abs(), e[3].abs()];
        let sq = [e[0] * e[0], e[1] * e[1], e[2] * e[2], e[3] * e[3]];
        match self.previous {
            None => self.first_t = t1,
            Some((t0, sq0)) => {
                // The step's trapezoid, shared by every window that holds the whole step.
                // (`f64 · f64` named: the bound `f64: Mul<T>` would otherwise be picked.)
                let half = scale(0.5, t1 - t0);
                let whole = [0, 1, 2, 3].map(|j| half * (sq0[j] + sq[j]));
                for (w, a) in windows.iter().zip(self.acc.iter_mut()) {
                    if t1 <= w.start || t0 >= w.end {
                        continue;
                    }
                    if t0 >= w.start && t1 <= w.end {
                        for (sum, add) in a.integral_sq.iter_mut().zip(&whole) {
                            *sum = *sum + *add;
                        }
                        continue;
                    }
                    // A window end inside the step: e² at the clipped ends on the line
                    // through the two step points.
                    let (lo, hi) = (t0.max(w.start), t1.min(w.end));
                    let span = t1 - t0;
                    for j in 0..4 {
                        let at = |t: f64| {
                            if t == t0 {
                                sq0[j]
                            } else if t == t1 {
                                sq[j]
                            } else {
                                sq0[j] + (sq[j] - sq0[j]) * ((t - t0) / span)
                            }
                        };
                        a.integral_sq[j] = a.integral_sq[j] + scale(0.5, hi - lo) * (at(lo) + at(hi));
                    }
                }
            }
        }
        for (w, a) in windows.iter().zip(self.acc.iter_mut()) {
            if w.contains(t1) {
                a.steps += 1;
                // Step points are finite (a non-finite state ends the run first).
                for (max, v) in a.max_abs.iter_mut().zip(&abs) {
                    *max = max.raised_to(*v);
                }
            }
        }
        self.previous = Some((t1, sq));
        self.effort = effort;
        self.last_t = t1;
    }
}

/// Collects [`WindowStats`] for a list of windows, and the control effort, from the
/// integrator's step points ([`Observer::observe_step`]), so that no metric depends on
/// how often records are output.
///
/// Quadrature: the trapezoidal rule on `e²` between consecutive step points (the exact
/// integral of the piecewise-linear interpolant of `e²`, clipped to the window where a
/// window boundary falls inside a step), so `RMS = sqrt(∫e² dt / covered length)`. The
/// maximum is taken over the step points the window contains. The effort is the
/// integrator's own `∫‖τ‖² dt` state at the last step point.
#[derive(Clone, Debug)]
pub struct MetricsObserver {
    windows: Vec<Window>,
    sums: StepSums<f64>,
}

impl MetricsObserver {
    /// An observer for `windows`.
    pub fn new(windows: &[Window]) -> Self {
        Self {
            windows: windows.to_vec(),
            sums: StepSums::new(windows.len()),
        }
    }

    /// The statistics gathered so far.
    pub fn stats(&self) -> Vec<WindowStats> {
        self.windows
            .iter()
            .zip(&self.sums.acc)
            .map(|(w, a)| {
                // The covered part of the window, from the ends of the run: exact, where a
                // sum of step lengths would carry rounding.
                let covered = if self.sums.previous.is_some() {
                    (self.sums.last_t.min(w.end) - self.sums.first_t.max(w.start)).max(0.0)
                } else {
                    0.0
                };
                WindowStats {
                    window: w.name.clone(),
                    rms: if covered > 0.0 {
                        a.integral_sq.iter().map(|s| (s / covered).sqrt()).collect()
                    } else {
                        vec![f64::NAN; 4]
                    },
                    max_abs: if a.steps > 0 {
                        a.max_abs.to_vec()
                    } else {
                        vec![f64::NAN; 4]
                    },
                    steps: a.steps,
                    covered,
                }
            })
            .collect()
    }

    /// `∫‖τ‖² dt` up to the last step point.
    pub fn effort(&self) -> f64 {
        self.sums.effort
    }

    /// Time of the last step point.
    pub fn last_time(&self) -> f64 {
        self.sums.last_t
    }

    /// The windows observed.
    pub(crate) fn windows(&self) -> &[Window] {
        &self.windows
    }

    /// Whether no step point has been observed yet.
    pub(crate) fn is_fresh(&self) -> bool {
        self.sums.previous.is_none()
    }

    /// Sets the state that observing a sequence of step points leaves (computed elsewhere
    /// by the same [`StepSums::observe`]: the batched kernel's lane-wise metrics).
    pub(crate) fn set_sums(&mut self, sums: StepSums<f64>) {
        self.sums = sums;
    }
}

impl Observer for MetricsObserver {
    /// Records are not used: every metric comes from the step points.
    fn observe(&mut self, _record: &Record) {}

    fn step_metrics(&mut self) -> Option<&mut MetricsObserver> {
        Some(self)
    }

    fn observe_step(&mut self, p: &StepPoint) {
        let e = &p.error;
        self.sums
            .observe(&self.windows, p.t, &[e[0], e[1], e[2], e[3]], p.effort);
    }
}

/// [`MetricsObserver`] for the general loop ([`crate::DynObserver`]): the same trapezoid
/// quadrature of `e²` between step points and maxima at the step points, for `n`
/// coordinates. Its buffers are made in [`Self::new`]; observing allocates nothing.
#[derive(Clone, Debug)]
pub struct DynMetricsObserver {
    windows: Vec<Window>,
    integral_sq: Vec<Vec<f64>>,
    max_abs: Vec<Vec<f64>>,
    steps: Vec<usize>,
    previous_sq: Vec<f64>,
    sq: Vec<f64>,
    previous_t: Option<f64>,
    first_t: f64,
    last_t: f64,
    effort: f64,
}

impl DynMetricsObserver {
    /// An observer for `windows` and `n` coordinates.
    pub fn new(windows: &[Window], n: usize) -> Self {
        Self {
            windows: windows.to_vec(),
            integral_sq: vec![vec![0.0; n]; windows.len()],
            max_abs: vec![vec![0.0; n]; windows.len()],
            steps: vec![0; windows.len()],
            previous_sq: vec![0.0; n],
            sq: vec![0.0; n],
            previous_t: None,
            first_t: f64::NAN,
            last_t: 0.0,
            effort: 0.0,
        }
    }

    /// The statistics gathered so far.
    pub fn stats(&self) -> Vec<WindowStats> {
        let n = self.sq.len();
        self.windows
            .iter()
            .enumerate()
            .map(|(k, w)| {
                let covered = if self.previous_t.is_some() {
                    (self.last_t.min(w.end) - self.first_t.max(w.start)).max(0.0)
                } else {
                    0.0
                };
                WindowStats {
                    window: w.name.clone(),
                    rms: if covered > 0.0 {
                        self.integral_sq[k].iter().map(|s| (s / covered).sqrt()).collect()
                    } else {
                        vec![f64::NAN; n]
                    },
                    max_abs: if self.steps[k] > 0 {
                        self.max_abs[k].clone()
                    } else {
                        vec![f64::NAN; n]
                    },
                    steps: self.steps[k],
                    covered,
                }
            })
            .collect()
    }

    /// `∫‖τ‖² dt` up to the last step point.
    pub fn effort(&self) -> f64 {
        self.effort
    }
}

impl crate::DynObserver for DynMetricsObserver {
    /// Records are not used: every metric comes from the step points.
    fn observe(&mut self, _record: &crate::DynRecord) {}

    fn observe_step(&mut self, p: &crate::DynStepPoint<'_>) {
        let t1 = p.t;
        for (s, e) in self.sq.iter_mut().zip(p.error) {
            *s = e * e;
        }
        match self.previous_t {
            None => self.first_t = t1,
            Some(t0) => {
                for (k, w) in self.windows.iter().enumerate() {
                    if t1 <= w.start || t0 >= w.end {
                        continue;
                    }
                    let (lo, hi) = (t0.max(w.start), t1.min(w.end));
                    let span = t1 - t0;
                    for j in 0..self.sq.len() {
                        let (a, b) = (self.previous_sq[j], self.sq[j]);
                        let at = |t: f64| {
                            if t == t0 {
                                a
                            } else if t == t1 {
                                b
                            } else {
                                a + (b - a) * ((t - t0) / span)
                            }
                        };
                        self.integral_sq[k][j] += 0.5 * (hi - lo) * (at(lo) + at(hi));
                    }
                }
            }
        }
        for (k, w) in self.windows.iter().enumerate() {
            if w.contains(t1) {
                self.steps[k] += 1;
                for (max, e) in self.max_abs[k].iter_mut().zip(p.error) {
                    if e.abs() > *max {
                        *max = e.abs();
                    }
                }
            }
        }
        self.previous_sq.copy_from_slice(&self.sq);
        self.previous_t = Some(t1);
        self.effort = p.effort;
        self.last_t = t1;
    }
}
