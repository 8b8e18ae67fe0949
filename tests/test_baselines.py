"""The benchmark baselines implement the same physics: momentum conserved, the acceptance of jaxdsmc."""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import baselines  # noqa: E402


@pytest.mark.parametrize("dim", [2, 3])
def test_numpy_baseline(dim):
    v = baselines.maxwellian(2000, dim, 0)
    p0 = v.sum(0)
    cand, acc, out = baselines.numpy_steady(v.copy(), 0.6, 0.0, 20_000, 1)
    assert cand == 20_000 and 0.1 < acc / cand < 0.35
    np.testing.assert_allclose(out.sum(0), p0, atol=1e-9)
    assert (out**2).sum() < (v**2).sum()  # inelastic, no streaming: the gas cools


def test_numba_baseline():
    pytest.importorskip("numba")
    v = baselines.maxwellian(2000, 2, 0)
    cand, acc, out = baselines.numba_steady(v.copy(), 0.6, 0.0, 20_000, 1)
    assert 0.1 < acc / cand < 0.35
    np.testing.assert_allclose(out.sum(0), v.sum(0), atol=1e-9)


def _pair_speeds(dim):
    """Six fixed velocities spanning the classes (speeds 0.1 to 3 thermal speeds)."""
    rng = np.random.default_rng(3)
    u = rng.normal(size=(6, dim))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    return u * np.array([0.1, 0.35, 0.8, 1.2, 2.0, 3.0])[:, None]


@pytest.mark.parametrize("dim", [2, 3])
def test_speed_classes_collide_every_pair_at_the_serial_rate(dim):
    """With the velocities frozen (alpha = -1: no impulse), particle i collides at beta sum_j |g_ij| / (N - 1)
    per unit internal time, as in serial DSMC with one bound: the class law and its time per candidate."""
    v = _pair_speeds(dim)
    n = len(v)
    counts = np.zeros(n, np.int64)
    acc, bad, tau = baselines.classes_run(v.copy(), -1.0, 0.0, 60_000, 1, 8, counts)
    g = np.linalg.norm(v[:, None] - v[None], axis=-1)
    expected = baselines.BETA[dim] * g.sum(1) / (n - 1) * tau
    assert bad == 0 and counts.sum() == 2 * acc
    z = (counts - expected) / np.sqrt(expected)  # Poisson errors bound the binomial ones
    assert np.max(np.abs(z)) < 4, (counts, expected)
    # and the classes do cut the waste: one bound (2 max|v|) would accept <|g|> / (2 max|v|) of the candidates
    one_bound = g.sum() / (n * (n - 1)) / (2 * np.linalg.norm(v, axis=1).max())
    assert acc / 60_000 > 1.5 * one_bound


def test_speed_classes_follow_the_speeds():
    """Inelastic collisions under streaming: every particle's class keeps bounding its speed after it collides
    (no candidate's |g| above its bound: ``violated``), momentum is conserved, the collisions per unit internal
    time in the steady state are those of one global bound (batch means over 10 pieces after a warm-up, within 4
    combined standard errors), and
    the classes accept over 1.5 times as many candidates as one bound."""
    omega0 = 0.4  # of the order of zeta0 / 2 at alpha = 0.6 (Eq. 7 of the seed paper)
    runs = {}
    for classes in (1, 12):
        v = baselines.maxwellian(60, 2, 0)  # total momentum zero
        counts = np.zeros(60, np.int64)
        baselines.classes_run(v, 0.6, omega0, 12_000, 9, classes, counts)  # to the steady state (50+ per particle)
        counts[:] = 0
        pieces = [baselines.classes_run(v, 0.6, omega0, 6000, 10 + k, classes, counts) for k in range(10)]
        acc, bad, tau = (np.array(x, float) for x in zip(*pieces, strict=True))
        assert bad.sum() == 0 and counts.sum() == 2 * acc.sum()
        np.testing.assert_allclose(v.sum(0), 0, atol=1e-9)
        rate = acc / tau
        runs[classes] = (rate.mean(), rate.std(ddof=1) / np.sqrt(rate.size), acc.sum() / 60_000)
    (r1, e1, a1), (r12, e12, a12) = runs[1], runs[12]
    assert abs(r12 - r1) < 4 * np.hypot(e1, e12), runs
    assert a12 > 1.5 * a1, runs
