"""What accuracy costs in time: eta* of the HCS (alpha = 0.6, d = 2) by Green-Kubo.

Three measurements, all written to --out (PNG plots, results.json, and CSV tables):

1. Statistical error against wall time. For several (particles N, replicas R) at alpha = 0.6, and one at
   alpha = 0.9, the run is analysed every few seconds while it goes (jaxdsmc.viscosity.measure on the
   accumulators so far): the relative standard error of eta* (exponential fit, Eq. 27, and direct
   integral, Eq. 24) against the wall time, with the 1/sqrt(t) guide. The first time each reaches 1% is reported.
2. The time step: eta*, a2 and zeta0 against the candidate slots per step K (fixed N, R, time), with the
   wall time of each. The steps are exact (deferred conflicts), so no trend is expected.
3. Finite N: eta*, J'(0), J2(0), a2 against N at a fixed number of replicas and time.
4. kappa* and mu* (section "heat"): as 1. for the transport scene at alpha = 0.6 (kappa* and mu* by the
   exponential fit and by the direct integral, jaxdsmc.transport), the wall and CPU time at which each first
   reaches 3%, and the bias of the fit against the direct integral on the same data (kappa_star_fit_minus_direct).

    python benchmarks/performance/accuracy_cost.py --out accuracy           # about 20 minutes on 2 cores
    python benchmarks/performance/accuracy_cost.py --out accuracy --quick   # a few minutes
    python benchmarks/performance/accuracy_cost.py --out accuracy --sections heat   # kappa* only, about 10 minutes
    python benchmarks/performance/accuracy_cost.py --out benchmarks/results/route_cost --sections routes   # ~15 min

5. Routes (section "routes", not in the default set): the wall time to a 1% eta* at alpha = 0.6 and 0.2
   (d = 2, N = 2000, 16 replicas per batch) by the shear response (jaxdsmc.response, its default estimator),
   by Green-Kubo with J' (jaxdsmc viscosity --target-error 0.01) and by Green-Kubo with the one-particle J
   (--origins decorrelated --target-error 0.01 --time 20000), one after the other on the same machine
   (jaxdsmc.routes.point); docs/route_cost.png.

Cited by: docs/performance.md, "Accuracy and what it costs", and docs/performance.md, "What a 3% kappa* costs", and
docs/shear.md, "Cost of a 1% eta*".
Stored results: benchmarks/results/accuracy_cost.json, benchmarks/results/error_vs_time.csv,
benchmarks/results/time_step.csv, benchmarks/results/finite_n.csv, benchmarks/results/route_cost/,
benchmarks/results/route_cost_j/.
Run time: about 20 min (--quick: a few minutes; --sections heat about 10 min; --sections routes about 15 min).
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import os
import sys
import time

# isort: off
import jaxdsmc as jd

jd.configure()  # first, before JAX starts: one XLA device per core, float64
import matplotlib
import matplotlib.ticker

# isort: on
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from jaxdsmc import _io, experiments, transport, viscosity  # noqa: E402
from jaxdsmc.runner import simulate  # noqa: E402
from jaxdsmc.scene import Params, Scene  # noqa: E402

ALPHA = 0.6


def _eta_fields(m: dict) -> dict:
    return {
        "eta_star_fit": m["eta_star_fit"],
        "rel_err_fit": m["eta_star_fit_err"] / m["eta_star_fit"],
        "eta_star": m["eta_star"],
        "rel_err_direct": m["eta_star_err"] / m["eta_star"],
    }


def _heat_fields(m: dict) -> dict:
    out = {}
    for c in ("kappa_star", "mu_star"):
        for key in (f"{c}_fit", c):
            out |= {key: m[key], f"rel_err_{key}": m[f"{key}_err"] / m[key]}
        out |= {
            f"{c}_fit_minus_direct": m[f"{c}_fit_minus_direct"],
            f"{c}_fit_minus_direct_err": m[f"{c}_fit_minus_direct_err"],
        }
    return out


#: What a curve follows: the scene, the analysis and the fields it records from the analysis.
KINDS = {
    "eta": (experiments.viscosity_scene, viscosity.measure, _eta_fields),
    "heat": (experiments.transport_scene, transport.measure, _heat_fields),
}


def error_curve(
    n: int, replicas: int, wall_cap: float, seed: int = 0, every: float = 5.0, alpha: float = ALPHA, kind: str = "eta"
) -> dict:
    """Relative errors of the coefficients of ``kind`` against wall (and CPU) time for one (N, R), measured
    while the run goes."""
    scene_fn, measure, fields = KINDS[kind]
    alpha, om, speed, start = experiments._steady_setup(alpha, 2, None, 1e9, None)
    scene = scene_fn(Scene(particles=n, replicas=replicas))
    points, t0, cpu0 = [], time.perf_counter(), time.process_time()
    spent = [0.0, 0.0]  # wall and CPU time of the analyses so far: not part of the run's cost

    def monitor(partial) -> bool:
        wall, cpu = time.perf_counter() - t0 - spent[0], time.process_time() - cpu0 - spent[1]
        if partial.time > float(start[0]) + 2 * scene.observables[1].window:
            try:
                m = measure(partial)
                points.append({"wall_s": wall, "cpu_s": cpu, "time": partial.time, **fields(m)})
            except (ValueError, RuntimeError, TypeError):  # not measurable yet (TypeError: a null value)
                pass
        spent[0] = time.perf_counter() - t0 - wall
        spent[1] = time.process_time() - cpu0 - cpu
        return wall > wall_cap

    simulate(
        scene,
        Params(alpha=alpha, omega0=om),
        time=1e9,
        seed=seed,
        window=(start, 1e9),
        speed=speed,
        progress=False,
        monitor=monitor,
        monitor_every=every,
    )
    return {"alpha": float(alpha[0]), "particles": n, "replicas": replicas, "points": points}


def first_below(curve: dict, key: str, level: float = 0.01):
    for p in curve["points"]:
        if p[key] <= level:
            return p
    return None


def sweep(label: str, scenes: list[tuple[dict, Scene]], time_: float, seed: int = 1) -> list[dict]:
    rows = []
    for settings, scene in scenes:
        start = time.perf_counter()
        r = experiments.viscosity(scene, ALPHA, time=time_, seed=seed, progress=False)[0]
        rows.append(
            settings
            | {
                "wall_s": time.perf_counter() - start,
                **{
                    k: r[k]
                    for k in (
                        "eta_star_fit",
                        "eta_star_fit_err",
                        "eta_star",
                        "eta_star_err",
                        "j_prime_0",
                        "j_prime_0_err",
                        "j2_0",
                        "j2_0_err",
                        "a2",
                        "a2_err",
                        "zeta0",
                        "zeta0_err",
                        "lambda_eta",
                        "lambda_eta_err",
                    )
                },
            }
        )
        print(
            f"# {label} {settings}: eta* = {r['eta_star_fit']:.4f} +- {r['eta_star_fit_err']:.4f}, "
            f"a2 = {r['a2']:.5f} +- {r['a2_err']:.5f}, {rows[-1]['wall_s']:.0f} s",
            flush=True,
        )
    return rows


def _csv(path: str, rows: list[dict]) -> None:
    text = io.StringIO()
    writer = csv.DictWriter(text, fieldnames=list(rows[0]))
    writer.writeheader()
    writer.writerows(rows)
    _io.write_atomic(path, text.getvalue())


def plot_errors(
    curves: list[dict],
    path: str,
    keys: tuple[str, str] = ("rel_err_fit", "rel_err_direct"),
    what: str = r"$\eta^*$",
    level: float = 0.01,
) -> None:
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for c in curves:
        pts = c["points"]
        if not pts:
            continue
        w = np.array([p["wall_s"] for p in pts])
        tag = f"alpha={c.get('alpha', ALPHA):g}, N={c['particles']}, R={c['replicas']}"
        line = ax.plot(w, [p[keys[0]] for p in pts], "o-", ms=3, label=f"{tag} (fit)")
        ax.plot(
            w,
            [p[keys[1]] for p in pts],
            "s:",
            ms=3,
            color=line[0].get_color(),
            mfc="none",
            label=f"{tag} (direct)",
        )
    first = next(c["points"][0] for c in curves if c["points"])
    ws = np.geomspace(first["wall_s"], max(p["wall_s"] for c in curves for p in c["points"]), 20)
    ax.plot(ws, first[keys[0]] * np.sqrt(first["wall_s"] / ws), "k--", lw=0.8, label=r"$\propto t^{-1/2}$")
    ax.axhline(level, color="gray", lw=0.6)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("wall time (s), 2-core CPU")
    ax.set_ylabel(f"relative standard error of {what}")
    ax.set_title(f"Green-Kubo {what}, d = 2")
    ax.legend(fontsize=7, frameon=False)
    fig.tight_layout()
    _io.write_with(path, lambda tmp: fig.savefig(tmp, dpi=150, format="png"))
    plt.close(fig)


def plot_dependence(rows: list[dict], x: str, path: str, xlabel: str, logx: bool = False) -> None:
    fig, axes = plt.subplots(1, 3, figsize=(11, 3.4))
    xs = np.array([r[x] for r in rows], float)
    for ax, (key, label) in zip(
        axes, [("eta_star_fit", r"$\eta^*$ (Eq. 27)"), ("a2", r"$a_2$"), ("zeta0", r"$\zeta_0$")], strict=True
    ):
        ax.errorbar(xs, [r[key] for r in rows], [r[f"{key}_err"] for r in rows], fmt="o", capsize=2)
        if key == "eta_star_fit":
            ax.errorbar(
                xs * 1.03 if logx else xs + 0.01 * np.ptp(xs),
                [r["eta_star"] for r in rows],
                [r["eta_star_err"] for r in rows],
                fmt="s",
                mfc="none",
                capsize=2,
                label="direct (Eq. 24)",
            )
            ax.legend(fontsize=7, frameon=False)
        ax.set_xlabel(xlabel)
        ax.set_ylabel(label)
        if logx:
            ax.set_xscale("log")
            ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    fig.tight_layout()
    _io.write_with(path, lambda tmp: fig.savefig(tmp, dpi=150, format="png"))
    plt.close(fig)


#: The one-particle route's time cap in the cost section: its error is checked every 5% of it, so the wall
#: time it reports to 1% is late by at most the time of 1000 time units.
ONE_PARTICLE_TIME = 20000.0


def plot_route_cost(rows: list[dict], path: str) -> None:
    """Wall time to a 1% eta* by each route, per alpha (bars)."""
    fig, ax = plt.subplots(figsize=(5, 3.5))
    x = np.arange(len(rows))
    routes = (("response", "shear response"), ("gk", "Green-Kubo J'"), ("gk1", "Green-Kubo J (Eq. 25)"))
    for k, (key, label) in enumerate(routes):
        ax.bar(x + (k - 1) * 0.27, [r[f"wall_time_{key}_s"] for r in rows], 0.27, label=label)
    ax.set_xticks(x, [f"alpha = {r['alpha']:g}" for r in rows])
    ax.set_ylabel("wall time to a 1% eta* (s)")
    ax.set_ylim(0, 1.45 * max(r[f"wall_time_{key}_s"] for r in rows for key, _ in routes))
    ax.set_title("d = 2, N = 2000, 16 replicas per batch, 2 cores")
    ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    _io.write_with(path, lambda tmp: fig.savefig(tmp, dpi=110, format="png"))
    plt.close(fig)


def _load(path: str) -> dict:
    try:
        with open(path) as fh:
            return json.load(fh)
    except (OSError, ValueError):
        return {}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", required=True)
    p.add_argument("--quick", action="store_true")
    p.add_argument(
        "--sections", default="curves,curves09,timestep,finite,heat", help="comma-separated subset to (re)run"
    )
    args = p.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    quick, sections = args.quick, set(args.sections.split(","))
    path = os.path.join(args.out, "results.json")
    results = _load(path)  # sections not rerun are kept

    def save():
        _io.write_json(path, results)

    if "curves" in sections:
        cap = 40.0 if quick else 300.0
        configs = [(1000, 16), (2000, 16)] if quick else [(1000, 16), (2000, 16), (2000, 64), (10_000, 16)]
        curves = []
        for n, r in configs:
            curves.append(error_curve(n, r, cap))
            hit = first_below(curves[-1], "rel_err_fit")
            print(
                f"# N={n} R={r}: 1% (fit) after {hit['wall_s']:.0f} s"
                if hit
                else f"# N={n} R={r}: not 1% in {cap:.0f} s",
                flush=True,
            )
        results["curves"] = curves
        results["first_1pct_fit"] = {f"{c['particles']}x{c['replicas']}": first_below(c, "rel_err_fit") for c in curves}
        results["first_1pct_direct"] = {
            f"{c['particles']}x{c['replicas']}": first_below(c, "rel_err_direct") for c in curves
        }
        save()
        _csv(
            os.path.join(args.out, "error_vs_time.csv"),
            [{"particles": c["particles"], "replicas": c["replicas"], **p} for c in curves for p in c["points"]],
        )
    if "curves09" in sections:  # the weaker dissipation, one setting
        curve = error_curve(2000, 16, 40.0 if quick else 150.0, alpha=0.9)
        hit = first_below(curve, "rel_err_fit")
        print(
            f"# alpha=0.9 N=2000 R=16: 1% (fit) after {hit['wall_s']:.0f} s" if hit else "# alpha=0.9: not 1%",
            flush=True,
        )
        results["curves"] = [c for c in results.get("curves", []) if c.get("alpha", ALPHA) != 0.9] + [curve]
        results["first_1pct_fit"] = results.get("first_1pct_fit", {}) | {"alpha0.9_2000x16": hit}
        save()
    if "curves" in results:
        plot_errors(results["curves"], os.path.join(args.out, "accuracy_cost.png"))

    if "timestep" in sections:
        n_step, reps, time_step = (500, 16, 300.0) if quick else (1000, 32, 1500.0)
        fractions = (0.01, 0.2) if quick else (0.01, 0.05, 0.1, 0.2)
        scenes = [
            (
                {"pairs": max(1, round(f * n_step / 2)), "fraction": f},
                Scene(particles=n_step, replicas=reps, pairs=max(1, round(f * n_step / 2))),
            )
            for f in fractions
        ]
        results["time_step"] = sweep("time step", scenes, time_step)
        save()
        _csv(os.path.join(args.out, "time_step.csv"), results["time_step"])
    if "time_step" in results:
        plot_dependence(
            results["time_step"],
            "fraction",
            os.path.join(args.out, "accuracy_cost_timestep.png"),
            "candidate slots per step / particles, 2K/N",
            logx=True,
        )

    if "finite" in sections:
        sizes = (250, 1000) if quick else (250, 500, 1000, 2000, 5000)
        results["finite_n"] = sweep(
            "finite N", [({"particles": n}, Scene(particles=n, replicas=32)) for n in sizes], 200.0 if quick else 1000.0
        )
        save()
        _csv(os.path.join(args.out, "finite_n.csv"), results["finite_n"])
    if "finite_n" in results:
        rows = [r | {"inverse_n": 1.0 / r["particles"]} for r in results["finite_n"]]
        plot_dependence(rows, "inverse_n", os.path.join(args.out, "accuracy_cost_N.png"), "1 / N (particles)")
    if "routes" in sections:
        from jaxdsmc import routes

        rows = []
        for alpha in (0.6, 0.2):
            row, _, _ = routes.point(
                2,
                alpha,
                target_error=0.01,
                particles=2000,
                replicas=16,
                seed=0,
                progress=False,
                one_particle_error=0.01,
                one_particle_time=ONE_PARTICLE_TIME,
            )
            rows.append(row)
            print(
                f"# alpha={alpha}: 1% by response in {row['wall_time_response_s']:.0f} s, "
                f"by Green-Kubo J' in {row['wall_time_gk_s']:.0f} s, "
                f"by Green-Kubo J in {row['wall_time_gk1_s']:.0f} s",
                flush=True,
            )
        results["routes"] = rows
        save()
    if "routes" in results:
        plot_route_cost(
            results["routes"], os.path.join(os.path.dirname(os.path.dirname(__file__)), "..", "docs", "route_cost.png")
        )
    if "heat" in sections:
        cap = 40.0 if quick else 240.0
        curves = [
            error_curve(n, r, cap, every=20.0, kind="heat")
            for n, r in ([(1000, 16)] if quick else [(1000, 16), (2000, 16)])
        ]
        results["heat_curves"] = curves
        results["first_3pct_kappa"] = {
            f"{c['particles']}x{c['replicas']}": {
                k: first_below(c, f"rel_err_{k}", 0.03) for k in ("kappa_star_fit", "kappa_star", "mu_star_fit")
            }
            for c in curves
        }
        save()
    if "heat_curves" in results:
        plot_errors(
            results["heat_curves"],
            os.path.join(args.out, "accuracy_cost_kappa.png"),
            ("rel_err_kappa_star_fit", "rel_err_kappa_star"),
            r"$\kappa^*$",
            0.03,
        )
    print(json.dumps({k: v for k, v in results.items() if k.startswith("first")}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
