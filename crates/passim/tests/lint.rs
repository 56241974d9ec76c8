//! `passim::model::lint`: every finding of `passim check` on small broken URDF files, and
//! `repair` of inertias (the repaired text loads, and differs only in the repaired
//! attribute values).

use std::path::PathBuf;

use passim::model::lint::{self, Finding, Severity};
use passim::model::urdf;
use passim::model::urdf::{UrdfError, UrdfOptions};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn rigid() -> String {
    std::fs::read_to_string(repo().join("robots/paper-rigid.urdf")).unwrap()
}

fn check(text: &str) -> Vec<Finding> {
    lint::check(text, "robot.urdf", &UrdfOptions::default()).unwrap()
}

fn count(findings: &[Finding], severity: Severity) -> usize {
    findings.iter().filter(|f| f.severity == severity).count()
}

/// The finding whose message holds every word, with its severity and line.
fn find<'a>(findings: &'a [Finding], severity: Severity, line: Option<u32>, words: &[&str]) -> &'a Finding {
    findings
        .iter()
        .find(|f| words.iter().all(|w| f.message.contains(w)))
        .filter(|f| f.severity == severity && f.line == line)
        .unwrap_or_else(|| panic!("no {severity:?} at {line:?} with {words:?} in {findings:#?}"))
}

const LINK1_INERTIA: &str = r#"<inertia ixx="0.12" ixy="0" ixz="0" iyy="0.12" iyz="0" izz="0.12"/>"#;
const THETA1_LIMIT: &str =
    "    <axis xyz=\"0 0 1\"/>\n    <limit lower=\"-3.14159265\" upper=\"3.14159265\" effort=\"100\" velocity=\"10\"/>\n";
const THETA2_LIMIT: &str = r#"<axis xyz="0 -1 0"/>
    <limit lower="-3.14159265" upper="3.14159265" effort="100" velocity="10"/>"#;

/// paper-rigid.urdf with a bad inertia, a missing and an inconsistent limit, a mimic
/// joint and a massless tool on a revolute joint.
fn broken() -> String {
    let t = rigid();
    for s in [LINK1_INERTIA, THETA1_LIMIT, THETA2_LIMIT] {
        assert_eq!(t.matches(s).count(), 1, "{s}");
    }
    t.replace(
        LINK1_INERTIA,
        r#"<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.12"/>"#,
    )
    .replace(THETA1_LIMIT, "    <axis xyz=\"0 0 1\"/>\n")
    .replace(
        THETA2_LIMIT,
        r#"<axis xyz="0 -1 0"/>
    <limit lower="1" upper="-1" effort="100" velocity="0"/>"#,
    )
    .replace(
        "</robot>",
        r#"  <link name="tool"/>
  <joint name="tool_joint" type="revolute">
    <parent link="link2"/>
    <child link="tool"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
    <mimic joint="theta2"/>
  </joint>
</robot>"#,
    )
}

#[test]
fn a_clean_file_has_no_errors_and_names_its_wheels() {
    let findings = check(&rigid());
    assert_eq!(count(&findings, Severity::Error), 0, "{findings:#?}");
    assert_eq!(count(&findings, Severity::Warning), 0, "{findings:#?}");
    find(
        &findings,
        Severity::Info,
        None,
        &[
            "right `wheel_right_joint`",
            "left `wheel_left_joint`",
            "radius 0.1 m",
            "0.5 m apart",
        ],
    );
    let given = UrdfOptions {
        wheel_radius: Some(0.2),
        ..UrdfOptions::default()
    };
    let findings = lint::check(&rigid(), "robot.urdf", &given).unwrap();
    find(&findings, Severity::Info, None, &["radius 0.2 m (given)"]);
}

