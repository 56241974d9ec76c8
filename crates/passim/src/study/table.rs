//! The columns of a run's output table: their names and each [`Record`]'s values, in one
//! place, so that the CSV of `passim run` and every other reader of the records (the
//! Python bindings) agree column for column.
//!
//! The columns are `t`, `η`, `η_d`, `e = η − η_d`, `τ`, the base pose `x, y, θ`, `v`,
//! `v_d`, `τ_dist`, then what the controller exposes (`s`, `α̂`, `τ̂_p`, the Lyapunov
//! function) and the accumulated effort.

use crate::{Record, ALPHA_NAMES};

/// Suffixes of the reduced coordinates `[θr, θl, θ1, θ2]` in column names.
pub const JOINTS: [&str; 4] = ["r", "l", "1", "2"];

/// Names of the reduced coordinates in column names.
pub const COORDINATES: [&str; 4] = ["theta_r", "theta_l", "theta_1", "theta_2"];

/// The column names of a run whose first record is `first` (the optional columns are
/// those the controller exposes, so they follow from any record of the run; a run
/// without records has only the fixed columns).
pub fn columns(first: Option<&Record>) -> Vec<String> {
    let mut h: Vec<String> = vec!["t".into()];
    h.extend(COORDINATES.iter().map(|s| s.to_string()));
    h.extend(COORDINATES.iter().map(|s| format!("{s}_d")));
    h.extend(JOINTS.iter().map(|j| format!("e_{j}")));
    h.extend(JOINTS.iter().map(|j| format!("tau_{j}")));
    h.extend(["x", "y", "theta"].map(String::from));
    h.extend(JOINTS.iter().map(|j| format!("omega_{j}")));
    h.extend(JOINTS.iter().map(|j| format!("omega_{j}_d")));
    h.extend(JOINTS.iter().map(|j| format!("tau_dist_{j}")));
    if first.is_some_and(|r| r.diagnostics.s.is_some()) {
        h.extend(JOINTS.iter().map(|j| format!("s_{j}")));
    }
    if first.is_some_and(|r| r.diagnostics.alpha_hat.is_some()) {
        h.extend(ALPHA_NAMES.iter().map(|n| format!("alpha_hat_{n}")));
    }
    if first.is_some_and(|r| r.diagnostics.tau_hat.is_some()) {
        h.extend(JOINTS.iter().map(|j| format!("tau_hat_{j}")));
    }
    if first.is_some_and(|r| r.lyapunov.is_some()) {
        h.push("lyapunov".into());
    }
    h.push("effort".into());
    h
}

/// Sends the values of `r`, in the order of [`columns`], to `field`; stops at the first
/// error `field` returns.
pub fn try_values<E>(r: &Record, mut field: impl FnMut(f64) -> Result<(), E>) -> Result<(), E> {
    field(r.t)?;
    let e = r.error();
    for v in r.eta.iter().chain(r.eta_d.iter()).chain(e.iter()).chain(r.tau.iter()) {
        field(*v)?;
    }
    for v in [r.q[0], r.q[1], r.q[2]] {
        field(v)?;
    }
    for v in r.v.iter().chain(r.v_d.iter()).chain(r.tau_dist.iter()) {
        field(*v)?;
    }
    for v in r.diagnostics.s.iter().flat_map(|s| s.iter()) {
        field(*v)?;
    }
    for v in r.diagnostics.alpha_hat.iter().flat_map(|a| a.iter()) {
        field(*v)?;
    }
    for v in r.diagnostics.tau_hat.iter().flat_map(|a| a.iter()) {
        field(*v)?;
    }
    if let Some(l) = r.lyapunov {
        field(l)?;
    }
    field(r.effort)
}

/// The values of `r`, in the order of [`columns`].
pub fn values(r: &Record) -> Vec<f64> {
    let mut out = Vec::with_capacity(64);
    let _ = try_values::<std::convert::Infallible>(r, |v| {
        out.push(v);
        Ok(())
    });
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_controller_has_one_value_per_column() {
        let mut sc =
            crate::Scenario::from_toml(include_str!("../../../../scenarios/paper.toml"), "paper.toml").unwrap();
        sc.simulation.horizon = 0.05;
        for i in 0..sc.runs.len() {
            let mut records = Vec::new();
            sc.simulate(i, &mut |r: &Record| records.push(*r));
            let cols = columns(records.first());
            assert_eq!(cols[..2], ["t", "theta_r"]);
            assert_eq!(cols.last().map(String::as_str), Some("effort"));
            for r in &records {
                let v = values(r);
                assert_eq!(v.len(), cols.len(), "run {}", sc.runs[i].name);
                assert_eq!(v[0], r.t);
                assert_eq!(v[v.len() - 1], r.effort);
            }
        }
    }

    #[test]
    fn adaptive_runs_carry_their_estimates() {
        let mut sc =
            crate::Scenario::from_toml(include_str!("../../../../scenarios/paper.toml"), "paper.toml").unwrap();
        sc.simulation.horizon = 0.02;
        let i = sc.run_index("apbc-nominal").unwrap();
        let mut records = Vec::new();
        sc.simulate(i, &mut |r: &Record| records.push(*r));
        let cols = columns(records.first());
        let k = cols.iter().position(|c| c == "alpha_hat_m_p").unwrap();
        let r = records.last().unwrap();
        assert_eq!(values(r)[k], r.diagnostics.alpha_hat.unwrap()[0]);
        let l = cols.iter().position(|c| c == "lyapunov").unwrap();
        assert_eq!(values(r)[l], r.lyapunov.unwrap());
        assert!(!columns(None).contains(&"lyapunov".to_string()));
    }
}
