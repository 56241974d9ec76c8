//! `report.md` of a study of either robot kind and the one-screen summary table printed on
//! stdout. The report has the study's setup, its runs and their errors per window, and each
//! section that applies where the study has the data: the network weights, the task space,
//! the actuator limits, the adaptive estimates, the study's claims (the paper's three, each
//! with the numbers that support or contradict it, or a URDF study's payload question), the
//! settling times, the torques against the robot's effort limits, its joint limits and the
//! figures.

use std::fmt::Write;

use passim::study::{IntegratorName, PaperClaims, PayloadClaim, Settling, SimulationSection, WindowStats};
use passim::{ModelKind, Record, Scenario, Status};

use crate::figure_study::{FigureRun, Sample};
use crate::output::{norms, peak_torques, status_text, weight_norms};
use crate::study::{RunResult, Study};

/// The widest line of a block of [`summary_table`] (characters), before the status.
const TABLE_WIDTH: usize = 100;

/// The summary table printed on stdout: a title line, then per window a block of one row
/// per run and one column per coordinate (by [`Study::keys`], without a trailing
/// `_joint`), cells in `{:.3e}`, "no data" or `-` (a window the run has not). Columns are at
/// least 10 wide; a robot with more coordinates than fit in `TABLE_WIDTH` gets several
/// blocks per window, each with every run and a share of the columns. Then the neural
/// controllers' `‖Ŵ‖_F` at the end of each window.
pub fn summary_table<S: Study>(sc: &S, runs: &[S::Run]) -> String {
    let columns: Vec<String> = sc
        .keys()
        .iter()
        .map(|c| {
            c.strip_suffix("_joint")
                .filter(|s| !s.is_empty())
                .unwrap_or(c)
                .to_string()
        })
        .collect();
    let name_w = runs.iter().map(|r| r.name().chars().count()).max().unwrap_or(0).max(18);
    let (kind, model) = sc.model();
    let mut s = format!("scenario {} ({kind} {model})\n", sc.name());
    let col_w = columns.iter().map(|c| c.chars().count()).max().unwrap_or(0).max(10);
    let per_block = ((TABLE_WIDTH.saturating_sub(name_w)) / (col_w + 1)).max(1);
    let blocks: Vec<std::ops::Range<usize>> = (0..columns.len())
        .step_by(per_block)
        .map(|a| a..(a + per_block).min(columns.len()))
        .collect();
    for w in sc.windows() {
        for (b, cols) in blocks.iter().enumerate() {
            let part = if blocks.len() > 1 {
                format!(" ({}/{})", b + 1, blocks.len())
            } else {
                String::new()
            };
            let head: Vec<String> = columns[cols.clone()].iter().map(|c| format!("{c:>col_w$}")).collect();
            let _ = writeln!(
                s,
                "RMS error over {} s [{}]{part}\n{:<name_w$} {}  status",
                w.name,
                sc.units().error,
                "run",
                head.join(" ")
            );
            for r in runs {
                let cells: Vec<String> = match r.window(&w.name) {
                    Some(st) => cols
                        .clone()
                        .map(|j| match st.rms.get(j) {
                            Some(v) if v.is_finite() => format!("{v:>col_w$.3e}"),
                            _ => format!("{NO_DATA:>col_w$}"),
                        })
                        .collect(),
                    None => vec![format!("{:>col_w$}", "-"); cols.len()],
                };
                let status = status_text(sc, &r.outcome().status);
                let _ = writeln!(s, "{:<name_w$} {}  {status}", r.name(), cells.join(" "));
            }
        }
    }
    for r in runs {
        let ends: Vec<String> = sc
            .windows()
            .iter()
            .filter_map(|w| weight_norms(norms(r), w).map(|(end, _)| format!("{} {}", w.name, e3(end))))
            .collect();
        if !ends.is_empty() {
            let _ = writeln!(
                s,
                "‖Ŵ‖_F of {} at the end of each window: {}",
                r.name(),
                ends.join(", ")
            );
        }
    }
    s
}

/// What a table cell shows where a metric has no data (a window the run never reached,
/// a ratio with nothing to divide): words, never `NaN` or `inf`.
pub const NO_DATA: &str = "no data";

fn e3(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.3e}")
    } else {
        NO_DATA.into()
    }
}

fn fixed(v: f64, digits: usize) -> String {
    if v.is_finite() {
        format!("{v:.digits$}")
    } else {
        NO_DATA.into()
    }
}

fn ratio(v: f64) -> String {
    if v.is_finite() {
        format!("×{v:.2}")
    } else {
        NO_DATA.into()
    }
}

/// The settling of coordinate `j` of a run that ended with `status`, as a table cell:
/// the time (s, 2 decimals), "not settled", "— (diverged)", or "no data" without a
/// settling band.
fn settling_text(status: &Status, settling: Option<&[Settling]>, j: usize) -> String {
    if *status != Status::Completed {
        return "— (diverged)".into();
    }
    match settling.and_then(|s| s.get(j)) {
        Some(Settling::Settled { t }) => format!("{t:.2}"),
        Some(Settling::NotSettled { .. }) => "not settled".into(),
        None => NO_DATA.into(),
    }
}

