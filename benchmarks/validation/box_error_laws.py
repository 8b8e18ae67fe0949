"""The elastic gas's eta* and kappa* from waves imposed on the box, extrapolated to k -> 0 and corrected to zero
cell size and time step, and DSMC's discretisation error laws measured (``jaxdsmc.waves``; docs/box.md,
"Discretisation errors", "Elastic hydrodynamics").

    python benchmarks/validation/box_error_laws.py --series SERIES   # run one series (below), its rows replaced
    python benchmarks/validation/box_error_laws.py --analyse         # the fits, the figure docs/box_error_laws.png

Series (``SERIES``): ``{eta,kappa}-{dx,dt}-{2,3}d``, the error laws: one wave of harmonic 1 (k lambda about
0.28) at cell sides along the wave vector dx / lambda from 0.2 to 2 (at dt = 0.2 tau_c) or time steps dt / tau_c
from 0.2 to 2 (at dx = 0.2 lambda), every point of a law from one seed, so that the walkers pair up across its
points (the fit's jackknife); ``ppc-{2,3}d``, eta's law points with 4 times the particles per cell;
``{eta,kappa}-dxk-{2,3}d``, the cell laws at k lambda = 0.139 (dx = 0.2 and 2 lambda); ``{eta,kappa}-k1-{2,3}d``,
one wave per run at harmonics 1, 2, 3 of one slab, for the extrapolation to k -> 0; ``{eta,kappa}-k-{2,3}d``, the
three harmonics superposed in one slab (a heat wave's do not superpose: measured), and ``eta-kdt-{2,3}d``, the
eta k series at dt = tau_c. Each series takes one to five minutes on the 2 cores when they are quiet. The rows
(each wave's coefficient, its error and its leave-one-walker-out values) go to ``--out`` (default
benchmarks/results/box_error_laws.json, rewritten whole, strict JSON); ``--analyse`` adds the fits to it and
draws the figure.

Cited by: docs/box.md, "Discretisation errors", and docs/box.md, "Elastic hydrodynamics".
Stored results: benchmarks/results/box_error_laws.json, docs/box_error_laws.png.
Run time: 1-5 min per series; all series about 30 CPU min.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time
from dataclasses import dataclass, replace

sys.path.insert(
    0, os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
)  # the repository: jaxdsmc

# isort: off
import jaxdsmc as jd

jd.configure()
import jax  # noqa: E402
import numpy as np  # noqa: E402

from jaxdsmc import _io, geometry, waves  # noqa: E402

# isort: on

#: Chapman-Enskog values (docs/box.md, "Modes").
EXACT = {2: {"eta_star": 1.021971, "kappa_star": 1.029724}, 3: {"eta_star": 1.016034, "kappa_star": 1.025218}}
KIND = {"eta": "transverse", "kappa": "heat"}
NAME = {"eta": "eta_star", "kappa": "kappa_star"}
OUT = "benchmarks/results/box_error_laws.json"
FIGURE = "docs/box_error_laws.png"


@dataclass(frozen=True)
class Slab:
    """A slab L x w (x w) with its particles, replicas, run time and cells across it, and the waves' amplitude."""

    dim: int
    length: float
    width: float
    particles: int
    replicas: int
    time: float
    across: int
    amplitude: float
    harmonics: tuple = (1,)
    t_min: float = 1.0


