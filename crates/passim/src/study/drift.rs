//! How the adaptive estimates move over a run: the drift of `‖α̂‖` and `‖τ̂_p‖` (the
//! textbook failure of pure adaptive integrators under noise and bounded disturbances,
//! Ioannou & Sun ch. 8) and the bursts of tracking error that come with it.

use crate::{Observer, Record};

/// Least-squares line through `(t, y)` points, accumulated without storing them.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Line {
    n: f64,
    st: f64,
    sy: f64,
    stt: f64,
    sty: f64,
}

impl Line {
    fn add(&mut self, t: f64, y: f64) {
        self.n += 1.0;
        self.st += t;
        self.sy += y;
        self.stt += t * t;
        self.sty += t * y;
    }

    /// The slope; NaN with fewer than two distinct times.
    fn slope(&self) -> f64 {
        let d = self.n * self.stt - self.st * self.st;
        if self.n < 2.0 || d <= 0.0 {
            f64::NAN
        } else {
            (self.n * self.sty - self.st * self.sy) / d
        }
    }
}

/// Observes the records of a run from `from` (s) on: the drift rate of `‖α̂‖` and of
/// `‖τ̂_p‖` (least-squares slopes over the records at `t ≥ from`, 1/s times their units),
/// their largest values, and the largest tracking error `‖e‖` with its time. A run without
/// estimates (not `apbc`) reports NaN for them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriftObserver {
    from: f64,
    alpha: Line,
    tau: Line,
    alpha_first: f64,
    alpha_last: f64,
    alpha_max: f64,
    tau_max: f64,
    error_max: (f64, f64),
}

impl DriftObserver {
    /// An observer that fits the drift over `t ≥ from`.
    pub fn new(from: f64) -> Self {
        Self {
            from,
            alpha: Line::default(),
            tau: Line::default(),
            alpha_first: f64::NAN,
            alpha_last: f64::NAN,
            alpha_max: f64::NAN,
            tau_max: f64::NAN,
            error_max: (0.0, f64::NAN),
        }
    }

    /// Slope of `‖α̂(t)‖` over `t ≥ from` (units of `α̂` per second).
    pub fn alpha_hat_drift(&self) -> f64 {
        self.alpha.slope()
    }

    /// Slope of `‖τ̂_p(t)‖` over `t ≥ from` (N·m/s).
    pub fn tau_hat_drift(&self) -> f64 {
        self.tau.slope()
    }

    /// `‖α̂‖` at the first and the last record at `t ≥ from`.
    pub fn alpha_hat_span(&self) -> (f64, f64) {
        (self.alpha_first, self.alpha_last)
    }

    /// Largest `‖α̂‖` and `‖τ̂_p‖` over the whole run.
    pub fn maxima(&self) -> (f64, f64) {
        (self.alpha_max, self.tau_max)
    }

    /// Largest `‖e‖` over `t ≥ from` and its time.
    pub fn largest_error(&self) -> (f64, f64) {
        self.error_max
    }
}

impl DriftObserver {
    /// One record at `t` with `‖α̂‖`, `‖τ̂_p‖` (where the run has them) and `‖e‖`, for a
    /// reader that takes the norms itself (over the adapted parameters only, say).
    pub fn observe_norms(&mut self, t: f64, alpha_hat: Option<f64>, tau_hat: Option<f64>, error: f64) {
        self.add(t, alpha_hat, tau_hat, error);
    }

    /// `‖e‖` of a URDF robot's record from `from` on (0 before, where it does not count).
    fn error_norm(&self, r: &crate::DynRecord) -> f64 {
        if r.t >= self.from {
            (0..r.eta.len()).map(|i| r.error(i).powi(2)).sum::<f64>().sqrt()
        } else {
            0.0
        }
    }

    fn add(&mut self, t: f64, alpha_hat: Option<f64>, tau_hat: Option<f64>, error: f64) {
        let fmax = |m: f64, x: f64| if m.is_nan() || x > m { x } else { m };
        if let Some(n) = alpha_hat {
            self.alpha_max = fmax(self.alpha_max, n);
            if t >= self.from {
                self.alpha.add(t, n);
                if self.alpha_first.is_nan() {
                    self.alpha_first = n;
                }
                self.alpha_last = n;
            }
        }
        if let Some(n) = tau_hat {
            self.tau_max = fmax(self.tau_max, n);
            if t >= self.from {
                self.tau.add(t, n);
            }
        }
        if t >= self.from && (self.error_max.1.is_nan() || error > self.error_max.0) {
            self.error_max = (error, t);
        }
    }
}

impl Observer for DriftObserver {
    fn observe(&mut self, r: &Record) {
        let d = &r.diagnostics;
        let e = if r.t >= self.from { r.error().norm() } else { 0.0 };
        self.add(r.t, d.alpha_hat.map(|a| a.norm()), d.tau_hat.map(|a| a.norm()), e);
    }
}

/// A [`DriftObserver`] of a URDF robot's run whose `‖α̂‖` is taken over the adapted
/// parameters only ([`crate::UrdfScenario::adapted_parameters`]): the hundreds of
/// parameters a tree has but does not adapt would hide the drift of the few it does.
#[derive(Clone, Debug)]
pub struct AdaptedDrift {
    /// The drift of the norms.
    pub drift: DriftObserver,
    /// The indices into `α` the norm of `α̂` is taken over.
    pub adapted: Vec<usize>,
}

impl crate::DynObserver for AdaptedDrift {
    fn observe(&mut self, r: &crate::DynRecord) {
        let alpha = r
            .alpha_hat
            .as_ref()
            .map(|v| self.adapted.iter().map(|&k| v[k] * v[k]).sum::<f64>().sqrt());
        let tau = r.tau_hat.as_ref().map(|a| a.norm());
        self.drift.observe_norms(r.t, alpha, tau, self.drift.error_norm(r));
    }
}

impl crate::DynObserver for DriftObserver {
    fn observe(&mut self, r: &crate::DynRecord) {
        let e = self.error_norm(r);
        self.add(
            r.t,
            r.alpha_hat.as_ref().map(|a| a.norm()),
            r.tau_hat.as_ref().map(|a| a.norm()),
            e,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slope_of_a_line_is_exact() {
        let mut l = Line::default();
        for k in 0..100 {
            let t = k as f64 * 0.1;
            l.add(t, 3.0 - 0.25 * t);
        }
        assert!((l.slope() + 0.25).abs() < 1e-12);
        assert!(Line::default().slope().is_nan());
    }
}
