//! The paper's two closed-form models (`paper`, `rigid`): the rows of the kinetic energy,
//! `M`, `C`, `G`, `S`, the reduced dynamics `D`, `F`, `N` and the regressor `Y`.
//!
//! Both kinetic energies are sums of squares of *rows*: `T = ½ Σ_b w_b (j_b(q) q̇)²`,
//! where each weight `w_b` is one entry of `α` (a mass for a translational row, an
//! inertia for a rotational one) and `j_b` a 1×5 Jacobian row. So
//! `M(q) = Σ_k α_k M_k(q)` with `M_k = Σ_{b∈k} j_bᵀ j_b`, and every derivative of `M`
//! follows from the closed-form derivatives of the rows. The rows are a handful of
//! trigonometric expressions written out by hand: this is cheaper than automatic
//! differentiation of the energies and keeps every term visible and greppable next to
//! the equations it comes from. Linearity in `α` gives the regressor for free: its
//! column `k` is the reduced dynamics of `M_k, G_k` alone.

use nalgebra::{RowSVector, SMatrix, SVector};
use serde::{Deserialize, Serialize};

use super::generated;
use crate::model::params::{Alpha, Geometry, N_ALPHA};
use crate::ModelError;

/// A 5-vector in generalized coordinates `q = [x, y, θ, θ1, θ2]`.
pub type Vector5 = SVector<f64, 5>;
/// A 4-vector in reduced coordinates `η = [θr, θl, θ1, θ2]` (or torques `τ`).
pub type Vector4 = SVector<f64, 4>;
/// 5×5 matrix (full dynamics).
pub type Matrix5 = SMatrix<f64, 5, 5>;
/// 4×4 matrix (reduced dynamics).
pub type Matrix4 = SMatrix<f64, 4, 4>;
/// 5×4 matrix (`S`, `Ṡ`, `B`).
pub type Matrix5x4 = SMatrix<f64, 5, 4>;
/// The regressor `Y` (4×7), `Y α = D v̇_r + F v_r + N`.
pub type Regressor = SMatrix<f64, 4, N_ALPHA>;

/// Below this ratio of smallest to largest squared Cholesky pivot, `D` is reported
/// singular: the forward dynamics would amplify rounding by more than 1e12.
pub const MIN_PIVOT_RATIO: f64 = 1e-12;

/// Sines and cosines of the arm angles, computed once per state and shared by the plant
/// and the controller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmTrig {
    /// `sin θ1`.
    pub s1: f64,
    /// `cos θ1`.
    pub c1: f64,
    /// `sin θ2`.
    pub s2: f64,
    /// `cos θ2`.
    pub c2: f64,
}

impl ArmTrig {
    /// The trigonometry of `θ1, θ2`.
    #[inline]
    pub fn new(theta1: f64, theta2: f64) -> Self {
        let (s1, c1) = crate::sin_cos(theta1);
        let (s2, c2) = crate::sin_cos(theta2);
        Self { s1, c1, s2, c2 }
    }

    /// The trigonometry of the arm angles of `q`.
    #[inline]
    pub fn of(q: &Vector5) -> Self {
        Self::new(q[3], q[4])
    }
}

/// Which model of the robot.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ModelKind {
    /// The paper's energies, eqs. (10)–(11), as written (inconsistencies kept).
    Paper,
    /// The same robot as consistent rigid bodies (`docs/model.md` §3).
    Rigid,
}

impl ModelKind {
    /// Parses `paper` or `rigid`.
    pub fn parse(name: &str) -> Result<Self, ModelError> {
        match name {
            "paper" => Ok(Self::Paper),
            "rigid" => Ok(Self::Rigid),
            _ => Err(ModelError::UnknownModel { name: name.to_string() }),
        }
    }

    /// The model's name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Paper => "paper",
            Self::Rigid => "rigid",
        }
    }

    /// How many entries of `α` the model uses (`I_2a` only in `rigid`).
    pub fn n_alpha(self) -> usize {
        match self {
            Self::Paper => 6,
            Self::Rigid => 7,
        }
    }
}

