"""Acceptance and throughput of the engine's majorant against alpha and N (issue 16, item 3).

The steady state (accelerating streaming; alpha = 1 at rest, omega0 = 0) at alpha = 1.0, 0.8, 0.6, 0.4, 0.2 for
N = 10^4, and at N = 10^2 ... 10^6 for alpha = 0.6 (d = 2, float32, 16 replicas, ``throughput.jaxdsmc_row``:
rates after compilation, about 3 s measured per row, the median of three rounds over the points). Acceptance =
accepted collisions / candidates processed. The global majorant g_max = 2 max |v| follows the fastest particle,
which moves out with N (the largest of N Maxwellian speeds grows as sqrt(ln N)) and with the overpopulated
tails of strong dissipation; an exact per-pair bound |v_i| + |v_j| would accept <|g|> / <|v_i| + |v_j|> =
1/sqrt(2) of a Maxwellian's candidates (the dashed line).

    python benchmarks/performance/acceptance_scan.py [--rounds 3] [--json benchmarks/results/acceptance_scan.json] \
        [--png docs/acceptance.png]

Cited by: docs/performance.md, "Acceptance against alpha and N".
Stored results: benchmarks/results/acceptance_scan.json, docs/acceptance.png.
Run time: not measured (about 3 s measured per point and round, 9 points x 3 rounds, plus each point's compilation).
"""

from __future__ import annotations

import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # benchmarks/: _timing, baselines

import numpy as np  # noqa: E402
import throughput  # noqa: E402  (configures JAX first)

from jaxdsmc import _io  # noqa: E402

ALPHAS = (1.0, 0.8, 0.6, 0.4, 0.2)
SIZES = (100, 1_000, 10_000, 100_000, 1_000_000)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--json", default=os.path.join("benchmarks", "results", "acceptance_scan.json"))
    ap.add_argument("--png", default=os.path.join("docs", "acceptance.png"))
    ap.add_argument("--seconds", type=float, default=3.0)
    ap.add_argument("--rounds", type=int, default=3, help="rounds over the points; the rates are their medians")
    args = ap.parse_args()
    points = [(a, 10_000) for a in ALPHAS] + [(0.6, n) for n in SIZES if n != 10_000]
    rounds = {p: [] for p in points}
    for _ in range(args.rounds):  # the points in turn, each round: this machine's pace drifts within minutes
        for alpha, n in points:
            rounds[(alpha, n)].append(throughput.jaxdsmc_row(2, n, 16, "float32", args.seconds, alpha=alpha))
    rows = []
    for (alpha, n), runs in rounds.items():
        rates = [r["collisions_per_s"] for r in runs]
        row = {
            "alpha": alpha,
            "particles": n,
            "acceptance": runs[0]["collisions_per_s"] / runs[0]["proposals_per_s"],
            "collisions_per_s": float(np.median(rates)),
            "collisions_per_s_rounds": rates,
            "compile_s": runs[0]["compile_s"],
        }
        rows.append(row)
        print(row, flush=True)
    _io.write_json(args.json, {"machine": throughput.machine(), "rows": rows})
    _figure(rows, args.png)


def _figure(rows, path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    by_alpha = sorted((r for r in rows if r["particles"] == 10_000), key=lambda r: r["alpha"])
    by_n = sorted((r for r in rows if r["alpha"] == 0.6), key=lambda r: r["particles"])
    fig, axes = plt.subplots(2, 2, figsize=(8, 5.5), sharex="col")
    for col, (sel, key, label) in enumerate(
        ((by_alpha, "alpha", "alpha (N = 10^4)"), (by_n, "particles", "N (alpha = 0.6)"))
    ):
        x = [r[key] for r in sel]
        axes[0, col].plot(x, [r["acceptance"] for r in sel], "o-", label="global majorant, 2 max|v|")
        axes[0, col].axhline(2**-0.5, color="grey", ls="--", lw=0.8, label="per-pair bound (Maxwellian)")
        axes[0, col].set_ylim(0, 0.8)
        axes[1, col].plot(x, [r["collisions_per_s"] / 1e6 for r in sel], "s-", color="C1")
        axes[1, col].set_xlabel(label)
        if key == "particles":
            axes[1, col].set_xscale("log")
    axes[0, 0].set_ylabel("acceptance")
    axes[1, 0].set_ylabel("collisions / s (millions)")
    axes[0, 0].legend(fontsize=8, loc="center left")
    for ax in axes[1]:
        ax.set_ylim(bottom=0)
    fig.suptitle("jaxdsmc engine, d = 2, 16 replicas, float32, 2 CPU cores", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


if __name__ == "__main__":
    main()
