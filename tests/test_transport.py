"""kappa* and mu* by Green-Kubo (docs/physics.md, "Green-Kubo for the heat flux"): the estimators on synthetic
correlations with known answers, and a small DSMC run (fixed seed, tolerances in standard errors)."""

import math

import numpy as np
import pytest

import jaxdsmc as jd
from jaxdsmc import experiments, theory, transport


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("alpha", [0.9, 0.4])
def test_first_sonine_correlations_give_the_first_sonine_coefficients(dim, alpha):
    """G_kappa(s) = (d+2)(1 + 2 a2)/4 exp(-lambda s), G_mu(s) = (d+2) a2/4 exp(-lambda s) with the first-Sonine
    lambda = nu0 (nu_kappa* - 3 zeta*/2) and omega0 = zeta0/2: both estimators give theory.kappa_star and
    theory.mu_star (a check of the normalisations and of the exp(+omega0 s) and (exp(omega0 s) - 1) terms)
    within the trapezoid error of the lag grid (0.3%)."""
    a2 = float(theory.a2(alpha, dim))
    lam, omega0 = float(theory.heat_decay_rate(alpha, dim)), float(theory.zeta0(alpha, dim)) / 2
    t = np.arange(400) * 0.05
    g_k = (dim + 2) * (1 + 2 * a2) / 4 * np.exp(-lam * t)
    g_mu = (dim + 2) * a2 / 4 * np.exp(-lam * t)
    out = transport.coefficients(
        t, g_k, g_mu, 1e-4 * g_k, omega0=omega0, v0=1.0, nu0=theory.nu0(dim), dim=dim, lambda_guess=lam
    )
    kappa, mu = float(theory.kappa_star(alpha, dim)), float(theory.mu_star(alpha, dim))
    assert abs(out["lambda_kappa"] / lam - 1) < 1e-6
    for key in ("kappa_star_fit", "kappa_star"):
        assert abs(out[key] / kappa - 1) < 0.003, (key, out[key], kappa)
    for key in ("mu_star_fit", "mu_star"):
        assert abs(out[key] / mu - 1) < 0.003, (key, out[key], mu)


def test_a_growing_kappa_integrand_is_refused():
    t = np.arange(200) * 0.05
    g = np.exp(-0.3 * t)
    with pytest.raises(ValueError, match="does not decay"):
        transport.coefficients(t, g, 0 * g, 1e-3 * g, omega0=0.5, v0=1.0, nu0=2.5, dim=2, lambda_guess=1.0)


@pytest.fixture(scope="module")
def results():
    scene = jd.Scene(particles=500, replicas=8)
    out = experiments.transport(scene, np.array([1.0, 0.6]), time=200.0, seed=5, progress=False)
    return {r["alpha"]: r for r in out}


def test_equal_time_identities(results):
    """<S_x Phi_kappa,x>(0) = (d+2)(1 + 2 a2)/4 and <S_x Phi_mu,x>(0) = (d+2) a2/4 for the sampled distribution,
    within 3 standard errors: the fitted psi is good enough for the heat fluxes."""
    r = results[0.6]
    for kind in ("kappa", "mu"):
        dev, err = r[f"g_{kind}_self_0_deviation"], r[f"g_{kind}_self_0_deviation_err"]
        assert abs(dev) < 3 * err, (kind, dev, err)
    assert r["g_kappa_self_0_err"] < 0.01 * r["g_kappa_self_0"]
    assert abs(r["a2_origins"] - r["a2"]) < 0.01  # the pooled a2 is the a2 of the gas, up to O(1/N)


