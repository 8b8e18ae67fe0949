"""The gas in a box (``Scene(box=Box(...))``): the scheme against exact results (docs/box.md, "Validation").

Statistical checks compare with exact values or with the homogeneous engine in standard errors from the
replicas (fixed seeds); the tolerances are stated where they are used.
"""

import dataclasses
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from conftest import chi2_uniform_ok, interrupt_after

import jaxdsmc as jd
from jaxdsmc import analysis, box, cells, geometry, modes
from jaxdsmc._validate import BadInput

Z = 4.0  # standard errors allowed in the statistical checks


def boltzmann_rate(dim: int, temperature: float) -> float:
    """beta <|g|> of the Maxwellian: the collision frequency per particle (docs/box.md)."""
    beta = 2.0 if dim == 2 else math.pi
    return beta * math.sqrt(2) * geometry.mean_speed(dim, temperature)


@pytest.fixture(scope="module")
def elastic_run():
    scene = jd.Scene(
        dim=2,
        particles=3000,
        replicas=8,
        box=jd.Box(sides=(6.0, 3.0)),
        observables=(jd.StationaryAverages(blocks=10), jd.Modes(lags=20)),
    )
    return jd.simulate(scene, jd.Params(alpha=1.0), time=20.0, seed=3, progress=False)


def test_defaults_follow_the_mean_free_path_and_the_particles_per_cell():
    lam = geometry.mean_free_path(2)
    assert lam == pytest.approx(1 / (2 * math.sqrt(2)))
    b = jd.Scene(dim=2, particles=10**6, box=jd.Box(sides=(10.0, 2.0))).box  # enough particles: cells of 0.2 lambda
    assert all(s <= geometry.DEFAULT_CELL * lam * (1 + 1e-12) for s in b.cell_sides)
    assert all(s > geometry.DEFAULT_CELL * lam * c / (c + 1) for s, c in zip(b.cell_sides, b.cells, strict=True))
    assert b.dt == pytest.approx(geometry.DEFAULT_STEP * geometry.mean_free_time(2, 0.5))
    few = jd.Scene(dim=2, particles=2000, box=jd.Box(sides=(10.0, 2.0))).box  # coarser: 5 or more per cell
    assert 2000 / few.n_cells >= geometry.MIN_PER_CELL and 2000 / few.n_cells < 2 * geometry.MIN_PER_CELL
    assert jd.Scene(dim=3, particles=3, box=jd.Box(sides=(1.0, 1.0, 1.0))).box.cells == (1, 1, 1)
    # tau_c = 1 / (beta <|g|>) of the Maxwellian
    assert geometry.mean_free_time(3, 0.7) == pytest.approx(1 / boltzmann_rate(3, 0.7))


def test_collision_frequency_and_conservation(elastic_run):
    run = elastic_run
    st = run.states
    n = run.scene.particles
    rate = 2 * np.asarray(st.collisions) / (n * np.asarray(st.time))  # two particles per collision
    mean, err = rate.mean(), rate.std(ddof=1) / math.sqrt(rate.size)
    assert abs(mean - boltzmann_rate(2, 0.5)) < Z * err, (mean, err)
    assert np.all(st.violations == 0)
    # elastic: energy kept to float32 rounding of the collisions; momentum zero to rounding
    assert np.allclose(st.energy / (n * 2), 0.5, rtol=1e-5)
    v = np.asarray(st.velocities, np.float64)
    assert np.all(np.abs(v.sum(axis=1)) < 1e-3 * math.sqrt(n))
    r = np.asarray(st.positions)
    assert np.all(r >= 0) and np.all(r < np.asarray(run.scene.box.sides))


