//! The figure schema: kinds, file names, the runs a kind can show, and the default
//! figures of a scenario without `[[figure]]`.

use passim::study::{FigureKind, FigureSpec};
use passim::{Scenario, ScenarioError};

const PAPER: &str = include_str!("../../../scenarios/paper.toml");

/// `paper.toml` without its `[[figure]]` entries.
fn without_figures() -> String {
    let start = PAPER.find("[[figure]]").expect("paper.toml has figures");
    let end = PAPER
        .find("# ---- the paper's three claims")
        .expect("the report section follows");
    format!("{}{}", &PAPER[..start], &PAPER[end..])
}

/// `paper.toml` with one more figure.
fn with_figure(file: &str, kind: &str, runs: &str) -> String {
    let end = PAPER
        .find("# ---- the paper's three claims")
        .expect("the report section follows");
    format!(
        "{}[[figure]]\nfile = \"{file}\"\nkind = \"{kind}\"\nruns = {runs}\ntitle = \"t\"\n\n{}",
        &PAPER[..end],
        &PAPER[end..]
    )
}

fn refusal(text: &str) -> (String, String, String) {
    match Scenario::from_toml(text, "t.toml") {
        Err(ScenarioError::Invalid {
            key, value, allowed, ..
        }) => (key, value, allowed),
        other => panic!("expected a range error, got {other:?}"),
    }
}

#[test]
fn a_scenario_without_figures_gets_the_default_figures() {
    let sc = Scenario::from_toml(&without_figures(), "t.toml").expect("valid");
    assert!(sc.figures.is_empty());
    let figs = sc.figures_to_draw();
    let files: Vec<&str> = figs.iter().map(|f| f.file.as_str()).collect();
    assert_eq!(
        files,
        [
            "tracking.png",
            "errors.png",
            "log-errors.png",
            "torques.png",
            "path.png",
            "lyapunov.png",
            "alpha.png",
            "disturbance-estimate.png"
        ]
    );
    let all: Vec<String> = sc.runs.iter().map(|r| r.name.clone()).collect();
    assert_eq!(figs[0].runs, all, "tracking shows every run");
    let alpha = figs.iter().find(|f| f.kind == FigureKind::Alpha).expect("alpha");
    assert_eq!(alpha.runs, ["apbc-nominal", "apbc-disturbed"]);
    let v = figs.iter().find(|f| f.kind == FigureKind::Lyapunov).expect("lyapunov");
    assert_eq!(
        v.runs,
        ["pbc-nominal", "apbc-nominal", "pbc-disturbed", "apbc-disturbed"]
    );
    // The defaults are valid figures of the scenario.
    let mut with_defaults = sc.clone();
    with_defaults.figures = figs;
    with_defaults.validate("t.toml").expect("the default figures validate");
    // A scenario with figures draws exactly those.
    let paper = Scenario::from_toml(PAPER, "paper.toml").expect("valid");
    assert_eq!(paper.figures_to_draw(), paper.figures);
}

#[test]
fn only_pid_runs_get_no_adaptive_default_figures() {
    let text = without_figures();
    let mut sc = Scenario::from_toml(&text, "t.toml").expect("valid");
    sc.runs.retain(|r| r.name.starts_with("pid"));
    sc.report = None;
    let kinds: Vec<FigureKind> = sc.figures_to_draw().iter().map(|f| f.kind).collect();
    assert!(!kinds.contains(&FigureKind::Alpha) && !kinds.contains(&FigureKind::Lyapunov));
    assert!(kinds.contains(&FigureKind::LogErrors));
}

#[test]
fn figure_files_end_in_png_or_svg() {
    for ok in ["a.svg", "b.png", "C.SVG"] {
        Scenario::from_toml(&with_figure(ok, "errors", "[\"pid-nominal\"]"), "t.toml")
            .unwrap_or_else(|e| panic!("{ok}: {e}"));
    }
    for bad in ["a.pdf", "a.jpg", ".svg", "a"] {
        let (key, value, allowed) = refusal(&with_figure(bad, "errors", "[\"pid-nominal\"]"));
        assert!(key.starts_with("figure[") && key.ends_with("].file"), "{key}");
        assert!(value.contains(bad), "{value}");
        assert!(allowed.contains(".png or .svg"), "{allowed}");
    }
}

#[test]
fn adaptive_kinds_refuse_runs_without_the_state_they_show() {
    for (kind, run, allowed) in [
        ("alpha", "pbc-nominal", "\"apbc\""),
        ("disturbance-estimate", "pid-disturbed", "\"apbc\""),
        ("lyapunov", "pid-nominal", "\"pbc\" or \"apbc\""),
    ] {
        let (key, value, msg) = refusal(&with_figure("x.png", kind, &format!("[\"{run}\"]")));
        assert!(key.ends_with("].runs"), "{key}");
        assert!(value.contains(run), "{value}");
        assert!(msg.contains(allowed) && msg.contains(kind), "{msg}");
    }
    for (kind, run) in [
        ("alpha", "apbc-disturbed"),
        ("disturbance-estimate", "apbc-nominal"),
        ("lyapunov", "pbc-nominal"),
        ("log-errors", "pid-nominal"),
        ("tracking", "pid-nominal\", \"apbc-nominal"),
    ] {
        Scenario::from_toml(&with_figure("x.png", kind, &format!("[\"{run}\"]")), "t.toml")
            .unwrap_or_else(|e| panic!("{kind}: {e}"));
    }
}

#[test]
fn the_paper_scenario_has_the_adaptive_and_log_figures() {
    let sc = Scenario::from_toml(PAPER, "paper.toml").expect("valid");
    for kind in [
        FigureKind::LogErrors,
        FigureKind::Alpha,
        FigureKind::DisturbanceEstimate,
        FigureKind::Lyapunov,
    ] {
        assert!(sc.figures.iter().any(|f| f.kind == kind), "no {kind:?} figure");
    }
}

#[test]
fn every_figure_kind_is_named_as_the_scenario_file_spells_it() {
    let mut names = Vec::new();
    for kind in FigureKind::ALL {
        // The name is the TOML spelling: a `[[figure]]` entry with it reads back as `kind`.
        let spec: FigureSpec = toml::from_str(&format!(
            "file = \"f.png\"\nkind = \"{}\"\nruns = [\"a\"]\ntitle = \"t\"",
            kind.name()
        ))
        .expect("a figure entry");
        assert_eq!(spec.kind, kind);
        assert_eq!(FigureKind::from_name(kind.name()), Some(kind));
        names.push(kind.name());
    }
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), FigureKind::ALL.len());
    assert_eq!(FigureKind::from_name("bars"), None);
    assert_eq!(FigureKind::from_name("Errors"), None);
}
