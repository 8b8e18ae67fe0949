"""The sound and heat modes of the box from the three-mode fit of an imposed longitudinal or heat wave
(``waves.fit_longitudinal``): all three traced fields (density, longitudinal flow, temperature) fitted at once by the
exact solution of the linearised Navier-Stokes equations (``instability.longitudinal_matrix``), so the heat mode
that a velocity wave excites is part of the model. Cited by docs/box.md ("Elastic hydrodynamics": the sound
damping Gamma of the elastic gas) and docs/box_cooling.md ("Longitudinal modes": the sound pair and the heat
eigenvalue of the HCS at alpha = 0.8).

    # the elastic gas (alpha = 1): Gamma against [2 (d - 1) / d nu + (gamma - 1) D_T] / 2 with Chapman-Enskog
    python benchmarks/validation/box_longitudinal_fit.py --alpha 1 --length 16 --particles 32000 --replicas 32 \
        --amplitude 0.2 --time 24
    python benchmarks/validation/box_longitudinal_fit.py --alpha 1 --dim 3 --length 10.2 --width 0.675 \
        --particles 25000 --replicas 32 --cells 226,3,3 --amplitude 0.2 --time 20 --t-min 0.5
    # the HCS in the steady representation: eigenvalues against the tool's eta*, kappa*, mu*
    python benchmarks/validation/box_longitudinal_fit.py --alpha 0.8 --length 8 --time 14 --amplitude 0.2 \
        --replicas 32
    python benchmarks/validation/box_longitudinal_fit.py --table     # the tables of the docs from the json

Run time, on the shared 2-core AMD EPYC at a load of 15-17: 20-340 s a run (d = 2 elastic, 32000 disks x 32
walkers: 205 s; d = 3, 25000 spheres x 32: 334 s; the HCS slabs of 1300 disks per l^2 x 32: 76-200 s), plus
compilation. Each run's row is appended to ``--out`` (default benchmarks/results/box_longitudinal_fit.json,
rewritten whole, strict JSON) and its trace (the walkers' fields) to the npz beside it (``_traces.npz``; git
ignores npz files, so the traces stay on the machine that ran them); ``--refit`` redoes the fits from the traces
(a minute), ``--table`` prints the tables of the docs from the JSON alone.
"""

from __future__ import annotations

import argparse
import io
import json
import math
import os
import platform
import sys
import time
from dataclasses import replace

HERE = os.path.dirname(os.path.abspath(__file__))
BENCH = os.path.dirname(HERE)
sys.path.insert(0, os.path.dirname(BENCH))
sys.path.insert(0, BENCH)  # box_hcs_longitudinal (the HCS state and the tool's coefficients), wherever it lies
sys.path.insert(0, HERE)

# isort: off
import jaxdsmc as jd

jd.configure()
import jax
import numpy as np

from jaxdsmc import _io, geometry, instability, waves

# isort: on

OUT = os.path.join(BENCH, "results", "box_longitudinal_fit.json")
#: The start of the "late" fit, in l / v0: past the kinetic transient of theta (some 8 mean free times)
LATE = 3.0
#: Chapman-Enskog values (docs/box.md, "Modes").
EXACT = {2: {"eta_star": 1.021971, "kappa_star": 1.029724}, 3: {"eta_star": 1.016034, "kappa_star": 1.025218}}


def _hcs():
    import box_hcs_longitudinal  # noqa: PLC0415

    return box_hcs_longitudinal


