//! Starter scenarios (`passim init`): a complete, commented URDF scenario for any
//! differential-drive mobile manipulator, derived from the robot's own limits and inertia.
//!
//! [`starter_scenario`] reads a URDF file and returns the text of a scenario
//! (`docs/scenario.md`, "URDF scenarios") that runs as written: a circle for the base and a
//! smooth harmonic around the middle of every other joint's range, all inside the URDF's
//! position and velocity limits; PID, PBC, APBC and computed-torque gains from the reduced
//! inertia `D` at the initial state; a payload on the arm's last body from a third of the
//! horizon on; an integration step that keeps `h |λ|max` well inside RK4's stability bound;
//! metric windows, figures and a report. Every number is written into the file, with the
//! formula and the inputs it came from as comments. The recipe is documented in
//! `docs/scenario.md`, "Starter scenarios: `passim init`".

use std::fmt::Write as _;
use std::path::{Component, Path, PathBuf};

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::model::spatial::{Inertia, Mat3, Vec3, BODY_PARAM_NAMES, N_BODY_PARAMS};
use crate::model::tree::{JointKind, ROOT_BODY};
use crate::{RobotModel, UrdfError, UrdfOptions, UrdfRobot, RK4_REAL_STABILITY_BOUND};

/// The integration steps a starter scenario chooses from (s), longest first: each divides
/// the output interval of 10 ms.
pub const STARTER_STEPS: [f64; 7] = [1e-3, 5e-4, 2e-4, 1e-4, 5e-5, 2e-5, 1e-5];

/// The output interval of a starter scenario (s).
pub const STARTER_OUTPUT_INTERVAL: f64 = 0.01;

/// Reference samples per period of the slowest joint reference at which the payload's
/// gravity torque and the regressor are evaluated.
const SAMPLES: usize = 48;

/// Frequency factors of the joint references, cycled in coordinate order, so that the
/// joints do not all move in step.
const FREQUENCY_FACTORS: [f64; 3] = [1.0, 0.8, 1.2];

/// The settings of [`starter_scenario`]: the design constants of the recipe. Every one of
/// them is written into the generated file's comments.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StarterOptions {
    /// The wheel joints `[right, left]` (default: found, as `passim dynamics --urdf`).
    pub wheels: Option<[String; 2]>,
    /// The wheel radius (m; default: the wheel centres' height above the root frame).
    pub wheel_radius: Option<f64>,
    /// The study's horizon (s); the payload is attached at a third of it, the windows are
    /// `[T/6, T/3)` and `[2T/3, T]`.
    pub horizon: f64,
    /// The closed-loop bandwidth `ω` (rad/s).
    pub bandwidth: f64,
    /// The damping ratio `ζ` (at least 1: PBC's two real poles).
    pub damping: f64,
    /// PID's integral gain as a fraction of `ω_i` times `kp` (`ki = r ω_i kp`, stable for
    /// `r < 2ζ`).
    pub integral_ratio: f64,
    /// The static error PBC may keep under the payload's gravity torque (rad or m): a
    /// joint's bandwidth is raised until its stiffness holds the payload within it. Also
    /// the report's `small_error`.
    pub payload_error: f64,
    /// The largest bandwidth a joint is given (rad/s).
    pub max_bandwidth: f64,
    /// The payload's mass as a fraction of the mass of the chain from the base to the
    /// arm's last body.
    pub payload_fraction: f64,
    /// The rate (1/s) at which APBC's parameter estimates converge, quasi-statically.
    pub adaptation_rate: f64,
    /// The base's forward speed (m/s), before the wheel velocity limits.
    pub speed: f64,
    /// The time (s) the base takes for one turn of its circle.
    pub circle_period: f64,
    /// The joint references' angular frequency (rad/s) before the velocity limits.
    pub joint_frequency: f64,
    /// A joint reference's amplitude as a fraction of half the joint's range.
    pub range_fraction: f64,
    /// The largest amplitude of a revolute joint's reference (rad).
    pub max_amplitude: f64,
    /// The largest amplitude of a prismatic joint's reference (m).
    pub max_stroke: f64,
    /// The share of a URDF velocity limit the references may use.
    pub velocity_margin: f64,
    /// The share of RK4's stability bound 2.785 that `h |λ|max` may use.
    pub stability_margin: f64,
}

impl Default for StarterOptions {
    fn default() -> Self {
        Self {
            wheels: None,
            wheel_radius: None,
            horizon: 30.0,
            bandwidth: 20.0,
            damping: 1.0,
            integral_ratio: 0.1,
            payload_error: 0.01,
            max_bandwidth: 200.0,
            payload_fraction: 0.1,
            adaptation_rate: 1.0,
            speed: 0.3,
            circle_period: 20.0,
            joint_frequency: 0.5,
            range_fraction: 0.5,
            max_amplitude: 0.5,
            max_stroke: 0.1,
            velocity_margin: 0.5,
            stability_margin: 0.5,
        }
    }
}

/// Why a starter scenario cannot be written.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum StarterError {
    /// The URDF file cannot be read or is not a differential-drive mobile manipulator.
    #[error(transparent)]
    Urdf(#[from] UrdfError),
    /// An option out of its range.
    #[error("{option} = {value} is not allowed: expected {allowed}")]
    Option {
        /// The option.
        option: &'static str,
        /// Its value.
        value: f64,
        /// The allowed range.
        allowed: &'static str,
    },
    /// The robot has no joint besides the wheels: no arm to track or to carry a payload.
    #[error("{file}: the robot has no joint besides the wheels `{right}`, `{left}`: a starter scenario needs an arm")]
    NoArm {
        /// The URDF file.
        file: String,
        /// The right wheel joint.
        right: String,
        /// The left wheel joint.
        left: String,
    },
    /// A joint shows no inertia at the initial state (a massless subtree): no gain can be
    /// derived from it.
    #[error(
        "{file}: joint `{joint}` has no inertia at the initial state (D_ii = {inertia}): give the links it moves \
         a mass and an inertia"
    )]
    NoInertia {
        /// The URDF file.
        file: String,
        /// The joint.
        joint: String,
        /// Its diagonal entry of `D`.
        inertia: f64,
    },
    /// The closed loop is too fast for the shortest step.
    #[error(
        "{file}: the fastest closed-loop eigenvalue, {rate} rad/s, needs a step below {step} s for \
         h |λ| <= {bound}: lower the bandwidth"
    )]
    TooStiff {
        /// The URDF file.
        file: String,
        /// `|λ|max` (rad/s).
        rate: f64,
        /// The shortest step tried (s).
        step: f64,
        /// The bound on `h |λ|`.
        bound: f64,
    },
}

