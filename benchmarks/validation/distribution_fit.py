"""Does the distribution fit reach the least-squares minimum? (docs/validation.md, "The distribution fit")

Runs short Green-Kubo scenes (d = 2 and 3, alpha from 0 to 0.95, N from 20 to 2000, viscosity and transport),
keeps the speed histograms their analysis fits (the pooled curve and the R jackknife curves), and compares the
chi^2 of ``jaxdsmc.distribution.fit_log_chi`` as the analysis calls it (``jackknife=True``: the jackknife curves
searched from the pooled curve's search) with a reference: the lowest chi^2 of 96 further starts (kappa,
p, q, s over up to seven decades) after 300 Levenberg-Marquardt iterations each. Also shown: the same
iterations from the Maxwellian start alone, and, with ``--compare FILE``, another version of the module (for
the fit before 2026-12-23, Adam then Levenberg-Marquardt: ``git show 826c582:jaxdsmc/distribution.py >
old.py``), with the shift of eta* between the two analyses of the same runs in units of its standard error.
Wall times: three calls of each fit on each run's curves after a first (compilation), on the same machine; also
of the search of every curve from every start (``jackknife=False``).

    python benchmarks/validation/distribution_fit.py [--compare old.py] \
        [--json benchmarks/results/distribution_fit.json]
    # the jackknife fit against the one before it (2026-12-24; about 10 minutes):
    git show 4a99cb0:jaxdsmc/distribution.py > old.py
    python benchmarks/validation/distribution_fit.py --compare old.py \
        --json benchmarks/results/distribution_fit_jackknife.json

Cited by: docs/validation.md, "The distribution fit".
Stored results: benchmarks/results/distribution_fit.json, benchmarks/results/distribution_fit_jackknife.json.
Run time: about 10 min with --compare.
"""

from __future__ import annotations

import argparse
import importlib.util
import inspect
import os
import time
from functools import partial

import jaxdsmc as jd

jd.configure()
import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

from jaxdsmc import _io, distribution, experiments  # noqa: E402
from jaxdsmc import viscosity as shear_analysis  # noqa: E402
from jaxdsmc.scene import Scene  # noqa: E402

#: (command, d, alpha, time, N, replicas)
CASES = [
    ("viscosity", 2, 0.6, 200, 2000, 16),
    ("viscosity", 2, 0.6, 2000, 2000, 16),
    ("viscosity", 2, 0.2, 300, 2000, 16),
    ("viscosity", 2, 0.9, 300, 2000, 16),
    ("viscosity", 2, 0.0, 200, 2000, 16),
    ("viscosity", 3, 0.6, 300, 2000, 16),
    ("viscosity", 3, 0.2, 300, 2000, 16),
    ("viscosity", 3, 0.95, 300, 2000, 16),
    ("transport", 2, 0.8, 300, 2000, 16),
    ("transport", 3, 0.8, 300, 2000, 16),
    ("viscosity", 2, 0.6, 100, 100, 4),
    ("viscosity", 3, 0.4, 100, 200, 4),
    ("viscosity", 2, 0.6, 60, 20, 2),
]
GRID = [(k, p, q, s) for k in (1, 4) for p in (0.01, 0.1, 1) for q in (0.01, 0.1, 1, 10) for s in (1e-6, 1e-3, 1, 10)]


def _inputs(chi, err):
    """The curves as fit_log_chi fits them, and their degrees of freedom."""
    log_chi, weight, ok = distribution.fit_inputs(chi, err)
    return jnp.asarray(log_chi), jnp.asarray(weight), np.maximum(ok.sum(-1) - distribution.N_PARAMS - 1, 1)


def _lowest(starts, c, log_chi, weight, steps=300):
    """chi^2 per curve: the lowest over ``starts`` after ``steps`` iterations."""
    grid = tuple(jnp.asarray(x) for x in distribution.quadrature_grid(c))

    def one(theta, lc, w):
        return distribution._levenberg_marquardt(distribution._start(theta, grid, lc, w), grid, lc, w, steps)[2]

    per = jax.jit(jax.vmap(jax.vmap(one, in_axes=(None, 0, 0)), in_axes=(0, None, None)))
    value = np.asarray(per(jnp.log(jnp.asarray(starts, jnp.float64)), log_chi, weight))
    return np.min(np.where(np.isnan(value), np.inf, value), axis=0)


