//! The robot as it really is on URDF robots: actuator limits, plant friction, sensors and
//! robust adaptation in the general closed loop and in URDF scenarios.
//!
//! - `robots/paper-rigid.urdf` with actuators, friction and sensors follows the built-in
//!   `rigid` model with the same settings to 1e-9;
//! - on TIAGo: the applied torque never exceeds its limit, `limit = "urdf"` takes each
//!   joint's `<limit effort>`, `"urdf"` friction the `<dynamics>`, zero noise reproduces
//!   the noise-free run bit for bit, projection keeps `α̂` in its box where the pure law
//!   leaves it;
//! - bad values are refused naming file, key, joint and the allowed range; a friction law
//!   too stiff for RK4 gives a warning.

use std::path::PathBuf;

use passim::model::urdf;
use passim::model::urdf::UrdfOptions;
use passim::sim::{DynInitial, DynPlant, DynReference, JointDisturbance};
use passim::study::{PerCoordinate, PerName};
use passim::{DynController, DynRecord, DynSimulation, Record, Scenario, Status, UrdfScenario};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

// ---- paper-rigid.urdf against the rigid model ----

/// `scenarios/paper-rigid.toml` with actuators (saturating, rate limited), friction and
/// noisy, quantized, filtered, delayed sensors switched on in every run, 200 Hz control,
/// the disturbance from 1 s, and the adaptive runs adapting the disturbance only (with
/// σ-modification) as in `tests/general_loop.rs`.
fn realistic_paper_rigid(horizon: f64) -> Scenario {
    let path = repo().join("scenarios/paper-rigid.toml");
    let mut text = std::fs::read_to_string(&path).unwrap();
    text.push_str(
        "\n[actuators]\nlimit = [3.0, 3.0, 60.0, 12.0]\nrate_limit = [400.0, 400.0, 4000.0, 4000.0]\n\
         [friction]\nviscous = [0.05, 0.05, 0.5, 0.2]\ncoulomb = [0.1, 0.1, 0.8, 0.3]\nsmoothing = 0.05\n\
         [sensors]\nseed = 11\nnoise_eta = [1e-3, 1e-3, 5e-4, 5e-4]\nnoise_v = [0.02, 0.02, 0.01, 0.01]\n\
         counts_per_rev = [4096.0, 4096.0, 8192.0, 8192.0]\ndelay_samples = 1\nvelocity_filter = 0.01\n",
    );
    let mut sc = Scenario::from_toml(&text, "paper-rigid.toml").unwrap();
    sc.simulation.horizon = horizon;
    sc.simulation.sample_period = 0.005;
    sc.disturbance.start = 1.0;
    for r in &mut sc.runs {
        r.actuators = true;
        r.friction = true;
        r.sensors = true;
        r.perturbation = false;
        if let passim::AnyController::Apbc(c) = &mut r.controller {
            c.adapt_parameters = false;
            c.robust = Some(passim::control::Robust::Sigma { sigma: 0.05 });
        }
    }
    sc
}

fn close(what: &str, t: f64, got: &[f64], want: &[f64], tol: f64) {
    assert_eq!(got.len(), want.len(), "{what} at t = {t}");
    for (k, (g, w)) in got.iter().zip(want).enumerate() {
        assert!(
            (g - w).abs() <= tol * w.abs().max(1.0),
            "{what}[{k}] at t = {t}: URDF {g} vs rigid {w} (diff {:e})",
            g - w
        );
    }
}