/// Least-squares gain `k` of `Δτ ≈ −k τ_dist` over records with `t` in `[t0, t1]`,
/// where `Δτ` is the torque of the disturbed run minus that of the nominal run at the
/// same instant: `k = 1` means the controller cancels the disturbance exactly.
fn counteraction<R: Sample>(disturbed: &[R], nominal: &[R], joint: usize, t0: f64, t1: f64) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for (d, n) in disturbed.iter().zip(nominal) {
        if d.t() >= t0 && d.t() <= t1 && (d.t() - n.t()).abs() < 1e-9 {
            let dt = d.tau()[joint] - n.tau()[joint];
            num += -dt * d.tau_dist()[joint];
            den += d.tau_dist()[joint] * d.tau_dist()[joint];
        }
    }
    if den > 0.0 {
        num / den
    } else {
        f64::NAN
    }
}

fn rms_of<R: Sample>(records: &[R], t0: f64, t1: f64, f: impl Fn(&R) -> f64) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for r in records.iter().filter(|r| r.t() >= t0 && r.t() <= t1) {
        s += f(r).powi(2);
        n += 1;
    }
    if n > 0 {
        (s / n as f64).sqrt()
    } else {
        f64::NAN
    }
}

fn verdict(ok: bool) -> &'static str {
    if ok {
        "**supported**"
    } else {
        "**not supported**"
    }
}

/// The verdict of a claim some of whose numbers are missing.
fn verdict_or_no_data(ok: Option<bool>) -> &'static str {
    match ok {
        Some(ok) => verdict(ok),
        None => "**no data** (a run diverged or a window holds no steps)",
    }
}

/// The integrator as a reader writes it: `RK4, step h s`, or `Dormand–Prince 5(4)
/// (dopri5), rtol …, atol …` (an adaptive method has no fixed step).
pub fn integrator_text(sim: &SimulationSection) -> String {
    match sim.integrator {
        IntegratorName::Rk4 => format!("integrator RK4, step {} s", sim.step),
        IntegratorName::Dopri5 => format!(
            "integrator Dormand–Prince 5(4) (dopri5), rtol {:e}, atol {:e}",
            sim.rtol, sim.atol
        ),
    }
}

/// The Markdown report of a study of either robot kind.
pub fn report_markdown<S: Study>(sc: &S, runs: &[S::Run], figures: &[String]) -> String {
    let mut s = String::new();
    let (kind, model) = sc.model();
    let _ = writeln!(
        s,
        "# Study `{}` ({kind} `{model}`)\n\n{}\n",
        sc.name(),
        sc.description()
    );
    let sim = sc.simulation();
    let _ = writeln!(
        s,
        "Horizon {} s, {}, output every {} s, control {}.\n",
        sim.horizon,
        integrator_text(sim),
        sim.output_interval,
        if sim.sample_period > 0.0 {
            format!("sampled every {} s (zero-order hold)", sim.sample_period)
        } else {
            "in continuous time".into()
        }
    );
    for note in sc.setup_notes() {
        let _ = writeln!(s, "{note}\n");
    }
    let units = sc.units();
    let symbols = sc.symbols();
    let [d, p] = runs.first().map_or(["disturbance", "perturbation"], |r| {
        let f = sc.flags(r);
        [f[0].0, f[1].0]
    });
    let _ = writeln!(
        s,
        "## Runs\n\n| run | controller | {d} | {p} | status | effort ∫‖τ‖² dt [{}] |\n|---|---|---|---|---|---|",
        units.effort
    );
    for r in runs {
        let [(_, dist), (_, varied), ..] = sc.flags(r);
        let _ = writeln!(
            s,
            "| {} | {} | {dist} | {varied} | {} | {} |",
            r.name(),
            r.controller(),
            status_text(sc, &r.outcome().status),
            e3(r.effort())
        );
    }
    let head: Vec<String> = (symbols.iter().map(|c| format!("RMS {c}")))
        .chain(symbols.iter().map(|c| format!("max {c}")))
        .collect();
    for w in sc.windows() {
        let _ = writeln!(
            s,
            "\n## Errors over {} s [{}]\n\n| run | {} |\n|---|{}",
            w.name,
            units.error,
            head.join(" | "),
            "---|".repeat(head.len())
        );
        for r in runs {
            if let Some(st) = r.window(&w.name) {
                let cells: Vec<String> = st.rms.iter().chain(&st.max_abs).map(|v| e3(*v)).collect();
                let _ = writeln!(s, "| {} | {} |", r.name(), cells.join(" | "));
            }
        }
    }
    network_norms(&mut s, sc, runs);
    if let Some(frame) = sc.task_frame() {
        let windows: Vec<&passim::Window> = sc.windows().iter().collect();
        crate::task_plots::task_markdown(&mut s, frame, &sc.task_runs(runs), &windows, e3);
    }
    actuator_limits(&mut s, sc, runs);
    adaptive_estimates(&mut s, sc, runs);
    claims(&mut s, sc, runs);
    settling_markdown(&mut s, sc, runs);
    effort_limits_markdown(&mut s, sc, runs);
    joint_limits_markdown(&mut s, sc, runs);
    if !figures.is_empty() {
        let _ = writeln!(s, "\n## Figures\n");
        let specs = sc.figures();
        for f in figures {
            let title = specs
                .iter()
                .find(|x| &x.file == f)
                .map(|x| x.title.as_str())
                .unwrap_or(f);
            let _ = writeln!(s, "### {title}\n\n![{title}]({f})\n");
        }
    }
    s
}

