//! Whether a run's gains are too stiff for its step: the closed loop's fastest mode at the
//! initial state against the stability bound of the integration.
//!
//! Linearised about the reference with the nominal model equal to the plant, each law's
//! error dynamics are second order in `D`:
//!
//! | controller | error dynamics | rates checked |
//! |---|---|---|
//! | `pid` | `D ë + K_d ė + K_p e + K_i ∫e = 0` | `λ_max(D⁻¹K_d)`, `√λ_max(D⁻¹K_p)` |
//! | `pbc` | `D ṡ + K_d1 s = 0`, `ė + γ e = s` | `λ_max(D⁻¹K_d1)`, `max γ` |
//! | `apbc` | as `pbc`, and `D s̈ + K_d1 ṡ + Γ_d s = 0` (the disturbance estimate) | `λ_max(D⁻¹K_d1)`, `√λ_max(D⁻¹Γ_d)`, `max γ` |
//! | `computed-torque` | `ë + k_d ė + k_p e = 0` (D̂ cancels D) | `max k_d`, `√max k_p` |
//!
//! `λ_max(D⁻¹K)` is the largest eigenvalue of the generalised problem `K x = λ D x`
//! (`K` diagonal, `D` at the initial state with the plant's parameters). A damping term
//! gives a real mode `−λ`, a stiffness term an oscillation of angular frequency `√λ`.
//! The estimate leaves out the parameter adaptation (`Γ_α Yᵀ Y`, which depends on the
//! state) and the integral term of PID (slower than the proportional one for the gains
//! used here).
//!
//! Continuous-time control is integrated by RK4: a rate is too fast when `h·λ` exceeds
//! RK4's real-axis stability bound [`RK4_REAL_STABILITY_BOUND`] (2.785). With sampled-data
//! control the torque is held over the sample period `T`, which for a damping term
//! `τ = −k v` is exactly the forward-Euler update `v ← (1 − T k / D) v`: stable for
//! `T·λ < 2`, the bound then checked with `T`.

use nalgebra::{DMatrix, SymmetricEigen};

use crate::DynController;
use crate::RK4_REAL_STABILITY_BOUND;

/// Forward Euler's stability bound on the negative real axis, `|T λ| < 2`: the bound of a
/// damping term whose torque is held over a sample period `T`.
pub const HELD_REAL_STABILITY_BOUND: f64 = 2.0;

/// One fast mode of a run's closed loop.
#[derive(Clone, Debug, PartialEq)]
pub struct StiffMode {
    /// The gain term (`kd`, `kp`, `kd1`, `gamma_d`, `gamma`).
    pub term: &'static str,
    /// The coordinate the mode moves most (its eigenvector's largest entry).
    pub coordinate: usize,
    /// The mode's rate `λ` (1/s).
    pub rate: f64,
}

/// The largest eigenvalue of `D⁻¹ K` (`K = diag(k)`, `k ≥ 0`) and the coordinate its
/// eigenvector moves most, from the symmetric `K^½ D⁻¹ K^½`. `None` for a singular `D`.
fn largest(d: &DMatrix<f64>, k: &[f64]) -> Option<(f64, usize)> {
    let inv = d.clone().cholesky()?.inverse();
    let n = d.nrows();
    let sq: Vec<f64> = (0..n)
        .map(|i| k.get(i).copied().unwrap_or(0.0).max(0.0).sqrt())
        .collect();
    let m = DMatrix::from_fn(n, n, |i, j| sq[i] * inv[(i, j)] * sq[j]);
    let eig = SymmetricEigen::new(m);
    let (idx, &lambda) = eig.eigenvalues.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1))?;
    // The eigenvector of D⁻¹K is K^-½ times that of the symmetric form; K^½ D⁻¹ K^½ u = λ u
    // gives x = D⁻¹ K^½ u, whose largest entry names the coordinate.
    let u = eig.eigenvectors.column(idx);
    let x: Vec<f64> = (0..n)
        .map(|i| (0..n).map(|j| inv[(i, j)] * sq[j] * u[j]).sum())
        .collect();
    let coordinate = (0..n).max_by(|&a, &b| x[a].abs().total_cmp(&x[b].abs())).unwrap_or(0);
    Some((lambda, coordinate))
}

