//! The general closed loop with Dormand–Prince 5(4) (`integrator = "dopri5"`):
//!
//! - on the paper's models it gives the paper loop's dopri5 records (same output times,
//!   the same records at the same output times) to 1e-6 relative, on every run past the
//!   disturbance's and the perturbation's onset (a breakpoint both loops land on);
//! - on TIAGo (`scenarios/tiago.toml`, the payload attached inside the run) dopri5 at
//!   rtol 1e-10 agrees with RK4 at a step of 0.25 ms to 1e-8 on every joint and 1e-5 on
//!   every rate, and it lands a step on the payload's attachment;
//! - sampled-data control with dopri5 is refused (a held output needs RK4's step grid).

use std::path::PathBuf;

use passim::sim::{DynInitial, DynPlant, DynReference, DynStepPoint, LoopError};
use passim::study::{DynMetricsObserver, IntegratorName};
use passim::{DynController, DynObserver, DynRecord, DynSimulation, Record, Scenario, Status, UrdfScenario};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn close(what: &str, t: f64, got: &[f64], want: &[f64], tol: f64) -> f64 {
    assert_eq!(got.len(), want.len(), "{what} at t = {t}");
    let mut worst = 0.0f64;
    for (k, (g, w)) in got.iter().zip(want).enumerate() {
        let d = (g - w).abs() / w.abs().max(1.0);
        worst = worst.max(d);
        assert!(d <= tol, "{what}[{k}] at t = {t}: {g} vs {w} (diff {:e})", g - w);
    }
    worst
}

/// Largest difference of the two loops' dopri5 records (rtol 1e-9, atol 1e-12), relative
/// to max(1, |value|): both follow the same trajectory within their tolerances.
const TOL_PAPER: f64 = 1e-6;

/// Every run of `file` with dopri5 through both loops, over `horizon`.
fn paper_dopri5_reproduced(file: &str, horizon: f64) {
    let text = std::fs::read_to_string(repo().join("scenarios").join(file)).unwrap();
    let mut sc = Scenario::from_toml(&text, file).unwrap();
    sc.simulation.horizon = horizon;
    sc.simulation.integrator = IntegratorName::Dopri5;
    sc.simulation.sample_period = 0.0;
    let mut worst = 0.0f64;
    for i in 0..sc.runs.len() {
        let name = &sc.runs[i].name;
        let mut fast: Vec<Record> = Vec::new();
        let fast_outcome = sc.simulate(i, &mut |r: &Record| fast.push(*r));
        assert_eq!(fast_outcome.status, Status::Completed, "{name}");
        let plant = DynPlant::from_paper(&sc.plant(&sc.runs[i]));
        let controller = DynController::from_paper(&sc.runs[i].controller);
        let reference = DynReference::from_paper(&sc.reference);
        let sim = DynSimulation {
            plant: &plant,
            nominal: sc.model.params.alpha(),
            reference: &reference,
            controller: &controller,
            initial: DynInitial::from_paper(&sc.initial_state()),
            settings: sc.settings(),
        };
        let mut general: Vec<DynRecord> = Vec::new();
        let outcome = sim.run(&mut |r: &DynRecord| general.push(r.clone())).unwrap();
        assert_eq!(outcome.status, Status::Completed, "{name}");
        // Not the same steps: the paper loop's state has room for the largest controller
        // state (zeros in the error norm's average), so the two take steps of their own.
        assert!(outcome.steps > 100, "{name}: {} steps", outcome.steps);
        let ratio = outcome.steps as f64 / fast_outcome.steps as f64;
        assert!(
            (0.8..1.25).contains(&ratio),
            "{name}: {} vs {} steps",
            outcome.steps,
            fast_outcome.steps
        );
        assert_eq!(general.len(), fast.len(), "{name}: records");
        for (g, f) in general.iter().zip(&fast) {
            assert_eq!(g.t, f.t, "{name}: output times");
            let tol = TOL_PAPER;
            worst = worst.max(close(
                &format!("{name}: η"),
                f.t,
                g.eta.as_slice(),
                f.eta.as_slice(),
                tol,
            ));
            worst = worst.max(close(&format!("{name}: v"), f.t, g.v.as_slice(), f.v.as_slice(), tol));
            worst = worst.max(close(
                &format!("{name}: τ"),
                f.t,
                g.tau.as_slice(),
                f.tau.as_slice(),
                tol,
            ));
            worst = worst.max(close(
                &format!("{name}: x, y, θ"),
                f.t,
                &g.q.as_slice()[..3],
                &f.q.as_slice()[..3],
                tol,
            ));
            if let (Some(ga), Some(fa)) = (&g.alpha_hat, &f.diagnostics.alpha_hat) {
                worst = worst.max(close(&format!("{name}: α̂"), f.t, ga.as_slice(), fa.as_slice(), tol));
            }
        }
    }
    eprintln!("{file}: largest relative difference of the two loops' dopri5 records {worst:e}");
}