# the laws: k lambda = 0.278 (disks) and 0.283 (spheres), one harmonic; the k series: k lambda = 0.185 h (eta), 0.0695 h
# (kappa, disks) and 0.0925 h (kappa, spheres), h = 1, 2, 3
LAW = {
    ("eta", 2): Slab(2, 8.0, 1.0, 8000, 16, 16.0, 7, 0.4),
    ("kappa", 2): Slab(2, 8.0, 1.0, 8000, 16, 12.0, 7, 0.3),
    ("eta", 3): Slab(3, 5.0, 0.675, 12000, 16, 8.0, 3, 0.4, t_min=0.5),
    ("kappa", 3): Slab(3, 5.0, 0.675, 12000, 16, 6.0, 3, 0.3, t_min=0.5),
}
K_SERIES = {
    ("eta", 2): Slab(2, 12.0, 1.0, 40000, 16, 27.0, 10, 0.3, (1, 2, 3)),
    ("eta", 3): Slab(3, 7.65, 0.675, 40000, 16, 18.0, 4, 0.3, (1, 2, 3), t_min=0.5),
    ("kappa", 2): Slab(2, 32.0, 1.0, 50000, 16, 92.0, 3, 0.16, (1, 2, 3)),
    ("kappa", 3): Slab(3, 15.3, 0.675, 50000, 16, 52.0, 3, 0.16, (1, 2, 3), t_min=0.5),
}
#: eta and kappa at several k from one wave per run (harmonic h of the slab, run time time / h^2): superposed heat waves
#: interfere (the heat equation's coefficients depend on T at first order: measured, the kappa-k series)
K1_SERIES = {
    ("eta", 2): Slab(2, 16.0, 1.0, 25000, 16, 48.0, 10, 0.4, (1, 2, 3)),
    ("eta", 3): Slab(3, 10.2, 0.675, 25000, 16, 32.0, 3, 0.4, (1, 2, 3), t_min=0.5),
    ("kappa", 2): Slab(2, 32.0, 1.0, 25000, 16, 92.0, 3, 0.3, (1, 2, 3)),
    ("kappa", 3): Slab(3, 15.3, 0.675, 25000, 16, 52.0, 2, 0.3, (1, 2, 3), t_min=0.5),
}
#: the cell laws again at k lambda = 0.139, dx / lambda = 0.2 and 2 (at 0.28 the heat mode is 17-23% below
#: D_T k^2, and its cell law is k-dependent: measured)
DXK = {
    ("kappa", 2): Slab(2, 16.0, 1.0, 25000, 16, 23.0, 3, 0.3),
    ("kappa", 3): Slab(3, 10.2, 0.675, 25000, 16, 22.0, 2, 0.3, t_min=0.5),
    ("eta", 2): Slab(2, 16.0, 1.0, 25000, 16, 36.0, 7, 0.4),
    ("eta", 3): Slab(3, 10.2, 0.675, 25000, 16, 24.0, 3, 0.4, t_min=0.5),
}
DX = {2: (0.2, 0.35, 0.5, 0.75, 1.0, 1.5, 2.0), 3: (0.2, 0.5, 1.0, 1.5, 2.0)}
DT = (0.5, 1.0, 1.5, 2.0)  # with the dx scan's (0.2, 0.2)
KAPPA_DX, KAPPA_DT = (0.2, 1.0, 2.0), (1.0, 2.0)
#: the points of the eta laws repeated with 4 times the particles per cell (half the replicas)
PPC = ((0.2, 0.2, None), (1.0, 0.2, None), (2.0, 0.2, None), (0.2, 1.0, None), (0.2, 2.0, None))
#: the time steps of the eta k series repeated (does the time-step error depend on k?)
KDT = (1.0,)  # (at 2 tau_c harmonic 3 has decayed before t_min)
#: the k series' discretisation: dx / lambda, dt / tau_c (corrected by the measured laws)
K_DISCRETISATION = {"eta": (0.2, 0.2), "kappa": (0.2, 0.4)}


