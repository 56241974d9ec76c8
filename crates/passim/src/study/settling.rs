//! Settling times: when each coordinate's error enters a band `|e| < tolerance` for good.
//!
//! A coordinate counts as settled at `t_s` when `|e|` is below the tolerance at every
//! step point from `t_s` to the end of the run **and** the run goes on for at least the
//! dwell time after `t_s`. Without the dwell, the end of the run would fake it: an error
//! that leaves the band periodically would "settle" at its last entry before the horizon.
//!
//! One observer for both loops: the paper's four coordinates ([`Observer`]) and a URDF
//! robot's `n` ([`DynObserver`]).

use crate::{DynObserver, DynRecord, DynStepPoint, Observer, Record, StepPoint};

/// Settling of one coordinate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Settling {
    /// In the band from `t` (a step point) to the end of the run, which came at least
    /// the dwell time later.
    Settled {
        /// Settling time (s).
        t: f64,
    },
    /// Outside the band at the end, or back inside for less than the dwell time.
    NotSettled {
        /// When the error last entered the band, if it is inside at the end (s).
        last_entry: Option<f64>,
    },
}

impl Settling {
    /// The settling time, if settled.
    pub fn time(&self) -> Option<f64> {
        match self {
            Self::Settled { t } => Some(*t),
            Self::NotSettled { .. } => None,
        }
    }
}

/// Finds the [`Settling`] of each coordinate's error from the integrator's step points
/// ([`Observer::observe_step`], [`DynObserver::observe_step`]). Meaningless for a run
/// that diverged: report nothing then.
#[derive(Clone, Debug)]
pub struct SettlingObserver {
    tolerance: f64,
    dwell: f64,
    /// Time of the first step point of the current stay in the band (`None`: outside),
    /// per coordinate.
    entry: Vec<Option<f64>>,
    last_t: Option<f64>,
}

impl SettlingObserver {
    /// Band `|e| < tolerance` (rad), held for at least `dwell` (s), on the paper's four
    /// coordinates.
    pub fn new(tolerance: f64, dwell: f64) -> Self {
        Self::with_coordinates(tolerance, dwell, 4)
    }

    /// As [`Self::new`], on `n` coordinates (a URDF robot's).
    pub fn with_coordinates(tolerance: f64, dwell: f64, n: usize) -> Self {
        Self {
            tolerance,
            dwell,
            entry: vec![None; n],
            last_t: None,
        }
    }

    /// The settling of each coordinate, in coordinate order (the paper's `[r, l, 1, 2]`),
    /// given the step points seen so far as the whole run.
    pub fn settling(&self) -> Vec<Settling> {
        self.entry
            .iter()
            .map(|&entry| match (entry, self.last_t) {
                (Some(t), Some(end)) if end - t >= self.dwell => Settling::Settled { t },
                (entry, _) => Settling::NotSettled { last_entry: entry },
            })
            .collect()
    }

    /// One step point: time `t` and the error of each coordinate.
    pub fn observe_errors(&mut self, t: f64, error: &[f64]) {
        for (entry, e) in self.entry.iter_mut().zip(error) {
            if e.abs() < self.tolerance {
                entry.get_or_insert(t);
            } else {
                *entry = None;
            }
        }
        self.last_t = Some(t);
    }
}

impl Observer for SettlingObserver {
    /// Records are not used: settling comes from the step points.
    fn observe(&mut self, _record: &Record) {}

    fn observe_step(&mut self, p: &StepPoint) {
        self.observe_errors(p.t, p.error.as_slice());
    }
}

impl DynObserver for SettlingObserver {
    /// Records are not used: settling comes from the step points.
    fn observe(&mut self, _record: &DynRecord) {}

    fn observe_step(&mut self, p: &DynStepPoint<'_>) {
        self.observe_errors(p.t, p.error);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Vector4;

    fn run(points: &[(f64, f64)], tol: f64, dwell: f64) -> Settling {
        let mut o = SettlingObserver::new(tol, dwell);
        for &(t, e) in points {
            Observer::observe_step(
                &mut o,
                &StepPoint {
                    t,
                    error: Vector4::new(e, 0.0, 0.0, 0.0),
                    effort: 0.0,
                },
            );
        }
        o.settling()[0]
    }

    /// An error that leaves the band every 6.3 s and enters it last 2.44 s before the
    /// horizon: "stays below to the end" alone would call that settled at its last entry.
    #[test]
    fn periodic_excursions_do_not_settle() {
        let points: Vec<(f64, f64)> = (0..=3000)
            .map(|k| {
                let t = k as f64 * 0.01;
                // Out of the band for 0.2 s every 6.3 s, the last time ending at 27.56 s.
                let phase = (t - 27.56).rem_euclid(6.3);
                (t, if phase > 6.1 { 0.05 } else { 0.001 })
            })
            .collect();
        let s = run(&points, 0.01, 5.0);
        assert_eq!(s.time(), None);
        let Settling::NotSettled { last_entry: Some(t) } = s else {
            panic!("{s:?}")
        };
        assert!((t - 27.56).abs() < 0.011, "{t}");
        // With a dwell shorter than the last stay it does settle there.
        assert!((run(&points, 0.01, 2.0).time().unwrap() - 27.56).abs() < 0.011);
    }

    #[test]
    fn settles_at_first_point_of_final_stay() {
        let points: Vec<(f64, f64)> = (0..=100)
            .map(|k| (k as f64 * 0.1, if k < 23 { 1.0 } else { 0.0 }))
            .collect();
        let s = run(&points, 0.01, 5.0);
        assert!((s.time().unwrap() - 2.3).abs() < 1e-12, "{s:?}");
    }

    #[test]
    fn a_run_that_ends_right_after_entering_has_not_settled() {
        // Diverged (or short) runs: the band entered 0.001 s before the last point.
        let s = run(&[(0.0, 1.0), (0.001, 0.0)], 0.01, 5.0);
        assert_eq!(
            s,
            Settling::NotSettled {
                last_entry: Some(0.001)
            }
        );
        let s = run(&[(0.0, 0.0)], 0.01, 5.0);
        assert_eq!(s.time(), None);
        assert_eq!(run(&[], 0.01, 0.0), Settling::NotSettled { last_entry: None });
    }

    #[test]
    fn counts_every_coordinate_of_a_wide_robot() {
        let mut o = SettlingObserver::with_coordinates(0.01, 1.0, 6);
        let zeros = [0.0; 6];
        for k in 0..=30 {
            let t = k as f64 * 0.1;
            // Coordinate j leaves the band for the last time at step j.
            let e: Vec<f64> = (0..6).map(|j| if k <= j { 1.0 } else { 0.0 }).collect();
            DynObserver::observe_step(
                &mut o,
                &DynStepPoint {
                    t,
                    error: &e,
                    effort: 0.0,
                    eta: &zeros,
                    v: &zeros,
                    eta_d: &zeros,
                    v_d: &zeros,
                },
            );
        }
        let s = o.settling();
        assert_eq!(s.len(), 6);
        for (j, s) in s.iter().enumerate() {
            approx::assert_abs_diff_eq!(s.time().unwrap(), (j + 1) as f64 * 0.1, epsilon = 1e-12);
        }
    }

    #[test]
    fn outside_at_the_end_is_not_settled() {
        let s = run(&[(0.0, 0.0), (10.0, 0.0), (10.1, 0.02)], 0.01, 5.0);
        assert_eq!(s, Settling::NotSettled { last_entry: None });
    }
}
