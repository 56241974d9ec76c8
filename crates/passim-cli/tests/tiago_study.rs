//! `passim run` on a URDF scenario: `scenarios/tiago.toml`, shortened (the payload attached
//! inside the run), end to end — every file, columns named by joint, the stdout table, the
//! settling times, the report's payload verdict and effort table, the path and α̂ figures,
//! the output directory that runs again to the same CSVs and animates — and bad
//! URDF-scenario input (unknown joint, wrong count, unknown body, a changed URDF) refused
//! with one line naming file, key and the allowed names.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

mod common;
use common::{TempDir, BIN};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `scenarios/tiago.toml` with horizon `horizon`, the payload at `payload_at`, windows
/// before and after it, and the URDF path made absolute; `edit` changes it further.
fn short_tiago(horizon: f64, payload_at: f64, edit: impl FnOnce(&mut toml::Table)) -> String {
    let text = fs::read_to_string(repo().join("scenarios/tiago.toml")).unwrap();
    let mut t: toml::Table = toml::from_str(&text).unwrap();
    let urdf = repo().join("robots/tiago/tiago.urdf");
    t["model"]["urdf"] = toml::Value::String(urdf.display().to_string());
    t["simulation"]["horizon"] = horizon.into();
    t["simulation"]["output_interval"] = 0.01.into();
    t["payload"][0]["start"] = payload_at.into();
    let windows: toml::Value = toml::from_str::<toml::Table>(&format!(
        "w = [{{ name = \"5-10\", start = 0.0, end = {payload_at} }}, {{ name = \"20-30\", start = {payload_at}, end = {horizon}, closed = true }}]"
    ))
    .unwrap()["w"]
        .clone();
    t["metrics"]["windows"] = windows;
    edit(&mut t);
    toml::to_string(&t).unwrap()
}

