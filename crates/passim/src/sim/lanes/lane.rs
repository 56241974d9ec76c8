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
    let mut sin = [0.0; L];
    let mut cos = [0.0; L];
    let mut fallback = false;
    for i in 0..L {
        // n + 1.5·2⁵² holds n in the low bits of its mantissa: bits & 3 = n & 3.
        let q = shifted.0[i].to_bits() & 3;
        let (a, b) = if q & 1 == 0 { (s.0[i], c.0[i]) } else { (c.0[i], s.0[i]) };
        sin[i] = if q & 2 == 0 { a } else { -a };
        cos[i] = if (q + 1) & 2 == 0 { b } else { -b };
        // NaN or |x| ≥ LIMIT, without branches (so that the test stays lane-wise).
        fallback |= x.0[i].is_nan() | (x.0[i].abs() >= LIMIT);
    }
    if fallback {
        for i in 0..L {
            if x.0[i].is_nan() || x.0[i].abs() >= LIMIT {
                (sin[i], cos[i]) = x.0[i].sin_cos();
            }
        }
    }
    (Lanes(sin), Lanes(cos))
}
