//! Runs one run of a scenario with only a metrics observer, for profiling and for timing
//! the simulation loop alone: `cargo run --release --example run_one -- SCENARIO RUN
//! [HORIZON] [REPEAT]`. With REPEAT, it also prints `RESULT <run> <simulated s> <wall s>
//! <wall s>`, the best of REPEAT runs of the loop, parsing excluded. The last field is where
//! the peers print their CPU time; it repeats the wall time, because the thread CPU time that
//! Linux reports without a system call (`/proc/thread-self/schedstat`) is only updated at
//! scheduler ticks, too coarse for a 15 ms run. Time it pinned to one core.
//!
//! SCENARIO may be a paper scenario or a URDF scenario (`[model] urdf = "…"`, run by the
//! general closed loop, `DynSimulation`); the URDF path is relative to the file. With
//! `PASSIM_LOOP=general` a paper scenario's run also takes the general loop (on the paper's
//! model: the same records, bit for bit, `tests/general_loop.rs`), to compare the two loops'
//! cost (`PASSIM_LOOP=general bench/instructions.sh`).

use std::time::Instant;

use passim::study::DynMetricsObserver;
use passim::{MetricsObserver, Scenario, UrdfScenario};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 3 {
        eprintln!("usage: run_one SCENARIO RUN [HORIZON] [REPEAT]");
        std::process::exit(2);
    }
    let text = std::fs::read_to_string(&args[1]).unwrap_or_else(|e| {
        eprintln!("{}: {e}", args[1]);
        std::process::exit(2)
    });
    let horizon: Option<f64> = args.get(3).and_then(|h| h.parse().ok());
    let repeat: Option<usize> = args.get(4).and_then(|r| r.parse().ok());
    let fail = |e: &dyn std::fmt::Display| -> ! {
        eprintln!("{e}");
        std::process::exit(2)
    };
    let mut best = f64::INFINITY;
    let simulated;
    if UrdfScenario::is_urdf_scenario(&text) {
        let path = std::path::Path::new(&args[1]);
        let dir = path.parent().unwrap_or(std::path::Path::new("."));
        let mut sc = UrdfScenario::from_toml(&text, &args[1], dir).unwrap_or_else(|e| fail(&e));
        if let Some(h) = horizon {
            sc.file.simulation.horizon = h;
        }
        simulated = sc.file.simulation.horizon;
        let Some(i) = sc.run_index(&args[2]) else {
            fail(&format!("no run {}", args[2]))
        };
        let n = sc.robot.n();
        for _ in 0..repeat.unwrap_or(1).max(1) {
            let mut m = DynMetricsObserver::new(&sc.file.metrics.windows, n);
            let start = Instant::now();
            let outcome = sc.simulate(i, &mut m);
            best = best.min(start.elapsed().as_secs_f64());
            match outcome {
                Ok(o) => println!("{:?} steps={} effort={:?}", o.status, o.steps, m.effort()),
                Err(e) => fail(&e),
            }
        }
    } else {
        let mut sc = Scenario::from_toml(&text, &args[1]).unwrap_or_else(|e| fail(&e));
        if let Some(h) = horizon {
            sc.simulation.horizon = h;
        }
        simulated = sc.simulation.horizon;
        let Some(i) = sc.run_index(&args[2]) else {
            fail(&format!("no run {}", args[2]))
        };
        if std::env::var("PASSIM_LOOP").is_ok_and(|v| v == "general") {
            simulate_general(&sc, i, repeat, &mut best);
        }
        for _ in 0..repeat.unwrap_or(1).max(1) {
            if std::env::var("PASSIM_LOOP").is_ok_and(|v| v == "general") {
                break;
            }
            let mut m = MetricsObserver::new(&sc.metrics.windows);
            let start = Instant::now();
            let outcome = sc.try_simulate(i, &mut m);
            best = best.min(start.elapsed().as_secs_f64());
            match outcome {
                Ok(o) => println!("{:?} steps={} effort={}", o.status, o.steps, m.effort()),
                Err(e) => fail(&e),
            }
        }
    }
    if repeat.is_some() {
        println!("RESULT {} {simulated:?} {best:?} {best:?}", args[2]);
    }
}

/// Run `i` of the paper scenario `sc` on the general loop (`DynSimulation` on the
/// scenario's own model), `repeat` times; the best wall time into `best`.
fn simulate_general(sc: &Scenario, i: usize, repeat: Option<usize>, best: &mut f64) {
    use passim::sim::{DynInitial, DynPlant, DynReference};
    let plant = DynPlant::from_paper(&sc.plant(&sc.runs[i]));
    let reference = DynReference::from_paper(&sc.reference);
    let geometry = sc.model.params.geometry();
    let controller = passim::DynController::from_paper_on(
        &sc.runs[i].controller,
        Some((&sc.reference, &geometry, sc.simulation.horizon)),
    );
    let sim = passim::DynSimulation {
        plant: &plant,
        nominal: sc.model.params.alpha(),
        reference: &reference,
        controller: &controller,
        initial: DynInitial::from_paper(&sc.initial_state()),
        settings: sc.settings(),
    };
    for _ in 0..repeat.unwrap_or(1).max(1) {
        let mut m = DynMetricsObserver::new(&sc.metrics.windows, 4);
        let start = Instant::now();
        let outcome = sim.run(&mut m);
        *best = best.min(start.elapsed().as_secs_f64());
        match outcome {
            Ok(o) => println!(
                "{:?} steps={} effort={:?} (general loop)",
                o.status,
                o.steps,
                m.effort()
            ),
            Err(e) => {
                eprintln!("{e}");
                std::process::exit(2)
            }
        }
    }
}
