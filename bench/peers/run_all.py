#!/usr/bin/env python3
"""Builds passim, runs passim and the three Python peers on the paper study, one core each,
checks that the trajectories agree, and prints the speed table.

  python bench/peers/run_all.py [--repeat 5] [--numpy-horizon 30] [--work DIR] [--no-build]

Method (wall-clock and CPU time on this machine, best of --repeat where repeated; the
CPU time, user + system of the process, is less sensitive to other load on the machine):
  passim  one process per run: `passim run <one-run scenario> --no-plots --threads 1`,
          timed from spawn to exit. Process start-up, scenario parsing, metrics and
          writing the CSV, summary.json and report.md (passim fsyncs each file) are all
          INCLUDED. The output goes under the work directory; where /dev/shm exists the
          runs are also timed with their output on tmpfs, to show the cost of the fsyncs. The one-run
          scenario files are scenarios/paper.toml with a single [[run]] (figures and
          report dropped), generated into the work directory. Also shown: the whole
          study in one process, `passim paper --no-plots --threads 1`.
  passim-loop  the simulation loop alone, as the peers are timed: the `run_one` example
          (crates/passim/examples/run_one.rs) runs one run with a metrics observer, best of
          --repeat, parsing and output excluded; wall-clock time only (in the CPU table too).
  numba-fast  numba_fast_peer.py, the compiled simulation call only (same as numba below).
  numba   the compiled simulation call only (JIT warm-up on 10 ms first, not timed;
          interpreter start-up and CSV writing excluded).
  numpy   the run's set-up and Python simulation loop (interpreter start-up and CSV writing
          excluded); one repetition. With --numpy-horizon < 30 it simulates that horizon
          and the rate is computed from it (the table says so).
Sweep throughput (--sweep-samples N, default 96; 0 skips it; --sweep-only skips the study):
  scenarios/robustness.toml with N samples (written into the work directory beside a copy of
  its base scenario; each sample is 3 runs of 30 s), the same samples for everyone:
  passim  `passim sweep <file> --no-plots --threads 1`, whole process (start-up, parsing,
          the summaries and samples.csv, fsynced), best of --sweep-repeat, with the CPU's
          default kernel (lanes by its features) and with PASSIM_SIMD=scalar; the two
          samples.csv must be byte-identical. Its own `simulated in` figure is shown too.
  numba-fast, numba  sweep_peer.py: every (sample, run) row of passim's samples.csv, one at
          a time on the compiled loop, best of --sweep-repeat passes (JIT excluded); then an
          untimed pass with a row per step, from which every metric of samples.csv is
          recomputed and compared with passim's (|Δ| <= max(--sweep-tol · |value|, 1e-11)).
  numpy   not run on the sweep: at 0.5-3 simulated s per s, one sample (3 runs of 30 s)
          would take one to two minutes.
Every process runs under `taskset -c 0` when taskset exists. The Python peers run with
OPENBLAS_CORETYPE and OPENBLAS_L2_SIZE removed from their environment (for those
commands only) and OPENBLAS_NUM_THREADS = OMP_NUM_THREADS = MKL_NUM_THREADS =
NUMBA_NUM_THREADS = 1; the BLAS that threadpoolctl reports under that environment is printed.
"""

import argparse
import datetime
import filecmp
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
import tomllib

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
SCENARIO = os.path.join(REPO, "scenarios", "paper.toml")
RUNS = ["pid-nominal", "pbc-nominal", "apbc-nominal", "pid-disturbed", "pbc-disturbed", "apbc-disturbed"]


def pin():
    return ["taskset", "-c", "0"] if shutil.which("taskset") else []


def py_env():
    env = dict(os.environ)
    env.pop("OPENBLAS_CORETYPE", None)
    env.pop("OPENBLAS_L2_SIZE", None)
    for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
        env[k] = "1"
    return env


def sh(cmd, **kw):
    return subprocess.run(cmd, check=True, text=True, capture_output=True, **kw)