/// The fastest modes of `controller`'s closed loop on a plant with inertia `d` (at the
/// initial state), one per gain term (see the module docs).
pub fn closed_loop_modes(controller: &DynController, d: &DMatrix<f64>) -> Vec<StiffMode> {
    let mut out = Vec::new();
    let mut generalised = |term: &'static str, k: &[f64], root: bool| {
        if let Some((lambda, coordinate)) = largest(d, k) {
            let rate = if root { lambda.max(0.0).sqrt() } else { lambda };
            out.push(StiffMode { term, coordinate, rate });
        }
    };
    let mut plain: Vec<StiffMode> = Vec::new();
    let mut diagonal = |term: &'static str, k: &[f64], root: bool| {
        if let Some((i, v)) = k.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)) {
            let rate = if root { v.max(0.0).sqrt() } else { *v };
            plain.push(StiffMode {
                term,
                coordinate: i,
                rate,
            });
        }
    };
    match controller {
        DynController::Pid { kp, kd, .. } => {
            generalised("kd", kd, false);
            generalised("kp", kp, true);
        }
        DynController::Pbc { gamma, kd1 } | DynController::Rbf { gamma, kd1, .. } => {
            generalised("kd1", kd1, false);
            diagonal("gamma", gamma, false);
        }
        DynController::Apbc {
            gamma,
            kd1,
            gamma_d,
            adapt_disturbance,
            ..
        }
        | DynController::ApbcRbf {
            gamma,
            kd1,
            gamma_d,
            adapt_disturbance,
            ..
        } => {
            generalised("kd1", kd1, false);
            if *adapt_disturbance {
                generalised("gamma_d", gamma_d, true);
            }
            diagonal("gamma", gamma, false);
        }
        DynController::ComputedTorque { kp, kd } => {
            diagonal("kd", kd, false);
            diagonal("kp", kp, true);
        }
        // The damping `kd1 s` acts as with PBC; the task gain's mode depends on `J`.
        DynController::TaskPbc { kd1, gamma, .. } => {
            generalised("kd1", kd1, false);
            diagonal("gamma", gamma, false);
        }
        DynController::TaskApbc {
            kd1,
            gamma,
            gamma_d,
            adapt_disturbance,
            ..
        } => {
            generalised("kd1", kd1, false);
            if *adapt_disturbance {
                generalised("gamma_d", gamma_d, true);
            }
            diagonal("gamma", gamma, false);
        }
        // The joint-space PD acts on the plant as PID's kp, kd.
        DynController::TaskKinematic { kp, kd, gamma, .. } => {
            generalised("kd", kd, false);
            generalised("kp", kp, true);
            diagonal("gamma", gamma, false);
        }
    }
    out.extend(plain);
    out
}

/// One warning line per mode of [`closed_loop_modes`] too fast for the integration:
/// `h·λ > 2.785` with continuous-time control (`sample_period` 0), `T·λ > 2` with a
/// sample period `T`. `run` names the run, `names` the coordinates, `file` the scenario.
pub fn stiff_gain_warnings(
    run: &str,
    controller: &DynController,
    d: &DMatrix<f64>,
    (step, sample_period): (f64, f64),
    names: &[String],
    file: &str,
) -> Vec<String> {
    let sampled = sample_period > 0.0;
    let (h, bound, what) = if sampled {
        (sample_period, HELD_REAL_STABILITY_BOUND, "sample period")
    } else {
        (step, RK4_REAL_STABILITY_BOUND, "step")
    };
    let limit = if sampled {
        "forward Euler's real-axis bound, the torque being held over the sample"
    } else {
        "RK4's real-axis stability bound"
    };
    closed_loop_modes(controller, d)
        .into_iter()
        .filter(|m| h * m.rate > bound)
        .map(|m| {
            format!(
                "{file}: run `{run}`: gain `{}` is stiff for the {what}: its closed-loop rate at the initial state \
                 (largest at `{}`) is {:.4e} 1/s, × {what} {h} s = {:.4} > {bound} ({limit}); the run may oscillate \
                 and diverge: lower simulation.{}, or lower the gain",
                m.term,
                names.get(m.coordinate).map_or("?", String::as_str),
                m.rate,
                h * m.rate,
                if sampled { "sample_period" } else { "step" },
            )
        })
        .collect()
}
