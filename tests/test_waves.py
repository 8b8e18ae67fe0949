"""Waves imposed on the box (``Box(waves=...)``, ``ModeTrace``, ``waves.decay``; docs/box.md, "Imposed waves"):
the initial profiles, and the elastic gas's decay rates against the Chapman-Enskog coefficients.

Statistical checks are in standard errors (Poisson or thermal noise of a Fourier amplitude, or the jackknife
over the replicas), fixed seeds.
"""

import math

import jax
import numpy as np
import pytest

import jaxdsmc as jd
from jaxdsmc import box, geometry, modes, waves
from jaxdsmc._validate import BadInput

Z = 3.0  # standard errors allowed
ETA_CE, KAPPA_CE = 1.021971, 1.029724  # disks, Chapman-Enskog (docs/box.md, "Modes")


def wave_scene(wave, particles=8000, replicas=16, sides=(8.0, 1.0), samples=200):
    return jd.Scene(
        dim=2,
        particles=particles,
        replicas=replicas,
        box=jd.Box(sides=sides, waves=(wave,)),
        observables=(jd.ModeTrace(samples=samples, harmonics=(wave.harmonic,)),),
    )


@pytest.mark.parametrize("kind", ["transverse", "longitudinal", "heat"])
def test_initial_profiles(kind):
    amp, n = 0.3, 40000
    wave = jd.Wave(kind, amp, axis=1, harmonic=2)
    scene = jd.Scene(dim=2, particles=n, box=jd.Box(sides=(2.0, 5.0), waves=(wave,)))
    st = box.init(scene, jax.random.key(4), temperature=0.5)
    r, v = np.asarray(st.positions), np.asarray(st.velocities)
    assert np.all((r >= 0) & (r < np.array(scene.box.sides)))
    re, im = (np.asarray(x)[1] for x in modes.amplitudes(scene, st.positions, st.velocities, harmonic=2))
    # a Fourier sum of N independent particles: standard error sqrt(N <f^2 cos^2>) with <f^2 cos^2> <= <f^2> / 2
    if kind == "heat":
        # n(y) = 1 - A cos(k y): sum cos(k y_i) = -A N / 2; the pressure uniform: the energy mode vanishes
        assert abs(re[0] + amp * n / 2) < Z * math.sqrt(n / 2)
        assert abs(re[3]) < Z * math.sqrt(n * np.mean(np.sum(v**2, 1) ** 2) / 4 / 2)
        # the temperature follows 1 / n: T(y) within the cells of a y-grid against T_0 / (1 - A cos k y)
        k = 2 * math.pi * 2 / 5.0
        rows = np.floor(r[:, 1] / 0.25).astype(int)
        t_cell = np.array([np.mean(np.sum(v[rows == c] ** 2, 1)) / 2 for c in range(20)])
        expect = np.array([np.mean(0.5 / (1 - amp * np.cos(k * r[rows == c, 1]))) for c in range(20)])
        # d = 2: |v|^2 / 2 of a Maxwellian at T is exponential with mean T, so a cell's mean has the error T / sqrt(n)
        err = t_cell / np.sqrt(np.bincount(rows, minlength=20))
        assert np.all(np.abs(t_cell - expect) < Z * err)
        # and the profile is resolved: the cells' T spans the wave's +-A far beyond their errors
        assert np.ptp(t_cell) > 0.5 * 2 * amp * 0.5 and np.ptp(t_cell) > 10 * err.max()
    else:
        b = 1 if kind == "longitudinal" else 0
        # u_b = A sqrt(T0) sin(k y): -Im A_b = A sqrt(T0) N / 2; density uniform
        assert abs(-im[1 + b] - amp * math.sqrt(0.5) * n / 2) < Z * math.sqrt(0.5 * n / 2)
        assert abs(-im[2 - b]) < Z * math.sqrt(0.5 * n / 2)
        assert abs(re[0]) < Z * math.sqrt(n / 2)


