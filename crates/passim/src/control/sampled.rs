//! A controller of any robot as a sampled-data controller for a user's own loop (another
//! simulator, a real robot): one call per sample computes the torque from the measured
//! state and the reference, and advances the internal state over the sample with its rate
//! held, as the closed loop does with a scenario's `sample_period`.
//!
//! The reduced dynamics do not depend on the base pose `(x, y, θ)` (the ground is level;
//! tested on every shipped robot), so a sample needs only `η` and `v`.

use nalgebra::allocator::Allocator;
use nalgebra::{Const, DefaultAllocator, Dim, OVector};

use crate::control::laws::{LawBuffers, Tracking, VectorN, VectorP};
use crate::sim::general::length;
use crate::{DynController, LoopError, RobotModel};

/// A [`DynController`] on model `M` with its internal state and every buffer it needs
/// (made once, in [`SampledController::new`]; a sample allocates nothing).
#[derive(Clone, Debug)]
pub struct SampledController<M: RobotModel>
where
    DefaultAllocator:
        Allocator<M::N> + Allocator<M::P> + Allocator<M::N, M::N> + Allocator<M::N, M::P> + Allocator<M::P, M::N>,
{
    controller: DynController,
    nominal: VectorP<M>,
    z: Vec<f64>,
    z_dot: Vec<f64>,
    law: LawBuffers<M>,
    pose: M::Pose,
    eta: VectorN<M>,
    v: VectorN<M>,
    eta_d: VectorN<M>,
    v_d: VectorN<M>,
    a_d: VectorN<M>,
    tau: VectorN<M>,
}

impl<M: RobotModel> SampledController<M>
where
    DefaultAllocator:
        Allocator<M::N> + Allocator<M::P> + Allocator<M::N, M::N> + Allocator<M::N, M::P> + Allocator<M::P, M::N>,
{
    /// `controller` on `model`, knowing the parameters `nominal` (`α̂(0)` for APBC), at
    /// its initial state.
    ///
    /// # Errors
    /// [`LoopError::Length`] where a gain list or `nominal` does not fit the model;
    /// [`LoopError::Task`] for a task-space controller on a model without frames or with
    /// a frame it does not have.
    pub fn new(model: &M, controller: DynController, nominal: VectorP<M>) -> Result<Self, LoopError> {
        let task = if let Some(task) = controller.task() {
            let no_frames = || LoopError::Task(crate::ModelError::NoFrames.to_string());
            let mut ws = model.task_frame_workspace().ok_or_else(no_frames)?;
            let q = vec![0.0; model.n().value() + 3];
            match model.task_frame(&mut ws, &q, &q[3..], &task.frame) {
                Some(Ok(_)) => {}
                Some(Err(e)) => return Err(LoopError::Task(e.to_string())),
                None => return Err(no_frames()),
            }
            crate::control::task::TaskBuffers::new(model).map(Box::new)
        } else {
            None
        };
        let (n, p) = (model.n(), model.p());
        controller.check_lengths(n.value(), p.value())?;
        length("nominal parameters", nominal.len(), p.value())?;
        let states = controller.n_states(n.value(), p.value());
        let vn = || OVector::<f64, M::N>::zeros_generic(n, Const::<1>);
        let mut c = Self {
            controller,
            nominal,
            z: vec![0.0; states],
            z_dot: vec![0.0; states],
            law: {
                let mut law = LawBuffers::new(model);
                law.task = task;
                law
            },
            pose: model.empty_pose(),
            eta: vn(),
            v: vn(),
            eta_d: vn(),
            v_d: vn(),
            a_d: vn(),
            tau: vn(),
        };
        c.reset();
        Ok(c)
    }

    /// The control law.
    pub fn controller(&self) -> &DynController {
        &self.controller
    }

    /// Back to the initial internal state (zero integral, `α̂` = the nominal parameters,
    /// `τ̂_p` = 0).
    pub fn reset(&mut self) {
        self.controller.initial_state(self.nominal.as_slice(), &mut self.z);
    }

    /// The internal state: the PID integral (`n`), or `[α̂, τ̂_p]` (`p + n`) for APBC;
    /// empty for the laws without state.
    pub fn state(&self) -> &[f64] {
        &self.z
    }

    /// Whether the controller is a task-space one, whose samples need the time and the
    /// base pose ([`Self::step_task`]).
    pub fn is_task(&self) -> bool {
        self.law.task.is_some()
    }

    /// One sample at the measured `eta`, `v` and the reference `eta_d`, `v_d`, `a_d` (each
    /// of `n` entries; checked by the caller): returns the torque, and advances the
    /// internal state over `dt` with its rate at this sample held (`z += dt ż`, then back
    /// into a projection's box). A task-space controller is evaluated at `t = 0` with the
    /// base at the origin: give it the time and the base pose with [`Self::step_task`].
    #[allow(clippy::too_many_arguments)]
    pub fn step(
        &mut self,
        model: &M,
        eta: &[f64],
        v: &[f64],
        eta_d: &[f64],
        v_d: &[f64],
        a_d: &[f64],
        dt: f64,
    ) -> &[f64] {
        self.step_task(model, 0.0, [0.0; 3], eta, v, eta_d, v_d, a_d, dt)
    }

    /// [`Self::step`] at time `t` (s) with the root frame's measured pose `base = [x, y,
    /// θ]` (world): what a task-space controller needs for its frame and its reference
    /// (the other controllers do not depend on either).
    #[allow(clippy::too_many_arguments)]
    pub fn step_task(
        &mut self,
        model: &M,
        t: f64,
        base: [f64; 3],
        eta: &[f64],
        v: &[f64],
        eta_d: &[f64],
        v_d: &[f64],
        a_d: &[f64],
        dt: f64,
    ) -> &[f64] {
        self.eta.as_mut_slice().copy_from_slice(eta);
        self.v.as_mut_slice().copy_from_slice(v);
        self.eta_d.as_mut_slice().copy_from_slice(eta_d);
        self.v_d.as_mut_slice().copy_from_slice(v_d);
        self.a_d.as_mut_slice().copy_from_slice(a_d);
        if let Some(tb) = self.law.task.as_deref_mut() {
            tb.time = t;
            tb.configuration[..3].copy_from_slice(&base);
            tb.configuration[3..].copy_from_slice(eta);
            model.set_pose(&base, &self.eta, &mut self.pose);
        } else {
            model.set_pose(&[0.0, 0.0, 0.0], &self.eta, &mut self.pose);
        }
        let u = Tracking {
            pose: &self.pose,
            eta: &self.eta,
            v: &self.v,
            eta_d: &self.eta_d,
            v_d: &self.v_d,
            a_d: &self.a_d,
        };
        self.controller.control(
            model,
            &self.nominal,
            &u,
            &self.z,
            &mut self.z_dot,
            &mut self.law,
            &mut self.tau,
        );
        for (z, zd) in self.z.iter_mut().zip(&self.z_dot) {
            *z += dt * zd;
        }
        // A projection's box: α̂ₖ₊₁ = Proj(α̂ₖ + dt·rate).
        self.controller.project(&mut self.z);
        self.tau.as_slice()
    }
}
