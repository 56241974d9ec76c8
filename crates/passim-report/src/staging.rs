//! The write pipeline of an output directory. Files are handed over as bytes (from any
//! thread: the worker that simulated a run formats its CSV and sends it) and written by one
//! background thread under temporary names while the simulations go on. Nothing is visible
//! under its final name until [`Pending::commit`]: it writes the last file (the manifest),
//! renames every file into place, the last one last, and syncs the directory once. Each file
//! is synced once, by the writer thread right after writing it. An error on any file, or a staging dropped without a commit, removes every
//! temporary it wrote: a failed output leaves none of its files, and the files of an earlier
//! output in the directory stay as they were.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::thread::JoinHandle;

use crate::{Context, Result};

use crate::output::tmp_path;

/// A file for the writer thread: its final path and its bytes (or the error that
/// prevented producing them).
type Job = (PathBuf, Result<Vec<u8>>);

/// A file written and synced under its temporary name.
#[derive(Debug)]
struct Staged {
    tmp: PathBuf,
    path: PathBuf,
}

/// What the writer thread hands back: every file it wrote, and the first error.
#[derive(Debug, Default)]
struct Written {
    staged: Vec<Staged>,
    error: Option<crate::OutputError>,
}

impl Written {
    /// Removes every temporary written so far (best effort: the error that led here is
    /// what the user needs to see).
    fn discard(&mut self) {
        for s in self.staged.drain(..) {
            let _ = fs::remove_file(&s.tmp);
        }
    }
}

/// Writes `bytes` to the temporary name of `path` and syncs it.
fn write_synced(path: &Path, bytes: &[u8]) -> Result<Staged> {
    let tmp = tmp_path(path);
    let mut f = fs::File::create(&tmp).with_context(|| format!("cannot create {}", tmp.display()))?;
    let written = f.write_all(bytes).and_then(|()| f.sync_all());
    if let Err(e) = written {
        drop(f);
        let _ = fs::remove_file(&tmp);
        return Err(e).with_context(|| format!("cannot write {}", tmp.display()));
    }
    Ok(Staged {
        tmp,
        path: path.to_path_buf(),
    })
}

/// The writer thread: writes and syncs each file as it arrives; after the first error it
/// only drains the channel.
fn writer(jobs: mpsc::Receiver<Job>) -> Written {
    let mut out = Written::default();
    for (path, bytes) in jobs {
        if out.error.is_some() {
            continue;
        }
        match bytes.and_then(|b| write_synced(&path, &b)) {
            Ok(s) => out.staged.push(s),
            Err(e) => out.error = Some(e),
        }
    }
    out
}

/// Hands files to a [`Staging`]'s writer thread; cheap to clone, usable from any thread.
#[derive(Clone, Debug)]
pub struct FileSender(mpsc::Sender<Job>);

impl FileSender {
    /// Queues `bytes` (or the error that prevented producing them) as the file `path`.
    pub fn send(&self, path: PathBuf, bytes: Result<Vec<u8>>) {
        // The writer thread lives until the staging is committed or dropped, which needs
        // every sender the staging gave out to be gone first: it cannot have hung up.
        self.0
            .send((path, bytes))
            .expect("the writer thread outlives every FileSender");
    }
}

/// Files being written in the background; [`written`](Self::written), then [`Pending::commit`].
#[derive(Debug)]
pub struct Staging {
    sender: Option<FileSender>,
    worker: Option<JoinHandle<Written>>,
}

impl Staging {
    /// Starts the writer thread.
    pub fn start() -> Result<Self> {
        let (tx, rx) = mpsc::channel();
        let worker = std::thread::Builder::new()
            .name("passim-writer".into())
            .spawn(move || writer(rx))
            .context("cannot start the writer thread")?;
        Ok(Self {
            sender: Some(FileSender(tx)),
            worker: Some(worker),
        })
    }

    /// A sender for other threads. Every clone must be dropped before [`written`](Self::written).
    pub fn sender(&self) -> FileSender {
        self.sender.clone().expect("sender lives until commit")
    }

    /// Queues `bytes` as the file `path`.
    pub fn send(&self, path: PathBuf, bytes: Vec<u8>) {
        self.sender().send(path, Ok(bytes));
    }

    /// Waits for the writer thread and takes what it wrote.
    fn join(&mut self) -> Written {
        self.sender = None;
        match self.worker.take().map(JoinHandle::join) {
            Some(Ok(written)) => written,
            Some(Err(panic)) => std::panic::resume_unwind(panic),
            None => Written::default(),
        }
    }

    /// Waits until every queued file is written and synced under its temporary name.
    /// Every [`FileSender`] must be gone. On an error, removes the temporaries and returns it.
    pub fn written(mut self) -> Result<Pending> {
        let mut written = self.join();
        if let Some(e) = written.error.take() {
            written.discard();
            return Err(e);
        }
        // A fixed order, whatever order the threads finished in.
        written.staged.sort_by(|a, b| a.path.cmp(&b.path));
        Ok(Pending { staged: written.staged })
    }
}

