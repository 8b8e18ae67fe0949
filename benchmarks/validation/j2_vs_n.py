"""Do the velocity correlations J2(0) of the paper's Fig. 3 survive N -> infinity? J2(0) and eta* against N.

J'(0) exceeds J1(0) = 1/2 at strong dissipation (docs/validation.md): the distinct part J2(0) = J'(0) - J1(0)
(Eqs. 28-29 of the seed paper) measures equal-time velocity correlations between different particles. This
benchmark measures J2(0), J'(0), eta* (exponential fit, Eq. 27) and eta* direct (Eq. 24) at several alpha for a
range of N, all alphas of one N in one batched ``jaxdsmc.experiments.viscosity`` run, and fits

    J2(0) = a + b / N        (weighted least squares; a != 0: the correlations survive the limit)

with the standard errors of a and b from the covariance of the fit and its chi2; the same for eta*. The fit with
a = 0 fixed (correlations that vanish like 1/N) is reported beside it, with its chi2.

Equal statistical effort: the same replica-time R (t - t_transient) at every N. J'(t) is a collective correlation
(a product of two sums over N particles, divided by N), so its noise per replica-time does not shrink with N
(docs/physics.md, "Statistics"): equal replica-time gives comparable error bars at every N, and the cost grows like N.
The sizes run smallest first and the results are saved after each, so an interrupted sweep keeps what it did.

    python benchmarks/validation/j2_vs_n.py              # the committed result: 39 min on the shared 2-core machine
    python benchmarks/validation/j2_vs_n.py --quick      # N = 100, 300, 1000, short runs: 67-91 s measured (files in .)
    python benchmarks/validation/j2_vs_n.py --plot-only  # the fits and the figure again from the saved JSON
    python benchmarks/validation/j2_vs_n.py --append --sizes 100000 --largest-time 210  # one more size into the JSON

Cited by: docs/j2.md, "Velocity correlations against N: does J2(0) survive N -> infinity?".
Stored results: benchmarks/results/j2_vs_n.json.
Run time: 39 min (--quick: 67-91 s).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

sys.path.insert(
    0, os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
)  # the repository: jaxdsmc

# isort: off
import jaxdsmc as jd

jd.configure()  # first, before JAX starts: one XLA device per core, float64
import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from jaxdsmc import _io, experiments  # noqa: E402
from jaxdsmc.scene import Scene  # noqa: E402

# isort: on

#: The measured keys kept per (alpha, N), each with its "_err".
MEASURED = ("j_prime_0", "j1_0", "j2_0", "eta_star_fit", "eta_star", "lambda_eta", "a2", "zeta0")
#: The run settings kept per (alpha, N).
SETTINGS = ("alpha", "particles", "replicas", "seed", "time", "transient", "omega0", "gmax_violations")


def measure_size(n: int, alphas: list[float], replicas: int, time_: float, seed: int) -> list[dict]:
    """One batched viscosity run at N = ``n`` for every alpha: a row per alpha with the measured keys, the
    effort R (t - t_transient) and the ``reduced`` values."""
    start = time.perf_counter()
    runs = experiments.viscosity(Scene(particles=n, replicas=replicas), alphas, time=time_, seed=seed, progress=False)
    wall = time.perf_counter() - start
    rows = []
    for r in runs:
        row = {k: r[k] for k in SETTINGS} | {k: r[k] for m in MEASURED for k in (m, f"{m}_err")}
        row["replica_time"] = replicas * (r["time"] - r["transient"])
        row["wall_s"] = wall  # of the batched run, all alphas together, analysis included
        row["compile_s"] = r["compile_time_s"]
        row["warnings"] = r["warnings"]
        rows.append(reduced(row))
    return rows


def num(x) -> float:
    """A JSON number, NaN for null (a quantity the run could not give; written back as null)."""
    return np.nan if x is None else x


def reduced(row: dict) -> dict:
    """``row`` with J'(0), J1(0), J2(0) in units of v0_st^2 (the paper's units, J1(0) = 1/2 exactly), keys
    ``*_star``, with v0_st = 2 omega0 / zeta0 (Eq. 10); their errors are those of the run divided by v0_st^2 (the
    relative error of v0_st^2, about 1e-4, is left out), and J2(0) / J'(0) with the error of J2(0)."""
    v0_sq = (2 * row["omega0"] / num(row["zeta0"])) ** 2
    out = dict(row)
    for key in ("j_prime_0", "j1_0", "j2_0"):
        out[f"{key}_star"], out[f"{key}_star_err"] = num(row[key]) / v0_sq, num(row[f"{key}_err"]) / v0_sq
    jp = num(row["j_prime_0"])
    out["j2_fraction"], out["j2_fraction_err"] = num(row["j2_0"]) / jp, num(row["j2_0_err"]) / jp
    return out


