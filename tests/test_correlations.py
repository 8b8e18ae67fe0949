"""The correlation bookkeeping against a brute-force evaluation of its definition on a recorded trajectory."""

import functools
import math

import jax
import numpy as np
import pytest

import jaxdsmc as jd
from jaxdsmc import dynamics
from jaxdsmc.correlations import HEAT, SHEAR, FluxCorrelation
from jaxdsmc.viscosity import flux_sums


def _run_recorded(scene, params, sweeps, start, seed=0):
    state = jd.init(scene, jax.random.key(seed), window=jd.ObservationWindow(start=start, end=math.inf, speed=1.0))
    events = [(0.0, np.asarray(state.velocities, np.float64), 0.0)]  # (time, stored u, fold time of u's units)
    folds = []  # (time, folded velocities, vmax2, processed candidates per step so far)
    base = jax.random.key(seed + 1)
    draw = jax.jit(functools.partial(dynamics.draw, scene))
    collide = jax.jit(functools.partial(dynamics.collide, scene))
    fold = jax.jit(functools.partial(dynamics.fold, scene))
    for s in range(sweeps):
        key = jax.random.fold_in(base, s)
        for j in range(scene.steps_per_fold):
            draws = draw(key, np.uint32(j))
            fold_time = float(state.fold_time)
            state, info = collide(state, draws, params)
            events.append((float(info.collision_time), np.asarray(state.velocities, np.float64), fold_time))
        state = fold(state, params)
        events.append((float(state.time), np.asarray(state.velocities, np.float64), float(state.time)))
        k_eff = float(state.candidates) / int(state.steps)
        folds.append((float(state.time), np.asarray(state.velocities, np.float64), float(state.vmax2), k_eff))
    return state, events, folds


def _flux(events, omega0, flux):
    """t -> A(t) = sum_i a(v_i(t)) of the real velocities at time t, from the recorded events."""
    times = np.array([e[0] for e in events])
    sums = np.stack([np.asarray(flux.flux(u)).sum(0) for _, u, _ in events])
    folds = np.array([e[2] for e in events])

    def at(t):
        i = np.searchsorted(times, t, side="right") - 1
        return np.exp(flux.degree * omega0 * (t - folds[i])) * sums[i]

    return at


def _per_bin(x, bins, nbins):
    out = np.zeros((nbins,) + x.shape[1:])
    np.add.at(out, bins, x)
    return out


