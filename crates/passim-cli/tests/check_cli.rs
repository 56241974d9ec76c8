//! `passim check FILE.urdf`: a clean file exits 0, a file with errors lists them (one per
//! line, with severity and line) and exits 1, `--repair OUT` writes a copy that passes
//! and refuses to overwrite OUT without `--force`.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod common;
use common::{TempDir, BIN};

fn passim(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().expect("the passim binary runs")
}

fn robots() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots")
}

fn stdout(out: &Output) -> String {
    String::from_utf8_lossy(&out.stdout).into_owned()
}

const LINK1_INERTIA: &str = r#"<inertia ixx="0.12" ixy="0" ixz="0" iyy="0.12" iyz="0" izz="0.12"/>"#;
const BAD_LINK1_INERTIA: &str = r#"<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.12"/>"#;
const THETA1_LIMIT: &str =
    "    <limit lower=\"-3.14159265\" upper=\"3.14159265\" effort=\"100\" velocity=\"10\"/>\n  </joint>\n  <joint name=\"theta2\"";

/// paper-rigid.urdf with link1's inertia against the triangle inequality and no
/// `<limit>` on theta1, written to `dir`.
fn bad_file(dir: &TempDir) -> PathBuf {
    let text = fs::read_to_string(robots().join("paper-rigid.urdf")).unwrap();
    assert_eq!(text.matches(LINK1_INERTIA).count(), 1);
    assert_eq!(text.matches(THETA1_LIMIT).count(), 1);
    let bad = text
        .replace(LINK1_INERTIA, BAD_LINK1_INERTIA)
        .replace(THETA1_LIMIT, "  </joint>\n  <joint name=\"theta2\"");
    let path = dir.path().join("bad.urdf");
    fs::write(&path, bad).unwrap();
    path
}

#[test]
fn a_clean_file_exits_0() {
    for file in ["paper-rigid.urdf", "tiago/tiago.urdf"] {
        let path = robots().join(file);
        let out = passim(&["check", path.to_str().unwrap()]);
        let text = stdout(&out);
        assert_eq!(out.status.code(), Some(0), "{file}: {text}");
        assert!(
            out.stderr.is_empty(),
            "{file}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(
            text.contains(": info: wheels: right `wheel_right_joint`, left `wheel_left_joint`"),
            "{text}"
        );
        assert!(
            text.trim_end().ends_with(", 0 warnings") || file.contains("tiago"),
            "{text}"
        );
        assert!(text.contains(": 0 errors, "), "{text}");
    }
    let rigid = robots().join("paper-rigid.urdf");
    let text = stdout(&passim(&["check", rigid.to_str().unwrap()]));
    assert!(
        text.contains("radius 0.1 m (the wheel centres' height above the root frame), 0.5 m apart"),
        "{text}"
    );
}

#[test]
fn errors_are_listed_one_per_line_and_exit_1() {
    let dir = TempDir::new("passim-check", "findings");
    let bad = bad_file(&dir);
    let name = bad.display().to_string();
    let out = passim(&["check", &name]);
    let text = stdout(&out);
    assert_eq!(out.status.code(), Some(1), "{text}");
    assert!(out.stderr.is_empty());
    let lines: Vec<&str> = text.lines().collect();
    assert!(
        lines
            .iter()
            .any(|l| l.starts_with(&format!("{name}: line 28: error: link `link1`"))
                && l.contains("triangle inequality")
                && l.contains("[0.01, 0.01, 0.12]")),
        "{text}"
    );
    assert!(
        lines
            .iter()
            .any(|l| l.starts_with(&format!("{name}: line 50: warning: joint `theta1`")) && l.contains("no <limit>")),
        "{text}"
    );
    assert_eq!(lines.last().unwrap(), &format!("{name}: 1 error, 1 warning"));
    // The wheels are still found, on the repaired inertia.
    assert!(text.contains("info: wheels:"), "{text}");
}

