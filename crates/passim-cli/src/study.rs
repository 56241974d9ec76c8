//! Runs the runs of a scenario, in parallel, and keeps their records and metrics.

use anyhow::Result;
use passim::{
    Controller, LaneWidth, MetricsObserver, Observer, Outcome, Record, Scenario, Settling, SettlingObserver, StepPoint,
    WindowStats,
};
use rayon::prelude::*;

use crate::usage;

/// Everything one run produced.
#[derive(Clone, Debug)]
pub struct RunResult {
    /// The run's name.
    pub name: String,
    /// The controller's short name.
    pub controller: &'static str,
    /// Whether the external torques applied.
    pub disturbance: bool,
    /// Whether the parameters varied.
    pub perturbation: bool,
    /// How it ended.
    pub outcome: Outcome,
    /// Every output record, in time order (up to a fault).
    pub records: Vec<Record>,
    /// Error statistics per metric window.
    pub windows: Vec<WindowStats>,
    /// `∫‖τ‖² dt` over the run.
    pub effort: f64,
    /// Settling of each coordinate into the band of `[report]` (without `[report]`:
    /// none); meaningless when the run diverged.
    pub settling: Option<Vec<Settling>>,
}

/// The lane width of the batched kernel: `PASSIM_SIMD` (`scalar`, `2`, `4`, `8`) if set,
/// else the widest this CPU runs.
pub fn lane_width() -> Result<LaneWidth> {
    LaneWidth::from_env().map_err(|e| usage(e.to_string()))
}

/// One run's observers: its records, its window metrics and (with `[report]`) its settling.
struct Collect {
    records: Vec<Record>,
    metrics: MetricsObserver,
    settling: Option<SettlingObserver>,
}

impl Collect {
    fn new(scenario: &Scenario) -> Self {
        let expected = (scenario.simulation.horizon / scenario.simulation.output_interval) as usize + 1;
        Self {
            records: Vec::with_capacity(expected),
            metrics: MetricsObserver::new(&scenario.metrics.windows),
            settling: scenario
                .report
                .as_ref()
                .map(|r| SettlingObserver::new(r.settle_tolerance, r.settle_dwell)),
        }
    }
}

impl Observer for Collect {
    fn observe(&mut self, r: &Record) {
        self.records.push(*r);
    }

    fn observe_step(&mut self, p: &StepPoint) {
        self.metrics.observe_step(p);
        if let Some(s) = self.settling.as_mut() {
            s.observe_step(p);
        }
    }
}

/// The runs of `scenario` that are simulated together, in groups of at most
/// `width.effective().lanes()`: runs the batched kernel covers ([`passim::batchable`]) are
/// grouped by controller kind in the scenario's order (the scenario fixes the model and
/// the time grid); every other run is a group of its own (the scalar loop).
fn batches(scenario: &Scenario, width: LaneWidth) -> Vec<Vec<usize>> {
    let lanes = width.effective().lanes();
    let mut groups: Vec<(Option<&'static str>, Vec<usize>)> = Vec::new();
    for i in 0..scenario.runs.len() {
        let kind = (lanes > 1 && passim::batchable(scenario, i)).then(|| scenario.runs[i].controller.name());
        let open = kind.and_then(|k| groups.iter_mut().find(|(g, m)| *g == Some(k) && m.len() < lanes));
        match open {
            Some((_, members)) => members.push(i),
            None => groups.push((kind, vec![i])),
        }
    }
    groups.into_iter().map(|(_, members)| members).collect()
}

/// The kernel for a group of `n` runs: the narrowest of `width`'s that has `n` lanes
/// (unused lanes cost as much as used ones), and the scalar loop for one run.
fn width_for(width: LaneWidth, n: usize) -> LaneWidth {
    let width = width.effective();
    if n <= 1 {
        return LaneWidth::Scalar;
    }
    [LaneWidth::Two, LaneWidth::Four, LaneWidth::Eight]
        .into_iter()
        .find(|w| w.lanes() >= n && w.lanes() <= width.lanes())
        .unwrap_or(width)
}

/// Simulates runs `members` of `scenario` together (see [`passim::simulate_runs`]: each
/// result is the scalar loop's, bit for bit); results in the order of `members`.
fn run_group(scenario: &Scenario, width: LaneWidth, members: &[usize]) -> Vec<RunResult> {
    let runs: Vec<(&Scenario, usize)> = members.iter().map(|&i| (scenario, i)).collect();
    let mut observers: Vec<Collect> = members.iter().map(|_| Collect::new(scenario)).collect();
    let outcomes = passim::simulate_runs(width_for(width, members.len()), &runs, &mut observers);
    members
        .iter()
        .zip(outcomes)
        .zip(observers)
        .map(|((&i, outcome), obs)| {
            let spec = &scenario.runs[i];
            RunResult {
                name: spec.name.clone(),
                controller: spec.controller.name(),
                disturbance: spec.disturbance,
                perturbation: spec.perturbation,
                outcome,
                records: obs.records,
                windows: obs.metrics.stats(),
                effort: obs.metrics.effort(),
                settling: obs.settling.map(|s| s.settling()),
            }
        })
        .collect()
}

/// Simulates one run of `scenario` on the scalar loop.
#[cfg(test)]
pub fn run_one(scenario: &Scenario, index: usize) -> RunResult {
    run_group(scenario, LaneWidth::Scalar, &[index]).remove(0)
}

/// Simulates every run of `scenario`, the groups of [`batches`] in parallel; `on_done` is
/// called for each run as soon as its group is done. Results in the scenario's order, and
/// identical to a serial scalar run whatever the threads and `width` (each run is
/// independent and deterministic, and a batched run is the scalar loop's bit for bit).
pub fn run_all(scenario: &Scenario, width: LaneWidth, on_done: &(dyn Fn(&RunResult) + Sync)) -> Vec<RunResult> {
    let mut done: Vec<(usize, RunResult)> = batches(scenario, width)
        .par_iter()
        .flat_map_iter(|members| {
            let results = run_group(scenario, width, members);
            for r in &results {
                on_done(r);
            }
            members.iter().copied().zip(results).collect::<Vec<_>>()
        })
        .collect();
    done.sort_by_key(|(i, _)| *i);
    done.into_iter().map(|(_, r)| r).collect()
}
