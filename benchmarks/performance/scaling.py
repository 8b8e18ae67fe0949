"""Strong and weak scaling over processes (jax.distributed on localhost, Gloo collectives), measured side
by side: every layout runs the same ``jaxdsmc steady`` command line as its own processes, ``--repeat``
times, the layouts interleaved.

- strong: the same run (``--replicas`` walkers in all) on 1 process x 1 device, 1 process x 2 devices
  and 2 processes x 1 device;
- weak: the same work per process, 1 process x 1 device with ``--replicas`` / 2 walkers against
  2 processes x 1 device with ``--replicas`` walkers.

The rate is collisions per second of simulation (after compilation) of the whole run, from process 0's
JSON; the compilation time is reported apart.

    python benchmarks/performance/scaling.py --json benchmarks/results/scaling.json

Cited by: docs/distributed.md, "Scaling measured here".
Stored results: benchmarks/results/scaling.json.
Run time: about 8 min (the stored run's ten runs: 477 s of wall time).
"""

from __future__ import annotations

import argparse
import json
import os
import socket
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # benchmarks/: _timing, baselines
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

# isort: off
from throughput import machine  # (imports and configures jaxdsmc first: one XLA device per core)
from jaxdsmc import _io  # noqa: E402

# isort: on


def _port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def run(args: list[str], processes: int, devices: int, timeout: float) -> dict:
    """One run of ``jaxdsmc steady args`` on ``processes`` x ``devices``; process 0's JSON."""
    env = dict(os.environ, JAXDSMC_HOST_DEVICES=str(devices), PYTHONPATH=ROOT)
    env.pop("XLA_FLAGS", None)
    with tempfile.TemporaryDirectory() as tmp:
        port = _port()
        procs = []
        for pid in range(processes):
            argv = [sys.executable, "-m", "jaxdsmc.cli", "steady", *args, "--quiet", "--json", f"{tmp}/p{pid}.json"]
            if processes > 1:
                argv += ["--coordinator", f"127.0.0.1:{port}", "--num-processes", str(processes)]
                argv += ["--process-id", str(pid)]
                env["JAX_COORDINATOR_BIND_ADDRESS"] = f"127.0.0.1:{port}"
            procs.append(subprocess.Popen(argv, env=env, stdout=subprocess.DEVNULL))
        for p in procs:
            if p.wait(timeout=timeout) != 0:
                raise RuntimeError(f"{argv} failed with exit code {p.returncode}")
        with open(f"{tmp}/p0.json") as fh:
            out = json.load(fh)
    return {
        "processes": processes,
        "devices_per_process": devices,
        "replicas": out["replicas"],
        "collisions_per_s": out["collisions_per_s"],
        "wall_time_s": out["wall_time_s"],
        "compile_time_s": out["compile_time_s"],
        "T_st": out["temperature"],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--particles", type=int, default=10_000)
    parser.add_argument("--replicas", type=int, default=4, help="walkers of the strong-scaling run (even)")
    parser.add_argument("--time", type=float, default=2000.0)
    parser.add_argument("--repeat", type=int, default=2)
    parser.add_argument("--json", default=None)
    a = parser.parse_args()
    common = ["--alpha", "0.6", "--particles", str(a.particles), "--time", str(a.time)]
    layouts = [
        ("strong", 1, 1, a.replicas),
        ("strong", 1, 2, a.replicas),
        ("strong", 2, 1, a.replicas),
        ("weak", 1, 1, a.replicas // 2),
        ("weak", 2, 1, a.replicas),
    ]
    rows = []
    for rep in range(a.repeat):
        for kind, procs, devs, reps in layouts:
            row = run([*common, "--replicas", str(reps)], procs, devs, timeout=1200) | {"kind": kind, "repeat": rep}
            rows.append(row)
            if a.json:  # the rows so far, before this one is printed
                _io.write_json(a.json, {"machine": machine(), "settings": vars(a), "rows": rows})
            print(
                f"{kind:6s} {procs} process(es) x {devs} device(s), {reps:3d} walkers: "
                f"{row['collisions_per_s']:.3e} collisions/s  (wall {row['wall_time_s']:.1f} s, "
                f"compile {row['compile_time_s']:.1f} s)",
                flush=True,
            )


if __name__ == "__main__":
    main()
