"""URDF scenarios from Python: `load_scenario` on a file with `[model] urdf = "…"` gives a
`Scenario` (the one class of every robot) whose runs equal `passim run`'s CSV for the same file, bit for bit."""

import csv
import math
import re
import subprocess

import numpy as np
import pytest

import passim
from conftest import ROOT, passim_binary

TIAGO = ROOT / "scenarios" / "tiago.toml"


def short_tiago(tmp_path, horizon=0.3, payload_at=0.15):
    """scenarios/tiago.toml cut to `horizon` s with the payload attached inside the run,
    the URDF path made absolute, windows before and after the payload, no figures."""
    text = TIAGO.read_text()
    urdf = (ROOT / "robots" / "tiago" / "tiago.urdf").as_posix()
    text = re.sub(r'(?m)^urdf = ".*?"', f'urdf = "{urdf}"', text, count=1)
    text = re.sub(r"(?m)^horizon = .*$", f"horizon = {horizon}", text, count=1)
    text = re.sub(r"(?m)^output_interval = .*$", "output_interval = 0.01", text, count=1)
    text, count = re.subn(r"(?m)^start = 10\.0\s*$", f"start = {payload_at}", text, count=1)
    assert count == 1, "the payload's start in scenarios/tiago.toml"
    # The report compares the windows named "5-10" (before the payload) and "20-30" (after).
    windows = (f'windows = [{{ name = "5-10", start = 0.0, end = {payload_at} }}, '
               f'{{ name = "20-30", start = {payload_at}, end = {horizon}, closed = true }}]')
    text = re.sub(r"windows = \[.*?\n\]", windows, text, flags=re.S)
    text = re.sub(r"(?m)^\[\[figure\]\][\s\S]*?(?=^\[(?!\[figure)|\Z)", "", text)
    path = tmp_path / "tiago-short.toml"
    path.write_text(text)
    return path


def test_urdf_scenario_runs_equal_the_cli_csv(tmp_path):
    path = short_tiago(tmp_path)
    sc = passim.load_scenario(path)
    assert type(sc) is passim.Scenario and isinstance(sc, passim.UrdfScenario)
    assert sc.coordinates[:2] == ["wheel_right_joint", "wheel_left_joint"] and len(sc.coordinates) == 12
    out = tmp_path / "out"
    run = subprocess.run(
        [str(passim_binary()), "run", str(path), "--out", str(out), "--no-plots", "--threads", "1"],
        capture_output=True, text=True, timeout=600,
    )
    assert run.returncode in (0, 3), run.stderr
    assert len(sc.runs) == 8
    for name in ("apbc-payload", "pid-nominal"):
        with open(out / f"{name}.csv", newline="") as f:
            rows = list(csv.reader(f))
        header, body = rows[0], [[float(x) for x in r] for r in rows[1:]]
        result = sc.simulate(name)
        assert result.status == "completed", result.reason
        assert list(result.data) == header, name
        assert len(body) == len(result.data["t"]) == 31
        for j, column in enumerate(header):
            mine = result.data[column].tolist()
            same = [a == b[j] or (math.isnan(a) and math.isnan(b[j])) for a, b in zip(mine, body)]
            assert all(same), f"{name}.{column}: first difference at row {same.index(False)}"


def test_urdf_scenario_simulate_all_and_errors(tmp_path):
    sc = passim.load_scenario(short_tiago(tmp_path))
    one = sc.simulate_all(threads=1)
    two = sc.simulate_all(threads=2)
    assert [r.name for r in one] == sc.runs
    for a, b in zip(one, two):
        for k in a.data:
            assert np.array_equal(a.data[k], b.data[k], equal_nan=True), (a.name, k)
    # The payload changes the plant from its start: the payload run's true parameters differ.
    nominal, payload = sc.simulate("apbc-nominal").data, sc.simulate("apbc-payload").data
    assert any(not np.array_equal(nominal[k], payload[k]) for k in nominal if k.startswith("alpha_"))
    with pytest.raises(ValueError, match="no run `nope`"):
        sc.simulate("nope")
    with pytest.raises(ValueError, match="no run `nope`"):
        sc.controller("nope")
    assert sc.robot.coordinates == sc.coordinates


def test_urdf_scenario_with_an_unknown_joint_is_refused(tmp_path):
    path = short_tiago(tmp_path)
    text = path.read_text().replace("[reference.joints.arm_7_joint]", "[reference.joints.arm_9_joint]", 1)
    path.write_text(text)
    with pytest.raises(passim.ScenarioError, match="arm_9_joint"):
        passim.load_scenario(path)


