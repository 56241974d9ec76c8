//! One interface for every robot model: the paper's two closed-form models
//! ([`MobileManipulator`], `n = 4` coordinates fixed in the types) and a robot read from a
//! URDF file ([`UrdfRobot`], `n` known at run time).
//!
//! The controllers' laws ([`crate::laws`]) are written once against [`RobotModel`]; the
//! coordinate dimension is a nalgebra [`Dim`]: `Const<4>` for the paper's models, so they
//! compile to the same fixed-size operations as before, and [`Dyn`] for URDF robots, with
//! every buffer made once per run ([`RobotModel::workspace`]) so no evaluation allocates.
//!
//! The inertial parameters `α` are an argument of every evaluation, because a plant's
//! vary in time and the adaptive controller evaluates its estimate `α̂`.

use nalgebra::allocator::Allocator;
use nalgebra::{Const, DMatrix, DVector, DefaultAllocator, Dim, Dyn, OMatrix, OVector};

use super::reduced::{UrdfRobot, UrdfWorkspace};
use super::{ArmTrig, MobileManipulator, Vector4};
use crate::model::params::N_ALPHA;
use crate::model::spatial::N_BODY_PARAMS;
use crate::{solve_spd, ModelError};

/// A robot's reduced dynamics `D(q, α) v̇ + F(q, v, α) v + N(q, α) = τ` and its regressor,
/// evaluated into caller-owned buffers.
pub trait RobotModel
where
    DefaultAllocator:
        Allocator<Self::N> + Allocator<Self::P> + Allocator<Self::N, Self::N> + Allocator<Self::N, Self::P>,
{
    /// The number of reduced coordinates `n = dim η` (of `v` and `τ`).
    type N: Dim;
    /// The number of inertial parameters `dim α`.
    type P: Dim;
    /// The configuration the evaluations need, computed once per state from `q` and `η`
    /// ([`Self::set_pose`]) and shared by the plant and the controller.
    type Pose: Clone + std::fmt::Debug;
    /// Buffers for the evaluations; one per run, reused.
    type Workspace: Clone + std::fmt::Debug;

    /// `n` as a dimension value.
    fn n(&self) -> Self::N;
    /// `dim α` as a dimension value.
    fn p(&self) -> Self::P;
    /// The names of `η`'s coordinates, in order.
    fn coordinate_names(&self) -> Vec<String>;
    /// The names of `α`'s entries, in order.
    fn parameter_names(&self) -> Vec<String>;
    /// The heading `θ` after the right and left wheels turned by `d_right`, `d_left` from
    /// heading `theta0` (the heading is a function of the wheel angles: rolling without
    /// slipping).
    fn heading(&self, theta0: f64, d_right: f64, d_left: f64) -> f64;
    /// The world velocity `(ẋ, ẏ)` of the root frame's origin at heading `theta` and wheel
    /// rates `v_right`, `v_left`.
    fn base_velocity(&self, theta: f64, v_right: f64, v_left: f64) -> [f64; 2];
    /// The wheel rates `[ω_right, ω_left]` that move the root frame forward at `speed` (m/s)
    /// while it turns at `yaw_rate` (rad/s).
    fn wheel_rates(&self, speed: f64, yaw_rate: f64) -> [f64; 2];
    /// Fresh buffers for this model.
    fn workspace(&self) -> Self::Workspace;
    /// A pose with every entry zero, to be overwritten by [`Self::set_pose`].
    fn empty_pose(&self) -> Self::Pose;
    /// The pose at `q = [x, y, θ, …]` and reduced coordinates `η`, written into `pose`.
    fn set_pose(&self, q: &[f64], eta: &OVector<f64, Self::N>, pose: &mut Self::Pose);

    /// The configuration `q = [x, y, θ, η…]` a pose holds, for task-space control; `None`
    /// (the default) for a model whose pose does not hold the base's position.
    fn pose_coordinates<'p>(&self, pose: &'p Self::Pose) -> Option<&'p [f64]> {
        let _ = pose;
        None
    }
    /// Buffers for [`Self::task_frame`]; `None` (the default) for a model without
    /// task-space control.
    fn task_frame_workspace(&self) -> Option<crate::FrameWorkspace> {
        None
    }
    /// The kinematics of frame `name` at `q` (as [`Self::pose_coordinates`] gives it) and
    /// rates `v` ([`crate::Frames::frame`]), for task-space control; `None` (the default)
    /// for a model without it.
    fn task_frame<'w>(
        &self,
        ws: &'w mut crate::FrameWorkspace,
        q: &[f64],
        v: &[f64],
        name: &str,
    ) -> Option<Result<&'w crate::FrameKinematics, ModelError>> {
        let _ = (ws, q, v, name);
        None
    }

    /// `out = D a + F(q, v) w + N` (the model part of the PBC and computed-torque laws).
    #[allow(clippy::too_many_arguments)]
    fn inverse_dynamics(
        &self,
        ws: &mut Self::Workspace,
        pose: &Self::Pose,
        alpha: &OVector<f64, Self::P>,
        v: &OVector<f64, Self::N>,
        w: &OVector<f64, Self::N>,
        a: &OVector<f64, Self::N>,
        out: &mut OVector<f64, Self::N>,
    );

    /// `out = Y(q, v, v_r, v̇_r)` with `Y α = D v̇_r + F v_r + N`.
    fn regressor(
        &self,
        ws: &mut Self::Workspace,
        pose: &Self::Pose,
        v: &OVector<f64, Self::N>,
        vr: &OVector<f64, Self::N>,
        vr_dot: &OVector<f64, Self::N>,
        out: &mut OMatrix<f64, Self::N, Self::P>,
    );

    /// The regressor terms of the adaptive law: `tau = Y α̂` and, when `adapted` is given,
    /// `ys = Yᵀ s` with `Y = Y(q, v, v_r, v̇_r)`. `adapted` holds one gain per parameter
    /// (missing ones count as zero): an implementation may leave zero the entries of `ys`
    /// whose parameter block has no nonzero gain. `y` and `yt` are scratch (`Y` and `Yᵀ`).
    ///
    /// The default forms `Y` ([`Self::regressor`]) and multiplies; a robot with a recursive
    /// implementation computes `Y α̂` as inverse dynamics with the parameters `α̂` and
    /// `Yᵀ s` by a pass over the adapted bodies only.
    #[allow(clippy::too_many_arguments)]
    fn adaptive_terms(
        &self,
        ws: &mut Self::Workspace,
        pose: &Self::Pose,
        v: &OVector<f64, Self::N>,
        vr: &OVector<f64, Self::N>,
        vr_dot: &OVector<f64, Self::N>,
        alpha_hat: &OVector<f64, Self::P>,
        s: &OVector<f64, Self::N>,
        adapted: Option<&[f64]>,
        y: &mut OMatrix<f64, Self::N, Self::P>,
        yt: &mut OMatrix<f64, Self::P, Self::N>,
        ys: &mut OVector<f64, Self::P>,
        tau: &mut OVector<f64, Self::N>,
    ) where
        DefaultAllocator: Allocator<Self::P, Self::N>,
    {
        self.regressor(ws, pose, v, vr, vr_dot, y);
        if adapted.is_some() {
            y.transpose_to(yt);
            yt.mul_to(s, ys);
        }
        y.mul_to(alpha_hat, tau);
    }

    /// Lets the next evaluation in `to` at exactly the pose last evaluated in `from` take
    /// `from`'s pose-dependent quantities instead of computing them again (URDF robots: the
    /// joint transforms and `S`; the same bits either way). Both are workspaces of this
    /// model. Does nothing by default.
    fn share_pose(&self, _from: &Self::Workspace, _to: &mut Self::Workspace) {}

    /// `d = D(q, α)`.
    fn inertia(
        &self,
        ws: &mut Self::Workspace,
        pose: &Self::Pose,
        alpha: &OVector<f64, Self::P>,
        v: &OVector<f64, Self::N>,
        d: &mut OMatrix<f64, Self::N, Self::N>,
    );

    /// `vdot = D⁻¹(τ − F v − N)`.
    ///
    /// # Errors
    /// [`ModelError::SingularInertia`] where `D` is not numerically positive definite.
    fn forward_dynamics(
        &self,
        ws: &mut Self::Workspace,
        pose: &Self::Pose,
        alpha: &OVector<f64, Self::P>,
        v: &OVector<f64, Self::N>,
        tau: &OVector<f64, Self::N>,
        vdot: &mut OVector<f64, Self::N>,
    ) -> Result<(), ModelError>;
}

