"""URDF scenarios from Python: `load_scenario` on a file with `[model] urdf = "…"` gives a
`UrdfScenario` whose runs equal `passim run`'s CSV for the same file, bit for bit."""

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
    the URDF path made absolute, one metric window and no figures."""
    text = TIAGO.read_text()
    urdf = (ROOT / "robots" / "tiago" / "tiago.urdf").as_posix()
    text = re.sub(r'(?m)^urdf = ".*?"', f'urdf = "{urdf}"', text, count=1)
    text = re.sub(r"(?m)^horizon = .*$", f"horizon = {horizon}", text, count=1)
    text = re.sub(r"(?m)^output_interval = .*$", "output_interval = 0.01", text, count=1)
    text = re.sub(r"(?m)^(\[\[payload\]\][^\[]*?)^start = .*$", rf"\1start = {payload_at}", text, count=1, flags=re.S)
    text = re.sub(r"windows = \[.*?\n\]", f'windows = [{{ name = "all", start = 0.0, end = {horizon}, closed = true }}]',
                  text, flags=re.S)
    text = re.sub(r"(?m)^\[\[figure\]\][\s\S]*?(?=^\[(?!\[figure)|\Z)", "", text)
    path = tmp_path / "tiago-short.toml"
    path.write_text(text)
    return path


def test_urdf_scenario_runs_equal_the_cli_csv(tmp_path):
    path = short_tiago(tmp_path)
    sc = passim.load_scenario(path)
    assert isinstance(sc, passim.UrdfScenario)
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
    with pytest.raises(ValueError, match="built-in models only"):
        sc.controller("apbc-payload")
    assert sc.robot.coordinates == sc.coordinates


def test_urdf_scenario_with_an_unknown_joint_is_refused(tmp_path):
    path = short_tiago(tmp_path)
    text = path.read_text().replace("[reference.joints.arm_7_joint]", "[reference.joints.arm_9_joint]", 1)
    path.write_text(text)
    with pytest.raises(passim.ScenarioError, match="arm_9_joint"):
        passim.load_scenario(path)
