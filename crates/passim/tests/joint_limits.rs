//! The URDF's joint limits in the model: the stops of `[limits] enforce = true` hold a
//! joint at its limit within the penetration their stiffness allows (and without them the
//! joint passes it), the time outside a limit is the trapezoidal rule over the step
//! points, and the closed loop's stiffness warning fires for gains too large for the step
//! on every robot kind, and for none of the shipped scenarios.

use std::path::PathBuf;

use passim::model::JointLimits;
use passim::nalgebra::{DMatrix, DVector};
use passim::sim::DynStepPoint;
use passim::study::{JointLimitObserver, LimitKind, LimitedQuantity};
use passim::{DynRecord, RobotModel, Scenario, Status, UrdfScenario};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn read(path: &str) -> String {
    std::fs::read_to_string(repo().join(path)).unwrap()
}

/// `scenarios/tiago.toml` over `horizon` with one PBC run, no payload, `arm_1_joint` from
/// `start` towards a reference at `target`, continuous-time control, and `limits` (TOML
/// of the `[limits]` table, or empty).
fn tiago_towards(horizon: f64, start: f64, target: f64, limits: &str) -> UrdfScenario {
    let mut t: toml::Table = toml::from_str(&read("scenarios/tiago.toml")).unwrap();
    t.remove("payload");
    t.remove("report");
    t["simulation"]["horizon"] = horizon.into();
    t["simulation"]["output_interval"] = 0.001.into();
    t["metrics"]["windows"] = toml::Value::Array(Vec::new());
    let pbc = t["run"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["name"].as_str() == Some("pbc-nominal"))
        .unwrap()
        .clone();
    t["run"] = toml::Value::Array(vec![pbc]);
    t["reference"]["joints"]["arm_1_joint"] = toml::from_str::<toml::Table>(&format!("offset = {target}"))
        .unwrap()
        .into();
    t["initial"]["eta"]["arm_1_joint"] = start.into();
    if !limits.is_empty() {
        t.insert("limits".into(), toml::from_str::<toml::Table>(limits).unwrap().into());
    }
    UrdfScenario::from_toml(&toml::to_string(&t).unwrap(), "t.toml", &repo().join("scenarios")).unwrap()
}

/// Stop stiffnesses of TIAGo's wrist joints soft enough for RK4 at 1 ms (N·m/rad).
const WRIST: &str = "arm_5_joint = 100.0, arm_6_joint = 100.0, arm_7_joint = 100.0";

fn run(sc: &UrdfScenario) -> Vec<DynRecord> {
    let mut out = Vec::new();
    let outcome = sc.simulate(0, &mut |r: &DynRecord| out.push(r.clone())).unwrap();
    assert_eq!(outcome.status, Status::Completed);
    out
}

