"""Scenarios: the data of a run equals the CSV of `passim run` to the last bit; statuses;
threads; controllers stepped by hand against the scenario's own sampled-data runs; errors."""

import csv
import math
import subprocess

import numpy as np
import pytest

import passim
from conftest import PAPER, ROOT, passim_binary, short_paper


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    return header, [[float(x) for x in row] for row in body]


def test_simulate_equals_the_cli_csv_bit_for_bit(short_scenario, tmp_path):
    out = tmp_path / "out"
    run = subprocess.run(
        [str(passim_binary()), "run", str(short_scenario), "--out", str(out), "--no-plots", "--threads", "1"],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert run.returncode in (0, 3), run.stderr
    sc = passim.load_scenario(short_scenario)
    assert len(sc.runs) == 6
    # One class for every robot: the coordinates name the table's columns, as a URDF
    # scenario's do.
    assert type(sc) is passim.Scenario and passim.UrdfScenario is passim.Scenario
    assert sc.coordinates == ["theta_r", "theta_l", "theta_1", "theta_2"]
    for name in sc.runs:
        header, body = read_csv(out / f"{name}.csv")
        result = sc.simulate(name)
        assert list(result.data) == header, name
        assert header[1:5] == sc.coordinates and header[5:9] == [f"{c}_d" for c in sc.coordinates]
        assert len(body) == len(result.data["t"]) == 201, name
        for j, column in enumerate(header):
            mine = result.data[column]
            assert mine.dtype == np.float64 and mine.ndim == 1
            cli = [row[j] for row in body]
            # Every value, compared with == (the CSV's shortest round-trip text parses back
            # to the very same double).
            same = [a == b or (math.isnan(a) and math.isnan(b)) for a, b in zip(mine.tolist(), cli)]
            assert all(same), f"{name}.{column}: first difference at row {same.index(False)}"


def test_results_status_columns_and_threads(short_scenario):
    sc = passim.load_scenario(short_scenario)
    one = sc.simulate_all(threads=1)
    two = sc.simulate_all(threads=2)
    assert [r.name for r in one] == sc.runs == [r.name for r in two]
    for a, b in zip(one, two):
        assert a.status == "completed" and a.diverged_at is None and a.reason is None
        assert list(a.data) == list(b.data)
        assert all(np.array_equal(a.data[k], b.data[k]) for k in a.data)
    apbc = one[sc.runs.index("apbc-nominal")]
    assert apbc.controller == "apbc"
    assert "alpha_hat_m_p" in apbc.data and "lyapunov" in apbc.data
    assert "alpha_hat_m_p" not in one[0].data
    assert np.allclose(apbc.data["e_1"], apbc.data["theta_1"] - apbc.data["theta_1_d"], rtol=0, atol=1e-12)


def test_a_diverged_run_is_a_status(tmp_path):
    text = short_paper().replace("divergence_bound = 1.0e6", "divergence_bound = 1.5")
    path = tmp_path / "tight.toml"
    path.write_text(text)
    result = passim.load_scenario(path).simulate("pid-nominal")
    assert result.status == "diverged"
    assert 0 <= result.diverged_at < 2.0
    assert "divergence bound 1.5" in result.reason
    assert len(result.data["t"]) < 201


def test_to_pandas(short_scenario):
    pd = pytest.importorskip("pandas")
    result = passim.load_scenario(short_scenario).simulate("pbc-nominal")
    frame = result.to_pandas()
    assert isinstance(frame, pd.DataFrame)
    assert list(frame.columns) == list(result.data)
    assert np.array_equal(frame["tau_r"].to_numpy(), result.data["tau_r"])


@pytest.mark.parametrize("run", ["pid-disturbed", "pbc-disturbed", "apbc-disturbed"])
def test_controller_step_matches_the_sampled_data_run(tmp_path, run):
    # A scenario whose controller samples every 10 ms, with one record per sample: each
    # record holds the torque the controller computed at that instant.
    path = tmp_path / "sampled.toml"
    path.write_text(short_paper(sample_period=0.01, output_interval=0.01))
    sc = passim.load_scenario(path)
    assert sc.sample_period == 0.01
    data = sc.simulate(run).data
    ctrl = sc.controller(run)
    eta = ["theta_r", "theta_l", "theta_1", "theta_2"]
    joints = ["r", "l", "1", "2"]
    worst = 0.0
    for k, t in enumerate(data["t"]):
        q = [data[c][k] for c in eta]
        v = [data[f"omega_{j}"][k] for j in joints]
        eta_d, v_d, a_d = sc.reference(t)
        # The run evaluates its harmonics by recurrence, `reference` directly: equal to rounding.
        assert np.allclose(eta_d, [data[f"{c}_d"][k] for c in eta], rtol=1e-12, atol=1e-12)
        if "alpha_hat_m_p" in data:
            state = ctrl.state
            assert np.allclose(state["alpha_hat"][:6], [data[f"alpha_hat_{n}"][k] for n in passim.Robot.paper().alpha_names[:6]], rtol=1e-9)
            assert np.allclose(state["tau_hat"], [data[f"tau_hat_{j}"][k] for j in joints], rtol=1e-9, atol=1e-12)
        tau = ctrl.step(t, q, v, eta_d, v_d, a_d, 0.01)
        recorded = np.array([data[f"tau_{j}"][k] for j in joints])
        worst = max(worst, np.abs(tau - recorded).max() / (1 + np.abs(recorded).max()))
    assert worst < 1e-9, worst
    if run.startswith("pid"):
        assert np.abs(ctrl.state["integral"]).max() > 0
        ctrl.reset()
        assert np.array_equal(ctrl.state["integral"], np.zeros(4))


def test_controllers_from_keyword_gains_match_the_scenarios():
    sc = passim.load_scenario(PAPER)
    made = {
        "pid-nominal": passim.Pid(kp=[35.0] * 4, ki=[25.0] * 4, kd=[5.0] * 4),
        "pbc-nominal": passim.PassivityBased(gamma=[6.0] * 4, kd1=[20.0] * 4),
        "apbc-nominal": passim.AdaptivePassivity(gamma=[6.0] * 4, kd1=[20.0] * 4, gamma_alpha=[0.5] * 6, gamma_d=[50.0] * 4),
    }
    rng = np.random.default_rng(3)
    for name, mine in made.items():
        theirs = sc.controller(name)
        assert type(theirs) is type(mine) and theirs.name == mine.name
        for k in range(20):
            args = [rng.uniform(-1, 1, 4) for _ in range(5)]
            assert np.array_equal(mine.step(0.01 * k, *args, 0.001), theirs.step(0.01 * k, *args, 0.001))
    ct = passim.ComputedTorque(kp=[10.0] * 4, kd=[5.0] * 4, robot=passim.Robot.rigid())
    assert ct.step(0.0, np.zeros(4), np.zeros(4), np.zeros(4), np.zeros(4), np.zeros(4), 0.001).shape == (4,)
    assert ct.state == {}


def test_controller_errors():
    with pytest.raises(ValueError, match=r"gain `kp\[2\]` = -1 is not allowed: expected a finite number > 0"):
        passim.Pid(kp=[1, 1, -1, 1], ki=[0] * 4, kd=[1] * 4)
    with pytest.raises(ValueError, match=r"`kd` has 3 entries; expected 4"):
        passim.Pid(kp=[1] * 4, ki=[0] * 4, kd=[1] * 3)
    with pytest.raises(ValueError, match=r"gain `gamma_alpha` has 7 entries; the model needs 6"):
        passim.AdaptivePassivity(gamma=[1] * 4, kd1=[1] * 4, gamma_alpha=[0.5] * 7, gamma_d=[1] * 4)
    passim.AdaptivePassivity(gamma=[1] * 4, kd1=[1] * 4, gamma_alpha=[0.5] * 7, gamma_d=[1] * 4, robot=passim.Robot.rigid())
    ctrl = passim.PassivityBased(gamma=[1] * 4, kd1=[1] * 4)
    z = np.zeros(4)
    with pytest.raises(ValueError, match=r"`eta_d\[0\]` = NaN"):
        ctrl.step(0.0, z, z, [np.nan, 0, 0, 0], z, z, 0.001)
    with pytest.raises(ValueError, match=r"`v` has 3 entries; expected 4"):
        ctrl.step(0.0, z, z[:3], z, z, z, 0.001)
    with pytest.raises(ValueError, match=r"`dt` = -0.1 is not allowed"):
        ctrl.step(0.0, z, z, z, z, z, -0.1)


def test_scenario_errors(tmp_path):
    assert issubclass(passim.ScenarioError, ValueError)
    with pytest.raises(passim.ScenarioError, match=r"missing.toml: cannot read"):
        passim.load_scenario(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text(short_paper().replace("horizon = 2.0", "horizon = -2.0"))
    with pytest.raises(passim.ScenarioError, match=r"bad.toml: `simulation.horizon` = -2"):
        passim.load_scenario(bad)
    broken = tmp_path / "broken.toml"
    broken.write_text("[simulation\n")
    with pytest.raises(passim.ScenarioError, match=r"broken.toml"):
        passim.load_scenario(broken)
    sc = passim.load_scenario(PAPER)
    with pytest.raises(ValueError, match=r"no run `nope` \(runs: pid-nominal"):
        sc.simulate("nope")
    with pytest.raises(ValueError, match=r"`threads` = 0"):
        sc.simulate_all(threads=0)


def test_a_payload_on_the_paper_robot(tmp_path):
    """`scenarios/rigid-payload.toml`: the payload run is the nominal run until the payload's
    start, then another (PBC, which has no model of it, tracks worse after it). A payload on
    the paper model's link 2 is a `ScenarioError` naming the key."""
    sc = passim.load_scenario(ROOT / "scenarios" / "rigid-payload.toml")
    nominal, payload = sc.simulate("pbc-nominal"), sc.simulate("pbc-payload")
    t = nominal.data["t"]
    before, after = t < 10.0, t > 10.5
    for column in ("theta_1", "theta_2", "tau_1", "tau_2"):
        assert np.array_equal(nominal.data[column][before], payload.data[column][before]), column
    e2 = lambda r: np.sqrt(np.mean(r.data["e_2"][t >= 20.0] ** 2))  # noqa: E731
    assert e2(payload) > 10 * e2(nominal)
    # Adaptation learns the payload: adaptive PBC tracks θ2 better than PBC after it.
    assert e2(sc.simulate("apbc-payload")) < 0.5 * e2(payload)
    with_link2 = PAPER.read_text().replace(
        'name = "apbc-nominal"\n', 'name = "apbc-nominal"\npayload = true\n', 1
    ) + '\n[[payload]]\nlink = "link2"\nmass = 1.0\npoint = [0.25, 0.0, 0.0]\nstart = 10.0\n'
    bad = tmp_path / "link2.toml"
    bad.write_text(with_link2)
    with pytest.raises(passim.ScenarioError, match=r"link2.toml: `payload\[0\].link` = `link2`.*model `paper`"):
        passim.load_scenario(bad)
