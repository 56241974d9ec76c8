//! The paper scenarios' per-coordinate and per-parameter values written as a URDF
//! scenario writes them ([`PerName`]): a number for every coordinate, an array in the order
//! `θr, θl, θ1, θ2`, or a table by coordinate name (`theta_r`, `theta_l`, `theta_1`,
//! `theta_2`, as the CSV columns) with `"*"` for the rest; `Γ_α` the same by parameter name
//! ([`crate::ALPHA_NAMES`], those of the model). Each resolves to the array the loop uses
//! when it is read, so a scenario serialises (and a sweep addresses it) in array form
//! whichever form the file used.

use std::ops::Deref;

use serde::{Deserialize, Serialize};

use crate::study::table::COORDINATES;
use crate::study::urdf_scenario::PerName;
use crate::ScenarioError;

/// The names a table by coordinate may use: the coordinates and `"*"`.
const COORDINATE_KEYS: [&str; 5] = ["theta_r", "theta_l", "theta_1", "theta_2", "*"];

/// `#[serde(deserialize_with)]` of a per-coordinate value `[θr, θl, θ1, θ2]`: a [`PerName`]
/// resolved by coordinate name. A list of the wrong length, an unknown name and a
/// coordinate a table leaves out are the parser's errors (its message names the key).
pub(crate) fn per_coordinate<'de, D: serde::Deserializer<'de>>(d: D) -> Result<[f64; 4], D::Error> {
    use serde::de::Error;
    let names = COORDINATES.map(String::from);
    let p = PerName::deserialize(d)?;
    match p.resolve(&names, "", "", None) {
        Ok(v) => Ok([v[0], v[1], v[2], v[3]]),
        Err(ScenarioError::Length { entries, .. }) => Err(D::Error::invalid_length(entries, &"an array of length 4")),
        Err(_) => match &p {
            PerName::Named(map) => match map.keys().find(|k| !COORDINATE_KEYS.contains(&k.as_str())) {
                Some(unknown) => Err(D::Error::unknown_field(unknown, &COORDINATE_KEYS)),
                None => {
                    let missing = COORDINATES.iter().find(|n| !map.contains_key(**n)).unwrap_or(&"");
                    Err(D::Error::custom(format!(
                        "missing coordinate `{missing}`: a table by coordinate gives every one of {} or \"*\" for \
                         the rest",
                        COORDINATES.join(", ")
                    )))
                }
            },
            _ => Err(D::Error::custom("a per-coordinate value")),
        },
    }
}

/// Adaptation gains `Γ_α` of a paper scenario, one per parameter of `α` the model uses: in
/// the file a [`PerName`] by parameter name (`m_p, m_1, m_2, I_p, I_1, I_2`, and `I_2a` for
/// model `rigid`), resolved for the model when the scenario is read
/// ([`crate::Scenario::from_toml`]); as a slice, the gains in the order of `α`.
#[derive(Clone, Debug, PartialEq)]
pub struct ParameterGains {
    /// The gains in the order of `α` (empty until a number or table is resolved).
    values: Vec<f64>,
    /// A number or table not yet resolved for the model.
    written: Option<PerName>,
}

impl From<Vec<f64>> for ParameterGains {
    fn from(values: Vec<f64>) -> Self {
        Self { values, written: None }
    }
}

impl Deref for ParameterGains {
    type Target = [f64];
    fn deref(&self) -> &[f64] {
        &self.values
    }
}

impl Serialize for ParameterGains {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match &self.written {
            Some(p) => p.serialize(s),
            None => self.values.serialize(s),
        }
    }
}

impl<'de> Deserialize<'de> for ParameterGains {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Ok(match PerName::deserialize(d)? {
            PerName::List(values) => values.into(),
            p => Self {
                values: Vec::new(),
                written: Some(p),
            },
        })
    }
}

impl ParameterGains {
    /// Resolves a number or table for a model with `n_alpha` parameters (`key` and `file`
    /// name it in messages); a list is left as written (its length is checked with the
    /// other gains).
    ///
    /// # Errors
    /// An unknown parameter name, or one a table without `"*"` leaves out, naming the
    /// parameters of the model.
    pub fn resolve(&mut self, n_alpha: usize, file: &str, key: &str) -> Result<(), ScenarioError> {
        if let Some(p) = self.written.take() {
            let names: Vec<String> = crate::ALPHA_NAMES[..n_alpha.min(crate::N_ALPHA)]
                .iter()
                .map(|n| n.to_string())
                .collect();
            match p.resolve(&names, file, key, None) {
                Ok(v) => self.values = v,
                Err(e) => {
                    self.written = Some(p);
                    return Err(e);
                }
            }
        }
        Ok(())
    }

    /// Whether a number or table is still to be resolved ([`Self::resolve`]).
    pub fn is_resolved(&self) -> bool {
        self.written.is_none()
    }
}