impl StarterOptions {
    /// Checks every option's range.
    ///
    /// # Errors
    /// The first option out of range, with its allowed range.
    pub fn validate(&self) -> Result<(), StarterError> {
        let checks: [(&'static str, f64, bool, &'static str); 16] = [
            (
                "horizon",
                self.horizon,
                (1.0..=1e5).contains(&self.horizon),
                "from 1 to 1e5 s",
            ),
            (
                "bandwidth",
                self.bandwidth,
                pos(self.bandwidth),
                "a finite number > 0 (rad/s)",
            ),
            (
                "damping",
                self.damping,
                self.damping.is_finite() && self.damping >= 1.0,
                "a finite number >= 1",
            ),
            (
                "integral_ratio",
                self.integral_ratio,
                self.integral_ratio.is_finite()
                    && self.integral_ratio >= 0.0
                    && self.integral_ratio < 2.0 * self.damping,
                "a finite number >= 0 and below 2 × damping (PID's stability)",
            ),
            (
                "payload_error",
                self.payload_error,
                pos(self.payload_error),
                "a finite number > 0 (rad or m)",
            ),
            (
                "max_bandwidth",
                self.max_bandwidth,
                pos(self.max_bandwidth) && self.max_bandwidth >= self.bandwidth,
                "a finite number >= bandwidth (rad/s)",
            ),
            (
                "payload_fraction",
                self.payload_fraction,
                pos(self.payload_fraction),
                "a finite number > 0",
            ),
            (
                "adaptation_rate",
                self.adaptation_rate,
                self.adaptation_rate.is_finite() && self.adaptation_rate >= 0.0,
                "a finite number >= 0 (1/s)",
            ),
            (
                "speed",
                self.speed,
                self.speed.is_finite() && self.speed >= 0.0,
                "a finite number >= 0 (m/s)",
            ),
            (
                "circle_period",
                self.circle_period,
                pos(self.circle_period),
                "a finite number > 0 (s)",
            ),
            (
                "joint_frequency",
                self.joint_frequency,
                pos(self.joint_frequency),
                "a finite number > 0 (rad/s)",
            ),
            (
                "range_fraction",
                self.range_fraction,
                self.range_fraction > 0.0 && self.range_fraction < 1.0,
                "a number between 0 and 1",
            ),
            (
                "max_amplitude",
                self.max_amplitude,
                pos(self.max_amplitude),
                "a finite number > 0 (rad)",
            ),
            (
                "max_stroke",
                self.max_stroke,
                pos(self.max_stroke),
                "a finite number > 0 (m)",
            ),
            (
                "velocity_margin",
                self.velocity_margin,
                self.velocity_margin > 0.0 && self.velocity_margin < 1.0,
                "a number between 0 and 1",
            ),
            (
                "stability_margin",
                self.stability_margin,
                self.stability_margin > 0.0 && self.stability_margin < 1.0,
                "a number between 0 and 1",
            ),
        ];
        for (option, value, ok, allowed) in checks {
            if !ok {
                return Err(StarterError::Option { option, value, allowed });
            }
        }
        Ok(())
    }
}

fn pos(x: f64) -> bool {
    x.is_finite() && x > 0.0
}

/// The text of a starter scenario for the robot of `urdf`, to be written into a file in
/// `scenario_dir` (the URDF path in the file is relative to it).
///
/// # Errors
/// The URDF loader's error (unreadable file, wheels not found, …), an option out of range,
/// a robot without an arm or with a massless joint, or a closed loop too fast for the
/// shortest step ([`StarterError`]).
pub fn starter_scenario(urdf: &Path, scenario_dir: &Path, options: &StarterOptions) -> Result<String, StarterError> {
    options.validate()?;
    let robot = crate::urdf::load(
        urdf,
        &UrdfOptions {
            wheels: options.wheels.clone(),
            wheel_radius: options.wheel_radius,
            ..UrdfOptions::default()
        },
    )?;
    let design = Design::new(&robot, options)?;
    let name = urdf
        .file_stem()
        .map_or_else(|| "robot".to_string(), |s| s.to_string_lossy().into_owned());
    let relative = relative_path(urdf, scenario_dir);
    Ok(design.to_toml(&robot, &name, &relative.to_string_lossy(), options))
}

/// `path` relative to the directory `base` (both made absolute against the current
/// directory and cleaned of `.` and `..` first); `path` made absolute where no relative
/// path leads there (another drive).
pub fn relative_path(path: &Path, base: &Path) -> PathBuf {
    let clean = |p: &Path| -> PathBuf {
        let abs = std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
        let mut out = PathBuf::new();
        for c in abs.components() {
            match c {
                Component::CurDir => {}
                Component::ParentDir => {
                    out.pop();
                }
                other => out.push(other),
            }
        }
        out
    };
    let (p, b) = (clean(path), clean(base));
    let (pc, bc): (Vec<Component>, Vec<Component>) = (p.components().collect(), b.components().collect());
    if pc.first() != bc.first() {
        return p;
    }
    let common = pc.iter().zip(&bc).take_while(|(x, y)| x == y).count();
    let mut out = PathBuf::new();
    for _ in common..bc.len() {
        out.push("..");
    }
    for c in &pc[common..] {
        out.push(c);
    }
    out
}

/// One joint's reference `θ_d(t) = c − A cos(ω t)`.
#[derive(Clone, Debug)]
struct JointReference {
    centre: f64,
    amplitude: f64,
    frequency: f64,
    prismatic: bool,
    /// `(lower, upper)` when the joint has position limits.
    range: Option<(f64, f64)>,
    /// The velocity limit when the URDF gives one.
    velocity: Option<f64>,
}

/// The payload: where it sits and what it weighs.
#[derive(Clone, Debug)]
struct PayloadDesign {
    /// The link it is written on.
    link: String,
    /// The point in that link's frame.
    point: [f64; 3],
    /// The body it is on (parameter block).
    block: usize,
    /// How the point was chosen, for the comment.
    place: String,
    mass: f64,
    /// The links of the chain whose mass it is a fraction of, and that mass.
    chain: Vec<String>,
    chain_mass: f64,
    start: f64,
}

/// Every number of the starter scenario.
#[derive(Clone, Debug)]
struct Design {
    file: String,
    names: Vec<String>,
    wheels: [String; 2],
    wheel_radius: f64,
    gravity: f64,
    wheel_limit: Option<f64>,
    speed: f64,
    yaw_rate: f64,
    wheel_rates: [f64; 2],
    joints: Vec<JointReference>,
    eta0: Vec<f64>,
    v0: Vec<f64>,
    d_diag: Vec<f64>,
    payload: PayloadDesign,
    /// Largest |ΔN_i| of the payload along the reference.
    payload_torque: Vec<f64>,
    omega: Vec<f64>,
    capped: Vec<bool>,
    pid: [Vec<f64>; 3],
    gamma: Vec<f64>,
    kd1: Vec<f64>,
    gamma_d: Vec<f64>,
    /// `Γ_α` per parameter name of the payload's body, and the magnitude `P_k` it is scaled to.
    gamma_alpha: Vec<(f64, f64)>,
    ct: [Vec<f64>; 2],
    /// `|λ|max` of each controller's linearised closed loop: PID, PBC, APBC, computed torque.
    rates: [f64; 4],
    step: f64,
}

