"""Derivatives through the engine: forward and reverse mode agree; the estimators of jaxdsmc.sensitivity."""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxdsmc as jd
from jaxdsmc import dynamics, restitution, sensitivity
from jaxdsmc._validate import BadInput


@pytest.mark.parametrize("law", ["constant", pytest.param("exponential", marks=pytest.mark.slow)])
def test_forward_and_reverse_mode_agree_on_a_short_horizon(law):
    """jax.jacfwd (jvp) and jax.jacrev (vjp, sweeps rematerialised with jax.checkpoint) of the final
    temperature, the time reached and the log-probability of the decisions, float64, to 1e-8."""
    streaming = law == "constant"
    scene = jd.Scene(particles=64, streaming=streaming, score=True, dtype="float64", restitution=restitution.law(law))
    state0 = jd.init(scene, jax.random.key(0))

    def f(theta):
        params = jd.Params(alpha=theta[0], omega0=theta[1] if streaming else 0.0, g_c=theta[2])
        sweep = jax.checkpoint(
            lambda st, k: (jd.sweep(scene, jax.random.fold_in(jax.random.key(1), k), st, params)[0], None)
        )
        st, _ = jax.lax.scan(sweep, state0, jnp.arange(3))
        return jnp.stack([dynamics.temperature(scene, st, params.omega0), st.log_prob, st.time])

    theta = jnp.array([0.6, 0.3, 0.8])
    fwd, rev = jax.jacfwd(f)(theta), jax.jacrev(f)(theta)
    assert np.all(np.isfinite(fwd)) and np.abs(fwd[:2, 0]).min() > 1e-3  # alpha moves T and the score
    if law == "exponential":
        assert np.abs(fwd[:2, 2]).min() > 1e-4  # and so does g_c
    # the score does not depend on omega0 (scale-invariant decisions): exactly 0 up to round-off
    np.testing.assert_allclose(rev, fwd, rtol=1e-8, atol=1e-12 * np.abs(fwd).max())


def _identity(alpha, windows, replicas, seed):
    """omega0 dT_st/domega0 / T_st and dzeta0/domega0 at each alpha (omega0 = zeta0_Sonine/2), in one run
    with windows of 8/omega0 after a transient of 5/omega0."""
    alpha = np.asarray(alpha, float)
    omega0 = np.asarray(jd.theory.zeta0(alpha, 2)) / 2
    start = 5 / omega0
    sr = sensitivity.simulate(
        jd.Scene(particles=100, replicas=replicas, streaming=True),
        jd.Params(alpha=alpha, omega0=omega0),
        wrt=("omega0",),
        time=float(np.max(start + windows * 8 / omega0)) + 1,
        window=(start, np.inf),
        observable=sensitivity.Windows(window=8.0, slice=1.0),
        progress=False,
        seed=seed,
    )
    out = []
    for p in range(alpha.size):
        values, terms, count = sensitivity.window_terms(sr, p)
        assert count.min() >= windows - 1
        ratio = sensitivity.jackknife(lambda t, d, p=p: omega0[p] * d / t, values[:, 0], terms[:, 0, 0])
        out.append((ratio, sensitivity.stationary_derivatives(sr, p)["zeta0"]["omega0"]))
    return out


def _check_identity(results):
    for (ratio, err), (dzeta, dzeta_err) in results:
        print(f"omega0 dT/domega0 / T = {ratio:.4f} +- {err:.4f}, dzeta0/domega0 = {dzeta:.4f} +- {dzeta_err:.4f}")
        assert abs(ratio - 2) < 4 * err and err < 0.05, (ratio, err)
        assert abs(dzeta) < 4 * dzeta_err and dzeta_err < 0.05, (dzeta, dzeta_err)


def test_stationary_identity_omega0_dT_domega0_equals_2T():
    """Exact (docs/physics.md, "Steady representation"): T_st = 2 omega0^2 / zeta0(alpha)^2, so
    omega0 dT_st/domega0 / T_st = 2 and dzeta0/domega0 = 0 (zeta0 of Eq. 10), within 4 standard errors (alpha = 0.6
    here, 0.9 in the slow suite). Windows of 8/omega0 leave an expected truncation bias of about -2 exp(-7.5) ~ -0.001
    (the relaxation of T at the rate omega0, as measured at shorter windows by
    benchmarks/validation/sensitivity_window.py), far below the errors (about 0.03 with 20 windows of 32 replicas)."""
    _check_identity(_identity([0.6], windows=20, replicas=32, seed=3))


