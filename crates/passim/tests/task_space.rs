//! Task-space PBC on TIAGo (`scenarios/tiago-reach.toml`, shortened): the frame's
//! recorded position is the kinematics' at the recorded state, its recorded reference is
//! the reference's, and the nominal run's error decays to the damping's small residual.
//! The same on the paper robot (`scenarios/paper-reach.toml`).

use std::path::PathBuf;

use approx::assert_abs_diff_eq;
use passim::model::Frames;
use passim::{DynRecord, UrdfScenario};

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
        .map(|r| passim::study::table::task_error(&r.task.unwrap()))
        .collect();
    assert!(!late.is_empty());
    let worst = late.iter().copied().fold(0.0, f64::max);
    // The study measures 2.5e-6 m over 5–10 s (docs/task-space.md); 1e-4 m is the issue's bar.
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

#[test]
fn the_orientation_run_records_its_rotation_error_and_holds_the_tool() {
    let sc = reach(6.0);
    let task = sc.file.task.as_ref().unwrap();
    let rec = records(&sc, "task-pbc-orientation");
    let mut ws = sc.robot.frame_workspace();
    // `orientation = "fixed"`: the reference is the tool's rotation at the first record.
    let r0 = sc
        .robot
        .frame(&mut ws, rec[0].q.as_slice(), rec[0].v.as_slice(), &task.frame)
        .unwrap()
        .rotation;
    for r in &rec {
        let e = r.task_orientation.expect("orientation record");
        let f = sc
            .robot
            .frame(&mut ws, r.q.as_slice(), r.v.as_slice(), &task.frame)
            .unwrap();
        let want = passim::control::rotation_error(&f.rotation, &r0);
        for k in 0..3 {
            assert_abs_diff_eq!(e[k], want[k], epsilon = 1e-12);
        }
    }
    let late = |f: &dyn Fn(&DynRecord) -> f64| rec.iter().filter(|r| r.t >= 5.0).map(f).fold(0.0, f64::max);
    // The study measures 7.9e-7 rad and 4.1e-6 m at most over 5–10 s (docs/task-space.md).
    let angle = late(&|r| passim::study::table::task_orientation_error(&r.task_orientation.unwrap()));
    let position = late(&|r| passim::study::table::task_error(&r.task.unwrap()));
    assert!(angle < 1e-5, "late orientation error {angle} rad");
    assert!(position < 1e-4, "late position error {position} m");
    // The position-only runs of the same scenario record no orientation.
    let plain = records(&sc, "task-pbc-nominal");
    assert!(plain.iter().all(|r| r.task_orientation.is_none()));
}

#[test]
fn the_kinematic_baseline_tracks_to_its_larger_residual() {
    let sc = reach(6.0);
    let rec = records(&sc, "task-kinematic-nominal");
    assert!(rec
        .iter()
        .all(|r| r.task.is_some() && r.task_orientation.is_none() && r.s.is_none()));
    let late = rec
        .iter()
        .filter(|r| r.t >= 5.0)
        .map(|r| passim::study::table::task_error(&r.task.unwrap()))
        .fold(0.0, f64::max);
    // The study measures 2.0e-3 m at most over 5–10 s, task-pbc 2.5e-6 m (docs/task-space.md).
    assert!(late < 5e-3 && late > 1e-4, "late task error {late} m");
}

/// `scenarios/paper-reach.toml` shortened to `horizon` seconds.
fn paper_reach(horizon: f64) -> passim::Scenario {
    let text = std::fs::read_to_string(repo().join("scenarios/paper-reach.toml")).unwrap();
    let mut t: toml::Table = toml::from_str(&text).unwrap();
    t["simulation"]["horizon"] = toml::Value::Float(horizon);
    t["metrics"]["windows"] = toml::Value::Array(Vec::new());
    t["perturbation"]["start"] = toml::Value::Float(horizon / 2.0);
    passim::Scenario::from_toml(&toml::to_string(&t).unwrap(), "t.toml").unwrap()
}

