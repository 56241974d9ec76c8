//! Integrators: classical fixed-step RK4 and adaptive Dormand–Prince 5(4) with dense
//! output.
//!
//! Written here rather than taken from an ODE crate: the crates available conflict on
//! nalgebra versions or change their API often, and a sampled-data controller needs
//! exact control over where steps fall. Both are tested for their convergence order
//! (`tests/integrators.rs`).

use nalgebra::SVector;

/// One classical Runge–Kutta step of size `h` from `(t, x)`.
///
/// `f` returns `None` when the right-hand side cannot be evaluated (a singular inertia
/// matrix, say); the step then returns `None` too. When the step ends on a time where
/// the right-hand side jumps (an input switched on at `t + h`), pass `left_limit` so
/// that the last stage sees the value just before the jump, not after it.
#[inline]
pub fn rk4_step<const N: usize, F>(
    f: &mut F,
    t: f64,
    x: &SVector<f64, N>,
    h: f64,
    left_limit: bool,
) -> Option<SVector<f64, N>>
where
    F: FnMut(f64, &SVector<f64, N>) -> Option<SVector<f64, N>>,
{
    let t1 = t + h;
    stages(f, t, h, if left_limit { t1.next_down() } else { t1 }, x)
}

/// [`rk4_step`] from `t0` to `t1`: the last stage is evaluated at exactly `t1`, so a
/// caller whose step times are computed independently (`k / steps_per_second`) sees the
/// same instant at the end of one step and the start of the next.
#[inline]
pub fn rk4_step_between<const N: usize, F>(
    f: &mut F,
    t0: f64,
    t1: f64,
    x: &SVector<f64, N>,
    left_limit: bool,
) -> Option<SVector<f64, N>>
where
    F: FnMut(f64, &SVector<f64, N>) -> Option<SVector<f64, N>>,
{
    stages(f, t0, t1 - t0, if left_limit { t1.next_down() } else { t1 }, x)
}

#[inline(always)]
fn stages<const N: usize, F>(f: &mut F, t0: f64, h: f64, t_end: f64, x: &SVector<f64, N>) -> Option<SVector<f64, N>>
where
    F: FnMut(f64, &SVector<f64, N>) -> Option<SVector<f64, N>>,
{
    let t_mid = t0 + 0.5 * h;
    let k1 = f(t0, x)?;
    let k2 = f(t_mid, &(x + k1 * (0.5 * h)))?;
    let k3 = f(t_mid, &(x + k2 * (0.5 * h)))?;
    let k4 = f(t_end, &(x + k3 * h))?;
    Some(x + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0))
}

/// Settings of the adaptive Dormand–Prince integrator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dopri5Settings {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// Largest step allowed.
    pub h_max: f64,
    /// Most steps (accepted and rejected) before giving up.
    pub max_steps: usize,
}

impl Default for Dopri5Settings {
    fn default() -> Self {
        Self {
            rtol: 1e-9,
            atol: 1e-12,
            h_max: 0.1,
            max_steps: 10_000_000,
        }
    }
}

/// Why an adaptive integration stopped early.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Dopri5Stop {
    /// The right-hand side could not be evaluated, or the state became non-finite, at `t`.
    Failed {
        /// Time of the failure.
        t: f64,
    },
    /// `max_steps` was reached at `t`.
    TooManySteps {
        /// Time reached.
        t: f64,
    },
    /// The observer asked to stop at `t`.
    Stopped {
        /// Time of the request.
        t: f64,
    },
}

/// Counters of an adaptive integration.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Dopri5Stats {
    /// Accepted steps.
    pub accepted: usize,
    /// Rejected steps.
    pub rejected: usize,
}