#[test]
fn repair_writes_a_copy_that_passes_and_refuses_to_overwrite() {
    let dir = TempDir::new("passim-check", "repair");
    let bad = bad_file(&dir);
    let out_path = dir.path().join("fixed.urdf");
    let (bad_s, out_s) = (bad.to_str().unwrap(), out_path.to_str().unwrap());
    let out = passim(&["check", bad_s, "--repair", out_s]);
    let text = stdout(&out);
    // The copy has the warning left, no error: exit 0.
    assert_eq!(out.status.code(), Some(0), "{text}");
    assert!(
        text.contains("line 28: repaired: link `link1` (12 kg)")
            && text
                .contains("[ixx, ixy, ixz, iyy, iyz, izz] (0.01, 0, 0, 0.01, 0, 0.12) -> (0.06, 0, 0, 0.06, 0, 0.12)"),
        "{text}"
    );
    assert!(
        text.contains(&format!(
            "wrote {out_s}: 1 inertia repaired; {out_s}: 0 errors, 1 warning"
        )),
        "{text}"
    );
    // Only the inertia's changed values differ.
    let (before, after) = (
        fs::read_to_string(&bad).unwrap(),
        fs::read_to_string(&out_path).unwrap(),
    );
    let changed: Vec<(&str, &str)> = before.lines().zip(after.lines()).filter(|(a, b)| a != b).collect();
    assert_eq!(
        changed,
        [(
            format!("      {BAD_LINK1_INERTIA}").as_str(),
            r#"      <inertia ixx="0.06" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.12"/>"#
        )]
    );
    assert_eq!(before.lines().count(), after.lines().count());
    // The copy passes `passim check` and loads.
    let again = passim(&["check", out_s]);
    assert_eq!(again.status.code(), Some(0), "{}", stdout(&again));
    let zeros = passim(&["dynamics", "--urdf", out_s, "--q=0,0,0,0,0,0,0", "--v=0,0,0,0"]);
    assert_eq!(
        zeros.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&zeros.stderr)
    );
    // OUT exists: refused without --force, left as it is.
    fs::write(&out_path, "keep").unwrap();
    let refused = passim(&["check", bad_s, "--repair", out_s]);
    assert_eq!(refused.status.code(), Some(2));
    let err = String::from_utf8_lossy(&refused.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(
        err.starts_with("error: --repair ") && err.contains("exists") && err.contains("--force"),
        "{err}"
    );
    assert!(refused.stdout.is_empty());
    assert_eq!(fs::read_to_string(&out_path).unwrap(), "keep");
    let forced = passim(&["check", bad_s, "--repair", out_s, "--force"]);
    assert_eq!(forced.status.code(), Some(0), "{}", stdout(&forced));
    assert_eq!(fs::read_to_string(&out_path).unwrap(), after);
}

#[test]
fn bad_arguments_and_unreadable_files_exit_2() {
    let rigid = robots().join("paper-rigid.urdf");
    let rigid = rigid.to_str().unwrap();
    let cases: &[(&[&str], &[&str])] = &[
        (
            &["check", "/nonexistent/robot.urdf"],
            &["/nonexistent/robot.urdf", "cannot read"],
        ),
        (
            &["check", rigid, "--wheels", "wheel_right_joint"],
            &["--wheels", "RIGHT,LEFT"],
        ),
        (&["check", rigid, "--wheel-radius", "-0.1"], &["--wheel-radius", "> 0"]),
        (&["check", rigid, "--force"], &["--repair"]),
    ];
    for (args, expected) in cases {
        let out = passim(args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(err.starts_with("error"), "{err}");
        for e in *expected {
            assert!(err.contains(e), "{args:?}: {e:?} not in {err}");
        }
        assert!(out.stdout.is_empty(), "{args:?}");
    }
    // Wheels named that are not wheels: a finding (exit 1), not bad input.
    let out = passim(&["check", rigid, "--wheels", "theta1,wheel_left_joint"]);
    assert_eq!(out.status.code(), Some(1), "{}", stdout(&out));
    assert!(
        stdout(&out).contains("error: wheels: joint `theta1`"),
        "{}",
        stdout(&out)
    );
}
