//! Every bad input gets one line on stderr, starting with `error:`, naming the file (or
//! the argument) and the key with its allowed range, and exit code 2; never a panic.
//!
//! The scenario corpus lives in `tests/bad-inputs/`: each file is `scenarios/paper.toml`
//! (`scenarios/paper-reach.toml` for the `task-*` files) with one defect (described in its
//! first line). [`SCENARIOS`] lists every file with
//! the words its error must contain.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

mod common;
use common::{paper_toml, snapshot, TempDir, BIN};

/// A fresh directory under the system's temporary directory, removed on drop.
fn passim(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().expect("the passim binary runs")
}

fn corpus_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad-inputs")
}

/// Asserts exit code 2 and a single `error:` line on stderr holding every `expected`
/// substring; returns that line.
fn assert_usage_error(what: &str, out: &Output, expected: &[&str]) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !stderr.contains("panicked") && out.status.code() != Some(101),
        "{what}: panicked: {stderr}"
    );
    assert_eq!(out.status.code(), Some(2), "{what}: exit code; stderr: {stderr}");
    let text = stderr.trim_end_matches('\n');
    assert_eq!(
        text.lines().count(),
        1,
        "{what}: expected one line on stderr, got:\n{stderr}"
    );
    assert!(
        text.starts_with("error: "),
        "{what}: stderr does not start with `error: `: {text}"
    );
    for e in expected {
        assert!(text.contains(e), "{what}: stderr lacks {e:?}: {text}");
    }
    assert!(out.stdout.is_empty(), "{what}: unexpected stdout");
    text.to_string()
}