def series_points(name: str) -> tuple[Slab, list[tuple]]:
    """The slab and the points (dx / lambda, dt / tau_c, cells across or None for the slab's[, the one harmonic
    of the run]) of a series."""
    what, axis, dim = name.split("-") if name.startswith(("eta", "kappa")) else ("eta",) + tuple(name.split("-"))
    dim = int(dim[0])
    if axis == "ppc":
        law = LAW[("eta", dim)]
        return replace(law, particles=4 * law.particles, replicas=law.replicas // 2), list(PPC)
    if axis == "k":
        return K_SERIES[(what, dim)], [K_DISCRETISATION[what] + (None,)]
    if axis == "dxk":
        return DXK[(what, dim)], [(0.2, 0.2, None), (2.0, 0.2, None)]
    if axis == "k1":
        slab = K1_SERIES[(what, dim)]
        return slab, [K_DISCRETISATION[what] + (None, h) for h in slab.harmonics]
    if axis == "kdt":
        return K_SERIES[(what, dim)], [(K_DISCRETISATION[what][0], x, None) for x in KDT]
    scan = {("eta", "dx"): DX[dim], ("eta", "dt"): DT, ("kappa", "dx"): KAPPA_DX, ("kappa", "dt"): KAPPA_DT}
    scan = scan[(what, axis)]
    points = [(x, 0.2, None) for x in scan] if axis == "dx" else [(0.2, x, None) for x in scan]
    return LAW[(what, dim)], points


SERIES = [f"{w}-{a}-{d}d" for w in ("eta", "kappa") for a in ("dx", "dt", "k") for d in (2, 3)] + [
    "eta-kdt-2d",
    "eta-kdt-3d",
    "ppc-2d",
    "ppc-3d",
    "kappa-k1-2d",
    "kappa-k1-3d",
    "eta-k1-2d",
    "eta-k1-3d",
    "kappa-dxk-2d",
    "kappa-dxk-3d",
    "eta-dxk-2d",
    "eta-dxk-3d",
]


def measure(name: str, slab: Slab, dx: float, dt: float, across: int | None, seed: int, harmonic=None) -> dict:
    """One run of a series' point: each wave's coefficient with its error and leave-one-walker-out values (one
    wave of ``harmonic`` for time / harmonic^2 if given)."""
    if harmonic is not None:
        slab = replace(slab, harmonics=(harmonic,), time=slab.time / harmonic**2)
    d = slab.dim
    what = "kappa" if name.startswith("kappa") else "eta"
    lam, tau0 = geometry.mean_free_path(d), geometry.mean_free_time(d, 0.5)
    sides = (slab.length,) + (slab.width,) * (d - 1)
    n_x = max(1, round(slab.length / (dx * lam)))
    cells = (n_x,) + ((slab.across if across is None else across),) * (d - 1)
    wave_list = tuple(jd.Wave(KIND[what], slab.amplitude, axis=0, harmonic=h) for h in slab.harmonics)
    scene = jd.Scene(
        dim=d,
        particles=slab.particles,
        replicas=slab.replicas,
        box=jd.Box(sides=sides, cells=cells, dt=dt * tau0, waves=wave_list),
        observables=(jd.ModeTrace(samples=1000, harmonics=slab.harmonics),),
    )
    start = time.perf_counter()
    run = jd.simulate(scene, jd.Params(alpha=1.0), time=slab.time, seed=seed, progress=False)
    wall = time.perf_counter() - start
    rows = []
    for w in wave_list:
        dec = waves.decay(run, w, t_min=slab.t_min)
        value, err = waves.elastic_coefficient(dec, d)[NAME[what]]
        rows.append(
            {
                "harmonic": w.harmonic,
                "k_lambda": dec.k * lam,
                "value": value,
                "error": err,
                "leave": waves.coefficient_leave(dec, d).tolist(),
                "temperature": dec.temperature,
                "window": [dec.t_min, dec.t_max],
            }
        )
    t_w = float(np.mean([r["temperature"] for r in rows]))
    box = scene.box
    return {
        "series": name,
        "dim": d,
        "coefficient": NAME[what],
        "exact": EXACT[d][NAME[what]],
        "sides": list(sides),
        "cells": list(box.cells),
        "particles": slab.particles,
        "replicas": slab.replicas,
        "time": slab.time,
        "amplitude": slab.amplitude,
        "seed": seed,
        "dx_over_lambda": box.cell_sides[0] / lam,
        "across_over_lambda": box.cell_sides[1] / lam,
        "particles_per_cell": slab.particles / box.n_cells,
        "dt_over_tau": box.dt / geometry.mean_free_time(d, t_w),
        "dt_over_tau0": box.dt / tau0,
        "waves": rows,
        "wall_s": wall,
    }


def load(path: str) -> dict:
    if os.path.exists(path):
        with open(path) as f:
            return json.load(f)
    return {"rows": []}


def save(path: str, data: dict) -> None:
    data["machine"] = f"{platform.machine()}, {os.cpu_count()} cores, jax {jax.__version__}"
    _io.write_json(path, data)


def run_series(name: str, path: str, seed: int) -> None:
    slab, points = series_points(name)
    data = load(path)
    data["rows"] = [r for r in data["rows"] if r["series"] != name]
    for dx, dt, across, *harmonic in points:
        row = measure(name, slab, dx, dt, across, seed, *harmonic)
        data["rows"].append(row)
        save(path, data)
        summary = [(round(w["k_lambda"], 3), round(w["value"], 4), round(w["error"], 4)) for w in row["waves"]]
        print(f"{name} dx/lambda {row['dx_over_lambda']:.3f} dt/tau {row['dt_over_tau']:.3f}: {summary}", flush=True)


def _law_points(rows: list, what: str, axis: str, dim: int, series: str | None = None) -> list:
    """The rows of a law's scan (its own series, with the dx scan's point at dx = 0.2 lambda, dt = 0.2 tau_c for
    the dt law), or the rows of ``series`` (the ``ppc`` points) at the other parameter's 0.2."""
    if series is not None:
        own = [r for r in rows if r["series"] == series]
        if axis == "dx":
            own = [r for r in own if abs(r["dt_over_tau0"] - 0.2) < 1e-9]
        else:
            own = [r for r in own if abs(r["dx_over_lambda"] - min(q["dx_over_lambda"] for q in own)) < 0.02]
    else:
        own = [r for r in rows if r["series"] == f"{what}-{axis}-{dim}d"]
        if axis == "dt":
            ref = [r for r in rows if r["series"] == f"{what}-dx-{dim}d" and abs(r["dt_over_tau0"] - 0.2) < 1e-9]
            own += sorted(ref, key=lambda r: r["dx_over_lambda"])[:1]
    return sorted(own, key=lambda r: r[f"{axis}_over_{'lambda' if axis == 'dx' else 'tau'}"])


def law_fit(rows: list, what: str, axis: str, dim: int, series: str | None = None) -> dict | None:
    """a in X(x) = X(0) + X_CE a x^2 (x = dx / lambda or dt / tau_c at the window's temperature), jackknife over
    the paired walkers: the additive reading of the discretisation error (the cell's or the step's extra
    transport does not share the gas's dispersion at finite k)."""
    pts = _law_points(rows, what, axis, dim, series)
    if len(pts) < 2:
        return None
    x = [r["dx_over_lambda"] if axis == "dx" else r["dt_over_tau"] for r in pts]
    y = [r["waves"][0]["value"] for r in pts]
    leave = np.array([r["waves"][0]["leave"] for r in pts]).T
    exact = pts[0]["exact"]
    fit = waves.fit_quadratic(x, y, leave=leave)
    law = geometry.predicted_law(dim)
    published = {
        ("eta", "dx"): law.viscosity_cell,
        ("eta", "dt"): law.viscosity_step,
        ("kappa", "dx"): law.conductivity_cell,
        ("kappa", "dt"): law.conductivity_step,
    }[(what, axis)]
    return {
        "x": x,
        "y": y,
        "y_err": list(fit.errors),
        "exact": exact,
        "intercept": list(fit.value),
        "slope": list(fit.slope),
        "a": [fit.slope[0] / exact, fit.slope[1] / exact],
        "a_relative": list(fit.coefficient),
        "chi2": fit.chi2,
        "dof": fit.dof,
        "predicted_a": published,
        "k_lambda": pts[0]["waves"][0]["k_lambda"],
        "particles_per_cell": [r["particles_per_cell"] for r in pts],
    }


def k_fit(rows: list, what: str, dim: int, laws: dict, series: tuple = ("k",), k_max: float = 1.0) -> dict | None:
    """X(k -> 0) of the k series (the waves at k lambda <= ``k_max`` of the rows of ``{what}-{s}-{dim}d`` for s
    in ``series``, their walkers paired by index), corrected by the measured laws to zero cell size and time
    step."""
    pts = [r for s in series for r in rows if r["series"] == f"{what}-{s}-{dim}d"]
    waves_ = [w for q in pts for w in q["waves"] if w["k_lambda"] <= k_max]
    if len({round(w["k_lambda"], 6) for w in waves_}) < 2:
        return None
    r = pts[0]
    x = [w["k_lambda"] for w in waves_]
    y = [w["value"] for w in waves_]
    leave = np.array([w["leave"] for w in waves_]).T
    fit = waves.fit_quadratic(x, y, leave=leave)
    exact = r["exact"]
    correction, corr_err = 0.0, 0.0
    for axis, xv in (("dx", r["dx_over_lambda"]), ("dt", r["dt_over_tau"])):
        # the cell law at the smaller k where it is measured there (the heat mode's depends on k)
        law = (laws.get(f"{what}-dx-{dim}d-k0.139") if axis == "dx" else None) or laws.get(f"{what}-{axis}-{dim}d")
        if law is None:  # not measured: the predicted law, its error taken as its size
            law_ = geometry.predicted_law(dim)
            a = {("eta", "dx"): law_.viscosity_cell, ("eta", "dt"): law_.viscosity_step}.get((what, axis))
            a = a if a is not None else (law_.conductivity_cell if axis == "dx" else law_.conductivity_step)
            a_err = a
        else:
            a, a_err = law["a"]
        correction += exact * a * xv**2
        corr_err = math.hypot(corr_err, exact * a_err * xv**2)
    value = fit.value[0] - correction
    error = math.hypot(fit.value[1], corr_err)
    quartic = None
    if len(x) >= 3:  # y0 + c1 x^2 + c2 x^4, the dispersion's curvature: the same weights, jackknife over the rows
        x2, sigma = np.asarray(x) ** 2, np.asarray(fit.errors)
        solve = np.linalg.pinv(np.stack([np.ones_like(x2), x2, x2**2], axis=1) / sigma[:, None])
        q0 = (solve @ (np.asarray(y) / sigma))[0]
        q_leave = np.array([(solve @ (row / sigma))[0] for row in leave])
        quartic = [float(q0 - correction), float(math.hypot(waves.jackknife_error(q_leave), corr_err))]
    return {
        "k_lambda": x,
        "values": y,
        "errors": list(fit.errors),
        "k0": list(fit.value),
        "dispersion_b": list(fit.coefficient),
        "chi2": fit.chi2,
        "dof": fit.dof,
        "dx_over_lambda": r["dx_over_lambda"],
        "dt_over_tau": r["dt_over_tau"],
        "discretisation_correction": [-correction, corr_err],
        "value": [value, error],
        "value_quartic": quartic,
        "exact": exact,
        "deviation_sigma": (value - exact) / error,
    }


def kdt_fit(rows: list, dim: int) -> dict | None:
    """The time-step law at each k of the eta k series (its dt = 0.2 tau_c run and the ``KDT`` runs, one seed),
    a(k) = c1(k) / eta_CE, extrapolated to k -> 0 (jackknife over the paired walkers throughout)."""
    base = [r for r in rows if r["series"] == f"eta-k-{dim}d"]
    more = [r for r in rows if r["series"] == f"eta-kdt-{dim}d"]
    if not base or not more:
        return None
    pts = sorted(base[:1] + more, key=lambda r: r["dt_over_tau"])
    exact = pts[0]["exact"]
    x = [r["dt_over_tau"] for r in pts]
    per_k, leaves, k_lambda = [], [], []
    for h in range(len(pts[0]["waves"])):
        y = [r["waves"][h]["value"] for r in pts]
        leave = np.array([r["waves"][h]["leave"] for r in pts]).T
        fit = waves.fit_quadratic(x, y, leave=leave)
        k_lambda.append(pts[0]["waves"][h]["k_lambda"])
        per_k.append([fit.slope[0] / exact, fit.slope[1] / exact])
        leaves.append(fit.leave[:, 2] / exact)
    k0 = waves.fit_quadratic(k_lambda, [a for a, _ in per_k], leave=np.array(leaves).T)
    return {
        "dt_over_tau": x,
        "k_lambda": k_lambda,
        "a_at_k": per_k,
        "a": list(k0.value),
        "k_dependence": list(k0.slope),
        "chi2": k0.chi2,
        "dof": k0.dof,
        "predicted_a": geometry.predicted_law(dim).viscosity_step,
    }


def figure(fits: dict, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    colours = {2: "tab:blue", 3: "tab:red"}
    for ax, axis, label in ((axes[0], "dx", "dx / lambda"), (axes[1], "dt", "dt / tau_c")):
        for dim in (2, 3):
            f = fits["laws"].get(f"eta-{axis}-{dim}d")
            if f is None:
                continue
            c, ex = colours[dim], f["exact"]
            n_c = f"{min(f['particles_per_cell']):.0f}"
            ax.errorbar(
                f["x"],
                np.array(f["y"]) / ex,
                np.array(f["y_err"]) / ex,
                fmt="o",
                color=c,
                label=f"d = {dim}, {n_c}+ per cell",
            )
            more = fits["laws"].get(f"eta-{axis}-{dim}d-ppc")
            if more is not None:
                n_c = f"{min(more['particles_per_cell']):.0f}"
                ax.errorbar(
                    more["x"],
                    np.array(more["y"]) / ex,
                    np.array(more["y_err"]) / ex,
                    fmt="s",
                    mfc="none",
                    color=c,
                    label=f"d = {dim}, {n_c}+ per cell",
                )
            s = np.linspace(0, max(f["x"]) * 1.05, 100)
            base = f["intercept"][0] / ex
            ax.plot(s, base + f["a"][0] * s**2, "-", color=c, lw=1, label=f"fit a = {f['a'][0]:.3f}({f['a'][1]:.3f})")
            source = "published" if dim == 3 else "derived"
            ax.plot(s, base + f["predicted_a"] * s**2, "--", color=c, lw=1, label=f"{source} {f['predicted_a']:.3f}")
        ax.set_xlabel(label)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].set_ylabel("eta / eta_CE")
    axes[0].set_title("cell size (dt = 0.2 tau_c)")
    axes[1].set_title("time step (dx = 0.2 lambda)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def analyse(path: str, figure_path: str) -> dict:
    data = load(path)
    rows = data["rows"]
    laws = {}
    for what in ("eta", "kappa"):
        for axis in ("dx", "dt"):
            for dim in (2, 3):
                f = law_fit(rows, what, axis, dim)
                if f is not None:
                    laws[f"{what}-{axis}-{dim}d"] = f
    for axis in ("dx", "dt"):
        for dim in (2, 3):
            f = law_fit(rows, "eta", axis, dim, series=f"ppc-{dim}d")
            if f is not None:
                laws[f"eta-{axis}-{dim}d-ppc"] = f
    for what in ("eta", "kappa"):
        for dim in (2, 3):
            f = law_fit(rows, what, "dx", dim, series=f"{what}-dxk-{dim}d")
            if f is not None:
                laws[f"{what}-dx-{dim}d-k0.139"] = f
    k = {}
    fits_k = (("eta", ("k",), 1.0), ("eta", ("k1",), 1.0), ("eta", ("k1",), 0.3), ("kappa", ("k",), 1.0))
    for what, series, k_max in fits_k + (("kappa", ("k1",), 1.0), ("kappa", ("k1",), 0.2)):
        for dim in (2, 3):
            f = k_fit(rows, what, dim, laws, series, k_max)
            if f is not None:
                k[f"{what}-{'+'.join(series)}-{dim}d" + (f"-k{k_max:g}" if k_max < 1 else "")] = f
    kdt = {f"{d}d": f for d in (2, 3) if (f := kdt_fit(rows, d)) is not None}
    data["fits"] = {"laws": laws, "k": k, "time_step_at_k": kdt}
    save(path, data)
    if laws:
        figure(data["fits"], figure_path)
    return data["fits"]


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--series", choices=SERIES)
    p.add_argument("--analyse", action="store_true")
    p.add_argument("--seed", type=int, default=3)
    p.add_argument("--out", default=OUT)
    p.add_argument("--figure", default=FIGURE)
    args = p.parse_args(argv)
    if args.series is None and not args.analyse:
        p.error("give --series or --analyse")
    if args.series:
        run_series(args.series, args.out, args.seed)
    if args.analyse:
        fits = analyse(args.out, args.figure)
        for name, f in fits["laws"].items():
            print(f"{name}: a = {f['a'][0]:.4f} +- {f['a'][1]:.4f} (predicted {f['predicted_a']:.4f})")
        for name, f in fits["time_step_at_k"].items():
            print(f"eta-dt-{name} at k -> 0: a = {f['a'][0]:.4f} +- {f['a'][1]:.4f} (at k: {f['a_at_k']})")
        for name, f in fits["k"].items():
            v, e = f["value"]
            q = (
                ""
                if f["value_quartic"] is None
                else f"; with x^4: {f['value_quartic'][0]:.4f} +- {f['value_quartic'][1]:.4f}"
            )
            chi2 = f"chi2 {f['chi2']:.1f}/{f['dof']}"
            print(f"{name}: {v:.4f} +- {e:.4f} (CE {f['exact']}, {f['deviation_sigma']:+.1f} sigma, {chi2}){q}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