impl RobotModel for MobileManipulator {
    type N = Const<4>;
    type P = Const<N_ALPHA>;
    type Pose = ArmTrig;
    type Workspace = ();

    fn n(&self) -> Const<4> {
        Const
    }
    fn p(&self) -> Const<N_ALPHA> {
        Const
    }
    fn coordinate_names(&self) -> Vec<String> {
        ["θr", "θl", "θ1", "θ2"].map(String::from).to_vec()
    }
    fn parameter_names(&self) -> Vec<String> {
        crate::ALPHA_NAMES.map(String::from).to_vec()
    }
    #[inline]
    fn heading(&self, theta0: f64, d_right: f64, d_left: f64) -> f64 {
        MobileManipulator::heading(self, theta0, d_right, d_left)
    }
    #[inline]
    fn base_velocity(&self, theta: f64, v_right: f64, v_left: f64) -> [f64; 2] {
        // As in the paper's closed loop: the axle midpoint moves at (r/2)(ωr + ωl).
        let speed = 0.5 * self.geometry.r * (v_right + v_left);
        let (s, c) = crate::sin_cos(theta);
        [speed * c, speed * s]
    }
    fn wheel_rates(&self, speed: f64, yaw_rate: f64) -> [f64; 2] {
        let g = &self.geometry;
        [(speed + g.d * yaw_rate) / g.r, (speed - g.d * yaw_rate) / g.r]
    }
    fn workspace(&self) {}
    fn empty_pose(&self) -> ArmTrig {
        ArmTrig {
            s1: 0.0,
            c1: 1.0,
            s2: 0.0,
            c2: 1.0,
        }
    }
    #[inline]
    fn set_pose(&self, _q: &[f64], eta: &Vector4, pose: &mut ArmTrig) {
        *pose = ArmTrig::new(eta[2], eta[3]);
    }
    fn task_frame_workspace(&self) -> Option<crate::FrameWorkspace> {
        Some(crate::Frames::frame_workspace(self))
    }
    /// `q = [x, y, θ, θr, θl, θ1, θ2]` (the task law's `[x, y, θ, η…]`); the frames are
    /// [`crate::Frames::frame`]'s at `[x, y, θ, θ1, θ2]` (none depends on the wheel angles).
    fn task_frame<'w>(
        &self,
        ws: &'w mut crate::FrameWorkspace,
        q: &[f64],
        v: &[f64],
        name: &str,
    ) -> Option<Result<&'w crate::FrameKinematics, ModelError>> {
        if q.len() != 7 {
            return Some(Err(ModelError::ConfigurationLength {
                expected: 7,
                got: q.len(),
            }));
        }
        Some(crate::Frames::frame(self, ws, &[q[0], q[1], q[2], q[5], q[6]], v, name))
    }
    #[inline]
    fn inverse_dynamics(
        &self,
        _: &mut (),
        pose: &ArmTrig,
        alpha: &crate::Alpha,
        v: &Vector4,
        w: &Vector4,
        a: &Vector4,
        out: &mut Vector4,
    ) {
        *out = MobileManipulator::inverse_dynamics(self, pose, alpha, v, w, a);
    }
    #[inline]
    fn regressor(
        &self,
        _: &mut (),
        pose: &ArmTrig,
        v: &Vector4,
        vr: &Vector4,
        vr_dot: &Vector4,
        out: &mut crate::Regressor,
    ) {
        *out = self.regressor_trig(pose, v, vr, vr_dot);
    }
    #[inline]
    fn inertia(&self, _: &mut (), pose: &ArmTrig, alpha: &crate::Alpha, v: &Vector4, d: &mut crate::Matrix4) {
        *d = self.reduced_trig(pose, v, alpha).d;
    }
    #[inline]
    fn forward_dynamics(
        &self,
        _: &mut (),
        pose: &ArmTrig,
        alpha: &crate::Alpha,
        v: &Vector4,
        tau: &Vector4,
        vdot: &mut Vector4,
    ) -> Result<(), ModelError> {
        let (d, bias) = self.mass_and_bias(pose, v, alpha);
        *vdot = solve_spd(&d, &(tau - bias))?;
        Ok(())
    }
}

