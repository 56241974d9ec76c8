//! Tracking controllers in the reduced coordinates, behind one interface.
//!
//! Errors (`docs/paper-study.md`): `e = η − η_d`, `ė = v − v_d`,
//! `v_r = v_d − γ e`, `v̇_r = v̇_d − γ ė`, `s = v − v_r = ė + γ e` (paper eq. 21).
//!
//! | controller | law |
//! |---|---|
//! | [`Pid`] (eq. 14) | `τ = kp(η_d − η) + ki ∫(η_d − η) dt + kd(v_d − v)` |
//! | [`PassivityBased`] (eqs. 15–23) | `τ = D̂ v̇_r + F̂ v_r + N̂ − kd1 s` |
//! | [`AdaptivePassivity`] (eqs. 30, 38–42) | `τ = Y(q, q̇, v_r, v̇_r) α̂ − kd1 s − τ̂_p`, `α̂̇ = −Γ_α Yᵀ s`, `τ̂̇_p = Γ_d s` |
//! | [`ComputedTorque`] | `τ = D̂(v̇_d − kd ė − kp e) + F̂ v + N̂` |
//!
//! Hats are the nominal model (the controller's knowledge). Each controller owns its
//! internal state `z` (the PID integral, `α̂` and `τ̂_p`), integrated with the plant.

use serde::{Deserialize, Serialize};

use crate::control::laws::{self, Adaptation, LawBuffers, Tracking};
use crate::{Alpha, ArmTrig, MobileManipulator, ReferenceSample, Vector4, Vector5, N_ALPHA};

/// Most internal states any controller here has (`α̂` and `τ̂_p`).
pub const MAX_CONTROLLER_STATES: usize = N_ALPHA + 4;

/// What a controller sees at one instant: time, the true state and the reference.
#[derive(Clone, Copy, Debug)]
pub struct ControlInput<'a> {
    /// Time (s).
    pub t: f64,
    /// Generalized coordinates `q = [x, y, θ, θ1, θ2]`.
    pub q: Vector5,
    /// Reduced coordinates `η = [θr, θl, θ1, θ2]`.
    pub eta: Vector4,
    /// Reduced rates `v`.
    pub v: Vector4,
    /// Trigonometry of the arm angles (shared with the plant at the same state).
    pub trig: ArmTrig,
    /// The reference at `t`.
    pub reference: ReferenceSample,
    /// The robot model the controller uses (its geometry is known).
    pub robot: &'a MobileManipulator,
    /// The nominal inertial parameters known to the controller.
    pub nominal: &'a Alpha,
}

/// Values a controller exposes for output and for its Lyapunov function.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Diagnostics {
    /// The sliding variable `s = ė + γ e`, where defined.
    pub s: Option<Vector4>,
    /// The parameter estimate `α̂`, where adapted.
    pub alpha_hat: Option<Alpha>,
    /// The disturbance estimate `τ̂_p`, where adapted.
    pub tau_hat: Option<Vector4>,
    /// `‖Ŵ‖_F`, for the neural controllers.
    pub rbf_weight_norm: Option<f64>,
    /// The network's torque `Ŵᵀ φ(x)`, for the neural controllers.
    pub rbf_tau: Option<Vector4>,
    /// The task-space controllers' frame: its position and its reference (m, world),
    /// `[x, y, z, x_d, y_d, z_d]`.
    pub task: Option<[f64; 6]>,
}