/// The full (5-coordinate) dynamics `M q̈ + C q̇ + G = B τ + Aᵀ λ` (paper eq. 13).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FullDynamics {
    /// Inertia matrix `M(q)`.
    pub m: Matrix5,
    /// Coriolis/centrifugal matrix `C(q, q̇)`, Christoffel form.
    pub c: Matrix5,
    /// Gravity vector `G(q)`.
    pub g: Vector5,
}

/// The reduced dynamics `D v̇ + F v + N = τ + τ_dist` (paper eq. 16).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReducedDynamics {
    /// `D = SᵀMS`, symmetric positive definite.
    pub d: Matrix4,
    /// `F = Sᵀ(MṠ + CS)`; `Ḋ − 2F` is skew-symmetric.
    pub f: Matrix4,
    /// `N = SᵀG`.
    pub n: Vector4,
}

/// Per-parameter pieces of the dynamics: `M = Σ α_k m[k]`, `∂M/∂q_{2+i} = Σ α_k dm[k][i]`,
/// `G = Σ α_k g[k]`. Only `θ, θ1, θ2` (indices 2, 3, 4) appear in `M`.
#[derive(Clone, Copy, Debug)]
struct Basis {
    m: [Matrix5; N_ALPHA],
    dm: [[Matrix5; 3]; N_ALPHA],
    g: [Vector5; N_ALPHA],
}

type Row = RowSVector<f64, 5>;

impl Basis {
    fn zero() -> Self {
        Self {
            m: [Matrix5::zeros(); N_ALPHA],
            dm: [[Matrix5::zeros(); 3]; N_ALPHA],
            g: [Vector5::zeros(); N_ALPHA],
        }
    }

    /// Adds the row `j` with derivatives `dj[i] = ∂j/∂q_{2+i}` to parameter `k`.
    fn add(&mut self, k: usize, j: Row, dj: [Row; 3]) {
        self.m[k] += j.transpose() * j;
        for (dm, dji) in self.dm[k].iter_mut().zip(dj.iter()) {
            let cross = dji.transpose() * j;
            *dm += cross + cross.transpose();
        }
    }

    /// Adds a row that does not depend on `q`.
    fn add_const(&mut self, k: usize, j: Row) {
        self.m[k] += j.transpose() * j;
    }
}

const ZERO: Row = Row::new(0.0, 0.0, 0.0, 0.0, 0.0);
const EX: Row = Row::new(1.0, 0.0, 0.0, 0.0, 0.0);
const EY: Row = Row::new(0.0, 1.0, 0.0, 0.0, 0.0);
const ETH: Row = Row::new(0.0, 0.0, 1.0, 0.0, 0.0);
const ETH1: Row = Row::new(0.0, 0.0, 0.0, 1.0, 0.0);
const ETH2: Row = Row::new(0.0, 0.0, 0.0, 0.0, 1.0);

// Indices into α.
const M_P: usize = 0;
const M_1: usize = 1;
const M_2: usize = 2;
const I_P: usize = 3;
const I_1: usize = 4;
const I_2: usize = 5;
const I_2A: usize = 6;

/// The divisions by the geometry that the dynamics make at every call, made once: the
/// same operations as at the call (`1 / d` by `f64::recip`, `d⁻²` by `powi(-2)`,
/// `r / (2d)`), so the same bits.
#[derive(Clone, Copy, Debug)]
pub(crate) struct GeometryInverses {
    /// The `r` and `d` these are of.
    r: f64,
    d: f64,
    /// `1 / d`.
    pub(crate) inv_d: f64,
    /// `d⁻²`.
    pub(crate) inv_d2: f64,
    /// `r / (2d)`, the heading's gain on the wheel-angle difference.
    pub(crate) heading_gain: f64,
}

impl GeometryInverses {
    pub(crate) fn new(geometry: &Geometry) -> Self {
        let Geometry { r, d, .. } = *geometry;
        Self {
            r,
            d,
            inv_d: d.recip(),
            inv_d2: d.powi(-2),
            heading_gain: r / (2.0 * d),
        }
    }

