//! The closed loop: plant, reference, controller, integrated together.
//!
//! State layout (fixed size, so the loop allocates nothing):
//! `[x, y, θr, θl, θ1, θ2, ωr, ωl, ω1, ω2, ∫‖τ‖²dt, z…]` where `z` is the controller's
//! internal state. The heading is not a state: `θ = θ(0) + (r/2D)(θr − θl)`.
//!
//! Plant: `D(q, α(t)) v̇ + F v + N = τ + τ_dist(t)`, `q̇ = S(q) v`.

use nalgebra::SVector;

use crate::control::controller::{ControlInput, Controller, Diagnostics, MAX_CONTROLLER_STATES};
use crate::sim::integrate::{dopri5_with_steps, rk4_step_between, Dopri5Settings, Dopri5Stop};
use crate::sim::time_inputs::{TimeInputs, TimeSample, TooManyHarmonics};
use crate::{
    solve_spd, Alpha, ArmTrig, MobileManipulator, ParameterPerturbation, Reference, TorqueDisturbance, Vector4, Vector5,
};

pub(crate) const EFFORT: usize = 10;
pub(crate) const CTRL: usize = 11;
/// Dimension of the closed-loop state.
pub const STATE_DIM: usize = CTRL + MAX_CONTROLLER_STATES;
/// The closed-loop state vector.
pub type State = SVector<f64, STATE_DIM>;

/// The simulated robot: its model, its true parameters, and what disturbs it.
#[derive(Clone, Debug, PartialEq)]
pub struct Plant {
    /// Model and geometry.
    pub robot: MobileManipulator,
    /// True inertial parameters (before any perturbation).
    pub alpha: Alpha,
    /// External torques, if applied.
    pub disturbance: Option<TorqueDisturbance>,
    /// Time-varying parameters, if applied.
    pub perturbation: Option<ParameterPerturbation>,
    /// Step changes of the parameters (payloads attached), each `α += delta` from its
    /// `start` on, before the perturbation's harmonics are added.
    pub steps: Vec<crate::ParameterStep>,
    /// Torque and rate limits of the actuators, if applied (see [`crate::Actuators`]).
    pub actuators: Option<crate::Actuators>,
    /// Friction in the plant, unknown to the controller, if applied.
    pub friction: Option<crate::Friction>,
    /// What the controller measures, if not the true state (sampled-data control only;
    /// see [`crate::Sensors`]).
    pub sensors: Option<crate::Sensors>,
}

impl Plant {
    /// True `α` at `t`.
    #[inline]
    pub fn alpha_at(&self, t: f64) -> Alpha {
        let alpha = match &self.perturbation {
            Some(p) => p.apply(&self.alpha, t),
            None => self.alpha,
        };
        let mut alpha = alpha;
        add_steps(alpha.as_mut_slice(), &self.steps, t);
        alpha
    }

    /// External torque at `t`.
    #[inline]
    pub fn disturbance_at(&self, t: f64) -> Vector4 {
        match &self.disturbance {
            Some(d) => d.at(t),
            None => Vector4::zeros(),
        }
    }

    /// Times where the disturbance and the perturbation switch on (`NaN` where there is
    /// none); the parameter steps' are their `start`s.
    pub(crate) fn breakpoints(&self) -> [f64; 2] {
        [
            self.disturbance.as_ref().map_or(f64::NAN, |d| d.start),
            self.perturbation.as_ref().map_or(f64::NAN, |p| p.start),
        ]
    }
}

/// The steps of the fixed RK4 grid at which an input switches on: the disturbance's and
/// the perturbation's (`usize::MAX` for none), and each parameter step's. Both loops'
/// (`Simulation`, `DynSimulation`): nothing on the heap.
pub(crate) struct BreakSteps<'p> {
    pub(crate) fixed: [usize; 2],
    steps: &'p [crate::ParameterStep],
    h: f64,
}

impl<'p> BreakSteps<'p> {
    /// On the grid of step `h`: the disturbance's and the perturbation's `starts` (`NaN`
    /// for none) and `steps`'.
    pub(crate) fn new(h: f64, starts: [f64; 2], steps: &'p [crate::ParameterStep]) -> Self {
        Self {
            fixed: starts.map(|b| grid_step(b, h)),
            steps,
            h,
        }
    }

    /// Whether an input switches on at the end of step `k - 1` (time `k h`).
    #[inline]
    pub(crate) fn contains(&self, k: usize) -> bool {
        self.fixed.contains(&k) || self.steps.iter().any(|s| grid_step(s.start, self.h) == k)
    }
}

/// The grid step nearest `t` (`usize::MAX` for no time).
fn grid_step(t: f64, h: f64) -> usize {
    if t.is_finite() {
        (t / h).round() as usize
    } else {
        usize::MAX
    }
}

