//! The closed loop for any robot behind [`RobotModel`]: the paper's models (`n = 4`) and
//! URDF robots (`n` known at run time) through one interface, with the records in
//! [`DVector`]s so that a reader of the records (the CLI, the Python bindings, a user's own
//! loop) does not care which robot it is.
//!
//! The paper's study keeps its fixed-size loop ([`crate::Simulation`]); this one runs the
//! same stages in the same order — controller sample, torque (plus the external torque),
//! plant derivative — and reproduces it on the paper's models (`tests/general_loop.rs`).
//!
//! State layout: `[x, y, η (n), v (n), ∫‖τ‖²dt, z…]`, `z` the controller's state. The
//! heading is not a state: it follows from the wheel angles ([`RobotModel::heading`]).
//! Every buffer is made once per run ([`DynSimulation::run`]); a step allocates nothing.

// The loops index several vectors in step, coordinate by coordinate.
#![allow(clippy::needless_range_loop)]

mod adaptive;

use nalgebra::allocator::Allocator;
use nalgebra::{Const, DVector, DefaultAllocator, Dim, OVector};

use crate::control::laws::{self, Adaptation, LawBuffers, Tracking, VectorN, VectorP};
use crate::sim::signal::{term_derivatives, term_value};
use crate::sim::simulate::{Bounded, DivergenceReason, Method, Outcome, SimulationSettings, Status};
use crate::{AnyController, BaseReference, Harmonic, InitialState, Plant, Reference, RobotModel, Signal, Wave};

/// Instants at which a reference is sampled for the range of a network's inputs
/// ([`crate::reference_ranges`]) over the horizon.
pub const REFERENCE_RANGE_SAMPLES: usize = 2000;

/// A closed loop whose parts do not fit together: a list of the wrong length.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum LoopError {
    /// A list with one entry per coordinate or parameter has the wrong length.
    #[error("`{what}` has {entries} entries; the robot needs {needed}")]
    Length {
        /// Which list.
        what: &'static str,
        /// How many entries it has.
        entries: usize,
        /// How many the robot needs.
        needed: usize,
    },
    /// Sampled-data control with the adaptive integrator: the controller's output is held
    /// between samples on the RK4 step grid only.
    #[error("a sample period (sampled-data control) needs RK4; the adaptive integrator (dopri5) runs continuous-time controllers only")]
    SampledDopri5,
    /// A task-space controller whose frame the model cannot evaluate.
    #[error("task-space control: {0}")]
    Task(String),
}

pub(crate) fn length(what: &'static str, entries: usize, needed: usize) -> Result<(), LoopError> {
    if entries == needed {
        Ok(())
    } else {
        Err(LoopError::Length { what, entries, needed })
    }
}

/// A controller's gains for any number of coordinates `n` (one entry per coordinate,
/// `Γ_α` one per parameter); the laws are those of [`crate::laws`], the equations those of
/// [`crate::Controller`]'s implementations.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum DynController {
    /// PID (paper eq. 14); internal state: the integral of `η_d − η`.
    Pid {
        /// Proportional gains.
        kp: Vec<f64>,
        /// Integral gains.
        ki: Vec<f64>,
        /// Derivative gains.
        kd: Vec<f64>,
    },
    /// Slotine–Li passivity-based control with the nominal model.
    Pbc {
        /// `γ` of `s = ė + γ e`.
        gamma: Vec<f64>,
        /// Damping `kd1`.
        kd1: Vec<f64>,
    },
    /// Adaptive passivity-based control; internal state `[α̂, τ̂_p]`.
    Apbc {
        /// `γ` of `s = ė + γ e`.
        gamma: Vec<f64>,
        /// Damping `kd1`.
        kd1: Vec<f64>,
        /// `Γ_α`, one per parameter (zero: that parameter is not adapted).
        gamma_alpha: Vec<f64>,
        /// `Γ_d`, one per coordinate.
        gamma_d: Vec<f64>,
        /// Adapt `α̂`.
        adapt_parameters: bool,
        /// Adapt `τ̂_p`.
        adapt_disturbance: bool,
        /// Robust modification of the adaptive law (none: the pure integrators).
        robust: Option<crate::Robust>,
    },
    /// Computed torque with the nominal model.
    ComputedTorque {
        /// Proportional gains.
        kp: Vec<f64>,
        /// Derivative gains.
        kd: Vec<f64>,
    },
    /// Adaptive passivity-based control plus an RBF network (`apbc-rbf`):
    /// `τ = Y α̂ + Ŵᵀ φ(x) − kd1 s − τ̂_p`; internal state `[α̂, τ̂_p, Ŵ]`.
    ApbcRbf {
        /// `γ` of `s = ė + γ e`.
        gamma: Vec<f64>,
        /// Damping `kd1`.
        kd1: Vec<f64>,
        /// `Γ_α`, one per parameter (zero: that parameter is not adapted).
        gamma_alpha: Vec<f64>,
        /// `Γ_d`, one per coordinate.
        gamma_d: Vec<f64>,
        /// Adapt `α̂`.
        adapt_parameters: bool,
        /// Adapt `τ̂_p`.
        adapt_disturbance: bool,
        /// Robust modification of the `α̂`, `τ̂_p` law (none: the pure integrators).
        robust: Option<crate::Robust>,
        /// The network, built for the run ([`crate::RbfNetwork::new`]).
        network: crate::RbfNetwork,
    },
    /// The RBF network alone, without a model (`rbf`): `τ = Ŵᵀ φ(x) − kd1 s`; internal
    /// state `Ŵ`.
    Rbf {
        /// `γ` of `s = ė + γ e`.
        gamma: Vec<f64>,
        /// Damping `kd1`.
        kd1: Vec<f64>,
        /// The network, built for the run ([`crate::RbfNetwork::new`]).
        network: crate::RbfNetwork,
    },
    /// Task-space Slotine–Li PBC of a frame's position with the nominal model
    /// ([`crate::task_pbc`]); the reference of the coordinates is the
    /// null-space (secondary) reference.
    TaskPbc {
        /// The frame, its reference and the task gains.
        task: crate::control::task::TaskGains,
        /// The null-space `γ` of `v_0 = v_d − γ (η − η_d)`.
        gamma: Vec<f64>,
        /// Damping `kd1`.
        kd1: Vec<f64>,
    },
    /// Task-space adaptive PBC ([`crate::task_apbc`]); internal state
    /// `[α̂, τ̂_p]` as [`Self::Apbc`].
    TaskApbc {
        /// The frame, its reference and the task gains.
        task: crate::control::task::TaskGains,
        /// The null-space `γ`.
        gamma: Vec<f64>,
        /// Damping `kd1`.
        kd1: Vec<f64>,
        /// `Γ_α`, one per parameter (zero: that parameter is not adapted).
        gamma_alpha: Vec<f64>,
        /// `Γ_d`, one per coordinate.
        gamma_d: Vec<f64>,
        /// Adapt `α̂`.
        adapt_parameters: bool,
        /// Adapt `τ̂_p`.
        adapt_disturbance: bool,
        /// Robust modification of the adaptive law (none: the pure integrators).
        robust: Option<crate::Robust>,
    },
    /// The kinematic resolved-rate baseline ([`crate::task_kinematic`]): commanded rates
    /// from the task, integrated to `η_c` (internal state, `n` entries), tracked by a
    /// joint-space PD without a dynamic model.
    TaskKinematic {
        /// The frame, its reference and the task gains.
        task: crate::control::task::TaskGains,
        /// The null-space `γ` of `η̇_null = v_d − γ (η − η_d)`.
        gamma: Vec<f64>,
        /// `K_p` of the joint-space PD.
        kp: Vec<f64>,
        /// `K_d` of the joint-space PD.
        kd: Vec<f64>,
        /// Add the nominal model's gravity torque.
        gravity: bool,
    },
}

impl DynController {
    /// The indices into `α` whose estimates this controller adapts: those with `Γ_α > 0`
    /// of an adaptive law (`apbc`, `apbc-rbf`, `task-apbc`) with `adapt_parameters`; none
    /// for every other controller.
    pub fn adapted_parameters(&self) -> Vec<usize> {
        match self {
            Self::Apbc {
                gamma_alpha,
                adapt_parameters: true,
                ..
            }
            | Self::ApbcRbf {
                gamma_alpha,
                adapt_parameters: true,
                ..
            }
            | Self::TaskApbc {
                gamma_alpha,
                adapt_parameters: true,
                ..
            } => (0..gamma_alpha.len()).filter(|&k| gamma_alpha[k] > 0.0).collect(),
            _ => Vec::new(),
        }
    }

