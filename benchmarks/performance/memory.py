"""Peak memory (resident set size) of `jaxdsmc steady` and `jaxdsmc viscosity` against N.

Each point runs in a fresh process (``python -m jaxdsmc.cli ...``) started by a fresh wrapper process, which
reads the peak RSS of its only child with ``resource.getrusage(RUSAGE_CHILDREN)``. Beside it: the size of
the velocities (N d float32) and the first-occurrence table (N int32) of all replicas.

    python benchmarks/performance/memory.py --json benchmarks/results/memory.json

Cited by: docs/reliability.md, "Peak memory".
Stored results: benchmarks/results/memory.json.
Run time: not measured.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile

POINTS = [
    ("steady", 1_000, 16),
    ("steady", 10_000, 16),
    ("steady", 100_000, 16),
    ("steady", 1_000_000, 16),
    ("steady", 1_000_000, 1),
    ("viscosity", 1_000, 16),
    ("viscosity", 10_000, 16),
    ("viscosity", 100_000, 16),
]


_WRAPPER = (
    "import resource, subprocess, sys; subprocess.run(sys.argv[1:], check=True, capture_output=True); "
    "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)"
)


def peak_rss_mib(command: str, n: int, replicas: int, time: str) -> tuple[float, dict]:
    """Run one command in a child process and return its peak RSS (MiB) and its JSON."""
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "r.json")
        args = [sys.executable, "-m", "jaxdsmc.cli", command, "--alpha", "0.6", "--particles", str(n)]
        args += ["--replicas", str(replicas), "--time", time, "--quiet", "--json", out]
        proc = subprocess.run([sys.executable, "-c", _WRAPPER, *args], check=True, capture_output=True, text=True)
        with open(out) as fh:
            result = json.load(fh)
    return int(proc.stdout.split()[-1]) / 1024, result  # ru_maxrss: kB on Linux


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", default=None)
    args = parser.parse_args()
    rows = []
    for cmd, n, r in POINTS:
        # a short run: memory does not grow with the run length (fixed buffers, tests/test_reliability.py)
        time = "3" if n >= 100_000 else "20"
        rss, result = peak_rss_mib(cmd, n, r, time)
        state = r * n * (2 * 4 + 4) / 2**20
        rows.append(
            {
                "command": cmd,
                "particles": n,
                "replicas": r,
                "time": float(time),
                "peak_rss_mib": rss,
                "state_mib": state,
            }
        )
        if args.json:  # the rows so far, before this one is printed
            from jaxdsmc import _io

            _io.write_json(args.json, rows)
        print(f"{cmd:9s} N = {n:>9,d}  R = {r:2d}  peak RSS {rss:8.0f} MiB  (velocities + table {state:7.1f} MiB)")


if __name__ == "__main__":
    main()