/// `x` rounded to `digits` significant digits (`floor`: towards zero).
fn sig(x: f64, digits: i32, floor: bool) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let e = digits - 1 - x.abs().log10().floor() as i32;
    let r = |y: f64| if floor { y.trunc() } else { y.round() };
    if e >= 0 {
        let p = 10f64.powi(e);
        r(x * p) / p
    } else {
        let p = 10f64.powi(-e);
        r(x / p) * p
    }
}

fn gain(x: f64) -> f64 {
    sig(x, 4, false)
}

impl Design {
    fn new(robot: &UrdfRobot, o: &StarterOptions) -> Result<Self, StarterError> {
        let file = robot.source.clone();
        let names = robot.coordinates().to_vec();
        let n = names.len();
        let wheels = [names[0].clone(), names[1].clone()];
        if n < 3 {
            return Err(StarterError::NoArm {
                file,
                right: wheels[0].clone(),
                left: wheels[1].clone(),
            });
        }
        let mb = &robot.multibody;
        let body_of = |joint: &str| mb.bodies.iter().position(|b| b.joint == joint).unwrap_or(ROOT_BODY);
        let limits = robot.limits();

        // The base: a circle, slowed where the wheels' velocity limits need it.
        let wheel_limit = limits[..2]
            .iter()
            .map(|l| l.velocity)
            .filter(|v| *v > 0.0)
            .reduce(f64::min);
        let yaw0 = 2.0 * std::f64::consts::PI / o.circle_period;
        let rates0 = robot.wheel_rates(o.speed, yaw0);
        let fastest = rates0[0].abs().max(rates0[1].abs());
        let scale = match wheel_limit {
            Some(lim) if fastest > o.velocity_margin * lim => o.velocity_margin * lim / fastest,
            _ => 1.0,
        };
        let speed = sig(o.speed * scale, 3, true);
        let yaw_rate = if o.speed > 0.0 {
            yaw0 * speed / o.speed
        } else {
            yaw0 * scale
        };
        let wheel_rates = robot.wheel_rates(speed, yaw_rate);

        // The joints: c − A cos(ω t) around the middle of the range.
        let joints: Vec<JointReference> = (2..n)
            .map(|i| {
                let l = &limits[i];
                let prismatic = mb.bodies[body_of(&names[i])].kind == JointKind::Prismatic;
                let cap = if prismatic { o.max_stroke } else { o.max_amplitude };
                let range =
                    (l.lower.is_finite() && l.upper.is_finite() && l.upper > l.lower).then_some((l.lower, l.upper));
                let (centre, amplitude) = match range {
                    Some((lo, hi)) => (0.5 * (lo + hi), (o.range_fraction * 0.5 * (hi - lo)).min(cap)),
                    None => (0.0, cap),
                };
                let amplitude = sig(amplitude, 3, true);
                let velocity = (l.velocity > 0.0).then_some(l.velocity);
                let mut frequency = o.joint_frequency * FREQUENCY_FACTORS[(i - 2) % FREQUENCY_FACTORS.len()];
                if let Some(v) = velocity {
                    frequency = frequency.min(o.velocity_margin * v / amplitude);
                }
                JointReference {
                    centre,
                    amplitude,
                    frequency: sig(frequency, 3, true),
                    prismatic,
                    range,
                    velocity,
                }
            })
            .collect();
        let reference_at = |t: f64| -> (Vec<f64>, Vec<f64>, Vec<f64>) {
            let mut q = vec![0.0; n + 3];
            let mut v = vec![0.0; n];
            let mut a = vec![0.0; n];
            for w in 0..2 {
                q[3 + w] = wheel_rates[w] * t;
                v[w] = wheel_rates[w];
            }
            for (k, j) in joints.iter().enumerate() {
                let (s, c) = (j.frequency * t).sin_cos();
                q[5 + k] = j.centre - j.amplitude * c;
                v[2 + k] = j.amplitude * j.frequency * s;
                a[2 + k] = j.amplitude * j.frequency * j.frequency * c;
            }
            (q, v, a)
        };
        let (q0, v0, _) = reference_at(0.0);
        let eta0 = q0[3..].to_vec();

        // D at the initial state (nominal parameters).
        let mut ws = robot.workspace();
        let d = robot.dynamics(&mut ws, &q0, &v0).d.clone();
        let d_diag: Vec<f64> = (0..n).map(|i| d[(i, i)]).collect();
        let min_inertia = 1e-12 * d_diag.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        if let Some(i) = (0..n).find(|&i| d_diag[i].is_nan() || d_diag[i] <= min_inertia) {
            return Err(StarterError::NoInertia {
                file,
                joint: names[i].clone(),
                inertia: d_diag[i],
            });
        }

        // The payload on the arm's last body: the deepest body, the last of equals.
        let depth = |mut b: usize| {
            let mut k = 0;
            while b > ROOT_BODY {
                b = mb.bodies[b].parent.unwrap_or(ROOT_BODY);
                k += 1;
            }
            k
        };
        let arm: Vec<usize> = (ROOT_BODY + 1..mb.dof())
            .filter(|b| !robot.wheels.bodies.contains(b))
            .collect();
        let last = *arm
            .iter()
            .max_by_key(|&&b| depth(b))
            .expect("an arm joint exists when n >= 3");
        let mut chain = Vec::new();
        let mut b = last;
        while b > ROOT_BODY {
            chain.push(b);
            b = mb.bodies[b].parent.unwrap_or(ROOT_BODY);
        }
        chain.reverse();
        let chain_mass: f64 = chain.iter().map(|&b| mb.bodies[b].inertia.m).sum();
        let carried = if chain_mass > 0.0 {
            chain_mass
        } else {
            mb.bodies[ROOT_BODY].inertia.m
        };
        let block = last - ROOT_BODY;
        let body_link = mb.bodies[last].link.clone();
        // Where: the point of the body farthest from its frame's origin (on its joint's axis)
        // among the origins of the links merged into it (a tool flange) and its centre of mass.
        let mut place = (
            body_link.clone(),
            [0.0; 3],
            Vec3::zeros(),
            "its frame's origin".to_string(),
        );
        for l in robot.links() {
            if let Some((bl, _, origin)) = robot.link_frame(l) {
                if bl == block && l != body_link && origin.norm() > place.2.norm() + 1e-12 {
                    place = (
                        l.to_string(),
                        [0.0; 3],
                        *origin,
                        format!("the origin of `{l}`, merged into it"),
                    );
                }
            }
        }
        let inertia = &mb.bodies[last].inertia;
        if inertia.m > 0.0 {
            let com = inertia.h / inertia.m;
            if com.norm() > place.2.norm() + 1e-12 {
                place = (
                    body_link.clone(),
                    [com.x, com.y, com.z],
                    com,
                    "its centre of mass".to_string(),
                );
            }
        }
        let mass = sig(o.payload_fraction * carried, 2, false);
        let start = centis(o.horizon / 3.0);
        let payload = PayloadDesign {
            link: place.0,
            point: place.1,
            block,
            place: place.3,
            mass,
            chain: chain.iter().map(|&b| mb.bodies[b].link.clone()).collect(),
            chain_mass,
            start,
        };
        let mut delta = vec![0.0; robot.n_params()];
        delta[block * N_BODY_PARAMS..(block + 1) * N_BODY_PARAMS]
            .copy_from_slice(&Inertia::from_com(mass, &place.2, &Mat3::zeros()).to_params());
        let mut loaded = robot.clone();
        let with_payload: Vec<f64> = robot.parameters().iter().zip(&delta).map(|(a, b)| a + b).collect();
        loaded
            .set_parameters(&with_payload)
            .expect("the parameters of the robot plus a point mass are finite");

        // The payload's gravity torque along one period of the slowest joint reference.
        let period = joints
            .iter()
            .map(|j| 2.0 * std::f64::consts::PI / j.frequency)
            .fold(0.0f64, f64::max);
        let times: Vec<f64> = (0..SAMPLES).map(|k| period * k as f64 / SAMPLES as f64).collect();
        let mut loaded_ws = loaded.workspace();
        let mut payload_torque = vec![0.0f64; n];
        for &t in &times {
            let (q, _, _) = reference_at(t);
            let zero = vec![0.0; n];
            let nominal = robot.dynamics(&mut ws, &q, &zero).n.clone();
            let with = &loaded.dynamics(&mut loaded_ws, &q, &zero).n;
            for i in 0..n {
                payload_torque[i] = payload_torque[i].max((with[i] - nominal[i]).abs());
            }
        }

        // Rounding noise of the two evaluations is no torque.
        let noise = 1e-9 * payload_torque.iter().copied().fold(0.0f64, f64::max);
        for t in &mut payload_torque {
            if *t <= noise {
                *t = 0.0;
            }
        }

        // Bandwidths and gains.
        let mut capped = vec![false; n];
        let omega: Vec<f64> = (0..n)
            .map(|i| {
                let needed = (payload_torque[i] / (o.payload_error * d_diag[i])).sqrt();
                let w = o.bandwidth.max(needed);
                capped[i] = w > o.max_bandwidth;
                sig(w.min(o.max_bandwidth), 3, false)
            })
            .collect();
        let z = o.damping;
        let root = (z * z - 1.0).max(0.0).sqrt();
        let map = |f: &dyn Fn(usize) -> f64| (0..n).map(|i| gain(f(i))).collect::<Vec<f64>>();
        let kp = map(&|i| omega[i] * omega[i] * d_diag[i]);
        let pid = [
            kp.clone(),
            map(&|i| o.integral_ratio * omega[i] * kp[i]),
            map(&|i| 2.0 * z * omega[i] * d_diag[i]),
        ];
        let gamma = map(&|i| omega[i] * (z - root));
        let kd1 = map(&|i| omega[i] * (z + root) * d_diag[i]);
        let gamma_d = map(&|i| kd1[i] * kd1[i] / (4.0 * d_diag[i]));
        let ct = [map(&|i| omega[i] * omega[i]), map(&|i| 2.0 * z * omega[i])];

        // Γ_α,k = g P_k², scaled to the magnitude P_k = |α_k| + |δ_k| of each parameter of
        // the payload's body (its nominal value plus the payload's), g such that the best
        // excited one converges at adaptation_rate: max_k max_t Σ_i (P_k Y_ik)² / kd1_i g = λ_a.
        let alpha = robot.parameters();
        let magnitude: Vec<f64> = (0..N_BODY_PARAMS)
            .map(|k| alpha[block * N_BODY_PARAMS + k].abs() + delta[block * N_BODY_PARAMS + k].abs())
            .collect();
        let mut scale = [0.0f64; N_BODY_PARAMS];
        for &t in &times {
            let (q, v, a) = reference_at(t);
            let y = robot.regressor(&mut ws, &q, &v, &v, &a);
            for (k, s) in scale.iter_mut().enumerate() {
                let col = block * N_BODY_PARAMS + k;
                let sum: f64 = (0..n).map(|i| (magnitude[k] * y[(i, col)]).powi(2) / kd1[i]).sum();
                *s = s.max(sum);
            }
        }
        let largest = scale.iter().copied().fold(0.0f64, f64::max);
        let g = if largest > 0.0 {
            o.adaptation_rate / largest
        } else {
            0.0
        };
        let gamma_alpha: Vec<(f64, f64)> = (0..N_BODY_PARAMS)
            .map(|k| (gain(g * magnitude[k] * magnitude[k]), magnitude[k]))
            .collect();

        // The fastest closed-loop eigenvalue, and the step.
        let rates = closed_loop_rates(&d, &pid, &gamma, &kd1, &gamma_d, &ct);
        let fastest = rates.iter().copied().fold(0.0f64, f64::max);
        let bound = o.stability_margin * RK4_REAL_STABILITY_BOUND;
        let step = STARTER_STEPS
            .iter()
            .copied()
            .find(|h| h * fastest <= bound)
            .ok_or(StarterError::TooStiff {
                file: file.clone(),
                rate: fastest,
                step: STARTER_STEPS[STARTER_STEPS.len() - 1],
                bound,
            })?;

        Ok(Self {
            file,
            names,
            wheels,
            wheel_radius: robot.wheels.radius,
            gravity: UrdfOptions::default().gravity,
            wheel_limit,
            speed,
            yaw_rate,
            wheel_rates,
            joints,
            eta0,
            v0,
            d_diag,
            payload,
            payload_torque,
            omega,
            capped,
            pid,
            gamma,
            kd1,
            gamma_d,
            gamma_alpha,
            ct,
            rates,
            step,
        })
    }
}

