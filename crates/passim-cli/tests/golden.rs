//! The golden outputs of `references/golden/`: the shipped studies' CSVs, samples tables and
//! the paper's figures stay byte for byte what `references/golden/make.sh` recorded (its
//! `SHA256SUMS`), and every number of their `summary.json` stays the same (a summary may
//! gain keys; TIAGo's numbers may differ by 1e-12 relative, the bound a deliberate change of
//! the URDF loop's operation order is checked against before the golden files are made
//! again). The commands are make.sh's.

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

mod common;
use common::{TempDir, BIN};

fn golden() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../references/golden")
}

fn scenarios() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios")
}

/// Runs `passim args…` in the golden directory (its sweep and scenario files name their
/// bases relative to it), with `simd` as `PASSIM_SIMD` when given.
fn passim(args: &[&str], simd: Option<&str>) {
    let mut cmd = Command::new(BIN);
    cmd.current_dir(golden()).args(args).env_remove("PASSIM_SIMD");
    if let Some(s) = simd {
        cmd.env("PASSIM_SIMD", s);
    }
    let out = cmd.output().expect("the passim binary runs");
    assert!(
        out.status.success(),
        "passim {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The SHA-256 of each file, by `sha256sum` (coreutils), as `path -> hash`.
fn hashes(dir: &Path, files: &[String]) -> BTreeMap<String, String> {
    let out = Command::new("sha256sum")
        .current_dir(dir)
        .args(files)
        .output()
        .expect("sha256sum runs");
    assert!(
        out.status.success(),
        "sha256sum: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    parse_sums(&String::from_utf8(out.stdout).unwrap())
}

fn parse_sums(text: &str) -> BTreeMap<String, String> {
    text.lines()
        .map(|l| {
            let (h, f) = l.split_once("  ").expect("`hash  file` lines");
            (f.to_string(), h.to_string())
        })
        .collect()
}

/// Every number, string and boolean of `want` at the same place in `got` (numbers within
/// `rel` relative); objects of `got` may have more keys. Differences as `path: …` lines.
fn compare(path: &str, want: &Value, got: &Value, rel: f64, diffs: &mut Vec<String>) {
    match (want, got) {
        (Value::Object(w), Value::Object(g)) => {
            for (k, wv) in w {
                match g.get(k) {
                    Some(gv) => compare(&format!("{path}.{k}"), wv, gv, rel, diffs),
                    None => diffs.push(format!("{path}.{k}: missing")),
                }
            }
        }
        (Value::Array(w), Value::Array(g)) if w.len() == g.len() => {
            for (i, (wv, gv)) in w.iter().zip(g).enumerate() {
                compare(&format!("{path}[{i}]"), wv, gv, rel, diffs);
            }
        }
        (Value::Number(w), Value::Number(g)) => {
            let (w, g) = (w.as_f64().unwrap(), g.as_f64().unwrap());
            let same = if rel == 0.0 {
                w.to_bits() == g.to_bits()
            } else {
                (w - g).abs() <= rel * w.abs().max(g.abs())
            };
            if !same {
                diffs.push(format!("{path}: {w:e} became {g:e}"));
            }
        }
        _ if want == got => {}
        _ => diffs.push(format!("{path}: {want} became {got}")),
    }
}

#[test]
fn the_shipped_studies_give_the_golden_outputs() {
    let tmp = TempDir::new("golden", "all");
    let out = |d: &str| tmp.path().join(d).display().to_string();
    let paper_rigid = scenarios().join("paper-rigid.toml").display().to_string();
    let drift = scenarios().join("drift.toml").display().to_string();
    passim(&["paper", "--out", &out("paper")], None);
    passim(&["run", &paper_rigid, "--out", &out("paper-rigid"), "--no-plots"], None);
    passim(&["run", &drift, "--out", &out("drift"), "--no-plots"], None);
    passim(
        &[
            "sweep",
            "robustness-96.toml",
            "--out",
            &out("robustness-96-scalar"),
            "--no-plots",
        ],
        Some("scalar"),
    );
    passim(
        &[
            "sweep",
            "robustness-96.toml",
            "--out",
            &out("robustness-96"),
            "--no-plots",
        ],
        None,
    );
    passim(
        &["run", "tiago-short.toml", "--out", &out("tiago-short"), "--no-plots"],
        None,
    );
    passim(
        &[
            "sweep",
            "tiago-sweep-short.toml",
            "--out",
            &out("tiago-sweep-short"),
            "--no-plots",
        ],
        None,
    );

    let want = parse_sums(&fs::read_to_string(golden().join("SHA256SUMS")).unwrap());
    assert!(want.len() > 30, "SHA256SUMS lists {} files", want.len());
    let files: Vec<String> = want.keys().cloned().collect();
    let got = hashes(tmp.path(), &files);
    let changed: Vec<&String> = files.iter().filter(|f| want[*f] != got[*f]).collect();
    assert!(
        changed.is_empty(),
        "outputs that are no longer the golden bytes: {changed:?}"
    );

    for (study, rel) in [
        ("paper", 0.0),
        ("paper-rigid", 0.0),
        ("drift", 0.0),
        ("robustness-96", 0.0),
        ("tiago-short", 1e-12),
        ("tiago-sweep-short", 1e-12),
    ] {
        let read = |p: PathBuf| -> Value { serde_json::from_str(&fs::read_to_string(p).unwrap()).unwrap() };
        let w = read(golden().join("summaries").join(format!("{study}.json")));
        let g = read(tmp.path().join(study).join("summary.json"));
        let mut diffs = Vec::new();
        compare(study, &w, &g, rel, &mut diffs);
        assert!(
            diffs.is_empty(),
            "summary.json of {study} changed:\n{}",
            diffs.join("\n")
        );
    }
}

#[test]
fn the_comparison_sees_a_changed_number_and_allows_a_new_key() {
    let w: Value = serde_json::json!({"a": {"rms": [1.0, 2.0]}, "s": "completed"});
    let mut diffs = Vec::new();
    compare(
        "x",
        &w,
        &serde_json::json!({"a": {"rms": [1.0, 2.0], "new": 3}, "s": "completed"}),
        0.0,
        &mut diffs,
    );
    assert!(diffs.is_empty(), "{diffs:?}");
    compare(
        "x",
        &w,
        &serde_json::json!({"a": {"rms": [1.0, 2.000000001]}, "s": "completed"}),
        0.0,
        &mut diffs,
    );
    assert_eq!(diffs, vec!["x.a.rms[1]: 2e0 became 2.000000001e0"]);
    diffs.clear();
    compare(
        "x",
        &w,
        &serde_json::json!({"a": {"rms": [1.0, 2.0 + 1e-15]}, "s": "diverged"}),
        1e-12,
        &mut diffs,
    );
    assert_eq!(diffs, vec!["x.s: \"completed\" became \"diverged\""]);
}