/// The `## Network weights` section (nothing without a neural controller): `‖Ŵ‖_F` at the end
/// of each window and its largest value in it, per run with a network.
fn network_norms<S: Study>(s: &mut String, sc: &S, runs: &[S::Run]) {
    let neural: Vec<&S::Run> = runs
        .iter()
        .filter(|r| r.records().first().is_some_and(|x| x.rbf_weight_norm().is_some()))
        .collect();
    if neural.is_empty() {
        return;
    }
    let windows = sc.windows();
    let head: Vec<String> = windows.iter().map(|w| format!("{} s: end / max", w.name)).collect();
    let _ = writeln!(
        s,
        "\n## Network weights ‖Ŵ‖_F\n\n| run | {} |\n|---|{}",
        head.join(" | "),
        "---|".repeat(windows.len())
    );
    for r in neural {
        let cells: Vec<String> = windows
            .iter()
            .map(|w| match weight_norms(norms(r), w) {
                Some((end, max)) => format!("{} / {}", e3(end), e3(max)),
                None => NO_DATA.to_string(),
            })
            .collect();
        let _ = writeln!(s, "| {} | {} |", r.name(), cells.join(" | "));
    }
}

/// The `## Warnings` section of a report (empty without warnings): what the scenario's
/// validation found valid but suspect, one item each.
pub fn warnings_markdown(warnings: &[String]) -> String {
    if warnings.is_empty() {
        return String::new();
    }
    let mut s = String::from("\n## Warnings\n\n");
    for w in warnings {
        let _ = writeln!(s, "- {w}");
    }
    s
}

/// The time at the actuator limits (runs with limited actuators): per coordinate and run,
/// saturated / limited.
fn actuator_limits<S: Study>(s: &mut String, sc: &S, runs: &[S::Run]) {
    let limited: Vec<(&S::Run, passim::sim::SaturationObserver)> =
        runs.iter().filter_map(|r| sc.saturation(r).map(|x| (r, x))).collect();
    let (false, Some(limit)) = (limited.is_empty(), sc.actuator_limit()) else {
        return;
    };
    let _ = writeln!(
        s,
        "\n## Actuator limits\n\nPer coordinate: the time the applied torque sat at its saturation limit, and \
         the time it differed from the command at all (saturated or rate limited), counted at the output \
         records, with their shares of the run (saturated / limited).\n"
    );
    let _ = write!(s, "| coordinate | limit |");
    for (r, _) in &limited {
        let _ = write!(s, " {} |", r.name());
    }
    let _ = writeln!(s, "\n|---|---:|{}", "---|".repeat(limited.len()));
    for (j, n) in sc.symbols().iter().enumerate() {
        let _ = write!(s, "| {n} | {} |", limit[j]);
        for (_, sat) in &limited {
            let total = sat.time_observed().max(f64::MIN_POSITIVE);
            let cell = |t: f64| format!("{} s ({} %)", fixed(t, 1), fixed(100.0 * t / total, 1));
            let _ = write!(
                s,
                " {} / {} |",
                cell(sat.time_saturated()[j]),
                cell(sat.time_limited()[j])
            );
        }
        let _ = writeln!(s);
    }
}

/// The drift of the adaptive estimates (adaptive runs, in a study where some run has
/// limits, friction or sensors, or a robust adaptation).
fn adaptive_estimates<S: Study>(s: &mut String, sc: &S, runs: &[S::Run]) {
    let adaptive: Vec<(&S::Run, (passim::study::DriftObserver, passim::study::DriftObserver))> =
        runs.iter().filter_map(|r| sc.drift(r).map(|d| (r, d))).collect();
    let windows = sc.windows();
    let (Some(first), Some(last)) = (windows.first(), windows.last()) else {
        return;
    };
    if !sc.realistic() || adaptive.is_empty() {
        return;
    }
    let units = sc.units();
    let _ = writeln!(
        s,
        "\n## Adaptive estimates\n\n‖α̂‖ (over the adapted parameters) at t = 0 and at the end of each window; its drift \
         rate, the least-squares slope of ‖α̂(t)‖ over the last window ({}); the largest ‖τ̂_p‖; and the largest \
         tracking error ‖e‖ after the first window ({}), with its time: a burst shows as a late, large ‖e‖.\n",
        last.name, first.name
    );
    let mut head = String::from("| run | ‖α̂(0)‖ |");
    let mut rule = String::from("|---|---|");
    for w in windows {
        let _ = write!(head, " ‖α̂({})‖ |", fixed(w.end, 0));
        rule.push_str("---|");
    }
    let _ = write!(
        head,
        " drift [1/s] | max ‖τ̂_p‖ [{}] | max ‖e‖ [{}] | at t [s] |",
        units.torque, units.error
    );
    rule.push_str("---|---|---|---|");
    let _ = writeln!(s, "{head}\n{rule}");
    for (r, (drift, burst)) in adaptive {
        let adapted = sc.adapted(r);
        let norm_at = |t: f64| {
            r.records()
                .iter()
                .take_while(|x| x.t() <= t + 1e-9)
                .last()
                .and_then(|x| x.alpha_hat())
                .map_or(f64::NAN, |a| match &adapted {
                    Some(idx) => idx.iter().map(|&k| a[k] * a[k]).sum::<f64>().sqrt(),
                    None => a.iter().map(|v| v * v).sum::<f64>().sqrt(),
                })
        };
        let mut cells = vec![e3(norm_at(0.0))];
        cells.extend(windows.iter().map(|w| e3(norm_at(w.end))));
        let (e, at) = burst.largest_error();
        cells.extend([e3(drift.alpha_hat_drift()), e3(drift.maxima().1), e3(e), fixed(at, 2)]);
        let _ = writeln!(s, "| {} | {} |", r.name(), cells.join(" | "));
    }
}