#[test]
fn dopri5_in_the_general_loop_reproduces_the_paper_loop_on_the_paper_model() {
    paper_dopri5_reproduced("paper.toml", 10.5);
}

#[test]
fn dopri5_in_the_general_loop_reproduces_the_paper_loop_on_the_rigid_model() {
    paper_dopri5_reproduced("paper-rigid.toml", 10.5);
}

/// Records and step times of a URDF run.
#[derive(Default)]
struct Trace {
    records: Vec<DynRecord>,
    steps: Vec<f64>,
}

impl DynObserver for Trace {
    fn observe(&mut self, r: &DynRecord) {
        self.records.push(r.clone());
    }
    fn observe_step(&mut self, p: &DynStepPoint<'_>) {
        self.steps.push(p.t);
    }
}

/// `[simulation]` of a scenario's TOML.
fn sim(t: &mut toml::Table) -> &mut toml::Table {
    t["simulation"].as_table_mut().unwrap()
}

fn short_tiago(edit: impl Fn(&mut toml::Table)) -> UrdfScenario {
    let text = std::fs::read_to_string(repo().join("scenarios/tiago.toml")).unwrap();
    let mut t: toml::Table = toml::from_str(&text).unwrap();
    sim(&mut t).insert("horizon".into(), 0.2.into());
    sim(&mut t).insert("output_interval".into(), 0.01.into());
    // Not on a multiple of dopri5's output interval or of any RK4 step it could take.
    t["payload"][0]["start"] = 0.1.into();
    t["metrics"]["windows"] = toml::Value::Array(Vec::new());
    t.remove("report");
    edit(&mut t);
    UrdfScenario::from_toml(
        &toml::to_string(&t).unwrap(),
        "tiago-short.toml",
        &repo().join("scenarios"),
    )
    .unwrap()
}

/// Tolerances of dopri5 (rtol 1e-10) against RK4 at 0.25 ms on TIAGo, relative to
/// max(1, |value|): joint positions, and rates (the light wrist joints' rates jump when the
/// payload is attached, where RK4's error at 0.25 ms is largest).
const TOL_ETA: f64 = 1e-8;
const TOL_V: f64 = 1e-5;

