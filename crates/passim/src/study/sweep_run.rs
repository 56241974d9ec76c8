//! Simulating the samples of a sweep, of either robot: the batches of (sample, run) pairs
//! and the row each pair leaves in the samples table. `passim sweep` and the Python
//! `passim.sweep` both go through here (each with its own thread pool), so both give the
//! same rows. The runs of the paper's models go through the batched kernel
//! ([`simulate_runs`], bit for bit the scalar loop); a URDF robot's runs each on its loop.

use crate::{
    simulate_runs, AdaptedDrift, DivergenceReason, DriftObserver, DynMetricsObserver, DynObserver, DynRecord,
    DynStepPoint, LaneWidth, MetricsObserver, Observer, Record, Scenario, Status, StepPoint, SweepBase, SweepError,
    SweepLayout, SweepPlan, SweepScenario,
};

/// What a sweep keeps of a run of the paper's models: the window metrics and, where the
/// layout tracks it ([`SweepLayout::tracks_drift`]), the drift of the estimates over the
/// last window.
struct SweepObserver {
    metrics: MetricsObserver,
    drift: Option<DriftObserver>,
}

impl Observer for SweepObserver {
    fn observe(&mut self, r: &Record) {
        if let Some(d) = &mut self.drift {
            Observer::observe(d, r);
        }
    }
    fn observe_step(&mut self, p: &StepPoint) {
        self.metrics.observe_step(p);
    }
    // Step points only feed the metrics: the batched kernel may compute them lane-wise.
    fn step_metrics(&mut self) -> Option<&mut MetricsObserver> {
        Some(&mut self.metrics)
    }
}

/// What a sweep keeps of a run of a URDF robot: the window metrics and, where the layout
/// tracks it, the drift of the estimates over the last window; the records themselves are
/// not kept.
struct DynSweepObserver {
    metrics: DynMetricsObserver,
    drift: Option<AdaptedDrift>,
}

impl DynObserver for DynSweepObserver {
    fn observe(&mut self, r: &DynRecord) {
        if let Some(d) = &mut self.drift {
            d.observe(r);
        }
    }
    fn observe_step(&mut self, p: &DynStepPoint<'_>) {
        self.metrics.observe_step(p);
    }
}

/// One (sample, run) result: a row of the samples table.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepRow {
    /// The sample's number.
    pub sample: u64,
    /// Position of the run among the simulated runs ([`SweepLayout::runs`]).
    pub run: usize,
    /// The sample's values, one per vary entry.
    pub values: Vec<f64>,
    /// Time and reason of a divergence.
    pub diverged: Option<(f64, String)>,
    /// Whether the run succeeded ([`SweepLayout::succeeded`]).
    pub success: bool,
    /// The metric columns ([`SweepLayout::metric_columns`]).
    pub metrics: Vec<f64>,
    /// `∫‖τ‖² dt`.
    pub effort: f64,
}

/// What a run left: its status, per metric window the covered time and the RMS and max |e|
/// of every coordinate, the columns after those, the effort.
struct RunMetrics<'a> {
    status: &'a Status,
    windows: Vec<(f64, &'a [f64], &'a [f64])>,
    extra: Vec<f64>,
    effort: f64,
}

impl SweepLayout {
    /// The row of run `pos` of sample `sample` (with `values`); `describe` tells why a run
    /// diverged.
    fn row(
        &self,
        sample: u64,
        pos: usize,
        values: &[f64],
        m: RunMetrics<'_>,
        describe: impl Fn(&DivergenceReason) -> String,
    ) -> SweepRow {
        let mut metrics = Vec::with_capacity(m.windows.len() * 2 * self.base.coordinates().len() + m.extra.len());
        for (_, rms, max_abs) in &m.windows {
            metrics.extend_from_slice(rms);
            metrics.extend_from_slice(max_abs);
        }
        metrics.extend(m.extra);
        SweepRow {
            sample,
            run: pos,
            values: values.to_vec(),
            diverged: match m.status {
                Status::Completed => None,
                Status::Diverged { t, reason } => Some((*t, describe(reason))),
            },
            success: self.succeeded(m.status, m.windows.iter().map(|w| (w.0, w.1))),
            metrics,
            effort: m.effort,
        }
    }
}