#[test]
fn paper_rigid_urdf_with_actuators_friction_and_sensors_follows_the_rigid_model() {
    let sc = realistic_paper_rigid(2.0);
    let robot = urdf::load(&repo().join("robots/paper-rigid.urdf"), &UrdfOptions::default()).unwrap();
    let reference = DynReference::from_paper(&sc.reference);
    let mut limited = 0;
    for i in 0..sc.runs.len() {
        let mut fast: Vec<Record> = Vec::new();
        let outcome = sc.simulate(i, &mut |r: &Record| fast.push(*r));
        assert_eq!(outcome.status, Status::Completed, "run {}", sc.runs[i].name);
        let plant = sc.plant(&sc.runs[i]);
        let general_plant = DynPlant {
            robot: robot.clone(),
            alpha: robot.parameters(),
            disturbance: plant.disturbance.as_ref().map(|d| JointDisturbance {
                start: d.start,
                scale: d.scale,
                channels: d.channels().iter().map(|c| c.1.to_vec()).collect(),
            }),
            perturbation: None,
            steps: Vec::new(),
            actuators: plant.actuators.clone(),
            friction: plant.friction.clone(),
            sensors: plant.sensors.clone(),
            stops: None,
        };
        assert!(general_plant.actuators.is_some() && general_plant.friction.is_some());
        assert!(general_plant.sensors.is_some());
        let mut controller = DynController::from_paper(&sc.runs[i].controller);
        if let DynController::Apbc {
            gamma_alpha, robust, ..
        } = &mut controller
        {
            *gamma_alpha = vec![0.0; robot.n_params()];
            assert!(robust.is_some());
        }
        let sim = DynSimulation {
            plant: &general_plant,
            nominal: robot.parameters(),
            reference: &reference,
            controller: &controller,
            initial: DynInitial::from_paper(&sc.initial_state()),
            settings: sc.settings(),
        };
        let mut general: Vec<DynRecord> = Vec::new();
        let outcome = sim.run(&mut |r: &DynRecord| general.push(r.clone())).unwrap();
        assert_eq!(outcome.status, Status::Completed, "run {}", sc.runs[i].name);
        assert_eq!(fast.len(), general.len());
        let run = &sc.runs[i].name;
        for (f, g) in fast.iter().zip(&general) {
            assert_eq!(f.t, g.t);
            close(
                &format!("{run}: x, y, θ"),
                f.t,
                &g.q.as_slice()[..3],
                &f.q.as_slice()[..3],
                1e-9,
            );
            close(&format!("{run}: η"), f.t, g.eta.as_slice(), f.eta.as_slice(), 1e-9);
            close(&format!("{run}: v"), f.t, g.v.as_slice(), f.v.as_slice(), 1e-9);
            close(&format!("{run}: τ"), f.t, g.tau.as_slice(), f.tau.as_slice(), 1e-9);
            let (gc, fc) = (g.tau_cmd.as_ref().unwrap(), f.tau_cmd.unwrap());
            close(&format!("{run}: τ_cmd"), f.t, gc.as_slice(), fc.as_slice(), 1e-9);
            if let (Some(gt), Some(ft)) = (&g.tau_hat, &f.diagnostics.tau_hat) {
                close(&format!("{run}: τ̂_p"), f.t, gt.as_slice(), ft.as_slice(), 1e-9);
            }
            if f.tau_cmd.unwrap() != f.tau {
                limited += 1;
            }
        }
    }
    // The comparison covers the actuator stage where it acts.
    assert!(limited > 0, "no run was ever limited");
}

// ---- TIAGo ----

/// `scenarios/tiago.toml`'s robot, initial state and references, 1 kHz sampled control
/// over `horizon`, with `extra` (realism sections) and `runs` appended.
fn tiago_text(horizon: f64, extra: &str, runs: &str) -> String {
    let full = std::fs::read_to_string(repo().join("scenarios/tiago.toml")).unwrap();
    let head = &full[..full.find("[[payload]]").unwrap()];
    format!(
        "{head}\n[simulation]\nhorizon = {horizon}\nstep = 0.001\nintegrator = \"rk4\"\noutput_interval = 0.001\n\
         sample_period = 0.001\ndivergence_bound = 1.0e3\n\n{extra}\n{runs}"
    )
}

fn tiago(horizon: f64, extra: &str, runs: &str) -> Result<UrdfScenario, passim::ScenarioError> {
    UrdfScenario::from_toml(&tiago_text(horizon, extra, runs), "t.toml", &repo().join("scenarios"))
}

const KD1: &str = "{ wheel_right_joint = 3.6, wheel_left_joint = 3.0, torso_lift_joint = 180.0, head_1_joint = 1.0, \
                   head_2_joint = 0.95, arm_1_joint = 13.0, arm_2_joint = 5.7, arm_3_joint = 2.0, arm_4_joint = 1.7, \
                   arm_5_joint = 0.048, arm_6_joint = 0.11, arm_7_joint = 0.0016 }";

