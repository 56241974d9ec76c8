//! Sweeps over a URDF scenario ([`passim::SweepPlan`] of a [`SweepScenario::Urdf`]): key paths by joint name reach the gain
//! of that joint however the file wrote it (a table with `"*"`, one number, an array),
//! body factors and payload masses; the expanded base is the same scenario; keys that do
//! not exist and values that make the scenario invalid are refused with the sweep file,
//! the key and what is allowed; the shipped `tiago-robustness.toml` plans and reaches what
//! its runs simulate.

use std::path::PathBuf;

use passim::study::SweepScenario;
use passim::{DynController, Sweep, SweepError, SweepPlan, UrdfScenario};

fn scenarios() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios")
}

fn tiago() -> UrdfScenario {
    UrdfScenario::load(&scenarios().join("tiago.toml")).unwrap()
}

fn sweep(vary: &str) -> Sweep {
    let text = format!(
        "scenario = \"tiago.toml\"\nsamples = 1\nseed = 1\nthreshold = 0.05\nsuccess_window = \"20-30\"\n{vary}"
    );
    Sweep::from_toml(&text, "s.toml").unwrap()
}

fn grid(key: &str, value: f64) -> String {
    format!("[[vary]]\nkey = \"{key}\"\ndistribution = \"grid\"\nvalues = [{value:?}]\n")
}

fn plan(vary: &str) -> Result<SweepPlan, SweepError> {
    plan_of(sweep(vary), tiago(), "tiago.toml")
}

fn plan_of(sweep: Sweep, base: UrdfScenario, file: &str) -> Result<SweepPlan, SweepError> {
    SweepPlan::new(sweep, "s.toml", SweepScenario::Urdf(base), file, &scenarios())
}

/// Sample `k` of `p`, a sweep over a URDF scenario.
fn sample(p: &SweepPlan, k: u64) -> Result<(Vec<f64>, UrdfScenario), SweepError> {
    let (v, sc) = p.scenario(k)?;
    Ok((v, sc.urdf().expect("a URDF scenario").clone()))
}

fn joint(sc: &UrdfScenario, name: &str) -> usize {
    sc.robot.coordinates().iter().position(|n| n == name).unwrap()
}

#[test]
fn the_expanded_base_is_the_same_scenario() {
    let sc = tiago();
    let text = toml::to_string(&sc.expanded_file()).unwrap();
    let back = UrdfScenario::from_toml(&text, "expanded.toml", &scenarios()).unwrap();
    assert_eq!(back.controllers, sc.controllers);
    assert_eq!(back.plant_alpha, sc.plant_alpha);
    assert_eq!(back.initial, sc.initial);
    assert_eq!(back.reference, sc.reference);
    assert_eq!(back.payload_steps, sc.payload_steps);
    // A sample with no change at all is the base too.
    let p = plan(&grid("payload[0].mass", 1.5)).unwrap();
    let (_, s) = sample(&p, 0).unwrap();
    assert_eq!(s.controllers, sc.controllers);
    assert_eq!(s.payload_steps, sc.payload_steps);
}

