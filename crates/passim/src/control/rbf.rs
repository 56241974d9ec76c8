//! Gaussian radial-basis-function (RBF) networks for the part of the dynamics the regressor
//! cannot express (friction, compliant payloads): written once, over slices, for any number
//! of coordinates, and used by the `apbc-rbf` and `rbf` controllers of every robot.
//!
//! Each networked coordinate `i` has its own network on its own input `xᵢ` (a few of
//! `ηᵢ, vᵢ, v_r,i, eᵢ, sᵢ`, [`RbfInput`]):
//!
//! ```text
//! φ_j(x) = exp(−½ ‖(x − c_j) ⊘ b‖²),  j = 1..m,   φ_{m+1} = 1 (bias)
//! τ_nn,i = Ŵᵢᵀ φ(xᵢ),                 Ŵ̇ᵢ = −Γ_W φ(xᵢ) sᵢ
//! ```
//!
//! with the centres `c_j` on a grid (or a Latin hypercube with a seed) over the inputs'
//! range, the widths `b` from the spacing, and the robust modifications of
//! [`NetworkRobust`] (σ, e-mod, dead zone, and a projection keeping `‖Ŵ‖_F ≤ W_max`). The
//! weights are controller state, integrated with the plant. The Lyapunov argument is in
//! `docs/model.md`, section "Neural (RBF) adaptive control".

use serde::{Deserialize, Serialize};

use crate::SplitMix64;

/// Most centres one coordinate's network may have (a bound on the controller state).
pub const MAX_RBF_CENTRES: usize = 4096;

/// One entry of a coordinate's network input `xᵢ`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum RbfInput {
    /// `ηᵢ` (its range: that of `η_d,i` over the horizon).
    Eta,
    /// `vᵢ` (its range: that of `v_d,i`).
    V,
    /// `v_r,i = v_d,i − γᵢ eᵢ` (its range: that of `v_d,i`).
    Vr,
    /// `eᵢ = ηᵢ − η_d,i` (its range: `±error_range`).
    E,
    /// `sᵢ = ėᵢ + γᵢ eᵢ` (its range: `±error_range`).
    S,
}

impl RbfInput {
    fn name(self) -> &'static str {
        match self {
            Self::Eta => "eta",
            Self::V => "v",
            Self::Vr => "vr",
            Self::E => "e",
            Self::S => "s",
        }
    }
}

/// Where the centres are.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum Placement {
    /// `centres` points per input, evenly spaced over its range, every combination
    /// (`centres^d` centres for `d` inputs).
    #[default]
    Grid,
    /// `samples` centres of a Latin hypercube over the inputs' ranges (one centre in each
    /// of `samples` strata of every input), drawn from `seed`.
    LatinHypercube,
}

/// `robust = { kind = …, … }` of a network: how its weight law is kept bounded.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
#[non_exhaustive]
pub enum NetworkRobust {
    /// `Ŵ̇ = −Γ_W (φ sᵀ + σ Ŵ)`.
    Sigma {
        /// Leakage `σ` (≥ 0).
        sigma: f64,
    },
    /// `Ŵ̇ = −Γ_W (φ sᵀ + σ ‖s‖ Ŵ)`.
    EMod {
        /// Leakage factor `σ` (≥ 0).
        sigma: f64,
    },
    /// No adaptation while `‖s‖ ≤ width`.
    DeadZone {
        /// Width on `‖s‖` (> 0, below the divergence bound).
        width: f64,
    },
    /// `‖Ŵ‖_F ≤ W_max`: the rate's outward component removed on the sphere, and the weights
    /// scaled back onto it after every integrator step.
    Projection {
        /// `W_max` (> 0).
        w_max: f64,
    },
}

