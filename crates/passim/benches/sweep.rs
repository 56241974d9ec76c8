//! Sweep throughput: the runs of `scenarios/robustness.toml` (pid, pbc and apbc under
//! disturbance, with sampled plant errors) for 16 samples shortened to 5 s, on the scalar
//! loop and on the batched kernel at each lane width, in samples per second (one
//! thread). The disturbance and the parameter perturbation start at 2 s instead of 10 s,
//! so that the shortened runs spend most of their time as the sweep's runs do (with both
//! on). A request for more lanes than the CPU runs gets the next narrower kernel
//! (`LaneWidth::effective`; the benchmark's name says which). Run with
//! `cargo bench -p passim --bench sweep`.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use passim::sim::simulate_runs;
use passim::study::SweepScenario;
use passim::{LaneWidth, MetricsObserver, Scenario, Sweep, SweepPlan};

const SAMPLES: u64 = 16;

fn plan() -> SweepPlan {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios");
    let sweep_text = std::fs::read_to_string(format!("{dir}/robustness.toml")).unwrap();
    let base_text = std::fs::read_to_string(format!("{dir}/paper.toml")).unwrap();
    let sweep = Sweep::from_toml(&sweep_text, "robustness.toml").unwrap();
    let base = Scenario::from_toml(&base_text, "paper.toml").unwrap();
    SweepPlan::new(
        sweep,
        "robustness.toml",
        SweepScenario::Paper(base),
        "paper.toml",
        dir.as_ref(),
    )
    .unwrap()
}

fn sweep(c: &mut Criterion) {
    let plan = plan();
    let scenarios: Vec<Scenario> = (0..SAMPLES)
        .map(|k| {
            let mut sc = plan.scenario(k).unwrap().1.paper().unwrap().clone();
            sc.simulation.horizon = 5.0;
            sc.disturbance.start = 2.0;
            sc.perturbation.start = 2.0;
            sc
        })
        .collect();
    let mut group = c.benchmark_group("robustness sweep, 5 s runs");
    group.sample_size(10);
    group.throughput(Throughput::Elements(SAMPLES));
    for width in [LaneWidth::Scalar, LaneWidth::Two, LaneWidth::Four, LaneWidth::Eight] {
        let name = format!("{} lanes ({})", width.lanes(), width.instruction_set());
        group.bench_function(name, |b| {
            b.iter(|| {
                for &run in &plan.layout.runs {
                    let jobs: Vec<(&Scenario, usize)> = scenarios.iter().map(|sc| (sc, run)).collect();
                    let mut obs: Vec<MetricsObserver> = scenarios
                        .iter()
                        .map(|sc| MetricsObserver::new(&sc.metrics.windows))
                        .collect();
                    std::hint::black_box(simulate_runs(width, &jobs, &mut obs));
                }
            })
        });
    }
    group.finish();
}

criterion_group!(benches, sweep);
criterion_main!(benches);
