//! `passim sweep` and `passim merge` on a small sweep (6 samples of a 2-s variant of the
//! paper's scenario): thread-count invariance, shards + merge identity, bad input.

use std::fs;

use passim::Scenario;

mod common;
use common::{fails, ok, passim, read, short_paper_scenario, TempDir};

/// The paper's scenario shortened to 2 s, disturbed from 1 s, without figures.
fn short_scenario() -> String {
    let mut sc = short_paper_scenario(2.0, 1.0);
    sc.figures.clear();
    sc.report = None;
    let text = sc.to_toml();
    Scenario::from_toml(&text, "short.toml").expect("the short scenario is valid");
    text
}

const SWEEP: &str = r#"
name = "small"
scenario = "short.toml"
runs = ["pid-disturbed", "apbc-disturbed"]
samples = 3
seed = 11
threshold = 0.05
success_window = "1-2"

[[vary]]
key = "plant.m_p"
distribution = "uniform"
min = 0.7
max = 1.3

[[vary]]
key = "disturbance.scale"
distribution = "grid"
values = [0.5, 2.0]

[[vary]]
key = "run[5].controller.gamma_d[0]"
distribution = "log-uniform"
min = 10.0
max = 100.0
"#;

/// A directory with `short.toml` and `small.toml` (the sweep, with `edit` applied).
fn setup(name: &str, edit: impl Fn(&str) -> String) -> TempDir {
    let dir = TempDir::new("sweep-cli", name);
    fs::write(dir.path().join("short.toml"), short_scenario()).unwrap();
    fs::write(dir.path().join("small.toml"), edit(SWEEP)).unwrap();
    dir
}

#[test]
fn thread_count_and_shards_do_not_change_the_output() {
    let tmp = setup("identity", |s| s.to_string());
    let dir = tmp.path();
    let first = ok(dir, &["sweep", "small.toml", "--out", "t1", "--threads", "1"]);
    // The table on stdout gives its units.
    let table = String::from_utf8_lossy(&first.stdout);
    assert!(
        table.contains("median [rad]") && table.contains("p95 [rad]") && table.contains("max [rad]"),
        "{table}"
    );
    ok(
        dir,
        &["sweep", "small.toml", "--out", "t2", "--threads", "2", "--no-plots"],
    );
    for k in 1..=3 {
        let shard = format!("{k}/3");
        let out = format!("shard{k}");
        ok(
            dir,
            &["sweep", "small.toml", "--out", &out, "--shard", &shard, "--no-plots"],
        );
    }
    // Merge in a scrambled order: the result is sorted anyway.
    ok(dir, &["merge", "shard3", "shard1", "shard2", "--out", "merged"]);

    let csv = read(dir.join("t1/samples.csv"));
    assert_eq!(csv, read(dir.join("t2/samples.csv")), "threads 1 vs 2");
    assert_eq!(csv, read(dir.join("merged/samples.csv")), "single run vs merged shards");
    for f in [
        "summary.json",
        "summary.md",
        "rms-distribution.png",
        "rms-vs-variables.png",
    ] {
        assert_eq!(read(dir.join("t1").join(f)), read(dir.join("merged").join(f)), "{f}");
    }

    // 3 random draws × 2 grid points = 6 samples, × 2 runs.
    let text = String::from_utf8(csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 1 + 12);
    let header: Vec<&str> = lines[0].split(',').collect();
    assert_eq!(
        &header[..10],
        &[
            "sample",
            "run",
            "controller",
            "plant.m_p",
            "disturbance.scale",
            "run[5].controller.gamma_d[0]",
            "status",
            "diverged_at",
            "reason",
            "success"
        ]
    );
    assert_eq!(header.len(), 10 + 2 * 8 + 1);
    assert_eq!(*header.last().unwrap(), "effort");
    for (i, line) in lines[1..].iter().enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f[0], (i / 2).to_string());
        assert_eq!(f[1], ["pid-disturbed", "apbc-disturbed"][i % 2]);
        assert_eq!(f[2], ["pid", "apbc"][i % 2]);
        assert_eq!(f[4], if i / 2 < 3 { "0.5" } else { "2" }, "grid-major order");
        assert_eq!(f[6], "completed");
    }

    // Each shard holds only its samples, and says so.
    for k in 1..=3u64 {
        let text = String::from_utf8(read(dir.join(format!("shard{k}/samples.csv")))).unwrap();
        let samples: Vec<u64> = text
            .lines()
            .skip(1)
            .map(|l| l.split(',').next().unwrap().parse().unwrap())
            .collect();
        assert_eq!(samples.len(), 4);
        assert!(samples.iter().all(|s| s % 3 == k - 1), "{samples:?}");
        let meta: serde_json::Value = serde_json::from_slice(&read(dir.join(format!("shard{k}/sweep.json")))).unwrap();
        assert_eq!(meta["shard"]["k"], k);
        assert_eq!(meta["shard"]["n"], 3);
        assert_eq!(meta["samples"], 6);
    }

    let summary: serde_json::Value = serde_json::from_slice(&read(dir.join("t1/summary.json"))).unwrap();
    assert_eq!(summary["samples"], 6);
    let runs = summary["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 2);
    for r in runs {
        assert_eq!(r["samples"], 6);
        let q = &r["worst_rms"];
        let (p5, p50, p95, max) = (
            q["p5"].as_f64().unwrap(),
            q["p50"].as_f64().unwrap(),
            q["p95"].as_f64().unwrap(),
            q["max"].as_f64().unwrap(),
        );
        assert!(0.0 < p5 && p5 <= p50 && p50 <= p95 && p95 <= max, "{q}");
        assert!(r["metrics"]["rms_1-2_theta_1"]["p50"].is_number());
    }
    // The adaptive controller tracks better than PID on every sample here.
    assert!(runs[1]["worst_rms"]["max"].as_f64() < runs[0]["worst_rms"]["p5"].as_f64());
}

