//! Physical parameters: the uncertain inertial vector `α` and the known geometry.

use nalgebra::SVector;
use serde::{Deserialize, Serialize};

use crate::ModelError;

/// Number of entries of the inertial parameter vector `α`.
pub const N_ALPHA: usize = 7;

/// The inertial parameter vector `α = [m_p, m_1, m_2, I_p, I_1, I_2, I_2a]`.
///
/// The `paper` model does not use `I_2a`; its regressor column is zero.
pub type Alpha = SVector<f64, N_ALPHA>;

/// Names of the entries of `α`, in order.
pub const ALPHA_NAMES: [&str; N_ALPHA] = ["m_p", "m_1", "m_2", "I_p", "I_1", "I_2", "I_2a"];

/// Every parameter name accepted by [`Parameters::set`], in the order of `docs/model.md`.
pub const PARAMETER_NAMES: [&str; 12] = [
    "m_p", "m_1", "m_2", "I_p", "I_1", "I_2", "I_2a", "r", "D", "l1", "l2", "g",
];

/// All physical parameters of the robot (SI units), `[model.params]` of a scenario. Defaults
/// are the table of `docs/model.md`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Parameters {
    /// Base mass (kg).
    pub m_p: f64,
    /// Arm link 1 mass (kg).
    pub m_1: f64,
    /// Arm link 2 mass (kg).
    pub m_2: f64,
    /// Base yaw inertia about its centre (kg·m²), the paper's `I0` (TOML key `I_p`).
    #[serde(rename = "I_p")]
    pub i_p: f64,
    /// Link 1 inertia about the vertical axis (kg·m², TOML key `I_1`).
    #[serde(rename = "I_1")]
    pub i_1: f64,
    /// Link 2 inertia about its transverse axes (kg·m², TOML key `I_2`).
    #[serde(rename = "I_2")]
    pub i_2: f64,
    /// Link 2 inertia about its own long axis (kg·m², `rigid` model only; TOML key `I_2a`).
    #[serde(rename = "I_2a")]
    pub i_2a: f64,
    /// Wheel radius (m).
    pub r: f64,
    /// Half the distance between the wheels (m, TOML key `D`).
    #[serde(rename = "D")]
    pub d: f64,
    /// Arm link 1 length (m).
    pub l1: f64,
    /// Arm link 2 length (m).
    pub l2: f64,
    /// Gravity (m/s²).
    pub g: f64,
}

impl Default for Parameters {
    fn default() -> Self {
        Self {
            m_p: 12.0,
            m_1: 12.0,
            m_2: 2.0,
            i_p: 1.2,
            i_1: 0.12,
            i_2: 0.12,
            i_2a: 0.0,
            r: 0.1,
            d: 0.25,
            l1: 0.5,
            l2: 0.5,
            g: 9.81,
        }
    }
}

/// The known geometry of the robot (not adapted).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Geometry {
    /// Wheel radius (m).
    pub r: f64,
    /// Half the distance between the wheels (m).
    pub d: f64,
    /// Arm link 1 length (m).
    pub l1: f64,
    /// Arm link 2 length (m).
    pub l2: f64,
    /// Gravity (m/s²).
    pub g: f64,
}

impl Parameters {
    /// The inertial vector `α`.
    pub fn alpha(&self) -> Alpha {
        Alpha::from([self.m_p, self.m_1, self.m_2, self.i_p, self.i_1, self.i_2, self.i_2a])
    }

    /// Replaces the inertial entries by `alpha`.
    pub fn with_alpha(mut self, alpha: &Alpha) -> Self {
        self.m_p = alpha[0];
        self.m_1 = alpha[1];
        self.m_2 = alpha[2];
        self.i_p = alpha[3];
        self.i_1 = alpha[4];
        self.i_2 = alpha[5];
        self.i_2a = alpha[6];
        self
    }

    /// The known geometry.
    pub fn geometry(&self) -> Geometry {
        Geometry {
            r: self.r,
            d: self.d,
            l1: self.l1,
            l2: self.l2,
            g: self.g,
        }
    }

    /// Value of the parameter called `name` (a name of [`PARAMETER_NAMES`]).
    pub fn get(&self, name: &str) -> Option<f64> {
        let mut copy = *self;
        copy.slot(name).map(|v| *v)
    }

    fn slot(&mut self, name: &str) -> Option<&mut f64> {
        Some(match name {
            "m_p" => &mut self.m_p,
            "m_1" => &mut self.m_1,
            "m_2" => &mut self.m_2,
            "I_p" => &mut self.i_p,
            "I_1" => &mut self.i_1,
            "I_2" => &mut self.i_2,
            "I_2a" => &mut self.i_2a,
            "r" => &mut self.r,
            "D" => &mut self.d,
            "l1" => &mut self.l1,
            "l2" => &mut self.l2,
            "g" => &mut self.g,
            _ => return None,
        })
    }

    /// Sets the parameter called `name`; the result is validated.
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), ModelError> {
        let Some(slot) = self.slot(name) else {
            return Err(ModelError::UnknownParameter { name: name.to_string() });
        };
        *slot = value;
        check_one(name, value)
    }

    /// Checks that every parameter is finite and physical: masses and lengths `> 0`,
    /// inertias `≥ 0`, gravity `≥ 0`.
    pub fn validate(&self) -> Result<(), ModelError> {
        for name in PARAMETER_NAMES {
            check_one(name, self.get(name).unwrap_or(f64::NAN))?;
        }
        Ok(())
    }
}

/// The allowed range of each parameter, as text for messages.
pub fn parameter_range(name: &str) -> &'static str {
    match name {
        "I_p" | "I_1" | "I_2" | "I_2a" | "g" => "a finite number >= 0",
        _ => "a finite number > 0",
    }
}

fn check_one(name: &str, value: f64) -> Result<(), ModelError> {
    let ok = value.is_finite()
        && match name {
            "I_p" | "I_1" | "I_2" | "I_2a" | "g" => value >= 0.0,
            _ => value > 0.0,
        };
    if ok {
        Ok(())
    } else {
        Err(ModelError::InvalidParameter {
            name: name.to_string(),
            value,
            allowed: parameter_range(name),
        })
    }
}
