//! The XML pass over a URDF file's text before `urdf-rs` reads it: the document must be
//! well-formed XML with a `<robot>` root, and must not be xacro (macros, includes,
//! properties and `${…}` / `$(…)` substitutions, which `urdf-rs` silently drops or
//! misreads). It also records where the links, joints and inertias are in the text, for
//! `passim check` and its `--repair` (`super::lint`).

use std::collections::HashMap;
use std::ops::Range;

use super::urdf::UrdfError;

/// What the file must be expanded with, as the refusal of xacro says.
pub const XACRO_HINT: &str = "expand the file first (`xacro robot.urdf.xacro > robot.urdf`)";

/// The names of an `<inertia>` element's six attributes, in [`InertiaSpan::values`] order.
pub const INERTIA_ATTRIBUTES: [&str; 6] = ["ixx", "ixy", "ixz", "iyy", "iyz", "izz"];

/// Where a link's `<inertial><inertia …/>` is in the text.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct InertiaSpan {
    /// Line (from 1) of the `<inertia>` element.
    pub line: u32,
    /// Byte range of each attribute's value (between the quotes), in
    /// [`INERTIA_ATTRIBUTES`] order; `None` when the attribute is absent.
    pub values: [Option<Range<usize>>; 6],
}

/// Where the links and joints of a URDF file are, found by [`scan`].
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct XmlIndex {
    /// Line (from 1) of each `<link>` element (children of `<robot>`), by name.
    pub link_lines: HashMap<String, u32>,
    /// Line of each `<joint>` element (children of `<robot>`), by name.
    pub joint_lines: HashMap<String, u32>,
    /// The joints that have a `<limit>` element.
    pub joints_with_limit: Vec<String>,
    /// Each link's `<inertial><inertia>`, by link name.
    pub inertias: HashMap<String, InertiaSpan>,
}

fn is_xacro_uri(uri: &str) -> bool {
    uri.trim_end_matches('/').ends_with("wiki/xacro")
}

/// The qualified name of the element whose start tag begins at byte `start` (`<` there).
fn element_qname(text: &str, start: usize) -> &str {
    let rest = &text[start + 1..];
    let end = rest
        .find(|c: char| c.is_whitespace() || c == '/' || c == '>')
        .unwrap_or(rest.len());
    &rest[..end]
}

/// The `xacro:` name on line `row` (from 1) of `text`, for an undeclared prefix.
fn xacro_name_on_line(text: &str, row: u32) -> Option<String> {
    let line = text.lines().nth(row.checked_sub(1)? as usize)?;
    let at = line.find("xacro:")?;
    let name: String = line[at..]
        .chars()
        .take_while(|c| c.is_alphanumeric() || matches!(c, ':' | '_' | '-' | '.'))
        .collect();
    Some(name)
}

/// A short excerpt of an attribute value for a message (at most 40 characters).
fn excerpt(value: &str) -> String {
    let mut s: String = value.chars().take(40).collect();
    if s.len() < value.len() {
        s.push('…');
    }
    s
}

