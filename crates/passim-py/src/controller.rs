//! `passim.Controller` and its keyword laws `passim.Pid`, `passim.PassivityBased`,
//! `passim.AdaptivePassivity`, `passim.ComputedTorque`: the library's controllers as
//! sampled-data controllers for a user's own loop, on any robot (the closed-form models
//! and URDF robots). Each owns its internal state (the PID integral, `α̂`, `τ̂_p`, `Ŵ`).

use numpy::PyArray1;
use passim::control::{ControlInput, MAX_CONTROLLER_STATES};
use passim::model::{Alpha, ArmTrig, N_ALPHA};
use passim::sim::ReferenceSample;
use passim::{
    AdaptivePassivity, AnyController, ComputedTorque, Controller, DynController, MobileManipulator, PassivityBased,
    Pid, SampledController, UrdfRobot, Vector4, Vector5,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::{arg, out1, sample_times, state_dict, vector, Arg, StateKind};
use crate::robot::{Model, PyRobot};

/// The law behind a `Controller` and the model it runs on.
// One per Python object: the variants' sizes do not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug)]
enum Law {
    /// One of the four fixed-size laws on a closed-form model (`paper`, `rigid`): the
    /// arithmetic of the paper's loop.
    Fixed {
        law: AnyController,
        robot: MobileManipulator,
        nominal: Alpha,
        z: Vec<f64>,
    },
    /// A general-loop law (the neural ones) on a closed-form model.
    Closed {
        inner: Box<SampledController<MobileManipulator>>,
        robot: MobileManipulator,
    },
    /// Any law on a URDF robot.
    Tree {
        inner: Box<SampledController<UrdfRobot>>,
        robot: Box<UrdfRobot>,
    },
}

/// A tracking controller of the reduced coordinates `η`, on any robot (the base class of
/// the keyword laws; `Scenario.controller(name)` returns one for every run).
///
/// `step(t, q, v, eta_d, v_d, a_d, dt)` is one sample of a sampled-data controller: it
/// computes the torque from the state and reference at `t`, advances the internal state
/// over `dt` with its derivative at `t` held (zero-order hold, as a scenario's
/// `sample_period` does), and returns the torque, to be held over `dt` by the caller.
#[pyclass(name = "Controller", module = "passim", subclass)]
#[derive(Clone, Debug)]
pub struct PyController {
    law: Law,
}

impl PyController {
    /// A fixed-size `law` on the closed-form `robot` with nominal parameters `nominal`, at
    /// its initial state.
    pub fn new(law: AnyController, robot: MobileManipulator, nominal: Alpha) -> Self {
        let mut c = Self {
            law: Law::Fixed {
                law,
                robot,
                nominal,
                z: Vec::new(),
            },
        };
        c.reset();
        c
    }

    /// A general-loop `law` on the closed-form `robot`, knowing `nominal`.
    ///
    /// # Errors
    /// The library's refusal (a gain list that does not fit, a task-space law).
    pub fn closed(
        law: DynController,
        robot: MobileManipulator,
        nominal: Alpha,
    ) -> Result<Self, passim::sim::LoopError> {
        let inner = SampledController::new(&robot, law, nominal)?;
        Ok(Self {
            law: Law::Closed {
                inner: Box::new(inner),
                robot,
            },
        })
    }

    /// `law` on the URDF `robot` with its nominal (URDF) parameters.
    ///
    /// # Errors
    /// As [`Self::closed`].
    pub fn tree(law: DynController, robot: UrdfRobot) -> Result<Self, passim::sim::LoopError> {
        let inner = SampledController::new(&robot, law, robot.parameters())?;
        Ok(Self {
            law: Law::Tree {
                inner: Box::new(inner),
                robot: Box::new(robot),
            },
        })
    }

    /// The Python object of the law's own class (`Pid`, …; `Controller` for the laws
    /// without a keyword class).
    pub fn into_py_object(self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let name = self.name();
        let init = PyClassInitializer::from(self);
        Ok(match name {
            "pid" => Py::new(py, init.add_subclass(PyPid))?.into_any(),
            "pbc" => Py::new(py, init.add_subclass(PyPassivityBased))?.into_any(),
            "apbc" => Py::new(py, init.add_subclass(PyAdaptivePassivity))?.into_any(),
            "computed-torque" => Py::new(py, init.add_subclass(PyComputedTorque))?.into_any(),
            _ => Py::new(py, init)?.into_any(),
        })
    }

    /// A keyword law on `robot` (the paper's model when none): `fixed` builds it for the
    /// closed-form models (four gains each), `general` for a URDF robot (one gain per
    /// coordinate, `n` of them, and `n_alpha` adaptation gains).
    fn on(
        robot: Option<PyRef<'_, PyRobot>>,
        fixed: impl FnOnce() -> PyResult<AnyController>,
        general: impl FnOnce(usize, usize) -> PyResult<DynController>,
    ) -> PyResult<Self> {
        let robot = robot.map_or_else(PyRobot::paper, |r| (*r).clone());
        match robot.model {
            Model::Urdf(urdf) => {
                let law = general(urdf.n(), urdf.parameter_names().len())?;
                law.check_gains().map_err(|e| PyValueError::new_err(e.to_string()))?;
                Self::tree(law, *urdf).map_err(|e| PyValueError::new_err(e.to_string()))
            }
            Model::Builtin { .. } => {
                let (model, nominal, kind) = robot.builtin("a controller")?;
                let law = fixed()?;
                law.validate(kind.n_alpha())
                    .map_err(|e| PyValueError::new_err(e.to_string()))?;
                Ok(Self::new(law, model, nominal))
            }
        }
    }
}

fn gains(name: &str, values: Vec<f64>) -> PyResult<[f64; 4]> {
    let v = vector(name, &values, 4)?;
    Ok([v[0], v[1], v[2], v[3]])
}

/// `values` as one gain per coordinate of a robot with `n` of them (`vector`'s check:
/// the length and finite numbers).
fn per_coordinate(name: &str, values: Vec<f64>, n: usize) -> PyResult<Vec<f64>> {
    vector(name, &values, n)
}

#[pymethods]
impl PyController {
    /// The controller's short name: `pid`, `pbc`, `apbc`, `computed-torque`, `apbc-rbf`
    /// or `rbf`.
    #[getter]
    fn name(&self) -> &'static str {
        match &self.law {
            Law::Fixed { law, .. } => law.name(),
            Law::Closed { inner, .. } => inner.controller().name(),
            Law::Tree { inner, .. } => inner.controller().name(),
        }
    }

    /// The robot's coordinates (the entries of `q`, `v` and the torque), as
    /// `Robot.coordinates`.
    #[getter]
    fn coordinates(&self) -> Vec<String> {
        match &self.law {
            Law::Tree { robot, .. } => robot.coordinates().to_vec(),
            Law::Fixed { .. } | Law::Closed { .. } => passim::study::table::COORDINATES
                .iter()
                .map(|c| c.to_string())
                .collect(),
        }
    }

    /// Back to the initial internal state (zero integral, `α̂` = the nominal parameters,
    /// `τ̂_p` = 0, `Ŵ` = 0).
    fn reset(&mut self) {
        match &mut self.law {
            Law::Fixed { law, nominal, z, .. } => {
                *z = vec![0.0; law.n_states()];
                law.initial_state(nominal, z);
            }
            Law::Closed { inner, .. } => inner.reset(),
            Law::Tree { inner, .. } => inner.reset(),
        }
    }

    /// The internal state: `integral` (PID, `∫(η_d − η) dt`), `alpha_hat` and `tau_hat`
    /// (adaptive passivity-based), and `weights` (`Ŵ`, flattened) for the neural laws;
    /// empty for the laws without state.
    #[getter]
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let (controller, z, n_alpha, n) = match &self.law {
            Law::Fixed { law, z, .. } => {
                let (kind, len) = match law {
                    AnyController::Pid(_) => (StateKind::Integral, 4),
                    AnyController::Apbc(_) => (StateKind::Adaptive, N_ALPHA + 4),
                    _ => (StateKind::None, 0),
                };
                return state_dict(py, kind, &z[..len], N_ALPHA);
            }
            Law::Closed { inner, .. } => (inner.controller(), inner.state(), N_ALPHA, 4),
            Law::Tree { inner, robot } => (
                inner.controller(),
                inner.state(),
                robot.parameter_names().len(),
                robot.n(),
            ),
        };
        let kind = match controller {
            DynController::Pid { .. } => StateKind::Integral,
            DynController::Apbc { .. } | DynController::TaskApbc { .. } => StateKind::Adaptive,
            DynController::TaskKinematic { .. } => {
                let d = PyDict::new(py);
                d.set_item("eta_c", out1(py, z.to_vec()))?;
                return Ok(d);
            }
            c @ (DynController::ApbcRbf { .. } | DynController::Rbf { .. }) => {
                let d = PyDict::new(py);
                crate::neural::neural_state(&d, c, z, n_alpha, n)?;
                return Ok(d);
            }
            _ => StateKind::None,
        };
        state_dict(py, kind, z, n_alpha)
    }

    /// The frame a task-space controller tracks (`task-pbc`, `task-apbc`,
    /// `task-kinematic`); `None` for the joint-space laws.
    #[getter]
    fn frame(&self) -> Option<String> {
        match &self.law {
            Law::Fixed { .. } => None,
            Law::Closed { inner, .. } => inner.controller().task().map(|t| t.frame.clone()),
            Law::Tree { inner, .. } => inner.controller().task().map(|t| t.frame.clone()),
        }
    }

    /// One sample: the torque at time `t` for reduced coordinates `q` (= η, the names of
    /// `coordinates`), rates `v` and the reference `eta_d`, `v_d`, `a_d`; then the
    /// internal state advances over `dt` (s) with its rate at `t` held (and back into a
    /// projection's set). A task-space controller (`frame` is not `None`) also needs the
    /// root frame's measured pose `base = [x, y, θ]` (m, m, rad; world) for its frame and
    /// its reference at `t`; the other laws ignore it.
    #[pyo3(signature = (t, q, v, eta_d, v_d, a_d, dt, base=None))]
    #[allow(clippy::too_many_arguments)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        t: f64,
        q: Arg<'py>,
        v: Arg<'py>,
        eta_d: Arg<'py>,
        v_d: Arg<'py>,
        a_d: Arg<'py>,
        dt: f64,
        base: Option<Arg<'py>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (t, dt) = sample_times(t, dt)?;
        let is_task = self.frame().is_some();
        let base = match &base {
            Some(b) => {
                let b = arg("base", b, 3)?;
                [b[0], b[1], b[2]]
            }
            None if is_task => {
                return Err(PyValueError::new_err(format!(
                    "`{}` needs the base pose: step(..., base=[x, y, theta])",
                    self.name()
                )))
            }
            None => [0.0; 3],
        };
        let sampled = |n: usize| -> PyResult<[Vec<f64>; 5]> {
            Ok([
                arg("q", &q, n)?,
                arg("v", &v, n)?,
                arg("eta_d", &eta_d, n)?,
                arg("v_d", &v_d, n)?,
                arg("a_d", &a_d, n)?,
            ])
        };
        let tau = match &mut self.law {
            Law::Fixed { law, robot, nominal, z } => {
                let v4 = |name: &str, a: &Arg<'py>| arg(name, a, 4).map(|x| Vector4::from_column_slice(&x));
                let eta = v4("q", &q)?;
                let input = ControlInput {
                    t,
                    // The laws see the base pose only through the wheel angles of η.
                    q: Vector5::new(0.0, 0.0, 0.0, eta[2], eta[3]),
                    eta,
                    v: v4("v", &v)?,
                    trig: ArmTrig::new(eta[2], eta[3]),
                    reference: ReferenceSample {
                        eta: v4("eta_d", &eta_d)?,
                        v: v4("v_d", &v_d)?,
                        a: v4("a_d", &a_d)?,
                    },
                    robot,
                    nominal,
                };
                let n = law.n_states();
                let mut z_dot = [0.0; MAX_CONTROLLER_STATES];
                let tau = law.control(&input, z, &mut z_dot[..n]);
                for (z, zd) in z.iter_mut().zip(&z_dot[..n]) {
                    *z += dt * zd;
                }
                tau.as_slice().to_vec()
            }
            Law::Closed { inner, robot } => {
                let [q, v, eta_d, v_d, a_d] = sampled(4)?;
                inner.step_task(robot, t, base, &q, &v, &eta_d, &v_d, &a_d, dt).to_vec()
            }
            Law::Tree { inner, robot } => {
                let [q, v, eta_d, v_d, a_d] = sampled(robot.n())?;
                inner
                    .step_task(&**robot, t, base, &q, &v, &eta_d, &v_d, &a_d, dt)
                    .to_vec()
            }
        };
        Ok(out1(py, tau))
    }

    fn __repr__(&self) -> String {
        match &self.law {
            Law::Fixed { law, .. } => format!("{law:?}"),
            Law::Closed { inner, .. } => format!("{:?}", inner.controller()),
            Law::Tree { inner, .. } => format!("{:?}", inner.controller()),
        }
    }
}

