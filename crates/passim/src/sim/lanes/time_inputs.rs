//! [`TimeInputs::at`] for `L` runs at once.
//!
//! The runs of a sweep share the structure of their inputs (which oscillators feed which
//! signal) and differ only in numbers; then one lane-wise evaluation gives every lane the
//! bits of its own [`TimeInputs::at`]. Runs whose structures differ are evaluated one by
//! one with the scalar code.

use crate::sim::lanes::lane::Lanes;
use crate::sim::time_inputs::{TimeInputs, MAX_HARMONICS};
use crate::N_ALPHA;

/// The inputs of `L` runs at one instant.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LaneSample<const L: usize> {
    /// `η_d`.
    pub(crate) eta: [Lanes<L>; 4],
    /// `v_d`.
    pub(crate) v: [Lanes<L>; 4],
    /// `v̇_d`.
    pub(crate) a: [Lanes<L>; 4],
    /// External torque.
    pub(crate) dist: [Lanes<L>; 4],
    /// The plant's `α`.
    pub(crate) alpha: [Lanes<L>; N_ALPHA],
}

impl<const L: usize> LaneSample<L> {
    /// Lane `i` as the scalar loop's sample (its bits are those of that lane's own
    /// `TimeInputs::at` at the same instant).
    pub(crate) fn lane(&self, i: usize) -> crate::TimeSample {
        let v4 = |x: &[Lanes<L>; 4]| crate::Vector4::from_fn(|k, _| x[k].lane(i));
        crate::TimeSample {
            reference: crate::ReferenceSample {
                eta: v4(&self.eta),
                v: v4(&self.v),
                a: v4(&self.a),
            },
            dist: v4(&self.dist),
            alpha: crate::Alpha::from_fn(|k, _| self.alpha[k].lane(i)),
        }
    }

    /// Per lane: `a` where `mask`, else `b`.
    pub(crate) fn select(mask: [bool; L], a: &Self, b: &Self) -> Self {
        let pick = |x: &[Lanes<L>], y: &[Lanes<L>], k: usize| Lanes::select(mask, x[k], y[k]);
        Self {
            eta: std::array::from_fn(|k| pick(&a.eta, &b.eta, k)),
            v: std::array::from_fn(|k| pick(&a.v, &b.v, k)),
            a: std::array::from_fn(|k| pick(&a.a, &b.a, k)),
            dist: std::array::from_fn(|k| pick(&a.dist, &b.dist, k)),
            alpha: std::array::from_fn(|k| pick(&a.alpha, &b.alpha, k)),
        }
    }
}

/// Per-term numbers of one term list, by lane.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LaneAmplitudes<const L: usize>(pub(crate) [Lanes<L>; MAX_HARMONICS]);

/// The time inputs of `L` runs.
#[derive(Clone, Debug)]
pub(crate) enum LaneTimeInputs<const L: usize> {
    /// Same structure on every lane: evaluated lane-wise (`shape` is lane 0's inputs,
    /// whose structure every lane shares; the numbers are by lane).
    Shared {
        shape: Box<TimeInputs>,
        osc: Box<[(Lanes<L>, Lanes<L>); MAX_HARMONICS]>,
        /// Every oscillator has the same frequency and phase on every lane (a sweep that
        /// varies amplitudes only): then the oscillators' `sin_cos` are evaluated packed,
        /// one oscillator per lane, instead of one lane-wise `sin_cos` per oscillator.
        uniform_osc: bool,
        amplitudes: Box<[LaneAmplitudes<L>; 3]>,
        offsets: [Lanes<L>; 2],
        rates: [Lanes<L>; 2],
        wheel_rates: [Lanes<L>; 2],
        dist_scale: Lanes<L>,
        alpha: [Lanes<L>; N_ALPHA],
    },
    /// Structures differ: each lane on its own.
    PerLane(Vec<TimeInputs>),
}

fn same_structure(a: &TimeInputs, b: &TimeInputs) -> bool {
    let terms_eq = |x: &crate::sim::time_inputs::Terms, y: &crate::sim::time_inputs::Terms| {
        x.len == y.len
            && x.ends == y.ends
            && x.terms[..x.len]
                .iter()
                .zip(&y.terms[..y.len])
                .all(|(s, t)| s.osc == t.osc && s.index == t.index && s.cos == t.cos)
    };
    a.n_osc == b.n_osc
        && a.feeds == b.feeds
        && terms_eq(&a.reference_terms, &b.reference_terms)
        && terms_eq(&a.disturbance_terms, &b.disturbance_terms)
        && terms_eq(&a.alpha_terms, &b.alpha_terms)
        && a.has_dist == b.has_dist
        && a.has_pert == b.has_pert
        && a.dist_start.to_bits() == b.dist_start.to_bits()
        && a.pert_start.to_bits() == b.pert_start.to_bits()
}

