//! Calls one function of the URDF path on TIAGo N times at the state of the criterion bench
//! `benches/urdf.rs`, for counting instructions per call with valgrind's callgrind:
//! `cargo build --release -p passim --example urdf_calls`, then `valgrind --tool=callgrind
//! target/release/examples/urdf_calls WHAT N`, WHAT one of `mass_and_bias`, `regressor`.
//! Compare a run with N calls and one with 3N: the difference over 2N is the cost of one
//! call without the loading. `dump N` prints the bits of `D`, `h`, `N`, `D a + F w + N` and
//! `Yᵀ u` (and `Y` to 17 digits) at N pseudo-random states, for checking that a change
//! keeps them (compare the output of two builds).

use std::hint::black_box;

use passim::model::urdf::{self, UrdfOptions};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 3 {
        eprintln!("usage: urdf_calls mass_and_bias|regressor|dump N");
        std::process::exit(2);
    }
    let calls: usize = args[2].parse().expect("N: a count");
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/tiago/tiago.urdf");
    let robot = urdf::load(std::path::Path::new(path), &UrdfOptions::default()).expect("TIAGo loads");
    let mut ws = robot.workspace();
    let n = robot.n();
    // The criterion bench's state.
    let q: Vec<f64> = (0..robot.nq()).map(|i| 0.3 + 0.07 * i as f64).collect();
    let v: Vec<f64> = (0..n).map(|i| 0.5 - 0.06 * i as f64).collect();
    let w: Vec<f64> = (0..n).map(|i| 0.4 - 0.05 * i as f64).collect();
    let a: Vec<f64> = (0..n).map(|i| -0.2 + 0.03 * i as f64).collect();
    let mut sum = 0.0;
    match args[1].as_str() {
        "mass_and_bias" => {
            for _ in 0..calls {
                sum += robot.mass_and_bias(&mut ws, black_box(&q), black_box(&v)).h[0];
            }
        }
        "regressor" => {
            for _ in 0..calls {
                sum += robot.regressor(&mut ws, black_box(&q), black_box(&v), black_box(&w), black_box(&a))[(0, 0)];
            }
        }
        "dump" => {
            // The bits of D, h, N, D a + F w + N and Yᵀ u (every body adapted), and Y, at
            // N states: for checking that a change keeps them.
            let mut x = 0.123_f64;
            let mut next = || {
                x = (x * 3.7 + 0.31).fract();
                2.0 * x - 1.0
            };
            let adapted = vec![true; robot.n_params() / 10];
            for _ in 0..calls {
                let q: Vec<f64> = (0..robot.nq()).map(|_| 2.0 * next()).collect();
                let v: Vec<f64> = (0..n).map(|_| next()).collect();
                let w: Vec<f64> = (0..n).map(|_| next()).collect();
                let a: Vec<f64> = (0..n).map(|_| next()).collect();
                let r = robot.dynamics(&mut ws, &q, &v);
                let bits = |name: &str, xs: &[f64]| {
                    let hex: Vec<String> = xs.iter().map(|x| format!("{:016x}", x.to_bits())).collect();
                    println!("{name} {}", hex.join(" "));
                };
                bits("D", r.d.as_slice());
                bits("h", r.h.as_slice());
                bits("N", r.n.as_slice());
                bits("tau", robot.inverse_dynamics(&mut ws, &q, &v, &w, &a).as_slice());
                bits(
                    "ytu",
                    robot
                        .regressor_transpose_mul(&mut ws, &q, &v, &w, &a, &v, &adapted)
                        .as_slice(),
                );
                let y = robot.regressor(&mut ws, &q, &v, &w, &a);
                let ys: Vec<String> = y.iter().map(|x| format!("{x:.17e}")).collect();
                println!("Y {}", ys.join(" "));
            }
        }
        other => {
            eprintln!("unknown function {other}");
            std::process::exit(2);
        }
    }
    println!("{sum}");
}
