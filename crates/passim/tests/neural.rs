//! The neural controllers (`apbc-rbf`, `rbf`) on the paper's robot, from
//! `scenarios/neural.toml` cut short: deterministic across repeats and threads, the
//! network's records and bounds, and what the network buys against APBC under friction.

use passim::{Controller, MetricsObserver, Record, Scenario, Status, Window};

fn neural(horizon: f64) -> Scenario {
    let text = include_str!("../../../scenarios/neural.toml");
    let mut sc = Scenario::from_toml(text, "neural.toml").expect("neural.toml is valid");
    sc.simulation.horizon = horizon;
    sc.metrics.windows = vec![Window {
        name: "late".into(),
        start: 0.5 * horizon,
        end: horizon,
        closed: true,
    }];
    sc.figures.clear();
    sc
}

fn records(sc: &Scenario, name: &str) -> (Vec<Record>, Status) {
    let mut out = Vec::new();
    let outcome = sc.simulate(sc.run_index(name).expect("run"), &mut |r: &Record| out.push(*r));
    (out, outcome.status)
}

fn worst_late_rms(sc: &Scenario, name: &str) -> f64 {
    let mut m = MetricsObserver::new(&sc.metrics.windows);
    let outcome = sc.simulate(sc.run_index(name).expect("run"), &mut m);
    assert_eq!(outcome.status, Status::Completed, "{name}");
    m.stats()[0].rms.iter().copied().fold(0.0, f64::max)
}

#[test]
fn a_neural_run_is_the_same_across_repeats_and_threads() {
    let sc = neural(2.0);
    for name in ["apbc-rbf", "rbf", "apbc-rbf-noisy-emod"] {
        let (a, sa) = records(&sc, name);
        let (b, _) = records(&sc, name);
        let sc2 = sc.clone();
        let c = std::thread::spawn(move || records(&sc2, name).0).join().unwrap();
        assert_eq!(sa, Status::Completed, "{name}");
        assert_eq!(a.len(), b.len());
        for ((x, y), z) in a.iter().zip(&b).zip(&c) {
            // Bit for bit: every number of the record.
            assert_eq!(
                passim::study::table::values(x),
                passim::study::table::values(y),
                "{name} at {}",
                x.t
            );
            assert_eq!(
                passim::study::table::values(x),
                passim::study::table::values(z),
                "{name} at {}",
                x.t
            );
        }
    }
}

#[test]
fn neural_records_carry_the_weight_norm_and_the_network_torque() {
    let sc = neural(1.0);
    let (recs, _) = records(&sc, "apbc-rbf");
    let cols = passim::study::table::columns(recs.first());
    for c in [
        "rbf_weight_norm",
        "rbf_tau_r",
        "rbf_tau_l",
        "rbf_tau_1",
        "rbf_tau_2",
        "alpha_hat_m_p",
        "tau_hat_2",
    ] {
        assert!(cols.contains(&c.to_string()), "{c} in {cols:?}");
    }
    assert!(!cols.contains(&"lyapunov".to_string()));
    assert_eq!(passim::study::table::values(&recs[0]).len(), cols.len());
    // The weights start at zero and learn.
    let first = recs[0].diagnostics.rbf_weight_norm.unwrap();
    let last = recs.last().unwrap().diagnostics.rbf_weight_norm.unwrap();
    assert_eq!(first, 0.0);
    assert!(last > 0.0);
    // The network's torque is part of the command: with the same α̂, τ̂_p and s, APBC's
    // torque plus Ŵᵀφ (checked on the first record, where every estimate is at its start).
    let (apbc, _) = records(&sc, "apbc");
    let (r0, a0) = (&recs[0], &apbc[0]);
    let nn = r0.diagnostics.rbf_tau.unwrap();
    approx::assert_relative_eq!(r0.tau, a0.tau + nn, epsilon = 1e-9);
    // The model-free network does not expose α̂ or τ̂_p.
    let (rbf, _) = records(&sc, "rbf");
    assert!(rbf[0].diagnostics.alpha_hat.is_none() && rbf[0].diagnostics.tau_hat.is_none());
}

