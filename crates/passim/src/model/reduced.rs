//! The reduced dynamics of a differential-drive mobile manipulator read from a URDF file:
//! `D(q) v̇ + F(q, v) v + N(q) = τ` in `η = [φ_right, φ_left, other joints…]`, `v = η̇`.
//!
//! Rolling without slipping (each wheel's contact point has zero velocity) gives
//! `q̇ = S(q) v` for the full coordinates `q = [x, y, θ, joints…]`; only `θ` enters `S`.
//! Then `D = SᵀMS` ([`super::multibody::crba`]), and every product
//! `D a + F w + N = Sᵀ(M(S a + Ṡ w) + C(q, S v) S w + G)` is one modified Newton–Euler
//! pass ([`super::multibody::rnea`]) projected with `Sᵀ`: `h = F v + N` with `w = v, a = 0`,
//! `N` with `v = w = a = 0`. `C` is the Christoffel one, so `Ḋ − 2F` is skew-symmetric.
//! Code layout and the contract: `docs/model.md`, "URDF robots".

use nalgebra::{DMatrix, DVector};

use super::multibody::{self, MultibodyWorkspace};
use super::spatial::{Inertia, Mat3, Vec3, BODY_PARAM_NAMES, N_BODY_PARAMS};
use super::tree::{JointKind, Multibody, ROOT_BODY};
use super::MIN_PIVOT_RATIO;
use crate::ModelError;

/// A joint's URDF `<limit>` (continuous joints: infinite position limits) and
/// `<dynamics>`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimits {
    /// Lower position limit (rad or m).
    pub lower: f64,
    /// Upper position limit (rad or m).
    pub upper: f64,
    /// Effort limit (N·m or N); 0 if the file gives none.
    pub effort: f64,
    /// Velocity limit (rad/s or m/s); 0 if the file gives none.
    pub velocity: f64,
    /// `<dynamics damping>` (N·m·s/rad or N·s/m); 0 if the file gives none.
    pub damping: f64,
    /// `<dynamics friction>` (N·m or N); 0 if the file gives none.
    pub friction: f64,
}

/// The two wheels of the differential drive, in the root frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WheelGeometry {
    /// Body (full coordinate) index of the right and left wheel joints.
    pub bodies: [usize; 2],
    /// Wheel centres (joint origins) in the root frame (m).
    pub centres: [Vec3; 2],
    /// Unit wheel axes in the root frame.
    pub axes: [Vec3; 2],
    /// Wheel radius (m).
    pub radius: f64,
    /// Root-frame base velocity `(v_x, v_y, ω)` per unit rate of the right and left wheel.
    pub base_columns: [[f64; 3]; 2],
}

impl WheelGeometry {
    /// The wheels with centres `c` and axes `a` (root frame) and radius `r`. The contact
    /// point `c_w − r e_z` of wheel `w` has zero velocity:
    /// `v + ω e_z × c_w = φ̇_w u_w` with `u_w = r (a_w × e_z)`, `v` and `ω` the root's
    /// velocity and yaw rate. Subtracting the two wheels' equations gives `ω`, then `v`.
    /// The axes must be horizontal and collinear (checked by the caller).
    pub fn new(bodies: [usize; 2], c: [Vec3; 2], a: [Vec3; 2], r: f64) -> Self {
        let ez = Vec3::z();
        let u = [a[0].cross(&ez) * r, a[1].cross(&ez) * r];
        let d = c[0] - c[1];
        let e = ez.cross(&d);
        let d2 = d.dot(&d);
        let w_right = e.dot(&u[0]) / d2;
        let w_left = -e.dot(&u[1]) / d2;
        let turn = ez.cross(&c[0]);
        let v_right = u[0] - turn * w_right;
        let v_left = -turn * w_left;
        Self {
            bodies,
            centres: c,
            axes: a,
            radius: r,
            base_columns: [[v_right.x, v_right.y, w_right], [v_left.x, v_left.y, w_left]],
        }
    }
}

/// `D`, `h = F v + N` and `N` at one state.
#[derive(Clone, Debug, PartialEq)]
pub struct Reduced {
    /// Reduced inertia `D = SᵀMS` (n×n, symmetric positive definite).
    pub d: DMatrix<f64>,
    /// Bias `h = F(q, v) v + N(q)`.
    pub h: DVector<f64>,
    /// Gravity `N = SᵀG`.
    pub n: DVector<f64>,
}

