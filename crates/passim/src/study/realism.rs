//! The robot as it really is, for the paper's models and URDF robots alike: the scenario
//! sections `[actuators]`, `[friction]` and `[sensors]` (each applied in the runs that switch
//! it on: `actuators = true`, `friction = true`, `sensors = true`) with every per-coordinate
//! number given as a number for all, an array in coordinate order or a table by coordinate
//! name with `"*"` for the rest ([`PerName`]; the paper's coordinates are `theta_r`,
//! `theta_l`, `theta_1`, `theta_2`, a URDF robot's its joints), and `"urdf"` for a URDF's own
//! `<limit effort>` and `<dynamics damping friction>` ([`PerCoordinate`]); their one
//! validation, which resolves them into the simulation's [`Actuators`], [`Friction`] and
//! [`Sensors`]; the projection box of a robust adaptation by parameter name
//! ([`Robust`]`<PerName>`); and the check of a friction law against RK4's step.

use std::collections::BTreeMap;

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::study::urdf_scenario::PerName;
use crate::{Actuators, Friction, JointLimits, RobotModel, Robust, RobustError, ScenarioError, Sensors};

/// RK4's stability bound on the negative real axis: `|h λ| ≤ 2.785` for a real
/// eigenvalue `λ < 0` of the linearised right-hand side.
pub const RK4_REAL_STABILITY_BOUND: f64 = 2.785;

/// One coordinate's entry of a [`PerCoordinate`] table: a number or `"urdf"`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum CoordinateEntry {
    /// The number given.
    Value(f64),
    /// `"urdf"`: the URDF's value for this joint.
    #[serde(serialize_with = "urdf_text")]
    Urdf,
}

fn urdf_text<S: serde::Serializer>(s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str("urdf")
}

/// A per-coordinate value that may come from the URDF: `"urdf"` (every joint's URDF value),
/// a number, an array in coordinate order, or a table by coordinate name whose entries are
/// numbers or `"urdf"`, with `"*"` for the coordinates not named. `"urdf"` needs a URDF robot.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum PerCoordinate {
    /// `"urdf"` for every joint.
    #[serde(serialize_with = "urdf_text")]
    Urdf,
    /// A number, an array or a table of numbers ([`PerName`]).
    Values(PerName),
    /// A table by coordinate name with `"urdf"` in some entries.
    Named(BTreeMap<String, CoordinateEntry>),
}

const EXPECTING: &str = "\"urdf\", a number, an array of numbers (one per joint, in order) or a table by joint \
                         name of numbers or \"urdf\"";