/// Buffers of a [`UrdfRobot`] evaluated through [`RobotModel`]: the robot's tree with the
/// parameters last asked for (set only when they change), and its workspace.
#[derive(Clone, Debug)]
pub struct UrdfModelWorkspace {
    robot: UrdfRobot,
    loaded: DVector<f64>,
    inner: UrdfWorkspace,
    /// Per parameter block: adapted (a nonzero gain) in the last [`RobotModel::adaptive_terms`].
    adapted: Vec<bool>,
}

impl UrdfModelWorkspace {
    /// The tree evaluated with parameters `alpha` (loaded only when they differ from the last).
    ///
    /// Block by block: an adaptive law's estimate changes only in its adapted bodies, and
    /// a block loaded is the same inertia as [`UrdfRobot::set_parameters`] makes of it.
    fn with(&mut self, alpha: &DVector<f64>) -> (&UrdfRobot, &mut UrdfWorkspace) {
        // Same length (both from the same robot, checked by the callers' dimensions).
        for (b, (now, want)) in self
            .loaded
            .as_mut_slice()
            .chunks_exact_mut(N_BODY_PARAMS)
            .zip(alpha.as_slice().chunks_exact(N_BODY_PARAMS))
            .enumerate()
        {
            // The same bits are the same block (the comparison of floats would reload a
            // block holding a NaN, as the same bits); only blocks with other bits are
            // compared as numbers, as before.
            let other_bits = now
                .iter()
                .zip(want)
                .fold(0, |acc, (a, b)| acc | (a.to_bits() ^ b.to_bits()));
            if other_bits != 0 && now != want {
                let mut block = [0.0; N_BODY_PARAMS];
                block.copy_from_slice(want);
                self.robot.set_block_unchecked(b, &block);
                now.copy_from_slice(want);
            }
        }
        (&self.robot, &mut self.inner)
    }
}