/// Buffers for one [`UrdfRobot`]: make one with [`UrdfRobot::workspace`] and reuse it;
/// no evaluation allocates.
#[derive(Clone, Debug)]
pub struct UrdfWorkspace {
    mb: MultibodyWorkspace,
    qf: DVector<f64>,
    qdf: DVector<f64>,
    qdrf: DVector<f64>,
    qddrf: DVector<f64>,
    /// `S w` for [`UrdfRobot::regressor_transpose_mul`]'s `w`.
    uf: DVector<f64>,
    s: DMatrix<f64>,
    sdot: DMatrix<f64>,
    /// `Dᵀ` copied for [`cholesky_solve`] (row `i` of `D` contiguous), then its factor.
    chol: DMatrix<f64>,
    /// The `q` of the joint transforms in `mb` and of `s`, `sdot` (meaningful once `kin_set`).
    kin_q: Vec<f64>,
    /// `kin_q` holds a `q` evaluated in this workspace.
    kin_set: bool,
    /// The next evaluation at exactly `kin_q` may take the transforms and `S` as they are
    /// (put there by [`UrdfRobot::share_kinematics`]).
    kin_shared: bool,
    /// The last [`UrdfRobot::dynamics`].
    pub reduced: Reduced,
    /// The last [`UrdfRobot::forward_dynamics`].
    pub vdot: DVector<f64>,
    /// The last [`UrdfRobot::inverse_dynamics`].
    pub tau: DVector<f64>,
    /// The last [`UrdfRobot::coriolis`] (n×n).
    pub f: DMatrix<f64>,
    /// The last [`UrdfRobot::regressor`] (n × number of parameters).
    pub y: DMatrix<f64>,
    /// The last [`UrdfRobot::regressor_transpose_mul`] (number of parameters).
    pub yt_w: DVector<f64>,
}

/// A differential-drive mobile manipulator read from a URDF file (see
/// [`super::urdf::load`]).
#[derive(Clone, Debug, PartialEq)]
pub struct UrdfRobot {
    /// The file it was read from.
    pub source: String,
    /// The kinematic tree in full coordinates.
    pub multibody: Multibody,
    /// The wheels.
    pub wheels: WheelGeometry,
    coordinates: Vec<String>,
    eta_body: Vec<usize>,
    /// The reduced coordinate of each body (`usize::MAX` for the planar root's three).
    body_row: Vec<usize>,
    /// The root body's joint is a turn about its frame's `z` axis with an identity fixed part.
    root_is_turn: bool,
    limits: Vec<JointLimits>,
    /// Every link: its name, the parameter block of the body it belongs to (merged by
    /// fixed joints or its own), its frame's rotation and origin in that body's frame.
    link_frames: Vec<(String, usize, Mat3, Vec3)>,
}

impl UrdfRobot {
    /// The robot of tree `multibody` with `wheels`; `limits[i]` belongs to body `i + 3`.
    pub(crate) fn new(
        source: &str,
        multibody: Multibody,
        wheels: WheelGeometry,
        limits: Vec<JointLimits>,
    ) -> Result<Self, String> {
        let mut eta_body = vec![wheels.bodies[0], wheels.bodies[1]];
        eta_body.extend((ROOT_BODY + 1..multibody.dof()).filter(|i| !wheels.bodies.contains(i)));
        if eta_body.len() + ROOT_BODY + 1 != multibody.dof() || limits.len() + ROOT_BODY + 1 != multibody.dof() {
            return Err(format!(
                "inconsistent tree: {} bodies, {} coordinates",
                multibody.dof(),
                eta_body.len()
            ));
        }
        let coordinates = eta_body.iter().map(|&i| multibody.bodies[i].joint.clone()).collect();
        let limits = eta_body.iter().map(|&i| limits[i - ROOT_BODY - 1]).collect();
        let mut body_row = vec![usize::MAX; multibody.dof()];
        for (k, &i) in eta_body.iter().enumerate() {
            body_row[i] = k;
        }
        let root = &multibody.bodies[ROOT_BODY];
        let root_is_turn = root.kind == JointKind::Revolute
            && root.axis == Vec3::z()
            && root.x_tree == super::spatial::Transform::identity();
        Ok(Self {
            root_is_turn,
            source: source.to_string(),
            multibody,
            wheels,
            coordinates,
            eta_body,
            body_row,
            limits,
            link_frames: Vec::new(),
        })
    }

