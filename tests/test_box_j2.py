"""The equal-time velocity correlations J'(0), J1(0), J2(0) of Eqs. 28-29 of the seed paper in a box scene
(``FluxCorrelation`` in ``Scene(box=...)``; docs/j2.md, "In the box: local collisions").

Statistical checks in standard errors from the replicas (jackknife), fixed seeds.
"""

import math

import pytest

import jaxdsmc as jd
from jaxdsmc import experiments
from jaxdsmc._validate import BadInput
from jaxdsmc.correlations import FluxCorrelation

Z = 3.0  # standard errors allowed


def _reduced(r) -> dict[str, tuple[float, float]]:
    """J'(0), J1(0), J2(0) and their errors in units of v0_st^2 (v0_st = 2 omega0 / zeta0, Eq. 10)."""
    assert r["j2_0"] is not None and r["zeta0"] is not None, r["warnings"]  # measured, or the reason
    v2 = (2 * r["omega0"] / r["zeta0"]) ** 2
    return {k: (r[k] / v2, r[f"{k}_err"] / v2) for k in ("j_prime_0", "j1_0", "j2_0")}


@pytest.mark.slow
def test_one_cell_box_has_the_homogeneous_j2():
    """A box of one cell lets any pair collide, as the homogeneous engine does: its J'(0) and J2(0) at alpha = 0.2,
    N = 100 equal the homogeneous engine's within Z combined errors, J1(0) is the exact 1/2, and J2(0) is
    resolved (above Z errors: the comparison is not one of two noises). About 1.5 min at load 12, most of it
    compilation (slow suite)."""
    n, alpha, reps, time = 100, 0.2, 16, 80.0
    boxed = jd.Scene(dim=2, particles=n, replicas=reps, box=jd.Box(sides=(1.0, 1.0), cells=(1, 1)))
    homogeneous = jd.Scene(dim=2, particles=n, replicas=reps)
    box_r, hom_r = (_reduced(experiments.viscosity(s, [alpha], time=time, seed=3, progress=False)[0]) for s in
                    (boxed, homogeneous))  # fmt: skip
    for key in ("j_prime_0", "j2_0"):
        (a, ea), (b, eb) = box_r[key], hom_r[key]
        assert abs(a - b) < Z * math.hypot(ea, eb), (key, box_r[key], hom_r[key])
    j1, e1 = box_r["j1_0"]
    assert abs(j1 - 0.5) < Z * e1, box_r
    j2, e2 = box_r["j2_0"]
    assert j2 > Z * e2, box_r


def test_box_refuses_the_self_part_in_time_and_renewed_origins():
    box = jd.Box(sides=(1.0, 1.0))
    with pytest.raises(BadInput, match="self_every"):
        jd.Scene(dim=2, particles=10, box=box, observables=(FluxCorrelation(),))
    with pytest.raises(BadInput, match="renewed"):
        jd.Scene(dim=2, particles=10, box=box, observables=(FluxCorrelation(self_every=0, renewed=True),))
    with pytest.raises(BadInput, match="renewed"):
        experiments.viscosity(jd.Scene(dim=2, particles=10, box=box), [0.5], time=1.0, origins="decorrelated")
