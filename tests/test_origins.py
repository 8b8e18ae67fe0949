"""Decorrelated time origins (``jaxdsmc.origins``): the mixing, the renewals of a run, and the one-particle
J(t) of Eq. (25) of the seed paper, whose J2(0) vanishes where the natural origins' does not."""

import json
import math

import jax
import numpy as np
import pytest
from conftest import conforms

import jaxdsmc as jd
from jaxdsmc import cli, experiments, origins, viscosity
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


def test_renewals_keep_the_energy_of_an_elastic_gas():
    """alpha = 1 without streaming conserves energy, and so does a renewal (the permutation, then the
    centre-of-mass velocity removed and the energy it took given back): the ensemble's T stays 1/2 to
    round-off over about 14 renewals (a replica's changes: the permutation moves energy between replicas).
    Without the energy given back, each renewal cools N = 100 disks by about 1/N."""
    scene = experiments.viscosity_scene(jd.Scene(particles=100, replicas=4))
    scene, renewal = experiments._time_origins(scene, "decorrelated", np.array([1.0]))
    run = jd.simulate(scene, jd.Params(alpha=1.0), time=100.0, window=(4.0, 100.0), progress=False, **renewal)
    assert np.all(run.states.observables[1].origins.count >= 12)
    v = np.asarray(run.states.velocities, np.float64)
    temperature = (v**2).sum() / (v.shape[0] * scene.particles * scene.dim)
    assert abs(temperature - 0.5) < 1e-5, temperature
    assert np.max(np.abs(v.sum(axis=1))) < 1e-3


def test_time_blocks_hold_the_equal_time_sums():
    """The decorrelated origins' equal-time sums per time block (``EqualTimeBlocks``) add up to the
    correlation's own: origin weights, B and S0, and at lag 0 C and SA; and the blocks they fill
    are the blocks of the renewal times."""
    scene, every, run = _renewing_run(40.0)
    corr = scene.observables[1]
    carry = run.states.observables[1]
    blocks = carry.blocks
    sums = viscosity.flux_sums(carry, corr, corr.fluxes[0])
    c0, sa0, sb, s0 = (np.asarray(x, np.float64).sum(axis=1) for x in blocks.parts[0])
    close = lambda a, b: np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-12)  # noqa: E731
    close(np.asarray(blocks.SW).sum(axis=1), sums.SW)
    close(sb, sums.SB)
    close(s0, sums.S0)
    # every origin has reached lag 0 (a fold came after the last renewal): the lag-0 weight is all the origins'
    # weight, so C and SA there hold them all
    close(sums.W[:, 0], sums.SW)
    close(c0, sums.C[:, 0])
    close(sa0, sums.SA[:, 0])
    renewals = np.array([k * every for k in range(1, 10) if 4.0 <= k * every < 40.0])
    filled = np.flatnonzero(np.asarray(blocks.SW)[0] > 0)
    assert filled.size == renewals.size, (filled, renewals)
    # an origin is taken at the first fold after its renewal, within a time unit of it
    lo, hi = (4.0 + (40.0 - 4.0) * (filled + e) / corr.blocks for e in (0, 1))
    assert np.all((lo < renewals + 1.0) & (hi > renewals)), (lo, hi, renewals)


