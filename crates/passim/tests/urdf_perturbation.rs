//! `[perturbation]` in URDF scenarios: the paper's time-varying plant parameters (eqs.
//! 52–53) on any robot. A perturbation of constant harmonics (`wave = "cos"`, frequency
//! 0) is a step of the parameters: it must give the trajectory of the payload whose 10
//! parameters it adds; a harmonic perturbation changes the run only from its `start` on;
//! bad names and empty perturbations are refused at load.

use std::path::PathBuf;

use passim::{DynRecord, Status, UrdfScenario};

fn tiago_text() -> (toml::Table, PathBuf) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/tiago.toml");
    let mut t: toml::Table = toml::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    // A short horizon; the payload (1.5 kg on arm_7_link) attached at 0.1 s.
    t["simulation"]["horizon"] = 0.3.into();
    t["payload"][0]["start"] = 0.1.into();
    let w: toml::Table = r#"w = [{ name = "all", start = 0.0, end = 0.3, closed = true }]"#
        .parse()
        .unwrap();
    t["metrics"]["windows"] = w["w"].clone();
    t.remove("figure");
    t.remove("report");
    (t, path.parent().unwrap().to_path_buf())
}

fn load(t: &toml::Table, dir: &std::path::Path) -> Result<UrdfScenario, passim::ScenarioError> {
    UrdfScenario::from_toml(&toml::to_string(t).unwrap(), "tiago.toml", dir)
}

fn records(sc: &UrdfScenario, run: &str) -> Vec<DynRecord> {
    let index = sc.run_index(run).unwrap();
    let mut out = Vec::new();
    let outcome = sc.simulate(index, &mut |r: &DynRecord| out.push(r.clone())).unwrap();
    assert_eq!(outcome.status, Status::Completed, "{run}");
    out
}

/// `[perturbation]` on arm_7_link with one constant harmonic per parameter, the values of
/// `delta` (its 10 parameters), from `start`.
fn constant_perturbation(delta: &[f64], start: f64) -> toml::Value {
    let mut params = toml::Table::new();
    // The parameter names of docs/scenario.md, in the order of a body's 10 parameters.
    let names = ["m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz"];
    for (name, d) in names.iter().zip(delta) {
        if *d != 0.0 {
            let h: toml::Table = format!("h = {{ amplitude = {d:?}, frequency = 0.0, wave = \"cos\" }}")
                .parse()
                .unwrap();
            params.insert(name.to_string(), toml::Value::Array(vec![h["h"].clone()]));
        }
    }
    let mut bodies = toml::Table::new();
    bodies.insert("arm_7_link".into(), toml::Value::Table(params));
    let mut q = toml::Table::new();
    q.insert("start".into(), start.into());
    q.insert("bodies".into(), toml::Value::Table(bodies));
    toml::Value::Table(q)
}

#[test]
fn a_constant_perturbation_is_the_payload_it_adds() {
    let (mut t, dir) = tiago_text();
    let base = load(&t, &dir).unwrap();
    let b = base.robot.bodies().position(|n| n == "arm_7_link").unwrap();
    let delta = base.payload_steps[0].delta[b * 10..(b + 1) * 10].to_vec();
    assert!(
        delta[0] == 1.5 && delta.iter().filter(|d| **d != 0.0).count() >= 2,
        "{delta:?}"
    );
    t.insert("perturbation".into(), constant_perturbation(&delta, 0.1));
    // A copy of apbc-payload with the perturbation instead of the payload.
    let runs = t["run"].as_array_mut().unwrap();
    let mut run = runs
        .iter()
        .find(|r| r["name"].as_str() == Some("apbc-payload"))
        .unwrap()
        .clone();
    run["name"] = "apbc-perturbed".into();
    run["payload"] = false.into();
    run.as_table_mut().unwrap().insert("perturbation".into(), true.into());
    runs.push(run);
    let sc = load(&t, &dir).unwrap();
    let (payload, perturbed) = (records(&sc, "apbc-payload"), records(&sc, "apbc-perturbed"));
    let nominal = records(&sc, "apbc-nominal");
    assert_eq!(payload.len(), perturbed.len());
    let mut moved = 0.0f64;
    for ((a, b), c) in payload.iter().zip(&perturbed).zip(&nominal) {
        for i in 0..a.eta.len() {
            let scale = 1.0 + a.eta[i].abs();
            assert!(
                (a.eta[i] - b.eta[i]).abs() <= 1e-12 * scale,
                "t = {}: eta[{i}] {} vs {}",
                a.t,
                a.eta[i],
                b.eta[i]
            );
            assert!(
                (a.tau[i] - b.tau[i]).abs() <= 1e-9 * (1.0 + a.tau[i].abs()),
                "t = {}: tau[{i}]",
                a.t
            );
            moved = moved.max((a.tau[i] - c.tau[i]).abs());
        }
    }
    // The payload does something to the run (so the comparison above can fail).
    assert!(moved > 1e-3, "the payload changes the torques by {moved}");
}