    /// Records where every link's frame is (see [`Self::link_frame`]); `frames` holds
    /// `(link, multibody body, rotation, origin)`.
    pub(crate) fn set_link_frames(&mut self, frames: Vec<(String, usize, Mat3, Vec3)>) {
        self.link_frames = frames
            .into_iter()
            .map(|(l, body, rot, pos)| (l, body - ROOT_BODY, rot, pos))
            .collect();
    }

    /// The link's body (its parameter block, the position in [`Self::bodies`]) and the
    /// pose of the link's frame in the body's frame, `p_body = origin + rotation · p_link`:
    /// the identity for a body's own link, the fixed joints' chain for a link merged into
    /// it. `None` for a name that is no link of the URDF.
    pub fn link_frame(&self, link: &str) -> Option<(usize, &Mat3, &Vec3)> {
        self.link_frames
            .iter()
            .find(|(l, ..)| l == link)
            .map(|(_, b, rot, pos)| (*b, rot, pos))
    }

    /// Every link of the URDF, in the tree's order (bodies and links merged into them).
    pub fn links(&self) -> impl Iterator<Item = &str> {
        self.link_frames.iter().map(|(l, ..)| l.as_str())
    }

    /// Number of reduced coordinates `n = dim η`.
    pub fn n(&self) -> usize {
        self.eta_body.len()
    }

    /// Length of `q = [x, y, θ, η…]`: `n + 3`.
    pub fn nq(&self) -> usize {
        self.n() + 3
    }

    /// `q = [x, y, θ, η…]` (length [`Self::nq`]) as the tree's full coordinates, one per
    /// body ([`Multibody::bodies`]).
    pub(crate) fn full_coordinates(&self, q: &[f64]) -> Vec<f64> {
        let mut qf = vec![0.0; self.multibody.dof()];
        qf[..3].copy_from_slice(&q[..3]);
        for (k, &i) in self.eta_body.iter().enumerate() {
            qf[i] = q[3 + k];
        }
        qf
    }

    /// The body (full coordinate index) of each coordinate of `η`, in order: the right and
    /// left wheels, then the other joints.
    pub(crate) fn eta_bodies(&self) -> &[usize] {
        &self.eta_body
    }

    /// The joint names of `η`, in order.
    pub fn coordinates(&self) -> &[String] {
        &self.coordinates
    }

    /// The URDF limits of `η`'s joints, in order.
    pub fn limits(&self) -> &[JointLimits] {
        &self.limits
    }

    /// The body frame's link name of each parameter block: the root's rigid group, then
    /// every joint's body in tree order.
    pub fn bodies(&self) -> impl Iterator<Item = &str> {
        self.multibody.bodies[ROOT_BODY..].iter().map(|b| b.link.as_str())
    }

    /// Number of inertial parameters: 10 per body.
    pub fn n_params(&self) -> usize {
        N_BODY_PARAMS * (self.multibody.dof() - ROOT_BODY)
    }

    /// Names of the parameters, `link.m`, `link.mcx`, …, in the order of [`Self::parameters`].
    pub fn parameter_names(&self) -> Vec<String> {
        self.bodies()
            .flat_map(|l| BODY_PARAM_NAMES.iter().map(move |p| format!("{l}.{p}")))
            .collect()
    }

    /// The inertial parameter vector `α`: for each body (order [`Self::bodies`]) its 10
    /// standard parameters (order [`BODY_PARAM_NAMES`]) in its own frame.
    pub fn parameters(&self) -> DVector<f64> {
        DVector::from_iterator(
            self.n_params(),
            self.multibody.bodies[ROOT_BODY..]
                .iter()
                .flat_map(|b| b.inertia.to_params()),
        )
    }

    /// Replaces the inertial parameters by `alpha` (order [`Self::parameters`]).
    ///
    /// # Errors
    /// A length other than [`Self::n_params`] or a non-finite entry.
    pub fn set_parameters(&mut self, alpha: &[f64]) -> Result<(), ModelError> {
        if alpha.len() != self.n_params() {
            return Err(ModelError::InvalidParameter {
                name: "α".to_string(),
                value: alpha.len() as f64,
                allowed: "as many entries as the robot has parameters (10 per body)",
            });
        }
        if let Some(&value) = alpha.iter().find(|a| !a.is_finite()) {
            return Err(ModelError::InvalidParameter {
                name: "α".to_string(),
                value,
                allowed: "finite numbers",
            });
        }
        for (body, p) in self.multibody.bodies[ROOT_BODY..]
            .iter_mut()
            .zip(alpha.chunks_exact(N_BODY_PARAMS))
        {
            let mut block = [0.0; N_BODY_PARAMS];
            block.copy_from_slice(p);
            body.inertia = Inertia::from_params(&block);
        }
        Ok(())
    }