/// Adds to `alpha` every step of `steps` that has started at `t` (both loops).
#[inline]
pub(crate) fn add_steps(alpha: &mut [f64], steps: &[crate::ParameterStep], t: f64) {
    for s in steps.iter().filter(|s| t >= s.start) {
        for (a, d) in alpha.iter_mut().zip(&s.delta) {
            *a += d;
        }
    }
}

/// Initial state: `q(0)`, wheel angles and reduced rates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InitialState {
    /// `q(0) = [x, y, θ, θ1, θ2]`.
    pub q: [f64; 5],
    /// `[θr(0), θl(0)]`.
    pub wheels: [f64; 2],
    /// `v(0) = [ωr, ωl, ω1, ω2]`.
    pub v: [f64; 4],
}

/// Which integrator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Method {
    /// Classical RK4 with the fixed step of [`SimulationSettings::step`].
    Rk4,
    /// Adaptive Dormand–Prince 5(4) (continuous-time control only).
    Dopri5(Dopri5Settings),
}

/// How a run is integrated and sampled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimulationSettings {
    /// Final time (s).
    pub horizon: f64,
    /// RK4 step (s).
    pub step: f64,
    /// Integrator.
    pub method: Method,
    /// Time between output records (s), a multiple of `step` for RK4.
    pub output_interval: f64,
    /// Zero-order-hold period of the controller (s), a multiple of `step`; `None`
    /// for continuous-time control.
    pub sample_period: Option<f64>,
    /// A run diverges when a rate `ω` or a tracking error `e = η − η_d` exceeds this
    /// magnitude (see [`Bounded`]; angles and positions that grow by design are not bounded).
    pub divergence_bound: f64,
}

/// The names of the coordinates of `η`, as used in messages.
const COORDINATE_NAMES: [&str; 4] = ["θr", "θl", "θ1", "θ2"];
/// The names of the rates `v`, as used in messages.
const RATE_NAMES: [&str; 4] = ["ωr", "ωl", "ω1", "ω2"];

/// A quantity the divergence bound applies to.
///
/// Bounded are the quantities that stay small in a run that works: the four rates
/// `v = [ωr, ωl, ω1, ω2]` and the four tracking errors `e = η − η_d`. Not bounded are
/// the quantities that grow by design: the wheel angles `θr, θl`, the base position
/// `x, y` and heading `θ` along the reference path, and the arm joint angles themselves,
/// whose references may ramp (`rate`); a bounded tracking error keeps them near their
/// reference.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Bounded {
    /// The rate `v[i]` (`i` = 0..4: `ωr, ωl, ω1, ω2`), rad/s.
    Rate(usize),
    /// The tracking error `e[i] = η[i] − η_d[i]` (`i` = 0..4: `θr, θl, θ1, θ2`), rad.
    TrackingError(usize),
}

impl std::fmt::Display for Bounded {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Self::Rate(i) => f.write_str(RATE_NAMES.get(i).copied().unwrap_or("ω?")),
            Self::TrackingError(i) => {
                let c = COORDINATE_NAMES.get(i).copied().unwrap_or("θ?");
                write!(f, "tracking error {c} − {c}_d")
            }
        }
    }
}

/// A number for messages, to 4 significant digits: plain between 1e-3 and 1e4, in
/// exponent form outside (`2.275e9`).
fn compact(v: f64) -> String {
    fn trim(m: &str) -> &str {
        if m.contains('.') {
            m.trim_end_matches('0').trim_end_matches('.')
        } else {
            m
        }
    }
    if v == 0.0 || !v.is_finite() {
        return v.to_string();
    }
    if (1e-3..1e4).contains(&v.abs()) {
        let decimals = (3 - v.abs().log10().floor() as i32).max(0) as usize;
        trim(&format!("{v:.decimals$}")).to_string()
    } else {
        let text = format!("{v:.3e}");
        let (mantissa, exponent) = text.split_once('e').unwrap_or((&text, "0"));
        format!("{}e{exponent}", trim(mantissa))
    }
}

/// Why a run stopped early.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum DivergenceReason {
    /// A state became NaN or infinite.
    NonFinite,
    /// A rate or a tracking error exceeded the divergence bound.
    Bound {
        /// Which quantity.
        quantity: Bounded,
        /// Its value when the bound was crossed.
        value: f64,
        /// The bound.
        bound: f64,
    },
    /// The reduced inertia matrix was singular (not positive definite).
    SingularInertia,
    /// The adaptive integrator could not keep its tolerance.
    StepSizeUnderflow,
}

