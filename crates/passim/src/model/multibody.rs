//! Recursive dynamics of a [`Multibody`] in its full coordinates `q` (planar root and
//! joints): the composite-rigid-body algorithm for `M(q)` (Featherstone 2008, Table 6.2),
//! and the Niemeyer–Slotine (1991) modified recursive Newton–Euler algorithm for
//! `M(q) q̈_r + C(q, q̇) q̇_r + G(q)` (Featherstone's RNEA, Table 5.1, with the body force
//! `I a_r + B(I, v) v_r` of [`Inertia::coriolis`](super::spatial::Inertia::coriolis)), and the same recursion linear in the
//! 10 inertial parameters of each body (the regressor; Atkeson, An & Hollerbach 1986).
//!
//! Every function works in a [`MultibodyWorkspace`] made once per tree and allocates
//! nothing.

use nalgebra::{DMatrix, DVector};

use super::spatial::{body_regressor, body_regressor_parts, Force, Motion, SymInertia, Transform, Vec3, N_BODY_PARAMS};
use super::tree::{Multibody, ROOT_BODY};

/// Buffers of the recursions, sized for one tree.
#[derive(Clone, Debug)]
pub struct MultibodyWorkspace {
    x: Vec<Transform>,
    v: Vec<Motion>,
    vr: Vec<Motion>,
    a: Vec<Motion>,
    f: Vec<Force>,
    ic: Vec<SymInertia>,
    world: Vec<Transform>,
    rel: Vec<Transform>,
    axes: Vec<Motion>,
    u: Vec<Motion>,
    /// `M(q)` after [`crba`], symmetric, full coordinates.
    pub mass: DMatrix<f64>,
    /// Result of [`rnea`], full coordinates.
    pub tau: DVector<f64>,
    /// Result of [`regressor`]: `n × 10 (n_bodies − 2)`, the root's rigid group first.
    pub regressor: DMatrix<f64>,
}

impl MultibodyWorkspace {
    /// Buffers for `mb`.
    pub fn new(mb: &Multibody) -> Self {
        let n = mb.dof();
        Self {
            x: vec![Transform::identity(); n],
            v: vec![Motion::ZERO; n],
            vr: vec![Motion::ZERO; n],
            a: vec![Motion::ZERO; n],
            f: vec![Force::ZERO; n],
            ic: vec![SymInertia::ZERO; n],
            world: vec![Transform::identity(); n],
            rel: vec![Transform::identity(); n],
            axes: vec![Motion::ZERO; n],
            u: vec![Motion::ZERO; n],
            mass: DMatrix::zeros(n, n),
            tau: DVector::zeros(n),
            regressor: DMatrix::zeros(n, N_BODY_PARAMS * (n - ROOT_BODY)),
        }
    }
}

impl MultibodyWorkspace {
    /// The joint transforms of [`kinematics`] as `from` holds them (a workspace of the same tree).
    pub(crate) fn copy_transforms(&mut self, from: &MultibodyWorkspace) {
        self.x.copy_from_slice(&from.x);
    }

    /// Body `i`'s joint transform of the last [`kinematics`].
    pub(crate) fn joint_transform(&self, i: usize) -> &Transform {
        &self.x[i]
    }
}

/// The joint transforms at `q` (full coordinates): must precede [`crba`], [`rnea`],
/// [`regressor`].
pub fn kinematics(mb: &Multibody, ws: &mut MultibodyWorkspace, q: &[f64]) {
    for (i, body) in mb.bodies.iter().enumerate() {
        ws.x[i] = body.transform(q[i]);
    }
}