    /// Whether these are of `geometry`'s `r` and `d` (to the bit).
    #[inline]
    fn of(&self, geometry: &Geometry) -> bool {
        self.r.to_bits() == geometry.r.to_bits() && self.d.to_bits() == geometry.d.to_bits()
    }
}

/// A nonholonomic mobile manipulator: a model and its known geometry.
///
/// The inertial parameters `α` are passed to every call, because the plant's vary in
/// time (paper eqs. 52–53) and the adaptive controller uses its estimate `α̂`.
#[derive(Clone, Copy, Debug)]
pub struct MobileManipulator {
    /// Which model.
    pub kind: ModelKind,
    /// The known geometry.
    pub geometry: Geometry,
    /// The geometry's divisions, made at construction.
    inverses: GeometryInverses,
}

/// Equal robots are of the same model and geometry (the divisions made of it follow).
impl PartialEq for MobileManipulator {
    fn eq(&self, other: &Self) -> bool {
        self.kind == other.kind && self.geometry == other.geometry
    }
}

impl MobileManipulator {
    /// A robot of model `kind` with geometry `geometry`.
    pub fn new(kind: ModelKind, geometry: Geometry) -> Self {
        Self {
            kind,
            geometry,
            inverses: GeometryInverses::new(&geometry),
        }
    }

    /// The geometry's divisions: those made at construction, or made anew if the (public)
    /// geometry has changed since (one comparison instead of the divisions).
    #[inline]
    fn inverses(&self) -> GeometryInverses {
        if self.inverses.of(&self.geometry) {
            self.inverses
        } else {
            GeometryInverses::new(&self.geometry)
        }
    }

    /// The heading as a function of the wheel angles: `θ = θ(0) + (r/2D)(θr − θl)`.
    pub fn heading(&self, theta0: f64, theta_r: f64, theta_l: f64) -> f64 {
        theta0 + self.inverses().heading_gain * (theta_r - theta_l)
    }

    /// The constraint row `A(q) = [sin θ, −cos θ, 0, 0, 0]` (paper eq. 6).
    pub fn constraint(&self, q: &Vector5) -> Row {
        Row::new(q[2].sin(), -q[2].cos(), 0.0, 0.0, 0.0)
    }

    /// `S(q)` of paper eq. (8): `q̇ = S(q) v`.
    pub fn s_matrix(&self, q: &Vector5) -> Matrix5x4 {
        let Geometry { r, d, .. } = self.geometry;
        let (s, c) = q[2].sin_cos();
        let mut m = Matrix5x4::zeros();
        m[(0, 0)] = 0.5 * r * c;
        m[(0, 1)] = 0.5 * r * c;
        m[(1, 0)] = 0.5 * r * s;
        m[(1, 1)] = 0.5 * r * s;
        m[(2, 0)] = r / (2.0 * d);
        m[(2, 1)] = -r / (2.0 * d);
        m[(3, 2)] = 1.0;
        m[(4, 3)] = 1.0;
        m
    }

    /// `Ṡ(q, q̇)` along `q̇ = S v`; only the heading varies in `S`.
    pub fn s_dot(&self, q: &Vector5, v: &Vector4) -> Matrix5x4 {
        let Geometry { r, d, .. } = self.geometry;
        let (s, c) = q[2].sin_cos();
        let theta_dot = r / (2.0 * d) * (v[0] - v[1]);
        let mut m = Matrix5x4::zeros();
        m[(0, 0)] = -0.5 * r * s * theta_dot;
        m[(0, 1)] = m[(0, 0)];
        m[(1, 0)] = 0.5 * r * c * theta_dot;
        m[(1, 1)] = m[(1, 0)];
        m
    }

