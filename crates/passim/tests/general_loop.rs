//! The general closed loop ([`DynSimulation`], any robot behind `RobotModel`) against the
//! paper's fixed-size loop ([`passim::Simulation`]):
//!
//! - on the paper's own models it reproduces every record of every run (continuous and
//!   sampled control, nominal, disturbed, perturbed and with a payload) bit for bit: both loops evaluate
//!   the time inputs with the same functions (`sim/signal.rs`);
//! - `robots/paper-rigid.urdf` run through `scenarios/paper-rigid.toml` gives the `rigid`
//!   model's trajectories to 1e-9.

use std::path::PathBuf;

use passim::model::urdf;
use passim::model::urdf::UrdfOptions;
use passim::nalgebra::DVector;
use passim::sim::{DynInitial, DynPlant, DynReference, JointDisturbance};
use passim::{DynController, DynRecord, DynSimulation, Record, RobotModel, Scenario, Status};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn scenario(file: &str, horizon: f64) -> Scenario {
    let path = repo().join("scenarios").join(file);
    let mut sc = Scenario::from_toml(&std::fs::read_to_string(&path).unwrap(), file).unwrap();
    sc.simulation.horizon = horizon;
    sc
}

fn fast_records(sc: &Scenario, i: usize) -> Vec<Record> {
    let mut out = Vec::new();
    let outcome = sc.simulate(i, &mut |r: &Record| out.push(*r));
    assert_eq!(outcome.status, Status::Completed, "run {}", sc.runs[i].name);
    out
}

fn general_records<M>(
    sc: &Scenario,
    i: usize,
    plant: &DynPlant<M>,
    nominal: passim::control::laws::VectorP<M>,
    controller: &DynController,
) -> Vec<DynRecord>
where
    M: RobotModel + Clone + std::fmt::Debug,
    passim::nalgebra::DefaultAllocator: passim::nalgebra::allocator::Allocator<M::N>
        + passim::nalgebra::allocator::Allocator<M::P>
        + passim::nalgebra::allocator::Allocator<M::N, M::N>
        + passim::nalgebra::allocator::Allocator<M::N, M::P>
        + passim::nalgebra::allocator::Allocator<M::P, M::N>,
{
    let reference = DynReference::from_paper(&sc.reference);
    let sim = DynSimulation {
        plant,
        nominal,
        reference: &reference,
        controller,
        initial: DynInitial::from_paper(&sc.initial_state()),
        settings: sc.settings(),
    };
    let mut out = Vec::new();
    let outcome = sim.run(&mut |r: &DynRecord| out.push(r.clone())).unwrap();
    assert_eq!(outcome.status, Status::Completed, "run {}", sc.runs[i].name);
    out
}

/// Within `tol` (relative, absolute below 1); `tol = 0`: the same bits.
fn close(what: &str, t: f64, got: &[f64], want: &[f64], tol: f64) {
    assert_eq!(got.len(), want.len(), "{what} at t = {t}");
    for (k, (g, w)) in got.iter().zip(want).enumerate() {
        assert!(
            if tol == 0.0 {
                g.to_bits() == w.to_bits()
            } else {
                (g - w).abs() <= tol * w.abs().max(1.0)
            },
            "{what}[{k}] at t = {t}: general {g} vs fast {w} (diff {:e})",
            g - w
        );
    }
}

fn compare(run: &str, fast: &[Record], general: &[DynRecord], tol: f64, estimates: bool) {
    assert_eq!(fast.len(), general.len(), "run {run}: number of records");
    for (f, g) in fast.iter().zip(general) {
        assert_eq!(f.t, g.t, "run {run}: record times");
        let what = |w: &str| format!("{run}: {w}");
        // The paper's q = [x, y, θ, θ1, θ2]; the general q = [x, y, θ, η…] (wheels too).
        close(&what("x, y, θ"), f.t, &g.q.as_slice()[..3], &f.q.as_slice()[..3], tol);
        close(&what("q's η"), f.t, &g.q.as_slice()[3..], g.eta.as_slice(), 0.0);
        close(&what("η"), f.t, g.eta.as_slice(), f.eta.as_slice(), tol);
        close(&what("η_d"), f.t, g.eta_d.as_slice(), f.eta_d.as_slice(), tol);
        close(&what("v"), f.t, g.v.as_slice(), f.v.as_slice(), tol);
        close(&what("τ"), f.t, g.tau.as_slice(), f.tau.as_slice(), tol);
        close(&what("τ_dist"), f.t, g.tau_dist.as_slice(), f.tau_dist.as_slice(), tol);
        close(&what("effort"), f.t, &[g.effort], &[f.effort], tol);
        assert_eq!(g.s.is_some(), f.diagnostics.s.is_some(), "{run}: s");
        if let (Some(gs), Some(fs)) = (&g.s, &f.diagnostics.s) {
            close(&what("s"), f.t, gs.as_slice(), fs.as_slice(), tol);
        }
        assert_eq!(g.tau_hat.is_some(), f.diagnostics.tau_hat.is_some(), "{run}: τ̂");
        if let (Some(gt), Some(ft)) = (&g.tau_hat, &f.diagnostics.tau_hat) {
            close(&what("τ̂_p"), f.t, gt.as_slice(), ft.as_slice(), tol);
        }
        if estimates {
            close(&what("α"), f.t, g.alpha.as_slice(), f.alpha.as_slice(), tol);
            if let (Some(ga), Some(fa)) = (&g.alpha_hat, &f.diagnostics.alpha_hat) {
                close(&what("α̂"), f.t, ga.as_slice(), fa.as_slice(), tol);
            }
            match (g.lyapunov, f.lyapunov) {
                (Some(a), Some(b)) => close(&what("Lyapunov"), f.t, &[a], &[b], tol),
                (a, b) => assert_eq!(a.is_some(), b.is_some(), "{run}: Lyapunov"),
            }
        }
    }
}

