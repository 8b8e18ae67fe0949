"""Green-Kubo shear viscosity from DSMC (the paper's Figs. 1-3), fixed seeds, tolerances in standard errors."""

import math

import numpy as np
import pytest

import jaxdsmc as jd
from jaxdsmc import _io, experiments

ALPHAS = (1.0, 0.9, 0.6, 0.3)
#: Chapman-Enskog shear viscosity of dilute hard disks beyond the first Sonine approximation, in units of
#: eta0 = (1/(2 sigma)) sqrt(m T / pi): 1.022 (D. M. Gass, J. Chem. Phys. 54, 1898 (1971)).
ETA_CHAPMAN_ENSKOG_DISKS = 1.022


@pytest.fixture(scope="module")
def results():
    scene = jd.Scene(particles=2000, replicas=8)
    return {r["alpha"]: r for r in experiments.viscosity(scene, np.array(ALPHAS), time=300.0, seed=21, progress=False)}


def test_keys(results):
    keys = {
        "alpha",
        "dim",
        "particles",
        "replicas",
        "seed",
        "time",
        "omega0",
        "v0",
        "zeta0",
        "a2",
        "j_prime_0",
        "j_prime_0_err",
        "j1_0",
        "j2_0",
        "lambda_eta",
        "lambda_eta_err",
        "eta_star_fit",
        "eta_star_fit_err",
        "eta_star",
        "eta_star_err",
        "eta_star_sonine",
        "eta_star_modified_sonine",
        "wall_time_s",
    }
    for r in results.values():
        assert keys <= set(r)


@pytest.mark.parametrize("alpha", [0.9, 0.6, 0.3])
def test_self_part_identity(results, alpha):
    """J1(0) = v0_st^2 / 2 (integration by parts) within 4 standard errors of J1(0) (jackknife, which
    includes the refit of (ln chi)' and the scatter of v0_st): the quality of the fitted (ln chi)'."""
    r = results[alpha]
    exact = r["v0"] ** 2 / 2
    assert abs(r["j1_0"] - exact) < 4 * r["j1_0_err"], (r["j1_0"], r["j1_0_err"], exact)
    assert r["j1_0_err"] < 0.004 * exact  # the test resolves a 1.6% deviation


@pytest.mark.parametrize("alpha", [0.9, 0.6])
def test_eta_near_first_sonine(results, alpha):
    """At alpha = 0.9 and 0.6 eta* lies within a few per cent of the Sonine curves (4% + 3 sigma)."""
    r = results[alpha]
    for key in ("eta_star_fit", "eta_star"):
        near = min(abs(r[key] - r["eta_star_sonine"]), abs(r[key] - r["eta_star_modified_sonine"]))
        assert near < 0.04 * r["eta_star_sonine"] + 3 * r[f"{key}_err"], (key, r[key], r[f"{key}_err"])
        assert r[f"{key}_err"] < 0.06 * r[key]


def test_elastic_limit(results):
    """alpha = 1: no streaming, Phi = 2 c_x c_y exactly; eta* consistent with Chapman-Enskog (4 sigma),
    J1(0) = 1/2 and no velocity correlations (J2(0) = 0 within 4 sigma)."""
    r = results[1.0]
    assert r["omega0"] == 0.0 and r["distribution"]["maxwellian"]
    z = abs(r["eta_star"] - ETA_CHAPMAN_ENSKOG_DISKS) / r["eta_star_err"]
    assert z < 4, (r["eta_star"], r["eta_star_err"])
    assert abs(r["j1_0"] - r["v0"] ** 2 / 2) < 4 * r["j1_0_err"]
    assert abs(r["j2_0"]) < 4 * r["j2_0_err"]


def test_lambda_near_first_sonine(results):
    r = results[0.6]
    assert abs(r["lambda_eta"] - r["lambda_eta_sonine"]) < 0.1 * r["lambda_eta_sonine"] + 3 * r["lambda_eta_err"]


