//! The control laws of [`crate::laws`] per lane, for the paper's two models: the same
//! operations in the same order as the scalar laws evaluated through nalgebra (whose
//! matrix–vector products sum column by column, first product first).

use crate::sim::lanes::lane::{LaneGeometry, Lanes};
use crate::{AnyController, ModelKind, N_ALPHA};

/// Which model, with its geometry per lane.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LaneModel<const L: usize> {
    pub(crate) kind: ModelKind,
    pub(crate) geometry: LaneGeometry<L>,
}

type V4<const L: usize> = [Lanes<L>; 4];

/// A controller's gains per lane; every lane has the same kind (and switches).
#[derive(Clone, Copy, Debug)]
pub(crate) enum LaneLaw<const L: usize> {
    Pid {
        kp: V4<L>,
        ki: V4<L>,
        kd: V4<L>,
    },
    Pbc {
        gamma: V4<L>,
        kd1: V4<L>,
    },
    Apbc {
        gamma: V4<L>,
        kd1: V4<L>,
        gamma_alpha: [Lanes<L>; N_ALPHA],
        gamma_d: V4<L>,
        parameters: bool,
        disturbance: bool,
    },
    ComputedTorque {
        kp: V4<L>,
        kd: V4<L>,
    },
}

fn lanes4<const L: usize>(f: impl Fn(usize) -> [f64; 4]) -> V4<L> {
    let rows: [[f64; 4]; L] = std::array::from_fn(&f);
    std::array::from_fn(|k| Lanes(std::array::from_fn(|i| rows[i][k])))
}

impl<const L: usize> LaneLaw<L> {
    /// The lane law of `controllers` (lane `i` is `controllers[i]`); `None` when they are
    /// not all of one kind with the same switches.
    pub(crate) fn new(controllers: [&AnyController; L]) -> Option<Self> {
        use AnyController as A;
        Some(match controllers[0] {
            A::Pid(_) => {
                let all: [_; L] = controllers.map(|c| match c {
                    A::Pid(p) => Some(*p),
                    _ => None,
                });
                if all.iter().any(Option::is_none) {
                    return None;
                }
                let g = |i: usize| all[i].expect("checked");
                Self::Pid {
                    kp: lanes4(|i| g(i).kp),
                    ki: lanes4(|i| g(i).ki),
                    kd: lanes4(|i| g(i).kd),
                }
            }
            A::Pbc(_) => {
                let all: [_; L] = controllers.map(|c| match c {
                    A::Pbc(p) => Some(*p),
                    _ => None,
                });
                if all.iter().any(Option::is_none) {
                    return None;
                }
                let g = |i: usize| all[i].expect("checked");
                Self::Pbc {
                    gamma: lanes4(|i| g(i).gamma),
                    kd1: lanes4(|i| g(i).kd1),
                }
            }
            A::Apbc(first) => {
                let all: [_; L] = controllers.map(|c| match c {
                    A::Apbc(p) => Some(p),
                    _ => None,
                });
                if all.iter().any(|c| {
                    c.is_none_or(|c| {
                        c.adapt_parameters != first.adapt_parameters || c.adapt_disturbance != first.adapt_disturbance
                    })
                }) {
                    return None;
                }
                let g = |i: usize| all[i].expect("checked");
                Self::Apbc {
                    gamma: lanes4(|i| g(i).gamma),
                    kd1: lanes4(|i| g(i).kd1),
                    // Entries beyond the list count as zero, as in `laws::apbc`.
                    gamma_alpha: std::array::from_fn(|k| {
                        Lanes(std::array::from_fn(|i| g(i).gamma_alpha.get(k).copied().unwrap_or(0.0)))
                    }),
                    gamma_d: lanes4(|i| g(i).gamma_d),
                    parameters: first.adapt_parameters,
                    disturbance: first.adapt_disturbance,
                }
            }
            A::ComputedTorque(_) => {
                let all: [_; L] = controllers.map(|c| match c {
                    A::ComputedTorque(p) => Some(*p),
                    _ => None,
                });
                if all.iter().any(Option::is_none) {
                    return None;
                }
                let g = |i: usize| all[i].expect("checked");
                Self::ComputedTorque {
                    kp: lanes4(|i| g(i).kp),
                    kd: lanes4(|i| g(i).kd),
                }
            }
            // The neural and task-space controllers run on the scalar (general) loop only.
            A::ApbcRbf(_) | A::Rbf(_) | A::TaskPbc(_) | A::TaskApbc(_) => return None,
        })
    }

