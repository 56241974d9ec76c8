//! The task-space parts of a URDF scenario: `[task]` (a frame and its reference in the
//! world) and `controller = { type = "task-pbc", … }` (`docs/task-space.md`).

use serde::{Deserialize, Serialize};

use crate::control::task::TaskGains;
use crate::study::urdf_scenario::PerName;
use crate::{DynController, Frames, ScenarioError, TaskReference, UrdfRobot};

/// `[task]`: which frame follows which reference.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TaskSection {
    /// The frame: a link of the URDF.
    pub frame: String,
    /// Its reference position in the world (`type = "circle"`, `"line"`, `"waypoints"` or
    /// `"harmonics"`).
    pub reference: TaskReference,
    /// Its reference orientation (`"fixed"`, `{ rpy = … }` or `{ rows = … }`), tracked by
    /// the controllers with `lambda_orientation`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub orientation: Option<crate::study::task_orientation::OrientationSpec>,
}

impl TaskSection {
    /// Checks the frame against `robot` and the reference's numbers.
    ///
    /// # Errors
    /// [`ScenarioError::Invalid`] naming the key of file `source`.
    pub fn validate(&self, robot: &UrdfRobot, source: &str) -> Result<(), ScenarioError> {
        let mut ws = robot.frame_workspace();
        let q = vec![0.0; robot.nq()];
        if let Err(e) = robot.frame(&mut ws, &q, &q[3..], &self.frame) {
            return Err(ScenarioError::Invalid {
                file: source.to_string(),
                key: "task.frame".into(),
                value: format!("\"{}\"", self.frame),
                allowed: format!("a link of the robot ({e})"),
            });
        }
        if let Some(o) = &self.orientation {
            o.validate(source)?;
        }
        self.reference.validate().map_err(|e| ScenarioError::Invalid {
            file: source.to_string(),
            key: "task.reference".into(),
            value: "see the message".into(),
            allowed: e.to_string(),
        })
    }
}

/// `controller = { type = "task-pbc", … }`: task-space Slotine–Li PBC of `[task]`'s frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UrdfTaskPbc {
    /// `Λ` (1/s) of `ẋ_r = ẋ_d − Λ e_x`.
    pub lambda: f64,
    /// The damping `λ` (m) of the damped least-squares inverse.
    pub damping: f64,
    /// `Λ_R` (1/s) of `ω_r = −Λ_R e_R`: track `[task] orientation` too (6-D task).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lambda_orientation: Option<f64>,
    /// The null-space `γ` by joint.
    pub gamma: PerName,
    /// `kd1` by joint.
    pub kd1: PerName,
}

impl Default for UrdfTaskPbc {
    fn default() -> Self {
        Self {
            lambda: 1.0,
            damping: 0.01,
            lambda_orientation: None,
            gamma: PerName::All(1.0),
            kd1: PerName::All(1.0),
        }
    }
}

impl UrdfTaskPbc {
    /// Checks `lambda` and `damping` (positive, finite); `key` is the controller's key.
    ///
    /// # Errors
    /// [`ScenarioError::Invalid`] naming the key of file `source`.
    pub fn validate(&self, source: &str, key: &str) -> Result<(), ScenarioError> {
        for (k, v) in [("lambda", self.lambda), ("damping", self.damping)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(ScenarioError::Invalid {
                    file: source.to_string(),
                    key: format!("{key}.{k}"),
                    value: v.to_string(),
                    allowed: "a finite number > 0".into(),
                });
            }
        }
        Ok(())
    }
}

