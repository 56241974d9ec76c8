//! TIAGo (`robots/tiago/tiago.urdf`): the tree, the wheels and the 12 reduced
//! coordinates, and validation of the five inertias the vendored copy repairs.

use std::path::PathBuf;

use passim::model::urdf;
use passim::model::urdf::{UrdfError, UrdfOptions};

fn tiago_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../robots/tiago/tiago.urdf")
}

#[test]
fn tiago_has_twelve_reduced_coordinates_and_its_wheels_are_found() {
    let robot = urdf::load(&tiago_path(), &UrdfOptions::default()).unwrap();
    let names: Vec<&str> = robot.coordinates().iter().map(String::as_str).collect();
    assert_eq!(
        names,
        [
            "wheel_right_joint",
            "wheel_left_joint",
            "torso_lift_joint",
            "head_1_joint",
            "head_2_joint",
            "arm_1_joint",
            "arm_2_joint",
            "arm_3_joint",
            "arm_4_joint",
            "arm_5_joint",
            "arm_6_joint",
            "arm_7_joint",
        ]
    );
    assert_eq!(robot.n(), 12);
    // base_footprint → base_link at 0.0985, wheels at the base_link's origin height.
    assert!((robot.wheels.radius - 0.0985).abs() < 1e-15);
    assert!(robot.wheels.centres[0].y < 0.0 && robot.wheels.centres[1].y > 0.0);
    // Limits come from the file (arm_1_joint: 39 N·m, upper 2.74889357189 rad in tiago.urdf).
    let arm1 = robot.coordinates().iter().position(|c| c == "arm_1_joint").unwrap();
    assert_eq!(robot.limits()[arm1].effort, 39.0);
    assert_eq!(robot.limits()[arm1].upper, 2.74889357189);
    // Given wheel names in the right order give the same robot; reversed is refused.
    let given = UrdfOptions {
        wheels: Some(["wheel_right_joint".into(), "wheel_left_joint".into()]),
        ..UrdfOptions::default()
    };
    assert_eq!(urdf::load(&tiago_path(), &given).unwrap(), robot);
    let reversed = UrdfOptions {
        wheels: Some(["wheel_left_joint".into(), "wheel_right_joint".into()]),
        ..UrdfOptions::default()
    };
    let e = urdf::load(&tiago_path(), &reversed).unwrap_err().to_string();
    assert!(
        e.contains("wheel_left_joint") && e.contains("right = negative y"),
        "{e}"
    );
}

/// Each repaired `<inertia>` line put back as published is rejected, naming the link.
#[test]
fn published_inertias_are_rejected_naming_the_link() {
    let text = std::fs::read_to_string(tiago_path()).unwrap();
    let antenna_fixed =
        r#"<inertia ixx="0.00000002371" ixy="0" ixz="0" iyy="0.00000002833" iyz="0" izz="0.00000003849"/>"#;
    let antenna_published = r#"<inertia ixx="0.00000002371" ixy="0.00000006119" ixz="0.00000001179" iyy="0.00000002833" iyz="0.00000000774" izz="0.00000003849"/>"#;
    let tool_fixed = r#"<inertia ixx="0.000004" ixy="0.0" ixz="0.0" iyy="0.000004" iyz="0.0" izz="0.000004"/>"#;
    let tool_published = r#"<inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.0" iyz="0.0" izz="0.0"/>"#;
    let cases = [
        (
            antenna_fixed,
            antenna_published,
            0,
            "base_antenna_left_link",
            "not positive semi-definite",
        ),
        (
            antenna_fixed,
            antenna_published,
            1,
            "base_antenna_right_link",
            "not positive semi-definite",
        ),
        (tool_fixed, tool_published, 0, "arm_tool_link", "is zero"),
        (tool_fixed, tool_published, 1, "wrist_ft_link", "is zero"),
        (tool_fixed, tool_published, 2, "wrist_ft_tool_link", "is zero"),
    ];
    for (fixed, published, nth, link, why) in cases {
        assert_eq!(text.matches(fixed).count(), if fixed == tool_fixed { 3 } else { 2 });
        let (at, _) = text.match_indices(fixed).nth(nth).unwrap();
        let broken = format!("{}{}{}", &text[..at], published, &text[at + fixed.len()..]);
        let err = urdf::parse(&broken, "tiago.urdf", &UrdfOptions::default()).unwrap_err();
        match &err {
            UrdfError::BadInertia { link: l, .. } => assert_eq!(l, link),
            other => panic!("expected BadInertia for {link}, got {other:?}"),
        }
        let msg = err.to_string();
        assert!(
            msg.starts_with("tiago.urdf: link `") && msg.contains(link) && msg.contains(why),
            "{msg}"
        );
    }
}
