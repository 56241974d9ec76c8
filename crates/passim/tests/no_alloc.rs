//! The hot loop allocates nothing: a counting global allocator over whole runs of every
//! controller of the paper study (output writing excluded: the observer here only
//! accumulates metrics).
#![allow(unsafe_code)]

use passim::study::IntegratorName;
use passim::{MetricsObserver, Scenario, Status};

#[path = "support/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::allocations_during;

fn check(file: &str, integrator: IntegratorName, sample_period: f64) {
    let path = format!("{}/../../scenarios/{file}", env!("CARGO_MANIFEST_DIR"));
    let mut sc = Scenario::from_toml(&std::fs::read_to_string(&path).unwrap(), &path).unwrap();
    sc.simulation.integrator = integrator;
    sc.simulation.sample_period = sample_period;
    sc.simulation.horizon = 12.0; // past the disturbance onset at 10 s
                                  // Metric windows must lie within the horizon: clip them (keeping their names, which
                                  // the report section refers to).
    for w in &mut sc.metrics.windows {
        w.start = w.start.min(11.0);
        w.end = w.end.min(12.0);
    }
    sc.validate("test").unwrap();
    for (i, run) in sc.runs.iter().enumerate() {
        let plant = sc.plant(run);
        let sim = sc.simulation(i, &plant);
        let mut metrics = MetricsObserver::new(&sc.metrics.windows);
        let (n, outcome) = allocations_during(|| sim.run(&mut metrics));
        assert_eq!(outcome.unwrap().status, Status::Completed, "{}", run.name);
        assert!(metrics.last_time() > 11.9);
        assert_eq!(n, 0, "{file} {:?} {}: {n} allocations in the run", integrator, run.name);
    }
}

#[test]
fn counting_allocator_sees_allocations() {
    let (n, v) = allocations_during(|| vec![1.0_f64; 16]);
    assert!(n >= 1 && v.len() == 16);
}

#[test]
fn rk4_runs_allocate_nothing() {
    check("paper.toml", IntegratorName::Rk4, 0.0);
    check("paper-rigid.toml", IntegratorName::Rk4, 0.0);
}

#[test]
fn sampled_data_runs_allocate_nothing() {
    check("paper.toml", IntegratorName::Rk4, 0.005);
}

#[test]
fn dopri5_runs_allocate_nothing() {
    check("paper.toml", IntegratorName::Dopri5, 0.0);
}

/// The allocations of whole runs of `run` over 1 s and over 3 s (windows clipped to each
/// horizon), each run completed.
fn allocations_at_two_horizons(sc: &mut Scenario, run: &str) -> [usize; 2] {
    [1.0, 3.0].map(|horizon| {
        sc.simulation.horizon = horizon;
        for w in &mut sc.metrics.windows {
            w.start = w.start.min(0.5);
            w.end = w.end.min(horizon);
        }
        let i = sc.run_index(run).unwrap();
        let plant = sc.plant(&sc.runs[i]);
        let sim = sc.simulation(i, &plant);
        let mut metrics = MetricsObserver::new(&sc.metrics.windows);
        let (n, outcome) = allocations_during(|| sim.run(&mut metrics));
        assert_eq!(outcome.unwrap().status, Status::Completed);
        n
    })
}

/// With actuators, friction and sensors, the sensors' delay line and filter are made once
/// per run: the count does not grow with the horizon (nothing per step).
#[test]
fn realistic_runs_allocate_once_per_run_not_per_step() {
    let path = format!("{}/../../scenarios/paper.toml", env!("CARGO_MANIFEST_DIR"));
    let mut text = std::fs::read_to_string(&path).unwrap();
    text = text.replace("sample_period = 0.0 ", "sample_period = 0.001 ");
    text.push_str(
        "\n[actuators]\nlimit = [6.0, 6.0, 40.0, 20.0]\nrate_limit = [200.0, 200.0, 2000.0, 2000.0]\n\
         [friction]\nviscous = [0.05, 0.05, 0.5, 0.2]\ncoulomb = [0.1, 0.1, 0.5, 0.2]\n\
         [sensors]\nseed = 3\nnoise_eta = [1e-4, 1e-4, 1e-4, 1e-4]\nnoise_v = [0.01, 0.01, 0.01, 0.01]\n\
         counts_per_rev = [4096.0, 4096.0, 4096.0, 4096.0]\ndelay_samples = 2\nvelocity_filter = 0.002\n",
    );
    let mut sc = Scenario::from_toml(&text, &path).unwrap();
    assert_eq!(sc.simulation.sample_period, 0.001);
    for r in &mut sc.runs {
        r.actuators = true;
        r.friction = true;
        r.sensors = true;
    }
    let counts = allocations_at_two_horizons(&mut sc, "apbc-nominal");
    assert_eq!(counts[0], counts[1], "allocations grow with the horizon: {counts:?}");
    assert!(counts[0] <= 3, "{counts:?}");
}

/// A run with a payload (a parameter step) allocates what its time inputs copy once per
/// run, with RK4 and with Dormand–Prince: the count does not grow with the horizon.
#[test]
fn payload_runs_allocate_once_per_run_not_per_step() {
    let path = format!("{}/../../scenarios/rigid-payload.toml", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    for integrator in ["rk4", "dopri5"] {
        let text = text.replace("integrator = \"rk4\"", &format!("integrator = \"{integrator}\""));
        let mut sc = Scenario::from_toml(&text, &path).unwrap();
        for p in &mut sc.payloads {
            p.start = 0.5;
        }
        let i = sc.run_index("apbc-payload").unwrap();
        assert_eq!(sc.plant(&sc.runs[i]).steps.len(), 1, "the payload is attached");
        let counts = allocations_at_two_horizons(&mut sc, "apbc-payload");
        assert_eq!(
            counts[0], counts[1],
            "{integrator}: allocations grow with the horizon: {counts:?}"
        );
        assert!(counts[0] <= 4, "{integrator}: {counts:?}");
    }
}
