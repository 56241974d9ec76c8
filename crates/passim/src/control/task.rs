//! Task-space Slotine–Li passivity-based control of a frame's position on the reduced
//! dynamics ([`task_pbc`]; `docs/model.md` §9 for the derivation and the stability
//! argument).
//!
//! The reference joint velocity is
//!
//! ```text
//! v_r(t, q) = v_0 + J⁺_λ (ẋ_d − Λ e_x − J v_0),   v_0 = v_d − γ (η − η_d),
//! ```
//!
//! with `J` the frame's position Jacobian (3 × n, [`crate::Frames`]), `e_x = p − p_d` and the
//! damped least-squares inverse `J⁺_λ = Jᵀ (J Jᵀ + λ² I)⁻¹`: the task through `J⁺_λ`, the
//! joint-space reference `v_0` in the remaining directions (`(I − J⁺_λ J) v_0`). It is a
//! function of `t` and `q` only, so its time derivative along the motion is the directional
//! derivative `∂v_r/∂t + ∂v_r/∂q · q̇`, `q̇ = S(q) v`; [`task_pbc`] evaluates it as a central
//! difference with step [`TASK_DIFFERENCE_STEP`] along that direction (exact to `O(h²)`:
//! no term of `d(J⁺_λ)/dt` is dropped). Then `τ = D v̇_r + F v_r + N − kd1 s`,
//! `s = v − v_r`, with the nominal model.

// The loops index several vectors and gains in step, coordinate by coordinate.
#![allow(clippy::needless_range_loop)]

use nalgebra::allocator::Allocator;
use nalgebra::{DVector, DefaultAllocator, Dim, Matrix3};

use crate::control::laws::{LawBuffers, Tracking, VectorN, VectorP};
use crate::model::spatial::Vec3;
use crate::{FrameWorkspace, ModelError, RobotModel, TaskReference, TaskSample};

/// The time step (s) of the central difference that gives `v̇_r` (see the module
/// documentation): small against every time scale of a reference, large against the
/// rounding of `v_r` (its error is about `1e-16 / h ≈ 1e-10` relative).
pub const TASK_DIFFERENCE_STEP: f64 = 1e-6;

/// The task of a task-space controller: which frame follows which reference, and how.
#[derive(Clone, Debug, PartialEq)]
pub struct TaskGains {
    /// The frame (a link name of the robot).
    pub frame: String,
    /// Its reference position in the world.
    pub reference: TaskReference,
    /// `Λ` (1/s) of `ẋ_r = ẋ_d − Λ e_x`.
    pub lambda: f64,
    /// The damping `λ` (m) of `J⁺_λ = Jᵀ (J Jᵀ + λ² I)⁻¹`.
    pub damping: f64,
    /// The frame's orientation as a task too (a 6-D task, [`crate::OrientationTask`]);
    /// `None`: its position only.
    pub orientation: Option<crate::control::orientation::OrientationTask>,
}

/// Buffers of [`task_pbc`], made once ([`TaskBuffers::new`]) and kept in
/// [`LawBuffers::task`].
#[derive(Clone, Debug)]
pub struct TaskBuffers {
    frames: FrameWorkspace,
    q: Vec<f64>,
    qdot: Vec<f64>,
    v0: DVector<f64>,
    v0_dot: DVector<f64>,
    v0s: DVector<f64>,
    vr: DVector<f64>,
    vr_plus: DVector<f64>,
    vr_minus: DVector<f64>,
    /// The time of the sample (s), set by the loop before the law.
    pub time: f64,
    /// The configuration `q = [x, y, θ, η…]` of the sample, set by the loop before the law
    /// for a model whose pose does not hold it ([`RobotModel::pose_coordinates`] `None`:
    /// the paper's closed-form models).
    pub configuration: Vec<f64>,
    /// The frame's position at the last sample (m, world).
    pub position: Vec3,
    /// Its reference at the last sample.
    pub reference: TaskSample,
    /// The rotation error `e_R = log(R R_dᵀ)^∨` (rad, world) at the last sample (zero
    /// without an orientation task).
    pub orientation_error: Vec3,
}

impl TaskBuffers {
    /// Buffers for `model`; `None` for a model without frame kinematics
    /// ([`RobotModel::task_frame_workspace`]).
    pub fn new<M: RobotModel>(model: &M) -> Option<Self>
    where
        DefaultAllocator: Allocator<M::N> + Allocator<M::P> + Allocator<M::N, M::N> + Allocator<M::N, M::P>,
    {
        let frames = model.task_frame_workspace()?;
        let n = model.n().value();
        let z = || DVector::zeros(n);
        Some(Self {
            frames,
            q: vec![0.0; n + 3],
            qdot: vec![0.0; n + 3],
            v0: z(),
            v0_dot: z(),
            v0s: z(),
            vr: z(),
            vr_plus: z(),
            vr_minus: z(),
            time: 0.0,
            configuration: vec![0.0; n + 3],
            position: Vec3::zeros(),
            reference: TaskSample::default(),
            orientation_error: Vec3::zeros(),
        })
    }
}

