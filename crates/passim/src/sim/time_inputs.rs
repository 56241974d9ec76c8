//! Every time-dependent input of a run — the reference, the external torques and the
//! plant's parameter variation — compiled into one bank of unique oscillators
//! `sin/cos(ω t + φ)`, so that each oscillator costs one `sin_cos` per distinct instant
//! however many signals share it (the paper's six perturbed parameters share one).
//! Fixed-size: building and evaluating it allocates nothing.

use crate::{Alpha, Harmonic, Plant, Reference, ReferenceSample, Vector4, Wave, N_ALPHA};

/// Most harmonics a run may have in all (reference, disturbance and perturbation).
pub const MAX_HARMONICS: usize = 64;

/// Where a harmonic goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Target {
    /// θ1_d or θ2_d (index 0–1).
    Reference,
    /// τr, τl, τ1, τ2 (index 0–3).
    Disturbance,
    /// An entry of `α` (index 0–6).
    Alpha,
}

#[derive(Clone, Copy, Debug)]
pub(crate) struct Term {
    pub(crate) osc: u8,
    pub(crate) index: u8,
    pub(crate) amplitude: f64,
    pub(crate) cos: bool,
}

impl Term {
    /// The term's value given its oscillator's `(sin, cos)`.
    #[inline]
    fn value(&self, s: f64, c: f64) -> f64 {
        crate::sim::signal::term_value(self.amplitude, self.cos, s, c)
    }
}

/// The terms going to one kind of target, sorted by oscillator (stably, so that each
/// target adds its harmonics in the order of the scenario file); oscillator `i` owns
/// `terms[ends[i - 1]..ends[i]]`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Terms {
    pub(crate) terms: [Term; MAX_HARMONICS],
    pub(crate) len: usize,
    pub(crate) ends: [u8; MAX_HARMONICS],
}

impl Terms {
    const EMPTY: Self = Self {
        terms: [Term {
            osc: 0,
            index: 0,
            amplitude: 0.0,
            cos: false,
        }; MAX_HARMONICS],
        len: 0,
        ends: [0; MAX_HARMONICS],
    };

    fn sort(&mut self, n_osc: usize) {
        self.terms[..self.len].sort_by_key(|t| t.osc);
        for i in 0..n_osc {
            self.ends[i] = self.terms[..self.len].iter().filter(|t| (t.osc as usize) <= i).count() as u8;
        }
    }

    /// The terms of oscillator `i`.
    #[inline]
    pub(crate) fn of(&self, i: usize) -> &[Term] {
        let start = if i == 0 { 0 } else { self.ends[i - 1] as usize };
        &self.terms[start..self.ends[i] as usize]
    }
}

/// The time-dependent inputs of one run.
#[derive(Clone, Debug)]
pub struct TimeInputs {
    pub(crate) osc: [(f64, f64); MAX_HARMONICS],
    pub(crate) n_osc: usize,
    /// Whether oscillator `i` feeds the reference, the disturbance, the perturbation (a
    /// cache of which term lists hold it, so that the hot loop tests three booleans): an
    /// oscillator whose signals are all off is not evaluated.
    pub(crate) feeds: [[bool; 3]; MAX_HARMONICS],
    pub(crate) reference_terms: Terms,
    pub(crate) disturbance_terms: Terms,
    pub(crate) alpha_terms: Terms,
    pub(crate) offsets: [f64; 2],
    pub(crate) rates: [f64; 2],
    pub(crate) wheel_rates: [f64; 2],
    pub(crate) dist_start: f64,
    pub(crate) dist_scale: f64,
    pub(crate) has_dist: bool,
    pub(crate) pert_start: f64,
    pub(crate) has_pert: bool,
    pub(crate) alpha: Alpha,
    /// The plant's parameter steps (payloads), added to `alpha` from their start on.
    pub(crate) steps: Vec<crate::ParameterStep>,
}

/// The inputs at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimeSample {
    /// The reference.
    pub reference: ReferenceSample,
    /// The external torque.
    pub dist: Vector4,
    /// The plant's `α`.
    pub alpha: Alpha,
}

/// Too many harmonics for the fixed-size bank.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "a run has {count} harmonics in its reference, disturbance and perturbation; at most {MAX_HARMONICS} are supported"
)]
pub struct TooManyHarmonics {
    /// How many the run has.
    pub count: usize,
}