#[test]
fn a_harmonic_perturbation_acts_from_its_start_only() {
    let (mut t, dir) = tiago_text();
    let q: toml::Table = r#"q = { start = 0.15, bodies = { arm_7_link = { m = [{ amplitude = 0.05, frequency = 20.0 }], Izz = [{ amplitude = 1.0e-4, frequency = 5.0, phase = 0.3 }] }, arm_4_link = { mcx = [{ amplitude = 0.01, frequency = 3.0, wave = "cos" }] } } }"#
        .parse()
        .unwrap();
    t.insert("perturbation".into(), q["q"].clone());
    let runs = t["run"].as_array_mut().unwrap();
    let mut run = runs
        .iter()
        .find(|r| r["name"].as_str() == Some("pbc-nominal"))
        .unwrap()
        .clone();
    run["name"] = "pbc-perturbed".into();
    run.as_table_mut().unwrap().insert("perturbation".into(), true.into());
    runs.push(run);
    let sc = load(&t, &dir).unwrap();
    let (plain, perturbed) = (records(&sc, "pbc-nominal"), records(&sc, "pbc-perturbed"));
    for (a, b) in plain.iter().zip(&perturbed) {
        let same = a.eta == b.eta && a.v == b.v && a.tau == b.tau;
        if a.t < 0.149 {
            assert!(same, "t = {}: the perturbation acts before its start", a.t);
        } else if a.t >= 0.2 {
            assert!(!same, "t = {}: the perturbation does not act", a.t);
        }
    }
}

#[test]
fn bad_perturbations_are_refused_with_the_key() {
    let (t, dir) = tiago_text();
    let with = |q: &str, flag: bool| {
        let mut t = t.clone();
        if !q.is_empty() {
            let v: toml::Table = format!("q = {q}").parse().unwrap();
            t.insert("perturbation".into(), v["q"].clone());
        }
        if flag {
            t["run"][0]
                .as_table_mut()
                .unwrap()
                .insert("perturbation".into(), true.into());
        }
        load(&t, &dir).map(|_| ()).unwrap_err().to_string()
    };
    let e = with(
        "{ bodies = { gripper = { m = [{ amplitude = 1.0, frequency = 1.0 }] } } }",
        true,
    );
    assert!(
        e.contains("perturbation.bodies.gripper") && e.contains("arm_7_link"),
        "{e}"
    );
    let e = with(
        "{ bodies = { arm_7_link = { mass = [{ amplitude = 1.0, frequency = 1.0 }] } } }",
        true,
    );
    assert!(
        e.contains("perturbation.bodies.arm_7_link.mass") && e.contains("mcx"),
        "{e}"
    );
    let e = with(
        "{ bodies = { arm_7_link = { m = [{ amplitude = nan, frequency = 1.0 }] } } }",
        true,
    );
    assert!(e.contains("perturbation.bodies.arm_7_link.m[0].amplitude"), "{e}");
    let e = with("", true);
    assert!(
        e.contains("run.perturbation") && e.contains("at least one harmonic"),
        "{e}"
    );
    let e = with(
        "{ start = 0.1005, bodies = { arm_7_link = { m = [{ amplitude = 1.0, frequency = 1.0 }] } } }",
        true,
    );
    assert!(
        e.contains("perturbation.start") && e.contains("multiple of the step"),
        "{e}"
    );
    let e = with(
        "{ bodies = { arm_7_link = { m = [{ amplitude = 1.0, frequency = 1.0, size = 2 }] } } }",
        false,
    );
    assert!(e.contains("size"), "{e}");
}
