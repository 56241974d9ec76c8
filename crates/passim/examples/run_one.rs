//! Runs one run of a scenario with only a metrics observer, for profiling and for timing
//! the simulation loop alone: `cargo run --release --example run_one -- SCENARIO RUN
//! [HORIZON] [REPEAT]`. With REPEAT, it also prints `RESULT <run> <simulated s> <wall s>
//! <wall s>`, the best of REPEAT runs of the loop, parsing excluded. The last field is where
//! the peers print their CPU time; it repeats the wall time, because the thread CPU time that
//! Linux reports without a system call (`/proc/thread-self/schedstat`) is only updated at
//! scheduler ticks, too coarse for a 15 ms run. Time it pinned to one core.

use std::time::Instant;

use passim::{MetricsObserver, Scenario};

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
    let mut sc = Scenario::from_toml(&text, &args[1]).unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(2)
    });
    if let Some(h) = args.get(3) {
        sc.simulation.horizon = h.parse().unwrap_or(sc.simulation.horizon);
    }
    let repeat: Option<usize> = args.get(4).and_then(|r| r.parse().ok());
    let Some(i) = sc.run_index(&args[2]) else {
        eprintln!("no run {}", args[2]);
        std::process::exit(2)
    };
    let mut best = f64::INFINITY;
    for _ in 0..repeat.unwrap_or(1).max(1) {
        let mut m = MetricsObserver::new(&sc.metrics.windows);
        let start = Instant::now();
        let outcome = sc.try_simulate(i, &mut m);
        best = best.min(start.elapsed().as_secs_f64());
        match outcome {
            Ok(o) => println!("{:?} steps={} effort={}", o.status, o.steps, m.effort()),
            Err(e) => {
                eprintln!("{e}");
                std::process::exit(2)
            }
        }
    }
    if repeat.is_some() {
        println!("RESULT {} {:?} {best:?} {best:?}", args[2], sc.simulation.horizon);
    }
}
