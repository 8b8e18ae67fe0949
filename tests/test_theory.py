import numpy as np
import pytest

from jaxdsmc import theory


def test_check_values_of_physics_md():
    """The check values of docs/physics.md, "First Sonine approximations" (d = 2, standard a2), to 1e-5."""
    checks = {
        (0.6, "a2"): 0.03869,
        (0.6, "zeta0"): 0.80794,
        (0.8, "a2"): -0.02194,
        (0.8, "zeta0"): 0.44934,
    }
    for (alpha, name), value in checks.items():
        got = float(getattr(theory, name)(alpha, 2))
        assert abs(got - value) < 1e-5, (alpha, name, got)
    assert abs(float(theory.eta_star(0.6)) - 1.13949) < 1e-5
    assert abs(float(theory.eta_star(0.6, kind="modified")) - 1.11552) < 1e-5
    assert abs(float(theory.eta_star(0.8)) - 1.05699) < 1e-5
    assert abs(float(theory.eta_star(0.8, kind="modified")) - 1.06902) < 1e-5
    assert abs(float(theory.kappa_star(0.6)) - 1.51323) < 1e-5
    assert abs(float(theory.kappa_star(0.6, kind="modified")) - 1.33336) < 1e-5
    assert abs(float(theory.mu_star(0.6)) - 0.98055) < 1e-5
    assert abs(float(theory.mu_star(0.6, kind="modified")) - 0.79466) < 1e-5
    assert abs(float(theory.shear_decay_rate(0.6)) - 1.7958) < 1e-4


def test_nu0_and_elastic_limit():
    assert abs(theory.nu0(2) - np.sqrt(2 * np.pi)) < 1e-12
    assert abs(theory.nu0(3) - 1.6 * np.sqrt(2 * np.pi)) < 1e-12
    for d in (2, 3):
        assert abs(float(theory.eta_star(1.0, d)) - 1) < 1e-12
        assert abs(float(theory.kappa_star(1.0, d)) - 1) < 1e-12
        assert abs(float(theory.mu_star(1.0, d))) < 1e-12
        assert abs(float(theory.zeta0(1.0, d))) < 1e-12
    assert abs(float(theory.eta0(0.5, 2)) - 0.5 * np.sqrt(0.5 / np.pi)) < 1e-12


def test_vectorised_over_alpha():
    alphas = np.linspace(0.2, 1.0, 9)
    vec = np.asarray(theory.eta_star(alphas))
    one = np.array([float(theory.eta_star(a)) for a in alphas])
    np.testing.assert_allclose(vec, one, rtol=1e-14)


def test_bad_dimension_and_kind():
    with pytest.raises(ValueError, match="dim"):
        theory.a2(0.5, 4)
    with pytest.raises(ValueError, match="kind"):
        theory.eta_star(0.5, 2, kind="third")
