//! Metrics come from the integration steps: they do not change with the output rate,
//! for RK4, sampled-data control and Dormand–Prince; and the quadrature is the stated one.

use passim::sim::StepPoint;
use passim::study::{IntegratorName, Settling, SettlingObserver, WindowStats};
use passim::{MetricsObserver, Observer, Scenario, Status, Vector4, Window};

fn load(name: &str) -> Scenario {
    let path = format!("{}/../../scenarios/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    Scenario::from_toml(&text, &path).unwrap()
}

fn metrics(sc: &Scenario, run: &str) -> (Vec<WindowStats>, f64) {
    let mut m = MetricsObserver::new(&sc.metrics.windows);
    let outcome = sc.simulate(sc.run_index(run).unwrap(), &mut m);
    assert_eq!(outcome.status, Status::Completed, "{run}");
    (m.stats(), m.effort())
}

/// Same run, rows every 10 ms and every 1 s (and 0.7 s, which does not divide the
/// horizon): every metric bit-identical, because the steps are the same steps.
fn assert_invariant(mut sc: Scenario, label: &str) {
    sc.simulation.output_interval = 0.01;
    sc.validate(label).unwrap();
    for run in ["pid-disturbed", "apbc-disturbed"] {
        let reference = metrics(&sc, run);
        assert!(reference
            .0
            .iter()
            .all(|w| w.rms.iter().all(|v| v.is_finite() && *v > 0.0)));
        for interval in [1.0, 0.7] {
            let mut other = sc.clone();
            other.simulation.output_interval = interval;
            other.validate(label).unwrap();
            let m = metrics(&other, run);
            assert_eq!(
                m, reference,
                "{label} {run}: output_interval {interval} changed the metrics"
            );
        }
    }
}

#[test]
fn rk4_metrics_do_not_depend_on_the_output_interval() {
    let mut sc = load("paper.toml");
    sc.simulation.horizon = 20.0;
    sc.metrics.windows[2].end = 20.0;
    assert_invariant(sc, "rk4");
}

#[test]
fn sampled_data_metrics_do_not_depend_on_the_output_interval() {
    let mut sc = load("paper.toml");
    sc.simulation.horizon = 20.0;
    sc.metrics.windows[2].end = 20.0;
    sc.simulation.sample_period = 0.005;
    assert_invariant(sc, "zoh");
}

#[test]
fn dopri5_metrics_do_not_depend_on_the_output_interval() {
    let mut sc = load("paper.toml");
    sc.simulation.horizon = 20.0;
    sc.metrics.windows[2].end = 20.0;
    sc.simulation.integrator = IntegratorName::Dopri5;
    sc.simulation.rtol = 1e-7;
    sc.simulation.atol = 1e-10;
    assert_invariant(sc, "dopri5");
}

/// The paper's PID: θ1's RMS over [15, 30] s was 0.391 from rows every 10 ms and 0.414
/// from rows every 1 s; from the steps it is one number.
#[test]
fn pid_theta1_rms_is_one_number() {
    let mut sc = load("paper.toml");
    let a = metrics(&sc, "pid-nominal").0[2].rms[2];
    sc.simulation.output_interval = 1.0;
    let b = metrics(&sc, "pid-nominal").0[2].rms[2];
    assert_eq!(a, b);
    assert!((a - 0.3907).abs() < 5e-4, "{a}");
}

fn point(t: f64, e: f64) -> StepPoint {
    StepPoint {
        t,
        error: Vector4::new(e, -e, 2.0 * e, 0.0),
        effort: t,
    }
}

fn window(name: &str, start: f64, end: f64) -> Window {
    Window {
        name: name.into(),
        start,
        end,
        closed: false,
    }
}

/// e² linear in t is integrated exactly by the trapezoidal rule, also over windows
/// whose ends fall inside a step: RMS over [a, b] of e = √t is √((a + b)/2).
#[test]
fn trapezoid_over_steps_clipped_to_the_window() {
    let windows = [window("a", 0.25, 0.85), window("b", 0.0, 1.0), window("late", 2.0, 3.0)];
    let mut m = MetricsObserver::new(&windows);
    // Uneven steps, as Dormand–Prince takes them.
    let times = [0.0, 0.1, 0.3, 0.33, 0.6, 0.9, 1.0];
    for &t in &times {
        m.observe_step(&point(t, t.sqrt()));
    }
    let st = m.stats();
    let close = |a: f64, b: f64| (a - b).abs() < 1e-14;
    assert!(close(st[0].rms[0], (0.55f64).sqrt()), "{:?}", st[0]);
    assert!(close(st[0].rms[2], 2.0 * (0.55f64).sqrt()), "{:?}", st[0]);
    assert!(close(st[0].covered, 0.6));
    // The max is over the step points inside: 0.3, 0.33, 0.6 (not the window's end 0.85).
    assert!(close(st[0].max_abs[0], (0.6f64).sqrt()));
    assert_eq!(st[0].steps, 3);
    assert!(close(st[1].rms[0], (0.5f64).sqrt()));
    assert_eq!(st[1].steps, 6, "[0, 1) leaves out t = 1");
    assert_eq!(st[1].rms[3], 0.0);
    // A window the run never reached has no data.
    assert!(st[2].rms.iter().chain(&st[2].max_abs).all(|v| v.is_nan()));
    assert_eq!((st[2].steps, st[2].covered), (0, 0.0));
    assert_eq!(m.effort(), 1.0);
}

/// The settling observer on the paper scenario: APBC settles within 0.7 s; PID does
/// not settle θ1 (it never enters the band for good), and θr — which leaves the band
/// periodically — is not settled either, whatever the horizon.
#[test]
fn settling_on_the_paper_scenario() {
    let sc = load("paper.toml");
    let rep = sc.report.clone().unwrap();
    let settle = |sc: &Scenario, run: &str| {
        let (tolerance, dwell) = rep.settling().unwrap();
        let mut s = SettlingObserver::new(tolerance, dwell);
        assert_eq!(
            sc.simulate(sc.run_index(run).unwrap(), &mut s).status,
            Status::Completed
        );
        s.settling()
    };
    let apbc = settle(&sc, "apbc-nominal");
    for (j, s) in apbc.iter().enumerate() {
        let t = s.time().unwrap_or_else(|| panic!("apbc coordinate {j}: {s:?}"));
        assert!(t < 0.7, "apbc coordinate {j} settles at {t}");
    }
    for horizon in [27.6, 30.0] {
        let mut short = sc.clone();
        short.simulation.horizon = horizon;
        let pid = settle(&short, "pid-nominal");
        assert!(
            pid.iter().all(|s| matches!(s, Settling::NotSettled { .. })),
            "horizon {horizon}: {pid:?}"
        );
    }
}

/// The dwell is a positive time; one as long as the horizon is allowed (nothing can
/// settle then, and the report says so).
#[test]
fn settle_dwell_is_validated() {
    let path = format!("{}/../../scenarios/paper.toml", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains("settle_dwell = 5.0"));
    let with = |v: &str| {
        Scenario::from_toml(
            &text.replace("settle_dwell = 5.0", &format!("settle_dwell = {v}")),
            "p.toml",
        )
    };
    for bad in ["0.0", "-1.0", "nan", "inf"] {
        let e = with(bad).unwrap_err().to_string();
        assert!(
            e.contains("`report.settle_dwell`") && e.contains("a finite number > 0"),
            "{bad}: {e}"
        );
    }
    assert!(with("30.0").is_ok());
    // Without the key, the default of 5 s.
    let sc = Scenario::from_toml(&text.replace("settle_dwell = 5.0", ""), "p.toml").unwrap();
    assert_eq!(sc.report.unwrap().dwell(), 5.0);
}