/// `M(q)` into `ws.mass` by the composite-rigid-body algorithm (Featherstone Table 6.2).
///
/// The composite inertias are summed down the tree in body coordinates as
/// [`SymInertia`] (the symmetric rotational part as six entries); the diagonal entry of
/// body `i` is `S_iᵀ I_i^c S_i` there. The rest of column `i` is not walked up the ancestors
/// one transform at a time: the body force `I_i^c S_i` is moved once into the root body's
/// frame, where every joint axis is expressed too (as for [`regressor`]), and each ancestor `j`
/// then costs the power `S_jᵀ f` (6 products). The massless carriages of the planar root
/// (bodies `x`, `y`) carry the root's composite inertia, so their columns are that inertia
/// times their axes in root coordinates.
pub fn crba(mb: &Multibody, ws: &mut MultibodyWorkspace) {
    let n = mb.dof();
    debug_assert!(mb.bodies[..ROOT_BODY].iter().all(|b| b.inertia.is_zero()));
    root_frames(mb, ws);
    for (ic, body) in ws.ic.iter_mut().zip(&mb.bodies).skip(ROOT_BODY) {
        *ic = SymInertia::from(&body.inertia);
    }
    for i in (ROOT_BODY + 1..n).rev() {
        let p = mb.bodies[i].parent.unwrap_or(ROOT_BODY);
        let moved = ws.ic[i].to_parent(&ws.x[i]);
        ws.ic[p] += moved;
    }
    let mass = ws.mass.as_mut_slice();
    for i in 0..n {
        let body = &mb.bodies[i];
        // The body force of column i in root coordinates, and the diagonal entry.
        let f = if i < ROOT_BODY {
            let f = ws.ic[ROOT_BODY].mul_motion(&ws.axes[i]);
            mass[i * n + i] = ws.axes[i].dot(&f);
            f
        } else {
            let f = if body.about_z() {
                ws.ic[i].mul_ez()
            } else {
                ws.ic[i].mul_motion(&body.motion_subspace())
            };
            mass[i * n + i] = body.subspace_dot(&f);
            if i == ROOT_BODY {
                f
            } else {
                ws.rel[i].inv_apply_force(&f)
            }
        };
        let mut j = body.parent;
        while let Some(b) = j {
            let hij = ws.axes[b].dot(&f);
            mass[b * n + i] = hij;
            mass[i * n + b] = hij;
            j = mb.bodies[b].parent;
        }
    }
}

/// `ws.rel[i]` (root coordinates → body `i`'s, for `i ≥ ROOT_BODY`) and `ws.axes[i]`, joint
/// `i`'s axis in root coordinates (every `i`). Needs [`kinematics`] at `q`.
fn root_frames(mb: &Multibody, ws: &mut MultibodyWorkspace) {
    ws.rel[ROOT_BODY] = Transform::identity();
    ws.axes[ROOT_BODY] = mb.bodies[ROOT_BODY].motion_subspace();
    for i in ROOT_BODY + 1..mb.dof() {
        let body = &mb.bodies[i];
        let p = body.parent.unwrap_or(ROOT_BODY);
        // A child of the root: the composition with the identity is the joint transform.
        ws.rel[i] = if p == ROOT_BODY {
            ws.x[i]
        } else {
            ws.x[i].compose(&ws.rel[p])
        };
        ws.axes[i] = body.subspace_from(&ws.rel[i]);
    }
    for j in 0..ROOT_BODY {
        // The carriages are the root's chain of ancestors j → j + 1 → … → root.
        let mut m = mb.bodies[j].motion_subspace();
        for k in j + 1..=ROOT_BODY {
            m = ws.x[k].apply_motion(&m);
        }
        ws.axes[j] = m;
    }
}