def fit_inverse_n(n, y, err) -> dict:
    """Weighted least-squares fit y = a + b / N: a, b with their standard errors and covariance (from the
    weights alone, not rescaled by chi2), chi2 and the degrees of freedom; and the fit with a = 0 fixed."""
    n, y, err = (np.asarray(v, np.float64) for v in (n, y, err))
    if n.size < 3:
        raise ValueError(f"the fit a + b/N needs at least 3 sizes, got {n.size}")
    design = np.stack([np.ones_like(n), 1.0 / n], axis=1) / err[:, None]
    target = y / err
    cov = np.linalg.inv(design.T @ design)
    (a, b) = cov @ design.T @ target
    chi2 = float(np.sum((target - design @ np.array([a, b])) ** 2))
    b0 = float(np.sum(design[:, 1] * target) / np.sum(design[:, 1] ** 2))  # a = 0 fixed
    chi2_b0 = float(np.sum((target - b0 * design[:, 1]) ** 2))
    return {
        "a": float(a),
        "a_err": float(np.sqrt(cov[0, 0])),
        "b": float(b),
        "b_err": float(np.sqrt(cov[1, 1])),
        "cov_ab": float(cov[0, 1]),
        "chi2": chi2,
        "dof": int(n.size - 2),
        "b_only": b0,
        "b_only_err": float(1 / np.sqrt(np.sum(design[:, 1] ** 2))),
        "chi2_b_only": chi2_b0,
        "dof_b_only": int(n.size - 1),
    }


def fits(rows: list[dict]) -> dict:
    """``fit_inverse_n`` of J2(0), eta* and eta* direct against N, per alpha (where 3 or more sizes are measured);
    the a = 0 fit for J2(0) only."""
    out = {}
    for alpha in sorted({r["alpha"] for r in rows}):
        for key in ("j2_0_star", "eta_star_fit", "eta_star"):
            sel = [r for r in rows if r["alpha"] == alpha and np.isfinite(num(r[f"{key}_err"])) and r[f"{key}_err"] > 0]
            if len(sel) < 3:
                continue
            f = fit_inverse_n([r["particles"] for r in sel], [r[key] for r in sel], [r[f"{key}_err"] for r in sel])
            if key != "j2_0_star":  # eta* = b/N (a = 0) is no hypothesis
                f = {k: v for k, v in f.items() if "b_only" not in k}
            out.setdefault(f"{alpha:g}", {})[key] = f
    return out


