//! The four control laws, written once for any robot behind [`RobotModel`] and any number
//! of coordinates (see [`crate::Controller`] and its implementations for the equations).
//!
//! Every law writes into caller-owned buffers ([`LawBuffers`], made once per run), so a
//! law evaluated on a URDF robot (`Dyn` coordinates) allocates nothing, and on the
//! paper's models (`Const<4>`) compiles to the fixed-size operations of the closed forms.
//! Gains are slices with one entry per coordinate (`Γ_α`: one per parameter; missing
//! entries count as zero).

// The loops index several vectors and gains in step, coordinate by coordinate.
#![allow(clippy::needless_range_loop)]

use nalgebra::allocator::Allocator;
use nalgebra::{Const, DefaultAllocator, OMatrix, OVector};

use crate::model::dynamics::RobotModel;

/// A `n`-vector of model `M`.
pub type VectorN<M> = OVector<f64, <M as RobotModel>::N>;
/// A parameter vector of model `M`.
pub type VectorP<M> = OVector<f64, <M as RobotModel>::P>;

/// The state and reference a law sees at one instant (reduced coordinates).
#[derive(Debug)]
pub struct Tracking<'a, M: RobotModel>
where
    DefaultAllocator: Allocator<M::N> + Allocator<M::P> + Allocator<M::N, M::N> + Allocator<M::N, M::P>,
{
    /// The configuration (from `q` and `η`).
    pub pose: &'a M::Pose,
    /// `η`.
    pub eta: &'a VectorN<M>,
    /// `v = η̇`.
    pub v: &'a VectorN<M>,
    /// `η_d`.
    pub eta_d: &'a VectorN<M>,
    /// `v_d`.
    pub v_d: &'a VectorN<M>,
    /// `v̇_d`.
    pub a_d: &'a VectorN<M>,
}

/// Buffers of the laws for one model; make them once per run with [`LawBuffers::new`].
#[derive(Clone, Debug)]
pub struct LawBuffers<M: RobotModel>
where
    DefaultAllocator:
        Allocator<M::N> + Allocator<M::P> + Allocator<M::N, M::N> + Allocator<M::N, M::P> + Allocator<M::P, M::N>,
{
    /// The model's evaluation buffers.
    pub model: M::Workspace,
    /// `e = η − η_d`.
    pub e: VectorN<M>,
    /// `ė = v − v_d`.
    pub e_dot: VectorN<M>,
    /// `v_r = v_d − γ e`.
    pub vr: VectorN<M>,
    /// `v̇_r = v̇_d − γ ė`.
    pub vr_dot: VectorN<M>,
    /// `s = v − v_r`.
    pub s: VectorN<M>,
    /// Scratch `n`-vector.
    pub tmp: VectorN<M>,
    /// `D` (for the Lyapunov function).
    pub d: OMatrix<f64, M::N, M::N>,
    /// The regressor `Y`.
    pub y: OMatrix<f64, M::N, M::P>,
    /// `Yᵀ`.
    pub yt: OMatrix<f64, M::P, M::N>,
    /// `Yᵀ s`.
    pub ys: VectorP<M>,
    /// `α̂` (copied from the controller state).
    pub alpha_hat: VectorP<M>,
    /// `τ̂_p` (copied from the controller state).
    pub tau_hat: VectorN<M>,
    /// The network's torque `Ŵᵀ φ(x)` ([`network`]).
    pub tau_nn: VectorN<M>,
    /// The task-space law's buffers ([`crate::task_pbc`]; `None` unless made
    /// for it).
    pub task: Option<Box<crate::control::task::TaskBuffers>>,
}

impl<M: RobotModel> LawBuffers<M>
where
    DefaultAllocator:
        Allocator<M::N> + Allocator<M::P> + Allocator<M::N, M::N> + Allocator<M::N, M::P> + Allocator<M::P, M::N>,
{
    /// Buffers sized for `model`.
    pub fn new(model: &M) -> Self {
        let (n, p) = (model.n(), model.p());
        let vn = || OVector::<f64, M::N>::zeros_generic(n, Const::<1>);
        Self {
            model: model.workspace(),
            e: vn(),
            e_dot: vn(),
            vr: vn(),
            vr_dot: vn(),
            s: vn(),
            tmp: vn(),
            d: OMatrix::zeros_generic(n, n),
            y: OMatrix::zeros_generic(n, p),
            yt: OMatrix::zeros_generic(p, n),
            ys: OVector::zeros_generic(p, Const::<1>),
            alpha_hat: OVector::zeros_generic(p, Const::<1>),
            tau_hat: vn(),
            tau_nn: vn(),
            task: None,
        }
    }
}

