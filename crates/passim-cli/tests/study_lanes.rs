//! `passim paper` and `passim run` write the same bytes whatever the lane width of the
//! batched kernel (`PASSIM_SIMD`) and the thread count: runs sharing a controller kind are
//! simulated together, and each is the scalar loop's run bit for bit.

use std::fs;
use std::path::Path;
use std::process::{Command, Output};

mod common;
use common::{assert_bad_simd_refused, short_paper_scenario, snapshot, TempDir, BIN};
use passim::study::IntegratorName;
use passim::AnyController;

fn passim(dir: &Path, simd: &str, args: &[&str]) -> Output {
    Command::new(BIN)
        .current_dir(dir)
        .env("PASSIM_SIMD", simd)
        .args(args)
        .output()
        .unwrap()
}

/// Runs `args` + `--out <simd>-<threads>` at every lane width and thread count, and asserts
/// that every output directory and stdout equal the scalar loop's on one thread.
fn same_bytes_at_every_width(dir: &Path, args: &[&str], widths: &[&str]) {
    let run = |simd: &str, threads: &str| {
        let out = format!("{simd}-{threads}");
        let mut all = args.to_vec();
        all.extend(["--out", &out, "--threads", threads]);
        let o = passim(dir, simd, &all);
        // 3: a run diverged (every file written).
        assert!(
            matches!(o.status.code(), Some(0 | 3)),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        (o.status.code(), o.stdout, snapshot(&dir.join(&out)))
    };
    let (code, stdout, want) = run("scalar", "1");
    assert!(want.iter().any(|(name, _)| name.ends_with(".csv")));
    for &simd in widths {
        for threads in ["1", "2"] {
            let (c, so, got) = run(simd, threads);
            assert_eq!(c, code, "PASSIM_SIMD={simd} --threads {threads}: exit code");
            assert_eq!(
                got.iter().map(|f| &f.0).collect::<Vec<_>>(),
                want.iter().map(|f| &f.0).collect::<Vec<_>>()
            );
            for ((name, a), (_, b)) in got.iter().zip(&want) {
                assert!(a == b, "PASSIM_SIMD={simd} --threads {threads}: {name} differs");
            }
            assert!(so == stdout, "PASSIM_SIMD={simd} --threads {threads}: stdout differs");
        }
    }
}

/// The paper's study: its pid, pbc and apbc runs, nominal beside disturbed (whose
/// disturbance switches on mid-run), batched two by two.
#[test]
fn paper_writes_the_same_bytes_at_every_lane_width() {
    let dir = TempDir::new("study-lanes", "paper");
    same_bytes_at_every_width(dir.path(), &["paper", "--no-plots"], &["2", "4", "8"]);
}

/// More runs of one controller kind than lanes (a partial last batch), every kind, and a
/// lane diverging beside lanes that complete.
#[test]
fn run_with_many_runs_of_one_kind_writes_the_same_bytes() {
    let dir = TempDir::new("study-lanes", "many");
    let mut sc = short_paper_scenario(1.0, 0.4);
    sc.figures.clear();
    sc.report = None;
    let mut extra = Vec::new();
    for (k, gain) in [0.6, 1.4, 2.0, 25.0].into_iter().enumerate() {
        for run in &sc.runs {
            let mut r = run.clone();
            r.name = format!("{}-{k}", run.name);
            match &mut r.controller {
                AnyController::Pid(c) => c.kp = c.kp.map(|x| x * gain),
                AnyController::Pbc(c) => c.kd1 = c.kd1.map(|x| x * gain),
                AnyController::Apbc(c) => c.gamma_d = c.gamma_d.map(|x| x * gain),
                _ => {}
            }
            extra.push(r);
        }
    }
    sc.runs.extend(extra);
    sc.simulation.divergence_bound = 20.0;
    fs::write(dir.path().join("many.toml"), sc.to_toml()).unwrap();
    let probe = passim(
        dir.path(),
        "scalar",
        &["run", "many.toml", "--out", "probe", "--no-plots"],
    );
    let summary = fs::read_to_string(dir.path().join("probe/summary.json")).unwrap();
    assert!(
        probe.status.code() == Some(3) && summary.contains("\"completed\""),
        "some runs diverge, others complete: {summary}"
    );
    same_bytes_at_every_width(dir.path(), &["run", "many.toml", "--no-plots"], &["2", "4", "8"]);
}

/// A scenario the batched kernel does not cover (the adaptive integrator) runs on the
/// scalar loop, with the same bytes.
#[test]
fn an_unbatched_scenario_writes_the_same_bytes() {
    let dir = TempDir::new("study-lanes", "dopri5");
    let mut sc = short_paper_scenario(0.5, 0.2);
    sc.figures.clear();
    sc.report = None;
    sc.simulation.integrator = IntegratorName::Dopri5;
    assert!(!passim::sim::batchable(&sc, 0));
    fs::write(dir.path().join("dopri5.toml"), sc.to_toml()).unwrap();
    same_bytes_at_every_width(dir.path(), &["run", "dopri5.toml", "--no-plots"], &["4"]);
}

/// `passim paper` reads `PASSIM_SIMD` too: a bad value is one line, exit code 2, and no
/// output directory.
#[test]
fn a_bad_simd_setting_stops_paper_before_any_output() {
    let dir = TempDir::new("study-lanes", "bad");
    let out = passim(dir.path(), "3", &["paper", "--no-plots", "--out", "out"]);
    assert_bad_simd_refused(&out, &dir.path().join("out"));
}
