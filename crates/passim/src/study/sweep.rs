//! Sweep files (TOML): Monte-Carlo and grid robustness studies over a base scenario.
//!
//! A sweep names a base scenario file (one of the paper's models, [`Scenario`], or a URDF
//! robot, [`UrdfScenario`]: one [`SweepPlan`] for both), a number of samples, a seed, a success
//! criterion, and a list of `[[vary]]` entries. Each entry names a number of the
//! scenario by its dotted path in the scenario's TOML (`"plant.m_p"`,
//! `"disturbance.tau_r[0].frequency"`, `"run[2].controller.kd1[0]"`) and gives its
//! distribution:
//!
//! ```toml
//! scenario = "paper.toml"       # relative to the sweep file
//! samples = 1000                # random draws (per grid point)
//! seed = 1
//! threshold = 0.02              # rad
//! success_window = "15-30"      # a window of the scenario's [metrics]
//!
//! [[vary]]
//! key = "plant.m_p"
//! distribution = "uniform"      # or "normal", "log-uniform", "grid"
//! min = 0.7
//! max = 1.3
//! ```
//!
//! Sample `k` of a sweep is fully determined by `(seed, k)`: its random values come from
//! [`SplitMix64::for_stream`]`(seed, k, i)` for vary entry `i`, its grid values from the
//! digits of `k / samples` (see [`Sweep::values`]). A sample's values therefore never
//! depend on the order in which samples are run, on the number of threads, or on how the
//! samples are split into shards.
//!
//! A sampled scenario is built by converting the base scenario to a [`toml::Value`],
//! setting each varied number at its path, deserializing back and
//! validating: a value that makes the scenario invalid (a negative mass factor from a
//! normal draw, say) is an error naming the sweep file, the sample, the key and the value.
//!
//! A URDF scenario's key paths address it as [`UrdfScenario::expanded_file`] writes it:
//! every per-joint value is a table of every joint by name, `Γ_α` a table by parameter name
//! and `[plant] factors` has every body, so that `run[2].controller.kd1.arm_7_joint` or
//! `plant.factors.arm_7_link` name one number however the file wrote it (one number for
//! all joints, an array, a table with `"*"`). What is the robot's (the coordinates in the
//! metric columns, the loop that simulates a run) is the plan's [`SweepBase`] and
//! [`SweepScenario`]; everything else is written once.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::{
    Controller, Scenario, ScenarioError, Status, UrdfModelSection, UrdfRobot, UrdfScenario, UrdfScenarioFile, Window,
};

/// Largest number of samples a sweep may have (random draws × grid points).
pub const MAX_SWEEP_SAMPLES: u64 = 100_000_000;

/// Errors of sweep files and sampled scenarios.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SweepError {
    /// Not valid TOML or not matching the schema (the parser's message carries line,
    /// column and key).
    #[error("{file}: {message}")]
    Parse {
        /// The sweep file.
        file: String,
        /// The parser's message.
        message: String,
    },
    /// A value outside its allowed range.
    #[error("{file}: `{key}` = {value} is not allowed: expected {allowed}")]
    Invalid {
        /// The sweep file.
        file: String,
        /// Dotted key path in the sweep file.
        key: String,
        /// The value, as text.
        value: String,
        /// The allowed range.
        allowed: String,
    },
    /// A key that is missing, not used, or does not fit the base scenario.
    #[error("{file}: `{key}`: {message}")]
    Key {
        /// The sweep file.
        file: String,
        /// Dotted key path in the sweep file.
        key: String,
        /// What is wrong.
        message: String,
    },
    /// A sample whose values make the scenario invalid.
    #[error("{file}: sample {sample}: {message}")]
    Sample {
        /// The sweep file.
        file: String,
        /// The sample's index.
        sample: u64,
        /// Which key and value, and why the scenario is invalid.
        message: String,
    },
}

/// The drift columns of a sweep whose runs have sensors ([`SweepLayout::tracks_drift`]):
/// the drift of `‖α̂‖`, the largest `‖α̂‖` and the largest `‖τ̂_p‖`.
pub const DRIFT_COLUMNS: [&str; 3] = ["alpha_hat_drift", "alpha_hat_max", "tau_hat_max"];

/// The distribution of one varied number.
#[derive(Clone, Debug, PartialEq)]
pub enum Distribution {
    /// `distribution = "uniform"`: uniform on `[min, max]`.
    Uniform {
        /// Lower bound.
        min: f64,
        /// Upper bound (`>= min`).
        max: f64,
    },
    /// `distribution = "normal"`: Gaussian (Box–Muller), unbounded.
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation (`>= 0`).
        std: f64,
    },
    /// `distribution = "log-uniform"`: `ln x` uniform on `[ln min, ln max]`.
    LogUniform {
        /// Lower bound (`> 0`).
        min: f64,
        /// Upper bound (`>= min`).
        max: f64,
    },
    /// `distribution = "grid"`: every value in turn; grids combine as a Cartesian
    /// product, and every grid point gets `samples` random draws of the other entries.
    Grid {
        /// The values (at least one).
        values: Vec<f64>,
    },
}

impl Distribution {
    /// The name used in sweep files.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Uniform { .. } => "uniform",
            Self::Normal { .. } => "normal",
            Self::LogUniform { .. } => "log-uniform",
            Self::Grid { .. } => "grid",
        }
    }

    /// One random draw; `None` for a grid, whose values are enumerated, not drawn.
    ///
    /// Uniform and log-uniform use one draw of `rng`, normal two (Box–Muller).
    pub fn draw(&self, rng: &mut SplitMix64) -> Option<f64> {
        match *self {
            Self::Uniform { min, max } => {
                if min == max {
                    Some(min)
                } else {
                    Some((min + (max - min) * rng.next_f64()).clamp(min, max))
                }
            }
            Self::Normal { mean, std } => {
                // Box–Muller: u1 in (0, 1] keeps the logarithm finite.
                let u1 = 1.0 - rng.next_f64();
                let u2 = rng.next_f64();
                let z = (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
                Some(mean + std * z)
            }
            Self::LogUniform { min, max } => {
                if min == max {
                    Some(min)
                } else {
                    let (a, b) = (min.ln(), max.ln());
                    Some((a + (b - a) * rng.next_f64()).exp().clamp(min, max))
                }
            }
            Self::Grid { .. } => None,
        }
    }

    /// A short description, e.g. `uniform [0.7, 1.3]`.
    pub fn describe(&self) -> String {
        match self {
            Self::Uniform { min, max } => format!("uniform [{min}, {max}]"),
            Self::Normal { mean, std } => format!("normal (mean {mean}, std {std})"),
            Self::LogUniform { min, max } => format!("log-uniform [{min}, {max}]"),
            Self::Grid { values } => {
                let v: Vec<String> = values.iter().map(|x| x.to_string()).collect();
                format!("grid [{}]", v.join(", "))
            }
        }
    }
}

