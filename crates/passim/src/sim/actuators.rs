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
/// count nothing. One entry per coordinate of the limits it is made with; it observes the
/// paper loop's records ([`crate::Observer`]) and the general loop's
/// ([`crate::DynObserver`]) alike.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SaturationObserver {
    limit: Vec<f64>,
    /// Time of the last record, if any.
    last: Option<f64>,
    /// Whether each coordinate was limited / saturated at the last record.
    limited: Vec<bool>,
    saturated: Vec<bool>,
    time: Vec<f64>,
    time_saturated: Vec<f64>,
    total: f64,
}

impl SaturationObserver {
    /// An observer of the saturation limits `limit` (one per coordinate observed).
    pub fn new(limit: &[f64]) -> Self {
        let n = limit.len();
        Self {
            limit: limit.to_vec(),
            last: None,
            limited: vec![false; n],
            saturated: vec![false; n],
            time: vec![0.0; n],
            time_saturated: vec![0.0; n],
            total: 0.0,
        }
    }

    /// Time the applied torque differed from the command, per coordinate (s): saturated
    /// or rate limited.
    pub fn time_limited(&self) -> &[f64] {
        &self.time
    }

    /// Time the applied torque sat at its saturation limit while the command was beyond it,
    /// per coordinate (s); the rest of [`Self::time_limited`] is the rate limit's.
    pub fn time_saturated(&self) -> &[f64] {
        &self.time_saturated
    }

    /// The time observed, first to last record (s).
    pub fn time_observed(&self) -> f64 {
        self.total
    }

    /// One record at `t`: applied torque `tau(i)`, command `cmd(i)` (`None`: not limited).
    fn record(&mut self, t: f64, tau: impl Fn(usize) -> f64, cmd: Option<&dyn Fn(usize) -> f64>) {
        if let Some(t0) = self.last {
            let dt = t - t0;
            self.total += dt;
            for i in 0..self.limit.len() {
                if self.limited[i] {
                    self.time[i] += dt;
                }
                if self.saturated[i] {
                    self.time_saturated[i] += dt;
                }
            }
        }
        for i in 0..self.limit.len() {
            let (limited, saturated) = match cmd {
                Some(cmd) => {
                    let (c, a) = (cmd(i), tau(i));
                    let limited = c != a;
                    (limited, limited && a.abs() >= self.limit[i] && c.abs() > self.limit[i])
                }
                None => (false, false),
            };
            self.limited[i] = limited;
            self.saturated[i] = saturated;
        }
        self.last = Some(t);
    }
}

impl crate::Observer for SaturationObserver {
    fn observe(&mut self, r: &Record) {
        let cmd = r.tau_cmd.map(|c| move |i: usize| c[i]);
        self.record(r.t, |i| r.tau[i], cmd.as_ref().map(|c| c as &dyn Fn(usize) -> f64));
    }
}

impl crate::DynObserver for SaturationObserver {
    fn observe(&mut self, r: &crate::DynRecord) {
        let cmd = r.tau_cmd.as_ref().map(|c| move |i: usize| c[i]);
        self.record(r.t, |i| r.tau[i], cmd.as_ref().map(|c| c as &dyn Fn(usize) -> f64));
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
