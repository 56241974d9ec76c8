//! Tells a scenario file from a sweep file by its top-level keys, so that passing one
//! to the other's subcommand says which subcommand the file is for.

use std::path::Path;

/// Top-level keys only a scenario has, the most telling first.
const SCENARIO_KEYS: [&str; 11] = [
    "run",
    "simulation",
    "model",
    "initial",
    "reference",
    "plant",
    "disturbance",
    "perturbation",
    "metrics",
    "figure",
    "report",
];
/// Top-level keys only a sweep file has, the most telling first.
const SWEEP_KEYS: [&str; 7] = [
    "vary",
    "samples",
    "scenario",
    "seed",
    "threshold",
    "success_window",
    "runs",
];

/// What a TOML file is, by its top-level keys.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FileKind {
    /// A scenario (`passim run`).
    Scenario,
    /// A sweep file (`passim sweep`).
    Sweep,
}

/// The kind of `text` when its top-level keys are those of one kind only; `None` when it
/// is not TOML, has no key of either kind, or has keys of both.
pub fn file_kind(text: &str) -> Option<FileKind> {
    let table: toml::Table = text.parse().ok()?;
    let scenario = table.keys().any(|k| SCENARIO_KEYS.contains(&k.as_str()));
    let sweep = table.keys().any(|k| SWEEP_KEYS.contains(&k.as_str()));
    match (scenario, sweep) {
        (true, false) => Some(FileKind::Scenario),
        (false, true) => Some(FileKind::Sweep),
        _ => None,
    }
}

/// The keys of `text` that mark it as `kind`, for messages: `` `vary`, `samples` ``.
fn marks(text: &str, kind: FileKind) -> String {
    let keys: &[&str] = match kind {
        FileKind::Scenario => &SCENARIO_KEYS,
        FileKind::Sweep => &SWEEP_KEYS,
    };
    let table: toml::Table = text.parse().unwrap_or_default();
    let found: Vec<String> = keys
        .iter()
        .filter(|k| table.contains_key(**k))
        .take(3)
        .map(|k| format!("`{k}`"))
        .collect();
    found.join(", ")
}

/// The one-line message for a file of the wrong kind given to `passim run` (a sweep
/// file) or `passim sweep` (a scenario): which subcommand it is for. `None` when the file
/// is of the kind `expected`, or of no clear kind.
pub fn wrong_kind(path: &Path, text: &str, expected: FileKind) -> Option<String> {
    let kind = file_kind(text).filter(|k| *k != expected)?;
    let file = path.display();
    Some(match kind {
        FileKind::Sweep => format!(
            "{file}: a sweep file (top-level {}), not a scenario: run it with `passim sweep {file} --out DIR`",
            marks(text, kind)
        ),
        FileKind::Scenario => format!(
            "{file}: a scenario file (top-level {}), not a sweep file: run it with `passim run {file} --out DIR`",
            marks(text, kind)
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_files_are_told_apart() {
        let paper = include_str!("../../../scenarios/paper.toml");
        let sweep = include_str!("../../../scenarios/robustness.toml");
        assert_eq!(file_kind(paper), Some(FileKind::Scenario));
        assert_eq!(file_kind(sweep), Some(FileKind::Sweep));
        assert_eq!(file_kind("name = \"x\""), None);
        assert_eq!(file_kind("run = 1\nvary = 2"), None);
        assert_eq!(file_kind("not toml ["), None);
        assert_eq!(wrong_kind(Path::new("p.toml"), paper, FileKind::Scenario), None);
        let m = wrong_kind(Path::new("r.toml"), sweep, FileKind::Scenario).unwrap();
        assert!(m.starts_with("r.toml: a sweep file (top-level `"), "{m}");
        assert!(m.ends_with("run it with `passim sweep r.toml --out DIR`"), "{m}");
    }
}