def test_transverse_wave_decays_at_the_chapman_enskog_viscosity():
    wave = jd.Wave("transverse", 0.4)
    run = jd.simulate(wave_scene(wave), jd.Params(alpha=1.0), time=16.0, seed=3, progress=False)
    dec = waves.decay(run, wave, t_min=1.0)
    eta, err = waves.elastic_coefficient(dec, 2)["eta_star"]
    assert 0 < err < 0.05 * eta
    # the default cells and steps: the error laws predict +1.4% (docs/box.md), within the errors here
    assert abs(eta - ETA_CE) < Z * err
    # the flow's energy is not heat: the thermal temperature starts at T0 (a mean over 16 walkers of 8000
    # particles: the thermal noise of the flow's projection, some 5e-4, against the flow's A^2 T0 / (2 d) = 0.02)
    assert abs(dec.temperatures[0] - 0.5) < 0.003
    # the viscous heating raised T by at most A^2 T0 / (2 d): the rate is at the window's temperature
    assert 0.5 < dec.temperature < 0.5 * (1 + 0.4**2 / 4)


@pytest.mark.slow
def test_sound_wave_speed():
    """c_s = sqrt(gamma T), gamma = (d + 2) / d, at k lambda = 0.139 (at 0.278 the sound disperses: 2% slower,
    docs/box.md "Imposed waves"), T the window's thermal temperature (the wave's energy dissipated into heat)."""
    wave = jd.Wave("longitudinal", 0.4)
    scene = wave_scene(wave, particles=8000, replicas=8, sides=(16.0, 1.0))
    run = jd.simulate(scene, jd.Params(alpha=1.0), time=24.0, seed=5, progress=False)
    dec = waves.decay(run, wave, t_min=0.5)
    c, c_err = waves.elastic_coefficient(dec, 2)["sound_speed"]
    assert 0 < c_err < 0.01
    assert abs(c - math.sqrt(2 * dec.temperature)) < Z * c_err
    # the heating: T rose from T0 towards T0 + A^2 T0 / (2 d) as the wave's energy was dissipated
    assert 0.5 < dec.temperatures[0] + 0.003 and dec.temperatures[-1] < 0.5 * (1 + 0.4**2 / 4) + 0.003
    assert dec.temperatures[-1] - dec.temperatures[0] > 0.5 * 0.4**2 / 4 / 2


@pytest.mark.slow
def test_heat_wave_decays_at_the_chapman_enskog_conductivity():
    """At k lambda = 0.139 (a 16 x 1 slab); at 0.278 the heat mode is some 20% slower (docs/box.md)."""
    wave = jd.Wave("heat", 0.3)
    scene = wave_scene(wave, particles=16000, sides=(16.0, 1.0))
    run = jd.simulate(scene, jd.Params(alpha=1.0), time=30.0, seed=3, progress=False)
    dec = waves.decay(run, wave, t_min=1.0)
    kappa, err = waves.elastic_coefficient(dec, 2)["kappa_star"]
    assert 0 < err < 0.04 * kappa
    assert abs(kappa - KAPPA_CE) < Z * err


@pytest.mark.parametrize(
    ("wave", "match"),
    [
        (jd.Wave("vortex"), "Wave.kind"),
        (jd.Wave("transverse", 0.0), "Wave.amplitude"),
        (jd.Wave("transverse", math.nan), "Wave.amplitude"),
        (jd.Wave("heat", 0.6), "Wave.amplitude"),
        (jd.Wave("transverse", axis=2), "Wave.axis"),
        (jd.Wave("transverse", harmonic=0), "Wave.harmonic"),
    ],
)
def test_bad_waves(wave, match):
    with pytest.raises(BadInput, match=match):
        jd.Scene(dim=2, particles=100, box=jd.Box(sides=(2.0, 2.0), waves=(wave,)))


