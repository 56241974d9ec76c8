//! `passim sweep` and `passim merge` on a sweep whose base scenario is a URDF scenario
//! (TIAGo shortened to 0.08 s, the payload at 0.04 s): metric columns named by joint,
//! the sampled values in effect, `--threads 1` and `2` and three shards merged
//! byte-identical to one run, and bad keys refused with one line and exit code 2.

use std::fs;
use std::path::{Path, PathBuf};

mod common;
use common::{fails, ok, read, TempDir};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `scenarios/tiago.toml` over 0.08 s with the payload at 0.04 s, windows `before` and
/// `after` it, the URDF path absolute.
fn short_tiago() -> String {
    let text = fs::read_to_string(repo().join("scenarios/tiago.toml")).unwrap();
    let mut t: toml::Table = toml::from_str(&text).unwrap();
    let urdf = repo().join("robots/tiago/tiago.urdf");
    t["model"]["urdf"] = toml::Value::String(urdf.display().to_string());
    t["simulation"]["horizon"] = 0.08.into();
    t["payload"][0]["start"] = 0.04.into();
    let windows: toml::Table = toml::from_str(
        "w = [{ name = \"before\", start = 0.0, end = 0.04 }, { name = \"after\", start = 0.04, end = 0.08, closed = true }]",
    )
    .unwrap();
    t["metrics"]["windows"] = windows["w"].clone();
    t.remove("report");
    toml::to_string(&t).unwrap()
}

const SWEEP: &str = r#"
name = "tiago-small"
scenario = "short.toml"
runs = ["pbc-payload", "apbc-payload"]
samples = 2
seed = 5
threshold = 0.05
success_window = "after"

[[vary]]
key = "payload[0].mass"
distribution = "grid"
values = [0.5, 6.0]

[[vary]]
key = "run[6].controller.kd1.arm_4_joint"
distribution = "uniform"
min = 1.0
max = 3.0
"#;

fn setup(name: &str, sweep: &str) -> TempDir {
    let dir = TempDir::new("urdf-sweep-cli", name);
    fs::write(dir.path().join("short.toml"), short_tiago()).unwrap();
    fs::write(dir.path().join("small.toml"), sweep).unwrap();
    dir
}

