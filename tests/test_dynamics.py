"""The engine: one step, rates, relaxation, reproducibility, compiled structure, gradients."""

import dataclasses

import jax
import jax.extend
import jax.numpy as jnp
import numpy as np
import pytest

import jaxdsmc as jd
from jaxdsmc import dynamics


def _primitives(jaxpr) -> set[str]:
    names = set()
    for eqn in jaxpr.eqns:
        names.add(eqn.primitive.name)
        for p in eqn.params.values():
            for sub in p if isinstance(p, (list, tuple)) else [p]:
                if isinstance(sub, jax.extend.core.ClosedJaxpr):
                    names |= _primitives(sub.jaxpr)
                elif isinstance(sub, jax.extend.core.Jaxpr):
                    names |= _primitives(sub)
    return names


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("alpha", [0.6, 1.0])
def test_one_step_conserves_momentum_and_loses_the_collisional_energy(dim, alpha):
    scene = jd.Scene(dim=dim, particles=1000, pairs=500, dtype="float64")
    state = jd.init(scene, jax.random.key(3))
    params = jd.Params(alpha=alpha)
    new, info = jd.step(scene, jax.random.key(4), state, params)
    p0 = np.sum(np.asarray(state.velocities), axis=0)
    p1 = np.sum(np.asarray(new.velocities), axis=0)
    np.testing.assert_allclose(p1, p0, atol=1e-12)
    assert int(info.accepted) > 50
    e0 = 0.5 * np.sum(np.asarray(state.velocities) ** 2)
    e1 = 0.5 * np.sum(np.asarray(new.velocities) ** 2)
    # info.energy_loss is the sum over accepted pairs of (1 - alpha^2)/4 (s.g)^2
    np.testing.assert_allclose(e0 - e1, float(info.energy_loss), rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(float(new.energy), 2 * e1, rtol=1e-12)
    if alpha == 1.0:
        assert abs(e0 - e1) < 1e-10 * e0


def test_step_respects_the_majorant():
    scene = jd.Scene(particles=500)
    state = jd.init(scene, jax.random.key(0))
    for k in range(20):
        state, info = jd.step(scene, jax.random.key(k), state, jd.Params(alpha=0.2))
        assert int(info.violations) == 0
        speeds2 = np.sum(np.asarray(state.velocities, np.float64) ** 2, axis=1)
        assert speeds2.max() <= float(state.vmax2) * (1 + 1e-6)


def test_a_bound_below_the_fastest_speed_is_detected_and_raised():
    """A state whose vmax2 is 0.05 of the largest squared speed (a bound that round-off could never break this
    far): the pairs with |g| > g_max are counted as violations (16 in these 20 steps) and the bound ends at the
    largest speed (raised by the violations and by the accepted pairs' outgoing speeds)."""
    scene = jd.Scene(particles=500)
    state = jd.init(scene, jax.random.key(0))
    top = float(np.max(np.sum(np.asarray(state.velocities, np.float64) ** 2, axis=1)))
    state = dataclasses.replace(state, vmax2=jnp.asarray(0.05 * top, state.vmax2.dtype))
    violations = 0
    for k in range(20):
        state, info = jd.step(scene, jax.random.key(k), state, jd.Params(alpha=0.6))
        violations += int(info.violations)
    assert violations >= 10 and int(state.violations) == violations
    speeds2 = np.sum(np.asarray(state.velocities, np.float64) ** 2, axis=1)
    assert speeds2.max() <= float(state.vmax2) * (1 + 1e-6)  # a bound again, as in every normal step


@pytest.mark.parametrize("dim", [2, 3])
def test_collision_frequency_is_beta_mean_relative_speed(dim):
    """Elastic Maxwellian gas: each particle collides at beta <|g|> (l = 1), within 4 standard errors.

    <|g|> over the pairs of N particles with zero momentum at temperature T is that of a Maxwellian at
    2 T N / (N - 1): sqrt(pi T') (d = 2), 4 sqrt(T' / pi) (d = 3) with T' = T N/(N-1).
    """
    n = 2000
    scene = jd.Scene(dim=dim, particles=n, replicas=8, observables=(jd.StationaryAverages(),))
    run = jd.simulate(scene, jd.Params(alpha=1.0), time=8.0, seed=1, progress=False)
    rate, err = (float(x[0]) for x in jd.analysis.stationary(run).collision_rate)
    t = 0.5 * n / (n - 1)
    expected = 2 * np.sqrt(np.pi * t) if dim == 2 else np.pi * 4 * np.sqrt(t / np.pi)
    assert abs(rate - expected) < 4 * err, (rate, err, expected)
    assert err < 0.004 * expected


def test_a2_is_the_exact_microcanonical_value_in_a_tiny_elastic_gas():
    """Six elastic disks with zero momentum are uniform on a sphere of D = d (N - 1) = 10 dimensions, where
    a2 = -2 / (D + 2) = -1/6 exactly. ``StationaryAverages`` integrates a2 in real time, each step's state after
    its collisions held for (n - 1) / (2 n) of it. Sampled at the folds (the former estimator) a2 was 31
    standard errors low at these settings with 256 replicas, and with the after-state held for half of every
    step (the midpoint) 2.9 high (docs/validation.md, "a2 at the folds, a bias at small N"). One candidate per
    step: the serial algorithm, where nothing is deferred."""
    scene = jd.Scene(
        particles=6, pairs=1, steps_per_fold=20, replicas=512, dtype="float64", observables=(jd.StationaryAverages(),)
    )
    run = jd.simulate(scene, jd.Params(alpha=1.0), time=4000.0, seed=2, progress=False)
    a2, err = (float(x[0]) for x in jd.analysis.stationary(run).a2)
    assert abs(a2 + 1 / 6) < 3 * err and err < 2e-4, (a2, err)


def test_elastic_relaxation_to_a_maxwellian():
    """An anisotropic start (T_x = 0.8, T_y = 0.2) relaxes to equal directional temperatures, a2 -> 0."""
    n = 2000
    scene = jd.Scene(particles=n, replicas=8)
    run = jd.simulate(scene, jd.Params(alpha=1.0), time=15.0, seed=2, directional=(0.8, 0.2), progress=False)
    v = np.asarray(run.states.velocities, np.float64)  # (R, N, 2)
    tx, ty = np.mean(v[..., 0] ** 2, axis=1), np.mean(v[..., 1] ** 2, axis=1)
    diff, diff_err = jd.analysis.mean_sem(tx - ty)
    assert abs(diff) < 4 * diff_err and diff_err < 0.02  # from 0.6 at t = 0
    c2 = np.sum(v**2, axis=-1)
    a2 = 0.5 * np.mean(c2**2, axis=1) / np.mean(c2, axis=1) ** 2 - 1
    m, e = jd.analysis.mean_sem(a2)
    assert abs(m) < 4 * e and e < 0.02
    np.testing.assert_allclose(np.mean(tx + ty) / 2, 0.5, rtol=1e-4)  # elastic: energy conserved


def test_same_seed_same_result_and_replicas_differ():
    scene = jd.Scene(particles=300, replicas=4, observables=(jd.StationaryAverages(),))
    runs = [jd.simulate(scene, jd.Params(alpha=0.7), time=3.0, seed=5, progress=False) for _ in range(2)]
    a, b = (np.asarray(r.states.velocities) for r in runs)
    assert np.array_equal(a, b)
    assert np.array_equal(runs[0].states.observables[0].blocks.a2, runs[1].states.observables[0].blocks.a2)
    assert not np.array_equal(a[0], a[1])
    other = jd.simulate(scene, jd.Params(alpha=0.7), time=3.0, seed=6, progress=False)
    assert not np.array_equal(a, np.asarray(other.states.velocities))


@dataclasses.dataclass(frozen=True)
class _CountTraces(jd.StationaryAverages):
    """StationaryAverages that counts how often its step hook is traced (i.e. compiled)."""

    counter: list = dataclasses.field(default_factory=list, hash=False, compare=False)

    def on_step(self, *args):
        self.counter.append(1)
        return super().on_step(*args)


def test_new_parameters_do_not_recompile_and_sweeps_batch():
    obs = _CountTraces()
    scene = jd.Scene(particles=200, replicas=2, streaming=True, observables=(obs,))
    jd.simulate(scene, jd.Params(alpha=0.9, omega0=0.1), time=1.0, progress=False)
    traced = len(obs.counter)
    assert traced >= 1
    jd.simulate(scene, jd.Params(alpha=0.5, omega0=0.6), time=2.0, seed=3, progress=False)
    assert len(obs.counter) == traced
    # a sweep over alpha: one compiled call for all points (new walker count, so one new trace)
    run = jd.simulate(scene, jd.Params(alpha=np.array([0.9, 0.6, 0.3]), omega0=0.3), time=1.0, progress=False)
    assert run.points == 3 and np.asarray(run.states.time).shape == (6,)
    assert len(obs.counter) <= 2 * traced


def test_only_the_requested_effects_are_compiled():
    def prims(**kw):
        scene = jd.Scene(particles=64, **kw)
        state = jd.init(scene, jax.random.key(0))
        jaxpr = jax.make_jaxpr(lambda s, p: dynamics.sweep(scene, jax.random.key(1), s, p))(
            state, jd.Params(alpha=0.5, omega0=0.2)
        )
        return _primitives(jaxpr.jaxpr)

    plain = prims()
    assert "log1p" not in plain and "exp" not in plain and "log" not in plain
    assert "log1p" in prims(streaming=True)
    assert "log" in prims(score=True)
    observed = prims(observables=(jd.StationaryAverages(),))
    assert "scatter-add" in observed and "scatter-add" not in plain


def test_every_observable_carries_named_fields():
    """The carries of the package's observables are pytrees of named fields (dataclasses, tuples), not dicts
    keyed by strings, and ``init`` hands them the typed ``ObservationWindow``: every leaf's path in the state is
    attribute names and positions only."""
    from jaxdsmc import experiments, sensitivity
    from jaxdsmc.shear import StressAverages

    scenes = [
        jd.Scene(particles=64, observables=(jd.StationaryAverages(), jd.TemperatureTrace())),
        experiments.viscosity_scene(jd.Scene(particles=64)),
        experiments.transport_scene(jd.Scene(particles=64)),
        jd.Scene(particles=64, shear="constant", observables=(StressAverages(),)),
        jd.Scene(particles=64, observables=(sensitivity.Trace(),)),
        jd.Scene(particles=64, observables=(sensitivity.Windows(),)),
    ]
    for scene in scenes:
        state = jax.eval_shape(lambda k, scene=scene: jd.init(scene, k), jax.random.key(0))
        paths = [path for path, _ in jax.tree_util.tree_flatten_with_path(state.observables)[0]]
        keyed = [jax.tree_util.keystr(p) for p in paths if any(isinstance(k, jax.tree_util.DictKey) for k in p)]
        assert paths and not keyed, (scene.observables, keyed)
