//! [`MetricsObserver::observe_step`] for `L` runs at once.
//!
//! The runs of a batch share their step times, so every test on a time (which window a
//! step falls in, where a window boundary clips it) is the same on every lane, and only the
//! sums and maxima are per lane: lane `i` of [`LaneMetrics`] holds, operation for
//! operation, what lane `i`'s own `MetricsObserver` would hold after the same step points.
//! [`LaneMetrics::write_lane`] hands it over (when the lane's run ends).

use crate::sim::lanes::lane::Lanes;
use crate::study::metrics::Accumulator;
use crate::{MetricsObserver, Window};

/// One window's sums and maxima, by lane.
#[derive(Clone, Copy, Debug)]
struct LaneAccumulator<const L: usize> {
    integral_sq: [Lanes<L>; 4],
    max_abs: [Lanes<L>; 4],
    steps: usize,
}

/// The state of `L` metrics observers with the same windows.
#[derive(Clone, Debug)]
pub(crate) struct LaneMetrics<const L: usize> {
    windows: Vec<Window>,
    acc: Vec<LaneAccumulator<L>>,
    previous: Option<(f64, [Lanes<L>; 4])>,
    first_t: f64,
    effort: Lanes<L>,
    last_t: f64,
}

impl<const L: usize> LaneMetrics<L> {
    /// Lane-wise metrics for `observers` (one per lane, the last repeated for lanes beyond
    /// them), if every one is fresh and they all have the same windows.
    pub(crate) fn new(observers: &mut [&mut MetricsObserver]) -> Option<Self> {
        let first = observers.first()?;
        let windows = first.windows().to_vec();
        if observers
            .iter()
            .any(|m| !m.is_fresh() || m.windows() != windows.as_slice())
        {
            return None;
        }
        let zero = Lanes::splat(0.0);
        Some(Self {
            acc: vec![
                LaneAccumulator {
                    integral_sq: [zero; 4],
                    max_abs: [zero; 4],
                    steps: 0,
                };
                windows.len()
            ],
            windows,
            previous: None,
            first_t: f64::NAN,
            effort: zero,
            last_t: 0.0,
        })
    }

    /// [`MetricsObserver::observe_step`] of the step point `(t, error, effort)` on every
    /// lane, with its operations in its order.
    #[cfg_attr(not(debug_assertions), inline(always))]
    pub(crate) fn observe(&mut self, t1: f64, e: &[Lanes<L>; 4], effort: Lanes<L>) {
        let abs = [e[0].abs(), e[1].abs(), e[2].abs(), e[3].abs()];
        let sq = [e[0] * e[0], e[1] * e[1], e[2] * e[2], e[3] * e[3]];
        match self.previous {
            None => self.first_t = t1,
            Some((t0, sq0)) => {
                let half = 0.5 * (t1 - t0);
                let whole = [0, 1, 2, 3].map(|j| half * (sq0[j] + sq[j]));
                for (w, a) in self.windows.iter().zip(self.acc.iter_mut()) {
                    if t1 <= w.start || t0 >= w.end {
                        continue;
                    }
                    if t0 >= w.start && t1 <= w.end {
                        for (sum, add) in a.integral_sq.iter_mut().zip(&whole) {
                            *sum = *sum + *add;
                        }
                        continue;
                    }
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
                        a.integral_sq[j] = a.integral_sq[j] + 0.5 * (hi - lo) * (at(lo) + at(hi));
                    }
                }
            }
        }
        for (w, a) in self.windows.iter().zip(self.acc.iter_mut()) {
            if w.contains(t1) {
                a.steps += 1;
                for (max, v) in a.max_abs.iter_mut().zip(&abs) {
                    let mut out = max.0;
                    for (o, &x) in out.iter_mut().zip(&v.0) {
                        *o = if x > *o { x } else { *o };
                    }
                    *max = Lanes(out);
                }
            }
        }
        self.previous = Some((t1, sq));
        self.effort = effort;
        self.last_t = t1;
    }

    /// Gives lane `i`'s state to `observer` (as if it had observed that lane's step
    /// points itself).
    pub(crate) fn write_lane(&self, i: usize, observer: &mut MetricsObserver) {
        let acc = self.acc.iter().map(|a| Accumulator {
            integral_sq: a.integral_sq.map(|s| s.lane(i)),
            max_abs: a.max_abs.map(|m| m.lane(i)),
            steps: a.steps,
        });
        let previous = self.previous.map(|(t, sq)| (t, sq.map(|s| s.lane(i))));
        observer.set_state(acc, previous, self.first_t, self.effort.lane(i), self.last_t);
    }
}
