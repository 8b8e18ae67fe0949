"""The shear viscosity of the HCS by Green-Kubo, from a run with ``ShearCorrelation`` and
``StationaryAverages``: the velocity distribution and its fit (Fig. 1), J'(t), J1(t), J2(0) (Fig. 3)
and eta* (Fig. 2), with jackknife errors over the replicas (every replica left out in turn, the whole
analysis, fit of the distribution included, repeated).

Units: v0_st = sqrt(2 T_st) is measured; speeds are binned in velocity units and psi(c) follows from the
fitted g(v) = d ln f / dv of the speed density as psi(c) = v0_st^2 g(v) / v (v = c v0_st).
"""

from __future__ import annotations

import math

import numpy as np

from jaxdsmc import analysis, distribution, greenkubo, theory
from jaxdsmc.correlations import ShearCorrelation, components
from jaxdsmc.observables import StationaryAverages
from jaxdsmc.runner import Run

_POOLED = ("H", "SW", "S0", "C", "W", "SA", "SB", "C1", "W1", "T1")


def _jackknife(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(full-sample value, jackknife standard error) from values[0] (all replicas) and values[1:]
    (each replica left out once)."""
    loo = values[1:]
    r = loo.shape[0]
    if r < 2:
        return values[0], np.full_like(values[0], np.nan)
    return values[0], np.sqrt((r - 1) / r * np.sum((loo - loo.mean(axis=0)) ** 2, axis=0))


def _subsets(x: np.ndarray) -> np.ndarray:
    """Sums over all replicas, then over all but one: (R + 1, ...) from per-replica x (R, ...); only the
    total (1, ...) for one replica (nothing is left when it is left out)."""
    total = x.sum(axis=0)
    if x.shape[0] < 2:
        return total[None]
    return np.concatenate([total[None], total[None] - x], axis=0)


def _number(x) -> float | None:
    return float(x) if np.isfinite(x) else None


def _green_kubo(t, j_prime, jp_err, *, omega0, v0, nu0, lambda_guess) -> tuple[list[dict], list[str]]:
    """``greenkubo.viscosity`` of every subset (all replicas first, then the leave-one-out ones); a subset
    whose fit fails gets NaN, and the reasons come back as warnings."""
    out, failed = [], []
    for i in range(j_prime.shape[0]):
        try:
            out.append(
                greenkubo.viscosity(t, j_prime[i], jp_err, omega0=omega0, v0=v0[i], nu0=nu0, lambda_guess=lambda_guess)
            )
        except analysis.Unmeasurable as exc:
            out.append(dict.fromkeys(("j_prime_0_fit", "lambda_eta", "eta_star", "eta_star_direct"), np.nan))
            failed.append((i, str(exc)))
    warnings = []
    if failed and failed[0][0] == 0:
        warnings.append(f"eta*, lambda and J'(0) of the fit are null: {failed[0][1]}")
    elif failed:
        warnings.append(
            f"the errors of eta* and lambda are null: the fit failed on {len(failed)} of the "
            f"{j_prime.shape[0] - 1} leave-one-out samples ({failed[0][1]})"
        )
    return out, warnings


def _correlations(s: dict, psi_b: np.ndarray, n: int, v0: np.ndarray, n_comp: int, n_self: int) -> dict:
    """J'(t_k), J1(0) and J1(t) for pooled sums ``s`` (leading axis: subsets) and psi at the bin centres;
    J1(t) is followed on ``n_self`` particles."""
    norm = -1.0 / (n * v0**2 * n_comp)
    cov = s["C"] / s["W"][..., None] - np.einsum(
        "skc,sbc->skb", s["SA"] / s["W"][..., None], s["SB"] / s["SW"][:, None, None]
    )
    out = {
        "j_prime": norm[:, None] * np.einsum("skb,sb->sk", cov, psi_b),
        "j1_0": norm * np.einsum("sb,sb->s", s["S0"] / s["SW"][:, None], psi_b),
    }
    if "C1" in s:
        with np.errstate(invalid="ignore", divide="ignore"):
            norm_self = -1.0 / (n_self * v0**2 * n_comp)
            out["j1"] = norm_self[:, None] * np.einsum("skb,sb->sk", s["C1"] / s["W1"][..., None], psi_b)
            out["j1_lag"] = s["T1"] / s["W1"]
    return out


def _per_walker_ring(acc: dict, obs: ShearCorrelation) -> tuple:
    """C, W, SA of the origins left in every walker's ring (R, ...)."""
    parts = [
        ShearCorrelation.contract(acc["o_a"][r], acc["o_b"][r], acc["o_w"][r], acc["o_k"][r], obs.lags)
        for r in range(acc["o_a"].shape[0])
    ]
    return tuple(np.stack([np.asarray(p[i]) for p in parts]) for i in range(3))


def measure(run: Run, point: int = 0, start: float | None = None) -> dict:
    """Green-Kubo shear viscosity of one parameter point of ``run``; see the module docstring.

    ``start``: discard the averages before this time (default: the window start). Time origins of the
    correlations are only taken after the window start of the run.
    """
    scene = run.scene
    obs = next(o for o in scene.observables if isinstance(o, ShearCorrelation))
    acc = {k: v[point] for k, v in analysis.observable(run, ShearCorrelation).items()}
    lo, hi = run.window[0][point], run.window[1][point]
    if np.any(acc["overflow"] > 0):
        raise analysis.Unmeasurable("correlation ring overflow: raise ShearCorrelation.origins or per_fold")
    if not np.all(acc["SW"] > 0):
        raise analysis.Unmeasurable(
            f"no time origin of the correlations yet: the run stopped at t = {run.time:g}, before t = {lo:g}"
        )
    stat = {k: v[point] for k, v in analysis.observable(run, StationaryAverages).items()}
    blocks = next(o for o in scene.observables if isinstance(o, StationaryAverages)).blocks
    first = int(np.searchsorted(lo + (hi - lo) * np.arange(blocks) / blocks, lo if start is None else start))
    n, dim, n_comp, reps = scene.particles, scene.dim, components(scene.dim), scene.replicas
    alpha, omega0 = float(run.params.alpha[point]), float(run.params.omega0[point])
    warnings = [] if reps >= 2 else ["one replica: the jackknife error bars are null (use 2 or more replicas)"]

    # the origins still in the ring: contract them as the fold would have
    ring = _per_walker_ring(acc, obs)
    acc = {**acc} | {k: acc[k] + np.asarray(x) for k, x in zip(("C", "W", "SA"), ring, strict=True)}
    keys = [k for k in _POOLED if k in acc]
    s = {k: _subsets(acc[k]) for k in keys}
    temperature = _subsets(stat["temperature"][:, first:].sum(-1)) / _subsets(stat["duration"][:, first:].sum(-1))
    v0 = np.sqrt(2 * temperature)  # (R + 1,)

    dv = float(acc["dv"][0])
    edges_v = dv * np.arange(obs.bins + 1)
    centres_v = 0.5 * (edges_v[1:] + edges_v[:-1])
    # the speed density per shell (the last shell also holds the overflow: left out of the fit)
    frac = s["H"][:, :-1] / (s["SW"][:, None] * n)
    per_rep = acc["H"][:, :-1] / (acc["SW"][:, None] * n)
    shells = distribution.shell_volume(edges_v[:-2], edges_v[1:-1], dim)
    dens, dens_rep = frac / shells, per_rep / shells
    if reps >= 2:
        dens_err = analysis.mean_sem(dens_rep, axis=0)[1]
    else:  # fit weights only: Poisson, as if the N particles of every time origin were independent samples
        dens_err = dens[0] / np.sqrt(np.maximum(frac[0] * n * float(acc["count"][0]), 1))
    maxwellian = alpha == 1.0
    if maxwellian:
        # elastic: chi is the Maxwellian and Phi = 2 c_x c_y exactly (psi = -2)
        psi_b = np.full((v0.size, obs.bins), -2.0)
        theta = None
    else:
        theta = distribution.fit_log_chi(centres_v[:-1], dens, dens_err)[0]
        g = np.asarray(distribution.fitted_log_derivative(theta, centres_v))  # d ln f / dv, (R + 1, bins)
        psi_b = v0[:, None] ** 2 * g / centres_v[None, :]

    n_self = min(n, obs.self_particles)
    corr = _correlations(s, psi_b, n, v0, n_comp, n_self)
    t = np.arange(obs.lags) * obs.lag_time
    # J'(t) errors for the fit weights: replica scatter with the full-sample psi
    rep_sums = {k: acc[k] for k in keys}
    per = _correlations(rep_sums, np.broadcast_to(psi_b[0], (reps, obs.bins)), n, np.full(reps, v0[0]), n_comp, n_self)
    jp_err = analysis.mean_sem(per["j_prime"], axis=0)[1] if reps >= 2 else np.full(obs.lags, np.nan)
    nu0 = theory.nu0(dim)
    lam_s = float(theory.shear_decay_rate(alpha, dim))
    gk, failed = _green_kubo(t, corr["j_prime"], jp_err, omega0=omega0, v0=v0, nu0=nu0, lambda_guess=lam_s)
    warnings += failed
    lam = gk[0]["lambda_eta"]
    if lam > 0 and greenkubo.CUTOFF / lam > t[-1]:
        warnings.append(
            f"the direct integral ends at the end of the lag window, t = {t[-1]:.3g} < {greenkubo.CUTOFF:g} / lambda "
            f"= {greenkubo.CUTOFF / lam:.3g}; the rest is the fitted exponential tail"
        )
    # particles faster than the last speed bin are counted in it (the distribution fit leaves it out)
    fast = float(acc["F"].sum() / (acc["SW"].sum() * n))
    if fast > 0:
        warnings.append(
            f"a fraction {fast:.2g} of the particles (time-weighted) had speeds above the last speed bin, "
            f"c > {dv * obs.bins / v0[0]:.3g}: counted in that bin, which the "
            "distribution fit leaves out"
        )
    stack = lambda key: np.array([g[key] for g in gk])  # noqa: E731
    val = {}
    for key, x in [
        ("v0", v0),
        ("temperature", temperature),
        ("zeta0", 2 * omega0 / v0),
        ("j_prime_0", corr["j_prime"][:, 0]),
        ("j1_0", corr["j1_0"]),
        ("j2_0", corr["j_prime"][:, 0] - corr["j1_0"]),
        ("j_prime_0_fit", stack("j_prime_0_fit")),
        ("lambda_eta", stack("lambda_eta")),
        ("eta_star", stack("eta_star")),
        ("eta_star_direct", stack("eta_star_direct")),
    ]:
        m, e = _jackknife(x)
        val[key], val[f"{key}_err"] = _number(m), _number(e)
    out = {
        "alpha": alpha,
        "omega0": omega0,
        **val,
        "eta_star_sonine": float(theory.eta_star(alpha, dim)),
        "eta_star_modified_sonine": float(theory.eta_star(alpha, dim, kind="modified")),
        "lambda_eta_sonine": lam_s,
        "fit_window": greenkubo.FIT_WINDOW / lam_s,
        "times": t.tolist(),
        "j_prime": corr["j_prime"][0].tolist(),
        "j_prime_err": jp_err.tolist(),
        "fast_fraction": fast,
        "warnings": warnings,
    }
    if "j1" in corr:
        j1, j1_err = _jackknife(corr["j1"])
        ok = np.isfinite(j1)
        out |= {"j1_times": corr["j1_lag"][0][ok].tolist(), "j1": j1[ok].tolist(), "j1_err": j1_err[ok].tolist()}
    # the distribution in units of v0_st (Fig. 1)
    c_edges = edges_v[:-1] / v0[0]
    c = 0.5 * (c_edges[1:] + c_edges[:-1])
    chi = dens[0] * v0[0] ** dim
    chi_rep = dens_rep * v0[0] ** dim
    c_mid, dlog = distribution.log_derivative(c, chi)
    dlog_rep = distribution.log_derivative(c, chi_rep)[1]
    with np.errstate(invalid="ignore"):
        dlog_err = analysis.mean_sem(dlog_rep, axis=0)[1] if reps >= 2 else np.full_like(dlog, np.nan)
    out["distribution"] = {
        "c": c.tolist(),
        "chi": chi.tolist(),
        "c_derivative": c_mid.tolist(),
        "dlnchi": dlog.tolist(),
        "dlnchi_err": dlog_err.tolist(),
        "maxwellian": maxwellian,
    }
    if theta is not None:
        fit = v0[0] * np.asarray(distribution.fitted_log_derivative(theta[0], c * v0[0]))
        kappa = float(distribution.parameters(theta[0])[0])
        out["distribution"] |= {
            "fit": fit.tolist(),
            "fit_params_velocity_units": [float(x) for x in distribution.parameters(theta[0])],
            "kappa": kappa * v0[0] ** 2,
            "tail_rate": distribution.tail_rate(theta[0]) * v0[0],
            "tail_rate_derived": 2 * (2.0 if dim == 2 else math.pi) / (2 * omega0 / v0[0]),
        }
    return out