@pytest.mark.parametrize("dim", [2, 3])
def test_binned_correlations_match_their_definition(dim):
    """Every sum of the shear and heat correlations (collective C, SA, SB, the histogram, the equal-time
    self sums S0 and the self part C1) against its definition evaluated on the recorded trajectory."""
    obs = FluxCorrelation(
        fluxes=(SHEAR, HEAT),
        lags=25,
        lag_time=0.05,
        bins=12,
        max_speed=5.0,
        origins=40,
        per_fold=10,
        self_every=1,
        self_origins=40,
        self_lags=10,
    )
    scene = jd.Scene(
        dim=dim, particles=64, pairs=8, steps_per_fold=5, streaming=True, dtype="float64", observables=(obs,)
    )
    params = jd.Params(alpha=0.7, omega0=0.3)
    start = 0.4
    state, events, folds = _run_recorded(scene, params, sweeps=60, start=start)
    acc = jax.device_get(state.observables[0])
    assert int(acc.origins.overflow) == 0
    n, omega0, dv = scene.particles, 0.3, 5.0 / 12
    t_last = folds[-1][0]
    width = obs.window / obs.self_lags
    origins = []
    for t_f, u, vmax2, k_eff in folds:
        if t_f < start:
            continue
        dtau = 2 * k_eff / (n * scene.beta * 2 * math.sqrt(vmax2))
        hold = math.log1p(omega0 * dtau / 2) / omega0
        bins = np.clip(np.floor(np.sqrt((u * u).sum(1)) / dv).astype(int), 0, obs.bins - 1)
        origins.append((t_f, hold, bins, u))  # at the fold instant, weighted by the holding time
    h_ref = sum(_per_bin(np.full(n, w), bins, obs.bins) for _, w, bins, _ in origins)
    np.testing.assert_allclose(acc.H, h_ref, rtol=1e-12)
    for flux in (SHEAR, HEAT):
        i = obs.index(flux)
        sums = flux_sums(jax.tree.map(lambda x: np.asarray(x)[None], acc), obs, flux)
        sums = jax.tree.map(lambda v: v[0], sums)
        c_ref, w_ref = np.zeros_like(sums.C), np.zeros_like(sums.W)
        sa_ref, sb_ref, s0_ref = np.zeros_like(sums.SA), np.zeros_like(sums.SB), np.zeros_like(sums.S0)
        c1_ref, w1_ref = np.zeros_like(sums.C1), np.zeros_like(sums.W1)
        flux_at = _flux(events, omega0, flux)
        for t_o, w, bins, u0 in origins:
            b = _per_bin(np.asarray(flux.origin(u0)), bins, obs.bins)  # (bins, F, comp)
            sb_ref += w * b
            s0_ref += w * _per_bin(np.einsum("nhc,nfc->nhf", flux.own(u0), flux.origin(u0)), bins, obs.bins)
            for k in range(obs.lags):
                t = t_o + k * obs.lag_time
                if t <= t_last and t_o < t_last:  # read at the folds after the origin's own
                    a = flux_at(t)
                    c_ref[k] += w * np.einsum("bfc,c->bf", b, a)
                    sa_ref[k] += w * a
                    w_ref[k] += w
            # the self part at the folds after the origin, in lag bins of width window / self_lags
            for t_f, u, _, _ in folds:
                lag = t_f - t_o
                if 0 < lag < obs.window:
                    x = np.einsum("nhc,nfc->nhf", flux.own(u), flux.origin(u0))
                    row = int(lag // width)
                    c1_ref[row] += w * _per_bin(x, bins, obs.bins)
                    w1_ref[row] += w
        tiny = lambda x: 1e-12 * np.abs(x).max()  # noqa: E731
        np.testing.assert_allclose(sums.W, w_ref, rtol=1e-12)
        np.testing.assert_allclose(sums.C, c_ref, rtol=1e-9, atol=tiny(c_ref))
        np.testing.assert_allclose(sums.SA, sa_ref, rtol=1e-9, atol=tiny(sa_ref))
        np.testing.assert_allclose(sums.SB, sb_ref, rtol=1e-9, atol=tiny(sb_ref))
        np.testing.assert_allclose(sums.S0, s0_ref, rtol=1e-9, atol=tiny(s0_ref))
        np.testing.assert_allclose(sums.W1, w1_ref, rtol=1e-12)
        np.testing.assert_allclose(sums.C1, c1_ref, rtol=1e-9, atol=tiny(c1_ref))
        assert w_ref[-1] > 0 and np.count_nonzero(w1_ref) > 5 and i == (flux is HEAT)


def test_short_time_decay_is_the_exact_initial_rate():
    """Elastic spheres (N = 500, 16 replicas, K = 50 candidates per step, t = 300, seed 5): the reversible
    dynamics makes J'(t) completely monotone with the exact initial rate lambda_S (the first-Sonine rate), so
    J'(h)/J'(0) >= exp(-lambda_S h) and, at h = 0.05, equal to it within its curvature (about 0.1% here).
    Measured within 3 standard errors (scatter of the replicas' ratios). Time origins placed d tau / 4 after
    the fold (the former rule) read every lag late and gave a ratio 0.8% low here (about -8 standard errors)."""
    from jaxdsmc import experiments, theory, viscosity

    scene = experiments.viscosity_scene(jd.Scene(dim=3, particles=500, replicas=16, pairs=50))
    run = jd.simulate(scene, jd.Params(alpha=1.0, omega0=0.0), time=300.0, seed=5, progress=False)
    ctx = viscosity.prepare(run)
    weights = viscosity.shear_weights(ctx.psi_b[0], ctx.v0[0])
    n_comp = viscosity.components(3, SHEAR)
    j = viscosity.correlation(ctx.per_rep[SHEAR.name], *weights, 500, ctx.n_self, n_comp).j  # (R, lags)
    h = ctx.obs.lag_time
    ratio, err = jd.analysis.mean_sem(j[:, 1] / j[:, 0])
    exact = math.exp(-float(theory.shear_decay_rate(1.0, 3)) * h)
    print(f"J'(h)/J'(0) = {ratio:.5f} +- {err:.5f}, exp(-lambda_S h) = {exact:.5f}")
    assert abs(ratio - exact) < 3 * err and err < 0.002, (ratio, err, exact)
