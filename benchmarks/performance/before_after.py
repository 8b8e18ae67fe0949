"""The homogeneous throughput benchmark (``benchmarks/performance/throughput.py --quick``) of two source trees side
by side in one run, their runs interleaved (before, after, before, after, ...) so that both see the same drift of the
shared machine's load; also whether a homogeneous run gives the same bits in both trees (a hash of its final states).

    git worktree add /tmp/before COMMIT_BEFORE; git worktree add /tmp/after COMMIT_AFTER
    python benchmarks/performance/before_after.py --before /tmp/before --after /tmp/after --repeats 3   # ~4 min

Each tree runs its own ``jaxdsmc`` (PYTHONPATH set to the tree) and its own ``benchmarks/performance/throughput.py``
(its ``throughput.py`` directly in benchmarks/ in a tree from before the benchmarks' folders).

Cited by: docs/performance.md, "The box".
Stored results: benchmarks/results/throughput_before_after.json.
Run time: about 4 min at --repeats 3.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # benchmarks/: _timing, baselines

from jaxdsmc import _io  # noqa: E402

DEFAULT_JSON = os.path.join(
    os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "results", "throughput_before_after.json"
)

#: A homogeneous steady run whose final states are hashed (the same bits in both trees or not).
HASH_RUN = """
import hashlib, numpy as np, jaxdsmc as jd
jd.configure()
scene = jd.Scene(dim=2, particles=2000, replicas=4, streaming=True, dtype="float32")
run = jd.simulate(scene, jd.Params(alpha=0.6, omega0=0.5), time=20.0, seed=7, progress=False)
h = hashlib.sha256()
for leaf in __import__("jax").tree.leaves(run.states):
    h.update(np.asarray(leaf).tobytes())
print(h.hexdigest())
"""


def _env(tree: str) -> dict:
    return os.environ | {"PYTHONPATH": tree}


#: where a tree keeps the throughput benchmark: since the benchmarks' folders (2026-12-25), and before
SCRIPTS = (os.path.join("benchmarks", "performance", "throughput.py"), os.path.join("benchmarks", "throughput.py"))


def script(tree: str) -> str | None:
    """The throughput benchmark of ``tree`` (relative to it), or None if it has none."""
    return next((s for s in SCRIPTS if os.path.isfile(os.path.join(tree, s))), None)


def throughput(tree: str) -> dict:
    """One ``throughput.py --quick`` of ``tree``: its JSON, with the load average before and after."""
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "t.json")
        load = list(os.getloadavg())
        subprocess.run(
            [sys.executable, script(tree), "--quick", "--json", out],
            cwd=tree,
            env=_env(tree),
            check=True,
            capture_output=True,
        )
        with open(out) as fh:
            data = json.load(fh)
    return data | {"load_average_before": load, "load_average_after": list(os.getloadavg())}


def state_hash(tree: str) -> str:
    done = subprocess.run(
        [sys.executable, "-c", HASH_RUN], cwd=tree, env=_env(tree), check=True, capture_output=True, text=True
    )
    return done.stdout.strip().splitlines()[-1]


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--before", required=True, help="source tree before the change (a git worktree)")
    p.add_argument("--after", required=True, help="source tree after the change")
    p.add_argument("--repeats", type=int, default=3, help="runs of each tree (default 3)")
    p.add_argument("--json", default=DEFAULT_JSON, help=f"results file (default {DEFAULT_JSON})")
    args = p.parse_args(argv)
    if not 1 <= args.repeats <= 20:
        p.error(f"--repeats must be in [1, 20], got {args.repeats}")
    trees = {"before": os.path.abspath(args.before), "after": os.path.abspath(args.after)}
    for name, tree in trees.items():
        if script(tree) is None:
            p.error(f"--{name} must be a jaxdsmc source tree (no {' or '.join(SCRIPTS)} in {tree})")
    commits = {
        k: subprocess.run(["git", "-C", t, "rev-parse", "HEAD"], capture_output=True, text=True).stdout.strip()
        for k, t in trees.items()
    }
    hashes = {k: state_hash(t) for k, t in trees.items()}
    runs: dict[str, list[dict]] = {k: [] for k in trees}
    for _ in range(args.repeats):
        for k, t in trees.items():
            runs[k].append(throughput(t))
            rows = runs[k][-1]["rows"]
            jax_row = next(r for r in rows if r["implementation"] == "jaxdsmc")
            print(f"{k:6s} jaxdsmc {jax_row['collisions_per_s']:.3e} collisions/s, load {os.getloadavg()[0]:.2f}")
    summary = {}
    for k, rs in runs.items():
        per_impl: dict[str, list[float]] = {}
        for run in rs:
            for r in run["rows"]:
                per_impl.setdefault(r["implementation"], []).append(r["collisions_per_s"])
        summary[k] = {impl: {"median": statistics.median(v), "runs": v} for impl, v in per_impl.items()}
    ratio = summary["after"]["jaxdsmc"]["median"] / summary["before"]["jaxdsmc"]["median"]
    _io.write_json(
        args.json,
        {
            "commits": commits,
            "same_bits": hashes["before"] == hashes["after"],
            "state_hashes": hashes,
            "collisions_per_s": summary,
            "jaxdsmc_after_over_before": ratio,
            "runs": runs,
        },
    )
    print(f"same bits: {hashes['before'] == hashes['after']}; jaxdsmc after / before (medians) = {ratio:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