def test_equilibrium_uniform_and_maxwellian(elastic_run):
    run = elastic_run
    b = run.scene.box
    r = np.asarray(run.states.positions, np.float64)
    # the final positions of all replicas, counted in 8 x 4 coarse bins (Poisson: 750 expected per bin)
    coarse = np.concatenate(
        [np.floor(r[..., 0] / b.sides[0] * 8).reshape(-1, 1), np.floor(r[..., 1] / b.sides[1] * 4).reshape(-1, 1)], 1
    )
    counts = np.bincount((coarse[:, 0] * 4 + coarse[:, 1]).astype(int), minlength=32)
    ok, z, chi2 = chi2_uniform_ok(counts, r.shape[0] * r.shape[1] / 32)
    assert ok, (z, chi2)
    # the velocity distribution: <v_x^4> / <v_x^2>^2 = 3 for a Maxwellian
    v = np.asarray(run.states.velocities, np.float64)[..., 0]
    kurt = (v**4).mean(axis=1) / (v**2).mean(axis=1) ** 2
    assert abs(kurt.mean() - 3) < Z * kurt.std(ddof=1) / math.sqrt(kurt.size)
    # the static structure factor S(k) = <|rho_k|^2> / N = 1 for the ideal gas
    c = modes.correlations(run)
    s_k = np.real(c.values[:, 0, :, 0, 0]) / run.scene.particles  # (walkers, axes)
    for a in range(2):
        assert abs(s_k[:, a].mean() - 1) < Z * s_k[:, a].std(ddof=1) / math.sqrt(s_k.shape[0]), s_k[:, a]


