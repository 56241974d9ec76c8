"""passim from Python: the reduced dynamics of nonholonomic mobile manipulators, the
paper's controllers, scenario runs and sweeps, with NumPy arrays in and out.

Every number is computed by the Rust library; ``scenario.simulate(name).data`` holds the
same columns and the same values as the CSV that ``passim run`` writes.
"""

from ._native import (
    AdaptivePassivity,
    ComputedTorque,
    Controller,
    PassivityBased,
    Pid,
    Result,
    Robot,
    Scenario,
    ScenarioError,
    UrdfController,
    NeuralController,
    TaskController,
    UrdfScenario,
    __version__,
    animate,
    load_scenario,
    sweep,
)

__all__ = [
    "animate",
    "AdaptivePassivity",
    "ComputedTorque",
    "Controller",
    "PassivityBased",
    "Pid",
    "Result",
    "Robot",
    "Scenario",
    "ScenarioError",
    "UrdfController",
    "NeuralController",
    "TaskController",
    "UrdfScenario",
    "__version__",
    "load_scenario",
    "sweep",
]
