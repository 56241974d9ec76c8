//! The lane-batched kernel against the scalar loop: every record, step point and outcome
//! bit for bit, for every controller, both models, every lane width, with lanes that
//! diverge (by the bound, at different times) beside lanes that complete.

use passim::sim::{batchable, simulate_runs, unbatched_keys, StepPoint};
use passim::study::{IntegratorName, RunSpec};
use passim::{AnyController, ComputedTorque, LaneWidth, MetricsObserver, Observer, Outcome, Record, Scenario, Window};
use proptest::prelude::*;

/// Every record and step point, as exact text (`{:?}` of an `f64` tells every two
/// values with different bits apart, `-0.0` from `0.0` included).
#[derive(Default, PartialEq, Debug)]
struct Trace {
    records: Vec<String>,
    steps: Vec<String>,
}

impl Observer for Trace {
    fn observe(&mut self, r: &Record) {
        self.records.push(format!("{r:?}"));
    }
    fn observe_step(&mut self, p: &StepPoint) {
        self.steps.push(format!("{p:?}"));
    }
}

fn base(file: &str) -> Scenario {
    let path = format!("{}/../../scenarios/{file}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    let mut sc = Scenario::from_toml(&text, file).unwrap();
    // Every controller kind: the paper's runs and a computed-torque run.
    sc.runs.push(RunSpec {
        name: "ct-disturbed".into(),
        disturbance: true,
        perturbation: true,
        payload: false,
        actuators: false,
        friction: false,
        sensors: false,
        controller: AnyController::ComputedTorque(ComputedTorque {
            kp: [40.0; 4],
            kd: [12.0; 4],
        }),
    });
    sc
}

/// The numbers of one sample.
#[derive(Clone, Debug)]
struct Sample {
    factors: [f64; 6],
    scale: f64,
    starts: [f64; 2],
    v0: [f64; 4],
    bound: f64,
    gain: f64,
}

fn sample() -> impl Strategy<Value = Sample> {
    (
        proptest::array::uniform6(0.6f64..1.4),
        0.0f64..2.0,
        proptest::array::uniform2(0.05f64..0.25),
        proptest::array::uniform4(-1.0f64..1.0),
        prop_oneof![Just(1e3), 0.5f64..8.0],
        0.5f64..1.5,
    )
        .prop_map(|(factors, scale, starts, v0, bound, gain)| Sample {
            factors,
            scale,
            starts,
            v0,
            bound,
            gain,
        })
}

fn scenario(base: &Scenario, s: &Sample, sample_period: f64) -> Scenario {
    let mut sc = base.clone();
    let p = &mut sc.plant;
    [p.m_p, p.m_1, p.m_2, p.i_p, p.i_1, p.i_2] = s.factors;
    sc.disturbance.scale = s.scale;
    sc.disturbance.start = s.starts[0];
    sc.perturbation.start = s.starts[1];
    sc.initial.v = s.v0;
    sc.simulation.horizon = 0.3;
    sc.simulation.sample_period = sample_period;
    sc.simulation.divergence_bound = s.bound;
    for run in &mut sc.runs {
        match &mut run.controller {
            AnyController::Pid(c) => c.kp = c.kp.map(|k| k * s.gain),
            AnyController::Pbc(c) => c.kd1 = c.kd1.map(|k| k * s.gain),
            AnyController::Apbc(c) => c.gamma_d = c.gamma_d.map(|k| k * s.gain),
            AnyController::ComputedTorque(c) => c.kp = c.kp.map(|k| k * s.gain),
            _ => {}
        }
    }
    sc
}

fn run_all(width: LaneWidth, scenarios: &[Scenario]) -> (Vec<Outcome>, Vec<Trace>) {
    let jobs: Vec<(&Scenario, usize)> = scenarios
        .iter()
        .flat_map(|sc| (0..sc.runs.len()).map(move |i| (sc, i)))
        .collect();
    let mut traces: Vec<Trace> = jobs.iter().map(|_| Trace::default()).collect();
    let outcomes = simulate_runs(width, &jobs, &mut traces);
    (outcomes, traces)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(3))]

    /// Nine random samples (so that a batch of 8 has a partial second batch) of every run
    /// of both models, continuous-time and sampled-data control.
    #[test]
    fn batched_runs_equal_scalar_runs_bit_for_bit(
        samples in proptest::collection::vec(sample(), 9),
        rigid in any::<bool>(),
        sampled in any::<bool>(),
    ) {
        let base = base(if rigid { "paper-rigid.toml" } else { "paper.toml" });
        let period = if sampled { 0.005 } else { 0.0 };
        let scenarios: Vec<Scenario> = samples.iter().map(|s| scenario(&base, s, period)).collect();
        for sc in &scenarios {
            for i in 0..sc.runs.len() {
                prop_assert!(batchable(sc, i), "{:?}", unbatched_keys(sc));
            }
        }
        let (outcomes, traces) = run_all(LaneWidth::Scalar, &scenarios);
        for width in [LaneWidth::Two, LaneWidth::Four, LaneWidth::Eight] {
            let (o, t) = run_all(width, &scenarios);
            prop_assert_eq!(&o, &outcomes, "{:?}", width);
            for (j, (a, b)) in t.iter().zip(&traces).enumerate() {
                prop_assert!(a == b, "{:?}: run {} differs", width, j);
            }
        }
    }
}

