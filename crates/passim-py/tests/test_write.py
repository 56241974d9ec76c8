"""`Scenario.write`: the output directory of `passim run`, written from Python through the
same library, with the same bytes (every file but none), on the paper's model and on a URDF
robot; bad arguments and output directories raise with the command line's messages."""

import json
import subprocess

import pytest

import passim
from conftest import passim_binary, short_paper
from test_urdf_scenario import short_tiago


def cli_run(scenario, out, *extra):
    run = subprocess.run(
        [str(passim_binary()), "run", str(scenario), "--out", str(out), "--threads", "1", *extra],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert run.returncode in (0, 3), run.stderr
    return run


def files(directory):
    return {p.relative_to(directory).as_posix(): p.read_bytes() for p in sorted(directory.rglob("*")) if p.is_file()}


def assert_same_directory(python_dir, cli_dir):
    mine, theirs = files(python_dir), files(cli_dir)
    assert sorted(mine) == sorted(theirs)
    different = [name for name in mine if mine[name] != theirs[name]]
    assert different == [], f"files with other bytes than passim run's: {different}"


def test_write_equals_passim_run_on_the_paper_model(tmp_path):
    # Figures included: two of them, so that the figure path is compared too.
    text = short_paper() + """
[[figure]]
file = "errors.png"
kind = "errors"
runs = ["pid-disturbed", "apbc-disturbed"]
title = "Tracking errors"

[[figure]]
file = "alpha.svg"
kind = "alpha"
runs = ["apbc-disturbed"]
title = "Estimates"
"""
    scenario = tmp_path / "short.toml"
    scenario.write_text(text)
    cli_run(scenario, tmp_path / "cli")
    sc = passim.load_scenario(scenario)
    written = sc.write(tmp_path / "py", threads=1)
    assert_same_directory(tmp_path / "py", tmp_path / "cli")
    assert written["figures"] == ["errors.png", "alpha.svg"]
    assert list(written["status"]) == sc.runs
    assert set(written["status"].values()) == {"completed"}
    summary = json.loads((tmp_path / "py" / "summary.json").read_text())
    assert [r["name"] for r in summary["runs"]] == sc.runs
    assert written["warnings"] == summary["warnings"]
    # One figure on its own: only its runs simulated, the bytes of the study's figure.
    sc.figure(tmp_path / "errors.png", "errors", ["pid-disturbed", "apbc-disturbed"], title="Tracking errors")
    assert (tmp_path / "errors.png").read_bytes() == (tmp_path / "cli" / "errors.png").read_bytes()
    sc.figure(tmp_path / "alpha.svg", "alpha", ["apbc-disturbed"], title="Estimates")
    assert (tmp_path / "alpha.svg").read_bytes() == (tmp_path / "cli" / "alpha.svg").read_bytes()


def test_write_equals_passim_run_on_a_urdf_robot(tmp_path):
    scenario = short_tiago(tmp_path)
    cli_run(scenario, tmp_path / "cli", "--no-plots")
    sc = passim.load_scenario(scenario)
    written = sc.write(tmp_path / "py", threads=2, plots=False)
    assert_same_directory(tmp_path / "py", tmp_path / "cli")
    # The directory describes itself: its scenario names the URDF's copy beside it.
    assert (tmp_path / "py" / "robot.urdf").is_file()
    assert written["figures"] == []
    again = passim.load_scenario(tmp_path / "py" / "scenario.toml")
    assert again.runs == sc.runs


def test_write_refuses_bad_arguments_and_directories(tmp_path):
    scenario = tmp_path / "short.toml"
    scenario.write_text(short_paper())
    sc = passim.load_scenario(scenario)
    out = tmp_path / "out"
    out.mkdir()
    (out / "mine.txt").write_text("a file of the user's")
    with pytest.raises(ValueError, match="`out` = .*: directory exists and is not empty; pass force=True"):
        sc.write(out, plots=False)
    assert sorted(p.name for p in out.iterdir()) == ["mine.txt"]
    with pytest.raises(ValueError, match="`threads` = 0 is not allowed"):
        sc.write(tmp_path / "other", threads=0)
    assert not (tmp_path / "other").exists()
    a_file = tmp_path / "a-file"
    a_file.write_text("")
    with pytest.raises(ValueError, match="exists and is not a directory"):
        sc.write(a_file)
    # With force, the user's own file stays; passim's files are added beside it.
    written = sc.write(out, force=True, plots=False)
    assert (out / "mine.txt").read_text() == "a file of the user's"
    assert all((out / f"{name}.csv").is_file() for name in written["status"])


def test_figure_refuses_bad_arguments(tmp_path):
    scenario = tmp_path / "short.toml"
    scenario.write_text(short_paper())
    sc = passim.load_scenario(scenario)
    with pytest.raises(ValueError, match="`kind` = \"bars\" is not allowed: expected one of tracking, errors"):
        sc.figure(tmp_path / "f.png", "bars", ["pid-nominal"])
    with pytest.raises(ValueError, match="`runs` = \"pid-nominal\" \\(type = \"pid\"\\) is not allowed"):
        sc.figure(tmp_path / "f.png", "alpha", ["pid-nominal"])
    with pytest.raises(ValueError, match="`runs` = \"nope\" is not allowed: expected names of runs"):
        sc.figure(tmp_path / "f.png", "errors", ["nope"])
    with pytest.raises(ValueError, match=r"`time` = \[0, 5\] is not allowed: expected \[t0, t1\] within \[0, simulation.horizon = 2\] s"):
        sc.figure(tmp_path / "f.png", "errors", ["pid-nominal"], time=(0.0, 5.0))
    with pytest.raises(ValueError, match="a plain file name ending in .png or .svg"):
        sc.figure(tmp_path / "f.pdf", "errors", ["pid-nominal"])
    assert not any(tmp_path.glob("f.*"))
    sc.figure(tmp_path / "f.svg", "errors", ["pid-nominal"], time=(0.5, 1.5))
    assert (tmp_path / "f.svg").read_text().startswith("<svg")
    with pytest.raises(ValueError, match="file exists; pass force to overwrite it"):
        sc.figure(tmp_path / "f.svg", "errors", ["pid-nominal"])
    sc.figure(tmp_path / "f.svg", "torques", ["pid-nominal"], force=True)


def test_animate_draws_the_gif_of_passim_animate(tmp_path):
    """`passim.animate` and `passim animate` are one function of the output library: the
    same GIF, byte for byte, from a directory written by `Scenario.write`."""
    scenario = tmp_path / "short.toml"
    scenario.write_text(short_paper())
    passim.load_scenario(scenario).write(tmp_path / "out", plots=False)
    run = subprocess.run([str(passim_binary()), "animate", str(tmp_path / "out"), "apbc-disturbed", "--fps", "5",
                          "--out", str(tmp_path / "cli.gif")], capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    a = passim.animate(tmp_path / "out", "apbc-disturbed", out=tmp_path / "py.gif", fps=5)
    assert (tmp_path / "py.gif").read_bytes() == (tmp_path / "cli.gif").read_bytes()
    assert a["frames"] == 11 and a["frame_ms"] == 200 and a["speed"] == 1
    assert a["bytes"] == len((tmp_path / "py.gif").read_bytes()) and a["size"] == (960, 480)
    with pytest.raises(ValueError, match="`out` = .*py.gif: file exists; pass force=True to overwrite it"):
        passim.animate(tmp_path / "out", "apbc-disturbed", out=tmp_path / "py.gif", fps=5)
    with pytest.raises(ValueError, match="^`fps`: expected a whole number from 1 to 50, got 0$"):
        passim.animate(tmp_path / "out", "apbc-disturbed", fps=0)
    with pytest.raises(ValueError, match="nope"):
        passim.animate(tmp_path / "out", "nope")
    assert not (tmp_path / "out" / "nope.gif").exists()
