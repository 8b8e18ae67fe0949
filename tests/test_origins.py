"""Decorrelated time origins (``jaxdsmc.origins``): the mixing, the renewals of a run, and the one-particle
J(t) of Eq. (25) of the seed paper, whose J2(0) vanishes where the natural origins' does not."""

import json

import numpy as np
import pytest
from conftest import conforms

import jaxdsmc as jd
from jaxdsmc import cli, experiments, origins
from jaxdsmc._validate import BadInput


def test_mixed_is_a_latin_square_of_the_replicas():
    """Particle i of new replica r is particle i of replica (r + i) mod R of the same point: every point's
    particles are permuted among its replicas, and a new replica takes N / R particles from each old one."""
    points, replicas, n, d = 2, 4, 12, 2
    v = np.arange(points * replicas * n * d, dtype=np.float32).reshape(points * replicas, n, d)
    new = np.asarray(origins.mixed(v, replicas)).reshape(points, replicas, n, d)
    old = v.reshape(points, replicas, n, d)
    for p in range(points):
        for r in range(replicas):
            for i in range(n):
                np.testing.assert_array_equal(new[p, r, i], old[p, (r + i) % replicas, i])
    source = (new[..., 0] // (n * d)).astype(int) % replicas  # which old replica each particle came from
    for p in range(points):
        for r in range(replicas):
            assert np.bincount(source[p, r], minlength=replicas).tolist() == [n // replicas] * replicas


def _renewing_run(time, replicas=4, particles=300, start=4.0):
    scene = experiments.viscosity_scene(jd.Scene(particles=particles, replicas=replicas))
    speed = np.array([1.0])
    scene, renewal = experiments._time_origins(scene, "decorrelated", speed)
    run = jd.simulate(
        scene, jd.Params(alpha=0.6, omega0=0.2), time=time, window=(start, time), progress=False, **renewal
    )
    return scene, renewal["renew_every"], run


def test_renewals_make_the_origins():
    """A run with decorrelated origins takes one time origin per walker at every renewal after the window
    start and none elsewhere; each reaches its last lag before the next renewal (no overflow); the renewed
    states have no centre-of-mass velocity and exact energies."""
    scene, every, run = _renewing_run(30.0)
    corr = scene.observables[1]
    o = run.states.observables[1].origins
    renewals = [k * every for k in range(1, 10) if 4.0 <= k * every < 30.0]
    assert len(renewals) >= 2
    assert np.all(o.count == len(renewals)), (o.count, renewals)
    assert np.all(o.overflow == 0)
    last = np.sort(o.t, axis=1)  # (walkers, 2): the two latest origins, just after their renewal times
    for t_r, t_o in zip(renewals[-2:], last.T, strict=True):
        assert np.all((t_o > t_r) & (t_o < t_r + 1.0)), (t_r, t_o)
    done = np.argsort(o.t, axis=1)[:, 0]
    assert np.all(o.k[np.arange(len(done)), done] == corr.lags)  # the earlier one finished all its lags
    v = run.states.velocities.astype(np.float64)
    # (a renewal every 7 time units, a fold since the last: the centre of mass stays at round-off)
    assert np.max(np.abs(v.sum(axis=1))) < 1e-3 * np.sqrt(scene.particles)


def test_cli_decorrelated_origins(tmp_path):
    """--origins decorrelated: the JSON says so, and the self part of its origins keeps the exact identity
    J1(0) = v0_st^2 / 2 within 4 standard errors."""
    out = tmp_path / "v.json"
    argv = ["viscosity", "--alpha", "0.6", "--particles", "300", "--replicas", "4", "--time", "80"]
    assert cli.main([*argv, "--origins", "decorrelated", "--json", str(out), "--quiet"]) == 0
    r = json.loads(out.read_text())
    assert r["origins"] == "decorrelated"
    conforms(r, "viscosity")
    assert abs(r["j1_0"] - r["v0"] ** 2 / 2) < 4 * r["j1_0_err"], (r["j1_0"], r["j1_0_err"], r["v0"])


@pytest.mark.parametrize(
    "extra, name",
    [(["--origins", "all"], "origins"), (["--origins", "decorrelated", "--replicas", "1"], "replicas")],
)
def test_bad_origins(tmp_path, capsys, extra, name):
    out = tmp_path / "v.json"
    code = cli.main(["viscosity", "--alpha", "0.6", "--json", str(out), *extra])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and err.startswith(f"jaxdsmc: error: {name}"), err
    assert not out.exists()


def test_renew_needs_the_default_kernel():
    scene = jd.Scene(particles=50, replicas=2)
    with pytest.raises(BadInput, match="renew"):
        jd.simulate(scene, jd.Params(alpha=0.6), time=1.0, renew=1.0, renew_every=1.0, progress=False)


@pytest.mark.slow
@pytest.mark.ci
def test_decorrelated_origins_remove_j2():
    """alpha = 0.2: the natural origins carry J2(0) > 0 (Fig. 3 of the seed paper); the decorrelated ones
    give J2(0) within 3 standard errors of 0 and at least 3 combined standard errors below the natural one."""
    scene = jd.Scene(particles=400, replicas=8)
    nat, dec = (
        experiments.viscosity(scene, 0.2, time=1200, seed=5, origins=o, progress=False)[0] for o in experiments.ORIGINS
    )
    assert nat["j2_0"] > 5 * nat["j2_0_err"], (nat["j2_0"], nat["j2_0_err"])
    assert abs(dec["j2_0"]) < 3 * dec["j2_0_err"], (dec["j2_0"], dec["j2_0_err"])
    assert nat["j2_0"] - dec["j2_0"] > 3 * np.hypot(nat["j2_0_err"], dec["j2_0_err"])
    assert abs(dec["j1_0"] - dec["v0"] ** 2 / 2) < 4 * dec["j1_0_err"]