/// The velocities `v = J q̇`, `v_r = J q̇_r` and accelerations `a_r = J q̈_r + J̇ q̇_r`
/// (plus `−a_g` if `gravity`) of every body, in body coordinates.
fn forward_pass(mb: &Multibody, ws: &mut MultibodyWorkspace, qd: &[f64], qd_r: &[f64], qdd_r: &[f64], gravity: bool) {
    debug_assert!(is_planar_root(mb));
    let g = if gravity { mb.gravity } else { 0.0 };
    // The carriages x, y: identity fixed parts and axes e_x, e_y, so their motions are the
    // base rates along the world axes (what the general step gives, exactly: the products
    // by the identity's ones and zeros).
    let zero = Vec3::zeros();
    let carriage = |lin: Vec3| Motion::new(zero, lin);
    ws.v[0] = carriage(Vec3::new(qd[0], 0.0, 0.0));
    ws.vr[0] = carriage(Vec3::new(qd_r[0], 0.0, 0.0));
    ws.a[0] = carriage(Vec3::new(qdd_r[0], 0.0, g));
    ws.v[1] = carriage(Vec3::new(qd[0], qd[1], 0.0));
    ws.vr[1] = carriage(Vec3::new(qd_r[0], qd_r[1], 0.0));
    ws.a[1] = carriage(Vec3::new(qdd_r[0], qdd_r[1], g));
    // With q̇_r = q̇ (the bias h) v_r is v: one transform fewer per body, the same bits.
    let same = std::ptr::eq(qd, qd_r);
    for (i, body) in mb.bodies.iter().enumerate().skip(ROOT_BODY) {
        let x = &ws.x[i];
        let p = body.parent.unwrap_or(ROOT_BODY - 1);
        let v = body.add_subspace(&x.apply_motion(&ws.v[p]), qd[i]);
        ws.v[i] = v;
        ws.vr[i] = if same {
            v
        } else {
            body.add_subspace(&x.apply_motion(&ws.vr[p]), qd_r[i])
        };
        ws.a[i] = body.add_subspace(&x.apply_motion(&ws.a[p]), qdd_r[i]) + body.cross_subspace(&v, qd_r[i]);
    }
}

/// The planar root of [`Multibody::planar_root`]: carriages along `e_x` then `e_y` with identity
/// fixed parts, then the root body turning about its `z` axis.
fn is_planar_root(mb: &Multibody) -> bool {
    use super::tree::JointKind;
    let b = &mb.bodies;
    let carriage = |i: usize, axis: Vec3| {
        b[i].kind == JointKind::Prismatic && b[i].axis == axis && b[i].x_tree == Transform::identity()
    };
    b.len() > ROOT_BODY
        && carriage(0, Vec3::x())
        && carriage(1, Vec3::y())
        && b[0].parent.is_none()
        && b[1].parent == Some(0)
        && b[ROOT_BODY].parent == Some(1)
        && b[..ROOT_BODY].iter().all(|b| b.inertia.is_zero())
}

/// `M(q) q̈_r + C(q, q̇) q̇_r (+ G(q) if gravity)` into `ws.tau`, with the `C` for which
/// `Ṁ − 2C` is skew-symmetric (the Christoffel one). With `q̇_r = q̇` it is Featherstone's
/// RNEA. Needs [`kinematics`] at `q`.
pub fn rnea(mb: &Multibody, ws: &mut MultibodyWorkspace, qd: &[f64], qd_r: &[f64], qdd_r: &[f64], gravity: bool) {
    forward_pass(mb, ws, qd, qd_r, qdd_r, gravity);
    // With q̇_r = q̇ (the bias h), B(I, v) v = v ×* I v: one inertia product instead of three.
    backward_pass(mb, ws, std::ptr::eq(qd, qd_r));
}

/// [`rnea`] (with gravity) into `ws.tau` and [`regressor_transpose_mul`] into `out`, at
/// the same arguments, sharing one forward pass: the adaptive law's `Y α̂` and `Yᵀ s`
/// when the tree carries the estimate `α̂`. Needs [`kinematics`] at `q`.
#[allow(clippy::too_many_arguments)]
pub fn rnea_and_regressor_transpose_mul(
    mb: &Multibody,
    ws: &mut MultibodyWorkspace,
    qd: &[f64],
    qd_r: &[f64],
    qdd_r: &[f64],
    u: &[f64],
    adapted: &[bool],
    out: &mut [f64],
) {
    forward_pass(mb, ws, qd, qd_r, qdd_r, true);
    backward_pass(mb, ws, std::ptr::eq(qd, qd_r));
    power_columns(mb, ws, u, adapted, out);
}

