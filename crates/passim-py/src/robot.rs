//! `passim.Robot`: the built-in models (`paper`, `rigid`) and URDF robots behind one
//! class, whose sizes come from the model (`robot.coordinates`, `robot.configuration`).

use std::path::Path;

use numpy::{PyArray1, PyArray2};
use passim::model::urdf::UrdfOptions;
use passim::model::{Alpha, FrameKinematics, Frames, ALPHA_NAMES, PARAMETER_NAMES};
use passim::{MobileManipulator, ModelKind, Parameters, UrdfRobot, Vector4, Vector5};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::{arg, out1, out2, Arg};

/// The model behind a `Robot`.
#[derive(Clone, Debug)]
pub enum Model {
    /// `paper` or `rigid`, with its parameters.
    Builtin {
        /// Which model.
        kind: ModelKind,
        /// Its geometry and inertial parameters.
        params: Parameters,
    },
    /// A robot read from a URDF file.
    Urdf(Box<UrdfRobot>),
}

/// `(D, F, N)` as NumPy arrays.
type Dynamics<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<f64>>,
);

fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// A mobile manipulator: the reduced dynamics `D(q) v̇ + F(q, v) v + N(q) = τ` of a
/// differential-drive base that cannot slip sideways, with its arm.
///
/// `q` is the configuration (names in `robot.configuration`), `v` the reduced rates,
/// one per entry of `robot.coordinates` (the wheel angles, then the arm joints).
#[pyclass(name = "Robot", module = "passim", frozen)]
#[derive(Clone, Debug)]
pub struct PyRobot {
    /// The model.
    pub model: Model,
}

impl PyRobot {
    /// The built-in model and its parameters, or an error naming `what` for a URDF robot.
    pub fn builtin(&self, what: &str) -> PyResult<(MobileManipulator, Alpha, ModelKind)> {
        match &self.model {
            Model::Builtin { kind, params } => {
                Ok((MobileManipulator::new(*kind, params.geometry()), params.alpha(), *kind))
            }
            Model::Urdf(_) => Err(PyValueError::new_err(format!(
                "{what} runs on the built-in models (Robot.paper(), Robot.rigid()) only, not on a URDF robot"
            ))),
        }
    }

    fn n(&self) -> usize {
        match &self.model {
            Model::Builtin { .. } => 4,
            Model::Urdf(r) => r.n(),
        }
    }

    fn nq(&self) -> usize {
        match &self.model {
            Model::Builtin { .. } => 5,
            Model::Urdf(r) => r.nq(),
        }
    }

    fn builtin_state(q: &[f64], v: &[f64]) -> (Vector5, Vector4) {
        (Vector5::from_column_slice(q), Vector4::from_column_slice(v))
    }
}

#[pymethods]
impl PyRobot {
    /// The paper's model, its energies as written, with the default parameters.
    #[staticmethod]
    pub fn paper() -> Self {
        Self {
            model: Model::Builtin {
                kind: ModelKind::Paper,
                params: Parameters::default(),
            },
        }
    }

    /// The consistent rigid-body model, with the default parameters.
    #[staticmethod]
    fn rigid() -> Self {
        Self {
            model: Model::Builtin {
                kind: ModelKind::Rigid,
                params: Parameters::default(),
            },
        }
    }

    /// A robot read from the URDF file at `path`; `wheels` names the right and left wheel
    /// joints and `wheel_radius` the radius (m) when they cannot be found from the file.
    #[staticmethod]
    #[pyo3(signature = (path, wheels=None, wheel_radius=None))]
    fn from_urdf(
        py: Python<'_>,
        path: std::path::PathBuf,
        wheels: Option<(String, String)>,
        wheel_radius: Option<f64>,
    ) -> PyResult<Self> {
        let options = UrdfOptions {
            wheels: wheels.map(|(r, l)| [r, l]),
            wheel_radius,
            ..UrdfOptions::default()
        };
        let robot = py
            .detach(|| passim::model::urdf::load(Path::new(&path), &options))
            .map_err(value_error)?;
        Ok(Self {
            model: Model::Urdf(Box::new(robot)),
        })
    }