/// The settling section (with a settling band): per coordinate, the settling time of each run.
fn settling_markdown<S: Study>(s: &mut String, sc: &S, runs: &[S::Run]) {
    let Some((tol, dwell)) = sc.settling_band() else {
        return;
    };
    let _ = writeln!(
        s,
        "\n## Settling times\n\nSettling time t_s [s]: |e| < {tol} ({}) at every integration step from t_s to the end \
         of the run, and the run goes on for at least {dwell} s (`report.settle_dwell`) after t_s, so that the end of the \
         run cannot fake settling. \"not settled\": outside the band at the end, or back inside for less than {dwell} s; \
         diverged runs have none.\n",
        sc.units().error
    );
    let horizon = sc.simulation().horizon;
    if dwell >= horizon {
        let _ = writeln!(
            s,
            "The dwell of {dwell} s is not shorter than the horizon of {horizon} s: no coordinate can settle in this study.\n"
        );
    }
    let _ = write!(s, "| coordinate |");
    for r in runs {
        let _ = write!(s, " {} |", r.name());
    }
    let _ = writeln!(s, "\n|---|{}", "---:|".repeat(runs.len()));
    for (j, n) in sc.symbols().iter().enumerate() {
        let _ = write!(s, "| {n} |");
        for r in runs {
            let _ = write!(s, " {} |", settling_text(&r.outcome().status, r.settling(), j));
        }
        let _ = writeln!(s);
    }
}

/// The largest torques against the robot's effort limits (robots that declare them).
fn effort_limits_markdown<S: Study>(s: &mut String, sc: &S, runs: &[S::Run]) {
    let Some(limits) = sc.effort_limits() else {
        return;
    };
    let names = sc.symbols();
    let _ = writeln!(
        s,
        "\n## Torques against the URDF effort limits\n\nLargest |τ| of each run as a fraction of the joint's \
         `<limit effort>` (N·m, N for prismatic joints); above 1: the actuator could not deliver it.\n"
    );
    let _ = write!(s, "| coordinate | limit |");
    for r in runs {
        let _ = write!(s, " {} |", r.name());
    }
    let _ = writeln!(s, "\n|---|---:|{}", "---:|".repeat(runs.len()));
    let peaks: Vec<Vec<f64>> = runs.iter().map(|r| peak_torques(r, names.len())).collect();
    for (j, n) in names.iter().enumerate() {
        let _ = write!(s, "| {n} | {} |", limits[j]);
        for p in &peaks {
            if limits[j] > 0.0 {
                let f = p[j] / limits[j];
                let _ = write!(s, " {f:.2}{} |", if f > 1.0 { " ⚠" } else { "" });
            } else {
                let _ = write!(s, " — |");
            }
        }
        let _ = writeln!(s);
    }
    for (r, p) in runs.iter().zip(&peaks) {
        let over: Vec<&str> = names
            .iter()
            .enumerate()
            .filter(|(j, _)| limits[*j] > 0.0 && p[*j] > limits[*j])
            .map(|(_, n)| n.as_str())
            .collect();
        let _ = writeln!(
            s,
            "\n`{}`: {}",
            r.name(),
            if over.is_empty() {
                "every torque within its limit".to_string()
            } else {
                format!("above the limit at {}", over.join(", "))
            }
        );
    }
}

/// The section on the robot's joint limits (robots that have them): every limit a run's
/// reference or state crossed, or that none did.
fn joint_limits_markdown<S: Study>(s: &mut String, sc: &S, runs: &[S::Run]) {
    let Some(stops) = sc.joint_limits() else {
        return;
    };
    let _ = writeln!(
        s,
        "\n## Joint limits\n\nThe URDF's position limits (`lower`, `upper`; continuous joints have none) and velocity \
         limits against each run's reference and simulated state, at every integration step; time outside by the \
         trapezoidal rule on the step points.{}\n",
        if stops {
            " The joints have stops at their position limits (`[limits] enforce = true`)."
        } else {
            ""
        }
    );
    if runs.iter().all(|r| r.limits().is_empty()) {
        let _ = writeln!(s, "Every reference and state stayed within its joint's limits.");
        return;
    }
    let _ = writeln!(s, "| run | joint | what | limit | value | extreme | time outside [s] |");
    let _ = writeln!(s, "|---|---|---|---|---:|---:|---:|");
    for r in runs {
        for v in r.limits() {
            let what = match v.what {
                passim::study::LimitedQuantity::Reference => "reference",
                _ => "state",
            };
            let limit = match v.limit {
                passim::study::LimitKind::Lower => "lower",
                passim::study::LimitKind::Upper => "upper",
                _ => "velocity",
            };
            let _ = writeln!(
                s,
                "| {} | {} | {what} | {limit} | {} | {:.4} | {:.3} |",
                r.name(),
                v.joint,
                v.value,
                v.extreme,
                v.time
            );
        }
    }
}