    /// The paper's controller `c` with the same gains.
    pub fn from_paper(c: &AnyController) -> Self {
        match c {
            AnyController::Pid(c) => Self::Pid {
                kp: c.kp.to_vec(),
                ki: c.ki.to_vec(),
                kd: c.kd.to_vec(),
            },
            AnyController::Pbc(c) => Self::Pbc {
                gamma: c.gamma.to_vec(),
                kd1: c.kd1.to_vec(),
            },
            AnyController::Apbc(c) => Self::Apbc {
                gamma: c.gamma.to_vec(),
                kd1: c.kd1.to_vec(),
                // The paper model has 6 parameters, the `rigid` one 7; entries beyond
                // `gamma_alpha` are not adapted (gain zero).
                gamma_alpha: (0..crate::N_ALPHA)
                    .map(|k| c.gamma_alpha.get(k).copied().unwrap_or(0.0))
                    .collect(),
                gamma_d: c.gamma_d.to_vec(),
                adapt_parameters: c.adapt_parameters,
                adapt_disturbance: c.adapt_disturbance,
                robust: c.robust.clone(),
            },
            AnyController::ComputedTorque(c) => Self::ComputedTorque {
                kp: c.kp.to_vec(),
                kd: c.kd.to_vec(),
            },
            AnyController::ApbcRbf(_) | AnyController::Rbf(_) => Self::from_paper_on(c, None),
            AnyController::TaskPbc(c) => Self::TaskPbc {
                task: crate::control::paper_task::gains(c.task.as_ref(), c.lambda, c.damping),
                gamma: c.gamma.to_vec(),
                kd1: c.kd1.to_vec(),
            },
            AnyController::TaskApbc(c) => Self::TaskApbc {
                task: crate::control::paper_task::gains(c.task.as_ref(), c.lambda, c.damping),
                gamma: c.gamma.to_vec(),
                kd1: c.kd1.to_vec(),
                // As `apbc`: entries beyond `gamma_alpha` are not adapted.
                gamma_alpha: (0..crate::N_ALPHA)
                    .map(|k| c.gamma_alpha.get(k).copied().unwrap_or(0.0))
                    .collect(),
                gamma_d: c.gamma_d.to_vec(),
                adapt_parameters: c.adapt_parameters,
                adapt_disturbance: c.adapt_disturbance,
                robust: c.robust.clone(),
            },
        }
    }

    /// The paper's controller `c` for a run whose reference is `reference` (on a robot of
    /// `geometry`) over `horizon` seconds: [`Self::from_paper`], with an RBF network's
    /// centres over the reference's range ([`crate::reference_ranges`]). Without a
    /// reference, over `[−1, 1]` for every input taken from the reference.
    pub fn from_paper_on(c: &AnyController, reference: Option<(&Reference, &crate::Geometry, f64)>) -> Self {
        let names: Vec<String> = crate::table::COORDINATES.map(String::from).to_vec();
        let ranges = reference.map_or_else(Vec::new, |(r, geometry, horizon)| {
            let wheels = r.wheel_rates(geometry);
            crate::reference_ranges(4, horizon, REFERENCE_RANGE_SAMPLES, |t, eta, v| {
                let s = r.sample(t, wheels);
                eta.copy_from_slice(s.eta.as_slice());
                v.copy_from_slice(s.v.as_slice());
            })
        });
        let network = |spec: &crate::RbfSpec| crate::RbfNetwork::new(spec, &names, &ranges);
        match c {
            AnyController::ApbcRbf(c) => Self::ApbcRbf {
                gamma: c.gamma.to_vec(),
                kd1: c.kd1.to_vec(),
                gamma_alpha: (0..crate::N_ALPHA)
                    .map(|k| c.gamma_alpha.get(k).copied().unwrap_or(0.0))
                    .collect(),
                gamma_d: c.gamma_d.to_vec(),
                adapt_parameters: c.adapt_parameters,
                adapt_disturbance: c.adapt_disturbance,
                robust: c.robust.clone(),
                network: network(&c.network),
            },
            AnyController::Rbf(c) => Self::Rbf {
                gamma: c.gamma.to_vec(),
                kd1: c.kd1.to_vec(),
                network: network(&c.network),
            },
            _ => Self::from_paper(c),
        }
    }