/// `x` rounded to a multiple of 10 ms, at least 10 ms (a time of the file).
fn centis(x: f64) -> f64 {
    ((x * 100.0).round().max(1.0)) / 100.0
}

/// The largest `|λ|` of each controller's closed loop linearised at the initial state with
/// the exact model (inertia `d`, Coriolis and gravity left out): PID `[e, ė, ∫e]`, PBC
/// `[e, s]`, APBC `[e, s, τ̂_p]` (the adaptation of `α̂` is slower by design and left out),
/// computed torque `[e, ė]`.
fn closed_loop_rates(
    d: &DMatrix<f64>,
    pid: &[Vec<f64>; 3],
    gamma: &[f64],
    kd1: &[f64],
    gamma_d: &[f64],
    ct: &[Vec<f64>; 2],
) -> [f64; 4] {
    let n = d.nrows();
    let dinv = d
        .clone()
        .cholesky()
        .map_or_else(|| DMatrix::zeros(n, n), |c| c.inverse());
    let diag = |v: &[f64]| DMatrix::from_diagonal(&DVector::from_column_slice(v));
    let id = DMatrix::<f64>::identity(n, n);
    // PID: ë = −D⁻¹(kp e + kd ė + ki ∫e).
    let mut a = DMatrix::zeros(3 * n, 3 * n);
    a.view_mut((0, n), (n, n)).copy_from(&id);
    a.view_mut((n, 0), (n, n)).copy_from(&(-&dinv * diag(&pid[0])));
    a.view_mut((n, n), (n, n)).copy_from(&(-&dinv * diag(&pid[2])));
    a.view_mut((n, 2 * n), (n, n)).copy_from(&(-&dinv * diag(&pid[1])));
    a.view_mut((2 * n, 0), (n, n)).copy_from(&id);
    let r_pid = spectral_radius(a);
    // PBC: ė = −γ e + s, ṡ = −D⁻¹ kd1 s.
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    a.view_mut((0, 0), (n, n)).copy_from(&(-diag(gamma)));
    a.view_mut((0, n), (n, n)).copy_from(&id);
    a.view_mut((n, n), (n, n)).copy_from(&(-&dinv * diag(kd1)));
    let r_pbc = spectral_radius(a);
    // APBC: ė = −γ e + s, ṡ = −D⁻¹(kd1 s + τ̂_p), τ̂̇_p = Γ_d s.
    let mut a = DMatrix::zeros(3 * n, 3 * n);
    a.view_mut((0, 0), (n, n)).copy_from(&(-diag(gamma)));
    a.view_mut((0, n), (n, n)).copy_from(&id);
    a.view_mut((n, n), (n, n)).copy_from(&(-&dinv * diag(kd1)));
    a.view_mut((n, 2 * n), (n, n)).copy_from(&(-&dinv));
    a.view_mut((2 * n, n), (n, n)).copy_from(&diag(gamma_d));
    let r_apbc = spectral_radius(a);
    // Computed torque: ë = −kp e − kd ė, joint by joint.
    let r_ct = (0..n)
        .map(|i| {
            let (kp, kd) = (ct[0][i], ct[1][i]);
            let disc = kd * kd - 4.0 * kp;
            if disc >= 0.0 {
                0.5 * (kd + disc.sqrt())
            } else {
                kp.sqrt()
            }
        })
        .fold(0.0f64, f64::max);
    [r_pid, r_pbc, r_apbc, r_ct]
}