/// The largest RMS error over the coordinates in a window, and where (`names`).
fn worst(w: Option<&WindowStats>, names: &[String]) -> (f64, String) {
    let Some(w) = w else {
        return (f64::NAN, NO_DATA.into());
    };
    w.rms
        .iter()
        .zip(names)
        .fold((f64::NAN, NO_DATA.to_string()), |(best, bn), (v, n)| {
            // The largest value; a NaN (no data) only where every value is one.
            if best.is_nan() || *v > best {
                (*v, n.clone())
            } else {
                (best, bn)
            }
        })
}

/// The report's sections on the study's claims, each where `[report]` asks for it and for
/// any robot: the paper's three claims, and whether adaptation keeps the error small after
/// the plant changes (a payload, a parameter perturbation).
pub fn claims<S: Study>(s: &mut String, sc: &S, runs: &[S::Run]) {
    let Some(rep) = sc.report() else {
        return;
    };
    if let Some(c) = rep.paper_claims() {
        paper_claims(s, sc, &c, runs);
    }
    if let Some(c) = rep.payload_claim() {
        payload_claim(s, sc, &c, runs);
    }
}

/// The parameter-change claim: whether the adaptive run keeps every coordinate's error
/// below `small_error` after the change.
fn payload_claim<S: Study>(s: &mut String, sc: &S, rep: &PayloadClaim<'_>, runs: &[S::Run]) {
    let names = sc.keys();
    let change = sc.change_name();
    let _ = writeln!(s, "\n## Does adaptation keep the error small after the {change}?\n");
    let find = |n: &str| runs.iter().find(|r| r.name() == n);
    let (nom, pay) = (find(rep.apbc_nominal), find(rep.apbc_payload));
    let after = |r: Option<&S::Run>| worst(r.and_then(|r| r.window(rep.after_window)), &names);
    let before = |r: Option<&S::Run>| worst(r.and_then(|r| r.window(rep.before_window)), &names);
    let (pa, pan) = after(pay);
    let (na, _) = after(nom);
    let (pb, _) = before(pay);
    let completed = pay.is_some_and(|r| r.outcome().status == Status::Completed);
    let ok = completed && pa < rep.small_error;
    let _ = writeln!(
        s,
        "`{}`: the largest RMS tracking error over the joints is {} before the {change} (window {}) and {} \
         after it (window {}, at `{pan}`); without the {change} (`{}`) it is {} there. Threshold: {}. \
         **{}**: {}.\n",
        rep.apbc_payload,
        e3(pb),
        rep.before_window,
        e3(pa),
        rep.after_window,
        rep.apbc_nominal,
        e3(na),
        rep.small_error,
        if ok { "yes" } else { "no" },
        if ok {
            format!("the adaptive controller keeps every joint's error below the threshold after the {change}")
        } else if !completed {
            format!("the adaptive run with the {change} did not complete")
        } else {
            format!("after the {change} the error of at least one joint exceeds the threshold")
        }
    );
    let _ = writeln!(s, "Every run with the {change}, same window ({}):\n", rep.after_window);
    for r in runs.iter().filter(|r| r.varied()) {
        let (v, n) = worst(r.window(rep.after_window), &names);
        let _ = writeln!(s, "- `{}` ({}): {} at `{n}`", r.name(), r.controller(), e3(v));
    }
}

/// The torque's symbol of a coordinate written `sym`: `θ_R` → `τ_R`, `θ1` → `τ1`, a joint's
/// name → `τ joint`.
fn torque_symbol(sym: &str) -> String {
    sym.strip_prefix('θ')
        .map_or_else(|| format!("τ {sym}"), |rest| format!("τ{rest}"))
}