#[test]
fn a_key_by_joint_name_sets_that_joints_value_only() {
    let base = tiago();
    let arm_7 = joint(&base, "arm_7_joint");
    let torso = joint(&base, "torso_lift_joint");
    // run[6] is apbc-payload (kd1 a table of every joint), run[3] computed torque
    // (kp = 25.0 for all joints, one number in the file), initial.eta has no wheel entry.
    let vary = [
        grid("run[6].controller.kd1.arm_7_joint", 0.5),
        grid("run[3].controller.kp.torso_lift_joint", 40.0),
        grid("run[6].controller.gamma_alpha.m", 3.0),
        grid("initial.eta.wheel_left_joint", 0.25),
        grid("plant.factors.arm_7_link", 2.0),
        grid("payload[0].mass", 3.0),
    ]
    .concat();
    let p = plan(&vary).unwrap();
    let (values, sc) = sample(&p, 0).unwrap();
    assert_eq!(values, vec![0.5, 40.0, 3.0, 0.25, 2.0, 3.0]);
    let (
        DynController::Apbc { kd1, gamma_alpha, .. },
        DynController::Apbc {
            kd1: kd1_0,
            gamma_alpha: ga_0,
            ..
        },
    ) = (&sc.controllers[6], &base.controllers[6])
    else {
        panic!("run 6 is APBC")
    };
    for i in 0..kd1.len() {
        assert_eq!(kd1[i], if i == arm_7 { 0.5 } else { kd1_0[i] }, "kd1[{i}]");
    }
    let DynController::ComputedTorque { kp, .. } = &sc.controllers[3] else {
        panic!("run 3 is computed torque")
    };
    for (i, k) in kp.iter().enumerate() {
        assert_eq!(*k, if i == torso { 40.0 } else { 25.0 }, "kp[{i}]");
    }
    // The mass gain of the adapted body (arm_7_link, the last of 10 parameters' blocks).
    let b = base.robot.bodies().position(|b| b == "arm_7_link").unwrap();
    for (k, (g, g0)) in gamma_alpha.iter().zip(ga_0).enumerate() {
        let want = if k == b * 10 { 3.0 } else { *g0 };
        assert_eq!(*g, want, "gamma_alpha[{k}]");
    }
    assert_eq!(sc.initial.eta[1], 0.25);
    assert_eq!(sc.initial.eta[torso], base.initial.eta[torso]);
    for k in 0..sc.plant_alpha.len() {
        let f = if k / 10 == b { 2.0 } else { 1.0 };
        assert_eq!(sc.plant_alpha[k], f * base.plant_alpha[k], "alpha[{k}]");
    }
    // The payload's mass is the first of its body's parameters.
    assert_eq!(sc.payload_steps[0].delta[b * 10], 3.0);
    // Every other run's controller is untouched.
    for r in [0, 1, 2, 4, 5, 7] {
        assert_eq!(sc.controllers[r], base.controllers[r], "run {r}");
    }
}

#[test]
fn keys_that_do_not_exist_are_refused_with_what_is_there() {
    for (key, needles) in [
        (
            "run[0].controller.kp.arm_9_joint",
            &[
                "vary[0].key",
                "no key `arm_9_joint` in `run[0].controller.kp`",
                "arm_7_joint",
            ][..],
        ),
        (
            "plant.factors.gripper_link",
            &["no key `gripper_link`", "arm_7_link"][..],
        ),
        (
            "payload[1].mass",
            &["index [1] is out of range: `payload` has 1 entries"][..],
        ),
        ("run[0].name", &["is a string", "only numbers can be varied"][..]),
        ("plant.m_p", &["no key `m_p` in `plant` (it has: factors)"][..]),
    ] {
        let e = plan(&grid(key, 1.0)).unwrap_err().to_string();
        assert!(e.starts_with("s.toml: "), "{key}: {e}");
        for n in needles {
            assert!(e.contains(n), "{key}: expected {n:?} in {e}");
        }
        assert_eq!(e.lines().count(), 1, "{e}");
    }
    let e = plan_of(
        Sweep::from_toml(
            "scenario = \"t\"\nsamples = 1\nseed = 1\nthreshold = 1\nsuccess_window = \"15-30\"\nruns = [\"pid\"]\n[[vary]]\nkey = \"payload[0].mass\"\ndistribution = \"grid\"\nvalues = [1.0]\n",
            "s.toml",
        )
        .unwrap(),
        tiago(),
        "tiago.toml",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("success_window") && e.contains("0-10, 5-10, 20-30"), "{e}");
}

#[test]
fn a_value_that_makes_the_scenario_invalid_names_the_sample_and_key() {
    let p = plan(&grid("payload[0].mass", -1.0)).unwrap();
    let e = p.scenario(0).unwrap_err().to_string();
    assert!(
        e.contains("s.toml: sample 0: `payload[0].mass` = -1 (vary[0])") && e.contains("a finite mass > 0"),
        "{e}"
    );
    let p = plan(&grid("run[0].controller.kp.arm_7_joint", 0.0)).unwrap();
    let e = p.scenario(0).unwrap_err().to_string();
    assert!(
        e.contains("`run[0].controller.kp.arm_7_joint` = 0 (vary[0])") && e.contains("> 0"),
        "{e}"
    );
}