/// One `[[vary]]` entry: a number of the scenario and its distribution.
#[derive(Clone, Debug, PartialEq)]
pub struct Vary {
    /// Dotted path into the scenario's TOML, e.g. `"plant.m_p"` or `"initial.q[3]"`.
    pub key: String,
    /// Its distribution.
    pub distribution: Distribution,
}

/// A validated sweep file.
#[derive(Clone, Debug, PartialEq)]
pub struct Sweep {
    /// Name (the file's stem unless given).
    pub name: String,
    /// One-line description.
    pub description: String,
    /// The base scenario's path, relative to the sweep file.
    pub scenario: String,
    /// Random draws per grid point (the number of samples when there is no grid).
    pub samples: u64,
    /// Seed of every random draw.
    pub seed: u64,
    /// A sample succeeds for a run when the run completed and every coordinate's RMS
    /// error over `success_window` is below this (rad).
    pub threshold: f64,
    /// Name of the metric window of the success criterion.
    pub success_window: String,
    /// Names of the base scenario's runs to simulate; empty = all of them.
    pub runs: Vec<String>,
    /// The varied numbers.
    pub vary: Vec<Vary>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSweep {
    #[serde(default)]
    name: Option<String>,
    #[serde(default)]
    description: String,
    scenario: String,
    samples: u64,
    seed: u64,
    threshold: f64,
    success_window: String,
    #[serde(default)]
    runs: Vec<String>,
    #[serde(default)]
    vary: Vec<RawVary>,
}

#[derive(Deserialize, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
enum DistName {
    Uniform,
    Normal,
    LogUniform,
    Grid,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawVary {
    key: String,
    distribution: DistName,
    #[serde(default)]
    min: Option<f64>,
    #[serde(default)]
    max: Option<f64>,
    #[serde(default)]
    mean: Option<f64>,
    #[serde(default)]
    std: Option<f64>,
    #[serde(default)]
    values: Option<Vec<f64>>,
}

/// Most values a grid may list.
const MAX_GRID_VALUES: usize = 100_000;

impl Sweep {
    /// Parses and validates a sweep file; `file` names it in messages (and gives the
    /// default name, its stem). The base scenario is checked by [`SweepPlan::new`].
    pub fn from_toml(text: &str, file: &str) -> Result<Self, SweepError> {
        // Formatted like a scenario's errors: position, dotted key, allowed values.
        let raw: RawSweep = toml::from_str(text).map_err(|e| SweepError::Parse {
            file: file.to_string(),
            message: crate::study::scenario::parse_message(text, &e),
        })?;
        let bad = |key: &str, value: String, allowed: &str| SweepError::Invalid {
            file: file.to_string(),
            key: key.to_string(),
            value,
            allowed: allowed.to_string(),
        };
        let keyerr = |key: String, message: String| SweepError::Key {
            file: file.to_string(),
            key,
            message,
        };
        let name = match raw.name {
            Some(n) => {
                if n.is_empty() {
                    return Err(bad("name", "\"\"".into(), "a non-empty name"));
                }
                n
            }
            None => std::path::Path::new(file)
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .filter(|s| !s.is_empty())
                .unwrap_or_else(|| "sweep".into()),
        };
        if raw.scenario.is_empty() {
            return Err(bad("scenario", "\"\"".into(), "the path of the base scenario file"));
        }
        if raw.samples == 0 {
            return Err(bad("samples", "0".into(), "a number of samples >= 1"));
        }
        if !(raw.threshold.is_finite() && raw.threshold > 0.0) {
            return Err(bad("threshold", raw.threshold.to_string(), "a finite number > 0 (rad)"));
        }
        if raw.success_window.is_empty() {
            return Err(bad(
                "success_window",
                "\"\"".into(),
                "the name of a window of the scenario's [metrics]",
            ));
        }
        let mut seen = BTreeSet::new();
        for (i, r) in raw.runs.iter().enumerate() {
            if r.is_empty() || !seen.insert(r.clone()) {
                return Err(bad(&format!("runs[{i}]"), format!("{r:?}"), "a run name listed once"));
            }
        }
        if raw.vary.is_empty() {
            return Err(keyerr(
                "vary".into(),
                "at least one [[vary]] entry is needed (key and distribution)".into(),
            ));
        }
        let mut keys = BTreeSet::new();
        let mut vary = Vec::with_capacity(raw.vary.len());
        for (i, v) in raw.vary.into_iter().enumerate() {
            let at = |k: &str| format!("vary[{i}].{k}");
            if let Err(m) = parse_path(&run_as_index(&v.key)) {
                return Err(keyerr(at("key"), format!("{:?} is not a key path: {m}", v.key)));
            }
            if !keys.insert(v.key.clone()) {
                return Err(keyerr(
                    at("key"),
                    format!("{:?} is varied by an earlier entry already", v.key),
                ));
            }
            let (dist, used): (Distribution, &[&str]) = match v.distribution {
                DistName::Uniform | DistName::LogUniform => {
                    let log = v.distribution == DistName::LogUniform;
                    let dname = if log { "log-uniform" } else { "uniform" };
                    let min = v.min.ok_or_else(|| {
                        keyerr(
                            at("min"),
                            format!("missing: distribution \"{dname}\" needs min and max"),
                        )
                    })?;
                    let max = v.max.ok_or_else(|| {
                        keyerr(
                            at("max"),
                            format!("missing: distribution \"{dname}\" needs min and max"),
                        )
                    })?;
                    if log {
                        if !(min.is_finite() && min > 0.0) {
                            return Err(bad(&at("min"), min.to_string(), "a finite number > 0 (log-uniform)"));
                        }
                    } else if !min.is_finite() {
                        return Err(bad(&at("min"), min.to_string(), "a finite number"));
                    }
                    if !(max.is_finite() && max >= min) {
                        return Err(bad(
                            &at("max"),
                            max.to_string(),
                            &format!("a finite number >= min = {min}"),
                        ));
                    }
                    let d = if log {
                        Distribution::LogUniform { min, max }
                    } else {
                        Distribution::Uniform { min, max }
                    };
                    (d, &["min", "max"])
                }
                DistName::Normal => {
                    let mean = v.mean.ok_or_else(|| {
                        keyerr(at("mean"), "missing: distribution \"normal\" needs mean and std".into())
                    })?;
                    let std = v.std.ok_or_else(|| {
                        keyerr(at("std"), "missing: distribution \"normal\" needs mean and std".into())
                    })?;
                    if !mean.is_finite() {
                        return Err(bad(&at("mean"), mean.to_string(), "a finite number"));
                    }
                    if !(std.is_finite() && std >= 0.0) {
                        return Err(bad(&at("std"), std.to_string(), "a finite number >= 0"));
                    }
                    (Distribution::Normal { mean, std }, &["mean", "std"])
                }
                DistName::Grid => {
                    let values = v.values.clone().ok_or_else(|| {
                        keyerr(
                            at("values"),
                            "missing: distribution \"grid\" needs values = [...]".into(),
                        )
                    })?;
                    if values.is_empty() || values.len() > MAX_GRID_VALUES {
                        return Err(bad(
                            &at("values"),
                            format!("a list of {}", values.len()),
                            &format!("1 to {MAX_GRID_VALUES} values"),
                        ));
                    }
                    for (j, x) in values.iter().enumerate() {
                        if !x.is_finite() {
                            return Err(bad(&format!("vary[{i}].values[{j}]"), x.to_string(), "a finite number"));
                        }
                    }
                    (Distribution::Grid { values }, &["values"])
                }
            };
            for (k, present) in [
                ("min", v.min.is_some()),
                ("max", v.max.is_some()),
                ("mean", v.mean.is_some()),
                ("std", v.std.is_some()),
                ("values", v.values.is_some()),
            ] {
                if present && !used.contains(&k) {
                    return Err(keyerr(
                        at(k),
                        format!(
                            "not used by distribution \"{}\", which takes {}",
                            dist.name(),
                            used.join(" and ")
                        ),
                    ));
                }
            }
            vary.push(Vary {
                key: v.key,
                distribution: dist,
            });
        }
        let sweep = Sweep {
            name,
            description: raw.description,
            scenario: raw.scenario,
            samples: raw.samples,
            seed: raw.seed,
            threshold: raw.threshold,
            success_window: raw.success_window,
            runs: raw.runs,
            vary,
        };
        match sweep.checked_total() {
            Some(n) if n <= MAX_SWEEP_SAMPLES => Ok(sweep),
            _ => Err(bad(
                "samples",
                sweep.samples.to_string(),
                &format!(
                    "at most {MAX_SWEEP_SAMPLES} samples in all (samples × {} grid points)",
                    sweep.grid_points()
                ),
            )),
        }
    }

