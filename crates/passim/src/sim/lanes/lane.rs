//! `Lanes<L>`: `L` independent `f64`s operated on element-wise, so that one instruction
//! stream advances `L` independent runs (LLVM turns the fixed-size loops into SIMD
//! instructions of the target it compiles for).
//!
//! Every operation is the IEEE operation of `f64` applied to each lane: no fused
//! multiply–add, no reassociation, so lane `i` of any expression has exactly the bits
//! of the same expression in `f64` on lane `i` of its inputs.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// `L` independent `f64` values.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(transparent)]
pub(crate) struct Lanes<const L: usize>(pub(crate) [f64; L]);

impl<const L: usize> Lanes<L> {
    /// Every lane `x`.
    #[cfg_attr(not(debug_assertions), inline(always))]
    pub(crate) fn splat(x: f64) -> Self {
        Self([x; L])
    }

    /// Lane `i`.
    #[cfg_attr(not(debug_assertions), inline(always))]
    pub(crate) fn lane(&self, i: usize) -> f64 {
        self.0[i]
    }

    #[cfg_attr(not(debug_assertions), inline(always))]
    fn map(self, f: impl Fn(f64) -> f64) -> Self {
        let mut out = self.0;
        for x in out.iter_mut() {
            *x = f(*x);
        }
        Self(out)
    }

    #[cfg_attr(not(debug_assertions), inline(always))]
    fn zip(self, other: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        let mut out = self.0;
        for (x, y) in out.iter_mut().zip(other.0) {
            *x = f(*x, y);
        }
        Self(out)
    }

    /// `1 / x` per lane (what `f64::recip` computes).
    #[cfg_attr(not(debug_assertions), inline(always))]
    #[allow(dead_code)] // the generated code may use it
    pub(crate) fn recip(self) -> Self {
        self.map(|x| 1.0 / x)
    }

    /// `x.powi(n)` per lane, by `f64::powi` itself.
    #[cfg_attr(not(debug_assertions), inline(always))]
    pub(crate) fn powi(self, n: i32) -> Self {
        self.map(|x| x.powi(n))
    }

    /// `√x` per lane.
    #[cfg_attr(not(debug_assertions), inline(always))]
    #[allow(dead_code)] // the generated code may use it
    pub(crate) fn sqrt(self) -> Self {
        self.map(f64::sqrt)
    }

    /// `|x|` per lane.
    #[cfg_attr(not(debug_assertions), inline(always))]
    pub(crate) fn abs(self) -> Self {
        self.map(f64::abs)
    }

    /// Per lane: `x` where `mask`, else `other`.
    #[cfg_attr(not(debug_assertions), inline(always))]
    pub(crate) fn select(mask: [bool; L], x: Self, other: Self) -> Self {
        let mut out = other.0;
        for i in 0..L {
            if mask[i] {
                out[i] = x.0[i];
            }
        }
        Self(out)
    }
}

impl<const L: usize> Lanes<L> {
    /// Whether any lane is NaN (without an exit per lane, so that it stays one vector
    /// comparison).
    #[cfg_attr(not(debug_assertions), inline(always))]
    pub(crate) fn any_nan(self) -> bool {
        let mut any = false;
        for i in 0..L {
            any |= self.0[i].is_nan();
        }
        any
    }

    /// Per lane: whether it is NaN.
    #[cfg_attr(not(debug_assertions), inline(always))]
    pub(crate) fn is_nan(self) -> [bool; L] {
        let mut out = [false; L];
        for (o, x) in out.iter_mut().zip(self.0) {
            *o = x.is_nan();
        }
        out
    }
}

/// Per lane, NaN exactly where one of `values` is not finite (`x · 0` is NaN for ±∞ and
/// NaN and ±0 otherwise, and a sum with a NaN is NaN): a test of every value that costs
/// two vector operations each, with no per-lane branch.
#[cfg_attr(not(debug_assertions), inline(always))]
pub(crate) fn non_finite_probe<const L: usize>(values: &[Lanes<L>]) -> Lanes<L> {
    // Four partial sums, so that the test is not one long chain of additions.
    let mut acc = [Lanes::splat(0.0); 4];
    for (j, v) in values.iter().enumerate() {
        acc[j % 4] = acc[j % 4] + *v * 0.0;
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3])
}

impl<const L: usize> From<f64> for Lanes<L> {
    #[cfg_attr(not(debug_assertions), inline(always))]
    fn from(x: f64) -> Self {
        Self::splat(x)
    }
}

