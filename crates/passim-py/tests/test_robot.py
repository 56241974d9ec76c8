"""Robot: shapes, symmetry of D, the regressor identity, forward dynamics, parameters, URDF."""

import numpy as np
import pytest

import passim
from conftest import ROBOTS

RNG = np.random.default_rng(7)


def robots():
    return [passim.Robot.paper(), passim.Robot.rigid(), passim.Robot.from_urdf(ROBOTS / "tiago" / "tiago.urdf")]


def random_state(robot):
    nq, n = len(robot.configuration), len(robot.coordinates)
    return RNG.uniform(-1, 1, nq), RNG.uniform(-1, 1, n)


@pytest.mark.parametrize("robot", robots(), ids=lambda r: r.kind)
def test_shapes_and_symmetric_positive_definite_d(robot):
    n = len(robot.coordinates)
    for _ in range(5):
        q, v = random_state(robot)
        d, f, nn = robot.reduced(q, v)
        assert d.shape == (n, n) and f.shape == (n, n) and nn.shape == (n,)
        assert np.allclose(d, d.T, rtol=0, atol=1e-12 * np.abs(d).max())
        assert np.linalg.eigvalsh(d).min() > 0


@pytest.mark.parametrize("robot", robots(), ids=lambda r: r.kind)
def test_regressor_identity(robot):
    n = len(robot.coordinates)
    for _ in range(5):
        q, v = random_state(robot)
        vr, vr_dot = RNG.uniform(-1, 1, n), RNG.uniform(-1, 1, n)
        d, f, nn = robot.reduced(q, v)
        y = robot.regressor(q, v, vr, vr_dot)
        assert y.shape == (n, len(robot.alpha_names)) == (n, robot.alpha.size)
        lhs = y @ robot.alpha
        rhs = d @ vr_dot + f @ vr + nn
        assert np.allclose(lhs, rhs, rtol=1e-9, atol=1e-9 * (1 + np.abs(rhs).max()))


@pytest.mark.parametrize("robot", robots(), ids=lambda r: r.kind)
def test_forward_inverts_the_dynamics(robot):
    q, v = random_state(robot)
    tau = RNG.uniform(-5, 5, len(robot.coordinates))
    d, f, nn = robot.reduced(q, v)
    vdot = robot.forward(q, v, tau)
    assert np.allclose(d @ vdot + f @ v + nn, tau, rtol=1e-9, atol=1e-9)


def test_tiago_names_its_coordinates():
    tiago = passim.Robot.from_urdf(str(ROBOTS / "tiago" / "tiago.urdf"))
    assert tiago.kind == "urdf"
    assert len(tiago.coordinates) == 12
    assert tiago.configuration[:3] == ["x", "y", "theta"]
    assert tiago.configuration[3:] == tiago.coordinates


def test_parameters_and_with_parameters():
    paper = passim.Robot.paper()
    assert paper.coordinates == ["theta_r", "theta_l", "theta_1", "theta_2"]
    heavier = paper.with_parameters(m_p=13.0)
    assert heavier.parameters["m_p"] == 13.0
    assert paper.parameters["m_p"] != 13.0
    assert {k: v for k, v in heavier.parameters.items() if k != "m_p"} == {
        k: v for k, v in paper.parameters.items() if k != "m_p"
    }
    q, v = np.array([0, 0, 0.3, 0.2, 0.4]), np.array([1.0, -0.5, 0.2, 0.1])
    assert not np.array_equal(paper.reduced(q, v)[0], heavier.reduced(q, v)[0])
    tiago = passim.Robot.from_urdf(ROBOTS / "tiago" / "tiago.urdf")
    name = next(iter(tiago.parameters))
    changed = tiago.with_parameters(**{name: tiago.parameters[name] * 2})
    assert changed.parameters[name] == tiago.parameters[name] * 2


def test_bad_parameters_raise_value_error_with_the_library_message():
    with pytest.raises(ValueError, match=r"parameter `m_p` = -1 is not allowed: expected a finite number > 0"):
        passim.Robot.paper().with_parameters(m_p=-1.0)
    with pytest.raises(ValueError, match=r"unknown parameter `mass`"):
        passim.Robot.rigid().with_parameters(mass=1.0)
    with pytest.raises(ValueError, match=r"unknown parameter `mass`"):
        passim.Robot.from_urdf(ROBOTS / "tiago" / "tiago.urdf").with_parameters(mass=1.0)


