//! `passim dynamics --urdf`: the paper's robot read from `robots/paper-rigid.urdf` prints
//! the `rigid` model's D, F, N and v̇; TIAGo prints 12 named coordinates; bad input gets
//! one `error:` line naming the file or argument, and exit code 2.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

mod common;
use common::{TempDir, BIN};

fn passim(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().expect("the passim binary runs")
}

fn robots() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots")
}

fn json(out: &Output) -> Value {
    assert_eq!(
        out.status.code(),
        Some(0),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn flat(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(a) => a.iter().flat_map(flat).collect(),
        Value::Number(x) => vec![x.as_f64().unwrap()],
        other => panic!("{other}"),
    }
}

fn assert_one_error_line(what: &str, out: &Output, expected: &[&str]) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{what}: panicked: {stderr}");
    assert_eq!(out.status.code(), Some(2), "{what}: stderr: {stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{what}: {stderr}");
    assert!(stderr.starts_with("error"), "{what}: {stderr}");
    for e in expected {
        assert!(stderr.contains(e), "{what}: expected {e:?} in {stderr}");
    }
    assert!(out.stdout.is_empty(), "{what}: printed on stdout");
}

#[test]
fn paper_rigid_urdf_prints_the_rigid_models_matrices() {
    let urdf = robots().join("paper-rigid.urdf");
    let urdf = urdf.to_str().unwrap();
    let (q, v, tau) = ("0.4,-1.2,0.7,0.3,-2.1,0.9,-0.4", "0.8,-0.3,1.1,0.6", "1,-2,0.5,3");
    let general = json(&passim(&[
        "dynamics",
        "--urdf",
        urdf,
        &format!("--q={q}"),
        &format!("--v={v}"),
        &format!("--tau={tau}"),
    ]));
    let rigid = json(&passim(&[
        "dynamics",
        "--model",
        "rigid",
        "--q=0.4,-1.2,0.7,0.9,-0.4",
        &format!("--v={v}"),
        &format!("--tau={tau}"),
    ]));
    assert_eq!(
        general["coordinates"],
        serde_json::json!(["wheel_right_joint", "wheel_left_joint", "theta1", "theta2"])
    );
    for key in ["D", "F", "N", "vdot"] {
        let (a, b) = (flat(&general[key]), flat(&rigid[key]));
        assert_eq!(a.len(), b.len(), "{key}");
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() <= 1e-12 * y.abs().max(1.0), "{key}: {x} vs {y}");
        }
    }
    // h = F v + N.
    let (f, n, h) = (flat(&general["F"]), flat(&general["N"]), flat(&general["h"]));
    let v: Vec<f64> = v.split(',').map(|x| x.parse().unwrap()).collect();
    for i in 0..4 {
        let fv: f64 = (0..4).map(|j| f[4 * i + j] * v[j]).sum();
        assert!((fv + n[i] - h[i]).abs() <= 1e-12, "h[{i}]");
    }
}

#[test]
fn tiago_prints_twelve_named_coordinates_and_square_matrices() {
    let urdf = robots().join("tiago/tiago.urdf");
    let zeros = |n: usize| vec!["0"; n].join(",");
    let out = json(&passim(&[
        "dynamics",
        "--urdf",
        urdf.to_str().unwrap(),
        &format!("--q={}", zeros(15)),
        &format!("--v={}", zeros(12)),
        "--wheels",
        "wheel_right_joint,wheel_left_joint",
        "--wheel-radius",
        "0.0985",
    ]));
    assert_eq!(out["coordinates"].as_array().unwrap().len(), 12);
    assert_eq!(out["coordinates"][2], "torso_lift_joint");
    for key in ["D", "F"] {
        let rows = out[key].as_array().unwrap();
        assert_eq!(rows.len(), 12);
        assert!(rows.iter().all(|r| r.as_array().unwrap().len() == 12));
    }
    for key in ["N", "h", "vdot"] {
        assert_eq!(out[key].as_array().unwrap().len(), 12);
    }
    // At rest, h = N: the torso lift carries the weight above it.
    assert_eq!(out["h"], out["N"]);
    assert!(flat(&out["N"])[2] > 100.0);
}

