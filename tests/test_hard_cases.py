"""Hard cases: extreme restitution, very few particles, a gas without relative motion, long runs, precision
(fixed seeds; comparisons of two measurements in combined standard errors; heavy ones behind ``slow``)."""

import dataclasses
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxdsmc as jd
from jaxdsmc import experiments


def _z(a, ea, b, eb=0.0):
    return abs(a - b) / math.hypot(ea, eb)


@pytest.mark.parametrize("alpha", [0.0, 0.05])
def test_totally_inelastic_steady_and_cooling(alpha):
    """alpha = 0 and 0.05: no NaN, no majorant violation, the centre of mass at rest; the two independent
    zeta0 of the steady state (Eq. 10 from T_st, and the energy loss rate) agree within 4 sigma, and so do
    Haff's fit and the energy loss rate in free cooling."""
    scene = jd.Scene(particles=500, replicas=4)
    s = experiments.steady(scene, alpha, time=60.0, seed=41, progress=False)
    assert s["gmax_violations"] == 0 and s["max_com_speed"] < 1e-3 and not s["warnings"]
    assert _z(s["zeta0"], s["zeta0_err"], s["zeta0_energy"], s["zeta0_energy_err"]) < 4
    assert s["a2"] > 4 * s["a2_err"]  # the overpopulated tail of strong dissipation
    c = experiments.cool(scene, alpha, time=20.0, seed=42, progress=False)
    assert c["gmax_violations"] == 0 and all(t is not None for t in c["temperature"])
    assert _z(c["zeta0"], c["zeta0_err"], c["zeta0_energy"], c["zeta0_energy_err"]) < 4


def test_elastic_free_gas_keeps_its_energy():
    """alpha = 1 without streaming: every collision conserves the energy, so T(t) = 1/2 to round-off."""
    c = experiments.cool(jd.Scene(particles=300, replicas=2, dtype="float64"), 1.0, time=20.0, progress=False)
    np.testing.assert_allclose(c["temperature"], 0.5, rtol=1e-12)
    assert c["zeta0_energy"] == 0.0


def test_two_particles_collide_at_the_exact_pair_rate():
    """N = 2, elastic: v_1 = -v_2 and |g| = 2 stay constant (T = 1/2), so the pair collides at the rate
    beta |g| / (N - 1) = 4 (docs/physics.md, "Collisions"). Here |g| equals the majorant g_max = 2 max|v|, so
    every candidate is accepted and the majorant clock (2 / (N beta g_max) per candidate) makes the count exact: the
    rate is 4 up to the round-off margin of the acceptance and the run's last partial step."""
    scene = jd.Scene(particles=2, replicas=8, observables=(jd.StationaryAverages(),))
    run = jd.simulate(scene, jd.Params(alpha=1.0), time=50.0, seed=43, progress=False)
    rate = float(np.sum(run.states.collisions)) / (8 * float(np.mean(run.states.time)))
    assert abs(rate - 4.0) < 1e-4, rate


@pytest.mark.parametrize("n", [3, 10])
def test_very_few_particles(n):
    """N = 3 and 10: steady and cooling give finite values with error bars, no warnings beyond the facts."""
    scene = jd.Scene(particles=n, replicas=8)
    s = experiments.steady(scene, 0.7, time=100.0, seed=44, progress=False)
    c = experiments.cool(scene, 0.7, time=10.0, seed=45, progress=False)
    for r in (s, c):
        assert r["gmax_violations"] == 0 and r["a2"] is not None and r["a2_err"] is not None
    assert s["temperature"] > 0 and s["temperature_err"] is not None
    assert all(t is not None and t > 0 for t in c["temperature"])


def test_identical_velocities_do_not_make_nan():
    """g = 0 for every pair: no collision is accepted and nothing is NaN; the fold removes the common
    velocity and leaves a gas at rest (energy 0; the centre-of-mass speed in units of the thermal speed
    is infinite, not 0/0)."""
    for dim in (3,):  # spheres: the direction law takes |g|
        scene = jd.Scene(dim=dim, particles=50, observables=(jd.StationaryAverages(),))
        state = jd.init(scene, jax.random.key(0))
        v = jnp.full_like(state.velocities, 0.7)
        state = dataclasses.replace(
            state, velocities=v, vmax2=jnp.sum(v[0] ** 2), energy=jnp.sum(v.astype(jnp.float64) ** 2)
        )
        new, info = jd.step(scene, jax.random.key(1), state, jd.Params(alpha=0.5))
        assert int(info.accepted) == 0
        assert not any(np.any(np.isnan(np.asarray(x, float))) for x in jax.tree.leaves(new))
        folded = jd.fold(scene, new, jd.Params(alpha=0.5))
        assert float(folded.energy) == 0.0 and float(folded.max_com_speed) == math.inf
        assert np.all(np.asarray(folded.velocities) == 0)


