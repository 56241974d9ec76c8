//! Sweeps over a URDF scenario (`[model] urdf = "…"`): the same sweep file as for the
//! paper's scenarios ([`Sweep`]), with key paths into the URDF scenario's TOML.
//!
//! The key paths address the scenario as [`UrdfScenario::expanded_file`] writes it: every
//! per-joint value is a table of every joint by name, `Γ_α` a table by parameter name and
//! `[plant] factors` has every body, so that `run[2].controller.kd1.arm_7_joint`,
//! `initial.eta.torso_lift_joint`, `run[2].controller.gamma_alpha.m` or
//! `plant.factors.arm_7_link` name one number however the file wrote it (one number for
//! all joints, an array, a table with `"*"`). Other numbers keep their paths
//! (`payload[0].mass`, `reference.joints.arm_1_joint.harmonics[0].amplitude`,
//! `simulation.sample_period`). A sample's scenario is the expanded base with the sample's
//! values set, read back and validated like a scenario file; it shares the base's robot
//! unless the sample changes `[model]`.
//!
//! A sample's row carries, per metric window, the RMS and max |e| of every coordinate,
//! named by joint ([`UrdfSweepLayout::metric_columns`]). The layout needs only the files
//! and the robot's coordinate names, so that `passim merge` can check and merge the rows
//! of shards without the URDF file.

use std::path::{Path, PathBuf};

use crate::study::sweep::{base_toml, check_vary_keys, invalid_sample, resolve_run_keys, sample_file, window_and_runs};
use crate::{
    DynMetricsObserver, DynObserver, DynRecord, DynStepPoint, DynWindowStats, ScenarioError, Status, Sweep, SweepError,
    SweepRow, UrdfModelSection, UrdfScenario, UrdfScenarioFile,
};

/// What the rows of a URDF sweep hold: the sweep, the base scenario's file and the robot's
/// coordinate names. Enough to write, read and summarise `samples.csv` without the robot.
#[derive(Clone, Debug)]
pub struct UrdfSweepLayout {
    /// The sweep.
    pub sweep: Sweep,
    /// The sweep file's name in messages.
    pub file: String,
    /// The base scenario as written.
    pub base: UrdfScenarioFile,
    /// The base scenario's name in messages.
    pub base_file: String,
    /// The robot's coordinates (`η` order), the names in the metric columns.
    pub coordinates: Vec<String>,
    /// Indices of the simulated runs in the base scenario, in its order.
    pub runs: Vec<usize>,
    /// Index of the success window in the base scenario's `[metrics]`.
    pub window: usize,
}

impl UrdfSweepLayout {
    /// Checks the sweep's runs and success window against `base`.
    ///
    /// # Errors
    /// A run or window the base scenario does not have: [`SweepError::Invalid`] naming the
    /// sweep file, the key and the names allowed.
    pub fn new(
        mut sweep: Sweep,
        file: &str,
        base: UrdfScenarioFile,
        base_file: &str,
        coordinates: Vec<String>,
    ) -> Result<Self, SweepError> {
        let windows: Vec<&str> = base.metrics.windows.iter().map(|w| w.name.as_str()).collect();
        let names: Vec<&str> = base.runs.iter().map(|r| r.name.as_str()).collect();
        resolve_run_keys(&mut sweep, file, &names, base_file)?;
        let (window, runs) = window_and_runs(&sweep, file, &windows, &names, base_file)?;
        Ok(Self {
            sweep,
            file: file.to_string(),
            base,
            base_file: base_file.to_string(),
            coordinates,
            runs,
            window,
        })
    }

    /// Number of coordinates.
    pub fn n(&self) -> usize {
        self.coordinates.len()
    }

    /// Name of the run at position `pos` of [`Self::runs`].
    pub fn run_name(&self, pos: usize) -> &str {
        &self.base.runs[self.runs[pos]].name
    }

    /// Controller type of the run at position `pos` of [`Self::runs`].
    pub fn run_controller(&self, pos: usize) -> &'static str {
        self.base.runs[self.runs[pos]].controller.name()
    }

    /// The metric columns of a row, in order: per metric window `rms_<window>_<joint>` for
    /// every joint, then `max_<window>_<joint>`.
    pub fn metric_columns(&self) -> Vec<String> {
        let mut cols = Vec::new();
        for w in &self.base.metrics.windows {
            for kind in ["rms", "max"] {
                for c in &self.coordinates {
                    cols.push(format!("{kind}_{}_{c}", w.name));
                }
            }
        }
        cols
    }

    /// The metrics of a run in the order of [`Self::metric_columns`].
    pub fn metric_values(&self, stats: &[DynWindowStats]) -> Vec<f64> {
        let mut v = Vec::with_capacity(stats.len() * 2 * self.n());
        for w in stats {
            v.extend_from_slice(&w.rms);
            v.extend_from_slice(&w.max_abs);
        }
        v
    }

    /// The RMS errors of every coordinate over the success window, from a row's metrics
    /// (in the order of [`Self::metric_columns`]).
    pub fn success_rms<'a>(&self, metrics: &'a [f64]) -> &'a [f64] {
        let base = self.window * 2 * self.n();
        &metrics[base..base + self.n()]
    }

    /// Whether a run succeeded: it completed, covered the success window, and every
    /// coordinate's RMS error there is below the threshold.
    pub fn succeeded(&self, status: &Status, stats: &[DynWindowStats]) -> bool {
        let Some(w) = stats.get(self.window) else {
            return false;
        };
        *status == Status::Completed
            && w.covered > 0.0
            && w.rms.iter().all(|e| e.is_finite() && *e < self.sweep.threshold)
    }
}

