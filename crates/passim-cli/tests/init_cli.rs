//! `passim init`: the starter scenario of a URDF robot runs as written with `passim run`,
//! and its passivity-based controllers track — on TIAGo, the paper's robot, the UR5 on the
//! paper's base and random serial chains on a differential-drive base that no scenario of
//! the repository was written for. Also: the URDF path is written relative to the
//! scenario, an existing file is refused without `--force`, and bad input gets one
//! `error:` line and exit code 2 with nothing written.

use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::Instant;

use passim::study::SplitMix64;
use passim::UrdfScenario;
use serde_json::Value;

mod common;
use common::{TempDir, BIN};

/// The largest RMS error over the joints that counts as tracking in the late window
/// (rad, or m for prismatic joints).
const TRACKING: f64 = 0.05;

/// The test horizon (s): payload at 1 s, late window [2, 3] s.
const HORIZON: &str = "3";

fn passim(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().expect("the passim binary runs")
}

fn robots() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Asserts exit code 2 with one `error:` line holding every `expected` substring.
fn assert_one_error_line(what: &str, out: &Output, expected: &[&str]) {
    let err = stderr(out);
    assert!(!err.contains("panicked"), "{what}: panicked: {err}");
    assert_eq!(out.status.code(), Some(2), "{what}: stderr: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{what}: {err}");
    assert!(err.starts_with("error: "), "{what}: {err}");
    for e in expected {
        assert!(err.contains(e), "{what}: expected {e:?} in {err}");
    }
    assert!(out.stdout.is_empty(), "{what}: printed on stdout");
}

/// `passim init` then `passim run` on `urdf`; returns the summary and the worst
/// late-window RMS over the joints of `pbc-payload` and `apbc-payload`.
fn init_and_run(dir: &TempDir, urdf: &Path, extra: &[&str]) -> (Value, [f64; 2]) {
    let scenario = dir.path().join("starter.toml");
    let mut args = vec![
        "init",
        "--urdf",
        urdf.to_str().unwrap(),
        "--out",
        scenario.to_str().unwrap(),
        "--horizon",
        HORIZON,
    ];
    args.extend_from_slice(extra);
    let o = passim(&args);
    assert_eq!(o.status.code(), Some(0), "init {}: {}", urdf.display(), stderr(&o));
    let out = dir.path().join("out");
    let start = Instant::now();
    let o = passim(&[
        "run",
        scenario.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--no-plots",
    ]);
    let elapsed = start.elapsed().as_secs_f64();
    assert_eq!(
        o.status.code(),
        Some(0),
        "run of the starter scenario of {}: {}\n{}",
        urdf.display(),
        stderr(&o),
        fs::read_to_string(&scenario).unwrap()
    );
    let summary: Value = serde_json::from_slice(&fs::read(out.join("summary.json")).unwrap()).unwrap();
    let runs = summary["runs"].as_array().unwrap();
    let names: Vec<&str> = runs.iter().map(|r| r["name"].as_str().unwrap()).collect();
    assert_eq!(
        names,
        [
            "pid-nominal",
            "pbc-nominal",
            "apbc-nominal",
            "computed-torque-nominal",
            "pbc-payload",
            "apbc-payload"
        ]
    );
    for r in runs {
        assert_eq!(r["status"], "completed", "{}: {r}", urdf.display());
    }
    let worst = |run: &str| -> f64 {
        let r = runs.iter().find(|r| r["name"] == run).unwrap();
        let windows = r["windows"].as_object().unwrap();
        assert_eq!(windows.len(), 2, "an early and a late window");
        let late = &windows["2-3"]["rms"];
        late.as_object()
            .unwrap()
            .values()
            .map(|v| v.as_f64().expect("an RMS for every joint"))
            .fold(0.0, f64::max)
    };
    let w = [worst("pbc-payload"), worst("apbc-payload")];
    let text = fs::read_to_string(&scenario).unwrap();
    let step = text.lines().find(|l| l.starts_with("step = ")).unwrap_or("step = ?");
    eprintln!(
        "{}: worst late-window RMS: pbc-payload {:.3e}, apbc-payload {:.3e}; {step}; run in {elapsed:.2} s",
        urdf.display(),
        w[0],
        w[1]
    );
    (summary, w)
}

