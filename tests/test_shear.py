"""Uniform shear flow: the sheared streaming is exact, a = 0 is the plain engine, the steady flow balances
its energy (docs/shear.md)."""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from conftest import conforms

from jaxdsmc import Params, Scene, dynamics, shear, simulate, theory
from jaxdsmc.shear import StressAverages


@pytest.mark.parametrize("streaming", [False, True])
def test_zero_shear_is_the_plain_engine(streaming):
    """A shearing scene at a = 0 makes every decision and moves every velocity bit for bit as the plain
    engine (``Scene(shear=None)``, the plain engine itself, compiles no shear at all). Its clock may differ in
    the last bits of float64 and its majorant in the last bit of float32: XLA fuses the (exact) factor 1 of the
    sheared majorant, and the sheared frame's |u|^2, into different instruction sequences."""
    base = Scene(particles=200, replicas=2, streaming=streaming)
    params = Params(alpha=0.7, omega0=0.3 if streaming else 0.0)
    runs = [simulate(sc, params, time=6.0, seed=4, progress=False) for sc in (base, base.replace(shear="cooling"))]
    for name in ("velocities", "collisions", "candidates", "violations", "steps"):
        a, b = (np.asarray(getattr(r.states, name)) for r in runs)
        np.testing.assert_array_equal(a, b, err_msg=name)
    np.testing.assert_allclose(runs[0].states.time, runs[1].states.time, rtol=1e-7)
    np.testing.assert_allclose(runs[0].states.vmax2, runs[1].states.vmax2, rtol=4 * np.finfo(np.float32).eps)


def _integral(f, t0, t1, n=200001):
    """Midpoint rule: f is never evaluated at the ends, where a switch-on may jump."""
    t = np.linspace(t0, t1, n)
    return float(np.sum(f((t[1:] + t[:-1]) / 2) * np.diff(t)))


@pytest.mark.parametrize("mode", ["constant", "cooling"])
@pytest.mark.parametrize("t_on", [0.0, 0.35])
def test_fold_applies_the_closed_form_streaming(mode, t_on):
    """Between collisions V = exp(omega0 (t - t_f)) (I - b E) u with b the integral of a_st: the fold of a
    state at internal time tau equals that map with b integrated numerically from its definition, including a
    switch-on inside the fold."""
    omega0, a, t_fold = 0.4, 0.7, 0.2
    scene = Scene(particles=64, streaming=True, shear=mode)
    params = Params(alpha=0.8, omega0=omega0, shear=a, shear_start=t_on)
    state = dynamics.init(scene.replace(dtype="float64"), jax.random.key(0))
    scene = scene.replace(dtype="float64")
    tau = 0.5
    state = dataclasses.replace(state, tau=jnp.float64(tau), fold_time=jnp.float64(t_fold))
    t_end = t_fold + np.log1p(omega0 * tau) / omega0

    def a_st(t):
        on = t >= t_on
        return np.where(on, a * (np.exp(omega0 * (t - t_on)) if mode == "cooling" else 1.0), 0.0)

    # piecewise, split at the jump of the switch-on
    cut = min(max(t_on, t_fold), t_end)
    b = _integral(a_st, t_fold, cut) + _integral(a_st, cut, t_end)
    assert float(dynamics.strain(scene, state, jnp.float64(tau), params)) == pytest.approx(b, rel=1e-8)
    u = np.asarray(state.velocities)
    com = u.mean(0)
    expect = (1 + omega0 * tau) * (u - com)
    expect[:, 0] -= b * (1 + omega0 * tau) * (u - com)[:, 1]
    folded = dynamics.fold(scene, state, params)
    np.testing.assert_allclose(np.asarray(folded.velocities), expect, rtol=1e-7, atol=1e-12)


def test_stored_energy_follows_the_sheared_collisions():
    """Between folds the stored energy is updated by each step's collisions, which act in the sheared frame:
    after a sweep's steps (no fold) it is still sum |u|^2 of the stored velocities."""
    scene = Scene(particles=400, streaming=True, shear="constant", dtype="float64")
    params = Params(alpha=0.5, omega0=0.2, shear=2.0)
    state = dynamics.init(scene, jax.random.key(1))
    step = jax.jit(lambda key, st: dynamics.step(scene, key, st, params)[0])
    for i in range(30):
        state = step(jax.random.key(100 + i), state)
    assert int(state.collisions) > 100
    stored = float(jnp.sum(state.velocities**2))
    assert float(state.energy) == pytest.approx(stored, rel=1e-12)


def test_majorant_bounds_the_sheared_pairs():
    """||I - b E|| is the largest singular value of the shear map, so the majorant bounds every pair."""
    for b in (0.0, 0.1, 1.0, 7.5):
        m = np.array([[1.0, -b], [0.0, 1.0]])
        assert float(np.sqrt(dynamics.shear_norm2(jnp.float64(b)))) == pytest.approx(np.linalg.norm(m, 2), rel=1e-12)