    fn checked_total(&self) -> Option<u64> {
        self.vary.iter().try_fold(self.samples, |acc, v| match &v.distribution {
            Distribution::Grid { values } => acc.checked_mul(values.len() as u64),
            _ => Some(acc),
        })
    }

    /// Number of grid points: the product of the grids' sizes (1 without a grid).
    pub fn grid_points(&self) -> u64 {
        self.vary
            .iter()
            .map(|v| match &v.distribution {
                Distribution::Grid { values } => values.len() as u64,
                _ => 1,
            })
            .fold(1u64, |a, b| a.saturating_mul(b))
    }

    /// Total number of samples: `samples × grid_points()`.
    pub fn total_samples(&self) -> u64 {
        self.checked_total().unwrap_or(u64::MAX)
    }

    /// The samples that shard `(k, n)` runs, `k − 1, k − 1 + n, …` (`1 ≤ k ≤ n`, checked by
    /// the caller); every sample without a shard.
    pub fn shard_samples(&self, shard: Option<(u64, u64)>) -> Vec<u64> {
        match shard {
            None => (0..self.total_samples()).collect(),
            Some((k, n)) => (k - 1..self.total_samples()).step_by(n as usize).collect(),
        }
    }

    /// The values of sample `k`, one per vary entry, in the file's order.
    ///
    /// Random entries: `distribution.draw(SplitMix64::for_stream(seed, k, i))` for entry
    /// `i`. Grid entries: grid point `g = k / samples`, written in mixed radix over the
    /// grids in file order with the last grid varying fastest (like nested loops).
    pub fn values(&self, k: u64) -> Vec<f64> {
        let mut g = k / self.samples;
        let mut out = vec![0.0; self.vary.len()];
        for (i, v) in self.vary.iter().enumerate().rev() {
            if let Distribution::Grid { values } = &v.distribution {
                let n = values.len() as u64;
                out[i] = values[(g % n) as usize];
                g /= n;
            }
        }
        for (i, v) in self.vary.iter().enumerate() {
            let mut rng = SplitMix64::for_stream(self.seed, k, i as u64);
            if let Some(x) = v.distribution.draw(&mut rng) {
                out[i] = x;
            }
        }
        out
    }
}

/// SplitMix64 (Steele, Lea & Flood 2014; Vigna's reference constants): a 64-bit state
/// advanced by the golden-ratio increment and passed through a bijective mixing
/// function. Small, fast, statistically good for simulation inputs (not cryptographic).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SplitMix64 {
    state: u64,
}

const GOLDEN_GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// The SplitMix64 finalizer (a bijection of `u64`).
fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl SplitMix64 {
    /// A generator starting from `seed`.
    pub fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// The generator of vary entry `vary` of sample `sample` in a sweep seeded `seed`:
    /// its state is `h(h(h(seed + γ) + sample + γ) + vary + γ)` with `h` the SplitMix64
    /// finalizer and `γ` the golden-ratio increment (wrapping arithmetic), so that every
    /// `(seed, sample, vary)` gets its own, well-mixed stream.
    pub fn for_stream(seed: u64, sample: u64, vary: u64) -> Self {
        let mut h = mix64(seed.wrapping_add(GOLDEN_GAMMA));
        for x in [sample, vary] {
            h = mix64(h.wrapping_add(x).wrapping_add(GOLDEN_GAMMA));
        }
        Self::new(h)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(GOLDEN_GAMMA);
        mix64(self.state)
    }

    /// A uniform number in `[0, 1)` with 53 random bits.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// One step of a key path: a table key or an array index.
#[derive(Clone, Debug, PartialEq, Eq)]
enum Step {
    Key(String),
    Index(usize),
}

fn parse_path(path: &str) -> Result<Vec<Step>, String> {
    if path.is_empty() {
        return Err("empty".into());
    }
    let mut steps = Vec::new();
    for part in path.split('.') {
        let (name, mut rest) = match part.find('[') {
            Some(p) => (&part[..p], &part[p..]),
            None => (part, ""),
        };
        if name.is_empty() && (steps.is_empty() || rest.is_empty()) {
            return Err(format!(
                "empty key in {path:?} (write e.g. \"plant.m_p\" or \"run[2].controller.kd1[0]\")"
            ));
        }
        if name.contains(']') || name.chars().any(char::is_whitespace) {
            return Err(format!("bad key {name:?}"));
        }
        if !name.is_empty() {
            steps.push(Step::Key(name.to_string()));
        }
        while !rest.is_empty() {
            let close = rest.find(']').ok_or_else(|| format!("unclosed `[` in {part:?}"))?;
            let idx = &rest[1..close];
            if idx.is_empty() || !idx.bytes().all(|b| b.is_ascii_digit()) {
                return Err(format!("bad index [{idx}] in {part:?}: expected a number, e.g. [0]"));
            }
            let i: usize = idx.parse().map_err(|_| format!("index [{idx}] is too large"))?;
            steps.push(Step::Index(i));
            rest = &rest[close + 1..];
            if !rest.is_empty() && !rest.starts_with('[') {
                return Err(format!("unexpected {rest:?} after an index in {part:?}"));
            }
        }
    }
    Ok(steps)
}

/// The run selector and the rest of a key path that starts with a run: `("6",
/// ".controller.kp")` for `run[6].controller.kp`, `("apbc-payload", ".controller.kp")` for
/// `run[apbc-payload].controller.kp`. Run names may hold `.`, so this is read before the
/// path is split at dots.
fn run_selector(key: &str) -> Option<(&str, &str)> {
    let inner = key.strip_prefix("run[")?;
    let close = inner.find(']')?;
    Some((&inner[..close], &inner[close + 1..]))
}

fn is_index(selector: &str) -> bool {
    !selector.is_empty() && selector.bytes().all(|b| b.is_ascii_digit())
}

/// `key` with a run named by its name written as index 0, for checking the rest of the
/// path's syntax before the base scenario (and so the run's index) is known.
fn run_as_index(key: &str) -> std::borrow::Cow<'_, str> {
    match run_selector(key) {
        Some((sel, rest)) if !sel.is_empty() && !is_index(sel) => format!("run[0]{rest}").into(),
        _ => key.into(),
    }
}

/// Rewrites every vary key of `sweep` (the file `file`) that names its run
/// (`run[apbc-payload].controller.kp`) into the index form (`run[6].controller.kp`), so
/// that the samples table, `sweep.json` and the figures are the same whichever form the
/// file used; `names` are the base scenario's runs in its order. With `paper`, the base
/// scenario of the paper's models as TOML, entries named by coordinate or parameter are
/// written as indices too ([`names_as_indices`]).
///
/// # Errors
/// [`SweepError::Key`] naming `vary[i].key` for a name that is not a run of the base
/// scenario, for a run (by name or index) that the sweep's `runs` does not simulate, and
/// for two entries that name the same number once resolved.
fn resolve_run_keys(
    sweep: &mut Sweep,
    file: &str,
    names: &[&str],
    (base_file, paper): (&str, Option<&toml::Value>),
) -> Result<(), SweepError> {
    let keyerr = |i: usize, message: String| SweepError::Key {
        file: file.to_string(),
        key: format!("vary[{i}].key"),
        message,
    };
    let simulated = |name: &str| sweep.runs.is_empty() || sweep.runs.iter().any(|r| r == name);
    let mut resolved = Vec::with_capacity(sweep.vary.len());
    for (i, v) in sweep.vary.iter().enumerate() {
        let Some((sel, rest)) = run_selector(&v.key) else {
            resolved.push(v.key.clone());
            continue;
        };
        let index = if is_index(sel) {
            match sel.parse::<usize>() {
                Ok(k) if k < names.len() => k,
                // Out of range: the key check reports it with the runs there are.
                _ => {
                    resolved.push(v.key.clone());
                    continue;
                }
            }
        } else {
            names.iter().position(|n| *n == sel).ok_or_else(|| {
                keyerr(
                    i,
                    format!(
                        "{:?} names no run of the base scenario {base_file} (its runs: {})",
                        v.key,
                        names.join(", ")
                    ),
                )
            })?
        };
        if !simulated(names[index]) {
            return Err(keyerr(
                i,
                format!(
                    "{:?} varies run {index} ({}), which this sweep does not simulate (`runs` = [{}]): \
                     add it to `runs` or vary a run listed there",
                    v.key,
                    names[index],
                    sweep.runs.join(", ")
                ),
            ));
        }
        resolved.push(format!("run[{index}]{rest}"));
    }
    if let Some(base) = paper {
        for key in &mut resolved {
            *key = names_as_indices(key, base);
        }
    }
    for (i, key) in resolved.iter().enumerate() {
        if let Some(j) = resolved[..i].iter().position(|k| k == key) {
            return Err(keyerr(
                i,
                format!(
                    "{:?} is the number {:?} of vary[{j}] already ({key})",
                    sweep.vary[i].key, sweep.vary[j].key
                ),
            ));
        }
    }
    for (v, key) in sweep.vary.iter_mut().zip(resolved) {
        v.key = key;
    }
    Ok(())
}

/// `key` of a paper scenario with its names of array entries as indices, as the scenario
/// serialises them: a coordinate (`run[2].controller.kd1.theta_1` is
/// `run[2].controller.kd1[2]`) of an array of four, a parameter of `gamma_alpha`
/// (`….gamma_alpha.m_2` is `….gamma_alpha[2]`).
fn names_as_indices(key: &str, base: &toml::Value) -> String {
    let Ok(steps) = parse_path(key) else {
        return key.to_string();
    };
    let (mut cur, mut out) = (Some(base), Vec::with_capacity(steps.len()));
    for st in steps {
        let st = match (&st, cur, out.last()) {
            (Step::Key(k), Some(toml::Value::Array(a)), last) => {
                let names: &[&str] = match last {
                    Some(Step::Key(g)) if g == "gamma_alpha" => &crate::ALPHA_NAMES,
                    _ if a.len() == 4 => &crate::table::COORDINATES,
                    _ => &[],
                };
                names.iter().position(|n| n == k).map_or(st, Step::Index)
            }
            _ => st,
        };
        cur = match (&st, cur) {
            (Step::Key(k), Some(toml::Value::Table(t))) => t.get(k),
            (Step::Index(i), Some(toml::Value::Array(a))) => a.get(*i),
            _ => None,
        };
        out.push(st);
    }
    path_text(&out)
}

fn path_text(steps: &[Step]) -> String {
    let mut s = String::new();
    for st in steps {
        match st {
            Step::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(k);
            }
            Step::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

fn describe_steps(steps: &[Step]) -> String {
    let s = path_text(steps);
    if s.is_empty() {
        "the top level".into()
    } else {
        format!("`{s}`")
    }
}

fn walk<'a>(root: &'a mut toml::Value, steps: &[Step]) -> Result<&'a mut toml::Value, String> {
    let mut cur = root;
    for (n, st) in steps.iter().enumerate() {
        let here = describe_steps(&steps[..n]);
        cur = match st {
            Step::Key(k) => match cur {
                toml::Value::Table(t) => {
                    if !t.contains_key(k) {
                        let keys: Vec<&str> = t.keys().map(String::as_str).collect();
                        return Err(format!("no key `{k}` in {here} (it has: {})", keys.join(", ")));
                    }
                    t.get_mut(k).expect("checked")
                }
                other => return Err(format!("{here} is {}, not a table", kind(other))),
            },
            Step::Index(i) => match cur {
                toml::Value::Array(a) => {
                    let len = a.len();
                    a.get_mut(*i)
                        .ok_or_else(|| format!("index [{i}] is out of range: {here} has {len} entries"))?
                }
                other => return Err(format!("{here} is {}, not an array", kind(other))),
            },
        };
    }
    Ok(cur)
}

fn kind(v: &toml::Value) -> &'static str {
    match v {
        toml::Value::String(_) => "a string",
        toml::Value::Integer(_) => "an integer",
        toml::Value::Float(_) => "a number",
        toml::Value::Boolean(_) => "a boolean",
        toml::Value::Datetime(_) => "a date",
        toml::Value::Array(_) => "an array",
        toml::Value::Table(_) => "a table",
    }
}

