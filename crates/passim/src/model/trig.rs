//! `sin` and `cos` of one angle together, for the hot loop.
//!
//! The simulator evaluates about five `sin_cos` per integrator stage (the heading, both
//! arm angles, the reference and input oscillators); the platform's `libm` spends ~130
//! instructions on each. This is the classic fdlibm construction — Cody–Waite reduction
//! by π/2 and the minimax kernels `__kernel_sin` / `__kernel_cos` (coefficients from
//! fdlibm 5.3) — in about 50, with an error of at most a couple of ulps for |x| < 2²⁰·π/2
//! (tested against `f64::sin_cos` in `tests/trig.rs`). Larger or non-finite arguments
//! fall back to the standard library. Pure IEEE arithmetic (no fused multiply–add), so
//! it gives the same bits on every platform, unlike `libm`.

// The constants are fdlibm's, as published (more digits than an f64 holds).
#![allow(clippy::excessive_precision)]
// Shared with the lane-wise version (`sim/lanes/lane.rs`), which must give the same bits.
#![allow(missing_docs)]

pub(crate) const PIO2_1: f64 = 1.570_796_326_734_125_614_17e0; // first 33 bits of π/2
pub(crate) const PIO2_1T: f64 = 6.077_100_506_506_192_249_32e-11; // π/2 − PIO2_1
pub(crate) const INV_PIO2: f64 = std::f64::consts::FRAC_2_PI;
pub(crate) const LIMIT: f64 = 1_647_099.0; // 2²⁰ · π/2: n stays exact in the reduction

/// Round to nearest by the 1.5·2⁵² trick: `f64::round` is a library call on baseline
/// x86-64, `(x + SHIFT) − SHIFT` is two additions (exact for |x| < 2⁵¹).
pub(crate) const SHIFT: f64 = 6_755_399_441_055_744.0;

pub(crate) const S1: f64 = -1.666_666_666_666_663_243_48e-1;
pub(crate) const S2: f64 = 8.333_333_333_322_489_461_24e-3;
pub(crate) const S3: f64 = -1.984_126_982_985_794_931_34e-4;
pub(crate) const S4: f64 = 2.755_731_370_707_006_767_89e-6;
pub(crate) const S5: f64 = -2.505_076_025_340_686_341_95e-8;
pub(crate) const S6: f64 = 1.589_690_995_211_550_102_21e-10;

pub(crate) const C1: f64 = 4.166_666_666_666_660_190_37e-2;
pub(crate) const C2: f64 = -1.388_888_888_887_410_957_49e-3;
pub(crate) const C3: f64 = 2.480_158_728_947_672_941_78e-5;
pub(crate) const C4: f64 = -2.755_731_435_139_066_330_35e-7;
pub(crate) const C5: f64 = 2.087_572_321_298_174_827_90e-9;
pub(crate) const C6: f64 = -1.135_964_755_778_819_482_65e-11;

#[inline(always)]
fn kernel_sin(x: f64) -> f64 {
    let z = x * x;
    let r = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));
    x + x * z * (S1 + z * r)
}

#[inline(always)]
fn kernel_cos(x: f64) -> f64 {
    let z = x * x;
    let r = z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    w + (((1.0 - w) - hz) + z * r)
}

/// `(sin x, cos x)`.
#[inline]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    if x.is_nan() || x.abs() >= LIMIT {
        return x.sin_cos();
    }
    let n = (x * INV_PIO2 + SHIFT) - SHIFT;
    let y = (x - n * PIO2_1) - n * PIO2_1T;
    let (s, c) = (kernel_sin(y), kernel_cos(y));
    match (n as i64) & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// The hot loop's `sin_cos` against the standard library.
#[cfg(test)]
mod tests {
    use super::sin_cos;

    fn ulps(a: f64, b: f64) -> f64 {
        let scale = b.abs().max(f64::MIN_POSITIVE);
        (a - b).abs() / (scale * f64::EPSILON)
    }

    #[test]
    fn matches_std_within_a_few_ulps_or_1e_16() {
        let mut worst_abs = 0.0_f64;
        let mut worst_ulps = 0.0_f64;
        // Deterministic sweep: dense near zero and the quadrant boundaries, and up to 1e5.
        let mut x = -1.0e5;
        let mut k = 0u64;
        while x < 1.0e5 {
            for arg in [x, x * 1e-3, x * 1e-6] {
                let (s, c) = sin_cos(arg);
                let (s0, c0) = arg.sin_cos();
                worst_abs = worst_abs.max((s - s0).abs()).max((c - c0).abs());
                if s0.abs() > 1e-3 {
                    worst_ulps = worst_ulps.max(ulps(s, s0));
                }
                if c0.abs() > 1e-3 {
                    worst_ulps = worst_ulps.max(ulps(c, c0));
                }
            }
            k += 1;
            x += 0.0137 + 1e-7 * (k % 97) as f64;
        }
        assert!(worst_abs < 3e-16, "absolute error {worst_abs}");
        assert!(worst_ulps < 4.0, "relative error {worst_ulps} ulp");
    }

    #[test]
    fn exact_at_special_points_and_falls_back_outside_the_range() {
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        let (s, c) = sin_cos(std::f64::consts::FRAC_PI_2);
        assert!((s - 1.0).abs() < 1e-16 && c.abs() < 1e-16);
        for x in [1e7, -3e9, 1e300] {
            assert_eq!(sin_cos(x), x.sin_cos());
        }
        let (s, c) = sin_cos(f64::NAN);
        assert!(s.is_nan() && c.is_nan());
        let (s, _) = sin_cos(f64::INFINITY);
        assert!(s.is_nan());
    }
}