fn run(dir: &TempDir, text: &str) -> (Output, PathBuf) {
    let file = dir.path().join("tiago-short.toml");
    fs::write(&file, text).unwrap();
    let out = dir.path().join("out");
    let o = Command::new(BIN)
        .args(["run", file.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .output()
        .expect("the passim binary runs");
    (o, out)
}

#[test]
fn a_shortened_tiago_study_runs_end_to_end() {
    let dir = TempDir::new("tiago", "short");
    let (o, out) = run(
        &dir,
        &short_tiago(0.4, 0.2, |t| {
            t["report"]["settle_dwell"] = 0.1.into();
        }),
    );
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "stderr: {stderr}");
    // The paper study's stdout table, by joint, in two blocks of six joints per window.
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.starts_with("scenario tiago (robot "), "{stdout}");
    for block in [
        "5-10 s [rad or m] (1/2)",
        "5-10 s [rad or m] (2/2)",
        "20-30 s [rad or m] (2/2)",
    ] {
        assert!(
            stdout.contains(&format!("RMS error over {block}\n")),
            "{block}: {stdout}"
        );
    }
    let head = stdout.lines().find(|l| l.contains("wheel_right")).unwrap();
    assert_eq!(
        head.split_whitespace().collect::<Vec<_>>(),
        [
            "run",
            "wheel_right",
            "wheel_left",
            "torso_lift",
            "head_1",
            "head_2",
            "arm_1",
            "status"
        ]
    );
    // A row per run and block: 8 runs × 2 windows × 2 blocks.
    assert_eq!(
        stdout.lines().filter(|l| l.ends_with("  completed")).count(),
        32,
        "{stdout}"
    );
    let names: Vec<String> = ["pid", "pbc", "apbc", "computed-torque"]
        .iter()
        .flat_map(|c| [format!("{c}-nominal"), format!("{c}-payload")])
        .collect();
    for n in &names {
        let csv = fs::read_to_string(out.join(format!("{n}.csv"))).unwrap();
        let mut lines = csv.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        assert_eq!(header[0], "t");
        assert_eq!(header[1], "wheel_right_joint");
        for col in [
            "e_arm_7_joint",
            "tau_torso_lift_joint",
            "omega_head_2_joint_d",
            "x",
            "theta",
            "effort",
        ] {
            assert!(header.contains(&col), "{n}: column {col} in {header:?}");
        }
        if n.starts_with("apbc") {
            assert!(header.contains(&"alpha_hat_arm_7_link.m"), "{n}: α̂ columns");
        }
        // 0, 0.01, …, 0.4: 41 rows, each with one value per column.
        let rows: Vec<&str> = lines.collect();
        assert_eq!(rows.len(), 41, "{n}");
        assert!(rows.iter().all(|r| r.split(',').count() == header.len()), "{n}");
    }
    let summary: Value = serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let runs = summary["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 8);
    assert_eq!(summary["coordinates"].as_array().unwrap().len(), 12);
    assert_eq!(summary["effort_limit"]["torso_lift_joint"].as_f64(), Some(2000.0));
    assert_eq!(
        summary["urdf_hash"].as_str().unwrap(),
        passim::study::urdf_hash(&fs::read(repo().join("robots/tiago/tiago.urdf")).unwrap())
    );
    for r in runs {
        assert_eq!(r["status"], "completed", "{r}");
        // Settling time per joint: a number, or null where the error is not in the band.
        let settling = r["settling_time"].as_object().unwrap();
        assert_eq!(settling.len(), 12, "{r}");
        assert!(settling
            .values()
            .all(|v| v.is_null() || v.as_f64().is_some_and(|t| (0.0..=0.3).contains(&t))));
        assert!(r["windows"]["20-30"]["rms"]["arm_7_joint"]
            .as_f64()
            .unwrap()
            .is_finite());
    }
    // The payload changes the plant: after it, the non-adaptive PBC tracks worse than
    // without it (both start on the reference, so before it both are at rounding level).
    let rms = |name: &str, w: &str, j: &str| {
        runs.iter().find(|r| r["name"] == name).unwrap()["windows"][w]["rms"][j]
            .as_f64()
            .unwrap()
    };
    assert!(rms("pbc-payload", "20-30", "arm_3_joint") > 100.0 * rms("pbc-nominal", "20-30", "arm_3_joint"));
    // PBC starts on the reference and stays there to rounding without the payload: in
    // the band from t = 0 on every joint.
    let pbc = runs.iter().find(|r| r["name"] == "pbc-nominal").unwrap();
    assert!(
        pbc["settling_time"]
            .as_object()
            .unwrap()
            .values()
            .all(|v| v.as_f64() == Some(0.0)),
        "{pbc}"
    );
    let report = fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains("## Does adaptation keep the error small after the payload?"),
        "{report}"
    );
    assert!(report.contains("## Settling times"), "{report}");
    let row = report
        .lines()
        .find(|l| l.starts_with("| arm_7_joint | 0.00 | 0.00 |"))
        .unwrap();
    assert_eq!(row.matches(" | ").count(), 8, "{row}");
    assert!(report.contains("## Torques against the URDF effort limits"), "{report}");
    assert!(report.contains("| arm_7_joint | 6.6 |"), "{report}");
    for fig in [
        "errors-nominal.png",
        "errors-payload.png",
        "torques-nominal.png",
        "torques-payload.png",
        "path.png",
        "alpha.png",
    ] {
        let bytes = fs::read(out.join(fig)).unwrap();
        assert!(bytes.starts_with(b"\x89PNG"), "{fig}");
        assert!(report.contains(&format!("]({fig})")), "{fig} in report.md");
    }
    again_from_the_output_directory(&dir, &out);
    let gif = out.join("apbc-payload.gif");
    let o = Command::new(BIN)
        .args(["animate", out.to_str().unwrap(), "apbc-payload"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(fs::read(gif).unwrap().starts_with(b"GIF89a"));
}

/// The output directory describes itself: its `scenario.toml` names the copy `robot.urdf`
/// beside it (with its hash), so that it runs again from another working directory to
/// the same CSVs, byte for byte; a changed copy is refused.
fn again_from_the_output_directory(dir: &TempDir, out: &Path) {
    let copy = fs::read_to_string(out.join("scenario.toml")).unwrap();
    let t: toml::Table = toml::from_str(&copy).unwrap();
    assert_eq!(t["model"]["urdf"].as_str(), Some("robot.urdf"));
    let urdf = fs::read(out.join("robot.urdf")).unwrap();
    assert_eq!(urdf, fs::read(repo().join("robots/tiago/tiago.urdf")).unwrap());
    assert_eq!(
        t["model"]["urdf_hash"].as_str().unwrap(),
        passim::study::urdf_hash(&urdf)
    );
    let manifest = fs::read_to_string(out.join("manifest.json")).unwrap();
    assert!(manifest.contains("\"robot.urdf\""), "{manifest}");
    let elsewhere = dir.path().join("elsewhere");
    fs::create_dir_all(&elsewhere).unwrap();
    let o = Command::new(BIN)
        .current_dir(&elsewhere)
        .args([
            "run",
            out.join("scenario.toml").to_str().unwrap(),
            "--out",
            "again",
            "--no-plots",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let mut csvs = 0;
    for entry in fs::read_dir(out).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "csv") {
            let name = path.file_name().unwrap();
            assert_eq!(
                fs::read(&path).unwrap(),
                fs::read(elsewhere.join("again").join(name)).unwrap(),
                "{name:?}"
            );
            csvs += 1;
        }
    }
    assert_eq!(csvs, 8);
    // The same scenario beside a URDF with other bytes.
    let changed = dir.path().join("changed");
    fs::create_dir_all(&changed).unwrap();
    fs::write(changed.join("scenario.toml"), &copy).unwrap();
    let mut other = urdf.clone();
    other.extend_from_slice(b"\n<!-- edited -->\n");
    fs::write(changed.join("robot.urdf"), other).unwrap();
    let o = Command::new(BIN)
        .args([
            "run",
            changed.join("scenario.toml").to_str().unwrap(),
            "--out",
            changed.join("out").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_one_error_line("a changed URDF", &o, &["model.urdf_hash", "the URDF file has changed"]);
}

fn assert_one_error_line(what: &str, o: &Output, expected: &[&str]) {
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!stderr.contains("panicked"), "{what}: {stderr}");
    assert_eq!(o.status.code(), Some(2), "{what}: {stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{what}: {stderr}");
    for e in expected {
        assert!(stderr.contains(e), "{what}: expected {e:?} in {stderr}");
    }
}

fn controller(t: &mut toml::Table, run: usize) -> &mut toml::Table {
    t["run"][run]["controller"].as_table_mut().unwrap()
}

/// A change to the scenario's TOML.
type Edit = Box<dyn FnOnce(&mut toml::Table)>;

#[test]
fn bad_urdf_scenarios_get_one_line_naming_file_key_and_allowed_names() {
    let dir = TempDir::new("tiago", "bad");
    let cases: Vec<(&str, Edit, Vec<&str>)> = vec![
        (
            "unknown joint in a gain table",
            Box::new(|t| {
                controller(t, 0)["kp"]
                    .as_table_mut()
                    .unwrap()
                    .insert("arm_8_joint".into(), 1.0.into());
            }),
            vec![
                "tiago-short.toml",
                "run[0].controller.kp.arm_8_joint",
                "one of wheel_right_joint",
                "arm_7_joint",
            ],
        ),
        (
            "gain array of the wrong length",
            Box::new(|t| {
                controller(t, 1)["gamma"] = toml::Value::Array(vec![1.0.into(); 3]);
            }),
            vec!["run[1].controller.gamma", "3 entries", "12", "torso_lift_joint"],
        ),
        (
            "a gain that is no number, array or table",
            Box::new(|t| {
                controller(t, 3)["kp"] = "x".into();
            }),
            vec![
                "run[3].controller.kp",
                "expected a number, an array of numbers",
                "a table of numbers by name",
            ],
        ),
        (
            "a joint missing from a gain table without \"*\"",
            Box::new(|t| {
                controller(t, 0)["kd"].as_table_mut().unwrap().remove("arm_5_joint");
            }),
            vec!["run[0].controller.kd.arm_5_joint", "missing"],
        ),
        (
            "unknown body to adapt",
            Box::new(|t| {
                controller(t, 2)["adapt_bodies"] = toml::Value::Array(vec!["arm_tool_link".into()]);
            }),
            vec!["run[2].controller.adapt_bodies[0]", "`arm_tool_link`", "arm_7_link"],
        ),
        (
            "payload on a link that is no body",
            Box::new(|t| {
                t["payload"][0]["link"] = "gripper".into();
            }),
            vec!["payload[0].link", "`gripper`", "one of base_footprint"],
        ),
        (
            "reference of an unknown joint",
            Box::new(|t| {
                let j = t["reference"]["joints"].as_table_mut().unwrap();
                let s = j.remove("arm_1_joint").unwrap();
                j.insert("arm_one_joint".into(), s);
            }),
            vec!["reference.joints.arm_one_joint", "one of torso_lift_joint"],
        ),
        (
            "initial value of an unknown joint",
            Box::new(|t| {
                t["initial"]["eta"]
                    .as_table_mut()
                    .unwrap()
                    .insert("elbow".into(), 0.1.into());
            }),
            vec!["initial.eta.elbow", "one of wheel_right_joint"],
        ),
    ];
    let cases: Vec<(&str, Edit, Vec<&str>)> = cases
        .into_iter()
        .chain([
            (
                "a settling band of zero",
                Box::new(|t: &mut toml::Table| {
                    t["report"]["settle_tolerance"] = 0.0.into();
                }) as Edit,
                vec!["report.settle_tolerance", "a finite number > 0"],
            ),
            (
                "a negative settling dwell",
                Box::new(|t: &mut toml::Table| {
                    t["report"]["settle_dwell"] = (-1.0).into();
                }),
                vec!["report.settle_dwell", "-1", "a finite number > 0"],
            ),
        ])
        .collect();
    for (what, edit, expected) in cases {
        let (o, out) = run(&dir, &short_tiago(0.4, 0.2, edit));
        assert_one_error_line(what, &o, &expected);
        assert!(!out.exists(), "{what}: nothing written");
    }
}

/// A TOML value from its text.
fn value(text: &str) -> toml::Value {
    toml::from_str::<toml::Table>(&format!("v = {text}")).unwrap()["v"].clone()
}

/// Adds `section` (a table's TOML text) under `key` and switches `switch` on in run 1 (PBC).
fn with_section(t: &mut toml::Table, key: &str, section: &str, switch: &str) {
    t.insert(key.into(), toml::Value::Table(toml::from_str(section).unwrap()));
    t["run"][1].as_table_mut().unwrap().insert(switch.into(), true.into());
}

#[test]
fn bad_realism_sections_get_one_line_naming_file_key_joint_and_range() {
    let dir = TempDir::new("tiago", "bad-realism");
    let cases: Vec<(&str, Edit, Vec<&str>)> = vec![
        (
            "a negative torque limit by joint",
            Box::new(|t| {
                with_section(
                    t,
                    "actuators",
                    "limit = { \"*\" = \"urdf\", arm_2_joint = -3.0 }",
                    "actuators",
                )
            }),
            vec![
                "tiago-short.toml",
                "`actuators.limit.arm_2_joint`",
                "-3",
                "a finite number > 0",
            ],
        ),
        (
            "a limit source other than \"urdf\"",
            Box::new(|t| with_section(t, "actuators", "limit = \"datasheet\"", "actuators")),
            vec!["tiago-short.toml", "actuators.limit", "\"urdf\", a number"],
        ),
        (
            "a rate limit with continuous-time control",
            Box::new(|t| with_section(t, "actuators", "limit = \"urdf\"\nrate_limit = 100.0", "actuators")),
            vec!["`actuators.rate_limit`", "simulation.sample_period > 0"],
        ),
        (
            "negative Coulomb friction by joint",
            Box::new(|t| {
                with_section(
                    t,
                    "friction",
                    "coulomb = { \"*\" = 0.0, arm_1_joint = -1.0 }",
                    "friction",
                )
            }),
            vec!["`friction.coulomb.arm_1_joint`", ">= 0"],
        ),
        (
            "friction of an unknown joint",
            Box::new(|t| with_section(t, "friction", "viscous = { wrist = 1.0 }", "friction")),
            vec!["`friction.viscous.wrist`", "one of wheel_right_joint"],
        ),
        (
            "sensors without sampled control",
            Box::new(|t| with_section(t, "sensors", "noise_eta = 0.001", "sensors")),
            vec!["`simulation.sample_period`", "sensors = true"],
        ),
        (
            "a negative noise deviation by joint",
            Box::new(|t| {
                t["simulation"]["sample_period"] = 0.001.into();
                with_section(
                    t,
                    "sensors",
                    "noise_v = { \"*\" = 0.0, head_1_joint = -0.1 }",
                    "sensors",
                )
            }),
            vec!["`sensors.noise_v.head_1_joint`", ">= 0", "standard deviation"],
        ),
        (
            "a projection box that does not hold the nominal mass",
            Box::new(|t| {
                controller(t, 2).insert(
                    "robust".into(),
                    value("{ kind = \"projection\", lower = { \"*\" = -1.0, \"arm_7_link.m\" = 1.0 }, upper = 2.0 }"),
                );
            }),
            vec![
                "`run[2].controller.robust.lower.arm_7_link.m`",
                "holds the nominal value",
            ],
        ),
        (
            "a dead zone wider than any error",
            Box::new(|t| {
                controller(t, 2).insert("robust".into(), value("{ kind = \"dead-zone\", width = 1e9 }"));
            }),
            vec!["`run[2].controller.robust.width`", "divergence_bound"],
        ),
    ];
    for (what, edit, expected) in cases {
        let (o, out) = run(&dir, &short_tiago(0.4, 0.2, edit));
        assert_one_error_line(what, &o, &expected);
        assert!(!out.exists(), "{what}: nothing written");
    }
}

#[test]
fn a_tiago_run_with_limits_friction_and_sensors_logs_commands_saturation_and_warnings() {
    let dir = TempDir::new("tiago", "realism");
    let (o, out) = run(
        &dir,
        &short_tiago(0.2, 0.1, |t| {
            t["simulation"]["sample_period"] = 0.001.into();
            t.remove("report");
            let runs = t["run"].as_array_mut().unwrap();
            runs.truncate(2);
            let r = runs[1].as_table_mut().unwrap();
            for k in ["actuators", "sensors"] {
                r.insert(k.into(), true.into());
            }
            // The PID run gets the friction (it may diverge: a status, not hidden).
            runs[0].as_table_mut().unwrap().insert("friction".into(), true.into());
            t.insert(
                "actuators".into(),
                value("{ limit = { \"*\" = \"urdf\", torso_lift_joint = 60.0 } }"),
            );
            // The URDF's friction everywhere: stiff on the light wrist at 1 ms, so warned about.
            t.insert(
                "friction".into(),
                value("{ viscous = \"urdf\", coulomb = \"urdf\", smoothing = 0.01 }"),
            );
            t.insert(
                "sensors".into(),
                value("{ seed = 3, noise_eta = 1e-4, counts_per_rev = 65536 }"),
            );
        }),
    );
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("warning: ") && stderr.contains("`arm_7_joint`") && stderr.contains("stiff for RK4"),
        "{stderr}"
    );
    let csv = fs::read_to_string(out.join("pbc-nominal.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    assert!(header.contains(&"tau_cmd_torso_lift_joint"), "{header:?}");
    let plain = fs::read_to_string(out.join("pid-nominal.csv")).unwrap();
    assert!(
        !plain.lines().next().unwrap().contains("tau_cmd_"),
        "no command columns without limits"
    );
    let summary: Value = serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let pbc = summary["runs"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["name"] == "pbc-nominal")
        .unwrap();
    assert_eq!(pbc["actuators"], true);
    assert!(
        pbc["time_saturated"]["torso_lift_joint"].as_f64().unwrap() > 0.0,
        "{pbc}"
    );
    assert_eq!(summary["actuator_limit"]["torso_lift_joint"].as_f64(), Some(60.0));
    assert_eq!(summary["actuator_limit"]["arm_1_joint"].as_f64(), Some(39.0));
    assert!(summary["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .any(|w| w.as_str().unwrap().contains("arm_7_joint")));
    let report = fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains("## Actuator limits") && report.contains("| torso_lift_joint | 60 |"),
        "{report}"
    );
    assert!(report.contains("## Warnings"), "{report}");
}

#[test]
fn a_diverged_urdf_run_is_a_status_named_by_joint_and_exit_code_3() {
    let dir = TempDir::new("tiago", "diverged");
    // A bound the PID runs cross at once (their errors are not at rounding level).
    let (o, out) = run(
        &dir,
        &short_tiago(0.2, 0.1, |t| {
            t["simulation"]["divergence_bound"] = 1e-4.into();
        }),
    );
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "stderr: {stderr}");
    let summary: Value = serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let pid = summary["runs"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["name"] == "pid-nominal")
        .unwrap();
    assert_eq!(pid["status"], "diverged");
    let reason = pid["reason"].as_str().unwrap();
    assert!(
        reason.contains("_joint = ") && reason.contains("exceeded the divergence bound 0.0001"),
        "{reason}"
    );
    assert!(out.join("pid-nominal.csv").exists(), "all files written");
    assert!(out.join("report.md").exists());
}

/// `[[figure]]` entries parsed from TOML text into the scenario's `figure` array.
fn set_figures(t: &mut toml::Table, figures: &str) {
    let f: toml::Table = toml::from_str(figures).unwrap();
    t.insert("figure".into(), f["figure"].clone());
}

#[test]
fn figure_tables_of_a_urdf_scenario_draw_every_kind_and_replace_the_defaults() {
    let dir = TempDir::new("tiago", "figures");
    let figures = r#"
[[figure]]
file = "track.svg"
kind = "tracking"
runs = ["pid-payload", "apbc-payload"]
title = "Tracking"
[[figure]]
file = "err.png"
kind = "errors"
runs = ["pbc-nominal"]
title = "Errors"
time = [0.05, 0.15]
[[figure]]
file = "logerr.svg"
kind = "log-errors"
runs = ["computed-torque-payload"]
title = "Log errors"
[[figure]]
file = "tau.svg"
kind = "torques"
runs = ["pid-nominal"]
title = "Torques"
[[figure]]
file = "dist.svg"
kind = "disturbance-estimate"
runs = ["apbc-payload"]
title = "Disturbance estimate"
[[figure]]
file = "v.svg"
kind = "lyapunov"
runs = ["pbc-payload", "apbc-payload"]
title = "Lyapunov"
[[figure]]
file = "alpha.svg"
kind = "alpha"
runs = ["apbc-nominal", "apbc-payload"]
title = "Estimates"
[[figure]]
file = "top.svg"
kind = "path"
runs = ["pid-nominal", "apbc-payload"]
title = "Path"
time = [0.0, 0.15]
"#;
    let (o, out) = run(&dir, &short_tiago(0.2, 0.1, |t| set_figures(t, figures)));
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    for f in ["track.svg", "logerr.svg", "tau.svg", "dist.svg", "v.svg"] {
        let svg = fs::read_to_string(out.join(f)).unwrap();
        assert!(svg.starts_with("<svg") || svg.contains("<svg"), "{f}");
    }
    // Panels are titled by joint, one per coordinate, with the joint's unit (the prismatic
    // torso in m); the tracking figure shows the wheels' rates against the reference.
    let track = fs::read_to_string(out.join("track.svg")).unwrap();
    for t in [
        "\nwheel_right_joint rate\n",
        "rate [rad/s]",
        "\ntorso_lift_joint\n",
        "position [m]",
        "\narm_7_joint\n",
        "angle [rad]",
        "\nreference\n",
    ] {
        assert!(track.contains(t), "track.svg has no {t:?}");
    }
    assert_eq!(track.matches("\nt [s]\n").count(), 12, "one panel per coordinate");
    let logerr = fs::read_to_string(out.join("logerr.svg")).unwrap();
    assert!(
        logerr.contains("\narm_3_joint\n")
            && logerr.contains("|error| [rad] (log)")
            && logerr.contains("|error| [m] (log)"),
        "logerr.svg"
    );
    let tau = fs::read_to_string(out.join("tau.svg")).unwrap();
    assert!(
        tau.contains("force [N]") && tau.contains("URDF effort limit"),
        "tau.svg"
    );
    let dist = fs::read_to_string(out.join("dist.svg")).unwrap();
    assert!(dist.contains("\narm_1_joint: τ̂_p and τ_d\n"), "dist.svg");
    let v = fs::read_to_string(out.join("v.svg")).unwrap();
    assert!(v.contains("V (log scale)") && !v.contains("arm_1_joint"), "v.svg");
    // α̂: one panel per adapted parameter (arm_7_link's 10), the true values with and
    // without the payload, the payload's switch-on.
    let alpha = fs::read_to_string(out.join("alpha.svg")).unwrap();
    for p in ["m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz"] {
        assert!(
            alpha.contains(&format!("\narm_7_link.{p}\n")),
            "alpha.svg has no panel {p}"
        );
    }
    for t in [
        "true α (payload)",
        "true α (no payload)",
        "payload on",
        "mass [kg]",
        "inertia [kg·m²]",
    ] {
        assert!(alpha.contains(t), "alpha.svg has no {t:?}");
    }
    assert!(!alpha.contains("arm_6_link."), "only the adapted body");
    let top = fs::read_to_string(out.join("top.svg")).unwrap();
    for t in [
        "reference",
        "start",
        "payload on",
        "x [m]",
        "y [m]",
        "pid-nominal",
        "apbc-payload",
    ] {
        assert!(top.contains(t), "top.svg has no {t:?}");
    }
    assert!(fs::read(out.join("err.png")).unwrap().starts_with(b"\x89PNG"));
    // The figures replace the default ones, and report.md links them.
    assert!(!out.join("errors-nominal.png").exists() && !out.join("path.png").exists());
    let report = fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains("(dist.svg)") && report.contains("(err.png)"),
        "{report}"
    );
}

#[test]
fn bad_figure_tables_of_a_urdf_scenario_get_one_line() {
    let dir = TempDir::new("tiago", "bad-figures");
    let fig = |kind: &str, runs: &str, extra: &str| {
        format!("[[figure]]\nfile = \"f.png\"\nkind = \"{kind}\"\nruns = [{runs}]\ntitle = \"t\"\n{extra}")
    };
    let cases = [
        (
            fig("errors", "\"pid\"", ""),
            vec!["figure[0].runs", "\"pid\"", "names of runs"],
        ),
        (
            fig("lyapunov", "\"pid-nominal\"", ""),
            vec!["figure[0].runs", "type = \"pid\"", "\"pbc\" or \"apbc\""],
        ),
        (
            fig("disturbance-estimate", "\"pbc-nominal\"", ""),
            vec!["figure[0].runs", "type = \"apbc\""],
        ),
        (
            fig("errors", "\"pid-nominal\"", "time = [0.1, 0.5]"),
            vec!["figure[0].time", "[0.1, 0.5]", "within [0, simulation.horizon = 0.2]"],
        ),
        (
            fig("errors", "\"pid-nominal\"", "").replace("f.png", "f.pdf"),
            vec!["figure[0].file", "\"f.pdf\"", ".png or .svg"],
        ),
        (fig("energy", "\"pid-nominal\"", ""), vec!["figure[0].kind", "energy"]),
    ];
    for (text, expected) in cases {
        let (o, out) = run(&dir, &short_tiago(0.2, 0.1, |t| set_figures(t, &text)));
        assert_one_error_line(&text, &o, &expected);
        assert!(!out.exists(), "{text}: nothing written");
    }
}

#[test]
fn a_urdf_study_runs_with_dopri5() {
    let dir = TempDir::new("tiago", "dopri5");
    let (o, out) = run(
        &dir,
        &short_tiago(0.2, 0.1, |t| {
            let sim = t["simulation"].as_table_mut().unwrap();
            sim.insert("integrator".into(), "dopri5".into());
            sim.insert("rtol".into(), 1e-8.into());
        }),
    );
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let report = fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains("Dormand–Prince 5(4) (dopri5), rtol 1e-8, atol"),
        "{report}"
    );
    let summary: Value = serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for r in summary["runs"].as_array().unwrap() {
        assert_eq!(r["status"], "completed", "{}", r["name"]);
        // Accepted adaptive steps (a stiff PID takes about as many as RK4's 200 at 1 ms).
        let steps = r["steps"].as_u64().unwrap();
        assert!(steps > 5 && steps < 2000, "{}: {steps} steps", r["name"]);
    }
    let csv = fs::read_to_string(out.join("apbc-payload.csv")).unwrap();
    assert_eq!(csv.lines().count(), 22, "a header and 21 rows at the output times");
}

/// `arm_1_joint`'s reference (and initial position) at 2.9 rad, above its URDF upper limit
/// of 2.749 rad.
fn arm_1_at(t: &mut toml::Table, position: f64) {
    t["reference"]["joints"]["arm_1_joint"] = value(&format!("{{ offset = {position} }}"));
    t["initial"]["eta"]["arm_1_joint"] = position.into();
}

#[test]
fn a_reference_beyond_a_joint_limit_is_reported_by_joint_on_stderr_in_the_summary_and_the_report() {
    let dir = TempDir::new("tiago", "limits");
    let (o, out) = run(&dir, &short_tiago(0.4, 0.2, |t| arm_1_at(t, 2.9)));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "stderr: {stderr}");
    let summary: Value = serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let report = fs::read_to_string(out.join("report.md")).unwrap();
    for run in summary["runs"].as_array().unwrap() {
        let name = run["name"].as_str().unwrap();
        // On stderr: every run's reference sat above the limit for the whole 0.4 s.
        let line = format!(
            "warning: run {name}: arm_1_joint reference above its upper limit 2.749 rad for 0.40 s (max 2.9 rad)"
        );
        assert!(stderr.lines().any(|l| l == line), "{line} not in {stderr}");
        // In the summary, structured.
        let entry = run["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .find(|w| w["joint"] == "arm_1_joint" && w["what"] == "reference")
            .unwrap_or_else(|| panic!("{name}: {}", run["warnings"]));
        assert_eq!(entry["limit"], "upper");
        assert_eq!(entry["limit_value"], 2.74889357189);
        assert_eq!(entry["extreme"], 2.9);
        let time = entry["time_outside"].as_f64().unwrap();
        assert!((time - 0.4).abs() < 1e-9, "{name}: {time}");
        // In the report, a row.
        let row = format!("| {name} | arm_1_joint | reference | upper | 2.74889357189 | 2.9000 | 0.400 |");
        assert!(report.contains(&row), "{row} not in the report:\n{report}");
    }
    assert!(report.contains("## Joint limits"), "{report}");
}

#[test]
fn the_shipped_tiago_references_stay_within_their_joint_limits() {
    let dir = TempDir::new("tiago", "limits-shipped");
    let (o, out) = run(&dir, &short_tiago(0.4, 0.2, |_| {}));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "stderr: {stderr}");
    assert!(!stderr.contains(" reference "), "{stderr}");
    let summary: Value = serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for run in summary["runs"].as_array().unwrap() {
        for w in run["warnings"].as_array().unwrap() {
            assert_eq!(w["what"], "state", "{w}");
            // What the state did is on stderr too, line by line.
            let line = format!(
                "warning: run {}: {} state",
                run["name"].as_str().unwrap(),
                w["joint"].as_str().unwrap()
            );
            assert!(stderr.contains(&line), "{line}: {stderr}");
        }
    }
    // No gain, stop or friction is stiff for the step.
    assert!(
        summary["warnings"].as_array().unwrap().is_empty(),
        "{}",
        summary["warnings"]
    );
}

#[test]
fn bad_limits_sections_get_one_line_naming_file_key_joint_and_range() {
    let dir = TempDir::new("tiago", "bad-limits");
    let cases: Vec<(&str, Edit, Vec<&str>)> = vec![
        (
            "a negative stop stiffness",
            Box::new(|t| {
                t.insert("limits".into(), value("{ enforce = true, stiffness = -1.0 }"));
            }),
            vec![
                "tiago-short.toml",
                "`limits.stiffness.wheel_right_joint`",
                "-1",
                "a finite number > 0 (N·m/rad or N/m)",
            ],
        ),
        (
            "a zero stop stiffness by joint",
            Box::new(|t| {
                t.insert(
                    "limits".into(),
                    value("{ stiffness = { \"*\" = 1e4, arm_2_joint = 0.0 } }"),
                );
            }),
            vec!["`limits.stiffness.arm_2_joint`", "a finite number > 0"],
        ),
        (
            "a negative stop damping by joint",
            Box::new(|t| {
                t.insert(
                    "limits".into(),
                    value("{ enforce = true, damping = { \"*\" = 1.0, arm_1_joint = -2.0 } }"),
                );
            }),
            vec![
                "`limits.damping.arm_1_joint`",
                "-2",
                "a finite number >= 0 (N·m·s/rad or N·s/m)",
            ],
        ),
        (
            "an infinite stop damping",
            Box::new(|t| {
                t.insert("limits".into(), value("{ damping = inf }"));
            }),
            vec!["`limits.damping.wheel_right_joint`", "inf", ">= 0"],
        ),
        (
            "a stop stiffness of an unknown joint",
            Box::new(|t| {
                t.insert("limits".into(), value("{ stiffness = { wrist = 1.0 } }"));
            }),
            vec!["`limits.stiffness.wrist`", "one of wheel_right_joint"],
        ),
        (
            "a stiffness list of the wrong length",
            Box::new(|t| {
                t.insert("limits".into(), value("{ stiffness = [1.0, 2.0] }"));
            }),
            vec!["limits.stiffness", "2 entries", "12"],
        ),
        (
            "an unknown key under [limits]",
            Box::new(|t| {
                t.insert("limits".into(), value("{ enforce = true, hardness = 3.0 }"));
            }),
            vec!["tiago-short.toml", "hardness", "enforce", "stiffness", "damping"],
        ),
        (
            "enforce not a boolean",
            Box::new(|t| {
                t.insert("limits".into(), value("{ enforce = \"yes\" }"));
            }),
            vec!["tiago-short.toml", "enforce", "bool"],
        ),
    ];
    for (what, edit, expected) in cases {
        let (o, _) = run(&dir, &short_tiago(0.4, 0.2, edit));
        assert_one_error_line(what, &o, &expected);
    }
}
