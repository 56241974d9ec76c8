//! The lane-wise functions against their scalar namesakes, bit for bit.

// Lanes index several arrays in step.
#![allow(clippy::needless_range_loop)]

use proptest::prelude::*;

use super::lane::{sin_cos, LaneGeometry, LaneTrig, Lanes};
use crate::{ArmTrig, Geometry, MobileManipulator, ModelKind, Vector4, N_ALPHA};

// The kernel's source at 4 lanes on the baseline target (the instruction sets' kernels
// are tested through `simulate_runs` in tests/lanes.rs).
use super::portable4 as isa;
const L: usize = isa::L;

fn bits(x: f64) -> u64 {
    x.to_bits()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Lane-wise `sin_cos` has the bits of the scalar one, near zero, at large arguments,
    /// past the reduction range and at NaN.
    #[test]
    fn sin_cos_matches_scalar(xs in proptest::array::uniform4(prop_oneof![
        -10.0f64..10.0, -1e6f64..1e6, -1e-8f64..1e-8, Just(f64::NAN), Just(2e6), Just(-1e300), Just(f64::INFINITY),
        Just(0.0), Just(-0.0), Just(std::f64::consts::FRAC_PI_2), Just(1_647_099.0), Just(1_647_098.999_999)
    ])) {
        let (s, c) = sin_cos(Lanes::<L>(xs));
        for i in 0..L {
            let (s0, c0) = crate::sin_cos(xs[i]);
            prop_assert_eq!(bits(s.lane(i)), bits(s0), "sin {}", xs[i]);
            prop_assert_eq!(bits(c.lane(i)), bits(c0), "cos {}", xs[i]);
        }
    }
}

/// `L` random states: arm angles, rates, reference rates and accelerations, `α`, geometry.
#[derive(Clone, Debug)]
struct Inputs {
    theta: [[f64; 2]; L],
    v: [[f64; 4]; L],
    w: [[f64; 4]; L],
    a: [[f64; 4]; L],
    alpha: [[f64; N_ALPHA]; L],
    geometry: [[f64; 5]; L],
    rhs: [[f64; 4]; L],
}

fn inputs() -> impl Strategy<Value = Inputs> {
    use proptest::array::{uniform2, uniform4, uniform5, uniform7};
    (
        uniform4(uniform2(-10.0f64..10.0)),
        uniform4(uniform4(-20.0f64..20.0)),
        uniform4(uniform4(-20.0f64..20.0)),
        uniform4(uniform4(-50.0f64..50.0)),
        uniform4(uniform7(0.0f64..20.0)),
        uniform4(uniform5(0.05f64..1.0)),
        uniform4(uniform4(-100.0f64..100.0)),
    )
        .prop_map(|(theta, v, w, a, alpha, geometry, rhs)| Inputs {
            theta,
            v,
            w,
            a,
            alpha,
            geometry,
            rhs,
        })
}

fn lanes<const N: usize>(x: &[[f64; N]; L]) -> [Lanes<L>; N] {
    std::array::from_fn(|k| Lanes(std::array::from_fn(|i| x[i][k])))
}

fn geometry(g: [f64; 5]) -> Geometry {
    Geometry {
        r: g[0],
        d: g[1],
        l1: g[2],
        l2: g[3],
        g: 9.81 * g[4],
    }
}