/// `network = { … }` of an `apbc-rbf` or `rbf` controller.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RbfSpec {
    /// The input of each coordinate's network (default `["eta", "v", "vr"]`: the
    /// coordinate's own `η`, `v` and `v_r`).
    pub inputs: Vec<RbfInput>,
    /// Where the centres are (default `grid`).
    pub placement: Placement,
    /// Grid points per input (`grid`, ≥ 1; default 3).
    pub centres: usize,
    /// Number of centres (`latin-hypercube`, ≥ 1; default 27).
    pub samples: usize,
    /// Seed of the Latin hypercube.
    pub seed: u64,
    /// Widths as a multiple of the centres' spacing (> 0; default 1).
    pub width_factor: f64,
    /// The range of an input from the reference is widened by this fraction of its span at
    /// each end (≥ 0; default 0.1).
    pub margin: f64,
    /// Least span of an input's range (> 0; default 0.2): a constant reference (a wheel's
    /// `v_d`) is widened to it, centred on its value.
    pub min_span: f64,
    /// Half-range of the inputs `e` and `s` (> 0; default 0.1).
    pub error_range: f64,
    /// Adaptation gain `Γ_W` (≥ 0; default 1).
    pub gamma_w: f64,
    /// Robust modification of the weight law (none: the pure integrator `Ŵ̇ = −Γ_W φ sᵀ`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub robust: Option<NetworkRobust>,
    /// The coordinates that get a network, by name (default: every coordinate).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub joints: Option<Vec<String>>,
}

impl Default for RbfSpec {
    fn default() -> Self {
        Self {
            inputs: vec![RbfInput::Eta, RbfInput::V, RbfInput::Vr],
            placement: Placement::Grid,
            centres: 3,
            samples: 27,
            seed: 0,
            width_factor: 1.0,
            margin: 0.1,
            min_span: 0.2,
            error_range: 0.1,
            gamma_w: 1.0,
            robust: None,
            joints: None,
        }
    }
}

/// A network setting outside its allowed range.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RbfError {
    /// One number outside its allowed range.
    #[error("`network.{key}` = {value} is not allowed: expected {allowed}")]
    OutOfRange {
        /// The key under `network`.
        key: String,
        /// The value given.
        value: f64,
        /// The allowed range.
        allowed: String,
    },
    /// A list that must not be empty, or must not repeat an entry.
    #[error("`network.{key}` = {value} is not allowed: expected {allowed}")]
    List {
        /// The key under `network`.
        key: String,
        /// The offending list or entry, as text.
        value: String,
        /// What is allowed.
        allowed: String,
    },
    /// A joint name the robot does not have.
    #[error("`network.joints` names `{name}`, which is not a coordinate of the robot; expected one of: {allowed}")]
    UnknownJoint {
        /// The name given.
        name: String,
        /// The robot's coordinates.
        allowed: String,
    },
}

impl RbfError {
    /// The key under `network`, the value as text and the allowed range, for messages that
    /// name the file and the key's full path.
    pub fn parts(&self) -> (String, String, String) {
        match self {
            Self::OutOfRange { key, value, allowed } => (key.clone(), value.to_string(), allowed.clone()),
            Self::List { key, value, allowed } => (key.clone(), value.clone(), allowed.clone()),
            Self::UnknownJoint { name, allowed } => (
                "joints".into(),
                format!("{name:?}"),
                format!("names of the robot's coordinates: {allowed}"),
            ),
        }
    }
}

impl RbfSpec {
    /// The number of centres of one coordinate's network (without the bias).
    pub fn n_centres(&self) -> usize {
        match self.placement {
            Placement::Grid => self.centres.checked_pow(self.inputs.len() as u32).unwrap_or(usize::MAX),
            Placement::LatinHypercube => self.samples,
        }
    }