/// `v_r(t, q)` into `out` for the joint-space part `v0`; returns the frame's position, the
/// reference at `t` and the rotation error (zero without an orientation task).
#[allow(clippy::too_many_arguments)]
pub(crate) fn reference_rate<M: RobotModel>(
    model: &M,
    task: &TaskGains,
    frames: &mut FrameWorkspace,
    t: f64,
    q: &[f64],
    v: &[f64],
    v0: &DVector<f64>,
    out: &mut DVector<f64>,
) -> Result<(Vec3, TaskSample, Vec3), ModelError>
where
    DefaultAllocator: Allocator<M::N> + Allocator<M::P> + Allocator<M::N, M::N> + Allocator<M::N, M::P>,
{
    let f = model
        .task_frame(frames, q, v, &task.frame)
        .ok_or(ModelError::NoFrames)??;
    let d = task.reference.sample(t);
    if let Some(o) = &task.orientation {
        let (v0, out) = (v0.as_slice(), out.as_mut_slice());
        let e_r = crate::control::orientation::reference_rate_pose(
            f,
            o,
            &d.velocity,
            &d.position,
            task.lambda,
            task.damping,
            v0,
            out,
        );
        return Ok((f.position, d, e_r));
    }
    let j = &f.jacobian;
    let n = v0.len();
    // r = ẋ_d − Λ e_x − J v_0.
    let mut r = d.velocity - (f.position - d.position) * task.lambda;
    let mut a = Matrix3::identity() * (task.damping * task.damping);
    for i in 0..3 {
        for k in 0..n {
            r[i] -= j[(i, k)] * v0[k];
        }
        for l in 0..3 {
            a[(i, l)] += (0..n).map(|k| j[(i, k)] * j[(l, k)]).sum::<f64>();
        }
    }
    // A = J Jᵀ + λ² I is positive definite for λ > 0 (not finite: a non-finite state,
    // which the loop reports).
    let y = match a.cholesky() {
        Some(c) => c.solve(&r),
        None => Vec3::repeat(f64::NAN),
    };
    for k in 0..n {
        out[k] = v0[k] + (0..3).map(|i| j[(i, k)] * y[i]).sum::<f64>();
    }
    Ok((f.position, d, Vec3::zeros()))
}

/// The task-space sliding quantities (module documentation): `e = η − η_d`, `ė`, the
/// task-space `v_r`, its derivative `v̇_r` and `s = v − v_r` into `b`, the frame's
/// position and reference into `b.task`; `gamma` is the null-space gain of
/// `v_0 = v_d − γ (η − η_d)`.
///
/// # Errors
/// [`ModelError::NoFrames`] for a model without frame kinematics (or without
/// [`LawBuffers::task`]), [`ModelError::UnknownFrame`] for a frame it does not have.
pub fn task_sliding<M: RobotModel>(
    model: &M,
    task: &TaskGains,
    gamma: &[f64],
    u: &Tracking<'_, M>,
    b: &mut LawBuffers<M>,
) -> Result<(), ModelError>
where
    DefaultAllocator:
        Allocator<M::N> + Allocator<M::P> + Allocator<M::N, M::N> + Allocator<M::N, M::P> + Allocator<M::P, M::N>,
{
    let tb = b.task.as_deref_mut().ok_or(ModelError::NoFrames)?;
    if let Some(q) = model.pose_coordinates(u.pose) {
        tb.configuration.copy_from_slice(q);
    }
    let n = u.v.len();
    let v = u.v.as_slice();
    for i in 0..n {
        let e = u.eta[i] - u.eta_d[i];
        b.e[i] = e;
        b.e_dot[i] = u.v[i] - u.v_d[i];
        tb.v0[i] = u.v_d[i] - gamma[i] * e;
        tb.v0_dot[i] = u.a_d[i] - gamma[i] * b.e_dot[i];
    }
    // q̇ = S(q) v in the coordinates [x, y, θ, η…].
    let [xd, yd] = model.base_velocity(tb.configuration[2], v[0], v[1]);
    tb.qdot[0] = xd;
    tb.qdot[1] = yd;
    tb.qdot[2] = model.heading(0.0, v[0], v[1]);
    tb.qdot[3..].copy_from_slice(v);
    let t = tb.time;
    let (position, reference, orientation_error) =
        reference_rate(model, task, &mut tb.frames, t, &tb.configuration, v, &tb.v0, &mut tb.vr)?;
    tb.position = position;
    tb.reference = reference;
    tb.orientation_error = orientation_error;
    // v̇_r: the central difference along (t, q, v_0) → (t ± h, q ± h q̇, v_0 ± h v̇_0).
    let h = TASK_DIFFERENCE_STEP;
    let TaskBuffers {
        frames,
        q: qs,
        configuration: q,
        qdot,
        v0,
        v0_dot,
        v0s,
        vr_plus,
        vr_minus,
        ..
    } = tb;
    for (sign, out) in [(1.0, vr_plus), (-1.0, vr_minus)] {
        for k in 0..n + 3 {
            qs[k] = q[k] + sign * h * qdot[k];
        }
        // v_0 is linear in (η, η_d, v_d): its shifted value is exact.
        for i in 0..n {
            v0s[i] = v0[i] + sign * h * v0_dot[i];
        }
        reference_rate(model, task, frames, t + sign * h, qs, v, v0s, out)?;
    }
    for i in 0..n {
        b.vr[i] = tb.vr[i];
        b.vr_dot[i] = (tb.vr_plus[i] - tb.vr_minus[i]) / (2.0 * h);
        b.s[i] = u.v[i] - tb.vr[i];
    }
    Ok(())
}