#[test]
fn bad_urdf_input_gets_one_line_and_exit_2() {
    let rigid = robots().join("paper-rigid.urdf");
    let rigid = rigid.to_str().unwrap();
    let dir = TempDir::new("passim-urdf-cli", "bad");
    let write = |name: &str, text: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    let original = std::fs::read_to_string(rigid).unwrap();
    let point_mass = write(
        "point-mass.urdf",
        &original.replace(
            r#"<inertia ixx="0" ixy="0" ixz="0" iyy="0.12" iyz="0" izz="0.12"/>"#,
            r#"<inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>"#,
        ),
    );
    let floating = write(
        "floating.urdf",
        &original.replace(r#"name="theta2" type="revolute""#, r#"name="theta2" type="floating""#),
    );
    let mimic = write(
        "mimic.urdf",
        &original.replace(
            r#"<axis xyz="0 -1 0"/>"#,
            r#"<axis xyz="0 -1 0"/><mimic joint="theta1"/>"#,
        ),
    );
    let skew_wheel = write(
        "skew-wheel.urdf",
        &original.replacen(r#"<axis xyz="0 1 0"/>"#, r#"<axis xyz="0 1 0.2"/>"#, 1),
    );
    let not_xml = write("not-xml.urdf", "<robot name=\"x\"><link name=");
    let q = "--q=0,0,0,0,0,0,0";
    let v = "--v=0,0,0,0";
    let cases: Vec<(Vec<&str>, Vec<&str>)> = vec![
        (
            vec!["--urdf", "/nonexistent/robot.urdf", q, v],
            vec!["/nonexistent/robot.urdf", "cannot read"],
        ),
        (
            vec!["--urdf", &not_xml, q, v],
            vec!["not-xml.urdf", "not a complete XML document"],
        ),
        (
            vec!["--urdf", &point_mass, q, v],
            vec!["point-mass.urdf", "link2", "is zero"],
        ),
        (
            vec!["--urdf", &floating, q, v],
            vec!["floating.urdf", "theta2", "floating"],
        ),
        (vec!["--urdf", &mimic, q, v], vec!["mimic.urdf", "theta2", "mimic"]),
        (
            vec!["--urdf", &skew_wheel, q, v],
            vec!["skew-wheel.urdf", "wheel_right_joint", "not horizontal"],
        ),
        (vec!["--urdf", rigid, "--q=0,0,0,0,0", v], vec!["--q", "expected 7"]),
        (vec!["--urdf", rigid, q, "--v=0,0,x,0"], vec!["--v", "not a number"]),
        (vec!["--urdf", rigid, q, v, "--tau=1,2"], vec!["--tau", "expected 4"]),
        (
            vec!["--urdf", rigid, q, v, "--wheels", "wheel_right_joint"],
            vec!["--wheels", "RIGHT,LEFT"],
        ),
        (
            vec!["--urdf", rigid, q, v, "--wheels", "theta1,wheel_left_joint"],
            vec!["theta1", "continuous"],
        ),
        (
            vec!["--urdf", rigid, q, v, "--wheels", "nope,wheel_left_joint"],
            vec!["nope"],
        ),
        (
            vec!["--urdf", rigid, q, v, "--wheel-radius", "-0.1"],
            vec!["wheel radius", "> 0"],
        ),
        (
            vec!["--urdf", rigid, q, v, "--wheel-radius", "abc"],
            vec!["--wheel-radius"],
        ),
        (vec!["--urdf", rigid, q, v, "--param", "m_p=3"], vec!["--param"]),
        (vec![q, v, "--wheels", "a,b"], vec!["required"]),
    ];
    for (args, expected) in cases {
        let mut all = vec!["dynamics"];
        all.extend(&args);
        assert_one_error_line(&format!("{args:?}"), &passim(&all), &expected);
    }
}