const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
// Hairer's continuous extension of order 4 (dopri5.f, `contd5`).
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// The first step from the scaled norms `d0` of the state and `d1` of its derivative
/// (Hairer II.4), at most `h_max` and the span.
#[inline]
fn initial_step(d0: f64, d1: f64, settings: &Dopri5Settings, span: f64) -> f64 {
    let h = if d0 < 1e-5 || d1 < 1e-5 { 1e-6 } else { 0.01 * d0 / d1 };
    h.min(settings.h_max).min(span)
}

/// Where the step from `t` must stop: the first breakpoint after `t`, else `t_end`.
#[inline]
fn next_stop(t: f64, t_end: f64, breakpoints: &[f64]) -> f64 {
    let mut stop_at = t_end;
    for &b in breakpoints {
        if b > t + 1e-12 && b < stop_at {
            stop_at = b;
        }
    }
    stop_at
}

/// Whether a step of `h` from `t` reaches `stop_at` (then it is shortened to land there).
#[inline]
fn lands(t: f64, h: f64, stop_at: f64) -> bool {
    t + h >= stop_at - 1e-12 * stop_at.abs().max(1.0)
}

/// The factor on the step after an error estimate `err` (scaled, 1 = the tolerance).
#[inline]
fn step_factor(err: f64) -> f64 {
    (0.9 * err.powf(-0.2)).clamp(0.2, 10.0)
}

/// Integrates `ẋ = f(t, x)` from `t0` to `t_end` with Dormand–Prince 5(4), calling
/// `observe(t, x)` at `t0 + k·dt_out` (k = 0, 1, …, up to `t_end`) from the dense output.
/// Steps never cross a time in `breakpoints` (where the right-hand side jumps).
/// `observe` returns `false` to stop.
#[allow(clippy::too_many_arguments)]
pub fn dopri5<const N: usize, F, O>(
    f: &mut F,
    t0: f64,
    x0: SVector<f64, N>,
    t_end: f64,
    dt_out: f64,
    breakpoints: &[f64],
    settings: &Dopri5Settings,
    observe: &mut O,
) -> Result<Dopri5Stats, (Dopri5Stop, Dopri5Stats)>
where
    F: FnMut(f64, &SVector<f64, N>) -> Option<SVector<f64, N>>,
    O: FnMut(f64, &SVector<f64, N>) -> bool,
{
    dopri5_with_steps(f, t0, x0, t_end, dt_out, breakpoints, settings, observe, &mut |_, _| {
        true
    })
}

