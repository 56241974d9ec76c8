"""Reference M(q), C(q, qdot) qdot and G(q) of the `rigid` model, computed with Pinocchio.

The robot is built as the kinematic chain of the contract (shared spec, model.md,
"Model rigid"):

  joint 1  prismatic x (world)                     body: none
  joint 2  prismatic y                             body: none
  joint 3  revolute z           (base yaw theta)   body: m_p at (0,0,0), I = diag(0.05, 0.05, I_p)
  joint 4  revolute z           (theta1)           body: m_1 at (0,0,l1/2), I = diag(0.05, 0.05, I_1)
  joint 5  revolute about (0,-1,0), placed at (0,0,l1) in joint 4's frame  (theta2)
                                                   body: m_2 at (l2/2,0,0), I = diag(I_2a, I_2, I_2)

(all inertias about the body's centre of mass, in the joint frame's axes; the Ixx, Iyy
of the base and of link 1 never enter since those bodies only turn about z).
Gravity is (0, 0, -g).  q = [x, y, theta, theta1, theta2] is Pinocchio's configuration
vector as is (nq = nv = 5), and qdot is Pinocchio's velocity vector.

Writes crates/passim/tests/data/rigid_pinocchio.json.
Run: python references/pinocchio_rigid.py
"""

import os
import sys

import numpy as np
import pinocchio as pin

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cases as common  # noqa: E402

SEED = 20240611
UNUSED_AXIS_INERTIA = 0.05  # Ixx = Iyy of the base and of link 1: irrelevant, any value


def build_model(p):
    """Pinocchio model of the rigid mobile manipulator for parameter dict p."""
    model = pin.Model()
    model.name = "passim_rigid"
    eye = pin.SE3.Identity()
    j_x = model.addJoint(0, pin.JointModelPX(), eye, "x")
    j_y = model.addJoint(j_x, pin.JointModelPY(), eye, "y")
    j_th = model.addJoint(j_y, pin.JointModelRZ(), eye, "theta")
    model.appendBodyToJoint(
        j_th,
        pin.Inertia(p["m_p"], np.zeros(3), np.diag([UNUSED_AXIS_INERTIA, UNUSED_AXIS_INERTIA, p["I_p"]])),
        eye,
    )
    j_1 = model.addJoint(j_th, pin.JointModelRZ(), eye, "theta1")
    model.appendBodyToJoint(
        j_1,
        pin.Inertia(
            p["m_1"],
            np.array([0.0, 0.0, p["l1"] / 2.0]),
            np.diag([UNUSED_AXIS_INERTIA, UNUSED_AXIS_INERTIA, p["I_1"]]),
        ),
        eye,
    )
    joint2_placement = pin.SE3(np.eye(3), np.array([0.0, 0.0, p["l1"]]))
    j_2 = model.addJoint(
        j_1, pin.JointModelRevoluteUnaligned(np.array([0.0, -1.0, 0.0])), joint2_placement, "theta2"
    )
    model.appendBodyToJoint(
        j_2,
        pin.Inertia(p["m_2"], np.array([p["l2"] / 2.0, 0.0, 0.0]), np.diag([p["I_2a"], p["I_2"], p["I_2"]])),
        eye,
    )
    model.gravity = pin.Motion(np.array([0.0, 0.0, -p["g"]]), np.zeros(3))
    assert model.nq == 5 and model.nv == 5
    return model


def dynamics_terms(p, q, qdot):
    """(M, C(q,qdot) qdot, G) as numpy arrays, from Pinocchio."""
    model = build_model(p)
    data = model.createData()
    q = np.asarray(q, dtype=float)
    qdot = np.asarray(qdot, dtype=float)
    m_upper = pin.crba(model, data, q).copy()
    m = np.triu(m_upper) + np.triu(m_upper, 1).T
    g_vec = pin.computeGeneralizedGravity(model, data, q).copy()
    nle = pin.nonLinearEffects(model, data, q, qdot).copy()
    cqdot_rnea = pin.rnea(model, data, q, qdot, np.zeros(5)).copy() - g_vec
    cqdot = nle - g_vec
    assert np.max(np.abs(cqdot - cqdot_rnea)) < 1e-12
    # Kinetic energy check: 1/2 qdot^T M qdot equals Pinocchio's own energy computation.
    ke = pin.computeKineticEnergy(model, data, q, qdot)
    assert abs(0.5 * qdot @ m @ qdot - ke) < 1e-12 * max(1.0, abs(ke))
    return m, cqdot, g_vec


def sample_cases():
    """The fixed states of rigid_pinocchio.json: list of (params, q, qdot)."""
    rng = np.random.default_rng(SEED)
    out = []
    for k in range(common.N_CASES):
        p = common.params_for_case(k, rng)
        q = common.random_q(rng)
        qdot = [float(a) for a in rng.uniform(-2.0, 2.0, 5)]
        out.append((p, q, qdot))
    return out


def generator_string():
    return (
        f"references/pinocchio_rigid.py (pinocchio {pin.__version__}, numpy {np.__version__}; "
        f"crba + nonLinearEffects + computeGeneralizedGravity; seed {SEED})"
    )


def main():
    cases = []
    for p, q, qdot in sample_cases():
        m, cqdot, g_vec = dynamics_terms(p, q, qdot)
        assert np.all(np.linalg.eigvalsh(m) > 0), "M not positive definite"
        cases.append(
            {
                "params": p,
                "q": q,
                "qdot": qdot,
                "M": common.tolist(m),
                "Cqdot": common.tolist(cqdot),
                "G": common.tolist(g_vec),
            }
        )
    path = os.path.join(common.DATA_DIR, "rigid_pinocchio.json")
    common.write_json(path, generator_string(), "rigid", cases)
    print(f"wrote {os.path.relpath(path, common.REPO_ROOT)} ({len(cases)} cases)")


if __name__ == "__main__":
    main()