/// The largest `|λ|` of `a`: from its real Schur form, or its ∞-norm (a bound) where that
/// does not converge.
fn spectral_radius(a: DMatrix<f64>) -> f64 {
    let norm = a
        .row_iter()
        .map(|r| r.iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    nalgebra::linalg::Schur::try_new(a, 1e-14, 100_000).map_or(norm, |s| {
        s.complex_eigenvalues().iter().map(|l| l.norm()).fold(0.0, f64::max)
    })
}

/// A number as TOML writes it: shortest round trip, always with a `.` or an exponent.
fn num(x: f64) -> String {
    if x == 0.0 {
        return "0.0".into();
    }
    let s = if (1e-3..1e7).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    };
    if s.contains(['.', 'e']) {
        s
    } else {
        format!("{s}.0")
    }
}

/// A number for a comment: 3 significant digits.
fn short(x: f64) -> String {
    let r = sig(x, 3, false);
    if r != 0.0 && !(1e-3..1e6).contains(&r.abs()) {
        format!("{r:e}")
    } else {
        format!("{r}")
    }
}

/// A TOML key: bare where it can be, quoted otherwise.
fn key(s: &str) -> String {
    if !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-') {
        s.to_string()
    } else {
        quoted(s)
    }
}

fn quoted(s: &str) -> String {
    toml::Value::String(s.to_string()).to_string()
}

/// An inline table `{ name = value, … }`.
fn table<'a>(entries: impl IntoIterator<Item = (&'a str, f64)>) -> String {
    let body: Vec<String> = entries
        .into_iter()
        .map(|(k, v)| format!("{} = {}", key(k), num(v)))
        .collect();
    format!("{{ {} }}", body.join(", "))
}

impl Design {
    fn per_joint(&self, v: &[f64]) -> String {
        table(self.names.iter().map(String::as_str).zip(v.iter().copied()))
    }