    /// Checks the numbers, for a robot whose coordinates are `names`, in runs that stop when
    /// an error or rate exceeds `bound`: a non-empty input list without repeats, at least
    /// one and at most [`MAX_RBF_CENTRES`] centres, positive widths, margins and ranges,
    /// `Γ_W ≥ 0`, the robust term's number in range, known joints.
    pub fn validate(&self, names: &[String], bound: f64) -> Result<(), RbfError> {
        let out = |key: &str, value: f64, allowed: &str| {
            Err(RbfError::OutOfRange {
                key: key.into(),
                value,
                allowed: allowed.into(),
            })
        };
        if self.inputs.is_empty() {
            return Err(RbfError::List {
                key: "inputs".into(),
                value: "[]".into(),
                allowed: "a non-empty list of eta, v, vr, e, s (an empty input has no grid)".into(),
            });
        }
        for (k, a) in self.inputs.iter().enumerate() {
            if self.inputs[..k].contains(a) {
                return Err(RbfError::List {
                    key: "inputs".into(),
                    value: format!("{:?}", a.name()),
                    allowed: "each of eta, v, vr, e, s at most once".into(),
                });
            }
        }
        let (key, count) = match self.placement {
            Placement::Grid => ("centres", self.centres),
            Placement::LatinHypercube => ("samples", self.samples),
        };
        if count == 0 {
            return out(key, 0.0, "at least 1 (an empty grid has no centres)");
        }
        let m = self.n_centres();
        if m > MAX_RBF_CENTRES {
            return out(
                key,
                count as f64,
                &format!(
                    "at most {MAX_RBF_CENTRES} centres per coordinate (here {count}^{} = {m})",
                    self.inputs.len()
                ),
            );
        }
        for (key, v) in [
            ("width_factor", self.width_factor),
            ("min_span", self.min_span),
            ("error_range", self.error_range),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return out(key, v, "a finite number > 0");
            }
        }
        for (key, v) in [("margin", self.margin), ("gamma_w", self.gamma_w)] {
            if !(v.is_finite() && v >= 0.0) {
                return out(key, v, "a finite number >= 0");
            }
        }
        match &self.robust {
            Some(NetworkRobust::Sigma { sigma } | NetworkRobust::EMod { sigma })
                if !(sigma.is_finite() && *sigma >= 0.0) =>
            {
                return out("robust.sigma", *sigma, "a finite number >= 0");
            }
            Some(NetworkRobust::DeadZone { width }) if !(width.is_finite() && *width > 0.0 && *width < bound) => {
                return out(
                    "robust.width",
                    *width,
                    &format!("a number > 0 and below simulation.divergence_bound = {bound}"),
                );
            }
            Some(NetworkRobust::Projection { w_max }) if !(w_max.is_finite() && *w_max > 0.0) => {
                return out("robust.w_max", *w_max, "a finite number > 0 (the bound on ‖Ŵ‖_F)");
            }
            _ => {}
        }
        if let Some(joints) = &self.joints {
            if joints.is_empty() {
                return Err(RbfError::List {
                    key: "joints".into(),
                    value: "[]".into(),
                    allowed: "a non-empty list of coordinate names (leave it out for every coordinate)".into(),
                });
            }
            for (k, j) in joints.iter().enumerate() {
                if !names.contains(j) {
                    return Err(RbfError::UnknownJoint {
                        name: j.clone(),
                        allowed: names.join(", "),
                    });
                }
                if joints[..k].contains(j) {
                    return Err(RbfError::List {
                        key: "joints".into(),
                        value: format!("{j:?}"),
                        allowed: "each coordinate at most once".into(),
                    });
                }
            }
        }
        Ok(())
    }

    /// The indices of the networked coordinates among `names` (every coordinate when
    /// `joints` is not given; unknown names, refused by [`Self::validate`], are skipped).
    pub fn joint_indices(&self, names: &[String]) -> Vec<usize> {
        match &self.joints {
            Some(j) => names
                .iter()
                .enumerate()
                .filter(|(_, n)| j.contains(n))
                .map(|(i, _)| i)
                .collect(),
            None => (0..names.len()).collect(),
        }
    }
}

/// The range of one coordinate's reference: `[min, max]` of `η_d,i` and of `v_d,i`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReferenceRange {
    /// `[min, max]` of `η_d,i`.
    pub eta: [f64; 2],
    /// `[min, max]` of `v_d,i`.
    pub v: [f64; 2],
}

/// The range of every coordinate's reference over `[0, horizon]`, from `samples + 1` evenly
/// spaced instants; `sample(t, eta_d, v_d)` writes the reference at `t` (`n` entries each).
pub fn reference_ranges(
    n: usize,
    horizon: f64,
    samples: usize,
    mut sample: impl FnMut(f64, &mut [f64], &mut [f64]),
) -> Vec<ReferenceRange> {
    let mut r = vec![
        ReferenceRange {
            eta: [f64::INFINITY, f64::NEG_INFINITY],
            v: [f64::INFINITY, f64::NEG_INFINITY],
        };
        n
    ];
    let (mut eta, mut v) = (vec![0.0; n], vec![0.0; n]);
    let samples = samples.max(1);
    for k in 0..=samples {
        let t = horizon * k as f64 / samples as f64;
        sample(t, &mut eta, &mut v);
        for i in 0..n {
            r[i].eta = [r[i].eta[0].min(eta[i]), r[i].eta[1].max(eta[i])];
            r[i].v = [r[i].v[0].min(v[i]), r[i].v[1].max(v[i])];
        }
    }
    r
}