impl SweepPlan {
    /// The batches of a sweep of `samples` built samples, as (sample index, run position)
    /// pairs: for each run in turn, its samples `width.lanes()` at a time where the base is
    /// of the paper's models (the batched kernel's lanes), one pair each on a URDF robot
    /// (its scalar loop). Each batch is one call of [`Self::simulate_batch`]; the batches
    /// are independent.
    pub fn batches(&self, samples: usize, width: LaneWidth) -> Vec<Vec<(usize, usize)>> {
        let lanes = match self.layout.base {
            SweepBase::Paper(_) => width.lanes(),
            SweepBase::Urdf { .. } => 1,
        };
        let mut batches = Vec::new();
        for pos in 0..self.layout.runs.len() {
            let column: Vec<(usize, usize)> = (0..samples).map(|i| (i, pos)).collect();
            batches.extend(column.chunks(lanes).map(<[_]>::to_vec));
        }
        batches
    }

    /// Simulates `batch` (of [`Self::batches`]): pair `(i, pos)` is run
    /// `layout.runs[pos]` of `built[i]` (a sample's values and scenario,
    /// [`Self::scenario`]), sample number `sample_ids[i]`, keeping its metrics only. Runs of
    /// the paper's models go through [`simulate_runs`] together, bit for bit the scalar
    /// loop's results. The rows come in the batch's order.
    ///
    /// # Errors
    /// A run the loop refuses to start ([`SweepError::Sample`] naming the run and why).
    pub fn simulate_batch(
        &self,
        built: &[(Vec<f64>, SweepScenario)],
        sample_ids: &[u64],
        batch: &[(usize, usize)],
        width: LaneWidth,
    ) -> Result<Vec<SweepRow>, SweepError> {
        let l = &self.layout;
        let paper: Option<Vec<(&Scenario, usize)>> = batch
            .iter()
            .map(|&(i, pos)| Some((built[i].1.paper()?, l.runs[pos])))
            .collect();
        let Some(runs) = paper else {
            // A URDF robot: each pair on its loop.
            return batch
                .iter()
                .map(|&(i, pos)| match &built[i].1 {
                    SweepScenario::Urdf(sc) => self.simulate_urdf(sample_ids[i], &built[i].0, sc, pos),
                    SweepScenario::Paper(_) => {
                        Ok(self.simulate_batch(built, sample_ids, &[(i, pos)], width)?.remove(0))
                    }
                })
                .collect();
        };
        let mut observers: Vec<SweepObserver> = runs
            .iter()
            .map(|(sc, _)| SweepObserver {
                metrics: MetricsObserver::new(&sc.metrics.windows),
                drift: l
                    .tracks_drift()
                    .then(|| DriftObserver::new(sc.metrics.windows.last().map_or(0.0, |w| w.start))),
            })
            .collect();
        let outcomes = simulate_runs(width, &runs, &mut observers);
        Ok(batch
            .iter()
            .zip(outcomes)
            .zip(observers)
            .map(|((&(i, pos), outcome), obs)| {
                let stats = obs.metrics.stats();
                let extra = obs.drift.as_ref().map_or(Vec::new(), |d| {
                    let (a, t) = d.maxima();
                    vec![d.alpha_hat_drift(), a, t]
                });
                let m = RunMetrics {
                    status: &outcome.status,
                    windows: stats.iter().map(|w| (w.covered, &w.rms[..], &w.max_abs[..])).collect(),
                    extra,
                    effort: obs.metrics.effort(),
                };
                l.row(sample_ids[i], pos, &built[i].0, m, DivergenceReason::to_string)
            })
            .collect())
    }

    /// Run `pos` of a URDF sample on its loop.
    fn simulate_urdf(
        &self,
        sample: u64,
        values: &[f64],
        sc: &crate::UrdfScenario,
        pos: usize,
    ) -> Result<SweepRow, SweepError> {
        let l = &self.layout;
        let coordinates = sc.robot.coordinates();
        let windows = &sc.file.metrics.windows;
        let mut obs = DynSweepObserver {
            metrics: DynMetricsObserver::new(windows, coordinates.len()),
            drift: l.tracks_drift().then(|| AdaptedDrift {
                drift: DriftObserver::new(windows.last().map_or(0.0, |w| w.start)),
                adapted: sc.adapted_parameters(l.runs[pos]),
            }),
        };
        let outcome = sc.simulate(l.runs[pos], &mut obs).map_err(|e| SweepError::Sample {
            file: l.file.clone(),
            sample,
            message: format!("run {}: {e}", l.run_name(pos)),
        })?;
        let stats = obs.metrics.stats();
        let extra = obs.drift.as_ref().map_or(Vec::new(), |d| {
            let (a, t) = d.drift.maxima();
            vec![d.drift.alpha_hat_drift(), a, t]
        });
        let m = RunMetrics {
            status: &outcome.status,
            windows: stats.iter().map(|w| (w.covered, &w.rms[..], &w.max_abs[..])).collect(),
            extra,
            effort: obs.metrics.effort(),
        };
        Ok(l.row(sample, pos, values, m, |r| r.describe(coordinates)))
    }
}
