//! Figures of a study (PNG, drawn with plotters and an embedded font, so they render on
//! a machine without system fonts).

use std::path::Path;

use anyhow::Result;
use passim::{FigureSpec, Scenario};

use crate::study::RunResult;

/// Draws `spec` from `runs` into `path`.
pub fn draw_figure(_scenario: &Scenario, _spec: &FigureSpec, _runs: &[&RunResult], _path: &Path) -> Result<()> {
    anyhow::bail!("figures are not implemented yet")
}