impl std::fmt::Display for DivergenceReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::NonFinite => write!(f, "a state became non-finite"),
            Self::Bound { quantity, value, bound } => {
                let unit = match quantity {
                    Bounded::Rate(_) => "rad/s",
                    Bounded::TrackingError(_) => "rad",
                };
                write!(
                    f,
                    "{quantity} = {} {unit} exceeded the divergence bound {}",
                    compact(*value),
                    compact(*bound)
                )
            }
            Self::SingularInertia => write!(f, "the reduced inertia matrix D became singular"),
            Self::StepSizeUnderflow => write!(f, "the adaptive step size fell below its minimum"),
        }
    }
}

impl DivergenceReason {
    /// The reason in words with the coordinate a bound names by its name in `coordinates`
    /// (`η` order: a URDF robot's joints), as `passim run` reports it: "rate of arm_3_joint
    /// = 1.2e3 exceeded the divergence bound 1000". Other reasons are their `Display`.
    pub fn describe(&self, coordinates: &[String]) -> String {
        match self {
            Self::Bound { quantity, value, bound } => {
                let name = |i: usize| coordinates.get(i).map_or("?", String::as_str);
                let what = match quantity {
                    Bounded::Rate(i) => format!("rate of {}", name(*i)),
                    Bounded::TrackingError(i) => format!("tracking error of {}", name(*i)),
                };
                format!("{what} = {value:.4e} exceeded the divergence bound {bound}")
            }
            other => other.to_string(),
        }
    }
}

/// How a run ended. A diverged run is an outcome, not an error.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Status {
    /// Reached the horizon.
    Completed,
    /// Stopped at `t`.
    Diverged {
        /// Time of the fault (s).
        t: f64,
        /// What happened.
        reason: DivergenceReason,
    },
}

/// One output sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Record {
    /// Time (s).
    pub t: f64,
    /// `q = [x, y, θ, θ1, θ2]`.
    pub q: Vector5,
    /// `η`.
    pub eta: Vector4,
    /// `η_d`.
    pub eta_d: Vector4,
    /// `v`.
    pub v: Vector4,
    /// `v_d`.
    pub v_d: Vector4,
    /// The torque the plant receives `τ` (without the disturbance): the controller's
    /// command after the actuator limits, where there are any.
    pub tau: Vector4,
    /// The controller's command, when actuators are limited (`None` otherwise: then the
    /// plant receives the command, `tau`).
    pub tau_cmd: Option<Vector4>,
    /// External disturbance torque.
    pub tau_dist: Vector4,
    /// The plant's true `α` at `t`.
    pub alpha: Alpha,
    /// Controller diagnostics (`s`, `α̂`, `τ̂_p`).
    pub diagnostics: Diagnostics,
    /// Lyapunov function, for the passivity-based controllers.
    pub lyapunov: Option<f64>,
    /// `∫₀ᵗ ‖τ‖² dt`.
    pub effort: f64,
}

impl Record {
    /// Whether every number of the record is finite.
    pub fn is_finite(&self) -> bool {
        let d = &self.diagnostics;
        self.t.is_finite()
            && self.effort.is_finite()
            && self.lyapunov.is_none_or(f64::is_finite)
            && [&self.eta, &self.eta_d, &self.v, &self.v_d, &self.tau, &self.tau_dist]
                .iter()
                .all(|v| v.iter().all(|x| x.is_finite()))
            && self.tau_cmd.is_none_or(|v| v.iter().all(|x| x.is_finite()))
            && self.q.iter().all(|x| x.is_finite())
            && self.alpha.iter().all(|x| x.is_finite())
            && d.s.is_none_or(|v| v.iter().all(|x| x.is_finite()))
            && d.alpha_hat.is_none_or(|v| v.iter().all(|x| x.is_finite()))
            && d.tau_hat.is_none_or(|v| v.iter().all(|x| x.is_finite()))
            && d.rbf_weight_norm.is_none_or(f64::is_finite)
            && d.rbf_tau.is_none_or(|v| v.iter().all(|x| x.is_finite()))
    }

    /// Tracking error `e = η − η_d`.
    pub fn error(&self) -> Vector4 {
        self.eta - self.eta_d
    }
}

/// The closed loop at one integrator step point: `t = 0` and the end of every accepted
/// step. Metrics are computed from these, not from the output records, so they do not
/// depend on `output_interval`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepPoint {
    /// Time (s).
    pub t: f64,
    /// Tracking error `e = η − η_d`.
    pub error: Vector4,
    /// `∫₀ᵗ ‖τ‖² dt`.
    pub effort: f64,
}

/// Receives the records of a run, in time order.
pub trait Observer {
    /// Called at every output time.
    fn observe(&mut self, record: &Record);

    /// Called at `t = 0` and at the end of every accepted integrator step, in time order
    /// (a step's point comes after the output records inside that step). Does nothing
    /// unless overridden.
    #[inline]
    fn observe_step(&mut self, _point: &StepPoint) {}