/// A URDF sweep bound to its loaded base scenario: ready to build any sample's scenario.
#[derive(Clone, Debug)]
pub struct UrdfSweepPlan {
    /// Runs, window, coordinates.
    pub layout: UrdfSweepLayout,
    /// The loaded base scenario.
    pub base: UrdfScenario,
    /// The directory the base scenario's paths are relative to.
    dir: PathBuf,
    /// [`UrdfScenario::expanded_file`] of the base, as TOML.
    base_value: toml::Value,
    /// Its `[model]`: a sample with the same one shares the base's robot.
    base_model: UrdfModelSection,
}

impl UrdfSweepPlan {
    /// Checks `sweep` against the loaded `base` (its file named `base_file`, its URDF path
    /// relative to `dir`): every vary key is a number of the expanded scenario, the runs
    /// and the success window exist.
    ///
    /// # Errors
    /// A key that is not in the scenario or is not a number ([`SweepError::Key`], with the
    /// keys that are there), a run or window that does not exist.
    pub fn new(
        mut sweep: Sweep,
        file: &str,
        base: UrdfScenario,
        base_file: &str,
        dir: &Path,
    ) -> Result<Self, SweepError> {
        let expanded = base.expanded_file();
        let base_model = expanded.model.clone();
        let base_value = base_toml(&expanded, file, base_file)?;
        let names: Vec<&str> = expanded.runs.iter().map(|r| r.name.as_str()).collect();
        resolve_run_keys(&mut sweep, file, &names, base_file)?;
        check_vary_keys(&sweep, file, &base_value, base_file)?;
        let layout = UrdfSweepLayout::new(
            sweep,
            file,
            base.file.clone(),
            base_file,
            base.robot.coordinates().to_vec(),
        )?;
        Ok(Self {
            layout,
            base,
            dir: dir.to_path_buf(),
            base_value,
            base_model,
        })
    }

    /// Total number of samples.
    pub fn total_samples(&self) -> u64 {
        self.layout.sweep.total_samples()
    }

    /// The scenario of sample `k` and its values.
    ///
    /// # Errors
    /// As [`Self::scenario_with`].
    pub fn scenario(&self, k: u64) -> Result<(Vec<f64>, UrdfScenario), SweepError> {
        let values = self.layout.sweep.values(k);
        let sc = self.scenario_with(k, &values)?;
        Ok((values, sc))
    }

    /// The base scenario with `values` (one per vary entry) set; `k` names the sample in
    /// messages.
    ///
    /// # Errors
    /// Values that make the scenario invalid: [`SweepError::Sample`] naming the sample,
    /// the varied key and value, and what the scenario allows there.
    pub fn scenario_with(&self, k: u64, values: &[f64]) -> Result<UrdfScenario, SweepError> {
        let vary = &self.layout.sweep.vary;
        let file: UrdfScenarioFile = sample_file(&self.base_value, &self.layout.file, k, vary, values)?;
        let source = &self.layout.base_file;
        let built = if file.model == self.base_model {
            UrdfScenario::resolve_with_robot(file, source, self.base.robot.clone())
        } else {
            UrdfScenario::resolve(file, source, &self.dir)
        };
        // A check of the scenario names the key it refuses, which may lie below a varied
        // table (one joint's value of a per-joint table).
        let culprit = |e: &ScenarioError, key: &str| match e {
            ScenarioError::Invalid { key: bad, .. } | ScenarioError::Length { key: bad, .. } => {
                bad == key || bad.starts_with(&format!("{key}."))
            }
            _ => false,
        };
        built.map_err(|e| invalid_sample(&self.layout.file, k, vary, values, &e, culprit))
    }

    /// Simulates run `pos` (a position in [`UrdfSweepLayout::runs`]) of sample `sample`,
    /// whose values are `values` and scenario `sc` ([`Self::scenario`]), keeping its
    /// metrics only: one row of `samples.csv`, the same for `passim sweep` and Python.
    ///
    /// # Errors
    /// A run the loop refuses to start ([`SweepError::Sample`] naming the run and why).
    pub fn simulate_run(
        &self,
        sample: u64,
        values: &[f64],
        sc: &UrdfScenario,
        pos: usize,
    ) -> Result<SweepRow, SweepError> {
        let l = &self.layout;
        let mut obs = MetricsOnly(DynMetricsObserver::new(&sc.file.metrics.windows, l.n()));
        let outcome = sc.simulate(l.runs[pos], &mut obs).map_err(|e| SweepError::Sample {
            file: l.file.clone(),
            sample,
            message: format!("run {}: {e}", l.run_name(pos)),
        })?;
        let stats = obs.0.stats();
        Ok(SweepRow {
            sample,
            run: pos,
            values: values.to_vec(),
            diverged: match outcome.status {
                Status::Completed => None,
                Status::Diverged { t, reason } => Some((t, reason.describe(sc.robot.coordinates()))),
            },
            success: l.succeeded(&outcome.status, &stats),
            metrics: l.metric_values(&stats),
            effort: obs.0.effort(),
        })
    }
}

/// The metrics of one run; the records themselves are not kept.
struct MetricsOnly(DynMetricsObserver);

impl DynObserver for MetricsOnly {
    fn observe(&mut self, _: &DynRecord) {}
    fn observe_step(&mut self, p: &DynStepPoint<'_>) {
        self.0.observe_step(p);
    }
}