/// A tracking controller with internal state.
pub trait Controller {
    /// Short name (`pid`, `pbc`, `apbc`, `computed-torque`).
    fn name(&self) -> &'static str;
    /// Number of internal states (at most [`MAX_CONTROLLER_STATES`]).
    fn n_states(&self) -> usize;
    /// Writes the initial internal state into `z` (length [`Self::n_states`]).
    fn initial_state(&self, nominal: &Alpha, z: &mut [f64]);
    /// The control torque, and the derivative of the internal state into `z_dot`.
    fn control(&self, input: &ControlInput<'_>, z: &[f64], z_dot: &mut [f64]) -> Vector4;
    /// Diagnostics at this instant.
    fn diagnostics(&self, input: &ControlInput<'_>, z: &[f64]) -> Diagnostics;
    /// The Lyapunov function of the closed loop, given the plant's true `α` and
    /// disturbance (eqs. 24, 31, 43, with `eᵀγ kd1 e`, see `docs/model.md`).
    fn lyapunov(&self, input: &ControlInput<'_>, z: &[f64], plant_alpha: &Alpha, dist: &Vector4) -> Option<f64>;
    /// Moves the internal state `z` back into its admissible set after an integrator
    /// step (the box of a `projection` robust adaptation, [`laws::project_estimate`]).
    /// Does nothing unless overridden.
    #[inline]
    fn project(&self, _z: &mut [f64]) {}
    /// This controller on the general loop ([`crate::DynSimulation`]), for a run whose
    /// reference is `reference` (on a robot of `geometry`) over `horizon` seconds, where the fixed-size loop cannot
    /// hold its state (the neural controllers, [`crate::AdaptiveNeural`] and
    /// [`crate::Neural`]); [`crate::Simulation::run`] then runs it there. `None` unless
    /// overridden.
    fn general(
        &self,
        _reference: &crate::Reference,
        _geometry: &crate::Geometry,
        _horizon: f64,
    ) -> Option<crate::DynController> {
        None
    }
}

pub(crate) fn check(name: &str, values: &[f64], min: f64, strict: bool) -> Result<(), GainError> {
    for (i, &v) in values.iter().enumerate() {
        let ok = v.is_finite() && if strict { v > min } else { v >= min };
        if !ok {
            return Err(GainError::OutOfRange {
                key: format!("{name}[{i}]"),
                value: v,
                allowed: if strict {
                    "a finite number > 0"
                } else {
                    "a finite number >= 0"
                },
            });
        }
    }
    Ok(())
}

/// A gain outside its allowed range, or a list of gains of the wrong length.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum GainError {
    /// One gain outside its allowed range.
    #[error("gain `{key}` = {value} is not allowed: expected {allowed}")]
    OutOfRange {
        /// The gain's key, with its index.
        key: String,
        /// The value given.
        value: f64,
        /// The allowed range.
        allowed: &'static str,
    },
    /// A list with one gain per parameter of `α` that has too few or too many entries.
    #[error(
        "gain `{key}` has {entries} entries; the model needs {needed} (one per parameter: {})",
        crate::ALPHA_NAMES[..(*needed).min(crate::N_ALPHA)].join(", ")
    )]
    Length {
        /// The gain's key.
        key: String,
        /// How many entries it has.
        entries: usize,
        /// How many the model needs (its number of parameters).
        needed: usize,
    },
}

/// PID gains (paper eq. 14), diagonal: `controller = { type = "pid", … }` of a `[[run]]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pid {
    /// Proportional gains.
    #[serde(deserialize_with = "crate::study::paper_names::per_coordinate")]
    pub kp: [f64; 4],
    /// Integral gains.
    #[serde(deserialize_with = "crate::study::paper_names::per_coordinate")]
    pub ki: [f64; 4],
    /// Derivative gains.
    #[serde(deserialize_with = "crate::study::paper_names::per_coordinate")]
    pub kd: [f64; 4],
}

impl Pid {
    /// Checks `kp, kd > 0`, `ki ≥ 0`.
    pub fn validate(&self) -> Result<(), GainError> {
        check("kp", &self.kp, 0.0, true)?;
        check("ki", &self.ki, 0.0, false)?;
        check("kd", &self.kd, 0.0, true)
    }
}