impl<const L: usize> LaneTimeInputs<L> {
    /// The inputs of lane `i` are `inputs[i]`.
    pub(crate) fn new(inputs: &[TimeInputs]) -> Self {
        assert_eq!(inputs.len(), L, "one input per lane");
        if !inputs.iter().all(|x| same_structure(&inputs[0], x)) {
            return Self::PerLane(inputs.to_vec());
        }
        let lanes = |f: &dyn Fn(&TimeInputs) -> f64| Lanes(std::array::from_fn(|i| f(&inputs[i])));
        let mut osc = Box::new([(Lanes::splat(0.0), Lanes::splat(0.0)); MAX_HARMONICS]);
        for (k, o) in osc.iter_mut().enumerate().take(inputs[0].n_osc) {
            *o = (lanes(&|x| x.osc[k].0), lanes(&|x| x.osc[k].1));
        }
        let mut amplitudes = Box::new([LaneAmplitudes([Lanes::splat(0.0); MAX_HARMONICS]); 3]);
        for (list, amps) in amplitudes.iter_mut().enumerate() {
            let terms = |x: &TimeInputs| match list {
                0 => x.reference_terms,
                1 => x.disturbance_terms,
                _ => x.alpha_terms,
            };
            for j in 0..terms(&inputs[0]).len {
                amps.0[j] = lanes(&|x| terms(x).terms[j].amplitude);
            }
        }
        let uniform_osc = osc.iter().take(inputs[0].n_osc).all(|(w, phi)| {
            (0..L).all(|i| w.0[i].to_bits() == w.0[0].to_bits() && phi.0[i].to_bits() == phi.0[0].to_bits())
        });
        Self::Shared {
            osc,
            uniform_osc,
            amplitudes,
            offsets: [lanes(&|x| x.offsets[0]), lanes(&|x| x.offsets[1])],
            rates: [lanes(&|x| x.rates[0]), lanes(&|x| x.rates[1])],
            wheel_rates: [lanes(&|x| x.wheel_rates[0]), lanes(&|x| x.wheel_rates[1])],
            dist_scale: lanes(&|x| x.dist_scale),
            alpha: std::array::from_fn(|k| lanes(&|x| x.alpha[k])),
            shape: Box::new(inputs[0].clone()),
        }
    }
}