#[test]
fn a_stop_holds_the_joint_at_its_limit_within_the_penetration_its_stiffness_allows() {
    let k = 1.0e4;
    let stopped = tiago_towards(
        1.0,
        2.7,
        2.9,
        &format!("enforce = true\nstiffness = {{ \"*\" = {k}, {WRIST} }}"),
    );
    let free = tiago_towards(1.0, 2.7, 2.9, "");
    assert!(stopped.stops.is_some() && free.stops.is_none());
    let names = stopped.robot.coordinates();
    let j = names.iter().position(|n| n == "arm_1_joint").unwrap();
    let upper = stopped.robot.limits()[j].upper;
    // TIAGo's URDF: 2.74889357189 rad.
    assert_eq!(upper, 2.74889357189);
    // Without the stop the joint follows its reference past the limit.
    let max_free = run(&free).iter().map(|r| r.eta[j]).fold(f64::NEG_INFINITY, f64::max);
    assert!(max_free > upper + 0.1, "{max_free}");
    // With it: at most the penetration of a spring k hit by the largest torque τ the
    // plant receives there (twice the static τ/k, a suddenly applied load), plus that of
    // the kinetic energy it arrives with, ½ I v² = ½ k δ² (I = D_ii at the initial state,
    // an upper bound on the inertia the joint shows).
    let records = run(&stopped);
    let tau = records.iter().map(|r| r.tau[j].abs()).fold(0.0, f64::max);
    let v = records.iter().map(|r| r.v[j].abs()).fold(0.0, f64::max);
    let robot = &stopped.robot;
    let mut pose = RobotModel::empty_pose(robot);
    let eta = DVector::from_vec(stopped.initial.eta.clone());
    RobotModel::set_pose(robot, &stopped.initial.base, &eta, &mut pose);
    let mut ws = RobotModel::workspace(robot);
    let mut d = DMatrix::zeros(names.len(), names.len());
    let zero = DVector::zeros(names.len());
    RobotModel::inertia(robot, &mut ws, &pose, &stopped.plant_alpha, &zero, &mut d);
    let inertia = d[(j, j)];
    let penetration = 2.0 * tau / k + v * (inertia / k).sqrt();
    let max_stopped = records.iter().map(|r| r.eta[j]).fold(f64::NEG_INFINITY, f64::max);
    assert!(
        max_stopped > upper,
        "the reference pushes it into the stop: {max_stopped}"
    );
    assert!(
        max_stopped <= upper + penetration && penetration < 0.01,
        "{max_stopped} against {upper} + {penetration} (τ {tau}, v {v}, I {inertia})"
    );
    // It settles at the static penetration of its last torque.
    let last = records.last().unwrap();
    approx::assert_abs_diff_eq!(last.eta[j] - upper, last.tau[j].abs() / k, epsilon = 2e-4);
    // The stop's stiffness is fine for the step at this inertia: no warning.
    assert!(stopped.warnings.is_empty(), "{:?}", stopped.warnings);
}

#[test]
fn a_stop_too_stiff_for_the_step_is_a_warning() {
    // The default stiffness (1e4 N·m/rad) is too stiff for the wrist's small inertias at
    // 1 ms: a warning for each of arm_5..7.
    let sc = tiago_towards(0.01, 2.7, 2.9, "enforce = true");
    let stiff: Vec<&str> = sc.warnings.iter().filter_map(|w| w.split('`').nth(1)).collect();
    assert_eq!(
        stiff,
        ["arm_5_joint", "arm_6_joint", "arm_7_joint"],
        "{:?}",
        sc.warnings
    );
    let sc = tiago_towards(
        0.01,
        2.7,
        2.9,
        "enforce = true\nstiffness = { \"*\" = 1e4, arm_5_joint = 100.0, arm_6_joint = 100.0, arm_7_joint = 1e9 }",
    );
    assert_eq!(sc.warnings.len(), 1, "{:?}", sc.warnings);
    let w = &sc.warnings[0];
    assert!(
        w.starts_with("t.toml: the joint stop of `arm_7_joint` is stiff for RK4"),
        "{w}"
    );
    assert!(w.contains("> 2.785"), "{w}");
}

fn point(t: f64, eta: f64) -> (f64, [f64; 1]) {
    (t, [eta])
}

#[test]
fn time_outside_is_the_trapezoidal_rule_on_the_step_points() {
    let limits = [JointLimits {
        lower: -1.0,
        upper: 1.0,
        effort: 0.0,
        velocity: 2.0,
        damping: 0.0,
        friction: 0.0,
    }];
    let mut obs = JointLimitObserver::new(&["j".to_string()], &limits);
    // The state: inside, then outside above from t = 0.2 to 0.5 (four step points), back.
    let states = [0.0, 0.5, 1.2, 1.5, 1.1, 1.3, 0.9, 0.0];
    for (k, &x) in states.iter().enumerate() {
        let (t, eta) = point(0.1 * k as f64, x);
        obs.observe_point(&DynStepPoint {
            t,
            error: &[0.0],
            effort: 0.0,
            eta: &eta,
            v: &[3.0],
            eta_d: &[0.0],
            v_d: &[0.0],
        });
    }
    let v = obs.violations();
    assert_eq!(v.len(), 2, "{v:?}");
    let upper = v.iter().find(|x| x.limit == LimitKind::Upper).unwrap();
    assert_eq!(
        (upper.what, upper.value, upper.extreme),
        (LimitedQuantity::State, 1.0, 1.5)
    );
    // Half of [0.1, 0.2], all of [0.2, 0.5], half of [0.5, 0.6].
    approx::assert_abs_diff_eq!(upper.time, 0.05 + 0.3 + 0.05, epsilon = 1e-12);
    assert_eq!(
        upper.text(false),
        "j state above its upper limit 1 rad for 0.40 s (max 1.5 rad)"
    );
    let rate = v.iter().find(|x| x.limit == LimitKind::Velocity).unwrap();
    approx::assert_abs_diff_eq!(rate.time, 0.7, epsilon = 1e-12);
    assert_eq!(rate.extreme, 3.0);
    // The reference stayed inside.
    assert!(v.iter().all(|x| x.what == LimitedQuantity::State));
}

