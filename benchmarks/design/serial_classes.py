"""The speed classes as a serial loop: acceptance and throughput against the simple serial Numba loop (issue 16,
item 3: "a Numba port of the new algorithm, to show what the JAX execution costs or gains at equal algorithm").

``baselines.classes_steady`` is exact serial DSMC with speed classes (its docstring): regular classes with bounds
geometric from 0.4 v0 (disks) or 0.6 v0 (spheres) to 6 v0 (v0 the thermal speed, renewed at every rescaling),
and a top class whose bound follows the fastest particle; one class is the simple loop's global majorant. The
steady state of the HCS (accelerating streaming, omega0 = zeta0 / 2 of Eq. 7 of the seed paper; alpha = 1 at
rest), float64, one replica, from a Maxwellian after 20 collisions per particle; the simple loop
(``baselines.numba_steady``) in the same rounds, in turn (this machine's pace drifts within minutes).

Per row: acceptance (accepted over candidates), collisions per second (the median over ``--rounds`` rounds),
and, as a check that the classes leave the dynamics as it was, the collisions per particle per unit internal time
and a2 = (d/(d+2)) <c^4>/<c^2>^2 - 1 averaged over the end states of the measured run's ten pieces (with the
standard error of that mean). Needs numba (``pip install '.[bench]'``).

    python benchmarks/design/serial_classes.py [--rounds 3] [--json benchmarks/results/serial_classes.json] \
        [--png docs/serial_classes.png]          # about ten minutes

Cited by: docs/performance.md, "The speed classes in a serial loop".
Decided: what the speed classes gain at equal algorithm, as a serial loop (acceptance 0.49 with 6 classes); jaxdsmc
ran at 2.0-2.9 times the class loop, and the engine keeps the global majorant.
Stored results: benchmarks/results/serial_classes.json, docs/serial_classes.png.
Run time: about 10 min.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # benchmarks/: _timing, baselines

# isort: off
import jaxdsmc as jd

jd.configure()  # before JAX starts: float64 for the reference cooling rate
import baselines  # noqa: E402
import numpy as np  # noqa: E402

from jaxdsmc import _io  # noqa: E402

# isort: on

CLASSES = (1, 2, 4, 6, 8, 12, 16, 24)
ALPHAS = (1.0, 0.8, 0.6, 0.4, 0.2)
SIZES = (100, 1_000, 10_000, 100_000, 1_000_000)
PIECES = 10


def a2_of(v: np.ndarray) -> float:
    c2 = (v * v).sum(1)
    d = v.shape[1]
    return d / (d + 2) * c2.size * (c2 * c2).sum() / c2.sum() ** 2 - 1


def run(kind: str, dim: int, n: int, alpha: float, classes: int, seconds: float, seed: int) -> dict:
    """One measured run: warm-up to 20 collisions per particle, then ``PIECES`` pieces sized to ``seconds``."""
    omega0 = float(jd.theory.zeta0(alpha, dim)) / 2
    v = baselines.maxwellian(n, dim, seed)
    counts = np.zeros(n, np.int64)
    go = (
        (lambda m, s: baselines.classes_run(v, alpha, omega0, m, s, classes, counts))
        if kind == "classes"
        else (lambda m, s: (baselines.numba_steady(v, alpha, omega0, m, s)[1], 0, float("nan")))
    )  # both change v in place (float64, C order)
    go(1000, 10**6 + seed)  # compile (cached after the first call)
    go(int(10 * n / 0.15), 2 * 10**6 + seed)  # 20 collisions per particle at the lowest acceptance
    start = time.perf_counter()
    go(200_000, 3 * 10**6 + seed)
    per_candidate = (time.perf_counter() - start) / 200_000
    m = max(int(seconds / PIECES / per_candidate), 1000)  # candidates per piece
    accepted = violated = 0
    tau = 0.0
    a2 = []
    elapsed = 0.0
    for p in range(PIECES):
        start = time.perf_counter()
        acc, bad, t = go(m, 4 * 10**6 + 1000 * seed + p)
        elapsed += time.perf_counter() - start
        accepted, violated, tau = accepted + acc, violated + bad, tau + t
        a2.append(a2_of(v))
    return {
        "kind": kind,
        "dim": dim,
        "particles": n,
        "alpha": alpha,
        "classes": classes if kind == "classes" else None,
        "candidates": m * PIECES,
        "accepted": accepted,
        "violated": violated,
        "acceptance": accepted / (m * PIECES),
        "collisions_per_s": accepted / elapsed,
        "rate_per_particle": 2 * accepted / (n * tau) if kind == "classes" else None,
        "a2": float(np.mean(a2)),
        "a2_err": float(np.std(a2, ddof=1) / math.sqrt(PIECES)),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--json", default=os.path.join("benchmarks", "results", "serial_classes.json"))
    ap.add_argument("--png", default=os.path.join("docs", "serial_classes.png"))
    ap.add_argument("--seconds", type=float, default=2.0, help="measured seconds per run")
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args()
    if args.rounds < 1 or not args.seconds > 0:
        ap.error(f"--rounds must be >= 1 and --seconds > 0, got {args.rounds} and {args.seconds}")
    if baselines.numba is None:
        sys.exit("numba is not installed: pip install '.[bench]'")
    points = [("simple", d, 10_000, 0.6, 1) for d in (2, 3)]
    points += [("classes", d, 10_000, 0.6, c) for d in (2, 3) for c in CLASSES]
    points += [("simple", 2, 10_000, a, 1) for a in ALPHAS if a != 0.6]
    points += [("classes", 2, 10_000, a, c) for a in ALPHAS if a != 0.6 for c in (6, 12)]
    points += [("simple", 2, n, 0.6, 1) for n in SIZES if n != 10_000]
    points += [("classes", 2, n, 0.6, c) for n in SIZES if n != 10_000 for c in (6, 12)]
    rounds = {p: [] for p in points}
    for r in range(args.rounds):
        for p in points:
            rounds[p].append(run(*p, args.seconds, seed=r))
            print(rounds[p][-1], flush=True)
    rows = []
    for runs in rounds.values():
        row = dict(runs[0])
        row["collisions_per_s"] = float(np.median([x["collisions_per_s"] for x in runs]))
        row["collisions_per_s_rounds"] = [x["collisions_per_s"] for x in runs]
        row["acceptance"] = sum(x["accepted"] for x in runs) / sum(x["candidates"] for x in runs)
        row["violated"] = sum(x["violated"] for x in runs)
        a2 = [x["a2"] for x in runs]
        row["a2"] = float(np.mean(a2))
        row["a2_err"] = float(math.sqrt(sum(x["a2_err"] ** 2 for x in runs)) / len(runs))
        if row["kind"] == "classes":
            row["rate_per_particle"] = float(np.mean([x["rate_per_particle"] for x in runs]))
        rows.append(row)
    simple = {(r["dim"], r["particles"], r["alpha"]): r["collisions_per_s"] for r in rows if r["kind"] == "simple"}
    for r in rows:
        r["vs_simple"] = r["collisions_per_s"] / simple[(r["dim"], r["particles"], r["alpha"])]
    machine = {"cpu": _cpu(), "cores": len(os.sched_getaffinity(0)), "numba": baselines.numba.__version__}
    _io.write_json(args.json, {"machine": machine, "seconds": args.seconds, "rows": rows})
    print("\nkind     d       N  alpha  C   acceptance  collisions/s  vs simple  a2")
    for r in rows:
        print(
            f"{r['kind']:8s} {r['dim']} {r['particles']:7d} {r['alpha']:5.1f} {r['classes'] or '-':>3} "
            f"{r['acceptance']:10.3f} {r['collisions_per_s']:13.3e} {r['vs_simple']:9.2f}  "
            f"{r['a2']:.4f} +- {r['a2_err']:.4f}"
        )
    _figure(rows, args.png)


def _cpu() -> str:
    try:
        with open("/proc/cpuinfo") as fh:
            return next(line.split(":", 1)[1].strip() for line in fh if line.startswith("model name"))
    except (OSError, StopIteration):
        return "unknown"


def _figure(rows, path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(8, 5.5))
    for d, mark in ((2, "o-"), (3, "s-")):
        sel = sorted(
            (
                r
                for r in rows
                if r["kind"] == "classes" and r["dim"] == d and r["particles"] == 10_000 and r["alpha"] == 0.6
            ),
            key=lambda r: r["classes"],
        )
        simple = next(
            r
            for r in rows
            if r["kind"] == "simple" and r["dim"] == d and r["particles"] == 10_000 and r["alpha"] == 0.6
        )
        x = [r["classes"] for r in sel]
        axes[0, 0].plot(x, [r["acceptance"] for r in sel], mark, label=f"d = {d}")
        axes[0, 1].plot(x, [r["vs_simple"] for r in sel], mark, label=f"d = {d}")
        axes[0, 0].axhline(simple["acceptance"], color=f"C{d - 2}", ls=":", lw=0.8)
    axes[0, 0].axhline(2**-0.5, color="grey", ls="--", lw=0.8, label="per-pair bound (Maxwellian)")
    axes[0, 1].axhline(1.0, color="grey", ls=":", lw=0.8)
    axes[0, 0].set(xlabel="classes (N = 10^4, alpha = 0.6)", ylabel="acceptance", ylim=(0, 0.8))
    axes[0, 1].set(xlabel="classes (N = 10^4, alpha = 0.6)", ylabel="collisions/s over the simple loop's")
    axes[0, 0].legend(fontsize=8)
    for col, (key, label, others) in enumerate(
        (("alpha", "alpha (N = 10^4)", {"particles": 10_000}), ("particles", "N (alpha = 0.6)", {"alpha": 0.6}))
    ):
        ax = axes[1, col]
        for kind, c, mark in (("simple", None, "o:"), ("classes", 6, "s-"), ("classes", 12, "^-")):
            sel = sorted(
                (
                    r
                    for r in rows
                    if r["kind"] == kind
                    and r["dim"] == 2
                    and r["classes"] == c
                    and all(r[k] == v for k, v in others.items())
                ),
                key=lambda r: r[key],
            )
            name = "one bound (simple loop)" if kind == "simple" else f"{c} classes"
            ax.plot([r[key] for r in sel], [r["acceptance"] for r in sel], mark, label=name)
        ax.set(xlabel=label, ylabel="acceptance (d = 2)", ylim=(0, 0.8))
        if key == "particles":
            ax.set_xscale("log")
    axes[1, 0].legend(fontsize=8)
    fig.suptitle("serial DSMC loops (Numba, float64, one core): speed classes against one global bound", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


if __name__ == "__main__":
    main()
