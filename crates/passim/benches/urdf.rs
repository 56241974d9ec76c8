//! Benchmarks of the URDF path on TIAGo (12 reduced coordinates, 15 full): `D` and `h`,
//! `D`, `h`, `N`, the forward dynamics, `D a + F w + N` (the PBC and computed-torque
//! model term), the regressor `Y` (12 × 130), and the PBC and APBC torques of
//! [`passim::control::laws`] (APBC: `Y α̂` by one Newton–Euler pass, `Yᵀ s` over every body, and
//! over one adapted body as in the payload study). Run with `cargo bench -p passim --bench urdf`;
//! Pinocchio's crba + rnea on the same model: `python references/pinocchio_timing.py`.
//! Also the closed loop of `scenarios/tiago.toml`: one RK4 step and a 30 s run.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use passim::control::laws::{self, Adaptation, LawBuffers, Tracking};
use passim::model::urdf;
use passim::model::urdf::UrdfOptions;
use passim::nalgebra::DVector;
use passim::study::DynMetricsObserver;
use passim::{RobotModel, UrdfRobot, UrdfScenario};

fn tiago(c: &mut Criterion) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/tiago/tiago.urdf");
    let robot = urdf::load(std::path::Path::new(path), &UrdfOptions::default()).unwrap();
    let mut ws = robot.workspace();
    let n = robot.n();
    // A generic state: every joint away from zero, every rate non-zero.
    let q: Vec<f64> = (0..robot.nq()).map(|i| 0.3 + 0.07 * i as f64).collect();
    let v: Vec<f64> = (0..n).map(|i| 0.5 - 0.06 * i as f64).collect();
    let w: Vec<f64> = (0..n).map(|i| 0.4 - 0.05 * i as f64).collect();
    let a: Vec<f64> = (0..n).map(|i| -0.2 + 0.03 * i as f64).collect();
    c.bench_function("tiago/mass_and_bias D,h", |b| {
        b.iter(|| robot.mass_and_bias(&mut ws, black_box(&q), black_box(&v)).h[0])
    });
    c.bench_function("tiago/dynamics D,h,N", |b| {
        b.iter(|| robot.dynamics(&mut ws, black_box(&q), black_box(&v)).h[0])
    });
    c.bench_function("tiago/forward dynamics", |b| {
        b.iter(|| {
            robot
                .forward_dynamics(&mut ws, black_box(&q), black_box(&v), black_box(&a))
                .unwrap()[0]
        })
    });
    c.bench_function("tiago/inverse dynamics D a + F w + N", |b| {
        b.iter(|| robot.inverse_dynamics(&mut ws, black_box(&q), black_box(&v), black_box(&w), black_box(&a))[0])
    });
    c.bench_function("tiago/regressor Y", |b| {
        b.iter(|| robot.regressor(&mut ws, black_box(&q), black_box(&v), black_box(&w), black_box(&a))[(0, 0)])
    });

    // The control laws through the model interface, with every gain 2 and α̂ = α.
    let dv = |x: &[f64]| DVector::from_column_slice(x);
    let (eta, rate) = (dv(&q[3..]), dv(&v));
    let (eta_d, v_d, a_d) = (dv(&q[3..]).add_scalar(0.05), dv(&w), dv(&a));
    let mut pose = robot.empty_pose();
    robot.set_pose(&q[..3], &eta, &mut pose);
    let u = Tracking::<UrdfRobot> {
        pose: &pose,
        eta: &eta,
        v: &rate,
        eta_d: &eta_d,
        v_d: &v_d,
        a_d: &a_d,
    };
    let mut buffers = LawBuffers::new(&robot);
    let nominal = robot.parameters();
    let gains = vec![2.0; n];
    let gamma_alpha = vec![2.0; nominal.len()];
    let adapt = Adaptation {
        gamma_alpha: &gamma_alpha,
        gamma_d: &gains,
        parameters: true,
        disturbance: true,
    };
    let z: Vec<f64> = nominal.iter().copied().chain(std::iter::repeat_n(0.0, n)).collect();
    let mut z_dot = vec![0.0; z.len()];
    let mut tau = DVector::zeros(n);
    c.bench_function("tiago/pbc torque", |b| {
        b.iter(|| {
            laws::pbc(&robot, &gains, &gains, &nominal, black_box(&u), &mut buffers, &mut tau);
            tau[0]
        })
    });
    // As the payload study: only arm_7_link adapted (10 parameters of 130), so `Yᵀ s` is
    // one body's 10 powers; `Y α̂` is one Newton–Euler pass with the estimate either way.
    let arm_7 = robot
        .parameter_names()
        .iter()
        .position(|n| n.starts_with("arm_7_link"))
        .expect("TIAGo has arm_7_link");
    let gamma_one: Vec<f64> = (0..nominal.len())
        .map(|k| if (arm_7..arm_7 + 10).contains(&k) { 2.0 } else { 0.0 })
        .collect();
    let adapt_one = Adaptation {
        gamma_alpha: &gamma_one,
        ..adapt
    };
    c.bench_function("tiago/apbc torque, one body adapted", |b| {
        b.iter(|| {
            laws::apbc(
                &robot,
                &gains,
                &gains,
                &adapt_one,
                black_box(&u),
                &z,
                &mut z_dot,
                &mut buffers,
                &mut tau,
            );
            tau[0]
        })
    });
    c.bench_function("tiago/apbc torque, every body adapted", |b| {
        b.iter(|| {
            laws::apbc(
                &robot,
                &gains,
                &gains,
                &adapt,
                black_box(&u),
                &z,
                &mut z_dot,
                &mut buffers,
                &mut tau,
            );
            tau[0]
        })
    });
}