/// [`dopri5`] that also calls `on_step(t, x)` at `t0` and at the end of every accepted
/// step (after the dense outputs inside that step); `on_step` returns `false` to stop.
/// The steps taken do not depend on `dt_out`.
#[allow(clippy::too_many_arguments)]
pub fn dopri5_with_steps<const N: usize, F, O, S>(
    f: &mut F,
    t0: f64,
    x0: SVector<f64, N>,
    t_end: f64,
    dt_out: f64,
    breakpoints: &[f64],
    settings: &Dopri5Settings,
    observe: &mut O,
    on_step: &mut S,
) -> Result<Dopri5Stats, (Dopri5Stop, Dopri5Stats)>
where
    F: FnMut(f64, &SVector<f64, N>) -> Option<SVector<f64, N>>,
    O: FnMut(f64, &SVector<f64, N>) -> bool,
    S: FnMut(f64, &SVector<f64, N>) -> bool,
{
    let mut stats = Dopri5Stats::default();
    let n_out = ((t_end - t0) / dt_out + 1e-9).floor() as usize;
    let mut next_out = 0usize;
    let out_time = |k: usize| t0 + k as f64 * dt_out;
    let mut t = t0;
    let mut x = x0;
    let fail = |t: f64, stats| Err((Dopri5Stop::Failed { t }, stats));
    let Some(mut k1) = f(t, &x) else { return fail(t, stats) };
    if !observe(t, &x) || !on_step(t, &x) {
        return Err((Dopri5Stop::Stopped { t }, stats));
    }
    next_out += 1;
    // Initial step from the scale of the solution and its derivative (Hairer II.4).
    let scale = |x: &SVector<f64, N>| x.map(|v| settings.atol + settings.rtol * v.abs());
    let d0 = x.component_div(&scale(&x)).norm() / (N as f64).sqrt();
    let d1 = k1.component_div(&scale(&x)).norm() / (N as f64).sqrt();
    let mut h = initial_step(d0, d1, settings, t_end - t0);
    while t < t_end {
        if stats.accepted + stats.rejected >= settings.max_steps {
            return Err((Dopri5Stop::TooManySteps { t }, stats));
        }
        let stop_at = next_stop(t, t_end, breakpoints);
        let landing = lands(t, h, stop_at);
        if landing {
            h = stop_at - t;
        }
        let k2 = f(t + C2 * h, &(x + k1 * (A21 * h)));
        let Some(k2) = k2 else { return fail(t, stats) };
        let Some(k3) = f(t + C3 * h, &(x + (k1 * A31 + k2 * A32) * h)) else {
            return fail(t, stats);
        };
        let Some(k4) = f(t + C4 * h, &(x + (k1 * A41 + k2 * A42 + k3 * A43) * h)) else {
            return fail(t, stats);
        };
        let Some(k5) = f(t + C5 * h, &(x + (k1 * A51 + k2 * A52 + k3 * A53 + k4 * A54) * h)) else {
            return fail(t, stats);
        };
        // A step that lands on a breakpoint sees the right-hand side's left limit there.
        let t_end_stage = if landing { (t + h).next_down() } else { t + h };
        let x6 = x + (k1 * A61 + k2 * A62 + k3 * A63 + k4 * A64 + k5 * A65) * h;
        let Some(k6) = f(t_end_stage, &x6) else {
            return fail(t, stats);
        };
        let x_new = x + (k1 * A71 + k3 * A73 + k4 * A74 + k5 * A75 + k6 * A76) * h;
        let Some(k7) = f(t_end_stage, &x_new) else {
            return fail(t, stats);
        };
        let err_vec = (k1 * E1 + k3 * E3 + k4 * E4 + k5 * E5 + k6 * E6 + k7 * E7) * h;
        let mut err = 0.0;
        for i in 0..N {
            let sc = settings.atol + settings.rtol * x[i].abs().max(x_new[i].abs());
            err += (err_vec[i] / sc).powi(2);
        }
        let err = (err / N as f64).sqrt();
        if !err.is_finite() {
            if h < 1e-14 {
                return fail(t, stats);
            }
            h *= 0.2;
            stats.rejected += 1;
            continue;
        }
        let factor = step_factor(err);
        if err <= 1.0 {
            stats.accepted += 1;
            let t_new = if landing { stop_at } else { t + h };
            // Dense output on [t, t_new].
            let ydiff = x_new - x;
            let bspl = k1 * h - ydiff;
            let r4 = ydiff - k7 * h - bspl;
            let r5 = (k1 * D1 + k3 * D3 + k4 * D4 + k5 * D5 + k6 * D6 + k7 * D7) * h;
            while next_out <= n_out && out_time(next_out) <= t_new + 1e-12 * t_new.abs().max(1.0) {
                let to = out_time(next_out);
                let th = ((to - t) / h).clamp(0.0, 1.0);
                let th1 = 1.0 - th;
                let xo = x + (ydiff + (bspl + (r4 + r5 * th1) * th) * th1) * th;
                if !observe(to, &xo) {
                    return Err((Dopri5Stop::Stopped { t: to }, stats));
                }
                next_out += 1;
            }
            t = t_new;
            x = x_new;
            if !on_step(t, &x) {
                return Err((Dopri5Stop::Stopped { t }, stats));
            }
            k1 = if landing {
                match f(t, &x) {
                    Some(k) => k,
                    None => return fail(t, stats),
                }
            } else {
                k7
            };
            h = (h * factor).min(settings.h_max);
        } else {
            stats.rejected += 1;
            h *= factor.min(1.0);
        }
        if h < 1e-14 * t.abs().max(1.0) {
            return fail(t, stats);
        }
    }
    Ok(stats)
}