def single_run_scenarios(dst):
    """scenarios/paper.toml cut into one file per [[run]] (no figures, no report)."""
    text = open(SCENARIO).read()
    lines = text.splitlines(keepends=True)
    starts = [i for i, ln in enumerate(lines) if ln.strip() == "[[run]]"]
    header = "".join(lines[:starts[0]])
    full = tomllib.loads(text)
    paths = {}
    for n, s in enumerate(starts):
        end = starts[n + 1] if n + 1 < len(starts) else len(lines)
        block = []
        for ln in lines[s:end]:
            st = ln.strip()
            if st.startswith("[") and st != "[[run]]":
                break
            if st.startswith("# ----"):
                break
            block.append(ln)
        doc = header + "".join(block)
        parsed = tomllib.loads(doc)
        assert len(parsed["run"]) == 1 and parsed["run"][0] == full["run"][n]
        for k in full:
            if k not in ("run", "figure", "report"):
                assert parsed[k] == full[k], k
        name = parsed["run"][0]["name"]
        p = os.path.join(dst, name + ".toml")
        with open(p, "w") as f:
            f.write(doc)
        paths[name] = p
    return paths


def timed(cmd, env=None):
    """Runs cmd; returns (wall s, CPU s of the child: user + system, its output text)."""
    with tempfile.TemporaryFile("w+") as out:
        t0 = time.perf_counter()
        p = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, text=True, env=env)
        _, status, ru = os.wait4(p.pid, 0)
        wall = time.perf_counter() - t0
        p.returncode = os.waitstatus_to_exitcode(status)
        out.seek(0)
        text = out.read()
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({p.returncode}):\n{text}")
    return wall, ru.ru_utime + ru.ru_stime, text


def best_of(repeat, cmd_for, base, pattern=None, keep_first=False, env=None):
    """Runs `cmd_for(d)` `repeat` times, each writing a fresh output directory
    `d = base-<i>` that is removed after it; returns (best wall s, best CPU s, the time
    `pattern` reads from the output of the fastest run, or None). With `keep_first`, the
    first run's output is kept as `base`."""
    best, best_cpu, self_time = float("inf"), float("inf"), None
    for i in range(repeat):
        d = f"{base}-{i}"
        wall, cpu, text = timed(cmd_for(d), env=env)
        best_cpu = min(best_cpu, cpu)
        if wall < best:
            best = wall
            m = re.search(pattern, text) if pattern else None
            self_time = float(m.group(1)) if m else None
        if i == 0 and keep_first:
            shutil.copytree(d, base)
        shutil.rmtree(d)
    return best, best_cpu, self_time


def results(stdout):
    out = {}
    for ln in stdout.splitlines():
        if ln.startswith("RESULT "):
            _, name, sim, wall, cpu = ln.split()
            out[name] = (float(sim), float(wall), float(cpu))
    return out


def sweep_file(dst, samples):
    """scenarios/robustness.toml with `samples` samples, beside a copy of its base scenario
    (checked to parse to the same sweep otherwise). Returns its path and its runs."""
    src = os.path.join(REPO, "scenarios", "robustness.toml")
    text = open(src).read()
    doc, n = re.subn(r"(?m)^samples = [0-9]+$", f"samples = {samples}", text)
    assert n == 1, "robustness.toml: expected one `samples = N` line"
    full, cut = tomllib.loads(text), tomllib.loads(doc)
    assert cut.pop("samples") == samples
    full.pop("samples")
    assert cut == full
    os.makedirs(dst, exist_ok=True)
    p = os.path.join(dst, f"robustness-{samples}.toml")
    with open(p, "w") as f:
        f.write(doc)
    shutil.copy2(os.path.join(os.path.dirname(src), cut["scenario"]), os.path.join(dst, cut["scenario"]))
    return p, cut["runs"]


def default_kernel():
    """The kernel `passim sweep` picks on this CPU without PASSIM_SIMD (LaneWidth::detect)."""
    flags = set()
    try:
        with open("/proc/cpuinfo") as f:
            flags = set(next((ln.split(":", 1)[1].split() for ln in f if ln.startswith("flags")), []))
    except OSError:
        pass
    if "avx512f" in flags:
        return "8 lanes, AVX-512"
    if "avx2" in flags:
        return "4 lanes, AVX2"
    return "2 lanes, x86-64 baseline"