impl Controller for Pid {
    fn name(&self) -> &'static str {
        "pid"
    }
    fn n_states(&self) -> usize {
        4
    }
    fn initial_state(&self, _: &Alpha, z: &mut [f64]) {
        z[..4].fill(0.0);
    }
    #[inline]
    fn control(&self, u: &ControlInput<'_>, z: &[f64], z_dot: &mut [f64]) -> Vector4 {
        let mut tau = Vector4::zeros();
        laws::pid(&self.kp, &self.ki, &self.kd, &u.tracking(), z, z_dot, &mut tau);
        tau
    }
    fn diagnostics(&self, _: &ControlInput<'_>, _: &[f64]) -> Diagnostics {
        Diagnostics::default()
    }
    fn lyapunov(&self, _: &ControlInput<'_>, _: &[f64], _: &Alpha, _: &Vector4) -> Option<f64> {
        None
    }
}

impl ControlInput<'_> {
    /// The state and reference as the laws of [`crate::laws`] see them.
    #[inline]
    fn tracking(&self) -> Tracking<'_, MobileManipulator> {
        Tracking {
            pose: &self.trig,
            eta: &self.eta,
            v: &self.v,
            eta_d: &self.reference.eta,
            v_d: &self.reference.v,
            a_d: &self.reference.a,
        }
    }

    /// The laws' buffers for the paper's models (fixed size, on the stack).
    #[inline]
    fn buffers(&self) -> LawBuffers<MobileManipulator> {
        LawBuffers::new(self.robot)
    }

    /// The sliding variable `s` of the passivity-based laws with `γ = gamma`.
    fn sliding(&self, gamma: &[f64; 4]) -> Vector4 {
        let mut b = self.buffers();
        laws::sliding(gamma, &self.tracking(), &mut b);
        b.s
    }

    /// The common part of the passivity-based Lyapunov functions (true parameters `alpha`).
    fn lyapunov_base(&self, gamma: &[f64; 4], kd1: &[f64; 4], alpha: &Alpha) -> f64 {
        let (u, mut b) = (self.tracking(), self.buffers());
        laws::sliding(gamma, &u, &mut b);
        laws::lyapunov_base(self.robot, gamma, kd1, alpha, &u, &mut b)
    }
}

/// Slotine–Li passivity-based control with the nominal model (paper eqs. 15–23):
/// `type = "pbc"`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PassivityBased {
    /// `γ` of `s = ė + γ e`.
    #[serde(deserialize_with = "crate::study::paper_names::per_coordinate")]
    pub gamma: [f64; 4],
    /// Damping `kd1`.
    #[serde(deserialize_with = "crate::study::paper_names::per_coordinate")]
    pub kd1: [f64; 4],
}

impl PassivityBased {
    /// Checks `γ, kd1 > 0`.
    pub fn validate(&self) -> Result<(), GainError> {
        check("gamma", &self.gamma, 0.0, true)?;
        check("kd1", &self.kd1, 0.0, true)
    }
}

impl Controller for PassivityBased {
    fn name(&self) -> &'static str {
        "pbc"
    }
    fn n_states(&self) -> usize {
        0
    }
    fn initial_state(&self, _: &Alpha, _: &mut [f64]) {}
    #[inline]
    fn control(&self, u: &ControlInput<'_>, _: &[f64], _: &mut [f64]) -> Vector4 {
        let mut tau = Vector4::zeros();
        laws::pbc(
            u.robot,
            &self.gamma,
            &self.kd1,
            u.nominal,
            &u.tracking(),
            &mut u.buffers(),
            &mut tau,
        );
        tau
    }
    fn diagnostics(&self, u: &ControlInput<'_>, _: &[f64]) -> Diagnostics {
        Diagnostics {
            s: Some(u.sliding(&self.gamma)),
            ..Diagnostics::default()
        }
    }
    fn lyapunov(&self, u: &ControlInput<'_>, _: &[f64], alpha: &Alpha, _: &Vector4) -> Option<f64> {
        Some(u.lyapunov_base(&self.gamma, &self.kd1, alpha))
    }
}

