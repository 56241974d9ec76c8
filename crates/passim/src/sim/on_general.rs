//! A paper-model run on the general loop: for a controller whose state the fixed-size loop
//! cannot hold (the neural controllers, [`crate::Controller::general`]),
//! [`crate::Simulation::run`] builds the same run as a [`DynSimulation`] (the same plant,
//! reference, initial state and settings; the general loop reproduces the fixed-size one on
//! the paper's models, `tests/general_loop.rs`) and passes its records and step points on
//! as [`Record`]s and [`StepPoint`]s, so that every reader of a paper run (the CSV, the
//! metrics, the figures) reads it unchanged.

use crate::sim::simulate::{DivergenceReason, Outcome, Status};
use crate::{
    Alpha, Controller, Diagnostics, DynController, DynInitial, DynObserver, DynPlant, DynRecord, DynReference,
    DynSimulation, DynStepPoint, Method, Observer, Record, Simulation, StepPoint, Vector4, Vector5,
};

/// Passes the general loop's records on to a paper run's observer.
struct Paper<'o, O> {
    inner: &'o mut O,
}

fn v4(v: &[f64]) -> Vector4 {
    Vector4::from_column_slice(&v[..4])
}

impl<O: Observer> DynObserver for Paper<'_, O> {
    fn observe(&mut self, r: &DynRecord) {
        // The general loop's q is [x, y, θ, η…]; the paper's [x, y, θ, θ1, θ2].
        let record = Record {
            t: r.t,
            q: Vector5::new(r.q[0], r.q[1], r.q[2], r.q[5], r.q[6]),
            eta: v4(r.eta.as_slice()),
            eta_d: v4(r.eta_d.as_slice()),
            v: v4(r.v.as_slice()),
            v_d: v4(r.v_d.as_slice()),
            tau: v4(r.tau.as_slice()),
            tau_cmd: r.tau_cmd.as_ref().map(|c| v4(c.as_slice())),
            tau_dist: v4(r.tau_dist.as_slice()),
            alpha: Alpha::from_column_slice(r.alpha.as_slice()),
            diagnostics: Diagnostics {
                s: r.s.as_ref().map(|s| v4(s.as_slice())),
                alpha_hat: r.alpha_hat.as_ref().map(|a| Alpha::from_column_slice(a.as_slice())),
                tau_hat: r.tau_hat.as_ref().map(|a| v4(a.as_slice())),
                rbf_weight_norm: r.rbf_weight_norm,
                rbf_tau: r.rbf_tau.as_ref().map(|a| v4(a.as_slice())),
                task: r.task,
            },
            lyapunov: r.lyapunov,
            effort: r.effort,
        };
        self.inner.observe(&record);
    }

    fn observe_step(&mut self, p: &DynStepPoint<'_>) {
        self.inner.observe_step(&StepPoint {
            t: p.t,
            error: v4(p.error),
            effort: p.effort,
        });
    }
}

impl<C: Controller> Simulation<'_, C> {
    /// This run with `controller` (this run's controller on the general loop) on the
    /// general loop, its records sent to `observer`.
    pub(crate) fn run_on_general<O: Observer>(&self, controller: &DynController, observer: &mut O) -> Outcome {
        let plant = DynPlant::from_paper(self.plant);
        let reference = DynReference::from_paper(self.reference);
        let mut settings = self.settings;
        // As the fixed-size loop: the adaptive integrator runs continuous-time control.
        if let Method::Dopri5(_) = settings.method {
            settings.sample_period = None;
        }
        let sim = DynSimulation {
            plant: &plant,
            nominal: self.nominal,
            reference: &reference,
            controller,
            initial: DynInitial::from_paper(&self.initial),
            settings,
        };
        // Every list of a paper run has its four (or N_ALPHA) entries, and a sample period
        // goes with RK4 only: the general loop's checks hold.
        sim.run(&mut Paper { inner: observer }).unwrap_or(Outcome {
            status: Status::Diverged {
                t: 0.0,
                reason: DivergenceReason::NonFinite,
            },
            steps: 0,
        })
    }
}
