//! [`crate::model::solve_spd`] per lane: the same `LDLᵀ` operations, with the refusal of
//! a numerically singular `D` as a per-lane flag instead of an error.

/// Emits module `solve` (for the instruction set's `super::L` lanes, with the attributes
/// given: its `target_feature`).
macro_rules! solve_lanes {
    ($(#[$isa:meta])*) => {
        /// The lane-wise `LDLᵀ` solve.
        pub(crate) mod solve {
            use super::L;
            use crate::sim::lanes::lane::Lanes;
            use crate::MIN_PIVOT_RATIO;

            /// Solves `D x = rhs` per lane; lane `i` of the flag is `true` where the scalar
            /// solve would refuse `D` (and its `x` is then meaningless).
            $(#[$isa])*
            #[inline(never)]
            pub(crate) fn solve_spd(d: &[[Lanes<L>; 4]; 4], rhs: &[Lanes<L>; 4]) -> ([Lanes<L>; 4], [bool; L]) {
                let (d00, d10, d20, d30) = (d[0][0], d[1][0], d[2][0], d[3][0]);
                let (d11, d21, d31) = (d[1][1], d[2][1], d[3][1]);
                let (d22, d32, d33) = (d[2][2], d[3][2], d[3][3]);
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
                let mut singular = [false; L];
                for (i, bad) in singular.iter_mut().enumerate() {
                    let (mut lo, mut hi) = (f64::INFINITY, 0.0_f64);
                    let mut refused = false;
                    for p in [p0.0[i], p1.0[i], p2.0[i], p3.0[i]] {
                        refused |= p.is_nan() || p <= 0.0 || p.is_infinite();
                        lo = lo.min(p);
                        hi = hi.max(p);
                    }
                    let rcond = lo / hi;
                    *bad = refused || rcond.is_nan() || rcond < MIN_PIVOT_RATIO;
                }
                let i3 = 1.0 / p3;
                let y1 = rhs[1] - l10 * rhs[0];
                let y2 = rhs[2] - l20 * rhs[0] - l21 * y1;
                let y3 = rhs[3] - l30 * rhs[0] - l31 * y1 - l32 * y2;
                let x3 = y3 * i3;
                let x2 = y2 * i2 - l32 * x3;
                let x1 = y1 * i1 - l21 * x2 - l31 * x3;
                let x0 = rhs[0] * i0 - l10 * x1 - l20 * x2 - l30 * x3;
                ([x0, x1, x2, x3], singular)
            }
        }
    };
}
pub(crate) use solve_lanes;
