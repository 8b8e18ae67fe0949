"""Finite-difference sensitivities of the steady state (``jaxdsmc.differences``)."""

import numpy as np
import pytest

import jaxdsmc as jd
from jaxdsmc import differences, experiments


def _derivative(kind: str, order: int, f, x: float, h: float) -> float:
    offsets, fourth, second = differences.STENCILS[kind]
    weights = np.array(fourth) / 12 if order == 4 else np.array(second) / 2
    return float(np.dot(weights, [f(x + k * h) for k in offsets]) / h)


@pytest.mark.parametrize("kind", sorted(differences.STENCILS))
def test_stencils_converge_at_their_order(kind):
    """Each stencil differentiates exp exactly in the limit, with the error falling as h^4 (fourth order) and
    h^2 (the second-order stencil whose difference is reported as the step bias): halving h divides it by
    16 and 4 within 10%."""
    x = 0.3
    for order in (4, 2):
        err = [abs(_derivative(kind, order, np.exp, x, h) - np.exp(x)) for h in (0.08, 0.04)]
        assert err[0] / err[1] == pytest.approx(2.0**order, rel=0.1), (kind, order, err)


@pytest.mark.parametrize("alpha,kind", [(0.6, "central"), (0.99, "backward"), (0.02, "forward"), (1.0, "backward")])
def test_stencil_points_stay_in_range(alpha, kind):
    """alpha within 2h of a bound gets the one-sided stencil, whose points all lie in [0, 1]."""
    h = differences.STEP_ALPHA
    assert differences.stencil(alpha, h, 0.0, 1.0) == kind
    points = [alpha + k * h for k in differences.STENCILS[kind][0]]
    assert min(points) >= 0 and max(points) <= 1


def test_alpha_derivative_agrees_with_an_independent_measurement():
    """dT_st/dalpha at alpha = 0.6, N = 100 against the central differences of docs/differentiability.md
    (1.928 +- 0.007: other seeds, 64 replicas, h = 0.03), within 4 combined standard errors; the removed
    second-order step bias of dT_st/dalpha measured positive (the three-point difference at h = 0.04 is about
    2% high). The identity omega0 dT_st/domega0 = 2 T_st in the form dzeta0/domega0 = 0 (zeta0 = 2 omega0 /
    sqrt(2 T_st)), within 4 standard errors."""
    omega0 = experiments.default_omega0(0.6, 2)
    out = differences.steady(jd.Scene(particles=100, replicas=16), 0.6, omega0, time=300, transient=15, progress=False)
    d = out["temperature"]["alpha"]
    assert abs(d["value"] - 1.928) < 4 * np.hypot(d["err"], 0.007) and d["err"] < 0.05, d
    assert d["step_bias_second_order"] > 3 * d["step_bias_second_order_err"], d
    assert out["stencils"] == {"alpha": "central", "omega0": "central"} and out["points"] == 8
    z = out["zeta0"]["omega0"]
    assert abs(z["value"]) < 4 * z["err"] and z["err"] < 0.05, z


@pytest.mark.slow
@pytest.mark.parametrize("time", [1500.0, 20000.0])
def test_omega0_identity_holds_at_every_run_length(time):
    """The default estimator has no window, so no window bias at any run length: the identity
    omega0 dT_st/domega0 = 2 T_st, as dzeta0/domega0 = 0, within 3 standard errors at t = 1500 and 20000
    (alpha = 0.6, N = 100, 16 replicas), with the error falling as the run grows."""
    omega0 = experiments.default_omega0(0.6, 2)
    out = differences.steady(jd.Scene(particles=100, replicas=16), 0.6, omega0, time=time, transient=15, progress=False)
    z = out["zeta0"]["omega0"]
    assert abs(z["value"]) < 3 * z["err"], z
    assert z["err"] < (0.03 if time < 5000 else 0.01), z