/// A system integrated by [`dopri5_slices`]: the right-hand side, and the two callbacks of
/// [`dopri5_with_steps`], on states as slices (of a length known at run time).
pub(crate) trait Dopri5System {
    /// `ẋ` at `(t, x)` into `dx`; `false` when it cannot be evaluated.
    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> bool;
    /// The dense output at an output time; `false` stops.
    fn output(&mut self, t: f64, x: &[f64]) -> bool;
    /// The state at `t0` and at the end of every accepted step; `false` stops.
    fn step(&mut self, t: f64, x: &[f64]) -> bool;
}

/// The buffers of [`dopri5_slices`] for states of one length, made once per run.
#[derive(Clone, Debug)]
pub(crate) struct Dopri5Buffers {
    k: [Vec<f64>; 7],
    x: Vec<f64>,
    x_new: Vec<f64>,
    xt: Vec<f64>,
    xo: Vec<f64>,
}

impl Dopri5Buffers {
    /// Buffers for states of length `n`.
    pub(crate) fn new(n: usize) -> Self {
        let z = || vec![0.0; n];
        Self {
            k: std::array::from_fn(|_| z()),
            x: z(),
            x_new: z(),
            xt: z(),
            xo: z(),
        }
    }
}

/// [`dopri5_with_steps`] on slices: the same tableau, error norm, step control, breakpoints
/// and dense output, written coordinate by coordinate in the same order of operations, with
/// every buffer in `b` (nothing is allocated). For the general closed loop, whose state
/// length is known at run time only.
#[allow(clippy::too_many_arguments)]
pub(crate) fn dopri5_slices<S: Dopri5System>(
    sys: &mut S,
    t0: f64,
    x0: &[f64],
    t_end: f64,
    dt_out: f64,
    breakpoints: &[f64],
    settings: &Dopri5Settings,
    b: &mut Dopri5Buffers,
) -> Result<Dopri5Stats, (Dopri5Stop, Dopri5Stats)> {
    let n = x0.len();
    let mut stats = Dopri5Stats::default();
    let n_out = ((t_end - t0) / dt_out + 1e-9).floor() as usize;
    let mut next_out = 0usize;
    let out_time = |k: usize| t0 + k as f64 * dt_out;
    let mut t = t0;
    let fail = |t: f64, stats| Err((Dopri5Stop::Failed { t }, stats));
    let Dopri5Buffers { k, x, x_new, xt, xo } = b;
    let [k1, k2, k3, k4, k5, k6, k7] = k;
    x.copy_from_slice(x0);
    if !sys.rhs(t, x, k1) {
        return fail(t, stats);
    }
    if !sys.output(t, x) || !sys.step(t, x) {
        return Err((Dopri5Stop::Stopped { t }, stats));
    }
    next_out += 1;
    let scale = |v: f64| settings.atol + settings.rtol * v.abs();
    let norm = |v: &[f64], x: &[f64]| {
        let sum: f64 = v.iter().zip(x.iter()).map(|(v, x)| (v / scale(*x)).powi(2)).sum();
        sum.sqrt() / (n as f64).sqrt()
    };
    let d0 = norm(x, x);
    let d1 = norm(k1, x);
    let mut h = initial_step(d0, d1, settings, t_end - t0);
    while t < t_end {
        if stats.accepted + stats.rejected >= settings.max_steps {
            return Err((Dopri5Stop::TooManySteps { t }, stats));
        }
        let stop_at = next_stop(t, t_end, breakpoints);
        let landing = lands(t, h, stop_at);
        if landing {
            h = stop_at - t;
        }
        for i in 0..n {
            xt[i] = x[i] + k1[i] * (A21 * h);
        }
        if !sys.rhs(t + C2 * h, xt, k2) {
            return fail(t, stats);
        }
        for i in 0..n {
            xt[i] = x[i] + (k1[i] * A31 + k2[i] * A32) * h;
        }
        if !sys.rhs(t + C3 * h, xt, k3) {
            return fail(t, stats);
        }
        for i in 0..n {
            xt[i] = x[i] + (k1[i] * A41 + k2[i] * A42 + k3[i] * A43) * h;
        }
        if !sys.rhs(t + C4 * h, xt, k4) {
            return fail(t, stats);
        }
        for i in 0..n {
            xt[i] = x[i] + (k1[i] * A51 + k2[i] * A52 + k3[i] * A53 + k4[i] * A54) * h;
        }
        if !sys.rhs(t + C5 * h, xt, k5) {
            return fail(t, stats);
        }
        // A step that lands on a breakpoint sees the right-hand side's left limit there.
        let t_end_stage = if landing { (t + h).next_down() } else { t + h };
        for i in 0..n {
            xt[i] = x[i] + (k1[i] * A61 + k2[i] * A62 + k3[i] * A63 + k4[i] * A64 + k5[i] * A65) * h;
        }
        if !sys.rhs(t_end_stage, xt, k6) {
            return fail(t, stats);
        }
        for i in 0..n {
            x_new[i] = x[i] + (k1[i] * A71 + k3[i] * A73 + k4[i] * A74 + k5[i] * A75 + k6[i] * A76) * h;
        }
        if !sys.rhs(t_end_stage, x_new, k7) {
            return fail(t, stats);
        }
        let mut err = 0.0;
        for i in 0..n {
            let e = (k1[i] * E1 + k3[i] * E3 + k4[i] * E4 + k5[i] * E5 + k6[i] * E6 + k7[i] * E7) * h;
            let sc = settings.atol + settings.rtol * x[i].abs().max(x_new[i].abs());
            err += (e / sc).powi(2);
        }
        let err = (err / n as f64).sqrt();
        if !err.is_finite() {
            if h < 1e-14 {
                return fail(t, stats);
            }
            h *= 0.2;
            stats.rejected += 1;
            continue;
        }
        let factor = step_factor(err);
        if err <= 1.0 {
            stats.accepted += 1;
            let t_new = if landing { stop_at } else { t + h };
            // Dense output on [t, t_new].
            while next_out <= n_out && out_time(next_out) <= t_new + 1e-12 * t_new.abs().max(1.0) {
                let to = out_time(next_out);
                let th = ((to - t) / h).clamp(0.0, 1.0);
                let th1 = 1.0 - th;
                for i in 0..n {
                    let ydiff = x_new[i] - x[i];
                    let bspl = k1[i] * h - ydiff;
                    let r4 = ydiff - k7[i] * h - bspl;
                    let r5 = (k1[i] * D1 + k3[i] * D3 + k4[i] * D4 + k5[i] * D5 + k6[i] * D6 + k7[i] * D7) * h;
                    xo[i] = x[i] + (ydiff + (bspl + (r4 + r5 * th1) * th) * th1) * th;
                }
                if !sys.output(to, xo) {
                    return Err((Dopri5Stop::Stopped { t: to }, stats));
                }
                next_out += 1;
            }
            t = t_new;
            std::mem::swap(x, x_new);
            if !sys.step(t, x) {
                return Err((Dopri5Stop::Stopped { t }, stats));
            }
            if landing {
                if !sys.rhs(t, x, k1) {
                    return fail(t, stats);
                }
            } else {
                std::mem::swap(k1, k7);
            }
            h = (h * factor).min(settings.h_max);
        } else {
            stats.rejected += 1;
            h *= factor.min(1.0);
        }
        if h < 1e-14 * t.abs().max(1.0) {
            return fail(t, stats);
        }
    }
    Ok(stats)
}
