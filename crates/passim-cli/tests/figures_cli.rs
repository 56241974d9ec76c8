//! The figures a study writes: defaults for a scenario without `[[figure]]`, SVG files,
//! identical PNG bytes on every run, and the text around them (report, stderr).

use std::fs;
use std::path::Path;
use std::process::{Command, Output};

use passim::study::{FigureKind, FigureSpec, IntegratorName};
use passim::Scenario;

mod common;
use common::{short_paper_scenario, snapshot, TempDir, BIN};

fn passim(dir: &Path, args: &[&str]) -> Output {
    let out = Command::new(BIN).current_dir(dir).args(args).output().unwrap();
    assert!(
        out.status.success(),
        "passim {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// The paper's scenario shortened to 2 s (disturbed from 1 s), without a report.
fn short() -> Scenario {
    let mut sc = short_paper_scenario(2.0, 1.0);
    sc.report = None;
    sc
}

fn write(dir: &Path, name: &str, sc: &Scenario) {
    let text = sc.to_toml();
    Scenario::from_toml(&text, name).expect("the test scenario is valid");
    fs::write(dir.join(name), text).unwrap();
}

#[test]
fn a_scenario_without_figures_gets_the_default_figures() {
    let tmp = TempDir::new("figures-cli", "defaults");
    let mut sc = short();
    sc.figures.clear();
    write(tmp.path(), "s.toml", &sc);
    passim(tmp.path(), &["run", "s.toml", "--out", "out"]);
    let out = tmp.path().join("out");
    let report = fs::read_to_string(out.join("report.md")).unwrap();
    for f in [
        "tracking.png",
        "errors.png",
        "log-errors.png",
        "torques.png",
        "path.png",
        "lyapunov.png",
        "alpha.png",
        "disturbance-estimate.png",
    ] {
        let bytes = fs::read(out.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"), "{f} is not a PNG");
        assert!(report.contains(&format!("]({f})")), "report.md does not show {f}");
    }
}

#[test]
fn svg_figures_are_svg_and_every_file_is_identical_on_a_second_run() {
    let tmp = TempDir::new("figures-cli", "svg");
    let mut sc = short();
    let spec = |file: &str, kind, runs: &[&str]| FigureSpec {
        file: file.into(),
        kind,
        runs: runs.iter().map(|r| r.to_string()).collect(),
        title: format!("test {file}"),
        time: None,
    };
    sc.figures = vec![
        spec("errors.svg", FigureKind::Errors, &["pid-disturbed", "apbc-disturbed"]),
        spec("tracking.png", FigureKind::Tracking, &["pid-nominal", "apbc-nominal"]),
        spec("alpha.svg", FigureKind::Alpha, &["apbc-disturbed"]),
    ];
    write(tmp.path(), "s.toml", &sc);
    passim(tmp.path(), &["run", "s.toml", "--out", "a", "--threads", "1"]);
    passim(tmp.path(), &["run", "s.toml", "--out", "b", "--threads", "2"]);
    let (a, b) = (snapshot(&tmp.path().join("a")), snapshot(&tmp.path().join("b")));
    assert_eq!(a.len(), b.len());
    for ((name, x), (_, y)) in a.iter().zip(&b) {
        assert!(x == y, "{name} differs between two runs");
    }
    for f in ["errors.svg", "alpha.svg"] {
        let text = fs::read_to_string(tmp.path().join("a").join(f)).expect("SVG is text");
        assert!(text.starts_with("<svg") && text.trim_end().ends_with("</svg>"), "{f}");
        assert!(text.contains(&format!("test {f}")), "{f}: no title");
    }
}

#[test]
fn the_report_and_messages_read_right() {
    let tmp = TempDir::new("figures-cli", "text");
    let mut sc = short();
    sc.runs.retain(|r| r.name == "apbc-disturbed");
    sc.figures.clear();
    write(tmp.path(), "one.toml", &sc);
    let out = passim(tmp.path(), &["run", "one.toml", "--out", "one"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains(": 1 run,"), "{err}");
    assert!(
        !err.contains("1 runs") && !err.contains(" 1 CSV, summary.json, report.md and 1 figures"),
        "{err}"
    );
    let report = fs::read_to_string(tmp.path().join("one/report.md")).unwrap();
    assert!(report.contains("integrator RK4, step 0.001 s"), "{report}");
    assert!(!report.contains("Rk4"));
    assert!(
        report.contains("RMS θ_R | RMS θ_L") && !report.contains("θl"),
        "{report}"
    );

    sc.simulation.integrator = IntegratorName::Dopri5;
    sc.simulation.rtol = 1e-8;
    sc.simulation.atol = 1e-10;
    write(tmp.path(), "dopri.toml", &sc);
    passim(tmp.path(), &["run", "dopri.toml", "--out", "dopri", "--no-plots"]);
    let report = fs::read_to_string(tmp.path().join("dopri/report.md")).unwrap();
    assert!(report.contains("(dopri5), rtol 1e-8, atol 1e-10"), "{report}");
    assert!(
        !report.contains("step 0.001"),
        "an adaptive integrator has no fixed step"
    );
}