/// The value at a dotted path (`"a.b[2].c"`: table keys and `[i]` indices).
fn get_path<'a>(root: &'a toml::Value, path: &str) -> Result<&'a toml::Value, String> {
    let steps = parse_path(path)?;
    let mut cur = root;
    for (n, st) in steps.iter().enumerate() {
        let here = describe_steps(&steps[..n]);
        cur = match (st, cur) {
            (Step::Key(k), toml::Value::Table(t)) => t.get(k).ok_or_else(|| {
                let keys: Vec<&str> = t.keys().map(String::as_str).collect();
                format!("no key `{k}` in {here} (it has: {})", keys.join(", "))
            })?,
            (Step::Index(i), toml::Value::Array(a)) => a
                .get(*i)
                .ok_or_else(|| format!("index [{i}] is out of range: {here} has {} entries", a.len()))?,
            (Step::Key(_), other) => return Err(format!("{here} is {}, not a table", kind(other))),
            (Step::Index(_), other) => return Err(format!("{here} is {}, not an array", kind(other))),
        };
    }
    Ok(cur)
}

/// Replaces the value at a dotted path (table keys and `[i]` indices, e.g.
/// `"run[2].controller.kd1[0]"`). The path must exist: nothing is created. The tests'
/// handle on [`walk`], which [`SweepPlan::scenario_with`] uses directly.
#[cfg(test)]
fn set_path(root: &mut toml::Value, path: &str, value: toml::Value) -> Result<(), String> {
    let steps = parse_path(path)?;
    *walk(root, &steps)? = value;
    Ok(())
}

