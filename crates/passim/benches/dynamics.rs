//! Benchmarks of the hot loop: dynamics, regressor, controller steps, one RK4 step and
//! whole 30 s runs. Run with `cargo bench -p passim`.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use passim::control::ControlInput;
use passim::model::ArmTrig;
use passim::sim::integrate::rk4_step;
use passim::sim::State;
use passim::{Controller, MobileManipulator, ModelKind, Parameters, Record, Scenario, Vector4, Vector5};

// The small ODEs of the integrator tests; the benchmark uses one of them.
#[allow(dead_code)]
#[path = "../tests/support/test_models.rs"]
mod support_models;

fn scenario() -> Scenario {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/paper.toml");
    Scenario::from_toml(&std::fs::read_to_string(path).unwrap(), path).unwrap()
}

fn dynamics(c: &mut Criterion) {
    let p = Parameters::default();
    let q = Vector5::new(0.1, 0.2, 5.0, 0.4, 0.3);
    let v = Vector4::new(8.0, 2.0, 0.5, -0.3);
    let (vr, a) = (Vector4::new(7.9, 2.1, 0.4, -0.2), Vector4::new(0.1, -0.1, 0.5, 0.3));
    for kind in [ModelKind::Paper, ModelKind::Rigid] {
        let robot = MobileManipulator::new(kind, p.geometry());
        let name = kind.name();
        let trig = ArmTrig::of(&q);
        c.bench_function(&format!("{name}/reduced D,F,N"), |b| {
            b.iter(|| robot.reduced(black_box(&q), black_box(&v), black_box(&p.alpha())))
        });
        c.bench_function(&format!("{name}/mass_and_bias D,h"), |b| {
            b.iter(|| robot.mass_and_bias(black_box(&trig), black_box(&v), black_box(&p.alpha())))
        });
        c.bench_function(&format!("{name}/forward dynamics"), |b| {
            b.iter(|| robot.forward_dynamics(black_box(&q), black_box(&v), &p.alpha(), black_box(&a)))
        });
        c.bench_function(&format!("{name}/regressor Y"), |b| {
            b.iter(|| robot.regressor(black_box(&q), black_box(&v), black_box(&vr), black_box(&a)))
        });
        c.bench_function(&format!("{name}/reduced (reference implementation)"), |b| {
            b.iter(|| robot.reduced_reference(black_box(&q), black_box(&v), black_box(&p.alpha())))
        });
        c.bench_function(&format!("{name}/regressor (reference implementation)"), |b| {
            b.iter(|| robot.regressor_reference(black_box(&q), black_box(&v), black_box(&vr), black_box(&a)))
        });
    }
}

fn controllers(c: &mut Criterion) {
    let sc = scenario();
    let robot = sc.robot();
    let nominal = sc.model.params.alpha();
    let q = Vector5::new(0.1, 0.2, 5.0, 0.4, 0.3);
    let input = ControlInput {
        t: 3.0,
        q,
        eta: Vector4::new(24.0, 5.0, 0.4, 0.3),
        v: Vector4::new(8.0, 2.0, 0.5, -0.3),
        trig: ArmTrig::of(&q),
        reference: sc.reference.sample(3.0, sc.reference.wheel_rates(&robot.geometry)),
        robot: &robot,
        nominal: &nominal,
    };
    for run in sc.runs.iter().filter(|r| !r.disturbance) {
        let ctrl = &run.controller;
        let mut z = [0.0; passim::control::MAX_CONTROLLER_STATES];
        ctrl.initial_state(&nominal, &mut z);
        let mut zd = [0.0; passim::control::MAX_CONTROLLER_STATES];
        c.bench_function(&format!("controller/{}", ctrl.name()), |b| {
            b.iter(|| ctrl.control(black_box(&input), black_box(&z), &mut zd))
        });
    }
}

fn steps_and_runs(c: &mut Criterion) {
    let sc = scenario();
    for (i, run) in sc.runs.iter().enumerate() {
        let plant = sc.plant(run);
        let sim = sc.simulation(i, &plant);
        let x0: State = sim.initial_state();
        let inputs = passim::sim::TimeInputs::new(&plant, &sc.reference).unwrap();
        if !run.disturbance {
            c.bench_function(&format!("rk4 step/{}", run.name), |b| {
                b.iter(|| {
                    let mut f = |t: f64, x: &State| sim.rhs_for_benchmark(&inputs, t, x);
                    rk4_step(&mut f, black_box(3.0), black_box(&x0), 1e-3, false)
                })
            });
        }
        let mut group = c.benchmark_group("30 s run");
        group.sample_size(10);
        group.bench_function(&run.name, |b| {
            b.iter(|| {
                let mut n = 0usize;
                sc.simulate(i, &mut |_: &Record| n += 1);
                n
            })
        });
        group.finish();
    }
}

fn test_models(c: &mut Criterion) {
    use passim::nalgebra::SVector;
    use support_models::HarmonicOscillator;
    let m = HarmonicOscillator { omega: 2.0 };
    let x0 = SVector::<f64, 2>::new(1.0, 0.0);
    c.bench_function("rk4 step/harmonic oscillator (integrator overhead)", |b| {
        b.iter(|| {
            let mut f = |t: f64, x: &SVector<f64, 2>| Some(m.rhs(t, x));
            rk4_step(&mut f, black_box(0.0), black_box(&x0), 1e-3, false)
        })
    });
}

/// The neural controllers against APBC: the runs of `scenarios/neural.toml` with exact
/// measurements over 10 s (10 000 RK4 steps at 1 ms, a metrics observer): `apbc` on the
/// fixed-size loop, `apbc-rbf` and `rbf` on the general loop (their 104 weights are
/// controller state).
fn neural_runs(c: &mut Criterion) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/neural.toml");
    let mut sc = Scenario::from_toml(&std::fs::read_to_string(path).unwrap(), path).unwrap();
    sc.simulation.horizon = 10.0;
    let mut group = c.benchmark_group("neural 10 s run");
    group.sample_size(10);
    for name in ["apbc", "apbc-rbf", "rbf"] {
        let i = sc.run_index(name).unwrap();
        group.bench_function(name, |b| {
            b.iter(|| {
                let mut m = passim::MetricsObserver::new(&sc.metrics.windows);
                sc.simulate(black_box(i), &mut m).steps
            })
        });
    }
    group.finish();
}

criterion_group!(benches, dynamics, controllers, steps_and_runs, test_models, neural_runs);
criterion_main!(benches);
