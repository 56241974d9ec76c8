//! Numerical faults are outcomes, not errors: in a study with several runs, a run that
//! diverges is reported as `diverged at t = … s` on stderr and in `summary.json`, its
//! CSV holds the (finite) rows up to the fault, and the other runs complete.

use std::fs;
use std::path::Path;
use std::process::Command;

use passim::study::{FigureKind, FigureSpec, RunSpec};
use passim::{AnyController, Pid, Scenario};
use serde_json::Value;

mod common;
use common::{short_paper_scenario, TempDir, BIN};

/// The paper's scenario over 3 s, inputs from 1 s, with four runs:
/// - `pid` and `apbc` (disturbed), which complete;
/// - `pid-unstable`: integral gain 5000, which grows past the divergence bound near 0.9 s;
/// - `apbc-negative-mass`: a perturbation of −100 sin(2πt/5) kg on `m_p` makes the
///   plant's base mass negative from 1 s, and its inertia matrix `D` indefinite.
fn faulty_scenario() -> Scenario {
    let mut sc = short_paper_scenario(3.0, 1.0);
    sc.name = "faults".into();
    sc.perturbation.m_p[0].amplitude = -100.0;
    sc.report = None;
    let pid = sc.runs[sc.run_index("pid-nominal").unwrap()].controller.clone();
    let apbc = sc.runs[sc.run_index("apbc-nominal").unwrap()].controller.clone();
    let AnyController::Pid(p) = pid.clone() else {
        panic!("pid-nominal is a PID run")
    };
    let unstable = AnyController::Pid(Pid { ki: [5000.0; 4], ..p });
    let run = |name: &str, disturbance: bool, perturbation: bool, controller: &AnyController| RunSpec {
        name: name.into(),
        disturbance,
        perturbation,
        payload: false,
        actuators: false,
        friction: false,
        sensors: false,
        controller: controller.clone(),
    };
    sc.runs = vec![
        run("pid", false, false, &pid),
        run("pid-unstable", false, false, &unstable),
        run("apbc-negative-mass", false, true, &apbc),
        run("apbc", true, false, &apbc),
    ];
    sc.figures = vec![FigureSpec {
        file: "errors.png".into(),
        kind: FigureKind::Errors,
        runs: sc.runs.iter().map(|r| r.name.clone()).collect(),
        title: "errors, with two faults".into(),
        time: None,
    }];
    sc
}

/// The rows of a CSV file: header and numbers (asserting every field is a finite number).
fn csv_rows(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| {
            let row: Vec<f64> = l
                .split(',')
                .map(|x| {
                    let v: f64 = x
                        .parse()
                        .unwrap_or_else(|_| panic!("{}: {x:?} is not a number", path.display()));
                    assert!(v.is_finite(), "{}: non-finite field in {l}", path.display());
                    v
                })
                .collect();
            assert_eq!(row.len(), header.len(), "{}: ragged row", path.display());
            row
        })
        .collect();
    (header, rows)
}