/// A number as the TOML value replacing `old`: an integer where the scenario has an
/// integer and `x` is integral, a float otherwise.
fn number_like(old: &toml::Value, x: f64) -> toml::Value {
    match old {
        toml::Value::Integer(_) if x.fract() == 0.0 && x.abs() < 9.0e15 => toml::Value::Integer(x as i64),
        _ => toml::Value::Float(x),
    }
}

/// Checks that every vary key of `sweep` (the file `file`) names a number of the base
/// scenario `base_file`, as TOML `base_value`.
fn check_vary_keys(sweep: &Sweep, file: &str, base_value: &toml::Value, base_file: &str) -> Result<(), SweepError> {
    for (i, v) in sweep.vary.iter().enumerate() {
        let message = match get_path(base_value, &v.key) {
            Ok(toml::Value::Float(_) | toml::Value::Integer(_)) => continue,
            Ok(other) => format!(
                "{:?} is {} in the base scenario {base_file}; only numbers can be varied",
                v.key,
                kind(other)
            ),
            Err(m) => format!("{:?} is not in the base scenario {base_file}: {m}", v.key),
        };
        return Err(SweepError::Key {
            file: file.to_string(),
            key: format!("vary[{i}].key"),
            message,
        });
    }
    Ok(())
}

/// The index of the sweep's success window among the base scenario's metric `windows`,
/// and the indices of its runs among the base's `runs` (sorted; all of them when the
/// sweep names none), all by name.
///
/// # Errors
/// A window or run the base scenario `base_file` does not have: [`SweepError::Invalid`]
/// naming the sweep file, the key and the names allowed.
fn window_and_runs(
    sweep: &Sweep,
    file: &str,
    windows: &[&str],
    runs: &[&str],
    base_file: &str,
) -> Result<(usize, Vec<usize>), SweepError> {
    let invalid = |key: String, value: &str, allowed: String| SweepError::Invalid {
        file: file.to_string(),
        key,
        value: format!("{value:?}"),
        allowed,
    };
    let window = windows.iter().position(|w| *w == sweep.success_window).ok_or_else(|| {
        invalid(
            "success_window".into(),
            &sweep.success_window,
            if windows.is_empty() {
                format!("a window of [metrics], but {base_file} has none")
            } else {
                format!("a window of {base_file}'s [metrics]: {}", windows.join(", "))
            },
        )
    })?;
    let runs = if sweep.runs.is_empty() {
        (0..runs.len()).collect()
    } else {
        let mut idx = Vec::with_capacity(sweep.runs.len());
        for (i, name) in sweep.runs.iter().enumerate() {
            let k = runs.iter().position(|n| n == name).ok_or_else(|| {
                invalid(
                    format!("runs[{i}]"),
                    name,
                    format!("a run of {base_file}: {}", runs.join(", ")),
                )
            })?;
            idx.push(k);
        }
        idx.sort_unstable();
        idx
    };
    Ok((window, runs))
}

/// The varied values of a sample as text: "`key` = value, …".
fn describe_values(vary: &[Vary], values: &[f64]) -> String {
    let parts: Vec<String> = vary
        .iter()
        .zip(values)
        .map(|(v, x)| format!("`{}` = {x}", v.key))
        .collect();
    parts.join(", ")
}

/// A loaded scenario of a sweep, of either robot: the base scenario given to
/// [`SweepPlan::new`], and the scenario of each sample ([`SweepPlan::scenario`]).
// One per sample, each simulated for many steps: the variants' sizes do not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug)]
pub enum SweepScenario {
    /// A scenario of the paper's models (`paper`, `rigid`).
    Paper(Scenario),
    /// A URDF scenario (`[model] urdf = "…"`).
    Urdf(UrdfScenario),
}