def _stop_early(target=0.25):
    return experiments.viscosity(
        jd.Scene(particles=300, replicas=4), 0.7, time=2000.0, seed=3, target_error=target, progress=False
    )[0]


def test_a_target_error_run_goes_to_the_length_its_first_check_sets():
    """With a target error, the first check runs at the first monitor time (every STOP_GRID = 1% of the cap) past
    FIRST_CHECK = 5% of the cap, and the run stops at the first monitor time past the length it sets
    (``experiments.pilot_length``), where the second and last check runs, whatever its error."""
    target, cap = 0.03, 2000.0
    out = _stop_early(target)
    t0, every = out["transient"], cap * experiments.STOP_GRID
    (t1, _, e1), (t2, _, _) = out["convergence"]  # two checks
    # monitor time k is the end of the first step past k * every
    assert math.floor(t1 / every) == round(cap * experiments.FIRST_CHECK / every) and e1 > target
    due = t0 + experiments.pilot_length([(t1 - t0, e1)], target)
    assert t2 == out["time"] < cap and t2 >= due and math.floor(t2 / every) == math.ceil(due / every), (due, t2)


def test_a_resumed_run_checks_and_stops_where_the_uninterrupted_one_does(tmp_path, monkeypatch):
    """Interrupted between two error checks (at the first monitor time after the first check, which the
    uninterrupted run skips: the check after it waits for the error to fall) and resumed from its checkpoint,
    the run makes the checks of the uninterrupted one and stops at the same time with the same numbers: the
    check history is in the checkpoint (without it, the resumed run checked at once, at another time: issue 35).
    Resumed again from the finished run's checkpoint, it adds no check."""
    scene = jd.Scene(particles=300, replicas=4)  # the size of _stop_early: one compilation
    run = lambda **k: experiments.viscosity(  # noqa: E731
        scene, 0.7, time=400.0, seed=3, target_error=0.15, progress=False, **k
    )[0]
    whole = run()
    checks = lambda r: [(t, e) for t, _, e in r.convergence]  # noqa: E731 (the wall times differ)
    assert len(whole.convergence) == 2 and whole.time < 400.0
    call = experiments.ErrorChecks.__call__

    def ctrl_c_after_the_first_check(self, partial):
        if self.history:
            raise KeyboardInterrupt  # as the runner gets it from a monitor
        return call(self, partial)

    path = tmp_path / "v.ck"
    with monkeypatch.context() as m:
        m.setattr(experiments.ErrorChecks, "__call__", ctrl_c_after_the_first_check)
        cut = run(checkpoint=path)
    assert cut.interrupted and whole.convergence[0][0] < cut.time < whole.convergence[1][0]
    resumed = run(checkpoint=path)
    assert resumed.resumed_at == cut.time and not resumed.interrupted and checks(resumed) == checks(whole)
    timing = {"wall_time_s", "compile_time_s", "collisions_per_s", "convergence", "resumed_at", "warnings"}
    assert [k for k in whole if k not in timing and _io.to_strict(resumed[k]) != _io.to_strict(whole[k])] == []
    again = run(checkpoint=path)
    assert checks(again) == checks(whole) and again.time == whole.time and again.eta_star == whole.eta_star


def test_fit_parameters_the_data_do_not_determine_are_said(results):
    """On a sparse speed histogram (N = 100, 4 replicas, t = 100) the distribution fit's parameters drift along
    a nearly flat direction to q ~ 1e15, where the small-c regime that defines kappa lies far below the first
    speed bin: a warning says that kappa and the parameters mean nothing there. The runs of the module's fixture
    (N = 2000) fit q below 3 and carry no such warning."""
    scene = jd.Scene(particles=100, replicas=4, steps_per_fold=20)
    sparse = experiments.viscosity(scene, 0.6, time=100.0, seed=0, progress=False)[0]
    said = lambda r: any(w.startswith("distribution fit: its small-c regime") for w in r["warnings"])  # noqa: E731
    assert said(sparse), sparse["warnings"]
    assert not any(said(r) for r in results.values())
