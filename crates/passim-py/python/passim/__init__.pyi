"""Type stubs of passim (the native module ``passim._native``)."""

from os import PathLike
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

_Path = Union[str, PathLike]
_Vec = Union[Sequence[float], npt.NDArray[np.float64]]
_Array = npt.NDArray[np.float64]

class ScenarioError(ValueError):
    """A scenario or sweep file that cannot be read or is not valid; the message names
    the file, the key and the allowed range."""

class Robot:
    """A mobile manipulator: ``D(q) v̇ + F(q, v) v + N(q) = τ``.

    ``q`` has the entries named by ``configuration``, ``v`` and ``τ`` those named by
    ``coordinates`` (η: the wheel angles, then the arm joints).
    """

    @staticmethod
    def paper() -> Robot:
        """The paper's model, its energies as written, default parameters."""
    @staticmethod
    def rigid() -> Robot:
        """The consistent rigid-body model, default parameters."""
    @staticmethod
    def from_urdf(
        path: _Path, wheels: Optional[Tuple[str, str]] = None, wheel_radius: Optional[float] = None
    ) -> Robot:
        """A robot read from a URDF file; ``wheels`` = (right, left) wheel joints."""
    @property
    def kind(self) -> str:
        """``"paper"``, ``"rigid"`` or ``"urdf"``."""
    @property
    def coordinates(self) -> List[str]:
        """Names of the reduced coordinates η (entries of ``v`` and ``τ``)."""
    @property
    def configuration(self) -> List[str]:
        """Names of the configuration ``q``."""
    @property
    def parameters(self) -> Dict[str, float]:
        """The named parameters."""
    @property
    def alpha_names(self) -> List[str]:
        """Names of the inertial parameters α (columns of the regressor)."""
    @property
    def alpha(self) -> _Array:
        """α, with ``regressor(...) @ alpha == D v̇_r + F v_r + N``."""
    def with_parameters(self, **changes: float) -> Robot:
        """A copy with the named parameters changed (``ValueError`` out of range)."""
    def reduced(self, q: _Vec, v: _Vec) -> Tuple[_Array, _Array, _Array]:
        """``(D, F, N)``: n×n, n×n and n."""
    def regressor(self, q: _Vec, v: _Vec, v_r: _Vec, v_r_dot: _Vec) -> _Array:
        """``Y`` (n × len(alpha)) with ``Y α = D v̇_r + F v_r + N``."""
    def forward(self, q: _Vec, v: _Vec, tau: _Vec) -> _Array:
        """``v̇ = D⁻¹(τ − F v − N)``."""
    @property
    def frames(self) -> List[str]:
        """Names ``frame`` knows: the URDF's links, or base, link1, link2, end_effector."""
    def frame(self, q: _Vec, v: _Vec, name: str) -> Dict[str, Any]:
        """Frame kinematics (docs/task-space.md): ``frame``, ``position`` (3), ``rotation``
        (3×3, axes as columns), ``jacobian`` (6 × n, rows ``[ṗ; ω]``, world-aligned, so
        ``[ṗ; ω] = jacobian @ v``) and ``bias`` (6, ``J̇ v``: ``[p̈; ω̇]`` when ``v̇ = 0``).
        ``ValueError`` for an unknown frame."""

class Controller:
    """A tracking controller of η on any robot: the built-in models and URDF robots (the
    base class of the four keyword laws; ``Scenario.controller(name)`` returns one for
    every run, ``Controller`` itself for
    the laws without a keyword class, e.g. the neural ``apbc-rbf`` and ``rbf``). Arrays
    have one entry per coordinate (``coordinates``)."""

    @property
    def name(self) -> str:
        """``pid``, ``pbc``, ``apbc``, ``computed-torque``, ``apbc-rbf`` or ``rbf``."""
    @property
    def coordinates(self) -> List[str]:
        """The robot's coordinates η (as ``Robot.coordinates``)."""
    @property
    def frame(self) -> Optional[str]:
        """The frame a task-space controller (``task-pbc``, ``task-apbc``,
        ``task-kinematic``) tracks; ``None`` for the joint-space laws."""
    @property
    def state(self) -> Dict[str, _Array]:
        """``integral`` (PID), ``alpha_hat`` and ``tau_hat`` (adaptive, also
        ``task-apbc``), ``weights`` (neural: ``Ŵ`` flattened), ``eta_c`` (the commanded
        coordinates of ``task-kinematic``); else empty."""
    def reset(self) -> None:
        """Back to the initial internal state."""
    def step(
        self,
        t: float,
        q: _Vec,
        v: _Vec,
        eta_d: _Vec,
        v_d: _Vec,
        a_d: _Vec,
        dt: float,
        base: Optional[_Vec] = None,
    ) -> _Array:
        """One sample of the sampled-data controller.

        Returns the torque at ``t`` for η = ``q``, rates ``v`` and the reference
        ``eta_d, v_d, a_d``, and advances the internal state over ``dt`` with its rate at
        ``t`` held (zero-order hold, as ``[simulation] sample_period``; and back into a
        projection's set); the caller holds the torque over ``dt``. A task-space
        controller also needs the root frame's measured pose ``base = [x, y, θ]`` (its
        frame and its reference at ``t``; ``ValueError`` without it); the others ignore
        it.
        """

