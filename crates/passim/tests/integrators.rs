//! Convergence order and accuracy of the hand-written integrators.

use approx::assert_abs_diff_eq;
use passim::nalgebra::SVector;
use passim::sim::integrate::{dopri5, rk4_step, Dopri5Settings};
#[path = "support/test_models.rs"]
mod test_models;
use test_models::{HarmonicOscillator, Pendulum, Unicycle};

type V2 = SVector<f64, 2>;

/// Harmonic oscillator ẍ = −ω²x, x(0) = 1, ẋ(0) = 0: x = cos ωt.
fn oscillator(omega: f64) -> impl FnMut(f64, &V2) -> Option<V2> {
    let m = HarmonicOscillator { omega };
    move |t, x| Some(m.rhs(t, x))
}

fn rk4_error(h: f64) -> f64 {
    let m = HarmonicOscillator { omega: 2.0 };
    let t_end = 3.0;
    let n = (t_end / h).round() as usize;
    let mut f = |t: f64, x: &V2| Some(m.rhs(t, x));
    let x0 = V2::new(1.0, 0.5);
    let mut x = x0;
    for k in 0..n {
        x = rk4_step(&mut f, k as f64 * h, &x, h, false).unwrap();
    }
    (x - m.exact(&x0, t_end)).norm()
}

#[test]
fn rk4_has_order_four() {
    let hs = [0.02, 0.01, 0.005, 0.0025];
    let errs: Vec<f64> = hs.iter().map(|h| rk4_error(*h)).collect();
    for w in errs.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!((3.8..4.2).contains(&order), "observed order {order}, errors {errs:?}");
    }
}

#[test]
fn rk4_left_limit_lands_exactly_on_a_switch() {
    // ẋ = 0 before t = 1, 1 from t = 1 on: x(t) = max(0, t − 1) exactly.
    let mut f = |t: f64, _x: &SVector<f64, 1>| Some(SVector::<f64, 1>::new(if t >= 1.0 { 1.0 } else { 0.0 }));
    let h = 0.125;
    let mut x = SVector::<f64, 1>::zeros();
    for k in 0..16 {
        let t = k as f64 * h;
        let switch_next = ((k + 1) as f64 * h - 1.0).abs() < 1e-12;
        x = rk4_step(&mut f, t, &x, h, switch_next).unwrap();
    }
    assert_abs_diff_eq!(x[0], 1.0, epsilon = 1e-14);
}

#[test]
fn dopri5_dense_output_matches_the_exact_solution() {
    let omega = 2.0;
    let mut f = oscillator(omega);
    let settings = Dopri5Settings {
        rtol: 1e-8,
        atol: 1e-10,
        ..Dopri5Settings::default()
    };
    let mut worst = 0.0_f64;
    let mut count = 0;
    let mut obs = |t: f64, x: &V2| {
        worst = worst.max((x[0] - (omega * t).cos()).abs());
        count += 1;
        true
    };
    let stats = dopri5(&mut f, 0.0, V2::new(1.0, 0.0), 5.0, 0.01, &[], &settings, &mut obs).unwrap();
    assert_eq!(count, 501);
    assert!(worst < 1e-6, "dense output error {worst}");
    // Far fewer steps than outputs: most outputs come from the interpolant.
    assert!(stats.accepted < 250, "{stats:?}");
}

#[test]
fn dopri5_error_falls_with_tolerance_at_about_fifth_order() {
    // Step counts grow like tol^(-1/5): tightening the tolerance by 1e3
    // multiplies the step count by about 1e3^(1/5) ≈ 4 (between 2.5 and 6).
    let omega = 2.0;
    let run = |tol: f64| {
        let mut f = oscillator(omega);
        let s = Dopri5Settings {
            rtol: tol,
            atol: tol,
            ..Dopri5Settings::default()
        };
        let mut err = 0.0_f64;
        let mut obs = |t: f64, x: &V2| {
            err = err.max((x[0] - (omega * t).cos()).abs());
            true
        };
        let st = dopri5(&mut f, 0.0, V2::new(1.0, 0.0), 10.0, 0.5, &[], &s, &mut obs).unwrap();
        (st.accepted as f64, err)
    };
    let (n1, e1) = run(1e-6);
    let (n2, e2) = run(1e-9);
    let ratio = n2 / n1;
    assert!((2.5..6.0).contains(&ratio), "step ratio {ratio}");
    assert!(e2 < e1 / 100.0, "errors {e1} {e2}");
}

#[test]
fn dopri5_stops_exactly_at_breakpoints() {
    let mut f = |t: f64, _x: &SVector<f64, 1>| Some(SVector::<f64, 1>::new(if t >= 1.3 { 1.0 } else { 0.0 }));
    let mut last = (0.0, 0.0);
    let mut obs = |t: f64, x: &SVector<f64, 1>| {
        assert_abs_diff_eq!(x[0], (t - 1.3).max(0.0), epsilon = 1e-12);
        last = (t, x[0]);
        true
    };
    dopri5(
        &mut f,
        0.0,
        SVector::<f64, 1>::zeros(),
        2.0,
        0.1,
        &[1.3],
        &Dopri5Settings::default(),
        &mut obs,
    )
    .unwrap();
    assert_abs_diff_eq!(last.0, 2.0, epsilon = 1e-12);
    assert_abs_diff_eq!(last.1, 0.7, epsilon = 1e-12);
}

#[test]
fn rk4_keeps_the_pendulum_energy_and_the_unicycle_on_its_circle() {
    let p = Pendulum { g_over_l: 9.81 };
    let mut f = |t: f64, x: &V2| Some(p.rhs(t, x));
    let mut x = V2::new(2.5, 0.0); // a large swing, far from the linear regime
    let e0 = p.energy(&x);
    for k in 0..10_000 {
        x = rk4_step(&mut f, k as f64 * 1e-3, &x, 1e-3, false).unwrap();
    }
    assert!((p.energy(&x) - e0).abs() < 1e-8 * e0.abs(), "{} vs {e0}", p.energy(&x));

    let u = Unicycle {
        speed: 0.5,
        yaw_rate: 1.2566370614359172,
    };
    let x0 = SVector::<f64, 3>::new(0.0, 0.0, 5.0);
    let mut g = |t: f64, x: &SVector<f64, 3>| Some(u.rhs(t, x));
    let mut y = x0;
    for k in 0..30_000 {
        y = rk4_step(&mut g, k as f64 * 1e-3, &y, 1e-3, false).unwrap();
    }
    assert!(
        (y - u.exact(&x0, 30.0)).norm() < 1e-11,
        "{}",
        (y - u.exact(&x0, 30.0)).norm()
    );
}