@pytest.mark.slow
@pytest.mark.ci
@pytest.mark.parametrize("origins", ["natural", "decorrelated"])
def test_equal_time_identities_in_3d(origins):
    """d = 3 (alpha = 0.6, N = 400, 8 replicas, t = 150), both routes' time origins: J1(0) = v0^2/2 within 3
    standard errors, and with the natural origins <S_x Phi_kappa,x>(0) = (d+2)(1 + 2 a2)/4 and <S_x Phi_mu,x>(0)
    = (d+2) a2/4 (the decorrelated origins' heat-flux checks are measured, not exact at this size: mu's was 3
    standard errors off). The spheres' speed shells, fitted psi and heat-flux weights are not the disks'."""
    scene = jd.Scene(dim=3, particles=400, replicas=8)
    (r,) = experiments.transport(scene, np.array([0.6]), time=150.0, seed=7, progress=False, origins=origins)
    assert abs(r["j1_0_deviation"]) < 3 * r["j1_0_deviation_err"], (r["j1_0_deviation"], r["j1_0_deviation_err"])
    assert r["j1_0_deviation_err"] < 0.005 * r["v0"] ** 2 / 2
    for kind in ("kappa", "mu") if origins == "natural" else ():
        dev, err = r[f"g_{kind}_self_0_deviation"], r[f"g_{kind}_self_0_deviation_err"]
        assert abs(dev) < 3 * err and err < 0.01 * r["g_kappa_self_0"], (kind, dev, err)


def test_elastic_limit(results):
    """alpha = 1, omega0 = 0: kappa* (direct integral) within 4 standard errors of the Chapman-Enskog value
    for hard disks, 1.029 times the first Sonine one (D. M. Gass, J. Chem. Phys. 54, 1898 (1971)); mu* = 0
    (Phi_mu = 0 for the Maxwellian)."""
    r = results[1.0]
    assert abs(r["kappa_star"] - 1.029) < 4 * r["kappa_star_err"], r["kappa_star"]
    assert r["kappa_star_err"] < 0.1
    assert r["mu_star_fit"] == 0.0


def test_kappa_prime_and_the_distinct_parts(results):
    """kappa'* = kappa* - mu*/2 (the combination the heat-flux force measures), by the direct integrals and by the
    fits, with a jackknife error that holds the two estimates' correlation (below the uncorrelated sum of the two);
    the distinct parts of the equal-time correlations are G(0) minus their one-particle parts."""
    r = results[0.6]
    for e in ("", "_fit"):
        assert r[f"kappa_prime_star{e}"] == pytest.approx(r[f"kappa_star{e}"] - r[f"mu_star{e}"] / 2, rel=1e-12)
        assert 0 < r[f"kappa_prime_star{e}_err"] < math.hypot(r[f"kappa_star{e}_err"], r[f"mu_star{e}_err"] / 2)
    for kind in ("kappa", "mu"):
        assert r[f"g_{kind}_distinct_0"] == pytest.approx(r[f"g_{kind}_0"] - r[f"g_{kind}_self_0"], abs=1e-12)
        assert r[f"g_{kind}_distinct_0_err"] > 0


def test_keys_and_shear_part(results):
    r = results[0.6]
    for key in (
        "kappa_star_fit", "kappa_star_fit_err", "kappa_star", "kappa_star_err",
        "mu_star_fit", "mu_star_fit_err", "mu_star", "mu_star_err",
        "kappa_star_sonine", "kappa_star_modified_sonine", "mu_star_sonine", "mu_star_modified_sonine",
        "eta_star_fit", "eta_star_fit_err", "eta_star", "j1_0",
    ):  # fmt: skip
        assert key in r
    assert abs(r["j1_0"] / (r["v0"] ** 2 / 2) - 1) < 3 * r["j1_0_err"] / r["j1_0"]


def test_the_elastic_gas_stops_at_its_target_error():
    """alpha = 1: mu* is exactly 0 and left out of the target, so eta* and kappa* decide; the run stops at the
    first check whose errors are within the target, long before the cap (a mu* of 0 was read as "not measured"
    and no check was ever made: the run went to its cap, issue 35). The target is generous, 0.9: the first check
    (relative errors near 0.3 at this size) passes on any trajectory."""
    scene = jd.Scene(particles=100, replicas=2)
    r = experiments.transport(scene, 1.0, time=400.0, seed=0, target_error=0.9, progress=False)[0]
    assert r.mu_star == 0.0 and r.convergence, r.convergence
    assert r.time < 400.0 and r.convergence[-1][0] == r.time and r.convergence[-1][2] <= 0.9
    assert max(r.eta_star_err / r.eta_star, r.kappa_star_err / r.kappa_star) == r.convergence[-1][2]