/// The paper's adaptive passivity-based controller: regressor-based parameter
/// adaptation (eq. 42) and an adaptive disturbance estimate (eq. 30), each switchable:
/// `type = "apbc"`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AdaptivePassivity {
    /// `γ` of `s = ė + γ e`.
    #[serde(deserialize_with = "crate::study::paper_names::per_coordinate")]
    pub gamma: [f64; 4],
    /// Damping `kd1`.
    #[serde(deserialize_with = "crate::study::paper_names::per_coordinate")]
    pub kd1: [f64; 4],
    /// Adaptation gains `Γ_α` (diagonal), one per entry of `α` the model uses.
    #[serde(deserialize_with = "crate::study::paper_names::per_parameter")]
    pub gamma_alpha: Vec<f64>,
    /// Disturbance-estimate gains `Γ_d` (diagonal).
    #[serde(deserialize_with = "crate::study::paper_names::per_coordinate")]
    pub gamma_d: [f64; 4],
    /// Adapt `α̂` (eq. 42).
    #[serde(default = "yes")]
    pub adapt_parameters: bool,
    /// Adapt `τ̂_p` (eq. 30).
    #[serde(default = "yes")]
    pub adapt_disturbance: bool,
    /// Robust modification of the adaptive law (none: the paper's pure integrators).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "crate::study::paper_names::robust"
    )]
    pub robust: Option<crate::Robust>,
}

fn yes() -> bool {
    true
}

impl AdaptivePassivity {
    /// Checks `γ, kd1 > 0`, `Γ_α, Γ_d ≥ 0`, and that `Γ_α` has `n_alpha` entries.
    pub fn validate(&self, n_alpha: usize) -> Result<(), GainError> {
        check("gamma", &self.gamma, 0.0, true)?;
        check("kd1", &self.kd1, 0.0, true)?;
        check("gamma_alpha", &self.gamma_alpha, 0.0, false)?;
        check("gamma_d", &self.gamma_d, 0.0, false)?;
        if self.gamma_alpha.len() != n_alpha {
            return Err(GainError::Length {
                key: "gamma_alpha".into(),
                entries: self.gamma_alpha.len(),
                needed: n_alpha,
            });
        }
        Ok(())
    }

    fn adaptation(&self) -> Adaptation<'_> {
        Adaptation {
            gamma_alpha: &self.gamma_alpha,
            gamma_d: &self.gamma_d,
            parameters: self.adapt_parameters,
            disturbance: self.adapt_disturbance,
        }
    }
}

impl Controller for AdaptivePassivity {
    fn name(&self) -> &'static str {
        "apbc"
    }
    fn n_states(&self) -> usize {
        N_ALPHA + 4
    }
    fn initial_state(&self, nominal: &Alpha, z: &mut [f64]) {
        z[..N_ALPHA].copy_from_slice(nominal.as_slice());
        z[N_ALPHA..N_ALPHA + 4].fill(0.0);
    }
    #[inline]
    fn control(&self, u: &ControlInput<'_>, z: &[f64], z_dot: &mut [f64]) -> Vector4 {
        let mut tau = Vector4::zeros();
        let adapt = self.adaptation();
        let mut b = u.buffers();
        laws::apbc(
            u.robot,
            &self.gamma,
            &self.kd1,
            &adapt,
            &u.tracking(),
            z,
            z_dot,
            &mut b,
            &mut tau,
        );
        // Robust adaptation changes the rates of the estimates only, never the torque.
        if let Some(r) = &self.robust {
            laws::robust_rates(r, &adapt, u.nominal.as_slice(), b.s.as_slice(), z, z_dot);
        }
        tau
    }
    fn diagnostics(&self, u: &ControlInput<'_>, z: &[f64]) -> Diagnostics {
        Diagnostics {
            s: Some(u.sliding(&self.gamma)),
            alpha_hat: Some(Alpha::from_column_slice(&z[..N_ALPHA])),
            tau_hat: Some(Vector4::from_column_slice(&z[N_ALPHA..N_ALPHA + 4])),
            ..Diagnostics::default()
        }
    }
    #[inline]
    fn project(&self, z: &mut [f64]) {
        if let Some(r) = &self.robust {
            laws::project_estimate(r, z);
        }
    }
    fn lyapunov(&self, u: &ControlInput<'_>, z: &[f64], alpha: &Alpha, dist: &Vector4) -> Option<f64> {
        let base = u.lyapunov_base(&self.gamma, &self.kd1, alpha);
        Some(laws::lyapunov_adaptive(
            base,
            &self.adaptation(),
            z,
            alpha.as_slice(),
            dist.as_slice(),
        ))
    }
}