def sweep_throughput(args, work, exe):
    """passim's sweep (default kernel and scalar loop) and the numba peers on the same samples."""
    out = {"samples": args.sweep_samples, "load_before": os.getloadavg(), "default_kernel": default_kernel()}
    path, runs = sweep_file(os.path.join(work, "sweep"), args.sweep_samples)
    out["file"], out["runs"] = path, runs
    ref = {}
    for label, simd in (("default", None), ("scalar", "scalar")):
        env = dict(os.environ)
        env.pop("PASSIM_SIMD", None)
        if simd:
            env["PASSIM_SIMD"] = simd
        ref[label] = os.path.join(work, f"passim-sweep-{label}")
        best, best_cpu, self_time = best_of(
            args.sweep_repeat,
            lambda d: pin() + [exe, "sweep", path, "--out", d, "--no-plots", "--threads", "1"],
            ref[label],
            r"simulations? in ([0-9.]+) s",
            keep_first=True,
            env=env,
        )
        out[f"passim-{label}"] = {"wall": best, "cpu": best_cpu, "self_reported": self_time}
        print(f"  passim sweep ({label} kernel): {best:.3f} s wall, {best_cpu:.3f} s CPU", flush=True)
    out["identical"] = filecmp.cmp(os.path.join(ref["default"], "samples.csv"),
                                   os.path.join(ref["scalar"], "samples.csv"), shallow=False)
    out["rows"] = sum(1 for _ in open(os.path.join(ref["default"], "samples.csv"))) - 1
    out["peers_ok"] = True
    for name in ("numba-fast", "numba"):
        print(f"  {name} peer on the sweep ...", flush=True)
        r = subprocess.run(pin() + [sys.executable, os.path.join(HERE, "sweep_peer.py"), "--peer", name,
                                    "--sweep-dir", ref["default"], "--repeat", str(args.sweep_repeat),
                                    "--tol", repr(args.sweep_tol)],
                           env=py_env(), text=True, capture_output=True)
        res = {"per_run": {}, "agree": {}, "returncode": r.returncode}
        for ln in r.stdout.splitlines():
            f = ln.split()
            if f[:2] == ["RESULT", "sweep"]:
                res.update(samples=int(f[2]), rows=int(f[3]), wall=float(f[4]), cpu=float(f[5]))
            elif f[:2] == ["RESULT", "run"]:
                res["per_run"][f[2]] = {"rows": int(f[3]), "wall": float(f[4]), "cpu": float(f[5])}
            elif f[:1] == ["AGREE"]:
                res["agree"][f[1]] = [float(v) for v in f[2:]]
        if "wall" not in res:
            raise RuntimeError(f"sweep_peer.py --peer {name} failed ({r.returncode}):\n{r.stdout}{r.stderr}")
        jit_m = re.search(r"JIT ([0-9.]+) s", r.stderr)
        res["jit"] = float(jit_m.group(1)) if jit_m else None
        out[name] = res
        out["peers_ok"] = out["peers_ok"] and r.returncode == 0
    out["load_after"] = os.getloadavg()
    return out