/// Each corpus file with the substrings (besides its own name) of its error line: the
/// key, and for a range error the allowed range.
const SCENARIOS: &[(&str, &[&str])] = &[
    // malformed TOML
    (
        "syntax-unclosed-table.toml",
        &["line 96", "unclosed array table", "[[run"],
    ),
    ("syntax-bad-value.toml", &["line 76", "horizon = thirty"]),
    ("syntax-duplicate-key.toml", &["line 77", "duplicate key", "horizon"]),
    ("empty.toml", &["`name`", "missing"]),
    ("not-utf8.toml", &["cannot read", "UTF-8"]),
    // wrong types
    (
        "type-horizon-string.toml",
        &["line 76", "`simulation.horizon`", "expected a number"],
    ),
    ("type-name-integer.toml", &["`name`", "expected a string"]),
    (
        "type-disturbance-bool.toml",
        &["`run[3].disturbance`", "expected a boolean"],
    ),
    ("type-q-table.toml", &["`initial.q`", "expected an array of length 5"]),
    // unknown keys
    (
        "unknown-key-simulation.toml",
        &["`simulation.horizn`", "unknown field", "`horizon`"],
    ),
    ("unknown-key-top.toml", &["`version`", "unknown field"]),
    // the paper's models have no joint limits: no [limits] (a URDF scenario's table)
    ("limits-paper-model.toml", &["`limits`", "unknown field"]),
    (
        "unknown-key-run.toml",
        &["`run[3].foo`", "unknown field", "`controller`"],
    ),
    (
        "unknown-key-gain.toml",
        &["`run[0].controller.kq`", "unknown field", "`kp`"],
    ),
    ("unknown-param.toml", &["`model.params.m_3`", "unknown field", "`m_p`"]),
    // missing keys
    ("missing-step.toml", &["`simulation.step`", "missing"]),
    ("missing-initial.toml", &["`initial`", "missing"]),
    ("missing-runs.toml", &["`run`", "missing"]),
    ("missing-controller-type.toml", &["`run[0].controller.type`", "missing"]),
    // NaN and infinity
    (
        "nan-horizon.toml",
        &["`simulation.horizon` = NaN", "a finite number > 0"],
    ),
    ("inf-step.toml", &["`simulation.step` = inf", "a finite number > 0"]),
    ("nan-initial-q.toml", &["`initial.q[1]` = NaN", "a finite number"]),
    ("inf-speed.toml", &["`reference.base.speed` = -inf", "a finite number"]),
    (
        "nan-gain.toml",
        &["`run[1].controller.kd1[2]` = NaN", "a finite number > 0"],
    ),
    (
        "nan-frequency.toml",
        &["`disturbance.tau_r[0].frequency` = NaN", "a finite number"],
    ),
    (
        "nan-perturbation.toml",
        &["`perturbation.m_2[0].amplitude` = NaN", "a finite number"],
    ),
    // non-physical parameters
    ("mass-zero.toml", &["`model.params.m_p` = 0", "a finite number > 0"]),
    (
        "mass-negative.toml",
        &["`model.params.m_2` = -2", "a finite number > 0"],
    ),
    (
        "inertia-negative.toml",
        &["`model.params.I_p` = -1.2", "a finite number >= 0"],
    ),
    ("length-zero.toml", &["`model.params.l2` = 0", "a finite number > 0"]),
    (
        "radius-negative.toml",
        &["`model.params.r` = -0.1", "a finite number > 0"],
    ),
    ("track-zero.toml", &["`model.params.D` = 0", "a finite number > 0"]),
    (
        "gravity-negative.toml",
        &["`model.params.g` = -9.81", "a finite number >= 0"],
    ),
    ("inertias-zero.toml", &["`model.params`", "positive definite"]),
    ("mass-huge.toml", &["`model.params`", "positive definite"]),
    (
        "plant-factor-negative.toml",
        &["`plant.m_1` = -1", "a finite factor > 0"],
    ),
    // steps, horizon, output
    ("step-zero.toml", &["`simulation.step` = 0", "a finite number > 0"]),
    (
        "step-negative.toml",
        &["`simulation.step` = -0.001", "a finite number > 0"],
    ),
    (
        "horizon-zero.toml",
        &["`simulation.horizon` = 0", "a finite number > 0"],
    ),
    (
        "horizon-negative.toml",
        &["`simulation.horizon` = -30", "a finite number > 0"],
    ),
    (
        "step-above-horizon.toml",
        &["`simulation.step` = 40", "at most the horizon 30"],
    ),
    (
        "too-many-steps.toml",
        &["`simulation.step` = 0.001", "at least horizon / 1e9"],
    ),
    (
        "too-many-rows.toml",
        &["`simulation.output_interval` = 0.1", "at most 1e6 output rows"],
    ),
    (
        "output-finer-than-step.toml",
        &["`simulation.output_interval` = 0.0005", "at least the step 0.001"],
    ),
    (
        "output-not-multiple.toml",
        &["`simulation.output_interval` = 0.0105", "multiple of the step 0.001"],
    ),
    (
        "sample-period-negative.toml",
        &["`simulation.sample_period` = -0.001", "0 (continuous)"],
    ),
    (
        "sample-period-not-multiple.toml",
        &["`simulation.sample_period` = 0.0015", "multiple of the step"],
    ),
    (
        "divergence-bound-zero.toml",
        &["`simulation.divergence_bound` = 0", "a finite number > 0"],
    ),
    (
        "initial-beyond-bound.toml",
        &[
            "`initial.q[3]` = 1e300",
            "reference.theta_1 at t = 0",
            "divergence_bound = 1e6",
        ],
    ),
    (
        "dopri5-rtol-zero.toml",
        &["`simulation.rtol` = 0", "a finite number > 0"],
    ),
    (
        "disturbance-start-negative.toml",
        &["`disturbance.start` = -1", "a finite number >= 0"],
    ),
    (
        "disturbance-start-off-step.toml",
        &["`disturbance.start` = 10.0005", "a multiple of the step"],
    ),
    (
        "disturbance-scale-negative.toml",
        &["`disturbance.scale` = -1", "a finite number >= 0"],
    ),
    // gains: sign and length
    (
        "gain-kp-negative.toml",
        &["`run[0].controller.kp[0]` = -35", "a finite number > 0"],
    ),
    (
        "gain-ki-negative.toml",
        &["`run[3].controller.ki[3]` = -25", "a finite number >= 0"],
    ),
    (
        "gain-gamma-zero.toml",
        &["`run[1].controller.gamma[0]` = 0", "a finite number > 0"],
    ),
    (
        "gain-gamma-d-negative.toml",
        &["`run[2].controller.gamma_d[1]` = -50", "a finite number >= 0"],
    ),
    (
        "gain-kp-short.toml",
        &[
            "`run[0].controller.kp` has 3 entries; expected 4",
            "(one per coordinate: θr, θl, θ1, θ2)",
        ],
    ),
    (
        "gain-kd-long.toml",
        &["`run[0].controller.kd` has 5 entries; expected 4"],
    ),
    (
        "gain-gamma-alpha-short.toml",
        &["`run[2].controller.gamma_alpha` has 5 entries; model `paper` needs 6 (one per parameter: m_p, m_1, m_2, I_p, I_1, I_2)"],
    ),
    (
        "gain-gamma-alpha-rigid.toml",
        &["`run[2].controller.gamma_alpha` has 6 entries; model `rigid` needs 7 (one per parameter: m_p, m_1, m_2, I_p, I_1, I_2, I_2a)"],
    ),
    // per-coordinate values by coordinate name, Γ_α by parameter name
    (
        "gain-name-unknown.toml",
        &["line 94", "`run[0].controller.kp.theta_3`", "`theta_r`, `theta_l`, `theta_1`, `theta_2`, `*`"],
    ),
    (
        "gain-name-missing.toml",
        &["`run[0].controller.kd`", "missing coordinate `theta_r`", "or \"*\" for the rest"],
    ),
    (
        "gain-gamma-alpha-name-unknown.toml",
        &["`run[2].controller.gamma_alpha.I_2a`", "one of m_p, m_1, m_2, I_p, I_1, I_2"],
    ),
    (
        "robust-bound-name-unknown.toml",
        &["`run[2].controller.robust.lower.I_3`", "`I_3`", "one of m_p, m_1, m_2, I_p, I_1, I_2"],
    ),
    (
        "initial-q-short.toml",
        &["line 37", "`initial.q` has 4 entries; expected 5 (one per coordinate: x, y, θ, θ1, θ2)"],
    ),
    // unknown names
    (
        "controller-unknown.toml",
        &["`run[0].controller.type`", "`lqr`", "`pid`, `pbc`, `apbc`"],
    ),
    ("model-unknown.toml", &["`model.name`", "`flat`", "`paper` or `rigid`"]),
    // the neural controllers' network
    (
        "rbf-grid-empty.toml",
        &["`run[1].controller.network.centres`", "= 0", "at least 1", "empty grid"],
    ),
    (
        "rbf-inputs-empty.toml",
        &["`run[1].controller.network.inputs`", "non-empty list"],
    ),
    (
        "rbf-width-negative.toml",
        &["`run[1].controller.network.width_factor`", "= -1", "> 0"],
    ),
    (
        "rbf-joint-unknown.toml",
        &["`run[1].controller.network.joints`", "\"elbow\"", "theta_r, theta_l, theta_1, theta_2"],
    ),
    (
        "rbf-w-max-zero.toml",
        &["`run[1].controller.network.robust.w_max`", "= 0", "> 0"],
    ),
    (
        "rbf-network-unknown-key.toml",
        &["line 98", "`run[1].controller.network.centers`", "unknown field", "`centres`"],
    ),
    (
        "integrator-unknown.toml",
        &["`simulation.integrator`", "`euler`", "`rk4` or `dopri5`"],
    ),
    (
        "wave-unknown.toml",
        &["`disturbance.tau_r[0].wave`", "`tan`", "`sin` or `cos`"],
    ),
    // runs, figures, windows, report
    (
        "run-name-path.toml",
        &["`run[0].name`", "../pid-nominal", "A–Z a–z 0–9"],
    ),
    ("run-name-duplicate.toml", &["`run[1].name`", "one run only"]),
    (
        "run-name-reserved.toml",
        &["`run[1].name`", "other than summary and report"],
    ),
    (
        "figure-unknown-run.toml",
        &["`figure[0].runs`", "pid-nominal-2", "names of runs"],
    ),
    ("figure-duplicate-file.toml", &["`figure[5].file`", "one figure only"]),
    ("figure-file-path.toml", &["`figure[8].file`", "plain file name"]),
    (
        "window-reversed.toml",
        &["`metrics.windows[1].end` = 5", "greater than its start 10"],
    ),
    // times past the horizon: nothing they could mean
    (
        "window-past-horizon.toml",
        &["`metrics.windows[2].end` = 30", "at most simulation.horizon = 20 s"],
    ),
    (
        "window-start-after-horizon.toml",
        &["`metrics.windows[2].start` = 15", "before simulation.horizon = 12 s"],
    ),
    (
        "window-start-negative.toml",
        &["`metrics.windows[0].start` = -1", ">= 0 and before"],
    ),
    (
        "figure-time-past-horizon.toml",
        &["`figure[0].time` = [20, 40]", "within [0, simulation.horizon = 30] s"],
    ),
    (
        "figure-time-negative.toml",
        &["`figure[0].time` = [-5, 5]", "within [0, simulation.horizon = 30] s"],
    ),
    (
        "disturbance-start-after-horizon.toml",
        &[
            "`disturbance.start` = 40",
            "a time before simulation.horizon = 30 s",
            "disturbance = true",
        ],
    ),
    (
        "perturbation-start-at-horizon.toml",
        &["`perturbation.start` = 30", "a time before simulation.horizon = 30 s"],
    ),
    (
        "report-unknown-run.toml",
        &["`report.apbc_nominal`", "the name of a run"],
    ),
    (
        "report-tolerance-zero.toml",
        &["`report.settle_tolerance` = 0", "a finite number > 0"],
    ),
    // the task-space controllers on the paper model (scenarios/paper-reach.toml)
    (
        "task-frame-unknown.toml",
        &["`task.frame`", "gripper", "unknown frame", "base, link1, link2, end_effector"],
    ),
    (
        "task-reach-height.toml",
        &["`task.reference`", "a height of 2.1 m at t = 0 s", "±1.5 m", "never reach"],
    ),
    (
        "task-singular-damping-zero.toml",
        &["`run[0].controller.damping` = 0", "end_effector", "singular", "smallest singular value 0e0", "below 1e-6"],
    ),
    (
        "task-damping-negative.toml",
        &["`run[0].controller.damping` = -1", "a finite number ≥ 0"],
    ),
    ("task-missing.toml", &["`task`", "missing", "task-pbc"]),
    (
        "payload-link-unknown.toml",
        &["`payload[0].link` = `gripper`", "one of base, link1, link2"],
    ),
    (
        "payload-link2-paper-model.toml",
        &["`payload[0].link` = `link2`", "model `paper`", "eqs. 10–11", "rigid"],
    ),
    ("payload-mass-zero.toml", &["`payload[0].mass` = 0", "a finite mass > 0 (kg)"]),
    (
        "payload-none-attached.toml",
        &["`run.payload` = true", "at least one [[payload]]"],
    ),
    (
        "payload-off-axis.toml",
        &["`payload[0].point` = [0.5, 0.1, 0]", "on link2's axis, [d, 0, 0]", "first moments"],
    ),
    (
        "payload-start-off-step.toml",
        &["`payload[0].start` = 10.0005", "a multiple of the step 0.001 s"],
    ),
];

