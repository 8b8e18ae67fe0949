"""The per-backend routes of the engine (``_host.cpu_kernels``): the accelerator route, which a GPU takes,
forced on this CPU, must drop the CPU tricks and give the same physics."""

import math
import re
from functools import partial

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxdsmc as jd
from jaxdsmc import _host, analysis, dynamics

SCENE = jd.Scene(dim=2, particles=1000, replicas=8, streaming=True, observables=(jd.StationaryAverages(),))


def _conditionals(route, monkeypatch) -> int:
    monkeypatch.setenv("JAXDSMC_KERNELS", route)
    scene = SCENE.replace(replicas=1)
    state = dynamics.init(scene, jax.random.key(0))
    jaxpr = jax.make_jaxpr(partial(dynamics.sweep, scene))(jax.random.key(1), state, jd.Params(0.8, 0.3))
    return len(re.findall(r"\bcond\[", str(jaxpr)))


def test_routes_differ_in_the_conditional(monkeypatch):
    assert _host.cpu_kernels()  # this machine: a CPU, so "auto" takes the CPU route
    assert _conditionals("cpu", monkeypatch) >= 1
    assert _conditionals("accelerator", monkeypatch) == 0


def test_particle_sum_routes(monkeypatch):
    x = jax.random.normal(jax.random.key(2), (10_000, 2), jnp.float32) + 3
    exact = np.sum(np.asarray(x, np.float64), axis=0)
    monkeypatch.setenv("JAXDSMC_KERNELS", "accelerator")
    np.testing.assert_allclose(dynamics.particle_sum(x), exact, rtol=1e-12)
    monkeypatch.setenv("JAXDSMC_KERNELS", "cpu")
    # float32 blocks of 128: each block sum within 128 eps32 of its |x| total
    bound = 128 * np.finfo(np.float32).eps * np.sum(np.abs(np.asarray(x, np.float64)), axis=0)
    assert np.all(np.abs(np.asarray(dynamics.particle_sum(x)) - exact) <= bound)


def test_bad_route_is_one_clear_error(monkeypatch):
    monkeypatch.setenv("JAXDSMC_KERNELS", "gpu")
    with pytest.raises(ValueError, match="JAXDSMC_KERNELS must be one of auto, cpu, accelerator"):
        _host.cpu_kernels()


def test_accelerator_route_same_statistics(monkeypatch):
    """Independent runs (seeds 1 and 2) of the two routes: T_st, a2 and the collision rate agree within
    4 combined standard errors."""
    stats = {}
    for route, seed in (("cpu", 1), ("accelerator", 2)):
        monkeypatch.setenv("JAXDSMC_KERNELS", route)
        run = jd.simulate(SCENE, jd.Params(alpha=0.7, omega0=0.32), time=150.0, seed=seed, progress=False)
        stats[route] = analysis.stationary(run, 20.0)
    for key in ("temperature", "a2", "collision_rate"):
        (m1, e1), (m2, e2) = (
            np.asarray(getattr(stats[r], key), float).reshape(2, -1)[:, 0] for r in ("cpu", "accelerator")
        )
        assert abs(m1 - m2) < 4 * math.hypot(e1, e2), (key, m1, e1, m2, e2)
