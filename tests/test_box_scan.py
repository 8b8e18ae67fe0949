"""``jaxdsmc box --scan-sizes`` (``jaxdsmc.hcs_box.scan``): the critical size L_perp of the shearing instability
from transverse waves on slabs of several lengths (docs/box_cooling.md, "The critical size L_perp"). The scan's
bookkeeping (the rates moved to T_st, combined over batches, the fit, the stop rule, what it says when it cannot
fit) on synthetic rates in place of the slabs; bad input (one line, exit 2, nothing written); the end-to-end run
against the Navier-Stokes prediction within 3 standard errors (slow suite: three slabs, three compilations); the
library's tables of the tool's eta*, kappa*, mu* against the stored results they quote."""

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest
from conftest import conforms
from conftest import run_cli as _main

from jaxdsmc import _io, hcs_box, instability, theory
from jaxdsmc._validate import BadInput

ROOT = Path(__file__).resolve().parent.parent
Z = 3.0  # standard errors allowed


def test_eta_and_heat_tables_are_the_stored_results():
    """``ETA_ROUTES`` is the routes table of docs/shear.md, ``HEAT_GK`` the Green-Kubo kappa*, mu* of
    benchmarks/results/heat_2d.csv (a rerun that changes them must change both)."""
    with open(ROOT / "benchmarks" / "results" / "routes" / "routes.csv") as f:
        rows = {(int(r["dim"]), round(float(r["alpha"]), 9)): r for r in csv.DictReader(f)}
    assert set(rows) == set(hcs_box.ETA_ROUTES)
    for key, row in rows.items():
        got = hcs_box.ETA_ROUTES[key]
        assert got["response"] == (float(row["eta_star_response"]), float(row["eta_star_response_err"]))
        assert got["j_prime"] == (float(row["eta_star_gk_direct"]), float(row["eta_star_gk_direct_err"]))
    with open(ROOT / "benchmarks" / "results" / "heat_2d.csv") as f:
        rows = {round(float(r["alpha"]), 9): r for r in csv.DictReader(f)}
    assert set(rows) == set(hcs_box.HEAT_GK)
    for alpha, row in rows.items():
        kappa, mu = hcs_box.HEAT_GK[alpha]
        assert kappa == (float(row["kappa_star_fit"]), float(row["kappa_star_fit_err"]))
        assert mu == (float(row["mu_star_fit"]), float(row["mu_star_fit_err"]))


#: The homogeneous state of the synthetic scans: omega0, T_st and zeta0 = 2 omega0 / v0_st (k_perp l = 1.5, far
#: enough from 1 that a root taken in k instead of k^2 is wrong).
HOM = {"omega0": 0.5, "temperature": [0.51, 0.001], "zeta0": [2 * 0.5 / math.sqrt(1.02), 0.0004]}


@pytest.fixture
def synthetic(monkeypatch):
    """``hcs_box.scan`` with slabs that return the Navier-Stokes rate at eta* = 1.1 and a window temperature 4%
    above T_st, plus Gaussian noise of 2% of omega0 (a generator seeded by the batch's seed and the size), and the
    homogeneous state ``HOM``: what the scan does with the rates, without running them."""
    calls = []
    eta_true, t_w = 1.1, 1.04 * HOM["temperature"][0]
    sign = {"anti_drag": 1.0}  # -1: the anti-drag reversed, every wave decays

    def slab(settings, length, harmonics, hom, eta=None, seed=None, progress=False):
        calls.append((length, seed))
        k = 2 * math.pi / length
        rate = instability.transverse_rate(k, hom["omega0"], eta_true, t_w, settings.dim)
        rate -= (1 - sign["anti_drag"]) * hom["omega0"]
        noise = np.random.default_rng([seed % 2**32, round(1000 * length)]).normal() * 0.02 * hom["omega0"]
        wave = {"harmonic": 1, "k": k, "lambda_perp": [rate + noise, 0.02 * hom["omega0"]], "window": [1.0, 9.0]}
        wave["temperature"] = t_w
        return {"settings": {"particles": 100}, "cells": [4, 1], "waves": [wave], "compile_s": 0.0}

    monkeypatch.setattr(hcs_box, "transverse_box", slab)
    monkeypatch.setattr(hcs_box, "homogeneous", lambda *a, **k: HOM)
    return calls, eta_true, sign


