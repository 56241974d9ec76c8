//! An animated GIF of one run of a study (`passim animate DIR RUN`, Python's
//! `passim.animate`).
//!
//! The study's directory describes itself: `scenario.toml` gives the model, its geometry
//! and the reference, and `RUN.csv` the states. Each frame shows, left, the top view of
//! the base's path so far against the reference path, with the robot drawn at its pose
//! and, in light red, the robot at its reference; right, a fixed oblique 3-D view of the
//! same. The robot's geometry comes from the library ([`passim::model::Skeleton`]), so any model
//! that can draw itself can be animated: the paper's models and every URDF robot (whose
//! output directory holds its `robot.urdf` beside `scenario.toml`). `docs/animation.md`
//! describes the output.

mod draw;
mod encode;

use std::fs;
use std::path::{Path, PathBuf};

use passim::model::Skeleton;
use passim::sim::BaseReference;
use passim::{Controller, Scenario, UrdfScenario};

use crate::{output, usage, Result, SCENARIO_COPY};

/// Allowed frame rates (frames per second).
pub const FPS_RANGE: std::ops::RangeInclusive<u32> = 1..=50;

/// At most this many frames: a longer run is played faster, by the smallest whole factor
/// that fits, and the time label says so.
pub const MAX_FRAMES: usize = 1000;

/// The fastest playback (times real time) used to fit a long run into [`MAX_FRAMES`].
pub const MAX_SPEED: u32 = 1_000_000;

/// How long the last frame stays up before the animation loops (hundredths of a second).
const FINAL_HOLD_CS: u16 = 150;

/// How [`write_animation`] animates a run.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct AnimateOptions {
    /// Output file, ending in .gif (`None`: `DIR/RUN.gif`).
    pub out: Option<PathBuf>,
    /// Frames per second, in [`FPS_RANGE`]; frames are sampled at the GIF's frame interval
    /// of round(100/N) hundredths of a second, so the animation plays in real time.
    pub fps: u32,
    /// Overwrite an existing output file.
    pub force: bool,
    /// The study's scenario file, for a directory without `scenario.toml` (`None`:
    /// `DIR/scenario.toml`).
    pub scenario: Option<PathBuf>,
}

impl Default for AnimateOptions {
    fn default() -> Self {
        Self {
            out: None,
            fps: 10,
            force: false,
            scenario: None,
        }
    }
}

/// What [`write_animation`] wrote.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Animation {
    /// The GIF file.
    pub path: PathBuf,
    /// Its frames.
    pub frames: usize,
    /// Its size in pixels.
    pub size: (u32, u32),
    /// The time each frame shows (ms).
    pub frame_ms: u32,
    /// Playback speed (1 = real time).
    pub speed: u32,
    /// The file's size in bytes.
    pub bytes: usize,
}

/// The states of a run, read from its CSV.
#[derive(Clone, Debug, PartialEq)]
pub struct Track {
    /// Time of each row (s), non-decreasing.
    pub t: Vec<f64>,
    /// The robot's configuration at each row, in the model's
    /// [`Skeleton::configuration_names`] order.
    pub q: Vec<Vec<f64>>,
    /// The joint references at each row (the [`Subject::reference_columns`]: the paper's
    /// `[θ1_d, θ2_d]`, a URDF robot's `η_d`).
    pub arm_reference: Vec<Vec<f64>>,
}

/// What an animation draws of a study, from the paper's scenario or a URDF scenario: the
/// robot's [`Skeleton`], its base reference, and the run CSV's reference columns.
pub struct Subject {
    /// The robot.
    pub skeleton: Box<dyn Skeleton>,
    /// The base's reference path, …
    pub base: BaseReference,
    /// … from this initial position `(x, y)`.
    pub start: (f64, f64),
    /// The CSV columns of the joint references, in the order that follows `x, y, θ` in
    /// [`Skeleton::configuration_names`].
    pub reference_columns: Vec<String>,
    /// The runs: name and controller.
    pub runs: Vec<(String, &'static str)>,
    /// The model, as the frame's header names it (`model paper`, `scenario tiago`).
    pub model: String,
    /// The horizon and the output interval (s): a run that ends earlier stopped early.
    pub horizon: (f64, f64),
}

impl Subject {
    /// The paper's scenario.
    pub fn paper(sc: &Scenario) -> Self {
        Self {
            skeleton: Box::new(sc.robot()),
            base: sc.reference.base,
            start: (sc.initial.q[0], sc.initial.q[1]),
            reference_columns: vec!["theta_1_d".into(), "theta_2_d".into()],
            runs: sc.runs.iter().map(|r| (r.name.clone(), r.controller.name())).collect(),
            model: format!("model {}", sc.model.name.name()),
            horizon: (sc.simulation.horizon, sc.simulation.output_interval),
        }
    }

