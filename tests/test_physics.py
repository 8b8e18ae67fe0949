"""Physics validation of the engine: Haff's law, the steady mapping, a2, hard cases (fixed seeds)."""

import numpy as np
import pytest

import jaxdsmc as jd
from jaxdsmc import experiments, theory

N, R = 2000, 8


def _z(a, ea, b, eb=0.0):
    return abs(a - b) / np.hypot(ea, eb)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("alpha,time", [(0.9, 40.0), (0.6, 25.0)])
def test_haff_law(dim, alpha, time):
    """T(t) follows Haff's law after the transient, and zeta0 is within a few per cent of first Sonine."""
    scene = jd.Scene(dim=dim, particles=4000, replicas=16)
    r = experiments.cool(scene, alpha, time=time, seed=11, progress=False)
    zs = r["zeta0_sonine"]
    assert abs(r["zeta0"] - zs) < 0.03 * zs + 4 * r["zeta0_err"], r
    assert r["zeta0_err"] < 0.005 * zs
    t = np.asarray(r["times"])
    sel = t >= r["transient"]
    z = (np.asarray(r["temperature"]) - np.asarray(r["haff_temperature"]))[sel] / np.asarray(
        r["temperature_err"], float
    )[sel]
    assert np.mean(z**2) < 3 and np.max(np.abs(z)) < 5, z
    assert abs(r["haff_t0"] - 0.5) < 0.01  # the effective initial temperature of the HCS branch
    assert r["gmax_violations"] == 0


def test_steady_state_is_the_mapped_cooling_state():
    """zeta0 = 2 omega0 / v0_st from the steady run equals zeta0 of Haff's law (Eqs. 8-13)."""
    scene = jd.Scene(particles=N, replicas=R)
    s = experiments.steady(scene, 0.6, time=120.0, seed=12, progress=False)
    c = experiments.cool(scene, 0.6, time=25.0, seed=13, progress=False)
    assert _z(s["zeta0"], s["zeta0_err"], c["zeta0"], c["zeta0_err"]) < 4, (s["zeta0"], c["zeta0"])
    assert abs(s["v0"] - 1) < 0.02  # omega0 = zeta0_Sonine / 2 gives v0_st close to 1
    assert s["zeta0_err"] < 0.002 * s["zeta0"]


def test_temperature_is_stationary():
    scene = jd.Scene(particles=N, replicas=R, streaming=True, observables=(jd.TemperatureTrace(101),))
    omega0 = experiments.default_omega0(0.6, 2)
    run = jd.simulate(scene, jd.Params(alpha=0.6, omega0=omega0), time=100.0, seed=14, progress=False)
    times, temps = jd.analysis.temperature_trace(run)
    sel = times >= 20.0
    slopes = np.polyfit(times[sel], temps[0][:, sel].T, 1)[0]
    m, e = jd.analysis.mean_sem(slopes)
    # no trend within 4 standard errors, and the test resolves a 1% drift of T_st over the window
    assert abs(m) < 4 * e and e * (times[-1] - 20.0) < 0.01 * 0.5


@pytest.mark.parametrize("alpha", [0.4, 0.6, 0.8])
def test_hcs_a2_against_first_sonine(alpha):
    """a2 of the HCS within the known accuracy of the first Sonine approximation for alpha >= 0.4.

    The first Sonine value neglects a3, which is of the same order as a2 at strong dissipation
    (Brilliantov and Poeschel, EPL 74, 424 (2006)); simulations of disks find it within about 20%
    (Santos and Montanero, Granular Matter 11, 157 (2009)). Tolerance: 0.2 |a2_S| + 0.003 + 4 sigma.
    """
    r = experiments.steady(jd.Scene(particles=N, replicas=R), alpha, time=100.0, seed=15, progress=False)
    a2s = r["a2_sonine"]
    assert abs(r["a2"] - a2s) < 0.2 * abs(a2s) + 0.003 + 4 * r["a2_err"], (r["a2"], r["a2_err"], a2s)
    assert np.sign(r["a2"]) == np.sign(a2s) and r["a2_err"] < 0.2 * abs(a2s)