/// A network built for one run: the centres and widths of every networked coordinate,
/// the weight law's gain and robust term. The weights themselves are controller state
/// (`joints().len() · per_joint()` numbers, coordinate after coordinate, the bias weight
/// last).
#[derive(Clone, Debug, PartialEq)]
pub struct RbfNetwork {
    inputs: Vec<RbfInput>,
    joints: Vec<usize>,
    m: usize,
    /// `centres[(k·m + j)·d + a]`: input `a` of centre `j` of networked coordinate `k`.
    centres: Vec<f64>,
    /// `inv_widths[k·d + a]`: `1 / b_a` of networked coordinate `k`.
    inv_widths: Vec<f64>,
    gamma_w: f64,
    robust: Option<NetworkRobust>,
}

/// What a network's inputs are read from at one instant (one entry per coordinate each).
#[derive(Clone, Copy, Debug)]
pub struct NetworkInput<'a> {
    /// `η`.
    pub eta: &'a [f64],
    /// `v`.
    pub v: &'a [f64],
    /// `v_r`.
    pub vr: &'a [f64],
    /// `e`.
    pub e: &'a [f64],
    /// `s`.
    pub s: &'a [f64],
}

impl NetworkInput<'_> {
    #[inline]
    fn get(&self, a: RbfInput, i: usize) -> f64 {
        match a {
            RbfInput::Eta => self.eta[i],
            RbfInput::V => self.v[i],
            RbfInput::Vr => self.vr[i],
            RbfInput::E => self.e[i],
            RbfInput::S => self.s[i],
        }
    }
}

impl RbfNetwork {
    /// The network of `spec` (validated) for a robot with coordinates `names` whose
    /// reference has the ranges `ranges` (one per coordinate, [`reference_ranges`]).
    pub fn new(spec: &RbfSpec, names: &[String], ranges: &[ReferenceRange]) -> Self {
        let joints = spec.joint_indices(names);
        // Each input once (validation refuses repeats; this keeps an unvalidated spec from
        // overrunning the five inputs there are).
        let mut inputs: Vec<RbfInput> = Vec::with_capacity(5);
        for a in &spec.inputs {
            if !inputs.contains(a) {
                inputs.push(*a);
            }
        }
        let spec = &RbfSpec { inputs, ..spec.clone() };
        let d = spec.inputs.len();
        let m = spec.n_centres();
        let mut centres = Vec::with_capacity(joints.len() * m * d);
        let mut inv_widths = Vec::with_capacity(joints.len() * d);
        for (k, &i) in joints.iter().enumerate() {
            // The range of each input of coordinate i, widened.
            let bounds: Vec<[f64; 2]> = spec
                .inputs
                .iter()
                .map(|a| {
                    let r = ranges.get(i).copied().unwrap_or(ReferenceRange {
                        eta: [-1.0, 1.0],
                        v: [-1.0, 1.0],
                    });
                    let [lo, hi] = match a {
                        RbfInput::Eta => r.eta,
                        RbfInput::V | RbfInput::Vr => r.v,
                        RbfInput::E | RbfInput::S => [-spec.error_range, spec.error_range],
                    };
                    let span = hi - lo;
                    let (lo, hi) = (lo - spec.margin * span, hi + spec.margin * span);
                    if hi - lo < spec.min_span {
                        let mid = 0.5 * (lo + hi);
                        [mid - 0.5 * spec.min_span, mid + 0.5 * spec.min_span]
                    } else {
                        [lo, hi]
                    }
                })
                .collect();
            match spec.placement {
                Placement::Grid => {
                    let g = spec.centres;
                    for j in 0..m {
                        let mut rest = j;
                        for b in &bounds {
                            let idx = rest % g;
                            rest /= g;
                            let c = if g == 1 {
                                0.5 * (b[0] + b[1])
                            } else {
                                b[0] + (b[1] - b[0]) * idx as f64 / (g - 1) as f64
                            };
                            centres.push(c);
                        }
                    }
                    for b in &bounds {
                        let spacing = (b[1] - b[0]) / (g.max(2) - 1) as f64;
                        inv_widths.push(1.0 / (spec.width_factor * spacing));
                    }
                }
                Placement::LatinHypercube => {
                    // One permutation of the m strata per input, and a uniform offset in each.
                    let mut rng = SplitMix64::for_stream(spec.seed, k as u64, 0);
                    let perms: Vec<Vec<usize>> = (0..d)
                        .map(|_| {
                            let mut p: Vec<usize> = (0..m).collect();
                            for x in (1..m).rev() {
                                let y = (rng.next_u64() % (x as u64 + 1)) as usize;
                                p.swap(x, y);
                            }
                            p
                        })
                        .collect();
                    // Centre by centre, input by input (the order of the draws).
                    #[allow(clippy::needless_range_loop)]
                    for j in 0..m {
                        for (a, b) in bounds.iter().enumerate() {
                            let u = (perms[a][j] as f64 + rng.next_f64()) / m as f64;
                            centres.push(b[0] + (b[1] - b[0]) * u);
                        }
                    }
                    // The spacing of a grid with as many centres: span / m^(1/d).
                    let per_axis = (m as f64).powf(1.0 / d as f64).max(1.0);
                    for b in &bounds {
                        inv_widths.push(1.0 / (spec.width_factor * (b[1] - b[0]) / per_axis));
                    }
                }
            }
        }
        Self {
            inputs: spec.inputs.clone(),
            joints,
            m,
            centres,
            inv_widths,
            gamma_w: spec.gamma_w,
            robust: spec.robust.clone(),
        }
    }

