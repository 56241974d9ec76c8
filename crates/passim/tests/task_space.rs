//! Task-space PBC on TIAGo (`scenarios/tiago-reach.toml`, shortened): the frame's
//! recorded position is the kinematics' at the recorded state, its recorded reference is
//! the reference's, and the nominal run's error decays to the damping's small residual.

use std::path::PathBuf;

use approx::assert_abs_diff_eq;
use passim::{DynRecord, Frames, UrdfScenario};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn reach(horizon: f64) -> UrdfScenario {
    let text = std::fs::read_to_string(repo().join("scenarios/tiago-reach.toml")).unwrap();
    let mut t: toml::Table = toml::from_str(&text).unwrap();
    t["simulation"]["horizon"] = toml::Value::Float(horizon);
    t["metrics"]["windows"] = toml::Value::Array(Vec::new());
    t["payload"][0]["start"] = toml::Value::Float(horizon / 2.0);
    UrdfScenario::from_toml(&toml::to_string(&t).unwrap(), "t.toml", &repo().join("scenarios")).unwrap()
}

fn records(sc: &UrdfScenario, run: &str) -> Vec<DynRecord> {
    let index = sc.file.runs.iter().position(|r| r.name == run).unwrap();
    let mut out = Vec::new();
    let outcome = sc.simulate(index, &mut |r: &DynRecord| out.push(r.clone())).unwrap();
    assert_eq!(outcome.status, passim::Status::Completed, "{run}");
    out
}

#[test]
fn nominal_task_pbc_tracks_the_circle() {
    let sc = reach(6.0);
    let task = sc.file.task.as_ref().unwrap();
    let rec = records(&sc, "task-pbc-nominal");
    let mut ws = sc.robot.frame_workspace();
    for r in &rec {
        let t = r.task.expect("task record");
        let f = sc
            .robot
            .frame(&mut ws, r.q.as_slice(), r.v.as_slice(), &task.frame)
            .unwrap();
        let d = task.reference.sample(r.t);
        for (k, (p, pd)) in f.position.iter().zip(d.position.iter()).enumerate() {
            assert_abs_diff_eq!(t[k], *p, epsilon = 1e-12);
            assert_abs_diff_eq!(t[3 + k], *pd, epsilon = 1e-12);
        }
    }
    let late: Vec<f64> = rec
        .iter()
        .filter(|r| r.t >= 5.0)
        .map(|r| passim::table::task_error(&r.task.unwrap()))
        .collect();
    assert!(!late.is_empty());
    let worst = late.iter().copied().fold(0.0, f64::max);
    // The study measures 2.5e-6 m over 5–10 s (docs/task-space.md); 1e-4 m is the bar.
    assert!(worst < 1e-4, "late task error {worst} m");
}

#[test]
fn adaptive_task_pbc_records_its_estimates() {
    let sc = reach(1.0);
    let rec = records(&sc, "task-apbc-payload");
    let last = rec.last().unwrap();
    assert!(last.alpha_hat.is_some() && last.tau_hat.is_some() && last.task.is_some());
    assert!(last.is_finite());
}
