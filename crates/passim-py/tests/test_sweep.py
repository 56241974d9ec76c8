"""passim.sweep on a tiny sweep file: the samples table, threads and shards, errors."""

import numpy as np
import pytest

import passim
from conftest import short_paper

SWEEP = """
name = "tiny"
scenario = "short.toml"
runs = ["pid-disturbed", "apbc-disturbed"]
samples = 3
seed = 11
threshold = 0.05
success_window = "1-2"

[[vary]]
key = "plant.m_p"
distribution = "uniform"
min = 0.7
max = 1.3
"""


@pytest.fixture
def sweep_file(tmp_path):
    (tmp_path / "short.toml").write_text(short_paper(horizon=2.0))
    path = tmp_path / "tiny.toml"
    path.write_text(SWEEP)
    return path


def test_samples_table(sweep_file):
    table = passim.sweep(sweep_file, threads=1)
    assert list(table)[:5] == ["sample", "run", "controller", "plant.m_p", "status"]
    assert list(table)[-1] == "effort"
    assert "rms_1-2_theta_r" in table and "max_0-1_theta_2" in table
    assert all(len(v) == 6 for v in table.values())
    assert table["sample"].tolist() == [0, 0, 1, 1, 2, 2]
    assert table["run"].tolist() == ["pid-disturbed", "apbc-disturbed"] * 3
    assert table["controller"].tolist() == ["pid", "apbc"] * 3
    m_p = table["plant.m_p"]
    assert np.all((0.7 <= m_p) & (m_p <= 1.3)) and m_p[0] == m_p[1] and m_p[0] != m_p[2]
    assert table["status"].tolist() == ["completed"] * 6
    assert np.all(np.isnan(table["diverged_at"]))
    assert table["success"].dtype == bool
    assert np.all(table["rms_1-2_theta_1"] > 0)
    both = passim.sweep(sweep_file, threads=2)
    assert all(np.array_equal(both[k], table[k], equal_nan=True) for k in table if table[k].dtype.kind == "f")


def test_shards_are_the_samples_of_the_whole(sweep_file):
    whole = passim.sweep(sweep_file)
    second = passim.sweep(sweep_file, shard=(2, 2))
    assert second["sample"].tolist() == [1, 1]
    assert np.array_equal(second["effort"], whole["effort"][2:4])


def test_every_lane_width_gives_the_same_table(sweep_file, monkeypatch):
    """The samples run in the lanes of the batched kernel (PASSIM_SIMD picks how many, as for
    `passim sweep`); every width gives the scalar loop's numbers, bit for bit."""
    tables = {}
    for width in ["scalar", "2", "4", "8"]:
        monkeypatch.setenv("PASSIM_SIMD", width)
        tables[width] = passim.sweep(sweep_file, threads=1)
    scalar = tables["scalar"]
    for width, table in tables.items():
        assert list(table) == list(scalar)
        for k in scalar:
            if scalar[k].dtype.kind == "f":
                assert np.array_equal(table[k].view(np.uint64), scalar[k].view(np.uint64)), (width, k)
            else:
                assert table[k].tolist() == scalar[k].tolist(), (width, k)


def test_a_bad_passim_simd_is_a_value_error(sweep_file, monkeypatch):
    monkeypatch.setenv("PASSIM_SIMD", "3")
    with pytest.raises(ValueError, match=r'PASSIM_SIMD = "3" is not allowed: expected scalar, 2, 4 or 8'):
        passim.sweep(sweep_file)