macro_rules! binary {
    ($trait:ident, $method:ident, $op:tt) => {
        impl<const L: usize> $trait for Lanes<L> {
            type Output = Self;
            #[cfg_attr(not(debug_assertions), inline(always))]
            fn $method(self, rhs: Self) -> Self {
                self.zip(rhs, |a, b| a $op b)
            }
        }
        impl<const L: usize> $trait<f64> for Lanes<L> {
            type Output = Self;
            #[cfg_attr(not(debug_assertions), inline(always))]
            fn $method(self, rhs: f64) -> Self {
                self.map(|a| a $op rhs)
            }
        }
        impl<const L: usize> $trait<Lanes<L>> for f64 {
            type Output = Lanes<L>;
            #[cfg_attr(not(debug_assertions), inline(always))]
            fn $method(self, rhs: Lanes<L>) -> Lanes<L> {
                rhs.map(|b| self $op b)
            }
        }
    };
}

binary!(Add, add, +);
binary!(Sub, sub, -);
binary!(Mul, mul, *);
binary!(Div, div, /);

impl<const L: usize> Neg for Lanes<L> {
    type Output = Self;
    #[cfg_attr(not(debug_assertions), inline(always))]
    fn neg(self) -> Self {
        self.map(|a| -a)
    }
}

/// [`crate::ArmTrig`] per lane.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LaneTrig<const L: usize> {
    pub(crate) s1: Lanes<L>,
    pub(crate) c1: Lanes<L>,
    pub(crate) s2: Lanes<L>,
    pub(crate) c2: Lanes<L>,
}

impl<const L: usize> LaneTrig<L> {
    /// [`crate::ArmTrig::new`] per lane.
    #[cfg_attr(not(debug_assertions), inline(always))]
    pub(crate) fn new(theta1: Lanes<L>, theta2: Lanes<L>) -> Self {
        let (s1, c1) = sin_cos(theta1);
        let (s2, c2) = sin_cos(theta2);
        Self { s1, c1, s2, c2 }
    }
}

/// [`crate::Geometry`] per lane.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LaneGeometry<const L: usize> {
    pub(crate) r: Lanes<L>,
    pub(crate) d: Lanes<L>,
    pub(crate) l1: Lanes<L>,
    pub(crate) l2: Lanes<L>,
    pub(crate) g: Lanes<L>,
    /// `1 / d`, made once (the generated dynamics use it at every call).
    pub(crate) inv_d: Lanes<L>,
    /// `d⁻²` (`powi(-2)`), made once.
    pub(crate) inv_d2: Lanes<L>,
}

impl<const L: usize> LaneGeometry<L> {
    /// Lane `i` holds `geometry[i]`.
    pub(crate) fn new(geometry: [crate::Geometry; L]) -> Self {
        let field = |f: fn(&crate::Geometry) -> f64| Lanes(geometry.map(|g| f(&g)));
        Self {
            r: field(|g| g.r),
            d: field(|g| g.d),
            l1: field(|g| g.l1),
            l2: field(|g| g.l2),
            g: field(|g| g.g),
            inv_d: field(|g| g.d.recip()),
            inv_d2: field(|g| g.d.powi(-2)),
        }
    }
}

/// [`crate::sin_cos`] (`model/trig.rs`) per lane, with the same operations: lanes outside
/// its reduction range (or NaN) take the same standard-library fallback.
#[cfg_attr(not(debug_assertions), inline(always))]
pub(crate) fn sin_cos<const L: usize>(x: Lanes<L>) -> (Lanes<L>, Lanes<L>) {
    use crate::model::trig::{C1, C2, C3, C4, C5, C6, INV_PIO2, LIMIT, PIO2_1, PIO2_1T, S1, S2, S3, S4, S5, S6, SHIFT};
    let shifted = x * INV_PIO2 + SHIFT;
    let n = shifted - SHIFT;
    let y = (x - n * PIO2_1) - n * PIO2_1T;
    let z = y * y;
    let r = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));
    let s = y + y * z * (S1 + z * r);
    let rc = z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    let c = w + (((1.0 - w) - hz) + z * rc);
    // The quadrant's swap and signs as bit operations on every lane (no branch per lane,
    // so the compiler keeps it in vector registers): n + 1.5·2⁵² holds n in the low bits
    // of its mantissa, so `bits & 3 = n & 3`; negating a double flips its sign bit.
    let mut sin = [0.0; L];
    let mut cos = [0.0; L];
    let mut fallback = [false; L];
    for i in 0..L {
        let q = shifted.0[i].to_bits() & 3;
        let swap = 0u64.wrapping_sub(q & 1);
        let (sb, cb) = (s.0[i].to_bits(), c.0[i].to_bits());
        let a = (sb & !swap) | (cb & swap);
        let b = (cb & !swap) | (sb & swap);
        sin[i] = f64::from_bits(a ^ ((q & 2) << 62));
        cos[i] = f64::from_bits(b ^ (((q + 1) & 2) << 62));
        // NaN or |x| ≥ LIMIT, without branches (so that the test stays lane-wise).
        fallback[i] = x.0[i].is_nan() | (x.0[i].abs() >= LIMIT);
    }
    if fallback.iter().any(|f| *f) {
        for i in 0..L {
            if fallback[i] {
                (sin[i], cos[i]) = x.0[i].sin_cos();
            }
        }
    }
    (Lanes(sin), Lanes(cos))
}