/// The paper robot (closed-form model, on the general loop): the recorded frame position is
/// the closed-form kinematics' at the recorded `q = [x, y, θ, θ1, θ2]`, the recorded
/// reference is the circle's, the CSV carries the task columns, and the nominal run's error
/// is small after the start-up.
#[test]
fn paper_task_pbc_tracks_the_circle() {
    let sc = paper_reach(6.0);
    let task = sc.task.as_ref().unwrap();
    let index = sc.run_index("task-pbc-nominal").unwrap();
    let mut rec = Vec::new();
    let outcome = sc.simulate(index, &mut |r: &passim::Record| rec.push(*r));
    assert_eq!(outcome.status, passim::Status::Completed);
    let robot = sc.robot();
    let mut ws = robot.frame_workspace();
    for r in &rec {
        let t = r.diagnostics.task.expect("task record");
        let f = robot
            .frame(&mut ws, r.q.as_slice(), r.v.as_slice(), &task.frame)
            .unwrap();
        let d = task.reference.sample(r.t);
        for k in 0..3 {
            assert_abs_diff_eq!(t[k], f.position[k], epsilon = 1e-12);
            assert_abs_diff_eq!(t[3 + k], d.position[k], epsilon = 1e-12);
        }
    }
    let columns = passim::study::table::columns(rec.first());
    assert_eq!(
        &columns[columns.len() - 7..],
        &passim::study::table::TASK_COLUMNS.map(String::from)
    );
    assert_eq!(passim::study::table::values(&rec[0]).len(), columns.len());
    let worst = rec
        .iter()
        .filter(|r| r.t >= 5.0)
        .map(|r| passim::study::table::task_error(&r.diagnostics.task.unwrap()))
        .fold(0.0, f64::max);
    // The study measures at most 4.2e-5 m over 5–10 s (docs/task-space.md).
    assert!(worst < 1e-4, "late task error {worst} m");
    // The base drove: the arm alone keeps the end effector on a sphere about joint 2.
    let last = rec.last().unwrap();
    assert!(last.q[0].abs() > 1e-2, "base x {}", last.q[0]);
}

/// The adaptive task-space controller on the paper model records its estimates.
#[test]
fn paper_task_apbc_records_its_estimates() {
    let sc = paper_reach(1.0);
    let index = sc.run_index("task-apbc-m2").unwrap();
    let mut last = None;
    let outcome = sc.simulate(index, &mut |r: &passim::Record| last = Some(*r));
    assert_eq!(outcome.status, passim::Status::Completed);
    let last = last.unwrap();
    assert!(last.diagnostics.alpha_hat.is_some() && last.diagnostics.tau_hat.is_some());
    assert!(last.diagnostics.task.is_some_and(|t| t.iter().all(|v| v.is_finite())));
}

/// A paper task-space controller as a sampled controller of a user's own loop
/// (`SampledController::step_task`): at every output record of the closed loop, the same
/// torque from the same state, time and base pose.
#[test]
fn a_sampled_paper_task_controller_matches_the_closed_loop() {
    let sc = paper_reach(1.0);
    for name in ["task-pbc-nominal", "task-apbc-nominal"] {
        let index = sc.run_index(name).unwrap();
        let mut rec = Vec::new();
        let outcome = sc.simulate(index, &mut |r: &passim::Record| rec.push(*r));
        assert_eq!(outcome.status, passim::Status::Completed);
        let robot = sc.robot();
        let dc = passim::DynController::from_paper(&sc.runs[index].controller);
        let mut c = passim::SampledController::new(&robot, dc, sc.model.params.alpha()).unwrap();
        assert!(c.is_task());
        let wheels = sc.reference.wheel_rates(&robot.geometry);
        // The adaptive law's state changes between records: compare the first record only
        // for task-apbc, every record for task-pbc.
        let records = if name == "task-pbc-nominal" {
            &rec[..]
        } else {
            &rec[..1]
        };
        for r in records {
            let d = sc.reference.sample(r.t, wheels);
            let tau = c.step_task(
                &robot,
                r.t,
                [r.q[0], r.q[1], r.q[2]],
                r.eta.as_slice(),
                r.v.as_slice(),
                d.eta.as_slice(),
                d.v.as_slice(),
                d.a.as_slice(),
                0.0,
            );
            for (sampled, closed) in tau.iter().zip(r.tau.iter()) {
                assert_abs_diff_eq!(*sampled, *closed, epsilon = 1e-9 * (1.0 + closed.abs()));
            }
        }
    }
}

