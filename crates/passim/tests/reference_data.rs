//! Comparison of both models with the independent reference values in `tests/data/`
//! (made by `references/pinocchio_rigid.py` and `references/sympy_models.py`; see
//! `references/README.md`).
//!
//! Every entry must agree to `TOL` relative to `max(1, |reference|)`: an absolute
//! tolerance of 1e-10 for entries of size up to 1, a relative one above. The references
//! agree with each other to about 1e-14, so this leaves room only for round-off.

use std::path::PathBuf;

use nalgebra::SMatrix;
use passim::{MobileManipulator, ModelKind, Parameters, Vector4, Vector5};
use serde_json::Value;

/// Allowed difference, relative to `max(1, |reference|)`.
const TOL: f64 = 1e-10;

/// The 12 parameter names every case must give.
const PARAM_NAMES: [&str; 12] = [
    "m_p", "m_1", "m_2", "I_p", "I_1", "I_2", "I_2a", "r", "D", "l1", "l2", "g",
];

fn load(file: &str) -> Value {
    let path: PathBuf = [env!("CARGO_MANIFEST_DIR"), "tests", "data", file].iter().collect();
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{} is not valid JSON: {e}", path.display()))
}

fn number(v: &Value, what: &str) -> f64 {
    v.as_f64()
        .unwrap_or_else(|| panic!("{what}: expected a number, found {v}"))
}

/// A vector (`[..]`, R entries) or a matrix (list of R rows of C entries).
fn matrix<const R: usize, const C: usize>(case: &Value, key: &str, ctx: &str) -> SMatrix<f64, R, C> {
    let what = format!("{ctx}, \"{key}\"");
    let v = case.get(key).unwrap_or_else(|| panic!("{what}: missing"));
    let rows = v.as_array().unwrap_or_else(|| panic!("{what}: expected an array"));
    assert_eq!(rows.len(), R, "{what}: expected {R} rows");
    let mut m = SMatrix::<f64, R, C>::zeros();
    for (i, row) in rows.iter().enumerate() {
        if C == 1 && !row.is_array() {
            m[(i, 0)] = number(row, &what);
            continue;
        }
        let cols = row
            .as_array()
            .unwrap_or_else(|| panic!("{what}: row {i} is not an array"));
        assert_eq!(cols.len(), C, "{what}: row {i} should have {C} entries");
        for (j, x) in cols.iter().enumerate() {
            m[(i, j)] = number(x, &what);
        }
    }
    m
}

fn parameters(case: &Value, ctx: &str) -> Parameters {
    let obj = case["params"]
        .as_object()
        .unwrap_or_else(|| panic!("{ctx}: \"params\" missing"));
    for name in PARAM_NAMES {
        assert!(obj.contains_key(name), "{ctx}: parameter {name} missing");
    }
    let mut p = Parameters::default();
    for (name, value) in obj {
        p.set(name, number(value, ctx))
            .unwrap_or_else(|e| panic!("{ctx}: cannot set {name}: {e}"));
    }
    p
}

/// Collects every disagreement, so that one run reports all of them.
#[derive(Default)]
struct Report {
    compared: usize,
    max_error: f64,
    failures: Vec<String>,
    failed_cases: std::collections::BTreeSet<usize>,
}

impl Report {
    fn check<const R: usize, const C: usize>(
        &mut self,
        (index, ctx): (usize, &str),
        quantity: &str,
        got: &SMatrix<f64, R, C>,
        want: &SMatrix<f64, R, C>,
    ) {
        let mut worst: Option<(usize, usize, f64)> = None;
        for i in 0..R {
            for j in 0..C {
                self.compared += 1;
                let err = (got[(i, j)] - want[(i, j)]).abs() / want[(i, j)].abs().max(1.0);
                self.max_error = self.max_error.max(err);
                if (err > TOL || err.is_nan()) && worst.is_none_or(|(_, _, e)| err > e) {
                    worst = Some((i, j, err));
                }
            }
        }
        if let Some((i, j, err)) = worst {
            self.fail(
                index,
                format!(
                    "{ctx}: {quantity}{} = {:.17e}, reference {:.17e} (scaled error {err:.2e} > {TOL:e})",
                    if C == 1 {
                        format!("[{i}]")
                    } else {
                        format!("[{i}][{j}]")
                    },
                    got[(i, j)],
                    want[(i, j)]
                ),
            );
        }
    }

    fn fail(&mut self, index: usize, message: String) {
        self.failures.push(message);
        self.failed_cases.insert(index);
    }
}