#[test]
fn every_problem_is_listed_with_its_line() {
    let findings = check(&broken());
    // The loader stops at the first of them (the mimic joint); check lists all.
    assert!(matches!(
        urdf::parse(&broken(), "robot.urdf", &UrdfOptions::default()),
        Err(UrdfError::Mimic { .. })
    ));
    find(
        &findings,
        Severity::Error,
        Some(28),
        &["link `link1`", "triangle inequality", "[0.01, 0.01, 0.12]"],
    );
    find(
        &findings,
        Severity::Warning,
        Some(50),
        &["joint `theta1`", "no <limit>"],
    );
    find(
        &findings,
        Severity::Error,
        Some(56),
        &["joint `theta2`", "lower = 1 > upper = -1"],
    );
    find(
        &findings,
        Severity::Warning,
        Some(56),
        &["joint `theta2`", "velocity = 0"],
    );
    find(
        &findings,
        Severity::Error,
        Some(64),
        &["joint `tool_joint` mimics `theta2`"],
    );
    find(
        &findings,
        Severity::Error,
        Some(64),
        &["joint `tool_joint` moves link `tool`", "0 kg", "singular"],
    );
    find(&findings, Severity::Info, None, &["wheels:", "radius 0.1 m"]);
    assert_eq!(count(&findings, Severity::Error), 4, "{findings:#?}");
    assert_eq!(count(&findings, Severity::Warning), 2, "{findings:#?}");
    // Display: `line N: severity: message`.
    let first = findings.iter().find(|f| f.severity == Severity::Error).unwrap();
    assert!(first.to_string().starts_with("line 28: error: link `link1`"), "{first}");
}

#[test]
fn unsupported_joints_and_point_masses_reuse_the_loader_messages() {
    let t = rigid()
        .replace("name=\"theta2\" type=\"revolute\"", "name=\"theta2\" type=\"floating\"")
        .replace(
            LINK1_INERTIA,
            r#"<inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>"#,
        );
    let findings = check(&t);
    let floating = urdf::parse(
        &rigid().replace("name=\"theta2\" type=\"revolute\"", "name=\"theta2\" type=\"floating\""),
        "robot.urdf",
        &UrdfOptions::default(),
    )
    .unwrap_err()
    .to_string();
    let f = find(&findings, Severity::Error, Some(57), &["joint `theta2` is floating"]);
    assert_eq!(format!("robot.urdf: {}", f.message), floating);
    find(&findings, Severity::Error, Some(28), &["link `link1`", "a point mass"]);
    // The rest was checked on the repaired and fixed copy: the wheels were found.
    find(&findings, Severity::Info, None, &["wheels:"]);
}

#[test]
fn structural_errors_stop_the_later_checks() {
    let t = rigid().replace("<child link=\"link2\"/>", "<child link=\"link3\"/>");
    let findings = check(&t);
    find(
        &findings,
        Severity::Error,
        Some(57),
        &["joint `theta2` refers to link `link3`"],
    );
    find(&findings, Severity::Info, None, &["not checked"]);
    // No wheels could be found without a radius: an error, not a crash.
    let low = rigid()
        .replace("0 -0.25 0.1", "0 -0.25 -0.1")
        .replace("0 0.25 0.1", "0 0.25 -0.1");
    find(&check(&low), Severity::Error, None, &["wheels:", "--wheel-radius"]);
}

#[test]
fn unreadable_files_are_errors_not_findings() {
    for text in [
        "",
        "<robot name=\"r\"><link name=\"a\"/>",
        "<robot xmlns:xacro=\"http://www.ros.org/wiki/xacro\"><xacro:include filename=\"x\"/></robot>",
    ] {
        assert!(
            lint::check(text, "robot.urdf", &UrdfOptions::default()).is_err(),
            "{text}"
        );
        assert!(lint::repair(text, "robot.urdf").is_err(), "{text}");
    }
}

