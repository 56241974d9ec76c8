//! `controller = { type = "task-kinematic", … }`: the kinematic resolved-rate baseline of
//! `[task]`'s frame (`docs/task-space.md`, [`crate::task_kinematic`]).

use serde::{Deserialize, Serialize};

use crate::control::task::TaskGains;
use crate::study::task_scenario::UrdfTaskPbc;
use crate::study::urdf_scenario::PerName;
use crate::{DynController, ScenarioError, TaskSection};

/// `controller = { type = "task-kinematic", … }`: commanded rates from the task (the
/// task-space PBC's `v_r`), integrated and tracked by a joint-space PD.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UrdfTaskKinematic {
    /// `Λ` (1/s) of `ẋ_r = ẋ_d − Λ e_x`.
    pub lambda: f64,
    /// The damping `λ` (m) of the damped least-squares inverse.
    pub damping: f64,
    /// `Λ_R` (1/s) of `ω_r = −Λ_R e_R`: track `[task] orientation` too (6-D task).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lambda_orientation: Option<f64>,
    /// The null-space `γ` by joint.
    pub gamma: PerName,
    /// `K_p` of the joint-space PD by joint.
    pub kp: PerName,
    /// `K_d` of the joint-space PD by joint.
    pub kd: PerName,
    /// Add the nominal model's gravity torque (default: no).
    #[serde(default)]
    pub gravity: bool,
}

impl UrdfTaskKinematic {
    /// Run `r`'s controller from the gains resolved by joint and the scenario's `[task]`
    /// (its orientation resolved).
    ///
    /// # Errors
    /// [`ScenarioError::Invalid`] for a missing `[task]` or bad numbers.
    pub(crate) fn resolve(
        &self,
        task: Option<&TaskSection>,
        (gamma, kp, kd): (Vec<f64>, Vec<f64>, Vec<f64>),
        source: &str,
        r: usize,
    ) -> Result<DynController, ScenarioError> {
        let key = format!("run[{r}].controller");
        let spec = UrdfTaskPbc {
            lambda: self.lambda,
            damping: self.damping,
            lambda_orientation: self.lambda_orientation,
            ..UrdfTaskPbc::default()
        };
        spec.validate(source, &key)?;
        let task = task.ok_or_else(|| ScenarioError::Invalid {
            file: source.to_string(),
            key: "task".into(),
            value: "missing".into(),
            allowed: format!("a [task] section (the frame and its reference) for {key}.type = \"task-kinematic\""),
        })?;
        let orientation =
            crate::study::task_orientation::orientation_task(task, self.lambda_orientation, source, &key)?;
        Ok(DynController::TaskKinematic {
            task: TaskGains {
                frame: task.frame.clone(),
                reference: task.reference.clone(),
                lambda: self.lambda,
                damping: self.damping,
                orientation,
            },
            gamma,
            kp,
            kd,
            gravity: self.gravity,
        })
    }
}
