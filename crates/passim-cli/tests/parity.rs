//! Feature parity: every feature of a study works on every robot, the paper's two models
//! (`paper`, `rigid`), the paper's robot read from its URDF (`robots/paper-rigid.urdf`) and
//! TIAGo, tested row by row on one fixture per robot (`tests/parity/`, the same runs on
//! each). A row that fails names every robot it fails on. The table these rows check is in
//! `docs/scenario.md` ("Every feature on every robot").

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod common;
use common::{TempDir, BIN};

/// The robots of the parity table, by fixture name.
const ROBOTS: [&str; 4] = ["paper", "rigid", "paper-rigid-urdf", "tiago"];

/// The runs of every fixture.
const RUNS: [&str; 7] = [
    "pid-nominal",
    "pbc-nominal",
    "apbc-nominal",
    "computed-torque-nominal",
    "pid-changed",
    "apbc-changed",
    "apbc-real",
];

/// The figures of every fixture: one of each kind.
const FIGURES: [&str; 8] = [
    "tracking.png",
    "errors.png",
    "log-errors.png",
    "torques.svg",
    "path.png",
    "alpha.png",
    "disturbance-estimate.png",
    "lyapunov.png",
];

fn passim(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().expect("runs passim")
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/parity")
}

/// The fixture of `robot`: `rigid` is `paper.toml` with `[model] name = "rigid"` (the
/// consistent rigid-body model of the same robot, whose α has a seventh entry `I_2a`, so
/// its adaptation gains have seven), written into `tmp`.
fn fixture(tmp: &TempDir, robot: &str) -> PathBuf {
    if robot == "rigid" {
        let text = fs::read_to_string(fixtures().join("paper.toml")).unwrap();
        let rigid = text
            .replacen("[model]\nname = \"paper\"", "[model]\nname = \"rigid\"", 1)
            .replacen("name = \"parity-paper\"", "name = \"parity-rigid\"", 1)
            .replace(
                "gamma_alpha = [0.5, 0.5, 0.5, 0.5, 0.5, 0.5]",
                "gamma_alpha = [0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5]",
            );
        assert_ne!(rigid, text, "the paper fixture names its model");
        let file = tmp.path().join("rigid.toml");
        fs::write(&file, rigid).unwrap();
        return file;
    }
    fixtures().join(format!("{robot}.toml"))
}

/// Runs the fixture of `robot` into `tmp/<robot>` (figures too) and returns the directory
/// and the output.
fn study(tmp: &TempDir, robot: &str) -> (PathBuf, Output) {
    let dir = tmp.path().join(robot);
    let out = passim(&["run", s(&fixture(tmp, robot)), "--out", s(&dir)]);
    (dir, out)
}

/// Asserts that `check` holds for every robot, reporting every robot where it does not.
fn every_robot(row: &str, mut check: impl FnMut(&TempDir, &str) -> Result<(), String>) {
    let failures: Vec<String> = ROBOTS
        .iter()
        .filter_map(|robot| {
            let tmp = TempDir::new("parity", &format!("{row}-{robot}"));
            check(&tmp, robot).err().map(|e| format!("{robot}: {e}"))
        })
        .collect();
    assert!(failures.is_empty(), "row `{row}` fails on:\n{}", failures.join("\n"));
}

fn ensure(ok: bool, what: impl FnOnce() -> String) -> Result<(), String> {
    if ok {
        Ok(())
    } else {
        Err(what())
    }
}

fn completed(out: &Output) -> Result<(), String> {
    ensure(out.status.code() == Some(0), || {
        format!("exit {:?}: {}", out.status.code(), String::from_utf8_lossy(&out.stderr))
    })
}

/// A CSV as its header and rows of numbers.
fn read_csv(path: &Path) -> Result<(Vec<String>, Vec<Vec<f64>>), String> {
    let text = fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap_or("").split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|x| x.parse::<f64>().unwrap_or(f64::NAN)).collect())
        .collect();
    Ok((header, rows))
}

fn summary(dir: &Path) -> Result<serde_json::Value, String> {
    let bytes = fs::read(dir.join("summary.json")).map_err(|e| format!("summary.json: {e}"))?;
    serde_json::from_slice(&bytes).map_err(|e| format!("summary.json: {e}"))
}