    /// Buffers for evaluating this robot (or any robot with the same tree).
    pub fn workspace(&self) -> UrdfWorkspace {
        let (n, nf) = (self.n(), self.multibody.dof());
        let mut s = DMatrix::zeros(nf, n);
        for (k, &i) in self.eta_body.iter().enumerate() {
            s[(i, k)] = 1.0;
        }
        let zn = DVector::zeros(n);
        UrdfWorkspace {
            mb: MultibodyWorkspace::new(&self.multibody),
            qf: DVector::zeros(nf),
            qdf: DVector::zeros(nf),
            qdrf: DVector::zeros(nf),
            qddrf: DVector::zeros(nf),
            uf: DVector::zeros(nf),
            s,
            sdot: DMatrix::zeros(nf, n),
            chol: DMatrix::zeros(n, n),
            kin_q: vec![0.0; self.nq()],
            kin_set: false,
            kin_shared: false,
            reduced: Reduced {
                d: DMatrix::zeros(n, n),
                h: zn.clone(),
                n: zn.clone(),
            },
            vdot: zn.clone(),
            tau: zn,
            f: DMatrix::zeros(n, n),
            y: DMatrix::zeros(n, self.n_params()),
            yt_w: DVector::zeros(self.n_params()),
        }
    }

    /// `S(q)` (full coordinates × `n`), with `q̇_full = S v`. Body order of the full
    /// coordinates: `x, y, θ`, then the joints in tree order.
    pub fn s_matrix<'w>(&self, ws: &'w mut UrdfWorkspace, q: &[f64]) -> &'w DMatrix<f64> {
        self.set_state(ws, q);
        &ws.s
    }

    /// `q = [x, y, θ, η…]` into the full coordinates, and `S`, `Ṡ`'s shape at `θ`.
    fn set_state(&self, ws: &mut UrdfWorkspace, q: &[f64]) {
        assert_eq!(q.len(), self.nq(), "q must have n + 3 entries");
        let shared = std::mem::take(&mut ws.kin_shared);
        if shared && same_bits(q, &ws.kin_q) {
            // The same function of the same `q` evaluated in another workspace of this robot.
            return;
        }
        ws.qf[0] = q[0];
        ws.qf[1] = q[1];
        ws.qf[2] = q[2];
        for (k, &i) in self.eta_body.iter().enumerate() {
            ws.qf[i] = q[3 + k];
        }
        multibody::kinematics(&self.multibody, &mut ws.mb, ws.qf.as_slice());
        let (sn, cs) = if self.root_is_turn {
            // The root's joint transform is the turn by θ alone: its first row is
            // (cos θ, sin θ, 0), the same bits as `sin_cos` gives (the products by its
            // fixed part's ones and zeros).
            let e = &ws.mb.joint_transform(ROOT_BODY).e;
            (e[(0, 1)], e[(0, 0)])
        } else {
            crate::sin_cos(q[2])
        };
        for (k, col) in self.wheels.base_columns.iter().enumerate() {
            let [vx, vy, w] = *col;
            ws.s[(0, k)] = cs * vx - sn * vy;
            ws.s[(1, k)] = sn * vx + cs * vy;
            ws.s[(2, k)] = w;
            // ∂S/∂θ; multiplied by θ̇ in `set_sdot`.
            ws.sdot[(0, k)] = -sn * vx - cs * vy;
            ws.sdot[(1, k)] = cs * vx - sn * vy;
        }
        ws.kin_q.copy_from_slice(q);
        ws.kin_set = true;
    }

    /// Lets the next evaluation in `to` take the joint transforms and `S` that the last
    /// evaluation in `from` made, if it is at exactly the same `q` (same bits): the plant
    /// evaluated at the pose where the controller has just evaluated its model. Both
    /// workspaces must be of this robot's tree (the inertias may differ: the transforms
    /// and `S` depend on the geometry and `q` only). Copies the transforms only if `to`
    /// does not hold the same `q` already.
    pub(crate) fn share_kinematics(&self, from: &UrdfWorkspace, to: &mut UrdfWorkspace) {
        if !from.kin_set {
            return;
        }
        if !(to.kin_set && same_bits(&from.kin_q, &to.kin_q)) {
            to.mb.copy_transforms(&from.mb);
            for k in 0..2 {
                for b in 0..3 {
                    to.s[(b, k)] = from.s[(b, k)];
                }
                for b in 0..2 {
                    to.sdot[(b, k)] = from.sdot[(b, k)];
                }
            }
            to.kin_q.copy_from_slice(&from.kin_q);
            to.kin_set = true;
        }
        to.kin_shared = true;
    }

    /// `θ̇` at rates `v`.
    fn heading_rate(&self, v: &[f64]) -> f64 {
        self.wheels.base_columns[0][2] * v[0] + self.wheels.base_columns[1][2] * v[1]
    }

    /// `out = S w` (full coordinates).
    fn lift(&self, s: &DMatrix<f64>, w: &[f64], out: &mut DVector<f64>) {
        // On slices (`S` column-major: `S[(b, k)]` at `k · nf + b`).
        let (out, nf, s) = (out.as_mut_slice(), s.nrows(), s.as_slice());
        let w = &w[..self.eta_body.len()];
        for (&i, &wk) in self.eta_body.iter().zip(w) {
            out[i] = wk;
        }
        for b in 0..3 {
            out[b] = s[b] * w[0] + s[nf + b] * w[1];
        }
    }

    /// `out += Ṡ w` (full coordinates; only the base rows), `theta_dot` the heading rate.
    fn add_sdot(&self, sdot: &DMatrix<f64>, theta_dot: f64, w: &[f64], out: &mut DVector<f64>) {
        for b in 0..2 {
            out[b] += theta_dot * (sdot[(b, 0)] * w[0] + sdot[(b, 1)] * w[1]);
        }
    }

    /// `out = Sᵀ x`.
    fn project(&self, s: &DMatrix<f64>, x: &DVector<f64>, out: &mut [f64]) {
        // On slices (`S` column-major: `S[(b, k)]` at `k · nf + b`).
        let (x, nf, s) = (x.as_slice(), s.nrows(), s.as_slice());
        let out = &mut out[..self.eta_body.len()];
        for (o, &i) in out.iter_mut().zip(&self.eta_body) {
            *o = x[i];
        }
        for (k, o) in out.iter_mut().enumerate().take(2) {
            let col = &s[k * nf..k * nf + 3];
            *o += col[0] * x[0] + col[1] * x[1] + col[2] * x[2];
        }
    }

    fn check_rates(&self, v: &[f64]) {
        assert_eq!(v.len(), self.n(), "rates must have n entries");
    }

    /// `D(q)`, `h(q, v) = F v + N` and `N(q)` into `ws.reduced`.
    ///
    /// # Panics
    /// If `q` has not `n + 3` entries or `v` not `n`.
    pub fn dynamics<'w>(&self, ws: &'w mut UrdfWorkspace, q: &[f64], v: &[f64]) -> &'w Reduced {
        self.mass_and_bias(ws, q, v);
        // N = Sᵀ G.
        ws.qddrf.fill(0.0);
        multibody::rnea(
            &self.multibody,
            &mut ws.mb,
            ws.qddrf.as_slice(),
            ws.qddrf.as_slice(),
            ws.qddrf.as_slice(),
            true,
        );
        self.project(&ws.s, &ws.mb.tau, ws.reduced.n.as_mut_slice());
        &ws.reduced
    }

    /// `D(q)` and `h(q, v)` into `ws.reduced` (what the forward dynamics need; `ws.reduced.n`
    /// is left as it was).
    ///
    /// # Panics
    /// If `q` has not `n + 3` entries or `v` not `n`.
    pub fn mass_and_bias<'w>(&self, ws: &'w mut UrdfWorkspace, q: &[f64], v: &[f64]) -> &'w Reduced {
        self.check_rates(v);
        self.set_state(ws, q);
        let mb = &self.multibody;
        // D = Sᵀ M S: the entries of two joints other than the wheels are M's; the wheels'
        // rows and columns add S's base part (no M S formed).
        let n = self.n();
        multibody::crba(mb, &mut ws.mb);
        let nf = mb.dof();
        let mass = ws.mb.mass.as_slice();
        let m = |j: usize, i: usize| mass[i * nf + j];
        let e = &self.eta_body;
        let sw = [
            [ws.s[(0, 0)], ws.s[(1, 0)], ws.s[(2, 0)]],
            [ws.s[(0, 1)], ws.s[(1, 1)], ws.s[(2, 1)]],
        ];
        let d = ws.reduced.d.as_mut_slice();
        for (&il, dl) in e[2..].iter().zip(d[2 * n..].chunks_exact_mut(n)) {
            let ml = &mass[il * nf..(il + 1) * nf];
            for (dk, &ik) in dl[2..].iter_mut().zip(&e[2..]) {
                *dk = ml[ik];
            }
        }
        for (l, &il) in e.iter().enumerate().skip(2) {
            for (w, s) in sw.iter().enumerate() {
                let x = m(e[w], il) + (s[0] * m(0, il) + s[1] * m(1, il) + s[2] * m(2, il));
                d[l * n + w] = x;
                d[w * n + l] = x;
            }
        }
        for (l, sl) in sw.iter().enumerate() {
            // Column l of M S at rows j: M_{j, e_l} + M_{j, 0..3} s_l.
            let ms = |j: usize| m(j, e[l]) + (m(j, 0) * sl[0] + m(j, 1) * sl[1] + m(j, 2) * sl[2]);
            let base = [ms(0), ms(1), ms(2)];
            for (w, s) in sw.iter().enumerate() {
                d[l * n + w] = ms(e[w]) + (s[0] * base[0] + s[1] * base[1] + s[2] * base[2]);
            }
        }
        // h = Sᵀ rnea(S v, S v, Ṡ v).
        self.lift(&ws.s, v, &mut ws.qdf);
        ws.qddrf.fill(0.0);
        self.add_sdot(&ws.sdot, self.heading_rate(v), v, &mut ws.qddrf);
        multibody::rnea(
            mb,
            &mut ws.mb,
            ws.qdf.as_slice(),
            ws.qdf.as_slice(),
            ws.qddrf.as_slice(),
            true,
        );
        self.project(&ws.s, &ws.mb.tau, ws.reduced.h.as_mut_slice());
        &ws.reduced
    }

    /// `v̇ = D⁻¹(τ − h)` into `ws.vdot` (also leaves `D, h` in `ws.reduced`).
    ///
    /// # Errors
    /// [`ModelError::SingularInertia`] if `D` is not numerically positive definite
    /// (squared Cholesky pivots' ratio below [`MIN_PIVOT_RATIO`]).
    pub fn forward_dynamics<'w>(
        &self,
        ws: &'w mut UrdfWorkspace,
        q: &[f64],
        v: &[f64],
        tau: &[f64],
    ) -> Result<&'w DVector<f64>, ModelError> {
        assert_eq!(tau.len(), self.n(), "τ must have n entries");
        self.mass_and_bias(ws, q, v);
        for (x, (t, h)) in ws.vdot.iter_mut().zip(tau.iter().zip(ws.reduced.h.iter())) {
            *x = t - h;
        }
        ws.chol.tr_copy_from(&ws.reduced.d);
        cholesky_solve(&mut ws.chol, &mut ws.vdot)?;
        Ok(&ws.vdot)
    }

    /// `D a + F(q, v) w + N` into `ws.tau`: the model-based part of the PBC and
    /// computed-torque laws (`w = v_r, a = v̇_r`), one modified Newton–Euler pass.
    pub fn inverse_dynamics<'w>(
        &self,
        ws: &'w mut UrdfWorkspace,
        q: &[f64],
        v: &[f64],
        w: &[f64],
        a: &[f64],
    ) -> &'w DVector<f64> {
        self.check_rates(v);
        self.check_rates(w);
        self.check_rates(a);
        self.set_state(ws, q);
        self.lift_reference(ws, v, w, a);
        multibody::rnea(
            &self.multibody,
            &mut ws.mb,
            ws.qdf.as_slice(),
            ws.qdrf.as_slice(),
            ws.qddrf.as_slice(),
            true,
        );
        self.project(&ws.s, &ws.mb.tau, ws.tau.as_mut_slice());
        &ws.tau
    }

    /// `q̇ = S v`, `q̇_r = S w`, `q̈_r = S a + Ṡ w`.
    fn lift_reference(&self, ws: &mut UrdfWorkspace, v: &[f64], w: &[f64], a: &[f64]) {
        self.lift(&ws.s, v, &mut ws.qdf);
        self.lift(&ws.s, w, &mut ws.qdrf);
        self.lift(&ws.s, a, &mut ws.qddrf);
        self.add_sdot(&ws.sdot, self.heading_rate(v), w, &mut ws.qddrf);
    }

    /// `F(q, v)` into `ws.f`, column by column (`F e_j` is one Newton–Euler pass without
    /// gravity): for output and tests; the control laws need only [`Self::inverse_dynamics`].
    pub fn coriolis<'w>(&self, ws: &'w mut UrdfWorkspace, q: &[f64], v: &[f64]) -> &'w DMatrix<f64> {
        self.check_rates(v);
        self.set_state(ws, q);
        let theta_dot = self.heading_rate(v);
        self.lift(&ws.s, v, &mut ws.qdf);
        for j in 0..self.n() {
            // q̇_r = S e_j, q̈_r = Ṡ e_j.
            ws.qdrf.copy_from(&ws.s.column(j));
            ws.qddrf.fill(0.0);
            for b in 0..2 {
                ws.qddrf[b] = theta_dot * ws.sdot[(b, j)];
            }
            multibody::rnea(
                &self.multibody,
                &mut ws.mb,
                ws.qdf.as_slice(),
                ws.qdrf.as_slice(),
                ws.qddrf.as_slice(),
                false,
            );
            self.project(&ws.s, &ws.mb.tau, ws.f.column_mut(j).as_mut_slice());
        }
        &ws.f
    }

    /// The regressor `Y(q, v, v_r, v̇_r)` into `ws.y`, with
    /// `Y α = D v̇_r + F v_r + N` for the parameters `α` of [`Self::parameters`].
    pub fn regressor<'w>(
        &self,
        ws: &'w mut UrdfWorkspace,
        q: &[f64],
        v: &[f64],
        vr: &[f64],
        vr_dot: &[f64],
    ) -> &'w DMatrix<f64> {
        self.check_rates(v);
        self.check_rates(vr);
        self.check_rates(vr_dot);
        self.set_state(ws, q);
        self.lift_reference(ws, v, vr, vr_dot);
        let red = multibody::Reduction {
            row: &self.body_row,
            base: [
                [ws.s[(0, 0)], ws.s[(1, 0)], ws.s[(2, 0)]],
                [ws.s[(0, 1)], ws.s[(1, 1)], ws.s[(2, 1)]],
            ],
        };
        multibody::regressor_reduced(
            &self.multibody,
            &mut ws.mb,
            ws.qdf.as_slice(),
            ws.qdrf.as_slice(),
            ws.qddrf.as_slice(),
            &red,
            &mut ws.y,
        );
        &ws.y
    }

    /// `Yᵀ w` for the [`Self::regressor`] `Y(q, v, v_r, v̇_r)`, into `ws.yt_w`, without
    /// forming `Y`: the entries of the bodies with `adapted[b]` (one flag per parameter
    /// block of [`Self::parameters`], in order; missing flags count as `false`), zero for
    /// the others. The adaptive law's `Yᵀ s` when it adapts a few bodies of many: TIAGo's
    /// payload study adapts one body's 10 parameters of 130.
    ///
    /// `Y = Sᵀ Y_full`, so `Yᵀ w = Y_fullᵀ (S w)`: [`multibody::regressor_transpose_mul`]
    /// at the full rates `S w`.
    #[allow(clippy::too_many_arguments)]
    pub fn regressor_transpose_mul<'w>(
        &self,
        ws: &'w mut UrdfWorkspace,
        q: &[f64],
        v: &[f64],
        vr: &[f64],
        vr_dot: &[f64],
        w: &[f64],
        adapted: &[bool],
    ) -> &'w DVector<f64> {
        self.set_adaptive_state(ws, q, v, vr, vr_dot, w);
        multibody::regressor_transpose_mul(
            &self.multibody,
            &mut ws.mb,
            ws.qdf.as_slice(),
            ws.qdrf.as_slice(),
            ws.qddrf.as_slice(),
            ws.uf.as_slice(),
            adapted,
            ws.yt_w.as_mut_slice(),
        );
        &ws.yt_w
    }

    /// [`Self::inverse_dynamics`] `D a + F(q, v) w + N` into `ws.tau` and
    /// [`Self::regressor_transpose_mul`] `Yᵀ u` (for `Y(q, v, w, a)`, adapted bodies only)
    /// into `ws.yt_w`, from one joint-transform evaluation and one forward pass: the
    /// adaptive law's `Y α̂` and `Yᵀ s` with this robot's parameters as the estimate `α̂`.
    #[allow(clippy::too_many_arguments)]
    pub fn inverse_dynamics_and_regressor_transpose_mul(
        &self,
        ws: &mut UrdfWorkspace,
        q: &[f64],
        v: &[f64],
        w: &[f64],
        a: &[f64],
        u: &[f64],
        adapted: &[bool],
    ) {
        self.set_adaptive_state(ws, q, v, w, a, u);
        multibody::rnea_and_regressor_transpose_mul(
            &self.multibody,
            &mut ws.mb,
            ws.qdf.as_slice(),
            ws.qdrf.as_slice(),
            ws.qddrf.as_slice(),
            ws.uf.as_slice(),
            adapted,
            ws.yt_w.as_mut_slice(),
        );
        self.project(&ws.s, &ws.mb.tau, ws.tau.as_mut_slice());
    }

    /// The joint transforms at `q` and the full-coordinate rates of the adaptive products:
    /// `q̇ = S v`, `q̇_r = S w`, `q̈_r = S a + Ṡ w` and `S u` (into `ws.uf`).
    fn set_adaptive_state(&self, ws: &mut UrdfWorkspace, q: &[f64], v: &[f64], w: &[f64], a: &[f64], u: &[f64]) {
        for rates in [v, w, a, u] {
            self.check_rates(rates);
        }
        self.set_state(ws, q);
        self.lift_reference(ws, v, w, a);
        self.lift(&ws.s, u, &mut ws.uf);
    }

    /// Sets the 10 inertial parameters of parameter block `block` (order of
    /// [`Self::parameters`]) without checks: for a workspace's copy of the robot that
    /// follows an estimate, validated where it was made.
    pub(crate) fn set_block_unchecked(&mut self, block: usize, p: &[f64; N_BODY_PARAMS]) {
        self.multibody.bodies[ROOT_BODY + block].inertia = Inertia::from_params(p);
    }

    /// Kinetic energy `½ vᵀ D v`.
    pub fn kinetic_energy(&self, ws: &mut UrdfWorkspace, q: &[f64], v: &[f64]) -> f64 {
        let d = &self.dynamics(ws, q, v).d;
        let mut t = 0.0;
        for i in 0..v.len() {
            for j in 0..v.len() {
                t += v[i] * d[(i, j)] * v[j];
            }
        }
        0.5 * t
    }

    /// Potential energy `Σ m g z_c` (zero at the root frame's height).
    pub fn potential_energy(&self, ws: &mut UrdfWorkspace, q: &[f64]) -> f64 {
        self.set_state(ws, q);
        multibody::potential_energy(&self.multibody, &mut ws.mb)
    }
}