    /// Short name (`pid`, `pbc`, `apbc`, `computed-torque`).
    pub fn name(&self) -> &'static str {
        match self {
            Self::Pid { .. } => "pid",
            Self::Pbc { .. } => "pbc",
            Self::Apbc { .. } => "apbc",
            Self::ComputedTorque { .. } => "computed-torque",
            Self::ApbcRbf { .. } => "apbc-rbf",
            Self::Rbf { .. } => "rbf",
            Self::TaskPbc { .. } => "task-pbc",
            Self::TaskApbc { .. } => "task-apbc",
            Self::TaskKinematic { .. } => "task-kinematic",
        }
    }

    /// The task of a task-space controller (`task-pbc`, `task-apbc`, `task-kinematic`).
    pub fn task(&self) -> Option<&crate::control::task::TaskGains> {
        match self {
            Self::TaskPbc { task, .. } | Self::TaskApbc { task, .. } | Self::TaskKinematic { task, .. } => Some(task),
            _ => None,
        }
    }

    /// The RBF network, for the neural controllers.
    pub fn network(&self) -> Option<&crate::RbfNetwork> {
        match self {
            Self::ApbcRbf { network, .. } | Self::Rbf { network, .. } => Some(network),
            _ => None,
        }
    }

    /// Number of internal states for `n` coordinates and `p` parameters.
    pub fn n_states(&self, n: usize, p: usize) -> usize {
        match self {
            Self::Pid { .. } | Self::TaskKinematic { .. } => n,
            Self::Apbc { .. } | Self::TaskApbc { .. } => p + n,
            Self::ApbcRbf { network, .. } => p + n + network.n_weights(),
            Self::Rbf { network, .. } => network.n_weights(),
            Self::Pbc { .. } | Self::ComputedTorque { .. } | Self::TaskPbc { .. } => 0,
        }
    }

    /// Checks the signs of the gains of the four classic laws as their fixed-size forms do
    /// ([`crate::Pid::validate`], …): `kp, kd, γ, kd1 > 0`, `ki, Γ_α, Γ_d ≥ 0`, every gain
    /// finite. The other laws' gains are checked where they are read (their scenario
    /// sections).
    ///
    /// # Errors
    /// [`crate::GainError::OutOfRange`] naming the gain and its index.
    pub fn check_gains(&self) -> Result<(), crate::GainError> {
        use crate::control::controller::check;
        match self {
            Self::Pid { kp, ki, kd } => {
                check("kp", kp, 0.0, true)?;
                check("ki", ki, 0.0, false)?;
                check("kd", kd, 0.0, true)
            }
            Self::Pbc { gamma, kd1 } => {
                check("gamma", gamma, 0.0, true)?;
                check("kd1", kd1, 0.0, true)
            }
            Self::Apbc {
                gamma,
                kd1,
                gamma_alpha,
                gamma_d,
                ..
            } => {
                check("gamma", gamma, 0.0, true)?;
                check("kd1", kd1, 0.0, true)?;
                check("gamma_alpha", gamma_alpha, 0.0, false)?;
                check("gamma_d", gamma_d, 0.0, false)
            }
            Self::ComputedTorque { kp, kd } => {
                check("kp", kp, 0.0, true)?;
                check("kd", kd, 0.0, true)
            }
            _ => Ok(()),
        }
    }

    /// Checks that every gain list has one entry per coordinate (`Γ_α`: per parameter).
    ///
    /// # Errors
    /// [`LoopError::Length`] naming the list.
    pub fn check_lengths(&self, n: usize, p: usize) -> Result<(), LoopError> {
        match self {
            Self::Pid { kp, ki, kd } => {
                length("kp", kp.len(), n)?;
                length("ki", ki.len(), n)?;
                length("kd", kd.len(), n)
            }
            Self::Pbc { gamma, kd1 } | Self::Rbf { gamma, kd1, .. } => {
                length("gamma", gamma.len(), n)?;
                length("kd1", kd1.len(), n)
            }
            Self::Apbc {
                gamma,
                kd1,
                gamma_alpha,
                gamma_d,
                ..
            }
            | Self::ApbcRbf {
                gamma,
                kd1,
                gamma_alpha,
                gamma_d,
                ..
            } => {
                length("gamma", gamma.len(), n)?;
                length("kd1", kd1.len(), n)?;
                length("gamma_alpha", gamma_alpha.len(), p)?;
                length("gamma_d", gamma_d.len(), n)
            }
            Self::ComputedTorque { kp, kd } => {
                length("kp", kp.len(), n)?;
                length("kd", kd.len(), n)
            }
            Self::TaskPbc { gamma, kd1, .. } => {
                length("gamma", gamma.len(), n)?;
                length("kd1", kd1.len(), n)
            }
            Self::TaskApbc {
                gamma,
                kd1,
                gamma_alpha,
                gamma_d,
                ..
            } => {
                length("gamma", gamma.len(), n)?;
                length("kd1", kd1.len(), n)?;
                length("gamma_alpha", gamma_alpha.len(), p)?;
                length("gamma_d", gamma_d.len(), n)
            }
            Self::TaskKinematic { gamma, kp, kd, .. } => {
                length("gamma", gamma.len(), n)?;
                length("kp", kp.len(), n)?;
                length("kd", kd.len(), n)
            }
        }
    }

    /// Whether the controller exposes the sliding variable `s`.
    pub fn has_sliding(&self) -> bool {
        matches!(
            self,
            Self::Pbc { .. } | Self::Apbc { .. } | Self::ApbcRbf { .. } | Self::Rbf { .. }
        )
    }

    pub(crate) fn initial_state(&self, nominal: &[f64], z: &mut [f64]) {
        z.fill(0.0);
        if let Self::Apbc { .. } | Self::ApbcRbf { .. } | Self::TaskApbc { .. } = self {
            z[..nominal.len()].copy_from_slice(nominal);
        }
    }

    /// Moves the internal state `z` back into its admissible set after an integrator
    /// step: the box of a `projection` robust adaptation ([`laws::project_estimate`]), and
    /// the ball `‖Ŵ‖_F ≤ W_max` of a network's projection ([`crate::RbfNetwork::project`]);
    /// nothing for any other controller.
    pub fn project(&self, z: &mut [f64]) {
        if let Self::Apbc { robust: Some(r), .. }
        | Self::ApbcRbf { robust: Some(r), .. }
        | Self::TaskApbc { robust: Some(r), .. } = self
        {
            laws::project_estimate(r, z);
        }
        if let Some(net) = self.network() {
            let nw = net.n_weights();
            let len = z.len();
            net.project(&mut z[len - nw..]);
        }
    }

    fn adaptation(&self) -> Option<Adaptation<'_>> {
        match self {
            Self::Apbc {
                gamma_alpha,
                gamma_d,
                adapt_parameters,
                adapt_disturbance,
                ..
            }
            | Self::ApbcRbf {
                gamma_alpha,
                gamma_d,
                adapt_parameters,
                adapt_disturbance,
                ..
            }
            | Self::TaskApbc {
                gamma_alpha,
                gamma_d,
                adapt_parameters,
                adapt_disturbance,
                ..
            } => Some(Adaptation {
                gamma_alpha,
                gamma_d,
                parameters: *adapt_parameters,
                disturbance: *adapt_disturbance,
            }),
            _ => None,
        }
    }

    /// `τ` into `tau` and the internal state's derivative into `z_dot`.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn control<M: RobotModel>(
        &self,
        model: &M,
        nominal: &VectorP<M>,
        u: &Tracking<'_, M>,
        z: &[f64],
        z_dot: &mut [f64],
        b: &mut LawBuffers<M>,
        tau: &mut VectorN<M>,
    ) where
        DefaultAllocator:
            Allocator<M::N> + Allocator<M::P> + Allocator<M::N, M::N> + Allocator<M::N, M::P> + Allocator<M::P, M::N>,
    {
        match self {
            Self::Pid { kp, ki, kd } => laws::pid(kp, ki, kd, u, z, z_dot, tau),
            Self::Pbc { gamma, kd1 } => laws::pbc(model, gamma, kd1, nominal, u, b, tau),
            Self::Apbc { gamma, kd1, robust, .. } => {
                let adapt = self.adaptation().expect("apbc adapts");
                laws::apbc(model, gamma, kd1, &adapt, u, z, z_dot, b, tau);
                // Robust adaptation changes the rates of the estimates only, never the torque.
                if let Some(r) = robust {
                    laws::robust_rates(r, &adapt, nominal.as_slice(), b.s.as_slice(), z, z_dot);
                }
            }
            Self::ComputedTorque { kp, kd } => laws::computed_torque(model, kp, kd, nominal, u, b, tau),
            Self::ApbcRbf {
                gamma,
                kd1,
                robust,
                network,
                ..
            } => {
                let adapt = self.adaptation().expect("apbc-rbf adapts");
                let pn = b.ys.len() + b.e.len();
                laws::apbc(model, gamma, kd1, &adapt, u, z, z_dot, b, tau);
                if let Some(r) = robust {
                    laws::robust_rates(r, &adapt, nominal.as_slice(), b.s.as_slice(), z, z_dot);
                }
                laws::network(network, u, &z[pn..], &mut z_dot[pn..], b);
                *tau += &b.tau_nn;
            }
            Self::Rbf { gamma, kd1, network } => {
                laws::sliding(gamma, u, b);
                laws::network(network, u, z, z_dot, b);
                for i in 0..tau.len() {
                    tau[i] = b.tau_nn[i] - kd1[i] * b.s[i];
                }
            }
            Self::TaskPbc { task, gamma, kd1 } => {
                // Checked before the run (`DynSimulation::check`); a failure here leaves a
                // non-finite torque, which the loop reports.
                if crate::control::task::task_pbc(model, task, gamma, kd1, nominal, u, b, tau).is_err() {
                    tau.fill(f64::NAN);
                }
            }
            Self::TaskApbc {
                task,
                gamma,
                kd1,
                robust,
                ..
            } => {
                let adapt = self.adaptation().expect("task-apbc adapts");
                if crate::control::task::task_apbc(model, task, gamma, kd1, &adapt, u, z, z_dot, b, tau).is_err() {
                    tau.fill(f64::NAN);
                } else if let Some(r) = robust {
                    // As apbc: the rates of the estimates only, with the task-space s.
                    laws::robust_rates(r, &adapt, nominal.as_slice(), b.s.as_slice(), z, z_dot);
                }
            }
            Self::TaskKinematic {
                task,
                gamma,
                kp,
                kd,
                gravity,
            } => {
                let pd = crate::control::resolved_rate::KinematicPd {
                    kp,
                    kd,
                    gravity: *gravity,
                };
                let r = crate::control::resolved_rate::task_kinematic(
                    model, task, gamma, &pd, nominal, u, z, z_dot, b, tau,
                );
                if r.is_err() {
                    tau.fill(f64::NAN);
                }
            }
        }
    }

    /// The Lyapunov function at the plant's true `alpha` and external torque `dist`; the
    /// sliding quantities are left in `b`.
    fn lyapunov<M: RobotModel>(
        &self,
        model: &M,
        u: &Tracking<'_, M>,
        z: &[f64],
        alpha: &VectorP<M>,
        dist: &VectorN<M>,
        b: &mut LawBuffers<M>,
    ) -> Option<f64>
    where
        DefaultAllocator:
            Allocator<M::N> + Allocator<M::P> + Allocator<M::N, M::N> + Allocator<M::N, M::P> + Allocator<M::P, M::N>,
    {
        let (gamma, kd1) = match self {
            Self::Pbc { gamma, kd1 }
            | Self::Apbc { gamma, kd1, .. }
            | Self::ApbcRbf { gamma, kd1, .. }
            | Self::Rbf { gamma, kd1, .. } => (gamma, kd1),
            _ => return None,
        };
        laws::sliding(gamma, u, b);
        // With a network, the Lyapunov function has the term ½ tr(W̃ᵀ Γ_W⁻¹ W̃) of weights
        // W* that are not known: none is reported (the sliding quantities are left in `b`).
        if self.network().is_some() {
            return None;
        }
        let base = laws::lyapunov_base(model, gamma, kd1, alpha, u, b);
        Some(match self.adaptation() {
            Some(adapt) => laws::lyapunov_adaptive(base, &adapt, z, alpha.as_slice(), dist.as_slice()),
            None => base,
        })
    }
}

