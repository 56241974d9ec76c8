//! The manifest of an output directory: `manifest.json` lists the files passim wrote
//! there, so that `--force` over an earlier output can remove that output's files the
//! new one does not write — and only those. Files passim did not write are never
//! deleted; they are named on stderr. The files go through the write pipeline of
//! [`crate::staging`]: written in the background under temporary names, and renamed into
//! place together with the manifest, last, by [`OutputDir::finish`].

use std::collections::BTreeSet;
use std::fs;
use std::path::{Path, PathBuf};

use crate::Result;
use serde_json::{json, Value};

use crate::staging::{FileSender, Staging};

/// File name of the manifest inside an output directory.
pub const MANIFEST: &str = "manifest.json";

/// An output directory being written: what the previous output (if any) listed, what this
/// one has written so far, and the files still under temporary names.
#[derive(Debug)]
pub struct OutputDir {
    path: PathBuf,
    previous: BTreeSet<String>,
    written: BTreeSet<String>,
    /// Taken by [`finish`](Self::finish).
    staging: Option<Staging>,
}

/// Sends files of an [`OutputDir`] to its writer thread, from any thread.
#[derive(Clone, Debug)]
pub struct DirSender {
    dir: PathBuf,
    sender: FileSender,
}

impl DirSender {
    /// Queues file `name` (or the error that prevented producing it); it is listed in the
    /// manifest and appears with the others at [`OutputDir::finish`].
    pub fn send(&self, name: &str, bytes: Result<Vec<u8>>) {
        self.sender.send(self.dir.join(name), bytes);
    }
}

/// A name the manifest may list: a plain file name inside the directory, never a path,
/// a hidden file or the manifest itself.
fn is_plain_name(name: &str) -> bool {
    !name.is_empty()
        && !name.starts_with('.')
        && name != MANIFEST
        && !name.contains(['/', '\\'])
        && Path::new(name).file_name().is_some_and(|f| f == name)
}

/// The files listed by the manifest of `dir`; empty when there is none or it is not ours.
fn read_manifest(dir: &Path) -> BTreeSet<String> {
    let Ok(text) = fs::read_to_string(dir.join(MANIFEST)) else {
        return BTreeSet::new();
    };
    let Ok(value) = serde_json::from_str::<Value>(&text) else {
        return BTreeSet::new();
    };
    if value.get("written_by").and_then(Value::as_str) != Some("passim") {
        return BTreeSet::new();
    }
    value
        .get("files")
        .and_then(Value::as_array)
        .map(|files| {
            files
                .iter()
                .filter_map(Value::as_str)
                .filter(|n| is_plain_name(n))
                .map(String::from)
                .collect()
        })
        .unwrap_or_default()
}

impl OutputDir {
    /// Creates `dir` (refusing a non-empty one unless `force`, see [`crate::prepare_dir`])
    /// and reads the manifest an earlier output left there.
    pub fn prepare(dir: &Path, force: bool) -> Result<Self> {
        crate::prepare_dir(dir, force)?;
        Ok(Self {
            path: dir.to_path_buf(),
            previous: read_manifest(dir),
            written: BTreeSet::new(),
            staging: Some(Staging::start()?),
        })
    }

    /// The path of `name` inside the directory.
    pub fn join(&self, name: &str) -> PathBuf {
        self.path.join(name)
    }

    /// Queues file `name` for the writer thread and lists it. It appears under its name,
    /// complete, at [`finish`](Self::finish); an error writing it is reported there.
    pub fn write(&mut self, name: &str, bytes: &[u8]) -> Result<()> {
        self.staging().send(self.join(name), bytes.to_vec());
        self.record(name);
        Ok(())
    }

    /// A sender of files to this directory's writer thread, for workers: `send(name, bytes)`.
    /// Every clone must be gone before [`finish`](Self::finish).
    pub fn files(&self) -> DirSender {
        DirSender {
            dir: self.path.clone(),
            sender: self.staging().sender(),
        }
    }

    fn staging(&self) -> &Staging {
        self.staging.as_ref().expect("finish takes the staging, and self")
    }

    /// Lists `name`, a file written by other code (a figure).
    pub fn record(&mut self, name: &str) {
        self.written.insert(name.to_string());
    }

    /// Writes the manifest, makes every file of this output visible under its name (the
    /// manifest last, see [`crate::staging::Pending::commit`]), removes the files of the previous output
    /// that this one did not write, and names on stderr the files in the directory passim
    /// did not write.
    pub fn finish(mut self) -> Result<()> {
        let pending = self.staging.take().expect("finish runs once").written()?;
        // The files workers sent: until now only the writer thread knew them.
        for path in pending.paths() {
            if let Some(name) = path.file_name() {
                self.written.insert(name.to_string_lossy().into_owned());
            }
        }
        let files: Vec<&String> = self.written.iter().collect();
        let mut text = serde_json::to_string_pretty(&json!({
            "written_by": "passim",
            "version": env!("CARGO_PKG_VERSION"),
            "files": files,
        }))?;
        text.push('\n');
        pending.commit(&self.path, Some((self.join(MANIFEST), text.into_bytes())))?;
        let mut removed = Vec::new();
        for stale in self.previous.difference(&self.written) {
            let path = self.join(stale);
            // Only regular files (not links, not directories) that are still there.
            if fs::symlink_metadata(&path).is_ok_and(|m| m.is_file()) && fs::remove_file(&path).is_ok() {
                removed.push(stale.as_str());
            }
        }
        if !removed.is_empty() {
            eprintln!(
                "passim: removed {} file(s) of the previous output in {} that this one does not write: {}",
                removed.len(),
                self.path.display(),
                removed.join(", ")
            );
        }
        let foreign = self.foreign();
        if !foreign.is_empty() {
            eprintln!(
                "passim: {} also holds {} entr{} passim did not write (left as they are): {}",
                self.path.display(),
                foreign.len(),
                if foreign.len() == 1 { "y" } else { "ies" },
                foreign.join(", ")
            );
        }
        Ok(())
    }

    /// Entries of the directory that are neither in the manifest nor passim's own
    /// temporaries.
    fn foreign(&self) -> Vec<String> {
        let Ok(entries) = fs::read_dir(&self.path) else {
            return Vec::new();
        };
        let mut v: Vec<String> = entries
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n != MANIFEST && !self.written.contains(n))
            .collect();
        v.sort();
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_plain_names_are_listed() {
        for ok in ["a.csv", "summary.json", "fig 1.png"] {
            assert!(is_plain_name(ok), "{ok}");
        }
        for bad in ["", "../x", "/etc/passwd", "a/b", ".hidden", "..", ".", MANIFEST, "a\\b"] {
            assert!(!is_plain_name(bad), "{bad}");
        }
    }
}
