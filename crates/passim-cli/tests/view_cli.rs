//! `passim view DIR`: one self-contained HTML page for a paper study and a TIAGo study —
//! three.js and the data embedded, nothing fetched, listed in the directory's manifest —
//! whose embedded poses are the runs' CSV states; meshes found by `--mesh-path`; the size
//! of a full TIAGo page extrapolated from short ones; bad input gets one line, exit code 2.
//! (The page in a real browser: tests/browser/run.sh.)

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use base64::Engine as _;
use serde_json::Value;

mod common;
use common::{short_paper_scenario, TempDir, BIN};

fn passim(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().expect("runs passim")
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn assert_ok(out: &Output) {
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
}

fn assert_usage_error(out: &Output, needle: &str) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "stderr: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    assert!(
        err.starts_with("error: ") && err.contains(needle),
        "`{needle}` not in: {err}"
    );
}

/// A 2-s paper study (rows every 10 ms) in `tmp/paper`.
fn paper_study(tmp: &TempDir) -> PathBuf {
    let mut sc = short_paper_scenario(2.0, 1.0);
    sc.figures.clear();
    sc.report = None;
    let file = tmp.path().join("short.toml");
    fs::write(&file, sc.to_toml()).unwrap();
    let dir = tmp.path().join("paper");
    assert_ok(&passim(&["run", s(&file), "--out", s(&dir), "--no-plots"]));
    dir
}

