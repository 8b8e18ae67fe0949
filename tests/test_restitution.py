"""Restitution laws: the constant law compiles nothing of g_n, the exponential law has its limits, its
energy loss and the Maxwellian cooling rate it implies, and it refuses the steady representation."""

import jax
import numpy as np
import pytest
from test_dynamics import _primitives

import jaxdsmc as jd
from jaxdsmc import dynamics, restitution


def _step(law, **params):
    scene = jd.Scene(particles=400, pairs=200, dtype="float64", restitution=law)
    state = jd.init(scene, jax.random.key(3))
    return state, *jd.step(scene, jax.random.key(4), state, jd.Params(**params))


def test_constant_law_compiles_nothing_of_the_law():
    def prims(law):
        scene = jd.Scene(particles=64, restitution=law)
        state = jd.init(scene, jax.random.key(0))
        jaxpr = jax.make_jaxpr(lambda s, p: dynamics.sweep(scene, jax.random.key(1), s, p))(state, jd.Params(0.5))
        return _primitives(jaxpr.jaxpr)

    assert "exp" not in prims(restitution.Constant())
    assert "exp" in prims(restitution.Exponential())


def test_exponential_law_limits_and_energy_loss():
    """g_c -> 0 is the constant law alpha_inf, g_c -> inf the elastic one; in between every collision
    loses (1 - alpha(g_n)^2)/4 g_n^2 and conserves momentum."""
    exp_law = restitution.Exponential()
    for g_c, alpha in ((1e-300, 0.4), (1e300, 1.0)):
        _, a, _ = _step(exp_law, alpha=0.4, g_c=g_c)
        _, b, _ = _step(restitution.Constant(), alpha=alpha)
        np.testing.assert_allclose(a.velocities, b.velocities, rtol=0, atol=1e-14)
    state, new, info = _step(exp_law, alpha=0.4, g_c=0.7)
    _, const, _ = _step(restitution.Constant(), alpha=0.4)
    v0, v1 = np.asarray(state.velocities), np.asarray(new.velocities)
    np.testing.assert_allclose(v1.sum(0), v0.sum(0), atol=1e-12)
    np.testing.assert_allclose(0.5 * np.sum(v0**2) - 0.5 * np.sum(v1**2), float(info.energy_loss), rtol=1e-10)
    # per collided pair: the normal component of g' is -alpha(g_n) g_n, with s along delta (2D)
    moved = np.flatnonzero(np.any(v1 != v0, axis=1))
    assert moved.size > 20 and np.array_equal(moved, np.flatnonzero(np.any(np.asarray(const.velocities) != v0, axis=1)))
    dv = v1 - v0
    momentum_pairs = {}
    for i in moved:  # partner: the other moved particle with the opposite change
        j = next(j for j in moved if j != i and np.allclose(dv[j], -dv[i], atol=1e-13))
        momentum_pairs[min(i, j)] = max(i, j)
    for i, j in momentum_pairs.items():
        s = dv[j] / np.linalg.norm(dv[j])
        g_n, g_n_after = abs(np.dot(v0[i] - v0[j], s)), abs(np.dot(v1[i] - v1[j], s))
        alpha = 0.4 + 0.6 * np.exp(-g_n / 0.7)
        np.testing.assert_allclose(g_n_after, alpha * g_n, rtol=1e-9)


def _maxwell_cooling_rate_2d(law_alpha, temperature):
    """-dT/dt at a Maxwellian (d = 2, l = 1): (1/2) E_g [ int ds Theta(s.g) (s.g) (1 - alpha(s.g)^2)/4 (s.g)^2 ]
    over the relative velocity g of a pair (Rayleigh with sigma^2 = 2 T), by quadrature."""
    sigma2 = 2 * temperature
    g = np.linspace(0, 14 * np.sqrt(sigma2), 1501)[1:]
    th = np.linspace(-np.pi / 2, np.pi / 2, 801)
    gn = g[:, None] * np.cos(th)[None, :]
    inner = np.trapezoid(gn**3 * (1 - law_alpha(gn) ** 2) / 4, th, axis=1)
    return 0.5 * np.trapezoid(inner * g / sigma2 * np.exp(-(g**2) / (2 * sigma2)), g)


def test_exponential_law_maxwellian_cooling_rate():
    """The temperature lost over 0 <= t <= 0.5 from a Maxwellian at T = 1/2 against the integral of the
    Maxwellian cooling rate of the law (quadrature) at the measured T(t), within 4 standard errors. The gas
    stays Maxwellian to first order over these 1.2 collisions per particle (a2 reaches about -0.005, which
    changes the rate by 3 a2/16 ~ 0.1%, under the 0.6% error). The constant law's exact value
    sqrt(pi) (1 - alpha^2) T^(3/2) checks the quadrature."""
    np.testing.assert_allclose(
        _maxwell_cooling_rate_2d(lambda gn: 0.5 + 0 * gn, 0.5), np.sqrt(np.pi) * 0.75 * 0.5**1.5, rtol=1e-5
    )
    alpha_inf, g_c = 0.5, 1.0
    law = lambda gn: alpha_inf + (1 - alpha_inf) * np.exp(-gn / g_c)  # noqa: E731
    t_grid = np.linspace(0.3, 0.5, 11)
    rates = np.array([_maxwell_cooling_rate_2d(law, t) for t in t_grid])
    scene = jd.Scene(
        particles=4000, replicas=16, restitution=restitution.Exponential(), observables=(jd.TemperatureTrace(26),)
    )
    run = jd.simulate(scene, jd.Params(alpha=alpha_inf, g_c=g_c), time=0.5, seed=3, progress=False)
    times, temps = jd.analysis.temperature_trace(run)
    temps = temps[0]
    predicted = np.trapezoid(np.interp(temps, t_grid, rates), times, axis=1)
    m, e = jd.analysis.mean_sem((temps[:, 0] - temps[:, -1]) / predicted)
    assert abs(m - 1) < 4 * e and e < 0.01, (m, e)


def test_streaming_refuses_a_law_without_steady_representation():
    with pytest.raises(ValueError, match="no steady representation"):
        jd.Scene(streaming=True, restitution=restitution.Exponential())
    with pytest.raises(ValueError, match="g_c must be"):
        jd.Params(alpha=0.5, g_c=0.0)
    with pytest.raises(ValueError, match="law must be one of"):
        restitution.law("viscoelastic")
