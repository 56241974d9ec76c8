//! Lane-batched simulation: up to 8 independent runs of the paper's models advanced
//! together, one per SIMD lane, with exactly the operations of the scalar loop
//! ([`crate::Simulation::run`]), so that every lane's outcome, records and step points
//! are bit for bit those of the scalar loop.
//!
//! | file | job |
//! |---|---|
//! | `lane.rs` | the lane type, lane-wise `sin_cos` |
//! | `generated_lanes.rs` | `D`, `h`, the inverse dynamics, the regressor (generated) |
//! | `solve.rs` | the `LDLᵀ` solve |
//! | `time_inputs.rs` | references, disturbances and perturbations |
//! | `control.rs` | PID, PBC, adaptive PBC, computed torque |
//! | `metrics.rs` | the tracking metrics of every lane's step points |
//! | `kernel.rs` | the RK4 loop, divergence masking |
//!
//! Which runs are batched is decided per run by [`batchable`], an explicit allow-list
//! (anything it does not know runs on the scalar loop); [`simulate_runs`] is the entry
//! point, [`LaneWidth`] selects the kernel (baseline x86-64 with 2 lanes, AVX2 with 4,
//! AVX-512 with 8, picked at run time from the CPU's features).
//!
//! The kernel's source is written once, in macros (one per file), and emitted once per
//! instruction set by [`isa_kernel`]: module `baseline` (2 lanes), `avx2` (4) and
//! `avx512` (8), whose functions carry that set's `#[target_feature]`. Each medium
//! function (a model's dynamics or regressor, the solve, the time inputs, the control
//! law, the right-hand side, the RK4 loop) stays its own function compiled for its
//! target; only the tiny [`lane::Lanes`] operations are inlined (in optimised builds:
//! unoptimised builds would give every inlined temporary its own stack slot). So the
//! optimiser sees a few dozen functions of moderate size instead of three huge ones,
//! and the non-generic kernel is compiled once, in this crate.

pub(crate) mod control;
pub(crate) mod generated_lanes;
pub(crate) mod kernel;
pub(crate) mod lane;
pub(crate) mod metrics;
pub(crate) mod solve;
#[cfg(test)]
mod tests;
pub(crate) mod time_inputs;

use crate::{AnyController, Observer, Outcome, Scenario, Simulation};
use kernel::Grid;

/// How many runs the batched kernel advances together (and for which instruction set).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum LaneWidth {
    /// No batching: every run on the scalar loop.
    Scalar,
    /// 2 lanes (SSE2, the baseline x86-64 target).
    Two,
    /// 4 lanes (AVX2 where the CPU has it).
    Four,
    /// 8 lanes (AVX-512 where the CPU has it).
    Eight,
}

/// `PASSIM_SIMD` names no lane width ([`LaneWidth::from_env`]).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum LaneWidthError {
    /// The value is not one of the allowed ones.
    #[error("PASSIM_SIMD = {0:?} is not allowed: expected scalar, 2, 4 or 8 (lanes of the batched kernel)")]
    NotAllowed(String),
    /// The value is not valid Unicode.
    #[error("PASSIM_SIMD is not valid text: expected scalar, 2, 4 or 8 (lanes of the batched kernel)")]
    NotText,
}