/// The body forces of the forward pass's motions and their sum down the tree into
/// `ws.tau`; `same`: `q̇_r` is `q̇`.
fn backward_pass(mb: &Multibody, ws: &mut MultibodyWorkspace, same: bool) {
    for (i, body) in mb.bodies.iter().enumerate().skip(ROOT_BODY) {
        if body.inertia.is_zero() {
            // A massless body: every product is zero.
            ws.f[i] = Force::ZERO;
            continue;
        }
        let coriolis = if same {
            ws.v[i].cross_force(&body.inertia.mul_motion(&ws.v[i]))
        } else {
            body.inertia.coriolis(&ws.v[i], &ws.vr[i])
        };
        ws.f[i] = body.inertia.mul_motion(&ws.a[i]) + coriolis;
    }
    for i in (ROOT_BODY + 1..mb.dof()).rev() {
        let body = &mb.bodies[i];
        ws.tau[i] = body.subspace_dot(&ws.f[i]);
        let p = body.parent.unwrap_or(ROOT_BODY);
        let fp = ws.x[i].inv_apply_force(&ws.f[i]);
        ws.f[p] += fp;
    }
    // The root and the massless carriages (zero body forces): the root's force carried
    // through the identity fixed parts, whose products leave its linear part unchanged.
    let root = &mb.bodies[ROOT_BODY];
    ws.tau[ROOT_BODY] = root.subspace_dot(&ws.f[ROOT_BODY]);
    let lin = ws.x[ROOT_BODY].e.tr_mul(&ws.f[ROOT_BODY].lin);
    ws.tau[1] = lin.y;
    ws.tau[0] = lin.x;
}

/// The regressor of [`rnea`] (with gravity) into `ws.regressor`: column
/// `10 (b − 2) + k` is the generalized force of body `b`'s parameter `k` (order
/// [`super::spatial::BODY_PARAM_NAMES`]) alone. Needs [`kinematics`] at `q`.
///
/// Each body's 10 force columns are moved once into the root body's frame, where every
/// joint axis is expressed too, so that each ancestor costs 10 dot products and not 10
/// transforms (and positions stay of the robot's size whatever the base pose).
pub fn regressor(mb: &Multibody, ws: &mut MultibodyWorkspace, qd: &[f64], qd_r: &[f64], qdd_r: &[f64]) {
    forward_pass(mb, ws, qd, qd_r, qdd_r, true);
    ws.regressor.as_mut_slice().fill(0.0);
    // rel[i]: root coordinates → body i coordinates; axes[j]: joint j's axis in root coordinates.
    root_frames(mb, ws);
    let mut cols = [Force::ZERO; N_BODY_PARAMS];
    let nf = mb.dof();
    // Column-major: body i's block is 10 contiguous columns of nf entries.
    for (i, block) in (ROOT_BODY..nf).zip(ws.regressor.as_mut_slice().chunks_exact_mut(N_BODY_PARAMS * nf)) {
        body_regressor(&ws.a[i], &ws.v[i], &ws.vr[i], &mut cols);
        for c in cols.iter_mut() {
            *c = ws.rel[i].inv_apply_force(c);
        }
        let mut j = Some(i);
        while let Some(b) = j {
            let (w, l) = (ws.axes[b].ang, ws.axes[b].lin);
            for (column, c) in block.chunks_exact_mut(nf).zip(&cols) {
                // The power axis · c, written out.
                column[b] =
                    w.x * c.ang.x + w.y * c.ang.y + w.z * c.ang.z + (l.x * c.lin.x + l.y * c.lin.y + l.z * c.lin.z);
            }
            j = mb.bodies[b].parent;
        }
    }
}

/// A reduction of the full coordinates `q̇ = S v` of the kind of a differential drive: column
/// `k` of `S` is the unit vector of body `body[k]` (one body per reduced coordinate, none of
/// the planar root's three), plus, for the first two columns (the wheels), `base[k]` on the
/// planar root's rows `x`, `y`, `θ`. `row[i]` is the reduced coordinate of body `i`
/// (`usize::MAX` for the planar root's bodies).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Reduction<'a> {
    pub row: &'a [usize],
    pub base: [[f64; 3]; 2],
}

