"""The Green-Kubo analysis and the distribution fit on synthetic data with known answers."""

import json
import math
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxdsmc import distribution, greenkubo, theory


@pytest.mark.parametrize("omega0", [0.0, 0.4])
def test_viscosity_of_a_synthetic_exponential(omega0):
    """J'(t) = J0 exp(-lambda t) (plus 0.2% noise, fixed seed): both estimators recover Eq. 27's answer."""
    t = np.arange(120) * 0.05
    j0, lam, v0, nu0 = 0.52, 1.8, 1.01, theory.nu0(2)
    rng = np.random.default_rng(0)
    err = 0.002 * j0 * np.exp(-lam * t) + 1e-5
    j = j0 * np.exp(-lam * t) + rng.normal(size=t.size) * err
    exact = 2 * nu0 * j0 / (v0 * (lam + omega0))
    out = greenkubo.viscosity(t, j, err, omega0=omega0, v0=v0, nu0=nu0, lambda_guess=1.8)
    assert abs(out["lambda_eta"] - lam) < 0.005 * lam
    assert abs(out["j_prime_0_fit"] - j0) < 0.003 * j0
    assert abs(out["eta_star_fit"] - exact) < 0.005 * exact
    # Simpson on dt = 0.05: far below the 0.2% noise
    assert abs(out["eta_star"] - exact) < 0.003 * exact
    # the thermostatted gas: the same J' integrated without the exp(-omega0 t) weight
    unweighted = 2 * nu0 * j0 / (v0 * lam)
    assert abs(out["eta_star_thermostat"] - unweighted) < 0.003 * unweighted


def test_integral_tail_correction_is_exact_for_an_exponential():
    t = np.arange(400) * 0.01
    j = np.exp(-2.0 * t)
    value = greenkubo.integral(t, j, omega0=0.5, lam=2.0)
    assert abs(value - 1 / 2.5) < 1e-4


def test_direct_integral_of_a_slower_late_decay():
    """J'(t) = 0.9 exp(-2.5 t) + 0.1 exp(-1.5 t), slower late (as the elastic J'(t)): the direct integral,
    cut at 5 / lambda of the early fit, is within 0.3% of the exact 0.9 / 2.5 + 0.1 / 1.5 (it is 0.1% off;
    cut at 3 / lambda, 0.6%)."""
    t = np.arange(120) * 0.05
    j = 0.9 * np.exp(-2.5 * t) + 0.1 * np.exp(-1.5 * t)
    out = greenkubo.viscosity(t, j, np.full_like(t, 1e-4), omega0=0.0, v0=1.0, nu0=0.5, lambda_guess=2.5)
    exact = 0.9 / 2.5 + 0.1 / 1.5
    assert abs(out["eta_star"] - exact) < 0.003 * exact
    assert out["eta_star_fit"] < 0.99 * exact  # the exponential fit misses the slow part


def test_tail_at_the_rest_collision_rate():
    """J'(t) = 0.7 exp(-4 t) + 0.3 exp(-1.77 t), whose late part decays at nu(0) of elastic disks
    (``theory.rest_collision_rate``, sqrt(pi) for v0 = 1) and dominates at the cut-off: with the tail at
    min(lambda, nu(0)) the direct integral is within 0.2% of the exact value; with the early fitted rate it
    is more than 1% low."""
    t = np.arange(300) * 0.02  # fine steps: the trapezoids' error (lambda dt)^2 / 12 stays below 1e-4
    slow = float(theory.rest_collision_rate(1.0, 2))
    assert abs(slow - math.sqrt(math.pi)) < 1e-12
    assert abs(float(theory.rest_collision_rate(1.0, 3)) - 2 * math.sqrt(math.pi)) < 1e-12
    j = 0.7 * np.exp(-4.0 * t) + 0.3 * np.exp(-slow * t)
    exact = 0.7 / 4.0 + 0.3 / slow
    kw = {"omega0": 0.0, "v0": 1.0, "nu0": 0.5, "lambda_guess": 2.5}
    with_rest = greenkubo.viscosity(t, j, np.full_like(t, 1e-4), rest_rate=slow, **kw)["eta_star"]
    early = greenkubo.viscosity(t, j, np.full_like(t, 1e-4), **kw)["eta_star"]
    assert abs(with_rest - exact) < 2e-3 * exact, (with_rest, exact)
    assert early < 0.99 * exact, (early, exact)