#[test]
fn a_sample_changing_the_model_section_reloads_the_robot() {
    let base = tiago();
    let p = plan(&grid("model.gravity", 0.0)).unwrap();
    let (_, sc) = sample(&p, 0).unwrap();
    assert_eq!(sc.file.model.gravity, Some(0.0));
    assert_eq!(base.file.model.gravity, None);
    // The robot of a sample that keeps [model] is the base's.
    let (_, same) = sample(&plan(&grid("model.gravity", 9.81)).unwrap(), 0).unwrap();
    assert_eq!(same.controllers, base.controllers);
    // Without gravity the torso needs no force to hold still: `N` of the prismatic joint
    // is zero, and with gravity it is not.
    let n_of = |sc: &UrdfScenario| {
        let r = &sc.robot;
        let q: Vec<f64> = [0.0, 0.0, 0.0]
            .into_iter()
            .chain(sc.initial.eta.iter().copied())
            .collect();
        let mut ws = r.workspace();
        r.dynamics(&mut ws, &q, &vec![0.0; r.n()]).n[joint(sc, "torso_lift_joint")]
    };
    assert!(n_of(&base).abs() > 1.0, "{}", n_of(&base));
    assert!(n_of(&sc).abs() < 1e-9, "{}", n_of(&sc));
}

#[test]
fn a_run_by_name_is_the_run_by_index() {
    // run[6] is apbc-payload.
    let by_index = plan(&grid("run[6].controller.gamma_alpha.m", 3.0)).unwrap();
    let by_name = plan(&grid("run[apbc-payload].controller.gamma_alpha.m", 3.0)).unwrap();
    assert_eq!(by_name.layout.sweep.vary[0].key, "run[6].controller.gamma_alpha.m");
    assert_eq!(by_name.layout.sweep, by_index.layout.sweep);
    let (_, a) = sample(&by_index, 0).unwrap();
    let (_, b) = sample(&by_name, 0).unwrap();
    assert_eq!(a.controllers, b.controllers);
    let e = plan(&grid("run[apbc-heavy].controller.gamma_alpha.m", 3.0))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("vary[0].key") && e.contains("names no run") && e.contains("apbc-payload"),
        "{e}"
    );
    let only = "runs = [\"pbc-payload\", \"apbc-payload\"]\n";
    let e = plan(&format!("{only}{}", grid("run[0].controller.kp.arm_7_joint", 3.0)))
        .unwrap_err()
        .to_string();
    assert!(e.contains("which this sweep does not simulate"), "{e}");
}