def test_momentum_hazard_float32_long_run():
    """Steady state at alpha = 0.6 in float32 for 1000 mean free times: the centre of mass stays at
    rest (below 1e-3 v0) and T_st steady (first and last thirds agree within 4 standard errors)."""
    scene = jd.Scene(
        particles=1000, replicas=4, dtype="float32", streaming=True, observables=(jd.TemperatureTrace(201),)
    )
    omega0 = experiments.default_omega0(0.6, 2)
    mean_free_time = 1 / experiments.maxwell_collision_rate(0.5, 2)
    time = 1000 * mean_free_time
    run = jd.simulate(scene, jd.Params(alpha=0.6, omega0=omega0), time=time, seed=16, progress=False)
    s = run.states
    assert float(np.max(s.max_com_speed)) < 1e-3
    assert int(np.sum(s.violations)) == 0
    times, temps = jd.analysis.temperature_trace(run)
    assert np.all(np.isfinite(temps[0]))
    third = times.size // 3
    drift = temps[0][:, 2 * third :].mean(axis=1) - temps[0][:, third : 2 * third].mean(axis=1)
    m, e = jd.analysis.mean_sem(drift)
    assert abs(m) < 4 * e and e < 0.005
    assert abs(temps[0][:, third:].mean() / 0.5 - 1) < 0.05


def test_strong_dissipation_is_stable():
    """alpha = 0.05: heavy tails, no NaN, no overflow, no majorant violation, and the steady state still
    stationary: the energy loss rate balances the streaming's heating, zeta0 (energy) = 2 omega0 / v0_st
    (Eq. 10), within 4 standard errors (the two estimates are correlated, so their combined error is an
    upper bound)."""
    r = experiments.steady(jd.Scene(particles=1000, replicas=2), 0.05, time=60.0, seed=17, progress=False)
    assert r["gmax_violations"] == 0
    for key in ("temperature", "a2", "zeta0", "zeta0_energy", "max_com_speed"):
        assert np.isfinite(r[key]), key
    assert abs(r["zeta0_energy"] - r["zeta0"]) < 4 * np.hypot(r["zeta0_err"], r["zeta0_energy_err"]), r
    assert r["zeta0_energy_err"] < 0.01 * r["zeta0_energy"]
    assert r["a2"] > 0 and r["max_com_speed"] < 1e-3


def test_elastic_steady_state_is_equilibrium():
    """alpha = 1 with omega0 = 0: the Maxwellian at T = 1/2 stays put (energy conserved, a2 = 0)."""
    r = experiments.steady(jd.Scene(particles=N, replicas=R), 1.0, omega0=0.0, time=40.0, seed=18, progress=False)
    assert abs(r["temperature"] - 0.5) < 1e-4
    assert _z(r["a2"], r["a2_err"], 0.0) < 4 and r["a2_err"] < 0.01
    assert abs(theory.a2(1.0)) < 1e-15


def test_no_time_step_bias():
    """The steps are exact (conflicting candidates deferred): a2 and zeta0 do not depend on the number of
    candidate slots per step. With disjoint pairs per step instead, a2 at 2K/N = 0.5 would be low by 40%."""
    out = []
    for pairs in (20, 500):
        r = experiments.steady(jd.Scene(particles=N, replicas=16, pairs=pairs), 0.6, time=80.0, seed=19, progress=False)
        out.append(r)
    small, large = out
    assert _z(small["a2"], small["a2_err"], large["a2"], large["a2_err"]) < 4, (small["a2"], large["a2"])
    assert _z(small["zeta0"], small["zeta0_err"], large["zeta0"], large["zeta0_err"]) < 4
    assert large["a2_err"] < 0.1 * large["a2"]
