//! What `passim view` reads from a study's output directory: the scenario (which robot,
//! which reference, which payloads), each run's controller and status from
//! `summary.json`, and the runs' CSVs: the description of the runs the page of
//! [`passim_view`] is built from.

use std::fs;
use std::path::{Path, PathBuf};

use anyhow::Result;
use passim::{Scenario, UrdfScenario};
use passim_view::{Run, Track};
use serde_json::Value;

use crate::usage;
use passim_report::columns::{self, Columns};
use passim_report::SCENARIO_COPY;

/// The scenario of the directory.
pub enum Model {
    /// The paper's robot (`paper` or `rigid`).
    Paper(Box<Scenario>),
    /// A URDF robot, with the path its URDF was found at.
    Urdf(Box<UrdfScenario>, PathBuf),
}

/// A study's output directory, read.
pub struct Study {
    /// The directory.
    pub dir: PathBuf,
    /// The robot and its study.
    pub model: Model,
    /// `summary.json`, when the directory has one.
    pub summary: Option<Value>,
}

impl Study {
    /// Reads `dir`'s scenario and summary; `urdf` overrides the URDF's location.
    pub fn read(dir: &Path, urdf: Option<&Path>) -> Result<Self> {
        passim_report::paths::check_input_dir(dir)?;
        let path = dir.join(SCENARIO_COPY);
        let text = fs::read_to_string(&path).map_err(|e| {
            usage(format!(
                "{}: cannot read: {e} (passim run and passim paper write it into their output directory)",
                path.display()
            ))
        })?;
        let source = path.display().to_string();
        let model = if UrdfScenario::is_urdf_scenario(&text) {
            let file: passim::study::UrdfScenarioFile =
                toml::from_str(&text).map_err(|e| usage(format!("{source}: {}", e.message())))?;
            let (text, base, found) = match urdf {
                Some(p) if p.is_file() => {
                    // The scenario with its `[model] urdf` replaced by the given file.
                    let found = fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
                    let mut table: toml::Table =
                        toml::from_str(&text).map_err(|e| usage(format!("{source}: {}", e.message())))?;
                    if let Some(model) = table.get_mut("model").and_then(|m| m.as_table_mut()) {
                        model.insert("urdf".into(), toml::Value::String(found.display().to_string()));
                    }
                    let text = toml::to_string(&table).map_err(|e| usage(format!("{source}: {e}")))?;
                    (text, PathBuf::from("."), found)
                }
                Some(p) => return Err(usage(format!("--urdf {}: no such file", p.display()))),
                None => {
                    let (base, found) = find_urdf(dir, &file.model.urdf)?;
                    (text, base, found)
                }
            };
            let sc = UrdfScenario::from_toml(&text, &source, &base).map_err(|e| usage(e.to_string()))?;
            Model::Urdf(Box::new(sc), found)
        } else {
            let sc = Scenario::from_toml(&text, &source).map_err(|e| usage(e.to_string()))?;
            Model::Paper(Box::new(sc))
        };
        let summary_path = dir.join("summary.json");
        let summary = match fs::read_to_string(&summary_path) {
            Ok(text) => Some(
                serde_json::from_str(&text).map_err(|e| usage(format!("{}: not JSON: {e}", summary_path.display())))?,
            ),
            Err(_) => None,
        };
        Ok(Self {
            dir: dir.to_path_buf(),
            model,
            summary,
        })
    }

    /// The scenario as the page's description of the robot.
    pub fn model(&self) -> passim_view::Model<'_> {
        match &self.model {
            Model::Paper(sc) => passim_view::Model::Paper(sc),
            Model::Urdf(sc, urdf) => passim_view::Model::Urdf { scenario: sc, urdf },
        }
    }

    /// The runs named by `wanted` (every run with a CSV when empty), each once: each
    /// run's controller (`unknown` without summary.json) and status (`completed`,
    /// `diverged`, or `unknown` without summary.json).
    pub fn select(&self, wanted: &[String]) -> Result<Vec<Run>> {
        let all = self.model().run_names();
        let available: Vec<&String> = all
            .iter()
            .filter(|n| self.dir.join(format!("{n}.csv")).is_file())
            .collect();
        let list = || {
            if available.is_empty() {
                "none (no run of the scenario has its CSV there)".to_string()
            } else {
                available.iter().map(|s| s.as_str()).collect::<Vec<_>>().join(", ")
            }
        };
        let names: Vec<&String> = if wanted.is_empty() {
            available.clone()
        } else {
            let mut names = Vec::new();
            for w in wanted {
                if !available.contains(&w) {
                    let why = if all.contains(w) {
                        format!("--run {w}: the run has no CSV in {}", self.dir.display())
                    } else {
                        format!("--run {w}: no run `{w}` in {}", self.dir.display())
                    };
                    return Err(usage(format!("{why}; available: {}", list())));
                }
                if !names.contains(&w) {
                    names.push(w);
                }
            }
            names
        };
        if names.is_empty() {
            return Err(usage(format!(
                "{}: no run to show; available: {}",
                self.dir.display(),
                list()
            )));
        }
        Ok(names.into_iter().map(|n| self.run(n)).collect())
    }

    fn run(&self, name: &str) -> Run {
        let entry = self
            .summary
            .as_ref()
            .and_then(|s| s.get("runs")?.as_array()?.iter().find(|r| r["name"] == name));
        let text = |key: &str| entry.and_then(|e| e.get(key)?.as_str().map(String::from));
        let diverged = entry
            .and_then(|e| e.get("diverged_at")?.as_f64())
            .map(|t| (t, text("reason").unwrap_or_default()));
        Run::new(
            &self.model(),
            name,
            &text("controller").unwrap_or_else(|| "unknown".into()),
            &text("status").unwrap_or_else(|| "unknown".into()),
            diverged,
        )
    }
}

/// The URDF named `relative` by the directory's scenario copy. The path is relative to
/// the original scenario file, which the copy does not know, so it is looked up from the
/// directory and from each of its parent folders (`results/tiago/` of a scenario in
/// `scenarios/` finds `../robots/…` from `results/`).
fn find_urdf(dir: &Path, relative: &str) -> Result<(PathBuf, PathBuf)> {
    let given = Path::new(relative);
    let start = fs::canonicalize(dir).unwrap_or_else(|_| dir.to_path_buf());
    for base in start.ancestors() {
        // An absolute path is itself whatever the base.
        let candidate = base.join(given);
        if candidate.is_file() {
            return Ok((base.to_path_buf(), candidate));
        }
    }
    Err(usage(format!(
        "{}: [model] urdf \"{relative}\": not found from {} or any parent folder (pass --urdf FILE)",
        dir.join(SCENARIO_COPY).display(),
        start.display()
    )))
}

/// Reads run `run`'s CSV in `dir`: the time and `names` columns.
pub fn read_run(dir: &Path, run: &Run, names: &[String]) -> Result<Track> {
    let path = dir.join(format!("{}.csv", run.name));
    let bytes = fs::read(&path).map_err(|e| usage(format!("{}: cannot read: {e}", path.display())))?;
    let Columns { t, rows } =
        columns::read_columns(&bytes, names).map_err(|e| usage(format!("{}: {e}", path.display())))?;
    Ok(Track { t, rows })
}
