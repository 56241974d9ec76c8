"""Neural controllers from Python: `Scenario.controller` of an `apbc-rbf` or `rbf` run of
a paper scenario steps as the closed loop's sampled-data controller does (the torques of a
short run at 1 kHz), and with its weights at zero starts where APBC does."""

import re

import numpy as np
import pytest

import passim
from conftest import ROOT

ETA = ["theta_r", "theta_l", "theta_1", "theta_2"]
JOINTS = ["r", "l", "1", "2"]


def short_neural(tmp_path):
    """scenarios/neural.toml cut to 0.5 s, one record per controller sample, no figures."""
    text = (ROOT / "scenarios" / "neural.toml").read_text()
    text = text[: text.index("\n[[figure]]")]
    assert "horizon = 300.0" in text and "output_interval = 0.05 " in text
    text = text.replace("horizon = 300.0", "horizon = 0.5")
    text = text.replace("output_interval = 0.05 ", "output_interval = 0.001 ")
    windows = 'windows = [\n  { name = "0-0.5", start = 0.0, end = 0.5, closed = true },\n]'
    text = re.sub(r"windows = \[.*?\n\]", windows, text, flags=re.S)
    path = tmp_path / "neural-short.toml"
    path.write_text(text)
    return passim.load_scenario(path)


@pytest.mark.parametrize("run", ["apbc-rbf", "rbf"])
def test_neural_controller_step_matches_the_sampled_data_run(tmp_path, run):
    sc = short_neural(tmp_path)
    assert sc.sample_period == 0.001
    data = sc.simulate(run).data
    ctrl = sc.controller(run)
    assert isinstance(ctrl, passim.NeuralController)
    assert ctrl.name == run
    assert not np.abs(ctrl.state["weights"]).any()
    worst = 0.0
    for k, t in enumerate(data["t"]):
        q = [data[c][k] for c in ETA]
        v = [data[f"omega_{j}"][k] for j in JOINTS]
        eta_d, v_d, a_d = sc.reference(t)
        norm = np.linalg.norm(ctrl.state["weights"])
        assert norm == pytest.approx(data["rbf_weight_norm"][k], rel=1e-9, abs=1e-12)
        tau = ctrl.step(t, q, v, eta_d, v_d, a_d, 0.001)
        recorded = np.array([data[f"tau_{j}"][k] for j in JOINTS])
        worst = max(worst, np.abs(tau - recorded).max() / (1 + np.abs(recorded).max()))
    assert worst < 1e-9, worst
    assert np.abs(ctrl.state["weights"]).max() > 0
    ctrl.reset()
    assert not np.abs(ctrl.state["weights"]).any()


def test_apbc_rbf_with_zero_weights_is_apbc(tmp_path):
    sc = short_neural(tmp_path)
    neural, apbc = sc.controller("apbc-rbf"), sc.controller("apbc")
    assert set(neural.state) == {"alpha_hat", "tau_hat", "weights"}
    assert np.array_equal(neural.state["alpha_hat"], apbc.state["alpha_hat"])
    q, v = [0.1, -0.2, 0.3, 1.9], [0.5, 0.4, -0.3, 0.2]
    eta_d, v_d, a_d = sc.reference(0.25)
    tau_neural = neural.step(0.25, q, v, eta_d, v_d, a_d, 0.001)
    tau_apbc = apbc.step(0.25, q, v, eta_d, v_d, a_d, 0.001)
    assert np.allclose(tau_neural, tau_apbc, rtol=1e-12, atol=1e-12)


def test_neural_controller_bad_arguments(tmp_path):
    ctrl = short_neural(tmp_path).controller("rbf")
    with pytest.raises(ValueError):
        ctrl.step(0.0, [0.0] * 3, [0.0] * 4, [0.0] * 4, [0.0] * 4, [0.0] * 4, 0.001)
    with pytest.raises(ValueError):
        ctrl.step(0.0, [0.0] * 4, [0.0] * 4, [0.0] * 4, [0.0] * 4, [0.0] * 4, -1.0)