UrdfController = Controller
"""The name of ``Controller`` in earlier versions (URDF robots' controllers)."""
NeuralController = Controller
"""The name of ``Controller`` in earlier versions (the paper's neural controllers)."""
TaskController = Controller
"""The name of ``Controller`` in earlier versions (the paper's task-space controllers)."""

class Pid(Controller):
    """``τ = kp(η_d − η) + ki ∫(η_d − η) dt + kd(v_d − v)``. Every keyword law takes any
    ``robot`` (default ``Robot.paper()``): one gain per coordinate (4 on the built-in
    models), ``gamma_alpha`` one per entry of ``robot.alpha_names`` (10 per
    body of a URDF robot)."""

    def __init__(self, *, kp: _Vec, ki: _Vec, kd: _Vec, robot: Optional[Robot] = None) -> None: ...

class PassivityBased(Controller):
    """``τ = D̂ v̇_r + F̂ v_r + N̂ − kd1 s`` with the nominal model of ``robot``
    (default ``Robot.paper()``)."""

    def __init__(self, *, gamma: _Vec, kd1: _Vec, robot: Optional[Robot] = None) -> None: ...

class AdaptivePassivity(Controller):
    """``τ = Y α̂ − kd1 s − τ̂_p``, ``α̂̇ = −Γ_α Yᵀ s``, ``τ̂̇_p = Γ_d s``."""

    def __init__(
        self,
        *,
        gamma: _Vec,
        kd1: _Vec,
        gamma_alpha: _Vec,
        gamma_d: _Vec,
        adapt_parameters: bool = True,
        adapt_disturbance: bool = True,
        robot: Optional[Robot] = None,
    ) -> None: ...

class ComputedTorque(Controller):
    """``τ = D̂(v̇_d − kd ė − kp e) + F̂ v + N̂``."""

    def __init__(self, *, kp: _Vec, kd: _Vec, robot: Optional[Robot] = None) -> None: ...

class Result:
    """The outcome and output table of one run."""

    name: str
    controller: str
    status: str
    """``"completed"`` or ``"diverged"``."""
    diverged_at: Optional[float]
    reason: Optional[str]
    steps: int
    data: Dict[str, _Array]
    """Column → 1-D array: the columns and values of the run's CSV (``passim run``)."""
    def to_pandas(self) -> Any:
        """The table as a ``pandas.DataFrame``."""
    def view(
        self,
        path: _Path,
        fps: int = 60,
        mesh_paths: Optional[Sequence[_Path]] = None,
        force: bool = False,
    ) -> None:
        """Writes the run's 3-D replay to ``path`` (ending in ``.html``): one self-contained
        page, the one ``passim view`` writes for an output directory of the same run but
        for its title (which names the scenario file instead of the directory), drawn from
        the columns of ``data``. ``fps``: frames per second, 1 to 120 (never more than the
        table's rows); ``mesh_paths``: folders holding a URDF robot's ``package://`` meshes
        (``--mesh-path``); an existing file is overwritten only with ``force=True``. Bad
        arguments raise ``ValueError`` with the CLI's messages. ``docs/view.md``."""