    /// A URDF scenario: the columns `<joint>_d` of every coordinate.
    pub fn urdf(sc: &UrdfScenario) -> Self {
        let [x0, y0, _] = sc.file.initial.base;
        Self {
            skeleton: Box::new(sc.robot.clone()),
            base: sc.reference.base,
            start: (x0, y0),
            reference_columns: sc.robot.coordinates().iter().map(|c| format!("{c}_d")).collect(),
            runs: sc
                .file
                .runs
                .iter()
                .zip(&sc.controllers)
                .map(|(r, c)| (r.name.clone(), c.name()))
                .collect(),
            model: format!("scenario {}", sc.file.name),
            horizon: (sc.file.simulation.horizon, sc.file.simulation.output_interval),
        }
    }

    fn has_run(&self, run: &str) -> bool {
        self.runs.iter().any(|(r, _)| r == run)
    }
}

/// Which rows become frames, and how they are played.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// The row shown in each frame.
    pub rows: Vec<usize>,
    /// The simulated time of each frame (s).
    pub times: Vec<f64>,
    /// The GIF's frame delay (hundredths of a second).
    pub delay_cs: u16,
    /// Playback speed (1 = real time).
    pub speed: u32,
}

/// Animates run `run` of the study in the output directory `dir` (its `scenario.toml`,
/// or `options.scenario`, and `RUN.csv`) and writes the GIF.
///
/// # Errors
/// [`crate::OutputError::Input`] for a bad frame rate, directory, scenario, run, CSV or
/// output file (one line naming it); [`crate::OutputError::Failed`] when the GIF cannot be
/// drawn or written.
pub fn write_animation(dir: &Path, run: &str, options: &AnimateOptions) -> Result<Animation> {
    if !FPS_RANGE.contains(&options.fps) {
        return Err(usage(format!(
            "--fps: expected a whole number from 1 to 50, got {}",
            options.fps
        )));
    }
    crate::paths::check_input_dir(dir)?;
    let scenario_path = options.scenario.clone().unwrap_or_else(|| dir.join(SCENARIO_COPY));
    let sc = read_scenario(&scenario_path, options.scenario.is_some())?;
    let csv_path = dir.join(format!("{run}.csv"));
    if !sc.has_run(run) || !csv_path.is_file() {
        return Err(usage(unknown_run(dir, &sc, run)));
    }
    let out = match &options.out {
        Some(p) => p.clone(),
        None => dir.join(format!("{run}.gif")),
    };
    crate::paths::check_out_file(&out, "gif", options.force)?;
    let bytes = fs::read(&csv_path).map_err(|e| usage(format!("{}: cannot read: {e}", csv_path.display())))?;
    let track = read_track(&bytes, &sc.skeleton.configuration_names(), &sc.reference_columns)
        .map_err(|e| usage(format!("{}: {e}", csv_path.display())))?;
    let plan = plan_frames(&track.t, options.fps).map_err(|e| usage(format!("{}: {e}", csv_path.display())))?;
    let frames = draw::Frames::new(&sc, run, &track, &plan)?;
    let gif = encode::encode_gif(&frames, &plan)?;
    output::write_atomic(&out, &gif)?;
    Ok(Animation {
        path: out,
        frames: plan.rows.len(),
        size: (draw::WIDTH, draw::HEIGHT),
        frame_ms: u32::from(plan.delay_cs) * 10,
        speed: plan.speed,
        bytes: gif.len(),
    })
}

fn read_scenario(path: &Path, given: bool) -> Result<Subject> {
    let text = match fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if !given && e.kind() == std::io::ErrorKind::NotFound => {
            return Err(usage(format!(
                "{}: not found; passim run and passim paper write it into their output directory \
                 (pass --scenario FILE for an older one)",
                path.display()
            )))
        }
        Err(e) => return Err(usage(format!("{}: cannot read: {e}", path.display()))),
    };
    let name = path.display().to_string();
    if UrdfScenario::is_urdf_scenario(&text) {
        // The URDF resolves from the scenario's directory: an output directory's copy.
        let dir = path.parent().unwrap_or(Path::new("."));
        let sc = UrdfScenario::from_toml(&text, &name, dir).map_err(|e| usage(e.to_string()))?;
        return Ok(Subject::urdf(&sc));
    }
    let sc = Scenario::from_toml(&text, &name).map_err(|e| usage(e.to_string()))?;
    Ok(Subject::paper(&sc))
}