#[test]
fn the_table_lists_every_corpus_file() {
    let mut files: Vec<String> = fs::read_dir(corpus_dir())
        .expect("tests/bad-inputs")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".toml"))
        .collect();
    files.sort();
    let mut listed: Vec<String> = SCENARIOS.iter().map(|(f, _)| f.to_string()).collect();
    listed.sort();
    assert_eq!(files, listed, "tests/bad-inputs/*.toml and SCENARIOS differ");
}

#[test]
fn every_bad_scenario_is_refused_with_one_line_and_creates_nothing() {
    let tmp = TempDir::new("bad-input", "corpus");
    for (file, expected) in SCENARIOS {
        let path = corpus_dir().join(file);
        let out_dir = tmp.path().join(file.trim_end_matches(".toml"));
        let out = passim(&["run", path.to_str().unwrap(), "--out", out_dir.to_str().unwrap()]);
        let mut all = vec![*file];
        all.extend_from_slice(expected);
        assert_usage_error(file, &out, &all);
        assert!(
            !out_dir.exists(),
            "{file}: output directory created for an invalid scenario"
        );
    }
}

#[test]
fn the_library_refuses_the_corpus_too() {
    for (file, _) in SCENARIOS {
        let Ok(text) = fs::read_to_string(corpus_dir().join(file)) else {
            continue; // not UTF-8: refused when read
        };
        let err = passim::Scenario::from_toml(&text, file).expect_err(file);
        let msg = err.to_string();
        assert!(msg.starts_with(&format!("{file}: ")), "{file}: {msg}");
        assert!(!msg.contains('\n'), "{file}: multi-line message: {msg}");
    }
}

#[test]
fn missing_scenario_and_directory_as_scenario() {
    let tmp = TempDir::new("bad-input", "missing");
    let missing = tmp.path().join("no-such-scenario.toml");
    let out_dir = tmp.path().join("out");
    let out = passim(&["run", missing.to_str().unwrap(), "--out", out_dir.to_str().unwrap()]);
    assert_usage_error("missing scenario", &out, &["no-such-scenario.toml", "cannot read"]);
    assert!(!out_dir.exists());
    let out = passim(&["run", tmp.path().to_str().unwrap(), "--out", out_dir.to_str().unwrap()]);
    assert_usage_error(
        "directory as scenario",
        &out,
        &[tmp.path().to_str().unwrap(), "cannot read"],
    );
    assert!(!out_dir.exists());
}

#[test]
fn threads_zero_is_refused_before_anything_is_written() {
    let tmp = TempDir::new("bad-input", "threads");
    let out_dir = tmp.path().join("out");
    let out = passim(&["paper", "--out", out_dir.to_str().unwrap(), "--threads", "0"]);
    assert_usage_error("--threads 0", &out, &["--threads", ">= 1", "0"]);
    assert!(!out_dir.exists());
    let scenario = paper_toml();
    let out = passim(&[
        "run",
        scenario.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
        "--threads",
        "0",
    ]);
    assert_usage_error("run --threads 0", &out, &["--threads", ">= 1"]);
    assert!(!out_dir.exists());
}

