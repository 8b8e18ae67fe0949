"""The three-mode fit of a longitudinal or heat wave (``waves.fit_longitudinal``, ``waves.longitudinal_trace``;
docs/box.md, "Elastic hydrodynamics", docs/box_cooling.md, "Longitudinal modes"): on synthetic signals, the exact
solution of the linearised Navier-Stokes equations plus noise correlated in time, it recovers the coefficients it
was generated with within 3 jackknife errors; the fields it reads from a run start where the waves put them.

Statistical checks are in standard errors, fixed seeds.
"""

import math

import numpy as np
import pytest

import jaxdsmc as jd
from jaxdsmc import geometry, instability, theory, waves
from jaxdsmc._validate import BadInput

Z = 3.0  # standard errors allowed
ETA_CE, KAPPA_CE = 1.021971, 1.029724  # disks, Chapman-Enskog (docs/box.md, "Modes")
#: alpha = 0.8, d = 2: eta* by the shear response, kappa* and mu* by Green-Kubo (docs/box_cooling.md), omega0
ETA_08, KAPPA_08, MU_08, OMEGA0_08 = 1.061, 1.105, 0.362, 0.2247


def exact(t, k, omega0, coef, start, temperature=0.5):
    """The fields (rho, y, theta) from ``start`` by the exponential of the complex matrix of
    ``instability.longitudinal_matrix`` (w = u / c, c = c_s / sqrt(gamma); y = u / sqrt(T) = -Im of w c / sqrt(T)
    for a sine flow), independently of ``waves.longitudinal_solution``'s eigenvectors."""
    from scipy.linalg import expm

    m = instability.longitudinal_matrix(k, omega0, temperature, coef.eta_star, coef.kappa_star, coef.mu_star, 2,
                                        sound_speed=coef.sound_speed)  # fmt: skip
    s = coef.sound_speed / math.sqrt(2 * temperature)
    x0 = np.array([start[0], -1j * start[1] / s, start[2]])
    x = np.array([expm(m * ti) @ x0 for ti in t])
    return np.stack([x[:, 0].real, -(x[:, 1] * s).imag, x[:, 2].real], axis=1)


def synthetic(coef, start, omega0=0.0, length=16.0, seed=1, walkers=16, noise=0.02, tau=3.0, t_end=24.0):
    """A ``LongitudinalTrace`` of ``walkers`` copies of the exact solution from ``start`` plus Ornstein-Uhlenbeck
    noise (standard deviation ``noise`` per field and walker, correlation time ``tau``: a mode's thermal noise
    decorrelates on the hydrodynamic time scale, as the signal does), 400 samples over [0, t_end], T = 1/2."""
    rng = np.random.default_rng(seed)
    k, t = 2 * math.pi / length, np.linspace(0.0, t_end, 400)
    signal = exact(t, k, omega0, coef, start)
    a = math.exp(-(t[1] - t[0]) / tau)
    eps = rng.normal(size=(walkers, t.size, 3))
    ou = np.empty_like(eps)
    ou[:, 0] = eps[:, 0]
    for i in range(1, t.size):
        ou[:, i] = a * ou[:, i - 1] + math.sqrt(1 - a * a) * eps[:, i]
    fields = signal[None] + noise * ou
    return waves.LongitudinalTrace(k, t, t, fields, t >= 0.5, 0.5, np.full(t.size, 0.5), np.asarray(start, float),
                                   omega0, 2)  # fmt: skip


def within(got, want):
    value, err = got
    assert err > 0 and abs(value - want) < Z * err, (got, want)


def test_sound_damping_is_the_textbook_gamma_and_the_eigenvalues_at_small_k():
    """Gamma = [2 (d - 1) / d nu + (gamma - 1) D_T] / 2 (Landau and Lifshitz, section 79, in d dimensions) for
    the elastic gas, and it is the sound pair's damping -Re(lambda) / k^2 of ``instability.longitudinal_matrix`` at
    small k, with or without a given sound speed (the matrix with c_s = sqrt(gamma T) is the default one)."""
    for d, (eta, kappa) in ((2, (ETA_CE, KAPPA_CE)), (3, (1.016034, 1.025218))):
        t, k = 0.5, 1e-2
        e = math.sqrt(2 * t) / (2 * theory.nu0(d))
        gamma = (d + 2) / d
        coef = waves.LongitudinalCoefficients(math.sqrt(gamma * t), eta, kappa)
        textbook = (2 * (d - 1) / d * eta * e + (gamma - 1) * kappa * d / (d - 1) * e) / 2
        assert math.isclose(waves.sound_damping(coef, t, d), textbook, rel_tol=1e-12)
        default = instability.longitudinal_matrix(k, 0.0, t, eta, kappa, 0.0, d)
        given = instability.longitudinal_matrix(k, 0.0, t, eta, kappa, 0.0, d, sound_speed=coef.sound_speed)
        assert np.allclose(default, given, rtol=1e-14, atol=0)
        sound = instability.longitudinal_modes(k, 0.0, t, eta, kappa, 0.0, d).sound
        assert math.isclose(-sound[0] / k**2, textbook, rel_tol=1e-3)