def test_a_growing_correlation_is_refused():
    t = np.arange(120) * 0.05
    j = 0.5 * np.exp(0.1 * t)
    with pytest.raises(ValueError, match="does not decay"):
        greenkubo.viscosity(t, j, np.full_like(t, 1e-3), omega0=0.0, v0=1.0, nu0=0.5, lambda_guess=2.5)


def _synthetic(kind, c):
    if kind == "maxwell":
        return np.exp(-(c**2)) / np.pi
    # a distribution with (ln chi)' = -2c / (1 + (2c/A)^2)^(1/2): a Gaussian core and an exponential tail
    a = 4.0
    lnchi = -(a**2) / 2 * (np.sqrt(1 + (2 * c / a) ** 2) - 1)
    chi = np.exp(lnchi)
    return chi / np.sum(chi * 2 * np.pi * c * (c[1] - c[0]))


@pytest.mark.parametrize("kind", ["maxwell", "tail"])
def test_distribution_fit_recovers_the_log_derivative_and_the_j1_identity(kind):
    """Fitted to chi with counting errors (0.2% at the peak of the radial density), f(c) matches the true
    (ln chi)' where chi is measured, and J1(0) = <c_x^2 c_y^2 (-psi)> equals <c_x^2> = <c^2>/2 (integration
    by parts; 1/2 when c is in units of v0 = sqrt(2T)) within 0.2%."""
    dc = 0.025
    c = (np.arange(240) + 0.5) * dc
    chi = _synthetic(kind, c)
    rng = np.random.default_rng(1)
    radial = c * chi
    rel = 0.002 / np.sqrt(radial / radial.max())
    err = rel * chi
    noisy = chi * (1 + rel * rng.normal(size=c.size))
    theta, chi2 = distribution.fit_log_chi(c, noisy, err)
    f = np.asarray(distribution.fitted_log_derivative(theta, c))
    true = np.gradient(np.log(chi), c)
    sel = c < 3.0
    assert np.max(np.abs(f[sel] - true[sel])) < 0.05 * np.max(np.abs(true[sel]))
    # J1(0) = <c_x^2 c_y^2 (-psi)> v0^2 in 2-D: angular average of cos^2 sin^2 is 1/8
    psi = np.asarray(distribution.psi(theta, c))
    shell = 2 * np.pi * c * chi * dc
    j1 = np.sum(shell * c**4 / 8 * (-psi))
    exact = np.sum(shell * c**2) / 2
    assert abs(j1 / exact - 1) < 0.002, (j1, exact)
    assert chi2 < 3


def test_fit_handles_several_curves_at_once():
    c = (np.arange(200) + 0.5) * 0.025
    chi = np.stack([_synthetic("maxwell", c), _synthetic("tail", c)])
    theta, _ = distribution.fit_log_chi(c, chi, 0.01 * chi[0])
    one, _ = distribution.fit_log_chi(c, chi[1], 0.01 * chi[0])
    np.testing.assert_allclose(theta[1], one, rtol=1e-6, atol=1e-6)
    assert abs(float(distribution.parameters(theta[0])[0]) - 2) < 0.05  # kappa of a Maxwellian
    assert math.isfinite(distribution.tail_rate(theta[1]))


def test_integral_stops_at_the_last_lag_reached():
    """A short run reaches only the first lags (NaN beyond): the integral ends there with the exponential tail."""
    t = np.arange(120) * 0.05
    j = np.where(t < 1.0, np.exp(-2.0 * t), np.nan)
    assert abs(greenkubo.integral(t, j, omega0=0.5, lam=2.0) - 1 / 2.5) < 1e-3


def test_fit_reaches_the_least_squares_minimum_in_3d():
    """A 3-D distribution of the fitted form's family (Gaussian core, exponential tail, a c^4 / (1 + c^2) bend)
    with counting errors: at the least-squares minimum the reduced chi^2 of the right model is 1 within
    3 sqrt(2 / dof). Adam alone stopped at 1.83 here (and at 19.6 on a 3-D transport run at alpha = 0.8)."""
    dc = 0.025
    c = (np.arange(240) + 0.5) * dc
    shell = distribution.shell_volume(c - dc / 2, c + dc / 2, 3)
    chi = np.exp(-32.0 * (np.sqrt(1 + (c / 4) ** 2) - 1) - 0.03 * c**4 / (1 + c**2))
    chi /= np.sum(chi * shell)
    radial = chi * shell
    rel = 0.002 / np.sqrt(radial / radial.max())
    noisy = chi * (1 + rel * np.random.default_rng(1).normal(size=c.size))
    _, chi2 = distribution.fit_log_chi(c, noisy, rel * chi)
    dof = int(np.sum(rel < 0.2)) - distribution.N_PARAMS - 1
    assert abs(float(chi2) - 1) < 3 * math.sqrt(2 / dof), (float(chi2), dof)


