"""Reads a passim scenario file (TOML) into plain Python values for the peers.

Every number of the study comes from the scenario file (scenarios/paper.toml), as in
passim itself; the peers hold none of them. Only what the paper study uses is supported:
model `paper`, RK4 with a fixed step, continuous-time control, and the controllers
pid, pbc and apbc.
"""

import math
import os
import tomllib

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
DEFAULT_SCENARIO = os.path.join(REPO, "scenarios", "paper.toml")

ALPHA_NAMES = ["m_p", "m_1", "m_2", "I_p", "I_1", "I_2", "I_2a"]
DEFAULT_PARAMS = {
    "m_p": 12.0, "m_1": 12.0, "m_2": 2.0, "I_p": 1.2, "I_1": 0.12, "I_2": 0.12, "I_2a": 0.0,
    "r": 0.1, "D": 0.25, "l1": 0.5, "l2": 0.5, "g": 9.81,
}
WAVE_SIN, WAVE_COS = 0, 1
# Internal states of each controller: the PID integral; none; α̂ (7) and τ̂_p (4).
CONTROLLER_STATES = {"pid": 4, "pbc": 0, "apbc": 11}


def _harmonics(items):
    """[(amplitude, frequency, phase, wave)] with wave 0 = sin, 1 = cos (passim's defaults)."""
    out = []
    for h in items or []:
        wave = h.get("wave", "sin")
        if wave not in ("sin", "cos"):
            raise ValueError(f"unknown wave {wave!r}")
        out.append((float(h["amplitude"]), float(h["frequency"]), float(h.get("phase", 0.0)),
                    WAVE_SIN if wave == "sin" else WAVE_COS))
    return out


def _signal(sec):
    sec = sec or {}
    return {"offset": float(sec.get("offset", 0.0)), "rate": float(sec.get("rate", 0.0)),
            "harmonics": _harmonics(sec.get("harmonics"))}


def load(path=DEFAULT_SCENARIO, horizon=None):
    with open(path, "rb") as f:
        raw = tomllib.load(f)
    model = raw["model"]
    if model["name"] != "paper":
        raise ValueError("the peers implement model `paper` only")
    params = dict(DEFAULT_PARAMS)
    params.update({k: float(v) for k, v in model.get("params", {}).items()})
    plant = raw.get("plant", {})
    alpha_nominal = [params[n] for n in ALPHA_NAMES]
    alpha_plant = [params[n] * float(plant.get(n, 1.0)) for n in ALPHA_NAMES]
    sim = raw["simulation"]
    if sim.get("integrator", "rk4") != "rk4":
        raise ValueError("the peers implement RK4 only")
    if float(sim.get("sample_period", 0.0)) != 0.0:
        raise ValueError("the peers implement continuous-time control only")
    ini = raw["initial"]
    base = raw["reference"]["base"]
    dist = raw.get("disturbance", {})
    pert = raw.get("perturbation", {})
    runs = []
    for r in raw["run"]:
        c = dict(r["controller"])
        if c["type"] not in ("pid", "pbc", "apbc"):
            raise ValueError(f"controller {c['type']} is not implemented by the peers")
        if c["type"] == "apbc" and not (c.get("adapt_parameters", True) and c.get("adapt_disturbance", True)):
            raise ValueError("the peers implement apbc with both adaptation laws on")
        runs.append({"name": r["name"], "disturbance": bool(r.get("disturbance", False)),
                     "perturbation": bool(r.get("perturbation", False)), "controller": c})
    return {
        "name": raw["name"],
        "params": params,
        "alpha_nominal": alpha_nominal,
        "alpha_plant": alpha_plant,
        "initial": {"q": [float(v) for v in ini["q"]],
                    "wheels": [float(v) for v in ini.get("wheels", [0.0, 0.0])],
                    "v": [float(v) for v in ini.get("v", [0.0] * 4)]},
        "base": {"speed": float(base["speed"]), "yaw_rate": float(base["yaw_rate"]),
                 "heading0": float(base["heading0"])},
        "theta_1": _signal(raw["reference"].get("theta_1")),
        "theta_2": _signal(raw["reference"].get("theta_2")),
        "disturbance": {"start": float(dist.get("start", 0.0)), "scale": float(dist.get("scale", 1.0)),
                        "channels": [_harmonics(dist.get(k)) for k in ("tau_r", "tau_l", "tau_1", "tau_2")]},
        "perturbation": {"start": float(pert.get("start", 0.0)),
                         "channels": [_harmonics(pert.get(k)) for k in ALPHA_NAMES]},
        "horizon": float(sim["horizon"]) if horizon is None else float(horizon),
        "step": float(sim["step"]),
        "output_interval": float(sim["output_interval"]),
        "runs": runs,
    }


def wheel_rates(sc):
    p, b = sc["params"], sc["base"]
    return ((b["speed"] + p["D"] * b["yaw_rate"]) / p["r"], (b["speed"] - p["D"] * b["yaw_rate"]) / p["r"])


# Output columns written by both peers (a subset of passim's CSV, same names).
COLUMNS = ["t", "theta_r", "theta_l", "theta_1", "theta_2", "theta_r_d", "theta_l_d", "theta_1_d",
           "theta_2_d", "e_r", "e_l", "e_1", "e_2", "tau_r", "tau_l", "tau_1", "tau_2", "x", "y", "theta",
           "effort"]


def write_csv(path, rows):
    with open(path, "w") as f:
        f.write(",".join(COLUMNS) + "\n")
        for row in rows:
            f.write(",".join(repr(float(v)) for v in row) + "\n")


def rround(x):
    """Rust's f64::round (half away from zero), for the non-negative values used here."""
    return int(math.floor(x + 0.5))


def step_counts(sc):
    h = sc["step"]
    n_steps = rround(sc["horizon"] / h)
    out_every = max(1, rround(sc["output_interval"] / h))
    return n_steps, out_every


def break_steps(sc, run):
    """Steps k+1 that end on a switch-on time (their last RK4 stage sees the left limit)."""
    h = sc["step"]
    b = []
    if run["disturbance"]:
        b.append(rround(sc["disturbance"]["start"] / h))
    if run["perturbation"]:
        b.append(rround(sc["perturbation"]["start"] / h))
    return b


def left_limit(t):
    return math.nextafter(t, -math.inf)


def initial_state(sc, controller):
    """The closed-loop state at t = 0, [x, y, θr, θl, θ1, θ2, ωr, ωl, ω1, ω2, ∫‖τ‖²dt, z], as
    passim builds it: z is zero but for apbc's α̂, which starts at the nominal α."""
    ini = sc["initial"]
    x = np.zeros(11 + CONTROLLER_STATES[controller])
    x[0], x[1] = ini["q"][0], ini["q"][1]
    x[2], x[3] = ini["wheels"]
    x[4], x[5] = ini["q"][3], ini["q"][4]
    x[6:10] = ini["v"]
    if controller == "apbc":
        x[11:18] = sc["alpha_nominal"]
    return x


def single_break_step(sc, run):
    """The one step whose last stage sees the left limit, or -1 (the numba peers support
    one switch-on time per run)."""
    breaks = break_steps(sc, run)
    if len(set(breaks)) > 1:
        raise ValueError("the numba peers support one switch-on step")
    return breaks[0] if breaks else -1
