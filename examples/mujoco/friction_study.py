"""Where the no-slip model stops holding: passim's controllers on the paper's robot in
MuJoCo, over a grid of floor friction coefficients and disturbance scales, against passim's
own no-slip simulation of the same runs. Writes a table (CSV) and two figures.

    pip install ./crates/passim-py mujoco matplotlib
    python examples/mujoco/friction_study.py --out mujoco-study     # about 10 min on one core

The MJCF, the controllers' loop and the slip and lift detectors are those of
`passim_mujoco.py` (docs/mujoco.md). Every case is a 30-s run; RMS errors are over
t >= 15 s. A case "diverged" when a tracking error passed 1000 rad or MuJoCo's state became
non-finite; its time is recorded.
"""

import argparse
import csv
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import passim_mujoco as pm  # noqa: E402

import passim  # noqa: E402

FRICTIONS = (1.0, 0.7, 0.5, 0.4, 0.3, 0.25, 0.2, 0.15, 0.1)
CONTROLLERS = ("pid-disturbed", "pbc-disturbed", "apbc-disturbed")
SCALES = (1.0, 2.0, 4.0)
HORIZON = 30.0
LATE = 15.0
COLORS = {"pid": "#1f77b4", "pbc": "#2ca02c", "apbc": "#ff7f0e"}


def series(run, mu, scale, on_reference=True, tmp=Path("/tmp")):
    """passim's and MuJoCo's error series of one case, with MuJoCo's slip and lift."""
    path = tmp / f"passim-mujoco-study-{scale}-{on_reference}.toml"
    path.write_text(pm.scenario_text(HORIZON, scale, on_reference))
    scenario = passim.load_scenario(path)
    data = scenario.simulate(run).data
    e_passim = np.stack([data[f"e_{j}"] for j in pm.JOINTS], axis=1)
    e_mj, slip, lift = pm.run_mujoco(scenario, run, data, mu)
    return data["t"], e_passim, e_mj, slip, lift


def case_row(run, mu, scale, on_reference=True):
    t, e_passim, e_mj, slip, lift = series(run, mu, scale, on_reference)
    completed = len(e_mj) == len(t)
    row = {
        "run": run,
        "start": "reference" if on_reference else "rest",
        "mu": mu,
        "scale": scale,
        "completed": completed,
        "diverged_at": "" if completed else f"{t[len(e_mj) - 1]:.3f}",
        "max_slip": f"{slip.max():.6g}",
        "max_lift": f"{lift.max():.6g}",
    }
    rp, rm = pm.rms(e_passim, t, LATE), pm.rms(e_mj, t, LATE)
    for k, j in enumerate(pm.JOINTS):
        row[f"rms_passim_{j}"] = f"{rp[k]:.6g}"
        row[f"rms_mujoco_{j}"] = f"{rm[k]:.6g}" if completed else ""
    return row


def cases():
    """Each controller over the friction grid at the paper's disturbance; APBC over the
    grid at 2x and 4x; each controller from the paper's initial state (at rest) at mu = 1."""
    out = [(run, mu, 1.0, True) for mu in FRICTIONS for run in CONTROLLERS]
    out += [("apbc-disturbed", mu, s, True) for s in SCALES[1:] for mu in FRICTIONS]
    out += [(run, 1.0, 1.0, False) for run in CONTROLLERS]
    return out


def figure_friction(rows, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_e, ax_s) = plt.subplots(1, 2, figsize=(11, 4.2))
    for run in CONTROLLERS:
        kind = run.split("-")[0]
        for scale, style in zip(SCALES, ("-", "--", ":")):
            sel = [r for r in rows if r["run"] == run and r["scale"] == scale and r["start"] == "reference"]
            if not sel:
                continue
            mu = np.array([r["mu"] for r in sel])
            e_mj = np.array([float(r["rms_mujoco_r"]) if r["completed"] else np.nan for r in sel])
            e_ps = np.array([float(r["rms_passim_r"]) for r in sel])
            slip = np.array([float(r["max_slip"]) for r in sel])
            label = f"{kind}, {scale:g}× dist."
            ax_e.plot(mu, e_mj, style, marker="o", color=COLORS[kind], label=f"{label} (MuJoCo)")
            ax_e.plot(mu, e_ps, style, color=COLORS[kind], alpha=0.35, linewidth=4)
            done = np.array([r["completed"] for r in sel])
            ax_e.plot(mu[~done], np.full((~done).sum(), 1.0), "x", color=COLORS[kind], markersize=9)
            # A diverged run's slip is the blow-up's, not a contact measurement: drawn as x at the top.
            ax_s.plot(mu, np.where(done, slip, np.nan), style, marker="o", color=COLORS[kind], label=label)
            ax_s.plot(mu[~done], np.full((~done).sum(), 1.0), "x", color=COLORS[kind], markersize=9)
    ax_e.set_xscale("log")
    ax_e.set_yscale("log")
    ax_e.set_xlabel("floor friction coefficient μ")
    ax_e.set_ylabel("RMS e_R over t ≥ 15 s (rad)")
    ax_e.set_title("Tracking error: MuJoCo (markers), passim no-slip (wide bands); × = diverged")
    ax_e.title.set_fontsize(9)
    ax_e.legend(fontsize=7)
    ax_s.set_xscale("log")
    ax_s.set_yscale("log")
    ax_s.axhline(0.05, color="grey", linewidth=0.8)
    ax_s.text(0.1, 0.06, "slip detector threshold 0.05 m/s", fontsize=7, color="grey")
    ax_s.set_xlabel("floor friction coefficient μ")
    ax_s.set_ylabel("max contact-point speed (m/s)")
    ax_s.set_ylim(3e-3, 1.6)
    ax_s.set_title("Wheel slip in MuJoCo (× = diverged)")
    ax_s.title.set_fontsize(9)
    ax_s.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def figure_comparison(path):
    """Error time series of APBC at mu = 1.0 and mu = 0.3, passim vs MuJoCo."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(11, 6), sharex=True)
    labels = ["θ_R", "θ_L", "θ_1", "θ_2"]
    for mu, style in ((1.0, "-"), (0.3, "--")):
        t, e_ps, e_mj, _, _ = series("apbc-disturbed", mu, 1.0)
        for k, ax in enumerate(axes.flat):
            if mu == 1.0:
                ax.plot(t, e_ps[:, k], color="black", linewidth=2.5, alpha=0.3, label="passim (no slip)")
            ax.plot(t[: len(e_mj)], e_mj[:, k], style, color=COLORS["apbc"], linewidth=0.9, label=f"MuJoCo μ = {mu}")
            ax.set_ylabel(f"e {labels[k]} (rad)")
    for ax in axes[1]:
        ax.set_xlabel("t (s)")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle("APBC with the paper's disturbance from 10 s: passim's no-slip run against MuJoCo's contact", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, required=True, help="output directory (created)")
    ap.add_argument("--no-figures", action="store_true", help="write the table only")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    rows = []
    for run, mu, scale, on_ref in cases():
        row = case_row(run, mu, scale, on_ref)
        rows.append(row)
        print(row["run"], row["start"], mu, scale, "completed" if row["completed"] else f"diverged at {row['diverged_at']}",
              "slip", row["max_slip"], flush=True)
    tmp = args.out / "friction.csv.tmp"
    with tmp.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    tmp.replace(args.out / "friction.csv")
    if not args.no_figures:
        figure_friction(rows, args.out / "mujoco-friction.png")
        figure_comparison(args.out / "mujoco-comparison.png")


if __name__ == "__main__":
    main()
