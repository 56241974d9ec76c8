//! The robot's symmetry: the reduced dynamics do not depend on the base pose
//! `(x, y, θ)`, only on the arm angles and the rates.

use approx::assert_relative_eq;
use passim::{MobileManipulator, ModelKind, Parameters, Vector4, Vector5};
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]
    #[test]
    fn reduced_dynamics_are_invariant_under_base_motion(
        pose in prop::array::uniform3(-5.0f64..5.0),
        arm in prop::array::uniform2(-3.2f64..3.2),
        v in prop::array::uniform4(-4.0f64..4.0),
        vr in prop::array::uniform4(-4.0f64..4.0),
        a in prop::array::uniform4(-4.0f64..4.0),
        rigid in any::<bool>(),
    ) {
        let p = Parameters { i_2a: 0.03, ..Parameters::default() };
        let kind = if rigid { ModelKind::Rigid } else { ModelKind::Paper };
        let robot = MobileManipulator::new(kind, p.geometry());
        let q = Vector5::new(pose[0], pose[1], pose[2], arm[0], arm[1]);
        let q0 = Vector5::new(0.0, 0.0, 0.0, arm[0], arm[1]);
        let v = Vector4::from(v);
        let (vr, a) = (Vector4::from(vr), Vector4::from(a));
        // The reference implementation works in world coordinates, where θ enters M and S.
        let r1 = robot.reduced_reference(&q, &v, &p.alpha());
        let r0 = robot.reduced_reference(&q0, &v, &p.alpha());
        assert_relative_eq!(r1.d, r0.d, epsilon = 1e-11, max_relative = 1e-11);
        assert_relative_eq!(r1.f, r0.f, epsilon = 1e-11, max_relative = 1e-11);
        assert_relative_eq!(r1.n, r0.n, epsilon = 1e-11, max_relative = 1e-11);
        let y1 = robot.regressor_reference(&q, &v, &vr, &a);
        let y0 = robot.regressor_reference(&q0, &v, &vr, &a);
        assert_relative_eq!(y1, y0, epsilon = 1e-10, max_relative = 1e-10);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]
    /// The generated closed form agrees with the row-based reference implementation.
    #[test]
    fn closed_form_matches_the_reference_implementation(
        q in prop::array::uniform5(-3.2f64..3.2),
        v in prop::array::uniform4(-4.0f64..4.0),
        vr in prop::array::uniform4(-4.0f64..4.0),
        a in prop::array::uniform4(-4.0f64..4.0),
        scale in prop::array::uniform7(0.3f64..3.0),
        geo in prop::array::uniform5(0.5f64..2.0),
        rigid in any::<bool>(),
    ) {
        let base = Parameters::default();
        let mut p = base;
        p.m_p *= scale[0]; p.m_1 *= scale[1]; p.m_2 *= scale[2];
        p.i_p *= scale[3]; p.i_1 *= scale[4]; p.i_2 *= scale[5]; p.i_2a = 0.02 * scale[6];
        p.r *= geo[0]; p.d *= geo[1]; p.l1 *= geo[2]; p.l2 *= geo[3]; p.g *= geo[4];
        let kind = if rigid { ModelKind::Rigid } else { ModelKind::Paper };
        let robot = MobileManipulator::new(kind, p.geometry());
        let q = Vector5::from(q);
        let (v, vr, a) = (Vector4::from(v), Vector4::from(vr), Vector4::from(a));
        let fast = robot.reduced(&q, &v, &p.alpha());
        let slow = robot.reduced_reference(&q, &v, &p.alpha());
        assert_relative_eq!(fast.d, slow.d, epsilon = 1e-11, max_relative = 1e-11);
        assert_relative_eq!(fast.f, slow.f, epsilon = 1e-11, max_relative = 1e-11);
        assert_relative_eq!(fast.n, slow.n, epsilon = 1e-11, max_relative = 1e-11);
        assert_relative_eq!(
            robot.regressor(&q, &v, &vr, &a),
            robot.regressor_reference(&q, &v, &vr, &a),
            epsilon = 1e-10,
            max_relative = 1e-10
        );
        let trig = passim::model::ArmTrig::of(&q);
        let (d, h) = robot.mass_and_bias(&trig, &v, &p.alpha());
        assert_relative_eq!(d, slow.d, epsilon = 1e-11, max_relative = 1e-11);
        assert_relative_eq!(h, slow.f * v + slow.n, epsilon = 1e-10, max_relative = 1e-10);
        let id = robot.inverse_dynamics(&trig, &p.alpha(), &v, &vr, &a);
        assert_relative_eq!(id, slow.d * a + slow.f * vr + slow.n, epsilon = 1e-10, max_relative = 1e-10);
    }
}
