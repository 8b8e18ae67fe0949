"""The heat flux's equal-time identities over independent seeds, and the decorrelated kappa*, mu* error bars.

Runs ``jaxdsmc transport`` (natural or decorrelated origins) at several alphas in one batched run per seed, and
analyses every run twice: "new", with the two-pass distribution fit (weights and shells from the first pass's model,
``distribution.fit_log_chi(..., volumes=...)``, the analysis's from 2233bb5 to 08519db), and "old", with the
single-pass one (each shell's weight and cut from its own count: the analysis's before and since). Until 2026-12-25
(later) "new" was the fit as the analysis called it, so after 08519db both were the single pass. Per alpha and fit
it prints, for <S_x Phi_kappa,x>(0) and <S_x Phi_mu,x>(0), the mean deviation from
the exact value over the seeds with its standard error (from the seeds' scatter) and the ratio of the scatter to the
rms reported error; for kappa*, mu* and kappa'* = kappa* - mu*/2 the same ratio (1 for error bars that hold, with a
standard error of about 1 / sqrt(2 (S - 1)) for S seeds).

    python benchmarks/validation/heat_identities.py --dim 2 --origins natural --seeds 16 --time 200
    python benchmarks/validation/heat_identities.py --origins decorrelated --alphas 0.9,0.6,0.3,0.2 --time 400
    python benchmarks/validation/heat_identities.py --particles 1000 --replicas 16 --time 600 --seeds 10 \
        --json benchmarks/results/heat_identities/2d_natural_n1000.json       # 6 min

Cited by: docs/validation.md, "The fit's bias at small samples"; docs/validation.md, "The one-particle heat-flux
Green-Kubo".
Stored results: benchmarks/results/heat_identities/<dim>_<origins>.json (one row per seed and alpha), and
benchmarks/results/heat_identities/2d_natural_n1000.json.
Run time: d = 2 natural, 16 seeds of N = 200, 4 replicas, t = 200 at three alphas: 8 min on the loaded 2-core
machine; decorrelated, t = 400, four alphas: about 5 min per seed there.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

sys.path.insert(
    0, os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
)  # the repository: jaxdsmc

# isort: off
import jaxdsmc as jd

jd.configure()  # first, before JAX starts: one XLA device per core, float64
import numpy as np  # noqa: E402
from jaxdsmc import _io, distribution, experiments, results  # noqa: E402
from jaxdsmc import transport as heat_transport  # noqa: E402

# isort: on

KEYS = (
    "g_mu_self_0_deviation",
    "g_kappa_self_0_deviation",
    "g_mu_self_0_exact",
    "kappa_star",
    "mu_star",
    "kappa_star_fit",
    "mu_star_fit",
    "kappa_prime_star",
    "kappa_prime_star_fit",
    "eta_star",
)


def _former_fit(*args, volumes=None, **kwargs):
    """The single-pass fit (the analysis's since 08519db, and before 2026-12-25): the shells' weights and cut from
    their own counts (no second pass)."""
    return FIT(*args, **kwargs)


def _two_pass_fit(dim: int):
    """The two-pass fit (``volumes``: the shells' weights and cut from the first pass's model), whatever the analysis
    passes: the shells of the speed bins centred on ``c`` (uniform), in ``dim`` dimensions."""

    def fit(c, chi, chi_err, *args, volumes=None, **kwargs):
        dv = float(c[1] - c[0])
        shells = distribution.shell_volume(np.asarray(c) - dv / 2, np.asarray(c) + dv / 2, dim)
        return FIT(c, chi, chi_err, *args, volumes=shells, **kwargs)

    return fit


FIT = distribution.fit_log_chi


def seed_rows(dim, particles, replicas, time_cap, alphas, origins, seed) -> list[dict]:
    """One batched transport run of ``seed`` at ``alphas``, each point analysed with both fits."""
    kept = []

    def keep(run, p):
        kept.append((run, p))
        return heat_transport.measure(run, p)

    scene = jd.Scene(dim=dim, particles=particles, replicas=replicas)
    experiments._green_kubo(
        experiments.transport_scene(scene),
        np.array(alphas),
        keep,
        ("eta_star",),
        results.TransportResult,
        lambda a, d: {},
        time=time_cap,
        seed=seed,
        progress=False,
        origins=origins,
    )
    rows = []
    for run, p in kept:
        row = {"seed": seed, "alpha": alphas[p]}
        for tag, fit in (("new", _two_pass_fit(dim)), ("old", _former_fit)):
            distribution.fit_log_chi = fit
            try:
                m = heat_transport.measure(run, p)
            finally:
                distribution.fit_log_chi = FIT
            for k in KEYS:
                row[f"{tag}_{k}"], row[f"{tag}_{k}_err"] = m.get(k), m.get(f"{k}_err")
        rows.append(_io.to_strict(row))
    return rows


def summary(rows: list[dict]) -> list[str]:
    """Per alpha and fit: the identities' mean deviation over the seeds, and scatter / rms error of each quantity."""
    lines = []
    for alpha in sorted({r["alpha"] for r in rows}, reverse=True):
        at = [r for r in rows if r["alpha"] == alpha]
        for tag in ("new", "old"):
            parts = []
            for k in ("g_mu_self_0_deviation", "g_kappa_self_0_deviation", "kappa_star", "mu_star", "kappa_prime_star"):
                v = np.array([np.nan if r[f"{tag}_{k}"] is None else r[f"{tag}_{k}"] for r in at], float)
                e = np.array([np.nan if r[f"{tag}_{k}_err"] is None else r[f"{tag}_{k}_err"] for r in at], float)
                ok = np.isfinite(v) & np.isfinite(e)
                v, e = v[ok], e[ok]
                if v.size < 2:
                    continue
                ratio = v.std(ddof=1) / np.sqrt(np.mean(e**2))
                parts.append(
                    f"{k} mean {v.mean():+.5f} +- {v.std(ddof=1) / np.sqrt(v.size):.5f}  scatter/err {ratio:.2f}"
                )
            lines.append(f"alpha {alpha} {tag} ({len(at)} seeds): " + "; ".join(parts))
    return lines


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dim", type=int, default=2)
    ap.add_argument("--origins", default="natural", choices=("natural", "decorrelated"))
    ap.add_argument("--alphas", default="0.9,0.6,0.3")
    ap.add_argument("--particles", type=int, default=200)
    ap.add_argument("--replicas", type=int, default=4)
    ap.add_argument("--time", type=float, default=200.0)
    ap.add_argument("--seeds", type=int, default=16, help="seeds 0 ... SEEDS - 1")
    ap.add_argument("--json", help="default benchmarks/results/heat_identities/<dim>d_<origins>.json")
    args = ap.parse_args()
    alphas = [float(a) for a in args.alphas.split(",")]
    path = args.json or os.path.join(
        os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
        "results",
        "heat_identities",
        f"{args.dim}d_{args.origins}.json",
    )
    rows, t0 = [], time.time()
    for seed in range(args.seeds):
        rows += seed_rows(args.dim, args.particles, args.replicas, args.time, alphas, args.origins, seed)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        settings = {k: getattr(args, k) for k in ("dim", "origins", "particles", "replicas", "time")}
        _io.write_json(path, {"settings": settings | {"alphas": alphas}, "rows": rows})
        print(f"seed {seed} done, {time.time() - t0:.0f} s", flush=True)
    print("\n".join(summary(rows)))


if __name__ == "__main__":
    main()
