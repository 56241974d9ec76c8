//! `passim kinematics`: the JSON it prints is the library's [`Frames::frame`] at the same
//! state, for a TIAGo link and the closed-form models' end effector; the keys and shapes
//! are those docs/task-space.md states.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use approx::{assert_abs_diff_eq, assert_ulps_eq};
use passim::model::urdf::UrdfOptions;
use passim::model::{urdf, FrameKinematics, Frames};
use passim::{MobileManipulator, ModelKind, Parameters};
use serde_json::Value;

mod common;
use common::BIN;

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

fn rows(v: &Value, nr: usize, nc: usize) -> Vec<Vec<f64>> {
    let rows = v.as_array().unwrap();
    assert_eq!(rows.len(), nr);
    rows.iter()
        .map(|r| {
            let r: Vec<f64> = r.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
            assert_eq!(r.len(), nc);
            r
        })
        .collect()
}

fn vector(v: &Value, n: usize) -> Vec<f64> {
    let v: Vec<f64> = v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    assert_eq!(v.len(), n);
    v
}

/// The printed numbers are the library's: the binary prints the shortest round-trip form,
/// which serde_json's default parser reads back within an ulp.
fn assert_same(printed: &Value, f: &FrameKinematics) {
    let n = f.jacobian.ncols();
    let p = vector(&printed["position"], 3);
    let rot = rows(&printed["rotation"], 3, 3);
    let jac = rows(&printed["jacobian"], 6, n);
    let bias = vector(&printed["bias"], 6);
    for i in 0..3 {
        assert_ulps_eq!(p[i], f.position[i], max_ulps = 1);
        for (j, x) in rot[i].iter().enumerate() {
            assert_ulps_eq!(*x, f.rotation[(i, j)], max_ulps = 1);
        }
    }
    for i in 0..6 {
        assert_ulps_eq!(bias[i], f.bias[i], max_ulps = 1);
        for (j, x) in jac[i].iter().enumerate() {
            assert_ulps_eq!(*x, f.jacobian[(i, j)], max_ulps = 1);
        }
    }
}

fn list(x: &[f64]) -> String {
    x.iter().map(f64::to_string).collect::<Vec<_>>().join(",")
}

#[test]
fn a_tiago_link_prints_the_librarys_frame() {
    let file = robots().join("tiago/tiago.urdf");
    let robot = urdf::load(&file, &UrdfOptions::default()).unwrap();
    let q: Vec<f64> = (0..robot.nq()).map(|i| 0.37 * i as f64 - 1.1).collect();
    let v: Vec<f64> = (0..robot.n()).map(|i| 0.9 - 0.17 * i as f64).collect();
    let out = json(&passim(&[
        "kinematics",
        "--urdf",
        file.to_str().unwrap(),
        "--frame",
        "arm_tool_link",
        &format!("--q={}", list(&q)),
        &format!("--v={}", list(&v)),
        "--wheels",
        "wheel_right_joint,wheel_left_joint",
    ]));
    assert_eq!(out["frame"], "arm_tool_link");
    assert_eq!(out["urdf"], file.to_str().unwrap());
    let names: Vec<&str> = out["coordinates"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_str().unwrap())
        .collect();
    assert_eq!(names, robot.coordinates());
    let mut ws = robot.frame_workspace();
    assert_same(&out, robot.frame(&mut ws, &q, &v, "arm_tool_link").unwrap());
}

#[test]
fn the_closed_form_models_print_their_end_effector() {
    let q = [0.4, -1.2, 0.7, 0.3, -2.1];
    let v = [0.8, -0.3, 1.1, 0.6];
    for kind in [ModelKind::Paper, ModelKind::Rigid] {
        let out = json(&passim(&[
            "kinematics",
            "--model",
            kind.name(),
            &format!("--q={}", list(&q)),
            &format!("--v={}", list(&v)),
            "--param",
            "l2=0.7",
        ]));
        assert_eq!(out["frame"], "end_effector");
        assert_eq!(out["model"], kind.name());
        let mut p = Parameters::default();
        p.set("l2", 0.7).unwrap();
        let robot = MobileManipulator::new(kind, p.geometry());
        let mut ws = robot.frame_workspace();
        let f = robot.frame(&mut ws, &q, &v, "end_effector").unwrap();
        assert_same(&out, f);
        // The tip is l2 from joint 2.
        let joint2 = robot.arm_points(&passim::Vector5::from_column_slice(&q))[1];
        let d: f64 = (0..3).map(|i| (f.position[i] - joint2[i]).powi(2)).sum::<f64>().sqrt();
        assert_abs_diff_eq!(d, 0.7, epsilon = 1e-12);
    }
    // --frame picks another frame.
    let out = json(&passim(&[
        "kinematics",
        "--frame",
        "base",
        "--q=1,2,0.5,0,0",
        "--v=1,1,0,0",
    ]));
    assert_eq!(out["frame"], "base");
    assert_eq!(vector(&out["position"], 3), [1.0, 2.0, 0.0]);
}