/// Compares `kind` with every case of `file`. `sympy` adds the reduced quantities.
/// `perturb` modifies the parameters before the comparison (for the sensitivity tests).
fn compare(file: &str, kind: ModelKind, sympy: bool, perturb: &dyn Fn(&mut Parameters)) -> Report {
    let data = load(file);
    let cases = data["cases"]
        .as_array()
        .unwrap_or_else(|| panic!("{file}: \"cases\" missing"));
    assert_eq!(cases.len(), 20, "{file}: expected 20 cases");
    let mut report = Report::default();
    for (index, case) in cases.iter().enumerate() {
        let ctx = format!("{file} case {index}");
        let at = (index, ctx.as_str());
        let mut p = parameters(case, &ctx);
        perturb(&mut p);
        let alpha = p.alpha();
        let robot = MobileManipulator::new(kind, p.geometry());
        let q: Vector5 = matrix(case, "q", &ctx);
        let qdot: Vector5 = matrix(case, "qdot", &ctx);

        let full = robot.full(&q, &qdot, &alpha);
        report.check(at, "M", &full.m, &matrix(case, "M", &ctx));
        report.check(at, "C qdot", &(full.c * qdot), &matrix(case, "Cqdot", &ctx));
        report.check(at, "G", &full.g, &matrix(case, "G", &ctx));
        if !sympy {
            continue;
        }
        let v: Vector4 = matrix(case, "v", &ctx);
        let tau: Vector4 = matrix(case, "tau", &ctx);
        report.check(at, "C", &full.c, &matrix(case, "C", &ctx));
        report.check(at, "S", &robot.s_matrix(&q), &matrix(case, "S", &ctx));
        report.check(at, "Sdot", &robot.s_dot(&q, &v), &matrix(case, "Sdot", &ctx));
        report.check(at, "S v (= qdot)", &(robot.s_matrix(&q) * v), &qdot);
        let red = robot.reduced(&q, &v, &alpha);
        report.check(at, "D", &red.d, &matrix(case, "D", &ctx));
        report.check(at, "F", &red.f, &matrix(case, "F", &ctx));
        report.check(at, "N", &red.n, &matrix(case, "N", &ctx));
        let vdot_ref: Vector4 = matrix(case, "vdot", &ctx);
        match robot.forward_dynamics(&q, &v, &alpha, &tau) {
            Ok(vdot) => report.check(at, "vdot", &vdot, &vdot_ref),
            Err(e) => report.fail(index, format!("{ctx}: vdot: forward_dynamics failed: {e}")),
        }
        // With v_r = v and v̇_r the reference v̇, the regressor reproduces the torque.
        let y = robot.regressor(&q, &v, &v, &vdot_ref);
        report.check(at, "Y alpha (= tau)", &(y * alpha), &tau);
    }
    report
}

fn assert_agrees(file: &str, kind: ModelKind, sympy: bool) {
    assert_eq!(
        load(file)["model"].as_str(),
        Some(kind.name()),
        "{file}: written for another model"
    );
    let report = compare(file, kind, sympy, &|_| {});
    assert!(
        report.failures.is_empty(),
        "{} disagreement(s) with {file}, in case(s) {:?}:\n{}",
        report.failures.len(),
        report.failed_cases,
        report.failures.join("\n")
    );
    eprintln!("{file}: largest scaled error {:.2e}", report.max_error);
    // M, C qdot, G; then C, S, Sdot, S v, D, F, N, vdot, Y alpha.
    let per_case = if sympy {
        25 + 5 + 5 + 25 + 20 + 20 + 5 + 16 + 16 + 4 + 4 + 4
    } else {
        25 + 5 + 5
    };
    assert_eq!(
        report.compared,
        20 * per_case,
        "{file}: not every quantity was compared"
    );
}

#[test]
fn rigid_matches_pinocchio() {
    assert_agrees("rigid_pinocchio.json", ModelKind::Rigid, false);
}

#[test]
fn rigid_matches_sympy() {
    assert_agrees("rigid_sympy.json", ModelKind::Rigid, true);
}

#[test]
fn paper_matches_sympy() {
    assert_agrees("paper_sympy.json", ModelKind::Paper, true);
}

/// The comparison is sensitive: a relative change of 1e-6 in one parameter, or the
/// other model, is reported.
#[test]
fn comparison_detects_wrong_models_and_parameters() {
    let files: [(&str, ModelKind, bool); 3] = [
        ("rigid_pinocchio.json", ModelKind::Rigid, false),
        ("rigid_sympy.json", ModelKind::Rigid, true),
        ("paper_sympy.json", ModelKind::Paper, true),
    ];
    for (file, kind, sympy) in files {
        // The wheel geometry (r, D) enters only the reduced quantities.
        let names: &[&str] = if sympy {
            &["m_p", "m_2", "I_p", "I_2", "l2", "r", "D"]
        } else {
            &["m_p", "m_2", "I_p", "I_2", "l2"]
        };
        for &name in names {
            let report = compare(file, kind, sympy, &|p: &mut Parameters| {
                let value = p.get(name).unwrap();
                p.set(name, value * (1.0 + 1e-6)).unwrap();
            });
            assert_eq!(
                report.failed_cases.len(),
                20,
                "{file}: a change of {name} by 1e-6 is reported only in cases {:?}",
                report.failed_cases
            );
        }
        let other = match kind {
            ModelKind::Paper => ModelKind::Rigid,
            ModelKind::Rigid => ModelKind::Paper,
        };
        let report = compare(file, other, sympy, &|_| {});
        assert_eq!(
            report.failed_cases.len(),
            20,
            "{file} against the {} model: only cases {:?} disagree",
            other.name(),
            report.failed_cases
        );
    }
}