/// The reduced regressor `Sᵀ Y` of [`regressor`] into `y` (`n × 10 (n_bodies − 2)`, `n` the
/// reduced coordinates of `red`), without forming `Y`. Needs [`kinematics`] at `q`.
///
/// Each body's regressor columns are moved once into the root body's frame as in
/// [`regressor`], the mass's column a force alone and the rotational inertia's six a moment
/// alone ([`body_regressor_parts`]: 4 force transforms and 6 rotations instead of 10 force
/// transforms, and 3 products instead of 6 per moment and ancestor). The planar root's three
/// rows enter the wheels' rows only, as `S`'s base part: the power of the root-frame motion
/// `u_k = Σ_j base[k][j] axis_j` of wheel `k`'s unit rate, one dot product instead of three.
pub(crate) fn regressor_reduced(
    mb: &Multibody,
    ws: &mut MultibodyWorkspace,
    qd: &[f64],
    qd_r: &[f64],
    qdd_r: &[f64],
    red: &Reduction,
    y: &mut DMatrix<f64>,
) {
    forward_pass(mb, ws, qd, qd_r, qdd_r, true);
    root_frames(mb, ws);
    let axes = &ws.axes;
    let wheel = |s: &[f64; 3]| axes[0].scale(s[0]) + axes[1].scale(s[1]) + axes[2].scale(s[2]);
    let u = [wheel(&red.base[0]), wheel(&red.base[1])];
    let n = y.nrows();
    for (i, block) in (ROOT_BODY..mb.dof()).zip(y.as_mut_slice().chunks_exact_mut(N_BODY_PARAMS * n)) {
        let p = body_regressor_parts(&ws.a[i], &ws.v[i], &ws.vr[i]);
        let cols = RootColumns::new(&p, &ws.rel[i]);
        block.fill(0.0);
        for (k, uk) in u.iter().enumerate() {
            cols.put(block, n, k, uk, false);
        }
        let mut j = Some(i);
        while let Some(b) = j.filter(|&b| b > ROOT_BODY) {
            let r = red.row[b];
            cols.put(block, n, r, &axes[b], r < 2);
            j = mb.bodies[b].parent;
        }
    }
}

/// A [`BodyRegressor`](super::spatial::BodyRegressor) moved into the root body's frame.
struct RootColumns {
    mass_ang: Vec3,
    mass_lin: Vec3,
    first: [Force; 3],
    rot: [Vec3; 6],
}

impl RootColumns {
    /// The columns `p` (body coordinates) in the coordinates that `x` maps to the body's.
    #[inline(always)]
    fn new(p: &super::spatial::BodyRegressor, x: &Transform) -> Self {
        let mass_lin = x.e.tr_mul(&p.mass);
        let f = &p.first_moment;
        let r = &p.rotational;
        Self {
            mass_ang: x.r.cross(&mass_lin),
            mass_lin,
            first: [
                x.inv_apply_force(&f[0]),
                x.inv_apply_force(&f[1]),
                x.inv_apply_force(&f[2]),
            ],
            rot: [
                x.e.tr_mul(&r[0]),
                x.e.tr_mul(&r[1]),
                x.e.tr_mul(&r[2]),
                x.e.tr_mul(&r[3]),
                x.e.tr_mul(&r[4]),
                x.e.tr_mul(&r[5]),
            ],
        }
    }

    /// The powers of the motion `m` with the 10 columns into row `r` of `block` (10 columns
    /// of `n` entries), added to what is there if `add`.
    #[inline(always)]
    fn put(&self, block: &mut [f64], n: usize, r: usize, m: &Motion, add: bool) {
        let (w, l) = (&m.ang, &m.lin);
        let mut vals = [0.0; N_BODY_PARAMS];
        let (ma, ml) = (&self.mass_ang, &self.mass_lin);
        vals[0] = w.x * ma.x + w.y * ma.y + w.z * ma.z + (l.x * ml.x + l.y * ml.y + l.z * ml.z);
        for (v, c) in vals[1..4].iter_mut().zip(&self.first) {
            *v = w.x * c.ang.x + w.y * c.ang.y + w.z * c.ang.z + (l.x * c.lin.x + l.y * c.lin.y + l.z * c.lin.z);
        }
        for (v, c) in vals[4..].iter_mut().zip(&self.rot) {
            *v = w.x * c.x + w.y * c.y + w.z * c.z;
        }
        for (column, v) in block.chunks_exact_mut(n).zip(vals) {
            if add {
                column[r] += v;
            } else {
                column[r] = v;
            }
        }
    }
}