    /// The input matrix `B(q)`: base rows `(1/r)[[cos θ, cos θ], [sin θ, sin θ], [D, −D]]`,
    /// arm rows the identity, so that `Sᵀ B = I₄`.
    pub fn input_matrix(&self, q: &Vector5) -> Matrix5x4 {
        let Geometry { r, d, .. } = self.geometry;
        let (s, c) = q[2].sin_cos();
        let mut m = Matrix5x4::zeros();
        m[(0, 0)] = c / r;
        m[(0, 1)] = c / r;
        m[(1, 0)] = s / r;
        m[(1, 1)] = s / r;
        m[(2, 0)] = d / r;
        m[(2, 1)] = -d / r;
        m[(3, 2)] = 1.0;
        m[(4, 3)] = 1.0;
        m
    }

    fn basis(&self, q: &Vector5) -> Basis {
        match self.kind {
            ModelKind::Paper => self.paper_basis(q),
            ModelKind::Rigid => self.rigid_basis(q),
        }
    }

    /// Paper eqs. (4), (10), (11): `T = ½(m_p+m_1)(ẋ²+ẏ²) + ½I_pθ̇² + ½I_1θ̇1²
    /// + ½m_2(ẋ2²+ẏ2²) + ½I_2(θ̇1²+θ̇2²)` with `x2 = x − l2 sinθ2 cosψ`,
    /// `y2 = y − l2 sinθ2 sinψ`, `ψ = θ+θ1`; `V = ½l1 m_1 g sinθ1 + m_2 g(l1 + ½l2 sinθ2)`.
    fn paper_basis(&self, q: &Vector5) -> Basis {
        let Geometry { l1, l2, g, .. } = self.geometry;
        let (sp, cp) = (q[2] + q[3]).sin_cos();
        let c1 = q[3].cos();
        let (s2, c2) = q[4].sin_cos();
        let mut b = Basis::zero();
        for k in [M_P, M_1] {
            b.add_const(k, EX);
            b.add_const(k, EY);
        }
        b.add_const(I_P, ETH);
        b.add_const(I_1, ETH1);
        b.add_const(I_2, ETH1);
        b.add_const(I_2, ETH2);
        // ẋ2 row and its derivatives w.r.t. ψ (θ and θ1 alike) and θ2.
        let (a, bb) = (l2 * s2, l2 * c2);
        let x2 = Row::new(1.0, 0.0, a * sp, a * sp, -bb * cp);
        let x2_psi = Row::new(0.0, 0.0, a * cp, a * cp, bb * sp);
        let x2_t2 = Row::new(0.0, 0.0, bb * sp, bb * sp, a * cp);
        b.add(M_2, x2, [x2_psi, x2_psi, x2_t2]);
        let y2 = Row::new(0.0, 1.0, -a * cp, -a * cp, -bb * sp);
        let y2_psi = Row::new(0.0, 0.0, a * sp, a * sp, -bb * cp);
        let y2_t2 = Row::new(0.0, 0.0, -bb * cp, -bb * cp, a * sp);
        b.add(M_2, y2, [y2_psi, y2_psi, y2_t2]);
        b.g[M_1][3] = 0.5 * l1 * g * c1;
        b.g[M_2][4] = 0.5 * l2 * g * c2;
        b
    }