def test_float32_and_float64_agree_within_errors():
    """The steady state in float32 and float64 (other seeds): T_st, a2 and zeta0 within 4 combined sigma."""
    out = {
        dt: experiments.steady(jd.Scene(particles=1000, replicas=8, dtype=dt), 0.6, time=80.0, seed=s, progress=False)
        for dt, s in (("float32", 46), ("float64", 47))
    }
    a, b = out["float32"], out["float64"]
    for key in ("temperature", "a2", "zeta0_energy"):
        assert _z(a[key], a[f"{key}_err"], b[key], b[f"{key}_err"]) < 4, key


def test_free_cooling_over_a_thousand_collisions_per_particle():
    """float64, alpha = 0.9: 10^3 collisions per particle, T falls by about 40 orders of magnitude (Haff:
    t ~ 3e21); no underflow: the trace is finite and positive everywhere, and zeta0 of Haff's fit over the
    late times agrees with the energy loss rate within 4 sigma. float32 refuses such a run (underflow)."""
    scene = jd.Scene(particles=300, replicas=4, dtype="float64")
    c = experiments.cool(scene, 0.9, time=3.3e21, seed=48, progress=False)
    temps = np.asarray(c["temperature"], float)
    assert c["collisions_per_particle"] > 1000
    assert np.all(np.isfinite(temps)) and np.all(temps > 0) and temps[-1] < 1e-38
    assert _z(c["zeta0"], c["zeta0_err"], c["zeta0_energy"], c["zeta0_energy_err"]) < 4
    with pytest.raises(ValueError, match="underflow"):
        experiments.cool(jd.Scene(particles=300), 0.9, time=3.3e21, progress=False)


@pytest.mark.slow
def test_long_float32_steady_state_holds():
    """10^4 collisions per particle in float32 (N = 1000, R = 4, alpha = 0.6): T_st and a2 of the first and
    second halves agree within 4 combined sigma, the centre of mass stays below 1e-3 v0."""
    scene = jd.Scene(particles=1000, replicas=4)
    halves = [
        experiments.steady(scene, 0.6, time=t, transient=t0, seed=49, progress=False)
        for t, t0 in ((2000.0, 15.0), (4000.0, 2000.0))
    ]
    first, second = halves
    assert second["collisions_per_particle"] > 1e4 and second["max_com_speed"] < 1e-3
    for key in ("temperature", "a2"):
        assert _z(first[key], first[f"{key}_err"], second[key], second[f"{key}_err"]) < 4, key


@pytest.mark.slow
def test_a_million_particles():
    """N = 10^6 (one replica, float32): the steady state runs, T_st within 4 sigma of the N = 10^4 value
    (finite-N corrections are O(1/N), below the errors here)."""
    big = experiments.steady(jd.Scene(particles=10**6), 0.6, time=20.0, transient=10.0, seed=50, progress=False)
    ref = experiments.steady(jd.Scene(particles=10**4, replicas=16), 0.6, time=60.0, seed=51, progress=False)
    assert big["gmax_violations"] == 0 and big["max_com_speed"] < 1e-3
    assert _z(big["temperature"], big["temperature_err"], ref["temperature"], ref["temperature_err"]) < 4


@pytest.mark.slow
def test_viscosity_in_three_dimensions_float64():
    """Spheres in float64: J1(0) = v0_st^2 / 2 (exact) within 4 sigma, eta* finite with its error."""
    r = experiments.viscosity(
        jd.Scene(dim=3, particles=1000, replicas=8, dtype="float64"), 0.8, time=300.0, seed=52, progress=False
    )[0]
    assert _z(r["j1_0"], r["j1_0_err"], r["v0"] ** 2 / 2) < 4, (r["j1_0"], r["j1_0_err"])
    assert r["eta_star"] is not None and 0 < r["eta_star_err"] < 0.1 * r["eta_star"]


@pytest.mark.slow
def test_peak_memory_does_not_grow_with_the_run_length():
    """Peak RSS of a viscosity run (a fresh process, measured as in benchmarks/performance/memory.py) at 10x the run
    length stays within 10% (the correlations live in fixed ring buffers)."""
    import sys

    sys.path.insert(0, str(__import__("pathlib").Path(__file__).parents[1] / "benchmarks" / "performance"))
    from memory import peak_rss_mib

    short, _ = peak_rss_mib("viscosity", 2000, 4, "40")
    long, result = peak_rss_mib("viscosity", 2000, 4, "400")
    assert result["time"] >= 400 and long < 1.1 * short, (short, long)
