"""Reference frame kinematics (position, rotation, reduced Jacobian, bias J̇η̇), with Pinocchio.

For a frame with world pose (p, R) and the nonholonomic reduction q̇ = S η̇:

  J    = getFrameJacobian(LOCAL_WORLD_ALIGNED) · S        (6 × n, rows [ṗ; ω])
  bias = getFrameClassicalAcceleration(LOCAL_WORLD_ALIGNED) at q̇ = S η̇, q̈ = Ṡ η̇

(the frame's classical acceleration [p̈; ω̇] when η̈ = 0).

URDF robots (robots/tiago/tiago.urdf, robots/paper-rigid.urdf): built from the file with a
planar root joint, exactly as in pinocchio_urdf.py (whose helpers are used: passim's order
of η, the configuration map, and S derived from the wheels' contact points). Pinocchio's
planar velocity is in the root frame, so S is constant there, Ṡ = 0 and the bias is the
classical acceleration at zero joint acceleration. The frames are URDF links (Pinocchio's
BODY frames).

The closed-form models `rigid` and `paper`: the kinematic chain of docs/task-space.md built
with Pinocchio's API (prismatic x, y; revolute z for θ and θ1; θ2 about −y at height l1 for
`rigid`, about +y at height 2 l1 for `paper`), with OP_FRAMEs `base`, `link1`, `link2` and
`end_effector` (l2 along link 2's x for `rigid`, along its −z for `paper`). Pinocchio's
q and q̇ are [x, y, θ, θ1, θ2] and its rates; S(q) is paper eq. (8) and Ṡ = ∂S/∂θ θ̇, so
here q̈ = Ṡ η̇ ≠ 0.

Writes crates/passim/tests/data/frames_pinocchio.json.
Run: python references/pinocchio_frames.py
"""

import json
import os
import sys

import numpy as np
import pinocchio as pin

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cases as common  # noqa: E402
import pinocchio_urdf as urdf_ref  # noqa: E402

SEED = 20261222
N_CASES = 10
LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
ROBOTS = [
    (
        "robots/tiago/tiago.urdf",
        ("wheel_right_joint", "wheel_left_joint"),
        ["arm_tool_link", "arm_4_link", "torso_lift_link", "xtion_optical_frame", "wheel_left_link", "base_footprint"],
    ),
    (
        "robots/paper-rigid.urdf",
        ("wheel_right_joint", "wheel_left_joint"),
        ["link2", "link1", "base", "wheel_right"],
    ),
]
CLOSED_FORM_FRAMES = ["base", "link1", "link2", "end_effector"]


def frame_values(model, data, fid, s):
    """(position, rotation, J S, classical acceleration) of frame fid; data holds the
    kinematics of computeJointJacobians and forwardKinematics(q, v, a)."""
    pin.updateFramePlacements(model, data)
    placement = data.oMf[fid]
    jac = pin.getFrameJacobian(model, data, fid, LWA) @ s
    acc = pin.getFrameClassicalAcceleration(model, data, fid, LWA)
    bias = np.concatenate([acc.linear, acc.angular])
    return {
        "position": common.tolist(placement.translation),
        "rotation": common.tolist(placement.rotation),
        "jacobian": common.tolist(jac),
        "bias": common.tolist(bias),
    }


def kinematics(model, data, q, qd, qdd):
    pin.computeJointJacobians(model, data, q)
    pin.forwardKinematics(model, data, q, qd, qdd)


def urdf_robot(rel, wheels, frames, rng):
    path = os.path.join(common.REPO_ROOT, rel)
    model, data = urdf_ref.build(path)
    names = urdf_ref.passim_order(path, wheels)
    s = urdf_ref.constraint_s(model, data, names, wheels)
    fids = {f: model.getFrameId(f, pin.FrameType.BODY) for f in frames}
    assert all(i < model.nframes for i in fids.values()), "a frame is not in the model"
    cases = []
    for _ in range(N_CASES):
        q, v, _tau = urdf_ref.random_state(model, names, rng)
        qp = urdf_ref.config(model, names, q)
        qd = s @ np.asarray(v)
        kinematics(model, data, qp, qd, np.zeros(model.nv))
        cases.append({"q": q, "v": v, "frames": {f: frame_values(model, data, i, s) for f, i in fids.items()}})
    return {"urdf": rel, "coordinates": names, "cases": cases}


