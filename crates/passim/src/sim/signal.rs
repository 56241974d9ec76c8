//! Time signals with analytic derivatives: references, disturbances, perturbations.

use serde::{Deserialize, Serialize};

/// `sin` or `cos`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Wave {
    /// `sin(ω t + φ)`.
    #[default]
    Sin,
    /// `cos(ω t + φ)`.
    Cos,
}

/// One harmonic `a · sin(ω t + φ)` or `a · cos(ω t + φ)`, `t` absolute time: an entry of a
/// signal's `harmonics`, of a disturbance channel or of a perturbation entry.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Harmonic {
    /// Amplitude `a` (the unit of the signal).
    pub amplitude: f64,
    /// Angular frequency `ω` (rad/s).
    pub frequency: f64,
    /// Phase `φ` (rad).
    #[serde(default)]
    pub phase: f64,
    /// `sin` (default) or `cos`.
    #[serde(default)]
    pub wave: Wave,
}

impl Harmonic {
    /// Value, first and second time derivative at `t`.
    #[inline]
    pub fn eval(&self, t: f64) -> (f64, f64, f64) {
        let (s, c) = crate::sin_cos(self.frequency * t + self.phase);
        term_derivatives(self.amplitude, self.frequency, self.wave == Wave::Cos, s, c)
    }

    /// Value at `t`.
    #[inline]
    pub fn value(&self, t: f64) -> f64 {
        let (s, c) = crate::sin_cos(self.frequency * t + self.phase);
        term_value(self.amplitude, self.wave == Wave::Cos, s, c)
    }
}

/// `a sin(ω t + φ)` (or `a cos`, if `cos`) given the oscillator's `(s, c) = (sin, cos)(ω t + φ)`.
/// Every loop's time inputs evaluate a harmonic with this function and
/// [`term_derivatives`] (the oscillator bank of `sim/time_inputs.rs` too, after sharing one
/// `sin_cos` between the harmonics of one `(ω, φ)`), so that they agree bit for bit.
#[inline]
pub(crate) fn term_value(a: f64, cos: bool, s: f64, c: f64) -> f64 {
    a * if cos { c } else { s }
}

/// [`term_value`] and its first two time derivatives (angular frequency `w`).
#[inline]
pub(crate) fn term_derivatives(a: f64, w: f64, cos: bool, s: f64, c: f64) -> (f64, f64, f64) {
    let (val, der) = if cos { (a * c, -a * w * s) } else { (a * s, a * w * c) };
    (val, der, -(w * w * val))
}

/// `offset + rate · t + Σ harmonics` (`reference.theta_1`, `reference.theta_2` of a scenario).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Signal {
    /// Constant term.
    pub offset: f64,
    /// Linear term (unit per second).
    pub rate: f64,
    /// Harmonic terms.
    pub harmonics: Vec<Harmonic>,
}

impl Signal {
    /// Value, first and second time derivative at `t`.
    #[inline]
    pub fn eval(&self, t: f64) -> (f64, f64, f64) {
        let mut out = (self.offset + self.rate * t, self.rate, 0.0);
        for h in &self.harmonics {
            let (f, fd, fdd) = h.eval(t);
            out.0 += f;
            out.1 += fd;
            out.2 += fdd;
        }
        out
    }

    /// Value at `t`.
    #[inline]
    pub fn value(&self, t: f64) -> f64 {
        self.offset + self.rate * t + self.harmonics.iter().map(|h| h.value(t)).sum::<f64>()
    }

    /// Every number of the signal, for validation.
    pub fn numbers(&self) -> impl Iterator<Item = (String, f64)> + '_ {
        [("offset".to_string(), self.offset), ("rate".to_string(), self.rate)]
            .into_iter()
            .chain(self.harmonics.iter().enumerate().flat_map(|(i, h)| {
                [
                    (format!("harmonics[{i}].amplitude"), h.amplitude),
                    (format!("harmonics[{i}].frequency"), h.frequency),
                    (format!("harmonics[{i}].phase"), h.phase),
                ]
            }))
    }
}