def test_scan_fits_the_rates_moved_to_t_st(synthetic):
    """The fitted L_perp is that of eta* = 1.1 at T_st (the rates were made at T_w = 1.04 T_st: without the move
    to T_st the crossing is 2% off, far beyond the error), within 3 of its errors; the prediction is that of the
    given eta* and the homogeneous zeta0; the JSON conforms to its schema."""
    calls, eta_true, _ = synthetic
    sizes = [3.2, 3.8, 4.2, 4.8, 5.5]
    r = hcs_box.scan(0.8, sizes, eta_star=(1.05, 0.01), seed=3, replicas=4)
    truth = 2 * math.pi / instability.predicted_critical(HOM["zeta0"][0], eta_true, 2)[0]
    lp, err = r.l_perp.value, r.l_perp.err
    assert 0 < err < 0.01 * lp and abs(lp - truth) < Z * err
    k_pred = instability.predicted_critical(HOM["zeta0"][0], 1.05, 2, HOM["zeta0"][1], 0.01)
    assert r.l_perp_predicted.value == pytest.approx(2 * math.pi / k_pred[0])
    assert r.l_perp_deviation == pytest.approx(
        (lp - r.l_perp_predicted.value) / math.hypot(err, r.l_perp_predicted.err)
    )
    assert r.eta_star_source.startswith("given") and r.batches == 1 and r.target_reached is None
    assert [c[0] for c in calls] == sizes and len({c[1] for c in calls}) == 1
    unit = math.sqrt(2 * HOM["temperature"][0]) / (2 * theory.nu0(2))
    assert abs(r.fit.eta_star_slope.value - eta_true) < Z * r.fit.eta_star_slope.err
    assert r.fit.dof == 3 and r.fit.eta_star_slope.err == pytest.approx(r.fit.errors[1] / unit)
    for x in r.rates:
        assert x.lambda_perp_st == pytest.approx(
            hcs_box.at_temperature(
                HOM["omega0"], x.lambda_perp, x.lambda_perp_err, x.temperature, HOM["temperature"][0]
            )[0]
        )
    conforms(_io.stamped(_io.to_strict(r)), "box_scan")


def test_scan_adds_batches_until_the_target_error(synthetic):
    """--target-error: batches with their own seeds until L_perp's relative error is within it; the rates of a
    size are combined over them (the error falls as 1 / sqrt(batches))."""
    calls, _, _ = synthetic
    one = hcs_box.scan(0.8, [3.2, 4.2, 5.5], seed=3, replicas=4)
    target = one.error_reached / 2.2  # needs about 5 batches
    r = hcs_box.scan(0.8, [3.2, 4.2, 5.5], seed=3, replicas=4, target_error=target)
    assert r.target_reached and r.error_reached <= target and 4 <= r.batches <= 8
    assert all(x.batches == r.batches for x in r.rates)
    assert len({c[1] for c in calls[3:]}) == r.batches  # one seed per batch
    assert r.rates[0].lambda_perp_err == pytest.approx(one.rates[0].lambda_perp_err / math.sqrt(r.batches))
    capped = hcs_box.scan(0.8, [3.2, 4.2, 5.5], seed=3, replicas=4, target_error=1e-6, max_batches=2)
    assert capped.batches == 2 and capped.target_reached is False
    assert any(w.startswith("target_error") for w in capped.warnings)


def test_scan_without_a_crossing_says_so(synthetic):
    """Rates that do not cross zero (the anti-drag reversed: every wave decays faster than nu k^2): no L_perp, a
    warning that names the predicted one, strict JSON under the schema; the rates are still reported."""
    synthetic[2]["anti_drag"] = -1.0
    r = hcs_box.scan(0.8, [3.2, 4.2, 5.5], seed=1, replicas=4)
    assert r.l_perp.value is None and r.fit is None and r.l_perp_deviation is None
    assert any("does not cross zero" in w and "predicted L_perp" in w for w in r.warnings)
    assert all(x.lambda_perp < -HOM["omega0"] for x in r.rates)
    conforms(_io.stamped(_io.to_strict(r)), "box_scan")


def test_scan_says_when_l_perp_is_an_extrapolation(synthetic):
    """Sizes all below L_perp: the crossing is outside the scanned range, and the result says so."""
    inside = hcs_box.scan(0.8, [3.2, 4.2, 5.5], seed=1, replicas=4)
    outside = hcs_box.scan(0.8, [2.0, 2.5, 3.0], seed=1, replicas=4)
    assert outside.l_perp.value > 3.0 and any("extrapolat" in w for w in outside.warnings)
    assert not any("extrapolat" in w for w in inside.warnings)


