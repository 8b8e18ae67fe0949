"""Beyond the threshold of the shearing instability: vortices, then clusters, in a box several L_perp wide
(issue 39 item 4; docs/box_cooling.md, "Vortices and clusters").

The homogeneous cooling state in the steady representation (omega0 = zeta0_Sonine / 2), disks, from a
Maxwellian with uniform positions: the density and vorticity on the cell grid at several times (a figure and a
matplotlib animation), the kinetic energy per particle against time (flow and heat: in the steady representation
Haff's law is E = d T_st / 2, so E / (d T_st / 2) is the free-cooling gas's energy over Haff's at the mapped
time), and the energy of the smallest transverse
and density modes against time, with the linear growth exp(2 lambda_perp t) that Navier-Stokes predicts from the
tool's own eta* (the shear response of docs/shear.md) and the run's own zeta0.

    python benchmarks/box_clusters.py                      # alpha 0.6, 20 x 20 l (4.3 L_perp), 64000 disks
    python benchmarks/box_clusters.py --quick              # 10 x 10 l, 16000 disks: a smoke run

Writes docs/box_clusters.png, docs/box_clusters.gif, docs/box_haff.png and benchmarks/results/box_clusters.json.
281 s on 2 cores at load 6-8 (the quick run 46 s). Longer runs slow down sharply: in the clusters the flow's
energy grows as exp(2 omega0 t) and the crowded cells' collision rounds with it (t = 22 to 30 took longer than 0 to
22 did).
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

# isort: off
import jaxdsmc as jd

jd.configure()
import jax  # noqa: E402
import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib import animation  # noqa: E402

from jaxdsmc import _io, analysis, box_fields, experiments, theory  # noqa: E402

# isort: on

#: eta* of the cooling gas by shear response, d = 2 (docs/shear.md, the routes table).
ETA_RESPONSE = {0.9: 1.031, 0.8: 1.061, 0.6: 1.085, 0.4: 1.175, 0.2: 1.302}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--alpha", type=float, default=0.6, choices=sorted(ETA_RESPONSE))
    p.add_argument("--size", type=float, default=20.0)
    p.add_argument("--particles", type=int, default=64000)
    p.add_argument("--cells", type=int, default=80, help="cells per axis (default 80: 10 disks a cell)")
    p.add_argument("--time", type=float, default=21.0)
    p.add_argument("--frames", type=int, default=14)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--quick", action="store_true")
    p.add_argument("--docs", default="docs")
    p.add_argument("--out", default="benchmarks/results/box_clusters.json")
    args = p.parse_args(argv)
    if args.quick:
        args.size, args.particles, args.cells, args.time, args.frames = 10.0, 16000, 40, 30.0, 6
    d, alpha = 2, args.alpha
    omega0 = float(theory.zeta0(alpha, d)) / 2
    t_st = experiments.box_temperature(alpha, d, omega0)
    scene = jd.Scene(
        dim=d,
        particles=args.particles,
        replicas=1,
        streaming=True,
        box=jd.Box(sides=(args.size, args.size), cells=(args.cells, args.cells), temperature=t_st),
        observables=(jd.ModeTrace(samples=10**5),),
    )
    series = box_fields.FieldSeries(scene.box.sides, scene.box.cells, [], [])

    def snapshot(run) -> bool:
        series.add(run.states.time, run.states.positions, run.states.velocities)
        return False

    start = time.perf_counter()
    run = jd.simulate(
        scene,
        jd.Params(alpha=alpha, omega0=omega0),
        time=args.time,
        seed=args.seed,
        monitor=snapshot,
        monitor_every=args.time / args.frames,
        temperature=t_st,
    )
    wall = time.perf_counter() - start
    series.add(run.states.time, run.states.positions, run.states.velocities)
    fields = series.arrays()

    trace = analysis.observable(run, jd.ModeTrace)
    count = int(np.asarray(trace.count).reshape(-1)[0])
    n_s = min(count, 10**5)
    t_modes = np.asarray(trace.times).reshape(-1, 10**5)[0, :n_s]
    re = np.asarray(trace.re).reshape((-1, 10**5) + np.asarray(trace.re).shape[-3:])[0, :n_s, 0]
    im = np.asarray(trace.im).reshape((-1, 10**5) + np.asarray(trace.im).shape[-3:])[0, :n_s, 0]
    n = scene.particles
    # the energy at the end of each sweep (a step's end: within a step the splitting's T(t) is a sawtooth,
    # heated by the streaming, cooled at the collisions, by 2 omega0 dt)
    times = t_modes
    temps = np.asarray(trace.energy).reshape(-1, 10**5)[0, :n_s] / (n * d)
    # per axis a: the transverse momentum |A_b(k_a)|^2 / N and the density |A_n(k_a)|^2 / N, both axes averaged
    transverse = np.mean([(re[:, a, 1 + (a + 1) % d] ** 2 + im[:, a, 1 + (a + 1) % d] ** 2) / n for a in range(d)], 0)
    density = np.mean([(re[:, a, 0] ** 2 + im[:, a, 0] ** 2) / n for a in range(d)], 0)
    # Navier-Stokes (docs/box_cooling.md): lambda_perp = omega0 - nu_st k^2, nu_st = eta* l v0_st / (2 nu0-hat),
    # v0_st = sqrt(2 T_st) of the steady representation (Eq. 10 of the seed paper)
    k = 2 * math.pi / args.size
    nu_st = ETA_RESPONSE[alpha] * math.sqrt(2 * t_st) / (2 * theory.nu0(d))
    lam_perp = omega0 - nu_st * k**2
    l_perp = 2 * math.pi / math.sqrt(omega0 / nu_st)
    # <|A_b(k)|^2> / N = T for uncorrelated velocities: the thermal level of the transverse mode's energy
    level = t_st

    summary = {
        "machine": f"{platform.machine()}, {os.cpu_count()} cores, jax {jax.__version__}",
        "settings": vars(args),
        "omega0": omega0,
        "temperature_st": t_st,
        "eta_star_response": ETA_RESPONSE[alpha],
        "lambda_perp_predicted": lam_perp,
        "l_perp_predicted": l_perp,
        "box_over_l_perp": args.size / l_perp,
        "times": times.tolist(),
        "energy_over_haff": (temps / t_st).tolist(),
        "mode_times": t_modes.tolist(),
        "transverse_energy": transverse.tolist(),
        "density_energy": density.tolist(),
        "wall_s": wall,
    }
    _io.write_json(args.out, summary)

    snaps = fields["times"][:, 0]
    pick = np.unique(np.linspace(0, len(snaps) - 1, 4).round().astype(int))
    fig, axes = plt.subplots(2, len(pick), figsize=(3.2 * len(pick), 6.2), constrained_layout=True)
    rho = fields["density"][:, 0]
    vort = fields["vorticity"][:, 0]
    ext = (0, args.size, 0, args.size)
    top = float(np.nanpercentile(rho, 99.5))
    for col, s in enumerate(pick):
        im0 = axes[0, col].imshow(rho[s].T, origin="lower", extent=ext, cmap="magma", vmin=0, vmax=top)
        axes[0, col].set_title(f"density, t = {snaps[s]:.0f}")
        # the flow grows by orders of magnitude: each snapshot on its own scale (empty cells have none: NaN)
        vmax = float(np.nanpercentile(np.abs(vort[s]), 99)) or 1.0
        im1 = axes[1, col].imshow(vort[s].T, origin="lower", extent=ext, cmap="RdBu_r", vmin=-vmax, vmax=vmax)
        axes[1, col].set_title(f"vorticity, t = {snaps[s]:.0f}, +-{vmax:.2g}")
    fig.colorbar(im0, ax=axes[0, :], shrink=0.8, label="n / n0")
    fig.colorbar(im1, ax=axes[1, :], shrink=0.8, label="vorticity / its scale", ticks=[])
    fig.suptitle(f"HCS of disks, alpha = {alpha}, box {args.size:g} l = {args.size / l_perp:.1f} L_perp (predicted)")
    fig.savefig(os.path.join(args.docs, "box_clusters.png"), dpi=90)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(4, 4))
    frame = ax.imshow(rho[0].T, origin="lower", extent=ext, cmap="magma", vmin=0, vmax=top)
    title = ax.set_title("")

    def draw(i):
        frame.set_data(rho[i].T)
        title.set_text(f"density, alpha = {alpha}, t = {snaps[i]:.0f}")
        return frame, title

    anim = animation.FuncAnimation(fig, draw, frames=len(snaps), blit=False)
    anim.save(os.path.join(args.docs, "box_clusters.gif"), writer=animation.PillowWriter(fps=4), dpi=60)
    plt.close(fig)

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    a1.semilogy(times, temps / t_st)
    a1.axhline(1.0, color="k", lw=0.8, ls="--", label="Haff's law (E = d T_st / 2)")
    a1.set_xlabel("t (steady representation)")
    a1.set_ylabel("kinetic energy per particle / Haff's")
    a1.legend()
    a2.semilogy(t_modes, transverse / level, label="transverse momentum, smallest k")
    a2.semilogy(t_modes, density, label="density, smallest k")
    grow = transverse[np.searchsorted(t_modes, 5.0)] / level * np.exp(2 * lam_perp * (t_modes - 5.0))
    a2.semilogy(t_modes, grow, "k--", lw=0.8, label=f"exp(2 lambda_perp t), NS with eta* = {ETA_RESPONSE[alpha]}")
    a2.set_ylim(0.1, None)
    a2.set_xlabel("t")
    a2.set_ylabel("|A(k)|^2 / (N T)  (transverse),  |n(k)|^2 / N")
    a2.legend(fontsize=8)
    fig.savefig(os.path.join(args.docs, "box_haff.png"), dpi=90)
    plt.close(fig)
    print(f"lambda_perp predicted {lam_perp:.4f}, L_perp {l_perp:.2f}, wall {wall:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