#[test]
fn argument_parser_errors_exit_2_without_panic() {
    // Rejected by the argument parser itself: exit code 2 and an `error:` first line.
    let tmp = TempDir::new("bad-input", "clap");
    let out_dir = tmp.path().join("out");
    let o = out_dir.to_str().unwrap();
    for args in [
        vec!["paper", "--out", o, "--threads", "abc"],
        vec!["paper", "--out", o, "--threads", "-1"],
        vec!["paper", "--out", o, "--bogus"],
        vec!["paper"],
        vec!["dynamics", "--v=0,0,0,0"],
        vec!["frobnicate"],
    ] {
        let out = passim(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.starts_with("error: "), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        assert!(!out_dir.exists(), "{args:?}");
    }
}

#[test]
fn missing_required_arguments_are_named_on_the_one_line() {
    let sweep = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/robustness.toml");
    let sweep = sweep.to_str().unwrap();
    let cases: &[(&[&str], &[&str])] = &[
        (&["sweep", sweep], &["missing required argument(s): --out <DIR>"]),
        (
            &["dynamics", "--q=0,0,0,0,0"],
            &["missing required argument(s): --v <V>"],
        ),
        (&["dynamics", "--v=0,0,0,0"], &["missing required argument(s): --q <Q>"]),
        (
            &["run"],
            &["missing required argument(s):", "--out <DIR>", "<SCENARIO>"],
        ),
        (
            &["run", "scenario.toml"],
            &["missing required argument(s): --out <DIR>"],
        ),
        (&["merge", "a", "b"], &["missing required argument(s): --out <DIR>"]),
        (&["paper"], &["missing required argument(s): --out <DIR>"]),
    ];
    for (args, expected) in cases {
        let out = passim(args);
        let line = assert_usage_error(&format!("{args:?}"), &out, expected);
        assert!(line.ends_with("(see --help)"), "{args:?}: {line}");
    }
}

#[test]
fn out_is_shown_as_required_in_help() {
    for cmd in ["run", "sweep", "merge"] {
        let out = passim(&[cmd, "--help"]);
        assert_eq!(out.status.code(), Some(0), "{cmd} --help");
        let help = String::from_utf8_lossy(&out.stdout);
        let usage = help.lines().find(|l| l.starts_with("Usage:")).unwrap_or_default();
        assert!(
            usage.contains(" --out <DIR>") && !usage.contains("[--out"),
            "{cmd}: --out is not required in the usage line: {usage}"
        );
    }
    let out = passim(&["paper", "--help"]);
    let help = String::from_utf8_lossy(&out.stdout);
    assert!(help.contains("Usage: passim paper --out <DIR>"), "{help}");
    assert!(help.contains("passim paper --print-scenario"), "{help}");
    assert!(help.contains("required unless --print-scenario"), "{help}");
    for cmd in ["run", "paper"] {
        let out = passim(&[cmd, "--help"]);
        let help = String::from_utf8_lossy(&out.stdout);
        assert!(
            help.contains("Exit codes: 0") && help.contains("3 at least one run diverged"),
            "{cmd}: {help}"
        );
    }
    let help = String::from_utf8_lossy(&passim(&["sweep", "--help"]).stdout).into_owned();
    assert!(help.contains("diverged samples are data"), "{help}");
}

#[test]
fn argument_parser_errors_are_one_line() {
    let tmp = TempDir::new("bad-input", "clap-one-line");
    let o = tmp.path().join("out");
    let out = passim(&["paper", "--out", o.to_str().unwrap(), "--threads", "abc"]);
    assert_usage_error("--threads abc", &out, &["--threads", "abc"]);
    let out = passim(&["dynamics", "--q=0,0,0,0,0", "--v=0,0,0,0", "--bogus"]);
    assert_usage_error("--bogus", &out, &["--bogus"]);
}

#[test]
fn unwritable_output_directories_are_refused() {
    let tmp = TempDir::new("bad-input", "unwritable");
    let file = tmp.path().join("a-file");
    fs::write(&file, b"not a directory").unwrap();
    let under_file = file.join("out");
    let mut cases: Vec<(PathBuf, &str)> =
        vec![(under_file.clone(), "cannot create"), (file.clone(), "not a directory")];
    if cfg!(target_os = "linux") {
        cases.push((PathBuf::from("/proc/passim-cannot-write-here"), "cannot create"));
    }
    for (dir, why) in &cases {
        let d = dir.to_str().unwrap();
        let out = passim(&["paper", "--out", d, "--no-plots"]);
        assert_usage_error(d, &out, &["--out", d, why]);
    }
    assert_eq!(
        fs::read(&file).unwrap(),
        b"not a directory",
        "the regular file was modified"
    );
    assert!(!under_file.exists());
}

#[test]
fn an_existing_non_empty_output_directory_is_refused_and_left_alone() {
    let tmp = TempDir::new("bad-input", "existing");
    let dir = tmp.path().join("results");
    fs::create_dir_all(&dir).unwrap();
    fs::write(dir.join("summary.json"), b"{\"mine\": true}\n").unwrap();
    fs::write(dir.join("notes.txt"), b"keep me\n").unwrap();
    let before = snapshot(&dir);
    let d = dir.to_str().unwrap();
    let out = passim(&["paper", "--out", d, "--no-plots"]);
    assert_usage_error("existing dir", &out, &["--out", d, "not empty", "--force"]);
    let scenario = paper_toml();
    let out = passim(&["run", scenario.to_str().unwrap(), "--out", d]);
    assert_usage_error("existing dir (run)", &out, &["--out", d, "--force"]);
    assert_eq!(snapshot(&dir), before, "the existing directory was modified");
}

#[test]
fn dynamics_refuses_bad_arguments() {
    let good_q = "--q=0,0,5,0.3,0.2";
    let good_v = "--v=1,-0.5,0.2,0.1";
    let cases: &[(&[&str], &[&str])] = &[
        (&["--q=1,2", good_v], &["--q", "expected 5", "(x,y,θ,θ1,θ2)", "got 2"]),
        (&["--q=1,2,3,4,5,6", good_v], &["--q", "expected 5", "got 6"]),
        (&["--q=", good_v], &["--q", "expected 5"]),
        (&[good_q, "--v=1,2,3"], &["--v", "expected 4", "(ωr,ωl,ω1,ω2)", "got 3"]),
        (&[good_q, good_v, "--tau=1,2,3,4,5"], &["--tau", "expected 4", "got 5"]),
        (
            &["--q=0,0,x,0,0", good_v],
            &["--q: entry 3 of 5 (θ) = \"x\" is not a number"],
        ),
        (&["--q=0,0,0x1,0,0", good_v], &["--q: entry 3 of 5 (θ)", "not a number"]),
        (
            &[good_q, "--v=1,,0,0"],
            &["--v: entry 2 of 4 (ωl) = \"\"", "not a number"],
        ),
        (
            &["--q=0,0,0,0,NaN", good_v],
            &["--q: entry 5 of 5 (θ2)", "NaN", "finite"],
        ),
        (&["--q=0,0,0,0,nan", good_v], &["--q: entry 5 of 5 (θ2)", "finite"]),
        (&[good_q, "--v=inf,0,0,0"], &["--v: entry 1 of 4 (ωr)", "inf", "finite"]),
        (&[good_q, "--v=0,-infinity,0,0"], &["--v: entry 2 of 4 (ωl)", "finite"]),
        (
            &[good_q, good_v, "--tau=1e400,0,0,0"],
            &["--tau: entry 1 of 4 (τr)", "1e400", "finite"],
        ),
        (
            &[good_q, good_v, "--param", "m_p=-1"],
            &["--param m_p", "-1", "a finite number > 0"],
        ),
        (
            &[good_q, good_v, "--param", "m_1=0"],
            &["--param m_1", "a finite number > 0"],
        ),
        (
            &[good_q, good_v, "--param", "I_2=-0.1"],
            &["--param I_2", "a finite number >= 0"],
        ),
        (
            &[good_q, good_v, "--param", "l1=0"],
            &["--param l1", "a finite number > 0"],
        ),
        (&[good_q, good_v, "--param", "g=nan"], &["--param g", "finite"]),
        (&[good_q, good_v, "--param", "r=inf"], &["--param r", "finite"]),
        (
            &[good_q, good_v, "--param", "foo=1"],
            &["--param foo", "unknown parameter", "m_p"],
        ),
        (&[good_q, good_v, "--param", "m_p"], &["--param", "NAME=VALUE"]),
        (
            &[good_q, good_v, "--param", "m_p=heavy"],
            &["--param m_p", "not a number"],
        ),
        (
            &[good_q, good_v, "--model", "flat"],
            &["--model", "unknown model `flat`", "paper, rigid"],
        ),
        (&[good_q, good_v, "--model", ""], &["--model", "unknown model"]),
        // finite inputs whose results are singular or overflow
        (&[good_q, good_v, "--param", "m_p=1e300"], &["--param", "D", "singular"]),
        (
            &[good_q, "--v=1e300,1e300,1e300,1e300"],
            &["--v", "not finite", "finite number"],
        ),
    ];
    for (args, expected) in cases {
        let mut all = vec!["dynamics"];
        all.extend_from_slice(args);
        let out = passim(&all);
        assert_usage_error(&format!("{all:?}"), &out, expected);
    }
}

#[test]
fn kinematics_refuses_bad_arguments() {
    let tiago = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/tiago/tiago.urdf");
    let tiago = tiago.to_str().unwrap();
    let (q15, v12) = (
        format!("--q={}", ["0"; 15].join(",")),
        format!("--v={}", ["0"; 12].join(",")),
    );
    let (good_q, good_v) = ("--q=0,0,5,0.3,0.2", "--v=1,-0.5,0.2,0.1");
    let cases: &[(&[&str], &[&str])] = &[
        (
            &[good_q, good_v, "--frame", "hand"],
            &["--frame", "unknown frame `hand`", "base, link1, link2, end_effector"],
        ),
        (
            &["--urdf", tiago, &q15, &v12, "--frame", "hand"],
            &["--frame", "unknown frame `hand`", "base_footprint", "in all)"],
        ),
        (
            &["--urdf", tiago, &q15, &v12],
            &["--frame", "unknown frame `end_effector`"],
        ),
        (&["--q=1,2", good_v], &["--q", "expected 5", "(x,y,θ,θ1,θ2)", "got 2"]),
        (&[good_q, "--v=1,2,3"], &["--v", "expected 4", "(ωr,ωl,ω1,ω2)", "got 3"]),
        (
            &["--urdf", tiago, "--q=0,0,0", &v12, "--frame", "arm_tool_link"],
            &["--q", "expected 15", "wheel_right_joint", "got 3"],
        ),
        (
            &["--urdf", tiago, &q15, "--v=0,0", "--frame", "arm_tool_link"],
            &["--v", "expected 12", "arm_7_joint", "got 2"],
        ),
        (
            &["--q=0,0,0,0,NaN", good_v],
            &["--q: entry 5 of 5 (θ2)", "NaN", "finite"],
        ),
        (&[good_q, "--v=inf,0,0,0"], &["--v: entry 1 of 4 (ωr)", "inf", "finite"]),
        (&[good_q, "--v=1,,0,0"], &["--v: entry 2 of 4 (ωl)", "not a number"]),
        (
            &[good_q, good_v, "--model", "flat"],
            &["--model", "unknown model `flat`"],
        ),
        (
            &[good_q, good_v, "--param", "l1=0"],
            &["--param l1", "a finite number > 0"],
        ),
        (
            &["--urdf", tiago, &q15, &v12, "--wheels", "wheel_right_joint"],
            &["--wheels", "RIGHT,LEFT"],
        ),
        (
            &["--urdf", "/nonexistent.urdf", &q15, &v12],
            &["--urdf", "/nonexistent.urdf"],
        ),
        // finite inputs whose results overflow
        (
            &["--q=0,0,1e300,0,0", "--v=1e300,-1e300,1e300,1e300"],
            &["--q, --v", "not finite"],
        ),
    ];
    for (args, expected) in cases {
        let mut all = vec!["kinematics"];
        all.extend_from_slice(args);
        let out = passim(&all);
        assert_usage_error(&format!("{all:?}"), &out, expected);
    }
}

fn matrix(v: &Value, key: &str, rows: usize, cols: usize) -> Vec<Vec<f64>> {
    let m = v[key].as_array().unwrap_or_else(|| panic!("{key} is not an array"));
    assert_eq!(m.len(), rows, "{key}: rows");
    m.iter()
        .map(|r| {
            let r = r.as_array().unwrap_or_else(|| panic!("{key}: a row is not an array"));
            assert_eq!(r.len(), cols, "{key}: columns");
            r.iter()
                .map(|x| x.as_f64().unwrap_or_else(|| panic!("{key}: {x} is not a number")))
                .collect()
        })
        .collect()
}

fn vector(v: &Value, key: &str, n: usize) -> Vec<f64> {
    let a = v[key].as_array().unwrap_or_else(|| panic!("{key} is not an array"));
    assert_eq!(a.len(), n, "{key}: length");
    a.iter()
        .map(|x| x.as_f64().unwrap_or_else(|| panic!("{key}: {x} is not a number")))
        .collect()
}

#[test]
fn dynamics_prints_every_matrix_with_its_shape() {
    for (model, extra) in [("paper", None), ("rigid", Some("I_2a=0.01"))] {
        let mut args = vec![
            "dynamics",
            "--model",
            model,
            "--q=0.1,-0.2,5,0.3,0.2",
            "--v=1,-0.5,0.2,0.1",
            "--tau=0.5,-0.5,1,2",
            "--param",
            "m_p=10",
        ];
        if let Some(p) = extra {
            args.extend(["--param", p]);
        }
        let out = passim(&args);
        assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
        let v: Value = serde_json::from_slice(&out.stdout).expect("JSON on stdout");
        let obj = v.as_object().expect("an object");
        for key in ["M", "C", "G", "S", "D", "F", "N", "vdot"] {
            assert!(obj.contains_key(key), "{model}: no key {key}");
        }
        assert_eq!(v["model"], model);
        let m = matrix(&v, "M", 5, 5);
        matrix(&v, "C", 5, 5);
        vector(&v, "G", 5);
        let s = matrix(&v, "S", 5, 4);
        let d = matrix(&v, "D", 4, 4);
        let f = matrix(&v, "F", 4, 4);
        let n = vector(&v, "N", 4);
        let vdot = vector(&v, "vdot", 4);
        // D is symmetric and equals SᵀMS; D v̇ + F v + N = τ.
        let vel = [1.0, -0.5, 0.2, 0.1];
        let tau = [0.5, -0.5, 1.0, 2.0];
        for i in 0..4 {
            for j in 0..4 {
                assert!(
                    (d[i][j] - d[j][i]).abs() <= 1e-12 * (1.0 + d[i][j].abs()),
                    "{model}: D not symmetric"
                );
                let stms: f64 = (0..5)
                    .flat_map(|a| (0..5).map(move |b| (a, b)))
                    .map(|(a, b)| s[a][i] * m[a][b] * s[b][j])
                    .sum();
                assert!(
                    (stms - d[i][j]).abs() <= 1e-9 * (1.0 + d[i][j].abs()),
                    "{model}: D != SᵀMS"
                );
            }
            let lhs: f64 = (0..4).map(|j| d[i][j] * vdot[j] + f[i][j] * vel[j]).sum::<f64>() + n[i];
            assert!(
                (lhs - tau[i]).abs() <= 1e-9 * (1.0 + tau[i].abs()),
                "{model}: D v̇ + F v + N != τ"
            );
        }
    }
}

#[test]
fn dynamics_defaults_to_zero_torque_and_the_paper_model() {
    let out = passim(&["dynamics", "--q=0,0,0,0.1,0.2", "--v=0,0,0,0"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["model"], "paper");
    // At rest with τ = 0 the only force is gravity: D v̇ = −N.
    let d = matrix(&v, "D", 4, 4);
    let n = vector(&v, "N", 4);
    let vdot = vector(&v, "vdot", 4);
    for i in 0..4 {
        let dv: f64 = (0..4).map(|j| d[i][j] * vdot[j]).sum();
        assert!((dv + n[i]).abs() < 1e-9, "row {i}: {dv} vs {}", -n[i]);
    }
}

#[test]
fn print_scenario_needs_no_output_directory() {
    let out = passim(&["paper", "--print-scenario"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(text, fs::read_to_string(paper_toml()).unwrap());
}

#[test]
fn print_scenario_help_points_to_the_format_reference() {
    let out = passim(&["paper", "--help"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    let line = text
        .lines()
        // The option's own line, not the usage line that names it too.
        .find(|l| l.trim_start().starts_with("--print-scenario"))
        .unwrap_or_else(|| panic!("no --print-scenario in:\n{text}"));
    assert!(line.contains("docs/scenario.md"), "{line}");
    assert!(
        std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/scenario.md")).is_file(),
        "docs/scenario.md is missing"
    );
}

fn urdf_corpus_dir() -> PathBuf {
    corpus_dir().join("urdf")
}

/// The URDF corpus (`tests/bad-inputs/urdf/`): each file with the words its error must
/// contain (besides its name), as `passim dynamics --urdf` and a URDF scenario's
/// `passim run` print it, and whether `passim check` must refuse it as unreadable (exit 2)
/// rather than list it as findings (exit 1).
const URDFS: &[(&str, &[&str], bool)] = &[
    (
        "xacro-macro.urdf.xacro",
        &[
            "line 10",
            "<xacro:macro>",
            "`arm_link`",
            "xacro robot.urdf.xacro > robot.urdf",
        ],
        true,
    ),
    (
        "xacro-substitution.urdf",
        &["line 41", "${wheel_radius}", "<origin>", "is xacro, not URDF"],
        true,
    ),
    ("truncated.urdf", &["not a complete XML document", "truncated"], true),
    (
        "massless-arm.urdf",
        &["joint `theta2` moves link `link2`", "0 kg", "singular"],
        false,
    ),
    ("wheels-below.urdf", &["--wheel-radius", "model.wheel_radius"], false),
];

#[test]
fn the_urdf_table_lists_every_urdf_corpus_file() {
    let mut files: Vec<String> = fs::read_dir(urdf_corpus_dir())
        .expect("tests/bad-inputs/urdf")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    let mut listed: Vec<String> = URDFS.iter().map(|(f, ..)| f.to_string()).collect();
    listed.sort();
    assert_eq!(files, listed, "tests/bad-inputs/urdf and URDFS differ");
}

#[test]
fn every_bad_urdf_is_refused_by_dynamics_run_and_check() {
    let tmp = TempDir::new("bad-input", "urdf");
    let tiago = fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/tiago.toml")).unwrap();
    let robot_line = "urdf = \"../robots/tiago/tiago.urdf\"";
    assert!(tiago.contains(robot_line));
    for (file, expected, unreadable) in URDFS {
        let path = urdf_corpus_dir().join(file);
        let path = path.to_str().unwrap();
        let mut all = vec![*file];
        all.extend_from_slice(expected);
        // The URDF is read before --q and --v are: their lengths do not matter.
        let out = passim(&["dynamics", "--urdf", path, "--q=0,0,0", "--v=0"]);
        assert_usage_error(&format!("dynamics {file}"), &out, &all);
        // A URDF scenario on it: refused before anything is written.
        let scenario = tmp.path().join(format!("{file}.toml"));
        fs::write(&scenario, tiago.replace(robot_line, &format!("urdf = {path:?}"))).unwrap();
        let out_dir = tmp.path().join(format!("{file}.out"));
        let out = passim(&["run", scenario.to_str().unwrap(), "--out", out_dir.to_str().unwrap()]);
        assert_usage_error(&format!("run {file}"), &out, &all);
        assert!(!out_dir.exists(), "{file}: output directory created");
        // `passim check`: unreadable files exit 2, the others list their errors (exit 1).
        let out = passim(&["check", path]);
        if *unreadable {
            assert_usage_error(&format!("check {file}"), &out, &all);
        } else {
            let stdout = String::from_utf8_lossy(&out.stdout);
            assert_eq!(out.status.code(), Some(1), "check {file}: {stdout}");
            assert!(out.stderr.is_empty(), "check {file}: stderr");
            for e in *expected {
                assert!(stdout.contains(e), "check {file}: {e:?} not in {stdout}");
            }
        }
    }
}

/// `scenarios/tiago-reach.toml` with one defect of its task-space parts: each gets one
/// `error:` line naming the key, exit code 2.
#[test]
fn bad_task_space_scenarios_are_refused() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let reach = fs::read_to_string(root.join("scenarios/tiago-reach.toml")).unwrap();
    let urdf = root.join("robots/tiago/tiago.urdf");
    let reach = reach.replace(
        "urdf = \"../robots/tiago/tiago.urdf\"",
        &format!("urdf = {:?}", urdf.to_str().unwrap()),
    );
    let without_task = {
        let start = reach.find("[task]").unwrap();
        let end = reach.find("# The payload").unwrap();
        format!("{}{}", &reach[..start], &reach[end..])
    };
    let cases: Vec<(&str, String, &[&str])> = vec![
        (
            "frame-unknown",
            reach.replace("frame = \"arm_tool_link\"", "frame = \"gripper_tip\""),
            &["`task.frame`", "gripper_tip", "unknown frame", "base_footprint"],
        ),
        (
            "damping-negative",
            reach.replacen("damping = 0.001", "damping = -0.001", 1),
            &["`run[0].controller.damping` = -0.001", "a finite number ≥ 0"],
        ),
        (
            "reach-height",
            reach.replace(
                "centre = [0.69313, -0.02549, 0.57568]",
                "centre = [0.69313, -0.02549, 5.0]",
            ),
            &[
                "`task.reference`",
                "a height of 5.15 m at t = 0 s",
                "the summed distances",
                "arm_tool_link",
                "never reach",
            ],
        ),
        (
            "lambda-negative",
            reach.replacen("lambda = 5.0", "lambda = -1.0", 1),
            &["`run[0].controller.lambda` = -1", "a finite number > 0"],
        ),
        (
            "kd1-zero",
            reach.replacen("arm_7_joint = 0.0016 } }", "arm_7_joint = 0.0 } }", 1),
            &["`run[0].controller.kd1.arm_7_joint` = 0", "a finite number > 0"],
        ),
        (
            "radius-zero",
            reach.replace("radius = 0.15", "radius = 0.0"),
            &["`task.reference`", "`radius` = 0", "positive"],
        ),
        (
            "normal-zero",
            reach.replace("normal = [0.0, 1.0, 0.0]", "normal = [0.0, 0.0, 0.0]"),
            &["`task.reference`", "`normal`", "nonzero"],
        ),
        (
            "reference-unknown-type",
            reach.replace("type = \"circle\"", "type = \"spiral\""),
            &["spiral", "circle"],
        ),
        ("task-missing", without_task, &["`task`", "missing", "task-pbc"]),
        // The kinematic baseline (run 4) and the orientation tasks.
        (
            "kinematic-kp-negative",
            reach.replacen("arm_7_joint = 0.04 }", "arm_7_joint = -0.04 }", 1),
            &["`run[4].controller.kp.arm_7_joint` = -0.04", "a finite number > 0"],
        ),
        (
            "kinematic-kd-zero",
            reach.replacen(
                "arm_7_joint = 0.0016 } }\n\n[[run]]\nname = \"task-kinematic-payload\"",
                "arm_7_joint = 0.0 } }\n\n[[run]]\nname = \"task-kinematic-payload\"",
                1,
            ),
            &["`run[4].controller.kd.arm_7_joint` = 0", "a finite number > 0"],
        ),
        (
            "kinematic-damping-negative",
            reach.replacen(
                "\"task-kinematic\", lambda = 5.0, damping = 0.001",
                "\"task-kinematic\", lambda = 5.0, damping = -0.001",
                1,
            ),
            &["`run[4].controller.damping` = -0.001", "a finite number ≥ 0"],
        ),
        (
            "kinematic-gravity-not-boolean",
            reach.replacen(
                "\"task-kinematic\", lambda = 5.0,",
                "\"task-kinematic\", gravity = 1.0, lambda = 5.0,",
                1,
            ),
            &["gravity", "bool"],
        ),
        (
            "lambda-orientation-negative",
            reach.replacen("lambda_orientation = 5.0", "lambda_orientation = -5.0", 1),
            &["`run[8].controller.lambda_orientation` = -5", "a finite number > 0"],
        ),
        (
            "orientation-missing",
            reach.replace("orientation = \"fixed\"\n", ""),
            &["`task.orientation`", "missing", "run[8].controller.lambda_orientation"],
        ),
        (
            "orientation-unknown-mode",
            reach.replace("orientation = \"fixed\"", "orientation = \"upright\""),
            &["unknown orientation mode \"upright\"", "\"fixed\"", "rpy", "rows"],
        ),
        (
            "orientation-unknown-key",
            reach.replace(
                "orientation = \"fixed\"",
                "orientation = { quaternion = [1.0, 0.0, 0.0, 0.0] }",
            ),
            &["quaternion", "rpy", "rows"],
        ),
        (
            "orientation-rpy-and-rows",
            reach.replace(
                "orientation = \"fixed\"",
                "orientation = { rpy = [0.0, 0.0, 0.0], rows = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]] }",
            ),
            &["exactly one of `rpy` and `rows`"],
        ),
        (
            "orientation-rows-not-rotation",
            reach.replace(
                "orientation = \"fixed\"",
                "orientation = { rows = [[1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 1.0]] }",
            ),
            &["`task.orientation.rows`", "a rotation", "determinant +1"],
        ),
        (
            "orientation-rpy-nan",
            reach.replace("orientation = \"fixed\"", "orientation = { rpy = [nan, 0.0, 0.0] }"),
            &["`task.orientation.rpy[0]` = NaN", "a finite angle"],
        ),
    ];
    let tmp = TempDir::new("bad-input", "task-space");
    for (name, text, expected) in cases {
        let scenario = tmp.path().join(format!("{name}.toml"));
        fs::write(&scenario, text).unwrap();
        let out_dir = tmp.path().join(name);
        let out = passim(&["run", scenario.to_str().unwrap(), "--out", out_dir.to_str().unwrap()]);
        assert_usage_error(name, &out, expected);
        assert!(!out_dir.exists(), "{name}: output directory created");
    }
}

/// `scenarios/tiago.toml` with a bad `[perturbation]` (the paper's time-varying plant
/// parameters on a URDF robot): one `error:` line naming the key, exit code 2.
#[test]
fn bad_urdf_perturbations_are_refused() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let urdf = root.join("robots/tiago/tiago.urdf");
    let tiago = fs::read_to_string(root.join("scenarios/tiago.toml")).unwrap().replace(
        "urdf = \"../robots/tiago/tiago.urdf\"",
        &format!("urdf = {:?}", urdf.to_str().unwrap()),
    );
    // The first run applies the perturbation.
    let applied = tiago.replacen(
        "name = \"pid-nominal\"",
        "name = \"pid-nominal\"\nperturbation = true",
        1,
    );
    assert_ne!(applied, tiago);
    let with = |section: &str| format!("{applied}\n{section}\n");
    let cases: Vec<(&str, String, &[&str])> = vec![
        (
            "body-unknown",
            with("[perturbation]\nbodies = { gripper = { m = [{ amplitude = 0.1, frequency = 1.0 }] } }"),
            &["`perturbation.bodies.gripper`", "arm_7_link"],
        ),
        (
            "parameter-unknown",
            with("[perturbation]\nbodies = { arm_7_link = { mass = [{ amplitude = 0.1, frequency = 1.0 }] } }"),
            &["`perturbation.bodies.arm_7_link.mass`", "mcx", "Izz"],
        ),
        (
            "start-off-step",
            with("[perturbation]\nstart = 1.0005\nbodies = { arm_7_link = { m = [{ amplitude = 0.1, frequency = 1.0 }] } }"),
            &["`perturbation.start` = 1.0005", "a multiple of the step"],
        ),
        ("empty", applied.clone(), &["`run.perturbation` = true", "at least one harmonic"]),
    ];
    let tmp = TempDir::new("bad-input", "urdf-perturbation");
    for (name, text, expected) in cases {
        let scenario = tmp.path().join(format!("{name}.toml"));
        fs::write(&scenario, text).unwrap();
        let out_dir = tmp.path().join(name);
        let out = passim(&["run", scenario.to_str().unwrap(), "--out", out_dir.to_str().unwrap()]);
        assert_usage_error(name, &out, expected);
        assert!(!out_dir.exists(), "{name}: output directory created");
    }
}

/// `[report]` with a claim set it does not complete, or with neither claim set, on both
/// robot kinds (`scenarios/paper.toml`, `scenarios/tiago.toml`): one `error:` line naming
/// the key and the keys the set needs, exit code 2.
#[test]
fn bad_report_sections_are_refused() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let urdf = root.join("robots/tiago/tiago.urdf");
    let paper = fs::read_to_string(root.join("scenarios/paper.toml")).unwrap();
    let tiago = fs::read_to_string(root.join("scenarios/tiago.toml")).unwrap().replace(
        "urdf = \"../robots/tiago/tiago.urdf\"",
        &format!("urdf = {:?}", urdf.to_str().unwrap()),
    );
    let report_of = |text: &str| text[text.find("[report]").unwrap()..].to_string();
    let without_report = |text: &str| text[..text.find("[report]").unwrap()].to_string();
    for text in [&paper, &tiago] {
        assert!(text.contains("[report]") && report_of(text).lines().count() > 5);
    }
    let paper_keys = "pid_nominal, apbc_nominal, pid_disturbed, apbc_disturbed, early_window, late_window, settle_tolerance, counteraction_min";
    let payload_keys = "apbc_nominal, apbc_payload, before_window, after_window, small_error";
    let cases: Vec<(&str, String, Vec<String>)> = vec![
        (
            "paper-claims-incomplete",
            paper.replace("counteraction_min = 0.5", ""),
            vec!["`report.counteraction_min`".into(), format!("the paper's claims need {paper_keys}")],
        ),
        (
            "paper-payload-claim-incomplete",
            paper.replace("[report]\n", "[report]\nsmall_error = 0.01\n"),
            vec!["`report.apbc_payload`".into(), format!("the parameter-change claim needs {payload_keys}")],
        ),
        (
            "paper-no-claim-set",
            format!("{}[report]\nsettle_tolerance = 0.01\n", without_report(&paper)),
            vec!["`report`".into(), "neither claim set".into(), paper_keys.into(), payload_keys.into()],
        ),
        (
            "tiago-payload-claim-incomplete",
            tiago.replace("after_window = \"20-30\"\n", ""),
            vec!["`report.after_window`".into(), format!("the parameter-change claim needs {payload_keys}")],
        ),
        (
            "tiago-paper-claims-incomplete",
            tiago.replace("[report]\n", "[report]\npid_nominal = \"pid-nominal\"\n"),
            vec!["`report.pid_disturbed`".into(), format!("the paper's claims need {paper_keys}")],
        ),
        (
            "tiago-unknown-window",
            tiago.replace("[report]\n", "[report]\npid_nominal = \"pid-nominal\"\npid_disturbed = \"pid-payload\"\napbc_disturbed = \"apbc-payload\"\nearly_window = \"5-10\"\nlate_window = \"late\"\ncounteraction_min = 0.5\n"),
            vec!["`report.late_window`".into(), "the name of a window of [metrics]: one of".into()],
        ),
    ];
    let tmp = TempDir::new("bad-input", "report");
    for (name, text, expected) in cases {
        let scenario = tmp.path().join(format!("{name}.toml"));
        fs::write(&scenario, text).unwrap();
        let out_dir = tmp.path().join(name);
        let out = passim(&["run", scenario.to_str().unwrap(), "--out", out_dir.to_str().unwrap()]);
        let expected: Vec<&str> = expected.iter().map(String::as_str).collect();
        assert_usage_error(name, &out, &expected);
        assert!(!out_dir.exists(), "{name}: output directory created");
    }
}