/// The message for a run that the directory does not hold, listing the ones it does.
fn unknown_run(dir: &Path, sc: &Subject, run: &str) -> String {
    let available: Vec<&str> = sc
        .runs
        .iter()
        .map(|r| r.0.as_str())
        .filter(|name| dir.join(format!("{name}.csv")).is_file())
        .collect();
    let list = if available.is_empty() {
        "none (no run of the scenario has its CSV there)".to_string()
    } else {
        available.join(", ")
    };
    let why = if sc.has_run(run) {
        format!("run `{run}` has no CSV in {}", dir.display())
    } else {
        format!("no run `{run}` in {}", dir.display())
    };
    format!("{why}; available: {list}")
}

/// Reads a run's CSV: the time, the columns `names` (the configuration) and the joint
/// references `references`. Errors name the line and the column.
pub fn read_track(bytes: &[u8], names: &[String], references: &[String]) -> Result<Track, String> {
    let all: Vec<String> = names.iter().chain(references).cloned().collect();
    let columns = crate::columns::read_columns(bytes, &all)?;
    let (q, arm_reference) = columns
        .rows
        .into_iter()
        .map(|mut row| {
            let reference = row.split_off(names.len());
            (row, reference)
        })
        .unzip();
    Ok(Track {
        t: columns.t,
        q,
        arm_reference,
    })
}

/// Chooses the frames: one every `round(100/fps)` hundredths of a second of simulated
/// time (times the playback speed), each showing the last row at or before its time,
/// and one more at the last row if it falls between two frames (a run that stopped
/// early shows its end).
pub fn plan_frames(t: &[f64], fps: u32) -> Result<Plan, String> {
    let delay_cs = (100.0 / f64::from(fps.max(1))).round().max(2.0) as u16;
    let interval = f64::from(delay_cs) / 100.0;
    let (t0, t1) = (t.first().copied().unwrap_or(0.0), t.last().copied().unwrap_or(0.0));
    let duration = (t1 - t0).max(0.0);
    // Frames at speed k: n on the grid, plus one at the last row if it falls between two.
    let grid = |speed: u32| {
        let step = interval * f64::from(speed);
        let n = (duration / step + 1e-9).floor() as usize + 1;
        let extra = t1 - (t0 + step * (n - 1) as f64) > 1e-9 * step;
        (n, extra)
    };
    let count = |speed: u32| {
        let (n, extra) = grid(speed);
        n + usize::from(extra)
    };
    // Start near the answer, so that a very long run does not step through every speed.
    let start = (duration / (interval * MAX_FRAMES as f64)).floor();
    if start > f64::from(MAX_SPEED) {
        return Err(format!(
            "the run lasts {duration:e} s: too long to animate in {MAX_FRAMES} frames at up to {MAX_SPEED}× speed"
        ));
    }
    let mut speed = (start as u32).max(1);
    while count(speed) > MAX_FRAMES {
        speed += 1;
    }
    let times_at = |speed: u32| {
        let step = interval * f64::from(speed);
        let (n, extra) = grid(speed);
        let mut times: Vec<f64> = (0..n).map(|k| t0 + step * k as f64).collect();
        if extra {
            times.push(t1);
        }
        times
    };
    let step = interval * f64::from(speed);
    let times = times_at(speed);
    let rows = times
        .iter()
        .map(|&tk| t.partition_point(|&x| x <= tk + 1e-9 * step).saturating_sub(1))
        .collect();
    Ok(Plan {
        rows,
        times,
        delay_cs,
        speed,
    })
}