/// The reference of every coordinate: the base drives the path of [`BaseReference`]
/// (through the wheels, [`RobotModel::wheel_rates`]), every other coordinate follows its
/// [`Signal`] (`joints[i]` is coordinate `i + 2`).
#[derive(Clone, Debug, PartialEq)]
pub struct DynReference {
    /// The base's path.
    pub base: BaseReference,
    /// One signal per coordinate after the wheels.
    pub joints: Vec<Signal>,
}

impl DynReference {
    /// The reference at `t` into `eta_d`, `v_d` and `a_d` (one entry per coordinate): the
    /// wheels at the constant rates `wheel_rates` ([`RobotModel::wheel_rates`] of the base's
    /// path), every other coordinate on its signal.
    pub fn sample_into(&self, t: f64, wheel_rates: [f64; 2], eta_d: &mut [f64], v_d: &mut [f64], a_d: &mut [f64]) {
        let [wr, wl] = wheel_rates;
        eta_d[0] = wr * t;
        eta_d[1] = wl * t;
        v_d[0] = wr;
        v_d[1] = wl;
        a_d[0] = 0.0;
        a_d[1] = 0.0;
        for (i, sig) in self.joints.iter().enumerate() {
            let (p, v, a) = sig.eval(t);
            eta_d[2 + i] = p;
            v_d[2 + i] = v;
            a_d[2 + i] = a;
        }
    }

    /// The paper's reference.
    pub fn from_paper(r: &Reference) -> Self {
        Self {
            base: r.base,
            joints: vec![r.theta_1.clone(), r.theta_2.clone()],
        }
    }
}

/// External torques on the coordinates from `start` on: `scale · Σ channels[i]` on
/// coordinate `i`.
#[derive(Clone, Debug, PartialEq)]
pub struct JointDisturbance {
    /// Switch-on time (s).
    pub start: f64,
    /// Factor on every channel.
    pub scale: f64,
    /// One list of harmonics per coordinate (N·m or N).
    pub channels: Vec<Vec<Harmonic>>,
}

/// Time-varying plant parameters from `start` on: entry `k` of `α` plus `Σ channels[k]`.
#[derive(Clone, Debug, PartialEq)]
pub struct AlphaPerturbation {
    /// Switch-on time (s).
    pub start: f64,
    /// One list of harmonics per parameter.
    pub channels: Vec<Vec<Harmonic>>,
}

/// A step change of the plant's parameters at `start` (a payload attached, say):
/// `α += delta` from then on.
#[derive(Clone, Debug, PartialEq)]
pub struct ParameterStep {
    /// Time of the change (s).
    pub start: f64,
    /// The change, one entry per parameter.
    pub delta: Vec<f64>,
}

/// The simulated robot of the general loop: model, true parameters, what disturbs it.
#[derive(Clone, Debug)]
pub struct DynPlant<M: RobotModel>
where
    DefaultAllocator:
        Allocator<M::N> + Allocator<M::P> + Allocator<M::N, M::N> + Allocator<M::N, M::P> + Allocator<M::P, M::N>,
{
    /// Model and geometry.
    pub robot: M,
    /// True `α` before any perturbation.
    pub alpha: VectorP<M>,
    /// External torques.
    pub disturbance: Option<JointDisturbance>,
    /// Parameters varying in time.
    pub perturbation: Option<AlphaPerturbation>,
    /// Step changes of the parameters (payloads).
    pub steps: Vec<ParameterStep>,
    /// Torque and rate limits of the actuators, if applied (see [`crate::Actuators`]).
    pub actuators: Option<crate::Actuators>,
    /// Friction in the plant, unknown to the controller, if applied.
    pub friction: Option<crate::Friction>,
    /// What the controller measures, if not the true state (sampled-data control only;
    /// see [`crate::Sensors`]).
    pub sensors: Option<crate::Sensors>,
    /// Stops at the joints' position limits, unknown to the controller, if applied (see
    /// [`crate::JointStops`]).
    pub stops: Option<crate::JointStops>,
}

impl DynPlant<crate::MobileManipulator> {
    /// The paper's plant.
    pub fn from_paper(p: &Plant) -> Self {
        Self {
            robot: p.robot,
            alpha: p.alpha,
            disturbance: p.disturbance.as_ref().map(|d| JointDisturbance {
                start: d.start,
                scale: d.scale,
                channels: d.channels().iter().map(|c| c.1.to_vec()).collect(),
            }),
            perturbation: p.perturbation.as_ref().map(|q| AlphaPerturbation {
                start: q.start,
                channels: q.channels().iter().map(|c| c.1.to_vec()).collect(),
            }),
            steps: p.steps.clone(),
            actuators: p.actuators.clone(),
            friction: p.friction.clone(),
            sensors: p.sensors.clone(),
            // The paper's models have no joint limits.
            stops: None,
        }
    }
}

/// The initial state of the general loop.
#[derive(Clone, Debug, PartialEq)]
pub struct DynInitial {
    /// `[x, y, θ]` of the root frame.
    pub base: [f64; 3],
    /// `η(0)`.
    pub eta: Vec<f64>,
    /// `v(0)`.
    pub v: Vec<f64>,
}

impl DynInitial {
    /// The paper's initial state.
    pub fn from_paper(i: &InitialState) -> Self {
        Self {
            base: [i.q[0], i.q[1], i.q[2]],
            eta: vec![i.wheels[0], i.wheels[1], i.q[3], i.q[4]],
            v: i.v.to_vec(),
        }
    }
}

/// One output sample of the general loop (every vector in `η`'s order, see
/// [`RobotModel::coordinate_names`]).
#[derive(Clone, Debug, PartialEq)]
pub struct DynRecord {
    /// Time (s).
    pub t: f64,
    /// `q = [x, y, θ, η…]`.
    pub q: DVector<f64>,
    /// `η`.
    pub eta: DVector<f64>,
    /// `η_d`.
    pub eta_d: DVector<f64>,
    /// `v`.
    pub v: DVector<f64>,
    /// `v_d`.
    pub v_d: DVector<f64>,
    /// The torque the plant receives `τ` (without the external torque): the
    /// controller's command after the actuator limits, where there are any.
    pub tau: DVector<f64>,
    /// The controller's command, when actuators are limited (`None` otherwise: then the
    /// plant receives the command, `tau`).
    pub tau_cmd: Option<DVector<f64>>,
    /// External torque.
    pub tau_dist: DVector<f64>,
    /// The plant's true `α` at `t`.
    pub alpha: DVector<f64>,
    /// The sliding variable `s` (passivity-based controllers).
    pub s: Option<DVector<f64>>,
    /// `α̂` (adaptive controller).
    pub alpha_hat: Option<DVector<f64>>,
    /// `τ̂_p` (adaptive controller).
    pub tau_hat: Option<DVector<f64>>,
    /// `‖Ŵ‖_F` (neural controllers).
    pub rbf_weight_norm: Option<f64>,
    /// The network's torque `Ŵᵀ φ(x)` per coordinate (neural controllers; 0 where a
    /// coordinate has no network), the one applied (held over a sample).
    pub rbf_tau: Option<DVector<f64>>,
    /// The Lyapunov function (passivity-based controllers).
    pub lyapunov: Option<f64>,
    /// `∫₀ᵗ ‖τ‖² dt`.
    pub effort: f64,
    /// The task-space controller's frame: its position and its reference
    /// `[x, y, z, x_d, y_d, z_d]` (m, world; `None` for the other controllers).
    pub task: Option<[f64; 6]>,
    /// The rotation error `e_R = log(R R_dᵀ)^∨` (rad, world) of a task-space controller
    /// with an orientation task (`None` otherwise).
    pub task_orientation: Option<[f64; 3]>,
}