fn assert_tracks(urdf: &Path, w: [f64; 2]) {
    for (run, e) in ["pbc-payload", "apbc-payload"].iter().zip(w) {
        assert!(
            e < TRACKING,
            "{}: {run}: worst RMS over the joints in the late window {e} >= {TRACKING}",
            urdf.display()
        );
    }
}

#[test]
fn the_starter_scenario_of_tiago_runs_and_tracks() {
    let dir = TempDir::new("init", "tiago");
    let urdf = robots().join("tiago/tiago.urdf");
    let (summary, w) = init_and_run(&dir, &urdf, &[]);
    assert_eq!(summary["coordinates"].as_array().unwrap().len(), 12);
    assert_tracks(&urdf, w);
}

#[test]
fn the_starter_scenario_of_the_papers_robot_runs_and_tracks() {
    let dir = TempDir::new("init", "rigid");
    let urdf = robots().join("paper-rigid.urdf");
    let (_, w) = init_and_run(&dir, &urdf, &["--wheels", "wheel_right_joint,wheel_left_joint"]);
    assert_tracks(&urdf, w);
}

#[test]
fn the_starter_scenario_of_the_ur5_on_the_papers_base_runs_and_tracks() {
    let dir = TempDir::new("init", "ur5");
    let urdf = robots().join("paper-base-ur5.urdf");
    let (_, w) = init_and_run(&dir, &urdf, &[]);
    assert_tracks(&urdf, w);
}

/// A uniform number in `[lo, hi)`.
fn uniform(rng: &mut SplitMix64, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * rng.next_f64()
}

/// A random robot: a box-shaped base on two wheels (radius, track and masses drawn) carrying
/// a serial chain of 2 to 6 revolute joints with drawn axes, lengths, masses, inertias
/// (solid cylinders along each link, plus a drawn offset of the centre of mass), position
/// and velocity limits.
fn random_robot(seed: u64) -> String {
    let mut rng = SplitMix64::new(seed);
    let r = uniform(&mut rng, 0.05, 0.15);
    let track = uniform(&mut rng, 0.15, 0.35);
    let base_mass = uniform(&mut rng, 5.0, 40.0);
    let (bx, by, bz) = (
        uniform(&mut rng, 0.3, 0.8),
        uniform(&mut rng, 0.3, 0.7),
        uniform(&mut rng, 0.1, 0.4),
    );
    let box_i = |m: f64, a: f64, b: f64| m * (a * a + b * b) / 12.0;
    let mut u = String::new();
    let _ = writeln!(u, "<?xml version=\"1.0\"?>\n<robot name=\"random-{seed}\">");
    let _ = writeln!(
        u,
        "  <link name=\"base\"><inertial><origin xyz=\"0 0 {}\"/><mass value=\"{base_mass}\"/>\
         <inertia ixx=\"{}\" ixy=\"0\" ixz=\"0\" iyy=\"{}\" iyz=\"0\" izz=\"{}\"/></inertial></link>",
        r + 0.5 * bz,
        box_i(base_mass, by, bz),
        box_i(base_mass, bx, bz),
        box_i(base_mass, bx, by)
    );
    let wheel_mass = uniform(&mut rng, 0.2, 2.0);
    for (side, y) in [("right", -track), ("left", track)] {
        let iz = 0.5 * wheel_mass * r * r;
        let ix = wheel_mass * (3.0 * r * r + 0.03f64.powi(2)) / 12.0;
        let _ = writeln!(
            u,
            "  <link name=\"wheel_{side}\"><inertial><origin rpy=\"1.5707963267948966 0 0\"/><mass value=\"{wheel_mass}\"/>\
             <inertia ixx=\"{ix}\" ixy=\"0\" ixz=\"0\" iyy=\"{ix}\" iyz=\"0\" izz=\"{iz}\"/></inertial></link>"
        );
        let _ = writeln!(
            u,
            "  <joint name=\"wheel_{side}_joint\" type=\"continuous\"><parent link=\"base\"/><child link=\"wheel_{side}\"/>\
             <origin xyz=\"0 {y} {r}\"/><axis xyz=\"0 1 0\"/><limit effort=\"50\" velocity=\"{}\"/></joint>",
            uniform(&mut rng, 8.0, 30.0)
        );
    }
    let joints = 2 + (rng.next_u64() % 5) as usize;
    let mut parent = "base".to_string();
    let mut offset = format!("{} 0 {}", uniform(&mut rng, -0.2, 0.2), r + bz);
    let mut mass_scale = uniform(&mut rng, 2.0, 10.0);
    let axes = ["1 0 0", "0 1 0", "0 0 1"];
    for k in 0..joints {
        let len = uniform(&mut rng, 0.08, 0.5);
        let m = mass_scale * uniform(&mut rng, 0.5, 1.0);
        mass_scale *= uniform(&mut rng, 0.4, 0.9);
        let rad = uniform(&mut rng, 0.02, 0.06);
        let (ia, it) = (0.5 * m * rad * rad, m * (3.0 * rad * rad + len * len) / 12.0);
        let com = [
            uniform(&mut rng, -0.02, 0.02),
            uniform(&mut rng, -0.02, 0.02),
            0.5 * len,
        ];
        let axis = axes[(rng.next_u64() % 3) as usize];
        let lower = uniform(&mut rng, -3.0, -0.3);
        let upper = uniform(&mut rng, 0.3, 3.0);
        let link = format!("link{k}");
        let _ = writeln!(
            u,
            "  <link name=\"{link}\"><inertial><origin xyz=\"{} {} {}\"/><mass value=\"{m}\"/>\
             <inertia ixx=\"{it}\" ixy=\"0\" ixz=\"0\" iyy=\"{it}\" iyz=\"0\" izz=\"{ia}\"/></inertial></link>",
            com[0], com[1], com[2]
        );
        let _ = writeln!(
            u,
            "  <joint name=\"joint{k}\" type=\"revolute\"><parent link=\"{parent}\"/><child link=\"{link}\"/>\
             <origin xyz=\"{offset}\"/><axis xyz=\"{axis}\"/>\
             <limit lower=\"{lower}\" upper=\"{upper}\" effort=\"100\" velocity=\"{}\"/></joint>",
            uniform(&mut rng, 0.5, 4.0)
        );
        parent = link;
        offset = format!("0 0 {len}");
    }
    // A tool flange merged into the last link.
    let _ = writeln!(
        u,
        "  <link name=\"tool\"/>\n  <joint name=\"tool_joint\" type=\"fixed\"><parent link=\"{parent}\"/>\
         <child link=\"tool\"/><origin xyz=\"{offset}\"/></joint>\n</robot>"
    );
    u
}

