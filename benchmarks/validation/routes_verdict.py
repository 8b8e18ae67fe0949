"""The statistics of the verdict on docs/shear.md from the routes table (``jaxdsmc reproduce --routes``):
per row the differences between the routes in standard errors, and over the rows chi2 of the response against
the Green-Kubo integral of J' and of J, and of the decorrelated origins' J2(0) against 0, with p-values.

    python benchmarks/validation/routes_verdict.py [benchmarks/results/routes/routes.csv]

Cited by: docs/shear.md, "Routes to eta*".
Stored results: benchmarks/results/routes/routes.csv (its input).
Run time: 0.1 s (it reads the stored table).
"""

from __future__ import annotations

import argparse
import csv
import math
import os


def _p_value(chi2: float, dof: int) -> float:
    """P(X >= chi2) for X ~ chi2(dof): the regularized upper incomplete gamma function Q(dof/2, chi2/2), by its
    series below x = a + 1 and its continued fraction above (Numerical Recipes, gser and gcf)."""
    a, x = dof / 2, chi2 / 2
    if x <= 0:
        return 1.0
    prefactor = math.exp(-x + a * math.log(x) - math.lgamma(a))
    if x < a + 1:
        term = total = 1 / a
        k = 0
        while abs(term) > 1e-15 * abs(total):
            k += 1
            term *= x / (a + k)
            total += term
        return max(0.0, 1 - total * prefactor)
    b, c, d = x + 1 - a, 1e300, 1 / (x + 1 - a)
    h = d
    for i in range(1, 1000):
        an = -i * (i - a)
        b += 2
        d = an * d + b
        d = 1 / (d if abs(d) > 1e-300 else 1e-300)
        c = b + an / c
        c = c if abs(c) > 1e-300 else 1e-300
        h *= d * c
        if abs(d * c - 1) < 1e-15:
            break
    return prefactor * h


def main(path: str = "benchmarks/results/routes/routes.csv") -> dict:
    with open(path) as f:
        rows = [{k: float(v) if v else None for k, v in r.items()} for r in csv.DictReader(f)]
    pairs = {
        "response - J'": ("eta_star_response", "eta_star_gk_direct"),
        "response - J": ("eta_star_response", "eta_star_gk1_direct"),
    }
    out = {}
    for name, (a, b) in pairs.items():
        z = [(r[a] - r[b]) / math.hypot(r[f"{a}_err"], r[f"{b}_err"]) for r in rows]
        out[name] = {"z": z, "chi2": sum(x * x for x in z), "dof": len(z)}
    z = [r["j2_0_decorrelated"] / r["j2_0_decorrelated_err"] for r in rows]
    out["J2(0) decorrelated"] = {"z": z, "chi2": sum(x * x for x in z), "dof": len(z)}
    for name, s in out.items():
        s["p"] = _p_value(s["chi2"], s["dof"])
        cells = "  ".join(f"{int(r['dim'])},{r['alpha']:g}: {x:+.1f}" for r, x in zip(rows, s["z"], strict=True))
        print(f"{name}: chi2 {s['chi2']:.1f} / {s['dof']}, p = {s['p']:.3g}\n  {cells}")
    return out


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("table", nargs="?", default="benchmarks/results/routes/routes.csv", help="the routes table (CSV)")
    args = ap.parse_args()
    if not os.path.isfile(args.table):
        ap.error(f"table: no such file: {args.table}")
    main(args.table)
