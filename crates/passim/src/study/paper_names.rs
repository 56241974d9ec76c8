//! The paper scenarios' per-coordinate and per-parameter values written as a URDF
//! scenario writes them ([`PerName`]): a number for every coordinate, an array in the order
//! `θr, θl, θ1, θ2`, or a table by coordinate name (`theta_r`, `theta_l`, `theta_1`,
//! `theta_2`, as the CSV columns) with `"*"` for the rest; `Γ_α` the same by parameter name
//! ([`crate::ALPHA_NAMES`], those of the model), and so the bounds of a `robust`
//! projection. Each resolves to the array the loop uses
//! when the file is read, so a scenario serialises (and a sweep addresses it) in array form
//! whichever form the file used.

use serde::Deserialize;

use crate::study::table::COORDINATES;
use crate::study::urdf_scenario::PerName;
use crate::{Robust, Scenario, ScenarioError};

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

/// `#[serde(deserialize_with)]` of `Γ_α`: an array as written; a number or a table by
/// parameter name, whose names depend on the model, is left empty here and resolved by
/// [`resolve_parameter_names`] ([`crate::Scenario::from_toml`] does), or else refused by
/// the length check of the gains.
pub(crate) fn per_parameter<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
    Ok(listed(PerName::deserialize(d)?))
}

/// `#[serde(deserialize_with)]` of `robust`: its projection bounds as [`per_parameter`].
pub(crate) fn robust<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<Robust>, D::Error> {
    Ok(Some(match Robust::<PerName>::deserialize(d)? {
        Robust::Sigma { sigma } => Robust::Sigma { sigma },
        Robust::EMod { sigma } => Robust::EMod { sigma },
        Robust::DeadZone { width } => Robust::DeadZone { width },
        Robust::Projection { lower, upper } => Robust::Projection {
            lower: listed(lower),
            upper: listed(upper),
        },
    }))
}

/// An array as written; a number or a table, left for [`resolve_parameter_names`].
fn listed(p: PerName) -> Vec<f64> {
    match p {
        PerName::List(v) => v,
        PerName::All(_) | PerName::Named(_) => Vec::new(),
    }
}

/// Resolves every run's `Γ_α` and `robust` projection bounds that `text` (the file `file`,
/// read into `sc`) writes as a number or a table by parameter name, over the parameters of
/// the scenario's model.
///
/// # Errors
/// A name that is not a parameter of the model, or one a table without `"*"` leaves out,
/// naming the key (`run[2].controller.gamma_alpha.I_2a`, `run[2].controller.robust.lower.m_1`)
/// and the model's parameters.
pub(crate) fn resolve_parameter_names(sc: &mut Scenario, text: &str, file: &str) -> Result<(), ScenarioError> {
    let names: Vec<String> = crate::ALPHA_NAMES[..sc.model.name.n_alpha()]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let mut doc: Option<Option<toml::Value>> = None;
    for (i, r) in sc.runs.iter_mut().enumerate() {
        let Some((gains, robust)) = r.controller.adaptation_mut() else {
            continue;
        };
        let mut slots = vec![("gamma_alpha", gains)];
        if let Some(Robust::Projection { lower, upper }) = robust {
            slots.extend([("robust.lower", lower), ("robust.upper", upper)]);
        }
        for (key, slot) in slots.into_iter().filter(|(_, s)| s.is_empty()) {
            let Some(value) = doc.get_or_insert_with(|| toml::from_str(text).ok()) else {
                return Ok(());
            };
            let written = value
                .get("run")
                .and_then(|r| r.get(i))
                .and_then(|r| r.get("controller"))
                .and_then(|c| key.split('.').try_fold(c, |v, k| v.get(k)))
                .filter(|w| !w.is_array())
                .and_then(|w| PerName::deserialize(w.clone()).ok());
            if let Some(p) = written {
                *slot = p.resolve(&names, file, &format!("run[{i}].controller.{key}"), None)?;
            }
        }
    }
    Ok(())
}