impl RobotModel for UrdfRobot {
    type N = Dyn;
    type P = Dyn;
    /// `q = [x, y, θ, η…]`.
    type Pose = DVector<f64>;
    type Workspace = UrdfModelWorkspace;

    fn n(&self) -> Dyn {
        Dyn(UrdfRobot::n(self))
    }
    fn p(&self) -> Dyn {
        Dyn(self.n_params())
    }
    fn coordinate_names(&self) -> Vec<String> {
        self.coordinates().to_vec()
    }
    fn parameter_names(&self) -> Vec<String> {
        UrdfRobot::parameter_names(self)
    }
    #[inline]
    fn heading(&self, theta0: f64, d_right: f64, d_left: f64) -> f64 {
        let [r, l] = self.wheels.base_columns;
        theta0 + r[2] * d_right + l[2] * d_left
    }
    #[inline]
    fn base_velocity(&self, theta: f64, v_right: f64, v_left: f64) -> [f64; 2] {
        let [r, l] = self.wheels.base_columns;
        let (vx, vy) = (r[0] * v_right + l[0] * v_left, r[1] * v_right + l[1] * v_left);
        let (s, c) = crate::sin_cos(theta);
        [c * vx - s * vy, s * vx + c * vy]
    }
    fn wheel_rates(&self, speed: f64, yaw_rate: f64) -> [f64; 2] {
        // [v_x; ω] = [[r_x, l_x]; [r_ω, l_ω]] [ω_right; ω_left], solved by Cramer's rule
        // (the determinant is nonzero for two wheels on a common horizontal axis).
        let [r, l] = self.wheels.base_columns;
        let det = r[0] * l[2] - l[0] * r[2];
        [
            (speed * l[2] - l[0] * yaw_rate) / det,
            (r[0] * yaw_rate - r[2] * speed) / det,
        ]
    }
    fn workspace(&self) -> UrdfModelWorkspace {
        UrdfModelWorkspace {
            robot: self.clone(),
            loaded: self.parameters(),
            inner: UrdfRobot::workspace(self),
            adapted: vec![false; self.n_params() / N_BODY_PARAMS],
        }
    }
    fn empty_pose(&self) -> DVector<f64> {
        DVector::zeros(self.nq())
    }
    fn set_pose(&self, q: &[f64], eta: &DVector<f64>, pose: &mut DVector<f64>) {
        pose[0] = q[0];
        pose[1] = q[1];
        pose[2] = q[2];
        for (k, e) in eta.iter().enumerate() {
            pose[3 + k] = *e;
        }
    }
    fn pose_coordinates<'p>(&self, pose: &'p DVector<f64>) -> Option<&'p [f64]> {
        Some(pose.as_slice())
    }
    fn task_frame_workspace(&self) -> Option<crate::FrameWorkspace> {
        Some(crate::Frames::frame_workspace(self))
    }
    fn task_frame<'w>(
        &self,
        ws: &'w mut crate::FrameWorkspace,
        q: &[f64],
        v: &[f64],
        name: &str,
    ) -> Option<Result<&'w crate::FrameKinematics, ModelError>> {
        Some(crate::Frames::frame(self, ws, q, v, name))
    }
    fn inverse_dynamics(
        &self,
        ws: &mut UrdfModelWorkspace,
        pose: &DVector<f64>,
        alpha: &DVector<f64>,
        v: &DVector<f64>,
        w: &DVector<f64>,
        a: &DVector<f64>,
        out: &mut DVector<f64>,
    ) {
        let (robot, inner) = ws.with(alpha);
        out.copy_from(robot.inverse_dynamics(inner, pose.as_slice(), v.as_slice(), w.as_slice(), a.as_slice()));
    }
    fn regressor(
        &self,
        ws: &mut UrdfModelWorkspace,
        pose: &DVector<f64>,
        v: &DVector<f64>,
        vr: &DVector<f64>,
        vr_dot: &DVector<f64>,
        out: &mut DMatrix<f64>,
    ) {
        out.copy_from(UrdfRobot::regressor(
            &ws.robot,
            &mut ws.inner,
            pose.as_slice(),
            v.as_slice(),
            vr.as_slice(),
            vr_dot.as_slice(),
        ));
    }
    fn adaptive_terms(
        &self,
        ws: &mut UrdfModelWorkspace,
        pose: &DVector<f64>,
        v: &DVector<f64>,
        vr: &DVector<f64>,
        vr_dot: &DVector<f64>,
        alpha_hat: &DVector<f64>,
        s: &DVector<f64>,
        adapted: Option<&[f64]>,
        _y: &mut DMatrix<f64>,
        _yt: &mut DMatrix<f64>,
        ys: &mut DVector<f64>,
        tau: &mut DVector<f64>,
    ) {
        // Y α̂ = D(α̂) v̇_r + F(α̂) v_r + N(α̂): one modified Newton–Euler pass with the
        // estimate loaded in the workspace's tree; Yᵀ s over the adapted bodies, from the
        // same joint transforms and forward pass.
        match adapted {
            Some(gains) => {
                let mut blocks = gains.chunks(N_BODY_PARAMS);
                for flag in ws.adapted.iter_mut() {
                    *flag = blocks.next().is_some_and(|block| block.iter().any(|g| *g != 0.0));
                }
                let flags = std::mem::take(&mut ws.adapted);
                let (robot, inner) = ws.with(alpha_hat);
                robot.inverse_dynamics_and_regressor_transpose_mul(
                    inner,
                    pose.as_slice(),
                    v.as_slice(),
                    vr.as_slice(),
                    vr_dot.as_slice(),
                    s.as_slice(),
                    &flags,
                );
                ws.adapted = flags;
                tau.copy_from(&ws.inner.tau);
                ys.copy_from(&ws.inner.yt_w);
            }
            None => RobotModel::inverse_dynamics(self, ws, pose, alpha_hat, v, vr, vr_dot, tau),
        }
    }
    fn share_pose(&self, from: &UrdfModelWorkspace, to: &mut UrdfModelWorkspace) {
        self.share_kinematics(&from.inner, &mut to.inner);
    }
    fn inertia(
        &self,
        ws: &mut UrdfModelWorkspace,
        pose: &DVector<f64>,
        alpha: &DVector<f64>,
        v: &DVector<f64>,
        d: &mut DMatrix<f64>,
    ) {
        let (robot, inner) = ws.with(alpha);
        d.copy_from(&robot.mass_and_bias(inner, pose.as_slice(), v.as_slice()).d);
    }
    fn forward_dynamics(
        &self,
        ws: &mut UrdfModelWorkspace,
        pose: &DVector<f64>,
        alpha: &DVector<f64>,
        v: &DVector<f64>,
        tau: &DVector<f64>,
        vdot: &mut DVector<f64>,
    ) -> Result<(), ModelError> {
        let (robot, inner) = ws.with(alpha);
        vdot.copy_from(robot.forward_dynamics(inner, pose.as_slice(), v.as_slice(), tau.as_slice())?);
        Ok(())
    }
}