def fit_row(fit: waves.LongitudinalFit) -> dict:
    """A fit's numbers (strict JSON: None for what is not defined)."""
    return {
        "free": list(fit.free),
        "use": list(fit.use),
        "noise": list(fit.noise),
        "sound_speed": list(fit.sound_speed),
        "eta_star": list(fit.eta_star),
        "kappa_star": list(fit.kappa_star),
        "mu_star": list(fit.mu_star),
        "sound_damping": list(fit.sound_damping),
        "heat_diffusivity": list(fit.heat_diffusivity),
        "heat": None if fit.heat is None else list(fit.heat),
        "sound": None if fit.sound is None else [list(x) for x in fit.sound],
        "start": [list(x) for x in fit.start],
        "chi2": fit.chi2,
        "points": fit.points,
        "chi2_null": fit.chi2_null,
        "p_value": fit.p_value,
        "window": [fit.t_min, fit.t_max],
    }


def prediction(k, omega0, t_w, coef: waves.LongitudinalCoefficients, errors: tuple, dim: int) -> dict:
    """Gamma and the eigenvalues of the linearised equations with ``coef`` at T_w, their errors from ``errors``
    (of eta*, kappa*, mu*; independent, by differences)."""

    def numbers(c):
        m = instability.longitudinal_modes(k, omega0, t_w, c.eta_star, c.kappa_star, c.mu_star, dim)
        sound = m.sound if m.sound else (math.nan, math.nan)
        heat = m.heat if m.heat is not None else math.nan
        return np.array([waves.sound_damping(c, t_w, dim), heat, *sound])

    base = numbers(coef)
    var = np.zeros_like(base)
    for name, err in zip(("eta_star", "kappa_star", "mu_star"), errors, strict=True):
        if err > 0:
            shifted = waves.LongitudinalCoefficients(**{**coef.__dict__, name: getattr(coef, name) + err})
            var += (numbers(shifted) - base) ** 2
    err = np.sqrt(var)

    def pair(i):
        return None if not math.isfinite(base[i]) else [float(base[i]), float(err[i])]

    return {
        "eta_star": coef.eta_star,
        "kappa_star": coef.kappa_star,
        "mu_star": coef.mu_star,
        "sound_damping": pair(0),
        "heat": pair(1),
        "sound": None if pair(2) is None else [pair(2), pair(3)],
    }


def measure(args) -> dict:
    d = args.dim
    sides = (args.length,) + (args.width,) * (d - 1)
    wave = jd.Wave(args.kind, args.amplitude, axis=0, harmonic=1)
    elastic = args.alpha == 1.0
    if elastic:
        omega0, t0 = 0.0, 0.5
    else:
        hom = _hcs().homogeneous(d, args.alpha)
        omega0, t0 = hom["omega0"], hom["temperature"][0]
    particles = args.particles or round(args.density * math.prod(sides))
    cells = None if args.cells is None else tuple(int(c) for c in args.cells.split(","))
    scene = jd.Scene(
        dim=d,
        particles=particles,
        replicas=args.replicas,
        streaming=not elastic,
        box=jd.Box(sides=sides, cells=cells, temperature=t0, waves=(wave,)),
        observables=(jd.ModeTrace(samples=args.samples),),
    )
    start = time.perf_counter()
    run = jd.simulate(
        scene, jd.Params(alpha=args.alpha, omega0=omega0), time=args.time, seed=args.seed, temperature=t0,
        progress=False,
    )  # fmt: skip
    wall = time.perf_counter() - start
    t_max = args.t_max
    shear_cut = None
    if not elastic:
        # the transverse mode at the same k grows from the noise where L > L_perp: the fit ends where it reaches
        # --shear-max sqrt(T) (box_hcs_longitudinal.py, docs/box_cooling.md)
        shear_t, shear = _hcs().transverse_amplitude(run, t0)
        over = np.flatnonzero(shear > args.shear_max)
        if over.size:
            shear_cut = float(shear_t[over[0]])
            t_max = shear_cut if t_max is None else min(t_max, shear_cut)
    trace = waves.longitudinal_trace(run, 0, 1, t_min=args.t_min, t_max=t_max, omega0=omega0)
    key = f"d{d}-alpha{args.alpha}-L{args.length}-{args.kind}-A{args.amplitude}-N{particles}x{args.replicas}"
    key += f"-seed{args.seed}"
    disc = scene.box.discretisation(d)
    row = {
        "settings": {**vars(args), "particles": particles},
        "sides": list(sides),
        "cells": list(scene.box.cells),
        "k": trace.k,
        "k_lambda": trace.k * geometry.mean_free_path(d),
        "cell_over_lambda": list(disc.cell_over_lambda),
        "dt_over_tau": disc.dt_over_tau,
        "predicted_eta_error": disc.viscosity_error,
        "predicted_kappa_error": disc.conductivity_error,
        "omega0": omega0,
        "shear_cut": shear_cut,
        "trace": {"key": key, "temperature": trace.temperature, "start": trace.start.tolist()},
        "wall_s": wall,
    }
    arrays = {f"{key}/{name}": getattr(trace, name) for name in ARRAYS}
    return analyse(row, arrays), arrays


