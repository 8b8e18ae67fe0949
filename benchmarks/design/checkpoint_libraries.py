"""The project's checkpoint files (jaxdsmc.checkpoint) against orbax-checkpoint, side by side on the state of a
real run: wall time of a save and of a load, file size, and whether the loaded leaves are bitwise the saved
ones (docs/performance.md, "Library choices").

    python benchmarks/design/checkpoint_libraries.py [--particles 10000] [--replicas 16] [--repeats 5]

orbax-checkpoint is not a dependency of jaxdsmc: install it beside (``pip install orbax-checkpoint``) to
measure it; without it only the project's format is timed.

Cited by: docs/performance.md, "Library choices".
Decided: the project keeps its own checkpoint files: as fast or faster than orbax-checkpoint, bitwise, and no
dependency.
Stored results: benchmarks/results/checkpoint_libraries.json.
Run time: not measured.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
import time

import jaxdsmc as jd

jd.configure()
import jax  # noqa: E402
import numpy as np  # noqa: E402

from jaxdsmc import _io, checkpoint, experiments  # noqa: E402


def _size(path: str) -> int:
    if os.path.isfile(path):
        return os.path.getsize(path)
    return sum(os.path.getsize(os.path.join(d, f)) for d, _, fs in os.walk(path) for f in fs)


def _bitwise(a, b) -> bool:
    la, lb = jax.tree.leaves(a), jax.tree.leaves(b)
    return len(la) == len(lb) and all(
        np.asarray(x).dtype == np.asarray(y).dtype and np.asarray(x).tobytes() == np.asarray(y).tobytes()
        for x, y in zip(la, lb, strict=True)
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--particles", type=int, default=10_000)
    ap.add_argument("--replicas", type=int, default=16)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--json", default=os.path.join("benchmarks", "results", "checkpoint_libraries.json"))
    args = ap.parse_args()
    scene = experiments.viscosity_scene(jd.Scene(particles=args.particles, replicas=args.replicas))
    run = jd.simulate(scene, jd.Params(alpha=0.6, omega0=0.3), time=2.0, seed=0, progress=False)
    states = jax.tree.map(np.asarray, run.states)
    settings = {"what": "benchmark", "particles": args.particles, "replicas": args.replicas}
    nbytes = sum(np.asarray(x).nbytes for x in jax.tree.leaves(states))
    out = {"particles": args.particles, "replicas": args.replicas, "leaves": len(jax.tree.leaves(states))}
    out["state_bytes"] = int(nbytes)
    tmp = tempfile.mkdtemp()
    try:
        own = os.path.join(tmp, "run.ck")
        saves, loads = [], []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            checkpoint.save(own, settings, states, {"sweeps": 1, "target": 2.0, "time": 2.0})
            t1 = time.perf_counter()
            loaded, _ = checkpoint.load(own, settings, states)
            t2 = time.perf_counter()
            saves.append(t1 - t0)
            loads.append(t2 - t1)
        out["jaxdsmc"] = {
            "save_s": float(np.median(saves)),
            "load_s": float(np.median(loads)),
            "bytes": _size(own),
            "bitwise": _bitwise(states, loaded),
            "durable": "fsync of the file and its folder, then rename (jaxdsmc._io)",
        }
        try:
            import orbax.checkpoint as ocp
        except ImportError:
            out["orbax"] = None
        else:
            saves, loads = [], []
            ckptr = ocp.StandardCheckpointer()
            for i in range(args.repeats):
                path = os.path.join(tmp, f"orbax{i}")
                t0 = time.perf_counter()
                ckptr.save(path, states)
                ckptr.wait_until_finished()
                t1 = time.perf_counter()
                restored = ckptr.restore(path, states)
                t2 = time.perf_counter()
                saves.append(t1 - t0)
                loads.append(t2 - t1)
            out["orbax"] = {
                "version": ocp.__version__ if hasattr(ocp, "__version__") else None,
                "save_s": float(np.median(saves)),
                "load_s": float(np.median(loads)),
                "bytes": _size(path),
                "bitwise": _bitwise(states, restored),
            }
    finally:
        shutil.rmtree(tmp)
    print(json.dumps(out, indent=1))
    _io.write_json(args.json, out)


if __name__ == "__main__":
    sys.exit(main())