/// The neural and task-space runs' per-joint gains are keys by joint name too (the
/// expanded file writes them as tables of every joint), and the expanded file is the
/// same scenario.
#[test]
fn neural_and_task_space_gains_are_keys_by_joint_name() {
    for (file, window, keys) in [
        (
            "tiago-reach.toml",
            "15-20",
            vec![
                (
                    "run[task-pbc-nominal].controller.kd1.arm_7_joint",
                    "task-pbc-nominal",
                    "arm_7_joint",
                ),
                (
                    "run[task-apbc-payload].controller.gamma_d.arm_2_joint",
                    "task-apbc-payload",
                    "arm_2_joint",
                ),
                (
                    "run[task-kinematic-nominal].controller.kp.arm_1_joint",
                    "task-kinematic-nominal",
                    "arm_1_joint",
                ),
            ],
        ),
        (
            "tiago-neural.toml",
            "40-60",
            vec![
                ("run[apbc-rbf].controller.kd1.arm_3_joint", "apbc-rbf", "arm_3_joint"),
                ("run[rbf].controller.gamma.arm_4_joint", "rbf", "arm_4_joint"),
            ],
        ),
    ] {
        let base = UrdfScenario::load(&scenarios().join(file)).unwrap();
        let text = toml::to_string(&base.expanded_file()).unwrap();
        let back = UrdfScenario::from_toml(&text, "expanded.toml", &scenarios()).unwrap();
        assert_eq!(back.controllers, base.controllers, "{file}");
        for (key, run, name) in keys {
            let text = format!(
                "scenario = \"{file}\"\nsamples = 1\nseed = 1\nthreshold = 0.05\nsuccess_window = \"{window}\"\n{}",
                grid(key, 0.123)
            );
            let sweep = Sweep::from_toml(&text, "s.toml").unwrap();
            let plan = plan_of(sweep, base.clone(), file).unwrap_or_else(|e| panic!("{key}: {e}"));
            let (_, sc) = sample(&plan, 0).unwrap();
            let r = sc.run_index(run).unwrap();
            let j = joint(&sc, name);
            let gains = |c: &DynController| -> Vec<f64> {
                match (key.rsplit('.').nth(1).unwrap(), c) {
                    ("kd1", DynController::TaskPbc { kd1, .. } | DynController::ApbcRbf { kd1, .. }) => kd1.clone(),
                    ("gamma_d", DynController::TaskApbc { gamma_d, .. }) => gamma_d.clone(),
                    ("kp", DynController::TaskKinematic { kp, .. }) => kp.clone(),
                    ("gamma", DynController::Rbf { gamma, .. }) => gamma.clone(),
                    (k, c) => panic!("{key}: {k} of {c:?}"),
                }
            };
            let (new, old) = (gains(&sc.controllers[r]), gains(&base.controllers[r]));
            assert_eq!(new[j], 0.123, "{key}");
            for k in (0..new.len()).filter(|&k| k != j) {
                assert_eq!(new[k], old[k], "{key}: another joint changed");
            }
        }
    }
}

/// A URDF sweep whose base has a run with sensors carries the drift columns, as the
/// paper's do; `alpha_hat_max` and `tau_hat_max` are the largest norms of the run's adapted
/// estimates (`arm_7_link`'s 10 parameters here, not the robot's 130), computed here from
/// the records of the same run.
#[test]
fn drift_columns_on_a_urdf_robot_are_the_norms_of_the_adapted_estimates() {
    use approx::assert_relative_eq;
    use passim::study::DRIFT_COLUMNS;
    use passim::{DynObserver, DynRecord, LaneWidth};

    struct Keep(Vec<DynRecord>);
    impl DynObserver for Keep {
        fn observe(&mut self, r: &DynRecord) {
            self.0.push(r.clone());
        }
    }

    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../passim-cli/tests/parity");
    let base = UrdfScenario::load(&dir.join("tiago.toml")).unwrap();
    let text = "scenario = \"tiago.toml\"\nruns = [\"apbc-real\"]\nsamples = 1\nseed = 1\nthreshold = 0.5\n\
                success_window = \"1-1.5\"\n[[vary]]\nkey = \"disturbance.scale\"\ndistribution = \"grid\"\n\
                values = [0.75]\n";
    let plan = SweepPlan::new(
        Sweep::from_toml(text, "s.toml").unwrap(),
        "s.toml",
        SweepScenario::Urdf(base),
        "tiago.toml",
        &dir,
    )
    .unwrap();
    assert!(plan.layout.tracks_drift());
    let columns = plan.layout.metric_columns();
    let n = columns.len();
    assert_eq!(columns[n - 3..], DRIFT_COLUMNS.map(String::from));
    let built = vec![plan.scenario(0).unwrap()];
    let row = plan
        .simulate_batch(&built, &[0], &[(0, 0)], LaneWidth::Scalar)
        .unwrap()
        .remove(0);
    assert_eq!(row.metrics.len(), n);
    assert!(row.diverged.is_none());

    let sc = built[0].1.urdf().unwrap();
    let run = sc.run_index("apbc-real").unwrap();
    let adapted = sc.adapted_parameters(run);
    assert_eq!(adapted.len(), 10, "arm_7_link's parameters");
    let mut keep = Keep(Vec::new());
    sc.simulate(run, &mut keep).unwrap();
    let largest = |f: &dyn Fn(&DynRecord) -> Option<f64>| keep.0.iter().filter_map(f).fold(f64::NAN, f64::max);
    let alpha_max = largest(&|r| {
        let a = r.alpha_hat.as_ref()?;
        Some(adapted.iter().map(|&k| a[k] * a[k]).sum::<f64>().sqrt())
    });
    let tau_max = largest(&|r| Some(r.tau_hat.as_ref()?.iter().map(|x| x * x).sum::<f64>().sqrt()));
    assert!(alpha_max > 0.0 && tau_max > 0.0);
    assert_relative_eq!(row.metrics[n - 2], alpha_max, max_relative = 1e-12);
    assert_relative_eq!(row.metrics[n - 1], tau_max, max_relative = 1e-12);
    assert!(
        row.metrics[n - 3].is_finite(),
        "alpha_hat_drift = {}",
        row.metrics[n - 3]
    );
}

