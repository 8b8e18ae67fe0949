"""Do the velocity correlations J2(0) of the seed paper (Eqs. 28-29) survive when collisions are local? J'(0),
J1(0) and J2(0) in the box against the homogeneous engine at the same alpha and N (issue 39, item 6).

The homogeneous engine lets any pair collide (mean-field pairing); the box (``Scene(box=Box(...))``) collides
only pairs that share a cell. Both measure the equal-time J'(0) = (1/N) < sum_i Delta_xy(v_i) sum_j Phi_xy(v_j) >,
its self part J1(0) (exactly v0_st^2 / 2) and J2(0) = J'(0) - J1(0) with the same ``FluxCorrelation`` and the
same analysis (``jaxdsmc.viscosity.measure``: the psi of the fitted distribution, jackknife errors over the
replicas); the box's velocities are those it stores, relative to its centre-of-mass velocity (zero), so its
local flows are part of them (docs/j2.md, "In the box: local collisions"). Both alphas of a configuration run
in one batched call (d = 2, the steady representation at omega0 = zeta0_Sonine / 2, seed 3, transient 10).

The configurations vary the box side L (in units of L_perp, the predicted critical size of the shearing
instability, ``jaxdsmc.instability.predicted_critical`` with the first Sonine zeta0 and the J' eta* of docs/j2.md:
4.29 at alpha = 0.2, 4.40 at 0.5), the
particles per cell and the cell size. Beside each box run: the transverse and longitudinal structure factors
S(k1) = C(k1, 0) / (N T) at the smallest wave number (``Modes``), and the part of J2(0) that the box's
hydrodynamic fluctuations carry if they are Gaussian,

    J2_hydro / v0_st^2 = (1 / (8 N)) sum_k (Delta S_t(k) + Delta S_l(k))^2,    Delta S = S - 1,

(docs/j2.md derives it) from the measured S at the first shell (4 wave vectors), and from the Navier-Stokes
transverse S_t(k) = 1 / (1 - (k_perp / k)^2) of fluctuating hydrodynamics with equilibrium-like noise, summed
over the whole lattice.

    python benchmarks/validation/j2_box.py                  # every configuration into benchmarks/results/j2_box.json
    python benchmarks/validation/j2_box.py --config L0.50   # one configuration (merged into the JSON)
    python benchmarks/validation/j2_box.py --quick          # all configurations, short runs, files in .
    python benchmarks/validation/j2_box.py --gaussian-check # the Monte Carlo of the Gaussian estimate (8 s)

Cited by: docs/j2.md, "In the box: local collisions". Run time: 22 min in all on the shared 2-core AMD EPYC at
load 14-20 (54-144 s per configuration, ``wall_s`` in the JSON); --quick took 1 min 48 s for two configurations
(compilation dominates; all of them not timed).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from dataclasses import dataclass

sys.path.insert(
    0, os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
)  # the repository: jaxdsmc

# isort: off
import jaxdsmc as jd

jd.configure()  # first, before JAX starts: float64
import numpy as np  # noqa: E402
from jaxdsmc import _io, analysis, experiments, geometry, instability, modes, theory, viscosity  # noqa: E402
from jaxdsmc.observables import StationaryAverages  # noqa: E402

# isort: on

ALPHAS = (0.2, 0.5)
#: eta* of the N-particle Green-Kubo route (J'), extrapolated N -> infinity (docs/j2.md): the L_perp unit.
ETA_STAR = {0.2: 1.464, 0.5: 1.174}
SEED = 3
TRANSIENT = 10.0
RESULTS = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "results", "j2_box.json")


@dataclass(frozen=True)
class Config:
    """One measurement: ``side`` None is the homogeneous engine; ``cells`` None the box's default cells."""

    name: str
    particles: int
    replicas: int
    time: float
    side: float | None = None
    cells: tuple[int, int] | None = None
    purpose: str = ""


CONFIGS = (
    Config("hom400", 400, 32, 260.0, purpose="homogeneous engine, N = 400"),
    Config("L0.25", 400, 32, 260.0, 1.1, purpose="box side"),
    Config("L0.50", 400, 32, 260.0, 2.2, purpose="box side"),
    Config("L0.75", 400, 32, 260.0, 3.3, purpose="box side"),
    Config("L0.90", 400, 32, 260.0, 3.9, purpose="box side"),
    Config("ppc1", 400, 32, 260.0, 2.2, (20, 20), purpose="particles per cell"),
    Config("ppc4", 400, 32, 260.0, 2.2, (10, 10), purpose="particles per cell"),
    Config("ppc100", 400, 32, 260.0, 2.2, (2, 2), purpose="particles per cell"),
    Config("L0.90-cells12", 400, 32, 260.0, 3.9, (12, 12), purpose="cell size near the threshold"),
    Config("hom1600", 1600, 16, 260.0, purpose="homogeneous engine, N = 1600"),
    Config("L0.50-N1600", 1600, 16, 260.0, 2.2, purpose="cell size at 11 per cell"),
    Config("L0.90-N1600", 1600, 16, 260.0, 3.9, purpose="hydrodynamic part against N"),
)


