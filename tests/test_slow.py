"""Heavier statistical validations: ``pytest -m slow`` (about 4 minutes on 2 cores)."""

import json
import subprocess
import sys

import numpy as np
import pytest

import jaxdsmc as jd
from jaxdsmc import experiments

pytestmark = pytest.mark.slow


@pytest.mark.ci
def test_reproduce_quick(tmp_path):
    """The paper's sweep at the quick size: J1(0) = v0^2/2 within 4 sigma at every alpha, eta* follows the
    first Sonine curves within 5% + 3 sigma for alpha >= 0.5, and J'(0) exceeds 1/2 at alpha = 0.2 (the
    paper's Fig. 3), by more than 4 standard errors."""
    out = tmp_path / "quick"
    proc = subprocess.run(
        [sys.executable, "-m", "jaxdsmc.cli", "reproduce", "--out", str(out), "--quick", "--quiet"],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert proc.returncode == 0, proc.stderr
    results = {r["alpha"]: r for r in json.loads((out / "results.json").read_text())}
    for r in results.values():
        assert abs(r["j1_0"] - r["v0"] ** 2 / 2) < 4 * r["j1_0_err"], r["alpha"]
        if r["alpha"] >= 0.5:
            near = min(abs(r["eta_star"] - r["eta_star_sonine"]), abs(r["eta_star"] - r["eta_star_modified_sonine"]))
            assert near < 0.05 * r["eta_star_sonine"] + 3 * r["eta_star_err"], r["alpha"]
    r = results[0.2]
    assert (r["j_prime_0"] / r["v0"] ** 2 - 0.5) > 4 * r["j_prime_0_err"] / r["v0"] ** 2


def test_elastic_disks_headlines_against_chapman_enskog():
    """alpha = 1, d = 2, N = 2000 (16 replicas, t = 8000, seed 7, about 6 minutes): the headlines, the direct
    integrals, within 3 standard errors of the Chapman-Enskog eta* = 1.021971 and kappa* = 1.029724 (D. M.
    Gass, J. Chem. Phys. 54, 1898 (1971)) at errors below 0.6%, and eta* resolved from the first Sonine value 1
    (more than 3 standard errors); the paper's exponential fit of eta* more than 3 standard errors below
    Chapman-Enskog (measured: 1.0200(47), 1.0154(58) and the fit 1.0064(33); docs/validation.md)."""
    scene = jd.Scene(particles=2000, replicas=16)
    (r,) = experiments.transport(scene, 1.0, time=8000.0, seed=7, progress=False)
    for key, exact in (("eta_star", 1.021971), ("kappa_star", 1.029724)):
        assert abs(r[key] - exact) < 3 * r[f"{key}_err"] and r[f"{key}_err"] < 0.006 * exact, (key, r[key])
    assert r["eta_star"] - 1.0 > 3 * r["eta_star_err"]
    assert 1.021971 - r["eta_star_fit"] > 3 * r["eta_star_fit_err"], r["eta_star_fit"]


@pytest.mark.ci
@pytest.mark.parametrize("alpha", [0.9, 0.6, 0.2])
def test_steady_and_cooling_agree_at_the_paper_size(alpha):
    """N = 10^4: zeta0 of the steady state (Eq. 10) and of Haff's law agree within 4 sigma, and a2 of both."""
    scene = jd.Scene(particles=10_000, replicas=16)
    s = experiments.steady(scene, alpha, time=150.0, seed=32, progress=False)
    c = experiments.cool(scene, alpha, time=40.0 if alpha > 0.5 else 25.0, seed=33, progress=False)
    assert abs(s["zeta0"] - c["zeta0"]) < 4 * np.hypot(s["zeta0_err"], c["zeta0_err"])
    assert abs(s["a2"] - c["a2"]) < 4 * np.hypot(s["a2_err"], c["a2_err"])


@pytest.mark.ci
def test_heat_flux_equal_time_checks_at_three_alphas():
    """The exact equal-time values <S_x Phi_kappa,x>(0) = (d+2)(1 + 2 a2)/4, <S_x Phi_mu,x>(0) = (d+2) a2/4 and
    J1(0) = v0^2/2 of the sampled distribution, within 3 standard errors at alpha = 0.9, 0.6, 0.3 (d = 2,
    issue 9): the fitted (ln chi)' is good enough for the heat fluxes."""
    scene = jd.Scene(particles=1000, replicas=16)
    for r in experiments.transport(scene, np.array([0.9, 0.6, 0.3]), time=600.0, seed=1, progress=False):
        for kind in ("kappa", "mu"):
            dev, err = r[f"g_{kind}_self_0_deviation"], r[f"g_{kind}_self_0_deviation_err"]
            assert abs(dev) < 3 * err, (r["alpha"], kind, dev, err)
        assert abs(r["j1_0_deviation"]) < 3 * r["j1_0_deviation_err"], r["alpha"]


def test_elastic_hard_spheres():
    """d = 3, alpha = 1, omega0 = 0 (N = 500, 32 replicas, t = 4000, seed 11, about 4 minutes): the headlines,
    the direct integrals, within 3 standard errors of the Chapman-Enskog hard-sphere values beyond the first
    Sonine approximation, eta* = 1.016034 and kappa* = 1.025218 (Chapman and Cowling, The Mathematical Theory
    of Non-uniform Gases, 3rd ed., Ch. 10), at errors below 0.5%; mu* = 0. Before the time origins sat at the
    fold instant this run gave eta* = 1.0109(30) (docs/validation.md)."""
    scene = jd.Scene(dim=3, particles=500, replicas=32)
    (r,) = experiments.transport(scene, 1.0, time=4000.0, seed=11, progress=False)
    for key, exact in (("eta_star", 1.016034), ("kappa_star", 1.025218)):
        assert abs(r[key] - exact) < 3 * r[f"{key}_err"] and r[f"{key}_err"] < 0.005 * exact, (key, r[key])
    assert r["mu_star_fit"] == 0.0