/// The shipped `scenarios/tiago-robustness.toml` over `tiago-disturbed.toml`: 96 samples of
/// the two payload runs, and every varied number reaches what those runs simulate (both
/// attach the payload and apply the disturbance, which `tiago.toml`'s runs do not): the
/// payload's mass on its grid, each arm body's 10 plant parameters times its factor, the
/// disturbance's scale.
#[test]
fn the_shipped_tiago_robustness_sweep_is_valid() {
    let text = std::fs::read_to_string(scenarios().join("tiago-robustness.toml")).unwrap();
    let s = Sweep::from_toml(&text, "tiago-robustness.toml").unwrap();
    assert_eq!(s.total_samples(), 96);
    let file = s.scenario.clone();
    let base = UrdfScenario::load(&scenarios().join(&file)).unwrap();
    assert_eq!(base.warnings, Vec::<String>::new());
    let p = plan_of(s, base.clone(), &file).unwrap();
    let names: Vec<&str> = (0..p.layout.runs.len()).map(|pos| p.layout.run_name(pos)).collect();
    assert_eq!(names, ["pbc-payload-disturbed", "apbc-payload-disturbed"]);
    for &r in &p.layout.runs {
        let run = &base.file.runs[r];
        assert!(run.payload && run.disturbance, "{}", run.name);
    }
    assert!(!base.file.disturbance.joints.is_empty());
    let urdf = base.robot.parameters();
    let bodies: Vec<String> = (1..=7).map(|i| format!("arm_{i}_link")).collect();
    for k in [0, 1, 23, 24, 50, 71, 72, 95] {
        let (v, sc) = sample(&p, k).unwrap();
        assert_eq!(v.len(), 9, "sample {k}");
        assert_eq!(v[0], [0.5, 1.0, 1.5, 2.0][k as usize / 24], "sample {k}");
        assert_eq!(sc.file.payloads[0].mass, v[0], "sample {k}");
        for (i, body) in bodies.iter().enumerate() {
            let f = v[1 + i];
            assert!((0.7..=1.3).contains(&f), "sample {k}: {body} {f}");
            let b = sc.robot.bodies().position(|l| l == body).unwrap();
            for j in 10 * b..10 * b + 10 {
                let want = urdf[j] * f;
                assert!(
                    (sc.plant_alpha[j] - want).abs() <= 1e-15 * want.abs(),
                    "sample {k}: α[{j}] of {body} = {}, want {want}",
                    sc.plant_alpha[j]
                );
            }
        }
        assert!((0.0..=0.2).contains(&v[8]), "sample {k}: scale {}", v[8]);
        assert_eq!(sc.file.disturbance.scale, v[8], "sample {k}");
    }
}

/// `scenarios/tiago.toml` has a `[disturbance]` table (its default) but no run applies it:
/// a sweep varying its scale is refused, naming the runs.
#[test]
fn a_disturbance_no_tiago_run_applies_cannot_be_varied() {
    let e = plan(&grid("disturbance.scale", 0.5)).unwrap_err().to_string();
    assert!(
        e.contains("vary[0].key") && e.contains("varies [disturbance], which none of the simulated runs applies"),
        "{e}"
    );
    assert!(e.contains("pid-nominal") && e.contains("apbc-payload"), "{e}");
}
