//! The closed loop of `L` runs at once: [`Simulation::run`]'s fixed-step RK4 loop with
//! every lane-independent quantity per lane.
//!
//! The hot path (right-hand side, RK4 stages, the divergence test) is lane-wise. What is
//! rare or per run is scalar and exactly the scalar loop's code: the output records
//! (built by [`Simulation::record`] from the lane's state and its lane of the lane-wise
//! time inputs), the metrics' step points (sent to each lane's own observer), and the
//! reason of a fault (found by [`Simulation::fault`] once the lane-wise test has flagged
//! a lane). A lane that diverges is reported as the scalar loop reports it and then
//! masked: its state is reset to its initial value so that it stays finite, and nothing
//! of it is observed.

use crate::control::controller::MAX_CONTROLLER_STATES;
use crate::sim::lanes::control::{LaneLaw, LaneModel};
use crate::sim::lanes::lane::{LaneGeometry, Lanes};
use crate::sim::lanes::time_inputs::LaneTimeInputs;
pub(crate) use crate::sim::simulate::Grid;
use crate::sim::simulate::{State, STATE_DIM};
use crate::{AnyController, Controller, Method, Simulation, TimeInputs};

/// The state of `L` runs.
pub(crate) type LaneState<const L: usize> = [Lanes<L>; STATE_DIM];

impl Grid {
    /// The grid of `sim`; `None` unless it is integrated by RK4.
    pub(crate) fn of(sim: &Simulation<'_, AnyController>) -> Option<Self> {
        (sim.settings.method == Method::Rk4).then(|| Self::new(&sim.settings))
    }
}

/// The controller's output per lane, held over a sample period.
#[derive(Clone, Copy)]
pub(crate) struct LaneHeld<const L: usize> {
    pub(crate) tau: [Lanes<L>; 4],
    pub(crate) z_dot: [Lanes<L>; MAX_CONTROLLER_STATES],
}

/// Per-lane failure of a right-hand side evaluation.
pub(crate) const OK: u8 = 0;
pub(crate) const NON_FINITE: u8 = 1;
pub(crate) const SINGULAR: u8 = 2;

/// `L` closed loops sharing a [`Grid`], one controller kind and one model kind.
pub(crate) struct Batch<'s, 'a, const L: usize> {
    pub(crate) sims: [&'s Simulation<'a, AnyController>; L],
    pub(crate) model: LaneModel<L>,
    pub(crate) law: LaneLaw<L>,
    pub(crate) n_ctrl: usize,
    pub(crate) nominal: [Lanes<L>; crate::N_ALPHA],
    pub(crate) theta0: Lanes<L>,
    pub(crate) wheels0: [Lanes<L>; 2],
    pub(crate) heading_gain: Lanes<L>,
    pub(crate) half_r: Lanes<L>,
    pub(crate) bound: Lanes<L>,
    pub(crate) inputs: LaneTimeInputs<L>,
    /// Per lane, the switch-on steps (`Simulation::break_steps`).
    pub(crate) breaks: [[usize; 2]; L],
}

fn by_lane<const L: usize>(f: impl Fn(usize) -> f64) -> Lanes<L> {
    Lanes(std::array::from_fn(f))
}

impl<'s, 'a, const L: usize> Batch<'s, 'a, L> {
    pub(crate) fn new(sims: [&'s Simulation<'a, AnyController>; L]) -> Option<Self> {
        let kind = sims[0].plant.robot.kind;
        if sims.iter().any(|s| s.plant.robot.kind != kind) {
            return None;
        }
        // The kernel has no parameter steps (payloads): such runs take the scalar loop.
        if sims.iter().any(|s| !s.plant.steps.is_empty()) {
            return None;
        }
        let law = LaneLaw::new(sims.map(|s| s.controller))?;
        let scalar_inputs = sims
            .iter()
            .map(|s| TimeInputs::new(s.plant, s.reference).ok())
            .collect::<Option<Vec<_>>>()?;
        let geometry = sims.map(|s| s.plant.robot.geometry);
        let n_ctrl = law.n_states();
        if sims.iter().any(|s| s.controller.n_states() != n_ctrl) {
            return None;
        }
        Some(Self {
            model: LaneModel {
                kind,
                geometry: LaneGeometry::new(geometry),
            },
            law,
            n_ctrl,
            nominal: std::array::from_fn(|k| by_lane(|i| sims[i].nominal[k])),
            theta0: by_lane(|i| sims[i].initial.q[2]),
            wheels0: [
                by_lane(|i| sims[i].initial.wheels[0]),
                by_lane(|i| sims[i].initial.wheels[1]),
            ],
            // As `MobileManipulator::heading`: r / (2D), then times the wheel difference.
            heading_gain: by_lane(|i| geometry[i].r / (2.0 * geometry[i].d)),
            half_r: by_lane(|i| 0.5 * geometry[i].r),
            bound: by_lane(|i| sims[i].settings.divergence_bound),
            inputs: LaneTimeInputs::new(&scalar_inputs),
            // Without steps: the disturbance's and the perturbation's.
            breaks: sims.map(|s| s.break_steps().fixed),
            sims,
        })
    }