def test_the_solution_is_the_matrix_exponential_in_real_form():
    """x(t) = exp(M t) x(0) with w_k = -i y / s (a sine flow, s = c_s / sqrt(gamma T)): the real form against the
    complex matrix's exponential."""
    k, t = 2 * math.pi / 8, np.array([0.0, 1.3, 4.0])
    coef = waves.LongitudinalCoefficients(0.95, ETA_08, KAPPA_08, MU_08)
    start = np.array([0.02, 0.3, -0.05])
    got = waves.longitudinal_solution(t, k, OMEGA0_08, 0.5, coef, start, 2)
    assert np.allclose(got, exact(t, k, OMEGA0_08, coef, start), rtol=0, atol=1e-12)
    assert np.allclose(got[0], start, rtol=0, atol=1e-14)


@pytest.mark.parametrize("fit_start", [True, False])
def test_fit_recovers_the_elastic_sound_damping(fit_start):
    """A longitudinal wave of the elastic gas (k lambda = 0.139): the velocity start excites the heat mode as well
    (in rho and theta at order k D_T / c_s), which the three-mode model holds; c_s, eta*, kappa*, Gamma and D_T come
    back within 3 jackknife errors, Gamma to a few per cent, and the chi2 is not implausible."""
    truth = waves.LongitudinalCoefficients(1.0, ETA_CE, KAPPA_CE)
    trace = synthetic(truth, (0.0, 0.4, 0.0))
    fit = waves.fit_longitudinal(trace, waves.LongitudinalCoefficients(0.9, 1.2, 0.8), fit_start=fit_start, flips=500)
    within(fit.sound_speed, truth.sound_speed)
    within(fit.eta_star, truth.eta_star)
    within(fit.kappa_star, truth.kappa_star)
    gamma = waves.sound_damping(truth, 0.5, 2)
    within(fit.sound_damping, gamma)
    assert fit.sound_damping[1] < 0.04 * gamma
    within(fit.heat_diffusivity, KAPPA_CE * 2 * math.sqrt(2 * 0.5) / (2 * theory.nu0(2)))
    modes = instability.longitudinal_modes(trace.k, 0.0, 0.5, ETA_CE, KAPPA_CE, 0.0, 2)
    within(fit.heat, modes.heat)
    within(fit.sound[0], modes.sound[0])
    within(fit.sound[1], modes.sound[1])
    assert fit.p_value > 1e-3 and fit.points == 3 * np.count_nonzero(trace.window)
    if fit_start:
        for got, want in zip(fit.start, (0.0, 0.4, 0.0), strict=True):
            within(got, want)
    else:
        assert fit.start == ((0.0, 0.0), (0.4, 0.0), (0.0, 0.0))


def test_fit_recovers_the_hcs_eigenvalues():
    """The HCS at alpha = 0.8 in the steady representation (L = 8: the sound pair propagates, the heat mode decays):
    from a longitudinal start, the heat eigenvalue and the sound pair within 3 errors, with mu* held."""
    truth = waves.LongitudinalCoefficients(1.0, ETA_08, KAPPA_08, MU_08)
    trace = synthetic(truth, (0.0, 0.2, 0.0), omega0=OMEGA0_08, length=8.0, noise=0.01, t_end=12.0)
    fit = waves.fit_longitudinal(trace, waves.LongitudinalCoefficients(0.9, 1.0, 1.0, MU_08), flips=500)
    modes = instability.longitudinal_modes(trace.k, OMEGA0_08, 0.5, ETA_08, KAPPA_08, MU_08, 2)
    assert modes.heat < 0 and modes.sound[1] > 0.5
    within(fit.heat, modes.heat)
    within(fit.sound[0], modes.sound[0])
    within(fit.sound[1], modes.sound[1])
    within(fit.sound_damping, waves.sound_damping(truth, 0.5, 2))
    assert fit.mu_star == (MU_08, 0.0) and fit.p_value > 1e-3


