"""The heat-flux force route (jaxdsmc.heat, docs/heat_response.md): zero amplitude is the engine bit for bit,
the kick's exact identities, the flux odd in the amplitude, the elastic kappa* in standard errors, bad input."""

import json
import math

import jax
import numpy as np
import pytest

import jaxdsmc as jd
from jaxdsmc import cli, dynamics, heat
from jaxdsmc._validate import BadInput
from jaxdsmc.analysis import observable
from jaxdsmc.runner import simulate

CE_DISKS = 1.029724
#: kappa* of elastic hard spheres, Chapman-Enskog (docs/heat_response.md)
CE_SPHERES = 1.025218


def _flux_run(n, replicas, amplitudes, alpha=1.0, time=30.0, start=10.0, seed=0, heat_force=True, dim=2):
    scene = jd.Scene(
        dim=dim, particles=n, replicas=replicas, heat_force=heat_force, observables=(heat.HeatFluxAverages(40),)
    )
    omega0 = 0.0 if alpha == 1.0 else jd.experiments.default_omega0(alpha, dim)
    scene = scene.replace(streaming=omega0 > 0)
    params = jd.Params(alpha=alpha, omega0=omega0, heat=np.asarray(amplitudes, float))
    run = simulate(scene, params, time=time, seed=seed, window=(start, time), progress=False)
    return run, heat.replica_estimates(observable(run, heat.HeatFluxAverages).blocks, amplitudes, dim)


def test_zero_amplitude_is_the_engine_bit_for_bit():
    scene = jd.Scene(dim=2, particles=200, replicas=2, streaming=True, observables=(jd.StationaryAverages(),))
    params = jd.Params(alpha=0.7, omega0=0.35)
    plain = simulate(scene, params, time=8.0, seed=4, progress=False)
    forced = simulate(
        scene.replace(heat_force=True), jd.Params(alpha=0.7, omega0=0.35, heat=0.0), time=8.0, seed=4, progress=False
    )
    for a, b in zip(jax.tree.leaves(plain.states), jax.tree.leaves(forced.states), strict=True):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))


def test_kick_keeps_momentum_and_its_work_is_minus_h_times_the_flux():
    rng = np.random.default_rng(0)
    u = rng.standard_normal((500, 3))
    u -= u.mean(0)
    h = 0.03
    new = np.asarray(dynamics.heat_kick(jax.numpy.asarray(u), jax.numpy.asarray(h)))
    np.testing.assert_allclose(new.sum(0), 0.0, atol=1e-10)
    b = ((u * u[:, :1]).mean(0) - u[:, :1] * u) / 2
    work = (np.sum(new**2) - np.sum(u**2)) / 2
    exact = -h * np.sum(np.sum(u**2, 1) * u[:, 0]) / 2 + h * h * np.sum(b**2) / 2
    assert work == pytest.approx(exact, rel=1e-10)


def test_flux_is_odd_in_the_amplitude():
    _, est = _flux_run(300, 6, [0.12, -0.12], time=25.0)
    kappa = est["kappa"]  # the same kappa'* for both signs: the flux reverses with the force
    diff = kappa[0] - kappa[1]
    se = diff.std(ddof=1) / math.sqrt(diff.size)
    assert abs(diff.mean()) < 3 * se
    assert kappa.mean() > 0.5  # a flux opposite to epsilon, of the size of kappa0


@pytest.mark.parametrize(
    "dim,exact,replicas", [(2, CE_DISKS, 8), pytest.param(3, CE_SPHERES, 32, marks=[pytest.mark.slow, pytest.mark.ci])]
)
def test_elastic_kappa_in_standard_errors(dim, exact, replicas):
    """kappa'* = kappa* of the elastic gas (alpha = 1, epsilon = 0.1, N = 400, t = 30) within 3 standard errors of
    the Chapman-Enskog value of disks (8 replicas) and, slow and in CI (its compilation takes some 20 s on the
    loaded machine), of spheres (32 replicas: 8 gave an error above 0.1): d enters the flux's reduction by
    kappa0 = d (d + 2) eta0 / (2 (d - 1)) and the force's impulse."""
    run, est = _flux_run(400, replicas, [0.1], time=30.0, seed=2, dim=dim)
    k = est["kappa"][0]
    m, se = k.mean(), k.std(ddof=1) / math.sqrt(k.size)
    print(f"d = {dim}: kappa'* = {m:.4f} +- {se:.4f}, Chapman-Enskog {exact}")
    assert int(np.sum(run.states.violations)) == 0
    assert abs(m - exact) < 3 * se, (m, se)
    assert se < 0.1  # 3 standard errors: a 25% error of the force or the reduction fails


@pytest.mark.slow
def test_elastic_kappa_disks_fit_at_2_percent():
    r = heat.heat_response(jd.Scene(dim=2, particles=2000, replicas=48), 1.0, progress=False, seed=1)
    assert r.gmax_violations == 0
    assert r.kappa_star_err < 0.025
    assert abs(r.kappa_star - CE_DISKS) < 3 * r.kappa_star_err


@pytest.mark.parametrize(
    "args, word",
    [
        (["--amplitudes=-0.1,0.1"], "amplitudes"),
        (["--amplitudes", "nan,0.1"], "amplitudes"),
        (["--amplitudes", "0.1,0.5"], "amplitudes"),
        (["--amplitudes", "0.1"], "amplitudes"),
        (["--time", "10"], "time"),
        (["--replicas", "3"], "replicas"),
        (["--law", "exponential", "--g-c", "1"], "law"),
    ],
)
def test_bad_input_one_line_exit_2_nothing_written(tmp_path, capsys, args, word):
    path = tmp_path / "out.json"
    code = cli.main(["heat", "--alpha", "0.6", *args, "--json", str(path), "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and word in err[0]
    assert not path.exists()


def test_elastic_amplitude_that_heats_too_fast_is_refused(capsys):
    assert cli.main(["heat", "--alpha", "1", "--amplitudes", "0.1,0.3", "--quiet"]) == 2
    assert "amplitudes" in capsys.readouterr().err


def test_force_with_shear_is_refused():
    with pytest.raises(BadInput, match="heat_force"):
        jd.Scene(dim=2, particles=100, heat_force=True, shear="constant")


def test_two_particles_strict_json(tmp_path):
    path = tmp_path / "out.json"
    code = cli.main(["heat", "--alpha", "0", "--particles", "2", "--replicas", "6", "--json", str(path), "--quiet"])
    assert code == 0
    data = json.loads(path.read_text(), parse_constant=lambda c: pytest.fail(f"non-strict JSON: {c}"))
    assert data["route"] == "force_response"
    assert data["kappa_prime_star"] is None  # two particles carry no heat flux