def plot(rows: list[dict], fitted: dict, path: str) -> None:
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.9))
    alphas = sorted({r["alpha"] for r in rows})
    for i, alpha in enumerate(alphas):
        sel = sorted((r for r in rows if r["alpha"] == alpha), key=lambda r: r["particles"])
        n = np.array([r["particles"] for r in sel], float)
        col, tag = f"C{i}", rf"$\alpha$ = {alpha:g}"
        f = fitted.get(f"{alpha:g}", {}).get("j2_0_star")
        label = tag if f is None else rf"{tag}: $a$ = {f['a']:.4f}({1e4 * f['a_err']:.0f})"
        axes[0].errorbar(n, [r["j2_0_star"] for r in sel], [r["j2_0_star_err"] for r in sel], fmt="o", color=col,
                         capsize=2, label=label)  # fmt: skip
        if f is not None:
            ns = np.geomspace(n.min() / 1.5, n.max() * 1.5, 100)
            grad = np.stack([np.ones_like(ns), 1 / ns])
            cov = np.array([[f["a_err"] ** 2, f["cov_ab"]], [f["cov_ab"], f["b_err"] ** 2]])
            band = np.sqrt(np.einsum("in,ij,jn->n", grad, cov, grad))
            line = f["a"] + f["b"] / ns
            axes[0].plot(ns, line, "-", color=col, lw=1)
            axes[0].fill_between(ns, line - band, line + band, color=col, alpha=0.2, lw=0)
        axes[1].errorbar(n, [r["j2_fraction"] for r in sel], [r["j2_fraction_err"] for r in sel], fmt="o",
                         color=col, capsize=2, label=tag)  # fmt: skip
        axes[2].errorbar(n, [r["eta_star_fit"] for r in sel], [r["eta_star_fit_err"] for r in sel], fmt="o", color=col,
                         capsize=2, label=f"{tag}, fit (Eq. 27)")  # fmt: skip
        axes[2].errorbar(n * 1.08, [r["eta_star"] for r in sel], [r["eta_star_err"] for r in sel],
                         fmt="s", mfc="none", color=col, capsize=2, label=f"{tag}, direct (Eq. 24)")  # fmt: skip
    efforts: dict[float, list[int]] = {}
    for r in rows:  # the two alphas' transients differ slightly: rounded to 100
        efforts.setdefault(round(r["replica_time"], -2), []).append(r["particles"])
    effort = "; ".join(f"{e:.0f} at N = {min(ns)}" + (f"-{max(ns)}" if max(ns) > min(ns) else "")
                       for e, ns in sorted(efforts.items(), key=lambda item: min(item[1])))  # fmt: skip
    axes[0].axhline(0, color="gray", lw=0.6)
    axes[0].set_ylabel(r"$J_2(0) = J'(0) - J_1(0)$  (units $v_{0,st}^2$)")
    axes[0].set_title(r"fit $a + b/N$, 1$\sigma$ band", fontsize=9)
    axes[1].axhline(0, color="gray", lw=0.6)
    axes[1].set_ylabel(r"$J_2(0) / J'(0)$")
    axes[1].set_title(f"replica-time R (t - transient): {effort}", fontsize=7.5)
    axes[2].set_ylabel(r"$\eta^*$")
    for ax in axes:
        ax.set_xscale("log")
        ax.set_xlabel("N (particles)")
        ax.legend(fontsize=7, frameon=False)
    fig.suptitle("Velocity correlations against N, d = 2, float32", fontsize=10)
    fig.tight_layout()
    _io.write_with(path, lambda tmp: fig.savefig(tmp, dpi=130, format="png"))
    plt.close(fig)