def test_trace_reads_the_imposed_fields():
    """A heat wave and a longitudinal wave at one k: the trace's fields at t = 0 are (rho, y, theta) = (-A_h, A_l,
    A_h) within 3 standard errors of the walkers' mean, and its known start says so; T(0) = T_0."""
    heat, sound = jd.Wave("heat", 0.2), jd.Wave("longitudinal", 0.3)
    scene = jd.Scene(
        dim=2,
        particles=4000,
        replicas=8,
        box=jd.Box(sides=(4.0, 1.0), waves=(heat, sound), sample_steps=1),
        observables=(jd.ModeTrace(samples=20),),
    )
    run = jd.simulate(scene, jd.Params(alpha=1.0), time=1.0, seed=2, progress=False)
    trace = waves.longitudinal_trace(run, t_min=0.0)
    first = trace.fields[:, 0]
    err = first.std(axis=0, ddof=1) / math.sqrt(first.shape[0])
    want = np.array([-0.2, 0.3 * math.sqrt(trace.temperatures[0] / trace.temperature), 0.2])
    assert np.all(np.abs(first.mean(axis=0) - want) < Z * err), (first.mean(axis=0), want, err)
    assert np.allclose(trace.start, want)
    # the pressure is read right: a quarter period on (t = 1, k = 2 pi / 4), the sound has turned the flow into
    # compression, P = rho + theta within 3 errors and 15% (kinetic corrections at k lambda = 0.56) of Navier-Stokes
    last = trace.fields[:, -1]
    elastic = waves.LongitudinalCoefficients(1.0, ETA_CE, KAPPA_CE)
    ns = waves.longitudinal_solution(trace.clock[-1:], trace.k, 0.0, trace.temperature, elastic, trace.start, 2)[0]
    pressure, ns_pressure = last[:, 0] + last[:, 2], ns[0] + ns[2]
    assert abs(ns_pressure) > 0.1 and abs(trace.clock[-1] - 1.0) < 0.1
    err_p = pressure.std(ddof=1) / math.sqrt(pressure.size)
    assert abs(pressure.mean() - ns_pressure) < Z * err_p + 0.15 * abs(ns_pressure), (pressure.mean(), ns_pressure)
    assert abs(trace.temperatures[0] - 0.5) < 0.005 and trace.k == 2 * math.pi / 4.0
    assert np.all(np.diff(trace.clock) > 0) and trace.clock[0] == 0.0
    with pytest.raises(BadInput, match="harmonic"):
        waves.longitudinal_trace(run, harmonic=2)
    with pytest.raises(BadInput, match="t_min"):
        waves.longitudinal_trace(run, t_min=0.9)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"free": ("sound_speed", "zeta")}, "free"),
        ({"free": ()}, "free"),
        ({"free": ("eta_star", "eta_star")}, "free"),
        ({"flips": 1}, "flips"),
        ({"trace": "trace"}, "trace"),
        ({"guess": (1.0, 1.0, 1.0)}, "guess"),
        ({"guess": waves.LongitudinalCoefficients(1.0, -1.0, 1.0)}, "guess.eta_star"),
        ({"guess": waves.LongitudinalCoefficients(1.0, 1.0, 1.0, math.nan)}, "guess.mu_star"),
        ({"use": ("rho", "pressure")}, "use"),
    ],
)
def test_fit_bad_input(kwargs, match):
    truth = waves.LongitudinalCoefficients(1.0, ETA_CE, KAPPA_CE)
    args = {"trace": synthetic(truth, (0.0, 0.4, 0.0), walkers=4), "guess": truth, **kwargs}
    with pytest.raises(BadInput, match=match):
        waves.fit_longitudinal(**args)


@pytest.mark.slow
def test_elastic_sound_damping_is_the_chapman_enskog_gamma():
    """A longitudinal wave (A = 0.2) in a 16 x 1 slab of disks, k lambda = 0.139: the three-mode fit of the conserved
    fields (rho, y) gives Gamma within 3 errors of [2 (d - 1) / d nu + (gamma - 1) D_T] / 2 with the Chapman-Enskog
    eta* and kappa* (raised by the error laws at the box's cells and step), to better than 4%, and the fit is
    within its noise (docs/box.md, "The sound damping")."""
    wave = jd.Wave("longitudinal", 0.2)
    scene = jd.Scene(
        dim=2,
        particles=16000,
        replicas=32,
        box=jd.Box(sides=(16.0, 1.0), waves=(wave,)),
        observables=(jd.ModeTrace(samples=400),),
    )
    run = jd.simulate(scene, jd.Params(alpha=1.0), time=24.0, seed=4, progress=False)
    trace = waves.longitudinal_trace(run, t_min=1.0)
    disc = scene.box.discretisation(2)
    law = geometry.error_law(2)
    cell = disc.cell_over_lambda[0]
    eta = ETA_CE * (1 + law.viscosity(cell, disc.dt_over_tau))
    kappa = KAPPA_CE * (1 + law.conductivity(cell, disc.dt_over_tau))
    ce = waves.LongitudinalCoefficients(math.sqrt(2 * trace.temperature), eta, kappa)
    fit = waves.fit_longitudinal(trace, ce, use=("rho", "y"), flips=500)
    gamma = waves.sound_damping(ce, trace.temperature, 2)
    assert 0 < fit.sound_damping[1] < 0.04 * gamma
    within(fit.sound_damping, gamma)
    assert fit.p_value > 1e-3
