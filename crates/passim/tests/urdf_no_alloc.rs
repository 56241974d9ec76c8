//! The URDF path's evaluations allocate nothing once the workspace exists: a counting
//! global allocator around `dynamics`, `forward_dynamics`, `inverse_dynamics` and
//! `regressor` on TIAGo, around frame kinematics (TIAGo and `paper`), around the control
//! laws, and around whole runs of the general closed loop (which allocates its buffers
//! once, so a longer run allocates no more).
#![allow(unsafe_code)]

use std::path::PathBuf;

use passim::control::laws::{self, Adaptation, LawBuffers, Tracking};
use passim::model::urdf;
use passim::model::urdf::UrdfOptions;
use passim::nalgebra::DVector;
use passim::sim::{
    BaseReference, DynInitial, DynPlant, DynReference, DynStepPoint, Harmonic, JointDisturbance, ParameterStep, Signal,
    Wave,
};
use passim::{
    DynController, DynObserver, DynRecord, DynSimulation, Method, RobotModel, SimulationSettings, Status, UrdfRobot,
};

#[path = "support/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::allocations_during;

#[test]
fn urdf_evaluations_do_not_allocate() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../robots/tiago/tiago.urdf");
    let robot = urdf::load(&path, &UrdfOptions::default()).unwrap();
    let mut ws = robot.workspace();
    let q: Vec<f64> = (0..robot.nq()).map(|i| 0.1 * i as f64).collect();
    let v: Vec<f64> = (0..robot.n()).map(|i| 0.05 * i as f64 - 0.3).collect();
    let tau = vec![0.5; robot.n()];
    let (count, acc) = allocations_during(|| {
        let mut acc = 0.0;
        for _ in 0..10 {
            acc += robot.dynamics(&mut ws, &q, &v).h[0];
            acc += robot.forward_dynamics(&mut ws, &q, &v, &tau).unwrap()[0];
            acc += robot.inverse_dynamics(&mut ws, &q, &v, &v, &tau)[0];
            acc += robot.regressor(&mut ws, &q, &v, &v, &tau)[(0, 0)];
            acc += robot.coriolis(&mut ws, &q, &v)[(0, 0)];
            acc += robot.kinetic_energy(&mut ws, &q, &v) + robot.potential_energy(&mut ws, &q);
        }
        acc
    });
    assert!(acc.is_finite());
    assert_eq!(count, 0, "allocations during evaluation");
}

#[test]
fn control_laws_on_a_urdf_robot_do_not_allocate() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../robots/tiago/tiago.urdf");
    let robot = urdf::load(&path, &UrdfOptions::default()).unwrap();
    let n = robot.n();
    let eta = DVector::from_fn(n, |i, _| 0.1 * i as f64);
    let v = DVector::from_fn(n, |i, _| 0.05 * i as f64 - 0.3);
    let eta_d = DVector::from_element(n, 0.2);
    let (v_d, a_d) = (DVector::from_element(n, 0.1), DVector::from_element(n, -0.1));
    let mut pose = robot.empty_pose();
    let mut b = LawBuffers::new(&robot);
    let mut tau = DVector::zeros(n);
    let nominal = robot.parameters();
    // A plant with other parameters: the workspace reloads them without allocating.
    let mut other = nominal.clone();
    other[nominal.len() - 10] += 1.5;
    let gains = vec![2.0; n];
    let gamma_alpha = vec![0.5; nominal.len()];
    let adapt = Adaptation {
        gamma_alpha: &gamma_alpha,
        gamma_d: &gains,
        parameters: true,
        disturbance: true,
    };
    let z: Vec<f64> = nominal.iter().copied().chain(std::iter::repeat_n(0.0, n)).collect();
    let mut z_dot = vec![0.0; z.len()];
    let mut vdot = DVector::zeros(n);
    let (count, acc) = allocations_during(|| {
        let mut acc = 0.0;
        for k in 0..10 {
            robot.set_pose(&[0.1, 0.2, 0.3], &eta, &mut pose);
            let u = Tracking::<UrdfRobot> {
                pose: &pose,
                eta: &eta,
                v: &v,
                eta_d: &eta_d,
                v_d: &v_d,
                a_d: &a_d,
            };
            laws::pid(&gains, &gains, &gains, &u, &z, &mut z_dot, &mut tau);
            acc += tau[0];
            laws::pbc(&robot, &gains, &gains, &nominal, &u, &mut b, &mut tau);
            acc += tau[0] + laws::lyapunov_base(&robot, &gains, &gains, &nominal, &u, &mut b);
            laws::computed_torque(&robot, &gains, &gains, &nominal, &u, &mut b, &mut tau);
            acc += tau[0];
            laws::apbc(&robot, &gains, &gains, &adapt, &u, &z, &mut z_dot, &mut b, &mut tau);
            acc += tau[0] + z_dot[0];
            let alpha = if k % 2 == 0 { &other } else { &nominal };
            RobotModel::forward_dynamics(&robot, &mut b.model, &pose, alpha, &v, &tau, &mut vdot).unwrap();
            acc += vdot[0];
        }
        acc
    });
    assert!(acc.is_finite());
    assert_eq!(count, 0, "allocations in the control laws");
}