    /// The [`crate::MetricsObserver`] that [`Self::observe_step`] feeds, when feeding it
    /// is all that `observe_step` does. A batched simulation ([`crate::simulate_runs`])
    /// may then update it directly, several runs at once and with the same operations
    /// (so to the same bits), instead of calling `observe_step`. `None` unless
    /// overridden: every step point is then sent to `observe_step`.
    #[inline]
    fn step_metrics(&mut self) -> Option<&mut crate::MetricsObserver> {
        None
    }
}

impl<F: FnMut(&Record)> Observer for F {
    fn observe(&mut self, record: &Record) {
        self(record)
    }
}

/// What a run did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outcome {
    /// How it ended.
    pub status: Status,
    /// Integrator steps taken (accepted, for the adaptive method).
    pub steps: usize,
}

/// What the fixed-step loop derives from the settings (the scalar loop and the batched
/// kernel alike; lanes batched together share it). The switch-on steps of disturbance and
/// perturbation are not part of it: the kernel has them per lane, so that a run with a
/// disturbance and one without (the paper's `*-nominal` and `*-disturbed`) share a batch.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Grid {
    /// The step's bits.
    pub(crate) h: u64,
    pub(crate) n_steps: usize,
    pub(crate) out_every: usize,
    pub(crate) hold_every: Option<usize>,
}

impl Grid {
    /// The grid of `st` (its step, horizon, output interval and sample period).
    pub(crate) fn new(st: &SimulationSettings) -> Self {
        let h = st.step;
        Self {
            h: h.to_bits(),
            n_steps: (st.horizon / h).round() as usize,
            out_every: ((st.output_interval / h).round() as usize).max(1),
            hold_every: st.sample_period.map(|p| ((p / h).round() as usize).max(1)),
        }
    }

    /// The time at which step `k` starts, `k·h`. When 1/h is an integer (h = 1 ms: 1000),
    /// k / (1/h) is the correctly rounded time, so outputs read 0.35, not
    /// 0.35000000000000003.
    pub(crate) fn step_time(&self) -> impl Fn(usize) -> f64 {
        let h = f64::from_bits(self.h);
        let per_second = (1.0 / h).round();
        let integer_rate = per_second >= 1.0 && (per_second * h - 1.0).abs() < 1e-12;
        move |k: usize| {
            if integer_rate {
                k as f64 / per_second
            } else {
                k as f64 * h
            }
        }
    }
}

/// The controller's output held over a sample period.
#[derive(Clone, Copy)]
pub(crate) struct Held {
    /// The torque the plant receives (the command after the actuator stage).
    pub(crate) tau: Vector4,
    /// The controller's command.
    pub(crate) cmd: Vector4,
    pub(crate) z_dot: [f64; MAX_CONTROLLER_STATES],
}

/// A closed-loop simulation of one controller on one plant.
#[derive(Clone, Debug)]
pub struct Simulation<'a, C> {
    /// The plant.
    pub plant: &'a Plant,
    /// The nominal parameters the controller knows.
    pub nominal: Alpha,
    /// The reference.
    pub reference: &'a Reference,
    /// The controller.
    pub controller: &'a C,
    /// The initial state.
    pub initial: InitialState,
    /// Integration and output settings.
    pub settings: SimulationSettings,
}

impl<'a, C: Controller> Simulation<'a, C> {
    /// The initial closed-loop state.
    pub fn initial_state(&self) -> State {
        let mut x = State::zeros();
        let i = &self.initial;
        x[0] = i.q[0];
        x[1] = i.q[1];
        x[2] = i.wheels[0];
        x[3] = i.wheels[1];
        x[4] = i.q[3];
        x[5] = i.q[4];
        for k in 0..4 {
            x[6 + k] = i.v[k];
        }
        let n = self.controller.n_states();
        self.controller
            .initial_state(&self.nominal, &mut x.as_mut_slice()[CTRL..CTRL + n]);
        x
    }