/// `task-apbc` takes `apbc`'s robust modifications (the same rates, with the task-space
/// `s`): with a `projection` box around the nominal parameters every recorded `α̂` stays
/// inside it, where the pure law leaves it; σ-modification changes the estimates.
#[test]
fn task_apbc_takes_the_robust_modifications() {
    let with_robust = |robust: Option<&str>| {
        let text = std::fs::read_to_string(repo().join("scenarios/paper-reach.toml")).unwrap();
        let mut t: toml::Table = toml::from_str(&text).unwrap();
        t["simulation"]["horizon"] = toml::Value::Float(4.0);
        t["metrics"]["windows"] = toml::Value::Array(Vec::new());
        t["perturbation"]["start"] = toml::Value::Float(2.0);
        if let Some(r) = robust {
            let r: toml::Table = format!("r = {r}").parse().unwrap();
            let run = t["run"]
                .as_array_mut()
                .unwrap()
                .iter_mut()
                .find(|r| r["name"].as_str() == Some("task-apbc-m2"))
                .unwrap();
            run["controller"]
                .as_table_mut()
                .unwrap()
                .insert("robust".into(), r["r"].clone());
        }
        let sc = passim::Scenario::from_toml(&toml::to_string(&t).unwrap(), "t.toml").unwrap();
        let index = sc.run_index("task-apbc-m2").unwrap();
        let mut alpha = Vec::new();
        let outcome = sc.simulate(index, &mut |r: &passim::Record| {
            alpha.push(r.diagnostics.alpha_hat.unwrap())
        });
        assert_eq!(outcome.status, passim::Status::Completed);
        (sc.model.params.alpha(), alpha)
    };
    let (nominal, pure) = with_robust(None);
    let n = 6;
    let (lower, upper): (Vec<f64>, Vec<f64>) = (0..n).map(|k| (nominal[k] * 0.999, nominal[k] * 1.001)).unzip();
    let outside = |a: &[f64]| (0..n).any(|k| a[k] < lower[k] || a[k] > upper[k]);
    assert!(
        pure.iter().any(|a| outside(a.as_slice())),
        "the pure law stays in the box: the test cannot fail"
    );
    let boxed = format!("{{ kind = \"projection\", lower = {lower:?}, upper = {upper:?} }}");
    let (_, projected) = with_robust(Some(&boxed));
    assert!(
        projected.iter().all(|a| !outside(a.as_slice())),
        "an estimate left the projection's box"
    );
    let (_, sigma) = with_robust(Some("{ kind = \"sigma\", sigma = 0.5 }"));
    assert_eq!(sigma.len(), pure.len());
    assert!(sigma.iter().zip(&pure).any(|(s, p)| (0..n).any(|k| s[k] != p[k])));
}

/// A URDF `task-apbc` run takes `robust` as `apbc` does (by parameter name), and a bad
/// one is refused with its key.
#[test]
fn urdf_task_apbc_takes_robust_by_parameter_name() {
    let load = |robust: &str| {
        let text = std::fs::read_to_string(repo().join("scenarios/tiago-reach.toml")).unwrap();
        let mut t: toml::Table = toml::from_str(&text).unwrap();
        t["simulation"]["horizon"] = toml::Value::Float(0.2);
        t["metrics"]["windows"] = toml::Value::Array(Vec::new());
        t["payload"][0]["start"] = toml::Value::Float(0.1);
        let r: toml::Table = format!("r = {robust}").parse().unwrap();
        let runs = t["run"].as_array_mut().unwrap();
        let index = runs
            .iter()
            .position(|r| r["name"].as_str() == Some("task-apbc-payload"))
            .unwrap();
        runs[index]["controller"]
            .as_table_mut()
            .unwrap()
            .insert("robust".into(), r["r"].clone());
        UrdfScenario::from_toml(&toml::to_string(&t).unwrap(), "t.toml", &repo().join("scenarios"))
            .map(|sc| (sc, index))
    };
    let (sc, index) = load(r#"{ kind = "projection", lower = { "*" = -1.0, "arm_7_link.m" = 0.01 }, upper = { "*" = 1.0, "arm_7_link.m" = 3.0 } }"#).unwrap();
    assert!(matches!(
        &sc.controllers[index],
        passim::DynController::TaskApbc { robust: Some(_), .. }
    ));
    let rec = records(&sc, "task-apbc-payload");
    // The box holds the adapted body's parameters (adapt_bodies = ["arm_7_link"]).
    let names = sc.robot.parameter_names();
    let adapted: Vec<usize> = (0..names.len())
        .filter(|&k| names[k].starts_with("arm_7_link."))
        .collect();
    assert_eq!(adapted.len(), 10);
    for r in &rec {
        let a = r.alpha_hat.as_ref().unwrap();
        for &k in &adapted {
            let (lo, hi) = if names[k] == "arm_7_link.m" {
                (0.01, 3.0)
            } else {
                (-1.0, 1.0)
            };
            assert!(
                (lo..=hi).contains(&a[k]),
                "t = {}: {} = {} outside [{lo}, {hi}]",
                r.t,
                names[k],
                a[k]
            );
        }
    }
    let e = load(r#"{ kind = "sigma", sigma = -0.1 }"#)
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(e.contains(&format!("run[{index}].controller.robust.sigma")), "{e}");
}
