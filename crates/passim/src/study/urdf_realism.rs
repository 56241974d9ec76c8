//! The robot as it really is, for URDF scenarios: `[actuators]`, `[friction]` and
//! `[sensors]` with every per-coordinate number given by joint name (as the rest of a URDF
//! scenario, [`PerName`]), the URDF's own `<limit effort>` and `<dynamics damping
//! friction>` where the file says `"urdf"`, their validation, and the robust adaptation
//! of the `apbc` controller with its projection box given by parameter name. The
//! semantics are those of the paper's scenarios (`study/realism.rs`, `docs/scenario.md`).

use std::collections::BTreeMap;

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::study::urdf_scenario::PerName;
use crate::{Actuators, Friction, RobotModel, Robust, RobustError, ScenarioError, Sensors, UrdfRobot};

/// RK4's stability bound on the negative real axis: `|h λ| ≤ 2.785` for a real
/// eigenvalue `λ < 0` of the linearised right-hand side.
pub const RK4_REAL_STABILITY_BOUND: f64 = 2.785;

/// One joint's entry of a [`UrdfValues`] table: a number or `"urdf"`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum UrdfEntry {
    /// The number given.
    Value(f64),
    /// `"urdf"`: the URDF's value for this joint.
    #[serde(serialize_with = "urdf_text")]
    Urdf,
}

fn urdf_text<S: serde::Serializer>(s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str("urdf")
}

/// A per-joint value that may come from the URDF: `"urdf"` (every joint's URDF value), a
/// number, an array in coordinate order, or a table by joint name whose entries are numbers
/// or `"urdf"`, with `"*"` for the joints not named.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum UrdfValues {
    /// `"urdf"` for every joint.
    #[serde(serialize_with = "urdf_text")]
    Urdf,
    /// A number, an array or a table of numbers ([`PerName`]).
    Values(PerName),
    /// A table by joint name with `"urdf"` in some entries.
    Named(BTreeMap<String, UrdfEntry>),
}

const EXPECTING: &str = "\"urdf\", a number, an array of numbers (one per joint, in order) or a table by joint \
                         name of numbers or \"urdf\"";

