//! `scenarios/tiago.toml` loaded: per-joint values resolved in the robot's coordinate
//! order (tables by name, `"*"`, numbers), the adaptation restricted to the named body,
//! the payload turned into its body's 10 parameters, plant factors applied; and a short
//! run of each controller on it completes.

use std::path::{Path, PathBuf};

use approx::assert_relative_eq;
use passim::{DynController, DynMetricsObserver, PerName, Status, UrdfScenario};

fn tiago() -> UrdfScenario {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/tiago.toml");
    UrdfScenario::load(&path).unwrap()
}

#[test]
fn per_joint_values_follow_the_robots_coordinate_order() {
    let sc = tiago();
    let names = sc.robot.coordinates();
    let torso = names.iter().position(|n| n == "torso_lift_joint").unwrap();
    let arm_7 = names.iter().position(|n| n == "arm_7_joint").unwrap();
    let DynController::Pid { kp, kd, .. } = &sc.controllers[0] else {
        panic!("run 0 is PID")
    };
    assert_eq!(kp.len(), 12);
    assert_eq!(kp[torso], 7300.0);
    assert_eq!(kd[arm_7], 0.0016);
    let DynController::ComputedTorque { kp, .. } = &sc.controllers[3] else {
        panic!("run 3 is computed torque")
    };
    assert_eq!(kp, &vec![25.0; 12]);
    // Initial state and references by name; joints without a value start at 0.
    assert_eq!(sc.initial.eta[torso], 0.15);
    assert_eq!(sc.initial.eta[0], 0.0);
    assert_eq!(sc.reference.joints.len(), 10);
    assert_relative_eq!(sc.reference.joints[torso - 2].value(0.0), 0.15, epsilon = 1e-15);
}

#[test]
fn a_name_table_with_a_default_and_an_array_resolve() {
    let names: Vec<String> = ["a", "b", "c"].map(String::from).to_vec();
    let table = PerName::Named([("*".to_string(), 2.0), ("b".to_string(), 5.0)].into_iter().collect());
    assert_eq!(table.resolve(&names, "f.toml", "k", None).unwrap(), vec![2.0, 5.0, 2.0]);
    assert_eq!(
        PerName::List(vec![1.0, 2.0, 3.0])
            .resolve(&names, "f.toml", "k", None)
            .unwrap(),
        vec![1.0, 2.0, 3.0]
    );
    let short = PerName::List(vec![1.0])
        .resolve(&names, "f.toml", "k", None)
        .unwrap_err();
    assert!(short.to_string().contains("a, b, c"), "{short}");
    let missing = PerName::Named([("a".to_string(), 1.0)].into_iter().collect());
    assert_eq!(
        missing.resolve(&names, "f.toml", "k", Some(0.0)).unwrap(),
        vec![1.0, 0.0, 0.0]
    );
    let err = missing.resolve(&names, "f.toml", "k", None).unwrap_err().to_string();
    assert!(err.contains("f.toml") && err.contains("`k.b`"), "{err}");
}

#[test]
fn adaptation_and_payload_act_on_the_named_body() {
    let sc = tiago();
    let bodies: Vec<&str> = sc.robot.bodies().collect();
    let b = bodies.iter().position(|l| *l == "arm_7_link").unwrap();
    let DynController::Apbc { gamma_alpha, .. } = &sc.controllers[2] else {
        panic!("run 2 is APBC")
    };
    assert_eq!(gamma_alpha.len(), 10 * bodies.len());
    for (k, g) in gamma_alpha.iter().enumerate() {
        let want = match (k / 10 == b, k % 10) {
            (true, 0) => 10.0,
            (true, _) => 0.1,
            (false, _) => 0.0,
        };
        assert_eq!(*g, want, "Γ_α[{k}]");
    }
    // 1.5 kg at (0, 0, 0.046) in arm_7_link: m, m c, m (cᵀc 1 − c cᵀ).
    let step = &sc.payload_steps[0];
    assert_eq!(step.start, 10.0);
    let (m, z) = (1.5, 0.046);
    let want = [m, 0.0, 0.0, m * z, m * z * z, 0.0, m * z * z, 0.0, 0.0, 0.0];
    for (k, d) in step.delta.iter().enumerate() {
        let w = if k / 10 == b { want[k % 10] } else { 0.0 };
        assert_relative_eq!(*d, w, epsilon = 1e-15);
    }
    // Only payload runs carry it.
    let nominal = sc.run_index("apbc-nominal").unwrap();
    let payload = sc.run_index("apbc-payload").unwrap();
    assert!(sc.plant(nominal).steps.is_empty());
    assert_eq!(sc.plant(payload).steps.len(), 1);
}

#[test]
fn plant_factors_scale_a_bodys_parameters() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/tiago.toml");
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace("[initial]", "[plant]\nfactors = { arm_6_link = 1.5 }\n\n[initial]");
    let sc = UrdfScenario::from_toml(&text, "tiago.toml", path.parent().unwrap_or(Path::new("."))).unwrap();
    let b = sc.robot.bodies().position(|l| l == "arm_6_link").unwrap();
    let urdf = sc.robot.parameters();
    for k in 0..urdf.len() {
        let f = if k / 10 == b { 1.5 } else { 1.0 };
        assert_eq!(sc.plant_alpha[k], urdf[k] * f, "α[{k}]");
    }
}

#[test]
fn every_controller_runs_on_tiago() {
    let mut sc = tiago();
    sc.file.simulation.horizon = 0.05;
    sc.file.metrics.windows.clear();
    for i in 0..sc.file.runs.len() {
        let mut m = DynMetricsObserver::new(&[], sc.robot.n());
        let outcome = sc.simulate(i, &mut m).unwrap();
        assert_eq!(outcome.status, Status::Completed, "{}", sc.file.runs[i].name);
        assert_eq!(outcome.steps, 50);
        assert!(m.effort() > 0.0);
    }
}
