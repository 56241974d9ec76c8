//! Helpers shared by the command-line tests.
// Each test binary uses a part of them.
#![allow(dead_code)]

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};

use passim::{Scenario, Window};

/// The `passim` binary under test.
pub const BIN: &str = env!("CARGO_BIN_EXE_passim");

/// A fresh directory under the system's temporary directory, removed when dropped.
/// Names carry the test file's `prefix`, the process id and a counter, so tests running
/// in parallel never share one.
pub struct TempDir(pub PathBuf);

impl TempDir {
    /// Creates `…/passim-<prefix>-<pid>-<n>-<tag>`.
    pub fn new(prefix: &str, tag: &str) -> Self {
        static COUNTER: AtomicUsize = AtomicUsize::new(0);
        let n = COUNTER.fetch_add(1, Ordering::SeqCst);
        let dir = std::env::temp_dir().join(format!("passim-{prefix}-{}-{n}-{tag}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).expect("temporary directory");
        Self(dir)
    }

    /// The directory.
    pub fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = fs::remove_dir_all(&self.0);
    }
}

/// The shipped paper scenario file.
pub fn paper_toml() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper.toml")
}

/// The paper's scenario over `horizon` s with the disturbance and the perturbation from
/// `switch_on` s, and the metric windows `0-<switch_on>` (open) and
/// `<switch_on>-<horizon>` (closed).
pub fn short_paper_scenario(horizon: f64, switch_on: f64) -> Scenario {
    let mut sc = Scenario::from_toml(&fs::read_to_string(paper_toml()).unwrap(), "paper.toml").unwrap();
    sc.simulation.horizon = horizon;
    sc.disturbance.start = switch_on;
    sc.perturbation.start = switch_on;
    sc.metrics.windows = vec![
        Window {
            name: format!("0-{switch_on}"),
            start: 0.0,
            end: switch_on,
            closed: false,
        },
        Window {
            name: format!("{switch_on}-{horizon}"),
            start: switch_on,
            end: horizon,
            closed: true,
        },
    ];
    sc
}

/// Every file of `dir` with its contents, sorted by name.
pub fn snapshot(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (
                e.file_name().to_string_lossy().into_owned(),
                fs::read(e.path()).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

/// The refusal of a bad `PASSIM_SIMD`: exit code 2, one line on stderr naming the variable
/// and its allowed values, and no output directory `out`.
pub fn assert_bad_simd_refused(output: &std::process::Output, out: &Path) {
    assert_eq!(output.status.code(), Some(2));
    let err = String::from_utf8_lossy(&output.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(
        err.contains("PASSIM_SIMD") && err.contains("scalar, 2, 4 or 8"),
        "{err}"
    );
    assert!(!out.exists());
}

/// Runs `passim args` in `dir`.
pub fn passim(dir: &Path, args: &[&str]) -> Output {
    Command::new(BIN).current_dir(dir).args(args).output().unwrap()
}

/// Runs `passim args` in `dir` and expects success (its stderr in the failure otherwise).
pub fn ok(dir: &Path, args: &[&str]) -> Output {
    let out = passim(dir, args);
    assert!(
        out.status.success(),
        "passim {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Runs `passim args` in `dir` and expects exit code 2 with a one-line error holding
/// every one of `needles`.
pub fn fails(dir: &Path, args: &[&str], needles: &[&str]) {
    let out = passim(dir, args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "passim {args:?}: {err}");
    for n in needles {
        assert!(err.contains(n), "passim {args:?}: expected {n:?} in:\n{err}");
    }
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
}

/// The bytes of file `p` (its name in the failure when it cannot be read).
pub fn read(p: PathBuf) -> Vec<u8> {
    fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}