impl SweepScenario {
    /// Parses a scenario file (named `source` in messages): a URDF scenario when it has
    /// `[model] urdf` ([`UrdfScenario::is_urdf_scenario`]; its URDF path relative to
    /// `dir`), else one of the paper's models.
    ///
    /// # Errors
    /// As [`Scenario::from_toml`] and [`UrdfScenario::from_toml`].
    pub fn from_toml(text: &str, source: &str, dir: &Path) -> Result<Self, ScenarioError> {
        if UrdfScenario::is_urdf_scenario(text) {
            UrdfScenario::from_toml(text, source, dir).map(Self::Urdf)
        } else {
            Scenario::from_toml(text, source).map(Self::Paper)
        }
    }

    /// The scenario of the paper's models, if it is one.
    pub fn paper(&self) -> Option<&Scenario> {
        match self {
            Self::Paper(sc) => Some(sc),
            Self::Urdf(_) => None,
        }
    }

    /// The URDF scenario, if it is one.
    pub fn urdf(&self) -> Option<&UrdfScenario> {
        match self {
            Self::Urdf(sc) => Some(sc),
            Self::Paper(_) => None,
        }
    }
}

/// The base scenario of a [`SweepLayout`], as written: all that the rows of either robot
/// need, without the URDF file (`passim merge` reads it from the copies in the shards).
#[derive(Clone, Debug)]
pub enum SweepBase {
    /// A scenario of the paper's models: the coordinates `θr, θl, θ1, θ2`.
    Paper(Scenario),
    /// A URDF scenario.
    Urdf {
        /// The file as written.
        file: UrdfScenarioFile,
        /// The robot's coordinates (`η` order), the names in the metric columns.
        coordinates: Vec<String>,
    },
}

impl SweepBase {
    /// The scenario's name.
    pub fn name(&self) -> &str {
        match self {
            Self::Paper(sc) => &sc.name,
            Self::Urdf { file, .. } => &file.name,
        }
    }

    /// The model: `paper` or `rigid`, or the URDF file as the scenario names it.
    pub fn model(&self) -> &str {
        match self {
            Self::Paper(sc) => sc.model.name.name(),
            Self::Urdf { file, .. } => &file.model.urdf,
        }
    }

    /// The coordinates' names in the metric columns.
    pub fn coordinates(&self) -> Vec<&str> {
        match self {
            Self::Paper(_) => crate::table::COORDINATES.to_vec(),
            Self::Urdf { coordinates, .. } => coordinates.iter().map(String::as_str).collect(),
        }
    }

    /// The metric windows.
    pub fn windows(&self) -> &[Window] {
        match self {
            Self::Paper(sc) => &sc.metrics.windows,
            Self::Urdf { file, .. } => &file.metrics.windows,
        }
    }

    /// Every run's name, controller type and whether it is disturbed (the disturbance, and
    /// the perturbation of the paper's models or a URDF robot's payload), in file order.
    fn runs(&self) -> Vec<(&str, &'static str, bool)> {
        match self {
            Self::Paper(sc) => sc
                .runs
                .iter()
                .map(|r| (r.name.as_str(), r.controller.name(), r.disturbance || r.perturbation))
                .collect(),
            Self::Urdf { file, .. } => file
                .runs
                .iter()
                .map(|r| (r.name.as_str(), r.controller.name(), r.disturbance || r.payload))
                .collect(),
        }
    }

    /// Whether run `run` applies the section `section` of the scenario (`disturbance`,
    /// `perturbation`, `payload`, `actuators`, `friction`, `sensors`: the sections a run
    /// switches on by its flag of that name); `None` for every other section.
    fn applies(&self, run: usize, section: &str) -> Option<bool> {
        let flags = match self {
            Self::Paper(sc) => {
                let r = &sc.runs[run];
                [r.disturbance, r.perturbation, false, r.actuators, r.friction, r.sensors]
            }
            Self::Urdf { file, .. } => {
                let r = &file.runs[run];
                [
                    r.disturbance,
                    r.perturbation,
                    r.payload,
                    r.actuators,
                    r.friction,
                    r.sensors,
                ]
            }
        };
        let k = SWITCHED_SECTIONS.iter().position(|s| *s == section)?;
        Some(flags[k])
    }
}

/// The scenario sections a run applies only with its flag of the same name.
const SWITCHED_SECTIONS: [&str; 6] = [
    "disturbance",
    "perturbation",
    "payload",
    "actuators",
    "friction",
    "sensors",
];

/// Refuses a vary key into a section no simulated run applies (`runs`: their indices):
/// every sample would simulate the same runs.
fn check_applied_sections(sweep: &Sweep, file: &str, base: &SweepBase, runs: &[usize]) -> Result<(), SweepError> {
    let names = base.runs();
    for (i, v) in sweep.vary.iter().enumerate() {
        let section = v.key.split(['.', '[']).next().unwrap_or_default();
        let applied: Vec<bool> = runs.iter().filter_map(|&r| base.applies(r, section)).collect();
        if !applied.is_empty() && !applied.contains(&true) {
            let simulated: Vec<&str> = runs.iter().map(|&r| names[r].0).collect();
            return Err(SweepError::Key {
                file: file.to_string(),
                key: format!("vary[{i}].key"),
                message: format!(
                    "{:?} varies [{section}], which none of the simulated runs applies ({section} = true in none of {}): \
                     every sample would be the same; switch it on in a run or vary another key",
                    v.key,
                    simulated.join(", ")
                ),
            });
        }
    }
    Ok(())
}

/// What the rows of a sweep hold, whatever its robot: the sweep, the base scenario, the
/// simulated runs and the success window. Enough to write, read, summarise and merge
/// `samples.csv` without building a sample.
#[derive(Clone, Debug)]
pub struct SweepLayout {
    /// The sweep, its vary keys naming runs by index ([`Self::new`]).
    pub sweep: Sweep,
    /// The sweep file's name in messages.
    pub file: String,
    /// The base scenario.
    pub base: SweepBase,
    /// The base scenario's name in messages.
    pub base_file: String,
    /// Indices of the simulated runs in the base scenario, in its order.
    pub runs: Vec<usize>,
    /// Index of the success window in the base scenario's `[metrics]`.
    pub window: usize,
}