impl LaneWidth {
    /// The widest kernel this CPU runs: 8 lanes with AVX-512F, 4 with AVX2, else 2.
    pub fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") {
                return Self::Eight;
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                return Self::Four;
            }
        }
        Self::Two
    }

    /// The width `PASSIM_SIMD` asks for (`scalar`, `2`, `4` or `8`), else [`Self::detect`];
    /// an error names the variable, its value and the allowed ones.
    pub fn from_env() -> Result<Self, LaneWidthError> {
        match std::env::var("PASSIM_SIMD") {
            Ok(text) => Self::parse(text.trim()).ok_or(LaneWidthError::NotAllowed(text)),
            Err(std::env::VarError::NotPresent) => Ok(Self::detect()),
            Err(std::env::VarError::NotUnicode(_)) => Err(LaneWidthError::NotText),
        }
    }

    /// Parses `scalar`, `2`, `4` or `8` (the values of `PASSIM_SIMD`).
    pub fn parse(text: &str) -> Option<Self> {
        match text {
            "scalar" => Some(Self::Scalar),
            "2" => Some(Self::Two),
            "4" => Some(Self::Four),
            "8" => Some(Self::Eight),
            _ => None,
        }
    }

    /// Number of lanes (1 for [`Self::Scalar`]).
    pub fn lanes(self) -> usize {
        match self {
            Self::Scalar => 1,
            Self::Two => 2,
            Self::Four => 4,
            Self::Eight => 8,
        }
    }

    /// The width this CPU runs for a request of `self`: 8 lanes need AVX-512F, 4 need
    /// AVX2; a CPU without them runs the next narrower kernel (with the same results).
    pub fn effective(self) -> Self {
        match self {
            Self::Eight if has_avx512() => Self::Eight,
            Self::Eight | Self::Four if has_avx2() => Self::Four,
            Self::Scalar => Self::Scalar,
            _ => Self::Two,
        }
    }

    /// The instruction set of the kernel that [`Self::effective`] runs.
    pub fn instruction_set(self) -> &'static str {
        match self.effective() {
            Self::Scalar => "scalar loop",
            Self::Two => "x86-64 baseline",
            Self::Four => "AVX2",
            Self::Eight => "AVX-512",
        }
    }
}

fn has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

fn has_avx512() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx512f")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// The scenario keys the batched kernel implements: dotted TOML paths, `[]` for any
/// array index, `*` for anything below a section that only names or shapes outputs. A run
/// whose scenario has any other key — an option added after this list — runs on the
/// scalar loop.
fn allowed_keys() -> Vec<String> {
    let mut keys: Vec<String> = [
        "name",
        "description",
        "model.name",
        "initial.q",
        "initial.wheels",
        "initial.v",
    ]
    .map(String::from)
    .to_vec();
    let alpha = ["m_p", "m_1", "m_2", "I_p", "I_1", "I_2", "I_2a"];
    for p in alpha.iter().chain(&["r", "D", "l1", "l2", "g"]) {
        keys.push(format!("model.params.{p}"));
    }
    for p in alpha {
        keys.push(format!("plant.{p}"));
    }
    for p in ["speed", "yaw_rate", "heading0"] {
        keys.push(format!("reference.base.{p}"));
    }
    let harmonic = ["amplitude", "frequency", "phase", "wave"];
    let mut signals = vec![];
    for joint in ["theta_1", "theta_2"] {
        keys.push(format!("reference.{joint}.offset"));
        keys.push(format!("reference.{joint}.rate"));
        signals.push(format!("reference.{joint}.harmonics"));
    }
    for (section, channels) in [
        ("disturbance", &["tau_r", "tau_l", "tau_1", "tau_2"][..]),
        ("perturbation", &alpha[..]),
    ] {
        keys.push(format!("{section}.start"));
        signals.extend(channels.iter().map(|c| format!("{section}.{c}")));
    }
    keys.push("disturbance.scale".into());
    for s in signals {
        // An empty list is a leaf itself.
        keys.extend(harmonic.iter().map(|h| format!("{s}[].{h}")));
        keys.push(s);
    }
    for p in [
        "horizon",
        "step",
        "output_interval",
        "integrator",
        "rtol",
        "atol",
        "sample_period",
        "divergence_bound",
    ] {
        keys.push(format!("simulation.{p}"));
    }
    for p in ["name", "disturbance", "perturbation"] {
        keys.push(format!("run[].{p}"));
    }
    for p in [
        "type",
        "kp",
        "ki",
        "kd",
        "gamma",
        "kd1",
        "gamma_alpha",
        "gamma_d",
        "adapt_parameters",
        "adapt_disturbance",
    ] {
        keys.push(format!("run[].controller.{p}"));
    }
    // Sections that name or shape outputs only.
    keys.extend(["metrics.*", "figure[].*", "report.*"].map(String::from));
    keys
}

