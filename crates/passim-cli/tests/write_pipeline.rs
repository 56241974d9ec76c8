//! The write pipeline of `passim run` / `paper`: each run's CSV is formatted by the worker
//! that simulated it and written under a temporary name by a writer thread; every file
//! appears under its name together, the manifest last, only when all were written. Checks
//! that the output does not depend on the thread count, and that a write that fails leaves
//! none of the new output (and an earlier output in the directory as it was).

use std::collections::BTreeMap;
use std::fs;
use std::path::Path;
use std::process::{Command, Output};

use serde_json::Value;

mod common;
use common::{short_paper_scenario, TempDir, BIN};

/// The paper's six runs over `horizon` s, disturbed from half of it, without figures.
fn scenario(horizon: f64) -> String {
    let mut sc = short_paper_scenario(horizon, horizon / 2.0);
    sc.figures.clear();
    // Its settling report is about the 30-s study's windows.
    sc.report = None;
    sc.to_toml()
}

fn passim(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().unwrap()
}

/// Every entry of `dir`: files with their bytes, directories as `None`.
fn entries(dir: &Path) -> BTreeMap<String, Option<Vec<u8>>> {
    fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            let bytes = if e.file_type().unwrap().is_dir() {
                None
            } else {
                Some(fs::read(e.path()).unwrap())
            };
            (e.file_name().to_string_lossy().into_owned(), bytes)
        })
        .collect()
}

const RUNS: [&str; 6] = [
    "pid-nominal",
    "pbc-nominal",
    "apbc-nominal",
    "pid-disturbed",
    "pbc-disturbed",
    "apbc-disturbed",
];

#[test]
fn the_files_are_the_same_for_any_thread_count_and_the_manifest_lists_them() {
    let tmp = TempDir::new("write-pipeline", "threads");
    let file = tmp.path().join("short.toml");
    fs::write(&file, scenario(2.0)).unwrap();
    let mut outputs = Vec::new();
    for threads in ["1", "2", "3", "6"] {
        let out = tmp.path().join(format!("t{threads}"));
        let o = passim(&[
            "run",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--no-plots",
            "--threads",
            threads,
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
        outputs.push((threads, entries(&out)));
    }
    let (_, first) = &outputs[0];
    let mut expected: Vec<String> = RUNS.iter().map(|r| format!("{r}.csv")).collect();
    expected.extend(["manifest.json", "report.md", "scenario.toml", "summary.json"].map(String::from));
    expected.sort();
    assert_eq!(first.keys().cloned().collect::<Vec<_>>(), expected, "no temporary left");
    for (threads, other) in &outputs[1..] {
        assert!(first == other, "--threads 1 and --threads {threads} differ");
    }
    // Every CSV: the header and one row every 10 ms over 2 s, complete.
    for r in RUNS {
        let text = String::from_utf8(first[&format!("{r}.csv")].clone().unwrap()).unwrap();
        assert_eq!(text.lines().count(), 202, "{r}.csv");
        assert!(text.ends_with('\n'), "{r}.csv");
    }
    let manifest: Value = serde_json::from_slice(first["manifest.json"].as_ref().unwrap()).unwrap();
    let listed: Vec<&str> = manifest["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    let others: Vec<&str> = expected
        .iter()
        .map(String::as_str)
        .filter(|n| *n != "manifest.json")
        .collect();
    assert_eq!(listed, others, "the manifest lists every other file");
}

/// A directory where the temporary of the last run's CSV should go: creating it fails.
fn block(dir: &Path) {
    fs::create_dir_all(dir.join("apbc-disturbed.csv.tmp")).unwrap();
}

#[test]
fn a_write_that_fails_leaves_none_of_the_output() {
    let tmp = TempDir::new("write-pipeline", "fails");
    let out = tmp.path().join("out");
    block(&out);
    let o = passim(&["paper", "--out", out.to_str().unwrap(), "--no-plots", "--force"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    let last = err.trim_end().lines().last().unwrap();
    assert!(
        last.starts_with("error: cannot create ") && last.contains("apbc-disturbed.csv.tmp"),
        "{err}"
    );
    // Not the five CSVs written before, not scenario.toml, no temporary: only the obstacle.
    let left: Vec<String> = entries(&out).into_keys().collect();
    assert_eq!(left, ["apbc-disturbed.csv.tmp"], "{err}");
}

#[test]
fn a_write_that_fails_over_an_earlier_output_leaves_that_output_as_it_was() {
    let tmp = TempDir::new("write-pipeline", "over");
    let (one, two) = (tmp.path().join("one.toml"), tmp.path().join("two.toml"));
    fs::write(&one, scenario(1.0)).unwrap();
    fs::write(&two, scenario(2.0)).unwrap();
    let out = tmp.path().join("out");
    let d = out.to_str().unwrap();
    let first = passim(&["run", one.to_str().unwrap(), "--out", d, "--no-plots"]);
    assert_eq!(
        first.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    let before = entries(&out);

    block(&out);
    let second = passim(&["run", two.to_str().unwrap(), "--out", d, "--no-plots", "--force"]);
    assert_eq!(
        second.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&second.stderr)
    );
    let mut after = entries(&out);
    assert_eq!(after.remove("apbc-disturbed.csv.tmp"), Some(None));
    assert!(
        after == before,
        "the earlier output changed: {:?}",
        after.keys().collect::<Vec<_>>()
    );

    // Without the obstacle the same command replaces it.
    fs::remove_dir(out.join("apbc-disturbed.csv.tmp")).unwrap();
    let third = passim(&["run", two.to_str().unwrap(), "--out", d, "--no-plots", "--force"]);
    assert_eq!(
        third.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&third.stderr)
    );
    let csv = String::from_utf8(fs::read(out.join("pid-nominal.csv")).unwrap()).unwrap();
    assert_eq!(csv.lines().count(), 202, "the 2-s output");
}