@pytest.mark.slow
@pytest.mark.ci
def test_score_estimator_of_the_alpha_derivative_against_differences():
    """dT_st/dalpha at alpha = 0.6 (omega0 = zeta0_Sonine/2) by the score estimator (``sensitivity.steady``,
    what ``steady --sensitivity-method score`` reports: pathwise tangent + score of the decisions, windows of
    6/omega0) against the fourth-order differences of plain runs (``differences.steady``, the default
    method), within 4 combined standard errors, and dzeta0/domega0 = 0 (the identity omega0 dT_st/domega0 =
    2 T_st). N = 16 with many replicas: the score's noise per replica does not grow with N, its share does not
    vanish (here the pathwise part alone is 1.83(2) against the differences' 1.64(2), 7 standard errors; at
    N = 100 it is about 25% off), so the test resolves a dropped score term; a score weighted 2x (about 1.2(4))
    it does not."""
    from jaxdsmc import differences, experiments

    omega0 = experiments.default_omega0(0.6, 2)
    size = {"time": 400.0, "transient": 5 / omega0, "progress": False}
    s = sensitivity.steady(jd.Scene(particles=16, replicas=256), 0.6, omega0, seed=21, **size)
    d = differences.steady(jd.Scene(particles=16, replicas=128), 0.6, omega0, seed=22, **size)
    (v, e), (f, fe) = ((x["temperature"]["alpha"]["value"], x["temperature"]["alpha"]["err"]) for x in (s, d))
    print(f"dT_st/dalpha: score {v:.4f} +- {e:.4f}, differences {f:.4f} +- {fe:.4f}")
    assert abs(v - f) < 4 * np.hypot(e, fe) and fe < 0.03 * f, (v, e, f, fe)
    z = s["zeta0"]["omega0"]
    assert abs(z["value"]) < 4 * z["err"] and z["err"] < 0.05, z


@pytest.mark.slow
def test_stationary_identity_at_two_alphas():
    _check_identity(_identity([0.6, 0.9], windows=40, replicas=32, seed=4))


@dataclasses.dataclass(frozen=True)
class _CountingTrace(sensitivity.Trace):
    """A Trace that counts how often its step hook is traced (compiled)."""

    counter: list = dataclasses.field(default_factory=list, hash=False, compare=False)

    def on_step(self, *args):
        self.counter.append(1)
        return super().on_step(*args)


def test_free_cooling_maxwellian_short_time_slope():
    """From a Maxwellian at T(0) = 1/2, dT/dt(0) = -zeta_M T(0) with zeta_M = nu0 ((d+2)/(4d)) (1 - alpha^2)
    v0 (docs/physics.md, "Homogeneous cooling state"), so dT(t)/dalpha = 2 alpha sqrt(pi) T(0)^(3/2) t + O(t^2)
    (d = 2). A straight-line fit of dT(t)/dalpha / t over 0 < t <= 0.2 per replica gives the slope, within 4 standard
    errors (the O(t^2) remainder of the fit, with zeta_M t <= 0.16, is about 1%, below the error). Another alpha does
    not recompile."""
    scene, obs = jd.Scene(particles=200, replicas=64), _CountingTrace(points=11)
    sr = sensitivity.simulate(scene, jd.Params(alpha=0.6), wrt=("alpha",), time=0.2, observable=obs, progress=False)
    traced = len(obs.counter)
    sensitivity.simulate(scene, jd.Params(alpha=0.7), wrt=("alpha",), time=0.2, observable=obs, progress=False)
    assert len(obs.counter) == traced >= 1
    rec, tan = sr.records, sr.tangents
    terms = sensitivity.score_terms(rec.temperature[0], tan.temperature[0], tan.trace_log_prob[0])[:, 0]
    times = np.linspace(0, 0.2, 11)[1:]
    slope = np.polyfit(times, (terms[:, 1:] / times).T, 1)[-1]
    m, e = jd.analysis.mean_sem(slope)
    exact = 2 * 0.6 * np.sqrt(np.pi) * 0.5**1.5
    assert abs(m - exact) < 4 * e and e < 0.05 * exact, (m, e, exact)