impl<'de> Deserialize<'de> for UrdfEntry {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl serde::de::Visitor<'_> for Visitor {
            type Value = UrdfEntry;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a number or \"urdf\"")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<UrdfEntry, E> {
                Ok(UrdfEntry::Value(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<UrdfEntry, E> {
                Ok(UrdfEntry::Value(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<UrdfEntry, E> {
                Ok(UrdfEntry::Value(v as f64))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<UrdfEntry, E> {
                if v == "urdf" {
                    Ok(UrdfEntry::Urdf)
                } else {
                    Err(E::invalid_value(serde::de::Unexpected::Str(v), &self))
                }
            }
        }
        d.deserialize_any(Visitor)
    }
}

impl<'de> Deserialize<'de> for UrdfValues {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = UrdfValues;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(EXPECTING)
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<UrdfValues, E> {
                Ok(UrdfValues::Values(PerName::All(v)))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<UrdfValues, E> {
                Ok(UrdfValues::Values(PerName::All(v as f64)))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<UrdfValues, E> {
                Ok(UrdfValues::Values(PerName::All(v as f64)))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<UrdfValues, E> {
                if v == "urdf" {
                    Ok(UrdfValues::Urdf)
                } else {
                    Err(E::invalid_value(serde::de::Unexpected::Str(v), &self))
                }
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<UrdfValues, A::Error> {
                let mut out = Vec::new();
                while let Some(v) = seq.next_element::<f64>()? {
                    out.push(v);
                }
                Ok(UrdfValues::Values(PerName::List(out)))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<UrdfValues, A::Error> {
                let mut out = BTreeMap::new();
                while let Some((k, v)) = map.next_entry::<String, UrdfEntry>()? {
                    out.insert(k, v);
                }
                Ok(UrdfValues::Named(out))
            }
        }
        d.deserialize_any(Visitor)
    }
}

impl UrdfValues {
    /// The values for `names` in order: `urdf[i]` where the entry is `"urdf"`, `default`
    /// for a table's joints neither named nor covered by `"*"` (`None`: each must be).
    ///
    /// # Errors
    /// As [`PerName::resolve`]; `urdf` gives `Err(message)` for a joint whose URDF value is
    /// missing, reported at `key.joint`.
    pub fn resolve(
        &self,
        names: &[String],
        file: &str,
        key: &str,
        default: Option<f64>,
        urdf: &dyn Fn(usize) -> Result<f64, String>,
    ) -> Result<Vec<f64>, ScenarioError> {
        let from_urdf = |i: usize| {
            urdf(i).map_err(|allowed| ScenarioError::Invalid {
                file: file.to_string(),
                key: format!("{key}.{}", names[i]),
                value: "\"urdf\"".into(),
                allowed,
            })
        };
        match self {
            Self::Urdf => (0..names.len()).map(from_urdf).collect(),
            Self::Values(p) => p.resolve(names, file, key, default),
            Self::Named(map) => {
                if let Some(unknown) = map.keys().find(|k| *k != "*" && !names.contains(k)) {
                    return Err(ScenarioError::Invalid {
                        file: file.to_string(),
                        key: format!("{key}.{unknown}"),
                        value: format!("`{unknown}`"),
                        allowed: format!("one of {}", names.join(", ")),
                    });
                }
                let rest = map.get("*").copied().or(default.map(UrdfEntry::Value));
                (0..names.len())
                    .map(|i| match map.get(&names[i]).copied().or(rest) {
                        Some(UrdfEntry::Value(v)) => Ok(v),
                        Some(UrdfEntry::Urdf) => from_urdf(i),
                        None => Err(ScenarioError::Invalid {
                            file: file.to_string(),
                            key: format!("{key}.{}", names[i]),
                            value: "missing".to_string(),
                            allowed: format!("a number for every joint (or \"*\" for the rest): {}", names.join(", ")),
                        }),
                    })
                    .collect()
            }
        }
    }
}

/// `[actuators]` of a URDF scenario.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct UrdfActuatorSection {
    /// Saturation by joint (N·m or N, > 0); `"urdf"`: the joint's `<limit effort>`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub limit: Option<UrdfValues>,
    /// Rate limit by joint (N·m/s or N/s, > 0); needs `simulation.sample_period > 0`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rate_limit: Option<PerName>,
}

/// `[friction]` of a URDF scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct UrdfFrictionSection {
    /// `b` by joint (N·m·s/rad or N·s/m, ≥ 0); `"urdf"`: the joint's `<dynamics damping>`
    /// (0 where there is none). Absent: 0.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub viscous: Option<UrdfValues>,
    /// `f_c` by joint (N·m or N, ≥ 0); `"urdf"`: the joint's `<dynamics friction>` (0
    /// where there is none). Absent: 0.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub coulomb: Option<UrdfValues>,
    /// `v_s` of `f_c tanh(v / v_s)` by joint (rad/s or m/s, > 0).
    pub smoothing: PerName,
}

impl Default for UrdfFrictionSection {
    fn default() -> Self {
        Self {
            viscous: None,
            coulomb: None,
            smoothing: PerName::All(0.01),
        }
    }
}

/// `[sensors]` of a URDF scenario (semantics of [`crate::Sensors`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct UrdfSensorSection {
    /// Seed of the noise.
    pub seed: u64,
    /// Factor on every standard deviation.
    pub noise_scale: f64,
    /// Position noise standard deviation by joint (rad or m, ≥ 0); absent: none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub noise_eta: Option<PerName>,
    /// Rate noise standard deviation by joint (rad/s or m/s, ≥ 0); absent: none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub noise_v: Option<PerName>,
    /// Encoder counts per revolution by joint (> 0; a prismatic joint's step is
    /// `2π / counts` metres), if quantized.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub counts_per_rev: Option<PerName>,
    /// Measurement delay in control samples.
    pub delay_samples: usize,
    /// Time constant (s, ≥ 0) of the filtered finite-difference rate; absent: the rate is
    /// measured directly.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub velocity_filter: Option<f64>,
}

impl Default for UrdfSensorSection {
    fn default() -> Self {
        Self {
            seed: 0,
            noise_scale: 1.0,
            noise_eta: None,
            noise_v: None,
            counts_per_rev: None,
            delay_samples: 0,
            velocity_filter: None,
        }
    }
}

/// `robust = { kind = …, … }` of a URDF scenario's `apbc` controller: as [`Robust`], with
/// the projection box given by parameter name (`"<body>.<parameter>"`, e.g.
/// `"arm_7_link.m"`, `"*"` for the rest) or as an array over the adapted parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
#[non_exhaustive]
pub enum UrdfRobust {
    /// `kind = "sigma"`.
    Sigma {
        /// Leakage `σ` (≥ 0).
        sigma: f64,
    },
    /// `kind = "e-mod"`.
    EMod {
        /// Leakage factor `σ` (≥ 0).
        sigma: f64,
    },
    /// `kind = "dead-zone"`.
    DeadZone {
        /// Width of the dead zone on `‖s‖` (> 0, below the divergence bound).
        width: f64,
    },
    /// `kind = "projection"`: one bound per adapted parameter (those of `adapt_bodies`
    /// with `Γ_α > 0`).
    Projection {
        /// Lower bounds.
        lower: PerName,
        /// Upper bounds.
        upper: PerName,
    },
}

/// Whether some run switches each section on.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Used {
    pub actuators: bool,
    pub friction: bool,
    pub sensors: bool,
}

/// What the realism sections resolve to (each `None` where no run uses it).
#[derive(Clone, Debug, Default)]
pub(crate) struct Resolved {
    pub actuators: Option<Actuators>,
    pub friction: Option<Friction>,
    pub sensors: Option<Sensors>,
}

struct Ctx<'a> {
    file: &'a str,
    names: &'a [String],
}

impl Ctx<'_> {
    fn bad(&self, key: &str, value: String, allowed: String) -> ScenarioError {
        ScenarioError::Invalid {
            file: self.file.to_string(),
            key: key.to_string(),
            value,
            allowed,
        }
    }

    /// Each value finite and `> 0` (`strict`) or `≥ 0`, reported at `key.joint`.
    fn check(&self, key: &str, v: &[f64], strict: bool, unit: &str) -> Result<(), ScenarioError> {
        for (x, name) in v.iter().zip(self.names) {
            let ok = x.is_finite() && if strict { *x > 0.0 } else { *x >= 0.0 };
            if !ok {
                let allowed = if strict {
                    "a finite number > 0"
                } else {
                    "a finite number >= 0"
                };
                return Err(self.bad(&format!("{key}.{name}"), x.to_string(), format!("{allowed} ({unit})")));
            }
        }
        Ok(())
    }

    fn per_joint(&self, p: &PerName, key: &str, strict: bool, unit: &str) -> Result<Vec<f64>, ScenarioError> {
        let v = p.resolve(self.names, self.file, key, None)?;
        self.check(key, &v, strict, unit)?;
        Ok(v)
    }
}

/// Resolves and validates the sections the runs use (`used`) for `robot` (coordinate
/// names `names`), with `sample_period` (0: continuous) and `horizon` of `[simulation]`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn resolve(
    actuators: &UrdfActuatorSection,
    friction: &UrdfFrictionSection,
    sensors: &UrdfSensorSection,
    used: Used,
    robot: &UrdfRobot,
    names: &[String],
    file: &str,
    (sample_period, horizon): (f64, f64),
) -> Result<Resolved, ScenarioError> {
    let c = Ctx { file, names };
    let limits = robot.limits();
    let sampled = sample_period > 0.0;
    let mut out = Resolved::default();
    if used.actuators {
        let Some(limit) = &actuators.limit else {
            return Err(c.bad(
                "actuators.limit",
                "missing".into(),
                "a limit per joint (N·m or N, > 0) or \"urdf\" (each joint's <limit effort>) for runs with \
                 actuators = true"
                    .into(),
            ));
        };
        let effort = |i: usize| {
            let e = limits[i].effort;
            if e.is_finite() && e > 0.0 {
                Ok(e)
            } else {
                Err(format!(
                    "a limit > 0 (N·m or N): joint `{}` has no <limit effort> in its URDF ({e}); give a number for it",
                    names[i]
                ))
            }
        };
        let limit = limit.resolve(names, file, "actuators.limit", None, &effort)?;
        c.check("actuators.limit", &limit, true, "N·m or N")?;
        let rate_limit = match &actuators.rate_limit {
            Some(r) => {
                let r = c.per_joint(r, "actuators.rate_limit", true, "N·m/s or N/s")?;
                if !sampled {
                    return Err(c.bad(
                        "actuators.rate_limit",
                        format!("{r:?}"),
                        "no rate limit with continuous-time control: set simulation.sample_period > 0 (the \
                         limit applies once per control sample)"
                            .into(),
                    ));
                }
                Some(r)
            }
            None => None,
        };
        out.actuators = Some(Actuators { limit, rate_limit });
    }
    if used.friction {
        let from = |what: &'static str, pick: fn(&crate::JointLimits) -> f64| {
            move |i: usize| {
                let x = pick(&limits[i]);
                if x.is_finite() && x >= 0.0 {
                    Ok(x)
                } else {
                    Err(format!(
                        "a number >= 0: joint `{}` has <dynamics {what}=\"{x}\"> in its URDF; give a number for it",
                        names[i]
                    ))
                }
            }
        };
        let zeros = || vec![0.0; names.len()];
        let viscous = match &friction.viscous {
            Some(v) => v.resolve(names, file, "friction.viscous", None, &from("damping", |l| l.damping))?,
            None => zeros(),
        };
        c.check("friction.viscous", &viscous, false, "N·m·s/rad or N·s/m")?;
        let coulomb = match &friction.coulomb {
            Some(v) => v.resolve(names, file, "friction.coulomb", None, &from("friction", |l| l.friction))?,
            None => zeros(),
        };
        c.check("friction.coulomb", &coulomb, false, "N·m or N")?;
        let smoothing = c.per_joint(&friction.smoothing, "friction.smoothing", true, "rad/s or m/s")?;
        out.friction = Some(Friction {
            viscous,
            coulomb,
            smoothing,
        });
    }
    if used.sensors {
        let s = sensors;
        if !sampled {
            return Err(c.bad(
                "simulation.sample_period",
                sample_period.to_string(),
                "a sample period > 0 for runs with sensors = true (noise is drawn once per control sample)".into(),
            ));
        }
        if !(s.noise_scale.is_finite() && s.noise_scale >= 0.0) {
            return Err(c.bad(
                "sensors.noise_scale",
                s.noise_scale.to_string(),
                "a finite number >= 0".into(),
            ));
        }
        let noise = |p: &Option<PerName>, key: &str, unit: &str| -> Result<Vec<f64>, ScenarioError> {
            match p {
                Some(p) => Ok(c
                    .per_joint(p, key, false, unit)?
                    .iter()
                    .map(|x| x * s.noise_scale)
                    .collect()),
                None => Ok(vec![0.0; names.len()]),
            }
        };
        let noise_eta = noise(&s.noise_eta, "sensors.noise_eta", "rad or m, a standard deviation")?;
        let noise_v = noise(&s.noise_v, "sensors.noise_v", "rad/s or m/s, a standard deviation")?;
        let counts_per_rev = match &s.counts_per_rev {
            Some(p) => Some(c.per_joint(p, "sensors.counts_per_rev", true, "counts per revolution")?),
            None => None,
        };
        let samples = (horizon / sample_period).min(1e6);
        if s.delay_samples as f64 > samples {
            return Err(c.bad(
                "sensors.delay_samples",
                s.delay_samples.to_string(),
                format!(
                    "at most the {} control samples of the horizon (and at most 1e6)",
                    samples.floor()
                ),
            ));
        }
        if s.seed > i64::MAX as u64 {
            return Err(c.bad(
                "sensors.seed",
                s.seed.to_string(),
                format!("an integer from 0 to {}", i64::MAX),
            ));
        }
        if let Some(tf) = s.velocity_filter.filter(|tf| !(tf.is_finite() && *tf >= 0.0)) {
            return Err(c.bad(
                "sensors.velocity_filter",
                tf.to_string(),
                "a finite time constant >= 0 (s)".into(),
            ));
        }
        out.sensors = Some(Sensors {
            seed: s.seed,
            noise_eta,
            noise_v,
            counts_per_rev,
            delay_samples: s.delay_samples,
            velocity_filter: s.velocity_filter,
        });
    }
    Ok(out)
}