def structure_factors(run, point: int, temperature: float) -> dict[str, float]:
    """S_t(k1) and S_l(k1) = C(k1, 0) / (N T) at the smallest wave number, averaged over the axes and the
    point's replicas, with their standard errors."""
    corr = modes.correlations(run)
    reps, n = run.scene.replicas, run.scene.particles
    walkers = slice(point * reps, (point + 1) * reps)
    out = {}
    for name in ("transverse", "longitudinal"):
        per = [corr.values[walkers, 0, a, corr.field(a, name), corr.field(a, name)].real for a in range(run.scene.dim)]
        s = np.mean(per, axis=0) / (n * temperature)
        out[f"s_{name}"], out[f"s_{name}_err"] = analysis.mean_sem(s)
    return out


def hydro_sum(side: float, k_perp: float, shells: int = 200) -> float:
    """sum_k Delta S_t(k)^2 over the lattice k = 2 pi m / side (m != 0, |m_a| <= shells), with the Navier-Stokes
    S_t = 1 / (1 - (k_perp / k)^2); infinite at or above the threshold."""
    m = np.arange(-shells, shells + 1)
    k2 = (2 * np.pi / side) ** 2 * (m[:, None] ** 2 + m[None, :] ** 2).astype(float)
    k2 = k2[k2 > 0]
    x = k_perp**2 / k2
    if np.any(x >= 1):
        return math.inf
    return float(np.sum((x / (1 - x)) ** 2))


def gaussian_check(n: int = 400, s_t: float = 7.0, samples: int = 20000, seed: int = 0) -> dict[str, float]:
    """Monte Carlo of the Gaussian estimate: N uniform particles with Maxwellian velocities at T = 1/2 plus the
    transverse modes of the first shell (k1 along each axis), complex Gaussian amplitudes with
    S_t(k1) = ``s_t``; J2(0) / v0^2 of the Maxwellian estimator (Phi = Q / T) averaged over the two traceless
    components, against (1 / (8 N)) 4 Delta S_t^2 with the S_t the samples have."""
    rng = np.random.default_rng(seed)
    temperature, side = 0.5, 1.0
    k = 2 * np.pi / side
    sums = np.zeros(5)
    for _ in range(samples):
        r = rng.uniform(0, side, (n, 2))
        v = rng.normal(0, math.sqrt(temperature), (n, 2))
        for axis, comp in ((0, 1), (1, 0)):
            amp = (rng.normal() + 1j * rng.normal()) * math.sqrt(temperature * (s_t - 1) / (2 * n))
            v[:, comp] += 2 * np.real(amp * np.exp(1j * k * r[:, axis]))
        v -= v.mean(axis=0)
        q = (v[:, 0] * v[:, 1], (v[:, 0] ** 2 - v[:, 1] ** 2) / 2)
        p_k = np.sum(v[:, 1] * np.exp(-1j * k * r[:, 0]))
        sums += [q[0].sum() ** 2, q[1].sum() ** 2, (q[0] ** 2).sum(), (q[1] ** 2).sum(), abs(p_k) ** 2]
    m = sums / (samples * n * temperature)
    j2 = ((m[0] - m[2]) + (m[1] - m[3])) / 2 / (2 * temperature)  # J2 (velocity^2 units) / v0^2, v0^2 = 2 T
    return {"j2_star": float(j2), "s_t": float(m[4]), "gaussian_star": float(4 * (m[4] - 1) ** 2 / (8 * n))}