#[test]
fn merge_refuses_missing_overlapping_and_foreign_shards() {
    let tmp = setup("merge", |s| s.to_string());
    let dir = tmp.path();
    for k in 1..=2 {
        let (shard, out) = (format!("{k}/2"), format!("half{k}"));
        ok(
            dir,
            &["sweep", "small.toml", "--out", &out, "--shard", &shard, "--no-plots"],
        );
    }
    ok(
        dir,
        &["sweep", "small.toml", "--out", "third", "--shard", "1/3", "--no-plots"],
    );
    fails(
        dir,
        &["merge", "half1", "--out", "m"],
        &["3 of the sweep's 6 samples are missing (e.g. 1, 3, 5)"],
    );
    fails(
        dir,
        &["merge", "half1", "half2", "third", "--out", "m"],
        &["the shards overlap"],
    );
    fails(dir, &["merge", "half1", "half1", "--out", "m"], &["given twice"]);
    fails(
        dir,
        &["merge", "half1", "nowhere", "--out", "m"],
        &["nowhere: not a directory"],
    );

    // A shard of another sweep (another seed).
    fs::write(dir.join("other.toml"), SWEEP.replace("seed = 11", "seed = 12")).unwrap();
    ok(
        dir,
        &[
            "sweep",
            "other.toml",
            "--out",
            "foreign",
            "--shard",
            "2/2",
            "--no-plots",
        ],
    );
    fails(
        dir,
        &["merge", "half1", "foreign", "--out", "m"],
        &["come from different sweeps (sweep.toml differs)"],
    );

    // An edited copy is noticed.
    fs::write(
        dir.join("half2/base-scenario.toml"),
        short_scenario().replace("horizon = 2.0", "horizon = 3.0"),
    )
    .unwrap();
    fails(
        dir,
        &["merge", "half1", "half2", "--out", "m"],
        &["was changed after the sweep"],
    );
    assert!(!dir.join("m").exists());
}

#[test]
fn bad_input_exits_with_code_2_and_one_line() {
    let tmp = setup("bad", |s| s.to_string());
    let dir = tmp.path();
    fails(
        dir,
        &["sweep", "small.toml", "--out", "o", "--shard", "0/3"],
        &["--shard 0/3: expected K/N"],
    );
    fails(
        dir,
        &["sweep", "small.toml", "--out", "o", "--shard", "two"],
        &["--shard two"],
    );
    fails(
        dir,
        &["sweep", "small.toml", "--out", "o", "--threads", "0"],
        &["--threads"],
    );
    fails(
        dir,
        &["sweep", "missing.toml", "--out", "o"],
        &["missing.toml: cannot read"],
    );
    let cases: [(&str, &str, &str); 6] = [
        ("seed = 11", "seed = 11\ncolour = 1", "unknown field `colour`"),
        (
            "key = \"plant.m_p\"",
            "key = \"plant.m_q\"",
            "`vary[0].key`: \"plant.m_q\" is not in the base scenario",
        ),
        ("min = 0.7", "min = 1.7", "`vary[0].max` = 1.3 is not allowed"),
        (
            "scenario = \"short.toml\"",
            "scenario = \"absent.toml\"",
            "`scenario` = \"absent.toml\": cannot read",
        ),
        (
            "success_window = \"1-2\"",
            "success_window = \"15-30\"",
            "`success_window` = \"15-30\" is not allowed",
        ),
        // A sample that makes the scenario invalid: a negative mass factor.
        (
            "min = 0.7\nmax = 1.3",
            "min = -1.3\nmax = -0.7",
            "sample 0: `plant.m_p` = -",
        ),
    ];
    for (i, (from, to, needle)) in cases.iter().enumerate() {
        let name = format!("bad{i}.toml");
        fs::write(dir.join(&name), SWEEP.replacen(from, to, 1)).unwrap();
        fails(dir, &["sweep", &name, "--out", "o"], &[*needle]);
        let err = String::from_utf8_lossy(&passim(dir, &["sweep", &name, "--out", "o"]).stderr).into_owned();
        assert!(
            err.starts_with(&format!("error: {name}: ")) || err.contains(&name),
            "{err}"
        );
    }
    assert!(!dir.join("o").exists(), "no output directory on bad input");
    // An existing output directory needs --force.
    ok(
        dir,
        &["sweep", "small.toml", "--out", "o", "--no-plots", "--shard", "3/3"],
    );
    fails(
        dir,
        &["sweep", "small.toml", "--out", "o", "--no-plots"],
        &["pass --force"],
    );
    ok(dir, &["sweep", "small.toml", "--out", "o", "--no-plots", "--force"]);
}