/// `a` and `b` have the same entries, bit for bit.
fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

/// Solves `A x = b` in place, `at` holding `Aᵀ` (so that row `i` of `A` is contiguous in
/// its column-major storage) and overwritten by the transposed Cholesky factor, `b` by `x`;
/// refuses a matrix whose squared pivots' ratio is below [`MIN_PIVOT_RATIO`]. Reads the
/// lower triangle of `A` only.
fn cholesky_solve(at: &mut DMatrix<f64>, b: &mut DVector<f64>) -> Result<(), ModelError> {
    let n = at.nrows();
    // l[i * n + k] = L(i, k): row-major.
    let l = at.as_mut_slice();
    let (mut lo, mut hi) = (f64::INFINITY, 0.0_f64);
    for j in 0..n {
        let (head, tail) = l.split_at_mut((j + 1) * n);
        let row_j = &mut head[j * n..];
        let mut d = row_j[j];
        for x in &row_j[..j] {
            d -= x * x;
        }
        if !(d > 0.0 && d.is_finite()) {
            return Err(ModelError::SingularInertia { rcond: 0.0 });
        }
        lo = lo.min(d);
        hi = hi.max(d);
        let p = d.sqrt();
        row_j[j] = p;
        let row_j = &head[j * n..j * n + j];
        for row_i in tail.chunks_exact_mut(n) {
            let mut x = row_i[j];
            for (a, c) in row_i[..j].iter().zip(row_j) {
                x -= a * c;
            }
            row_i[j] = x / p;
        }
    }
    let rcond = lo / hi;
    if rcond.is_nan() || rcond < MIN_PIVOT_RATIO {
        return Err(ModelError::SingularInertia { rcond });
    }
    let b = b.as_mut_slice();
    for (i, row_i) in l.chunks_exact(n).enumerate() {
        let mut x = b[i];
        for (a, y) in row_i[..i].iter().zip(&b[..i]) {
            x -= a * y;
        }
        b[i] = x / row_i[i];
    }
    for i in (0..n).rev() {
        let mut x = b[i];
        for k in i + 1..n {
            x -= l[k * n + i] * b[k];
        }
        b[i] = x / l[i * n + i];
    }
    Ok(())
}
