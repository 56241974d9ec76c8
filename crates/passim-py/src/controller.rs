//! `passim.Pid`, `passim.PassivityBased`, `passim.AdaptivePassivity`,
//! `passim.ComputedTorque`: the library's controllers as sampled-data controllers for a
//! user's own loop. Each owns its internal state `z` (the PID integral, `α̂` and `τ̂_p`).

use numpy::PyArray1;
use passim::{
    AdaptivePassivity, Alpha, AnyController, ArmTrig, ComputedTorque, ControlInput, Controller, MobileManipulator,
    PassivityBased, Pid, ReferenceSample, Vector4, Vector5, MAX_CONTROLLER_STATES, N_ALPHA,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::{arg, out1, sample_times, state_dict, vector, Arg, StateKind};
use crate::robot::PyRobot;

/// A tracking controller of the reduced coordinates `η` (base class of the four laws).
///
/// `step(t, q, v, eta_d, v_d, a_d, dt)` is one sample of a sampled-data controller: it
/// computes the torque from the state and reference at `t`, advances the internal state
/// over `dt` with its derivative at `t` held (zero-order hold, as a scenario's
/// `sample_period` does), and returns the torque, to be held over `dt` by the caller.
#[pyclass(name = "Controller", module = "passim", subclass)]
#[derive(Clone, Debug)]
pub struct PyController {
    law: AnyController,
    robot: MobileManipulator,
    nominal: Alpha,
    z: Vec<f64>,
}

impl PyController {
    /// A controller with `law` on `robot` with nominal parameters `nominal`, at its
    /// initial state.
    pub fn new(law: AnyController, robot: MobileManipulator, nominal: Alpha) -> Self {
        let mut c = Self {
            law,
            robot,
            nominal,
            z: Vec::new(),
        };
        c.reset();
        c
    }

    /// The Python object of `law`'s own class (`Pid`, …).
    pub fn into_py_object(self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let init = PyClassInitializer::from(self.clone());
        Ok(match &self.law {
            AnyController::Pid(_) => Py::new(py, init.add_subclass(PyPid))?.into_any(),
            AnyController::Pbc(_) => Py::new(py, init.add_subclass(PyPassivityBased))?.into_any(),
            AnyController::Apbc(_) => Py::new(py, init.add_subclass(PyAdaptivePassivity))?.into_any(),
            AnyController::ComputedTorque(_) => Py::new(py, init.add_subclass(PyComputedTorque))?.into_any(),
            _ => return Err(PyValueError::new_err("this controller type has no Python class yet")),
        })
    }

    fn on(law: AnyController, robot: Option<PyRef<'_, PyRobot>>) -> PyResult<Self> {
        let robot = robot.map_or_else(PyRobot::paper, |r| (*r).clone());
        let (model, nominal, kind) = robot.builtin("a controller")?;
        law.validate(kind.n_alpha())
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(Self::new(law, model, nominal))
    }
}

fn gains(name: &str, values: Vec<f64>) -> PyResult<[f64; 4]> {
    let v = vector(name, &values, 4)?;
    Ok([v[0], v[1], v[2], v[3]])
}

#[pymethods]
impl PyController {
    /// The controller's short name: `pid`, `pbc`, `apbc` or `computed-torque`.
    #[getter]
    fn name(&self) -> &'static str {
        self.law.name()
    }

    /// Back to the initial internal state (zero integral, `α̂` = the nominal parameters,
    /// `τ̂_p` = 0).
    fn reset(&mut self) {
        let n = self.law.n_states();
        self.z = vec![0.0; n];
        self.law.initial_state(&self.nominal, &mut self.z);
    }

    /// The internal state: `integral` (PID, `∫(η_d − η) dt`), `alpha_hat` and `tau_hat`
    /// (adaptive passivity-based); empty for the laws without state.
    #[getter]
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let (kind, len) = match &self.law {
            AnyController::Pid(_) => (StateKind::Integral, 4),
            AnyController::Apbc(_) => (StateKind::Adaptive, N_ALPHA + 4),
            _ => (StateKind::None, 0),
        };
        state_dict(py, kind, &self.z[..len], N_ALPHA)
    }

    /// One sample: the torque at time `t` for reduced coordinates `q` (= η, the names of
    /// `robot.coordinates`), rates `v` and the reference `eta_d`, `v_d`, `a_d`; then the
    /// internal state advances over `dt` (s) with its rate at `t` held.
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
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (t, dt) = sample_times(t, dt)?;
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
            robot: &self.robot,
            nominal: &self.nominal,
        };
        let n = self.law.n_states();
        let mut z_dot = [0.0; MAX_CONTROLLER_STATES];
        let tau = self.law.control(&input, &self.z, &mut z_dot[..n]);
        for (z, zd) in self.z.iter_mut().zip(&z_dot[..n]) {
            *z += dt * zd;
        }
        Ok(out1(py, tau.as_slice().to_vec()))
    }

    fn __repr__(&self) -> String {
        format!("{:?}", self.law)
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
        let law = AnyController::Pid(Pid {
            kp: gains("kp", kp)?,
            ki: gains("ki", ki)?,
            kd: gains("kd", kd)?,
        });
        Ok(PyClassInitializer::from(PyController::on(law, robot)?).add_subclass(Self))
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
        let law = AnyController::Pbc(PassivityBased {
            gamma: gains("gamma", gamma)?,
            kd1: gains("kd1", kd1)?,
        });
        Ok(PyClassInitializer::from(PyController::on(law, robot)?).add_subclass(Self))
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
        let law = AnyController::Apbc(AdaptivePassivity {
            gamma: gains("gamma", gamma)?,
            kd1: gains("kd1", kd1)?,
            gamma_alpha,
            gamma_d: gains("gamma_d", gamma_d)?,
            adapt_parameters,
            adapt_disturbance,
            robust: None,
        });
        Ok(PyClassInitializer::from(PyController::on(law, robot)?).add_subclass(Self))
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
        let law = AnyController::ComputedTorque(ComputedTorque {
            kp: gains("kp", kp)?,
            kd: gains("kd", kd)?,
        });
        Ok(PyClassInitializer::from(PyController::on(law, robot)?).add_subclass(Self))
    }
}