@pytest.mark.parametrize(
    ("args", "name"),
    [
        (["--scan-sizes", "4,5"], "scan_sizes"),
        (["--scan-sizes", "4,5,5"], "scan_sizes"),
        (["--scan-sizes", "4,5,x"], "scan_sizes"),
        (["--scan-sizes", "4,5,-6"], "scan_sizes"),
        (["--scan-sizes", "4,5,nan"], "scan_sizes"),
        (["--scan-sizes", "4,5,6", "--size", "4"], "size"),
        (["--scan-sizes", "4,5,6", "--particles", "100"], "particles"),
        (["--scan-sizes", "4,5,6", "--cells", "8"], "cells"),
        (["--scan-sizes", "4,5,6", "--checkpoint", "ck"], "checkpoint"),
        (["--scan-sizes", "4,5,6", "--free-cooling"], "free-cooling"),
        (["--scan-sizes", "4,5,6", "--replicas", "1"], "replicas"),
        (["--scan-sizes", "4,5,6", "--density", "0"], "density"),
        (["--scan-sizes", "4,5,6", "--density", "0.01"], "density"),  # fewer than 2 particles
        (["--scan-sizes", "4,5,6", "--amplitude", "11"], "amplitude"),
        (["--scan-sizes", "4,5,6", "--eta-star", "0"], "eta_star"),
        (["--scan-sizes", "4,5,6", "--eta-star", "1.1,-1"], "eta_star"),
        (["--scan-sizes", "4,5,6", "--eta-star", "1,2,3"], "eta_star"),
        (["--scan-sizes", "4,5,6", "--target-error", "0"], "target_error"),
        (["--scan-sizes", "4,5,6", "--time", "0"], "time"),
        (["--scan-sizes", "4,5,6", "--time", "1"], "time"),  # the fits start at t = 1
        (["--scan-sizes", "4,5,6", "--size-y", "0"], "size_y"),
        (["--scan-sizes", "4,5,6", "--alpha", "1"], "alpha"),
        (["--scan-sizes", "4,5,6", "--alpha", "1.5"], "alpha"),
        (["--size", "4", "--density", "100"], "density"),  # a flag of the scan alone
    ],
)
def test_scan_bad_input_is_one_line_exit_2_and_no_file(tmp_path, args, name):
    path = tmp_path / "out.json"
    alpha = [] if "--alpha" in args else ["--alpha", "0.8"]
    code, out, err = _main(["box", *alpha, *args, "--json", str(path), "--quiet"])
    assert code == 2 and err.count("\n") == 1 and name in err and "Traceback" not in err, err
    assert not list(tmp_path.iterdir())


def test_check_sizes():
    assert hcs_box.check_sizes("4.5, 6.1,7") == (4.5, 6.1, 7.0)
    with pytest.raises(BadInput, match="at least 3"):
        hcs_box.check_sizes([4.0, 5.0])


@pytest.mark.slow
def test_scan_command_finds_the_predicted_l_perp(tmp_path):
    """alpha = 0.8 at a reduced size (1000 disks per l^2, 16 walkers, t <= 8, seed 2): three slabs around the
    predicted L_perp = 6.10 (shear-response eta* 1.061); the measured L_perp within 3 combined errors of it and
    resolved to 2%. Fails when the slabs' anti-drag is reversed (the fold's scale inverted: every wave decays, no
    crossing); the fit itself is tested on synthetic rates above (k_perp l = 1 here would hide a root taken in k
    instead of k^2)."""
    path = tmp_path / "scan.json"
    code, out, err = _main(
        ["box", "--alpha", "0.8", "--scan-sizes", "4.5,6.1,7.6", "--density", "1000", "--time", "8", "--seed", "2"]
        + ["--json", str(path), "--quiet"]
    )
    assert code == 0, err
    data = json.loads(path.read_text())
    conforms(data, "box_scan")
    assert out.startswith("jaxdsmc box --scan-sizes: d=2  alpha=0.8") and "L_perp measured" in out
    lp, pred = data["l_perp"], data["l_perp_predicted"]
    assert data["eta_star_source"].startswith("shear response")
    assert data["eta_star"]["value"] == hcs_box.ETA_ROUTES[(2, 0.8)]["response"][0]
    assert 0 < lp["err"] < 0.02 * lp["value"]
    assert abs(lp["value"] - pred["value"]) < Z * math.hypot(lp["err"], pred["err"])
    assert [x["batches"] for x in data["rates"]] == [1, 1, 1] and data["fit"]["dof"] == 1