impl DynRecord {
    fn new(n: usize, p: usize, c: &DynController, limited: bool) -> Self {
        let z = |k| DVector::zeros(k);
        let adaptive = matches!(
            c,
            DynController::Apbc { .. } | DynController::ApbcRbf { .. } | DynController::TaskApbc { .. }
        );
        let neural = c.network().is_some();
        Self {
            t: 0.0,
            q: z(n + 3),
            eta: z(n),
            eta_d: z(n),
            v: z(n),
            v_d: z(n),
            tau: z(n),
            tau_cmd: limited.then(|| z(n)),
            tau_dist: z(n),
            alpha: z(p),
            s: c.has_sliding().then(|| z(n)),
            alpha_hat: adaptive.then(|| z(p)),
            tau_hat: adaptive.then(|| z(n)),
            rbf_weight_norm: neural.then_some(0.0),
            rbf_tau: neural.then(|| z(n)),
            lyapunov: (c.has_sliding() && !neural).then_some(0.0),
            effort: 0.0,
            task: c.task().is_some().then_some([0.0; 6]),
            task_orientation: c.task().is_some_and(|t| t.orientation.is_some()).then_some([0.0; 3]),
        }
    }

    /// Whether every number of the record is finite.
    pub fn is_finite(&self) -> bool {
        let fin = |v: &DVector<f64>| v.iter().all(|x| x.is_finite());
        let opt = |v: &Option<DVector<f64>>| v.as_ref().is_none_or(fin);
        self.t.is_finite()
            && self.effort.is_finite()
            && self.lyapunov.is_none_or(f64::is_finite)
            && self.rbf_weight_norm.is_none_or(f64::is_finite)
            && [
                &self.q,
                &self.eta,
                &self.eta_d,
                &self.v,
                &self.v_d,
                &self.tau,
                &self.tau_dist,
                &self.alpha,
            ]
            .iter()
            .all(|v| fin(v))
            && opt(&self.tau_cmd)
            && opt(&self.s)
            && opt(&self.alpha_hat)
            && opt(&self.tau_hat)
            && opt(&self.rbf_tau)
    }

    /// Tracking error `e_i = η_i − η_d,i` of coordinate `i`.
    pub fn error(&self, i: usize) -> f64 {
        self.eta[i] - self.eta_d[i]
    }
}

/// The general loop at one integrator step point (`t = 0` and the end of every step).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DynStepPoint<'a> {
    /// Time (s).
    pub t: f64,
    /// Tracking error `e = η − η_d`, one entry per coordinate.
    pub error: &'a [f64],
    /// `∫₀ᵗ ‖τ‖² dt`.
    pub effort: f64,
    /// `η`.
    pub eta: &'a [f64],
    /// `v`.
    pub v: &'a [f64],
    /// `η_d`.
    pub eta_d: &'a [f64],
    /// `v_d`.
    pub v_d: &'a [f64],
}

/// Receives the records of a general-loop run, in time order.
pub trait DynObserver {
    /// Called at every output time.
    fn observe(&mut self, record: &DynRecord);
    /// Called at `t = 0` and at the end of every integrator step (after the output
    /// records inside that step). Does nothing unless overridden.
    #[inline]
    fn observe_step(&mut self, _point: &DynStepPoint<'_>) {}
}

impl<F: FnMut(&DynRecord)> DynObserver for F {
    fn observe(&mut self, record: &DynRecord) {
        self(record)
    }
}

/// The inputs at one instant, in the model's dimensions.
struct Sample<M: RobotModel>
where
    DefaultAllocator:
        Allocator<M::N> + Allocator<M::P> + Allocator<M::N, M::N> + Allocator<M::N, M::P> + Allocator<M::P, M::N>,
{
    eta_d: VectorN<M>,
    v_d: VectorN<M>,
    a_d: VectorN<M>,
    dist: VectorN<M>,
    alpha: VectorP<M>,
    /// The time of the sample (s).
    time: f64,
    /// The wheel rates the sample was made with, once one was made: [`DynSimulation::inputs`]
    /// at the same `time` and rates (the same bits) keeps it, a function of those alone.
    made_with: Option<[u64; 2]>,
    /// The run's distinct oscillators `(ω, φ)`, evaluated once per sample.
    osc: Oscillators,
}

/// The distinct `(ω, φ)` of a run's harmonics (the reference's, then the external
/// torques', then the parameter variation's, each in the file's order), so that one
/// `sin_cos` serves every harmonic of the same frequency and phase: the same bits as one
/// `sin_cos` per harmonic, as the paper loop's oscillator bank (`sim/time_inputs.rs`).
struct Oscillators {
    /// `(ω, φ)` of each distinct oscillator.
    keys: Vec<(f64, f64)>,
    /// Which inputs use it: the reference, the external torques, the parameter variation.
    feeds: Vec<[bool; 3]>,
    /// `(sin, cos)(ω t + φ)` of each at the sample's time (where used).
    values: Vec<(f64, f64)>,
    /// The oscillator of each harmonic, in the order above.
    of: Vec<usize>,
}

impl Oscillators {
    fn new(groups: [Vec<&[Harmonic]>; 3]) -> Self {
        let mut o = Self {
            keys: Vec::new(),
            feeds: Vec::new(),
            values: Vec::new(),
            of: Vec::new(),
        };
        for (g, lists) in groups.iter().enumerate() {
            for h in lists.iter().flat_map(|l| l.iter()) {
                let key = (h.frequency, h.phase);
                let same = |k: &(f64, f64)| k.0.to_bits() == key.0.to_bits() && k.1.to_bits() == key.1.to_bits();
                let i = match o.keys.iter().position(same) {
                    Some(i) => i,
                    None => {
                        o.keys.push(key);
                        o.feeds.push([false; 3]);
                        o.values.push((0.0, 1.0));
                        o.keys.len() - 1
                    }
                };
                o.feeds[i][g] = true;
                o.of.push(i);
            }
        }
        o
    }