fn pbc_run(name: &str, switches: &str) -> String {
    format!("[[run]]\nname = \"{name}\"\n{switches}\ncontroller = {{ type = \"pbc\", gamma = 5.0, kd1 = {KD1} }}\n")
}

fn apbc_run(name: &str, switches: &str, robust: &str) -> String {
    format!(
        "[[run]]\nname = \"{name}\"\n{switches}\ncontroller = {{ type = \"apbc\", gamma = 5.0, kd1 = {KD1}, \
         gamma_d = {KD1}, adapt_bodies = [\"arm_7_link\"], gamma_alpha = {{ m = 10.0, \"*\" = 0.1 }}{robust} }}\n"
    )
}

fn records(sc: &UrdfScenario, i: usize) -> Vec<DynRecord> {
    let mut out = Vec::new();
    let outcome = sc.simulate(i, &mut |r: &DynRecord| out.push(r.clone())).unwrap();
    assert_eq!(outcome.status, Status::Completed, "run {}", sc.file.runs[i].name);
    out
}

#[test]
fn limit_urdf_takes_each_joints_effort_and_friction_urdf_its_dynamics() {
    let sc = tiago(
        0.01,
        "[actuators]\nlimit = \"urdf\"\n[friction]\nviscous = \"urdf\"\n\
         coulomb = { \"*\" = \"urdf\", arm_7_joint = 0.25 }\nsmoothing = { \"*\" = 0.01, torso_lift_joint = 0.002 }\n",
        &pbc_run("a", "actuators = true\nfriction = true"),
    )
    .unwrap();
    let names = sc.robot.coordinates();
    let a = sc.actuators.as_ref().unwrap();
    let efforts: Vec<f64> = sc.robot.limits().iter().map(|l| l.effort).collect();
    assert_eq!(a.limit, efforts);
    // From the URDF file itself: the wheels 6 N·m, the torso 2000 N, arm_1 39 N·m.
    let at = |n: &str| names.iter().position(|x| x == n).unwrap();
    assert_eq!(a.limit[at("wheel_right_joint")], 6.0);
    assert_eq!(a.limit[at("torso_lift_joint")], 2000.0);
    assert_eq!(a.limit[at("arm_1_joint")], 39.0);
    assert_eq!(a.rate_limit, None);
    let f = sc.friction.as_ref().unwrap();
    assert_eq!(f.viscous[at("torso_lift_joint")], 1000.0);
    assert_eq!(f.viscous[at("arm_2_joint")], 1.0);
    assert_eq!(f.viscous[at("head_1_joint")], 0.5);
    assert_eq!(f.viscous[at("wheel_left_joint")], 0.0, "no <dynamics>: no damping");
    assert_eq!(f.coulomb[at("arm_1_joint")], 1.0);
    assert_eq!(f.coulomb[at("torso_lift_joint")], 0.0, "<dynamics> without friction");
    assert_eq!(f.coulomb[at("arm_7_joint")], 0.25);
    assert_eq!(f.smoothing[at("torso_lift_joint")], 0.002);
    assert_eq!(f.smoothing[at("arm_3_joint")], 0.01);
    // The run's plant has them; a run without the switches has none.
    let plant = sc.plant(0);
    assert_eq!(plant.actuators.as_ref(), Some(a));
    assert!(plant.sensors.is_none());
}

