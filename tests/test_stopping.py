"""The stopping rule of ``--target-error`` (``experiments.stops``) and the coverage of the error bars of the runs
that stop themselves (docs/reliability.md, "Runs that stop themselves"); fixed seeds, tolerances in standard
errors."""

import math

import numpy as np
import pytest

import jaxdsmc as jd
from jaxdsmc import experiments


def test_the_first_check_sets_the_length():
    """The first check with a finite error (e1 at L1) sets the length L1 (e1 / target)^2, and the first check from
    there stops the run whatever its error; nothing stops it before; a first check within the target stops it at
    once."""
    checks = [(100.0, math.inf), (150.0, 0.04)]  # the first check's error not measurable: the next one decides
    assert experiments.pilot_length(checks, 0.02) == pytest.approx(150.0 * 4)
    assert experiments.pilot_length(checks[:1], 0.02) == math.inf and not experiments.stops([], 0.02)
    assert not experiments.stops(checks, 0.02)
    assert not experiments.stops([*checks, (450.0, 0.01)], 0.02)  # within the target, but short of 600
    assert experiments.stops([*checks, (450.0, 0.01), (600.0, 0.021)], 0.02)  # at 600, above the target
    assert experiments.stops([(150.0, 0.019)], 0.02)
    assert experiments.pilot_length([(150.0, 0.04)], 1e-300) == math.inf  # not an OverflowError
    # a length on the grid computed in another order: 3 (0.07 / 0.01)^2 is 147.00000000000006 in floating point
    assert 3 * (0.07 / 0.01) ** 2 > 147 and experiments.stops([(3, 0.07), (147, 0.011)], 0.01)


def _first_within(checks, target: float) -> bool:
    """The rule before 2026-12-25, the counterexample of the coverage test: stop at the first check within the
    target."""
    return checks[-1][1] <= target


def _synthetic_coverage(rule, runs: int = 4000, replicas: int = 16) -> tuple[float, float]:
    """Runs of a model where the rule alone decides coverage: at the checks (lengths 4, 6, ..., 80; the target is
    reached at length 20), the value's error is sigma(L) = target sqrt(20 / L) times a Brownian path's mean, and
    its reported error sigma(L) s_L with s_L^2 ~ chi2_15 / 15, independent at every check and of the value: the
    jackknife over 16 replicas, with a new fit at every check. Over a fixed length, or a length set before the
    reported error is seen, |value - truth| / error is Student's t with 15 degrees of freedom. Returns the fractions
    of runs stopped by ``rule(checks, target)`` within 1 and 2 reported errors of the truth."""
    rng = np.random.default_rng(11)
    target, lengths = 0.01, np.arange(4.0, 81.0, 2.0)
    steps = rng.standard_normal((runs, lengths.size)) * np.sqrt(np.diff(lengths, prepend=0.0))
    sigma = target * np.sqrt(20.0 / lengths)
    deviation = sigma * np.cumsum(steps, axis=1) / np.sqrt(lengths)  # (value - truth): sigma(L) x a N(0, 1) path
    error = sigma * np.sqrt(rng.chisquare(replicas - 1, (runs, lengths.size)) / (replicas - 1))
    z = []
    for dev, err in zip(deviation, error, strict=True):
        checks = []
        for k, length in enumerate(lengths):
            checks.append((length, err[k]))
            if rule(checks, target) or k == lengths.size - 1:
                z.append(abs(dev[k]) / err[k])
                break
    z = np.array(z)
    return float(np.mean(z < 1)), float(np.mean(z < 2))


#: Student's t with 15 degrees of freedom: P(|t| < 1), P(|t| < 2).
T15_WITHIN = (0.66687, 0.93614)


@pytest.mark.parametrize("rule", [experiments.stops, _first_within], ids=["stops", "first_within"])
def test_the_rule_does_not_select_the_error_it_reports(rule):
    """On the model of ``_synthetic_coverage``, ``experiments.stops`` covers as a fixed-length run does (Student's
    t with 15 degrees of freedom, within 3 binomial standard errors of 4000 runs), since its length depends on the
    first check only; the rule before it (``_first_within``), which stops where the reported error first dips
    below the target, does not: within 1 and 2 errors 0.55 and 0.87 (binomial standard errors 0.008, 0.005)."""
    w1, w2 = _synthetic_coverage(rule)
    n = 4000
    ok = [abs(w - p) <= 3 * math.sqrt(p * (1 - p) / n) for w, p in zip((w1, w2), T15_WITHIN, strict=True)]
    assert all(ok) == (rule is experiments.stops), (rule, w1, w2)


#: The coverage test's size (that of benchmarks/results/stopping_coverage_viscosity_pilot.json, whose seeds 300-339
#: it reruns): viscosity at alpha = 0.6, 200 particles x 16 replicas, a target of 1% (where the rule before
#: 2026-12-25 undercovered: docs/reliability.md, "Runs that stop themselves"), against the weighted mean of three
#: long runs at that size (the table's reference: 1.1055 +- 0.0020).
COVERAGE = {"particles": 200, "replicas": 16, "alpha": 0.6, "target": 0.01, "cap": 6000.0, "seeds": range(300, 340)}
REFERENCE = (1.1055, 0.0020)


@pytest.mark.slow
def test_runs_that_stop_themselves_cover():
    """The error bars of viscosity runs that stop themselves at a target error cover the reference: within 1
    error at least 0.683 and within 2 at least 0.954 of the runs, each less 3 binomial standard errors of 40 runs
    (one-sided); the reference's error is added to each run's in quadrature. These 40 runs give 0.65 and 1.00.
    What 40 seeds resolve: errors reported 0.7 times too small fail it (within 2 errors 0.85 of these runs,
    against at least 0.855), 0.8 times do not (0.925), nor does the old rule's shortfall at 1% (0.87 within 2
    over 100 seeds): the synthetic test above is the one that tells the rules apart. About 9 min of CPU."""
    c = COVERAGE
    scene = jd.Scene(particles=c["particles"], replicas=c["replicas"])
    z = []
    for seed in c["seeds"]:
        r = experiments.viscosity(
            scene, c["alpha"], time=c["cap"], target_error=c["target"], seed=seed, progress=False
        )[0]
        assert r.time < c["cap"]
        z.append(abs(r.eta_star - REFERENCE[0]) / math.hypot(r.eta_star_err, REFERENCE[1]))
    n, z = len(z), np.array(z)
    assert np.mean(z < 1) >= 0.683 - 3 * math.sqrt(0.683 * 0.317 / n), np.mean(z < 1)
    assert np.mean(z < 2) >= 0.954 - 3 * math.sqrt(0.954 * 0.046 / n), np.mean(z < 2)