def report_sweep(sw, tol):
    n, rows = sw["samples"], sw["rows"]
    print(f"Sweep throughput, one core each: {n} samples x {len(sw['runs'])} runs ({', '.join(sw['runs'])}; "
          f"{rows} runs of 30 s) of scenarios/robustness.toml; load average before {sw['load_before'][0]:.2f}, "
          f"after {sw['load_after'][0]:.2f}")
    print(f"  passim: whole `passim sweep --threads 1 --no-plots` process; default kernel on this CPU: "
          f"{sw['default_kernel']}; samples.csv of the two kernels byte-identical: {sw['identical']}")
    print("  numba-fast, numba: the compiled loop called once per (sample, run), set-up included, JIT excluded")
    who = [("passim (" + sw["default_kernel"] + ")", sw["passim-default"]), ("passim (PASSIM_SIMD=scalar)",
           sw["passim-scalar"]), ("numba-fast", sw["numba-fast"]), ("numba", sw["numba"])]
    print(f"{'':30} {'wall s':>8} {'CPU s':>8} {'samples/s':>10} {'samples/CPU s':>14} "
          f"{'/ numba-fast':>13} {'/ numba':>8}")
    fast, slow = n / sw["numba-fast"]["cpu"], n / sw["numba"]["cpu"]
    for label, r in who:
        rate = n / r["cpu"]
        print(f"{label:30} {r['wall']:8.3f} {r['cpu']:8.3f} {n / r['wall']:10.2f} {rate:14.2f} "
              f"{rate / fast:13.2f} {rate / slow:8.2f}")
    print("  (the ratios are by CPU time; samples/s is by wall-clock time)")
    for label in ("default", "scalar"):
        st = sw[f"passim-{label}"]["self_reported"]
        if st:
            print(f"  passim's own 'simulations in' figure ({label}): {st:.1f} s = {n / st:.1f} samples/s "
                  f"(0.1 s resolution)")
    for name in ("numba-fast", "numba"):
        r = sw[name]
        per = ", ".join(f"{k} {v['wall'] / v['rows'] * 1000:.1f} ms" for k, v in r["per_run"].items())
        kinds = {}
        for col, v in r["agree"].items():
            if col != "status":
                k = col.split("_", 1)[0]
                d, rel = kinds.get(k, (0.0, 0.0))
                kinds[k] = (max(d, v[0]), max(rel, v[1]))
        agree = ", ".join(f"{k} {d:.1e} ({rel:.1e} relative)" for k, (d, rel) in kinds.items())
        print(f"  {name}: per run (wall) {per}; JIT {r['jit']:.1f} s (not timed); largest |Δ| from "
              f"samples.csv: {agree}; status differs in {int(r['agree'].get('status', [0])[0])} runs "
              f"(tolerance {tol:g} relative or 1e-11: {'OK' if r['returncode'] == 0 else 'EXCEEDED'})")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=10, help="best of N for passim and numba")
    ap.add_argument("--numpy-horizon", type=float, default=30.0)
    ap.add_argument("--work", default=None, help="work directory (default: a new temp dir)")
    ap.add_argument("--no-build", action="store_true")
    ap.add_argument("--work-on-tmpfs", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--sweep-samples", type=int, default=96, help="samples of the sweep-throughput section (0: skip)")
    ap.add_argument("--sweep-repeat", type=int, default=3, help="best of N for the sweep section")
    ap.add_argument("--sweep-tol", type=float, default=1e-8, help="relative tolerance of the peers' sweep metrics")
    ap.add_argument("--sweep-only", action="store_true", help="only the sweep-throughput section")
    args = ap.parse_args()
    if args.sweep_only and args.sweep_samples < 1:
        ap.error("--sweep-only needs --sweep-samples >= 1")
    work = args.work or tempfile.mkdtemp(prefix="passim-peers-")
    os.makedirs(work, exist_ok=True)
    horizon = tomllib.load(open(SCENARIO, "rb"))["simulation"]["horizon"]

    # --- build passim, and copy the binary so a concurrent rebuild cannot change it mid-run
    if not args.no_build:
        print("building passim (cargo build --release) ...", flush=True)
        subprocess.run(["cargo", "build", "--release", "-p", "passim-cli"], cwd=REPO, check=True)
        if not args.sweep_only:
            subprocess.run(["cargo", "build", "--release", "-p", "passim", "--example", "run_one"], cwd=REPO,
                           check=True)
    os.makedirs(os.path.join(work, "bin"), exist_ok=True)
    exe = os.path.join(work, "bin", "passim")
    shutil.copy2(os.path.join(REPO, "target", "release", "passim"), exe)
    loop_exe = os.path.join(work, "bin", "run_one")
    if not args.sweep_only:
        shutil.copy2(os.path.join(REPO, "target", "release", "examples", "run_one"), loop_exe)
    rev = sh(["git", "rev-parse", "--short", "HEAD"], cwd=REPO).stdout.strip()
    dirty = sh(["git", "status", "--porcelain", "--", "crates", "Cargo.toml", "Cargo.lock"], cwd=REPO).stdout.strip()

    info = {
        "date": datetime.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z"),
        "cpu": next((ln.split(":", 1)[1].strip() for ln in sh(["lscpu"]).stdout.splitlines()
                     if ln.startswith("Model name")), "?"),
        "cores": os.cpu_count(),
        "load_before": os.getloadavg(),
    }
    blas = sh([sys.executable, "-c", "import json, numpy, threadpoolctl; print(json.dumps("
               "threadpoolctl.threadpool_info()))"], env=py_env()).stdout
    blas = [{k: b.get(k) for k in ("internal_api", "version", "architecture", "num_threads")} for b in json.loads(blas)]
    versions = sh([sys.executable, "-c", "import numpy, numba, sympy, platform; print(platform.python_version(), "
                   "numpy.__version__, numba.__version__, sympy.__version__)"]).stdout.split()

    if args.sweep_only:
        sw = sweep_throughput(args, work, exe)
        print()
        print(f"date {info['date']}; CPU {info['cpu']}; {info['cores']} cores; one core each"
              f" ({'taskset -c 0' if pin() else 'no taskset'})")
        print(f"passim {rev}{' (uncommitted changes in crates/)' if dirty else ''}; Python {versions[0]}, "
              f"numpy {versions[1]}, numba {versions[2]}")
        print()
        report_sweep(sw, args.sweep_tol)
        with open(os.path.join(work, "results.json"), "w") as f:
            json.dump({"info": info, "versions": versions, "passim_rev": rev, "passim_dirty": bool(dirty),
                       "sweep": sw}, f, indent=1)
        print(f"work directory: {work} (results.json there)")
        sys.exit(0 if sw["identical"] and sw["peers_ok"] else 1)

    models = subprocess.run([sys.executable, os.path.join(HERE, "check_models.py")], text=True, capture_output=True)
    if models.returncode != 0:
        print(models.stdout + models.stderr)
        sys.exit("the peers' dynamics do not match the sympy reference data")

    # --- passim: reference CSVs and the whole study in one process
    ref = os.path.join(work, "passim")
    best_study, best_study_cpu, study_self = best_of(
        args.repeat,
        lambda d: pin() + [exe, "paper", "--out", d, "--no-plots", "--threads", "1"],
        ref,
        r"simulated in ([0-9.]+) s",
        keep_first=True,
    )
    startup = min(timed(pin() + [exe, "--version"])[0] for _ in range(args.repeat))

    # --- passim: one process per run
    scen_dir = os.path.join(work, "scenarios")
    os.makedirs(scen_dir, exist_ok=True)
    scen = single_run_scenarios(scen_dir)
    # Output under the work directory (on disk: passim fsyncs every file it writes), and,
    # where /dev/shm exists, also on tmpfs, to show what the fsyncs cost.
    out_roots = {"disk": work}
    if os.path.isdir("/dev/shm") and not args.work_on_tmpfs:
        out_roots["tmpfs"] = tempfile.mkdtemp(prefix="passim-peers-", dir="/dev/shm")
    passim_res, passim_tmpfs = {}, {}
    for name in RUNS:
        for where, root in out_roots.items():
            best, best_cpu, _ = best_of(
                args.repeat,
                lambda d: pin() + [exe, "run", scen[name], "--out", d, "--no-plots", "--threads", "1"],
                os.path.join(root, f"passim-run-{name}"),
            )
            (passim_res if where == "disk" else passim_tmpfs)[name] = (horizon, best, best_cpu)
            print(f"  passim {name} (output on {where}): {best:.3f} s wall, {best_cpu:.3f} s CPU", flush=True)
    if "tmpfs" in out_roots:
        shutil.rmtree(out_roots["tmpfs"])

    # --- passim: the simulation loop alone
    passim_loop = {}
    for name in RUNS:
        r = sh(pin() + [loop_exe, SCENARIO, name, repr(float(horizon)), str(args.repeat)])
        passim_loop.update(results(r.stdout))
        print(f"  passim loop {name}: {passim_loop[name][1]:.4f} s wall", flush=True)

    # --- numba peers
    print("numba-fast peer ...", flush=True)
    r = sh(pin() + [sys.executable, os.path.join(HERE, "numba_fast_peer.py"), "--out", os.path.join(work, "numba-fast"),
                    "--repeat", str(args.repeat)], env=py_env())
    numba_fast = results(r.stdout)
    jit_fast = re.search(r"JIT ([0-9.]+) s", r.stderr)
    print("numba peer ...", flush=True)
    r = sh(pin() + [sys.executable, os.path.join(HERE, "numba_peer.py"), "--out", os.path.join(work, "numba"),
                    "--repeat", str(args.repeat)], env=py_env())
    numba = results(r.stdout)
    jit = re.search(r"JIT ([0-9.]+) s", r.stderr)

    # --- numpy peer
    print(f"numpy peer (horizon {args.numpy_horizon:g} s, several minutes) ...", flush=True)
    r = sh(pin() + [sys.executable, os.path.join(HERE, "numpy_peer.py"), "--out", os.path.join(work, "numpy"),
                    "--horizon", repr(args.numpy_horizon)], env=py_env())
    numpy_res = results(r.stdout)
    info["load_after"] = os.getloadavg()
    sw = sweep_throughput(args, work, exe) if args.sweep_samples > 0 else None

    # --- agreement
    cmp = subprocess.run([sys.executable, os.path.join(HERE, "compare.py"), "--passim", ref,
                          "--peer", "numba-fast=" + os.path.join(work, "numba-fast"),
                          "--peer", "numba=" + os.path.join(work, "numba"),
                          "--peer", "numpy=" + os.path.join(work, "numpy")], text=True, capture_output=True)

    # --- report
    print()
    print(f"date {info['date']}; CPU {info['cpu']}; {info['cores']} cores; one core each"
          f" ({'taskset -c 0' if pin() else 'no taskset'}); load average before "
          f"{info['load_before'][0]:.2f}, after {info['load_after'][0]:.2f}")
    print(f"passim {rev}{' (uncommitted changes in crates/)' if dirty else ''}; Python {versions[0]}, "
          f"numpy {versions[1]}, numba {versions[2]}, sympy {versions[3]}")
    print("BLAS seen by the numpy peer (threadpoolctl): " +
          "; ".join(f"{b['internal_api']} {b['version']} kernel {b['architecture']}, {b['num_threads']} thread(s)"
                    for b in blas))
    if jit:
        print(f"numba JIT compile (not timed): {float(jit.group(1)):.1f} s")
    if jit_fast:
        print(f"numba-fast JIT compile (not timed): {float(jit_fast.group(1)):.1f} s")
    print()
    print("Dynamics against passim's sympy reference data (check_models.py): "
          + models.stdout.strip().splitlines()[-1])
    print("Agreement with passim (every 10 ms row of the CSVs):")
    print(cmp.stdout.rstrip())
    print()
    np_note = "" if args.numpy_horizon == horizon else f" (numpy: {args.numpy_horizon:g} s horizon)"
    res = {"passim-loop": passim_loop, "passim": passim_res, "numba-fast": numba_fast, "numba": numba,
           "numpy": numpy_res}
    for label, col in (("wall-clock", 1), ("CPU time (user + system, robust to other load)", 2)):
        print(f"Speed, {label}: simulated seconds per second, horizon {horizon:g} s{np_note}")
        print("  passim-loop: the simulation loop alone (as the peers are timed; wall-clock in both tables);"
              " passim: the whole process per run")
        print(f"{'run':16} {'passim-loop':>11} {'passim':>9} {'numba-fast':>10} {'numba':>9} {'numpy':>9} "
              f"{'loop/fast':>10} {'loop/numba':>11} {'passim/numpy':>13}")
        tot = {k: [0.0, 0.0] for k in res}

        def row(name, rate):
            print(f"{name:16} {rate['passim-loop']:11.1f} {rate['passim']:9.1f} {rate['numba-fast']:10.1f} "
                  f"{rate['numba']:9.1f} {rate['numpy']:9.2f} {rate['passim-loop'] / rate['numba-fast']:10.2f} "
                  f"{rate['passim-loop'] / rate['numba']:11.2f} {rate['passim'] / rate['numpy']:13.0f}")

        for name in RUNS:
            rate = {}
            for k in res:
                sim, t = res[k][name][0], res[k][name][col]
                rate[k] = sim / t
                tot[k][0] += sim
                tot[k][1] += t
            row(name, rate)
        row("whole study", {k: s_ / t_ for k, (s_, t_) in tot.items()})
        if passim_tmpfs:
            pt = sum(v[0] for v in passim_tmpfs.values()) / sum(v[col] for v in passim_tmpfs.values())
            print(f"  passim process with its output on tmpfs (no disk fsync): {pt:.1f}")
        print()
    print(f"passim, whole study in one process (`passim paper --no-plots --threads 1`): {best_study:.3f} s wall, "
          f"{6 * horizon / best_study:.1f} simulated s per wall s ({6 * horizon / best_study_cpu:.1f} per CPU s)"
          + (f"; its own 'simulated in' figure {study_self:.2f} s = {6 * horizon / study_self:.0f} sim s/s"
             if study_self else ""))
    print(f"passim process start-up (`passim --version`): {startup * 1000:.1f} ms, included in every passim figure")
    if sw:
        print()
        report_sweep(sw, args.sweep_tol)
    with open(os.path.join(work, "results.json"), "w") as f:
        json.dump({"info": info, "blas": blas, "versions": versions, "passim_rev": rev, "passim_dirty": bool(dirty),
                   "horizon": horizon, "numpy_horizon": args.numpy_horizon, "repeat": args.repeat,
                   "passim": passim_res, "passim_tmpfs": passim_tmpfs, "passim_loop": passim_loop,
                   "numba_fast": numba_fast, "numba": numba, "numpy": numpy_res,
                   "passim_study": {"wall": best_study, "cpu": best_study_cpu, "self_reported": study_self},
                   "passim_startup": startup, "compare": cmp.stdout, "sweep": sw}, f, indent=1)
    print(f"work directory: {work} (results.json there)")
    sys.exit(cmp.returncode or (0 if sw is None or (sw["identical"] and sw["peers_ok"]) else 1))


if __name__ == "__main__":
    main()