/// Run `r`'s `task-pbc` controller with the null-space gains `gamma`, `kd1` (resolved by
/// joint) and the scenario's `[task]`.
///
/// # Errors
/// [`ScenarioError::Invalid`] for a missing `[task]` or bad numbers.
pub(crate) fn resolve(
    spec: &UrdfTaskPbc,
    task: Option<&TaskSection>,
    gamma: Vec<f64>,
    kd1: Vec<f64>,
    source: &str,
    r: usize,
) -> Result<DynController, ScenarioError> {
    let key = format!("run[{r}].controller");
    spec.validate(source, &key)?;
    let task = task.ok_or_else(|| ScenarioError::Invalid {
        file: source.to_string(),
        key: "task".into(),
        value: "missing".into(),
        allowed: format!("a [task] section (the frame and its reference) for {key}.type = \"task-pbc\""),
    })?;
    Ok(DynController::TaskPbc {
        task: TaskGains {
            frame: task.frame.clone(),
            reference: task.reference.clone(),
            lambda: spec.lambda,
            damping: spec.damping,
            orientation: crate::study::task_orientation::orientation_task(task, spec.lambda_orientation, source, &key)?,
        },
        gamma,
        kd1,
    })
}

/// `controller = { type = "task-apbc", … }`: task-space adaptive PBC of `[task]`'s frame,
/// with the adaptive law of `type = "apbc"` (its keys) and the task gains of `task-pbc`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UrdfTaskApbc {
    /// `Λ` (1/s) of `ẋ_r = ẋ_d − Λ e_x`.
    pub lambda: f64,
    /// The damping `λ` (m) of the damped least-squares inverse.
    pub damping: f64,
    /// `Λ_R` (1/s) of `ω_r = −Λ_R e_R`: track `[task] orientation` too (6-D task).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lambda_orientation: Option<f64>,
    /// The null-space `γ` by joint.
    pub gamma: PerName,
    /// `kd1` by joint.
    pub kd1: PerName,
    /// `Γ_α` for each adapted body's 10 parameters (as `apbc`).
    pub gamma_alpha: PerName,
    /// The bodies whose parameters adapt; default: every body.
    #[serde(default)]
    pub adapt_bodies: Option<Vec<String>>,
    /// `Γ_d` by joint.
    pub gamma_d: PerName,
    /// Adapt `α̂`.
    #[serde(default = "yes")]
    pub adapt_parameters: bool,
    /// Adapt `τ̂_p`.
    #[serde(default = "yes")]
    pub adapt_disturbance: bool,
}

fn yes() -> bool {
    true
}

impl UrdfTaskApbc {
    /// The joint-space `apbc` controller with the same keys (without a robust modification).
    pub(crate) fn as_apbc(&self) -> crate::UrdfApbc {
        crate::UrdfApbc {
            gamma: self.gamma.clone(),
            kd1: self.kd1.clone(),
            gamma_alpha: self.gamma_alpha.clone(),
            adapt_bodies: self.adapt_bodies.clone(),
            gamma_d: self.gamma_d.clone(),
            adapt_parameters: self.adapt_parameters,
            adapt_disturbance: self.adapt_disturbance,
            robust: None,
        }
    }

    /// Run `r`'s `task-apbc` controller from its resolved `apbc` counterpart `apbc` and the
    /// scenario's `[task]`.
    ///
    /// # Errors
    /// [`ScenarioError::Invalid`] for a missing `[task]` or bad numbers.
    pub(crate) fn resolve(
        &self,
        apbc: DynController,
        task: Option<&TaskSection>,
        source: &str,
        r: usize,
    ) -> Result<DynController, ScenarioError> {
        let spec = UrdfTaskPbc {
            lambda: self.lambda,
            damping: self.damping,
            lambda_orientation: self.lambda_orientation,
            ..UrdfTaskPbc::default()
        };
        let DynController::Apbc {
            gamma,
            kd1,
            gamma_alpha,
            gamma_d,
            adapt_parameters,
            adapt_disturbance,
            ..
        } = apbc
        else {
            return Ok(apbc);
        };
        let DynController::TaskPbc { task, gamma, kd1 } = resolve(&spec, task, gamma, kd1, source, r)? else {
            unreachable!("resolve makes a task-pbc controller")
        };
        Ok(DynController::TaskApbc {
            task,
            gamma,
            kd1,
            gamma_alpha,
            gamma_d,
            adapt_parameters,
            adapt_disturbance,
        })
    }
}
