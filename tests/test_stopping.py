"""The stopping rule of ``--target-error`` (``experiments.stops``) and the coverage of the error bars of the runs
that stop themselves (docs/reliability.md, "Runs that stop themselves"); fixed seeds, tolerances in standard
errors."""

import math

import numpy as np
import pytest

import jaxdsmc as jd
from jaxdsmc import experiments


def test_a_run_goes_on_past_its_first_check_within_the_target():
    """Within the target first at length 300: no stop before (1 + past) x 300, and the first check from there
    within the target stops the run; one above it there does not."""
    past, first = 1.0, 300.0
    checks = [(150.0, 0.05), (first, 0.018)]
    assert not experiments.stops(checks, 0.02, past)
    assert experiments.continue_to(checks, 0.02, past) == pytest.approx((1 + past) * first)
    assert not experiments.stops([*checks, (450.0, 0.015)], 0.02, past)
    assert not experiments.stops([*checks, (600.0, 0.021)], 0.02, past)
    assert experiments.stops([*checks, (600.0, 0.019)], 0.02, past)
    assert experiments.stops([*checks, (600.0, 0.021), (900.0, 0.019)], 0.02, past)
    # past = 0: the first check within the target stops the run
    assert experiments.stops(checks, 0.02, 0.0) and not experiments.stops(checks[:1], 0.02, 0.0)
    assert experiments.continue_to(checks[:1], 0.02, past) == 0.0 and not experiments.stops([], 0.02, past)


def test_a_length_on_the_grid_is_not_just_short():
    """A continuation to (1 + past) x first that lands on a length of the grid stops there, whatever the rounding
    of the product: past = 0.12 from 25 batches is 28.000000000000004 in floating point, and 28 batches stop."""
    checks = [(25, 0.01), (28, 0.01)]
    assert (1 + 0.12) * 25 > 28 and experiments.stops(checks, 0.02, 0.12)


#: The coverage test's size (that of benchmarks/results/stopping_coverage_viscosity.json, seeds 0-39): viscosity at
#: alpha = 0.6, 200 particles x 16 replicas, a target of 2% (where today's rule covers, in the table of
#: docs/reliability.md, "Runs that stop themselves"), against that file's reference run (the rule at 0.02 / 6).
COVERAGE = {"particles": 200, "replicas": 16, "alpha": 0.6, "target": 0.02, "cap": 6000.0, "seeds": 40}


@pytest.mark.slow
def test_runs_that_stop_themselves_cover():
    """The error bars of viscosity runs that stop themselves at a target error cover the reference: within 1
    error at least 0.683 and within 2 at least 0.954 of the runs, each less 3 binomial standard errors of 40 runs
    (one-sided); the reference's error is added to each run's in quadrature. Errors reported 0.8 times too small
    fail it (within 2 errors 0.80 of these runs, against at least 0.855)."""
    c = COVERAGE
    scene = jd.Scene(particles=c["particles"], replicas=c["replicas"])
    ref = experiments.viscosity(
        scene, c["alpha"], time=c["cap"] * 36, target_error=c["target"] / 6, seed=10**9, progress=False
    )[0]
    z = []
    for seed in range(c["seeds"]):
        r = experiments.viscosity(
            scene, c["alpha"], time=c["cap"], target_error=c["target"], seed=seed, progress=False
        )[0]
        assert r.target_reached
        z.append(abs(r.eta_star - ref.eta_star) / math.hypot(r.eta_star_err, ref.eta_star_err))
    n, z = len(z), np.array(z)
    assert np.mean(z < 1) >= 0.683 - 3 * math.sqrt(0.683 * 0.317 / n), np.mean(z < 1)
    assert np.mean(z < 2) >= 0.954 - 3 * math.sqrt(0.954 * 0.046 / n), np.mean(z < 2)
