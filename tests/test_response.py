"""The Navier-Stokes viscosity by shear response (jaxdsmc.response, docs/shear.md): the fit, the protocol, the
exact initial slope K(0) = T, and (slow) the elastic Chapman-Enskog values."""

import json
import math

import numpy as np
import pytest
from conftest import conforms

from jaxdsmc import Scene, _io, experiments, response, theory


def test_gls_recovers_a_line_in_a_squared():
    """Synthetic replica rows y = 1.1 - 2 x2 + correlated noise, 40 independent data sets: the intercept's
    error bars cover the truth as often as they should, equal the scatter of the estimates (25%), and chi2 /
    dof is near 1 on average."""
    rng = np.random.default_rng(0)
    x2 = np.array([0.01, 0.0225, 0.04])
    cov = 0.02**2 * (np.eye(3) + 0.5)
    fits = [response._gls(x2, 1.1 - 2 * x2 + rng.multivariate_normal(np.zeros(3), cov, size=32)) for _ in range(40)]
    est = np.array([f.eta_star for f in fits])
    err = np.array([f.eta_star_err for f in fits])
    z = np.abs(est - 1.1) / err
    # coverage within the binomial scatter of 40 sets (0.68 +- 0.07, 0.95 +- 0.03)
    assert 0.68 - 0.15 < np.mean(z < 1) < 0.68 + 0.15 and np.mean(z < 2) > 0.95 - 0.1
    assert np.std(est, ddof=1) == pytest.approx(np.mean(err), rel=0.25)
    assert np.mean([f.chi2 for f in fits]) == pytest.approx(1.0, abs=0.5)


def test_protocol_window():
    """The plateau starts where the tail exp(-(lambda_eta + omega0) t) of the response is below 1e-3; the
    thermostatted gas's tail has no omega0."""
    p = response.protocol(0.6, 2)
    rate = float(theory.shear_decay_rate(0.6, 2)) + p.omega0
    assert np.exp(-rate * p.plateau) == pytest.approx(response.TAIL, rel=1e-12)
    assert response.protocol(0.6, 2, thermostat=True).plateau > p.plateau
    assert response.protocol(1.0, 2).switch_on == 0.0


def test_neighbouring_seeds_share_no_batch(monkeypatch):
    """Seeds 5 and 6, two batches each (a target error no batch reaches): no batch's per-replica estimates
    of one run equal any batch's of the other (with the batch seeds seed + k, seed 5's second batch was seed
    6's first, and twelve neighbouring seeds averaged one run), and the JSON's seeds are the ones run."""
    rows, seeds = [], []
    estimates, simulate = response._replica_estimates, response.simulate
    monkeypatch.setattr(response, "_replica_estimates", lambda *a: rows.append(estimates(*a)) or rows[-1])
    monkeypatch.setattr(response, "simulate", lambda *a, **k: seeds.append(k["seed"]) or simulate(*a, **k))
    scene, runs = Scene(particles=100, replicas=6), []
    for seed in (5, 6):
        runs.append(response.navier_stokes(scene, 0.6, amplitudes=(0.15, 0.2), target_error=1e-9, max_batches=2,
                                           seed=seed, progress=False))  # fmt: skip
    assert [r.seeds for r in runs] == [seeds[:2], seeds[2:]] and seeds[0] == 5 and seeds[2] == 6
    assert len(rows) == 4
    for i in range(4):
        for j in range(i):
            assert not np.allclose(rows[i].plain, rows[j].plain), (i, j, seeds)


def test_a_target_error_not_reached_in_the_cap_of_batches_is_said():
    """The response route with a target error that its cap of batches does not reach (1e-9 in one batch) says so
    in the result (target_reached false, the relative error of eta*), its warnings and its report; one that it
    reaches (0.99) says that, without a warning."""
    from jaxdsmc.reports import report_shear

    scene = Scene(particles=100, replicas=6)
    run = lambda target: response.navier_stokes(  # noqa: E731
        scene, 0.6, amplitudes=(0.15, 0.2), target_error=target, max_batches=1, progress=False
    )
    r = run(1e-9)
    assert r.batches == r.max_batches == 1 and r.target_error == 1e-9 and r.target_reached is False
    assert r.error_reached == r.eta_star_err / abs(r.eta_star)
    missed = f"target error 1e-09 not reached: the relative error of eta* is {r.error_reached:.3g} after the cap"
    assert any(w.startswith(missed) for w in r.warnings), r.warnings
    assert "target error 1e-09 NOT REACHED" in report_shear(r)
    conforms(_io.stamped(_io.to_strict(r)), "shear_navier_stokes")
    r = run(0.99)
    assert r.target_reached is True and r.error_reached <= 0.99 and not any("not reached" in w for w in r.warnings)
    assert "target error 0.99 reached" in report_shear(r)


