//! The interactive 3-D replay of passim's runs: one self-contained HTML page that opens
//! offline (three.js and every trajectory embedded), written by `passim view DIR` from a
//! study's output directory and by `Result.view(path)` / `Scenario.view(path)` in Python
//! from runs simulated there. `docs/view.md` describes the page.
//!
//! The page is built from an in-memory description of the runs: the scenario (which
//! robot, which reference, which payloads: a [`Model`]), each run's name, controller and
//! status (a [`Run`]), and the columns of its table the drawing needs (a [`Track`] of
//! [`Robot::columns`]). Reading an output directory is one way to obtain that
//! description (the CLI's); a run simulated in Python is another. The world pose of every
//! body at every frame is computed here (forward kinematics of the library), so the page
//! only places shapes.
//!
//! ```no_run
//! # fn main() -> Result<(), passim_view::ViewError> {
//! # let scenario: passim::Scenario = todo!();
//! # let (run, track): (passim_view::Run, passim_view::Track) = todo!();
//! let model = passim_view::Model::Paper(&scenario);
//! let robot = passim_view::Robot::new(&model, &[])?;
//! // `track` holds the time and the columns `robot.columns()` of the run's table.
//! let page = passim_view::page(&model, &robot, &[run], &[track], 60, "scenarios/paper.toml")?;
//! std::fs::write("view.html", page.html).unwrap();
//! # Ok(())
//! # }
//! ```

mod frames;
mod meshes;
mod page;
mod paper;
mod scene;
mod tree;

use std::path::{Path, PathBuf};

use passim::{Scenario, UrdfScenario};

pub use scene::{Body, Geometry, PayloadMark, Pose, Robot, Shape};

/// Allowed display rates (frames per second).
pub const FPS_RANGE: std::ops::RangeInclusive<u32> = 1..=120;

/// The page's file name in a study's directory by default.
pub const DEFAULT_NAME: &str = page::DEFAULT_NAME;

/// What can stop a page from being built.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ViewError {
    /// A display rate outside [`FPS_RANGE`].
    #[error("expected a whole number from 1 to 120, got {fps}")]
    Fps {
        /// The rate asked for.
        fps: i64,
    },
    /// A page file whose name does not end in `.html`.
    #[error("{}: expected a file name ending in .html", path.display())]
    PageName {
        /// The file asked for.
        path: PathBuf,
    },
    /// A page file that is a directory.
    #[error("{}: is a directory", path.display())]
    PageIsDirectory {
        /// The file asked for.
        path: PathBuf,
    },
    /// A page file that exists, when overwriting it was not asked for.
    #[error("{}: file exists", path.display())]
    PageExists {
        /// The file asked for.
        path: PathBuf,
    },
    /// The URDF file of a URDF robot cannot be read.
    #[error("{}: cannot read the URDF: {message}", path.display())]
    Urdf {
        /// The URDF file.
        path: PathBuf,
        /// Why.
        message: String,
    },
    /// A joint of the robot's kinematic tree that is none of its coordinates.
    #[error("joint `{joint}` is no coordinate of the robot")]
    Joint {
        /// The joint's name.
        joint: String,
    },
    /// No run has a row of data.
    #[error("no run has data rows")]
    NoRows,
    /// The runs span more frames than a page holds.
    #[error("the runs last {span} s: more than 10^7 frames at {interval} s each")]
    TooManyFrames {
        /// The runs' time span (s).
        span: f64,
        /// The frames' interval (s).
        interval: f64,
    },
    /// A run's track whose time and rows differ in number, or whose rows do not hold the
    /// columns of [`Robot::columns`].
    #[error("run `{run}`: {times} times and {rows} rows of {width} values each; expected one row of {expected} values per time")]
    TrackShape {
        /// The run's name.
        run: String,
        /// How many times the track has.
        times: usize,
        /// How many rows it has.
        rows: usize,
        /// How many values its first wrong row has.
        width: usize,
        /// How many values a row needs.
        expected: usize,
    },
    /// Runs and tracks that differ in number.
    #[error("{runs} runs and {tracks} tracks: expected one track per run")]
    RunsAndTracks {
        /// How many runs.
        runs: usize,
        /// How many tracks.
        tracks: usize,
    },
}

