//! A paper scenario's per-coordinate values (the controllers' gains, `initial.v`) and its
//! `Γ_α` written as a number, an array or a table by name with `"*"` (`docs/scenario.md`,
//! "Conventions"): every form loads to the same scenario, and a bad name is refused with
//! the names allowed.

use passim::{Scenario, ScenarioError};

const PAPER: &str = include_str!("../../../scenarios/paper.toml");
const PAPER_RIGID: &str = include_str!("../../../scenarios/paper-rigid.toml");
const DRIFT: &str = include_str!("../../../scenarios/drift.toml");
const LOWER: &str = "lower = [6.0, 6.0, 1.0, 0.6, 0.06, 0.06]";
const UPPER: &str = "upper = [24.0, 24.0, 4.0, 2.4, 0.24, 0.24]";

/// `text` with every occurrence of each `(old, new)` replaced (each must occur).
fn with(text: &str, edits: &[(&str, &str)]) -> String {
    let mut out = text.to_string();
    for (old, new) in edits {
        assert!(out.contains(old), "no {old:?}");
        out = out.replace(old, new);
    }
    out
}

fn load(text: &str) -> Scenario {
    Scenario::from_toml(text, "t.toml").unwrap_or_else(|e| panic!("{e}"))
}

fn message(text: &str) -> String {
    let e = Scenario::from_toml(text, "t.toml").expect_err("accepted");
    let m = e.to_string();
    assert!(!m.contains('\n'), "{m}");
    m
}

#[test]
fn tables_by_name_numbers_and_arrays_load_to_the_same_scenario() {
    let by_name = with(
        PAPER,
        &[
            ("kp = [35.0, 35.0, 35.0, 35.0]", "kp = { \"*\" = 35.0 }"),
            ("ki = [25.0, 25.0, 25.0, 25.0]", "ki = 25"),
            (
                "kd = [5.0, 5.0, 5.0, 5.0]",
                "kd = { theta_r = 5.0, theta_l = 5.0, theta_1 = 5.0, theta_2 = 5.0 }",
            ),
            ("gamma = [6.0, 6.0, 6.0, 6.0]", "gamma = { theta_2 = 6.0, \"*\" = 6.0 }"),
            ("kd1 = [20.0, 20.0, 20.0, 20.0]", "kd1 = 20.0"),
            ("gamma_d = [50.0, 50.0, 50.0, 50.0]", "gamma_d = { \"*\" = 50 }"),
            (
                "gamma_alpha = [0.5, 0.5, 0.5, 0.5, 0.5, 0.5]",
                "gamma_alpha = { m_p = 0.5, \"*\" = 0.5 }",
            ),
            ("v = [0.0, 0.0, 0.0, 0.0]", "v = { \"*\" = 0.0 }"),
        ],
    );
    assert_eq!(load(&by_name), load(PAPER));
    // The rigid model adapts `I_2a` too.
    let rigid = with(
        PAPER_RIGID,
        &[("gamma_alpha = [0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5]", "gamma_alpha = 0.5")],
    );
    assert_eq!(load(&rigid), load(PAPER_RIGID));
}

#[test]
fn robust_projection_bounds_by_parameter_name_load_to_the_same_scenario() {
    let by_name = with(
        DRIFT,
        &[
            (
                LOWER,
                "lower = { m_p = 6.0, m_1 = 6.0, m_2 = 1.0, I_p = 0.6, \"*\" = 0.06 }",
            ),
            (
                UPPER,
                "upper = { m_p = 24.0, m_1 = 24.0, m_2 = 4.0, I_p = 2.4, I_1 = 0.24, I_2 = 0.24 }",
            ),
        ],
    );
    let sc = load(DRIFT);
    assert_eq!(load(&by_name), sc);
    // One number for every parameter; written back as arrays, which a sweep's
    // `robust.lower[k]` addresses.
    let all = load(&with(DRIFT, &[(LOWER, "lower = 0.06"), (UPPER, "upper = 24")]));
    let run = all.runs.iter().position(|r| r.name == "apbc-projection").unwrap();
    let passim::AnyController::Apbc(c) = &all.runs[run].controller else {
        panic!("apbc-projection is apbc")
    };
    assert_eq!(
        c.robust,
        Some(passim::control::Robust::Projection {
            lower: vec![0.06; 6],
            upper: vec![24.0; 6]
        })
    );
    assert!(all.to_toml().contains("lower = [0.06, 0.06"), "{}", all.to_toml());
    assert_eq!(Scenario::from_toml(&all.to_toml(), "back.toml").unwrap(), all);
    assert!(sc.to_toml().contains(LOWER), "{}", sc.to_toml());
}