def test_the_first_batch_sets_the_batches_of_a_target_error(monkeypatch):
    """--target-error: the relative error e1 of the fitted eta* after the first batch sets the number of batches,
    the first b whose fit is worth (e1 / target)^2 times the first's (``experiments.pilot_length`` in units of
    ``Fit.batches_worth``: the Hartlap factor of a fit of few replicas inflates its error), and the result is the
    fit of all of them, whatever its error (N = 100, 6 replicas per batch, target 30%: here e1 = 83%, so 4
    batches, which reach 19%)."""
    import jax

    rows, estimates = [], response._replica_estimates
    monkeypatch.setattr(response, "_replica_estimates", lambda *a: rows.append(estimates(*a)) or rows[-1])
    target = 0.3
    r = response.navier_stokes(Scene(particles=100, replicas=6), 0.6, amplitudes=(0.15, 0.2), target_error=target,
                               max_batches=12, seed=3, progress=False)  # fmt: skip

    def rel(batches):
        data = jax.tree.map(lambda *b: np.concatenate(b), *rows[:batches])
        fit = response._gls(data.a2.mean(0), data.plain)
        return fit, fit.eta_star_err / abs(fit.eta_star)

    e1, worth = rel(1)[1], lambda b: rel(b)[0].batches_worth(b)  # noqa: E731
    # 6 replicas, 2 amplitudes: one batch is worth (6 - 4) / (6 - 1) = 0.4, b batches b (6 b - 4) / (6 b - 1)
    assert worth(1) == pytest.approx(0.4) and worth(3) == pytest.approx(3 * 14 / 17)
    goal = worth(1) * (e1 / target) ** 2
    assert r.batches == len(rows) == len(r.seeds) < 12, (e1, r.batches)
    assert worth(r.batches) >= goal > worth(r.batches - 1), (e1, goal, r.batches)
    assert (r.eta_star, r.eta_star_err) == pytest.approx((rel(r.batches)[0].eta_star, rel(r.batches)[0].eta_star_err))


@pytest.mark.parametrize(
    "alpha,dim", [(0.6, 2), (0.2, 2), pytest.param(0.6, 3, marks=[pytest.mark.slow, pytest.mark.ci])]
)
def test_initial_slope_is_the_temperature(alpha, dim):
    """For t -> 0 after the switch-on, -P_xy,st / a_st = K(0) t with K(0) = T exactly (docs/shear.md): the
    measured slope in units of T within 3 standard errors of 1, in d = 2 and (slow, in CI) d = 3."""
    scene = Scene(dim=dim, particles=500, replicas=8)
    r = response.navier_stokes(scene, alpha, progress=False, amplitudes=(0.15, 0.2))
    s = r["initial_slope"]
    assert abs(s["value"] - 1) < 3 * s["err"], s
    assert s["err"] < 0.05
    assert r["gmax_violations"] == 0
    conforms(_io.stamped(_io.to_strict(r)), "shear_navier_stokes")


def test_bad_navier_stokes_input():
    with pytest.raises(ValueError, match=r"amplitudes must be in \(0, 0.25\]"):
        response.navier_stokes(Scene(particles=100, replicas=8), 0.6, amplitudes=(0.1, 0.3))
    with pytest.raises(ValueError, match="replicas"):
        response.navier_stokes(Scene(particles=100, replicas=3), 0.6)
    with pytest.raises(ValueError, match="omega0 must be 0 at alpha = 1"):
        response.navier_stokes(Scene(particles=100, replicas=8), 1.0, omega0=0.2)


@pytest.mark.slow
@pytest.mark.ci
@pytest.mark.parametrize("dim,exact", [(2, 1.021971), (3, 1.016034)])
def test_elastic_response_is_chapman_enskog(dim, exact):
    """At alpha = 1 the response gives the Chapman-Enskog viscosity (docs/physics.md) within 3 standard
    errors, at an error of about 1-2%."""
    r = response.navier_stokes(Scene(particles=2000, replicas=16, dim=dim), 1.0, target_error=0.012, progress=False)
    assert r["eta_star_err"] < 0.02 * exact
    assert abs(r["eta_star"] - exact) < 3 * r["eta_star_err"], r["eta_star"]