    /// The networked coordinates.
    pub fn joints(&self) -> &[usize] {
        &self.joints
    }

    /// Weights per networked coordinate: the centres and the bias.
    pub fn per_joint(&self) -> usize {
        self.m + 1
    }

    /// Number of weights (controller states).
    pub fn n_weights(&self) -> usize {
        self.joints.len() * self.per_joint()
    }

    /// `φ_j(x)` of centre `j` of networked coordinate `k` at the input `x` (`d` entries);
    /// `j = m` is the bias (1).
    #[inline]
    pub fn basis(&self, k: usize, j: usize, x: &[f64]) -> f64 {
        if j == self.m {
            return 1.0;
        }
        let d = self.inputs.len();
        let c = &self.centres[(k * self.m + j) * d..(k * self.m + j + 1) * d];
        let w = &self.inv_widths[k * d..(k + 1) * d];
        let mut q = 0.0;
        for a in 0..d {
            let z = (x[a] - c[a]) * w[a];
            q += z * z;
        }
        (-0.5 * q).exp()
    }

    /// The network's torque `τ_nn,i = Ŵᵢᵀ φ(xᵢ)` into `tau` (every coordinate; 0 where
    /// there is no network), and the weight rates `Ŵ̇ = −Γ_W φ sᵀ` with the robust term
    /// into `w_dot` (both of [`Self::n_weights`] entries, `w` the weights).
    pub fn evaluate(&self, u: &NetworkInput<'_>, w: &[f64], w_dot: &mut [f64], tau: &mut [f64]) {
        tau.fill(0.0);
        let per = self.per_joint();
        let mut x = [0.0; 5];
        let d = self.inputs.len();
        for (k, &i) in self.joints.iter().enumerate() {
            for (a, input) in self.inputs.iter().enumerate() {
                x[a] = u.get(*input, i);
            }
            let (wk, wdk) = (&w[k * per..(k + 1) * per], &mut w_dot[k * per..(k + 1) * per]);
            let mut out = 0.0;
            for j in 0..per {
                let phi = self.basis(k, j, &x[..d]);
                out += wk[j] * phi;
                wdk[j] = -self.gamma_w * phi * u.s[i];
            }
            tau[i] = out;
        }
        self.robust_rates(u.s, w, w_dot);
    }

    /// The robust term of the weight law on the pure rates `w_dot` (see [`NetworkRobust`]).
    fn robust_rates(&self, s: &[f64], w: &[f64], w_dot: &mut [f64]) {
        let s_norm = || s.iter().map(|x| x * x).sum::<f64>().sqrt();
        let leak = |sigma: f64, w_dot: &mut [f64]| {
            for (r, x) in w_dot.iter_mut().zip(w) {
                *r -= self.gamma_w * sigma * x;
            }
        };
        match &self.robust {
            None => {}
            Some(NetworkRobust::Sigma { sigma }) => leak(*sigma, w_dot),
            Some(NetworkRobust::EMod { sigma }) => leak(*sigma * s_norm(), w_dot),
            Some(NetworkRobust::DeadZone { width }) if s_norm() <= *width => w_dot.fill(0.0),
            Some(NetworkRobust::DeadZone { .. }) => {}
            Some(NetworkRobust::Projection { w_max }) => {
                let n2 = norm_squared(w);
                let outward: f64 = w.iter().zip(w_dot.iter()).map(|(a, b)| a * b).sum();
                // On the sphere up to rounding (a step's end scaled back onto it by `project`).
                if n2 >= w_max * w_max * (1.0 - 1e-12) && outward > 0.0 {
                    let k = outward / n2;
                    for (r, x) in w_dot.iter_mut().zip(w) {
                        *r -= k * x;
                    }
                }
            }
        }
    }