fn same(lane: Lanes<L>, i: usize, scalar: f64, what: &str) -> Result<(), TestCaseError> {
    prop_assert_eq!(
        bits(lane.lane(i)),
        bits(scalar),
        "{} lane {}: {} vs {}",
        what,
        i,
        lane.lane(i),
        scalar
    );
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// The generated lane-wise dynamics, regressor and solve against the scalar functions.
    #[test]
    fn dynamics_match_scalar(x in inputs(), rigid in any::<bool>()) {
        let kind = if rigid { ModelKind::Rigid } else { ModelKind::Paper };
        let model = super::control::LaneModel {
            kind,
            geometry: LaneGeometry::new(x.geometry.map(geometry)),
        };
        let theta = lanes(&x.theta);
        let trig = LaneTrig::new(theta[0], theta[1]);
        let (v, w, a, alpha) = (lanes(&x.v), lanes(&x.w), lanes(&x.a), lanes(&x.alpha));
        let (d, h) = isa::law::mass_and_bias(&model, &trig, &v, &alpha);
        let tau = isa::law::inverse_dynamics(&model, &trig, &alpha, &v, &w, &a);
        let y = isa::law::regressor(&model, &trig, &v, &w, &a);
        let (sol, singular) = isa::solve::solve_spd(&d, &lanes(&x.rhs));
        for i in 0..L {
            let robot = MobileManipulator::new(kind, geometry(x.geometry[i]));
            let st = ArmTrig::new(x.theta[i][0], x.theta[i][1]);
            same(trig.s1, i, st.s1, "s1")?;
            same(trig.c2, i, st.c2, "c2")?;
            let (v0, w0, a0) = (Vector4::from(x.v[i]), Vector4::from(x.w[i]), Vector4::from(x.a[i]));
            let alpha0 = crate::Alpha::from(x.alpha[i]);
            let (d0, h0) = robot.mass_and_bias(&st, &v0, &alpha0);
            for r in 0..4 {
                same(h[r], i, h0[r], "h")?;
                for c in 0..4 {
                    same(d[r][c], i, d0[(r, c)], "D")?;
                }
            }
            let tau0 = robot.inverse_dynamics(&st, &alpha0, &v0, &w0, &a0);
            let y0 = robot.regressor_trig(&st, &v0, &w0, &a0);
            for r in 0..4 {
                same(tau[r], i, tau0[r], "τ")?;
                for k in 0..N_ALPHA {
                    same(y[r][k], i, y0[(r, k)], "Y")?;
                }
            }
            match crate::model::solve_spd(&d0, &Vector4::from(x.rhs[i])) {
                Ok(s0) => {
                    prop_assert!(!singular.lane(i).is_nan());
                    for r in 0..4 {
                        same(sol[r], i, s0[r], "solve")?;
                    }
                }
                Err(_) => prop_assert!(singular.lane(i).is_nan()),
            }
        }
    }

    /// The solve refuses exactly what the scalar solve refuses (singular and indefinite
    /// matrices, NaN and infinity), lane by lane.
    #[test]
    fn solve_refuses_like_scalar(flat in proptest::collection::vec(prop_oneof![
        4 => -1.0f64..1.0, 1 => Just(0.0), 1 => Just(f64::NAN), 1 => Just(f64::INFINITY), 1 => Just(1e-300)
    ], 16 * L), diagonal in 0.0f64..3.0) {
        // Mostly diagonally dominant (positive definite), with bad entries mixed in.
        let m: [[f64; 16]; L] = std::array::from_fn(|i| std::array::from_fn(|k| {
            flat[16 * i + k] + if k % 5 == 0 { diagonal } else { 0.0 }
        }));
        let d: [[Lanes<L>; 4]; 4] = std::array::from_fn(|r| std::array::from_fn(|c| {
            Lanes(std::array::from_fn(|i| m[i][4 * r.max(c) + r.min(c)]))
        }));
        let (_, singular) = isa::solve::solve_spd(&d, &[Lanes::splat(1.0); 4]);
        for i in 0..L {
            let d0 = crate::Matrix4::from_fn(|r, c| m[i][4 * r.max(c) + r.min(c)]);
            let scalar = crate::model::solve_spd(&d0, &Vector4::repeat(1.0));
            prop_assert_eq!(singular.lane(i).is_nan(), scalar.is_err());
        }
    }
}

/// The allow-list covers the shipped scenarios and refuses keys it does not know.
#[test]
fn allow_list_covers_the_scenarios_and_nothing_else() {
    let keys = super::allowed_keys();
    for file in ["paper.toml", "paper-rigid.toml"] {
        let path = format!("{}/../../scenarios/{file}", env!("CARGO_MANIFEST_DIR"));
        let sc = crate::Scenario::from_toml(&std::fs::read_to_string(path).unwrap(), file).unwrap();
        assert_eq!(super::unbatched_keys(&sc), Vec::<String>::new(), "{file}");
    }
    for key in [
        "plant.friction",
        "plant.saturation.tau_max",
        "simulation.noise",
        "run[].controller.projection",
        "reference.theta_1.harmonics[].skew",
        "model.urdf",
    ] {
        assert!(!super::allowed(&keys, key), "{key}");
    }
    assert!(super::allowed(&keys, "metrics.windows[].closed"));
    assert!(super::allowed(&keys, "perturbation.I_2a"));
}