#[test]
fn diverged_samples_are_data_and_the_sweep_exits_0() {
    // A grid over the divergence bound: with 1 rad(/s) the wheel rates cross it in the first
    // steps, so half the samples diverge; the sweep still succeeds.
    let tmp = setup("diverged", |s| {
        s.replace("key = \"disturbance.scale\"", "key = \"simulation.divergence_bound\"")
            .replace("values = [0.5, 2.0]", "values = [1.0e6, 1.0]")
    });
    let dir = tmp.path();
    let out = passim(dir, &["sweep", "small.toml", "--out", "o", "--no-plots"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "diverged samples are data: {err}");
    let csv = String::from_utf8(read(dir.join("o/samples.csv"))).unwrap();
    let diverged: Vec<&str> = csv.lines().filter(|l| l.contains(",diverged,")).collect();
    assert_eq!(diverged.len(), 6, "3 samples × 2 runs with the bound 1:\n{csv}");
    for l in diverged {
        assert!(l.contains(" rad/s exceeded the divergence bound 1,"), "{l}");
    }
}

#[test]
fn sweep_file_errors_read_like_scenario_errors() {
    let tmp = setup("parse-errors", |s| s.to_string());
    let dir = tmp.path();
    // (edit of the sweep file, the whole error line after `error: bad.toml: `)
    let cases: [(&str, &str, &str); 5] = [
        (
            "distribution = \"uniform\"",
            "distribution = \"uniformm\"",
            "line 12, column 16: `vary[0].distribution`: unknown variant `uniformm`, \
             expected one of `uniform`, `normal`, `log-uniform`, `grid`",
        ),
        (
            "min = 0.7",
            "min = \"low\"",
            "line 13, column 7: `vary[0].min`: invalid type: string \"low\", expected a number",
        ),
        (
            "seed = 11",
            "seed = 11\ncolour = 1",
            "line 7, column 1: `colour`: unknown field `colour`, expected one of `name`, `description`, \
             `scenario`, `samples`, `seed`, `threshold`, `success_window`, `runs`, `vary`",
        ),
        ("seed = 11\n", "", "`seed`: missing field `seed`"),
        (
            "samples = 3",
            "samples = = 3",
            "line 5, column 11: extra `=`, expected nothing (at `samples = = 3`)",
        ),
    ];
    for (from, to, expected) in cases {
        fs::write(dir.join("bad.toml"), SWEEP.replacen(from, to, 1)).unwrap();
        let out = passim(dir, &["sweep", "bad.toml", "--out", "o"]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert_eq!(err.trim_end(), format!("error: bad.toml: {expected}"));
    }
    assert!(!dir.join("o").exists());
}

#[test]
fn a_file_given_to_the_other_subcommand_says_which_it_is_for() {
    let tmp = setup("wrong-kind", |s| s.to_string());
    let dir = tmp.path();
    fails(
        dir,
        &["run", "small.toml", "--out", "o"],
        &[
            "small.toml: a sweep file (top-level `vary`, `samples`, `scenario`), not a scenario: \
         run it with `passim sweep small.toml --out DIR`",
        ],
    );
    fails(
        dir,
        &["sweep", "short.toml", "--out", "o"],
        &[
            "short.toml: a scenario file (top-level `run`, `simulation`, `model`), not a sweep file: \
         run it with `passim run short.toml --out DIR`",
        ],
    );
    assert!(!dir.join("o").exists());
}

#[test]
fn a_run_named_by_name_gives_the_table_of_its_index() {
    let by_index = setup("by-index", |s| s.to_string());
    let by_name = setup("by-name", |s| {
        s.replace("run[5].controller", "run[apbc-disturbed].controller")
    });
    assert!(read(by_name.path().join("small.toml")) != read(by_index.path().join("small.toml")));
    ok(by_index.path(), &["sweep", "small.toml", "--out", "o", "--no-plots"]);
    ok(by_name.path(), &["sweep", "small.toml", "--out", "o", "--no-plots"]);
    assert_eq!(
        read(by_index.path().join("o/samples.csv")),
        read(by_name.path().join("o/samples.csv"))
    );
    // A run the sweep does not simulate is refused, naming it.
    let other = setup("not-simulated", |s| {
        s.replace("run[5].controller", "run[pbc-disturbed].controller")
    });
    fails(
        other.path(),
        &["sweep", "small.toml", "--out", "o"],
        &[
            "vary[2].key",
            "varies run 4 (pbc-disturbed), which this sweep does not simulate",
        ],
    );
}
