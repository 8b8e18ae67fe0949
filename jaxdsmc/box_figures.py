"""The figures of the cooling gas in the box (docs/box_cooling.md): lambda_perp against k (box_modes.png), the
density and vorticity beyond the threshold (box_clusters.png and the animation box_clusters.gif) and the energy
against Haff's law with the growth of the smallest modes (box_haff.png), drawn from the rows and summaries of
``jaxdsmc.hcs_box``. Each file is written whole or not at all (``jaxdsmc._io.write_with``)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib import animation  # noqa: E402

from jaxdsmc import _io, geometry, hcs_box, instability  # noqa: E402


def _save(fig, path: str, dpi: int) -> None:
    _io.write_with(path, lambda tmp: fig.savefig(tmp, dpi=dpi, format="png"))
    plt.close(fig)


def modes(rows: list, path: str, k_lambda_max: float = hcs_box.K_LAMBDA_MAX) -> None:
    """lambda_perp / omega0 against k lambda (top) and the eta* each rate implies (bottom), per (d, alpha), with
    the Navier-Stokes curves of both eta* (docs/box_cooling.md, "lambda_perp against Navier-Stokes")."""
    cases = sorted({(r["settings"]["dim"], r["settings"]["alpha"]) for r in rows}, key=lambda x: (x[0], -x[1]))
    cases = [c for c in cases if hcs_box.points(rows, *c)]
    fig, axes = plt.subplots(2, len(cases), figsize=(3.6 * len(cases), 6.4), squeeze=False, sharex="col")
    for col, (dim, alpha) in enumerate(cases):
        top, bottom = axes[0][col], axes[1][col]
        pts = hcs_box.points(rows, dim, alpha)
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
        k, lp, err = (np.array([p[i] for p in pts]) for i in range(3))
        top.errorbar(k * lam, lp / omega0, err / omega0, fmt="o", ms=3, color="C0", label="box, imposed wave")
        eta_k = np.array([hcs_box.mode_viscosity(*p[:3], omega0, p[3], dim) for p in pts])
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
    _save(fig, path, 110)


def clusters(summary: dict, fields: dict, png: str, gif: str) -> None:
    """Density and vorticity at four snapshots (``png``) and the density's animation (``gif``)."""
    s = summary["settings"]
    size, alpha = s["size"], s["alpha"]
    snaps = fields["times"][:, 0]
    pick = np.unique(np.linspace(0, len(snaps) - 1, 4).round().astype(int))
    fig, axes = plt.subplots(2, len(pick), figsize=(3.2 * len(pick), 6.2), constrained_layout=True, squeeze=False)
    rho = fields["density"][:, 0]
    vort = fields["vorticity"][:, 0]
    ext = (0, size, 0, size)
    top = float(np.nanpercentile(rho, 99.5))
    for col, i in enumerate(pick):
        im0 = axes[0, col].imshow(rho[i].T, origin="lower", extent=ext, cmap="magma", vmin=0, vmax=top)
        axes[0, col].set_title(f"density, t = {snaps[i]:.0f}")
        # the flow grows by orders of magnitude: each snapshot on its own scale (empty cells have none: NaN)
        finite = np.abs(vort[i])[np.isfinite(vort[i])]
        vmax = float(np.percentile(finite, 99)) if finite.size else 1.0
        vmax = vmax or 1.0
        im1 = axes[1, col].imshow(vort[i].T, origin="lower", extent=ext, cmap="RdBu_r", vmin=-vmax, vmax=vmax)
        axes[1, col].set_title(f"vorticity, t = {snaps[i]:.0f}, +-{vmax:.2g}")
    fig.colorbar(im0, ax=axes[0, :], shrink=0.8, label="n / n0")
    fig.colorbar(im1, ax=axes[1, :], shrink=0.8, label="vorticity / its scale", ticks=[])
    ratio = summary["box_over_l_perp"]
    fig.suptitle(f"HCS of disks, alpha = {alpha}, box {size:g} l = {ratio:.1f} L_perp (predicted)")
    _save(fig, png, 90)

    fig, ax = plt.subplots(figsize=(4, 4))
    frame = ax.imshow(rho[0].T, origin="lower", extent=ext, cmap="magma", vmin=0, vmax=top)
    title = ax.set_title("")

    def draw(i):
        frame.set_data(rho[i].T)
        title.set_text(f"density, alpha = {alpha}, t = {snaps[i]:.0f}")
        return frame, title

    anim = animation.FuncAnimation(fig, draw, frames=len(snaps), blit=False)
    _io.write_with(gif, lambda tmp: anim.save(tmp, writer=animation.PillowWriter(fps=4), dpi=60))
    plt.close(fig)


def haff(summary: dict, path: str) -> None:
    """The kinetic energy per particle over Haff's law (left) and the energies of the smallest transverse and
    density modes with exp(2 lambda_perp t) of Navier-Stokes (right)."""
    times, t_modes = np.asarray(summary["times"]), np.asarray(summary["mode_times"])
    energy = np.asarray(summary["energy_over_haff"])
    transverse = np.asarray(summary["transverse_energy"]) / summary["temperature_st"]  # its thermal level: T
    density = np.asarray(summary["density_energy"])
    lam_perp, eta = summary["lambda_perp_predicted"], summary["eta_star_response"]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    a1.semilogy(times, energy)
    a1.axhline(1.0, color="k", lw=0.8, ls="--", label="Haff's law (E = d T_st / 2)")
    a1.set_xlabel("t (steady representation)")
    a1.set_ylabel("kinetic energy per particle / Haff's")
    a1.legend()
    a2.semilogy(t_modes, transverse, label="transverse momentum, smallest k")
    a2.semilogy(t_modes, density, label="density, smallest k")
    t0 = min(5.0, float(t_modes[-1]) / 2)
    grow = transverse[np.searchsorted(t_modes, t0)] * np.exp(2 * lam_perp * (t_modes - t0))
    a2.semilogy(t_modes, grow, "k--", lw=0.8, label=f"exp(2 lambda_perp t), NS with eta* = {eta:.3f}")
    a2.set_ylim(0.1, None)
    a2.set_xlabel("t")
    a2.set_ylabel("|A(k)|^2 / (N T)  (transverse),  |n(k)|^2 / N")
    a2.legend(fontsize=8)
    _save(fig, path, 90)