/// The scenario of the runs a page shows.
#[derive(Clone, Copy)]
pub enum Model<'a> {
    /// The paper's robot (`paper` or `rigid`).
    Paper(&'a Scenario),
    /// A URDF robot, drawn from its URDF file.
    Urdf {
        /// The scenario.
        scenario: &'a UrdfScenario,
        /// Its URDF file (its meshes' relative paths start from the file's folder).
        urdf: &'a Path,
    },
}

impl Model<'_> {
    /// The scenario's name.
    pub fn name(&self) -> &str {
        match self {
            Model::Paper(sc) => &sc.name,
            Model::Urdf { scenario, .. } => &scenario.file.name,
        }
    }

    /// The names of the scenario's runs, in its order.
    pub fn run_names(&self) -> Vec<String> {
        match self {
            Model::Paper(sc) => sc.runs.iter().map(|r| r.name.clone()).collect(),
            Model::Urdf { scenario, .. } => scenario.file.runs.iter().map(|r| r.name.clone()).collect(),
        }
    }
}

/// One run to show.
#[derive(Clone, Debug, PartialEq)]
pub struct Run {
    /// Its name.
    pub name: String,
    /// The controller's type (`pid`, `pbc`, `apbc`, `computed-torque`), or `unknown`.
    pub controller: String,
    /// `completed`, `diverged`, or `unknown`.
    pub status: String,
    /// When it diverged (s), and why.
    pub diverged: Option<(f64, String)>,
    /// Whether the scenario's payloads apply to it.
    pub payload: bool,
}

impl Run {
    /// Run `name` of `model` with its controller and status; whether the payloads apply
    /// to it comes from the scenario (a URDF run's `payload = true`).
    pub fn new(model: &Model<'_>, name: &str, controller: &str, status: &str, diverged: Option<(f64, String)>) -> Self {
        let payload = match model {
            Model::Paper(_) => false,
            Model::Urdf { scenario, .. } => scenario.file.runs.iter().any(|r| r.name == name && r.payload),
        };
        Self {
            name: name.to_string(),
            controller: controller.to_string(),
            status: status.to_string(),
            diverged,
            payload,
        }
    }
}

/// The part of a run's table the page draws.
#[derive(Clone, Debug, PartialEq)]
pub struct Track {
    /// Time of each row (s), non-decreasing.
    pub t: Vec<f64>,
    /// Each row's values of the columns [`Robot::columns`], in their order.
    pub rows: Vec<Vec<f64>>,
}

/// A written page and what it holds.
#[derive(Clone, Debug)]
pub struct Page {
    /// The HTML text.
    pub html: String,
    /// How many frames it embeds.
    pub frames: usize,
    /// Seconds between two frames.
    pub interval: f64,
}

/// Refuses a display rate outside [`FPS_RANGE`].
pub fn check_fps(fps: i64) -> Result<(), ViewError> {
    if u32::try_from(fps).is_ok_and(|f| FPS_RANGE.contains(&f)) {
        Ok(())
    } else {
        Err(ViewError::Fps { fps })
    }
}

/// Refuses a page file `path` whose name does not end in `.html`, that is a directory, or
/// that exists without `force`.
pub fn check_page_file(path: &Path, force: bool) -> Result<(), ViewError> {
    let path_buf = || path.to_path_buf();
    if path.extension().and_then(|e| e.to_str()) != Some("html") {
        return Err(ViewError::PageName { path: path_buf() });
    }
    if path.is_dir() {
        return Err(ViewError::PageIsDirectory { path: path_buf() });
    }
    if path.exists() && !force {
        return Err(ViewError::PageExists { path: path_buf() });
    }
    Ok(())
}