#: The trace's arrays, stored in the npz beside the JSON (``traces_path``) under "key/name".
ARRAYS = ("times", "clock", "fields", "window", "temperatures")


def traces_path(out: str) -> str:
    return os.path.splitext(out)[0] + "_traces.npz"


def load_traces(out: str) -> dict:
    path = traces_path(out)
    if not os.path.exists(path):
        return {}
    with np.load(path) as f:
        return {name: f[name] for name in f.files}


def save_traces(out: str, arrays: dict) -> None:
    """The npz written whole, atomically (``_io.write_atomic``)."""
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **arrays)
    _io.write_atomic(traces_path(out), buffer.getvalue())


def stored_trace(row: dict, arrays: dict) -> waves.LongitudinalTrace:
    t = row["trace"]
    a = {name: np.asarray(arrays[f"{t['key']}/{name}"]) for name in ARRAYS}
    return waves.LongitudinalTrace(
        row["k"], a["times"], a["clock"], a["fields"], a["window"].astype(bool), t["temperature"], a["temperatures"],
        np.asarray(t["start"]), row["omega0"], row["settings"]["dim"],
    )  # fmt: skip


def analyse(row: dict, arrays: dict) -> dict:
    """The fits of a row's stored trace and the predictions they are compared with (added to the row)."""
    args = argparse.Namespace(**row["settings"])
    d, trace = args.dim, stored_trace(row, arrays)
    t_w, k, omega0 = trace.temperature, trace.k, trace.omega0
    c_s = math.sqrt((d + 2) / d * t_w)
    # the predictions' coefficients: elastic, Chapman-Enskog raised by the measured discretisation laws at this box's
    # cells and step (geometry.error_law, as the box reports them); the HCS, the tool's sets
    sets = {}
    if args.alpha == 1.0:
        # the law's dx is the cell side along the gradient: along the wave's axis (the box reports the largest side)
        law = geometry.error_law(d)
        eta = EXACT[d]["eta_star"] * (1 + law.viscosity(row["cell_over_lambda"][0], row["dt_over_tau"]))
        kappa = EXACT[d]["kappa_star"] * (1 + law.conductivity(row["cell_over_lambda"][0], row["dt_over_tau"]))
        sets["chapman_enskog"] = (waves.LongitudinalCoefficients(c_s, eta, kappa, 0.0), (0.0, 0.0, 0.0))
        sets["chapman_enskog_continuum"] = (
            waves.LongitudinalCoefficients(c_s, EXACT[d]["eta_star"], EXACT[d]["kappa_star"], 0.0),
            (0.0, 0.0, 0.0),
        )
    else:
        coef = _hcs().coefficients(d, args.alpha)
        eta = coef["eta_star"]
        for name, c in coef["heat"].items():
            sets[name] = (
                waves.LongitudinalCoefficients(c_s, eta[0], c["kappa_star"][0], c["mu_star"][0]),
                (eta[1], c["kappa_star"][1], c["mu_star"][1]),
            )
        if args.kappa_force is not None:
            # the heat force route's kappa'* = kappa* - mu* / 2 (docs/heat_response.md) with the Green-Kubo mu*
            mu = coef["heat"]["green_kubo"]["mu_star"]
            sets["force_route"] = (
                waves.LongitudinalCoefficients(c_s, eta[0], args.kappa_force[0] + mu[0] / 2, mu[0]),
                (eta[1], math.hypot(args.kappa_force[1], mu[1] / 2), mu[1]),
            )
    guess, _ = next(iter(sets.values()))
    free = tuple(args.free.split(","))
    fits = {}
    # the start fitted (the kinetic transient shifts the modes' amplitudes) or known; the conserved fields rho
    # and y alone (theta is normalised by the changing background temperature, exact at linear order only)
    # and y alone (theta is normalised by the changing background temperature, exact at linear order only), and
    # all three from t = LATE on (past theta's kinetic transient in the HCS)
    for label, fit_start, use, t_from in (
        ("start_fitted", True, waves.TRACE_FIELDS, 0.0),
        ("start_known", False, waves.TRACE_FIELDS, 0.0),
        ("rho_y", True, ("rho", "y"), 0.0),
        ("late", True, waves.TRACE_FIELDS, LATE),
    ):
        part = replace(trace, window=trace.window & (trace.times >= t_from))
        fit = waves.fit_longitudinal(part, guess, free=free, fit_start=fit_start, use=use, seed=args.seed)
        fits[label] = fit_row(fit)
    return {
        **row,
        "temperature": t_w,
        "sound_speed_exact": c_s,
        "fits": fits,
        "predicted": {name: prediction(k, omega0, t_w, c, e, d) for name, (c, e) in sets.items()},
    }