/// PID (paper eq. 14): `τ = kp(η_d − η) + ki ∫(η_d − η) dt + kd(v_d − v)`, with the
/// integral in `z` and its derivative into `z_dot` (both of length `n`).
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn pid<M: RobotModel>(
    kp: &[f64],
    ki: &[f64],
    kd: &[f64],
    u: &Tracking<'_, M>,
    z: &[f64],
    z_dot: &mut [f64],
    tau: &mut VectorN<M>,
) where
    DefaultAllocator: Allocator<M::N> + Allocator<M::P> + Allocator<M::N, M::N> + Allocator<M::N, M::P>,
{
    for i in 0..tau.len() {
        let ep = u.eta_d[i] - u.eta[i];
        let ev = u.v_d[i] - u.v[i];
        tau[i] = kp[i] * ep + ki[i] * z[i] + kd[i] * ev;
        z_dot[i] = ep;
    }
}

/// The sliding quantities `e, ė, v_r, v̇_r, s` of the passivity-based laws into `b`.
#[inline]
pub fn sliding<M: RobotModel>(gamma: &[f64], u: &Tracking<'_, M>, b: &mut LawBuffers<M>)
where
    DefaultAllocator:
        Allocator<M::N> + Allocator<M::P> + Allocator<M::N, M::N> + Allocator<M::N, M::P> + Allocator<M::P, M::N>,
{
    // On slices of one length, so that the loop indexes without checks.
    let n = b.e.len();
    let (eta, v, eta_d, v_d, a_d) = (
        &u.eta.as_slice()[..n],
        &u.v.as_slice()[..n],
        &u.eta_d.as_slice()[..n],
        &u.v_d.as_slice()[..n],
        &u.a_d.as_slice()[..n],
    );
    let gamma = &gamma[..n];
    let (e_out, ed_out, vr_out, vrd_out, s_out) = (
        &mut b.e.as_mut_slice()[..n],
        &mut b.e_dot.as_mut_slice()[..n],
        &mut b.vr.as_mut_slice()[..n],
        &mut b.vr_dot.as_mut_slice()[..n],
        &mut b.s.as_mut_slice()[..n],
    );
    for i in 0..n {
        let e = eta[i] - eta_d[i];
        let ed = v[i] - v_d[i];
        let vr = v_d[i] - gamma[i] * e;
        e_out[i] = e;
        ed_out[i] = ed;
        vr_out[i] = vr;
        vrd_out[i] = a_d[i] - gamma[i] * ed;
        s_out[i] = v[i] - vr;
    }
}

/// Slotine–Li PBC (eqs. 15–23): `τ = D̂ v̇_r + F̂ v_r + N̂ − kd1 s` with the nominal `α`.
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn pbc<M: RobotModel>(
    model: &M,
    gamma: &[f64],
    kd1: &[f64],
    nominal: &VectorP<M>,
    u: &Tracking<'_, M>,
    b: &mut LawBuffers<M>,
    tau: &mut VectorN<M>,
) where
    DefaultAllocator:
        Allocator<M::N> + Allocator<M::P> + Allocator<M::N, M::N> + Allocator<M::N, M::P> + Allocator<M::P, M::N>,
{
    sliding(gamma, u, b);
    model.inverse_dynamics(&mut b.model, u.pose, nominal, u.v, &b.vr, &b.vr_dot, tau);
    for i in 0..tau.len() {
        tau[i] -= kd1[i] * b.s[i];
    }
}

/// Which parts of the adaptive law adapt, and with which gains.
#[derive(Clone, Copy, Debug)]
pub struct Adaptation<'a> {
    /// `Γ_α` (diagonal; entries beyond its length are zero).
    pub gamma_alpha: &'a [f64],
    /// `Γ_d` (diagonal).
    pub gamma_d: &'a [f64],
    /// Adapt `α̂` (eq. 42).
    pub parameters: bool,
    /// Adapt `τ̂_p` (eq. 30).
    pub disturbance: bool,
}

/// Adaptive PBC (eqs. 30, 38–42): `τ = Y α̂ − kd1 s − τ̂_p`, `α̂̇ = −Γ_α Yᵀ s`,
/// `τ̂̇_p = Γ_d s`; `z = [α̂, τ̂_p]`, its derivative into `z_dot`.
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn apbc<M: RobotModel>(
    model: &M,
    gamma: &[f64],
    kd1: &[f64],
    adapt: &Adaptation<'_>,
    u: &Tracking<'_, M>,
    z: &[f64],
    z_dot: &mut [f64],
    b: &mut LawBuffers<M>,
    tau: &mut VectorN<M>,
) where
    DefaultAllocator:
        Allocator<M::N> + Allocator<M::P> + Allocator<M::N, M::N> + Allocator<M::N, M::P> + Allocator<M::P, M::N>,
{
    sliding(gamma, u, b);
    apbc_terms(model, kd1, adapt, u, z, z_dot, b, tau);
}

