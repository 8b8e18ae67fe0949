"""Calibration of a restitution law to a measured free-cooling curve T(t).

The model curve is the mean T(t) of free cooling from a Maxwellian at the measured T(0) (the data's first
point, taken as exact). The engine starts at T = 1/2 (v0 = sqrt(2T/m) = 1); with s = sqrt(2 T(0)) the
data's curve is T(t) = 2 T(0) T_sim(s t) with g_c,sim = g_c / s (hard particles have no other scale; units
l = 1, m = 1).

Fit: gradient descent (``optax.sgd``, preconditioned by the Gauss-Newton matrix (J^T W J)^-1) on
chi2 = sum_i (T_i - T_sim(t_i))^2 / (T_err,i^2 + sem_sim,i^2) over the points t_i > 0,
with dT_sim/dtheta from ``jaxdsmc.sensitivity`` (pathwise tangent + score: unbiased for the derivative of
the mean curve) and the same seed at every iteration (common random numbers). The parameters
move in unconstrained coordinates: alpha = sigmoid(u) in (0, 1), g_c = exp(v) > 0.

Errors: a final run with another seed at the fitted parameters gives the residuals and chi2; with the
descent's last run (independent of it) it gives two estimates of the Jacobian J = dT_sim/dtheta, averaged,
and of the covariance Sigma_sim of the mean curve (from the scatter of the replicas, correlated in time),
pooled. With W = diag(1 / (T_err^2 + sem_sim^2)) and A = J^T W J the covariance of the fitted parameters
is the sandwich A^-1 J^T W (Sigma_data + Sigma_sim) W J A^-1 (Gauss-Newton, linearised about the fit): it
combines the data's errors and the noise of the simulated curve that the fit matched. Sigma_data has
T_err on its diagonal and, by default, the correlation across times of the simulated curve's fluctuations
(the T(t) of one finite system is correlated over a few collision times; neglecting that made the error
bars 1.49 +- 0.13 times too small on 64 synthetic data sets). Without a T_err column the data's errors are taken as
one unknown relative error eps T_i, estimated from the final residuals (so chi2/dof is then about 1 by
construction and is reported with ``errors_estimated``).
"""

from __future__ import annotations

import csv
import math
import os
import time as _time
from dataclasses import dataclass

import numpy as np

from jaxdsmc import _validate, restitution, sensitivity
from jaxdsmc._validate import BadInput
from jaxdsmc.scene import Params, Scene

#: Names of the fitted parameters per law (JSON keys) and the ``Params`` field each one is.
NAMES = {"constant": ("alpha",), "exponential": ("alpha_inf", "g_c")}
#: Start of the descent, in the data's units (g_c in units of sqrt(T(0)/m)).
START = {"alpha": 0.8, "g_c": 1.0}
#: Largest step of a descent iteration in the unconstrained coordinates (a factor e^0.5 in g_c).
MAX_STEP = 0.5


@dataclass(frozen=True)
class CoolingData:
    """A measured free-cooling curve: times t (from 0, increasing), T(t) > 0, optional errors T_err > 0."""

    t: np.ndarray
    T: np.ndarray
    T_err: np.ndarray | None = None

    def __post_init__(self):
        t, T = np.asarray(self.t, np.float64), np.asarray(self.T, np.float64)
        if t.ndim != 1 or t.shape != T.shape:
            raise BadInput("data: t and T must be 1-D arrays of one length")
        if t.size < 3:
            raise BadInput(f"data: at least 3 points are needed, got {t.size}")
        if not np.all(np.isfinite(t)) or t[0] != 0 or np.any(np.diff(t) <= 0):
            raise BadInput("data: t must be finite, start at 0 and increase strictly")
        bad = np.flatnonzero(~(np.isfinite(T) & (T > 0)))
        if bad.size:
            raise BadInput(f"data: T must be finite and > 0, got {T[bad[0]]!r} at t = {t[bad[0]]:g}")
        err = None
        if self.T_err is not None:
            err = np.asarray(self.T_err, np.float64)
            if err.shape != t.shape:
                raise BadInput("data: T_err must have the length of T")
            bad = np.flatnonzero(~(np.isfinite(err) & (err > 0)))
            if bad.size:
                raise BadInput(f"data: T_err must be finite and > 0, got {err[bad[0]]!r} at t = {t[bad[0]]:g}")
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "T", T)
        object.__setattr__(self, "T_err", err)


