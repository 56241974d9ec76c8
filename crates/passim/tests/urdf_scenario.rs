//! `scenarios/tiago.toml` loaded: per-joint values resolved in the robot's coordinate
//! order (tables by name, `"*"`, numbers), the adaptation restricted to the named body,
//! the payload turned into its body's 10 parameters, plant factors applied; and a short
//! run of each controller on it completes.

use std::path::{Path, PathBuf};

use approx::assert_relative_eq;
use passim::study::{DynMetricsObserver, PerName};
use passim::{DynController, Status, UrdfScenario};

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

/// `scenarios/tiago.toml` with its payload on `link` at `point`.
fn tiago_with_payload(link: &str, point: [f64; 3]) -> Result<UrdfScenario, passim::ScenarioError> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/tiago.toml");
    let mut t: toml::Table = toml::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    t["payload"][0]["link"] = link.into();
    t["payload"][0]["point"] = toml::Value::Array(point.iter().map(|&c| c.into()).collect());
    UrdfScenario::from_toml(&toml::to_string(&t).unwrap(), "tiago.toml", path.parent().unwrap())
}

#[test]
// The joints' rpy as the URDF writes them (1.57079632679, not π/2).
#[allow(clippy::approx_constant)]
fn a_payload_on_a_link_merged_by_fixed_joints_is_the_same_payload_on_its_body() {
    use passim::model::urdf::rpy_matrix;
    use passim::nalgebra::Vector3;
    // arm_tool_link hangs on arm_7_link by the fixed arm_tool_joint (xyz 0 0 0.046, a
    // rotation); its origin is the point (0, 0, 0.046) of arm_7_link.
    let on_tool = tiago_with_payload("arm_tool_link", [0.0; 3]).unwrap();
    let on_body = tiago_with_payload("arm_7_link", [0.0, 0.0, 0.046]).unwrap();
    assert_eq!(on_tool.payload_steps, on_body.payload_steps);
    // wrist_ft_tool_link, three fixed joints below arm_7_link: the point carried through
    // each joint's origin and rotation (the URDF's numbers, composed here by hand).
    let p = Vector3::new(0.01, -0.02, 0.03);
    let half = 1.57079632679;
    let joints = [
        ([half, -half, 3.14159265359], [0.0, 0.0, 0.046]),
        ([half, 0.0, half], [0.00785, 0.0, 0.0]),
        ([-half, -half, 0.0], [0.0, 0.0, 0.012725]),
    ];
    let mut in_body = p;
    for (rpy, xyz) in joints.iter().rev() {
        in_body = Vector3::new(xyz[0], xyz[1], xyz[2]) + rpy_matrix(rpy[0], rpy[1], rpy[2]) * in_body;
    }
    let deep = tiago_with_payload("wrist_ft_tool_link", [p.x, p.y, p.z]).unwrap();
    let direct = tiago_with_payload("arm_7_link", [in_body.x, in_body.y, in_body.z]).unwrap();
    let b = deep.robot.bodies().position(|n| n == "arm_7_link").unwrap();
    let (d, e) = (&deep.payload_steps[0].delta, &direct.payload_steps[0].delta);
    for k in 0..d.len() {
        assert!((d[k] - e[k]).abs() <= 1e-14, "delta[{k}]: {} vs {}", d[k], e[k]);
        if k / 10 != b {
            assert_eq!(d[k], 0.0, "delta[{k}]: only arm_7_link's parameters change");
        }
    }
    // The first moment is m times the point in the body's frame, not in the link's.
    assert!((d[b * 10 + 3] - 1.5 * in_body.z).abs() < 1e-14);
    assert!((in_body - p).norm() > 0.05, "the frames differ: {in_body} vs {p}");
    // A name that is no link is refused with the links there are.
    let e = tiago_with_payload("gripper", [0.0; 3]).unwrap_err().to_string();
    assert!(
        e.contains("payload[0].link") && e.contains("wrist_ft_tool_link") && e.contains("arm_7_link"),
        "{e}"
    );
}
