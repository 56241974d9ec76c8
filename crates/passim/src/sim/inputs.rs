//! Uncertain inputs of the plant: external torques (paper eq. 51) and time-varying
//! parameters (eqs. 52–53). Both are zero before their start time and use absolute time.

use serde::{Deserialize, Serialize};

use crate::{Alpha, Harmonic, Vector4};

/// `[disturbance]` of a scenario: external torques added to the inputs `[τr, τl, τ1, τ2]` from `start` on:
/// `τ_dist(t) = scale · Σ harmonics` per channel.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TorqueDisturbance {
    /// Time the disturbance switches on (s); zero before. Before the horizon when a run
    /// applies it (else it would never act, and the scenario is refused).
    pub start: f64,
    /// Factor on every channel (1 = as written; swept in robustness studies).
    pub scale: f64,
    /// Harmonics on the right wheel (N·m).
    pub tau_r: Vec<Harmonic>,
    /// Harmonics on the left wheel (N·m).
    pub tau_l: Vec<Harmonic>,
    /// Harmonics on joint 1 (N·m).
    pub tau_1: Vec<Harmonic>,
    /// Harmonics on joint 2 (N·m).
    pub tau_2: Vec<Harmonic>,
}

impl Default for TorqueDisturbance {
    fn default() -> Self {
        Self {
            start: 0.0,
            scale: 1.0,
            tau_r: Vec::new(),
            tau_l: Vec::new(),
            tau_1: Vec::new(),
            tau_2: Vec::new(),
        }
    }
}

impl TorqueDisturbance {
    /// The disturbance torque at `t`.
    #[inline]
    pub fn at(&self, t: f64) -> Vector4 {
        if t < self.start {
            return Vector4::zeros();
        }
        let sum = |hs: &[Harmonic]| hs.iter().fold(0.0, |acc, h| acc + self.scale * h.value(t));
        Vector4::new(sum(&self.tau_r), sum(&self.tau_l), sum(&self.tau_1), sum(&self.tau_2))
    }

    /// The channels with their names, for validation and docs.
    pub fn channels(&self) -> [(&'static str, &[Harmonic]); 4] {
        [
            ("tau_r", &self.tau_r),
            ("tau_l", &self.tau_l),
            ("tau_1", &self.tau_1),
            ("tau_2", &self.tau_2),
        ]
    }
}

/// `[perturbation]` of a scenario: time-varying plant parameters; each entry of `α` becomes `nominal + Σ harmonics`
/// from `start` on. The plant's mass matrix uses the current values.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ParameterPerturbation {
    /// Time the perturbation switches on (s). Before the horizon when a run applies it.
    pub start: f64,
    /// Added to `m_p` (kg).
    pub m_p: Vec<Harmonic>,
    /// Added to `m_1` (kg).
    pub m_1: Vec<Harmonic>,
    /// Added to `m_2` (kg).
    pub m_2: Vec<Harmonic>,
    /// Added to `I_p` (kg·m², TOML key `I_p`).
    #[serde(rename = "I_p")]
    pub i_p: Vec<Harmonic>,
    /// Added to `I_1` (kg·m², TOML key `I_1`).
    #[serde(rename = "I_1")]
    pub i_1: Vec<Harmonic>,
    /// Added to `I_2` (kg·m², TOML key `I_2`).
    #[serde(rename = "I_2")]
    pub i_2: Vec<Harmonic>,
    /// Added to `I_2a` (kg·m², TOML key `I_2a`).
    #[serde(rename = "I_2a")]
    pub i_2a: Vec<Harmonic>,
}

impl ParameterPerturbation {
    /// The entries in the order of `α`.
    pub fn channels(&self) -> [(&'static str, &[Harmonic]); 7] {
        [
            ("m_p", &self.m_p),
            ("m_1", &self.m_1),
            ("m_2", &self.m_2),
            ("I_p", &self.i_p),
            ("I_1", &self.i_1),
            ("I_2", &self.i_2),
            ("I_2a", &self.i_2a),
        ]
    }

    /// The plant's `α` at `t`.
    #[inline]
    pub fn apply(&self, nominal: &Alpha, t: f64) -> Alpha {
        if t < self.start {
            return *nominal;
        }
        let mut a = *nominal;
        for (k, (_, hs)) in self.channels().iter().enumerate() {
            for h in hs.iter() {
                a[k] += h.value(t);
            }
        }
        a
    }
}
