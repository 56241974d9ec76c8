//! Every way a URDF file can fail to be a differential-drive mobile manipulator gets its
//! `UrdfError`, naming the file and the joint or link.

use std::path::PathBuf;

use passim::model::urdf;
use passim::model::urdf::{UrdfError, UrdfOptions};

fn rigid() -> String {
    std::fs::read_to_string(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../robots/paper-rigid.urdf")).unwrap()
}

/// A broken file, the kind of error it must give, and words its message must hold.
type Case = (String, fn(&UrdfError) -> bool, Vec<&'static str>);

fn error(text: &str) -> UrdfError {
    urdf::parse(text, "robot.urdf", &UrdfOptions::default()).unwrap_err()
}

fn assert_message(e: &UrdfError, words: &[&str]) {
    let m = e.to_string();
    assert!(m.starts_with("robot.urdf: "), "{m}");
    for w in words {
        assert!(m.contains(w), "expected {w:?} in {m}");
    }
}

#[test]
fn structural_errors_name_the_joint_or_link() {
    let t = rigid();
    let extra_joint = |joint: &str| t.replace("</robot>", &format!("{joint}</robot>"));
    let cases: Vec<Case> = vec![
        (
            t.replace(
                "<link name=\"wheel_left\"/>",
                "<link name=\"wheel_left\"/><link name=\"wheel_left\"/>",
            ),
            |e| matches!(e, UrdfError::Duplicate { .. }),
            vec!["link", "wheel_left", "twice"],
        ),
        (
            t.replace("<child link=\"link2\"/>", "<child link=\"link3\"/>"),
            |e| matches!(e, UrdfError::UnknownLink { .. }),
            vec!["theta2", "link3"],
        ),
        (
            t.replace("name=\"theta1\" type=\"revolute\"", "name=\"theta1\" type=\"planar\""),
            |e| matches!(e, UrdfError::UnsupportedJoint { .. }),
            vec!["theta1", "planar"],
        ),
        (
            t.replace(
                "name=\"theta1\" type=\"revolute\"",
                "name=\"theta1\" type=\"spherical\"",
            ),
            |e| matches!(e, UrdfError::UnsupportedJoint { .. }),
            vec!["theta1", "spherical"],
        ),
        (
            extra_joint("<joint name=\"back\" type=\"fixed\"><parent link=\"link2\"/><child link=\"base\"/></joint>"),
            |e| matches!(e, UrdfError::NotATree { .. }),
            vec!["loop"],
        ),
        (
            extra_joint("<joint name=\"second\" type=\"fixed\"><parent link=\"base\"/><child link=\"link2\"/></joint>"),
            |e| matches!(e, UrdfError::NotATree { .. }),
            vec!["link2", "theta2", "second"],
        ),
        (
            t.replace("</robot>", "<link name=\"stray\"/></robot>"),
            |e| matches!(e, UrdfError::NotATree { .. }),
            vec!["several", "stray"],
        ),
        (
            t.replace("<mass value=\"2\"/>", "<mass value=\"-2\"/>"),
            |e| matches!(e, UrdfError::BadNumber { .. }),
            vec!["link2", "mass", "-2"],
        ),
        (
            t.replace(
                "<origin xyz=\"0 0 0.5\" rpy=\"0 0 0\"/>",
                "<origin xyz=\"0 0 1e12\" rpy=\"0 0 0\"/>",
            ),
            |e| matches!(e, UrdfError::BadNumber { .. }),
            vec!["theta2", "origin xyz", "1e9"],
        ),
        (
            t.replace("<axis xyz=\"0 -1 0\"/>", "<axis xyz=\"0 0 0\"/>"),
            |e| matches!(e, UrdfError::BadNumber { .. }),
            vec!["theta2", "axis"],
        ),
        (
            t.replace(
                "<inertia ixx=\"0\" ixy=\"0\" ixz=\"0\" iyy=\"0.12\" iyz=\"0\" izz=\"0.12\"/>",
                "<inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.12\"/>",
            ),
            |e| matches!(e, UrdfError::BadInertia { .. }),
            vec!["link2", "triangle"],
        ),
        (
            // One wheel's axis turned in the ground plane: horizontal, not collinear.
            t.replacen("<axis xyz=\"0 1 0\"/>", "<axis xyz=\"0.1 1 0\"/>", 1),
            |e| matches!(e, UrdfError::Wheels { .. }),
            vec!["wheel_right_joint", "wheel_left_joint", "not collinear"],
        ),
        (
            // A third continuous joint on the root: the wheels cannot be found.
            t.replace(
                "name=\"theta1\" type=\"revolute\"",
                "name=\"theta1\" type=\"continuous\"",
            ),
            |e| matches!(e, UrdfError::Wheels { .. }),
            vec!["found 3", "theta1", "--wheels"],
        ),
        (
            // Wheels below the root frame: no radius from the height.
            t.replace("0 -0.25 0.1", "0 -0.25 -0.1")
                .replace("0 0.25 0.1", "0 0.25 -0.1"),
            |e| matches!(e, UrdfError::Wheels { .. }),
            vec!["height", "--wheel-radius", "model.wheel_radius"],
        ),
        (
            "<robot name=\"x\"><link name=\"a\"/>".to_string(),
            |e| matches!(e, UrdfError::NotXml { .. }),
            vec!["not a complete XML document", "truncated"],
        ),
        (
            // A wrong number of components: the parser's message, without serde's `custom:`.
            t.replace("<axis xyz=\"0 -1 0\"/>", "<axis xyz=\"0 -1\"/>"),
            |e| matches!(e, UrdfError::Parse { .. }) && !e.to_string().contains("custom:"),
            vec!["not a valid URDF", "element count"],
        ),
    ];
    for (text, kind, words) in cases {
        let e = error(&text);
        assert!(kind(&e), "{words:?}: got {e:?}");
        assert_message(&e, &words);
    }
}

#[test]
fn options_are_checked() {
    let t = rigid();
    let bad_g = UrdfOptions {
        gravity: f64::NAN,
        ..UrdfOptions::default()
    };
    assert!(matches!(
        urdf::parse(&t, "robot.urdf", &bad_g),
        Err(UrdfError::BadOption { option: "gravity", .. })
    ));
    let same = UrdfOptions {
        wheels: Some(["wheel_left_joint".into(), "wheel_left_joint".into()]),
        ..UrdfOptions::default()
    };
    assert_message(&urdf::parse(&t, "robot.urdf", &same).unwrap_err(), &["same joint"]);
    // A given radius overrides the height.
    let r = UrdfOptions {
        wheel_radius: Some(0.2),
        ..UrdfOptions::default()
    };
    let robot = urdf::parse(&t, "robot.urdf", &r).unwrap();
    assert_eq!(robot.wheels.radius, 0.2);
    // θ̇ per unit right-wheel rate is r / 2D, forward speed r / 2 (paper eq. 8).
    assert!((robot.wheels.base_columns[0][2] - 0.2 / 0.5).abs() < 1e-15);
    assert!((robot.wheels.base_columns[0][0] - 0.1).abs() < 1e-15);
    let missing = urdf::load(std::path::Path::new("/nonexistent/x.urdf"), &UrdfOptions::default()).unwrap_err();
    assert!(matches!(missing, UrdfError::Read { .. }));
    assert!(missing.to_string().starts_with("/nonexistent/x.urdf: cannot read"));
}

/// The rigid robot written as xacro: a property, an include, the arm in a macro.
const XACRO: &str = r#"<?xml version="1.0"?>
<robot name="arm" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:property name="wheel_radius" value="0.1"/>
  <xacro:include filename="wheels.xacro"/>
  <link name="base"/>
  <xacro:macro name="arm" params="parent">
    <link name="link1"/>
  </xacro:macro>
  <xacro:arm parent="base"/>
</robot>
"#;

#[test]
fn xacro_is_refused_with_its_line() {
    // Each xacro construct alone, on the line the message names.
    let cases: Vec<(String, u32, Vec<&str>)> = vec![
        (XACRO.to_string(), 3, vec!["`<xacro:property>`", "`wheel_radius`"]),
        (
            XACRO.replace("  <xacro:property name=\"wheel_radius\" value=\"0.1\"/>\n", ""),
            3,
            vec!["`<xacro:include>`", "wheels.xacro"],
        ),
        (
            XACRO
                .replace("  <xacro:property name=\"wheel_radius\" value=\"0.1\"/>\n", "")
                .replace("  <xacro:include filename=\"wheels.xacro\"/>\n", ""),
            4,
            vec!["`<xacro:macro>`", "`arm`"],
        ),
        (
            rigid().replace("<origin xyz=\"0 -0.25 0.1\"", "<origin xyz=\"0 -0.25 ${wheel_radius}\""),
            41,
            vec!["attribute `xyz=\"0 -0.25 ${wheel_radius}\"`", "`<origin>`", "substitution"],
        ),
        (
            rigid().replace("<mass value=\"2\"/>", "<mass value=\"$(arg arm_mass)\"/>"),
            34,
            vec!["`value=\"$(arg arm_mass)\"`", "`<mass>`"],
        ),
        (
            // An element of the xacro namespace under another prefix.
            rigid().replace(
                "<robot name=\"paper-rigid\">",
                "<robot name=\"paper-rigid\" xmlns:x=\"http://ros.org/wiki/xacro\"><x:if value=\"1\"/>",
            ),
            14,
            vec!["`<x:if>`"],
        ),
        (
            // A xacro attribute on a plain element.
            rigid().replace(
                "<robot name=\"paper-rigid\">",
                "<robot name=\"paper-rigid\" xmlns:xacro=\"http://www.ros.org/wiki/xacro\" xacro:targetNamespace=\"x\">",
            ),
            14,
            vec!["attribute `xacro:targetNamespace`", "`<robot>`"],
        ),
        (
            // The prefix used without its declaration: not even well-formed XML.
            rigid().replace("<link name=\"wheel_left\"/>", "<xacro:wheel side=\"left\"/>"),
            23,
            vec!["`xacro:wheel`", "undeclared"],
        ),
    ];
    for (text, line, words) in cases {
        let e = error(&text);
        assert!(
            matches!(e, UrdfError::Xacro { line: l, .. } if l == line),
            "{words:?}: got {e:?}"
        );
        let mut words = words;
        words.extend(["is xacro, not URDF", "xacro robot.urdf.xacro > robot.urdf"]);
        let m = e.to_string();
        assert!(m.starts_with(&format!("robot.urdf: line {line}: ")), "{m}");
        assert_message(&e, &words);
    }
    // The namespace declared but not used (an expanded file keeps it): accepted.
    let declared = rigid().replace(
        "<robot name=\"paper-rigid\">",
        "<robot name=\"paper-rigid\" xmlns:xacro=\"http://www.ros.org/wiki/xacro\">",
    );
    assert!(urdf::parse(&declared, "robot.urdf", &UrdfOptions::default()).is_ok());
}

#[test]
fn text_that_is_not_xml_is_named_as_such() {
    let cases: [(&str, &[&str]); 4] = [
        ("", &["no root element"]),
        (
            "PK\u{3}\u{4} a zip file",
            &["not a complete XML document", "line 1, column 1"],
        ),
        (
            "<robot name=\"r\">\n  <link name=\"a\">\n</robot>\n",
            &["line 3", "expected 'link' tag"],
        ),
        (
            "<robot name=\"r\">\n  <link name=\"a\"/>\n  <joint",
            &["line 3", "truncated"],
        ),
    ];
    for (text, words) in cases {
        let e = error(text);
        assert!(matches!(e, UrdfError::NotXml { .. }), "{text:?}: got {e:?}");
        assert_message(&e, words);
    }
}

#[test]
fn a_massless_moving_subtree_is_refused() {
    let t = rigid();
    // link2 without its <inertial>: theta2 moves nothing.
    let no_link2 = t.replace(
        "<link name=\"link2\">\n    <inertial>\n      <origin xyz=\"0.25 0 0\" rpy=\"0 0 0\"/>\n      <mass value=\"2\"/>\n      \
         <inertia ixx=\"0\" ixy=\"0\" ixz=\"0\" iyy=\"0.12\" iyz=\"0\" izz=\"0.12\"/>\n    </inertial>\n  </link>",
        "<link name=\"link2\"/>\n  <link name=\"tool\"/>",
    );
    assert_ne!(no_link2, t);
    // A fixed tool under link2: in theta2's subtree too.
    let with_tool = no_link2.replace(
        "</robot>",
        "<joint name=\"tool_joint\" type=\"fixed\"><parent link=\"link2\"/><child link=\"tool\"/></joint></robot>",
    );
    let e = error(&with_tool);
    match &e {
        UrdfError::MasslessSubtree { joint, links, mass, .. } => {
            assert_eq!(joint, "theta2");
            assert_eq!(links, &["link2".to_string(), "tool".to_string()]);
            assert_eq!(*mass, 0.0);
        }
        other => panic!("expected MasslessSubtree, got {other:?}"),
    }
    assert_message(&e, &["joint `theta2`", "links `link2`, `tool`", "0 kg", "singular"]);
    // Massless wheels are fine (the base carries them), and so is a massless link whose
    // subtree has mass: link1 without mass, link2 with.
    let no_link1 = t.replace(
        "<mass value=\"12\"/>\n      <inertia ixx=\"0.12\"",
        "<mass value=\"0\"/>\n      <inertia ixx=\"0\"",
    );
    assert_ne!(no_link1, t);
    let no_link1 = no_link1.replace(
        "<inertia ixx=\"0\" ixy=\"0\" ixz=\"0\" iyy=\"0.12\" iyz=\"0\" izz=\"0.12\"/>\n    </inertial>\n  </link>\n  <link name=\"link2\">",
        "<inertia ixx=\"0\" ixy=\"0\" ixz=\"0\" iyy=\"0\" iyz=\"0\" izz=\"0\"/>\n    </inertial>\n  </link>\n  <link name=\"link2\">",
    );
    assert!(urdf::parse(&no_link1, "robot.urdf", &UrdfOptions::default()).is_ok());
    // A massless link with rotational inertia about the axis is not singular either.
    let inertia_only = t.replace("<mass value=\"2\"/>", "<mass value=\"0\"/>");
    assert!(urdf::parse(&inertia_only, "robot.urdf", &UrdfOptions::default()).is_ok());
}