/// The page of `runs` of `model`, drawn as `robot` (built from `model`), each run's table
/// in `tracks` (one per run, in order), at `fps` frames per second at most (never more
/// than the tables' rows); `origin` (the directory or the scenario file the runs come
/// from) is named in the title.
pub fn page(
    model: &Model<'_>,
    robot: &Robot,
    runs: &[Run],
    tracks: &[Track],
    fps: u32,
    origin: &str,
) -> Result<Page, ViewError> {
    check_fps(fps.into())?;
    if runs.len() != tracks.len() {
        return Err(ViewError::RunsAndTracks {
            runs: runs.len(),
            tracks: tracks.len(),
        });
    }
    let expected = robot.columns().len();
    for (run, track) in runs.iter().zip(tracks) {
        let wrong = track.rows.iter().find(|r| r.len() != expected);
        if track.t.len() != track.rows.len() || wrong.is_some() {
            return Err(ViewError::TrackShape {
                run: run.name.clone(),
                times: track.t.len(),
                rows: track.rows.len(),
                width: wrong.map_or(expected, Vec::len),
                expected,
            });
        }
    }
    let plan = frames::Plan::new(tracks, fps)?;
    let replay = scene::Replay::new(model, robot, runs, tracks, &plan, origin);
    Ok(Page {
        html: page::html(&replay),
        frames: plan.times.len(),
        interval: plan.interval,
    })
}

/// The colour of a controller (its `type`), the same in the page as in every figure of
/// the tool (tab10 colours; grey for any other).
pub fn controller_rgb(controller: &str) -> [u8; 3] {
    match controller {
        "pid" => [31, 119, 180],
        "pbc" => [44, 160, 44],
        "apbc" => [255, 127, 14],
        "computed-torque" => [148, 103, 189],
        "apbc-rbf" => [214, 39, 40],
        "rbf" => [140, 86, 75],
        _ => [127, 127, 127],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_rates_and_page_files_are_refused_with_their_values() {
        assert!(check_fps(1).is_ok() && check_fps(120).is_ok());
        for fps in [-1, 0, 121, 1 << 40] {
            assert_eq!(
                check_fps(fps).unwrap_err().to_string(),
                format!("expected a whole number from 1 to 120, got {fps}")
            );
        }
        let dir = std::env::temp_dir().join(format!("passim-view-check-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("d.html")).unwrap();
        std::fs::write(dir.join("p.html"), b"x").unwrap();
        let err = |p: &str, force| check_page_file(&dir.join(p), force).unwrap_err().to_string();
        let at = |p: &str| dir.join(p).display().to_string();
        assert_eq!(
            err("p.htm", true),
            format!("{}: expected a file name ending in .html", at("p.htm"))
        );
        assert_eq!(err("d.html", true), format!("{}: is a directory", at("d.html")));
        assert_eq!(err("p.html", false), format!("{}: file exists", at("p.html")));
        assert!(check_page_file(&dir.join("p.html"), true).is_ok());
        assert!(check_page_file(&dir.join("new.html"), false).is_ok());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_paper_page_needs_one_full_row_per_time() {
        let sc = Scenario::from_toml(include_str!("../../../scenarios/paper.toml"), "paper.toml").unwrap();
        let model = Model::Paper(&sc);
        let robot = Robot::new(&model, &[]).unwrap();
        let width = robot.columns().len();
        let run = Run::new(&model, "pid-nominal", "pid", "completed", None);
        assert!(!run.payload);
        let track = Track {
            t: vec![0.0, 0.5, 1.0],
            rows: vec![vec![0.0; width]; 3],
        };
        let page = page(
            &model,
            &robot,
            std::slice::from_ref(&run),
            std::slice::from_ref(&track),
            4,
            "here",
        )
        .unwrap();
        // Rows every 0.5 s are coarser than 4 frames/s: one frame per row.
        assert_eq!(page.frames, 3);
        approx::assert_relative_eq!(page.interval, 0.5, max_relative = 1e-12);
        assert!(page.html.contains("<title>passim view: paper (here)</title>"));
        let short = Track {
            t: track.t.clone(),
            rows: vec![vec![0.0; width - 1]; 3],
        };
        let err = super::page(&model, &robot, std::slice::from_ref(&run), &[short], 4, "here").unwrap_err();
        assert!(matches!(err, ViewError::TrackShape { width: w, expected: e, .. } if w == width - 1 && e == width));
        let err = super::page(&model, &robot, &[run], &[], 4, "here").unwrap_err();
        assert!(matches!(err, ViewError::RunsAndTracks { runs: 1, tracks: 0 }));
    }
}