/// Computed-torque (inverse dynamics) baseline with the nominal model:
/// `type = "computed-torque"`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ComputedTorque {
    /// Proportional gains.
    #[serde(deserialize_with = "crate::study::paper_names::per_coordinate")]
    pub kp: [f64; 4],
    /// Derivative gains.
    #[serde(deserialize_with = "crate::study::paper_names::per_coordinate")]
    pub kd: [f64; 4],
}

impl ComputedTorque {
    /// Checks `kp, kd > 0`.
    pub fn validate(&self) -> Result<(), GainError> {
        check("kp", &self.kp, 0.0, true)?;
        check("kd", &self.kd, 0.0, true)
    }
}

impl Controller for ComputedTorque {
    fn name(&self) -> &'static str {
        "computed-torque"
    }
    fn n_states(&self) -> usize {
        0
    }
    fn initial_state(&self, _: &Alpha, _: &mut [f64]) {}
    #[inline]
    fn control(&self, u: &ControlInput<'_>, _: &[f64], _: &mut [f64]) -> Vector4 {
        let mut tau = Vector4::zeros();
        laws::computed_torque(
            u.robot,
            &self.kp,
            &self.kd,
            u.nominal,
            &u.tracking(),
            &mut u.buffers(),
            &mut tau,
        );
        tau
    }
    fn diagnostics(&self, _: &ControlInput<'_>, _: &[f64]) -> Diagnostics {
        Diagnostics::default()
    }
    fn lyapunov(&self, _: &ControlInput<'_>, _: &[f64], _: &Alpha, _: &Vector4) -> Option<f64> {
        None
    }
}

/// Any of the controllers above, chosen in a scenario file by `type` (the `controller` of a
/// `[[run]]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case")]
#[non_exhaustive]
pub enum AnyController {
    /// `type = "pid"`.
    Pid(Pid),
    /// `type = "pbc"`.
    Pbc(PassivityBased),
    /// `type = "apbc"`.
    Apbc(AdaptivePassivity),
    /// `type = "computed-torque"`.
    ComputedTorque(ComputedTorque),
    /// `type = "apbc-rbf"`.
    ApbcRbf(crate::AdaptiveNeural),
    /// `type = "rbf"`.
    Rbf(crate::Neural),
    /// `type = "task-pbc"` (with the scenario's `[task]`).
    TaskPbc(crate::PaperTaskPbc),
    /// `type = "task-apbc"` (with the scenario's `[task]`).
    TaskApbc(crate::PaperTaskApbc),
}

impl AnyController {
    /// Validates the gains for a model with `n_alpha` parameters.
    pub fn validate(&self, n_alpha: usize) -> Result<(), GainError> {
        match self {
            Self::Pid(c) => c.validate(),
            Self::Pbc(c) => c.validate(),
            Self::Apbc(c) => c.validate(n_alpha),
            Self::ComputedTorque(c) => c.validate(),
            Self::ApbcRbf(c) => c.validate(n_alpha),
            Self::Rbf(c) => c.validate(),
            Self::TaskPbc(c) => c.validate(),
            Self::TaskApbc(c) => c.validate(n_alpha),
        }
    }

    /// The adaptation gains `Γ_α` and the robust modification of an adaptive controller.
    pub fn adaptation_mut(&mut self) -> Option<(&mut Vec<f64>, &mut Option<crate::Robust>)> {
        match self {
            Self::Apbc(c) => Some((&mut c.gamma_alpha, &mut c.robust)),
            Self::ApbcRbf(c) => Some((&mut c.gamma_alpha, &mut c.robust)),
            Self::TaskApbc(c) => Some((&mut c.gamma_alpha, &mut c.robust)),
            _ => None,
        }
    }