def test_bad_wave_combinations_and_traces():
    with pytest.raises(BadInput, match="sum to amplitude"):
        jd.Box(sides=(2.0, 2.0), waves=(jd.Wave("heat", 0.3), jd.Wave("heat", 0.3, harmonic=2))).resolve(2)
    with pytest.raises(BadInput, match="tuple of jaxdsmc.Wave"):
        jd.Box(sides=(2.0, 2.0), waves=jd.Wave()).resolve(2)
    with pytest.raises(BadInput, match="ModeTrace.harmonics"):
        jd.ModeTrace(harmonics=())
    with pytest.raises(BadInput, match="box scene"):
        jd.simulate(jd.Scene(dim=2, particles=10, observables=(jd.ModeTrace(),)), jd.Params(alpha=1.0), time=0.1)
    wave = jd.Wave("transverse", 0.2, harmonic=2)
    scene = jd.Scene(
        dim=2,
        particles=400,
        replicas=2,
        box=jd.Box(sides=(4.0, 1.0), waves=(wave,)),
        observables=(jd.ModeTrace(samples=10),),
    )
    run = jd.simulate(scene, jd.Params(alpha=1.0), time=1.0, seed=1, progress=False)
    with pytest.raises(BadInput, match="not traced"):
        waves.decay(run, wave, t_min=0.0)
    with pytest.raises(BadInput, match="one of the run's box waves"):
        waves.decay(run, jd.Wave("heat", 0.2), t_min=0.0)


def test_fit_quadratic_recovers_the_line_and_its_jackknife_error():
    """y = c0 (1 + b x^2) through exact points; with W walkers' noise the jackknife errors of c0 and b cover the
    truth as a standard error does (200 synthetic data sets, fixed seed: the fraction within 2 errors is 0.95
    with a binomial standard error of 0.015)."""
    x = np.array([0.14, 0.28, 0.42])
    exact = waves.fit_quadratic(x, 1.02 * (1 - 0.7 * x**2), errors=[0.01, 0.02, 0.03])
    assert exact.value[0] == pytest.approx(1.02) and exact.coefficient[0] == pytest.approx(-0.7)
    assert exact.slope[0] == pytest.approx(-0.714) and exact.chi2 == pytest.approx(0, abs=1e-20)
    rng = np.random.default_rng(7)
    w, hits = 16, np.zeros(2)
    for _ in range(200):
        walkers = 1.02 * (1 - 0.7 * x**2) + rng.normal(0, 0.05, (w, 3)) * np.array([1, 1.5, 2])
        total = walkers.sum(0)
        fit = waves.fit_quadratic(x, total / w, leave=(total - walkers) / (w - 1))
        hits += [abs(fit.value[0] - 1.02) < 2 * fit.value[1], abs(fit.coefficient[0] + 0.7) < 2 * fit.coefficient[1]]
    assert np.all(np.abs(hits / 200 - 0.954) < Z * 0.015)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"x": [0.1, 0.1], "values": [1.0, 1.0], "errors": [0.1, 0.1]}, "distinct x"),
        ({"x": [0.1, 0.2], "values": [1.0, 1.0]}, "errors or their leave"),
        ({"x": [0.1, 0.2], "values": [1.0, 1.0], "errors": [0.1, 0.0]}, "finite and positive"),
        ({"x": [0.1, 0.2], "values": [1.0, 1.0], "leave": np.ones((4, 3))}, "leave must be"),
        ({"x": [0.1, math.nan], "values": [1.0, 1.0], "errors": [0.1, 0.1]}, "finite points"),
    ],
)
def test_fit_quadratic_bad_input(kwargs, match):
    with pytest.raises(BadInput, match=match):
        waves.fit_quadratic(**kwargs)