/// Diagonal PID (paper eq. 14): `τ = kp(η_d − η) + ki ∫(η_d − η) dt + kd(v_d − v)`.
#[pyclass(name = "Pid", module = "passim", extends = PyController)]
pub struct PyPid;

#[pymethods]
impl PyPid {
    #[new]
    #[pyo3(signature = (*, kp, ki, kd, robot=None))]
    fn new(
        kp: Vec<f64>,
        ki: Vec<f64>,
        kd: Vec<f64>,
        robot: Option<PyRef<'_, PyRobot>>,
    ) -> PyResult<PyClassInitializer<Self>> {
        let c = PyController::on(
            robot,
            || {
                Ok(AnyController::Pid(Pid {
                    kp: gains("kp", kp.clone())?,
                    ki: gains("ki", ki.clone())?,
                    kd: gains("kd", kd.clone())?,
                }))
            },
            |n, _| {
                Ok(DynController::Pid {
                    kp: per_coordinate("kp", kp.clone(), n)?,
                    ki: per_coordinate("ki", ki.clone(), n)?,
                    kd: per_coordinate("kd", kd.clone(), n)?,
                })
            },
        )?;
        Ok(PyClassInitializer::from(c).add_subclass(Self))
    }
}

/// Slotine–Li passivity-based control with the nominal model of `robot` (paper eqs.
/// 15–23): `τ = D̂ v̇_r + F̂ v_r + N̂ − kd1 s`.
#[pyclass(name = "PassivityBased", module = "passim", extends = PyController)]
pub struct PyPassivityBased;