/// Whether `path` (with `[]` for indices) matches an allowed key.
fn allowed(keys: &[String], path: &str) -> bool {
    keys.iter().any(|p| match p.strip_suffix('*') {
        None => p == path,
        Some(head) => path.starts_with(head),
    })
}

/// The leaf key paths of a TOML value (`[]` for every array index; an array of numbers
/// or strings is one leaf).
fn leaf_paths(value: &toml::Value, prefix: &str, out: &mut Vec<String>) {
    match value {
        toml::Value::Table(t) => {
            for (k, v) in t {
                let p = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                leaf_paths(v, &p, out);
            }
        }
        toml::Value::Array(a) if a.iter().any(|v| v.is_table()) => {
            for v in a {
                leaf_paths(v, &format!("{prefix}[]"), out);
            }
        }
        _ => out.push(prefix.to_string()),
    }
}

/// The keys of `scenario` that are not on the batched kernel's allow-list (empty when it
/// covers them all).
pub fn unbatched_keys(scenario: &Scenario) -> Vec<String> {
    let Ok(value) = toml::Value::try_from(scenario) else {
        return vec!["(scenario not representable as TOML)".into()];
    };
    let mut paths = Vec::new();
    leaf_paths(&value, "", &mut paths);
    let keys = allowed_keys();
    paths.retain(|p| !allowed(&keys, p));
    paths.dedup();
    paths
}

/// Whether run `index` of `scenario` runs on the batched kernel: every key of the
/// scenario is on the allow-list, the integrator is RK4, and the controller is one the
/// kernel implements (all four today).
pub fn batchable(scenario: &Scenario, index: usize) -> bool {
    index < scenario.runs.len()
        && scenario.simulation.integrator == crate::IntegratorName::Rk4
        && covered_controller(&scenario.runs[index].controller)
        && unbatched_keys(scenario).is_empty()
}

fn covered_controller(c: &AnyController) -> bool {
    matches!(
        c,
        AnyController::Pid(_) | AnyController::Pbc(_) | AnyController::Apbc(_) | AnyController::ComputedTorque(_)
    )
}