def measure(cfg: Config, quick: bool) -> list[dict]:
    """The rows (one per alpha) of one configuration."""
    replicas, run_time = (4, 40.0) if quick else (cfg.replicas, cfg.time)
    box = None if cfg.side is None else jd.Box(sides=(cfg.side, cfg.side), cells=cfg.cells)
    scene = experiments.viscosity_scene(jd.Scene(dim=2, particles=cfg.particles, replicas=replicas, box=box))
    if box is not None:
        scene = scene.replace(observables=(*scene.observables, jd.Modes(lags=1)))
    alpha = np.array(ALPHAS)
    omega0 = np.array([experiments.default_omega0(a, 2) for a in ALPHAS])
    start = time.perf_counter()
    run = jd.simulate(
        scene,
        jd.Params(alpha=alpha, omega0=omega0),
        time=run_time,
        seed=SEED,
        window=(TRANSIENT, run_time),
        speed=np.ones_like(alpha),
        progress=False,
    )
    wall = time.perf_counter() - start
    stat = analysis.observable(run, StationaryAverages).blocks
    rows = []
    for p, a in enumerate(ALPHAS):
        m = viscosity.measure(run, p)
        v2 = (2 * omega0[p] / m["zeta0"]) ** 2  # v0_st^2 (Eq. 10)
        a2 = analysis.ratio_stats(stat.a2[p : p + 1], stat.duration[p : p + 1])
        row = {
            "config": cfg.name,
            "purpose": cfg.purpose,
            "alpha": a,
            "particles": cfg.particles,
            "replicas": replicas,
            "time": run_time,
            "transient": TRANSIENT,
            "replica_time": replicas * (run_time - TRANSIENT),
            "seed": SEED,
            "omega0": float(omega0[p]),
            "wall_s": wall,
            "compile_s": run.compile_time,
            "gmax_violations": int(np.sum(np.asarray(run.states.violations)[p * replicas : (p + 1) * replicas])),
            "temperature": m["temperature"],
            "temperature_err": m["temperature_err"],
            "zeta0": m["zeta0"],
            "zeta0_err": m["zeta0_err"],
            "a2": float(a2[0][0]),
            "a2_err": float(a2[1][0]),
            "warnings": m["warnings"],
        }
        for key in ("j_prime_0", "j1_0", "j2_0"):
            row[f"{key}_star"], row[f"{key}_star_err"] = m[key] / v2, m[f"{key}_err"] / v2
        if box is not None:
            k_perp = instability.predicted_critical(float(theory.zeta0(a, 2)), ETA_STAR[a], 2)[0]
            l_perp = 2 * math.pi / k_perp
            s = structure_factors(run, p, m["temperature"])
            box_ = scene.box
            n_cells = box_.cells[0] * box_.cells[1]
            dx = cfg.side / box_.cells[0]
            first = 4 * ((s["s_transverse"] - 1) + (s["s_longitudinal"] - 1)) ** 2
            row |= {
                "side": cfg.side,
                "cells": list(box_.cells),
                "dt": box_.dt,
                "per_cell": cfg.particles / n_cells,
                "cell_side": dx,
                "cell_side_lambda": dx / geometry.mean_free_path(2),
                "l_perp": l_perp,
                "side_l_perp": cfg.side / l_perp,
                **s,
                "j2_hydro_first_shell_star": first / (8 * cfg.particles),
                "j2_hydro_ns_star": hydro_sum(cfg.side, k_perp) / (8 * cfg.particles),
            }
        rows.append(row)
        print(
            f"{cfg.name} alpha={a}: J2*={row['j2_0_star']:.4f}({row['j2_0_star_err']:.4f}) "
            f"J'*={row['j_prime_0_star']:.4f} J1*={row['j1_0_star']:.4f}({row['j1_0_star_err']:.4f}) "
            f"hydro={row.get('j2_hydro_ns_star')} S_t={row.get('s_transverse')} wall={wall:.0f}s",
            flush=True,
        )
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--config", action="append", choices=[c.name for c in CONFIGS], help="default: all")
    parser.add_argument("--quick", action="store_true", help="short runs, written to ./j2_box.json")
    parser.add_argument("--gaussian-check", action="store_true", help="only the Monte Carlo of the Gaussian estimate")
    args = parser.parse_args(argv)
    if args.gaussian_check:
        print(json.dumps(gaussian_check()))
        return 0
    path = "j2_box.json" if args.quick else RESULTS
    names = args.config or [c.name for c in CONFIGS]
    stored = {"rows": []}
    if os.path.exists(path):
        with open(path) as f:
            stored = json.load(f)
    for cfg in (c for c in CONFIGS if c.name in names):
        rows = measure(cfg, args.quick)
        stored["rows"] = [r for r in stored["rows"] if r["config"] != cfg.name] + rows
        stored["settings"] = {"alphas": list(ALPHAS), "seed": SEED, "transient": TRANSIENT, "eta_star_l_perp": ETA_STAR}
        _io.write_json(path, _io.stamped(stored))
    return 0


if __name__ == "__main__":
    sys.exit(main())