#[test]
fn a_joint_without_an_effort_limit_is_named() {
    let text = format!(
        "name = \"r\"\n[model]\nurdf = \"../robots/paper-rigid.urdf\"\n[reference.base]\nspeed = 0.1\n\
         yaw_rate = 0.0\nheading0 = 0.0\n[simulation]\nhorizon = 0.1\nstep = 0.001\noutput_interval = 0.01\n\
         [actuators]\nlimit = {{ \"*\" = \"urdf\", wheel_left_joint = 5.0 }}\n{}",
        pbc_run("a", "actuators = true").replace(KD1, "1.0")
    );
    let err = UrdfScenario::from_toml(&text, "r.toml", &repo().join("scenarios"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("r.toml"), "{err}");
    assert!(err.contains("`actuators.limit.wheel_right_joint`"), "{err}");
    assert!(err.contains("no <limit effort>"), "{err}");
}

#[test]
fn the_applied_torque_never_exceeds_its_limit_on_tiago() {
    // The torso holds TIAGo's upper body against gravity (some 200 N): a 60 N limit
    // saturates it from the start; the arm's URDF limits are rate limited.
    let sc = tiago(
        0.2,
        "[actuators]\nlimit = { \"*\" = \"urdf\", torso_lift_joint = 60.0, arm_2_joint = 2.0 }\n\
         rate_limit = { \"*\" = 1.0e4, arm_1_joint = 50.0 }\n",
        &format!(
            "{}{}",
            pbc_run("p", "actuators = true"),
            apbc_run("a", "actuators = true", ", robust = { kind = \"sigma\", sigma = 0.1 }")
        ),
    )
    .unwrap();
    let limit = sc.actuators.as_ref().unwrap().limit.clone();
    for i in 0..2 {
        let rs = records(&sc, i);
        let mut beyond = 0;
        for r in &rs {
            let cmd = r.tau_cmd.as_ref().expect("limited runs log the command");
            for k in 0..limit.len() {
                assert!(
                    r.tau[k].abs() <= limit[k],
                    "run {i}: |τ[{k}]| = {} > {}",
                    r.tau[k],
                    limit[k]
                );
                if cmd[k].abs() > limit[k] {
                    beyond += 1;
                }
            }
        }
        assert!(beyond > 0, "run {i}: the command never exceeded a limit");
        let mut sat = passim::sim::SaturationObserver::new(&limit);
        for r in &rs {
            passim::DynObserver::observe(&mut sat, r);
        }
        let torso = sc
            .robot
            .coordinates()
            .iter()
            .position(|n| n == "torso_lift_joint")
            .unwrap();
        assert!(sat.time_saturated()[torso] > 0.02, "{:?}", sat.time_saturated());
        assert!(sat.time_limited().iter().all(|t| *t <= sat.time_observed()));
    }
}

#[test]
fn zero_noise_reproduces_the_noise_free_run_bit_for_bit_and_seeds_repeat() {
    let runs = format!(
        "{}{}",
        apbc_run("clean", "", ""),
        apbc_run("sensed", "sensors = true", "")
    );
    let quiet = tiago(
        0.1,
        "[sensors]\nseed = 5\nnoise_eta = 0.0\nnoise_v = { \"*\" = 0.0 }\n",
        &runs,
    )
    .unwrap();
    let (a, b) = (records(&quiet, 0), records(&quiet, 1));
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        let bits = |r: &DynRecord| -> Vec<u64> {
            r.eta
                .iter()
                .chain(r.v.iter())
                .chain(r.tau.iter())
                .map(|v| v.to_bits())
                .collect()
        };
        assert_eq!(bits(x), bits(y), "t = {}", x.t);
        assert_eq!(x, y);
    }
    // Noise, quantization and delay (on PBC: TIAGo's adaptive law with these gains does
    // not survive a sample of delay, see docs/robustness.md).
    let noisy = |seed: u64| {
        let sc = tiago(
            0.05,
            &format!(
                "[sensors]\nseed = {seed}\nnoise_eta = 1e-3\nnoise_v = 1e-2\ncounts_per_rev = 4096\ndelay_samples = 1\n"
            ),
            &format!("{}{}", pbc_run("clean", ""), pbc_run("sensed", "sensors = true")),
        )
        .unwrap();
        (records(&sc, 0), records(&sc, 1))
    };
    let ((clean, s1), (_, s1_again), (_, s2)) = (noisy(1), noisy(1), noisy(2));
    assert_eq!(s1, s1_again, "the same seed repeats");
    assert_ne!(s1, s2, "two seeds differ");
    assert_ne!(
        s1.last().unwrap().tau,
        clean.last().unwrap().tau,
        "noise changes the run"
    );
}