    /// Model `rigid` (`docs/model.md` §3): link-2 centre `(x, y, l1) + (l2/2) u` with
    /// `u = (cosθ2 cosψ, cosθ2 sinψ, sinθ2)`; angular velocity of link 2 has components
    /// `ψ̇ sinθ2` along `u`, `θ̇2` and `ψ̇ cosθ2` about its transverse axes.
    fn rigid_basis(&self, q: &Vector5) -> Basis {
        let Geometry { l2, g, .. } = self.geometry;
        let a = 0.5 * l2;
        let (sp, cp) = (q[2] + q[3]).sin_cos();
        let (s2, c2) = q[4].sin_cos();
        let mut b = Basis::zero();
        for k in [M_P, M_1] {
            b.add_const(k, EX);
            b.add_const(k, EY);
        }
        b.add_const(I_P, ETH);
        b.add_const(I_1, Row::new(0.0, 0.0, 1.0, 1.0, 0.0));
        let x2 = Row::new(1.0, 0.0, -a * c2 * sp, -a * c2 * sp, -a * s2 * cp);
        let x2_psi = Row::new(0.0, 0.0, -a * c2 * cp, -a * c2 * cp, a * s2 * sp);
        let x2_t2 = Row::new(0.0, 0.0, a * s2 * sp, a * s2 * sp, -a * c2 * cp);
        b.add(M_2, x2, [x2_psi, x2_psi, x2_t2]);
        let y2 = Row::new(0.0, 1.0, a * c2 * cp, a * c2 * cp, -a * s2 * sp);
        let y2_psi = Row::new(0.0, 0.0, -a * c2 * sp, -a * c2 * sp, -a * s2 * cp);
        let y2_t2 = Row::new(0.0, 0.0, -a * s2 * cp, -a * s2 * cp, -a * c2 * sp);
        b.add(M_2, y2, [y2_psi, y2_psi, y2_t2]);
        let z2 = Row::new(0.0, 0.0, 0.0, 0.0, a * c2);
        let z2_t2 = Row::new(0.0, 0.0, 0.0, 0.0, -a * s2);
        b.add(M_2, z2, [ZERO, ZERO, z2_t2]);
        b.add_const(I_2, ETH2);
        let tr = Row::new(0.0, 0.0, c2, c2, 0.0);
        let tr_t2 = Row::new(0.0, 0.0, -s2, -s2, 0.0);
        b.add(I_2, tr, [ZERO, ZERO, tr_t2]);
        let ax = Row::new(0.0, 0.0, s2, s2, 0.0);
        let ax_t2 = Row::new(0.0, 0.0, c2, c2, 0.0);
        b.add(I_2A, ax, [ZERO, ZERO, ax_t2]);
        b.g[M_2][4] = g * a * c2;
        b
    }

    /// Potential energy `V(q)` (up to a constant), with `G = ∂V/∂q`.
    pub fn potential(&self, q: &Vector5, alpha: &Alpha) -> f64 {
        let Geometry { l1, l2, g, .. } = self.geometry;
        match self.kind {
            ModelKind::Paper => 0.5 * l1 * alpha[M_1] * g * q[3].sin() + alpha[M_2] * g * (l1 + 0.5 * l2 * q[4].sin()),
            ModelKind::Rigid => alpha[M_1] * g * 0.5 * l1 + alpha[M_2] * g * (l1 + 0.5 * l2 * q[4].sin()),
        }
    }

    /// Inertia matrix `M(q)`.
    pub fn mass_matrix(&self, q: &Vector5, alpha: &Alpha) -> Matrix5 {
        let b = self.basis(q);
        combine(&b.m, alpha)
    }

    /// `M`, Christoffel `C` and `G` of the full model at `(q, q̇)`.
    pub fn full(&self, q: &Vector5, qdot: &Vector5, alpha: &Alpha) -> FullDynamics {
        let b = self.basis(q);
        let m = combine(&b.m, alpha);
        let dm = [0, 1, 2].map(|i| {
            let mut s = Matrix5::zeros();
            for k in 0..N_ALPHA {
                s += b.dm[k][i] * alpha[k];
            }
            s
        });
        let c = christoffel(&dm, qdot);
        let g = combine(&b.g, alpha);
        FullDynamics { m, c, g }
    }

    /// Reduced dynamics `D, F, N` at `(q, v)`, with `q̇ = S(q) v`.
    ///
    /// Closed form (generated, see `references/codegen_reduced.py`); they depend on the
    /// arm angles and `v` only, not on the base pose.
    #[inline]
    pub fn reduced(&self, q: &Vector5, v: &Vector4, alpha: &Alpha) -> ReducedDynamics {
        self.reduced_trig(&ArmTrig::of(q), v, alpha)
    }

    /// [`Self::reduced`] from precomputed arm trigonometry.
    #[inline]
    pub fn reduced_trig(&self, trig: &ArmTrig, v: &Vector4, alpha: &Alpha) -> ReducedDynamics {
        let (d, f, n) = match self.kind {
            ModelKind::Paper => generated::reduced_paper(trig, &self.geometry, &self.inverses(), alpha, v),
            ModelKind::Rigid => generated::reduced_rigid(trig, &self.geometry, &self.inverses(), alpha, v),
        };
        ReducedDynamics { d, f, n }
    }

