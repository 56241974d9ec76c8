//! The URDF path on the paper's robot: `robots/paper-rigid.urdf` (and the same robot
//! written for random parameters) gives the `rigid` model's `D`, `F`, `N`, `h = F v + N`,
//! `v̇` and regressor products `Y α = D v̇_r + F v_r + N` to 1e-12 at random states.

use std::f64::consts::PI;
use std::path::PathBuf;

use passim::model::urdf;
use passim::model::urdf::UrdfOptions;
use passim::{MobileManipulator, ModelKind, Parameters, UrdfRobot, Vector4, Vector5};
use proptest::array::{uniform4, uniform5, uniform6};
use proptest::prelude::*;

const TOL: f64 = 1e-12;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The `rigid` robot with parameters `p` as URDF text (the layout of
/// `robots/paper-rigid.urdf`).
fn rigid_urdf(p: &Parameters) -> String {
    format!(
        r#"<robot name="paper-rigid">
  <link name="base"><inertial><mass value="{mp}"/>
    <inertia ixx="{ip}" ixy="0" ixz="0" iyy="{ip}" iyz="0" izz="{ip}"/></inertial></link>
  <link name="wheel_right"/>
  <link name="wheel_left"/>
  <link name="link1"><inertial><origin xyz="0 0 {hl1}"/><mass value="{m1}"/>
    <inertia ixx="{i1}" ixy="0" ixz="0" iyy="{i1}" iyz="0" izz="{i1}"/></inertial></link>
  <link name="link2"><inertial><origin xyz="{hl2} 0 0"/><mass value="{m2}"/>
    <inertia ixx="{i2a}" ixy="0" ixz="0" iyy="{i2}" iyz="0" izz="{i2}"/></inertial></link>
  <joint name="wheel_right_joint" type="continuous"><parent link="base"/><child link="wheel_right"/>
    <origin xyz="0 -{d} {r}"/><axis xyz="0 1 0"/></joint>
  <joint name="wheel_left_joint" type="continuous"><parent link="base"/><child link="wheel_left"/>
    <origin xyz="0 {d} {r}"/><axis xyz="0 1 0"/></joint>
  <joint name="theta1" type="revolute"><parent link="base"/><child link="link1"/>
    <axis xyz="0 0 1"/><limit lower="-3.2" upper="3.2" effort="100" velocity="10"/></joint>
  <joint name="theta2" type="revolute"><parent link="link1"/><child link="link2"/>
    <origin xyz="0 0 {l1}"/><axis xyz="0 -1 0"/><limit lower="-3.2" upper="3.2" effort="100" velocity="10"/></joint>
</robot>"#,
        mp = p.m_p,
        ip = p.i_p,
        m1 = p.m_1,
        i1 = p.i_1,
        hl1 = p.l1 / 2.0,
        m2 = p.m_2,
        i2 = p.i_2,
        i2a = p.i_2a,
        hl2 = p.l2 / 2.0,
        d = p.d,
        r = p.r,
        l1 = p.l1,
    )
}

fn options(p: &Parameters) -> UrdfOptions {
    UrdfOptions {
        gravity: p.g,
        ..UrdfOptions::default()
    }
}

fn close(what: &str, got: &[f64], want: &[f64]) -> Result<(), TestCaseError> {
    prop_assert_eq!(got.len(), want.len());
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        prop_assert!(
            (g - w).abs() <= TOL * w.abs().max(1.0),
            "{} entry {}: urdf {} vs rigid {} (diff {:e})",
            what,
            i,
            g,
            w,
            g - w
        );
    }
    Ok(())
}

/// Column-major entries of a 4×4 (D, F) as the URDF path stores them.
fn check_state(
    robot: &UrdfRobot,
    p: &Parameters,
    q: &Vector5,
    v: &Vector4,
    tau: &Vector4,
    vr: &Vector4,
    ar: &Vector4,
) -> Result<(), TestCaseError> {
    let rigid = MobileManipulator::new(ModelKind::Rigid, p.geometry());
    let alpha = p.alpha();
    let red = rigid.reduced_reference(q, v, &alpha);
    // q of the URDF robot: [x, y, θ, φr, φl, θ1, θ2]; wheel angles do not enter.
    let qu = [q[0], q[1], q[2], 0.3, -1.1, q[3], q[4]];
    let mut ws = robot.workspace();
    let out = robot.dynamics(&mut ws, &qu, v.as_slice()).clone();
    close("D", out.d.as_slice(), red.d.as_slice())?;
    close("N", out.n.as_slice(), red.n.as_slice())?;
    let h = red.f * v + red.n;
    close("h", out.h.as_slice(), h.as_slice())?;
    let f = robot.coriolis(&mut ws, &qu, v.as_slice()).clone();
    close("F", f.as_slice(), red.f.as_slice())?;
    let vdot = robot
        .forward_dynamics(&mut ws, &qu, v.as_slice(), tau.as_slice())
        .unwrap()
        .clone();
    let vdot_ref = rigid.forward_dynamics(q, v, &alpha, tau).unwrap();
    close("vdot", vdot.as_slice(), vdot_ref.as_slice())?;
    let id = robot
        .inverse_dynamics(&mut ws, &qu, v.as_slice(), vr.as_slice(), ar.as_slice())
        .clone();
    let id_ref = red.d * ar + red.f * vr + red.n;
    close("D a + F w + N", id.as_slice(), id_ref.as_slice())?;
    let y = robot
        .regressor(&mut ws, &qu, v.as_slice(), vr.as_slice(), ar.as_slice())
        .clone();
    let y_alpha = &y * robot.parameters();
    close("Y α", y_alpha.as_slice(), id_ref.as_slice())?;
    let y_rigid = rigid.regressor_reference(q, v, vr, ar) * alpha;
    close("Y α (rigid regressor)", y_alpha.as_slice(), y_rigid.as_slice())?;
    Ok(())
}

