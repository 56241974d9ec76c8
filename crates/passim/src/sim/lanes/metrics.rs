//! [`MetricsObserver`]'s step sums for `L` runs at once.
//!
//! The runs of a batch share their step times, so every test on a time (which window a
//! step falls in, where a window boundary clips it) is the same on every lane, and only the
//! sums and maxima are per lane: [`StepSums::observe`] over [`Lanes`] is the scalar
//! observer's own code, so lane `i` holds what lane `i`'s `MetricsObserver` would hold
//! after the same step points. [`LaneMetrics::write_lane`] hands it over (when the lane's
//! run ends).

use crate::sim::lanes::lane::Lanes;
use crate::study::metrics::{Accumulator, StepSums, StepValue};
use crate::{MetricsObserver, Window};

impl<const L: usize> StepValue for Lanes<L> {
    #[cfg_attr(not(debug_assertions), inline(always))]
    fn zero() -> Self {
        Lanes::splat(0.0)
    }
    #[cfg_attr(not(debug_assertions), inline(always))]
    fn abs(self) -> Self {
        Lanes::abs(self)
    }
    #[cfg_attr(not(debug_assertions), inline(always))]
    fn raised_to(self, v: Self) -> Self {
        let mut out = self.0;
        for (o, &x) in out.iter_mut().zip(&v.0) {
            *o = if x > *o { x } else { *o };
        }
        Lanes(out)
    }
}

/// The state of `L` metrics observers with the same windows.
#[derive(Clone, Debug)]
pub(crate) struct LaneMetrics<const L: usize> {
    windows: Vec<Window>,
    sums: StepSums<Lanes<L>>,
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
        Some(Self {
            sums: StepSums::new(windows.len()),
            windows,
        })
    }

    /// [`MetricsObserver::observe_step`] of the step point `(t, error, effort)` on every
    /// lane.
    #[cfg_attr(not(debug_assertions), inline(always))]
    pub(crate) fn observe(&mut self, t: f64, e: &[Lanes<L>; 4], effort: Lanes<L>) {
        self.sums.observe(&self.windows, t, e, effort);
    }

    /// Gives lane `i`'s state to `observer` (as if it had observed that lane's step
    /// points itself).
    pub(crate) fn write_lane(&self, i: usize, observer: &mut MetricsObserver) {
        let s = &self.sums;
        observer.set_sums(StepSums {
            acc: s
                .acc
                .iter()
                .map(|a| Accumulator {
                    integral_sq: a.integral_sq.map(|x| x.lane(i)),
                    max_abs: a.max_abs.map(|m| m.lane(i)),
                    steps: a.steps,
                })
                .collect(),
            previous: s.previous.map(|(t, sq)| (t, sq.map(|x| x.lane(i)))),
            first_t: s.first_t,
            effort: s.effort.lane(i),
            last_t: s.last_t,
        });
    }
}