RIGID_URDF_SCENARIO = """
name = "paper-rigid-urdf"
[model]
urdf = "{urdf}"
[initial]
base = [0.0, 0.0, 0.0]
[reference.base]
speed = 0.3
yaw_rate = 0.3
heading0 = 0.0
[reference.joints.theta1]
offset = 0.0
[reference.joints.theta2]
offset = 0.0
[simulation]
horizon = 1.0
step = 0.001
integrator = "rk4"
output_interval = 0.01
sample_period = 0.0
divergence_bound = 1.0e3
[metrics]
windows = [{{ name = "all", start = 0.0, end = 1.0, closed = true }}]
[[run]]
name = "pid"
controller = {{ type = "pid", kp = [35.0, 35.0, 35.0, 35.0], ki = [25.0, 25.0, 25.0, 25.0], kd = [5.0, 5.0, 5.0, 5.0] }}
[[run]]
name = "pbc"
controller = {{ type = "pbc", gamma = [6.0, 6.0, 6.0, 6.0], kd1 = [20.0, 20.0, 20.0, 20.0] }}
[[run]]
name = "apbc"
controller = {{ type = "apbc", gamma = [6.0, 6.0, 6.0, 6.0], kd1 = [20.0, 20.0, 20.0, 20.0], gamma_alpha = 0.5, gamma_d = [50.0, 50.0, 50.0, 50.0] }}
"""


def test_urdf_controllers_equal_the_built_in_ones_on_the_papers_robot(tmp_path):
    """robots/paper-rigid.urdf is the `rigid` model (to 1e-12): its URDF controllers (the
    general multibody path) give the torques of the built-in controllers (closed forms) of
    paper-rigid.toml, at random states; APBC at α̂ = the nominal parameters and τ̂_p = 0
    gives PBC's torque."""
    path = tmp_path / "rigid-urdf.toml"
    path.write_text(RIGID_URDF_SCENARIO.format(urdf=(ROOT / "robots" / "paper-rigid.urdf").as_posix()))
    urdf = passim.load_scenario(path)
    builtin = passim.load_scenario(ROOT / "scenarios" / "paper-rigid.toml")
    rng = np.random.default_rng(7)
    pairs = [("pid", "pid-nominal"), ("pbc", "pbc-nominal")]
    for mine, theirs in pairs:
        a, b = urdf.controller(mine), builtin.controller(theirs)
        assert a.name == b.name
        for _ in range(20):
            eta, v, eta_d, v_d, a_d = (rng.uniform(-1.5, 1.5, 4) for _ in range(5))
            ta = a.step(0.0, eta, v, eta_d, v_d, a_d, 0.001)
            tb = b.step(0.0, eta, v, eta_d, v_d, a_d, 0.001)
            np.testing.assert_allclose(ta, tb, rtol=1e-9, atol=1e-9 * np.abs(tb).max())
        if mine == "pid":
            np.testing.assert_allclose(a.state["integral"], b.state["integral"], rtol=1e-12, atol=1e-15)
    apbc, pbc = urdf.controller("apbc"), urdf.controller("pbc")
    eta, v, eta_d, v_d, a_d = (rng.uniform(-1.0, 1.0, 4) for _ in range(5))
    np.testing.assert_allclose(apbc.step(0.0, eta, v, eta_d, v_d, a_d, 0.0), pbc.step(0.0, eta, v, eta_d, v_d, a_d, 0.0),
                               rtol=1e-12, atol=1e-12)


def test_urdf_apbc_adapts_only_the_bodies_named_and_resets(tmp_path):
    sc = passim.load_scenario(short_tiago(tmp_path))
    ctrl = sc.controller("apbc-payload")
    assert ctrl.name == "apbc"
    n, p = len(sc.coordinates), len(sc.robot.parameters)
    start = ctrl.state["alpha_hat"].copy()
    assert start.shape == (p,) and ctrl.state["tau_hat"].shape == (n,)
    rng = np.random.default_rng(3)
    eta, v, eta_d, v_d, a_d = (rng.uniform(-0.5, 0.5, n) for _ in range(5))
    tau = ctrl.step(0.0, eta, v, eta_d, v_d, a_d, 0.01)
    assert tau.shape == (n,) and np.all(np.isfinite(tau))
    changed = np.flatnonzero(ctrl.state["alpha_hat"] != start)
    # adapt_bodies = ["arm_7_link"]: the last body's 10 parameters, and no other.
    assert 0 < len(changed) <= 10 and changed.min() >= p - 10, changed
    assert np.any(ctrl.state["tau_hat"] != 0.0)
    ctrl.reset()
    np.testing.assert_array_equal(ctrl.state["alpha_hat"], start)
    with pytest.raises(ValueError, match="`q`"):
        ctrl.step(0.0, eta[:3], v, eta_d, v_d, a_d, 0.01)
    with pytest.raises(ValueError, match=r"`v\[0\]`"):
        ctrl.step(0.0, eta, np.r_[np.nan, v[1:]], eta_d, v_d, a_d, 0.01)