@pytest.mark.parametrize(("cells", "dt"), [((11, 7), None), ((80, 3), 1.5)])
def test_coarse_cells_and_long_steps_raise_the_viscosity_by_the_error_law(cells, dt):
    """Cells of 2 lambda along the wave vector (0.4 lambda across), or a time step of 1.5 tau_c, raise eta by the
    laws of ``geometry.error_law`` (docs/box.md, "Discretisation errors"), +40% and +20% for disks against an
    error of 3%: collision partners drawn from anywhere in the box, the predicted cell coefficient pi / 24 in
    place of the measured one, or the step ignored in the collisions fail. The step's cells hold 33 particles
    (with 10 the step's error is larger by some 0.3 / 10 (dt / tau_c)^2, docs/box.md)."""
    wave = jd.Wave("transverse", 0.4)
    d, lam = 2, geometry.mean_free_path(2)
    tau0 = geometry.mean_free_time(d, 0.5)
    scene = jd.Scene(
        dim=d,
        particles=8000,
        replicas=16,
        box=jd.Box(sides=(8.0, 1.0), cells=cells, dt=None if dt is None else dt * tau0, waves=(wave,)),
        observables=(jd.ModeTrace(samples=200),),
    )
    run = jd.simulate(scene, jd.Params(alpha=1.0), time=12.0, seed=5, progress=False)
    dec = waves.decay(run, wave, t_min=1.0)
    eta, err = waves.elastic_coefficient(dec, d)["eta_star"]
    dx = scene.box.cell_sides[0] / lam
    step = scene.box.dt / geometry.mean_free_time(d, dec.temperature)
    # the additive reading: eta(dx, dt) = eta + eta_CE law(dx, dt); the shear mode's dispersion at k lambda =
    # 0.278 is within 1% (docs/box.md, "Elastic hydrodynamics")
    expect = ETA_CE * (1 + geometry.error_law(d).viscosity(dx, step))
    assert 0 < err < 0.04
    assert abs(eta - expect) < Z * math.hypot(err, 0.01)
    assert eta - ETA_CE > Z * err  # the rise is resolved


def test_default_discretisation_is_predicted_below_one_per_cent():
    for d in (2, 3):
        law = geometry.error_law(d)
        assert 0 < law.viscosity(geometry.DEFAULT_CELL, geometry.DEFAULT_STEP) < 0.01
        assert 0 < law.conductivity(geometry.DEFAULT_CELL, geometry.DEFAULT_STEP) < 0.01


@pytest.mark.slow
def test_eta_star_extrapolated_to_k_zero_is_the_chapman_enskog_value():
    """eta* of elastic disks from one transverse wave per run at k lambda = 0.139, 0.278, 0.417 (harmonics 1, 2,
    3 of a 16 x 1 slab, one seed: the walkers pair up), extrapolated to k -> 0 (``waves.fit_quadratic``) and
    corrected to zero cell size and time step by ``geometry.error_law`` (docs/box.md, "Elastic hydrodynamics"),
    against the Chapman-Enskog 1.021971 within 3 errors of 1.7%; a collision rate 10% off fails."""
    d, lam = 2, geometry.mean_free_path(2)
    values, leave = [], []
    for h in (1, 2, 3):
        wave = jd.Wave("transverse", 0.4, harmonic=h)
        scene = jd.Scene(
            dim=d,
            particles=25000,
            replicas=16,
            box=jd.Box(sides=(16.0, 1.0), cells=(226, 10), waves=(wave,)),
            observables=(jd.ModeTrace(samples=1000, harmonics=(h,)),),
        )
        run = jd.simulate(scene, jd.Params(alpha=1.0), time=48.0 / h**2, seed=3, progress=False)
        dec = waves.decay(run, wave, t_min=1.0)
        values.append(waves.elastic_coefficient(dec, d)["eta_star"][0])
        leave.append(waves.coefficient_leave(dec, d))
    k_lambda = [2 * math.pi * h / 16.0 * lam for h in (1, 2, 3)]
    fit = waves.fit_quadratic(k_lambda, values, leave=np.array(leave).T)
    assert fit.chi2 < 9  # a quadratic dispersion (one degree of freedom)
    dx = 16.0 / 226 / lam
    step = scene.box.dt / geometry.mean_free_time(d, dec.temperature)
    eta = fit.value[0] - ETA_CE * geometry.error_law(d).viscosity(dx, step)
    assert 0 < fit.value[1] < 0.025
    assert abs(eta - ETA_CE) < Z * fit.value[1]
