"""The longitudinal modes of the homogeneous cooling state in the box (docs/box_cooling.md, "Longitudinal modes"): a
heat wave (uniform pressure) or a longitudinal wave imposed on a slab in the steady representation, its fitted rate
against the linearised Navier-Stokes equations (``instability.longitudinal_matrix``) with the tool's own
coefficients: eta* by the shear response (docs/shear.md, "Routes to eta*"), kappa* and mu* by the N-particle
Green-Kubo integrals (benchmarks/results/heat_2d.csv, docs/validation.md) and by the modified Sonine approximation
(``theory``), zeta0 and T_st of the homogeneous engine (stored with the transverse study,
benchmarks/results/box_hcs_modes.json).

    python benchmarks/box_hcs_longitudinal.py --alpha 0.8 --boxes "16;8;5" --kind heat
    python benchmarks/box_hcs_longitudinal.py --table      # the table of docs/box_cooling.md from the json

Per box of ``--boxes`` "L;L": a slab L x ``--width`` of ``--density`` particles per l^2, ``--replicas`` walkers,
omega0 = zeta0_Sonine / 2, started from the Maxwellian at the homogeneous T_st with one wave (harmonic 1, amplitude
``--amplitude``). The wave is fitted by ``waves.decay`` from ``--t-min`` to where it falls to ``--floor`` of its
start, or, growing, until it has grown by ``--growth`` (the linear regime). The same fit (the same window and
weights) is applied to the Navier-Stokes signal a(t) / a(0) of the same start (``instability.longitudinal_signal``:
the HCS couples the modes, so a uniform-pressure start is not the heat mode alone), which gives the "predicted
fitted rate" the measurement is compared with; the eigenvalues are listed beside it. Each row appended to
``--out`` (default benchmarks/results/box_hcs_longitudinal.json, rewritten whole after each box, strict JSON).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import platform
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

# isort: off
import jaxdsmc as jd

jd.configure()
import jax  # noqa: E402
import numpy as np  # noqa: E402

from box_hcs_modes import eta_routes  # noqa: E402
from jaxdsmc import _io, geometry, instability, modes, theory, waves  # noqa: E402

# isort: on

HERE = os.path.dirname(os.path.abspath(__file__))
HEAT_GK = os.path.join(HERE, "results", "heat_2d.csv")
HCS = os.path.join(HERE, "results", "box_hcs_modes.json")
OUT = "benchmarks/results/box_hcs_longitudinal.json"
#: hard disks, Chapman-Enskog beyond the first Sonine approximation (docs/box.md, "Modes"; docs/validation.md)
ETA_CE, KAPPA_CE = {2: 1.021971}, {2: 1.029724}


def coefficients(dim: int, alpha: float) -> dict:
    """(kappa*, mu*) with errors: "green_kubo" (the fitted N-particle Green-Kubo values of heat_2d.csv, N = 1000)
    and "modified_sonine"; eta* by the shear response (routes table); all at (dim, alpha)."""
    out = {}
    if dim == 2:
        with open(HEAT_GK) as f:
            for row in csv.DictReader(f):
                if abs(float(row["alpha"]) - alpha) < 1e-9:
                    out["green_kubo"] = {
                        "kappa_star": [float(row["kappa_star_fit"]), float(row["kappa_star_fit_err"])],
                        "mu_star": [float(row["mu_star_fit"]), float(row["mu_star_fit_err"])],
                    }
    if alpha == 1.0:
        # the elastic gas: Chapman-Enskog beyond the first Sonine approximation (docs/box.md, "Modes")
        out["chapman_enskog"] = {"kappa_star": [KAPPA_CE[dim], 0.0], "mu_star": [0.0, 0.0]}
    out["modified_sonine"] = {
        "kappa_star": [float(theory.kappa_star(alpha, dim, "modified")), 0.0],
        "mu_star": [float(theory.mu_star(alpha, dim, "modified")), 0.0],
    }
    routes = eta_routes(dim, alpha)
    eta = routes["response"] if routes else [float(theory.eta_star(alpha, dim)), 0.0]
    if alpha == 1.0:
        eta = [ETA_CE[dim], 0.0]
    return {"eta_star": eta, "heat": out}


def homogeneous(dim: int, alpha: float) -> dict:
    """omega0, T_st and zeta0 of the homogeneous engine stored with the transverse study at (dim, alpha); the
    elastic gas (alpha = 1) at T = 1/2 with omega0 = 0."""
    if alpha == 1.0:
        return {"omega0": 0.0, "temperature": [0.5, 0.0], "zeta0": [0.0, 0.0]}
    with open(HCS) as f:
        for row in json.load(f)["rows"]:
            s = row["settings"]
            if s["dim"] == dim and abs(s["alpha"] - alpha) < 1e-9:
                return row["homogeneous"]
    raise SystemExit(f"no homogeneous state for d = {dim}, alpha = {alpha} in {HCS}: run box_hcs_modes.py there first")


def fitted(kind: str, times: np.ndarray, signal: np.ndarray, window: np.ndarray, k: float, t_w: float) -> list:
    """The rate (and omega) ``waves.decay`` fits to a curve: a weighted line through ln a (weights a^2), or the damped
    cosine of a longitudinal wave."""
    x, y = times[window], signal[window]
    if kind == "longitudinal":
        omega, gamma = modes._oscillation(x - x[0], y / y[0], 3 * k * math.sqrt(2 * t_w), 2 * k)  # noqa: SLF001
        return [gamma, omega]
    if np.any(y <= 0):
        return [math.nan]
    return [-float(np.polyfit(x, np.log(y), 1, w=y)[0])]


def predictions(kind, k, omega0, t_w, coef, times, window, dim) -> dict:
    """Per set of heat coefficients: the eigenvalues, the fitted rate of the Navier-Stokes signal over the window,
    and its error from those of eta*, kappa*, mu* (independent, finite differences)."""
    eta = coef["eta_star"]
    out = {}
    for name, c in coef["heat"].items():
        args = [eta[0], c["kappa_star"][0], c["mu_star"][0]]
        errs = [eta[1], c["kappa_star"][1], c["mu_star"][1]]

        def rate(a, times=times):
            s = instability.longitudinal_signal(times, kind, k, omega0, t_w, *a, dim=dim)
            return fitted(kind, times, s, window, k, t_w)

        base = rate(args)
        var = np.zeros(len(base))
        for i, err in enumerate(errs):
            if err > 0:
                shifted = list(args)
                shifted[i] += err
                var += (np.asarray(rate(shifted)) - np.asarray(base)) ** 2
        m = instability.longitudinal_modes(k, omega0, t_w, *args, dim=dim)
        out[name] = {
            "fitted": base,
            "fitted_err": np.sqrt(var).tolist(),
            "heat_eigenvalue": m.heat,
            "sound": list(m.sound) if m.sound else None,
            "real": list(m.real),
            "kappa_minus_mu": [c["kappa_star"][0] - c["mu_star"][0], math.hypot(c["kappa_star"][1], c["mu_star"][1])],
        }
    return out


def transverse_amplitude(run, temperature: float) -> tuple[np.ndarray, np.ndarray]:
    """The rms over the walkers of the transverse-momentum mode u_y at the wave's k (harmonic 1 along x),
    |2 / N sum u_y exp(-i k x)| / sqrt(T), at the traced times: thermal noise (about 2 / sqrt(N)) at the start."""
    _, carry = waves._trace(run)  # noqa: SLF001
    re, im = (np.asarray(x)[..., 0, 0, 2] for x in (carry.re, carry.im))  # (devices, replicas, samples)
    times = np.asarray(carry.times).reshape(-1, re.shape[-1])[0]
    amp = np.hypot(re, im).reshape(-1, re.shape[-1]) * 2 / (run.scene.particles * math.sqrt(temperature))
    ok = np.isfinite(times)
    return times[ok], np.sqrt(np.mean(amp**2, axis=0))[ok]


def measure(args, length: float, hom: dict, coef: dict) -> dict:
    d = args.dim
    omega0, t_st = hom["omega0"], hom["temperature"][0]
    wave = jd.Wave(args.kind, args.amplitude, axis=0, harmonic=1)
    sides = (length,) + (args.width,) * (d - 1)
    particles = round(args.density * math.prod(sides))
    scene = jd.Scene(
        dim=d,
        particles=particles,
        replicas=args.replicas,
        streaming=True,
        box=jd.Box(sides=sides, temperature=t_st, waves=(wave,)),
        observables=(jd.ModeTrace(samples=args.samples),),
    )
    params = jd.Params(alpha=args.alpha, omega0=omega0)
    k = 2 * math.pi / length
    # the run's length from the Navier-Stokes signal with the Green-Kubo (else Sonine) coefficients: a growing heat
    # wave to where it has grown by --growth (then t_max ends its fit), a decaying one to its floor
    c0 = next(iter(coef["heat"].values()))
    ns = (coef["eta_star"][0], c0["kappa_star"][0], c0["mu_star"][0])
    grid = np.linspace(0.0, args.time, 2001)
    signal = instability.longitudinal_signal(grid, args.kind, k, omega0, t_st, *ns, dim=d)
    t_max = None
    if args.kind == "heat":
        grown, fallen = np.flatnonzero(signal >= args.growth), np.flatnonzero(np.abs(signal) <= args.floor)
        if grown.size and (not fallen.size or grown[0] < fallen[0]):
            t_max = max(float(grid[grown[0]]), args.t_min + 1.0)
            t_end = min(args.time, t_max + 0.5)
        else:
            t_end = min(args.time, 1.3 * float(grid[fallen[0]]) + 0.5) if fallen.size else args.time
    else:
        m = instability.longitudinal_modes(k, omega0, t_st, *ns, dim=d)
        lead = m.sound[0] if m.sound else max(m.real)
        t_end = min(args.time, args.t_min + 1.3 * math.log(1 / args.floor) / max(abs(lead), 0.02))
    start = time.perf_counter()
    run = jd.simulate(scene, params, time=t_end, seed=args.seed, temperature=t_st, progress=False)
    wall = time.perf_counter() - start
    shear_t, shear = transverse_amplitude(run, t_st)
    # the transverse (shear) mode at the same k grows from the thermal noise where L > L_perp: the fit ends where
    # its rms amplitude reaches --shear-max sqrt(T) (its flow then disturbs the longitudinal fields)
    over = np.flatnonzero(shear > args.shear_max)
    if over.size:
        t_max = min(t_max if t_max is not None else math.inf, float(shear_t[over[0]]))
    dec = waves.decay(run, wave, t_min=args.t_min, floor=args.floor, t_max=t_max)
    window = (dec.times >= dec.t_min) & (dec.times <= dec.t_max)
    pred = predictions(args.kind, k, omega0, dec.temperature, coef, dec.times, window, d)
    keep = slice(0, None, max(1, len(dec.times) // 200))
    return {
        "settings": {**vars(args), "length": length, "particles": particles},
        "time": t_end,
        "sides": list(sides),
        "cells": list(scene.box.cells),
        "omega0": omega0,
        "homogeneous": hom,
        "coefficients": coef,
        "k": k,
        "k_lambda": k * geometry.mean_free_path(d),
        "rate": list(dec.rate),
        "omega": list(dec.omega) if dec.omega else None,
        "window": [dec.t_min, dec.t_max],
        "temperature": dec.temperature,
        "predicted": pred,
        "times": dec.times[keep].tolist(),
        "amplitude": dec.amplitude[keep].tolist(),
        "shear_times": shear_t[:: max(1, len(shear_t) // 200)].tolist(),
        "shear_amplitude": shear[:: max(1, len(shear_t) // 200)].tolist(),
        "shear_max": args.shear_max,
        "wall_s": wall,
    }


def load(path: str) -> list:
    if not os.path.exists(path):
        return []
    with open(path) as f:
        return json.load(f)["rows"]


def table(rows: list) -> str:
    """The markdown table of docs/box_cooling.md: growth rates lambda = -rate (positive: the wave grows)."""
    lines = [
        "| kind | alpha | L | k lambda | window | T_w | lambda measured | NS fitted, GK | NS fitted, mod. Sonine "
        "| (meas - GK) / err | NS heat eigenvalue, GK | NS sound (Re, Im), GK |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in sorted(rows, key=lambda r: (r["settings"]["kind"], -r["settings"]["alpha"], -r["settings"]["length"])):
        s, p = r["settings"], r["predicted"]
        lam, err = -r["rate"][0], r["rate"][1]
        gk, ms = p.get("green_kubo"), p["modified_sonine"]

        def cell(q):
            if q is None:
                return "-"
            return (
                f"{-q['fitted'][0]:+.4f}({q['fitted_err'][0]:.4f})"
                if q["fitted_err"][0] > 0
                else f"{-q['fitted'][0]:+.4f}"
            )

        ref = gk or ms
        comb = math.hypot(err, ref["fitted_err"][0])
        heat = "-" if ref["heat_eigenvalue"] is None else f"{ref['heat_eigenvalue']:+.4f}"
        sound = "-" if ref["sound"] is None else f"{ref['sound'][0]:+.4f}, {ref['sound'][1]:.4f}"
        meas = f"{lam:+.4f}({err:.4f})"
        if r["omega"]:
            meas += f", omega {r['omega'][0]:.4f}({r['omega'][1]:.4f}) [NS {ref['fitted'][1]:.4f}]"
        lines.append(
            f"| {s['kind']} | {s['alpha']} | {s['length']} | {r['k_lambda']:.3f} | {r['window'][0]:.1f}-"
            f"{r['window'][1]:.1f} | {r['temperature']:.4f} | {meas} | {cell(gk)} | {cell(ms)} "
            f"| {(lam + ref['fitted'][0]) / comb:+.1f} | {heat} | {sound} |"
        )
    return "\n".join(lines)


def implied_difference(r: dict) -> tuple[float, float] | None:
    """kappa* - mu* that a heat wave's measured rate implies: kappa* of the Green-Kubo set shifted by delta (mu*,
    eta* kept) until the Navier-Stokes signal's fitted rate over the stored window equals the measured one, with the
    error from the measured rate's (the rate's slope in delta by a difference); None where the set is absent."""
    c = r["coefficients"]["heat"].get("green_kubo")
    if r["settings"]["kind"] != "heat" or c is None:
        return None
    times = np.asarray(r["times"])
    window = (times >= r["window"][0]) & (times <= r["window"][1])
    eta, kappa, mu = r["coefficients"]["eta_star"][0], c["kappa_star"][0], c["mu_star"][0]

    def rate(delta):
        sig = instability.longitudinal_signal(times, "heat", r["k"], r["omega0"], r["temperature"], eta,
                                              kappa + delta, mu)  # fmt: skip
        return fitted("heat", times, sig, window, r["k"], r["temperature"])[0]

    r0, r1 = rate(0.0), rate(0.05)
    slope = (r1 - r0) / 0.05
    delta = (r["rate"][0] - r0) / slope
    delta = delta + (r["rate"][0] - rate(delta)) / slope  # one Newton step on the (nearly linear) map
    return kappa - mu + delta, r["rate"][1] / abs(slope)


def differences(rows: list) -> str:
    """kappa* - mu* implied by each heat wave of the HCS, and their weighted mean per alpha for k lambda <= 0.3."""
    lines = ["| alpha | L | k lambda | kappa* - mu* implied | GK | mod. Sonine |", "|---|---|---|---|---|---|"]
    for alpha in sorted({r["settings"]["alpha"] for r in rows if r["settings"]["alpha"] < 1}, reverse=True):
        sel = [r for r in rows if r["settings"]["alpha"] == alpha and r["settings"]["kind"] == "heat"]
        vals = []
        for r in sorted(sel, key=lambda r: -r["settings"]["length"]):
            got = implied_difference(r)
            gk, ms = (r["predicted"][n]["kappa_minus_mu"] for n in ("green_kubo", "modified_sonine"))
            lines.append(f"| {alpha} | {r['settings']['length']} | {r['k_lambda']:.3f} | {got[0]:.3f}({got[1]:.3f}) "
                         f"| {gk[0]:.3f}({gk[1]:.3f}) | {ms[0]:.3f} |")  # fmt: skip
            if r["k_lambda"] <= 0.3:
                vals.append(got)
        if vals:
            w = np.array([1 / e**2 for _, e in vals])
            mean = float(np.sum(w * [v for v, _ in vals]) / w.sum())
            chi2 = float(np.sum(w * (np.array([v for v, _ in vals]) - mean) ** 2))
            lines.append(f"| {alpha} | mean, k lambda <= 0.3 | | {mean:.3f}({1 / math.sqrt(w.sum()):.3f}), "
                         f"chi2 {chi2:.1f} / {len(vals) - 1} | | |")  # fmt: skip
    return "\n".join(lines)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--dim", type=int, choices=(2,), default=2)
    p.add_argument("--alpha", type=float, default=0.8)
    p.add_argument("--kind", choices=("heat", "longitudinal"), default="heat")
    p.add_argument("--boxes", default="8", help='slab lengths, "L;L"')
    p.add_argument("--width", type=float, default=1.0)
    p.add_argument("--density", type=float, default=1300.0, help="particles per l^d")
    p.add_argument("--replicas", type=int, default=16)
    p.add_argument("--amplitude", type=float, default=0.1)
    p.add_argument("--time", type=float, default=20.0, help="the longest run")
    p.add_argument("--growth", type=float, default=2.5, help="a growing wave is fitted until a(t) / a(0) = this")
    p.add_argument("--samples", type=int, default=600)
    p.add_argument("--t-min", type=float, default=1.0)
    p.add_argument("--floor", type=float, default=0.25)
    p.add_argument("--seed", type=int, default=5)
    p.add_argument("--shear-max", type=float, default=0.1, help="the fit ends where the shear mode reaches this")
    p.add_argument("--out", default=OUT)
    p.add_argument("--table", action="store_true", help="print the markdown table of docs/box_cooling.md")
    args = p.parse_args(argv)
    rows = load(args.out)
    if args.table:
        print(table(rows))
        print()
        print(differences(rows))
        return 0
    hom = homogeneous(args.dim, args.alpha)
    coef = coefficients(args.dim, args.alpha)
    machine = f"{platform.machine()}, {os.cpu_count()} cores, jax {jax.__version__}"
    for part in args.boxes.split(";"):
        row = measure(args, float(part), hom, coef)
        brief = {k: row[k] for k in ("k_lambda", "rate", "omega", "window", "wall_s")}
        brief["predicted"] = {n: (q["fitted"], q["heat_eigenvalue"], q["sound"]) for n, q in row["predicted"].items()}
        print(json.dumps({"length": float(part), **brief}), flush=True)
        rows = rows + [row]
        _io.write_json(args.out, {"machine": machine, "rows": rows})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