def test_running_green_kubo_integral():
    """The running Green-Kubo integral of an exponential J'(t) = J0 exp(-lambda t) tends to Eq. (27),
    2 nu0 J0 / (v0 (lambda + omega0)), to the trapezoid rule's accuracy."""
    from jaxdsmc import routes

    t = np.linspace(0, 8, 801)
    gk = {"times": t, "j_prime": 0.5 * np.exp(-1.8 * t), "omega0": 0.4, "dim": 2, "v0": 1.0}
    _, running = routes.running_gk(gk)
    assert running[0] == 0
    assert running[-1] == pytest.approx(2 * theory.nu0(2) * 0.5 / 2.2, rel=1e-4)


def test_routes_row_and_files(tmp_path):
    """The routes table from three typed runs: the differences and their combined errors, null where a run
    cannot give a value (missing or not finite), the CSV columns in order, routes.json under its schema, the
    figure drawn where a run has no Green-Kubo curve, and the
    points' cache: reused with the same settings (a file without a value added to the results since reads it as
    null), computed again for other settings or a file that lacks a value that cannot be null."""
    from test_results import _sample

    from jaxdsmc import results, routes

    gk2 = _sample(results.ViscosityResult).replace(
        eta_star=1.10, eta_star_err=0.03, j2_0=0.02, j2_0_err=0.004, interrupted=False
    )  # (an interrupted run ends the table: routes._cached raises KeyboardInterrupt)
    gk1 = gk2.replace(eta_star=None, eta_star_err=None, j2_0=float("nan"))
    ns = _sample(results.NavierStokesResult).replace(eta_star=1.06, eta_star_err=0.04)
    row = routes.table_row(2, 0.6, gk2, gk1, ns)
    assert row.response_minus_gk_direct == pytest.approx(-0.04) and row.response_minus_gk_direct_err == 0.05
    assert row.response_minus_gk1_direct is None and row.j2_0_decorrelated is None
    assert (row.j2_0, row.eta_star_sonine) == (0.02, pytest.approx(float(theory.eta_star(0.6, 2))))
    routes.write([row, row.replace(alpha=0.2)], str(tmp_path))
    data = json.loads((tmp_path / "routes.json").read_text())
    conforms(data, "routes")
    lines = (tmp_path / "routes.csv").read_text().splitlines()
    assert lines[0].split(",")[:4] == ["dim", "alpha", "eta_star_response", "eta_star_response_err"]
    assert lines[1].split(",")[:5] == ["2", "0.6", "1.06", "0.04", "1.1"] and ",," in lines[1]
    # the figure, with one Green-Kubo curve not measured (N = 2 runs have none): drawn without it
    routes.figure([row], ((gk2, gk1.replace(times=None, j_prime=None)), ns), str(tmp_path / "eta_routes.png"))
    assert (tmp_path / "eta_routes.png").stat().st_size > 10_000
    calls = []
    compute = lambda: calls.append(1) or gk2  # noqa: E731
    first = routes._cached(str(tmp_path), "gk", {"a": 1}, results.ViscosityResult, compute)
    again = routes._cached(str(tmp_path), "gk", {"a": 1}, results.ViscosityResult, compute)
    assert len(calls) == 1 and isinstance(again, results.ViscosityResult) and again.to_data() == first.to_data()
    routes._cached(str(tmp_path), "gk", {"a": 2}, results.ViscosityResult, compute)
    path = tmp_path / "points" / "gk.json"
    path.write_text(json.dumps({"settings": {"a": 2}, "result": {"eta_star": 1.0}}))
    routes._cached(str(tmp_path), "gk", {"a": 2}, results.ViscosityResult, compute)
    assert len(calls) == 3
    older = {k: v for k, v in _io.to_strict(gk2).items() if k != "eta_star_fit"}  # a value added since
    path.write_text(json.dumps({"settings": {"a": 2}, "result": older}))
    read = routes._cached(str(tmp_path), "gk", {"a": 2}, results.ViscosityResult, compute)
    assert len(calls) == 3 and read.eta_star_fit is None and read.eta_star == 1.10