/// The library's [`Robust`] for run `r`'s `robust` setting: the projection box over the
/// adapted parameters (indices `adapted` of `α`, names `param_names`) is checked against
/// the nominal `alpha0` and widened to all of `α` with `[α₀ₖ, α₀ₖ]` for the parameters that
/// do not adapt (their estimate never moves).
pub(crate) fn resolve_robust(
    robust: &UrdfRobust,
    adapted: &[usize],
    param_names: &[String],
    alpha0: &DVector<f64>,
    divergence_bound: f64,
    file: &str,
    key: &str,
) -> Result<Robust, ScenarioError> {
    let names: Vec<String> = adapted.iter().map(|&k| param_names[k].clone()).collect();
    let a0: Vec<f64> = adapted.iter().map(|&k| alpha0[k]).collect();
    let (robust, bounds) = match robust {
        UrdfRobust::Sigma { sigma } => (Robust::Sigma { sigma: *sigma }, None),
        UrdfRobust::EMod { sigma } => (Robust::EMod { sigma: *sigma }, None),
        UrdfRobust::DeadZone { width } => (Robust::DeadZone { width: *width }, None),
        UrdfRobust::Projection { lower, upper } => {
            let lower = lower.resolve(&names, file, &format!("{key}.lower"), None)?;
            let upper = upper.resolve(&names, file, &format!("{key}.upper"), None)?;
            (
                Robust::Projection {
                    lower: lower.clone(),
                    upper: upper.clone(),
                },
                Some((lower, upper)),
            )
        }
    };
    // Messages name a bound by parameter: `lower[3]` becomes `lower.arm_7_link.Ixx`.
    let named = |k: &str| match k.split_once('[') {
        Some((head, idx)) => idx
            .trim_end_matches(']')
            .parse::<usize>()
            .ok()
            .and_then(|i| names.get(i))
            .map_or(k.to_string(), |n| format!("{head}.{n}")),
        None => k.to_string(),
    };
    match robust.validate(&a0, divergence_bound) {
        Ok(()) => {}
        Err(RobustError::OutOfRange { key: k, value, allowed }) => {
            let allowed = names
                .iter()
                .enumerate()
                .fold(allowed, |a, (i, n)| a.replace(&format!("[{i}]"), &format!(".{n}")));
            return Err(ScenarioError::Invalid {
                file: file.to_string(),
                key: format!("{key}.{}", named(&k)),
                value: value.to_string(),
                allowed,
            });
        }
        Err(e) => {
            return Err(ScenarioError::Invalid {
                file: file.to_string(),
                key: key.to_string(),
                value: "?".into(),
                allowed: e.to_string(),
            })
        }
    }
    Ok(match bounds {
        Some((lower, upper)) => {
            let (mut lo, mut hi): (Vec<f64>, Vec<f64>) =
                (alpha0.iter().copied().collect(), alpha0.iter().copied().collect());
            for (j, &k) in adapted.iter().enumerate() {
                lo[k] = lower[j];
                hi[k] = upper[j];
            }
            Robust::Projection { lower: lo, upper: hi }
        }
        None => robust,
    })
}