/// Parses `text` as XML, refuses xacro and a root other than `<robot>`, and indexes the
/// links, joints and inertias. `file` names the file in errors.
pub fn scan(text: &str, file: &str) -> Result<XmlIndex, UrdfError> {
    let options = roxmltree::ParsingOptions {
        allow_dtd: true,
        ..roxmltree::ParsingOptions::default()
    };
    let doc = roxmltree::Document::parse_with_options(text, options).map_err(|e| not_xml(text, file, &e))?;
    let xacro = |line: u32, what: String| UrdfError::Xacro {
        file: file.to_string(),
        line,
        what,
    };
    let line_of = |pos: usize| doc.text_pos_at(pos).row;
    for node in doc.descendants().filter(|n| n.is_element()) {
        let start = node.range().start;
        let qname = element_qname(text, start);
        if node.tag_name().namespace().is_some_and(is_xacro_uri) || qname.starts_with("xacro:") {
            let what = match node.attribute("name").or_else(|| node.attribute("filename")) {
                Some(name) => format!("element `<{qname}>` `{}`", excerpt(name)),
                None => format!("element `<{qname}>`"),
            };
            return Err(xacro(line_of(start), what));
        }
        for attr in node.attributes() {
            let aname = &text[attr.range_qname()];
            if attr.namespace().is_some_and(is_xacro_uri) || aname.starts_with("xacro:") {
                return Err(xacro(
                    line_of(attr.range().start),
                    format!("attribute `{aname}` of `<{qname}>`"),
                ));
            }
            let value = attr.value();
            if value.contains("${") || value.contains("$(") {
                return Err(xacro(
                    line_of(attr.range().start),
                    format!(
                        "attribute `{aname}=\"{}\"` of `<{qname}>` (a substitution)",
                        excerpt(value)
                    ),
                ));
            }
        }
    }
    let root = doc.root_element();
    if root.tag_name().name() != "robot" {
        return Err(UrdfError::Parse {
            file: file.to_string(),
            reason: format!(
                "its root element is `<{}>` (line {}), not `<robot>`",
                element_qname(text, root.range().start),
                line_of(root.range().start)
            ),
        });
    }
    let mut index = XmlIndex::default();
    for child in root.children().filter(|n| n.is_element()) {
        let Some(name) = child.attribute("name") else { continue };
        let line = line_of(child.range().start);
        match child.tag_name().name() {
            "link" => {
                index.link_lines.insert(name.to_string(), line);
                let inertia = child
                    .children()
                    .find(|n| n.has_tag_name("inertial"))
                    .and_then(|i| i.children().find(|n| n.has_tag_name("inertia")));
                if let Some(inertia) = inertia {
                    let values = INERTIA_ATTRIBUTES.map(|a| {
                        inertia
                            .attributes()
                            .find(|at| at.name() == a && at.namespace().is_none())
                            .map(|at| at.range_value())
                    });
                    index.inertias.insert(
                        name.to_string(),
                        InertiaSpan {
                            line: line_of(inertia.range().start),
                            values,
                        },
                    );
                }
            }
            "joint" => {
                index.joint_lines.insert(name.to_string(), line);
                if child.children().any(|n| n.has_tag_name("limit")) {
                    index.joints_with_limit.push(name.to_string());
                }
            }
            _ => {}
        }
    }
    Ok(index)
}

/// The error for text that is not well-formed XML: xacro's undeclared `xacro:` prefix,
/// a truncated file, or a line and column.
fn not_xml(text: &str, file: &str, e: &roxmltree::Error) -> UrdfError {
    use roxmltree::Error as E;
    if let E::UnknownNamespace(prefix, pos) = e {
        if prefix == "xacro" {
            let what = match xacro_name_on_line(text, pos.row) {
                Some(name) => format!("`{name}` (prefix `xacro` undeclared)"),
                None => "a `xacro:` name (prefix `xacro` undeclared)".to_string(),
            };
            return UrdfError::Xacro {
                file: file.to_string(),
                line: pos.row,
                what,
            };
        }
    }
    let reason = match e {
        E::UnexpectedEndOfStream | E::UnclosedRootNode => format!(
            "the text ends (line {}) before its root element is closed: the file is truncated",
            text.lines().count().max(1)
        ),
        E::NoRootNode => "it has no root element (the file is empty or not XML)".to_string(),
        other => {
            let pos = other.pos();
            let message = other.to_string().replace(&format!(" at {pos}"), "");
            format!("line {}, column {}: {message}", pos.row, pos.col)
        }
    };
    UrdfError::NotXml {
        file: file.to_string(),
        reason,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indexes_links_joints_limits_and_inertias() {
        let text = "<robot name=\"r\">\n  <link name=\"a\">\n    <inertial><mass value=\"1\"/>\n      \
                    <inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"2\" iyz=\"0\" izz=\"3\"/>\n    </inertial>\n  </link>\n  \
                    <link name=\"b\"/>\n  <joint name=\"j\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/>\
                    <limit lower=\"0\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>\n</robot>\n";
        let index = scan(text, "r.urdf").unwrap();
        assert_eq!(index.link_lines["a"], 2);
        assert_eq!(index.link_lines["b"], 7);
        assert_eq!(index.joint_lines["j"], 8);
        assert_eq!(index.joints_with_limit, vec!["j".to_string()]);
        let span = &index.inertias["a"];
        assert_eq!(span.line, 4);
        let values: Vec<&str> = span.values.iter().map(|r| &text[r.clone().unwrap()]).collect();
        assert_eq!(values, ["1", "0", "0", "2", "0", "3"]);
    }

    #[test]
    fn refuses_a_root_that_is_not_robot() {
        let e = scan("<sdf version=\"1.6\"/>", "r.sdf").unwrap_err().to_string();
        assert!(e.contains("`<sdf>`") && e.contains("not `<robot>`"), "{e}");
    }
}
