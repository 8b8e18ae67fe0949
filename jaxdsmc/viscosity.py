"""The shear viscosity of the HCS by Green-Kubo, from a run with ``FluxCorrelation`` and
``StationaryAverages``: the velocity distribution and its fit (Fig. 1), J'(t), J1(t), J2(0) (Fig. 3)
and eta* (Fig. 2), with jackknife errors over the replicas (every replica left out in turn, the whole
analysis, fit of the distribution included, repeated).

Units: v0_st = sqrt(2 T_st) is measured; speeds are binned in velocity units and psi(c) follows from the
fitted g(v) = d ln f / dv of the speed density as psi(c) = v0_st^2 g(v) / v (v = c v0_st).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import partial

import jax
import numpy as np

from jaxdsmc import analysis, distribution, greenkubo, theory
from jaxdsmc.correlations import SHEAR, Flux, FluxCorrelation, components
from jaxdsmc.observables import AverageBlocks, StationaryAverages
from jaxdsmc.runner import Run
from jaxdsmc.scene import Scene
from jaxdsmc.state import pytree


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


_number = analysis.number


def _green_kubo(t, j_prime, jp_err, *, omega0, v0, nu0, lambda_guess, dim) -> tuple[list[dict], list[str]]:
    """``greenkubo.viscosity`` of every subset (all replicas first, then the leave-one-out ones); a subset
    whose fit fails gets NaN, and the reasons come back as warnings."""
    out, failed = [], []
    for i in range(j_prime.shape[0]):
        try:
            out.append(
                greenkubo.viscosity(
                    t,
                    j_prime[i],
                    jp_err,
                    omega0=omega0,
                    v0=v0[i],
                    nu0=nu0,
                    lambda_guess=lambda_guess,
                    rest_rate=float(theory.rest_collision_rate(v0[i], dim)),
                )
            )
        except analysis.Unmeasurable as exc:
            keys = ("j_prime_0_fit", "lambda_eta", "eta_star_fit", "eta_star", "eta_star_thermostat")
            out.append(dict.fromkeys(keys, np.nan))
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


@pytree
class FluxSums:
    """The accumulated sums of one flux (float64; leading axis: replicas, or the jackknife subsets once pooled
    with ``_subsets``), as ``correlations.Collective`` and ``correlations.Origins`` define them: C, SA, SB and S0 of
    the flux, the lag weights W and the origin weight SW, the speed histogram H of the origins with its weight HW
    (None in the time blocks' sums, ``block_sums``) and, with a self part (``correlations.SelfPart``), C1, W1
    and T1 (None without)."""

    C: np.ndarray
    W: np.ndarray
    SA: np.ndarray
    SB: np.ndarray
    SW: np.ndarray
    S0: np.ndarray
    H: np.ndarray | None = None
    HW: np.ndarray | None = None
    C1: np.ndarray | None = None
    W1: np.ndarray | None = None
    T1: np.ndarray | None = None


@pytree
class Correlation:
    """A flux correlation (``correlation``) over the leading axes of its sums: J(t) at the lags ``j``, its
    equal-time self part ``j1_0`` and, if measured, the self part at the lag bins ``j1`` with their mean lags
    ``j1_lag``."""

    j: np.ndarray
    j1_0: np.ndarray
    j1: np.ndarray | None = None
    j1_lag: np.ndarray | None = None


@dataclass(frozen=True)
class BlockSums:
    """The lag-0 sums of every flux (by flux name) and v0_st over the jackknife subsets of the time blocks of
    a run with decorrelated origins (``block_sums``)."""

    sums: dict[str, FluxSums]
    v0: np.ndarray


@dataclass(frozen=True)
class Prepared:
    """What every flux analysis of one parameter point needs (``prepare``): the scene and its correlation
    observable, alpha and omega0, v0_st, T_st and a2 over the jackknife subsets (all replicas, then each left
    out), psi at the bin centres per subset, the pooled sums per flux name (``sums``; per replica:
    ``per_rep``), the time blocks' sums of decorrelated origins (None otherwise), the particles the self part
    follows, the fraction of particles faster than the last bin, the warnings so far and the distribution
    (Fig. 1 of the seed paper, JSON-ready)."""

    scene: Scene
    obs: FluxCorrelation
    alpha: float
    omega0: float
    v0: np.ndarray
    temperature: np.ndarray
    a2: np.ndarray
    psi_b: np.ndarray
    sums: dict[str, FluxSums]
    per_rep: dict[str, FluxSums]
    blocks: BlockSums | None
    n_self: int
    fast_fraction: float
    warnings: list[str]
    distribution: dict


@partial(jax.jit, static_argnums=4)
def _contract_ring(o_a, o_b, o_w, o_k, lags: int):
    """``FluxCorrelation.contract`` per replica, compiled (traced op by op, it took 0.1 s at every error check)."""
    return jax.vmap(lambda a, b, w, k: FluxCorrelation.contract(a, b, w, k, lags))(o_a, o_b, o_w, o_k)


def flux_sums(carry, obs: FluxCorrelation, flux: Flux) -> FluxSums:
    """The accumulated sums of ``flux`` per replica (R, ...), with the origins still in the ring contracted
    as the fold would have."""
    i = obs.index(flux)
    part, o = carry.collective[i], carry.origins
    ring = _contract_ring(part.o_a, part.o_b, o.w, o.k, obs.lags)
    own = {} if carry.own is None else {"C1": carry.own_fluxes[i].C1, "W1": carry.own.W1, "T1": carry.own.T1}
    sums = FluxSums(
        C=part.C + np.asarray(ring[0]),
        W=o.W + np.asarray(ring[1]),
        SA=part.SA + np.asarray(ring[2]),
        SB=part.SB,
        SW=o.SW,
        S0=part.S0,
        H=carry.H,
        HW=carry.HW,
        **own,
    )
    return jax.tree.map(lambda v: np.asarray(v, np.float64), sums)


def block_sums(carry, obs: FluxCorrelation, stat: AverageBlocks, stat_blocks: int) -> BlockSums | None:
    """For decorrelated origins, the lag-0 sums of every flux and v0_st over the jackknife subsets of the
    time blocks (``correlations.EqualTimeBlocks``: the whole ensemble in each block, all blocks, then each
    filled block left out), the sums as ``flux_sums``' at one lag and v0 (B + 1,); None for natural origins
    or fewer than two filled blocks. v0_st per subset needs the stationary blocks
    to nest in the correlation's (full-sample v0_st otherwise)."""
    blocks = carry.blocks
    if blocks is None:
        return None
    sw = np.asarray(blocks.SW, np.float64).sum(0)
    filled = sw > 0
    if filled.sum() < 2:
        return None
    pooled = lambda x: _subsets(np.asarray(x, np.float64).sum(0)[filled])  # noqa: E731
    sw = pooled(blocks.SW)
    sums = {
        fl.name: FluxSums(
            C=pooled(c0)[:, None], W=sw[:, None], SA=pooled(sa0)[:, None], SB=pooled(sb), SW=sw, S0=pooled(s0)
        )
        for fl, (c0, sa0, sb, s0) in zip(obs.fluxes, blocks.parts, strict=True)
    }
    if stat_blocks % obs.blocks:
        temperature = np.full(sw.shape, stat.temperature.sum() / stat.duration.sum())
    else:
        coarse = lambda x: x.reshape(x.shape[0], obs.blocks, -1).sum(-1)  # noqa: E731
        temperature = pooled(coarse(stat.temperature)) / pooled(coarse(stat.duration))
    return BlockSums(sums=sums, v0=np.sqrt(2 * temperature))


def correlation(s: FluxSums, weights, coef, coef_own, n: int, n_self: int, n_comp: int) -> Correlation:
    """A flux correlation (1/N) <A(t) sum_j Phi(c_j(0))> / n_comp from pooled sums ``s`` (leading axes:
    subsets or replicas), for the modified flux Phi = sum_f weights[..., b, f] b_f at the bin centres and
    the A side ``coef`` (...) times the collective features: at the lags, its equal-time self part
    (``coef_own`` (..., H) on the self features) and, if measured, its self part at the lag bins
    (followed on ``n_self`` particles)."""
    coef, coef_own = np.asarray(coef), np.asarray(coef_own)
    with np.errstate(invalid="ignore", divide="ignore"):  # lags not reached yet (W = 0): NaN, reported as null
        cov = s.C / s.W[..., None, None] - np.einsum(
            "...kc,...bfc->...kbf", s.SA / s.W[..., None], s.SB / s.SW[..., None, None, None]
        )
    j = coef[..., None] * np.einsum("...kbf,...bf->...k", cov, weights) / (n * n_comp)
    j1_0 = np.einsum("...bhf,...bf,...h->...", s.S0, weights, coef_own) / (s.SW * n * n_comp)
    if s.C1 is None:
        return Correlation(j=j, j1_0=j1_0)
    with np.errstate(invalid="ignore", divide="ignore"):
        c1 = np.einsum("...kbhf,...bf,...h->...k", s.C1, weights, coef_own)
        return Correlation(j=j, j1_0=j1_0, j1=c1 / (s.W1 * n_self * n_comp), j1_lag=s.T1 / s.W1)


def prepare(run: Run, point: int = 0, start: float | None = None) -> Prepared:
    """What every flux analysis of one parameter point needs (``Prepared``), with the warnings of what the run
    cannot give. Raises ``analysis.Unmeasurable`` when it gives no correlation at all."""
    scene = run.scene
    obs = next(o for o in scene.observables if isinstance(o, FluxCorrelation))
    carry = jax.tree.map(lambda x: x[point], analysis.observable(run, FluxCorrelation))
    lo, hi = run.window[0][point], run.window[1][point]
    if np.any(np.asarray(carry.origins.overflow) > 0):
        raise analysis.Unmeasurable(
            "a decorrelated time origin was cut short by the next renewal (a sweep of so few particles outlasts "
            "the renewal interval): use more particles"
            if obs.renewed
            else "correlation ring overflow: raise FluxCorrelation.origins or per_fold"
        )
    if not np.all(np.asarray(carry.origins.SW) > 0):
        raise analysis.Unmeasurable(
            f"no decorrelated time origin yet: they are taken at the renewals, once per correlation window after "
            f"t = {lo:g}, and the run stopped at t = {run.time:g} before the first"
            if obs.renewed
            else f"no time origin of the correlations yet: the run stopped at t = {run.time:g}, before t = {lo:g}"
        )
    stat = jax.tree.map(lambda v: v[point], analysis.observable(run, StationaryAverages).blocks)
    blocks = next(o for o in scene.observables if isinstance(o, StationaryAverages)).blocks
    first = int(np.searchsorted(lo + (hi - lo) * np.arange(blocks) / blocks, lo if start is None else start))
    n, dim, reps = scene.particles, scene.dim, scene.replicas
    alpha, omega0 = float(run.params.alpha[point]), float(run.params.omega0[point])
    warnings = [] if reps >= 2 else ["one replica: the jackknife error bars are null (use 2 or more replicas)"]
    per_rep = {fl.name: flux_sums(carry, obs, fl) for fl in obs.fluxes}
    sums = {name: jax.tree.map(_subsets, d) for name, d in per_rep.items()}
    temperature = _subsets(stat.temperature[:, first:].sum(-1)) / _subsets(stat.duration[:, first:].sum(-1))
    v0 = np.sqrt(2 * temperature)  # (R + 1,)
    with np.errstate(invalid="ignore", divide="ignore"):  # no fold in the window yet: NaN (null)
        a2 = _subsets(stat.a2[:, first:].sum(-1)) / _subsets(stat.duration[:, first:].sum(-1))
    hist, hist_rep = next(iter(sums.values())), next(iter(per_rep.values()))

    dv = float(np.asarray(carry.dv)[0])
    edges_v = dv * np.arange(obs.bins + 1)
    centres_v = 0.5 * (edges_v[1:] + edges_v[:-1])
    # the speed density per shell (the last shell also holds the overflow: left out of the fit)
    frac = hist.H[:, :-1] / (hist.HW[:, None] * n)
    shells = distribution.shell_volume(edges_v[:-2], edges_v[1:-1], dim)
    dens, dens_rep = frac / shells, hist_rep.H[:, :-1] / (hist_rep.HW[:, None] * n) / shells
    if reps >= 2:
        dens_err = analysis.mean_sem(dens_rep, axis=0)[1]
    else:  # fit weights only: Poisson, as if the N particles of every time origin were independent samples
        dens_err = dens[0] / np.sqrt(np.maximum(frac[0] * n * float(np.asarray(carry.origins.count)[0]), 1))
    maxwellian = alpha == 1.0
    if maxwellian:
        # elastic: chi is the Maxwellian, psi = -2 exactly (Phi = 2 c_x c_y)
        psi_b = np.full((v0.size, obs.bins), -2.0)
        theta = None
    else:
        # the single-pass fit: the two-pass one (volumes=shells) removes a small-sample bias but its jackknife errors
        # are not yet shown to hold at large samples (docs/validation.md, "The fit's bias at small samples")
        theta = distribution.fit_log_chi(centres_v[:-1], dens, dens_err, jackknife=reps >= 2)[0]
        # the fitted form is -kappa c at c << 1/sqrt(q) (in units of v0_st): below the first bin no data
        # fix kappa, and on sparse histograms the parameters drift there along a nearly flat direction
        q = float(distribution.parameters(theta[0])[2])
        c_small = 1 / (v0[0] * np.sqrt(q)) if q > 0 else np.inf
        if c_small < centres_v[0] / v0[0]:
            warnings.append(
                f"distribution fit: its small-c regime (c < 1/sqrt(q) = {c_small:.3g}) lies below the first speed "
                f"bin (c = {centres_v[0] / v0[0]:.3g}), so kappa and the fit parameters are not determined by the "
                "data (the fitted curve over the bins, and psi there, are)"
            )
        g = np.asarray(distribution.fitted_log_derivative(theta, centres_v))  # d ln f / dv, (R + 1, bins)
        psi_b = v0[:, None] ** 2 * g / centres_v[None, :]
    # particles faster than the last speed bin are counted in it (the distribution fit leaves it out)
    fast = float(np.sum(carry.F) / (np.sum(carry.HW) * n))
    if fast > 0:
        warnings.append(
            f"a fraction {fast:.2g} of the particles (time-weighted) had speeds above the last speed bin, "
            f"c > {dv * obs.bins / v0[0]:.3g}: counted in that bin, which the distribution fit leaves out"
        )
    return Prepared(
        scene=scene,
        obs=obs,
        alpha=alpha,
        omega0=omega0,
        v0=v0,
        temperature=temperature,
        a2=a2,
        psi_b=psi_b,
        sums=sums,
        per_rep=per_rep,
        blocks=block_sums(carry, obs, stat, blocks),
        n_self=min(n, obs.self_particles),
        fast_fraction=fast,
        warnings=warnings,
        distribution=_distribution(dens, dens_rep, edges_v, v0, dim, omega0, theta, maxwellian, warnings),
    )


def _distribution(dens, dens_rep, edges_v, v0, dim, omega0, theta, maxwellian, warnings: list[str]) -> dict:
    """The distribution in units of v0_st (Fig. 1): chi, the numerical derivative of ln chi, the fit (a tail rate
    the data do not reach is null, its reason appended to ``warnings``)."""
    reps = dens_rep.shape[0]
    c_edges = edges_v[:-1] / v0[0]
    c = 0.5 * (c_edges[1:] + c_edges[:-1])
    chi = dens[0] * v0[0] ** dim
    chi_rep = dens_rep * v0[0] ** dim
    c_mid, dlog = distribution.log_derivative(c, chi)
    dlog_rep = distribution.log_derivative(c, chi_rep)[1]
    with np.errstate(invalid="ignore"):
        dlog_err = analysis.mean_sem(dlog_rep, axis=0)[1] if reps >= 2 else np.full_like(dlog, np.nan)
    out = {
        "c": c.tolist(),
        "chi": chi.tolist(),
        "c_derivative": c_mid.tolist(),
        # null where a bin or its neighbour is empty (the tail, with no particles to measure): expected, not a
        # failure, so not among the run's "values that could not be measured"
        "dlnchi": [_number(v) for v in dlog],
        "dlnchi_err": [_number(v) for v in dlog_err],
        "maxwellian": maxwellian,
    }
    if theta is not None:
        fit = v0[0] * np.asarray(distribution.fitted_log_derivative(theta[0], c * v0[0]))
        kappa = float(distribution.parameters(theta[0])[0])
        measured = np.flatnonzero(np.isfinite(dlog))
        c_max = float(c_mid[measured[-1]]) * v0[0] if measured.size else 0.0
        tail, reason = distribution.measured_tail_rate(theta[0], c_max)
        if reason:
            warnings.append(reason)
        out |= {
            "fit": fit.tolist(),
            "fit_params_velocity_units": [float(x) for x in distribution.parameters(theta[0])],
            "kappa": kappa * v0[0] ** 2,
            "tail_rate": None if tail is None else tail * v0[0],
            "tail_rate_derived": 2 * (2.0 if dim == 2 else math.pi) / (2 * omega0 / v0[0]),
        }
    return out


def replica_errors(ctx: Prepared, name: str, weights_fn) -> np.ndarray:
    """Standard errors of a flux correlation at the lags from the replica scatter, with the full-sample
    psi and v0 (the weights of the exponential fits). ``weights_fn(psi_b, v0) -> (weights, coef, coef_own)``."""
    if ctx.scene.replicas < 2:
        return np.full(ctx.obs.lags, np.nan)
    w, coef, coef_own = weights_fn(ctx.psi_b[0], ctx.v0[0])
    fl = next(f for f in ctx.obs.fluxes if f.name == name)
    n_comp = components(ctx.scene.dim, fl)
    per = correlation(ctx.per_rep[name], w, coef, coef_own, ctx.scene.particles, ctx.n_self, n_comp)
    return analysis.mean_sem(per.j, axis=0)[1]


def block_equal_time(ctx: Prepared, flux: Flux, weights_fns: dict, equal_time) -> dict:
    """``equal_time({kind: Correlation, ...}, sums, v0) -> {key: values}`` over the time-block subsets of a run
    with decorrelated origins (``block_sums``; full-sample psi), one correlation of ``flux`` per modified flux
    ``weights_fns[kind]``; their jackknife errors replace the replicas' for those keys ({} for natural
    origins)."""
    if ctx.blocks is None:
        return {}
    v0, sums = ctx.blocks.v0, ctx.blocks.sums[flux.name]
    n, n_comp = ctx.scene.particles, components(ctx.scene.dim, flux)
    corr = {kind: correlation(sums, *fn(ctx.psi_b[0], v0), n, ctx.n_self, n_comp) for kind, fn in weights_fns.items()}
    return equal_time(corr, sums, v0)


def jackknifed(values: dict, block_values: dict) -> dict:
    """{key: value, key_err: error} of the subsets' ``values`` (``_jackknife``), the errors of the keys in
    ``block_values`` from the time-block subsets instead (``block_equal_time``); non-finite ones null."""
    out = {}
    for key, x in values.items():
        m, e = _jackknife(x)
        if key in block_values:
            e = _jackknife(block_values[key])[1]
        out[key], out[f"{key}_err"] = _number(m), _number(e)
    return out


def shear_weights(psi_b, v0):
    """Phi_xy(c) = -Q(c) psi(c) (Eq. 2) on the feature Q(v): weight -psi / v0^2; the A side is Delta = Q(v)."""
    psi_b, v0 = np.asarray(psi_b), np.asarray(v0)
    return (-psi_b / v0[..., None] ** 2)[..., None], np.ones_like(v0), np.ones_like(v0)[..., None]


def measure(run: Run, point: int = 0, start: float | None = None) -> dict:
    """Green-Kubo shear viscosity of one parameter point of ``run``; see the module docstring.

    ``start``: discard the averages before this time (default: the window start). Time origins of the
    correlations are only taken after the window start of the run.
    """
    ctx = prepare(run, point, start)
    out = shear(ctx)
    return out | {
        "distribution": ctx.distribution,
        "fast_fraction": ctx.fast_fraction,
        "warnings": ctx.warnings + out.pop("warnings"),
    }


def shear(ctx: Prepared) -> dict:
    """The eta* part of ``measure`` from a ``prepare``d point."""
    scene, obs, v0 = ctx.scene, ctx.obs, ctx.v0
    n, dim = scene.particles, scene.dim
    alpha, omega0 = ctx.alpha, ctx.omega0
    n_comp = components(dim, SHEAR)
    corr = correlation(ctx.sums[SHEAR.name], *shear_weights(ctx.psi_b, v0), n, ctx.n_self, n_comp)
    t = np.arange(obs.lags) * obs.lag_time
    # J'(t) errors for the fit weights: replica scatter with the full-sample psi
    jp_err = replica_errors(ctx, SHEAR.name, shear_weights)
    temperature = ctx.temperature
    nu0 = theory.nu0(dim)
    lam_s = float(theory.shear_decay_rate(alpha, dim))
    gk, warnings = _green_kubo(t, corr.j, jp_err, omega0=omega0, v0=v0, nu0=nu0, lambda_guess=lam_s, dim=dim)
    lam = gk[0]["lambda_eta"]
    if lam > 0 and greenkubo.CUTOFF / lam > t[-1]:
        warnings.append(
            f"the direct integral ends at the end of the lag window, t = {t[-1]:.3g} < {greenkubo.CUTOFF:g} / lambda "
            f"= {greenkubo.CUTOFF / lam:.3g}; the rest is the fitted exponential tail"
        )
    stack = lambda key: np.array([g[key] for g in gk])  # noqa: E731

    def equal_time(c, sums, v0):
        # J'(0) and J1(0), and the exact J1(0) = v0_st^2 / 2, with the error of the difference
        j0, j1 = c["eta"].j[:, 0], c["eta"].j1_0
        return {"j_prime_0": j0, "j1_0": j1, "j1_0_deviation": j1 - v0**2 / 2, "j2_0": j0 - j1}

    val = jackknifed(
        {
            "v0": v0,
            "temperature": temperature,
            "zeta0": 2 * omega0 / v0,
            **equal_time({"eta": corr}, ctx.sums[SHEAR.name], v0),
            "j_prime_0_fit": stack("j_prime_0_fit"),
            "lambda_eta": stack("lambda_eta"),
            "eta_star_fit": stack("eta_star_fit"),
            "eta_star": stack("eta_star"),
            "eta_star_thermostat": stack("eta_star_thermostat"),
        },
        block_equal_time(ctx, SHEAR, {"eta": shear_weights}, equal_time),
    )
    out = {
        "alpha": alpha,
        "omega0": omega0,
        **val,
        "eta_star_sonine": float(theory.eta_star(alpha, dim)),
        "eta_star_modified_sonine": float(theory.eta_star(alpha, dim, kind="modified")),
        "lambda_eta_sonine": lam_s,
        "fit_window": greenkubo.FIT_WINDOW / lam_s,
        "times": t.tolist(),
        "j_prime": corr.j[0].tolist(),
        "j_prime_err": jp_err.tolist(),
        "warnings": warnings,
    }
    if corr.j1 is not None:
        j1, j1_err = _jackknife(corr.j1)
        ok = np.isfinite(j1)
        out |= {"j1_times": corr.j1_lag[0][ok].tolist(), "j1": j1[ok].tolist(), "j1_err": j1_err[ok].tolist()}
    return out
