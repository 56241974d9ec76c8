//! The columns of a run's output table: their names and each [`Record`]'s values, in one
//! place, so that the CSV of `passim run` and every other reader of the records (the
//! Python bindings) agree column for column.
//!
//! The columns are `t`, `η`, `η_d`, `e = η − η_d`, `τ`, the base pose `x, y, θ`, `v`,
//! `v_d`, `τ_dist`, the command `τ_cmd` when the actuators are limited (`τ` is then the
//! torque the plant receives), then what the controller exposes (`s`, `α̂`, `τ̂_p`, the Lyapunov
//! function, the neural controllers' `‖Ŵ‖_F` as `rbf_weight_norm` and their network torque
//! per coordinate as `rbf_tau_<coordinate>`) and the accumulated effort, then the
//! task-space controllers' [`TASK_COLUMNS`]. [`dyn_columns`] and [`dyn_try_values`] are the
//! same table for a run of any robot ([`crate::DynRecord`]), named by its joints.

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
    if first.is_some_and(|r| r.tau_cmd.is_some()) {
        h.extend(JOINTS.iter().map(|j| format!("tau_cmd_{j}")));
    }
    if first.is_some_and(|r| r.diagnostics.s.is_some()) {
        h.extend(JOINTS.iter().map(|j| format!("s_{j}")));
    }
    if first.is_some_and(|r| r.diagnostics.alpha_hat.is_some()) {
        h.extend(ALPHA_NAMES.iter().map(|n| format!("alpha_hat_{n}")));
    }
    if first.is_some_and(|r| r.diagnostics.tau_hat.is_some()) {
        h.extend(JOINTS.iter().map(|j| format!("tau_hat_{j}")));
    }
    if first.is_some_and(|r| r.diagnostics.rbf_weight_norm.is_some()) {
        h.push("rbf_weight_norm".into());
    }
    if first.is_some_and(|r| r.diagnostics.rbf_tau.is_some()) {
        h.extend(JOINTS.iter().map(|j| format!("rbf_tau_{j}")));
    }
    if first.is_some_and(|r| r.lyapunov.is_some()) {
        h.push("lyapunov".into());
    }
    h.push("effort".into());
    if first.is_some_and(|r| r.diagnostics.task.is_some()) {
        h.extend(TASK_COLUMNS.map(String::from));
    }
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
    for v in r.tau_cmd.iter().flat_map(|c| c.iter()) {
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
    if let Some(w) = r.diagnostics.rbf_weight_norm {
        field(w)?;
    }
    for v in r.diagnostics.rbf_tau.iter().flat_map(|a| a.iter()) {
        field(*v)?;
    }
    if let Some(l) = r.lyapunov {
        field(l)?;
    }
    field(r.effort)?;
    if let Some(t) = &r.diagnostics.task {
        for v in t {
            field(*v)?;
        }
        field(task_error(t))?;
    }
    Ok(())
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

/// The column names of a general-loop run ([`crate::DynSimulation`]) of a robot whose
/// coordinates are `coordinates` (joint names) and parameters `parameters`, whose first
/// record is `first`: the same columns as [`columns`] in the same order, with the joint
/// names as suffixes (`e_arm_1_joint`, `tau_torso_lift_joint`, `alpha_hat_arm_7_link.m`).
pub fn dyn_columns(coordinates: &[String], parameters: &[String], first: Option<&crate::DynRecord>) -> Vec<String> {
    let each = |prefix: &str, suffix: &str| -> Vec<String> {
        coordinates.iter().map(|c| format!("{prefix}{c}{suffix}")).collect()
    };
    let mut h: Vec<String> = vec!["t".into()];
    h.extend(each("", ""));
    h.extend(each("", "_d"));
    h.extend(each("e_", ""));
    h.extend(each("tau_", ""));
    h.extend(["x", "y", "theta"].map(String::from));
    h.extend(each("omega_", ""));
    h.extend(each("omega_", "_d"));
    h.extend(each("tau_dist_", ""));
    if first.is_some_and(|r| r.tau_cmd.is_some()) {
        h.extend(each("tau_cmd_", ""));
    }
    if first.is_some_and(|r| r.s.is_some()) {
        h.extend(each("s_", ""));
    }
    if first.is_some_and(|r| r.alpha_hat.is_some()) {
        h.extend(parameters.iter().map(|n| format!("alpha_hat_{n}")));
    }
    if first.is_some_and(|r| r.tau_hat.is_some()) {
        h.extend(each("tau_hat_", ""));
    }
    if first.is_some_and(|r| r.rbf_weight_norm.is_some()) {
        h.push("rbf_weight_norm".into());
    }
    if first.is_some_and(|r| r.rbf_tau.is_some()) {
        h.extend(each("rbf_tau_", ""));
    }
    if first.is_some_and(|r| r.lyapunov.is_some()) {
        h.push("lyapunov".into());
    }
    h.push("effort".into());
    if first.is_some_and(|r| r.task.is_some()) {
        h.extend(TASK_COLUMNS.map(String::from));
    }
    if first.is_some_and(|r| r.task_orientation.is_some()) {
        h.extend(TASK_ORIENTATION_COLUMNS.map(String::from));
    }
    h
}

/// The orientation columns of a run with an orientation task, after [`TASK_COLUMNS`]: the
/// rotation error `e_R = log(R R_dᵀ)^∨` (rad, world axes) and its norm (the angle).
pub const TASK_ORIENTATION_COLUMNS: [&str; 4] = ["task_rx", "task_ry", "task_rz", "task_orientation_error"];

/// The angle `‖e_R‖` (rad) of a rotation error `[e_x, e_y, e_z]`.
pub fn task_orientation_error(e: &[f64; 3]) -> f64 {
    (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt()
}

/// The task-space columns of a run with a task-space controller, after `effort`: the
/// frame's position, its reference (m, world) and the distance between them.
pub const TASK_COLUMNS: [&str; 7] = [
    "task_x",
    "task_y",
    "task_z",
    "task_x_d",
    "task_y_d",
    "task_z_d",
    "task_error",
];

/// The distance `‖p − p_d‖` (m) of a task record `[x, y, z, x_d, y_d, z_d]`.
pub fn task_error(task: &[f64; 6]) -> f64 {
    ((task[0] - task[3]).powi(2) + (task[1] - task[4]).powi(2) + (task[2] - task[5]).powi(2)).sqrt()
}

/// Sends the values of `r`, in the order of [`dyn_columns`], to `field`; stops at the
/// first error `field` returns.
pub fn dyn_try_values<E>(r: &crate::DynRecord, mut field: impl FnMut(f64) -> Result<(), E>) -> Result<(), E> {
    field(r.t)?;
    for v in r.eta.iter().chain(r.eta_d.iter()) {
        field(*v)?;
    }
    for i in 0..r.eta.len() {
        field(r.error(i))?;
    }
    for v in r.tau.iter() {
        field(*v)?;
    }
    for v in [r.q[0], r.q[1], r.q[2]] {
        field(v)?;
    }
    for v in r.v.iter().chain(r.v_d.iter()).chain(r.tau_dist.iter()) {
        field(*v)?;
    }
    for v in [&r.tau_cmd, &r.s, &r.alpha_hat, &r.tau_hat]
        .into_iter()
        .flatten()
        .flat_map(|s| s.iter())
    {
        field(*v)?;
    }
    if let Some(w) = r.rbf_weight_norm {
        field(w)?;
    }
    for v in r.rbf_tau.iter().flat_map(|a| a.iter()) {
        field(*v)?;
    }
    if let Some(l) = r.lyapunov {
        field(l)?;
    }
    field(r.effort)?;
    if let Some(task) = &r.task {
        for v in task {
            field(*v)?;
        }
        field(task_error(task))?;
    }
    if let Some(e) = &r.task_orientation {
        for v in e {
            field(*v)?;
        }
        field(task_orientation_error(e))?;
    }
    Ok(())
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
