"""The hydrodynamic modes of the box: Fourier amplitudes at the smallest wave vectors and their time
correlation functions, accumulated in the scan (``Modes``), and their analysis (``correlations``,
``decay_rate``; docs/box.md "Modes").

Along each axis a the smallest wave vector is k_a = 2 pi / L_a e_a, and for it the observable samples, at the
end of every sweep, the amplitudes A_m(k_a, t) = sum_i f_m(i) exp(-i k_a . r_i) of the fields
f = (1, v_x, ..., v_d, |v|^2 / 2): density, momentum (longitudinal along a, transverse across), energy.
The correlations C_mn(k_a, l) = < A_m(t + l Delta) A_n(t)^* > are accumulated for the lags l Delta, l = 0 ..
lags - 1, Delta the sweep's duration, over the sample pairs whose times both lie in the averaging window.
C_mm(k, 0) / N is the static structure factor of field m (S(k) for the density).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import jax
import jax.numpy as jnp
import numpy as np

from jaxdsmc import _validate, dynamics
from jaxdsmc._validate import BadInput
from jaxdsmc.state import ObservationWindow, pytree

F64 = jnp.float64
#: The autocorrelations ``mode_curves`` gives along an axis.
FIELDS = ("density", "longitudinal", "transverse", "energy", "heat")


@pytree
class ModesCarry:
    """The carry of ``Modes``: the window, the last ``lags`` samples (real and imaginary parts, (lags, d,
    d + 2), and their times), the samples taken, and the correlation sums (lags, d, d + 2, d + 2) with the
    number of sample pairs per lag."""

    start: jax.Array
    end: jax.Array
    ring_re: jax.Array
    ring_im: jax.Array
    ring_t: jax.Array
    samples: jax.Array
    corr_re: jax.Array
    corr_im: jax.Array
    pairs: jax.Array


def amplitudes(scene, positions: jax.Array, velocities: jax.Array, harmonic: int = 1) -> tuple[jax.Array, jax.Array]:
    """Re and Im of A_m(k_a) = sum_i f_m(i) exp(-i k_a r_ia), (d, d + 2) float64, for the fields
    f = (1, v_1 .. v_d, |v|^2 / 2) and the wave vector k_a = 2 pi ``harmonic`` / L_a along each axis a (the
    smallest by default)."""
    d = scene.dim
    sides = jnp.asarray(scene.box.sides, positions.dtype)
    phase = (2 * math.pi * harmonic) * positions / sides  # (N, d)
    fields = jnp.concatenate(
        [jnp.ones_like(velocities[:, :1]), velocities, dynamics.squared_norm(velocities)[:, None] / 2], axis=1
    )  # (N, d + 2)
    cos, sin = jnp.cos(phase), jnp.sin(phase)
    re = dynamics.particle_sum(cos[:, :, None] * fields[:, None, :])
    im = -dynamics.particle_sum(sin[:, :, None] * fields[:, None, :])
    return re.reshape(d, d + 2), im.reshape(d, d + 2)


@dataclass(frozen=True)
class Modes:
    """Time correlations of the density, momentum and energy modes at the smallest wave vectors of the box
    (a box scene only), sampled once per sweep (``Box.sample_steps`` steps), for ``lags`` lags."""

    lags: int = 100

    def __post_init__(self):
        _validate.integer("Modes.lags", self.lags, 1, 10**5)

    def init(self, scene, state, settings: ObservationWindow) -> ModesCarry:
        if scene.box is None:
            raise BadInput("Modes: the modes are of a box scene (Scene(box=...))")
        d, m, n_l = scene.dim, scene.dim + 2, self.lags
        zeros = jnp.zeros((n_l, d, m), F64)
        return ModesCarry(
            start=settings.start,
            end=settings.end,
            ring_re=zeros,
            ring_im=zeros,
            ring_t=jnp.full((n_l,), -jnp.inf, F64),
            samples=jnp.zeros((), jnp.int64),
            corr_re=jnp.zeros((n_l, d, m, m), F64),
            corr_im=jnp.zeros((n_l, d, m, m), F64),
            pairs=jnp.zeros((n_l,), F64),
        )

    def on_step(self, scene, carry, before, after, info, params, pairs):
        return carry

    def on_fold(self, scene, carry, state, params):
        return carry

    def on_sweep(self, scene, carry: ModesCarry, state, params) -> ModesCarry:
        re, im = amplitudes(scene, state.positions, state.velocities)
        slot = (carry.samples % self.lags).astype(jnp.int32)
        ring_re, ring_im = carry.ring_re.at[slot].set(re), carry.ring_im.at[slot].set(im)
        ring_t = carry.ring_t.at[slot].set(state.time)
        lagged = (slot - jnp.arange(self.lags, dtype=jnp.int32)) % self.lags
        lr, li, lt = ring_re[lagged], ring_im[lagged], ring_t[lagged]
        inside = (state.time >= carry.start) & (state.time < carry.end)
        valid = (inside & (lt >= carry.start)).astype(F64)
        w = valid[:, None, None, None]
        # A_m(t) conj(A_n(t - l)): (re_m + i im_m)(lr_n - i li_n)
        zr, zi = re[None, :, :, None], im[None, :, :, None]
        pr, pi = lr[:, :, None, :], li[:, :, None, :]
        return replace(
            carry,
            ring_re=ring_re,
            ring_im=ring_im,
            ring_t=ring_t,
            samples=carry.samples + 1,
            corr_re=carry.corr_re + w * (zr * pr + zi * pi),
            corr_im=carry.corr_im + w * (zi * pr - zr * pi),
            pairs=carry.pairs + valid,
        )


@dataclass(frozen=True)
class ModeCorrelations:
    """The modes' correlations of a run, per walker: ``values`` (walkers, lags, d, d + 2, d + 2) complex, the
    mean of A_m(t + lag) A_n(t)^* over the sample pairs, ``lag_times`` (lags,), and the sample ``pairs`` per
    lag and walker. Field order: density, v_1 .. v_d, energy."""

    values: np.ndarray
    lag_times: np.ndarray
    pairs: np.ndarray

    def field(self, axis: int, name: str) -> int:
        """The index of a field along ``axis``: "density", "longitudinal", "transverse" (the first axis other
        than ``axis``), "energy", or the momentum component "v0", "v1", ..."""
        d = self.values.shape[2]
        named = {"density": 0, "longitudinal": 1 + axis, "transverse": 1 + (axis + 1) % d, "energy": d + 1}
        if name in named:
            return named[name]
        if name.startswith("v") and name[1:].isdigit() and int(name[1:]) < d:
            return 1 + int(name[1:])
        raise BadInput(f"field must be density, longitudinal, transverse, energy or v0 .. v{d - 1}, got {name!r}")


def correlations(run) -> ModeCorrelations:
    """The ``Modes`` correlations of a box run (``jaxdsmc.simulate``)."""
    modes = [i for i, obs in enumerate(run.scene.observables) if isinstance(obs, Modes)]
    if not modes:
        raise BadInput("run: the scene has no Modes observable (Scene(box=..., observables=(Modes(),)))")
    carry = run.states.observables[modes[0]]
    pairs = np.asarray(carry.pairs)
    with np.errstate(invalid="ignore", divide="ignore"):
        values = (np.asarray(carry.corr_re) + 1j * np.asarray(carry.corr_im)) / pairs[:, :, None, None, None]
    box = run.scene.box
    spacing = box.sample_steps * box.dt
    return ModeCorrelations(values=values, lag_times=spacing * np.arange(values.shape[1]), pairs=pairs)


@dataclass(frozen=True)
class DecayRate:
    """An exponential decay rate fitted to a normalised autocorrelation: ``rate`` with its jackknife ``error``
    over the walkers, the fitted lag range [``t_min``, ``t_max``] and the walkers used."""

    rate: float
    error: float
    t_min: float
    t_max: float
    walkers: int


def _log_slope(t: np.ndarray, c: np.ndarray) -> float:
    """-d ln c / dt by least squares over the points given (c > 0)."""
    keep = c > 0
    if np.count_nonzero(keep) < 2:
        return math.nan
    return -float(np.polyfit(t[keep], np.log(c[keep]), 1)[0])


def decay_rate(curves: np.ndarray, lag_times: np.ndarray, t_min: float, floor: float = 0.3) -> DecayRate:
    """The rate gamma of c(t) ~ A exp(-gamma t), by a least-squares line through ln c over the lags from
    ``t_min`` (past the kinetic initial decay) to the last lag where the walkers' mean c(t) / c(0) is at
    least ``floor``; the error by the jackknife over the walkers (rows of ``curves``)."""
    curves = np.real(np.asarray(curves, complex))
    walkers = curves.shape[0]
    if walkers < 2:
        raise BadInput(f"curves: the jackknife needs at least 2 walkers, got {walkers}")
    mean = curves.mean(axis=0)
    ratio = mean / mean[0]
    below = np.flatnonzero(ratio < floor)
    last = int(below[0]) - 1 if below.size else len(ratio) - 1
    window = (lag_times >= t_min) & (np.arange(len(ratio)) <= last)
    t = lag_times[window]
    if t.size < 2:
        return DecayRate(math.nan, math.nan, float(t_min), float(lag_times[last]), walkers)
    total = curves.sum(axis=0)
    rate = _log_slope(t, mean[window])
    leave = np.array([_log_slope(t, ((total - curves[w]) / (walkers - 1))[window]) for w in range(walkers)])
    error = math.sqrt((walkers - 1) * np.mean((leave - leave.mean()) ** 2))
    return DecayRate(rate, error, float(t[0]), float(t[-1]), walkers)


def mode_curves(corr: ModeCorrelations, axis: int, temperatures: np.ndarray) -> dict[str, np.ndarray]:
    """The real autocorrelations C_mm(k_axis, t) (R, lags) of every field of ``FIELDS``; "heat" is the mode of
    q = e - h rho with the enthalpy per particle h = (d + 2) T / 2 (each replica's own temperature
    ``temperatures`` (R,)), which in the elastic gas decays as the heat mode alone (its equal-time coupling to the
    pressure, so to the sound modes, vanishes; docs/box.md, "Modes")."""
    values = corr.values[:, :, axis]  # (R, lags, m, m)
    out = {}
    for name in FIELDS[:-1]:
        m = corr.field(axis, name)
        out[name] = values[:, :, m, m].real
    d = values.shape[-1] - 2
    coef = np.zeros((values.shape[0], d + 2))
    coef[:, corr.field(axis, "energy")] = 1.0
    coef[:, corr.field(axis, "density")] = -(d + 2) / 2 * np.asarray(temperatures, np.float64)
    out["heat"] = np.einsum("rm,rlmn,rn->rl", coef, values, coef).real
    return out


@dataclass(frozen=True)
class ElasticTransport:
    """eta* and kappa* of the elastic gas from the decay rates of the transverse and heat modes at
    k = 2 pi / L along one axis: nu = gamma_perp / k^2 = eta* l v0 / (2 nu0) and
    D_T = gamma_heat / k^2 = kappa* (d / (d - 1)) l v0 / (2 nu0) (docs/box.md, "Modes"; nu0 of
    ``jaxdsmc.theory.nu0``), and the sound speed omega / k of the longitudinal momentum's oscillation
    (c_s = sqrt(gamma T), gamma = (d + 2) / d), each a (value, jackknife error) pair, with the fits."""

    k: float
    eta_star: tuple
    kappa_star: tuple
    transverse: DecayRate
    heat: DecayRate
    sound_speed: tuple
    sound: Oscillation


def elastic_transport(run, axis: int = 0, temperature: float = 0.5, t_min: float | None = None) -> ElasticTransport:
    """``ElasticTransport`` of an elastic box run with ``Modes`` (fits from ``t_min``, default two mean free
    times, to where the mean curve falls below 0.3 of its start)."""
    from jaxdsmc import geometry, theory

    scene = run.scene
    d = scene.dim
    corr = correlations(run)
    curves = mode_curves(corr, axis, np.full(corr.values.shape[0], temperature))
    k = 2 * math.pi / scene.box.sides[axis]
    t_min = 2 * geometry.mean_free_time(d, temperature) if t_min is None else t_min
    transverse = decay_rate(curves["transverse"], corr.lag_times, t_min)
    heat = decay_rate(curves["heat"], corr.lag_times, t_min)
    unit = math.sqrt(2 * temperature) / (2 * theory.nu0(d))  # l v0 / (2 nu0)
    eta = (transverse.rate / k**2 / unit, transverse.error / k**2 / unit)
    kappa_unit = unit * d / (d - 1)
    kappa = (heat.rate / k**2 / kappa_unit, heat.error / k**2 / kappa_unit)
    # the longitudinal momentum: the sound modes, exp(-Gamma k^2 t) cos(c_s k t) and its phase (c_s ~ v0)
    sound = oscillation(curves["longitudinal"], corr.lag_times, 3 * k * math.sqrt(2 * temperature), 2.0 * k)
    speed = (sound.omega[0] / k, sound.omega[1] / k)
    return ElasticTransport(k, eta, kappa, transverse, heat, speed, sound)


@dataclass(frozen=True)
class Oscillation:
    """A damped oscillation c(t) / c(0) ~ exp(-gamma t) (a cos(omega t) + b sin(omega t)) fitted to a normalised
    autocorrelation: ``omega`` and ``gamma`` with jackknife errors over the walkers, over lags up to ``t_max``."""

    omega: tuple
    gamma: tuple
    t_max: float


def _oscillation(t: np.ndarray, c: np.ndarray, omega_max: float, gamma_max: float) -> tuple[float, float]:
    """(omega, gamma) minimising the least-squares residual of exp(-gamma t)(a cos + b sin) (a, b linear), on a
    grid refined three times around its best point."""
    lo, hi = np.array([0.0, 0.0]), np.array([omega_max, gamma_max])
    best = (math.nan, math.nan)
    for _ in range(4):
        om, ga = np.meshgrid(np.linspace(lo[0], hi[0], 81), np.linspace(lo[1], hi[1], 81), indexing="ij")
        env = np.exp(-ga[..., None] * t)
        basis = np.stack([env * np.cos(om[..., None] * t), env * np.sin(om[..., None] * t)], -1)  # (.., T, 2)
        gram = np.einsum("...ti,...tj->...ij", basis, basis) + 1e-12 * np.eye(2)
        coef = np.linalg.solve(gram, np.einsum("...ti,t->...i", basis, c)[..., None])[..., 0]
        resid = np.sum((np.einsum("...ti,...i->...t", basis, coef) - c) ** 2, axis=-1)
        i, j = np.unravel_index(np.argmin(resid), resid.shape)
        best = (float(om[i, j]), float(ga[i, j]))
        step = (hi - lo) / 80
        lo, hi = np.maximum(np.array(best) - 2 * step, 0), np.array(best) + 2 * step
    return best


def oscillation(curves: np.ndarray, lag_times: np.ndarray, omega_max: float, gamma_max: float) -> Oscillation:
    """``Oscillation`` of the walkers' mean normalised curve (rows of ``curves``), jackknife errors."""
    curves = np.real(np.asarray(curves, complex))
    walkers = curves.shape[0]
    if walkers < 2:
        raise BadInput(f"curves: the jackknife needs at least 2 walkers, got {walkers}")
    total = curves.sum(axis=0)

    def fit(mean):
        return _oscillation(lag_times, mean / mean[0], omega_max, gamma_max)

    full = fit(total / walkers)
    leave = np.array([fit((total - curves[w]) / (walkers - 1)) for w in range(walkers)])
    err = np.sqrt((walkers - 1) * np.mean((leave - leave.mean(axis=0)) ** 2, axis=0))
    return Oscillation((full[0], float(err[0])), (full[1], float(err[1])), float(lag_times[-1]))