impl<'de> Deserialize<'de> for CoordinateEntry {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl serde::de::Visitor<'_> for Visitor {
            type Value = CoordinateEntry;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a number or \"urdf\"")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<CoordinateEntry, E> {
                Ok(CoordinateEntry::Value(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<CoordinateEntry, E> {
                Ok(CoordinateEntry::Value(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<CoordinateEntry, E> {
                Ok(CoordinateEntry::Value(v as f64))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<CoordinateEntry, E> {
                if v == "urdf" {
                    Ok(CoordinateEntry::Urdf)
                } else {
                    Err(E::invalid_value(serde::de::Unexpected::Str(v), &self))
                }
            }
        }
        d.deserialize_any(Visitor)
    }
}

impl<'de> Deserialize<'de> for PerCoordinate {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = PerCoordinate;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(EXPECTING)
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<PerCoordinate, E> {
                Ok(PerCoordinate::Values(PerName::All(v)))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<PerCoordinate, E> {
                Ok(PerCoordinate::Values(PerName::All(v as f64)))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<PerCoordinate, E> {
                Ok(PerCoordinate::Values(PerName::All(v as f64)))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<PerCoordinate, E> {
                if v == "urdf" {
                    Ok(PerCoordinate::Urdf)
                } else {
                    Err(E::invalid_value(serde::de::Unexpected::Str(v), &self))
                }
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<PerCoordinate, A::Error> {
                let mut out = Vec::new();
                while let Some(v) = seq.next_element::<f64>()? {
                    out.push(v);
                }
                Ok(PerCoordinate::Values(PerName::List(out)))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<PerCoordinate, A::Error> {
                let mut out = BTreeMap::new();
                while let Some((k, v)) = map.next_entry::<String, CoordinateEntry>()? {
                    out.insert(k, v);
                }
                Ok(PerCoordinate::Named(out))
            }
        }
        d.deserialize_any(Visitor)
    }
}

/// `[actuators]`: limits on the torque the plant receives.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ActuatorSection {
    /// Saturation per coordinate (N·m or N, > 0); `"urdf"`: the joint's `<limit effort>`.
    /// Required by runs with `actuators = true`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub limit: Option<PerCoordinate>,
    /// Rate limit per coordinate (N·m/s or N/s, > 0); needs `simulation.sample_period > 0`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rate_limit: Option<PerName>,
}

/// `[friction]`: viscous and smoothed Coulomb friction in the plant.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FrictionSection {
    /// `b` per coordinate (N·m·s/rad or N·s/m, ≥ 0); `"urdf"`: the joint's `<dynamics
    /// damping>` (0 where there is none). Absent: 0.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub viscous: Option<PerCoordinate>,
    /// `f_c` per coordinate (N·m or N, ≥ 0); `"urdf"`: the joint's `<dynamics friction>` (0
    /// where there is none). Absent: 0.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub coulomb: Option<PerCoordinate>,
    /// `v_s` of `f_c tanh(v / v_s)` per coordinate (rad/s or m/s, > 0).
    pub smoothing: PerName,
}

impl Default for FrictionSection {
    fn default() -> Self {
        Self {
            viscous: None,
            coulomb: None,
            smoothing: PerName::All(0.01),
        }
    }
}

/// `[sensors]`: what the controllers measure (semantics of [`crate::Sensors`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensorSection {
    /// Seed of the noise.
    pub seed: u64,
    /// Factor on every standard deviation (1 = as written; swept in noise studies).
    pub noise_scale: f64,
    /// Position noise standard deviation per coordinate (rad or m, ≥ 0); absent or `[]`: none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub noise_eta: Option<PerName>,
    /// Rate noise standard deviation per coordinate (rad/s or m/s, ≥ 0); absent or `[]`: none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub noise_v: Option<PerName>,
    /// Encoder counts per revolution per coordinate (> 0; a prismatic joint's step is
    /// `2π / counts` metres), if quantized.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub counts_per_rev: Option<PerName>,
    /// Measurement delay in control samples.
    pub delay_samples: usize,
    /// Time constant (s, ≥ 0) of the filtered finite difference the rate is estimated
    /// with; absent: the rate is measured directly.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub velocity_filter: Option<f64>,
}

impl Default for SensorSection {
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

/// The robot the sections are resolved for.
pub(crate) enum Robot<'a> {
    /// A URDF robot: the URDF's limits of each coordinate.
    Urdf(&'a [JointLimits]),
    /// A built-in model (by name): no URDF, messages name the entries of an array by index.
    Model(&'a str),
}

/// The scenario file, its robot's coordinate names (the keys of a table by coordinate) and
/// its robot, for resolution and messages.
pub(crate) struct Coordinates<'a> {
    pub file: &'a str,
    pub names: &'a [String],
    pub robot: Robot<'a>,
}

/// How a value was written, for the key its messages name an entry by.
#[derive(Clone, Copy)]
enum Form {
    All,
    List,
    Named,
}

fn form(p: &PerName) -> Form {
    match p {
        PerName::All(_) => Form::All,
        PerName::List(_) => Form::List,
        PerName::Named(_) => Form::Named,
    }
}

impl Coordinates<'_> {
    fn bad(&self, key: &str, value: String, allowed: String) -> ScenarioError {
        ScenarioError::Invalid {
            file: self.file.to_string(),
            key: key.to_string(),
            value,
            allowed,
        }
    }

    /// `revolute` on a built-in model, "`revolute` or `prismatic`" on a URDF robot.
    fn unit(&self, revolute: &str, prismatic: &str) -> String {
        match self.robot {
            Robot::Urdf(_) => format!("{revolute} or {prismatic}"),
            Robot::Model(_) => revolute.to_string(),
        }
    }

    /// Entry `i` of `key` as messages name it: by joint on a URDF robot; on a built-in
    /// model `key[i]` in an array, `key` for one number, `key.name` in a table.
    fn entry(&self, key: &str, i: usize, form: Form) -> String {
        match (&self.robot, form) {
            (Robot::Model(_), Form::List) => format!("{key}[{i}]"),
            (Robot::Model(_), Form::All) => key.to_string(),
            _ => format!("{key}.{}", self.names[i]),
        }
    }

    /// A list of the wrong length named as the model's scenarios name it.
    fn length(&self, r: Result<Vec<f64>, ScenarioError>) -> Result<Vec<f64>, ScenarioError> {
        match (r, &self.robot) {
            (
                Err(ScenarioError::Length {
                    file,
                    key,
                    entries,
                    needed,
                    ..
                }),
                Robot::Model(model),
            ) => Err(ScenarioError::Length {
                file,
                key,
                entries,
                needed,
                needed_by: format!("model `{model}`"),
                per: "coordinate: θr, θl, θ1, θ2".into(),
            }),
            (r, _) => r,
        }
    }

    /// Each value finite and `> 0` (`strict`) or `≥ 0`.
    fn check(&self, key: &str, v: &[f64], form: Form, strict: bool, unit: &str) -> Result<(), ScenarioError> {
        for (i, x) in v.iter().enumerate() {
            let ok = x.is_finite() && if strict { *x > 0.0 } else { *x >= 0.0 };
            if !ok {
                let allowed = if strict {
                    "a finite number > 0"
                } else {
                    "a finite number >= 0"
                };
                return Err(self.bad(&self.entry(key, i, form), x.to_string(), format!("{allowed} ({unit})")));
            }
        }
        Ok(())
    }

    /// `p` for every coordinate, checked.
    fn per_name(&self, p: &PerName, key: &str, strict: bool, unit: &str) -> Result<Vec<f64>, ScenarioError> {
        let v = self.length(p.resolve(self.names, self.file, key, None))?;
        self.check(key, &v, form(p), strict, unit)?;
        Ok(v)
    }

    /// `p` for every coordinate, checked, with `"urdf"` entries from `urdf` (the value of
    /// coordinate `i`, or what is allowed instead).
    fn per_coordinate(
        &self,
        p: &PerCoordinate,
        key: &str,
        urdf: &dyn Fn(usize) -> Result<f64, String>,
        (strict, unit): (bool, &str),
    ) -> Result<Vec<f64>, ScenarioError> {
        let names = self.names;
        let from_urdf =
            |i: usize| urdf(i).map_err(|allowed| self.bad(&format!("{key}.{}", names[i]), "\"urdf\"".into(), allowed));
        let (v, form) = match p {
            PerCoordinate::Urdf => match self.robot {
                Robot::Model(_) => return Err(self.bad(key, "\"urdf\"".into(), urdf(0).err().unwrap_or_default())),
                Robot::Urdf(_) => ((0..names.len()).map(from_urdf).collect::<Result<_, _>>()?, Form::Named),
            },
            PerCoordinate::Values(p) => (self.length(p.resolve(names, self.file, key, None))?, form(p)),
            PerCoordinate::Named(map) => {
                if let Some(unknown) = map.keys().find(|k| *k != "*" && !names.contains(k)) {
                    return Err(self.bad(
                        &format!("{key}.{unknown}"),
                        format!("`{unknown}`"),
                        format!("one of {}", names.join(", ")),
                    ));
                }
                let rest = map.get("*").copied();
                let v = (0..names.len())
                    .map(|i| match map.get(&names[i]).copied().or(rest) {
                        Some(CoordinateEntry::Value(v)) => Ok(v),
                        Some(CoordinateEntry::Urdf) => from_urdf(i),
                        None => Err(self.bad(
                            &format!("{key}.{}", names[i]),
                            "missing".to_string(),
                            format!("a number for every joint (or \"*\" for the rest): {}", names.join(", ")),
                        )),
                    })
                    .collect::<Result<_, _>>()?;
                (v, Form::Named)
            }
        };
        self.check(key, &v, form, strict, unit)?;
        Ok(v)
    }

    /// The URDF's `pick` of coordinate `i` where a value says `"urdf"`: `what` (`"limit
    /// effort"`, `"dynamics damping"`, …) must be finite and `> 0` (`strict`) or `≥ 0`; a
    /// built-in model has none (`allowed`: what to write instead).
    fn urdf_value<'b>(
        &'b self,
        what: &'static str,
        pick: fn(&JointLimits) -> f64,
        strict: bool,
        allowed: String,
    ) -> impl Fn(usize) -> Result<f64, String> + 'b {
        move |i: usize| {
            let limits = match self.robot {
                Robot::Urdf(limits) => limits,
                Robot::Model(model) => {
                    let takes = format!("\"urdf\" takes each joint's <{what}> and needs a URDF robot");
                    return Err(format!("{allowed}: {takes}; model `{model}` has none"));
                }
            };
            let x = pick(&limits[i]);
            let name = &self.names[i];
            match (x.is_finite() && if strict { x > 0.0 } else { x >= 0.0 }, strict) {
                (true, _) => Ok(x),
                (false, true) => Err(format!(
                    "a limit > 0 (N·m or N): joint `{name}` has no <{what}> in its URDF ({x}); give a number for it"
                )),
                (false, false) => {
                    let (tag, attr) = what.split_once(' ').unwrap_or((what, ""));
                    Err(format!(
                        "a number >= 0: joint `{name}` has <{tag} {attr}=\"{x}\"> in its URDF; give a number for it"
                    ))
                }
            }
        }
    }
}

/// Resolves and validates the sections the runs use (`used`) for the robot of `c`, with
/// `sample_period` (0: continuous) and `horizon` of `[simulation]`; the sections no run
/// uses are only parsed.
pub(crate) fn resolve(
    actuators: &ActuatorSection,
    friction: &FrictionSection,
    sensors: &SensorSection,
    used: Used,
    c: &Coordinates<'_>,
    (sample_period, horizon): (f64, f64),
) -> Result<Resolved, ScenarioError> {
    let n = c.names.len();
    let sampled = sample_period > 0.0;
    let urdf = matches!(c.robot, Robot::Urdf(_));
    let mut out = Resolved::default();
    if used.actuators {
        let Some(limit) = &actuators.limit else {
            let allowed = if urdf {
                "a limit per joint (N·m or N, > 0) or \"urdf\" (each joint's <limit effort>) for runs with \
                 actuators = true"
            } else {
                "a limit per coordinate (N·m, > 0) for runs with actuators = true"
            };
            return Err(c.bad("actuators.limit", "missing".into(), allowed.into()));
        };
        let unit = c.unit("N·m", "N");
        let effort = c.urdf_value(
            "limit effort",
            |l| l.effort,
            true,
            format!("a list of limits per coordinate ({unit}, > 0)"),
        );
        let limit = c.per_coordinate(limit, "actuators.limit", &effort, (true, &unit))?;
        let rate_limit = match &actuators.rate_limit {
            Some(r) => {
                let r = c.per_name(r, "actuators.rate_limit", true, &c.unit("N·m/s", "N/s"))?;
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
        let law = |v: &Option<PerCoordinate>, key: &str, what, pick, unit: String| match v {
            Some(v) => {
                let allowed = format!("a list per coordinate ({unit}, >= 0)");
                c.per_coordinate(v, key, &c.urdf_value(what, pick, false, allowed), (false, &unit))
            }
            None => Ok(vec![0.0; n]),
        };
        let viscous = law(
            &friction.viscous,
            "friction.viscous",
            "dynamics damping",
            |l| l.damping,
            c.unit("N·m·s/rad", "N·s/m"),
        )?;
        let coulomb = law(
            &friction.coulomb,
            "friction.coulomb",
            "dynamics friction",
            |l| l.friction,
            c.unit("N·m", "N"),
        )?;
        let smoothing = c.per_name(&friction.smoothing, "friction.smoothing", true, &c.unit("rad/s", "m/s"))?;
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
        let noise = |p: &Option<PerName>, key: &str, unit: String| -> Result<Vec<f64>, ScenarioError> {
            match p {
                Some(p) if !matches!(p, PerName::List(v) if v.is_empty()) => Ok(c
                    .per_name(p, key, false, &format!("{unit}, a standard deviation"))?
                    .iter()
                    .map(|x| x * s.noise_scale)
                    .collect()),
                _ => Ok(vec![0.0; n]),
            }
        };
        let noise_eta = noise(&s.noise_eta, "sensors.noise_eta", c.unit("rad", "m"))?;
        let noise_v = noise(&s.noise_v, "sensors.noise_v", c.unit("rad/s", "m/s"))?;
        let counts_per_rev = match &s.counts_per_rev {
            Some(p) => Some(c.per_name(p, "sensors.counts_per_rev", true, "counts per revolution")?),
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

/// The library's [`Robust`] for run `r`'s `robust` setting (its box by parameter name): the projection box over the
/// adapted parameters (indices `adapted` of `α`, names `param_names`) is checked against
/// the nominal `alpha0` and widened to all of `α` with `[α₀ₖ, α₀ₖ]` for the parameters that
/// do not adapt (their estimate never moves).
pub(crate) fn resolve_robust(
    robust: &Robust<PerName>,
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
        Robust::Sigma { sigma } => (Robust::Sigma { sigma: *sigma }, None),
        Robust::EMod { sigma } => (Robust::EMod { sigma: *sigma }, None),
        Robust::DeadZone { width } => (Robust::DeadZone { width: *width }, None),
        Robust::Projection { lower, upper } => {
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
