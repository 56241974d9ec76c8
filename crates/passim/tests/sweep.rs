//! Sweep files: key paths, distributions, grids, sampled scenarios and bad sweep files.

use std::path::Path;

use passim::study::{Distribution, SplitMix64, SweepScenario};
use passim::{Scenario, Sweep, SweepError, SweepPlan};

fn paper() -> (String, Scenario) {
    let path = format!("{}/../../scenarios/paper.toml", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    let sc = Scenario::from_toml(&text, "paper.toml").unwrap();
    (text, sc)
}

const HEAD: &str = r#"
scenario = "paper.toml"
samples = 10
seed = 7
threshold = 0.02
success_window = "15-30"
"#;

fn sweep(body: &str) -> Result<Sweep, SweepError> {
    Sweep::from_toml(&format!("{HEAD}{body}"), "test-sweep.toml")
}

fn plan(body: &str) -> Result<SweepPlan, SweepError> {
    let (_, sc) = paper();
    SweepPlan::new(
        sweep(body)?,
        "test-sweep.toml",
        SweepScenario::Paper(sc),
        "paper.toml",
        Path::new("."),
    )
}

/// Sample `k` of `p`, a sweep of the paper's model.
fn sample(p: &SweepPlan, k: u64) -> Result<(Vec<f64>, Scenario), SweepError> {
    let (v, sc) = p.scenario(k)?;
    Ok((v, sc.paper().expect("the paper's model").clone()))
}

fn err(body: &str) -> String {
    match plan(body) {
        Ok(_) => panic!("accepted:\n{body}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn scenario_survives_the_toml_value_round_trip() {
    let (_, sc) = paper();
    let v = toml::Value::try_from(&sc).unwrap();
    let back: Scenario = v.try_into().unwrap();
    assert_eq!(back, sc);
}

#[test]
fn uniform_and_log_uniform_stay_in_range_with_the_right_moments() {
    let n = 20_000;
    let u = Distribution::Uniform { min: 0.7, max: 1.3 };
    let mut rng = SplitMix64::new(42);
    let xs: Vec<f64> = (0..n).map(|_| u.draw(&mut rng).unwrap()).collect();
    assert!(xs.iter().all(|x| (0.7..=1.3).contains(x)));
    let mean = xs.iter().sum::<f64>() / n as f64;
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
    assert!((mean - 1.0).abs() < 0.005, "{mean}");
    assert!((var - 0.36 / 12.0).abs() < 0.001, "{var}");

    let l = Distribution::LogUniform { min: 1e-3, max: 1e1 };
    let ys: Vec<f64> = (0..n).map(|_| l.draw(&mut rng).unwrap()).collect();
    assert!(ys.iter().all(|y| (1e-3..=1e1).contains(y)));
    // log10 is uniform on [-3, 1]: mean -1, a quarter of the draws per decade.
    let m = ys.iter().map(|y| y.log10()).sum::<f64>() / n as f64;
    assert!((m + 1.0).abs() < 0.03, "{m}");
    let below = ys.iter().filter(|y| **y < 1e-2).count() as f64 / n as f64;
    assert!((below - 0.25).abs() < 0.015, "{below}");
}

#[test]
fn normal_has_the_right_moments() {
    let n = 40_000;
    let d = Distribution::Normal { mean: 2.0, std: 0.5 };
    let mut rng = SplitMix64::new(3);
    let xs: Vec<f64> = (0..n).map(|_| d.draw(&mut rng).unwrap()).collect();
    let mean = xs.iter().sum::<f64>() / n as f64;
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
    let within1 = xs.iter().filter(|x| (**x - 2.0).abs() < 0.5).count() as f64 / n as f64;
    assert!((mean - 2.0).abs() < 0.01, "{mean}");
    assert!((var.sqrt() - 0.5).abs() < 0.01, "{}", var.sqrt());
    assert!((within1 - 0.6827).abs() < 0.01, "{within1}");
    assert!(Distribution::Grid { values: vec![1.0] }.draw(&mut rng).is_none());
}

#[test]
fn draws_depend_only_on_seed_sample_and_entry() {
    let s = sweep(
        r#"
[[vary]]
key = "plant.m_p"
distribution = "uniform"
min = 0.7
max = 1.3
[[vary]]
key = "disturbance.scale"
distribution = "normal"
mean = 1.0
std = 0.1
"#,
    )
    .unwrap();
    let forward: Vec<Vec<f64>> = (0..10).map(|k| s.values(k)).collect();
    let backward: Vec<Vec<f64>> = (0..10).rev().map(|k| s.values(k)).rev().collect();
    assert_eq!(forward, backward);
    // Different samples and entries get different values.
    assert_ne!(forward[0], forward[1]);
    assert_ne!(forward[0][0], forward[0][1]);
    let mut other = s.clone();
    other.seed = 8;
    assert_ne!(other.values(0), s.values(0));
    // The value of entry 0 does not change when another entry is added.
    let mut more = s.clone();
    more.vary.push(passim::study::Vary {
        key: "plant.m_1".into(),
        distribution: Distribution::Uniform { min: 0.0, max: 1.0 },
    });
    assert_eq!(more.values(3)[..2], s.values(3)[..]);
}

#[test]
fn grids_combine_as_a_cartesian_product() {
    let s = sweep(
        r#"
[[vary]]
key = "plant.m_p"
distribution = "grid"
values = [0.8, 1.2]
[[vary]]
key = "disturbance.scale"
distribution = "uniform"
min = 0.0
max = 2.0
[[vary]]
key = "plant.m_1"
distribution = "grid"
values = [0.5, 1.0, 1.5]
"#,
    )
    .unwrap();
    assert_eq!(s.grid_points(), 6);
    assert_eq!(s.total_samples(), 60);
    let mut seen = std::collections::BTreeMap::new();
    for k in 0..60 {
        let v = s.values(k);
        // Grid-major order: sample k is grid point k / samples, last grid fastest.
        let g = k / 10;
        assert_eq!(v[0], [0.8, 1.2][(g / 3) as usize], "{k}");
        assert_eq!(v[2], [0.5, 1.0, 1.5][(g % 3) as usize], "{k}");
        assert!((0.0..=2.0).contains(&v[1]));
        *seen.entry((v[0].to_bits(), v[2].to_bits())).or_insert(0) += 1;
    }
    assert_eq!(seen.len(), 6);
    assert!(seen.values().all(|&c| c == 10));
}

#[test]
fn sampled_scenarios_carry_the_values() {
    let p = plan(
        r#"
runs = ["pid-disturbed", "apbc-disturbed"]
[[vary]]
key = "plant.I_p"
distribution = "uniform"
min = 0.7
max = 1.3
[[vary]]
key = "run[5].controller.gamma_d[1]"
distribution = "log-uniform"
min = 10.0
max = 100.0
"#,
    )
    .unwrap();
    assert_eq!(p.layout.runs, vec![3, 5]);
    assert_eq!(p.layout.window, 2);
    for k in 0..10 {
        let (v, sc) = sample(&p, k).unwrap();
        assert_eq!(sc.plant.i_p, v[0]);
        match &sc.runs[5].controller {
            passim::AnyController::Apbc(c) => assert_eq!(c.gamma_d[1], v[1]),
            other => panic!("{other:?}"),
        }
        // Everything else is the base scenario.
        let mut back = sc.clone();
        back.plant.i_p = 1.0;
        if let passim::AnyController::Apbc(c) = &mut back.runs[5].controller {
            c.gamma_d[1] = 50.0;
        }
        assert_eq!(back, paper().1);
    }
}

#[test]
fn an_invalid_sample_names_the_file_the_key_and_the_value() {
    let p = plan(
        r#"
[[vary]]
key = "plant.m_p"
distribution = "normal"
mean = 0.0
std = 1.0
"#,
    )
    .unwrap();
    let bad = (0..10)
        .find_map(|k| p.scenario(k).err())
        .expect("some draw is negative");
    let msg = bad.to_string();
    assert!(msg.starts_with("test-sweep.toml: sample "), "{msg}");
    assert!(msg.contains("`plant.m_p` = -"), "{msg}");
    assert!(msg.contains("(vary[0])"), "{msg}");
    assert!(msg.contains("a finite factor > 0"), "{msg}");
}

#[test]
fn success_needs_completion_and_every_rms_below_the_threshold() {
    let p = plan("[[vary]]\nkey = \"disturbance.scale\"\ndistribution = \"grid\"\nvalues = [1.0]\n").unwrap();
    let p = p.layout;
    let w = |rms: [f64; 4], steps| passim::study::WindowStats {
        window: "15-30".into(),
        rms: rms.to_vec(),
        max_abs: rms.to_vec(),
        steps,
        covered: if steps > 0 { 15.0 } else { 0.0 },
    };
    let stats = |last| vec![w([0.0; 4], 5), w([0.0; 4], 5), last];
    let succeeded = |status, stats: Vec<passim::study::WindowStats>| {
        p.succeeded(status, stats.iter().map(|w| (w.covered, &w.rms[..])))
    };
    let ok = passim::Status::Completed;
    assert!(succeeded(&ok, stats(w([0.01, 0.0, 0.019, 0.0], 10))));
    assert!(!succeeded(&ok, stats(w([0.01, 0.0, 0.02, 0.0], 10))));
    assert!(!succeeded(&ok, stats(w([f64::NAN; 4], 0))));
    let div = passim::Status::Diverged {
        t: 3.0,
        reason: passim::sim::DivergenceReason::NonFinite,
    };
    assert!(!succeeded(&div, stats(w([0.0; 4], 10))));
}

#[test]
fn bad_sweep_files_name_the_key() {
    let u = "[[vary]]\nkey = \"plant.m_p\"\ndistribution = \"uniform\"\nmin = 0.7\nmax = 1.3\n";
    let cases: Vec<(String, &str)> = vec![
        // schema errors from the parser: key and line
        (format!("{u}colour = 3\n"), "unknown field `colour`"),
        (
            format!("{u}[[vary]]\nkey = \"plant.m_1\"\ndistribution = \"uniform\"\nmin = 0.7\nmax = 1.3\nstep = 1\n"),
            "unknown field `step`",
        ),
        (
            "[[vary]]\nkey = \"plant.m_p\"\ndistribution = \"beta\"\n".into(),
            "unknown variant `beta`",
        ),
        (format!("samples = 3\n{u}"), "duplicate key"),
        // ranges
        (
            "[[vary]]\nkey = \"plant.m_p\"\ndistribution = \"uniform\"\nmin = 1.3\nmax = 0.7\n".into(),
            "`vary[0].max` = 0.7 is not allowed",
        ),
        (
            "[[vary]]\nkey = \"plant.m_p\"\ndistribution = \"log-uniform\"\nmin = 0.0\nmax = 0.7\n".into(),
            "`vary[0].min` = 0 is not allowed: expected a finite number > 0",
        ),
        (
            "[[vary]]\nkey = \"plant.m_p\"\ndistribution = \"normal\"\nmean = 1.0\nstd = -1.0\n".into(),
            "`vary[0].std` = -1",
        ),
        (
            "[[vary]]\nkey = \"plant.m_p\"\ndistribution = \"uniform\"\nmin = 0.7\n".into(),
            "`vary[0].max`: missing",
        ),
        (
            "[[vary]]\nkey = \"plant.m_p\"\ndistribution = \"normal\"\nmean = 1.0\nstd = 0.1\nmin = 0.0\n".into(),
            "`vary[0].min`: not used by distribution \"normal\"",
        ),
        (
            "[[vary]]\nkey = \"plant.m_p\"\ndistribution = \"grid\"\nvalues = []\n".into(),
            "`vary[0].values`",
        ),
        (
            "[[vary]]\nkey = \"plant.m_p\"\ndistribution = \"grid\"\nvalues = [1.0, nan]\n".into(),
            "`vary[0].values[1]` = NaN",
        ),
        (
            format!("{u}{u}"),
            "`vary[1].key`: \"plant.m_p\" is varied by an earlier entry",
        ),
        ("".into(), "`vary`: at least one [[vary]]"),
        // the base scenario
        (
            "[[vary]]\nkey = \"plant.m_q\"\ndistribution = \"uniform\"\nmin = 0.7\nmax = 1.3\n".into(),
            "`vary[0].key`: \"plant.m_q\" is not in the base scenario paper.toml: no key `m_q` in `plant`",
        ),
        (
            "[[vary]]\nkey = \"run[0].name\"\ndistribution = \"uniform\"\nmin = 0.7\nmax = 1.3\n".into(),
            "is a string in the base scenario",
        ),
        (
            "[[vary]]\nkey = \"run[0]..name\"\ndistribution = \"uniform\"\nmin = 0.7\nmax = 1.3\n".into(),
            "`vary[0].key`: \"run[0]..name\" is not a key path",
        ),
        (
            format!("runs = [\"pid\"]\n{u}"),
            "`runs[0]` = \"pid\" is not allowed: expected a run of paper.toml",
        ),
        (format!("runs = [\"pid-nominal\", \"pid-nominal\"]\n{u}"), "`runs[1]`"),
    ];
    for (body, needle) in cases {
        let e = err(&body);
        assert!(e.starts_with("test-sweep.toml: "), "{e}");
        assert!(e.contains(needle), "expected {needle:?} in:\n{e}\nfor:\n{body}");
    }
    // Header keys.
    let with_head = |head: &str| {
        let text = format!("{head}\n{u}");
        match Sweep::from_toml(&text, "h.toml") {
            Err(e) => e.to_string(),
            Ok(s) => {
                let (_, sc) = paper();
                SweepPlan::new(s, "h.toml", SweepScenario::Paper(sc), "paper.toml", Path::new("."))
                    .unwrap_err()
                    .to_string()
            }
        }
    };
    let head = |samples: &str, threshold: &str, window: &str| {
        format!("scenario = \"paper.toml\"\nsamples = {samples}\nseed = 1\nthreshold = {threshold}\nsuccess_window = {window}")
    };
    for (h, needle) in [
        (head("0", "0.02", "\"15-30\""), "`samples` = 0 is not allowed"),
        (head("-3", "0.02", "\"15-30\""), "samples"),
        (head("10", "0", "\"15-30\""), "`threshold` = 0 is not allowed"),
        (head("10", "0.02", "\"10-20\""), "`success_window` = \"10-20\" is not allowed: expected a window of paper.toml's [metrics]: 0-10, 5-10, 15-30"),
        (head("10", "\"a\"", "\"15-30\""), "threshold"),
        (head("200000000", "0.02", "\"15-30\""), "`samples` = 200000000 is not allowed"),
        ("samples = 3\nseed = 1\nthreshold = 0.1\nsuccess_window = \"15-30\"".into(), "missing field `scenario`"),
    ] {
        let e = with_head(&h);
        assert!(e.starts_with("h.toml: "), "{e}");
        assert!(e.contains(needle), "expected {needle:?} in:\n{e}");
    }
    // Parser errors carry the line.
    let e = with_head(&format!("{}\nbogus = 1", head("10", "0.02", "\"15-30\"")));
    assert!(e.contains("line 6"), "{e}");
}

#[test]
fn the_shipped_robustness_sweep_is_valid() {
    let dir = format!("{}/../../scenarios", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(format!("{dir}/robustness.toml")).unwrap();
    let s = Sweep::from_toml(&text, "robustness.toml").unwrap();
    assert_eq!(s.total_samples(), 1000);
    let base_text = std::fs::read_to_string(format!("{dir}/{}", s.scenario)).unwrap();
    let base = Scenario::from_toml(&base_text, &s.scenario).unwrap();
    let p = SweepPlan::new(
        s,
        "robustness.toml",
        SweepScenario::Paper(base),
        "paper.toml",
        Path::new("."),
    )
    .unwrap();
    let names: Vec<&str> = (0..p.layout.runs.len()).map(|pos| p.layout.run_name(pos)).collect();
    assert_eq!(names, ["pid-disturbed", "pbc-disturbed", "apbc-disturbed"]);
    for k in [0, 1, 500, 999] {
        let (v, sc) = sample(&p, k).unwrap();
        assert_eq!(v.len(), 7);
        assert!(v[..6].iter().all(|f| (0.7..=1.3).contains(f)), "{v:?}");
        assert!((0.0..=2.0).contains(&v[6]));
        assert_eq!(sc.disturbance.scale, v[6]);
    }
}

#[test]
fn a_run_named_by_its_name_is_the_run_of_that_index() {
    let vary = |key: &str| {
        format!("runs = [\"pid-disturbed\", \"apbc-disturbed\"]\n[[vary]]\nkey = \"{key}\"\ndistribution = \"uniform\"\nmin = 10.0\nmax = 100.0\n")
    };
    let by_index = plan(&vary("run[5].controller.gamma_d[1]")).unwrap();
    let by_name = plan(&vary("run[apbc-disturbed].controller.gamma_d[1]")).unwrap();
    // One form in every output: the index's.
    assert_eq!(by_name.layout.sweep.vary[0].key, "run[5].controller.gamma_d[1]");
    assert_eq!(by_name.layout.sweep, by_index.layout.sweep);
    for k in 0..5 {
        let (vi, si) = sample(&by_index, k).unwrap();
        let (vn, sn) = sample(&by_name, k).unwrap();
        assert_eq!(vi, vn);
        assert_eq!(si, sn);
    }
}

#[test]
fn a_varied_run_must_exist_and_be_simulated() {
    let vary = |runs: &str, key: &str| {
        format!("{runs}\n[[vary]]\nkey = \"{key}\"\ndistribution = \"uniform\"\nmin = 10.0\nmax = 100.0\n")
    };
    let e = err(&vary("", "run[apbc-typo].controller.gamma_d[1]"));
    assert!(
        e.contains("vary[0].key")
            && e.contains("names no run of the base scenario paper.toml")
            && e.contains("apbc-disturbed"),
        "{e}"
    );
    // Run 2 is apbc-nominal; the sweep simulates two others.
    let runs = "runs = [\"pid-disturbed\", \"apbc-disturbed\"]";
    for key in [
        "run[2].controller.gamma_d[1]",
        "run[apbc-nominal].controller.gamma_d[1]",
    ] {
        let e = err(&vary(runs, key));
        assert!(
            e.contains("vary[0].key") && e.contains("varies run 2 (apbc-nominal), which this sweep does not simulate"),
            "{key}: {e}"
        );
    }
    // Without `runs` every run is simulated.
    assert!(plan(&vary("", "run[2].controller.gamma_d[1]")).is_ok());
}

#[test]
fn two_forms_of_one_number_are_refused() {
    let body = "[[vary]]\nkey = \"run[5].controller.gamma_d[1]\"\ndistribution = \"grid\"\nvalues = [10.0]\n\
                [[vary]]\nkey = \"run[apbc-disturbed].controller.gamma_d[1]\"\ndistribution = \"grid\"\nvalues = [20.0]\n";
    let e = err(body);
    assert!(e.contains("vary[1].key") && e.contains("of vary[0] already"), "{e}");
}

#[test]
fn shards_split_the_samples_once_each() {
    let s = sweep("[[vary]]\nkey = \"plant.m_p\"\ndistribution = \"grid\"\nvalues = [0.9, 1.1]\n").unwrap();
    assert_eq!(s.shard_samples(None), (0..20).collect::<Vec<u64>>());
    assert_eq!(s.shard_samples(Some((2, 3))), vec![1, 4, 7, 10, 13, 16, 19]);
    let mut all: Vec<u64> = (1..=3).flat_map(|k| s.shard_samples(Some((k, 3)))).collect();
    all.sort_unstable();
    assert_eq!(all, s.shard_samples(None));
    assert!(s.shard_samples(Some((20, 20))) == vec![19] && s.shard_samples(Some((21, 30))).is_empty());
}

#[test]
fn a_coordinate_or_parameter_by_name_is_the_entry_of_that_index() {
    let vary = |key: &str| format!("[[vary]]\nkey = \"{key}\"\ndistribution = \"uniform\"\nmin = 0.1\nmax = 1.0\n");
    for (by_name, index) in [
        ("run[apbc-disturbed].controller.kd1.theta_1", "run[5].controller.kd1[2]"),
        ("run[5].controller.gamma_alpha.I_p", "run[5].controller.gamma_alpha[3]"),
        ("initial.v.theta_l", "initial.v[1]"),
    ] {
        let n = plan(&vary(by_name)).unwrap();
        let i = plan(&vary(index)).unwrap();
        assert_eq!(n.layout.sweep.vary[0].key, index);
        assert_eq!(n.layout.sweep, i.layout.sweep);
        assert_eq!(sample(&n, 3).unwrap(), sample(&i, 3).unwrap());
    }
    // Coordinates name entries of arrays of four only: `initial.q` is `[x, y, θ, θ1, θ2]`.
    let e = err(&vary("initial.q.theta_1"));
    assert!(e.contains("vary[0].key") && e.contains("not a table"), "{e}");
    let body = format!(
        "{}{}",
        vary("run[5].controller.kd1[0]"),
        vary("run[5].controller.kd1.theta_r")
    );
    let e = err(&body);
    assert!(e.contains("vary[1].key") && e.contains("of vary[0] already"), "{e}");
}

/// A vary key into a section that none of the simulated runs switches on (`disturbance`,
/// `perturbation`, and on URDF robots `payload`; `actuators`, `friction`, `sensors`) is
/// refused: every sample would simulate the same runs.
#[test]
fn a_key_into_a_section_no_simulated_run_applies_is_refused() {
    let body = |runs: &str, key: &str| {
        format!("runs = [{runs}]\n[[vary]]\nkey = \"{key}\"\ndistribution = \"uniform\"\nmin = 0.5\nmax = 1.5\n")
    };
    for (runs, key) in [
        ("\"pid-nominal\", \"apbc-nominal\"", "disturbance.scale"),
        ("\"pid-nominal\"", "perturbation.start"),
        ("\"pbc-nominal\"", "disturbance.tau_1[0].amplitude"),
    ] {
        let e = plan(&body(runs, key)).unwrap_err().to_string();
        let section = key.split('.').next().unwrap();
        assert!(
            e.contains("vary[0].key")
                && e.contains(&format!("varies [{section}], which none of the simulated runs applies"))
                && e.contains(&format!("{section} = true in none of")),
            "{key}: {e}"
        );
    }
    // One simulated run that applies it is enough.
    assert!(plan(&body("\"pid-nominal\", \"apbc-disturbed\"", "disturbance.scale")).is_ok());
}