#[pymethods]
impl PyPassivityBased {
    #[new]
    #[pyo3(signature = (*, gamma, kd1, robot=None))]
    fn new(gamma: Vec<f64>, kd1: Vec<f64>, robot: Option<PyRef<'_, PyRobot>>) -> PyResult<PyClassInitializer<Self>> {
        let c = PyController::on(
            robot,
            || {
                Ok(AnyController::Pbc(PassivityBased {
                    gamma: gains("gamma", gamma.clone())?,
                    kd1: gains("kd1", kd1.clone())?,
                }))
            },
            |n, _| {
                Ok(DynController::Pbc {
                    gamma: per_coordinate("gamma", gamma.clone(), n)?,
                    kd1: per_coordinate("kd1", kd1.clone(), n)?,
                })
            },
        )?;
        Ok(PyClassInitializer::from(c).add_subclass(Self))
    }
}

/// The paper's adaptive passivity-based controller (eqs. 30, 38–42):
/// `τ = Y α̂ − kd1 s − τ̂_p`, `α̂̇ = −Γ_α Yᵀ s`, `τ̂̇_p = Γ_d s`.
#[pyclass(name = "AdaptivePassivity", module = "passim", extends = PyController)]
pub struct PyAdaptivePassivity;

#[pymethods]
impl PyAdaptivePassivity {
    #[new]
    #[pyo3(signature = (*, gamma, kd1, gamma_alpha, gamma_d, adapt_parameters=true, adapt_disturbance=true, robot=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        gamma: Vec<f64>,
        kd1: Vec<f64>,
        gamma_alpha: Vec<f64>,
        gamma_d: Vec<f64>,
        adapt_parameters: bool,
        adapt_disturbance: bool,
        robot: Option<PyRef<'_, PyRobot>>,
    ) -> PyResult<PyClassInitializer<Self>> {
        let c = PyController::on(
            robot,
            || {
                Ok(AnyController::Apbc(AdaptivePassivity {
                    gamma: gains("gamma", gamma.clone())?,
                    kd1: gains("kd1", kd1.clone())?,
                    gamma_alpha: gamma_alpha.clone(),
                    gamma_d: gains("gamma_d", gamma_d.clone())?,
                    adapt_parameters,
                    adapt_disturbance,
                    robust: None,
                }))
            },
            |n, n_alpha| {
                Ok(DynController::Apbc {
                    gamma: per_coordinate("gamma", gamma.clone(), n)?,
                    kd1: per_coordinate("kd1", kd1.clone(), n)?,
                    gamma_alpha: per_coordinate("gamma_alpha", gamma_alpha.clone(), n_alpha)?,
                    gamma_d: per_coordinate("gamma_d", gamma_d.clone(), n)?,
                    adapt_parameters,
                    adapt_disturbance,
                    robust: None,
                })
            },
        )?;
        Ok(PyClassInitializer::from(c).add_subclass(Self))
    }
}

/// Computed torque with the nominal model of `robot`:
/// `τ = D̂(v̇_d − kd ė − kp e) + F̂ v + N̂`.
#[pyclass(name = "ComputedTorque", module = "passim", extends = PyController)]
pub struct PyComputedTorque;

#[pymethods]
impl PyComputedTorque {
    #[new]
    #[pyo3(signature = (*, kp, kd, robot=None))]
    fn new(kp: Vec<f64>, kd: Vec<f64>, robot: Option<PyRef<'_, PyRobot>>) -> PyResult<PyClassInitializer<Self>> {
        let c = PyController::on(
            robot,
            || {
                Ok(AnyController::ComputedTorque(ComputedTorque {
                    kp: gains("kp", kp.clone())?,
                    kd: gains("kd", kd.clone())?,
                }))
            },
            |n, _| {
                Ok(DynController::ComputedTorque {
                    kp: per_coordinate("kp", kp.clone(), n)?,
                    kd: per_coordinate("kd", kd.clone(), n)?,
                })
            },
        )?;
        Ok(PyClassInitializer::from(c).add_subclass(Self))
    }
}
