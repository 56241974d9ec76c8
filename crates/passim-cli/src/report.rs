//! `report.md` and the one-screen summary table.

use passim::Scenario;

use crate::output::status_text;
use crate::study::RunResult;

/// The summary table printed on stdout: RMS error per coordinate in each window.
pub fn summary_table(scenario: &Scenario, runs: &[RunResult]) -> String {
    let mut s = String::new();
    s.push_str(&format!("scenario {} (model {})\n", scenario.name, scenario.model.name.name()));
    for w in &scenario.metrics.windows {
        s.push_str(&format!(
            "RMS error over {} s [rad]\n{:<18} {:>10} {:>10} {:>10} {:>10}  status\n",
            w.name, "run", "theta_r", "theta_l", "theta_1", "theta_2"
        ));
        for r in runs {
            let st = r.windows.iter().find(|x| x.window == w.name);
            let cells: Vec<String> = match st {
                Some(st) => st.rms.iter().map(|v| format!("{v:>10.4e}")).collect(),
                None => vec![format!("{:>10}", "-"); 4],
            };
            s.push_str(&format!("{:<18} {}  {}\n", r.name, cells.join(" "), status_text(&r.outcome.status)));
        }
    }
    s
}

/// The Markdown report.
pub fn report_markdown(scenario: &Scenario, runs: &[RunResult], figures: &[String]) -> String {
    let mut s = format!("# Study `{}`\n\n{}\n\n", scenario.name, scenario.description);
    s.push_str("```\n");
    s.push_str(&summary_table(scenario, runs));
    s.push_str("```\n\n");
    for f in figures {
        s.push_str(&format!("![{f}]({f})\n\n"));
    }
    s
}