    fn to_toml(&self, robot: &UrdfRobot, name: &str, urdf: &str, o: &StarterOptions) -> String {
        let mut s = String::new();
        let n = self.names.len();
        let horizon = o.horizon;
        let unit = |i: usize| {
            if i >= 2 && self.joints[i - 2].prismatic {
                "m"
            } else {
                "rad"
            }
        };
        let w = |s: &mut String, line: &str| {
            s.push_str(line);
            s.push('\n');
        };
        let file_name = Path::new(&self.file)
            .file_name()
            .map_or_else(|| self.file.clone(), |f| f.to_string_lossy().into_owned());
        let _ = writeln!(
            s,
            "# Starter scenario for {file_name}, written by `passim init` (docs/scenario.md,"
        );
        w(
            &mut s,
            "# \"Starter scenarios: passim init\"). It runs as written: `passim run THIS.toml --out DIR`.",
        );
        w(
            &mut s,
            "# The base drives a circle, every other joint a smooth harmonic around the middle of its",
        );
        w(
            &mut s,
            "# range, within the URDF's position and velocity limits; PID, PBC, APBC and computed torque",
        );
        let _ = writeln!(
            s,
            "# track it, and PBC and APBC again with a payload on the arm's last body from t = {} s.",
            self.payload.start
        );
        w(
            &mut s,
            "# Every number of the study is in this file, with the formula it came from; change any.",
        );
        w(
            &mut s,
            "# Units: SI, radians (metres and newtons for prismatic joints). Per-joint values are tables",
        );
        w(
            &mut s,
            "# by joint name; the coordinates, in order (as `passim dynamics --urdf` prints them):",
        );
        for chunk in self.names.chunks(4) {
            let _ = writeln!(s, "#   {}", chunk.join(", "));
        }
        w(&mut s, "");
        let _ = writeln!(s, "name = {}", quoted(name));
        let _ = writeln!(
            s,
            "description = {}",
            quoted(&format!(
                "starter scenario for {file_name}: circle with the base, harmonics on {} joints; {} kg payload on {} from t = {} s",
                n - 2,
                self.payload.mass,
                self.payload.link,
                self.payload.start
            ))
        );
        w(&mut s, "");
        w(&mut s, "[model]");
        let _ = writeln!(s, "urdf = {}   # relative to this file", quoted(urdf));
        let _ = writeln!(s, "wheels = [{}, {}]", quoted(&self.wheels[0]), quoted(&self.wheels[1]));
        let _ = writeln!(
            s,
            "wheel_radius = {}{}",
            num(self.wheel_radius),
            if o.wheel_radius.is_some() {
                "   # as given"
            } else {
                "   # the wheel centres' height above the root frame"
            }
        );
        let _ = writeln!(s, "gravity = {}", num(self.gravity));
        w(&mut s, "");

        // Initial state.
        w(
            &mut s,
            "# On the reference at t = 0: every joint at its reference's start, at rest; the wheels at",
        );
        w(
            &mut s,
            "# 0 rad, already turning at the base reference's rates, so that no controller starts with a",
        );
        w(&mut s, "# velocity step.");
        w(&mut s, "[initial]");
        w(&mut s, "base = [0.0, 0.0, 0.0]   # x, y, θ of the root frame");
        let _ = writeln!(
            s,
            "eta = {}",
            table(
                self.names[2..]
                    .iter()
                    .map(String::as_str)
                    .zip(self.eta0[2..].iter().copied())
            )
        );
        let _ = writeln!(
            s,
            "v = {}   # the rest 0",
            table(
                self.names[..2]
                    .iter()
                    .map(String::as_str)
                    .zip(self.v0[..2].iter().copied())
            )
        );
        w(&mut s, "");

        // Base reference.
        let radius = if self.yaw_rate != 0.0 {
            self.speed / self.yaw_rate
        } else {
            f64::INFINITY
        };
        let _ = writeln!(
            s,
            "# Base: heading θ_d(t) = yaw_rate · t at V_d = speed: a circle of radius {} m, one turn every {} s.",
            short(radius),
            short(2.0 * std::f64::consts::PI / self.yaw_rate)
        );
        let limit = match self.wheel_limit {
            Some(l) => format!(
                "at most {} × the URDF's wheel velocity limit {} rad/s",
                o.velocity_margin,
                short(l)
            ),
            None => "the URDF gives the wheels no velocity limit".to_string(),
        };
        let _ = writeln!(
            s,
            "# Wheel rates {} and {} rad/s ({limit}); asked for: {} m/s,",
            short(self.wheel_rates[0]),
            short(self.wheel_rates[1]),
            o.speed,
        );
        let _ = writeln!(
            s,
            "# one turn every {} s, both scaled down together where a wheel would be faster.",
            o.circle_period
        );
        w(&mut s, "[reference.base]");
        let _ = writeln!(s, "speed = {}", num(self.speed));
        let _ = writeln!(s, "yaw_rate = {}", num(self.yaw_rate));
        w(&mut s, "heading0 = 0.0");
        w(&mut s, "");

        // Joint references.
        w(
            &mut s,
            "# Every other joint: θ_d(t) = c − A cos(ω t), from c − A at rest, around the middle c of its",
        );
        let _ = writeln!(
            s,
            "# range [lower, upper]: A = min({} × (upper − lower) / 2, {} rad or {} m), rounded down;",
            o.range_fraction, o.max_amplitude, o.max_stroke
        );
        let _ = writeln!(
            s,
            "# ω = min({} rad/s × ({}, cycled over the joints), {} × velocity limit / A),",
            o.joint_frequency,
            FREQUENCY_FACTORS.map(|f| f.to_string()).join(", "),
            o.velocity_margin
        );
        w(&mut s, "# rounded down, so that");
        let _ = writeln!(
            s,
            "# the peak rate A ω is at most {} × the URDF's <limit velocity>. A joint without position",
            o.velocity_margin
        );
        w(
            &mut s,
            "# limits (continuous) moves around c = 0; one without a velocity limit at the first ω.",
        );
        for (k, j) in self.joints.iter().enumerate() {
            let u = if j.prismatic { "m" } else { "rad" };
            let lim = match j.range {
                Some((lo, hi)) => format!("limits {} .. {} {u}", short(lo), short(hi)),
                None => "no position limits".to_string(),
            };
            let vel = match j.velocity {
                Some(v) => format!("{} {u}/s", short(v)),
                None => "no velocity limit".to_string(),
            };
            let _ = writeln!(
                s,
                "[reference.joints.{}]   # {lim}, {vel}: {} .. {} {u}, peak rate {} {u}/s",
                key(&self.names[k + 2]),
                short(j.centre - j.amplitude),
                short(j.centre + j.amplitude),
                short(j.amplitude * j.frequency)
            );
            let _ = writeln!(s, "offset = {}", num(j.centre));
            let _ = writeln!(
                s,
                "harmonics = [{{ amplitude = {}, frequency = {}, wave = \"cos\" }}]",
                num(-j.amplitude),
                num(j.frequency)
            );
        }
        w(&mut s, "");

        // Payload.
        let p = &self.payload;
        let _ = writeln!(
            s,
            "# The payload: {} × the mass of the chain from the base to the arm's last body (the deepest)",
            o.payload_fraction
        );
        for chunk in p.chain.chunks(4) {
            let _ = writeln!(s, "#   {}", chunk.join(", "));
        }
        let _ = writeln!(
            s,
            "# ({} kg) = {} kg, at {}: the point of `{}` farthest from its",
            short(p.chain_mass),
            p.mass,
            p.place,
            robot.bodies().nth(p.block).unwrap_or("?")
        );
        let _ = writeln!(
            s,
            "# frame's origin among its merged links' origins and its centre of mass; attached at"
        );
        let _ = writeln!(s, "# T/3 = {} s, unknown to the controllers.", p.start);
        w(&mut s, "[[payload]]");
        let _ = writeln!(s, "link = {}", quoted(&p.link));
        let _ = writeln!(s, "mass = {}", num(p.mass));
        let _ = writeln!(
            s,
            "point = [{}, {}, {}]",
            num(p.point[0]),
            num(p.point[1]),
            num(p.point[2])
        );
        let _ = writeln!(s, "start = {}", num(p.start));
        w(&mut s, "");

        // Simulation.
        let names = ["PID", "PBC", "APBC", "computed torque"];
        let (fastest, which) = self
            .rates
            .iter()
            .zip(names)
            .fold((0.0, ""), |(m, wn), (r, nm)| if *r > m { (*r, nm) } else { (m, wn) });
        w(
            &mut s,
            "# The step: the closed loops linearised at the initial state with the exact model (D there,",
        );
        w(
            &mut s,
            "# the gains below; PID [e, ė, ∫e], PBC [e, s], APBC [e, s, τ̂_p], computed torque [e, ė]) have",
        );
        let _ = writeln!(
            s,
            "# |λ|max = {} (PID), {} (PBC), {} (APBC), {} (computed torque) rad/s. h is the longest of",
            short(self.rates[0]),
            short(self.rates[1]),
            short(self.rates[2]),
            short(self.rates[3])
        );
        let _ = writeln!(s, "# {} s", STARTER_STEPS.map(num).join(", "));
        let _ = writeln!(
            s,
            "# with h |λ|max <= {} × 2.785 (RK4's stability bound on the negative real axis):",
            o.stability_margin
        );
        let _ = writeln!(
            s,
            "# h = {} s, h |λ|max = {} ({which}). Continuous-time control (sample_period = 0).",
            num(self.step),
            short(self.step * fastest)
        );
        w(&mut s, "[simulation]");
        let _ = writeln!(s, "horizon = {}", num(horizon));
        let _ = writeln!(s, "step = {}", num(self.step));
        w(&mut s, "integrator = \"rk4\"");
        let _ = writeln!(s, "output_interval = {}", num(STARTER_OUTPUT_INTERVAL));
        w(&mut s, "sample_period = 0.0");
        w(&mut s, "divergence_bound = 1000.0");
        w(&mut s, "");

        // Metrics.
        let (e0, e1, l0) = (centis(horizon / 6.0), p.start, centis(2.0 * horizon / 3.0));
        let early = format!("{e0}-{e1}");
        let late = format!("{l0}-{horizon}");
        w(
            &mut s,
            "# An early window, settled before the payload, and a late one, settled after it.",
        );
        w(&mut s, "[metrics]");
        w(&mut s, "windows = [");
        let _ = writeln!(
            s,
            "  {{ name = {}, start = {}, end = {} }},",
            quoted(&early),
            num(e0),
            num(e1)
        );
        let _ = writeln!(
            s,
            "  {{ name = {}, start = {}, end = {}, closed = true }},",
            quoted(&late),
            num(l0),
            num(horizon)
        );
        w(&mut s, "]");
        w(&mut s, "");

        // Gains.
        w(&mut s, "# ---- gains ----");
        let _ = writeln!(
            s,
            "# From the nominal reduced inertia D at the initial state, the bandwidth ω = {} rad/s and the",
            o.bandwidth
        );
        let _ = writeln!(
            s,
            "# damping ratio ζ = {}, joint by joint (gains rounded to 4 digits):",
            o.damping
        );
        let _ = writeln!(
            s,
            "#   ω_i = min(max(ω, sqrt(ΔN_i / (e_p D_ii))), {}) with e_p = {}: raised where the payload's",
            o.max_bandwidth, o.payload_error
        );
        w(
            &mut s,
            "#         gravity torque ΔN_i (its largest along the reference) would leave PBC a static",
        );
        w(
            &mut s,
            "#         error above e_p (PBC's stiffness is γ kd1 = ω_i² D_ii);",
        );
        let _ = writeln!(
            s,
            "#   PID:  kp = ω_i² D_ii, kd = 2 ζ ω_i D_ii, ki = {} ω_i kp;",
            o.integral_ratio
        );
        w(
            &mut s,
            "#   PBC, APBC: γ = ω_i (ζ − sqrt(ζ² − 1)), kd1 = ω_i (ζ + sqrt(ζ² − 1)) D_ii (the error's poles",
        );
        w(
            &mut s,
            "#         −γ and −kd1 / D_ii are the roots of p² + 2 ζ ω_i p + ω_i²);",
        );
        w(
            &mut s,
            "#   APBC: Γ_d = kd1² / (4 D_ii) (D ṡ = −kd1 s − τ̂_p, τ̂̇_p = Γ_d s critically damped, double",
        );
        w(
            &mut s,
            "#         pole at −kd1 / (2 D_ii)); only the payload's body adapts, its parameter k with",
        );
        w(
            &mut s,
            "#         Γ_α,k = g P_k², scaled to its magnitude P_k = |α_k| + |δ_k| (the URDF's value plus",
        );
        w(
            &mut s,
            "#         the payload's; 0 where both are 0), g = λ_a / max_k max_t Σ_i (P_k Y_ik)² / kd1_i with",
        );
        let _ = writeln!(
            s,
            "#         λ_a = {} 1/s: an error of P_k in the best excited parameter makes s_i ≈ P_k Y_ik / kd1_i,",
            o.adaptation_rate
        );
        w(
            &mut s,
            "#         which α̂̇ = −Γ_α Yᵀ s removes at the rate λ_a (Y along the reference, on it);",
        );
        w(&mut s, "#   computed torque: kp = ω_i², kd = 2 ζ ω_i.");
        let width = self.names.iter().map(String::len).max().unwrap_or(5).max(5);
        let _ = writeln!(
            s,
            "#   {:width$}  {:>10}  {:>10}  {:>8}",
            "joint", "D_ii", "ΔN_i", "ω_i"
        );
        for i in 0..n {
            let _ = writeln!(
                s,
                "#   {:width$}  {:>10}  {:>10}  {:>8}{}",
                self.names[i],
                short(self.d_diag[i]),
                short(self.payload_torque[i]),
                short(self.omega[i]),
                if self.capped[i] { "  (capped)" } else { "" }
            );
        }
        let _ = writeln!(s, "#   (D_ii in kg·m² or kg, ΔN_i in N·m or N; errors in {}.)", {
            if (0..n).any(|i| unit(i) == "m") {
                "rad or m"
            } else {
                "rad"
            }
        });
        let params: Vec<String> = BODY_PARAM_NAMES
            .iter()
            .zip(&self.gamma_alpha)
            .map(|(pn, (_, p))| format!("{pn} {}", short(*p)))
            .collect();
        let _ = writeln!(
            s,
            "#   P_k of `{}`: {}.",
            robot.bodies().nth(p.block).unwrap_or("?"),
            params.join(", ")
        );
        w(&mut s, "");
        let adapted = robot.bodies().nth(p.block).unwrap_or("?").to_string();
        let pid = format!(
            "{{ type = \"pid\", kp = {}, ki = {}, kd = {} }}",
            self.per_joint(&self.pid[0]),
            self.per_joint(&self.pid[1]),
            self.per_joint(&self.pid[2])
        );
        let pbc = format!(
            "{{ type = \"pbc\", gamma = {}, kd1 = {} }}",
            self.per_joint(&self.gamma),
            self.per_joint(&self.kd1)
        );
        let apbc = format!(
            "{{ type = \"apbc\", gamma = {}, kd1 = {}, gamma_d = {}, adapt_bodies = [{}], gamma_alpha = {} }}",
            self.per_joint(&self.gamma),
            self.per_joint(&self.kd1),
            self.per_joint(&self.gamma_d),
            quoted(&adapted),
            table(
                BODY_PARAM_NAMES
                    .iter()
                    .copied()
                    .zip(self.gamma_alpha.iter().map(|g| g.0))
            )
        );
        let ct = format!(
            "{{ type = \"computed-torque\", kp = {}, kd = {} }}",
            self.per_joint(&self.ct[0]),
            self.per_joint(&self.ct[1])
        );
        for (run, payload, controller) in [
            ("pid-nominal", false, &pid),
            ("pbc-nominal", false, &pbc),
            ("apbc-nominal", false, &apbc),
            ("computed-torque-nominal", false, &ct),
            ("pbc-payload", true, &pbc),
            ("apbc-payload", true, &apbc),
        ] {
            w(&mut s, "[[run]]");
            let _ = writeln!(s, "name = {}", quoted(run));
            if payload {
                w(&mut s, "payload = true");
            }
            let _ = writeln!(s, "controller = {controller}");
            w(&mut s, "");
        }

        // Figures and report.
        w(&mut s, "# ---- figures (one panel per joint) and report.md ----");
        let figures: [(&str, &str, &[&str], String); 4] = [
            (
                "errors-nominal.png",
                "errors",
                &["pid-nominal", "pbc-nominal", "apbc-nominal", "computed-torque-nominal"],
                "tracking errors, no payload".to_string(),
            ),
            (
                "errors-payload.png",
                "errors",
                &["pbc-payload", "apbc-payload"],
                format!("tracking errors, {} kg payload from t = {} s", p.mass, p.start),
            ),
            (
                "torques-payload.png",
                "torques",
                &["pbc-payload", "apbc-payload"],
                format!("torques, {} kg payload from t = {} s", p.mass, p.start),
            ),
            (
                "tracking-payload.png",
                "tracking",
                &["pbc-payload", "apbc-payload"],
                "joints against their references, with the payload".to_string(),
            ),
        ];
        for (file, kind, runs, title) in figures {
            w(&mut s, "[[figure]]");
            let _ = writeln!(s, "file = {}", quoted(file));
            let _ = writeln!(s, "kind = {}", quoted(kind));
            let runs: Vec<String> = runs.iter().map(|r| quoted(r)).collect();
            let _ = writeln!(s, "runs = [{}]", runs.join(", "));
            let _ = writeln!(s, "title = {}", quoted(&format!("{name}: {title}")));
            w(&mut s, "");
        }
        w(&mut s, "[report]");
        w(&mut s, "apbc_nominal = \"apbc-nominal\"");
        w(&mut s, "apbc_payload = \"apbc-payload\"");
        let _ = writeln!(s, "before_window = {}", quoted(&early));
        let _ = writeln!(s, "after_window = {}", quoted(&late));
        let _ = writeln!(
            s,
            "small_error = {}   # e_p: rad (m for prismatic joints), the largest RMS over the joints",
            num(o.payload_error)
        );
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_paths_climb_out_of_the_scenario_directory() {
        let p = relative_path(Path::new("/a/b/robots/r.urdf"), Path::new("/a/b/scenarios"));
        assert_eq!(p, Path::new("../robots/r.urdf"));
        let p = relative_path(Path::new("/a/b/r.urdf"), Path::new("/a/b/./c/../"));
        assert_eq!(p, Path::new("r.urdf"));
        let p = relative_path(Path::new("/x/r.urdf"), Path::new("/a/b"));
        assert_eq!(p, Path::new("../../x/r.urdf"));
    }

    #[test]
    fn numbers_are_rounded_and_written_as_toml_floats() {
        assert_eq!(sig(7300.4, 2, false), 7300.0);
        assert_eq!(sig(0.0016049, 3, false), 0.0016);
        assert_eq!(sig(0.2999, 3, true), 0.299);
        assert_eq!(num(20.0), "20.0");
        assert_eq!(num(1.6e-5), "1.6e-5");
        assert_eq!(num(-0.5), "-0.5");
        for x in [20.0, 1.6e-5, 0.3141592653589793, 1.0e9, -2.5e-12] {
            let t: toml::Table = toml::from_str(&format!("x = {}", num(x))).unwrap();
            assert_eq!(t["x"].as_float(), Some(x), "{x}");
        }
        assert_eq!(key("arm_1_joint"), "arm_1_joint");
        assert_eq!(key("base_link-base"), "base_link-base");
        assert_eq!(key("a.b"), "\"a.b\"");
    }

    /// `h |λ| <= 0.5 × 2.785` is inside RK4's stability region in the whole left half-plane,
    /// not only on the real axis: `|R(z)| <= 1` with `R(z) = 1 + z + z²/2 + z³/6 + z⁴/24`.
    #[test]
    fn the_step_bound_is_inside_rk4s_region_at_every_angle() {
        let r = StarterOptions::default().stability_margin * RK4_REAL_STABILITY_BOUND;
        for k in 0..=180 {
            let phi = std::f64::consts::FRAC_PI_2 + std::f64::consts::PI * f64::from(k) / 180.0;
            let z = nalgebra::Complex::from_polar(r, phi);
            let one = nalgebra::Complex::new(1.0, 0.0);
            let amp = (one + z + z * z / 2.0 + z * z * z / 6.0 + z * z * z * z / 24.0).norm();
            assert!(amp <= 1.0, "|R({z})| = {amp} at angle {phi}");
        }
    }

    #[test]
    fn options_out_of_range_are_named() {
        for (o, name) in [
            (
                StarterOptions {
                    horizon: 0.5,
                    ..StarterOptions::default()
                },
                "horizon",
            ),
            (
                StarterOptions {
                    damping: 0.7,
                    ..StarterOptions::default()
                },
                "damping",
            ),
            (
                StarterOptions {
                    bandwidth: f64::NAN,
                    ..StarterOptions::default()
                },
                "bandwidth",
            ),
            (
                StarterOptions {
                    max_bandwidth: 10.0,
                    ..StarterOptions::default()
                },
                "max_bandwidth",
            ),
        ] {
            match o.validate() {
                Err(StarterError::Option { option, .. }) => assert_eq!(option, name),
                other => panic!("{name}: {other:?}"),
            }
        }
        StarterOptions::default().validate().unwrap();
    }

    #[test]
    fn the_text_loads_as_a_urdf_scenario_and_holds_the_limits() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let dir = root.join("scenarios");
        for robot in [
            "robots/paper-rigid.urdf",
            "robots/tiago/tiago.urdf",
            "robots/paper-base-ur5.urdf",
        ] {
            let text = starter_scenario(&root.join(robot), &dir, &StarterOptions::default()).unwrap();
            let sc = crate::UrdfScenario::from_toml(&text, robot, &dir).unwrap_or_else(|e| panic!("{e}\n{text}"));
            assert_eq!(sc.file.model.urdf, format!("../{robot}"));
            assert_eq!(sc.file.runs.len(), 6);
            assert!(sc.warnings.is_empty(), "{:?}", sc.warnings);
            let wheel_rates = sc
                .robot
                .wheel_rates(sc.reference.base.speed, sc.reference.base.yaw_rate);
            for (i, l) in sc.robot.limits().iter().enumerate() {
                let rate = if i < 2 {
                    assert!(approx::relative_eq!(
                        sc.initial.v[i],
                        wheel_rates[i],
                        max_relative = 1e-12
                    ));
                    wheel_rates[i].abs()
                } else {
                    let h = &sc.reference.joints[i - 2].harmonics[0];
                    let c = sc.reference.joints[i - 2].offset;
                    assert!(
                        c - h.amplitude.abs() >= l.lower && c + h.amplitude.abs() <= l.upper,
                        "{robot} {i}"
                    );
                    (h.amplitude * h.frequency).abs()
                };
                if l.velocity > 0.0 {
                    assert!(
                        rate <= 0.5 * l.velocity * (1.0 + 1e-12),
                        "{robot} {i}: {rate} against {}",
                        l.velocity
                    );
                }
            }
        }
    }
}