/// The test above sees lanes that diverge beside lanes that complete: with these samples
/// some runs diverge and some do not, at different times.
#[test]
fn some_lanes_diverge_and_others_complete() {
    let base = base("paper.toml");
    let scenarios: Vec<Scenario> = [1.0, 2.5, 1e3, 4.0]
        .iter()
        .map(|&bound| {
            let s = Sample {
                factors: [1.0; 6],
                scale: 1.0,
                starts: [0.1, 0.2],
                v0: [0.0; 4],
                bound,
                gain: 1.0,
            };
            scenario(&base, &s, 0.0)
        })
        .collect();
    let (scalar, traces) = run_all(LaneWidth::Scalar, &scenarios);
    let diverged: Vec<_> = scalar
        .iter()
        .filter_map(|o| match o.status {
            passim::Status::Diverged { t, .. } => Some(t.to_bits()),
            passim::Status::Completed => None,
        })
        .collect();
    assert!(!diverged.is_empty() && diverged.len() < scalar.len(), "{scalar:?}");
    let mut times = diverged.clone();
    times.sort_unstable();
    times.dedup();
    assert!(times.len() > 1, "divergences at different times: {scalar:?}");
    let (batched, t) = run_all(LaneWidth::Eight, &scenarios);
    assert_eq!(batched, scalar);
    assert!(t == traces);
}

/// What the batched kernel does not cover runs on the scalar loop, with the same result.
#[test]
fn adaptive_integrator_falls_back_to_the_scalar_loop() {
    let mut sc = base("paper.toml");
    sc.simulation.integrator = IntegratorName::Dopri5;
    sc.simulation.horizon = 0.2;
    assert!(!batchable(&sc, 0));
    let scenarios = vec![sc.clone(), sc];
    let (scalar, traces) = run_all(LaneWidth::Scalar, &scenarios);
    let (batched, t) = run_all(LaneWidth::Four, &scenarios);
    assert_eq!(batched, scalar);
    assert!(t == traces);
}

