//! The robot as it really is: actuator limits, friction, sensors and robust adaptation, in
//! the closed loop and in the scenario's validation.

use passim::control::{ControlInput, Robust};
use passim::model::{Alpha, ArmTrig};
use passim::sim::{ReferenceSample, SaturationObserver};
use passim::study::table;
use passim::{AdaptivePassivity, AnyController, Controller, MobileManipulator, Scenario, Status, Vector4, Vector5};

fn paper_text() -> String {
    std::fs::read_to_string(format!("{}/../../scenarios/paper.toml", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

/// The paper's scenario with `extra` merged in (tables replaced key by key), shortened to
/// `horizon` with its metric windows clipped.
fn paper_with(extra: &str, horizon: f64) -> Result<Scenario, String> {
    let mut base: toml::Table = paper_text().parse().unwrap();
    let fragment: toml::Table = extra.parse().unwrap();
    for (k, v) in fragment {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(f)) => b.extend(f),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
    let mut sc: Scenario = toml::from_str(&toml::to_string(&base).unwrap()).map_err(|e| e.to_string())?;
    sc.simulation.horizon = horizon;
    for w in &mut sc.metrics.windows {
        w.start = w.start.min(horizon / 2.0);
        w.end = w.end.min(horizon);
    }
    // Inputs switch on before the end (at half the horizon, on a step).
    let half = (horizon / 2.0 / sc.simulation.step).round() * sc.simulation.step;
    sc.disturbance.start = sc.disturbance.start.min(half);
    sc.perturbation.start = sc.perturbation.start.min(half);
    sc.report = None;
    sc.figures.clear();
    sc.validate("paper.toml").map_err(|e| e.to_string())?;
    Ok(sc)
}

fn records(sc: &Scenario, run: &str) -> (Vec<passim::Record>, Status) {
    let mut out = Vec::new();
    let outcome = sc.simulate(sc.run_index(run).unwrap(), &mut |r: &passim::Record| out.push(*r));
    (out, outcome.status)
}

fn switch_on(sc: &mut Scenario, actuators: bool, friction: bool, sensors: bool) {
    for r in &mut sc.runs {
        r.actuators = actuators;
        r.friction = friction;
        r.sensors = sensors;
    }
}

const LIMITS: [f64; 4] = [6.0, 6.0, 40.0, 20.0];

#[test]
fn the_applied_torque_never_exceeds_its_limit() {
    for sample_period in [0.0, 0.002] {
        let mut sc = paper_with("[actuators]\nlimit = [6.0, 6.0, 40.0, 20.0]\n", 12.0).unwrap();
        sc.simulation.sample_period = sample_period;
        switch_on(&mut sc, true, false, false);
        sc.validate("t").unwrap();
        for run in ["pid-disturbed", "apbc-disturbed"] {
            let (recs, status) = records(&sc, run);
            assert_eq!(status, Status::Completed, "{run}");
            let mut limited = 0;
            for r in &recs {
                let cmd = r.tau_cmd.expect("limited runs record their command");
                for i in 0..4 {
                    assert!(r.tau[i].abs() <= LIMITS[i], "{run} t = {}: {}", r.t, r.tau[i]);
                    if cmd[i] != r.tau[i] {
                        limited += 1;
                        assert_eq!(r.tau[i].abs(), LIMITS[i]);
                        assert_eq!(r.tau[i].signum(), cmd[i].signum());
                    } else {
                        assert!(cmd[i].abs() <= LIMITS[i]);
                    }
                }
            }
            assert!(limited > 0, "{run}: the limits never act, the test would prove nothing");
            let mut sat = SaturationObserver::new(&LIMITS);
            sc.simulate(sc.run_index(run).unwrap(), &mut sat);
            assert!(sat.time_limited().iter().any(|t| *t > 0.0));
            // Without a rate limit every limited instant is a saturated one.
            assert_eq!(sat.time_saturated(), sat.time_limited());
            assert!(sat.time_limited().iter().all(|t| *t <= sat.time_observed()));
        }
    }
}

#[test]
fn the_rate_limit_bounds_the_change_per_sample() {
    let mut sc = paper_with(
        "[actuators]\nlimit = [60.0, 60.0, 400.0, 200.0]\nrate_limit = [100.0, 100.0, 100.0, 100.0]\n\
         [simulation]\nsample_period = 0.01\n",
        3.0,
    )
    .unwrap();
    switch_on(&mut sc, true, false, false);
    let (recs, status) = records(&sc, "apbc-nominal");
    assert_eq!(status, Status::Completed);
    // Output every 10 ms = one record per control sample; the first sample starts from 0.
    let mut prev = Vector4::zeros();
    let mut limited = false;
    for r in &recs {
        for i in 0..4 {
            assert!(
                (r.tau[i] - prev[i]).abs() <= 100.0 * 0.01 * (1.0 + 1e-12),
                "t = {}",
                r.t
            );
            limited |= r.tau[i] != r.tau_cmd.unwrap()[i];
        }
        prev = r.tau;
    }
    assert!(limited);
    // Rate limited, far from saturation: limited time, no saturated time.
    let mut sat = SaturationObserver::new(&[60.0, 60.0, 400.0, 200.0]);
    sc.simulate(sc.run_index("apbc-nominal").unwrap(), &mut sat);
    assert!(sat.time_limited().iter().any(|t| *t > 0.0));
    assert_eq!(sat.time_saturated(), [0.0; 4]);
}

#[test]
fn paper_runs_have_no_command_columns() {
    let sc = paper_with("", 0.05).unwrap();
    let (recs, _) = records(&sc, "apbc-disturbed");
    assert!(recs.iter().all(|r| r.tau_cmd.is_none()));
    assert!(!table::columns(recs.first()).iter().any(|c| c.starts_with("tau_cmd")));
    let mut sc = paper_with("[actuators]\nlimit = [6.0, 6.0, 40.0, 20.0]\n", 0.05).unwrap();
    switch_on(&mut sc, true, false, false);
    let (recs, _) = records(&sc, "apbc-disturbed");
    let cols = table::columns(recs.first());
    assert!(cols.contains(&"tau_cmd_r".to_string()));
    assert_eq!(table::values(&recs[0]).len(), cols.len());
}

fn bits(recs: &[passim::Record]) -> Vec<Vec<u64>> {
    recs.iter()
        .map(|r| table::values(r).into_iter().map(f64::to_bits).collect())
        .collect()
}

const SENSORS: &str = "[simulation]\nsample_period = 0.002\n[sensors]\nseed = 5\n\
    noise_eta = [1e-3, 1e-3, 1e-3, 1e-3]\nnoise_v = [0.05, 0.05, 0.05, 0.05]\n";

#[test]
fn zero_noise_reproduces_the_noise_free_run_bit_for_bit() {
    let quiet = "[simulation]\nsample_period = 0.002\n[sensors]\nseed = 5\n\
        noise_eta = [0.0, 0.0, 0.0, 0.0]\nnoise_v = [0.0, 0.0, 0.0, 0.0]\n";
    let plain = paper_with(quiet, 12.0).unwrap();
    let mut measured = plain.clone();
    switch_on(&mut measured, false, false, true);
    let mut noisy = paper_with(SENSORS, 12.0).unwrap();
    switch_on(&mut noisy, false, false, true);
    for run in ["pid-disturbed", "apbc-disturbed"] {
        let (a, _) = records(&plain, run);
        let (b, _) = records(&measured, run);
        assert_eq!(bits(&a), bits(&b), "{run}");
        let (c, _) = records(&noisy, run);
        assert_ne!(bits(&a), bits(&c), "{run}: the noise must change the run");
    }
}

#[test]
fn the_same_seed_repeats_and_two_seeds_differ() {
    let mut a = paper_with(SENSORS, 2.0).unwrap();
    switch_on(&mut a, false, false, true);
    let mut b = a.clone();
    b.sensors.seed = 6;
    let run = "apbc-disturbed";
    let (x1, _) = records(&a, run);
    let (x2, _) = records(&a, run);
    let (y, _) = records(&b, run);
    assert_eq!(bits(&x1), bits(&x2));
    assert_ne!(bits(&x1), bits(&y));
    // Across threads: the same bits.
    let sc = a.clone();
    let z = std::thread::spawn(move || records(&sc, run).0).join().unwrap();
    assert_eq!(bits(&x1), bits(&z));
}

#[test]
fn quantization_and_delay_reach_the_controller() {
    // A PD-like law sees the quantized position: with 16 counts per revolution the
    // run differs from the exact one, and a delay of 3 samples differs from 1.
    let base = "[simulation]\nsample_period = 0.002\n[sensors]\n";
    let mut exact = paper_with(base, 1.0).unwrap();
    switch_on(&mut exact, false, false, true);
    let mut q = paper_with(&format!("{base}counts_per_rev = [16.0, 16.0, 16.0, 16.0]\n"), 1.0).unwrap();
    switch_on(&mut q, false, false, true);
    let mut d1 = paper_with(&format!("{base}delay_samples = 1\n"), 1.0).unwrap();
    switch_on(&mut d1, false, false, true);
    let mut d3 = paper_with(&format!("{base}delay_samples = 3\n"), 1.0).unwrap();
    switch_on(&mut d3, false, false, true);
    let run = "pid-nominal";
    let e = bits(&records(&exact, run).0);
    assert_ne!(e, bits(&records(&q, run).0));
    assert_ne!(e, bits(&records(&d1, run).0));
    assert_ne!(bits(&records(&d1, run).0), bits(&records(&d3, run).0));
}

#[test]
fn friction_slows_the_plant() {
    let mut sc = paper_with(
        "[friction]\nviscous = [0.5, 0.5, 2.0, 1.0]\ncoulomb = [0.5, 0.5, 1.0, 0.5]\nsmoothing = 0.05\n",
        5.0,
    )
    .unwrap();
    let (free, _) = records(&sc, "pbc-nominal");
    switch_on(&mut sc, false, true, false);
    let (rubbing, status) = records(&sc, "pbc-nominal");
    assert_eq!(status, Status::Completed);
    let rms = |r: &[passim::Record]| (r.iter().map(|x| x.error().norm_squared()).sum::<f64>() / r.len() as f64).sqrt();
    // Unknown friction is an unmodelled load: the PBC (no integral action) tracks worse.
    assert!(rms(&rubbing) > 1.05 * rms(&free), "{} {}", rms(&rubbing), rms(&free));
}

/// A fixed instant with a persistent sliding error `s` (what an unmodelled measurement
/// offset leaves), the adaptive law integrated by explicit Euler for `seconds`: the pure
/// law drifts linearly, the robust kinds do not.
fn estimate_after(robust: Option<Robust>, seconds: f64) -> Vec<f64> {
    let sc = paper_with("", 0.05).unwrap();
    let robot: MobileManipulator = sc.robot();
    let nominal: Alpha = sc.model.params.alpha();
    let c = AdaptivePassivity {
        gamma: [6.0; 4],
        kd1: [20.0; 4],
        gamma_alpha: vec![0.5; 6],
        gamma_d: [50.0; 4],
        adapt_parameters: true,
        adapt_disturbance: true,
        robust,
    };
    let c = AnyController::Apbc(c);
    let eta = Vector4::new(0.0, 0.0, 0.3, 0.2);
    let input = ControlInput {
        t: 0.0,
        q: Vector5::new(0.0, 0.0, 0.0, eta[2], eta[3]),
        eta,
        v: Vector4::new(0.4, 0.3, 0.2, -0.1),
        trig: ArmTrig::new(eta[2], eta[3]),
        reference: ReferenceSample {
            eta: Vector4::new(-0.01, 0.01, 0.29, 0.21),
            v: Vector4::zeros(),
            a: Vector4::zeros(),
        },
        robot: &robot,
        nominal: &nominal,
    };
    let n = c.n_states();
    let mut z = vec![0.0; n];
    c.initial_state(&nominal, &mut z);
    let mut dz = vec![0.0; n];
    let h = 1e-3;
    for _ in 0..(seconds / h) as usize {
        c.control(&input, &z, &mut dz);
        for k in 0..n {
            z[k] += h * dz[k];
        }
    }
    z
}

#[test]
fn sigma_modification_and_projection_keep_the_estimate_bounded_where_the_pure_law_drifts() {
    let dev = |z: &[f64], nominal: &Alpha| (0..6).map(|k| (z[k] - nominal[k]).powi(2)).sum::<f64>().sqrt();
    let nominal = paper_with("", 0.05).unwrap().model.params.alpha();
    let pure_10 = dev(&estimate_after(None, 10.0), &nominal);
    let pure_40 = dev(&estimate_after(None, 40.0), &nominal);
    // The pure law integrates the persistent s: four times the time, four times the drift.
    assert!(pure_10 > 1.0, "{pure_10}");
    assert!((pure_40 / pure_10 - 4.0).abs() < 0.05, "{pure_10} {pure_40}");
    let sigma = Some(Robust::Sigma { sigma: 0.5 });
    // Leakage time constant 1/(Γ_α σ) = 4 s: settled by 40 s, and no further drift.
    let s40 = dev(&estimate_after(sigma.clone(), 40.0), &nominal);
    let s80 = dev(&estimate_after(sigma, 80.0), &nominal);
    assert!(s80 < 0.5 * pure_10 && (s80 - s40).abs() < 1e-3 * s80, "{s40} {s80}");
    // e-modification leaks with σ‖s‖ (here ‖s‖ < 1: slower), and settles too.
    let emod = Some(Robust::EMod { sigma: 0.5 });
    let e80 = dev(&estimate_after(emod.clone(), 80.0), &nominal);
    let e160 = dev(&estimate_after(emod, 160.0), &nominal);
    assert!(
        e160 < 0.25 * pure_40 && (e160 - e80).abs() < 1e-3 * e160,
        "{e80} {e160}"
    );
    let lower: Vec<f64> = nominal.iter().take(6).map(|a| 0.5 * a).collect();
    let upper: Vec<f64> = nominal.iter().take(6).map(|a| 1.5 * a).collect();
    let proj = Robust::Projection {
        lower: lower.clone(),
        upper: upper.clone(),
    };
    let z = estimate_after(Some(proj), 40.0);
    for k in 0..6 {
        // At most one Euler step's increment past a bound.
        let slack = 1e-3 * 0.5 * 100.0;
        assert!(z[k] >= lower[k] - slack && z[k] <= upper[k] + slack, "{k}: {}", z[k]);
    }
    // The dead zone: ‖s‖ here is below 1, so a zone of width 1 freezes everything.
    let z = estimate_after(Some(Robust::DeadZone { width: 1.0 }), 5.0);
    for k in 0..6 {
        assert_eq!(z[k], nominal[k]);
    }
}

fn error_of(extra: &str) -> String {
    let mut base: toml::Table = paper_text().parse().unwrap();
    let fragment: toml::Table = extra.parse().unwrap();
    for (k, v) in fragment {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(f)) => b.extend(f),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
    // Every run switches everything on, so that every section is checked.
    for r in base["run"].as_array_mut().unwrap() {
        let t = r.as_table_mut().unwrap();
        for s in ["actuators", "friction", "sensors"] {
            t.insert(s.into(), toml::Value::Boolean(true));
        }
    }
    Scenario::from_toml(&toml::to_string(&base).unwrap(), "drift.toml")
        .map(|_| String::new())
        .unwrap_or_else(|e| e.to_string())
}

const OK: &str = "[simulation]\nsample_period = 0.002\n\
    [actuators]\nlimit = [6.0, 6.0, 40.0, 20.0]\n\
    [friction]\nviscous = [0.1, 0.1, 0.1, 0.1]\ncoulomb = [0.1, 0.1, 0.1, 0.1]\n\
    [sensors]\nnoise_eta = [1e-4, 1e-4, 1e-4, 1e-4]\n";

fn with(over: &str) -> String {
    // `over` replaces whole keys of OK's tables (later keys win in a merged table).
    let mut ok: toml::Table = OK.parse().unwrap();
    let o: toml::Table = over.parse().unwrap();
    for (k, v) in o {
        match (ok.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(f)) => b.extend(f),
            (_, v) => {
                ok.insert(k, v);
            }
        }
    }
    toml::to_string(&ok).unwrap()
}

#[test]
fn a_valid_realism_fragment_is_accepted() {
    assert_eq!(error_of(OK), "");
}

#[test]
fn every_validation_error_names_the_file_the_key_and_the_range() {
    let cases: &[(&str, &str)] = &[
        (
            "[actuators]\nlimit = [6.0, 0.0, 40.0, 20.0]\n",
            "drift.toml: `actuators.limit[1]` = 0 is not allowed: expected a finite number > 0 (N·m)",
        ),
        (
            "[actuators]\nlimit = [6.0, 6.0, 40.0]\n",
            "drift.toml: `actuators.limit` has 3 entries; model `paper` needs 4 (one per coordinate: θr, θl, θ1, θ2)",
        ),
        (
            "[actuators]\nlimit = \"urdf\"\n",
            "drift.toml: `actuators.limit` = \"urdf\" is not allowed: expected a list of limits per coordinate (N·m, > 0): \"urdf\" takes each joint's <limit effort> and needs a URDF robot; model `paper` has none",
        ),
        (
            "[actuators]\nrate_limit = [1.0, 1.0, -1.0, 1.0]\n",
            "drift.toml: `actuators.rate_limit[2]` = -1 is not allowed: expected a finite number > 0 (N·m/s)",
        ),
        (
            "[simulation]\nsample_period = 0.0\n[sensors]\nnoise_eta = []\n[actuators]\nrate_limit = [1.0, 1.0, 1.0, 1.0]\n",
            "drift.toml: `actuators.rate_limit` = [1.0, 1.0, 1.0, 1.0] is not allowed: expected no rate limit with continuous-time control: set simulation.sample_period > 0 (the limit applies once per control sample)",
        ),
        (
            "[friction]\nviscous = [0.1, -0.1, 0.1, 0.1]\n",
            "drift.toml: `friction.viscous[1]` = -0.1 is not allowed: expected a finite number >= 0 (N·m·s/rad)",
        ),
        (
            "[friction]\ncoulomb = [0.1]\n",
            "drift.toml: `friction.coulomb` has 1 entries; model `paper` needs 4 (one per coordinate: θr, θl, θ1, θ2)",
        ),
        (
            "[friction]\nsmoothing = 0.0\n",
            "drift.toml: `friction.smoothing` = 0 is not allowed: expected a finite number > 0 (rad/s)",
        ),
        (
            "[sensors]\nnoise_eta = [1e-4, -1e-4, 1e-4, 1e-4]\n",
            "drift.toml: `sensors.noise_eta[1]` = -0.0001 is not allowed: expected a finite number >= 0 (rad, a standard deviation)",
        ),
        (
            "[sensors]\nnoise_v = [0.1, 0.1, 0.1, -1.0]\n",
            "drift.toml: `sensors.noise_v[3]` = -1 is not allowed: expected a finite number >= 0 (rad/s, a standard deviation)",
        ),
        (
            "[sensors]\ncounts_per_rev = [4096.0, 0.0, 4096.0, 4096.0]\n",
            "drift.toml: `sensors.counts_per_rev[1]` = 0 is not allowed: expected a finite number > 0 (counts per revolution)",
        ),
        (
            "[sensors]\nvelocity_filter = -0.1\n",
            "drift.toml: `sensors.velocity_filter` = -0.1 is not allowed: expected a finite time constant >= 0 (s)",
        ),
        (
            "[sensors]\ndelay_samples = 20000000\n",
            "drift.toml: `sensors.delay_samples` = 20000000 is not allowed: expected at most the 15000 control samples of the horizon (and at most 1e6)",
        ),
        (
            "[simulation]\nsample_period = 0.0\n",
            "drift.toml: `simulation.sample_period` = 0 is not allowed: expected a sample period > 0 for runs with sensors = true (noise is drawn once per control sample)",
        ),
    ];
    for (over, expected) in cases {
        assert_eq!(error_of(&with(over)), *expected, "{over}");
    }
}

#[test]
fn paper_values_by_coordinate_name_or_one_number_are_the_arrays() {
    let arrays = "[simulation]\nsample_period = 0.002\n\
        [actuators]\nlimit = [6.0, 6.0, 40.0, 20.0]\nrate_limit = [100.0, 100.0, 100.0, 100.0]\n\
        [friction]\nviscous = [0.1, 0.1, 0.2, 0.3]\ncoulomb = [0.1, 0.1, 0.1, 0.1]\nsmoothing = 0.02\n\
        [sensors]\nnoise_eta = [1e-4, 1e-4, 1e-4, 1e-4]\ncounts_per_rev = [4096.0, 4096.0, 8192.0, 8192.0]\n";
    let named = "[simulation]\nsample_period = 0.002\n\
        [actuators]\nlimit = { \"*\" = 6.0, theta_1 = 40.0, theta_2 = 20.0 }\nrate_limit = 100.0\n\
        [friction]\nviscous = { theta_r = 0.1, theta_l = 0.1, theta_1 = 0.2, theta_2 = 0.3 }\ncoulomb = 0.1\n\
        smoothing = [0.02, 0.02, 0.02, 0.02]\n\
        [sensors]\nnoise_eta = { \"*\" = 1e-4 }\ncounts_per_rev = { \"*\" = 8192.0, theta_r = 4096.0, theta_l = 4096.0 }\n";
    let plant = |text: &str| {
        let mut sc = paper_with(text, 0.1).unwrap();
        switch_on(&mut sc, true, true, true);
        sc.validate("paper.toml").unwrap();
        sc.plant(&sc.runs[0])
    };
    let (a, b) = (plant(arrays), plant(named));
    assert!(a.actuators.is_some() && a.friction.is_some() && a.sensors.is_some());
    assert_eq!(a.actuators, b.actuators);
    assert_eq!(a.friction, b.friction);
    assert_eq!(a.sensors, b.sensors);
    assert_eq!(b.actuators.unwrap().limit, LIMITS.to_vec());
    // A name the model does not have, "urdf" without a URDF, a coordinate left out.
    for (over, expected) in [
        (
            "[actuators]\nlimit = { theta_3 = 1.0 }\n",
            "drift.toml: `actuators.limit.theta_3` = `theta_3` is not allowed: expected one of theta_r, theta_l, \
             theta_1, theta_2",
        ),
        (
            "[friction]\ncoulomb = { \"*\" = 0.1, theta_2 = \"urdf\" }\n",
            "drift.toml: `friction.coulomb.theta_2` = \"urdf\" is not allowed: expected a list per coordinate (N·m, \
             >= 0): \"urdf\" takes each joint's <dynamics friction> and needs a URDF robot; model `paper` has none",
        ),
        (
            "[sensors]\nnoise_v = { theta_r = 0.1 }\n",
            "drift.toml: `sensors.noise_v.theta_l` = missing is not allowed: expected a number for every name (or \
             \"*\" for the rest): theta_r, theta_l, theta_1, theta_2",
        ),
    ] {
        assert_eq!(error_of(&with(over)), expected, "{over}");
    }
}

fn robust_error(robust: &str) -> String {
    let mut base: toml::Table = paper_text().parse().unwrap();
    let runs = base["run"].as_array_mut().unwrap();
    let apbc = runs
        .iter_mut()
        .find(|r| r["name"].as_str() == Some("apbc-disturbed"))
        .unwrap();
    let r: toml::Value = format!("robust = {robust}").parse::<toml::Table>().unwrap()["robust"].clone();
    apbc["controller"].as_table_mut().unwrap().insert("robust".into(), r);
    Scenario::from_toml(&toml::to_string(&base).unwrap(), "drift.toml")
        .map(|_| String::new())
        .unwrap_or_else(|e| e.to_string())
}

#[test]
fn robust_adaptation_errors_name_the_key() {
    assert_eq!(robust_error("{ kind = \"sigma\", sigma = 0.05 }"), "");
    assert_eq!(
        robust_error("{ kind = \"sigma\", sigma = -0.05 }"),
        "drift.toml: `run[5].controller.robust.sigma` = -0.05 is not allowed: expected a finite number >= 0"
    );
    assert_eq!(
        robust_error("{ kind = \"dead-zone\", width = 2e6 }"),
        "drift.toml: `run[5].controller.robust.width` = 2000000 is not allowed: expected a number > 0 and below \
         simulation.divergence_bound = 1000000 (no error of a run is wider; a wider dead zone never adapts)"
    );
    assert_eq!(
        robust_error(
            "{ kind = \"projection\", lower = [6.0, 6.0, 1.0, 0.6, 0.06, 0.06], upper = [24.0, 5.0, 4.0, 2.4, 0.24, 0.24] }"
        ),
        "drift.toml: `run[5].controller.robust.upper[1]` = 5 is not allowed: expected at least lower[1] = 6 (the box \
         would be empty)"
    );
    assert_eq!(
        robust_error(
            "{ kind = \"projection\", lower = [13.0, 6.0, 1.0, 0.6, 0.06, 0.06], upper = [24.0, 24.0, 4.0, 2.4, 0.24, 0.24] }"
        ),
        "drift.toml: `run[5].controller.robust.lower[0]` = 13 is not allowed: expected a box [lower[0], upper[0]] that \
         holds the nominal value 12 the estimate starts from"
    );
    assert_eq!(
        robust_error("{ kind = \"projection\", lower = [6.0], upper = [24.0] }"),
        "drift.toml: `run[5].controller.robust.lower` has 1 entries; model `paper` needs 6 (one per parameter: m_p, \
         m_1, m_2, I_p, I_1, I_2)"
    );
    let unknown = robust_error("{ kind = \"leaky\", sigma = 0.05 }");
    assert!(
        unknown.starts_with("drift.toml: line ") && unknown.contains("leaky"),
        "{unknown}"
    );
}

/// The paper's `apbc-disturbed` run with a projection box of ±8 % about the nominal `α`
/// (`I_1` in [0.1104, 0.1296]), sampled every `sample_period` (0: continuous), with a
/// record at every step: the box and the records.
fn projected_run(sample_period: f64) -> (Vec<f64>, Vec<f64>, Scenario) {
    let mut sc = paper_with("", 2.0).unwrap();
    let nominal = sc.model.params.alpha();
    let lower: Vec<f64> = nominal.iter().take(6).map(|a| 0.92 * a).collect();
    let upper: Vec<f64> = nominal.iter().take(6).map(|a| 1.08 * a).collect();
    let i = sc.run_index("apbc-disturbed").unwrap();
    if let AnyController::Apbc(c) = &mut sc.runs[i].controller {
        c.robust = Some(Robust::Projection {
            lower: lower.clone(),
            upper: upper.clone(),
        });
    }
    sc.runs = vec![sc.runs[i].clone()];
    sc.simulation.sample_period = sample_period;
    sc.simulation.output_interval = sc.simulation.step;
    sc.validate("paper.toml").unwrap();
    (lower, upper, sc)
}

#[test]
fn projection_keeps_every_estimate_in_its_box_sampled_and_continuous() {
    for period in [0.0, 0.001, 0.005] {
        let (lower, upper, sc) = projected_run(period);
        // The paper's fixed-size loop.
        let mut records = Vec::new();
        let out = sc.simulate(0, &mut |r: &passim::Record| {
            records.push(r.diagnostics.alpha_hat.unwrap())
        });
        assert_eq!(out.status, Status::Completed, "{period}");
        assert_eq!(records.len(), 2001);
        let mut touched = [false; 6];
        for a in &records {
            for k in 0..6 {
                assert!(
                    a[k] >= lower[k] && a[k] <= upper[k],
                    "period {period}: α̂[{k}] = {} outside [{}, {}]",
                    a[k],
                    lower[k],
                    upper[k]
                );
                touched[k] |= a[k] == lower[k] || a[k] == upper[k];
            }
        }
        // The box is tight enough that the estimate reaches a bound (I_1 among them).
        assert!(touched[4], "period {period}: {touched:?}");
        // The general loop on the same robot.
        let plant = sc.plant(&sc.runs[0]);
        let sim = sc.simulation(0, &plant);
        let dplant = passim::sim::DynPlant::from_paper(&plant);
        let dref = passim::sim::DynReference::from_paper(&sc.reference);
        let dc = passim::DynController::from_paper(&sc.runs[0].controller);
        let general = passim::DynSimulation {
            plant: &dplant,
            nominal: sim.nominal,
            reference: &dref,
            controller: &dc,
            initial: passim::sim::DynInitial::from_paper(&sim.initial),
            settings: sim.settings,
        };
        let mut n = 0;
        let out = general
            .run(&mut |r: &passim::DynRecord| {
                let a = r.alpha_hat.as_ref().unwrap();
                for k in 0..6 {
                    assert!(
                        a[k] >= lower[k] && a[k] <= upper[k],
                        "general loop, period {period}: α̂[{k}] = {}",
                        a[k]
                    );
                }
                n += 1;
            })
            .unwrap();
        assert_eq!((out.status, n), (Status::Completed, 2001), "{period}");
    }
}

#[test]
fn a_sampled_controller_clips_its_update_to_the_box() {
    let (lower, upper, sc) = projected_run(0.001);
    let robot: MobileManipulator = sc.robot();
    let dc = passim::DynController::from_paper(&sc.runs[0].controller);
    let mut c = passim::SampledController::new(&robot, dc, sc.model.params.alpha()).unwrap();
    // A large, persistent sliding error drives the estimate into its bounds within a few samples.
    for _ in 0..200 {
        c.step(
            &robot,
            &[0.0, 0.0, 0.3, 0.2],
            &[0.4, 0.3, 0.2, -0.1],
            &[-0.01, 0.01, 0.29, 0.21],
            &[0.0; 4],
            &[0.0; 4],
            0.01,
        );
        let z = c.state();
        for k in 0..6 {
            assert!(z[k] >= lower[k] && z[k] <= upper[k], "α̂[{k}] = {}", z[k]);
        }
    }
    assert!((0..6).any(|k| c.state()[k] == lower[k] || c.state()[k] == upper[k]));
}