/// Allocations of a whole general-loop run of `controller` on TIAGo with `steps` RK4
/// steps (an output record and a step point at every step, a payload switching on inside
/// the run, external torques, sampled control when `sample_period` is set; with `realism`
/// also limited actuators, friction and, with sampled control, noisy quantized delayed
/// sensors).
fn run_allocations(
    robot: &UrdfRobot,
    controller: &DynController,
    steps: usize,
    sample_period: Option<f64>,
    realism: bool,
) -> usize {
    run_allocations_with(robot, controller, steps, sample_period, realism, Method::Rk4)
}

/// [`run_allocations`] with integration method `method`.
fn run_allocations_with(
    robot: &UrdfRobot,
    controller: &DynController,
    steps: usize,
    sample_period: Option<f64>,
    realism: bool,
    method: Method,
) -> usize {
    let n = robot.n();
    let p = robot.n_params();
    let mut delta = vec![0.0; p];
    delta[p - 10] = 1.5;
    let plant = DynPlant {
        robot: robot.clone(),
        alpha: robot.parameters(),
        disturbance: Some(JointDisturbance {
            start: 0.0,
            scale: 1.0,
            channels: (0..n)
                .map(|_| {
                    vec![Harmonic {
                        amplitude: 0.001,
                        frequency: 2.0,
                        phase: 0.0,
                        wave: Wave::Sin,
                    }]
                })
                .collect(),
        }),
        perturbation: None,
        steps: vec![ParameterStep { start: 0.002, delta }],
        actuators: realism.then(|| passim::sim::Actuators {
            limit: vec![1.0; n],
            rate_limit: sample_period.map(|_| vec![100.0; n]),
        }),
        friction: realism.then(|| passim::sim::Friction {
            viscous: vec![0.01; n],
            coulomb: vec![0.01; n],
            smoothing: vec![0.1; n],
        }),
        sensors: (realism && sample_period.is_some()).then(|| passim::sim::Sensors {
            seed: 3,
            noise_eta: vec![1e-4; n],
            noise_v: vec![1e-3; n],
            counts_per_rev: Some(vec![4096.0; n]),
            delay_samples: 2,
            velocity_filter: Some(0.01),
        }),
        stops: realism.then(|| passim::sim::JointStops {
            lower: robot.limits().iter().map(|l| l.lower).collect(),
            upper: robot.limits().iter().map(|l| l.upper).collect(),
            stiffness: vec![1e3; n],
            damping: vec![1.0; n],
        }),
    };
    let reference = DynReference {
        base: BaseReference {
            speed: 0.2,
            yaw_rate: 0.3,
            heading0: 0.0,
        },
        joints: (2..n)
            .map(|i| Signal {
                offset: 0.1,
                rate: 0.0,
                harmonics: vec![Harmonic {
                    amplitude: 0.2,
                    frequency: 1.0 + 0.1 * i as f64,
                    phase: 0.0,
                    wave: Wave::Sin,
                }],
            })
            .collect(),
    };
    let sim = DynSimulation {
        plant: &plant,
        nominal: robot.parameters(),
        reference: &reference,
        controller,
        initial: DynInitial {
            base: [0.0; 3],
            eta: vec![0.1; n],
            v: vec![0.0; n],
        },
        settings: SimulationSettings {
            horizon: steps as f64 * 0.001,
            step: 0.001,
            method,
            output_interval: 0.001,
            sample_period,
            divergence_bound: 1e6,
        },
    };
    struct Sum(f64);
    impl DynObserver for Sum {
        fn observe(&mut self, r: &DynRecord) {
            self.0 += r.tau[0] + r.lyapunov.unwrap_or(0.0);
        }
        fn observe_step(&mut self, p: &DynStepPoint<'_>) {
            self.0 += p.error[2];
        }
    }
    let mut sum = Sum(0.0);
    let (count, outcome) = allocations_during(|| sim.run(&mut sum));
    let outcome = outcome.unwrap();
    assert_eq!(
        outcome.status,
        Status::Completed,
        "{} {outcome:?} {sample_period:?} {realism}",
        controller.name()
    );
    assert!(sum.0.is_finite());
    count
}

