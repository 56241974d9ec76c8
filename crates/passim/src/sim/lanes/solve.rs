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

            /// Solves `D x = rhs` per lane; lane `i` of the flag is NaN where the scalar
            /// solve would refuse `D` (and its `x` is then meaningless), 0 elsewhere.
            $(#[$isa])*
            #[inline(never)]
            pub(crate) fn solve_spd(d: &[[Lanes<L>; 4]; 4], rhs: &[Lanes<L>; 4]) -> ([Lanes<L>; 4], Lanes<L>) {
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
                // The scalar solve's refusal, lane-wise, as NaN on the refused lanes (0
                // elsewhere): a pivot that is NaN, ≤ 0 or infinite (`0 < p < ∞` is false
                // exactly then), else the ratio of the smallest pivot to the largest below
                // `MIN_PIVOT_RATIO`. With four positive finite pivots, the minimum and
                // maximum by comparisons are exact (the scalar `f64::min`/`max` differ only
                // at NaN, and such a lane is refused anyway), so `lo / hi` is the scalar
                // ratio. Written as comparisons and selections so that it stays in vector
                // registers.
                let pick = |a: Lanes<L>, b: Lanes<L>, smaller: bool| {
                    let mut out = a.0;
                    for i in 0..L {
                        let take_b = if smaller { b.0[i] < a.0[i] } else { b.0[i] > a.0[i] };
                        out[i] = if take_b { b.0[i] } else { a.0[i] };
                    }
                    Lanes(out)
                };
                let lo = pick(pick(pick(p0, p1, true), p2, true), p3, true);
                let hi = pick(pick(pick(p0, p1, false), p2, false), p3, false);
                let rcond = lo / hi;
                let mut singular = [0.0; L];
                for i in 0..L {
                    let ok = |p: Lanes<L>| (p.0[i] > 0.0) & (p.0[i] < f64::INFINITY);
                    let accepted = ok(p0) & ok(p1) & ok(p2) & ok(p3) & (rcond.0[i] >= MIN_PIVOT_RATIO);
                    singular[i] = if accepted { 0.0 } else { f64::NAN };
                }
                let singular = Lanes(singular);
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