def test_the_score_has_mean_zero():
    """The score of the decisions, the sum over them of d log p / d alpha, has mean zero at every time: a
    decision accepted with probability p contributes p (p'/p) + (1 - p) (-p'/(1 - p)) = 0 on average. Without
    the rejections' term the mean would be the alpha derivative of the expected number of collisions. Free
    cooling, 64 replicas, T(t) grid of 5 points up to t = 1: within 4 standard errors of 0 at each."""
    scene = jd.Scene(particles=100, replicas=64)
    sr = sensitivity.simulate(
        scene, jd.Params(alpha=0.6), wrt=("alpha",), time=1.0, observable=sensitivity.Trace(points=5), progress=False
    )
    score = sr.tangents.trace_log_prob[0][:, 0, 1:]  # (replicas, times after t = 0)
    m, e = jd.analysis.mean_sem(score)
    assert np.all(np.abs(m) < 4 * e), (m, e)


#: The exactly solvable model of the two score tests below: decisions accepted with p(theta) = theta^2 at theta = 0.5,
#: and a continuous part x ~ N(1, 0.1^2) that does not depend on theta.
THETA = 0.5


def _decisions(rng, shape, k):
    """Accepted decisions out of ``k`` with p = theta^2 (shape ``shape``), and their score d log P / d theta."""
    p, dp = THETA**2, 2 * THETA
    m = rng.binomial(k, p, size=shape).astype(float)
    return m, m * dp / p - (k - m) * dp / (1 - p)


def test_window_score_terms_give_the_exact_derivative_of_a_solvable_model():
    """Eq. (1) over windows (``window_score_terms``, what ``steady --sensitivity-method score`` averages) on a model
    whose derivatives are exact: per window, m of 20 decisions accepted with p = theta^2, and the observables
    A1 = theta x + m / 20 and A2 = theta^2 x - (m / 20)^2 with their pathwise tangents x and 2 theta x (decisions
    frozen). dE[A1]/dtheta = 1 + 2 theta = 2 and dE[A2]/dtheta = 2 theta - 2 p p' - (1 - 2 p) p' / 20 = 0.475
    (p' = 2 theta): the mean over 256 replicas within 4 standard errors of each, with the replicas' windows beyond
    their count (1 to 20) filled with garbage. The score parts (1 and -0.525) are above 10 standard errors, so the
    score part dropped or weighted 2x fails (the DSMC check against differences, slow, resolves a dropped score at
    N = 16 but not one weighted 2x: there the score part is about -0.25(9) of dT_st/dalpha = 1.64 with 25,600
    windows, measured)."""
    rng = np.random.default_rng(5)
    r, w, k = 256, 20, 20
    count = 20 - np.arange(r) % 20
    m, score = _decisions(rng, (r, w), k)
    x = 1 + 0.1 * rng.standard_normal((r, w))
    value = np.stack([THETA * x + m / k, THETA**2 * x - (m / k) ** 2], axis=1)  # (R, 2, W)
    tangent = np.stack([x, 2 * THETA * x], axis=1)[:, None]  # (R, 1, 2, W)
    beyond = np.arange(w)[None, :] >= count[:, None]
    value, tangent = np.where(beyond[:, None], 1e6, value), np.where(beyond[:, None, None], -1e6, tangent)
    score = np.where(beyond, 1e6, score)[:, None]  # (R, 1, W)
    means, terms = sensitivity.window_score_terms(value, tangent, score, count)
    p, dp = THETA**2, 2 * THETA
    exact = [1 + dp, 2 * THETA - 2 * p * dp - (1 - 2 * p) * dp / k]
    score_part = [dp, -2 * p * dp - (1 - 2 * p) * dp / k]
    for q in range(2):
        mean, err = jd.analysis.mean_sem(terms[:, 0, q])
        print(f"A{q + 1}: {mean:.4f} +- {err:.4f}, exact {exact[q]:.4f} (score part {score_part[q]:.4f})")
        assert abs(mean - exact[q]) < 4 * err and err < abs(score_part[q]) / 10, (q, mean, err)
    np.testing.assert_allclose(means[:, 0], [value[i, 0, : count[i]].mean() for i in range(r)])