def test_sweep_errors(sweep_file, tmp_path):
    with pytest.raises(ValueError, match=r"`shard` = \(3, 2\)"):
        passim.sweep(sweep_file, shard=(3, 2))
    with pytest.raises(passim.ScenarioError, match="cannot read"):
        passim.sweep(tmp_path / "nothing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text(SWEEP.replace('key = "plant.m_p"', 'key = "plant.nothing"'))
    with pytest.raises(passim.ScenarioError, match="bad.toml"):
        passim.sweep(bad)


def test_a_sweep_with_sensors_has_the_drift_columns_of_the_cli(tmp_path):
    """With sensors in a run of the base scenario, `passim sweep` adds the drift of the
    adaptive estimates (alpha_hat_drift, alpha_hat_max, tau_hat_max); passim.sweep gives
    the same columns and values."""
    import csv
    import math
    import subprocess

    from conftest import passim_binary

    text = short_paper(horizon=2.0, sample_period=0.001)
    text = text.replace('name = "apbc-disturbed"\n', 'name = "apbc-disturbed"\nsensors = true\n', 1)
    text += "\n[sensors]\nseed = 5\nnoise_eta = [1e-3, 1e-3, 1e-3, 1e-3]\nnoise_v = [0.1, 0.1, 0.1, 0.1]\n"
    (tmp_path / "short.toml").write_text(text)
    path = tmp_path / "tiny.toml"
    path.write_text(SWEEP)
    table = passim.sweep(path, threads=1)
    assert list(table)[-4:] == ["alpha_hat_drift", "alpha_hat_max", "tau_hat_max", "effort"]
    out = tmp_path / "out"
    run = subprocess.run([str(passim_binary()), "sweep", str(path), "--out", str(out), "--no-plots", "--threads", "1"],
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    with open(out / "samples.csv", newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    assert list(table) == header
    for j, column in enumerate(header):
        for k, row in enumerate(body):
            mine, cli = table[column][k], row[j]
            if isinstance(mine, (float, np.floating)):
                same = (math.isnan(mine) and cli == "") or (cli != "" and float(cli) == mine)
            else:
                same = str(mine).lower() == cli.lower() or str(mine) == cli
            assert same, f"{column}[{k}]: {mine!r} vs {cli!r}"
    apbc = [k for k in range(len(body)) if table["run"][k] == "apbc-disturbed"]
    assert all(np.isfinite(table["alpha_hat_max"][k]) for k in apbc)


def test_a_run_named_by_name_is_the_run_of_its_index(tmp_path):
    (tmp_path / "short.toml").write_text(short_paper(horizon=2.0))
    gain = '\n[[vary]]\nkey = "run[{}].controller.gamma_d[0]"\ndistribution = "log-uniform"\nmin = 10.0\nmax = 100.0\n'
    tables = []
    for run in ["5", "apbc-disturbed"]:
        path = tmp_path / f"by-{run}.toml"
        path.write_text(SWEEP + gain.format(run))
        tables.append(passim.sweep(path, threads=1))
    by_index, by_name = tables
    assert "run[5].controller.gamma_d[0]" in by_name
    assert list(by_name) == list(by_index)
    assert all(np.array_equal(by_name[k], by_index[k], equal_nan=True) for k in by_index if by_index[k].dtype.kind == "f")
    path = tmp_path / "not-simulated.toml"
    path.write_text(SWEEP + gain.format("pbc-disturbed"))
    with pytest.raises(ValueError, match="which this sweep does not simulate"):
        passim.sweep(path)


URDF_SWEEP = """
name = "tiny-tiago"
scenario = "tiago-short.toml"
runs = ["pbc-payload", "apbc-payload"]
samples = 1
seed = 3
threshold = 0.05
success_window = "20-30"

[[vary]]
key = "payload[0].mass"
distribution = "grid"
values = [0.5, 3.0]

[[vary]]
key = "run[apbc-payload].controller.gamma_alpha.m"
distribution = "log-uniform"
min = 1.0
max = 100.0
"""


def test_a_urdf_sweep_gives_the_samples_csv_of_the_cli(tmp_path):
    """passim.sweep takes a sweep over a URDF scenario as `passim sweep` does: the same
    columns (metrics named by joint) and the same values, bit for bit."""
    import csv
    import math
    import subprocess

    from conftest import passim_binary
    from test_urdf_scenario import short_tiago

    short_tiago(tmp_path, horizon=0.3, payload_at=0.15)
    path = tmp_path / "tiny-tiago.toml"
    path.write_text(URDF_SWEEP)
    table = passim.sweep(path, threads=2)
    assert table["sample"].tolist() == [0, 0, 1, 1]
    assert table["run"].tolist() == ["pbc-payload", "apbc-payload"] * 2
    assert table["payload[0].mass"].tolist() == [0.5, 0.5, 3.0, 3.0]
    # The run named by name is written by its index, as in samples.csv.
    assert "run[6].controller.gamma_alpha.m" in table
    assert "rms_20-30_arm_7_joint" in table and "max_5-10_wheel_right_joint" in table
    out = tmp_path / "out"
    run = subprocess.run([str(passim_binary()), "sweep", str(path), "--out", str(out), "--no-plots", "--threads", "1"],
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    with open(out / "samples.csv", newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    assert list(table) == header
    assert len(body) == 4
    for j, column in enumerate(header):
        for k, row in enumerate(body):
            mine, cli = table[column][k], row[j]
            if isinstance(mine, (float, np.floating)):
                same = (math.isnan(mine) and cli == "") or (cli != "" and float(cli) == mine)
            else:
                same = str(mine).lower() == cli.lower() or str(mine) == cli
            assert same, f"{column}[{k}]: {mine!r} vs {cli!r}"
    assert passim.sweep(path, shard=(2, 2))["sample"].tolist() == [1, 1]


def test_a_bad_urdf_sweep_key_names_the_keys_there(tmp_path):
    from test_urdf_scenario import short_tiago

    short_tiago(tmp_path)
    path = tmp_path / "bad.toml"
    path.write_text(URDF_SWEEP.replace('key = "payload[0].mass"', 'key = "payload[0].weight"'))
    with pytest.raises(passim.ScenarioError, match=r"bad\.toml.*payload\[0\]\.weight"):
        passim.sweep(path)


def test_sweep_writes_the_directory_of_passim_sweep(sweep_file, tmp_path):
    """`passim.sweep(..., out=DIR)` writes what `passim sweep` writes, through the same
    output library: every file, byte for byte (figures included), whatever the threads;
    a shard's directory is the CLI shard's."""
    import subprocess

    from conftest import passim_binary
    from test_write import assert_same_directory

    def cli(out, *extra):
        run = subprocess.run([str(passim_binary()), "sweep", str(sweep_file), "--out", str(out), "--threads", "1",
                              *extra], capture_output=True, text=True, timeout=600)
        assert run.returncode == 0, run.stderr

    cli(tmp_path / "cli")
    table = passim.sweep(sweep_file, threads=2, out=tmp_path / "py")
    assert_same_directory(tmp_path / "py", tmp_path / "cli")
    assert list(table["sample"]) == [0, 0, 1, 1, 2, 2]
    assert (tmp_path / "py" / "rms-distribution.png").is_file()
    cli(tmp_path / "cli-shard", "--shard", "2/3", "--no-plots")
    passim.sweep(sweep_file, shard=(2, 3), out=tmp_path / "py-shard", plots=False)
    assert_same_directory(tmp_path / "py-shard", tmp_path / "cli-shard")
    # An existing directory with files of its own is refused unless force=True.
    with pytest.raises(ValueError, match="`out` = .*: directory exists and is not empty; pass force=True"):
        passim.sweep(sweep_file, out=tmp_path / "py", plots=False)
    passim.sweep(sweep_file, out=tmp_path / "py", force=True)
    assert_same_directory(tmp_path / "py", tmp_path / "cli")