/// `passim run`: exit 0, the stdout RMS table of every window, a CSV per run, the summary
/// with every run, the report, the scenario copy and the manifest.
#[test]
fn run_prints_the_rms_table_and_writes_every_output() {
    every_robot("run", |tmp, robot| {
        let (dir, out) = study(tmp, robot);
        completed(&out)?;
        let stdout = String::from_utf8_lossy(&out.stdout);
        for window in ["0-0.5", "1-1.5"] {
            ensure(stdout.contains(&format!("RMS error over {window} s")), || {
                format!("no RMS table of {window} in stdout:\n{stdout}")
            })?;
        }
        for run in RUNS {
            ensure(stdout.lines().any(|l| l.starts_with(run)), || {
                format!("no stdout row of {run}")
            })?;
            let (header, rows) = read_csv(&dir.join(format!("{run}.csv")))?;
            ensure(
                header.first().map(String::as_str) == Some("t") && rows.len() == 151,
                || format!("{run}.csv: {} rows, header {:?}", rows.len(), header.first()),
            )?;
        }
        let names: Vec<String> = summary(&dir)?["runs"]
            .as_array()
            .map(|a| a.iter().map(|r| r["name"].as_str().unwrap_or("").to_string()).collect())
            .unwrap_or_default();
        ensure(names == RUNS, || format!("summary.json runs {names:?}"))?;
        for file in ["report.md", "scenario.toml", "manifest.json"] {
            ensure(dir.join(file).is_file(), || format!("no {file}"))?;
        }
        Ok(())
    });
}

/// Every figure kind, drawn from the fixture's `[[figure]]` entries.
#[test]
fn every_figure_kind_is_drawn() {
    every_robot("figures", |tmp, robot| {
        let (dir, out) = study(tmp, robot);
        completed(&out)?;
        for file in FIGURES {
            let bytes = fs::read(dir.join(file)).map_err(|e| format!("{file}: {e}"))?;
            let signature: &[u8] = if file.ends_with(".svg") { b"<svg" } else { b"\x89PNG" };
            ensure(bytes.windows(signature.len()).take(200).any(|w| w == signature), || {
                format!("{file} is not a {}", if file.ends_with(".svg") { "SVG" } else { "PNG" })
            })?;
            ensure(bytes.len() > 5_000, || format!("{file}: only {} bytes", bytes.len()))?;
        }
        Ok(())
    });
}

/// Settling times: in the report (a table) and in the summary, for the adaptive run.
#[test]
fn settling_times_in_report_and_summary() {
    every_robot("settling", |tmp, robot| {
        let (dir, out) = study(tmp, robot);
        completed(&out)?;
        let report = fs::read_to_string(dir.join("report.md")).map_err(|e| e.to_string())?;
        ensure(report.contains("Settling time"), || {
            "report.md has no settling times".into()
        })?;
        let runs = summary(&dir)?["runs"].clone();
        let apbc = runs
            .as_array()
            .and_then(|a| a.iter().find(|r| r["name"] == "apbc-nominal"))
            .cloned()
            .unwrap_or_default();
        let settling = apbc["settling_time"].as_object().map(|o| o.len()).unwrap_or(0);
        let n = if robot == "tiago" { 12 } else { 4 };
        ensure(settling == n, || {
            format!("summary.json apbc-nominal settling_time has {settling} entries, not {n}")
        })
    });
}

/// The report's claims: the paper's three (a row per coordinate in each table) and the
/// parameter-change claim, both from one `[report]`, on every robot.
#[test]
fn both_claim_sets_in_the_report() {
    every_robot("claims", |tmp, robot| {
        let (dir, out) = study(tmp, robot);
        completed(&out)?;
        let report = fs::read_to_string(dir.join("report.md")).map_err(|e| e.to_string())?;
        let n = if robot == "tiago" { 12 } else { 4 };
        let paper = report
            .split("## The paper's claims, measured")
            .nth(1)
            .ok_or("report.md has no section on the paper's claims")?;
        let claim3 = paper
            .split("### 3.")
            .nth(1)
            .ok_or("the paper's claims have no claim 3")?;
        let inputs = claim3
            .lines()
            .take_while(|l| !l.starts_with("- "))
            .filter(|l| l.starts_with("| τ"))
            .count();
        ensure(inputs == n, || format!("claim 3 has {inputs} input rows, not {n}"))?;
        for claim in ["### 1.", "### 2."] {
            ensure(paper.contains(claim), || {
                format!("the paper's claims have no `{claim}`")
            })?;
        }
        // Five verdicts: two on claim 1, two on claim 2, one on claim 3.
        let verdicts = paper.matches("supported**").count() + paper.matches("**no data**").count();
        ensure(verdicts >= 5, || {
            format!("the paper's claims give {verdicts} verdicts, not 5")
        })?;
        ensure(
            report.contains("## Does adaptation keep the error small after the"),
            || "report.md has no parameter-change claim".into(),
        )?;
        let change = if robot.starts_with("paper-rigid") || robot == "tiago" {
            "payload"
        } else {
            "parameter perturbation"
        };
        ensure(report.contains(&format!("after the {change}?")), || {
            format!("the parameter-change claim does not name the {change}")
        })
    });
}