#[test]
fn repair_changes_only_the_bad_inertia_values_and_the_result_passes() {
    let t = rigid().replace(
        LINK1_INERTIA,
        r#"<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.12"/>"#,
    );
    assert!(urdf::parse(&t, "robot.urdf", &UrdfOptions::default()).is_err());
    let (fixed, repairs) = lint::repair(&t, "robot.urdf").unwrap();
    assert_eq!(repairs.len(), 1);
    assert_eq!(repairs[0].link, "link1");
    assert_eq!(repairs[0].line, 28);
    // Principal moments (0.01, 0.01, 0.12) → (0.06, 0.06, 0.12): only ixx and iyy change.
    let changed: Vec<(&str, &str)> = t.lines().zip(fixed.lines()).filter(|(a, b)| a != b).collect();
    assert_eq!(
        changed,
        [(
            r#"      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.12"/>"#,
            r#"      <inertia ixx="0.06" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.12"/>"#
        )]
    );
    assert_eq!(t.lines().count(), fixed.lines().count());
    urdf::parse(&fixed, "robot.urdf", &UrdfOptions::default()).unwrap();
    assert_eq!(count(&check(&fixed), Severity::Error), 0);
    // A clean file is left as it is.
    let (same, none) = lint::repair(&rigid(), "robot.urdf").unwrap();
    assert_eq!(same, rigid());
    assert!(none.is_empty());
}

/// The published TIAGo inertias (the five lines `robots/tiago/tiago.urdf.patch` changes)
/// put back, then repaired: the file loads, the wrist links get the hand repair exactly,
/// the antennas a rigid inertia with their largest moment kept.
#[test]
fn repair_of_the_published_tiago_file() {
    let shipped = std::fs::read_to_string(repo().join("robots/tiago/tiago.urdf")).unwrap();
    let antenna_fixed =
        r#"<inertia ixx="0.00000002371" ixy="0" ixz="0" iyy="0.00000002833" iyz="0" izz="0.00000003849"/>"#;
    let antenna_published = r#"<inertia ixx="0.00000002371" ixy="0.00000006119" ixz="0.00000001179" iyy="0.00000002833" iyz="0.00000000774" izz="0.00000003849"/>"#;
    let tool_fixed = r#"<inertia ixx="0.000004" ixy="0.0" ixz="0.0" iyy="0.000004" iyz="0.0" izz="0.000004"/>"#;
    let tool_published = r#"<inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.0" iyz="0.0" izz="0.0"/>"#;
    let published = shipped
        .replace(antenna_fixed, antenna_published)
        .replace(tool_fixed, tool_published);
    let findings = check(&published);
    assert_eq!(count(&findings, Severity::Error), 5, "{findings:#?}");
    let (fixed, repairs) = lint::repair(&published, "tiago.urdf").unwrap();
    let links: Vec<&str> = repairs.iter().map(|r| r.link.as_str()).collect();
    assert_eq!(
        links,
        [
            "base_antenna_left_link",
            "base_antenna_right_link",
            "arm_tool_link",
            "wrist_ft_link",
            "wrist_ft_tool_link"
        ]
    );
    let robot = urdf::parse(&fixed, "tiago.urdf", &UrdfOptions::default()).unwrap();
    assert_eq!(robot.n(), 12);
    assert_eq!(count(&check(&fixed), Severity::Error), 0);
    // The wrists: the hand repair's values, the zero products left as written.
    assert_eq!(
        fixed
            .matches(r#"<inertia ixx="4e-6" ixy="0.0" ixz="0.0" iyy="4e-6" iyz="0.0" izz="4e-6"/>"#)
            .count(),
        3
    );
    for r in &repairs[..2] {
        let (before, after) = (r.moments_before(), r.moments_after());
        assert!(before[0] < 0.0);
        assert!(
            after[0] > 0.0 && after[0] + after[1] >= after[2] * (1.0 - 1e-9),
            "{after:?}"
        );
        assert!((after[2] - before[2]).abs() <= 1e-9 * before[2]);
    }
    // Nothing else changed: the same lines but the five <inertia> lines.
    let changed = published.lines().zip(fixed.lines()).filter(|(a, b)| a != b).count();
    assert_eq!(changed, 5);
}