def test_psi_is_the_documented_form_with_its_exponential_tail():
    """psi(c) = -(kappa + p c^2) / (1 + q c^2 + s c^4)^(3/4) (the module docstring; computed here with
    NumPy's power, the module uses square roots), and (ln chi)' = c psi tends to -tail_rate = -p / s^(3/4)."""
    theta = np.array([0.3, -1.0, 0.5, -2.0])
    kappa, p, q, s = np.exp(theta)  # the log-parameters
    c = np.linspace(0.0, 6.0, 61)
    expected = -(kappa + p * c**2) / (1 + q * c**2 + s * c**4) ** 0.75
    np.testing.assert_allclose(np.asarray(distribution.psi(theta, c)), expected, rtol=1e-13)
    far = float(np.asarray(distribution.fitted_log_derivative(theta, np.array([1e4])))[0])
    assert abs(far / -distribution.tail_rate(theta) - 1) < 1e-3, (far, distribution.tail_rate(theta))


@pytest.mark.parametrize("run", ["viscosity_d3_alpha0.6", "transport_d2_alpha0.8"])
def test_jackknife_subsets_reach_their_own_minimum(run):
    """A full sample and jackknife subsets of DSMC runs (tests/data/chi_jackknife.json) whose least chi^2 lies
    in another local minimum than the full sample's: searched from the full sample's end points, each subset
    reaches the chi^2 of its own search from every start (from the full sample's optimum alone they stopped
    0.2% to 2.5% above it)."""
    data = json.loads((Path(__file__).parent / "data" / "chi_jackknife.json").read_text())["curves"][run]
    c, chi, err = (np.asarray(data[k]) for k in ("c", "chi", "chi_err"))
    _, reduced = distribution.fit_log_chi(c, chi, err, jackknife=True)
    _, own = distribution.fit_log_chi(c, chi, err)
    np.testing.assert_allclose(reduced, own, rtol=1e-9)


@pytest.mark.parametrize("curve", ["d3_alpha0.2", "d2_alpha0.9"])
def test_fit_reaches_the_least_squares_minimum_of_a_dsmc_distribution(curve):
    """chi of DSMC runs (tests/data/chi_dsmc.json says which): the fit's chi^2 is the lowest that 96 further
    starts (kappa, p, q and s over up to seven decades) find in 300 iterations each. The fit before (Adam from
    the Maxwellian start, then 40 Levenberg-Marquardt steps) stopped 44% and 12% above it, and the
    Levenberg-Marquardt iterations of today's fit from the Maxwellian start alone 9.7 times above it at
    alpha = 0.9."""
    data = json.loads((Path(__file__).parent / "data" / "chi_dsmc.json").read_text())["curves"][curve]
    c, chi, err = (np.asarray(data[k]) for k in ("c", "chi", "chi_err"))
    theta, reduced = distribution.fit_log_chi(c, chi, err)
    log_chi, weight, ok = distribution.fit_inputs(chi, err)
    log_chi, weight = jnp.asarray(log_chi), jnp.asarray(weight)
    grid = tuple(jnp.asarray(x) for x in distribution.quadrature_grid(c))
    grid_k, grid_p, grid_q, grid_s = (1, 4), (0.01, 0.1, 1), (0.01, 0.1, 1, 10), (1e-6, 1e-3, 1, 10)
    starts = np.log([(k, p, q, s) for k in grid_k for p in grid_p for q in grid_q for s in grid_s])

    def search(theta0):
        state = distribution._start(theta0, grid, log_chi, weight)
        return distribution._levenberg_marquardt(state, grid, log_chi, weight, 300)[2]

    lowest = float(jnp.min(jax.jit(jax.vmap(search))(jnp.asarray(starts))))
    dof = int(ok.sum()) - distribution.N_PARAMS - 1
    assert float(reduced) * dof <= lowest * (1 + 1e-9), (float(reduced) * dof, lowest)