/// The columns of `header` starting with `prefix`.
fn columns<'a>(header: &'a [String], prefix: &'a str) -> impl Iterator<Item = usize> + 'a {
    header
        .iter()
        .enumerate()
        .filter(move |(_, h)| h.starts_with(prefix))
        .map(|(i, _)| i)
}

/// The disturbance acts from its start and only in the runs that take it; the parameter
/// change (perturbation, and on URDF robots the payload) moves the adaptive run away from
/// the nominal one after its start only.
#[test]
fn disturbances_and_parameter_changes_act_from_their_start() {
    every_robot("disturbance-perturbation", |tmp, robot| {
        let (dir, out) = study(tmp, robot);
        completed(&out)?;
        let (header, nominal) = read_csv(&dir.join("apbc-nominal.csv"))?;
        let (_, changed) = read_csv(&dir.join("apbc-changed.csv"))?;
        let dist: Vec<usize> = columns(&header, "tau_dist_").collect();
        ensure(!dist.is_empty(), || "no tau_dist columns".into())?;
        for (row_n, row_c) in nominal.iter().zip(&changed) {
            let t = row_c[0];
            let applied = dist.iter().any(|&j| row_c[j] != 0.0);
            ensure(dist.iter().all(|&j| row_n[j] == 0.0), || {
                format!("apbc-nominal disturbed at {t}")
            })?;
            if t < 0.5 {
                ensure(!applied, || format!("apbc-changed disturbed at {t} < 0.5"))?;
                ensure(row_n[1..] == row_c[1..], || {
                    format!("apbc-changed differs before 0.5 s (t = {t})")
                })?;
            }
        }
        let late = changed.iter().filter(|r| r[0] > 0.6).count();
        let disturbed = changed
            .iter()
            .filter(|r| r[0] > 0.6 && dist.iter().any(|&j| r[j] != 0.0))
            .count();
        ensure(disturbed * 10 >= late * 9, || {
            format!("disturbed in {disturbed} of {late} rows after 0.6 s")
        })
    });
}

/// A payload on the closed-form models: on `rigid` it acts where α expresses it (the
/// `[[payload]]` of `paper-rigid-urdf.toml`, at link 2's centre, attached in the changed
/// runs: their α steps at its start and their errors differ from the runs without it); on
/// `paper`, whose energies hold no point mass on link 2, it is refused with one line.
#[test]
fn a_payload_acts_on_rigid_and_is_refused_on_link_2_of_the_paper_model() {
    let payload = "\n[[payload]]\nlink = \"link2\"\nmass = 1.0\npoint = [0.25, 0.0, 0.0]\nstart = 0.5\n";
    for robot in ["paper", "rigid"] {
        let tmp = TempDir::new("parity", &format!("payload-{robot}"));
        let text = fs::read_to_string(fixture(&tmp, robot)).unwrap();
        let attached = text.replace("name = \"apbc-changed\"\n", "name = \"apbc-changed\"\npayload = true\n");
        assert_ne!(attached, text, "the fixture has an apbc-changed run");
        let file = tmp.path().join("payload.toml");
        fs::write(&file, format!("{attached}{payload}")).unwrap();
        let dir = tmp.path().join("out");
        let out = passim(&["run", s(&file), "--out", s(&dir)]);
        let err = String::from_utf8_lossy(&out.stderr);
        if robot == "paper" {
            assert_eq!(out.status.code(), Some(2), "{robot}: {err}");
            assert_eq!(err.trim_end().lines().count(), 1, "{robot}: {err}");
            assert!(
                err.contains("payload.toml") && err.contains("`payload[0].link`"),
                "{robot}: {err}"
            );
            assert!(!dir.exists(), "{robot}: nothing written");
            continue;
        }
        assert!(out.status.success(), "{robot}: {err}");
        // The same run without the payload: the same rows before its start, others after.
        let (plain, _) = study(&tmp, robot);
        let (_, with) = read_csv(&dir.join("apbc-changed.csv")).unwrap();
        let (_, without) = read_csv(&plain.join("apbc-changed.csv")).unwrap();
        assert_eq!(with.len(), without.len(), "{robot}: rows");
        for (a, b) in with.iter().zip(&without) {
            if a[0] < 0.5 {
                assert_eq!(a, b, "{robot}: t = {} before the payload", a[0]);
            }
        }
        let differ = with.iter().zip(&without).filter(|(a, b)| a[0] > 0.6 && a != b).count();
        let late = with.iter().filter(|a| a[0] > 0.6).count();
        assert_eq!(differ, late, "{robot}: rows after the payload that it changed");
        let summary = fs::read_to_string(dir.join("summary.json")).unwrap();
        assert!(summary.contains("\"payload\": true"), "{robot}: the run is flagged");
    }
}