impl SweepLayout {
    /// Checks the sweep's runs and success window against `base`, and writes its vary keys
    /// that name a run by name (`run[apbc-payload].controller.kp`) in the index form
    /// (`run[6].controller.kp`), so that every output is the same whichever form the file
    /// used.
    ///
    /// # Errors
    /// A run or window the base scenario does not have ([`SweepError::Invalid`] naming the
    /// sweep file, the key and the names allowed), a key naming a run that is not there or
    /// not simulated, two keys naming one number ([`SweepError::Key`]).
    pub fn new(mut sweep: Sweep, file: &str, base: SweepBase, base_file: &str) -> Result<Self, SweepError> {
        let names: Vec<&str> = base.runs().iter().map(|r| r.0).collect();
        let paper = match &base {
            SweepBase::Paper(sc) => toml::Value::try_from(sc).ok(),
            SweepBase::Urdf { .. } => None,
        };
        resolve_run_keys(&mut sweep, file, &names, (base_file, paper.as_ref()))?;
        let windows: Vec<&str> = base.windows().iter().map(|w| w.name.as_str()).collect();
        let (window, runs) = window_and_runs(&sweep, file, &windows, &names, base_file)?;
        check_applied_sections(&sweep, file, &base, &runs)?;
        Ok(Self {
            sweep,
            file: file.to_string(),
            base,
            base_file: base_file.to_string(),
            runs,
            window,
        })
    }

    /// Name, controller type and whether disturbed of the run at position `pos` of
    /// [`Self::runs`].
    fn run(&self, pos: usize) -> (&str, &'static str, bool) {
        self.base.runs()[self.runs[pos]]
    }

    /// Name of the run at position `pos` of [`Self::runs`].
    pub fn run_name(&self, pos: usize) -> &str {
        self.run(pos).0
    }

    /// Controller type of the run at position `pos` of [`Self::runs`].
    pub fn run_controller(&self, pos: usize) -> &'static str {
        self.run(pos).1
    }

    /// Whether the run at position `pos` is disturbed: its disturbance is on, or its
    /// perturbation (paper's models) or payload (URDF robot).
    pub fn run_disturbed(&self, pos: usize) -> bool {
        self.run(pos).2
    }

    /// Whether the rows carry the drift of the estimates ([`DRIFT_COLUMNS`]): when a run of
    /// the base scenario has sensors (noise and quantization make the estimates drift).
    /// On a URDF robot `‖α̂‖` is over the adapted parameters ([`crate::study::AdaptedDrift`]).
    pub fn tracks_drift(&self) -> bool {
        match &self.base {
            SweepBase::Paper(sc) => sc.runs.iter().any(|r| r.sensors),
            SweepBase::Urdf { file, .. } => file.runs.iter().any(|r| r.sensors),
        }
    }

    /// The metric columns of a row of `samples.csv`, in the order of
    /// [`crate::SweepRow::metrics`]: per metric window `rms_<window>_<coordinate>` of every
    /// coordinate ([`SweepBase::coordinates`]: `theta_r`, …, or the robot's joints), then
    /// `max_<window>_<coordinate>`; then, with drift ([`Self::tracks_drift`]),
    /// [`DRIFT_COLUMNS`].
    pub fn metric_columns(&self) -> Vec<String> {
        let coordinates = self.base.coordinates();
        let mut cols = Vec::new();
        for w in self.base.windows() {
            for kind in ["rms", "max"] {
                for c in &coordinates {
                    cols.push(format!("{kind}_{}_{c}", w.name));
                }
            }
        }
        if self.tracks_drift() {
            cols.extend(DRIFT_COLUMNS.map(String::from));
        }
        cols
    }

    /// The RMS errors of every coordinate over the success window, from a row's metrics
    /// (in the order of [`Self::metric_columns`]).
    pub fn success_rms<'a>(&self, metrics: &'a [f64]) -> &'a [f64] {
        let n = self.base.coordinates().len();
        &metrics[self.window * 2 * n..(self.window * 2 + 1) * n]
    }

    /// Whether a run succeeded: it completed, and every coordinate's RMS error over the
    /// success window (which the run must have covered) is below the threshold. `windows`
    /// are the run's covered time (s) and RMS errors over each metric window, in order.
    pub fn succeeded<'a>(&self, status: &Status, windows: impl IntoIterator<Item = (f64, &'a [f64])>) -> bool {
        let Some((covered, rms)) = windows.into_iter().nth(self.window) else {
            return false;
        };
        *status == Status::Completed && covered > 0.0 && rms.iter().all(|e| e.is_finite() && *e < self.sweep.threshold)
    }
}

/// A sweep bound to its loaded base scenario, of either robot: ready to build any sample's
/// scenario, and to simulate it ([`SweepPlan::simulate_batch`]).
#[derive(Clone, Debug)]
pub struct SweepPlan {
    /// The sweep, the base scenario as written, the runs and the success window.
    pub layout: SweepLayout,
    /// The base scenario as TOML, where each sample sets its values: a URDF scenario as
    /// [`UrdfScenario::expanded_file`] writes it.
    base_value: toml::Value,
    /// A URDF base's robot, its expanded `[model]` (a sample with the same one shares the
    /// robot) and the directory its URDF path is relative to.
    urdf: Option<(UrdfRobot, UrdfModelSection, PathBuf)>,
}

impl SweepPlan {
    /// Checks `sweep` (the file `file`) against the loaded `base` (the file `base_file`,
    /// a URDF's path relative to `dir`): every vary key is a number of the scenario (a URDF
    /// scenario's as expanded: per-joint values by joint name), the runs and the success
    /// window exist.
    ///
    /// # Errors
    /// A key that is not in the scenario or is not a number ([`SweepError::Key`], with the
    /// keys that are there), as [`SweepLayout::new`].
    pub fn new(
        mut sweep: Sweep,
        file: &str,
        base: SweepScenario,
        base_file: &str,
        dir: &Path,
    ) -> Result<Self, SweepError> {
        let (value, base, urdf) = match base {
            SweepScenario::Paper(sc) => (toml::Value::try_from(&sc), SweepBase::Paper(sc), None),
            SweepScenario::Urdf(sc) => {
                let expanded = sc.expanded_file();
                let coordinates = sc.robot.coordinates().to_vec();
                let base = SweepBase::Urdf {
                    file: sc.file,
                    coordinates,
                };
                (
                    toml::Value::try_from(&expanded),
                    base,
                    Some((sc.robot, expanded.model, dir.to_path_buf())),
                )
            }
        };
        let base_value = value.map_err(|e| SweepError::Key {
            file: file.to_string(),
            key: "scenario".into(),
            message: format!("{base_file}: cannot convert the scenario to TOML: {e}"),
        })?;
        // The keys checked are those in the index form, which the layout writes again.
        let names: Vec<&str> = base.runs().iter().map(|r| r.0).collect();
        let paper = matches!(base, SweepBase::Paper(_)).then_some(&base_value);
        resolve_run_keys(&mut sweep, file, &names, (base_file, paper))?;
        check_vary_keys(&sweep, file, &base_value, base_file)?;
        let layout = SweepLayout::new(sweep, file, base, base_file)?;
        Ok(Self {
            layout,
            base_value,
            urdf,
        })
    }