/// The commanded rates `v_r(t, q)` of (T3) alone (no derivative), with
/// `v_0 = v_d − γ (η − η_d)`, into the buffers' `v_r`, which it returns; the frame's
/// position, reference and rotation error into the buffers (the kinematic baseline,
/// [`crate::control::resolved_rate`]).
///
/// # Errors
/// As [`task_sliding`].
pub(crate) fn commanded_rates<'b, M: RobotModel>(
    model: &M,
    task: &TaskGains,
    gamma: &[f64],
    u: &Tracking<'_, M>,
    tb: &'b mut TaskBuffers,
) -> Result<&'b DVector<f64>, ModelError>
where
    DefaultAllocator:
        Allocator<M::N> + Allocator<M::P> + Allocator<M::N, M::N> + Allocator<M::N, M::P> + Allocator<M::P, M::N>,
{
    // As task_sliding: the configuration from the pose, or as the loop set it.
    if let Some(q) = model.pose_coordinates(u.pose) {
        tb.configuration.copy_from_slice(q);
    }
    for i in 0..u.v.len() {
        tb.v0[i] = u.v_d[i] - gamma[i] * (u.eta[i] - u.eta_d[i]);
    }
    let (position, reference, orientation_error) = reference_rate(
        model,
        task,
        &mut tb.frames,
        tb.time,
        &tb.configuration,
        u.v.as_slice(),
        &tb.v0,
        &mut tb.vr,
    )?;
    tb.position = position;
    tb.reference = reference;
    tb.orientation_error = orientation_error;
    Ok(&tb.vr)
}

/// Task-space Slotine–Li PBC (module documentation, `docs/model.md` §9):
/// `τ = D̂ v̇_r + F̂ v_r + N̂ − kd1 s` with the task-space `v_r` of [`task_sliding`].
///
/// # Errors
/// As [`task_sliding`].
#[allow(clippy::too_many_arguments)]
pub fn task_pbc<M: RobotModel>(
    model: &M,
    task: &TaskGains,
    gamma: &[f64],
    kd1: &[f64],
    nominal: &VectorP<M>,
    u: &Tracking<'_, M>,
    b: &mut LawBuffers<M>,
    tau: &mut VectorN<M>,
) -> Result<(), ModelError>
where
    DefaultAllocator:
        Allocator<M::N> + Allocator<M::P> + Allocator<M::N, M::N> + Allocator<M::N, M::P> + Allocator<M::P, M::N>,
{
    task_sliding(model, task, gamma, u, b)?;
    model.inverse_dynamics(&mut b.model, u.pose, nominal, u.v, &b.vr, &b.vr_dot, tau);
    for i in 0..tau.len() {
        tau[i] -= kd1[i] * b.s[i];
    }
    Ok(())
}

/// Task-space adaptive PBC: the adaptive law of [`crate::laws::apbc`]
/// (`τ = Y α̂ − kd1 s − τ̂_p`, `α̂̇ = −Γ_α Yᵀ s`, `τ̂̇_p = Γ_d s`) with the task-space `v_r`
/// of [`task_sliding`].
///
/// # Errors
/// As [`task_sliding`].
#[allow(clippy::too_many_arguments)]
pub fn task_apbc<M: RobotModel>(
    model: &M,
    task: &TaskGains,
    gamma: &[f64],
    kd1: &[f64],
    adapt: &crate::laws::Adaptation<'_>,
    u: &Tracking<'_, M>,
    z: &[f64],
    z_dot: &mut [f64],
    b: &mut LawBuffers<M>,
    tau: &mut VectorN<M>,
) -> Result<(), ModelError>
where
    DefaultAllocator:
        Allocator<M::N> + Allocator<M::P> + Allocator<M::N, M::N> + Allocator<M::N, M::P> + Allocator<M::P, M::N>,
{
    task_sliding(model, task, gamma, u, b)?;
    crate::laws::apbc_terms(model, kd1, adapt, u, z, z_dot, b, tau);
    Ok(())
}