/// `scenarios/tiago.toml` over `horizon` s with the runs `runs` (indices) and the URDF
/// at `urdf` (as written in the file), in `tmp/NAME`.
fn tiago_study(tmp: &TempDir, name: &str, horizon: f64, runs: &[usize], urdf: &str) -> PathBuf {
    let text = fs::read_to_string(repo().join("scenarios/tiago.toml")).unwrap();
    let mut t: toml::Table = toml::from_str(&text).unwrap();
    t["model"]["urdf"] = toml::Value::String(urdf.to_string());
    t["simulation"]["horizon"] = horizon.into();
    t["payload"][0]["start"] = (horizon / 2.0).into();
    let windows: toml::Table = toml::from_str(&format!(
        "w = [{{ name = \"all\", start = 0.0, end = {horizon}, closed = true }}]"
    ))
    .unwrap();
    t["metrics"]["windows"] = windows["w"].clone();
    t.remove("report");
    let all = t["run"].as_array().unwrap().clone();
    t["run"] = toml::Value::Array(runs.iter().map(|&i| all[i].clone()).collect());
    let file = tmp.path().join(format!("{name}.toml"));
    fs::write(&file, toml::to_string(&t).unwrap()).unwrap();
    let dir = tmp.path().join(name);
    let out = passim(&["run", s(&file), "--out", s(&dir), "--no-plots"]);
    assert!(
        matches!(out.status.code(), Some(0 | 3)),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    dir
}

/// The JSON the page embeds.
fn page_data(html: &str) -> Value {
    let start = html.find("id=\"passim-data\">").expect("the data element") + "id=\"passim-data\">".len();
    let end = start + html[start..].find("</script>").unwrap();
    serde_json::from_str(&html[start..end]).expect("the data is JSON")
}

fn floats(b64: &Value) -> Vec<f32> {
    let bytes = base64::engine::general_purpose::STANDARD
        .decode(b64.as_str().unwrap())
        .unwrap();
    bytes
        .chunks(4)
        .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
        .collect()
}

/// The page has no address to fetch: no `http://` or `https://` outside its licence
/// comment, no `src=` or `href=` attribute, and three.js only as `data:` URLs.
fn assert_offline(html: &str) {
    let licence_end = html.find("-->").unwrap();
    let body = &html[licence_end..];
    for needle in ["http://", "https://", " src=", " href=", "<link", "fetch("] {
        assert!(!body.contains(needle), "the page contains `{needle}`");
    }
    let map_start = html.find("<script type=\"importmap\">").unwrap() + "<script type=\"importmap\">".len();
    let map_end = map_start + html[map_start..].find("</script>").unwrap();
    let map: Value = serde_json::from_str(&html[map_start..map_end]).unwrap();
    let imports = map["imports"].as_object().unwrap();
    assert_eq!(imports.len(), 9);
    assert!(imports
        .values()
        .all(|u| u.as_str().unwrap().starts_with("data:text/javascript;base64,")));
}

fn csv_rows(path: &Path, cols: &[&str]) -> Vec<Vec<f64>> {
    let mut r = csv::Reader::from_path(path).unwrap();
    let header = r.headers().unwrap().clone();
    let idx: Vec<usize> = cols
        .iter()
        .map(|c| header.iter().position(|h| h == *c).unwrap())
        .collect();
    r.records()
        .map(|rec| {
            let rec = rec.unwrap();
            idx.iter().map(|&i| rec[i].parse().unwrap()).collect()
        })
        .collect()
}

/// The root body's pose at frame `f` of a run: x, y, and the heading from its quaternion.
fn root_pose(poses: &[f32], bodies: usize, f: usize) -> (f64, f64, f64) {
    let p = &poses[f * bodies * 7..];
    let (qz, qw) = (f64::from(p[5]), f64::from(p[6]));
    (f64::from(p[0]), f64::from(p[1]), 2.0 * qz.atan2(qw))
}

fn assert_angle(a: f64, b: f64) {
    let d = (a - b + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI;
    assert!(d.abs() < 1e-5, "{a} vs {b}");
}

#[test]
fn a_paper_study_gets_one_offline_page_listed_in_its_manifest() {
    let tmp = TempDir::new("view", "paper");
    let dir = paper_study(&tmp);
    let out = passim(&["view", s(&dir)]);
    assert_ok(&out);
    let html = fs::read_to_string(dir.join("view.html")).expect("DIR/view.html by default");
    assert_offline(&html);
    let manifest: Value = serde_json::from_str(&fs::read_to_string(dir.join("manifest.json")).unwrap()).unwrap();
    assert!(manifest["files"].as_array().unwrap().iter().any(|f| f == "view.html"));
    let data = page_data(&html);
    // 2 s at 60 frames/s: 121 frames; five bodies (platform, two wheels, two links).
    assert_eq!(data["frames"], 121);
    let bodies = data["bodies"].as_array().unwrap().len();
    assert_eq!(bodies, 5);
    let runs = data["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 6, "every run of the study");
    let colors: Vec<&str> = runs.iter().map(|r| r["color"].as_str().unwrap()).collect();
    assert_eq!(
        colors[..3],
        ["#1f77b4", "#2ca02c", "#ff7f0e"],
        "PID blue, PBC green, APBC orange"
    );
    let times = floats(&data["times"]);
    assert_eq!(times.len(), 121);
    approx::assert_abs_diff_eq!(f64::from(times[60]), 1.0, epsilon = 1e-6);
    // The embedded base pose is the CSV's at the frame's row (frame k at t = k/60 s shows
    // the last row at or before it).
    for run in runs {
        let name = run["name"].as_str().unwrap();
        let rows = csv_rows(&dir.join(format!("{name}.csv")), &["t", "x", "y", "theta"]);
        let poses = floats(&run["poses"]);
        assert_eq!(poses.len(), 121 * bodies * 7);
        assert_eq!(floats(&run["ee"]).len(), 121 * 3);
        for f in [0, 7, 60, 120] {
            let t = f64::from(times[f]);
            let row = rows.iter().rposition(|r| r[0] <= t + 1e-9).unwrap();
            let (x, y, th) = root_pose(&poses, bodies, f);
            approx::assert_abs_diff_eq!(x, rows[row][1], epsilon = 1e-5);
            approx::assert_abs_diff_eq!(y, rows[row][2], epsilon = 1e-5);
            assert_angle(th, rows[row][3]);
        }
        assert_eq!(run["status"], "completed");
    }
    // A chosen run, elsewhere; --force to write over it.
    let other = tmp.path().join("apbc.html");
    assert_ok(&passim(&[
        "view",
        s(&dir),
        "--run",
        "apbc-disturbed",
        "--out",
        s(&other),
    ]));
    let one = page_data(&fs::read_to_string(&other).unwrap());
    assert_eq!(one["runs"].as_array().unwrap().len(), 1);
    assert_eq!(one["runs"][0]["name"], "apbc-disturbed");
    assert_usage_error(
        &passim(&["view", s(&dir), "--run", "apbc-disturbed", "--out", s(&other)]),
        "file exists; pass --force",
    );
    assert_ok(&passim(&[
        "view",
        s(&dir),
        "--run",
        "pid-nominal",
        "--out",
        s(&other),
        "--force",
    ]));
}

#[test]
fn bad_directories_runs_and_options_get_one_line() {
    let tmp = TempDir::new("view", "bad");
    let dir = paper_study(&tmp);
    assert_usage_error(&passim(&["view", s(&tmp.path().join("nowhere"))]), "no such directory");
    assert_usage_error(&passim(&["view", s(tmp.path())]), "scenario.toml: cannot read");
    assert_usage_error(
        &passim(&["view", s(&dir), "--run", "nope"]),
        "--run nope: no run `nope` in",
    );
    assert_usage_error(
        &passim(&["view", s(&dir), "--out", "x.png"]),
        "expected a file name ending in .html",
    );
    assert_usage_error(
        &passim(&["view", s(&dir), "--fps", "0"]),
        "--fps: expected a whole number from 1 to 120",
    );
    fs::remove_file(dir.join("pid-nominal.csv")).unwrap();
    assert_usage_error(
        &passim(&["view", s(&dir), "--run", "pid-nominal"]),
        "--run pid-nominal: the run has no CSV",
    );
    fs::write(dir.join("pbc-nominal.csv"), "t,x\n0,1\n").unwrap();
    assert_usage_error(
        &passim(&["view", s(&dir), "--run", "pbc-nominal"]),
        "pbc-nominal.csv: the header has no column `y`",
    );
}

#[test]
fn a_tiago_study_is_drawn_from_its_urdf_with_the_forward_kinematics_of_its_runs() {
    let tmp = TempDir::new("view", "tiago");
    let urdf = repo().join("robots/tiago/tiago.urdf");
    // pid-nominal and apbc-payload over 1 s, the payload from 0.5 s.
    let dir = tiago_study(&tmp, "tiago", 1.0, &[0, 6], s(&urdf));
    let out = passim(&["view", s(&dir)]);
    assert_ok(&out);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("0 of 24 mesh references found"), "{err}");
    let html = fs::read_to_string(dir.join("view.html")).unwrap();
    assert_offline(&html);
    let data = page_data(&html);
    let bodies = data["bodies"].as_array().unwrap();
    // The root's rigid group and the 12 joints' bodies.
    assert_eq!(bodies.len(), 13);
    assert_eq!(bodies[0]["name"], "base_footprint");
    let shapes = |b: &Value| -> Vec<String> {
        b["shapes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| s["type"].as_str().unwrap().to_string())
            .collect()
    };
    // Without its meshes, the base is drawn from the URDF's boxes and cylinders and the
    // inertia of the links whose only visual is a mesh; each joint has its axis.
    assert!(shapes(&bodies[0]).iter().any(|t| t == "box"));
    for b in &bodies[1..] {
        assert_eq!(shapes(b).iter().filter(|t| *t == "axis").count(), 1, "{}", b["name"]);
        assert!(shapes(b).iter().any(|t| t == "box" || t == "cylinder"), "{}", b["name"]);
    }
    assert_eq!(data["payloads"].as_array().unwrap().len(), 1);
    let runs = data["runs"].as_array().unwrap();
    assert_eq!(runs[0]["payload"], false);
    assert_eq!(runs[1]["payload"], true);
    assert_eq!(runs[1]["color"], "#ff7f0e");
    assert_eq!(data["frames"], 61);
    let times = floats(&data["times"]);
    let robot = passim::model::urdf::load(&urdf, &passim::model::urdf::UrdfOptions::default()).unwrap();
    for run in runs {
        let name = run["name"].as_str().unwrap();
        let rows = csv_rows(
            &dir.join(format!("{name}.csv")),
            &["t", "x", "y", "theta", "torso_lift_joint"],
        );
        let poses = floats(&run["poses"]);
        assert_eq!(poses.len(), 61 * 13 * 7);
        for f in [0, 30, 60] {
            let row = rows.iter().rposition(|r| r[0] <= f64::from(times[f]) + 1e-9).unwrap();
            let (x, y, th) = root_pose(&poses, 13, f);
            approx::assert_abs_diff_eq!(x, rows[row][1], epsilon = 1e-5);
            approx::assert_abs_diff_eq!(y, rows[row][2], epsilon = 1e-5);
            assert_angle(th, rows[row][3]);
            // The torso's body rises by its prismatic coordinate above its zero pose: its
            // height is the joint's fixed offset plus the coordinate.
            let torso = robot.bodies().position(|b| b == "torso_lift_link").unwrap();
            let z = f64::from(poses[(f * 13 + torso) * 7 + 2]);
            let body = &robot.multibody.bodies[torso + passim::model::tree::ROOT_BODY];
            let base_z = body.x_tree.r.z;
            approx::assert_abs_diff_eq!(z, base_z + rows[row][4], epsilon = 1e-5);
        }
    }
}

#[test]
fn tiago_meshes_are_embedded_when_found_and_the_urdf_can_be_given() {
    let tmp = TempDir::new("view", "mesh");
    let urdf = repo().join("robots/tiago/tiago.urdf");
    let dir = tiago_study(&tmp, "tiago", 0.1, &[0], s(&urdf));
    // A study whose URDF moved: its path, relative to the scenario, is not found from the
    // directory or its parents, so --urdf names it.
    let copy = fs::read_to_string(dir.join("scenario.toml")).unwrap();
    // (The output directory names its copy of the URDF, robot.urdf, beside scenario.toml.)
    let moved = copy.replace("\"robot.urdf\"", "\"../no/such/tiago.urdf\"");
    assert_ne!(moved, copy);
    fs::write(dir.join("scenario.toml"), moved).unwrap();
    assert_usage_error(
        &passim(&["view", s(&dir)]),
        "[model] urdf \"../no/such/tiago.urdf\": not found from",
    );
    let meshes = tmp.path().join("meshes");
    let arm = meshes.join("example-robot-data/robots/tiago_description/meshes/arm");
    fs::create_dir_all(&arm).unwrap();
    // A one-triangle ASCII STL.
    fs::write(
        arm.join("arm_1.stl"),
        "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 0.1 0 0\nvertex 0 0.1 0\nendloop\nendfacet\nendsolid t\n",
    )
    .unwrap();
    let out = passim(&["view", s(&dir), "--urdf", s(&urdf), "--mesh-path", s(&meshes)]);
    assert_ok(&out);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("1 of 24 mesh references found (1 mesh file(s) embedded)"),
        "{err}"
    );
    let data = page_data(&fs::read_to_string(dir.join("view.html")).unwrap());
    assert_eq!(data["meshes"].as_array().unwrap().len(), 1);
    let arm1 = data["bodies"]
        .as_array()
        .unwrap()
        .iter()
        .find(|b| b["name"] == "arm_1_link")
        .unwrap();
    let types: Vec<&str> = arm1["shapes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["type"].as_str().unwrap())
        .collect();
    assert_eq!(types, ["mesh", "axis"], "the mesh replaces the stand-in");
}

#[test]
fn a_page_of_eight_tiago_runs_over_30_s_stays_under_20_mb() {
    // The page grows by the same bytes per frame (each run's poses, end-effector trace
    // and the reference): measured on 1-s and 2-s studies of all eight runs and
    // extrapolated to 30 s (1801 frames at 60 frames/s).
    let tmp = TempDir::new("view", "size");
    let urdf = repo().join("robots/tiago/tiago.urdf");
    let all: Vec<usize> = (0..8).collect();
    let size = |name: &str, horizon: f64| {
        let dir = tiago_study(&tmp, name, horizon, &all, s(&urdf));
        assert_ok(&passim(&["view", s(&dir)]));
        let html = fs::read_to_string(dir.join("view.html")).unwrap();
        let frames = page_data(&html)["frames"].as_u64().unwrap();
        (html.len() as f64, frames as f64)
    };
    let (s1, f1) = size("one", 1.0);
    let (s2, f2) = size("two", 2.0);
    assert_eq!((f1, f2), (61.0, 121.0));
    let per_frame = (s2 - s1) / (f2 - f1);
    let full = s1 + per_frame * (1801.0 - f1);
    eprintln!("TIAGo page, 8 runs: {s1} B at 1 s, {s2} B at 2 s, {per_frame:.0} B per frame, 30 s ≈ {full:.0} B");
    // 13 bodies × 7 floats × 4 bytes × 9 pose sets (8 runs and the reference), plus 8
    // traces of 3 floats, in base64: about 4.4 kB per frame.
    let expected = (13.0 * 7.0 * 4.0 * 9.0 + 8.0 * 3.0 * 4.0) * 4.0 / 3.0;
    approx::assert_relative_eq!(per_frame, expected, max_relative = 0.02);
    assert!(full < 20e6, "{full} bytes");
}

#[test]
fn a_diverged_run_carries_its_time_and_reason_and_holds_its_last_state() {
    let tmp = TempDir::new("view", "diverged");
    // A bound the wheel rates cross within the first steps.
    let mut sc = short_paper_scenario(2.0, 1.0);
    sc.figures.clear();
    sc.report = None;
    sc.simulation.divergence_bound = 1.0;
    let file = tmp.path().join("diverging.toml");
    fs::write(&file, sc.to_toml()).unwrap();
    let dir = tmp.path().join("study");
    let out = passim(&["run", s(&file), "--out", s(&dir), "--no-plots"]);
    assert_eq!(out.status.code(), Some(3), "{}", String::from_utf8_lossy(&out.stderr));
    assert_ok(&passim(&["view", s(&dir)]));
    let data = page_data(&fs::read_to_string(dir.join("view.html")).unwrap());
    let summary: Value = serde_json::from_str(&fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let mut diverged = 0;
    for (run, entry) in data["runs"]
        .as_array()
        .unwrap()
        .iter()
        .zip(summary["runs"].as_array().unwrap())
    {
        assert_eq!(run["name"], entry["name"]);
        assert_eq!(run["status"], entry["status"]);
        if entry["status"] != "diverged" {
            continue;
        }
        diverged += 1;
        assert_eq!(run["diverged"]["t"], entry["diverged_at"]);
        assert_eq!(run["diverged"]["reason"], entry["reason"]);
        // Its frames end with its CSV; after them (when another run goes on) the poses
        // hold its last row.
        let t_end = entry["diverged_at"].as_f64().unwrap();
        let total = data["frames"].as_u64().unwrap() as usize;
        let frames = run["frames"].as_u64().unwrap() as usize;
        assert!(frames >= 1 && frames <= total, "{frames} of {total}");
        assert!(frames as f64 <= t_end * 60.0 + 1.0, "{frames} frames for {t_end} s");
        let poses = floats(&run["poses"]);
        let stride = 5 * 7;
        assert_eq!(poses.len(), total * stride);
        assert_eq!(
            poses[(frames - 1) * stride..frames * stride],
            poses[(total - 1) * stride..]
        );
    }
    assert!(diverged > 0, "the bound makes runs diverge");
}