def read_csv(path: str | os.PathLike) -> CoolingData:
    """Read a cooling curve from a CSV file with the header ``t,T`` or ``t,T,T_err``; ValueError on a bad file."""
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise BadInput(f"data: no such file {path!r}")
    with open(path, newline="") as fh:
        rows = [r for r in csv.reader(fh) if r and any(c.strip() for c in r)]
    if not rows:
        raise BadInput(f"data: {path!r} is empty (expected the header t,T or t,T,T_err)")
    header = [c.strip() for c in rows[0]]
    if header not in (["t", "T"], ["t", "T", "T_err"]):
        raise BadInput(f"data: the header must be t,T or t,T,T_err, got {','.join(header)!r}")
    values = []
    for line, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise BadInput(f"data: line {line} has {len(row)} fields, expected {len(header)}")
        try:
            values.append([float(c) for c in row])
        except ValueError:
            raise BadInput(f"data: line {line} is not numbers: {','.join(row)!r}") from None
    if len(values) < 3:
        raise BadInput(f"data: at least 3 points are needed, got {len(values)}")
    v = np.array(values)
    return CoolingData(v[:, 0], v[:, 1], v[:, 2] if v.shape[1] == 3 else None)


@dataclass(frozen=True)
class _Model:
    """The simulated curve at the data's times, its Jacobian and its noise, in the data's units."""

    scene: Scene
    data: CoolingData
    trace_points: int

    @property
    def scale(self) -> float:
        return math.sqrt(2 * self.data.T[0])

    def __call__(self, theta: dict, seed: int):
        """Mean curve (n,), per-replica curves (R, n) and J = dT/dtheta (n, P) at t_i > 0."""
        s, law = self.scale, self.scene.restitution
        params = Params(alpha=theta["alpha"], g_c=theta.get("g_c", 1.0) / s)
        srun = sensitivity.simulate(
            self.scene,
            params,
            wrt=law.parameters,
            time=s * float(self.data.t[-1]),
            seed=seed,
            observable=sensitivity.Trace(points=self.trace_points),
            progress=False,
        )
        grid, dvalue, _ = sensitivity.trace_derivative(srun)
        t = s * self.data.t[1:]
        factor = 2 * self.data.T[0]
        per_replica = factor * np.stack([np.interp(t, grid, r) for r in srun.records["temperature"][0]])
        # d/dg_c = (1/s) d/dg_c,sim
        chain = np.array([1.0 if p == "alpha" else 1.0 / s for p in law.parameters])
        jac = factor * np.stack([np.interp(t, grid, d) for d in dvalue], axis=-1) * chain
        return per_replica.mean(0), per_replica, jac


def _to_theta(z: np.ndarray, names) -> dict:
    return {n: (1 / (1 + math.exp(-x)) if n == "alpha" else math.exp(x)) for n, x in zip(names, z, strict=True)}


def _dtheta_dz(theta: dict, names) -> np.ndarray:
    return np.array([theta[n] * (1 - theta[n]) if n == "alpha" else theta[n] for n in names])


#: How the data's errors are correlated across the times: like the simulated curve's fluctuations, or not.
DATA_CORRELATIONS = ("simulated", "none")


def _pooled(runs) -> tuple[np.ndarray, np.ndarray, int]:
    """J averaged over independent runs, the per-replica covariance of the curve pooled over them, and its
    number of replicas per run (the runs' deviations from their own means: sum (R - 1) degrees of freedom)."""
    jac = np.mean([j for _, _, j in runs], axis=0)
    dev = [p - p.mean(0) for _, p, _ in runs]
    cov = sum(d.T @ d for d in dev) / sum(d.shape[0] - 1 for d in dev)
    return jac, cov, runs[0][1].shape[0]