    /// Number of internal states (as the scalar controller's).
    pub(crate) fn n_states(&self) -> usize {
        match self {
            Self::Pid { .. } => 4,
            Self::Pbc { .. } | Self::ComputedTorque { .. } => 0,
            Self::Apbc { .. } => N_ALPHA + 4,
        }
    }
}

/// Emits module `law`: the model's dynamics and the control laws, for the instruction
/// set's `super::L` lanes, with the attributes given (its `target_feature`).
macro_rules! control_lanes {
    ($(#[$isa:meta])*) => {
        /// The control laws of `L` runs.
        pub(crate) mod law {
            use super::{generated, L};
            use crate::sim::lanes::control::{LaneLaw, LaneModel};
            use crate::sim::lanes::lane::{LaneTrig, Lanes};
            use crate::sim::lanes::time_inputs::LaneSample;
            use crate::{ModelKind, MAX_CONTROLLER_STATES, N_ALPHA};

            type V4 = [Lanes<L>; 4];

            /// `D` and `h` of the lane's model (the plant's dynamics).
            $(#[$isa])*
            #[inline]
            pub(crate) fn mass_and_bias(
                model: &LaneModel<L>,
                trig: &LaneTrig<L>,
                v: &V4,
                alpha: &[Lanes<L>; N_ALPHA],
            ) -> ([[Lanes<L>; 4]; 4], V4) {
                match model.kind {
                    ModelKind::Paper => generated::mass_and_bias_paper(trig, &model.geometry, alpha, v),
                    ModelKind::Rigid => generated::mass_and_bias_rigid(trig, &model.geometry, alpha, v),
                }
            }

            /// `D a + F(v) w + N` of the lane's model.
            $(#[$isa])*
            #[inline]
            pub(crate) fn inverse_dynamics(
                model: &LaneModel<L>,
                trig: &LaneTrig<L>,
                alpha: &[Lanes<L>; N_ALPHA],
                v: &V4,
                w: &V4,
                a: &V4,
            ) -> V4 {
                match model.kind {
                    ModelKind::Paper => generated::inverse_dynamics_paper(trig, &model.geometry, alpha, v, w, a),
                    ModelKind::Rigid => generated::inverse_dynamics_rigid(trig, &model.geometry, alpha, v, w, a),
                }
            }

            /// The regressor `Y` of the lane's model.
            $(#[$isa])*
            #[inline]
            pub(crate) fn regressor(
                model: &LaneModel<L>,
                trig: &LaneTrig<L>,
                v: &V4,
                w: &V4,
                a: &V4,
            ) -> [[Lanes<L>; N_ALPHA]; 4] {
                match model.kind {
                    ModelKind::Paper => generated::regressor_paper(trig, &model.geometry, v, w, a),
                    ModelKind::Rigid => generated::regressor_rigid(trig, &model.geometry, v, w, a),
                }
            }

            /// The torque, and the derivative of the internal state `z` into `z_dot`
            /// (the scalar `Controller::control`).
            $(#[$isa])*
            #[inline(never)]
            #[allow(clippy::too_many_arguments)]
            pub(crate) fn control(
                law: &LaneLaw<L>,
                model: &LaneModel<L>,
                nominal: &[Lanes<L>; N_ALPHA],
                trig: &LaneTrig<L>,
                eta: &V4,
                v: &V4,
                reference: &LaneSample<L>,
                z: &[Lanes<L>],
                z_dot: &mut [Lanes<L>; MAX_CONTROLLER_STATES],
            ) -> V4 {
                let (eta_d, v_d, a_d) = (&reference.eta, &reference.v, &reference.a);
                let zero = Lanes::splat(0.0);
                match law {
                    LaneLaw::Pid { kp, ki, kd } => {
                        let mut tau = [zero; 4];
                        for i in 0..4 {
                            let ep = eta_d[i] - eta[i];
                            let ev = v_d[i] - v[i];
                            tau[i] = kp[i] * ep + ki[i] * z[i] + kd[i] * ev;
                            z_dot[i] = ep;
                        }
                        tau
                    }
                    LaneLaw::Pbc { gamma, kd1 } => {
                        let (_, _, vr, vr_dot, s) = sliding(gamma, eta, v, eta_d, v_d, a_d);
                        let mut tau = inverse_dynamics(model, trig, nominal, v, &vr, &vr_dot);
                        for i in 0..4 {
                            tau[i] = tau[i] - kd1[i] * s[i];
                        }
                        tau
                    }
                    LaneLaw::Apbc {
                        gamma,
                        kd1,
                        gamma_alpha,
                        gamma_d,
                        parameters,
                        disturbance,
                    } => {
                        const P: usize = N_ALPHA;
                        let (_, _, vr, vr_dot, s) = sliding(gamma, eta, v, eta_d, v_d, a_d);
                        let y = regressor(model, trig, v, &vr, &vr_dot);
                        if *parameters {
                            for k in 0..P {
                                // (Yᵀ s)_k, summed over the rows of Y in order.
                                let mut ys = y[0][k] * s[0];
                                for i in 1..4 {
                                    ys = y[i][k] * s[i] + ys;
                                }
                                z_dot[k] = -gamma_alpha[k] * ys;
                            }
                        } else {
                            for zd in z_dot.iter_mut().take(P) {
                                *zd = zero;
                            }
                        }
                        for i in 0..4 {
                            z_dot[P + i] = if *disturbance { gamma_d[i] * s[i] } else { zero };
                        }
                        let mut tau = [zero; 4];
                        for i in 0..4 {
                            // (Y α̂)_i, summed over the columns of Y in order.
                            let mut x = y[i][0] * z[0];
                            for k in 1..P {
                                x = y[i][k] * z[k] + x;
                            }
                            tau[i] = x - kd1[i] * s[i] - z[P + i];
                        }
                        tau
                    }
                    LaneLaw::ComputedTorque { kp, kd } => {
                        let mut a = [zero; 4];
                        for i in 0..4 {
                            let e = eta[i] - eta_d[i];
                            let ed = v[i] - v_d[i];
                            a[i] = a_d[i] - kd[i] * ed - kp[i] * e;
                        }
                        inverse_dynamics(model, trig, nominal, v, v, &a)
                    }
                }
            }

            /// `e, ė, v_r, v̇_r, s` of `laws::sliding`.
            $(#[$isa])*
            #[inline]
            #[allow(clippy::type_complexity)]
            fn sliding(gamma: &V4, eta: &V4, v: &V4, eta_d: &V4, v_d: &V4, a_d: &V4) -> (V4, V4, V4, V4, V4) {
                let zero = Lanes::splat(0.0);
                let (mut e, mut ed, mut vr, mut vr_dot, mut s) =
                    ([zero; 4], [zero; 4], [zero; 4], [zero; 4], [zero; 4]);
                for i in 0..4 {
                    e[i] = eta[i] - eta_d[i];
                    ed[i] = v[i] - v_d[i];
                    vr[i] = v_d[i] - gamma[i] * e[i];
                    vr_dot[i] = a_d[i] - gamma[i] * ed[i];
                    s[i] = v[i] - vr[i];
                }
                (e, ed, vr, vr_dot, s)
            }
        }
    };
}
pub(crate) use control_lanes;