    /// `D` and the bias `h = F(v) v + N`: what the forward dynamics need.
    #[inline]
    pub fn mass_and_bias(&self, trig: &ArmTrig, v: &Vector4, alpha: &Alpha) -> (Matrix4, Vector4) {
        match self.kind {
            ModelKind::Paper => generated::mass_and_bias_paper(trig, &self.geometry, &self.inverses(), alpha, v),
            ModelKind::Rigid => generated::mass_and_bias_rigid(trig, &self.geometry, &self.inverses(), alpha, v),
        }
    }

    /// `D a + F(q, q̇) w + N` with `q̇ = S v`: the model-based part of the PBC and
    /// computed-torque laws (`w = v_r, a = v̇_r`, or `w = v, a = v̇_d`).
    #[inline]
    pub fn inverse_dynamics(&self, trig: &ArmTrig, alpha: &Alpha, v: &Vector4, w: &Vector4, a: &Vector4) -> Vector4 {
        match self.kind {
            ModelKind::Paper => {
                generated::inverse_dynamics_paper(trig, &self.geometry, &self.inverses(), alpha, v, w, a)
            }
            ModelKind::Rigid => {
                generated::inverse_dynamics_rigid(trig, &self.geometry, &self.inverses(), alpha, v, w, a)
            }
        }
    }

    /// Regressor `Y(q, q̇, v_r, v̇_r)` with `Y α = D v̇_r + F v_r + N` (paper eq. 38).
    #[inline]
    pub fn regressor(&self, q: &Vector5, v: &Vector4, vr: &Vector4, vr_dot: &Vector4) -> Regressor {
        self.regressor_trig(&ArmTrig::of(q), v, vr, vr_dot)
    }

    /// [`Self::regressor`] from precomputed arm trigonometry.
    #[inline]
    pub fn regressor_trig(&self, trig: &ArmTrig, v: &Vector4, vr: &Vector4, vr_dot: &Vector4) -> Regressor {
        match self.kind {
            ModelKind::Paper => generated::regressor_paper(trig, &self.geometry, &self.inverses(), v, vr, vr_dot),
            ModelKind::Rigid => generated::regressor_rigid(trig, &self.geometry, &self.inverses(), v, vr, vr_dot),
        }
    }

    /// Forward dynamics `v̇ = D⁻¹(τ − F v − N)`; `tau` includes any disturbance.
    #[inline]
    pub fn forward_dynamics(
        &self,
        q: &Vector5,
        v: &Vector4,
        alpha: &Alpha,
        tau: &Vector4,
    ) -> Result<Vector4, ModelError> {
        let (d, h) = self.mass_and_bias(&ArmTrig::of(q), v, alpha);
        solve_spd(&d, &(tau - h))
    }

    /// Reference implementation of [`Self::reduced`] from the full model's `M`, `C`,
    /// `G` (row decomposition above): `D = SᵀMS`, `F = Sᵀ(MṠ + CS)`, `N = SᵀG`.
    pub fn reduced_reference(&self, q: &Vector5, v: &Vector4, alpha: &Alpha) -> ReducedDynamics {
        let s = self.s_matrix(q);
        let sd = self.s_dot(q, v);
        let full = self.full(q, &(s * v), alpha);
        reduce(&full, &s, &sd)
    }

    /// Reference implementation of [`Self::regressor`]: column `k` is the reduced
    /// dynamics of `M_k, G_k` alone (linearity in `α`).
    pub fn regressor_reference(&self, q: &Vector5, v: &Vector4, vr: &Vector4, vr_dot: &Vector4) -> Regressor {
        let s = self.s_matrix(q);
        let sd = self.s_dot(q, v);
        let qdot = s * v;
        let b = self.basis(q);
        let mut y = Regressor::zeros();
        for k in 0..self.kind.n_alpha() {
            let c = christoffel(&b.dm[k], &qdot);
            let red = reduce(
                &FullDynamics {
                    m: b.m[k],
                    c,
                    g: b.g[k],
                },
                &s,
                &sd,
            );
            y.set_column(k, &(red.d * vr_dot + red.f * vr + red.n));
        }
        y
    }