def calibrate(
    data: CoolingData,
    *,
    law: str = "constant",
    dim: int = 2,
    particles: int = 2000,
    replicas: int = 16,
    seed: int = 0,
    iterations: int = 15,
    data_correlation: str = "simulated",
    learning_rate: float = 0.8,
    trace_points: int = 101,
) -> dict:
    """Fit the restitution law ``law`` to ``data``; JSON-ready: "law", "parameters" {name: {"value",
    "err"}}, "chi2", "dof", the fitted curve ("times", "temperature", "temperature_err" from the
    simulation), the descent's "history" of chi2 and its "last_step" per parameter, "wall_time_s".

    The descent uses ``seed`` at every one of ``iterations`` steps; the final run for the errors uses
    ``seed + 1``. ``data_correlation``: "simulated" (default) takes the data's errors T_err as correlated
    across the times as the simulated curve's fluctuations are (data from a finite system: its T(t)
    fluctuates coherently over a few collision times); "none" takes them as independent per point.
    The model's N matters: fitted to N = 2000 data (8 replicas, 4 data sets, alpha = 0.7), N = 500 gave
    alpha high by 0.4 to 1.8 standard errors in each, N = 2000 (the default) by -0.4 to +0.3 (finite-N cooling).
    """
    import optax

    rlaw = restitution.law(law)
    names = rlaw.parameters
    dim = _validate.integer("dim", dim, 2, 3)
    particles = _validate.integer("particles", particles, 2)
    # the sensitivity's baseline is the mean of the other replicas, and the errors need their scatter
    replicas = _validate.integer("replicas", replicas, 2)
    iterations = _validate.integer("iterations", iterations, 1)
    _validate.choice("data_correlation", data_correlation, DATA_CORRELATIONS)
    _validate.real("learning_rate", learning_rate, 0.0, lo_open=True)
    seed = _validate.integer("seed", seed, 0, 2**63 - 2)
    if data.t.size - 1 <= len(names):
        raise BadInput(f"data: {len(names)} parameters need more than {len(names) + 1} points")
    scene = Scene(dim=dim, particles=particles, replicas=replicas, dtype="float64", restitution=rlaw)
    model = _Model(scene, data, trace_points)
    y = data.T[1:]
    var_data = None if data.T_err is None else data.T_err[1:] ** 2
    start = _time.perf_counter()

    def weights(per_replica):
        var_sim = per_replica.var(0, ddof=1) / per_replica.shape[0]
        # without T_err, relative least squares during the descent
        return 1 / (var_data + var_sim) if var_data is not None else 1 / y**2

    z = np.array([math.log(START[n] / (1 - START[n])) if n == "alpha" else math.log(START[n]) for n in names])
    if "g_c" in names:  # START["g_c"] is in units of sqrt(T(0)/m)
        z[names.index("g_c")] += math.log(model.scale)
    # Adam on raw chi2 gradients stalls where the step size, not the gradient, sets the motion; the
    # Gauss-Newton preconditioner (J^T W J)^-1 (in z) makes the step the linearised minimiser instead
    opt = optax.sgd(optax.cosine_decay_schedule(learning_rate, iterations, alpha=0.2))
    state = opt.init(z)
    history = []
    for _ in range(iterations):
        theta = _to_theta(z, names)
        last = model(theta, seed)
        mean, per_replica, jac = last
        w = weights(per_replica)
        r = mean - y
        history.append(float(np.sum(w * r * r)))
        jz = jac * _dtheta_dz(theta, names)
        grad = 2 * (w * r) @ jz
        step = np.linalg.solve(2 * jz.T @ (w[:, None] * jz), grad)
        # trust region: at most MAX_STEP in z per iteration (a noisy, ill-conditioned J^T W J can overshoot)
        step *= min(1.0, MAX_STEP / np.max(np.abs(step)))
        updates, state = opt.update(step, state, z)
        z = np.asarray(optax.apply_updates(z, updates))
    moved = _to_theta(z, names)
    last_step = {n: abs(moved[n] - theta[n]) for n in names}
    theta = moved

    # the final, independent run: residuals and chi2; with the descent's last run (a step of last_step
    # away) two independent estimates of J and of the curve's covariance, pooled: the score term makes a
    # single J noisy (15% rms at the defaults, 10% for the average of two; measured on 64 data sets)
    final = model(theta, seed + 1)
    mean = final[0]
    jac, cov_replica, r_count = _pooled([last, final])
    cov_sim = cov_replica / r_count
    var_sim = np.diag(cov_sim)
    dof = y.size - len(names)
    r = y - mean
    estimated = var_data is None
    if estimated:  # one relative error eps for every point, from the residuals beyond the simulation noise
        eps2 = max(0.0, float(np.sum((r**2 - var_sim) / y**2)) / dof)
        var_d = eps2 * y**2
    else:
        var_d = var_data
    if data_correlation == "simulated":  # successive T(t) of one system are correlated (0.7 at dt = 0.5, measured)
        corr = cov_sim / np.sqrt(np.outer(var_sim, var_sim))
        cov_data = corr * np.sqrt(np.outer(var_d, var_d))
    else:
        cov_data = np.diag(var_d)
    w = 1 / (var_d + var_sim)
    a_inv = np.linalg.inv(jac.T @ (w[:, None] * jac))
    wj = w[:, None] * jac
    cov = a_inv @ (wj.T @ (cov_data + cov_sim) @ wj) @ a_inv
    err = np.sqrt(np.diag(cov))
    keys = NAMES[law]
    return {
        "law": law,
        "parameters": {k: {"value": theta[n], "err": float(e)} for k, n, e in zip(keys, names, err, strict=True)},
        "covariance": cov.tolist(),
        "chi2": float(np.sum(w * r * r)),
        "dof": int(dof),
        "errors_estimated": bool(estimated),
        "times": data.t.tolist(),
        "temperature": [float(data.T[0]), *mean.tolist()],
        "temperature_err": [0.0, *np.sqrt(var_sim).tolist()],
        "history": history,
        "last_step": {k: last_step[n] for k, n in zip(keys, names, strict=True)},
        "settings": {
            "dim": dim,
            "particles": particles,
            "replicas": replicas,
            "seed": seed,
            "iterations": iterations,
            "data_correlation": data_correlation,
        },
        "wall_time_s": _time.perf_counter() - start,
    }