def test_equal_time_errors_come_from_the_time_blocks():
    """The error bars of J'(0), J1(0) and J2(0) from decorrelated origins are the jackknife over the time
    blocks of the whole ensemble (the replicas share particles), recomputed here from the block sums at
    alpha = 1, where Phi = 2 c_x c_y exactly: J'(0) = (2 / v0^2) cov(A, B) / (N n_comp), J1(0) likewise from S0."""
    scene = experiments.viscosity_scene(jd.Scene(particles=200, replicas=4))
    scene, renewal = experiments._time_origins(scene, "decorrelated", np.array([1.0]))
    run = jd.simulate(scene, jd.Params(alpha=1.0), time=80.0, window=(4.0, 80.0), progress=False, **renewal)
    m = viscosity.measure(run)
    blocks = run.states.observables[1].blocks
    stat = jax.tree.map(lambda v: np.asarray(v, np.float64), run.states.observables[0].blocks)
    filled = np.asarray(blocks.SW).sum(axis=0) > 0
    pool = lambda x: np.asarray(x, np.float64).sum(axis=0)[filled]  # noqa: E731
    c0, sa0, sb, s0 = blocks.parts[0]
    per = {
        "sw": pool(blocks.SW),
        "c0": pool(c0).sum(axis=(1, 2)),
        "sa0": pool(sa0),
        "sb": pool(sb).sum(axis=(1, 2)),
        "s0": pool(s0).sum(axis=(1, 2, 3)),
        "t": pool(stat.temperature.reshape(4, 50, 2).sum(-1)),
        "dur": pool(stat.duration.reshape(4, 50, 2).sum(-1)),
    }
    loo = {k: v.sum(axis=0) - v for k, v in per.items()}
    n, n_comp = scene.particles, 2
    v0 = np.sqrt(2 * loo["t"] / loo["dur"])
    sw = loo["sw"]
    jp = 2 / v0**2 * (loo["c0"] / sw - np.sum(loo["sa0"] * loo["sb"], axis=1) / sw**2) / (n * n_comp)
    j1 = 2 / v0**2 * loo["s0"] / (sw * n * n_comp)
    for key, x in (("j_prime_0", jp), ("j1_0", j1), ("j2_0", jp - j1)):
        mb = x.size
        err = np.sqrt((mb - 1) / mb * np.sum((x - x.mean()) ** 2))
        np.testing.assert_allclose(m[f"{key}_err"], err, rtol=1e-6, err_msg=key)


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
    scene = jd.Scene(particles=400, replicas=16)
    nat, dec = (
        experiments.viscosity(scene, 0.2, time=1200, seed=5, origins=o, progress=False)[0] for o in experiments.ORIGINS
    )
    assert nat["j2_0"] > 5 * nat["j2_0_err"], (nat["j2_0"], nat["j2_0_err"])
    assert abs(dec["j2_0"]) < 3 * dec["j2_0_err"], (dec["j2_0"], dec["j2_0_err"])
    assert nat["j2_0"] - dec["j2_0"] > 3 * np.hypot(nat["j2_0_err"], dec["j2_0_err"])
    assert abs(dec["j1_0"] - dec["v0"] ** 2 / 2) < 4 * dec["j1_0_err"]


def test_transport_with_decorrelated_origins_runs():
    """Regressions: ``transport --origins decorrelated`` failed on every run with at least two filled time
    blocks (the mu weights of one psi curve against the blocks' v0 values had mismatched shapes); and its
    one-particle equal-time identities failed, since psi was fitted to the histogram of the renewals alone,
    too sparse for the tail: <S_x Phi_kappa,x> came out 0.906 against its exact 1.261(25), -0.355(6) (mu:
    +0.042(6)). The run completes, both identities hold within 3 standard errors (seed 0: -0.016(39) and
    -0.003(8)), and the distinct equal-time parts vanish within 3 combined errors of the blocks."""
    r = experiments.transport(
        jd.Scene(particles=200, replicas=4), 0.3, time=200, origins="decorrelated", progress=False
    )[0]
    assert r["origins"] == "decorrelated"
    for kind in ("kappa", "mu"):
        dev, err = r[f"g_{kind}_self_0_deviation"], r[f"g_{kind}_self_0_deviation_err"]
        assert abs(dev) < 3 * err, (kind, dev, err)
        # the origins carry no pair correlations: the distinct equal-time part, G(0) - G_self(0), is zero within
        # 3 combined standard errors of the blocks (seed 0: -0.05(14), -0.007(15); natural origins +0.019(6) for mu)
        distinct = r[f"g_{kind}_0"] - r[f"g_{kind}_self_0"]
        assert abs(distinct) < 3 * math.hypot(r[f"g_{kind}_0_err"], r[f"g_{kind}_self_0_err"]), (kind, distinct)
