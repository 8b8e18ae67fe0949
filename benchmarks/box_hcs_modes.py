"""The transverse mode of the homogeneous cooling state in the box (docs/box_cooling.md): transverse waves imposed
on a slab in the steady representation, their growth or decay rate lambda_perp(k) against the Navier-Stokes
prediction omega0 - nu_st k^2 with the tool's own zeta0 (the homogeneous engine's steady state, run here) and
eta* (docs/shear.md, "Routes to eta*": the shear response and the Green-Kubo integral of J').

    python benchmarks/box_hcs_modes.py --alpha 0.8 --time 15 --boxes "15.3:1;10.2:1;7.6:1;6.8:1;6.1:1;5.5:1,2;4.1:1"
    python benchmarks/box_hcs_modes.py --table       # the tables of docs/box_cooling.md from the json
    python benchmarks/box_hcs_modes.py --plot        # docs/box_modes.png and the L_perp fits (JSON) from the json

(the commands of every stored set are in docs/box_cooling.md). Per box of ``--boxes`` "L:m,m;L:m": a slab L x
``--width`` (d = 2; L x width x width in d = 3) of ``--density`` particles per l^d, ``--replicas`` walkers, in
the steady representation (omega0 = zeta0_Sonine / 2), started from the Maxwellian at the homogeneous T_st with
one transverse wave u_y = A sqrt(T_st) sin(k x) per harmonic m (k = 2 pi m / L). A wave the prediction calls
decaying is fitted from ``--t-min`` to where it falls to ``--floor`` of its start; a growing one from
``--t-min`` until it has grown by ``--growth`` (``waves.decay``'s t_max: before the nonlinear regime). The run
lasts until the slowest wave is due to get there (at most ``--time``). One json row per box is appended to
``--out`` (default benchmarks/results/box_hcs_modes.json, rewritten whole after each box, strict JSON).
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

# isort: off
import jaxdsmc as jd

jd.configure()
import jax  # noqa: E402
import numpy as np  # noqa: E402

from jaxdsmc import _io, experiments, geometry, instability, theory, waves  # noqa: E402

# isort: on

ROUTES = os.path.join(os.path.dirname(os.path.abspath(__file__)), "results", "routes", "routes.csv")
OUT = "benchmarks/results/box_hcs_modes.json"


def eta_routes(dim: int, alpha: float) -> dict:
    """eta* by the shear response and by the Green-Kubo integral of J' (direct), with errors, from the routes
    table (docs/shear.md, "Routes to eta*"); empty where the table has no row."""
    with open(ROUTES) as f:
        for row in csv.DictReader(f):
            if int(row["dim"]) == dim and abs(float(row["alpha"]) - alpha) < 1e-9:
                return {
                    "response": [float(row["eta_star_response"]), float(row["eta_star_response_err"])],
                    "j_prime": [float(row["eta_star_gk_direct"]), float(row["eta_star_gk_direct_err"])],
                }
    return {}


def homogeneous_zeta0(dim: int, alpha: float, seed: int) -> dict:
    """zeta0 = 2 omega0 / v0_st of the homogeneous engine (N = 2000, 8 replicas, t = 150), omega0 the default."""
    scene = jd.Scene(dim=dim, particles=2000, replicas=8)
    res = experiments.steady(scene, alpha, time=150.0, seed=seed, progress=False)
    return {
        "omega0": res.omega0,
        "temperature": [res.temperature, res.temperature_err],
        "zeta0": [res.zeta0, res.zeta0_err],
    }


def boxes(spec: str) -> list[tuple[float, tuple]]:
    """``--boxes`` "L:h,h;L:h" as [(L, (h, h)), (L, (h,))]."""
    out = []
    for part in spec.split(";"):
        length, _, hs = part.partition(":")
        out.append((float(length), tuple(int(h) for h in (hs or "1").split(","))))
    return out


def measure(args, length: float, harmonics: tuple, hom: dict) -> dict:
    """One slab of side ``length`` with a transverse wave per harmonic (module docstring)."""
    d = args.dim
    omega0, t_st = hom["omega0"], hom["temperature"][0]
    wave_list = tuple(jd.Wave("transverse", args.amplitude, axis=0, harmonic=h) for h in harmonics)
    sides = (length,) + (args.width,) * (d - 1)
    particles = round(args.density * math.prod(sides))
    scene = jd.Scene(
        dim=d,
        particles=particles,
        replicas=args.replicas,
        streaming=True,
        box=jd.Box(sides=sides, temperature=t_st, waves=wave_list),
        observables=(jd.ModeTrace(samples=args.samples, harmonics=harmonics),),
    )
    params = jd.Params(alpha=args.alpha, omega0=omega0)
    routes = eta_routes(d, args.alpha)
    eta_ref = routes["response"][0] if routes else float(theory.eta_star(args.alpha, d))
    k_ref = instability.predicted_critical(hom["zeta0"][0], eta_ref, d)[0]
    # the run ends when the slowest wave has had time to grow by the cap (or decay to its floor), at most --time
    rates = [instability.transverse_rate(2 * math.pi * h / length, omega0, eta_ref, t_st, d) for h in harmonics]
    slowest = min(abs(r) for r in rates)
    t_end = min(args.time, args.t_min + 1.2 * math.log(1 / args.floor if max(rates) < 0 else args.growth) / slowest)
    start = time.perf_counter()
    run = jd.simulate(scene, params, time=t_end, seed=args.seed, temperature=t_st, progress=False)
    wall = time.perf_counter() - start
    lam = geometry.mean_free_path(d)
    out_waves = []
    for w, rate in zip(wave_list, rates, strict=True):
        k = 2 * math.pi * w.harmonic / length
        # a wave predicted to grow is fitted until it has grown by --growth (the linear regime); one predicted to
        # decay to its floor
        t_max = args.t_min + math.log(args.growth) / rate if k < k_ref else None
        try:
            dec = waves.decay(run, w, t_min=args.t_min, floor=args.floor, t_max=t_max)
        except jd._validate.BadInput as exc:  # noqa: SLF001
            out_waves.append({"harmonic": w.harmonic, "k": k, "error": str(exc)})
            continue
        pred = {
            name: instability.transverse_rate(k, omega0, value[0], dec.temperature, d) for name, value in routes.items()
        }
        keep = slice(0, None, max(1, len(dec.times) // 100))
        out_waves.append(
            {
                "harmonic": w.harmonic,
                "k": k,
                "k_lambda": k * lam,
                "lambda_perp": [-dec.rate[0], dec.rate[1]],
                "window": [dec.t_min, dec.t_max],
                "temperature": dec.temperature,
                "predicted": pred,
                "times": dec.times[keep].tolist(),
                "amplitude": dec.amplitude[keep].tolist(),
                "temperatures": dec.temperatures[keep].tolist(),
            }
        )
    disc = scene.box.discretisation(d)
    return {
        "settings": {**vars(args), "length": length, "harmonics": list(harmonics), "particles": particles},
        "time": t_end,
        "sides": list(sides),
        "cells": list(scene.box.cells),
        "dt_over_tau": disc.dt_over_tau,
        "cell_over_lambda": list(disc.cell_over_lambda),
        "predicted_eta_error": disc.viscosity_error,
        "omega0": omega0,
        "homogeneous": hom,
        "eta_star": routes,
        "waves": out_waves,
        "wall_s": wall,
    }


def load(path: str) -> list:
    if not os.path.exists(path):
        return []
    with open(path) as f:
        return json.load(f)["rows"]


def points(rows: list, dim: int, alpha: float) -> list:
    """(k, lambda_perp, error, T_w, row) of every fitted wave of the rows at (dim, alpha)."""
    got = []
    for row in rows:
        s = row["settings"]
        if s["dim"] != dim or abs(s["alpha"] - alpha) > 1e-9:
            continue
        for w in row["waves"]:
            if "lambda_perp" in w:
                got.append((w["k"], *w["lambda_perp"], w["temperature"], row))
    return got


def summary(rows: list, k_lambda_max: float) -> list:
    """Per (dim, alpha): the measured k_perp, L_perp (``instability.critical_size`` over the waves with k lambda
    at most ``k_lambda_max``, linear in k^2, the rates moved to the homogeneous T_st) against the prediction with
    each eta* at that T_st."""
    out = []
    for dim, alpha in sorted(
        {(r["settings"]["dim"], r["settings"]["alpha"]) for r in rows}, key=lambda x: (x[0], -x[1])
    ):
        pts = points(rows, dim, alpha)
        lam = geometry.mean_free_path(dim)
        use = [p for p in pts if p[0] * lam <= k_lambda_max]
        row0 = pts[0][4]
        zeta0 = row0["homogeneous"]["zeta0"]
        entry = {"dim": dim, "alpha": alpha, "omega0": row0["omega0"], "zeta0": zeta0, "points": len(use)}
        t_st = row0["homogeneous"]["temperature"][0]
        entry["temperature_window"] = [float(min(p[3] for p in pts)), float(max(p[3] for p in pts))]
        entry["homogeneous_temperature"] = row0["homogeneous"]["temperature"]

        def at_t_st(p, omega0=row0["omega0"], t_st=t_st):
            # the viscous part omega0 - lambda scales as sqrt(T) (hard particles at fixed eta*): each rate moved
            # from its window's T_w (raised by the wave's own heating) to the homogeneous T_st
            f = math.sqrt(t_st / p[3])
            return omega0 - (omega0 - p[1]) * f, p[2] * f

        def fit_of(sel, order=1):
            moved = [at_t_st(p) for p in sel]
            return instability.critical_size([p[0] for p in sel], [m[0] for m in moved], [m[1] for m in moved], order)

        if len(use) >= 3:
            fit = fit_of(use)
            entry["measured"] = fit.as_dict()
            raw = instability.critical_size([p[0] for p in use], [p[1] for p in use], [p[2] for p in use])
            entry["measured_at_window_temperatures"] = raw.as_dict()
            # the fit's intercept against omega0 (the anti-drag, exact), its slope as an eta* at T_st
            unit = math.sqrt(2 * t_st) / (2 * theory.nu0(dim))
            entry["intercept_minus_omega0"] = [fit.coefficients[0] - row0["omega0"], fit.errors[0]]
            entry["eta_star_slope"] = [-fit.coefficients[1] / unit, fit.errors[1] / unit]
            if len(pts) >= 4:
                entry["measured_k4_all"] = fit_of(pts, 2).as_dict()
        # the box's own viscosity: eta* times 1 + the error law's cell and time-step error (docs/box.md)
        entry["predicted_eta_error"] = row0["predicted_eta_error"]
        for name, eta in row0["eta_star"].items():
            for tag, factor in (("", 1.0), ("_box", 1 + row0["predicted_eta_error"])):
                k, k_err = instability.predicted_critical(zeta0[0], eta[0] * factor, dim, zeta0[1], eta[1] * factor)
                entry[f"predicted_{name}{tag}"] = {
                    "k_perp": [k, k_err],
                    "l_perp": [2 * math.pi / k, 2 * math.pi * k_err / k**2],
                }
        out.append(entry)
    return out


def mode_viscosity(k: float, rate: float, err: float, omega0: float, t_w: float, dim: int) -> tuple[float, float]:
    """eta* that the measured rate implies, (omega0 - lambda_perp) 2 nu0-hat / (sqrt(2 T_w) k^2), with its error."""
    unit = math.sqrt(2 * t_w) * k * k / (2 * theory.nu0(dim))
    return (omega0 - rate) / unit, err / unit


def plot(rows: list, path: str, k_lambda_max: float) -> None:
    """lambda_perp / omega0 against k lambda (top) and the eta* each rate implies (bottom), per (d, alpha), with
    the Navier-Stokes curves of both eta*."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cases = sorted({(r["settings"]["dim"], r["settings"]["alpha"]) for r in rows}, key=lambda x: (x[0], -x[1]))
    fig, axes = plt.subplots(2, len(cases), figsize=(3.6 * len(cases), 6.4), squeeze=False, sharex="col")
    for col, (dim, alpha) in enumerate(cases):
        top, bottom = axes[0][col], axes[1][col]
        pts = points(rows, dim, alpha)
        row0 = pts[0][4]
        lam = geometry.mean_free_path(dim)
        omega0 = row0["omega0"]
        t_w = float(np.mean([p[3] for p in pts]))
        ks = np.linspace(0, 1.05 * max(p[0] for p in pts), 200)
        for (name, eta), style in zip(row0["eta_star"].items(), ("-", "--"), strict=False):
            label = f"NS, eta* {name.replace('_', ' ')} {eta[0]:.3f}({round(eta[1] * 1000)})"
            rate = [instability.transverse_rate(k, omega0, eta[0], t_w, dim) / omega0 for k in ks]
            top.plot(ks * lam, rate, style, color="k", lw=1, label=label)
            bottom.axhspan(eta[0] - eta[1], eta[0] + eta[1], color="0.85" if style == "-" else "0.7", alpha=0.6)
            bottom.axhline(eta[0], ls=style, color="k", lw=1, label=label)
        k, lp, err, tw = (np.array([p[i] for p in pts]) for i in range(4))
        top.errorbar(k * lam, lp / omega0, err / omega0, fmt="o", ms=3, color="C0", label="box, imposed wave")
        eta_k = np.array([mode_viscosity(*p[:3], omega0, p[3], dim) for p in pts])
        near = omega0 - lp < 0.3 * omega0  # small k: eta* from a small omega0 - lambda magnifies any bias
        bottom.errorbar(k * lam, eta_k[:, 0], eta_k[:, 1], fmt="o", ms=3, color="C0", mfc="white")
        bottom.errorbar((k * lam)[~near], eta_k[~near, 0], eta_k[~near, 1], fmt="o", ms=3, color="C0")
        top.axhline(0, color="0.6", lw=0.5)
        for ax in (top, bottom):
            ax.axvline(k_lambda_max, color="0.6", lw=0.7, ls=":")
        top.set_title(f"d = {dim}, alpha = {alpha}")
        top.set_ylim(max(-8, top.get_ylim()[0]), 1.3)
        bottom.set_ylim(0.7, 1.5)
        bottom.set_xlabel("k lambda")
        top.legend(fontsize=6, loc="lower left")
    axes[0][0].set_ylabel("lambda_perp / omega0")
    axes[1][0].set_ylabel("eta* from the rate")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def tables(rows: list, k_lambda_max: float) -> str:
    """The markdown tables of docs/box_cooling.md: every fitted wave, then k_perp and L_perp per (d, alpha)."""
    lines = [
        "| d | alpha | L | m | k lambda | window | T_w | lambda_perp | NS, response eta* | NS, J' eta* "
        "| (meas - resp) / err | eta* from the rate |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for row in sorted(rows, key=lambda r: (r["settings"]["dim"], -r["settings"]["alpha"], -r["settings"]["length"])):
        s = row["settings"]
        for w in row["waves"]:
            if "lambda_perp" not in w:
                continue
            lp, err = w["lambda_perp"]
            resp, jp = w["predicted"]["response"], w["predicted"]["j_prime"]
            eta, eta_err = mode_viscosity(w["k"], lp, err, row["omega0"], w["temperature"], s["dim"])
            lines.append(
                f"| {s['dim']} | {s['alpha']} | {s['length']} | {w['harmonic']} | {w['k_lambda']:.3f} "
                f"| {w['window'][0]:.1f}-{w['window'][1]:.1f} | {w['temperature']:.4f} | {lp:+.4f}({err:.4f}) "
                f"| {resp:+.4f} | {jp:+.4f} | {(lp - resp) / err:+.1f} | {eta:.3f}({eta_err:.3f}) |"
            )
    lines += [
        "",
        "| d | alpha | omega0 | zeta0 (homogeneous) | rates fitted | k_perp l measured | L_perp measured "
        "| intercept - omega0 | eta* from the slope | chi2 / dof | L_perp predicted, response | L_perp predicted, J' "
        "| response x box error law | L_perp with a k^4 term, all k |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for e in summary(rows, k_lambda_max):
        if "measured" not in e:
            continue
        m, raw = e["measured"], e["measured_at_window_temperatures"]
        k4 = e.get("measured_k4_all")
        k4s = "" if k4 is None else f"{k4['l_perp'][0]:.3f}({k4['l_perp'][1]:.3f}), chi2 {k4['chi2']:.1f} / {k4['dof']}"
        lines.append(
            f"| {e['dim']} | {e['alpha']} | {e['omega0']:.5f} | {e['zeta0'][0]:.4f}({e['zeta0'][1]:.4f}) "
            f"| {e['points']} | {m['k_perp'][0]:.4f}({m['k_perp'][1]:.4f}) "
            f"| {m['l_perp'][0]:.3f}({m['l_perp'][1]:.3f}) "
            f"| {e['intercept_minus_omega0'][0]:+.4f}({e['intercept_minus_omega0'][1]:.4f}) "
            f"| {e['eta_star_slope'][0]:.3f}({e['eta_star_slope'][1]:.3f}) | {m['chi2']:.1f} / {m['dof']} "
            f"| {e['predicted_response']['l_perp'][0]:.3f}({e['predicted_response']['l_perp'][1]:.3f}) "
            f"| {e['predicted_j_prime']['l_perp'][0]:.3f}({e['predicted_j_prime']['l_perp'][1]:.3f}) "
            f"| {e['predicted_response_box']['l_perp'][0]:.3f} (+{100 * e['predicted_eta_error']:.1f}% in eta) "
            f"| {k4s} | {raw['l_perp'][0]:.3f}({raw['l_perp'][1]:.3f}) |"
        )
    return "\n".join(lines)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--dim", type=int, choices=(2, 3), default=2)
    p.add_argument("--alpha", type=float, default=0.8)
    p.add_argument("--boxes", default="12:1", help='slabs and their harmonics, "L:h,h;L:h"')
    p.add_argument("--width", type=float, default=1.0)
    p.add_argument("--density", type=float, default=1300.0, help="particles per l^d")
    p.add_argument("--replicas", type=int, default=16)
    p.add_argument("--amplitude", type=float, default=0.2)
    p.add_argument("--time", type=float, default=30.0, help="the longest run")
    p.add_argument("--growth", type=float, default=2.5, help="a growing wave is fitted until a(t) / a(0) = this")
    p.add_argument("--samples", type=int, default=400)
    p.add_argument("--t-min", type=float, default=1.0)
    p.add_argument("--floor", type=float, default=0.25)
    p.add_argument("--seed", type=int, default=5)
    p.add_argument("--out", default=OUT)
    p.add_argument("--plot", action="store_true", help="draw docs/box_modes.png and print the L_perp fits")
    p.add_argument("--table", action="store_true", help="print the markdown tables of docs/box_cooling.md")
    p.add_argument("--k-lambda-max", type=float, default=0.5, help="the L_perp fit's largest k lambda")
    args = p.parse_args(argv)
    rows = load(args.out)
    if args.table:
        print(tables(rows, args.k_lambda_max))
        return 0
    if args.plot:
        plot(rows, "docs/box_modes.png", args.k_lambda_max)
        print(json.dumps(summary(rows, args.k_lambda_max), indent=1))
        return 0
    hom = homogeneous_zeta0(args.dim, args.alpha, args.seed)
    machine = f"{platform.machine()}, {os.cpu_count()} cores, jax {jax.__version__}"
    for length, harmonics in boxes(args.boxes):
        row = measure(args, length, harmonics, hom)
        brief = [
            {k: w.get(k) for k in ("harmonic", "k_lambda", "lambda_perp", "window", "predicted", "error")}
            for w in row["waves"]
        ]
        print(json.dumps({"length": length, "waves": brief, "wall_s": row["wall_s"]}), flush=True)
        rows = rows + [row]
        _io.write_json(args.out, {"machine": machine, "rows": rows})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
