//! Tracking metrics of a run: RMS and max |e| per joint over time windows, and the
//! control effort `∫‖τ‖² dt`, all from the integrator's steps.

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

/// Per-joint statistics of `e = η − η_d` over one window, in `[r, l, 1, 2]` order,
/// computed from the integration steps (see [`MetricsObserver`]).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WindowStats {
    /// The window's name.
    pub window: String,
    /// Root mean square of `e` over the part of the window the run covered:
    /// `sqrt(∫e² dt / covered)`; `NaN` when the run covered none of it.
    pub rms: [f64; 4],
    /// Largest `|e|` at a step point in the window; `NaN` when there is none.
    pub max_abs: [f64; 4],
    /// Step points in the window.
    pub steps: usize,
    /// Length of the part of the window the run covered (s): the window's length for a
    /// run that completed, less for one that diverged inside it.
    pub covered: f64,
}

#[derive(Clone, Copy, Debug, Default)]
struct Accumulator {
    integral_sq: [f64; 4],
    max_abs: [f64; 4],
    steps: usize,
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
    acc: Vec<Accumulator>,
    previous: Option<(f64, [f64; 4])>,
    first_t: f64,
    effort: f64,
    last_t: f64,
}

impl MetricsObserver {
    /// An observer for `windows`.
    pub fn new(windows: &[Window]) -> Self {
        Self {
            windows: windows.to_vec(),
            acc: vec![Accumulator::default(); windows.len()],
            previous: None,
            first_t: f64::NAN,
            effort: 0.0,
            last_t: 0.0,
        }
    }

    /// The statistics gathered so far.
    pub fn stats(&self) -> Vec<WindowStats> {
        self.windows
            .iter()
            .zip(&self.acc)
            .map(|(w, a)| {
                // The covered part of the window, from the ends of the run: exact, where a
                // sum of step lengths would carry rounding.
                let covered = if self.previous.is_some() {
                    (self.last_t.min(w.end) - self.first_t.max(w.start)).max(0.0)
                } else {
                    0.0
                };
                WindowStats {
                    window: w.name.clone(),
                    rms: if covered > 0.0 {
                        a.integral_sq.map(|s| (s / covered).sqrt())
                    } else {
                        [f64::NAN; 4]
                    },
                    max_abs: if a.steps > 0 { a.max_abs } else { [f64::NAN; 4] },
                    steps: a.steps,
                    covered,
                }
            })
            .collect()
    }

    /// `∫‖τ‖² dt` up to the last step point.
    pub fn effort(&self) -> f64 {
        self.effort
    }

    /// Time of the last step point.
    pub fn last_time(&self) -> f64 {
        self.last_t
    }
}

impl Observer for MetricsObserver {
    /// Records are not used: every metric comes from the step points.
    fn observe(&mut self, _record: &Record) {}

    fn observe_step(&mut self, p: &StepPoint) {
        let e = &p.error;
        let abs = [e[0].abs(), e[1].abs(), e[2].abs(), e[3].abs()];
        let sq = [e[0] * e[0], e[1] * e[1], e[2] * e[2], e[3] * e[3]];
        let t1 = p.t;
        match self.previous {
            None => self.first_t = t1,
            Some((t0, sq0)) => {
                // The step's trapezoid, shared by every window that holds the whole step.
                let half = 0.5 * (t1 - t0);
                let whole = [0, 1, 2, 3].map(|j| half * (sq0[j] + sq[j]));
                for (w, a) in self.windows.iter().zip(self.acc.iter_mut()) {
                    if t1 <= w.start || t0 >= w.end {
                        continue;
                    }
                    if t0 >= w.start && t1 <= w.end {
                        for (sum, add) in a.integral_sq.iter_mut().zip(&whole) {
                            *sum += add;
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
                        a.integral_sq[j] += 0.5 * (hi - lo) * (at(lo) + at(hi));
                    }
                }
            }
        }
        for (w, a) in self.windows.iter().zip(self.acc.iter_mut()) {
            if w.contains(t1) {
                a.steps += 1;
                // Step points are finite (a non-finite state ends the run first).
                for (max, v) in a.max_abs.iter_mut().zip(&abs) {
                    if *v > *max {
                        *max = *v;
                    }
                }
            }
        }
        self.previous = Some((t1, sq));
        self.effort = p.effort;
        self.last_t = t1;
    }
}