def test_routes_runs_have_their_own_seeds(monkeypatch):
    """Every run of the routes tables with seeds 0 and 1 (three per point: J', J and the response) gets its own
    seed, and the same point of the same table the same one (the cache's settings name it): with one seed for
    all, the J' and J runs of a point started from the same states and the points shared random numbers."""
    from test_results import _sample

    from jaxdsmc import results, routes

    used = []
    gk = _sample(results.ViscosityResult).replace(interrupted=False)
    ns = _sample(results.NavierStokesResult).replace(interrupted=False)
    monkeypatch.setattr(experiments, "viscosity", lambda *a, seed, **k: used.append(seed) or [gk])
    monkeypatch.setattr(response, "navier_stokes", lambda *a, seed, **k: used.append(seed) or ns)
    size = {"target_error": 0.01, "particles": 2000, "replicas": 16, "progress": False}
    for seed in (0, 1):
        for dim, alphas in routes.ALPHAS.items():
            for alpha in alphas:
                routes.point(dim, alpha, seed=seed, **size)
    assert len(used) == 2 * 3 * 9 and len(set(used)) == len(used)
    again = []
    monkeypatch.setattr(response, "navier_stokes", lambda *a, seed, **k: again.append(seed) or ns)
    routes.point(2, 0.6, seed=1, **size)
    assert again == [routes.point_seeds(1, 2, 0.6)["response"]] and again[0] in used


def test_heat_routes_row_and_files(tmp_path):
    """The heat table (``routes.HEAT``) from three typed runs: kappa'* by the force and by both Green-Kubo runs,
    the force's differences from them with the errors combined, null where a run cannot give a value, kappa* and
    mu* apart from the Green-Kubo runs, the Sonine values of kappa* - mu*/2; heat_routes.csv and .json (under its
    schema) and kappa_routes.png."""
    from test_results import _sample

    from jaxdsmc import results, routes

    gk = _sample(results.TransportResult).replace(kappa_prime_star=0.95, kappa_prime_star_err=0.02, interrupted=False)
    gk1 = gk.replace(kappa_prime_star=float("nan"), kappa_star=1.3, mu_star=0.7)
    force = _sample(results.HeatResult).replace(kappa_prime_star=0.91, kappa_prime_star_err=0.03, kappa_star=None)
    row = routes.heat_row(2, 0.6, {"force": force, "heat-gk": gk, "heat-gk1": gk1})
    assert row.force_minus_gk == pytest.approx(-0.04)
    assert row.force_minus_gk_err == pytest.approx(math.hypot(0.02, 0.03))
    assert row.kappa_prime_star_gk1 is None and row.force_minus_gk1 is None and row.kappa_star_force is None
    assert (row.kappa_star_gk1, row.mu_star_gk1) == (1.3, 0.7)
    sonine = theory.kappa_star(0.6, 2, "modified") - theory.mu_star(0.6, 2, "modified") / 2
    assert row.kappa_prime_star_modified_sonine == pytest.approx(float(sonine))
    routes.write([row, row.replace(alpha=0.2)], str(tmp_path), routes.HEAT.stem)
    conforms(json.loads((tmp_path / "heat_routes.json").read_text()), "heat_routes")
    lines = (tmp_path / "heat_routes.csv").read_text().splitlines()
    assert lines[0].split(",")[:3] == ["dim", "alpha", "kappa_prime_star_force"] and len(lines) == 3
    routes.HEAT.figure([row, row.replace(alpha=0.2)], None, str(tmp_path / "kappa_routes.png"))
    assert (tmp_path / "kappa_routes.png").stat().st_size > 10_000


def test_heat_routes_have_their_own_seeds(monkeypatch):
    """The heat table's runs (transport of natural and decorrelated origins, the force) get seeds of their own,
    shared with no run of the eta* table at any point, and the table's target errors and time caps: the
    one-particle route at twice the target, t = 3000 and 12000 (150 and 300 with --quick)."""
    from test_results import _sample

    from jaxdsmc import heat, results, routes

    calls = []
    tr = _sample(results.TransportResult).replace(interrupted=False)
    hr = _sample(results.HeatResult).replace(interrupted=False)
    monkeypatch.setattr(experiments, "transport", lambda *a, seed, **k: calls.append((seed, k)) or [tr])
    monkeypatch.setattr(heat, "heat_response", lambda *a, seed, **k: calls.append((seed, k)) or hr)
    for quick in (False, True):
        size = {"particles": 200, "replicas": 6, "seed": 0, "progress": False}
        routes.runs(routes.HEAT, 2, 0.6, target_error=0.03, quick=quick, **size)
    (s1, k1), (s2, k2), (s3, k3) = calls[:3]
    assert (k1["origins"], k1["time"], k1["target_error"]) == ("natural", 3000.0, 0.03)
    assert (k2["origins"], k2["time"], k2["target_error"]) == ("decorrelated", 12000.0, 0.06)
    assert k3["target_error"] == 0.03 and [c[1].get("time") for c in calls[3:5]] == [150.0, 300.0]
    eta = {s for dim, alphas in routes.ALPHAS.items() for a in alphas for s in routes.point_seeds(0, dim, a).values()}
    heat_seeds = {
        s
        for dim, alphas in routes.ALPHAS.items()
        for a in alphas
        for s in routes.point_seeds(0, dim, a, routes.HEAT.routes).values()
    }
    assert len(heat_seeds) == 3 * 9 and not heat_seeds & eta and {s1, s2, s3} <= heat_seeds