#[test]
fn projection_keeps_the_estimates_in_their_box_where_the_pure_law_leaves_it() {
    // A box of ±1e-4 around arm_7_link's nominal parameters (0.1 for the mass); the pure
    // law moves the estimate further within 0.3 s.
    let sc0 = tiago(0.3, "", &apbc_run("pure", "", "")).unwrap();
    let names = sc0.robot.parameter_names();
    let alpha0 = sc0.robot.parameters();
    let adapted: Vec<usize> = (0..names.len())
        .filter(|k| names[*k].starts_with("arm_7_link."))
        .collect();
    assert_eq!(adapted.len(), 10);
    let (lower, upper): (Vec<String>, Vec<String>) = adapted
        .iter()
        .map(|&k| (format!("{:e}", alpha0[k] - 1e-4), format!("{:e}", alpha0[k] + 1e-4)))
        .unzip();
    let robust = format!(
        ", robust = {{ kind = \"projection\", lower = [{}], upper = [{}] }}",
        lower.join(", "),
        upper.join(", ")
    );
    let sc = tiago(
        0.3,
        "",
        &format!("{}{}", apbc_run("pure", "", ""), apbc_run("box", "", &robust)),
    )
    .unwrap();
    let outside = |r: &DynRecord| -> f64 {
        let a = r.alpha_hat.as_ref().unwrap();
        adapted
            .iter()
            .map(|&k| (a[k] - alpha0[k]).abs() - 1e-4)
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let pure = records(&sc, 0).iter().map(outside).fold(f64::NEG_INFINITY, f64::max);
    let boxed_records = records(&sc, 1);
    let boxed = boxed_records.iter().map(outside).fold(f64::NEG_INFINITY, f64::max);
    // Projection acts at the control samples: the rate held over a sample may carry the
    // estimate past a bound by at most one sample's movement (records are one sample apart).
    let one_sample = boxed_records
        .windows(2)
        .flat_map(|w| {
            let (a, b) = (w[0].alpha_hat.as_ref().unwrap(), w[1].alpha_hat.as_ref().unwrap());
            adapted.iter().map(move |&k| (b[k] - a[k]).abs())
        })
        .fold(0.0, f64::max);
    assert!(
        boxed <= one_sample + 1e-15,
        "projection left the box by {boxed} > {one_sample}"
    );
    assert!(
        pure > 3.0 * one_sample.max(1e-6),
        "the pure law leaves the box by only {pure} ({one_sample})"
    );
    // The non-adapted parameters keep their nominal values.
    let last = records(&sc, 1).pop().unwrap();
    let a = last.alpha_hat.unwrap();
    for k in (0..names.len()).filter(|k| !adapted.contains(k)) {
        assert_eq!(a[k], alpha0[k]);
    }
}

fn err(extra: &str, runs: &str) -> String {
    tiago(0.1, extra, runs).unwrap_err().to_string()
}

#[test]
fn bad_realism_values_are_named_by_file_key_joint_and_range() {
    let run = |s: &str| pbc_run("a", s);
    for (extra, switches, expect) in [
        (
            "[actuators]\nlimit = { \"*\" = \"urdf\", arm_3_joint = -1.0 }\n",
            "actuators = true",
            vec!["t.toml", "`actuators.limit.arm_3_joint`", "-1", "> 0"],
        ),
        (
            "[actuators]\nlimit = 5.0\nrate_limit = 0.0\n",
            "actuators = true",
            vec!["`actuators.rate_limit.wheel_right_joint`", "> 0"],
        ),
        ("", "actuators = true", vec!["`actuators.limit`", "missing", "\"urdf\""]),
        (
            "[actuators]\nlimit = { elbow = 3.0 }\n",
            "actuators = true",
            vec!["`actuators.limit.elbow`", "one of wheel_right_joint"],
        ),
        (
            "[friction]\ncoulomb = { \"*\" = 0.1, head_2_joint = -0.5 }\n",
            "friction = true",
            vec!["`friction.coulomb.head_2_joint`", ">= 0"],
        ),
        (
            "[friction]\nsmoothing = { \"*\" = 0.01, arm_4_joint = 0.0 }\n",
            "friction = true",
            vec!["`friction.smoothing.arm_4_joint`", "> 0"],
        ),
        (
            "[sensors]\nnoise_v = { \"*\" = 0.1, torso_lift_joint = -0.1 }\n",
            "sensors = true",
            vec!["`sensors.noise_v.torso_lift_joint`", "standard deviation", ">= 0"],
        ),
        (
            "[sensors]\ncounts_per_rev = [4096.0]\n",
            "sensors = true",
            vec!["`sensors.counts_per_rev`", "1 entries", "12"],
        ),
        (
            "[sensors]\ndelay_samples = 1000\n",
            "sensors = true",
            vec!["`sensors.delay_samples`", "at most the 100 control samples"],
        ),
    ] {
        let e = err(extra, &run(switches));
        for x in &expect {
            assert!(e.contains(x), "{extra}: {e} lacks {x}");
        }
        assert_eq!(e.lines().count(), 1, "{e}");
    }
    // A string other than "urdf" is refused by the parser with the forms allowed.
    let e = err("[actuators]\nlimit = \"effort\"\n", &run("actuators = true"));
    assert!(e.contains("t.toml") && e.contains("\"urdf\", a number"), "{e}");
    // Robust settings by parameter name.
    let bad_box = ", robust = { kind = \"projection\", lower = { \"*\" = -1.0, \"arm_7_link.m\" = 0.5 }, upper = 1.0 }";
    let e = err("", &apbc_run("a", "", bad_box));
    assert!(e.contains("`run[0].controller.robust.lower.arm_7_link.m`"), "{e}");
    assert!(e.contains("holds the nominal value"), "{e}");
    let e = err(
        "",
        &apbc_run(
            "a",
            "",
            ", robust = { kind = \"projection\", lower = [0.0], upper = [1.0] }",
        ),
    );
    assert!(
        e.contains("`run[0].controller.robust.lower`") && e.contains("arm_7_link.m"),
        "{e}"
    );
    let e = err(
        "",
        &apbc_run("a", "", ", robust = { kind = \"dead-zone\", width = 5e3 }"),
    );
    assert!(
        e.contains("`run[0].controller.robust.width`") && e.contains("divergence_bound"),
        "{e}"
    );
    let e = err("", &apbc_run("a", "", ", robust = { kind = \"sigma\", sigma = -1.0 }"));
    assert!(
        e.contains("`run[0].controller.robust.sigma`") && e.contains(">= 0"),
        "{e}"
    );
    // Sensors and rate limits need sampled control.
    let text = tiago_text(0.1, "[sensors]\nnoise_eta = 0.001\n", &run("sensors = true"))
        .replace("sample_period = 0.001", "sample_period = 0.0");
    let e = UrdfScenario::from_toml(&text, "t.toml", &repo().join("scenarios"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`simulation.sample_period`") && e.contains("sensors = true"),
        "{e}"
    );
}

#[test]
fn stiff_friction_is_warned_about_in_both_loops() {
    // TIAGo's URDF friction on its light wrist at h = 1 ms: f_c / v_s = 100 N·m·s/rad on
    // ~1e-5 kg·m² is far beyond RK4's bound; the torso's damping on 18 kg is not.
    let sc = tiago(
        0.01,
        "[friction]\nviscous = \"urdf\"\ncoulomb = \"urdf\"\n",
        &pbc_run("a", "friction = true"),
    )
    .unwrap();
    let w = sc.warnings.join("\n");
    assert!(w.contains("`arm_7_joint`") && w.contains("2.785"), "{w}");
    assert!(!w.contains("`torso_lift_joint`"), "{w}");
    assert!(w.lines().all(|l| l.starts_with("t.toml: ")), "{w}");
    let gentle = tiago(
        0.01,
        "[friction]\nviscous = { \"*\" = 0.0, torso_lift_joint = \"urdf\" }\n",
        &pbc_run("a", "friction = true"),
    )
    .unwrap();
    assert!(gentle.warnings.is_empty(), "{:?}", gentle.warnings);
    // The same check for the paper's loop: θ2 shows an inertia near 0.1 kg·m².
    let mut sc = realistic_paper_rigid(1.0);
    assert!(sc.warnings("p.toml").is_empty(), "{:?}", sc.warnings("p.toml"));
    sc.friction.coulomb = Some(PerCoordinate::Values(PerName::List(vec![0.0, 0.0, 0.0, 5.0])));
    sc.friction.smoothing = PerName::All(0.001);
    let w = sc.warnings("p.toml");
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(w[0].contains("`θ2`"), "{w:?}");
}