impl Drop for Staging {
    /// Without a commit (an error on the way): nothing of this output appears.
    fn drop(&mut self) {
        if self.worker.is_some() {
            self.join().discard();
        }
    }
}

/// Files written and synced under temporary names, waiting for [`commit`](Self::commit).
#[derive(Debug)]
pub struct Pending {
    staged: Vec<Staged>,
}

impl Pending {
    /// The final paths of the files, sorted.
    pub fn paths(&self) -> impl Iterator<Item = &Path> {
        self.staged.iter().map(|s| s.path.as_path())
    }

    /// Writes `last` (the manifest) too, renames every file to its final name, `last` after
    /// all others, and syncs the directory `dir` once. On an error, removes the temporaries
    /// still there and returns it.
    pub fn commit(mut self, dir: &Path, last: Option<(PathBuf, Vec<u8>)>) -> Result<()> {
        if let Some((path, bytes)) = last {
            let s = write_synced(&path, &bytes)?;
            self.staged.push(s);
        }
        let staged = std::mem::take(&mut self.staged);
        let mut staged = staged.into_iter();
        while let Some(s) = staged.next() {
            if let Err(e) = fs::rename(&s.tmp, &s.path) {
                let _ = fs::remove_file(&s.tmp);
                self.staged.extend(staged);
                return Err(e).with_context(|| format!("cannot rename {} to {}", s.tmp.display(), s.path.display()));
            }
        }
        // Make the renames durable (best effort: not every platform can sync a directory).
        if let Ok(d) = fs::File::open(dir) {
            let _ = d.sync_all();
        }
        Ok(())
    }
}

impl Drop for Pending {
    /// Without a commit, or after a failed one: the temporaries go.
    fn drop(&mut self) {
        for s in self.staged.drain(..) {
            let _ = fs::remove_file(&s.tmp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tempdir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("passim-staging-{}-{name}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).unwrap();
        d
    }

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn nothing_is_visible_before_the_commit_and_everything_after() {
        let d = tempdir("commit");
        let s = Staging::start().unwrap();
        let tx = s.sender();
        std::thread::scope(|scope| {
            for k in 0..4 {
                let tx = tx.clone();
                let d = &d;
                scope.spawn(move || tx.send(d.join(format!("f{k}")), Ok(vec![b'0' + k as u8; 1000])));
            }
        });
        drop(tx);
        s.send(d.join("g"), b"g".to_vec());
        let pending = s.written().unwrap();
        let paths: Vec<PathBuf> = pending.paths().map(Path::to_path_buf).collect();
        assert_eq!(paths, ["f0", "f1", "f2", "f3", "g"].map(|n| d.join(n)));
        assert_eq!(
            names(&d),
            ["f0.tmp", "f1.tmp", "f2.tmp", "f3.tmp", "g.tmp"],
            "nothing visible yet"
        );
        pending.commit(&d, Some((d.join("last"), b"m".to_vec()))).unwrap();
        assert_eq!(names(&d), ["f0", "f1", "f2", "f3", "g", "last"]);
        assert_eq!(fs::read(d.join("f2")).unwrap(), vec![b'2'; 1000]);
        assert_eq!(fs::read(d.join("last")).unwrap(), b"m");
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn an_error_or_a_drop_leaves_no_file() {
        let d = tempdir("error");
        let s = Staging::start().unwrap();
        s.send(d.join("a"), b"a".to_vec());
        s.sender().send(
            d.join("b"),
            Err(crate::OutputError::Failed("no bytes for b".to_string())),
        );
        s.send(d.join("c"), b"c".to_vec());
        let e = s.written().unwrap_err();
        assert_eq!(e.to_string(), "no bytes for b");
        assert!(names(&d).is_empty(), "{:?}", names(&d));

        let s = Staging::start().unwrap();
        s.send(d.join("a"), b"a".to_vec());
        drop(s);
        assert!(names(&d).is_empty(), "{:?}", names(&d));

        let s = Staging::start().unwrap();
        s.send(d.join("a"), b"a".to_vec());
        drop(s.written().unwrap());
        assert!(names(&d).is_empty(), "{:?}", names(&d));
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_file_that_cannot_be_written_fails_the_commit() {
        let d = tempdir("blocked");
        fs::create_dir(d.join("b.tmp")).unwrap();
        let s = Staging::start().unwrap();
        s.send(d.join("a"), b"a".to_vec());
        s.send(d.join("b"), b"b".to_vec());
        let e = s.written().unwrap_err();
        assert!(
            e.to_string().contains("cannot create") && e.to_string().contains("b.tmp"),
            "{e}"
        );
        assert_eq!(names(&d), ["b.tmp"]);
        fs::remove_dir_all(&d).unwrap();
    }
}