/// Every gain of every run of `text` (not `Γ_α`) times `factor`.
fn scaled_gains(text: &str, factor: f64) -> String {
    fn scale(v: &mut toml::Value, f: f64) {
        match v {
            toml::Value::Float(x) => *x *= f,
            toml::Value::Integer(i) => *v = toml::Value::Float(*i as f64 * f),
            toml::Value::Array(a) => a.iter_mut().for_each(|x| scale(x, f)),
            toml::Value::Table(t) => t.iter_mut().for_each(|(_, x)| scale(x, f)),
            _ => {}
        }
    }
    let mut t: toml::Table = toml::from_str(text).unwrap();
    for run in t["run"].as_array_mut().unwrap() {
        let c = run["controller"].as_table_mut().unwrap();
        for key in ["kp", "kd", "kd1", "gamma", "gamma_d"] {
            if let Some(v) = c.get_mut(key) {
                scale(v, factor);
            }
        }
    }
    toml::to_string(&t).unwrap()
}

#[test]
fn gains_a_thousand_times_too_large_for_the_step_are_a_warning_on_every_robot_kind() {
    for file in ["scenarios/paper.toml", "scenarios/paper-rigid.toml"] {
        let sc = Scenario::from_toml(&scaled_gains(&read(file), 1000.0), "big.toml").unwrap();
        let warnings = sc.warnings("big.toml");
        for run in &sc.runs {
            let head = format!("big.toml: run `{}`: gain `", run.name);
            assert!(
                warnings.iter().any(|w| w.starts_with(&head) && w.contains("> 2.785")),
                "{file}: {}: {warnings:#?}",
                run.name
            );
        }
        // The warning is no false alarm: with the gains 1000 times too large, runs diverge.
        let mut big = sc.clone();
        big.simulation.horizon = 0.5;
        let pbc = big.run_index("pbc-nominal").unwrap();
        assert!(
            matches!(
                big.simulate(pbc, &mut |_: &passim::Record| {}).status,
                Status::Diverged { .. }
            ),
            "{file}"
        );
    }
    let text = scaled_gains(&read("scenarios/tiago.toml"), 1000.0);
    let sc = UrdfScenario::from_toml(&text, "big.toml", &repo().join("scenarios")).unwrap();
    for run in &sc.file.runs {
        let head = format!("big.toml: run `{}`: gain `", run.name);
        assert!(
            sc.warnings.iter().any(|w| w.starts_with(&head)),
            "{}: {:#?}",
            run.name,
            sc.warnings
        );
    }
    // Sampled-data control checks the sample period against the held torque's bound 2.
    let mut t: toml::Table = toml::from_str(&read("scenarios/drift.toml")).unwrap();
    t["simulation"]["sample_period"] = 0.01.into();
    let sc = Scenario::from_toml(&scaled_gains(&toml::to_string(&t).unwrap(), 30.0), "held.toml").unwrap();
    let w = sc.warnings("held.toml");
    assert!(
        w.iter()
            .any(|w| w.contains("for the sample period") && w.contains("> 2 ")),
        "{w:#?}"
    );
}

#[test]
fn the_shipped_scenarios_give_no_stiffness_warning() {
    for file in ["paper.toml", "paper-rigid.toml", "drift.toml"] {
        let sc = Scenario::from_toml(&read(&format!("scenarios/{file}")), file).unwrap();
        assert_eq!(sc.warnings(file), Vec::<String>::new(), "{file}");
    }
    for file in ["tiago.toml", "tiago-drift.toml"] {
        let sc = UrdfScenario::load(&repo().join("scenarios").join(file)).unwrap();
        assert_eq!(sc.warnings, Vec::<String>::new(), "{file}");
    }
}
