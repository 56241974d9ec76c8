//! `passim sweep` and `passim merge`: the arguments, the progress bar and the lines on
//! stderr. The sweep itself and its output directory are the output library's
//! ([`passim_report::sweep`], its files listed there and in docs/sweeps.md).

use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::sync::Mutex;

use anyhow::Result;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use passim_report::output::plural;
use passim_report::sweep::{SweepOptions, SweepProgress};

use crate::usage;

/// Arguments of `passim sweep`.
#[derive(clap::Args)]
pub struct SweepArgs {
    /// The sweep file (TOML); see docs/sweeps.md.
    sweep: PathBuf,
    /// Output directory (created; must be empty or absent unless --force).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Worker threads (default: all cores). The output does not depend on it.
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
    /// Run only the samples whose index % N == K − 1 (1 ≤ K ≤ N); merge the shards with
    /// `passim merge`.
    #[arg(long, value_name = "K/N")]
    shard: Option<String>,
    /// Overwrite the files of an existing output directory.
    #[arg(long)]
    force: bool,
    /// Skip the figures.
    #[arg(long)]
    no_plots: bool,
}

/// Arguments of `passim merge`.
#[derive(clap::Args)]
pub struct MergeArgs {
    /// Output directories of `passim sweep --shard` (all from the same sweep).
    #[arg(required = true, value_name = "DIR")]
    dirs: Vec<PathBuf>,
    /// Output directory (created; must be empty or absent unless --force).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Overwrite the files of an existing output directory.
    #[arg(long)]
    force: bool,
    /// Skip the figures.
    #[arg(long)]
    no_plots: bool,
}

/// `K/N` of `--shard`.
pub(crate) fn parse_shard(s: &str) -> Result<(u64, u64)> {
    let bad = || {
        usage(format!(
            "--shard {s}: expected K/N with 1 <= K <= N (run the samples with index % N == K - 1), e.g. --shard 2/8"
        ))
    };
    let (k, n) = s.split_once('/').ok_or_else(bad)?;
    let k: u64 = k.trim().parse().map_err(|_| bad())?;
    let n: u64 = n.trim().parse().map_err(|_| bad())?;
    if k == 0 || n == 0 || k > n {
        return Err(bad());
    }
    Ok((k, n))
}

/// The progress bar of `len` simulations, on stderr where it is a terminal.
fn progress_bar(len: usize) -> ProgressBar {
    let bar = if std::io::stderr().is_terminal() {
        ProgressBar::with_draw_target(Some(len as u64), ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{bar:40.cyan/blue} {pos}/{len} runs  {elapsed_precise} elapsed, ETA {eta_precise}",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    bar
}

/// `passim sweep`.
pub fn run_sweep(args: &SweepArgs) -> Result<()> {
    let options = SweepOptions {
        threads: args.threads,
        shard: args.shard.as_deref().map(parse_shard).transpose()?,
        force: args.force,
        no_plots: args.no_plots,
    };
    let bar: Mutex<Option<ProgressBar>> = Mutex::new(None);
    let progress = |p: SweepProgress<'_>| match p {
        SweepProgress::Started {
            sweep,
            scenario,
            robot,
            samples,
            total,
            shard,
            runs,
            simulations,
        } => {
            let shard_text = shard.map_or(String::new(), |(k, n)| format!(", shard {k}/{n}"));
            let robot = robot.map_or(String::new(), |(file, n)| format!(" (robot {file}, {n} coordinates)"));
            eprintln!(
                "passim: sweep `{sweep}` on scenario `{scenario}`{robot}: {samples} of {}{shard_text} × {} = {}",
                plural(total as usize, "sample"),
                plural(runs, "run"),
                plural(simulations, "simulation")
            );
            *bar.lock().expect("the bar's lock") = Some(progress_bar(simulations));
        }
        SweepProgress::Done(n) => {
            if let Some(b) = bar.lock().expect("the bar's lock").as_ref() {
                b.inc(n as u64);
            }
        }
        SweepProgress::Writing => {
            if let Some(b) = bar.lock().expect("the bar's lock").take() {
                b.finish_and_clear();
            }
        }
        _ => {}
    };
    let w = passim_report::sweep::write_sweep(&args.sweep, &args.out, &options, &progress)?;
    let mut so = std::io::stdout().lock();
    so.write_all(w.table.as_bytes())?;
    so.flush()?;
    let each = if w.rows == 0 {
        String::new()
    } else {
        format!(
            " ({:.3} s each on {} threads)",
            w.simulation_time * w.threads as f64 / w.rows as f64,
            w.threads
        )
    };
    eprintln!(
        "passim: {} in {:.1} s{each}, {} diverged; \
         wrote samples.csv, summary.json, summary.md and {} to {}",
        plural(w.rows, "simulation"),
        w.simulation_time,
        w.diverged,
        plural(w.figures.len(), "figure"),
        args.out.display()
    );
    Ok(())
}

/// `passim merge`.
pub fn run_merge(args: &MergeArgs) -> Result<()> {
    let w = passim_report::sweep::merge(&args.dirs, &args.out, args.force, args.no_plots)?;
    let mut so = std::io::stdout().lock();
    so.write_all(w.table.as_bytes())?;
    so.flush()?;
    eprintln!(
        "passim: merged {}: {} × {} in {:.1} s; wrote samples.csv, summary.json, summary.md and {} to {}",
        if args.dirs.len() == 1 {
            "1 directory".to_string()
        } else {
            format!("{} directories", args.dirs.len())
        },
        plural(w.samples as usize, "sample"),
        plural(w.runs, "run"),
        w.simulation_time,
        plural(w.figures.len(), "figure"),
        args.out.display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_parse() {
        assert_eq!(parse_shard("1/1").unwrap(), (1, 1));
        assert_eq!(parse_shard("3/8").unwrap(), (3, 8));
        for bad in ["0/3", "4/3", "1/0", "1", "a/b", "1/2/3", "-1/2"] {
            assert!(parse_shard(bad).is_err(), "{bad}");
        }
    }
}