#[test]
fn entries_land_on_their_coordinate_and_parameter() {
    let text = with(
        PAPER,
        &[
            (
                "kd1 = [20.0, 20.0, 20.0, 20.0], gamma_alpha = [0.5, 0.5, 0.5, 0.5, 0.5, 0.5]",
                "kd1 = { theta_1 = 7.0, \"*\" = 20.0 }, gamma_alpha = { I_p = 2.0, \"*\" = 0.5 }",
            ),
            ("v = [0.0, 0.0, 0.0, 0.0]", "v = { theta_l = 0.25, \"*\" = 0.0 }"),
        ],
    );
    let sc = load(&text);
    assert_eq!(sc.initial.v, [0.0, 0.25, 0.0, 0.0]);
    let passim::AnyController::Apbc(c) = &sc.runs[2].controller else {
        panic!("run 2 is apbc")
    };
    assert_eq!(c.kd1, [20.0, 20.0, 7.0, 20.0]);
    assert_eq!(c.gamma_alpha, [0.5, 0.5, 0.5, 2.0, 0.5, 0.5]);
    // Written back in array form, which a sweep's key paths `kd1[2]` address.
    let back = Scenario::from_toml(&sc.to_toml(), "back.toml").unwrap();
    assert_eq!(back, sc);
    assert!(
        sc.to_toml().contains("kd1 = [20.0, 20.0, 7.0, 20.0]"),
        "{}",
        sc.to_toml()
    );
}

#[test]
fn unknown_and_missing_names_are_refused_naming_the_key_and_the_names_allowed() {
    let kp = "kp = [35.0, 35.0, 35.0, 35.0]";
    let m = message(&with(PAPER, &[(kp, "kp = { theta_3 = 1.0, \"*\" = 2.0 }")]));
    assert!(
        m.contains("`run[0].controller.kp.theta_3`") && m.contains("`theta_r`, `theta_l`, `theta_1`, `theta_2`, `*`"),
        "{m}"
    );
    let m = message(&with(PAPER, &[(kp, "kp = { theta_1 = 1.0 }")]));
    assert!(
        m.contains("`run[0].controller.kp`") && m.contains("missing coordinate `theta_r`") && m.contains("\"*\""),
        "{m}"
    );
    let m = message(&with(PAPER, &[("v = [0.0, 0.0, 0.0, 0.0]", "v = { omega_1 = 1.0 }")]));
    assert!(m.contains("`initial.v.omega_1`") && m.contains("`theta_1`"), "{m}");
    // `I_2a` is a parameter of the rigid model only.
    let ga = "gamma_alpha = [0.5, 0.5, 0.5, 0.5, 0.5, 0.5]";
    match Scenario::from_toml(
        &with(PAPER, &[(ga, "gamma_alpha = { I_2a = 1.0, \"*\" = 0.5 }")]),
        "t.toml",
    ) {
        Err(ScenarioError::Invalid { key, allowed, .. }) => {
            assert_eq!(key, "run[2].controller.gamma_alpha.I_2a");
            assert_eq!(allowed, "one of m_p, m_1, m_2, I_p, I_1, I_2");
        }
        other => panic!("{other:?}"),
    }
    let m = message(&with(PAPER, &[(ga, "gamma_alpha = { m_p = 0.5 }")]));
    assert!(
        m.contains("`run[2].controller.gamma_alpha.m_1`") && m.contains("\"*\""),
        "{m}"
    );
    // The projection bounds as `Γ_α`, their ranges as for an array.
    match Scenario::from_toml(
        &with(DRIFT, &[(UPPER, "upper = { I_2a = 1.0, \"*\" = 24.0 }")]),
        "t.toml",
    ) {
        Err(ScenarioError::Invalid { key, allowed, .. }) => {
            assert_eq!(key, "run[2].controller.robust.upper.I_2a");
            assert_eq!(allowed, "one of m_p, m_1, m_2, I_p, I_1, I_2");
        }
        other => panic!("{other:?}"),
    }
    let m = message(&with(DRIFT, &[(LOWER, "lower = { m_p = 6.0 }")]));
    assert!(
        m.contains("`run[2].controller.robust.lower.m_1`") && m.contains("\"*\""),
        "{m}"
    );
    let m = message(&with(DRIFT, &[(LOWER, "lower = { \"*\" = 30.0 }")]));
    assert!(m.contains("`run[2].controller.robust.upper[0]`"), "{m}");
    // Ranges are checked as for an array.
    let m = message(&with(PAPER, &[(kp, "kp = { \"*\" = -35.0 }")]));
    assert!(m.contains("`run[0].controller.kp[0]` = -35"), "{m}");
}