def test_trace_score_terms_give_the_exact_derivative_of_a_solvable_model():
    """Eq. (1) on a trace (``score_terms``, what ``cool --sensitivity`` averages) on a model whose derivatives are
    exact: by grid point g, m_g decisions of 10 g accepted with p = theta^2 and A_g = theta x + m_g / 10 with its
    pathwise tangent x (decisions frozen), so dE[A_g]/dtheta = 1 + 2 theta g: the mean over 256 replicas within 4
    standard errors at each g, with the score part (2 theta g) above 10 standard errors: a dropped or a mis-weighted
    score fails (in DSMC free cooling the score part is 10-30% of dT(t)/dalpha at N = 200, about 3 standard errors of
    a 256-replica run: only the slow differences' tests see it)."""
    rng = np.random.default_rng(6)
    r, g, k = 256, 5, 10
    steps, scores = _decisions(rng, (r, g - 1), k)
    m = np.concatenate([np.zeros((r, 1)), np.cumsum(steps, axis=1)], axis=1)  # (R, G)
    score = np.concatenate([np.zeros((r, 1)), np.cumsum(scores, axis=1)], axis=1)
    x = (1 + 0.1 * rng.standard_normal(r))[:, None]
    value = THETA * x + m / k
    terms = sensitivity.score_terms(value, np.broadcast_to(x, (r, g))[:, None], score[:, None])[:, 0]
    mean, err = jd.analysis.mean_sem(terms)
    exact = 1 + 2 * THETA * np.arange(g)
    print("trace:", mean.round(3), err.round(3), exact)
    assert np.all(np.abs(mean - exact) < 4 * err), (mean, err, exact)
    assert np.all(err[1:] < 2 * THETA * np.arange(1, g) / 10), err


def _fd_steady(n, replicas, time, h, seed, start):
    """Central differences of T_st, zeta0 = 2 omega0 / sqrt(2 T_st) (Eq. 10) and a2 of plain runs at
    alpha = 0.6 +- h (same seed); per replica, for the jackknife."""
    omega0 = float(jd.theory.zeta0(0.6, 2)) / 2
    scene = jd.Scene(particles=n, replicas=replicas, streaming=True, observables=(jd.StationaryAverages(),))
    per = []
    for a in (0.6 - h, 0.6 + h):
        run = jd.simulate(scene, jd.Params(alpha=a, omega0=omega0), time=time, seed=seed, progress=False)
        acc = jd.analysis.observable(run, jd.StationaryAverages).blocks
        first = int(np.ceil(start / time * 100))
        temp = acc.temperature[0, :, first:].sum(-1) / acc.duration[0, :, first:].sum(-1)
        a2 = acc.a2[0, :, first:].sum(-1) / acc.duration[0, :, first:].sum(-1)
        per.append((temp, a2))
    (t0, a0), (t1, a1) = per
    zeta = lambda t: 2 * omega0 / np.sqrt(2 * t)  # noqa: E731
    return {
        "temperature": sensitivity.jackknife(lambda x, y: (y - x) / (2 * h), t0, t1),
        "zeta0": sensitivity.jackknife(lambda x, y: (zeta(y) - zeta(x)) / (2 * h), t0, t1),
        "a2": sensitivity.jackknife(lambda x, y: (y - x) / (2 * h), a0, a1),
    }


@pytest.mark.slow
def test_steady_alpha_derivatives_against_finite_differences():
    """dT_st/dalpha, dzeta0/dalpha, da2/dalpha at alpha = 0.6 (N = 100, omega0 = zeta0_Sonine/2) by the
    windowed estimator (default window 6/omega0, truncation bias about 0.5%, below the errors of 5% on T_st)
    against central differences (h = 0.03) of plain runs; within 4 combined standard errors. The pathwise
    part alone is about 25% off (docs/physics.md, "Gradients through DSMC")."""
    omega0 = float(jd.theory.zeta0(0.6, 2)) / 2
    start = 5 / omega0
    d = sensitivity.steady(
        jd.Scene(particles=100, replicas=128), 0.6, omega0, time=3000.0, transient=start, seed=21, progress=False
    )
    fd = _fd_steady(100, 64, 1200.0, 0.03, seed=22, start=start)
    print("windows", d["windows"])
    for key in ("temperature", "zeta0", "a2"):
        v, e = d[key]["alpha"]["value"], d[key]["alpha"]["err"]
        f, fe = (float(x) for x in fd[key])
        z = (v - f) / np.hypot(e, fe)
        print(f"d{key}/dalpha: estimator {v:.4f} +- {e:.4f}, finite differences {f:.4f} +- {fe:.4f}, z = {z:.2f}")
        assert abs(z) < 4, (key, v, e, f, fe)
    assert d["temperature"]["alpha"]["err"] < 0.06 * abs(fd["temperature"][0])


