//! What the controllers see: the measured state, not the true one.
//!
//! At every control sample `j` (time `j·T`, `T = simulation.sample_period`), in this order:
//!
//! 1. position: `η_m = Q(η + n_η)`, `n_η ~ N(0, noise_eta²)` per coordinate, and `Q` the
//!    encoder's quantization `Q(x) = Δ·round(x / Δ)` with `Δ = 2π / counts_per_rev`
//!    (no `Q` without `counts_per_rev`);
//! 2. rate: `v_m = v + n_v`, `n_v ~ N(0, noise_v²)`; or, with `velocity_filter = τ_f`, a
//!    first-order filtered finite difference of the measured position,
//!    `v_f ← v_f + a ((η_m − η_m,prev) / T − v_f)` with `a = T / (τ_f + T)` (backward
//!    Euler of `τ_f v̇_f = (η_m − η_m,prev)/T − v_f`), started at the true `v(0)`, and
//!    `v_m = v_f + n_v`;
//! 3. delay: the controller is given the measurement of sample `j − k`
//!    (`k = delay_samples`; before sample `k`, the measurement of sample 0).
//!
//! Noise comes from one [`SplitMix64`] stream per run, seeded from `seed`
//! ([`SplitMix64::for_stream`]`(seed, 0, 0)`): each sample draws `noise_eta` for every
//! coordinate, then `noise_v` for every coordinate, whether or not a deviation is zero, each
//! normal by Box–Muller (`√(−2 ln u₁) cos(2π u₂)`, `u₁ ∈ (0, 1]`, two uniforms per draw; the
//! same method as a sweep's `normal`). The draws depend only on the seed and the sample index,
//! so a run is the same on every thread count and repeat. A zero deviation adds nothing
//! (not even `±0.0`), so zero noise reproduces the noise-free run bit for bit.
//!
//! Written over slices; the ring buffer of the delay is made once per run
//! ([`SensorState::new`]), nothing is allocated per sample.

use crate::SplitMix64;

/// Sensor settings per coordinate.
#[derive(Clone, Debug, PartialEq)]
pub struct Sensors {
    /// Seed of the noise.
    pub seed: u64,
    /// Standard deviation of the position noise (rad, ≥ 0).
    pub noise_eta: Vec<f64>,
    /// Standard deviation of the rate noise (rad/s, ≥ 0).
    pub noise_v: Vec<f64>,
    /// Encoder counts per revolution (> 0), if quantized.
    pub counts_per_rev: Option<Vec<f64>>,
    /// Measurement delay in control samples.
    pub delay_samples: usize,
    /// Time constant of the filtered finite-difference rate (s, ≥ 0); `None`: the rate is
    /// measured directly.
    pub velocity_filter: Option<f64>,
}

/// One standard normal draw (Box–Muller, cosine branch).
#[inline]
pub fn standard_normal(rng: &mut SplitMix64) -> f64 {
    let u1 = 1.0 - rng.next_f64();
    let u2 = rng.next_f64();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// `x` quantized to the step `2π / counts`.
#[inline]
pub fn quantize(x: f64, counts: f64) -> f64 {
    let step = std::f64::consts::TAU / counts;
    (x / step).round() * step
}

/// The state of the sensors over one run: noise stream, filter, delay line.
#[derive(Clone, Debug)]
pub struct SensorState<'a> {
    sensors: &'a Sensors,
    period: f64,
    n: usize,
    rng: SplitMix64,
    /// `delay_samples + 1` measurements `[η_m, v_m]` (2n each), oldest overwritten.
    ring: Vec<f64>,
    /// Samples taken so far.
    taken: usize,
    /// The previous measured position and the filtered rate.
    prev_eta: Vec<f64>,
    v_filtered: Vec<f64>,
}

impl<'a> SensorState<'a> {
    /// The sensors of a run with `n` coordinates sampled every `period` seconds.
    pub fn new(sensors: &'a Sensors, n: usize, period: f64) -> Self {
        Self {
            sensors,
            period,
            n,
            rng: SplitMix64::for_stream(sensors.seed, 0, 0),
            ring: vec![0.0; (sensors.delay_samples + 1) * 2 * n],
            taken: 0,
            prev_eta: vec![0.0; n],
            v_filtered: vec![0.0; n],
        }
    }

