//! Runs one run of a scenario with only a metrics observer, for profiling:
//! `cargo run --release --example run_one -- SCENARIO RUN [HORIZON]`.

use passim::{MetricsObserver, Scenario};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 3 {
        eprintln!("usage: run_one SCENARIO RUN [HORIZON]");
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
    let Some(i) = sc.run_index(&args[2]) else {
        eprintln!("no run {}", args[2]);
        std::process::exit(2)
    };
    let mut m = MetricsObserver::new(&sc.metrics.windows);
    match sc.try_simulate(i, &mut m) {
        Ok(o) => println!("{:?} steps={} effort={}", o.status, o.steps, m.effort()),
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2)
        }
    }
}