/// The paper's three claims, measured on any robot: one row per coordinate.
fn paper_claims<S: Study>(s: &mut String, sc: &S, rep: &PaperClaims<'_>, runs: &[S::Run]) {
    let find = |n: &str| runs.iter().find(|r| r.name() == n);
    let (Some(pn), Some(an), Some(pd), Some(ad)) = (
        find(rep.pid_nominal),
        find(rep.apbc_nominal),
        find(rep.pid_disturbed),
        find(rep.apbc_disturbed),
    ) else {
        return;
    };
    let symbols = sc.symbols();
    let n = symbols.len();
    let unit = sc.units().error;
    let horizon = sc.simulation().horizon;
    let (tol, dwell) = (rep.settle_tolerance, rep.settle_dwell);
    let _ = writeln!(s, "\n## The paper's claims, measured\n");

    // Claim 1.
    let _ = writeln!(
        s,
        "### 1. Without disturbances both controllers track; the adaptive one converges faster\n\n\
         Settling time t_s: |e| < {tol} {unit} at every integration step from t_s to the end of the run, and the run goes on for at least \
         {dwell} s (`report.settle_dwell`) after t_s, so that the end of the run cannot fake settling. \
         \"not settled\": outside the band at the end, or back inside for less than {dwell} s; diverged runs have none.\n\n\
         | coordinate | settle `{}` [s] | settle `{}` [s] | RMS `{}` over {} | RMS `{}` over {} |\n|---|---|---|---|---|",
        pn.name(),
        an.name(),
        pn.name(),
        rep.late_window,
        an.name(),
        rep.late_window
    );
    if dwell >= horizon {
        let _ = writeln!(
            s,
            "The dwell of {dwell} s is not shorter than the horizon of {horizon} s: no coordinate can settle in this study.\n"
        );
    }
    // The RMS (or, with `max`, the largest |e|) per coordinate over window `w`.
    let per = |r: &S::Run, w: &str, max: bool| -> Vec<f64> {
        r.window(w)
            .map_or_else(|| vec![f64::NAN; n], |w| if max { &w.max_abs } else { &w.rms }.clone())
    };
    let late = |r: &S::Run| per(r, rep.late_window, false);
    let settle = |r: &S::Run, j: usize| -> Option<Option<f64>> {
        (r.outcome().status == Status::Completed)
            .then_some(r.settling().map(|st| st[j].time()))
            .flatten()
    };
    // None: no data (a diverged run).
    let mut faster = Some(true);
    let mut pid_tracks = Some(true);
    let mut apbc_tracks = Some(true);
    let (late_pn, late_an) = (late(pn), late(an));
    for (j, sym) in symbols.iter().enumerate() {
        let (tp, ta) = (settle(pn, j), settle(an, j));
        pid_tracks = pid_tracks.zip(tp).map(|(ok, t)| ok && t.is_some());
        apbc_tracks = apbc_tracks.zip(ta).map(|(ok, t)| ok && t.is_some());
        faster = faster.zip(ta.zip(tp)).map(|(ok, pair)| {
            ok && match pair {
                (Some(a), Some(p)) => a < p,
                (Some(_), None) => true,
                _ => false,
            }
        });
        let _ = writeln!(
            s,
            "| {sym} | {} | {} | {} | {} |",
            settling_text(&pn.outcome().status, pn.settling(), j),
            settling_text(&an.outcome().status, an.settling(), j),
            e3(late_pn[j]),
            e3(late_an[j])
        );
    }
    let show = |b: Option<bool>| b.map_or_else(|| NO_DATA.to_string(), |b| b.to_string());
    let _ = writeln!(
        s,
        "\n- The adaptive controller settles on every coordinate: {}; faster than PID on every coordinate: {} → {}.\n- PID settles (|e| < {tol} {unit}) on every coordinate: {} → \"both track\" is {} for PID.",
        show(apbc_tracks),
        show(faster),
        verdict_or_no_data(apbc_tracks.zip(faster).map(|(a, b)| a && b)),
        show(pid_tracks),
        verdict_or_no_data(pid_tracks)
    );

    // Claim 2.
    let onset = sc.disturbance_start();
    let onset_text = if onset < horizon {
        format!("{onset} s")
    } else {
        format!("{onset} s (past the horizon of {horizon} s: no disturbance acts in this study)")
    };
    let _ = writeln!(
        s,
        "\n### 2. With disturbances from t = {onset_text}, PID's errors grow and stay large; the adaptive controller keeps every error small\n\n\
         | coordinate | RMS `{}` {} | RMS `{}` {} | growth | RMS `{}` {} | max `{}` {} |\n|---|---|---|---|---|---|",
        pd.name(),
        rep.early_window,
        pd.name(),
        rep.late_window,
        ad.name(),
        rep.late_window,
        ad.name(),
        rep.late_window
    );
    let (early_pd, late_pd, late_ad) = (per(pd, rep.early_window, false), late(pd), late(ad));
    let max_ad = per(ad, rep.late_window, true);
    let mut grows = Some(0);
    let mut apbc_better = Some(true);
    for (j, sym) in symbols.iter().enumerate() {
        let g = late_pd[j] / early_pd[j];
        grows = grows.filter(|_| g.is_finite()).map(|k| k + usize::from(g > 1.0));
        let (a, p) = (late_ad[j], late_pd[j]);
        apbc_better = apbc_better
            .filter(|_| a.is_finite() && p.is_finite())
            .map(|ok| ok && a < p);
        let _ = writeln!(
            s,
            "| {sym} | {} | {} | {} | {} | {} |",
            e3(early_pd[j]),
            e3(late_pd[j]),
            ratio(g),
            e3(late_ad[j]),
            e3(max_ad[j])
        );
    }
    let _ = writeln!(
        s,
        "\n- PID's RMS error grows after the disturbance on {} of {n} coordinates → {}.\n- The adaptive controller's RMS error over {} is below PID's on every coordinate: {} → {}.",
        grows.map_or_else(|| NO_DATA.to_string(), |k| k.to_string()),
        verdict_or_no_data(grows.map(|k| k == n)),
        rep.late_window,
        show(apbc_better),
        verdict_or_no_data(apbc_better)
    );
    let pbc_late = runs
        .iter()
        .find(|r| r.controller() == "pbc" && r.disturbed())
        .map(|r| (r.name().to_string(), late(r)));
    if let Some((name, l)) = pbc_late {
        let ratios: Vec<f64> = (0..n).map(|j| l[j] / late_ad[j]).filter(|r| r.is_finite()).collect();
        let reduction = if ratios.len() == n {
            format!(
                "adaptation reduces them by {}–{}",
                ratio(ratios.iter().copied().fold(f64::INFINITY, f64::min)),
                ratio(ratios.iter().copied().fold(0.0, f64::max))
            )
        } else {
            "the reduction by adaptation has no data on some coordinates".to_string()
        };
        let _ = writeln!(
            s,
            "- For comparison, the non-adaptive passivity-based run `{name}` has RMS errors {} over {}: {reduction}.",
            l.iter().map(|v| e3(*v)).collect::<Vec<_>>().join(", "),
            rep.late_window,
        );
    }

    // Claim 3.
    let (t0, t1) = sc
        .windows()
        .iter()
        .find(|w| w.name == rep.late_window)
        .map(|w| (w.start, w.end))
        .unwrap_or((onset, horizon));
    let _ = writeln!(
        s,
        "\n### 3. The adaptive controller's torques counteract the disturbance (fig. 8)\n\n\
         Counteraction gain k: least-squares fit of Δτ ≈ −k·τ_dist over {} s, Δτ = torque of the disturbed run − torque of the nominal run at the same instant (k = 1: the disturbance is cancelled exactly). \
         Estimate error: RMS(τ̂_p − τ_dist) / RMS(τ_dist). Both pair two runs instant by instant, so they use the output rows \
         (every {} s), not the integration steps.\n\n\
         | input | k `{}` | k `{}` | estimate error `{}` |\n|---|---|---|---|",
        rep.late_window,
        sc.simulation().output_interval,
        pd.name(),
        ad.name(),
        ad.name()
    );
    let mut cancels = Some(true);
    let mut pid_cancels = Some(true);
    let mut disturbed_inputs = 0;
    for (j, sym) in symbols.iter().enumerate() {
        // An input the disturbance does not act on (a URDF scenario names its joints) has
        // nothing to counteract: it is shown so and left out of the verdicts.
        let acts = |r: &S::Run| {
            r.records()
                .iter()
                .any(|x| x.t() >= t0 && x.t() <= t1 && x.tau_dist()[j] != 0.0)
        };
        if !acts(ad) && !acts(pd) {
            let _ = writeln!(s, "| {} | — (no disturbance) | — | — |", torque_symbol(sym));
            continue;
        }
        disturbed_inputs += 1;
        let kp = counteraction(pd.records(), pn.records(), j, t0, t1);
        let ka = counteraction(ad.records(), an.records(), j, t0, t1);
        cancels = cancels
            .filter(|_| ka.is_finite())
            .map(|ok| ok && ka > rep.counteraction_min);
        pid_cancels = pid_cancels
            .filter(|_| kp.is_finite())
            .map(|ok| ok && kp > rep.counteraction_min);
        let est = rms_of(ad.records(), t0, t1, |r| {
            r.tau_hat().map_or(f64::NAN, |h| h[j] - r.tau_dist()[j])
        }) / rms_of(ad.records(), t0, t1, |r| r.tau_dist()[j]);
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} |",
            torque_symbol(sym),
            fixed(kp, 3),
            fixed(ka, 3),
            e3(est)
        );
    }
    if disturbed_inputs == 0 {
        (cancels, pid_cancels) = (None, None);
    }
    let _ = writeln!(
        s,
        "\n- The adaptive controller's torques cancel more than {} of the disturbance on every disturbed input (k > {}): {} → {}.\n\
         - The paper reads fig. 7 as PID failing to counteract; measured, PID's k exceeds {} on every disturbed input too: {}. \
         Both feedback laws push back against the disturbance; what differs is the error left (claim 2). \
         Δτ also contains the response to the parameter perturbation, which runs together with the disturbance.",
        rep.counteraction_min,
        rep.counteraction_min,
        show(cancels),
        verdict_or_no_data(cancels),
        rep.counteraction_min,
        show(pid_cancels)
    );
    if let Some(note) = sc.fairness_note(pn, rep.late_window, (t0, t1)) {
        let _ = writeln!(s, "{note}");
    }
}

