"""Calibration of restitution laws from cooling curves: file validation, recovery of known parameters."""

import json

import numpy as np
import pytest
from conftest import conforms

from jaxdsmc import calibrate, cli

BAD = {
    "wrong header": ("time,T\n0,0.5\n1,0.3\n2,0.2\n", "header"),
    "negative T": ("t,T\n0,0.5\n1,-0.3\n2,0.2\n", "T must be finite and > 0"),
    "non-finite T": ("t,T\n0,0.5\n1,nan\n2,0.2\n", "T must be finite and > 0, got nan at t = 1"),
    "too few": ("t,T\n0,0.5\n1,0.3\n", "at least 3 points"),
    "t not from 0": ("t,T\n1,0.5\n2,0.3\n3,0.2\n", "start at 0"),
    "bad T_err": ("t,T,T_err\n0,0.5,0.01\n1,0.3,0\n2,0.2,0.01\n", "T_err must be finite and > 0 at t > 0, got 0 at"),
    "nan T_err": ("t,T,T_err\n0,0.5,0\n1,0.3,nan\n2,0.2,0.01\n", "T_err must be finite and > 0 at t > 0, got nan"),
    "negative T_err(0)": ("t,T,T_err\n0,0.5,-1\n1,0.3,0.01\n2,0.2,0.01\n", "T_err must be finite and >= 0 at t = 0"),
    "not numbers": ("t,T\n0,0.5\n1,x\n2,0.2\n", "not numbers"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_files_one_line_error(case, tmp_path, capsys):
    text, message = BAD[case]
    path = tmp_path / "data.csv"
    path.write_text(text)
    with pytest.raises(ValueError, match=message):
        calibrate.read_csv(path)
    assert cli.main(["calibrate", "--data", str(path), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err and "np." not in err, err


def test_exact_initial_temperature_may_have_zero_error():
    """T(0) is taken as exact (the model starts there; docs/differentiability.md) and ``cool`` prints its
    error as 0: T_err = 0 at t = 0 is accepted (was: refused, "got np.float64(0.0)")."""
    data = calibrate.CoolingData([0.0, 1.0, 2.0], [0.5, 0.3, 0.2], [0.0, 0.01, 0.01])
    assert data.T_err[0] == 0.0


def test_missing_file(tmp_path, capsys):
    with pytest.raises(ValueError, match="no such file"):
        calibrate.read_csv(tmp_path / "none.csv")
    assert cli.main(["calibrate", "--data", str(tmp_path / "none.csv")]) == 2
    assert capsys.readouterr().err.count("\n") == 1


GOOD = "t,T,T_err\n0,0.5,0\n1,0.3,0.01\n2,0.2,0.01\n3,0.15,0.01\n"
SIZE_CASES = [
    (["--particles", "1"], "particles must be an integer in [2, inf]"),
    (["--particles", "1e9x"], "particles must be an integer"),
    (["--replicas", "1"], "replicas must be an integer in [2, inf]"),
    (["--replicas", "2.5"], "replicas must be an integer"),
    (["--iterations", "0"], "iterations must be an integer in [1, inf]"),
    (["--iterations", "nan"], "iterations must be an integer"),
    (["--error-runs", "0"], "error_runs must be an integer in [1, inf]"),
    (["--data-correlation", "full"], "data_correlation must be one of 'simulated', 'none'"),
]


@pytest.mark.parametrize(("extra", "message"), SIZE_CASES)
def test_bad_model_size_one_line_error(extra, message, tmp_path, capsys):
    path = tmp_path / "data.csv"
    path.write_text(GOOD)
    assert cli.main(["calibrate", "--data", str(path), "--quiet", "--json", str(tmp_path / "r.json"), *extra]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err
    assert not (tmp_path / "r.json").exists()
    name = extra[0][2:].replace("-", "_")
    with pytest.raises(ValueError, match=name):
        calibrate.calibrate(calibrate.read_csv(path), **{name: extra[1]})


def _write(data, path):
    rows = "\n".join(f"{a:.17g},{b:.17g},{c:.17g}" for a, b, c in zip(data.t, data.T, data.T_err, strict=True))
    path.write_text("t,T,T_err\n" + rows + "\n")


def test_recovers_alpha_from_other_seed_and_n(tmp_path):
    """Data: N = 4000, 4 replicas, seed 11; fit: N = 2000 (the default), seeds 0 and 1. Within 3 standard errors."""
    data = calibrate.synthetic("constant", 0.7, particles=4000, replicas=4, seed=11, time=10.0, points=21)
    path, out, png = tmp_path / "data.csv", tmp_path / "fit.json", tmp_path / "fit.png"
    _write(data, path)
    assert cli.main(["calibrate", "--data", str(path), "--quiet", "--json", str(out), "--plot", str(png)]) == 0
    r = json.loads(out.read_text())
    p = r["parameters"]["alpha"]
    assert abs(p["value"] - 0.7) < 3 * p["err"], p
    assert r["dof"] == 19 and len(r["temperature"]) == 21
    conforms(r, "calibrate")
    assert r["converged"] and r["p_value"] > calibrate.IMPLAUSIBLE and r["warnings"] == [], r["warnings"]
    assert png.stat().st_size > 10_000


def test_neighbouring_seeds_share_no_error_run(monkeypatch):
    """The fits with seeds 5 and 6 (one descent run, two error runs each) draw their model runs from six
    different seeds: with the error runs' seeds seed + 1, seed + 2 of before, seed 5's were seed 6's descent
    and first error run."""
    from jaxdsmc import runner

    seeds, simulate = [], runner.simulate
    monkeypatch.setattr(runner, "simulate", lambda *a, **k: seeds.append(k["seed"]) or simulate(*a, **k))
    data = calibrate.synthetic("constant", 0.7, particles=200, replicas=4, seed=11, time=4.0, points=6)
    for seed in (5, 6):
        calibrate.calibrate(data, particles=100, replicas=4, iterations=1, error_runs=2, seed=seed)
    assert len(seeds) == 7 and seeds[1] == 5 and seeds[4] == 6, seeds  # seeds[0]: the data
    assert len(set(seeds[1:])) == 6, seeds


#: The Gaussian model of the two tests below: 8 times, replica noise and data noise correlated across the times as a
#: finite system's (AR(1), 0.9 between neighbours).
GAUSSIAN_TIMES = np.linspace(0, 4, 9)
_ROOT = np.linalg.cholesky(0.9 ** np.abs(np.subtract.outer(np.arange(8), np.arange(8))))


def _curve(a, t):
    return 0.5 / (1 + (1 - a * a) * t) ** 2


def _slope(a, t):
    return 2 * a * t / (1 + (1 - a * a) * t) ** 3


def _gaussian_model(monkeypatch, replicas, sd_model):
    """The simulated curve replaced by T(t) = 0.5 / (1 + (1 - alpha^2) t)^2 plus Gaussian replica noise of sd
    ``sd_model`` per time, correlated as ``_ROOT`` says and common to every theta of one seed (as the common random
    numbers are), with its exact Jacobian."""

    def model(self, theta, seed):
        a, times = theta["alpha"], self.data.t[1:]
        noise = np.random.default_rng(seed).standard_normal((replicas, times.size)) @ _ROOT.T * sd_model
        per = _curve(a, times) + noise
        return calibrate._Curve(per.mean(0), per, _slope(a, times)[:, None])

    monkeypatch.setattr(calibrate._Model, "__call__", model)


def _gaussian_data(k, sd_data):
    noise = np.random.default_rng(10_000 + k).standard_normal(GAUSSIAN_TIMES.size - 1) @ _ROOT.T * sd_data
    t = GAUSSIAN_TIMES
    return calibrate.CoolingData(t, _curve(0.7, t) + np.concatenate([[0.0], noise]), np.full(t.size, sd_data))


def test_error_bars_cover_on_a_gaussian_model(monkeypatch):
    """The errors' propagation on a model whose truth is known exactly (``_gaussian_model``, 4 replicas), data with
    the same correlation and a quarter of one replica's variance, so that the data's and the fitted model run's
    noise weigh alike. Over 200 data sets the scatter of the fitted alpha over the mean reported error is 1 within
    3 of its standard errors (0.05), the fraction within one error 0.683 within 3 binomial standard errors, the
    bias within 4 of its errors: the sandwich needs Sigma_data and Sigma_sim and the data's correlation (each
    dropped fails this: expected 1.41 and 1.31; Sigma_sim halved, 1.15, passes: the next test resolves it; the
    DSMC coverage studies are in the slow suite)."""
    replicas, sd_data = 4, 0.002
    _gaussian_model(monkeypatch, replicas, 2 * sd_data)
    values, errors = [], []
    for k in range(200):
        p = calibrate.calibrate(_gaussian_data(k, sd_data), seed=k, replicas=replicas).parameters["alpha"]
        values.append(p.value)
        errors.append(p.err)
    values, errors = np.array(values), np.array(errors)
    ratio = np.std(values, ddof=1) / np.mean(errors)
    within = np.mean(np.abs(values - 0.7) < errors)
    print(f"scatter / error {ratio:.3f}, within one error {within:.2f}, bias {np.mean(values) - 0.7:.5f}")
    assert abs(ratio - 1) < 3 / np.sqrt(2 * 199), ratio
    assert abs(within - 0.683) < 3 * np.sqrt(0.683 * 0.317 / 200), within
    assert abs(np.mean(values) - 0.7) < 4 * np.std(values, ddof=1) / np.sqrt(200)


def test_error_bar_is_the_sandwich_of_the_true_covariances(monkeypatch):
    """The reported error of alpha against its definition with known inputs: on the Gaussian model with 400
    replicas per run (so that the pooled Sigma_sim of the 5 runs is estimated to about 3%) and data as noisy as
    one run's mean (Sigma_data = Sigma_sim, both 0.002^2 times the AR(1) correlation), the fitted alpha moves with
    the data's noise less the descent run's (common random numbers: one noise for every theta), so its exact
    variance is the sandwich A^-1 J^T W (Sigma_data + Sigma_sim) W J A^-1, A = J^T W J, with the exact J and
    W = 1 / (var_data + var_sim). The reported error over it, over 10 data sets: 1 within 4 of its standard errors,
    which are below 0.5%: Sigma_sim halved (0.87), Sigma_sim dropped (0.71) or the data's correlation dropped (0.77)
    fails it."""
    replicas, sd_data = 400, 0.002
    _gaussian_model(monkeypatch, replicas, sd_data * np.sqrt(replicas))
    times = GAUSSIAN_TIMES[1:]
    cov = sd_data**2 * _ROOT @ _ROOT.T  # Sigma_data, and Sigma_sim of one run's mean
    w = 1 / (2 * np.diag(cov))
    ratios = []
    for k in range(10):
        p = calibrate.calibrate(_gaussian_data(k, sd_data), seed=k, replicas=replicas).parameters["alpha"]
        jac = _slope(p.value, times)
        a_inv = 1 / np.sum(w * jac * jac)
        exact = np.sqrt(a_inv * ((w * jac) @ (2 * cov) @ (w * jac)) * a_inv)
        ratios.append(p.err / exact)
    mean, err = np.mean(ratios), np.std(ratios, ddof=1) / np.sqrt(len(ratios))
    print(f"reported / exact error {mean:.4f} +- {err:.4f}")
    assert abs(mean - 1) < 4 * err and err < 0.02 / 4, (mean, err)


def _small_exponential_data():
    return calibrate.synthetic("exponential", 0.5, g_c=0.8, particles=1000, replicas=8, seed=17, time=10.0)


def test_implausible_chi2_is_flagged_and_the_right_law_is_not(tmp_path, capsys):
    """Data of the exponential law (alpha_inf = 0.5, g_c = 0.8) fitted with the constant law: chi2 far above
    its expectation, a warning on stderr and in the JSON, the errors scaled by sqrt(chi2 / E[chi2]). The same
    data fitted with the exponential law: a plausible p-value, no warning, unscaled errors."""
    data, path = _small_exponential_data(), tmp_path / "data.csv"
    _write(data, path)
    size = ["--particles", "1000", "--replicas", "8", "--quiet"]
    for law, implausible in (("constant", True), ("exponential", False)):
        out = tmp_path / f"{law}.json"
        assert cli.main(["calibrate", "--data", str(path), "--law", law, "--json", str(out), *size]) == 0
        r, err = json.loads(out.read_text()), capsys.readouterr().err
        print(law, r["chi2"], r["chi2_expected"], r["p_value"], r["warnings"])
        if implausible:
            assert r["p_value"] < calibrate.IMPLAUSIBLE and r["chi2"] > 10 * r["chi2_expected"]
            assert r["error_scale"] == pytest.approx(np.sqrt(r["chi2"] / r["chi2_expected"]))
            assert len(r["warnings"]) == 1 and "does not describe the data" in r["warnings"][0]
            assert err.count("jaxdsmc: warning:") == 1 and "does not describe the data" in err
        else:
            assert r["p_value"] > 0.01 and r["error_scale"] == 1 and r["warnings"] == [] and err == ""


def test_without_errors_a_curve_the_model_cannot_follow_is_flagged(tmp_path, capsys):
    """Without a T_err column the data's errors come from the residuals, so chi2 tests nothing (the report says
    so); a rising curve (0.5 to 0.8: no free-cooling curve rises) gets the warning that the model cannot follow
    the data (was: alpha = 0.98(14), converged, no warning)."""
    t = np.linspace(0.0, 10.0, 21)
    path, out = tmp_path / "rising.csv", tmp_path / "fit.json"
    path.write_text("t,T\n" + "".join(f"{a:g},{0.5 + 0.03 * a:.6g}\n" for a in t))
    size = ["--particles", "200", "--replicas", "4", "--iterations", "6", "--error-runs", "1"]
    assert cli.main(["calibrate", "--data", str(path), *size, "--json", str(out)]) == 0
    r, said = json.loads(out.read_text()), capsys.readouterr()
    assert r["errors_estimated"] and any("cannot follow the data" in w for w in r["warnings"]), r["warnings"]
    assert "no test of the fit" in said.out and "jaxdsmc: warning: the model cannot follow the data" in said.err


@pytest.mark.slow
def test_without_errors_the_wrong_law_is_flagged_and_the_right_one_is_not():
    """The data of ``test_implausible_chi2_is_flagged_and_the_right_law_is_not`` without their T_err: the
    constant law cannot follow the exponential law's curve (the warning), the exponential law can (none)."""
    data = _small_exponential_data()
    data = calibrate.CoolingData(data.t, data.T)
    for law, flagged in (("constant", True), ("exponential", False)):
        r = calibrate.calibrate(data, law=law, particles=1000, replicas=8)
        assert any("cannot follow the data" in w for w in r["warnings"]) == flagged, (law, r["warnings"])


def test_descent_converges_from_the_default_start_or_says_it_did_not():
    """From the default start (alpha_inf = 0.8, g_c = 1) the descent reaches a step below TOLERANCE error bars
    within the default budget of model runs; with a budget of 3 runs it stops short and warns."""
    data = _small_exponential_data()
    r = calibrate.calibrate(data, law="exponential", particles=1000, replicas=8, seed=3)
    assert r["converged"] and r["iterations_used"] < 60
    for name, p in r["parameters"].items():
        assert r["last_step"][name] < 2 * calibrate.TOLERANCE * p["err"], (name, r["last_step"], p)
        assert abs(p["value"] - {"alpha_inf": 0.5, "g_c": 0.8}[name]) < 3 * p["err"], (name, p)
    short = calibrate.calibrate(data, law="exponential", particles=1000, replicas=8, seed=3, iterations=3)
    assert not short["converged"] and short["iterations_used"] == 3
    assert any("did not converge" in w for w in short["warnings"])


@pytest.mark.slow
def test_recovers_exponential_law():
    """alpha_inf = 0.6, g_c = 0.8 from N = 4000 data (seed 21); each within 3 standard errors."""
    data = calibrate.synthetic("exponential", 0.6, g_c=0.8, particles=4000, replicas=4, seed=21, time=10.0)
    r = calibrate.calibrate(data, law="exponential", seed=5)
    for name, true in (("alpha_inf", 0.6), ("g_c", 0.8)):
        p = r["parameters"][name]
        assert abs(p["value"] - true) < 3 * p["err"], (name, p)


@pytest.mark.slow
def test_coverage_of_the_error_bars():
    """32 synthetic data sets (N = 4000, 4 replicas, seeds 100..131, alpha = 0.7) fitted at the defaults
    (N = 2000, descent seeds 0, 2, ..., 62): the scatter of the fitted alpha over the mean reported error is
    1 within 3 of its standard errors, 1/sqrt(2 (K - 1)) = 0.127 for Gaussian estimates (before the data's
    correlation across times entered the errors: 1.5), and their mean is 0.7 within 3 standard errors."""
    c = calibrate.coverage("constant", sets=32)["parameters"]["alpha"]
    ratio = c["scatter_over_error"]["value"]
    print(f"coverage: scatter / error = {ratio:.3f}, rms z = {c['rms_z']:.2f}, z = {np.round(c['z'], 2)}")
    assert abs(ratio - 1) < 3 / np.sqrt(2 * (32 - 1)), ratio
    # and no finite-N bias (model N = 2000, data N = 4000) beyond 3 standard errors of the mean
    assert abs(c["bias"]["value"]) < 3 * c["bias"]["err"], c["bias"]


@pytest.mark.slow
def test_coverage_on_precise_exponential_data():
    """12 data sets as precise as 32 replicas of N = 2000 (alpha_inf = 0.55, g_c = 0.8, 61 points to t = 20,
    data seeds 100..111), fitted at the defaults. Per parameter at least 10 of the 12 within 2 error bars
    (P(at most 9 | 0.954) = 1.6% for right error bars; before the differences' Jacobian and the converged
    descent 5 standard errors were seen on such data), the scatter over the mean error 1 within 3 of its
    standard errors, and the chi2 p-values below 0.01 in at most one set."""
    truth = {"alpha_inf": 0.55, "g_c": 0.8}
    out = calibrate.coverage("exponential", truth, sets=12, data_particles=2000, data_replicas=32, time=20.0, points=61)
    for name, c in out["parameters"].items():
        ratio = c["scatter_over_error"]["value"]
        print(f"{name}: z = {np.round(c['z'], 2)}, scatter / error = {ratio:.3f}")
        assert np.sum(np.abs(c["z"]) < 2) >= 10, (name, c["z"])
        assert abs(ratio - 1) < 3 / np.sqrt(2 * (12 - 1)), (name, ratio)
    assert np.sum(np.array(out["p_values"]) < 0.01) <= 1, out["p_values"]
