//! Runs one run of a scenario with only a metrics observer, for profiling and for timing
//! the simulation loop alone: `cargo run --release --example run_one -- SCENARIO RUN
//! [HORIZON] [REPEAT]`. With REPEAT, it also prints `RESULT <run> <simulated s> <wall s>
//! <CPU s>`, the best of REPEAT runs of the loop (parsing excluded; CPU time from
//! `/proc/thread-self/schedstat` where Linux provides it, else the wall time).

use std::time::Instant;

use passim::{MetricsObserver, Scenario};

/// CPU time of this thread (s), where Linux tells it.
fn thread_cpu_time() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = text.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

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
    let (mut best_wall, mut best_cpu) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..repeat.unwrap_or(1).max(1) {
        let mut m = MetricsObserver::new(&sc.metrics.windows);
        let (w0, c0) = (Instant::now(), thread_cpu_time());
        let outcome = sc.try_simulate(i, &mut m);
        let wall = w0.elapsed().as_secs_f64();
        let cpu = match (c0, thread_cpu_time()) {
            (Some(a), Some(b)) => b - a,
            _ => wall,
        };
        best_wall = best_wall.min(wall);
        best_cpu = best_cpu.min(cpu);
        match outcome {
            Ok(o) => println!("{:?} steps={} effort={}", o.status, o.steps, m.effort()),
            Err(e) => {
                eprintln!("{e}");
                std::process::exit(2)
            }
        }
    }
    if repeat.is_some() {
        println!("RESULT {} {:?} {:?} {:?}", args[2], sc.simulation.horizon, best_wall, best_cpu);
    }
}