/// The paper model's PID is loaded by a gravity torque on a vertical-axis joint that a
/// physical robot does not have (eq. 11): what the report says of it, for `pid_nominal`'s
/// run over `late_window` (`t0`, `t1`).
pub fn paper_gravity_note(
    scenario: &Scenario,
    pn: &RunResult,
    late_window: &str,
    (t0, t1): (f64, f64),
) -> Option<String> {
    if scenario.model.name != ModelKind::Paper {
        return None;
    }
    let p = &scenario.model.params;
    let amp = 0.5 * p.l1 * p.m_1 * p.g;
    let grav = rms_of(&pn.records, t0, t1, |r: &Record| amp * r.q[3].cos());
    let tau1 = rms_of(&pn.records, t0, t1, |r: &Record| r.tau[2]);
    let theta1_late = pn.window(late_window).map_or(f64::NAN, |w| w.rms[2]);
    Some(format!(
        "\n### Where the paper's model makes PID look worse than a physical robot would\n\n\
         The paper's potential energy (eq. 11) gives joint 1 — a rotation about the vertical axis — a gravity torque ½·l1·m_1·g·cos θ1 \
         of amplitude {amp:.2} N·m. A physical vertical-axis joint carries none (model `rigid`, `scenarios/paper-rigid.toml`). \
         PID has no model of it: over {late_window} s the gravity torque along `{}` has RMS {} N·m against an RMS joint-1 torque of {} N·m, \
         and PID's θ1 error there (RMS {}) is mostly this load. The passivity-based controllers cancel it through N̂, so on θ1 \
         the comparison favours them more than a physical model would. Run `passim run scenarios/paper-rigid.toml --out DIR` for the same study on the rigid-body model.",
        pn.name,
        fixed(grav, 2),
        fixed(tau1, 2),
        e3(theta1_late)
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::run_all;

    fn paper() -> Scenario {
        Scenario::from_toml(crate::PAPER_SCENARIO, "paper.toml").unwrap()
    }

    fn assert_no_nan_or_inf(text: &str) {
        for bad in ["NaN", "nan", "inf", "×0.00"] {
            assert!(!text.contains(bad), "{bad:?} in:\n{text}");
        }
    }

    /// The drift study's report has the sections on the actuator limits and the estimates;
    /// the paper's has neither.
    #[test]
    fn realism_sections_appear_only_where_they_apply() {
        let mut sc = Scenario::from_toml(include_str!("../../../scenarios/drift.toml"), "drift.toml").unwrap();
        sc.simulation.horizon = 2.0;
        sc.disturbance.start = 1.0;
        sc.figures.clear();
        sc.metrics.windows.truncate(2);
        sc.metrics.windows[0].end = 1.0;
        sc.metrics.windows[1].start = 1.0;
        sc.metrics.windows[1].end = 2.0;
        sc.validate("drift.toml").unwrap();
        let runs = run_all(&sc, passim::LaneWidth::detect(), &|_| {});
        let report = report_markdown(&sc, &runs, &[]);
        assert!(report.contains("## Actuator limits"), "{report}");
        assert!(report.contains("| apbc-sigma |"));
        assert!(report.contains("## Adaptive estimates"));
        assert!(
            report.contains("| run | ‖α̂(0)‖ | ‖α̂(1)‖ | ‖α̂(2)‖ | drift [1/s] |"),
            "{report}"
        );
        assert_no_nan_or_inf(&report);
        let mut paper = paper();
        paper.simulation.horizon = 0.1;
        for w in &mut paper.metrics.windows {
            w.start = 0.0;
            w.end = 0.1;
        }
        let runs = run_all(&paper, passim::LaneWidth::detect(), &|_| {});
        let report = report_markdown(&paper, &runs, &[]);
        assert!(!report.contains("## Actuator limits") && !report.contains("## Adaptive estimates"));
    }

    /// A horizon of 12 s leaves the 15-30 window without data: the report and the table
    /// say so in words. (Set after validation, which may refuse such a window.)
    #[test]
    fn windows_without_data_are_said_in_words() {
        let mut sc = paper();
        sc.simulation.horizon = 12.0;
        let runs = run_all(&sc, passim::LaneWidth::detect(), &|_| {});
        let report = report_markdown(&sc, &runs, &[]);
        let table = summary_table(&sc, &runs);
        assert_no_nan_or_inf(&report);
        assert_no_nan_or_inf(&table);
        assert!(report.contains(NO_DATA) && table.contains(NO_DATA));
        assert!(report.contains("**no data**"), "{report}");
        assert!(!report.contains("adaptation reduces them"), "{report}");
    }

    /// Runs that diverge at once report no settling time (not "0.00") and no verdicts.
    #[test]
    fn diverged_runs_have_no_settling_time() {
        let mut sc = paper();
        sc.simulation.horizon = 1.0;
        sc.initial.q[3] = 0.5;
        sc.simulation.divergence_bound = 0.01;
        let runs = run_all(&sc, passim::LaneWidth::detect(), &|_| {});
        assert!(runs.iter().all(|r| r.outcome.status != Status::Completed));
        let report = report_markdown(&sc, &runs, &[]);
        assert_no_nan_or_inf(&report);
        assert!(report.contains("— (diverged)"), "{report}");
        assert!(!report.contains("| 0.00 |"), "{report}");
        assert!(
            !report.contains("**supported**") && !report.contains("**not supported**"),
            "{report}"
        );
    }

    /// The paper's PID leaves the θr band every ~6.3 s: "stays below to the end" made it
    /// settle at 27.56 s; with the dwell it has not settled.
    #[test]
    fn pid_theta_r_is_not_settled_in_the_paper_study() {
        let sc = paper();
        let runs = run_all(&sc, passim::LaneWidth::detect(), &|_| {});
        let report = report_markdown(&sc, &runs, &[]);
        let row = report.lines().find(|l| l.starts_with("| θ_R | ")).unwrap();
        let cells: Vec<&str> = row.split('|').map(str::trim).collect();
        assert_eq!(cells[2], "not settled", "{row}");
        let apbc: f64 = cells[3].parse().unwrap();
        assert!(apbc < 0.7, "{row}");
        assert!(report.contains("`report.settle_dwell`"));
    }
}