/// `out = Yᵀ u` for the [`regressor`] `Y` at the same arguments, without forming `Y`, for
/// the bodies `i ≥ ROOT_BODY` with `adapted[i − ROOT_BODY]` (their 10 entries at
/// `10 (i − ROOT_BODY)`); the other bodies' entries are set to zero. Needs [`kinematics`]
/// at `q`.
///
/// Column `k` of body `i` is the generalized force of the body force `f_k` (the `k`-th
/// column of the body regressor) applied to body `i`, so its product with `u` is the power
/// `u_iᵀ f_k`, where `u_i = J_i u` is body `i`'s spatial velocity at joint rates `u`: one
/// forward pass for every `u_i`, then 10 dot products per adapted body (the scalar product
/// of a motion and a force is a power; Featherstone 2008, ch. 2), against a pass over every
/// ancestor for every column of `Y`.
#[allow(clippy::too_many_arguments)]
pub fn regressor_transpose_mul(
    mb: &Multibody,
    ws: &mut MultibodyWorkspace,
    qd: &[f64],
    qd_r: &[f64],
    qdd_r: &[f64],
    u: &[f64],
    adapted: &[bool],
    out: &mut [f64],
) {
    forward_pass(mb, ws, qd, qd_r, qdd_r, true);
    power_columns(mb, ws, u, adapted, out);
}

/// The body velocities `u_i = J_i u` and, for the adapted bodies, the powers `u_iᵀ f_k` of
/// their body-regressor columns at the forward pass's motions (see
/// [`regressor_transpose_mul`]).
fn power_columns(mb: &Multibody, ws: &mut MultibodyWorkspace, u: &[f64], adapted: &[bool], out: &mut [f64]) {
    for (i, body) in mb.bodies.iter().enumerate() {
        let up = match body.parent {
            Some(p) => ws.x[i].apply_motion(&ws.u[p]),
            None => Motion::ZERO,
        };
        ws.u[i] = body.add_subspace(&up, u[i]);
    }
    let mut cols = [Force::ZERO; N_BODY_PARAMS];
    for i in ROOT_BODY..mb.dof() {
        let block = &mut out[N_BODY_PARAMS * (i - ROOT_BODY)..N_BODY_PARAMS * (i - ROOT_BODY + 1)];
        if adapted.get(i - ROOT_BODY).copied().unwrap_or(false) {
            body_regressor(&ws.a[i], &ws.v[i], &ws.vr[i], &mut cols);
            for (o, c) in block.iter_mut().zip(&cols) {
                *o = ws.u[i].dot(c);
            }
        } else {
            block.fill(0.0);
        }
    }
}

/// Potential energy `Σ m g z_c` of the bodies at the joint transforms of [`kinematics`],
/// with the world's `z = 0` as zero.
pub fn potential_energy(mb: &Multibody, ws: &mut MultibodyWorkspace) -> f64 {
    let mut v = 0.0;
    let world = &mut ws.world;
    for (i, body) in mb.bodies.iter().enumerate() {
        world[i] = match body.parent {
            Some(p) => ws.x[i].compose(&world[p]),
            None => ws.x[i],
        };
        // Height of the centre of mass times the mass: z-component of the first moment in
        // world coordinates, plus m times the body origin's height.
        let h_world = world[i].e.tr_mul(&body.inertia.h);
        v += mb.gravity * (h_world.z + body.inertia.m * world[i].r.z);
    }
    v
}
