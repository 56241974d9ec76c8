"""`Result.view(path)` and `Scenario.view(path)`: the page of `passim view`, byte for byte,
for the same runs simulated in Python (the paper's study and TIAGo, with a mesh found
through `mesh_paths`); bad arguments are `ValueError`s with the CLI's messages."""

import subprocess

import pytest

import passim
from conftest import PAPER, passim_binary
from test_urdf_scenario import short_tiago


def cli(*args):
    run = subprocess.run([str(passim_binary()), *map(str, args)], capture_output=True, text=True, timeout=600)
    return run


def run_study(scenario, out):
    run = cli("run", scenario, "--out", out, "--no-plots")
    assert run.returncode in (0, 3), run.stderr


def view(*args):
    run = cli("view", *args)
    assert run.returncode == 0, run.stderr
    return run.stderr


def assert_same_page(mine, theirs, name, my_origin, their_origin):
    """`mine` is `theirs` but for the title, which names where the runs come from: the
    scenario file in Python, the output directory for `passim view`."""
    a = mine.read_text(encoding="utf-8")
    b = theirs.read_text(encoding="utf-8")
    my_title = f"passim view: {name} ({my_origin})"
    their_title = f"passim view: {name} ({their_origin})"
    # In <title> and in the embedded data.
    assert a.count(my_title) == 2 and b.count(their_title) == 2
    a = a.replace(my_title, their_title)
    assert len(a) == len(b)
    if a != b:
        k = next(i for i, (x, y) in enumerate(zip(a, b)) if x != y)
        pytest.fail(f"{mine} and {theirs} differ from character {k}: {a[k - 40:k + 40]!r} vs {b[k - 40:k + 40]!r}")


def test_a_paper_run_gives_the_page_of_passim_view(tmp_path):
    out = tmp_path / "out"
    run_study(PAPER, out)
    sc = passim.load_scenario(PAPER)
    # One run, at the default and at another rate.
    result = sc.simulate("pid-disturbed")
    for fps in (60, 24):
        mine, theirs = tmp_path / f"mine-{fps}.html", tmp_path / f"cli-{fps}.html"
        assert result.view(mine, fps=fps) is None
        view(out, "--run", "pid-disturbed", "--out", theirs, "--fps", fps)
        assert_same_page(mine, theirs, sc.name, PAPER, out)
    # Every run in one page.
    sc.view(tmp_path / "all.html", threads=2)
    view(out)
    assert_same_page(tmp_path / "all.html", out / "view.html", sc.name, PAPER, out)
    # Some runs, each once, in the order given.
    sc.view(tmp_path / "two.html", runs=["apbc-nominal", "pid-nominal", "apbc-nominal"])
    view(out, "--run", "apbc-nominal", "--run", "pid-nominal", "--out", tmp_path / "cli-two.html")
    assert_same_page(tmp_path / "two.html", tmp_path / "cli-two.html", sc.name, PAPER, out)


def test_a_tiago_page_is_drawn_from_its_urdf_with_its_meshes(tmp_path):
    path = short_tiago(tmp_path)
    out = tmp_path / "out"
    run_study(path, out)
    # A one-triangle STL where the URDF's package:// path for TIAGo's first arm link points.
    meshes = tmp_path / "meshes"
    arm = meshes / "example-robot-data" / "robots" / "tiago_description" / "meshes" / "arm"
    arm.mkdir(parents=True)
    (arm / "arm_1.stl").write_text(
        "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 0.1 0 0\nvertex 0 0.1 0\n"
        "endloop\nendfacet\nendsolid t\n"
    )
    sc = passim.load_scenario(path)
    runs = ["apbc-payload", "pid-nominal"]
    sc.view(tmp_path / "mine.html", runs=runs, mesh_paths=[meshes])
    note = view(out, "--run", runs[0], "--run", runs[1], "--mesh-path", meshes, "--out", tmp_path / "cli.html")
    assert "1 of 24 mesh references found (1 mesh file(s) embedded)" in note
    assert_same_page(tmp_path / "mine.html", tmp_path / "cli.html", sc.name, path, out)
    # A result of the scenario alone; without mesh paths the arm link is its inertia's box.
    sc.simulate("pbc-payload").view(tmp_path / "one.html", fps=30)
    view(out, "--run", "pbc-payload", "--fps", 30, "--out", tmp_path / "cli-one.html")
    assert_same_page(tmp_path / "one.html", tmp_path / "cli-one.html", sc.name, path, out)


def test_bad_arguments_are_value_errors_with_the_clis_messages(tmp_path):
    sc = passim.load_scenario(PAPER)
    result = sc.simulate("pid-nominal")
    page = tmp_path / "page.html"
    for fps in (0, 121, -1):
        with pytest.raises(ValueError, match=f"^`fps`: expected a whole number from 1 to 120, got {fps}$"):
            result.view(page, fps=fps)
        with pytest.raises(ValueError, match="`fps`: expected a whole number from 1 to 120"):
            sc.view(page, fps=fps)
    for bad in ("page.htm", "page"):
        with pytest.raises(ValueError, match=f"{bad}: expected a file name ending in .html$"):
            result.view(tmp_path / bad)
    (tmp_path / "dir.html").mkdir()
    with pytest.raises(ValueError, match="dir.html: is a directory$"):
        result.view(tmp_path / "dir.html", force=True)
    with pytest.raises(ValueError, match="no run `nope`"):
        sc.view(page, runs=["pid-nominal", "nope"])
    with pytest.raises(ValueError, match=r"`runs` = \[\]: expected at least one run of: pid-nominal, "):
        sc.view(page, runs=[])
    # Nothing was written.
    assert sorted(p.name for p in tmp_path.iterdir()) == ["dir.html"]
    result.view(page)
    with pytest.raises(ValueError, match="page.html: file exists; pass force=True to overwrite it$"):
        result.view(page)
    with pytest.raises(ValueError, match="page.html: file exists; pass force=True to overwrite it$"):
        sc.view(page, runs=["pbc-nominal"])
    before = page.read_bytes()
    sc.view(page, runs=["pbc-nominal"], force=True)
    assert page.read_bytes() != before and b"pbc-nominal" in page.read_bytes()
    # A table that lost a column the page draws.
    del result.data["theta_1"]
    with pytest.raises(ValueError, match="Result `pid-nominal`: `data` has no column `theta_1`"):
        result.view(tmp_path / "other.html")