    /// Back onto the ball `‖Ŵ‖_F ≤ W_max` of a `projection` (other kinds: nothing), after an
    /// integrator step: `Ŵ ← Ŵ · W_max / ‖Ŵ‖_F` where it is beyond.
    pub fn project(&self, w: &mut [f64]) {
        if let Some(NetworkRobust::Projection { w_max }) = &self.robust {
            let n = norm_squared(w).sqrt();
            if n > *w_max {
                let k = w_max / n;
                for x in w.iter_mut() {
                    *x *= k;
                }
            }
        }
    }
}

fn norm_squared(w: &[f64]) -> f64 {
    w.iter().map(|x| x * x).sum()
}

/// `‖Ŵ‖_F` of the weights `w`.
pub fn weight_norm(w: &[f64]) -> f64 {
    norm_squared(w).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    fn names(n: usize) -> Vec<String> {
        (0..n).map(|i| format!("j{i}")).collect()
    }

    fn range(lo: f64, hi: f64) -> ReferenceRange {
        ReferenceRange {
            eta: [lo, hi],
            v: [lo, hi],
        }
    }

    #[test]
    fn grid_centres_and_basis_against_a_hand_computation() {
        // One coordinate, inputs (v, e): v over [0, 2] (margin 0), e over ±1; 3 points each.
        let spec = RbfSpec {
            inputs: vec![RbfInput::V, RbfInput::E],
            centres: 3,
            margin: 0.0,
            error_range: 1.0,
            ..RbfSpec::default()
        };
        let net = RbfNetwork::new(&spec, &names(1), &[range(0.0, 2.0)]);
        assert_eq!(net.per_joint(), 10);
        // Centre 5 = (idx_v 2, idx_e 1) = (2, 0); widths = spacing = (1, 1).
        let x = [1.5, 0.5];
        let hand = (-0.5_f64 * ((1.5 - 2.0_f64).powi(2) + (0.5 - 0.0_f64).powi(2))).exp();
        assert_relative_eq!(net.basis(0, 5, &x), hand, max_relative = 1e-15);
        // Centre 0 = (0, −1): q = 1.5² + 1.5².
        assert_relative_eq!(net.basis(0, 0, &x), (-0.5_f64 * 4.5).exp(), max_relative = 1e-15);
        assert_eq!(net.basis(0, 9, &x), 1.0);
    }

    #[test]
    fn a_constant_reference_is_widened_to_min_span() {
        let spec = RbfSpec {
            inputs: vec![RbfInput::V],
            centres: 2,
            margin: 0.5,
            min_span: 0.4,
            ..RbfSpec::default()
        };
        let net = RbfNetwork::new(&spec, &names(1), &[range(3.0, 3.0)]);
        // Centres at 2.8 and 3.2, width 0.4: φ at a centre is 1.
        assert_relative_eq!(net.basis(0, 0, &[2.8]), 1.0, max_relative = 1e-15);
        assert_relative_eq!(net.basis(0, 1, &[3.2]), 1.0, max_relative = 1e-15);
        assert_relative_eq!(net.basis(0, 1, &[2.8]), (-0.5_f64).exp(), max_relative = 1e-12);
    }

    #[test]
    fn weight_law_sign_and_subset() {
        // Two coordinates, a network on the second only; with s > 0 the weights fall
        // (Ŵ̇ = −Γ_W φ s), and the output is Ŵᵀφ on that coordinate alone.
        let spec = RbfSpec {
            inputs: vec![RbfInput::V],
            centres: 1,
            gamma_w: 2.0,
            joints: Some(vec!["j1".into()]),
            ..RbfSpec::default()
        };
        let n = names(2);
        spec.validate(&n, 10.0).unwrap();
        let net = RbfNetwork::new(&spec, &n, &[range(0.0, 1.0), range(0.0, 1.0)]);
        assert_eq!(net.joints(), &[1]);
        let w = [0.5, 0.25];
        let mut w_dot = [0.0; 2];
        let mut tau = [9.0; 2];
        let z = [0.0, 0.5];
        let s = [0.0, 0.3];
        let u = NetworkInput {
            eta: &z,
            v: &z,
            vr: &z,
            e: &z,
            s: &s,
        };
        net.evaluate(&u, &w, &mut w_dot, &mut tau);
        // The one centre is at the range's middle, 0.5 = v: φ = 1, bias 1.
        assert_eq!(tau, [0.0, 0.75]);
        assert_relative_eq!(w_dot[0], -2.0 * 0.3, max_relative = 1e-15);
        assert_relative_eq!(w_dot[1], -2.0 * 0.3, max_relative = 1e-15);
    }

    #[test]
    fn validation_refuses_what_the_corpus_refuses() {
        let n = names(2);
        let bad = |f: &dyn Fn(&mut RbfSpec)| {
            let mut s = RbfSpec::default();
            f(&mut s);
            s.validate(&n, 10.0).unwrap_err().to_string()
        };
        assert!(bad(&|s| s.centres = 0).contains("empty grid"));
        assert!(bad(&|s| s.inputs.clear()).contains("empty"));
        assert!(bad(&|s| s.width_factor = -1.0).contains("width_factor"));
        assert!(bad(&|s| s.joints = Some(vec!["elbow".into()])).contains("elbow"));
        assert!(bad(&|s| s.robust = Some(NetworkRobust::Projection { w_max: 0.0 })).contains("w_max"));
        assert!(bad(&|s| s.centres = 100).contains("at most"));
    }

    #[test]
    fn latin_hypercube_has_one_centre_per_stratum() {
        let spec = RbfSpec {
            inputs: vec![RbfInput::V, RbfInput::Vr],
            placement: Placement::LatinHypercube,
            samples: 8,
            margin: 0.0,
            seed: 7,
            ..RbfSpec::default()
        };
        let net = RbfNetwork::new(&spec, &names(1), &[range(0.0, 8.0)]);
        for a in 0..2 {
            let mut strata: Vec<usize> = (0..8).map(|j| net.centres[j * 2 + a].floor() as usize).collect();
            strata.sort_unstable();
            assert_eq!(strata, (0..8).collect::<Vec<_>>());
        }
        // The same seed, the same centres.
        assert_eq!(net, RbfNetwork::new(&spec, &names(1), &[range(0.0, 8.0)]));
    }

    proptest! {
        /// The projection keeps ‖Ŵ‖_F ≤ W_max: a rate never points outward on the sphere,
        /// and a step beyond it is scaled back.
        #[test]
        fn projection_keeps_the_norm_bounded(
            w in proptest::collection::vec(-3.0f64..3.0, 4),
            s in proptest::collection::vec(-2.0f64..2.0, 2),
            v in proptest::collection::vec(-1.0f64..1.0, 2),
            w_max in 0.1f64..4.0,
            h in 0.001f64..0.5,
        ) {
            let spec = RbfSpec {
                inputs: vec![RbfInput::V],
                centres: 1,
                gamma_w: 5.0,
                robust: Some(NetworkRobust::Projection { w_max }),
                ..RbfSpec::default()
            };
            let net = RbfNetwork::new(&spec, &names(2), &[range(-1.0, 1.0), range(-1.0, 1.0)]);
            let mut w = w.clone();
            net.project(&mut w);
            prop_assert!(weight_norm(&w) <= w_max * (1.0 + 1e-12));
            let (mut w_dot, mut tau) = ([0.0; 4], [0.0; 2]);
            let z = [0.0; 2];
            let u = NetworkInput { eta: &z, v: &v, vr: &z, e: &z, s: &s };
            net.evaluate(&u, &w, &mut w_dot, &mut tau);
            if weight_norm(&w) >= w_max * (1.0 - 1e-12) {
                let outward: f64 = w.iter().zip(&w_dot).map(|(a, b)| a * b).sum();
                prop_assert!(outward <= 1e-9 * (1.0 + weight_norm(&w_dot)));
            }
            for (x, r) in w.iter_mut().zip(&w_dot) {
                *x += h * r;
            }
            net.project(&mut w);
            prop_assert!(weight_norm(&w) <= w_max * (1.0 + 1e-12));
        }
    }
}