    /// Total number of samples.
    pub fn total_samples(&self) -> u64 {
        self.layout.sweep.total_samples()
    }

    /// The scenario of sample `k` and its values.
    ///
    /// # Errors
    /// As [`Self::scenario_with`].
    pub fn scenario(&self, k: u64) -> Result<(Vec<f64>, SweepScenario), SweepError> {
        let values = self.layout.sweep.values(k);
        let sc = self.scenario_with(k, &values)?;
        Ok((values, sc))
    }

    /// The base scenario with `values` (one per vary entry) set, read back and validated
    /// as a scenario file; `k` names the sample in messages. A URDF sample shares the
    /// base's robot unless it changes `[model]` (then the URDF is read again).
    ///
    /// # Errors
    /// Values that make the scenario invalid: [`SweepError::Sample`] naming the sample,
    /// the varied key and value, and what the scenario allows there.
    pub fn scenario_with(&self, k: u64, values: &[f64]) -> Result<SweepScenario, SweepError> {
        let (file, vary) = (&self.layout.file, &self.layout.sweep.vary);
        let err = |message: String| SweepError::Sample {
            file: file.clone(),
            sample: k,
            message,
        };
        let mut value = self.base_value.clone();
        for (v, x) in vary.iter().zip(values) {
            let steps = parse_path(&v.key).map_err(err)?;
            let slot = walk(&mut value, &steps).map_err(err)?;
            *slot = number_like(slot, *x);
        }
        let unreadable = |e: toml::de::Error| {
            err(format!(
                "{} makes the scenario invalid: {}",
                describe_values(vary, values),
                e.message().trim()
            ))
        };
        let source = &self.layout.base_file;
        let built = match &self.urdf {
            None => {
                let sc: Scenario = value.try_into().map_err(unreadable)?;
                sc.validate(source).map(|()| SweepScenario::Paper(sc))
            }
            Some((robot, model, dir)) => {
                let sample: UrdfScenarioFile = value.try_into().map_err(unreadable)?;
                if sample.model == *model {
                    UrdfScenario::resolve_with_robot(sample, source, robot.clone())
                } else {
                    UrdfScenario::resolve(sample, source, dir)
                }
                .map(SweepScenario::Urdf)
            }
        };
        // A check of the scenario names the key it refuses: the varied one, if any (or one
        // below it).
        built.map_err(|e| {
            let blamed = |key: &str| match &e {
                ScenarioError::Invalid { key: bad, .. } | ScenarioError::Length { key: bad, .. } => {
                    bad == key || bad.starts_with(&format!("{key}."))
                }
                _ => false,
            };
            let named = vary
                .iter()
                .zip(values)
                .enumerate()
                .find(|(_, (v, _))| blamed(&v.key))
                .map(|(i, (v, x))| format!("`{}` = {x} (vary[{i}])", v.key));
            let inner = match &e {
                ScenarioError::Invalid {
                    key, value, allowed, ..
                } => format!("`{key}` = {value} is not allowed: expected {allowed}"),
                other => other.to_string(),
            };
            err(format!(
                "{} makes the scenario invalid: {inner}",
                named.unwrap_or_else(|| describe_values(vary, values))
            ))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper() -> ((), Scenario) {
        let text = include_str!("../../../../scenarios/paper.toml");
        ((), Scenario::from_toml(text, "paper.toml").unwrap())
    }

    #[test]
    fn set_path_reaches_tables_and_indices() {
        let (_, sc) = paper();
        let mut v = toml::Value::try_from(&sc).unwrap();
        for (path, x) in [
            ("plant.m_p", 1.25),
            ("plant.I_2", 0.5),
            ("disturbance.scale", 1.5),
            ("disturbance.tau_r[0].frequency", 2.5),
            ("initial.q[3]", 0.125),
            ("run[2].controller.kd1[0]", 33.0),
            ("simulation.sample_period", 0.002),
            ("metrics.windows[2].start", 14.0),
        ] {
            set_path(&mut v, path, toml::Value::Float(x)).unwrap();
            assert_eq!(get_path(&v, path).unwrap().as_float(), Some(x), "{path}");
        }
        let back: Scenario = v.try_into().unwrap();
        assert_eq!(back.plant.m_p, 1.25);
        assert_eq!(back.plant.i_2, 0.5);
        assert_eq!(back.disturbance.scale, 1.5);
        assert_eq!(back.disturbance.tau_r[0].frequency, 2.5);
        assert_eq!(back.initial.q[3], 0.125);
        match &back.runs[2].controller {
            crate::AnyController::Apbc(c) => assert_eq!(c.kd1[0], 33.0),
            other => panic!("{other:?}"),
        }
        assert_eq!(back.simulation.sample_period, 0.002);
        assert_eq!(back.metrics.windows[2].start, 14.0);
    }

    #[test]
    fn set_path_refuses_what_does_not_exist() {
        let (_, sc) = paper();
        let mut v = toml::Value::try_from(&sc).unwrap();
        let before = v.clone();
        for (path, needle) in [
            ("plant.m_q", "no key `m_q` in `plant`"),
            ("run[9].name", "index [9] is out of range: `run` has 6 entries"),
            ("plant[0]", "`plant` is a table, not an array"),
            ("plant.m_p.x", "`plant.m_p` is a number, not a table"),
            ("initial.q[5]", "out of range"),
            ("nothing", "no key `nothing`"),
            ("plant..m_p", "empty key"),
            ("initial.q[x]", "bad index"),
        ] {
            let e = set_path(&mut v, path, toml::Value::Float(1.0)).unwrap_err();
            assert!(e.contains(needle), "{path}: {e}");
        }
        assert_eq!(v, before);
    }

    #[test]
    fn paths_parse() {
        assert_eq!(
            parse_path("run[2].controller.kd1[0]").unwrap(),
            vec![
                Step::Key("run".into()),
                Step::Index(2),
                Step::Key("controller".into()),
                Step::Key("kd1".into()),
                Step::Index(0)
            ]
        );
        assert_eq!(
            parse_path("a[1][2]").unwrap(),
            vec![Step::Key("a".into()), Step::Index(1), Step::Index(2)]
        );
        for bad in ["", ".a", "a.", "a..b", "a[", "a[x]", "a[]", "a[1]b", "a b", "[0]"] {
            assert!(parse_path(bad).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn splitmix64_reference_values() {
        // First outputs of SplitMix64 seeded with 1234567 (Vigna's splitmix64.c).
        let mut r = SplitMix64::new(1234567);
        let got: Vec<u64> = (0..3).map(|_| r.next_u64()).collect();
        assert_eq!(got, vec![6457827717110365317, 3203168211198807973, 9817491932198370423]);
    }
}
