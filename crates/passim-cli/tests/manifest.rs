//! `--force` over an earlier output removes that output's files the new one does not
//! write (listed in its `manifest.json`), and never a file passim did not write.

use std::fs;
use std::path::Path;
use std::process::{Command, Output};

use passim::study::FigureKind;
use passim::Scenario;
use serde_json::Value;

mod common;
use common::{short_paper_scenario, TempDir, BIN};

fn passim(dir: &Path, args: &[&str]) -> Output {
    let out = Command::new(BIN).current_dir(dir).args(args).output().unwrap();
    assert!(
        out.status.success(),
        "passim {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn listed(dir: &Path) -> Vec<String> {
    let v: Value = serde_json::from_str(&fs::read_to_string(dir.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(v["written_by"], "passim");
    v["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap().to_string())
        .collect()
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// Two runs over 1 s; with `ct`, a third run `ct-disturbed` and its figure `errors-ct.png`.
fn scenario(ct: bool) -> String {
    let mut sc = short_paper_scenario(1.0, 0.5);
    sc.report = None;
    let errors = sc
        .figures
        .iter()
        .find(|f| f.kind == FigureKind::Errors)
        .unwrap()
        .clone();
    sc.figures.clear();
    sc.runs
        .retain(|r| r.name == "pid-disturbed" || r.name == "apbc-disturbed");
    if ct {
        let mut run = sc.runs[0].clone();
        run.name = "ct-disturbed".into();
        sc.runs.push(run);
        let mut fig = errors;
        fig.file = "errors-ct.png".into();
        fig.runs = vec!["ct-disturbed".into()];
        fig.time = None;
        sc.figures.push(fig);
    }
    let text = sc.to_toml();
    Scenario::from_toml(&text, "short.toml").expect("valid");
    text
}

#[test]
fn force_removes_stale_outputs_and_keeps_foreign_files() {
    let dir = TempDir::new("manifest", "run");
    fs::write(dir.path().join("with-ct.toml"), scenario(true)).unwrap();
    fs::write(dir.path().join("without-ct.toml"), scenario(false)).unwrap();
    let out = dir.path().join("out");
    passim(dir.path(), &["run", "with-ct.toml", "--out", "out"]);
    assert!(out.join("ct-disturbed.csv").is_file() && out.join("errors-ct.png").is_file());
    let first = listed(&out);
    assert!(first.contains(&"ct-disturbed.csv".to_string()) && first.contains(&"errors-ct.png".to_string()));
    // The user's own files, one of them named like an output.
    fs::write(out.join("notes.txt"), "mine").unwrap();
    fs::write(out.join("old-run.csv"), "t\n0\n").unwrap();

    let second = passim(dir.path(), &["run", "without-ct.toml", "--out", "out", "--force"]);
    let stderr = String::from_utf8_lossy(&second.stderr);
    assert!(
        !out.join("ct-disturbed.csv").exists(),
        "stale CSV kept: {:?}",
        names(&out)
    );
    assert!(
        !out.join("errors-ct.png").exists(),
        "stale figure kept: {:?}",
        names(&out)
    );
    assert_eq!(fs::read_to_string(out.join("notes.txt")).unwrap(), "mine");
    assert!(out.join("old-run.csv").is_file());
    assert!(
        stderr.contains("ct-disturbed.csv") && stderr.contains("errors-ct.png"),
        "{stderr}"
    );
    assert!(
        stderr.contains("did not write") && stderr.contains("notes.txt") && stderr.contains("old-run.csv"),
        "{stderr}"
    );
    // The manifest lists exactly what the second output wrote.
    let mut expected = listed(&out);
    expected.extend(["manifest.json", "notes.txt", "old-run.csv"].map(String::from));
    expected.sort();
    assert_eq!(names(&out), expected);
    assert!(!listed(&out).iter().any(|f| f.contains("ct")));
}

#[test]
fn a_manifest_never_deletes_outside_the_directory_or_foreign_files() {
    let dir = TempDir::new("manifest", "hostile");
    fs::write(dir.path().join("s.toml"), scenario(false)).unwrap();
    let out = dir.path().join("out");
    fs::create_dir_all(&out).unwrap();
    fs::write(dir.path().join("precious.txt"), "keep").unwrap();
    fs::write(out.join("mine.txt"), "keep").unwrap();
    fs::write(
        out.join("manifest.json"),
        r#"{"written_by": "passim", "files": ["../precious.txt", "/etc/hostname", "sub", ".hidden"]}"#,
    )
    .unwrap();
    fs::create_dir_all(out.join("sub")).unwrap();
    fs::write(out.join(".hidden"), "keep").unwrap();
    passim(dir.path(), &["run", "s.toml", "--out", "out", "--force", "--no-plots"]);
    assert!(dir.path().join("precious.txt").is_file());
    assert!(out.join("mine.txt").is_file() && out.join("sub").is_dir() && out.join(".hidden").is_file());
}

const SWEEP: &str = r#"
name = "small"
scenario = "short.toml"
runs = ["pid-disturbed", "apbc-disturbed"]
samples = 2
seed = 1
threshold = 0.05
success_window = "0.5-1"

[[vary]]
key = "plant.m_p"
distribution = "uniform"
min = 0.9
max = 1.1
"#;

#[test]
fn sweep_and_merge_force_remove_their_stale_figures() {
    let dir = TempDir::new("manifest", "sweep");
    fs::write(dir.path().join("short.toml"), scenario(false)).unwrap();
    fs::write(dir.path().join("small.toml"), SWEEP).unwrap();
    let out = dir.path().join("sw");
    passim(dir.path(), &["sweep", "small.toml", "--out", "sw"]);
    assert!(out.join("rms-distribution.png").is_file());
    fs::write(out.join("notes.txt"), "mine").unwrap();
    let again = passim(
        dir.path(),
        &["sweep", "small.toml", "--out", "sw", "--force", "--no-plots"],
    );
    assert!(!out.join("rms-distribution.png").exists() && !out.join("rms-vs-variables.png").exists());
    assert!(out.join("notes.txt").is_file());
    assert!(String::from_utf8_lossy(&again.stderr).contains("notes.txt"));

    // merge: a plotted merge, then an unplotted one over it.
    passim(
        dir.path(),
        &["sweep", "small.toml", "--out", "s1", "--shard", "1/2", "--no-plots"],
    );
    passim(
        dir.path(),
        &["sweep", "small.toml", "--out", "s2", "--shard", "2/2", "--no-plots"],
    );
    passim(dir.path(), &["merge", "s1", "s2", "--out", "m"]);
    assert!(dir.path().join("m/rms-vs-variables.png").is_file());
    passim(
        dir.path(),
        &["merge", "s1", "s2", "--out", "m", "--force", "--no-plots"],
    );
    assert!(!dir.path().join("m/rms-vs-variables.png").exists());
    assert!(listed(&dir.path().join("m")).contains(&"samples.csv".to_string()));
}

/// The README's quick-start study command can be run twice in a row.
#[test]
fn the_readme_quick_start_command_is_repeatable() {
    let readme = fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../README.md")).unwrap();
    let quick = readme.split("## Quick start").nth(1).unwrap();
    let line = quick
        .lines()
        .find(|l| l.starts_with("cargo run --release -- "))
        .expect("a `cargo run --release -- …` line in the quick start");
    let command = line.split('#').next().unwrap();
    let args: Vec<&str> = command["cargo run --release -- ".len()..].split_whitespace().collect();
    let dir = TempDir::new("manifest", "readme");
    passim(dir.path(), &args);
    let second = passim(dir.path(), &args);
    assert!(second.status.success());
    let out = args[args.iter().position(|a| *a == "--out").unwrap() + 1];
    assert!(listed(&dir.path().join(out)).contains(&"summary.json".to_string()));
}
