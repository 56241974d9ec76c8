//! The robot as it really is: the scenario sections `[actuators]`, `[friction]` and
//! `[sensors]` (each applied in the runs that switch it on: `actuators = true`,
//! `friction = true`, `sensors = true`), their validation, and the simulation settings
//! they become ([`crate::Actuators`], [`crate::Friction`], [`crate::Sensors`]).

use serde::{Deserialize, Serialize};

use crate::study::scenario::ScenarioError;

/// Where the torque limits come from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum EffortLimits {
    /// One limit per coordinate (N·m).
    PerCoordinate(Vec<f64>),
    /// `"urdf"`: each joint's `<limit effort>` (URDF robots only).
    Named(LimitSource),
}

/// A named source of limits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LimitSource {
    /// The URDF's `<limit effort>`.
    Urdf,
}

/// `[actuators]`: limits on the torque the plant receives.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct ActuatorSection {
    /// Saturation per coordinate (N·m, > 0), or `"urdf"`; required by runs with
    /// `actuators = true`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub limit: Option<EffortLimits>,
    /// Rate limit per coordinate (N·m/s, > 0); needs `simulation.sample_period > 0`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rate_limit: Option<Vec<f64>>,
}

/// `[friction]`: viscous and smoothed Coulomb friction in the plant.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FrictionSection {
    /// `b` per coordinate (N·m·s/rad, ≥ 0).
    pub viscous: Vec<f64>,
    /// `f_c` per coordinate (N·m, ≥ 0).
    pub coulomb: Vec<f64>,
    /// `v_s` of `f_c tanh(v / v_s)` (rad/s, > 0).
    pub smoothing: f64,
}

impl Default for FrictionSection {
    fn default() -> Self {
        Self {
            viscous: Vec::new(),
            coulomb: Vec::new(),
            smoothing: 0.01,
        }
    }
}

/// `[sensors]`: what the controllers measure.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensorSection {
    /// Seed of the noise.
    pub seed: u64,
    /// Factor on every standard deviation (1 = as written; swept in noise studies).
    pub noise_scale: f64,
    /// Position noise standard deviation per coordinate (rad, ≥ 0); empty = none.
    pub noise_eta: Vec<f64>,
    /// Rate noise standard deviation per coordinate (rad/s, ≥ 0); empty = none.
    pub noise_v: Vec<f64>,
    /// Encoder counts per revolution per coordinate (> 0), if quantized.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub counts_per_rev: Option<Vec<f64>>,
    /// Measurement delay in control samples.
    pub delay_samples: usize,
    /// Time constant (s, ≥ 0) of the filtered finite difference the rate is estimated
    /// with; absent: the rate is measured directly.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub velocity_filter: Option<f64>,
}

/// The realism sections of a scenario and where they are used, for validation.
pub(crate) struct RealismCheck<'a> {
    pub file: &'a str,
    pub actuators: &'a ActuatorSection,
    pub friction: &'a FrictionSection,
    pub sensors: &'a SensorSection,
    /// Whether some run switches each section on.
    pub used: [bool; 3],
    /// Coordinates of the model.
    pub n: usize,
    /// The model's name, for messages.
    pub model: &'a str,
    /// `simulation.sample_period`.
    pub sample_period: f64,
    /// `simulation.horizon`.
    pub horizon: f64,
}