class Scenario:
    """The runs of a study file, on one of the paper's models (``[model] name = …``) or on
    a robot read from a URDF file (``[model] urdf = "…"``).

    ``simulate(name).data`` has the columns and values of ``passim run``'s CSV for the
    same file (named by joint for a URDF robot). ``controller(name)`` gives the run's
    controller (a ``Controller``) with ``step`` for your own loop; the keyword
    constructors (``Pid(..., robot=...)``, …) take its robot too."""

    @property
    def name(self) -> str: ...
    @property
    def runs(self) -> List[str]:
        """Run names, in the file's order."""
    @property
    def coordinates(self) -> List[str]:
        """Names of η as the table's columns name them: ``theta_r, theta_l, theta_1,
        theta_2`` for the paper's models; the right and left wheel joints, then every
        other movable joint, for a URDF robot."""
    @property
    def robot(self) -> Robot:
        """The scenario's robot with its nominal parameters (a URDF robot's from its
        file)."""
    @property
    def sample_period(self) -> float:
        """``[simulation] sample_period`` (s); 0 for continuous-time control."""
    def simulate(self, name: str) -> Result:
        """Simulates one run (GIL released)."""
    def simulate_all(self, threads: Optional[int] = None) -> List[Result]:
        """Simulates every run in parallel; results in the file's order."""
    def reference(self, t: float) -> Tuple[_Array, _Array, _Array]:
        """The reference at ``t``: ``(eta_d, v_d, a_d)``, one entry per coordinate (the
        wheels at the constant rates of the base's path)."""
    def controller(self, name: str) -> Controller:
        """The run's controller on the scenario's nominal robot, at its initial state (a
        ``Controller``: ``Pid``, … for the keyword laws; the neural and task-space laws
        as the library's general-loop controller); ``ValueError`` for an unknown run."""
    def view(
        self,
        path: _Path,
        runs: Optional[Sequence[str]] = None,
        fps: int = 60,
        mesh_paths: Optional[Sequence[_Path]] = None,
        force: bool = False,
        threads: Optional[int] = None,
    ) -> None:
        """Simulates the runs named (every run by default; each once, in the order given)
        on ``threads`` worker threads and writes them in one 3-D replay page, as
        ``Result.view`` (the page of ``passim view DIR --run …``). A URDF robot is drawn
        from the scenario's URDF (relative to the scenario file), its ``package://``
        meshes looked up in ``mesh_paths``. An unknown run or an empty ``runs`` raises
        ``ValueError``; arguments are checked before simulating."""
    def figure(
        self,
        path: _Path,
        kind: str,
        runs: Sequence[str],
        title: Optional[str] = None,
        time: Optional[Tuple[float, float]] = None,
        force: bool = False,
        threads: Optional[int] = None,
    ) -> None:
        """Simulates the runs named and draws one figure of them into ``path`` (ending in
        ``.png`` or ``.svg``), as a ``[[figure]]`` entry of this ``kind`` is drawn by
        ``passim run`` (the same bytes): ``tracking``, ``errors``, ``log-errors``,
        ``torques``, ``path``, ``alpha``, ``disturbance-estimate``, ``lyapunov``,
        ``rbf-weights``; ``time``: the window ``(t0, t1)`` shown (s); ``title``: default
        the scenario's name and the kind. An existing file is overwritten only with
        ``force=True``. ``ValueError`` for a bad argument, with the rules of
        ``[[figure]]`` (``docs/scenario.md``)."""
    def write(
        self,
        out: _Path,
        force: bool = False,
        threads: Optional[int] = None,
        plots: bool = True,
    ) -> Dict[str, Any]:
        """Runs the whole study and writes its output directory ``out`` as ``passim run``
        does, through the same library: a CSV per run, ``summary.json``, ``report.md``,
        the figures (unless ``plots=False``), ``scenario.toml`` (and a URDF robot's copy)
        and ``manifest.json``, with the command line's bytes. ``out`` must be empty or
        absent unless ``force=True``. Returns ``{"status": {run: status}, "figures":
        [file, ...], "warnings": [line, ...]}``; a diverged run is a status, not an
        exception. ``ValueError`` for a bad argument or output directory (the CLI's
        messages), ``OSError`` when a file cannot be written."""

UrdfScenario = Scenario
"""The earlier name of ``Scenario`` for URDF robots, kept as an alias."""

def animate(
    dir: _Path,
    run: str,
    out: Optional[_Path] = None,
    fps: int = 10,
    force: bool = False,
    scenario: Optional[_Path] = None,
) -> Dict[str, Any]:
    """Draws run ``run`` of the study in the output directory ``dir`` (of ``passim run``
    or ``Scenario.write``) as an animated GIF, the bytes of ``passim animate DIR RUN``:
    ``out`` (default ``DIR/RUN.gif``), ``fps`` 1 to 50, an existing file overwritten only
    with ``force=True``, ``scenario`` for a directory without ``scenario.toml``. Returns
    ``{"path", "frames", "size", "frame_ms", "speed", "bytes"}``; ``ValueError`` for bad
    arguments (``docs/animation.md``)."""

def load_scenario(path: _Path) -> Scenario:
    """Reads and validates a scenario file (``ScenarioError`` when invalid), whatever its
    robot."""

def sweep(
    path: _Path,
    threads: Optional[int] = None,
    shard: Optional[Tuple[int, int]] = None,
    pandas: bool = False,
    out: Optional[_Path] = None,
    force: bool = False,
    plots: bool = True,
) -> Any:
    """Runs a sweep file; the samples table (columns of ``samples.csv``) as a dict of
    1-D arrays, or a DataFrame with ``pandas=True``. The samples run in the SIMD lanes of
    the batched kernel as in ``passim sweep`` (``PASSIM_SIMD`` = scalar, 2, 4 or 8 picks
    the width; another value raises ``ValueError``); the numbers are the scalar loop's.
    A sweep over a URDF scenario gives its ``samples.csv`` columns, named by joint. With
    ``out``, also writes the output directory of ``passim sweep`` there, byte for byte
    (``samples.csv``, ``summary.json``, ``summary.md``, the figures unless
    ``plots=False``, the inputs' copies, ``sweep.json``); a non-empty existing directory
    only with ``force=True`` (else ``ValueError``)."""
