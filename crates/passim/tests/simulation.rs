//! The closed loop on the shipped scenarios: the paper's claims, integrator accuracy,
//! exact tracking, the Lyapunov function, faults and scenario round trips.

use passim::sim::DivergenceReason;
use passim::study::IntegratorName;
use passim::{AnyController, MetricsObserver, Observer, Record, Scenario, Status};

fn load(name: &str) -> Scenario {
    let path = format!("{}/../../scenarios/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    Scenario::from_toml(&text, &path).unwrap()
}

fn records(sc: &Scenario, run: &str) -> (Status, Vec<Record>) {
    let mut out = Vec::new();
    let outcome = sc.simulate(sc.run_index(run).unwrap(), &mut |r: &Record| out.push(*r));
    (outcome.status, out)
}

fn rms(sc: &Scenario, run: &str, window: &str) -> Vec<f64> {
    let mut m = MetricsObserver::new(&sc.metrics.windows);
    let outcome = sc.simulate(sc.run_index(run).unwrap(), &mut m);
    assert_eq!(outcome.status, Status::Completed, "{run}");
    m.stats().into_iter().find(|w| w.window == window).unwrap().rms
}

#[test]
fn apbc_beats_pid_on_every_coordinate_under_disturbance() {
    for file in ["paper.toml", "paper-rigid.toml"] {
        let sc = load(file);
        let pid = rms(&sc, "pid-disturbed", "15-30");
        let apbc = rms(&sc, "apbc-disturbed", "15-30");
        for j in 0..4 {
            assert!(apbc[j] < pid[j], "{file} joint {j}: apbc {} vs pid {}", apbc[j], pid[j]);
        }
    }
}

#[test]
fn adaptation_helps_under_disturbance() {
    let sc = load("paper.toml");
    let pbc = rms(&sc, "pbc-disturbed", "15-30");
    let apbc = rms(&sc, "apbc-disturbed", "15-30");
    for j in 0..4 {
        assert!(apbc[j] < pbc[j], "joint {j}: apbc {} vs pbc {}", apbc[j], pbc[j]);
    }
}

#[test]
fn adaptive_controller_converges_faster_than_pid_without_disturbance() {
    let sc = load("paper.toml");
    let pid = rms(&sc, "pid-nominal", "5-10");
    let apbc = rms(&sc, "apbc-nominal", "5-10");
    for j in 0..4 {
        assert!(apbc[j] < 0.1 * pid[j], "joint {j}: apbc {} vs pid {}", apbc[j], pid[j]);
    }
}

#[test]
fn nominal_and_disturbed_runs_agree_before_the_disturbance() {
    let sc = load("paper.toml");
    let (_, a) = records(&sc, "apbc-nominal");
    let (_, b) = records(&sc, "apbc-disturbed");
    let start = sc.disturbance.start;
    for (x, y) in a.iter().zip(&b).filter(|(x, _)| x.t < start) {
        assert_eq!(x.eta, y.eta, "t = {}", x.t);
    }
    let after = a.iter().zip(&b).find(|(x, _)| x.t > start + 0.5).unwrap();
    assert!((after.0.eta - after.1.eta).norm() > 1e-6);
}

#[test]
fn rk4_at_one_millisecond_matches_dormand_prince_on_the_paper_study() {
    for file in ["paper.toml", "paper-rigid.toml"] {
        let sc = load(file);
        let mut dp = sc.clone();
        dp.simulation.integrator = IntegratorName::Dopri5;
        dp.simulation.rtol = 1e-11;
        dp.simulation.atol = 1e-12;
        dp.validate("dopri5 twin").unwrap();
        for run in ["pid-disturbed", "apbc-disturbed", "pbc-nominal"] {
            let mut half = sc.clone();
            half.simulation.step /= 2.0;
            let (s1, a) = records(&sc, run);
            let (s2, b) = records(&dp, run);
            let (_, c) = records(&half, run);
            assert_eq!(s1, Status::Completed);
            assert_eq!(s2, Status::Completed);
            assert_eq!(a.len(), b.len());
            let gap = |x: &[Record], f: fn(&Record) -> passim::Vector4| {
                x.iter().zip(&b).map(|(p, q)| (f(p) - f(q)).amax()).fold(0.0, f64::max)
            };
            assert!(a.iter().zip(&b).all(|(x, y)| (x.t - y.t).abs() < 1e-9));
            let (eta_h, eta_h2) = (gap(&a, |r| r.eta), gap(&c, |r| r.eta));
            let (v_h, v_h2) = (gap(&a, |r| r.v), gap(&c, |r| r.v));
            assert!(eta_h < 1e-6, "{file} {run}: η differs by {eta_h} rad");
            assert!(v_h < 1e-4, "{file} {run}: v differs by {v_h} rad/s");
            // Fourth order: halving the step divides the gap by about 16.
            if eta_h > 1e-8 {
                let ratio = eta_h / eta_h2;
                assert!(
                    (10.0..24.0).contains(&ratio),
                    "{file} {run}: ratio {ratio} ({eta_h}, {eta_h2})"
                );
            }
            assert!(v_h2 < v_h || v_h < 1e-8, "{file} {run}: {v_h} {v_h2}");
        }
    }
}

#[test]
fn pbc_with_the_exact_model_and_zero_initial_error_tracks_exactly() {
    for file in ["paper.toml", "paper-rigid.toml"] {
        let mut sc = load(file);
        let r0 = sc
            .reference
            .sample(0.0, sc.reference.wheel_rates(&sc.model.params.geometry()));
        sc.initial.q[3] = r0.eta[2];
        sc.initial.q[4] = r0.eta[3];
        sc.initial.v = r0.v.into();
        let (status, recs) = records(&sc, "pbc-nominal");
        assert_eq!(status, Status::Completed);
        let worst = recs.iter().map(|r| r.error().amax()).fold(0.0, f64::max);
        assert!(worst < 1e-9, "{file}: max |e| = {worst}");
    }
}

#[test]
fn lyapunov_function_never_increases_for_pbc_on_the_nominal_plant() {
    for file in ["paper.toml", "paper-rigid.toml"] {
        let sc = load(file);
        let (_, recs) = records(&sc, "pbc-nominal");
        let v: Vec<f64> = recs.iter().map(|r| r.lyapunov.unwrap()).collect();
        assert!(v[0] > 1.0, "V(0) = {}", v[0]);
        for (k, w) in v.windows(2).enumerate() {
            assert!(
                w[1] <= w[0] + 1e-12 * v[0],
                "{file}: V rises at sample {k}: {} -> {}",
                w[0],
                w[1]
            );
        }
        assert!(*v.last().unwrap() < 1e-12 * v[0]);
    }
}

#[test]
fn apbc_lyapunov_function_never_increases_without_disturbance() {
    let sc = load("paper.toml");
    let (_, recs) = records(&sc, "apbc-nominal");
    let v: Vec<f64> = recs.iter().map(|r| r.lyapunov.unwrap()).collect();
    for (k, w) in v.windows(2).enumerate() {
        assert!(
            w[1] <= w[0] + 1e-12 * v[0],
            "V rises at sample {k}: {} -> {}",
            w[0],
            w[1]
        );
    }
}

#[test]
fn sampled_data_control_approaches_continuous_time_as_the_period_shrinks() {
    let sc = load("paper.toml");
    let (_, cont) = records(&sc, "apbc-disturbed");
    let mut diffs = Vec::new();
    for period in [0.004, 0.002, 0.001] {
        let mut s = sc.clone();
        s.simulation.sample_period = period;
        s.validate("sampled").unwrap();
        let (status, rec) = records(&s, "apbc-disturbed");
        assert_eq!(status, Status::Completed);
        let d = cont
            .iter()
            .zip(&rec)
            .map(|(a, b)| (a.eta - b.eta).amax())
            .fold(0.0, f64::max);
        diffs.push(d);
    }
    assert!(diffs[0] > diffs[1] && diffs[1] > diffs[2], "{diffs:?}");
    assert!(diffs[2] < 1e-2, "{diffs:?}");
}

#[test]
fn a_diverging_run_stops_with_its_time_and_keeps_finite_records() {
    let mut sc = load("paper.toml");
    for h in sc.disturbance.tau_r.iter_mut() {
        h.amplitude = 1e9;
    }
    let (status, recs) = records(&sc, "pid-disturbed");
    match status {
        Status::Diverged { t, reason } => {
            assert!(t > sc.disturbance.start && t < sc.simulation.horizon, "t = {t}");
            assert!(matches!(
                reason,
                DivergenceReason::Bound { .. } | DivergenceReason::NonFinite
            ));
        }
        other => panic!("expected divergence, got {other:?}"),
    }
    assert!(!recs.is_empty());
    assert!(recs.iter().all(|r| r.eta.iter().all(|v| v.is_finite())));
}

#[test]
fn a_singular_inertia_is_reported() {
    let mut sc = load("paper.toml");
    // From t = 10 s on, m_p = 12 − 30 cos(2πt/5) = −18 kg at once: D is indefinite.
    sc.perturbation.m_p[0].amplitude = -30.0;
    sc.perturbation.m_p[0].wave = passim::sim::Wave::Cos;
    let (status, _) = records(&sc, "pbc-disturbed");
    match status {
        Status::Diverged { t, reason } => {
            assert!((t - sc.perturbation.start).abs() < 2.0 * sc.simulation.step, "t = {t}");
            assert_eq!(reason, DivergenceReason::SingularInertia);
        }
        other => panic!("expected a singular inertia, got {other:?}"),
    }
}

#[test]
fn same_scenario_gives_identical_records() {
    let sc = load("paper.toml");
    let (_, a) = records(&sc, "apbc-disturbed");
    let (_, b) = records(&sc, "apbc-disturbed");
    assert_eq!(a, b);
}

#[test]
fn scenario_round_trips_through_toml() {
    for file in ["paper.toml", "paper-rigid.toml"] {
        let sc = load(file);
        let text = sc.to_toml();
        let back = Scenario::from_toml(&text, "round trip").unwrap();
        assert_eq!(sc, back, "{file}");
    }
}

#[test]
fn scenario_errors_name_the_key_and_range() {
    let base = std::fs::read_to_string(format!("{}/../../scenarios/paper.toml", env!("CARGO_MANIFEST_DIR"))).unwrap();
    let cases = [
        ("step = 0.001", "step = -0.001", "simulation.step"),
        ("m_p = 12.0", "m_p = 0.0", "model.params.m_p"),
        ("I_1 = 0.12", "I_1 = -0.12", "model.params.I_1"),
        (
            "output_interval = 0.01",
            "output_interval = 0.0001",
            "simulation.output_interval",
        ),
        ("horizon = 30.0", "horizon = nan", "simulation.horizon"),
        (
            "kd1 = [20.0, 20.0, 20.0, 20.0] }",
            "kd1 = [20.0, -20.0, 20.0, 20.0] }",
            "kd1[1]",
        ),
        ("integrator = \"rk4\"", "integrator = \"euler\"", "euler"),
        ("name = \"paper\"            #", "name = \"flat\"            #", "flat"),
        ("type = \"pid\"", "type = \"lqr\"", "lqr"),
        (
            "divergence_bound = 1.0e6",
            "divergence_bound = 1.0e6\nextra_key = 1",
            "extra_key",
        ),
        ("kp = [35.0, 35.0, 35.0, 35.0]", "kp = [35.0, 35.0, 35.0]", "kp"),
    ];
    for (from, to, expect) in cases {
        assert!(base.contains(from), "{from}");
        let text = base.replacen(from, to, 1);
        let err = Scenario::from_toml(&text, "bad.toml").unwrap_err().to_string();
        assert!(err.starts_with("bad.toml"), "{err}");
        assert!(err.contains(expect), "{to}: {err}");
    }
}

#[test]
fn every_shipped_controller_type_parses() {
    let sc = load("paper.toml");
    let kinds: Vec<&str> = sc
        .runs
        .iter()
        .map(|r| match r.controller {
            AnyController::Pid(_) => "pid",
            AnyController::Pbc(_) => "pbc",
            AnyController::Apbc(_) => "apbc",
            AnyController::ComputedTorque(_) => "ct",
            _ => "other",
        })
        .collect();
    assert_eq!(kinds, ["pid", "pbc", "apbc", "pid", "pbc", "apbc"]);
}

#[test]
fn observers_see_every_output_time_once() {
    let sc = load("paper.toml");
    struct Count(usize, f64);
    impl Observer for Count {
        fn observe(&mut self, r: &Record) {
            assert!(r.t >= self.1);
            self.0 += 1;
            self.1 = r.t;
        }
    }
    let mut c = Count(0, -1.0);
    sc.simulate(0, &mut c);
    assert_eq!(c.0, 3001);
    assert!((c.1 - 30.0).abs() < 1e-9);
}

#[test]
fn computed_torque_tracks_exactly_on_the_nominal_plant_and_leaves_an_error_under_disturbance() {
    let mut sc = load("paper-rigid.toml");
    let ct: AnyController = toml::from_str::<toml::Table>(
        "type = \"computed-torque\"\nkp = [100.0, 100.0, 100.0, 100.0]\nkd = [20.0, 20.0, 20.0, 20.0]",
    )
    .unwrap()
    .try_into()
    .unwrap();
    for run in sc.runs.iter_mut().filter(|r| r.name.starts_with("pbc")) {
        run.controller = ct.clone();
    }
    // The figures of the passivity-based state (V(t)) cannot show computed-torque runs.
    sc.figures.retain(|f| f.kind.controllers().is_none());
    sc.validate("computed torque").unwrap();
    // Nominal: the error obeys ë + kd ė + kp e = 0, so it decays like e^{-10 t}.
    let nominal = rms(&sc, "pbc-nominal", "15-30");
    assert!(nominal.iter().all(|e| *e < 1e-9), "{nominal:?}");
    // Disturbed: no integral action and no estimate, so a bounded error remains.
    let disturbed = rms(&sc, "pbc-disturbed", "15-30");
    assert!(disturbed.iter().all(|e| *e > 1e-3 && *e < 1.0), "{disturbed:?}");
}

#[test]
fn the_divergence_bound_spares_what_grows_by_design() {
    // With a bound of 10 the wheel angles pass 10 rad at about 1.23 s and the base
    // drives far along its path: neither is a divergence. The largest rate and
    // tracking error of every paper run stay below 10.
    let mut sc = load("paper.toml");
    sc.simulation.divergence_bound = 10.0;
    sc.validate("bound 10").unwrap();
    for run in &sc.runs {
        let (status, recs) = records(&sc, &run.name);
        assert_eq!(status, Status::Completed, "{}", run.name);
        let last = recs.last().unwrap();
        assert!(
            last.eta[0].abs() > 10.0,
            "{}: the wheel angle {}",
            run.name,
            last.eta[0]
        );
    }
}

#[test]
fn a_bounded_quantity_beyond_the_bound_is_named_with_its_value() {
    // A bound below the reference wheel rate: ωr crosses it in the first steps.
    let mut sc = load("paper.toml");
    let wheel_rate = sc.reference.wheel_rates(&sc.model.params.geometry())[0];
    sc.simulation.divergence_bound = 0.5 * wheel_rate;
    sc.validate("bound below the wheel rate").unwrap();
    let (status, _) = records(&sc, "pid-nominal");
    let Status::Diverged { t, reason } = status else {
        panic!("expected divergence, got {status:?}")
    };
    assert!(t < 1.0, "t = {t}");
    match reason {
        DivergenceReason::Bound { quantity, value, bound } => {
            assert_eq!(quantity, passim::sim::Bounded::Rate(0), "{reason}");
            assert!(value.abs() > bound && bound == 0.5 * wheel_rate, "{reason}");
            let text = reason.to_string();
            assert!(
                text.starts_with("ωr = ") && text.contains("exceeded the divergence bound"),
                "{text}"
            );
        }
        other => panic!("expected the bound, got {other:?}"),
    }
}