def synthetic(
    law: str,
    alpha: float,
    *,
    g_c: float = 1.0,
    time: float = 10.0,
    points: int = 21,
    dim: int = 2,
    particles: int = 2000,
    replicas: int = 8,
    seed: int = 0,
) -> CoolingData:
    """A cooling curve measured by a plain DSMC run (``jaxdsmc.runner``) from T(0) = 1/2: the replica mean
    of T on ``points`` equally spaced times in [0, ``time``] with its standard error as T_err."""
    from jaxdsmc import analysis, runner
    from jaxdsmc.observables import TemperatureTrace

    scene = Scene(dim=dim, particles=particles, replicas=replicas, restitution=restitution.law(law))
    scene = scene.replace(observables=(TemperatureTrace(points),))
    run = runner.simulate(scene, Params(alpha=alpha, g_c=g_c), time=time, seed=seed, progress=False)
    times, temps = analysis.temperature_trace(run)
    mean, err = analysis.mean_sem(temps[0], axis=0)
    return CoolingData(times, mean, np.where(np.arange(points) == 0, 1e-12, err))


def coverage(
    law: str = "constant",
    truth: dict | None = None,
    *,
    sets: int = 32,
    data_particles: int = 4000,
    data_replicas: int = 4,
    data_seed: int = 100,
    time: float = 10.0,
    points: int = 21,
    **fit,
) -> dict:
    """Do the error bars mean what they say? ``sets`` synthetic curves (``synthetic`` with seeds
    ``data_seed``, ``data_seed`` + 1, ...) fitted by ``calibrate`` (descent seeds 0, 2, 4, ...; ``fit``: its
    other options). Per parameter: the values and errors, z = (value - true) / err, the coverage figure
    "scatter_over_error" = std(values) / mean(err) with its standard error ratio / sqrt(2 (sets - 1))
    (Gaussian values; 1 if the errors are right), "rms_z", the fractions with |z| < 1 and < 2 (0.683 and
    0.954 for Gaussian z), and the "bias" mean(values) - true with its standard error.

    ``truth``: {name: value} in the names of ``NAMES[law]``; default alpha = 0.7, or alpha_inf = 0.6 and
    g_c = 0.8 (in units of sqrt(T(0)/m) with T(0) = 1/2: the engine's units).
    """
    default = {"constant": {"alpha": 0.7}, "exponential": {"alpha_inf": 0.6, "g_c": 0.8}}
    truth = default[restitution.law(law).name] if truth is None else truth
    sets = _validate.integer("sets", sets, 2)
    alpha = truth.get("alpha", truth.get("alpha_inf"))
    start = _time.perf_counter()
    fits = []
    for k in range(sets):
        data = synthetic(
            law, alpha, g_c=truth.get("g_c", 1.0), time=time, points=points,
            particles=data_particles, replicas=data_replicas, seed=data_seed + k,
        )  # fmt: skip
        fits.append(calibrate(data, law=law, seed=2 * k, **fit)["parameters"])
    out = {}
    for name, true in truth.items():
        value = np.array([f[name]["value"] for f in fits])
        err = np.array([f[name]["err"] for f in fits])
        z = (value - true) / err
        ratio = float(np.std(value, ddof=1) / np.mean(err))
        out[name] = {
            "true": true,
            "values": value.tolist(),
            "errors": err.tolist(),
            "z": z.tolist(),
            "scatter_over_error": {"value": ratio, "err": ratio / math.sqrt(2 * (sets - 1))},
            "rms_z": float(np.sqrt(np.mean(z**2))),
            "within_1": float(np.mean(np.abs(z) < 1)),
            "within_2": float(np.mean(np.abs(z) < 2)),
            "bias": {"value": float(np.mean(value) - true), "err": float(np.std(value, ddof=1) / math.sqrt(sets))},
        }
    return {"law": law, "sets": sets, "parameters": out, "wall_time_s": _time.perf_counter() - start}


