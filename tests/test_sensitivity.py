"""Derivatives through the engine: forward and reverse mode agree; the estimators of jaxdsmc.sensitivity."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxdsmc as jd
from jaxdsmc import dynamics, restitution, sensitivity


@pytest.mark.parametrize("law", ["constant", pytest.param("exponential", marks=pytest.mark.slow)])
def test_forward_and_reverse_mode_agree_on_a_short_horizon(law):
    """jax.jacfwd (jvp) and jax.jacrev (vjp, sweeps rematerialised with jax.checkpoint) of the final
    temperature, the time reached and the log-probability of the decisions, float64, to 1e-8."""
    streaming = law == "constant"
    scene = jd.Scene(particles=64, streaming=streaming, score=True, dtype="float64", restitution=restitution.law(law))
    state0 = jd.init(scene, jax.random.key(0))

    def f(theta):
        params = jd.Params(alpha=theta[0], omega0=theta[1] if streaming else 0.0, g_c=theta[2])
        sweep = jax.checkpoint(
            lambda st, k: (jd.sweep(scene, jax.random.fold_in(jax.random.key(1), k), st, params)[0], None)
        )
        st, _ = jax.lax.scan(sweep, state0, jnp.arange(3))
        return jnp.stack([dynamics.temperature(scene, st, params.omega0), st.log_prob, st.time])

    theta = jnp.array([0.6, 0.3, 0.8])
    fwd, rev = jax.jacfwd(f)(theta), jax.jacrev(f)(theta)
    assert np.all(np.isfinite(fwd)) and np.abs(fwd[:2, 0]).min() > 1e-3  # alpha moves T and the score
    if law == "exponential":
        assert np.abs(fwd[:2, 2]).min() > 1e-4  # and so does g_c
    # the score does not depend on omega0 (scale-invariant decisions): exactly 0 up to round-off
    np.testing.assert_allclose(rev, fwd, rtol=1e-8, atol=1e-12 * np.abs(fwd).max())


def _identity(alpha, windows, replicas, seed):
    """omega0 dT_st/domega0 / T_st and dzeta0/domega0 at each alpha (omega0 = zeta0_Sonine/2), in one run
    with windows of 8/omega0 after a transient of 5/omega0."""
    alpha = np.asarray(alpha, float)
    omega0 = np.asarray(jd.theory.zeta0(alpha, 2)) / 2
    start = 5 / omega0
    sr = sensitivity.simulate(
        jd.Scene(particles=100, replicas=replicas, streaming=True),
        jd.Params(alpha=alpha, omega0=omega0),
        wrt=("omega0",),
        time=float(np.max(start + windows * 8 / omega0)) + 1,
        window=(start, np.inf),
        observable=sensitivity.Windows(window=8.0, slice=1.0),
        progress=False,
        seed=seed,
    )
    out = []
    for p in range(alpha.size):
        values, terms, count = sensitivity.window_terms(sr, p)
        assert count.min() >= windows - 1
        ratio = sensitivity.jackknife(lambda t, d, p=p: omega0[p] * d / t, values[:, 0], terms[:, 0, 0])
        out.append((ratio, sensitivity.stationary_derivatives(sr, p)["zeta0"]["omega0"]))
    return out


def _check_identity(results):
    for (ratio, err), (dzeta, dzeta_err) in results:
        assert abs(ratio - 2) < 4 * err and err < 0.05, (ratio, err)
        assert abs(dzeta) < 4 * dzeta_err and dzeta_err < 0.05, (dzeta, dzeta_err)


def test_stationary_identity_omega0_dT_domega0_equals_2T():
    """Exact (physics.md): T_st = 2 omega0^2 / zeta0(alpha)^2, so omega0 dT_st/domega0 / T_st = 2 and
    dzeta0/domega0 = 0 (zeta0 of Eq. 10), within 4 standard errors (alpha = 0.6 here, 0.9 in the slow suite).
    Windows of 8/omega0 leave a truncation bias of about 0.001 (benchmarks/sensitivity_window.py), far below
    the errors (about 0.02)."""
    _check_identity(_identity([0.6], windows=10, replicas=16, seed=3))


@pytest.mark.slow
def test_stationary_identity_at_two_alphas():
    _check_identity(_identity([0.6, 0.9], windows=40, replicas=32, seed=4))


def test_free_cooling_maxwellian_short_time_slope():
    """From a Maxwellian at T(0) = 1/2, dT/dt(0) = -zeta_M T(0) with zeta_M = nu0 ((d+2)/(4d)) (1 - alpha^2)
    v0 (physics.md), so dT(t)/dalpha = 2 alpha sqrt(pi) T(0)^(3/2) t + O(t^2) (d = 2). A straight-line fit of
    dT(t)/dalpha / t over 0 < t <= 0.2 per replica gives the slope, within 4 standard errors (the O(t^2)
    remainder of the fit, with zeta_M t <= 0.16, is about 1%, below the error)."""
    scene = jd.Scene(particles=200, replicas=64)
    sr = sensitivity.simulate(
        scene, jd.Params(alpha=0.6), wrt=("alpha",), time=0.2, observable=sensitivity.Trace(points=11), progress=False
    )
    rec, tan = sr.records, sr.tangents
    terms = sensitivity.score_terms(rec["temperature"][0], tan["temperature"][0], tan["trace_log_prob"][0])[:, 0]
    times = np.linspace(0, 0.2, 11)[1:]
    slope = np.polyfit(times, (terms[:, 1:] / times).T, 1)[-1]
    m, e = jd.analysis.mean_sem(slope)
    exact = 2 * 0.6 * np.sqrt(np.pi) * 0.5**1.5
    assert abs(m - exact) < 4 * e and e < 0.05 * exact, (m, e, exact)