@pytest.mark.slow
def test_free_cooling_alpha_derivative_against_finite_differences():
    """dT(t)/dalpha at t = 0.5, 2, 10 (alpha = 0.6, N = 200) against central differences (h = 0.02) with
    common random numbers (the same seed) of plain runs, observed on the same interpolated trace; within 4
    combined standard errors."""
    scene = jd.Scene(particles=200, replicas=1024)
    obs = sensitivity.Trace(points=21)
    sr = sensitivity.simulate(
        scene, jd.Params(alpha=0.6), wrt=("alpha",), time=10.0, observable=obs, progress=False, seed=31
    )
    times, value, err = sensitivity.trace_derivative(sr)
    h, runs = 0.02, []
    for a in (0.6 - h, 0.6 + h):
        run = jd.simulate(scene.replace(observables=(obs,)), jd.Params(alpha=a), time=10.0, seed=32, progress=False)
        runs.append(jd.analysis.observable(run, sensitivity.Trace).records.temperature[0])
    fd, fd_err = jd.analysis.mean_sem((runs[1] - runs[0]) / (2 * h))
    for t in (0.5, 2.0, 10.0):
        i = int(np.argmin(np.abs(times - t)))
        z = (value[0, i] - fd[i]) / np.hypot(err[0, i], fd_err[i])
        print(
            f"t = {t}: estimator {value[0, i]:.5f} +- {err[0, i]:.5f}, FD {fd[i]:.5f} +- {fd_err[i]:.5f}, z = {z:.2f}"
        )
        assert abs(z) < 4 and err[0, i] < 0.1 * abs(fd[i]), (t, value[0, i], err[0, i], fd[i], fd_err[i])


@pytest.mark.slow
def test_exponential_law_derivatives_against_finite_differences():
    """Free cooling with alpha(g_n) = alpha_inf + (1 - alpha_inf) exp(-g_n/g_c), alpha_inf = 0.5, g_c = 0.5:
    dT(t)/dalpha_inf and dT(t)/dg_c at t = 1 and 4 (N = 200) against central differences with common random
    numbers, within 4 combined standard errors."""
    scene = jd.Scene(particles=200, replicas=512, restitution=restitution.Exponential())
    obs = sensitivity.Trace(points=5)
    params = {"alpha": 0.5, "g_c": 0.5}
    sr = sensitivity.simulate(
        scene, jd.Params(**params), wrt=("alpha", "g_c"), time=4.0, observable=obs, progress=False, seed=41
    )
    times, value, err = sensitivity.trace_derivative(sr)
    for j, (name, h) in enumerate((("alpha", 0.02), ("g_c", 0.02))):
        runs = []
        for s in (-1, 1):
            p = jd.Params(**(params | {name: params[name] + s * h}))
            run = jd.simulate(scene.replace(observables=(obs,)), p, time=4.0, seed=42, progress=False)
            runs.append(jd.analysis.observable(run, sensitivity.Trace).records.temperature[0])
        fd, fd_err = jd.analysis.mean_sem((runs[1] - runs[0]) / (2 * h))
        for i in (1, 4):
            z = (value[j, i] - fd[i]) / np.hypot(err[j, i], fd_err[i])
            print(
                f"dT({times[i]})/d{name}: {value[j, i]:.5f} +- {err[j, i]:.5f}, "
                f"FD {fd[i]:.5f} +- {fd_err[i]:.5f}, z = {z:.2f}"
            )
            assert abs(z) < 4 and err[j, i] < 0.15 * abs(fd[i]), (name, times[i], value[j, i], err[j, i], fd[i])


