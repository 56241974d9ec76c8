//! Checks of the paths a command is given, with the one-line messages of a usage error:
//! an input directory, and an output file of a given kind.

use std::path::Path;

use crate::Result;

use crate::usage;

/// Refuses `dir` when it is not a directory (naming whether it exists at all).
pub fn check_input_dir(dir: &Path) -> Result<()> {
    if dir.is_dir() {
        return Ok(());
    }
    let what = if dir.exists() {
        "is not a directory"
    } else {
        "no such directory"
    };
    Err(usage(format!("{}: {what}", dir.display())))
}

/// Refuses an output `out` (the `--out` argument) whose name does not end in `.extension`,
/// that is a directory, or that exists without `force`.
pub fn check_out_file(out: &Path, extension: &str, force: bool) -> Result<()> {
    if out.extension().and_then(|e| e.to_str()) != Some(extension) {
        return Err(usage(format!(
            "--out {}: expected a file name ending in .{extension}",
            out.display()
        )));
    }
    if out.is_dir() {
        return Err(usage(format!("--out {}: is a directory", out.display())));
    }
    if out.exists() && !force {
        return Err(usage(format!(
            "--out {}: file exists; pass --force to overwrite it",
            out.display()
        )));
    }
    Ok(())
}