@pytest.mark.slow
def test_reproduce_routes_heat_quick(tmp_path):
    """``jaxdsmc reproduce --routes --heat --quick`` at N = 100 and 6 replicas: the three runs of its point (alpha =
    0.6), the table and the figure, the JSON under its schema, every kappa'* measured; run again, it reads the
    finished runs from points/ instead of running them."""
    from jaxdsmc import cli

    out = tmp_path / "heat"
    args = ["reproduce", "--routes", "--heat", "--quick", "--particles", "100", "--replicas", "6", "--quiet"]
    assert cli.main([*args, "--out", str(out)]) == 0
    data = json.loads((out / "heat_routes.json").read_text())
    conforms(data, "heat_routes")
    assert [r["alpha"] for r in data] == [0.6]
    routes = ("force", "gk", "gk1")
    assert all(data[0][f"kappa_prime_star_{k}"] is not None for k in routes), data[0]
    assert (out / "kappa_routes.png").stat().st_size > 10_000
    stamps = {p.name: p.stat().st_mtime_ns for p in (out / "points").iterdir()}
    assert len(stamps) == 3
    assert cli.main([*args, "--out", str(out)]) == 0
    assert {p.name: p.stat().st_mtime_ns for p in (out / "points").iterdir()} == stamps


def test_routes_bad_input(tmp_path, capsys):
    from jaxdsmc import cli

    for extra, name in (
        (["--dim", "3"], "routes"),
        (["--replicas", "3"], "replicas"),
        (["--alphas", "0.5"], "routes"),
        (["--heat", "--replicas", "4"], "replicas"),  # the force's fit needs 6
    ):
        code = cli.main(["reproduce", "--routes", "--out", str(tmp_path / "r"), *extra])
        err = capsys.readouterr().err
        assert code == 2 and err.count("\n") == 1 and name in err, err
        assert not (tmp_path / "r").exists()


@pytest.mark.slow
@pytest.mark.ci
def test_thermostat_response_is_the_unweighted_green_kubo_integral():
    """alpha = 0.6: the response of the gas heated by the anti-drag thermostat (constant a_st) and the
    unweighted integral of J'(t) of the steady dynamics (``eta_star_thermostat`` of ``viscosity``), both
    at about 2%, agree within 3 combined standard errors, and lie above the cooling gas's eta* (Eq. 24,
    weighted by exp(-omega0 t)) by far more than that: the check resolves the thermostat."""
    scene = Scene(particles=2000, replicas=16)
    ns = response.navier_stokes(scene, 0.6, thermostat=True, target_error=0.02, progress=False)
    gk = experiments.viscosity(scene, 0.6, time=3000.0, target_error=0.015, progress=False)[0]
    diff = ns["eta_star"] - gk["eta_star_thermostat"]
    err = math.hypot(ns["eta_star_err"], gk["eta_star_thermostat_err"])
    assert abs(diff) < 3 * err, (ns["eta_star"], gk["eta_star_thermostat"], err)
    assert gk["eta_star_thermostat"] - gk["eta_star"] > 5 * err


@pytest.mark.slow
def test_three_routes_agree_at_weak_dissipation():
    """alpha = 0.9, where J2(0) is negligible: the shear response and the Green-Kubo integrals of J' (natural
    origins) and of the one-particle J (decorrelated origins), each to about 3%, agree pairwise within 3
    combined standard errors (``routes.point``; seed 1, N = 1000). Its resolution is about 13% of eta*: the
    response scaled by 1.15 fails it (checked)."""
    from jaxdsmc import routes

    row, _, _ = routes.point(
        2, 0.9, target_error=0.03, one_particle_error=0.03, particles=1000, replicas=16, seed=1, progress=False
    )
    values = {k: (row[f"eta_star_{k}"], row[f"eta_star_{k}_err"]) for k in ("response", "gk_direct", "gk1_direct")}
    for a, b in (("response", "gk_direct"), ("response", "gk1_direct"), ("gk_direct", "gk1_direct")):
        (x, ex), (y, ey) = values[a], values[b]
        assert abs(x - y) < 3 * math.hypot(ex, ey), (a, b, values)