#[test]
fn the_projection_keeps_the_weights_in_their_ball() {
    let sc = neural(5.0);
    let name = "apbc-rbf-noisy-projection";
    let i = sc.run_index(name).unwrap();
    let w_max = match &sc.runs[i].controller {
        passim::AnyController::ApbcRbf(c) => match &c.network.robust {
            Some(passim::control::NetworkRobust::Projection { w_max }) => *w_max,
            other => panic!("{other:?}"),
        },
        other => panic!("{other:?}"),
    };
    let (recs, status) = records(&sc, name);
    assert_eq!(status, Status::Completed);
    let max = recs
        .iter()
        .map(|r| r.diagnostics.rbf_weight_norm.unwrap())
        .fold(0.0, f64::max);
    assert!(max <= w_max * (1.0 + 1e-12), "{max} > {w_max}");
}

#[test]
fn the_network_halves_apbcs_error_under_friction() {
    // 40 s, the late window 20-40 s: the network has learnt the arm's friction, which the
    // constant τ̂_p cannot follow.
    let sc = neural(40.0);
    let apbc = worst_late_rms(&sc, "apbc");
    let neural = worst_late_rms(&sc, "apbc-rbf");
    assert!(neural < 0.5 * apbc, "apbc-rbf {neural} against apbc {apbc}");
}

#[test]
fn neural_controllers_run_on_the_general_loop_not_the_lanes() {
    let sc = neural(1.0);
    for (i, r) in sc.runs.iter().enumerate() {
        let neural = r.controller.network().is_some();
        if neural {
            assert!(!passim::sim::batchable(&sc, i), "{}", r.name);
        }
        let geometry = sc.robot().geometry;
        assert_eq!(
            r.controller.general(&sc.reference, &geometry, 1.0).is_some(),
            neural,
            "{}",
            r.name
        );
    }
}

/// `scenarios/tiago-neural.toml` with `edit` applied to its text and its horizon cut to
/// `horizon`.
fn tiago(horizon: f64, edit: impl Fn(String) -> String) -> Result<passim::UrdfScenario, passim::ScenarioError> {
    let path = std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/tiago-neural.toml"
    ));
    let mut t: toml::Table = edit(std::fs::read_to_string(path).unwrap()).parse().unwrap();
    // The horizon cut short, with one window, the payload at its middle and no figures.
    t["simulation"]["horizon"] = toml::Value::Float(horizon);
    let window: toml::Table = format!("w = [{{ name = \"all\", start = 0.0, end = {horizon:?}, closed = true }}]")
        .parse()
        .unwrap();
    t["metrics"]["windows"] = window["w"].clone();
    t["payload"][0]["start"] = toml::Value::Float(0.5 * horizon);
    t.remove("figure");
    passim::UrdfScenario::from_toml(
        &toml::to_string(&t).unwrap(),
        "tiago-neural.toml",
        path.parent().unwrap(),
    )
}

#[test]
fn a_urdf_robot_takes_the_network_on_named_joints() {
    let sc = tiago(0.5, |t| t).unwrap();
    let i = sc.run_index("apbc-rbf").unwrap();
    let net = sc.controllers[i].network().expect("a network");
    let names = sc.robot.coordinates();
    let joints: Vec<&str> = net.joints().iter().map(|&j| names[j].as_str()).collect();
    assert_eq!(joints, ["arm_1_joint", "arm_2_joint", "arm_3_joint", "arm_4_joint"]);
    let mut recs: Vec<passim::DynRecord> = Vec::new();
    let outcome = sc
        .simulate(i, &mut |r: &passim::DynRecord| recs.push(r.clone()))
        .unwrap();
    assert_eq!(outcome.status, Status::Completed);
    let last = recs.last().unwrap();
    assert!(last.rbf_weight_norm.unwrap() > 0.0);
    let tau = last.rbf_tau.as_ref().unwrap();
    // The network's torque is zero on the joints without a network.
    for (j, name) in names.iter().enumerate() {
        if !joints.contains(&name.as_str()) {
            assert_eq!(tau[j], 0.0, "{name}");
        }
    }
    let cols = passim::study::table::dyn_columns(names, &sc.robot.parameter_names(), Some(last));
    assert!(cols.contains(&"rbf_tau_arm_1_joint".to_string()) && cols.contains(&"rbf_weight_norm".to_string()));
}

#[test]
fn a_urdf_network_on_an_unknown_joint_is_refused_by_name() {
    let e = tiago(0.5, |t| t.replacen("\"arm_4_joint\"] }", "\"elbow_joint\"] }", 1))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("run[2].controller.network.joints") && e.contains("elbow_joint"),
        "{e}"
    );
    assert!(e.contains("arm_1_joint"), "{e}");
}