/// Emits module `$name`: the whole kernel (dynamics, solve, time inputs, control laws,
/// right-hand side, RK4 loop) for `$lanes` lanes, every function of it carrying the
/// attributes given (the instruction set's `target_feature`). Each function is its own
/// function compiled for that target; only the tiny [`lane::Lanes`] operations are
/// inlined into them.
macro_rules! isa_kernel {
    ($(#[$doc:meta])* $name:ident, $lanes:literal $(, $isa:meta)*) => {
        $(#[$doc])*
        pub(crate) mod $name {
            /// Lanes of this kernel.
            pub(crate) const L: usize = $lanes;
            crate::sim::lanes::generated_lanes::generated_lanes!($(#[$isa])*);
            crate::sim::lanes::solve::solve_lanes!($(#[$isa])*);
            crate::sim::lanes::time_inputs::time_inputs_lanes!($(#[$isa])*);
            crate::sim::lanes::control::control_lanes!($(#[$isa])*);
            crate::sim::lanes::kernel::kernel_lanes!($(#[$isa])*);
        }
    };
}

isa_kernel!(
    /// 2 lanes on the baseline target (SSE2 on x86-64).
    baseline,
    2
);
#[cfg(target_arch = "x86_64")]
isa_kernel!(
    /// 4 lanes with AVX2 (callable only where the CPU has it).
    avx2,
    4,
    target_feature(enable = "avx2")
);
#[cfg(target_arch = "x86_64")]
isa_kernel!(
    /// 8 lanes with AVX-512F (callable only where the CPU has it).
    avx512,
    8,
    target_feature(enable = "avx512f")
);
#[cfg(test)]
isa_kernel!(
    /// 4 lanes on the baseline target: the kernel's source at a second lane count for the
    /// unit tests, runnable on any CPU (they test its dynamics, laws and solve).
    #[allow(dead_code)]
    portable4,
    4
);

/// One batch on the kernel of `width`.
// The only unsafe code of the crate: calling a `#[target_feature]` function, each call
// guarded by the run-time check of that very feature.
#[allow(unsafe_code)]
fn dispatch(
    width: LaneWidth,
    sims: &[&Simulation<'_, AnyController>],
    grid: &Grid,
    observers: &mut [&mut dyn Observer],
) -> Option<Vec<Outcome>> {
    match width.effective() {
        LaneWidth::Scalar => None,
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `effective` gives `Four` only where the CPU has AVX2.
        LaneWidth::Four => unsafe { avx2::step::run_batch(sims, grid, observers) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `effective` gives `Eight` only where the CPU has AVX-512F.
        LaneWidth::Eight => unsafe { avx512::step::run_batch(sims, grid, observers) },
        _ => baseline::step::run_batch(sims, grid, observers),
    }
}

/// Simulates run `runs[j].1` of scenario `runs[j].0` into `observers[j]`, for every `j`,
/// and returns the outcomes in that order: what [`Scenario::simulate`] of each gives, bit
/// for bit, whatever `width`. Runs that [`batchable`] accepts and that share a time grid,
/// a model and a controller kind go through the batched kernel `width.lanes()` at a time
/// (in their order); the others run one by one on the scalar loop.
///
/// # Panics
/// As [`Scenario::simulate`]: for a run index out of range, or a scenario changed after
/// validation to hold more than [`crate::MAX_HARMONICS`] harmonics.
pub fn simulate_runs<O: Observer>(width: LaneWidth, runs: &[(&Scenario, usize)], observers: &mut [O]) -> Vec<Outcome> {
    assert_eq!(runs.len(), observers.len(), "one observer per run");
    let plants: Vec<_> = runs.iter().map(|(sc, i)| sc.plant(&sc.runs[*i])).collect();
    let sims: Vec<_> = runs
        .iter()
        .zip(&plants)
        .map(|((sc, i), p)| sc.simulation(*i, p))
        .collect();
    let width = width.effective();
    let mut outcomes: Vec<Option<Outcome>> = vec![None; runs.len()];
    let lanes = width.lanes();
    if lanes > 1 {
        // Groups of batchable runs with the same grid, model and controller kind, in order.
        let mut groups: Vec<(Grid, crate::ModelKind, &'static str, Vec<usize>)> = Vec::new();
        for (j, ((sc, i), sim)) in runs.iter().zip(&sims).enumerate() {
            if !batchable(sc, *i) {
                continue;
            }
            let Some(grid) = Grid::of(sim) else { continue };
            let key = (grid, sim.plant.robot.kind, crate::Controller::name(sim.controller));
            match groups.iter_mut().find(|g| (g.0, g.1, g.2) == key && g.3.len() < lanes) {
                Some(g) => g.3.push(j),
                None => groups.push((key.0, key.1, key.2, vec![j])),
            }
        }
        for (grid, _, _, members) in groups {
            let batch: Vec<_> = members.iter().map(|&j| &sims[j]).collect();
            // `members` is in increasing order: the observers of the group, in its order.
            let mut obs: Vec<&mut dyn Observer> = observers
                .iter_mut()
                .enumerate()
                .filter(|(j, _)| members.contains(j))
                .map(|(_, o)| o as &mut dyn Observer)
                .collect();
            if let Some(done) = dispatch(width, &batch, &grid, &mut obs) {
                for (&j, o) in members.iter().zip(done) {
                    outcomes[j] = Some(o);
                }
            }
        }
    }
    for (j, slot) in outcomes.iter_mut().enumerate() {
        if slot.is_none() {
            let (sc, i) = runs[j];
            *slot = Some(sc.simulate(i, &mut observers[j]));
        }
    }
    outcomes.into_iter().map(|o| o.expect("every run simulated")).collect()
}