#[test]
fn the_general_loop_allocates_only_its_buffers_on_a_urdf_robot() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../robots/tiago/tiago.urdf");
    let robot = urdf::load(&path, &UrdfOptions::default()).unwrap();
    let (n, p) = (robot.n(), robot.n_params());
    // The task-space controllers' task: TIAGo's tool point on a circle through its start
    // (the runs start at η = 0.1).
    let p0 = {
        let mut fw = passim::model::Frames::frame_workspace(&robot);
        let mut q0 = vec![0.1; robot.nq()];
        q0[..3].fill(0.0);
        passim::model::Frames::frame(&robot, &mut fw, &q0, &vec![0.0; robot.n()], "arm_tool_link")
            .unwrap()
            .position
    };
    let task = || passim::control::TaskGains {
        frame: "arm_tool_link".into(),
        reference: passim::sim::TaskReference::Circle(passim::sim::CircleReference {
            centre: [p0[0], p0[1], p0[2] - 0.1],
            radius: 0.1,
            ..passim::sim::CircleReference::default()
        }),
        lambda: 5.0,
        damping: 0.01,
        orientation: None,
    };
    // The same task holding a constant orientation too (a 6-D task).
    let oriented = || passim::control::TaskGains {
        orientation: Some(passim::control::OrientationTask {
            rotation: passim::control::rpy_rotation([0.0, 0.3, 0.0]),
            lambda: 2.0,
        }),
        ..task()
    };
    // Gains scaled by each joint's inertia (TIAGo's wrist is 1e4 times lighter than its
    // torso: one gain for all would make the loop too stiff for a 1-ms step).
    let mut ws = robot.workspace();
    let mut q = vec![0.0; robot.nq()];
    q[3..].fill(0.1);
    let inertia: Vec<f64> = (0..n)
        .map(|i| robot.dynamics(&mut ws, &q, &vec![0.0; n]).d[(i, i)])
        .collect();
    let g = |v: f64| inertia.iter().map(|i| i * v).collect::<Vec<_>>();
    let controllers = [
        DynController::Pid {
            kp: g(50.0),
            ki: g(5.0),
            kd: g(10.0),
        },
        DynController::Pbc {
            gamma: vec![5.0; n],
            kd1: g(10.0),
        },
        DynController::Apbc {
            gamma: vec![5.0; n],
            kd1: g(10.0),
            // The last body's parameters adapt (as for a payload); the others keep theirs.
            gamma_alpha: (0..p).map(|k| if k >= p - 10 { 1e-3 } else { 0.0 }).collect(),
            gamma_d: vec![1.0; n],
            adapt_parameters: true,
            adapt_disturbance: true,
            robust: None,
        },
        DynController::Apbc {
            gamma: vec![5.0; n],
            kd1: g(10.0),
            gamma_alpha: (0..p).map(|k| if k >= p - 10 { 1e-3 } else { 0.0 }).collect(),
            gamma_d: vec![1.0; n],
            adapt_parameters: true,
            adapt_disturbance: true,
            robust: Some(passim::control::Robust::Sigma { sigma: 0.1 }),
        },
        DynController::ComputedTorque {
            kp: vec![25.0; n],
            kd: vec![10.0; n],
        },
        DynController::TaskPbc {
            task: task(),
            gamma: vec![5.0; n],
            kd1: g(10.0),
        },
        DynController::TaskApbc {
            task: task(),
            gamma: vec![5.0; n],
            kd1: g(10.0),
            gamma_alpha: (0..p).map(|k| if k >= p - 10 { 1e-3 } else { 0.0 }).collect(),
            gamma_d: vec![1.0; n],
            adapt_parameters: true,
            adapt_disturbance: true,
            robust: Some(passim::control::Robust::EMod { sigma: 0.1 }),
        },
        DynController::TaskPbc {
            task: oriented(),
            gamma: vec![5.0; n],
            kd1: g(10.0),
        },
        DynController::TaskKinematic {
            task: oriented(),
            gamma: vec![5.0; n],
            kp: g(50.0),
            kd: g(10.0),
            gravity: true,
        },
    ];
    for c in &controllers {
        for (period, realism) in [(None, false), (Some(0.002), false), (None, true), (Some(0.002), true)] {
            let short = run_allocations(&robot, c, 4, period, realism);
            let long = run_allocations(&robot, c, 40, period, realism);
            assert!(short > 0, "the run's buffers are counted");
            assert_eq!(
                long,
                short,
                "{} (sample period {period:?}, realism {realism}): allocations grow with the steps",
                c.name()
            );
        }
    }
}

