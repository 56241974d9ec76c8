//! `passim sweep` writes the same bytes whatever the lane width of the batched kernel
//! (`PASSIM_SIMD`), with runs that diverge beside runs that complete; a bad
//! `PASSIM_SIMD` is one clear line and exit code 2.

use std::fs;
use std::path::Path;
use std::process::{Command, Output};

mod common;
use common::{assert_bad_simd_refused, short_paper_scenario, snapshot, TempDir, BIN};

/// Every run of a 1-s variant of the paper's scenario, 11 samples (so that 8 lanes leave
/// a partial batch), with divergence bounds low enough that some runs diverge.
const SWEEP: &str = r#"
name = "lanes"
scenario = "short.toml"
samples = 11
seed = 5
threshold = 0.05
success_window = "0.5-1"

[[vary]]
key = "plant.m_2"
distribution = "uniform"
min = 0.7
max = 1.3

[[vary]]
key = "disturbance.scale"
distribution = "uniform"
min = 0.0
max = 2.0

[[vary]]
key = "simulation.divergence_bound"
distribution = "uniform"
min = 3.0
max = 12.0
"#;

fn setup(name: &str) -> TempDir {
    let dir = TempDir::new("sweep-lanes", name);
    let mut sc = short_paper_scenario(1.0, 0.5);
    sc.figures.clear();
    sc.report = None;
    fs::write(dir.path().join("short.toml"), sc.to_toml()).unwrap();
    fs::write(dir.path().join("lanes.toml"), SWEEP).unwrap();
    dir
}

fn sweep(dir: &Path, simd: &str, out: &str) -> Output {
    Command::new(BIN)
        .current_dir(dir)
        .env("PASSIM_SIMD", simd)
        .args(["sweep", "lanes.toml", "--out", out, "--no-plots", "--threads", "2"])
        .output()
        .unwrap()
}

#[test]
fn every_lane_width_writes_the_same_bytes() {
    let dir = setup("widths");
    let scalar = sweep(dir.path(), "scalar", "scalar");
    assert!(scalar.status.success(), "{}", String::from_utf8_lossy(&scalar.stderr));
    let csv = fs::read_to_string(dir.path().join("scalar/samples.csv")).unwrap();
    let diverged = csv.lines().filter(|l| l.contains(",diverged,")).count();
    let completed = csv.lines().filter(|l| l.contains(",completed,")).count();
    assert!(
        diverged > 0 && completed > 0,
        "{diverged} diverged, {completed} completed:\n{csv}"
    );
    let want = snapshot(&dir.path().join("scalar"));
    for simd in ["2", "4", "8"] {
        let out = sweep(dir.path(), simd, simd);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let got = snapshot(&dir.path().join(simd));
        assert_eq!(got.len(), want.len());
        for ((name, a), (_, b)) in got.iter().zip(&want) {
            assert!(a == b, "PASSIM_SIMD={simd}: {name} differs");
        }
    }
    // The default (the CPU's widest kernel) too.
    let out = Command::new(BIN)
        .current_dir(dir.path())
        .env_remove("PASSIM_SIMD")
        .args([
            "sweep",
            "lanes.toml",
            "--out",
            "default",
            "--no-plots",
            "--threads",
            "1",
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    assert!(snapshot(&dir.path().join("default")) == want);
}

#[test]
fn a_bad_simd_setting_is_one_line_and_exit_code_2() {
    let dir = setup("bad");
    let out = sweep(dir.path(), "16", "out");
    assert_bad_simd_refused(&out, &dir.path().join("out"));
}