impl TimeInputs {
    /// Compiles the inputs of `plant` following `reference`.
    pub fn new(plant: &Plant, reference: &Reference) -> Result<Self, TooManyHarmonics> {
        let mut s = Self {
            osc: [(0.0, 0.0); MAX_HARMONICS],
            n_osc: 0,
            feeds: [[false; 3]; MAX_HARMONICS],
            reference_terms: Terms::EMPTY,
            disturbance_terms: Terms::EMPTY,
            alpha_terms: Terms::EMPTY,
            offsets: [reference.theta_1.offset, reference.theta_2.offset],
            rates: [reference.theta_1.rate, reference.theta_2.rate],
            wheel_rates: reference.wheel_rates(&plant.robot.geometry),
            dist_start: 0.0,
            dist_scale: 1.0,
            has_dist: false,
            pert_start: 0.0,
            has_pert: false,
            alpha: plant.alpha,
            steps: plant.steps.clone(),
        };
        let mut count = reference.theta_1.harmonics.len() + reference.theta_2.harmonics.len();
        if let Some(d) = &plant.disturbance {
            count += d.channels().iter().map(|c| c.1.len()).sum::<usize>();
        }
        if let Some(p) = &plant.perturbation {
            count += p.channels().iter().map(|c| c.1.len()).sum::<usize>();
        }
        if count > MAX_HARMONICS {
            return Err(TooManyHarmonics { count });
        }
        for (i, sig) in [&reference.theta_1, &reference.theta_2].iter().enumerate() {
            for h in &sig.harmonics {
                s.push(Target::Reference, i, h);
            }
        }
        if let Some(d) = &plant.disturbance {
            s.has_dist = true;
            s.dist_start = d.start;
            s.dist_scale = d.scale;
            for (i, (_, hs)) in d.channels().iter().enumerate() {
                for h in hs.iter() {
                    s.push(Target::Disturbance, i, h);
                }
            }
        }
        if let Some(p) = &plant.perturbation {
            s.has_pert = true;
            s.pert_start = p.start;
            for (i, (_, hs)) in p.channels().iter().enumerate() {
                for h in hs.iter() {
                    s.push(Target::Alpha, i, h);
                }
            }
        }
        for terms in [&mut s.reference_terms, &mut s.disturbance_terms, &mut s.alpha_terms] {
            terms.sort(s.n_osc);
        }
        Ok(s)
    }

    fn push(&mut self, target: Target, index: usize, h: &Harmonic) {
        let key = (h.frequency, h.phase);
        let osc = match self.osc[..self.n_osc]
            .iter()
            .position(|o| o.0.to_bits() == key.0.to_bits() && o.1.to_bits() == key.1.to_bits())
        {
            Some(i) => i,
            None => {
                self.osc[self.n_osc] = key;
                self.n_osc += 1;
                self.n_osc - 1
            }
        };
        let (terms, feed) = match target {
            Target::Reference => (&mut self.reference_terms, 0),
            Target::Disturbance => (&mut self.disturbance_terms, 1),
            Target::Alpha => (&mut self.alpha_terms, 2),
        };
        self.feeds[osc][feed] = true;
        terms.terms[terms.len] = Term {
            osc: osc as u8,
            index: index as u8,
            amplitude: h.amplitude,
            cos: h.wave == Wave::Cos,
        };
        terms.len += 1;
    }

    /// The inputs at `t`.
    #[inline]
    pub fn at(&self, t: f64) -> TimeSample {
        let dist_on = self.has_dist && t >= self.dist_start;
        let pert_on = self.has_pert && t >= self.pert_start;
        let mut pos = [self.offsets[0] + self.rates[0] * t, self.offsets[1] + self.rates[1] * t];
        let mut vel = self.rates;
        let mut acc = [0.0; 2];
        let mut dist = Vector4::zeros();
        let mut alpha = self.alpha;
        for i in 0..self.n_osc {
            let [r, d, p] = self.feeds[i];
            let (d, p) = (d && dist_on, p && pert_on);
            if !(r || d || p) {
                continue;
            }
            let (w, phi) = self.osc[i];
            let (s, c) = crate::sin_cos(w * t + phi);
            for term in self.reference_terms.of(i) {
                let (val, der, curv) = crate::sim::signal::term_derivatives(term.amplitude, w, term.cos, s, c);
                let k = term.index as usize;
                pos[k] += val;
                vel[k] += der;
                acc[k] += curv;
            }
            if d {
                for term in self.disturbance_terms.of(i) {
                    dist[term.index as usize] += self.dist_scale * term.value(s, c);
                }
            }
            if p {
                for term in self.alpha_terms.of(i) {
                    if (term.index as usize) < N_ALPHA {
                        alpha[term.index as usize] += term.value(s, c);
                    }
                }
            }
        }
        // The parameter steps after the harmonics, as the general loop adds them.
        crate::sim::simulate::add_steps(alpha.as_mut_slice(), &self.steps, t);
        let [wr, wl] = self.wheel_rates;
        TimeSample {
            reference: ReferenceSample {
                eta: Vector4::new(wr * t, wl * t, pos[0], pos[1]),
                v: Vector4::new(wr, wl, vel[0], vel[1]),
                a: Vector4::new(0.0, 0.0, acc[0], acc[1]),
            },
            dist,
            alpha,
        }
    }
}