#[test]
fn a_diverging_run_is_reported_and_the_others_complete() {
    let sc = faulty_scenario();
    let tmp = TempDir::new("faults", "diverge");
    let file = tmp.0.join("faults.toml");
    fs::write(&file, sc.to_toml()).unwrap();
    let out_dir = tmp.0.join("out");
    let out = Command::new(BIN)
        .args(["run", file.to_str().unwrap(), "--out", out_dir.to_str().unwrap()])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        out.status.code(),
        Some(3),
        "a diverged run exits with its own code (not 2, bad input): {stderr}"
    );
    assert!(
        stderr.contains("passim: 2 of 4 runs diverged (pid-unstable, apbc-negative-mass); exit code 3"),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");

    let summary: Value = serde_json::from_str(&fs::read_to_string(out_dir.join("summary.json")).unwrap()).unwrap();
    let runs = summary["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 4);
    let by_name = |name: &str| runs.iter().find(|r| r["name"] == name).unwrap().clone();
    for name in ["pid", "apbc"] {
        let r = by_name(name);
        assert_eq!(r["status"], "completed", "{name}: {r}");
        assert!(r["diverged_at"].is_null());
        let (_, rows) = csv_rows(&out_dir.join(format!("{name}.csv")));
        assert_eq!(rows.len(), 301, "{name}: one row every 10 ms over 3 s");
        assert!((rows.last().unwrap()[0] - 3.0).abs() < 1e-9);
    }
    let step = sc.simulation.step;
    let every = sc.simulation.output_interval;
    for (name, reason, window) in [
        ("pid-unstable", "divergence bound", (0.3, 2.5)),
        ("apbc-negative-mass", "singular", (1.0 - 1e-9, 1.0 + 1e-9)),
    ] {
        let r = by_name(name);
        assert_eq!(r["status"], "diverged", "{name}: {r}");
        let t = r["diverged_at"]
            .as_f64()
            .unwrap_or_else(|| panic!("{name}: diverged_at: {r}"));
        assert!(t >= window.0 && t <= window.1, "{name}: diverged at {t}");
        assert!(r["reason"].as_str().unwrap().contains(reason), "{name}: {r}");
        if name == "pid-unstable" {
            // The quantity and its value: "<name> = <value> <unit> exceeded the divergence bound 1e6".
            let text = r["reason"].as_str().unwrap();
            let (quantity, rest) = text.split_once(" = ").unwrap_or_else(|| panic!("{text}"));
            assert!(
                quantity.starts_with('ω') || quantity.starts_with("tracking error"),
                "{text}"
            );
            let value: f64 = rest
                .split(' ')
                .next()
                .unwrap()
                .parse()
                .unwrap_or_else(|_| panic!("{text}"));
            assert!(value.abs() > 1e6, "{text}");
            assert!(rest.ends_with("exceeded the divergence bound 1e6"), "{text}");
        }
        // stderr: "  [k/4] name: diverged at t = … s: reason"
        let line = stderr
            .lines()
            .find(|l| l.contains(&format!("] {name}: ")))
            .unwrap_or_else(|| panic!("no progress line for {name}: {stderr}"));
        assert!(line.contains(&format!("diverged at t = {t} s")), "{line}");
        assert!(line.contains(reason), "{line}");
        // The CSV: finite rows, in order, up to the fault.
        let (header, rows) = csv_rows(&out_dir.join(format!("{name}.csv")));
        assert_eq!(header[0], "t");
        assert!(!rows.is_empty(), "{name}: no rows");
        let last = rows.last().unwrap()[0];
        assert!(last <= t + 1e-12, "{name}: a row at {last} after the fault at {t}");
        assert!(
            last >= t - every - step - 1e-9,
            "{name}: rows stop at {last}, the fault is at {t}"
        );
        assert_eq!(
            rows.len(),
            (last / every).round() as usize + 1,
            "{name}: a row is missing"
        );
        for w in rows.windows(2) {
            assert!(w[1][0] > w[0][0], "{name}: times out of order");
        }
    }
    // The report and the figure still cover every run.
    let report = fs::read_to_string(out_dir.join("report.md")).unwrap();
    assert!(
        report.contains("pid-unstable") && report.contains("diverged"),
        "{report}"
    );
    assert!(out_dir.join("errors.png").is_file());
}

#[test]
fn the_library_reports_a_negative_mass_as_a_singular_inertia_matrix() {
    let sc = faulty_scenario();
    let i = sc.run_index("apbc-negative-mass").unwrap();
    let mut records = Vec::new();
    let outcome = sc.simulate(i, &mut |r: &passim::Record| records.push(*r));
    match outcome.status {
        passim::Status::Diverged { t, reason } => {
            assert_eq!(reason, passim::sim::DivergenceReason::SingularInertia);
            assert!((t - 1.0).abs() < 1e-9, "{t}");
        }
        other => panic!("expected a singular D, got {other:?}"),
    }
    // The plant's base mass at the fault is negative.
    let last = records.last().unwrap();
    assert!(last.alpha[0] < 0.0, "m_p = {}", last.alpha[0]);
}

/// A paper run whose damping is 1000 times too large for the 1 ms step: the validation's
/// stiffness warning names it on stderr, in `summary.json` and in `report.md`, before the
/// run diverges.
#[test]
fn gains_too_stiff_for_the_step_are_a_warning_before_the_run() {
    let dir = TempDir::new("faults", "stiff");
    let mut sc = short_paper_scenario(0.5, 0.25);
    sc.report = None;
    sc.figures.clear();
    let i = sc.run_index("pbc-nominal").unwrap();
    let mut stiff = sc.runs[i].clone();
    if let AnyController::Pbc(c) = &mut stiff.controller {
        c.kd1 = c.kd1.map(|k| 1000.0 * k);
    }
    stiff.name = "pbc-stiff".into();
    sc.runs = vec![sc.runs[i].clone(), stiff];
    let file = dir.path().join("stiff.toml");
    fs::write(&file, toml::to_string(&sc).unwrap()).unwrap();
    let out = dir.path().join("out");
    let o = Command::new(BIN)
        .args([
            "run",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--no-plots",
        ])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    let warnings: Vec<&str> = stderr.lines().filter(|l| l.starts_with("warning: ")).collect();
    assert!(!warnings.is_empty(), "{stderr}");
    for w in &warnings {
        assert!(
            w.contains("run `pbc-stiff`: gain `kd1` is stiff for the step") && w.contains("> 2.785"),
            "{w}"
        );
    }
    let summary: Value = serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["warnings"].as_array().unwrap().len(), warnings.len());
    let report = fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains("## Warnings") && report.contains("run `pbc-stiff`"),
        "{report}"
    );
    let runs = summary["runs"].as_array().unwrap();
    assert_eq!(runs[0]["status"], "completed");
    assert_eq!(runs[1]["status"], "diverged", "{}", runs[1]);
    assert_eq!(o.status.code(), Some(3));
}