/// Every run of `file` through both loops on the scenario's own model: the same bits.
fn paper_model_reproduced(file: &str, sample_period: f64) {
    // Past the disturbance's and perturbation's onset at 10 s.
    let mut sc = scenario(file, 10.5);
    sc.simulation.sample_period = sample_period;
    for i in 0..sc.runs.len() {
        let plant = sc.plant(&sc.runs[i]);
        let general_plant = DynPlant::from_paper(&plant);
        let controller = DynController::from_paper(&sc.runs[i].controller);
        let fast = fast_records(&sc, i);
        let general = general_records(&sc, i, &general_plant, sc.model.params.alpha(), &controller);
        compare(&sc.runs[i].name, &fast, &general, 0.0, true);
    }
}

#[test]
fn the_general_loop_reproduces_the_paper_loop_on_the_paper_model() {
    paper_model_reproduced("paper.toml", 0.0);
}

#[test]
fn the_general_loop_reproduces_the_paper_loop_on_the_rigid_model_with_sampled_control() {
    paper_model_reproduced("paper-rigid.toml", 0.005);
}

#[test]
fn the_general_loop_reproduces_the_paper_loop_with_a_payload() {
    paper_model_reproduced("rigid-payload.toml", 0.0);
}

/// `robots/paper-rigid.urdf` through `scenarios/paper-rigid.toml`: the URDF path's
/// trajectories equal the `rigid` model's to 1e-9 for every run whose inputs are written
/// per coordinate (the controllers, the external torques). The adaptation of `α̂` and the
/// parameter perturbation act on `α`, which the URDF writes as 10 parameters per body and
/// the `rigid` model as 7 (`docs/model.md`): there the adaptive law itself differs
/// (`Γ_α Yᵀ s` in another basis), so the adaptive runs here adapt the disturbance estimate
/// only, and the disturbed runs apply the external torques only.
#[test]
fn paper_rigid_urdf_follows_the_rigid_model_through_its_scenario() {
    let mut sc = scenario("paper-rigid.toml", 10.5);
    let robot = urdf::load(&repo().join("robots/paper-rigid.urdf"), &UrdfOptions::default()).unwrap();
    let mut checked = 0;
    for i in 0..sc.runs.len() {
        sc.runs[i].perturbation = false;
        if let passim::AnyController::Apbc(c) = &mut sc.runs[i].controller {
            c.adapt_parameters = false;
        }
        let fast = fast_records(&sc, i);
        let plant = sc.plant(&sc.runs[i]);
        let general_plant = DynPlant {
            robot: robot.clone(),
            alpha: robot.parameters(),
            disturbance: plant.disturbance.as_ref().map(|d| JointDisturbance {
                start: d.start,
                scale: d.scale,
                channels: d.channels().iter().map(|c| c.1.to_vec()).collect(),
            }),
            perturbation: None,
            steps: Vec::new(),
            actuators: None,
            friction: None,
            sensors: None,
            stops: None,
        };
        let mut controller = DynController::from_paper(&sc.runs[i].controller);
        if let DynController::Apbc { gamma_alpha, .. } = &mut controller {
            *gamma_alpha = vec![0.0; robot.n_params()];
        }
        let nominal: DVector<f64> = robot.parameters();
        let general = general_records(&sc, i, &general_plant, nominal, &controller);
        compare(&sc.runs[i].name, &fast, &general, 1e-9, false);
        checked += 1;
    }
    assert_eq!(checked, 6);
}