/// The robot as it really is: the actuators' saturation and rate limit (the command logged
/// beside the applied torque), friction and sensors (a run that differs from the same run
/// without them), robust adaptation (estimates logged); the report's actuator section.
#[test]
fn actuators_friction_sensors_and_robust_adaptation_act() {
    every_robot("realism", |tmp, robot| {
        let (dir, out) = study(tmp, robot);
        completed(&out)?;
        let (header, real) = read_csv(&dir.join("apbc-real.csv"))?;
        let commanded: Vec<usize> = columns(&header, "tau_cmd_").collect();
        let n = if robot == "tiago" { 12 } else { 4 };
        ensure(commanded.len() == n, || format!("{} tau_cmd columns", commanded.len()))?;
        ensure(columns(&header, "alpha_hat_").count() > 0, || {
            "no alpha_hat columns".into()
        })?;
        let report = fs::read_to_string(dir.join("report.md")).map_err(|e| e.to_string())?;
        ensure(report.contains("## Actuator limits"), || {
            "report.md has no actuator section".into()
        })?;
        // The same run without friction and sensors.
        let text = fs::read_to_string(fixture(tmp, robot)).unwrap();
        let plain = text.replace("friction = true\nsensors = true\n", "");
        ensure(plain != text, || {
            "the fixture's apbc-real takes friction and sensors".into()
        })?;
        let file = tmp.path().join("plain.toml");
        fs::write(&file, plain.replace("../../../../robots/", &format!("{}/", robots()))).unwrap();
        let again = tmp.path().join("plain");
        completed(&passim(&["run", s(&file), "--out", s(&again), "--no-plots"]))?;
        let (_, without) = read_csv(&again.join("apbc-real.csv"))?;
        ensure(without[1..] != real[1..], || {
            "friction and sensors change nothing".into()
        })
    });
}

fn robots() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../robots")
        .canonicalize()
        .unwrap()
        .display()
        .to_string()
}

/// `passim animate`: a GIF of a run of every robot.
#[test]
fn animate_draws_every_robot() {
    every_robot("animate", |tmp, robot| {
        let dir = tmp.path().join(robot);
        completed(&passim(&[
            "run",
            s(&fixture(tmp, robot)),
            "--out",
            s(&dir),
            "--no-plots",
        ]))?;
        completed(&passim(&["animate", s(&dir), "apbc-changed"]))?;
        let gif = fs::read(dir.join("apbc-changed.gif")).map_err(|e| e.to_string())?;
        ensure(gif.starts_with(b"GIF89a") && gif.len() > 10_000, || {
            format!("a GIF of {} bytes", gif.len())
        })
    });
}

/// An output directory runs again, from another working directory, to the same CSVs.
#[test]
fn an_output_directory_runs_again_from_anywhere() {
    every_robot("again", |tmp, robot| {
        let dir = tmp.path().join(robot);
        completed(&passim(&[
            "run",
            s(&fixture(tmp, robot)),
            "--out",
            s(&dir),
            "--no-plots",
        ]))?;
        let elsewhere = tmp.path().join("elsewhere");
        fs::create_dir_all(&elsewhere).unwrap();
        let again = Command::new(BIN)
            .current_dir(&elsewhere)
            .args(["run", s(&dir.join("scenario.toml")), "--out", "again", "--no-plots"])
            .output()
            .unwrap();
        completed(&again)?;
        for run in RUNS {
            let file = format!("{run}.csv");
            ensure(
                fs::read(dir.join(&file)).ok() == fs::read(elsewhere.join("again").join(&file)).ok(),
                || format!("{file} differs when run again"),
            )?;
        }
        Ok(())
    });
}

