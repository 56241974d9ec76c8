"""Two builds of `passim paper --no-plots` against each other, in alternating rounds (so that
the load of a shared machine falls on both alike): wall time around the process, CPU time
(user + sys) of the child, and the `simulated in … s, total … s` line each prints.

    python3 bench/compare_study.py BEFORE_BIN AFTER_BIN [THREADS] [ROUNDS]
"""

import re
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time


def main() -> None:
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    bins = {"before": sys.argv[1], "after": sys.argv[2]}
    threads = sys.argv[3] if len(sys.argv) > 3 else "1"
    rounds = int(sys.argv[4]) if len(sys.argv) > 4 else 15
    tmp = tempfile.mkdtemp(prefix="passim-compare-")
    res = {k: {"wall": [], "cpu": [], "simulated": []} for k in bins}
    try:
        for i in range(rounds):
            order = list(bins.items())
            if i % 2:
                order.reverse()
            for name, binary in order:
                out = f"{tmp}/{name}"
                shutil.rmtree(out, ignore_errors=True)
                r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
                t0 = time.perf_counter()
                p = subprocess.run(
                    [binary, "paper", "--no-plots", "--threads", threads, "--out", out],
                    capture_output=True,
                    text=True,
                )
                wall = time.perf_counter() - t0
                r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
                if p.returncode != 0:
                    sys.exit(f"{binary} failed: {p.stderr}")
                m = re.search(r"simulated in ([0-9.]+) s", p.stderr)
                res[name]["wall"].append(wall * 1e3)
                res[name]["cpu"].append((r1.ru_utime - r0.ru_utime + r1.ru_stime - r0.ru_stime) * 1e3)
                res[name]["simulated"].append(float(m.group(1)) * 1e3 if m else float("nan"))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print(f"passim paper --no-plots --threads {threads}, {rounds} rounds (ms: median, min)")
    for name, d in res.items():
        cols = ", ".join(f"{k} {statistics.median(v):.0f} ({min(v):.0f})" for k, v in d.items())
        print(f"  {name:6}: {cols}")


if __name__ == "__main__":
    main()