def test_steady_flow_energy_balance_and_grad():
    """The steady flow at alpha = 0.7 (d = 2): zeta* + a* P_xy* = 0 within 3 standard errors, the trace of P*
    is d to rounding, no majorant violation, and a* and eta* near Grad's values (the DSMC values differ from
    Grad's by about 5%: 0.622(1) and 0.706(2) at N = 1000, docs/shear.md)."""
    r = shear.steady(Scene(particles=500, replicas=4), 0.7, time=60.0, seed=1, progress=False)
    bal = r["energy_balance"]
    assert abs(bal["value"]) < 3 * bal["err"], bal
    assert r["Pxx_star"] + r["Pyy_star"] == pytest.approx(2.0, abs=1e-12)
    assert r["gmax_violations"] == 0
    grad = theory.usf_grad(0.7, 2)
    for name in ("a_star", "eta_star"):  # Grad's values are approximate: 5% of model error, and 3 sigma
        assert abs(r[name] - float(grad[name])) < 0.05 * float(grad[name]) + 3 * r[name + "_err"], (name, r[name])
    assert r["Pxy_star"] < 0 and r["Pxx_star"] > 1 > r["Pyy_star"]


def test_bad_shear_input():
    with pytest.raises(ValueError, match=r"shear must be in \[0, inf\), got -0.1"):
        Params(alpha=0.5, shear=-0.1)
    with pytest.raises(ValueError, match=r"shear_start must be a number in \[0, inf\)"):
        Params(alpha=0.5, shear_start=float("nan"))
    with pytest.raises(ValueError, match="shear must be one of"):
        Scene(shear="oscillating")
    with pytest.raises(ValueError, match="StressAverages: the scene must shear"):
        simulate(Scene(particles=10, observables=(StressAverages(),)), Params(alpha=0.5), time=1.0, progress=False)


@pytest.mark.parametrize(
    "args,name",
    [
        (["--rate", "-1"], "rate"),
        (["--alpha", "1.0"], "alpha"),
        (["--alpha", "1.0", "--rate", "0.5"], "alpha"),
        (["--rate", "nan"], "rate"),
        (["--rate", "0"], "rate"),
        (["--time", "10"], "time"),
        (["--thermostat"], "thermostat"),
        (["--amplitudes", "0.1,0.2"], "amplitudes"),
        (["--target-error", "0.01"], "target_error"),
        (["--navier-stokes", "--amplitudes", "0.1,0.5"], "amplitudes"),
        (["--navier-stokes", "--amplitudes", "0.1,-0.2"], "amplitudes"),
        (["--navier-stokes", "--amplitudes", "0.1"], "amplitudes"),
        (["--navier-stokes", "--amplitudes", "0.1,0.1"], "amplitudes"),
        (["--navier-stokes", "--time", "50"], "time"),
        (["--navier-stokes", "--rate", "0.5"], "rate"),
        (["--navier-stokes", "--estimator", "tangent"], "estimator"),
        (["--navier-stokes", "--replicas", "4"], "replicas"),
        (["--navier-stokes", "--target-error", "0"], "target_error"),
        (["--navier-stokes", "--law", "exponential", "--g-c", "1"], "law"),
    ],
)
def test_bad_shear_command_is_one_line_exit_2_and_no_file(tmp_path, capsys, args, name):
    from jaxdsmc import cli

    path = tmp_path / "out.json"
    code = cli.main(["shear", "--alpha", "0.6", *args, "--json", str(path), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.count("\n") == 1 and name in err and "Traceback" not in err
    assert not path.exists()


def test_shear_command_writes_the_steady_flow(tmp_path, capsys):
    """The command's JSON is the steady flow of the library call, with its energy balance and Grad's values;
    the report prints the balance."""
    import json

    from jaxdsmc import cli

    path = tmp_path / "out.json"
    args = ["shear", "--alpha", "0.8", "--particles", "200", "--replicas", "4", "--time", "20", "--seed", "3"]
    assert cli.main([*args, "--quiet", "--json", str(path)]) == 0
    out = capsys.readouterr().out
    data = json.loads(path.read_text())
    assert "energy balance" in out and f"{data['a_star']:.5f}" in out
    lib = shear.steady(Scene(particles=200, replicas=4), 0.8, time=20.0, seed=3, progress=False)
    for key in ("a_star", "eta_star", "Pxy_star", "zeta_star", "transient"):
        assert data[key] == lib[key], key
    conforms(data, "shear")
    assert data["grad"]["a_star"] == pytest.approx(float(theory.usf_grad(0.8, 2)["a_star"]), rel=1e-12)


@pytest.mark.slow
@pytest.mark.ci
@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("alpha", [0.9, 0.7, 0.5])
def test_steady_energy_balance_slow(dim, alpha):
    """The exact identity zeta* + (2/d) a* P_xy* = 0 within 3 standard errors at the command's defaults,
    P_xx* and P_xy* within 4% of Grad's (measured deviations up to 2.4% in d = 2 and 0.5% in d = 3; zeta* and
    so a* deviate more, docs/shear.md)."""
    r = shear.steady(Scene(particles=1000, replicas=8, dim=dim), alpha, time=100.0, seed=11, progress=False)
    bal = r["energy_balance"]
    assert abs(bal["value"]) < 3 * bal["err"], bal
    grad = theory.usf_grad(alpha, dim)
    for key in ("Pxx_star", "Pxy_star"):
        assert r[key] == pytest.approx(float(grad[key]), rel=0.04), key
    assert sum(r[f"P{c}{c}_star"] for c in "xyz"[:dim]) == pytest.approx(dim, abs=1e-12)