def load(path: str) -> list:
    if not os.path.exists(path):
        return []
    with open(path) as f:
        return json.load(f)["rows"]


def _pm(x, digits=4) -> str:
    return "-" if x is None else f"{x[0]:.{digits}f}({x[1]:.{digits}f})"


def table(rows: list) -> str:
    """The markdown tables of the docs: per run and fit, Gamma (or the eigenvalues) against the predictions."""
    lines = [
        "| d | alpha | L | k lambda | start | window | T_w | c_s (exact) | Gamma | predicted Gamma | (G - pred) / err "
        "| heat eigenvalue (pred) | sound Re, Im (pred) | chi2 / null mean (points), p |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        s = r["settings"]
        name = "chapman_enskog" if s["alpha"] == 1.0 else "green_kubo"
        p = r["predicted"][name]
        for label, f in r["fits"].items():
            g, pg = f["sound_damping"], p["sound_damping"]
            pull = (g[0] - pg[0]) / math.hypot(g[1], pg[1])
            sound = "-" if f["sound"] is None else f"{_pm(f['sound'][0])}, {_pm(f['sound'][1])}"
            psound = "-" if p["sound"] is None else f"{p['sound'][0][0]:.4f}, {p['sound'][1][0]:.4f}"
            pheat = "-" if p["heat"] is None else f"{p['heat'][0]:+.4f}"
            heat = f"{_pm(f['heat'])} ({pheat})"
            lines.append(
                f"| {s['dim']} | {s['alpha']} | {s['length']} | {r['k_lambda']:.3f} | {label} "
                f"| {f['window'][0]:.1f}-{f['window'][1]:.1f} | {r['temperature']:.4f} "
                f"| {_pm(f['sound_speed'])} ({r['sound_speed_exact']:.4f}) | {_pm(g)} | {_pm(pg)} | {pull:+.1f} "
                f"| {heat} | {sound} ({psound}) | {f['chi2']:.0f} / {f['chi2_null']:.0f} ({f['points']}), "
                f"{f['p_value']:.3f} |"
            )
    return "\n".join(lines)


def amplitude_fits(rows: list, fit: str = "rho_y") -> str:
    """Gamma / Gamma_CE of the elastic runs of one slab at several amplitudes A, fitted by R0 (1 + b A^2)
    (``waves.fit_quadratic``, the runs independent): the amplitude's own (nonlinear) effect removed."""
    lines = ["| d | L | k lambda | A: Gamma / Gamma_CE | A -> 0 | b | chi2 (dof) |", "|---|---|---|---|---|---|---|"]
    groups = {}
    for r in rows:
        s = r["settings"]
        if s["alpha"] == 1.0:
            groups.setdefault((s["dim"], s["length"]), []).append(r)
    for (d, length), group in sorted(groups.items()):
        amps, ratios, errs = [], [], []
        for r in sorted(group, key=lambda r: r["settings"]["amplitude"]):
            g, pred = r["fits"][fit]["sound_damping"], r["predicted"]["chapman_enskog"]["sound_damping"][0]
            amps.append(r["settings"]["amplitude"])
            ratios.append(g[0] / pred)
            errs.append(g[1] / pred)
        points = ", ".join(f"{a}: {v:.4f}({e:.4f})" for a, v, e in zip(amps, ratios, errs, strict=True))
        if len(set(amps)) < 2:
            lines.append(f"| {d} | {length} | {group[0]['k_lambda']:.3f} | {points} | - | - | - |")
            continue
        q = waves.fit_quadratic(amps, ratios, errors=errs)
        lines.append(
            f"| {d} | {length} | {group[0]['k_lambda']:.3f} | {points} | {_pm(q.value)} | {_pm(q.coefficient, 2)} "
            f"| {q.chi2:.2f} ({q.dof}) |"
        )
    return "\n".join(lines)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--dim", type=int, choices=(2, 3), default=2)
    p.add_argument("--alpha", type=float, default=1.0)
    p.add_argument("--kind", choices=("longitudinal", "heat"), default="longitudinal")
    p.add_argument("--length", type=float, default=16.0)
    p.add_argument("--width", type=float, default=1.0)
    p.add_argument("--particles", type=int, default=None, help="default --density times the volume")
    p.add_argument("--density", type=float, default=1300.0, help="particles per l^d (HCS)")
    p.add_argument("--replicas", type=int, default=16)
    p.add_argument("--cells", default=None, help="cells per axis, comma-separated (default: the box's)")
    p.add_argument("--amplitude", type=float, default=0.4)
    p.add_argument("--time", type=float, default=24.0)
    p.add_argument("--samples", type=int, default=400)
    p.add_argument("--t-min", type=float, default=1.0)
    p.add_argument("--t-max", type=float, default=None)
    p.add_argument("--free", default="sound_speed,eta_star,kappa_star", help="the fitted coefficients")
    p.add_argument("--kappa-force", type=float, nargs=2, default=None, help="kappa'* and its error (force route)")
    p.add_argument("--shear-max", type=float, default=0.1, help="the HCS fit ends where the shear mode reaches this")
    p.add_argument("--seed", type=int, default=3)
    p.add_argument("--out", default=OUT)
    p.add_argument("--table", action="store_true", help="print the tables of the docs from --out")
    p.add_argument("--refit", action="store_true", help="redo the fits of --out from its stored traces")
    args = p.parse_args(argv)
    rows = load(args.out)
    machine = f"{platform.machine()}, {os.cpu_count()} cores, jax {jax.__version__}"
    if args.table:
        print(table(rows))
        print()
        print(amplitude_fits(rows))
        return 0
    arrays = load_traces(args.out)
    if args.refit:
        _io.write_json(args.out, {"machine": machine, "rows": [analyse(r, arrays) for r in rows]})
        return 0
    row, new = measure(args)
    print(json.dumps({k: row[k] for k in ("k_lambda", "temperature", "fits", "predicted", "wall_s")}), flush=True)
    save_traces(args.out, {**arrays, **new})
    _io.write_json(args.out, {"machine": machine, "rows": rows + [row]})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
