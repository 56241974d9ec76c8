//! `passim run` on `scenarios/tiago-reach.toml`, shortened to three of its runs
//! (task-pbc, the kinematic baseline, task-pbc with the orientation task): the task-space
//! CSV columns, `summary.json`'s `task` entries and `report.md`'s tables, with the
//! orientation's only where a run tracks it.

use std::fs;
use std::path::Path;
use std::process::Command;

use serde_json::Value;

mod common;
use common::{TempDir, BIN};

#[test]
fn task_outputs_show_the_orientation_only_for_the_runs_that_track_it() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let text = fs::read_to_string(root.join("scenarios/tiago-reach.toml")).unwrap();
    let mut t: toml::Table = toml::from_str(&text).unwrap();
    let urdf = root.join("robots/tiago/tiago.urdf");
    t["model"]["urdf"] = toml::Value::String(urdf.display().to_string());
    t["simulation"]["horizon"] = 0.5.into();
    t["payload"][0]["start"] = 0.25.into();
    t["metrics"]["windows"] =
        toml::from_str::<toml::Table>(r#"w = [{ name = "all", start = 0.0, end = 0.5, closed = true }]"#).unwrap()["w"]
            .clone();
    let keep = ["task-pbc-nominal", "task-kinematic-nominal", "task-pbc-orientation"];
    let runs: Vec<toml::Value> = t["run"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|r| keep.contains(&r["name"].as_str().unwrap()))
        .cloned()
        .collect();
    assert_eq!(runs.len(), keep.len());
    t["run"] = toml::Value::Array(runs);
    let dir = TempDir::new("task", "outputs");
    let file = dir.path().join("reach.toml");
    fs::write(&file, toml::to_string(&t).unwrap()).unwrap();
    let out = dir.path().join("out");
    let o = Command::new(BIN)
        .args(["run", file.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .output()
        .expect("the passim binary runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));

    let header = |run: &str| -> Vec<String> {
        let csv = fs::read_to_string(out.join(format!("{run}.csv"))).unwrap();
        csv.lines().next().unwrap().split(',').map(String::from).collect()
    };
    let position = [
        "task_x",
        "task_y",
        "task_z",
        "task_x_d",
        "task_y_d",
        "task_z_d",
        "task_error",
    ];
    let orientation = ["task_rx", "task_ry", "task_rz", "task_orientation_error"];
    for run in keep {
        let h = header(run);
        let tail: Vec<&str> = h
            .iter()
            .map(String::as_str)
            .skip_while(|c| *c != "effort")
            .skip(1)
            .collect();
        let mut want: Vec<&str> = position.to_vec();
        if run == "task-pbc-orientation" {
            want.extend(orientation);
        }
        assert_eq!(tail, want, "{run}: the columns after effort");
    }
    // The orientation columns: e_R and its norm.
    let csv = fs::read_to_string(out.join("task-pbc-orientation.csv")).unwrap();
    let h = header("task-pbc-orientation");
    let col = |name: &str| h.iter().position(|c| c == name).unwrap();
    for line in csv.lines().skip(1) {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        let e = [v[col("task_rx")], v[col("task_ry")], v[col("task_rz")]];
        let norm = (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt();
        approx::assert_relative_eq!(
            v[col("task_orientation_error")],
            norm,
            max_relative = 1e-12,
            epsilon = 1e-300
        );
    }

    let summary: Value = serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for r in summary["runs"].as_array().unwrap() {
        let name = r["name"].as_str().unwrap();
        let task = r["windows"]["all"]["task"].as_object().expect("a task entry");
        let mut keys: Vec<&str> = task.keys().map(String::as_str).collect();
        keys.sort_unstable();
        if name == "task-pbc-orientation" {
            assert_eq!(
                keys,
                ["max_orientation", "max_position", "rms_orientation", "rms_position"]
            );
            let (rms, max) = (
                task["rms_orientation"].as_f64().unwrap(),
                task["max_orientation"].as_f64().unwrap(),
            );
            assert!(rms > 0.0 && rms <= max && max < 0.1, "{name}: {rms} rad, {max} rad");
        } else {
            assert_eq!(keys, ["max_position", "rms_position"], "{name}");
        }
        assert!(r["controller"].as_str().unwrap().starts_with("task-"), "{name}");
    }
    let controllers: Vec<&str> = summary["runs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["controller"].as_str().unwrap())
        .collect();
    assert!(controllers.contains(&"task-kinematic"), "{controllers:?}");

    let report = fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("## Task space: `arm_tool_link`"));
    let orientation_table = report
        .split("Orientation error ‖e_R‖")
        .nth(1)
        .expect("an orientation table");
    let table_end = orientation_table.find("\n## ").unwrap_or(orientation_table.len());
    let table = &orientation_table[..table_end];
    assert!(table.contains("| task-pbc-orientation |"));
    assert!(!table.contains("| task-pbc-nominal |") && !table.contains("| task-kinematic-nominal |"));
    assert!(out.join("task.png").exists());
}