    /// Evaluates every oscillator that feeds an input that is on (`on`: the reference,
    /// the external torques, the parameter variation) at `t`.
    fn evaluate(&mut self, t: f64, on: [bool; 3]) {
        for ((k, feeds), value) in self.keys.iter().zip(&self.feeds).zip(&mut self.values) {
            if (0..3).any(|g| feeds[g] && on[g]) {
                *value = crate::sin_cos(k.0 * t + k.1);
            }
        }
    }
}

/// Every buffer of one run, made once.
struct Work<M: RobotModel>
where
    DefaultAllocator:
        Allocator<M::N> + Allocator<M::P> + Allocator<M::N, M::N> + Allocator<M::N, M::P> + Allocator<M::P, M::N>,
{
    pose: M::Pose,
    plant: M::Workspace,
    law: LawBuffers<M>,
    eta: VectorN<M>,
    v: VectorN<M>,
    tau: VectorN<M>,
    /// The controller's command (`tau` is what the plant receives).
    cmd: VectorN<M>,
    total: VectorN<M>,
    vdot: VectorN<M>,
    sample: Sample<M>,
    z_dot: Vec<f64>,
    held_tau: VectorN<M>,
    held_cmd: VectorN<M>,
    held_z_dot: Vec<f64>,
    error: Vec<f64>,
    record: DynRecord,
}

/// Whether every entry of `x` is finite: every entry looked at (no early exit), so that
/// the loop over the state is a few vector instructions.
#[inline]
fn all_finite(x: &[f64]) -> bool {
    x.iter().fold(true, |acc, v| acc & v.is_finite())
}

/// The RK4 stages of one run, made once.
struct Stages {
    k: [DVector<f64>; 4],
    xt: DVector<f64>,
}

/// Why a right-hand side could not be evaluated.
#[derive(Clone, Copy)]
enum RhsFault {
    NonFinite,
    Singular,
}

/// A closed-loop simulation of one controller on one plant, for any [`RobotModel`].
#[derive(Clone, Debug)]
pub struct DynSimulation<'a, M: RobotModel>
where
    DefaultAllocator:
        Allocator<M::N> + Allocator<M::P> + Allocator<M::N, M::N> + Allocator<M::N, M::P> + Allocator<M::P, M::N>,
{
    /// The plant.
    pub plant: &'a DynPlant<M>,
    /// The nominal parameters the controller knows.
    pub nominal: VectorP<M>,
    /// The reference.
    pub reference: &'a DynReference,
    /// The controller.
    pub controller: &'a DynController,
    /// The initial state.
    pub initial: DynInitial,
    /// Integration and output settings ([`Method::Dopri5`] without a sample period).
    pub settings: SimulationSettings,
}

impl<M: RobotModel> DynSimulation<'_, M>
where
    DefaultAllocator:
        Allocator<M::N> + Allocator<M::P> + Allocator<M::N, M::N> + Allocator<M::N, M::P> + Allocator<M::P, M::N>,
{
    fn n(&self) -> usize {
        self.plant.robot.n().value()
    }

    fn p(&self) -> usize {
        self.plant.robot.p().value()
    }

    fn nz(&self) -> usize {
        self.controller.n_states(self.n(), self.p())
    }

    /// Length of the closed-loop state.
    pub fn state_dim(&self) -> usize {
        2 + 2 * self.n() + 1 + self.nz()
    }

    /// Checks that every list has one entry per coordinate or parameter.
    ///
    /// # Errors
    /// [`LoopError::Length`] naming the list.
    pub fn check(&self) -> Result<(), LoopError> {
        let (n, p) = (self.n(), self.p());
        self.controller.check_lengths(n, p)?;
        length("reference.joints", self.reference.joints.len() + 2, n)?;
        length("initial.eta", self.initial.eta.len(), n)?;
        length("initial.v", self.initial.v.len(), n)?;
        length("nominal", self.nominal.len(), p)?;
        if let Some(d) = &self.plant.disturbance {
            length("disturbance", d.channels.len(), n)?;
        }
        if let Some(q) = &self.plant.perturbation {
            length("perturbation", q.channels.len(), p)?;
        }
        for s in &self.plant.steps {
            length("parameter step", s.delta.len(), p)?;
        }
        self.check_realism()?;
        if matches!(self.settings.method, Method::Dopri5(_)) && self.settings.sample_period.is_some() {
            return Err(LoopError::SampledDopri5);
        }
        if let Some(task) = self.controller.task() {
            let robot = &self.plant.robot;
            let mut ws = robot
                .task_frame_workspace()
                .ok_or_else(|| LoopError::Task(crate::ModelError::NoFrames.to_string()))?;
            let q = vec![0.0; n + 3];
            match robot.task_frame(&mut ws, &q, &q[3..], &task.frame) {
                Some(Ok(_)) => {}
                Some(Err(e)) => return Err(LoopError::Task(e.to_string())),
                None => return Err(LoopError::Task(crate::ModelError::NoFrames.to_string())),
            }
        }
        Ok(())
    }

    fn work(&self) -> Work<M> {
        let robot = &self.plant.robot;
        let (nd, pd) = (robot.n(), robot.p());
        let vn = || OVector::<f64, M::N>::zeros_generic(nd, Const::<1>);
        Work {
            pose: robot.empty_pose(),
            plant: robot.workspace(),
            law: {
                let mut law = LawBuffers::new(robot);
                if self.controller.task().is_some() {
                    law.task = crate::control::task::TaskBuffers::new(robot).map(Box::new);
                }
                law
            },
            eta: vn(),
            v: vn(),
            tau: vn(),
            cmd: vn(),
            total: vn(),
            vdot: vn(),
            sample: Sample {
                eta_d: vn(),
                v_d: vn(),
                a_d: vn(),
                dist: vn(),
                alpha: OVector::zeros_generic(pd, Const::<1>),
                time: 0.0,
                made_with: None,
                osc: Oscillators::new([
                    self.reference.joints.iter().map(|j| j.harmonics.as_slice()).collect(),
                    self.plant
                        .disturbance
                        .iter()
                        .flat_map(|d| d.channels.iter().map(Vec::as_slice))
                        .collect(),
                    self.plant
                        .perturbation
                        .iter()
                        .flat_map(|q| q.channels.iter().map(Vec::as_slice))
                        .collect(),
                ]),
            },
            z_dot: vec![0.0; self.nz()],
            held_tau: vn(),
            held_cmd: vn(),
            held_z_dot: vec![0.0; self.nz()],
            error: vec![0.0; self.n()],
            record: DynRecord::new(self.n(), self.p(), self.controller, self.plant.actuators.is_some()),
        }
    }

    /// The initial closed-loop state.
    pub fn initial_state(&self) -> DVector<f64> {
        let n = self.n();
        let mut x = DVector::zeros(self.state_dim());
        x[0] = self.initial.base[0];
        x[1] = self.initial.base[1];
        for k in 0..n {
            x[2 + k] = self.initial.eta[k];
            x[2 + n + k] = self.initial.v[k];
        }
        let ctrl = 3 + 2 * n;
        self.controller
            .initial_state(self.nominal.as_slice(), &mut x.as_mut_slice()[ctrl..]);
        if let DynController::TaskKinematic { .. } = self.controller {
            // The commanded coordinates start at the initial ones.
            x.as_mut_slice()[ctrl..ctrl + n].copy_from_slice(&self.initial.eta);
        }
        x
    }

    /// The time-dependent inputs at `t` into `s`.
    ///
    /// They are a function of `t` and `wheel_rates` alone, so a sample made at the same
    /// `t` and rates (the same bits) is kept as it is: an RK4 step evaluates its middle
    /// time twice and its end time (the next step's start) again for the step point and
    /// the next step's first stage.
    fn inputs(&self, t: f64, wheel_rates: [f64; 2], s: &mut Sample<M>) {
        let key = [wheel_rates[0].to_bits(), wheel_rates[1].to_bits()];
        if s.made_with == Some(key) && s.time.to_bits() == t.to_bits() {
            return;
        }
        s.made_with = Some(key);
        s.time = t;
        let dist = self.plant.disturbance.as_ref().filter(|d| t >= d.start);
        let pert = self.plant.perturbation.as_ref().filter(|q| t >= q.start);
        s.osc.evaluate(t, [true, dist.is_some(), pert.is_some()]);
        // Each harmonic with its oscillator's (sin, cos), in the order `Oscillators::new`
        // numbered them: [`Signal::eval`] and [`Harmonic::value`] term for term.
        let (values, of) = (&s.osc.values, &s.osc.of);
        let mut next = 0;
        let [wr, wl] = wheel_rates;
        let (eta_d, v_d, a_d) = (s.eta_d.as_mut_slice(), s.v_d.as_mut_slice(), s.a_d.as_mut_slice());
        (eta_d[0], eta_d[1], v_d[0], v_d[1], a_d[0], a_d[1]) = (wr * t, wl * t, wr, wl, 0.0, 0.0);
        for (i, sig) in self.reference.joints.iter().enumerate() {
            let mut out = (sig.offset + sig.rate * t, sig.rate, 0.0);
            for h in &sig.harmonics {
                let (sn, cs) = values[of[next]];
                next += 1;
                let (f, fd, fdd) = term_derivatives(h.amplitude, h.frequency, h.wave == Wave::Cos, sn, cs);
                out = (out.0 + f, out.1 + fd, out.2 + fdd);
            }
            (eta_d[2 + i], v_d[2 + i], a_d[2 + i]) = out;
        }
        s.dist.fill(0.0);
        if let Some(d) = self.plant.disturbance.as_ref() {
            for (i, hs) in d.channels.iter().enumerate() {
                if dist.is_some() {
                    // Σ scale · value, in the order of the file, as the oscillator bank adds them.
                    let mut acc = 0.0;
                    for (h, &k) in hs.iter().zip(&of[next..]) {
                        let (sn, cs) = values[k];
                        acc += d.scale * term_value(h.amplitude, h.wave == Wave::Cos, sn, cs);
                    }
                    s.dist[i] = acc;
                }
                next += hs.len();
            }
        }
        s.alpha.copy_from(&self.plant.alpha);
        if let Some(q) = self.plant.perturbation.as_ref().filter(|_| pert.is_some()) {
            for (k, hs) in q.channels.iter().enumerate() {
                for (h, &o) in hs.iter().zip(&of[next..]) {
                    let (sn, cs) = values[o];
                    s.alpha[k] += term_value(h.amplitude, h.wave == Wave::Cos, sn, cs);
                }
                next += hs.len();
            }
        }
        crate::sim::simulate::add_steps(s.alpha.as_mut_slice(), &self.plant.steps, t);
    }

    /// Unpacks the state `x` into the pose, `η` and `v` of `w`; returns the heading.
    fn unpack(&self, x: &[f64], w: &mut Work<M>) -> f64 {
        let n = self.n();
        let robot = &self.plant.robot;
        let theta = robot.heading(
            self.initial.base[2],
            x[2] - self.initial.eta[0],
            x[3] - self.initial.eta[1],
        );
        for k in 0..n {
            w.eta[k] = x[2 + k];
            w.v[k] = x[2 + n + k];
        }
        robot.set_pose(&[x[0], x[1], theta], &w.eta, &mut w.pose);
        if let Some(tb) = w.law.task.as_deref_mut() {
            // The task law's q = [x, y, θ, η…] (the paper models' pose holds only the arm).
            tb.configuration[..3].copy_from_slice(&[x[0], x[1], theta]);
            tb.configuration[3..].copy_from_slice(w.eta.as_slice());
        }
        theta
    }

    /// The controller's torque into `w.tau` and its state derivative into `w.z_dot`, at
    /// the state unpacked in `w`.
    fn control(&self, x: &[f64], w: &mut Work<M>) {
        let ctrl = 3 + 2 * self.n();
        let s = &w.sample;
        if let Some(tb) = w.law.task.as_deref_mut() {
            tb.time = s.time;
        }
        let u = Tracking {
            pose: &w.pose,
            eta: &w.eta,
            v: &w.v,
            eta_d: &s.eta_d,
            v_d: &s.v_d,
            a_d: &s.a_d,
        };
        self.controller.control(
            &self.plant.robot,
            &self.nominal,
            &u,
            &x[ctrl..],
            &mut w.z_dot,
            &mut w.law,
            &mut w.tau,
        );
    }

    /// Actuator stage, continuous-time control: the command `w.tau` is kept in `w.cmd`
    /// and `w.tau` becomes the saturated command the plant receives.
    fn saturate(&self, w: &mut Work<M>) {
        w.cmd.copy_from(&w.tau);
        if let Some(a) = &self.plant.actuators {
            a.saturate(w.cmd.as_slice(), w.tau.as_mut_slice());
        }
    }

    /// Actuator stage, sampled-data control: the command `w.tau` is kept in `w.cmd`, and
    /// `w.tau` becomes the torque applied over the next sample of length `period`, from
    /// the one applied over the previous sample (`w.held_tau`, 0 before the first).
    fn actuate(&self, period: f64, w: &mut Work<M>) {
        w.cmd.copy_from(&w.tau);
        if let Some(a) = &self.plant.actuators {
            a.sample(w.cmd.as_slice(), w.held_tau.as_slice(), period, w.tau.as_mut_slice());
        }
    }

    /// Checks that the actuator, friction and sensor lists have one entry per coordinate.
    fn check_realism(&self) -> Result<(), LoopError> {
        let n = self.n();
        if let Some(a) = &self.plant.actuators {
            length("actuators.limit", a.limit.len(), n)?;
            if let Some(r) = &a.rate_limit {
                length("actuators.rate_limit", r.len(), n)?;
            }
        }
        if let Some(f) = &self.plant.friction {
            length("friction.viscous", f.viscous.len(), n)?;
            length("friction.coulomb", f.coulomb.len(), n)?;
            length("friction.smoothing", f.smoothing.len(), n)?;
        }
        if let Some(s) = &self.plant.stops {
            length("limits.lower", s.lower.len(), n)?;
            length("limits.upper", s.upper.len(), n)?;
            length("limits.stiffness", s.stiffness.len(), n)?;
            length("limits.damping", s.damping.len(), n)?;
        }
        if let Some(s) = &self.plant.sensors {
            length("sensors.noise_eta", s.noise_eta.len(), n)?;
            length("sensors.noise_v", s.noise_v.len(), n)?;
            if let Some(c) = &s.counts_per_rev {
                length("sensors.counts_per_rev", c.len(), n)?;
            }
        }
        Ok(())
    }

    /// The closed-loop right-hand side at `(t, x)` into `dx`; `held` = use the held
    /// (zero-order-hold) controller output.
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64], held: bool, w: &mut Work<M>) -> Result<(), RhsFault> {
        if !all_finite(x) {
            return Err(RhsFault::NonFinite);
        }
        let n = self.n();
        let robot = &self.plant.robot;
        let wheel_rates = robot.wheel_rates(self.reference.base.speed, self.reference.base.yaw_rate);
        self.inputs(t, wheel_rates, &mut w.sample);
        let theta = self.unpack(x, w);
        // Stage 1: the controller's sample (or the held one), through the actuators.
        if held {
            w.tau.copy_from(&w.held_tau);
            w.z_dot.copy_from_slice(&w.held_z_dot);
        } else {
            self.control(x, w);
            self.saturate(w);
        }
        // Stage 2: the torque the plant receives, less the plant's friction (unknown to
        // the controller).
        w.total.copy_from(&w.tau);
        w.total += &w.sample.dist;
        if let Some(f) = &self.plant.friction {
            for k in 0..n {
                w.total[k] -= f.torque(k, w.v[k]);
            }
        }
        // The joint stops, unknown to the controller too.
        if let Some(s) = &self.plant.stops {
            for k in 0..n {
                w.total[k] += s.torque(k, w.eta[k], w.v[k]);
            }
        }
        // Stage 3: the plant's derivative (at the pose where the controller has just
        // evaluated its model, whose joint transforms it may take).
        if !held {
            robot.share_pose(&w.law.model, &mut w.plant);
        }
        robot
            .forward_dynamics(&mut w.plant, &w.pose, &w.sample.alpha, &w.v, &w.total, &mut w.vdot)
            .map_err(|_| RhsFault::Singular)?;
        let [xd, yd] = robot.base_velocity(theta, w.v[0], w.v[1]);
        dx[0] = xd;
        dx[1] = yd;
        for k in 0..n {
            dx[2 + k] = w.v[k];
            dx[2 + n + k] = w.vdot[k];
        }
        dx[2 + 2 * n] = w.tau.norm_squared();
        dx[3 + 2 * n..].copy_from_slice(&w.z_dot);
        Ok(())
    }

    /// The output record at `(t, x)` into `w.record`.
    fn fill_record(&self, t: f64, x: &[f64], held: bool, w: &mut Work<M>) {
        let n = self.n();
        let robot = &self.plant.robot;
        let wheel_rates = robot.wheel_rates(self.reference.base.speed, self.reference.base.yaw_rate);
        self.inputs(t, wheel_rates, &mut w.sample);
        let theta = self.unpack(x, w);
        if held {
            w.tau.copy_from(&w.held_tau);
            w.cmd.copy_from(&w.held_cmd);
        } else {
            self.control(x, w);
            self.saturate(w);
        }
        let ctrl = 3 + 2 * n;
        let z = &x[ctrl..];
        let lyapunov = {
            let s = &w.sample;
            let u = Tracking {
                pose: &w.pose,
                eta: &w.eta,
                v: &w.v,
                eta_d: &s.eta_d,
                v_d: &s.v_d,
                a_d: &s.a_d,
            };
            self.controller.lyapunov(robot, &u, z, &s.alpha, &s.dist, &mut w.law)
        };
        let r = &mut w.record;
        r.t = t;
        r.q[0] = x[0];
        r.q[1] = x[1];
        r.q[2] = theta;
        for k in 0..n {
            r.q[3 + k] = w.eta[k];
            r.eta[k] = w.eta[k];
            r.eta_d[k] = w.sample.eta_d[k];
            r.v[k] = w.v[k];
            r.v_d[k] = w.sample.v_d[k];
            r.tau[k] = w.tau[k];
            r.tau_dist[k] = w.sample.dist[k];
        }
        if let Some(c) = r.tau_cmd.as_mut() {
            c.copy_from_slice(w.cmd.as_slice());
        }
        r.alpha.copy_from_slice(w.sample.alpha.as_slice());
        if let Some(s) = r.s.as_mut() {
            // `lyapunov` left the sliding quantities in the law buffers.
            s.copy_from_slice(w.law.s.as_slice());
        }
        let p = self.p();
        if let Some(a) = r.alpha_hat.as_mut() {
            a.copy_from_slice(&z[..p]);
        }
        if let Some(a) = r.tau_hat.as_mut() {
            a.copy_from_slice(&z[p..p + n]);
        }
        if let Some(net) = self.controller.network() {
            let nw = net.n_weights();
            r.rbf_weight_norm = Some(crate::weight_norm(&z[z.len() - nw..]));
        }
        if let Some(a) = r.rbf_tau.as_mut() {
            // The network's torque of the last controller evaluation: this instant's, or
            // the sample's held over it.
            a.copy_from_slice(w.law.tau_nn.as_slice());
        }
        r.lyapunov = lyapunov;
        r.effort = x[2 + 2 * n];
        if let (Some(rt), Some(tb)) = (r.task.as_mut(), w.law.task.as_deref()) {
            let (p, d) = (tb.position, tb.reference.position);
            *rt = [p[0], p[1], p[2], d[0], d[1], d[2]];
        }
        if let (Some(ro), Some(tb)) = (r.task_orientation.as_mut(), w.law.task.as_deref()) {
            let e = tb.orientation_error;
            *ro = [e[0], e[1], e[2]];
        }
    }

    /// The tracking error at the state `x` and the reference in `w.sample` into `w.error`.
    fn step_error(&self, x: &[f64], w: &mut Work<M>) {
        for k in 0..self.n() {
            w.error[k] = x[2 + k] - w.sample.eta_d[k];
        }
    }

    /// The first fault of `x` given the reference in `w.sample` (see [`Bounded`]).
    fn fault(&self, x: &[f64], w: &Work<M>) -> Option<DivergenceReason> {
        if !all_finite(x) {
            return Some(DivergenceReason::NonFinite);
        }
        let n = self.n();
        let bound = self.settings.divergence_bound;
        let beyond = |quantity: Bounded, value: f64| {
            (value.abs() > bound).then_some(DivergenceReason::Bound { quantity, value, bound })
        };
        (0..n)
            .find_map(|k| beyond(Bounded::Rate(k), x[2 + n + k]))
            .or_else(|| (0..n).find_map(|k| beyond(Bounded::TrackingError(k), x[2 + k] - w.sample.eta_d[k])))
    }

    /// Times where an input switches on.
    fn breakpoints(&self) -> impl Iterator<Item = f64> + '_ {
        let p = self.plant;
        p.disturbance
            .as_ref()
            .map(|d| d.start)
            .into_iter()
            .chain(p.perturbation.as_ref().map(|q| q.start))
            .chain(p.steps.iter().map(|s| s.start))
    }

    /// Runs to the horizon (or the first fault), sending every output record and every
    /// step point to `observer`. Allocates only the run's buffers, before the first step.
    ///
    /// # Errors
    /// [`LoopError`] where the parts do not fit (see [`Self::check`]).
    pub fn run<O: DynObserver>(&self, observer: &mut O) -> Result<Outcome, LoopError> {
        self.check()?;
        if let Method::Dopri5(settings) = self.settings.method {
            return Ok(self.run_dopri5(&settings, observer));
        }
        let mut w = self.work();
        let dim = self.state_dim();
        let mut stages = Stages {
            k: std::array::from_fn(|_| DVector::zeros(dim)),
            xt: DVector::zeros(dim),
        };
        let st = &self.settings;
        let h = st.step;
        let n_steps = (st.horizon / h).round() as usize;
        let out_every = ((st.output_interval / h).round() as usize).max(1);
        let hold_every = st.sample_period.map(|p| ((p / h).round() as usize).max(1));
        let p = self.plant;
        let breaks = crate::sim::simulate::BreakSteps::new(
            h,
            [
                p.disturbance.as_ref().map_or(f64::NAN, |d| d.start),
                p.perturbation.as_ref().map_or(f64::NAN, |q| q.start),
            ],
            &p.steps,
        );
        // Step times as in the paper's loop: k / (1/h) where 1/h is an integer.
        let per_second = (1.0 / h).round();
        let integer_rate = per_second >= 1.0 && (per_second * h - 1.0).abs() < 1e-12;
        let time = |k: usize| {
            if integer_rate {
                k as f64 / per_second
            } else {
                k as f64 * h
            }
        };
        let wheel_rates = self
            .plant
            .robot
            .wheel_rates(self.reference.base.speed, self.reference.base.yaw_rate);
        let mut x = self.initial_state();
        let held = hold_every.is_some();
        // Sensor stage: its noise stream and delay line, and the measured state the
        // controller sees (its own state z is exact), made once per run.
        let n = self.n();
        let mut sensors = self
            .plant
            .sensors
            .as_ref()
            .zip(st.sample_period)
            .map(|(s, p)| crate::SensorState::new(s, n, p));
        let mut measured = DVector::zeros(if sensors.is_some() { dim } else { 0 });
        let diverged = |t, reason, steps| Outcome {
            status: Status::Diverged { t, reason },
            steps,
        };
        for k in 0..=n_steps {
            let t = time(k);
            if let Some(m) = hold_every {
                if k % m == 0 {
                    self.inputs(t, wheel_rates, &mut w.sample);
                    let seen = match sensors.as_mut() {
                        Some(s) => {
                            measured.copy_from(&x);
                            let (eta, v) = measured.as_mut_slice()[2..2 + 2 * n].split_at_mut(n);
                            s.measure(&x.as_slice()[2..2 + n], &x.as_slice()[2 + n..2 + 2 * n], eta, v);
                            measured.as_slice()
                        }
                        None => x.as_slice(),
                    };
                    self.unpack(seen, &mut w);
                    self.control(seen, &mut w);
                    self.actuate(st.sample_period.unwrap_or(h), &mut w);
                    w.held_tau.copy_from(&w.tau);
                    w.held_cmd.copy_from(&w.cmd);
                    w.held_z_dot.copy_from_slice(&w.z_dot);
                }
            }
            self.inputs(t, wheel_rates, &mut w.sample);
            self.step_error(x.as_slice(), &mut w);
            observer.observe_step(&DynStepPoint {
                t,
                error: &w.error,
                effort: x[2 + 2 * self.n()],
                eta: &x.as_slice()[2..2 + n],
                v: &x.as_slice()[2 + n..2 + 2 * n],
                eta_d: w.sample.eta_d.as_slice(),
                v_d: w.sample.v_d.as_slice(),
            });
            if k % out_every == 0 {
                self.fill_record(t, x.as_slice(), held, &mut w);
                if !w.record.is_finite() {
                    return Ok(diverged(t, DivergenceReason::NonFinite, k));
                }
                observer.observe(&w.record);
            }
            if k == n_steps {
                break;
            }
            let t_next = time(k + 1);
            let t_end = if breaks.contains(k + 1) {
                t_next.next_down()
            } else {
                t_next
            };
            if let Err(f) = self.rk4(&mut x, (t, t_next, t_end), held, &mut stages, &mut w) {
                let reason = match f {
                    RhsFault::NonFinite => DivergenceReason::NonFinite,
                    RhsFault::Singular => DivergenceReason::SingularInertia,
                };
                return Ok(diverged(t, reason, k));
            }
            // A projection's box holds the estimate after every step (no-op otherwise).
            self.controller.project(&mut x.as_mut_slice()[3 + 2 * n..]);
            self.inputs(t_next, wheel_rates, &mut w.sample);
            if let Some(reason) = self.fault(x.as_slice(), &w) {
                return Ok(diverged(t_next, reason, k + 1));
            }
        }
        Ok(Outcome {
            status: Status::Completed,
            steps: n_steps,
        })
    }

    /// One classical RK4 step of `x` from `t0` to `t1` in place (the last stage at `t_end`:
    /// `t1`, or just before it where an input switches on at `t1`); the same arithmetic as
    /// [`crate::integrate::rk4_step_between`].
    fn rk4(
        &self,
        x: &mut DVector<f64>,
        (t0, t1, t_end): (f64, f64, f64),
        held: bool,
        st: &mut Stages,
        w: &mut Work<M>,
    ) -> Result<(), RhsFault> {
        let h = t1 - t0;
        let t_mid = t0 + 0.5 * h;
        let Stages { k, xt } = st;
        self.rhs(t0, x.as_slice(), k[0].as_mut_slice(), held, w)?;
        for i in 0..x.len() {
            xt[i] = x[i] + k[0][i] * (0.5 * h);
        }
        self.rhs(t_mid, xt.as_slice(), k[1].as_mut_slice(), held, w)?;
        for i in 0..x.len() {
            xt[i] = x[i] + k[1][i] * (0.5 * h);
        }
        self.rhs(t_mid, xt.as_slice(), k[2].as_mut_slice(), held, w)?;
        for i in 0..x.len() {
            xt[i] = x[i] + k[2][i] * h;
        }
        self.rhs(t_end, xt.as_slice(), k[3].as_mut_slice(), held, w)?;
        for i in 0..x.len() {
            x[i] += (k[0][i] + (k[1][i] + k[2][i]) * 2.0 + k[3][i]) * (h / 6.0);
        }
        Ok(())
    }
}
