//! Frame kinematics against Pinocchio (`references/pinocchio_frames.py`): the position,
//! rotation, reduced Jacobian `J = J_frame S` and bias `J̇ η̇` of links of TIAGo and of
//! `robots/paper-rigid.urdf` (10 random states each), and of the closed-form models'
//! frames (`rigid` and `paper`, 10 states each, half with random geometry). Every entry
//! within 1e-12 of Pinocchio's, relative to the largest entry of the same quantity when
//! that exceeds 1 (absolute otherwise).

use std::path::PathBuf;

use passim::model::urdf::UrdfOptions;
use passim::model::{urdf, FrameKinematics, Frames};
use passim::{MobileManipulator, ModelKind, Parameters};
use serde_json::Value;

const TOL: f64 = 1e-12;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn numbers(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(items) => items.iter().flat_map(numbers).collect(),
        Value::Number(x) => vec![x.as_f64().unwrap()],
        other => panic!("not a number: {other}"),
    }
}

/// Largest |got − want| over max(1, largest |want|).
fn error(got: &[f64], want: &[f64]) -> f64 {
    assert_eq!(got.len(), want.len());
    let scale = want.iter().fold(1.0_f64, |m, w| m.max(w.abs()));
    got.iter().zip(want).fold(0.0_f64, |m, (g, w)| m.max((g - w).abs())) / scale
}

/// A matrix's entries row by row.
fn rows(m: impl Fn(usize, usize) -> f64, nr: usize, nc: usize) -> Vec<f64> {
    (0..nr)
        .flat_map(|i| (0..nc).map(move |j| (i, j)))
        .map(|(i, j)| m(i, j))
        .collect()
}

/// Errors of position, rotation, Jacobian and bias against one frame of the JSON.
fn errors(f: &FrameKinematics, want: &Value) -> [f64; 4] {
    let n = f.jacobian.ncols();
    [
        error(f.position.as_slice(), &numbers(&want["position"])),
        error(&rows(|i, j| f.rotation[(i, j)], 3, 3), &numbers(&want["rotation"])),
        error(&rows(|i, j| f.jacobian[(i, j)], 6, n), &numbers(&want["jacobian"])),
        error(f.bias.as_slice(), &numbers(&want["bias"])),
    ]
}

fn check(label: &str, worst: [f64; 4], frames: usize) {
    println!(
        "{label}: {frames} frame evaluations, worst error position {:.1e}, rotation {:.1e}, jacobian {:.1e}, bias {:.1e}",
        worst[0], worst[1], worst[2], worst[3]
    );
    for (what, e) in ["position", "rotation", "jacobian", "bias"].iter().zip(worst) {
        assert!(e <= TOL, "{label}: {what} differs from Pinocchio by {e:e}");
    }
}

fn data() -> Value {
    let text = std::fs::read_to_string(repo().join("crates/passim/tests/data/frames_pinocchio.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

#[test]
fn urdf_link_frames_agree_with_pinocchio() {
    let data = data();
    let robots = data["robots"].as_array().unwrap();
    assert_eq!(robots.len(), 2);
    for r in robots {
        let file = r["urdf"].as_str().unwrap();
        let robot = urdf::load(&repo().join(file), &UrdfOptions::default()).unwrap();
        let names: Vec<&str> = r["coordinates"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c.as_str().unwrap())
            .collect();
        assert_eq!(robot.coordinates(), names.as_slice(), "{file}");
        let mut ws = robot.frame_workspace();
        let (mut worst, mut count) = ([0.0_f64; 4], 0);
        let cases = r["cases"].as_array().unwrap();
        assert_eq!(cases.len(), 10);
        for c in cases {
            let (q, v) = (numbers(&c["q"]), numbers(&c["v"]));
            for (name, want) in c["frames"].as_object().unwrap() {
                let f = robot.frame(&mut ws, &q, &v, name).unwrap();
                for (w, e) in worst.iter_mut().zip(errors(f, want)) {
                    *w = w.max(e);
                }
                count += 1;
            }
        }
        check(file, worst, count);
    }
}

#[test]
fn closed_form_frames_agree_with_pinocchio() {
    let data = data();
    let models = data["models"].as_array().unwrap();
    assert_eq!(models.len(), 2);
    for m in models {
        let kind = ModelKind::parse(m["model"].as_str().unwrap()).unwrap();
        let (mut worst, mut count) = ([0.0_f64; 4], 0);
        let cases = m["cases"].as_array().unwrap();
        assert_eq!(cases.len(), 10);
        for c in cases {
            let mut p = Parameters::default();
            for (name, value) in c["geometry"].as_object().unwrap() {
                p.set(name, value.as_f64().unwrap()).unwrap();
            }
            let robot = MobileManipulator::new(kind, p.geometry());
            let mut ws = robot.frame_workspace();
            let (q, v) = (numbers(&c["q"]), numbers(&c["v"]));
            let frames = c["frames"].as_object().unwrap();
            assert_eq!(frames.len(), robot.frame_names().len());
            for (name, want) in frames {
                let f = robot.frame(&mut ws, &q, &v, name).unwrap();
                for (w, e) in worst.iter_mut().zip(errors(f, want)) {
                    *w = w.max(e);
                }
                count += 1;
            }
        }
        check(kind.name(), worst, count);
    }
}