/// The coordinates whose friction is too steep for RK4 at `step`: `(i, ratio)` with
/// `ratio = step · slope_i · (D⁻¹)_ii > RK4_REAL_STABILITY_BOUND`, `slope_i = b_i +
/// f_c,i / v_s,i` ([`Friction::slope_at_rest`]) and `1 / (D⁻¹)_ii` the inertia coordinate
/// `i` shows when the others move freely (at most `D_ii`). `d` is `D` at the state the
/// check is made for. A singular `D` is reported as every coordinate being fine (the run's
/// own checks catch it).
pub fn stiff_friction(friction: &Friction, d: &DMatrix<f64>, step: f64) -> Vec<(usize, f64)> {
    let Some(inv) = d.clone().cholesky().map(|c| c.inverse()) else {
        return Vec::new();
    };
    (0..d.nrows())
        .filter_map(|i| {
            let ratio = step * friction.slope_at_rest(i) * inv[(i, i)];
            (ratio > RK4_REAL_STABILITY_BOUND).then_some((i, ratio))
        })
        .collect()
}

/// One warning line per coordinate of [`stiff_friction`], naming it by `names`; `inertia`
/// gives `D` at the initial state.
pub(crate) fn stiff_friction_warnings(
    friction: &Friction,
    d: &DMatrix<f64>,
    step: f64,
    names: &[String],
    file: &str,
) -> Vec<String> {
    let inv = d.clone().cholesky().map(|c| c.inverse());
    stiff_friction(friction, d, step)
        .into_iter()
        .map(|(i, ratio)| {
            let inertia = inv.as_ref().map_or(f64::NAN, |m| 1.0 / m[(i, i)]);
            format!(
                "{file}: friction of `{}` is stiff for RK4: step {step} s × slope b + f_c/v_s = {:.4} over the \
                 inertia {:.4e} it shows at the initial state = {:.4} > {RK4_REAL_STABILITY_BOUND} (RK4's \
                 real-axis stability bound); its rate may oscillate and grow until the divergence checks stop \
                 the run: lower simulation.step, raise friction.smoothing or lower the friction",
                names.get(i).map_or("?", String::as_str),
                friction.slope_at_rest(i),
                inertia,
                ratio
            )
        })
        .collect()
}

