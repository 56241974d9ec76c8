"""Shared helpers for the reference generators: parameters, random states, JSON output.

Nothing physical lives here; the dynamics are computed independently in
`pinocchio_rigid.py` (rigid-body algorithms) and `sympy_models.py` (Lagrange
equations from the energies).
"""

import json
import math
import os

import numpy as np

# Parameter names in the contract's order (docs/spec: model.md) and their defaults.
PARAM_NAMES = ["m_p", "m_1", "m_2", "I_p", "I_1", "I_2", "I_2a", "r", "D", "l1", "l2", "g"]
DEFAULTS = {
    "m_p": 12.0,
    "m_1": 12.0,
    "m_2": 2.0,
    "I_p": 1.2,
    "I_1": 0.12,
    "I_2": 0.12,
    "I_2a": 0.0,
    "r": 0.1,
    "D": 0.25,
    "l1": 0.5,
    "l2": 0.5,
    "g": 9.81,
}

# Number of cases per file; the first half use DEFAULTS, the second half random parameters.
N_CASES = 20

REPO_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DATA_DIR = os.path.join(REPO_ROOT, "crates", "passim", "tests", "data")


def default_params():
    return dict(DEFAULTS)


def random_params(rng):
    """Masses and inertias scaled by U[0.5, 2], I_2a ~ U[0, 0.05],
    r, D, l1, l2 scaled by U[0.7, 1.5], g kept (probability 1/2) or scaled by U[0.5, 1.5]."""
    p = {}
    for name in ["m_p", "m_1", "m_2", "I_p", "I_1", "I_2"]:
        p[name] = DEFAULTS[name] * float(rng.uniform(0.5, 2.0))
    p["I_2a"] = float(rng.uniform(0.0, 0.05))
    for name in ["r", "D", "l1", "l2"]:
        p[name] = DEFAULTS[name] * float(rng.uniform(0.7, 1.5))
    keep_g = float(rng.random()) < 0.5
    g_scale = float(rng.uniform(0.5, 1.5))  # always drawn, so the stream does not branch
    p["g"] = DEFAULTS["g"] if keep_g else DEFAULTS["g"] * g_scale
    return {name: p[name] for name in PARAM_NAMES}


def params_for_case(k, rng):
    """Case k < N_CASES/2: defaults; otherwise a random parameter set drawn from rng."""
    return default_params() if k < N_CASES // 2 else random_params(rng)


def random_q(rng):
    """x, y in [-2, 2] m; theta, theta1, theta2 in [-pi, pi]."""
    xy = rng.uniform(-2.0, 2.0, 2)
    ang = rng.uniform(-math.pi, math.pi, 3)
    return [float(a) for a in xy] + [float(a) for a in ang]


def _fmt(value):
    return json.dumps(value, allow_nan=False)


def write_json(path, generator, model, cases):
    """Write {"generator", "model", "cases"} with one key per line and matrices inline.

    Floats are written by Python's float repr (shortest string that round-trips)."""
    lines = ["{", f'  "generator": {_fmt(generator)},', f'  "model": {_fmt(model)},', '  "cases": [']
    for i, case in enumerate(cases):
        lines.append("    {")
        keys = list(case.keys())
        for j, key in enumerate(keys):
            sep = "," if j + 1 < len(keys) else ""
            lines.append(f"      {_fmt(key)}: {_fmt(case[key])}{sep}")
        lines.append("    }" + ("," if i + 1 < len(cases) else ""))
    lines.append("  ]")
    lines.append("}")
    text = "\n".join(lines) + "\n"
    # Round-trip check: the text is valid JSON and reproduces every value exactly.
    parsed = json.loads(text)
    assert parsed["cases"] == json.loads(json.dumps(cases)), "JSON round trip failed"
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w", encoding="utf-8", newline="\n") as f:
        f.write(text)


def tolist(a):
    """numpy array -> nested lists of Python floats."""
    return np.asarray(a, dtype=float).tolist()