    pub(crate) fn initial_state(&self) -> LaneState<L> {
        let states = self.sims.map(|s| s.initial_state());
        std::array::from_fn(|j| by_lane(|i| states[i][j]))
    }

    pub(crate) fn lane_state(x: &LaneState<L>, i: usize) -> State {
        State::from_fn(|j, _| x[j].lane(i))
    }
}

/// Emits module `step`: the right-hand side, the RK4 loop and the batch entry point, for
/// the instruction set's `super::L` lanes, with the attributes given (its
/// `target_feature`).
macro_rules! kernel_lanes {
    ($(#[$isa:meta])*) => {
        /// The closed loop of `L` runs.
        pub(crate) mod step {
            use super::{inputs, law, solve, L};
            use crate::sim::lanes::kernel::{Batch, Grid, LaneHeld, LaneState, NON_FINITE, OK, SINGULAR};
            use crate::sim::lanes::lane::{non_finite_probe, sin_cos, LaneTrig, Lanes};
            use crate::sim::lanes::metrics::LaneMetrics;
            use crate::sim::lanes::time_inputs::LaneSample;
            use crate::sim::simulate::{Held, CTRL, EFFORT, STATE_DIM};
            use crate::{
                AnyController, DivergenceReason, Observer, Outcome, Simulation, Status, StepPoint, Vector4,
                MAX_CONTROLLER_STATES,
            };

            /// `heading, trig, η, v` of the state, as `Simulation::input`.
            $(#[$isa])*
            #[inline]
            fn input(b: &Batch<'_, '_, L>, x: &LaneState<L>) -> (Lanes<L>, LaneTrig<L>, [Lanes<L>; 4], [Lanes<L>; 4]) {
                let theta = b.theta0 + b.heading_gain * ((x[2] - b.wheels0[0]) - (x[3] - b.wheels0[1]));
                (
                    theta,
                    LaneTrig::new(x[4], x[5]),
                    [x[2], x[3], x[4], x[5]],
                    [x[6], x[7], x[8], x[9]],
                )
            }

            /// The controller's output and internal-state derivative, from the state `x`
            /// and its `trig, η, v` (of [`input`]).
            $(#[$isa])*
            #[inline]
            fn control(
                b: &Batch<'_, '_, L>,
                x: &LaneState<L>,
                (trig, eta, v): (&LaneTrig<L>, &[Lanes<L>; 4], &[Lanes<L>; 4]),
                ts: &LaneSample<L>,
            ) -> LaneHeld<L> {
                let mut z_dot = [Lanes::splat(0.0); MAX_CONTROLLER_STATES];
                let tau = law::control(
                    &b.law,
                    &b.model,
                    &b.nominal,
                    trig,
                    eta,
                    v,
                    ts,
                    &x[CTRL..CTRL + b.n_ctrl],
                    &mut z_dot,
                );
                LaneHeld { tau, z_dot }
            }

            /// Per lane: NaN where `value > bound`, else 0 (a lane-wise test that adds into
            /// [`non_finite_probe`]'s sum).
            $(#[$isa])*
            #[inline]
            fn beyond(value: Lanes<L>, bound: Lanes<L>) -> Lanes<L> {
                let mut out = [0.0; L];
                for i in 0..L {
                    out[i] = if value.0[i] > bound.0[i] { f64::NAN } else { 0.0 };
                }
                Lanes(out)
            }

            /// `Simulation::rhs` per lane into `dx` (its first `N = CTRL + n_ctrl`
            /// entries; the others are left as they are), with NaN on the lanes whose `D`
            /// the solve refuses (0 elsewhere). (The test of the state itself, which
            /// `rhs_checked` does first, is the caller's.)
            $(#[$isa])*
            #[inline(never)]
            fn rhs<const N: usize>(
                b: &Batch<'_, '_, L>,
                x: &LaneState<L>,
                held: Option<&LaneHeld<L>>,
                ts: &LaneSample<L>,
                dx: &mut LaneState<L>,
            ) -> Lanes<L> {
                let (theta, trig, eta, v) = input(b, x);
                let computed;
                let h = match held {
                    Some(h) => h,
                    None => {
                        computed = control(b, x, (&trig, &eta, &v), ts);
                        &computed
                    }
                };
                let (d, bias) = law::mass_and_bias(&b.model, &trig, &v, &ts.alpha);
                let rhs: [Lanes<L>; 4] = std::array::from_fn(|k| h.tau[k] + ts.dist[k] - bias[k]);
                let (vdot, singular) = solve::solve_spd(&d, &rhs);
                let speed = b.half_r * (v[0] + v[1]);
                let (s, c) = sin_cos(theta);
                dx[0] = speed * c;
                dx[1] = speed * s;
                dx[2..6].copy_from_slice(&v);
                dx[6..10].copy_from_slice(&vdot);
                // nalgebra's `norm_squared` of a 4-vector: (τ0² + τ2²) + (τ1² + τ3²).
                let t = &h.tau;
                dx[EFFORT] = (t[0] * t[0] + t[2] * t[2]) + (t[1] * t[1] + t[3] * t[3]);
                for k in CTRL..N {
                    dx[k] = h.z_dot[k - CTRL];
                }
                singular
            }

            /// Runs every lane to its end, into `observers[i]` for lane `i`; `N` is the
            /// length of the state (`CTRL` plus the controller's states), a constant so
            /// that every loop over the state is unrolled into one vector operation per
            /// entry.
            $(#[$isa])*
            #[inline(never)]
            fn run<const N: usize>(b: &Batch<'_, '_, L>, grid: &Grid, observers: &mut [&mut dyn Observer]) -> [Outcome; L] {
                debug_assert_eq!(N, CTRL + b.n_ctrl);
                let time = grid.step_time();
                let initial = b.initial_state();
                let mut x = initial;
                let mut held: Option<LaneHeld<L>> = None;
                let mut outcome: [Option<Outcome>; L] = [None; L];
                let mut active = [true; L];
                // Lanes past the number of runs repeat the last run: simulated, never reported.
                for (i, a) in active.iter_mut().enumerate() {
                    *a = i < observers.len();
                }
                // The step points go to lane-wise metrics when every observer only feeds
                // a metrics observer with them (each lane's is written when its run ends).
                let mut lane_metrics = {
                    let n_observers = observers.len();
                    let mut metrics: Vec<&mut crate::MetricsObserver> =
                        observers.iter_mut().filter_map(|o| o.step_metrics()).collect();
                    if metrics.len() == n_observers {
                        LaneMetrics::<L>::new(&mut metrics)
                    } else {
                        None
                    }
                };
                let retire = |lane_metrics: &Option<LaneMetrics<L>>, observer: &mut dyn Observer, i: usize| {
                    if let (Some(lm), Some(m)) = (lane_metrics, observer.step_metrics()) {
                        lm.write_lane(i, m);
                    }
                };
                let mut ts_buf = [inputs::zero(); 4];
                let (mut now, mid, mut end) = (0, 1, 2);
                const LEFT: usize = 3;
                inputs::at(&b.inputs, time(0), &mut ts_buf[now]);
                let mut slopes = [[Lanes::splat(0.0); STATE_DIM]; 4];
                let mut xs = x;
                for k in 0..=grid.n_steps {
                    let t = time(k);
                    let ts = &ts_buf[now];
                    if let Some(m) = grid.hold_every {
                        if k % m == 0 {
                            let (_, trig, eta, v) = input(b, &x);
                            held = Some(control(b, &x, (&trig, &eta, &v), ts));
                        }
                    }
                    match lane_metrics.as_mut() {
                        Some(m) => {
                            let error: [Lanes<L>; 4] = std::array::from_fn(|j| x[2 + j] - ts.eta[j]);
                            m.observe(t, &error, x[EFFORT]);
                        }
                        None => {
                            for i in (0..L).filter(|&i| active[i]) {
                                let error = Vector4::from_fn(|j, _| (x[2 + j] - ts.eta[j]).lane(i));
                                observers[i].observe_step(&StepPoint {
                                    t,
                                    error,
                                    effort: x[EFFORT].lane(i),
                                });
                            }
                        }
                    }
                    if k % grid.out_every == 0 {
                        for i in 0..L {
                            if !active[i] {
                                continue;
                            }
                            let sim = b.sims[i];
                            let xi = Batch::lane_state(&x, i);
                            // No actuator stage on the batched path: the plant receives the command.
                            let held_i = held.as_ref().map(|hl| {
                                let tau = Vector4::from_fn(|j, _| hl.tau[j].lane(i));
                                Held {
                                    tau,
                                    cmd: tau,
                                    z_dot: std::array::from_fn(|j| hl.z_dot[j].lane(i)),
                                }
                            });
                            let record = sim.record(t, &xi, held_i.as_ref(), &ts.lane(i));
                            if !record.is_finite() {
                                outcome[i] = Some(Outcome {
                                    status: Status::Diverged {
                                        t,
                                        reason: DivergenceReason::NonFinite,
                                    },
                                    steps: k,
                                });
                                active[i] = false;
                                retire(&lane_metrics, &mut *observers[i], i);
                            } else {
                                observers[i].observe(&record);
                            }
                        }
                    }
                    if k == grid.n_steps || !active.iter().any(|a| *a) {
                        break;
                    }
                    // Lanes whose disturbance or perturbation switches on at t_next take the
                    // last stage at its left limit, as the scalar loop does.
                    let left_limit: [bool; L] = std::array::from_fn(|i| b.breaks[i].contains(&(k + 1)));
                    let any_left = left_limit.iter().any(|l| *l);
                    let t_next = time(k + 1);
                    let hs = t_next - t;
                    let t_mid = t + 0.5 * hs;
                    let held_ref = held.as_ref();
                    // Per lane, the failure of the first stage that fails, as the scalar
                    // loop stops there: a non-finite stage state, else a refused `D`.
                    let mut fail = [OK; L];
                    // Both flags are NaN on a failing lane and 0 elsewhere, so one test of
                    // their sum skips the per-lane work in the usual case.
                    let mut merge = |non_finite: Lanes<L>, singular: Lanes<L>| {
                        if !(non_finite + singular).any_nan() {
                            return;
                        }
                        let (non_finite, singular) = (non_finite.is_nan(), singular.is_nan());
                        for i in 0..L {
                            if fail[i] == OK {
                                fail[i] = if non_finite[i] {
                                    NON_FINITE
                                } else if singular[i] {
                                    SINGULAR
                                } else {
                                    OK
                                };
                            }
                        }
                    };
                    // The four stages in a loop, so that the right-hand side is called from
                    // one place; the slopes and the stage states live in `slopes` and `xs`
                    // (allocated once), and only the first `N` entries are touched.
                    // The inputs live in `ts_buf`, written in place and never copied: `now`
                    // at the step's start, `mid`, `end` at t_next. Lane i of `inputs::at` is
                    // that lane's own inputs at the instant, so a lane whose disturbance or
                    // perturbation switches on at t_next takes its last stage at the left
                    // limit by picking lane by lane into `LEFT` (at most two steps per lane).
                    inputs::at(&b.inputs, t_mid, &mut ts_buf[mid]);
                    inputs::at(&b.inputs, t_next, &mut ts_buf[end]);
                    let last = if any_left {
                        inputs::at(&b.inputs, t_next.next_down(), &mut ts_buf[LEFT]);
                        ts_buf[LEFT] = LaneSample::select(left_limit, &ts_buf[LEFT], &ts_buf[end]);
                        LEFT
                    } else {
                        end
                    };
                    let steps = [0.5 * hs, 0.5 * hs, hs];
                    // The step's state is finite (it passed the test below) but at the
                    // start, where it is the initial state.
                    let mut non_finite = if k == 0 {
                        non_finite_probe(&x[..N])
                    } else {
                        Lanes::splat(0.0)
                    };
                    for s in 0..4 {
                        let sample = &ts_buf[[now, mid, mid, last][s]];
                        // The first stage evaluates at the step's state itself.
                        let state = if s == 0 { &x } else { &xs };
                        let singular = rhs::<N>(b, state, held_ref, sample, &mut slopes[s]);
                        merge(non_finite, singular);
                        if s < 3 {
                            let ks = &slopes[s];
                            // The next stage's state, and its test (four partial sums, so
                            // that the test is not one long chain of additions).
                            let mut probe = [Lanes::splat(0.0); 4];
                            for j in 0..N {
                                let v = x[j] + ks[j] * steps[s];
                                xs[j] = v;
                                probe[j % 4] = probe[j % 4] + v * 0.0;
                            }
                            non_finite = (probe[0] + probe[1]) + (probe[2] + probe[3]);
                        }
                    }
                    let [k1, k2, k3, k4] = &slopes;
                    let c = hs / 6.0;
                    // `xs` becomes the new state.
                    for j in 0..N {
                        xs[j] = x[j] + (k1[j] + (k2[j] + k3[j]) * 2.0 + k4[j]) * c;
                    }
                    let x_new = &xs;
                    std::mem::swap(&mut now, &mut end);
                    let ts = &ts_buf[now];
                    // The lane-wise test; the exact reason comes from the scalar test.
                    // NaN on a lane exactly where a state is not finite or a rate or
                    // tracking error is beyond the bound (`|v| > bound` as a NaN through
                    // `0 · ∞`), in vector operations without a branch per lane.
                    let mut probe = non_finite_probe(&x_new[..N]);
                    for j in 0..4 {
                        let rate = x_new[6 + j].abs();
                        let error = (x_new[2 + j] - ts.eta[j]).abs();
                        probe = probe + beyond(rate, b.bound) + beyond(error, b.bound);
                    }
                    let flagged = probe.is_nan();
                    for i in 0..L {
                        if !active[i] {
                            continue;
                        }
                        if fail[i] != OK {
                            let reason = if fail[i] == NON_FINITE {
                                DivergenceReason::NonFinite
                            } else {
                                DivergenceReason::SingularInertia
                            };
                            outcome[i] = Some(Outcome {
                                status: Status::Diverged { t, reason },
                                steps: k,
                            });
                            active[i] = false;
                            retire(&lane_metrics, &mut *observers[i], i);
                        } else if flagged[i] {
                            let eta_d = Vector4::from_fn(|j, _| ts.eta[j].lane(i));
                            if let Some(reason) = b.sims[i].fault(&Batch::lane_state(&x_new, i), &eta_d) {
                                outcome[i] = Some(Outcome {
                                    status: Status::Diverged { t: t_next, reason },
                                    steps: k + 1,
                                });
                                active[i] = false;
                                retire(&lane_metrics, &mut *observers[i], i);
                            }
                        }
                    }
                    // Past `N`, every state is its initial value.
                    for j in 0..N {
                        x[j] = Lanes::select(active, x_new[j], initial[j]);
                    }
                }
                for i in 0..observers.len() {
                    if active[i] {
                        retire(&lane_metrics, &mut *observers[i], i);
                    }
                }
                outcome.map(|o| {
                    o.unwrap_or(Outcome {
                        status: Status::Completed,
                        steps: grid.n_steps,
                    })
                })
            }

            /// Simulates `sims` (at most `L`, sharing `grid`) together, lane `i` into
            /// `observers[i]`; `None` (and nothing observed) if they cannot share a batch
            /// (see `Batch::new`).
            $(#[$isa])*
            #[inline(never)]
            pub(crate) fn run_batch(
                sims: &[&Simulation<'_, AnyController>],
                grid: &Grid,
                observers: &mut [&mut dyn Observer],
            ) -> Option<Vec<Outcome>> {
                assert!(!sims.is_empty() && sims.len() <= L && sims.len() == observers.len());
                let lanes: [&Simulation<'_, AnyController>; L] = std::array::from_fn(|i| sims[i.min(sims.len() - 1)]);
                let batch = Batch::new(lanes)?;
                let out = match batch.n_ctrl {
                    0 => run::<{ CTRL }>(&batch, grid, observers),
                    4 => run::<{ CTRL + 4 }>(&batch, grid, observers),
                    MAX_CONTROLLER_STATES => run::<{ CTRL + MAX_CONTROLLER_STATES }>(&batch, grid, observers),
                    // A controller with another number of states runs on the scalar loop.
                    _ => return None,
                };
                Some(out[..sims.len()].to_vec())
            }
        }
    };
}
pub(crate) use kernel_lanes;