/// The sweep file of `robot`: 4 samples of the disturbance's scale and one gain of the
/// adaptive runs, by coordinate index (paper) or joint name (URDF).
fn sweep_file(tmp: &TempDir, robot: &str) -> PathBuf {
    let gain = match robot {
        "paper" | "rigid" => "run[2].controller.kd1[0]",
        "paper-rigid-urdf" => "run[2].controller.kd1.wheel_right_joint",
        _ => "run[2].controller.kd1.arm_1_joint",
    };
    let scenario = fixture(tmp, robot);
    let text = format!(
        "name = \"parity-sweep\"\nscenario = {:?}\nruns = [\"apbc-nominal\", \"apbc-changed\"]\nsamples = 4\nseed = \
         11\nthreshold = 0.5\nsuccess_window = \"1-1.5\"\n\n[[vary]]\nkey = \"disturbance.scale\"\ndistribution = \
         \"uniform\"\nmin = 0.5\nmax = 1.5\n\n[[vary]]\nkey = \"{gain}\"\ndistribution = \"log-uniform\"\nmin = \
         5.0\nmax = 20.0\n",
        s(&scenario)
    );
    let file = tmp.path().join("sweep.toml");
    fs::write(&file, text).unwrap();
    file
}

/// `passim sweep`, two shards and `passim merge`: the merged samples table is the
/// unsharded one's bytes; the scalar loop and the SIMD lanes (where the robot has them)
/// give the same bytes.
#[test]
fn sweep_shards_merge_and_lanes_agree() {
    every_robot("sweep", |tmp, robot| {
        let sweep = sweep_file(tmp, robot);
        let whole = tmp.path().join("whole");
        completed(&passim(&["sweep", s(&sweep), "--out", s(&whole), "--no-plots"]))?;
        let samples = fs::read(whole.join("samples.csv")).map_err(|e| e.to_string())?;
        ensure(samples.iter().filter(|b| **b == b'\n').count() == 1 + 4 * 2, || {
            "samples.csv does not have 8 rows".into()
        })?;
        // The fixture has a run with sensors: the drift of the estimates is tracked.
        let text = String::from_utf8_lossy(&samples);
        let header: Vec<&str> = text.lines().next().unwrap_or_default().split(',').collect();
        let drift = header.iter().position(|c| *c == "alpha_hat_max");
        ensure(
            drift.is_some() && header.contains(&"alpha_hat_drift") && header.contains(&"tau_hat_max"),
            || format!("samples.csv has no drift columns: {header:?}"),
        )?;
        for line in text.lines().skip(1) {
            let v: f64 = line
                .split(',')
                .nth(drift.unwrap_or(0))
                .and_then(|x| x.parse().ok())
                .unwrap_or(f64::NAN);
            ensure(v.is_finite() && v > 0.0, || {
                format!("alpha_hat_max = {v} in row {line}")
            })?;
        }
        let mut shards = Vec::new();
        for k in 1..=2 {
            let dir = tmp.path().join(format!("shard{k}"));
            let shard = format!("{k}/2");
            completed(&passim(&[
                "sweep",
                s(&sweep),
                "--out",
                s(&dir),
                "--no-plots",
                "--shard",
                &shard,
            ]))?;
            shards.push(dir);
        }
        let merged = tmp.path().join("merged");
        let mut args = vec!["merge", "--out", s(&merged), "--no-plots"];
        args.extend(shards.iter().map(|d| s(d)));
        completed(&passim(&args))?;
        ensure(
            fs::read(merged.join("samples.csv")).ok().as_deref() == Some(&samples[..]),
            || "merged shards differ from the whole sweep".into(),
        )?;
        let scalar = tmp.path().join("scalar");
        let out = Command::new(BIN)
            .env("PASSIM_SIMD", "scalar")
            .args(["sweep", s(&sweep), "--out", s(&scalar), "--no-plots"])
            .output()
            .unwrap();
        completed(&out)?;
        ensure(
            fs::read(scalar.join("samples.csv")).ok().as_deref() == Some(&samples[..]),
            || "PASSIM_SIMD=scalar differs from the default".into(),
        )
    });
}
