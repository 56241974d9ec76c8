//! Actuator limits: what the plant receives from a commanded torque.
//!
//! Saturation clamps each coordinate's torque to `[−limit, limit]`. A rate limit bounds
//! how fast the applied torque changes; it needs sampled-data control
//! (`simulation.sample_period > 0`): at each control sample the applied torque moves from
//! its previous value towards the command by at most `rate_limit · sample_period`, is then
//! saturated, and is held over the sample like the command it replaces. The applied torque
//! before the first sample is 0 (motors start unpowered). With continuous-time control only
//! saturation applies, at every evaluation of the right-hand side (a rate limit would need
//! the applied torque as an extra state, and is refused by validation).
//!
//! Written over slices, so it applies to any number of coordinates.

use crate::Record;

/// Per-coordinate torque limits (N·m) and optional rate limits (N·m/s).
#[derive(Clone, Debug, PartialEq)]
pub struct Actuators {
    /// Saturation limit per coordinate (> 0).
    pub limit: Vec<f64>,
    /// Rate limit per coordinate (> 0), if any.
    pub rate_limit: Option<Vec<f64>>,
}

impl Actuators {
    /// Saturation only: `out[i] = clamp(command[i], −limit[i], limit[i])`.
    #[inline]
    pub fn saturate(&self, command: &[f64], out: &mut [f64]) {
        for i in 0..out.len() {
            let l = self.limit[i];
            out[i] = command[i].clamp(-l, l);
        }
    }

    /// One control sample of length `period`: the applied torque moves from `previous`
    /// towards `command` by at most `rate_limit · period` (when a rate limit is set), then
    /// is saturated.
    #[inline]
    pub fn sample(&self, command: &[f64], previous: &[f64], period: f64, out: &mut [f64]) {
        for i in 0..out.len() {
            let target = match &self.rate_limit {
                Some(r) => {
                    let step = r[i] * period;
                    previous[i] + (command[i] - previous[i]).clamp(-step, step)
                }
                None => command[i],
            };
            let l = self.limit[i];
            out[i] = target.clamp(-l, l);
        }
    }
}

/// Time each coordinate's applied torque differed from the command (saturated or rate
/// limited), and of that the time it sat at its saturation limit, counted over the output
/// records: a record counts for the time to the next record. Runs without limited actuators
/// count nothing.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SaturationObserver {
    limit: [f64; 4],
    last: Option<(f64, [bool; 4], [bool; 4])>,
    time: [f64; 4],
    saturated: [f64; 4],
    total: f64,
}

impl SaturationObserver {
    /// An observer of the saturation limits `limit` (per coordinate; missing entries are
    /// never reached).
    pub fn new(limit: &[f64]) -> Self {
        let mut l = [f64::INFINITY; 4];
        for (a, b) in l.iter_mut().zip(limit) {
            *a = *b;
        }
        Self {
            limit: l,
            ..Self::default()
        }
    }

    /// Time the applied torque differed from the command, per coordinate `θr, θl, θ1, θ2`
    /// (s): saturated or rate limited.
    pub fn time_limited(&self) -> [f64; 4] {
        self.time
    }

    /// Time the applied torque sat at its saturation limit while the command was beyond it,
    /// per coordinate (s); the rest of [`Self::time_limited`] is the rate limit's.
    pub fn time_saturated(&self) -> [f64; 4] {
        self.saturated
    }

    /// The time observed, first to last record (s).
    pub fn time_observed(&self) -> f64 {
        self.total
    }
}

impl crate::Observer for SaturationObserver {
    fn observe(&mut self, r: &Record) {
        if let Some((t0, limited, saturated)) = self.last {
            let dt = r.t - t0;
            self.total += dt;
            for i in 0..4 {
                if limited[i] {
                    self.time[i] += dt;
                }
                if saturated[i] {
                    self.saturated[i] += dt;
                }
            }
        }
        let mut limited = [false; 4];
        let mut saturated = [false; 4];
        if let Some(cmd) = r.tau_cmd {
            for i in 0..4 {
                limited[i] = cmd[i] != r.tau[i];
                saturated[i] = limited[i] && r.tau[i].abs() >= self.limit[i] && cmd[i].abs() > self.limit[i];
            }
        }
        self.last = Some((r.t, limited, saturated));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn saturation_and_rate_limit() {
        let a = Actuators {
            limit: vec![1.0, 2.0],
            rate_limit: Some(vec![10.0, 1000.0]),
        };
        let mut out = [0.0; 2];
        a.saturate(&[5.0, -5.0], &mut out);
        assert_eq!(out, [1.0, -2.0]);
        // Rate: 10 N·m/s over 0.01 s moves by at most 0.1.
        a.sample(&[5.0, -1.5], &[0.5, 0.0], 0.01, &mut out);
        assert_eq!(out, [0.6, -1.5]);
        a.sample(&[5.0, -50.0], &[0.95, 0.0], 0.01, &mut out);
        assert_eq!(out, [1.0, -2.0]);
    }
}
