//! The general closed loop with the adaptive Dormand–Prince 5(4) integrator
//! ([`crate::integrate::dopri5_slices`], the tableau and step control of the paper loop's
//! `dopri5`): the same stages as the RK4 loop, continuous-time controllers only (a held
//! controller output needs RK4's step grid). Output records come from the dense output at
//! every output time, step points at every accepted step; a fault (a bound crossed, a
//! non-finite state, a singular inertia, the step size underflowing) ends the run as a
//! [`Status::Diverged`], as in the paper loop.

use nalgebra::allocator::Allocator;
use nalgebra::DefaultAllocator;

use super::{DynObserver, DynSimulation, DynStepPoint, RhsFault, Work};
use crate::sim::integrate::{dopri5_slices, Dopri5Buffers, Dopri5Settings, Dopri5Stop, Dopri5System};
use crate::sim::simulate::{DivergenceReason, Outcome, Status};
use crate::RobotModel;

/// The loop seen by the integrator: its buffers, the observer and the first fault.
struct Adaptive<'s, 'a, M: RobotModel, O>
where
    DefaultAllocator:
        Allocator<M::N> + Allocator<M::P> + Allocator<M::N, M::N> + Allocator<M::N, M::P> + Allocator<M::P, M::N>,
{
    sim: &'s DynSimulation<'a, M>,
    work: Work<M>,
    observer: &'s mut O,
    /// Where the run diverged and why (a bound crossed or a non-finite record).
    fault: Option<(f64, DivergenceReason)>,
    /// Why the right-hand side could not be evaluated.
    rhs_fault: Option<RhsFault>,
}

impl<M: RobotModel, O: DynObserver> Dopri5System for Adaptive<'_, '_, M, O>
where
    DefaultAllocator:
        Allocator<M::N> + Allocator<M::P> + Allocator<M::N, M::N> + Allocator<M::N, M::P> + Allocator<M::P, M::N>,
{
    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> bool {
        match self.sim.rhs(t, x, dx, false, &mut self.work) {
            Ok(()) => true,
            Err(f) => {
                self.rhs_fault = Some(f);
                false
            }
        }
    }

    fn output(&mut self, t: f64, x: &[f64]) -> bool {
        let sim = self.sim;
        let robot = &sim.plant.robot;
        let rates = robot.wheel_rates(sim.reference.base.speed, sim.reference.base.yaw_rate);
        sim.inputs(t, rates, &mut self.work.sample);
        if let Some(r) = sim.fault(x, &self.work) {
            self.fault = Some((t, r));
            return false;
        }
        sim.fill_record(t, x, false, &mut self.work);
        if !self.work.record.is_finite() {
            self.fault = Some((t, DivergenceReason::NonFinite));
            return false;
        }
        self.observer.observe(&self.work.record);
        true
    }

    fn step(&mut self, t: f64, x: &[f64]) -> bool {
        let sim = self.sim;
        let robot = &sim.plant.robot;
        let rates = robot.wheel_rates(sim.reference.base.speed, sim.reference.base.yaw_rate);
        sim.inputs(t, rates, &mut self.work.sample);
        if let Some(r) = sim.fault(x, &self.work) {
            self.fault = Some((t, r));
            return false;
        }
        sim.step_error(x, &mut self.work);
        let n = sim.n();
        self.observer.observe_step(&DynStepPoint {
            t,
            error: &self.work.error,
            effort: x[2 + 2 * n],
            eta: &x[2..2 + n],
            v: &x[2 + n..2 + 2 * n],
            eta_d: self.work.sample.eta_d.as_slice(),
            v_d: self.work.sample.v_d.as_slice(),
        });
        true
    }
}

impl<M: RobotModel> DynSimulation<'_, M>
where
    DefaultAllocator:
        Allocator<M::N> + Allocator<M::P> + Allocator<M::N, M::N> + Allocator<M::N, M::P> + Allocator<M::P, M::N>,
{
    /// Runs to the horizon with Dormand–Prince 5(4) (the parts already checked); steps
    /// never cross a time where an input switches on. Allocates only the run's buffers,
    /// before the first step.
    pub(super) fn run_dopri5<O: DynObserver>(&self, settings: &Dopri5Settings, observer: &mut O) -> Outcome {
        let st = &self.settings;
        let x0 = self.initial_state();
        let breakpoints: Vec<f64> = self
            .breakpoints()
            .map(|b| if b.is_finite() { b } else { f64::INFINITY })
            .collect();
        let mut buffers = Dopri5Buffers::new(x0.len());
        let mut sys = Adaptive {
            sim: self,
            work: self.work(),
            observer,
            fault: None,
            rhs_fault: None,
        };
        let res = dopri5_slices(
            &mut sys,
            0.0,
            x0.as_slice(),
            st.horizon,
            st.output_interval,
            &breakpoints,
            settings,
            &mut buffers,
        );
        match res {
            Ok(stats) => Outcome {
                status: Status::Completed,
                steps: stats.accepted,
            },
            Err((stop, stats)) => {
                let t = match stop {
                    Dopri5Stop::Failed { t } | Dopri5Stop::Stopped { t } | Dopri5Stop::TooManySteps { t } => t,
                };
                let (t, reason) = match (sys.fault, sys.rhs_fault, stop) {
                    (Some(f), _, _) => f,
                    (None, Some(RhsFault::Singular), Dopri5Stop::Failed { .. }) => {
                        (t, DivergenceReason::SingularInertia)
                    }
                    (None, Some(RhsFault::NonFinite), Dopri5Stop::Failed { .. }) => (t, DivergenceReason::NonFinite),
                    _ => (t, DivergenceReason::StepSizeUnderflow),
                };
                Outcome {
                    status: Status::Diverged { t, reason },
                    steps: stats.accepted,
                }
            }
        }
    }
}