#[test]
fn dopri5_on_tiago_agrees_with_rk4_at_a_small_step() {
    let rk4 = short_tiago(|t| {
        sim(t).insert("step".into(), 0.00025.into());
    });
    let dopri5 = short_tiago(|t| {
        sim(t).insert("integrator".into(), "dopri5".into());
        sim(t).insert("rtol".into(), 1e-10.into());
        sim(t).insert("atol".into(), 1e-12.into());
    });
    let mut worst = 0.0f64;
    let mut worst_v = 0.0f64;
    // pid-payload, apbc-payload.
    for run in [4, 6] {
        let name = &rk4.file.runs[run].name;
        let (mut a, mut b) = (Trace::default(), Trace::default());
        let oa = rk4.simulate(run, &mut a).unwrap();
        let ob = dopri5.simulate(run, &mut b).unwrap();
        assert_eq!(oa.status, Status::Completed, "{name} rk4");
        assert_eq!(ob.status, Status::Completed, "{name} dopri5");
        assert_eq!(oa.steps, 800, "{name}");
        assert!(
            ob.steps > 10 && ob.steps < 800,
            "{name}: dopri5 took {} steps",
            ob.steps
        );
        // A step ends on the payload's attachment (a breakpoint).
        assert!(b.steps.contains(&0.1), "{name}: no step ends at 0.1 s");
        assert_eq!(a.records.len(), 21, "{name}");
        assert_eq!(b.records.len(), 21, "{name}");
        for (x, y) in a.records.iter().zip(&b.records) {
            assert!((x.t - y.t).abs() < 1e-12, "{name}: {} vs {}", x.t, y.t);
            worst = worst.max(close(
                &format!("{name}: η"),
                x.t,
                y.eta.as_slice(),
                x.eta.as_slice(),
                TOL_ETA,
            ));
            worst_v = worst_v.max(close(&format!("{name}: v"), x.t, y.v.as_slice(), x.v.as_slice(), TOL_V));
            assert_eq!(x.alpha, y.alpha, "{name}: the payload at t = {}", x.t);
        }
        // The payload acted: the mass of its body grew by 1.5 kg by the end.
        let first = &b.records[0];
        let last = b.records.last().unwrap();
        let grew: f64 = last.alpha.iter().zip(first.alpha.iter()).map(|(l, f)| l - f).sum();
        assert!(grew > 1.5, "{name}: α grew by {grew}");
    }
    eprintln!("TIAGo: largest difference of dopri5 (rtol 1e-10) and RK4 (0.25 ms): η {worst:e}, v {worst_v:e}");
}

#[test]
fn dopri5_runs_the_metrics_over_its_steps() {
    let sc = short_tiago(|t| {
        sim(t).insert("integrator".into(), "dopri5".into());
        let w: toml::Table = toml::from_str("w = [{ name = \"all\", start = 0.0, end = 0.2, closed = true }]").unwrap();
        t["metrics"]["windows"] = w["w"].clone();
    });
    let mut m = DynMetricsObserver::new(&sc.file.metrics.windows, sc.robot.n());
    let outcome = sc.simulate(6, &mut m).unwrap();
    assert_eq!(outcome.status, Status::Completed);
    let stats = m.stats();
    assert_eq!(stats[0].steps, outcome.steps + 1);
    assert!((stats[0].covered - 0.2).abs() < 1e-12, "{}", stats[0].covered);
    assert!(stats[0].rms.iter().all(|e| e.is_finite() && *e > 0.0));
}

#[test]
fn sampled_control_with_dopri5_is_refused() {
    let text = std::fs::read_to_string(repo().join("scenarios/tiago.toml")).unwrap();
    let mut t: toml::Table = toml::from_str(&text).unwrap();
    sim(&mut t).insert("integrator".into(), "dopri5".into());
    sim(&mut t).insert("sample_period".into(), 0.005.into());
    let e = UrdfScenario::from_toml(&toml::to_string(&t).unwrap(), "t.toml", &repo().join("scenarios"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("t.toml") && e.contains("simulation.sample_period") && e.contains("sampled-data control needs rk4"),
        "{e}"
    );
    sim(&mut t).insert("sample_period".into(), 0.0.into());
    sim(&mut t).insert("rtol".into(), (-1.0).into());
    let e = UrdfScenario::from_toml(&toml::to_string(&t).unwrap(), "t.toml", &repo().join("scenarios"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("simulation.rtol") && e.contains("> 0"), "{e}");
    // The loop itself refuses it too, for callers that build it by hand.
    let sc = short_tiago(|t| {
        sim(t).insert("integrator".into(), "dopri5".into());
    });
    let plant = sc.plant(0);
    let mut settings = sc.settings();
    settings.sample_period = Some(0.005);
    let sim = DynSimulation {
        plant: &plant,
        nominal: sc.robot.parameters(),
        reference: &sc.reference,
        controller: &sc.controllers[0],
        initial: sc.initial.clone(),
        settings,
    };
    assert_eq!(sim.run(&mut |_: &DynRecord| {}).unwrap_err(), LoopError::SampledDopri5);
}