fn configuration() -> impl Strategy<Value = Vector5> {
    uniform5(-1.0f64..1.0).prop_map(|u| Vector5::new(2.0 * u[0], 2.0 * u[1], PI * u[2], PI * u[3], PI * u[4]))
}

fn vector4(a: f64) -> impl Strategy<Value = Vector4> {
    uniform4(-a..a).prop_map(Vector4::from)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn shipped_paper_rigid_urdf_is_the_rigid_model(
        q in configuration(), v in vector4(3.0), tau in vector4(5.0), vr in vector4(3.0), ar in vector4(3.0),
    ) {
        let p = Parameters::default();
        let robot = urdf::load(&repo().join("robots/paper-rigid.urdf"), &options(&p)).unwrap();
        prop_assert_eq!(robot.coordinates(), ["wheel_right_joint", "wheel_left_joint", "theta1", "theta2"]);
        check_state(&robot, &p, &q, &v, &tau, &vr, &ar)?;
    }

    #[test]
    fn paper_robot_with_random_parameters_is_the_rigid_model(
        inertial in uniform6(0.5f64..2.0), i_2a in 0.0f64..0.05, lengths in uniform4(0.7f64..1.5), g in 0.0f64..15.0,
        q in configuration(), v in vector4(3.0), tau in vector4(5.0), vr in vector4(3.0), ar in vector4(3.0),
    ) {
        let mut p = Parameters::default();
        for (name, factor) in ["m_p", "m_1", "m_2", "I_p", "I_1", "I_2"].into_iter().zip(inertial) {
            p.set(name, p.get(name).unwrap() * factor).unwrap();
        }
        p.set("I_2a", i_2a).unwrap();
        for (name, factor) in ["r", "D", "l1", "l2"].into_iter().zip(lengths) {
            p.set(name, p.get(name).unwrap() * factor).unwrap();
        }
        p.set("g", g).unwrap();
        let robot = urdf::parse(&rigid_urdf(&p), "generated.urdf", &options(&p)).unwrap();
        check_state(&robot, &p, &q, &v, &tau, &vr, &ar)?;
    }
}

#[test]
fn template_at_defaults_is_the_shipped_file() {
    let p = Parameters::default();
    let shipped = urdf::load(&repo().join("robots/paper-rigid.urdf"), &options(&p)).unwrap();
    let generated = urdf::parse(&rigid_urdf(&p), "generated.urdf", &options(&p)).unwrap();
    assert_eq!(shipped.parameters(), generated.parameters());
    assert_eq!(shipped.wheels, generated.wheels);
    assert_eq!(shipped.wheels.radius, 0.1);
}

/// A payload on the `rigid` model (its change of α, `passim::study::Payload`) and the same
/// point mass added to the body of `robots/paper-rigid.urdf` (the URDF path, checked
/// against Pinocchio) give the same `D`, `h` and `N` to 1e-12: on the base's and link 1's
/// vertical axis and anywhere on link 2's axis.
fn check_payload(link: &str, point: [f64; 3], mass: f64, q: &Vector5, v: &Vector4) -> Result<(), TestCaseError> {
    let text = std::fs::read_to_string(repo().join("scenarios/paper-rigid.toml")).unwrap();
    let text = format!(
        "{text}\n[[payload]]\nlink = \"{link}\"\nmass = {mass:?}\npoint = [{:?}, {:?}, {:?}]\nstart = 1.0\n",
        point[0], point[1], point[2]
    );
    let mut sc = passim::Scenario::from_toml(&text, "paper-rigid.toml").unwrap();
    sc.runs[0].payload = true;
    let plant = sc.plant(&sc.runs[0]);
    prop_assert_eq!(plant.alpha_at(0.5), plant.alpha, "not attached before its start");
    let alpha = plant.alpha_at(1.0);
    let p = &sc.model.params;
    let rigid = MobileManipulator::new(ModelKind::Rigid, p.geometry());
    let red = rigid.reduced_reference(q, v, &alpha);

    let mut robot = urdf::load(&repo().join("robots/paper-rigid.urdf"), &options(p)).unwrap();
    let mut params = robot.parameters();
    let body = robot.bodies().position(|b| b == link).unwrap();
    let com = passim::model::spatial::Vec3::new(point[0], point[1], point[2]);
    let added = passim::model::spatial::Inertia::from_com(mass, &com, &passim::model::spatial::Mat3::zeros());
    for (k, x) in added.to_params().iter().enumerate() {
        params[10 * body + k] += x;
    }
    robot.set_parameters(params.as_slice()).unwrap();
    let qu = [q[0], q[1], q[2], 0.3, -1.1, q[3], q[4]];
    let mut ws = robot.workspace();
    let out = robot.dynamics(&mut ws, &qu, v.as_slice()).clone();
    close("D", out.d.as_slice(), red.d.as_slice())?;
    close("N", out.n.as_slice(), red.n.as_slice())?;
    close("h", out.h.as_slice(), (red.f * v + red.n).as_slice())?;
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn a_payload_on_the_rigid_model_is_the_point_mass_on_the_urdf_robot(
        q in configuration(), v in vector4(3.0), mass in 0.1f64..3.0, along in -0.5f64..1.5, link in 0usize..3,
    ) {
        let (name, point) = match link {
            0 => ("base", [0.0, 0.0, 0.3 * along]),
            1 => ("link1", [0.0, 0.0, 0.5 * along]),
            _ => ("link2", [0.5 * along, 0.0, 0.0]),
        };
        check_payload(name, point, mass, &q, &v)?;
    }
}