def closed_form_model(kind, p):
    """The closed-form model's kinematic chain (no inertia: kinematics only)."""
    model = pin.Model()
    eye = pin.SE3.Identity()
    j_x = model.addJoint(0, pin.JointModelPX(), eye, "x")
    j_y = model.addJoint(j_x, pin.JointModelPY(), eye, "y")
    j_th = model.addJoint(j_y, pin.JointModelRZ(), eye, "theta")
    j_1 = model.addJoint(j_th, pin.JointModelRZ(), eye, "theta1")
    if kind == "rigid":
        height, axis, tip = p["l1"], np.array([0.0, -1.0, 0.0]), np.array([p["l2"], 0.0, 0.0])
    else:
        height, axis, tip = 2.0 * p["l1"], np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, -p["l2"]])
    j_2 = model.addJoint(
        j_1, pin.JointModelRevoluteUnaligned(axis), pin.SE3(np.eye(3), np.array([0.0, 0.0, height])), "theta2"
    )
    for name, joint, origin in [
        ("base", j_th, np.zeros(3)),
        ("link1", j_1, np.zeros(3)),
        ("link2", j_2, np.zeros(3)),
        ("end_effector", j_2, tip),
    ]:
        model.addFrame(
            pin.Frame(name, joint, model.frames[0].parentFrame, pin.SE3(np.eye(3), origin), pin.FrameType.OP_FRAME)
        )
    return model


def s_matrix(p, theta):
    """Paper eq. (8) and ∂S/∂θ."""
    r, d = p["r"], p["D"]
    c, sn = np.cos(theta), np.sin(theta)
    s = np.zeros((5, 4))
    s[0, :2] = 0.5 * r * c
    s[1, :2] = 0.5 * r * sn
    s[2, 0], s[2, 1] = r / (2 * d), -r / (2 * d)
    s[3, 2] = s[4, 3] = 1.0
    ds = np.zeros((5, 4))
    ds[0, :2] = -0.5 * r * sn
    ds[1, :2] = 0.5 * r * c
    return s, ds


def closed_form(kind, rng):
    cases = []
    for k in range(N_CASES):
        p = common.default_params() if k < N_CASES // 2 else common.random_params(rng)
        model = closed_form_model(kind, p)
        data = model.createData()
        q = [float(rng.uniform(-2, 2)), float(rng.uniform(-2, 2))] + [float(a) for a in rng.uniform(-np.pi, np.pi, 3)]
        v = [float(a) for a in rng.uniform(-2.0, 2.0, 4)]
        s, ds = s_matrix(p, q[2])
        qd = s @ np.asarray(v)
        qdd = ds @ np.asarray(v) * qd[2]
        kinematics(model, data, np.asarray(q), qd, qdd)
        frames = {f: frame_values(model, data, model.getFrameId(f), s) for f in CLOSED_FORM_FRAMES}
        geometry = {name: p[name] for name in ["r", "D", "l1", "l2", "g"]}
        cases.append({"geometry": geometry, "q": q, "v": v, "frames": frames})
    return {"model": kind, "cases": cases}


def check_derivative(case_at, h=1e-6):
    """Sanity check of the reduction: the position's difference along q̇ = S η̇ is J η̇."""
    lo, hi, mid = case_at(-h), case_at(h), case_at(0.0)
    pdot = (np.asarray(hi["position"]) - np.asarray(lo["position"])) / (2 * h)
    assert np.max(np.abs(pdot - (np.asarray(mid["jacobian"]) @ mid["v"])[:3])) < 1e-6


def main():
    rng = np.random.default_rng(SEED)
    robots = []
    for rel, wheels, frames in ROBOTS:
        robots.append(urdf_robot(rel, wheels, frames, rng))
        print(f"{rel}: {len(frames)} frames, {N_CASES} cases")
    models = [closed_form(kind, rng) for kind in ["rigid", "paper"]]
    # The same check for one closed-form state: positions at q ± h S η̇.
    m = models[0]["cases"][0]
    p, q, v = m["geometry"], np.asarray(m["q"]), np.asarray(m["v"])
    model = closed_form_model("rigid", p)
    data = model.createData()
    s, _ = s_matrix(p, q[2])

    def at(t):
        qt = q + t * (s @ v)
        kinematics(model, data, qt, s @ v, np.zeros(5))
        out = frame_values(model, data, model.getFrameId("end_effector"), s_matrix(p, qt[2])[0])
        out["v"] = v
        return out

    check_derivative(at)
    out = {
        "generator": (
            f"references/pinocchio_frames.py (pinocchio {pin.__version__}, numpy {np.__version__}; "
            f"getFrameJacobian(LOCAL_WORLD_ALIGNED) S, getFrameClassicalAcceleration; seed {SEED})"
        ),
        "robots": robots,
        "models": models,
    }
    path = os.path.join(common.DATA_DIR, "frames_pinocchio.json")
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(out, f, indent=1, allow_nan=False)
        f.write("\n")
    os.replace(tmp, path)
    print(f"wrote {os.path.relpath(path, common.REPO_ROOT)}")


if __name__ == "__main__":
    main()