impl RealismCheck<'_> {
    fn bad(&self, key: &str, value: String, allowed: &str) -> ScenarioError {
        ScenarioError::Invalid {
            file: self.file.to_string(),
            key: key.to_string(),
            value,
            allowed: allowed.to_string(),
        }
    }

    fn length(&self, key: &str, entries: usize) -> Result<(), ScenarioError> {
        if entries == self.n {
            return Ok(());
        }
        Err(ScenarioError::Length {
            file: self.file.to_string(),
            key: key.to_string(),
            entries,
            needed: self.n,
            needed_by: format!("model `{}`", self.model),
            per: "coordinate: θr, θl, θ1, θ2".into(),
        })
    }

    /// Each entry finite and `> 0` (`strict`) or `≥ 0`, and one per coordinate.
    fn list(&self, key: &str, v: &[f64], strict: bool, unit: &str) -> Result<(), ScenarioError> {
        self.length(key, v.len())?;
        for (i, x) in v.iter().enumerate() {
            let ok = x.is_finite() && if strict { *x > 0.0 } else { *x >= 0.0 };
            if !ok {
                let allowed = if strict {
                    "a finite number > 0"
                } else {
                    "a finite number >= 0"
                };
                return Err(self.bad(&format!("{key}[{i}]"), x.to_string(), &format!("{allowed} ({unit})")));
            }
        }
        Ok(())
    }

    /// Checks every section some run uses (an unused section is only parsed).
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let sampled = self.sample_period > 0.0;
        if self.used[0] {
            match &self.actuators.limit {
                None => {
                    return Err(self.bad(
                        "actuators.limit",
                        "missing".into(),
                        "a limit per coordinate (N·m, > 0) for runs with actuators = true",
                    ))
                }
                Some(EffortLimits::Named(LimitSource::Urdf)) => {
                    return Err(self.bad(
                        "actuators.limit",
                        "\"urdf\"".into(),
                        &format!(
                            "a list of limits per coordinate (N·m, > 0): \"urdf\" takes each joint's <limit effort> \
                             and needs a URDF robot; model `{}` has none",
                            self.model
                        ),
                    ))
                }
                Some(EffortLimits::PerCoordinate(v)) => self.list("actuators.limit", v, true, "N·m")?,
            }
            if let Some(r) = &self.actuators.rate_limit {
                self.list("actuators.rate_limit", r, true, "N·m/s")?;
                if !sampled {
                    return Err(self.bad(
                        "actuators.rate_limit",
                        format!("{r:?}"),
                        "no rate limit with continuous-time control: set simulation.sample_period > 0 \
                         (the limit applies once per control sample)",
                    ));
                }
            }
        }
        if self.used[1] {
            let f = self.friction;
            self.list("friction.viscous", &f.viscous, false, "N·m·s/rad")?;
            self.list("friction.coulomb", &f.coulomb, false, "N·m")?;
            if !(f.smoothing.is_finite() && f.smoothing > 0.0) {
                return Err(self.bad(
                    "friction.smoothing",
                    f.smoothing.to_string(),
                    "a finite number > 0 (rad/s)",
                ));
            }
        }
        if self.used[2] {
            let s = self.sensors;
            if !sampled {
                return Err(self.bad(
                    "simulation.sample_period",
                    self.sample_period.to_string(),
                    "a sample period > 0 for runs with sensors = true (noise is drawn once per control sample)",
                ));
            }
            if !(s.noise_scale.is_finite() && s.noise_scale >= 0.0) {
                return Err(self.bad("sensors.noise_scale", s.noise_scale.to_string(), "a finite number >= 0"));
            }
            if !s.noise_eta.is_empty() {
                self.list("sensors.noise_eta", &s.noise_eta, false, "rad, a standard deviation")?;
            }
            if !s.noise_v.is_empty() {
                self.list("sensors.noise_v", &s.noise_v, false, "rad/s, a standard deviation")?;
            }
            if let Some(c) = &s.counts_per_rev {
                self.list("sensors.counts_per_rev", c, true, "counts per revolution")?;
            }
            let samples = self.horizon / self.sample_period;
            if s.delay_samples as f64 > samples.min(1e6) {
                return Err(self.bad(
                    "sensors.delay_samples",
                    s.delay_samples.to_string(),
                    &format!(
                        "at most the {} control samples of the horizon (and at most 1e6)",
                        samples.min(1e6).floor()
                    ),
                ));
            }
            if s.seed > i64::MAX as u64 {
                return Err(self.bad(
                    "sensors.seed",
                    s.seed.to_string(),
                    &format!("an integer from 0 to {}", i64::MAX),
                ));
            }
            if let Some(tf) = s.velocity_filter {
                if !(tf.is_finite() && tf >= 0.0) {
                    return Err(self.bad(
                        "sensors.velocity_filter",
                        tf.to_string(),
                        "a finite time constant >= 0 (s)",
                    ));
                }
            }
        }
        Ok(())
    }
}

impl ActuatorSection {
    /// The simulation's actuators (limits per coordinate only; see validation).
    pub fn actuators(&self) -> Option<crate::Actuators> {
        match &self.limit {
            Some(EffortLimits::PerCoordinate(v)) => Some(crate::Actuators {
                limit: v.clone(),
                rate_limit: self.rate_limit.clone(),
            }),
            _ => None,
        }
    }
}

impl FrictionSection {
    /// The simulation's friction.
    pub fn friction(&self) -> crate::Friction {
        crate::Friction {
            viscous: self.viscous.clone(),
            coulomb: self.coulomb.clone(),
            smoothing: vec![self.smoothing; self.viscous.len()],
        }
    }
}

impl Default for SensorSection {
    fn default() -> Self {
        Self {
            seed: 0,
            noise_scale: 1.0,
            noise_eta: Vec::new(),
            noise_v: Vec::new(),
            counts_per_rev: None,
            delay_samples: 0,
            velocity_filter: None,
        }
    }
}

impl SensorSection {
    /// The simulation's sensors for `n` coordinates (empty noise lists are zeros).
    pub fn sensors(&self, n: usize) -> crate::Sensors {
        let or_zeros = |v: &Vec<f64>| {
            if v.is_empty() {
                vec![0.0; n]
            } else {
                v.iter().map(|x| x * self.noise_scale).collect()
            }
        };
        crate::Sensors {
            seed: self.seed,
            noise_eta: or_zeros(&self.noise_eta),
            noise_v: or_zeros(&self.noise_v),
            counts_per_rev: self.counts_per_rev.clone(),
            delay_samples: self.delay_samples,
            velocity_filter: self.velocity_filter,
        }
    }
}