/// Emits module `inputs`: [`LaneTimeInputs`] at an instant, for the instruction set's
/// `super::L` lanes, with the attributes given (its `target_feature`).
macro_rules! time_inputs_lanes {
    ($(#[$isa:meta])*) => {
        /// The time inputs of `L` runs at an instant.
        pub(crate) mod inputs {
            use super::L;
            use crate::sim::lanes::lane::{sin_cos, Lanes};
            use crate::sim::lanes::time_inputs::{LaneSample, LaneTimeInputs};
            use crate::sim::time_inputs::Terms;
            use crate::N_ALPHA;

            /// A sample of zeros (a buffer for [`at`]).
            pub(crate) fn zero() -> LaneSample<L> {
                let z = [Lanes::splat(0.0); 4];
                LaneSample { eta: z, v: z, a: z, dist: z, alpha: [Lanes::splat(0.0); N_ALPHA] }
            }

            /// The inputs at `t` into `out`: lane `i` has the bits of `inputs[i].at(t)`.
            $(#[$isa])*
            #[inline(never)]
            pub(crate) fn at(inputs: &LaneTimeInputs<L>, t: f64, out: &mut LaneSample<L>) {
                *out = match inputs {
                    LaneTimeInputs::PerLane(each) => {
                        let s: [crate::TimeSample; L] = std::array::from_fn(|i| each[i].at(t));
                        let by = |f: &dyn Fn(&crate::TimeSample) -> f64| Lanes(std::array::from_fn(|i| f(&s[i])));
                        LaneSample {
                            eta: std::array::from_fn(|k| by(&|x| x.reference.eta[k])),
                            v: std::array::from_fn(|k| by(&|x| x.reference.v[k])),
                            a: std::array::from_fn(|k| by(&|x| x.reference.a[k])),
                            dist: std::array::from_fn(|k| by(&|x| x.dist[k])),
                            alpha: std::array::from_fn(|k| by(&|x| x.alpha[k])),
                        }
                    }
                    LaneTimeInputs::Shared {
                        shape,
                        osc,
                        uniform_osc,
                        amplitudes,
                        offsets,
                        rates,
                        wheel_rates,
                        dist_scale,
                        alpha,
                    } => {
                        let sh = &**shape;
                        let dist_on = sh.has_dist && t >= sh.dist_start;
                        let pert_on = sh.has_pert && t >= sh.pert_start;
                        let mut pos = [offsets[0] + rates[0] * t, offsets[1] + rates[1] * t];
                        let mut vel = *rates;
                        let mut acc = [Lanes::splat(0.0); 2];
                        let mut dist = [Lanes::splat(0.0); 4];
                        let mut alpha = *alpha;
                        let starts = |terms: &Terms, i: usize| {
                            if i == 0 {
                                0
                            } else {
                                terms.ends[i - 1] as usize
                            }
                        };
                        let on = |i: usize| {
                            let [r, d, p] = sh.feeds[i];
                            (r, d && dist_on, p && pert_on)
                        };
                        // With the same oscillators on every lane, the arguments of the ones
                        // that are on go one per lane into lane-wise `sin_cos` (lane k of its
                        // result has the bits of the scalar `sin_cos` of argument k).
                        // (At most `PACKED` oscillators, so that the buffers are small.)
                        const PACKED: usize = 8;
                        let pack = *uniform_osc && sh.n_osc <= PACKED;
                        let mut packed = [(0.0, 0.0); PACKED];
                        if pack {
                            let mut args = [0.0; PACKED];
                            let mut which = [0usize; PACKED];
                            let mut n = 0;
                            for i in 0..sh.n_osc {
                                let (r, d, p) = on(i);
                                if r || d || p {
                                    let (w, phi) = osc[i];
                                    args[n] = w.0[0] * t + phi.0[0];
                                    which[n] = i;
                                    n += 1;
                                }
                            }
                            for start in (0..n).step_by(L) {
                                let lanes = Lanes::<L>(std::array::from_fn(|k| if start + k < n { args[start + k] } else { 0.0 }));
                                let (s, c) = sin_cos(lanes);
                                for k in 0..L.min(n - start) {
                                    packed[which[start + k]] = (s.0[k], c.0[k]);
                                }
                            }
                        }
                        for i in 0..sh.n_osc {
                            let (r, d, p) = on(i);
                            if !(r || d || p) {
                                continue;
                            }
                            let (w, phi) = osc[i];
                            let (s, c) = if pack {
                                (Lanes::splat(packed[i].0), Lanes::splat(packed[i].1))
                            } else {
                                sin_cos(w * t + phi)
                            };
                            let list = &sh.reference_terms;
                            for j in starts(list, i)..list.ends[i] as usize {
                                let term = &list.terms[j];
                                let a = amplitudes[0].0[j];
                                let (val, der) = if term.cos {
                                    (a * c, -a * w * s)
                                } else {
                                    (a * s, a * w * c)
                                };
                                let k = term.index as usize;
                                pos[k] = pos[k] + val;
                                vel[k] = vel[k] + der;
                                acc[k] = acc[k] - w * w * val;
                            }
                            if d {
                                let list = &sh.disturbance_terms;
                                for j in starts(list, i)..list.ends[i] as usize {
                                    let term = &list.terms[j];
                                    let value = amplitudes[1].0[j] * if term.cos { c } else { s };
                                    let k = term.index as usize;
                                    dist[k] = dist[k] + *dist_scale * value;
                                }
                            }
                            if p {
                                let list = &sh.alpha_terms;
                                for j in starts(list, i)..list.ends[i] as usize {
                                    let term = &list.terms[j];
                                    if (term.index as usize) < N_ALPHA {
                                        let value = amplitudes[2].0[j] * if term.cos { c } else { s };
                                        let k = term.index as usize;
                                        alpha[k] = alpha[k] + value;
                                    }
                                }
                            }
                        }
                        let [wr, wl] = *wheel_rates;
                        let zero = Lanes::splat(0.0);
                        LaneSample {
                            eta: [wr * t, wl * t, pos[0], pos[1]],
                            v: [wr, wl, vel[0], vel[1]],
                            a: [zero, zero, acc[0], acc[1]],
                            dist,
                            alpha,
                        }
                    }
                };
            }
        }
    };
}
pub(crate) use time_inputs_lanes;
