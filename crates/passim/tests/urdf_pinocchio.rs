//! The URDF path against Pinocchio (`references/pinocchio_urdf.py`): `D`, `h = F v + N`,
//! `N` and `v̇` of every shipped URDF robot at 20 random states each, within 1e-9 of the
//! largest entry of the same quantity (norm-wise relative error).

use std::path::PathBuf;

use passim::model::urdf;
use passim::model::urdf::UrdfOptions;
use serde_json::Value;

const TOL: f64 = 1e-9;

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

/// Largest |got − want| over the largest |want| (or 1e-300 if all zero).
fn rel_error(got: &[f64], want: &[f64]) -> f64 {
    assert_eq!(got.len(), want.len());
    let scale = want.iter().fold(0.0_f64, |m, w| m.max(w.abs())).max(1e-300);
    got.iter().zip(want).fold(0.0_f64, |m, (g, w)| m.max((g - w).abs())) / scale
}

#[test]
fn urdf_robots_agree_with_pinocchio() {
    let text = std::fs::read_to_string(repo().join("crates/passim/tests/data/urdf_pinocchio.json")).unwrap();
    let data: Value = serde_json::from_str(&text).unwrap();
    let robots = data["robots"].as_array().unwrap();
    assert_eq!(robots.len(), 3);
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
        let mut ws = robot.workspace();
        let mut worst = [0.0_f64; 4];
        let cases = r["cases"].as_array().unwrap();
        assert_eq!(cases.len(), 20);
        for c in cases {
            let (q, v, tau) = (numbers(&c["q"]), numbers(&c["v"]), numbers(&c["tau"]));
            let out = robot.dynamics(&mut ws, &q, &v).clone();
            // The JSON stores D row by row; D is symmetric, so column-major is the same.
            let errs = [
                rel_error(out.d.as_slice(), &numbers(&c["D"])),
                rel_error(out.h.as_slice(), &numbers(&c["h"])),
                rel_error(out.n.as_slice(), &numbers(&c["N"])),
                rel_error(
                    robot.forward_dynamics(&mut ws, &q, &v, &tau).unwrap().as_slice(),
                    &numbers(&c["vdot"]),
                ),
            ];
            for (w, e) in worst.iter_mut().zip(errs) {
                *w = w.max(e);
            }
        }
        println!(
            "{file}: worst relative error D {:.1e}, h {:.1e}, N {:.1e}, vdot {:.1e}",
            worst[0], worst[1], worst[2], worst[3]
        );
        for (what, e) in ["D", "h", "N", "vdot"].iter().zip(worst) {
            assert!(e <= TOL, "{file}: {what} differs from Pinocchio by {e:e} relative");
        }
    }
}
