"""Feature parity from Python: the same calls on every robot (the paper's two models, the
paper's robot read from its URDF, TIAGo), on the fixtures of the command-line parity test
(`crates/passim-cli/tests/parity/`): one `Scenario` class, its coordinates, reference,
sample period, runs, controllers for your own loop, `passim.sweep`, and `Scenario.write`."""

import math

import numpy as np
import pytest

import passim
from conftest import ROOT

FIXTURES = ROOT / "crates" / "passim-cli" / "tests" / "parity"
RUNS = ["pid-nominal", "pbc-nominal", "apbc-nominal", "computed-torque-nominal",
        "pid-changed", "apbc-changed", "apbc-real"]


def fixture(tmp_path, robot):
    """As the command-line test: `rigid` is `paper.toml` on the rigid model (7 adaptation gains)."""
    if robot != "rigid":
        return FIXTURES / f"{robot}.toml"
    text = (FIXTURES / "paper.toml").read_text()
    text = text.replace('[model]\nname = "paper"', '[model]\nname = "rigid"', 1)
    text = text.replace("gamma_alpha = [0.5, 0.5, 0.5, 0.5, 0.5, 0.5]", "gamma_alpha = [0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5]")
    path = tmp_path / "rigid.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("robot,n", [("paper", 4), ("rigid", 4), ("paper-rigid-urdf", 4), ("tiago", 12)])
def test_every_robot_is_one_scenario_class(tmp_path, robot, n):
    sc = passim.load_scenario(fixture(tmp_path, robot))
    assert type(sc) is passim.Scenario
    assert sc.runs == RUNS
    assert len(sc.coordinates) == n and sc.sample_period == 0.001
    eta_d, v_d, a_d = sc.reference(0.3)
    assert all(x.shape == (n,) and np.all(np.isfinite(x)) for x in (eta_d, v_d, a_d))
    results = sc.simulate_all(threads=2)
    assert [r.name for r in results] == RUNS
    assert all(r.status == "completed" for r in results), [(r.name, r.reason) for r in results]
    apbc = results[RUNS.index("apbc-changed")]
    assert len(apbc.data["t"]) == 151
    assert any(k.startswith("alpha_hat_") for k in apbc.data)
    # The reference the run tracked is the scenario's.
    row = int(np.argmin(np.abs(apbc.data["t"] - 0.3)))
    assert math.isclose(apbc.data["t"][row], 0.3, abs_tol=1e-12)
    desired = [apbc.data[f"{c}_d"][row] for c in sc.coordinates]
    np.testing.assert_allclose(desired, eta_d, rtol=0, atol=1e-12)
    # Every run's controller steps in a user's own loop: one torque per coordinate.
    for name in ("pid-nominal", "pbc-nominal", "apbc-nominal", "computed-torque-nominal"):
        ctrl = sc.controller(name)
        assert isinstance(ctrl, passim.Controller)
        tau = ctrl.step(0.3, eta_d + 0.01, v_d, eta_d, v_d, a_d, 0.001)
        assert tau.shape == (n,) and np.all(np.isfinite(tau)) and np.any(tau != 0.0), name


@pytest.mark.parametrize("robot", ["paper", "rigid", "paper-rigid-urdf", "tiago"])
def test_every_robot_sweeps_from_python(tmp_path, robot):
    scenario = fixture(tmp_path, robot)
    gain = {"paper": "run[2].controller.kd1[0]", "rigid": "run[2].controller.kd1[0]",
            "paper-rigid-urdf": "run[2].controller.kd1.wheel_right_joint",
            "tiago": "run[2].controller.kd1.arm_1_joint"}[robot]
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(
        f'name = "parity-sweep"\nscenario = "{scenario}"\nruns = ["apbc-nominal", "apbc-changed"]\n'
        'samples = 3\nseed = 11\nthreshold = 0.5\nsuccess_window = "1-1.5"\n\n'
        '[[vary]]\nkey = "disturbance.scale"\ndistribution = "uniform"\nmin = 0.5\nmax = 1.5\n\n'
        f'[[vary]]\nkey = "{gain}"\ndistribution = "log-uniform"\nmin = 5.0\nmax = 20.0\n'
    )
    table = passim.sweep(sweep, threads=2)
    assert list(table["sample"]) == [0, 0, 1, 1, 2, 2]
    assert list(table["status"]) == ["completed"] * 6
    scales = np.asarray(table["disturbance.scale"])
    assert np.all((scales >= 0.5) & (scales <= 1.5)) and len(set(scales.tolist())) == 3
    # With `out`, the directory of `passim sweep`, byte for byte (figures included).
    import subprocess

    from conftest import passim_binary
    from test_write import assert_same_directory

    passim.sweep(sweep, threads=2, out=tmp_path / "py-sweep")
    run = subprocess.run([str(passim_binary()), "sweep", str(sweep), "--out", str(tmp_path / "cli-sweep"),
                          "--threads", "1"], capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    assert_same_directory(tmp_path / "py-sweep", tmp_path / "cli-sweep")


@pytest.mark.parametrize("robot", ["paper", "rigid", "paper-rigid-urdf", "tiago"])
def test_every_robot_writes_the_directory_of_passim_run(tmp_path, robot):
    """`Scenario.write` and `passim run` write one output library's directory: the same
    files, every byte the same, figures included."""
    import subprocess

    from conftest import passim_binary
    from test_write import assert_same_directory

    scenario = fixture(tmp_path, robot)
    run = subprocess.run([str(passim_binary()), "run", str(scenario), "--out", str(tmp_path / "cli"),
                          "--threads", "2"], capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    written = passim.load_scenario(scenario).write(tmp_path / "py", threads=2)
    assert_same_directory(tmp_path / "py", tmp_path / "cli")
    assert len(written["figures"]) == 8 and list(written["status"]) == RUNS
    # One figure on its own, with the fixture's `[[figure]]` entries: the study's bytes.
    sc = passim.load_scenario(scenario)
    sc.figure(tmp_path / "errors.png", "errors", ["pid-nominal", "apbc-changed"], title="Errors")
    assert (tmp_path / "errors.png").read_bytes() == (tmp_path / "cli" / "errors.png").read_bytes()
    sc.figure(tmp_path / "alpha.png", "alpha", ["apbc-nominal", "apbc-changed"], title="Estimates")
    assert (tmp_path / "alpha.png").read_bytes() == (tmp_path / "cli" / "alpha.png").read_bytes()
    # The GIF of one run, from the directory Python wrote: `passim animate`'s bytes.
    run = subprocess.run([str(passim_binary()), "animate", str(tmp_path / "cli"), "apbc-changed", "--fps", "5",
                          "--out", str(tmp_path / "cli.gif")], capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    passim.animate(tmp_path / "py", "apbc-changed", out=tmp_path / "py.gif", fps=5)
    assert (tmp_path / "py.gif").read_bytes() == (tmp_path / "cli.gif").read_bytes()
