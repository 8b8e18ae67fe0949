"""The a + b/N fit of benchmarks/validation/j2_vs_n.py: it recovers known a and b; its errors and chi2 are honest."""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks" / "validation"))
import j2_vs_n  # noqa: E402

SIZES = np.array([100, 300, 1000, 3000, 10_000, 30_000, 100_000])
ERR = np.array([0.012, 0.010, 0.005, 0.005, 0.005, 0.006, 0.011])  # the error bars of a measured sweep


def test_fit_exact_on_noiseless_data():
    f = j2_vs_n.fit_inverse_n(SIZES, 0.04 + 2.5 / SIZES, ERR)
    assert f["a"] == pytest.approx(0.04, abs=1e-12) and f["b"] == pytest.approx(2.5, abs=1e-9)
    assert f["chi2"] == pytest.approx(0.0, abs=1e-18) and f["dof"] == 5
    assert f["chi2_b_only"] > 0 and f["dof_b_only"] == 6  # a = 0 cannot describe a != 0


def test_fit_errors_match_the_scatter_of_synthetic_sweeps():
    """4000 synthetic sweeps y = a + b/N + Gaussian noise of the stated errors (fixed seed): the mean of the fitted
    a and b within 3 standard errors of the truth, their scatter equal to the quoted a_err, b_err within 3 standard
    errors of a standard deviation (1/sqrt(2 M) relative), and the mean chi2 equal to the degrees of freedom within
    3 standard errors (sqrt(2 dof / M)); with a = 0 in the data the a = 0 fit's chi2 has its own dof."""
    rng = np.random.default_rng(7)
    m, a, b = 4000, 0.03, 1.5
    fits = [j2_vs_n.fit_inverse_n(SIZES, a + b / SIZES + ERR * rng.standard_normal(SIZES.size), ERR) for _ in range(m)]
    for key, true in (("a", a), ("b", b)):
        x = np.array([f[key] for f in fits])
        quoted = fits[0][f"{key}_err"]
        assert abs(x.mean() - true) < 3 * quoted / np.sqrt(m)
        assert abs(x.std(ddof=1) / quoted - 1) < 3 / np.sqrt(2 * m)
    chi2 = np.array([f["chi2"] for f in fits])
    assert abs(chi2.mean() - 5) < 3 * np.sqrt(2 * 5 / m)
    zero = [j2_vs_n.fit_inverse_n(SIZES, b / SIZES + ERR * rng.standard_normal(SIZES.size), ERR) for _ in range(m)]
    chi2_b = np.array([f["chi2_b_only"] for f in zero])
    assert abs(chi2_b.mean() - 6) < 3 * np.sqrt(2 * 6 / m)
    assert abs(np.mean([f["b_only"] for f in zero]) - b) < 3 * zero[0]["b_only_err"] / np.sqrt(m)


def test_fit_needs_three_sizes():
    with pytest.raises(ValueError, match="at least 3 sizes"):
        j2_vs_n.fit_inverse_n([100, 1000], [0.1, 0.05], [0.01, 0.01])