/// Metrics observers through `simulate_runs`: the batched kernel computes their step
/// points lane-wise (they only feed metrics), which must leave each one exactly as the
/// scalar loop does.
fn metrics_all(width: LaneWidth, scenarios: &[Scenario]) -> (Vec<Outcome>, Vec<String>) {
    let jobs: Vec<(&Scenario, usize)> = scenarios
        .iter()
        .flat_map(|sc| (0..sc.runs.len()).map(move |i| (sc, i)))
        .collect();
    let mut observers: Vec<MetricsObserver> = jobs
        .iter()
        .map(|(sc, _)| MetricsObserver::new(&sc.metrics.windows))
        .collect();
    let outcomes = simulate_runs(width, &jobs, &mut observers);
    let text = observers
        .iter()
        .map(|m| format!("{:?} {:?} {:?}", m.stats(), m.effort(), m.last_time()))
        .collect();
    (outcomes, text)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(3))]

    /// Window statistics and effort of lane-wise metrics equal the scalar observer's bit
    /// for bit, with window ends inside steps and lanes that diverge.
    #[test]
    fn lane_metrics_equal_scalar_metrics_bit_for_bit(
        samples in proptest::collection::vec(sample(), 9),
        rigid in any::<bool>(),
        cut in 0.0001f64..0.0009,
    ) {
        let base = base(if rigid { "paper-rigid.toml" } else { "paper.toml" });
        let scenarios: Vec<Scenario> = samples
            .iter()
            .map(|s| {
                let mut sc = scenario(&base, s, 0.0);
                sc.metrics.windows = vec![
                    Window { name: "a".into(), start: 0.0, end: 0.1 + cut, closed: false },
                    Window { name: "b".into(), start: 0.05 + cut, end: 0.2, closed: false },
                    Window { name: "c".into(), start: 0.15, end: 0.3, closed: true },
                ];
                sc
            })
            .collect();
        let (outcomes, stats) = metrics_all(LaneWidth::Scalar, &scenarios);
        for width in [LaneWidth::Two, LaneWidth::Four, LaneWidth::Eight] {
            let (o, s) = metrics_all(width, &scenarios);
            prop_assert_eq!(&o, &outcomes, "{:?}", width);
            for (j, (a, b)) in s.iter().zip(&stats).enumerate() {
                prop_assert!(a == b, "{:?}: run {} differs:\n{}\n{}", width, j, a, b);
            }
        }
    }
}

/// Runs whose disturbance and perturbation switch on at different steps (or not at all)
/// share a batch: the paper's nominal and disturbed runs of each controller side by side,
/// with switch-on times that fall between steps, bit for bit the scalar loop's.
#[test]
fn runs_with_different_switch_on_times_share_a_batch() {
    let base = base("paper.toml");
    let scenarios: Vec<Scenario> = [[0.1004, 0.2], [0.15, 0.0506], [0.1, 0.1]]
        .iter()
        .map(|&starts| {
            let s = Sample {
                factors: [1.0; 6],
                scale: 1.0,
                starts,
                v0: [0.0; 4],
                bound: 1e3,
                gain: 1.0,
            };
            scenario(&base, &s, 0.0)
        })
        .collect();
    // By controller kind, nominal beside disturbed, across the three scenarios.
    let mut jobs: Vec<(&Scenario, usize)> = Vec::new();
    for kind in ["pid", "pbc", "apbc"] {
        for sc in &scenarios {
            for (i, run) in sc.runs.iter().enumerate() {
                if passim::Controller::name(&run.controller) == kind {
                    jobs.push((sc, i));
                }
            }
        }
    }
    assert!(jobs.iter().any(|(sc, i)| !sc.runs[*i].disturbance) && jobs.iter().any(|(sc, i)| sc.runs[*i].disturbance));
    let trace = |width| {
        let mut traces: Vec<Trace> = jobs.iter().map(|_| Trace::default()).collect();
        (simulate_runs(width, &jobs, &mut traces), traces)
    };
    let (scalar, traces) = trace(LaneWidth::Scalar);
    for width in [LaneWidth::Two, LaneWidth::Four, LaneWidth::Eight] {
        let (o, t) = trace(width);
        assert_eq!(o, scalar, "{width:?}");
        for (j, (a, b)) in t.iter().zip(&traces).enumerate() {
            assert!(a == b, "{width:?}: run {j} differs");
        }
    }
}