    /// Takes one sample of the true `eta`, `v`; writes what the controller sees into
    /// `eta_out`, `v_out`.
    pub fn measure(&mut self, eta: &[f64], v: &[f64], eta_out: &mut [f64], v_out: &mut [f64]) {
        let (n, s) = (self.n, self.sensors);
        let slots = s.delay_samples + 1;
        let slot = self.taken % slots;
        let (first, t) = (self.taken == 0, self.period);
        {
            let (m_eta, m_v) = self.ring[slot * 2 * n..(slot + 1) * 2 * n].split_at_mut(n);
            for i in 0..n {
                let z = standard_normal(&mut self.rng);
                let mut x = eta[i];
                if s.noise_eta[i] != 0.0 {
                    x += s.noise_eta[i] * z;
                }
                if let Some(c) = &s.counts_per_rev {
                    x = quantize(x, c[i]);
                }
                m_eta[i] = x;
            }
            for i in 0..n {
                let z = standard_normal(&mut self.rng);
                let mut r = match s.velocity_filter {
                    None => v[i],
                    Some(tau_f) => {
                        if first {
                            self.v_filtered[i] = v[i];
                        } else {
                            let fd = (m_eta[i] - self.prev_eta[i]) / t;
                            self.v_filtered[i] += t / (tau_f + t) * (fd - self.v_filtered[i]);
                        }
                        self.v_filtered[i]
                    }
                };
                if s.noise_v[i] != 0.0 {
                    r += s.noise_v[i] * z;
                }
                m_v[i] = r;
            }
            self.prev_eta.copy_from_slice(m_eta);
        }
        // The measurement of sample max(j − k, 0).
        let j = self.taken;
        let source = j.saturating_sub(s.delay_samples) % slots;
        let m = &self.ring[source * 2 * n..(source + 1) * 2 * n];
        eta_out.copy_from_slice(&m[..n]);
        v_out.copy_from_slice(&m[n..]);
        self.taken += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quiet(n: usize) -> Sensors {
        Sensors {
            seed: 1,
            noise_eta: vec![0.0; n],
            noise_v: vec![0.0; n],
            counts_per_rev: None,
            delay_samples: 0,
            velocity_filter: None,
        }
    }

    #[test]
    fn quantization_steps_are_exact() {
        let counts = 4096.0;
        let step = std::f64::consts::TAU / counts;
        for k in [-3i32, 0, 1, 7, 1000] {
            let x = k as f64 * step;
            assert_eq!(quantize(x, counts), x);
            assert_eq!(quantize(x + 0.49 * step, counts), x);
            assert_eq!(quantize(x - 0.49 * step, counts), x);
            assert_eq!(quantize(x + 0.51 * step, counts), (k + 1) as f64 * step);
        }
    }

    #[test]
    fn delay_shifts_by_exactly_k_samples() {
        for k in [0usize, 1, 3] {
            let mut s = quiet(2);
            s.delay_samples = k;
            let mut st = SensorState::new(&s, 2, 0.001);
            let (mut e, mut v) = ([0.0; 2], [0.0; 2]);
            for j in 0..20usize {
                let x = j as f64;
                st.measure(&[x, -x], &[10.0 * x, 1.0], &mut e, &mut v);
                let src = j.saturating_sub(k) as f64;
                assert_eq!(e, [src, -src], "k = {k}, j = {j}");
                assert_eq!(v, [10.0 * src, 1.0]);
            }
        }
    }

    #[test]
    fn zero_noise_is_exact_and_seeds_repeat_and_differ() {
        let s = quiet(3);
        let mut st = SensorState::new(&s, 3, 0.01);
        let (mut e, mut v) = ([0.0; 3], [0.0; 3]);
        st.measure(&[0.1, -0.0, 3.0], &[1.0, 2.0, -3.0], &mut e, &mut v);
        assert_eq!(e.map(f64::to_bits), [0.1, -0.0, 3.0].map(f64::to_bits));
        assert_eq!(v, [1.0, 2.0, -3.0]);
        let noisy = |seed| {
            let mut s = quiet(1);
            s.seed = seed;
            s.noise_eta = vec![0.01];
            let mut st = SensorState::new(&s, 1, 0.01);
            let (mut e, mut v) = ([0.0; 1], [0.0; 1]);
            (0..100)
                .map(|_| {
                    st.measure(&[0.0], &[0.0], &mut e, &mut v);
                    e[0]
                })
                .collect::<Vec<_>>()
        };
        assert_eq!(noisy(7), noisy(7));
        assert_ne!(noisy(7), noisy(8));
        let x = noisy(7);
        let mean = x.iter().sum::<f64>() / 100.0;
        let sd = (x.iter().map(|a| (a - mean).powi(2)).sum::<f64>() / 99.0).sqrt();
        assert!(mean.abs() < 0.004 && (0.007..0.013).contains(&sd), "{mean} {sd}");
    }

    #[test]
    fn filtered_velocity_follows_a_ramp() {
        let mut s = quiet(1);
        s.velocity_filter = Some(0.01);
        let mut st = SensorState::new(&s, 1, 0.001);
        let (mut e, mut v) = ([0.0; 1], [0.0; 1]);
        for j in 0..200 {
            st.measure(&[2.0 * j as f64 * 0.001], &[0.0], &mut e, &mut v);
        }
        // Started at v(0) = 0, the filter reaches the ramp's slope 2 within e^-18.
        assert!((v[0] - 2.0).abs() < 1e-6, "{}", v[0]);
    }
}
