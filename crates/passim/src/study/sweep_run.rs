//! Simulating the samples of a sweep: the batches the batched kernel advances together, and
//! the row each (sample, run) leaves in the samples table. `passim sweep` and the Python
//! `passim.sweep` both go through here (each with its own thread pool), so both simulate
//! in lanes and give the same rows.

use crate::{
    simulate_runs, DriftObserver, LaneWidth, MetricsObserver, Observer, Outcome, Record, Scenario, Status, StepPoint,
    SweepPlan, WindowStats,
};

/// What a sweep keeps of one run: the window metrics and, where the plan tracks it
/// ([`SweepPlan::tracks_drift`]), the drift of the estimates over the last window.
#[derive(Clone, Debug)]
pub struct SweepObserver {
    /// The window metrics.
    pub metrics: MetricsObserver,
    /// The drift of the estimates, from the start of the last metric window.
    pub drift: Option<DriftObserver>,
}

impl SweepObserver {
    /// An observer for a run of `scenario` (a sample of `plan`).
    pub fn new(plan: &SweepPlan, scenario: &Scenario) -> Self {
        let from = scenario.metrics.windows.last().map_or(0.0, |w| w.start);
        Self {
            metrics: MetricsObserver::new(&scenario.metrics.windows),
            drift: plan.tracks_drift().then(|| DriftObserver::new(from)),
        }
    }

    /// The metric columns of the run's row: for each window, the RMS then the max |e| of
    /// the four coordinates; then, with drift, the drift of `‖α̂‖`, the largest `‖α̂‖` and
    /// the largest `‖τ̂_p‖`. `stats` are [`MetricsObserver::stats`] of `self.metrics`.
    pub fn columns(&self, stats: &[WindowStats]) -> Vec<f64> {
        let mut metrics = Vec::with_capacity(stats.len() * 8 + 3);
        for w in stats {
            metrics.extend(w.rms);
            metrics.extend(w.max_abs);
        }
        if let Some(d) = &self.drift {
            let (a, t) = d.maxima();
            metrics.extend([d.alpha_hat_drift(), a, t]);
        }
        metrics
    }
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

/// One (sample, run) result: a row of the samples table.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepRow {
    /// The sample's number.
    pub sample: u64,
    /// Position of the run among the simulated runs ([`SweepPlan::runs`]).
    pub run: usize,
    /// The sample's values, one per vary entry.
    pub values: Vec<f64>,
    /// Time and reason of a divergence.
    pub diverged: Option<(f64, String)>,
    /// Whether the run succeeded ([`SweepPlan::succeeded`]).
    pub success: bool,
    /// The metric columns ([`SweepObserver::columns`]).
    pub metrics: Vec<f64>,
    /// `∫‖τ‖² dt`.
    pub effort: f64,
}

/// The batches of a sweep of `samples` built samples and `runs` runs: for each run in
/// turn, its samples `width.lanes()` at a time, as (sample index, run position) pairs.
/// Each batch is one call of [`simulate_sweep_batch`]; the batches are independent.
pub fn sweep_batches(samples: usize, runs: usize, width: LaneWidth) -> Vec<Vec<(usize, usize)>> {
    let lanes = width.lanes();
    let mut batches = Vec::new();
    for pos in 0..runs {
        let column: Vec<(usize, usize)> = (0..samples).map(|i| (i, pos)).collect();
        batches.extend(column.chunks(lanes).map(<[_]>::to_vec));
    }
    batches
}

/// Simulates `batch` (of [`sweep_batches`]): pair `(i, pos)` is run `plan.runs[pos]` of
/// `built[i]` (a sample's values and scenario, [`SweepPlan::scenario`]), sample number
/// `sample_ids[i]`. Runs the kernel covers go through [`simulate_runs`] together, bit for bit
/// the scalar loop's results. The rows come in the batch's order.
pub fn simulate_sweep_batch(
    plan: &SweepPlan,
    built: &[(Vec<f64>, Scenario)],
    sample_ids: &[u64],
    batch: &[(usize, usize)],
    width: LaneWidth,
) -> Vec<SweepRow> {
    let runs: Vec<(&Scenario, usize)> = batch.iter().map(|&(i, pos)| (&built[i].1, plan.runs[pos])).collect();
    let mut observers: Vec<SweepObserver> = batch
        .iter()
        .map(|&(i, _)| SweepObserver::new(plan, &built[i].1))
        .collect();
    let outcomes = simulate_runs(width, &runs, &mut observers);
    batch
        .iter()
        .zip(outcomes)
        .zip(observers)
        .map(|((&(i, pos), outcome), obs)| row(plan, sample_ids[i], pos, &built[i].0, &outcome, &obs))
        .collect()
}

fn row(plan: &SweepPlan, sample: u64, run: usize, values: &[f64], outcome: &Outcome, obs: &SweepObserver) -> SweepRow {
    let stats = obs.metrics.stats();
    SweepRow {
        sample,
        run,
        values: values.to_vec(),
        diverged: match &outcome.status {
            Status::Completed => None,
            Status::Diverged { t, reason } => Some((*t, reason.to_string())),
        },
        success: plan.succeeded(&outcome.status, &stats),
        metrics: obs.columns(&stats),
        effort: obs.metrics.effort(),
    }
}