#[test]
fn the_starter_scenarios_of_random_chains_run_and_track() {
    for seed in [1, 2, 3, 4] {
        let dir = TempDir::new("init", &format!("random-{seed}"));
        let urdf = dir.path().join(format!("random-{seed}.urdf"));
        fs::write(&urdf, random_robot(seed)).unwrap();
        let (_, w) = init_and_run(&dir, &urdf, &[]);
        assert_tracks(&urdf, w);
    }
}

#[test]
fn the_written_scenario_is_complete_and_points_at_the_urdf_relative_to_itself() {
    let dir = TempDir::new("init", "complete");
    let sub = dir.path().join("studies");
    fs::create_dir_all(&sub).unwrap();
    let urdf = robots().join("paper-base-ur5.urdf");
    let file = sub.join("ur5.toml");
    let o = passim(&[
        "init",
        "--urdf",
        urdf.to_str().unwrap(),
        "--out",
        file.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stderr(&o).contains("passim run"), "{}", stderr(&o));
    let text = fs::read_to_string(&file).unwrap();
    let table: toml::Table = toml::from_str(&text).unwrap();
    let written = table["model"]["urdf"].as_str().unwrap();
    assert!(Path::new(written).is_relative(), "{written}");
    assert_eq!(
        fs::canonicalize(sub.join(written)).unwrap(),
        fs::canonicalize(&urdf).unwrap()
    );
    let sc = UrdfScenario::load(&file).unwrap();
    assert_eq!(sc.file.simulation.horizon, 30.0, "the default horizon");
    assert_eq!(sc.file.payloads.len(), 1);
    assert_eq!(sc.file.payloads[0].start, 10.0);
    assert_eq!(
        sc.file.payloads[0].link, "ee_link",
        "the UR5's flange, merged into wrist_3_link"
    );
    let windows: Vec<(&str, f64, f64)> = sc
        .file
        .metrics
        .windows
        .iter()
        .map(|w| (w.name.as_str(), w.start, w.end))
        .collect();
    assert_eq!(windows, [("5-10", 5.0, 10.0), ("20-30", 20.0, 30.0)]);
    assert_eq!(sc.file.figures.len(), 4);
    assert!(sc.file.report.is_some());
    // Every reference within the URDF's position and velocity limits.
    for (i, l) in sc.robot.limits().iter().enumerate().skip(2) {
        let sig = &sc.reference.joints[i - 2];
        for k in 0..=400 {
            let (p, v, _) = sig.eval(k as f64 * 0.1);
            assert!(p > l.lower && p < l.upper, "joint {i}: {p} outside {l:?}");
            assert!(v.abs() <= 0.5 * l.velocity + 1e-12, "joint {i}: rate {v} against {l:?}");
        }
    }
    // The recipe is in the comments, with its numbers.
    for needle in [
        "kp = ω_i² D_ii",
        "kd = 2 ζ ω_i D_ii",
        "Γ_d = kd1² / (4 D_ii)",
        "h |λ|max",
        "D_ii",
    ] {
        assert!(text.contains(needle), "the file explains {needle:?}");
    }
}

#[test]
fn an_existing_file_is_kept_without_force() {
    let dir = TempDir::new("init", "force");
    let urdf = robots().join("paper-rigid.urdf");
    let file = dir.path().join("mine.toml");
    fs::write(&file, "# my own scenario\n").unwrap();
    let args = [
        "init",
        "--urdf",
        urdf.to_str().unwrap(),
        "--out",
        file.to_str().unwrap(),
    ];
    let o = passim(&args);
    assert_one_error_line("existing file", &o, &["mine.toml", "exists", "--force"]);
    assert_eq!(fs::read_to_string(&file).unwrap(), "# my own scenario\n");
    let mut forced = args.to_vec();
    forced.push("--force");
    let o = passim(&forced);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(UrdfScenario::is_urdf_scenario(&fs::read_to_string(&file).unwrap()));
    assert!(!dir.path().join("mine.toml.tmp").exists());
}

#[test]
fn bad_input_is_one_line_and_writes_nothing() {
    let dir = TempDir::new("init", "bad");
    let file = dir.path().join("out.toml");
    let out = file.to_str().unwrap();
    let rigid = robots().join("paper-rigid.urdf");
    let rigid = rigid.to_str().unwrap();
    let missing = dir.path().join("nope.urdf");
    let not_urdf = dir.path().join("not.urdf");
    fs::write(&not_urdf, "<robot name=\"x\"><link name=\"a\"/></rob").unwrap();
    let nowhere = dir.path().join("no/such/dir/x.toml");
    let cases: Vec<(Vec<&str>, Vec<&str>)> = vec![
        (
            vec!["--urdf", missing.to_str().unwrap(), "--out", out],
            vec!["--urdf", "nope.urdf", "cannot read"],
        ),
        (
            vec!["--urdf", not_urdf.to_str().unwrap(), "--out", out],
            vec!["--urdf", "not.urdf", "not a complete XML document, so not a URDF"],
        ),
        (
            vec!["--urdf", rigid, "--out", out, "--wheels", "theta1,wheel_left_joint"],
            vec!["--urdf", "wheels", "theta1"],
        ),
        (
            vec!["--urdf", rigid, "--out", out, "--wheels", "only_one"],
            vec!["--wheels", "RIGHT,LEFT"],
        ),
        (
            vec!["--urdf", rigid, "--out", out, "--wheel-radius", "-0.1"],
            vec!["wheel radius = -0.1", "> 0"],
        ),
        (
            vec!["--urdf", rigid, "--out", out, "--horizon", "0.5"],
            vec!["--horizon = 0.5", "from 1 to 1e5"],
        ),
        (
            vec!["--urdf", rigid, "--out", nowhere.to_str().unwrap()],
            vec!["--out", "does not exist"],
        ),
        (
            vec!["--urdf", rigid, "--out", dir.path().to_str().unwrap()],
            vec!["--out", "is a directory"],
        ),
        (vec!["--urdf", rigid], vec!["missing required argument", "--out"]),
    ];
    for (args, expected) in cases {
        let mut all = vec!["init"];
        all.extend_from_slice(&args);
        let o = passim(&all);
        assert_one_error_line(&args.join(" "), &o, &expected);
        assert!(!file.exists(), "{}: wrote the file", args.join(" "));
    }
}