def test_wrong_shapes_and_nan_are_refused_by_name():
    r = passim.Robot.rigid()
    q, v = np.zeros(5), np.zeros(4)
    with pytest.raises(ValueError, match=r"`q` has 4 entries; expected 5"):
        r.reduced(np.zeros(4), v)
    with pytest.raises(ValueError, match=r"`v` has 5 entries; expected 4"):
        r.reduced(q, np.zeros(5))
    with pytest.raises(ValueError, match=r"`v_r_dot\[1\]` = NaN"):
        r.regressor(q, v, v, [0, np.nan, 0, 0])
    with pytest.raises(ValueError, match=r"`tau\[3\]` = inf"):
        r.forward(q, v, [0, 0, 0, np.inf])
    tiago = passim.Robot.from_urdf(ROBOTS / "tiago" / "tiago.urdf")
    with pytest.raises(ValueError, match=r"`q` has 5 entries; expected 15"):
        tiago.reduced(q, np.zeros(12))


def test_bad_urdf_paths_raise_value_error(tmp_path):
    with pytest.raises(ValueError, match="missing.urdf"):
        passim.Robot.from_urdf(tmp_path / "missing.urdf")
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'/></robot")
    with pytest.raises(ValueError, match="bad.urdf"):
        passim.Robot.from_urdf(bad)


def test_a_urdf_with_a_massless_moving_link_raises_value_error(tmp_path):
    # paper-rigid.urdf with link2's <inertial> removed: theta2 moves no mass, D is singular.
    text = (ROBOTS / "paper-rigid.urdf").read_text()
    start = text.index('<link name="link2">')
    end = text.index("</link>", start) + len("</link>")
    massless = tmp_path / "massless.urdf"
    massless.write_text(text[:start] + '<link name="link2"/>' + text[end:])
    with pytest.raises(ValueError, match=r"massless\.urdf: joint `theta2` moves link `link2` with total mass 0 kg"):
        passim.Robot.from_urdf(massless)


def test_a_xacro_file_raises_value_error(tmp_path):
    xacro = tmp_path / "robot.urdf.xacro"
    xacro.write_text(
        '<robot name="r" xmlns:xacro="http://www.ros.org/wiki/xacro">\n'
        '  <xacro:include filename="arm.xacro"/>\n'
        "</robot>\n"
    )
    with pytest.raises(ValueError, match=r"line 2: element `<xacro:include>` .* is xacro, not URDF"):
        passim.Robot.from_urdf(xacro)


@pytest.mark.parametrize("robot", robots(), ids=lambda r: r.kind)
def test_frame_jacobian_is_the_derivative_of_the_position(robot):
    """[ṗ; ω] = J v: the position's central difference along q̇ = S v (S from J of the base)."""
    name = "end_effector" if robot.kind != "urdf" else "arm_tool_link"
    assert name in robot.frames
    n = len(robot.coordinates)
    q, v = random_state(robot)
    f = robot.frame(q, v, name)
    assert f["frame"] == name
    assert f["position"].shape == (3,) and f["rotation"].shape == (3, 3)
    assert f["jacobian"].shape == (6, n) and f["bias"].shape == (6,)
    assert np.allclose(f["rotation"].T @ f["rotation"], np.eye(3), atol=1e-12)
    # q̇ = S v: the base frame's twist gives ẋ, ẏ, θ̇; the other coordinates move at v
    # (the built-in models' q has no wheel angles).
    base = robot.frames[0] if robot.kind == "urdf" else "base"
    twist = robot.frame(q, v, base)["jacobian"] @ v
    skip = n + 3 - len(q)
    qdot = np.concatenate([twist[:2], [twist[5]], v[skip:]])
    h = 1e-6
    hi = robot.frame(q + h * qdot, v, name)["position"]
    lo = robot.frame(q - h * qdot, v, name)["position"]
    assert np.allclose((hi - lo) / (2 * h), (f["jacobian"] @ v)[:3], atol=1e-7)


def test_frame_refuses_bad_input():
    robot = passim.Robot.paper()
    with pytest.raises(ValueError, match="unknown frame `hand`"):
        robot.frame(np.zeros(5), np.zeros(4), "hand")
    with pytest.raises(ValueError, match="`v` has 3 entries"):
        robot.frame(np.zeros(5), np.zeros(3), "base")
    with pytest.raises(ValueError, match="finite"):
        robot.frame(np.array([0, 0, np.nan, 0, 0]), np.zeros(4), "base")