def plot(data: CoolingData, result: dict, path: str | os.PathLike) -> None:
    """Data with error bars, the fitted curve and the residuals (in units of the combined error)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from jaxdsmc import _io

    fit, fit_err = np.array(result["temperature"]), np.array(result["temperature_err"])
    err = np.zeros_like(data.T) if data.T_err is None else data.T_err
    fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(6, 5), height_ratios=(3, 1))
    top.errorbar(data.t, data.T, yerr=err, fmt="o", ms=3, label="data")
    label = ", ".join(f"{k} = {v['value']:.4g} ± {v['err']:.2g}" for k, v in result["parameters"].items())
    top.plot(data.t, fit, "-", label=f"fit ({result['law']}): {label}")
    top.fill_between(data.t, fit - fit_err, fit + fit_err, alpha=0.3)
    top.set_yscale("log")
    top.set_ylabel("T(t)")
    top.legend(fontsize=8)
    combined = np.sqrt(err**2 + fit_err**2)
    resid = np.where(combined > 0, (data.T - fit) / np.where(combined > 0, combined, 1), 0.0)
    bottom.axhline(0, color="k", lw=0.5)
    bottom.plot(data.t[1:], resid[1:], "o", ms=3)
    bottom.set_xlabel("t")
    bottom.set_ylabel("residual / error")
    bottom.set_title(f"chi2 / dof = {result['chi2']:.1f} / {result['dof']}", fontsize=8)
    fig.tight_layout()
    _io.write_with(path, lambda tmp: fig.savefig(tmp, format="png", dpi=100))
    plt.close(fig)
