"""The stopping rule of ``--target-error`` (``experiments.stops``) and the coverage of the error bars of the runs
that stop themselves (docs/reliability.md, "Runs that stop themselves"); fixed seeds, tolerances in standard
errors."""

import pytest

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