    /// The network of a neural controller.
    pub fn network(&self) -> Option<&crate::RbfSpec> {
        match self {
            Self::ApbcRbf(c) => Some(&c.network),
            Self::Rbf(c) => Some(&c.network),
            _ => None,
        }
    }
}

macro_rules! dispatch {
    ($self:ident, $c:ident => $e:expr) => {
        match $self {
            AnyController::Pid($c) => $e,
            AnyController::Pbc($c) => $e,
            AnyController::Apbc($c) => $e,
            AnyController::ComputedTorque($c) => $e,
            AnyController::ApbcRbf($c) => $e,
            AnyController::Rbf($c) => $e,
            AnyController::TaskPbc($c) => $e,
            AnyController::TaskApbc($c) => $e,
        }
    };
}

impl Controller for AnyController {
    fn name(&self) -> &'static str {
        dispatch!(self, c => c.name())
    }
    fn n_states(&self) -> usize {
        dispatch!(self, c => c.n_states())
    }
    fn initial_state(&self, nominal: &Alpha, z: &mut [f64]) {
        dispatch!(self, c => c.initial_state(nominal, z))
    }
    #[inline]
    fn control(&self, input: &ControlInput<'_>, z: &[f64], z_dot: &mut [f64]) -> Vector4 {
        dispatch!(self, c => c.control(input, z, z_dot))
    }
    fn diagnostics(&self, input: &ControlInput<'_>, z: &[f64]) -> Diagnostics {
        dispatch!(self, c => c.diagnostics(input, z))
    }
    fn lyapunov(&self, input: &ControlInput<'_>, z: &[f64], alpha: &Alpha, dist: &Vector4) -> Option<f64> {
        dispatch!(self, c => c.lyapunov(input, z, alpha, dist))
    }
    #[inline]
    fn project(&self, z: &mut [f64]) {
        dispatch!(self, c => c.project(z))
    }
    fn general(
        &self,
        reference: &crate::Reference,
        geometry: &crate::Geometry,
        horizon: f64,
    ) -> Option<crate::DynController> {
        dispatch!(self, c => c.general(reference, geometry, horizon))
    }
}

/// The neural and task-space controllers on the fixed-size loop: none of these is evaluated there
/// ([`Controller::general`] hands the run to the general loop, which holds the weights), so
/// on it they have no state and no torque.
macro_rules! general_only {
    ($t:ty, $name:literal, $variant:ident) => {
        impl Controller for $t {
            fn name(&self) -> &'static str {
                $name
            }
            fn n_states(&self) -> usize {
                0
            }
            fn initial_state(&self, _: &Alpha, _: &mut [f64]) {}
            fn control(&self, _: &ControlInput<'_>, _: &[f64], _: &mut [f64]) -> Vector4 {
                Vector4::zeros()
            }
            fn diagnostics(&self, _: &ControlInput<'_>, _: &[f64]) -> Diagnostics {
                Diagnostics::default()
            }
            fn lyapunov(&self, _: &ControlInput<'_>, _: &[f64], _: &Alpha, _: &Vector4) -> Option<f64> {
                None
            }
            fn general(
                &self,
                reference: &crate::Reference,
                geometry: &crate::Geometry,
                horizon: f64,
            ) -> Option<crate::DynController> {
                Some(crate::DynController::from_paper_on(
                    &AnyController::$variant(self.clone()),
                    Some((reference, geometry, horizon)),
                ))
            }
        }
    };
}

general_only!(crate::AdaptiveNeural, "apbc-rbf", ApbcRbf);
general_only!(crate::Neural, "rbf", Rbf);
general_only!(crate::PaperTaskPbc, "task-pbc", TaskPbc);
general_only!(crate::PaperTaskApbc, "task-apbc", TaskApbc);
