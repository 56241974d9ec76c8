//! Helpers shared by the command-line tests.
// Each test binary uses a part of them.
#![allow(dead_code)]

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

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