    /// Kinetic energy `½ vᵀ D v`.
    pub fn kinetic(&self, q: &Vector5, v: &Vector4, alpha: &Alpha) -> f64 {
        let s = self.s_matrix(q);
        let qd = s * v;
        0.5 * (qd.transpose() * self.mass_matrix(q, alpha) * qd)[0]
    }
}

/// Solves `D x = rhs` for symmetric positive definite `D` by `LDLᵀ`, refusing a
/// numerically singular `D` (see [`MIN_PIVOT_RATIO`]). Written out for 4×4 (the hot loop
/// solves one such system per integrator stage) and without square roots: the pivots
/// `d_j` are those of Cholesky (`L_jj²`), and the substitutions multiply by their four
/// reciprocals, so only four divisions sit on each stage's critical path instead of
/// Cholesky's four square roots and twelve divisions.
#[inline]
pub(crate) fn solve_spd(d: &Matrix4, rhs: &Vector4) -> Result<Vector4, ModelError> {
    // Lower triangle of D.
    let (d00, d10, d20, d30) = (d[(0, 0)], d[(1, 0)], d[(2, 0)], d[(3, 0)]);
    let (d11, d21, d31) = (d[(1, 1)], d[(2, 1)], d[(3, 1)]);
    let (d22, d32, d33) = (d[(2, 2)], d[(3, 2)], d[(3, 3)]);
    // D = L diag(p) Lᵀ; e_ij = L_ij p_j.
    let p0 = d00;
    let i0 = 1.0 / p0;
    let (l10, l20, l30) = (d10 * i0, d20 * i0, d30 * i0);
    let p1 = d11 - l10 * d10;
    let i1 = 1.0 / p1;
    let e21 = d21 - l20 * d10;
    let e31 = d31 - l30 * d10;
    let (l21, l31) = (e21 * i1, e31 * i1);
    let p2 = d22 - l20 * d20 - l21 * e21;
    let i2 = 1.0 / p2;
    let e32 = d32 - l30 * d20 - l31 * e21;
    let l32 = e32 * i2;
    let p3 = d33 - l30 * d30 - l31 * e31 - l32 * e32;
    let pivots = [p0, p1, p2, p3];
    let (mut lo, mut hi) = (f64::INFINITY, 0.0_f64);
    for p in pivots {
        if p.is_nan() || p <= 0.0 || p.is_infinite() {
            return Err(ModelError::SingularInertia { rcond: 0.0 });
        }
        lo = lo.min(p);
        hi = hi.max(p);
    }
    let rcond = lo / hi;
    if rcond.is_nan() || rcond < MIN_PIVOT_RATIO {
        return Err(ModelError::SingularInertia { rcond });
    }
    let i3 = 1.0 / p3;
    let y1 = rhs[1] - l10 * rhs[0];
    let y2 = rhs[2] - l20 * rhs[0] - l21 * y1;
    let y3 = rhs[3] - l30 * rhs[0] - l31 * y1 - l32 * y2;
    let x3 = y3 * i3;
    let x2 = y2 * i2 - l32 * x3;
    let x1 = y1 * i1 - l21 * x2 - l31 * x3;
    let x0 = rhs[0] * i0 - l10 * x1 - l20 * x2 - l30 * x3;
    Ok(Vector4::new(x0, x1, x2, x3))
}

fn combine<T>(parts: &[T; N_ALPHA], alpha: &Alpha) -> T
where
    T: Copy + std::ops::Mul<f64, Output = T> + std::ops::Add<Output = T>,
{
    let mut acc = parts[0] * alpha[0];
    for k in 1..N_ALPHA {
        acc = acc + parts[k] * alpha[k];
    }
    acc
}