@pytest.mark.parametrize("dim,law", [(2, "constant"), (2, "exponential"), (3, "constant")])
def test_certain_accepts_and_zero_relative_velocity_give_finite_derivatives(dim, law):
    """A pair with |g| = g_max (accepted with probability 1 - 8 eps) and a pair with g = 0 (rejected with
    certainty): the per-pair physics and the log-probability of the decisions have finite values, tangents
    and gradients (the derivative of |g| at g = 0 is taken as 0)."""
    scene = jd.Scene(dim=dim, particles=4, pairs=2, score=True, dtype="float64", restitution=restitution.law(law))
    e = np.eye(dim)[0]
    u = jnp.asarray(np.stack([e, -e, 0.3 * np.ones(dim), 0.3 * np.ones(dim)]))
    cand = jnp.asarray([[0, 2], [1, 3]], jnp.uint32)
    uniforms = jnp.full((dim, 2), 0.999)
    chosen = jnp.asarray([True, True])

    def f(u, alpha):
        _, new, accepted, _, rows = dynamics._pair_physics(scene, u, cand, uniforms, chosen, 1.0, alpha, 0.5)
        return new, rows, accepted

    (new, rows, accepted), (dnew, drows, _) = jax.jvp(f, (u, 0.6), (jnp.ones_like(u), 1.0))
    assert list(np.asarray(accepted)) == [True, False]
    assert rows[4, 0] < 0 and rows[4, 1] == 0  # log p: just below 0 for the certain accept, 0 for the reject
    for x in (new, rows, dnew, drows):
        assert np.all(np.isfinite(np.asarray(x)))
    grads = jax.grad(lambda u, a: jnp.sum(f(u, a)[1][4]) + jnp.sum(f(u, a)[0]), argnums=(0, 1))(u, 0.6)
    assert all(np.all(np.isfinite(np.asarray(g))) for g in grads)


@pytest.mark.slow
def test_cool_zeta0_and_a2_derivatives_against_finite_differences():
    """sensitivity.cool (what `jaxdsmc cool --sensitivity` reports): dzeta0/dalpha of the Haff fit over
    2.5 <= t <= 10 and da2/dalpha of the time average of a2 over the same interval, alpha = 0.6, N = 200,
    against central differences (h = 0.02, common random numbers) of the same observables of plain runs;
    within 4 combined standard errors."""
    scene, transient, h = jd.Scene(particles=200, replicas=512), 2.5, 0.02
    d = sensitivity.cool(scene, 0.6, time=10.0, transient=transient, seed=51, trace_points=41, progress=False)
    obs = sensitivity.Trace(points=41)
    per = []
    for a in (0.6 - h, 0.6 + h):
        run = jd.simulate(scene.replace(observables=(obs,)), jd.Params(alpha=a), time=10.0, seed=52, progress=False)
        rec = jd.analysis.observable(run, sensitivity.Trace).records
        per.append((rec.temperature[0], rec.blocks[0][:, 1, 25:].sum(-1) / 7.5))
    times = np.linspace(0, 10, 41)
    sel = times >= transient

    def zeta0(trace):  # sqrt(2) x the slope of T^(-1/2), as jaxdsmc.analysis.haff_fit
        return np.sqrt(2) * np.polyfit(times[sel], trace[sel] ** -0.5, 1)[0]

    fd = {
        "zeta0": sensitivity.jackknife(lambda x, y: (zeta0(y) - zeta0(x)) / (2 * h), per[0][0], per[1][0]),
        "a2": sensitivity.jackknife(lambda x, y: (y - x) / (2 * h), per[0][1], per[1][1]),
    }
    for key in ("zeta0", "a2"):
        v, e = d[key]["alpha"]["value"], d[key]["alpha"]["err"]
        f, fe = (float(x) for x in fd[key])
        z = (v - f) / np.hypot(e, fe)
        print(f"cool d{key}/dalpha: estimator {v:.4f} +- {e:.4f}, finite differences {f:.4f} +- {fe:.4f}, z = {z:.2f}")
        assert abs(z) < 4, (key, v, e, f, fe)


