//! `passim animate`: a study's output directory becomes a valid, reproducible animated
//! GIF of one run, of the paper's models and of a URDF robot (`robots/paper-rigid.urdf`);
//! bad directories, runs, files and options get one line and exit code 2.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod common;
use common::{short_paper_scenario, TempDir, BIN};

fn passim(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().expect("runs passim")
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A 2-s paper study (rows every 10 ms), disturbed from 1 s, written to `tmp/study`.
fn study(tmp: &TempDir, model_file: Option<&str>) -> PathBuf {
    let mut sc = short_paper_scenario(2.0, 1.0);
    if let Some(name) = model_file {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios").join(name);
        let rigid = passim::Scenario::from_toml(&fs::read_to_string(path).unwrap(), name).unwrap();
        sc.model = rigid.model;
        sc.runs = rigid.runs;
    }
    sc.figures.clear();
    sc.report = None;
    let file = tmp.path().join("short.toml");
    fs::write(&file, sc.to_toml()).unwrap();
    let dir = tmp.path().join("study");
    let out = passim(&["run", s(&file), "--out", s(&dir), "--no-plots"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    dir
}

/// One decoded frame: its delay and its rectangle (left, top, width, height).
type FrameInfo = (u16, (u16, u16, u16, u16));

/// Decodes a GIF: canvas size, and each frame's delay and rectangle.
fn decode(bytes: &[u8]) -> ((u16, u16), Vec<FrameInfo>) {
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::Indexed);
    let mut dec = opts.read_info(bytes).expect("a valid GIF header");
    let size = (dec.width(), dec.height());
    let mut frames = Vec::new();
    while let Some(f) = dec.read_next_frame().expect("a valid frame") {
        assert_eq!(f.buffer.len(), usize::from(f.width) * usize::from(f.height));
        frames.push((f.delay, (f.left, f.top, f.width, f.height)));
    }
    (size, frames)
}

fn assert_usage_error(out: &Output, needle: &str) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "stderr: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    assert!(err.contains(needle), "`{needle}` not in: {err}");
    assert!(out.stdout.is_empty());
}

#[test]
fn writes_a_valid_reproducible_gif_with_one_frame_per_interval() {
    let tmp = TempDir::new("animate", "gif");
    let dir = study(&tmp, None);
    assert!(dir.join("scenario.toml").is_file(), "the study describes itself");
    let out = passim(&["animate", s(&dir), "pbc-disturbed"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let gif = fs::read(dir.join("pbc-disturbed.gif")).expect("DIR/RUN.gif by default");
    assert_eq!(&gif[..6], b"GIF89a");
    let (size, frames) = decode(&gif);
    assert_eq!(size, (960, 480));
    // 2 s at 10 fps: frames at 0, 0.1, …, 2.0 s.
    assert_eq!(frames.len(), 21);
    assert_eq!(frames[0].1, (0, 0, 960, 480), "the first frame is whole");
    assert!(
        frames[..20].iter().all(|f| f.0 == 10),
        "10 hundredths of a second per frame"
    );
    assert_eq!(frames[20].0, 150, "the last frame is held before the loop");
    assert!(
        frames[1..].iter().all(|f| f.1 .2 < 960 || f.1 .3 < 480),
        "later frames store only what changed"
    );
    assert!(gif.len() < 400_000, "small: {} bytes", gif.len());
    // Byte-identical when made again, here with --out and --fps.
    let again = tmp.path().join("again.gif");
    let out = passim(&["animate", s(&dir), "pbc-disturbed", "--out", s(&again)]);
    assert_eq!(out.status.code(), Some(0));
    assert!(fs::read(&again).unwrap() == gif, "two runs give different bytes");
    // Whatever the number of rendering threads.
    let one = tmp.path().join("one-thread.gif");
    let out = Command::new(BIN)
        .args(["animate", s(&dir), "pbc-disturbed", "--out", s(&one)])
        .env("RAYON_NUM_THREADS", "1")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert!(fs::read(&one).unwrap() == gif, "one thread gives different bytes");
    let fast = tmp.path().join("fast.gif");
    let out = passim(&["animate", s(&dir), "pbc-disturbed", "--out", s(&fast), "--fps", "20"]);
    assert_eq!(out.status.code(), Some(0));
    let (_, frames) = decode(&fs::read(&fast).unwrap());
    assert_eq!(frames.len(), 41, "2 s at 20 fps");
    assert_eq!(frames[0].0, 5);
    // No temporary file is left behind.
    let leftovers: Vec<_> = fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
    // An existing output is kept unless --force.
    let out = passim(&["animate", s(&dir), "pbc-disturbed"]);
    assert_usage_error(&out, "pass --force");
    let out = passim(&["animate", s(&dir), "pbc-disturbed", "--force"]);
    assert_eq!(out.status.code(), Some(0));
    assert!(fs::read(dir.join("pbc-disturbed.gif")).unwrap() == gif);
}

/// The paper's robot as a URDF (`robots/paper-rigid.urdf`), 1 s of PID, PBC and APBC,
/// with settling times; the URDF path absolute, `{urdf}`.
const RIGID_URDF_SCENARIO: &str = r#"
name = "paper-rigid-urdf"
[model]
urdf = "{urdf}"
[initial]
base = [0.0, 0.0, 0.0]
eta = [0.0, 0.0, 0.3, -0.2]
[reference.base]
speed = 0.3
yaw_rate = 0.3
heading0 = 0.0
[reference.joints.theta1]
offset = 0.0
[reference.joints.theta2]
offset = 0.0
[simulation]
horizon = 1.0
step = 0.001
integrator = "rk4"
output_interval = 0.01
sample_period = 0.0
divergence_bound = 1.0e3
[metrics]
windows = [{ name = "all", start = 0.0, end = 1.0, closed = true }]
[[run]]
name = "pid"
controller = { type = "pid", kp = [35.0, 35.0, 35.0, 35.0], ki = [25.0, 25.0, 25.0, 25.0], kd = [5.0, 5.0, 5.0, 5.0] }
[[run]]
name = "apbc"
controller = { type = "apbc", gamma = [6.0, 6.0, 6.0, 6.0], kd1 = [20.0, 20.0, 20.0, 20.0], gamma_alpha = 0.5, gamma_d = [50.0, 50.0, 50.0, 50.0] }
[report]
apbc_nominal = "apbc"
apbc_payload = "apbc"
before_window = "all"
after_window = "all"
small_error = 0.01
settle_tolerance = 0.05
settle_dwell = 0.2
"#;

/// A URDF study: one stdout block of four joints, its default figures (α̂ of every body,
/// the path), the output directory that runs again to the same CSVs from another working
/// directory, and the animation of a run, the stick figure from the URDF's joint frames.
#[test]
fn animates_a_urdf_robot_from_its_self_describing_output_directory() {
    let tmp = TempDir::new("animate", "urdf");
    let urdf = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/paper-rigid.urdf");
    let file = tmp.path().join("rigid-urdf.toml");
    fs::write(&file, RIGID_URDF_SCENARIO.replace("{urdf}", s(&urdf))).unwrap();
    let dir = tmp.path().join("study");
    let out = passim(&["run", s(&file), "--out", s(&dir)]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("RMS error over all s [rad or m]\n"), "{stdout}");
    let head = stdout.lines().nth(2).unwrap();
    assert_eq!(
        head.split_whitespace().collect::<Vec<_>>(),
        ["run", "wheel_right", "wheel_left", "theta1", "theta2", "status"]
    );
    let summary: serde_json::Value = serde_json::from_slice(&fs::read(dir.join("summary.json")).unwrap()).unwrap();
    let apbc = &summary["runs"][1]["settling_time"];
    assert_eq!(apbc.as_object().unwrap().len(), 4, "{apbc}");
    for f in ["path.png", "alpha.png"] {
        assert!(fs::read(dir.join(f)).unwrap().starts_with(b"\x89PNG"), "{f}");
    }
    // Again from the output directory, from another working directory.
    let elsewhere = tmp.path().join("elsewhere");
    fs::create_dir_all(&elsewhere).unwrap();
    let again = Command::new(BIN)
        .current_dir(&elsewhere)
        .args(["run", s(&dir.join("scenario.toml")), "--out", "again", "--no-plots"])
        .output()
        .unwrap();
    assert_eq!(
        again.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    for run in ["pid", "apbc"] {
        let csv = format!("{run}.csv");
        assert_eq!(
            fs::read(dir.join(&csv)).unwrap(),
            fs::read(elsewhere.join("again").join(&csv)).unwrap()
        );
    }
    let out = passim(&["animate", s(&dir), "apbc", "--fps", "10"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let bytes = fs::read(dir.join("apbc.gif")).unwrap();
    let (size, frames) = decode(&bytes);
    assert_eq!(size, (960, 480));
    assert_eq!(frames.len(), 11, "1 s at 10 fps");
    // Reproducible, and a run the directory does not hold is named with the ones it does.
    let again = dir.join("again.gif");
    let out = passim(&["animate", s(&dir), "apbc", "--out", s(&again)]);
    assert_eq!(out.status.code(), Some(0));
    assert_eq!(fs::read(&again).unwrap(), bytes);
    assert_usage_error(&passim(&["animate", s(&dir), "pbc"]), "available: pid, apbc");
}

#[test]
fn animates_the_rigid_model_and_a_scenario_given_by_hand() {
    let tmp = TempDir::new("animate", "rigid");
    let dir = study(&tmp, Some("paper-rigid.toml"));
    // An older output directory has no scenario.toml: --scenario supplies it.
    let copy = tmp.path().join("copy.toml");
    fs::rename(dir.join("scenario.toml"), &copy).unwrap();
    let out = passim(&["animate", s(&dir), "apbc-nominal"]);
    assert_usage_error(&out, "scenario.toml: not found");
    let out = passim(&["animate", s(&dir), "apbc-nominal", "--scenario", s(&copy), "--fps", "5"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let (_, frames) = decode(&fs::read(dir.join("apbc-nominal.gif")).unwrap());
    assert_eq!(frames.len(), 11, "2 s at 5 fps");
}

#[test]
fn a_diverged_run_is_animated_up_to_its_last_row() {
    let tmp = TempDir::new("animate", "diverged");
    let mut sc = short_paper_scenario(3.0, 1.0);
    sc.report = None;
    sc.figures.clear();
    // An integral gain of 5000 makes the PID loop unstable within the first second.
    let text = sc.to_toml().replacen(
        "ki = [25.0, 25.0, 25.0, 25.0]",
        "ki = [5000.0, 5000.0, 5000.0, 5000.0]",
        1,
    );
    assert!(text.contains("5000.0"), "the scenario has the PID gains inline");
    let file = tmp.path().join("unstable.toml");
    fs::write(&file, text).unwrap();
    let dir = tmp.path().join("study");
    let out = passim(&["run", s(&file), "--out", s(&dir), "--no-plots"]);
    assert!(out.status.code().is_some(), "{}", String::from_utf8_lossy(&out.stderr));
    let summary: serde_json::Value = serde_json::from_slice(&fs::read(dir.join("summary.json")).unwrap()).unwrap();
    let pid = &summary["runs"][0];
    assert_eq!(pid["name"], "pid-nominal");
    assert_eq!(pid["status"], "diverged", "{pid}");
    let csv = fs::read_to_string(dir.join("pid-nominal.csv")).unwrap();
    let last: f64 = csv.lines().last().unwrap().split(',').next().unwrap().parse().unwrap();
    assert!(last < 3.0);
    let out = passim(&["animate", s(&dir), "pid-nominal"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let (_, frames) = decode(&fs::read(dir.join("pid-nominal.gif")).unwrap());
    // Frames every 0.1 s up to the last row, and one at the last row if between two.
    let on_grid = (last / 0.1 + 1e-9).floor() as usize + 1;
    let between = last - 0.1 * (on_grid - 1) as f64 > 1e-10;
    assert_eq!(frames.len(), on_grid + usize::from(between), "last row at {last} s");
}

#[test]
fn bad_directories_runs_files_and_options_give_one_line_and_exit_2() {
    let tmp = TempDir::new("animate", "bad");
    let dir = study(&tmp, None);
    let missing = tmp.path().join("no-such-dir");
    assert_usage_error(
        &passim(&["animate", s(&missing), "pid-nominal"]),
        "no-such-dir: no such directory",
    );
    let out = passim(&["animate", s(&dir), "pid-nomnal"]);
    assert_usage_error(&out, "no run `pid-nomnal`");
    assert_usage_error(
        &out,
        "available: pid-nominal, pbc-nominal, apbc-nominal, pid-disturbed, pbc-disturbed, apbc-disturbed",
    );
    fs::remove_file(dir.join("pbc-nominal.csv")).unwrap();
    let out = passim(&["animate", s(&dir), "pbc-nominal"]);
    assert_usage_error(&out, "run `pbc-nominal` has no CSV");
    assert_usage_error(
        &out,
        "available: pid-nominal, apbc-nominal, pid-disturbed, pbc-disturbed, apbc-disturbed",
    );

    // A malformed CSV: a number that is not one, a missing column, rows out of order.
    let csv = dir.join("pid-nominal.csv");
    let text = fs::read_to_string(&csv).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let header: Vec<&str> = lines[0].split(',').collect();
    let x = header.iter().position(|h| *h == "x").unwrap();
    let mut fields: Vec<String> = lines[5].split(',').map(String::from).collect();
    fields[x] = "1.2.3".into();
    lines[5] = fields.join(",");
    fs::write(&csv, lines.join("\n")).unwrap();
    let out = passim(&["animate", s(&dir), "pid-nominal"]);
    assert_usage_error(
        &out,
        "pid-nominal.csv: line 6, column `x`: expected a number, got `1.2.3`",
    );
    fs::write(&csv, text.replacen("theta_2_d", "theta_2_desired", 1)).unwrap();
    assert_usage_error(
        &passim(&["animate", s(&dir), "pid-nominal"]),
        "pid-nominal.csv: the header has no column `theta_2_d`",
    );
    let mut rows: Vec<&str> = text.lines().collect();
    rows.swap(3, 4);
    fs::write(&csv, rows.join("\n")).unwrap();
    assert_usage_error(&passim(&["animate", s(&dir), "pid-nominal"]), "line 5, column `t`");
    fs::write(&csv, format!("{}\n", lines[0])).unwrap();
    assert_usage_error(&passim(&["animate", s(&dir), "pid-nominal"]), "no data rows");
    fs::write(&csv, "t,x\n0,1,2\n").unwrap();
    assert_usage_error(&passim(&["animate", s(&dir), "pid-nominal"]), "pid-nominal.csv: ");

    // A broken scenario copy; options out of range.
    for (args, needle) in [
        (vec!["--fps", "0"], "--fps: expected a whole number from 1 to 50, got 0"),
        (vec!["--fps", "51"], "--fps"),
        (vec!["--fps", "ten"], "--fps"),
        (vec!["--out", "movie.png"], "expected a file name ending in .gif"),
    ] {
        let mut all = vec!["animate", s(&dir), "pid-disturbed"];
        all.extend(args);
        assert_usage_error(&passim(&all), needle);
    }
    let out_dir = tmp.path().join("a-dir.gif");
    fs::create_dir(&out_dir).unwrap();
    assert_usage_error(
        &passim(&["animate", s(&dir), "pid-disturbed", "--out", s(&out_dir)]),
        "is a directory",
    );
    fs::write(dir.join("scenario.toml"), "name = 3\n").unwrap();
    assert_usage_error(&passim(&["animate", s(&dir), "pid-disturbed"]), "scenario.toml");
    assert!(!dir.join("pid-disturbed.gif").exists(), "nothing written on an error");
}