/// The adaptive law of [`apbc`] for the sliding quantities `v_r`, `v̇_r` and `s` already in
/// `b` (from [`sliding`], or from the task-space reference of
/// [`crate::task_apbc`]).
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn apbc_terms<M: RobotModel>(
    model: &M,
    kd1: &[f64],
    adapt: &Adaptation<'_>,
    u: &Tracking<'_, M>,
    z: &[f64],
    z_dot: &mut [f64],
    b: &mut LawBuffers<M>,
    tau: &mut VectorN<M>,
) where
    DefaultAllocator:
        Allocator<M::N> + Allocator<M::P> + Allocator<M::N, M::N> + Allocator<M::N, M::P> + Allocator<M::P, M::N>,
{
    let (n, p) = (b.e.len(), b.ys.len());
    b.alpha_hat.copy_from_slice(&z[..p]);
    b.tau_hat.copy_from_slice(&z[p..p + n]);
    // τ = Y α̂ − K_d s − τ̂_p and Yᵀ s, by the model's own means (the closed forms form Y; a
    // tree computes Y α̂ as inverse dynamics and Yᵀ s over the adapted bodies only).
    model.adaptive_terms(
        &mut b.model,
        u.pose,
        u.v,
        &b.vr,
        &b.vr_dot,
        &b.alpha_hat,
        &b.s,
        adapt.parameters.then_some(adapt.gamma_alpha),
        &mut b.y,
        &mut b.yt,
        &mut b.ys,
        tau,
    );
    if adapt.parameters {
        // Entries beyond `Γ_α` have the gain 0 (so the rate −0 · (Yᵀ s)ₖ); on slices of
        // one length, without nalgebra's index checks.
        let (z_dot, ys) = (&mut z_dot[..p], &b.ys.as_slice()[..p]);
        if let Some(g) = adapt.gamma_alpha.get(..p) {
            for k in 0..p {
                z_dot[k] = -g[k] * ys[k];
            }
        } else {
            for k in 0..p {
                z_dot[k] = -adapt.gamma_alpha.get(k).copied().unwrap_or(0.0) * ys[k];
            }
        }
    } else {
        z_dot[..p].fill(0.0);
    }
    for i in 0..n {
        z_dot[p + i] = if adapt.disturbance {
            adapt.gamma_d[i] * b.s[i]
        } else {
            0.0
        };
    }
    for i in 0..n {
        tau[i] = tau[i] - kd1[i] * b.s[i] - b.tau_hat[i];
    }
}

/// The robust modification `robust` of the adaptive rates `z_dot = [α̂̇, τ̂̇_p]` that
/// [`apbc`] wrote (see [`crate::Robust`]): `alpha0` is the nominal `α` (length `p`), `s`
/// the sliding variable (length `n`), `z = [α̂, τ̂_p]`. Only the adapted parts change.
pub fn robust_rates(
    robust: &crate::Robust,
    adapt: &Adaptation<'_>,
    alpha0: &[f64],
    s: &[f64],
    z: &[f64],
    z_dot: &mut [f64],
) {
    let (p, n) = (alpha0.len(), s.len());
    let s_norm = s.iter().map(|x| x * x).sum::<f64>().sqrt();
    let leak = |sigma: f64, z_dot: &mut [f64]| {
        if adapt.parameters {
            for k in 0..p {
                let g = adapt.gamma_alpha.get(k).copied().unwrap_or(0.0);
                z_dot[k] -= g * sigma * (z[k] - alpha0[k]);
            }
        }
        if adapt.disturbance {
            for i in 0..n {
                z_dot[p + i] -= adapt.gamma_d[i] * sigma * z[p + i];
            }
        }
    };
    match robust {
        crate::Robust::Sigma { sigma } => leak(*sigma, z_dot),
        crate::Robust::EMod { sigma } => leak(*sigma * s_norm, z_dot),
        crate::Robust::DeadZone { width } => {
            if s_norm <= *width {
                z_dot[..p + n].fill(0.0);
            }
        }
        crate::Robust::Projection { lower, upper } => {
            for k in 0..p.min(lower.len()).min(upper.len()) {
                if (z[k] >= upper[k] && z_dot[k] > 0.0) || (z[k] <= lower[k] && z_dot[k] < 0.0) {
                    z_dot[k] = 0.0;
                }
            }
        }
    }
}