    /// `"paper"`, `"rigid"` or `"urdf"`.
    #[getter]
    fn kind(&self) -> &'static str {
        match &self.model {
            Model::Builtin { kind, .. } => kind.name(),
            Model::Urdf(_) => "urdf",
        }
    }

    /// Names of the reduced coordinates `η` (the entries of `v` and `τ`).
    #[getter]
    fn coordinates(&self) -> Vec<String> {
        match &self.model {
            Model::Builtin { .. } => ["theta_r", "theta_l", "theta_1", "theta_2"].map(String::from).to_vec(),
            Model::Urdf(r) => r.coordinates().to_vec(),
        }
    }

    /// Names of the configuration `q` (the first argument of the dynamics).
    #[getter]
    fn configuration(&self) -> Vec<String> {
        match &self.model {
            Model::Builtin { .. } => ["x", "y", "theta", "theta_1", "theta_2"].map(String::from).to_vec(),
            Model::Urdf(r) => ["x", "y", "theta"]
                .map(String::from)
                .into_iter()
                .chain(r.coordinates().iter().cloned())
                .collect(),
        }
    }

    /// The named parameters (geometry and inertia for the built-in models, the inertial
    /// parameters of every body for a URDF robot).
    #[getter]
    fn parameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        match &self.model {
            Model::Builtin { params, .. } => {
                for name in PARAMETER_NAMES {
                    d.set_item(name, params.get(name).unwrap_or(f64::NAN))?;
                }
            }
            Model::Urdf(r) => {
                for (name, v) in r.parameter_names().iter().zip(r.parameters().iter()) {
                    d.set_item(name, *v)?;
                }
            }
        }
        Ok(d)
    }

    /// Names of the entries of `alpha`, the columns of the regressor.
    #[getter]
    fn alpha_names(&self) -> Vec<String> {
        match &self.model {
            Model::Builtin { .. } => ALPHA_NAMES.map(String::from).to_vec(),
            Model::Urdf(r) => r.parameter_names(),
        }
    }

    /// The inertial parameter vector `α` with `Y α = D v̇_r + F v_r + N`.
    #[getter]
    fn alpha<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        match &self.model {
            Model::Builtin { params, .. } => out1(py, params.alpha().as_slice().to_vec()),
            Model::Urdf(r) => out1(py, r.parameters().as_slice().to_vec()),
        }
    }

    /// A copy with the named parameters changed, e.g. `robot.with_parameters(m_p=13.0)`.
    #[pyo3(signature = (**changes))]
    fn with_parameters(&self, changes: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let mut model = self.model.clone();
        let Some(changes) = changes else {
            return Ok(Self { model });
        };
        match &mut model {
            Model::Builtin { params, .. } => {
                for (k, v) in changes.iter() {
                    let name: String = k.extract()?;
                    let value: f64 = v.extract()?;
                    params.set(&name, value).map_err(value_error)?;
                }
            }
            Model::Urdf(r) => {
                let names = r.parameter_names();
                let mut alpha: Vec<f64> = r.parameters().iter().copied().collect();
                for (k, v) in changes.iter() {
                    let name: String = k.extract()?;
                    let value: f64 = v.extract()?;
                    let Some(i) = names.iter().position(|n| *n == name) else {
                        return Err(PyValueError::new_err(format!(
                            "unknown parameter `{name}` (known: {})",
                            names.join(", ")
                        )));
                    };
                    alpha[i] = value;
                }
                r.set_parameters(&alpha).map_err(value_error)?;
            }
        }
        Ok(Self { model })
    }

    /// `(D, F, N)` at configuration `q` and rates `v`: `D` and `F` n×n, `N` of length n.
    fn reduced<'py>(&self, py: Python<'py>, q: Arg<'py>, v: Arg<'py>) -> PyResult<Dynamics<'py>> {
        let (n, nq) = (self.n(), self.nq());
        let (q, v) = (arg("q", &q, nq)?, arg("v", &v, n)?);
        match &self.model {
            Model::Builtin { kind, params } => {
                let robot = MobileManipulator::new(*kind, params.geometry());
                let (q, v) = Self::builtin_state(&q, &v);
                let red = robot.reduced(&q, &v, &params.alpha());
                Ok((
                    out2(py, n, n, |i, j| red.d[(i, j)]),
                    out2(py, n, n, |i, j| red.f[(i, j)]),
                    out1(py, red.n.as_slice().to_vec()),
                ))
            }
            Model::Urdf(r) => {
                let mut ws = r.workspace();
                let red = r.dynamics(&mut ws, &q, &v).clone();
                let f = r.coriolis(&mut ws, &q, &v);
                Ok((
                    out2(py, n, n, |i, j| red.d[(i, j)]),
                    out2(py, n, n, |i, j| f[(i, j)]),
                    out1(py, red.n.as_slice().to_vec()),
                ))
            }
        }
    }

    /// The regressor `Y(q, v, v_r, v̇_r)` (n × len(alpha)) with
    /// `Y @ robot.alpha == D v̇_r + F v_r + N`.
    fn regressor<'py>(
        &self,
        py: Python<'py>,
        q: Arg<'py>,
        v: Arg<'py>,
        v_r: Arg<'py>,
        v_r_dot: Arg<'py>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (n, nq) = (self.n(), self.nq());
        let q = arg("q", &q, nq)?;
        let v = arg("v", &v, n)?;
        let vr = arg("v_r", &v_r, n)?;
        let vr_dot = arg("v_r_dot", &v_r_dot, n)?;
        match &self.model {
            Model::Builtin { kind, params } => {
                let robot = MobileManipulator::new(*kind, params.geometry());
                let (q, v) = Self::builtin_state(&q, &v);
                let y = robot.regressor(
                    &q,
                    &v,
                    &Vector4::from_column_slice(&vr),
                    &Vector4::from_column_slice(&vr_dot),
                );
                Ok(out2(py, n, y.ncols(), |i, j| y[(i, j)]))
            }
            Model::Urdf(r) => {
                let mut ws = r.workspace();
                let y = r.regressor(&mut ws, &q, &v, &vr, &vr_dot);
                Ok(out2(py, n, y.ncols(), |i, j| y[(i, j)]))
            }
        }
    }

    /// The accelerations `v̇ = D⁻¹(τ − F v − N)`; `ValueError` where `D` is singular.
    fn forward<'py>(
        &self,
        py: Python<'py>,
        q: Arg<'py>,
        v: Arg<'py>,
        tau: Arg<'py>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (n, nq) = (self.n(), self.nq());
        let q = arg("q", &q, nq)?;
        let v = arg("v", &v, n)?;
        let tau = arg("tau", &tau, n)?;
        match &self.model {
            Model::Builtin { kind, params } => {
                let robot = MobileManipulator::new(*kind, params.geometry());
                let (q, v) = Self::builtin_state(&q, &v);
                let vdot = robot
                    .forward_dynamics(&q, &v, &params.alpha(), &Vector4::from_column_slice(&tau))
                    .map_err(value_error)?;
                Ok(out1(py, vdot.as_slice().to_vec()))
            }
            Model::Urdf(r) => {
                let mut ws = r.workspace();
                let vdot = r.forward_dynamics(&mut ws, &q, &v, &tau).map_err(value_error)?;
                Ok(out1(py, vdot.as_slice().to_vec()))
            }
        }
    }

    /// Names of the frames `frame` knows: every link of a URDF robot; `base`, `link1`,
    /// `link2` and `end_effector` of the built-in models.
    #[getter]
    fn frames(&self) -> Vec<String> {
        match &self.model {
            Model::Builtin { kind, params } => MobileManipulator::new(*kind, params.geometry()).frame_names(),
            Model::Urdf(r) => r.frame_names(),
        }
    }

    /// The kinematics of frame `name` at configuration `q` and rates `v` (docs/task-space.md),
    /// as a dict: `frame` (the name), `position` (3, m, world), `rotation` (3×3, the frame's
    /// axes as columns), `jacobian` (6 × n, rows `[ṗ; ω]` in world-aligned axes at the
    /// frame's origin, so that `[ṗ; ω] = jacobian @ v`) and `bias` (6, `J̇ v`: the frame's
    /// acceleration `[p̈; ω̇]` when `v̇ = 0`). `ValueError` for an unknown frame.
    fn frame<'py>(&self, py: Python<'py>, q: Arg<'py>, v: Arg<'py>, name: &str) -> PyResult<Bound<'py, PyDict>> {
        let (n, nq) = (self.n(), self.nq());
        let (q, v) = (arg("q", &q, nq)?, arg("v", &v, n)?);
        let f: FrameKinematics = match &self.model {
            Model::Builtin { kind, params } => {
                let robot = MobileManipulator::new(*kind, params.geometry());
                let mut ws = robot.frame_workspace();
                robot.frame(&mut ws, &q, &v, name).map_err(value_error)?.clone()
            }
            Model::Urdf(r) => {
                let mut ws = r.frame_workspace();
                r.frame(&mut ws, &q, &v, name).map_err(value_error)?.clone()
            }
        };
        let d = PyDict::new(py);
        d.set_item("frame", name)?;
        d.set_item("position", out1(py, f.position.as_slice().to_vec()))?;
        d.set_item("rotation", out2(py, 3, 3, |i, j| f.rotation[(i, j)]))?;
        d.set_item("jacobian", out2(py, 6, n, |i, j| f.jacobian[(i, j)]))?;
        d.set_item("bias", out1(py, f.bias.as_slice().to_vec()))?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!("Robot({}, coordinates={:?})", self.kind(), self.coordinates())
    }
}