def test_trace_at_given_fractions_records_the_uniform_grids_values():
    """A Trace at the fractions (0, 0.15, 0.5, 1) of the window records, bit for bit, the values that the
    uniform 21-point grid records at those times (same seed), on the grid those fractions name; bad
    fractions are one clear error."""
    scene = jd.Scene(particles=200, replicas=4)
    fractions = (0.0, 0.15, 0.5, 1.0)
    records = []
    for obs in (sensitivity.Trace(points=21), sensitivity.Trace(fractions=fractions)):
        run = jd.simulate(scene.replace(observables=(obs,)), jd.Params(alpha=0.7), time=2.0, seed=3, progress=False)
        records.append((obs.grid(), jd.analysis.observable(run, sensitivity.Trace).records.temperature[0]))
    (t_u, rec_u), (t_f, rec_f) = records
    pick = [0, 3, 10, 20]
    np.testing.assert_array_equal(t_f, t_u[pick])
    np.testing.assert_array_equal(rec_f, rec_u[:, pick])
    np.testing.assert_allclose(rec_f[:, 0], 0.5, rtol=1e-7)  # T(0) = 1/2 of the start (float32 velocities)
    assert sensitivity.Trace(fractions=fractions).points == 4
    for bad in ((0.0,), (0.0, 0.5, 0.5), (0.0, 1.5), (-0.1, 0.5)):
        with pytest.raises(ValueError, match="fractions must increase strictly within"):
            sensitivity.Trace(fractions=bad)


@pytest.mark.parametrize(
    "settings,name",
    [
        ({"window": 0}, "window"),
        ({"window": -1}, "window"),
        ({"window": np.nan}, "window"),
        ({"window": 0.5}, "window"),  # shorter than its slice (1)
        ({"slice": 0}, "slice"),
        ({"capacity": 0}, "capacity"),
        ({"capacity": 2.5}, "capacity"),
    ],
)
def test_windows_settings_are_checked(settings, name):
    """``Windows``: slice > 0, window >= slice, capacity an integer >= 1 (were accepted: a window of 0 or a
    capacity of 0 gave derivatives of 0 +- 0 or none)."""
    with pytest.raises(BadInput, match=name):
        sensitivity.Windows(**settings)


SMALL_STEADY = {"time": 5.0, "transient": 1.0, "progress": False}


@pytest.mark.parametrize("window", [-1.0, 0.0, np.nan, 1e-9])
def test_steady_window_is_checked_before_the_run(window):
    """sensitivity.steady(..., window=W): W = -1 returned derivatives of 0 +- 0, 0 and NaN ended in an
    OverflowError or a ValueError from NumPy, 1e-9 asked for 100 GB of records (issue 35); now one BadInput."""
    with pytest.raises(BadInput, match="window"):
        sensitivity.steady(jd.Scene(particles=100, replicas=2), 0.6, 0.4, window=window, **SMALL_STEADY)


def test_steady_windows_beyond_the_records_are_refused():
    """A legal window that would make more than MAX_WINDOWS windows in the run (a window far shorter than the
    run): refused before the run, naming the window."""
    with pytest.raises(BadInput, match="window: .* more than"):
        sensitivity.steady(jd.Scene(particles=100, replicas=2), 0.6, 0.4, window=1.0, time=1e9, transient=1.0)


def test_wrt_names_parameters():
    """``wrt="alpha"`` is the one parameter (was read as five letters: "wrt must be one of ..., got 'a'"); an
    empty or repeated ``wrt`` is refused (was: a run with no tangents, or twice the same)."""
    scene = jd.Scene(particles=20, replicas=2)
    for wrt in ((), ("alpha", "alpha")):
        with pytest.raises(BadInput, match="wrt must name at least one Params field, each once"):
            sensitivity.simulate(scene, jd.Params(alpha=0.6), wrt=wrt, time=0.5, progress=False)
    srun = sensitivity.simulate(scene, jd.Params(alpha=0.6), wrt="alpha", time=0.5, progress=False)
    assert srun.wrt == ("alpha",)


def test_one_replica_is_refused_by_every_estimator():
    """As ``--sensitivity`` on the command line: one replica has no baseline and no error bar (was: null
    derivatives without a word)."""
    from jaxdsmc import differences

    one = jd.Scene(particles=100, replicas=1)
    for call in (
        lambda: sensitivity.steady(one, 0.6, 0.4, **SMALL_STEADY),
        lambda: differences.steady(one, 0.6, 0.4, **SMALL_STEADY),
        lambda: sensitivity.cool(one, 0.6, **SMALL_STEADY),
    ):
        with pytest.raises(BadInput, match="replicas: a sensitivity needs at least 2 replicas"):
            call()
