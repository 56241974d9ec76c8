//! The hot loop's `sin_cos` against the standard library.

use passim::sin_cos;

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