#[test]
fn rows_by_joint_threads_and_shards_give_the_same_bytes() {
    let dir = setup("identity", SWEEP);
    let d = dir.path();
    ok(
        d,
        &["sweep", "small.toml", "--out", "t1", "--threads", "1", "--no-plots"],
    );
    ok(d, &["sweep", "small.toml", "--out", "t2", "--threads", "2"]);
    let csv = read(d.join("t1/samples.csv"));
    assert_eq!(csv, read(d.join("t2/samples.csv")), "--threads 1 and 2");
    assert_eq!(read(d.join("t1/summary.json")), read(d.join("t2/summary.json")));
    for f in [
        "rms-distribution.png",
        "rms-vs-variables.png",
        "summary.md",
        "sweep.json",
    ] {
        assert!(d.join("t2").join(f).is_file(), "{f}");
    }

    // Columns named by joint; one row per (sample, run), in order.
    let text = String::from_utf8(csv.clone()).unwrap();
    let mut rd = csv::Reader::from_reader(text.as_bytes());
    let header: Vec<String> = rd.headers().unwrap().iter().map(String::from).collect();
    for c in [
        "payload[0].mass",
        "run[6].controller.kd1.arm_4_joint",
        "rms_after_torso_lift_joint",
        "max_before_arm_7_joint",
        "rms_after_wheel_left_joint",
        "effort",
    ] {
        assert!(header.iter().any(|h| h == c), "no column {c} in {header:?}");
    }
    assert_eq!(header.iter().filter(|h| h.starts_with("rms_after_")).count(), 12);
    let rows: Vec<csv::StringRecord> = rd.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 8);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let key = |r: &csv::StringRecord| (r[0].parse::<u64>().unwrap(), r[1].to_string());
    let order: Vec<(u64, String)> = rows.iter().map(key).collect();
    let mut sorted = order.clone();
    sorted.sort_by_key(|(k, run)| (*k, run != "pbc-payload"));
    assert_eq!(order, sorted);
    // The payload's mass is in effect after it is attached: a heavier payload gives a
    // larger error of the arm after 0.04 s, the same error before.
    let after = col("rms_after_arm_2_joint");
    let before = col("rms_before_arm_2_joint");
    let pbc: Vec<&csv::StringRecord> = rows.iter().filter(|r| &r[1] == "pbc-payload").collect();
    let mass = col("payload[0].mass");
    let (light, heavy) = (pbc[0], pbc[2]);
    assert_eq!((&light[mass], &heavy[mass]), ("0.5", "6"));
    let f = |r: &csv::StringRecord, c: usize| r[c].parse::<f64>().unwrap();
    assert_eq!(f(light, before), f(heavy, before));
    assert!(
        f(heavy, after) > 1.5 * f(light, after),
        "{} {}",
        f(heavy, after),
        f(light, after)
    );
    // The sampled gain of apbc-payload reaches its run (two samples at one mass differ
    // in it and in the run's error), and not pbc-payload's.
    let apbc: Vec<&csv::StringRecord> = rows.iter().filter(|r| &r[1] == "apbc-payload").collect();
    let arm_4 = col("rms_after_arm_4_joint");
    assert_ne!(f(apbc[0], arm_4), f(apbc[1], arm_4));
    assert_eq!(f(pbc[0], arm_4), f(pbc[1], arm_4));

    // Three shards merged: the same samples.csv and summary.json.
    for k in 1..=3 {
        ok(
            d,
            &[
                "sweep",
                "small.toml",
                "--out",
                &format!("s{k}"),
                "--shard",
                &format!("{k}/3"),
                "--no-plots",
            ],
        );
    }
    ok(d, &["merge", "s1", "s2", "s3", "--out", "merged", "--no-plots"]);
    assert_eq!(csv, read(d.join("merged/samples.csv")), "merged shards");
    assert_eq!(read(d.join("t1/summary.json")), read(d.join("merged/summary.json")));
    fails(
        d,
        &["merge", "s1", "s2", "--out", "m2"],
        &["missing", "merge every shard"],
    );

    // A shard simulated on another URDF file is refused.
    let meta = fs::read_to_string(d.join("s3/sweep.json")).unwrap();
    let start = meta.find("\"urdf_hash\": \"").unwrap() + 14;
    let mut other = meta.clone();
    other.replace_range(start..start + 8, "fnv1a64:");
    other.replace_range(start + 8..start + 12, "0000");
    assert_ne!(other, meta);
    fs::write(d.join("s3/sweep.json"), other).unwrap();
    fails(
        d,
        &["merge", "s1", "s2", "s3", "--out", "m3"],
        &["different URDF files"],
    );
}

#[test]
fn bad_keys_and_samples_exit_2_with_one_line() {
    let with = |vary: &str| {
        format!(
            "scenario = \"short.toml\"\nsamples = 1\nseed = 1\nthreshold = 0.05\nsuccess_window = \"after\"\n[[vary]]\n{vary}\n"
        )
    };
    let cases: [(&str, &[&str]); 5] = [
        (
            "key = \"run[0].controller.kp.arm_9_joint\"\ndistribution = \"grid\"\nvalues = [1.0]",
            &["small.toml: `vary[0].key`", "no key `arm_9_joint`", "arm_7_joint"],
        ),
        (
            "key = \"plant.factors.nothing\"\ndistribution = \"grid\"\nvalues = [1.0]",
            &["no key `nothing` in `plant.factors`", "arm_7_link"],
        ),
        (
            "key = \"run[0].name\"\ndistribution = \"grid\"\nvalues = [1.0]",
            &["only numbers can be varied"],
        ),
        (
            "key = \"payload[0].mass\"\ndistribution = \"uniform\"\nmin = -2.0\nmax = -1.0",
            &["small.toml: sample 0: `payload[0].mass`", "a finite mass > 0"],
        ),
        (
            "key = \"plant.m_p\"\ndistribution = \"grid\"\nvalues = [1.0]",
            &["no key `m_p` in `plant` (it has: factors)"],
        ),
    ];
    for (i, (vary, needles)) in cases.iter().enumerate() {
        let dir = setup(&format!("bad-{i}"), &with(vary));
        fails(dir.path(), &["sweep", "small.toml", "--out", "o"], needles);
        assert!(!dir.path().join("o").exists(), "case {i}: nothing written");
    }
    let dir = setup(
        "bad-window",
        &with("key = \"payload[0].mass\"\ndistribution = \"grid\"\nvalues = [1.0]").replace("\"after\"", "\"late\""),
    );
    fails(
        dir.path(),
        &["sweep", "small.toml", "--out", "o"],
        &["`success_window`", "before, after"],
    );
}
