"""Beyond the threshold of the shearing instability: vortices, then clusters, in a box several L_perp wide
(issue 39 item 4; docs/box_cooling.md, "Vortices and clusters").

The homogeneous cooling state in the steady representation (omega0 = zeta0_Sonine / 2), disks, from a
Maxwellian with uniform positions: the density and vorticity on the cell grid at several times (a figure and a
matplotlib animation), the kinetic energy per particle against time (flow and heat: in the steady representation
Haff's law is E = d T_st / 2, so E / (d T_st / 2) is the free-cooling gas's energy over Haff's at the mapped
time), and the energy of the smallest transverse
and density modes against time, with the linear growth exp(2 lambda_perp t) that Navier-Stokes predicts from the
tool's own eta* (the shear response of docs/shear.md) and the run's own zeta0.

    python benchmarks/validation/box_clusters.py                      # alpha 0.6, 20 x 20 l (4.3 L_perp), 64000 disks
    python benchmarks/validation/box_clusters.py --quick              # 10 x 10 l, 16000 disks: a smoke run

Writes docs/box_clusters.png, docs/box_clusters.gif, docs/box_haff.png and benchmarks/results/box_clusters.json.
281 s on 2 cores at load 6-8 (the quick run 46 s). Longer runs slow down sharply: in the clusters the flow's
energy grows as exp(2 omega0 t) and the crowded cells' collision rounds with it (t = 22 to 30 took longer than 0 to
22 did).

The run and the figures are ``jaxdsmc.hcs_box.clusters`` and ``jaxdsmc.box_figures`` (``clusters``, ``haff``), which
``jaxdsmc reproduce --box`` runs with these settings (``jaxdsmc.box_reproduce.CLUSTERS``).

Cited by: docs/box_cooling.md, "Vortices and clusters".
Stored results: benchmarks/results/box_clusters.json, docs/box_clusters.png.
Run time: 281 s (--quick 46 s).
"""

from __future__ import annotations

import argparse
import os
import platform
import sys

sys.path.insert(
    0, os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
)  # the repository: jaxdsmc

# isort: off
import jaxdsmc as jd

jd.configure()
import jax  # noqa: E402

from jaxdsmc import _io, box_figures, hcs_box  # noqa: E402

# isort: on


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--alpha", type=float, default=0.6, choices=(0.9, 0.8, 0.6, 0.4, 0.2))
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
    settings = hcs_box.ClusterSettings(
        alpha=args.alpha, size=args.size, particles=args.particles, cells=args.cells, time=args.time,
        frames=args.frames, seed=args.seed,
    )  # fmt: skip
    summary, fields = hcs_box.clusters(settings)
    summary["machine"] = f"{platform.machine()}, {os.cpu_count()} cores, jax {jax.__version__}"
    _io.write_json(args.out, summary)
    box_figures.clusters(
        summary, fields, os.path.join(args.docs, "box_clusters.png"), os.path.join(args.docs, "box_clusters.gif")
    )
    box_figures.haff(summary, os.path.join(args.docs, "box_haff.png"))
    print(
        f"lambda_perp predicted {summary['lambda_perp_predicted']:.4f}, L_perp {summary['l_perp_predicted']:.2f}, "
        f"wall {summary['wall_s']:.0f} s"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