@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_free_streaming_closed_form(dtype):
    """Lone particles (one per row of cells, moving along the rows) never collide: their flight is the closed
    form x(t) = x0 + v0 expm1(omega0 t) / omega0 (mod L), v(t) = v0 exp(omega0 t) of the steady representation,
    over many steps, with the periodic wrap. In float64 to 1e-9; in float32 within the rounding of the scale
    factor exp(omega0 dt), at most eps / 2 relative per step, accumulated over the steps (a systematic drift of
    the velocities that the positions integrate: measured about a seventh of this bound)."""
    n, steps, dt, omega0 = 8, 400, 0.05, 0.05
    scene = jd.Scene(
        dim=2,
        particles=n,
        dtype=dtype,
        streaming=True,
        box=jd.Box(sides=(3.0, float(n)), cells=(1, n), dt=dt, sample_steps=steps),
    )
    state = box.init(scene, jax.random.key(0))
    x0 = np.linspace(0.1, 2.9, n)
    v0 = np.array([1.0, -1.0] * (n // 2)) * np.linspace(0.5, 2.0, n)
    v0 = v0 - v0.mean()
    r = np.stack([x0, np.arange(n) + 0.5], 1).astype(dtype)
    v = np.stack([v0, np.zeros(n)], 1).astype(dtype)
    state = dataclasses.replace(state, positions=jnp.asarray(r), velocities=jnp.asarray(v))
    out, _ = jax.jit(lambda s: box.sweep(scene, jax.random.key(1), s, jd.Params(alpha=0.5, omega0=omega0)))(state)
    t = float(out.time)
    assert t == pytest.approx(steps * dt, rel=1e-12)
    assert int(out.collisions) == 0
    row = np.asarray(out.positions)[:, 1].astype(int)  # the particles are stored in cell order: match by row
    x = np.asarray(out.positions, np.float64)[:, 0]
    flight = v0[row] * math.expm1(omega0 * t) / omega0
    err = np.abs((x - np.mod(x0[row] + flight, 3.0) + 1.5) % 3.0 - 1.5)
    drift = steps * np.finfo(dtype).eps / 2
    bound = 1e-9 if dtype == "float64" else drift * np.abs(flight) + steps * np.finfo(dtype).eps * 3.0
    assert np.all(err < bound), (err, bound)
    v_end = np.asarray(out.velocities, np.float64)[:, 0]
    assert np.allclose(v_end, v0[row] * math.exp(omega0 * t), rtol=1e-12 if dtype == "float64" else drift)


def test_wrap_and_cells_at_the_edges():
    sides = jnp.asarray([2.0, 1.0], jnp.float32)
    r = jnp.asarray([[-1e-9, 0.5], [2.0, 1.0], [4.5, -3.25], [1.9999999, 0.9999999]], jnp.float32)
    w = cells.wrap(r, sides)
    assert np.all(np.asarray(w) >= 0) and np.all(np.asarray(w) < np.asarray(sides))
    assert np.allclose(np.asarray(w)[2], [0.5, 0.75])
    label = cells.cell_index(w, (2.0, 1.0), (4, 3))
    assert np.all((np.asarray(label) >= 0) & (np.asarray(label) < 12))
    assert int(label[3]) == 11  # the last cell of both axes
    # float32 positions far outside the box (a long step) still land in [0, L) (r - L floor(r / L) did not)
    side = np.float32(1.5556349)
    far = jnp.asarray(np.random.default_rng(0).uniform(-1e8, 1e8, 10**5).astype(np.float32))
    folded = np.asarray(jax.jit(cells.wrap)(far, jnp.float32(side)))
    assert np.all(folded >= 0) and np.all(folded < side)
    grid = cells.group(jnp.asarray([3, 1, 3, 0, 1], jnp.int32), 5)
    assert np.asarray(grid.count).tolist() == [1, 2, 0, 2, 0]
    assert np.asarray(grid.start).tolist() == [0, 1, 3, 3, 5]
    assert np.asarray(grid.cell).tolist() == [0, 1, 1, 3, 3]
    assert sorted(np.asarray(grid.order).tolist()) == [0, 1, 2, 3, 4]


def test_one_cell_reproduces_the_homogeneous_engine():
    """One cell and a short step: the same physics as the homogeneous engine (T_st and a2 of the steady
    representation at alpha = 0.6, within Z combined standard errors)."""
    n, alpha, omega0 = 300, 0.6, 0.404
    params = jd.Params(alpha=alpha, omega0=omega0)
    common = dict(dim=2, particles=n, replicas=8, streaming=True, observables=(jd.StationaryAverages(blocks=20),))
    boxed = jd.Scene(**common, box=jd.Box(sides=(5.0, 5.0), cells=(1, 1), dt=0.02, sample_steps=50))
    runs = [jd.simulate(s, params, time=100.0, seed=11, progress=False) for s in (boxed, jd.Scene(**common))]
    stats = [analysis.stationary(r, start=20.0) for r in runs]
    for name in ("temperature", "a2", "zeta0_energy"):
        (va, ea), (vb, eb) = (getattr(s, name) for s in stats)
        assert abs(va[0] - vb[0]) < Z * math.hypot(ea[0], eb[0]), (name, va, ea, vb, eb)


def test_same_seed_same_bits_and_resume(tmp_path, monkeypatch):
    box3 = jd.Box(sides=(2.0, 2.0, 2.0), cells=(3, 3, 3))
    scene = jd.Scene(dim=3, particles=400, replicas=2, box=box3, observables=(jd.Modes(5),))
    params = jd.Params(alpha=0.8)
    a = jd.simulate(scene, params, time=3.0, seed=5, progress=False, chunks=3)
    b = jd.simulate(scene, params, time=3.0, seed=5, progress=False, chunks=11)
    for x, y in zip(jax.tree.leaves(a.states), jax.tree.leaves(b.states), strict=True):
        assert np.array_equal(np.asarray(x), np.asarray(y))
    c = jd.simulate(scene, params, time=3.0, seed=6, progress=False)
    assert not np.array_equal(np.asarray(a.states.velocities), np.asarray(c.states.velocities))
    # a run cut by Ctrl-C (the chunk raising KeyboardInterrupt at its 3rd call) resumes bitwise
    path = tmp_path / "box.ck"
    with monkeypatch.context() as m:
        interrupt_after(m, 3)
        cut = jd.simulate(scene, params, time=3.0, seed=5, progress=False, chunks=11, checkpoint=path)
    assert cut.interrupted and cut.time < 3.0
    resumed = jd.simulate(scene, params, time=3.0, seed=5, progress=False, chunks=5, checkpoint=path)
    assert resumed.resumed_at == pytest.approx(cut.time)
    for x, y in zip(jax.tree.leaves(a.states), jax.tree.leaves(resumed.states), strict=True):
        assert np.array_equal(np.asarray(x), np.asarray(y))


@pytest.mark.parametrize(
    "box_args, match",
    [
        (dict(sides=(0.0, 1.0)), "box side"),
        (dict(sides=(float("nan"), 1.0)), "box side"),
        (dict(sides=(-1.0, 1.0)), "box side"),
        (dict(sides=(float("inf"), 1.0)), "box side"),
        (dict(sides=(1.0,)), "box sides must be 2"),
        (dict(sides=(1.0, 1.0), cells=(0, 3)), "box cells"),
        (dict(sides=(1.0, 1.0), cells=(2,)), "box cells must be 2"),
        (dict(sides=(1.0, 1.0), cells=(2**13, 2**14)), "2\\*\\*26"),
        (dict(sides=(1.0, 1.0), dt=0.0), "box dt"),
        (dict(sides=(1.0, 1.0), dt=float("nan")), "box dt"),
        (dict(sides=(1.0, 1.0), dt=1e9), "box dt"),
        (dict(sides=(1.0, 1.0), sample_steps=0), "sample_steps"),
    ],
)
def test_bad_box_input(box_args, match):
    with pytest.raises(BadInput, match=match):
        jd.Scene(dim=2, particles=10, box=jd.Box(**box_args))


def test_box_refuses_what_it_does_not_compute():
    with pytest.raises(BadInput, match="no shear"):
        jd.Scene(dim=2, particles=10, shear="constant", box=jd.Box(sides=(1.0, 1.0)))
    from jaxdsmc.shear import StressAverages

    with pytest.raises(BadInput, match="a box scene computes"):
        jd.Scene(dim=2, particles=10, box=jd.Box(sides=(1.0, 1.0)), observables=(StressAverages(),))
    with pytest.raises(BadInput, match="box scene"):
        jd.simulate(jd.Scene(dim=2, particles=10, observables=(jd.Modes(),)), jd.Params(alpha=1.0), time=0.1)


_DEVICE_SCRIPT = """
import hashlib
import jaxdsmc as jd
jd.configure()
import jax, numpy as np
scene = jd.Scene(dim=2, particles=600, replicas=4, box=jd.Box(sides=(4.0, 2.0), cells=(8, 4)),
                 observables=(jd.StationaryAverages(blocks=4), jd.Modes(lags=4)))
run = jd.simulate(scene, jd.Params(alpha=0.7, omega0=0.3), time=4.0, seed=9, progress=False)
digest = hashlib.sha256()
for leaf in jax.tree.leaves(run.states):
    digest.update(np.ascontiguousarray(np.asarray(leaf)).tobytes())
print(len(jax.devices()), digest.hexdigest())
"""


@pytest.mark.slow
def test_one_two_and_four_devices_give_the_same_bits():
    import os
    import subprocess
    import sys

    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    procs = []
    for devices in (1, 2, 4):
        env = dict(os.environ, JAXDSMC_HOST_DEVICES=str(devices), PYTHONPATH=root)
        env.pop("XLA_FLAGS", None)
        procs.append(
            subprocess.Popen([sys.executable, "-c", _DEVICE_SCRIPT], env=env, stdout=subprocess.PIPE, text=True)
        )
    outs = [p.communicate(timeout=600)[0].split() for p in procs]
    assert [int(o[0]) for o in outs] == [1, 2, 4]
    assert len({o[1] for o in outs}) == 1, outs


def test_mode_fits_recover_known_rates():
    """The fits of ``jaxdsmc.modes`` on curves of known decay and oscillation, with noise: within Z jackknife errors."""
    t = np.linspace(0, 20, 60)
    rng = np.random.default_rng(0)
    decay = np.array([np.exp(-0.3 * t) + 0.01 * rng.normal(size=t.size) for _ in range(8)])
    fit = modes.decay_rate(decay, t, t_min=0.5)
    assert abs(fit.rate - 0.3) < Z * fit.error and fit.error < 0.01
    wave = np.array(
        [
            np.exp(-0.1 * t) * (np.cos(0.8 * t) - 0.12 * np.sin(0.8 * t)) + 0.02 * rng.normal(size=t.size)
            for _ in range(8)
        ]
    )
    osc = modes.oscillation(wave, t, 3.0, 1.5)
    assert abs(osc.omega[0] - 0.8) < Z * osc.omega[1] and abs(osc.gamma[0] - 0.1) < Z * osc.gamma[1]


def test_a_crowded_cell_collides_at_the_boltzmann_rate():
    """50000 particles in one cell (n_c (n_c - 1) beyond int32): one short step collides N beta <|g|> dt / 2
    pairs on average (Poisson, within Z standard errors)."""
    n, dt = 50_000, 0.004
    scene = jd.Scene(dim=2, particles=n, box=jd.Box(sides=(1.0, 1.0), cells=(1, 1), dt=dt, sample_steps=1))
    state = box.init(scene, jax.random.key(2))
    out, _ = jax.jit(lambda s: box.sweep(scene, jax.random.key(3), s, jd.Params(alpha=1.0)))(state)
    expected = n * boltzmann_rate(2, 0.5) * dt / 2
    assert abs(int(out.collisions) - expected) < Z * math.sqrt(expected), (int(out.collisions), expected)