/// The paper's robot through the URDF path, beside the generated closed form
/// (`rigid/mass_and_bias D,h` in `benches/dynamics.rs`).
fn paper_rigid(c: &mut Criterion) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/paper-rigid.urdf");
    let robot = urdf::load(std::path::Path::new(path), &UrdfOptions::default()).unwrap();
    let mut ws = robot.workspace();
    let q = [0.1, 0.2, 5.0, 0.0, 0.0, 0.4, 0.3];
    let v = [8.0, 2.0, 0.5, -0.3];
    let (vr, a) = ([7.9, 2.1, 0.4, -0.2], [0.1, -0.1, 0.5, 0.3]);
    c.bench_function("paper-rigid.urdf/mass_and_bias D,h", |b| {
        b.iter(|| robot.mass_and_bias(&mut ws, black_box(&q), black_box(&v)).h[0])
    });
    c.bench_function("paper-rigid.urdf/regressor Y", |b| {
        b.iter(|| robot.regressor(&mut ws, black_box(&q), black_box(&v), black_box(&vr), black_box(&a))[(0, 0)])
    });
}

/// The closed loop on TIAGo through the general loop: the runs of `scenarios/tiago.toml`
/// with the payload (APBC and PID), one RK4 step (a run of one step: the run's buffers
/// are made once, then the step; the setup is a few µs) and the whole 30 s run.
fn tiago_loop(c: &mut Criterion) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/tiago.toml");
    let mut sc = UrdfScenario::load(std::path::Path::new(path)).unwrap();
    let n = sc.robot.n();
    let windows = sc.file.metrics.windows.clone();
    for name in ["apbc-payload", "pid-payload"] {
        let i = sc.run_index(name).unwrap();
        let step = sc.file.simulation.step;
        let horizon = sc.file.simulation.horizon;
        sc.file.simulation.horizon = step;
        let no_windows: Vec<passim::Window> = Vec::new();
        c.bench_function(&format!("tiago/{name} one RK4 step (run of 1 step)"), |b| {
            b.iter(|| {
                let mut m = DynMetricsObserver::new(&no_windows, n);
                sc.simulate(black_box(i), &mut m).unwrap().steps
            })
        });
        sc.file.simulation.horizon = horizon;
        let mut g = c.benchmark_group("tiago-run");
        g.sample_size(10);
        g.bench_function(format!("{name} 30 s run"), |b| {
            b.iter(|| {
                let mut m = DynMetricsObserver::new(&windows, n);
                sc.simulate(black_box(i), &mut m).unwrap().steps
            })
        });
        g.finish();
    }
}

criterion_group!(benches, tiago, paper_rigid, tiago_loop);
criterion_main!(benches);