    #[inline]
    pub(crate) fn input<const N: usize>(&self, t: f64, x: &SVector<f64, N>, ts: &TimeSample) -> ControlInput<'_> {
        let robot = &self.plant.robot;
        let theta = robot.heading(
            self.initial.q[2],
            x[2] - self.initial.wheels[0],
            x[3] - self.initial.wheels[1],
        );
        ControlInput {
            t,
            q: Vector5::new(x[0], x[1], theta, x[4], x[5]),
            eta: Vector4::new(x[2], x[3], x[4], x[5]),
            v: Vector4::new(x[6], x[7], x[8], x[9]),
            trig: ArmTrig::new(x[4], x[5]),
            reference: ts.reference,
            robot,
            nominal: &self.nominal,
        }
    }

    #[inline]
    pub(crate) fn control<const N: usize>(&self, input: &ControlInput<'_>, x: &SVector<f64, N>) -> Held {
        let n = self.controller.n_states();
        let mut z_dot = [0.0; MAX_CONTROLLER_STATES];
        let tau = self
            .controller
            .control(input, &x.as_slice()[CTRL..CTRL + n], &mut z_dot[..n]);
        Held { tau, cmd: tau, z_dot }
    }

    /// Actuator stage, continuous-time control: the plant receives the saturated command.
    #[inline]
    fn saturated(&self, mut h: Held) -> Held {
        if let Some(a) = &self.plant.actuators {
            a.saturate(h.cmd.as_slice(), h.tau.as_mut_slice());
        }
        h
    }

    /// Actuator stage, sampled-data control: saturation and rate limit over one sample
    /// from the torque applied over the previous sample (0 before the first).
    #[inline]
    fn actuated(&self, mut h: Held, previous: Option<&Held>, period: f64) -> Held {
        if let Some(a) = &self.plant.actuators {
            let prev = previous.map_or(Vector4::zeros(), |p| p.tau);
            a.sample(h.cmd.as_slice(), prev.as_slice(), period, h.tau.as_mut_slice());
        }
        h
    }

    /// The steps at which the disturbance and the perturbation switch on (`usize::MAX` for
    /// none) on the fixed RK4 grid: the step that ends there takes its last stage at the
    /// left limit.
    pub(crate) fn break_steps(&self) -> BreakSteps<'_> {
        BreakSteps::new(self.settings.step, self.plant.breakpoints(), &self.plant.steps)
    }

    /// The closed-loop right-hand side; `None` where `D` is singular. `N` is the length of
    /// the state: [`STATE_DIM`], or `CTRL` plus the controller's states (the fixed-step
    /// loop's own length, see [`Self::run_rk4`]).
    #[inline]
    fn rhs<const N: usize>(
        &self,
        t: f64,
        x: &SVector<f64, N>,
        held: Option<&Held>,
        ts: &TimeSample,
    ) -> Option<SVector<f64, N>> {
        let u = &self.input(t, x, ts);
        let h = match held {
            Some(h) => *h,
            None => self.saturated(self.control(u, x)),
        };
        let (d, bias) = self.plant.robot.mass_and_bias(&u.trig, &u.v, &ts.alpha);
        let mut force = h.tau + ts.dist - bias;
        // Friction stage: the plant's friction, unknown to the controller.
        if let Some(f) = &self.plant.friction {
            for k in 0..4 {
                force[k] -= f.torque(k, u.v[k]);
            }
        }
        let vdot = solve_spd(&d, &force).ok()?;
        let r = self.plant.robot.geometry.r;
        let speed = 0.5 * r * (u.v[0] + u.v[1]);
        let (s, c) = crate::sin_cos(u.q[2]);
        let mut dx = SVector::<f64, N>::zeros();
        dx[0] = speed * c;
        dx[1] = speed * s;
        for k in 0..4 {
            dx[2 + k] = u.v[k];
            dx[6 + k] = vdot[k];
        }
        dx[EFFORT] = h.tau.norm_squared();
        for k in 0..self.controller.n_states() {
            dx[CTRL + k] = h.z_dot[k];
        }
        Some(dx)
    }

    /// The closed-loop right-hand side at `(t, x)` with continuous-time control, for
    /// benchmarks of a single integrator step.
    #[doc(hidden)]
    pub fn rhs_for_benchmark(&self, inputs: &TimeInputs, t: f64, x: &State) -> Option<State> {
        self.rhs(t, x, None, &inputs.at(t))
    }

    pub(crate) fn record<const N: usize>(
        &self,
        t: f64,
        x: &SVector<f64, N>,
        held: Option<&Held>,
        ts: &TimeSample,
    ) -> Record {
        let u = &self.input(t, x, ts);
        let h = match held {
            Some(h) => *h,
            None => self.saturated(self.control(u, x)),
        };
        let n = self.controller.n_states();
        let z = &x.as_slice()[CTRL..CTRL + n];
        let (dist, alpha) = (ts.dist, ts.alpha);
        Record {
            t,
            q: u.q,
            eta: u.eta,
            eta_d: u.reference.eta,
            v: u.v,
            v_d: u.reference.v,
            tau: h.tau,
            tau_cmd: self.plant.actuators.as_ref().map(|_| h.cmd),
            tau_dist: dist,
            alpha,
            diagnostics: self.controller.diagnostics(u, z),
            lyapunov: self.controller.lyapunov(u, z, &alpha, &dist),
            effort: x[EFFORT],
        }
    }

    #[inline]
    fn step_point<const N: usize>(&self, t: f64, x: &SVector<f64, N>, ts: &TimeSample) -> StepPoint {
        let eta = Vector4::new(x[2], x[3], x[4], x[5]);
        StepPoint {
            t,
            error: eta - ts.reference.eta,
            effort: x[EFFORT],
        }
    }

    /// The closed-loop right-hand side, refusing a non-finite state: a blow-up inside a
    /// step is reported as such, not as the singular `D` it would cause next.
    #[inline]
    fn rhs_checked<const N: usize>(
        &self,
        t: f64,
        x: &SVector<f64, N>,
        held: Option<&Held>,
        ts: &TimeSample,
        nonfinite: &std::cell::Cell<bool>,
    ) -> Option<SVector<f64, N>> {
        if x.iter().any(|v| !v.is_finite()) {
            nonfinite.set(true);
            return None;
        }
        self.rhs(t, x, held, ts)
    }

    /// The first fault of the state `x` at an instant whose reference is `eta_d`: a
    /// non-finite number, or a rate or tracking error beyond the bound (see [`Bounded`]).
    #[inline]
    pub(crate) fn fault<const N: usize>(&self, x: &SVector<f64, N>, eta_d: &Vector4) -> Option<DivergenceReason> {
        if x.iter().any(|v| !v.is_finite()) {
            return Some(DivergenceReason::NonFinite);
        }
        let bound = self.settings.divergence_bound;
        let beyond = |quantity: Bounded, value: f64| {
            (value.abs() > bound).then_some(DivergenceReason::Bound { quantity, value, bound })
        };
        (0..4)
            .find_map(|k| beyond(Bounded::Rate(k), x[6 + k]))
            .or_else(|| (0..4).find_map(|k| beyond(Bounded::TrackingError(k), x[2 + k] - eta_d[k])))
    }

    /// Runs to the horizon (or the first fault), sending every output record to
    /// `observer`. Allocates nothing itself.
    /// A controller the fixed-size loop cannot hold ([`Controller::general`]: the neural
    /// controllers) runs on the general loop, with the same records.
    pub fn run<O: Observer>(&self, observer: &mut O) -> Result<Outcome, TooManyHarmonics> {
        let inputs = TimeInputs::new(self.plant, self.reference)?;
        let geometry = &self.plant.robot.geometry;
        if let Some(c) = self.controller.general(self.reference, geometry, self.settings.horizon) {
            return Ok(self.run_on_general(&c, observer));
        }
        Ok(match self.settings.method {
            Method::Rk4 => self.run_rk4(&inputs, observer),
            Method::Dopri5(s) => self.run_dopri5(&inputs, &s, observer),
        })
    }

    /// The fixed-step loop on a state of `CTRL` plus the controller's states only (as the
    /// batched kernel's `run_batch`): RK4's arithmetic is entry-wise, so the entries in use
    /// have the bits they have on the padded [`State`], and the padding (always 0: no
    /// slope writes it) is not computed at every stage.
    fn run_rk4<O: Observer>(&self, inputs: &TimeInputs, observer: &mut O) -> Outcome {
        match self.controller.n_states() {
            0 => self.run_rk4_n::<CTRL, O>(inputs, observer),
            4 => self.run_rk4_n::<{ CTRL + 4 }, O>(inputs, observer),
            // MAX_CONTROLLER_STATES, and any other number of states, on the full state.
            _ => self.run_rk4_n::<STATE_DIM, O>(inputs, observer),
        }
    }

    /// [`Self::run_rk4`] with a state of length `N`, at least `CTRL` plus the controller's
    /// states.
    fn run_rk4_n<const N: usize, O: Observer>(&self, inputs: &TimeInputs, observer: &mut O) -> Outcome {
        debug_assert!(N >= CTRL + self.controller.n_states() && N <= STATE_DIM);
        let st = &self.settings;
        let h = st.step;
        let grid = Grid::new(st);
        let Grid {
            n_steps,
            out_every,
            hold_every,
            ..
        } = grid;
        let time = grid.step_time();
        let breaks = self.break_steps();
        // The time-dependent inputs at the last instant asked for: RK4's two midpoint
        // stages share an instant, and so do the end of one step and the start of the next.
        let mut cache = (f64::NAN, inputs.at(0.0));
        let mut at = move |t: f64| {
            if t.to_bits() != cache.0.to_bits() {
                cache = (t, inputs.at(t));
            }
            cache.1
        };
        // Past `N`, the full initial state is 0 (no controller state lives there).
        let mut x = self.initial_state().fixed_rows::<N>(0).into_owned();
        let mut held: Option<Held> = None;
        // Sensor stage: its noise stream and delay line, made once per run.
        let mut sensors = self
            .plant
            .sensors
            .as_ref()
            .zip(st.sample_period)
            .map(|(s, p)| crate::SensorState::new(s, 4, p));
        // k = n_steps only samples the final instant; every other k also takes a step.
        for k in 0..=n_steps {
            let t = time(k);
            if let Some(m) = hold_every {
                if k % m == 0 {
                    // The controller sees the measured η, v (its own state z is exact).
                    let mut xm = x;
                    if let Some(s) = sensors.as_mut() {
                        let (eta, v) = xm.as_mut_slice()[2..10].split_at_mut(4);
                        s.measure(&x.as_slice()[2..6], &x.as_slice()[6..10], eta, v);
                    }
                    let command = self.control(&self.input(t, &xm, &at(t)), &x);
                    let period = st.sample_period.unwrap_or(h);
                    held = Some(self.actuated(command, held.as_ref(), period));
                }
            }
            observer.observe_step(&self.step_point(t, &x, &at(t)));
            if k % out_every == 0 {
                let record = self.record(t, &x, held.as_ref(), &at(t));
                if !record.is_finite() {
                    return Outcome {
                        status: Status::Diverged {
                            t,
                            reason: DivergenceReason::NonFinite,
                        },
                        steps: k,
                    };
                }
                observer.observe(&record);
            }
            if k == n_steps {
                break;
            }
            let left_limit = breaks.contains(k + 1);
            let t_next = time(k + 1);
            // The four stages with the plain right-hand side, and one test per step of what
            // `rhs_checked` tests at every stage (a stage state with a non-finite entry):
            // `probe` sums every entry of every stage state, and a sum with an infinite or
            // NaN term is not finite (∞ + finite = ∞, ∞ − ∞ = NaN, NaN stays NaN). A finite
            // probe means that every stage state was finite, so the checked stages would
            // have computed exactly these: the same end state goes to the same `fault`
            // test below. Otherwise (a non-finite stage state, a singular `D`, or, rarely, a
            // sum of finite entries past f64::MAX) the same step is redone below with the
            // checked right-hand side, from the same state with the same held torque and the
            // same inputs: the computation of the loop that checks every stage, so the same
            // report (non-finite at t, singular `D` at t, or the fault of the end state at
            // t_next). The end state alone would not do: a non-finite slope does make the
            // end state non-finite (∞ and NaN pass through the final combination), but a
            // stage state can also overflow from a finite state and a finite slope
            // (|x + k·a| > f64::MAX) while the end state stays finite.
            let probe = std::cell::Cell::new(0.0);
            let mut f = |tt: f64, xx: &SVector<f64, N>| {
                probe.set(probe.get() + xx.sum());
                self.rhs(tt, xx, held.as_ref(), &at(tt))
            };
            let fast = rk4_step_between(&mut f, t, t_next, &x, left_limit).filter(|_| probe.get().is_finite());
            let x_new = match fast {
                Some(x_new) => x_new,
                None => {
                    let nonfinite = std::cell::Cell::new(false);
                    let mut f =
                        |tt: f64, xx: &SVector<f64, N>| self.rhs_checked(tt, xx, held.as_ref(), &at(tt), &nonfinite);
                    let Some(x_new) = rk4_step_between(&mut f, t, t_next, &x, left_limit) else {
                        let reason = if nonfinite.get() {
                            DivergenceReason::NonFinite
                        } else {
                            DivergenceReason::SingularInertia
                        };
                        return Outcome {
                            status: Status::Diverged { t, reason },
                            steps: k,
                        };
                    };
                    x_new
                }
            };
            // The last stage asked for the inputs at t_next (but at a switch-on), so this
            // reads the cache.
            if let Some(reason) = self.fault(&x_new, &at(t_next).reference.eta) {
                return Outcome {
                    status: Status::Diverged { t: t_next, reason },
                    steps: k + 1,
                };
            }
            x = x_new;
            // A projection's box holds the estimate after every step (no-op otherwise).
            let nz = self.controller.n_states();
            self.controller.project(&mut x.as_mut_slice()[CTRL..CTRL + nz]);
        }
        Outcome {
            status: Status::Completed,
            steps: n_steps,
        }
    }

    fn run_dopri5<O: Observer>(&self, inputs: &TimeInputs, settings: &Dopri5Settings, observer: &mut O) -> Outcome {
        let st = &self.settings;
        let singular = std::cell::Cell::new(false);
        let nonfinite = std::cell::Cell::new(false);
        let mut f = |t: f64, x: &State| {
            let dx = self.rhs_checked(t, x, None, &inputs.at(t), &nonfinite);
            if dx.is_none() && !nonfinite.get() {
                singular.set(true);
            }
            dx
        };
        // Both callbacks report faults and forward to `observer`; a cell lets them share it.
        let fault = std::cell::Cell::new(None);
        let observer = std::cell::RefCell::new(observer);
        let mut obs = |t: f64, x: &State| {
            let ts = inputs.at(t);
            if let Some(r) = self.fault(x, &ts.reference.eta) {
                fault.set(Some((t, r)));
                return false;
            }
            let record = self.record(t, x, None, &ts);
            if !record.is_finite() {
                fault.set(Some((t, DivergenceReason::NonFinite)));
                return false;
            }
            observer.borrow_mut().observe(&record);
            true
        };
        let mut on_step = |t: f64, x: &State| {
            let ts = inputs.at(t);
            if let Some(r) = self.fault(x, &ts.reference.eta) {
                fault.set(Some((t, r)));
                return false;
            }
            observer.borrow_mut().observe_step(&self.step_point(t, x, &ts));
            true
        };
        // The switch-on times; a list on the heap only for a run with parameter steps.
        let fixed = self
            .plant
            .breakpoints()
            .map(|b| if b.is_finite() { b } else { f64::INFINITY });
        let with_steps: Vec<f64>;
        let breakpoints: &[f64] = if self.plant.steps.is_empty() {
            &fixed
        } else {
            with_steps = fixed
                .iter()
                .copied()
                .chain(self.plant.steps.iter().map(|s| s.start))
                .collect();
            &with_steps
        };
        let res = dopri5_with_steps(
            &mut f,
            0.0,
            self.initial_state(),
            st.horizon,
            st.output_interval,
            breakpoints,
            settings,
            &mut obs,
            &mut on_step,
        );
        let fault = fault.get();
        match res {
            Ok(stats) => Outcome {
                status: Status::Completed,
                steps: stats.accepted,
            },
            Err((stop, stats)) => {
                let status = match (stop, fault) {
                    (_, Some((t, reason))) => Status::Diverged { t, reason },
                    (Dopri5Stop::Failed { t } | Dopri5Stop::Stopped { t }, None) if singular.get() => {
                        Status::Diverged {
                            t,
                            reason: DivergenceReason::SingularInertia,
                        }
                    }
                    (Dopri5Stop::Failed { t } | Dopri5Stop::Stopped { t } | Dopri5Stop::TooManySteps { t }, None) => {
                        Status::Diverged {
                            t,
                            reason: DivergenceReason::StepSizeUnderflow,
                        }
                    }
                };
                Outcome {
                    status,
                    steps: stats.accepted,
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_rates_and_tracking_errors_are_bounded() {
        let mut sc =
            crate::Scenario::from_toml(include_str!("../../../../scenarios/paper.toml"), "paper.toml").unwrap();
        sc.simulation.divergence_bound = 10.0;
        let plant = sc.plant(&sc.runs[0]);
        let sim = sc.simulation(0, &plant);
        let eta_d = Vector4::new(1e6, -1e6, 0.5, -0.5);
        let mut x = State::zeros();
        // Base far along its path, wheels on their (huge) reference, arm on its reference.
        x[0] = 1e9;
        x[1] = -1e9;
        x[2] = 1e6 + 9.0;
        x[3] = -1e6;
        x[4] = 0.5;
        x[5] = -0.5 - 9.0;
        x[6] = 9.9;
        x[EFFORT] = 1e12;
        assert_eq!(sim.fault(&x, &eta_d), None);
        let mut e = x;
        e[5] = -0.5 - 10.5;
        assert_eq!(
            sim.fault(&e, &eta_d),
            Some(DivergenceReason::Bound {
                quantity: Bounded::TrackingError(3),
                value: -10.5,
                bound: 10.0
            })
        );
        let text = sim.fault(&e, &eta_d).unwrap().to_string();
        assert_eq!(
            text,
            "tracking error θ2 − θ2_d = -10.5 rad exceeded the divergence bound 10"
        );
        let mut w = x;
        w[8] = 12.0;
        assert_eq!(
            sim.fault(&w, &eta_d).unwrap().to_string(),
            "ω1 = 12 rad/s exceeded the divergence bound 10"
        );
        w[8] = f64::NAN;
        assert_eq!(sim.fault(&w, &eta_d), Some(DivergenceReason::NonFinite));
    }

    #[test]
    fn numbers_in_messages_are_short() {
        for (v, text) in [
            (2.2745348892513523e9, "2.275e9"),
            (1e6, "1e6"),
            (-10.5, "-10.5"),
            (12.0, "12"),
            (0.123456, "0.1235"),
            (9999.4, "9999"),
            (1.5e-5, "1.5e-5"),
            (0.0, "0"),
        ] {
            assert_eq!(compact(v), text, "{v}");
        }
    }
}
