//! `Result.view(path)` and `Scenario.view(path)`: the page of
//! `passim view`, built by [`passim_view`] from runs simulated in Python instead of an
//! output directory's CSVs (the same page for the same runs).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use passim::{Scenario, UrdfScenario};
use passim_view::{Run, Track, ViewError};
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;

use crate::arrays::Arg;
use crate::study::PyRunResult;

/// The scenario a result was simulated from: what the page draws it with.
#[derive(Clone)]
pub(crate) enum Origin {
    /// A scenario of the paper's models, read from `file`.
    Paper {
        /// The scenario.
        scenario: Arc<Scenario>,
        /// Its file, as given to `load_scenario`.
        file: String,
    },
    /// A URDF scenario read from `file`, its robot from `urdf`.
    Urdf {
        /// The scenario.
        scenario: Arc<UrdfScenario>,
        /// Its file, as given to `load_scenario`.
        file: String,
        /// Its URDF file.
        urdf: PathBuf,
    },
}

impl Origin {
    fn model(&self) -> passim_view::Model<'_> {
        match self {
            Origin::Paper { scenario, .. } => passim_view::Model::Paper(scenario),
            Origin::Urdf { scenario, urdf, .. } => passim_view::Model::Urdf { scenario, urdf },
        }
    }

    pub(crate) fn file(&self) -> &str {
        match self {
            Origin::Paper { file, .. } | Origin::Urdf { file, .. } => file,
        }
    }
}

/// The options of a page, as Python passed them.
pub(crate) struct Options {
    /// The page's file.
    pub path: PathBuf,
    /// Frames per second at most (checked: 1 to 120).
    pub fps: i64,
    /// Folders that hold the URDF's `package://` packages (or are one).
    pub mesh_paths: Vec<PathBuf>,
    /// Whether an existing file is overwritten.
    pub force: bool,
}

fn value_error(e: ViewError) -> PyErr {
    let text = match &e {
        ViewError::Fps { .. } => format!("`fps`: {e}"),
        ViewError::PageExists { .. } => format!("{e}; pass force=True to overwrite it"),
        _ => e.to_string(),
    };
    PyValueError::new_err(text)
}

/// Refuses a bad rate or page file before anything is simulated.
pub(crate) fn check(options: &Options) -> PyResult<()> {
    passim_view::check_fps(options.fps).map_err(value_error)?;
    passim_view::check_page_file(&options.path, options.force).map_err(value_error)
}

/// The indices of the runs named by `wanted` (every run of `all` when `None`), each once
/// in the order given; `index` finds a run (its error names the file and its runs).
pub(crate) fn selected(
    wanted: Option<Vec<String>>,
    all: &[String],
    index: impl Fn(&str) -> PyResult<usize>,
) -> PyResult<Vec<usize>> {
    let Some(wanted) = wanted else {
        return Ok((0..all.len()).collect());
    };
    if wanted.is_empty() {
        return Err(PyValueError::new_err(format!(
            "`runs` = []: expected at least one run of: {}",
            all.join(", ")
        )));
    }
    let mut out = Vec::new();
    for name in &wanted {
        let i = index(name)?;
        if !out.contains(&i) {
            out.push(i);
        }
    }
    Ok(out)
}

/// The columns `names` of a result's table (and its time), as a track.
fn track(py: Python<'_>, result: &PyRunResult, names: &[String]) -> PyResult<Track> {
    let data = result.data.bind(py);
    let column = |name: &str| -> PyResult<Vec<f64>> {
        let values = data
            .get_item(name)?
            .ok_or_else(|| PyValueError::new_err(format!("Result `{}`: `data` has no column `{name}`", result.name)))?;
        let array: Arg<'_> = values.extract().map_err(|_| {
            PyValueError::new_err(format!(
                "Result `{}`: `data[{name:?}]` is not a 1-D array of numbers",
                result.name
            ))
        })?;
        Ok(array.as_array().iter().copied().collect())
    };
    let t = column("t")?;
    let columns = names.iter().map(|n| column(n)).collect::<PyResult<Vec<_>>>()?;
    if let Some((k, c)) = columns.iter().enumerate().find(|(_, c)| c.len() != t.len()) {
        return Err(PyValueError::new_err(format!(
            "Result `{}`: `data[{:?}]` has {} entries and `data[\"t\"]` {}; expected as many",
            result.name,
            names[k],
            c.len(),
            t.len()
        )));
    }
    let rows = (0..t.len()).map(|i| columns.iter().map(|c| c[i]).collect()).collect();
    Ok(Track { t, rows })
}

/// Writes the page of `results` (all simulated from `origin`) to `options.path`.
pub(crate) fn write(py: Python<'_>, origin: &Origin, results: &[&PyRunResult], options: &Options) -> PyResult<()> {
    check(options)?;
    let model = origin.model();
    let robot = passim_view::Robot::new(&model, &options.mesh_paths).map_err(value_error)?;
    let names = robot.columns();
    let tracks = results
        .iter()
        .map(|r| track(py, r, &names))
        .collect::<PyResult<Vec<_>>>()?;
    let runs: Vec<Run> = results
        .iter()
        .map(|r| {
            let diverged = r.diverged_at.map(|t| (t, r.reason.clone().unwrap_or_default()));
            Run::new(&model, &r.name, &r.controller, &r.status, diverged)
        })
        .collect();
    // Checked above: 1 to 120.
    let fps = options.fps.clamp(1, 120) as u32;
    let page = py
        .detach(|| passim_view::page(&model, &robot, &runs, &tracks, fps, origin.file()))
        .map_err(value_error)?;
    write_file(&options.path, page.html.as_bytes())
}

/// Writes `bytes` to `path` through `path.tmp` and a rename, so that no truncated page is
/// left behind.
fn write_file(path: &Path, bytes: &[u8]) -> PyResult<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    std::fs::write(&tmp, bytes)
        .and_then(|()| std::fs::rename(&tmp, path))
        .map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            PyOSError::new_err(format!("{}: cannot write: {e}", path.display()))
        })
}