def test_a_tail_rate_beyond_the_data_is_not_measured():
    """The tail rate p / s^(3/4) is the fitted form's limit at large c; where s is tiny that limit lies far beyond
    the measured speeds (a fit at alpha = 0.6, N = 200 gave 5e24) and is reported as not measured, with its
    reason; a rate the data reach towards is kept."""
    c = (np.arange(200) + 0.5) * 0.025
    theta, _ = distribution.fit_log_chi(c, _synthetic("tail", c), 0.01 * _synthetic("tail", c))
    rate, reason = distribution.measured_tail_rate(theta, float(c[-1]))
    assert reason is None and rate == distribution.tail_rate(theta)
    far = np.array([0.3, -1.0, 0.5, -40.0])  # s = e^-40: the exponential regime starts near c = e^10
    rate, reason = distribution.measured_tail_rate(far, 4.0)
    assert rate is None and "tail_rate" in reason and "beyond the data" in reason
    assert distribution.tail_rate(far) > 1e12
    flat = np.array([0.3, -40.0, 0.5, 1.0])  # p = e^-40: a tail rate of 4e-18 where the data fall steeply
    rate, reason = distribution.measured_tail_rate(flat, 4.0)
    assert rate is None and "not within a factor" in reason


def _heat_identity_deviations(samples: int, per_sample: int, seed: int) -> np.ndarray:
    """(samples, 2): the deviations of <S_x Phi_mu,x> and <S_x Phi_kappa,x> from their exact values (the sample's
    <c^2>, <c^4>, ``jaxdsmc.transport``) for psi fitted as the analysis fits it (``viscosity.prepare``: the shell
    volumes given) to histograms of ``per_sample`` independent speeds from a known HCS-like chi of disks (the
    fitted form at alpha = 0.3: kappa 2.61, an exponential tail of rate 2.0), bins of 0.025, Poisson errors."""
    dim, dv, bins = 2, 0.025, 320
    theta = np.log([2.6056, 0.0093292, 0.21881, 0.00077061])
    fine = np.linspace(0.0, 10.0, 20001)
    f = np.asarray(distribution.fitted_log_derivative(theta, fine))
    radial = fine * np.exp(np.concatenate([[0.0], np.cumsum(0.5 * (f[1:] + f[:-1]) * np.diff(fine))]))
    cdf = np.concatenate([[0.0], np.cumsum(0.5 * (radial[1:] + radial[:-1]) * np.diff(fine))])
    edges = dv * np.arange(bins + 1)
    centres, shells = 0.5 * (edges[1:] + edges[:-1]), distribution.shell_volume(edges[:-2], edges[1:-1], dim)
    rng, out = np.random.default_rng(seed), []
    for _ in range(samples):
        c = np.interp(rng.random(per_sample), cdf / cdf[-1], fine)
        b = np.minimum((c / dv).astype(int), bins - 1)
        counts = np.bincount(b, minlength=bins)[:-1].astype(float)
        dens = counts / per_sample / shells
        err = dens / np.sqrt(np.maximum(counts, 1))
        fit = distribution.fit_log_chi(centres[:-1], dens, err, volumes=shells)[0]
        psi = (np.asarray(distribution.fitted_log_derivative(fit, centres)) / centres)[b]
        m2, m4 = np.mean(c**2), np.mean(c**4)
        s_c = (c**2 - (dim + 2) / 2) * c**2 / dim  # S_x c_x averaged over the components
        mu = np.mean(s_c * (1 + psi / 2)) - (m4 / dim - (dim + 2) / dim * m2 + (dim + 2) / 4)
        kappa = np.mean(s_c * ((psi - dim) - psi * c**2) / 2) - (2 / dim * m4 - (dim + 2) / dim * m2 + (dim + 2) / 4)
        out.append((mu, kappa))
    return np.array(out)


@pytest.mark.slow
def test_the_fit_leaves_the_heat_identities_unbiased_at_small_samples():
    """psi fitted to small histograms (120000 independent speeds each, 24 of them, seed 0) satisfies the heat
    flux's equal-time identities on average: the mean deviation of each within 3 standard errors of the mean
    (0.001 for mu, 0.01 for kappa). The fit with each shell's weight and cut from its own count (the analysis
    before 2026-12-25) was biased toward a heavier tail: +0.0046(8) for mu (+3% of its 0.154) and -0.032(7)
    for kappa (docs/validation.md, "The fit's bias at small samples")."""
    dev = _heat_identity_deviations(24, 120_000, 0)
    mean, sem = dev.mean(axis=0), dev.std(axis=0, ddof=1) / np.sqrt(dev.shape[0])
    assert np.all(np.abs(mean) < 3 * sem), (mean, sem)
    assert sem[0] < 0.0013, sem  # resolved: a bias of the former size would be > 3.5 standard errors