def test_urdf_reference_and_sample_period_match_the_run(tmp_path):
    """`reference(t)` is the run's `η_d` and `v_d` (CSV columns `<joint>_d`,
    `omega_<joint>_d`) at every record; `sample_period` is the file's."""
    path = short_tiago(tmp_path, horizon=0.1, payload_at=0.05)
    sc = passim.load_scenario(path)
    assert sc.sample_period == 0.0
    data = sc.simulate("pid-nominal").data
    for k, t in enumerate(data["t"]):
        eta_d, v_d, a_d = sc.reference(t)
        assert len(eta_d) == len(v_d) == len(a_d) == len(sc.coordinates)
        # The run evaluates its signals by recurrence, `reference` directly: equal to rounding.
        assert np.allclose(eta_d, [data[f"{c}_d"][k] for c in sc.coordinates], rtol=1e-12, atol=1e-12)
        assert np.allclose(v_d, [data[f"omega_{c}_d"][k] for c in sc.coordinates], rtol=1e-12, atol=1e-12)
        assert a_d[0] == a_d[1] == 0.0
    sampled = path.read_text().replace("sample_period = 0.0", "sample_period = 0.002", 1)
    path.write_text(sampled)
    assert passim.load_scenario(path).sample_period == 0.002
    with pytest.raises(ValueError):
        sc.reference(float("nan"))


def test_keyword_controllers_run_on_a_urdf_robot(tmp_path):
    """`passim.Pid(..., robot=...)` and the other keyword laws take any Robot: on
    robots/paper-rigid.urdf (the `rigid` model as a file) they give the torques of the same
    laws on `Robot.rigid()` (closed forms) and of the URDF scenario's runs with the same
    gains; one gain per coordinate, `gamma_alpha` one per parameter (10 per body)."""
    path = tmp_path / "rigid-urdf.toml"
    path.write_text(RIGID_URDF_SCENARIO.format(urdf=(ROOT / "robots" / "paper-rigid.urdf").as_posix()))
    scenario = passim.load_scenario(path)
    urdf = passim.Robot.from_urdf(ROOT / "robots" / "paper-rigid.urdf")
    rigid = passim.Robot.rigid()
    k4 = [35.0] * 4
    laws = {
        "pid": lambda robot: passim.Pid(kp=k4, ki=[25.0] * 4, kd=[5.0] * 4, robot=robot),
        "pbc": lambda robot: passim.PassivityBased(gamma=[6.0] * 4, kd1=[20.0] * 4, robot=robot),
    }
    rng = np.random.default_rng(11)
    for name, make in laws.items():
        on_urdf, on_rigid, from_run = make(urdf), make(rigid), scenario.controller(name)
        assert isinstance(on_urdf, passim.Controller) and type(on_urdf) is type(on_rigid) is type(from_run)
        assert on_urdf.name == name and on_urdf.coordinates == urdf.coordinates
        for _ in range(10):
            eta, v, eta_d, v_d, a_d = (rng.uniform(-1.5, 1.5, 4) for _ in range(5))
            a = on_urdf.step(0.0, eta, v, eta_d, v_d, a_d, 0.001)
            np.testing.assert_array_equal(a, from_run.step(0.0, eta, v, eta_d, v_d, a_d, 0.001))
            b = on_rigid.step(0.0, eta, v, eta_d, v_d, a_d, 0.001)
            np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9 * np.abs(b).max())
    p = len(urdf.parameters)
    apbc = passim.AdaptivePassivity(gamma=[6.0] * 4, kd1=[20.0] * 4, gamma_alpha=[0.5] * p, gamma_d=[50.0] * 4,
                                    robot=urdf)
    run = scenario.controller("apbc")
    assert type(apbc) is type(run) is passim.AdaptivePassivity
    eta, v, eta_d, v_d, a_d = (rng.uniform(-1.0, 1.0, 4) for _ in range(5))
    np.testing.assert_array_equal(apbc.step(0.0, eta, v, eta_d, v_d, a_d, 0.01), run.step(0.0, eta, v, eta_d, v_d, a_d, 0.01))
    np.testing.assert_array_equal(apbc.state["alpha_hat"], run.state["alpha_hat"])
    assert apbc.state["alpha_hat"].shape == (p,)
    # The earlier per-kind class names are the one class.
    assert passim.UrdfController is passim.Controller is passim.NeuralController
    with pytest.raises(ValueError, match=r"`gamma_alpha` has 4 entries; expected %d" % p):
        passim.AdaptivePassivity(gamma=[6.0] * 4, kd1=[20.0] * 4, gamma_alpha=[0.5] * 4, gamma_d=[50.0] * 4, robot=urdf)
    with pytest.raises(ValueError, match=r"`kp` has 3 entries; expected 4"):
        passim.Pid(kp=[1.0] * 3, ki=[0.0] * 4, kd=[1.0] * 4, robot=urdf)
    with pytest.raises(ValueError, match=r"gain `kd1\[2\]` = -1 is not allowed: expected a finite number > 0"):
        passim.PassivityBased(gamma=[6.0] * 4, kd1=[20.0, 20.0, -1.0, 20.0], robot=urdf)