def table(rows: list[dict]) -> str:
    """The rows as a Markdown table (values +- standard errors), per alpha and N."""

    def pm(r, key, digits):
        return f"{r[key]:.{digits}f} +- {r[f'{key}_err']:.{digits}f}"

    lines = [
        "| alpha | N | R (t - transient) | wall (s), both alphas | J2(0) (v0_st^2) | J2(0) / J'(0) | J'(0) (v0_st^2) "
        "| eta* (Eq. 27) | eta* direct (Eq. 24) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in sorted(rows, key=lambda r: (r["alpha"], r["particles"])):
        lines.append(
            f"| {r['alpha']:g} | {r['particles']} | {r['replica_time']:.0f} | {r['wall_s']:.0f} | "
            f"{pm(r, 'j2_0_star', 4)} | {pm(r, 'j2_fraction', 3)} | {pm(r, 'j_prime_0_star', 4)} | "
            f"{pm(r, 'eta_star_fit', 3)} | {pm(r, 'eta_star', 3)} |"
        )
    return "\n".join(lines)


def _floats(name: str, text: str, cast=float) -> list:
    try:
        return [cast(x) for x in text.split(",")]
    except ValueError:
        raise SystemExit(f"--{name} must be a comma-separated list, got {text!r}") from None


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--alphas", default="0.2,0.5")
    p.add_argument("--sizes", default="100,300,1000,3000,10000,30000,100000", help="N, run in increasing order")
    p.add_argument("--replicas", type=int, default=16)
    p.add_argument("--time", type=float, default=510.0, help="run length per replica, transient included")
    p.add_argument("--largest-time", type=float, default=110.0,
                   help="run length at the largest N (the budget's concession: less effort there)")  # fmt: skip
    p.add_argument("--seed", type=int, default=3)
    p.add_argument("--quick", action="store_true", help="N = 100, 300, 1000, 8 replicas, t = 100")
    p.add_argument("--plot-only", action="store_true", help="refit and plot the saved --json, run nothing")
    p.add_argument("--append", action="store_true", help="add the sizes run to the rows saved in --json")
    p.add_argument("--json", default=None, help="default benchmarks/results/j2_vs_n.json (--quick: j2_vs_n_quick.json)")
    p.add_argument("--figure", default=None, help="default docs/j2_vs_N.png (--quick: j2_vs_N_quick.png)")
    a = p.parse_args(argv)
    a.json = a.json or ("j2_vs_n_quick.json" if a.quick else "benchmarks/results/j2_vs_n.json")
    a.figure = a.figure or ("j2_vs_N_quick.png" if a.quick else "docs/j2_vs_N.png")
    alphas, sizes = _floats("alphas", a.alphas), sorted(_floats("sizes", a.sizes, int))
    if a.quick:
        sizes, a.replicas, a.time, a.largest_time = [100, 300, 1000], 8, 100.0, 100.0
    rows, commands = [], []
    if a.plot_only or a.append:
        with open(a.json) as fh:
            saved = json.load(fh)
        rows, commands = [reduced(r) for r in saved["rows"]], saved.get("commands", [])
    if not a.plot_only:
        commands = commands + [sys.argv[1:]]
    if not a.plot_only:
        rows = [r for r in rows if r["particles"] not in sizes]  # a size run again replaces its rows
        for n in sizes:
            rows += measure_size(n, alphas, a.replicas, a.largest_time if n == sizes[-1] else a.time, a.seed)
            for r in rows[-len(alphas) :]:
                print(
                    f"N={n:>6} alpha={r['alpha']:g}: J2(0) = {r['j2_0_star']:.4f} +- {r['j2_0_star_err']:.4f}, "
                    f"J'(0) = {r['j_prime_0_star']:.4f} (v0_st^2), "
                    f"eta* = {r['eta_star_fit']:.4f} +- {r['eta_star_fit_err']:.4f}, "
                    f"direct {r['eta_star']:.4f} +- {r['eta_star_err']:.4f}, {r['wall_s']:.0f} s",
                    flush=True,
                )
            _io.write_json(a.json, {"rows": rows, "fits": fits(rows), "commands": commands})
    fitted = fits(rows)
    _io.write_json(a.json, {"rows": rows, "fits": fitted, "commands": commands})
    print(table(rows))
    for alpha, f in fitted.items():
        j = f["j2_0_star"]
        print(
            f"alpha={alpha}: J2(0) = a + b/N, a = {j['a']:.4f} +- {j['a_err']:.4f}, b = {j['b']:.2f} +- "
            f"{j['b_err']:.2f}, chi2 = {j['chi2']:.2f} / {j['dof']}; a = 0: chi2 = {j['chi2_b_only']:.1f} / "
            f"{j['dof_b_only']}"
        )
    plot(rows, fitted, a.figure)
    return 0


if __name__ == "__main__":
    sys.exit(main())