/// `D` of `robot` at the pose `base`, `eta` with the parameters `alpha`.
pub(crate) fn inertia_at<M: RobotModel>(
    robot: &M,
    base: &[f64; 3],
    eta: &[f64],
    alpha: &nalgebra::OVector<f64, M::P>,
) -> DMatrix<f64>
where
    nalgebra::DefaultAllocator: nalgebra::allocator::Allocator<M::N>
        + nalgebra::allocator::Allocator<M::P>
        + nalgebra::allocator::Allocator<M::N, M::N>
        + nalgebra::allocator::Allocator<M::N, M::P>
        + nalgebra::allocator::Allocator<M::P, M::N>,
{
    let nd = robot.n();
    let mut e = nalgebra::OVector::<f64, M::N>::zeros_generic(nd, nalgebra::Const::<1>);
    for (a, b) in e.iter_mut().zip(eta) {
        *a = *b;
    }
    let mut pose = robot.empty_pose();
    robot.set_pose(base, &e, &mut pose);
    let mut ws = robot.workspace();
    let v = nalgebra::OVector::<f64, M::N>::zeros_generic(nd, nalgebra::Const::<1>);
    let mut d = nalgebra::OMatrix::<f64, M::N, M::N>::zeros_generic(nd, nd);
    robot.inertia(&mut ws, &pose, alpha, &v, &mut d);
    DMatrix::from_iterator(d.nrows(), d.ncols(), d.iter().copied())
}