def _walls(fit, c, chi, err, repeats: int = 3) -> list[float]:
    """Wall times of ``repeats`` calls after a first one (compilation)."""
    fit(c, chi, err)
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fit(c, chi, err)
        out.append(time.perf_counter() - t0)
    return out


def _load(path):
    spec = importlib.util.spec_from_file_location("compared_distribution", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    fit = module.fit_log_chi
    if "jackknife" not in inspect.signature(fit).parameters:  # a version from before the option: fits every curve
        module.fit_log_chi = lambda c, chi, err, max_rel_err=0.2, **_: fit(c, chi, err, max_rel_err)
    return module


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--compare", help="another distribution.py to compare (its fit_log_chi and psi)")
    ap.add_argument("--json", default=os.path.join("benchmarks", "results", "distribution_fit.json"))
    args = ap.parse_args()
    other = _load(args.compare) if args.compare else None
    fitted, runs = [], []
    fit, measure = distribution.fit_log_chi, shear_analysis.measure

    def keep_fit(c, chi, chi_err, max_rel_err=0.2, **options):
        fitted.append((np.asarray(c), np.asarray(chi, np.float64), np.asarray(chi_err)))
        return fit(c, chi, chi_err, max_rel_err, **options)

    def keep_run(run, point=0, start=None):
        runs.append(run)
        return measure(run, point, start)

    distribution.fit_log_chi, experiments.measure = keep_fit, keep_run
    rows = []
    for command, dim, alpha, t, n, reps in CASES:
        fitted.clear()
        runs.clear()
        scene = Scene(particles=n, replicas=reps, dim=dim, dtype="float32")
        getattr(experiments, command)(scene, alpha, time=t, progress=False)
        c, chi, err = fitted[-1]
        log_chi, weight, dof = _inputs(chi, err)
        reference = np.minimum(_lowest(GRID, c, log_chi, weight), _lowest(distribution.STARTS, c, log_chi, weight))
        analysis_fit = partial(fit, jackknife=True)  # as the analysis fits them (``viscosity.prepare``)
        _, reduced = analysis_fit(c, chi, err)
        row = {
            "case": {"command": command, "d": dim, "alpha": alpha, "t": t, "N": n, "replicas": reps},
            "curves": int(chi.shape[0]),
            "fit_wall_s": _walls(analysis_fit, c, chi, err),
            "full_search_wall_s": _walls(fit, c, chi, err),
            "reduced_chi2": [float(np.min(reduced)), float(np.max(reduced))],
            "fit_above_reference": float(np.max(reduced * dof / reference - 1)),
            "maxwellian_start_above_reference": float(
                np.max(_lowest(distribution.STARTS[:1], c, log_chi, weight) / reference - 1)
            ),
        }
        if other is not None:
            row["compared_wall_s"] = _walls(other.fit_log_chi, c, chi, err)
            row["compared_above_reference"] = float(np.max(other.fit_log_chi(c, chi, err)[1] * dof / reference - 1))
            if command == "viscosity" and n >= 1000:
                now = measure(runs[-1], 0)
                shear_analysis.distribution = other
                try:
                    before = measure(runs[-1], 0)
                finally:
                    shear_analysis.distribution = distribution
                row["eta_star"] = {"now": now["eta_star"], "compared": before["eta_star"], "err": now["eta_star_err"]}
                row["eta_star_shift_in_errors"] = (now["eta_star"] - before["eta_star"]) / now["eta_star_err"]
        rows.append(row)
        print({k: v for k, v in row.items() if k != "eta_star"}, flush=True)
    _io.write_json(args.json, {"reference": "96 starts x 300 iterations (and the 12 of the fit)", "rows": rows})


if __name__ == "__main__":
    main()