/// Christoffel form `C_ij = Σ_k ½(∂_k M_ij + ∂_j M_ik − ∂_i M_jk) q̇_k`, written as
/// `C = ½(Ṁ + P − Pᵀ)` with `P_ij = (∂_j M q̇)_i`; `dm[i] = ∂M/∂q_{2+i}`.
fn christoffel(dm: &[Matrix5; 3], qdot: &Vector5) -> Matrix5 {
    let mut mdot = Matrix5::zeros();
    let mut p = Matrix5::zeros();
    for i in 0..3 {
        mdot += dm[i] * qdot[2 + i];
        p.set_column(2 + i, &(dm[i] * qdot));
    }
    (mdot + p - p.transpose()) * 0.5
}

fn reduce(full: &FullDynamics, s: &Matrix5x4, sd: &Matrix5x4) -> ReducedDynamics {
    let st = s.transpose();
    let ms = full.m * s;
    ReducedDynamics {
        d: st * ms,
        f: st * (full.m * sd + full.c * s),
        n: st * full.g,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Cholesky, SymmetricEigen};
    use proptest::array::uniform4;
    use proptest::prelude::*;

    /// A 4-vector with entries in [−a, a].
    fn vector4(a: f64) -> impl Strategy<Value = Vector4> {
        uniform4(-a..a).prop_map(Vector4::from)
    }

    /// A random symmetric positive definite 4×4 matrix `A Aᵀ + c I` with condition number
    /// up to about 1e6.
    fn spd() -> impl Strategy<Value = Matrix4> {
        (proptest::collection::vec(-1.0f64..1.0, 16), 1e-6f64..1.0).prop_map(|(a, c)| {
            let a = Matrix4::from_vec(a);
            a * a.transpose() + Matrix4::identity() * c
        })
    }

    /// [`spd`] with every eigenvalue at least 0.1.
    fn spd_well_conditioned() -> impl Strategy<Value = Matrix4> {
        (proptest::collection::vec(-1.0f64..1.0, 16), 0.1f64..1.0).prop_map(|(a, c)| {
            let a = Matrix4::from_vec(a);
            a * a.transpose() + Matrix4::identity() * c
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(512))]

        /// The hand-written LDLᵀ solve of the hot loop against nalgebra's Cholesky.
        #[test]
        fn spd_solve_matches_cholesky(d in spd(), b in vector4(10.0)) {
            let x = solve_spd(&d, &b).unwrap();
            let reference = Cholesky::new(d).unwrap().solve(&b);
            let scale = reference.norm().max(1.0);
            // Forward error of a backward-stable solve: about cond(D) · ε.
            let eig = SymmetricEigen::new(d).eigenvalues;
            let cond = eig.max() / eig.min();
            prop_assert!((x - reference).norm() <= 1e-14 * cond * scale, "{x} vs {reference}, cond {cond:e}");
            prop_assert!((d * x - b).norm() <= 1e-12 * d.norm() * scale);
        }

        /// Indefinite and non-finite matrices are refused, never solved. (A matrix singular only
        /// up to rounding is not decidable from its pivots; the exactly singular case is below.)
        #[test]
        fn spd_solve_refuses_what_is_not_positive_definite(d in spd_well_conditioned(), j in 0usize..4, bad in prop_oneof![
            Just(f64::NAN), Just(f64::INFINITY), -10.0f64..-1e-3
        ]) {
            // Replacing an eigenvalue (all ≥ 0.1) by `bad` keeps D symmetric.
            let eig = SymmetricEigen::new(d);
            let mut values = eig.eigenvalues;
            values[j] = bad;
            let m = eig.eigenvectors * Matrix4::from_diagonal(&values) * eig.eigenvectors.transpose();
            prop_assert!(solve_spd(&m, &Vector4::new(1.0, 2.0, 3.0, 4.0)).is_err(), "{m}");
        }

        /// A zero row and column make a pivot exactly zero: refused.
        #[test]
        fn spd_solve_refuses_a_singular_matrix(d in spd(), j in 0usize..4) {
            let mut m = d;
            m.row_mut(j).fill(0.0);
            m.column_mut(j).fill(0.0);
            prop_assert!(solve_spd(&m, &Vector4::new(1.0, 2.0, 3.0, 4.0)).is_err(), "{m}");
        }
    }
}