/// The reference configuration at row `k`: the base on its reference path (from the
/// initial position, with the reference heading) and the joints at their references.
pub fn reference_configuration(sc: &Subject, track: &Track, k: usize) -> Vec<f64> {
    let (x, y, theta) = sc.base.pose(track.t[k], sc.start.0, sc.start.1);
    let mut q = vec![x, y, theta];
    q.extend(&track.arm_reference[k]);
    q
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names() -> Vec<String> {
        ["x", "y", "theta", "theta_1", "theta_2"].map(String::from).to_vec()
    }

    fn refs() -> Vec<String> {
        ["theta_1_d", "theta_2_d"].map(String::from).to_vec()
    }

    const HEADER: &str = "t,theta_r,x,y,theta,theta_1,theta_2,theta_1_d,theta_2_d\n";

    #[test]
    fn reads_the_configuration_columns_by_name() {
        let text = format!("{HEADER}0,9,1,2,3,4,5,6,7\n0.01,9,1.5,2.5,3.5,4.5,5.5,6.5,NaN\n");
        let track = read_track(text.as_bytes(), &names(), &refs()).unwrap();
        assert_eq!(track.t, vec![0.0, 0.01]);
        assert_eq!(track.q[1], vec![1.5, 2.5, 3.5, 4.5, 5.5]);
        assert_eq!(track.arm_reference[0], [6.0, 7.0]);
        assert!(track.arm_reference[1][1].is_nan());
    }

    #[test]
    fn names_the_line_and_column_of_bad_data() {
        let bad_number = format!("{HEADER}0,9,1,2,3,4,5,6,7\n0.01,9,1,zwei,3,4,5,6,7\n");
        assert_eq!(
            read_track(bad_number.as_bytes(), &names(), &refs()).unwrap_err(),
            "line 3, column `y`: expected a number, got `zwei`"
        );
        let missing = "t,x,y\n0,1,2\n";
        assert_eq!(
            read_track(missing.as_bytes(), &names(), &refs()).unwrap_err(),
            "the header has no column `theta`"
        );
        let short_row = format!("{HEADER}0,9,1,2\n");
        assert!(read_track(short_row.as_bytes(), &names(), &refs())
            .unwrap_err()
            .starts_with("line 2: "));
        let backwards = format!("{HEADER}1,9,1,2,3,4,5,6,7\n0.5,9,1,2,3,4,5,6,7\n");
        assert!(read_track(backwards.as_bytes(), &names(), &refs())
            .unwrap_err()
            .starts_with("line 3, column `t`: 0.5 is not"));
        assert_eq!(
            read_track(HEADER.as_bytes(), &names(), &refs()).unwrap_err(),
            "no data rows"
        );
        assert!(read_track(b"", &names(), &refs()).is_err());
    }

    #[test]
    fn frames_sample_rows_at_the_frame_interval() {
        // Rows every 10 ms over 2 s; 10 fps → a frame every 0.1 s: 21 frames, every 10th row.
        let t: Vec<f64> = (0..=200).map(|k| k as f64 * 0.01).collect();
        let plan = plan_frames(&t, 10).unwrap();
        assert_eq!(plan.delay_cs, 10);
        assert_eq!(plan.speed, 1);
        assert_eq!(plan.rows.len(), 21);
        assert!(plan.rows.iter().enumerate().all(|(k, &r)| r == 10 * k));
        // 15 fps → 7 cs per frame (GIF delays are in hundredths), frames 0.07 s apart.
        // 2 s is not a multiple of 0.07 s: 29 frames to 1.96 s, and one at the last row.
        let plan = plan_frames(&t, 15).unwrap();
        assert_eq!(plan.delay_cs, 7);
        assert_eq!(plan.rows.len(), 30);
        assert_eq!(plan.rows[3], 21);
        assert_eq!(plan.rows[28..], [196, 200]);
        // Rows every 30 ms: each frame shows the last row at or before its time.
        let coarse: Vec<f64> = (0..=10).map(|k| k as f64 * 0.03).collect();
        assert_eq!(plan_frames(&coarse, 10).unwrap().rows, vec![0, 3, 6, 10]);
        // A single row is one frame.
        assert_eq!(plan_frames(&[0.0], 10).unwrap().rows, vec![0]);
        // A run that stopped between two frames gets one more frame, at its last row.
        let stopped: Vec<f64> = (0..=93).map(|k| k as f64 * 0.01).collect();
        let plan = plan_frames(&stopped, 10).unwrap();
        assert_eq!(plan.rows.len(), 11);
        assert_eq!(plan.rows[9..], [90, 93]);
        assert_eq!(plan.times[10], 0.93);
    }

    #[test]
    fn long_runs_play_faster_to_stay_within_the_frame_limit() {
        let t: Vec<f64> = (0..=3000).map(|k| k as f64 * 0.1).collect(); // 300 s
        let plan = plan_frames(&t, 10).unwrap();
        assert_eq!(
            plan.speed, 4,
            "3× would give 1001 frames; 4× gives 751, 0.4 s of run each"
        );
        assert!(plan.rows.len() <= MAX_FRAMES);
        assert_eq!(plan.rows.len(), 751);
        assert_eq!(*plan.rows.last().unwrap(), 3000);
        // A very long run still gets a bounded number of frames.
        let long = [0.0, 1e7];
        let plan = plan_frames(&long, 50).unwrap();
        assert!(
            plan.rows.len() <= MAX_FRAMES && plan.rows.len() >= MAX_FRAMES - 1,
            "{}",
            plan.rows.len()
        );
        let endless = plan_frames(&[0.0, 1e300], 10).unwrap_err();
        assert!(endless.starts_with("the run lasts 1e300 s: too long"), "{endless}");
    }
}