/// Keeps the estimate in the box of a `projection` (`robust`; other kinds: nothing):
/// `α̂ₖ ← min(max(α̂ₖ, lowerₖ), upperₖ)` over the entries the box has, in the controller
/// state `z = [α̂, τ̂_p]`. The loops apply it to the integrator's state after every step,
/// so that an update that crosses a bound within one step (a sampled-data update
/// `α̂ + T·rate` held over the sample, an RK4 step's stages) ends on the bound:
/// `α̂ₖ₊₁ = Proj(α̂ₖ + h·rate)`. With [`robust_rates`] zeroing the outward rate at the
/// bound, the estimate then never leaves the box.
pub fn project_estimate(robust: &crate::Robust, z: &mut [f64]) {
    if let crate::Robust::Projection { lower, upper } = robust {
        for k in 0..z.len().min(lower.len()).min(upper.len()) {
            // max then min (not `clamp`, which panics on an empty box; validation refuses one).
            z[k] = z[k].max(lower[k]).min(upper[k]);
        }
    }
}

/// The RBF network `net` at the state of `u` and the sliding quantities in `b` (from
/// [`sliding`]): its torque `Ŵᵀ φ(x)` into `b.tau_nn`, the weight rates into `w_dot` (`w`
/// the weights, [`crate::RbfNetwork::n_weights`] entries each).
#[inline]
pub fn network<M: RobotModel>(
    net: &crate::RbfNetwork,
    u: &Tracking<'_, M>,
    w: &[f64],
    w_dot: &mut [f64],
    b: &mut LawBuffers<M>,
) where
    DefaultAllocator:
        Allocator<M::N> + Allocator<M::P> + Allocator<M::N, M::N> + Allocator<M::N, M::P> + Allocator<M::P, M::N>,
{
    let input = crate::NetworkInput {
        eta: u.eta.as_slice(),
        v: u.v.as_slice(),
        vr: b.vr.as_slice(),
        e: b.e.as_slice(),
        s: b.s.as_slice(),
    };
    net.evaluate(&input, w, w_dot, b.tau_nn.as_mut_slice());
}

/// Computed torque: `τ = D̂(v̇_d − kd ė − kp e) + F̂ v + N̂` with the nominal `α`.
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn computed_torque<M: RobotModel>(
    model: &M,
    kp: &[f64],
    kd: &[f64],
    nominal: &VectorP<M>,
    u: &Tracking<'_, M>,
    b: &mut LawBuffers<M>,
    tau: &mut VectorN<M>,
) where
    DefaultAllocator:
        Allocator<M::N> + Allocator<M::P> + Allocator<M::N, M::N> + Allocator<M::N, M::P> + Allocator<M::P, M::N>,
{
    for i in 0..b.tmp.len() {
        let e = u.eta[i] - u.eta_d[i];
        let ed = u.v[i] - u.v_d[i];
        b.tmp[i] = u.a_d[i] - kd[i] * ed - kp[i] * e;
    }
    model.inverse_dynamics(&mut b.model, u.pose, nominal, u.v, u.v, &b.tmp, tau);
}

/// The Lyapunov function's common part `½ sᵀ D(α) s + Σ eᵢ γᵢ kd1ᵢ eᵢ` (eqs. 24, 31, 43);
/// `b` holds the sliding quantities of [`sliding`].
#[inline]
pub fn lyapunov_base<M: RobotModel>(
    model: &M,
    gamma: &[f64],
    kd1: &[f64],
    alpha: &VectorP<M>,
    u: &Tracking<'_, M>,
    b: &mut LawBuffers<M>,
) -> f64
where
    DefaultAllocator:
        Allocator<M::N> + Allocator<M::P> + Allocator<M::N, M::N> + Allocator<M::N, M::P> + Allocator<M::P, M::N>,
{
    model.inertia(&mut b.model, u.pose, alpha, u.v, &mut b.d);
    b.d.mul_to(&b.s, &mut b.tmp);
    let mut v = 0.5 * b.s.dot(&b.tmp);
    for i in 0..b.e.len() {
        v += b.e[i] * gamma[i] * kd1[i] * b.e[i];
    }
    v
}

/// `base` (from [`lyapunov_base`]) plus the adaptive law's terms
/// `½ Σ (α̂ₖ − αₖ)² / Γ_αₖ + ½ Σ (τ̂ᵢ − τ_dᵢ)² / Γ_dᵢ` over the adapted, nonzero gains.
pub fn lyapunov_adaptive(base: f64, adapt: &Adaptation<'_>, z: &[f64], alpha: &[f64], dist: &[f64]) -> f64 {
    let p = alpha.len();
    let mut v = base;
    if adapt.parameters {
        for k in 0..p {
            let g = adapt.gamma_alpha.get(k).copied().unwrap_or(0.0);
            if g > 0.0 {
                let d = z[k] - alpha[k];
                v += 0.5 * d * d / g;
            }
        }
    }
    if adapt.disturbance {
        for i in 0..dist.len() {
            if adapt.gamma_d[i] > 0.0 {
                let d = z[p + i] - dist[i];
                v += 0.5 * d * d / adapt.gamma_d[i];
            }
        }
    }
    v
}