#[test]
fn the_general_loop_with_dopri5_allocates_only_its_buffers() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../robots/tiago/tiago.urdf");
    let robot = urdf::load(&path, &UrdfOptions::default()).unwrap();
    let (n, p) = (robot.n(), robot.n_params());
    let c = DynController::Apbc {
        gamma: vec![5.0; n],
        kd1: vec![0.01; n],
        gamma_alpha: (0..p).map(|k| if k >= p - 10 { 1e-3 } else { 0.0 }).collect(),
        gamma_d: vec![1.0; n],
        adapt_parameters: true,
        adapt_disturbance: true,
        robust: None,
    };
    let method = Method::Dopri5(passim::sim::integrate::Dopri5Settings {
        rtol: 1e-6,
        atol: 1e-9,
        ..Default::default()
    });
    for realism in [false, true] {
        let short = run_allocations_with(&robot, &c, 4, None, realism, method);
        let long = run_allocations_with(&robot, &c, 40, None, realism, method);
        assert!(short > 0, "the run's buffers are counted");
        assert_eq!(
            long, short,
            "dopri5 (realism {realism}): allocations grow with the horizon"
        );
    }
}

#[test]
fn frame_kinematics_do_not_allocate() {
    use passim::model::Frames;
    use passim::{MobileManipulator, ModelKind, Parameters};
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../robots/tiago/tiago.urdf");
    let robot = urdf::load(&path, &UrdfOptions::default()).unwrap();
    let mut ws = robot.frame_workspace();
    let q: Vec<f64> = (0..robot.nq()).map(|i| 0.1 * i as f64).collect();
    let v: Vec<f64> = (0..robot.n()).map(|i| 0.05 * i as f64 - 0.3).collect();
    let paper = MobileManipulator::new(ModelKind::Paper, Parameters::default().geometry());
    let mut wp = paper.frame_workspace();
    let (qp, vp) = ([0.1, 0.2, 0.3, 0.4, 0.5], [0.5, -0.4, 0.3, 0.2]);
    let (count, acc) = allocations_during(|| {
        let mut acc = 0.0;
        for _ in 0..10 {
            let f = robot.frame(&mut ws, &q, &v, "arm_tool_link").unwrap();
            acc += f.position.x + f.jacobian[(0, 0)] + f.bias[0];
            let f = paper.frame(&mut wp, &qp, &vp, "end_effector").unwrap();
            acc += f.position.x + f.jacobian[(0, 0)] + f.bias[0];
        }
        acc
    });
    assert!(acc.is_finite());
    assert_eq!(count, 0, "allocations during frame kinematics");
}
