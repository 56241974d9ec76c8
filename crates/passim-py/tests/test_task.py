"""Task-space controllers from Python: `Scenario.controller` of a `task-pbc` or `task-apbc`
run of a paper scenario (scenarios/paper-reach.toml) gives the closed loop's torques from
the recorded states, times and base poses, and refuses bad arrays with a ValueError."""

import numpy as np
import pytest

import passim
from conftest import ROOT

ETA = ["theta_r", "theta_l", "theta_1", "theta_2"]
JOINTS = ["r", "l", "1", "2"]


def short_reach(tmp_path):
    """scenarios/paper-reach.toml cut to 0.5 s, one record per 1 ms step."""
    text = (ROOT / "scenarios" / "paper-reach.toml").read_text()
    assert "horizon = 20.0" in text and "output_interval = 0.01" in text
    text = text.replace("horizon = 20.0", "horizon = 0.5")
    text = text.replace("output_interval = 0.01", "output_interval = 0.001")
    text = text.replace("start = 10.0", "start = 0.25")
    text = text[: text.index("[metrics]")] + text[text.index("# Task-space PBC"):]
    path = tmp_path / "paper-reach-short.toml"
    path.write_text(text)
    return passim.load_scenario(path)


def test_task_pbc_step_matches_the_closed_loop(tmp_path):
    sc = short_reach(tmp_path)
    data = sc.simulate("task-pbc-nominal").data
    ctrl = sc.controller("task-pbc-nominal")
    assert isinstance(ctrl, passim.Controller) and passim.TaskController is passim.Controller
    assert ctrl.name == "task-pbc" and ctrl.frame == "end_effector"
    assert ctrl.state == {}
    with pytest.raises(ValueError, match="needs the base pose"):
        ctrl.step(0.0, [0.0] * 4, [0.0] * 4, *sc.reference(0.0), 0.001)
    worst = 0.0
    for k, t in enumerate(data["t"]):
        base = [data["x"][k], data["y"][k], data["theta"][k]]
        q = [data[c][k] for c in ETA]
        v = [data[f"omega_{j}"][k] for j in JOINTS]
        eta_d, v_d, a_d = sc.reference(t)
        tau = ctrl.step(t, q, v, eta_d, v_d, a_d, 0.001, base=base)
        recorded = np.array([data[f"tau_{j}"][k] for j in JOINTS])
        worst = max(worst, np.abs(tau - recorded).max() / (1 + np.abs(recorded).max()))
    assert worst < 1e-9, worst


def test_task_apbc_starts_where_the_closed_loop_does(tmp_path):
    sc = short_reach(tmp_path)
    data = sc.simulate("task-apbc-nominal").data
    ctrl = sc.controller("task-apbc-nominal")
    assert set(ctrl.state) == {"alpha_hat", "tau_hat"}
    base = [data["x"][0], data["y"][0], data["theta"][0]]
    q = [data[c][0] for c in ETA]
    v = [data[f"omega_{j}"][0] for j in JOINTS]
    tau = ctrl.step(0.0, q, v, *sc.reference(0.0), 0.001, base=base)
    recorded = np.array([data[f"tau_{j}"][0] for j in JOINTS])
    assert np.allclose(tau, recorded, rtol=1e-9, atol=1e-9)
    # One Euler step of the adaptive law against the closed loop's RK4 over the same 1 ms:
    # the estimate moves the same way, by about as much.
    names = [c for c in data if c.startswith("alpha_hat_")]
    start = np.array([data[c][0] for c in names])
    closed = np.array([data[c][1] for c in names]) - start
    sampled = ctrl.state["alpha_hat"][: len(names)] - start
    moved = np.abs(closed) > 1e-12
    assert moved.any()
    assert np.all(np.sign(sampled[moved]) == np.sign(closed[moved]))
    assert np.all(np.abs(sampled[moved] / closed[moved] - 1.0) < 1.0)


def test_task_controller_refuses_bad_arrays(tmp_path):
    sc = short_reach(tmp_path)
    ctrl = sc.controller("task-pbc-nominal")
    eta_d, v_d, a_d = sc.reference(0.0)
    with pytest.raises(ValueError, match="base"):
        ctrl.step(0.0, [0.0] * 4, [0.0] * 4, eta_d, v_d, a_d, 0.001, base=[0.0, 0.0])
    with pytest.raises(ValueError, match="dt"):
        ctrl.step(0.0, [0.0] * 4, [0.0] * 4, eta_d, v_d, a_d, -1.0, base=[0.0] * 3)


def test_urdf_task_controller_needs_the_base_and_matches_the_closed_loop(tmp_path):
    """TIAGo's task-pbc of scenarios/tiago-reach.toml as a Controller, 50 ms."""
    text = (ROOT / "scenarios" / "tiago-reach.toml").read_text()
    text = text.replace('urdf = "../robots/tiago/tiago.urdf"', f'urdf = "{ROOT / "robots/tiago/tiago.urdf"}"')
    assert "horizon = 20.0" in text
    text = text.replace("horizon = 20.0", "horizon = 0.05").replace("output_interval = 0.01", "output_interval = 0.001")
    text = text.replace("start = 10.0", "start = 0.025")
    text = text[: text.index("[metrics]")] + text[text.index("# Task-space PBC"):]
    path = tmp_path / "tiago-reach-short.toml"
    path.write_text(text)
    sc = passim.load_scenario(path)
    data = sc.simulate("task-pbc-nominal").data
    ctrl = sc.controller("task-pbc-nominal")
    assert ctrl.name == "task-pbc"
    names = sc.coordinates
    eta_d, v_d, a_d = sc.reference(0.0)
    q = [data[c][0] for c in names]
    v = [data[f"omega_{c}"][0] for c in names]
    with pytest.raises(ValueError, match="base"):
        ctrl.step(0.0, q, v, eta_d, v_d, a_d, 0.001)
    worst = 0.0
    for k, t in enumerate(data["t"]):
        base = [data["x"][k], data["y"][k], data["theta"][k]]
        q = [data[c][k] for c in names]
        v = [data[f"omega_{c}"][k] for c in names]
        tau = ctrl.step(t, q, v, *sc.reference(t), 0.001, base=base)
        recorded = np.array([data[f"tau_{c}"][k] for c in names])
        worst = max(worst, np.abs(tau - recorded).max() / (1 + np.abs(recorded).max()))
    assert worst < 1e-9, worst
