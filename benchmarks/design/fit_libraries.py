"""The distribution fit of the Green-Kubo analysis (``jaxdsmc.distribution.fit_log_chi``: a hand-written
Levenberg-Marquardt from 12 starts, jitted and vmapped over the starts and the jackknife curves) against
``scipy.optimize.least_squares`` (Levenberg-Marquardt, MINPACK) on the same residuals, Jacobian by
``jax.jacfwd``, curve by curve, and against ``optimistix.least_squares`` (its Levenberg-Marquardt, jitted and
vmapped like the project's own, where optimistix is installed), both from the Maxwellian start (the first of
the project's): wall time after compilation and the final chi^2 of every curve (docs/performance.md, "Library
choices").

    pip install optimistix   # optional: without it that column is skipped
    python benchmarks/design/fit_libraries.py [--curves 17] [--repeats 3]

The curves: a distribution with an exponential tail (that of tests/test_greenkubo.py), counting noise of
0.2% at the peak of the radial density, one noise draw per curve (seeded).

Cited by: docs/performance.md, "Library choices".
Decided: the distribution fit keeps its own Levenberg-Marquardt (docs/performance.md, "Library choices", gives the
reasons).
Stored results: benchmarks/results/fit_libraries.json.
Run time: not measured.
"""

from __future__ import annotations

import argparse
import json
import os
import time

import jaxdsmc as jd

jd.configure()
import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
from scipy.optimize import least_squares  # noqa: E402

from jaxdsmc import _io, distribution  # noqa: E402

F64 = jnp.float64


def _curves(n: int, seed: int = 1):
    dc = 0.025
    c = (np.arange(240) + 0.5) * dc
    lnchi = -(c**2) + 0.3 * c**2 / (1 + c)  # a heavier tail than the Maxwellian
    chi = np.exp(lnchi)
    chi /= np.sum(chi * 2 * np.pi * c * dc)
    radial = c * chi
    rel = 0.002 / np.sqrt(radial / radial.max())
    rng = np.random.default_rng(seed)
    return c, chi * (1 + rel * rng.normal(size=(n, c.size))), rel * chi


def _inputs(chi, err):
    """What fit_log_chi hands its optimiser (the same masking and weights), and the Maxwellian start."""
    log_chi, weight, _ = distribution.fit_inputs(chi, err)
    start = np.append(np.log(distribution.STARTS[0]), 0.0)  # the log-parameters and the offset
    return log_chi, weight, start


def _optimistix(res, start, log_chi, weight, repeats):
    """optimistix's Levenberg-Marquardt on every curve at once (jit and vmap), or None without optimistix."""
    try:
        import optimistix
    except ImportError:
        print("optimistix is not installed: its column is skipped")
        return None
    solver = optimistix.LevenbergMarquardt(rtol=1e-10, atol=1e-10)

    def one(lc, w):
        sol = optimistix.least_squares(
            lambda p, _: res(p, lc, w), solver, jnp.asarray(start), max_steps=2000, throw=False
        )
        return sol.value, sol.result == optimistix.RESULTS.successful, sol.stats["num_steps"]

    fit = jax.jit(jax.vmap(one))
    x, ok, steps = jax.block_until_ready(fit(jnp.asarray(log_chi), jnp.asarray(weight)))  # compile
    wall = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        x, ok, steps = jax.block_until_ready(fit(jnp.asarray(log_chi), jnp.asarray(weight)))
        wall.append(time.perf_counter() - t0)
    return {
        "wall_s": float(np.median(wall)),
        "x": np.asarray(x),
        "steps": np.asarray(steps).tolist(),
        "converged": np.asarray(ok).tolist(),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--curves", type=int, default=17, help="curves fitted at once (R + 1 jackknife subsets)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", default=os.path.join("benchmarks", "results", "fit_libraries.json"))
    args = ap.parse_args()
    c, chi, err = _curves(args.curves)
    grid = tuple(jnp.asarray(x) for x in distribution.quadrature_grid(c))
    log_chi, weight, start = _inputs(chi, err)

    res = jax.jit(lambda p, lc, w: distribution._residuals(p, grid, lc, w))
    jac = jax.jit(jax.jacfwd(lambda p, lc, w: distribution._residuals(p, grid, lc, w)))

    def chi2_of(theta_offset, i):
        return float(np.sum(np.asarray(res(jnp.asarray(theta_offset), log_chi[i], weight[i])) ** 2))

    distribution.fit_log_chi(c, chi, err)  # compile
    own_t = []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        theta, _ = distribution.fit_log_chi(c, chi, err)
        own_t.append(time.perf_counter() - t0)
    # the offsets fit_log_chi does not return: the best offset for its theta, in closed form
    own_chi2 = []
    for i in range(args.curves):
        r0 = np.asarray(res(jnp.concatenate([jnp.asarray(theta[i]), jnp.zeros(1)]), log_chi[i], weight[i]))
        sw = np.sqrt(weight[i])
        offset = np.sum(sw * r0) / max(np.sum(weight[i]), 1e-300)
        own_chi2.append(chi2_of(np.concatenate([theta[i], [offset]]), i))

    def scipy_fit(i):
        return least_squares(
            lambda p: np.asarray(res(jnp.asarray(p), log_chi[i], weight[i])),
            start,
            jac=lambda p: np.asarray(jac(jnp.asarray(p), log_chi[i], weight[i])),
            method="lm",
            xtol=1e-12,
            ftol=1e-12,
        )

    scipy_fit(0)  # compile the residual and Jacobian
    sp_t = []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        fits = [scipy_fit(i) for i in range(args.curves)]
        sp_t.append(time.perf_counter() - t0)
    sp_chi2 = [chi2_of(f.x, i) for i, f in enumerate(fits)]
    optx = _optimistix(res, start, log_chi, weight, args.repeats)
    if optx is not None:
        optx["chi2"] = [chi2_of(x, i) for i, x in enumerate(optx.pop("x"))]
        optx["chi2_minus_own_max"] = float(np.max(np.array(optx["chi2"]) - np.array(own_chi2)))
        optx["chi2_minus_own_min"] = float(np.min(np.array(optx["chi2"]) - np.array(own_chi2)))
    out = {
        "curves": args.curves,
        "fit_log_chi": {"wall_s": float(np.median(own_t)), "chi2": own_chi2},
        "scipy_least_squares_lm": {
            "wall_s": float(np.median(sp_t)),
            "chi2": sp_chi2,
            "evaluations": [int(f.nfev) for f in fits],
            "converged": [bool(f.success) for f in fits],
        },
        "optimistix_levenberg_marquardt": optx,
        "chi2_scipy_minus_own_max": float(np.max(np.array(sp_chi2) - np.array(own_chi2))),
        "chi2_scipy_minus_own_min": float(np.min(np.array(sp_chi2) - np.array(own_chi2))),
    }
    print(json.dumps({k: v for k, v in out.items()}, indent=1))
    _io.write_json(args.json, out)


if __name__ == "__main__":
    main()
